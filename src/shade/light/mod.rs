//! Fixed-point lighting: ambient, Lambert diffuse and Blinn-Phong specular; the flat, Gouraud
//! and Phong lit shaders; vertex normals for meshes that have none.
//!
//! **Input → output.** [`Lights`] (an ambient term and up to `K` directional or point lights),
//! a [`Material`] and the eye position are combined once into a [`Lighting`], which evaluates
//! the lighting formula for a normal and a position in world space and returns an [`Rgb888`].
//! The shaders call it per face ([`FlatLitFs`]), per vertex ([`GouraudLitVs`]) or per fragment
//! ([`PhongFs`]). Everything after the `f32` constructors is integer arithmetic, so a lit frame
//! is bit-identical on every target: **at most 1 LSB per channel** from the `f64` formula
//! ([`lighting`], accuracy).
//!
//! | file | what | formats |
//! |---|---|---|
//! | [`unit`](mod@unit) | [`Unit3`], [`rsqrt`], [`normalize`], [`face_normal`], [`spec_pow`] | Q2.30 unit vectors |
//! | [`model`] | [`Intensity`], [`Light`], [`LightSource`], [`Lights`], [`Material`] | Q16.16 intensities in `[0, 4]` |
//! | [`lighting`] | [`Lighting`]: the formula, its bit budget and accuracy | Q8.24, Q16.16 colour units, `u64` sums |
//! | [`transforms`] | [`Transforms`]: model, model-view-projection and normal matrices | Q16.16 |
//! | [`shaders`] | [`FlatLitVs`], [`FlatLitFs`], [`GouraudLitVs`], [`PhongVs`], [`PhongFs`] | Q16.16 lanes |
//! | [`normals`] | [`vertex_normals`] | Q16.16 unit normals |
//!
//! Every item is re-exported here: `fixel::shade::light::Lighting` and
//! `fixel::shade::light::lighting::Lighting` are the same type.
//!
//! # The shaders
//!
//! | shading | vertex shader | fragment shader | lanes |
//! |---|---|---|---|
//! | flat | [`FlatLitVs`] (world position) | [`FlatLitFs`] (lights each face once in `prepare`) | 3 |
//! | Gouraud | [`GouraudLitVs`] (lights each vertex) | [`GouraudFs`](crate::shade::GouraudFs), `GouraudRgb565Fs` | 3 |
//! | Phong | [`PhongVs`] (world normal, world position, clip `w`) | [`PhongFs`] (per fragment) | 7 |
//!
//! All take their matrices from [`Transforms`] (model, model-view-projection and the normal
//! matrix, which handles non-uniform scale). [`PhongVs`] writes clip `w` into its last lane, so
//! [`PhongFs`] can be wrapped in [`crate::shade::perspective::PerspectiveFs`] for perspective-correct
//! normals and positions. A textured shader calls [`Lighting::light_with`] with the sampled
//! texel as base colour and a specular-map value.
//!
//! ```
//! # #[cfg(all(feature = "std", feature = "scenes"))] {
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
//! use fixel::shade::light::{Intensity, Light, Lighting, Lights, Material, PhongFs, PhongVs, Transforms};
//! use fixel::shade::perspective::{Exact, PerspectiveFs};
//! use fixel::math::{Mat4F, Vec3};
//! use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer, SubPixelBits, Viewport};
//!
//! // The S1 sphere; on a unit sphere the normals are the positions.
//! let sphere = fixel::scenes::sphere_mesh().unwrap().with_normals(&fixel::scenes::SPHERE_POSITIONS).unwrap();
//! let proj = Mat4F::perspective(core::f32::consts::FRAC_PI_3, 1.0, 0.1, 100.0).unwrap();
//! let view = Mat4F::look_at([0.0, 0.0, 2.2], [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
//! let transforms = Transforms::new(&Mat4F::IDENTITY, &proj.mul(&view)).unwrap();
//!
//! let mut lights = Lights::<2>::new(Intensity::rgb([0.15; 3]).unwrap());
//! lights.push(Light::directional([-1.0, -2.0, -1.0], [1.0; 3]).unwrap()).unwrap();
//! let material = Material::new(Rgb888::new(200, 60, 40), 1.0, 0.5, 32).unwrap();
//! let eye = Vec3::from_f32(0.0, 0.0, 2.2).unwrap();
//! let lighting = Lighting::new(&lights, &material, eye).unwrap();
//!
//! let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
//! let (mut color, mut depth) = ([Rgb888::BLACK; 64 * 16], [0u16; 64 * 16]);
//! let mut renderer = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 16), &mut color, &mut depth).unwrap();
//! let vs = PhongVs { transforms };
//! let fs = PerspectiveFs::<_, Exact>::new(PhongFs { lighting });
//! let mut fb = fixel::host::FrameBuffer::<Rgb888>::new(64, 64);
//! let state = RenderState::DEFAULT.with_cull(CullMode::Back);
//! renderer.render(&mut fb, |tile| tile.draw(&sphere, &vs, &fs, &state)).unwrap();
//! // The light comes from the upper right front: that side is bright, the lower left dark.
//! let (lit, dark) = (fb.get(40, 22).unwrap(), fb.get(16, 46).unwrap());
//! assert!(lit.r() > 150, "{lit:?}");
//! assert_eq!(dark, Rgb888::new(30, 9, 6)); // ambient only: (200, 60, 40) · 0.15
//! # }
//! ```

pub mod lighting;
pub mod model;
pub mod normals;
pub mod shaders;
pub mod transforms;
pub mod unit;

pub use lighting::{Lighting, EVALUATE_ERROR, SPLIT_DIFFUSE_MAX};
pub use model::{Intensity, Light, LightError, LightSource, Lights, Material, MAX_LIGHTS};
pub use normals::{vertex_normals, NormalsError};
pub use shaders::{FlatLitFs, FlatLitVs, GouraudLitVs, PhongFs, PhongVs};
pub use transforms::Transforms;
pub use unit::{
    face_normal, normalize, normalize_wide, rsqrt, spec_pow, Unit3, NORMALIZE_ERROR_LSB,
    UNIT_FRAC_BITS,
};

#[cfg(doc)]
use embedded_graphics_core::pixelcolor::Rgb888;
