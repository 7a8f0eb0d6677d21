//! From loaded data to `fixel::scene` values: the settings (scene file, then command-line
//! overrides), the borrowed texture and cube-map views, and each frame's objects.

use crate::error::{CliError, Exit, Source};
use crate::load::{CubeFaces, Loaded};
use crate::schema::{
    Axis, ColorFormat, CullName, DepthName, FilterName, LightKind, OpacityName, PerspectiveName,
    ReflectionName, ShadingName, ShadowFilterName, SpinRate, Vec3, WrapName,
};
use embedded_graphics_core::pixelcolor::Rgb888;
use fixel::host::assets::{Texels, TextureData};
use fixel::math::{Mat4F, MatrixError};
use fixel::mesh::Mesh;
use fixel::pipeline::CullMode;
use fixel::pipeline::SubPixelBits;
use fixel::scene::{
    Camera, DepthMode, Effects, FilterMode, Object, Opacity, PerspectiveChoice, Reflection, Scene,
    SceneError, SceneLight, SceneMaterial, SceneTexture, Settings, Shading, ShadowFilterMode,
    TextureBinding, WrapMode,
};
use fixel::shade::cubemap::CubeMap;
use fixel::shade::texture::{format, Texture};
use std::ops::Range;

/// Settings given on the command line (each overrides the scene file).
#[derive(Debug, Default, Clone, clap::Args)]
pub struct Overrides {
    /// Output size, WIDTHxHEIGHT (e.g. 320x240). The scene file's tile is clamped to it.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<[u32; 2]>,
    /// Tile size, WIDTHxHEIGHT (e.g. 320x16 for bands; default: the whole screen). A tile
    /// larger than the screen is clamped to it, with a note on stderr.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub tile: Option<[u32; 2]>,
    /// Colour format of the tile buffer and the output: rgb565 or rgb888.
    #[arg(long, value_name = "FORMAT", value_parser = names::<ColorFormat>(ColorFormat::ALL))]
    pub format: Option<ColorFormat>,
    /// Sub-pixel precision in bits (0..=8).
    #[arg(long, value_name = "BITS", value_parser = clap::value_parser!(u8).range(0..=8))]
    pub subpixel: Option<u8>,
    /// Depth buffer: z16, z32 or painter (no buffer, triangles sorted).
    #[arg(long, value_name = "MODE", value_parser = names::<DepthName>(DepthName::ALL))]
    pub depth: Option<DepthName>,
    /// Perspective correction: affine, every16, every8, exact or adaptive.
    #[arg(long, value_name = "MODE", value_parser = names::<PerspectiveName>(PerspectiveName::ALL))]
    pub perspective: Option<PerspectiveName>,
    /// Texture filter: nearest or bilinear (a warning when nothing is textured).
    #[arg(long, value_name = "MODE", value_parser = names::<FilterName>(FilterName::ALL))]
    pub filter: Option<FilterName>,
    /// Shadow-map side in texels (a warning when the scene renders no shadow map).
    #[arg(long, value_name = "TEXELS")]
    pub shadow_map: Option<u32>,
    /// Shadow filter: none, pcf2x2 or pcf3x3 (a warning when the scene renders no shadow
    /// map).
    #[arg(long, value_name = "MODE", value_parser = names::<ShadowFilterName>(ShadowFilterName::ALL))]
    pub shadow_filter: Option<ShadowFilterName>,
    /// Environment-map face side in texels (dynamic reflections; a warning when the scene
    /// renders no environment map).
    #[arg(long, value_name = "TEXELS")]
    pub environment: Option<u32>,
    /// Switch shadows off.
    #[arg(long)]
    pub no_shadows: bool,
    /// Switch reflections off.
    #[arg(long)]
    pub no_reflections: bool,
    /// Switch alpha blending off (cut-outs still cut).
    #[arg(long)]
    pub no_transparency: bool,
    /// Switch textures off.
    #[arg(long)]
    pub no_textures: bool,
    /// Shade Phong materials Gouraud.
    #[arg(long)]
    pub no_phong: bool,
    /// Camera position X,Y,Z (overrides `[camera] eye`).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub eye: Option<[f64; 3]>,
    /// Point the camera looks at, X,Y,Z (overrides `[camera] target`).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub target: Option<[f64; 3]>,
}

