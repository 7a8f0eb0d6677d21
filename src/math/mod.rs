//! Fixed-point scalars, vectors and matrices for the geometry stages.
//!
//! # Formats and bit budget
//!
//! Everything geometric before the viewport is one format, [`Scalar`] = `I16F16`
//! (Q16.16 in an `i32`): range `[-32768, 32768)`, resolution `2^-16 ≈ 1.5e-5`.
//!
//! | value | type | admitted range | why |
//! |---|---|---|---|
//! | model positions, normals | [`Vec3`] | `|c| <= 16384` ([`POSITION_LIMIT`]) | see the product below |
//! | matrix entries | [`Mat4`] | any `I16F16` (`|m| < 32768`) | |
//! | clip coordinates | [`ClipPosition`] (Q32.32 in `i64`) | `|c| < 2^31` | the exact product |
//! | other homogeneous points (light space) | [`Vec4`] | any `I16F16` | rounded product, checked |
//!
//! A matrix-vector product `M·(x, y, z, 1)` is accumulated exactly in `i64`: each term is
//! `m_raw · p_raw` with `|m_raw| <= 2^31` and `|p_raw| <= 2^30`, so `|term| <= 2^61`; three
//! terms plus the translation (`|t_raw| << 16 <= 2^47`) stay below `3·2^61 + 2^47 < 2^63`.
//! [`Mat4::transform_clip`] keeps that sum as it is: a [`ClipPosition`] has 32 fraction bits,
//! exactly the fraction bits of the products, so the clip position the pipeline projects is the
//! true `M·p` of the fixed-point operands and no model position inside the limit can produce a
//! clip coordinate the pipeline cannot hold. [`Mat4::transform_point`] rounds the sum once to
//! `I16F16` with a range check (`None` when it does not fit), for the shaders that need a
//! Q16.16 point.
//! `Mat4 × Mat4` products are formed in `f32` by the constructors' users through
//! [`Mat4F`], then converted once with validation, so no fixed-point matrix product can
//! overflow either.
//!
//! # Floats at the boundary
//!
//! Matrices are built in `f32` ([`Mat4F`]). micromath's `sin`/`cos` are fast approximations
//! (absolute error up to about `1e-3`, which moves a vertex of the S1 sphere by a third of a
//! pixel), so geometry uses [`sin_cos`] instead: Cody-Waite reduction and short polynomials,
//! error below `1e-6`. micromath supplies the square-root estimate that [`sqrt_f32`] refines.
//! Every `f32` entering a fixed-point type goes through [`to_scalar`], which rejects NaN,
//! infinities and values outside the format with a typed [`FloatError`].
//! The float operations used are IEEE-754 basic operations only (`+ - * /`), which give
//! the same bits on every target, soft-float Cortex-M0 included.

use fixed::types::I16F16;

mod matrix;
mod trig;
mod vector;
mod wide;

pub use matrix::{Mat4, Mat4F, MatrixError};
pub use trig::{sin_cos, sqrt_f32};
pub use vector::{ClipPosition, Vec3, Vec4};
pub(crate) use wide::{
    div_capped, mul_i64_u64, mul_shr_wrapping, recip63, recip63_restoring, recip94, round_shr,
    NARROW, SOFT_DIVIDE,
};

/// The geometry scalar: Q16.16 in an `i32`.
pub type Scalar = I16F16;

/// A xorshift64 generator for tests: `next()` returns the next state (seed it non-zero).
#[cfg(test)]
pub(crate) fn xorshift(mut x: u64) -> impl FnMut() -> u64 {
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    }
}

/// Calls `f(i)` for `i` in `0..N`, the first eight calls written out: with `N` a constant they
/// index arrays by constants, so lanes stay in registers where the optimizer does not unroll
/// loops (opt-level "s", as in the firmware). Lanes beyond eight go through a loop.
#[inline(always)]
pub(crate) fn each_lane<const N: usize>(mut f: impl FnMut(usize)) {
    macro_rules! call {
        ($($i:literal)*) => {
            $(if N > $i {
                f($i);
            })*
        };
    }
    call!(0 1 2 3 4 5 6 7);
    for i in 8..N {
        f(i);
    }
}

