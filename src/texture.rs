//! Textures over borrowed texel data: formats, wrap modes, nearest and bilinear filtering.