/// Parses `X,Y,Z`: three finite numbers within ±16384, as the scene file's points.
pub fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts[..] else {
        return Err(format!("{s:?} is not X,Y,Z (three numbers, e.g. 0,1.5,4)"));
    };
    let n = |v: &str| match v.trim().parse::<f64>() {
        Ok(f) if f.is_finite() && f.abs() <= 16384.0 => Ok(f),
        _ => Err(format!(
            "{v:?} in {s:?} is not a finite number within ±16384"
        )),
    };
    Ok([n(x)?, n(y)?, n(z)?])
}

/// Where the camera is and what it looks at (the scene file's `[camera]`, `--eye`,
/// `--target`, and per frame `--orbit`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Eye position.
    pub eye: [f32; 3],
    /// Look-at point.
    pub target: [f32; 3],
}

impl Pose {
    /// The pose with the eye turned by `degrees` about the vertical line (world `+y`)
    /// through the target, right-handed (from `+z` towards `+x`); the distance to the target
    /// and the eye's height stay. `0` degrees is this pose, bit for bit.
    pub fn orbit(self, degrees: f64) -> Pose {
        if degrees == 0.0 {
            return self;
        }
        let (sin, cos) = degrees.to_radians().sin_cos();
        let t = self.target.map(f64::from);
        let dx = f64::from(self.eye[0]) - t[0];
        let dz = f64::from(self.eye[2]) - t[2];
        Pose {
            eye: [
                (t[0] + dx * cos + dz * sin) as f32,
                self.eye[1],
                (t[2] - dx * sin + dz * cos) as f32,
            ],
            target: self.target,
        }
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT (e.g. 320x240)"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("{v:?} in {s:?} is not a whole number"))
    };
    Ok([n(w)?, n(h)?])
}

fn names<T: Copy + Send + Sync + 'static>(
    all: &'static [(&'static str, T)],
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        all.iter()
            .find(|(n, _)| *n == s)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let list: Vec<&str> = all.iter().map(|(n, _)| *n).collect();
                format!("{s:?} is not one of {}", list.join(", "))
            })
    }
}

