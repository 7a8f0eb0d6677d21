//! Running a plan: the passes, the shaders each draw gets, and the caller's buffers.
//!
//! # Shaders per draw
//!
//! Each draw's [`DrawPlan`] picks its shaders once per draw; the pixel loops are
//! monomorphised for the lane class (7 or 13 lanes), the perspective mode and
//! opaque-or-not, and only branch (predictably, per draw) on the options inside `Surface`:
//!
//! | plan | vertex shader | fragment shader | lanes |
//! |---|---|---|---|
//! | unlit, untextured | [`TransformVs`] | [`ConstantColor`] | 0 |
//! | unlit, vertex colours, affine | [`GouraudVs`] | [`GouraudFs`] | 3 |
//! | flat, plain | [`FlatLitVs`] | [`FlatLitFs`] | 3 |
//! | Gouraud, plain, affine | [`GouraudLitVs`] | [`GouraudFs`] | 3 |
//! | anything else | `SurfaceVs` | `SurfaceFs` in [`PerspectiveFs`] | colour 3, or light 6 or normal+position 6; uv 2, light-space 3, `n·l` 1, `w` 1 |
//!
//! "Plain" is untextured, unshadowed and opaque; "affine" is [`PerspectiveChoice::Affine`]:
//! interpolated colour is screen-linear only there (the classic Gouraud look), and every other
//! perspective setting corrects it through the general shader, like every other lane. In the
//! general shader unlit vertex colours are three Q16.16 colour lanes. The two Gouraud paths
//! also saturate in different places: the fast path interpolates each vertex's finished
//! (saturated) colour, the general shader interpolates the light and saturates the colour per
//! pixel, which is closer to per-pixel lighting near highlights. The lighting lanes
//! carry, for flat and Gouraud, the white-base light `255·(A + Σ kd·L·n·l)` and the specular
//! light per channel (so that a texel or the shadow can scale them per pixel); for Phong and
//! reflection, the world normal and position. A fragment's colour is
//! `ambient + vis·(lit - ambient)` with `vis` the shadow visibility (`0..=255`, 255 = lit).
//!
//! # Bit budget of the general fragment shader
//!
//! | value | format | range | why it fits |
//! |---|---|---|---|
//! | base colour `b` (texel × material) | 8 fraction bits (`255 << 8` = full) | `< 2^16` | [`crate::shade::texture::Texture::bilinear_q8`]; `tx·m < 2^24` before `/ 255` |
//! | white-base diffuse lane `d` (flat, Gouraud) | Q16.16 colour units | `<= 510 << 16 < 2^25` | saturated at twice full white by [`Lighting::evaluate_split`], so that `b·d` saturates at the end, not in the light |
//! | specular lane `s` | Q16.16 colour units | `<= 256 << 16 = 2^24` | its saturation saturates the colour anyway |
//! | `lit = amb + vis·(d - amb)/255` | Q16.16, `i64` | `|·| < 2^25` | `vis <= 255`, `|d - amb| < 2^25`; `lit = d` when `vis = 255` (exact) |
//! | `b·lit / (255·2^8)` | `u64` | product `< 2^16·2^25 = 2^41` | `floor(floor(n/2^8)/255)`, the `/255` by multiply-shift (`div255`, exact below `2^48`) |
//! | `vis·s / 255` | `u64` | `< 2^32` | `s` itself when `vis = 255` |
//! | Phong `evaluate_q8` | `u64` inside | `< 2^55` | [`crate::shade::light`] module docs |
//! | ambient term `b·A >> 8` | `u64` | `< 2^16·2^17` | `A <= 2^16` raw |
//! | vertex-colour lanes | Q16.16 colour units | `<= 255 << 16 < 2^24` | the perspective headroom's bound (`2^(30 - 5)`) |
//!
//! The texel keeps its 8 fraction bits through the material colour and the lighting, and the
//! colour is rounded once, at the end (the 8-bit `bilinear` would round the texel first and
//! add up to half an LSB).
//!
//! # Environment faces
//!
//! Face `f` of a dynamic environment map is rendered from the object's centre with a matrix
//! built from the cube-map table of [`crate::shade::cubemap`]: clip `x = sc`, `y = -tc`, `w = |ma|`,
//! so that screen `(x, y)` is exactly the face's `(s, t)` and sampling reads back what was
//! rendered. Those maps are mirror images of a camera's view on some faces; the cull mode is
//! flipped where the matrix mirrors.
//!
//! # Sorting
//!
//! Sorted draws (painter's mode, transparency) are sorted per tile, one object at a time, into
//! [`SceneBuffers::sort`]: the entries needed are those of the largest sorted object, and a
//! frame of `T` tiles sorts `T` times. Objects themselves are ordered back to front by the eye
//! distance of their centre, so objects that interleave in depth are drawn in one order.

use super::features::{has, Everything, Features, Profile};
use super::{
    AttributePrecision, DepthMode, DrawPlan, FilterMode, LightingKind, Object, Opacity, Pass,
    PerspectiveChoice, Plan, Reflection, Scene, SceneError, SceneTexture, WrapMode,
};
use crate::math::{each_lane, Mat4, Mat4F, Scalar, Vec3, NARROW};
use crate::mesh::VertexAttributes;
use crate::order::{DepthKey, SortEntry, SortedMesh};
use crate::pipeline::assemble::{LessDepth, LessDepthAnyWrite};
use crate::pipeline::CullMode;
use crate::pipeline::Stats;
use crate::pipeline::Viewport;
use crate::pipeline::{CachedOnTheFly, VertexCache};
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::pipeline::{Depth16, Depth32, DepthFormat, DepthState, DepthTest, NoDepth};
use crate::pipeline::{DrawError, OnTheFly, PostVertex, RenderState, VertexSource};
use crate::pipeline::{RenderError, Renderer, Tile};
use crate::shade::blend::Blend;
use crate::shade::cubemap::{CubeMap, Face};
use crate::shade::light::{
    normalize, FlatLitFs, FlatLitVs, GouraudLitVs, Intensity, Light, Lighting, Lights, Material,
    Transforms,
};
use crate::shade::perspective::{Affine, Exact, PerspectiveFs, PerspectiveMode, Subdivided};
use crate::shade::shadow::{LightSpace, ShadowMap};
use crate::shade::texture::{format, Bilinear, Nearest, Rgba8, Texture};
use crate::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use core::fmt;
use core::marker::PhantomData;
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Size};
use embedded_graphics_core::pixelcolor::raw::{RawData, RawU16};
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use embedded_graphics_core::prelude::PixelColor;
use embedded_graphics_core::primitives::Rectangle;
use embedded_graphics_core::Pixel;

/// Lights a scene's shaders hold (the scene's [`super::MAX_LIGHTS`]).
const K: usize = super::MAX_LIGHTS;

/// Headroom bits of the general shader's perspective correction: lanes up to `2^24` raw
/// (light of 256 colour units; positions within ±512 units).
pub(crate) const HEADROOM: u32 = 5;

/// The caller-provided buffers of a frame, each at least as long as the [`Plan`] says
/// (slices the plan does not need may be empty).
///
/// Made by [`SceneBuffers::new`] with the colour tile, plus the `with_*` buffers the plan asks
/// for; a buffer that is not given is empty.
#[non_exhaustive]
pub struct SceneBuffers<'b, C> {
    /// Colour tile: [`Plan::tile_pixels`].
    pub color: &'b mut [C],
    /// 16-bit depth tile ([`DepthMode::Z16`]): [`Plan::tile_pixels`].
    pub depth16: &'b mut [u16],
    /// 32-bit depth tile ([`DepthMode::Z32`]): [`Plan::tile_pixels`].
    pub depth32: &'b mut [u32],
    /// Shadow map: [`Plan::shadow_texels`].
    pub shadow: &'b mut [u16],
    /// Environment faces, raw Rgb565: [`Plan::environment_texels`].
    pub environment: &'b mut [u16],
    /// Colour band for rendering environment faces: [`Plan::environment_band_texels`].
    pub environment_band: &'b mut [Rgb565],
    /// Depth band for rendering environment faces: [`Plan::environment_band_texels`].
    pub environment_depth: &'b mut [u16],
    /// Sort entries: [`Plan::sort_entries`].
    pub sort: &'b mut [SortEntry],
}

impl<'b, C> SceneBuffers<'b, C> {
    /// The colour tile ([`Plan::tile_pixels`]); every other buffer empty.
    pub fn new(color: &'b mut [C]) -> Self {
        SceneBuffers {
            color,
            depth16: &mut [],
            depth32: &mut [],
            shadow: &mut [],
            environment: &mut [],
            environment_band: &mut [],
            environment_depth: &mut [],
            sort: &mut [],
        }
    }

    /// With a 16-bit depth tile ([`DepthMode::Z16`]: [`Plan::tile_pixels`]).
    pub fn with_depth16(mut self, depth: &'b mut [u16]) -> Self {
        self.depth16 = depth;
        self
    }

    /// With a 32-bit depth tile ([`DepthMode::Z32`]: [`Plan::tile_pixels`]).
    pub fn with_depth32(mut self, depth: &'b mut [u32]) -> Self {
        self.depth32 = depth;
        self
    }

    /// With a shadow map ([`Plan::shadow_texels`]).
    pub fn with_shadow(mut self, shadow: &'b mut [u16]) -> Self {
        self.shadow = shadow;
        self
    }

    /// With environment faces ([`Plan::environment_texels`]) and the colour and depth bands
    /// they are rendered with ([`Plan::environment_band_texels`] each).
    pub fn with_environment(
        mut self,
        faces: &'b mut [u16],
        band: &'b mut [Rgb565],
        depth: &'b mut [u16],
    ) -> Self {
        self.environment = faces;
        self.environment_band = band;
        self.environment_depth = depth;
        self
    }

    /// With sort entries ([`Plan::sort_entries`]).
    pub fn with_sort(mut self, sort: &'b mut [SortEntry]) -> Self {
        self.sort = sort;
        self
    }
}

/// The buffers' lengths.
impl<C> core::fmt::Debug for SceneBuffers<'_, C> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SceneBuffers")
            .field("color", &self.color.len())
            .field("depth16", &self.depth16.len())
            .field("depth32", &self.depth32.len())
            .field("shadow", &self.shadow.len())
            .field("environment", &self.environment.len())
            .field("environment_band", &self.environment_band.len())
            .field("environment_depth", &self.environment_depth.len())
            .field("sort", &self.sort.len())
            .finish()
    }
}

/// What a frame did, per effect: a disabled effect shows zero work here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct SceneStats {
    /// The colour passes' counters (summed over tiles).
    pub frame: Stats,
    /// Shadow-map texels written.
    pub shadow_texels_written: u32,
    /// Cube-map faces rendered (dynamic reflections).
    pub cube_faces_rendered: u32,
    /// Sort entries filled (painter's mode and transparency), summed over tiles.
    pub sort_entries: u32,
    /// Passes run.
    pub passes: u32,
}

/// Why a frame could not be rendered.
///
/// [`SceneRenderError::BufferTooSmall`] is a buffer shorter than the plan says; with buffers of
/// the plan's sizes a frame fails only on the display ([`SceneRenderError::Target`]): every
/// value the passes convert was checked by [`Plan::new`], and the sorted draws get the entries
/// the plan counted.
///
/// ```
/// use fixel::scene::{SceneError, SceneRenderError};
/// let e = SceneRenderError::<core::convert::Infallible>::BufferTooSmall {
///     what: "sort entries",
///     needed: 1984,
///     given: 100,
/// };
/// assert_eq!(e.to_string(), "the sort entries buffer holds 100 elements, the plan needs 1984");
/// let e = SceneRenderError::<core::convert::Infallible>::Scene(SceneError::MissingNormals(2));
/// assert_eq!(e.to_string(), "the scene was refused: object 2 is lit but its mesh has no normals");
/// ```
#[derive(Debug)]
#[non_exhaustive]
pub enum SceneRenderError<E> {
    /// The scene is invalid (as [`Plan::new`] would say).
    Scene(SceneError),
    /// A buffer is shorter than the plan needs.
    BufferTooSmall {
        /// Which buffer.
        what: &'static str,
        /// Elements needed.
        needed: usize,
        /// Elements given.
        given: usize,
    },
    /// A sorted draw needs more entries than [`SceneBuffers::sort`] holds
    /// ([`crate::order::SortedMesh::sort`]).
    Draw(DrawError),
    /// The renderer refused the tile configuration.
    Config(crate::pipeline::ConfigError),
    /// The display failed.
    Target(E),
}

