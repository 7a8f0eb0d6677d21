//! The integer z-buffer: depth formats, depth tests and the depth precision formula; the
//! depth test and write of one fragment, and the depth loop of a span, that the rasterizer's
//! pixel kernels run ([`crate::pipeline::raster`], "Pixel kernels").
//!
//! **Input.** Every projected vertex carries its window depth `d = (z/w + 1) / 2` as an
//! unsigned Q0.32 value `q` in `[0, 2^32]` (computed once per vertex from one reciprocal;
//! `z` is clamped to `[-w, w]` first, which clipping guarantees up to one rounding unit).
//!
//! **Lanes.** Each format turns `q` into an interpolation lane (an affine function of the
//! screen position, stepped per pixel with wrapping adds) and a stored value:
//!
//! | format | lane | lane range | stored | stored range |
//! |---|---|---|---|---|
//! | [`Depth16`] | `u32` Q16.16 | `[2^16 + 2^14, 2^32 - 2^17]` | `lane >> 16` (`u16`) | `[1, 65534]` |
//! | [`Depth32`] | `u64` Q32.6 | `[2^15 + 2^14, 2^38 - 2^15]` | `lane >> 6` (`u32`) | `[512, 2^32 - 513]` |
//!
//! The clear value is the format's maximum, so the far plane still passes `Less`.
//! The worst-case interpolation error at a covered pixel is `(W + H) / 2 + 2^-32·Δ + 1 < 2^14`
//! lane units for any triangle the guard band admits (see [`crate::pipeline::raster`]). At the
//! far end the margin of `2^16` (`2^15`) lane units above the largest vertex lane exceeds it.
//! At the near end a vertex's lane is at least `2^16 + 2^14` (`2^15 + 2^14`): the lanes of
//! vertices within `2^-18` of the near plane are raised to that, so a pixel next to a vertex on
//! the near plane whose interpolation error is negative still stores 1 (512), not 0. So a
//! stored value is always in the range in the table, never wraps, and depth order between two
//! surfaces is decided by their true depths to within that error.
//!
//! **Precision.** With a perspective projection (near `n`, far `f`), window depth as a
//! function of eye distance `z_e` is `d = f/(f-n) · (1 - n/z_e)`, so `∂d/∂z_e = f·n / ((f-n)·z_e²)`.
//! A `b`-bit buffer resolves two surfaces when they are further apart than
//!
//! ```text
//!     Δz_e ≈ z_e² · (f - n) / (f · n · 2^b)
//! ```
//!
//! For S1 (`n = 0.1`, `f = 100`), 16 bits: `1.5e-4` at `z_e = 1` and `1.52` at `z_e = 100`;
//! 32 bits: `2.3e-5` at `z_e = 100`.

/// A depth-buffer format: stored value, interpolation lane and their conversion.
///
/// Sealed: the formats are [`Depth16`], [`Depth32`] and [`NoDepth`], the three whose lane
/// ranges and margins the module docs and [`crate::pipeline::raster`] prove; a format outside
/// those proofs could wrap a stored depth.
pub trait DepthFormat: sealed::Sealed + Copy + 'static {
    /// The value kept per pixel.
    type Stored: Copy + Ord + 'static;
    /// The interpolation lane (stepped with wrapping adds).
    type Lane: Copy;
    /// Value of a cleared pixel (farther than any surface).
    const CLEAR: Self::Stored;
    /// Bytes per pixel.
    const BYTES: usize;
    /// Whether the format has a depth buffer to test against ([`NoDepth`] does not: every
    /// fragment passes).
    const TESTS: bool = true;
    /// Turns a vertex's Q0.32 window depth `q` (`0..=2^32`) into a lane value.
    fn lane_from_q32(q: u64) -> i64;
    /// Truncates an exact plane value to the lane width (modular).
    fn lane_from_i128(v: i128) -> Self::Lane;
    /// `a + b`, wrapping.
    fn add(a: Self::Lane, b: Self::Lane) -> Self::Lane;
    /// `a + b·k`, wrapping.
    fn mul_add(a: Self::Lane, b: Self::Lane, k: i32) -> Self::Lane;
    /// The stored value for a lane value.
    fn store(v: Self::Lane) -> Self::Stored;
}