/// Where a setting's value came from, to name it in a refusal.
#[derive(Debug, Clone)]
pub enum Origin {
    /// Not set: the default.
    Default,
    /// The scene file, at this span.
    File(&'static str, Range<usize>),
    /// A command-line flag.
    Flag(&'static str),
}

/// The settings of a run, and where the checked sizes came from.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The library's settings.
    pub settings: Settings,
    /// Colour format.
    pub format: ColorFormat,
    /// Where width, height, tile, shadow-map and environment sizes came from.
    pub width: Origin,
    /// See `width`.
    pub height: Origin,
    /// See `width`.
    pub tile: Origin,
    /// See `width`.
    pub shadow_map: Origin,
    /// See `width`.
    pub environment: Origin,
    /// Frames of the animation (`[render] frames`).
    pub frames: u32,
    /// The camera's pose.
    pub pose: Pose,
    /// Whether `--eye` or `--target` moved the camera (named in a refusal).
    pub pose_from_flags: bool,
    /// Notes for stderr: what was adjusted (an explicit `--tile` larger than the screen).
    pub notes: Vec<String>,
}

/// The scene file's `[render]` and `[effects]`, then `o` on top.
pub fn resolve(loaded: &Loaded, o: &Overrides) -> Resolved {
    let r = &loaded.file.render;
    let pick = |flag: Option<u32>,
                flag_name: &'static str,
                file: &Option<toml::Spanned<u32>>,
                key: &'static str,
                default: u32| match (flag, file) {
        (Some(v), _) => (v, Origin::Flag(flag_name)),
        (None, Some(s)) => (*s.get_ref(), Origin::File(key, s.span())),
        (None, None) => (default, Origin::Default),
    };
    let (width, width_origin) = pick(
        o.size.map(|s| s[0]),
        "--size",
        &r.width,
        "render.width",
        320,
    );
    let (height, height_origin) = pick(
        o.size.map(|s| s[1]),
        "--size",
        &r.height,
        "render.height",
        240,
    );
    let (mut tile, tile_origin) = match (o.tile, &r.tile) {
        (Some(t), _) => (t, Origin::Flag("--tile")),
        (None, Some(t)) => (*t.get_ref(), Origin::File("render.tile", t.span())),
        (None, None) => ([width, height], Origin::Default),
    };
    // A tile larger than the screen is clamped to it when `--size` resized the screen (the
    // file's tile is meant for the file's size) or `--tile` asked for it (with a note); the
    // scene file contradicting itself is refused (`refusal`).
    let clamped = [tile[0].min(width.max(1)), tile[1].min(height.max(1))];
    let mut notes = Vec::new();
    if clamped != tile {
        match tile_origin {
            Origin::Flag(_) => {
                notes.push(format!(
                    "note: --tile {}x{} is larger than the {width}x{height} screen; \
                     rendering in {}x{} tiles",
                    tile[0], tile[1], clamped[0], clamped[1]
                ));
                tile = clamped;
            }
            Origin::File(..) if o.size.is_some() => tile = clamped,
            _ => {}
        }
    }
    let (shadow_map, shadow_origin) = pick(
        o.shadow_map,
        "--shadow-map",
        &r.shadow_map,
        "render.shadow_map",
        256,
    );
    let (environment, env_origin) = pick(
        o.environment,
        "--environment",
        &r.environment,
        "render.environment",
        64,
    );
    let e = &loaded.file.effects;
    let c = &loaded.file.camera;
    let mut s = Settings::new(width, height);
    s.tile_width = tile[0];
    s.tile_height = tile[1];
    let subpixel = o.subpixel.or(r.subpixel.map(|b| b.0));
    s.subpixel = subpixel
        .and_then(SubPixelBits::new)
        .unwrap_or(SubPixelBits::DEFAULT);
    s.depth = match o.depth.or(r.depth).unwrap_or_default() {
        DepthName::Z16 => DepthMode::Z16,
        DepthName::Z32 => DepthMode::Z32,
        DepthName::Painter => DepthMode::Painter,
    };
    s.perspective = match o.perspective.or(r.perspective).unwrap_or_default() {
        PerspectiveName::Affine => PerspectiveChoice::Affine,
        PerspectiveName::Every16 => PerspectiveChoice::Every16,
        PerspectiveName::Every8 => PerspectiveChoice::Every8,
        PerspectiveName::Exact => PerspectiveChoice::Exact,
        PerspectiveName::Adaptive => PerspectiveChoice::Adaptive,
    };
    s.filter = match o.filter.or(r.filter).unwrap_or_default() {
        FilterName::Nearest => FilterMode::Nearest,
        FilterName::Bilinear => FilterMode::Bilinear,
    };
    s.shadow_map_size = shadow_map;
    s.shadow_filter = match o.shadow_filter.or(r.shadow_filter).unwrap_or_default() {
        ShadowFilterName::None => ShadowFilterMode::None,
        ShadowFilterName::Pcf2x2 => ShadowFilterMode::Pcf2x2,
        ShadowFilterName::Pcf3x3 => ShadowFilterMode::Pcf3x3,
    };
    s.environment_size = environment;
    s.effects = Effects::NONE
        .with_shadows(e.shadows && !o.no_shadows)
        .with_reflections(e.reflections && !o.no_reflections)
        .with_transparency(e.transparency && !o.no_transparency)
        .with_textures(e.textures && !o.no_textures)
        .with_phong(e.phong && !o.no_phong);
    Resolved {
        settings: s,
        format: o.format.or(r.format).unwrap_or_default(),
        width: width_origin,
        height: height_origin,
        tile: tile_origin,
        shadow_map: shadow_origin,
        environment: env_origin,
        frames: r.frames.map_or(1, |f| f.0),
        pose: Pose {
            eye: o.eye.map_or(c.eye, Vec3).f32(),
            target: o.target.map_or(c.target, Vec3).f32(),
        },
        pose_from_flags: o.eye.is_some() || o.target.is_some(),
        notes,
    }
}

/// What a [`SceneError`] means for this scene file and these settings, naming the setting
/// (with its origin) or the object, and the limit.
pub fn refusal(loaded: &Loaded, r: &Resolved, e: SceneError) -> CliError {
    let src = &loaded.source;
    let s = &r.settings;
    let origin = |o: &Origin, value: String, problem: String| -> String {
        match o {
            Origin::Flag(flag) => format!("{flag} {value}: {problem}"),
            Origin::File(key, span) => src.error_at(span, key, &format!("{value}: {problem}")),
            Origin::Default => format!("{}: the default {value}: {problem}", src.path.display()),
        }
    };
    let message = match e {
        SceneError::BadSize { what, value, max } => {
            let o = match what {
                "width" => &r.width,
                "height" => &r.height,
                "tile width" | "tile height" => &r.tile,
                "shadow map size" => &r.shadow_map,
                "environment size" => &r.environment,
                _ => &Origin::Default,
            };
            let limit = match what {
                "tile width" if value > max => format!("at most the screen width {max}"),
                "tile height" if value > max => format!("at most the screen height {max}"),
                _ => format!("1..={max}"),
            };
            let value_text = match what {
                "tile width" | "tile height" => format!("{}x{}", s.tile_width, s.tile_height),
                _ => value.to_string(),
            };
            origin(
                o,
                value_text,
                format!("the {what} is {value}; it must be {limit}"),
            )
        }
        SceneError::TooManyLights { count, limit } => at_list(
            src,
            &loaded
                .file
                .lights
                .get_ref()
                .get(limit)
                .map_or(0..0, |l| l.span()),
            &format!("lights[{limit}]"),
            format!("{count} lights; a scene has at most {limit}"),
        ),
        SceneError::TooManyObjects { count, limit } => at_list(
            src,
            &loaded
                .file
                .objects
                .get_ref()
                .get(limit)
                .map_or(0..0, |o| o.span()),
            &format!("objects[{limit}]"),
            format!("{count} objects; a scene has at most {limit}"),
        ),
        SceneError::MissingNormals(i) => object_problem(
            loaded,
            i,
            "its shading needs vertex normals and the mesh has none (an OBJ without `vn`); \
             use shading = \"flat\" or \"unlit\", or add normals",
        ),
        SceneError::MissingUvs(i) => object_problem(
            loaded,
            i,
            "it is textured and the mesh has no texture coordinates (spheres and tori need \
             `seam = true` for them; an OBJ needs `vt`)",
        ),
        SceneError::MissingColors(i) => object_problem(
            loaded,
            i,
            "vertex_colors = true needs normals to make the colours from",
        ),
        SceneError::Camera(m) => format!(
            "{}: camera{}: {}",
            src.path.display(),
            if r.pose_from_flags {
                " (moved by --eye/--target)"
            } else {
                ""
            },
            matrix_problem(m, "the camera")
        ),
        SceneError::Light(l) => format!("{}: lights: {l}", src.path.display()),
        SceneError::Shadow(e) => format!(
            "{}: the shadow map cannot cover this scene: {e:?} (scene too large for the \
             light's Q16.16 matrix, or the shadow map size is out of range)",
            src.path.display()
        ),
        SceneError::Float(f) => format!(
            "{}: a value is not a usable number ({f})",
            src.path.display()
        ),
        SceneError::LaneRange {
            object,
            what,
            reach,
            limit,
        } => object_problem(
            loaded,
            object,
            &format!(
                "its {what}s reach {reach} units and its shader holds at most {limit} \
                 (move or scale it toward the origin, or smaller texture coordinates)"
            ),
        ),
        SceneError::MemoryOverflow { what } => format!(
            "{}: the {what} needs more bytes than this machine can address",
            src.path.display()
        ),
        other => format!("{}: {other}", src.path.display()),
    };
    CliError::new(Exit::Settings, message)
}

fn at_list(src: &Source, span: &Range<usize>, key: &str, message: String) -> String {
    if span.is_empty() {
        format!("{}: {key}: {message}", src.path.display())
    } else {
        src.error_at(span, key, &message)
    }
}

fn object_problem(loaded: &Loaded, i: usize, problem: &str) -> String {
    let label = loaded
        .objects
        .get(i)
        .map_or("an object", |o| o.label.as_str());
    match loaded.file.objects.get_ref().get(i) {
        Some(o) => loaded.source.error_at(
            &o.get_ref().mesh.span(),
            &format!("objects[{i}]"),
            &format!("{label}: {problem}"),
        ),
        None => format!("{}: {label}: {problem}", loaded.source.path.display()),
    }
}

/// A readable reason for a matrix error.
pub fn matrix_problem(e: MatrixError, what: &str) -> String {
    match e {
        MatrixError::Degenerate => format!(
            "{what} is degenerate (eye equal to target, up parallel to the view direction, \
             near not below far, or a zero field of view)"
        ),
        MatrixError::Float(f) => format!("{what} has a value out of range ({f})"),
        e => format!("{what}: {e}"),
    }
}

/// The borrowed forms of each object's assets (built once, shared by every frame).
pub struct Views<'a> {
    /// Meshes.
    pub meshes: Vec<Mesh<'a>>,
    /// Textures.
    pub textures: Vec<Option<SceneTexture<'a>>>,
    /// Cube maps.
    pub cubes: Vec<Option<CubeMap<'a, format::Rgb565>>>,
}

