//! The lookup's depth bias and its percentage-closer filters.
//!
//! **Input → output.** [`ShadowBias`] (a constant and a slope factor) and the receiver's `n·l`
//! give the bias a lookup subtracts from the fragment's depth; a [`ShadowFilter`] type
//! ([`SingleTap`], [`Pcf2x2`], [`Pcf3x3`]) turns the lit/shadowed answers of its taps into a
//! visibility `0..=255`. The filter is chosen by type, so the lookup does not branch on it.
//!
//! # The bias
//!
//! In Depth16 lane units (`2^16` = one texel depth unit, `65533` units = the depth range):
//!
//! ```text
//! bias = constant · 2^8  +  (slope_k · TAN[c] · REACH) >> 16
//! slope_k = min(slope_unit · slope >> 8, 2^40)
//! slope_unit = ceil((2^32 - 3·2^16) · ratio / size),  ratio = xy extent / depth extent (Q16.16, rounded up, + 2^-5)
//! TAN[c] = ceil(256 · tan(acos(i / 256))), i = floor(256 · c), at most 8.0 (2048): an upper bound of tan θ
//! REACH = ceil(256 · √2 · (k + 1/32)): k = 0.5 for one tap, 1 for 2x2, 1.5 for 3x3
//! ```
//!
//! `c = n·l` (geometric normal, unit vector toward the light). A receiver plane at angle `θ`
//! to the light changes its light depth by `tan θ · slope_unit` lane units per texel, and a
//! tap's centre is at most `√2·k` texels from the sample point; `1/32` texel covers the
//! rounding of caster vertices to Q16.16 (`size · 2^-18 <= 1/64` texel) and snapping
//! (`2^-9`). The `constant` (`ShadowBias::constant`, in `1/256` depth unit) covers the rest:
//! the truncation of a caster vertex's depth to Q16.16 (a quarter unit), the rasterizer's
//! plane error (below `0.07` unit on a 4096 map) and the camera-side interpolation of the
//! lanes: `tests/suite/shade/shadow.rs` measures the depth lane against the depth its own `u, v` lanes
//! give on the receiver plane at every pixel, at most 0.24 unit (a view across the floor, `w`
//! from 0.5 to 6 over one triangle). Defaults: `constant` 4 units, `slope` 1.0
//! ([`ShadowBias::DEFAULT`]). The slope term is tight: with 7/8 of it the dense floor grid of
//! `tests/suite/shade/shadow.rs` shows acne (3x3 filter, light 20° from vertical). A fragment with `c <= 0` faces away from the light and gets
//! visibility 0. Grazing receivers (`c < 0.125`) get the `tan = 8` bias: more peter-panning,
//! on surfaces that Lambert shading leaves nearly dark anyway.
//!
//! Bit budget: `slope_unit <= 2^32 · 2^6 · 1.04 < 2^39` (ratio at most 64 by construction);
//! `slope <= 2^16` (clamped) so `slope_unit · slope < 2^55`; `slope_k <= 2^40`,
//! `TAN <= 2^11`, `REACH < 2^10`: the product is below `2^61`, the constant term below `2^40`.

/// The depth bias of the lookup (module docs, "The bias").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowBias {
    /// Constant term in `1/256` of a texel depth unit (`65533` units = the depth range).
    pub constant: u32,
    /// Factor of the slope term in `1/256` (256 = the geometric bound); clamped to `2^16`.
    pub slope: u32,
}

impl ShadowBias {
    /// 4 depth units and the geometric slope bound.
    pub const DEFAULT: ShadowBias = ShadowBias {
        constant: 4 << 8,
        slope: 256,
    };
    /// No bias at all (acne: for tests and comparisons).
    pub const NONE: ShadowBias = ShadowBias {
        constant: 0,
        slope: 0,
    };
}

