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
//! a bias: non-top-left edges start at `E - 1` (all `E` are multiples of 4, so `E - 1 >= 0`
//! exactly when `E > 0`) and the inner test is the sign bit of `E0 | E1 | E2`.
//!
//! **No overflow.** With `|X|, |Y| < 2^23`: coordinate differences are below `2^24`, each
//! product below `2^48`, so `E` at any pixel centre of the bounding box is below `2^49` and
//! the per-pixel steps `-dy·2^(s+1)`, `dx·2^(s+1)` below `2^33`: `i64` always suffices.
//! When the bounding box is smaller than `2^15` units in both directions (under 64 pixels at 8
//! sub-pixel bits), `|E| < 2·2^15·2^15 = 2^31` at every visited centre and steps are below
//! `2^24`: those triangles (nearly all of a typical mesh) run with `i32` edge functions.
//! Stepping one pixel past the last one visited uses wrapping adds, which cannot panic and
//! whose result is never used.
//!
//! # Plane equations (depth and varyings)
//!
//! Each lane (depth, and every varying) is an affine function of the pixel position:
//! `a(p) = a0 + gx·(p.x - x0) + gy·(p.y - y0)` with
//! `gx = ((a1-a0)(y2-y0) - (a2-a0)(y1-y0)) / A`, `gy = ((a2-a0)(x1-x0) - (a1-a0)(x2-x0)) / A`.
//!
//! - Lane values are below `2^38` in magnitude (depth: [`crate::depth`]; varyings: `2^30`),
//!   so the numerators are below `2^38·2^24·2 = 2^63`: `i64`.
//! - `1/A` is one reciprocal per triangle, `R = floor(2^Q / A)` with `Q = 63` when
//!   `A < 2^31` (a `u64` division) and `Q = 94` otherwise (a rare `u128` division), so
//!   `R < 2^64` and its relative error is below `2^-32` in both cases.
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

use crate::depth::{DepthCompare, DepthFormat};
use crate::math::Scalar;
use crate::shader::FragmentShader;
use crate::viewport::{ScreenVertex, Viewport};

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
    fn from_i64(v: i64) -> Self;
    fn step(self, d: Self) -> Self;
    fn step_by(self, d: Self, k: i32) -> Self;
    fn all_non_negative(a: Self, b: Self, c: Self) -> bool;
    fn back(self, d: Self) -> Self;
    fn sign(self) -> i32;
    /// Bit `i` set when edge value `i` is negative.
    fn sign_bits(a: Self, b: Self, c: Self) -> u32;
}

impl EdgeInt for i32 {
    #[inline(always)]
    fn sign_bits(a: Self, b: Self, c: Self) -> u32 {
        ((a as u32 >> 31) | ((b as u32 >> 31) << 1) | ((c as u32 >> 31) << 2)) as u32
    }
    #[inline(always)]
    fn back(self, d: Self) -> Self {
        self.wrapping_sub(d)
    }
    #[inline(always)]
    fn sign(self) -> i32 {
        self.signum() as i32
    }
    #[inline(always)]
    fn from_i64(v: i64) -> Self {
        v as i32
    }
    #[inline(always)]
    fn step(self, d: Self) -> Self {
        self.wrapping_add(d)
    }
    #[inline(always)]
    fn step_by(self, d: Self, k: i32) -> Self {
        self.wrapping_add(d.wrapping_mul(k))
    }
    #[inline(always)]
    fn all_non_negative(a: Self, b: Self, c: Self) -> bool {
        (a | b | c) >= 0
    }
}

impl EdgeInt for i64 {
    #[inline(always)]
    fn sign_bits(a: Self, b: Self, c: Self) -> u32 {
        ((a as u64 >> 63) | ((b as u64 >> 63) << 1) | ((c as u64 >> 63) << 2)) as u32
    }
    #[inline(always)]
    fn back(self, d: Self) -> Self {
        self.wrapping_sub(d)
    }
    #[inline(always)]
    fn sign(self) -> i32 {
        self.signum() as i32
    }
    #[inline(always)]
    fn from_i64(v: i64) -> Self {
        v
    }
    #[inline(always)]
    fn step(self, d: Self) -> Self {
        self.wrapping_add(d)
    }
    #[inline(always)]
    fn step_by(self, d: Self, k: i32) -> Self {
        self.wrapping_add(d.wrapping_mul(k as i64))
    }
    #[inline(always)]
    fn all_non_negative(a: Self, b: Self, c: Self) -> bool {
        (a | b | c) >= 0
    }
}

