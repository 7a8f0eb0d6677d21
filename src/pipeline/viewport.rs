//! Viewport transform, sub-pixel snapping, outcodes and the guard band.
//!
//! **Input:** clip-space vertices (Q32.32, [`ClipPosition`]). **Output:** [`ScreenVertex`]es with snapped
//! integer coordinates, a Q0.32 window depth and the varyings, for vertices inside the guard
//! band with `w > 0`; an [`Outcode`] for every vertex, which tells primitive assembly whether a
//! triangle is trivially rejected, needs clipping, or can be projected directly.
//!
//! # Coordinates
//!
//! Screen `x` grows right and `y` grows down; NDC `(-1, 1)` is the top-left corner of the
//! screen and pixel `(i, j)` has its centre at `(i + 0.5, j + 0.5)`.
//! A vertex is snapped to the sub-pixel grid of `2^-s` pixel (`s` = [`SubPixelBits`], 0..=8,
//! default 8) by rounding half up, and stored in *half sub-pixel units* (`2^-(s+1)` pixel,
//! always even), so that pixel centres `(2i + 1)·2^s` are integers for every `s`.
//!
//! # Guard band and the exact range
//!
//! The rasterizer evaluates edge functions and plane equations on these integers. Their
//! proofs (in [`crate::pipeline::raster`]) need `|X|, |Y| < 2^23` half sub-pixel units. The guard band
//! is `|x| <= K_x·w`, `|y| <= K_y·w` with `K = floor(16384 / size)` (so `K >= 4` for screens up to
//! 4096 pixels): inside it `|X_screen - W/2| <= 8192` pixels, so `|X| <= 12288 · 2^9 < 2^23`.
//! Only triangles that cross the guard band are clipped in x and y; all others are clipped
//! (if at all) against near, far and `w >= 2^-16` only.
//!
//! # Projection arithmetic
//!
//! Clip positions are Q32.32 ([`ClipPosition`]): the exact product of the vertex shader, up to
//! `2^63` raw. Projection is scale-invariant (`x/w`), so a vertex is first *normalized*: all
//! four components are multiplied by the same power of two `2^j` so that `w' = w·2^j` lies in
//! `[2^30, 2^31)`. A left shift is exact; a right shift rounds each component half up, by at
//! most half a unit of the normalized format (`w'` by one unit where the rounding would carry
//! it to `2^31`). A position with 16 or more zero low bits (any Q16.16 value,
//! [`ClipPosition::from_vec4`]) is normalized exactly, as `w < 2^47` then needs `j >= -16`.
//! Under the caller's guarantees (`w >= 2^-16`, the guard band `|x| <= K·w`, `|z| <= w`)
//! every normalized component is below `2^45`.
//!
//! *Error of the normalization.* With `|δx'| <= 1/2`, `|δw'| <= 1` and `w' >= 2^30`,
//! `|δ(x/w)| <= (1/2 + K)/2^30`, which moves `X` (below) by at most
//! `(1/2 + K)·W·2^s/2^31 <= (2^14 + 2^11)·2^8/2^31 < 2^-8` sub-pixel units (`K·W <= 2^14`). So
//! the snapped vertex is within `1/2 + 2^-8` sub-pixel units of the exact projection of the
//! exact clip position, and is its correctly rounded value unless that lies within `2^-8` of
//! a rounding tie (tested against exact rational arithmetic in
//! `tests/suite/pipeline/snapping.rs`).
//!
//! `X = round((x' + w')·W·2^s / (2w'))`: `|x' + w'| <= (K + 1)·w'`, `K·W <= 2^14`,
//! `W <= 2^12`, `2^s <= 2^8`, so the numerator is below `(2^14 + 2^12)·2^31·2^8 < 2^54` in
//! `i64`. There is one reciprocal per vertex, `r = floor(2^63 / w')` (relative error below
//! `2^-32`); `floor((num + w')·r / 2^64)` is within one of the exact quotient and one exact
//! comparison each way corrects it, so `X` is exactly `round(num / 2w')`, ties half up, for
//! every `w'`. The window depth is `q = (z' + w')·r / 2^32 ≈ 2^32·(z + w)/(2w)`,
//! `0 <= q <= 2^32`, with an error below 2 units of `2^-32`. The clamps to `|x'| <= K·2^31` (the guard band) and
//! to `|z'| <= w'` change nothing under the guarantees and keep every product in range for
//! any other input.
//!
//! *32-bit form.* On 32-bit targets a vertex inside the view volume (`|x|, |y|, |z| <= w`)
//! is projected with 32-bit words (`Viewport::project_narrow`), to the same bits: there
//! every normalized component is in `[-w', w']` (an `i32`), `x' + w'`, `w' - y'` and
//! `z' + w'` are `u32`s in `[0, 2w']`, the numerators `u·W·2^s + w'` are below `2^53` and
//! the quotients (in `[0, W·2^s]`) come from the same estimate `floor(t·r / 2^64)`, formed
//! from the 32-bit halves of `t` and `r` by `32 x 32 -> 64`-bit products (middle sum below
//! `2^54`), and the same one correction. Other vertices take the 64-bit form.

