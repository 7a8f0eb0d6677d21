//! Images and texels: an owned 8-bit RGBA [`Image`], and its conversion to texels of one
//! format for [`crate::shade::texture`].
//!
//! **Input → output.** An [`Image`] (decoded from PNG by [`super::png`], or built from pixels
//! with [`Image::from_rgba`]) → [`TextureData`]: owned texels in one [`TexelEncoding`]
//! ([`Image::to_texture`]) → a borrowed [`crate::scene::SceneTexture`]
//! ([`TextureData::texture`]) or flash arrays ([`super::bake_texture`]).
//!
//! # Texel encodings
//!
//! | encoding | storage | layout | conversion from 8-bit `r, g, b, a` | error |
//! |---|---|---|---|---|
//! | `Rgb565` | `u16` | `r` bits 15..11, `g` 10..5, `b` 4..0 (embedded-graphics `RawU16`) | `c' = (c·m + 127) / 255`, `m = 31, 63, 31` | ≤ 0.5 LSB of the target channel |
//! | `Rgb888` | 3 × `u8` | `r, g, b` | copy | exact |
//! | `Gray8` | `u8` | luma | `(77·r + 150·g + 29·b + 128) >> 8` (BT.601 in 1/256) | < 1 LSB from exact BT.601 (0.299, 0.587, 0.114): weights in 1/256 ≤ 0.46 LSB, rounding ≤ 0.5 |
//! | `Rgba8888` | 4 × `u8` | `r, g, b, a` | copy | exact |
//! | `Argb4444` | `u16` | `a` bits 15..12, `r` 11..8, `g` 7..4, `b` 3..0 | `c' = (c·15 + 127) / 255` (= `round(c / 17)`) | ≤ 0.5 LSB of the target channel |
//! | `Palette8` | `u8` index + palette of `[r, g, b, a]` | palette in order of first appearance, row-major | exact colours | exact; more than 256 colours is an error (no quantisation) |
//!
//! `Rgb565`, `Rgb888` and `Gray8` drop alpha (no premultiplication). The `Rgb565` rounding and
//! the `Gray8` luma are the ones of embedded-graphics-core 0.4 (`Rgb565::from(Rgb888)`,
//! `Gray8::from(Rgb888)`), so a baked texel equals the colour the renderer would produce from
//! the same `Rgb888`. No rounding tie exists: `c·m·2 = 255·(2k+1)` has no solution because the
//! left side is even. These layouts are the ones [`crate::shade::texture`] reads (its formats
//! table): [`TexelEncoding`] names, at run time, one of the texel formats that
//! [`crate::shade::texture::TexelFormat`] implements at compile time.
//!
//! Integer widths: `c·m + 127 <= 255·63 + 127 = 16192` and `77·255 + 150·255 + 29·255 + 128 =
//! 65408` are computed in `u32`, far from overflow; the results are at most `m` and `255`.

use std::fmt;
use std::path::{Path, PathBuf};
use std::vec::Vec;

/// Largest texture width and height accepted, in texels.
pub const MAX_TEXTURE_SIZE: u32 = 4096;

/// Most colours a [`TexelEncoding::Palette8`] texture can hold.
pub const MAX_PALETTE_COLORS: usize = 256;

/// Why [`Image::from_rgba`] refused its pixels. Both variants name the image (`path`: the
/// label given).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImageError {
    /// Width or height outside `1..=`[`MAX_TEXTURE_SIZE`].
    Size {
        /// The label.
        path: PathBuf,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// The pixel buffer does not hold `width × height` pixels.
    PixelCount {
        /// The label.
        path: PathBuf,
        /// `width × height`.
        expected: usize,
        /// Pixels given.
        actual: usize,
    },
}

impl fmt::Display for ImageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImageError::Size {
                path,
                width,
                height,
            } => write!(
                f,
                "{}: image is {width}x{height}, width and height must be 1..={MAX_TEXTURE_SIZE}",
                path.display()
            ),
            ImageError::PixelCount {
                path,
                expected,
                actual,
            } => write!(
                f,
                "{}: {actual} pixels given, width x height is {expected}",
                path.display()
            ),
        }
    }
}

impl std::error::Error for ImageError {}