/// Builds the views over `loaded`.
pub fn views(loaded: &Loaded) -> Result<Views<'_>, CliError> {
    let mut v = Views {
        meshes: Vec::new(),
        textures: Vec::new(),
        cubes: Vec::new(),
    };
    for o in &loaded.objects {
        v.meshes.push(o.mesh.mesh().map_err(|e| {
            CliError::new(
                Exit::Asset,
                format!("{}: the mesh was rejected: {e}", o.label),
            )
        })?);
        v.textures.push(match &o.texture {
            Some(t) => Some(texture(t).map_err(|e| {
                CliError::new(
                    Exit::Asset,
                    format!("{}: the texture was rejected: {e}", o.label),
                )
            })?),
            None => None,
        });
        v.cubes.push(match &o.cube {
            Some(CubeFaces::Sky(faces)) => Some(
                CubeMap::rgb565(faces, fixel::scenes::sky::SKY_SIZE)
                    .map_err(|e| CliError::new(Exit::Render, format!("sky: {e}")))?,
            ),
            Some(CubeFaces::Files(side, faces)) => {
                let face = |k: usize| Texture::rgb565(*side, *side, &faces[k]);
                let all = [face(0), face(1), face(2), face(3), face(4), face(5)];
                let mut textures = Vec::with_capacity(6);
                for t in all {
                    textures.push(t.map_err(|e| {
                        CliError::new(Exit::Asset, format!("{}: cube face: {e}", o.label))
                    })?);
                }
                let arr: [Texture<'_, format::Rgb565>; 6] = [
                    textures[0],
                    textures[1],
                    textures[2],
                    textures[3],
                    textures[4],
                    textures[5],
                ];
                Some(CubeMap::new(arr).map_err(|e| {
                    CliError::new(Exit::Asset, format!("{}: cube map: {e}", o.label))
                })?)
            }
            None => None,
        });
    }
    Ok(v)
}