use crate::math::{mul_i64_u64, recip63, ClipPosition, NARROW};
use crate::pipeline::ClipVertex;
use core::fmt;

/// Number of sub-pixel bits used for snapping (0..=8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SubPixelBits(u8);

impl SubPixelBits {
    /// 8 bits, like Direct3D and llvmpipe.
    pub const DEFAULT: SubPixelBits = SubPixelBits(8);

    /// `bits` sub-pixel bits; `None` above 8.
    pub const fn new(bits: u8) -> Option<SubPixelBits> {
        if bits <= 8 {
            Some(SubPixelBits(bits))
        } else {
            None
        }
    }

    /// The number of bits.
    pub const fn get(self) -> u32 {
        self.0 as u32
    }
}

impl Default for SubPixelBits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Largest admitted screen dimension in pixels.
pub const MAX_SCREEN_SIZE: u32 = 4096;

/// A side of the viewport.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// The horizontal side.
    Width,
    /// The vertical side.
    Height,
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Dimension::Width => "width",
            Dimension::Height => "height",
        })
    }
}

/// Why [`Viewport::new`] refused a size.
///
/// ```
/// use fixel::pipeline::viewport::{Dimension, SubPixelBits, Viewport, ViewportError};
/// let e = Viewport::new(320, 5000, SubPixelBits::DEFAULT).unwrap_err();
/// assert_eq!(e, ViewportError::Size { dimension: Dimension::Height, value: 5000, max: 4096 });
/// assert_eq!(e.to_string(), "the viewport height is 5000, it must be in 1..=4096");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ViewportError {
    /// A side is 0 or larger than `max` ([`MAX_SCREEN_SIZE`]).
    Size {
        /// Which side.
        dimension: Dimension,
        /// The size asked for, in pixels.
        value: u32,
        /// The largest admitted size (the smallest is 1).
        max: u32,
    },
}

impl fmt::Display for ViewportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ViewportError::Size {
                dimension,
                value,
                max,
            } => write!(
                f,
                "the viewport {dimension} is {value}, it must be in 1..={max}"
            ),
        }
    }
}

impl core::error::Error for ViewportError {}

/// The window a frame is rendered to: its size and the snapping precision.
///
/// Guarantees (checked by [`Viewport::new`]): `1 <= width, height <= 4096`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    // Compact (10 bytes): firmware keeps copies of it on small stacks. All are at most 16384.
    width: u16,
    height: u16,
    subpixel: SubPixelBits,
    guard_x: u16,
    guard_y: u16,
}

const _: () = assert!(core::mem::size_of::<Viewport>() == 10);

impl Viewport {
    /// A viewport of `width x height` pixels; [`ViewportError::Size`] when a side is 0 or
    /// above [`MAX_SCREEN_SIZE`] (the width is checked first).
    ///
    /// ```
    /// use fixel::pipeline::viewport::{Dimension, SubPixelBits, Viewport, ViewportError};
    /// let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    /// assert_eq!(vp.width(), 320);
    /// assert_eq!(
    ///     Viewport::new(0, 240, SubPixelBits::DEFAULT),
    ///     Err(ViewportError::Size { dimension: Dimension::Width, value: 0, max: 4096 })
    /// );
    /// let e = Viewport::new(5000, 240, SubPixelBits::DEFAULT).unwrap_err();
    /// assert_eq!(e.to_string(), "the viewport width is 5000, it must be in 1..=4096");
    /// ```
    pub const fn new(
        width: u32,
        height: u32,
        subpixel: SubPixelBits,
    ) -> Result<Viewport, ViewportError> {
        if width == 0 || width > MAX_SCREEN_SIZE {
            return Err(ViewportError::Size {
                dimension: Dimension::Width,
                value: width,
                max: MAX_SCREEN_SIZE,
            });
        }
        if height == 0 || height > MAX_SCREEN_SIZE {
            return Err(ViewportError::Size {
                dimension: Dimension::Height,
                value: height,
                max: MAX_SCREEN_SIZE,
            });
        }
        Ok(Viewport {
            width: width as u16,
            height: height as u16,
            subpixel,
            guard_x: (16384 / width) as u16,
            guard_y: (16384 / height) as u16,
        })
    }

