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
    /// whole periods ([`crate::texture`]), perspective correction ([`PerspectiveFs`](crate::perspective::PerspectiveFs)),
    /// one colour per face ([`crate::light`]). Called only when
    /// [`FragmentShader::PREPARES`] is `true`; the lanes it leaves must satisfy the varying
    /// limit ([`VARYING_LIMIT_BITS`]).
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
    const MAY_DISCARD: bool = false;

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
    // Always inlined: `GouraudPerspectiveVs` calls it too, and at opt-level "s" a second
    // caller would otherwise make it a call in the Cortex-M vertex loop.
    #[inline(always)]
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

/// [`GouraudVs`] for perspective-correct colour: the three colour lanes, then the clip `w` in
/// a fourth ([`crate::perspective::with_clip_w`], the lane convention of
/// [`PerspectiveFs`](crate::perspective::PerspectiveFs)), for [`GouraudFs`] or
/// [`GouraudRgb565Fs`] wrapped in `PerspectiveFs`. The colour lanes are at most `255 << 16`
/// raw, within the `2^(30 - HEADROOM)` promise for `HEADROOM <= 6`.
///
/// ```
/// use fixel::math::Mat4;
/// use fixel::mesh::VertexAttributes;
/// use fixel::shader::{GouraudPerspectiveVs, VertexShader};
/// let vs = GouraudPerspectiveVs { mvp: Mat4::IDENTITY };
/// let at = VertexAttributes { position: fixel::math::Vec3::from_bits(0, 0, 0), color: None, normal: None, uv: None };
/// let v = vs.shade(&at).unwrap(); // no colour: white; w = 1
/// assert_eq!(v.varyings.map(|l| l.to_bits()), [255 << 16, 255 << 16, 255 << 16, 1 << 16]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct GouraudPerspectiveVs {
    /// Model-view-projection matrix.
    pub mvp: Mat4,
}

impl VertexShader<4> for GouraudPerspectiveVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<4>> {
        let c = GouraudVs { mvp: self.mvp }.shade(v)?;
        let [r, g, b] = c.varyings;
        Some(crate::perspective::with_clip_w(ClipVertex {
            position: c.position,
            varyings: [r, g, b, Scalar::ZERO],
        }))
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
    let r = v.to_bits().wrapping_add(1 << 15) >> 16;
    r.clamp(0, 255) as u8
}

impl<C: From<Rgb888>> FragmentShader<3, C> for GouraudFs {
    const MAY_DISCARD: bool = false;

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

/// The first three of four lanes (the fourth is [`GouraudPerspectiveVs`]'s `w`).
impl<C: From<Rgb888>> FragmentShader<4, C> for GouraudFs {
    const MAY_DISCARD: bool = false;

    #[inline(always)]
    fn shade(&self, v: &[Scalar; 4]) -> Option<C> {
        FragmentShader::<3, C>::shade(self, &[v[0], v[1], v[2]])
    }
}

/// Gouraud fragment shader specialised for [`Rgb565`] targets: the same bits as [`GouraudFs`]
/// (tested for every channel value), cheaper per pixel.
///
/// [`GouraudFs`] rounds each lane to 8 bits and converts the [`Rgb888`] colour with
/// embedded-graphics' integer conversion (a multiply, an add and a shift per channel, then
/// packing). Here each rounded channel indexes a 256-byte table of its 5- or 6-bit value (512
/// bytes of flash in all) and the fields are packed with two shifted ORs: on a Cortex-M4 the
/// colour costs three `USAT`, three loads and two `ORR`s.
///
/// [`Rgb565`]: embedded_graphics_core::pixelcolor::Rgb565
#[derive(Debug, Clone, Copy, Default)]
pub struct GouraudRgb565Fs;

/// embedded-graphics-core's `convert_channel::<255, MAX>` (0.4): `round(v · MAX / 255)` as
/// `(v · floor(MAX·2^24 / 255) + 2^23) >> 24`.
const fn channel_table(max: u32) -> [u8; 256] {
    let mut t = [0u8; 256];
    let mut v = 0;
    while v < 256 {
        t[v as usize] = ((v * ((max << 24) / 255) + (1 << 23)) >> 24) as u8;
        v += 1;
    }
    t
}

/// The 5-bit conversions, then the 6-bit ones: one table, so one base register in the pixel
/// loop.
static TO_565: [u8; 512] = {
    let (five, six) = (channel_table(31), channel_table(63));
    let mut t = [0u8; 512];
    let mut i = 0;
    while i < 256 {
        t[i] = five[i];
        t[256 + i] = six[i];
        i += 1;
    }
    t
};

impl FragmentShader<3, embedded_graphics_core::pixelcolor::Rgb565> for GouraudRgb565Fs {
    const MAY_DISCARD: bool = false;

