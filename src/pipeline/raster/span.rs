//! The row loop and the pixel loops (module docs of [`crate::pipeline::raster`]: "Spans",
//! "Pixel kernels").

use super::edge::{clip_span, clip_span_stepped, edge, EdgeInt};
use super::setup::Triangle;
use crate::math::Scalar;
use crate::pipeline::depth::{self, DepthCompare};
use crate::pipeline::DepthFormat;
use crate::pipeline::FragmentShader;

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

/// One fragment, the body of every per-pixel kernel: the depth test ([`depth::test`]), the
/// colour ([`fragment`]), the writes (colour, and depth when `WRITE`, only for a fragment that
/// was not discarded), then one step of the lanes `z` and `v` (by `zx` and `vx`) to the next
/// pixel. Returns whether the fragment was written.
#[inline(always)]
fn pixel<D, T, const WRITE: bool, const N: usize, C, F>(
    c: &mut C,
    d: &mut D::Stored,
    z: &mut D::Lane,
    zx: D::Lane,
    v: &mut [i32; N],
    vx: &[i32; N],
    fs: &F,
) -> bool
where
    D: DepthFormat,
    T: DepthCompare,
    F: FragmentShader<N, C>,
{
    let written = match depth::test::<D, T>(*z, d) {
        Some(zs) => match fragment(fs, v, c) {
            Some(col) => {
                *c = col;
                depth::write::<WRITE, _>(d, zs);
                true
            }
            None => false,
        },
        None => false,
    };
    *z = D::add(*z, zx);
    lanes_add(v, vx);
    written
}

/// The kernel for spans without lanes (`N == 0`): [`pixel`] in one plain loop, inlined into
/// the row loop.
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
        if pixel::<D, T, WRITE, N, C, F>(c, d, &mut z, zx, &mut v, vx, fs) {
            written += 1;
        }
    }
    written
}

/// The general kernel: [`pixel`] over the span, for shaders that may discard or blend;
/// returns the number of fragments written. `z` and `v` are the lanes at the first pixel,
/// `zx` and `vx` their steps.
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
    // While every fragment is written (the common case), the count is the position: this loop
    // keeps no counter. From the first fragment that fails the depth test or is discarded,
    // the second loop counts those.
    loop {
        let Some((c, d)) = pixels.next() else {
            return n as u32;
        };
        if !pixel::<D, T, WRITE, N, C, F>(c, d, &mut z, zx, &mut v, &vx, fs) {
            break;
        }
    }
    // The fragment that left the loop above was dropped.
    let mut dropped = 1u32;
    for (c, d) in pixels {
        if !pixel::<D, T, WRITE, N, C, F>(c, d, &mut z, zx, &mut v, &vx, fs) {
            dropped += 1;
        }
    }
    n as u32 - dropped
}

/// [`span_general`] out of line, the kernel for spans with lanes whose shader may discard or
/// blend.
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

/// Shades a run of pixels that all passed the depth test ([`depth::depth_run`], for shaders
/// that never discard) with [`FragmentShader::shade_span`]; the run starts `lo` pixels right
/// of the row start, whose lanes are `vr`. Out of line: a loop of its own, with the lanes,
/// their steps, the colour pointer and the shader's tables in registers (and the lanes at the
/// run's first pixel formed here, not in the row loop).
#[inline(never)]
fn shade_run<const N: usize, C, F>(cs: &mut [C], vr: &[i32; N], lo: i32, vx: &[i32; N], fs: &F)
where
    F: FragmentShader<N, C>,
{
    let mut v = *vr;
    lanes_mul_add(&mut v, vx, lo);
    fs.shade_span(cs, scalars(v), scalars(*vx));
}

/// The rest of a span after [`depth::depth_run`] stopped at pixel `run` (which failed the
/// depth test): [`span_general`] from the pixel after it. Rare in a mesh drawn front to back.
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

/// Rasterizes `t` into the tile: coverage, depth test (`T`, write when `WRITE`), shading.
///
/// Edge functions are formed once at the tile-clipped box's first centre, in `E` (`i32` when
/// [`Triangle::small`], module docs), and stepped per row; each row's covered span comes from
/// [`clip_span`], so the per-pixel loop only tests depth, shades and steps the lanes. Which
/// pixel kernel runs is a compile-time choice (module docs, "Pixel kernels").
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
    // Each edge's boundary on the previous row, where the next row's search starts
    // (`clip_span_stepped`).
    let (mut g0, mut g1, mut g2) = (0, 0, 0);
    for _ in ys..ye {
        let (mut lo, mut hi) = (0, n);
        let covered = if E::STEPPED {
            clip_span_stepped(e0, ex0, n, &mut g0, &mut lo, &mut hi)
                && clip_span_stepped(e1, ex1, n, &mut g1, &mut lo, &mut hi)
                && clip_span_stepped(e2, ex2, n, &mut g2, &mut lo, &mut hi)
        } else {
            clip_span(e0, ex0, n, &mut lo, &mut hi)
                && clip_span(e1, ex1, n, &mut lo, &mut hi)
                && clip_span(e2, ex2, n, &mut lo, &mut hi)
        };
        if covered && lo < hi {
            tested += (hi - lo) as u32;
            let z = D::mul_add(zr, t.zx, lo);
            // The lanes at the span's first pixel.
            let at_lo = |vr: &[i32; N]| {
                let mut v = *vr;
                lanes_mul_add(&mut v, &t.vx_, lo);
                v
            };
            let (a, b) = (row + lo as usize, row + hi as usize);
            // The range is inside the tile by construction; `get_mut` keeps a logic error
            // from ever becoming a panic.
            if let (Some(cs), Some(ds)) = (tile.color.get_mut(a..b), tile.depth.get_mut(a..b)) {
                passed += if N == 0 {
                    // No lanes: the loop needs few registers, and a frame fewer matters on the
                    // Cortex-M0.
                    span_simple::<D, T, WRITE, N, C, F>(cs, ds, z, t.zx, at_lo(&vr), &t.vx_, fs)
                } else if !F::MAY_DISCARD && !F::READS_TARGET {
                    // Depth first, up to the first fragment that fails the test, then shade
                    // that run: two small loops that keep their values in registers. Pixels
                    // of a span are distinct, so the order of the writes does not matter.
                    let run = depth::depth_run::<D, T, WRITE>(ds, z, t.zx);
                    shade_run::<N, C, F>(&mut cs[..run], &vr, lo, &t.vx_, fs);
                    if run == cs.len() {
                        run as u32
                    } else {
                        let v = at_lo(&vr);
                        run as u32 + span_rest::<D, T, WRITE, N, C, F>(cs, ds, run, z, v, t, fs)
                    }
                } else {
                    span::<D, T, WRITE, N, C, F>(cs, ds, z, t.zx, at_lo(&vr), &t.vx_, fs)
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