fn texture(t: &TextureData) -> Result<SceneTexture<'_>, fixel::shade::texture::TextureError> {
    let (w, h) = (t.width(), t.height());
    Ok(match t.texels() {
        Texels::Rgb565(d) => SceneTexture::Rgb565(Texture::rgb565(w, h, d)?),
        Texels::Rgb888(d) => SceneTexture::Rgb888(Texture::rgb888(w, h, d)?),
        Texels::Gray8(d) => SceneTexture::Gray8(Texture::gray8(w, h, d)?),
        Texels::Rgba8888(d) => SceneTexture::Rgba8888(Texture::rgba8888(w, h, d)?),
        Texels::Argb4444(d) => SceneTexture::Argb4444(Texture::argb4444(w, h, d)?),
        Texels::Palette8 { indices, palette } => {
            SceneTexture::Palette8(Texture::palette8(w, h, indices, palette)?)
        }
    })
}

fn wrap(w: WrapName) -> WrapMode {
    match w {
        WrapName::Repeat => WrapMode::Repeat,
        WrapName::Clamp => WrapMode::Clamp,
        WrapName::Mirror => WrapMode::Mirror,
    }
}

/// The model matrix of object `i` at `frame`: translation · spin · rotation (z·y·x) · scale,
/// identity factors left out (so a lone spin is exactly `rotation_y(angle)`, as in S1).
fn model(loaded: &Loaded, i: usize, frame: u32) -> Result<Mat4F, CliError> {
    let o = loaded.file.objects.get_ref()[i].get_ref();
    let fail = |e: MatrixError| {
        CliError::new(
            Exit::Scene,
            loaded.source.error_at(
                &o.mesh.span(),
                &format!("objects[{i}].transform"),
                &matrix_problem(e, "the transform"),
            ),
        )
    };
    let deg = core::f32::consts::PI / 180.0;
    let mut factors: Vec<Mat4F> = Vec::new();
    if let Some(t) = o.transform.translate {
        factors.push(Mat4F::translation(t.f32()).map_err(fail)?);
    }
    if let Some(spin) = &o.spin {
        let angle = match spin.rate {
            SpinRate::Period(n) => (frame % n) as f32 * (2.0 * core::f32::consts::PI / n as f32),
            SpinRate::DegreesPerFrame(d) => (frame as f64 * d).rem_euclid(360.0) as f32 * deg,
        };
        factors.push(rotation(spin.axis, angle).map_err(fail)?);
    }
    if let Some(r) = o.transform.rotate {
        let r = r.f32();
        for (axis, a) in [(Axis::Z, r[2]), (Axis::Y, r[1]), (Axis::X, r[0])] {
            if a != 0.0 {
                factors.push(rotation(axis, (a % 360.0) * deg).map_err(fail)?);
            }
        }
    }
    if let Some(s) = o.transform.scale {
        let s = s.0 as f32;
        factors.push(Mat4F::scale([s, s, s]).map_err(fail)?);
    }
    let mut m = match factors.first() {
        Some(f) => *f,
        None => return Ok(Mat4F::IDENTITY),
    };
    for f in &factors[1..] {
        m = m.mul(f);
    }
    Ok(m)
}

