//! The lit shaders: flat, Gouraud and Phong, built on [`Lighting`] and [`Transforms`].
//!
//! **Input → output.** A vertex with a position (and, for Gouraud and Phong, a normal) becomes
//! a clip position and lanes; the fragment shader turns the interpolated lanes into a colour.
//!
//! | shading | vertex shader | fragment shader | lanes |
//! |---|---|---|---|
//! | flat | [`FlatLitVs`] (world position) | [`FlatLitFs`] (lights each face once in `prepare`) | 3 |
//! | Gouraud | [`GouraudLitVs`] (lights each vertex) | [`GouraudFs`], `GouraudRgb565Fs` | 3 |
//! | Phong | [`PhongVs`] (world normal, world position, clip `w`) | [`PhongFs`] (per fragment) | 7 |
//!
//! # Lane formats
//!
//! | lanes | format | range |
//! |---|---|---|
//! | colour (flat, Gouraud) | Q16.16 colour units, `round(c) << 16` | `0..=255 << 16` |
//! | world position (flat, Phong) | Q16.16 | `±2^14` (vertices beyond it are rejected) |
//! | world unit normal (Phong) | Q16.16, rounded from Q2.30 | `±1` |
//! | clip `w` (Phong, lane 6) | Q16.16 | the [`crate::shade::perspective`] convention |
//!
//! [`PhongFs`] renormalises the interpolated normal (lanes need not stay unit length) and
//! evaluates the formula per fragment: two normalisations (`n`, `v`) and per light one more
//! (`h`; two for a point light), no division.

use super::lighting::{clamp_position, Lighting};
use super::transforms::Transforms;
use super::unit::{face_normal, normalize};
use crate::math::Scalar;
use crate::mesh::VertexAttributes;
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::shade::perspective::with_clip_w;
use crate::shade::GouraudFs;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};

/// `round(v) << 16` per channel: a colour as three Q16.16 lanes.
#[inline(always)]
fn color_lanes(c: Rgb888) -> [i32; 3] {
    [
        (c.r() as i32) << 16,
        (c.g() as i32) << 16,
        (c.b() as i32) << 16,
    ]
}

/// Flat lit, vertex side: the clip position and the world position in 3 lanes, which
/// [`FlatLitFs`] turns into one colour per face. Needs no normals.
///
/// A vertex whose world position is beyond the position limit is rejected (`None`).
#[derive(Debug, Clone, Copy)]
pub struct FlatLitVs {
    /// Model and model-view-projection matrices.
    pub transforms: Transforms,
}

impl VertexShader<3> for FlatLitVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let p = self.transforms.world_position(v.position)?;
        Some(ClipVertex {
            position: self.transforms.mvp.transform_clip(v.position)?,
            varyings: p.map(Scalar::from_bits),
        })
    }
}

/// Flat lit, fragment side: in [`FragmentShader::prepare`] (once per triangle and tile) the
/// face normal comes from the three world positions ([`face_normal`]: counter-clockwise is
/// front), the face is lit once at its centroid, and the lanes are overwritten with that colour
/// at all three vertices, so the plane is constant; `inner` ([`GouraudFs`] by default,
/// `GouraudRgb565Fs` for Rgb565 targets) then writes it.
///
/// Clipped pieces of a triangle are coplanar: their normals differ only by the rounding of the
/// clipped world positions to Q16.16 (a direction change of about `2^-17` divided by the edge
/// length), far below what moves a colour by 1 LSB except for slivers, so with ambient and
/// directional diffuse light they get the same colour (tested with a triangle cut by the near
/// plane). Point lights and specular terms also depend on the lighting position, which is each
/// piece's own centroid, so there the pieces can differ.
///
/// `prepare` runs once per triangle and tile (a triangle that spans several tiles is lit once in
/// each, with the same result).
#[derive(Debug, Clone, Copy)]
pub struct FlatLitFs<const K: usize, F = GouraudFs> {
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
    /// The shader that writes the colour lanes.
    pub inner: F,
}

impl<const K: usize> FlatLitFs<K> {
    /// Writes through [`GouraudFs`].
    pub const fn new(lighting: Lighting<K>) -> Self {
        FlatLitFs {
            lighting,
            inner: GouraudFs,
        }
    }
}

