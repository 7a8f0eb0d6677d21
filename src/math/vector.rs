//! 3- and 4-component fixed-point vectors: model-space positions and directions, clip positions.

use super::{to_scalar, FloatError, Scalar, POSITION_LIMIT};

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
    pub const fn within_position_limit(&self) -> bool {
        const LIM: i32 = 1 << 30;
        let (x, y, z) = (self.x.to_bits(), self.y.to_bits(), self.z.to_bits());
        -LIM <= x && x <= LIM && -LIM <= y && y <= LIM && -LIM <= z && z <= LIM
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

/// A homogeneous clip-space position `(x, y, z, w)` in Q32.32: each component an `i64` raw
/// value `c·2^32`, so clip coordinates reach `±2^31` (exclusive) with a resolution of
/// `2^-32`.
///
/// This is the format the pipeline clips and projects (module docs of
/// [`crate::pipeline::viewport`] and [`crate::pipeline::clip`]). It holds the product
/// `M·(p, 1)` of a Q16.16 matrix and a Q16.16 position *exactly*
/// ([`Mat4::transform_clip`](super::Mat4::transform_clip): every product has 32 fraction
/// bits), so the snapped screen vertex is the rounding of the true projection of that
/// product, not of a rounded copy of it.
///
/// **Invariant:** no component is `i64::MIN`, so every component can be negated; the
/// constructors enforce it.
///
/// ```
/// use fixel::math::{ClipPosition, Vec4};
/// let p = ClipPosition::from_f64([0.5, -0.25, 0.0, 1.0]).unwrap();
/// assert_eq!(p.to_bits(), [1 << 31, -(1 << 30), 0, 1 << 32]);
/// assert_eq!(ClipPosition::from_vec4(Vec4::from_bits(1, 0, 0, 1 << 16)).to_bits()[0], 1 << 16);
/// // 2^31 is past the format; NaN and infinities are refused too.
/// assert!(ClipPosition::from_f64([2147483648.0, 0.0, 0.0, 1.0]).is_err());
/// assert!(ClipPosition::from_bits([i64::MIN, 0, 0, 1]).is_none());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClipPosition([i64; 4]);

impl ClipPosition {
    /// Fraction bits of a component.
    pub const FRAC_BITS: u32 = 32;

    /// Largest magnitude of a clip coordinate, exclusive: `2^31` (raw `2^63`).
    pub const LIMIT: f64 = 2147483648.0;

    /// A position from raw Q32.32 components; `None` when one is `i64::MIN`.
    pub const fn from_bits(bits: [i64; 4]) -> Option<ClipPosition> {
        let mut k = 0;
        while k < 4 {
            if bits[k] == i64::MIN {
                return None;
            }
            k += 1;
        }
        Some(ClipPosition(bits))
    }

    /// A position whose components the caller has proven to be other than `i64::MIN`.
    #[inline(always)]
    pub(crate) const fn from_bits_in_range(bits: [i64; 4]) -> ClipPosition {
        ClipPosition(bits)
    }

    /// A Q16.16 position, exactly.
    pub const fn from_vec4(v: Vec4) -> ClipPosition {
        ClipPosition([
            (v.x.to_bits() as i64) << 16,
            (v.y.to_bits() as i64) << 16,
            (v.z.to_bits() as i64) << 16,
            (v.w.to_bits() as i64) << 16,
        ])
    }

    /// The raw Q32.32 components `[x, y, z, w]`.
    #[inline(always)]
    pub const fn to_bits(self) -> [i64; 4] {
        self.0
    }

    /// The `w` component rounded to Q16.16 (half up), saturated to the `i32` range: for
    /// lanes that carry `w` as a varying.
    #[inline(always)]
    pub const fn w_scalar(self) -> Scalar {
        let w = self.0[3];
        let r = (w >> 16) + ((w >> 15) & 1);
        Scalar::from_bits(if r > i32::MAX as i64 {
            i32::MAX
        } else if r < i32::MIN as i64 {
            i32::MIN
        } else {
            r as i32
        })
    }

    /// Converts `[x, y, z, w]` from `f64`, each rounded to the nearest multiple of `2^-32`
    /// (half away from zero); NaN, infinities and magnitudes of [`ClipPosition::LIMIT`] or
    /// more are refused. An `f64` with `|c| >= 2^20`, and an `f32` with `|c| >= 2^-9`, is
    /// represented exactly.
    pub fn from_f64(c: [f64; 4]) -> Result<ClipPosition, FloatError> {
        let mut out = [0i64; 4];
        for (o, v) in out.iter_mut().zip(c) {
            *o = q32_from_f64(v)?;
        }
        Ok(ClipPosition(out))
    }

    /// [`ClipPosition::from_f64`] for `f32` components (each converted to `f64` exactly
    /// first).
    pub fn from_f32(c: [f32; 4]) -> Result<ClipPosition, FloatError> {
        ClipPosition::from_f64(c.map(|v| v as f64))
    }

    /// The components as `f64` (exact for `|c| < 2^21`, correctly rounded beyond).
    pub fn to_f64(self) -> [f64; 4] {
        self.0.map(|c| c as f64 / 4294967296.0)
    }
}

/// `v·2^32` rounded to nearest, half away from zero, for `|v| < 2^31`.
fn q32_from_f64(v: f64) -> Result<i64, FloatError> {
    if v.is_nan() {
        return Err(FloatError::NotANumber);
    }
    if v.is_infinite() {
        return Err(FloatError::Infinite);
    }
    if !(-ClipPosition::LIMIT < v && v < ClipPosition::LIMIT) {
        return Err(FloatError::OutOfRange);
    }
    // Scaling by a power of two is exact (no overflow: |x| < 2^63), the truncation fits i64,
    // and `x - t` is exact (the fraction of a float is representable).
    let x = v * 4294967296.0;
    let t = x as i64;
    let f = x - t as f64;
    // |x| >= 2^52 has no fraction, so t ± 1 only happens for |t| < 2^52.
    Ok(if f >= 0.5 {
        t + 1
    } else if f <= -0.5 {
        t - 1
    } else {
        t
    })
}
