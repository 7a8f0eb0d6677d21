//! Primitive assembly: from index buffer and vertices to set-up triangles in one tile.
//!
//! **Input:** a [`VertexSource`] (a mesh with its vertex shader, shaded on the fly, or a
//! [`ShadedMesh`](crate::pipeline::ShadedMesh) whose vertices were shaded once per frame), the tile, the render state.
//! **Output:** calls into [`crate::pipeline::raster`] for each triangle piece that touches the tile.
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
//! ([`VertexSource::triangle_range`], [`VertexSource::skips`]): [`BinnedMesh`](crate::pipeline::BinnedMesh) does so from
//! per-frame triangle bins, still in mesh order.

use crate::pipeline::carry::{Carry, SetupCache};
use crate::pipeline::clip::clip_triangle;
use crate::pipeline::depth::{CmpAlways, CmpLess, CmpLessEqual};
use crate::pipeline::raster::{
    rasterize, rejected, setup, RasterCounts, Setup, TileView, Triangle,
};
use crate::pipeline::viewport::{Outcode, ScreenVertex};
use crate::pipeline::{
    CullMode, DepthFormat, DepthState, DepthTest, FragmentShader, Stats, VertexSource, Viewport,
};

/// Per-draw state: face culling and the depth test.
///
/// Built from [`RenderState::DEFAULT`] (back faces culled, [`DepthState::DEFAULT`]) with the
/// `with_` methods, in `const` context too:
///
/// ```
/// use fixel::pipeline::{CullMode, DepthState, DepthTest, RenderState};
/// const GLASS: RenderState = RenderState::DEFAULT
///     .with_cull(CullMode::None)
///     .with_depth(DepthState::DEFAULT.with_write(false));
/// assert_eq!(GLASS.cull(), CullMode::None);
/// assert_eq!((GLASS.depth().test(), GLASS.depth().write()), (DepthTest::Less, false));
/// assert_eq!(RenderState::default(), RenderState::DEFAULT);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderState {
    pub(crate) cull: CullMode,
    pub(crate) depth: DepthState,
}

impl RenderState {
    /// Back faces culled ([`CullMode::Back`]), depth tested with [`DepthTest::Less`] and
    /// written.
    pub const DEFAULT: RenderState = RenderState {
        cull: CullMode::Back,
        depth: DepthState::DEFAULT,
    };

    /// This state with cull mode `cull`.
    #[must_use]
    pub const fn with_cull(self, cull: CullMode) -> RenderState {
        RenderState { cull, ..self }
    }

    /// This state with depth test and write `depth`.
    #[must_use]
    pub const fn with_depth(self, depth: DepthState) -> RenderState {
        RenderState { depth, ..self }
    }

    /// Which faces are discarded.
    pub const fn cull(&self) -> CullMode {
        self.cull
    }

    /// The depth test and write.
    pub const fn depth(&self) -> DepthState {
        self.depth
    }
}

impl Default for RenderState {
    fn default() -> Self {
        RenderState::DEFAULT
    }
}

/// Why caller storage for a draw's per-frame data was refused.
///
/// ```
/// use fixel::pipeline::DrawError;
/// let e = DrawError::CacheTooSmall { needed: 994, capacity: 10 };
/// assert_eq!(e.to_string(), "caller storage holds 10 entries, 994 needed");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DrawError {
    /// Caller storage is too small: the vertex cache holds `capacity` entries but the mesh has
    /// `needed` vertices, or the bins of a [`BinnedMesh`](crate::pipeline::BinnedMesh) `capacity` entries for `needed`
    /// triangles.
    CacheTooSmall {
        /// Vertices (or triangles) in the mesh.
        needed: usize,
        /// Entries in the cache (or bins).
        capacity: usize,
    },
}

impl core::fmt::Display for DrawError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DrawError::CacheTooSmall { needed, capacity } => write!(
                f,
                "caller storage holds {capacity} entries, {needed} needed"
            ),
        }
    }
}

impl core::error::Error for DrawError {}

