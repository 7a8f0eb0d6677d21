//! Textured shaders: an unlit pair ([`TexturedVs`], [`TexturedFs`]) and a textured, Gouraud-lit
//! pair ([`TexturedLitVs`], [`TexturedLitFs`]), over a [`Texture`] with its filter and wrap modes
//! chosen by type ([`crate::shade::texture`]).
//!
//! **Input → output.** The vertex shaders take a mesh vertex with texture coordinates (and, for
//! the lit pair, a normal) and emit the `(u, v)` lanes, the lit pair's light lanes, and the clip
//! `w` in the last lane. The fragment shaders rebase `(u, v)` per triangle
//! ([`Sampler::rebase`]), sample the texture at the interpolated coordinate and write the texel
//! (unlit) or the texel times the interpolated light plus the interpolated specular light (lit).
//! A vertex without texture coordinates (or, lit, without a normal) is rejected (`None`): the
//! triangles using it are not drawn.
//!
//! | pair | lanes | per pixel |
//! |---|---|---|
//! | [`TexturedVs`] → [`TexturedFs`] | 3: `u, v, w` | one sample |
//! | [`TexturedLitVs`] → [`TexturedLitFs`] | 9: `u, v`, light `r g b`, specular `r g b`, `w` | one sample, 3 multiplies |
//!
//! **Perspective.** The last lane is the clip `w` ([`with_clip_w`]), the lane convention of
//! [`crate::shade::perspective`]: wrap either fragment shader in
//! [`PerspectiveFs`](crate::shade::perspective::PerspectiveFs) with [`Exact`](crate::shade::perspective::Exact)
//! or [`Subdivided`](crate::shade::perspective::Subdivided) for perspective-correct texture
//! coordinates and light, or use it bare (or with [`Affine`](crate::shade::perspective::Affine))
//! for screen-space interpolation. Every attribute lane stays within the default headroom's
//! promise (`|a| < 64`, `HEADROOM = 8`): the light lanes are at most 2, and rebasing leaves the
//! texture coordinates of a triangle in `[0, 1 + span)` periods (`[0, 2 + span)` mirrored), so a
//! triangle may span up to 61 periods of texture.
//!
//! # Lane formats and bit budget
//!
//! | lane | format | range | why |
//! |---|---|---|---|
//! | `u, v` (lanes 0, 1) | Q16.16 texture periods, as the mesh holds them | the mesh's limit `±2^14`; after rebasing `[0, 2 + span)` | [`crate::shade::texture`], "Rebasing per triangle" |
//! | light `l_c` (lit, lanes 2..5) | Q16.16 factor, `1.0` = the light that leaves a texel unchanged | `[0, 2]`: raw `<= 2^17` | `round(d_c / 255)` of [`Lighting::evaluate_split`]'s diffuse part, which saturates at [`SPLIT_DIFFUSE_MAX`] = `510 << 16` |
//! | specular `σ_c` (lit, lanes 5..8) | Q16.16 factor of full white | `[0, 256/255]`: raw `<= 65,793` | `round(s_c / 255)` of the specular part, saturated at `256 << 16` |
//! | clip `w` (last lane) | Q16.16 | [`crate::shade::perspective`] | |
//!
//! Per pixel (lit), for each channel with texel channel `t` in `0..=255`: the interpolated lanes
//! are first clamped to `[0, 2^17]` (interpolation moves them by a few raw units, and another
//! vertex shader could hand anything), so `t·l <= 255·2^17 < 2^25`, `255·σ <= 255·2^17 < 2^25`
//! and their sum plus the rounding half is below `2^26`: `i32` throughout, no 64-bit multiply in
//! the pixel loop (Cortex-M0+ has none).
//!
//! ```text
//! colour_c = sat( (t_c · l_c + 255 · σ_c + 2^15) >> 16 )      sat: to 0..=255
//! ```
//!
//! That is `t·d/255 + s` in colour units, [`Lighting`]'s formula with the texel as base colour
//! and full specular weight, evaluated at the vertices and interpolated (Gouraud). Storing the
//! light as `d/255` rounds it to `2^-17` of a factor, which moves a colour by at most
//! `255·2^-17 < 0.002` LSB; the one rounding is the final `>> 16`. The texel's alpha is ignored:
//! these shaders are opaque (they never discard).
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
//! use fixel::math::{Mat4, Scalar, Vec3};
//! use fixel::mesh::{Indices, Mesh};
//! use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
//! use fixel::shade::texture::{format, Nearest, Repeat, Texture};
//! use fixel::shade::textured::{TexturedFs, TexturedVs};
//!
//! // A 2x2 texture in flash: red, green / blue, white.
//! static TEXELS: [u16; 4] = [0xF800, 0x07E0, 0x001F, 0xFFFF];
//! static TEX: Texture<'static, format::Rgb565> = match Texture::rgb565(2, 2, &TEXELS) {
//!     Ok(t) => t,
//!     Err(_) => panic!("bad texture"),
//! };
//! // A screen-filling quad, v = 0 at the top.
//! static POS: [Vec3; 4] = [
//!     Vec3::from_bits(-1 << 16, 1 << 16, 0),
//!     Vec3::from_bits(1 << 16, 1 << 16, 0),
//!     Vec3::from_bits(1 << 16, -1 << 16, 0),
//!     Vec3::from_bits(-1 << 16, -1 << 16, 0),
//! ];
//! static UV: [[Scalar; 2]; 4] = [
//!     [Scalar::ZERO, Scalar::ZERO],
//!     [Scalar::ONE, Scalar::ZERO],
//!     [Scalar::ONE, Scalar::ONE],
//!     [Scalar::ZERO, Scalar::ONE],
//! ];
//! static TRIS: [[u16; 3]; 2] = [[0, 2, 1], [0, 3, 2]];
//! let mesh = Mesh::new(&POS, Indices::U16(&TRIS)).unwrap().with_uvs(&UV).unwrap();
//!
//! let vp = Viewport::new(8, 8, SubPixelBits::DEFAULT).unwrap();
//! let (mut color, mut depth) = ([Rgb565::BLACK; 8 * 4], [0u16; 8 * 4]);
//! let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(8, 4), &mut color, &mut depth).unwrap();
//! let vs = TexturedVs { mvp: Mat4::IDENTITY };
//! let fs = TexturedFs::<_, Nearest, Repeat>::new(TEX);
//! let mut fb = fixel::host::FrameBuffer::<Rgb565>::new(8, 8);
//! r.render(&mut fb, |tile| tile.draw(&mesh, &vs, &fs, &RenderState::default())).unwrap();
//! assert_eq!(r.stats().fragments_passed, 64);
//! assert_eq!(fb.get(1, 1), Some(Rgb565::RED));
//! assert_eq!(fb.get(6, 1), Some(Rgb565::GREEN));
//! assert_eq!(fb.get(1, 6), Some(Rgb565::BLUE));
//! assert_eq!(fb.get(6, 6), Some(Rgb565::WHITE));
//! # }
//! ```

