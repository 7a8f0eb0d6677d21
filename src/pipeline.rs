//! Primitive assembly: from index buffer and vertices to set-up triangles in one tile.
//!
//! **Input:** a [`VertexSource`] (a mesh with its vertex shader, shaded on the fly, or a
//! [`ShadedMesh`] whose vertices were shaded once per frame), the tile, the render state.
//! **Output:** calls into [`crate::raster`] for each triangle piece that touches the tile.
//!
//! Per triangle, in order: fetch the three post-transform vertices (a vertex the shader could
//! not represent rejects the triangle); trivially reject when all three are outside one
//! view-volume plane; when a vertex needs clipping (near, far, `w`, guard band), clip and
//! fan-triangulate the polygon, else use the projected vertices as they are; skip pieces whose
//! bounding box misses the tile; then cull, set up and rasterize. The depth test is chosen
//! here, once per draw, so the raster loop is compiled for it and does not branch on it.

use crate::clip::clip_triangle;
use crate::depth::{CmpAlways, CmpLess, CmpLessEqual, DepthFormat, DepthTest};
use crate::mesh::Mesh;
use crate::raster::{rasterize, setup, CullMode, RasterCounts, Setup, TileView, Triangle};
use crate::shader::{ClipVertex, FragmentShader, VertexShader};
use crate::viewport::{Outcode, ScreenVertex, Viewport};
use crate::{DepthState, Stats};

/// Per-draw state: face culling and the depth test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RenderState {
    /// Which faces to discard.
    pub cull: CullMode,
    /// Depth test and write.
    pub depth: DepthState,
}

/// A vertex after the vertex stage, as primitive assembly needs it in the common case: the
/// outcode, and the projected screen vertex (meaningful only when the outcode needs no
/// clipping). `12 + 4·N` bytes plus the outcode: 28 bytes with 3 varyings, 16 with none.
/// Triangles that need clipping fetch the clip-space vertices again
/// ([`VertexSource::clip_vertex`]), so a per-vertex cache need not hold them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PostVertex<const N: usize> {
    screen: ScreenVertex<N>,
    outcode: Outcode,
}

impl<const N: usize> PostVertex<N> {
    /// A placeholder value for caller-provided cache arrays (overwritten by
    /// [`ShadedMesh::shade`]); it marks a vertex the shader could not represent.
    pub const EMPTY: PostVertex<N> = PostVertex {
        screen: ScreenVertex {
            x: 0,
            y: 0,
            depth: 0,
            varyings: [0; N],
        },
        outcode: Outcode(Outcode::INVALID),
    };

    /// Runs the post-transform stage on a shaded vertex.
    #[inline(never)]
    pub fn new(vp: &Viewport, clip: &ClipVertex<N>) -> Self {
        let outcode = vp.outcode(&clip.position_bits());
        let screen = if outcode.0 & Outcode::MUST_CLIP == 0 {
            vp.project(clip)
        } else {
            PostVertex::<N>::EMPTY.screen
        };
        PostVertex { screen, outcode }
    }
}

/// Where primitive assembly gets its vertices from.
pub trait VertexSource<const N: usize> {
    /// Number of triangles.
    fn triangle_count(&self) -> usize;
    /// The indices of triangle `t`.
    fn triangle(&self, t: usize) -> Option<[u32; 3]>;
    /// Vertex `i` after the post-transform stage; its outcode has [`Outcode::INVALID`] set
    /// when the shader could not represent it.
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N>;
    /// Vertex `i` in clip space, for triangles that must be clipped.
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>>;

    /// Calls `f` with the post-transform vertices `idx` of one triangle.
    ///
    /// The default fetches them with [`VertexSource::vertex`] into locals; a source that keeps
    /// its vertices in memory ([`ShadedMesh`]) passes references instead, so that nothing is
    /// copied per triangle.
    #[inline(always)]
    fn with_vertices<R>(
        &self,
        vp: &Viewport,
        idx: [u32; 3],
        f: impl FnOnce([&PostVertex<N>; 3]) -> R,
    ) -> R
    where
        Self: Sized,
    {
        let a = self.vertex(vp, idx[0]);
        let b = self.vertex(vp, idx[1]);
        let c = self.vertex(vp, idx[2]);
        f([&a, &b, &c])
    }
}

