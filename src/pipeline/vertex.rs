//! Vertex fetch and the vertex stage: where primitive assembly gets its post-transform
//! vertices from.
//!
//! **Input:** a mesh and a [`VertexShader`]. **Output:** [`PostVertex`]es (outcode and snapped
//! screen vertex) on demand ([`OnTheFly`]: no RAM per vertex, each vertex shaded once per
//! triangle and tile) or from a per-frame cache ([`ShadedMesh`]: `size_of::<PostVertex<N>>()`
//! bytes per vertex, shared by every tile). [`VertexSource`] is the interface primitive assembly
//! reads them through.
//!
//! # Sources and adapters
//!
//! A [`VertexSource`] answers two questions: *which triangles a tile visits, in which order*
//! ([`VertexSource::triangle_count`], [`VertexSource::triangle`],
//! [`VertexSource::triangle_range`], [`VertexSource::skips`]) and *what their vertices are*
//! ([`VertexSource::vertex`], [`VertexSource::clip_vertex`], [`VertexSource::with_vertices`]).
//!
//! | kind | implements | examples |
//! |---|---|---|
//! | a source: owns its vertices | [`VertexSource`], all of it | [`OnTheFly`], [`ShadedMesh`] |
//! | an adapter: another source's vertices, its own visit order | [`TriangleOrder`]: the inner source and only the order methods it changes | [`crate::pipeline::BinnedMesh`] (`triangle_range`, `skips`), [`crate::order::SortedMesh`] (all four) |
//!
//! Every `TriangleOrder` is a `VertexSource` (a blanket implementation): the vertex methods
//! come from [`TriangleOrder::inner`] unchanged, the order methods from the adapter, whose
//! defaults forward to the inner source too. Adapters stack (a `SortedMesh` over a
//! `BinnedMesh` over a `ShadedMesh`), and the forwarding is `#[inline(always)]`, so an adapter
//! costs nothing per vertex.
//!
//! # Caching a few vertices
//!
//! [`CachedOnTheFly`] sits between the two sources: it shades on the fly, but keeps the last
//! `K` vertices it shaded in a direct-mapped [`VertexCache`] (vertex `i` in slot `i mod K`,
//! `4 + size_of::<PostVertex<N>>()` bytes per slot: 20 with no varyings). A mesh whose triangles
//! are ordered so that neighbours share vertices (rings or strips, like the S1 sphere) then
//! shades most vertices once per pass over its triangles instead of once per triangle, in RAM
//! that does not grow with the mesh. A cached vertex is the same value the shader computes
//! again, so the output is the same bits.

use crate::mesh::Mesh;
use crate::pipeline::raster::CullMode;
use crate::pipeline::shader::{ClipVertex, VertexShader};
use crate::pipeline::viewport::{Outcode, ScreenVertex, Viewport};
use crate::pipeline::DrawError;
use core::cell::Cell;
use core::ops::Range;

/// A vertex after the vertex stage, as primitive assembly needs it in the common case: the
/// outcode, and the projected screen vertex (meaningful only when the outcode needs no
/// clipping). `12 + 4·N` bytes plus the outcode: 28 bytes with 3 varyings, 16 with none.
/// Triangles that need clipping fetch the clip-space vertices again
/// ([`VertexSource::clip_vertex`]), so a per-vertex cache need not hold them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PostVertex<const N: usize> {
    pub(in crate::pipeline) screen: ScreenVertex<N>,
    pub(in crate::pipeline) outcode: Outcode,
}

// The sizes quoted above.
const _: () = assert!(
    core::mem::size_of::<PostVertex<3>>() == 28 && core::mem::size_of::<PostVertex<0>>() == 16
);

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
        let outcode = vp.outcode(&clip.position);
        let screen = if outcode.0 & Outcode::MUST_CLIP == 0 {
            vp.project_known(clip, outcode.0 == 0)
        } else {
            PostVertex::<N>::EMPTY.screen
        };
        PostVertex { screen, outcode }
    }
}

/// Where primitive assembly gets its triangles and their vertices from (module docs: a source
/// implements it, an adapter implements [`TriangleOrder`] instead).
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
    /// `triangle_range(y0, y1, cull)` (every triangle by default; [`BinnedMesh`](crate::pipeline::BinnedMesh) narrows it
    /// per frame).
    #[inline(always)]
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        let _ = (y0, y1, cull);
        0..self.triangle_count()
    }

    /// `true` when triangle `t` certainly draws nothing in pixel rows `y0..y1` with face culling
    /// `cull`, decided before any of its vertices is fetched (never by default; see
    /// [`BinnedMesh`](crate::pipeline::BinnedMesh)).
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        let _ = (t, y0, y1, cull);
        false
    }
}

