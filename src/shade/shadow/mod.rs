//! Shadow mapping for a directional light: a depth pass from the light into caller storage,
//! and a per-fragment lookup with a slope-scaled bias and percentage-closer filtering.
//!
//! **Input → output.** [`LightSpace`] is the light's orthographic view-projection, fitted to
//! world-space bounds of every shadow caster and receiver. [`ShadowMap`] renders the casters'
//! depth from the light into `size x size` 16-bit texels (or a band of them) through the
//! ordinary pipeline (clipping, top-left rule, 16-bit depth lanes, `Less` test with writes)
//! with no colour at all. A lit vertex shader appends [`LightSpace::lanes`] (three lanes) to
//! its varyings; the fragment shader, wrapped in
//! [`PerspectiveFs`](crate::shade::perspective::PerspectiveFs) (the lanes are affine in world space,
//! so they need perspective-correct interpolation under the camera), holds the finished map as
//! a [`ShadowView`] (`Copy`, shared texels; [`ShadowMap::into_view`]) and calls
//! [`ShadowView::visibility`], which returns `0..=255`.
//!
//! ```text
//! world p ──LightSpace::lanes──▶ [u, v, d]  (3 varyings, 2^24 raw = the map's extent)
//!     │                                  └─ camera raster, PerspectiveFs ─▶ visibility()
//!     └── CasterVs ─▶ light clip (w = 1) ─▶ pipeline, Depth16, no colour ─▶ map texels
//! ```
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
//! | value | format | range | where |
//! |---|---|---|---|
//! | light matrix | [`Mat4`] Q16.16, last row `(0, 0, 0, 1)` | entries checked by `to_fixed` | [`LightSpace`] |
//! | caster clip position | Q16.16, `w = 1` | `|x|, |y|, |z| <= 1` inside the bounds | [`CasterVs`] |
//! | lanes `u, v, d` | Q16.16 varyings, `2^24` raw (256.0) = the map's extent | `[0, 2^24]` inside the bounds; clamped to `[-2^24, 2^25)` | [`LightSpace::lanes`] |
//! | texel | `u16`, [`Depth16`] stored value | `[1, 65534]`; `65535` = nothing drawn | [`ShadowMap`] |
//! | fragment depth `F` | `i64`, Depth16 lane units (`2^-16` texel units) | `|F| < 2^39` | [`ShadowMap::visibility`] |
//! | bias | `u64`, Depth16 lane units | `< 2^62` | [`ShadowMap::depth_bias`] |
//!
//! - **Lanes.** `M·(p, 1)` is accumulated exactly in `i64` (`acc`, Q32.32 NDC; `|acc| < 2^63`
//!   by the proof in [`crate::math`], positions clamped to [`crate::math::POSITION_LIMIT`]).
//!   `u = (acc_x + 2^32) >> 9`, `v = (2^32 - acc_y) >> 9`, `d = (acc_z + 2^32) >> 9`, rounded:
//!   `(ndc + 1)/2` (or `(1 - ndc)/2` for rows, which grow downwards) with 24 fraction bits. At
//!   most `2^25` raw, the lanes keep the contract of `PerspectiveFs` with `HEADROOM <= 5`
//!   (`|a| < 2^(30 - HEADROOM)` raw) and the varying limit.
//! - **Texel position** in `1/256` texel: `x8 = (u · size) >> 16`; `|u| <= 2^30` after the
//!   lookup's clamp and `size <= 2^12`, so the product is below `2^42`.
//! - **Fragment depth**, as the pipeline's [`Depth16`] lane would hold it:
//!   `F = 2^16 + (d · (2^32 - 3·2^16)) >> 24` (`|d| <= 2^30`: product below `2^62`).
//! - **Compare.** A texel `t` stores `floor(Z / 2^16)` of the nearest caster's depth lane `Z`
//!   at its centre, so `Z < (t + 1)·2^16`. The tap is lit when `t == 65535` (nothing drawn)
//!   or `F - bias < (t + 1)·2^16`. A caster shadows the fragment only when it is nearer than
//!   `F - bias`; a surface compared with itself is lit whenever `bias` exceeds the depth
//!   difference between the sample point and the tap centre (below).
//!
//! # The bias
//!
//! In Depth16 lane units (`2^16` = one texel depth unit, `65533` units = the depth range):
//!
//! ```text
//! bias = constant · 2^8  +  (slope_k · TAN[c] · REACH) >> 16
//! slope_k = min(slope_unit · slope >> 8, 2^40)
//! slope_unit = ceil((2^32 - 3·2^16) · ratio / size),  ratio = xy extent / depth extent (Q16.16, rounded up, + 2^-5)
//! TAN[c] = ceil(256 · tan(acos(i / 256))), i = floor(256 · c), at most 8.0 (2048): an upper bound of tan θ
//! REACH = ceil(256 · √2 · (k + 1/32)): k = 0.5 nearest, 1 for 2x2, 1.5 for 3x3
//! ```
//!
//! `c = n·l` (geometric normal, unit vector toward the light). A receiver plane at angle `θ`
//! to the light changes its light depth by `tan θ · slope_unit` lane units per texel, and a
//! tap's centre is at most `√2·k` texels from the sample point; `1/32` texel covers the
//! rounding of caster vertices to Q16.16 (`size · 2^-18 <= 1/64` texel) and snapping
//! (`2^-9`). The `constant` (`ShadowBias::constant`, in `1/256` depth unit) covers the rest:
//! the truncation of a caster vertex's depth to Q16.16 (a quarter unit), the rasterizer's
//! plane error (below `0.07` unit on a 4096 map) and the camera-side interpolation of the
//! lanes: `tests/suite/shade/shadow.rs` measures the depth lane against the depth its own `u, v` lanes
//! give on the receiver plane at every pixel, at most 0.24 unit (a view across the floor, `w`
//! from 0.5 to 6 over one triangle). Defaults: `constant` 4 units, `slope` 1.0
//! ([`ShadowBias::DEFAULT`]). The slope term is tight: with 7/8 of it the dense floor grid of
//! `tests/suite/shade/shadow.rs` shows acne (3x3 filter, light 20° from vertical). A fragment with `c <= 0` faces away from the light and gets
//! visibility 0. Grazing receivers (`c < 0.125`) get the `tan = 8` bias: more peter-panning,
//! on surfaces that Lambert shading leaves nearly dark anyway.
//!
//! Bit budget: `slope_unit <= 2^32 · 2^6 · 1.04 < 2^39` (ratio at most 64 by construction);
//! `slope <= 2^16` (clamped) so `slope_unit · slope < 2^55`; `slope_k <= 2^40`,
//! `TAN <= 2^11`, `REACH < 2^10`: the product is below `2^61`, the constant term below `2^40`.
//!
//! # Culling in the shadow pass
//!
//! [`ShadowMap::draw`] takes a [`CullMode`]. `CullMode::None` (the recommendation) stores the
//! nearest surface whatever its facing and works with open geometry (a single quad, a floor),
//! relying on the bias against acne. `CullMode::Front` stores only surfaces facing away from
//! the light: lit surfaces of closed meshes then never compare against themselves (no acne
//! there even without bias), but open casters facing the light cast no shadow at all.
//!
//! # RAM, and rendering in bands
//!
//! | map | full map | band of 16 rows |
//! |---|---:|---:|
//! | 64² | 8 KB | 2 KB |
//! | 128² | 32 KB | 4 KB |
//! | 256² | **128 KB** | 8 KB |
//! | 512² | 512 KB | 16 KB |
//!
//! A full map is `2 · size²` bytes: at 256² it does not fit a 64 KB MCU beside the frame's
//! tile buffers. The colour slice of the pass is `()` (zero bytes) and the pass needs no
//! storage besides the texels and the pipeline's usual stack; [`ShadowMap`] itself is 160
//! bytes on a 64-bit host, [`LightSpace`] 80, [`ShadowView`] 40. The options, in order of
//! preference:
//!
//! 1. a smaller map (128² = 32 KB): shadows at half the resolution, same cost per frame;
//! 2. a **band** of the map ([`ShadowMap::banded`], `2 · size · rows` bytes): the pass runs
//!    once per band ([`ShadowMap::set_band`]) and draws every caster again (geometry cost ×
//!    bands; the texel work in total is unchanged). A band's texels are the same bits as the
//!    full map's rows (tested). The lookup reads only the band and treats other rows as lit,
//!    so for each screen tile the caller renders the band holding the map rows its receivers
//!    project to ([`ShadowView::rows_for`] adds the filter's reach), then draws that tile: one
//!    shadow pass per screen tile, and the band must be tall enough for the rows any one tile
//!    needs (rows beyond it read as lit). That pays when screen tiles project onto few map
//!    rows (a light across the screen's rows); a light whose rows span the whole map in every
//!    tile gains nothing.
//! 3. 8-bit depth (half the RAM) would need a `Depth8` format in [`crate::pipeline::depth`]; at 255
//!    levels over the depth range its constant bias is at least one level, i.e. `1/255` of
//!    the depth range. Not implemented.

