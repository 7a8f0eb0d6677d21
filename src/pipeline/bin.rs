//! Triangle bins: one pass per frame records the pixel rows and the facing of every triangle,
//! so that each tile visits only the triangles that can draw in it ([`BinnedMesh`]).

use crate::pipeline::raster::{coarse, CullMode};
use crate::pipeline::vertex::{TriangleOrder, VertexSource};
use crate::pipeline::viewport::{Outcode, Viewport};
use crate::pipeline::DrawError;
use core::ops::Range;

/// One triangle's summary for [`BinnedMesh`]: the pixel rows it can cover and its facing, in
/// 4 bytes. Build arrays of them with [`TriangleBin::EMPTY`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TriangleBin(u32);

const _: () = assert!(core::mem::size_of::<TriangleBin>() == 4);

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
/// the geometry counters of [`crate::pipeline::Stats`] count only the triangles a tile visits
/// (`triangles_in` is below "triangles × tiles"); the fragment counters are the same as
/// without bins.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use fixel::pipeline::{PostVertex, ShadedMesh, SubPixelBits, Viewport};
/// use fixel::shade::TransformVs;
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
/// # }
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

impl<Src> core::fmt::Debug for BinnedMesh<'_, '_, Src> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("BinnedMesh")
            .field("bins", &self.bins.len())
            .field("bucket_shift", &self.bucket_shift)
            .finish_non_exhaustive()
    }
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

/// The inner source's vertices and triangles; the bins narrow the range and skip triangles.
impl<const N: usize, Src: VertexSource<N>> TriangleOrder<N> for BinnedMesh<'_, '_, Src> {
    type Inner = Src;
    #[inline(always)]
    fn inner(&self) -> &Src {
        self.src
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

/// Row buckets of [`CompactBinnedMesh`]: at most 31 (bucket index 31 marks the special codes).
const COMPACT_BUCKETS: usize = 31;

/// Rows per bucket of [`CompactBinnedMesh`] for a screen `height` rows tall: `2^shift`, the
/// smallest power of two that cuts it into at most 31 buckets (8 rows for 240, 256 for 4096).
const fn compact_bucket_shift(height: u32) -> u32 {
    let mut shift = 0;
    while height.div_ceil(1 << shift) > COMPACT_BUCKETS as u32 {
        shift += 1;
    }
    shift
}

/// A [`BinnedMesh`] in one byte per triangle, for RAM where 4 bytes per triangle do not fit
/// (1,984 bytes for the S1 sphere instead of 7,936), and with the facing decided once, for
/// the cull mode given to [`CompactBinnedMesh::bin`].
///
/// The screen is cut into at most 31 row buckets of `2^b` rows (the smallest power of two
/// that gives at most 31: 8 rows on a 240-row screen). Each triangle's byte is one of:
///
/// | bits 7..3 | bits 2..0 | meaning |
/// |---|---|---|
/// | first bucket `f < 31` | `s < 7` | may draw in buckets `f ..= f + s` only |
/// | first bucket `f < 31` | 7 | may draw in buckets `f ..` to the last |
/// | 31 | 0 | culled by the bin's cull mode (back- or front-facing after snapping) |
/// | 31 | 7 | draws nothing: a vertex the shader could not represent, outside one view-volume plane, zero area after snapping, or no pixel row of the screen |
///
/// Triangles that need clipping get bucket 0 and span 7 (every row, both facings). The bucket
/// span is a bound, never a guess: a band skips a triangle only when its byte proves that
/// nothing of it is drawn there, so the output is the same bits as drawing `src` directly, for
/// any tile shape. Each bucket also knows the first and one-past-last triangle that can draw in
/// it (31 pairs of `u32`), so a tile visits only that range. A draw with another cull mode
/// than the bins' visits every triangle and skips only those that draw nothing.
///
/// ```
/// # #[cfg(feature = "scenes")] {
/// use fixel::pipeline::{CachedOnTheFly, CompactBinnedMesh, CullMode, SubPixelBits, VertexCache, Viewport};
/// use fixel::shade::TransformVs;
/// let vp = Viewport::new(240, 240, SubPixelBits::DEFAULT).unwrap();
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 240, 240).unwrap() };
/// let mut cache = VertexCache::<0, 64>::new();
/// let src = CachedOnTheFly::new(&mesh, &vs, &mut cache);
/// let mut bins = [0u8; 1984];
/// let binned = CompactBinnedMesh::bin(&vp, &src, CullMode::Back, &mut bins).unwrap();
/// // Back faces are culled here, once per frame: 432 of the 1,984 triangles are left.
/// assert_eq!(binned.drawn(), 432);
/// # }
/// ```
pub struct CompactBinnedMesh<'s, 'b, Src> {
    src: &'s Src,
    bins: &'b [u8],
    cull: CullMode,
    /// Per bucket, `(first, end)` triangle indices (`first >= end`: none).
    ranges: [(u32, u32); COMPACT_BUCKETS],
    /// Rows per bucket, `2^bucket_shift`.
    bucket_shift: u8,
}

impl<Src> core::fmt::Debug for CompactBinnedMesh<'_, '_, Src> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CompactBinnedMesh")
            .field("bins", &self.bins.len())
            .field("cull", &self.cull)
            .field("bucket_shift", &self.bucket_shift)
            .finish_non_exhaustive()
    }
}

impl<'s, 'b, Src> CompactBinnedMesh<'s, 'b, Src> {
    /// Culled by the bins' cull mode.
    const CULLED: u8 = 31 << 3;
    /// Draws nothing.
    const NOTHING: u8 = 31 << 3 | 7;
    /// Every row (span 7 from bucket 0).
    const ALL_ROWS: u8 = 7;

