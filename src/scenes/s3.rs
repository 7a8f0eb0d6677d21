//! Benchmark scene S3 `effects` (`docs/scenes.md`): every effect of the pipeline in one view.
//!
//! All geometry is in **world space** (the model matrix of every object is the identity), as
//! `static`s generated at compile time by [`crate::mesh::generate`] (flash on a
//! microcontroller):
//!
//! | object | vertices | triangles | attributes | material |
//! |---|---:|---:|---|---|
//! | floor: 6x6 at `y = -1`, 8x8 cells | 81 | 128 | normal `+y`, uv `0..4` | checker texture, repeat |
//! | torus: `R = 0.6`, `r = 0.25`, 48x24, centre `(-0.4, -0.35, 0)` | 1152 | 2304 | normal | Phong, (200, 60, 40), exponent 32 |
//! | mirror ball: UV sphere `r = 0.5`, 24x24, centre `(1, -0.5, -0.3)` | 554 | 1104 | normal | cube-map reflection |
//! | glass pane: 1x1 quad | 4 | 2 | normal, uv `0..1` | alpha 128 texture, transparent border |
//!
//! - **Torus**: vertex `24·i + j` at `φ = 2π·i/48` around the ring (in the `xz`-plane) and
//!   `θ = 2π·j/24` around the tube: `C + ((R + r cos θ) cos φ, r sin θ, (R + r cos θ) sin φ)`,
//!   normal `(cos θ cos φ, sin θ, cos θ sin φ)`.
//! - **Pane**: `docs/scenes.md` puts it at `x = -1.3`, `y` from -1 to 0, `z` from 0.4 to 1.4,
//!   "rotated to face the camera". We rotate the quad about its vertical centre line
//!   (`x = -1.3, z = 0.9`) so that its normal points at the eye's horizontal position:
//!   `n = normalize(1.3, 0, 2.6)`; it keeps its 1x1 size and `y` range.
//! - **Camera**: eye `(0, 1.2, 3.5)` looking at `(0, -0.2, 0)`, up `+y`, vertical fov 60
//!   degrees, near 0.1, far 20, 320x240.
//! - **Light**: directional, travelling along `normalize(-1, -2, -1)`, white, ambient 0.15;
//!   shadows through a 256x256 16-bit shadow map.
//! - **Textures**: the floor checker is 64x64 Rgb565 texels of 8x8-texel squares
//!   ([`CHECKER_LIGHT`], [`CHECKER_DARK`]), repeated 4 times across; the pane texture is 32x32
//!   RGBA: [`PANE_COLOR`] with alpha 128, and a 4-texel border of alpha 0.
//!
//! Every triangle is counter-clockwise seen from its front (tested).

use crate::math::{Scalar, Vec3};
use crate::mesh::generate::{MeshArrays, Plane, Quad, Shape, Sphere, Torus};
use embedded_graphics_core::pixelcolor::Rgb888;

/// Output width.
pub const WIDTH: u32 = 320;
/// Output height.
pub const HEIGHT: u32 = 240;
/// Eye position.
pub const EYE: [f32; 3] = [0.0, 1.2, 3.5];
/// Look-at target.
pub const TARGET: [f32; 3] = [0.0, -0.2, 0.0];
/// Vertical field of view in degrees.
pub const FOV_DEGREES: f32 = 60.0;
/// Near plane.
pub const NEAR: f32 = 0.1;
/// Far plane.
pub const FAR: f32 = 20.0;
/// The direction the light travels (not normalised).
pub const LIGHT_DIRECTION: [f32; 3] = [-1.0, -2.0, -1.0];
/// Ambient light.
pub const AMBIENT: f32 = 0.15;
/// Shadow-map size (square).
pub const SHADOW_MAP_SIZE: u32 = 256;

/// Floor: vertices.
pub const FLOOR_VERTICES: usize = 81;
/// Floor: triangles.
pub const FLOOR_TRIANGLES: usize = 128;
/// Torus: vertices.
pub const TORUS_VERTICES: usize = 48 * 24;
/// Torus: triangles.
pub const TORUS_TRIANGLES: usize = 48 * 24 * 2;
/// Ball: vertices.
pub const BALL_VERTICES: usize = 2 + 23 * 24;
/// Ball: triangles.
pub const BALL_TRIANGLES: usize = 24 * 2 + 22 * 24 * 2;

