//! Edge functions: the integer widths they are computed in, their values at a pixel centre,
//! and the covered span of a row (module docs of [`crate::pipeline::raster`]).

use crate::math::{div_capped, SOFT_DIVIDE};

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
    /// Rows find their spans by [`clip_span_stepped`] instead of [`clip_span`]: `i32` edges
    /// where there is no hardware divider.
    const STEPPED: bool;
    /// `self + d·k`, exact for the values [`clip_span_stepped`] forms (edge values at pixel
    /// centres of the tile-clipped bounding box).
    fn madd(self, d: Self, k: i32) -> Self;
}

impl EdgeInt for i32 {
    const STEPPED: bool = SOFT_DIVIDE;
    #[inline(always)]
    fn madd(self, d: Self, k: i32) -> Self {
        self.wrapping_add(d.wrapping_mul(k))
    }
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
    // A 64-bit product is a runtime call on the cores without a divider: the rare `i64` rows
    // keep the restoring division.
    const STEPPED: bool = false;
    #[inline(always)]
    fn madd(self, d: Self, k: i32) -> Self {
        self.wrapping_add(d.wrapping_mul(k as i64))
    }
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
pub(super) fn clip_span<E: EdgeInt>(e: E, ex: E, n: i32, lo: &mut i32, hi: &mut i32) -> bool {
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

/// [`clip_span`] without a division, for cores that have no divider: the edge's boundary on
/// this row is searched for from `guess`, its position on the previous row (`0 <= guess < n`),
/// one pixel at a time, and `guess` is updated.
///
/// With `ex != 0` the edge value `f(x) = e + x·ex` is strictly monotonic along the row, so
/// "`x` is on the far side of the boundary" (`f(x) >= 0` for a rising edge, `ex > 0`, whose
/// boundary is the first covered pixel; `f(x) < 0` for a falling one, whose boundary is one
/// past the last) is false up to some `b` in `0..=n` and true from it: the search finds
/// exactly that `b`, the same bound the divisions of [`clip_span`] give. It evaluates `f` only
/// at pixels `0..n` of the row, centres of the tile-clipped bounding box, where the edge
/// values are exact in `E` (module docs). The boundary of a straight edge moves the same way
/// on every row, so the steps of all rows of a triangle add up to at most `n` plus one per
/// row and edge.
#[inline(always)]
pub(super) fn clip_span_stepped<E: EdgeInt>(
    e: E,
    ex: E,
    n: i32,
    guess: &mut i32,
    lo: &mut i32,
    hi: &mut i32,
) -> bool {
    let rising = ex.is_pos();
    if !rising && !ex.is_neg() {
        // A horizontal edge: the whole row or none of it.
        return !e.is_neg();
    }
    // The far side of the boundary: covered for a rising edge, uncovered for a falling one.
    let far = |v: E| v.is_neg() != rising;
    let mut x = *guess;
    let mut v = e.madd(ex, x);
    if far(v) {
        // Left while the pixel before is on the far side too.
        while x > 0 {
            let w = v.madd(ex, -1);
            if !far(w) {
                break;
            }
            x -= 1;
            v = w;
        }
    } else {
        // Right to the first pixel on the far side, or the row's end.
        loop {
            x += 1;
            if x == n {
                break;
            }
            v = v.step(ex);
            if far(v) {
                break;
            }
        }
    }
    let b = x;
    *guess = b.min(n - 1);
    if rising {
        *lo = (*lo).max(b);
    } else {
        *hi = (*hi).min(b);
    }
    // A falling edge that fails at the row's first pixel fails on all of it.
    rising || b > 0
}

/// The edge `a -> b` of a set-up triangle at the centre `(ox, oy)`, with its steps per pixel:
/// `E = (b.x - a.x)(oy - a.y) - (b.y - a.y)(ox - a.x)`, minus 1 unless the edge is top-left
/// (module docs), and `E(x + 1) - E(x)`, `E(y + 1) - E(y)`.
#[inline(always)]
pub(super) fn edge<E: EdgeInt>(a: (i32, i32), b: (i32, i32), ox: i32, oy: i32, sh: u32) -> [E; 3] {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    // `dy < 0 || (dy == 0 && dx > 0)`: `dy - 1` is negative for `dy <= 0`, `dy | -dx` for
    // `dy < 0` or `dx > 0`.
    let top_left = (dy.wrapping_sub(1) & (dy | dx.wrapping_neg())) < 0;
    let e = E::mul(dx, oy - a.1)
        .step(E::mul(-dy, ox - a.0))
        .bias(!top_left);
    [e, E::mul(-dy, 1 << sh), E::mul(dx, 1 << sh)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free top-left test of [`edge`] is `dy < 0 || (dy == 0 && dx > 0)`.
    #[test]
    fn top_left_from_sign_bits() {
        let near = [
            -(1 << 24) + 1,
            -(1 << 23),
            -2,
            -1,
            0,
            1,
            2,
            1 << 23,
            (1 << 24) - 1,
        ];
        for dx in near {
            for dy in near {
                let [e, _, _] = edge::<i64>((0, 0), (dx, dy), 0, 0, 1);
                let top_left = dy < 0 || (dy == 0 && dx > 0);
                // At the edge's own start the value is 0, so the bias alone is left.
                assert_eq!(e, if top_left { 0 } else { -1 }, "dx {dx} dy {dy}");
            }
        }
    }

    /// The stepped search finds the bounds of the divisions from every starting guess.
    #[test]
    fn stepped_spans_match_the_divisions() {
        let mut next = crate::math::xorshift(0x9e37_79b9_7f4a_7c15u64);
        for i in 0..200_000 {
            let n = 1 + (next() % if i % 2 == 0 { 24 } else { 4096 }) as i32;
            // Steps up to 2^23, and edge values that stay inside i32 over the row.
            let ex = match next() % 8 {
                0 => 0,
                1 => (next() % 8) as i32 - 4,
                _ => (next() % (1 << 24)) as i32 - (1 << 23),
            };
            let span = ex as i64 * (n as i64 - 1);
            let room = (i32::MAX as i64 - span.abs()).max(0) as u64;
            let e0 = (next() % (2 * room + 1)) as i64 - room as i64;
            let e = (e0 - span / 2) as i32;
            if (e as i64 + span).abs() > i32::MAX as i64 {
                continue;
            }
            let (mut lo, mut hi) = ((next() % 3) as i32, n - (next() % 3) as i32);
            let (lo0, hi0) = (lo, hi);
            let want = clip_span(e, ex, n, &mut lo, &mut hi);
            let mut guess = (next() % n as u64) as i32;
            let (mut slo, mut shi) = (lo0, hi0);
            let got = clip_span_stepped(e, ex, n, &mut guess, &mut slo, &mut shi);
            // Both exclude the row, or both give the same span.
            let (want, got) = (want && lo < hi, got && slo < shi);
            assert_eq!(got, want, "e {e} ex {ex} n {n}");
            if want {
                assert_eq!((slo, shi), (lo, hi), "e {e} ex {ex} n {n}");
                assert!((0..n).contains(&guess));
            }
        }
    }
}
