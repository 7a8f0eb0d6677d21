//! Back-to-front triangle order: the painter's algorithm (no depth buffer) and transparency.
//!
//! **Input:** any [`VertexSource`] (typically a [`crate::pipeline::ShadedMesh`], or a
//! [`crate::pipeline::BinnedMesh`] over one), the viewport, a cull mode, a [`DepthKey`] and a
//! caller-provided slice of [`SortEntry`] (8 bytes per triangle). **Output:** a
//! [`SortedMesh`], itself a `VertexSource`, whose triangle `t` is the `t`-th farthest triangle
//! of the source that can draw anything. Drawing it visits far triangles first, so nearer ones
//! overwrite them (the painter's algorithm, with [`crate::pipeline::NoDepth`]: zero bytes of depth RAM)
//! or blend over them ([`AlphaBlend`](crate::shade::blend::AlphaBlend), transparency).
//!
//! # The sort pass
//!
//! Once per frame, [`SortedMesh::sort`] runs the front of primitive assembly on every
//! triangle: fetch the three clip-space vertices ([`VertexSource::clip_vertex`]), classify
//! them ([`Viewport::outcode`]), and for triangles that need no clipping project them
//! ([`Viewport::project`], the same bits the rasterizer gets) and cull them on the snapped
//! signed area, exactly as setup will. Triangles that certainly draw nothing are dropped before
//! sorting and take no entry: a vertex the shader cannot represent, all vertices outside one
//! view-volume plane, zero area after snapping, no pixel row of the screen, or culled by the
//! `cull` mode given (so the draw must use that cull mode, or one that keeps fewer faces).
//! Triangles that need clipping are kept with both facings (clipping can change the facing of
//! what is left). The survivors are sorted with `core`'s `sort_unstable`: in place, no
//! allocation, `O(n log n)` in the worst case.
//!
//! **Cost:** `ShadedMesh` keeps post-transform vertices whose fields are private to
//! [`crate::pipeline`], so this pass re-shades three vertices per triangle through
//! `clip_vertex` (for S1, 5,952 vertex shades against the 994 of `ShadedMesh::shade`).
//!
//! # Determinism
//!
//! An entry is one `u64`: `(!key) << 32 | t`, so ascending `u64` order is *key descending
//! (farthest first), then triangle index ascending* (mesh order among equal keys). All entries
//! are distinct (each index appears once), so the sorted order is unique, whatever the sort
//! algorithm does with ties, on every target. The order is fixed once per frame and shared by
//! every tile, so the output stays the same for every tile shape.
//!
//! # Keys ([`DepthKey`]) and where each is wrong
//!
//! A triangle's key is one number, larger = farther. None is right for every scene: the order
//! that makes the painter's algorithm correct depends on pairs of triangles, not on one number
//! per triangle.
//!
//! | key | value | wrong when |
//! |---|---|---|
//! | [`DepthKey::Centroid`] (default) | mean of the three window depths, which is the depth at the screen-space centroid (window depth is affine on screen) | a large triangle's centroid is farther than a small triangle it covers in front of: a long floor under a small object near its far end, a wall seen at a grazing angle |
//! | [`DepthKey::Farthest`] | largest of the three window depths | a long triangle reaches far back but lies in front of a small one near its near end: it is drawn first and covered (biased to draw big triangles early) |
//! | [`DepthKey::CentroidW`] | mean of the three clip `w` (eye distance along the view axis of the 3D centroid, affine in world space) | any orthographic projection (`w = 1` everywhere: all keys tie and the order is mesh order); the same long-triangle failures as `Centroid`, since it is a centroid too |
//!
//! `Centroid` is the default because for a tessellated surface (triangles of similar size) it
//! is the depth of a point the triangle actually covers, it is not pulled by one far vertex
//! as `Farthest` is, and it works with any projection. `CentroidW` is the one key that needs no
//! clamping for triangles crossing the near plane or the eye plane.
//!
//! Whatever the key, no order is right for **cyclic overlaps** (A over B over C over A) or
//! **intersecting triangles** (each is in front on one side of the intersection line; the one
//! drawn last wins everywhere). `tests/suite/order/painter.rs` shows both with exact counts of wrong
//! pixels against the z-buffer image, and the key failures: a long triangle painted before a
//! small one it covers (42 pixels with `Centroid` and `Farthest`), and S1 with culling off
//! (2 silhouette pixels with `Centroid`, 1 with `Farthest`, where a back face meets a front
//! face at a grazing angle). For a closed convex mesh with back faces culled, front faces
//! never overlap on screen, so every order gives the z-buffer's image (the S1 test checks
//! exactly that). Objects whose depth ranges do not overlap are ordered exactly by
//! `Centroid` and `Farthest` (and by `CentroidW` under a perspective projection).
//!
//! # Formats and bit budget
//!
//! - Window depth per vertex: unsigned Q0.32 in `[0, 2^32 - 1]`, from [`Viewport::project`]
//!   for vertices that need no clipping. For a vertex that needs clipping, `q = (z + w)·2^31 / w`
//!   with `z` clamped: `0` when `w <= 0` or `z <= -w` (at or behind the eye, or in front of the
//!   near plane: its clipped piece starts at depth 0), `2^32 - 1` when `z >= w`; otherwise
//!   `0 < z + w < 2w < 2^32`, the numerator is below `2^63` in `i64` and the quotient below
//!   `2^32`.
//! - `Centroid`: the sum of three depths is below `3·2^32 < 2^34` in `u64`, its floor third
//!   below `2^32`. `Farthest`: a `max`. `CentroidW`: the sum of three `i32` is below `2^33` in
//!   magnitude in `i64`; its floor third is an `i32`, mapped to `u32` by flipping the sign bit
//!   (order preserving).
//! - Entries: the triangle index must fit in 32 bits; a source with `2^32` triangles or more
//!   is rejected ([`DrawError::CacheTooSmall`]).
//! - Blending ([`blend_channel`](crate::shade::blend::blend_channel)): `x = src·a + dst·(255 - a) <= 255·255 = 65025`, then
//!   `t = x + 128 <= 65153` and `t + (t >> 8) < 2^17`: all in `u32`. The result equals
//!   `round(x / 255) = (x + 127) / 255` for every `src`, `dst`, `a` in `0..=255` (tested
//!   exhaustively; 255 is odd, so `x / 255` never has a half to round).
//!
//! # Bounded storage
//!
//! [`SortedMesh::sort`] needs one entry per triangle that can draw in this frame. When the
//! slice is shorter it returns [`DrawError::CacheTooSmall`] with `needed` = that count (the
//! pass finishes counting, so the caller learns the exact size) and draws nothing: there is no
//! unsorted fallback, because a frame that silently changes its draw order when the scene
//! grows is worse on a display than an error the caller sees. A slice of
//! `src.triangle_count()` entries never fails.