/// Torus colour.
pub const TORUS_COLOR: Rgb888 = Rgb888::new(200, 60, 40);
/// Torus specular exponent.
pub const TORUS_SHININESS: u32 = 32;
/// Ball centre.
pub const BALL_CENTER: [f32; 3] = [1.0, -0.5, -0.3];
/// Ball radius.
pub const BALL_RADIUS: f32 = 0.5;
/// The checker's light squares.
pub const CHECKER_LIGHT: [u8; 3] = [230, 230, 230];
/// The checker's dark squares.
pub const CHECKER_DARK: [u8; 3] = [90, 90, 100];
/// The pane's colour (alpha 128 inside the border).
pub const PANE_COLOR: [u8; 3] = [140, 200, 255];
/// Checker texture size (square).
pub const CHECKER_SIZE: usize = 64;
/// Pane texture size (square).
pub const PANE_SIZE: usize = 32;

/// The floor: 6 x 6 at `y = -1`, 8 x 8 cells, 4 texture periods each way.
pub const FLOOR_SHAPE: Plane = Plane {
    size: [6.0, 6.0],
    subdivisions: [8, 8],
    uv_repeat: [4.0, 4.0],
    center: [0.0, -1.0, 0.0],
};
/// The torus: `R = 0.6`, `r = 0.25`, 48 x 24, centre `(-0.4, -0.35, 0)`.
pub const TORUS_SHAPE: Torus = Torus {
    center: [-0.4, -0.35, 0.0],
    ..Torus::DEFAULT
};
/// The mirror ball: `r = 0.5`, 24 x 24, centre [`BALL_CENTER`].
pub const BALL_SHAPE: Sphere = Sphere {
    radius: 0.5,
    stacks: 24,
    slices: 24,
    center: [1.0, -0.5, -0.3],
    seam: false,
};
/// The glass pane: 1 x 1, facing `(1.3, 0, 2.6)` (the eye's horizontal position), centre
/// `(-1.3, -0.5, 0.9)`.
pub const PANE_SHAPE: Quad = Quad {
    size: [1.0, 1.0],
    facing: [1.3, 0.0, 2.6],
    center: [-1.3, -0.5, 0.9],
};

/// `shape` as arrays of `V` vertices and `T` triangles, at compile time.
const fn arrays<const V: usize, const T: usize>(shape: Shape) -> MeshArrays<V, T> {
    match MeshArrays::generate(&shape) {
        Ok(m) => m,
        Err(_) => panic!("an S3 shape of these counts"),
    }
}

const FLOOR_ARRAYS: MeshArrays<FLOOR_VERTICES, FLOOR_TRIANGLES> = arrays(Shape::Plane(FLOOR_SHAPE));
const TORUS_ARRAYS: MeshArrays<TORUS_VERTICES, TORUS_TRIANGLES> = arrays(Shape::Torus(TORUS_SHAPE));
const BALL_ARRAYS: MeshArrays<BALL_VERTICES, BALL_TRIANGLES> = arrays(Shape::Sphere(BALL_SHAPE));
const PANE_ARRAYS: MeshArrays<4, 2> = arrays(Shape::Quad(PANE_SHAPE));

/// Floor positions.
pub static FLOOR_POSITIONS: [Vec3; FLOOR_VERTICES] = FLOOR_ARRAYS.positions;
/// Floor normals (all `+y`).
pub static FLOOR_NORMALS: [Vec3; FLOOR_VERTICES] = FLOOR_ARRAYS.normals;
/// Floor texture coordinates, `0..4` periods in both directions.
pub static FLOOR_UVS: [[Scalar; 2]; FLOOR_VERTICES] = FLOOR_ARRAYS.uvs;
/// Floor triangles.
pub static FLOOR_INDICES: [[u16; 3]; FLOOR_TRIANGLES] = FLOOR_ARRAYS.indices;
/// Torus positions.
pub static TORUS_POSITIONS: [Vec3; TORUS_VERTICES] = TORUS_ARRAYS.positions;
/// Torus normals.
pub static TORUS_NORMALS: [Vec3; TORUS_VERTICES] = TORUS_ARRAYS.normals;
/// Torus triangles.
pub static TORUS_INDICES: [[u16; 3]; TORUS_TRIANGLES] = TORUS_ARRAYS.indices;
/// Ball positions.
pub static BALL_POSITIONS: [Vec3; BALL_VERTICES] = BALL_ARRAYS.positions;
/// Ball normals (the unit sphere).
pub static BALL_NORMALS: [Vec3; BALL_VERTICES] = BALL_ARRAYS.normals;
/// Ball triangles.
pub static BALL_INDICES: [[u16; 3]; BALL_TRIANGLES] = BALL_ARRAYS.indices;
/// Pane positions.
pub static PANE_POSITIONS: [Vec3; 4] = PANE_ARRAYS.positions;
/// Pane normals.
pub static PANE_NORMALS: [Vec3; 4] = PANE_ARRAYS.normals;
/// Pane texture coordinates (`v = 0` at the top).
pub static PANE_UVS: [[Scalar; 2]; 4] = PANE_ARRAYS.uvs;
/// Pane triangles.
pub static PANE_INDICES: [[u16; 3]; 2] = PANE_ARRAYS.indices;

