//! Back-face culling, triangle setup and rasterization with integer edge functions.
//!
//! **Input:** three [`ScreenVertex`]es (snapped, inside the guard band: `|X|, |Y| < 2^23` half
//! sub-pixel units). **Output:** fragments at the covered pixel centres of one tile, each
//! depth-tested against the tile's z-buffer, shaded by the fragment shader and written.
//!
//! # Culling
//!
//! The signed area `A = (x1-x0)(y2-y0) - (x2-x0)(y1-y0)` is computed on the *snapped*
//! integers (`|A| < 2^49`, `i64`), so culling and coverage can never disagree. Screen `y`
//! points down, so a triangle that is counter-clockwise in NDC (front-facing) has `A < 0`.
//! `A == 0` (zero area after snapping: coincident or collinear vertices) draws nothing.
//! Front-facing triangles get `v1` and `v2` swapped so that `A > 0` from here on.
//!
//! # Edge functions and the fill rule
//!
//! For the edge `a → b`, `E(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)`, positive
//! inside. A pixel is covered when its centre has `E > 0` for all three edges, or `E = 0` on
//! an edge that is *top* (`dy = 0, dx > 0`) or *left* (`dy < 0`): the top-left rule, so a pixel
//! centre on an edge shared by two triangles is drawn by exactly one of them. It is applied as
//! a bias: non-top-left edges use `E - 1` (all `E` are multiples of 4, so `E - 1 >= 0`
//! exactly when `E > 0`), and a centre is covered when all three biased values are `>= 0`.
//!
//! **No overflow.** With `|X|, |Y| < 2^23`: coordinate differences are below `2^24`, each
//! product below `2^48`, so `E` at any pixel centre of the bounding box is below `2^49` and
//! the per-pixel steps `-dy·2^(s+1)`, `dx·2^(s+1)` below `2^33`: `i64` always suffices.
//! When the bounding box is smaller than `2^15` units in both directions (under 64 pixels at 8
//! sub-pixel bits), `|E| < 2·2^15·2^15 = 2^31` at every centre of the box and steps are below
//! `2^24`: those triangles (nearly all of a typical mesh) run with `i32` edge functions,
//! formed directly in `i32` from the snapped vertices. The rasterizer forms `E` exactly at the
//! first centre of the tile-clipped box and steps it by rows; stepping past the last row uses
//! wrapping adds, which cannot panic and whose result is never used.
//!
//! **Spans.** On a row, each biased edge value is affine in `x`, so its inside set is a
//! half-line: an edge failing at the row's first pixel with `ex <= 0` fails on the whole row;
//! one failing with `ex > 0` starts passing `ceil(-e / ex)` pixels later; one passing with
//! `ex < 0` keeps passing for `floor(e / -ex) + 1` pixels. The covered span is the
//! intersection of the three, found with three divisions per row (`UDIV` on a Cortex-M4; a
//! 12-step loop where there is no divider, and for the rare `i64` rows, since the result is
//! capped at the row length, at most 4096): the same pixels a test of every centre finds, and
//! the pixel loops never test coverage. For shaders that never discard
//! ([`FragmentShader::MAY_DISCARD`]) a span's depths are tested (and written) first, up to the
//! first fragment that fails, and that run is then shaded by
//! [`FragmentShader::shade_span`]; the rest of the span, if any, goes through the general
//! per-pixel loop. Pixels of a span are distinct, so the order of the writes does not matter.
//!
//! # Plane equations (depth and varyings)
//!
//! Each lane (depth, and every varying) is an affine function of the pixel position:
//! `a(p) = a0 + gx·(p.x - x0) + gy·(p.y - y0)` with
//! `gx = ((a1-a0)(y2-y0) - (a2-a0)(y1-y0)) / A`, `gy = ((a2-a0)(x1-x0) - (a1-a0)(x2-x0)) / A`.
//!
//! - Lane values are below `2^38` in magnitude (depth: [`crate::pipeline::depth`]; varyings: `2^30`),
//!   so the numerators are below `2^38·2^24·2 = 2^63`: `i64`.
//! - `1/A` is one reciprocal per triangle, `R = floor(2^Q / A)` with `Q = 63` when
//!   `A < 2^31` and `Q = 94` otherwise (rare), so `R < 2^64` and its relative error is below
//!   `2^-32` in both cases. Both are exact integer quotients computed without a 64- or 128-bit
//!   division routine ([`crate::math`]: `recip63`, `recip94`).
//! - `G = num·R >> (Q - 32)` is the gradient with 32 extra fraction bits (`|num·R| < 2^127`).
//!   The same `R` scales both gradients, so its error scales `a(p) - a0` as a whole: at a
//!   covered pixel the error it causes is below `2^-32·|a1 - a0|`-ish, i.e. at most 1 lane unit.
//! - The lane at the bounding-box origin and the per-pixel steps are `round(G·Δ / 2^32)`
//!   (`|G·Δ| < 2^95·2^24 = 2^119`, no overflow), then truncated to the lane width. Every pixel's
//!   value is `C + i·Sx + j·Sy` with wrapping integer arithmetic: an exact function of the pixel
//!   position, so it is the same whatever tile or row the rasterizer starts from (tile
//!   invariance), and at a covered pixel it differs from the true plane by at most
//!   `(i + j)/2 + 2` lane units (`< 2^14` for any admitted triangle). Pixels outside the
//!   triangle may wrap; they are never shaded.
//! - **32-bit lanes without `i128`.** Depth16 lanes and the varyings are 32 bits wide, so
//!   only `C, Sx, Sy mod 2^32` matter. The low `32 + k` bits of a sum or product depend only
//!   on the low `32 + k` bits of its operands, so `G mod 2^64` (bits `Q - 32 .. Q + 32` of the
//!   exact 128-bit product `num·R`, from four `32 x 32 -> 64` multiplies) and wrapping `u64`
//!   arithmetic give bits `32..64` of `G·Δ + 2^31` exactly: the same bits as the `i128`
//!   formulas above, which wider lanes ([`crate::pipeline::Depth32`]) still use.

