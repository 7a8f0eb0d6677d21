//! Wide-integer helpers: rounding shifts, 64x64-bit products without `i128`, reciprocals and
//! capped divisions for targets with and without a hardware divider.

/// Rounding arithmetic shift right of an `i64` by `sh` (half away from zero is not needed:
/// this rounds half up, which is deterministic and symmetric enough for geometry).
#[inline(always)]
pub(crate) const fn round_shr(v: i64, sh: u32) -> i64 {
    (v + (1i64 << (sh - 1))) >> sh
}

/// `n · r` as a 128-bit two's-complement integer: `(high 64 bits, low 64 bits)`.
///
/// Four `u32 x u32 -> u64` products and no `i128` temporaries: a `UMULL` each on
/// Cortex-M3/M4, a short library call each on the Cortex-M0, whose `i128` arithmetic would
/// otherwise spill 16-byte values to the stack. Exact for every input.
#[inline(always)]
pub(crate) const fn mul_i64_u64(n: i64, r: u64) -> (i64, u64) {
    let m = n as u64;
    let (a0, a1) = (m & 0xffff_ffff, m >> 32);
    let (b0, b1) = (r & 0xffff_ffff, r >> 32);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    // Each term below 2^32, so the sum is below 3·2^32.
    let mid = (p00 >> 32) + (p01 & 0xffff_ffff) + (p10 & 0xffff_ffff);
    let lo = (mid << 32) | (p00 & 0xffff_ffff);
    let hi = p11
        .wrapping_add(p01 >> 32)
        .wrapping_add(p10 >> 32)
        .wrapping_add(mid >> 32);
    // `m` read as unsigned is `n + 2^64` when `n < 0`: subtract `r · 2^64` back.
    let hi = if n < 0 { hi.wrapping_sub(r) } else { hi };
    (hi as i64, lo)
}

/// `floor(n · r / 2^shift) mod 2^64` for `1 <= shift <= 63`: bits `shift .. shift + 64` of the
/// exact 128-bit product, i.e. what `((n as i128 * r as i128) >> shift) as u64` gives.
#[inline(always)]
pub(crate) const fn mul_shr_wrapping(n: i64, r: u64, shift: u32) -> u64 {
    let (hi, lo) = mul_i64_u64(n, r);
    ((hi as u64) << (64 - shift)) | (lo >> shift)
}

/// The target has no hardware integer divider: ARM cores without compare-and-swap atomics
/// (ARMv6-M such as the Cortex-M0, ARMv4T, ARMv5TE), the only stable `cfg` that tells them
/// apart. There a `u32` division is a runtime call (some 50 instructions, and 40 bytes of
/// stack below the caller); the few divisions on the rasterizer's deepest calls then use the
/// shift-and-subtract loops below instead. Elsewhere (`UDIV` on Cortex-M3/M4, `div` on a PC)
/// they are the `/` operator.
pub(crate) const SOFT_DIVIDE: bool = cfg!(all(target_arch = "arm", not(target_has_atomic = "ptr")));

/// The target's registers are 32 bits wide (Cortex-M): there a 64-bit multiply, shift or
/// division takes several instructions or a library call, and arithmetic that keeps to 32
/// bits where the values allow pays for a branch. On a 64-bit target the 64-bit form is one
/// instruction and the branch costs more than it saves. Code that chooses by this constant
/// computes the same bits either way; its tests compare both forms on the host.
pub(crate) const NARROW: bool = cfg!(target_pointer_width = "32");

/// `min(floor(a / d), cap)` for `d >= 1` and `cap <= 4096`.
#[inline(always)]
pub(crate) fn div_capped(a: u32, d: u32, cap: u32) -> u32 {
    debug_assert!(d >= 1 && cap <= 4096);
    if !SOFT_DIVIDE {
        return (a / d).min(cap);
    }
    div_capped_restoring(a, d, cap)
}

/// [`div_capped`] by restoring division: the quotient is at least 4096 (so capped) exactly
/// when `a >> 12 >= d`; otherwise it has 12 bits, one per step. `(a >> k) >= d` tests
/// `a >= d·2^k` without forming the product, so nothing overflows.
#[inline(always)]
pub(crate) fn div_capped_restoring(mut a: u32, d: u32, cap: u32) -> u32 {
    if a >> 12 >= d {
        return cap;
    }
    let mut q = 0;
    let mut k = 12;
    while k > 0 {
        k -= 1;
        if a >> k >= d {
            a -= d << k;
            q |= 1 << k;
        }
    }
    q.min(cap)
}

/// [`recip63`] by restoring division, one quotient bit per step from the first one that can be
/// set (`d` has `L` significant bits: the quotient has at most `65 - L`), for targets without a
/// hardware divider. Exact (tested against `u64` division).
#[inline(never)]
pub(crate) fn recip63_restoring(d: u32) -> u64 {
    debug_assert!((1..1 << 31).contains(&d));
    let l = 32 - d.leading_zeros();
    // The dividend's bits 63 ..= 64 - l give the remainder 2^(l - 1) < 2^31 before the first
    // step that can produce a quotient bit; each step doubles a remainder below d < 2^31.
    let mut r: u32 = 1 << (l - 1);
    let mut q: u64 = 0;
    let mut steps = 65 - l;
    loop {
        q <<= 1;
        if r >= d {
            r -= d;
            q |= 1;
        }
        steps -= 1;
        if steps == 0 {
            break;
        }
        r <<= 1;
    }
    q
}