const fn ch(v: u8, max: u32) -> u16 {
    ((v as u32 * ((max << 24) / 255) + (1 << 23)) >> 24) as u16
}

/// `Rgb565::from(c)` of embedded-graphics-core 0.4, as raw bits, in `const`.
pub const fn rgb565(c: [u8; 3]) -> u16 {
    // embedded-graphics-core 0.4's conversion: round(v·MAX/255) as (v·floor(MAX·2^24/255) + 2^23) >> 24.
    ch(c[0], 31) << 11 | ch(c[1], 63) << 5 | ch(c[2], 31)
}

const fn checker() -> [u16; CHECKER_SIZE * CHECKER_SIZE] {
    let mut out = [0u16; CHECKER_SIZE * CHECKER_SIZE];
    let (light, dark) = (rgb565(CHECKER_LIGHT), rgb565(CHECKER_DARK));
    let mut i = 0;
    while i < CHECKER_SIZE * CHECKER_SIZE {
        let (x, y) = (i % CHECKER_SIZE, i / CHECKER_SIZE);
        out[i] = if (x / 8 + y / 8) % 2 == 0 {
            light
        } else {
            dark
        };
        i += 1;
    }
    out
}

const fn pane_texels() -> [u8; PANE_SIZE * PANE_SIZE * 4] {
    let mut out = [0u8; PANE_SIZE * PANE_SIZE * 4];
    let mut i = 0;
    while i < PANE_SIZE * PANE_SIZE {
        let (x, y) = (i % PANE_SIZE, i / PANE_SIZE);
        let border = x < 4 || y < 4 || x >= PANE_SIZE - 4 || y >= PANE_SIZE - 4;
        out[4 * i] = PANE_COLOR[0];
        out[4 * i + 1] = PANE_COLOR[1];
        out[4 * i + 2] = PANE_COLOR[2];
        out[4 * i + 3] = if border { 0 } else { 128 };
        i += 1;
    }
    out
}

