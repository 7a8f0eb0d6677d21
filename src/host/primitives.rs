//! Built-in primitive meshes, generated on the host into owned buffers: cube, UV sphere,
//! torus, subdivided plane and single quad, each with normals (and texture coordinates where
//! they can be right), counter-clockwise seen from outside (from the front).
//!
//! **Input:** a shape's parameters in `f64` (validated: finite, positive sizes, segment
//! counts within [`MAX_SEGMENTS`], every vertex within [`POSITION_LIMIT`]). **Output:** a
//! [`PrimitiveMesh`] whose [`PrimitiveMesh::mesh`] is a borrowed [`Mesh`].
//!
//! # Bits
//!
//! Every coordinate is computed in IEEE `f64` with basic operations and the const
//! trigonometry of [`crate::scenes`], then rounded once to Q16.16 (round half away from zero),
//! exactly as the `const` generators of the benchmark scenes do. The formulas are the same
//! ones, in the same order, so that a scene file describing S1 or S3 gets the same vertex
//! bits as the Rust scenes (tested against their `static`s). The shape's `center` is added in
//! `f64` before that one rounding (it is baked into the vertices, not a model matrix).
//!
//! | shape | vertices | triangles | normals | uvs |
//! |---|---:|---:|---|---|
//! | [`Cube`] | 24 | 12 | per face | `0..1` per face, upright from outside |
//! | [`Sphere`], shared seam | `2 + (stacks-1)·slices` | `2·slices + 2·(stacks-2)·slices` | radial | none (a shared seam cannot carry them) |
//! | [`Sphere`], split seam | `(stacks-1)·(slices+1) + 2·slices` | same | radial | `u` around (left to right seen from outside), `v` from the north pole |
//! | [`Torus`], shared seams | `ring·tube` | `2·ring·tube` | radial from the tube | none |
//! | [`Torus`], split seams | `(ring+1)·(tube+1)` | same | radial from the tube | `u` around the ring, `v` around the tube |
//! | [`Plane`] | `(nx+1)·(nz+1)` | `2·nx·nz` | `+y` | `0..repeat`, `v` growing with `z` |
//! | [`Quad`] | 4 | 2 | `facing` | `0..1`, `v = 0` at the top |
//!
//! The shared-seam sphere is the S1 sphere (and, at radius 0.5, the S3 mirror ball); the
//! shared-seam torus is the S3 torus; the plane is the S3 floor; the quad is the S3 pane.

use crate::math::{Scalar, Vec3, POSITION_LIMIT};
use crate::mesh::{Indices, Mesh, MeshError};
use crate::scenes::{q16, sin_cos_f64};
use embedded_graphics_core::pixelcolor::Rgb888;
use std::fmt;
use std::vec::Vec;

/// Most segments along one direction of a sphere, torus or plane (a 1024x1024 sphere has
/// about a million vertices).
pub const MAX_SEGMENTS: u32 = 1024;

/// Why a primitive could not be generated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PrimitiveError {
    /// A size is NaN, infinite, zero or negative.
    BadSize {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A segment count is outside `min..=`[`MAX_SEGMENTS`].
    Segments {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: u32,
        /// The smallest admitted.
        min: u32,
    },
    /// A centre or facing component is NaN or infinite, or the facing vector is zero.
    BadVector {
        /// Which parameter.
        what: &'static str,
    },
    /// Some vertex would lie beyond [`POSITION_LIMIT`].
    OutOfRange,
}

impl fmt::Display for PrimitiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrimitiveError::BadSize { what, value } => {
                write!(f, "{what} is {value}, it must be a finite number above 0")
            }
            PrimitiveError::Segments { what, value, min } => {
                write!(f, "{what} is {value}, it must be in {min}..={MAX_SEGMENTS}")
            }
            PrimitiveError::BadVector { what } => {
                write!(f, "{what} must be finite (and not zero for a direction)")
            }
            PrimitiveError::OutOfRange => write!(
                f,
                "the shape reaches beyond ±{POSITION_LIMIT}, the largest coordinate a mesh admits"
            ),
        }
    }
}

impl std::error::Error for PrimitiveError {}

/// An owned mesh made by a generator: positions, normals, optional uvs and colours, `u32`
/// triangles. Invariant (kept by the generators): every index names a vertex, every
/// attribute array has one entry per position, every value is within the mesh limits, so
/// [`PrimitiveMesh::mesh`] does not fail.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrimitiveMesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Option<Vec<[Scalar; 2]>>,
    colors: Option<Vec<Rgb888>>,
    indices: Vec<[u32; 3]>,
}