use crate::math::POSITION_LIMIT;
use crate::math::{sqrt_f32, to_scalar, FloatError, Mat4, Mat4F, MatrixError, Scalar, Vec3, Vec4};
use crate::mesh::{Mesh, VertexAttributes};
use crate::pipeline::assemble::draw;
use crate::pipeline::raster::TileView;
use crate::pipeline::viewport::MAX_SCREEN_SIZE;
use crate::pipeline::CullMode;
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::pipeline::{Depth16, Stats};
use crate::pipeline::{DepthState, DepthTest};
use crate::pipeline::{OnTheFly, RenderState, VertexSource};
use crate::pipeline::{SubPixelBits, Viewport};
use core::ops::Range;

/// Largest admitted half extent of the light's orthographic box, in world units (module docs).
pub const MAX_HALF_EXTENT: f32 = 1024.0;

/// The texel value of "nothing drawn" (the clear value; always lit).
pub const CLEAR: u16 = u16::MAX;

/// Raw lane value of the map's whole extent: `2^24` (256.0 in Q16.16).
pub const LANE_EXTENT: i32 = 1 << 24;

/// Why a light or a shadow map could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadowError {
    /// An `f32` input was NaN, infinite or outside the admitted range.
    Float(FloatError),
    /// The light matrix has an entry outside Q16.16 (bounds too small for their distance
    /// from the origin).
    Matrix(MatrixError),
    /// The light direction is zero (or too short to normalise).
    ZeroDirection,
    /// The bounds are empty (radius `<= 0`, a box with `min > max` or of zero size) or their
    /// half extent exceeds [`MAX_HALF_EXTENT`].
    Bounds,
    /// The map size is 0 or above 4096.
    MapSize,
    /// The band has zero rows, more rows than the map, or starts outside it.
    Band,
    /// The texel storage is smaller than the map (or band).
    StorageTooSmall {
        /// Texels needed.
        needed: usize,
        /// Texels given.
        given: usize,
    },
}

