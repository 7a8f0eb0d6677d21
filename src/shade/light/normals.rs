//! Vertex normals for meshes that have none: the normalised sum of the face normals around
//! each vertex, computed once (in `const` context for `static` meshes).
//!
//! **Input → output.** Positions (raw Q16.16) and triangles ([`Indices`]) → one Q16.16 unit
//! vector per position, written into the caller's slice; the arithmetic and its bit budget
//! are on [`vertex_normals`].

use super::model::vec_bits;
use super::unit::{face_normal, normalize};
use crate::math::Vec3;
use crate::mesh::Indices;

/// Why [`vertex_normals`] failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum NormalsError {
    /// `out` does not have one entry per position.
    LengthMismatch {
        /// Number of positions.
        positions: usize,
        /// Length of `out`.
        normals: usize,
    },
    /// Triangle `triangle` names a vertex past the end of the positions.
    IndexOutOfRange {
        /// The offending triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
    },
    /// A vertex is used by `2^24` triangles or more.
    TooManyTriangles {
        /// The vertex.
        vertex: usize,
    },
}

impl core::fmt::Display for NormalsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            NormalsError::LengthMismatch { positions, normals } => write!(
                f,
                "{normals} normals for {positions} positions: one per position is needed"
            ),
            NormalsError::IndexOutOfRange { triangle, index } => {
                write!(
                    f,
                    "triangle {triangle} names vertex {index}, past the positions"
                )
            }
            NormalsError::TooManyTriangles { vertex } => {
                write!(f, "vertex {vertex} is used by 2^24 triangles or more")
            }
        }
    }
}

impl core::error::Error for NormalsError {}

/// Triangle `t`'s indices (the caller checks `t` against the length).
const fn tri(indices: &Indices<'_>, t: usize) -> [u32; 3] {
    match indices {
        Indices::U16(s) => [s[t][0] as u32, s[t][1] as u32, s[t][2] as u32],
        Indices::U32(s) => s[t],
    }
}

const fn tri_count(indices: &Indices<'_>) -> usize {
    match indices {
        Indices::U16(s) => s.len(),
        Indices::U32(s) => s.len(),
    }
}

/// Vertex normals for a mesh without them: each vertex gets the normalised sum of the unit
/// normals ([`face_normal`]) of the triangles that use it, each triangle counted once (not
/// weighted by area or angle; degenerate triangles add nothing; a vertex no triangle uses gets
/// the zero vector). Computed once into `out`, one entry per position, as Q16.16 unit vectors.
/// A `const fn`, so normals of `static` meshes can be computed at compile time.
///
/// **Arithmetic.** Pass 1 counts each vertex's triangles into `out` and validates the indices;
/// with `b` the bits of the largest count (`< 2^24`), pass 2 adds the Q2.30 face normals
/// rounded to Q(30 - b): a sum of fewer than `2^b` terms of magnitude `<= 2^(30 - b)` stays below
/// `2^30`, so it cannot overflow the `i32` components of `out`. Pass 3 normalises each sum and
/// rounds it to Q16.16: every component is within 1 raw unit of the exact normalised sum of the
/// exact unit face normals (tested on a tetrahedron, a cube and a grid).
///
/// ```
/// use fixel::shade::light::vertex_normals;
/// use fixel::math::Vec3;
/// use fixel::mesh::Indices;
/// const O: i32 = 1 << 16;
/// static POS: [Vec3; 4] = [Vec3::from_bits(O, O, O), Vec3::from_bits(O, -O, -O), Vec3::from_bits(-O, O, -O), Vec3::from_bits(-O, -O, O)];
/// static TRI: [[u16; 3]; 4] = [[0, 2, 3], [0, 3, 1], [0, 1, 2], [1, 3, 2]];
/// // At compile time:
/// static NORMALS: [Vec3; 4] = {
///     let mut n = [Vec3::from_bits(0, 0, 0); 4];
///     match vertex_normals(&POS, Indices::U16(&TRI), &mut n) {
///         Ok(()) => n,
///         Err(_) => panic!("bad mesh"),
///     }
/// };
/// let k = 37837; // 65536 / sqrt(3), rounded: the normals point away from the centre
/// assert_eq!(NORMALS[0], Vec3::from_bits(k, k, k));
/// assert_eq!(NORMALS[3], Vec3::from_bits(-k, -k, k));
/// let mut short = [Vec3::default(); 3];
/// assert!(vertex_normals(&POS, Indices::U16(&TRI), &mut short).is_err());
/// ```
pub const fn vertex_normals(
    positions: &[Vec3],
    indices: Indices<'_>,
    out: &mut [Vec3],
) -> Result<(), NormalsError> {
    let n = positions.len();
    if out.len() != n {
        return Err(NormalsError::LengthMismatch {
            positions: n,
            normals: out.len(),
        });
    }
    let zero = Vec3::from_bits(0, 0, 0);
    let mut i = 0;
    while i < n {
        out[i] = zero;
        i += 1;
    }
    // Pass 1: validate, count the triangles of each vertex (in x).
    let t_len = tri_count(&indices);
    let mut t = 0;
    let mut max = 0i32;
    while t < t_len {
        let idx = tri(&indices, t);
        let mut k = 0;
        while k < 3 {
            let v = idx[k] as usize;
            if v >= n {
                return Err(NormalsError::IndexOutOfRange {
                    triangle: t,
                    index: idx[k],
                });
            }
            let c = out[v].x.to_bits() + 1;
            if c >= 1 << 24 {
                return Err(NormalsError::TooManyTriangles { vertex: v });
            }
            if c > max {
                max = c;
            }
            out[v] = Vec3::from_bits(c, 0, 0);
            k += 1;
        }
        t += 1;
    }
    let b = 32 - max.leading_zeros(); // max < 2^b, b <= 24
    i = 0;
    while i < n {
        out[i] = zero;
        i += 1;
    }
    // Pass 2: sums of the face normals in Q(30 - b).
    let half = if b == 0 { 0 } else { 1i32 << (b - 1) };
    t = 0;
    while t < t_len {
        let idx = tri(&indices, t);
        let p = [
            vec_bits(positions[idx[0] as usize]),
            vec_bits(positions[idx[1] as usize]),
            vec_bits(positions[idx[2] as usize]),
        ];
        let f = face_normal(p[0], p[1], p[2]).to_bits();
        // |f| <= 2^30, so the rounded term is <= 2^(30 - b) in magnitude.
        let c = [(f[0] + half) >> b, (f[1] + half) >> b, (f[2] + half) >> b];
        let mut k = 0;
        while k < 3 {
            let v = idx[k] as usize;
            let s = vec_bits(out[v]);
            // Fewer than 2^b terms of at most 2^(30 - b): below 2^30 (see the docs).
            out[v] = Vec3::from_bits(
                s[0].wrapping_add(c[0]),
                s[1].wrapping_add(c[1]),
                s[2].wrapping_add(c[2]),
            );
            k += 1;
        }
        t += 1;
    }
    // Pass 3: normalise.
    i = 0;
    while i < n {
        out[i] = normalize(vec_bits(out[i])).to_vec3();
        i += 1;
    }
    Ok(())
}
