//! The scene file format: TOML, read with serde into these types (the reference with
//! examples is `examples/scenes/README.md`).
//!
//! Every table denies unknown keys, so a misspelt key is an error that names it. Values
//! are range-checked while they are read (the checking types below), so an out-of-range
//! value is reported with the line and column of that value and its key path.

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use std::fmt;
use std::path::PathBuf;
use toml::Spanned;

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Resolution, tiles, accuracy.
    #[serde(default)]
    pub render: RenderTable,
    /// Effect switches.
    #[serde(default)]
    pub effects: EffectsTable,
    /// The camera.
    pub camera: CameraTable,
    /// Lights (`[[lights]]`).
    #[serde(default = "empty")]
    pub lights: Spanned<Vec<Spanned<LightTable>>>,
    /// Objects (`[[objects]]`).
    #[serde(default = "empty")]
    pub objects: Spanned<Vec<Spanned<ObjectTable>>>,
}

fn empty<T>() -> Spanned<Vec<T>> {
    Spanned::new(0..0, Vec::new())
}

/// `[render]`: every key optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderTable {
    /// Output width.
    pub width: Option<Spanned<u32>>,
    /// Output height.
    pub height: Option<Spanned<u32>>,
    /// Tile `[width, height]` (default: the whole screen).
    pub tile: Option<Spanned<[u32; 2]>>,
    /// Colour format of the tile buffer and the output.
    pub format: Option<ColorFormat>,
    /// Sub-pixel bits.
    pub subpixel: Option<SubPixel>,
    /// Depth buffer.
    pub depth: Option<DepthName>,
    /// Perspective correction.
    pub perspective: Option<PerspectiveName>,
    /// Texture filter.
    pub filter: Option<FilterName>,
    /// Shadow-map side.
    pub shadow_map: Option<Spanned<u32>>,
    /// Shadow filter.
    pub shadow_filter: Option<ShadowFilterName>,
    /// Environment-map face side.
    pub environment: Option<Spanned<u32>>,
    /// Frames of the animation (what `--frames all` renders).
    pub frames: Option<Positive<u32>>,
    /// Background colour.
    pub clear: Option<Color>,
    /// Ambient light, `0..=1`.
    pub ambient: Option<Unit>,
}

/// `[effects]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectsTable {
    /// Shadow maps.
    pub shadows: bool,
    /// Reflections.
    pub reflections: bool,
    /// Alpha blending.
    pub transparency: bool,
    /// Textures.
    pub textures: bool,
    /// Phong shading.
    pub phong: bool,
}

