//! Alpha blending over the tile's colour: [`Blend`] colours, the [`AlphaBlend`] and
//! [`GouraudBlend`] shaders.
//!
//! **Bit budget** ([`blend_channel`]): `x = src·a + dst·(255 - a) <= 255·255 = 65025`, then
//! `t = x + 128 <= 65153` and `t + (t >> 8) < 2^17`: all in `u32`. The result equals
//! `round(x / 255) = (x + 127) / 255` for every `src`, `dst`, `a` in `0..=255` (tested
//! exhaustively; 255 is odd, so `x / 255` never has a half to round).

use crate::math::Scalar;
use crate::pipeline::shader::FragmentShader;
use crate::shade::color::lane_to_u8;
use embedded_graphics_core::pixelcolor::{
    Bgr555, Bgr565, Bgr666, Bgr888, Rgb555, Rgb565, Rgb666, Rgb888, RgbColor,
};

/// `dst + (src - dst)·alpha/255`, rounded to nearest: `(src·a + dst·(255 - a) + 127) / 255`,
/// computed as `(t + (t >> 8)) >> 8` with `t = src·a + dst·(255 - a) + 128` (the same value
/// for every input, tested exhaustively; bounds in the module docs).
///
/// `alpha = 255` gives `src`, `alpha = 0` gives `dst`; the result always lies between the two,
/// so channels narrower than 8 bits (5 and 6 in Rgb565) stay in range.
///
/// ```
/// use fixel::shade::blend::blend_channel;
/// assert_eq!(blend_channel(255, 0, 128), 128); // 32640 / 255 = 128 exactly
/// assert_eq!(blend_channel(200, 100, 255), 200);
/// assert_eq!(blend_channel(200, 100, 0), 100);
/// assert_eq!(blend_channel(10, 200, 100), 125); // (1000 + 31000 + 127) / 255 = 125.98 -> 125
/// ```
#[inline(always)]
pub const fn blend_channel(src: u8, dst: u8, alpha: u8) -> u8 {
    let a = alpha as u32;
    let t = src as u32 * a + dst as u32 * (255 - a) + 128;
    ((t + (t >> 8)) >> 8) as u8
}

/// Colours [`AlphaBlend`] can blend: each channel blended at its own width with
/// [`blend_channel`] (no conversion, so no extra rounding).
pub trait Blend: Copy {
    /// `self` over `dst` with opacity `alpha` (`0..=255`).
    fn blend_over(self, dst: Self, alpha: u8) -> Self;
}

macro_rules! impl_blend {
    ($($c:ty),*) => {$(
        impl Blend for $c {
            #[inline(always)]
            fn blend_over(self, dst: Self, alpha: u8) -> Self {
                <$c>::new(
                    blend_channel(self.r(), dst.r(), alpha),
                    blend_channel(self.g(), dst.g(), alpha),
                    blend_channel(self.b(), dst.b(), alpha),
                )
            }
        }
    )*};
}

impl_blend!(Rgb555, Bgr555, Rgb565, Bgr565, Rgb666, Bgr666, Rgb888, Bgr888);

/// A constant colour with opacity `alpha` (`0` transparent ... `255` opaque), blended over the
/// tile's colour per channel with [`blend_channel`]: the fragment shader for transparent
/// triangles ([`FragmentShader::READS_TARGET`]).
///
/// Draw transparent triangles after the opaque ones, back to front through a [`SortedMesh`](crate::order::SortedMesh),
/// with the depth test on and depth writes off
/// (`DepthState::new(DepthTest::Less, false)`): opaque surfaces in front hide them,
/// and they never hide each other.
///
/// ```
/// use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
/// use fixel::pipeline::FragmentShader;
/// use fixel::shade::blend::AlphaBlend;
/// let glass = AlphaBlend { color: Rgb888::new(0, 0, 255), alpha: 64 };
/// let over = FragmentShader::<0, Rgb888>::shade_over(&glass, &[], &Rgb888::new(255, 255, 255));
/// // 255·191/255 = 191 for red and green; (255·64 + 255·191 + 127) / 255 = 255 for blue.
/// assert_eq!(over, Some(Rgb888::new(191, 191, 255)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AlphaBlend<C> {
    /// The colour.
    pub color: C,
    /// Opacity, `0..=255`.
    pub alpha: u8,
}

impl<const N: usize, C: Blend> FragmentShader<N, C> for AlphaBlend<C> {
    const READS_TARGET: bool = true;

    /// The colour as if over itself (opaque): only used by callers outside the rasterizer,
    /// which always calls [`FragmentShader::shade_over`] for this shader.
    #[inline(always)]
    fn shade(&self, _: &[Scalar; N]) -> Option<C> {
        Some(self.color)
    }

    #[inline(always)]
    fn shade_over(&self, _: &[Scalar; N], dst: &C) -> Option<C> {
        Some(self.color.blend_over(*dst, self.alpha))
    }
}

/// Gouraud colour with constant opacity `alpha`: the three lanes of
/// [`crate::shade::GouraudVs`] rounded and saturated to `0..=255` ([`lane_to_u8`], as
/// [`crate::shade::GouraudFs`] does), converted to `C`, then blended over the tile's colour
/// per channel with [`blend_channel`]. Transparent triangles of different colours in one
/// mesh: the order a [`SortedMesh`](crate::order::SortedMesh) gives them then decides the image.
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::math::Scalar;
/// use fixel::pipeline::FragmentShader;
/// use fixel::shade::blend::GouraudBlend;
/// let lanes = [0, 255, 0].map(|c| Scalar::from_bits(c << 16));
/// let over = FragmentShader::<3, Rgb888>::shade_over(&GouraudBlend { alpha: 128 }, &lanes, &Rgb888::new(200, 40, 10));
/// assert_eq!(over, Some(Rgb888::new(100, 148, 5)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GouraudBlend {
    /// Opacity, `0..=255`.
    pub alpha: u8,
}

impl<C: Blend + From<Rgb888>> FragmentShader<3, C> for GouraudBlend {
    const READS_TARGET: bool = true;

    /// The opaque colour (the rasterizer always calls [`FragmentShader::shade_over`] for this
    /// shader).
    #[inline(always)]
    fn shade(&self, v: &[Scalar; 3]) -> Option<C> {
        Some(C::from(Rgb888::new(
            lane_to_u8(v[0]),
            lane_to_u8(v[1]),
            lane_to_u8(v[2]),
        )))
    }

    #[inline(always)]
    fn shade_over(&self, v: &[Scalar; 3], dst: &C) -> Option<C> {
        let src: Option<C> = FragmentShader::<3, C>::shade(self, v);
        src.map(|c| c.blend_over(*dst, self.alpha))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn blend_channel_is_exactly_rounded_for_every_input() {
        for a in 0..=255u32 {
            for s in 0..=255u32 {
                for d in 0..=255u32 {
                    let want = (s * a + d * (255 - a) + 127) / 255;
                    let got = blend_channel(s as u8, d as u8, a as u8) as u32;
                    assert_eq!(got, want, "src {s} dst {d} alpha {a}");
                }
            }
        }
    }

    #[test]
    fn blend_ends_and_betweenness() {
        for s in 0..=255u8 {
            for d in 0..=255u8 {
                assert_eq!(blend_channel(s, d, 255), s);
                assert_eq!(blend_channel(s, d, 0), d);
                for a in [1u8, 127, 128, 254] {
                    let v = blend_channel(s, d, a);
                    assert!(v >= s.min(d) && v <= s.max(d), "{s} {d} {a}");
                }
            }
        }
    }
}