impl From<FloatError> for ShadowError {
    fn from(e: FloatError) -> Self {
        ShadowError::Float(e)
    }
}

impl From<MatrixError> for ShadowError {
    fn from(e: MatrixError) -> Self {
        ShadowError::Matrix(e)
    }
}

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
    ratio: u32,
}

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

/// The shadow pass's vertex shader: `light · (model · p)`, the world position rounded to
/// Q16.16 in between exactly as [`LightSpace::world_position`] does. No varyings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CasterVs {
    /// Model-to-world matrix (affine).
    pub model: Mat4,
    /// The light's view-projection ([`LightSpace::matrix`]).
    pub light: Mat4,
}

impl VertexShader<0> for CasterVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<0>> {
        let world = LightSpace::world_position(&self.model, v.position)?;
        let position: Vec4 = self.light.transform_point(world)?;
        Some(ClipVertex {
            position,
            varyings: [],
        })
    }
}

/// The depth-only fragment shader of the pass: colour type `()`, never discards, shades
/// nothing.
#[derive(Debug, Clone, Copy)]
struct DepthOnly;

impl<const N: usize> FragmentShader<N, ()> for DepthOnly {
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, _: &[Scalar; N]) -> Option<()> {
        Some(())
    }
    #[inline(always)]
    fn shade_span(&self, _: &mut [()], _: [Scalar; N], _: [Scalar; N]) {}
}

/// Work done by shadow passes (summed over the draws since the last clear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShadowStats {
    /// Triangles read from index buffers.
    pub triangles_in: u32,
    /// Triangles (or clipped pieces) set up and rasterized.
    pub triangles_rasterized: u32,
    /// Covered texel centres that were depth-tested.
    pub texels_tested: u32,
    /// Depth writes (a texel overwritten by a nearer caster counts each time).
    pub texels_written: u32,
}

impl ShadowStats {
    fn add(&mut self, o: &ShadowStats) {
        self.triangles_in = self.triangles_in.saturating_add(o.triangles_in);
        self.triangles_rasterized = self
            .triangles_rasterized
            .saturating_add(o.triangles_rasterized);
        self.texels_tested = self.texels_tested.saturating_add(o.texels_tested);
        self.texels_written = self.texels_written.saturating_add(o.texels_written);
    }
}

/// The depth bias of the lookup (module docs, "The bias").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowBias {
    /// Constant term in `1/256` of a texel depth unit (`65533` units = the depth range).
    pub constant: u32,
    /// Factor of the slope term in `1/256` (256 = the geometric bound); clamped to `2^16`.
    pub slope: u32,
}

