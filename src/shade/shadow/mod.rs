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
//! | file | what |
//! |---|---|
//! | [`light_space`] | [`LightSpace`]: the light's orthographic view fitted to the bounds, the light-space lanes |
//! | [`pass`] | [`ShadowMap`], [`CasterVs`]: the caster pass into caller texels, bands, RAM |
//! | [`filter`] | [`ShadowBias`], [`ShadowFilter`] and its filters [`SingleTap`], [`Pcf2x2`], [`Pcf3x3`] |
//! | [`view`] | [`ShadowView`]: the lookup, its depth compare and visibility |
//!
//! Every item is re-exported here (`fixel::shade::shadow::ShadowMap`).
//!
//! # Formats
//!
//! | value | format | range | where |
//! |---|---|---|---|
//! | light matrix | [`Mat4`] Q16.16, last row `(0, 0, 0, 1)` | entries checked by `to_fixed` | [`LightSpace`] |
//! | caster clip position | Q16.16, `w = 1` | `|x|, |y|, |z| <= 1` inside the bounds | [`CasterVs`] |
//! | lanes `u, v, d` | Q16.16 varyings, `2^24` raw (256.0) = the map's extent | `[0, 2^24]` inside the bounds; clamped to `[-2^24, 2^25)` | [`LightSpace::lanes`] |
//! | texel | `u16`, [`Depth16`] stored value | `[1, 65534]`; `65535` = nothing drawn | [`ShadowMap`] |
//! | fragment depth `F` | `i64`, Depth16 lane units (`2^-16` texel units) | `|F| < 2^39` | [`ShadowView::visibility`] |
//! | bias | `u64`, Depth16 lane units | `< 2^62` | [`ShadowView::depth_bias`] |
//!
//! Each file states the bit budget of its part.

pub mod filter;
pub mod light_space;
pub mod pass;
pub mod view;

pub use filter::{Pcf2x2, Pcf3x3, ShadowBias, ShadowFilter, SingleTap};
pub use light_space::{LightSpace, MAX_HALF_EXTENT};
pub use pass::{CasterVs, ShadowMap, ShadowStats};
pub use view::ShadowView;

use crate::math::{FloatError, MatrixError};
#[cfg(doc)]
use crate::{math::Mat4, pipeline::Depth16};

/// The texel value of "nothing drawn" (the clear value; always lit).
pub const CLEAR: u16 = u16::MAX;

/// Raw lane value of the map's whole extent: `2^24` (256.0 in Q16.16).
pub const LANE_EXTENT: i32 = 1 << 24;

/// Why a light or a shadow map could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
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

impl core::fmt::Display for ShadowError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ShadowError::Float(e) => write!(f, "a shadow light parameter is unusable: {e}"),
            ShadowError::Matrix(e) => write!(
                f,
                "the light matrix does not fit Q16.16 (bounds too small for their distance \
                 from the origin): {e}"
            ),
            ShadowError::ZeroDirection => f.write_str("the shadow light's direction is zero"),
            ShadowError::Bounds => write!(
                f,
                "the shadow bounds are empty or their half extent exceeds {MAX_HALF_EXTENT}"
            ),
            ShadowError::MapSize => f.write_str("the shadow map size must be 1..=4096"),
            ShadowError::Band => f.write_str(
                "the shadow band has zero rows, more rows than the map, or starts outside it",
            ),
            ShadowError::StorageTooSmall { needed, given } => write!(
                f,
                "{given} shadow texels given, the map (or band) needs {needed}"
            ),
        }
    }
}

impl core::error::Error for ShadowError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            ShadowError::Float(e) => Some(e),
            ShadowError::Matrix(e) => Some(e),
            _ => None,
        }
    }
}