use crate::pipeline::DepthFormat;

use crate::math::{
    div_capped, mul_shr_wrapping, recip63, recip63_restoring, recip94, Scalar, SOFT_DIVIDE,
};
use crate::pipeline::depth::DepthCompare;
use crate::pipeline::viewport::ScreenVertex;
use crate::pipeline::FragmentShader;
use crate::pipeline::Viewport;

/// Which faces are discarded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CullMode {
    /// Draw both faces.
    None,
    /// Discard back faces (clockwise in NDC), the default.
    #[default]
    Back,
    /// Discard front faces (counter-clockwise in NDC).
    Front,
}

/// An edge-function integer: `i32` for small triangles, `i64` for the rest.
pub(crate) trait EdgeInt: Copy {
    /// `a · b`, exact for the products the module docs bound.
    fn mul(a: i32, b: i32) -> Self;
    /// `self + d` (wrapping: only values past the last visited row may wrap, never used).
    fn step(self, d: Self) -> Self;
    /// `self - 1` when `bias`.
    fn bias(self, bias: bool) -> Self;
    /// `self < 0`.
    fn is_neg(self) -> bool;
    /// `self > 0`.
    fn is_pos(self) -> bool;
    /// `min(ceil(-e / d), n)` for `e < 0 < d`: pixels from the row start to the first one
    /// inside the edge.
    fn rise(e: Self, d: Self, n: i32) -> i32;
    /// `min(floor(e / -d) + 1, n)` for `e >= 0 > d`: pixels from the row start that are
    /// inside the edge.
    fn fall(e: Self, d: Self, n: i32) -> i32;
}