/// A set-up triangle: pixel bounding box (clamped to the screen, non-empty), edge functions
/// and lane planes at the box's first pixel centre, and their per-pixel steps.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Triangle<L, const N: usize> {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
    /// Edge functions are stored in `i64`; the rasterizer narrows them to `i32` when
    /// [`Setup::Ready`] says the triangle is small (then they fit, see the module docs).
    e: [i64; 3],
    ex: [i64; 3],
    ey: [i64; 3],
    z: L,
    zx: L,
    zy: L,
    v: [i32; N],
    vx: [i32; N],
    vy: [i32; N],
}

/// Result of triangle setup.
pub(crate) enum Setup<const N: usize, D: DepthFormat> {
    /// Zero area after snapping.
    Degenerate,
    /// Removed by the cull mode.
    Culled,
    /// Covers no pixel centre of the screen.
    Empty,
    /// Ready to rasterize; `small` when the bounding box is under `2^15` units, so that
    /// `i32` edge functions suffice.
    Ready {
        /// The set-up triangle.
        tri: Triangle<D::Lane, N>,
        /// Whether `i32` edge functions are exact for it.
        small: bool,
    },
}

struct Planes {
    dx1: i64,
    dy1: i64,
    dx2: i64,
    dy2: i64,
    ox: i64,
    oy: i64,
    recip: i128,
    shift: u32,
    step_shift: u32,
}

impl Planes {
    /// `(value at the origin centre, step per pixel in x, step per pixel in y)`, exact i128.
    /// Out of line so that one lane's `i128` temporaries are live at a time (stack on M0).
    #[inline(never)]
    fn plane(&self, a0: i64, a1: i64, a2: i64) -> (i128, i128, i128) {
        let (d1, d2) = (a1 - a0, a2 - a0);
        let nx = d1 * self.dy2 - d2 * self.dy1;
        let ny = d2 * self.dx1 - d1 * self.dx2;
        let gx = (nx as i128 * self.recip) >> self.shift;
        let gy = (ny as i128 * self.recip) >> self.shift;
        let half = 1i128 << 31;
        let c = a0 as i128 + ((gx * self.ox as i128 + gy * self.oy as i128 + half) >> 32);
        let sx = ((gx << self.step_shift) + half) >> 32;
        let sy = ((gy << self.step_shift) + half) >> 32;
        (c, sx, sy)
    }
}

