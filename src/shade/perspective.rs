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
//! [`PerspectiveFs::adaptive`] makes [`Exact`] and [`Subdivided<L>`] choose per triangle: a
//! triangle whose screen-linear error is provably within a tolerance is left linear and costs
//! what [`Affine`] costs; the others are corrected ("Adaptive correction" below).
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
//! product is at most `2^60`; the result is saturated to `±2^30`. On a 32-bit target, when the
//! shift `k = 31 - lz + h` is at least 33 (`q_p >= 2^(32 - h)`: the pixel's `w` within
//! `2^(h - 2)` of the triangle's smallest), the same rounded value comes from the product's
//! high word alone, in 32-bit arithmetic (`correct_high`); the per-triangle `q_i` come from
//! the same reciprocal with an exact remainder correction instead of a 64-bit division
//! (`q_ratio`). Both forms are tested against the 64-bit ones, so every target gets the same
//! bits.
//!
//! **Error.** The lanes `a q` and `q` are interpolated with an error of a few raw units, up to
//! `(i + j)/2 + 2` for a pixel `i + j` steps from the box origin ([`crate::pipeline::raster`]); dividing
//! by `q_p / 2^30 = w_min / w_p` scales that error by `w_p / w_min`, and the headroom divides
//! it by `2^h`. On the grazing quad of `tests/suite/shade/perspective.rs` (`w` from about 1.2 to 30) the
//! exact mode stays within 0.023 texel of a 64-texel texture at every pixel (the test asserts
//! 0.05).
//!
//! # Adaptive correction
//!
//! **The bound.** At a pixel with screen-space barycentrics `b_i` (what the rasterizer
//! interpolates linearly), the perspective-correct value of a lane is `Σ λ_i a_i` with the
//! perspective barycentrics `λ_i = (b_i / w_i) / Σ_j (b_j / w_j)`; the screen-linear value is
//! `Σ b_i a_i`. With `d_i = b_i - λ_i`, `Σ d_i = 0`, so the error `Σ d_i a_i` is at most
//! `T · (a_max - a_min)`, where `T = Σ_{d_i > 0} d_i` is the total-variation distance of `b`
//! and `λ`. Grouping the vertices with `d_i > 0` into one point and the rest into another
//! gives a two-point problem whose effective `w` lie in `[w_min, w_max]`; for two points with
//! `k = w_max / w_min` and `b = (t, 1 - t)`, `λ_1 - t = t (1 - t)(k - 1) / (1 + t (k - 1))`,
//! largest at `t = 1 / (1 + √k)`, where it is `(√k - 1) / (√k + 1)`. That is at most
//! `(k - 1) / 4` (the ratio of the two is `(√k + 1)^2 / 4 >= 1`), tight as `k → 1`. So over
//! the whole triangle, for every lane,
//!
//! `|screen-linear - correct| <= (a_max - a_min) · (w_max - w_min) / (4 · w_min)`.
//!
//! **The test** ([`FragmentShader::prepare`], per triangle after clipping, on the lanes the
//! inner shader prepared): with `R` the largest `a_max - a_min` over the attribute lanes (raw,
//! below `2^32`) and `w` clamped to `[1, 2^30]` raw, the triangle is left linear when
//! `R · (w_max - w_min) <= 4 · w_min · tolerance`. Both sides are below `2^62` in `u64`
//! (`tolerance` is at most `2^30` raw), so the test is exact. A linear triangle keeps its lanes
//! as they are and gets `q = -2^30` in the last lane at all three vertices; a constant lane
//! interpolates to exactly that value (zero gradients), far from the `q >= 1` of a corrected
//! triangle (whose interpolation error is a few units), so the pixel loop tells the two apart
//! by the sign of `q`, once per span ([`FragmentShader::shade_span`]) or per pixel
//! ([`FragmentShader::shade`]), never by a division.
//!
//! **What a pixel promises.** On a linear triangle the value differs from the correct one by
//! at most `tolerance` plus the rasterizer's own interpolation error (a few raw units,
//! [`crate::pipeline::raster`]); on a corrected triangle it is what the mode computes.
//! `tests/suite/shade/perspective.rs` checks this on random triangles against `f64` at every
//! covered pixel centre. The tolerance is in the lanes' own units: half a unit of what a lane
//! feeds (half a colour step for an 8-bit colour lane, `0.5`; half a texel of an `S`-texel
//! texture for coordinates in periods, `1 / (2S)`).

