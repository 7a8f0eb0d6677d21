//! The light's view: an orthographic view-projection for a directional light, fitted to the
//! bounds of the casters and receivers, and the three light-space lanes of a world position.
//!
//! **Input → output.** A light direction and bounds (a sphere or a box, `f32`) become a
//! [`LightSpace`]: a fixed-point matrix (world → light clip, `w = 1`), the unit vector toward
//! the light and the texel-to-depth ratio the bias needs. Per vertex, [`LightSpace::lanes`]
//! maps a world position to `[u, v, d]`.
//!
//! # The light
//!
//! `direction` is where the light travels (sunlight pointing down is `(0, -1, 0)`); the unit
//! vector *toward* the light is [`LightSpace::toward_light`], the `l` of `n·l`. The view looks
//! along `direction` from the centre of the bounds with up `+y` (or `-z` when the direction is
//! within about 26° of vertical), so map columns run along the view's right vector and row 0
//! is the view's top. The orthographic box is square in `x, y` (square texels) and its depth
//! range is the bounds' depth extent (at least `1/64` of the `x, y` extent) widened by `1/64`
//! so that casters on the bounds are not clipped by rounding. Window depth grows away from the
//! light. Rounding the matrix entries to Q16.16 (`2^-17`) moves a point `p` by up to
//! `2^-17·(|p_x| + |p_y| + |p_z| + 1)` in light NDC (the map is 2 wide); both extents are
//! widened by that amount for the bounds' largest coordinate, so the bounds always project
//! inside the map and its depth range. Casters or receivers outside the bounds do not cast shadows (they are clipped or
//! fall outside the map) and receivers outside the map are lit.
//!
//! Half extents are admitted up to [`MAX_HALF_EXTENT`] (1024 world units): the matrix entries
//! are about `1/extent` and are rounded to Q16.16 (`2^-17`), a relative error below
//! `extent · 2^-16`. The map and the lookup use the same fixed-point matrix, so that error
//! only distorts the shadow slightly, never its agreement with the lookup; the slope bias is
//! inflated by `2^-5` to absorb it in the texel-to-depth ratio.
//!
//! # Formats and bit budget
//!
//! | value | format | range |
//! |---|---|---|
//! | light matrix | [`Mat4`] Q16.16, last row `(0, 0, 0, 1)` | entries checked by `to_fixed` |
//! | lanes `u, v, d` | Q16.16 varyings, `2^24` raw (256.0) = the map's extent ([`LANE_EXTENT`](super::LANE_EXTENT)) | `[0, 2^24]` inside the bounds; clamped to `[-2^24, 2^25)` |
//!
//! - **Lanes.** `M·(p, 1)` is accumulated exactly in `i64` (`acc`, Q32.32 NDC; `|acc| < 2^63`
//!   by the proof in [`crate::math`], positions clamped to [`crate::math::POSITION_LIMIT`]).
//!   `u = (acc_x + 2^32) >> 9`, `v = (2^32 - acc_y) >> 9`, `d = (acc_z + 2^32) >> 9`, rounded:
//!   `(ndc + 1)/2` (or `(1 - ndc)/2` for rows, which grow downwards) with 24 fraction bits. At
//!   most `2^25` raw, the lanes keep the contract of `PerspectiveFs` with `HEADROOM <= 5`
//!   (`|a| < 2^(30 - HEADROOM)` raw) and the varying limit.

use super::pass::CasterVs;
use super::ShadowError;
use crate::math::POSITION_LIMIT;
use crate::math::{sqrt_f32, to_scalar, FloatError, Mat4, Mat4F, Scalar, Vec3};

/// Largest admitted half extent of the light's orthographic box, in world units (module docs).
pub const MAX_HALF_EXTENT: f32 = 1024.0;

fn finite(v: f32) -> Result<f32, FloatError> {
    if v.is_nan() {
        Err(FloatError::NotANumber)
    } else if v.is_infinite() {
        Err(FloatError::Infinite)
    } else {
        Ok(v)
    }
}