    /// Width in pixels.
    pub const fn width(&self) -> u32 {
        self.width as u32
    }
    /// Height in pixels.
    pub const fn height(&self) -> u32 {
        self.height as u32
    }
    /// Sub-pixel bits.
    pub const fn subpixel(&self) -> SubPixelBits {
        self.subpixel
    }
    /// Guard-band factors `(K_x, K_y)`: a vertex is inside when `|x| <= K_x·w`, `|y| <= K_y·w`.
    pub const fn guard_band(&self) -> (i64, i64) {
        (self.guard_x as i64, self.guard_y as i64)
    }

    /// Classifies a clip position against the view volume and the guard band.
    ///
    /// Exact: every test is a comparison of two components or of a component with `±K·w`
    /// (in `i64` when `|w| < 2^47`, so `|K·w| < 2^61`; in `i128` otherwise), so nothing can
    /// overflow and the outcode agrees with the clipper's exact distances.
    #[inline]
    pub fn outcode(&self, p: &ClipPosition) -> Outcode {
        // No component is i64::MIN (the ClipPosition invariant): the negations cannot overflow.
        let [x, y, z, w] = p.to_bits();
        let mut c = 0u16;
        c |= (x < -w) as u16 * Outcode::LEFT;
        c |= (x > w) as u16 * Outcode::RIGHT;
        c |= (y < -w) as u16 * Outcode::BOTTOM;
        c |= (y > w) as u16 * Outcode::TOP;
        c |= (z < -w) as u16 * Outcode::NEAR;
        c |= (z > w) as u16 * Outcode::FAR;
        c |= (w < W_MIN) as u16 * Outcode::W_MIN;
        // Inside the view volume (the common case) is inside the guard band (`K >= 1`): the
        // products K·w are needed only outside it.
        if c & (Outcode::LEFT | Outcode::RIGHT | Outcode::BOTTOM | Outcode::TOP | Outcode::W_MIN)
            == 0
        {
            return Outcode(c);
        }
        let (gx, gy) = self.guard_band();
        let (l, r) = outside_guard(x, w, gx);
        let (b, t) = outside_guard(y, w, gy);
        c |= l as u16 * Outcode::GUARD_LEFT;
        c |= r as u16 * Outcode::GUARD_RIGHT;
        c |= b as u16 * Outcode::GUARD_BOTTOM;
        c |= t as u16 * Outcode::GUARD_TOP;
        Outcode(c)
    }

    /// Projects a vertex of a clipped polygon ([`crate::pipeline::clip`]): an input vertex
    /// exactly as [`Viewport::project`] does (so a vertex shared with an unclipped triangle
    /// snaps to the same point), a new one from its wide homogeneous coordinates.
    ///
    /// New vertices (components below `2^80`, `w > 0`): `X = floor(((x + w)·W·2^s + w) / 2w)`,
    /// the exact round-half-up of the projection of the stored point, with numerators below
    /// `2^101` in `i128`; the window depth `floor((z + w)·2^32 / 2w)` is exact too. The result
    /// is saturated to `|X|, |Y| <= 2^22` sub-pixel units, which the guard band guarantees
    /// anyway for the planes [`Outcode::MUST_CLIP`] asks for.
    ///
    /// ```
    /// use fixel::math::ClipPosition;
    /// use fixel::pipeline::clip::clip_triangle;
    /// use fixel::pipeline::viewport::{Outcode, SubPixelBits, Viewport};
    /// use fixel::pipeline::ClipVertex;
    /// let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
    /// let v = |x: f32, z: f32| ClipVertex::<0> { position: ClipPosition::from_f32([x, 0.0, z, 1.0]).unwrap(), varyings: [] };
    /// let poly = clip_triangle(&vp, [v(-0.5, 0.0), v(0.5, 0.0), v(0.0, -3.0)], Outcode::NEAR);
    /// let p = vp.project_clipped(&poly[2]); // x/w = 1/3 on the near plane
    /// assert_eq!((p.x / 2, p.depth), (((4.0 / 3.0) * 32.0 * 256.0_f64).round() as i32, 0));
    /// ```
    pub fn project_clipped<const N: usize>(
        &self,
        v: &crate::pipeline::clip::ClippedVertex<N>,
    ) -> ScreenVertex<N> {
        if let Some(input) = v.input() {
            return self.project(&input);
        }
        let (x, y, depth) = self.project_clipped_position(v.position_bits());
        ScreenVertex {
            x,
            y,
            depth,
            varyings: {
                let mut out = [0; N];
                for (o, l) in out.iter_mut().zip(v.varyings.iter()) {
                    *o = l.to_bits();
                }
                out
            },
        }
    }