/// Why [`Image::to_texture`] failed: the image has more distinct colours than a
/// [`TexelEncoding::Palette8`] palette holds (the only conversion that can fail).
///
/// ```
/// use fixel::host::assets::{Image, TexelEncoding};
/// let pixels = (0..=256u32).map(|i| [i as u8, (i >> 8) as u8, 0, 255]).collect();
/// let image = Image::from_rgba(257, 1, pixels, "ramp").unwrap();
/// let err = image.to_texture(TexelEncoding::Palette8).unwrap_err();
/// assert_eq!(err.found, 257);
/// assert_eq!(err.to_string(), "ramp: at least 257 distinct colours, a palette holds 256");
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TooManyColors {
    /// The image's file (or label).
    pub path: PathBuf,
    /// Distinct colours seen before giving up (`MAX_PALETTE_COLORS + 1`).
    pub found: usize,
}

impl fmt::Display for TooManyColors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: at least {} distinct colours, a palette holds {MAX_PALETTE_COLORS}",
            self.path.display(),
            self.found
        )
    }
}

impl std::error::Error for TooManyColors {}

/// An owned 8-bit RGBA image, row-major, `width × height` pixels of `[r, g, b, a]`.
///
/// Invariant (checked by every constructor): `1 <= width, height <= MAX_TEXTURE_SIZE` and
/// `pixels.len() == width × height`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub(super) origin: PathBuf,
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) pixels: Vec<[u8; 4]>,
}

/// True when `width` and `height` are both in `1..=MAX_TEXTURE_SIZE`.
pub(super) fn size_ok(width: u32, height: u32) -> bool {
    let ok = |s: u32| (1..=MAX_TEXTURE_SIZE).contains(&s);
    ok(width) && ok(height)
}

