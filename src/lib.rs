//! # fixel
//!
//! A `no_std`, allocation-free 3D triangle rasterizer in fixed-point integer arithmetic for
//! microcontrollers, rendering in tiles to any embedded-graphics
//! [`DrawTarget`](embedded_graphics_core::draw_target::DrawTarget).
//!
//! ## Layers
//!
//! The crate is built in layers; each module uses only the layers above it in this table
//! (`tests/suite/layers.rs` fails on an import that points the other way):
//!
//! | layer | module | what it holds |
//! |---|---|---|
//! | formats | [`math`] | Q16.16 scalars, vectors, matrices, the `f32` boundary, wide-integer helpers |
//! | input | [`mesh`] | validated meshes over borrowed (flash) data |
//! | pipeline | [`pipeline`] | the fixed-function stages, from vertex fetch to tile flush, and the shader traits they call |
//! | order | [`order`] | back-to-front triangle order (painter's algorithm, transparency) |
//! | shading | [`shade`] | shaders for the pipeline: colour, perspective, lighting, textures, cube maps, shadows, blending |
//! | scenes | [`scene`] | a scene description, its render plan and the passes that run it |
//! | host (`std`) | `host` | frame buffers, PNG, assets, the `f64` reference renderer and error metrics |
//!
//! The benchmark scenes of `docs/scenes.md` are the `scenes` module, behind the `scenes`
//! feature: fixtures for the benchmarks and firmware images, not API. Nothing else in the crate
//! (with or without `std`) uses them; programs build their meshes with [`mesh::generate`] and
//! their cameras with [`math::Mat4F`].
//!
//! ## The pipeline
//!
//! Data flows one way through one module per stage ([`pipeline`] has the details):
//!
//! | stage | module | receives | produces |
//! |---|---|---|---|
//! | vertex fetch and shading | [`pipeline::vertex`], [`pipeline::shader`] | mesh vertex ([`mesh`]) | clip position + `N` varyings (Q16.16) |
//! | post-transform | [`pipeline::viewport`] | clip vertex | outcode; snapped screen vertex when no clip is needed |
//! | clipping | [`pipeline::clip`] | triangle + planes violated | convex polygon inside near, far, `w > 0`, guard band |
//! | culling, setup | [`pipeline::raster`] | three screen vertices | edge functions and lane planes, or culled/degenerate |
//! | rasterization | [`pipeline::raster`] | set-up triangle, tile | covered pixel centres (top-left rule) |
//! | fragment shading | [`pipeline::shader`] | interpolated varyings | colour or discard |
//! | depth test | [`pipeline::depth`] | fragment depth | pass/fail, write |
//! | tile flush | [`pipeline::tile`] | finished tile | one `fill_contiguous` to the target |
//!
//! Primitive assembly ([`pipeline::assemble`]) drives the stages for each triangle of a draw
//! call. Formats and bounds are written at the top of each module; [`math`] holds the geometry
//! formats, [`pipeline::raster`] the proofs that edge functions and planes cannot overflow.
//!
//! ## Determinism
//!
//! Everything after the `f32` boundary (matrix construction) is integer arithmetic with
//! stated bounds, so a frame is bit-identical on every target and for every tile size.
//!
//! ## Example
//!
//! A cube generated at compile time, seen through a perspective camera, drawn white in 64x16
//! bands:
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
//! use fixel::math::Mat4F;
//! use fixel::mesh::generate::{Cube, MeshArrays, Shape};
//! use fixel::mesh::{Indices, Mesh};
//! use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
//! use fixel::shade::{ConstantColor, TransformVs};
//! use fixel::host::FrameBuffer;
//!
//! static CUBE: MeshArrays<24, 12> = match MeshArrays::generate(&Shape::Cube(Cube::DEFAULT)) {
//!     Ok(m) => m,
//!     Err(_) => panic!("a valid cube"),
//! };
//! let cube = Mesh::new(&CUBE.positions, Indices::U16(&CUBE.indices)).unwrap();
//! let projection = Mat4F::perspective(1.0, 64.0 / 48.0, 0.1, 10.0).unwrap();
//! let camera = Mat4F::look_at([1.5, 1.2, 2.5], [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
//! let mvp = projection.mul(&camera).to_fixed().unwrap();
//!
//! let vp = Viewport::new(64, 48, SubPixelBits::DEFAULT).unwrap();
//! let mut color = [Rgb888::BLACK; 64 * 16];
//! let mut depth = [0u16; 64 * 16];
//! let mut renderer = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 16), &mut color, &mut depth).unwrap();
//! let mut fb = FrameBuffer::<Rgb888>::new(64, 48);
//! renderer
//!     .render(&mut fb, |tile| tile.draw(&cube, &TransformVs { mvp }, &ConstantColor(Rgb888::WHITE), &RenderState::DEFAULT))
//!     .unwrap();
//! assert_eq!(fb.get(32, 24), Some(Rgb888::WHITE));
//! assert_eq!(fb.get(0, 0), Some(Rgb888::BLACK));
//! assert_eq!(renderer.stats().tiles_flushed, 3); // three 64x16 bands
//! # }
//! ```
#![no_std]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(missing_debug_implementations)]
#![deny(rustdoc::broken_intra_doc_links)]

#[cfg(feature = "std")]
extern crate std;

pub mod math;
pub mod mesh;
pub mod order;
pub mod pipeline;
pub mod scene;
#[cfg(feature = "scenes")]
#[cfg_attr(docsrs, doc(cfg(feature = "scenes")))]
pub mod scenes;
pub mod shade;

#[cfg(feature = "std")]
#[cfg_attr(docsrs, doc(cfg(feature = "std")))]
pub mod host;

/// The README's code blocks, compiled and run as doc tests (they use `host` and `scenes`).
#[cfg(all(doctest, feature = "std", feature = "scenes"))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

/// The traits of fixel, for `use fixel::prelude::*;` (types are imported by name).
///
/// Like embedded-graphics' prelude, this brings into scope the traits whose methods and
/// associated items programs call or implement: shaders, vertex sources and triangle orders,
/// depth formats, blending, texture formats, wrap modes and filters, shadow filters and
/// perspective modes.
pub mod prelude {
    pub use crate::pipeline::{
        DepthFormat, FragmentShader, TriangleOrder, VertexShader, VertexSource,
    };
    pub use crate::shade::blend::Blend;
    pub use crate::shade::perspective::PerspectiveMode;
    pub use crate::shade::shadow::ShadowFilter;
    pub use crate::shade::texture::{Filter, TexelFormat, Wrap};
}