impl ShadowBias {
    /// 4 depth units and the geometric slope bound.
    pub const DEFAULT: ShadowBias = ShadowBias {
        constant: 4 << 8,
        slope: 256,
    };
    /// No bias at all (acne: for tests and comparisons).
    pub const NONE: ShadowBias = ShadowBias {
        constant: 0,
        slope: 0,
    };
}

impl Default for ShadowBias {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `ceil(sqrt(x))` for `x < 2^34`, in a `const fn`.
const fn ceil_sqrt(x: u64) -> u64 {
    // Bisection on [0, 2^17]: r·r < 2^34 + ... fits u64.
    let (mut lo, mut hi) = (0u64, 1u64 << 17);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if mid * mid >= x {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// `TAN[i] = min(ceil(256 · tan(acos(i/256))), 2048)`: Q8.8 upper bounds of `tan θ` for
/// `cos θ` in `[i/256, (i+1)/256)` (`tan` decreases with the cosine); `i = 256` is `cos θ = 1`.
/// `tan(acos(c)) = sqrt(1 - c²)/c`, so `256 · tan = sqrt(2^16 · (2^16 - i²)) / i`.
static TAN: [u16; 257] = {
    let mut t = [0u16; 257];
    let mut i = 0u64;
    while i <= 256 {
        t[i as usize] = if i == 0 {
            TAN_MAX
        } else {
            let s = ceil_sqrt((1 << 16) * ((1 << 16) - i * i));
            let v = s.div_ceil(i);
            if v > TAN_MAX as u64 {
                TAN_MAX
            } else {
                v as u16
            }
        };
        i += 1;
    }
    t
};

/// The largest `tan θ` the bias uses, 8.0 in Q8.8 (`cos θ` about 0.124).
const TAN_MAX: u16 = 8 << 8;

/// A percentage-closer filter, chosen by type so that the lookup does not branch on it.
pub trait ShadowFilter {
    /// `ceil(256 · √2 · (k + 1/32))`, `k` the largest per-axis distance in texels between the
    /// sample point and a tap's texel centre: the slope bias' lever (module docs).
    const REACH_Q8: u64;
    /// Texel rows the filter reads above and below the sample's nearest row.
    const ROWS_AROUND: u32;
    /// Visibility `0..=255` at the sample point `(x8, y8)` (in `1/256` texel, from the map's
    /// top-left corner); `lit(i, j)` tells whether texel `(i, j)` lets the light through.
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8;
}

/// No filtering: the nearest texel (visibility 0 or 255).
#[derive(Debug, Clone, Copy, Default)]
pub struct Nearest;

/// 2x2 percentage-closer filtering, bilinearly weighted (8-bit weights): a smooth penumbra one
/// texel wide.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pcf2x2;

/// 3x3 percentage-closer filtering around the nearest texel, equal weights (10 levels).
#[derive(Debug, Clone, Copy, Default)]
pub struct Pcf3x3;

impl ShadowFilter for Nearest {
    const REACH_Q8: u64 = 193;
    const ROWS_AROUND: u32 = 0;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        if lit(x8 >> 8, y8 >> 8) {
            255
        } else {
            0
        }
    }
}

impl ShadowFilter for Pcf2x2 {
    const REACH_Q8: u64 = 374;
    const ROWS_AROUND: u32 = 1;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        // The four texels whose centres surround the sample point.
        let (x, y) = (x8 - 128, y8 - 128);
        let (i, j) = (x >> 8, y >> 8);
        let (fx, fy) = ((x & 255) as u32, (y & 255) as u32);
        let w = |b: bool, w: u32| if b { w } else { 0 };
        // Weights sum to 2^16.
        let acc = w(lit(i, j), (256 - fx) * (256 - fy))
            + w(lit(i + 1, j), fx * (256 - fy))
            + w(lit(i, j + 1), (256 - fx) * fy)
            + w(lit(i + 1, j + 1), fx * fy);
        ((acc * 255 + (1 << 15)) >> 16) as u8
    }
}

/// `round(255 · k / 9)`.
const NINTHS: [u8; 10] = [0, 28, 57, 85, 113, 142, 170, 198, 227, 255];

impl ShadowFilter for Pcf3x3 {
    const REACH_Q8: u64 = 555;
    const ROWS_AROUND: u32 = 1;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        let (i, j) = (x8 >> 8, y8 >> 8);
        let mut n = 0usize;
        for dj in -1..=1 {
            for di in -1..=1 {
                n += lit(i + di, j + dj) as usize;
            }
        }
        NINTHS[n.min(9)]
    }
}

