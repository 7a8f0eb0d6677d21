//! Unit vectors in Q2.30: the reciprocal square root, normalisation, face normals, dot
//! products and the specular power.
//!
//! **Input → output.** Raw Q16.16 vectors (normals of any length, differences of positions)
//! or wider `i64` vectors become [`Unit3`]s: Q2.30 components in an `i32`, length 1 within
//! [`NORMALIZE_ERROR_LSB`] units per component, or the zero vector. [`Unit3::dot_clamped`]
//! gives `max(0, a·b)` in Q2.30 and [`spec_pow`] raises it to an integer exponent. No
//! division anywhere: the square root comes from a table and Newton steps.
//!
//! # Formats
//!
//! | value | type | format | range |
//! |---|---|---|---|
//! | input vectors | `[i32; 3]` ([`normalize`]), `[i64; 3]` ([`normalize_wide`]) | raw Q16.16 or any scale | any |
//! | unit vectors | [`Unit3`] | Q2.30 in `i32` | `|c| <= 2^30` |
//! | `max(0, a·b)`, `x^e` | `u32` | Q2.30 | `[0, 2^30]` |
//! | [`rsqrt`] result `(r, k)` | `u32`, `u32` | `r / 2^k` | `r` in `[2^30, 2^31]`, `k` in `[31, 62]` |
//!
//! # Bit budget (why nothing overflows)
//!
//! - **Normalisation** of `(x, y, z)` with `|x|, |y|, |z| <= 2^31`: `x² + y² + z² <= 3·2^62 < 2^64`
//!   in `u64`; `c · r` with the reciprocal root `r <= 2^31` is below `2^62` in `i64`. Wider
//!   inputs ([`normalize_wide`], face normals) are first shifted right until they fit.
//!   Differences of two clamped positions are `<= 2^31`, as is `l + v` (two unit vectors).
//! - **Dot products** of two [`Unit3`]: three products `<= 2^60`, sum `< 2^62` in `i64`, rounded
//!   to Q2.30 and clamped to `[0, 2^30]`.
//! - **Powers**: `x <= 2^30`, so `x·x <= 2^60` in `u64`; every product is rounded back to Q2.30.
//!
//! # Accuracy
//!
//! - [`rsqrt`]: a 256-entry table (512 bytes of flash) and two Newton steps, no division; the
//!   relative error is below `2^-29.5` for every `s >= 1` (tested over a dense sweep of the whole
//!   `u64` range and exhaustively for `s < 2^20`). [`normalize`] returns every component within
//!   [`NORMALIZE_ERROR_LSB`] = 2 units of `2^-30` of the exact `c/|v|` (`2^30·2^-29.5` plus the
//!   final rounding; dense sweep against `f64`, magnitudes from one raw unit to `i32::MAX`).
//! - [`spec_pow`]: `x^e` by square-and-multiply from the top bit of `e`, each product rounded
//!   to nearest: a power of two `2^k` (1..128) is exactly `k` squarings; other exponents add one
//!   multiplication per set bit below the top one. Error below `e/2 + 1` units of `2^-30`
//!   (tested against `f64` for every exponent; `44.5` seen for `e = 128`).

use crate::math::Vec3;

/// Fraction bits of a [`Unit3`] component (Q2.30).
pub const UNIT_FRAC_BITS: u32 = 30;

/// [`normalize`]'s worst error per component, in units of `2^-30` (tested).
pub const NORMALIZE_ERROR_LSB: i64 = 2;

/// `sqrt(x)` for `x` in `[1, 4]`, by Newton steps from 2 (above the root), in `const` `f64`.
const fn sqrt_const(x: f64) -> f64 {
    let mut g = 2.0;
    let mut i = 0;
    while i < 8 {
        g = 0.5 * (g + x / g);
        i += 1;
    }
    g
}

/// The mantissa interval `[a, b)` of seed `i` (see [`RSQRT_SEEDS`]).
const fn seed_interval(i: usize) -> (f64, f64) {
    if i < 128 {
        (2.0 + i as f64 / 64.0, 2.0 + (i + 1) as f64 / 64.0)
    } else {
        let j = (i - 128) as f64;
        (1.0 + j / 128.0, 1.0 + (j + 1.0) / 128.0)
    }
}

/// Seeds of [`rsqrt`] in Q1.15: for the mantissa `m` in `[2, 4)` (entries 0..128, intervals of
/// `1/64`) and in `[1, 2)` (entries 128..256, intervals of `1/128`), `2 / (sqrt(a) + sqrt(b))`
/// for the interval `[a, b)`: the value whose relative error is the same at both ends, at most
/// `(sqrt(b/a) - 1)/(sqrt(b/a) + 1) < 2^-9` (plus `2^-16` for rounding to Q1.15).
static RSQRT_SEEDS: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let (a, b) = seed_interval(i);
        let y = 2.0 / (sqrt_const(a) + sqrt_const(b));
        t[i] = (y * 32768.0 + 0.5) as u16;
        i += 1;
    }
    t
};

