//! Textures over borrowed texel data: formats, wrap modes, nearest and bilinear filtering.
//!
//! **Input → output.** A [`Texture`] borrows texel data (in flash or RAM) and is sampled at a
//! texture coordinate `(u, v)` ([`Scalar`], Q16.16); a sample is an [`Rgba8`] colour. The
//! fragment shaders that use it receive `u, v` as interpolated lanes, exactly what
//! [`crate::mesh::VertexAttributes::uv`] holds.
//!
//! # Coordinates
//!
//! `u, v` are in **texture periods**: `1.0` is one whole texture width (height). `v = 0` is the
//! first row of the texel data, i.e. the top row of the image (PNG order). Texel `i` of a row of
//! `W` covers `[i/W, (i+1)/W)`; its centre is `(i + 0.5)/W`. Every `i32` raw coordinate is
//! admitted: wrapping is exact for all of them (tested at `±1000.25` periods and at `i32::MIN`
//! and `i32::MAX` raw), nothing panics and nothing overflows.
//!
//! # Formats
//!
//! The format is a type parameter ([`format`]), so the fetch in the pixel loop never branches
//! on it. Each has its own checked constructor.
//!
//! | format | data | one texel | colour |
//! |---|---|---|---|
//! | [`format::Rgb565`] | `&[u16]` | `r << 11 \| g << 5 \| b` (embedded-graphics `RawU16`) | channels widened like embedded-graphics (`round(c·255/31)`, `round(c·255/63)`), alpha 255 |
//! | [`format::Rgb888`] | `&[u8]` | 3 bytes `r, g, b` | alpha 255 |
//! | [`format::Gray8`] | `&[u8]` | 1 byte `l` | `(l, l, l, 255)` |
//! | [`format::Palette8`] | `&[u8]` + palette `&[[u8; 4]]` (`r, g, b, a`; 1 to 256 entries) | 1 byte index | the palette entry, alpha included |
//! | [`format::Rgba8888`] | `&[u8]` | 4 bytes `r, g, b, a` | as stored |
//! | [`format::Argb4444`] | `&[u16]` | `a << 12 \| r << 8 \| g << 4 \| b` | channels widened by `c·17` (exact) |
//!
//! Alpha is straight (not premultiplied). Rows are stored top to bottom, `width` texels each,
//! with no padding. Because the Rgb565 widening is embedded-graphics' own, an Rgb565 texel
//! sampled with [`Nearest`] and converted back to `Rgb565` is the stored texel (tested for all
//! 65,536 values); [`Texture::nearest_rgb565`] skips the round trip.
//!
//! # Construction: checked once, usable in `static`
//!
//! The constructors ([`Texture::rgb565`] and the others) are `const fn` and check everything:
//! `1 <= width, height <= `[`MAX_SIZE`], the data length is exactly `width · height` texels,
//! and for [`format::Palette8`] the palette has 1 to 256 entries and every index names one.
//! After that no sample can fail. In a `static` the check runs at compile time: a `match`
//! whose error arm panics turns a bad texture into a build error, never a run-time panic.
//!
//! ```
//! use fixel::math::Scalar;
//! use fixel::shade::texture::{format, ClampToEdge, Repeat, Rgba8, Texture, TextureError};
//!
//! // A 2x2 checkerboard in flash: white, black / black, white (Rgb565).
//! static TEXELS: [u16; 4] = [0xFFFF, 0x0000, 0x0000, 0xFFFF];
//! static CHECKER: Texture<'static, format::Rgb565> = match Texture::rgb565(2, 2, &TEXELS) {
//!     Ok(t) => t,
//!     Err(_) => panic!("bad texture"), // evaluated at compile time
//! };
//!
//! let quarter = Scalar::from_num(0.25);
//! let three_quarters = Scalar::from_num(0.75);
//! assert_eq!(CHECKER.nearest::<Repeat, Repeat>(quarter, quarter), Rgba8::opaque(255, 255, 255));
//! assert_eq!(CHECKER.nearest::<Repeat, Repeat>(three_quarters, quarter), Rgba8::opaque(0, 0, 0));
//! // Repeat: -0.75 periods is 0.25; clamp: it is the left column.
//! let neg = Scalar::from_num(-0.75);
//! assert_eq!(CHECKER.nearest::<Repeat, Repeat>(neg, quarter), Rgba8::opaque(255, 255, 255));
//! assert_eq!(CHECKER.nearest::<ClampToEdge, Repeat>(neg, three_quarters), Rgba8::opaque(0, 0, 0));
//! // Half-way between the two texels of a row, bilinear returns the rounded mean.
//! let half = Scalar::from_num(0.5);
//! assert_eq!(CHECKER.bilinear::<Repeat, Repeat>(half, quarter), Rgba8::opaque(128, 128, 128));
//!
//! assert_eq!(Texture::rgb565(2, 3, &TEXELS).unwrap_err(), TextureError::Length { expected: 6, actual: 4 });
//! ```
//!
//! # Wrap modes
//!
//! With `i` an integer texel index of an axis of `W` texels:
//!
//! | mode | texel used for index `i` |
//! |---|---|
//! | [`Repeat`] | `i mod W` (floor modulo) |
//! | [`ClampToEdge`] | `clamp(i, 0, W - 1)` |
//! | [`MirroredRepeat`] | `j = i mod 2W`; `j` if `j < W`, else `2W - 1 - j` (OpenGL's `MIRRORED_REPEAT`) |
//!
//! # Filters
//!
//! - [`Nearest`]: `i = floor(u·W)`, wrapped.
//! - [`Bilinear`]: the texel-space position `p = u·W - 1/2`; taps `i0 = floor(p)` and `i0 + 1`,
//!   each wrapped (so the wrap mode applies to every one of the 4 taps); the fraction
//!   `p - i0` is rounded to 8 bits, `a = round(256·(p - i0))` in `0..=256` (ties up). With `b`
//!   the same for `v`, the weights `(256-a)(256-b), a(256-b), (256-a)b, ab` sum to exactly
//!   `2^16`, and each channel is `(Σ c·w + 2^15) >> 16`: rounded to nearest, ties up. So a
//!   constant texture returns the constant exactly, a texel centre returns the texel (the
//!   fraction is 0), and half-way between two texels gives `(c0 + c1 + 1) >> 1`. Opaque formats
//!   skip the alpha channel (it is 255). Alpha is straight and filtering does not premultiply
//!   it, so under [`Bilinear`] a transparent texel's colour bleeds into its neighbours.
//!
//!
//! [`Texture::bilinear_q8`] takes the same taps with 12-bit weights (`a = round(4096·(p - i0))`,
//! weights summing to `2^24`) and returns each channel in `1/256`, `(Σ c·w + 2^15) >> 16`: for
//! a shader that multiplies the texel by lighting and rounds once, where rounding the texel to
//! 8 bits first would add up to half an LSB before the lighting's own rounding.
//!
//! The coordinate itself has `2^16` steps per period, so an axis of `W` texels resolves
//! `2^16 / W` positions per texel: 256 for `W = 256`, only 16 at `W = 4096`. Texel centres are
//! exactly representable when `W` is a power of two; for other sizes the nearest raw value is
//! off by at most `W/2` units of `2^-16` texel, which rounds to a fraction of 0 (the exact
//! texel) for every `W < 256`.
//!
//! # Bit budget
//!
//! | quantity | range | type | why it fits |
//! |---|---|---|---|
//! | raw coordinate `c` | any `i32` | `i32` | |
//! | repeat / mirror phase `f = c mod 2^16` / `c mod 2^17` | `[0, 2^17)` | `u32` | a mask: the period is `2^16` raw units whatever `W` is |
//! | clamp phase `clamp(c, 0, 2^16)` | `[0, 2^16]` | `i32` | values outside clamp to the same taps (module tests) |
//! | `f·W` | `< 2^17 · 2^12 = 2^29` | `u32`/`i32` | `W <= 4096` |
//! | bilinear `p = f·W - 2^15` (units of `2^-16` texel) | `[-2^15, 2^29)` | `i32` | |
//! | texel index `y·W + x` | `< 2^24` | `u32` | `W, H <= 4096` |
//! | data length `W·H·4` | `<= 2^26` | `u64` in the check | |
//! | weight products `w` | `<= 2^16`, `Σ w = 2^16` | `u32` | |
//! | `Σ c·w + 2^15` | `< 255·2^16 + 2^15 < 2^24` | `u32` | |
//! | `bilinear_q8`: 12-bit weight products | `<= 2^24`, `Σ w = 2^24` | `u32` | `4096² = 2^24` |
//! | `bilinear_q8`: `Σ c·w + 2^15` | `<= 255·2^24 + 2^15 < 2^32` | `u32` | |
//!
//! [`MAX_SIZE`] = 4096 comes from this budget: a mirrored period is `2^17` raw units, and
//! `2^17·W` must stay below `2^31` with a factor of two to spare (`2^29`), and at `W = 4096` the
//! coordinate already resolves only 4 bits of sub-texel position.
//!
//! **No modulo for any size.** Because coordinates are in periods, wrapping is a mask on the
//! raw coordinate for every size (the power-of-two fast path, applied to all sizes), and the
//! scale to texels is one multiply, `(f·W) >> 16`. For a power-of-two `W = 2^k` that equals
//! `f >> (16 - k)`, and on Cortex-M0+/M3/M4 a `MUL` costs what a shift does, so there is one
//! code path and no division or modulo anywhere.
//!
//! # Selecting wrap and filter: types
//!
//! Wrap modes ([`Repeat`], [`ClampToEdge`], [`MirroredRepeat`]) and filters ([`Nearest`],
//! [`Bilinear`]) are zero-sized types chosen by type parameter, per axis:
//! `tex.sample::<Bilinear, Repeat, ClampToEdge>(u, v)`, or bundled once in a [`Sampler`] a
//! shader stores. Each combination compiles to its own straight-line code: no per-sample
//! `match`, no function pointers; the cost is one copy of the sampling code per combination a
//! program uses: on a Cortex-M4 at opt-level "s", a repeat/repeat [`Texture::nearest_rgb565`]
//! is 19 instructions, a bilinear Rgb565 sample about 200 (four fetches and decodes included).
//! A renderer that picks modes at run time matches once per sample on top of that.
//!
//! # Rebasing per triangle
//!
//! Texture coordinates can be large (a floor tiled 1,000 times). [`Wrap::rebase`] (and
//! [`Sampler::rebase`], for the [`FragmentShader::prepare`](crate::pipeline::FragmentShader::prepare)
//! hook) subtracts from a triangle's three raw coordinates one whole number of periods (an
//! even number for [`MirroredRepeat`], nothing for [`ClampToEdge`]) so that the smallest lies
//! in `[0, 1)` period (`[0, 2)` for mirror). The sampled texel depends on the raw coordinate
//! only modulo `2^16` (repeat) or `2^17` (mirror), and the rasterizer's lanes are
//! `a0 + (terms in the differences)`, so every interpolated value moves by the same multiple:
//! affine sampling is unchanged bit for bit (tested, in the pipeline too). Under perspective
//! correction ([`crate::shade::perspective`]) the lanes become rounded products `a·q`, so there
//! rebasing is not bit-exact: it changes a sample only through those rounding errors, and makes
//! them smaller (`recip60`'s relative error `2^-27` scales with the coordinate). If the rebased
//! largest coordinate would exceed the varying limit (`2^30` raw: a triangle spanning about
//! 16,383 periods or more) the lanes are left unchanged.