/// Largest magnitude admitted for model-space coordinates and attributes (`2^14`).
///
/// Chosen so that a matrix-vector product cannot overflow its `i64` accumulator
/// (see the module docs) and so that interpolated varyings keep a factor-2 headroom
/// inside `i32` (see [`crate::pipeline::raster`]).
pub const POSITION_LIMIT: f32 = 16384.0;

/// Varyings (the interpolated lanes of a vertex) stay within `±2^VARYING_LIMIT_BITS` in
/// Q16.16 units (see [`crate::pipeline::shader`]).
pub const VARYING_LIMIT_BITS: u32 = 14;

/// Why an `f32` could not become a fixed-point value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FloatError {
    /// The value was NaN.
    NotANumber,
    /// The value was positive or negative infinity.
    Infinite,
    /// The value is finite but outside the admitted range of the target format.
    OutOfRange,
}

impl core::fmt::Display for FloatError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            FloatError::NotANumber => "the value is NaN",
            FloatError::Infinite => "the value is infinite",
            FloatError::OutOfRange => "the value is outside the range of its fixed-point format",
        })
    }
}

impl core::error::Error for FloatError {}

/// Converts an `f32` to [`Scalar`], rounding to nearest, rejecting NaN, infinities and
/// values outside `[-limit, limit]`.
///
/// ```
/// use fixel::math::{to_scalar, FloatError};
/// assert_eq!(to_scalar(1.5, 10.0).unwrap().to_num::<f32>(), 1.5);
/// assert_eq!(to_scalar(f32::NAN, 10.0), Err(FloatError::NotANumber));
/// assert_eq!(to_scalar(11.0, 10.0), Err(FloatError::OutOfRange));
/// ```
pub fn to_scalar(v: f32, limit: f32) -> Result<Scalar, FloatError> {
    if v.is_nan() {
        return Err(FloatError::NotANumber);
    }
    if v.is_infinite() {
        return Err(FloatError::Infinite);
    }
    let limit = if limit < 32767.0 { limit } else { 32767.0 };
    if !(-limit..=limit).contains(&v) {
        return Err(FloatError::OutOfRange);
    }
    // In range, so `checked_from_num` cannot fail; keep the check anyway instead of a panic.
    Scalar::checked_from_num(v).ok_or(FloatError::OutOfRange)
}

/// `v` itself when finite, the kind of failure otherwise.
fn check(v: f32) -> Result<f32, FloatError> {
    if v.is_nan() {
        Err(FloatError::NotANumber)
    } else if v.is_infinite() {
        Err(FloatError::Infinite)
    } else {
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_validation() {
        assert_eq!(to_scalar(f32::INFINITY, 1.0), Err(FloatError::Infinite));
        assert_eq!(to_scalar(-1.5, 1.0), Err(FloatError::OutOfRange));
        assert_eq!(to_scalar(40000.0, 1e9), Err(FloatError::OutOfRange));
        assert_eq!(to_scalar(-0.25, 1.0).unwrap().to_bits(), -(1 << 14));
    }

    #[test]
    fn error_messages() {
        use core::fmt::Write;
        fn text(e: &dyn core::error::Error) -> heapless::String<256> {
            let mut s = heapless::String::new();
            write!(s, "{e}").unwrap();
            s
        }
        assert_eq!(text(&FloatError::NotANumber), "the value is NaN");
        assert_eq!(text(&FloatError::Infinite), "the value is infinite");
        assert_eq!(
            text(&FloatError::OutOfRange),
            "the value is outside the range of its fixed-point format"
        );
        let e = MatrixError::Float(FloatError::Infinite);
        assert_eq!(
            text(&e),
            "a matrix parameter or entry is unusable: the value is infinite"
        );
        assert_eq!(
            core::error::Error::source(&e).map(text).as_deref(),
            Some("the value is infinite")
        );
        assert_eq!(
            text(&MatrixError::Degenerate),
            "the matrix parameters describe no transform (an empty field of view, aspect or box, \
             near <= 0, far <= near, eye at the target, or up along the view)"
        );
    }
}
