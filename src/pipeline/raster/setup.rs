//! Culling and triangle setup: the signed area, the bounding box, the reciprocal of the
//! area and the lane planes (module docs of [`crate::pipeline::raster`]: "Culling", "Plane
//! equations").

use super::CullMode;
use crate::math::{mul_shr_wrapping, recip63, recip63_restoring, recip94, SOFT_DIVIDE};
use crate::pipeline::viewport::ScreenVertex;
use crate::pipeline::DepthFormat;
use crate::pipeline::Viewport;

/// A set-up triangle: its snapped vertices (ordered so that the signed area is positive), its
/// pixel bounding box (clamped to the screen, non-empty) and its lane planes at the box's
/// first pixel centre with their per-pixel steps.
///
/// Built only by [`setup`], which guarantees the ranges the rasterizer's proofs need; the edge
/// functions are formed by [`rasterize`](super::rasterize) directly in the integer width `small` selects.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Triangle<L, const N: usize> {
    // The box in `i16` (screens are at most 4096 pixels): this struct is on the stack of every
    // triangle being drawn.
    pub(super) x0: i16,
    pub(super) y0: i16,
    pub(super) x1: i16,
    pub(super) y1: i16,
    /// Vertex positions in half sub-pixel units.
    pub(super) vx: [i32; 3],
    pub(super) vy: [i32; 3],
    /// `s + 1`: one pixel is `2^sh` half sub-pixel units.
    pub(super) sh: u8,
    /// The bounding box of the vertices is under `2^15` units in both directions, so that
    /// `i32` edge functions are exact (module docs).
    pub small: bool,
    pub(super) z: L,
    pub(super) zx: L,
    pub(super) zy: L,
    pub(super) v: [i32; N],
    pub(super) vx_: [i32; N],
    pub(super) vy_: [i32; N],
}

impl<L: Copy, const N: usize> Triangle<L, N> {
    /// Storage for [`setup`] to fill (`zero` is any lane value).
    #[inline(always)]
    pub(crate) fn new(zero: L) -> Self {
        Triangle {
            x0: 0,
            y0: 0,
            x1: 0,
            y1: 0,
            vx: [0; 3],
            vy: [0; 3],
            sh: 1,
            small: true,
            z: zero,
            zx: zero,
            zy: zero,
            v: [0; N],
            vx_: [0; N],
            vy_: [0; N],
        }
    }
}

impl<L, const N: usize> Triangle<L, N> {
    /// The pixel box reaches right of column `x1 - 1` or below row `y1 - 1`.
    #[inline(always)]
    pub(crate) fn reaches_past(&self, x1: i32, y1: i32) -> bool {
        self.x1 as i32 > x1 || self.y1 as i32 > y1
    }
}

/// Result of triangle setup.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Setup {
    /// Zero area after snapping.
    Degenerate,
    /// Removed by the cull mode.
    Culled,
    /// Covers no pixel centre of the screen.
    Empty,
    /// The triangle was written and is ready to rasterize.
    Ready,
}

/// What the plane equations of one triangle share (module docs, "Plane equations").
struct Planes {
    /// `v1 - v0` and `v2 - v0`, `|·| < 2^24`.
    dx1: i32,
    dy1: i32,
    dx2: i32,
    dy2: i32,
    /// The bounding box's first pixel centre relative to `v0`, `|·| < 2^24`.
    ox: i32,
    oy: i32,
    /// `R = floor(2^Q / A) < 2^64`.
    recip: u64,
    /// `Q - 32`: 31 or 62.
    shift: u32,
    /// `s + 1`.
    step_shift: u32,
    /// `dy1 - dy2` and `dx2 - dx1` (`|·| < 2^25`), for [`Planes::numerators32`].
    ddy: i32,
    ddx: i32,
}

