//! The matrices of the lit vertex shaders: model, model-view-projection and the normal matrix.
//!
//! **Input → output.** [`Transforms::new`] takes the model and view-projection matrices in
//! `f32` ([`Mat4F`]) and builds, once per draw, their fixed-point forms and the normal matrix.
//! Per vertex, [`Transforms::world_position`] is [`Mat4::transform_point`] with the model
//! matrix (the same bits as every other stage that places a model point in the world, e.g.
//! the shadow pass), checked against the position limit, and [`Transforms::world_normal`]
//! maps a model normal to a world-space [`Unit3`].
//!
//! # Formats and bit budget
//!
//! | value | format | range | why it fits |
//! |---|---|---|---|
//! | model, model-view-projection | [`Mat4`], Q16.16 | checked by [`Mat4F::to_fixed`] | |
//! | normal matrix | `[[i32; 3]; 3]`, Q16.16 | `±2^16` (largest entry 1) | scaled in `f32` before rounding |
//! | world position | raw Q16.16 | `±2^30` (the position limit) | [`crate::math`]'s product bound, then checked |
//! | normal matrix × normal | `i64`, Q32.32 | `< 3·2^47` | `2^16 · 2^31` per term |

use super::unit::{normalize_wide, Unit3};
use crate::math::{FloatError, Mat4, Mat4F, MatrixError, Vec3};

/// The matrices of the lit vertex shaders: model (to world space), model-view-projection, and
/// the normal matrix.
///
/// The normal matrix is the cofactor matrix of the model's upper 3x3 times the sign of its
/// determinant, scaled so that its largest entry is 1: proportional to the inverse transpose,
/// so normals stay perpendicular to surfaces under non-uniform scale and shear, and the
/// direction is all that matters (shaders renormalise). Its raw entries are within `±2^16`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transforms {
    pub(super) model: Mat4,
    pub(super) mvp: Mat4,
    normal: [[i32; 3]; 3],
}

impl Transforms {
    /// From the model matrix and the view-projection matrix (`mvp = view_proj · model`, formed
    /// in `f32`). The model must be affine (last row `0 0 0 1`) and invertible, else
    /// [`MatrixError::Degenerate`]; entries that do not fit Q16.16 are
    /// [`MatrixError::Float`].
    ///
    /// ```
    /// use fixel::shade::light::Transforms;
    /// use fixel::math::{Mat4F, MatrixError};
    /// let t = Transforms::new(&Mat4F::scale([2.0, 1.0, 1.0]).unwrap(), &Mat4F::IDENTITY).unwrap();
    /// assert_eq!(t.normal_matrix()[0][0], 1 << 15); // inverse transpose, largest entry 1
    /// assert_eq!(Transforms::new(&Mat4F::scale([0.0, 1.0, 1.0]).unwrap(), &Mat4F::IDENTITY), Err(MatrixError::Degenerate));
    /// ```
    pub fn new(model: &Mat4F, view_proj: &Mat4F) -> Result<Transforms, MatrixError> {
        let a = &model.0;
        for v in a.iter().flatten().chain(view_proj.0.iter().flatten()) {
            if v.is_nan() {
                return Err(MatrixError::Float(FloatError::NotANumber));
            }
            if v.is_infinite() {
                return Err(MatrixError::Float(FloatError::Infinite));
            }
        }
        if a[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(MatrixError::Degenerate);
        }
        let cof = [
            [
                a[1][1] * a[2][2] - a[1][2] * a[2][1],
                a[1][2] * a[2][0] - a[1][0] * a[2][2],
                a[1][0] * a[2][1] - a[1][1] * a[2][0],
            ],
            [
                a[0][2] * a[2][1] - a[0][1] * a[2][2],
                a[0][0] * a[2][2] - a[0][2] * a[2][0],
                a[0][1] * a[2][0] - a[0][0] * a[2][1],
            ],
            [
                a[0][1] * a[1][2] - a[0][2] * a[1][1],
                a[0][2] * a[1][0] - a[0][0] * a[1][2],
                a[0][0] * a[1][1] - a[0][1] * a[1][0],
            ],
        ];
        let det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2];
        let max = cof
            .iter()
            .flatten()
            .fold(0.0f32, |m, c| if c.abs() > m { c.abs() } else { m });
        if det == 0.0 || !det.is_finite() || max == 0.0 || !max.is_finite() {
            return Err(MatrixError::Degenerate);
        }
        let mut normal = [[0i32; 3]; 3];
        for (row, src) in normal.iter_mut().zip(cof.iter()) {
            for (d, s) in row.iter_mut().zip(src.iter()) {
                // |s| <= max, so the correctly rounded quotient is within [-1, 1].
                let v = if det < 0.0 { -s / max } else { s / max };
                *d = crate::math::to_scalar(v, 1.0)?.to_bits();
            }
        }
        Ok(Transforms {
            model: model.to_fixed()?,
            mvp: view_proj.mul(model).to_fixed()?,
            normal,
        })
    }

    /// The model matrix.
    pub const fn model(&self) -> Mat4 {
        self.model
    }

    /// The model-view-projection matrix.
    pub const fn mvp(&self) -> Mat4 {
        self.mvp
    }

    /// The normal matrix (raw Q16.16, entries within `±2^16`).
    pub const fn normal_matrix(&self) -> [[i32; 3]; 3] {
        self.normal
    }

    /// The world position of a model point (raw Q16.16): [`Mat4::transform_point`] with the
    /// model matrix, whose last row is `0 0 0 1`; `None` beyond the position limit `2^14`,
    /// which the lanes and the lighting need.
    #[inline(always)]
    pub fn world_position(&self, p: Vec3) -> Option<[i32; 3]> {
        let w = self.model.transform_point(p)?;
        let v = Vec3 {
            x: w.x,
            y: w.y,
            z: w.z,
        };
        v.within_position_limit()
            .then_some([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
    }

    /// The world-space unit normal of a model normal (any `i32` components): the normal matrix
    /// times `n` (entries `<= 2^16`, so each sum is below `3·2^47` in `i64`), normalised.
    /// The product is normalised at full width (Q32.32), not rounded to Q16.16 first as
    /// [`Mat4::transform_dir`] would: short normals keep their direction.
    #[inline(always)]
    pub fn world_normal(&self, n: Vec3) -> Unit3 {
        let (x, y, z) = (
            n.x.to_bits() as i64,
            n.y.to_bits() as i64,
            n.z.to_bits() as i64,
        );
        let row = |r: &[i32; 3]| r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z;
        normalize_wide([
            row(&self.normal[0]),
            row(&self.normal[1]),
            row(&self.normal[2]),
        ])
    }
}
