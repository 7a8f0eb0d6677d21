//! The rendering part of the RP2040 + ST7789 example: a rotating, textured, lit cube drawn by
//! fixel in 240x16 bands into any `DrawTarget<Color = Rgb565>`: the mipidsi display on the
//! board (`src/main.rs`), a recording SPI bus in the host test (`tests/panel.rs`), or
//! `fixel::host::FrameBuffer`. `no_std` and allocation-free; the same code runs on both.
//!
//! Everything static is in flash: the cube ([`CUBE`], made at compile time by
//! `fixel::mesh::generate`), its mesh ([`MESH`], validated by the `const fn` `Mesh::new`) and the
//! 32x32 Rgb565 texture ([`TEXTURE`], a `const` `Texture::rgb565`). Per frame, [`draw_frame`]
//! builds the rotation for the frame number and renders: one `fill_contiguous` per band (fixel's
//! flush contract), which mipidsi sends as one address window (CASET, RASET, RAMWR) and one
//! stream of big-endian pixel bytes.
#![no_std]
#![forbid(unsafe_code)]

use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
use fixel::math::{Mat4F, MatrixError, Vec3};
use fixel::mesh::generate::{Cube, MeshArrays, Shape};
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer};
use fixel::shade::light::{Intensity, Light, LightError, Lighting, Lights, Material, Transforms};
use fixel::shade::perspective::{PerspectiveFs, Subdivided};
use fixel::shade::texture::{format, Bilinear, Repeat, Texture};
use fixel::shade::textured::{TexturedLitFs, TexturedLitVs};

/// The panel's width in pixels.
pub const WIDTH: u32 = 240;
/// The panel's height in pixels.
pub const HEIGHT: u32 = 240;
/// The band height: the frame is rendered and sent in `HEIGHT / BAND_HEIGHT` = 15 bands.
pub const BAND_HEIGHT: u32 = 16;
/// Pixels in one band (`WIDTH · BAND_HEIGHT`): the length of the colour and depth buffers.
pub const BAND_PIXELS: usize = (WIDTH * BAND_HEIGHT) as usize;
/// Bands per frame.
pub const BANDS: u32 = HEIGHT / BAND_HEIGHT;

const _: () = assert!(HEIGHT % BAND_HEIGHT == 0 && BANDS == 15);

/// The renderer this example uses: Rgb565 colour (the panel's format), 16-bit depth. Its two
/// band buffers take `BAND_PIXELS · (2 + 2)` = 15,360 bytes.
pub type BandRenderer<'b> = Renderer<'b, Rgb565, Depth16>;

/// The cube: 24 vertices (4 per face, so each face has its own normal and `0..1` texture
/// coordinates), 12 triangles, generated at compile time into flash.
pub static CUBE: MeshArrays<24, 12> = match MeshArrays::generate(&Shape::Cube(Cube {
    size: 1.2,
    center: [0.0; 3],
})) {
    Ok(m) => m,
    Err(_) => panic!("the cube's arrays have its vertex and triangle counts"),
};

/// The mesh over [`CUBE`]'s arrays, with normals and texture coordinates (validated at compile
/// time).
pub static MESH: Mesh<'static> = {
    let m = match Mesh::new(&CUBE.positions, Indices::U16(&CUBE.indices)) {
        Ok(m) => m,
        Err(_) => panic!("the cube's indices and positions are valid"),
    };
    let m = match m.with_normals(&CUBE.normals) {
        Ok(m) => m,
        Err(_) => panic!("one normal per vertex"),
    };
    match m.with_uvs(&CUBE.uvs) {
        Ok(m) => m,
        Err(_) => panic!("one texture coordinate per vertex"),
    }
};

/// Texture side in texels.
pub const TEXTURE_SIZE: u32 = 32;

/// `r, g, b` (8 bits each) as an Rgb565 texel, truncating like the panel's 5-6-5 format.
const fn rgb565(r: u32, g: u32, b: u32) -> u16 {
    ((r >> 3) << 11 | (g >> 2) << 5 | (b >> 3)) as u16
}

/// A wooden crate: planks along `u` with a darker grain every few texels, a frame around the
/// edge and a diagonal brace, so that rotation, filtering and lighting are all visible.
const fn crate_texels() -> [u16; (TEXTURE_SIZE * TEXTURE_SIZE) as usize] {
    let n = TEXTURE_SIZE;
    let mut t = [0u16; (TEXTURE_SIZE * TEXTURE_SIZE) as usize];
    let mut y = 0;
    while y < n {
        let mut x = 0;
        while x < n {
            let frame = x < 3 || y < 3 || x >= n - 3 || y >= n - 3;
            let brace = x + 2 >= y && x <= y + 2;
            let seam = y % 8 == 0;
            let grain = (x * 7 + y * 3) % 11 == 0;
            let c = if frame || brace {
                rgb565(150, 90, 40)
            } else if seam {
                rgb565(70, 40, 20)
            } else if grain {
                rgb565(190, 130, 70)
            } else {
                rgb565(220, 165, 95)
            };
            t[(y * n + x) as usize] = c;
            x += 1;
        }
        y += 1;
    }
    t
}