impl EdgeInt for i32 {
    #[inline(always)]
    fn mul(a: i32, b: i32) -> Self {
        a.wrapping_mul(b)
    }
    #[inline(always)]
    fn step(self, d: Self) -> Self {
        self.wrapping_add(d)
    }
    #[inline(always)]
    fn bias(self, bias: bool) -> Self {
        self.wrapping_sub(bias as i32)
    }
    #[inline(always)]
    fn is_neg(self) -> bool {
        self < 0
    }
    #[inline(always)]
    fn is_pos(self) -> bool {
        self > 0
    }
    #[inline(always)]
    fn rise(e: Self, d: Self, n: i32) -> i32 {
        // -e <= 2^31 and d < 2^24: the numerator is below 2^32 as u32.
        let a = (e.wrapping_neg() as u32).wrapping_add(d as u32 - 1);
        div_capped(a, d as u32, n as u32) as i32
    }
    #[inline(always)]
    fn fall(e: Self, d: Self, n: i32) -> i32 {
        // min(q + 1, n) = min(q, n - 1) + 1, n >= 1.
        div_capped(e as u32, d.wrapping_neg() as u32, n as u32 - 1) as i32 + 1
    }
}

impl EdgeInt for i64 {
    #[inline(always)]
    fn mul(a: i32, b: i32) -> Self {
        a as i64 * b as i64
    }
    #[inline(always)]
    fn step(self, d: Self) -> Self {
        self.wrapping_add(d)
    }
    #[inline(always)]
    fn bias(self, bias: bool) -> Self {
        self - bias as i64
    }
    #[inline(always)]
    fn is_neg(self) -> bool {
        self < 0
    }
    #[inline(always)]
    fn is_pos(self) -> bool {
        self > 0
    }
    #[inline(always)]
    fn rise(e: Self, d: Self, n: i32) -> i32 {
        // ceil(-e / d) = floor((-e - 1) / d) + 1; |e| < 2^49 and d < 2^34.
        div_below((e.wrapping_neg() - 1) as u64, d as u64, n as u32) as i32 + 1
    }
    #[inline(always)]
    fn fall(e: Self, d: Self, n: i32) -> i32 {
        div_below(e as u64, d.wrapping_neg() as u64, n as u32) as i32 + 1
    }
}

/// `min(floor(a / d), n - 1)` for `d > 0`, `1 <= n <= 4096` and `a < 2^50`: a quotient of at
/// most 12 bits, by restoring division (`d·2^12 < 2^46`), so that the rare `i64` rows of large
/// triangles need no 64-bit division routine (and none of its stack on the Cortex-M0).
#[inline(always)]
fn div_below(a: u64, d: u64, n: u32) -> u32 {
    if a >= d * (n as u64 - 1) {
        return n - 1;
    }
    // Now the quotient is below n - 1 < 2^12.
    let (mut r, mut q) = (a, 0u32);
    let mut k = 12;
    while k > 0 {
        k -= 1;
        if r >= d << k {
            r -= d << k;
            q |= 1 << k;
        }
    }
    q
}