/// A mesh with its vertex shader: every vertex is shaded when a triangle needs it (no RAM
/// per vertex; each vertex is shaded once per triangle that uses it, per tile).
pub struct OnTheFly<'m, 'a, S> {
    /// The mesh.
    pub mesh: &'m Mesh<'a>,
    /// The vertex shader.
    pub shader: &'m S,
}

impl<const N: usize, S: VertexShader<N>> VertexSource<N> for OnTheFly<'_, '_, S> {
    fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.mesh.triangle(t)
    }
    // Shading and projection are two out-of-line calls one after the other (not nested), so
    // that their temporaries never share a stack frame (Cortex-M0).
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        match self.clip_vertex(i) {
            Some(clip) => PostVertex::new(vp, &clip),
            None => PostVertex::EMPTY,
        }
    }
    #[inline(never)]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.shader.shade(&self.mesh.vertex(i)?)
    }
}

/// A mesh whose vertices went through the vertex stage once per frame, into a
/// caller-provided cache of `size_of::<PostVertex<N>>()` bytes per vertex (28 with three
/// varyings), shared by every tile of the frame.
pub struct ShadedMesh<'c, 'm, 'a, S, const N: usize> {
    cache: &'c [PostVertex<N>],
    src: OnTheFly<'m, 'a, S>,
}

impl<'c, 'm, 'a, S: VertexShader<N>, const N: usize> ShadedMesh<'c, 'm, 'a, S, N> {
    /// Shades every vertex of `mesh` once into `cache` (at least one entry per vertex).
    ///
    /// ```
    /// use fixel::prelude::*;
    /// use fixel::DrawError;
    /// let vp = Viewport::new(240, 240, SubPixelBits::DEFAULT).unwrap();
    /// let mesh = fixel::scenes::sphere_mesh().unwrap();
    /// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 240, 240).unwrap() };
    /// let mut cache = [PostVertex::<0>::EMPTY; 994];
    /// assert!(ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).is_ok());
    /// let mut small = [PostVertex::<0>::EMPTY; 10];
    /// assert_eq!(
    ///     ShadedMesh::shade(&vp, &mesh, &vs, &mut small).err(),
    ///     Some(DrawError::CacheTooSmall { needed: 994, capacity: 10 })
    /// );
    /// ```
    pub fn shade(
        vp: &Viewport,
        mesh: &'m Mesh<'a>,
        shader: &'m S,
        cache: &'c mut [PostVertex<N>],
    ) -> Result<Self, DrawError> {
        let n = mesh.vertex_count();
        if cache.len() < n {
            return Err(DrawError::CacheTooSmall {
                needed: n,
                capacity: cache.len(),
            });
        }
        let src = OnTheFly { mesh, shader };
        for (i, slot) in cache.iter_mut().take(n).enumerate() {
            *slot = src.vertex(vp, i as u32);
        }
        Ok(ShadedMesh {
            cache: &cache[..n],
            src,
        })
    }
}

impl<S: VertexShader<N>, const N: usize> VertexSource<N> for ShadedMesh<'_, '_, '_, S, N> {
    fn triangle_count(&self) -> usize {
        self.src.mesh.triangle_count()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.src.mesh.triangle(t)
    }
    #[inline]
    fn vertex(&self, _: &Viewport, i: u32) -> PostVertex<N> {
        self.cache
            .get(i as usize)
            .copied()
            .unwrap_or(PostVertex::EMPTY)
    }
    #[inline]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.src.clip_vertex(i)
    }
    #[inline(always)]
    fn with_vertices<R>(
        &self,
        vp: &Viewport,
        idx: [u32; 3],
        f: impl FnOnce([&PostVertex<N>; 3]) -> R,
    ) -> R {
        let c = self.cache;
        match (
            c.get(idx[0] as usize),
            c.get(idx[1] as usize),
            c.get(idx[2] as usize),
        ) {
            (Some(a), Some(b), Some(c)) => f([a, b, c]),
            // Never taken: `shade` validated the mesh's indices against the cache.
            _ => {
                let (a, b, c) = (
                    self.vertex(vp, idx[0]),
                    self.vertex(vp, idx[1]),
                    self.vertex(vp, idx[2]),
                );
                f([&a, &b, &c])
            }
        }
    }
}

