//! Programmable stages: the vertex-shader and fragment-shader traits, and the shipped
//! flat and Gouraud shaders.
//!
//! **Input → output.** A [`VertexShader`] turns one mesh vertex into a [`ClipVertex`]: a
//! clip-space position and `N` varyings. A [`FragmentShader`] turns the `N` varyings
//! interpolated at a pixel centre into a colour, or `None` to discard the fragment.
//!
//! **Varyings** are Q16.16 lanes ([`Scalar`]); `N` is a const generic, so a shader that needs
//! no attribute (`N = 0`) pays for no interpolation, no clipping of attributes and no
//! per-pixel stepping: the lanes are arrays of length zero.
//!
//! **Numeric invariant.** Varying values must satisfy `|v| <= 2^14` ([`VARYING_LIMIT_BITS`]):
//! the rasterizer steps lanes in `i32` and proves (see [`crate::raster`]) that the values it
//! hands to a fragment shader are within `2^-1` of the vertex range, far from the `2^15`
//! edge of the format. The shipped shaders keep colours in `0..=255`.

use crate::math::{Mat4, Scalar};
use crate::mesh::VertexAttributes;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};

/// Varyings must stay within `±2^VARYING_LIMIT_BITS` (in Q16.16 units).
pub const VARYING_LIMIT_BITS: u32 = 14;

/// A vertex after the vertex shader: clip position and `N` varyings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClipVertex<const N: usize> {
    /// Homogeneous clip-space position (OpenGL convention, visible when `-w <= x, y, z <= w`).
    pub position: crate::math::Vec4,
    /// Attributes to interpolate.
    pub varyings: [Scalar; N],
}

impl<const N: usize> ClipVertex<N> {
    /// The raw Q16.16 bits of the position, `[x, y, z, w]`.
    #[inline(always)]
    pub fn position_bits(&self) -> [i32; 4] {
        let p = &self.position;
        [p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), p.w.to_bits()]
    }
}

/// Turns a mesh vertex into a clip-space vertex with `N` varyings.
///
/// Return `None` when the vertex cannot be represented (a clip coordinate outside `I16F16`);
/// the triangles using it are rejected and counted in [`crate::Stats::triangles_rejected`].
pub trait VertexShader<const N: usize> {
    /// Shades one vertex.
    fn shade(&self, vertex: &VertexAttributes) -> Option<ClipVertex<N>>;
}

/// Turns interpolated varyings into a colour `C`, or `None` to discard the fragment.
pub trait FragmentShader<const N: usize, C> {
    /// Shades one fragment. `varyings` are the lanes at the pixel centre.
    fn shade(&self, varyings: &[Scalar; N]) -> Option<C>;
}

/// Vertex shader that only transforms positions by a model-view-projection matrix.
#[derive(Debug, Clone, Copy)]
pub struct TransformVs {
    /// Model-view-projection matrix.
    pub mvp: Mat4,
}

impl VertexShader<0> for TransformVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<0>> {
        Some(ClipVertex {
            position: self.mvp.transform_point(v.position)?,
            varyings: [],
        })
    }
}

/// Fragment shader that returns one constant colour (flat shading without lighting).
#[derive(Debug, Clone, Copy)]
pub struct ConstantColor<C>(pub C);

impl<C: Copy> FragmentShader<0, C> for ConstantColor<C> {
    #[inline(always)]
    fn shade(&self, _: &[Scalar; 0]) -> Option<C> {
        Some(self.0)
    }
}

/// Gouraud vertex shader: transforms the position and passes the vertex colour on as three
/// lanes (red, green, blue in `0..=255`, Q16.16). A mesh without colours shades white.
#[derive(Debug, Clone, Copy)]
pub struct GouraudVs {
    /// Model-view-projection matrix.
    pub mvp: Mat4,
}

impl VertexShader<3> for GouraudVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let c = v.color.unwrap_or(Rgb888::WHITE);
        Some(ClipVertex {
            position: self.mvp.transform_point(v.position)?,
            varyings: [
                Scalar::from_num(c.r()),
                Scalar::from_num(c.g()),
                Scalar::from_num(c.b()),
            ],
        })
    }
}

/// Gouraud fragment shader: the three interpolated colour lanes, rounded to the nearest
/// 8-bit value and saturated to `0..=255`, then converted to `C` with embedded-graphics'
/// integer colour conversion (so host and target produce the same bits).
#[derive(Debug, Clone, Copy, Default)]
pub struct GouraudFs;

/// Rounds a Q16.16 lane to the nearest integer and saturates it to `0..=255`.
#[inline(always)]
pub fn lane_to_u8(v: Scalar) -> u8 {
    let r = (v.to_bits() + (1 << 15)) >> 16;
    r.clamp(0, 255) as u8
}

impl<C: From<Rgb888>> FragmentShader<3, C> for GouraudFs {
    #[inline(always)]
    fn shade(&self, v: &[Scalar; 3]) -> Option<C> {
        let half = 1 << 15;
        let (r, g, b) = (
            (v[0].to_bits() + half) >> 16,
            (v[1].to_bits() + half) >> 16,
            (v[2].to_bits() + half) >> 16,
        );
        // Lanes from `GouraudVs` are always in range (interpolation error < 2^-2 unit), so the
        // saturation below is a rarely taken slow path for other vertex shaders.
        if (r | g | b) as u32 <= 255 {
            return Some(C::from(Rgb888::new(r as u8, g as u8, b as u8)));
        }
        Some(C::from(Rgb888::new(
            lane_to_u8(v[0]),
            lane_to_u8(v[1]),
            lane_to_u8(v[2]),
        )))
    }
}