impl Planes {
    /// `nx, ny`, the numerators of the two gradients (`|·| < 2^63`, module docs).
    #[inline(always)]
    fn numerators(&self, a0: i64, a1: i64, a2: i64) -> (i64, i64) {
        let (d1, d2) = (a1 - a0, a2 - a0);
        let nx = d1 * self.dy2 as i64 - d2 * self.dy1 as i64;
        let ny = d2 * self.dx1 as i64 - d1 * self.dx2 as i64;
        (nx, ny)
    }

    /// [`Planes::numerators`] of `i32` lanes, regrouped by vertex so that every product is
    /// one `i32 x i32 -> i64` multiply: `nx = a0·(dy1 - dy2) + a1·dy2 - a2·dy1`,
    /// `ny = a0·(dx2 - dx1) + a2·dx1 - a1·dx2`. Each product is below `2^31·2^25 = 2^56` in
    /// magnitude and each sum below `2^58`: the same exact integers, whatever the lanes. The
    /// coefficients add up to 0, so lanes offset by a common constant give the same numerators
    /// (32-bit depth lanes in `[0, 2^32)` come here offset by `-2^31`).
    #[inline(always)]
    fn numerators32(&self, a0: i32, a1: i32, a2: i32) -> (i64, i64) {
        let m = |a: i32, b: i32| a as i64 * b as i64;
        let nx = m(a0, self.ddy) + m(a1, self.dy2) - m(a2, self.dy1);
        let ny = m(a0, self.ddx) + m(a2, self.dx1) - m(a1, self.dx2);
        (nx, ny)
    }

    /// `(value at the origin centre, step per pixel in x, step per pixel in y)` modulo `2^32`,
    /// for lanes of at most 32 bits. These are exactly the low 32 bits of [`Planes::plane_wide`]:
    /// the low `32 + k` bits of a sum or product depend only on the low `32 + k` bits of its
    /// operands, so `G mod 2^64` (taken from the 128-bit product by `mul_shr_wrapping`) and
    /// `u64` wrapping arithmetic give bits `32..64` of `G·Δ + 2^31`: no `i128` at all.
    ///
    /// `shift` is [`Planes::shift`]; `setup` passes the constant 31 where it can, so that the
    /// 128-bit product's bits are picked by constant shifts. The step shift `s + 1` (1 to 9)
    /// is applied with 32-bit shifts by [`round_shl_hi`].
    #[inline(always)]
    fn plane32(&self, a0: i64, (nx, ny): (i64, i64), shift: u32) -> (u32, u32, u32) {
        let gx = mul_shr_wrapping(nx, self.recip, shift);
        let gy = mul_shr_wrapping(ny, self.recip, shift);
        let half = 1u64 << 31;
        let at = gx
            .wrapping_mul(self.ox as i64 as u64)
            .wrapping_add(gy.wrapping_mul(self.oy as i64 as u64))
            .wrapping_add(half);
        let c = (a0 as u32).wrapping_add((at >> 32) as u32);
        let sx = round_shl_hi(gx, self.step_shift);
        let sy = round_shl_hi(gy, self.step_shift);
        (c, sx, sy)
    }