/// A vertex source that draws the vertices of another one, [`TriangleOrder::inner`], and
/// changes only which of its triangles a tile visits or their order (module docs, "Sources
/// and adapters").
///
/// An implementation names its inner source and overrides the methods it changes; every
/// default forwards to the inner source. The blanket implementation of [`VertexSource`] takes
/// the vertices from the inner source and the rest from here. An adapter that reorders the
/// triangles (triangle `t` of the adapter is not triangle `t` of the inner source) overrides
/// all four methods: the inner source's [`VertexSource::triangle_range`] and
/// [`VertexSource::skips`] speak of its own indices.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use core::ops::Range;
/// use fixel::pipeline::CullMode;
/// use fixel::shade::TransformVs;
/// use fixel::pipeline::{OnTheFly, TriangleOrder, VertexSource};
///
/// /// Visits the first `n` triangles of a source.
/// struct FirstN<'s, S> {
///     src: &'s S,
///     n: usize,
/// }
///
/// impl<const N: usize, S: VertexSource<N>> TriangleOrder<N> for FirstN<'_, S> {
///     type Inner = S;
///     fn inner(&self) -> &S {
///         self.src
///     }
///     fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
///         let r = self.src.triangle_range(y0, y1, cull);
///         r.start.min(self.n)..r.end.min(self.n)
///     }
/// }
///
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 64, 64).unwrap() };
/// let src = OnTheFly { mesh: &mesh, shader: &vs };
/// let first = FirstN { src: &src, n: 100 };
/// // A vertex source: the inner source's vertices, its own visit order.
/// assert_eq!(VertexSource::<0>::triangle_count(&first), 1984);
/// assert_eq!(VertexSource::<0>::triangle_range(&first, 0, 64, CullMode::Back), 0..100);
/// # }
/// ```
pub trait TriangleOrder<const N: usize> {
    /// The source whose vertices (and, by default, triangles) this one draws.
    type Inner: VertexSource<N>;

    /// The inner source.
    fn inner(&self) -> &Self::Inner;

    /// [`VertexSource::triangle_count`] (the inner source's by default).
    #[inline(always)]
    fn triangle_count(&self) -> usize {
        self.inner().triangle_count()
    }

    /// [`VertexSource::triangle`] (the inner source's by default).
    #[inline(always)]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.inner().triangle(t)
    }

    /// [`VertexSource::triangle_range`] (the inner source's by default).
    #[inline(always)]
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        self.inner().triangle_range(y0, y1, cull)
    }

    /// [`VertexSource::skips`] (the inner source's by default).
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        self.inner().skips(t, y0, y1, cull)
    }
}

impl<const N: usize, A: TriangleOrder<N>> VertexSource<N> for A {
    #[inline(always)]
    fn triangle_count(&self) -> usize {
        TriangleOrder::triangle_count(self)
    }
    #[inline(always)]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        TriangleOrder::triangle(self, t)
    }
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        self.inner().vertex(vp, i)
    }
    #[inline(always)]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.inner().clip_vertex(i)
    }
    #[inline(always)]
    fn with_vertices<R>(
        &self,
        vp: &Viewport,
        idx: [u32; 3],
        f: impl FnOnce([&PostVertex<N>; 3]) -> R,
    ) -> R {
        self.inner().with_vertices(vp, idx, f)
    }
    #[inline(always)]
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        TriangleOrder::triangle_range(self, y0, y1, cull)
    }
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        TriangleOrder::skips(self, t, y0, y1, cull)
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

impl<S> core::fmt::Debug for OnTheFly<'_, '_, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("OnTheFly")
            .field("mesh", self.mesh)
            .finish_non_exhaustive()
    }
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

impl<S, const N: usize> core::fmt::Debug for ShadedMesh<'_, '_, '_, S, N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ShadedMesh")
            .field("cache", &self.cache.len())
            .field("mesh", self.src.mesh)
            .finish_non_exhaustive()
    }
}

