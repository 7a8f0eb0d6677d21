//! The render plan: passes, per-draw varyings and buffer sizes, derived from a scene.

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
        (self.color
            + self.light
            + self.normal_position
            + self.uv
            + self.light_space
            + self.n_dot_l
            + self.w) as usize
    }
}

/// What one object's draw does in the colour passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// Bytes of every buffer a frame needs; all caller-provided ([`super::SceneBuffers`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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
    /// Sum of all buffers.
    pub const fn total(&self) -> usize {
        self.color_tile + self.depth_tile + self.shadow_maps + self.environment + self.sort
    }
}

/// What a scene will run and what it needs ([module docs](super)).
///
/// ```
/// use fixel::scene::{Pass, Plan};
/// let scene = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).unwrap();
/// let plan = Plan::new(&scene.scene(), 2).unwrap();
/// assert!(matches!(plan.passes[0], Pass::Shadow { size: 256, .. }));
/// assert_eq!(plan.memory.shadow_maps, 256 * 256 * 2);
/// println!("{plan}");
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// The passes, in order.
    pub passes: heapless::Vec<Pass, MAX_PASSES>,
    /// The colour-pass draws, in scene order.
    pub draws: heapless::Vec<DrawPlan, MAX_OBJECTS>,
    /// Buffer sizes.
    pub memory: Memory,
    /// Shadow-map texels (`u16`) [`super::SceneBuffers::shadow`] must hold.
    pub shadow_texels: usize,
    /// Environment texels (`Rgb565`) [`super::SceneBuffers::environment`] must hold.
    pub environment_texels: usize,
    /// Texels of the colour and depth bands environment faces are rendered in
    /// ([`super::SceneBuffers::environment_band`], [`super::SceneBuffers::environment_depth`]):
    /// `size x min(size, 16)`.
    pub environment_band_texels: usize,
    /// Sort entries [`super::SceneBuffers::sort`] must hold.
    pub sort_entries: usize,
    /// Colour and depth tile pixels.
    pub tile_pixels: usize,
}

fn check_size(what: &'static str, value: u32, max: u32) -> Result<(), SceneError> {
    if value == 0 || value > max {
        return Err(SceneError::BadSize { what, value, max });
    }
    Ok(())
}

impl Plan {
    /// Derives the plan of `scene` for a colour format of `color_bytes` bytes per pixel.
    pub fn new(scene: &Scene<'_>, color_bytes: usize) -> Result<Plan, SceneError> {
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
            passes: heapless::Vec::new(),
            draws: heapless::Vec::new(),
            memory: Memory::default(),
            shadow_texels: 0,
            environment_texels: 0,
            environment_band_texels: 0,
            sort_entries: 0,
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
                    let _ = plan.passes.push(Pass::Shadow {
                        light: i,
                        size: s.shadow_map_size,
                        casters,
                    });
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
                    let _ = plan.passes.push(Pass::Environment {
                        object: i,
                        size: s.environment_size,
                    });
                    let face = (s.environment_size * s.environment_size) as usize;
                    plan.environment_texels += 6 * face;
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
            let d = draw_plan(scene, i, shadow_light)?;
            let n = o.mesh.triangle_count();
            if d.opacity == Opacity::Blend {
                transparent += 1;
                transparent_tris += n;
                transparent_max = transparent_max.max(n);
            } else {
                opaque += 1;
                opaque_tris += n;
                opaque_max = opaque_max.max(n);
            }
            let _ = plan.draws.push(d);
        }
        let painter = s.depth == DepthMode::Painter;
        let opaque_sorted = if painter { opaque_tris } else { 0 };
        let _ = plan.passes.push(Pass::Opaque {
            draws: opaque,
            sorted_triangles: opaque_sorted,
        });
        if transparent > 0 {
            let _ = plan.passes.push(Pass::Transparent {
                draws: transparent,
                sorted_triangles: transparent_tris,
            });
        }
        plan.sort_entries = if painter { opaque_max } else { 0 }.max(transparent_max);
        let depth_bytes = match s.depth {
            DepthMode::Z16 => 2,
            DepthMode::Z32 => 4,
            DepthMode::Painter => 0,
        };
        plan.memory = Memory {
            color_tile: plan.tile_pixels * color_bytes,
            depth_tile: plan.tile_pixels * depth_bytes,
            shadow_maps: plan.shadow_texels * 2,
            environment: plan.environment_texels * 2 + plan.environment_band_texels * 4,
            sort: plan.sort_entries * SORT_ENTRY_BYTES,
        };
        Ok(plan)
    }

    /// The draw plan of object `object`, if it is drawn.
    pub fn draw(&self, object: usize) -> Option<&DrawPlan> {
        self.draws.iter().find(|d| d.object == object)
    }
}

/// The effective shading of object `i` after the effect switches, and its lanes.
fn draw_plan(
    scene: &Scene<'_>,
    i: usize,
    shadow_light: Option<usize>,
) -> Result<DrawPlan, SceneError> {
    let o = &scene.objects[i];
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

impl fmt::Display for Plan {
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
        write!(f, "  total         {:>8} bytes", m.total())
    }
}
