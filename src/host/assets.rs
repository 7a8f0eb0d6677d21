//! Loading PNG textures and OBJ meshes, and baking them into constant data for flash.
//!
//! Data flows one way:
//!
//! | step | function | output |
//! |---|---|---|
//! | PNG file or bytes | [`Image::load_png`], [`Image::decode_png`] | [`Image`]: 8-bit RGBA pixels |
//! | image to texels | [`Image::to_texture`] | [`TextureData`]: owned texels in one [`TexelFormat`] |
//! | OBJ file, text or reader | [`MeshData::load_obj`], [`MeshData::parse_obj`], [`MeshData::read_obj`] | [`MeshData`]: owned Q16.16 vertices and `u32` triangles |
//! | owned mesh to renderable mesh | [`MeshData::mesh`] | a borrowed [`crate::mesh::Mesh`] |
//! | either to flash | [`bake_texture`], [`bake_mesh`] | Rust source text with `static` arrays |
//!
//! Every failure is an [`AssetError`] that names the file (or the label given for in-memory
//! data) and the problem; no input makes these functions panic.
//!
//! # PNG input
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
//!
//! # Texel formats
//!
//! | format | storage | layout | conversion from 8-bit `r, g, b, a` | error |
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
//! left side is even. These layouts are the ones [`crate::shade::texture`] reads (its formats table).
//!
//! Integer widths: `c·m + 127 <= 255·63 + 127 = 16192` and `77·255 + 150·255 + 29·255 + 128 =
//! 65408` are computed in `u32`, far from overflow; the results are at most `m` and `255`.
//!
//! # OBJ input
//!
//! Parsing uses `tobj` with `triangulate` (a polygon `1 2 3 4 …` becomes the fan `(1, 2, 3)`,
//! `(1, 3, 4)`, …) and `single_index` (one index names position, normal and uv together; a
//! vertex is one distinct `v/vt/vn` triple, numbered in order of first use). Further rules:
//! - Several objects or groups (`o`, `g`) in one file are **merged** into one mesh in file
//!   order, each one's indices offset by the vertices before it.
//! - Points, polylines (`l`) and faces of one or two corners are dropped; materials
//!   (`mtllib`, `usemtl`) are ignored and no `.mtl` file is opened.
//! - Normals are kept as written (not normalised); positions and normals must be within
//!   [`POSITION_LIMIT`] (checked with [`Vec3::from_f32`]); a `v x y z w` is divided by `w`
//!   as `tobj` does.
//! - Texture coordinates flip `v`: OBJ's `vt` has `v = 0` at the bottom of the image, fixel's
//!   `v = 0` is the first (top) row, so `v_fixel = 1 - v_obj`. Each coordinate is rounded to
//!   Q16.16 once (error ≤ 2^-17 of a period) and the flip is then exact fixed-point
//!   arithmetic. `u` and the flipped `v` must be within `±2^`[`VARYING_LIMIT_BITS`].
//! - Normals and uvs are present when every vertex has them, absent when none has them, and
//!   an error ([`AssetError::MissingAttribute`]) otherwise.
//!
//! Before `tobj` sees the text, one pass over the lines checks what `tobj` reports without a
//! line number or not at all: every face index (`0`, or beyond the elements defined so far,
//! relative indices included) and every coordinate (NaN, infinite, out of range). These errors
//! name the line and the element (the `n`-th `v`, `vt` or `vn` of the file, counting from 1,
//! as OBJ indices do). Errors that `tobj` raises on a line carry that line too.
//!
//! # Baking for flash
//!
//! [`bake_texture`] and [`bake_mesh`] return the text of a Rust module of `pub static` arrays
//! (each with a doc comment) that compiles in a `no_std` crate depending on `fixel`; mesh
//! files start with `use fixel::math::{…};` for the types they name, so include each file as
//! its own module (`mod floor { include!("floor.rs"); }` or a `mod` file). Names are
//! `SCREAMING_SNAKE_CASE` prefixes: texture `FLOOR` gives `FLOOR_WIDTH`, `FLOOR_HEIGHT`,
//! `FLOOR_TEXELS` (and `FLOOR_PALETTE`); mesh `TORUS` gives `TORUS_POSITIONS`,
//! `TORUS_NORMALS`, `TORUS_UVS` (when present) and `TORUS_INDICES`, as `[[u16; 3]; M]` when
//! the vertex count is at most 65,536 and `[[u32; 3]; M]` otherwise.
//!
//! Flash cost ([`TextureData::flash_bytes`], [`MeshData::flash_bytes`]): texels at 2, 3, 1, 4,
//! 2 bytes (`Rgb565`, `Rgb888`, `Gray8`, `Rgba8888`, `Argb4444`), `Palette8` 1 byte per texel
//! plus 4 per palette entry; a [`Vec3`] is 12 bytes, a uv 8, a triangle 6 (`u16`) or 12
//! (`u32`). The two `u32` size constants of a texture are `const`s and cost nothing unless used.
//!
//! No binary blob for `include_bytes!` is offered: a `&[u8]` would have to be reinterpreted as
//! `&[u16]` or `&[Vec3]`, which needs `unsafe` (forbidden here) or a copy into RAM, which the
//! firmware cannot spare; `static` arrays of the final types are read in place.
//!
//! ```
//! use fixel::host::assets::{bake_texture, Image, TexelFormat, Texels};
//! let image = Image::from_rgba(2, 1, vec![[255, 128, 0, 255], [0, 0, 255, 255]], "two.png").unwrap();
//! let texture = image.to_texture(TexelFormat::Rgb565).unwrap();
//! assert_eq!(texture.texels(), &Texels::Rgb565(vec![0xFC00, 0x001F]));
//! assert_eq!(texture.flash_bytes(), 4);
//! let source = bake_texture("TWO", &texture).unwrap();
//! assert!(source.contains("pub static TWO_TEXELS: [u16; 2] = [\n    0xFC00, 0x001F,\n];\n"));
//! ```