    /// All lanes of `t`: depth from `(a0, a1, a2)`, the varyings from the vertices.
    #[inline(always)]
    fn lanes<const N: usize, D: DepthFormat>(
        &self,
        shift: u32,
        v: [&ScreenVertex<N>; 3],
        t: &mut Triangle<D::Lane, N>,
    ) {
        let [a, b, c] = v;
        let (a0, a1, a2) = (
            D::lane_from_q32(a.depth as u64),
            D::lane_from_q32(b.depth as u64),
            D::lane_from_q32(c.depth as u64),
        );
        if core::mem::size_of::<D::Lane>() <= 4 {
            // The lane is at most 32 bits wide and `lane_from_i128` truncates modulo its
            // width, so the low 32 bits of the exact plane decide it.
            // Those lanes are in `[0, 2^32)` (the depth module's table), so `a - 2^31` is an
            // `i32`; the offsets cancel in the numerators, whose three coefficients add up to 0.
            debug_assert!([a0, a1, a2].iter().all(|a| (0..1 << 32).contains(a)));
            let m = |a: i64| (a as u32 ^ 1 << 31) as i32;
            // Where a 64-bit product is a runtime call (ARMv6-M, the cores `SOFT_DIVIDE`
            // names), the four products of `numerators` cost less than the six here.
            let n = if SOFT_DIVIDE {
                self.numerators(a0, a1, a2)
            } else {
                self.numerators32(m(a0), m(a1), m(a2))
            };
            let (z, zx, zy) = self.plane32(a0, n, shift);
            t.z = D::lane_from_i128(z as i128);
            t.zx = D::lane_from_i128(zx as i128);
            t.zy = D::lane_from_i128(zy as i128);
        } else {
            let (z, zx, zy) = self.plane_wide(a0, a1, a2);
            t.z = D::lane_from_i128(z);
            t.zx = D::lane_from_i128(zx);
            t.zy = D::lane_from_i128(zy);
        }
        for i in 0..N {
            let (a0, a1, a2) = (a.varyings[i], b.varyings[i], c.varyings[i]);
            // As for the depth lane above.
            let n = if SOFT_DIVIDE {
                self.numerators(a0 as i64, a1 as i64, a2 as i64)
            } else {
                self.numerators32(a0, a1, a2)
            };
            let (c0, sx, sy) = self.plane32(a0 as i64, n, shift);
            t.v[i] = c0 as i32;
            t.vx_[i] = sx as i32;
            t.vy_[i] = sy as i32;
        }
    }

    /// The same, exact in `i128`, for lanes wider than 32 bits ([`crate::pipeline::Depth32`]).
    /// Out of line: its `i128` temporaries then take stack only on that path.
    #[inline(never)]
    fn plane_wide(&self, a0: i64, a1: i64, a2: i64) -> (i128, i128, i128) {
        let (nx, ny) = self.numerators(a0, a1, a2);
        let recip = self.recip as i128;
        let shift = self.shift;
        let gx = (nx as i128 * recip) >> shift;
        let gy = (ny as i128 * recip) >> shift;
        let half = 1i128 << 31;
        let c = a0 as i128 + ((gx * self.ox as i128 + gy * self.oy as i128 + half) >> 32);
        let sx = ((gx << self.step_shift) + half) >> 32;
        let sy = ((gy << self.step_shift) + half) >> 32;
        (c, sx, sy)
    }
}

/// Bits `32..64` of `g·2^k + 2^31` for `1 <= k <= 9`, that is `round(g·2^k / 2^32) mod 2^32`,
/// with 32-bit operations: with `g = h·2^32 + l`, they are `(h << k) | (l >> (32 - k))` plus
/// the carry of `(l << k) + 2^31`, which is bit 31 of `l << k`.
#[cfg_attr(
    not(all(target_arch = "arm", not(target_has_atomic = "ptr"))),
    inline(always)
)]
#[cfg_attr(
    all(target_arch = "arm", not(target_has_atomic = "ptr")),
    inline(never)
)]
fn round_shl_hi(g: u64, k: u32) -> u32 {
    debug_assert!((1..=9).contains(&k));
    let (h, l) = ((g >> 32) as u32, g as u32);
    ((h << k) | (l >> (32 - k))).wrapping_add((l << k) >> 31)
}

/// The signed area `(b.x - a.x)(c.y - a.y) - (c.x - a.x)(b.y - a.y)` of snapped vertices
/// (module docs, "Culling"): the differences are below `2^24` in magnitude (`|X|, |Y| < 2^23`),
/// so they are exact in `i32` and each product is one `i32 x i32 -> i64` multiply.
#[inline(always)]
fn signed_area<const N: usize>(
    a: &ScreenVertex<N>,
    b: &ScreenVertex<N>,
    c: &ScreenVertex<N>,
) -> i64 {
    let (dx1, dy1) = (b.x.wrapping_sub(a.x), b.y.wrapping_sub(a.y));
    let (dx2, dy2) = (c.x.wrapping_sub(a.x), c.y.wrapping_sub(a.y));
    dx1 as i64 * dy2 as i64 - dx2 as i64 * dy1 as i64
}

