//! Clip-space input: triangles whose vertices the caller has already transformed (its own
//! vertex processing, skinning, a conformance suite's clip-space data), with their varyings.
//!
//! **Input:** a slice of [`ClipVertex`]es and an index buffer, checked once by
//! [`ClipSpaceMesh::new`]. **Output:** a [`VertexSource`] that primitive assembly draws like
//! any mesh ([`crate::pipeline::Tile::draw_source`]): clipped against the six view-volume
//! planes, culled, snapped and rasterized by the same code, so a triangle given in clip space
//! draws exactly the pixels of the same triangle produced by a vertex shader (tested against
//! [`crate::shade::TransformVs`] on the S1 sphere).
//!
//! **Ranges.** A clip coordinate is Q32.32 ([`ClipPosition`]): magnitude below `2^31`, kept to
//! `2^-32`. [`ClipVertex::from_f32`] and [`ClipVertex::from_f64`] round to nearest and reject
//! NaN, infinities and coordinates of `2^31` or more. Inside that range every triangle draws
//! its visible part, however far its vertices reach: clipping and projection are exact for
//! every representable position ([`crate::pipeline::clip`], [`crate::pipeline::viewport`]). A varying must stay within
//! `±2^`[`VARYING_LIMIT_BITS`] (the rasterizer's interpolation headroom,
//! [`crate::pipeline::raster`]); [`ClipSpaceMesh::new`] rejects a vertex whose varyings do
//! not, so no lane can overflow.
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
//! use fixel::mesh::Indices;
//! use fixel::pipeline::{ClipSpaceMesh, ClipVertex, Depth16, RenderState, Renderer, SubPixelBits, Viewport};
//! use fixel::shade::GouraudFs;
//!
//! // A triangle in clip space (OpenGL convention), red, green and blue at its corners (lanes
//! // in colour units 0..=255), the third vertex at w = 2.
//! let v = [
//!     ClipVertex::from_f32([-0.8, -0.8, 0.0, 1.0], [255.0, 0.0, 0.0]).unwrap(),
//!     ClipVertex::from_f32([0.8, -0.8, 0.0, 1.0], [0.0, 255.0, 0.0]).unwrap(),
//!     ClipVertex::from_f32([0.0, 1.6, 0.0, 2.0], [0.0, 0.0, 255.0]).unwrap(),
//! ];
//! let tris = [[0u16, 1, 2]];
//! let mesh = ClipSpaceMesh::new(&v, Indices::U16(&tris)).unwrap();
//!
//! let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
//! let (mut color, mut depth) = ([Rgb888::BLACK; 32 * 32], [0u16; 32 * 32]);
//! let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(32, 32), &mut color, &mut depth).unwrap();
//! let mut fb = fixel::host::FrameBuffer::<Rgb888>::new(32, 32);
//! r.render(&mut fb, |tile| tile.draw_source(&mesh, &GouraudFs, &RenderState::default())).unwrap();
//! assert_eq!(fb.get(16, 2), Some(Rgb888::BLACK)); // above the apex at y = 0.8
//! assert!(fb.get(16, 20).unwrap().g() > 0);
//! assert_eq!(r.stats().triangles_rasterized, 1);
//! # }
//! ```

use crate::math::{ClipPosition, FloatError, Scalar, VARYING_LIMIT_BITS};
use crate::mesh::Indices;
use crate::pipeline::shader::ClipVertex;
use crate::pipeline::vertex::{PostVertex, VertexSource};
use crate::pipeline::viewport::Viewport;
use core::fmt;