/// A set-up triangle: its snapped vertices (ordered so that the signed area is positive), its
/// pixel bounding box (clamped to the screen, non-empty) and its lane planes at the box's
/// first pixel centre with their per-pixel steps.
///
/// Built only by [`setup`], which guarantees the ranges the rasterizer's proofs need; the edge
/// functions are formed by [`rasterize`] directly in the integer width `small` selects.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Triangle<L, const N: usize> {
    // The box in `i16` (screens are at most 4096 pixels): this struct is on the stack of every
    // triangle being drawn.
    x0: i16,
    y0: i16,
    x1: i16,
    y1: i16,
    /// Vertex positions in half sub-pixel units.
    vx: [i32; 3],
    vy: [i32; 3],
    /// `s + 1`: one pixel is `2^sh` half sub-pixel units.
    sh: u8,
    /// The bounding box of the vertices is under `2^15` units in both directions, so that
    /// `i32` edge functions are exact (module docs).
    pub small: bool,
    z: L,
    zx: L,
    zy: L,
    v: [i32; N],
    vx_: [i32; N],
    vy_: [i32; N],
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
    fn plane32(&self, a0: i64, a1: i64, a2: i64, shift: u32) -> (u32, u32, u32) {
        let (nx, ny) = self.numerators(a0, a1, a2);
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
            let (z, zx, zy) = self.plane32(a0, a1, a2, shift);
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
            let (c0, sx, sy) = self.plane32(
                a.varyings[i] as i64,
                b.varyings[i] as i64,
                c.varyings[i] as i64,
                shift,
            );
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

/// What triangle bins need, exactly as [`setup`] decides it: whether the triangle is
/// front-facing and its pixel rows `y0..y1`, or `None` when it has zero area after snapping or
/// covers no pixel row of the screen (then setup reports it degenerate or empty; one that
/// covers rows but no column is kept, and setup finds it empty).
#[inline(always)]
pub(crate) fn coarse<const N: usize>(
    vp: &Viewport,
    [a, b, c]: [&ScreenVertex<N>; 3],
) -> Option<(bool, i32, i32)> {
    let area = (b.x as i64 - a.x as i64) * (c.y as i64 - a.y as i64)
        - (c.x as i64 - a.x as i64) * (b.y as i64 - a.y as i64);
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
        (b.x as i64 - a.x as i64) * (c.y as i64 - a.y as i64)
            - (c.x as i64 - a.x as i64) * (b.y as i64 - a.y as i64)
    };
    if area == 0 {
        return Setup::Degenerate;
    }
    let front = area < 0;
    match cull {
        CullMode::Back if !front => return Setup::Culled,
        CullMode::Front if front => return Setup::Culled,
        _ => {}
    }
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

/// The part of a tile's buffers that the rasterizer writes: a window of the screen.
pub(crate) struct TileView<'a, C, S> {
    pub color: &'a mut [C],
    pub depth: &'a mut [S],
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

/// Counters the rasterizer adds to.
#[derive(Default, Clone, Copy)]
pub(crate) struct RasterCounts {
    pub tested: u32,
    pub passed: u32,
}

/// One edge's constraint on the covered pixels of a row: `[lo, hi)` are offsets from the row's
/// first pixel `xs`, `e` the edge value at the centre of `xs`, `ex` its step, `n` the row
/// length. Returns `false` when the edge excludes the whole row.
///
/// The edge is affine in `x`, so its inside set on the row is a half-line: failing at `xs`
/// with `ex <= 0`, it fails on the whole row; failing with `ex > 0`, it starts passing
/// `ceil(-e / ex)` pixels later; passing with `ex < 0`, it keeps passing for
/// `floor(e / -ex) + 1` pixels (a horizontal edge, `ex = 0`, passes or fails a whole row).
/// The covered span is the intersection of the three: exact integer arithmetic, the same
/// pixels a test of every centre finds, at a cost per row instead of per pixel.
#[inline(always)]
fn clip_span<E: EdgeInt>(e: E, ex: E, n: i32, lo: &mut i32, hi: &mut i32) -> bool {
    if e.is_neg() {
        if !ex.is_pos() {
            return false;
        }
        *lo = (*lo).max(E::rise(e, ex, n));
    } else if ex.is_neg() {
        *hi = (*hi).min(E::fall(e, ex, n));
    }
    true
}

/// The edge `a -> b` of a set-up triangle at the centre `(ox, oy)`, with its steps per pixel:
/// `E = (b.x - a.x)(oy - a.y) - (b.y - a.y)(ox - a.x)`, minus 1 unless the edge is top-left
/// (module docs), and `E(x + 1) - E(x)`, `E(y + 1) - E(y)`.
#[inline(always)]
fn edge<E: EdgeInt>(a: (i32, i32), b: (i32, i32), ox: i32, oy: i32, sh: u32) -> [E; 3] {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let top_left = dy < 0 || (dy == 0 && dx > 0);
    let e = E::mul(dx, oy - a.1)
        .step(E::mul(-dy, ox - a.0))
        .bias(!top_left);
    [e, E::mul(-dy, 1 << sh), E::mul(dx, 1 << sh)]
}

/// The lanes as [`Scalar`]s, unrolled like [`lanes_add`] (`map` is a loop through memory at
/// opt-level "s").
#[inline(always)]
fn scalars<const N: usize>(v: [i32; N]) -> [Scalar; N] {
    let mut out = [Scalar::ZERO; N];
    macro_rules! lane {
        ($i:literal) => {
            if let (Some(o), Some(x)) = (out.get_mut($i), v.get($i)) {
                *o = Scalar::from_bits(*x);
            }
        };
    }
    lane!(0);
    lane!(1);
    lane!(2);
    lane!(3);
    for i in 4..N {
        out[i] = Scalar::from_bits(v[i]);
    }
    out
}

/// `v += d` lane by lane, wrapping.
///
/// The first four lanes are written out (with `N` a constant, the `get`s fold away and the
/// lanes stay in registers even where the optimizer does not unroll loops, as at opt-level
/// "s" in the firmware); the loop covers lanes beyond four.
#[inline(always)]
fn lanes_add<const N: usize>(v: &mut [i32; N], d: &[i32; N]) {
    macro_rules! lane {
        ($i:literal) => {
            if let (Some(a), Some(b)) = (v.get_mut($i), d.get($i)) {
                *a = a.wrapping_add(*b);
            }
        };
    }
    lane!(0);
    lane!(1);
    lane!(2);
    lane!(3);
    for i in 4..N {
        v[i] = v[i].wrapping_add(d[i]);
    }
}

/// `v += d·k` lane by lane, wrapping (unrolled like [`lanes_add`]).
#[inline(always)]
fn lanes_mul_add<const N: usize>(v: &mut [i32; N], d: &[i32; N], k: i32) {
    macro_rules! lane {
        ($i:literal) => {
            if let (Some(a), Some(b)) = (v.get_mut($i), d.get($i)) {
                *a = a.wrapping_add(b.wrapping_mul(k));
            }
        };
    }
    lane!(0);
    lane!(1);
    lane!(2);
    lane!(3);
    for i in 4..N {
        v[i] = v[i].wrapping_add(d[i].wrapping_mul(k));
    }
}

/// The per-pixel loop over one covered span (lanes, a shader that may discard): depth test,
/// shading, writes; returns the number of fragments written. `z` and `v` are the lanes at the
/// first pixel, `zx` and `vx` their steps.
///
/// Out of line: the row loop's state (edge functions, row-start lanes and their steps) then
/// stays in the caller's frame, and this loop has the registers to itself.
#[inline(never)]
fn span<D, T, const WRITE: bool, const N: usize, C, F>(
    cs: &mut [C],
    ds: &mut [D::Stored],
    z: D::Lane,
    zx: D::Lane,
    v: [i32; N],
    vx: &[i32; N],
    fs: &F,
) -> u32
where
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    span_general::<D, T, WRITE, N, C, F>(cs, ds, z, zx, v, vx, fs)
}

