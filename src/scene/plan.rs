//! The render plan: passes, per-draw varyings and buffer sizes, derived from a scene.

use super::features::Features;
use super::{
    DepthMode, Opacity, PerspectiveChoice, Reflection, Scene, SceneError, Shading, MAX_LIGHTS,
    MAX_OBJECTS,
};
use core::fmt;

/// At most this many passes: a shadow pass per light, an environment pass per object, the
/// opaque and the transparent pass.
pub const MAX_PASSES: usize = MAX_LIGHTS + MAX_OBJECTS + 2;

/// Largest screen, tile or map side.
pub const MAX_SIZE: u32 = 4096;

/// Bytes per entry of the back-to-front sort ([`crate::order`]).
pub const SORT_ENTRY_BYTES: usize = core::mem::size_of::<crate::order::SortEntry>();

/// One pass of a frame, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Pass {
    /// Depth from light `light` into a `size x size` 16-bit shadow map, drawing `casters`
    /// objects.
    Shadow {
        /// Index into [`Scene::lights`].
        light: usize,
        /// Map side in texels.
        size: u32,
        /// Objects drawn into it.
        casters: usize,
    },
    /// Six 90-degree views from the centre of object `object` into its environment map,
    /// drawing every other opaque object.
    Environment {
        /// Index into [`Scene::objects`].
        object: usize,
        /// Face side in texels.
        size: u32,
    },
    /// Opaque and cut-out objects (sorted back to front in [`DepthMode::Painter`]).
    Opaque {
        /// Objects drawn.
        draws: usize,
        /// Triangles sorted (painter's mode only, else 0).
        sorted_triangles: usize,
    },
    /// Blended objects, back to front, depth test on and depth write off.
    Transparent {
        /// Objects drawn.
        draws: usize,
        /// Triangles sorted.
        sorted_triangles: usize,
    },
}

/// The lighting part of a draw's shader, after the effect switches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LightingKind {
    /// No lighting.
    Unlit,
    /// One evaluation per face (diffuse and specular lanes constant over the triangle).
    Flat,
    /// Per-vertex diffuse and specular light, interpolated.
    Gouraud,
    /// Normal and position interpolated, lit per fragment.
    Phong,
    /// Mirror: normal and position interpolated, a cube-map sample per fragment.
    Reflect,
}

/// How many Q16.16 lanes of each kind a draw interpolates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Lanes {
    /// Colour: 3. Vertex colours, or the lit colour of a plain (untextured, unshadowed,
    /// opaque) flat or Gouraud draw. Without a `w` lane it is the screen-linear fast path;
    /// with one (unlit vertex colours under a perspective-correcting setting) the general
    /// shader corrects it.
    pub color: u8,
    /// Diffuse and specular light (flat, Gouraud): 6.
    pub light: u8,
    /// Normal and world position (Phong, reflection): 6.
    pub normal_position: u8,
    /// Texture coordinates: 2.
    pub uv: u8,
    /// Light-space position for the shadow lookup: 3.
    pub light_space: u8,
    /// `n·l` for the shadow bias (flat and Gouraud receivers; Phong has the normal): 1.
    pub n_dot_l: u8,
    /// Clip `w` for perspective correction: 1.
    pub w: u8,
}

impl Lanes {
    /// The lanes the draw steps per pixel: 0, 3 for the screen-linear colour fast path, else
    /// the general shader's next lane class (7 or 13) at or above [`Lanes::total`] (see
    /// [`crate::scene`]'s render module docs).
    pub const fn stepped(&self) -> usize {
        let t = self.total();
        if t == 0 {
            0
        } else if self.color == 3 && self.w == 0 {
            3
        } else if t <= 7 {
            7
        } else {
            13
        }
    }

    /// Total varyings the draw uses.
    pub const fn total(&self) -> usize {
        self.color as usize
            + self.light as usize
            + self.normal_position as usize
            + self.uv as usize
            + self.light_space as usize
            + self.n_dot_l as usize
            + self.w as usize
    }
}

