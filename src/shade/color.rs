//! Colour shaders: transform-only, constant colour, and Gouraud (interpolated vertex colour).
//!
//! The colour lanes of [`GouraudVs`] are `0..=255` in Q16.16, far inside the varying limit;
//! [`GouraudFs`] rounds each lane to 8 bits and converts with embedded-graphics' integer colour
//! conversion, and [`GouraudRgb565Fs`] gives the same bits through lookup tables.

use crate::math::{Mat4, Scalar};
use crate::mesh::VertexAttributes;
use crate::pipeline::shader::{ClipVertex, FragmentShader, VertexShader};
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};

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
            position: self.mvp.transform_clip(v.position)?,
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
            position: self.mvp.transform_clip(v.position)?,
            varyings: [
                Scalar::from_num(c.r()),
                Scalar::from_num(c.g()),
                Scalar::from_num(c.b()),
            ],
        })
    }
}

/// [`GouraudVs`] for perspective-correct colour: the three colour lanes, then the clip `w` in
/// a fourth ([`crate::shade::perspective::with_clip_w`], the lane convention of
/// [`PerspectiveFs`](crate::shade::perspective::PerspectiveFs)), for [`GouraudFs`] or
/// [`GouraudRgb565Fs`] wrapped in `PerspectiveFs`. The colour lanes are at most `255 << 16`
/// raw, within the `2^(30 - HEADROOM)` promise for `HEADROOM <= 6`.
///
/// ```
/// use fixel::math::Mat4;
/// use fixel::mesh::VertexAttributes;
/// use fixel::prelude::*; // VertexShader::shade
/// use fixel::shade::color::GouraudPerspectiveVs;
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
        Some(crate::shade::perspective::with_clip_w(ClipVertex {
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

// The flash quoted in [`GouraudRgb565Fs`]'s docs.
const _: () = assert!(core::mem::size_of_val(&TO_565) == 512);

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

    /// The three-lane span ([`FragmentShader::shade_span`] of the three-lane shader): the
    /// pixel loop of screen-linear runs (`PerspectiveFs` with `Affine`, the segments of
    /// `Subdivided`, the triangles `PerspectiveFs::adaptive` leaves linear).
    #[inline(always)]
    fn shade_span(
        &self,
        out: &mut [embedded_graphics_core::pixelcolor::Rgb565],
        varyings: [Scalar; 4],
        steps: [Scalar; 4],
    ) {
        FragmentShader::<3, _>::shade_span(
            self,
            out,
            [varyings[0], varyings[1], varyings[2]],
            [steps[0], steps[1], steps[2]],
        )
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

    /// The span loops (three lanes, and four with the fourth ignored) give what the shader
    /// gives pixel by pixel at the stepped lanes, saturation and wrapping steps included.
    #[test]
    fn rgb565_spans_are_the_pixels_of_their_stepped_lanes() {
        let mut next = crate::math::xorshift(0x2545_f491_4f6c_dd1du64);
        for _ in 0..2_000 {
            let start: [i32; 4] =
                core::array::from_fn(|_| (next() % (300 << 16)) as i32 - (20 << 16));
            let step: [i32; 4] =
                core::array::from_fn(|_| (next() % (40 << 16)) as i32 - (20 << 16));
            let len = (next() % 24) as usize;
            let s = |v: [i32; 4]| v.map(Scalar::from_bits);
            let mut want = [Rgb565::BLACK; 24];
            for (k, w) in want.iter_mut().enumerate().take(len) {
                let at =
                    core::array::from_fn(|l| start[l].wrapping_add(step[l].wrapping_mul(k as i32)));
                *w = FragmentShader::<4, Rgb565>::shade(&GouraudRgb565Fs, &s(at)).unwrap();
            }
            let mut four = [Rgb565::BLACK; 24];
            FragmentShader::<4, Rgb565>::shade_span(
                &GouraudRgb565Fs,
                &mut four[..len],
                s(start),
                s(step),
            );
            let mut three = [Rgb565::BLACK; 24];
            let (s3, d3) = ([start[0], start[1], start[2]], [step[0], step[1], step[2]]);
            FragmentShader::<3, Rgb565>::shade_span(
                &GouraudRgb565Fs,
                &mut three[..len],
                s3.map(Scalar::from_bits),
                d3.map(Scalar::from_bits),
            );
            assert_eq!(four, want);
            assert_eq!(three, want);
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
