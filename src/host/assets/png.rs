//! PNG decoding into an [`Image`] of 8-bit RGBA pixels.
//!
//! **Input → output.** A PNG file ([`Image::load_png`]) or PNG bytes ([`Image::decode_png`])
//! → an [`Image`]; every failure is a [`PngError`] naming the file (or the label given for
//! in-memory bytes).
//!
//! Decoding uses the `png` crate with `EXPAND | STRIP_16`
//! ([`png::Transformations::normalize_to_color8`]), so every colour type and bit depth arrives
//! as 8-bit gray, gray + alpha, RGB or RGBA:
//! - palette images are expanded to RGB, and to RGBA when they carry a `tRNS` chunk;
//! - gray below 8 bits is scaled to 8 bits by the crate (2-bit `1` becomes `0x55`);
//! - a `tRNS` colour key becomes an alpha channel;
//! - 16-bit samples keep their high byte (truncation: the 8-bit value is `floor(v / 256)`,
//!   error below one 8-bit step);
//! - gray becomes `r = g = b`; no alpha means `a = 255`.
//!
//! Of an animated PNG only the default image is read. Width and height must be in
//! `1..=`[`MAX_TEXTURE_SIZE`]; they are checked from the header, before any pixel buffer is
//! allocated.

use super::image::{Image, MAX_TEXTURE_SIZE};
use std::fmt;
use std::path::{Path, PathBuf};
use std::vec;

/// Why a PNG could not be read or decoded. Every variant names the file (`path`: the file, or
/// the label given for in-memory bytes).
#[derive(Debug)]
pub enum PngError {
    /// The file could not be read (missing, unreadable); the cause is the [`source`](std::error::Error::source).
    Io {
        /// The file.
        path: PathBuf,
        /// What the file system said.
        error: std::io::Error,
    },
    /// The decoder rejected the data (not a PNG, truncated, bad checksum, bad header); the
    /// cause is the [`source`](std::error::Error::source).
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        error: png::DecodingError,
    },
    /// The PNG decoded to a layout this loader does not handle (not 8-bit after
    /// normalisation; not expected from the `png` crate, checked anyway).
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Colour type after normalisation.
        color_type: png::ColorType,
        /// Bit depth after normalisation.
        bit_depth: png::BitDepth,
    },
    /// Width or height outside `1..=`[`MAX_TEXTURE_SIZE`].
    Size {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
}

impl fmt::Display for PngError {
    /// This error alone: a wrapped cause (file system, decoder) is its
    /// [`source`](std::error::Error::source), which a message shows after a `": "`.
    ///
    /// ```
    /// use fixel::host::assets::{Image, PngError};
    /// let err = Image::decode_png(b"GIF89a", "logo.gif").unwrap_err();
    /// assert!(matches!(err, PngError::Decode { .. }));
    /// assert_eq!(err.to_string(), "logo.gif: not a valid PNG");
    /// assert!(std::error::Error::source(&err).is_some());
    /// ```
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PngError::Io { path, .. } => write!(f, "{}: cannot read", path.display()),
            PngError::Decode { path, .. } => write!(f, "{}: not a valid PNG", path.display()),
            PngError::Unsupported {
                path,
                color_type,
                bit_depth,
            } => write!(
                f,
                "{}: unsupported PNG layout {color_type:?} at {bit_depth:?} bits",
                path.display()
            ),
            PngError::Size {
                path,
                width,
                height,
            } => write!(
                f,
                "{}: image is {width}x{height}, width and height must be 1..={MAX_TEXTURE_SIZE}",
                path.display()
            ),
        }
    }
}

impl std::error::Error for PngError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PngError::Io { error, .. } => Some(error),
            PngError::Decode { error, .. } => Some(error),
            PngError::Unsupported { .. } | PngError::Size { .. } => None,
        }
    }
}

fn check_size(path: &Path, width: u32, height: u32) -> Result<(), PngError> {
    if super::image::size_ok(width, height) {
        Ok(())
    } else {
        Err(PngError::Size {
            path: path.to_path_buf(),
            width,
            height,
        })
    }
}

impl Image {
    /// Reads and decodes a PNG file.
    ///
    /// ```
    /// use fixel::host::assets::Image;
    /// let image = Image::load_png("tests/data/checker.png").unwrap();
    /// assert_eq!((image.width(), image.height()), (4, 4));
    /// assert_eq!(image.pixel(0, 1), Some([255, 128, 0, 255]));
    /// let missing = Image::load_png("tests/data/missing.png").unwrap_err();
    /// assert!(missing.to_string().starts_with("tests/data/missing.png: cannot read"));
    /// ```
    pub fn load_png(path: impl AsRef<Path>) -> Result<Image, PngError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|error| PngError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Image::decode_png(&bytes, path)
    }

    /// Decodes PNG bytes; `origin` names them in errors.
    pub fn decode_png(bytes: &[u8], origin: impl AsRef<Path>) -> Result<Image, PngError> {
        let path = origin.as_ref();
        let decode = |error| PngError::Decode {
            path: path.to_path_buf(),
            error,
        };
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let header = decoder.read_header_info().map_err(decode)?;
        check_size(path, header.width, header.height)?;
        let mut reader = decoder.read_info().map_err(decode)?;
        let (color_type, bit_depth) = reader.output_color_type();
        let unsupported = PngError::Unsupported {
            path: path.to_path_buf(),
            color_type,
            bit_depth,
        };
        let channels = match (color_type, bit_depth) {
            (png::ColorType::Grayscale, png::BitDepth::Eight) => 1,
            (png::ColorType::GrayscaleAlpha, png::BitDepth::Eight) => 2,
            (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
            (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
            _ => return Err(unsupported),
        };
        let Some(size) = reader.output_buffer_size() else {
            return Err(unsupported);
        };
        let mut buf = vec![0u8; size];
        let info = reader.next_frame(&mut buf).map_err(decode)?;
        let (width, height) = (info.width, info.height);
        check_size(path, width, height)?;
        let count = width as usize * height as usize;
        let data = buf.get(..count * channels).ok_or(unsupported)?;
        let pixels = data
            .chunks_exact(channels)
            .map(|p| match *p {
                [l] => [l, l, l, 255],
                [l, a] => [l, l, l, a],
                [r, g, b] => [r, g, b, 255],
                [r, g, b, a] => [r, g, b, a],
                _ => [0, 0, 0, 0], // chunks_exact(1..=4) yields only the shapes above
            })
            .collect();
        Ok(Image {
            origin: path.to_path_buf(),
            width,
            height,
            pixels,
        })
    }
}
