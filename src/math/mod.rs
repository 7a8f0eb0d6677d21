//! Fixed-point scalars, vectors and matrices for the geometry stages.
//!
//! # Formats and bit budget
//!
//! Everything geometric before the viewport is one format, [`Scalar`] = `I16F16`
//! (Q16.16 in an `i32`): range `[-32768, 32768)`, resolution `2^-16 ≈ 1.5e-5`.
//!
//! | value | type | admitted range | why |
//! |---|---|---|---|
//! | model positions, normals | [`Vec3`] | `|c| <= 16384` ([`POSITION_LIMIT`]) | see the product below |
//! | matrix entries | [`Mat4`] | any `I16F16` (`|m| < 32768`) | |
//! | clip coordinates | [`Vec4`] | any `I16F16` | result of the product, checked |
//!
//! A matrix-vector product `M·(x, y, z, 1)` is accumulated exactly in `i64` and rounded once:
//! each term is `m_raw · p_raw` with `|m_raw| < 2^31` and `|p_raw| <= 2^30`, so `|term| < 2^61`;
//! three terms plus the translation (`|t_raw| << 16 < 2^47`) stay below `3·2^61 + 2^47 < 2^63`.
//! The rounded result is converted back to `I16F16` with a range check; a clip coordinate
//! that does not fit is reported as `None` by [`Mat4::transform_point`] (the vertex stage turns
//! that into a rejected triangle, counted in the statistics), never wrapped.
//! `Mat4 × Mat4` products are formed in `f32` by the constructors' users through
//! [`Mat4F`], then converted once with validation, so no fixed-point matrix product can
//! overflow either.
//!
//! # Floats at the boundary
//!
//! Matrices are built in `f32` ([`Mat4F`]). micromath's `sin`/`cos` are fast approximations
//! (absolute error up to about `1e-3`, which moves a vertex of the S1 sphere by a third of a
//! pixel), so geometry uses [`sin_cos`] instead: Cody-Waite reduction and short polynomials,
//! error below `1e-6`. micromath supplies the square-root estimate that [`sqrt_f32`] refines.
//! Every `f32` entering a fixed-point type goes through [`to_scalar`], which rejects NaN,
//! infinities and values outside the format with a typed [`FloatError`].
//! The float operations used are IEEE-754 basic operations only (`+ - * /`), which give
//! the same bits on every target, soft-float Cortex-M0 included.

use fixed::types::I16F16;

/// The geometry scalar: Q16.16 in an `i32`.
pub type Scalar = I16F16;

/// Largest magnitude admitted for model-space coordinates and attributes (`2^14`).
///
/// Chosen so that a matrix-vector product cannot overflow its `i64` accumulator
/// (see the module docs) and so that interpolated varyings keep a factor-2 headroom
/// inside `i32` (see [`crate::pipeline::raster`]).
pub const POSITION_LIMIT: f32 = 16384.0;

/// Varyings (the interpolated lanes of a vertex) stay within `±2^VARYING_LIMIT_BITS` in
/// Q16.16 units (see [`crate::pipeline::shader`]).
pub const VARYING_LIMIT_BITS: u32 = 14;

/// Why an `f32` could not become a fixed-point value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FloatError {
    /// The value was NaN.
    NotANumber,
    /// The value was positive or negative infinity.
    Infinite,
    /// The value is finite but outside the admitted range of the target format.
    OutOfRange,
}

impl core::fmt::Display for FloatError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            FloatError::NotANumber => "the value is NaN",
            FloatError::Infinite => "the value is infinite",
            FloatError::OutOfRange => "the value is outside the range of its fixed-point format",
        })
    }
}

impl core::error::Error for FloatError {}

/// Converts an `f32` to [`Scalar`], rounding to nearest, rejecting NaN, infinities and
/// values outside `[-limit, limit]`.
///
/// ```
/// use fixel::math::{to_scalar, FloatError};
/// assert_eq!(to_scalar(1.5, 10.0).unwrap().to_num::<f32>(), 1.5);
/// assert_eq!(to_scalar(f32::NAN, 10.0), Err(FloatError::NotANumber));
/// assert_eq!(to_scalar(11.0, 10.0), Err(FloatError::OutOfRange));
/// ```
pub fn to_scalar(v: f32, limit: f32) -> Result<Scalar, FloatError> {
    if v.is_nan() {
        return Err(FloatError::NotANumber);
    }
    if v.is_infinite() {
        return Err(FloatError::Infinite);
    }
    let limit = if limit < 32767.0 { limit } else { 32767.0 };
    if !(-limit..=limit).contains(&v) {
        return Err(FloatError::OutOfRange);
    }
    // In range, so `checked_from_num` cannot fail; keep the check anyway instead of a panic.
    Scalar::checked_from_num(v).ok_or(FloatError::OutOfRange)
}

