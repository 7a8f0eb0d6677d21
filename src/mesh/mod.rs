//! Mesh input: positions, optional per-vertex colours and normals, and an index buffer,
//! all borrowed so that a mesh can live in flash (`&'static` data).
//!
//! "Check once, then never panic": [`Mesh::new`] validates every index and every position
//! once; after that, [`Mesh::triangle`] and [`Mesh::vertex`] cannot fail for indices below
//! [`Mesh::triangle_count`] / [`Mesh::vertex_count`], and the pipeline indexes without checks
//! that could panic (it still uses `get` so that a logic error can never become a panic).

pub mod generate;

use crate::math::{Scalar, Vec3};
use embedded_graphics_core::pixelcolor::Rgb888;

/// A triangle index buffer: triples of `u16` or `u32` vertex indices.
#[derive(Debug, Clone, Copy)]
pub enum Indices<'a> {
    /// 16-bit indices (meshes of up to 65,536 vertices; half the flash).
    U16(&'a [[u16; 3]]),
    /// 32-bit indices.
    U32(&'a [[u32; 3]]),
}

impl Indices<'_> {
    /// Number of triangles.
    pub const fn len(&self) -> usize {
        match self {
            Indices::U16(t) => t.len(),
            Indices::U32(t) => t.len(),
        }
    }

    /// True when there are no triangles.
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Triangle `i` as `u32` indices, `None` past the end.
    #[inline]
    pub fn get(&self, i: usize) -> Option<[u32; 3]> {
        match self {
            Indices::U16(t) => t.get(i).map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]),
            Indices::U32(t) => t.get(i).copied(),
        }
    }
}

/// Why a mesh was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshError {
    /// Triangle `triangle` names vertex `index`, but the mesh has only `vertex_count`.
    IndexOutOfRange {
        /// The offending triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// An attribute array (colours or normals) has a different length than `positions`.
    AttributeLength,
    /// Position `vertex` has a component beyond [`crate::math::POSITION_LIMIT`].
    PositionOutOfRange {
        /// The offending vertex.
        vertex: usize,
    },
    /// More vertices than a `u32` index can name.
    TooManyVertices,
    /// A texture coordinate outside `±2^14` periods.
    UvOutOfRange {
        /// The offending vertex.
        vertex: usize,
    },
}

impl core::fmt::Display for MeshError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MeshError::IndexOutOfRange {
                triangle,
                index,
                vertex_count,
            } => write!(
                f,
                "triangle {triangle} names vertex {index}, but the mesh has {vertex_count} vertices"
            ),
            MeshError::AttributeLength => {
                f.write_str("an attribute array's length differs from the number of positions")
            }
            MeshError::PositionOutOfRange { vertex } => write!(
                f,
                "vertex {vertex} has a component beyond ±{}",
                crate::math::POSITION_LIMIT
            ),
            MeshError::TooManyVertices => {
                write!(f, "the mesh has more than {} vertices", u32::MAX)
            }
            MeshError::UvOutOfRange { vertex } => write!(
                f,
                "vertex {vertex} has a texture coordinate beyond ±{} periods",
                1u32 << crate::math::VARYING_LIMIT_BITS
            ),
        }
    }
}

impl core::error::Error for MeshError {}

/// One vertex's attributes as the vertex shader sees them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VertexAttributes {
    /// Model-space position.
    pub position: Vec3,
    /// Per-vertex colour, if the mesh has colours.
    pub color: Option<Rgb888>,
    /// Per-vertex normal, if the mesh has normals.
    pub normal: Option<Vec3>,
    /// Per-vertex texture coordinate `[u, v]` in texture periods (`1.0` = one whole texture;
    /// `v = 0` is the first row of the image), if the mesh has them.
    pub uv: Option<[Scalar; 2]>,
}

