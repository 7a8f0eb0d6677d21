//! Perspective-correct interpolation of varyings, chosen per draw by type.
//!
//! The rasterizer steps every lane as an affine function of the *screen* position. That is
//! right for window depth (`z/w` is affine in screen space), but an attribute `a` that is
//! affine in *eye* space is not: the correct value is `(a/w) / (1/w)`, where both `a/w` and
//! `1/w` are affine in screen space. [`PerspectiveFs`] wraps a fragment shader and selects one
//! of three modes at compile time:
//!
//! | mode | per triangle | per pixel | look |
//! |---|---|---|---|
//! | [`Affine`] | nothing | nothing | textures swim and bend (the PlayStation look) |
//! | [`Exact`] | 3 divisions | one reciprocal, one multiply per lane | correct |
//! | [`Subdivided<L>`] | 3 divisions | exact every `2^L` pixels of a span, linear between | close |
//!
//! Depth is exact in every mode: it never goes through this module.
//!
//! # The lane convention
//!
//! A shader meant for [`PerspectiveFs`] has `N >= 1` lanes and its vertex shader writes the
//! clip-space `w` (raw Q16.16) into the **last** lane ([`with_clip_w`]). Clipping interpolates
//! lanes linearly in clip space, so a clipped vertex's last lane is its `w` too. The other
//! `N - 1` lanes are the attributes; the wrapped shader sees them corrected, and the last lane
//! holds `q` (below).
//!
//! # Formats and bit budget
//!
//! **Per triangle** ([`FragmentShader::prepare`]): with `w_min` the smallest of the three `w`
//! (each clamped to `[1, 2^30]` raw; clipping guarantees `w >= 2^-16`, i.e. 1 raw unit),
//! `q_i = round(2^30 · w_min / w_i)`, in `[1, 2^30]`: a Q2.30 number in `(0, 1]`. Each attribute
//! lane becomes `(a q)_i = round(a_i · q_i · 2^h / 2^30)` with `h` = `HEADROOM` bits
//! ([`PerspectiveFs`]): the shader promises `|a_i| < 2^(30 - h)` raw, so the `i64` product is
//! below `2^60` and the result keeps `|·| < 2^30` (the varying limit); a lane beyond the
//! promise saturates at `±2^30` instead of wrapping. Any common factor in `q` cancels in
//! `(a q) / q`, so normalising by `w_min` costs nothing and keeps `q` as large as the format
//! allows.
//!
//! **Per pixel**: `a = (a q)_p · 2^(30 - h) / q_p`. `q_p` (at least 1, at most `2^30` plus the
//! interpolation error, so below `2^31`) is normalised to `m = q_p · 2^(lz - 1)` in
//! `[2^30, 2^31)`, and `r ≈ 2^60 / m` comes from one 32-bit division (16 correct bits) and one
//! Newton step ([`recip60`]: relative error below `2^-27`, tested). Then
//! `a = (a q)_p · r >> (31 - lz + h)` (rounded): `|(a q)_p| <= 2^30` and `r <= 2^30`, so the
//! product is at most `2^60`; the result is saturated to `±2^30`.
//!
//! **Error.** The lanes `a q` and `q` are interpolated with an error of a few raw units, up to
//! `(i + j)/2 + 2` for a pixel `i + j` steps from the box origin ([`crate::pipeline::raster`]); dividing
//! by `q_p / 2^30 = w_min / w_p` scales that error by `w_p / w_min`, and the headroom divides
//! it by `2^h`. On the grazing quad of `tests/suite/shade/perspective.rs` (`w` from about 1.2 to 30) the
//! exact mode stays within 0.023 texel of a 64-texel texture at every pixel (the test asserts
//! 0.05). Without headroom (`h = 0`), an earlier, unrotated version of that quad measured 0.6
//! texel.

use crate::math::Scalar;
use crate::pipeline::{ClipVertex, FragmentShader};
use core::marker::PhantomData;

/// A perspective-correction mode (a type, so the pixel loop never branches on it).
pub trait PerspectiveMode: Copy {
    /// Whether lanes are corrected at all.
    const CORRECT: bool;
    /// `log2` of the span length between exact evaluations (`0` = every pixel).
    const SPAN_LOG2: u32;
}