    #[inline(always)]
    fn shade(&self, v: &[Scalar; 3]) -> Option<embedded_graphics_core::pixelcolor::Rgb565> {
        use embedded_graphics_core::pixelcolor::raw::RawU16;
        // `lane_to_u8` is what `GouraudFs` computes per channel on both of its paths.
        let (r, g, b) = (lane_to_u8(v[0]), lane_to_u8(v[1]), lane_to_u8(v[2]));
        let (r, g, b) = (
            TO_565[r as usize] as u16,
            TO_565[256 + g as usize] as u16,
            TO_565[b as usize] as u16,
        );
        Some(RawU16::new(r << 11 | g << 5 | b).into())
    }

    /// The same colours as [`FragmentShader::shade`] per pixel, with the rounding offset
    /// `2^15` added to the lanes once: `lane_to_u8(v) = clamp((v + 2^15) >> 16)` and the
    /// lanes step with wrapping adds, so stepping `v + 2^15` gives the same sums.
    #[inline(always)]
    fn shade_span(
        &self,
        out: &mut [embedded_graphics_core::pixelcolor::Rgb565],
        varyings: [Scalar; 3],
        steps: [Scalar; 3],
    ) {
        use embedded_graphics_core::pixelcolor::raw::RawU16;
        // Written out lane by lane: `map` is a loop through memory at opt-level "s".
        let half = 1 << 15;
        let (mut r, mut g, mut b) = (
            varyings[0].to_bits().wrapping_add(half),
            varyings[1].to_bits().wrapping_add(half),
            varyings[2].to_bits().wrapping_add(half),
        );
        let (dr, dg, db) = (steps[0].to_bits(), steps[1].to_bits(), steps[2].to_bits());
        let channel = |v: i32| (v >> 16).clamp(0, 255) as usize;
        for c in out.iter_mut() {
            let raw = (TO_565[channel(r)] as u16) << 11
                | (TO_565[256 + channel(g)] as u16) << 5
                | TO_565[channel(b)] as u16;
            *c = RawU16::new(raw).into();
            (r, g, b) = (r.wrapping_add(dr), g.wrapping_add(dg), b.wrapping_add(db));
        }
    }
}

/// The first three of four lanes (the fourth is [`GouraudPerspectiveVs`]'s `w`).
impl FragmentShader<4, embedded_graphics_core::pixelcolor::Rgb565> for GouraudRgb565Fs {
    const MAY_DISCARD: bool = false;

    #[inline(always)]
    fn shade(&self, v: &[Scalar; 4]) -> Option<embedded_graphics_core::pixelcolor::Rgb565> {
        FragmentShader::<3, _>::shade(self, &[v[0], v[1], v[2]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_graphics_core::pixelcolor::Rgb565;

    #[test]
    fn rgb565_tables_match_embedded_graphics() {
        for v in 0..=255u8 {
            for (r, g, b) in [
                (v, 0, 0),
                (0, v, 0),
                (0, 0, v),
                (v, v, v),
                (v, 255 - v, v / 3),
            ] {
                let lanes = [r, g, b].map(|c| Scalar::from_bits((c as i32) << 16));
                let want: Option<Rgb565> = GouraudFs.shade(&lanes);
                assert_eq!(GouraudRgb565Fs.shade(&lanes), want, "{r} {g} {b}");
                assert_eq!(want, Some(Rgb565::from(Rgb888::new(r, g, b))));
            }
        }
    }

    #[test]
    fn rgb565_shader_rounds_and_saturates_like_gouraud() {
        let mut x = 0x853c_49e6_748f_ea9bu64;
        for i in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let lane = |k: u32| -> i32 {
                let raw = (x >> (k * 21)) as i32;
                if i % 2 == 0 {
                    // Near the channel range, with rounding ties and both ends.
                    (raw & 0x01ff_ffff) - (1 << 24)
                } else {
                    raw >> 1
                }
            };
            let lanes = [lane(0), lane(1), lane(2)].map(Scalar::from_bits);
            let want: Option<Rgb565> = GouraudFs.shade(&lanes);
            assert_eq!(GouraudRgb565Fs.shade(&lanes), want, "{lanes:?}");
        }
    }
}
