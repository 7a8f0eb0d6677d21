//! The procedural sky of scene S3 (`docs/scenes.md`): six Rgb565 faces of any size.
//!
//! [`fill_sky`] fills six Rgb565 faces of any size with the benchmark sky (scene S3): a
//! vertical gradient by the world-space direction's `y`, and a square yellow sun on +X. See
//! its docs for the formula.

use crate::shade::cubemap::CubeMapError;
use crate::shade::texture::{TextureError, MAX_SIZE};
use embedded_graphics_core::pixelcolor::Rgb888;

/// The benchmark sky's face size (scene S3).
pub const SKY_SIZE: u32 = 64;

/// Storage for the benchmark sky: six 64x64 Rgb565 faces (49,152 bytes).
pub type SkyFaces = [[u16; (SKY_SIZE * SKY_SIZE) as usize]; 6];

const _: () = assert!(core::mem::size_of::<SkyFaces>() == 49_152);

/// The sky colour straight down, `(40, 60, 120)`.
pub const SKY_BOTTOM: Rgb888 = Rgb888::new(BOTTOM[0], BOTTOM[1], BOTTOM[2]);

/// The sky colour straight up, `(170, 200, 255)`.
pub const SKY_TOP: Rgb888 = Rgb888::new(TOP[0], TOP[1], TOP[2]);

/// The sun's colour, `(255, 230, 80)`.
pub const SUN: Rgb888 = Rgb888::new(SUN_RGB[0], SUN_RGB[1], SUN_RGB[2]);

// The same as channel arrays, for `const fn`s (`RgbColor::r` is not `const`).
const BOTTOM: [u8; 3] = [40, 60, 120];
const TOP: [u8; 3] = [170, 200, 255];
const SUN_RGB: [u8; 3] = [255, 230, 80];

/// embedded-graphics' `Rgb888 -> Rgb565` channel conversion, `round(v·max/255)` as
/// `(v · floor(max·2^24/255) + 2^23) >> 24` (tested against embedded-graphics).
const fn narrow(v: u8, max: u32) -> u16 {
    ((v as u32 * ((max << 24) / 255) + (1 << 23)) >> 24) as u16
}

/// Raw Rgb565 of an 8-bit colour, exactly as `Rgb565::from(Rgb888)` computes it.
const fn raw565(r: u8, g: u8, b: u8) -> u16 {
    narrow(r, 31) << 11 | narrow(g, 63) << 5 | narrow(b, 31)
}

/// One channel of the gradient: `bottom + round((top - bottom)·h / 2^16)` (`top >= bottom`).
const fn blend(c: usize, h: i64) -> u8 {
    let (bottom, top) = (BOTTOM[c] as i64, TOP[c] as i64);
    // (top - bottom)·h <= 140·2^16.
    (bottom + (((top - bottom) * h + (1 << 15)) >> 16)) as u8
}

/// The gradient position `2^15 + round(2^15 · y/|d|)` of texel `(i, j)` of `face` (size `s`),
/// before the clamp to `[0, 2^16]`, which never changes it (tested): `q >= |y|·2^16`, because
/// either `a = b = 0` and `q = |y|·2^16` exactly, or `len2 - y² >= 1`, so
/// `√len2 - |y| >= 1/(2√len2)` and `q > √len2·2^16 - 1 >= |y|·2^16 + 2^15/√len2 - 1 >= |y|·2^16`
/// (`len2 < 2^30`); hence `|y·2^31 / q| <= 2^15`, and rounding keeps `|e| <= 2^15`.
const fn sky_height(face: usize, i: i64, j: i64, s: i64) -> i64 {
    let (a, b) = (2 * i + 1 - s, 2 * j + 1 - s);
    let y = match face {
        2 => s,
        3 => -s,
        _ => -b,
    };
    let len2 = s * s + a * a + b * b; // < 3·2^24
    let q = ((len2 as u64) << 32).isqrt() as i64; // floor(√len2 · 2^16), in [2^16, 2^29)
    let num = y << 31; // |·| <= 2^43
    let e = if num >= 0 {
        (num + q / 2) / q
    } else {
        (num - q / 2) / q
    };
    e + (1 << 15)
}

/// The sky's texel `(i, j)` of `face` (size `s`) as 8-bit channels ([`fill_sky`]'s formula).
const fn sky_texel(face: usize, i: i64, j: i64, s: i64) -> (u8, u8, u8) {
    let sun = s / 4;
    let lo = (s - sun) / 2;
    if face == 0 && i >= lo && i < lo + sun && j >= lo && j < lo + sun {
        return (SUN_RGB[0], SUN_RGB[1], SUN_RGB[2]);
    }
    let h = sky_height(face, i, j, s);
    let h = if h < 0 {
        0
    } else if h > 1 << 16 {
        1 << 16
    } else {
        h
    };
    (blend(0, h), blend(1, h), blend(2, h))
}