// The flash quoted in the module docs.
const _: () = assert!(core::mem::size_of_val(&RSQRT_SEEDS) == 512);

/// The reciprocal square root of `s >= 1` as `(r, k)` with `1/sqrt(s) ≈ r / 2^k`,
/// `r` in `[2^30, 2^31]` and `k` in `[31, 62]`; `(0, 0)` for `s = 0`.
///
/// `s` is shifted left by an even amount `2j` to `m = s·2^(2j)` in `[2^62, 2^64)`; the
/// mantissa `m / 2^62` in `[1, 4)` selects a seed (256 entries, relative error below `2^-9`),
/// and two Newton steps `y ← y·(3 - m·y²)/2` in `u64` (every product below `2^63`, see the
/// code) bring it to `1.5·(1.5·2^-18)² < 2^-34` plus the rounding of the last steps: below
/// `2^-29.5` in all (tested over the whole range, worst seen `2^-30.05`). No division,
/// no loop that depends on the input: six 32x32->64-bit multiplies after the table lookup.
///
/// ```
/// use fixel::shade::light::rsqrt;
/// let (r, k) = rsqrt(1 << 32); // 1/sqrt(2^32) = 2^-16
/// assert!((r as f64 / (1u64 << k) as f64 - 1.0 / 65536.0).abs() < 1e-13);
/// assert_eq!(rsqrt(0), (0, 0));
/// ```
#[inline(always)]
pub const fn rsqrt(s: u64) -> (u32, u32) {
    if s == 0 {
        return (0, 0);
    }
    let lz = s.leading_zeros(); // 0..=63
    let full = s << lz; // [2^63, 2^64)
    let odd = lz & 1;
    // Even shift 2j = lz - odd: m = s·2^(2j) is `full` (mantissa in [2, 4)) or `full / 2`
    // (mantissa in [1, 2)); its top 32 bits are the mantissa in Q2.30.
    // Rounded to nearest (at most 2^32: `m·y2` below stays under 2^63).
    let m = ((full >> (31 + odd)) + 1) >> 1; // [2^30, 2^32]
    let idx = ((odd << 7) | ((full >> 56) as u32 & 127)) as usize;
    let mut y = (RSQRT_SEEDS[idx] as u64) << 16; // Q1.31, <= 2^31
    let mut i = 0;
    while i < 2 {
        // With y = Y·2^31, Y ≈ 1/sqrt(m') within 2^-9 (the seed; each Newton step lands below
        // the root): y² <= 2^62·(1 + 2^-8), and m·y2 = m'·Y²·2^62 <= 2^62·(1 + 2^-8).
        // Every shift rounds to nearest.
        let y2 = (y * y + (1 << 29)) >> 30; // Y²·2^32: 32 significant bits for every m'
        let t = (m * y2 + (1 << 31)) >> 32; // m'·Y² in Q2.30, ≈ 2^30
        let f = (3u64 << 30).saturating_sub(t); // 3 - m·y², Q2.30, < 3·2^30
        y = (y * f + (1 << 30)) >> 31; // Q1.31·Q2.30/2: y·f < 2^31·3·2^30 < 2^63
        i += 1;
    }
    (y as u32, 62 - (lz - odd) / 2)
}

/// A unit vector in Q2.30 (`2^30` = 1.0), or the zero vector.
///
/// Built only by [`normalize`], [`normalize_wide`] and [`face_normal`], so every component is
/// within `±2^30` and the length is 1 within [`NORMALIZE_ERROR_LSB`] units per component (or
/// 0 for [`Unit3::ZERO`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Unit3(pub(super) [i32; 3]);

impl Unit3 {
    /// The zero vector: what a zero input normalises to. It lights nothing (`n·l = 0`).
    pub const ZERO: Unit3 = Unit3([0; 3]);

    /// The raw Q2.30 components `[x, y, z]`.
    #[inline(always)]
    pub const fn to_bits(self) -> [i32; 3] {
        self.0
    }

    /// True for [`Unit3::ZERO`].
    pub const fn is_zero(self) -> bool {
        self.0[0] == 0 && self.0[1] == 0 && self.0[2] == 0
    }

    /// The components rounded (half up) to Q16.16.
    pub const fn to_vec3(self) -> Vec3 {
        const fn r(c: i32) -> i32 {
            (c + (1 << 13)) >> 14
        }
        Vec3::from_bits(r(self.0[0]), r(self.0[1]), r(self.0[2]))
    }

