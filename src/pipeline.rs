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
use crate::mesh::{Indices, Mesh};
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

/// A vertex after the vertex stage: clip position (for clipping), outcode, and the projected
/// screen vertex (meaningful only when the outcode needs no clipping).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PostVertex<const N: usize> {
    clip: ClipVertex<N>,
    screen: ScreenVertex<N>,
    outcode: Outcode,
}

impl<const N: usize> PostVertex<N> {
    /// A placeholder value for caller-provided cache arrays (overwritten by
    /// [`ShadedMesh::shade`]).
    pub const EMPTY: PostVertex<N> = PostVertex {
        clip: ClipVertex {
            position: crate::math::Vec4::from_bits(0, 0, 0, 0),
            varyings: [crate::math::Scalar::ZERO; N],
        },
        screen: ScreenVertex {
            x: 0,
            y: 0,
            depth_q32: 0,
            varyings: [0; N],
        },
        outcode: Outcode(Outcode::W_MIN),
    };

    /// Runs the post-transform stage on a shaded vertex.
    #[inline]
    pub fn new(vp: &Viewport, clip: ClipVertex<N>) -> Self {
        let outcode = vp.outcode(&clip.position_bits());
        let screen = if outcode.0 & Outcode::MUST_CLIP == 0 {
            vp.project(&clip)
        } else {
            PostVertex::<N>::EMPTY.screen
        };
        PostVertex {
            clip,
            screen,
            outcode,
        }
    }
}

/// Where primitive assembly gets its vertices from.
pub trait VertexSource<const N: usize> {
    /// Number of triangles.
    fn triangle_count(&self) -> usize;
    /// The indices of triangle `t`.
    fn triangle(&self, t: usize) -> Option<[u32; 3]>;
    /// Vertex `i` after the vertex stage; `None` when the shader could not represent it.
    fn vertex(&self, vp: &Viewport, i: u32) -> Option<PostVertex<N>>;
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
    #[inline]
    fn vertex(&self, vp: &Viewport, i: u32) -> Option<PostVertex<N>> {
        let attrs = self.mesh.vertex(i)?;
        let clip = self.shader.shade(&attrs)?;
        Some(PostVertex::new(vp, clip))
    }
}