impl PrimitiveMesh {
    /// The borrowed, renderable mesh over this data.
    pub fn mesh(&self) -> Result<Mesh<'_>, MeshError> {
        let mut mesh =
            Mesh::new(&self.positions, Indices::U32(&self.indices))?.with_normals(&self.normals)?;
        if let Some(uvs) = &self.uvs {
            mesh = mesh.with_uvs(uvs)?;
        }
        if let Some(colors) = &self.colors {
            mesh = mesh.with_colors(colors)?;
        }
        Ok(mesh)
    }

    /// Adds per-vertex colours `normal·0.5 + 0.5`, each channel `round(255·c)` (S1's
    /// `gouraud` colours: for the unit sphere they equal [`crate::scenes::SPHERE_COLORS`]).
    pub fn with_normal_colors(mut self) -> Self {
        let channel = |raw: Scalar| {
            let n = raw.to_bits() as f64 / 65536.0;
            ((n * 0.5 + 0.5) * 255.0 + 0.5).clamp(0.0, 255.0) as u8
        };
        self.colors = Some(
            self.normals
                .iter()
                .map(|n| Rgb888::new(channel(n.x), channel(n.y), channel(n.z)))
                .collect(),
        );
        self
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Per-vertex normals (unit length up to the Q16.16 rounding).
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// Per-vertex texture coordinates, when the shape has them.
    pub fn uvs(&self) -> Option<&[[Scalar; 2]]> {
        self.uvs.as_deref()
    }

    /// Per-vertex colours, after [`PrimitiveMesh::with_normal_colors`].
    pub fn colors(&self) -> Option<&[Rgb888]> {
        self.colors.as_deref()
    }

    /// Triangles, counter-clockwise from the front.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }
}

fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::from_bits(q16(p[0]), q16(p[1]), q16(p[2]))
}

fn uv(u: f64, v: f64) -> [Scalar; 2] {
    [Scalar::from_bits(q16(u)), Scalar::from_bits(q16(v))]
}

fn size(what: &'static str, value: f64) -> Result<f64, PrimitiveError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PrimitiveError::BadSize { what, value })
    }
}

fn segments(what: &'static str, value: u32, min: u32) -> Result<usize, PrimitiveError> {
    if (min..=MAX_SEGMENTS).contains(&value) {
        Ok(value as usize)
    } else {
        Err(PrimitiveError::Segments { what, value, min })
    }
}

/// Checks `center` and that `center ± extent` stays inside the position limit (with a margin
/// for rounding), so that no coordinate can saturate in the Q16.16 rounding.
fn placed(center: [f64; 3], extent: f64) -> Result<[f64; 3], PrimitiveError> {
    if center.iter().any(|c| !c.is_finite()) {
        return Err(PrimitiveError::BadVector { what: "center" });
    }
    let limit = POSITION_LIMIT as f64 - 1.0;
    if !extent.is_finite() || center.iter().any(|c| c.abs() + extent > limit) {
        return Err(PrimitiveError::OutOfRange);
    }
    Ok(center)
}

fn angle(k: usize, n: usize) -> (f64, f64) {
    sin_cos_f64(2.0 * core::f64::consts::PI * k as f64 / n as f64)
}

/// An axis-aligned cube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cube {
    /// Edge length.
    pub size: f64,
    /// Centre.
    pub center: [f64; 3],
}

impl Default for Cube {
    fn default() -> Self {
        Cube {
            size: 1.0,
            center: [0.0; 3],
        }
    }
}