/// A validated indexed triangle mesh over borrowed data.
///
/// ```
/// use fixel::math::Vec3;
/// use fixel::mesh::{Indices, Mesh, MeshError};
/// static POS: [Vec3; 3] = [
///     Vec3::from_bits(0, 0, 0),
///     Vec3::from_bits(1 << 16, 0, 0),
///     Vec3::from_bits(0, 1 << 16, 0),
/// ];
/// static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
/// let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
/// assert_eq!(mesh.triangle_count(), 1);
///
/// static BAD: [[u16; 3]; 1] = [[0, 1, 3]];
/// assert!(matches!(
///     Mesh::new(&POS, Indices::U16(&BAD)),
///     Err(MeshError::IndexOutOfRange { triangle: 0, index: 3, .. })
/// ));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Mesh<'a> {
    positions: &'a [Vec3],
    colors: Option<&'a [Rgb888]>,
    normals: Option<&'a [Vec3]>,
    uvs: Option<&'a [[Scalar; 2]]>,
    indices: Indices<'a>,
}

impl<'a> Mesh<'a> {
    /// Validates positions and indices (every index `< positions.len()`, every position within
    /// [`crate::math::POSITION_LIMIT`]).
    ///
    /// A `const fn`, like [`Mesh::with_colors`], [`Mesh::with_normals`] and
    /// [`Mesh::with_uvs`]: a mesh over `static` data can itself be a `static`, validated at
    /// compile time (a rejected mesh is then a compile error):
    ///
    /// ```
    /// use fixel::math::Vec3;
    /// use fixel::mesh::{Indices, Mesh};
    /// static POS: [Vec3; 3] = [
    ///     Vec3::from_bits(0, 0, 0),
    ///     Vec3::from_bits(1 << 16, 0, 0),
    ///     Vec3::from_bits(0, 1 << 16, 0),
    /// ];
    /// static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
    /// static MESH: Mesh = match Mesh::new(&POS, Indices::U16(&TRI)) {
    ///     Ok(m) => m,
    ///     Err(_) => panic!("invalid mesh"),
    /// };
    /// assert_eq!(MESH.triangle_count(), 1);
    /// ```
    pub const fn new(positions: &'a [Vec3], indices: Indices<'a>) -> Result<Self, MeshError> {
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices);
        }
        if let Some(vertex) = outside_position_limit(positions) {
            return Err(MeshError::PositionOutOfRange { vertex });
        }
        let n = positions.len();
        let mut t = 0;
        while t < indices.len() {
            let tri = match indices {
                Indices::U16(tris) => [tris[t][0] as u32, tris[t][1] as u32, tris[t][2] as u32],
                Indices::U32(tris) => tris[t],
            };
            let mut k = 0;
            while k < 3 {
                let index = tri[k];
                if index as usize >= n {
                    return Err(MeshError::IndexOutOfRange {
                        triangle: t,
                        index,
                        vertex_count: n,
                    });
                }
                k += 1;
            }
            t += 1;
        }
        Ok(Mesh {
            positions,
            colors: None,
            normals: None,
            uvs: None,
            indices,
        })
    }

    /// Adds per-vertex colours (one per position).
    pub const fn with_colors(mut self, colors: &'a [Rgb888]) -> Result<Self, MeshError> {
        if colors.len() != self.positions.len() {
            return Err(MeshError::AttributeLength);
        }
        self.colors = Some(colors);
        Ok(self)
    }

    /// Adds per-vertex normals (one per position, each within the position limit).
    pub const fn with_normals(mut self, normals: &'a [Vec3]) -> Result<Self, MeshError> {
        if normals.len() != self.positions.len() {
            return Err(MeshError::AttributeLength);
        }
        if let Some(vertex) = outside_position_limit(normals) {
            return Err(MeshError::PositionOutOfRange { vertex });
        }
        self.normals = Some(normals);
        Ok(self)
    }

    /// Adds per-vertex texture coordinates (one per position, each within
    /// `±2^`[`crate::math::VARYING_LIMIT_BITS`] periods, so that `-1000.25` is fine).
    ///
    /// ```
    /// use fixel::math::{Scalar, Vec3};
    /// use fixel::mesh::{Indices, Mesh, MeshError};
    /// static POS: [Vec3; 3] = [Vec3::from_bits(0, 0, 0), Vec3::from_bits(1 << 16, 0, 0), Vec3::from_bits(0, 1 << 16, 0)];
    /// static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
    /// static UV: [[Scalar; 2]; 3] = [[Scalar::ZERO; 2], [Scalar::ONE, Scalar::ZERO], [Scalar::ZERO, Scalar::ONE]];
    /// let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap().with_uvs(&UV).unwrap();
    /// assert_eq!(mesh.vertex(1).unwrap().uv, Some([Scalar::ONE, Scalar::ZERO]));
    /// assert_eq!(Mesh::new(&POS, Indices::U16(&TRI)).unwrap().with_uvs(&UV[..2]).unwrap_err(), MeshError::AttributeLength);
    /// ```
    pub const fn with_uvs(mut self, uvs: &'a [[Scalar; 2]]) -> Result<Self, MeshError> {
        if uvs.len() != self.positions.len() {
            return Err(MeshError::AttributeLength);
        }
        let lim = 1i32 << (16 + crate::math::VARYING_LIMIT_BITS);
        let mut vertex = 0;
        while vertex < uvs.len() {
            let (u, v) = (uvs[vertex][0].to_bits(), uvs[vertex][1].to_bits());
            if u < -lim || u > lim || v < -lim || v > lim {
                return Err(MeshError::UvOutOfRange { vertex });
            }
            vertex += 1;
        }
        self.uvs = Some(uvs);
        Ok(self)
    }

    /// Whether the mesh has vertex colours.
    pub fn has_colors(&self) -> bool {
        self.colors.is_some()
    }

    /// Whether the mesh has texture coordinates.
    pub fn has_uvs(&self) -> bool {
        self.uvs.is_some()
    }

    /// Per-vertex normals, if any.
    pub fn normals(&self) -> Option<&'a [Vec3]> {
        self.normals
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The index buffer.
    pub fn indices(&self) -> Indices<'a> {
        self.indices
    }

    /// Positions.
    pub fn positions(&self) -> &'a [Vec3] {
        self.positions
    }

    /// Triangle `i`'s vertex indices (validated to be `< vertex_count`).
    #[inline]
    pub fn triangle(&self, i: usize) -> Option<[u32; 3]> {
        self.indices.get(i)
    }

    /// Vertex `i`'s attributes.
    #[inline]
    pub fn vertex(&self, i: u32) -> Option<VertexAttributes> {
        let i = i as usize;
        Some(VertexAttributes {
            position: *self.positions.get(i)?,
            color: self.colors.and_then(|c| c.get(i).copied()),
            normal: self.normals.and_then(|n| n.get(i).copied()),
            uv: self.uvs.and_then(|n| n.get(i).copied()),
        })
    }
}