/// Depth-tests (and writes, if `WRITE`) the span's pixels up to the first that fails; returns
/// how many passed.
#[inline(never)]
fn depth_run<D, T, const WRITE: bool>(ds: &mut [D::Stored], mut z: D::Lane, zx: D::Lane) -> usize
where
    D: DepthFormat,
    T: DepthCompare,
{
    let mut run = 0;
    for d in ds.iter_mut() {
        let zs = D::store(z);
        if !T::pass(zs, *d) {
            break;
        }
        if WRITE {
            *d = zs;
        }
        z = D::add(z, zx);
        run += 1;
    }
    run
}

/// The rest of a span after [`depth_run`] stopped at pixel `run` (which failed the depth
/// test): the general loop from the pixel after it. Rare in a mesh drawn front to back.
#[cold]
#[inline(never)]
fn span_rest<D, T, const WRITE: bool, const N: usize, C, F>(
    cs: &mut [C],
    ds: &mut [D::Stored],
    run: usize,
    z: D::Lane,
    mut v: [i32; N],
    t: &Triangle<D::Lane, N>,
    fs: &F,
) -> u32
where
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    let k = run as i32 + 1;
    lanes_mul_add(&mut v, &t.vx_, k);
    let (Some(cs), Some(ds)) = (cs.get_mut(run + 1..), ds.get_mut(run + 1..)) else {
        return 0;
    };
    span_general::<D, T, WRITE, N, C, F>(cs, ds, D::mul_add(z, t.zx, k), t.zx, v, &t.vx_, fs)
}