use crate::math::{each_lane, Scalar, NARROW};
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
    /// Raw tolerance of [`PerspectiveFs::adaptive`]; `None` corrects every triangle.
    linear_tolerance: Option<u32>,
    mode: PhantomData<M>,
}

/// The last lane of a triangle left screen-linear by [`PerspectiveFs::adaptive`].
const LINEAR: i32 = -(1 << 30);

impl<F, M: PerspectiveMode, const HEADROOM: u32> PerspectiveFs<F, M, HEADROOM> {
    /// Wraps `inner`; mode `M` applies to every triangle.
    pub const fn new(inner: F) -> Self {
        PerspectiveFs {
            inner,
            linear_tolerance: None,
            mode: PhantomData,
        }
    }

    /// Wraps `inner`, correcting (in mode `M`) only the triangles whose screen-linear error
    /// may exceed `tolerance` (in the lanes' units, clamped to `[0, 2^14]`) on some lane; the
    /// others are interpolated linearly, at the cost of [`Affine`] plus one test per triangle
    /// (module docs, "Adaptive correction": the bound and its proof). With [`Affine`] as `M`
    /// nothing is corrected anyway.
    ///
    /// ```
    /// use fixel::shade::perspective::{Exact, PerspectiveFs};
    /// use fixel::pipeline::FragmentShader;
    /// use fixel::math::Scalar;
    /// use embedded_graphics_core::pixelcolor::Gray8;
    ///
    /// struct Lane0;
    /// impl FragmentShader<2, Gray8> for Lane0 {
    ///     fn shade(&self, v: &[Scalar; 2]) -> Option<Gray8> {
    ///         Some(Gray8::new(v[0].to_num::<i32>().clamp(0, 255) as u8))
    ///     }
    /// }
    /// // Within half a grey level of the correct value, or corrected.
    /// let fs = PerspectiveFs::<_, Exact, 0>::adaptive(Lane0, Scalar::from_num(0.5));
    /// // a from 0 to 200 while w goes from 1 to 4: the linear error can reach 200·3/4, so the
    /// // triangle is corrected (a·q and q in the lanes, as with `new`).
    /// let mut steep = [[0, 1 << 16], [200 << 16, 4 << 16], [0, 1 << 16]];
    /// fs.prepare(&mut steep);
    /// assert_eq!(steep[1], [50 << 16, 1 << 28]);
    /// // a from 0 to 2 while w goes from 100 to 101: at most 2·1/400 = 0.005 off, so it stays
    /// // linear and the shader sees the lanes as they are.
    /// let mut flat = [[0, 100 << 16], [2 << 16, 101 << 16], [0, 100 << 16]];
    /// fs.prepare(&mut flat);
    /// assert_eq!(flat[1][0], 2 << 16);
    /// let mid = [(flat[0][0] + flat[1][0]) / 2, flat[0][1]];
    /// assert_eq!(fs.shade(&mid.map(Scalar::from_bits)), Some(Gray8::new(1)));
    /// ```
    pub const fn adaptive(inner: F, tolerance: Scalar) -> Self {
        let raw = tolerance.to_bits();
        let raw = if raw < 0 {
            0
        } else if raw > 1 << 30 {
            1 << 30
        } else {
            raw
        };
        PerspectiveFs {
            inner,
            linear_tolerance: Some(raw as u32),
            mode: PhantomData,
        }
    }

    /// The tolerance of [`PerspectiveFs::adaptive`], or `None` when every triangle is
    /// corrected.
    pub const fn linear_tolerance(&self) -> Option<Scalar> {
        match self.linear_tolerance {
            Some(t) => Some(Scalar::from_bits(t as i32)),
            None => None,
        }
    }
}