/// Why clip-space input was rejected.
///
/// ```
/// use fixel::pipeline::ClipSpaceError;
/// assert_eq!(
///     ClipSpaceError::IndexOutOfRange { triangle: 4, index: 9, vertex_count: 3 }.to_string(),
///     "triangle 4 names vertex 9 of 3"
/// );
/// assert_eq!(
///     ClipSpaceError::VaryingOutOfRange { vertex: 2, lane: 1 }.to_string(),
///     "vertex 2: varying 1 is beyond ±16384"
/// );
/// assert_eq!(ClipSpaceError::TooManyVertices.to_string(), "more vertices than a u32 index can name");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ClipSpaceError {
    /// Triangle `triangle` names vertex `index`, but there are only `vertex_count`.
    IndexOutOfRange {
        /// The offending triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// A varying of `vertex` is beyond `±2^VARYING_LIMIT_BITS`.
    VaryingOutOfRange {
        /// The offending vertex.
        vertex: usize,
        /// Which of its varyings.
        lane: usize,
    },
    /// More vertices than a `u32` index can name.
    TooManyVertices,
}

impl fmt::Display for ClipSpaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClipSpaceError::IndexOutOfRange {
                triangle,
                index,
                vertex_count,
            } => write!(
                f,
                "triangle {triangle} names vertex {index} of {vertex_count}"
            ),
            ClipSpaceError::VaryingOutOfRange { vertex, lane } => write!(
                f,
                "vertex {vertex}: varying {lane} is beyond ±{}",
                1u32 << VARYING_LIMIT_BITS
            ),
            ClipSpaceError::TooManyVertices => {
                f.write_str("more vertices than a u32 index can name")
            }
        }
    }
}

impl core::error::Error for ClipSpaceError {}

/// The largest varying magnitude in raw Q16.16 units.
const VARYING_LIMIT_RAW: i32 = 1 << (VARYING_LIMIT_BITS + 16);

impl<const N: usize> ClipVertex<N> {
    /// A clip-space vertex from `f32` values: the position `[x, y, z, w]` (each of magnitude
    /// below [`ClipPosition::LIMIT`], `2^31`, kept to `2^-32`: exact for `|c| >= 2^-9`) and `N`
    /// varyings (each within `±2^`[`VARYING_LIMIT_BITS`], rounded to nearest Q16.16).
    ///
    /// ```
    /// use fixel::math::FloatError;
    /// use fixel::pipeline::ClipVertex;
    /// let v = ClipVertex::from_f32([0.5, -0.25, 3e5, 1.0], [1.5]).unwrap();
    /// assert_eq!(v.position_bits(), [1 << 31, -(1 << 30), 300000 << 32, 1 << 32]);
    /// assert_eq!(ClipVertex::<0>::from_f32([f32::NAN, 0.0, 0.0, 1.0], []), Err(FloatError::NotANumber));
    /// assert_eq!(ClipVertex::<0>::from_f32([3e9, 0.0, 0.0, 1.0], []), Err(FloatError::OutOfRange));
    /// assert_eq!(ClipVertex::<1>::from_f32([0.0; 4], [2e4]), Err(FloatError::OutOfRange));
    /// ```
    pub fn from_f32(position: [f32; 4], varyings: [f32; N]) -> Result<Self, FloatError> {
        let limit = (1u32 << VARYING_LIMIT_BITS) as f32;
        let mut out = [Scalar::ZERO; N];
        for (o, v) in out.iter_mut().zip(varyings) {
            *o = crate::math::to_scalar(v, limit)?;
        }
        Ok(ClipVertex {
            position: ClipPosition::from_f32(position)?,
            varyings: out,
        })
    }

    /// [`ClipVertex::from_f32`] from `f64` values: each clip coordinate rounded once to the
    /// nearest multiple of `2^-32` (exact for `|c| >= 2^20`), each varying to Q16.16 (no
    /// intermediate `f32`).
    ///
    /// ```
    /// use fixel::pipeline::ClipVertex;
    /// // 1.5 units of 2^-32, less 2^-70: one unit. Through f32 the 2^-70 is lost, and the
    /// // tie rounds to two units.
    /// let x = 3.0 / 8589934592.0 - 1.0 / 1180591620717411303424.0;
    /// assert_eq!(ClipVertex::<0>::from_f64([x, 0.0, 0.0, 1.0], []).unwrap().position_bits()[0], 1);
    /// assert_eq!(ClipVertex::<0>::from_f32([x as f32, 0.0, 0.0, 1.0], []).unwrap().position_bits()[0], 2);
    /// ```
    pub fn from_f64(position: [f64; 4], varyings: [f64; N]) -> Result<Self, FloatError> {
        let position = ClipPosition::from_f64(position)?;
        let limit = (1u32 << VARYING_LIMIT_BITS) as f64;
        let mut out = [Scalar::ZERO; N];
        for (o, v) in out.iter_mut().zip(varyings) {
            *o = Scalar::from_bits(raw_from_f64(v, limit)?);
        }
        Ok(ClipVertex {
            position,
            varyings: out,
        })
    }
}

