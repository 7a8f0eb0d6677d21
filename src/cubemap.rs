//! Cube maps: six square faces sampled by a direction (reflection, sky).
//!
//! **Input → output.** A [`CubeMap`] holds six [`Texture`]s of one format and one square size,
//! indexed +X, -X, +Y, -Y, +Z, -Z ([`Face`]). A sample takes a fixed-point direction
//! ([`Vec3`], Q16.16, any length, not necessarily normalised) and returns an [`Rgba8`].
//!
//! # Face selection and face coordinates (OpenGL §8.13)
//!
//! The face is the one of the component with the largest magnitude, `ma`; the other two give
//! `(sc, tc)` by the OpenGL table, and
//! `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`, both in `[0, 1]`:
//!
//! | major axis | face | `sc` | `tc` |
//! |---|---|---|---|
//! | `+x` | [`Face::PosX`] | `-z` | `-y` |
//! | `-x` | [`Face::NegX`] | `+z` | `-y` |
//! | `+y` | [`Face::PosY`] | `+x` | `+z` |
//! | `-y` | [`Face::NegY`] | `+x` | `-z` |
//! | `+z` | [`Face::PosZ`] | `+x` | `-y` |
//! | `-z` | [`Face::NegZ`] | `-x` | `-y` |
//!
//! `s` is the texture's `u` and `t` its `v`: texel column `floor(s·S)`, row `floor(t·S)`, row 0
//! being the first row of the face's data (the top of its image). On the four side faces `t = 0`
//! is the `+y` edge, so they are stored upright; seen from inside the cube `s` runs to the
//! viewer's *left* (OpenGL's convention), so an image meant to be seen from inside is stored
//! mirrored left to right.
//!
//! **Ties** (edges and corners, `|x| == |y|` and so on) go to `x` over `y` over `z`: the face
//! is X when `|x| >= |y|` and `|x| >= |z|`, else Y when `|y| >= |z|`, else Z. A zero component
//! counts as positive. **The zero vector** selects [`Face::PosX`] at `s = t = 1/2` (its centre);
//! nothing panics for any input, `i32::MIN` components included.
//!
//! Sampling uses [`ClampToEdge`] on both axes, for [`Nearest`] and [`Bilinear`] alike: a
//! bilinear sample at a face edge repeats the edge texels; there is **no filtering across
//! faces**, so a seam of up to half a texel can show at face edges under magnification.
//!
//! # Division and bit budget
//!
//! `s = (sc + |ma|) / (2|ma|)`. One reciprocal per sample, shared by `s` and `t`, in `u32`:
//!
//! - `|ma| <= 2^31` (`u32`, `unsigned_abs`); it is shifted right by `k` so that
//!   `m = |ma| >> k < 2^15` (`k = 0` when `|ma| < 2^15`, otherwise `m` has 15 significant
//!   bits); `|sc| >> k <= m`, so `n = m ± (|sc| >> k)` lies in `[0, 2m]`, below `2^16`.
//! - `r = floor(2^30 / m)`, one `u32` division (`m >= 1`).
//! - `q = (n·r) >> 15` (`n·r <= 2m·2^30/m = 2^31`), which is `floor(n·2^15 / m)` or up to 2
//!   below it (`n·(2^30/m - r)/2^15 < n/2^15 < 2`); two correction steps with the remainder
//!   `n·2^15 - q·m` (`< 2^31`) make it exact. `s = q / 2^16` (Q16.16, `[0, 1]`).
//!
//! **Error.** With `k = 0` (every component below `0.5`) `s` and `t` are exactly
//! `floor(2^16·s)`. Otherwise the shifts move `sc/|ma|` by less than `1/m <= 2^-14`, so `s` is
//! within 3 raw units (`3·2^-16` of a face) of the exact value; directions along an axis, an
//! edge or a corner (`sc` zero or `±|ma|`) are exact whatever `k` (tested).
//!
//! # Procedural sky
//!
//! [`fill_sky`] fills six Rgb565 faces of any size with the benchmark sky (scene S3): a
//! vertical gradient by the world-space direction's `y`, and a square yellow sun on +X. See
//! its docs for the formula.

use crate::math::{Scalar, Vec3};
use crate::texture::{
    format, Bilinear, ClampToEdge, Filter, Nearest, Rgba8, TexelFormat, Texture, TextureError,
    MAX_SIZE,
};
use embedded_graphics_core::pixelcolor::Rgb888;

/// A cube face, in the OpenGL order (`index()` 0 to 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Face {
    /// `+x`.
    PosX = 0,
    /// `-x`.
    NegX = 1,
    /// `+y` (up).
    PosY = 2,
    /// `-y` (down).
    NegY = 3,
    /// `+z`.
    PosZ = 4,
    /// `-z`.
    NegZ = 5,
}

