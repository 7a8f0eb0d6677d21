//! Frame counters: what the stages did, cheap enough to keep on in firmware.

/// Cheap counters a user can read after a frame ([`Renderer::stats`](crate::pipeline::Renderer::stats)).
///
/// Geometry counters add up over every tile pass: with one full-screen tile they count each
/// triangle once; with `T` tiles a triangle is counted once per tile that considered it
/// (`triangles_in` is `T ×` the triangle count). Fragment counters count each pixel once.
///
/// The renderer fills it in and programs read its fields; outside this crate it cannot be
/// built field by field (`#[non_exhaustive]`, so counters can be added), only as
/// `Stats::default()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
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