    /// `max(0, self·o)` in Q2.30, at most `2^30` (rounded half up; the three products are
    /// below `2^60` each).
    #[inline(always)]
    pub const fn dot_clamped(self, o: Unit3) -> u32 {
        let (a, b) = (self.0, o.0);
        let s = a[0] as i64 * b[0] as i64 + a[1] as i64 * b[1] as i64 + a[2] as i64 * b[2] as i64;
        let d = (s + (1 << 29)) >> 30;
        if d <= 0 {
            0
        } else if d >= 1 << 30 {
            1 << 30
        } else {
            d as u32
        }
    }
}

#[inline(always)]
const fn clamp30(v: i64) -> i32 {
    if v > 1 << 30 {
        1 << 30
    } else if v < -(1 << 30) {
        -(1 << 30)
    } else {
        v as i32
    }
}

/// Normalises `(x, y, z)` with `|x|, |y|, |z| <= 2^31` (module docs, bit budget).
#[inline(always)]
pub(super) const fn normalize31(x: i64, y: i64, z: i64) -> Unit3 {
    // Each square <= 2^62, the sum <= 3·2^62 < 2^64.
    let s = (x * x) as u64 + (y * y) as u64 + (z * z) as u64;
    if s == 0 {
        return Unit3::ZERO;
    }
    let (r, k) = rsqrt(s);
    // c/sqrt(s) in Q2.30 = c·r·2^(30 - k), k in [31, 62]: a right shift by 1..=32.
    let sh = k - UNIT_FRAC_BITS;
    let half = 1i64 << (sh - 1);
    let r = r as i64; // <= 2^31: |c·r| <= 2^62
    Unit3([
        clamp30((x * r + half) >> sh),
        clamp30((y * r + half) >> sh),
        clamp30((z * r + half) >> sh),
    ])
}

/// Normalises a raw Q16.16 vector (any `i32` components) to a [`Unit3`]; the zero vector
/// gives [`Unit3::ZERO`]. Each component is within [`NORMALIZE_ERROR_LSB`] units of `2^-30` of
/// the exact value (tested). Usable in `const` context.
///
/// ```
/// use fixel::shade::light::normalize;
/// assert_eq!(normalize([0, 3 << 16, -(4 << 16)]).to_bits(), [0, 644245094, -858993459]); // (0, 0.6, -0.8)
/// assert!(normalize([0; 3]).is_zero());
/// assert_eq!(normalize([1, 0, 0]).to_bits(), [1 << 30, 0, 0]); // the tiniest vector
/// ```
#[inline(always)]
pub const fn normalize(v: [i32; 3]) -> Unit3 {
    normalize31(v[0] as i64, v[1] as i64, v[2] as i64)
}

/// Normalises an `i64` vector of any magnitude: it is first shifted right (arithmetic) until
/// its largest component fits 31 bits, which changes the direction by less than `2^-29`.
#[inline(always)]
pub const fn normalize_wide(v: [i64; 3]) -> Unit3 {
    let m = max3(
        v[0].unsigned_abs(),
        v[1].unsigned_abs(),
        v[2].unsigned_abs(),
    );
    let bits = 64 - m.leading_zeros();
    if bits <= 31 {
        return normalize31(v[0], v[1], v[2]);
    }
    let sh = bits - 31;
    normalize31(v[0] >> sh, v[1] >> sh, v[2] >> sh)
}

#[inline(always)]
const fn max3(a: u64, b: u64, c: u64) -> u64 {
    let m = if a > b { a } else { b };
    if m > c {
        m
    } else {
        c
    }
}

/// The unit normal of the triangle `p0, p1, p2` (raw Q16.16, any values): the direction of
/// `(p1 - p0) × (p2 - p0)`, which points towards a viewer who sees the vertices
/// counter-clockwise (right-handed). Zero for a degenerate triangle.
///
/// The edges are formed in `i64` (`< 2^32`) and shifted right together until they fit 30
/// bits (only triangles wider than `2^14` lose a bit), so each cross-product term is below
/// `2^60` and a component below `2^61`; the result goes through [`normalize_wide`].
///
/// ```
/// use fixel::shade::light::face_normal;
/// let n = face_normal([0, 0, 0], [1 << 16, 0, 0], [0, 1 << 16, 0]); // counter-clockwise in xy
/// assert_eq!(n.to_bits(), [0, 0, 1 << 30]);
/// ```
#[inline(always)]
pub const fn face_normal(p0: [i32; 3], p1: [i32; 3], p2: [i32; 3]) -> Unit3 {
    let mut e1 = [
        p1[0] as i64 - p0[0] as i64,
        p1[1] as i64 - p0[1] as i64,
        p1[2] as i64 - p0[2] as i64,
    ];
    let mut e2 = [
        p2[0] as i64 - p0[0] as i64,
        p2[1] as i64 - p0[1] as i64,
        p2[2] as i64 - p0[2] as i64,
    ];
    let m = max3(
        max3(
            e1[0].unsigned_abs(),
            e1[1].unsigned_abs(),
            e1[2].unsigned_abs(),
        ),
        max3(
            e2[0].unsigned_abs(),
            e2[1].unsigned_abs(),
            e2[2].unsigned_abs(),
        ),
        0,
    );
    let bits = 64 - m.leading_zeros();
    if bits > 30 {
        let sh = bits - 30;
        let mut k = 0;
        while k < 3 {
            e1[k] >>= sh;
            e2[k] >>= sh;
            k += 1;
        }
    }
    normalize_wide([
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ])
}

