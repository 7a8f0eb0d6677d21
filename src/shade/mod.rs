//! The shading library: vertex and fragment shaders for the [`crate::pipeline`], and the
//! models behind them.
//!
//! | module | what |
//! |---|---|
//! | [`color`] | transform-only, constant-colour and Gouraud (vertex colour) shaders |
//! | [`perspective`] | perspective-correct interpolation, chosen by type ([`perspective::PerspectiveFs`]) |
//! | [`light`] | fixed-point lighting (Blinn-Phong), flat, Gouraud and Phong lit shaders |
//! | [`texture`] | textures: texel formats, wrap modes, nearest and bilinear filtering |
//! | [`textured`] | textured shaders, unlit and Gouraud-lit |
//! | [`cubemap`] | cube maps sampled by a direction (reflections, skies) |
//! | [`shadow`] | shadow maps: light space, the caster pass, bias, filters and lookups |
//! | [`blend`] | alpha blending over the tile's colour |
//!
//! Each builds on the pipeline's traits and on the modules above it in this table.

pub mod blend;
pub mod color;
pub mod cubemap;
pub mod light;
pub mod perspective;
pub mod shadow;
pub mod texture;
pub mod textured;

pub use color::{
    ConstantColor, GouraudFs, GouraudPerspectiveVs, GouraudRgb565Fs, GouraudVs, TransformVs,
};
