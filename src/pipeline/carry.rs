//! Set-up triangles carried from one tile to the next ([`SetupCache`]).
//!
//! Triangle setup (culling, the bounding box, the reciprocal of the area, the lane planes) is
//! a function of the three snapped vertices, the viewport and the cull mode only, not of the
//! tile: a triangle that reaches past its tile is set up again, to the same bits, by every
//! later tile it touches. A [`SetupCache`] keeps the set-up triangles that reach past the tile
//! that set them up, so that the next tile rasterizes them from the copy instead; output and
//! counters ([`crate::pipeline::Stats`]) are the same bits as without it, for every tile shape.

use crate::pipeline::raster::Triangle;
use crate::pipeline::DepthFormat;

/// Up to `K` set-up triangles of one draw call, carried from each tile to the next: a ring of
/// `(triangle index, set-up triangle)` in the order the tile drew them.
///
/// Use one per draw call and frame (a new one, or [`SetupCache::clear`]ed, for each): its
/// entries are the setup of that call's vertices, so it is only valid while they do not
/// change. Pass it to [`crate::pipeline::Tile::draw_source_cached`] on every tile of the frame.
///
/// How it decides: when a tile starts, the entries the previous tile kept are the candidates
/// (older ones are dropped). Tiles visit triangles in index order, so a triangle finds its
/// entry at the head of the candidates, after those of lower index are dropped. A set-up
/// triangle whose pixel box reaches right of or below the tile is kept, while there is room.
/// A triangle that needs clipping is never kept. When the tiles of a frame start over from
/// the top-left tile, everything is dropped.
///
/// RAM: `K · (4 + size of a set-up triangle)` bytes plus 24; a set-up triangle is 48 bytes
/// with [`crate::pipeline::Depth16`] and no varyings, and 12 bytes more per varying.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
/// use embedded_graphics::mock_display::MockDisplay;
/// use fixel::pipeline::{Depth16, PostVertex, RenderState, Renderer, SetupCache, ShadedMesh, SubPixelBits, Viewport};
/// use fixel::shade::{ConstantColor, TransformVs};
///
/// let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 64, 64).unwrap() };
/// let mut vertices = [PostVertex::<0>::EMPTY; 994];
/// let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut vertices).unwrap();
/// let fs = ConstantColor(Rgb565::WHITE);
/// let (mut color, mut depth) = ([Rgb565::BLACK; 64 * 8], [0u16; 64 * 8]);
/// let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(64, 8), &mut color, &mut depth).unwrap();
/// let mut cache = SetupCache::<Depth16, 0, 16>::new();
/// let mut display = MockDisplay::<Rgb565>::new();
/// display.set_allow_overdraw(true);
/// r.render(&mut display, |tile| tile.draw_source_cached(&shaded, &fs, &RenderState::DEFAULT, &mut cache)).unwrap();
/// // Triangles that cross a band boundary were set up once, not once per band.
/// assert!(cache.hits() > 0);
/// # }
/// ```
pub struct SetupCache<D: DepthFormat, const N: usize, const K: usize> {
    tags: [u32; K],
    tris: [Triangle<D::Lane, N>; K],
    /// The ring: `len` entries from `head`; the last `fresh` were kept by the current tile.
    head: usize,
    len: usize,
    fresh: usize,
    /// The current tile, `[x0, y0, x1, y1]`; `None` before the first.
    tile: Option<[i32; 4]>,
    hits: u32,
}

impl<D: DepthFormat, const N: usize, const K: usize> core::fmt::Debug for SetupCache<D, N, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SetupCache")
            .field("len", &self.len)
            .field("hits", &self.hits)
            .finish_non_exhaustive()
    }
}

impl<D: DepthFormat, const N: usize, const K: usize> Default for SetupCache<D, N, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: DepthFormat, const N: usize, const K: usize> SetupCache<D, N, K> {
    /// An empty cache. Out of line: the caller's frame then holds the cache once, not also
    /// the arrays it is built from.
    #[inline(never)]
    pub fn new() -> Self {
        SetupCache {
            tags: [0; K],
            tris: [Triangle::new(D::lane_from_i128(0)); K],
            head: 0,
            len: 0,
            fresh: 0,
            tile: None,
            hits: 0,
        }
    }