impl Default for EffectsTable {
    fn default() -> Self {
        EffectsTable {
            shadows: true,
            reflections: true,
            transparency: true,
            textures: true,
            phong: true,
        }
    }
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraTable {
    /// Eye position.
    pub eye: Vec3,
    /// Look-at point.
    pub target: Vec3,
    /// Up vector.
    #[serde(default = "up")]
    pub up: Vec3,
    /// Vertical field of view, degrees.
    #[serde(default = "sixty")]
    pub fov: Angle,
    /// Near plane.
    #[serde(default = "near")]
    pub near: PositiveF,
    /// Far plane.
    #[serde(default = "far")]
    pub far: PositiveF,
}

fn up() -> Vec3 {
    Vec3([0.0, 1.0, 0.0])
}
fn sixty() -> Angle {
    Angle(60.0)
}
fn near() -> PositiveF {
    PositiveF(0.1)
}
fn far() -> PositiveF {
    PositiveF(100.0)
}

/// `[[lights]]`: `direction` (directional) or `position` (point), not both.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, try_from = "RawLight")]
pub struct LightTable {
    /// Directional or point.
    pub kind: LightKind,
    /// Colour.
    pub color: Color,
    /// Casts shadows.
    pub shadows: bool,
}

/// Where a light is.
#[derive(Debug, Clone, Copy)]
pub enum LightKind {
    /// Travelling along this direction.
    Directional([f32; 3]),
    /// At this position.
    Point([f32; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    direction: Option<Vec3>,
    position: Option<Vec3>,
    #[serde(default = "white")]
    color: Color,
    #[serde(default)]
    shadows: bool,
}

fn white() -> Color {
    Color([255, 255, 255])
}

impl TryFrom<RawLight> for LightTable {
    type Error = String;
    fn try_from(r: RawLight) -> Result<Self, String> {
        let kind = match (r.direction, r.position) {
            (Some(d), None) => {
                if d.0 == [0.0; 3] {
                    return Err("a light's `direction` must not be zero".into());
                }
                LightKind::Directional(d.f32())
            }
            (None, Some(p)) => LightKind::Point(p.f32()),
            (Some(_), Some(_)) => {
                return Err(
                    "a light has either `direction` (directional) or `position` (point), not both"
                        .into(),
                )
            }
            (None, None) => {
                return Err("a light needs `direction` (directional) or `position` (point)".into())
            }
        };
        if r.shadows && matches!(kind, LightKind::Point(_)) {
            return Err(
                "only directional lights cast shadows (`shadows = true` on a point light)".into(),
            );
        }
        Ok(LightTable {
            kind,
            color: r.color,
            shadows: r.shadows,
        })
    }
}

/// `[[objects]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectTable {
    /// A name for messages and the summary.
    pub name: Option<String>,
    /// The mesh.
    pub mesh: Spanned<MeshTable>,
    /// Static placement.
    #[serde(default)]
    pub transform: TransformTable,
    /// Animation.
    pub spin: Option<SpinTable>,
    /// Material.
    #[serde(default)]
    pub material: MaterialTable,
    /// Which faces are drawn.
    #[serde(default)]
    pub cull: CullName,
    /// Drawn into shadow maps.
    #[serde(default)]
    pub casts_shadow: bool,
    /// Darkened by shadow maps.
    #[serde(default)]
    pub receives_shadow: bool,
}

/// `mesh.KIND = ...`: one of the built-in shapes or an OBJ file.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum MeshTable {
    /// `mesh.obj = "file.obj"` (relative to the scene file).
    Obj(PathBuf),
    /// `mesh.cube = { ... }`.
    Cube(CubeTable),
    /// `mesh.sphere = { ... }`.
    Sphere(SphereTable),
    /// `mesh.torus = { ... }`.
    Torus(TorusTable),
    /// `mesh.plane = { ... }`.
    Plane(PlaneTable),
    /// `mesh.quad = { ... }`.
    Quad(QuadTable),
}

impl MeshTable {
    /// What the mesh is, for naming an object without a `name`: the OBJ file as the scene
    /// file gives it, or the shape (`sphere`).
    pub fn describe(&self) -> String {
        match self {
            MeshTable::Obj(file) => file.display().to_string(),
            MeshTable::Cube(_) => "cube".into(),
            MeshTable::Sphere(_) => "sphere".into(),
            MeshTable::Torus(_) => "torus".into(),
            MeshTable::Plane(_) => "plane".into(),
            MeshTable::Quad(_) => "quad".into(),
        }
    }
}

/// A cube.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeTable {
    /// Edge length.
    #[serde(default = "one")]
    pub size: PositiveF,
    /// Centre (baked into the vertices).
    #[serde(default)]
    pub center: Vec3,
}

/// A UV sphere.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereTable {
    /// Radius.
    #[serde(default = "one")]
    pub radius: PositiveF,
    /// Latitude bands.
    #[serde(default = "thirty_two")]
    pub stacks: u32,
    /// Longitude segments.
    #[serde(default = "thirty_two")]
    pub slices: u32,
    /// Centre (baked into the vertices).
    #[serde(default)]
    pub center: Vec3,
    /// Split seam and poles (texture coordinates).
    #[serde(default)]
    pub seam: bool,
}

/// A torus.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorusTable {
    /// Ring radius.
    #[serde(default = "major")]
    pub major: PositiveF,
    /// Tube radius.
    #[serde(default = "minor")]
    pub minor: PositiveF,
    /// Segments around the ring.
    #[serde(default = "forty_eight")]
    pub ring: u32,
    /// Segments around the tube.
    #[serde(default = "twenty_four")]
    pub tube: u32,
    /// Centre (baked into the vertices).
    #[serde(default)]
    pub center: Vec3,
    /// Split seams (texture coordinates).
    #[serde(default)]
    pub seam: bool,
}