impl Face {
    /// All faces, in index order.
    pub const ALL: [Face; 6] = [
        Face::PosX,
        Face::NegX,
        Face::PosY,
        Face::NegY,
        Face::PosZ,
        Face::NegZ,
    ];

    /// The face's index, `0..6` (+X, -X, +Y, -Y, +Z, -Z).
    #[inline(always)]
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Where a direction meets the cube: the face and `(s, t)` in `[0, 1]` (Q16.16), the face
/// texture's `(u, v)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceCoords {
    /// The face.
    pub face: Face,
    /// `s = (sc/|ma| + 1)/2`: the face's `u`.
    pub s: Scalar,
    /// `t = (tc/|ma| + 1)/2`: the face's `v` (0 = first row).
    pub t: Scalar,
}

/// `floor(n·2^15 / m)` for `1 <= m < 2^15`, `n <= 2m`, from `r = floor(2^30 / m)`
/// (module docs, "Division and bit budget").
#[inline(always)]
fn ratio(n: u32, m: u32, r: u32) -> u32 {
    let mut q = (n * r) >> 15;
    let mut rem = (n << 15) - q * m;
    if rem >= m {
        q += 1;
        rem -= m;
    }
    if rem >= m {
        q += 1;
    }
    q
}

/// `m ± (|c| >> k)`: the numerator of `(sc/|ma| + 1)/2` for `sc = ±c` (`flip` negates).
#[inline(always)]
fn numerator(c: i32, flip: bool, k: u32, m: u32) -> u32 {
    let mag = c.unsigned_abs() >> k; // <= m: |c| <= |ma|
    if (c < 0) != flip {
        m - mag
    } else {
        m + mag
    }
}

/// The face a direction selects and its `(s, t)` there (module docs: the OpenGL table,
/// ties to `x` over `y` over `z`, the zero vector to the centre of +X).
///
/// ```
/// use fixel::cubemap::{face_coords, Face};
/// use fixel::math::{Scalar, Vec3};
/// let c = face_coords(Vec3::from_f32(1.0, 0.5, -0.25).unwrap());
/// // +X: sc = -z = 0.25, tc = -y = -0.5.
/// assert_eq!((c.face, c.s, c.t), (Face::PosX, Scalar::from_num(0.625), Scalar::from_num(0.25)));
/// // An edge: |x| == |y| goes to X.
/// assert_eq!(face_coords(Vec3::from_f32(-2.0, 2.0, 0.0).unwrap()).face, Face::NegX);
/// assert_eq!(face_coords(Vec3::default()).face, Face::PosX);
/// ```
#[inline]
pub fn face_coords(dir: Vec3) -> FaceCoords {
    let (x, y, z) = (dir.x.to_bits(), dir.y.to_bits(), dir.z.to_bits());
    let (ax, ay, az) = (x.unsigned_abs(), y.unsigned_abs(), z.unsigned_abs());
    // (face, sc component, negate it, tc component, negate it, |ma|)
    let (face, sc, sflip, tc, tflip, ma) = if ax >= ay && ax >= az {
        if x >= 0 {
            (Face::PosX, z, true, y, true, ax)
        } else {
            (Face::NegX, z, false, y, true, ax)
        }
    } else if ay >= az {
        if y >= 0 {
            (Face::PosY, x, false, z, false, ay)
        } else {
            (Face::NegY, x, false, z, true, ay)
        }
    } else if z >= 0 {
        (Face::PosZ, x, false, y, true, az)
    } else {
        (Face::NegZ, x, true, y, true, az)
    };
    if ma == 0 {
        let half = Scalar::from_bits(1 << 15);
        return FaceCoords {
            face,
            s: half,
            t: half,
        };
    }
    let k = (32 - ma.leading_zeros()).saturating_sub(15);
    // [1, 2^15); `max` only lets the compiler drop the division-by-zero panic path.
    let m = (ma >> k).max(1);
    let r = (1u32 << 30) / m;
    let s = ratio(numerator(sc, sflip, k, m), m, r);
    let t = ratio(numerator(tc, tflip, k, m), m, r);
    FaceCoords {
        face,
        s: Scalar::from_bits(s as i32),
        t: Scalar::from_bits(t as i32),
    }
}

/// Why a cube map could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CubeMapError {
    /// A face is not square.
    NotSquare {
        /// The face.
        face: Face,
    },
    /// A face's size differs from the +X face's.
    SizeMismatch {
        /// The face.
        face: Face,
    },
    /// A face's texture was rejected (size or data length).
    Texture(TextureError),
}

/// Six square faces of one size and format, sampled by direction.
///
/// Guarantee (established by [`CubeMap::new`]): every face is `size x size` texels.
pub struct CubeMap<'a, F: TexelFormat> {
    faces: [Texture<'a, F>; 6],
}

impl<F: TexelFormat> Clone for CubeMap<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<F: TexelFormat> Copy for CubeMap<'_, F> {}

