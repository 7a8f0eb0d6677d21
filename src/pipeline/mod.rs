//! The fixed-function pipeline: from a mesh and its shaders to finished tiles on a
//! `DrawTarget`.
//!
//! One module per stage, in the order data flows through them; a stage never reaches back
//! into an earlier one:
//!
//! | module | stage | receives | produces |
//! |---|---|---|---|
//! | [`shader`] | the programmable stages' interface | | [`VertexShader`], [`FragmentShader`], [`ClipVertex`] |
//! | [`vertex`] | vertex fetch and shading | mesh vertex | [`PostVertex`]: outcode and snapped screen vertex ([`OnTheFly`], or cached per frame by [`ShadedMesh`]) |
//! | [`bin`] | triangle bins | post-transform vertices | the rows and facing of each triangle ([`BinnedMesh`], a [`TriangleOrder`] over any source) |
//! | [`viewport`] | post-transform | clip vertex | outcode; snapped screen vertex when no clip is needed |
//! | [`clip`] | clipping | triangle + planes violated | convex polygon inside near, far, `w > 0`, guard band |
//! | [`raster`] | culling, setup, rasterization | three screen vertices | covered pixel centres (top-left rule), lanes at each |
//! | [`carry`] | setup across tiles | set-up triangles of one tile | the same setups for the next tile ([`SetupCache`]) |
//! | [`depth`] | depth test | fragment depth | pass/fail, write |
//! | [`tile`] | tiles and the flush | finished tile | one `fill_contiguous` to the target |
//! | [`assemble`] | primitive assembly | a draw call | the stages above, per triangle |
//! | [`stats`] | counters | | [`Stats`] |
//!
//! The shading library ([`crate::shade`]) implements the shader traits; the pipeline never
//! depends on it.

pub mod assemble;
pub mod bin;
pub mod carry;
pub mod clip;
pub mod clip_space;
pub mod depth;
pub mod double_band;
pub mod raster;
pub mod shader;
pub mod stats;
pub mod tile;
pub mod vertex;
pub mod viewport;

pub use assemble::{DrawError, RenderState};
pub use bin::{BinnedMesh, CompactBinnedMesh, TriangleBin};
pub use carry::SetupCache;
pub use clip_space::{ClipSpaceError, ClipSpaceMesh};
pub use depth::{Depth16, Depth32, DepthFormat, DepthState, DepthTest, NoDepth};
pub use double_band::{Blocking, DoubleBandRenderer, TileTransfer, TransferError};
pub use raster::CullMode;
pub use shader::{ClipVertex, FragmentShader, VertexShader};
pub use stats::Stats;
pub use tile::{ConfigError, RenderError, Renderer, Tile};
pub use vertex::{
    CachedOnTheFly, OnTheFly, PostVertex, ShadedMesh, TriangleOrder, VertexCache, VertexSource,
};
pub use viewport::{SubPixelBits, Viewport, ViewportError};