/// A 3-component fixed-point vector (positions, normals, directions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Vec3 {
    /// x component.
    pub x: Scalar,
    /// y component.
    pub y: Scalar,
    /// z component.
    pub z: Scalar,
}

impl Vec3 {
    /// Builds a vector from raw Q16.16 bits; usable in `const` and `static` data.
    ///
    /// The caller keeps each component within [`POSITION_LIMIT`] when the vector is a
    /// position; [`crate::mesh::Mesh::new`] checks it.
    pub const fn from_bits(x: i32, y: i32, z: i32) -> Self {
        Vec3 {
            x: Scalar::from_bits(x),
            y: Scalar::from_bits(y),
            z: Scalar::from_bits(z),
        }
    }

    /// Converts and validates an `f32` triple (each component within [`POSITION_LIMIT`]).
    ///
    /// ```
    /// use fixel::math::Vec3;
    /// let v = Vec3::from_f32(1.0, -2.5, 0.25).unwrap();
    /// assert_eq!(v.y.to_num::<f32>(), -2.5);
    /// assert!(Vec3::from_f32(f32::INFINITY, 0.0, 0.0).is_err());
    /// ```
    pub fn from_f32(x: f32, y: f32, z: f32) -> Result<Self, FloatError> {
        Ok(Vec3 {
            x: to_scalar(x, POSITION_LIMIT)?,
            y: to_scalar(y, POSITION_LIMIT)?,
            z: to_scalar(z, POSITION_LIMIT)?,
        })
    }

    /// True when every component is within [`POSITION_LIMIT`].
    pub fn within_position_limit(&self) -> bool {
        let lim = 1i32 << 30;
        [self.x, self.y, self.z]
            .iter()
            .all(|c| (-lim..=lim).contains(&c.to_bits()))
    }
}

/// A homogeneous clip-space position (x, y, z, w), Q16.16.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Vec4 {
    /// x component.
    pub x: Scalar,
    /// y component.
    pub y: Scalar,
    /// z component.
    pub z: Scalar,
    /// w component.
    pub w: Scalar,
}

impl Vec4 {
    /// Builds a clip position from raw Q16.16 bits.
    pub const fn from_bits(x: i32, y: i32, z: i32, w: i32) -> Self {
        Vec4 {
            x: Scalar::from_bits(x),
            y: Scalar::from_bits(y),
            z: Scalar::from_bits(z),
            w: Scalar::from_bits(w),
        }
    }

    /// Converts and validates an `f32` quadruple (each component a representable `I16F16`).
    pub fn from_f32(x: f32, y: f32, z: f32, w: f32) -> Result<Self, FloatError> {
        let l = 32767.0;
        Ok(Vec4 {
            x: to_scalar(x, l)?,
            y: to_scalar(y, l)?,
            z: to_scalar(z, l)?,
            w: to_scalar(w, l)?,
        })
    }
}

/// A 4x4 matrix in `f32`, row-major, column vectors (`p' = M·p`): the form in which matrices
/// are built and multiplied before being validated into a fixed-point [`Mat4`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mat4F(pub [[f32; 4]; 4]);

/// A 4x4 matrix of [`Scalar`], row-major, column vectors; built by validating a [`Mat4F`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mat4 {
    rows: [[i32; 4]; 4],
}

/// Why a matrix could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatrixError {
    /// A parameter or an entry was not a valid finite number in range.
    Float(FloatError),
    /// The parameters describe no valid transform (zero field of view, `near >= far`,
    /// `near <= 0`, zero aspect, eye equal to target, up parallel to the view direction).
    Degenerate,
}