    /// The snapped `x`, `y` and the depth of a new vertex of the clipper (wide homogeneous
    /// coordinates, [`Self::project_clipped`]); not generic over the lane count, so an image
    /// holds one copy.
    #[inline(never)]
    fn project_clipped_position(&self, [x, y, z, w]: [i128; 4]) -> (i32, i32, u32) {
        let w = w.max(1);
        let s = self.subpixel.get();
        let (wide, high) = (
            ((self.width as u32) << s) as i128,
            ((self.height as u32) << s) as i128,
        );
        let lim = 1i128 << 22;
        let sx = ((x + w) * wide + w).div_euclid(2 * w).clamp(-lim, lim);
        let sy = ((w - y) * high + w).div_euclid(2 * w).clamp(-lim, lim);
        let zc = z.clamp(-w, w);
        let q = (((zc + w) << 32) / (2 * w)).min(u32::MAX as i128);
        ((2 * sx) as i32, (2 * sy) as i32, q as u32)
    }

    /// Projects a vertex whose outcode has none of [`Outcode::MUST_CLIP`] set.
    ///
    /// The caller guarantees `w >= W_MIN`, `-w <= z <= w` and the guard band; the arithmetic
    /// cannot overflow for any input (module docs: the position is normalized, then clamped
    /// to the guard band and the depth range, which changes nothing under the guarantees).
    #[inline(always)]
    pub fn project<const N: usize>(&self, v: &ClipVertex<N>) -> ScreenVertex<N> {
        self.project_known(v, false)
    }

    /// [`Viewport::project`]; `in_volume` says that the vertex's outcode is 0 (inside the view
    /// volume, `w >= W_MIN`), which the 32-bit form then need not test again.
    #[inline(always)]
    pub(crate) fn project_known<const N: usize>(
        &self,
        v: &ClipVertex<N>,
        in_volume: bool,
    ) -> ScreenVertex<N> {
        let [x, y, z, w] = v.position.to_bits();
        let narrow = match (NARROW, in_volume) {
            (false, _) => None,
            (true, true) => self.project_narrow_inside(x, y, z, w),
            (true, false) => self.project_narrow(x, y, z, w),
        };
        let (sx, sy, depth) = match narrow {
            Some(p) => p,
            None => self.project_wide(x, y, z, w),
        };
        ScreenVertex {
            x: 2 * sx,
            y: 2 * sy,
            depth,
            varyings: {
                // Lane by lane (`map` is a loop through memory at opt-level "s").
                let mut out = [0; N];
                for (o, l) in out.iter_mut().zip(v.varyings.iter()) {
                    *o = l.to_bits();
                }
                out
            },
        }
    }