impl<E: fmt::Display> fmt::Display for SceneRenderError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneRenderError::Scene(e) => write!(f, "the scene was refused: {e}"),
            SceneRenderError::BufferTooSmall {
                what,
                needed,
                given,
            } => write!(
                f,
                "the {what} buffer holds {given} elements, the plan needs {needed}"
            ),
            SceneRenderError::Draw(e) => write!(f, "a sorted draw failed: {e}"),
            SceneRenderError::Config(e) => {
                write!(f, "the tile renderer refused the settings: {e}")
            }
            SceneRenderError::Target(e) => write!(f, "the display failed: {e}"),
        }
    }
}

impl<E: core::error::Error + 'static> core::error::Error for SceneRenderError<E> {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            SceneRenderError::Scene(e) => Some(e),
            SceneRenderError::BufferTooSmall { .. } => None,
            SceneRenderError::Draw(e) => Some(e),
            SceneRenderError::Config(e) => Some(e),
            SceneRenderError::Target(e) => Some(e),
        }
    }
}

impl<E> From<SceneError> for SceneRenderError<E> {
    fn from(e: SceneError) -> Self {
        SceneRenderError::Scene(e)
    }
}

impl<E> From<DrawError> for SceneRenderError<E> {
    fn from(e: DrawError) -> Self {
        SceneRenderError::Draw(e)
    }
}

/// The camera's `projection · view` for a `width x height` target, in `f32` (the product
/// order of [`crate::scenes::s1_mvp`], so that a scene and its Rust version get the same
/// bits).
pub(crate) fn camera_matrices(
    scene: &Scene<'_>,
    width: u32,
    height: u32,
) -> Result<Mat4F, SceneError> {
    let c = &scene.camera;
    let fov = c.fov_y_degrees * (core::f32::consts::PI / 180.0);
    let proj = Mat4F::perspective(fov, width as f32 / height as f32, c.near, c.far)?;
    let view = Mat4F::look_at(c.eye, c.target, c.up)?;
    Ok(proj.mul(&view))
}

/// The scene's lights in the lighting stage's form.
fn scene_lights(scene: &Scene<'_>) -> Result<Lights<K>, SceneError> {
    let a = Intensity::from_f32(scene.ambient)?;
    let mut lights = Lights::<K>::new([a; 3]);
    for l in scene.lights {
        let c = [l.color.r(), l.color.g(), l.color.b()].map(|c| c as f32 / 255.0);
        let light = match l.source {
            super::SceneLightSource::Directional { direction } => Light::directional(direction, c)?,
            super::SceneLightSource::Point { position } => Light::point(position, c)?,
        };
        lights.push(light)?;
    }
    Ok(lights)
}

/// A dynamic or static environment as the fragment shader samples it.
type EnvMap<'s> = CubeMap<'s, format::Rgb565>;

const TEXTURES: Features = Features::TEXTURE_RGB565
    .union(Features::TEXTURE_RGB888)
    .union(Features::TEXTURE_GRAY8)
    .union(Features::TEXTURE_RGBA8888)
    .union(Features::TEXTURE_ARGB4444)
    .union(Features::TEXTURE_PALETTE8);
const REFLECTIONS: Features = Features::STATIC_REFLECTION.union(Features::DYNAMIC_REFLECTION);
const PHONG_REFLECT: Features = Features::PHONG.union(REFLECTIONS);
const FLAT_GOURAUD: Features = Features::FLAT.union(Features::GOURAUD);
const CUTOUT_BLEND: Features = Features::CUTOUT.union(Features::BLEND);
const SORTED: Features = Features::BLEND.union(Features::PAINTER);

/// Whether `P` has any feature of `f` (a constant after monomorphisation).
#[inline(always)]
const fn any<P: Profile>(f: Features) -> bool {
    P::FEATURES.intersects(f)
}

/// [`SceneTexture::sample_q8`] with the formats, filters and wraps of profile `P` only.
#[inline(always)]
fn sample_q8<P: Profile>(
    t: &SceneTexture<'_>,
    filter: FilterMode,
    wrap_u: WrapMode,
    wrap_v: WrapMode,
    u: Scalar,
    v: Scalar,
) -> [u16; 4] {
    macro_rules! by_format {
        ($t:expr) => {
            sample_format_q8::<P, _>($t, filter, wrap_u, wrap_v, u, v)
        };
    }
    match t {
        SceneTexture::Rgb565(t) if has::<P>(Features::TEXTURE_RGB565) => by_format!(t),
        SceneTexture::Rgb888(t) if has::<P>(Features::TEXTURE_RGB888) => by_format!(t),
        SceneTexture::Gray8(t) if has::<P>(Features::TEXTURE_GRAY8) => by_format!(t),
        SceneTexture::Rgba8888(t) if has::<P>(Features::TEXTURE_RGBA8888) => by_format!(t),
        SceneTexture::Argb4444(t) if has::<P>(Features::TEXTURE_ARGB4444) => by_format!(t),
        SceneTexture::Palette8(t) if has::<P>(Features::TEXTURE_PALETTE8) => by_format!(t),
        // Not compiled: `render_with` refused the plan.
        _ => [255 << 8; 4],
    }
}

/// One texture's sample with the filters and wraps of profile `P` only.
#[inline(always)]
fn sample_format_q8<P: Profile, F: crate::shade::texture::TexelFormat>(
    t: &Texture<'_, F>,
    filter: FilterMode,
    wrap_u: WrapMode,
    wrap_v: WrapMode,
    u: Scalar,
    v: Scalar,
) -> [u16; 4] {
    use crate::shade::texture::{ClampToEdge, MirroredRepeat, Repeat};
    const R: Features = Features::REPEAT;
    const C: Features = Features::CLAMP;
    const M: Features = Features::MIRROR;
    macro_rules! wraps {
        (|$wu:ident, $wv:ident| $body:expr) => {{
            macro_rules! arm {
                ($a:ty, $b:ty) => {{
                    type $wu = $a;
                    type $wv = $b;
                    $body
                }};
            }
            use WrapMode::{Clamp, Mirror, Repeat as Rep};
            match (wrap_u, wrap_v) {
                (Rep, Rep) if has::<P>(R) => arm!(Repeat, Repeat),
                (Rep, Clamp) if has::<P>(R.union(C)) => arm!(Repeat, ClampToEdge),
                (Rep, Mirror) if has::<P>(R.union(M)) => arm!(Repeat, MirroredRepeat),
                (Clamp, Rep) if has::<P>(C.union(R)) => arm!(ClampToEdge, Repeat),
                (Clamp, Clamp) if has::<P>(C) => arm!(ClampToEdge, ClampToEdge),
                (Clamp, Mirror) if has::<P>(C.union(M)) => arm!(ClampToEdge, MirroredRepeat),
                (Mirror, Rep) if has::<P>(M.union(R)) => arm!(MirroredRepeat, Repeat),
                (Mirror, Clamp) if has::<P>(M.union(C)) => arm!(MirroredRepeat, ClampToEdge),
                (Mirror, Mirror) if has::<P>(M) => arm!(MirroredRepeat, MirroredRepeat),
                // Not compiled: `render_with` refused the plan.
                _ => [255 << 8; 4],
            }
        }};
    }
    match filter {
        FilterMode::Nearest if has::<P>(Features::NEAREST) => wraps!(|WU, WV| {
            let c = t.sample::<Nearest, WU, WV>(u, v);
            [c.r, c.g, c.b, c.a].map(|x| (x as u16) << 8)
        }),
        FilterMode::Bilinear if has::<P>(Features::BILINEAR) => {
            wraps!(|WU, WV| t.bilinear_q8::<WU, WV>(u, v))
        }
        // Not compiled: `render_with` refused the plan.
        _ => [255 << 8; 4],
    }
}

/// Everything the general shaders of one draw need (per draw, per view).
#[derive(Clone, Copy)]
pub(crate) struct Surface<'s> {
    kind: LightingKind,
    /// Unlit vertex colours in lanes 0..3 (Q16.16 colour units), perspective-corrected.
    vertex_colors: bool,
    base: Rgb888,
    alpha: u8,
    texture: Option<(SceneTexture<'s>, WrapMode, WrapMode)>,
    filter: FilterMode,
    uv: usize,
    light_space: usize,
    /// Lane of `n·l` (flat and Gouraud draws that receive a shadow).
    n_dot_l: usize,
    lighting: Lighting<K>,
    /// `A_c` raw Q16.16 intensity (the same for the three channels).
    ambient: u32,
    shadow: Option<ShadowLookup<'s>>,
    env: Option<EnvMap<'s>>,
    eye: [i32; 3],
    transforms: Transforms,
    cutout: bool,
    blend: bool,
}

/// The shadow map as the shaders see it: the map, the light and the filter.
#[derive(Clone, Copy)]
pub(crate) struct ShadowLookup<'s> {
    map: crate::shade::shadow::ShadowView<'s>,
    light: LightSpace,
    filter: super::ShadowFilterMode,
}

impl ShadowLookup<'_> {
    /// The light-space lanes of a model-space position (the world point the pass saw).
    #[inline]
    fn light_space(&self, model: &Mat4, p: Vec3) -> Option<[i32; 3]> {
        let w = LightSpace::world_position(model, p)?;
        Some(self.light.lanes(w).map(|s| s.to_bits()))
    }

    /// Visibility `0..=255` at light-space lanes `ls` for a surface with `n·l` (Q16.16).
    #[inline]
    fn visibility<P: Profile>(&self, ls: [i32; 3], n_dot_l: Scalar) -> u32 {
        use super::ShadowFilterMode as M;
        use crate::shade::shadow::{Pcf2x2, Pcf3x3, SingleTap};
        let ls = ls.map(Scalar::from_bits);
        (match self.filter {
            M::None if has::<P>(Features::SHADOW_SINGLE) => {
                self.map.visibility::<SingleTap>(&ls, n_dot_l)
            }
            M::Pcf2x2 if has::<P>(Features::SHADOW_PCF2X2) => {
                self.map.visibility::<Pcf2x2>(&ls, n_dot_l)
            }
            M::Pcf3x3 if has::<P>(Features::SHADOW_PCF3X3) => {
                self.map.visibility::<Pcf3x3>(&ls, n_dot_l)
            }
            // Not compiled: `render_with` refused the plan.
            _ => 255,
        }) as u32
    }

    /// `n·l` for a unit normal, Q16.16.
    #[inline]
    fn n_dot_l(&self, n: crate::shade::light::Unit3) -> Scalar {
        let l = self.light.toward_light();
        let n = n.to_bits();
        // Q2.30 · Q16.16: products below 2^47, the sum below 2^49.
        let d = (n[0] as i64 * l.x.to_bits() as i64
            + n[1] as i64 * l.y.to_bits() as i64
            + n[2] as i64 * l.z.to_bits() as i64)
            >> 30;
        Scalar::from_bits(d as i32)
    }
}