impl core::fmt::Display for MatrixError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MatrixError::Float(e) => write!(f, "a matrix parameter or entry is unusable: {e}"),
            MatrixError::Degenerate => f.write_str(
                "the matrix parameters describe no transform (an empty field of view, aspect \
                 or box, near <= 0, far <= near, eye at the target, or up along the view)",
            ),
        }
    }
}

impl core::error::Error for MatrixError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            MatrixError::Float(e) => Some(e),
            MatrixError::Degenerate => None,
        }
    }
}

impl From<FloatError> for MatrixError {
    fn from(e: FloatError) -> Self {
        MatrixError::Float(e)
    }
}

fn check(v: f32) -> Result<f32, FloatError> {
    if v.is_nan() {
        Err(FloatError::NotANumber)
    } else if v.is_infinite() {
        Err(FloatError::Infinite)
    } else {
        Ok(v)
    }
}

/// `sin` and `cos` of an angle in radians, accurate to about `2e-7` for `|a| <= 1e4`.
///
/// The angle is reduced to `[-pi/4, pi/4]` and evaluated with short Taylor polynomials in
/// `f32` (basic IEEE operations only, so every target gives the same bits).
pub fn sin_cos(a: f32) -> Result<(f32, f32), FloatError> {
    let a = check(a)?;
    if a.abs() > 1.0e4 {
        return Err(FloatError::OutOfRange);
    }
    // Cody-Waite style reduction by pi/2 with a two-part constant.
    const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
    const PIO2_HI: f32 = 1.570_796_4;
    const PIO2_LO: f32 = -4.371_139e-8;
    let k = round_f32(a * FRAC_2_PI);
    let r = (a - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))));
    let q = (k as i32) & 3;
    Ok(match q {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    })
}

/// Round half away from zero with basic operations only (no `std`); exact for `|v| < 2^23`,
/// which [`sin_cos`] guarantees (`|a · 2/pi| < 6400`).
fn round_f32(v: f32) -> f32 {
    let h = if v < 0.0 { -0.5 } else { 0.5 };
    (v + h) as i32 as f32
}

/// Square root of a non-negative `f32`, correctly rounded to within 1 ulp (two Newton steps
/// from micromath's estimate, which alone is off by up to 6%).
pub fn sqrt_f32(v: f32) -> f32 {
    use micromath::F32Ext;
    if v <= 0.0 {
        return 0.0;
    }
    let mut x = F32Ext::sqrt(v);
    for _ in 0..3 {
        x = 0.5 * (x + v / x);
    }
    x
}

