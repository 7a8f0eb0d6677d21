//! Scene description and render plan: a scene says what it contains, the plan says what will
//! run and what memory it needs, and only that runs.
//!
//! **Input:** a [`Scene`] over borrowed data (meshes, materials, lights, camera, settings; no
//! allocation, usable from flash). **Output:** a [`Plan`] from [`Plan::new`]: the passes that
//! will run, the varyings each draw interpolates and the bytes of every buffer, all before a
//! single pixel is drawn; [`render`] then runs exactly those passes with caller-provided
//! buffers of those sizes ([`SceneBuffers`]).
//!
//! The plan carries its scene ([`Plan::scene`]) and [`render`] takes the plan alone, so a
//! frame draws the scene its plan was checked against. [`Plan::new`] checks every limit the
//! passes rely on and returns a [`SceneError`] naming the limit and the value: object and
//! light counts, screen, tile, shadow-map and environment sizes, buffer bytes, camera, model
//! and light values, and the range of every lane a draw interpolates (world positions within
//! the general shader's perspective headroom, `±512` units; [`SceneError::LaneRange`]). A
//! planned frame with buffers of the plan's sizes fails only on the display.
//!
//! # What a scene pays for
//!
//! | the scene has | the plan adds | memory |
//! |---|---|---|
//! | an object that casts a shadow, one that receives it, a light with `casts_shadow` | a shadow pass for that light; 3 light-space lanes on receivers | `size² · 2` bytes per shadowing light |
//! | a material with [`Reflection::Dynamic`] | an environment pass (6 faces) for that object | `6 · size² · 2` bytes of faces, plus a colour and a depth band of `size x 16` |
//! | a material with a texture | 2 texture-coordinate lanes on that draw | none (texels are borrowed) |
//! | an object with [`Opacity::Blend`] | a transparent pass, back to front | 8 bytes per triangle of the largest blended object |
//! | [`DepthMode::Painter`] | a back-to-front sort of every opaque triangle, no depth buffer | 8 bytes per triangle of the largest object, 0 for depth |
//!
//! A draw that needs no texture interpolates no texture coordinates, one that receives no
//! shadow carries no light-space lanes, a scene without transparency sorts nothing, and a scene
//! without shadows or dynamic reflections has no shadow map and no environment map: their
//! buffers have length zero in the plan, and the counters in [`SceneStats`] stay at zero.
//!
//! # Effect switches
//!
//! [`Effects`] turns effects off without editing the scene (the benchmark variants of S3):
//! no shadows (no shadow pass, no light-space lanes), no reflections (reflective materials use
//! their colour with the material's shading), no transparency (blended materials are drawn
//! opaque, their alpha test still cuts), no textures (the material colour instead of the texture), no
//! Phong (Phong materials are shaded Gouraud). With every switch off S3 is a plain Gouraud scene.
//!
//! # Compiled features
//!
//! [`render`] contains every pixel loop any scene could call for. A firmware image that renders
//! one known scene names the [`Features`] it uses in a [`Profile`] and calls [`render_with`]:
//! the shaders, texture formats, filters, wrap modes, perspective modes, depth formats and
//! passes outside the profile are not compiled into the image, and a plan that needs one is
//! refused before drawing ([`SceneError::NotCompiled`]). [`Plan::features`] says what a plan
//! needs; [`features`] has the design and its reasons. The same scene description serves both.
//!
//! # Scene types and the shading library's
//!
//! A scene describes its lights and materials as a scene file does: `f32` positions and
//! directions, 8-bit colours, and a material that also carries a texture, a reflection and an
//! opacity ([`SceneLight`], [`SceneLightSource`], [`SceneMaterial`], [`ShadowFilterMode`]).
//! The shading library's types are the validated fixed-point values its formulas read
//! ([`crate::shade::light::Light`] and [`crate::shade::light::Material`]: Q16.16 intensities,
//! a unit vector toward the light; the filter types of [`crate::shade::shadow::ShadowFilter`],
//! chosen at compile time). The render pass converts the first into the second once per frame,
//! which is where an invalid value is reported ([`SceneError::Light`]). They are different
//! types for different stages, so they have different names: code that uses both needs no
//! aliases.

pub mod features;
mod plan;
mod render;

pub use features::{Everything, Features, Profile};
pub use plan::*;
pub use render::*;

use crate::math::{FloatError, Mat4F};
use crate::mesh::Mesh;
use crate::pipeline::CullMode;
use crate::pipeline::SubPixelBits;
use crate::shade::light::LightError;
use crate::shade::texture::{format, Rgba8, Texture};
use embedded_graphics_core::pixelcolor::Rgb888;

/// At most this many objects in a scene.
pub const MAX_OBJECTS: usize = 16;
/// At most this many lights in a scene (the lighting stage's bounded count).
pub const MAX_LIGHTS: usize = crate::shade::light::MAX_LIGHTS;