use crate::math::Scalar;
use core::marker::PhantomData;
use embedded_graphics_core::pixelcolor::{raw::RawU16, Rgb565 as EgRgb565, Rgb888 as EgRgb888};

/// Largest texture width or height (and smallest is 1); see "Bit budget" in the module docs.
pub const MAX_SIZE: u32 = 4096;

/// Largest number of palette entries of an [`format::Palette8`] texture.
pub const MAX_PALETTE: usize = 256;

/// Raw units of one texture period (`1.0` in Q16.16).
const PERIOD: i32 = 1 << 16;

/// Half a texel in units of `2^-16` texel.
const HALF: i32 = 1 << 15;

/// A sampled colour: 8-bit red, green, blue and straight (not premultiplied) alpha.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Rgba8 {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Alpha, 255 = opaque.
    pub a: u8,
}

impl Rgba8 {
    /// Transparent black, `(0, 0, 0, 0)`.
    pub const TRANSPARENT: Rgba8 = Rgba8::new(0, 0, 0, 0);

    /// A colour from its four channels.
    pub const fn new(r: u8, g: u8, b: u8, a: u8) -> Self {
        Rgba8 { r, g, b, a }
    }

    /// An opaque colour (alpha 255).
    pub const fn opaque(r: u8, g: u8, b: u8) -> Self {
        Rgba8 { r, g, b, a: 255 }
    }
}