/// `floor(n / 255)` for `n < 2^48`, by a multiply and a shift (a 64-bit division is a library
/// call on a Cortex-M). With `M = ceil(2^55 / 255)`: `2^55 mod 255 = 2^(55 mod 8) = 128`
/// (`2^8 ≡ 1`), so `255·M - 2^55 = 127` and `n·M / 2^55 = n/255 + 127·n / (255·2^55)`; for
/// `n = 255q + r` (`r <= 254`) that stays below `q + 1` while `127·n < 2^55`, that is
/// `n < 2^48`. `n·M < 2^48 · 2^48` fits `u128`. On a 32-bit target, `n < 2^32` takes
/// [`div255_u32`] (one 32x32-bit multiply instead of a 64x64-bit one).
#[inline(always)]
fn div255(n: u64) -> u64 {
    if NARROW && n >> 32 == 0 {
        return div255_u32(n as u32) as u64;
    }
    const M: u128 = (1u128 << 55).div_ceil(255);
    ((n as u128 * M) >> 55) as u64
}

/// `floor(n / 255)` for every `u32`: [`div255`]'s argument with `M = ceil(2^39 / 255) =
/// 0x8080_8081` (`255·M - 2^39 = 127`, exact while `127·n < 2^39`).
#[inline(always)]
fn div255_u32(n: u32) -> u32 {
    const M: u64 = (1u64 << 39).div_ceil(255);
    ((n as u64 * M) >> 39) as u32
}

/// `n / 255` rounded toward zero (Rust's `/`), for `|n| < 2^48`.
#[inline(always)]
fn div255_signed(n: i64) -> i64 {
    let q = div255(n.unsigned_abs()) as i64;
    if n < 0 {
        -q
    } else {
        q
    }
}

#[inline(always)]
fn lane(v: &[i32], i: usize) -> i32 {
    v.get(i).copied().unwrap_or(0)
}

/// Lane `i` of a fragment's lanes, raw (0 past the end).
#[inline(always)]
fn at(v: &[Scalar], i: usize) -> i32 {
    v.get(i).map_or(0, |s| s.to_bits())
}

#[inline(always)]
fn set(v: &mut [i32], i: usize, x: i32) {
    if let Some(l) = v.get_mut(i) {
        *l = x;
    }
}

fn rgb(t: Rgba8) -> Rgb888 {
    Rgb888::new(t.r, t.g, t.b)
}

impl Surface<'_> {
    /// The base colour with 8 fraction bits per channel (`255 << 8` = full) and the alpha at
    /// a fragment. A texel is kept to 8 fraction bits ([`SceneTexture::sample_q8`]) through
    /// the material colour and the lighting, so the fragment's colour is rounded once.
    #[inline(always)]
    fn base_at<P: Profile>(&self, v: &[Scalar]) -> ([u32; 3], u8) {
        match self.texture {
            Some((t, wu, wv)) if any::<P>(TEXTURES) => {
                let u = Scalar::from_bits(at(v, self.uv));
                let w = Scalar::from_bits(at(v, self.uv + 1));
                let tx = sample_q8::<P>(&t, self.filter, wu, wv, u, w);
                let m = [self.base.r(), self.base.g(), self.base.b()];
                let mut base = [0u32; 3];
                each_lane::<3>(|c| {
                    let (Some(o), Some(&t), Some(&m)) = (base.get_mut(c), tx.get(c), m.get(c))
                    else {
                        return;
                    };
                    *o = if m == 255 {
                        t as u32
                    } else {
                        // <= 255·2^8 · 255 < 2^24; rounded, still 8 fraction bits.
                        (t as u32 * m as u32 + 127) / 255
                    };
                });
                // round(a·alpha / (255·2^8)): < 2^24.
                let alpha = (tx[3] as u32 * self.alpha as u32 + 255 * 128) / (255 * 256);
                (base, alpha as u8)
            }
            _ => (
                [
                    (self.base.r() as u32) << 8,
                    (self.base.g() as u32) << 8,
                    (self.base.b() as u32) << 8,
                ],
                self.alpha,
            ),
        }
    }

    /// The lit colour at a fragment and its alpha.
    #[inline(always)]
    fn color_at<P: Profile>(&self, v: &[Scalar]) -> (Rgb888, u8) {
        let (b, alpha) = self.base_at::<P>(v);
        let round8 = |q: u32| ((q + 128) >> 8).min(255) as u8;
        let base8 = || Rgb888::new(round8(b[0]), round8(b[1]), round8(b[2]));
        let vis = match &self.shadow {
            Some(sh) if has::<P>(Features::SHADOWS) => {
                let n_dot_l = match self.kind {
                    LightingKind::Phong if has::<P>(Features::PHONG) => {
                        sh.n_dot_l(normalize([at(v, 0), at(v, 1), at(v, 2)]))
                    }
                    _ => Scalar::from_bits(at(v, self.n_dot_l)),
                };
                sh.visibility::<P>(
                    [
                        at(v, self.light_space),
                        at(v, self.light_space + 1),
                        at(v, self.light_space + 2),
                    ],
                    n_dot_l,
                )
            }
            _ => 255,
        };
        match self.kind {
            LightingKind::Unlit if self.vertex_colors && has::<P>(Features::VERTEX_COLORS) => {
                let ch = |k: usize| ((at(v, k) + (1 << 15)) >> 16).clamp(0, 255) as u8;
                (Rgb888::new(ch(0), ch(1), ch(2)), alpha)
            }
            LightingKind::Unlit if has::<P>(Features::UNLIT) => (base8(), alpha),
            LightingKind::Flat | LightingKind::Gouraud if any::<P>(FLAT_GOURAUD) => {
                // Lanes 0..3: white-base light (Q16.16 colour units, ambient included);
                // 3..6: specular light.
                let amb = 255 * self.ambient as i64; // Q16.16 colour units, < 2^24
                let mut o = [0u8; 3];
                // Channel by channel, written out (each_lane: no loop through memory).
                each_lane::<3>(|c| {
                    let Some(o) = o.get_mut(c) else { return };
                    let d = at(v, c);
                    let s = at(v, 3 + c).max(0) as u32;
                    // lit lies between amb and d: in [0, 2^31) after the max; spec <= s.
                    let (lit, spec) = match vis {
                        255 => (d.max(0) as u32, s),
                        _ => (
                            (amb + div255_signed(vis as i64 * (d as i64 - amb))).max(0) as u32,
                            div255(vis as u64 * s as u64) as u32,
                        ),
                    };
                    // base·lit/255 + vis·s/255, Q16.16 colour units: base (8 fraction bits,
                    // < 2^16) · lit < 2^47, so the quotient is below 2^31 and the sum below
                    // 2^32. floor(n / (255·256)) = floor(floor(n / 256) / 255), n >= 0.
                    let q = div255((b[c] as u64 * lit as u64) >> 8) as u32;
                    // Rounded to a channel and saturated; the additions saturate only where
                    // the channel is 255 anyway.
                    let sum = q.saturating_add(spec).saturating_add(1 << 15);
                    *o = (sum >> 16).min(255) as u8;
                });
                (Rgb888::new(o[0], o[1], o[2]), alpha)
            }
            LightingKind::Phong if has::<P>(Features::PHONG) => {
                let n = normalize([at(v, 0), at(v, 1), at(v, 2)]);
                let p = [at(v, 3), at(v, 4), at(v, 5)];
                let full = self.lighting.evaluate_q8(b.map(|c| c as u16), 255, n, p);
                let mut o = [0u8; 3];
                each_lane::<3>(|c| {
                    let (Some(o), Some(&f), Some(&bc)) = (o.get_mut(c), full.get(c), b.get(c))
                    else {
                        return;
                    };
                    let q = match vis {
                        255 => f as i64,
                        _ => {
                            // Q16.16 colour units: base (Q8, < 2^16) · ambient (<= 2^16) >> 8.
                            let amb = ((bc as u64 * self.ambient as u64) >> 8) as i64;
                            amb + div255_signed(vis as i64 * (f as i64 - amb))
                        }
                    };
                    *o = ((q + (1 << 15)) >> 16).clamp(0, 255) as u8;
                });
                (Rgb888::new(o[0], o[1], o[2]), alpha)
            }
            LightingKind::Reflect if any::<P>(REFLECTIONS) => {
                let r = reflect(
                    [at(v, 0), at(v, 1), at(v, 2)],
                    [at(v, 3), at(v, 4), at(v, 5)],
                    self.eye,
                );
                let c = match (&self.env, self.filter) {
                    (Some(env), FilterMode::Nearest) if has::<P>(Features::NEAREST) => {
                        env.sample::<Nearest>(r)
                    }
                    (Some(env), FilterMode::Bilinear) if has::<P>(Features::BILINEAR) => {
                        env.sample::<Bilinear>(r)
                    }
                    _ => {
                        let c = base8();
                        Rgba8::opaque(c.r(), c.g(), c.b())
                    }
                };
                (rgb(c), alpha)
            }
            // Not compiled: `render_with` refused the plan.
            _ => (base8(), alpha),
        }
    }
}

/// The reflection vector `r = 2(v·n)n - v` for the (unnormalised) normal `n` at world
/// position `p` seen from `eye`, as a Q16.16 direction (any length).
#[inline]
fn reflect(n: [i32; 3], p: [i32; 3], eye: [i32; 3]) -> Vec3 {
    let n = normalize(n).to_bits();
    let view = Unit3Ext::diff(eye, p);
    // Q2.30 · Q2.30: three products below 2^60, the sum below 2^62.
    let d = (n[0] as i64 * view[0] as i64
        + n[1] as i64 * view[1] as i64
        + n[2] as i64 * view[2] as i64)
        >> 30;
    // r = 2d·n - v in Q2.30 (|r| <= 3·2^30), then to Q16.16.
    let r = |k: usize| (((2 * d * n[k] as i64) >> 30) - view[k] as i64) >> 14;
    Vec3::from_bits(r(0) as i32, r(1) as i32, r(2) as i32)
}

struct Unit3Ext;
impl Unit3Ext {
    /// `normalize(a - b)` for two positions within `±2^30` raw, as Q2.30 components.
    #[inline(always)]
    fn diff(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
        let d = [0, 1, 2].map(|k| (a[k] as i64 - b[k] as i64).clamp(-(1 << 30), 1 << 30) as i32);
        normalize(d).to_bits()
    }
}

/// The general vertex shader of [`Surface`] draws.
pub(crate) struct SurfaceVs<'s, P, const N: usize>(&'s Surface<'s>, PhantomData<P>);

impl<P: Profile, const N: usize> VertexShader<N> for SurfaceVs<'_, P, N> {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<N>> {
        let s = self.0;
        let position = s.transforms.mvp().transform_clip(v.position)?;
        let mut lanes = [0i32; N];
        let p = s.transforms.world_position(v.position)?;
        match s.kind {
            LightingKind::Unlit if s.vertex_colors && has::<P>(Features::VERTEX_COLORS) => {
                // Q16.16 colour units (< 2^24, the perspective headroom's bound).
                let c = v.color?;
                for (k, c) in [c.r(), c.g(), c.b()].into_iter().enumerate() {
                    set(&mut lanes, k, (c as i32) << 16);
                }
            }
            LightingKind::Flat if has::<P>(Features::FLAT) => {
                for (k, c) in p.iter().enumerate() {
                    set(&mut lanes, k, *c);
                }
            }
            LightingKind::Gouraud if has::<P>(Features::GOURAUD) => {
                let n = s.transforms.world_normal(v.normal?);
                let (d, sp) = s.lighting.evaluate_split(n, p);
                for k in 0..3 {
                    set(&mut lanes, k, d[k] as i32);
                    set(&mut lanes, 3 + k, sp[k] as i32);
                }
            }
            LightingKind::Phong | LightingKind::Reflect if any::<P>(PHONG_REFLECT) => {
                let n = s.transforms.world_normal(v.normal?).to_vec3();
                let n = [n.x, n.y, n.z].map(|c| c.to_bits());
                for k in 0..3 {
                    set(&mut lanes, k, n[k]);
                    set(&mut lanes, 3 + k, p[k]);
                }
            }
            // Not compiled: `render_with` refused the plan.
            _ => {}
        }
        if s.texture.is_some() && any::<P>(TEXTURES) {
            let uv = v.uv?;
            set(&mut lanes, s.uv, uv[0].to_bits());
            set(&mut lanes, s.uv + 1, uv[1].to_bits());
        }
        if let Some(sh) = s.shadow.as_ref().filter(|_| has::<P>(Features::SHADOWS)) {
            let ls = sh.light_space(&s.transforms.model(), v.position)?;
            for (k, c) in ls.iter().enumerate() {
                set(&mut lanes, s.light_space + k, *c);
            }
            if s.kind == LightingKind::Gouraud {
                let n = s.transforms.world_normal(v.normal?);
                set(&mut lanes, s.n_dot_l, sh.n_dot_l(n).to_bits());
            }
        }
        if let Some(w) = lanes.last_mut() {
            *w = position.w_scalar().to_bits();
        }
        Some(ClipVertex {
            position,
            varyings: lanes.map(Scalar::from_bits),
        })
    }
}