/// Culls and sets up one triangle for rasterization.
///
/// Out of line: its `i128` temporaries then occupy stack only during setup, not during
/// rasterization (on the Cortex-M0 every byte of stack counts).
#[inline(never)]
pub(crate) fn setup<const N: usize, D: DepthFormat>(
    vp: &Viewport,
    cull: CullMode,
    v: [&ScreenVertex<N>; 3],
) -> Setup<N, D> {
    let [a, mut b, mut c] = v;
    let area = (b.x as i64 - a.x as i64) * (c.y as i64 - a.y as i64)
        - (c.x as i64 - a.x as i64) * (b.y as i64 - a.y as i64);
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
    let half = 1i64 << s;
    let step = 1i64 << (s + 1);
    let xs = [a.x as i64, b.x as i64, c.x as i64];
    let ys = [a.y as i64, b.y as i64, c.y as i64];
    let (xmin, xmax) = (xs[0].min(xs[1]).min(xs[2]), xs[0].max(xs[1]).max(xs[2]));
    let (ymin, ymax) = (ys[0].min(ys[1]).min(ys[2]), ys[0].max(ys[1]).max(ys[2]));
    // First and one-past-last pixel whose centre (2i+1)·2^s lies in [min, max].
    // Arithmetic shifts are floor divisions by the power-of-two step.
    let sh = s + 1;
    let px0 = ((xmin - half + step - 1) >> sh).max(0);
    let px1 = (((xmax - half) >> sh) + 1).min(vp.width() as i64);
    let py0 = ((ymin - half + step - 1) >> sh).max(0);
    let py1 = (((ymax - half) >> sh) + 1).min(vp.height() as i64);
    if px0 >= px1 || py0 >= py1 {
        return Setup::Empty;
    }
    let (ox, oy) = (px0 * step + half, py0 * step + half);

    let mut e = [0i64; 3];
    let mut ex = [0i64; 3];
    let mut ey = [0i64; 3];
    for (k, (p, q)) in [(1usize, 2usize), (2, 0), (0, 1)].into_iter().enumerate() {
        let (dx, dy) = (xs[q] - xs[p], ys[q] - ys[p]);
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        e[k] = dx * (oy - ys[p]) - dy * (ox - xs[p]) - (!top_left) as i64;
        ex[k] = -dy * step;
        ey[k] = dx * step;
    }

    let (recip, shift) = if area < (1 << 31) {
        (((1u64 << 63) / area as u64) as i128, 63 - 32)
    } else {
        (((1u128 << 94) / area as u128) as i128, 94 - 32)
    };
    let planes = Planes {
        dx1: xs[1] - xs[0],
        dy1: ys[1] - ys[0],
        dx2: xs[2] - xs[0],
        dy2: ys[2] - ys[0],
        ox: ox - xs[0],
        oy: oy - ys[0],
        recip,
        shift,
        step_shift: s + 1,
    };
    let (z, zx, zy) = planes.plane(
        D::lane_from_q32(a.depth as u64),
        D::lane_from_q32(b.depth as u64),
        D::lane_from_q32(c.depth as u64),
    );
    let mut v = [0i32; N];
    let mut vx = [0i32; N];
    let mut vy = [0i32; N];
    for i in 0..N {
        let (c0, sx, sy) = planes.plane(
            a.varyings[i] as i64,
            b.varyings[i] as i64,
            c.varyings[i] as i64,
        );
        v[i] = c0 as i32;
        vx[i] = sx as i32;
        vy[i] = sy as i32;
    }
    let dmax = (xmax - xmin).max(ymax - ymin);
    Setup::Ready {
        tri: Triangle {
            x0: px0 as i32,
            y0: py0 as i32,
            x1: px1 as i32,
            y1: py1 as i32,
            e,
            ex,
            ey,
            z: D::lane_from_i128(z),
            zx: D::lane_from_i128(zx),
            zy: D::lane_from_i128(zy),
            v,
            vx,
            vy,
        },
        small: dmax < (1 << 15),
    }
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

/// Rasterizes `t` into the tile: coverage, depth test (`T`, write when `WRITE`), shading.
///
/// Rows are walked with a cursor that starts each row where the previous row's span started
/// and moves towards the span in the direction the failing edges point to, so finding a span
/// costs about as many steps as the span start moves (the triangle's perimeter), not the width
/// of the bounding box. The covered set of a row is an interval (an intersection of three
/// discrete half-planes), so once a failing edge asks for the opposite direction to the one
/// already taken, the row is empty.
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
    let xs = t.x0.max(tile.x0);
    let xe = t.x1.min(tile.x1);
    let ys = t.y0.max(tile.y0);
    let ye = t.y1.min(tile.y1);
    if xs >= xe || ys >= ye {
        return;
    }
    let stride = (tile.x1 - tile.x0) as usize;
    let (kx, ky) = (xs - t.x0, ys - t.y0);
    // Row-start values (at x = xs) of the lanes, and the cursor with its edge values.
    let mut zr = D::mul_add(D::mul_add(t.z, t.zx, kx), t.zy, ky);
    let mut vr = [0i32; N];
    for i in 0..N {
        vr[i] = t.v[i]
            .wrapping_add(t.vx[i].wrapping_mul(kx))
            .wrapping_add(t.vy[i].wrapping_mul(ky));
    }
    let [ex0, ex1, ex2] = t.ex.map(E::from_i64);
    let [ey0, ey1, ey2] = t.ey.map(E::from_i64);
    let mut cx = xs;
    let [mut c0, mut c1, mut c2] = [0usize, 1, 2].map(|i| {
        E::from_i64(t.e[i])
            .step_by(E::from_i64(t.ex[i]), kx)
            .step_by(E::from_i64(t.ey[i]), ky)
    });
    // Edges that, when failing, ask the cursor to move right (E grows with x) or left;
    // a horizontal edge (ex = 0) is in both sets: failing, it empties the row.
    let (mut go_right, mut go_left) = (0u32, 0u32);
    for (i, d) in [ex0, ex1, ex2].into_iter().enumerate() {
        let sg = E::sign(d);
        if sg >= 0 {
            go_left |= (sg == 0) as u32 * (1 << i);
            go_right |= 1 << i;
        }
        if sg <= 0 {
            go_left |= 1 << i;
            go_right |= (sg == 0) as u32 * (1 << i);
        }
    }
    let mut tested = 0u32;
    let mut passed = 0u32;
    for y in ys..ye {
        let (mut x, mut e0, mut e1, mut e2) = (cx, c0, c1, c2);
        let mut dir = 0i32;
        let found = loop {
            if E::all_non_negative(e0, e1, e2) {
                // Started inside, or arrived from either side: walk back to the span start.
                while x > xs {
                    let (p0, p1, p2) = (e0.back(ex0), e1.back(ex1), e2.back(ex2));
                    if !E::all_non_negative(p0, p1, p2) {
                        break;
                    }
                    (e0, e1, e2) = (p0, p1, p2);
                    x -= 1;
                }
                break true;
            }
            // Failing edges, and the directions they ask for (both: the row is empty).
            let neg = E::sign_bits(e0, e1, e2);
            let (r, l) = (neg & go_right != 0, neg & go_left != 0);
            let need = if r == l {
                0
            } else if r {
                1
            } else {
                -1
            };
            if need == 0 || (dir != 0 && need != dir) {
                break false;
            }
            dir = need;
            if need > 0 {
                if x + 1 >= xe {
                    break false;
                }
                (e0, e1, e2) = (e0.step(ex0), e1.step(ex1), e2.step(ex2));
                x += 1;
            } else {
                if x <= xs {
                    break false;
                }
                (e0, e1, e2) = (e0.back(ex0), e1.back(ex1), e2.back(ex2));
                x -= 1;
            }
        };
        (cx, c0, c1, c2) = (x, e0, e1, e2);
        if found {
            let k = x - xs;
            let mut z = D::mul_add(zr, t.zx, k);
            let mut v = [0i32; N];
            for i in 0..N {
                v[i] = vr[i].wrapping_add(t.vx[i].wrapping_mul(k));
            }
            let row = (y - tile.y0) as usize * stride;
            let a = row + (x - tile.x0) as usize;
            let b = row + (xe - tile.x0) as usize;
            // The range is inside the tile by construction; `get_mut` keeps a logic error
            // from ever becoming a panic.
            if let (Some(cs), Some(ds)) = (tile.color.get_mut(a..b), tile.depth.get_mut(a..b)) {
                for (c, d) in cs.iter_mut().zip(ds.iter_mut()) {
                    if !E::all_non_negative(e0, e1, e2) {
                        break;
                    }
                    tested += 1;
                    let zs = D::store(z);
                    if T::pass(zs, *d) {
                        if let Some(col) = fs.shade(&v.map(Scalar::from_bits)) {
                            *c = col;
                            if WRITE {
                                *d = zs;
                            }
                            passed += 1;
                        }
                    }
                    (e0, e1, e2) = (e0.step(ex0), e1.step(ex1), e2.step(ex2));
                    z = D::add(z, t.zx);
                    for i in 0..N {
                        v[i] = v[i].wrapping_add(t.vx[i]);
                    }
                }
            }
        }
        c0 = c0.step(ey0);
        c1 = c1.step(ey1);
        c2 = c2.step(ey2);
        zr = D::add(zr, t.zy);
        for i in 0..N {
            vr[i] = vr[i].wrapping_add(t.vy[i]);
        }
    }
    counts.tested = counts.tested.saturating_add(tested);
    counts.passed = counts.passed.saturating_add(passed);
}