/// How a surface is lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Shading {
    /// No lighting: the base colour as it is.
    Unlit,
    /// One lighting evaluation per triangle, from the face normal.
    Flat,
    /// Lighting per vertex, interpolated.
    #[default]
    Gouraud,
    /// Normal and position interpolated, lighting per fragment.
    Phong,
}

/// How a surface covers what is behind it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Opacity {
    /// Opaque: depth-tested and written.
    #[default]
    Opaque,
    /// Alpha test: fragments whose alpha (texture alpha × material alpha) is below 128 are
    /// discarded; the rest are opaque. No sorting needed.
    Cutout,
    /// Alpha blending, drawn after every opaque surface, back to front, depth test on and
    /// depth write off. Fragments with alpha below 128... are blended like the rest; combine
    /// with a zero-alpha border for a cut-out edge.
    Blend,
}

/// Where a reflective surface gets its colour.
#[derive(Debug, Clone, Copy, Default)]
#[non_exhaustive]
pub enum Reflection<'a> {
    /// Not reflective.
    #[default]
    None,
    /// A static cube map (six faces, for example from flash).
    Static(&'a crate::shade::cubemap::CubeMap<'a, format::Rgb565>),
    /// An environment map rendered every frame from the object's centre: six 90-degree views
    /// of the rest of the scene ([`Settings::environment_size`] texels square).
    Dynamic,
}

/// Texture filtering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum FilterMode {
    /// Nearest texel.
    #[default]
    Nearest,
    /// Bilinear between four texels.
    Bilinear,
}

/// Texture coordinate wrapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum WrapMode {
    /// Repeat.
    #[default]
    Repeat,
    /// Clamp to the edge texel.
    Clamp,
    /// Mirrored repeat.
    Mirror,
}

/// A texture of any supported format, as a material parameter.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum SceneTexture<'a> {
    /// Rgb565 texels.
    Rgb565(Texture<'a, format::Rgb565>),
    /// Rgb888 texels.
    Rgb888(Texture<'a, format::Rgb888>),
    /// 8-bit grey.
    Gray8(Texture<'a, format::Gray8>),
    /// RGBA, 8 bits per channel.
    Rgba8888(Texture<'a, format::Rgba8888>),
    /// ARGB, 4 bits per channel.
    Argb4444(Texture<'a, format::Argb4444>),
    /// 8-bit palette indices.
    Palette8(Texture<'a, format::Palette8>),
}

/// A texture with its sampling state.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct TextureBinding<'a> {
    /// The texels.
    pub texture: SceneTexture<'a>,
    /// Wrap mode in `u`.
    pub wrap_u: WrapMode,
    /// Wrap mode in `v`.
    pub wrap_v: WrapMode,
}

impl<'a> TextureBinding<'a> {
    /// `texture`, repeated in both directions.
    pub const fn new(texture: SceneTexture<'a>) -> Self {
        TextureBinding {
            texture,
            wrap_u: WrapMode::Repeat,
            wrap_v: WrapMode::Repeat,
        }
    }

    /// With wrap modes `u` and `v`.
    pub const fn with_wrap(mut self, u: WrapMode, v: WrapMode) -> Self {
        self.wrap_u = u;
        self.wrap_v = v;
        self
    }
}

/// What a surface looks like: shading model, colour, texture, opacity and reflection.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct SceneMaterial<'a> {
    /// Lighting model.
    pub shading: Shading,
    /// Base colour (multiplied by the texture when there is one).
    pub color: Rgb888,
    /// Material alpha (multiplied by the texture's).
    pub alpha: u8,
    /// Diffuse colour map.
    pub texture: Option<TextureBinding<'a>>,
    /// Specular strength, `0..=255` (0: no specular term).
    pub specular: u8,
    /// Blinn-Phong exponent.
    pub shininess: u32,
    /// Opacity.
    pub opacity: Opacity,
    /// Reflection.
    pub reflection: Reflection<'a>,
    /// Use the mesh's vertex colours as the base colour (unlit materials only: the colours
    /// are interpolated as the classic Gouraud colour lanes, as in S1's `gouraud` variant).
    pub vertex_colors: bool,
}

impl SceneMaterial<'static> {
    /// White, opaque, Gouraud-lit, untextured, not reflective, no specular term (shininess 16).
    pub const DEFAULT: SceneMaterial<'static> = SceneMaterial {
        shading: Shading::Gouraud,
        color: Rgb888::new(255, 255, 255),
        alpha: 255,
        texture: None,
        specular: 0,
        shininess: 16,
        opacity: Opacity::Opaque,
        reflection: Reflection::None,
        vertex_colors: false,
    };
}

impl<'a> SceneMaterial<'a> {
    /// A `shading` material of colour `color`; everything else as [`SceneMaterial::DEFAULT`].
    ///
    /// ```
    /// use fixel::scene::{Opacity, SceneMaterial, Shading};
    /// use embedded_graphics_core::pixelcolor::Rgb888;
    ///
    /// const GLASS: SceneMaterial<'static> = SceneMaterial::new(Shading::Phong, Rgb888::new(90, 160, 255))
    ///     .with_alpha(120)
    ///     .with_opacity(Opacity::Blend)
    ///     .with_specular(200, 64);
    /// assert_eq!(GLASS.alpha, 120);
    /// assert!(GLASS.texture.is_none());
    /// ```
    pub const fn new(shading: Shading, color: Rgb888) -> Self {
        let mut m = SceneMaterial::DEFAULT;
        m.shading = shading;
        m.color = color;
        m
    }

    /// With material alpha `alpha`.
    pub const fn with_alpha(mut self, alpha: u8) -> Self {
        self.alpha = alpha;
        self
    }

    /// With a diffuse colour map.
    pub const fn with_texture(mut self, texture: TextureBinding<'a>) -> Self {
        self.texture = Some(texture);
        self
    }

    /// With a specular term: strength `0..=255` and Blinn-Phong exponent.
    pub const fn with_specular(mut self, specular: u8, shininess: u32) -> Self {
        self.specular = specular;
        self.shininess = shininess;
        self
    }

    /// With opacity `opacity`.
    pub const fn with_opacity(mut self, opacity: Opacity) -> Self {
        self.opacity = opacity;
        self
    }

    /// With reflection `reflection`.
    pub const fn with_reflection(mut self, reflection: Reflection<'a>) -> Self {
        self.reflection = reflection;
        self
    }

    /// Whether the mesh's vertex colours are the base colour (unlit materials only).
    pub const fn with_vertex_colors(mut self, vertex_colors: bool) -> Self {
        self.vertex_colors = vertex_colors;
        self
    }
}

impl Default for SceneMaterial<'_> {
    fn default() -> Self {
        SceneMaterial::DEFAULT
    }
}