    /// Bins every triangle of `src` into `storage` (at least one byte per triangle), culling
    /// with `cull`.
    pub fn bin<const N: usize>(
        vp: &Viewport,
        src: &'s Src,
        cull: CullMode,
        storage: &'b mut [u8],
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
        let shift = compact_bucket_shift(vp.height());
        let mut ranges = [(u32::MAX, 0u32); COMPACT_BUCKETS];
        let bins = &mut storage[..n];
        for (t, slot) in bins.iter_mut().enumerate() {
            let Some(idx) = src.triangle(t) else {
                *slot = Self::NOTHING;
                continue;
            };
            *slot = src.with_vertices(vp, idx, |[a, b, c]| {
                let or = a.outcode.0 | b.outcode.0 | c.outcode.0;
                if or & Outcode::INVALID != 0
                    || a.outcode.0 & b.outcode.0 & c.outcode.0 & Outcode::REJECT != 0
                {
                    return Self::NOTHING;
                }
                if or & Outcode::MUST_CLIP != 0 {
                    return Self::ALL_ROWS;
                }
                match coarse(vp, [&a.screen, &b.screen, &c.screen]) {
                    Some((front, _, _)) if kept_facings(cull) & facing_bit(front) == 0 => {
                        Self::CULLED
                    }
                    // Rows below 4096 and a shift that makes at most 31 buckets: both bucket
                    // indices are below 31.
                    Some((_, y0, y1)) => {
                        let (f, l) = ((y0 >> shift) as u32, ((y1 - 1) >> shift) as u32);
                        ((f << 3) | (l - f).min(7)) as u8
                    }
                    None => Self::NOTHING,
                }
            });
            if let Some((f, l)) = Self::buckets(*slot) {
                for r in ranges.iter_mut().take(l + 1).skip(f) {
                    r.0 = r.0.min(t as u32);
                    r.1 = t as u32 + 1;
                }
            }
        }
        Ok(CompactBinnedMesh {
            src,
            bins,
            cull,
            ranges,
            bucket_shift: shift as u8,
        })
    }

    /// The buckets `first ..= last` a byte may draw in, `None` for the special codes.
    #[inline(always)]
    fn buckets(code: u8) -> Option<(usize, usize)> {
        let (f, s) = ((code >> 3) as usize, (code & 7) as usize);
        match (f, s) {
            (31, _) => None,
            (_, 7) => Some((f, COMPACT_BUCKETS - 1)),
            _ => Some((f, f + s)),
        }
    }

    /// Triangles that may draw (neither culled nor drawing nothing).
    pub fn drawn(&self) -> usize {
        self.bins
            .iter()
            .filter(|&&b| Self::buckets(b).is_some())
            .count()
    }
}

/// The [`TriangleBin`] facing bit of a facing.
#[inline(always)]
fn facing_bit(front: bool) -> u32 {
    if front {
        TriangleBin::FRONT
    } else {
        TriangleBin::BACK
    }
}

/// The inner source's vertices and triangles; the bytes narrow the range and skip triangles.
impl<const N: usize, Src: VertexSource<N>> TriangleOrder<N> for CompactBinnedMesh<'_, '_, Src> {
    type Inner = Src;
    #[inline(always)]
    fn inner(&self) -> &Src {
        self.src
    }
    fn triangle_range(&self, y0: i32, y1: i32, cull: CullMode) -> Range<usize> {
        if y0 >= y1 || y0 < 0 {
            return 0..0;
        }
        if cull != self.cull {
            return 0..self.bins.len();
        }
        let s = self.bucket_shift as u32;
        let (b0, b1) = ((y0 >> s) as usize, ((y1 - 1) >> s) as usize);
        let (mut first, mut end) = (u32::MAX, 0);
        for r in self.ranges.iter().take(b1 + 1).skip(b0) {
            first = first.min(r.0);
            end = end.max(r.1);
        }
        first as usize..end as usize
    }
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        let Some(&code) = self.bins.get(t) else {
            return true;
        };
        match Self::buckets(code) {
            Some((f, l)) => {
                let s = self.bucket_shift as u32;
                (l as i32) < (y0 >> s) || (f as i32) > ((y1 - 1) >> s)
            }
            None => code == Self::NOTHING || cull == self.cull,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The byte format's budget: every admitted screen height gets at most 31 buckets, so a
    /// bucket index fits bits 7..3 below the reserved 31, and the last row's bucket is in range.
    #[test]
    fn compact_buckets_fit_five_bits_for_every_screen_height() {
        for h in 1..=crate::pipeline::viewport::MAX_SCREEN_SIZE {
            let s = compact_bucket_shift(h);
            assert!(h.div_ceil(1 << s) <= COMPACT_BUCKETS as u32, "{h}");
            assert!((h - 1) >> s < 31, "{h}");
            // The smallest such power of two.
            assert!(
                s == 0 || h.div_ceil(1 << (s - 1)) > COMPACT_BUCKETS as u32,
                "{h}"
            );
        }
        assert_eq!(compact_bucket_shift(240), 3);
        assert_eq!(compact_bucket_shift(4096), 8);
    }

    #[test]
    fn compact_codes_decode_to_their_buckets() {
        type M = CompactBinnedMesh<'static, 'static, ()>;
        for f in 0..31u8 {
            for s in 0..8u8 {
                let code = f << 3 | s;
                let last = if s == 7 { 30 } else { (f + s) as usize };
                assert_eq!(M::buckets(code), Some((f as usize, last)));
            }
        }
        assert_eq!(M::buckets(M::CULLED), None);
        assert_eq!(M::buckets(M::NOTHING), None);
        assert_eq!(M::buckets(M::ALL_ROWS), Some((0, 30)));
    }
}