use crate::pipeline::raster::coarse;
use crate::pipeline::viewport::Outcode;
use crate::pipeline::ClipVertex;
use crate::pipeline::CullMode;
use crate::pipeline::Viewport;
use crate::pipeline::{DrawError, TriangleOrder, VertexSource};
use core::ops::Range;

/// Which number orders a triangle (larger = farther); see the module docs for where each is
/// wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum DepthKey {
    /// Mean window depth of the three vertices: the depth at the screen-space centroid.
    #[default]
    Centroid,
    /// Largest window depth of the three vertices.
    Farthest,
    /// Mean clip-space `w` of the three vertices (eye distance of the 3D centroid along the
    /// view axis for a perspective projection; constant for an orthographic one).
    CentroidW,
}

/// One triangle of a sort list, 8 bytes: its key and its index in the source.
///
/// Ordered (`Ord`) farthest first, then by triangle index: the order [`SortedMesh`] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SortEntry(u64);

const _: () = assert!(core::mem::size_of::<SortEntry>() == 8);

impl SortEntry {
    /// A placeholder for caller-provided arrays (overwritten by [`SortedMesh::sort`]).
    pub const EMPTY: SortEntry = SortEntry(u64::MAX);

    /// The entry of triangle `triangle` with key `key`.
    pub const fn new(key: u32, triangle: u32) -> SortEntry {
        SortEntry(((!key) as u64) << 32 | triangle as u64)
    }