/// The general fragment shader of [`Surface`] draws; `OPAQUE` draws never discard and never
/// read the tile.
pub(crate) struct SurfaceFs<'s, P, const N: usize, const OPAQUE: bool>(
    &'s Surface<'s>,
    PhantomData<P>,
);

impl<P: Profile, const N: usize, const OPAQUE: bool, C> FragmentShader<N, C>
    for SurfaceFs<'_, P, N, OPAQUE>
where
    C: From<Rgb888> + Blend,
{
    const MAY_DISCARD: bool = !OPAQUE;
    const READS_TARGET: bool = !OPAQUE;
    const PREPARES: bool = true;

    #[inline]
    fn prepare(&self, lanes: &mut [[i32; N]; 3]) {
        let s = self.0;
        if s.kind == LightingKind::Flat && has::<P>(Features::FLAT) {
            // Light the face once: the white-base and specular light at its centroid, written
            // to all three vertices.
            let p = lanes.map(|l| [lane(&l, 0), lane(&l, 1), lane(&l, 2)]);
            let n = crate::shade::light::face_normal(p[0], p[1], p[2]);
            let third = |k: usize| {
                let sum = p[0][k] as i64 + p[1][k] as i64 + p[2][k] as i64;
                (sum / 3) as i32
            };
            let c = [third(0), third(1), third(2)];
            let (d, sp) = s.lighting.evaluate_split(n, c);
            let nl = s
                .shadow
                .filter(|_| has::<P>(Features::SHADOWS))
                .map(|sh| sh.n_dot_l(n).to_bits());
            for l in lanes.iter_mut() {
                for k in 0..3 {
                    set(l, k, d[k] as i32);
                    set(l, 3 + k, sp[k] as i32);
                }
                if let Some(nl) = nl {
                    set(l, s.n_dot_l, nl);
                }
            }
        }
        if let Some((_, wu, wv)) = s.texture.filter(|_| any::<P>(TEXTURES)) {
            rebase::<P, N>(wu, lanes, s.uv);
            rebase::<P, N>(wv, lanes, s.uv + 1);
        }
    }

    #[inline]
    fn shade(&self, v: &[Scalar; N]) -> Option<C> {
        let (c, a) = self.0.color_at::<P>(v);
        if !OPAQUE && self.0.cutout && a < 128 {
            return None;
        }
        Some(C::from(c))
    }

    #[inline]
    fn shade_over(&self, v: &[Scalar; N], dst: &C) -> Option<C> {
        let (c, a) = self.0.color_at::<P>(v);
        if self.0.cutout && a < 128 {
            return None;
        }
        if self.0.blend && has::<P>(Features::BLEND) {
            Some(C::from(c).blend_over(*dst, a))
        } else {
            Some(C::from(c))
        }
    }
}

/// Rebases texture-coordinate lane `l` by whole periods (see [`crate::shade::texture`]).
#[inline]
fn rebase<P: Profile, const N: usize>(w: WrapMode, lanes: &mut [[i32; N]; 3], l: usize) {
    use crate::shade::texture::{rebase_lane, ClampToEdge, MirroredRepeat, Repeat};
    if l >= N {
        return;
    }
    match w {
        WrapMode::Repeat if has::<P>(Features::REPEAT) => rebase_lane::<Repeat, N>(lanes, l),
        WrapMode::Clamp if has::<P>(Features::CLAMP) => rebase_lane::<ClampToEdge, N>(lanes, l),
        WrapMode::Mirror if has::<P>(Features::MIRROR) => {
            rebase_lane::<MirroredRepeat, N>(lanes, l)
        }
        // Not compiled: `render_with` refused the plan.
        _ => {}
    }
}

/// One view of the scene: a camera (or light, or cube face) and its viewport.
#[derive(Clone, Copy)]
struct View {
    vp: Mat4F,
    eye: [f32; 3],
    /// Flip every cull mode (a mirroring projection).
    mirror: bool,
}

/// A draw ready to go: its plan and shaders' state for one view.
struct PreparedDraw<'s> {
    plan: DrawPlan,
    object: &'s Object<'s>,
    surface: Surface<'s>,
    state: RenderState,
}

fn flip(c: CullMode) -> CullMode {
    match c {
        CullMode::None => CullMode::None,
        CullMode::Back => CullMode::Front,
        CullMode::Front => CullMode::Back,
    }
}

/// The centre of an object's bounding box in world space.
fn object_centre(o: &Object<'_>) -> [f32; 3] {
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in o.mesh.positions() {
        let p = [p.x, p.y, p.z].map(|c| c.to_num::<f32>());
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if lo[0] > hi[0] {
        return [0.0; 3];
    }
    let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let m = &o.model.0;
    [0, 1, 2].map(|r| m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2] + m[r][3])
}

fn prepare<'s>(
    scene: &Scene<'s>,
    o: &'s Object<'s>,
    plan: &DrawPlan,
    view: &View,
    lights: &Lights<K>,
    shadow: Option<ShadowLookup<'s>>,
    env: Option<EnvMap<'s>>,
) -> Result<PreparedDraw<'s>, SceneError> {
    let m = &o.material;
    let transforms = Transforms::new(&o.model, &view.vp)?;
    let eye = Vec3::from_f32(view.eye[0], view.eye[1], view.eye[2])?;
    let lit = Material::new(
        m.color,
        1.0,
        m.specular as f32 / 255.0,
        m.shininess.clamp(1, 255) as u8,
    )?;
    let lighting = Lighting::new(lights, &lit, eye)?;
    let l = &plan.lanes;
    let uv = (l.color + l.light + l.normal_position) as usize;
    let surface = Surface {
        kind: plan.lighting,
        vertex_colors: plan.lighting == LightingKind::Unlit && l.color == 3,
        base: m.color,
        alpha: m.alpha,
        texture: if plan.textured {
            m.texture.map(|t| (t.texture, t.wrap_u, t.wrap_v))
        } else {
            None
        },
        filter: scene.settings.filter,
        uv,
        light_space: uv + l.uv as usize,
        n_dot_l: uv + (l.uv + l.light_space) as usize,
        lighting,
        ambient: Intensity::from_f32(scene.ambient)?.to_bits(),
        shadow: if plan.shadow_light.is_some() {
            shadow
        } else {
            None
        },
        env: match (plan.lighting, m.reflection) {
            (LightingKind::Reflect, Reflection::Static(c)) => Some(*c),
            (LightingKind::Reflect, Reflection::Dynamic) => env,
            _ => None,
        },
        eye: [eye.x, eye.y, eye.z].map(|c| c.to_bits()),
        transforms,
        cutout: plan.opacity != Opacity::Opaque,
        blend: plan.opacity == Opacity::Blend,
    };
    let depth = match plan.opacity {
        Opacity::Blend => DepthState {
            test: DepthTest::Less,
            write: false,
        },
        _ => DepthState::default(),
    };
    let cull = if view.mirror { flip(o.cull) } else { o.cull };
    Ok(PreparedDraw {
        plan: *plan,
        object: o,
        surface,
        state: RenderState { cull, depth },
    })
}

/// The squared eye distance of an object's centre, for object ordering.
fn eye_distance(o: &Object<'_>, view: &View) -> f32 {
    let c = object_centre(o);
    let e = view.eye;
    (c[0] - e[0]) * (c[0] - e[0]) + (c[1] - e[1]) * (c[1] - e[1]) + (c[2] - e[2]) * (c[2] - e[2])
}

/// Draws `mesh` with `vs`/`fs` into `tile`, through a per-tile back-to-front sort when
/// `sort` is given, visiting only the triangle groups `rows` says reach the tile's row of
/// tiles (every triangle without it); returns the sort entries used.
#[allow(clippy::too_many_arguments)]
fn go<P: Profile, const N: usize, C, D, VS, FS>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    mesh: &crate::mesh::Mesh<'_>,
    mvp: &Mat4,
    vs: &VS,
    fs: &FS,
    state: &RenderState,
    sort: Option<&mut [SortEntry]>,
    rows: Option<DrawRows<'_>>,
) -> Result<u32, DrawError>
where
    D: DepthFormat,
    VS: VertexShader<N>,
    FS: FragmentShader<N, C>,
{
    let planes = TilePlanes::new(vp, tile.rect());
    if N > CACHED_LANES || !P::VERTEX_CACHE {
        let src = TileCulled {
            src: OnTheFly { mesh, shader: vs },
            mesh,
            mvp,
            planes,
            rows,
        };
        return draw_culled::<P, N, C, D, _, FS>(tile, vp, &src, fs, state, sort);
    }
    let mut cache = VertexCache::<N, VERTEX_CACHE>::new();
    let src = TileCulled {
        src: CachedOnTheFly::new(mesh, vs, &mut cache),
        mesh,
        mvp,
        planes,
        rows,
    };
    draw_culled::<P, N, C, D, _, FS>(tile, vp, &src, fs, state, sort)
}

/// [`go`]'s draw of a source, sorted when `sort` is given.
fn draw_culled<P: Profile, const N: usize, C, D, Src, FS>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    src: &Src,
    fs: &FS,
    state: &RenderState,
    sort: Option<&mut [SortEntry]>,
) -> Result<u32, DrawError>
where
    D: DepthFormat,
    Src: VertexSource<N>,
    FS: FragmentShader<N, C>,
{
    match sort {
        Some(entries) if any::<P>(SORTED) => {
            let sorted = SortedMesh::sort(vp, src, state.cull, DepthKey::Centroid, entries)?;
            draw_depth_less::<P, N, C, D, _, FS>(tile, &sorted, fs, state);
            Ok(sorted.stats().sorted)
        }
        _ => {
            draw_depth_less::<P, N, C, D, _, FS>(tile, src, fs, state);
            Ok(0)
        }
    }
}

/// A scene draw's depth test is [`DepthTest::Less`], written unless the object is blended
/// ([`prepare`]); the raster loops without writes are compiled only for profiles with
/// blending.
fn draw_depth_less<P: Profile, const N: usize, C, D, Src, FS>(
    tile: &mut Tile<'_, C, D>,
    src: &Src,
    fs: &FS,
    state: &RenderState,
) where
    D: DepthFormat,
    Src: VertexSource<N>,
    FS: FragmentShader<N, C>,
{
    if any::<P>(Features::BLEND) {
        tile.draw_source_in::<LessDepthAnyWrite, N, _, _>(src, fs, state)
    } else {
        tile.draw_source_in::<LessDepth<true>, N, _, _>(src, fs, state)
    }
}

/// Slots of the vertex cache of a draw in a tile ([`CachedOnTheFly`]) with at most
/// [`CACHED_LANES`] lanes: `16·(20 + 4·N)` bytes of stack while the draw runs (768 with 7
/// lanes). In a mesh of rings whose triangles go
/// quad by quad along a pair of rings (the torus and the ball of S3 have 24 vertices per
/// ring: the four corners of a quad land in four different slots), each vertex is shaded about
/// once per pair of rings it borders (twice) instead of once per triangle (six times); a
/// cached vertex is the value the shader computes again, so the output is the same bits.
const VERTEX_CACHE: usize = 16;

