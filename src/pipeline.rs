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
//! bounding box misses the tile; then cull, set up and rasterize. The rasterizer is compiled
//! for each depth test and edge-function width and chosen once per triangle, so its loops do
//! not branch on either.
//!
//! A source can narrow the triangles a tile visits before any vertex is fetched
//! ([`VertexSource::triangle_range`], [`VertexSource::skips`]): [`BinnedMesh`] does so from
//! per-frame triangle bins, still in mesh order.

use crate::clip::clip_triangle;
use crate::depth::{CmpAlways, CmpLess, CmpLessEqual, DepthFormat, DepthTest};
use crate::mesh::Mesh;
use crate::raster::{coarse, rasterize, setup, CullMode, RasterCounts, Setup, TileView, Triangle};
use crate::shader::{ClipVertex, FragmentShader, VertexShader};
use crate::viewport::{Outcode, ScreenVertex, Viewport};
use crate::{DepthState, Stats};
use core::ops::Range;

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

    /// The triangles that can draw in pixel rows `y0..y1` with face culling `cull` are among
    /// `triangle_range(y0, y1, cull)` (every triangle by default; [`BinnedMesh`] narrows it
    /// per frame).
    #[inline(always)]
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        let _ = (y0, y1, cull);
        0..self.triangle_count()
    }

    /// `true` when triangle `t` certainly draws nothing in pixel rows `y0..y1` with face culling
    /// `cull`, decided before any of its vertices is fetched (never by default; see
    /// [`BinnedMesh`]).
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        let _ = (t, y0, y1, cull);
        false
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

/// One triangle's summary for [`BinnedMesh`]: the pixel rows it can cover and its facing, in
/// 4 bytes. Build arrays of them with [`TriangleBin::EMPTY`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TriangleBin(u32);

impl TriangleBin {
    /// Draws nothing (also the placeholder for caller-provided arrays).
    pub const EMPTY: TriangleBin = TriangleBin(0);
    const FRONT: u32 = 1 << 30;
    const BACK: u32 = 1 << 31;
    const ROWS: u32 = (1 << 13) - 1;

    /// Rows `y0..y1` (at most 4096) and the facings the triangle may have.
    fn new(y0: i32, y1: i32, facings: u32) -> Self {
        TriangleBin(y0 as u32 | (y1 as u32) << 13 | facings)
    }

    fn rows(self) -> (i32, i32) {
        (
            (self.0 & Self::ROWS) as i32,
            (self.0 >> 13 & Self::ROWS) as i32,
        )
    }
}

/// The facings that survive `cull` ([`TriangleBin`] bits).
#[inline(always)]
fn kept_facings(cull: CullMode) -> u32 {
    match cull {
        CullMode::None => TriangleBin::FRONT | TriangleBin::BACK,
        CullMode::Back => TriangleBin::FRONT,
        CullMode::Front => TriangleBin::BACK,
    }
}

/// Row buckets of [`BinnedMesh`]: each knows the first and one-past-last triangle (in mesh
/// order) that can draw in its rows.
const BUCKETS: usize = 32;