impl From<Rgba8> for EgRgb888 {
    /// Drops alpha.
    #[inline(always)]
    fn from(c: Rgba8) -> Self {
        EgRgb888::new(c.r, c.g, c.b)
    }
}

impl From<Rgba8> for EgRgb565 {
    /// Drops alpha; embedded-graphics' integer conversion (`round(c·31/255)`, `round(c·63/255)`).
    #[inline(always)]
    fn from(c: Rgba8) -> Self {
        EgRgb565::from(EgRgb888::new(c.r, c.g, c.b))
    }
}

/// Why a texture could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TextureError {
    /// Width or height is 0 or above [`MAX_SIZE`].
    Size {
        /// The width given.
        width: u32,
        /// The height given.
        height: u32,
    },
    /// The data does not hold exactly `width · height` texels.
    Length {
        /// Elements (`u8` or `u16`) needed.
        expected: usize,
        /// Elements given.
        actual: usize,
    },
    /// The palette is empty or has more than [`MAX_PALETTE`] entries.
    PaletteLength {
        /// Entries given.
        len: usize,
    },
    /// A texel's index names no palette entry.
    IndexOutOfPalette {
        /// The texel (`y · width + x`).
        texel: usize,
        /// The index it holds.
        index: u8,
    },
}

impl core::fmt::Display for TextureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TextureError::Size { width, height } => write!(
                f,
                "texture size {width}x{height} is outside 1..={MAX_SIZE} per side"
            ),
            TextureError::Length { expected, actual } => write!(
                f,
                "texture data has {actual} elements, its size needs exactly {expected}"
            ),
            TextureError::PaletteLength { len } => write!(
                f,
                "the palette has {len} entries, it must have 1..={MAX_PALETTE}"
            ),
            TextureError::IndexOutOfPalette { texel, index } => write!(
                f,
                "texel {texel} holds index {index}, which names no palette entry"
            ),
        }
    }
}

impl core::error::Error for TextureError {}

mod sealed {
    pub trait Sealed {}
}

/// A texel format: how one texel is stored and decoded (the types in [`format`]).
pub trait TexelFormat: sealed::Sealed + Copy {
    /// The element type of the data (`u8` or `u16`).
    type Storage: Copy;
    /// Elements per texel.
    const ELEMENTS: usize;
    /// Whether every texel has alpha 255 (bilinear filtering then skips alpha).
    const OPAQUE: bool;
    /// The format's name (for `Debug`).
    const NAME: &'static str;
    /// Decodes texel `index`. Never panics: an index past the data (impossible for a
    /// texture built by its checked constructor) gives [`Rgba8::TRANSPARENT`].
    fn fetch(texels: &[Self::Storage], palette: &[[u8; 4]], index: usize) -> Rgba8;
}

/// The texel formats (marker types for [`Texture`]'s type parameter).
pub mod format {
    use super::{sealed, Rgba8, TexelFormat};

    /// embedded-graphics' `Rgb565` widening of a 5- or 6-bit channel to 8 bits:
    /// `(v · floor(255·2^24 / max) + 2^23) >> 24` = `round(v·255/max)`; below `2^32`.
    #[inline(always)]
    pub(super) const fn widen(v: u32, max: u32) -> u8 {
        ((v * ((255 << 24) / max) + (1 << 23)) >> 24) as u8
    }

    /// 16-bit `r5 g6 b5` (embedded-graphics `RawU16` layout); opaque.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Rgb565;
    /// 3 bytes per texel, `r, g, b`; opaque.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Rgb888;
    /// 1 byte of luminance per texel; opaque.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Gray8;
    /// 1 byte palette index per texel; a palette of 1 to 256 `[r, g, b, a]` colours.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Palette8;
    /// 4 bytes per texel, `r, g, b, a`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Rgba8888;
    /// 16-bit `a4 r4 g4 b4` (alpha in the top nibble); channels widened by `·17`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub struct Argb4444;

    impl sealed::Sealed for Rgb565 {}
    impl sealed::Sealed for Rgb888 {}
    impl sealed::Sealed for Gray8 {}
    impl sealed::Sealed for Palette8 {}
    impl sealed::Sealed for Rgba8888 {}
    impl sealed::Sealed for Argb4444 {}

    /// Bytes per texel of format `F` (the palette aside).
    const fn texel_bytes<F: TexelFormat>() -> usize {
        F::ELEMENTS * core::mem::size_of::<F::Storage>()
    }

    // The bytes per texel quoted above and in the module docs.
    const _: () = {
        assert!(texel_bytes::<Rgb565>() == 2 && texel_bytes::<Rgb888>() == 3);
        assert!(texel_bytes::<Gray8>() == 1 && texel_bytes::<Palette8>() == 1);
        assert!(texel_bytes::<Rgba8888>() == 4 && texel_bytes::<Argb4444>() == 2);
    };

    impl TexelFormat for Rgb565 {
        type Storage = u16;
        const ELEMENTS: usize = 1;
        const OPAQUE: bool = true;
        const NAME: &'static str = "Rgb565";
        #[inline(always)]
        fn fetch(texels: &[u16], _: &[[u8; 4]], index: usize) -> Rgba8 {
            match texels.get(index) {
                Some(&t) => {
                    let t = t as u32;
                    Rgba8::opaque(
                        widen(t >> 11, 31),
                        widen((t >> 5) & 63, 63),
                        widen(t & 31, 31),
                    )
                }
                None => Rgba8::TRANSPARENT,
            }
        }
    }