    /// [`Viewport::project`]'s snapped `X`, `Y` (sub-pixel units) and window depth of the
    /// position `(x, y, z, w)` (raw Q32.32), in 64-bit arithmetic (module docs). Out of line
    /// where the 32-bit form runs first: there it is the rare path.
    #[cfg_attr(not(target_pointer_width = "32"), inline(always))]
    #[cfg_attr(target_pointer_width = "32", inline(never))]
    fn project_wide(&self, x: i64, y: i64, z: i64, w: i64) -> (i32, i32, u32) {
        let w = w.max(W_MIN);
        // Normalize: w' = w·2^j in [2^30, 2^31) (module docs, "Projection arithmetic").
        // W_MIN <= w < 2^63: 1 <= lz <= 47.
        let lz = w.leading_zeros();
        let (x, y, z, w) = if lz < 33 {
            let j = 33 - lz;
            // Rounding can carry w' up to 2^31; one unit less keeps the reciprocal's range.
            let w = shr_round(w, j).min((1 << 31) - 1);
            (shr_round(x, j), shr_round(y, j), shr_round(z, j), w)
        } else {
            // j <= 14 and, in the guard band, |x|, |y| <= 2^14·2^30: no bit is lost.
            let j = lz - 33;
            (x << j, y << j, z << j, w << j)
        };
        // |x'| <= K·w' < K·2^31 in the guard band; clamping to that bound (a shift, no
        // product) changes nothing there and keeps any other input in range.
        let (gx, gy) = self.guard_band();
        let (lx, ly) = (gx << 31, gy << 31);
        let (x, y) = (x.clamp(-lx, lx), y.clamp(-ly, ly));
        let s = self.subpixel.get();
        // One reciprocal per vertex: r = floor(2^63 / w) (`recip63`), 2^32 < r <= 2^33 for
        // 2^30 <= w < 2^31. Then X = floor((num + w)·r / 2^64) ≈ round(num / 2w), with
        // |num + w| < 2^54: the high word of the exact 128-bit product (`mul_i64_u64`).
        let r = recip63(w as u32);
        // W·2^s and H·2^s are below 2^21: 32-bit shifts.
        let (wide, high) = (
            ((self.width as u32) << s) as i64,
            ((self.height as u32) << s) as i64,
        );
        // In the guard band |X| <= 12288·2^8 < 2^22 sub-pixel units; other input is held there.
        let lim = 1 << 22;
        let sx = snap((x + w) * wide + w, w, r).clamp(-lim, lim);
        let sy = snap((w - y) * high + w, w, r).clamp(-lim, lim);
        let zc = z.clamp(-w, w);
        // q = (z + w)/(2w) in Q0.32 = (z + w)·r / 2^32, with 0 <= z + w <= 2w < 2^32, so the
        // product is below 2^65 and q = product >> 32 is below 2^33 before the clamp to 2^32.
        let (qh, ql) = mul_i64_u64(zc + w, r);
        let q = (((qh as u64) << 32) | (ql >> 32)).min(1 << 32);
        (sx as i32, sy as i32, q.min(u32::MAX as u64) as u32)
    }

    /// [`Viewport::project_wide`] in 32-bit arithmetic for a position inside the view volume
    /// (`|x|, |y|, |z| <= w`, the common case), `None` otherwise (and where normalization
    /// rounds `w'` up to `2^31`): the same bits, for the targets whose 64-bit arithmetic takes
    /// several instructions ([`NARROW`]).
    ///
    /// Inside the volume every normalized component is in `[-w', w']` (rounding half up is
    /// monotonic, and `shr_round(-w) >= -shr_round(w)`), so each fits an `i32`, the clamps to
    /// the guard band and of `z'` change nothing, and `x' + w'`, `w' - y'`, `z' + w'` are
    /// `u32`s in `[0, 2w']`. Normalization takes the low words only: for `w >= 2^31`
    /// (`lz < 33`, `j = 33 - lz`) `c·2^(lz - 1)` does not overflow (`|c| <= w < 2^(64 - lz)`),
    /// its high word is `floor(c / 2^j)` and bit 31 of its low word the rounding bit `j - 1`;
    /// for `w < 2^31` the left shift by `lz - 33 <= 14` stays below `2^31`. The quotients
    /// are [`narrow_quotient`]'s, the depth the same `floor((z' + w')·r / 2^32)` with
    /// `r = 2^32·rh + rl`, `rh <= 2`.
    #[inline(always)]
    fn project_narrow(&self, x: i64, y: i64, z: i64, w: i64) -> Option<(i32, i32, u32)> {
        let w = w.max(W_MIN);
        // c + w is in [0, 2w] exactly when -w <= c <= w; below, it wraps past 2^63 + w > 2w
        // (c > i64::MIN), above it is past 2w without wrapping.
        let d = (w as u64) << 1;
        let inside = |c: i64| c.wrapping_add(w) as u64 <= d;
        if !(inside(x) && inside(y) && inside(z)) {
            return None;
        }
        self.project_narrow_inside(x, y, z, w)
    }