/// Shades a run of pixels that all passed the depth test (for shaders that never discard) with
/// [`FragmentShader::shade_span`]. Out of line: a loop of its own, with the lanes, their
/// steps, the colour pointer and the shader's tables in registers.
#[inline(never)]
fn shade_run<const N: usize, C, F>(cs: &mut [C], v: [i32; N], vx: &[i32; N], fs: &F)
where
    F: FragmentShader<N, C>,
{
    fs.shade_span(cs, scalars(v), scalars(*vx));
}

/// The colour of one fragment: [`FragmentShader::shade`], or
/// [`FragmentShader::shade_over`] the pixel's colour for shaders that blend (a compile-time
/// choice).
#[inline(always)]
fn fragment<const N: usize, C, F>(fs: &F, v: &[i32; N], dst: &C) -> Option<C>
where
    F: FragmentShader<N, C>,
{
    if F::READS_TARGET {
        fs.shade_over(&scalars(*v), dst)
    } else {
        fs.shade(&scalars(*v))
    }
}

/// [`span`] as one plain loop (for spans without lanes, inlined into the row loop).
#[inline(always)]
fn span_simple<D, T, const WRITE: bool, const N: usize, C, F>(
    cs: &mut [C],
    ds: &mut [D::Stored],
    mut z: D::Lane,
    zx: D::Lane,
    mut v: [i32; N],
    vx: &[i32; N],
    fs: &F,
) -> u32
where
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    let mut written = 0u32;
    for (c, d) in cs.iter_mut().zip(ds.iter_mut()) {
        let zs = D::store(z);
        if T::pass(zs, *d) {
            if let Some(col) = fragment(fs, &v, c) {
                *c = col;
                if WRITE {
                    *d = zs;
                }
                written += 1;
            }
        }
        z = D::add(z, zx);
        lanes_add(&mut v, vx);
    }
    written
}

/// [`span`] for shaders that may discard: depth test, shading and writes per pixel.
#[inline(always)]
fn span_general<D, T, const WRITE: bool, const N: usize, C, F>(
    cs: &mut [C],
    ds: &mut [D::Stored],
    mut z: D::Lane,
    zx: D::Lane,
    mut v: [i32; N],
    vx: &[i32; N],
    fs: &F,
) -> u32
where
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    let vx = *vx;
    let n = cs.len().min(ds.len());
    let mut pixels = cs.iter_mut().zip(ds.iter_mut());
    // While every fragment passes (the common case), the count is the position: this loop
    // keeps no counter. From the first fragment that fails the depth test or is discarded,
    // the second loop counts those.
    loop {
        let Some((c, d)) = pixels.next() else {
            return n as u32;
        };
        let zs = D::store(z);
        if !T::pass(zs, *d) {
            break;
        }
        let Some(col) = fragment(fs, &v, c) else {
            break;
        };
        *c = col;
        if WRITE {
            *d = zs;
        }
        z = D::add(z, zx);
        lanes_add(&mut v, &vx);
    }
    // The fragment that left the loop above was dropped; step past it.
    let mut dropped = 1u32;
    z = D::add(z, zx);
    lanes_add(&mut v, &vx);
    for (c, d) in pixels {
        let zs = D::store(z);
        if T::pass(zs, *d) {
            if let Some(col) = fragment(fs, &v, c) {
                *c = col;
                if WRITE {
                    *d = zs;
                }
            } else {
                dropped += 1;
            }
        } else {
            dropped += 1;
        }
        z = D::add(z, zx);
        lanes_add(&mut v, &vx);
    }
    n as u32 - dropped
}