impl Mat4F {
    /// The identity matrix.
    pub const IDENTITY: Mat4F = Mat4F([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);

    /// Matrix product `self · rhs` (apply `rhs` first).
    pub fn mul(&self, rhs: &Mat4F) -> Mat4F {
        let mut out = [[0.0f32; 4]; 4];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                let mut acc = 0.0;
                for k in 0..4 {
                    acc += self.0[i][k] * rhs.0[k][j];
                }
                *cell = acc;
            }
        }
        Mat4F(out)
    }

    /// OpenGL-style perspective projection (clip z in `[-w, w]`).
    ///
    /// `fovy` is the vertical field of view in radians.
    ///
    /// ```
    /// use fixel::math::Mat4F;
    /// let p = Mat4F::perspective(1.0471976, 4.0 / 3.0, 0.1, 100.0).unwrap();
    /// assert!(Mat4F::perspective(0.0, 1.0, 0.1, 100.0).is_err());
    /// assert!(Mat4F::perspective(1.0, 1.0, 1.0, 0.5).is_err());
    /// # let _ = p;
    /// ```
    pub fn perspective(fovy: f32, aspect: f32, near: f32, far: f32) -> Result<Mat4F, MatrixError> {
        let (fovy, aspect, near, far) = (check(fovy)?, check(aspect)?, check(near)?, check(far)?);
        if !(fovy > 0.0 && fovy < core::f32::consts::PI)
            || aspect <= 0.0
            || near <= 0.0
            || far <= near
        {
            return Err(MatrixError::Degenerate);
        }
        let (s, c) = sin_cos(fovy * 0.5)?;
        let f = c / s;
        let nf = near - far;
        Ok(Mat4F([
            [f / aspect, 0.0, 0.0, 0.0],
            [0.0, f, 0.0, 0.0],
            [0.0, 0.0, (far + near) / nf, 2.0 * far * near / nf],
            [0.0, 0.0, -1.0, 0.0],
        ]))
    }

    /// OpenGL-style orthographic projection onto the box `[l, r] x [b, t] x [-n, -f]`.
    pub fn orthographic(
        l: f32,
        r: f32,
        b: f32,
        t: f32,
        n: f32,
        f: f32,
    ) -> Result<Mat4F, MatrixError> {
        for v in [l, r, b, t, n, f] {
            check(v)?;
        }
        if r <= l || t <= b || f <= n {
            return Err(MatrixError::Degenerate);
        }
        Ok(Mat4F([
            [2.0 / (r - l), 0.0, 0.0, -(r + l) / (r - l)],
            [0.0, 2.0 / (t - b), 0.0, -(t + b) / (t - b)],
            [0.0, 0.0, -2.0 / (f - n), -(f + n) / (f - n)],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Right-handed view matrix looking from `eye` at `target` with `up` (like `gluLookAt`).
    pub fn look_at(eye: [f32; 3], target: [f32; 3], up: [f32; 3]) -> Result<Mat4F, MatrixError> {
        for v in eye.iter().chain(target.iter()).chain(up.iter()) {
            check(*v)?;
        }
        let f = normalize(sub(target, eye)).ok_or(MatrixError::Degenerate)?;
        let s = normalize(cross(f, up)).ok_or(MatrixError::Degenerate)?;
        let u = cross(s, f);
        Ok(Mat4F([
            [s[0], s[1], s[2], -dot(s, eye)],
            [u[0], u[1], u[2], -dot(u, eye)],
            [-f[0], -f[1], -f[2], dot(f, eye)],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Rotation about +x by `a` radians (counter-clockwise looking down the axis).
    pub fn rotation_x(a: f32) -> Result<Mat4F, MatrixError> {
        let (s, c) = sin_cos(a)?;
        Ok(Mat4F([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, c, -s, 0.0],
            [0.0, s, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Rotation about +y by `a` radians.
    pub fn rotation_y(a: f32) -> Result<Mat4F, MatrixError> {
        let (s, c) = sin_cos(a)?;
        Ok(Mat4F([
            [c, 0.0, s, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-s, 0.0, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Rotation about +z by `a` radians.
    pub fn rotation_z(a: f32) -> Result<Mat4F, MatrixError> {
        let (s, c) = sin_cos(a)?;
        Ok(Mat4F([
            [c, -s, 0.0, 0.0],
            [s, c, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Translation by `t`.
    pub fn translation(t: [f32; 3]) -> Result<Mat4F, MatrixError> {
        for v in t {
            check(v)?;
        }
        Ok(Mat4F([
            [1.0, 0.0, 0.0, t[0]],
            [0.0, 1.0, 0.0, t[1]],
            [0.0, 0.0, 1.0, t[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Non-uniform scale by `s`.
    pub fn scale(s: [f32; 3]) -> Result<Mat4F, MatrixError> {
        for v in s {
            check(v)?;
        }
        Ok(Mat4F([
            [s[0], 0.0, 0.0, 0.0],
            [0.0, s[1], 0.0, 0.0],
            [0.0, 0.0, s[2], 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]))
    }

    /// Validates every entry into a fixed-point [`Mat4`] (each must be a finite `I16F16`).
    ///
    /// ```
    /// use fixel::math::{Mat4F, MatrixError, FloatError};
    /// assert!(Mat4F::IDENTITY.to_fixed().is_ok());
    /// let mut m = Mat4F::IDENTITY;
    /// m.0[0][3] = 1.0e9;
    /// assert_eq!(m.to_fixed(), Err(MatrixError::Float(FloatError::OutOfRange)));
    /// ```
    #[inline(never)]
    pub fn to_fixed(&self) -> Result<Mat4, MatrixError> {
        let mut rows = [[0i32; 4]; 4];
        for (r, src) in rows.iter_mut().zip(self.0.iter()) {
            for (d, s) in r.iter_mut().zip(src.iter()) {
                *d = to_scalar(*s, 32767.0)?.to_bits();
            }
        }
        Ok(Mat4 { rows })
    }
}

#[inline(always)]
fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn normalize(a: [f32; 3]) -> Option<[f32; 3]> {
    let l = sqrt_f32(dot(a, a));
    if l.is_nan() || l <= 1.0e-12 || !l.is_finite() {
        return None;
    }
    Some([a[0] / l, a[1] / l, a[2] / l])
}

/// Rounding arithmetic shift right of an `i64` by `sh` (half away from zero is not needed:
/// this rounds half up, which is deterministic and symmetric enough for geometry).
#[inline(always)]
pub(crate) const fn round_shr(v: i64, sh: u32) -> i64 {
    (v + (1i64 << (sh - 1))) >> sh
}

/// `n · r` as a 128-bit two's-complement integer: `(high 64 bits, low 64 bits)`.
///
/// Four `u32 x u32 -> u64` products and no `i128` temporaries: a `UMULL` each on
/// Cortex-M3/M4, a short library call each on the Cortex-M0, whose `i128` arithmetic would
/// otherwise spill 16-byte values to the stack. Exact for every input.
#[inline(always)]
pub(crate) const fn mul_i64_u64(n: i64, r: u64) -> (i64, u64) {
    let m = n as u64;
    let (a0, a1) = (m & 0xffff_ffff, m >> 32);
    let (b0, b1) = (r & 0xffff_ffff, r >> 32);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    // Each term below 2^32, so the sum is below 3·2^32.
    let mid = (p00 >> 32) + (p01 & 0xffff_ffff) + (p10 & 0xffff_ffff);
    let lo = (mid << 32) | (p00 & 0xffff_ffff);
    let hi = p11
        .wrapping_add(p01 >> 32)
        .wrapping_add(p10 >> 32)
        .wrapping_add(mid >> 32);
    // `m` read as unsigned is `n + 2^64` when `n < 0`: subtract `r · 2^64` back.
    let hi = if n < 0 { hi.wrapping_sub(r) } else { hi };
    (hi as i64, lo)
}

/// `floor(n · r / 2^shift) mod 2^64` for `1 <= shift <= 63`: bits `shift .. shift + 64` of the
/// exact 128-bit product, i.e. what `((n as i128 * r as i128) >> shift) as u64` gives.
#[inline(always)]
pub(crate) const fn mul_shr_wrapping(n: i64, r: u64, shift: u32) -> u64 {
    let (hi, lo) = mul_i64_u64(n, r);
    ((hi as u64) << (64 - shift)) | (lo >> shift)
}

/// The target has no hardware integer divider: ARM cores without compare-and-swap atomics
/// (ARMv6-M such as the Cortex-M0, ARMv4T, ARMv5TE), the only stable `cfg` that tells them
/// apart. There a `u32` division is a runtime call (some 50 instructions, and 40 bytes of
/// stack below the caller); the few divisions on the rasterizer's deepest calls then use the
/// shift-and-subtract loops below instead. Elsewhere (`UDIV` on Cortex-M3/M4, `div` on a PC)
/// they are the `/` operator.
pub(crate) const SOFT_DIVIDE: bool = cfg!(all(target_arch = "arm", not(target_has_atomic = "ptr")));

/// `min(floor(a / d), cap)` for `d >= 1` and `cap <= 4096`.
#[inline(always)]
pub(crate) fn div_capped(a: u32, d: u32, cap: u32) -> u32 {
    debug_assert!(d >= 1 && cap <= 4096);
    if !SOFT_DIVIDE {
        return (a / d).min(cap);
    }
    div_capped_restoring(a, d, cap)
}

/// [`div_capped`] by restoring division: the quotient is at least 4096 (so capped) exactly
/// when `a >> 12 >= d`; otherwise it has 12 bits, one per step. `(a >> k) >= d` tests
/// `a >= d·2^k` without forming the product, so nothing overflows.
#[inline(always)]
pub(crate) fn div_capped_restoring(mut a: u32, d: u32, cap: u32) -> u32 {
    if a >> 12 >= d {
        return cap;
    }
    let mut q = 0;
    let mut k = 12;
    while k > 0 {
        k -= 1;
        if a >> k >= d {
            a -= d << k;
            q |= 1 << k;
        }
    }
    q.min(cap)
}

/// [`recip63`] by restoring division, one quotient bit per step from the first one that can be
/// set (`d` has `L` significant bits: the quotient has at most `65 - L`), for targets without a
/// hardware divider. Exact (tested against `u64` division).
#[inline(never)]
pub(crate) fn recip63_restoring(d: u32) -> u64 {
    debug_assert!((1..1 << 31).contains(&d));
    let l = 32 - d.leading_zeros();
    // The dividend's bits 63 ..= 64 - l give the remainder 2^(l - 1) < 2^31 before the first
    // step that can produce a quotient bit; each step doubles a remainder below d < 2^31.
    let mut r: u32 = 1 << (l - 1);
    let mut q: u64 = 0;
    let mut steps = 65 - l;
    loop {
        q <<= 1;
        if r >= d {
            r -= d;
            q |= 1;
        }
        steps -= 1;
        if steps == 0 {
            break;
        }
        r <<= 1;
    }
    q
}

/// `floor(2^63 / d)` for `1 <= d < 2^31`: the reciprocal of a vertex's `w` and of a small
/// triangle's doubled area.
///
/// `2^63 = 2^31 · 2^32`: the high word of the quotient is one `u32` division, the low word a
/// `64 / 32 -> 32` division by 16-bit digits (Hacker's Delight, `divlu`). That is two more
/// `u32` divisions, hardware `UDIV` on Cortex-M3/M4, and no call to the generic 64-bit
/// division, which on the Cortex-M0 needs 160 bytes of stack. Exact (tested against `u64`
/// division). 64-bit targets divide natively.
#[inline]
pub(crate) fn recip63(d: u32) -> u64 {
    debug_assert!((1..1 << 31).contains(&d));
    if cfg!(target_pointer_width = "64") {
        // A native 64-bit division (x86-64, AArch64).
        return (1u64 << 63) / d as u64;
    }
    recip63_divlu(d)
}

/// [`recip63`] with `u32` divisions only (the 32-bit targets' path).
#[inline]
pub(crate) fn recip63_divlu(d: u32) -> u64 {
    let hi = (1u32 << 31) / d;
    let r = (1u32 << 31) % d;
    ((hi as u64) << 32) | divlu(r, d) as u64
}

/// `floor(u1 · 2^32 / v)` for `u1 < v` (so the quotient fits a `u32`).
#[inline(always)]
fn divlu(u1: u32, v: u32) -> u32 {
    const B: u64 = 1 << 16;
    // Normalize: the divisor's top bit set, the dividend shifted alike (u1 < v, so no bits
    // are lost from its high word).
    let s = v.leading_zeros();
    let v = v << s;
    let (vn1, vn0) = ((v >> 16) as u64, (v & 0xffff) as u64);
    let un32 = ((u1 as u64) << s) as u32 as u64;
    // The dividend's low word is 0, so both of its 16-bit digits are 0.
    // Both divisions below are u32 by u16 (`un32`, `un21 < 2^32`).
    let mut q1 = (un32 as u32 / vn1 as u32) as u64;
    let mut rhat = un32 - q1 * vn1;
    while q1 >= B || q1 * vn0 > B * rhat {
        q1 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    let un21 = (un32 * B).wrapping_sub(q1 * v as u64) & 0xffff_ffff;
    let mut q0 = (un21 as u32 / vn1 as u32) as u64;
    let mut rhat = un21 - q0 * vn1;
    while q0 >= B || q0 * vn0 > B * rhat {
        q0 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    (q1 * B + q0) as u32
}

/// `floor(2^94 / d)` for `2^31 <= d < 2^63` (then the quotient is below `2^63`): the
/// reciprocal of a large triangle's doubled area, by restoring division, one quotient bit per
/// step. Slow (95 steps) but rare, and without the `u128` division's stack.
pub(crate) fn recip94(d: u64) -> u64 {
    debug_assert!((1 << 31..1 << 63).contains(&d));
    // Bits 94..64 of the dividend: the remainder 2^30 < d produces no quotient bit yet.
    let mut r: u64 = 1 << 30;
    let mut q = 0u64;
    for _ in 0..64 {
        // r < d < 2^63, so 2r does not overflow.
        r <<= 1;
        q <<= 1;
        if r >= d {
            r -= d;
            q |= 1;
        }
    }
    q
}

impl Mat4 {
    /// The identity matrix.
    pub const IDENTITY: Mat4 = Mat4 {
        rows: [
            [1 << 16, 0, 0, 0],
            [0, 1 << 16, 0, 0],
            [0, 0, 1 << 16, 0],
            [0, 0, 0, 1 << 16],
        ],
    };

    /// Raw Q16.16 entries, row-major.
    pub const fn to_bits(&self) -> [[i32; 4]; 4] {
        self.rows
    }

    /// `M·(p, 1)`, exact in `i64` and rounded once; `None` if a result leaves `I16F16`.
    ///
    /// `p` must be within [`POSITION_LIMIT`] (the bound that keeps the accumulator in range;
    /// [`crate::mesh::Mesh::new`] enforces it for mesh data).
    ///
    /// ```
    /// use fixel::math::{Mat4F, Vec3};
    /// let m = Mat4F::translation([1.0, 2.0, 3.0]).unwrap().to_fixed().unwrap();
    /// let c = m.transform_point(Vec3::from_f32(0.5, 0.5, 0.5).unwrap()).unwrap();
    /// assert_eq!((c.x.to_num::<f32>(), c.w.to_num::<f32>()), (1.5, 1.0));
    /// ```
    #[inline(always)]
    pub fn transform_point(&self, p: Vec3) -> Option<Vec4> {
        let (x, y, z) = (
            p.x.to_bits() as i64,
            p.y.to_bits() as i64,
            p.z.to_bits() as i64,
        );
        let row = |r: &[i32; 4]| -> Option<Scalar> {
            let acc = r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z + ((r[3] as i64) << 16);
            let v = round_shr(acc, 16);
            i32::try_from(v).ok().map(Scalar::from_bits)
        };
        Some(Vec4 {
            x: row(&self.rows[0])?,
            y: row(&self.rows[1])?,
            z: row(&self.rows[2])?,
            w: row(&self.rows[3])?,
        })
    }

    /// `M·(v, 0)` for directions (normals through an orthonormal model matrix).
    #[inline]
    pub fn transform_dir(&self, v: Vec3) -> Option<Vec3> {
        let (x, y, z) = (
            v.x.to_bits() as i64,
            v.y.to_bits() as i64,
            v.z.to_bits() as i64,
        );
        let row = |r: &[i32; 4]| -> Option<Scalar> {
            let acc = r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z;
            i32::try_from(round_shr(acc, 16))
                .ok()
                .map(Scalar::from_bits)
        };
        Some(Vec3 {
            x: row(&self.rows[0])?,
            y: row(&self.rows[1])?,
            z: row(&self.rows[2])?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reciprocals_are_exact() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let check = |d: u32| {
            let want = (1u64 << 63) / d as u64;
            assert_eq!(recip63(d), want, "{d}");
            assert_eq!(recip63_divlu(d), want, "{d}");
            assert_eq!(recip63_restoring(d), want, "{d}");
            for (a, cap) in [
                (0, 7),
                (d - 1, 4096),
                (d, 4096),
                (d.wrapping_mul(4095), 4096),
            ] {
                assert_eq!(
                    div_capped_restoring(a, d, cap),
                    (a / d).min(cap),
                    "{a} {d} {cap}"
                );
            }
        };
        for d in (1..70_000).chain((1u32 << 31) - 70_000..1 << 31) {
            check(d);
        }
        for k in 0..31 {
            for d in [(1u32 << k) - 1, 1 << k, (1 << k) + 1] {
                if d >= 1 {
                    check(d);
                }
            }
        }
        for _ in 0..200_000 {
            let v = next();
            check(((v >> (v % 40)) as u32 & 0x7fff_ffff).max(1));
        }
        let check94 = |d: u64| assert_eq!(recip94(d) as u128, (1u128 << 94) / d as u128, "{d}");
        for d in [
            1u64 << 31,
            (1 << 31) + 1,
            (1 << 49) - 1,
            1 << 49,
            (1 << 63) - 1,
        ] {
            check94(d);
        }
        for _ in 0..20_000 {
            let v = next();
            check94((v >> (v % 32)).clamp(1 << 31, (1 << 63) - 1));
        }
    }

    #[test]
    fn wide_products_match_i128() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let edges = [
            0u64,
            1,
            2,
            u32::MAX as u64,
            1 << 32,
            i64::MAX as u64,
            1 << 63,
            u64::MAX,
        ];
        for i in 0..20_000 {
            let (n, r) = if i < 64 {
                (edges[i % 8] as i64, edges[i / 8])
            } else {
                let (a, b) = (next(), next());
                (a as i64 >> (a % 64), b >> (b % 64))
            };
            let p = n as i128 * r as i128;
            assert_eq!(mul_i64_u64(n, r), ((p >> 64) as i64, p as u64), "{n} {r}");
            for shift in [1, 31, 32, 62, 63] {
                assert_eq!(
                    mul_shr_wrapping(n, r, shift),
                    (p >> shift) as u64,
                    "{n} {r} {shift}"
                );
            }
        }
    }

    #[test]
    fn worst_case_product_fits_i64() {
        // Largest matrix entries and largest admitted positions: the accumulator must not
        // overflow (overflow checks are on in the test profile) and the result is rejected.
        let big = Mat4 {
            rows: [[i32::MAX; 4], [i32::MIN; 4], [i32::MAX; 4], [i32::MIN; 4]],
        };
        let p = Vec3::from_bits(1 << 30, 1 << 30, 1 << 30);
        assert!(big.transform_point(p).is_none());
        let n = Vec3::from_bits(-(1 << 30), -(1 << 30), -(1 << 30));
        assert!(big.transform_point(n).is_none());
        assert!(p.within_position_limit());
        assert!(!Vec3::from_bits((1 << 30) + 1, 0, 0).within_position_limit());
    }

    #[test]
    fn sin_cos_accuracy() {
        let mut a = -20.0f32;
        while a < 20.0 {
            let (s, c) = sin_cos(a).unwrap();
            assert!((s as f64 - (a as f64).sin()).abs() < 1e-6, "sin {a}");
            assert!((c as f64 - (a as f64).cos()).abs() < 1e-6, "cos {a}");
            a += 0.0137;
        }
        assert_eq!(sin_cos(f32::NAN), Err(FloatError::NotANumber));
        assert_eq!(sin_cos(1e5), Err(FloatError::OutOfRange));
    }

    #[test]
    fn sqrt_accuracy() {
        for v in [2.0f32, 0.01, 1e-6, 3.0, 12345.678] {
            let r = sqrt_f32(v) as f64;
            assert!(
                (r - (v as f64).sqrt()).abs() <= (v as f64).sqrt() * 2.5e-7,
                "{v}"
            );
        }
    }

    #[test]
    fn scalar_validation() {
        assert_eq!(to_scalar(f32::INFINITY, 1.0), Err(FloatError::Infinite));
        assert_eq!(to_scalar(-1.5, 1.0), Err(FloatError::OutOfRange));
        assert_eq!(to_scalar(40000.0, 1e9), Err(FloatError::OutOfRange));
        assert_eq!(to_scalar(-0.25, 1.0).unwrap().to_bits(), -(1 << 14));
    }

    #[test]
    fn look_at_degenerate() {
        assert_eq!(
            Mat4F::look_at([0.0; 3], [0.0; 3], [0.0, 1.0, 0.0]),
            Err(MatrixError::Degenerate)
        );
        assert_eq!(
            Mat4F::look_at([0.0; 3], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
            Err(MatrixError::Degenerate)
        );
    }

    #[test]
    fn error_messages() {
        use core::fmt::Write;
        fn text(e: &dyn core::error::Error) -> heapless::String<256> {
            let mut s = heapless::String::new();
            write!(s, "{e}").unwrap();
            s
        }
        assert_eq!(text(&FloatError::NotANumber), "the value is NaN");
        assert_eq!(text(&FloatError::Infinite), "the value is infinite");
        assert_eq!(
            text(&FloatError::OutOfRange),
            "the value is outside the range of its fixed-point format"
        );
        let e = MatrixError::Float(FloatError::Infinite);
        assert_eq!(
            text(&e),
            "a matrix parameter or entry is unusable: the value is infinite"
        );
        assert_eq!(
            core::error::Error::source(&e).map(text).as_deref(),
            Some("the value is infinite")
        );
        assert_eq!(
            text(&MatrixError::Degenerate),
            "the matrix parameters describe no transform (an empty field of view, aspect or box, \
             near <= 0, far <= near, eye at the target, or up along the view)"
        );
    }
}
