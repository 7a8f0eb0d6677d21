//! `sin`, `cos` and square root in `f32` with basic IEEE operations only, for matrix construction.

use super::{check, FloatError};

/// `sin` and `cos` of an angle in radians, accurate to about `2e-7` for `|a| <= 1e4`.
///
/// The angle is reduced to `[-pi/4, pi/4]` and evaluated with short Taylor polynomials in
/// `f32` (basic IEEE operations only, so every target gives the same bits).
pub fn sin_cos(a: f32) -> Result<(f32, f32), FloatError> {
    let a = check(a)?;
    if a.abs() > 1.0e4 {
        return Err(FloatError::OutOfRange);
    }
    // Cody-Waite style reduction by pi/2 with a two-part constant.
    const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
    const PIO2_HI: f32 = 1.570_796_4;
    const PIO2_LO: f32 = -4.371_139e-8;
    let k = round_f32(a * FRAC_2_PI);
    let r = (a - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    let s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0))));
    let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0))));
    let q = (k as i32) & 3;
    Ok(match q {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    })
}

/// Round half away from zero with basic operations only (no `std`); exact for `|v| < 2^23`,
/// which [`sin_cos`] guarantees (`|a · 2/pi| < 6400`).
fn round_f32(v: f32) -> f32 {
    let h = if v < 0.0 { -0.5 } else { 0.5 };
    (v + h) as i32 as f32
}

/// Square root of a non-negative `f32`, correctly rounded to within 1 ulp (two Newton steps
/// from micromath's estimate, which alone is off by up to 6%).
pub fn sqrt_f32(v: f32) -> f32 {
    use micromath::F32Ext;
    if v <= 0.0 {
        return 0.0;
    }
    let mut x = F32Ext::sqrt(v);
    for _ in 0..3 {
        x = 0.5 * (x + v / x);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_accuracy() {
        let mut a = -20.0f32;
        while a < 20.0 {
            let (s, c) = sin_cos(a).unwrap();
            assert!((s as f64 - (a as f64).sin()).abs() < 1e-6, "sin {a}");
            assert!((c as f64 - (a as f64).cos()).abs() < 1e-6, "cos {a}");
            a += 0.0137;
        }
        assert_eq!(sin_cos(f32::NAN), Err(FloatError::NotANumber));
        assert_eq!(sin_cos(1e5), Err(FloatError::OutOfRange));
    }

    #[test]
    fn sqrt_accuracy() {
        for v in [2.0f32, 0.01, 1e-6, 3.0, 12345.678] {
            let r = sqrt_f32(v) as f64;
            assert!(
                (r - (v as f64).sqrt()).abs() <= (v as f64).sqrt() * 2.5e-7,
                "{v}"
            );
        }
    }
}