fn rotation(axis: Axis, angle: f32) -> Result<Mat4F, MatrixError> {
    match axis {
        Axis::X => Mat4F::rotation_x(angle),
        Axis::Y => Mat4F::rotation_y(angle),
        Axis::Z => Mat4F::rotation_z(angle),
    }
}

/// The objects at `frame`.
pub fn objects<'a>(
    loaded: &'a Loaded,
    views: &'a Views<'a>,
    frame: u32,
) -> Result<Vec<Object<'a>>, CliError> {
    let mut out = Vec::with_capacity(views.meshes.len());
    for (i, o) in loaded.file.objects.get_ref().iter().enumerate() {
        let o = o.get_ref();
        let m = &o.material;
        let texture = match (&views.textures[i], &m.texture) {
            (Some(t), Some(table)) => Some(TextureBinding::new(*t).with_wrap(
                wrap(table.wrap_u.unwrap_or(table.wrap)),
                wrap(table.wrap_v.unwrap_or(table.wrap)),
            )),
            _ => None,
        };
        let reflection = match (m.reflection, &views.cubes[i]) {
            (ReflectionName::Dynamic, _) => Reflection::Dynamic,
            (ReflectionName::Sky | ReflectionName::Cube, Some(c)) => Reflection::Static(c),
            _ => Reflection::None,
        };
        let [r, g, b] = m.color.0;
        let shading = match m.shading {
            ShadingName::Unlit => Shading::Unlit,
            ShadingName::Flat => Shading::Flat,
            ShadingName::Gouraud => Shading::Gouraud,
            ShadingName::Phong => Shading::Phong,
        };
        let mut material = SceneMaterial::new(shading, Rgb888::new(r, g, b))
            .with_alpha(m.alpha)
            .with_specular(m.specular, m.shininess.0)
            .with_opacity(match m.opacity {
                OpacityName::Opaque => Opacity::Opaque,
                OpacityName::Cutout => Opacity::Cutout,
                OpacityName::Blend => Opacity::Blend,
            })
            .with_reflection(reflection)
            .with_vertex_colors(m.vertex_colors);
        material.texture = texture;
        let cull = match o.cull {
            CullName::Back => CullMode::Back,
            CullName::Front => CullMode::Front,
            CullName::None => CullMode::None,
        };
        out.push(
            Object::new(views.meshes[i], model(loaded, i, frame)?, material)
                .with_cull(cull)
                .with_shadows(o.casts_shadow, o.receives_shadow),
        );
    }
    Ok(out)
}