/// Rasterizes `t` into the tile: coverage, depth test (`T`, write when `WRITE`), shading.
///
/// Edge functions are formed once at the tile-clipped box's first centre, in `E` (`i32` when
/// [`Triangle::small`], module docs), and stepped per row; each row's covered span comes from
/// [`clip_span`], so the per-pixel loop only tests depth, shades and steps the lanes.
#[inline(never)]
pub(crate) fn rasterize<E, D, T, const WRITE: bool, const N: usize, C, F>(
    t: &Triangle<D::Lane, N>,
    tile: &mut TileView<'_, C, D::Stored>,
    fs: &F,
    counts: &mut RasterCounts,
) where
    E: EdgeInt,
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    let (x0, y0) = (t.x0 as i32, t.y0 as i32);
    let xs = x0.max(tile.x0);
    let xe = (t.x1 as i32).min(tile.x1);
    let ys = y0.max(tile.y0);
    let ye = (t.y1 as i32).min(tile.y1);
    if xs >= xe || ys >= ye {
        return;
    }
    let n = xe - xs;
    let stride = (tile.x1 - tile.x0) as usize;
    let (kx, ky) = (xs - x0, ys - y0);
    // Row-start values (at x = xs) of the lanes.
    let mut zr = D::mul_add(D::mul_add(t.z, t.zx, kx), t.zy, ky);
    let mut vr = t.v;
    lanes_mul_add(&mut vr, &t.vx_, kx);
    lanes_mul_add(&mut vr, &t.vy_, ky);
    // Edge functions at the centre of (xs, ys), which is inside the vertices' bounding box.
    let sh = t.sh as u32;
    let half = 1i32 << (sh - 1);
    let (ox, oy) = ((xs << sh) + half, (ys << sh) + half);
    let (a, b, c) = ((t.vx[0], t.vy[0]), (t.vx[1], t.vy[1]), (t.vx[2], t.vy[2]));
    let [mut e0, ex0, ey0] = edge::<E>(b, c, ox, oy, sh);
    let [mut e1, ex1, ey1] = edge::<E>(c, a, ox, oy, sh);
    let [mut e2, ex2, ey2] = edge::<E>(a, b, ox, oy, sh);
    let mut tested = 0u32;
    let mut passed = 0u32;
    let mut row = (ys - tile.y0) as usize * stride + (xs - tile.x0) as usize;
    for _ in ys..ye {
        let (mut lo, mut hi) = (0, n);
        if clip_span(e0, ex0, n, &mut lo, &mut hi)
            && clip_span(e1, ex1, n, &mut lo, &mut hi)
            && clip_span(e2, ex2, n, &mut lo, &mut hi)
            && lo < hi
        {
            tested += (hi - lo) as u32;
            let z = D::mul_add(zr, t.zx, lo);
            let mut v = vr;
            lanes_mul_add(&mut v, &t.vx_, lo);
            let (a, b) = (row + lo as usize, row + hi as usize);
            // The range is inside the tile by construction; `get_mut` keeps a logic error
            // from ever becoming a panic.
            if let (Some(cs), Some(ds)) = (tile.color.get_mut(a..b), tile.depth.get_mut(a..b)) {
                passed += if N == 0 {
                    // No lanes: the loop needs few registers, and a frame fewer matters on the
                    // Cortex-M0.
                    span_simple::<D, T, WRITE, N, C, F>(cs, ds, z, t.zx, v, &t.vx_, fs)
                } else if !F::MAY_DISCARD && !F::READS_TARGET {
                    // Depth first, up to the first fragment that fails the test, then shade
                    // that run: two small loops that keep their values in registers. Pixels
                    // of a span are distinct, so the order of the writes does not matter.
                    let run = depth_run::<D, T, WRITE>(ds, z, t.zx);
                    shade_run::<N, C, F>(&mut cs[..run], v, &t.vx_, fs);
                    if run == cs.len() {
                        run as u32
                    } else {
                        run as u32 + span_rest::<D, T, WRITE, N, C, F>(cs, ds, run, z, v, t, fs)
                    }
                } else {
                    span::<D, T, WRITE, N, C, F>(cs, ds, z, t.zx, v, &t.vx_, fs)
                };
            }
        }
        (e0, e1, e2) = (e0.step(ey0), e1.step(ey1), e2.step(ey2));
        zr = D::add(zr, t.zy);
        lanes_add(&mut vr, &t.vy_);
        row += stride;
    }
    counts.tested = counts.tested.saturating_add(tested);
    counts.passed = counts.passed.saturating_add(passed);
}