use crate::math::VARYING_LIMIT_BITS;
use crate::math::{to_scalar, FloatError, Scalar, Vec3, POSITION_LIMIT};
use crate::mesh::{Indices, Mesh, MeshError};
use std::borrow::ToOwned;
use std::fmt::{self, Write as _};
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

// The flash per vertex attribute and per triangle quoted in the module docs.
const _: () = {
    use core::mem::size_of;
    assert!(size_of::<Vec3>() == 12 && size_of::<[Scalar; 2]>() == 8);
    assert!(size_of::<[u16; 3]>() == 6 && size_of::<[u32; 3]>() == 12);
};

/// Largest texture width and height accepted, in texels.
pub const MAX_TEXTURE_SIZE: u32 = 4096;

/// Most colours a [`TexelFormat::Palette8`] texture can hold.
pub const MAX_PALETTE_COLORS: usize = 256;

/// Which kind of OBJ element an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjAttribute {
    /// A vertex position (`v`).
    Position,
    /// A texture coordinate (`vt`).
    TexCoord,
    /// A vertex normal (`vn`).
    Normal,
}

impl fmt::Display for ObjAttribute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ObjAttribute::Position => "position (`v`)",
            ObjAttribute::TexCoord => "texture coordinate (`vt`)",
            ObjAttribute::Normal => "normal (`vn`)",
        })
    }
}

/// Why an asset could not be loaded, converted or baked. Every variant that concerns a file
/// names it (`path`: the file, or the label given for in-memory data).
#[derive(Debug)]
pub enum AssetError {
    /// The file could not be read (missing, unreadable).
    Io {
        /// The file.
        path: PathBuf,
        /// What the file system said.
        error: std::io::Error,
    },
    /// The PNG decoder rejected the data (not a PNG, truncated, bad checksum, bad header).
    PngDecode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        error: png::DecodingError,
    },
    /// The PNG decoded to a layout this loader does not handle (not 8-bit after
    /// normalisation; not expected from the `png` crate, checked anyway).
    PngUnsupported {
        /// The file.
        path: PathBuf,
        /// Colour type after normalisation.
        color_type: png::ColorType,
        /// Bit depth after normalisation.
        bit_depth: png::BitDepth,
    },
    /// Width or height outside `1..=`[`MAX_TEXTURE_SIZE`].
    ImageSize {
        /// The file.
        path: PathBuf,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A pixel buffer handed to [`Image::from_rgba`] does not hold `width × height` pixels.
    PixelCount {
        /// The label.
        path: PathBuf,
        /// `width × height`.
        expected: usize,
        /// Pixels given.
        actual: usize,
    },
    /// The OBJ text is not valid (`tobj`'s message, or not UTF-8).
    ObjParse {
        /// The file.
        path: PathBuf,
        /// The line (from 1), when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The OBJ has no triangle.
    EmptyMesh {
        /// The file.
        path: PathBuf,
    },
    /// A face names an element that does not exist (index `0`, or beyond the elements of
    /// that kind defined before the face, also for negative relative indices).
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// The face's line (from 1).
        line: usize,
        /// Which kind of element the index names.
        attribute: ObjAttribute,
        /// The index as written.
        index: i64,
        /// How many elements of that kind exist at that line.
        count: usize,
    },
    /// A coordinate is NaN, infinite or beyond the admitted range.
    BadCoordinate {
        /// The file.
        path: PathBuf,
        /// The element's line (from 1), when known.
        line: Option<usize>,
        /// Which kind of element.
        attribute: ObjAttribute,
        /// With a line: the element's OBJ number (the `n`-th `v`, `vt` or `vn`, from 1).
        /// Without: the mesh vertex (from 0).
        element: usize,
        /// What is wrong with the number.
        error: FloatError,
    },
    /// Some vertices have normals (or uvs) and others do not.
    MissingAttribute {
        /// The file.
        path: PathBuf,
        /// Normals or texture coordinates.
        attribute: ObjAttribute,
        /// Vertices that have it.
        present: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// The loaded data was rejected by [`Mesh`] (not expected after the checks above,
    /// reported rather than panicking).
    Mesh {
        /// The file.
        path: PathBuf,
        /// What [`Mesh`] said.
        error: MeshError,
    },
    /// The image has more distinct colours than a [`TexelFormat::Palette8`] palette holds.
    TooManyColors {
        /// The file.
        path: PathBuf,
        /// Distinct colours seen before giving up (`MAX_PALETTE_COLORS + 1`).
        found: usize,
    },
    /// A bake name is not a `SCREAMING_SNAKE_CASE` Rust identifier (`[A-Z_][A-Z0-9_]*`).
    InvalidName {
        /// The name given.
        name: String,
    },
}

impl fmt::Display for AssetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AssetError::Io { path, error } => write!(f, "{}: cannot read: {error}", path.display()),
            AssetError::PngDecode { path, error } => {
                write!(f, "{}: not a valid PNG: {error}", path.display())
            }
            AssetError::PngUnsupported {
                path,
                color_type,
                bit_depth,
            } => write!(
                f,
                "{}: unsupported PNG layout {color_type:?} at {bit_depth:?} bits",
                path.display()
            ),
            AssetError::ImageSize {
                path,
                width,
                height,
            } => write!(
                f,
                "{}: image is {width}x{height}, width and height must be 1..={MAX_TEXTURE_SIZE}",
                path.display()
            ),
            AssetError::PixelCount {
                path,
                expected,
                actual,
            } => write!(
                f,
                "{}: {actual} pixels given, width x height is {expected}",
                path.display()
            ),
            AssetError::ObjParse {
                path,
                line: Some(line),
                message,
            } => write!(f, "{}: line {line}: {message}", path.display()),
            AssetError::ObjParse {
                path,
                line: None,
                message,
            } => write!(f, "{}: {message}", path.display()),
            AssetError::EmptyMesh { path } => {
                write!(f, "{}: the mesh has no triangle", path.display())
            }
            AssetError::IndexOutOfRange {
                path,
                line,
                attribute,
                index,
                count,
            } => write!(
                f,
                "{}: line {line}: face index {index} names a {attribute} that does not exist \
                 ({count} defined so far)",
                path.display()
            ),
            AssetError::BadCoordinate {
                path,
                line,
                attribute,
                element,
                error,
            } => {
                let what = match error {
                    FloatError::NotANumber => "is NaN".to_owned(),
                    FloatError::Infinite => "is infinite".to_owned(),
                    FloatError::OutOfRange => format!("is beyond ±{POSITION_LIMIT}"),
                };
                match line {
                    Some(line) => write!(
                        f,
                        "{}: line {line}: a coordinate of {attribute} {element} {what}",
                        path.display()
                    ),
                    None => write!(
                        f,
                        "{}: a coordinate of the {attribute} of mesh vertex {element} {what}",
                        path.display()
                    ),
                }
            }
            AssetError::MissingAttribute {
                path,
                attribute,
                present,
                vertices,
            } => write!(
                f,
                "{}: {present} of {vertices} vertices have a {attribute}; all or none must",
                path.display()
            ),
            AssetError::Mesh { path, error } => {
                write!(f, "{}: rejected by fixel::mesh: {error:?}", path.display())
            }
            AssetError::TooManyColors { path, found } => write!(
                f,
                "{}: at least {found} distinct colours, a palette holds {MAX_PALETTE_COLORS}",
                path.display()
            ),
            AssetError::InvalidName { name } => write!(
                f,
                "bake name {name:?} is not a SCREAMING_SNAKE_CASE identifier ([A-Z_][A-Z0-9_]*)"
            ),
        }
    }
}