/// What one object's draw does in the colour passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct DrawPlan {
    /// Index into [`Scene::objects`].
    pub object: usize,
    /// Lighting after the effect switches.
    pub lighting: LightingKind,
    /// Whether the texture is sampled.
    pub textured: bool,
    /// Whether the shadow map is looked up (index of the shadow pass's light).
    pub shadow_light: Option<usize>,
    /// Opacity after the effect switches.
    pub opacity: Opacity,
    /// The varyings it interpolates.
    pub lanes: Lanes,
}

impl DrawPlan {
    /// Whether the draw runs the general shader (`SurfaceVs`/`SurfaceFs` in the perspective
    /// wrapper); the others are the constant-colour shader and the screen-linear colour paths.
    pub fn uses_general_shader(&self) -> bool {
        let l = &self.lanes;
        !(l.total() == 0 || (l.color == 3 && l.w == 0))
    }
}

/// Bytes of every buffer a frame needs; all caller-provided ([`super::SceneBuffers`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct Memory {
    /// Colour tile.
    pub color_tile: usize,
    /// Depth tile (0 in painter's mode).
    pub depth_tile: usize,
    /// Shadow maps (16-bit texels).
    pub shadow_maps: usize,
    /// Environment faces (Rgb565) and the depth buffer they are rendered with.
    pub environment: usize,
    /// Sort entries (painter's mode, transparency).
    pub sort: usize,
}

impl Memory {
    /// Sum of all buffers (saturated at `usize::MAX`; exact for a [`Plan`]'s memory, which
    /// [`Plan::new`] checks to fit).
    pub const fn total(&self) -> usize {
        self.color_tile
            .saturating_add(self.depth_tile)
            .saturating_add(self.shadow_maps)
            .saturating_add(self.environment)
            .saturating_add(self.sort)
    }
}

/// What a scene will run and what it needs, bound to that scene ([module docs](super)).
///
/// A plan is made by [`Plan::new`] from one scene and carries that scene (a copy of the
/// [`Scene`] value, which borrows the same meshes, materials and lights): [`super::render`]
/// takes the plan alone, so a frame always runs the scene its plan was checked against. Its
/// parts are read through accessors; nothing in a plan can be changed after it is checked.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use fixel::scene::{Pass, Plan};
/// let scene = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
/// let plan = Plan::new(&scene.scene(), 2).unwrap();
/// assert!(matches!(plan.passes()[0], Pass::Shadow { size: 256, .. }));
/// assert_eq!(plan.memory().shadow_maps, 256 * 256 * 2);
/// assert_eq!(plan.scene().objects.len(), 4);
/// println!("{plan}");
/// # }
/// ```
///
/// The plan cannot outlive the data of its scene:
///
/// ```compile_fail
/// use fixel::scene::Plan;
/// let plan = {
///     let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
///     Plan::new(&s3.scene(), 2).unwrap()
/// }; // `s3` (the objects the plan draws) is dropped here
/// println!("{plan}");
/// ```
#[derive(Debug, Clone)]
pub struct Plan<'a> {
    scene: Scene<'a>,
    passes: heapless::Vec<Pass, MAX_PASSES>,
    draws: heapless::Vec<DrawPlan, MAX_OBJECTS>,
    memory: Memory,
    shadow_texels: usize,
    environment_texels: usize,
    environment_band_texels: usize,
    sort_entries: usize,
    tile_pixels: usize,
}

fn check_size(what: &'static str, value: u32, max: u32) -> Result<(), SceneError> {
    if value == 0 || value > max {
        return Err(SceneError::BadSize { what, value, max });
    }
    Ok(())
}

/// `a · b`, or [`SceneError::MemoryOverflow`] naming `what`.
fn bytes(what: &'static str, a: usize, b: usize) -> Result<usize, SceneError> {
    a.checked_mul(b).ok_or(SceneError::MemoryOverflow { what })
}

/// `a + b`, or [`SceneError::MemoryOverflow`] naming `what`.
fn sum(what: &'static str, a: usize, b: usize) -> Result<usize, SceneError> {
    a.checked_add(b).ok_or(SceneError::MemoryOverflow { what })
}