/// Draws every triangle of `src` that touches `tile`, with the raster loops of the depth
/// states `Z` only; `state`'s depth is drawn as `Z` says ([`DepthStates`]; the public draws
/// use [`AnyDepthState`]).
pub(crate) fn draw_in<const N: usize, D, Z, Src, F, C>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    state: &RenderState,
    stats: &mut Stats,
) -> u32
where
    D: DepthFormat,
    Z: DepthStates,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    draw_with::<N, D, Z, Src, F, C, ()>(vp, tile, src, fs, *state, stats, ())
}

/// [`draw`] with the set-up triangles carried between tiles by `cache` (the same bits).
pub(crate) fn draw_cached<const N: usize, const K: usize, D, Src, F, C>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    state: &RenderState,
    stats: &mut Stats,
    cache: &mut SetupCache<D, N, K>,
) -> u32
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    draw_with::<N, D, AnyDepthState, Src, F, C, &mut SetupCache<D, N, K>>(
        vp, tile, src, fs, *state, stats, cache,
    )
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
struct DrawCtx<'x, 't, F, C, S, K, L, const N: usize> {
    vp: &'x Viewport,
    tile: &'x mut TileView<'t, C, S>,
    fs: &'x F,
    state: RenderState,
    stats: &'x mut Stats,
    counts: RasterCounts,
    /// The setup cache (`&mut SetupCache`), `()` for none.
    carry: K,
    /// Storage for the triangle being set up and rasterized, initialized once per draw.
    tri: Triangle<L, N>,
}

#[inline(never)]
fn draw_with<const N: usize, D, Z, Src, F, C, K>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    state: RenderState,
    stats: &mut Stats,
    mut carry: K,
) -> u32
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
{
    if K::ON {
        carry.begin([tile.x0, tile.y0, tile.x1, tile.y1]);
    }
    let mut cx = DrawCtx {
        vp,
        tile,
        fs,
        state,
        stats,
        counts: RasterCounts::default(),
        carry,
        tri: Triangle::new(D::lane_from_i128(0)),
    };
    let (y0, y1) = (cx.tile.y0, cx.tile.y1);
    for t in src.triangle_range(y0, y1, state.cull) {
        if src.skips(t, y0, y1, state.cull) {
            continue;
        }
        if !triangle::<N, D, Z, Src, F, C, K>(&mut cx, src, t) {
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
fn triangle<const N: usize, D, Z, Src, F, C, K>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored, K, D::Lane, N>,
    src: &Src,
    t: usize,
) -> bool
where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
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
            piece::<N, D, Z, F, C, K>(cx, Some(t as u32), &a.screen, &b.screen, &c.screen);
            return 0;
        }
        or & Outcode::MUST_CLIP
    });
    if clip != 0 {
        // After the vertices' storage is released: the clipper's frame is large.
        clipped::<N, D, Z, Src, F, C, K>(cx, src, i0, i1, i2, clip);
    }
    true
}

/// Clips, projects and fan-triangulates one triangle; out of line, so that its polygon
/// buffers take stack only while a triangle is actually being clipped.
#[inline(never)]
fn clipped<const N: usize, D, Z, Src, F, C, K>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored, K, D::Lane, N>,
    src: &Src,
    i0: u32,
    i1: u32,
    i2: u32,
    planes: u16,
) where
    D: DepthFormat,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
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
    let mut screen: heapless::Vec<ScreenVertex<N>, { crate::pipeline::clip::MAX_POLYGON }> =
        heapless::Vec::new();
    let mut xy: heapless::Vec<(i32, i32), { crate::pipeline::clip::MAX_POLYGON }> =
        heapless::Vec::new();
    for v in poly.iter() {
        let p = cx.vp.project_clipped(v);
        let _ = xy.push((p.x, p.y));
        let _ = screen.push(p);
    }
    for &[a, b, c] in &crate::pipeline::clip::triangulate(&xy) {
        let (Some(a), Some(b), Some(c)) = (
            screen.get(a as usize),
            screen.get(b as usize),
            screen.get(c as usize),
        ) else {
            continue;
        };
        piece_call::<N, D, Z, F, C, K>(cx, a, b, c);
    }
}