/// A world position (within [`POSITION_LIMIT`]) from `f32`.
fn position(p: [f32; 3]) -> Result<[f32; 3], FloatError> {
    for v in p {
        to_scalar(v, POSITION_LIMIT)?;
    }
    Ok(p)
}

fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A directional light's orthographic view-projection, fitted to the bounds of the scene's
/// casters and receivers (module docs, "The light"). `Copy`, 80 bytes: a lit vertex shader
/// keeps one to compute [`LightSpace::lanes`].
///
/// Guarantees (checked by the constructors): the matrix's last row is `(0, 0, 0, 1)` (so
/// light clip `w = 1`), the `x, y` extent is square, and `ratio` is an upper bound of the
/// `x, y` extent over the depth extent, at most `64 · (1 + 2^-5)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LightSpace {
    matrix: Mat4,
    toward_light: Vec3,
    /// `x, y` extent over depth extent, Q16.16, rounded up and inflated by `2^-5`.
    pub(super) ratio: u32,
}

const _: () = assert!(core::mem::size_of::<LightSpace>() == 80);

impl LightSpace {
    /// A light travelling along `direction`, fitted to the sphere `centre`, `radius`.
    ///
    /// ```
    /// use fixel::shade::shadow::{LightSpace, ShadowError};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// assert_eq!(sun.toward_light().y.to_num::<f32>(), 1.0);
    /// assert_eq!(LightSpace::directional_sphere([0.0; 3], [0.0; 3], 4.0), Err(ShadowError::ZeroDirection));
    /// assert_eq!(LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 0.0), Err(ShadowError::Bounds));
    /// assert!(LightSpace::directional_sphere([f32::NAN, -1.0, 0.0], [0.0; 3], 1.0).is_err());
    /// ```
    pub fn directional_sphere(
        direction: [f32; 3],
        centre: [f32; 3],
        radius: f32,
    ) -> Result<Self, ShadowError> {
        let d = unit(direction)?;
        let centre = position(centre)?;
        let radius = finite(radius)?;
        if radius <= 0.0 || radius > MAX_HALF_EXTENT {
            return Err(ShadowError::Bounds);
        }
        let reach = centre.iter().fold(0.0f32, |m, c| m.max(c.abs())) + radius;
        fit(
            d,
            centre,
            [-radius, radius, -radius, radius],
            [-radius, radius],
            reach,
        )
    }

    /// A light travelling along `direction`, fitted to the axis-aligned box `min..=max` (a
    /// flat box, e.g. the bounds of a floor, is admitted): the box's corners are projected
    /// into the light's view and the smallest square around them is the map's extent.
    ///
    /// ```
    /// use fixel::shade::shadow::{LightSpace, ShadowError};
    /// let sun = LightSpace::directional_box([1.0, -2.0, 0.5], [-3.0, 0.0, -3.0], [3.0, 2.0, 3.0]);
    /// assert!(sun.is_ok());
    /// let inverted = LightSpace::directional_box([0.0, -1.0, 0.0], [1.0; 3], [0.0; 3]);
    /// assert_eq!(inverted, Err(ShadowError::Bounds));
    /// ```
    pub fn directional_box(
        direction: [f32; 3],
        min: [f32; 3],
        max: [f32; 3],
    ) -> Result<Self, ShadowError> {
        let d = unit(direction)?;
        let (min, max) = (position(min)?, position(max)?);
        if (0..3).any(|i| min[i] > max[i]) {
            return Err(ShadowError::Bounds);
        }
        let centre = [
            0.5 * (min[0] + max[0]),
            0.5 * (min[1] + max[1]),
            0.5 * (min[2] + max[2]),
        ];
        let (s, u) = basis(d);
        // The corners relative to the centre, in the view's right / up / forward axes.
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for k in 0..8 {
            let c = [
                if k & 1 == 0 { min[0] } else { max[0] } - centre[0],
                if k & 2 == 0 { min[1] } else { max[1] } - centre[1],
                if k & 4 == 0 { min[2] } else { max[2] } - centre[2],
            ];
            for (axis, v) in [s, u, d].iter().enumerate() {
                let t = dot3(*v, c);
                lo[axis] = lo[axis].min(t);
                hi[axis] = hi[axis].max(t);
            }
        }
        let half = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if half.is_nan() || half <= 0.0 || half > MAX_HALF_EXTENT {
            return Err(ShadowError::Bounds);
        }
        let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
        let reach = min
            .iter()
            .chain(max.iter())
            .fold(0.0f32, |m, c| m.max(c.abs()));
        fit(
            d,
            centre,
            [cx - half, cx + half, cy - half, cy + half],
            [lo[2], hi[2]],
            reach,
        )
    }