use crate::math::{Mat4, Scalar};
use crate::mesh::VertexAttributes;
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::shade::light::{Lighting, Transforms};
use crate::shade::perspective::with_clip_w;
use crate::shade::texture::{Filter, Rgba8, Sampler, TexelFormat, Texture, Wrap};
use embedded_graphics_core::pixelcolor::Rgb888;

#[cfg(doc)]
use crate::shade::light::SPLIT_DIFFUSE_MAX;

/// Where the lit fragment shader clamps the light and specular lanes: `2.0` (raw `2^17`).
const LIGHT_LANE_MAX: i32 = 1 << 17;

/// Unlit textured, vertex side: the clip position and 3 lanes, the vertex's texture coordinate
/// `u, v` (Q16.16 periods) and the clip `w` ([`with_clip_w`]). A vertex without texture
/// coordinates is rejected.
///
/// ```
/// use fixel::math::{Mat4, Scalar, Vec3};
/// use fixel::mesh::VertexAttributes;
/// use fixel::prelude::*; // VertexShader::shade
/// use fixel::shade::textured::TexturedVs;
/// let vs = TexturedVs { mvp: Mat4::IDENTITY };
/// let half = Scalar::from_num(0.5);
/// let at = VertexAttributes { position: Vec3::from_bits(0, 0, 0), color: None, normal: None, uv: Some([half, Scalar::ONE]) };
/// assert_eq!(vs.shade(&at).unwrap().varyings.map(|l| l.to_bits()), [1 << 15, 1 << 16, 1 << 16]);
/// assert!(vs.shade(&VertexAttributes { uv: None, ..at }).is_none());
/// ```
#[derive(Debug, Clone, Copy)]
pub struct TexturedVs {
    /// Model-view-projection matrix.
    pub mvp: Mat4,
}

impl VertexShader<3> for TexturedVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let [u, t] = v.uv?;
        Some(with_clip_w(ClipVertex {
            position: self.mvp.transform_clip(v.position)?,
            varyings: [u, t, Scalar::ZERO],
        }))
    }
}