/// A shadow map over caller-provided texels: the whole `size x size` map, or a band of its
/// rows ([`ShadowMap::banded`]).
///
/// ```
/// use fixel::math::{Mat4, Scalar, Vec3};
/// use fixel::mesh::{Indices, Mesh};
/// use fixel::pipeline::CullMode;
/// use fixel::shade::shadow::{LightSpace, Nearest, Pcf2x2, ShadowMap};
///
/// // A unit quad at height 1 facing up, lit from above; bounds: a sphere of radius 4.
/// static QUAD: [Vec3; 4] = [
///     Vec3::from_bits(-1 << 15, 1 << 16, 1 << 15),
///     Vec3::from_bits(1 << 15, 1 << 16, 1 << 15),
///     Vec3::from_bits(1 << 15, 1 << 16, -(1 << 15)),
///     Vec3::from_bits(-1 << 15, 1 << 16, -(1 << 15)),
/// ];
/// static TRI: [[u16; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
/// let occluder = Mesh::new(&QUAD, Indices::U16(&TRI)).unwrap();
/// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
/// let mut texels = [0u16; 64 * 64]; // 8 KB
/// let mut map = ShadowMap::new(&mut texels, 64, sun).unwrap();
/// let stats = map.draw(&occluder, &sun.caster(Mat4::IDENTITY), CullMode::None);
/// // The quad spans 1/8 of the map's 8-unit extent each way: 8 x 8 texel centres.
/// assert_eq!(stats.texels_written, 64);
///
/// let up = Scalar::ONE; // n·l of a floor facing the light
/// let under = sun.lanes(Vec3::from_f32(0.0, 0.0, 0.0).unwrap());
/// let beside = sun.lanes(Vec3::from_f32(2.0, 0.0, 0.0).unwrap());
/// assert_eq!(map.visibility::<Nearest>(&under, up), 0);
/// // The pass is over: a shared, `Copy` view for fragment shaders.
/// let view = map.into_view();
/// assert_eq!(view.visibility::<Pcf2x2>(&beside, up), 255);
/// ```
pub struct ShadowMap<'a> {
    texels: &'a mut [u16],
    light: LightSpace,
    viewport: Viewport,
    size: u32,
    row0: u32,
    /// Rows of storage (the band height); the band is `row0 .. min(row0 + rows, size)`.
    rows: u32,
    /// Depth16 lane units per texel per unit of `tan θ` (module docs, "The bias").
    slope_unit: u64,
    bias: ShadowBias,
    /// `min(slope_unit · bias.slope >> 8, 2^40)`.
    slope_k: u64,
    stats: ShadowStats,
}

impl<'a> ShadowMap<'a> {
    /// A full `size x size` map (`1 <= size <= 4096`) over `texels` (at least `size²`),
    /// cleared, with the default bias.
    pub fn new(texels: &'a mut [u16], size: u32, light: LightSpace) -> Result<Self, ShadowError> {
        Self::banded(texels, size, size, light)
    }

    /// A band of `rows` map rows (`1 <= rows <= size`) over `texels` (at least `size · rows`),
    /// starting at row 0 and cleared; move it with [`ShadowMap::set_band`].
    ///
    /// ```
    /// use fixel::shade::shadow::{LightSpace, ShadowError, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 256 * 16]; // 8 KB for a 256x256 map, 16 rows at a time
    /// let mut band = ShadowMap::banded(&mut texels, 256, 16, sun).unwrap();
    /// band.set_band(240).unwrap();
    /// assert_eq!(band.band(), 240..256);
    /// assert_eq!(band.set_band(256).err(), Some(ShadowError::Band));
    /// ```
    pub fn banded(
        texels: &'a mut [u16],
        size: u32,
        rows: u32,
        light: LightSpace,
    ) -> Result<Self, ShadowError> {
        if size == 0 || size > MAX_SCREEN_SIZE {
            return Err(ShadowError::MapSize);
        }
        if rows == 0 || rows > size {
            return Err(ShadowError::Band);
        }
        let needed = (size * rows) as usize;
        if texels.len() < needed {
            return Err(ShadowError::StorageTooSmall {
                needed,
                given: texels.len(),
            });
        }
        let viewport =
            Viewport::new(size, size, SubPixelBits::DEFAULT).ok_or(ShadowError::MapSize)?;
        // (2^32 - 3·2^16) · ratio < 2^32 · 2^23: fits u64.
        let slope_unit =
            ((((1u64 << 32) - 3 * (1 << 16)) * light.ratio as u64) >> 16).div_ceil(size as u64);
        let mut map = ShadowMap {
            texels: &mut texels[..needed],
            light,
            viewport,
            size,
            row0: 0,
            rows,
            slope_unit,
            bias: ShadowBias::DEFAULT,
            slope_k: 0,
            stats: ShadowStats::default(),
        };
        map.set_bias(ShadowBias::DEFAULT);
        map.clear();
        Ok(map)
    }