    /// The key (larger = farther).
    pub const fn key(self) -> u32 {
        !((self.0 >> 32) as u32)
    }

    /// The triangle's index in the source.
    pub const fn triangle(self) -> u32 {
        self.0 as u32
    }
}

/// What one [`SortedMesh::sort`] pass did (the counters a frame can show, e.g. "zero sort
/// entries when nothing transparent is visible").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct SortStats {
    /// Triangles of the source looked at.
    pub triangles: u32,
    /// Entries written and sorted: the triangles that can draw.
    pub sorted: u32,
    /// Triangles dropped because the cull mode removes them.
    pub culled: u32,
    /// Triangles dropped because they draw nothing whatever their facing: a vertex the shader
    /// cannot represent, outside one view-volume plane, zero area after snapping, or no pixel
    /// row of the screen (setup counts a back face of the last kind as culled instead, as it
    /// culls before it bounds).
    pub outside: u32,
}

/// A vertex source that visits the triangles of `src` back to front (see the module docs).
///
/// Drawing it with [`crate::pipeline::NoDepth`] is the painter's algorithm: the same image as the
/// z-buffer wherever the order is right, with no depth RAM at all.
///
/// ```
/// # #[cfg(all(feature = "std", feature = "scenes"))] {
/// use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
/// use fixel::pipeline::{CullMode, PostVertex, RenderState, Renderer, ShadedMesh, SubPixelBits, Viewport};
/// use fixel::shade::{ConstantColor, TransformVs};
/// use fixel::order::{DepthKey, SortEntry, SortedMesh};
/// use fixel::pipeline::NoDepth;
///
/// let vp = Viewport::new(96, 96, SubPixelBits::DEFAULT).unwrap();
/// let mesh = fixel::scenes::sphere_mesh().unwrap();
/// let vs = TransformVs { mvp: fixel::scenes::s1_mvp(0, 96, 96).unwrap() };
/// let mut cache = [PostVertex::<0>::EMPTY; 994];
/// let shaded = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).unwrap();
/// let mut entries = [SortEntry::EMPTY; 1984];
/// let sorted =
///     SortedMesh::sort(&vp, &shaded, CullMode::Back, DepthKey::Centroid, &mut entries).unwrap();
/// // Only front faces take entries; they come farthest first.
/// let s = sorted.stats();
/// assert_eq!(s.sorted + s.culled + s.outside, 1984);
/// assert!(sorted.entries().windows(2).all(|w| w[0].key() >= w[1].key()));
///
/// let mut color = [Rgb565::BLACK; 96 * 16];
/// let mut depth = [(); 96 * 16]; // zero bytes
/// let mut r = Renderer::<Rgb565, NoDepth>::new(vp, Size::new(96, 16), &mut color, &mut depth).unwrap();
/// let mut fb = fixel::host::FrameBuffer::<Rgb565>::new(96, 96);
/// let fs = ConstantColor(Rgb565::WHITE);
/// r.render(&mut fb, |tile| tile.draw_source(&sorted, &fs, &RenderState::default())).unwrap();
/// assert_eq!(r.stats().triangles_in, 6 * s.sorted); // every band visits every entry
/// # }
/// ```
pub struct SortedMesh<'s, 'e, Src> {
    src: &'s Src,
    entries: &'e [SortEntry],
    stats: SortStats,
}