/// A subdivided plane in `xz`, facing `+y`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneTable {
    /// Extent along `x` and `z` (one number: square).
    #[serde(default = "pair_one")]
    pub size: Pair<f64>,
    /// Cells along `x` and `z`.
    #[serde(default = "pair_one_u")]
    pub subdivisions: Pair<u32>,
    /// Texture periods across.
    #[serde(default = "pair_one")]
    pub uv_repeat: Pair<f64>,
    /// Centre (baked into the vertices).
    #[serde(default)]
    pub center: Vec3,
}

/// One rectangle facing a direction.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadTable {
    /// Width and height (one number: square).
    #[serde(default = "pair_one")]
    pub size: Pair<f64>,
    /// Direction the front faces.
    #[serde(default = "plus_z")]
    pub facing: Vec3,
    /// Centre (baked into the vertices).
    #[serde(default)]
    pub center: Vec3,
}

fn one() -> PositiveF {
    PositiveF(1.0)
}
fn thirty_two() -> u32 {
    32
}
fn forty_eight() -> u32 {
    48
}
fn twenty_four() -> u32 {
    24
}
fn major() -> PositiveF {
    PositiveF(0.6)
}
fn minor() -> PositiveF {
    PositiveF(0.25)
}
fn pair_one() -> Pair<f64> {
    Pair([1.0, 1.0])
}
fn pair_one_u() -> Pair<u32> {
    Pair([1, 1])
}
fn plus_z() -> Vec3 {
    Vec3([0.0, 0.0, 1.0])
}

/// `transform = { translate, rotate, scale }`, applied as scale, then rotation (x, then y,
/// then z), then translation.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformTable {
    /// Translation.
    pub translate: Option<Vec3>,
    /// Rotation about x, y, z in degrees.
    pub rotate: Option<Vec3>,
    /// Uniform scale.
    pub scale: Option<Scale>,
}

/// `spin = { axis, period }` or `spin = { axis, degrees_per_frame }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, try_from = "RawSpin")]
pub struct SpinTable {
    /// The world axis through the object's origin.
    pub axis: Axis,
    /// How far it turns.
    pub rate: SpinRate,
}

/// How a spin advances with the frame number.
#[derive(Debug, Clone, Copy)]
pub enum SpinRate {
    /// One whole turn every this many frames (angle `(k mod n)·(2π/n)`, as S1).
    Period(u32),
    /// This many degrees per frame.
    DegreesPerFrame(f64),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpin {
    axis: Axis,
    period: Option<u32>,
    degrees_per_frame: Option<f64>,
}

impl TryFrom<RawSpin> for SpinTable {
    type Error = String;
    fn try_from(r: RawSpin) -> Result<Self, String> {
        let rate = match (r.period, r.degrees_per_frame) {
            (Some(0), None) => return Err("`period` must be at least 1 frame".into()),
            (Some(p), None) => SpinRate::Period(p),
            (None, Some(d)) if d.is_finite() && d.abs() <= 360.0 => SpinRate::DegreesPerFrame(d),
            (None, Some(d)) => {
                return Err(format!(
                    "`degrees_per_frame` is {d}, it must be within ±360"
                ))
            }
            _ => return Err("a spin needs exactly one of `period` and `degrees_per_frame`".into()),
        };
        Ok(SpinTable { axis: r.axis, rate })
    }
}

/// A rotation axis.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// `+x`.
    X,
    /// `+y`.
    Y,
    /// `+z`.
    Z,
}

/// `[objects.material]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialTable {
    /// Lighting model.
    pub shading: ShadingName,
    /// Base colour.
    pub color: Color,
    /// Material alpha.
    pub alpha: u8,
    /// Diffuse texture.
    pub texture: Option<TextureTable>,
    /// Specular strength.
    pub specular: u8,
    /// Blinn-Phong exponent.
    pub shininess: Shininess,
    /// Opacity.
    pub opacity: OpacityName,
    /// Reflection.
    pub reflection: ReflectionName,
    /// The six cube faces for `reflection = "cube"` (+x, -x, +y, -y, +z, -z).
    pub cube_faces: Option<Spanned<Vec<Spanned<PathBuf>>>>,
    /// Vertex colours `normal·0.5 + 0.5` as the base colour (unlit only).
    pub vertex_colors: bool,
}