impl<'a> Plan<'a> {
    /// Derives and checks the plan of `scene` for a colour format of `color_bytes` bytes per
    /// pixel.
    ///
    /// Every limit a frame relies on is checked here, before a pixel is drawn: the object and
    /// light counts ([`MAX_OBJECTS`], [`MAX_LIGHTS`]), the screen, tile, shadow-map and
    /// environment sizes ([`MAX_SIZE`]), the bytes of every buffer (they must fit `usize`),
    /// the camera, model and light values, the shadow map's light space, the meshes'
    /// attributes each material needs, and the range of the lanes each draw's shader
    /// interpolates ([`SceneError::LaneRange`]: world positions within the general shader's
    /// perspective headroom, `±512` units, texture coordinates likewise after rebasing). A
    /// plan from this function renders without [`SceneRenderError::Scene`](super::SceneRenderError::Scene)
    /// errors, given buffers of the sizes it states.
    ///
    /// ```
    /// # #[cfg(feature = "scenes")] {
    /// use fixel::math::Mat4F;
    /// use fixel::scene::{Plan, SceneError};
    /// let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
    /// // The Phong torus moved 600 units away: its position lanes would saturate.
    /// let mut objects = s3.objects;
    /// objects[1].model = Mat4F::translation([600.0, 0.0, 0.0]).unwrap();
    /// let mut scene = s3.scene();
    /// scene.objects = &objects;
    /// assert_eq!(
    ///     Plan::new(&scene, 2).err(),
    ///     Some(SceneError::LaneRange { object: 1, what: "world position", reach: 601, limit: 512 })
    /// );
    /// # }
    /// ```
    pub fn new(scene: &Scene<'a>, color_bytes: usize) -> Result<Plan<'a>, SceneError> {
        let s = &scene.settings;
        check_size("width", s.width, MAX_SIZE)?;
        check_size("height", s.height, MAX_SIZE)?;
        check_size("tile width", s.tile_width, s.width)?;
        check_size("tile height", s.tile_height, s.height)?;
        if scene.objects.len() > MAX_OBJECTS {
            return Err(SceneError::TooManyObjects {
                count: scene.objects.len(),
                limit: MAX_OBJECTS,
            });
        }
        if scene.lights.len() > MAX_LIGHTS {
            return Err(SceneError::TooManyLights {
                count: scene.lights.len(),
                limit: MAX_LIGHTS,
            });
        }
        super::render::camera_matrices(scene, s.width, s.height)?;
        let fx = s.effects;
        let any_caster = scene.objects.iter().any(|o| o.casts_shadow);
        let any_receiver = scene.objects.iter().any(|o| o.receives_shadow);
        let mut plan = Plan {
            scene: *scene,
            passes: heapless::Vec::new(),
            draws: heapless::Vec::new(),
            memory: Memory::default(),
            shadow_texels: 0,
            environment_texels: 0,
            environment_band_texels: 0,
            sort_entries: 0,
            // Both sides are at most MAX_SIZE = 2^12: the product is below 2^24.
            tile_pixels: (s.tile_width * s.tile_height) as usize,
        };
        // Shadow passes: one per shadowing directional light, when something casts and
        // something receives.
        let mut shadow_light = None;
        if fx.shadows && any_caster && any_receiver {
            for (i, l) in scene.lights.iter().enumerate() {
                if l.casts_shadow
                    && matches!(l.source, super::SceneLightSource::Directional { .. })
                    && shadow_light.is_none()
                {
                    check_size("shadow map size", s.shadow_map_size, MAX_SIZE)?;
                    let casters = scene.objects.iter().filter(|o| o.casts_shadow).count();
                    plan.push(Pass::Shadow {
                        light: i,
                        size: s.shadow_map_size,
                        casters,
                    })?;
                    // At most MAX_SIZE^2 = 2^24.
                    plan.shadow_texels = (s.shadow_map_size * s.shadow_map_size) as usize;
                    shadow_light = Some(i);
                }
            }
        }
        // Environment passes.
        if fx.reflections {
            for (i, o) in scene.objects.iter().enumerate() {
                if matches!(o.material.reflection, Reflection::Dynamic) {
                    check_size("environment size", s.environment_size, MAX_SIZE)?;
                    plan.push(Pass::Environment {
                        object: i,
                        size: s.environment_size,
                    })?;
                    // At most MAX_SIZE^2 = 2^24, and MAX_SIZE · 16 for the band.
                    let face = (s.environment_size * s.environment_size) as usize;
                    let faces = bytes("environment map", 6, face)?;
                    plan.environment_texels =
                        sum("environment map", plan.environment_texels, faces)?;
                    let band = (s.environment_size * s.environment_size.min(16)) as usize;
                    plan.environment_band_texels = plan.environment_band_texels.max(band);
                }
            }
        }
        // Draws.
        let (mut opaque, mut transparent) = (0usize, 0usize);
        let (mut opaque_tris, mut transparent_tris) = (0usize, 0usize);
        // Sorting is per object and per tile: the largest sorted object sets the entries.
        let (mut opaque_max, mut transparent_max) = (0usize, 0usize);
        for (i, o) in scene.objects.iter().enumerate() {
            let d = draw_plan(scene, i, o, shadow_light)?;
            let caster = shadow_light.is_some() && o.casts_shadow;
            check_lanes(scene, o, &d, caster)?;
            // The sum of at most MAX_OBJECTS slice lengths: far below usize::MAX.
            let n = o.mesh.triangle_count();
            if d.opacity == Opacity::Blend {
                transparent += 1;
                transparent_tris = transparent_tris.saturating_add(n);
                transparent_max = transparent_max.max(n);
            } else {
                opaque += 1;
                opaque_tris = opaque_tris.saturating_add(n);
                opaque_max = opaque_max.max(n);
            }
            plan.draws.push(d).map_err(|_| SceneError::TooManyObjects {
                count: scene.objects.len(),
                limit: MAX_OBJECTS,
            })?;
        }
        let painter = s.depth == DepthMode::Painter;
        let opaque_sorted = if painter { opaque_tris } else { 0 };
        plan.push(Pass::Opaque {
            draws: opaque,
            sorted_triangles: opaque_sorted,
        })?;
        if transparent > 0 {
            plan.push(Pass::Transparent {
                draws: transparent,
                sorted_triangles: transparent_tris,
            })?;
        }
        plan.sort_entries = if painter { opaque_max } else { 0 }.max(transparent_max);
        let depth_bytes = match s.depth {
            DepthMode::Z16 => 2,
            DepthMode::Z32 => 4,
            DepthMode::Painter => 0,
        };
        let environment = sum(
            "environment map",
            bytes("environment map", plan.environment_texels, 2)?,
            bytes("environment band", plan.environment_band_texels, 4)?,
        )?;
        plan.memory = Memory {
            color_tile: bytes("colour tile", plan.tile_pixels, color_bytes)?,
            depth_tile: bytes("depth tile", plan.tile_pixels, depth_bytes)?,
            shadow_maps: bytes("shadow map", plan.shadow_texels, 2)?,
            environment,
            sort: bytes("sort entries", plan.sort_entries, SORT_ENTRY_BYTES)?,
        };
        // The total fits too, so that `Memory::total` is exact.
        let m = &plan.memory;
        [m.depth_tile, m.shadow_maps, m.environment, m.sort]
            .into_iter()
            .try_fold(m.color_tile, |t, b| sum("frame", t, b))?;
        // The values each pass converts (lights, shadow light space, every draw's
        // transforms and material in every view) are converted once here, so that a frame
        // cannot fail on them halfway.
        super::render::check_views(&plan)?;
        Ok(plan)
    }

    fn push(&mut self, p: Pass) -> Result<(), SceneError> {
        // MAX_PASSES has room for a shadow pass per light, an environment pass per object and
        // the two colour passes, and the counts were checked: this cannot fail.
        self.passes.push(p).map_err(|_| SceneError::TooManyObjects {
            count: self.scene.objects.len(),
            limit: MAX_OBJECTS,
        })
    }

    /// The scene this plan was made for (the one [`super::render`] draws).
    pub fn scene(&self) -> &Scene<'a> {
        &self.scene
    }