    /// Drops every entry (and the hit count), for a new frame or draw call.
    pub fn clear(&mut self) {
        (self.head, self.len, self.fresh, self.tile, self.hits) = (0, 0, 0, None, 0);
    }

    /// Triangles rasterized from a carried setup since [`SetupCache::new`] or the last
    /// [`SetupCache::clear`].
    pub fn hits(&self) -> u32 {
        self.hits
    }

    /// A draw call starts on the tile `[x0, y0, x1, y1]`: on a new tile, only the entries the
    /// previous tile kept stay, and on a tile that is not after the previous one in row-major
    /// order (a new frame) none do.
    #[inline(always)]
    pub(crate) fn begin(&mut self, rect: [i32; 4]) {
        let Some(prev) = self.tile else {
            self.tile = Some(rect);
            return;
        };
        if prev == rect {
            return;
        }
        let after = rect[1] > prev[1] || (rect[1] == prev[1] && rect[0] > prev[0]);
        if after {
            self.head = wrap::<K>(self.head + self.len - self.fresh);
            self.len = self.fresh;
        } else {
            (self.head, self.len) = (0, 0);
        }
        self.fresh = 0;
        self.tile = Some(rect);
    }

    /// The carried setup of triangle `t` into `out`, if the previous tile kept it; drops the
    /// candidates of lower index on the way (tiles visit triangles in index order).
    #[inline(always)]
    pub(crate) fn take(&mut self, t: u32, out: &mut Triangle<D::Lane, N>) -> bool {
        while self.len > self.fresh {
            let (Some(&tag), Some(tri)) = (self.tags.get(self.head), self.tris.get(self.head))
            else {
                return false;
            };
            if tag > t {
                return false;
            }
            self.head = wrap::<K>(self.head + 1);
            self.len -= 1;
            if tag == t {
                *out = *tri;
                self.hits = self.hits.saturating_add(1);
                return true;
            }
        }
        false
    }

    /// Keeps the setup `tri` of triangle `t` for the next tile when its box reaches past the
    /// current tile and there is room.
    #[inline(always)]
    pub(crate) fn keep(&mut self, t: u32, tri: &Triangle<D::Lane, N>) {
        let Some([_, _, x1, y1]) = self.tile else {
            return;
        };
        if self.len >= K || !tri.reaches_past(x1, y1) {
            return;
        }
        let i = wrap::<K>(self.head + self.len);
        if let (Some(tag), Some(slot)) = (self.tags.get_mut(i), self.tris.get_mut(i)) {
            *tag = t;
            *slot = *tri;
            self.len += 1;
            self.fresh += 1;
        }
    }
}

/// `i mod K` for `i < 2K` (`head < K`, `len <= K`).
#[inline(always)]
fn wrap<const K: usize>(i: usize) -> usize {
    if i >= K {
        i - K
    } else {
        i
    }
}

/// What primitive assembly asks of a setup cache; `()` is none (no code at all).
pub(crate) trait Carry<L, const N: usize> {
    /// Whether there is a cache.
    const ON: bool;
    /// [`SetupCache::begin`].
    fn begin(&mut self, rect: [i32; 4]);
    /// [`SetupCache::take`].
    fn take(&mut self, t: u32, out: &mut Triangle<L, N>) -> bool;
    /// [`SetupCache::keep`].
    fn keep(&mut self, t: u32, tri: &Triangle<L, N>);
}

impl<L, const N: usize> Carry<L, N> for () {
    const ON: bool = false;
    #[inline(always)]
    fn begin(&mut self, _: [i32; 4]) {}
    #[inline(always)]
    fn take(&mut self, _: u32, _: &mut Triangle<L, N>) -> bool {
        false
    }
    #[inline(always)]
    fn keep(&mut self, _: u32, _: &Triangle<L, N>) {}
}

impl<D: DepthFormat, const N: usize, const K: usize> Carry<D::Lane, N>
    for &mut SetupCache<D, N, K>
{
    const ON: bool = K > 0;
    #[inline(always)]
    fn begin(&mut self, rect: [i32; 4]) {
        SetupCache::begin(self, rect)
    }
    #[inline(always)]
    fn take(&mut self, t: u32, out: &mut Triangle<D::Lane, N>) -> bool {
        SetupCache::take(self, t, out)
    }
    #[inline(always)]
    fn keep(&mut self, t: u32, tri: &Triangle<D::Lane, N>) {
        SetupCache::keep(self, t, tri)
    }
}