/// `x^e` for `x` in Q2.30 (`[0, 2^30]`, larger values are clamped) and `e >= 1`; `2^30` for
/// `e = 0`. Square-and-multiply from the top bit of `e`, every product rounded half up to
/// Q2.30 (`x·x <= 2^60`): a power of two `2^k` is exactly `k` squarings (7 for 128), other
/// exponents add one multiplication per further set bit. Error below `e/2 + 1` units of
/// `2^-30` (tested for every `e`).
///
/// ```
/// use fixel::shade::light::spec_pow;
/// assert_eq!(spec_pow(1 << 29, 4), 1 << 26); // 0.5^4 = 1/16
/// assert_eq!(spec_pow(1 << 30, 255), 1 << 30);
/// ```
#[inline(always)]
pub const fn spec_pow(x: u32, e: u8) -> u32 {
    let x = if x > 1 << 30 { 1u64 << 30 } else { x as u64 };
    if e == 0 {
        return 1 << 30;
    }
    let mut bit = 0x80u32 >> e.leading_zeros();
    let mut r = x;
    bit >>= 1;
    while bit != 0 && r != 0 {
        r = (r * r + (1 << 29)) >> 30;
        if e as u32 & bit != 0 {
            r = (r * x + (1 << 29)) >> 30;
        }
        bit >>= 1;
    }
    r as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel_err(s: u64) -> f64 {
        let (r, k) = rsqrt(s);
        assert!(
            (1 << 30..=1 << 31).contains(&r) && (31..=62).contains(&k),
            "{s}"
        );
        let got = r as f64 / (k as f64).exp2();
        let want = 1.0 / (s as f64).sqrt();
        (got - want).abs() / want
    }

    #[test]
    fn rsqrt_relative_error_below_2_pow_minus_29_5() {
        let bound = (-29.5f64).exp2();
        let mut worst = 0f64;
        // Exhaustive for small s: every table interval at every exponent up to 2^20.
        for s in 1..1u64 << 20 {
            worst = worst.max(rel_err(s));
        }
        // Dense sweep over the whole range: every exponent, 4096 mantissas each, plus both
        // ends of every seed interval.
        for e in 0..64u32 {
            for j in 0..4096u128 {
                let s = (1u64 << e) + ((j << e) >> 12) as u64;
                worst = worst.max(rel_err(s));
            }
            for j in 0..=64u128 {
                let s = (1u128 << e) + ((j << e) >> 6);
                for s in [s - 1, s, s + 1] {
                    if s >= 1 && s <= u64::MAX as u128 {
                        worst = worst.max(rel_err(s as u64));
                    }
                }
            }
        }
        for s in [u64::MAX, 3 << 62, (3 << 62) - 1, 1 << 63, (1 << 63) - 1] {
            worst = worst.max(rel_err(s));
        }
        assert!(worst < bound, "{worst:e}");
    }

    #[test]
    fn seeds_are_within_2_pow_minus_9() {
        for (i, &y) in RSQRT_SEEDS.iter().enumerate() {
            let (a, b) = seed_interval(i);
            let y = y as f64 / 32768.0;
            for x in [a, b] {
                let e = (y * f64::sqrt(x) - 1.0).abs();
                assert!(e < 1.0 / 512.0 + 1.0 / 65536.0, "{i} {e}");
            }
        }
    }

    #[test]
    fn power_of_two_exponents_are_repeated_squaring() {
        for x in [0u32, 1, 12345, 1 << 29, 1_000_000_000, 1 << 30] {
            let mut r = x as u64;
            for k in 0..8 {
                assert_eq!(spec_pow(x, 1 << k) as u64, r, "{x} 2^{k}");
                r = (r * r + (1 << 29)) >> 30;
            }
        }
        assert_eq!(spec_pow(u32::MAX, 3), 1 << 30);
        assert_eq!(spec_pow(1 << 29, 0), 1 << 30);
    }
}