    /// The light's view-projection (world → light clip, orthographic, `w = 1`).
    pub fn matrix(&self) -> &Mat4 {
        &self.matrix
    }

    /// The unit vector toward the light (`-direction`, normalised), Q16.16: the `l` of `n·l`.
    pub fn toward_light(&self) -> Vec3 {
        self.toward_light
    }

    /// The vertex shader of the shadow pass for a mesh placed by `model` (an affine
    /// model-to-world matrix). A lit vertex shader must compute the world position the same
    /// way ([`LightSpace::world_position`]) so that the lookup agrees with the map.
    pub fn caster(&self, model: Mat4) -> CasterVs {
        CasterVs {
            model,
            light: self.matrix,
        }
    }

    /// `model · (p, 1)` as the shadow pass computes it: the world position to pass to
    /// [`LightSpace::lanes`]. `None` when it leaves [`POSITION_LIMIT`] (the pass then rejects
    /// the triangle).
    #[inline]
    pub fn world_position(model: &Mat4, p: Vec3) -> Option<Vec3> {
        let c = model.transform_point(p)?;
        let v = Vec3 {
            x: c.x,
            y: c.y,
            z: c.z,
        };
        v.within_position_limit().then_some(v)
    }

    /// The three light-space lanes of a world position, to append to a vertex shader's
    /// varyings: `[u, v, d]`, the map column and row as fractions of the map's extent and the
    /// light depth as a fraction of the depth range, each with `2^24` raw = `1.0` (module docs,
    /// "Formats"). Components beyond [`POSITION_LIMIT`] are clamped to it; lanes are clamped to
    /// `[-2^24, 2^25)` raw, so they always satisfy the varying limit and the contract of
    /// `PerspectiveFs` with `HEADROOM <= 5`.
    ///
    /// ```
    /// use fixel::math::{Scalar, Vec3};
    /// use fixel::shade::shadow::LightSpace;
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// // The centre of the bounds is the centre of the map, half-way in depth.
    /// let l = sun.lanes(Vec3::from_f32(0.0, 0.0, 0.0).unwrap());
    /// assert_eq!(l.map(Scalar::to_bits), [1 << 23; 3]);
    /// // One unit along +x is 1/8 of the map's 8-unit extent further right (less the
    /// // extents' widening for rounding, 2^-17·13: 256 raw units).
    /// let l = sun.lanes(Vec3::from_f32(1.0, 0.0, 0.0).unwrap());
    /// assert_eq!(l[0].to_bits(), (1 << 23) + (1 << 21) - 256);
    /// ```
    #[inline]
    pub fn lanes(&self, world: Vec3) -> [Scalar; 3] {
        let lim = 1i64 << 30;
        let (x, y, z) = (
            (world.x.to_bits() as i64).clamp(-lim, lim),
            (world.y.to_bits() as i64).clamp(-lim, lim),
            (world.z.to_bits() as i64).clamp(-lim, lim),
        );
        let m = self.matrix.to_bits();
        // |acc| < 3·2^61 + 2^47 (crate::math): exact in i64.
        let acc = |r: [i32; 4]| {
            r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z + ((r[3] as i64) << 16)
        };
        let lane = |v: i64| {
            // (v + 2^32) / 2^9, rounded; |v| < 2^63 - 2^33, so the sum cannot overflow.
            let l = (v.saturating_add(1 << 32).saturating_add(1 << 8)) >> 9;
            Scalar::from_bits(l.clamp(-(1 << 24), (1 << 25) - 1) as i32)
        };
        [
            lane(acc(m[0])),
            lane(acc(m[1]).saturating_neg()),
            lane(acc(m[2])),
        ]
    }
}