/// Screen-space linear interpolation: no correction.
#[derive(Debug, Clone, Copy, Default)]
pub struct Affine;

/// A division (one reciprocal) at every pixel.
#[derive(Debug, Clone, Copy, Default)]
pub struct Exact;

/// Exact every `2^LOG2` pixels along a span, linear in between (`1 <= LOG2 <= 8`).
///
/// Shaders that may discard ([`FragmentShader::MAY_DISCARD`]) are shaded pixel by pixel by the
/// rasterizer, so for them this mode is corrected at every pixel, like [`Exact`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Subdivided<const LOG2: u32>;

impl PerspectiveMode for Affine {
    const CORRECT: bool = false;
    const SPAN_LOG2: u32 = 0;
}

impl PerspectiveMode for Exact {
    const CORRECT: bool = true;
    const SPAN_LOG2: u32 = 0;
}

impl<const LOG2: u32> PerspectiveMode for Subdivided<LOG2> {
    const CORRECT: bool = true;
    const SPAN_LOG2: u32 = {
        assert!(LOG2 >= 1 && LOG2 <= 8, "Subdivided<LOG2>: 1 <= LOG2 <= 8");
        LOG2
    };
}

/// A fragment shader with perspective-correct varyings (module docs: the last lane carries
/// clip `w`).
///
/// `HEADROOM` (default 8) is a contract on the attribute lanes: `|a| < 2^(14 - HEADROOM)`
/// (below 64 with the default, e.g. texture coordinates in periods after rebasing), so that
/// `a·q` can be kept with `HEADROOM` more bits than `a` (module docs, "Error"). Lanes beyond it
/// saturate instead of wrapping. Shaders with larger lanes (colours up to 255) use a smaller
/// `HEADROOM`, e.g. 5.
///
/// ```
/// use fixel::shade::perspective::{Exact, PerspectiveFs};
/// use fixel::pipeline::FragmentShader;
/// use fixel::math::Scalar;
/// use embedded_graphics_core::pixelcolor::Gray8;
///
/// // A shader that shows lane 0 as a grey level.
/// struct Lane0;
/// impl FragmentShader<2, Gray8> for Lane0 {
///     fn shade(&self, v: &[Scalar; 2]) -> Option<Gray8> {
///         Some(Gray8::new(v[0].to_num::<i32>().clamp(0, 255) as u8))
///     }
/// }
/// // HEADROOM 0: lane 0 goes up to 200, beyond the default contract (|a| < 64).
/// let fs = PerspectiveFs::<_, Exact, 0>::new(Lane0);
/// // Two vertices of an edge: a = 0 at w = 1, a = 200 at w = 4; lane 1 holds w.
/// let mut lanes = [[0, 1 << 16], [200 << 16, 4 << 16], [0, 1 << 16]];
/// fs.prepare(&mut lanes);
/// assert_eq!(lanes[1], [50 << 16, 1 << 28]); // a·q and q = w_min / w (Q2.30)
/// // Half-way across the screen, a/w and 1/w are averaged: the true value is 40, not 100.
/// let mid = [(lanes[0][0] + lanes[1][0]) / 2, (lanes[0][1] + lanes[1][1]) / 2];
/// assert_eq!(fs.shade(&mid.map(Scalar::from_bits)), Some(Gray8::new(40)));
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct PerspectiveFs<F, M, const HEADROOM: u32 = 8> {
    /// The shader that receives the corrected lanes.
    pub inner: F,
    mode: PhantomData<M>,
}

impl<F, M: PerspectiveMode, const HEADROOM: u32> PerspectiveFs<F, M, HEADROOM> {
    /// Wraps `inner`.
    pub const fn new(inner: F) -> Self {
        PerspectiveFs {
            inner,
            mode: PhantomData,
        }
    }
}

/// Returns `v` with its last lane set to the raw clip `w` (the lane convention of this
/// module). A no-op for `N = 0`.
#[inline(always)]
pub fn with_clip_w<const N: usize>(mut v: ClipVertex<N>) -> ClipVertex<N> {
    if let Some(l) = v.varyings.last_mut() {
        *l = v.position.w;
    }
    v
}