/// Draws with more lanes than this (the general shader's 13-lane class: 1,152 bytes of cache)
/// shade on the fly, and so do all draws of a profile without [`Profile::VERTEX_CACHE`].
const CACHED_LANES: usize = 7;

/// The half-spaces outside a tile, in clip space: a triangle whose three clip positions are all
/// in one of them draws nothing in the tile.
///
/// Screen `x = (1 + x/w)·W/2` and `y = (1 - y/w)·H/2` (`crate::pipeline::viewport`). With the
/// tile's columns `c0..c1` and rows `r0..r1` widened by a margin of one pixel (more than the
/// half sub-pixel that snapping moves a vertex), a point is left of the tile when
/// `W·x - (2(c0 - 1) - W)·w < 0`, right of it when `W·x - (2(c1 + 1) - W)·w > 0`, above when
/// `H·y - (H - 2(r0 - 1))·w > 0` and below when `H·y - (H - 2(r1 + 1))·w < 0`. Each is a linear
/// half-space of homogeneous space, so when three vertices are in one, so is every point of
/// their triangle, whatever the signs of `w` (the clipped, visible part included): the test
/// never drops a triangle that would draw a pixel in the tile. Bit budget: `|x|, |y|, |w| < 2^31`
/// raw, the coefficients `|·| <= 3·4096 + 2 < 2^14`, so each product is below `2^45` and the
/// difference below `2^46` in `i64`.
#[derive(Clone, Copy)]
struct TilePlanes {
    /// `(a, b)`: the point is outside when `a·x - b·w` has the plane's sign.
    left: (i64, i64),
    right: (i64, i64),
    top: (i64, i64),
    bottom: (i64, i64),
}

impl TilePlanes {
    fn new(vp: &Viewport, rect: Rectangle) -> TilePlanes {
        let (w, h) = (vp.width() as i64, vp.height() as i64);
        let (c0, r0) = (rect.top_left.x as i64, rect.top_left.y as i64);
        let (c1, r1) = (c0 + rect.size.width as i64, r0 + rect.size.height as i64);
        TilePlanes {
            left: (w, 2 * (c0 - 1) - w),
            right: (w, 2 * (c1 + 1) - w),
            top: (h, h - 2 * (r0 - 1)),
            bottom: (h, h - 2 * (r1 + 1)),
        }
    }

    /// Whether the triangle whose clip `(y, w)` (raw) are `yw` is wholly above or below the
    /// tile.
    #[inline]
    fn outside_rows(&self, yw: &[(i32, i32); 3]) -> bool {
        all_beyond(self.top, yw, false) || all_beyond(self.bottom, yw, true)
    }

    /// Whether the triangle whose clip `(x, w)` (raw) are `xw` is wholly left or right of the
    /// tile.
    #[inline]
    fn outside_columns(&self, xw: &[(i32, i32); 3]) -> bool {
        all_beyond(self.left, xw, true) || all_beyond(self.right, xw, false)
    }
}

/// Whether `a·v - b·w` has the plane's sign (negative when `neg`) at all three `(v, w)`.
#[inline(always)]
fn all_beyond((a, b): (i64, i64), vw: &[(i32, i32); 3], neg: bool) -> bool {
    vw.iter().all(|&(v, w)| {
        let d = a * v as i64 - b * w as i64;
        if neg {
            d < 0
        } else {
            d > 0
        }
    })
}

/// A mesh's vertex source that skips ([`VertexSource::skips`]), before any vertex is shaded, the triangles whose clip positions
/// (`mvp` times the model position: the same product every scene shader computes for the
/// position) are all outside the tile ([`TilePlanes`]). A draw then shades the vertices of the
/// triangles near each tile, not of every triangle in every tile: the `y` and `w` rows of
/// three position transforms per triangle and tile (and the `x` row when those keep it)
/// instead of three full vertex shaders.
///
/// With [`DrawRows`], a tile first narrows its visit to the triangles of the groups that
/// reach its row of tiles ([`RowBins`]) and skips, from two bytes, the triangles of the groups
/// that do not, before the exact test above; the groups are conservative, so the tile visits
/// the same triangles as without them, in the same order.
struct TileCulled<'m, 'a, 'p, 'r, Src> {
    src: Src,
    mesh: &'m crate::mesh::Mesh<'a>,
    mvp: &'p Mat4,
    planes: TilePlanes,
    rows: Option<DrawRows<'r>>,
}

impl<const N: usize, Src: VertexSource<N>> VertexSource<N> for TileCulled<'_, '_, '_, '_, Src> {
    fn triangle_count(&self) -> usize {
        self.src.triangle_count()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.src.triangle(t)
    }
    /// From the first to the last triangle of the groups that reach the tile's row of tiles.
    fn triangle_range(&self, _y0: i32, _y1: i32, _cull: CullMode) -> core::ops::Range<usize> {
        let n = self.mesh.triangle_count();
        match &self.rows {
            Some(r) => r.range(n),
            None => 0..n,
        }
    }
    /// The tile's rows and columns ([`TilePlanes`]); `y0..y1` are the tile's rows.
    #[inline]
    fn skips(&self, t: usize, _y0: i32, _y1: i32, _cull: CullMode) -> bool {
        if let Some(r) = &self.rows {
            if !r.reaches(t) {
                return true;
            }
        }
        let Some(idx) = self.mesh.triangle(t) else {
            return false;
        };
        let pos = |i: u32| self.mesh.positions().get(i as usize).copied();
        let (Some(a), Some(b), Some(c)) = (pos(idx[0]), pos(idx[1]), pos(idx[2])) else {
            return false;
        };
        // Rows first: most triangles a tile skips are above or below it, and then their clip
        // x is never computed. A component that does not fit keeps the triangle.
        let pair = |p: Vec3, r: usize| {
            let w = self.mvp.transform_row(3, p)?;
            Some((self.mvp.transform_row(r, p)?.to_bits(), w.to_bits()))
        };
        let (Some(ya), Some(yb), Some(yc)) = (pair(a, 1), pair(b, 1), pair(c, 1)) else {
            return false;
        };
        if self.planes.outside_rows(&[ya, yb, yc]) {
            return true;
        }
        let x = |p: Vec3, yw: (i32, i32)| Some((self.mvp.transform_row(0, p)?.to_bits(), yw.1));
        match (x(a, ya), x(b, yb), x(c, yc)) {
            (Some(xa), Some(xb), Some(xc)) => self.planes.outside_columns(&[xa, xb, xc]),
            _ => false,
        }
    }
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        self.src.vertex(vp, i)
    }
    #[inline]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.src.clip_vertex(i)
    }
}

/// Groups of consecutive triangles per frame: at most this many for all the draws of a view.
const ROW_GROUPS: usize = 256;

/// For groups of consecutive triangles of every draw, the first and last row of tiles they
/// can reach, from one pass over the frame's triangles (three position transforms each)
/// before the tiles are drawn; a tile then visits the groups of its row of tiles only
/// ([`TileCulled`]), instead of transforming every triangle's positions in every tile.
///
/// The frame's `T` triangles are cut into groups of `g = ceil(T / 256)` consecutive
/// triangles of one draw (a mesh's neighbours in index order are mostly neighbours on the
/// screen), two bytes per group: 512 bytes for any scene. A triangle whose three clip
/// positions have `w > 0` lies on the screen inside its vertices' rows (a projection keeps a
/// triangle in front of the eye convex): its rows are those rows widened by three pixels
/// (the exact test of [`TilePlanes`] widens by one; `f32` rounding of the rows is far below
/// a pixel at screen rows up to [`super::MAX_SIZE`], and a row far off the screen stays off
/// it), and a triangle with a vertex at `w <= 0` or a position the fixed-point transform
/// cannot represent reaches every row of tiles. So a group that does not reach a row of tiles
/// holds no triangle the exact test would keep there. Tile rows are saturated at 255 (a
/// group from row 255 on reaches every row from 255 on).
struct RowBins {
    /// Per group, the first and the last row of tiles it reaches (saturated at 255).
    groups: [(u8, u8); ROW_GROUPS],
    /// Plan draw `i` has groups `start[i]..start[i + 1]`.
    start: [u16; super::MAX_OBJECTS + 1],
    /// Triangles per group (at least 1).
    per_group: usize,
    /// Pixel rows per row of tiles.
    tile_height: u32,
}

/// One draw's groups of [`RowBins`] in one row of tiles.
#[derive(Clone, Copy)]
struct DrawRows<'r> {
    groups: &'r [(u8, u8)],
    per_group: usize,
    /// The row of tiles (saturated at 255).
    row: u8,
}

impl DrawRows<'_> {
    /// Whether triangle `t`'s group reaches the row of tiles.
    #[inline(always)]
    fn reaches(&self, t: usize) -> bool {
        match self.groups.get(t / self.per_group) {
            Some(&(lo, hi)) => lo <= self.row && self.row <= hi,
            None => true,
        }
    }

    /// The triangles from the first group that reaches the row of tiles to the end of the last
    /// one, of a mesh of `n` triangles (empty when none does).
    fn range(&self, n: usize) -> core::ops::Range<usize> {
        let hit = |g: &(u8, u8)| g.0 <= self.row && self.row <= g.1;
        let Some(first) = self.groups.iter().position(hit) else {
            return 0..0;
        };
        let last = self.groups.iter().rposition(hit).unwrap_or(first);
        let end = (last + 1).saturating_mul(self.per_group).min(n);
        (first * self.per_group).min(end)..end
    }
}

impl RowBins {
    /// No groups (to be filled in place: the stack of a microcontroller holds one copy).
    const EMPTY: RowBins = RowBins {
        groups: [(0, 0); ROW_GROUPS],
        start: [0; super::MAX_OBJECTS + 1],
        per_group: 1,
        tile_height: 1,
    };

    /// Fills in the groups of the view's draws; `false` (and nothing filled) when the screen is
    /// one row of tiles.
    fn fill(&mut self, draws: &Draws<'_, '_>, vp: &Viewport, tile_height: u32) -> bool {
        let height = vp.height();
        if tile_height == 0 || height <= tile_height {
            return false;
        }
        let plan = draws.plan.draws();
        let mesh_of = |i: usize| {
            let d = plan.get(i)?;
            Some(&draws.scene.objects.get(d.object)?.mesh)
        };
        let total: usize = (0..plan.len())
            .filter_map(mesh_of)
            .map(|m| m.triangle_count())
            .sum();
        let per_group = total.div_ceil(ROW_GROUPS).max(1);
        self.per_group = per_group;
        self.tile_height = tile_height;
        self.start = [0; super::MAX_OBJECTS + 1];
        let bins = self;
        let last_row = height - 1;
        // A pixel row to its row of tiles, saturated at 255.
        let tile_row = |r: i32| (r.clamp(0, last_row as i32) as u32 / tile_height).min(255) as u8;
        let half = height as f32 * 0.5;
        let mut next = 0usize;
        for i in 0..plan.len().min(super::MAX_OBJECTS) {
            // At most ROW_GROUPS (256) groups in all: the indices fit u16.
            bins.start[i] = next as u16;
            let (Some(mesh), Some(d)) = (mesh_of(i), draws.prepared(i as u8)) else {
                bins.start[i + 1] = next as u16;
                continue;
            };
            let mvp = d.surface.transforms.mvp();
            let n = mesh.triangle_count();
            let groups = n.div_ceil(per_group);
            for (k, slot) in bins.groups.iter_mut().skip(next).take(groups).enumerate() {
                let (mut lo, mut hi) = (f32::MAX, f32::MIN);
                let mut every = false;
                for t in k * per_group..((k + 1) * per_group).min(n) {
                    let Some(idx) = mesh.triangle(t) else {
                        continue;
                    };
                    for i in idx {
                        let p = mesh
                            .positions()
                            .get(i as usize)
                            .and_then(|p| mvp.transform_point(*p));
                        match p {
                            Some(c) if c.w.to_bits() > 0 => {
                                // Screen row (1 - y/w)·H/2 (`crate::pipeline::viewport`).
                                let r = (1.0 - c.y.to_bits() as f32 / c.w.to_bits() as f32) * half;
                                lo = lo.min(r);
                                hi = hi.max(r);
                            }
                            _ => every = true,
                        }
                    }
                }
                *slot = if every {
                    (0, 255)
                } else if lo > hi {
                    // No triangle: reaches no row.
                    (1, 0)
                } else {
                    // `as` saturates; three rows of margin (type docs).
                    let lo = (lo as i32).saturating_sub(3);
                    let hi = (hi as i32).saturating_add(3);
                    (tile_row(lo), tile_row(hi))
                };
            }
            next = (next + groups).min(ROW_GROUPS);
            bins.start[i + 1] = next as u16;
        }
        true
    }