/// Why a draw could not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawError {
    /// The vertex cache holds `capacity` entries but the mesh has `needed` vertices.
    CacheTooSmall {
        /// Vertices in the mesh.
        needed: usize,
        /// Entries in the cache.
        capacity: usize,
    },
}

/// Draws every triangle of `src` that touches `tile`.
pub(crate) fn draw<const N: usize, D, Src, F, C>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    state: &RenderState,
    stats: &mut Stats,
) -> u32
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    draw_with::<N, D, Src, F, C>(vp, tile, src, fs, *state, stats)
}

/// Does the snapped bounding box of `v` reach a pixel centre of the tile?
#[inline(always)]
fn touches<const N: usize, C, S>(
    v: [&ScreenVertex<N>; 3],
    tile: &TileView<'_, C, S>,
    s: u32,
) -> bool {
    // Pixel centre of column i is (2i + 1)·2^s in half sub-pixel units.
    let cx0 = (2 * tile.x0 + 1) << s;
    let cx1 = (2 * tile.x1 - 1) << s;
    let cy0 = (2 * tile.y0 + 1) << s;
    let cy1 = (2 * tile.y1 - 1) << s;
    let xmax = v[0].x.max(v[1].x).max(v[2].x);
    let xmin = v[0].x.min(v[1].x).min(v[2].x);
    let ymax = v[0].y.max(v[1].y).max(v[2].y);
    let ymin = v[0].y.min(v[1].y).min(v[2].y);
    xmax >= cx0 && xmin <= cx1 && ymax >= cy0 && ymin <= cy1
}

/// What one draw needs at every triangle; passed by reference so that the per-triangle
/// functions below keep small stack frames (the Cortex-M0 build has under 1 KB of stack left
/// beside its 15 KB band buffers).
struct DrawCtx<'x, 't, F, C, S> {
    vp: &'x Viewport,
    tile: &'x mut TileView<'t, C, S>,
    fs: &'x F,
    state: RenderState,
    stats: &'x mut Stats,
    counts: RasterCounts,
}

#[inline(never)]
fn draw_with<const N: usize, D, Src, F, C>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    state: RenderState,
    stats: &mut Stats,
) -> u32
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    let mut cx = DrawCtx {
        vp,
        tile,
        fs,
        state,
        stats,
        counts: RasterCounts::default(),
    };
    for t in 0..src.triangle_count() {
        if !triangle::<N, D, Src, F, C>(&mut cx, src, t) {
            break;
        }
    }
    let counts = cx.counts;
    stats.fragments_tested = stats.fragments_tested.saturating_add(counts.tested);
    stats.fragments_passed = stats.fragments_passed.saturating_add(counts.passed);
    counts.passed
}

/// Primitive assembly of triangle `t` (`false` past the end of the index buffer). Out of line:
/// the loop above then keeps almost nothing live across it, and this frame holds the three
/// vertices and the set-up triangle.
#[inline(never)]
fn triangle<const N: usize, D, Src, F, C>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored>,
    src: &Src,
    t: usize,
) -> bool
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    let Some([i0, i1, i2]) = src.triangle(t) else {
        return false;
    };
    inc(&mut cx.stats.triangles_in);
    let clip = src.with_vertices(cx.vp, [i0, i1, i2], |[a, b, c]| {
        let or = a.outcode.0 | b.outcode.0 | c.outcode.0;
        if or & Outcode::INVALID != 0 {
            inc(&mut cx.stats.triangles_rejected);
            return 0;
        }
        if a.outcode.0 & b.outcode.0 & c.outcode.0 & Outcode::REJECT != 0 {
            inc(&mut cx.stats.triangles_outside);
            return 0;
        }
        if or & Outcode::MUST_CLIP == 0 {
            piece::<N, D, F, C>(cx, &a.screen, &b.screen, &c.screen);
            return 0;
        }
        or & Outcode::MUST_CLIP
    });
    if clip != 0 {
        // After the vertices' storage is released: the clipper's frame is large.
        clipped::<N, D, Src, F, C>(cx, src, i0, i1, i2, clip);
    }
    true
}