/// `direction` validated and normalised.
fn unit(direction: [f32; 3]) -> Result<[f32; 3], ShadowError> {
    for v in direction {
        to_scalar(v, POSITION_LIMIT)?;
    }
    let l2 = dot3(direction, direction);
    if l2 <= 1.0e-12 {
        return Err(ShadowError::ZeroDirection);
    }
    let l = sqrt_f32(l2);
    Ok(direction.map(|c| c / l))
}

/// The up vector of the light's view for the forward direction `d` (unit).
fn up_for(d: [f32; 3]) -> [f32; 3] {
    if d[1].abs() > 0.9 {
        [0.0, 0.0, -1.0]
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// The view's right and up vectors for the forward direction `d` (unit): up is `+y`, or `-z`
/// when `d` is within about 26° of vertical (`|d.y| > 0.9`).
fn basis(d: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let up = up_for(d);
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let s = cross(d, up);
    let l = sqrt_f32(dot3(s, s));
    let s = s.map(|c| c / l);
    (s, cross(s, d))
}

/// The light for forward `d` from `centre`, with the view-space box `xy = [l, r, b, t]` and
/// forward range `[near, far]` (distances along `d` from the centre), for bounds whose world
/// coordinates are at most `reach` in magnitude.
fn fit(
    d: [f32; 3],
    centre: [f32; 3],
    xy: [f32; 4],
    along: [f32; 2],
    reach: f32,
) -> Result<LightSpace, ShadowError> {
    // The rotation from the origin, so that look_at's forward vector is `d` itself (not the
    // rounded difference of `centre + d` and `centre`): the same right and up vectors as
    // `basis` (s = d x up, u = s x d). Then the translation to the centre.
    let view = Mat4F::look_at([0.0; 3], d, up_for(d))?
        .mul(&Mat4F::translation([-centre[0], -centre[1], -centre[2]])?);
    // Rounding the matrix entries to 2^-17 moves a point of the bounds by up to
    // e = 2^-17·(3·reach + 1) in NDC (module docs): both extents are widened by that much.
    let e = (3.0 * reach + 1.0) / 131072.0;
    let (cx, cy) = (0.5 * (xy[0] + xy[1]), 0.5 * (xy[2] + xy[3]));
    let half = 0.5 * (xy[1] - xy[0]) * (1.0 + e);
    // Depth: the bounds' extent along `d`, at least 1/64 of the x, y extent, widened by 1/64.
    let mid = 0.5 * (along[0] + along[1]);
    let dz = (0.5 * (along[1] - along[0])).max(half / 64.0) * (1.0 + 1.0 / 64.0 + e);
    // View z is -distance along d: the box [-n, -f] in view z is [near, far] along d.
    let ortho = Mat4F::orthographic(
        cx - half,
        cx + half,
        cy - half,
        cy + half,
        mid - dz,
        mid + dz,
    )?;
    let matrix = ortho.mul(&view).to_fixed()?;
    // x, y extent over depth extent, rounded up and inflated by 2^-5 (module docs).
    let ratio = (half / dz) * 65536.0 * (1.0 + 1.0 / 32.0) + 1.0;
    // A normalised component may exceed 1 by an ulp.
    let toward = |c: f32| to_scalar((-c).clamp(-1.0, 1.0), 1.0);
    let toward_light = Vec3 {
        x: toward(d[0])?,
        y: toward(d[1])?,
        z: toward(d[2])?,
    };
    Ok(LightSpace {
        matrix,
        toward_light,
        ratio: ratio as u32,
    })
}