/// [`piece`] out of line, for the clipper's pieces.
#[inline(never)]
fn piece_call<const N: usize, D, Z, F, C, K>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored, K, D::Lane, N>,
    a: &ScreenVertex<N>,
    b: &ScreenVertex<N>,
    c: &ScreenVertex<N>,
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
{
    piece::<N, D, Z, F, C, K>(cx, None, a, b, c)
}

/// Bounds test against the tile, culling, setup and rasterization of one triangle piece;
/// `t` is the triangle's index when the piece is the whole triangle (not clipped), whose
/// setup the cache may carry.
///
/// Inlined into [`draw_with`]: one stack frame fewer between a draw and the raster loop.
#[inline(always)]
fn piece<const N: usize, D, Z, F, C, K>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored, K, D::Lane, N>,
    t: Option<u32>,
    a: &ScreenVertex<N>,
    b: &ScreenVertex<N>,
    c: &ScreenVertex<N>,
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
{
    let v = [a, b, c];
    if !touches(v, cx.tile, cx.vp.subpixel().get()) {
        return;
    }
    if K::ON {
        if let Some(t) = t {
            // A triangle an earlier tile set up: the same setup (module docs of
            // `pipeline::carry`), and a shader's per-triangle step is in its lanes.
            if let Some(slot) = cx.carry.take(t) {
                if let Some(tri) = cx.carry.get(slot) {
                    inc(&mut cx.stats.triangles_rasterized);
                    Z::raster::<N, D, F, C>(tri, cx.tile, cx.fs, cx.state.depth, &mut cx.counts);
                }
                cx.carry.release(slot);
                return;
            }
        }
    }
    if F::PREPARES {
        // A compile-time branch: shaders without a per-triangle step never get here. A piece
        // that setup would cull or find degenerate does not pay for the step.
        match rejected(cx.state.cull, v) {
            Some(Setup::Degenerate) => return inc(&mut cx.stats.triangles_degenerate),
            Some(_) => return inc(&mut cx.stats.triangles_culled),
            None => {}
        }
        let mut lanes = [a.varyings, b.varyings, c.varyings];
        cx.fs.prepare(&mut lanes);
        let [la, lb, lc] = lanes;
        let (a, b, c) = (
            ScreenVertex { varyings: la, ..*a },
            ScreenVertex { varyings: lb, ..*b },
            ScreenVertex { varyings: lc, ..*c },
        );
        return setup_raster::<N, D, Z, F, C, K>(cx, t, [&a, &b, &c]);
    }
    setup_raster::<N, D, Z, F, C, K>(cx, t, v)
}

/// Culling, setup and rasterization of one piece that touches the tile (triangle `t`, whose
/// setup the cache may keep).
#[inline(always)]
fn setup_raster<const N: usize, D, Z, F, C, K>(
    cx: &mut DrawCtx<'_, '_, F, C, D::Stored, K, D::Lane, N>,
    t: Option<u32>,
    v: [&ScreenVertex<N>; 3],
) where
    D: DepthFormat,
    F: FragmentShader<N, C>,
    Z: DepthStates,
    K: Carry<D::Lane, N>,
{
    match setup::<N, D>(cx.vp, cx.state.cull, v, &mut cx.tri) {
        Setup::Degenerate => inc(&mut cx.stats.triangles_degenerate),
        Setup::Culled => inc(&mut cx.stats.triangles_culled),
        Setup::Empty => inc(&mut cx.stats.triangles_outside),
        Setup::Ready => {
            inc(&mut cx.stats.triangles_rasterized);
            Z::raster::<N, D, F, C>(&cx.tri, cx.tile, cx.fs, cx.state.depth, &mut cx.counts);
            if let (true, Some(t)) = (K::ON, t) {
                cx.carry.keep(t, &cx.tri);
            }
        }
    }
}