/// Fills six Rgb565 faces of `size x size` texels (`T = size²` each, [`Face`](crate::shade::cubemap::Face) order) with the
/// benchmark sky of scene S3. `const`, so the sky can also be built at compile time.
///
/// For face `f` and texel `(i, j)` (column, row), with `S = size`, `a = 2i + 1 - S`,
/// `b = 2j + 1 - S` (so `sc = a/S`, `tc = b/S` at the texel centre), the direction of the
/// texel centre scaled by `S` is, inverting the OpenGL table: +X `(S, -b, -a)`, -X `(-S, -b, a)`,
/// +Y `(a, S, b)`, -Y `(a, -S, -b)`, +Z `(a, -b, S)`, -Z `(-a, -b, -S)`. Its `y` is
/// `y = -b` on the four side faces, `S` on +Y, `-S` on -Y. Then, in integers:
///
/// - `L = isqrt((S² + a² + b²) · 2^32)` (the length with 16 fraction bits, floor);
/// - `e = round(y · 2^31 / L)` (half away from zero): `2^15 · y/|d|`, the sine of the
///   elevation in Q1.15;
/// - `h = clamp(2^15 + e, 0, 2^16)`: `0` straight down, `2^16` straight up, `2^15` at the
///   horizon;
/// - each channel `c = bottom + ((top - bottom)·h + 2^15) >> 16`, from [`SKY_BOTTOM`]
///   `(40, 60, 120)` to [`SKY_TOP`] `(170, 200, 255)`;
/// - converted to Rgb565 exactly as embedded-graphics' `Rgb565::from(Rgb888)`.
///
/// The colour depends on the direction's `y` only, so the horizon (`y = 0`, between rows
/// `S/2 - 1` and `S/2` of every side face) is continuous across the side faces, and the four
/// side faces are equal apart from the sun. **Sun:** on +X the texels with
/// `lo <= i, j < lo + S/4`, `lo = (S - S/4)/2`, are [`SUN`] `(255, 230, 80)`: for `S = 64` the
/// 16x16 texels `24..40` in both directions, centred on the `+x` axis.
///
/// Errors: `size` outside `1..=`[`MAX_SIZE`] ([`TextureError::Size`]) or `T != size²`
/// ([`TextureError::Length`]), inside [`CubeMapError::Texture`].
pub const fn fill_sky<const T: usize>(
    faces: &mut [[u16; T]; 6],
    size: u32,
) -> Result<(), CubeMapError> {
    if size == 0 || size > MAX_SIZE {
        return Err(CubeMapError::Texture(TextureError::Size {
            width: size,
            height: size,
        }));
    }
    let texels = size as usize * size as usize;
    if T != texels {
        return Err(CubeMapError::Texture(TextureError::Length {
            expected: texels,
            actual: T,
        }));
    }
    let s = size as i64;
    let mut f = 0;
    while f < 6 {
        let mut j = 0;
        while j < s {
            let mut i = 0;
            while i < s {
                let (r, g, b) = sky_texel(f, i, j, s);
                faces[f][(j * s + i) as usize] = raw565(r, g, b);
                i += 1;
            }
            j += 1;
        }
        f += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565};

    #[test]
    fn raw565_matches_embedded_graphics() {
        for v in 0..=255u8 {
            for (r, g, b) in [(v, 0, 0), (0, v, 0), (0, 0, v), (v, 255 - v, v / 3)] {
                let want = Rgb565::from(Rgb888::new(r, g, b)).into_storage();
                assert_eq!(raw565(r, g, b), want, "{r} {g} {b}");
            }
        }
    }

    /// The gradient needs no clamp (`|e| <= 2^15`, proof at `sky_height`) and its 8-bit
    /// channels are within half a step (plus `2^-10` for the integer square root and
    /// division) of the real-valued formula `bottom + (top - bottom)·(y/|d| + 1)/2`.
    #[test]
    fn sky_gradient_matches_the_real_formula() {
        extern crate std;
        let check = |f: usize, i: i64, j: i64, s: i64| {
            let h = sky_height(f, i, j, s);
            assert!((0..=1 << 16).contains(&h), "{f} {i} {j} {s}: {h}");
            let (a, b) = ((2 * i + 1 - s) as f64, (2 * j + 1 - s) as f64);
            let y = match f {
                2 => s as f64,
                3 => -s as f64,
                _ => -b,
            };
            let sf = s as f64;
            let yn = y / (sf * sf + a * a + b * b).sqrt();
            let (r, g, bl) = sky_texel(f, i, j, s);
            let sun = f == 0 && (r, g, bl) == (SUN_RGB[0], SUN_RGB[1], SUN_RGB[2]);
            if !sun {
                for (c, got) in [r, g, bl].into_iter().enumerate() {
                    let want = BOTTOM[c] as f64 + (TOP[c] - BOTTOM[c]) as f64 * (yn + 1.0) / 2.0;
                    assert!(
                        (got as f64 - want).abs() <= 0.5 + 1.0 / 1024.0,
                        "{f} {i} {j} {s}"
                    );
                }
            }
        };
        for s in [1i64, 2, 3, 4, 7, 16, 63, 64, 255] {
            for f in 0..6 {
                for j in 0..s {
                    for i in 0..s {
                        check(f, i, j, s);
                    }
                }
            }
        }
        // The largest size: the rows and columns at the edges and through the centre.
        let s = 4096;
        for f in 0..6 {
            for k in 0..s {
                for l in [0, 1, s / 2 - 1, s / 2, s - 2, s - 1] {
                    check(f, k, l, s);
                    check(f, l, k, s);
                }
            }
        }
    }
}