impl<F: TexelFormat> core::fmt::Debug for CubeMap<'_, F> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CubeMap")
            .field("format", &F::NAME)
            .field("size", &self.size())
            .finish()
    }
}

impl<'a, F: TexelFormat> CubeMap<'a, F> {
    /// A cube map from six faces in [`Face`] order (+X, -X, +Y, -Y, +Z, -Z), each square and of
    /// one size. `const`, so a cube map over flash data can be a `static`.
    pub const fn new(faces: [Texture<'a, F>; 6]) -> Result<Self, CubeMapError> {
        let size = faces[0].width();
        let mut i = 0;
        while i < 6 {
            if faces[i].width() != faces[i].height() {
                return Err(CubeMapError::NotSquare { face: Face::ALL[i] });
            }
            if faces[i].width() != size {
                return Err(CubeMapError::SizeMismatch { face: Face::ALL[i] });
            }
            i += 1;
        }
        Ok(CubeMap { faces })
    }

    /// The texture of one face.
    #[inline(always)]
    pub fn face(&self, face: Face) -> &Texture<'a, F> {
        &self.faces[face.index()]
    }

    /// Face size in texels.
    #[inline(always)]
    pub const fn size(&self) -> u32 {
        self.faces[0].width()
    }

    /// Samples in direction `dir` with filter `Fi`, clamped at the face edges.
    #[inline]
    pub fn sample<Fi: Filter>(&self, dir: Vec3) -> Rgba8 {
        let c = face_coords(dir);
        self.faces[c.face.index()].sample::<Fi, ClampToEdge, ClampToEdge>(c.s, c.t)
    }

    /// Nearest-texel sample in direction `dir`.
    #[inline]
    pub fn nearest(&self, dir: Vec3) -> Rgba8 {
        self.sample::<Nearest>(dir)
    }

    /// Bilinear sample in direction `dir` (clamped at face edges, no filtering across faces).
    #[inline]
    pub fn bilinear(&self, dir: Vec3) -> Rgba8 {
        self.sample::<Bilinear>(dir)
    }
}

impl<'a> CubeMap<'a, format::Rgb565> {
    /// A cube map over six Rgb565 faces of `size x size` texels stored as arrays of
    /// `T = size²` texels (what [`fill_sky`] fills).
    ///
    /// ```
    /// use fixel::cubemap::{fill_sky, CubeMap, SkyFaces, SKY_SIZE};
    /// use fixel::math::Vec3;
    /// use fixel::texture::Rgba8;
    /// let mut faces: Box<SkyFaces> = Box::new([[0; 64 * 64]; 6]);
    /// fill_sky(&mut faces, SKY_SIZE).unwrap();
    /// let sky = CubeMap::rgb565(&faces, SKY_SIZE).unwrap();
    /// // Straight at the sun, and straight up (the top colour, through Rgb565).
    /// assert_eq!(sky.nearest(Vec3::from_f32(1.0, 0.0, 0.0).unwrap()), Rgba8::opaque(255, 231, 82));
    /// assert_eq!(sky.nearest(Vec3::from_f32(0.0, 1.0, 0.0).unwrap()), Rgba8::opaque(173, 198, 255));
    /// ```
    pub const fn rgb565<const T: usize>(
        faces: &'a [[u16; T]; 6],
        size: u32,
    ) -> Result<Self, CubeMapError> {
        let first = match Texture::rgb565(size, size, &faces[0]) {
            Ok(t) => t,
            Err(e) => return Err(CubeMapError::Texture(e)),
        };
        let mut out = [first; 6];
        let mut i = 1;
        while i < 6 {
            out[i] = match Texture::rgb565(size, size, &faces[i]) {
                Ok(t) => t,
                Err(e) => return Err(CubeMapError::Texture(e)),
            };
            i += 1;
        }
        Self::new(out)
    }
}

/// The benchmark sky's face size (scene S3).
pub const SKY_SIZE: u32 = 64;

/// Storage for the benchmark sky: six 64x64 Rgb565 faces (49,152 bytes).
pub type SkyFaces = [[u16; (SKY_SIZE * SKY_SIZE) as usize]; 6];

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

/// Fills six Rgb565 faces of `size x size` texels (`T = size²` each, [`Face`] order) with the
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

    /// `ratio` against exact division over every denominator and the numerators at the
    /// ends and the middle of its range.
    #[test]
    fn ratio_is_exact_floor() {
        for m in 1u32..(1 << 15) {
            let r = (1u32 << 30) / m;
            for n in [0, 1, m - 1, m, m + 1, 2 * m - 1, 2 * m, m / 3, (5 * m) / 3] {
                if n <= 2 * m {
                    assert_eq!(ratio(n, m, r), ((n as u64) << 15) as u32 / m, "{n}/{m}");
                }
            }
        }
    }
}