impl Image {
    /// An image from RGBA pixels (row-major); `origin` names it in errors.
    ///
    /// ```
    /// use fixel::host::assets::{Image, ImageError};
    /// let image = Image::from_rgba(1, 2, vec![[1, 2, 3, 4], [5, 6, 7, 8]], "mem").unwrap();
    /// assert_eq!(image.pixel(0, 1), Some([5, 6, 7, 8]));
    /// let err = Image::from_rgba(0, 2, vec![], "mem").unwrap_err();
    /// assert!(matches!(err, ImageError::Size { width: 0, height: 2, .. }));
    /// assert_eq!(err.to_string(), "mem: image is 0x2, width and height must be 1..=4096");
    /// ```
    pub fn from_rgba(
        width: u32,
        height: u32,
        pixels: Vec<[u8; 4]>,
        origin: impl AsRef<Path>,
    ) -> Result<Image, ImageError> {
        let path = origin.as_ref();
        if !size_ok(width, height) {
            return Err(ImageError::Size {
                path: path.to_path_buf(),
                width,
                height,
            });
        }
        let expected = width as usize * height as usize;
        if pixels.len() != expected {
            return Err(ImageError::PixelCount {
                path: path.to_path_buf(),
                expected,
                actual: pixels.len(),
            });
        }
        Ok(Image {
            origin: path.to_path_buf(),
            width,
            height,
            pixels,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row-major `[r, g, b, a]`.
    pub fn pixels(&self) -> &[[u8; 4]] {
        &self.pixels
    }

    /// The pixel at `(x, y)`, `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x < self.width && y < self.height {
            self.pixels
                .get(y as usize * self.width as usize + x as usize)
                .copied()
        } else {
            None
        }
    }

    /// The file (or label) the image came from.
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// Converts to texels of `format` (see the module docs for layouts and rounding).
    ///
    /// ```
    /// use fixel::host::assets::{Image, TexelEncoding, Texels};
    /// let image = Image::from_rgba(2, 1, vec![[9, 9, 9, 255], [200, 0, 0, 128]], "mem").unwrap();
    /// let gray = image.to_texture(TexelEncoding::Gray8).unwrap();
    /// assert_eq!(gray.texels(), &Texels::Gray8(vec![9, 60]));
    /// let argb = image.to_texture(TexelEncoding::Argb4444).unwrap();
    /// assert_eq!(argb.texels(), &Texels::Argb4444(vec![0xF111, 0x8C00]));
    /// ```
    pub fn to_texture(&self, format: TexelEncoding) -> Result<TextureData, TooManyColors> {
        let px = &self.pixels;
        let texels = match format {
            TexelEncoding::Rgb565 => Texels::Rgb565(px.iter().map(|p| rgb565(*p)).collect()),
            TexelEncoding::Rgb888 => {
                Texels::Rgb888(px.iter().flat_map(|[r, g, b, _]| [*r, *g, *b]).collect())
            }
            TexelEncoding::Gray8 => Texels::Gray8(px.iter().map(|p| luma(*p)).collect()),
            TexelEncoding::Rgba8888 => Texels::Rgba8888(px.iter().flatten().copied().collect()),
            TexelEncoding::Argb4444 => Texels::Argb4444(px.iter().map(|p| argb4444(*p)).collect()),
            TexelEncoding::Palette8 => {
                let mut palette: Vec<[u8; 4]> = Vec::new();
                let mut lookup = std::collections::HashMap::new();
                let mut indices = Vec::with_capacity(px.len());
                for p in px {
                    let next = palette.len();
                    let index = *lookup.entry(*p).or_insert(next);
                    if index == next {
                        if next == MAX_PALETTE_COLORS {
                            return Err(TooManyColors {
                                path: self.origin.clone(),
                                found: next + 1,
                            });
                        }
                        palette.push(*p);
                    }
                    // `index < palette.len() <= 256`, so the cast is exact.
                    indices.push(index as u8);
                }
                Texels::Palette8 { indices, palette }
            }
        };
        Ok(TextureData {
            width: self.width,
            height: self.height,
            texels,
        })
    }
}

/// Rounds an 8-bit channel to `max` (`(c·max + 127) / 255`, embedded-graphics' rounding).
fn scale_channel(c: u8, max: u32) -> u16 {
    ((c as u32 * max + 127) / 255) as u16
}

/// 8-bit RGB to embedded-graphics' `Rgb565` raw value (alpha dropped).
fn rgb565([r, g, b, _]: [u8; 4]) -> u16 {
    (scale_channel(r, 31) << 11) | (scale_channel(g, 63) << 5) | scale_channel(b, 31)
}

/// 8-bit RGBA to `Argb4444` (alpha in the top nibble).
fn argb4444([r, g, b, a]: [u8; 4]) -> u16 {
    (scale_channel(a, 15) << 12)
        | (scale_channel(r, 15) << 8)
        | (scale_channel(g, 15) << 4)
        | scale_channel(b, 15)
}

/// BT.601 luma in 1/256 steps, as embedded-graphics' `Gray8::from(Rgb888)`.
fn luma([r, g, b, _]: [u8; 4]) -> u8 {
    ((r as u32 * 77 + g as u32 * 150 + b as u32 * 29 + 128) >> 8) as u8
}

/// A texel encoding [`Image::to_texture`] can produce: the run-time name of one of the texel
/// formats of [`crate::shade::texture::format`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TexelEncoding {
    /// 16-bit `r:5 g:6 b:5`, embedded-graphics `RawU16` layout.
    Rgb565,
    /// 3 bytes `r, g, b`.
    Rgb888,
    /// 1 byte of BT.601 luma.
    Gray8,
    /// 4 bytes `r, g, b, a`.
    Rgba8888,
    /// 16-bit `a:4 r:4 g:4 b:4`, alpha in the top nibble.
    Argb4444,
    /// 1-byte index into a palette of up to 256 `[r, g, b, a]` colours.
    Palette8,
}

impl TexelEncoding {
    /// Every format, in declaration order.
    pub const ALL: [TexelEncoding; 6] = [
        TexelEncoding::Rgb565,
        TexelEncoding::Rgb888,
        TexelEncoding::Gray8,
        TexelEncoding::Rgba8888,
        TexelEncoding::Argb4444,
        TexelEncoding::Palette8,
    ];

    /// Bytes of texel data per texel (the palette of `Palette8` not included).
    pub fn bytes_per_texel(self) -> usize {
        match self {
            TexelEncoding::Rgb565 | TexelEncoding::Argb4444 => 2,
            TexelEncoding::Rgb888 => 3,
            TexelEncoding::Gray8 | TexelEncoding::Palette8 => 1,
            TexelEncoding::Rgba8888 => 4,
        }
    }