/// The first vector of `v` with a component beyond [`crate::math::POSITION_LIMIT`].
const fn outside_position_limit(v: &[Vec3]) -> Option<usize> {
    let mut i = 0;
    while i < v.len() {
        if !v[i].within_position_limit() {
            return Some(i);
        }
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::MeshError;
    use core::fmt::Write;

    fn text(e: &dyn core::error::Error) -> heapless::String<128> {
        let mut s = heapless::String::new();
        write!(s, "{e}").unwrap();
        s
    }

    #[test]
    fn error_messages() {
        let e = MeshError::IndexOutOfRange {
            triangle: 7,
            index: 12,
            vertex_count: 12,
        };
        assert_eq!(
            text(&e),
            "triangle 7 names vertex 12, but the mesh has 12 vertices"
        );
        assert_eq!(
            text(&MeshError::AttributeLength),
            "an attribute array's length differs from the number of positions"
        );
        assert_eq!(
            text(&MeshError::PositionOutOfRange { vertex: 3 }),
            "vertex 3 has a component beyond ±16384"
        );
        assert_eq!(
            text(&MeshError::TooManyVertices),
            "the mesh has more than 4294967295 vertices"
        );
        assert_eq!(
            text(&MeshError::UvOutOfRange { vertex: 2 }),
            "vertex 2 has a texture coordinate beyond ±16384 periods"
        );
    }
}