/// One mesh with its material, in world space after `model`.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Object<'a> {
    /// The mesh (normals are required for lit shading; see
    /// [`crate::shade::light::vertex_normals`] for meshes without them).
    pub mesh: Mesh<'a>,
    /// Model matrix (rotation, uniform scale and translation).
    pub model: Mat4F,
    /// Material.
    pub material: SceneMaterial<'a>,
    /// Which faces are drawn.
    pub cull: CullMode,
    /// Whether the object is drawn into shadow maps.
    pub casts_shadow: bool,
    /// Whether shadow maps darken it.
    pub receives_shadow: bool,
}

impl<'a> Object<'a> {
    /// `mesh` placed by `model`, drawn with `material`, back faces culled, casting and
    /// receiving shadows.
    ///
    /// ```
    /// use fixel::math::Mat4F;
    /// use fixel::mesh::generate::{Cube, MeshArrays, Shape};
    /// use fixel::mesh::{Indices, Mesh};
    /// use fixel::pipeline::CullMode;
    /// use fixel::scene::{Object, SceneMaterial};
    ///
    /// static CUBE: MeshArrays<24, 12> = match MeshArrays::generate(&Shape::Cube(Cube::DEFAULT)) {
    ///     Ok(m) => m,
    ///     Err(_) => panic!("a valid cube"),
    /// };
    /// let mesh = Mesh::new(&CUBE.positions, Indices::U16(&CUBE.indices))?.with_normals(&CUBE.normals)?;
    /// let object = Object::new(mesh, Mat4F::IDENTITY, SceneMaterial::DEFAULT)
    ///     .with_cull(CullMode::None)
    ///     .with_shadows(false, true);
    /// assert!(!object.casts_shadow && object.receives_shadow);
    /// # Ok::<(), fixel::mesh::MeshError>(())
    /// ```
    pub const fn new(mesh: Mesh<'a>, model: Mat4F, material: SceneMaterial<'a>) -> Self {
        Object {
            mesh,
            model,
            material,
            cull: CullMode::Back,
            casts_shadow: true,
            receives_shadow: true,
        }
    }

    /// With face culling `cull`.
    pub const fn with_cull(mut self, cull: CullMode) -> Self {
        self.cull = cull;
        self
    }

    /// Whether it casts shadows and whether it receives them.
    pub const fn with_shadows(mut self, casts: bool, receives: bool) -> Self {
        self.casts_shadow = casts;
        self.receives_shadow = receives;
        self
    }
}

/// Where a scene light is (`f32`, world space).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum SceneLightSource {
    /// A directional light travelling along `direction` (not necessarily normalised).
    Directional {
        /// The direction light travels.
        direction: [f32; 3],
    },
    /// A point light.
    Point {
        /// Its world position.
        position: [f32; 3],
    },
}