/// Unlit textured, fragment side: rebases lanes 0 and 1 per triangle with the wrap modes
/// (`prepare`), samples `texture` with filter `Fi` and wrap modes `WU` (u) and `WV` (v), and
/// writes the texel's colour converted to `C` (alpha ignored; never discards). Lane 2 (clip `w`)
/// is for [`PerspectiveFs`](crate::shade::perspective::PerspectiveFs) and otherwise ignored.
#[derive(Debug, Clone, Copy)]
pub struct TexturedFs<'t, F: TexelFormat, Fi, WU, WV = WU> {
    /// The texture sampled.
    pub texture: Texture<'t, F>,
    sampler: Sampler<Fi, WU, WV>,
}

impl<'t, F: TexelFormat, Fi: Filter, WU: Wrap, WV: Wrap> TexturedFs<'t, F, Fi, WU, WV> {
    /// Samples `texture`.
    pub const fn new(texture: Texture<'t, F>) -> Self {
        TexturedFs {
            texture,
            sampler: Sampler::new(),
        }
    }

    /// The texel at texture coordinate lanes `u, v` (what a pixel with those lanes shows).
    #[inline(always)]
    pub fn texel(&self, u: Scalar, v: Scalar) -> Rgba8 {
        self.sampler.sample(&self.texture, u, v)
    }
}

impl<F, Fi, WU, WV, C> FragmentShader<3, C> for TexturedFs<'_, F, Fi, WU, WV>
where
    F: TexelFormat,
    Fi: Filter,
    WU: Wrap,
    WV: Wrap,
    C: From<Rgb888>,
{
    const MAY_DISCARD: bool = false;
    const PREPARES: bool = true;

    #[inline(always)]
    fn prepare(&self, lanes: &mut [[i32; 3]; 3]) {
        self.sampler.rebase(lanes, 0, 1);
    }

    #[inline(always)]
    fn shade(&self, v: &[Scalar; 3]) -> Option<C> {
        Some(C::from(Rgb888::from(self.texel(v[0], v[1]))))
    }
}

/// Textured and Gouraud-lit, vertex side: lights the vertex like
/// [`GouraudLitVs`](crate::shade::light::GouraudLitVs) but with a white base, split into the
/// diffuse light (which the texel will scale) and the specular light
/// ([`Lighting::evaluate_split`]), and emits 9 lanes: `u, v`, the light factors `l_r, l_g, l_b`
/// (`round(d_c / 255)`, Q16.16, `1.0` leaves a texel unchanged), the specular factors
/// `σ_r, σ_g, σ_b` (`round(s_c / 255)`, Q16.16 of full white) and the clip `w` (module docs,
/// bit budget).
///
/// A vertex without texture coordinates or a normal, or beyond the position limit in world
/// space, is rejected (`None`).
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::math::{Mat4F, Scalar, Vec3};
/// use fixel::mesh::VertexAttributes;
/// use fixel::prelude::*; // VertexShader::shade
/// use fixel::shade::light::{Intensity, Light, Lighting, Lights, Material, Transforms};
/// use fixel::shade::textured::TexturedLitVs;
/// let lights = Lights::<1>::from_slice(
///     Intensity::rgb([0.25; 3]).unwrap(),
///     &[Light::directional([0.0, 0.0, -1.0], [0.75; 3]).unwrap()],
/// ).unwrap();
/// let material = Material::new(Rgb888::new(255, 255, 255), 1.0, 0.0, 1).unwrap();
/// let eye = Vec3::from_f32(0.0, 0.0, 5.0).unwrap();
/// let vs = TexturedLitVs {
///     transforms: Transforms::new(&Mat4F::IDENTITY, &Mat4F::IDENTITY).unwrap(),
///     lighting: Lighting::new(&lights, &material, eye).unwrap(),
/// };
/// let at = VertexAttributes {
///     position: Vec3::from_bits(0, 0, 0),
///     color: None,
///     normal: Some(Vec3::from_bits(0, 0, 1 << 16)),
///     uv: Some([Scalar::ZERO; 2]),
/// };
/// let lanes = vs.shade(&at).unwrap().varyings.map(|l| l.to_bits());
/// // Facing the light: 0.25 + 0.75 = 1.0, no specular, w = 1.
/// assert_eq!(lanes, [0, 0, 1 << 16, 1 << 16, 1 << 16, 0, 0, 0, 1 << 16]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct TexturedLitVs<const K: usize> {
    /// Model, model-view-projection and normal matrices.
    pub transforms: Transforms,
    /// Lights, material (its base colour is not used: the texel is the base) and eye.
    pub lighting: Lighting<K>,
}