    /// The lowercase name (`"rgb565"`, …, `"palette8"`), as [`TexelEncoding::from_name`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            TexelEncoding::Rgb565 => "rgb565",
            TexelEncoding::Rgb888 => "rgb888",
            TexelEncoding::Gray8 => "gray8",
            TexelEncoding::Rgba8888 => "rgba8888",
            TexelEncoding::Argb4444 => "argb4444",
            TexelEncoding::Palette8 => "palette8",
        }
    }

    /// The format of a lowercase name, `None` for any other string.
    pub fn from_name(name: &str) -> Option<TexelEncoding> {
        TexelEncoding::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// Owned texel data in one format.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Texels {
    /// `Rgb565` raw values, one per texel.
    Rgb565(Vec<u16>),
    /// `r, g, b` bytes, three per texel.
    Rgb888(Vec<u8>),
    /// Luma bytes, one per texel.
    Gray8(Vec<u8>),
    /// `r, g, b, a` bytes, four per texel.
    Rgba8888(Vec<u8>),
    /// `Argb4444` values, one per texel.
    Argb4444(Vec<u16>),
    /// Palette indices, one per texel, and the palette.
    Palette8 {
        /// Index into `palette` per texel.
        indices: Vec<u8>,
        /// Up to 256 `[r, g, b, a]` colours in order of first appearance.
        palette: Vec<[u8; 4]>,
    },
}

/// An owned texture: `width × height` texels, row-major, first row at the top (`v = 0`).
///
/// Built by [`Image::to_texture`], which keeps the invariant that the texel storage holds
/// exactly `width × height` texels (and every palette index names a palette entry).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextureData {
    width: u32,
    height: u32,
    texels: Texels,
}

impl TextureData {
    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel format.
    pub fn format(&self) -> TexelEncoding {
        match self.texels {
            Texels::Rgb565(_) => TexelEncoding::Rgb565,
            Texels::Rgb888(_) => TexelEncoding::Rgb888,
            Texels::Gray8(_) => TexelEncoding::Gray8,
            Texels::Rgba8888(_) => TexelEncoding::Rgba8888,
            Texels::Argb4444(_) => TexelEncoding::Argb4444,
            Texels::Palette8 { .. } => TexelEncoding::Palette8,
        }
    }

    /// The texel data.
    pub fn texels(&self) -> &Texels {
        &self.texels
    }

    /// Bytes of flash the baked arrays take (texels, plus 4 per palette entry).
    pub fn flash_bytes(&self) -> usize {
        let texels = self.width as usize * self.height as usize * self.format().bytes_per_texel();
        match &self.texels {
            Texels::Palette8 { palette, .. } => texels + 4 * palette.len(),
            _ => texels,
        }
    }

    /// The texture over these texels, as a scene material takes it: each format through
    /// its checked constructor in [`crate::shade::texture`] (the layouts above are the ones it reads).
    ///
    /// ```
    /// use fixel::host::assets::{Image, TexelEncoding};
    /// let img = Image::from_rgba(2, 1, vec![[255, 0, 0, 255], [0, 0, 255, 128]], "mem").unwrap();
    /// let data = img.to_texture(TexelEncoding::Rgba8888).unwrap();
    /// let tex = data.texture().unwrap();
    /// assert_eq!(tex.size(), (2, 1));
    /// ```
    pub fn texture(
        &self,
    ) -> Result<crate::scene::SceneTexture<'_>, crate::shade::texture::TextureError> {
        use crate::scene::SceneTexture as S;
        use crate::shade::texture::Texture as T;
        let (w, h) = (self.width, self.height);
        Ok(match &self.texels {
            Texels::Rgb565(t) => S::Rgb565(T::rgb565(w, h, t)?),
            Texels::Rgb888(t) => S::Rgb888(T::rgb888(w, h, t)?),
            Texels::Gray8(t) => S::Gray8(T::gray8(w, h, t)?),
            Texels::Rgba8888(t) => S::Rgba8888(T::rgba8888(w, h, t)?),
            Texels::Argb4444(t) => S::Argb4444(T::argb4444(w, h, t)?),
            Texels::Palette8 { indices, palette } => {
                S::Palette8(T::palette8(w, h, indices, palette)?)
            }
        })
    }
}
