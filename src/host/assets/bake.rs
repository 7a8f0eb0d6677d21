//! Baking textures and meshes into Rust source: `static` arrays for flash.
//!
//! **Input → output.** A [`TextureData`] ([`bake_texture`]) or a [`MeshData`] ([`bake_mesh`])
//! and a `SCREAMING_SNAKE_CASE` name → the text of a Rust module. The only failure is a name
//! that is not such an identifier ([`BakeNameError`]); [`bake_name`] makes a valid one from a
//! file name.
//!
//! # Output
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
//! use fixel::host::assets::{bake_texture, Image, TexelEncoding, Texels};
//! let image = Image::from_rgba(2, 1, vec![[255, 128, 0, 255], [0, 0, 255, 255]], "two.png").unwrap();
//! let texture = image.to_texture(TexelEncoding::Rgb565).unwrap();
//! assert_eq!(texture.texels(), &Texels::Rgb565(vec![0xFC00, 0x001F]));
//! assert_eq!(texture.flash_bytes(), 4);
//! let source = bake_texture("TWO", &texture).unwrap();
//! assert!(source.contains("pub static TWO_TEXELS: [u16; 2] = [\n    0xFC00, 0x001F,\n];\n"));
//! ```

use super::image::{Texels, TextureData};
use super::obj::MeshData;
use crate::math::Vec3;
use std::borrow::ToOwned;
use std::fmt::{self, Write as _};
use std::format;
use std::path::Path;
use std::string::{String, ToString};

// The flash per vertex attribute and per triangle quoted in the module docs.
const _: () = {
    use crate::math::Scalar;
    use core::mem::size_of;
    assert!(size_of::<Vec3>() == 12 && size_of::<[Scalar; 2]>() == 8);
    assert!(size_of::<[u16; 3]>() == 6 && size_of::<[u32; 3]>() == 12);
};

/// Why a bake was refused: the name is not a `SCREAMING_SNAKE_CASE` Rust identifier
/// (`[A-Z_][A-Z0-9_]*`, not `_` alone).
///
/// ```
/// use fixel::host::assets::{bake_texture, Image, TexelEncoding};
/// let texture = Image::from_rgba(1, 1, vec![[0; 4]], "px").unwrap().to_texture(TexelEncoding::Gray8).unwrap();
/// let err = bake_texture("floor", &texture).unwrap_err();
/// assert_eq!(err.name, "floor");
/// assert_eq!(
///     err.to_string(),
///     "bake name \"floor\" is not a SCREAMING_SNAKE_CASE identifier ([A-Z_][A-Z0-9_]*)"
/// );
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BakeNameError {
    /// The name given.
    pub name: String,
}

impl fmt::Display for BakeNameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bake name {:?} is not a SCREAMING_SNAKE_CASE identifier ([A-Z_][A-Z0-9_]*)",
            self.name
        )
    }
}

impl std::error::Error for BakeNameError {}

fn check_name(name: &str) -> Result<(), BakeNameError> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_uppercase() || c == '_')
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        && name != "_";
    if ok {
        Ok(())
    } else {
        Err(BakeNameError {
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
/// use fixel::host::assets::{bake_texture, Image, TexelEncoding};
/// let image = Image::from_rgba(1, 1, vec![[255, 0, 0, 255]], "red.png").unwrap();
/// let source = bake_texture("RED", &image.to_texture(TexelEncoding::Rgb565).unwrap()).unwrap();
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
pub fn bake_texture(name: &str, texture: &TextureData) -> Result<String, BakeNameError> {
    check_name(name)?;
    let format = texture.format();
    let mut out = String::new();
    out.push_str("// Generated by fixel::host::assets::bake_texture; do not edit.\n");
    let _ = writeln!(
        out,
        "// {name}: {}x{} {format:?} texture, flash {} bytes.\n",
        texture.width(),
        texture.height(),
        texture.flash_bytes()
    );
    let _ = writeln!(out, "/// Width of {name} in texels.");
    let _ = writeln!(out, "pub const {name}_WIDTH: u32 = {};", texture.width());
    let _ = writeln!(out, "/// Height of {name} in texels.");
    let _ = writeln!(out, "pub const {name}_HEIGHT: u32 = {};", texture.height());
    let texels = format!("{name}_TEXELS");
    // One image row per source line when it fits in `max` items, else whole texels per line.
    let per_line = |units: usize, max: usize| {
        let row = texture.width() as usize * units;
        if row <= max {
            row
        } else {
            max - max % units
        }
    };
    let rows = "row-major from the top row";
    let hex16 = |v: &u16| format!("0x{v:04X}");
    let hex8 = |v: &u8| format!("0x{v:02X}");
    match texture.texels() {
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
pub fn bake_mesh(name: &str, mesh: &MeshData) -> Result<String, BakeNameError> {
    check_name(name)?;
    let n = mesh.positions().len();
    let mut out = String::new();
    out.push_str("// Generated by fixel::host::assets::bake_mesh; do not edit.\n");
    let _ = writeln!(
        out,
        "// {name}: vertices {n}, triangles {}, flash {} bytes.",
        mesh.indices().len(),
        mesh.flash_bytes()
    );
    out.push_str(if mesh.uvs().is_some() {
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
        mesh.positions().iter().map(vec3),
        1,
    );
    if let Some(normals) = mesh.normals() {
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
    if let Some(uvs) = mesh.uvs() {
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
        mesh.indices().len(),
        mesh.indices()
            .iter()
            .map(|[a, b, c]| format!("[{a}, {b}, {c}]")),
        1,
    );
    Ok(out)
}