/// `round(c / 255)` for a lighting channel `c < 2^26` (Q16.16 colour units to a factor).
#[inline(always)]
fn per_255(c: u32) -> Scalar {
    Scalar::from_bits(((c + 127) / 255) as i32)
}

impl<const K: usize> VertexShader<9> for TexturedLitVs<K> {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<9>> {
        let [u, t] = v.uv?;
        let p = self.transforms.world_position(v.position)?;
        let n = self.transforms.world_normal(v.normal?);
        let (d, s) = self.lighting.evaluate_split(n, p);
        let z = Scalar::ZERO;
        Some(with_clip_w(ClipVertex {
            position: self.transforms.mvp().transform_clip(v.position)?,
            varyings: [
                u,
                t,
                per_255(d[0]),
                per_255(d[1]),
                per_255(d[2]),
                per_255(s[0]),
                per_255(s[1]),
                per_255(s[2]),
                z,
            ],
        }))
    }
}

/// Textured and Gouraud-lit, fragment side: rebases lanes 0 and 1 per triangle, samples
/// `texture` (filter `Fi`, wrap modes `WU`, `WV`) and writes, per channel,
/// `sat((t·l + 255·σ + 2^15) >> 16)` with the texel channel `t`, the light lane `l` and the
/// specular lane `σ` (module docs); alpha is ignored and it never discards. Lane 8 (clip `w`) is
/// for [`PerspectiveFs`](crate::shade::perspective::PerspectiveFs) and otherwise ignored.
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::math::Scalar;
/// use fixel::prelude::*; // FragmentShader::shade
/// use fixel::shade::texture::{format, Nearest, Repeat, Texture};
/// use fixel::shade::textured::TexturedLitFs;
/// static TEXELS: [u8; 3] = [200, 100, 10];
/// let fs = TexturedLitFs::<_, Nearest, Repeat>::new(Texture::rgb888(1, 1, &TEXELS).unwrap());
/// // Light 0.5 on every channel, specular 0.25 of white on blue only.
/// let lanes = [0, 0, 1 << 15, 1 << 15, 1 << 15, 0, 0, 1 << 14, 1 << 16].map(Scalar::from_bits);
/// let c: Option<Rgb888> = fs.shade(&lanes);
/// // 200·0.5, 100·0.5, 10·0.5 + 255·0.25 = 5 + 63.75: rounded half up.
/// assert_eq!(c, Some(Rgb888::new(100, 50, 69)));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct TexturedLitFs<'t, F: TexelFormat, Fi, WU, WV = WU> {
    /// The texture sampled (the diffuse colour).
    pub texture: Texture<'t, F>,
    sampler: Sampler<Fi, WU, WV>,
}

impl<'t, F: TexelFormat, Fi: Filter, WU: Wrap, WV: Wrap> TexturedLitFs<'t, F, Fi, WU, WV> {
    /// Samples `texture`.
    pub const fn new(texture: Texture<'t, F>) -> Self {
        TexturedLitFs {
            texture,
            sampler: Sampler::new(),
        }
    }

    /// The colour of a pixel with lanes `v` (what [`FragmentShader::shade`] returns).
    #[inline(always)]
    pub fn color(&self, v: &[Scalar; 9]) -> Rgb888 {
        let t = self.sampler.sample(&self.texture, v[0], v[1]);
        let lane = |k: usize| v[k].to_bits().clamp(0, LIGHT_LANE_MAX);
        // t·l < 2^25, 255·σ < 2^25 (module docs, bit budget).
        let ch = |t: u8, k: usize| {
            let q = t as i32 * lane(2 + k) + 255 * lane(5 + k) + (1 << 15);
            (q >> 16).min(255) as u8
        };
        Rgb888::new(ch(t.r, 0), ch(t.g, 1), ch(t.b, 2))
    }
}

impl<F, Fi, WU, WV, C> FragmentShader<9, C> for TexturedLitFs<'_, F, Fi, WU, WV>
where
    F: TexelFormat,
    Fi: Filter,
    WU: Wrap,
    WV: Wrap,
    C: From<Rgb888>,
{
    const MAY_DISCARD: bool = false;
    const PREPARES: bool = true;

    #[inline(always)]
    fn prepare(&self, lanes: &mut [[i32; 9]; 3]) {
        self.sampler.rebase(lanes, 0, 1);
    }

    #[inline(always)]
    fn shade(&self, v: &[Scalar; 9]) -> Option<C> {
        Some(C::from(self.color(v)))
    }
}