/// A scene light: where it is, its 8-bit colour and whether it casts shadows.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SceneLight {
    /// Directional or point.
    pub source: SceneLightSource,
    /// Its colour.
    pub color: Rgb888,
    /// Whether it casts shadows (directional lights only: an orthographic shadow map).
    pub casts_shadow: bool,
}

impl SceneLight {
    /// A directional light of colour `color` travelling along `direction`, casting no shadow.
    pub const fn directional(direction: [f32; 3], color: Rgb888) -> Self {
        SceneLight {
            source: SceneLightSource::Directional { direction },
            color,
            casts_shadow: false,
        }
    }

    /// A point light of colour `color` at `position`.
    pub const fn point(position: [f32; 3], color: Rgb888) -> Self {
        SceneLight {
            source: SceneLightSource::Point { position },
            color,
            casts_shadow: false,
        }
    }

    /// Whether it casts shadows (directional lights only).
    pub const fn with_shadow(mut self, casts_shadow: bool) -> Self {
        self.casts_shadow = casts_shadow;
        self
    }
}

/// A perspective camera.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Camera {
    /// Eye position.
    pub eye: [f32; 3],
    /// Look-at point.
    pub target: [f32; 3],
    /// Up vector.
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// At `eye`, looking at `target` with `+y` up, a vertical field of view of
    /// `fov_y_degrees` and depth range `near..far` (checked by [`Plan::new`]).
    pub const fn new(
        eye: [f32; 3],
        target: [f32; 3],
        fov_y_degrees: f32,
        near: f32,
        far: f32,
    ) -> Self {
        Camera {
            eye,
            target,
            up: [0.0, 1.0, 0.0],
            fov_y_degrees,
            near,
            far,
        }
    }

    /// With up vector `up`.
    pub const fn with_up(mut self, up: [f32; 3]) -> Self {
        self.up = up;
        self
    }
}

/// The depth buffer, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum DepthMode {
    /// 16-bit z-buffer.
    #[default]
    Z16,
    /// 32-bit z-buffer.
    Z32,
    /// No z-buffer: triangles sorted back to front (the painter's algorithm).
    Painter,
}

/// Perspective correction of varyings ([`crate::shade::perspective`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PerspectiveChoice {
    /// Screen-space linear.
    Affine,
    /// Exact every 16 pixels of a span.
    Every16,
    /// Exact every 8 pixels of a span.
    Every8,
    /// Exact at every pixel.
    #[default]
    Exact,
    /// Exact where a triangle's screen-linear error may exceed half a unit of what its lanes
    /// feed, screen-linear elsewhere ([`crate::shade::perspective`], "Adaptive correction";
    /// the tolerance per lane kind is in the render module). It uses the exact setting's pixel
    /// loops ([`Features::EXACT`]) and the Q11.21 precision.
    Adaptive,
}

/// Precision of the perspective-corrected attribute lanes `a/w` ([`crate::shade::perspective`]'s
/// headroom): a real difference in the stored fixed-point format, so a knob of its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum AttributePrecision {
    /// `a/w` kept as Q16.16, the format of the lanes (`HEADROOM = 0`).
    Q16,
    /// `a/w` kept with 5 more fraction bits, Q11.21 (`HEADROOM = 5`), the default.
    #[default]
    Q21,
}

/// Shadow-map filtering, chosen at run time: each mode is one of the lookup's filter types
/// ([`crate::shade::shadow::SingleTap`], [`crate::shade::shadow::Pcf2x2`],
/// [`crate::shade::shadow::Pcf3x3`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ShadowFilterMode {
    /// One comparison.
    None,
    /// Percentage-closer filtering over 2x2 texels.
    #[default]
    Pcf2x2,
    /// Percentage-closer filtering over 3x3 texels.
    Pcf3x3,
}

/// Effect switches ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Effects {
    /// Shadow maps.
    pub shadows: bool,
    /// Reflections (static and dynamic cube maps).
    pub reflections: bool,
    /// Alpha blending (cut-outs are unaffected).
    pub transparency: bool,
    /// Textures.
    pub textures: bool,
    /// Phong shading (else Gouraud).
    pub phong: bool,
}

impl Effects {
    /// Every effect on.
    pub const ALL: Effects = Effects {
        shadows: true,
        reflections: true,
        transparency: true,
        textures: true,
        phong: true,
    };
    /// Every effect off.
    pub const NONE: Effects = Effects {
        shadows: false,
        reflections: false,
        transparency: false,
        textures: false,
        phong: false,
    };

    /// With shadow maps on or off.
    pub const fn with_shadows(mut self, on: bool) -> Self {
        self.shadows = on;
        self
    }

    /// With reflections on or off.
    pub const fn with_reflections(mut self, on: bool) -> Self {
        self.reflections = on;
        self
    }

    /// With alpha blending on or off.
    pub const fn with_transparency(mut self, on: bool) -> Self {
        self.transparency = on;
        self
    }

