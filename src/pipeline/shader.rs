//! The programmable stages' interface: the vertex-shader and fragment-shader traits the
//! pipeline calls (the shipped shaders are in [`crate::shade`]).
//!
//! **Input → output.** A [`VertexShader`] turns one mesh vertex into a [`ClipVertex`]: a
//! clip-space position and `N` varyings. A [`FragmentShader`] turns the `N` varyings
//! interpolated at a pixel centre into a colour, or `None` to discard the fragment.
//!
//! **Varyings** are Q16.16 lanes ([`Scalar`]); `N` is a const generic, so a shader that needs
//! no attribute (`N = 0`) pays for no interpolation, no clipping of attributes and no
//! per-pixel stepping: the lanes are arrays of length zero.
//!
//! **Numeric invariant.** Varying values must satisfy `|v| <= 2^14`
//! ([`VARYING_LIMIT_BITS`](crate::math::VARYING_LIMIT_BITS)):
//! the rasterizer steps lanes in `i32` and proves (see [`crate::pipeline::raster`]) that the values it
//! hands to a fragment shader are within `2^-1` of the vertex range, far from the `2^15`
//! edge of the format. The shipped shaders keep colours in `0..=255`.

use crate::math::{ClipPosition, Scalar};
use crate::mesh::VertexAttributes;

/// A vertex after the vertex shader: clip position and `N` varyings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClipVertex<const N: usize> {
    /// Homogeneous clip-space position (OpenGL convention, visible when `-w <= x, y, z <= w`),
    /// Q32.32 ([`ClipPosition`]).
    pub position: ClipPosition,
    /// Attributes to interpolate.
    pub varyings: [Scalar; N],
}

impl<const N: usize> ClipVertex<N> {
    /// The raw Q32.32 bits of the position, `[x, y, z, w]`.
    #[inline(always)]
    pub fn position_bits(&self) -> [i64; 4] {
        self.position.to_bits()
    }
}

/// Turns a mesh vertex into a clip-space vertex with `N` varyings.
///
/// Return `None` when the vertex cannot be represented (a clip coordinate beyond
/// [`ClipPosition::LIMIT`], or a model position beyond [`crate::math::POSITION_LIMIT`]);
/// the triangles using it are rejected and counted in [`crate::pipeline::Stats::triangles_rejected`].
pub trait VertexShader<const N: usize> {
    /// Shades one vertex.
    fn shade(&self, vertex: &VertexAttributes) -> Option<ClipVertex<N>>;
}

/// Turns interpolated varyings into a colour `C`, or `None` to discard the fragment.
pub trait FragmentShader<const N: usize, C> {
    /// Whether [`FragmentShader::shade`] can return `None` (discard). A shader that never
    /// discards sets it to `false`: the rasterizer then depth-tests (and writes) a run of
    /// pixels before shading the run, two tight loops instead of one. Such a shader must not
    /// return `None`; if it does anyway, that pixel keeps its colour but its depth is written.
    const MAY_DISCARD: bool = true;

    /// Whether [`FragmentShader::prepare`] does anything. When `false` (the default) the
    /// pipeline never calls it and never copies a triangle's lanes for it.
    const PREPARES: bool = false;

    /// Per-triangle preparation: runs once for every triangle (or clipped piece) about to be
    /// set up, after clipping and projection, on the raw Q16.16 lanes of its three vertices,
    /// and may rewrite them (only for this triangle). Uses: rebasing texture coordinates by
    /// whole periods ([`crate::shade::texture`]), perspective correction ([`PerspectiveFs`](crate::shade::perspective::PerspectiveFs)),
    /// one colour per face ([`crate::shade::light`]). Called only when
    /// [`FragmentShader::PREPARES`] is `true`; the lanes it leaves must satisfy the varying
    /// limit ([`VARYING_LIMIT_BITS`](crate::math::VARYING_LIMIT_BITS)).
    #[inline(always)]
    fn prepare(&self, lanes: &mut [[i32; N]; 3]) {
        let _ = lanes;
    }

    /// Shades one fragment. `varyings` are the lanes at the pixel centre.
    fn shade(&self, varyings: &[Scalar; N]) -> Option<C>;

    /// Whether the shader reads the colour already in the tile ([`FragmentShader::shade_over`]):
    /// blending. When `true` the rasterizer calls `shade_over` instead of `shade`, one pixel at
    /// a time (a blending shader must keep [`FragmentShader::MAY_DISCARD`] `true`). When
    /// `false` (the default) the destination is never read.
    const READS_TARGET: bool = false;

    /// Shades one fragment over the colour `dst` already at that pixel; the result replaces
    /// it. Called only when [`FragmentShader::READS_TARGET`] is `true`; the default ignores
    /// `dst`.
    #[inline(always)]
    fn shade_over(&self, varyings: &[Scalar; N], dst: &C) -> Option<C> {
        let _ = dst;
        self.shade(varyings)
    }

    /// Shades the run of fragments `out` of one span, whose lanes start at `varyings` and
    /// step by `steps` per pixel (wrapping adds), writing every colour. The rasterizer calls it
    /// only when [`FragmentShader::MAY_DISCARD`] is `false`, for pixels that passed the depth
    /// test. The default calls [`FragmentShader::shade`] per pixel; a shader may override it
    /// with a loop that gives the same colours faster.
    #[inline(always)]
    fn shade_span(&self, out: &mut [C], varyings: [Scalar; N], steps: [Scalar; N]) {
        let mut v = varyings;
        for c in out.iter_mut() {
            if let Some(col) = self.shade(&v) {
                *c = col;
            }
            for (l, d) in v.iter_mut().zip(steps.iter()) {
                *l = l.wrapping_add(*d);
            }
        }
    }
}