impl Cube {
    /// Four vertices per face (faces `+x, -x, +y, -y, +z, -z`, corners bottom-left,
    /// bottom-right, top-right, top-left seen from outside), two triangles per face.
    ///
    /// ```
    /// use fixel::host::primitives::Cube;
    /// let cube = Cube { size: 2.0, center: [0.0; 3] }.build().unwrap();
    /// assert_eq!((cube.positions().len(), cube.indices().len()), (24, 12));
    /// assert!(Cube { size: 0.0, center: [0.0; 3] }.build().is_err());
    /// ```
    pub fn build(&self) -> Result<PrimitiveMesh, PrimitiveError> {
        let h = size("size", self.size)? * 0.5;
        let c = placed(self.center, h * 1.75)?;
        // (normal, right, up) seen from outside; right × up = normal.
        const FACES: [[[f64; 3]; 3]; 6] = [
            [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
            [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
            [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        ];
        const CORNERS: [(f64, f64, [f64; 2]); 4] = [
            (-1.0, -1.0, [0.0, 1.0]),
            (1.0, -1.0, [1.0, 1.0]),
            (1.0, 1.0, [1.0, 0.0]),
            (-1.0, 1.0, [0.0, 0.0]),
        ];
        let mut m = PrimitiveMesh {
            positions: Vec::with_capacity(24),
            normals: Vec::with_capacity(24),
            uvs: Some(Vec::with_capacity(24)),
            colors: None,
            indices: Vec::with_capacity(12),
        };
        for (f, [n, r, u]) in FACES.iter().enumerate() {
            for (a, b, t) in CORNERS {
                let p: [f64; 3] = core::array::from_fn(|k| c[k] + h * (n[k] + a * r[k] + b * u[k]));
                m.positions.push(v3(p));
                m.normals.push(v3(*n));
                if let Some(uvs) = &mut m.uvs {
                    uvs.push(uv(t[0], t[1]));
                }
            }
            let base = 4 * f as u32;
            m.indices.push([base, base + 1, base + 2]);
            m.indices.push([base, base + 2, base + 3]);
        }
        Ok(m)
    }
}

/// A UV sphere: rings at polar angles `π·i/stacks`, vertices at azimuths `2π·j/slices`,
/// position `center + radius·(sin θ cos φ, cos θ, sin θ sin φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Radius.
    pub radius: f64,
    /// Latitude bands (at least 2).
    pub stacks: u32,
    /// Longitude segments (at least 3).
    pub slices: u32,
    /// Centre.
    pub center: [f64; 3],
    /// Split the seam (`φ = 0`) and the poles into separate vertices so that the sphere can
    /// carry texture coordinates. `false` gives the S1 topology (shared poles and seam).
    pub seam: bool,
}

impl Default for Sphere {
    fn default() -> Self {
        Sphere {
            radius: 1.0,
            stacks: 32,
            slices: 32,
            center: [0.0; 3],
            seam: false,
        }
    }
}

impl Sphere {
    /// Generates the sphere (see [`Sphere`] and the module table).
    ///
    /// ```
    /// use fixel::host::primitives::Sphere;
    /// let s1 = Sphere::default().build().unwrap();
    /// assert_eq!(s1.positions(), &fixel::scenes::SPHERE_POSITIONS[..]);
    /// let textured = Sphere { seam: true, ..Sphere::default() }.build().unwrap();
    /// assert_eq!(textured.positions().len(), 31 * 33 + 2 * 32);
    /// ```
    pub fn build(&self) -> Result<PrimitiveMesh, PrimitiveError> {
        let r = size("radius", self.radius)?;
        let stacks = segments("stacks", self.stacks, 2)?;
        let slices = segments("slices", self.slices, 3)?;
        let c = placed(self.center, r)?;
        // The S1 / S3 formula: `c + radius·sin θ·cos φ` (products left to right), rounded once.
        let point = |st: f64, ct: f64, sp: f64, cp: f64| {
            (
                v3([c[0] + r * st * cp, c[1] + r * ct, c[2] + r * st * sp]),
                v3([st * cp, ct, st * sp]),
            )
        };
        let ring_count = stacks - 1;
        let per_ring = if self.seam { slices + 1 } else { slices };
        let poles = if self.seam { slices } else { 1 };
        let vertices = ring_count * per_ring + 2 * poles;
        let mut m = PrimitiveMesh {
            positions: Vec::with_capacity(vertices),
            normals: Vec::with_capacity(vertices),
            uvs: self.seam.then(|| Vec::with_capacity(vertices)),
            colors: None,
            indices: Vec::with_capacity(2 * slices * (stacks - 1)),
        };
        // `u` runs left to right seen from outside, which is against `φ`.
        let u_of = |j: f64| 1.0 - j / slices as f64;
        for j in 0..poles {
            let p = (v3([c[0], c[1] + r, c[2]]), v3([0.0, 1.0, 0.0]));
            push_vertex(&mut m, p, (u_of(j as f64 + 0.5), 0.0));
        }
        let ring_base = m.positions.len();
        for i in 1..stacks {
            let (st, ct) = sin_cos_f64(core::f64::consts::PI * i as f64 / stacks as f64);
            for j in 0..per_ring {
                let (sp, cp) = angle(j % slices, slices);
                push_vertex(
                    &mut m,
                    point(st, ct, sp, cp),
                    (u_of(j as f64), i as f64 / stacks as f64),
                );
            }
        }
        let south_base = m.positions.len();
        for j in 0..poles {
            let p = (v3([c[0], c[1] - r, c[2]]), v3([0.0, -1.0, 0.0]));
            push_vertex(&mut m, p, (u_of(j as f64 + 0.5), 1.0));
        }
        let ring = |i: usize, j: usize| {
            let j = if self.seam { j } else { j % slices };
            (ring_base + (i - 1) * per_ring + j) as u32
        };
        let pole = |base: usize, j: usize| (base + if self.seam { j } else { 0 }) as u32;
        for j in 0..slices {
            m.indices.push([pole(0, j), ring(1, j + 1), ring(1, j)]);
        }
        for i in 1..stacks - 1 {
            for j in 0..slices {
                let (u0, u1, l0, l1) = (
                    ring(i, j),
                    ring(i, j + 1),
                    ring(i + 1, j),
                    ring(i + 1, j + 1),
                );
                m.indices.push([u0, u1, l0]);
                m.indices.push([u1, l1, l0]);
            }
        }
        for j in 0..slices {
            m.indices.push([
                ring(stacks - 1, j),
                ring(stacks - 1, j + 1),
                pole(south_base, j),
            ]);
        }
        Ok(m)
    }
}

/// A torus with its ring in the `xz`-plane: vertex `(i, j)` at `φ = 2π·i/ring_segments`
/// around the ring and `θ = 2π·j/tube_segments` around the tube, position
/// `center + ((R + r cos θ) cos φ, r sin θ, (R + r cos θ) sin φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Ring radius `R` (centre of the tube), larger than `minor`.
    pub major: f64,
    /// Tube radius `r`.
    pub minor: f64,
    /// Segments around the ring (at least 3).
    pub ring_segments: u32,
    /// Segments around the tube (at least 3).
    pub tube_segments: u32,
    /// Centre.
    pub center: [f64; 3],
    /// Split both seams so that the torus can carry texture coordinates (`false`: the S3
    /// topology).
    pub seam: bool,
}

impl Default for Torus {
    fn default() -> Self {
        Torus {
            major: 0.6,
            minor: 0.25,
            ring_segments: 48,
            tube_segments: 24,
            center: [0.0; 3],
            seam: false,
        }
    }
}

impl Torus {
    /// Generates the torus (see [`Torus`] and the module table).
    ///
    /// ```
    /// use fixel::host::primitives::Torus;
    /// let t = Torus { center: [-0.4, -0.35, 0.0], ..Torus::default() }.build().unwrap();
    /// assert_eq!(t.positions(), &fixel::scenes::s3::TORUS_POSITIONS[..]);
    /// ```
    pub fn build(&self) -> Result<PrimitiveMesh, PrimitiveError> {
        let big = size("major radius", self.major)?;
        let small = size("minor radius", self.minor)?;
        if small >= big {
            return Err(PrimitiveError::BadSize {
                what: "minor radius (not below the major radius)",
                value: small,
            });
        }
        let ring = segments("ring segments", self.ring_segments, 3)?;
        let tube = segments("tube segments", self.tube_segments, 3)?;
        let c = placed(self.center, big + small)?;
        let (ni, nj) = if self.seam {
            (ring + 1, tube + 1)
        } else {
            (ring, tube)
        };
        let mut m = PrimitiveMesh {
            positions: Vec::with_capacity(ni * nj),
            normals: Vec::with_capacity(ni * nj),
            uvs: self.seam.then(|| Vec::with_capacity(ni * nj)),
            colors: None,
            indices: Vec::with_capacity(2 * ring * tube),
        };
        for i in 0..ni {
            let (sp, cp) = angle(i % ring, ring);
            for j in 0..nj {
                let (st, ct) = angle(j % tube, tube);
                let radial = big + small * ct;
                m.positions.push(v3([
                    c[0] + radial * cp,
                    c[1] + small * st,
                    c[2] + radial * sp,
                ]));
                m.normals.push(v3([ct * cp, st, ct * sp]));
                if let Some(uvs) = &mut m.uvs {
                    // `u` against `φ` (left to right seen from outside), `v` down the
                    // outside of the tube.
                    uvs.push(uv(
                        1.0 - i as f64 / ring as f64,
                        1.0 - j as f64 / tube as f64,
                    ));
                }
            }
        }
        let at = |i: usize, j: usize| {
            let (i, j) = if self.seam {
                (i, j)
            } else {
                (i % ring, j % tube)
            };
            (i * nj + j) as u32
        };
        for i in 0..ring {
            for j in 0..tube {
                // Counter-clockwise from outside: (i, j) -> (i, j + 1) -> (i + 1, j).
                m.indices.push([at(i, j), at(i, j + 1), at(i + 1, j)]);
                m.indices
                    .push([at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
            }
        }
        Ok(m)
    }
}

/// A plane in `xz` facing `+y`, subdivided into a grid: vertex `(i, k)` (index
/// `k·(nx + 1) + i`) at `center + (-w/2 + (w/nx)·i, 0, -d/2 + (d/nz)·k)`, uv
/// `((repeat_u/nx)·i, (repeat_v/nz)·k)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Extent `[w, d]` along `x` and `z`.
    pub size: [f64; 2],
    /// Cells `[nx, nz]` along `x` and `z` (at least 1).
    pub subdivisions: [u32; 2],
    /// Texture periods across `[u, v]`.
    pub uv_repeat: [f64; 2],
    /// Centre.
    pub center: [f64; 3],
}

impl Default for Plane {
    fn default() -> Self {
        Plane {
            size: [1.0, 1.0],
            subdivisions: [1, 1],
            uv_repeat: [1.0, 1.0],
            center: [0.0; 3],
        }
    }
}

impl Plane {
    /// Generates the plane (see [`Plane`]).
    ///
    /// ```
    /// use fixel::host::primitives::Plane;
    /// let floor = Plane { size: [6.0; 2], subdivisions: [8; 2], uv_repeat: [4.0; 2], center: [0.0, -1.0, 0.0] };
    /// let m = floor.build().unwrap();
    /// assert_eq!(m.positions(), &fixel::scenes::s3::FLOOR_POSITIONS[..]);
    /// assert_eq!(m.uvs().unwrap(), &fixel::scenes::s3::FLOOR_UVS[..]);
    /// ```
    pub fn build(&self) -> Result<PrimitiveMesh, PrimitiveError> {
        let w = size("width", self.size[0])?;
        let d = size("depth", self.size[1])?;
        let nx = segments("subdivisions along x", self.subdivisions[0], 1)?;
        let nz = segments("subdivisions along z", self.subdivisions[1], 1)?;
        let [ru, rv] = self.uv_repeat;
        for r in [ru, rv] {
            if !r.is_finite() || r.abs() > 16000.0 {
                return Err(PrimitiveError::BadSize {
                    what: "uv repeat",
                    value: r,
                });
            }
        }
        let c = placed(self.center, w.max(d))?;
        let (sx, sz, su, sv) = (w / nx as f64, d / nz as f64, ru / nx as f64, rv / nz as f64);
        let count = (nx + 1) * (nz + 1);
        let mut m = PrimitiveMesh {
            positions: Vec::with_capacity(count),
            normals: vec_of(count, v3([0.0, 1.0, 0.0])),
            uvs: Some(Vec::with_capacity(count)),
            colors: None,
            indices: Vec::with_capacity(2 * nx * nz),
        };
        for k in 0..=nz {
            for i in 0..=nx {
                m.positions.push(v3([
                    c[0] + (-w * 0.5 + sx * i as f64),
                    c[1],
                    c[2] + (-d * 0.5 + sz * k as f64),
                ]));
                if let Some(uvs) = &mut m.uvs {
                    uvs.push(uv(su * i as f64, sv * k as f64));
                }
            }
        }
        let row = (nx + 1) as u32;
        for k in 0..nz as u32 {
            for i in 0..nx as u32 {
                let a = k * row + i;
                let (b, c, d) = (a + row, a + 1, a + row + 1);
                // Counter-clockwise seen from +y: (x, z) -> (x, z + 1) -> (x + 1, z).
                m.indices.push([a, b, c]);
                m.indices.push([b, d, c]);
            }
        }
        Ok(m)
    }
}

/// Appends one vertex; the uv is kept only when the mesh carries uvs.
fn push_vertex(m: &mut PrimitiveMesh, (p, n): (Vec3, Vec3), (u, v): (f64, f64)) {
    m.positions.push(p);
    m.normals.push(n);
    if let Some(uvs) = &mut m.uvs {
        uvs.push(uv(u, v));
    }
}

fn vec_of<T: Clone>(n: usize, v: T) -> Vec<T> {
    std::vec![v; n]
}

/// One rectangle facing `facing`: corners bottom-left, bottom-right, top-right, top-left
/// seen from the front, triangles `(0, 1, 2), (0, 2, 3)`, uv `0..1` with `v = 0` at the top.
///
/// Its axes: `right = normalize(+y × n)` and `up = n × right` (for a horizontal `n` these
/// are `(n.z, 0, -n.x)` and exactly `+y`); for `n` along `±y`, `right = +x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quad {
    /// Width and height.
    pub size: [f64; 2],
    /// The direction the front faces (normalised here).
    pub facing: [f64; 3],
    /// Centre.
    pub center: [f64; 3],
}

impl Default for Quad {
    fn default() -> Self {
        Quad {
            size: [1.0, 1.0],
            facing: [0.0, 0.0, 1.0],
            center: [0.0; 3],
        }
    }
}

impl Quad {
    /// Generates the quad (see [`Quad`]).
    ///
    /// ```
    /// use fixel::host::primitives::Quad;
    /// let pane = Quad { size: [1.0; 2], facing: [1.3, 0.0, 2.6], center: [-1.3, -0.5, 0.9] };
    /// let m = pane.build().unwrap();
    /// assert_eq!(m.positions(), &fixel::scenes::s3::PANE_POSITIONS[..]);
    /// ```
    pub fn build(&self) -> Result<PrimitiveMesh, PrimitiveError> {
        let hw = size("width", self.size[0])? * 0.5;
        let hh = size("height", self.size[1])? * 0.5;
        let f = self.facing;
        let len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if !len.is_finite() || len == 0.0 {
            return Err(PrimitiveError::BadVector { what: "facing" });
        }
        let n = [f[0] / len, f[1] / len, f[2] / len];
        let (right, up) = if n[1] == 0.0 {
            // Horizontal normal: right = (n.z, 0, -n.x) is already unit, up is +y exactly.
            ([n[2], 0.0, -n[0]], [0.0, 1.0, 0.0])
        } else {
            let h = (n[0] * n[0] + n[2] * n[2]).sqrt();
            let r = if h < 1e-9 {
                [1.0, 0.0, 0.0]
            } else {
                [n[2] / h, 0.0, -n[0] / h]
            };
            let u = [
                n[1] * r[2] - n[2] * r[1],
                n[2] * r[0] - n[0] * r[2],
                n[0] * r[1] - n[1] * r[0],
            ];
            (r, u)
        };
        let c = placed(self.center, hw.max(hh) * 1.5)?;
        let corners = [
            (-hw, -hh, [0.0, 1.0]),
            (hw, -hh, [1.0, 1.0]),
            (hw, hh, [1.0, 0.0]),
            (-hw, hh, [0.0, 0.0]),
        ];
        let mut m = PrimitiveMesh {
            positions: Vec::with_capacity(4),
            normals: vec_of(4, v3(n)),
            uvs: Some(Vec::with_capacity(4)),
            colors: None,
            indices: std::vec![[0, 1, 2], [0, 2, 3]],
        };
        for (a, b, t) in corners {
            m.positions.push(v3(core::array::from_fn(|k| {
                c[k] + (a * right[k] + b * up[k])
            })));
            if let Some(uvs) = &mut m.uvs {
                uvs.push(uv(t[0], t[1]));
            }
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes::{s3, SPHERE_COLORS, SPHERE_INDICES, SPHERE_POSITIONS};
    use std::string::ToString;

    fn f(v: Vec3) -> [f64; 3] {
        [v.x, v.y, v.z].map(|c| c.to_num::<f64>())
    }

    fn widen<T: Copy + Into<u32>>(idx: &[[T; 3]]) -> Vec<[u32; 3]> {
        idx.iter().map(|t| t.map(Into::into)).collect()
    }

    /// Every triangle is counter-clockwise seen from the side its vertex normals point to,
    /// and has a non-zero area; every index names a vertex. Returns the smallest
    /// `(b - a) × (c - a) · n̄`.
    fn check_orientation(m: &PrimitiveMesh) -> f64 {
        let mut least = f64::INFINITY;
        for (t, tri) in m.indices().iter().enumerate() {
            assert!(tri.iter().all(|&i| (i as usize) < m.positions().len()));
            let [a, b, c] = tri.map(|i| f(m.positions()[i as usize]));
            let n = tri.iter().fold([0.0; 3], |s, &i| {
                let n = f(m.normals()[i as usize]);
                [s[0] + n[0], s[1] + n[1], s[2] + n[2]]
            });
            let (u, v) = (
                [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
                [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
            );
            let x = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let d = x[0] * n[0] + x[1] * n[1] + x[2] * n[2];
            assert!(d > 0.0, "triangle {t} {tri:?}: {d}");
            least = least.min(d);
        }
        m.mesh().unwrap();
        least
    }

    #[test]
    fn s1_sphere_is_bit_identical() {
        let m = Sphere::default().build().unwrap().with_normal_colors();
        assert_eq!(m.positions(), &SPHERE_POSITIONS[..]);
        assert_eq!(m.indices(), &widen(&SPHERE_INDICES)[..]);
        assert_eq!(m.colors().unwrap(), &SPHERE_COLORS[..]);
        assert_eq!(m.normals(), &SPHERE_POSITIONS[..]);
        assert_eq!(m.uvs(), None);
        check_orientation(&m);
    }

    #[test]
    fn s3_meshes_are_bit_identical() {
        let torus = Torus {
            center: [-0.4, -0.35, 0.0],
            ..Torus::default()
        }
        .build()
        .unwrap();
        assert_eq!(torus.positions(), &s3::TORUS_POSITIONS[..]);
        assert_eq!(torus.normals(), &s3::TORUS_NORMALS[..]);
        assert_eq!(torus.indices(), &widen(&s3::TORUS_INDICES)[..]);
        let floor = Plane {
            size: [6.0; 2],
            subdivisions: [8; 2],
            uv_repeat: [4.0; 2],
            center: [0.0, -1.0, 0.0],
        }
        .build()
        .unwrap();
        assert_eq!(floor.positions(), &s3::FLOOR_POSITIONS[..]);
        assert_eq!(floor.normals(), &s3::FLOOR_NORMALS[..]);
        assert_eq!(floor.uvs().unwrap(), &s3::FLOOR_UVS[..]);
        assert_eq!(floor.indices(), &widen(&s3::FLOOR_INDICES)[..]);
        let pane = Quad {
            size: [1.0; 2],
            facing: [1.3, 0.0, 2.6],
            center: [-1.3, -0.5, 0.9],
        }
        .build()
        .unwrap();
        assert_eq!(pane.positions(), &s3::PANE_POSITIONS[..]);
        assert_eq!(pane.normals(), &s3::PANE_NORMALS[..]);
        assert_eq!(pane.uvs().unwrap(), &s3::PANE_UVS[..]);
        assert_eq!(pane.indices(), &widen(&s3::PANE_INDICES)[..]);
        let ball = Sphere {
            radius: 0.5,
            stacks: 24,
            slices: 24,
            center: [1.0, -0.5, -0.3],
            seam: false,
        }
        .build()
        .unwrap();
        assert_eq!(ball.normals(), &s3::BALL_NORMALS[..]);
        assert_eq!(ball.indices(), &widen(&s3::BALL_INDICES)[..]);
        let off: Vec<usize> = (0..s3::BALL_VERTICES)
            .filter(|&i| ball.positions()[i] != s3::BALL_POSITIONS[i])
            .collect();
        assert!(
            off.is_empty(),
            "{} ball vertices differ from s3::BALL_POSITIONS, first {:?}: {:?} vs {:?}",
            off.len(),
            off.first(),
            off.first().map(|&i| ball.positions()[i]),
            off.first().map(|&i| s3::BALL_POSITIONS[i]),
        );
    }

    #[test]
    fn counts_match_the_table() {
        for (stacks, slices) in [(2, 3), (3, 4), (7, 5), (32, 32)] {
            for seam in [false, true] {
                let s = Sphere {
                    stacks,
                    slices,
                    seam,
                    ..Sphere::default()
                };
                let m = s.build().unwrap();
                let (st, sl) = (stacks as usize, slices as usize);
                let v = if seam {
                    (st - 1) * (sl + 1) + 2 * sl
                } else {
                    2 + (st - 1) * sl
                };
                assert_eq!(m.positions().len(), v, "{s:?}");
                assert_eq!(m.indices().len(), 2 * sl + 2 * (st - 2) * sl, "{s:?}");
                assert_eq!(m.uvs().map(|u| u.len()), seam.then_some(v));
                check_orientation(&m);
            }
        }
        for (ring, tube) in [(3, 3), (48, 24), (5, 9)] {
            for seam in [false, true] {
                let t = Torus {
                    ring_segments: ring,
                    tube_segments: tube,
                    seam,
                    ..Torus::default()
                };
                let m = t.build().unwrap();
                let (r, u) = (ring as usize, tube as usize);
                let v = if seam { (r + 1) * (u + 1) } else { r * u };
                assert_eq!(m.positions().len(), v);
                assert_eq!(m.indices().len(), 2 * r * u);
                check_orientation(&m);
            }
        }
        for sub in [[1, 1], [3, 2], [8, 8]] {
            let m = Plane {
                subdivisions: sub,
                ..Plane::default()
            }
            .build()
            .unwrap();
            let (a, b) = (sub[0] as usize, sub[1] as usize);
            assert_eq!(m.positions().len(), (a + 1) * (b + 1));
            assert_eq!(m.indices().len(), 2 * a * b);
            check_orientation(&m);
        }
        let cube = Cube::default().build().unwrap();
        assert_eq!((cube.positions().len(), cube.indices().len()), (24, 12));
        // Unit squares: 2·area = 1 per triangle, times the sum of three unit normals.
        assert_eq!(check_orientation(&cube), 3.0);
        for facing in [
            [0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [0.0, -2.0, 0.0],
            [1.0, 1.0, 1.0],
            [-3.0, 0.0, 0.0],
        ] {
            let q = Quad {
                facing,
                ..Quad::default()
            }
            .build()
            .unwrap();
            // Unit square: 2·area · 3 normals is 3 within the Q16.16 rounding.
            assert!((check_orientation(&q) - 3.0).abs() < 1e-3, "{facing:?}");
        }
    }

    #[test]
    fn cube_faces_point_outwards_with_upright_uvs() {
        let m = Cube {
            size: 2.0,
            center: [1.0, 2.0, 3.0],
        }
        .build()
        .unwrap();
        for face in 0..6 {
            let n = f(m.normals()[4 * face]);
            // Every corner of the face lies at centre + normal (the face plane).
            for k in 0..4 {
                let p = f(m.positions()[4 * face + k]);
                let d = (p[0] - 1.0) * n[0] + (p[1] - 2.0) * n[1] + (p[2] - 3.0) * n[2];
                assert_eq!(d, 1.0, "face {face}");
            }
            let uvs = &m.uvs().unwrap()[4 * face..4 * face + 4];
            let one = Scalar::ONE;
            assert_eq!(
                uvs,
                &[
                    [Scalar::ZERO, one],
                    [one, one],
                    [one, Scalar::ZERO],
                    [Scalar::ZERO; 2]
                ]
            );
        }
    }

    #[test]
    fn seam_uvs_run_left_to_right_from_outside() {
        let m = Sphere {
            seam: true,
            stacks: 4,
            slices: 4,
            ..Sphere::default()
        }
        .build()
        .unwrap();
        let uvs = m.uvs().unwrap();
        // Ring 2 (the equator) starts after the 4 north poles and ring 1 (5 vertices).
        let eq = 4 + 5;
        assert_eq!(f(m.positions()[eq]), [1.0, 0.0, 0.0]);
        assert_eq!(uvs[eq], [Scalar::ONE, Scalar::from_num(0.5)]);
        // Seen from +x (camera up +y), the right is -z: the next vertex (+z) has smaller u.
        assert_eq!(f(m.positions()[eq + 1]), [0.0, 0.0, 1.0]);
        assert_eq!(uvs[eq + 1][0], Scalar::from_num(0.75));
        // The duplicated seam vertex has the seam's position and u = 0.
        assert_eq!(m.positions()[eq + 4], m.positions()[eq]);
        assert_eq!(uvs[eq + 4][0], Scalar::ZERO);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let e = Sphere {
            radius: f64::NAN,
            ..Sphere::default()
        }
        .build()
        .unwrap_err();
        assert!(matches!(e, PrimitiveError::BadSize { what: "radius", .. }));
        let e = Sphere {
            stacks: 1,
            ..Sphere::default()
        }
        .build()
        .unwrap_err();
        assert_eq!(
            e,
            PrimitiveError::Segments {
                what: "stacks",
                value: 1,
                min: 2
            }
        );
        assert_eq!(e.to_string(), "stacks is 1, it must be in 2..=1024");
        let e = Torus {
            ring_segments: 1025,
            ..Torus::default()
        }
        .build()
        .unwrap_err();
        assert!(matches!(e, PrimitiveError::Segments { value: 1025, .. }));
        assert!(Torus {
            major: 0.2,
            minor: 0.25,
            ..Torus::default()
        }
        .build()
        .is_err());
        assert_eq!(
            Cube {
                size: 1.0,
                center: [16383.0, 0.0, 0.0]
            }
            .build(),
            Err(PrimitiveError::OutOfRange)
        );
        assert_eq!(
            Quad {
                facing: [0.0; 3],
                ..Quad::default()
            }
            .build(),
            Err(PrimitiveError::BadVector { what: "facing" })
        );
        assert_eq!(
            Plane {
                center: [0.0, f64::INFINITY, 0.0],
                ..Plane::default()
            }
            .build(),
            Err(PrimitiveError::BadVector { what: "center" })
        );
        assert!(matches!(
            Plane {
                subdivisions: [0, 1],
                ..Plane::default()
            }
            .build(),
            Err(PrimitiveError::Segments { min: 1, .. })
        ));
    }

    #[test]
    fn error_messages() {
        let e = PrimitiveError::BadSize {
            what: "radius",
            value: -1.0,
        };
        assert_eq!(
            e.to_string(),
            "radius is -1, it must be a finite number above 0"
        );
        let e = PrimitiveError::Segments {
            what: "slices",
            value: 2,
            min: 3,
        };
        assert_eq!(e.to_string(), "slices is 2, it must be in 3..=1024");
        let e = PrimitiveError::BadVector { what: "facing" };
        assert_eq!(
            e.to_string(),
            "facing must be finite (and not zero for a direction)"
        );
        assert_eq!(
            PrimitiveError::OutOfRange.to_string(),
            "the shape reaches beyond ±16384, the largest coordinate a mesh admits"
        );
    }
}