    /// Plan draw `i`'s groups in the row of tiles starting at pixel row `y0`.
    fn draw(&self, i: u8, y0: i32) -> Option<DrawRows<'_>> {
        let i = i as usize;
        let (a, b) = (
            *self.start.get(i)? as usize,
            *self.start.get(i + 1)? as usize,
        );
        Some(DrawRows {
            groups: self.groups.get(a..b)?,
            per_group: self.per_group,
            row: (y0.max(0) as u32 / self.tile_height).min(255) as u8,
        })
    }
}

/// The general shader with perspective mode `M` and headroom `H`; with `adaptive`, only the
/// triangles whose screen-linear error may exceed that tolerance are corrected
/// ([`PerspectiveFs::adaptive`]: the same shader type, so no extra pixel loops).
fn general<P: Profile, const N: usize, M, const H: u32, C, D>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    d: &PreparedDraw<'_>,
    sort: Option<&mut [SortEntry]>,
    rows: Option<DrawRows<'_>>,
    adaptive: Option<Scalar>,
) -> Result<u32, DrawError>
where
    M: PerspectiveMode,
    D: DepthFormat,
    C: From<Rgb888> + Blend,
{
    fn wrap<F, M: PerspectiveMode, const H: u32>(
        fs: F,
        adaptive: Option<Scalar>,
    ) -> PerspectiveFs<F, M, H> {
        match adaptive {
            Some(t) => PerspectiveFs::adaptive(fs, t),
            None => PerspectiveFs::new(fs),
        }
    }
    let vs = SurfaceVs::<P, N>(&d.surface, PhantomData);
    let mesh = &d.object.mesh;
    let mvp = d.surface.transforms.mvp();
    if d.plan.opacity == Opacity::Opaque || !any::<P>(CUTOUT_BLEND) {
        let fs = wrap::<_, M, H>(SurfaceFs::<P, N, true>(&d.surface, PhantomData), adaptive);
        go::<P, N, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &fs, &d.state, sort, rows)
    } else {
        let fs = wrap::<_, M, H>(SurfaceFs::<P, N, false>(&d.surface, PhantomData), adaptive);
        go::<P, N, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &fs, &d.state, sort, rows)
    }
}

/// The tolerance of [`PerspectiveChoice::Adaptive`] for a draw, raw Q16.16: half a unit of
/// what its lanes feed, the smallest over the lanes it has. Colour and light lanes (8-bit
/// colour units): half a step, `2^15`. Normals and world positions (per-pixel lighting,
/// reflection): `2^15 / (255·g)`, with `g = 1 + shininess` for a specular material and 1
/// otherwise: an error `δ` in a unit normal (or in the direction to a light or the eye at
/// least one unit away) moves `n·l` by at most `δ` and `(n·h)^s` by at most `s·δ`, so each
/// light's contribution stays within half a step. Texture coordinates (periods): half a texel
/// of the larger side, `2^15 / S`. Light-space lanes (the map spans `2^24`): half a texel of
/// the map, `2^23 / M`. At least one raw unit.
fn adaptive_tolerance(d: &PreparedDraw<'_>) -> Scalar {
    let (l, s) = (&d.plan.lanes, &d.surface);
    let mut t: u32 = 1 << 15;
    if l.normal_position > 0 || l.n_dot_l > 0 || s.kind == LightingKind::Flat {
        let m = &d.object.material;
        let gain = 1 + if m.specular > 0 {
            m.shininess.clamp(1, 255)
        } else {
            0
        };
        t = t.min((1 << 15) / (255 * gain));
    }
    if let (true, Some((tex, ..))) = (l.uv > 0, &s.texture) {
        let (w, h) = tex.size();
        t = t.min((1 << 15) / w.max(h).max(1));
    }
    if let (true, Some(sh)) = (l.light_space > 0, &s.shadow) {
        t = t.min((1 << 23) / sh.map.size().max(1));
    }
    Scalar::from_bits(t.max(1) as i32)
}

fn general_n<P: Profile, const N: usize, C, D>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    d: &PreparedDraw<'_>,
    persp: (PerspectiveChoice, AttributePrecision),
    sort: Option<&mut [SortEntry]>,
    rows: Option<DrawRows<'_>>,
) -> Result<u32, DrawError>
where
    D: DepthFormat,
    C: From<Rgb888> + Blend,
{
    use AttributePrecision::{Q16, Q21};
    const Q: u32 = HEADROOM;
    use PerspectiveChoice as Pc;
    match persp {
        (Pc::Affine, _) if has::<P>(Features::AFFINE) => {
            general::<P, N, Affine, Q, C, D>(tile, vp, d, sort, rows, None)
        }
        (Pc::Every16, _) if has::<P>(Features::EVERY16) => {
            general::<P, N, Subdivided<4>, Q, C, D>(tile, vp, d, sort, rows, None)
        }
        (Pc::Every8, _) if has::<P>(Features::EVERY8) => {
            general::<P, N, Subdivided<3>, Q, C, D>(tile, vp, d, sort, rows, None)
        }
        (Pc::Exact, Q21) if has::<P>(Features::EXACT) => {
            general::<P, N, Exact, Q, C, D>(tile, vp, d, sort, rows, None)
        }
        (Pc::Adaptive, _) if has::<P>(Features::EXACT) => {
            let t = adaptive_tolerance(d);
            general::<P, N, Exact, Q, C, D>(tile, vp, d, sort, rows, Some(t))
        }
        (Pc::Exact, Q16) if has::<P>(Features::EXACT_Q16) => {
            general::<P, N, Exact, 0, C, D>(tile, vp, d, sort, rows, None)
        }
        // Not compiled: `render_with` refused the plan.
        _ => Ok(0),
    }
}

/// Draws one prepared object into a tile with the shaders its plan calls for.
fn draw_object<P: Profile, C, D>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    d: &PreparedDraw<'_>,
    persp: (PerspectiveChoice, AttributePrecision),
    sort: Option<&mut [SortEntry]>,
    rows: Option<DrawRows<'_>>,
) -> Result<u32, DrawError>
where
    D: DepthFormat,
    C: From<Rgb888> + Blend,
{
    let s = &d.surface;
    let mesh = &d.object.mesh;
    let mvp = s.transforms.mvp();
    let l = &d.plan.lanes;
    if l.total() == 0 {
        if !has::<P>(Features::UNLIT) {
            return Ok(0);
        }
        let vs = TransformVs {
            mvp: s.transforms.mvp(),
        };
        let fs = ConstantColor(C::from(s.base));
        return go::<P, 0, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &fs, &d.state, sort, rows);
    }
    if l.color == 3 && l.w == 0 {
        return match d.plan.lighting {
            LightingKind::Flat if has::<P>(Features::FLAT) => {
                let vs = FlatLitVs {
                    transforms: s.transforms,
                };
                let fs = FlatLitFs::new(s.lighting);
                go::<P, 3, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &fs, &d.state, sort, rows)
            }
            LightingKind::Gouraud if has::<P>(Features::GOURAUD) => {
                let vs = GouraudLitVs {
                    transforms: s.transforms,
                    lighting: s.lighting,
                };
                go::<P, 3, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &GouraudFs, &d.state, sort, rows)
            }
            LightingKind::Unlit if has::<P>(Features::VERTEX_COLORS) => {
                let vs = GouraudVs {
                    mvp: s.transforms.mvp(),
                };
                go::<P, 3, C, D, _, _>(tile, vp, mesh, &mvp, &vs, &GouraudFs, &d.state, sort, rows)
            }
            // Not compiled: `render_with` refused the plan.
            _ => Ok(0),
        };
    }
    // Two lane classes keep the number of compiled pixel loops small (each is compiled for
    // every perspective mode, opacity, depth format, depth test and edge width): up to 7
    // lanes step as 7, more as 13; the unused lanes are zero and cost one add per pixel each.
    if l.total() <= 7 {
        general_n::<P, 7, C, D>(tile, vp, d, persp, sort, rows)
    } else {
        general_n::<P, 13, C, D>(tile, vp, d, persp, sort, rows)
    }
}

/// The draws of one view, in drawing order: opaque ones first, then transparent ones back to
/// front. Each draw's shader state ([`PreparedDraw`], about 1.3 KB with the lights) is made
/// when the draw runs, once per tile, so that one is alive at a time: a scene of 16 objects
/// keeps 16 indices here, not 16 prepared draws (the stack of a microcontroller).
struct Draws<'s, 'c> {
    scene: &'c Scene<'s>,
    plan: &'c Plan<'s>,
    view: View,
    lights: &'c Lights<K>,
    shadow: Option<ShadowLookup<'s>>,
    envs: &'c [(usize, EnvMap<'s>)],
    /// Indices into the plan's draws, in drawing order.
    order: heapless::Vec<u8, { super::MAX_OBJECTS }>,
}

impl<'s> Draws<'s, '_> {
    /// Draw `i` of the plan, ready for this view (`None` if it cannot be prepared: checked by
    /// [`prepare_all`] before any pixel is drawn).
    fn prepared(&self, i: u8) -> Option<PreparedDraw<'s>> {
        let d = self.plan.draws().get(i as usize)?;
        let o = self.scene.objects.get(d.object)?;
        let env = self.envs.iter().find(|e| e.0 == d.object).map(|e| e.1);
        prepare(self.scene, o, d, &self.view, self.lights, self.shadow, env).ok()
    }
}

/// An object's place in the draw order: (blended, ordered by distance, distance, object,
/// draw index).
type ObjectKey = (bool, bool, f32, usize, u8);

fn prepare_all<'s, 'c>(
    scene: &'c Scene<'s>,
    plan: &'c Plan<'s>,
    view: &View,
    lights: &'c Lights<K>,
    shadow: Option<ShadowLookup<'s>>,
    envs: &'c [(usize, EnvMap<'s>)],
    skip: Option<usize>,
) -> Result<Draws<'s, 'c>, SceneError> {
    let painter = scene.settings.depth == DepthMode::Painter;
    let mut keys: heapless::Vec<ObjectKey, { super::MAX_OBJECTS }> = heapless::Vec::new();
    // A plan has one draw per object, in scene order.
    for (i, (d, o)) in plan.draws().iter().zip(scene.objects).enumerate() {
        if Some(d.object) == skip {
            continue;
        }
        // Every value the draw converts is checked here, once per view.
        let env = envs.iter().find(|e| e.0 == d.object).map(|e| e.1);
        prepare(scene, o, d, view, lights, shadow, env)?;
        let blend = d.opacity == Opacity::Blend;
        let by_distance = blend || painter;
        let dist = if by_distance {
            eye_distance(o, view)
        } else {
            0.0
        };
        // At most MAX_OBJECTS (16) draws: there is room, and the index fits a byte.
        let _ = keys.push((blend, by_distance, dist, d.object, i as u8));
    }
    // Opaque first (in scene order, or far to near in painter's mode), then blended far to
    // near. A total order: ties keep scene order. Sorted by insertion (at most 16 draws): a
    // few instructions of code instead of a sort routine in every image.
    let before = |a: &ObjectKey, b: &ObjectKey| {
        a.0.cmp(&b.0)
            .then_with(|| {
                if a.1 && b.1 {
                    b.2.total_cmp(&a.2)
                } else {
                    core::cmp::Ordering::Equal
                }
            })
            .then(a.3.cmp(&b.3))
            .is_lt()
    };
    for i in 1..keys.len() {
        let mut j = i;
        while j > 0 && before(&keys[j], &keys[j - 1]) {
            keys.swap(j, j - 1);
            j -= 1;
        }
    }
    Ok(Draws {
        scene,
        plan,
        view: *view,
        lights,
        shadow,
        envs,
        order: keys.iter().map(|k| k.4).collect(),
    })
}