/// Checks that every object's matrices at `frame` fit the fixed-point formats (the renderer
/// would refuse the frame otherwise), naming the object.
pub fn check_transforms(loaded: &Loaded, scene: &Scene<'_>, frame: u32) -> Result<(), CliError> {
    let vp = crate::debug::view_projection(scene)
        .map_err(|e| CliError::new(Exit::Settings, matrix_problem(e, "the camera")))?;
    for (i, o) in scene.objects.iter().enumerate() {
        if let Err(e) = fixel::shade::light::Transforms::new(&o.model, &vp) {
            // When even an object of scale 1 at the origin does not fit, the camera is at
            // fault (a field of view too small for the aspect ratio, near and far too close,
            // the eye too far away), not this object.
            if let Err(e) = fixel::shade::light::Transforms::new(&Mat4F::IDENTITY, &vp) {
                return Err(CliError::new(
                    Exit::Scene,
                    format!(
                        "{}: camera: at frame {frame}, {}: the camera's matrix (projection · \
                         view) does not fit Q16.16 even for an object of scale 1 at the \
                         origin (field of view too small for the aspect ratio, near and far \
                         too close, or the eye too far from the scene)",
                        loaded.source.path.display(),
                        matrix_problem(e, "the camera")
                    ),
                ));
            }
            let table = loaded.file.objects.get_ref()[i].get_ref();
            return Err(CliError::new(
                Exit::Scene,
                loaded.source.error_at(
                    &table.mesh.span(),
                    &format!("objects[{i}].transform"),
                    &format!(
                        "at frame {frame}, {}: its matrix times the camera's does not fit \
                         Q16.16 (scale or translation too large)",
                        matrix_problem(e, "the model matrix")
                    ),
                ),
            ));
        }
    }
    Ok(())
}

/// The lights.
pub fn lights(loaded: &Loaded) -> Vec<SceneLight> {
    loaded
        .file
        .lights
        .get_ref()
        .iter()
        .map(|l| {
            let l = l.get_ref();
            let [r, g, b] = l.color.0;
            let color = Rgb888::new(r, g, b);
            match l.kind {
                LightKind::Directional(direction) => SceneLight::directional(direction, color),
                LightKind::Point(position) => SceneLight::point(position, color),
            }
            .with_shadow(l.shadows)
        })
        .collect()
}

/// The scene over `objects` and `lights`, the camera at `pose`.
pub fn scene<'a>(
    loaded: &Loaded,
    objects: &'a [Object<'a>],
    lights: &'a [SceneLight],
    settings: Settings,
    pose: Pose,
) -> Scene<'a> {
    let c = &loaded.file.camera;
    let r = &loaded.file.render;
    let [cr, cg, cb] = r.clear.unwrap_or_default().0;
    let camera = Camera::new(
        pose.eye,
        pose.target,
        c.fov.0,
        c.near.0 as f32,
        c.far.0 as f32,
    )
    .with_up(c.up.f32());
    Scene::new(objects, lights, camera, settings)
        .with_ambient(r.ambient.map_or(0.0, |a| a.0 as f32))
        .with_clear(Rgb888::new(cr, cg, cb))
}