/// A vertex source with per-frame triangle bins: before the tiles are drawn, one pass over the
/// triangles records, for each, the pixel rows it can cover and its facing ([`TriangleBin`],
/// 4 bytes per triangle in caller storage), and for 32 horizontal screen buckets the range of
/// triangles of each facing that reach them. Each tile then visits only the triangles of its
/// buckets' range for the facings its cull mode keeps
/// and skips, from 4 bytes, those that cannot draw in it (other rows, or culled), before any
/// vertex is fetched. Triangles are still drawn in mesh order, so the output is the same bits
/// as drawing `src` directly.
///
/// What the bins leave out draws nothing: triangles with a vertex the shader could not
/// represent, outside one view-volume plane, of zero area after snapping, covering no pixel
/// centre, culled, or in other rows. Triangles that need clipping are kept for every tile. So
/// the geometry counters of [`crate::Stats`] count only the triangles a tile visits
/// (`triangles_in` is no longer "triangles × tiles"); the fragment counters are unchanged.
///
/// ```
/// use fixel::prelude::*;
/// use fixel::pipeline::{BinnedMesh, TriangleBin};
/// let vp = Viewport::new(240, 240, SubPixelBits::DEFAULT).unwrap();
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 240, 240).unwrap() };
/// let mut cache = [PostVertex::<0>::EMPTY; 994];
/// let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
/// let mut bins = [TriangleBin::EMPTY; 1984];
/// let binned = BinnedMesh::bin(&vp, &shaded, &mut bins).unwrap();
/// // Back faces and the far side draw nothing: a 240x16 band visits a fraction of the mesh.
/// # let _ = binned;
/// ```
pub struct BinnedMesh<'s, 'b, Src> {
    src: &'s Src,
    bins: &'b [TriangleBin],
    /// Per facing (front, back) and bucket, `(first, end)` triangle indices (`first >= end`:
    /// none); a triangle that needs clipping is in both.
    ranges: [[(u32, u32); BUCKETS]; 2],
    /// Rows per bucket, `2^bucket_shift`.
    bucket_shift: u32,
}

impl<'s, 'b, Src> BinnedMesh<'s, 'b, Src> {
    /// Bins every triangle of `src` into `storage` (at least one entry per triangle).
    pub fn bin<const N: usize>(
        vp: &Viewport,
        src: &'s Src,
        storage: &'b mut [TriangleBin],
    ) -> Result<Self, DrawError>
    where
        Src: VertexSource<N>,
    {
        let n = src.triangle_count();
        if storage.len() < n {
            return Err(DrawError::CacheTooSmall {
                needed: n,
                capacity: storage.len(),
            });
        }
        let height = vp.height() as i32;
        // A power of two, so that bucket indices are shifts.
        let bucket_shift = (height as u32)
            .div_ceil(BUCKETS as u32)
            .next_power_of_two()
            .trailing_zeros();
        let mut ranges = [[(u32::MAX, 0u32); BUCKETS]; 2];
        let bins = &mut storage[..n];
        for (t, slot) in bins.iter_mut().enumerate() {
            let Some(idx) = src.triangle(t) else {
                *slot = TriangleBin::EMPTY;
                continue;
            };
            *slot = src.with_vertices(vp, idx, |[a, b, c]| {
                let or = a.outcode.0 | b.outcode.0 | c.outcode.0;
                if or & Outcode::INVALID != 0
                    || a.outcode.0 & b.outcode.0 & c.outcode.0 & Outcode::REJECT != 0
                {
                    TriangleBin::EMPTY
                } else if or & Outcode::MUST_CLIP != 0 {
                    let both = TriangleBin::FRONT | TriangleBin::BACK;
                    TriangleBin::new(0, height, both)
                } else {
                    match coarse(vp, [&a.screen, &b.screen, &c.screen]) {
                        Some((front, y0, y1)) => {
                            let facing = if front {
                                TriangleBin::FRONT
                            } else {
                                TriangleBin::BACK
                            };
                            TriangleBin::new(y0, y1, facing)
                        }
                        None => TriangleBin::EMPTY,
                    }
                }
            });
            if *slot != TriangleBin::EMPTY {
                let (y0, y1) = slot.rows();
                let (b0, b1) = (y0 >> bucket_shift, (y1 - 1) >> bucket_shift);
                let buckets = b0 as usize..=(b1 as usize).min(BUCKETS - 1);
                let widen = |ranges: &mut [(u32, u32); BUCKETS]| {
                    for r in &mut ranges[buckets.clone()] {
                        r.0 = r.0.min(t as u32);
                        r.1 = t as u32 + 1;
                    }
                };
                let [front, back] = &mut ranges;
                if slot.0 & TriangleBin::FRONT != 0 {
                    widen(front);
                }
                if slot.0 & TriangleBin::BACK != 0 {
                    widen(back);
                }
            }
        }
        Ok(BinnedMesh {
            src,
            bins,
            ranges,
            bucket_shift,
        })
    }
}

