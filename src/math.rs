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
/// inside `i32` (see [`crate::raster`]).
pub const POSITION_LIMIT: f32 = 16384.0;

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

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn normalize(a: [f32; 3]) -> Option<[f32; 3]> {
    let l = sqrt_f32(dot(a, a));
    if !(l > 1.0e-12) || !l.is_finite() {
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
    #[inline]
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
}