    /// [`Viewport::project_narrow`] of a position known to be inside the view volume
    /// (`|x|, |y|, |z| <= w` and `w >= W_MIN`, an outcode of 0).
    #[inline(always)]
    fn project_narrow_inside(&self, x: i64, y: i64, z: i64, w: i64) -> Option<(i32, i32, u32)> {
        let lz = w.leading_zeros();
        let norm = |c: i64| -> i32 {
            if lz < 33 {
                let k = lz - 1;
                let (hi, lo) = ((c >> 32) as i32, c as u32);
                let h = (hi << k) | ((lo >> 1) >> (31 - k)) as i32;
                h.wrapping_add(((lo << k) >> 31) as i32)
            } else {
                (c as i32) << (lz - 33)
            }
        };
        let wn = norm(w);
        // Rounding carried w' to 2^31 (wrapped to i32::MIN): the 64-bit form clamps it.
        if wn < 0 {
            return None;
        }
        let (xn, yn, zn) = (norm(x), norm(y), norm(z));
        let w = wn as u32;
        let r = recip63(w);
        let s = self.subpixel.get();
        let (wide, high) = ((self.width as u32) << s, (self.height as u32) << s);
        let d = w << 1;
        let sx = narrow_quotient((xn as u32).wrapping_add(w), wide, w, d, r);
        let sy = narrow_quotient(w.wrapping_sub(yn as u32), high, w, d, r);
        // 0 <= z' + w' <= 2w' < 2^32; the product's bits 32.. are below 2^33.
        let (rh, rl) = ((r >> 32) as u32, r as u32);
        let zw = (zn as u32).wrapping_add(w);
        let q = zw as u64 * rh as u64 + ((zw as u64 * rl as u64) >> 32);
        Some((sx as i32, sy as i32, q.min(u32::MAX as u64) as u32))
    }
}

/// `floor((u·k + w) / d)` for `d = 2w` in `[2^31, 2^32)`, `k < 2^21` and `r = floor(2^64 / d)`
/// (`2^32 < r <= 2^33`), with 32 x 32 -> 64-bit products only: the estimate
/// `floor(t·r / 2^64)` of [`snap`] from the 32-bit halves of `t = u·k + w < 2^53` and of `r`,
/// then its one correction (the estimate is at most one low: `r <= 2^64/d` and
/// `t·(2^64/d - r) / 2^64 < t / 2^64 < 1`).
#[inline(always)]
fn narrow_quotient(u: u32, k: u32, w: u32, d: u32, r: u64) -> u32 {
    let t = u as u64 * k as u64 + w as u64;
    let (th, tl) = ((t >> 32) as u32, t as u32);
    let (rh, rl) = ((r >> 32) as u32, r as u32);
    // t·r = th·rh·2^64 + (th·rl + tl·rh)·2^32 + tl·rl; the middle sum is below 2^54.
    let mid = th as u64 * rl as u64 + tl as u64 * rh as u64 + ((tl as u64 * rl as u64) >> 32);
    let mut q = th * rh + (mid >> 32) as u32;
    // t - q·d is in [0, 2d).
    if t - q as u64 * d as u64 >= d as u64 {
        q += 1;
    }
    q
}

/// `v / 2^j` rounded half up, for `1 <= j <= 33` (no intermediate sum, so no overflow).
#[inline(always)]
fn shr_round(v: i64, j: u32) -> i64 {
    let t = v >> (j - 1);
    (t >> 1) + (t & 1)
}

/// `(c < -K·w, c > K·w)` exactly, for `0 < K <= 2^14` and components other than `i64::MIN`.
#[inline(always)]
fn outside_guard(c: i64, w: i64, k: i64) -> (bool, bool) {
    if w >> 47 == w >> 63 {
        // |w| < 2^47: |K·w| < 2^61.
        let kw = k * w;
        (c < -kw, c > kw)
    } else {
        let kw = k as i128 * w as i128;
        ((c as i128) < -kw, c as i128 > kw)
    }
}

/// `floor(t / 2w)` from the reciprocal estimate `floor(t·r / 2^64)`, `r = floor(2^63 / w)`.
///
/// `r` is slightly small, so the estimate can be one too low (`t > 0`) or one too high
/// (`t < 0`); one exact comparison each way makes it the correctly rounded quotient, so ties
/// round half up for every `w` (not only powers of two). `|q| < 2^23` and `2w < 2^32`, so
/// `q·2w < 2^55`.
#[inline(always)]
fn snap(t: i64, w: i64, r: u64) -> i64 {
    let (mut q, _) = mul_i64_u64(t, r);
    let d = 2 * w;
    // The remainder of the estimate, `t - q·d` (one product): `(q + 1)·d <= t` is `rem >= d`,
    // and after that correction `q·d > t` is `rem < 0`.
    let mut rem = t - q * d;
    if rem >= d {
        q += 1;
        rem -= d;
    }
    q -= (rem < 0) as i64;
    q
}

/// Smallest admitted `w`, `2^-16` (raw Q32.32): clipping enforces `w >= W_MIN`.
pub const W_MIN: i64 = 1 << 16;

/// Which clip planes and guard-band planes a vertex is outside of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Outcode(pub u16);