    /// With textures on or off.
    pub const fn with_textures(mut self, on: bool) -> Self {
        self.textures = on;
        self
    }

    /// With Phong shading on or off.
    pub const fn with_phong(mut self, on: bool) -> Self {
        self.phong = on;
        self
    }
}

impl Default for Effects {
    fn default() -> Self {
        Effects::ALL
    }
}

/// Render settings: resolution, tiles and the accuracy knobs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Settings {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Tile width.
    pub tile_width: u32,
    /// Tile height.
    pub tile_height: u32,
    /// Sub-pixel precision.
    pub subpixel: SubPixelBits,
    /// Depth buffer.
    pub depth: DepthMode,
    /// Perspective correction.
    pub perspective: PerspectiveChoice,
    /// Precision of perspective-corrected lanes (with [`PerspectiveChoice::Exact`]; the
    /// other modes always use [`AttributePrecision::Q21`]).
    pub precision: AttributePrecision,
    /// Texture filter.
    pub filter: FilterMode,
    /// Shadow-map size (square, texels).
    pub shadow_map_size: u32,
    /// Shadow filter.
    pub shadow_filter: ShadowFilterMode,
    /// Environment-map face size (square, texels).
    pub environment_size: u32,
    /// Effect switches.
    pub effects: Effects,
}

impl Settings {
    /// `width x height` in one full-screen tile, with the defaults of every knob.
    pub const fn new(width: u32, height: u32) -> Settings {
        Settings {
            width,
            height,
            tile_width: width,
            tile_height: height,
            subpixel: SubPixelBits::DEFAULT,
            depth: DepthMode::Z16,
            perspective: PerspectiveChoice::Exact,
            precision: AttributePrecision::Q21,
            filter: FilterMode::Bilinear,
            shadow_map_size: 256,
            shadow_filter: ShadowFilterMode::Pcf2x2,
            environment_size: 64,
            effects: Effects::ALL,
        }
    }

    /// With tiles of `width x height` pixels.
    pub const fn with_tile(mut self, width: u32, height: u32) -> Self {
        self.tile_width = width;
        self.tile_height = height;
        self
    }

    /// With sub-pixel precision `subpixel`.
    pub const fn with_subpixel(mut self, subpixel: SubPixelBits) -> Self {
        self.subpixel = subpixel;
        self
    }

    /// With depth mode `depth`.
    pub const fn with_depth(mut self, depth: DepthMode) -> Self {
        self.depth = depth;
        self
    }

    /// With perspective correction `perspective` and lane precision `precision`.
    pub const fn with_perspective(
        mut self,
        perspective: PerspectiveChoice,
        precision: AttributePrecision,
    ) -> Self {
        self.perspective = perspective;
        self.precision = precision;
        self
    }

    /// With texture filter `filter`.
    pub const fn with_filter(mut self, filter: FilterMode) -> Self {
        self.filter = filter;
        self
    }

    /// With `size x size` shadow maps filtered by `filter`.
    pub const fn with_shadow_map(mut self, size: u32, filter: ShadowFilterMode) -> Self {
        self.shadow_map_size = size;
        self.shadow_filter = filter;
        self
    }

    /// With environment-map faces of `size x size` texels.
    pub const fn with_environment_size(mut self, size: u32) -> Self {
        self.environment_size = size;
        self
    }

    /// With effect switches `effects`.
    pub const fn with_effects(mut self, effects: Effects) -> Self {
        self.effects = effects;
        self
    }
}

/// A scene: objects, lights, camera and settings, all borrowed.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Scene<'a> {
    /// The objects, drawn in this order within a pass.
    pub objects: &'a [Object<'a>],
    /// The lights.
    pub lights: &'a [SceneLight],
    /// Ambient light intensity, `0..=4` (S3: 0.15).
    pub ambient: f32,
    /// The camera.
    pub camera: Camera,
    /// Background colour.
    pub clear: Rgb888,
    /// Settings.
    pub settings: Settings,
}