    /// The passes, in the order they run.
    pub fn passes(&self) -> &[Pass] {
        &self.passes
    }

    /// The colour-pass draws, in scene order.
    pub fn draws(&self) -> &[DrawPlan] {
        &self.draws
    }

    /// The draw plan of object `object`, if it is drawn.
    pub fn draw(&self, object: usize) -> Option<&DrawPlan> {
        self.draws.iter().find(|d| d.object == object)
    }

    /// Bytes of every buffer.
    pub fn memory(&self) -> Memory {
        self.memory
    }

    /// Colour and depth tile pixels ([`super::SceneBuffers::color`] and the depth tile of the
    /// scene's [`DepthMode`] must hold them).
    pub fn tile_pixels(&self) -> usize {
        self.tile_pixels
    }

    /// Shadow-map texels (`u16`) [`super::SceneBuffers::shadow`] must hold.
    pub fn shadow_texels(&self) -> usize {
        self.shadow_texels
    }

    /// Environment texels (`Rgb565`) [`super::SceneBuffers::environment`] must hold.
    pub fn environment_texels(&self) -> usize {
        self.environment_texels
    }

    /// Texels of the colour and depth bands environment faces are rendered in
    /// ([`super::SceneBuffers::environment_band`], [`super::SceneBuffers::environment_depth`]):
    /// `size x min(size, 16)`.
    pub fn environment_band_texels(&self) -> usize {
        self.environment_band_texels
    }