static TEXELS: [u16; (TEXTURE_SIZE * TEXTURE_SIZE) as usize] = crate_texels();

/// The cube's texture (Rgb565, in flash; checked at compile time).
pub static TEXTURE: Texture<'static, format::Rgb565> =
    match Texture::rgb565(TEXTURE_SIZE, TEXTURE_SIZE, &TEXELS) {
        Ok(t) => t,
        Err(_) => panic!("the texel array has 32 x 32 entries"),
    };

/// The fragment shader: bilinear, repeating texture times Gouraud light, perspective-correct
/// every 8 pixels of a span.
pub type CubeFs =
    PerspectiveFs<TexturedLitFs<'static, format::Rgb565, Bilinear, Repeat>, Subdivided<3>>;

/// The eye position (world space).
pub const EYE: [f32; 3] = [0.0, 0.6, 2.6];

/// What stays the same from frame to frame: the lights, material and eye folded into one
/// [`Lighting`], the view-projection matrix and the fragment shader.
#[derive(Debug, Clone, Copy)]
pub struct Scene {
    lighting: Lighting<1>,
    view_proj: Mat4F,
    fs: CubeFs,
}

/// Why a [`Scene`] could not be set up (never, for the constants of this file: tested on the
/// host).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetupError {
    /// A light, the material or the eye.
    Light(LightError),
    /// A matrix.
    Matrix(MatrixError),
}

/// Why a frame was not drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameError<E> {
    /// The frame's model matrix could not be built (nothing was sent).
    Matrix(MatrixError),
    /// The display failed (the frame stops at the first error).
    Display(E),
}

impl From<LightError> for SetupError {
    fn from(e: LightError) -> Self {
        SetupError::Light(e)
    }
}

impl From<MatrixError> for SetupError {
    fn from(e: MatrixError) -> Self {
        SetupError::Matrix(e)
    }
}

impl Scene {
    /// The scene: ambient 0.2, one white directional light from the upper left front, a
    /// material with a small specular highlight, a 60° perspective camera at [`EYE`].
    pub fn new() -> Result<Scene, SetupError> {
        let mut lights = Lights::<1>::new(Intensity::rgb([0.2; 3]).map_err(LightError::from)?);
        lights.push(Light::directional([0.5, -0.7, -0.6], [0.9; 3])?)?;
        let material = Material::new(Rgb888::new(255, 255, 255), 1.0, 0.35, 24)?;
        let eye = Vec3::from_f32(EYE[0], EYE[1], EYE[2]).map_err(LightError::from)?;
        let lighting = Lighting::new(&lights, &material, eye)?;
        let aspect = WIDTH as f32 / HEIGHT as f32;
        let proj = Mat4F::perspective(core::f32::consts::FRAC_PI_3, aspect, 0.1, 20.0)?;
        let view = Mat4F::look_at(EYE, [0.0; 3], [0.0, 1.0, 0.0])?;
        Ok(Scene {
            lighting,
            view_proj: proj.mul(&view),
            fs: PerspectiveFs::new(TexturedLitFs::new(TEXTURE)),
        })
    }

    /// The transforms of frame `frame`: 2° about `y` and 1.25° about `x` per frame (a full turn
    /// about `y` every 180 frames).
    pub fn transforms(&self, frame: u32) -> Result<Transforms, MatrixError> {
        let step = (frame % 1440) as f32 * (core::f32::consts::PI / 720.0); // 0.25° per frame
        let model = Mat4F::rotation_y(8.0 * step)?.mul(&Mat4F::rotation_x(5.0 * step)?);
        Transforms::new(&model, &self.view_proj)
    }
}

/// Renders frame `frame` of the rotating cube into `target` with `renderer` (any band size; this
/// example uses 240x16): per band, one `fill_contiguous` (or, for a band the cube misses, one
/// `fill_solid` with the black clear colour). Never panics; the display's errors pass through.
pub fn draw_frame<T>(
    scene: &Scene,
    renderer: &mut BandRenderer<'_>,
    target: &mut T,
    frame: u32,
) -> Result<(), FrameError<T::Error>>
where
    T: DrawTarget<Color = Rgb565>,
{
    let transforms = scene.transforms(frame).map_err(FrameError::Matrix)?;
    let vs = TexturedLitVs {
        transforms,
        lighting: scene.lighting,
    };
    let state = RenderState::DEFAULT.with_cull(CullMode::Back);
    renderer
        .render(target, |band| band.draw(&MESH, &vs, &scene.fs, &state))
        .map_err(FrameError::Display)
}