impl Outcode {
    /// `x < -w`
    pub const LEFT: u16 = 1;
    /// `x > w`
    pub const RIGHT: u16 = 2;
    /// `y < -w`
    pub const BOTTOM: u16 = 4;
    /// `y > w`
    pub const TOP: u16 = 8;
    /// `z < -w` (in front of the near plane)
    pub const NEAR: u16 = 16;
    /// `z > w` (beyond the far plane)
    pub const FAR: u16 = 32;
    /// `w < 2^-16` (at or behind the eye)
    pub const W_MIN: u16 = 64;
    /// `x < -K_x·w`
    pub const GUARD_LEFT: u16 = 128;
    /// `x > K_x·w`
    pub const GUARD_RIGHT: u16 = 256;
    /// `y < -K_y·w`
    pub const GUARD_BOTTOM: u16 = 512;
    /// `y > K_y·w`
    pub const GUARD_TOP: u16 = 1024;
    /// Not a position: the vertex shader could not represent the vertex.
    pub const INVALID: u16 = 0x8000;
    /// The planes a triangle is clipped against when a vertex is outside them.
    pub const MUST_CLIP: u16 = Self::NEAR
        | Self::FAR
        | Self::W_MIN
        | Self::GUARD_LEFT
        | Self::GUARD_RIGHT
        | Self::GUARD_BOTTOM
        | Self::GUARD_TOP;
    /// The planes used for trivial rejection (all vertices outside one of them).
    pub const REJECT: u16 =
        Self::LEFT | Self::RIGHT | Self::BOTTOM | Self::TOP | Self::NEAR | Self::FAR | Self::W_MIN;
}