/// `v` as raw Q16.16, rounded to nearest as [`crate::math::to_scalar`] rounds an `f32`,
/// within `±limit`.
fn raw_from_f64(v: f64, limit: f64) -> Result<i32, FloatError> {
    if v.is_nan() {
        return Err(FloatError::NotANumber);
    }
    if v.is_infinite() {
        return Err(FloatError::Infinite);
    }
    if !(-limit..=limit).contains(&v) {
        return Err(FloatError::OutOfRange);
    }
    // In range, so the conversion cannot fail; keep the check anyway instead of a panic.
    Scalar::checked_from_num(v)
        .map(Scalar::to_bits)
        .ok_or(FloatError::OutOfRange)
}

/// Triangles given in clip space (module docs): borrowed vertices and indices, checked once.
#[derive(Debug, Clone, Copy)]
pub struct ClipSpaceMesh<'a, const N: usize> {
    vertices: &'a [ClipVertex<N>],
    indices: Indices<'a>,
}

impl<'a, const N: usize> ClipSpaceMesh<'a, N> {
    /// Checks that every index names a vertex and every varying is within
    /// `±2^`[`VARYING_LIMIT_BITS`]; after that nothing about the input can fail.
    pub const fn new(
        vertices: &'a [ClipVertex<N>],
        indices: Indices<'a>,
    ) -> Result<Self, ClipSpaceError> {
        if vertices.len() > u32::MAX as usize {
            return Err(ClipSpaceError::TooManyVertices);
        }
        let mut i = 0;
        while i < vertices.len() {
            let mut l = 0;
            while l < N {
                let raw = vertices[i].varyings[l].to_bits();
                if raw < -VARYING_LIMIT_RAW || raw > VARYING_LIMIT_RAW {
                    return Err(ClipSpaceError::VaryingOutOfRange { vertex: i, lane: l });
                }
                l += 1;
            }
            i += 1;
        }
        let mut t = 0;
        while t < indices.len() {
            let tri = match indices {
                Indices::U16(ix) => [ix[t][0] as u32, ix[t][1] as u32, ix[t][2] as u32],
                Indices::U32(ix) => ix[t],
            };
            let mut k = 0;
            while k < 3 {
                if tri[k] as usize >= vertices.len() {
                    return Err(ClipSpaceError::IndexOutOfRange {
                        triangle: t,
                        index: tri[k],
                        vertex_count: vertices.len(),
                    });
                }
                k += 1;
            }
            t += 1;
        }
        Ok(ClipSpaceMesh { vertices, indices })
    }

    /// The vertices.
    pub fn vertices(&self) -> &'a [ClipVertex<N>] {
        self.vertices
    }
}

impl<const N: usize> VertexSource<N> for ClipSpaceMesh<'_, N> {
    fn triangle_count(&self) -> usize {
        self.indices.len()
    }
    #[inline]
    fn triangle(&self, t: usize) -> Option<[u32; 3]> {
        self.indices.get(t)
    }
    #[inline(always)]
    fn vertex(&self, vp: &Viewport, i: u32) -> PostVertex<N> {
        match self.vertices.get(i as usize) {
            Some(clip) => PostVertex::new(vp, clip),
            None => PostVertex::EMPTY,
        }
    }
    #[inline]
    fn clip_vertex(&self, i: u32) -> Option<ClipVertex<N>> {
        self.vertices.get(i as usize).copied()
    }
}