    /// Sets the lookup's bias (`slope` is clamped to `2^16`).
    pub fn set_bias(&mut self, bias: ShadowBias) {
        let slope = bias.slope.min(1 << 16);
        self.bias = ShadowBias { slope, ..bias };
        self.slope_k = (self.slope_unit.saturating_mul(slope as u64) >> 8).min(1 << 40);
    }

    /// The lookup's bias.
    pub fn bias(&self) -> ShadowBias {
        self.bias
    }

    /// Clears the band to [`CLEAR`] and resets the statistics.
    pub fn clear(&mut self) {
        self.texels.fill(CLEAR);
        self.stats = ShadowStats::default();
    }

    /// Moves the band to start at map row `row0` (`< size`) and clears it and the statistics;
    /// the last band of a map may be cut short ([`ShadowMap::band`]).
    pub fn set_band(&mut self, row0: u32) -> Result<(), ShadowError> {
        if row0 >= self.size {
            return Err(ShadowError::Band);
        }
        self.row0 = row0;
        self.clear();
        Ok(())
    }

    /// The map rows held: `row0 .. min(row0 + rows, size)`.
    pub fn band(&self) -> Range<u32> {
        self.row0..(self.row0 + self.rows).min(self.size)
    }

    /// Map side in texels.
    pub fn size(&self) -> u32 {
        self.size
    }

    /// The light.
    pub fn light(&self) -> &LightSpace {
        &self.light
    }

    /// The band's texels, row-major from its first row (`size` per row).
    pub fn texels(&self) -> &[u16] {
        let n = (self.band().len() as u32 * self.size) as usize;
        &self.texels[..n.min(self.texels.len())]
    }

    /// Work done since the last clear.
    pub fn stats(&self) -> &ShadowStats {
        &self.stats
    }

    /// The viewport of the shadow pass (`size x size`, 8 sub-pixel bits), e.g. for a
    /// [`ShadedMesh`](crate::pipeline::ShadedMesh) drawn with [`ShadowMap::draw_source`].
    pub fn viewport(&self) -> &Viewport {
        &self.viewport
    }

    /// Draws `mesh` into the band with `vs` (which must output light clip coordinates, e.g.
    /// [`LightSpace::caster`]): depth only, `Less` test with writes, face culling `cull`
    /// (module docs). Returns this draw's work, also added to [`ShadowMap::stats`].
    pub fn draw<const N: usize, VS: VertexShader<N>>(
        &mut self,
        mesh: &Mesh<'_>,
        vs: &VS,
        cull: CullMode,
    ) -> ShadowStats {
        self.draw_source(&OnTheFly { mesh, shader: vs }, cull)
    }

    /// [`ShadowMap::draw`] from any vertex source.
    pub fn draw_source<const N: usize, S: VertexSource<N>>(
        &mut self,
        src: &S,
        cull: CullMode,
    ) -> ShadowStats {
        let band = self.band();
        let n = (band.len() as u32 * self.size) as usize;
        // Zero-sized colour: the slice takes no memory whatever its length.
        let mut units = [(); (MAX_SCREEN_SIZE * MAX_SCREEN_SIZE) as usize];
        let (Some(color), Some(depth)) = (units.get_mut(..n), self.texels.get_mut(..n)) else {
            return ShadowStats::default();
        };
        let mut view = TileView {
            color,
            depth,
            x0: 0,
            y0: band.start as i32,
            x1: self.size as i32,
            y1: band.end as i32,
        };
        let state = RenderState {
            cull,
            depth: DepthState {
                test: DepthTest::Less,
                write: true,
            },
        };
        let mut stats = Stats::default();
        draw::<N, Depth16, S, DepthOnly, ()>(
            &self.viewport,
            &mut view,
            src,
            &DepthOnly,
            &state,
            &mut stats,
        );
        let s = ShadowStats {
            triangles_in: stats.triangles_in,
            triangles_rasterized: stats.triangles_rasterized,
            texels_tested: stats.fragments_tested,
            texels_written: stats.fragments_passed,
        };
        self.stats.add(&s);
        s
    }