    /// Sort entries [`super::SceneBuffers::sort`] must hold.
    pub fn sort_entries(&self) -> usize {
        self.sort_entries
    }

    /// The renderer features this frame uses ([`super::features`]): a profile must contain
    /// them for [`super::render_with`] to draw it.
    ///
    /// ```
    /// # #[cfg(feature = "scenes")] {
    /// use fixel::scene::{Effects, Features, Plan};
    /// let s3 = fixel::scenes::s3::scene(Effects::NONE).unwrap();
    /// let f = Plan::new(&s3.scene(), 2).unwrap().features();
    /// assert!(f.contains(Features::GOURAUD.union(Features::Z16)));
    /// assert!(!f.intersects(Features::SHADOWS.union(Features::PHONG)));
    /// # }
    /// ```
    pub fn features(&self) -> Features {
        let s = &self.scene.settings;
        let mut f = match s.depth {
            super::DepthMode::Z16 => Features::Z16,
            super::DepthMode::Z32 => Features::Z32,
            super::DepthMode::Painter => Features::PAINTER,
        };
        let filter = match s.filter {
            super::FilterMode::Nearest => Features::NEAREST,
            super::FilterMode::Bilinear => Features::BILINEAR,
        };
        for p in &self.passes {
            match p {
                Pass::Shadow { .. } => f = f.union(Features::SHADOWS),
                Pass::Environment { .. } => {
                    // The faces are drawn into a 16-bit depth band.
                    f = f.union(Features::DYNAMIC_REFLECTION).union(Features::Z16)
                }
                _ => {}
            }
        }
        for d in &self.draws {
            let Some(o) = self.scene.objects.get(d.object) else {
                continue;
            };
            let m = &o.material;
            let l = &d.lanes;
            f = f.union(match d.lighting {
                LightingKind::Unlit if l.color == 3 => Features::VERTEX_COLORS,
                LightingKind::Unlit => Features::UNLIT,
                LightingKind::Flat => Features::FLAT,
                LightingKind::Gouraud => Features::GOURAUD,
                LightingKind::Phong => Features::PHONG,
                LightingKind::Reflect => match m.reflection {
                    Reflection::Dynamic => Features::DYNAMIC_REFLECTION.union(filter),
                    _ => Features::STATIC_REFLECTION.union(filter),
                },
            });
            if d.textured {
                if let Some(t) = &m.texture {
                    f = f.union(filter).union(texture_feature(&t.texture));
                    for w in [t.wrap_u, t.wrap_v] {
                        f = f.union(match w {
                            super::WrapMode::Repeat => Features::REPEAT,
                            super::WrapMode::Clamp => Features::CLAMP,
                            super::WrapMode::Mirror => Features::MIRROR,
                        });
                    }
                }
            }
            if d.shadow_light.is_some() {
                f = f.union(Features::SHADOWS).union(match s.shadow_filter {
                    super::ShadowFilterMode::None => Features::SHADOW_SINGLE,
                    super::ShadowFilterMode::Pcf2x2 => Features::SHADOW_PCF2X2,
                    super::ShadowFilterMode::Pcf3x3 => Features::SHADOW_PCF3X3,
                });
            }
            f = f.union(match d.opacity {
                Opacity::Opaque => Features::NONE,
                Opacity::Cutout => Features::CUTOUT,
                Opacity::Blend => Features::BLEND,
            });
            if d.uses_general_shader() {
                f = f.union(perspective_feature(s.perspective, s.precision));
            }
        }
        f
    }
}