/// The floor checker, Rgb565 raw texels (row-major, row 0 first).
pub static CHECKER_TEXELS: [u16; CHECKER_SIZE * CHECKER_SIZE] = checker();
/// The pane texture, RGBA8888 bytes (row-major).
pub static PANE_TEXELS: [u8; PANE_SIZE * PANE_SIZE * 4] = pane_texels();

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_graphics_core::pixelcolor::raw::RawData;

    fn f(v: Vec3) -> [f64; 3] {
        [v.x, v.y, v.z].map(|c| c.to_num::<f64>())
    }

    /// `(b - a) x (c - a) · n > 0` for every triangle, with `n` the mean vertex normal.
    fn all_ccw(pos: &[Vec3], nrm: &[Vec3], idx: &[[u16; 3]]) {
        for (t, tri) in idx.iter().enumerate() {
            let [a, b, c] = tri.map(|i| f(pos[i as usize]));
            let n = tri.iter().fold([0.0; 3], |s, &i| {
                let n = f(nrm[i as usize]);
                [s[0] + n[0], s[1] + n[1], s[2] + n[2]]
            });
            let (u, v) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let x = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            assert!(
                x[0] * n[0] + x[1] * n[1] + x[2] * n[2] > 0.0,
                "triangle {t}"
            );
        }
    }

    #[test]
    fn every_triangle_faces_its_normals() {
        all_ccw(&FLOOR_POSITIONS, &FLOOR_NORMALS, &FLOOR_INDICES);
        all_ccw(&TORUS_POSITIONS, &TORUS_NORMALS, &TORUS_INDICES);
        all_ccw(&BALL_POSITIONS, &BALL_NORMALS, &BALL_INDICES);
        all_ccw(&PANE_POSITIONS, &PANE_NORMALS, &PANE_INDICES);
    }

    #[test]
    fn geometry_matches_scenes_md() {
        // Floor corners and uv range.
        assert_eq!(f(FLOOR_POSITIONS[0]), [-3.0, -1.0, -3.0]);
        assert_eq!(f(FLOOR_POSITIONS[80]), [3.0, -1.0, 3.0]);
        assert_eq!(FLOOR_UVS[80], [Scalar::from_num(4), Scalar::from_num(4)]);
        // Torus: outermost point at phi = 0, theta = 0; top of the tube at theta = pi/2.
        let p = f(TORUS_POSITIONS[0]);
        assert!((p[0] - 0.45).abs() < 1e-4 && (p[1] + 0.35).abs() < 1e-4);
        let p = f(TORUS_POSITIONS[6]);
        assert!((p[1] + 0.1).abs() < 1e-4, "{p:?}");
        // Ball: poles at centre ± r.
        assert_eq!(
            f(BALL_POSITIONS[0]),
            [1.0, 0.0, -0.3f64].map(|c| (c * 65536.0f64).round() / 65536.0)
        );
        // Pane: centre, size and facing.
        let (p0, p2) = (f(PANE_POSITIONS[0]), f(PANE_POSITIONS[2]));
        let c = [
            (p0[0] + p2[0]) / 2.0,
            (p0[1] + p2[1]) / 2.0,
            (p0[2] + p2[2]) / 2.0,
        ];
        assert!(
            (c[0] + 1.3).abs() < 1e-4 && (c[1] + 0.5).abs() < 1e-4 && (c[2] - 0.9).abs() < 1e-4
        );
        let w = f(PANE_POSITIONS[1]);
        let width = ((w[0] - p0[0]).powi(2) + (w[2] - p0[2]).powi(2)).sqrt();
        assert!((width - 1.0).abs() < 1e-4, "{width}");
        assert_eq!((p0[1], p2[1]), (-1.0, 0.0));
    }

    #[test]
    fn textures_have_the_stated_texels() {
        assert_eq!(CHECKER_TEXELS[0], rgb565(CHECKER_LIGHT));
        assert_eq!(CHECKER_TEXELS[8], rgb565(CHECKER_DARK));
        assert_eq!(CHECKER_TEXELS[8 * 64 + 8], rgb565(CHECKER_LIGHT));
        assert_eq!(
            rgb565([255, 128, 0]),
            embedded_graphics_core::pixelcolor::raw::RawU16::from(
                embedded_graphics_core::pixelcolor::Rgb565::from(Rgb888::new(255, 128, 0))
            )
            .into_inner()
        );
        let alpha = |x: usize, y: usize| PANE_TEXELS[4 * (y * PANE_SIZE + x) + 3];
        assert_eq!(
            (
                alpha(0, 0),
                alpha(3, 16),
                alpha(4, 4),
                alpha(27, 27),
                alpha(28, 5)
            ),
            (0, 0, 128, 128, 0)
        );
    }
}

// ---- the scene description ----

use crate::scenes::sky::{fill_sky, SkyFaces, SKY_SIZE};

use crate::mesh::{Indices, Mesh, MeshError};
use crate::pipeline::CullMode;
use crate::scene::{
    Camera, Effects, Object, Opacity, Reflection, Scene, SceneLight, SceneMaterial, SceneTexture,
    Settings, Shading, TextureBinding, WrapMode,
};
use crate::shade::cubemap::CubeMap;
use crate::shade::texture::{format, Texture};

const _: () = assert!(core::mem::size_of::<SkyFaces>() == 48 * 1024);

/// The static sky cube map's faces (48 KB of flash).
pub static SKY_FACES: SkyFaces = {
    let mut f = [[0u16; (SKY_SIZE * SKY_SIZE) as usize]; 6];
    if fill_sky(&mut f, SKY_SIZE).is_err() {
        panic!("the sky size is valid");
    }
    f
};

/// The static sky cube map.
pub static SKY: CubeMap<'static, format::Rgb565> = match CubeMap::rgb565(&SKY_FACES, SKY_SIZE) {
    Ok(c) => c,
    Err(_) => panic!("six square faces of one size"),
};

/// The floor checker texture.
pub static CHECKER: Texture<'static, format::Rgb565> =
    match Texture::rgb565(CHECKER_SIZE as u32, CHECKER_SIZE as u32, &CHECKER_TEXELS) {
        Ok(t) => t,
        Err(_) => panic!("a valid texture"),
    };