impl<'c, 'm, 'a, S: VertexShader<N>, const N: usize> ShadedMesh<'c, 'm, 'a, S, N> {
    /// Shades every vertex of `mesh` once into `cache` (at least one entry per vertex).
    ///
    /// ```
    /// # #[cfg(feature = "scenes")] {
    /// use fixel::pipeline::{PostVertex, ShadedMesh, SubPixelBits, Viewport};
    /// use fixel::shade::TransformVs;
    /// use fixel::pipeline::DrawError;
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
    /// # }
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

/// Storage of [`CachedOnTheFly`]: `K` slots (a power of two), each a vertex index and its
/// post-transform vertex, `4 + size_of::<PostVertex<N>>()` bytes (20 with no varyings, so
/// 1,280 bytes for `K = 64`).
///
/// Interior mutability ([`Cell`]): a vertex source is read through `&self`.
pub struct VertexCache<const N: usize, const K: usize> {
    /// The vertex index in each slot; `u32::MAX` for an empty slot (no mesh has that many
    /// vertices: they are addressed by `u32` indices below it).
    tags: [Cell<u32>; K],
    slots: [Cell<PostVertex<N>>; K],
}

impl<const N: usize, const K: usize> VertexCache<N, K> {
    const POWER_OF_TWO: () = assert!(K.is_power_of_two(), "K must be a power of two");

    /// An empty cache.
    pub const fn new() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::POWER_OF_TWO;
        VertexCache {
            tags: [const { Cell::new(u32::MAX) }; K],
            slots: [const { Cell::new(PostVertex::<N>::EMPTY) }; K],
        }
    }

    /// Empties every slot.
    fn clear(&mut self) {
        for t in &mut self.tags {
            *t.get_mut() = u32::MAX;
        }
    }
}

impl<const N: usize, const K: usize> Default for VertexCache<N, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const K: usize> core::fmt::Debug for VertexCache<N, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("VertexCache")
            .field("slots", &K)
            .finish_non_exhaustive()
    }
}

/// [`OnTheFly`] with a [`VertexCache`] of the last `K` vertices shaded (module docs, "Caching
/// a few vertices"): the same vertices, so the same bits, in `K` slots of RAM instead of one
/// per mesh vertex.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use fixel::pipeline::{CachedOnTheFly, OnTheFly, SubPixelBits, VertexCache, VertexSource, Viewport};
/// use fixel::shade::TransformVs;
/// let vp = Viewport::new(240, 240, SubPixelBits::DEFAULT).unwrap();
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 240, 240).unwrap() };
/// let mut cache = VertexCache::<0, 64>::new();
/// let cached = CachedOnTheFly::new(&mesh, &vs, &mut cache);
/// let plain = OnTheFly { mesh: &mesh, shader: &vs };
/// for t in 0..1984 {
///     let idx = VertexSource::<0>::triangle(&cached, t).unwrap();
///     for i in idx {
///         assert_eq!(cached.vertex(&vp, i), plain.vertex(&vp, i));
///     }
/// }
/// // The sphere's triangles go ring by ring: most fetches hit.
/// assert!(cached.misses() < 1100, "{}", cached.misses());
/// # }
/// ```
pub struct CachedOnTheFly<'c, 'm, 'a, S, const N: usize, const K: usize> {
    src: OnTheFly<'m, 'a, S>,
    cache: &'c VertexCache<N, K>,
    misses: Cell<u32>,
}

impl<S, const N: usize, const K: usize> core::fmt::Debug for CachedOnTheFly<'_, '_, '_, S, N, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CachedOnTheFly")
            .field("mesh", self.src.mesh)
            .field("slots", &K)
            .field("misses", &self.misses.get())
            .finish_non_exhaustive()
    }
}

impl<'c, 'm, 'a, S, const N: usize, const K: usize> CachedOnTheFly<'c, 'm, 'a, S, N, K> {
    /// `mesh` shaded by `shader`, through `cache` (emptied here: its vertices may be another
    /// shader's).
    pub fn new(mesh: &'m Mesh<'a>, shader: &'m S, cache: &'c mut VertexCache<N, K>) -> Self {
        cache.clear();
        CachedOnTheFly {
            src: OnTheFly { mesh, shader },
            cache,
            misses: Cell::new(0),
        }
    }

    /// Vertices shaded so far (fetches that missed the cache), saturating.
    pub fn misses(&self) -> u32 {
        self.misses.get()
    }
}

impl<S: VertexShader<N>, const N: usize, const K: usize> VertexSource<N>
    for CachedOnTheFly<'_, '_, '_, S, N, K>
{
    fn triangle_count(&self) -> usize {
        self.src.mesh.triangle_count()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.src.mesh.triangle(t)
    }
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        let k = i as usize & (K - 1);
        let (Some(tag), Some(slot)) = (self.cache.tags.get(k), self.cache.slots.get(k)) else {
            return self.src.vertex(vp, i);
        };
        if tag.get() == i {
            return slot.get();
        }
        let v = self.src.vertex(vp, i);
        tag.set(i);
        slot.set(v);
        self.misses.set(self.misses.get().saturating_add(1));
        v
    }
    #[inline]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.src.clip_vertex(i)
    }
}