    /// The lookup's view of the map ([`ShadowView`]).
    #[inline(always)]
    pub fn view(&self) -> ShadowView<'_> {
        self.view_parts(&*self.texels)
    }

    /// Ends the shadow pass: the map becomes a [`ShadowView`] that borrows the texels for
    /// `'a` (shared), `Copy`, for fragment shaders.
    pub fn into_view(self) -> ShadowView<'a> {
        let parts = self.view_parts(&[]);
        let n = (parts.rows * parts.size) as usize;
        let texels: &'a [u16] = self.texels;
        ShadowView {
            texels: &texels[..n.min(texels.len())],
            ..parts
        }
    }

    fn view_parts<'s>(&self, texels: &'s [u16]) -> ShadowView<'s> {
        let band = self.band();
        let n = (band.len() as u32 * self.size) as usize;
        ShadowView {
            texels: &texels[..n.min(texels.len())],
            size: self.size,
            row0: band.start,
            rows: band.len() as u32,
            constant: self.bias.constant,
            slope_k: self.slope_k,
        }
    }

    /// [`ShadowView::texel`].
    #[inline]
    pub fn texel(&self, i: i64, j: i64) -> u16 {
        self.view().texel(i, j)
    }

    /// [`ShadowView::depth_bias`].
    #[inline]
    pub fn depth_bias<F: ShadowFilter>(&self, n_dot_l: Scalar) -> u64 {
        self.view().depth_bias::<F>(n_dot_l)
    }

    /// [`ShadowView::visibility`].
    #[inline]
    pub fn visibility<F: ShadowFilter>(&self, lanes: &[Scalar; 3], n_dot_l: Scalar) -> u8 {
        self.view().visibility::<F>(lanes, n_dot_l)
    }

    /// [`ShadowView::rows_for`].
    pub fn rows_for<F: ShadowFilter>(&self, v_min: Scalar, v_max: Scalar) -> Range<u32> {
        self.view().rows_for::<F>(v_min, v_max)
    }
}

/// What the lookup needs of a [`ShadowMap`]: its texels (shared), the band and the bias.
/// `Copy` (32 bytes on a 32-bit target), so a fragment shader can hold one by value; from
/// [`ShadowMap::view`] or, after the pass, [`ShadowMap::into_view`].
#[derive(Debug, Clone, Copy)]
pub struct ShadowView<'a> {
    /// The band's texels, `rows` rows of `size`.
    texels: &'a [u16],
    size: u32,
    row0: u32,
    rows: u32,
    constant: u32,
    slope_k: u64,
}