impl<Src> core::fmt::Debug for SortedMesh<'_, '_, Src> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SortedMesh")
            .field("entries", &self.entries.len())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl<'s, 'e, Src> SortedMesh<'s, 'e, Src> {
    /// Sorts the triangles of `src` that can draw with face culling `cull` into `entries`,
    /// farthest first by `key`.
    ///
    /// Draw the result with the same cull mode (or one that keeps fewer faces): the faces
    /// `cull` removes have no entry.
    ///
    /// Fails with [`DrawError::CacheTooSmall`] when `entries` is shorter than the number of
    /// triangles that can draw (`needed`), or when `src` has `2^32` triangles or more; the
    /// entries' contents are then unspecified.
    pub fn sort<const N: usize>(
        vp: &Viewport,
        src: &'s Src,
        cull: CullMode,
        key: DepthKey,
        entries: &'e mut [SortEntry],
    ) -> Result<Self, DrawError>
    where
        Src: VertexSource<N>,
    {
        let n = src.triangle_count();
        if n > u32::MAX as usize {
            return Err(DrawError::CacheTooSmall {
                needed: n,
                capacity: entries.len().min(u32::MAX as usize),
            });
        }
        let mut stats = SortStats {
            triangles: n as u32,
            ..SortStats::default()
        };
        let mut kept = 0usize;
        for t in 0..n {
            match classify::<N, Src>(vp, src, t, cull, key) {
                Class::Keep(k) => {
                    if let Some(e) = entries.get_mut(kept) {
                        *e = SortEntry::new(k, t as u32);
                    }
                    kept += 1;
                }
                Class::Culled => stats.culled += 1,
                Class::Outside => stats.outside += 1,
            }
        }
        if kept > entries.len() {
            return Err(DrawError::CacheTooSmall {
                needed: kept,
                capacity: entries.len(),
            });
        }
        let entries = &mut entries[..kept];
        entries.sort_unstable();
        stats.sorted = kept as u32;
        Ok(SortedMesh {
            src,
            entries,
            stats,
        })
    }

    /// The sorted entries, in draw order (farthest first).
    pub fn entries(&self) -> &[SortEntry] {
        self.entries
    }

    /// What the sort pass did.
    pub fn stats(&self) -> SortStats {
        self.stats
    }

    /// The source being sorted.
    pub fn source(&self) -> &'s Src {
        self.src
    }
}

/// What the sort pass decided for one triangle.
enum Class {
    Keep(u32),
    Culled,
    Outside,
}

/// The front of primitive assembly for triangle `t` of `src`, and its key.
fn classify<const N: usize, Src: VertexSource<N>>(
    vp: &Viewport,
    src: &Src,
    t: usize,
    cull: CullMode,
    key: DepthKey,
) -> Class {
    let Some([i0, i1, i2]) = src.triangle(t) else {
        return Class::Outside;
    };
    let (Some(a), Some(b), Some(c)) = (
        src.clip_vertex(i0),
        src.clip_vertex(i1),
        src.clip_vertex(i2),
    ) else {
        return Class::Outside;
    };
    let oc = [&a, &b, &c].map(|v| vp.outcode(&v.position).0);
    let p = [a.position_bits(), b.position_bits(), c.position_bits()];
    if oc[0] & oc[1] & oc[2] & Outcode::REJECT != 0 {
        return Class::Outside;
    }
    let depths = if (oc[0] | oc[1] | oc[2]) & Outcode::MUST_CLIP == 0 {
        // Positions only: the varyings play no part in coverage, culling or depth.
        let s = [a, b, c].map(|v| {
            vp.project(&ClipVertex::<0> {
                position: v.position,
                varyings: [],
            })
        });
        match coarse(vp, [&s[0], &s[1], &s[2]]) {
            None => return Class::Outside,
            Some((front, _, _)) => {
                let culled = match cull {
                    CullMode::None => false,
                    CullMode::Back => !front,
                    CullMode::Front => front,
                };
                if culled {
                    return Class::Culled;
                }
            }
        }
        s.map(|v| v.depth)
    } else {
        p.map(clip_depth)
    };
    Class::Keep(match key {
        DepthKey::Centroid => ((depths[0] as u64 + depths[1] as u64 + depths[2] as u64) / 3) as u32,
        DepthKey::Farthest => depths[0].max(depths[1]).max(depths[2]),
        DepthKey::CentroidW => {
            // The mean w in Q16.16 (floor), saturated to i32, as an order-preserving u32.
            let sum = p[0][3] as i128 + p[1][3] as i128 + p[2][3] as i128;
            let mean = (sum.div_euclid(3) >> 16).clamp(i32::MIN as i128, i32::MAX as i128);
            (mean as i32 as u32) ^ (1 << 31)
        }
    })
}

