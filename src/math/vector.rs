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
