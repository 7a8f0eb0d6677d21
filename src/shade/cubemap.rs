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
use crate::math::{Scalar, Vec3};
use crate::shade::texture::{
    format, Bilinear, ClampToEdge, Filter, Nearest, Rgba8, TexelFormat, Texture, TextureError,
};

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

    /// The face's name: `"+x"`, `"-x"`, `"+y"`, `"-y"`, `"+z"` or `"-z"`.
    pub const fn name(self) -> &'static str {
        match self {
            Face::PosX => "+x",
            Face::NegX => "-x",
            Face::PosY => "+y",
            Face::NegY => "-y",
            Face::PosZ => "+z",
            Face::NegZ => "-z",
        }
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
/// use fixel::shade::cubemap::{face_coords, Face};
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
#[non_exhaustive]
pub enum CubeMapError {
    /// A face is not square.
    NotSquare {
        /// The face.
        face: Face,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// A face's size differs from the +X face's.
    SizeMismatch {
        /// The face.
        face: Face,
        /// Its side.
        size: u32,
        /// The +X face's side.
        expected: u32,
    },
    /// A face's texture was rejected (size or data length).
    Texture(TextureError),
}

impl core::fmt::Display for CubeMapError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CubeMapError::NotSquare {
                face,
                width,
                height,
            } => write!(
                f,
                "cube face {} is {width}x{height}, not square",
                face.name()
            ),
            CubeMapError::SizeMismatch {
                face,
                size,
                expected,
            } => write!(
                f,
                "cube face {} is {size}x{size}, the +x face is {expected}x{expected}",
                face.name()
            ),
            CubeMapError::Texture(e) => write!(f, "a cube face's texture was rejected: {e}"),
        }
    }
}

impl core::error::Error for CubeMapError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            CubeMapError::Texture(e) => Some(e),
            _ => None,
        }
    }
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
            let (width, height) = (faces[i].width(), faces[i].height());
            if width != height {
                return Err(CubeMapError::NotSquare {
                    face: Face::ALL[i],
                    width,
                    height,
                });
            }
            if width != size {
                return Err(CubeMapError::SizeMismatch {
                    face: Face::ALL[i],
                    size: width,
                    expected: size,
                });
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
    /// `T = size²` texels (what `fixel::scenes::sky::fill_sky`, feature `scenes`, fills).
    ///
    /// ```
    /// # #[cfg(feature = "scenes")] {
    /// use fixel::scenes::sky::{fill_sky, SkyFaces, SKY_SIZE};
    /// use fixel::shade::cubemap::CubeMap;
    /// use fixel::math::Vec3;
    /// use fixel::shade::texture::Rgba8;
    /// let mut faces: Box<SkyFaces> = Box::new([[0; 64 * 64]; 6]);
    /// fill_sky(&mut faces, SKY_SIZE).unwrap();
    /// let sky = CubeMap::rgb565(&faces, SKY_SIZE).unwrap();
    /// // Straight at the sun, and straight up (the top colour, through Rgb565).
    /// assert_eq!(sky.nearest(Vec3::from_f32(1.0, 0.0, 0.0).unwrap()), Rgba8::opaque(255, 231, 82));
    /// assert_eq!(sky.nearest(Vec3::from_f32(0.0, 1.0, 0.0).unwrap()), Rgba8::opaque(173, 198, 255));
    /// # }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_messages() {
        use core::fmt::Write;
        let text = |e: &dyn core::error::Error| {
            let mut s = heapless::String::<128>::new();
            write!(s, "{e}").unwrap();
            s
        };
        let e = CubeMapError::NotSquare {
            face: Face::NegY,
            width: 16,
            height: 8,
        };
        assert_eq!(text(&e), "cube face -y is 16x8, not square");
        let e = CubeMapError::SizeMismatch {
            face: Face::PosZ,
            size: 8,
            expected: 16,
        };
        assert_eq!(text(&e), "cube face +z is 8x8, the +x face is 16x16");
        let e = CubeMapError::Texture(TextureError::Size {
            width: 0,
            height: 0,
        });
        assert_eq!(
            text(&e),
            "a cube face's texture was rejected: texture size 0x0 is outside 1..=4096 per side"
        );
        assert!(core::error::Error::source(&e).is_some());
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