/// A projected vertex: snapped position in half sub-pixel units, window depth and varyings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScreenVertex<const N: usize> {
    /// x in half sub-pixel units (`2^-(s+1)` pixel), even, `|x| < 2^23`.
    pub x: i32,
    /// y in half sub-pixel units, even, `|y| < 2^23`.
    pub y: i32,
    /// Window depth, Q0.32 in `[0, 2^32 - 1]` (the far plane saturates to `2^32 - 1`).
    pub depth: u32,
    /// Raw Q16.16 varyings.
    pub varyings: [i32; N],
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cv(x: f32, y: f32, z: f32, w: f32) -> ClipVertex<0> {
        ClipVertex {
            position: ClipPosition::from_f32([x, y, z, w]).unwrap(),
            varyings: [],
        }
    }

    fn raw(p: [i64; 4]) -> ClipVertex<0> {
        ClipVertex {
            position: ClipPosition::from_bits(p).unwrap(),
            varyings: [],
        }
    }

    #[test]
    fn corners_and_centre_snap_exactly() {
        let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
        let c = vp.project(&cv(-1.0, 1.0, -1.0, 1.0));
        assert_eq!((c.x, c.y, c.depth), (0, 0, 0));
        let c = vp.project(&cv(1.0, -1.0, 1.0, 1.0));
        assert_eq!((c.x, c.y, c.depth), (320 * 512, 240 * 512, u32::MAX));
        let c = vp.project(&cv(0.0, 0.0, 0.0, 2.0));
        assert_eq!((c.x, c.y, c.depth), (160 * 512, 120 * 512, 1 << 31));
        // The same corner at the smallest and the largest w: normalization is exact here.
        for w in [W_MIN, 1 << 40, i64::MAX / 2] {
            let c = vp.project(&raw([w, -w, 0, w]));
            assert_eq!((c.x, c.y), (320 * 512, 240 * 512), "w = {w}");
        }
    }

    #[test]
    fn guard_band_extremes_stay_in_exact_range() {
        for size in [1u32, 7, 240, 320, 4096] {
            for s in 0..=8 {
                let vp = Viewport::new(size, size, SubPixelBits::new(s).unwrap()).unwrap();
                let (k, _) = vp.guard_band();
                for w in [
                    W_MIN,
                    W_MIN + 1,
                    1 << 29,
                    (1 << 30) - 1,
                    1 << 32,
                    i64::MAX / k,
                ] {
                    for x in [k * w, -k * w] {
                        let v = raw([x, x, 0, w]);
                        assert_eq!(vp.outcode(&v.position).0 & Outcode::MUST_CLIP, 0);
                        let p = vp.project(&v);
                        assert!(p.x.unsigned_abs() < 1 << 23 && p.y.unsigned_abs() < 1 << 23);
                    }
                }
            }
        }
    }

    #[test]
    fn projection_of_any_position_does_not_overflow() {
        // Outside the caller's guarantees the result is meaningless, but nothing overflows
        // (overflow checks are on in tests).
        let vp = Viewport::new(4096, 1, SubPixelBits::DEFAULT).unwrap();
        let c = [
            i64::MIN + 1,
            -(1 << 62),
            -1,
            0,
            1,
            1 << 16,
            1 << 40,
            i64::MAX,
        ];
        for x in c {
            for z in c {
                for w in c {
                    let v = raw([x, -x, z, w]);
                    let _ = vp.outcode(&v.position);
                    let p = vp.project(&v);
                    assert!(p.x.unsigned_abs() <= 1 << 23 && p.y.unsigned_abs() <= 1 << 23);
                }
            }
        }
    }

    /// The 32-bit projection gives the 64-bit one's bits wherever it applies (tested on
    /// every host: the 32-bit targets use it), for `w` over its whole range.
    #[test]
    fn narrow_projection_matches_the_wide_one() {
        let mut next = crate::math::xorshift(0x853c_49e6_748f_ea9bu64);
        let mut narrow_cases = 0;
        for i in 0..400_000u32 {
            let size = [1u32, 7, 240, 320, 4096][i as usize % 5];
            let height = [240u32, 1, 4096, 17][(i / 5) as usize % 4];
            let s = (next() % 9) as u8;
            let vp = Viewport::new(size, height, SubPixelBits::new(s).unwrap()).unwrap();
            let w = match i % 9 {
                0 => W_MIN,
                1 => (1 << 31) - 1,
                2 => 1 << 31,
                3 => i64::MAX,
                // Rounds up to w' = 2^31 (the 64-bit form clamps it).
                4 => (1i64 << 40) - 1,
                _ => ((next() >> 1) >> (next() % 47)) as i64,
            }
            .max(1);
            let c = |v: u64| match v % 8 {
                0 => w,
                1 => -w,
                2 => w.saturating_add(1),
                3 => -w.saturating_add(1),
                _ => (v >> 8) as i64 % w.saturating_add(2) * if v & 16 == 0 { 1 } else { -1 },
            };
            let (x, y, z) = (c(next()), c(next()), c(next()));
            let wide = vp.project_wide(x, y, z, w);
            let narrow = vp.project_narrow(x, y, z, w);
            let wm = w.max(W_MIN);
            let inside = [x, y, z].iter().all(|c| c.abs() <= wm);
            assert!(narrow.is_none() || inside, "{x} {y} {z} {w}");
            if let Some(n) = narrow {
                assert_eq!(n, wide, "{x} {y} {z} {w} {size}x{height} s {s}");
                narrow_cases += 1;
            } else if inside {
                // Only where w' rounds up to 2^31.
                let lz = wm.leading_zeros();
                assert!(
                    lz < 33 && shr_round(wm, 33 - lz) == 1 << 31,
                    "{x} {y} {z} {w}"
                );
            }
        }
        assert!(narrow_cases > 100_000, "{narrow_cases}");
    }

    #[test]
    fn outcodes() {
        let vp = Viewport::new(100, 100, SubPixelBits::DEFAULT).unwrap();
        let o = |x: f32, y: f32, z: f32, w: f32| vp.outcode(&cv(x, y, z, w).position).0;
        assert_eq!(o(0.0, 0.0, 0.0, 1.0), 0);
        assert_eq!(o(2.0, 0.0, 0.0, 1.0), Outcode::RIGHT);
        assert_eq!(o(0.0, 0.0, -2.0, 1.0), Outcode::NEAR);
        assert_eq!(o(0.0, 0.0, 0.0, -1.0) & Outcode::W_MIN, Outcode::W_MIN);
        assert_eq!(
            o(-200.0, 0.0, 0.0, 1.0),
            Outcode::LEFT | Outcode::GUARD_LEFT
        );
        // The largest components: far outside on two sides, and (with the product K·w past
        // the i64 range, saturated) inside.
        let big = raw([i64::MAX, i64::MIN + 1, 0, 1 << 40]);
        let c = vp.outcode(&big.position).0;
        assert_eq!(
            c & (Outcode::GUARD_RIGHT | Outcode::GUARD_BOTTOM),
            Outcode::GUARD_RIGHT | Outcode::GUARD_BOTTOM
        );
        let huge_w = raw([i64::MAX, 0, 0, i64::MAX]);
        assert_eq!(vp.outcode(&huge_w.position).0 & Outcode::MUST_CLIP, 0);
    }
}