impl<'a> Scene<'a> {
    /// `objects` lit by `lights`, seen by `camera`, rendered with `settings`; no ambient light
    /// and a black background.
    ///
    /// ```
    /// use embedded_graphics_core::pixelcolor::Rgb888;
    /// use fixel::math::Mat4F;
    /// use fixel::mesh::generate::{MeshArrays, Shape, Sphere};
    /// use fixel::mesh::{Indices, Mesh};
    /// use fixel::scene::{Camera, Object, Plan, Scene, SceneLight, SceneMaterial, Settings, Shading};
    ///
    /// const SPHERE: Sphere = Sphere { radius: 1.0, stacks: 8, slices: 8, center: [0.0; 3], seam: false };
    /// static BALL: MeshArrays<58, 112> = match MeshArrays::generate(&Shape::Sphere(SPHERE)) {
    ///     Ok(m) => m,
    ///     Err(_) => panic!("a valid sphere"),
    /// };
    /// let ball = Mesh::new(&BALL.positions, Indices::U16(&BALL.indices))?.with_normals(&BALL.normals)?;
    /// let red = SceneMaterial::new(Shading::Phong, Rgb888::new(200, 60, 40)).with_specular(128, 32);
    /// let objects = [Object::new(ball, Mat4F::IDENTITY, red)];
    /// let lights = [SceneLight::directional([-1.0, -1.0, -1.0], Rgb888::new(255, 255, 255))];
    /// let camera = Camera::new([0.0, 0.0, 3.0], [0.0; 3], 60.0, 0.5, 10.0);
    /// let scene = Scene::new(&objects, &lights, camera, Settings::new(64, 64).with_tile(64, 8))
    ///     .with_ambient(0.15);
    ///
    /// let plan = Plan::new(&scene, 2).expect("a valid scene");
    /// assert_eq!(plan.tile_pixels(), 64 * 8);
    /// # Ok::<(), fixel::mesh::MeshError>(())
    /// ```
    pub const fn new(
        objects: &'a [Object<'a>],
        lights: &'a [SceneLight],
        camera: Camera,
        settings: Settings,
    ) -> Self {
        Scene {
            objects,
            lights,
            ambient: 0.0,
            camera,
            clear: Rgb888::new(0, 0, 0),
            settings,
        }
    }

    /// With ambient light `ambient` (`0..=4`, checked by [`Plan::new`]).
    pub const fn with_ambient(mut self, ambient: f32) -> Self {
        self.ambient = ambient;
        self
    }

    /// With background colour `clear`.
    pub const fn with_clear(mut self, clear: Rgb888) -> Self {
        self.clear = clear;
        self
    }
}

/// Why a scene cannot be planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SceneError {
    /// More objects than [`MAX_OBJECTS`].
    TooManyObjects {
        /// Objects in the scene.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// More lights than [`MAX_LIGHTS`].
    TooManyLights {
        /// Lights in the scene.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// Width, height, tile or map size outside `1..=max` (a screen or map side is at most
    /// [`MAX_SIZE`], a tile side at most the screen's).
    BadSize {
        /// Which size.
        what: &'static str,
        /// Its value.
        value: u32,
        /// The largest admitted.
        max: u32,
    },
    /// The camera's or an object's matrix could not be built (a value NaN, infinite, out of
    /// range or degenerate).
    Camera(crate::math::MatrixError),
    /// A light is invalid (zero or non-finite direction).
    Light(LightError),
    /// A float input is invalid.
    Float(FloatError),
    /// A lit material on a mesh without normals (object index).
    MissingNormals(usize),
    /// A textured material on a mesh without texture coordinates (object index).
    MissingUvs(usize),
    /// A vertex-colour material on a mesh without colours (object index).
    MissingColors(usize),
    /// The shadow map could not be set up.
    Shadow(crate::shade::shadow::ShadowError),
    /// A lane a draw's shader interpolates would leave its range: world positions beyond the
    /// position limit of the vertex shaders (`±16384` units; the vertex would be dropped), or,
    /// in the general shader's perspective-corrected lanes, world positions or rebased
    /// texture coordinates beyond its headroom (`±512` units with
    /// [`AttributePrecision::Q21`] and the subdivided modes, `±16384` with
    /// [`AttributePrecision::Q16`]; the lane would saturate).
    LaneRange {
        /// The object.
        object: usize,
        /// Which lanes: `"world position"` or `"texture coordinate"`.
        what: &'static str,
        /// Their largest magnitude, in whole units (rounded up).
        reach: u32,
        /// The largest admitted, in units.
        limit: u32,
    },
    /// A buffer's bytes (or the frame's total) do not fit `usize`.
    MemoryOverflow {
        /// Which buffer.
        what: &'static str,
    },
    /// The plan uses renderer features the profile it is rendered with was not compiled with
    /// ([`features`]).
    NotCompiled {
        /// The features missing from the profile.
        missing: Features,
    },
}

impl core::fmt::Display for SceneError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SceneError::TooManyObjects { count, limit } => {
                write!(f, "{count} objects, a scene has at most {limit}")
            }
            SceneError::TooManyLights { count, limit } => {
                write!(f, "{count} lights, a scene has at most {limit}")
            }
            SceneError::BadSize { what, value, max } => {
                write!(f, "the {what} is {value}, it must be 1..={max}")
            }
            SceneError::Camera(e) => write!(f, "the camera or a model matrix is unusable: {e}"),
            SceneError::Light(e) => write!(f, "a light is unusable: {e}"),
            SceneError::Float(e) => write!(f, "a scene value is unusable: {e}"),
            SceneError::MissingNormals(i) => {
                write!(f, "object {i} is lit but its mesh has no normals")
            }
            SceneError::MissingUvs(i) => write!(
                f,
                "object {i} is textured but its mesh has no texture coordinates"
            ),
            SceneError::MissingColors(i) => {
                write!(f, "object {i} uses vertex colours but its mesh has none")
            }
            SceneError::Shadow(e) => write!(f, "the shadow map cannot be set up: {e}"),
            SceneError::LaneRange {
                object,
                what,
                reach,
                limit,
            } => write!(
                f,
                "object {object}'s {what} lanes reach {reach} units, its shader holds {limit}"
            ),
            SceneError::MemoryOverflow { what } => {
                write!(
                    f,
                    "the {what} needs more bytes than this target can address"
                )
            }
            SceneError::NotCompiled { missing } => write!(
                f,
                "the scene needs renderer features this renderer was not compiled with: {missing}"
            ),
        }
    }
}