/// Largest raw Q16.16 magnitude of a lane the general shader corrects with `headroom` bits
/// ([`crate::shade::perspective`]: `|a| <= 2^(30 - h)` keeps `a·q·2^h / 2^30` within
/// `±2^30`); with `headroom` 0 it is also the world-position limit of the vertex shaders
/// ([`crate::math::Vec3::within_position_limit`]).
const fn lane_limit(headroom: u32) -> i64 {
    1 << (30 - headroom)
}

/// A raw Q16.16 magnitude in whole units, rounded up, saturated to `u32`.
fn units(raw: i64) -> u32 {
    let u = (raw + 0xFFFF) >> 16;
    u32::try_from(u).unwrap_or(u32::MAX)
}

/// Checks the ranges of the lanes draw `d` of object `o` interpolates: world positions within
/// the position limit wherever a vertex shader computes them, the shadow pass's included for
/// a `caster` (beyond it the vertex would be dropped), and within the perspective headroom
/// where they are corrected lanes (beyond it they would saturate), and texture coordinates,
/// after the per-triangle rebasing, within the headroom.
fn check_lanes(
    scene: &Scene<'_>,
    o: &super::Object<'_>,
    d: &DrawPlan,
    caster: bool,
) -> Result<(), SceneError> {
    let l = &d.lanes;
    let s = &scene.settings;
    // Only the constant-colour shader and the unlit vertex-colour fast path compute no world
    // positions.
    let world =
        caster || !(l.total() == 0 || (l.stepped() == 3 && d.lighting == LightingKind::Unlit));
    let corrected = s.perspective != PerspectiveChoice::Affine && l.stepped() > 3;
    let headroom = match (s.perspective, s.precision) {
        (PerspectiveChoice::Exact, super::AttributePrecision::Q16) => 0,
        _ => super::render::HEADROOM,
    };
    let object = d.object;
    if world {
        let limit = if corrected && l.normal_position > 0 {
            lane_limit(headroom)
        } else {
            lane_limit(0)
        };
        let model = o.model.to_fixed()?;
        let mut reach = 0i64;
        for p in o.mesh.positions() {
            let r = match model.transform_point(*p) {
                Some(w) => [w.x, w.y, w.z]
                    .into_iter()
                    .map(|c| (c.to_bits() as i64).abs())
                    .max()
                    .unwrap_or(0),
                // Beyond i32: beyond every limit.
                None => 1 << 31,
            };
            reach = reach.max(r);
        }
        if reach > limit {
            return Err(SceneError::LaneRange {
                object,
                what: "world position",
                reach: units(reach),
                limit: units(limit),
            });
        }
    }
    if d.textured && corrected {
        let wraps = o.material.texture.map(|t| (t.wrap_u, t.wrap_v));
        if let Some((wu, wv)) = wraps {
            let limit = lane_limit(headroom);
            let mut reach = 0i64;
            for t in 0..o.mesh.triangle_count() {
                let Some(idx) = o.mesh.triangle(t) else {
                    continue;
                };
                let uv = idx.map(|i| o.mesh.vertex(i).and_then(|v| v.uv).unwrap_or_default());
                for (k, w) in [(0, wu), (1, wv)] {
                    let mut c = uv.map(|p| [p[k].to_bits()]);
                    rebase_coords(w, &mut c);
                    for [x] in c {
                        reach = reach.max((x as i64).abs());
                    }
                }
            }
            if reach > limit {
                return Err(SceneError::LaneRange {
                    object,
                    what: "texture coordinate",
                    reach: units(reach),
                    limit: units(limit),
                });
            }
        }
    }
    Ok(())
}