    impl TexelFormat for Rgb888 {
        type Storage = u8;
        const ELEMENTS: usize = 3;
        const OPAQUE: bool = true;
        const NAME: &'static str = "Rgb888";
        #[inline(always)]
        fn fetch(texels: &[u8], _: &[[u8; 4]], index: usize) -> Rgba8 {
            // `index < width·height`, so `3·index + 3 <= texels.len()` cannot overflow.
            let at = index.wrapping_mul(3);
            match texels.get(at..at.wrapping_add(3)) {
                Some(&[r, g, b]) => Rgba8::opaque(r, g, b),
                _ => Rgba8::TRANSPARENT,
            }
        }
    }

    impl TexelFormat for Gray8 {
        type Storage = u8;
        const ELEMENTS: usize = 1;
        const OPAQUE: bool = true;
        const NAME: &'static str = "Gray8";
        #[inline(always)]
        fn fetch(texels: &[u8], _: &[[u8; 4]], index: usize) -> Rgba8 {
            match texels.get(index) {
                Some(&l) => Rgba8::opaque(l, l, l),
                None => Rgba8::TRANSPARENT,
            }
        }
    }

    impl TexelFormat for Palette8 {
        type Storage = u8;
        const ELEMENTS: usize = 1;
        const OPAQUE: bool = false;
        const NAME: &'static str = "Palette8";
        #[inline(always)]
        fn fetch(texels: &[u8], palette: &[[u8; 4]], index: usize) -> Rgba8 {
            match texels.get(index) {
                Some(&i) => match palette.get(i as usize) {
                    Some(&[r, g, b, a]) => Rgba8::new(r, g, b, a),
                    None => Rgba8::TRANSPARENT,
                },
                None => Rgba8::TRANSPARENT,
            }
        }
    }

    impl TexelFormat for Rgba8888 {
        type Storage = u8;
        const ELEMENTS: usize = 4;
        const OPAQUE: bool = false;
        const NAME: &'static str = "Rgba8888";
        #[inline(always)]
        fn fetch(texels: &[u8], _: &[[u8; 4]], index: usize) -> Rgba8 {
            let at = index.wrapping_mul(4);
            match texels.get(at..at.wrapping_add(4)) {
                Some(&[r, g, b, a]) => Rgba8::new(r, g, b, a),
                _ => Rgba8::TRANSPARENT,
            }
        }
    }

    impl TexelFormat for Argb4444 {
        type Storage = u16;
        const ELEMENTS: usize = 1;
        const OPAQUE: bool = false;
        const NAME: &'static str = "Argb4444";
        #[inline(always)]
        fn fetch(texels: &[u16], _: &[[u8; 4]], index: usize) -> Rgba8 {
            match texels.get(index) {
                Some(&t) => {
                    let n = |s: u32| (((t as u32 >> s) & 15) * 17) as u8;
                    Rgba8::new(n(8), n(4), n(0), n(12))
                }
                None => Rgba8::TRANSPARENT,
            }
        }
    }
}

/// A validated texture over borrowed texel data, `F` one of the [`format`] types.
///
/// Guarantees (established by the constructors, relied on by sampling): `1 <= width, height <=`
/// [`MAX_SIZE`], the data holds exactly `width · height` texels, and (for
/// [`format::Palette8`]) every index names a palette entry.
pub struct Texture<'a, F: TexelFormat> {
    texels: &'a [F::Storage],
    palette: &'a [[u8; 4]],
    width: u32,
    height: u32,
    format: PhantomData<F>,
}

impl<F: TexelFormat> Clone for Texture<'_, F> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<F: TexelFormat> Copy for Texture<'_, F> {}

impl<F: TexelFormat> core::fmt::Debug for Texture<'_, F> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Texture")
            .field("format", &F::NAME)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("palette_len", &self.palette.len())
            .finish()
    }
}

/// The size and length checks every constructor shares.
const fn check_size(
    width: u32,
    height: u32,
    len: usize,
    elements: usize,
) -> Result<(), TextureError> {
    if width == 0 || height == 0 || width > MAX_SIZE || height > MAX_SIZE {
        return Err(TextureError::Size { width, height });
    }
    // At most 4096 · 4096 · 4 = 2^26: exact in u64 on every target.
    let expected = width as u64 * height as u64 * elements as u64;
    if len as u64 != expected {
        return Err(TextureError::Length {
            expected: expected as usize,
            actual: len,
        });
    }
    Ok(())
}

impl<'a, F: TexelFormat> Texture<'a, F> {
    /// Builds the texture once the format's constructor has checked its arguments.
    const fn checked(
        width: u32,
        height: u32,
        texels: &'a [F::Storage],
        palette: &'a [[u8; 4]],
    ) -> Result<Self, TextureError> {
        match check_size(width, height, texels.len(), F::ELEMENTS) {
            Ok(()) => Ok(Texture {
                texels,
                palette,
                width,
                height,
                format: PhantomData,
            }),
            Err(e) => Err(e),
        }
    }

    /// Width in texels (`1..=`[`MAX_SIZE`]).
    #[inline(always)]
    pub const fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels (`1..=`[`MAX_SIZE`]).
    #[inline(always)]
    pub const fn height(&self) -> u32 {
        self.height
    }

