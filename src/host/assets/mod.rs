//! Loading PNG textures and OBJ meshes, and baking them into constant data for flash.
//!
//! Data flows one way, one file per step:
//!
//! | step | file | function | output | error |
//! |---|---|---|---|---|
//! | PNG file or bytes | [`png`] | [`Image::load_png`], [`Image::decode_png`] | [`Image`]: 8-bit RGBA pixels | [`PngError`] |
//! | pixels in memory | [`image`] | [`Image::from_rgba`] | [`Image`] | [`ImageError`] |
//! | image to texels | [`image`] | [`Image::to_texture`] | [`TextureData`]: owned texels in one [`TexelEncoding`] | [`TooManyColors`] |
//! | OBJ file, text or reader | [`obj`] | [`MeshData::load_obj`], [`MeshData::parse_obj`], [`MeshData::read_obj`] | [`MeshData`]: owned Q16.16 vertices and `u32` triangles | [`ObjError`] |
//! | owned mesh to renderable mesh | [`obj`] | [`MeshData::mesh`] | a borrowed [`crate::mesh::Mesh`] | never fails after loading |
//! | either to flash | [`bake`] | [`bake_texture`], [`bake_mesh`] | Rust source text with `static` arrays | [`BakeNameError`] |
//!
//! Each step has its own small error type, which names the file (or the label given for
//! in-memory data) and the problem; no input makes these functions panic. Every error
//! implements [`std::error::Error`]; its `Display` describes that error alone, and an error
//! that wraps another (a file-system or PNG-decoder error) returns it from
//! [`source`](std::error::Error::source): a message for people prints the chain, each
//! `Display` after a `": "` (`"floor.png: cannot read: No such file or directory (os error 2)"`).
//!
//! Every item is re-exported here (`fixel::host::assets::Image`).

pub mod bake;
pub mod image;
pub mod obj;
pub mod png;

pub use bake::{bake_mesh, bake_name, bake_texture, BakeNameError};
pub use image::{
    Image, ImageError, TexelEncoding, Texels, TextureData, TooManyColors, MAX_PALETTE_COLORS,
    MAX_TEXTURE_SIZE,
};
pub use obj::{MeshData, ObjAttribute, ObjError};
pub use png::PngError;