impl core::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            SceneError::Camera(e) => Some(e),
            SceneError::Float(e) => Some(e),
            SceneError::Light(e) => Some(e),
            SceneError::Shadow(e) => Some(e),
            _ => None,
        }
    }
}

impl From<crate::math::MatrixError> for SceneError {
    fn from(e: crate::math::MatrixError) -> Self {
        SceneError::Camera(e)
    }
}

impl From<LightError> for SceneError {
    fn from(e: LightError) -> Self {
        SceneError::Light(e)
    }
}

impl From<FloatError> for SceneError {
    fn from(e: FloatError) -> Self {
        SceneError::Float(e)
    }
}

impl SceneTexture<'_> {
    /// The texel at `(u, v)` with the binding's wrap modes and `filter`.
    #[inline]
    pub fn sample(
        &self,
        filter: FilterMode,
        wrap_u: WrapMode,
        wrap_v: WrapMode,
        u: crate::math::Scalar,
        v: crate::math::Scalar,
    ) -> Rgba8 {
        macro_rules! by_format {
            ($t:expr) => {
                sample_any($t, filter, wrap_u, wrap_v, u, v)
            };
        }
        match self {
            SceneTexture::Rgb565(t) => by_format!(t),
            SceneTexture::Rgb888(t) => by_format!(t),
            SceneTexture::Gray8(t) => by_format!(t),
            SceneTexture::Rgba8888(t) => by_format!(t),
            SceneTexture::Argb4444(t) => by_format!(t),
            SceneTexture::Palette8(t) => by_format!(t),
        }
    }

    /// [`SceneTexture::sample`] with 8 fraction bits per channel (`255 << 8` = full): for
    /// shading that scales the texel further and rounds once ([`Texture::bilinear_q8`]).
    #[inline]
    pub fn sample_q8(
        &self,
        filter: FilterMode,
        wrap_u: WrapMode,
        wrap_v: WrapMode,
        u: crate::math::Scalar,
        v: crate::math::Scalar,
    ) -> [u16; 4] {
        match self {
            SceneTexture::Rgb565(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
            SceneTexture::Rgb888(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
            SceneTexture::Gray8(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
            SceneTexture::Rgba8888(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
            SceneTexture::Argb4444(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
            SceneTexture::Palette8(t) => sample_any_q8(t, filter, wrap_u, wrap_v, u, v),
        }
    }

    /// Width and height in texels.
    pub fn size(&self) -> (u32, u32) {
        match self {
            SceneTexture::Rgb565(t) => (t.width(), t.height()),
            SceneTexture::Rgb888(t) => (t.width(), t.height()),
            SceneTexture::Gray8(t) => (t.width(), t.height()),
            SceneTexture::Rgba8888(t) => (t.width(), t.height()),
            SceneTexture::Argb4444(t) => (t.width(), t.height()),
            SceneTexture::Palette8(t) => (t.width(), t.height()),
        }
    }
}

/// Runs `$body` with the type aliases `$wu`, `$wv` bound to the wrap types of the runtime
/// modes `$u`, `$v`: one match per sample (the scene layer's price for materials chosen at run
/// time; the core's shaders choose them by type).
macro_rules! with_wraps {
    ($u:expr, $v:expr, |$wu:ident, $wv:ident| $body:expr) => {{
        use crate::shade::texture::{ClampToEdge, MirroredRepeat, Repeat};
        macro_rules! arm {
            ($a:ty, $b:ty) => {{
                type $wu = $a;
                type $wv = $b;
                $body
            }};
        }
        match ($u, $v) {
            (WrapMode::Repeat, WrapMode::Repeat) => arm!(Repeat, Repeat),
            (WrapMode::Repeat, WrapMode::Clamp) => arm!(Repeat, ClampToEdge),
            (WrapMode::Repeat, WrapMode::Mirror) => arm!(Repeat, MirroredRepeat),
            (WrapMode::Clamp, WrapMode::Repeat) => arm!(ClampToEdge, Repeat),
            (WrapMode::Clamp, WrapMode::Clamp) => arm!(ClampToEdge, ClampToEdge),
            (WrapMode::Clamp, WrapMode::Mirror) => arm!(ClampToEdge, MirroredRepeat),
            (WrapMode::Mirror, WrapMode::Repeat) => arm!(MirroredRepeat, Repeat),
            (WrapMode::Mirror, WrapMode::Clamp) => arm!(MirroredRepeat, ClampToEdge),
            (WrapMode::Mirror, WrapMode::Mirror) => arm!(MirroredRepeat, MirroredRepeat),
        }
    }};
}

/// One sample with runtime-chosen filter and wraps.
#[inline]
fn sample_any<F: crate::shade::texture::TexelFormat>(
    t: &Texture<'_, F>,
    filter: FilterMode,
    wrap_u: WrapMode,
    wrap_v: WrapMode,
    u: crate::math::Scalar,
    v: crate::math::Scalar,
) -> Rgba8 {
    use crate::shade::texture::{Bilinear, Nearest};
    match filter {
        FilterMode::Nearest => {
            with_wraps!(wrap_u, wrap_v, |WU, WV| t.sample::<Nearest, WU, WV>(u, v))
        }
        FilterMode::Bilinear => {
            with_wraps!(wrap_u, wrap_v, |WU, WV| t.sample::<Bilinear, WU, WV>(u, v))
        }
    }
}

/// [`sample_any`] with 8 fraction bits ([`Texture::bilinear_q8`]; a nearest texel is exact).
#[inline]
fn sample_any_q8<F: crate::shade::texture::TexelFormat>(
    t: &Texture<'_, F>,
    filter: FilterMode,
    wrap_u: WrapMode,
    wrap_v: WrapMode,
    u: crate::math::Scalar,
    v: crate::math::Scalar,
) -> [u16; 4] {
    use crate::shade::texture::Nearest;
    match filter {
        FilterMode::Nearest => {
            let c = with_wraps!(wrap_u, wrap_v, |WU, WV| t.sample::<Nearest, WU, WV>(u, v));
            [c.r, c.g, c.b, c.a].map(|x| (x as u16) << 8)
        }
        FilterMode::Bilinear => with_wraps!(wrap_u, wrap_v, |WU, WV| t.bilinear_q8::<WU, WV>(u, v)),
    }
}

#[cfg(test)]
mod tests {
    use super::SceneError;
    use crate::math::{FloatError, MatrixError};
    use core::fmt::Write;

    fn text(e: &dyn core::error::Error) -> heapless::String<256> {
        let mut s = heapless::String::new();
        write!(s, "{e}").unwrap();
        s
    }

    #[test]
    fn error_messages() {
        let cases: [(SceneError, &str); 12] = [
            (
                SceneError::TooManyObjects {
                    count: 17,
                    limit: 16,
                },
                "17 objects, a scene has at most 16",
            ),
            (
                SceneError::TooManyLights { count: 9, limit: 8 },
                "9 lights, a scene has at most 8",
            ),
            (
                SceneError::BadSize {
                    what: "tile width",
                    value: 300,
                    max: 240,
                },
                "the tile width is 300, it must be 1..=240",
            ),
            (
                SceneError::Camera(MatrixError::Degenerate),
                "the camera or a model matrix is unusable: the matrix parameters describe no \
                 transform (an empty field of view, aspect or box, near <= 0, far <= near, eye \
                 at the target, or up along the view)",
            ),
            (
                SceneError::Float(FloatError::NotANumber),
                "a scene value is unusable: the value is NaN",
            ),
            (
                SceneError::MissingNormals(1),
                "object 1 is lit but its mesh has no normals",
            ),
            (
                SceneError::MissingUvs(2),
                "object 2 is textured but its mesh has no texture coordinates",
            ),
            (
                SceneError::MissingColors(3),
                "object 3 uses vertex colours but its mesh has none",
            ),
            (
                SceneError::Light(crate::shade::light::LightError::ZeroDirection),
                "a light is unusable: a directional light has a zero direction",
            ),
            (
                SceneError::LaneRange {
                    object: 1,
                    what: "world position",
                    reach: 601,
                    limit: 512,
                },
                "object 1's world position lanes reach 601 units, its shader holds 512",
            ),
            (
                SceneError::MemoryOverflow {
                    what: "colour tile",
                },
                "the colour tile needs more bytes than this target can address",
            ),
            (
                SceneError::NotCompiled {
                    missing: super::Features::SHADOWS.union(super::Features::SHADOW_PCF2X2),
                },
                "the scene needs renderer features this renderer was not compiled with: \
                 SHADOWS | SHADOW_PCF2X2",
            ),
        ];
        for (e, want) in cases {
            assert_eq!(text(&e), want);
        }
        let e = SceneError::Float(FloatError::Infinite);
        assert!(core::error::Error::source(&e).is_some());
    }
}