/// `(r, k)` with `r·2^-k ≈ 2^30 / q` for `1 <= q < 2^31`: `r = 2^60 / m` from the normalised
/// `m = q·2^(lz-1)` in `[2^30, 2^31)`, one 32-bit division and one Newton step, `k = 31 - lz`.
/// The relative error of `r` is below `2^-27` (tested over the whole range).
#[inline(always)]
pub fn recip60(q: u32) -> (u64, u32) {
    let q = q.clamp(1, (1 << 31) - 1);
    // lz in 1..=31, m in [2^30, 2^31).
    let lz = q.leading_zeros();
    let m = (q << (lz - 1)) as u64;
    // d in [2^15, 2^16): r0 = 2^32 / d ≈ 2^47 / m, relative error below 2^-14; shifted, it
    // approximates 2^60 / m and is below 2^31.
    let d = (m >> 15) as u32;
    let r0 = ((u32::MAX / d) as u64) << 13;
    // Newton: r1 = r0 + r0·(2^60 - m·r0) / 2^60. m·r0 < 2^62; |e| < 2^47 after the shift.
    let e = ((1i64 << 60) - (m * r0) as i64) >> 16;
    let r1 = r0 as i64 + ((r0 as i64 * e) >> 44);
    (r1.max(1) as u64, 31 - lz)
}

/// The perspective-corrected value of one lane: `aq · 2^(30 - h) / q`, saturated to `±2^30`;
/// `r` from [`recip60`] (below `2^31`: [`recip`]).
#[inline(always)]
fn correct(aq: i32, r: i32, k: u32) -> i32 {
    // Rounded: `k <= 30 + h <= 46`, and `|aq·r| <= 2^60` leaves room for the half. A 32x32-bit
    // product (one multiply on a Cortex-M).
    let v = (aq as i64 * r as i64 + ((1i64 << k) >> 1)) >> k;
    v.clamp(-(1 << 30), 1 << 30) as i32
}

/// [`recip60`] of `q` with `r` as an `i32`: `r <= 2^30·(1 + 2^-27) < 2^31` (its relative error),
/// so the `min` never changes it and only tells the compiler so.
#[inline(always)]
fn recip(q: i32) -> (i32, u32) {
    let (r, k) = recip60(q.max(1) as u32);
    (r.min(i32::MAX as u64) as i32, k)
}

/// All attribute lanes of `v` corrected (`h` = headroom bits); the last lane is left as it is.
#[inline(always)]
fn corrected<const N: usize>(v: &[Scalar; N], h: u32) -> [Scalar; N] {
    let Some(q) = v.last() else { return *v };
    let (r, k) = recip(q.to_bits());
    let mut out = *v;
    let n = N - 1;
    for l in out.iter_mut().take(n) {
        *l = Scalar::from_bits(correct(l.to_bits(), r, k + h));
    }
    out
}

impl<const N: usize, C, F, M, const HEADROOM: u32> FragmentShader<N, C>
    for PerspectiveFs<F, M, HEADROOM>