mod sealed {
    /// Implemented by the depth formats of this module only.
    pub trait Sealed {}
    impl Sealed for super::Depth16 {}
    impl Sealed for super::Depth32 {}
    impl Sealed for super::NoDepth {}
}

/// 16-bit depth buffer (2 bytes per pixel).
#[derive(Debug, Clone, Copy, Default)]
pub struct Depth16;

/// 32-bit depth buffer (4 bytes per pixel).
#[derive(Debug, Clone, Copy, Default)]
pub struct Depth32;

// The bytes per pixel quoted above and in [`NoDepth`], as stored and as counted.
const _: () = {
    assert!(core::mem::size_of::<u16>() == 2 && Depth16::BYTES == 2);
    assert!(core::mem::size_of::<u32>() == 4 && Depth32::BYTES == 4);
    assert!(core::mem::size_of::<()>() == 0 && NoDepth::BYTES == 0);
};

/// Smallest Depth16 lane value of a vertex: `2^16` (stored 1) plus the largest interpolation
/// error.
const LOW16: u64 = (1 << 16) + (1 << 14);
/// Smallest Depth32 lane value of a vertex: `2^15` (stored 512) plus the largest interpolation
/// error.
const LOW32: u128 = (1 << 15) + (1 << 14);

impl DepthFormat for Depth16 {
    type Stored = u16;
    type Lane = u32;
    const CLEAR: u16 = u16::MAX;
    const BYTES: usize = 2;
    #[inline]
    fn lane_from_q32(q: u64) -> i64 {
        // q <= 2^32 and the factor < 2^32, so the product < 2^64.
        let q = q.min(1 << 32);
        // At least 2^16 + 2^14: a negative interpolation error (below 2^14) at a vertex on
        // the near plane still stores 1 (module docs).
        ((1u64 << 16) + ((q * ((1u64 << 32) - 3 * (1u64 << 16))) >> 32)).max(LOW16) as i64
    }
    #[inline(always)]
    fn lane_from_i128(v: i128) -> u32 {
        v as u32
    }
    #[inline(always)]
    fn add(a: u32, b: u32) -> u32 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn mul_add(a: u32, b: u32, k: i32) -> u32 {
        a.wrapping_add(b.wrapping_mul(k as u32))
    }
    #[inline(always)]
    fn store(v: u32) -> u16 {
        (v >> 16) as u16
    }
}

impl DepthFormat for Depth32 {
    type Stored = u32;
    type Lane = u64;
    const CLEAR: u32 = u32::MAX;
    const BYTES: usize = 4;
    #[inline]
    fn lane_from_q32(q: u64) -> i64 {
        let q = q.min(1 << 32) as u128;
        // At least 2^15 + 2^14, as for Depth16.
        ((1u128 << 15) + ((q * ((1u128 << 38) - (1u128 << 16))) >> 32)).max(LOW32) as i64
    }
    #[inline(always)]
    fn lane_from_i128(v: i128) -> u64 {
        v as u64
    }
    #[inline(always)]
    fn add(a: u64, b: u64) -> u64 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn mul_add(a: u64, b: u64, k: i32) -> u64 {
        a.wrapping_add(b.wrapping_mul(k as i64 as u64))
    }
    #[inline(always)]
    fn store(v: u64) -> u32 {
        (v >> 6) as u32
    }
}

/// No depth buffer at all: zero bytes per pixel (the painter's algorithm, where the draw order
/// decides visibility; see [`crate::order`]).
///
/// The stored value is `()`, so a depth "buffer" is a slice of `()` that takes no memory (for
/// example `&mut [(); 240 * 16]`), every fragment passes whatever [`DepthState`] says, and the
/// depth lane is not stepped.
///
/// ```
/// # #[cfg(feature = "std")] {
/// use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
/// use fixel::pipeline::{Renderer, SubPixelBits, Viewport};
/// use fixel::pipeline::NoDepth;
/// let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
/// let mut color = [Rgb888::BLACK; 32 * 8];
/// let mut depth = [(); 32 * 8];
/// assert_eq!(core::mem::size_of_val(&depth), 0);
/// let mut r = Renderer::<Rgb888, NoDepth>::new(vp, Size::new(32, 8), &mut color, &mut depth).unwrap();
/// let mut fb = fixel::host::FrameBuffer::<Rgb888>::new(32, 32);
/// r.render(&mut fb, |_| {}).unwrap();
/// assert_eq!(r.stats().buffer_bytes, 32 * 8 * core::mem::size_of::<Rgb888>()); // colour only
/// # }
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct NoDepth;