impl ShadowView<'_> {
    /// The stored texel at map column `i`, row `j`; [`CLEAR`] outside the map or the band.
    #[inline(always)]
    pub fn texel(&self, i: i64, j: i64) -> u16 {
        let (size, rows) = (self.size as u64, self.rows as u64);
        let (x, y) = (i as u64, j.wrapping_sub(self.row0 as i64) as u64);
        // Negative values wrap to huge unsigned ones, so one comparison per axis.
        if x >= size || y >= rows {
            return CLEAR;
        }
        self.texels
            .get((y * size + x) as usize)
            .copied()
            .unwrap_or(CLEAR)
    }

    /// The bias the lookup with filter `F` applies at `n_dot_l` (module docs, "The bias"), in
    /// Depth16 lane units (`2^16` = one texel depth unit).
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::shadow::{LightSpace, Nearest, Pcf3x3, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 64 * 64];
    /// let map = ShadowMap::new(&mut texels, 64, sun).unwrap();
    /// // Facing the light: the constant alone, 4 units.
    /// let view = map.view();
    /// assert_eq!(view.depth_bias::<Nearest>(Scalar::ONE), 4 << 16);
    /// // Wider filters and steeper receivers need more.
    /// let half = Scalar::from_num(0.5);
    /// assert!(view.depth_bias::<Pcf3x3>(half) > view.depth_bias::<Nearest>(half));
    /// ```
    #[inline(always)]
    pub fn depth_bias<F: ShadowFilter>(&self, n_dot_l: Scalar) -> u64 {
        let i = (n_dot_l.to_bits().clamp(0, 1 << 16) >> 8) as usize;
        let tan = TAN.get(i).copied().unwrap_or(TAN_MAX) as u64;
        ((self.constant as u64) << 8) + ((self.slope_k * tan * F::REACH_Q8) >> 16)
    }

    /// Visibility of the light at a fragment, `0` (shadowed) to `255` (lit), with filter `F`.
    ///
    /// `lanes` are the fragment's [`LightSpace::lanes`], interpolated (perspective-correct);
    /// `n_dot_l` is the cosine between the surface's geometric normal and
    /// [`LightSpace::toward_light`] (it scales the bias; pass `Scalar::ONE` when unknown and
    /// raise [`ShadowBias::constant`] instead). `n_dot_l <= 0` returns 0: the surface faces
    /// away from the light. Points outside the map, outside the band, or over texels where
    /// nothing was drawn are lit. Never panics, for any input.
    #[inline]
    pub fn visibility<F: ShadowFilter>(&self, lanes: &[Scalar; 3], n_dot_l: Scalar) -> u8 {
        if n_dot_l.to_bits() <= 0 {
            return 0;
        }
        let lim = 1i64 << 30;
        let [u, v, d] = lanes.map(|l| (l.to_bits() as i64).clamp(-lim, lim));
        let size = self.size as i64;
        // |u|, |v| <= 2^30, size <= 2^12: below 2^42.
        let (x8, y8) = ((u * size) >> 16, (v * size) >> 16);
        // As a Depth16 lane: 2^16 + d·(2^32 - 3·2^16) / 2^24; |d·2^32| <= 2^62.
        let f = (1i64 << 16) + ((d * ((1i64 << 32) - 3 * (1 << 16))) >> 24);
        // bias < 2^62 (module docs), f > -2^39: no overflow.
        let threshold = f - self.depth_bias::<F>(n_dot_l) as i64;
        F::filter(x8, y8, |i, j| {
            let t = self.texel(i, j);
            t == CLEAR || threshold < ((t as i64 + 1) << 16)
        })
    }

    /// The map rows that lookups with filter `F` read for fragments whose `v` lane lies in
    /// `v_min ..= v_max`, cut to the map: the band to render for those fragments.
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::shadow::{LightSpace, Nearest, Pcf3x3, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 64 * 64];
    /// let map = ShadowMap::new(&mut texels, 64, sun).unwrap();
    /// let (a, b) = (Scalar::from_bits(1 << 22), Scalar::from_bits(1 << 23)); // 1/4 .. 1/2
    /// assert_eq!(map.view().rows_for::<Nearest>(a, b), 16..33);
    /// assert_eq!(map.view().rows_for::<Pcf3x3>(a, b), 15..34);
    /// ```
    pub fn rows_for<F: ShadowFilter>(&self, v_min: Scalar, v_max: Scalar) -> Range<u32> {
        let lim = 1i64 << 30;
        let size = self.size as i64;
        let row = |v: Scalar| ((v.to_bits() as i64).clamp(-lim, lim) * size) >> 24;
        let around = F::ROWS_AROUND as i64;
        let lo = (row(v_min) - around).clamp(0, size);
        let hi = (row(v_max) + around + 1).clamp(0, size);
        lo as u32..hi.max(lo) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tan_table_is_a_tight_upper_bound() {
        for (i, &t) in TAN.iter().enumerate() {
            let c = i as f64 / 256.0;
            let exact = if i == 0 {
                f64::INFINITY
            } else {
                (1.0 - c * c).sqrt() / c
            };
            let q = t as f64 / 256.0;
            if exact >= 8.0 {
                assert_eq!(t, TAN_MAX, "{i}");
            } else {
                assert!(
                    q >= exact && q <= exact + 2.0 / 256.0,
                    "{i}: {q} vs {exact}"
                );
            }
            if i > 0 {
                assert!(t <= TAN[i - 1]);
            }
        }
        assert_eq!(TAN[256], 0);
        // cos 60° = 0.5: tan = √3 = 1.7320508 → ceil(443.4) = 444.
        assert_eq!(TAN[128], 444);
    }

    #[test]
    fn reach_constants_follow_their_formula() {
        let reach = |k: f64| (256.0 * 2f64.sqrt() * (k + 1.0 / 32.0)).ceil() as u64;
        assert_eq!(Nearest::REACH_Q8, reach(0.5));
        assert_eq!(Pcf2x2::REACH_Q8, reach(1.0));
        assert_eq!(Pcf3x3::REACH_Q8, reach(1.5));
        for (k, v) in NINTHS.iter().enumerate() {
            assert_eq!(*v as f64, (255.0 * k as f64 / 9.0).round());
        }
    }

    #[test]
    fn ceil_sqrt_is_exact() {
        for x in (0..5000u64).chain([(1 << 32) - 1, 1 << 32, (1 << 34) - 1]) {
            let r = ceil_sqrt(x);
            assert!(r * r >= x && (r == 0 || (r - 1) * (r - 1) < x), "{x}");
        }
    }
}