impl Default for MaterialTable {
    fn default() -> Self {
        MaterialTable {
            shading: ShadingName::Gouraud,
            color: white(),
            alpha: 255,
            texture: None,
            specular: 0,
            shininess: Shininess(16),
            opacity: OpacityName::Opaque,
            reflection: ReflectionName::None,
            cube_faces: None,
            vertex_colors: false,
        }
    }
}

/// `texture = { file, format, wrap }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureTable {
    /// The PNG (relative to the scene file).
    pub file: Spanned<PathBuf>,
    /// Texel format (default: `rgba8888` when the image has transparency, else `rgb565`).
    pub format: Option<TexelFormatName>,
    /// Wrap in both directions.
    #[serde(default)]
    pub wrap: WrapName,
    /// Wrap in `u` (overrides `wrap`).
    pub wrap_u: Option<WrapName>,
    /// Wrap in `v` (overrides `wrap`).
    pub wrap_v: Option<WrapName>,
}

macro_rules! names {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)? } default $d:ident) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
        pub enum $name {
            $($(#[$vm])* #[serde(rename = $s)] $v,)+
        }
        impl $name {
            /// The spelling in scene files and on the command line.
            #[allow(dead_code)]
            pub fn name(self) -> &'static str {
                match self { $($name::$v => $s,)+ }
            }
            /// Every spelling.
            #[allow(dead_code)]
            pub const ALL: &'static [(&'static str, $name)] = &[$(($s, $name::$v)),+];
        }
        const _: () = { let _ = $name::$d; };
    };
}

names!(
    /// Output colour format.
    ColorFormat { #[default] Rgb888 = "rgb888", Rgb565 = "rgb565" } default Rgb888
);
names!(
    /// Depth mode.
    DepthName { #[default] Z16 = "z16", Z32 = "z32", Painter = "painter" } default Z16
);
names!(
    /// Perspective correction.
    PerspectiveName { Affine = "affine", Every16 = "every16", Every8 = "every8", #[default] Exact = "exact", Adaptive = "adaptive" } default Exact
);
names!(
    /// Texture filter.
    FilterName { Nearest = "nearest", #[default] Bilinear = "bilinear" } default Bilinear
);
names!(
    /// Shadow filter.
    ShadowFilterName { None = "none", #[default] Pcf2x2 = "pcf2x2", Pcf3x3 = "pcf3x3" } default Pcf2x2
);
names!(
    /// Cull mode.
    CullName { #[default] Back = "back", Front = "front", None = "none" } default Back
);
names!(
    /// Shading.
    ShadingName { Unlit = "unlit", Flat = "flat", #[default] Gouraud = "gouraud", Phong = "phong" } default Gouraud
);
names!(
    /// Opacity.
    OpacityName { #[default] Opaque = "opaque", Cutout = "cutout", Blend = "blend" } default Opaque
);
names!(
    /// Reflection.
    ReflectionName { #[default] None = "none", Sky = "sky", Cube = "cube", Dynamic = "dynamic" } default None
);
names!(
    /// Texture wrap.
    WrapName { #[default] Repeat = "repeat", Clamp = "clamp", Mirror = "mirror" } default Repeat
);
names!(
    /// Texel format.
    TexelFormatName {
        #[default] Rgb565 = "rgb565", Rgb888 = "rgb888", Gray8 = "gray8",
        Rgba8888 = "rgba8888", Argb4444 = "argb4444", Palette8 = "palette8"
    } default Rgb565
);

// ---- value types that check their range while being read ----

/// Deserializes through `T` and checks with `f`, so a failure carries the value's span.
fn checked<'de, D, T, U>(d: D, f: impl FnOnce(T) -> Result<U, String>) -> Result<U, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    f(T::deserialize(d)?).map_err(de::Error::custom)
}

/// `[x, y, z]` of finite numbers within `±16384` (integers accepted), kept as the `f64` the
/// text denotes: geometry is generated from these in `f64` (as the Rust scenes' `const`
/// generators do), camera and lights take them as `f32`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vec3(pub [f64; 3]);

impl<'de> Deserialize<'de> for Vec3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: [f64; 3]| {
            if v.iter().all(|c| c.is_finite() && c.abs() <= 16384.0) {
                Ok(Vec3(v))
            } else {
                Err(format!(
                    "{v:?}: each component must be a finite number within ±16384"
                ))
            }
        })
    }
}

impl Vec3 {
    /// The components as `f32` (camera, lights, transforms).
    pub fn f32(self) -> [f32; 3] {
        self.0.map(|c| c as f32)
    }
}

/// A number `> 0` (finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositiveF(pub f64);

impl<'de> Deserialize<'de> for PositiveF {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(PositiveF(v))
            } else {
                Err(format!("{v}: must be a number above 0"))
            }
        })
    }
}

/// A uniform scale, `0 < s <= 16384`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale(pub f64);

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: f64| {
            if v.is_finite() && v > 0.0 && v <= 16384.0 {
                Ok(Scale(v))
            } else {
                Err(format!("{v}: a scale must be above 0 and at most 16384"))
            }
        })
    }
}