impl<const K: usize, F> FlatLitFs<K, F> {
    /// The colour of the face with world positions `p` (raw Q16.16): what `prepare` writes.
    #[inline]
    pub fn face_color(&self, p: &[[i32; 3]; 3]) -> Rgb888 {
        let n = face_normal(p[0], p[1], p[2]);
        let c = p.map(clamp_position);
        // The centroid, within one raw unit: s·(2^32 + 2)/3 >> 32 with |s| <= 3·2^30, so the
        // product is below 2^62.
        let third = |k: usize| {
            let s = c[0][k] as i64 + c[1][k] as i64 + c[2][k] as i64;
            ((s * 0x5555_5556) >> 32) as i32
        };
        let centre = [third(0), third(1), third(2)];
        self.lighting
            .light_unit(self.lighting.base(), 255, n, centre)
    }
}

impl<const K: usize, C, F: FragmentShader<3, C>> FragmentShader<3, C> for FlatLitFs<K, F> {
    const MAY_DISCARD: bool = F::MAY_DISCARD;
    const PREPARES: bool = true;

    #[inline]
    fn prepare(&self, lanes: &mut [[i32; 3]; 3]) {
        let c = color_lanes(self.face_color(lanes));
        *lanes = [c; 3];
        if F::PREPARES {
            self.inner.prepare(lanes);
        }
    }

    #[inline(always)]
    fn shade(&self, varyings: &[Scalar; 3]) -> Option<C> {
        self.inner.shade(varyings)
    }

    #[inline(always)]
    fn shade_span(&self, out: &mut [C], varyings: [Scalar; 3], steps: [Scalar; 3]) {
        self.inner.shade_span(out, varyings, steps)
    }
}

/// Gouraud lit: lights every vertex (world normal from the normal matrix, world position) with
/// the material's base colour, and passes the colour on as three lanes for [`GouraudFs`] or
/// `GouraudRgb565Fs`.
///
/// A vertex without a normal, or beyond the position limit in world space, is rejected
/// (`None`): give the mesh normals ([`vertex_normals`](super::vertex_normals) computes them).
#[derive(Debug, Clone, Copy)]
pub struct GouraudLitVs<const K: usize> {
    /// Model, model-view-projection and normal matrices.
    pub transforms: Transforms,
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
}

impl<const K: usize> VertexShader<3> for GouraudLitVs<K> {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let p = self.transforms.world_position(v.position)?;
        let n = self.transforms.world_normal(v.normal?);
        let c = self.lighting.light_unit(self.lighting.base(), 255, n, p);
        Some(ClipVertex {
            position: self.transforms.mvp.transform_clip(v.position)?,
            varyings: color_lanes(c).map(Scalar::from_bits),
        })
    }
}

/// Phong, vertex side: 7 lanes, the world unit normal (Q16.16, lanes 0..3), the world position
/// (lanes 3..6) and clip `w` (lane 6, the [`crate::shade::perspective`] convention).
///
/// A vertex without a normal, or beyond the position limit in world space, is rejected.
#[derive(Debug, Clone, Copy)]
pub struct PhongVs {
    /// Model, model-view-projection and normal matrices.
    pub transforms: Transforms,
}

impl VertexShader<7> for PhongVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<7>> {
        let p = self.transforms.world_position(v.position)?;
        let n = self.transforms.world_normal(v.normal?).to_vec3();
        let z = Scalar::ZERO;
        Some(with_clip_w(ClipVertex {
            position: self.transforms.mvp.transform_clip(v.position)?,
            varyings: [
                n.x,
                n.y,
                n.z,
                Scalar::from_bits(p[0]),
                Scalar::from_bits(p[1]),
                Scalar::from_bits(p[2]),
                z,
            ],
        }))
    }
}

/// Phong, fragment side: renormalises the interpolated normal (lanes 0..3) and evaluates the
/// formula at the interpolated world position (lanes 3..6); lane 6 is ignored. Wrap it in
/// [`crate::shade::perspective::PerspectiveFs`] for perspective-correct lanes. Per fragment: two
/// normalisations (`n`, `v`) and per light one more (`h`; two for a point light), no division.
#[derive(Debug, Clone, Copy)]
pub struct PhongFs<const K: usize> {
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
}

impl<const K: usize, C: From<Rgb888>> FragmentShader<7, C> for PhongFs<K> {
    const MAY_DISCARD: bool = false;

    #[inline]
    fn shade(&self, v: &[Scalar; 7]) -> Option<C> {
        let n = normalize([v[0].to_bits(), v[1].to_bits(), v[2].to_bits()]);
        let p = [v[3].to_bits(), v[4].to_bits(), v[5].to_bits()];
        Some(C::from(self.lighting.light_unit(
            self.lighting.base(),
            255,
            n,
            p,
        )))
    }
}