impl<const N: usize, Src: VertexSource<N>> VertexSource<N> for BinnedMesh<'_, '_, Src> {
    fn triangle_count(&self) -> usize {
        self.src.triangle_count()
    }
    #[inline(always)]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.src.triangle(t)
    }
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        self.src.vertex(vp, i)
    }
    #[inline(always)]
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
        self.src.with_vertices(vp, idx, f)
    }
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        if y0 >= y1 || y0 < 0 {
            return 0..0;
        }
        let (b0, b1) = (y0 >> self.bucket_shift, (y1 - 1) >> self.bucket_shift);
        let buckets = (b0 as usize).min(BUCKETS)..=(b1 as usize).min(BUCKETS - 1);
        let kept = kept_facings(cull);
        let (mut first, mut end) = (u32::MAX, 0);
        for (facing, bit) in [(0, TriangleBin::FRONT), (1, TriangleBin::BACK)] {
            if kept & bit != 0 {
                for r in &self.ranges[facing][buckets.clone()] {
                    first = first.min(r.0);
                    end = end.max(r.1);
                }
            }
        }
        first as usize..end as usize
    }
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        let Some(&bin) = self.bins.get(t) else {
            return true;
        };
        let (r0, r1) = bin.rows();
        bin.0 & kept_facings(cull) == 0 || r1 <= y0 || r0 >= y1
    }
}

/// Why a draw could not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawError {
    /// Caller storage is too small: the vertex cache holds `capacity` entries but the mesh has
    /// `needed` vertices, or the bins of a [`BinnedMesh`] `capacity` entries for `needed`
    /// triangles.
    CacheTooSmall {
        /// Vertices (or triangles) in the mesh.
        needed: usize,
        /// Entries in the cache (or bins).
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
    let (y0, y1) = (cx.tile.y0, cx.tile.y1);
    for t in src.triangle_range(y0, y1, state.cull) {
        if src.skips(t, y0, y1, state.cull) {
            continue;
        }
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
    // Project once, then triangulate the snapped polygon by ear clipping (snapping can make
    // it slightly non-convex, and a fan would then overlap itself).
    let mut screen: heapless::Vec<ScreenVertex<N>, { crate::clip::MAX_POLYGON }> =
        heapless::Vec::new();
    let mut xy: heapless::Vec<(i32, i32), { crate::clip::MAX_POLYGON }> = heapless::Vec::new();
    for v in poly.iter() {
        let p = cx.vp.project(v);
        let _ = xy.push((p.x, p.y));
        let _ = screen.push(p);
    }
    for [a, b, c] in crate::clip::triangulate(&xy) {
        let (Some(a), Some(b), Some(c)) = (
            screen.get(a as usize),
            screen.get(b as usize),
            screen.get(c as usize),
        ) else {
            continue;
        };
        piece_call::<N, D, F, C>(cx, a, b, c);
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
    if F::PREPARES {
        // A compile-time branch: shaders without a per-triangle step never get here.
        let mut lanes = [a.varyings, b.varyings, c.varyings];
        cx.fs.prepare(&mut lanes);
        let [la, lb, lc] = lanes;
        let (a, b, c) = (
            ScreenVertex { varyings: la, ..*a },
            ScreenVertex { varyings: lb, ..*b },
            ScreenVertex { varyings: lc, ..*c },
        );
        return setup_raster::<N, D, F, C>(cx, [&a, &b, &c]);
    }
    setup_raster::<N, D, F, C>(cx, v)
}

/// Culling, setup and rasterization of one piece that touches the tile.
#[inline(always)]
fn setup_raster<const N: usize, D, F, C>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored>,
    v: [&ScreenVertex<N>; 3],
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
{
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
    if !D::TESTS {
        return go!(CmpAlways, false);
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