/// The pane texture.
pub static PANE: Texture<'static, format::Rgba8888> =
    match Texture::rgba8888(PANE_SIZE as u32, PANE_SIZE as u32, &PANE_TEXELS) {
        Ok(t) => t,
        Err(_) => panic!("a valid texture"),
    };

/// Background colour of S3.
pub const CLEAR: Rgb888 = Rgb888::new(90, 110, 160);

/// The ball's colour when reflections are off.
pub const BALL_COLOR: Rgb888 = Rgb888::new(190, 190, 200);

/// S3 as a [`Scene`]: four objects, one light. Build it with [`scene`], then call
/// [`S3::scene`].
#[derive(Debug, Clone, Copy)]
pub struct S3 {
    /// Floor, torus, ball, pane.
    pub objects: [Object<'static>; 4],
    /// The light.
    pub lights: [SceneLight; 1],
    /// Settings (320x240 in one tile, every knob at its default, `effects` as asked).
    pub settings: Settings,
}

impl S3 {
    /// The scene, borrowing this description.
    pub fn scene(&self) -> Scene<'_> {
        let camera = Camera::new(EYE, TARGET, FOV_DEGREES, NEAR, FAR);
        Scene::new(&self.objects, &self.lights, camera, self.settings)
            .with_ambient(AMBIENT)
            .with_clear(CLEAR)
    }
}

/// S3 with the static sky reflected in the ball, the effects in `effects` on.
///
/// ```
/// use fixel::scene::{Effects, Plan};
/// let s3 = fixel::scenes::s3::scene(Effects::ALL).unwrap();
/// let plan = Plan::new(&s3.scene(), 2).unwrap();
/// assert_eq!(plan.draws().len(), 4);
/// ```
pub fn scene(effects: Effects) -> Result<S3, MeshError> {
    scene_with(effects, false)
}

/// S3 with the ball reflecting a dynamic environment map when `dynamic` (the dynamic
/// variant), else the static sky.
pub fn scene_with(effects: Effects, dynamic: bool) -> Result<S3, MeshError> {
    let floor = Mesh::new(&FLOOR_POSITIONS, Indices::U16(&FLOOR_INDICES))?
        .with_normals(&FLOOR_NORMALS)?
        .with_uvs(&FLOOR_UVS)?;
    let torus =
        Mesh::new(&TORUS_POSITIONS, Indices::U16(&TORUS_INDICES))?.with_normals(&TORUS_NORMALS)?;
    let ball =
        Mesh::new(&BALL_POSITIONS, Indices::U16(&BALL_INDICES))?.with_normals(&BALL_NORMALS)?;
    let pane = Mesh::new(&PANE_POSITIONS, Indices::U16(&PANE_INDICES))?
        .with_normals(&PANE_NORMALS)?
        .with_uvs(&PANE_UVS)?;
    let mut settings = Settings::new(WIDTH, HEIGHT);
    settings.effects = effects;
    settings.shadow_map_size = SHADOW_MAP_SIZE;
    settings.environment_size = SKY_SIZE;
    let identity = crate::math::Mat4F::IDENTITY;
    let floor_material = SceneMaterial::new(Shading::Gouraud, Rgb888::new(255, 255, 255))
        .with_texture(TextureBinding::new(SceneTexture::Rgb565(CHECKER)));
    let torus_material =
        SceneMaterial::new(Shading::Phong, TORUS_COLOR).with_specular(128, TORUS_SHININESS);
    let ball_material = SceneMaterial::new(Shading::Phong, BALL_COLOR)
        .with_specular(128, 32)
        .with_reflection(if dynamic {
            Reflection::Dynamic
        } else {
            Reflection::Static(&SKY)
        });
    let pane_material = SceneMaterial::new(Shading::Unlit, Rgb888::new(255, 255, 255))
        .with_texture(
            TextureBinding::new(SceneTexture::Rgba8888(PANE))
                .with_wrap(WrapMode::Clamp, WrapMode::Clamp),
        )
        .with_opacity(Opacity::Blend);
    Ok(S3 {
        objects: [
            Object::new(floor, identity, floor_material).with_shadows(false, true),
            Object::new(torus, identity, torus_material).with_shadows(true, false),
            Object::new(ball, identity, ball_material).with_shadows(true, false),
            Object::new(pane, identity, pane_material)
                .with_cull(CullMode::None)
                .with_shadows(false, false),
        ],
        lights: [
            SceneLight::directional(LIGHT_DIRECTION, Rgb888::new(255, 255, 255)).with_shadow(true),
        ],
        settings,
    })
}
