//! 4x4 matrices: built and multiplied in `f32` ([`Mat4F`]), validated once into Q16.16 ([`Mat4`]).

use super::{
    check, round_shr, sin_cos, sqrt_f32, to_scalar, ClipPosition, FloatError, Scalar, Vec3, Vec4,
};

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
#[non_exhaustive]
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
    /// `p` must be within [`POSITION_LIMIT`](super::POSITION_LIMIT) (the bound that keeps the accumulator in range;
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
        Some(Vec4 {
            x: self.transform_row(0, p)?,
            y: self.transform_row(1, p)?,
            z: self.transform_row(2, p)?,
            w: self.transform_row(3, p)?,
        })
    }

    /// Component `r` (0 to 3: `x`, `y`, `z`, `w`) of [`Mat4::transform_point`] alone, the same
    /// bits; `None` when it does not fit (or `r > 3`).
    #[inline(always)]
    pub(crate) fn transform_row(&self, r: usize, p: Vec3) -> Option<Scalar> {
        let r = self.rows.get(r)?;
        let (x, y, z) = (
            p.x.to_bits() as i64,
            p.y.to_bits() as i64,
            p.z.to_bits() as i64,
        );
        let acc = r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z + ((r[3] as i64) << 16);
        i32::try_from(round_shr(acc, 16))
            .ok()
            .map(Scalar::from_bits)
    }

    /// `M·(p, 1)` exactly, in Q32.32 ([`ClipPosition`]): the clip position the pipeline
    /// projects, with no rounding at all. `None` when `p` is beyond
    /// [`POSITION_LIMIT`](super::POSITION_LIMIT) (there the `i64` accumulator could overflow;
    /// inside it cannot: module docs).
    ///
    /// ```
    /// use fixel::math::{Mat4F, Vec3};
    /// let m = Mat4F::translation([1.0, 2.0, 3.0]).unwrap().to_fixed().unwrap();
    /// let p = Vec3::from_bits(1, 0, 0); // 2^-16
    /// let c = m.transform_clip(p).unwrap();
    /// assert_eq!(c.to_bits(), [(1 << 32) + (1 << 16), 2 << 32, 3 << 32, 1 << 32]);
    /// ```
    #[inline(always)]
    pub fn transform_clip(&self, p: Vec3) -> Option<ClipPosition> {
        if !p.within_position_limit() {
            return None;
        }
        let (x, y, z) = (
            p.x.to_bits() as i64,
            p.y.to_bits() as i64,
            p.z.to_bits() as i64,
        );
        let row = |r: &[i32; 4]| {
            r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z + ((r[3] as i64) << 16)
        };
        // |sum| <= 3·2^61 + 2^47 < 2^63 - 1: never i64::MIN.
        Some(ClipPosition::from_bits_in_range([
            row(&self.rows[0]),
            row(&self.rows[1]),
            row(&self.rows[2]),
            row(&self.rows[3]),
        ]))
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