    /// The texel data.
    pub const fn texels(&self) -> &'a [F::Storage] {
        self.texels
    }

    /// The palette (empty for formats without one).
    pub const fn palette(&self) -> &'a [[u8; 4]] {
        self.palette
    }

    /// The texel at column `x`, row `y` (row 0 is the top), `None` outside the texture.
    pub fn texel(&self, x: u32, y: u32) -> Option<Rgba8> {
        if x < self.width && y < self.height {
            Some(self.fetch(x, y))
        } else {
            None
        }
    }

    /// Texel `(x, y)` for `x < width`, `y < height` (the wrap modes guarantee it).
    #[inline(always)]
    fn fetch(&self, x: u32, y: u32) -> Rgba8 {
        // y·W + x < 2^24.
        F::fetch(self.texels, self.palette, (y * self.width + x) as usize)
    }

    /// Samples at `(u, v)` with filter `Fi` and wrap modes `WU` (for `u`) and `WV` (for `v`).
    #[inline(always)]
    pub fn sample<Fi: Filter, WU: Wrap, WV: Wrap>(&self, u: Scalar, v: Scalar) -> Rgba8 {
        Fi::sample::<F, WU, WV>(self, u.to_bits(), v.to_bits())
    }

    /// Nearest-texel sample at `(u, v)`: texel `(floor(u·W), floor(v·H))`, wrapped.
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::texture::{format, MirroredRepeat, Repeat, Rgba8, Texture};
    /// // One row of four grey levels: 0, 10, 20, 30.
    /// static ROW: [u8; 4] = [0, 10, 20, 30];
    /// let t = Texture::gray8(4, 1, &ROW).unwrap();
    /// let u = Scalar::from_num(-1000.25); // u·W = -4001: texel 3 repeated, texel 0 mirrored
    /// assert_eq!(t.nearest::<Repeat, Repeat>(u, Scalar::ZERO), Rgba8::opaque(30, 30, 30));
    /// assert_eq!(t.nearest::<MirroredRepeat, Repeat>(u, Scalar::ZERO), Rgba8::opaque(0, 0, 0));
    /// ```
    #[inline(always)]
    pub fn nearest<WU: Wrap, WV: Wrap>(&self, u: Scalar, v: Scalar) -> Rgba8 {
        Nearest::sample::<F, WU, WV>(self, u.to_bits(), v.to_bits())
    }

    /// Bilinear sample at `(u, v)` (module docs, "Filters"): 4 wrapped taps, 8-bit weights,
    /// each channel rounded to nearest (ties up).
    #[inline(always)]
    pub fn bilinear<WU: Wrap, WV: Wrap>(&self, u: Scalar, v: Scalar) -> Rgba8 {
        Bilinear::sample::<F, WU, WV>(self, u.to_bits(), v.to_bits())
    }

    /// Bilinear sample at `(u, v)` kept to 8 fraction bits, for a shader that scales it
    /// further (lighting) and rounds once at the end: the taps of [`Texture::bilinear`] with
    /// 12-bit weights, channels `[r, g, b, a]` in `1/256` (`255 << 8` = full), rounded to
    /// nearest (module docs, "Filters"). A texel centre returns the texel `<< 8` exactly.
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::texture::{Repeat, Texture};
    /// static ROW: [u8; 2] = [0, 255];
    /// let t = Texture::gray8(2, 1, &ROW).unwrap();
    /// // Half-way between the two centres: 127.5 exactly, which `bilinear` rounds to 128.
    /// let half = Scalar::from_bits(1 << 15);
    /// assert_eq!(t.bilinear_q8::<Repeat, Repeat>(half, Scalar::ZERO)[0], 32_640);
    /// assert_eq!(t.bilinear::<Repeat, Repeat>(half, Scalar::ZERO).r, 128);
    /// // Texel centres return the texel exactly.
    /// let centre = |i: i32| Scalar::from_bits((2 * i + 1) << 14);
    /// assert_eq!(t.bilinear_q8::<Repeat, Repeat>(centre(0), Scalar::ZERO)[0], 0);
    /// assert_eq!(t.bilinear_q8::<Repeat, Repeat>(centre(1), Scalar::ZERO)[0], 255 << 8);
    /// ```
    #[inline(always)]
    pub fn bilinear_q8<WU: Wrap, WV: Wrap>(&self, u: Scalar, v: Scalar) -> [u16; 4] {
        let (x0, x1, pa) = WU::taps_at(u.to_bits(), self.width);
        let (y0, y1, pb) = WV::taps_at(v.to_bits(), self.height);
        let (c00, c10) = (self.fetch(x0, y0), self.fetch(x1, y0));
        let (c01, c11) = (self.fetch(x0, y1), self.fetch(x1, y1));
        let (a, b) = (weight12(pa), weight12(pb));
        let (ia, ib) = (4096 - a, 4096 - b);
        // Four weights of at most 2^24 summing to exactly 2^24.
        let (w00, w10, w01, w11) = (ia * ib, a * ib, ia * b, a * b);
        let mix = |p: u8, q: u8, r: u8, s: u8| {
            // <= 255·2^24 + 2^15 < 2^32.
            ((p as u32 * w00 + q as u32 * w10 + r as u32 * w01 + s as u32 * w11 + (1 << 15)) >> 16)
                as u16
        };
        [
            mix(c00.r, c10.r, c01.r, c11.r),
            mix(c00.g, c10.g, c01.g, c11.g),
            mix(c00.b, c10.b, c01.b, c11.b),
            if F::OPAQUE {
                255 << 8
            } else {
                mix(c00.a, c10.a, c01.a, c11.a)
            },
        ]
    }
}

impl<'a> Texture<'a, format::Rgb565> {
    /// An Rgb565 texture (`r << 11 | g << 5 | b` per `u16`, rows top to bottom).
    pub const fn rgb565(width: u32, height: u32, texels: &'a [u16]) -> Result<Self, TextureError> {
        Self::checked(width, height, texels, &[])
    }

    /// The nearest texel as an embedded-graphics `Rgb565`, without widening it to 8 bits and
    /// narrowing it back (the same colour as `Rgb565::from(self.nearest::<WU, WV>(u, v))`).
    #[inline(always)]
    pub fn nearest_rgb565<WU: Wrap, WV: Wrap>(&self, u: Scalar, v: Scalar) -> EgRgb565 {
        let x = WU::nearest(u.to_bits(), self.width);
        let y = WV::nearest(v.to_bits(), self.height);
        let raw = match self.texels.get((y * self.width + x) as usize) {
            Some(&t) => t,
            None => 0,
        };
        EgRgb565::from(RawU16::new(raw))
    }
}