impl Default for ShadowBias {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `ceil(sqrt(x))` for `x < 2^34`, in a `const fn`.
const fn ceil_sqrt(x: u64) -> u64 {
    // Bisection on [0, 2^17]: r·r < 2^34 + ... fits u64.
    let (mut lo, mut hi) = (0u64, 1u64 << 17);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if mid * mid >= x {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// `TAN[i] = min(ceil(256 · tan(acos(i/256))), 2048)`: Q8.8 upper bounds of `tan θ` for
/// `cos θ` in `[i/256, (i+1)/256)` (`tan` decreases with the cosine); `i = 256` is `cos θ = 1`.
/// `tan(acos(c)) = sqrt(1 - c²)/c`, so `256 · tan = sqrt(2^16 · (2^16 - i²)) / i`.
pub(super) static TAN: [u16; 257] = {
    let mut t = [0u16; 257];
    let mut i = 0u64;
    while i <= 256 {
        t[i as usize] = if i == 0 {
            TAN_MAX
        } else {
            let s = ceil_sqrt((1 << 16) * ((1 << 16) - i * i));
            let v = s.div_ceil(i);
            if v > TAN_MAX as u64 {
                TAN_MAX
            } else {
                v as u16
            }
        };
        i += 1;
    }
    t
};

/// The largest `tan θ` the bias uses, 8.0 in Q8.8 (`cos θ` about 0.124).
pub(super) const TAN_MAX: u16 = 8 << 8;

/// A percentage-closer filter, chosen by type so that the lookup does not branch on it.
pub trait ShadowFilter {
    /// `ceil(256 · √2 · (k + 1/32))`, `k` the largest per-axis distance in texels between the
    /// sample point and a tap's texel centre: the slope bias' lever (module docs).
    const REACH_Q8: u64;
    /// Texel rows the filter reads above and below the sample's nearest row.
    const ROWS_AROUND: u32;
    /// Visibility `0..=255` at the sample point `(x8, y8)` (in `1/256` texel, from the map's
    /// top-left corner); `lit(i, j)` tells whether texel `(i, j)` lets the light through.
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8;
}

/// One tap, no filtering: the texel under the sample point (visibility 0 or 255).
#[derive(Debug, Clone, Copy, Default)]
pub struct SingleTap;

/// 2x2 percentage-closer filtering, bilinearly weighted (8-bit weights): a smooth penumbra one
/// texel wide.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pcf2x2;

/// 3x3 percentage-closer filtering around the nearest texel, equal weights (10 levels).
#[derive(Debug, Clone, Copy, Default)]
pub struct Pcf3x3;

impl ShadowFilter for SingleTap {
    const REACH_Q8: u64 = 193;
    const ROWS_AROUND: u32 = 0;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        if lit(x8 >> 8, y8 >> 8) {
            255
        } else {
            0
        }
    }
}

impl ShadowFilter for Pcf2x2 {
    const REACH_Q8: u64 = 374;
    const ROWS_AROUND: u32 = 1;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        // The four texels whose centres surround the sample point.
        let (x, y) = (x8 - 128, y8 - 128);
        let (i, j) = (x >> 8, y >> 8);
        let (fx, fy) = ((x & 255) as u32, (y & 255) as u32);
        let w = |b: bool, w: u32| if b { w } else { 0 };
        // Weights sum to 2^16.
        let acc = w(lit(i, j), (256 - fx) * (256 - fy))
            + w(lit(i + 1, j), fx * (256 - fy))
            + w(lit(i, j + 1), (256 - fx) * fy)
            + w(lit(i + 1, j + 1), fx * fy);
        ((acc * 255 + (1 << 15)) >> 16) as u8
    }
}

/// `round(255 · k / 9)`.
const NINTHS: [u8; 10] = [0, 28, 57, 85, 113, 142, 170, 198, 227, 255];

impl ShadowFilter for Pcf3x3 {
    const REACH_Q8: u64 = 555;
    const ROWS_AROUND: u32 = 1;
    #[inline(always)]
    fn filter(x8: i64, y8: i64, lit: impl Fn(i64, i64) -> bool) -> u8 {
        let (i, j) = (x8 >> 8, y8 >> 8);
        let mut n = 0usize;
        for dj in -1..=1 {
            for di in -1..=1 {
                n += lit(i + di, j + dj) as usize;
            }
        }
        NINTHS[n.min(9)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tan_table_is_a_tight_upper_bound() {
        for (i, &t) in TAN.iter().enumerate() {
            let c = i as f64 / 256.0;
            let exact = if i == 0 {
                f64::INFINITY
            } else {
                (1.0 - c * c).sqrt() / c
            };
            let q = t as f64 / 256.0;
            if exact >= 8.0 {
                assert_eq!(t, TAN_MAX, "{i}");
            } else {
                assert!(
                    q >= exact && q <= exact + 2.0 / 256.0,
                    "{i}: {q} vs {exact}"
                );
            }
            if i > 0 {
                assert!(t <= TAN[i - 1]);
            }
        }
        assert_eq!(TAN[256], 0);
        // cos 60° = 0.5: tan = √3 = 1.7320508 → ceil(443.4) = 444.
        assert_eq!(TAN[128], 444);
    }

    #[test]
    fn reach_constants_follow_their_formula() {
        let reach = |k: f64| (256.0 * 2f64.sqrt() * (k + 1.0 / 32.0)).ceil() as u64;
        assert_eq!(SingleTap::REACH_Q8, reach(0.5));
        assert_eq!(Pcf2x2::REACH_Q8, reach(1.0));
        assert_eq!(Pcf3x3::REACH_Q8, reach(1.5));
        for (k, v) in NINTHS.iter().enumerate() {
            assert_eq!(*v as f64, (255.0 * k as f64 / 9.0).round());
        }
    }

    #[test]
    fn ceil_sqrt_is_exact() {
        for x in (0..5000u64).chain([(1 << 32) - 1, 1 << 32, (1 << 34) - 1]) {
            let r = ceil_sqrt(x);
            assert!(r * r >= x && (r == 0 || (r - 1) * (r - 1) < x), "{x}");
        }
    }
}