/// Draws a view's objects into one tile.
#[allow(clippy::too_many_arguments)]
fn draw_all<P: Profile, C, D>(
    tile: &mut Tile<'_, C, D>,
    vp: &Viewport,
    draws: &Draws<'_, '_>,
    persp: (PerspectiveChoice, AttributePrecision),
    painter: bool,
    sort: &mut [SortEntry],
    sorted: &mut u32,
    rows: Option<&RowBins>,
) -> Result<(), DrawError>
where
    D: DepthFormat,
    C: From<Rgb888> + Blend,
{
    let y0 = tile.rect().top_left.y;
    for &i in &draws.order {
        let Some(d) = draws.prepared(i) else {
            continue;
        };
        let sorted_draw = painter || d.plan.opacity == Opacity::Blend;
        let s = if sorted_draw { Some(&mut *sort) } else { None };
        let r = rows.and_then(|r| r.draw(i, y0));
        *sorted = sorted.saturating_add(draw_object::<P, C, D>(tile, vp, &d, persp, s, r)?);
    }
    Ok(())
}

/// A display that writes raw Rgb565 into a face of the environment map.
struct FaceTarget<'f> {
    face: &'f mut [u16],
    size: u32,
}

impl OriginDimensions for FaceTarget<'_> {
    fn size(&self) -> Size {
        Size::new(self.size, self.size)
    }
}

impl DrawTarget for FaceTarget<'_> {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.size && (p.y as u32) < self.size {
                // Below size^2 <= 2^24.
                if let Some(t) = self
                    .face
                    .get_mut((p.y as u32 * self.size + p.x as u32) as usize)
                {
                    *t = RawU16::from(c).into_inner();
                }
            }
        }
        Ok(())
    }

    fn fill_contiguous<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Self::Color>,
    {
        // The renderer flushes whole tiles inside the face; anything else is clipped to it.
        let size = self.size as i64;
        let (x0, y0) = (area.top_left.x as i64, area.top_left.y as i64);
        let (w, h) = (area.size.width as i64, area.size.height as i64);
        let mut it = colors.into_iter();
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                let Some(c) = it.next() else { return Ok(()) };
                if (0..size).contains(&x) && (0..size).contains(&y) {
                    // Below size^2 <= 2^24.
                    if let Some(t) = self.face.get_mut((y * size + x) as usize) {
                        *t = RawU16::from(c).into_inner();
                    }
                }
            }
        }
        Ok(())
    }
}

/// The view-projection of cube face `face` seen from `c` (module docs, "Environment faces"),
/// and whether it mirrors.
fn face_view(face: Face, c: [f32; 3], near: f32, far: f32) -> View {
    // Rows giving sc, tc and ma as linear functions of the direction (OpenGL table).
    let (sc, tc, ma): ([f32; 3], [f32; 3], [f32; 3]) = match face {
        Face::PosX => ([0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
        Face::NegX => ([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]),
        Face::PosY => ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        Face::NegY => ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]),
        Face::PosZ => ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
        Face::NegZ => ([-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
    };
    // Screen (x, y) = (s, t)·size: x_ndc = sc/ma, y_ndc = -tc/ma; depth as a perspective
    // projection along ma.
    let (a, b) = (
        (far + near) / (far - near),
        -2.0 * far * near / (far - near),
    );
    let rows = [sc, tc.map(|v| -v), ma.map(|v| v * a), ma];
    let mut m = [[0.0f32; 4]; 4];
    for (r, row) in rows.iter().enumerate() {
        m[r][..3].copy_from_slice(row);
        m[r][3] = -(row[0] * c[0] + row[1] * c[1] + row[2] * c[2]);
    }
    m[2][3] += b;
    // A camera's (x, y, w) rows (right, up, forward) have determinant -1; +1 mirrors.
    let (x, y, z) = (rows[0], rows[1], rows[3]);
    let det = x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0])
        + x[2] * (y[0] * z[1] - y[1] * z[0]);
    View {
        vp: Mat4F(m),
        eye: c,
        mirror: det > 0.0,
    }
}

/// Checks what a frame converts before it draws: the lights, the shadow map's light space and
/// every draw's transforms and material in every view the plan renders (for [`Plan::new`]).
pub(crate) fn check_views(plan: &Plan<'_>) -> Result<(), SceneError> {
    let scene = plan.scene();
    let s = &scene.settings;
    let lights = scene_lights(scene)?;
    let light_of = |light: usize| scene.lights.get(light).map(|l| l.source);
    for p in plan.passes() {
        match *p {
            Pass::Shadow { light, .. } => {
                if let Some(super::SceneLightSource::Directional { direction }) = light_of(light) {
                    shadow_light_space(scene, direction)?;
                    for o in scene.objects.iter().filter(|o| o.casts_shadow) {
                        o.model.to_fixed().map_err(SceneError::Camera)?;
                    }
                }
            }
            Pass::Environment { object, .. } => {
                let Some(o) = scene.objects.get(object) else {
                    continue;
                };
                let centre = object_centre(o);
                for face in Face::ALL {
                    let view = face_view(face, centre, scene.camera.near, scene.camera.far);
                    prepare_all(scene, plan, &view, &lights, None, &[], Some(object))?;
                }
            }
            Pass::Opaque { .. } | Pass::Transparent { .. } => {}
        }
    }
    let camera = View {
        vp: camera_matrices(scene, s.width, s.height)?,
        eye: scene.camera.eye,
        mirror: false,
    };
    prepare_all(scene, plan, &camera, &lights, None, &[], None)?;
    Ok(())
}

/// Renders one frame of the plan's scene ([`Plan::scene`]) as the plan says, into `target`.
///
/// Runs the shadow pass, the environment passes, then for every screen tile the opaque and
/// the transparent draws, and flushes the tile. The buffers must hold what the plan says
/// ([`SceneRenderError::BufferTooSmall`] otherwise, before anything is drawn).
///
/// ```
/// # #[cfg(all(feature = "std", feature = "scenes"))] {
/// use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
/// use fixel::host::FrameBuffer;
/// use fixel::order::SortEntry;
/// use fixel::scene::{render, Effects, Plan, SceneBuffers};
/// let s3 = fixel::scenes::s3::scene(Effects::NONE).unwrap();
/// let plan = Plan::new(&s3.scene(), 4).unwrap();
/// let n = plan.tile_pixels();
/// let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
/// let mut sort = vec![SortEntry::EMPTY; plan.sort_entries()];
/// let mut buffers = SceneBuffers::new(&mut color)
///     .with_depth16(&mut depth)
///     .with_sort(&mut sort);
/// let mut frame = FrameBuffer::<Rgb888>::new(320, 240);
/// let stats = render(&plan, &mut buffers, &mut frame).unwrap();
/// assert_eq!(stats.passes, 1);
/// # }
/// ```
pub fn render<C, T>(
    plan: &Plan<'_>,
    buffers: &mut SceneBuffers<'_, C>,
    target: &mut T,
) -> Result<SceneStats, SceneRenderError<T::Error>>
where
    C: PixelColor + Default + From<Rgb888> + Blend,
    T: DrawTarget<Color = C>,
{
    render_with::<Everything, C, T>(plan, buffers, target)
}