impl<'a> Texture<'a, format::Rgb888> {
    /// An Rgb888 texture (3 bytes `r, g, b` per texel, rows top to bottom).
    pub const fn rgb888(width: u32, height: u32, texels: &'a [u8]) -> Result<Self, TextureError> {
        Self::checked(width, height, texels, &[])
    }
}

impl<'a> Texture<'a, format::Gray8> {
    /// A Gray8 texture (1 byte of luminance per texel, rows top to bottom).
    pub const fn gray8(width: u32, height: u32, texels: &'a [u8]) -> Result<Self, TextureError> {
        Self::checked(width, height, texels, &[])
    }
}

impl<'a> Texture<'a, format::Rgba8888> {
    /// An Rgba8888 texture (4 bytes `r, g, b, a` per texel, rows top to bottom).
    pub const fn rgba8888(width: u32, height: u32, texels: &'a [u8]) -> Result<Self, TextureError> {
        Self::checked(width, height, texels, &[])
    }
}

impl<'a> Texture<'a, format::Argb4444> {
    /// An Argb4444 texture (`a << 12 | r << 8 | g << 4 | b` per `u16`, rows top to bottom).
    pub const fn argb4444(
        width: u32,
        height: u32,
        texels: &'a [u16],
    ) -> Result<Self, TextureError> {
        Self::checked(width, height, texels, &[])
    }
}

impl<'a> Texture<'a, format::Palette8> {
    /// An 8-bit palette texture: one index byte per texel (rows top to bottom) into `palette`
    /// (1 to [`MAX_PALETTE`] colours `[r, g, b, a]`). Checks size and length first, then the
    /// palette length, then every index against the palette (once, here).
    ///
    /// ```
    /// use fixel::shade::texture::{Rgba8, Texture, TextureError};
    /// static PALETTE: [[u8; 4]; 2] = [[0, 0, 0, 0], [255, 0, 0, 255]];
    /// let t = Texture::palette8(2, 1, &[0, 1], &PALETTE).unwrap();
    /// assert_eq!(t.texel(1, 0), Some(Rgba8::opaque(255, 0, 0)));
    /// assert_eq!(
    ///     Texture::palette8(2, 1, &[0, 2], &PALETTE).unwrap_err(),
    ///     TextureError::IndexOutOfPalette { texel: 1, index: 2 }
    /// );
    /// ```
    pub const fn palette8(
        width: u32,
        height: u32,
        indices: &'a [u8],
        palette: &'a [[u8; 4]],
    ) -> Result<Self, TextureError> {
        let t = match Self::checked(width, height, indices, palette) {
            Ok(t) => t,
            Err(e) => return Err(e),
        };
        if palette.is_empty() || palette.len() > MAX_PALETTE {
            return Err(TextureError::PaletteLength { len: palette.len() });
        }
        let mut i = 0;
        while i < indices.len() {
            if indices[i] as usize >= palette.len() {
                return Err(TextureError::IndexOutOfPalette {
                    texel: i,
                    index: indices[i],
                });
            }
            i += 1;
        }
        Ok(t)
    }
}

/// A wrap mode for one axis ([`Repeat`], [`ClampToEdge`], [`MirroredRepeat`]).
///
/// The methods take a raw Q16.16 coordinate (any `i32`) and the axis size `size`
/// (`1..=`[`MAX_SIZE`]; the texture guarantees it).
pub trait Wrap: sealed::Sealed + Copy {
    /// The texel index (`< size`) for a nearest sample: `floor(c·size / 2^16)`, wrapped.
    fn nearest(raw: i32, size: u32) -> u32;

    /// The two bilinear taps (each `< size`) and the weight of the second, `0..=256`:
    /// `p = c·size/2^16 - 1/2`, taps `floor(p)` and `floor(p) + 1` wrapped, weight
    /// `round(256·(p - floor(p)))` (module docs, "Filters").
    #[inline(always)]
    fn taps(raw: i32, size: u32) -> (u32, u32, u32) {
        let (i0, i1, p) = Self::taps_at(raw, size);
        (i0, i1, weight(p))
    }

    /// The two bilinear taps and the position `p` itself, in `2^-16` texel: the weight of
    /// the second tap is the low 16 bits of `p` (what [`Wrap::taps`] rounds to 8 bits, and
    /// [`Texture::bilinear_q8`] to 12).
    fn taps_at(raw: i32, size: u32) -> (u32, u32, i32);

    /// Subtracts one whole number of this mode's periods from all three raw coordinates so
    /// that the smallest lies in `[0, period)` (module docs, "Rebasing per triangle"); leaves
    /// them unchanged if the largest would then exceed `2^30`, or for [`ClampToEdge`].
    fn rebase(coords: &mut [i32; 3]);
}

/// Repeat: texel `i mod W`, period 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Repeat;

/// Clamp to edge: texel `clamp(i, 0, W - 1)`; coordinates outside `[0, 1)` see the edge texels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClampToEdge;

/// Mirrored repeat (OpenGL `MIRRORED_REPEAT`): texel `i` in even periods, `W - 1 - i` in odd
/// ones; period 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MirroredRepeat;

impl sealed::Sealed for Repeat {}
impl sealed::Sealed for ClampToEdge {}
impl sealed::Sealed for MirroredRepeat {}

/// `round(256 · frac / 2^16)` of the low 16 bits of `p` (`0..=256`, ties up).
#[inline(always)]
fn weight(p: i32) -> u32 {
    (((p & 0xFFFF) + 128) >> 8) as u32
}

/// `round(4096 · frac / 2^16)` of the low 16 bits of `p` (`0..=4096`, ties up).
#[inline(always)]
fn weight12(p: i32) -> u32 {
    (((p & 0xFFFF) + 8) >> 4) as u32
}