/// Whether screen-linear interpolation of every attribute lane (all but the last, which holds
/// clip `w`) is within `tolerance` raw units of the correct value over the whole triangle
/// (module docs, "Adaptive correction"). `R < 2^32`, `w_max - w_min < 2^30`, `w_min <= 2^30`
/// and `tolerance <= 2^30`: both products are below `2^62`.
#[inline(always)]
fn linear_within<const N: usize>(lanes: &[[i32; N]; 3], tolerance: u32) -> bool {
    let n = N - 1;
    let w = lanes.map(|l| l[n].clamp(1, 1 << 30) as u64);
    let w_min = w[0].min(w[1]).min(w[2]);
    let w_spread = w[0].max(w[1]).max(w[2]) - w_min;
    let mut range = 0u64;
    for ((&a, &b), &c) in lanes[0].iter().zip(&lanes[1]).zip(&lanes[2]).take(n) {
        let (a, b, c) = (a as i64, b as i64, c as i64);
        range = range.max((a.max(b).max(c) - a.min(b).min(c)) as u64);
    }
    range * w_spread <= 4 * w_min * tolerance as u64
}

/// Whether lanes interpolated from a triangle [`linear_within`] marked (the last lane is
/// [`LINEAR`] up to interpolation error; a corrected triangle's is at least about 1).
#[inline(always)]
fn is_linear<const N: usize>(v: &[Scalar; N]) -> bool {
    matches!(v.last(), Some(q) if q.to_bits() < LINEAR / 2)
}