/// [`render`] with the renderer code of profile `P` only ([`super::features`]): the pixel
/// loops, shaders and passes of features outside `P::FEATURES` are not compiled. A plan that
/// uses such a feature ([`Plan::features`]) is refused before anything is drawn, with
/// [`SceneError::NotCompiled`] naming the missing features; otherwise the frame is the same,
/// pixel for pixel, as [`render`]'s.
///
/// ```
/// # #[cfg(all(feature = "std", feature = "scenes"))] {
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::host::FrameBuffer;
/// use fixel::order::SortEntry;
/// use fixel::scene::{render_with, Effects, Features, Plan, Profile, SceneBuffers};
/// use fixel::scene::{SceneError, SceneRenderError};
/// /// S3 with every effect off: lit Gouraud surfaces, the unlit pane alpha-tested, exact
/// /// perspective, a 16-bit depth buffer.
/// struct PlainLit;
/// impl Profile for PlainLit {
///     const FEATURES: Features = Features::GOURAUD
///         .union(Features::UNLIT)
///         .union(Features::CUTOUT)
///         .union(Features::EXACT)
///         .union(Features::Z16);
/// }
/// let s3 = fixel::scenes::s3::scene(Effects::NONE).unwrap();
/// let plan = Plan::new(&s3.scene(), 4).unwrap();
/// let n = plan.tile_pixels();
/// let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
/// let mut buffers = SceneBuffers::new(&mut color)
///     .with_depth16(&mut depth);
/// let mut frame = FrameBuffer::<Rgb888>::new(320, 240);
/// render_with::<PlainLit, _, _>(&plan, &mut buffers, &mut frame).unwrap();
///
/// // With shadows on, the plan needs what `PlainLit` does not have.
/// let s3 = fixel::scenes::s3::scene(Effects::NONE.with_shadows(true)).unwrap();
/// let plan = Plan::new(&s3.scene(), 4).unwrap();
/// let err = render_with::<PlainLit, _, _>(&plan, &mut buffers, &mut frame).unwrap_err();
/// assert!(matches!(
///     err,
///     SceneRenderError::Scene(SceneError::NotCompiled { missing })
///         if missing.contains(Features::SHADOWS)
/// ));
/// # }
/// ```
pub fn render_with<P, C, T>(
    plan: &Plan<'_>,
    buffers: &mut SceneBuffers<'_, C>,
    target: &mut T,
) -> Result<SceneStats, SceneRenderError<T::Error>>
where
    P: Profile,
    C: PixelColor + Default + From<Rgb888> + Blend,
    T: DrawTarget<Color = C>,
{
    let missing = plan.features().without(P::FEATURES);
    if !missing.is_empty() {
        return Err(SceneError::NotCompiled { missing }.into());
    }
    let scene = plan.scene();
    let s = &scene.settings;
    let need = |what: &'static str, needed: usize, given: usize| {
        if given < needed {
            Err(SceneRenderError::BufferTooSmall {
                what,
                needed,
                given,
            })
        } else {
            Ok(())
        }
    };
    need("colour tile", plan.tile_pixels(), buffers.color.len())?;
    match s.depth {
        DepthMode::Z16 => need(
            "16-bit depth tile",
            plan.tile_pixels(),
            buffers.depth16.len(),
        )?,
        DepthMode::Z32 => need(
            "32-bit depth tile",
            plan.tile_pixels(),
            buffers.depth32.len(),
        )?,
        DepthMode::Painter => {}
    }
    need("shadow map", plan.shadow_texels(), buffers.shadow.len())?;
    need(
        "environment",
        plan.environment_texels(),
        buffers.environment.len(),
    )?;
    need(
        "environment band",
        plan.environment_band_texels(),
        buffers.environment_band.len(),
    )?;
    need(
        "environment depth",
        plan.environment_band_texels(),
        buffers.environment_depth.len(),
    )?;
    need("sort entries", plan.sort_entries(), buffers.sort.len())?;

    let mut stats = SceneStats::default();
    let lights = scene_lights(scene)?;
    let camera = View {
        vp: camera_matrices(scene, s.width, s.height)?,
        eye: scene.camera.eye,
        mirror: false,
    };

    // 1. Shadow pass: an orthographic map fitted to the casters and receivers.
    let mut shadow_view: Option<ShadowLookup<'_>> = None;
    if let Some(&Pass::Shadow { light, size, .. }) = plan
        .passes()
        .iter()
        .find(|p| matches!(p, Pass::Shadow { .. }))
        .filter(|_| has::<P>(Features::SHADOWS))
    {
        let source = scene.lights.get(light).map(|l| l.source);
        if let Some(super::SceneLightSource::Directional { direction }) = source {
            let ls = shadow_light_space(scene, direction)?;
            // At most MAX_SIZE^2 = 2^24 (checked by the plan), and the buffer holds it.
            let n = (size * size) as usize;
            let texels = buffers
                .shadow
                .get_mut(..n)
                .ok_or(SceneRenderError::BufferTooSmall {
                    what: "shadow map",
                    needed: n,
                    given: 0,
                })?;
            let mut map = ShadowMap::new(texels, size, ls).map_err(SceneError::Shadow)?;
            map.clear();
            for o in scene.objects.iter().filter(|o| o.casts_shadow) {
                let model = o.model.to_fixed().map_err(SceneError::Camera)?;
                map.draw(&o.mesh, &ls.caster(model), CullMode::None);
            }
            stats.shadow_texels_written = map.stats().texels_written;
            stats.passes += 1;
            shadow_view = Some(ShadowLookup {
                map: map.into_view(),
                light: ls,
                filter: s.shadow_filter,
            });
        }
    }

    // 2. Environment passes (each object's faces from its centre), then the maps over them.
    let mut env_offset = 0usize;
    let mut env_objects: heapless::Vec<(usize, u32, usize), { super::MAX_OBJECTS }> =
        heapless::Vec::new();
    for p in plan
        .passes()
        .iter()
        .filter(|_| has::<P>(Features::DYNAMIC_REFLECTION))
    {
        if let Pass::Environment { object, size } = *p {
            let Some(o) = scene.objects.get(object) else {
                continue;
            };
            // At most MAX_SIZE^2 = 2^24 (checked by the plan); the plan's environment texels
            // are the sum of six faces per pass, and the buffer holds them.
            let face_len = (size * size) as usize;
            let end = env_offset.saturating_add(6 * face_len);
            let faces = buffers.environment.get_mut(env_offset..end).ok_or(
                SceneRenderError::BufferTooSmall {
                    what: "environment",
                    needed: end,
                    given: 0,
                },
            )?;
            let centre = object_centre(o);
            let fvp = Viewport::new(size, size, s.subpixel).map_err(|_| SceneError::BadSize {
                what: "environment size",
                value: size,
                max: super::MAX_SIZE,
            })?;
            let band = plan.environment_band_texels() / size.max(1) as usize;
            for (&f, face) in Face::ALL.iter().zip(faces.chunks_mut(face_len)) {
                let view = face_view(f, centre, scene.camera.near, scene.camera.far);
                let draws =
                    prepare_all(scene, plan, &view, &lights, shadow_view, &[], Some(object))?;
                let mut r = Renderer::<Rgb565, Depth16>::new(
                    fvp,
                    Size::new(size, band as u32),
                    &mut *buffers.environment_band,
                    &mut *buffers.environment_depth,
                )
                .map_err(SceneRenderError::Config)?;
                r.set_clear_color(Rgb565::from(scene.clear));
                let mut target = FaceTarget { face, size };
                let mut sorted = 0u32;
                let persp = (s.perspective, s.precision);
                r.try_render(&mut target, |tile| {
                    draw_all::<P, Rgb565, Depth16>(
                        tile,
                        &fvp,
                        &draws,
                        persp,
                        false,
                        &mut *buffers.sort,
                        &mut sorted,
                        None,
                    )
                })
                .map_err(|e| match e {
                    RenderError::Draw(d) => SceneRenderError::Draw(d),
                    RenderError::Target(never) => match never {},
                })?;
                stats.sort_entries = stats.sort_entries.saturating_add(sorted);
                stats.cube_faces_rendered += 1;
            }
            let _ = env_objects.push((object, size, env_offset));
            env_offset = end;
            stats.passes += 1;
        }
    }
    let mut envs: heapless::Vec<(usize, EnvMap<'_>), { super::MAX_OBJECTS }> = heapless::Vec::new();
    for &(object, size, offset) in &env_objects {
        let face_len = (size * size) as usize;
        let Some(faces) = buffers.environment.get(offset..offset + 6 * face_len) else {
            continue;
        };
        let tex = |k: usize| {
            let texels = faces.get(k * face_len..(k + 1) * face_len)?;
            Texture::rgb565(size, size, texels).ok()
        };
        if let (Some(a), Some(b), Some(c), Some(d), Some(e), Some(f)) =
            (tex(0), tex(1), tex(2), tex(3), tex(4), tex(5))
        {
            if let Ok(map) = CubeMap::new([a, b, c, d, e, f]) {
                let _ = envs.push((object, map));
            }
        }
    }

    // 3. Colour passes, tile by tile.
    let draws = prepare_all(scene, plan, &camera, &lights, shadow_view, &envs, None)?;
    let vp = Viewport::new(s.width, s.height, s.subpixel).map_err(|_| {
        let (what, value) = match s.width {
            1..=super::MAX_SIZE => ("height", s.height),
            _ => ("width", s.width),
        };
        SceneError::BadSize {
            what,
            value,
            max: super::MAX_SIZE,
        }
    })?;
    let tile = Size::new(s.tile_width, s.tile_height);
    let painter = s.depth == DepthMode::Painter;
    let persp = (s.perspective, s.precision);
    let mut sorted = 0u32;
    let sort = &mut *buffers.sort;
    let frame = match s.depth {
        DepthMode::Z16 if has::<P>(Features::Z16) => main_pass::<P, C, T, Depth16>(
            vp,
            tile,
            &mut *buffers.color,
            &mut *buffers.depth16,
            scene,
            target,
            &draws,
            persp,
            painter,
            sort,
            &mut sorted,
        ),
        DepthMode::Z32 if has::<P>(Features::Z32) => main_pass::<P, C, T, Depth32>(
            vp,
            tile,
            &mut *buffers.color,
            &mut *buffers.depth32,
            scene,
            target,
            &draws,
            persp,
            painter,
            sort,
            &mut sorted,
        ),
        DepthMode::Painter if has::<P>(Features::PAINTER) => {
            // `()` is zero-sized: this "depth buffer" of any length takes no memory.
            let mut units = [(); 1 << 24];
            let n = plan.tile_pixels().min(1 << 24);
            main_pass::<P, C, T, NoDepth>(
                vp,
                tile,
                &mut *buffers.color,
                &mut units[..n],
                scene,
                target,
                &draws,
                persp,
                painter,
                sort,
                &mut sorted,
            )
        }
        // Not compiled: refused above.
        _ => {
            return Err(SceneError::NotCompiled {
                missing: P::FEATURES,
            }
            .into())
        }
    }?;
    stats.frame = frame;
    stats.sort_entries = stats.sort_entries.saturating_add(sorted);
    stats.passes += 1 + plan
        .passes()
        .iter()
        .filter(|p| matches!(p, Pass::Transparent { .. }))
        .count() as u32;
    Ok(stats)
}

#[allow(clippy::too_many_arguments)]
fn main_pass<P: Profile, C, T, D>(
    vp: Viewport,
    tile: Size,
    color: &mut [C],
    depth: &mut [D::Stored],
    scene: &Scene<'_>,
    target: &mut T,
    draws: &Draws<'_, '_>,
    persp: (PerspectiveChoice, AttributePrecision),
    painter: bool,
    sort: &mut [SortEntry],
    sorted: &mut u32,
) -> Result<Stats, SceneRenderError<T::Error>>
where
    C: PixelColor + Default + From<Rgb888> + Blend,
    T: DrawTarget<Color = C>,
    D: DepthFormat,
{
    let mut r = Renderer::<C, D>::new(vp, tile, color, depth).map_err(SceneRenderError::Config)?;
    r.set_clear_color(C::from(scene.clear));
    let mut bins = RowBins::EMPTY;
    let rows = bins.fill(draws, &vp, tile.height).then_some(&bins);
    r.try_render(target, |t| {
        draw_all::<P, C, D>(
            t,
            &vp,
            draws,
            persp,
            painter,
            &mut *sort,
            &mut *sorted,
            rows,
        )
    })
    .map_err(|e| match e {
        RenderError::Draw(d) => SceneRenderError::Draw(d),
        RenderError::Target(t) => SceneRenderError::Target(t),
    })?;
    Ok(*r.stats())
}

/// The light space of a scene's shadow map for a directional light travelling along
/// `direction`: [`LightSpace::directional_box`] fitted to the world-space bounding box of every
/// object that casts or receives a shadow (the box `scene::render` draws the map in).
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use fixel::scenes::s3;
/// use fixel::scene::{shadow_light_space, Effects};
/// let s3 = s3::scene(Effects::ALL).unwrap();
/// let ls = shadow_light_space(&s3.scene(), [-1.0, -2.0, -1.0]).unwrap();
/// assert!(ls.toward_light().y.to_num::<f32>() > 0.8);
/// # }
/// ```
pub fn shadow_light_space(
    scene: &Scene<'_>,
    direction: [f32; 3],
) -> Result<LightSpace, SceneError> {
    let (lo, hi) = shadow_bounds(scene);
    LightSpace::directional_box(direction, lo, hi).map_err(SceneError::Shadow)
}

/// The world-space bounding box of every object that casts or receives a shadow.
fn shadow_bounds(scene: &Scene<'_>) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for o in scene
        .objects
        .iter()
        .filter(|o| o.casts_shadow || o.receives_shadow)
    {
        let m = &o.model.0;
        for p in o.mesh.positions() {
            let p = [p.x, p.y, p.z].map(|c| c.to_num::<f32>());
            for r in 0..3 {
                let w = m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
                lo[r] = lo[r].min(w);
                hi[r] = hi[r].max(w);
            }
        }
    }
    if lo[0] > hi[0] {
        return ([-1.0; 3], [1.0; 3]);
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::{div255, div255_signed, div255_u32};

    #[test]
    fn div255_is_exact_to_its_bound() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let edges = (0..600u64).chain([
            255 * 1000 - 1,
            (1 << 32) - 1,
            1 << 41,
            (1 << 48) - 1,
            (1 << 48) - 255,
            ((1u64 << 48) / 255) * 255,
            ((1u64 << 48) / 255) * 255 - 1,
        ]);
        for n in edges {
            assert_eq!(div255(n), n / 255, "{n}");
        }
        // The 32-bit form, to its end.
        let mut n = 0u64;
        while n < 1 << 32 {
            assert_eq!(div255_u32(n as u32), n as u32 / 255, "{n}");
            n += 1 + n / 4099;
        }
        for n in [u32::MAX - 255, u32::MAX - 254, u32::MAX - 1, u32::MAX] {
            assert_eq!(div255_u32(n), n / 255, "{n}");
        }
        for _ in 0..200_000 {
            // xorshift64
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let n = x >> 16; // below 2^48
            assert_eq!(div255(n), n / 255, "{n}");
            let m = (x >> 30) as i64 - (1 << 33);
            assert_eq!(div255_signed(m), m / 255, "{m}");
        }
    }

    /// A draw's row bins: the triangle range of a row of tiles, and which triangles' groups
    /// reach it (the pixels of banded and whole-screen frames: `tests/suite/scene/s4.rs`).
    #[test]
    fn row_bins_give_a_draw_its_groups_in_a_row_of_tiles() {
        let rows = super::DrawRows {
            groups: &[(1, 0), (0, 2), (3, 3), (1, 0)],
            per_group: 5,
            row: 2,
        };
        assert_eq!(rows.range(18), 5..10);
        assert!(rows.reaches(9) && !rows.reaches(10) && !rows.reaches(4));
        assert_eq!(super::DrawRows { row: 3, ..rows }.range(18), 10..15);
        assert_eq!(super::DrawRows { row: 4, ..rows }.range(18), 0..0);
    }
}