/// Clips, projects and fan-triangulates one triangle; out of line, so that its polygon
/// buffers take stack only while a triangle is actually being clipped.
#[inline(never)]
fn clipped<const N: usize, D, Src, F, C>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored>,
    src: &Src,
    i0: u32,
    i1: u32,
    i2: u32,
    planes: u16,
) where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    inc(&mut cx.stats.triangles_clipped);
    let (Some(ca), Some(cb), Some(cc)) = (
        src.clip_vertex(i0),
        src.clip_vertex(i1),
        src.clip_vertex(i2),
    ) else {
        inc(&mut cx.stats.triangles_rejected);
        return;
    };
    let poly = clip_triangle(cx.vp, [ca, cb, cc], planes);
    if poly.len() < 3 {
        inc(&mut cx.stats.triangles_outside);
        return;
    }
    let first = cx.vp.project(&poly[0]);
    let mut prev = cx.vp.project(&poly[1]);
    for v in poly.iter().skip(2) {
        let cur = cx.vp.project(v);
        piece_call::<N, D, F, C>(cx, &first, &prev, &cur);
        prev = cur;
    }
}

/// [`piece`] out of line, for the clipper's pieces.
#[inline(never)]
fn piece_call<const N: usize, D, F, C>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored>,
    a: &ScreenVertex<N>,
    b: &ScreenVertex<N>,
    c: &ScreenVertex<N>,
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
{
    piece::<N, D, F, C>(cx, a, b, c)
}

/// Bounds test against the tile, culling, setup and rasterization of one triangle piece.
///
/// Inlined into [`draw_with`]: one stack frame fewer between a draw and the raster loop.
#[inline(always)]
fn piece<const N: usize, D, F, C>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored>,
    a: &ScreenVertex<N>,
    b: &ScreenVertex<N>,
    c: &ScreenVertex<N>,
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
{
    let v = [a, b, c];
    if !touches(v, cx.tile, cx.vp.subpixel().get()) {
        return;
    }
    let mut tri = Triangle::new(D::lane_from_i128(0));
    match setup::<N, D>(cx.vp, cx.state.cull, v, &mut tri) {
        Setup::Degenerate => inc(&mut cx.stats.triangles_degenerate),
        Setup::Culled => inc(&mut cx.stats.triangles_culled),
        Setup::Empty => inc(&mut cx.stats.triangles_outside),
        Setup::Ready => {
            inc(&mut cx.stats.triangles_rasterized);
            raster::<N, D, F, C>(&tri, cx.tile, cx.fs, cx.state.depth, &mut cx.counts)
        }
    }
}

/// Calls the rasterizer compiled for the edge-function width and the depth test: the
/// per-pixel loop never branches on either (one match per triangle here instead).
#[inline(always)]
fn raster<const N: usize, D, F, C>(
    t: &Triangle<D::Lane, N>,
    tile: &mut TileView<'_, C, D::Stored>,
    fs: &F,
    depth: DepthState,
    counts: &mut RasterCounts,
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
{
    macro_rules! go {
        ($cmp:ty, $write:literal) => {
            if t.small {
                rasterize::<i32, D, $cmp, $write, N, C, F>(t, tile, fs, counts)
            } else {
                rasterize::<i64, D, $cmp, $write, N, C, F>(t, tile, fs, counts)
            }
        };
    }
    match (depth.test, depth.write) {
        (DepthTest::Less, true) => go!(CmpLess, true),
        (DepthTest::Less, false) => go!(CmpLess, false),
        (DepthTest::LessEqual, true) => go!(CmpLessEqual, true),
        (DepthTest::LessEqual, false) => go!(CmpLessEqual, false),
        (DepthTest::Always, true) => go!(CmpAlways, true),
        (DepthTest::Always, false) => go!(CmpAlways, false),
    }
}

#[inline(always)]
fn inc(c: &mut u32) {
    *c = c.saturating_add(1);
}