/// What [`setup`] decides from the signed area alone, before anything else: `Some` of
/// [`Setup::Degenerate`] at zero area or [`Setup::Culled`] when `cull` removes the triangle,
/// `None` when setup goes on. A caller can then skip per-triangle work that only a drawn
/// triangle needs (a fragment shader's `prepare`).
#[inline(always)]
pub(crate) fn rejected<const N: usize>(
    cull: CullMode,
    [a, b, c]: [&ScreenVertex<N>; 3],
) -> Option<Setup> {
    // `setup`'s `i32` area of small triangles is this value: the same sign.
    cull_by_area(cull, signed_area(a, b, c))
}

/// Setup's first decision, from the signed area (negative: front-facing): degenerate at zero,
/// culled when `cull` removes that face, `None` when setup goes on.
#[inline(always)]
fn cull_by_area(cull: CullMode, area: i64) -> Option<Setup> {
    let front = area < 0;
    match cull {
        _ if area == 0 => Some(Setup::Degenerate),
        CullMode::Back if !front => Some(Setup::Culled),
        CullMode::Front if front => Some(Setup::Culled),
        _ => None,
    }
}

/// What triangle bins need, exactly as [`setup`] decides it: whether the triangle is
/// front-facing and its pixel rows `y0..y1`, or `None` when it has zero area after snapping or
/// covers no pixel row of the screen (then setup reports it degenerate or empty; one that
/// covers rows but no column is kept, and setup finds it empty).
#[inline(always)]
pub(crate) fn coarse<const N: usize>(
    vp: &Viewport,
    [a, b, c]: [&ScreenVertex<N>; 3],
) -> Option<(bool, i32, i32)> {
    let area = signed_area(a, b, c);
    let s = vp.subpixel().get();
    let (half, step, sh) = (1i32 << s, 1i32 << (s + 1), s + 1);
    let (ymin, ymax) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
    let py0 = ((ymin - half + step - 1) >> sh).max(0);
    let py1 = (((ymax - half) >> sh) + 1).min(vp.height() as i32);
    (area != 0 && py0 < py1).then_some((area < 0, py0, py1))
}

