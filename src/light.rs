//! Fixed-point lighting: ambient, Lambert diffuse and Blinn-Phong specular.
