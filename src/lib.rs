//! # fixel
//!
//! A `no_std`, allocation-free 3D triangle rasterizer in fixed-point integer arithmetic for
//! microcontrollers, rendering in tiles to any embedded-graphics
//! [`DrawTarget`](embedded_graphics_core::draw_target::DrawTarget).
//!
//! ## The pipeline
//!
//! Data flows one way through one module per stage; no stage reaches back:
//!
//! | stage | module | receives | produces |
//! |---|---|---|---|
//! | vertex shading | [`shader`] | mesh vertex ([`mesh`]) | clip position + `N` varyings (Q16.16) |
//! | post-transform | [`viewport`] | clip vertex | outcode; snapped screen vertex when no clip is needed |
//! | clipping | [`clip`] | triangle + planes violated | convex polygon inside near, far, `w > 0`, guard band |
//! | culling, setup | [`raster`] | three screen vertices | edge functions and lane planes, or culled/degenerate |
//! | rasterization | [`raster`] | set-up triangle, tile | covered pixel centres (top-left rule) |
//! | fragment shading | [`shader`] | interpolated varyings | colour or discard |
//! | depth test | [`depth`] | fragment depth | pass/fail, write |
//! | tile flush | [`tile`] | finished tile | one `fill_contiguous` to the target |
//!
//! Primitive assembly ([`pipeline`]) drives the stages for each triangle of a draw call.
//! Formats and bounds are written at the top of each module; [`math`] holds the geometry
//! formats, [`raster`] the proofs that edge functions and planes cannot overflow.
//!
//! ## Determinism
//!
//! Everything after the `f32` boundary (matrix construction) is integer arithmetic with
//! stated bounds, so a frame is bit-identical on every target and for every tile size.
//!
//! ## Example
//!
//! ```
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
//! use fixel::prelude::*;
//! use fixel::host::FrameBuffer;
//!
//! let vp = Viewport::new(64, 48, SubPixelBits::DEFAULT).unwrap();
//! let mut color = [Rgb888::BLACK; 64 * 16];
//! let mut depth = [0u16; 64 * 16];
//! let mut renderer = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 16), &mut color, &mut depth).unwrap();
//! let sphere = fixel::scenes::sphere_mesh().unwrap();
//! let mvp = fixel::scenes::s1_mvp(0, 64, 48).unwrap();
//! let mut fb = FrameBuffer::<Rgb888>::new(64, 48);
//! renderer
//!     .render(&mut fb, |tile| tile.draw(&sphere, &TransformVs { mvp }, &ConstantColor(Rgb888::WHITE), &RenderState::default()))
//!     .unwrap();
//! assert!(renderer.stats().fragments_passed > 1000);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod clip;
pub mod cubemap;
pub mod depth;
pub mod light;
pub mod math;
pub mod mesh;
pub mod perspective;
pub mod pipeline;
pub mod raster;
pub mod scene;
pub mod scenes;
pub mod shader;
pub mod shadow;
pub mod sort;
pub mod texture;
pub mod tile;
pub mod viewport;

#[cfg(feature = "std")]
pub mod host;

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub use depth::{Depth16, Depth32, DepthFormat, DepthState, DepthTest, NoDepth};
pub use pipeline::{DrawError, RenderState};
pub use tile::{ConfigError, RenderError, Renderer, Tile};

/// Cheap counters a user can read after a frame ([`Renderer::stats`]).
///
/// Geometry counters add up over every tile pass: with one full-screen tile they count each
/// triangle once; with `T` tiles a triangle is counted once per tile that considered it
/// (`triangles_in` is `T ×` the triangle count). Fragment counters count each pixel once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Triangles read from index buffers.
    pub triangles_in: u32,
    /// Triangles with a vertex the vertex shader could not represent.
    pub triangles_rejected: u32,
    /// Triangles that went through the clipper.
    pub triangles_clipped: u32,
    /// Triangles (or clipped pieces) outside the view volume or covering no pixel centre.
    pub triangles_outside: u32,
    /// Triangles (or pieces) removed by the cull mode.
    pub triangles_culled: u32,
    /// Triangles (or pieces) with zero area after snapping.
    pub triangles_degenerate: u32,
    /// Triangles (or pieces) set up and rasterized.
    pub triangles_rasterized: u32,
    /// Covered pixels that were depth-tested.
    pub fragments_tested: u32,
    /// Fragments that passed the depth test and were not discarded (written).
    pub fragments_passed: u32,
    /// Tiles flushed to the target.
    pub tiles_flushed: u32,
    /// Of those, tiles flushed with `fill_solid` because nothing was drawn in them.
    pub tiles_solid: u32,
    /// Bytes of colour and depth buffer the renderer uses.
    pub buffer_bytes: usize,
}

/// The names most programs need.
pub mod prelude {
    pub use crate::depth::{Depth16, Depth32, DepthState, DepthTest};
    pub use crate::math::{Mat4, Mat4F, Scalar, Vec3, Vec4};
    pub use crate::mesh::{Indices, Mesh};
    pub use crate::pipeline::{PostVertex, RenderState, ShadedMesh};
    pub use crate::raster::CullMode;
    pub use crate::shader::{
        ClipVertex, ConstantColor, FragmentShader, GouraudFs, GouraudVs, TransformVs, VertexShader,
    };
    pub use crate::tile::{Renderer, Tile};
    pub use crate::viewport::{SubPixelBits, Viewport};
    pub use crate::Stats;
}