/// Shared by the repeating modes: subtract a multiple of `2^log2` (all or nothing, in `i64`).
#[inline(always)]
fn rebase_by(coords: &mut [i32; 3], log2: u32) {
    let lo = coords[0].min(coords[1]).min(coords[2]);
    let hi = coords[0].max(coords[1]).max(coords[2]) as i64;
    // floor(lo / 2^log2) · 2^log2: clearing the low bits rounds toward minus infinity.
    let shift = (lo & !((1i32 << log2) - 1)) as i64;
    if hi - shift > 1 << 30 {
        return;
    }
    for c in coords.iter_mut() {
        // In [0, 2^30] by the test above (every c >= lo >= shift).
        *c = (*c as i64 - shift) as i32;
    }
}

impl Wrap for Repeat {
    #[inline(always)]
    fn nearest(raw: i32, size: u32) -> u32 {
        // (c mod 2^16)·W < 2^28.
        ((raw as u32 & 0xFFFF) * size) >> 16
    }

    #[inline(always)]
    fn taps_at(raw: i32, size: u32) -> (u32, u32, i32) {
        let p = (raw & 0xFFFF) * size as i32 - HALF; // [-2^15, 2^28)
        let i0 = p >> 16; // [-1, W - 1]
        let i1 = (i0 + 1) as u32; // [0, W]
        let i0 = if i0 < 0 { size - 1 } else { i0 as u32 };
        let i1 = if i1 == size { 0 } else { i1 };
        (i0, i1, p)
    }

    #[inline(always)]
    fn rebase(coords: &mut [i32; 3]) {
        rebase_by(coords, 16);
    }
}

impl Wrap for ClampToEdge {
    #[inline(always)]
    fn nearest(raw: i32, size: u32) -> u32 {
        // (2^16 - 1)·W >> 16 = W - 1 for W <= 2^16: no second clamp needed.
        (raw.clamp(0, PERIOD - 1) as u32 * size) >> 16
    }

    #[inline(always)]
    fn taps_at(raw: i32, size: u32) -> (u32, u32, i32) {
        // Below 0 both taps are texel 0 and above 2^16 both are texel W - 1, whatever the
        // fraction: clamping the coordinate to [0, 2^16] first changes no result.
        let p = raw.clamp(0, PERIOD) * size as i32 - HALF; // [-2^15, 2^28]
        let i0 = p >> 16; // [-1, W - 1]
        let i1 = (i0 + 1).min(size as i32 - 1) as u32;
        (i0.max(0) as u32, i1, p)
    }

    #[inline(always)]
    fn rebase(_: &mut [i32; 3]) {}
}

impl Wrap for MirroredRepeat {
    #[inline(always)]
    fn nearest(raw: i32, size: u32) -> u32 {
        let j = ((raw as u32 & 0x1_FFFF) * size) >> 16; // (c mod 2^17)·W < 2^29: j < 2W
        if j < size {
            j
        } else {
            2 * size - 1 - j
        }
    }

    #[inline(always)]
    fn taps_at(raw: i32, size: u32) -> (u32, u32, i32) {
        let p = (raw & 0x1_FFFF) * size as i32 - HALF; // [-2^15, 2^29)
        let i0 = p >> 16; // [-1, 2W - 1]
        let w = size as i32;
        // Index i in [-1, 2W]: -1 and 2W (i.e. 2W - 1 and 0 mod 2W) both mirror to texel 0.
        let fold = |i: i32| (if i < w { i } else { 2 * w - 1 - i }).max(0) as u32;
        (fold(i0), fold(i0 + 1), p)
    }

    #[inline(always)]
    fn rebase(coords: &mut [i32; 3]) {
        rebase_by(coords, 17);
    }
}

/// A filter ([`Nearest`] or [`Bilinear`]).
pub trait Filter: sealed::Sealed + Copy {
    /// Samples `tex` at raw Q16.16 coordinates `(u, v)` with wrap modes `WU`, `WV`.
    fn sample<F: TexelFormat, WU: Wrap, WV: Wrap>(tex: &Texture<'_, F>, u: i32, v: i32) -> Rgba8;
}

/// Nearest-texel filtering: one fetch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Nearest;

/// Bilinear filtering in fixed point: four fetches, 8-bit weights, exact for constant
/// textures (module docs, "Filters").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Bilinear;

impl sealed::Sealed for Nearest {}
impl sealed::Sealed for Bilinear {}

impl Filter for Nearest {
    #[inline(always)]
    fn sample<F: TexelFormat, WU: Wrap, WV: Wrap>(tex: &Texture<'_, F>, u: i32, v: i32) -> Rgba8 {
        tex.fetch(WU::nearest(u, tex.width), WV::nearest(v, tex.height))
    }
}

impl Filter for Bilinear {
    #[inline(always)]
    fn sample<F: TexelFormat, WU: Wrap, WV: Wrap>(tex: &Texture<'_, F>, u: i32, v: i32) -> Rgba8 {
        let (x0, x1, a) = WU::taps(u, tex.width);
        let (y0, y1, b) = WV::taps(v, tex.height);
        let (c00, c10) = (tex.fetch(x0, y0), tex.fetch(x1, y0));
        let (c01, c11) = (tex.fetch(x0, y1), tex.fetch(x1, y1));
        let (ia, ib) = (256 - a, 256 - b);
        // Four weights of at most 2^16 summing to exactly 2^16.
        let (w00, w10, w01, w11) = (ia * ib, a * ib, ia * b, a * b);
        let mix = |p: u8, q: u8, r: u8, s: u8| {
            // < 255·2^16 + 2^15 < 2^24.
            ((p as u32 * w00 + q as u32 * w10 + r as u32 * w01 + s as u32 * w11 + (1 << 15)) >> 16)
                as u8
        };
        Rgba8 {
            r: mix(c00.r, c10.r, c01.r, c11.r),
            g: mix(c00.g, c10.g, c01.g, c11.g),
            b: mix(c00.b, c10.b, c01.b, c11.b),
            a: if F::OPAQUE {
                255
            } else {
                mix(c00.a, c10.a, c01.a, c11.a)
            },
        }
    }
}

/// A filter and a wrap mode per axis, fixed by type: what a textured shader stores (zero
/// bytes) to sample and to rebase its triangles' coordinates consistently.
///
/// ```
/// use fixel::math::Scalar;
/// use fixel::shade::texture::{Bilinear, Repeat, Rgba8, Sampler, Texture};
/// static TEXELS: [u8; 2] = [0, 255];
/// let tex = Texture::gray8(2, 1, &TEXELS).unwrap();
/// let sampler = Sampler::<Bilinear, Repeat>::new();
/// // A triangle's (u, v) lanes far from the origin: u = 1000.5, 1001.0, 1000.75 periods.
/// let mut lanes = [[1000 << 16 | 1 << 15, 0], [1001 << 16, 0], [1000 << 16 | 3 << 14, 0]];
/// let before = lanes.map(|l| sampler.sample(&tex, Scalar::from_bits(l[0]), Scalar::from_bits(l[1])));
/// sampler.rebase(&mut lanes, 0, 1);
/// assert_eq!(lanes.map(|l| l[0]), [1 << 15, 1 << 16, 3 << 14]); // smallest in [0, 1)
/// let after = lanes.map(|l| sampler.sample(&tex, Scalar::from_bits(l[0]), Scalar::from_bits(l[1])));
/// assert_eq!(before, after);
/// assert_eq!(after[0], Rgba8::opaque(128, 128, 128));
/// ```
pub struct Sampler<Fi, WU, WV = WU> {
    modes: PhantomData<(Fi, WU, WV)>,
}

impl<Fi, WU, WV> Clone for Sampler<Fi, WU, WV> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<Fi, WU, WV> Copy for Sampler<Fi, WU, WV> {}

impl<Fi, WU, WV> Default for Sampler<Fi, WU, WV> {
    fn default() -> Self {
        Sampler { modes: PhantomData }
    }
}

impl<Fi, WU, WV> core::fmt::Debug for Sampler<Fi, WU, WV> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("Sampler")
    }
}