/// Culls and sets up one triangle for rasterization, writing it into `t`.
///
/// Out of line, and writing into caller storage instead of returning the triangle: its
/// temporaries then occupy stack only during setup, not during rasterization (on the
/// Cortex-M0 every byte of stack counts).
#[inline(never)]
pub(crate) fn setup<const N: usize, D: DepthFormat>(
    vp: &Viewport,
    cull: CullMode,
    v: [&ScreenVertex<N>; 3],
    t: &mut Triangle<D::Lane, N>,
) -> Setup {
    let [a, mut b, mut c] = v;
    let (xmin, xmax) = (a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
    let (ymin, ymax) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
    // Below 2^24 (|X|, |Y| < 2^23).
    let small = (xmax - xmin).max(ymax - ymin) < (1 << 15);
    let area = if small {
        // Each product below 2^30 in magnitude, the difference below 2^31.
        ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)) as i64
    } else {
        signed_area(a, b, c)
    };
    if let Some(r) = cull_by_area(cull, area) {
        return r;
    }
    let front = area < 0;
    let area = if front {
        core::mem::swap(&mut b, &mut c);
        -area
    } else {
        area
    };
    let s = vp.subpixel().get();
    let sh = s + 1;
    let half = 1i32 << s;
    let step = 1i32 << sh;
    // First and one-past-last pixel whose centre (2i+1)·2^s lies in [min, max].
    // Arithmetic shifts are floor divisions by the power-of-two step; |min|, |max| < 2^23.
    let px0 = ((xmin - half + step - 1) >> sh).max(0);
    let px1 = (((xmax - half) >> sh) + 1).min(vp.width() as i32);
    let py0 = ((ymin - half + step - 1) >> sh).max(0);
    let py1 = (((ymax - half) >> sh) + 1).min(vp.height() as i32);
    if px0 >= px1 || py0 >= py1 {
        return Setup::Empty;
    }
    let (recip, shift) = if area < (1 << 31) {
        let r = if SOFT_DIVIDE {
            // Keeps the runtime's division (and its stack) off setup's frame on the Cortex-M0.
            recip63_restoring(area as u32)
        } else {
            recip63(area as u32)
        };
        (r, 63 - 32)
    } else {
        (recip94(area as u64), 94 - 32)
    };
    let planes = Planes {
        dx1: b.x - a.x,
        dy1: b.y - a.y,
        dx2: c.x - a.x,
        dy2: c.y - a.y,
        ox: px0 * step + half - a.x,
        oy: py0 * step + half - a.y,
        recip,
        shift,
        step_shift: sh,
        ddy: (b.y - a.y) - (c.y - a.y),
        ddx: (c.x - a.x) - (b.x - a.x),
    };
    (t.x0, t.y0, t.x1, t.y1) = (px0 as i16, py0 as i16, px1 as i16, py1 as i16);
    (t.vx, t.vy) = ([a.x, b.x, c.x], [a.y, b.y, c.y]);
    (t.sh, t.small) = (sh as u8, small);
    if !SOFT_DIVIDE && shift == 31 {
        // The common case with constant shifts (some 300 instructions fewer per triangle on
        // the Cortex-M4). Not on the Cortex-M0: a second copy of the lane arithmetic would
        // add some 50 bytes to this frame, which is on its deepest stack path.
        planes.lanes::<N, D>(31, [a, b, c], t);
    } else {
        planes.lanes::<N, D>(shift, [a, b, c], t);
    }
    Setup::Ready
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The regrouped `i32` numerators are the exact ones, for lanes over the whole `i32` range,
    /// and for 32-bit depth lanes offset by `-2^31`.
    #[test]
    fn regrouped_numerators_are_exact() {
        let mut next = crate::math::xorshift(0x2545_f491_4f6c_dd1du64);
        let edge = [-(1 << 24) + 1, -1, 0, 1, (1 << 24) - 1];
        let lane = [i32::MIN, i32::MIN + 1, -1, 0, 1, i32::MAX];
        for i in 0..100_000 {
            let mut d = || {
                if i % 4 == 0 {
                    edge[next() as usize % edge.len()]
                } else {
                    (next() % (1 << 25)) as i32 - (1 << 24) + 1
                }
            };
            let (dx1, dy1, dx2, dy2) = (d(), d(), d(), d());
            let p = Planes {
                dx1,
                dy1,
                dx2,
                dy2,
                ox: 0,
                oy: 0,
                recip: 1,
                shift: 31,
                step_shift: 1,
                ddy: dy1 - dy2,
                ddx: dx2 - dx1,
            };
            let mut a = || {
                if i % 4 == 1 {
                    lane[next() as usize % lane.len()]
                } else {
                    next() as i32
                }
            };
            let (a0, a1, a2) = (a(), a(), a());
            let want = p.numerators(a0 as i64, a1 as i64, a2 as i64);
            assert_eq!(
                p.numerators32(a0, a1, a2),
                want,
                "{a0} {a1} {a2} {dx1} {dy1} {dx2} {dy2}"
            );
            // The same lanes read as u32 depth lanes in [0, 2^32), offset by -2^31.
            let u = |a: i32| a as u32 as i64;
            let m = |a: i32| (a as u32 ^ 1 << 31) as i32;
            let want = p.numerators(u(a0), u(a1), u(a2));
            assert_eq!(p.numerators32(m(a0), m(a1), m(a2)), want);
        }
    }
}