/// A mesh whose vertices went through the vertex stage once, into a caller-provided cache
/// (`size_of::<PostVertex<N>>()` bytes per vertex); shared by every tile of the frame.
pub struct ShadedMesh<'c, 'a, const N: usize> {
    vertices: &'c [PostVertex<N>],
    valid: &'c [bool],
    indices: Indices<'a>,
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

impl<'c, 'a, const N: usize> ShadedMesh<'c, 'a, N> {
    /// Shades every vertex of `mesh` once into `cache` and `valid` (one entry per vertex).
    pub fn shade<S: VertexShader<N>>(
        vp: &Viewport,
        mesh: &Mesh<'a>,
        shader: &S,
        cache: &'c mut [PostVertex<N>],
        valid: &'c mut [bool],
    ) -> Result<Self, DrawError> {
        let n = mesh.vertex_count();
        if cache.len() < n || valid.len() < n {
            return Err(DrawError::CacheTooSmall {
                needed: n,
                capacity: cache.len().min(valid.len()),
            });
        }
        for (i, (slot, ok)) in cache.iter_mut().zip(valid.iter_mut()).take(n).enumerate() {
            let shaded = mesh
                .vertex(i as u32)
                .and_then(|a| shader.shade(&a))
                .map(|clip| PostVertex::new(vp, clip));
            *ok = shaded.is_some();
            if let Some(v) = shaded {
                *slot = v;
            }
        }
        Ok(ShadedMesh {
            vertices: &cache[..n],
            valid: &valid[..n],
            indices: mesh.indices(),
        })
    }
}

impl<const N: usize> VertexSource<N> for ShadedMesh<'_, '_, N> {
    fn triangle_count(&self) -> usize {
        self.indices.len()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.indices.get(t)
    }
    #[inline]
    fn vertex(&self, _: &Viewport, i: u32) -> Option<PostVertex<N>> {
        if *self.valid.get(i as usize)? {
            self.vertices.get(i as usize).copied()
        } else {
            None
        }
    }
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
    match (state.depth.test, state.depth.write) {
        (DepthTest::Less, true) => draw_with::<N, D, CmpLess, true, _, _, _>(vp, tile, src, fs, state.cull, stats),
        (DepthTest::Less, false) => draw_with::<N, D, CmpLess, false, _, _, _>(vp, tile, src, fs, state.cull, stats),
        (DepthTest::LessEqual, true) => draw_with::<N, D, CmpLessEqual, true, _, _, _>(vp, tile, src, fs, state.cull, stats),
        (DepthTest::LessEqual, false) => draw_with::<N, D, CmpLessEqual, false, _, _, _>(vp, tile, src, fs, state.cull, stats),
        (DepthTest::Always, true) => draw_with::<N, D, CmpAlways, true, _, _, _>(vp, tile, src, fs, state.cull, stats),
        (DepthTest::Always, false) => draw_with::<N, D, CmpAlways, false, _, _, _>(vp, tile, src, fs, state.cull, stats),
    }
}

/// Does the snapped bounding box of `v` reach a pixel centre of the tile?
#[inline(always)]
fn touches<const N: usize, C, S>(v: [&ScreenVertex<N>; 3], tile: &TileView<'_, C, S>, s: u32) -> bool {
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

fn draw_with<const N: usize, D, T, const W: bool, Src, F, C>(
    vp: &Viewport,
    tile: &mut TileView<'_, C, D::Stored>,
    src: &Src,
    fs: &F,
    cull: CullMode,
    stats: &mut Stats,
) -> u32
where
    D: DepthFormat,
    T: crate::depth::DepthCompare,
    Src: VertexSource<N>,
    F: FragmentShader<N, C>,
{
    let s = vp.subpixel().get();
    let mut counts = RasterCounts::default();
    let mut piece = |v: [&ScreenVertex<N>; 3], tile: &mut TileView<'_, C, D::Stored>, stats: &mut Stats| {
        if !touches(v, tile, s) {
            return;
        }
        match setup::<N, D>(vp, cull, v) {
            Setup::Degenerate => inc(&mut stats.triangles_degenerate),
            Setup::Culled => inc(&mut stats.triangles_culled),
            Setup::Empty => inc(&mut stats.triangles_outside),
            Setup::Small(t) => {
                inc(&mut stats.triangles_rasterized);
                run::<i32, D, T, W, N, C, F>(&t, tile, fs, &mut counts)
            }
            Setup::Large(t) => {
                inc(&mut stats.triangles_rasterized);
                run::<i64, D, T, W, N, C, F>(&t, tile, fs, &mut counts)
            }
        }
    };
    for t in 0..src.triangle_count() {
        let Some([i0, i1, i2]) = src.triangle(t) else { break };
        inc(&mut stats.triangles_in);
        let (Some(a), Some(b), Some(c)) = (src.vertex(vp, i0), src.vertex(vp, i1), src.vertex(vp, i2)) else {
            inc(&mut stats.triangles_rejected);
            continue;
        };
        let and = a.outcode.0 & b.outcode.0 & c.outcode.0;
        if and & Outcode::REJECT != 0 {
            inc(&mut stats.triangles_outside);
            continue;
        }
        let or = (a.outcode.0 | b.outcode.0 | c.outcode.0) & Outcode::MUST_CLIP;
        if or == 0 {
            piece([&a.screen, &b.screen, &c.screen], tile, stats);
            continue;
        }
        inc(&mut stats.triangles_clipped);
        let poly = clip_triangle(vp, [a.clip, b.clip, c.clip], or);
        if poly.len() < 3 {
            inc(&mut stats.triangles_outside);
            continue;
        }
        let first = vp.project(&poly[0]);
        let mut prev = vp.project(&poly[1]);
        for v in poly.iter().skip(2) {
            let cur = vp.project(v);
            piece([&first, &prev, &cur], tile, stats);
            prev = cur;
        }
    }
    stats.fragments_tested = stats.fragments_tested.saturating_add(counts.tested);
    stats.fragments_passed = stats.fragments_passed.saturating_add(counts.passed);
    counts.passed
}

#[inline(always)]
fn inc(c: &mut u32) {
    *c = c.saturating_add(1);
}

#[inline(always)]
fn run<E: crate::raster::EdgeInt, D: DepthFormat, T: crate::depth::DepthCompare, const W: bool, const N: usize, C, F: FragmentShader<N, C>>(
    t: &Triangle<E, D::Lane, N>,
    tile: &mut TileView<'_, C, D::Stored>,
    fs: &F,
    counts: &mut RasterCounts,
) {
    rasterize::<E, D, T, W, N, C, F>(t, tile, fs, counts)
}