/// Returns `v` with its last lane set to the raw clip `w` (the lane convention of this
/// module). A no-op for `N = 0`.
#[inline(always)]
pub fn with_clip_w<const N: usize>(mut v: ClipVertex<N>) -> ClipVertex<N> {
    if let Some(l) = v.varyings.last_mut() {
        *l = v.position.w_scalar();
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

/// `q = round(2^30 · w_min / w)`, in `[1, 2^30]`, for `1 <= w_min <= w <= 2^30`
/// (arguments outside that range are clamped into it): exactly
/// `(floor(2^31 · w_min / w) + 1) / 2`, without a 64-bit division (a library call on a
/// Cortex-M; 32-bit targets use this, 64-bit ones divide).
///
/// The estimate `e = w_min · r · 2^(1 - k)` from [`recip60`] (`r · 2^-k ≈ 2^30 / w`, relative
/// error below `2^-27`) is within `2^31 · 2^-27 + 1 = 17` of `floor(2^31 · w_min / w)`, whose
/// value is at most `2^31`; the remainder `2^31 · w_min - e · w` (`|·| < 2^62`, in `i64`)
/// then moves `e` to the exact quotient in at most 17 steps of `±1`. Products: `w_min · r`
/// `< 2^31 · 2^31`, shifted left once `< 2^63`; `e · w < (2^31 + 17) · 2^30`.
#[inline(always)]
pub(crate) fn q_ratio(w_min: u32, w: u32) -> u32 {
    let w = w.clamp(1, 1 << 30);
    let w_min = w_min.clamp(1, w);
    let (r, k) = recip60(w);
    let mut e = ((w_min as u64 * r) << 1) >> k;
    let mut rem = ((w_min as i64) << 31) - (e * w as u64) as i64;
    while rem < 0 {
        e -= 1;
        rem += w as i64;
    }
    while rem >= w as i64 {
        e += 1;
        rem -= w as i64;
    }
    // e <= 2^31: the rounded half is at most 2^30.
    ((e + 1) >> 1) as u32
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
    let k = k + h;
    if NARROW && k >= 33 {
        // The common case (`q >= 2^(32 - h)`, i.e. `w` within `2^(h - 2)` of the triangle's
        // smallest): 32-bit arithmetic on the product's high word ([`correct_high`]).
        each_lane::<N>(|i| match out.get_mut(i) {
            Some(l) if i < n => *l = Scalar::from_bits(correct_high(l.to_bits(), r, k)),
            _ => {}
        });
    } else if NARROW {
        out = corrected_wide(v, r, k);
    } else {
        // The only form on a 64-bit target, where each lane is a few instructions: written
        // out like the 32-bit form above.
        each_lane::<N>(|i| match out.get_mut(i) {
            Some(l) if i < n => *l = Scalar::from_bits(correct(l.to_bits(), r, k)),
            _ => {}
        });
    }
    out
}

/// The exact mode's span: every pixel corrected. Out of line on 32-bit targets, so that the
/// linear spans of [`PerspectiveFs::adaptive`] keep a small frame (on a 64-bit target the
/// call costs more than it saves).
#[cfg_attr(target_pointer_width = "32", inline(never))]
#[cfg_attr(not(target_pointer_width = "32"), inline(always))]
fn exact_span<const N: usize, C, F, const HEADROOM: u32>(
    inner: &F,
    out: &mut [C],
    varyings: [Scalar; N],
    steps: [Scalar; N],
) where
    F: FragmentShader<N, C>,
{
    // The lanes stay `Scalar`s: no copies between representations per pixel.
    let mut v = varyings;
    for c in out.iter_mut() {
        if let Some(col) = inner.shade(&corrected(&v, HEADROOM)) {
            *c = col;
        }
        each_lane::<N>(|i| {
            if let (Some(l), Some(d)) = (v.get_mut(i), steps.get(i)) {
                *l = Scalar::from_bits(l.to_bits().wrapping_add(d.to_bits()));
            }
        });
    }
}

/// [`corrected`]'s 64-bit form, a loop rather than lane by lane: on a 32-bit target it serves
/// only pixels whose `w` is far from the triangle's smallest, and written out it would add its
/// code to every pixel loop (some 26 KB of flash in the S4 image).
#[inline(always)]
fn corrected_wide<const N: usize>(v: &[Scalar; N], r: i32, k: u32) -> [Scalar; N] {
    let mut out = *v;
    for l in out.iter_mut().take(N.saturating_sub(1)) {
        *l = Scalar::from_bits(correct(l.to_bits(), r, k));
    }
    out
}

/// [`correct`] for `33 <= k <= 46`, from the high word of the product alone: with
/// `aq·r = hi·2^32 + lo` (`0 <= lo < 2^32`) and `2^(k-1)` a multiple of `2^32`,
/// `floor((aq·r + 2^(k-1)) / 2^k) = floor((hi + 2^(k-33)) / 2^(k-32))` exactly. `|hi| <= 2^30`
/// (`|aq| <= 2^31`, `r < 2^31`) and `2^(k-33) <= 2^13`: the sum cannot overflow `i32`. One
/// multiply-high on a Cortex-M4, where [`correct`] shifts and clamps 64-bit values.
#[inline(always)]
fn correct_high(aq: i32, r: i32, k: u32) -> i32 {
    let hi = ((aq as i64 * r as i64) >> 32) as i32;
    ((hi + (1 << (k - 33))) >> (k - 32)).clamp(-(1 << 30), 1 << 30)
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
        if let Some(t) = self.linear_tolerance {
            if linear_within(lanes, t) {
                for l in lanes.iter_mut() {
                    l[n] = LINEAR;
                }
                return;
            }
        }
        let h = const {
            assert!(HEADROOM <= 16, "PerspectiveFs: HEADROOM <= 16");
            HEADROOM
        };
        let w = lanes.map(|l| l[n].clamp(1, 1 << 30) as u32);
        let w_min = w[0].min(w[1]).min(w[2]);
        for (l, w) in lanes.iter_mut().zip(w) {
            // q = round(2^30 · w_min / w) in [1, 2^30]: w_min <= w.
            let q = if NARROW {
                q_ratio(w_min, w) as i64
            } else {
                ((((w_min as i64) << 31) / w as i64 + 1) >> 1).max(1)
            };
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
        if !M::CORRECT || (self.linear_tolerance.is_some() && is_linear(varyings)) {
            return self.inner.shade(varyings);
        }
        self.inner.shade(&corrected(varyings, HEADROOM))
    }

    #[inline(always)]
    fn shade_over(&self, varyings: &[Scalar; N], dst: &C) -> Option<C> {
        if !M::CORRECT || (self.linear_tolerance.is_some() && is_linear(varyings)) {
            return self.inner.shade_over(varyings, dst);
        }
        self.inner.shade_over(&corrected(varyings, HEADROOM), dst)
    }

    #[inline(always)]
    fn shade_span(&self, out: &mut [C], varyings: [Scalar; N], steps: [Scalar; N]) {
        if !M::CORRECT || (self.linear_tolerance.is_some() && is_linear(&varyings)) {
            return self.inner.shade_span(out, varyings, steps);
        }
        if M::SPAN_LOG2 == 0 {
            return exact_span::<N, C, F, HEADROOM>(&self.inner, out, varyings, steps);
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
                        // |diff| <= 2^31 and 1 <= far < 2^8: a 32-bit division (one
                        // instruction on a Cortex-M4) unless diff is exactly 2^31.
                        match i32::try_from(diff) {
                            Ok(d32) if NARROW => d32 / far as i32,
                            _ => (diff / far as i64) as i32,
                        }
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
    fn q_ratio_is_the_rounded_quotient() {
        let direct = |a: u32, b: u32| ((((a as u64) << 31) / b as u64 + 1) >> 1) as u32;
        let mut next = crate::math::xorshift(0x9e37_79b9_7f4a_7c15u64);
        for _ in 0..200_000 {
            // Log-uniform sizes, so that small and large w are both covered.
            let b = ((next() as u32) >> (next() % 32) as u32).clamp(1, 1 << 30);
            let a = ((next() as u32) % b).max(1);
            assert_eq!(q_ratio(a, b), direct(a, b), "{a} / {b}");
            assert_eq!(q_ratio(b, b), 1 << 30);
        }
        for (a, b) in [
            (1, 1),
            (1, 2),
            (1, 3),
            (1, 1 << 30),
            (2, 1 << 30),
            ((1 << 30) - 1, 1 << 30),
            (1 << 29, (1 << 30) - 1),
            (3, 7),
        ] {
            assert_eq!(q_ratio(a, b), direct(a, b), "{a} / {b}");
        }
        // Out of range: clamped.
        assert_eq!(q_ratio(0, 0), 1 << 30);
        assert_eq!(q_ratio(u32::MAX, u32::MAX), 1 << 30);
        assert_eq!(q_ratio(5, u32::MAX), direct(5, 1 << 30));
    }

    #[test]
    fn correct_high_is_correct_where_it_is_used() {
        let mut next = crate::math::xorshift(0x2545_f491_4f6c_dd1du64);
        let ends = [
            i32::MIN,
            i32::MIN + 1,
            -(1 << 30),
            -1,
            0,
            1,
            1 << 30,
            i32::MAX,
        ];
        for i in 0..400_000u32 {
            let aq = if i % 8 == 0 {
                ends[next() as usize % ends.len()]
            } else {
                (next() as i32) >> (next() % 31)
            };
            let q = ((next() as u32) >> (next() % 32)).clamp(1, (1 << 31) - 1);
            let (r, k0) = recip(q as i32);
            for h in [5, 8, 16] {
                let k = k0 + h;
                if k >= 33 {
                    assert_eq!(correct_high(aq, r, k), correct(aq, r, k), "{aq} {q} {h}");
                }
            }
        }
        let (r, _) = recip(1 << 30);
        for aq in ends {
            for k in 33..=46 {
                assert_eq!(correct_high(aq, r, k), correct(aq, r, k), "{aq} {k}");
            }
        }
    }

    #[test]
    fn correct_saturates_instead_of_wrapping() {
        let (r, k) = recip(1);
        assert_eq!(correct(1 << 29, r, k), 1 << 30);
        assert_eq!(correct(-(1 << 29), r, k), -(1 << 30));
    }
}