impl DepthFormat for NoDepth {
    type Stored = ();
    type Lane = ();
    const CLEAR: () = ();
    const BYTES: usize = 0;
    const TESTS: bool = false;
    #[inline(always)]
    fn lane_from_q32(_: u64) -> i64 {
        0
    }
    #[inline(always)]
    fn lane_from_i128(_: i128) {}
    #[inline(always)]
    fn add(_: (), _: ()) {}
    #[inline(always)]
    fn mul_add(_: (), _: (), _: i32) {}
    #[inline(always)]
    fn store(_: ()) {}
}

/// When a fragment passes the depth test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum DepthTest {
    /// Passes when nearer than the stored value (the default).
    #[default]
    Less,
    /// Passes when nearer than or as near as the stored value.
    LessEqual,
    /// Always passes (depth is still written when writes are on).
    Always,
}

/// Depth test and write mask for a draw.
///
/// ```
/// use fixel::pipeline::{DepthState, DepthTest};
/// // Transparent surfaces: tested against the opaque ones, but not written.
/// let glass = DepthState::DEFAULT.with_write(false);
/// assert_eq!(glass, DepthState::new(DepthTest::Less, false));
/// let overlay = DepthState::new(DepthTest::Always, false);
/// assert_eq!((overlay.test(), overlay.write()), (DepthTest::Always, false));
/// assert_eq!(DepthState::default(), DepthState::DEFAULT);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DepthState {
    pub(crate) test: DepthTest,
    pub(crate) write: bool,
}

impl DepthState {
    /// [`DepthTest::Less`], passing fragments write their depth.
    pub const DEFAULT: DepthState = DepthState::new(DepthTest::Less, true);

    /// Comparison `test`; passing fragments write their depth when `write` is true.
    pub const fn new(test: DepthTest, write: bool) -> DepthState {
        DepthState { test, write }
    }

    /// This state with comparison `test`.
    #[must_use]
    pub const fn with_test(self, test: DepthTest) -> DepthState {
        DepthState { test, ..self }
    }

    /// This state with depth writes on (`true`) or off.
    #[must_use]
    pub const fn with_write(self, write: bool) -> DepthState {
        DepthState { write, ..self }
    }

    /// The comparison.
    pub const fn test(&self) -> DepthTest {
        self.test
    }

    /// Whether passing fragments write their depth.
    pub const fn write(&self) -> bool {
        self.write
    }
}

impl Default for DepthState {
    fn default() -> Self {
        DepthState::DEFAULT
    }
}

/// A depth comparison chosen at compile time (so the raster loop does not branch on it).
pub(crate) trait DepthCompare {
    fn pass<T: Ord>(new: T, old: T) -> bool;
}
pub(crate) struct CmpLess;
pub(crate) struct CmpLessEqual;
pub(crate) struct CmpAlways;
impl DepthCompare for CmpLess {
    #[inline(always)]
    fn pass<T: Ord>(new: T, old: T) -> bool {
        new < old
    }
}
impl DepthCompare for CmpLessEqual {
    #[inline(always)]
    fn pass<T: Ord>(new: T, old: T) -> bool {
        new <= old
    }
}
impl DepthCompare for CmpAlways {
    #[inline(always)]
    fn pass<T: Ord>(_: T, _: T) -> bool {
        true
    }
}