impl std::error::Error for AssetError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            AssetError::Io { error, .. } => Some(error),
            AssetError::PngDecode { error, .. } => Some(error),
            _ => None,
        }
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>, AssetError> {
    std::fs::read(path).map_err(|error| AssetError::Io {
        path: path.to_path_buf(),
        error,
    })
}

// ---------------------------------------------------------------------------------------------
// Images and texels
// ---------------------------------------------------------------------------------------------

/// An owned 8-bit RGBA image, row-major, `width × height` pixels of `[r, g, b, a]`.
///
/// Invariant (checked by every constructor): `1 <= width, height <= MAX_TEXTURE_SIZE` and
/// `pixels.len() == width × height`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    origin: PathBuf,
    width: u32,
    height: u32,
    pixels: Vec<[u8; 4]>,
}

fn check_size(path: &Path, width: u32, height: u32) -> Result<(), AssetError> {
    let ok = |s: u32| (1..=MAX_TEXTURE_SIZE).contains(&s);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(AssetError::ImageSize {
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
    pub fn load_png(path: impl AsRef<Path>) -> Result<Image, AssetError> {
        let path = path.as_ref();
        Image::decode_png(&read_file(path)?, path)
    }

    /// Decodes PNG bytes; `origin` names them in errors.
    pub fn decode_png(bytes: &[u8], origin: impl AsRef<Path>) -> Result<Image, AssetError> {
        let path = origin.as_ref();
        let decode = |error| AssetError::PngDecode {
            path: path.to_path_buf(),
            error,
        };
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let header = decoder.read_header_info().map_err(decode)?;
        check_size(path, header.width, header.height)?;
        let mut reader = decoder.read_info().map_err(decode)?;
        let (color_type, bit_depth) = reader.output_color_type();
        let unsupported = AssetError::PngUnsupported {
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

    /// An image from RGBA pixels (row-major); `origin` names it in errors.
    ///
    /// ```
    /// use fixel::host::assets::{AssetError, Image};
    /// let image = Image::from_rgba(1, 2, vec![[1, 2, 3, 4], [5, 6, 7, 8]], "mem").unwrap();
    /// assert_eq!(image.pixel(0, 1), Some([5, 6, 7, 8]));
    /// assert!(matches!(Image::from_rgba(0, 2, vec![], "mem"), Err(AssetError::ImageSize { .. })));
    /// ```
    pub fn from_rgba(
        width: u32,
        height: u32,
        pixels: Vec<[u8; 4]>,
        origin: impl AsRef<Path>,
    ) -> Result<Image, AssetError> {
        let path = origin.as_ref();
        check_size(path, width, height)?;
        let expected = width as usize * height as usize;
        if pixels.len() != expected {
            return Err(AssetError::PixelCount {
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
    /// use fixel::host::assets::{AssetError, Image, TexelFormat, Texels};
    /// let image = Image::from_rgba(2, 1, vec![[9, 9, 9, 255], [200, 0, 0, 128]], "mem").unwrap();
    /// let gray = image.to_texture(TexelFormat::Gray8).unwrap();
    /// assert_eq!(gray.texels(), &Texels::Gray8(vec![9, 60]));
    /// let argb = image.to_texture(TexelFormat::Argb4444).unwrap();
    /// assert_eq!(argb.texels(), &Texels::Argb4444(vec![0xF111, 0x8C00]));
    /// ```
    pub fn to_texture(&self, format: TexelFormat) -> Result<TextureData, AssetError> {
        let px = &self.pixels;
        let texels = match format {
            TexelFormat::Rgb565 => Texels::Rgb565(px.iter().map(|p| rgb565(*p)).collect()),
            TexelFormat::Rgb888 => {
                Texels::Rgb888(px.iter().flat_map(|[r, g, b, _]| [*r, *g, *b]).collect())
            }
            TexelFormat::Gray8 => Texels::Gray8(px.iter().map(|p| luma(*p)).collect()),
            TexelFormat::Rgba8888 => Texels::Rgba8888(px.iter().flatten().copied().collect()),
            TexelFormat::Argb4444 => Texels::Argb4444(px.iter().map(|p| argb4444(*p)).collect()),
            TexelFormat::Palette8 => {
                let mut palette: Vec<[u8; 4]> = Vec::new();
                let mut lookup = std::collections::HashMap::new();
                let mut indices = Vec::with_capacity(px.len());
                for p in px {
                    let next = palette.len();
                    let index = *lookup.entry(*p).or_insert(next);
                    if index == next {
                        if next == MAX_PALETTE_COLORS {
                            return Err(AssetError::TooManyColors {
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

/// A texel format [`Image::to_texture`] can produce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TexelFormat {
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

impl TexelFormat {
    /// Every format, in declaration order.
    pub const ALL: [TexelFormat; 6] = [
        TexelFormat::Rgb565,
        TexelFormat::Rgb888,
        TexelFormat::Gray8,
        TexelFormat::Rgba8888,
        TexelFormat::Argb4444,
        TexelFormat::Palette8,
    ];

    /// Bytes of texel data per texel (the palette of `Palette8` not included).
    pub fn bytes_per_texel(self) -> usize {
        match self {
            TexelFormat::Rgb565 | TexelFormat::Argb4444 => 2,
            TexelFormat::Rgb888 => 3,
            TexelFormat::Gray8 | TexelFormat::Palette8 => 1,
            TexelFormat::Rgba8888 => 4,
        }
    }

    /// The lowercase name (`"rgb565"`, …, `"palette8"`), as [`TexelFormat::from_name`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            TexelFormat::Rgb565 => "rgb565",
            TexelFormat::Rgb888 => "rgb888",
            TexelFormat::Gray8 => "gray8",
            TexelFormat::Rgba8888 => "rgba8888",
            TexelFormat::Argb4444 => "argb4444",
            TexelFormat::Palette8 => "palette8",
        }
    }

    /// The format of a lowercase name, `None` for any other string.
    pub fn from_name(name: &str) -> Option<TexelFormat> {
        TexelFormat::ALL.into_iter().find(|f| f.name() == name)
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
    pub fn format(&self) -> TexelFormat {
        match self.texels {
            Texels::Rgb565(_) => TexelFormat::Rgb565,
            Texels::Rgb888(_) => TexelFormat::Rgb888,
            Texels::Gray8(_) => TexelFormat::Gray8,
            Texels::Rgba8888(_) => TexelFormat::Rgba8888,
            Texels::Argb4444(_) => TexelFormat::Argb4444,
            Texels::Palette8 { .. } => TexelFormat::Palette8,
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
    /// use fixel::host::assets::{Image, TexelFormat};
    /// let img = Image::from_rgba(2, 1, vec![[255, 0, 0, 255], [0, 0, 255, 128]], "mem").unwrap();
    /// let data = img.to_texture(TexelFormat::Rgba8888).unwrap();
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

// ---------------------------------------------------------------------------------------------
// Meshes
// ---------------------------------------------------------------------------------------------

/// An owned, validated triangle mesh loaded from OBJ (see the module docs for the rules).
///
/// Invariants (checked at load): at least one triangle; every index `< positions.len()`;
/// positions and normals within [`POSITION_LIMIT`]; uvs within `±2^`[`VARYING_LIMIT_BITS`];
/// normals and uvs, when present, one per position. So [`MeshData::mesh`] does not fail.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshData {
    origin: PathBuf,
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<[Scalar; 2]>>,
    indices: Vec<[u32; 3]>,
}

impl MeshData {
    /// Reads and parses an OBJ file.
    ///
    /// ```
    /// use fixel::host::assets::MeshData;
    /// let quad = MeshData::load_obj("tests/data/quad.obj").unwrap();
    /// assert_eq!(quad.indices(), &[[0, 1, 2], [0, 2, 3]]);
    /// assert_eq!(quad.mesh().unwrap().triangle_count(), 2);
    /// ```
    pub fn load_obj(path: impl AsRef<Path>) -> Result<MeshData, AssetError> {
        let path = path.as_ref();
        MeshData::parse_obj_bytes(&read_file(path)?, path)
    }

    /// Parses OBJ text; `origin` names it in errors.
    ///
    /// ```
    /// use fixel::host::assets::{AssetError, MeshData};
    /// let tri = MeshData::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "tri.obj").unwrap();
    /// assert_eq!(tri.positions()[1].x.to_num::<f32>(), 1.0);
    /// let bad = MeshData::parse_obj("v 0 0 0\nf 1 2 3\n", "bad.obj").unwrap_err();
    /// assert!(matches!(bad, AssetError::IndexOutOfRange { line: 2, index: 2, count: 1, .. }));
    /// ```
    pub fn parse_obj(text: &str, origin: impl AsRef<Path>) -> Result<MeshData, AssetError> {
        MeshData::parse_obj_text(text, origin.as_ref())
    }

    /// Reads OBJ text from a reader to its end; `origin` names it in errors.
    pub fn read_obj(
        mut reader: impl Read,
        origin: impl AsRef<Path>,
    ) -> Result<MeshData, AssetError> {
        let path = origin.as_ref();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|error| AssetError::Io {
                path: path.to_path_buf(),
                error,
            })?;
        MeshData::parse_obj_bytes(&bytes, path)
    }

    fn parse_obj_bytes(bytes: &[u8], path: &Path) -> Result<MeshData, AssetError> {
        match std::str::from_utf8(bytes) {
            Ok(text) => MeshData::parse_obj_text(text, path),
            Err(e) => {
                let valid = bytes.get(..e.valid_up_to()).unwrap_or_default();
                Err(AssetError::ObjParse {
                    path: path.to_path_buf(),
                    line: Some(valid.iter().filter(|b| **b == b'\n').count() + 1),
                    message: "not UTF-8 text".to_owned(),
                })
            }
        }
    }

    fn parse_obj_text(text: &str, path: &Path) -> Result<MeshData, AssetError> {
        let filtered = prescan_obj(text, path)?;
        // `..Default::default()` stays for tobj's feature-gated fields (`merging`,
        // `reordering`), which another crate in a build could switch on.
        #[allow(clippy::needless_update)]
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
            ..Default::default()
        };
        let mut reader = LineCounter {
            text: filtered.as_bytes(),
            consumed: 0,
        };
        let loaded = tobj::load_obj_buf(&mut reader, &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        });
        let models = match loaded {
            Ok((models, _materials)) => models,
            Err(e) => {
                return Err(AssetError::ObjParse {
                    path: path.to_path_buf(),
                    line: tobj_error_line(e, &reader),
                    message: e.to_string(),
                })
            }
        };
        MeshData::merge(&models, path)
    }

    /// Concatenates tobj's models into one mesh, validating every value.
    fn merge(models: &[tobj::Model], path: &Path) -> Result<MeshData, AssetError> {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        let mut indices = Vec::new();
        let bad = |attribute, element, error| AssetError::BadCoordinate {
            path: path.to_path_buf(),
            line: None,
            attribute,
            element,
            error,
        };
        let internal = |message: &str| AssetError::ObjParse {
            path: path.to_path_buf(),
            line: None,
            message: message.to_owned(),
        };
        for model in models {
            let m = &model.mesh;
            let base = positions.len();
            let count = m.positions.len() / 3;
            for p in m.positions.chunks_exact(3) {
                let vertex = positions.len();
                positions.push(
                    Vec3::from_f32(p[0], p[1], p[2])
                        .map_err(|e| bad(ObjAttribute::Position, vertex, e))?,
                );
            }
            for n in m.normals.chunks_exact(3) {
                let vertex = base + normals.len();
                normals.push(
                    Vec3::from_f32(n[0], n[1], n[2])
                        .map_err(|e| bad(ObjAttribute::Normal, vertex, e))?,
                );
            }
            for t in m.texcoords.chunks_exact(2) {
                let vertex = base + uvs.len();
                uvs.push(
                    uv_from_obj(t[0], t[1]).map_err(|e| bad(ObjAttribute::TexCoord, vertex, e))?,
                );
            }
            for t in m.indices.chunks_exact(3) {
                let mut tri = [0u32; 3];
                for (dst, &i) in tri.iter_mut().zip(t) {
                    if i as usize >= count {
                        return Err(internal("tobj produced an index beyond its vertices"));
                    }
                    *dst = u32::try_from(base + i as usize)
                        .map_err(|_| internal("more vertices than a u32 index can name"))?;
                }
                indices.push(tri);
            }
        }
        if indices.is_empty() {
            return Err(AssetError::EmptyMesh {
                path: path.to_path_buf(),
            });
        }
        let complete = |attribute, present: usize| match present {
            0 => Ok(false),
            n if n == positions.len() => Ok(true),
            present => Err(AssetError::MissingAttribute {
                path: path.to_path_buf(),
                attribute,
                present,
                vertices: positions.len(),
            }),
        };
        let has_normals = complete(ObjAttribute::Normal, normals.len())?;
        let has_uvs = complete(ObjAttribute::TexCoord, uvs.len())?;
        let data = MeshData {
            origin: path.to_path_buf(),
            positions,
            normals: has_normals.then_some(normals),
            uvs: has_uvs.then_some(uvs),
            indices,
        };
        data.mesh().map_err(|error| AssetError::Mesh {
            path: path.to_path_buf(),
            error,
        })?;
        Ok(data)
    }

    /// The borrowed, renderable mesh over this data.
    pub fn mesh(&self) -> Result<Mesh<'_>, MeshError> {
        let mut mesh = Mesh::new(&self.positions, Indices::U32(&self.indices))?;
        if let Some(normals) = &self.normals {
            mesh = mesh.with_normals(normals)?;
        }
        if let Some(uvs) = &self.uvs {
            mesh = mesh.with_uvs(uvs)?;
        }
        Ok(mesh)
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Per-vertex normals, if the OBJ has them for every vertex.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates `[u, v]` (`v = 0` is the top image row), if the OBJ has
    /// them for every vertex.
    pub fn uvs(&self) -> Option<&[[Scalar; 2]]> {
        self.uvs.as_deref()
    }

    /// Triangles.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The file (or label) the mesh came from.
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// True when the baked index buffer is `u16` (at most 65,536 vertices).
    pub fn fits_u16(&self) -> bool {
        self.positions.len() <= 1 << 16
    }

    /// Bytes of flash the baked arrays take: 12 per position and normal, 8 per uv, 6 (`u16`)
    /// or 12 (`u32`) per triangle.
    pub fn flash_bytes(&self) -> usize {
        let n = self.positions.len();
        let per_triangle = if self.fits_u16() { 6 } else { 12 };
        12 * n
            + self.normals.as_ref().map_or(0, |_| 12 * n)
            + self.uvs.as_ref().map_or(0, |_| 8 * n)
            + per_triangle * self.indices.len()
    }
}

/// OBJ `(u, v)` to fixel `[u, 1 - v]`: each rounded to Q16.16 once, the flip exact.
fn uv_from_obj(u: f32, v: f32) -> Result<[Scalar; 2], FloatError> {
    let limit = (1u32 << VARYING_LIMIT_BITS) as f32;
    let u = to_scalar(u, limit)?;
    // `|v| <= 2^14 + 1` keeps `1 - v` within `2^14 + 2 < 2^15`: no overflow; checked below.
    let v = Scalar::ONE - to_scalar(v, limit + 1.0)?;
    let bits = 1i32 << (16 + VARYING_LIMIT_BITS);
    if !(-bits..=bits).contains(&v.to_bits()) {
        return Err(FloatError::OutOfRange);
    }
    Ok([u, v])
}

/// A `BufRead` over the text that counts the bytes `tobj` has consumed, so that an error
/// can be placed on the line `tobj` was reading.
struct LineCounter<'a> {
    text: &'a [u8],
    consumed: usize,
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let rest = self.text.get(self.consumed..).unwrap_or_default();
        let n = rest.len().min(buf.len());
        buf[..n].copy_from_slice(&rest[..n]);
        self.consumed += n;
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.text.get(self.consumed..).unwrap_or_default())
    }

    fn consume(&mut self, amt: usize) {
        self.consumed = (self.consumed + amt).min(self.text.len());
    }
}

/// The line `tobj` was reading when it failed, for the errors it raises per line. Index and
/// polygon errors are raised when an object ends, not on the face's line: no line for them
/// (the pre-scan reports those with their line before `tobj` runs).
fn tobj_error_line(e: tobj::LoadError, reader: &LineCounter<'_>) -> Option<usize> {
    use tobj::LoadError as E;
    match e {
        E::FaceVertexOutOfBounds
        | E::FaceTexCoordOutOfBounds
        | E::FaceNormalOutOfBounds
        | E::FaceColorOutOfBounds
        | E::InvalidPolygon
        | E::InvalidLoadOptionConfig
        | E::GenericFailure => None,
        _ => {
            let read = reader.text.get(..reader.consumed).unwrap_or_default();
            let read = read.strip_suffix(b"\n").unwrap_or(read);
            Some(read.iter().filter(|b| **b == b'\n').count() + 1)
        }
    }
}

/// Checks every face index and every coordinate with its line, and returns the text `tobj`
/// should parse (polyline `l` lines blanked, so that line numbers stay the same).
///
/// Lines are split as `tobj` splits them (`BufRead::lines`: on `\n`, a trailing `\r`
/// removed), keywords are the first whitespace-separated word, numbers are parsed with the
/// same `FromStr` as `tobj`'s. A line this pass cannot parse is left to `tobj`, which
/// rejects it with its own message.
fn prescan_obj(text: &str, path: &Path) -> Result<String, AssetError> {
    let mut out = String::with_capacity(text.len());
    // Elements defined so far: positions, texture coordinates, normals (OBJ index order).
    let mut counts = [0usize; 3];
    const KINDS: [ObjAttribute; 3] = [
        ObjAttribute::Position,
        ObjAttribute::TexCoord,
        ObjAttribute::Normal,
    ];
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let mut words = line.split_whitespace();
        let bad = |attribute, element, error| AssetError::BadCoordinate {
            path: path.to_path_buf(),
            line: Some(line_no),
            attribute,
            element,
            error,
        };
        match words.next() {
            Some("v") => {
                counts[0] += 1;
                if let Some([x, y, z]) = parse_floats::<3>(&mut words) {
                    let (first, second) = (words.next(), words.next());
                    let w = match (first.map(str::parse::<f32>), second) {
                        (Some(Ok(w)), None) if w != 0.0 => w,
                        _ => 1.0,
                    };
                    // As tobj: a lone fourth number divides, three more are a colour.
                    Vec3::from_f32(x / w, y / w, z / w)
                        .map_err(|e| bad(ObjAttribute::Position, counts[0], e))?;
                }
            }
            Some("vt") => {
                counts[1] += 1;
                if let Some([u, v]) = parse_floats::<2>(&mut words) {
                    uv_from_obj(u, v).map_err(|e| bad(ObjAttribute::TexCoord, counts[1], e))?;
                }
            }
            Some("vn") => {
                counts[2] += 1;
                if let Some([x, y, z]) = parse_floats::<3>(&mut words) {
                    Vec3::from_f32(x, y, z).map_err(|e| bad(ObjAttribute::Normal, counts[2], e))?;
                }
            }
            Some("f") => {
                let mut corners = 0;
                for corner in words {
                    corners += 1;
                    for (k, part) in corner.split('/').enumerate().take(3) {
                        let Ok(index) = part.parse::<isize>() else {
                            continue; // empty (`v//vn`) or not a number: tobj decides
                        };
                        let count = counts[k];
                        let valid = if index > 0 {
                            index.unsigned_abs() <= count
                        } else {
                            index != 0 && index.unsigned_abs() <= count
                        };
                        if !valid {
                            return Err(AssetError::IndexOutOfRange {
                                path: path.to_path_buf(),
                                line: line_no,
                                attribute: KINDS[k],
                                index: index as i64,
                                count,
                            });
                        }
                    }
                }
                if corners == 0 {
                    return Err(AssetError::ObjParse {
                        path: path.to_path_buf(),
                        line: Some(line_no),
                        message: "face with no vertices".to_owned(),
                    });
                }
            }
            Some("l") => {
                out.push('\n');
                continue;
            }
            _ => {}
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// The next `N` words as `f32`, `None` when one is missing or not a number.
fn parse_floats<'a, const N: usize>(words: &mut impl Iterator<Item = &'a str>) -> Option<[f32; N]> {
    let mut out = [0.0f32; N];
    for v in out.iter_mut() {
        *v = words.next()?.parse().ok()?;
    }
    Some(out)
}

// ---------------------------------------------------------------------------------------------
// Baking
// ---------------------------------------------------------------------------------------------

fn check_name(name: &str) -> Result<(), AssetError> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_uppercase() || c == '_')
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        && name != "_";
    if ok {
        Ok(())
    } else {
        Err(AssetError::InvalidName {
            name: name.to_owned(),
        })
    }
}

/// A bake name from a file name: the stem, uppercased, with every other character `_`, and a
/// leading `_` before a digit (`tests/data/my-tex.png` gives `MY_TEX`).
///
/// ```
/// assert_eq!(fixel::host::assets::bake_name("tests/data/my-tex.2.png"), "MY_TEX_2");
/// assert_eq!(fixel::host::assets::bake_name("3d.obj"), "_3D");
/// ```
pub fn bake_name(path: impl AsRef<Path>) -> String {
    let stem = path
        .as_ref()
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut name: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() || name == "_" {
        name = "ASSET".to_owned();
    } else if name.starts_with(|c: char| c.is_ascii_digit()) {
        name.insert(0, '_');
    }
    name
}

/// Writes `items` as the body of an array literal, `per_line` per line, 4-space indented.
fn push_items(out: &mut String, items: impl IntoIterator<Item = String>, per_line: usize) {
    let mut column = 0;
    for item in items {
        if column == 0 {
            out.push_str("    ");
        } else {
            out.push(' ');
        }
        out.push_str(&item);
        out.push(',');
        column += 1;
        if column == per_line {
            out.push('\n');
            column = 0;
        }
    }
    if column != 0 {
        out.push('\n');
    }
}

fn push_array(
    out: &mut String,
    doc: &str,
    name: &str,
    ty: &str,
    len: usize,
    items: impl IntoIterator<Item = String>,
    per_line: usize,
) {
    let _ = writeln!(out, "/// {doc}");
    let _ = writeln!(out, "pub static {name}: [{ty}; {len}] = [");
    push_items(out, items, per_line);
    out.push_str("];\n");
}

/// Rust source for a texture: `{NAME}_WIDTH`, `{NAME}_HEIGHT` (`u32` consts) and
/// `{NAME}_TEXELS` (`[u16; N]` for `Rgb565`/`Argb4444`, `[u8; N]` otherwise: `N` counts
/// storage units, so `Rgb888` has 3 per texel), plus `{NAME}_PALETTE: [[u8; 4]; K]` for
/// `Palette8`. Needs no import.
///
/// ```
/// use fixel::host::assets::{bake_texture, Image, TexelFormat};
/// let image = Image::from_rgba(1, 1, vec![[255, 0, 0, 255]], "red.png").unwrap();
/// let source = bake_texture("RED", &image.to_texture(TexelFormat::Rgb565).unwrap()).unwrap();
/// assert_eq!(source, "\
/// // Generated by fixel::host::assets::bake_texture; do not edit.
/// // RED: 1x1 Rgb565 texture, flash 2 bytes.
///
/// /// Width of RED in texels.
/// pub const RED_WIDTH: u32 = 1;
/// /// Height of RED in texels.
/// pub const RED_HEIGHT: u32 = 1;
/// /// RED texels, Rgb565 (r:5 g:6 b:5), row-major from the top row.
/// pub static RED_TEXELS: [u16; 1] = [
///     0xF800,
/// ];
/// ");
/// ```
pub fn bake_texture(name: &str, texture: &TextureData) -> Result<String, AssetError> {
    check_name(name)?;
    let format = texture.format();
    let mut out = String::new();
    out.push_str("// Generated by fixel::host::assets::bake_texture; do not edit.\n");
    let _ = writeln!(
        out,
        "// {name}: {}x{} {format:?} texture, flash {} bytes.\n",
        texture.width,
        texture.height,
        texture.flash_bytes()
    );
    let _ = writeln!(out, "/// Width of {name} in texels.");
    let _ = writeln!(out, "pub const {name}_WIDTH: u32 = {};", texture.width);
    let _ = writeln!(out, "/// Height of {name} in texels.");
    let _ = writeln!(out, "pub const {name}_HEIGHT: u32 = {};", texture.height);
    let texels = format!("{name}_TEXELS");
    // One image row per source line when it fits in `max` items, else whole texels per line.
    let per_line = |units: usize, max: usize| {
        let row = texture.width as usize * units;
        if row <= max {
            row
        } else {
            max - max % units
        }
    };
    let rows = "row-major from the top row";
    let hex16 = |v: &u16| format!("0x{v:04X}");
    let hex8 = |v: &u8| format!("0x{v:02X}");
    match &texture.texels {
        Texels::Rgb565(t) => push_array(
            &mut out,
            &format!("{name} texels, Rgb565 (r:5 g:6 b:5), {rows}."),
            &texels,
            "u16",
            t.len(),
            t.iter().map(hex16),
            per_line(1, 12),
        ),
        Texels::Argb4444(t) => push_array(
            &mut out,
            &format!("{name} texels, Argb4444 (a:4 r:4 g:4 b:4), {rows}."),
            &texels,
            "u16",
            t.len(),
            t.iter().map(hex16),
            per_line(1, 12),
        ),
        Texels::Rgb888(t) => push_array(
            &mut out,
            &format!("{name} texels, Rgb888 (bytes r, g, b), {rows}."),
            &texels,
            "u8",
            t.len(),
            t.iter().map(hex8),
            per_line(3, 16),
        ),
        Texels::Gray8(t) => push_array(
            &mut out,
            &format!("{name} texels, Gray8 (BT.601 luma), {rows}."),
            &texels,
            "u8",
            t.len(),
            t.iter().map(hex8),
            per_line(1, 16),
        ),
        Texels::Rgba8888(t) => push_array(
            &mut out,
            &format!("{name} texels, Rgba8888 (bytes r, g, b, a), {rows}."),
            &texels,
            "u8",
            t.len(),
            t.iter().map(hex8),
            per_line(4, 16),
        ),
        Texels::Palette8 { indices, palette } => {
            push_array(
                &mut out,
                &format!("{name} palette, [r, g, b, a] per entry."),
                &format!("{name}_PALETTE"),
                "[u8; 4]",
                palette.len(),
                palette.iter().map(|p| {
                    format!(
                        "[0x{:02X}, 0x{:02X}, 0x{:02X}, 0x{:02X}]",
                        p[0], p[1], p[2], p[3]
                    )
                }),
                3,
            );
            push_array(
                &mut out,
                &format!("{name} texels, indices into {name}_PALETTE, {rows}."),
                &texels,
                "u8",
                indices.len(),
                indices.iter().map(|i| i.to_string()),
                per_line(1, 16),
            )
        }
    }
    Ok(out)
}

/// Rust source for a mesh: `{NAME}_POSITIONS: [Vec3; N]`, `{NAME}_NORMALS: [Vec3; N]` and
/// `{NAME}_UVS: [[Scalar; 2]; N]` when present, and `{NAME}_INDICES` as `[[u16; 3]; M]` (at
/// most 65,536 vertices) or `[[u32; 3]; M]`. Values are raw Q16.16 bits. Starts with
/// `use fixel::math::{…};` for the types it names.
///
/// ```
/// use fixel::host::assets::{bake_mesh, MeshData};
/// let tri = MeshData::parse_obj("v 0 0 0\nv 1 0 0\nv 0 -0.5 0\nf 1 2 3\n", "tri.obj").unwrap();
/// assert_eq!(bake_mesh("TRI", &tri).unwrap(), "\
/// // Generated by fixel::host::assets::bake_mesh; do not edit.
/// // TRI: vertices 3, triangles 1, flash 42 bytes.
/// use fixel::math::Vec3;
///
/// /// TRI vertex positions, Q16.16 bits.
/// pub static TRI_POSITIONS: [Vec3; 3] = [
///     Vec3::from_bits(0, 0, 0),
///     Vec3::from_bits(65536, 0, 0),
///     Vec3::from_bits(0, -32768, 0),
/// ];
/// /// TRI triangles, indices into TRI_POSITIONS.
/// pub static TRI_INDICES: [[u16; 3]; 1] = [
///     [0, 1, 2],
/// ];
/// ");
/// ```
pub fn bake_mesh(name: &str, mesh: &MeshData) -> Result<String, AssetError> {
    check_name(name)?;
    let n = mesh.positions.len();
    let mut out = String::new();
    out.push_str("// Generated by fixel::host::assets::bake_mesh; do not edit.\n");
    let _ = writeln!(
        out,
        "// {name}: vertices {n}, triangles {}, flash {} bytes.",
        mesh.indices.len(),
        mesh.flash_bytes()
    );
    out.push_str(if mesh.uvs.is_some() {
        "use fixel::math::{Scalar, Vec3};\n\n"
    } else {
        "use fixel::math::Vec3;\n\n"
    });
    let vec3 = |v: &Vec3| {
        format!(
            "Vec3::from_bits({}, {}, {})",
            v.x.to_bits(),
            v.y.to_bits(),
            v.z.to_bits()
        )
    };
    push_array(
        &mut out,
        &format!("{name} vertex positions, Q16.16 bits."),
        &format!("{name}_POSITIONS"),
        "Vec3",
        n,
        mesh.positions.iter().map(vec3),
        1,
    );
    if let Some(normals) = &mesh.normals {
        push_array(
            &mut out,
            &format!("{name} vertex normals, Q16.16 bits."),
            &format!("{name}_NORMALS"),
            "Vec3",
            n,
            normals.iter().map(vec3),
            1,
        );
    }
    if let Some(uvs) = &mesh.uvs {
        push_array(
            &mut out,
            &format!("{name} texture coordinates [u, v], Q16.16 bits (v = 0 is the top row)."),
            &format!("{name}_UVS"),
            "[Scalar; 2]",
            n,
            uvs.iter().map(|[u, v]| {
                format!(
                    "[Scalar::from_bits({}), Scalar::from_bits({})]",
                    u.to_bits(),
                    v.to_bits()
                )
            }),
            1,
        );
    }
    let ty = if mesh.fits_u16() {
        "[u16; 3]"
    } else {
        "[u32; 3]"
    };
    push_array(
        &mut out,
        &format!("{name} triangles, indices into {name}_POSITIONS."),
        &format!("{name}_INDICES"),
        ty,
        mesh.indices.len(),
        mesh.indices
            .iter()
            .map(|[a, b, c]| format!("[{a}, {b}, {c}]")),
        1,
    );
    Ok(out)
}