/// One coordinate of a triangle rebased as the general shader rebases it.
fn rebase_coords(w: super::WrapMode, c: &mut [[i32; 1]; 3]) {
    use crate::shade::texture::{rebase_lane, ClampToEdge, MirroredRepeat, Repeat};
    match w {
        super::WrapMode::Repeat => rebase_lane::<Repeat, 1>(c, 0),
        super::WrapMode::Clamp => rebase_lane::<ClampToEdge, 1>(c, 0),
        super::WrapMode::Mirror => rebase_lane::<MirroredRepeat, 1>(c, 0),
    }
}

/// The effective shading of object `i` after the effect switches, and its lanes.
fn draw_plan(
    scene: &Scene<'_>,
    i: usize,
    o: &super::Object<'_>,
    shadow_light: Option<usize>,
) -> Result<DrawPlan, SceneError> {
    let m = &o.material;
    let fx = scene.settings.effects;
    let reflect = fx.reflections && !matches!(m.reflection, Reflection::None);
    let lighting = if reflect {
        LightingKind::Reflect
    } else {
        match m.shading {
            Shading::Unlit => LightingKind::Unlit,
            Shading::Flat => LightingKind::Flat,
            Shading::Gouraud => LightingKind::Gouraud,
            Shading::Phong if fx.phong => LightingKind::Phong,
            Shading::Phong => LightingKind::Gouraud,
        }
    };
    let textured = fx.textures && m.texture.is_some() && !reflect;
    let lit = !matches!(lighting, LightingKind::Unlit | LightingKind::Reflect);
    if (lit || reflect) && o.mesh.normals().is_none() && lighting != LightingKind::Flat {
        return Err(SceneError::MissingNormals(i));
    }
    if m.vertex_colors && !o.mesh.has_colors() {
        return Err(SceneError::MissingColors(i));
    }
    if textured && !o.mesh.has_uvs() {
        return Err(SceneError::MissingUvs(i));
    }
    let shadowed = shadow_light.filter(|_| o.receives_shadow && lit);
    let opacity = match m.opacity {
        Opacity::Blend if !fx.transparency => Opacity::Cutout,
        op => op,
    };
    // Screen-linear colour (the classic Gouraud look) only where the perspective knob says
    // affine; otherwise interpolated colours are perspective-corrected like every other lane.
    let linear = scene.settings.perspective == PerspectiveChoice::Affine;
    let mut lanes = Lanes::default();
    match lighting {
        LightingKind::Unlit if m.vertex_colors && !textured => lanes.color = 3,
        LightingKind::Unlit => {}
        LightingKind::Flat | LightingKind::Gouraud => {
            let plain = !textured && shadowed.is_none() && opacity == Opacity::Opaque;
            // A flat face's colour is constant: no interpolation to correct.
            if plain && (linear || lighting == LightingKind::Flat) {
                lanes.color = 3;
            } else {
                lanes.light = 6;
            }
        }
        LightingKind::Phong | LightingKind::Reflect => lanes.normal_position = 6,
    }
    if textured {
        lanes.uv = 2;
    }
    if shadowed.is_some() {
        lanes.light_space = 3;
        if matches!(lighting, LightingKind::Flat | LightingKind::Gouraud) {
            lanes.n_dot_l = 1;
        }
    }
    // Perspective correction needs `w` for every interpolated attribute; the colour fast
    // path (screen-linear, or a flat face's constant) needs none.
    let corrected_color = lanes.color == 3 && !linear && lighting == LightingKind::Unlit;
    if lanes.light + lanes.normal_position + lanes.uv + lanes.light_space > 0 || corrected_color {
        lanes.w = 1;
    }
    Ok(DrawPlan {
        object: i,
        lighting,
        textured,
        shadow_light: shadowed,
        opacity,
        lanes,
    })
}