/// The depth test of one fragment whose lane value is `z`: its stored value when it passes
/// `T` against `stored`, the value in the buffer.
#[inline(always)]
pub(crate) fn test<D: DepthFormat, T: DepthCompare>(
    z: D::Lane,
    stored: &D::Stored,
) -> Option<D::Stored> {
    let zs = D::store(z);
    T::pass(zs, *stored).then_some(zs)
}

/// The depth write of a fragment that passed [`test`], when writes are on (`WRITE`, a
/// compile-time choice).
#[inline(always)]
pub(crate) fn write<const WRITE: bool, S>(slot: &mut S, zs: S) {
    if WRITE {
        *slot = zs;
    }
}

/// The depth loop of a span, for shaders that never discard: tests (and writes, if `WRITE`)
/// the depths `ds`, whose lane starts at `z` and steps by `zx` per pixel, up to the first
/// that fails; returns how many passed. The rasterizer then shades that run in one loop of
/// its own ([`crate::pipeline::raster`], "Pixel kernels").
///
/// Inlined into the row loop (one call per span fewer, some 36,000 instructions of an S2
/// Gouraud frame on the Cortex-M4, `firmware/run.sh`), except on ARMv6-M, where an out-of-line
/// loop keeps the row loop's frame (on the Cortex-M0's deepest stack path) smaller.
#[cfg_attr(
    not(all(target_arch = "arm", not(target_has_atomic = "ptr"))),
    inline(always)
)]
#[cfg_attr(
    all(target_arch = "arm", not(target_has_atomic = "ptr")),
    inline(never)
)]
pub(crate) fn depth_run<D, T, const WRITE: bool>(
    ds: &mut [D::Stored],
    mut z: D::Lane,
    zx: D::Lane,
) -> usize
where
    D: DepthFormat,
    T: DepthCompare,
{
    // Two pixels per step: one loop counter and branch for both.
    let mut run = 0;
    let mut pairs = ds.chunks_exact_mut(2);
    for pair in &mut pairs {
        let [d0, d1] = pair else {
            break;
        };
        let Some(zs) = test::<D, T>(z, d0) else {
            return run;
        };
        write::<WRITE, _>(d0, zs);
        z = D::add(z, zx);
        let Some(zs) = test::<D, T>(z, d1) else {
            return run + 1;
        };
        write::<WRITE, _>(d1, zs);
        z = D::add(z, zx);
        run += 2;
    }
    if let Some(d) = pairs.into_remainder().first_mut() {
        if let Some(zs) = test::<D, T>(z, d) {
            write::<WRITE, _>(d, zs);
            run += 1;
        }
    }
    run
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_ranges_at_the_limits() {
        assert_eq!(Depth16::lane_from_q32(0), (1 << 16) + (1 << 14));
        assert_eq!(Depth16::lane_from_q32(1 << 32), (1i64 << 32) - (1 << 17));
        assert_eq!(Depth16::lane_from_q32(u64::MAX), (1i64 << 32) - (1 << 17));
        assert_eq!(Depth16::store(Depth16::lane_from_q32(0) as u32), 1);
        assert_eq!(
            Depth16::store(Depth16::lane_from_q32(1 << 32) as u32),
            65534
        );
        assert_eq!(Depth32::lane_from_q32(0), (1 << 15) + (1 << 14));
        assert_eq!(Depth32::lane_from_q32(1 << 32), (1i64 << 38) - (1 << 15));
        // A vertex on the near plane stores 768: a pixel next to it, at most 2^14 lane units
        // (256 stored) lower, still stores at least 512.
        assert_eq!(Depth32::store(Depth32::lane_from_q32(0) as u64), 768);
        assert_eq!(
            Depth32::store(Depth32::lane_from_q32(1 << 32) as u64),
            u32::MAX - 511
        );
    }

    #[test]
    fn depth_precision_formula_s1() {
        // Δz = z² (f - n) / (f n 2^b)
        let (n, f) = (0.1f64, 100.0f64);
        let dz = |z: f64, b: i32| z * z * (f - n) / (f * n * 2f64.powi(b));
        assert!((dz(100.0, 16) - 1.524).abs() < 1e-3);
        assert!((dz(1.0, 16) - 1.524e-4).abs() < 1e-6);
    }
}