/// `floor(2^63 / d)` for `1 <= d < 2^31`: the reciprocal of a vertex's `w` and of a small
/// triangle's doubled area.
///
/// `2^63 = 2^31 · 2^32`: the high word of the quotient is one `u32` division, the low word a
/// `64 / 32 -> 32` division by 16-bit digits (Hacker's Delight, `divlu`). That is two more
/// `u32` divisions, hardware `UDIV` on Cortex-M3/M4, and no call to the generic 64-bit
/// division, which on the Cortex-M0 needs 160 bytes of stack. Exact (tested against `u64`
/// division). 64-bit targets divide natively.
#[inline]
pub(crate) fn recip63(d: u32) -> u64 {
    debug_assert!((1..1 << 31).contains(&d));
    if cfg!(target_pointer_width = "64") {
        // A native 64-bit division (x86-64, AArch64).
        return (1u64 << 63) / d as u64;
    }
    recip63_divlu(d)
}

/// [`recip63`] with `u32` divisions only (the 32-bit targets' path).
#[inline]
pub(crate) fn recip63_divlu(d: u32) -> u64 {
    let hi = (1u32 << 31) / d;
    let r = (1u32 << 31) % d;
    ((hi as u64) << 32) | divlu(r, d) as u64
}

/// `floor(u1 · 2^32 / v)` for `u1 < v` (so the quotient fits a `u32`).
#[inline(always)]
fn divlu(u1: u32, v: u32) -> u32 {
    const B: u64 = 1 << 16;
    // Normalize: the divisor's top bit set, the dividend shifted alike (u1 < v, so no bits
    // are lost from its high word).
    let s = v.leading_zeros();
    let v = v << s;
    let (vn1, vn0) = ((v >> 16) as u64, (v & 0xffff) as u64);
    let un32 = ((u1 as u64) << s) as u32 as u64;
    // The dividend's low word is 0, so both of its 16-bit digits are 0.
    // Both divisions below are u32 by u16 (`un32`, `un21 < 2^32`).
    let mut q1 = (un32 as u32 / vn1 as u32) as u64;
    let mut rhat = un32 - q1 * vn1;
    while q1 >= B || q1 * vn0 > B * rhat {
        q1 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    let un21 = (un32 * B).wrapping_sub(q1 * v as u64) & 0xffff_ffff;
    let mut q0 = (un21 as u32 / vn1 as u32) as u64;
    let mut rhat = un21 - q0 * vn1;
    while q0 >= B || q0 * vn0 > B * rhat {
        q0 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    (q1 * B + q0) as u32
}

/// `floor(2^94 / d)` for `2^31 <= d < 2^63` (then the quotient is below `2^63`): the
/// reciprocal of a large triangle's doubled area, by restoring division, one quotient bit per
/// step. Slow (95 steps) but rare, and without the `u128` division's stack.
pub(crate) fn recip94(d: u64) -> u64 {
    debug_assert!((1 << 31..1 << 63).contains(&d));
    // Bits 94..64 of the dividend: the remainder 2^30 < d produces no quotient bit yet.
    let mut r: u64 = 1 << 30;
    let mut q = 0u64;
    for _ in 0..64 {
        // r < d < 2^63, so 2r does not overflow.
        r <<= 1;
        q <<= 1;
        if r >= d {
            r -= d;
            q |= 1;
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reciprocals_are_exact() {
        let mut next = crate::math::xorshift(0x2545_f491_4f6c_dd1du64);
        let check = |d: u32| {
            let want = (1u64 << 63) / d as u64;
            assert_eq!(recip63(d), want, "{d}");
            assert_eq!(recip63_divlu(d), want, "{d}");
            assert_eq!(recip63_restoring(d), want, "{d}");
            for (a, cap) in [
                (0, 7),
                (d - 1, 4096),
                (d, 4096),
                (d.wrapping_mul(4095), 4096),
            ] {
                assert_eq!(
                    div_capped_restoring(a, d, cap),
                    (a / d).min(cap),
                    "{a} {d} {cap}"
                );
            }
        };
        for d in (1..70_000).chain((1u32 << 31) - 70_000..1 << 31) {
            check(d);
        }
        for k in 0..31 {
            for d in [(1u32 << k) - 1, 1 << k, (1 << k) + 1] {
                if d >= 1 {
                    check(d);
                }
            }
        }
        for _ in 0..200_000 {
            let v = next();
            check(((v >> (v % 40)) as u32 & 0x7fff_ffff).max(1));
        }
        let check94 = |d: u64| assert_eq!(recip94(d) as u128, (1u128 << 94) / d as u128, "{d}");
        for d in [
            1u64 << 31,
            (1 << 31) + 1,
            (1 << 49) - 1,
            1 << 49,
            (1 << 63) - 1,
        ] {
            check94(d);
        }
        for _ in 0..20_000 {
            let v = next();
            check94((v >> (v % 32)).clamp(1 << 31, (1 << 63) - 1));
        }
    }

    #[test]
    fn wide_products_match_i128() {
        let mut next = crate::math::xorshift(0x9e37_79b9_7f4a_7c15u64);
        let edges = [
            0u64,
            1,
            2,
            u32::MAX as u64,
            1 << 32,
            i64::MAX as u64,
            1 << 63,
            u64::MAX,
        ];
        for i in 0..20_000 {
            let (n, r) = if i < 64 {
                (edges[i % 8] as i64, edges[i / 8])
            } else {
                let (a, b) = (next(), next());
                (a as i64 >> (a % 64), b >> (b % 64))
            };
            let p = n as i128 * r as i128;
            assert_eq!(mul_i64_u64(n, r), ((p >> 64) as i64, p as u64), "{n} {r}");
            for shift in [1, 31, 32, 62, 63] {
                assert_eq!(
                    mul_shr_wrapping(n, r, shift),
                    (p >> shift) as u64,
                    "{n} {r} {shift}"
                );
            }
        }
    }
}