impl fmt::Display for Plan<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "passes:")?;
        for p in &self.passes {
            match p {
                Pass::Shadow {
                    light,
                    size,
                    casters,
                } => writeln!(
                    f,
                    "  shadow      light {light}: {size}x{size} 16-bit map, {casters} casters"
                )?,
                Pass::Environment { object, size } => writeln!(
                    f,
                    "  environment object {object}: 6 faces of {size}x{size} Rgb565"
                )?,
                Pass::Opaque {
                    draws,
                    sorted_triangles,
                } => writeln!(
                    f,
                    "  opaque      {draws} draws, {sorted_triangles} triangles sorted"
                )?,
                Pass::Transparent {
                    draws,
                    sorted_triangles,
                } => writeln!(
                    f,
                    "  transparent {draws} draws, {sorted_triangles} triangles sorted back to front"
                )?,
            }
        }
        writeln!(f, "draws:")?;
        for d in &self.draws {
            write!(
                f,
                "  object {}: {:?}, {} varyings (stepped as {}: ",
                d.object,
                d.lighting,
                d.lanes.total(),
                d.lanes.stepped()
            )?;
            let l = &d.lanes;
            let mut first = true;
            for (n, what) in [
                (l.color, "colour"),
                (l.light, "light"),
                (l.normal_position, "normal+position"),
                (l.uv, "uv"),
                (l.light_space, "light-space"),
                (l.n_dot_l, "n·l"),
                (l.w, "w"),
            ] {
                if n > 0 {
                    write!(f, "{}{what} {n}", if first { "" } else { ", " })?;
                    first = false;
                }
            }
            writeln!(
                f,
                "){}{}{}",
                if d.textured { ", textured" } else { "" },
                if d.shadow_light.is_some() {
                    ", shadowed"
                } else {
                    ""
                },
                match d.opacity {
                    Opacity::Opaque => "",
                    Opacity::Cutout => ", alpha test",
                    Opacity::Blend => ", blended",
                }
            )?;
        }
        let m = &self.memory;
        writeln!(f, "memory:")?;
        writeln!(f, "  colour tile   {:>8} bytes", m.color_tile)?;
        writeln!(f, "  depth tile    {:>8} bytes", m.depth_tile)?;
        writeln!(f, "  shadow maps   {:>8} bytes", m.shadow_maps)?;
        writeln!(f, "  environment   {:>8} bytes", m.environment)?;
        writeln!(f, "  sort entries  {:>8} bytes", m.sort)?;
        writeln!(f, "  total         {:>8} bytes", m.total())?;
        write!(f, "renderer features: {}", self.features())
    }
}

/// The feature of a texture's format.
pub(crate) fn texture_feature(t: &super::SceneTexture<'_>) -> Features {
    use super::SceneTexture as T;
    match t {
        T::Rgb565(_) => Features::TEXTURE_RGB565,
        T::Rgb888(_) => Features::TEXTURE_RGB888,
        T::Gray8(_) => Features::TEXTURE_GRAY8,
        T::Rgba8888(_) => Features::TEXTURE_RGBA8888,
        T::Argb4444(_) => Features::TEXTURE_ARGB4444,
        T::Palette8(_) => Features::TEXTURE_PALETTE8,
    }
}

/// The feature of the general shader's perspective setting.
pub(crate) fn perspective_feature(
    p: PerspectiveChoice,
    precision: super::AttributePrecision,
) -> Features {
    match (p, precision) {
        (PerspectiveChoice::Affine, _) => Features::AFFINE,
        (PerspectiveChoice::Every16, _) => Features::EVERY16,
        (PerspectiveChoice::Every8, _) => Features::EVERY8,
        (PerspectiveChoice::Exact, super::AttributePrecision::Q21) => Features::EXACT,
        (PerspectiveChoice::Adaptive, _) => Features::EXACT,
        (PerspectiveChoice::Exact, super::AttributePrecision::Q16) => Features::EXACT_Q16,
    }
}

#[cfg(test)]
mod tests {
    use super::Memory;

    /// The plain sum of a memory value saturates instead of overflowing.
    #[test]
    fn memory_total_saturates() {
        let m = Memory {
            color_tile: usize::MAX,
            depth_tile: 1,
            ..Memory::default()
        };
        assert_eq!(m.total(), usize::MAX);
    }
}