/// Window depth (Q0.32) of a clip position that may need clipping, clamped to the view
/// volume's depth range (bounds in the module docs).
fn clip_depth(p: [i64; 4]) -> u32 {
    // Components below 2^63: z + w < 2^64 and (z + w)·2^31 < 2^95 in i128.
    let (z, w) = (p[2] as i128, p[3] as i128);
    if w <= 0 || z <= -w {
        0
    } else if z >= w {
        u32::MAX
    } else {
        (((z + w) << 31) / w) as u32
    }
}

/// The inner source's vertices; its triangles in sorted order.
impl<const N: usize, Src: VertexSource<N>> TriangleOrder<N> for SortedMesh<'_, '_, Src> {
    type Inner = Src;
    #[inline(always)]
    fn inner(&self) -> &Src {
        self.src
    }
    fn triangle_count(&self) -> usize {
        self.entries.len()
    }
    #[inline(always)]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.src.triangle(self.entries.get(t)?.triangle() as usize)
    }
    #[inline(always)]
    fn triangle_range(&self, _: i32, _: i32, _: CullMode) -> Range<usize> {
        // The source's range is in its own index order, not in sorted order; skipping by
        // `skips` alone is always correct (a triangle outside that range draws nothing).
        0..self.entries.len()
    }
    /// The source's `skips` for the entry's triangle: over a
    /// [`crate::pipeline::BinnedMesh`], each band skips the sorted triangles that cannot
    /// reach it before fetching a vertex.
    #[inline(always)]
    fn skips(&self, t: usize, y0: i32, y1: i32, cull: CullMode) -> bool {
        match self.entries.get(t) {
            Some(e) => self.src.skips(e.triangle() as usize, y0, y1, cull),
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_order_is_key_descending_then_index_ascending() {
        let mut e = [
            SortEntry::new(5, 3),
            SortEntry::new(9, 7),
            SortEntry::new(5, 1),
            SortEntry::new(u32::MAX, u32::MAX),
            SortEntry::new(0, 0),
        ];
        e.sort_unstable();
        let got: [(u32, u32); 5] = e.map(|e| (e.key(), e.triangle()));
        assert_eq!(got, [(u32::MAX, u32::MAX), (9, 7), (5, 1), (5, 3), (0, 0)]);
    }

    #[test]
    fn clip_depth_limits() {
        let one = 1i64 << 32;
        assert_eq!(clip_depth([0, 0, -one, one]), 0); // near plane
        assert_eq!(clip_depth([0, 0, -2 * one, one]), 0); // in front of it
        assert_eq!(clip_depth([0, 0, 5, -one]), 0); // behind the eye
        assert_eq!(clip_depth([0, 0, 0, 0]), 0);
        assert_eq!(clip_depth([0, 0, one, one]), u32::MAX); // far plane
        assert_eq!(clip_depth([0, 0, 0, one]), 1 << 31); // z = 0: half way
                                                         // Next to the far and near planes: z + w = 2w - 1 and 1 with w = 2^31 - 1.
        let w = i32::MAX as i64;
        assert_eq!(clip_depth([0, 0, w - 1, w]), u32::MAX - 1);
        assert_eq!(clip_depth([0, 0, 1 - w, w]), 1);
        // The largest components: the numerator is below 2^95.
        let w = i64::MAX;
        assert_eq!(clip_depth([0, 0, w - 1, w]), u32::MAX);
        assert_eq!(clip_depth([0, 0, 1 - w, w]), 0);
    }
}