/// A number `>= 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Positive<T>(pub T);

impl<'de> Deserialize<'de> for Positive<u32> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: u32| {
            if v >= 1 {
                Ok(Positive(v))
            } else {
                Err("must be at least 1".to_string())
            }
        })
    }
}

/// The smallest field of view, in degrees: `1/tan(fov/2)`, the projection's scale, stays
/// below 11,500, well inside the Q16.16 range (±32,768) of the camera's matrix.
pub const MIN_FOV: f64 = 0.01;

/// A field of view in degrees, `MIN_FOV <= fov < 180`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Angle(pub f32);

impl<'de> Deserialize<'de> for Angle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: f64| {
            if v.is_finite() && (MIN_FOV..180.0).contains(&v) {
                Ok(Angle(v as f32))
            } else {
                // `{:e}` for the very small and very large (`1e-40`, not 40 zeros).
                let shown = if v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
                    format!("{v:e}")
                } else {
                    format!("{v}")
                };
                Err(format!(
                    "{shown}: a field of view must be at least {MIN_FOV} and below 180 degrees"
                ))
            }
        })
    }
}

/// A number in `0..=1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit(pub f64);

impl<'de> Deserialize<'de> for Unit {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(Unit(v))
            } else {
                Err(format!("{v}: must be between 0 and 1"))
            }
        })
    }
}

/// A Blinn-Phong exponent, `1..=255`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shininess(pub u32);

impl<'de> Deserialize<'de> for Shininess {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: u32| {
            if (1..=255).contains(&v) {
                Ok(Shininess(v))
            } else {
                Err(format!("{v}: the specular exponent must be 1..=255"))
            }
        })
    }
}

/// Sub-pixel bits, `0..=8`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubPixel(pub u8);

impl<'de> Deserialize<'de> for SubPixel {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        checked(d, |v: u32| {
            if v <= 8 {
                Ok(SubPixel(v as u8))
            } else {
                Err(format!("{v}: sub-pixel bits must be 0..=8"))
            }
        })
    }
}

/// An 8-bit colour `[r, g, b]`, or `"#rrggbb"` (default black).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Color(pub [u8; 3]);

impl<'de> Deserialize<'de> for Color {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Color;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour: [r, g, b] with channels 0..=255, or \"#rrggbb\"")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Color, E> {
                let hex = s.strip_prefix('#').filter(|h| h.len() == 6);
                let parse = |h: &str| -> Option<[u8; 3]> {
                    let v = u32::from_str_radix(h, 16).ok()?;
                    Some([(v >> 16) as u8, (v >> 8) as u8, v as u8])
                };
                hex.and_then(parse)
                    .map(Color)
                    .ok_or_else(|| E::custom(format!("{s:?} is not a colour \"#rrggbb\"")))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Color, A::Error> {
                let mut c = [0u8; 3];
                for (i, ch) in c.iter_mut().enumerate() {
                    *ch = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Color(c))
            }
        }
        d.deserialize_any(V)
    }
}

/// One value for both, or `[a, b]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair<T>(pub [T; 2]);

impl<'de, T: Deserialize<'de> + Copy> Deserialize<'de> for Pair<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either<T> {
            One(T),
            Two([T; 2]),
        }
        // Untagged enums buffer the value, so an error here has no finer span than the
        // value itself; the message says what is accepted.
        match Either::<T>::deserialize(d) {
            Ok(Either::One(v)) => Ok(Pair([v, v])),
            Ok(Either::Two(v)) => Ok(Pair(v)),
            Err(_) => Err(de::Error::custom(
                "expected one number or a pair [a, b] of numbers",
            )),
        }
    }
}