where
    F: FragmentShader<N, C>,
    M: PerspectiveMode,
{
    const MAY_DISCARD: bool = F::MAY_DISCARD;
    const PREPARES: bool = M::CORRECT || F::PREPARES;
    const READS_TARGET: bool = F::READS_TARGET;

    #[inline(always)]
    fn prepare(&self, lanes: &mut [[i32; N]; 3]) {
        if F::PREPARES {
            self.inner.prepare(lanes);
        }
        if !M::CORRECT || N == 0 {
            return;
        }
        let n = N - 1;
        let h = const {
            assert!(HEADROOM <= 16, "PerspectiveFs: HEADROOM <= 16");
            HEADROOM
        };
        let w = lanes.map(|l| l[n].clamp(1, 1 << 30) as i64);
        let w_min = w[0].min(w[1]).min(w[2]);
        for (l, w) in lanes.iter_mut().zip(w) {
            // q = round(2^30 · w_min / w) in [1, 2^30]: w_min <= w.
            let q = (((w_min << 31) / w + 1) >> 1).max(1);
            for a in l.iter_mut().take(n) {
                // a·q·2^h / 2^30, saturated: a lane beyond the headroom contract cannot wrap.
                let aq = (*a as i64 * q + (1 << (29 - h))) >> (30 - h);
                *a = aq.clamp(-(1 << 30), 1 << 30) as i32;
            }
            l[n] = q as i32;
        }
    }

    #[inline(always)]
    fn shade(&self, varyings: &[Scalar; N]) -> Option<C> {
        if !M::CORRECT {
            return self.inner.shade(varyings);
        }
        self.inner.shade(&corrected(varyings, HEADROOM))
    }

    #[inline(always)]
    fn shade_over(&self, varyings: &[Scalar; N], dst: &C) -> Option<C> {
        if !M::CORRECT {
            return self.inner.shade_over(varyings, dst);
        }
        self.inner.shade_over(&corrected(varyings, HEADROOM), dst)
    }

    #[inline(always)]
    fn shade_span(&self, out: &mut [C], varyings: [Scalar; N], steps: [Scalar; N]) {
        if !M::CORRECT {
            return self.inner.shade_span(out, varyings, steps);
        }
        if M::SPAN_LOG2 == 0 {
            // The lanes stay `Scalar`s: no copies between representations per pixel.
            let mut v = varyings;
            for c in out.iter_mut() {
                if let Some(col) = self.inner.shade(&corrected(&v, HEADROOM)) {
                    *c = col;
                }
                for (l, d) in v.iter_mut().zip(steps.iter()) {
                    *l = Scalar::from_bits(l.to_bits().wrapping_add(d.to_bits()));
                }
            }
            return;
        }
        // Exact at the start of every segment of 2^L pixels and at the span's last pixel;
        // linear in between. Segment ends are inside the span, where q > 0.
        let seg = 1usize << M::SPAN_LOG2;
        let d = steps.map(|s| s.to_bits());
        let mut start = varyings.map(|s| s.to_bits());
        let mut a = corrected(&start.map(Scalar::from_bits), HEADROOM).map(|s| s.to_bits());
        let mut rest = out;
        while !rest.is_empty() {
            let len = rest.len().min(seg);
            let (run, tail) = rest.split_at_mut(len);
            // Lanes `len` pixels on (the next segment's start), or the last pixel when the span
            // ends inside this segment.
            let far = if tail.is_empty() { len - 1 } else { len };
            let mut end = start;
            for (e, d) in end.iter_mut().zip(d.iter()) {
                *e = e.wrapping_add(d.wrapping_mul(far as i32));
            }
            let b = corrected(&end.map(Scalar::from_bits), HEADROOM).map(|s| s.to_bits());
            let mut step = [0i32; N];
            if far > 0 {
                for ((s, x), y) in step.iter_mut().zip(a.iter()).zip(b.iter()) {
                    let diff = *y as i64 - *x as i64;
                    *s = if far == seg {
                        (diff >> M::SPAN_LOG2) as i32
                    } else {
                        (diff / far as i64) as i32
                    };
                }
            }
            if let (Some(s), Some(x)) = (step.last_mut(), d.last()) {
                *s = *x;
            }
            self.inner
                .shade_span(run, a.map(Scalar::from_bits), step.map(Scalar::from_bits));
            start = end;
            a = b;
            rest = tail;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recip60_relative_error_is_below_2_pow_minus_27() {
        let mut q = 1u32;
        let mut worst = 0f64;
        while q < (1 << 31) - 1 {
            let (r, k) = recip60(q);
            let exact = (1u64 << 30) as f64 / q as f64;
            let got = r as f64 / (1u64 << k) as f64;
            worst = worst.max((got - exact).abs() / exact);
            q = q + 1 + q / 977;
        }
        assert!(worst < 1.0 / (1u64 << 27) as f64, "{worst:e}");
        // The ends of the range.
        for q in [
            1,
            2,
            3,
            (1 << 30) - 1,
            1 << 30,
            (1 << 31) - 2,
            (1 << 31) - 1,
        ] {
            let (r, k) = recip60(q);
            let exact = (1u64 << 30) as f64 / q as f64;
            let got = r as f64 / (1u64 << k) as f64;
            assert!((got - exact).abs() / exact < 1e-8, "{q}");
        }
    }

    #[test]
    fn correct_saturates_instead_of_wrapping() {
        let (r, k) = recip(1);
        assert_eq!(correct(1 << 29, r, k), 1 << 30);
        assert_eq!(correct(-(1 << 29), r, k), -(1 << 30));
    }
}