/// The depth states a draw's rasterizer is compiled for. Each raster loop is compiled per
/// depth test and write (its per-pixel loop never branches on them), so a draw that can only
/// use one state should compile only that one: twelve loops per fragment shader and lane
/// count otherwise, most of them never run.
pub(crate) trait DepthStates {
    /// Calls the rasterizer compiled for `depth`, which is one of this set's states.
    fn raster<const N: usize, D, F, C>(
        t: &Triangle<D::Lane, N>,
        tile: &mut TileView<'_, C, D::Stored>,
        fs: &F,
        depth: DepthState,
        counts: &mut RasterCounts,
    ) where
        D: DepthFormat,
        F: FragmentShader<N, C>;
}

/// Every depth state, chosen per triangle: the public draws, whose state is a run-time value.
pub(crate) struct AnyDepthState;

/// Only [`DepthTest::Less`] with writes `WRITE`: every draw with this set is drawn so,
/// whatever its state says.
pub(crate) struct LessDepth<const WRITE: bool>;

/// [`DepthTest::Less`], with writes as the state says: every draw with this set is tested so,
/// whatever test its state names.
pub(crate) struct LessDepthAnyWrite;

/// The rasterizer for one edge-function width per triangle (`t.small`).
macro_rules! raster_width {
    ($t:expr, $tile:expr, $fs:expr, $counts:expr, $cmp:ty, $write:expr) => {
        if $t.small {
            rasterize::<i32, D, $cmp, { $write }, N, C, F>($t, $tile, $fs, $counts)
        } else {
            rasterize::<i64, D, $cmp, { $write }, N, C, F>($t, $tile, $fs, $counts)
        }
    };
}

/// Implements [`DepthStates`] for `$set` (generic over `const $write: bool` in the first
/// form): no depth test when the format has none, else `$body`, with the triangle, tile,
/// shader, requested state and counters named by the caller.
macro_rules! depth_states {
    (const $write:ident; $set:ty, $($rest:tt)*) => {
        depth_states!(@impl [const $write: bool] $set, $($rest)*);
    };
    (@impl [$($generics:tt)*] $set:ty, |$t:ident, $tile:ident, $fs:ident, $depth:ident, $counts:ident| $body:expr) => {
        impl<$($generics)*> DepthStates for $set {
            #[inline(always)]
            fn raster<const N: usize, D, F, C>(
                $t: &Triangle<D::Lane, N>,
                $tile: &mut TileView<'_, C, D::Stored>,
                $fs: &F,
                $depth: DepthState,
                $counts: &mut RasterCounts,
            ) where
                D: DepthFormat,
                F: FragmentShader<N, C>,
            {
                if !D::TESTS {
                    return raster_width!($t, $tile, $fs, $counts, CmpAlways, false);
                }
                $body
            }
        }
    };
    ($set:ty, $($rest:tt)*) => {
        depth_states!(@impl [] $set, $($rest)*);
    };
}

depth_states!(
    AnyDepthState,
    |t, tile, fs, depth, counts| match (depth.test, depth.write) {
        (DepthTest::Less, true) => raster_width!(t, tile, fs, counts, CmpLess, true),
        (DepthTest::Less, false) => raster_width!(t, tile, fs, counts, CmpLess, false),
        (DepthTest::LessEqual, true) => raster_width!(t, tile, fs, counts, CmpLessEqual, true),
        (DepthTest::LessEqual, false) => raster_width!(t, tile, fs, counts, CmpLessEqual, false),
        (DepthTest::Always, true) => raster_width!(t, tile, fs, counts, CmpAlways, true),
        (DepthTest::Always, false) => raster_width!(t, tile, fs, counts, CmpAlways, false),
    }
);

depth_states!(
    LessDepthAnyWrite,
    |t, tile, fs, depth, counts| if depth.write {
        raster_width!(t, tile, fs, counts, CmpLess, true)
    } else {
        raster_width!(t, tile, fs, counts, CmpLess, false)
    }
);

depth_states!(const WRITE; LessDepth<WRITE>, |t, tile, fs, _depth, counts| {
    raster_width!(t, tile, fs, counts, CmpLess, WRITE)
});

#[inline(always)]
fn inc(c: &mut u32) {
    *c = c.saturating_add(1);
}
