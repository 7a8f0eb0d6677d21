//! Loading PNG textures and OBJ meshes, and baking them into constant data for flash.