impl<Fi: Filter, WU: Wrap, WV: Wrap> Sampler<Fi, WU, WV> {
    /// The sampler (it holds no data).
    pub const fn new() -> Self {
        Sampler { modes: PhantomData }
    }

    /// Samples `tex` at `(u, v)`.
    #[inline(always)]
    pub fn sample<F: TexelFormat>(&self, tex: &Texture<'_, F>, u: Scalar, v: Scalar) -> Rgba8 {
        Fi::sample::<F, WU, WV>(tex, u.to_bits(), v.to_bits())
    }

    /// Rebases lane `u_lane` with `WU` and lane `v_lane` with `WV` of a triangle's three
    /// vertices ([`Wrap::rebase`]); for [`FragmentShader::prepare`](crate::pipeline::FragmentShader::prepare).
    /// A lane index `>= N` is ignored.
    #[inline(always)]
    pub fn rebase<const N: usize>(&self, lanes: &mut [[i32; N]; 3], u_lane: usize, v_lane: usize) {
        rebase_lane::<WU, N>(lanes, u_lane);
        rebase_lane::<WV, N>(lanes, v_lane);
    }
}

/// Rebases lane `lane` of a triangle's three vertices with wrap mode `W` ([`Wrap::rebase`]);
/// a lane index `>= N` is ignored.
#[inline(always)]
pub fn rebase_lane<W: Wrap, const N: usize>(lanes: &mut [[i32; N]; 3], lane: usize) {
    if lane >= N {
        return;
    }
    let mut c = [lanes[0][lane], lanes[1][lane], lanes[2][lane]];
    W::rebase(&mut c);
    for (l, c) in lanes.iter_mut().zip(c) {
        l[lane] = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_messages() {
        use core::fmt::Write;
        let text = |e: TextureError| {
            let mut s = heapless::String::<128>::new();
            write!(s, "{e}").unwrap();
            s
        };
        assert_eq!(
            text(TextureError::Size {
                width: 0,
                height: 8
            }),
            "texture size 0x8 is outside 1..=4096 per side"
        );
        assert_eq!(
            text(TextureError::Length {
                expected: 64,
                actual: 63
            }),
            "texture data has 63 elements, its size needs exactly 64"
        );
        assert_eq!(
            text(TextureError::PaletteLength { len: 257 }),
            "the palette has 257 entries, it must have 1..=256"
        );
        assert_eq!(
            text(TextureError::IndexOutOfPalette { texel: 5, index: 9 }),
            "texel 5 holds index 9, which names no palette entry"
        );
    }

    /// The clamp-first shortcut of `ClampToEdge::taps` against the unclamped `i64` formula.
    #[test]
    fn clamp_taps_match_unclamped_formula() {
        for size in [1u32, 2, 3, 5, 64, 4095, 4096] {
            let mut raws: [i32; 12] = [
                i32::MIN,
                -(1 << 20),
                -1,
                0,
                1,
                HALF / size as i32,
                PERIOD - 1,
                PERIOD,
                PERIOD + 1,
                PERIOD + 7,
                1 << 24,
                i32::MAX,
            ];
            raws.sort();
            for raw in raws.into_iter().chain(-70_000..140_000) {
                let p = raw as i64 * size as i64 - HALF as i64;
                let i0 = p.div_euclid(1 << 16);
                let c = |i: i64| i.clamp(0, size as i64 - 1) as u32;
                let (t0, t1, w) = ClampToEdge::taps(raw, size);
                assert_eq!((t0, t1), (c(i0), c(i0 + 1)), "{raw} {size}");
                if t0 != t1 {
                    assert_eq!(w as i64, (p.rem_euclid(1 << 16) + 128) >> 8, "{raw} {size}");
                }
            }
        }
    }

    #[test]
    fn widen_matches_embedded_graphics() {
        use embedded_graphics_core::pixelcolor::RgbColor;
        for v in 0..32u32 {
            let c = EgRgb888::from(EgRgb565::new(v as u8, 0, v as u8));
            assert_eq!((format::widen(v, 31), format::widen(v, 31)), (c.r(), c.b()));
        }
        for v in 0..64u32 {
            let c = EgRgb888::from(EgRgb565::new(0, v as u8, 0));
            assert_eq!(format::widen(v, 63), c.g());
        }
    }
}
