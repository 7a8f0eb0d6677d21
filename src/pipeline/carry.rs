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
/// RAM: `K · (8 + size of a set-up triangle)` bytes plus 32; a set-up triangle is 48 bytes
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
    /// Slots: the triangle index and the set-up triangle of each.
    tags: [u32; K],
    tris: [Triangle<D::Lane, N>; K],
    /// The ring of kept slots in visiting order: `len` from `head`; the last `fresh` were
    /// kept by the current tile.
    ring: [u16; K],
    head: usize,
    len: usize,
    fresh: usize,
    /// The slots that hold nothing: the first `free_len` of `free`. A slot taken by
    /// [`SetupCache::take`] is in neither until [`SetupCache::release`].
    free: [u16; K],
    free_len: usize,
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
    /// Slot indices are `u16`s.
    const FITS: () = assert!(K <= 1 << 16, "a SetupCache holds at most 65,536 entries");

    /// An empty cache. Out of line: the caller's frame then holds the cache once, not also
    /// the arrays it is built from.
    #[inline(never)]
    pub fn new() -> Self {
        let () = Self::FITS;
        SetupCache {
            tags: [0; K],
            tris: [Triangle::new(D::lane_from_i128(0)); K],
            ring: [0; K],
            head: 0,
            len: 0,
            fresh: 0,
            free: core::array::from_fn(|i| i as u16),
            free_len: K,
            tile: None,
            hits: 0,
        }
    }

    /// Drops every entry (and the hit count), for a new frame or draw call.
    pub fn clear(&mut self) {
        self.drop_all();
        (self.tile, self.hits) = (None, 0);
    }

    /// Every slot free, the ring empty.
    fn drop_all(&mut self) {
        for (i, f) in self.free.iter_mut().enumerate() {
            *f = i as u16;
        }
        (self.head, self.len, self.fresh, self.free_len) = (0, 0, 0, K);
    }

    /// Triangles rasterized from a carried setup since [`SetupCache::new`] or the last
    /// [`SetupCache::clear`].
    pub fn hits(&self) -> u32 {
        self.hits
    }

    /// `slot` holds nothing now.
    #[inline(always)]
    fn free_slot(&mut self, slot: usize) {
        if let Some(f) = self.free.get_mut(self.free_len) {
            *f = slot as u16;
            self.free_len += 1;
        }
    }

    /// The slot at the ring's head, popped.
    #[inline(always)]
    fn pop(&mut self) -> usize {
        let slot = self.ring.get(self.head).map_or(0, |&s| s as usize);
        self.head = wrap::<K>(self.head + 1);
        self.len -= 1;
        slot
    }

    /// `slot` at the ring's tail, kept by the current tile (the ring has room).
    #[inline(always)]
    fn push(&mut self, slot: usize) {
        if let Some(r) = self.ring.get_mut(wrap::<K>(self.head + self.len)) {
            *r = slot as u16;
            self.len += 1;
            self.fresh += 1;
        }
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
            while self.len > self.fresh {
                let slot = self.pop();
                self.free_slot(slot);
            }
            self.fresh = 0;
        } else {
            self.drop_all();
        }
        self.tile = Some(rect);
    }

    /// The slot holding the carried setup of triangle `t`, if the previous tile kept it
    /// (then it is the caller's until [`SetupCache::release`]); frees the candidates of lower
    /// index on the way (tiles visit triangles in index order).
    #[inline(always)]
    pub(crate) fn take(&mut self, t: u32) -> Option<usize> {
        while self.len > self.fresh {
            let slot = self.ring.get(self.head).map_or(0, |&s| s as usize);
            let tag = self.tags.get(slot).copied().unwrap_or(u32::MAX);
            if tag > t {
                return None;
            }
            self.pop();
            if tag == t {
                self.hits = self.hits.saturating_add(1);
                return Some(slot);
            }
            self.free_slot(slot);
        }
        None
    }

    /// The set-up triangle in `slot`.
    #[inline(always)]
    pub(crate) fn get(&self, slot: usize) -> Option<&Triangle<D::Lane, N>> {
        self.tris.get(slot)
    }

    /// Gives back the slot [`SetupCache::take`] returned: kept for the next tile when the
    /// triangle's box reaches past the current tile, else freed.
    #[inline(always)]
    pub(crate) fn release(&mut self, slot: usize) {
        let past = match (self.tile, self.tris.get(slot)) {
            (Some([_, _, x1, y1]), Some(tri)) => tri.reaches_past(x1, y1),
            _ => false,
        };
        if past && self.len < K {
            self.push(slot);
        } else {
            self.free_slot(slot);
        }
    }

    /// Keeps the setup `tri` of triangle `t` for the next tile when its box reaches past the
    /// current tile and there is room.
    #[inline(always)]
    pub(crate) fn keep(&mut self, t: u32, tri: &Triangle<D::Lane, N>) {
        let Some([_, _, x1, y1]) = self.tile else {
            return;
        };
        if self.len >= K || self.free_len == 0 || !tri.reaches_past(x1, y1) {
            return;
        }
        self.free_len -= 1;
        let slot = self.free.get(self.free_len).map_or(0, |&s| s as usize);
        if let (Some(tag), Some(entry)) = (self.tags.get_mut(slot), self.tris.get_mut(slot)) {
            *tag = t;
            *entry = *tri;
            self.push(slot);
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
    fn take(&mut self, t: u32) -> Option<usize>;
    /// [`SetupCache::get`].
    fn get(&self, slot: usize) -> Option<&Triangle<L, N>>;
    /// [`SetupCache::release`].
    fn release(&mut self, slot: usize);
    /// [`SetupCache::keep`].
    fn keep(&mut self, t: u32, tri: &Triangle<L, N>);
}

impl<L, const N: usize> Carry<L, N> for () {
    const ON: bool = false;
    #[inline(always)]
    fn begin(&mut self, _: [i32; 4]) {}
    #[inline(always)]
    fn take(&mut self, _: u32) -> Option<usize> {
        None
    }
    #[inline(always)]
    fn get(&self, _: usize) -> Option<&Triangle<L, N>> {
        None
    }
    #[inline(always)]
    fn release(&mut self, _: usize) {}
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
    fn take(&mut self, t: u32) -> Option<usize> {
        SetupCache::take(self, t)
    }
    #[inline(always)]
    fn get(&self, slot: usize) -> Option<&Triangle<D::Lane, N>> {
        SetupCache::get(self, slot)
    }
    #[inline(always)]
    fn release(&mut self, slot: usize) {
        SetupCache::release(self, slot)
    }
    #[inline(always)]
    fn keep(&mut self, t: u32, tri: &Triangle<D::Lane, N>) {
        SetupCache::keep(self, t, tri)
    }
}
