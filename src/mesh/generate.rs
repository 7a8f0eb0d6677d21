//! Mesh generators: cube, UV sphere, torus, subdivided plane and single quad, as `const fn`s
//! that write into caller-provided storage, so that generated meshes can be `static` (flash)
//! data on a microcontroller, or owned buffers on a host (`fixel::host::primitives`).
//!
//! **Input:** a [`Shape`]'s parameters in `f64` (validated: finite, positive sizes, segment
//! counts within [`MAX_SEGMENTS`], every vertex within [`POSITION_LIMIT`]). **Output:**
//! positions, normals, texture coordinates where the shape has them, and counter-clockwise
//! (seen from the front) triangles, written by [`Shape::write`] into a [`MeshSlices`] of the
//! lengths [`Shape::counts`] gives, or returned as const-generic arrays by
//! [`MeshArrays::generate`]. Normals are unit length up to the Q16.16 rounding.
//!
//! # Bits
//!
//! Every coordinate is computed in IEEE `f64` with basic operations only (`+ - * /`, a
//! correctly rounded square root, and a const sine and cosine from a Taylor series, error below
//! `1e-15` on the angles used), then rounded once to Q16.16 (round half away from zero). The
//! same operations give the same bits in `const` evaluation, on the host and on every target.
//! A shape's `center` is added in `f64` before that one rounding (it is baked into the
//! vertices, not a model matrix).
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
//! The benchmark scenes' meshes are made here: the shared-seam sphere is the S1 sphere (and, at
//! radius 0.5, the S3 mirror ball), the shared-seam torus the S3 torus, the plane the S3 floor
//! and the quad the S3 pane.
//!
//! ```
//! use fixel::mesh::generate::{MeshArrays, Shape, Sphere};
//! use fixel::mesh::{Indices, Mesh};
//! const BALL: Sphere = Sphere { radius: 1.0, stacks: 8, slices: 8, center: [0.0; 3], seam: false };
//! // 2 + 7·8 vertices, 2·8 + 2·6·8 triangles, at compile time:
//! static ARRAYS: MeshArrays<58, 112> = match MeshArrays::generate(&Shape::Sphere(BALL)) {
//!     Ok(m) => m,
//!     Err(_) => panic!("a valid sphere"),
//! };
//! let mesh = Mesh::new(&ARRAYS.positions, Indices::U16(&ARRAYS.indices)).unwrap();
//! assert_eq!(mesh.triangle_count(), 112);
//! assert_eq!(ARRAYS.positions[0], fixel::math::Vec3::from_bits(0, 1 << 16, 0)); // north pole
//! ```

use crate::math::{Scalar, Vec3, POSITION_LIMIT};
use core::f64::consts::PI;
use core::fmt;
use embedded_graphics_core::pixelcolor::Rgb888;

/// Most segments along one direction of a sphere, torus or plane (a 1024x1024 sphere has
/// about a million vertices).
pub const MAX_SEGMENTS: u32 = 1024;

/// Why a shape could not be generated.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ShapeError {
    /// A size is NaN, infinite, zero or negative (or, for the uv repeat, beyond `±16000`).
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
    /// An output slice does not have the length [`Shape::counts`] gives.
    Storage {
        /// Which slice.
        what: &'static str,
        /// Entries the shape writes.
        needed: usize,
        /// Entries given.
        given: usize,
    },
    /// The shape has more vertices than `u16` indices can name.
    IndexWidth {
        /// Vertices of the shape.
        vertices: usize,
    },
}

impl fmt::Display for ShapeError {
    /// ```
    /// use fixel::mesh::generate::{Shape, ShapeError, Sphere};
    /// let e = Shape::Sphere(Sphere { stacks: 1, ..Sphere::DEFAULT }).counts().unwrap_err();
    /// assert_eq!(e, ShapeError::Segments { what: "stacks", value: 1, min: 2 });
    /// assert_eq!(e.to_string(), "stacks is 1, it must be in 2..=1024");
    /// ```
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShapeError::BadSize { what, value } => {
                write!(f, "{what} is {value}, it must be a finite number above 0")
            }
            ShapeError::Segments { what, value, min } => {
                write!(f, "{what} is {value}, it must be in {min}..={MAX_SEGMENTS}")
            }
            ShapeError::BadVector { what } => {
                write!(f, "{what} must be finite (and not zero for a direction)")
            }
            ShapeError::OutOfRange => write!(
                f,
                "the shape reaches beyond ±{POSITION_LIMIT}, the largest coordinate a mesh admits"
            ),
            ShapeError::Storage {
                what,
                needed,
                given,
            } => write!(
                f,
                "{what}: {given} entries given, the shape writes {needed}"
            ),
            ShapeError::IndexWidth { vertices } => write!(
                f,
                "{vertices} vertices do not fit u16 indices (at most 65,536)"
            ),
        }
    }
}

impl core::error::Error for ShapeError {}

// ---- const f64 arithmetic: the same bits in const evaluation and at run time ----

/// `sin x` and `cos x`: reduction to `[-π/4, π/4]` and Taylor series to `x^17` / `x^16`
/// (truncation below `(π/4)^19/19! < 1e-17`; error below `1e-15` for `|x| < 7`, tested).
pub(crate) const fn sin_cos(x: f64) -> (f64, f64) {
    let k = x * core::f64::consts::FRAC_2_PI;
    let kf = if k >= 0.0 {
        (k + 0.5) as i64
    } else {
        (k - 0.5) as i64
    };
    let r = x - kf as f64 * core::f64::consts::FRAC_PI_2;
    let r2 = r * r;
    let mut s = 0.0;
    let mut c = 0.0;
    let mut term_s = r;
    let mut term_c = 1.0;
    let mut n = 0;
    while n < 9 {
        s += term_s;
        c += term_c;
        let a = (2 * n + 2) as f64;
        let b = (2 * n + 3) as f64;
        term_s = -term_s * r2 / (a * b);
        term_c = -term_c * r2 / ((a - 1.0) * a);
        n += 1;
    }
    match kf.rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `v` in Q16.16 raw bits, rounded half away from zero (the caller keeps `|v| < 2^15`).
const fn q16(v: f64) -> i32 {
    let s = v * 65536.0;
    if s >= 0.0 {
        (s + 0.5) as i32
    } else {
        (s - 0.5) as i32
    }
}

/// The correctly rounded (to nearest) square root of `x >= 0`, from its bits: the integer
/// square root of the 53-bit mantissa shifted to 106 bits, rounded by its remainder. The
/// same value as IEEE `sqrt` (tested against `f64::sqrt`). NaN for negative or NaN input.
const fn sqrt(x: f64) -> f64 {
    if x == 0.0 || x == f64::INFINITY {
        return x;
    }
    if !finite(x) || x < 0.0 {
        return f64::NAN;
    }
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64;
    let mut m = bits & ((1 << 52) - 1);
    if e == 0 {
        // Subnormal: normalise the mantissa.
        while m & (1 << 52) == 0 {
            m <<= 1;
            e -= 1;
        }
        e += 1;
    } else {
        m |= 1 << 52;
    }
    // x = m · 2^(e - 1075), m in [2^52, 2^53); make the exponent even.
    let mut e = e - 1075;
    if e & 1 != 0 {
        m <<= 1;
        e -= 1;
    }
    // sqrt(x) = sqrt(m · 2^52) · 2^(e/2 - 26), with sqrt(m · 2^52) in [2^52, 2^53).
    let n = (m as u128) << 52;
    // Bit-by-bit integer square root of n (< 2^106).
    let mut r: u128 = 0;
    let mut rem = n;
    let mut bit: u128 = 1 << 104;
    while bit != 0 {
        if rem >= r + bit {
            rem -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
        bit >>= 2;
    }
    // r = floor(sqrt(n)), rem = n - r²; round up when sqrt(n) > r + 1/2, i.e. rem > r
    // (rem = r + 1/4 cannot happen in integers).
    let mut r = r as u64;
    let mut e = e / 2 - 26;
    if rem > r as u128 {
        r += 1;
        if r == 1 << 53 {
            r >>= 1;
            e += 1;
        }
    }
    // r in [2^52, 2^53): value r · 2^e.
    f64::from_bits((((e + 52 + 1023) as u64) << 52) | (r & ((1 << 52) - 1)))
}

const fn abs(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

const fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Finite (not NaN, not infinite).
#[allow(clippy::eq_op)] // `x - x` is 0 exactly when `x` is finite
const fn finite(x: f64) -> bool {
    x - x == 0.0
}

const fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::from_bits(q16(p[0]), q16(p[1]), q16(p[2]))
}

const fn uv(u: f64, v: f64) -> [Scalar; 2] {
    [Scalar::from_bits(q16(u)), Scalar::from_bits(q16(v))]
}

const fn size(what: &'static str, value: f64) -> Result<f64, ShapeError> {
    if finite(value) && value > 0.0 {
        Ok(value)
    } else {
        Err(ShapeError::BadSize { what, value })
    }
}

const fn segments(what: &'static str, value: u32, min: u32) -> Result<usize, ShapeError> {
    if value >= min && value <= MAX_SEGMENTS {
        Ok(value as usize)
    } else {
        Err(ShapeError::Segments { what, value, min })
    }
}

/// Checks `center` and that `center ± extent` stays inside the position limit (with a margin
/// for rounding), so that no coordinate can saturate in the Q16.16 rounding.
const fn placed(center: [f64; 3], extent: f64) -> Result<[f64; 3], ShapeError> {
    if !finite(center[0]) || !finite(center[1]) || !finite(center[2]) {
        return Err(ShapeError::BadVector { what: "center" });
    }
    let limit = POSITION_LIMIT as f64 - 1.0;
    if !finite(extent)
        || abs(center[0]) + extent > limit
        || abs(center[1]) + extent > limit
        || abs(center[2]) + extent > limit
    {
        return Err(ShapeError::OutOfRange);
    }
    Ok(center)
}

/// `sin` and `cos` of `2π·k/n`.
const fn angle(k: usize, n: usize) -> (f64, f64) {
    sin_cos(2.0 * PI * k as f64 / n as f64)
}

/// `?` for `const fn`s.
macro_rules! tri {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(e) => return Err(e),
        }
    };
}

/// The per-vertex colour `normal·0.5 + 0.5`, each channel `round(255·c)` saturated to
/// `0..=255` (S1's `gouraud` colours: for the unit sphere they are
/// `fixel::scenes::SPHERE_COLORS`).
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::math::Vec3;
/// let up = Vec3::from_bits(0, 1 << 16, 0);
/// assert_eq!(fixel::mesh::generate::normal_color(up), Rgb888::new(128, 255, 128));
/// ```
pub const fn normal_color(n: Vec3) -> Rgb888 {
    const fn channel(raw: Scalar) -> u8 {
        let n = raw.to_bits() as f64 / 65536.0;
        let c = (n * 0.5 + 0.5) * 255.0 + 0.5;
        // `as` saturates: below 0 gives 0, above 255 gives 255.
        c as u8
    }
    Rgb888::new(channel(n.x), channel(n.y), channel(n.z))
}

// ---- shapes ----

/// An axis-aligned cube: four vertices per face (faces `+x, -x, +y, -y, +z, -z`, corners
/// bottom-left, bottom-right, top-right, top-left seen from outside), two triangles per face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cube {
    /// Edge length.
    pub size: f64,
    /// Centre.
    pub center: [f64; 3],
}

impl Cube {
    /// Edge 1, at the origin.
    pub const DEFAULT: Cube = Cube {
        size: 1.0,
        center: [0.0; 3],
    };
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

impl Sphere {
    /// The S1 sphere: radius 1, 32 x 32, shared seam, at the origin.
    pub const DEFAULT: Sphere = Sphere {
        radius: 1.0,
        stacks: 32,
        slices: 32,
        center: [0.0; 3],
        seam: false,
    };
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

impl Torus {
    /// The S3 torus's shape (`R = 0.6`, `r = 0.25`, 48 x 24, shared seams) at the origin.
    pub const DEFAULT: Torus = Torus {
        major: 0.6,
        minor: 0.25,
        ring_segments: 48,
        tube_segments: 24,
        center: [0.0; 3],
        seam: false,
    };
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
    /// Texture periods across `[u, v]` (within `±16000`).
    pub uv_repeat: [f64; 2],
    /// Centre.
    pub center: [f64; 3],
}

impl Plane {
    /// 1 x 1, one cell, one texture period, at the origin.
    pub const DEFAULT: Plane = Plane {
        size: [1.0, 1.0],
        subdivisions: [1, 1],
        uv_repeat: [1.0, 1.0],
        center: [0.0; 3],
    };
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

impl Quad {
    /// 1 x 1, facing `+z`, at the origin.
    pub const DEFAULT: Quad = Quad {
        size: [1.0, 1.0],
        facing: [0.0, 0.0, 1.0],
        center: [0.0; 3],
    };
}

impl Default for Cube {
    fn default() -> Self {
        Cube::DEFAULT
    }
}

impl Default for Sphere {
    fn default() -> Self {
        Sphere::DEFAULT
    }
}

impl Default for Torus {
    fn default() -> Self {
        Torus::DEFAULT
    }
}

impl Default for Plane {
    fn default() -> Self {
        Plane::DEFAULT
    }
}

impl Default for Quad {
    fn default() -> Self {
        Quad::DEFAULT
    }
}

/// Any of the generated shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Shape {
    /// A cube.
    Cube(Cube),
    /// A UV sphere.
    Sphere(Sphere),
    /// A torus.
    Torus(Torus),
    /// A subdivided plane.
    Plane(Plane),
    /// A single quad.
    Quad(Quad),
}

impl From<Cube> for Shape {
    fn from(s: Cube) -> Self {
        Shape::Cube(s)
    }
}

impl From<Sphere> for Shape {
    fn from(s: Sphere) -> Self {
        Shape::Sphere(s)
    }
}

impl From<Torus> for Shape {
    fn from(s: Torus) -> Self {
        Shape::Torus(s)
    }
}

impl From<Plane> for Shape {
    fn from(s: Plane) -> Self {
        Shape::Plane(s)
    }
}

impl From<Quad> for Shape {
    fn from(s: Quad) -> Self {
        Shape::Quad(s)
    }
}

/// What a shape writes: vertex and triangle counts, and whether it has texture coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Vertices (entries of positions, normals and uvs).
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// The shape has texture coordinates.
    pub uvs: bool,
}

/// A writable triangle index buffer: triples of `u16` or `u32` vertex indices.
#[derive(Debug)]
pub enum IndicesMut<'a> {
    /// 16-bit indices (shapes of up to 65,536 vertices).
    U16(&'a mut [[u16; 3]]),
    /// 32-bit indices.
    U32(&'a mut [[u32; 3]]),
}

/// The caller's storage for one shape: one entry per vertex in `positions`, `normals` and
/// (when given) `uvs`, one per triangle in `indices` ([`Shape::counts`]).
#[derive(Debug)]
pub struct MeshSlices<'a> {
    /// Vertex positions.
    pub positions: &'a mut [Vec3],
    /// Vertex normals.
    pub normals: &'a mut [Vec3],
    /// Texture coordinates, for shapes that have them; `None` skips them.
    pub uvs: Option<&'a mut [[Scalar; 2]]>,
    /// Triangles.
    pub indices: IndicesMut<'a>,
}

/// Writes vertices and triangles in order into a [`MeshSlices`] whose lengths were checked.
struct Writer<'o, 'a> {
    out: &'o mut MeshSlices<'a>,
    v: usize,
    t: usize,
}

impl Writer<'_, '_> {
    const fn vertex(&mut self, p: Vec3, n: Vec3, t: [Scalar; 2]) {
        self.out.positions[self.v] = p;
        self.out.normals[self.v] = n;
        if let Some(uvs) = &mut self.out.uvs {
            uvs[self.v] = t;
        }
        self.v += 1;
    }

    /// A triangle; its indices are below the vertex count, which was checked against the
    /// index width.
    const fn triangle(&mut self, t: [usize; 3]) {
        match &mut self.out.indices {
            IndicesMut::U16(s) => s[self.t] = [t[0] as u16, t[1] as u16, t[2] as u16],
            IndicesMut::U32(s) => s[self.t] = [t[0] as u32, t[1] as u32, t[2] as u32],
        }
        self.t += 1;
    }
}

impl Shape {
    /// Validates the parameters and gives what [`Shape::write`] writes.
    pub const fn counts(&self) -> Result<Counts, ShapeError> {
        match self {
            Shape::Cube(c) => {
                let h = tri!(size("size", c.size)) * 0.5;
                tri!(placed(c.center, h * 1.75));
                Ok(Counts {
                    vertices: 24,
                    triangles: 12,
                    uvs: true,
                })
            }
            Shape::Sphere(s) => {
                let r = tri!(size("radius", s.radius));
                let stacks = tri!(segments("stacks", s.stacks, 2));
                let slices = tri!(segments("slices", s.slices, 3));
                tri!(placed(s.center, r));
                let (per_ring, poles) = if s.seam {
                    (slices + 1, slices)
                } else {
                    (slices, 1)
                };
                Ok(Counts {
                    vertices: (stacks - 1) * per_ring + 2 * poles,
                    triangles: 2 * slices + 2 * (stacks - 2) * slices,
                    uvs: s.seam,
                })
            }
            Shape::Torus(t) => {
                let big = tri!(size("major radius", t.major));
                let small = tri!(size("minor radius", t.minor));
                if small >= big {
                    return Err(ShapeError::BadSize {
                        what: "minor radius (not below the major radius)",
                        value: small,
                    });
                }
                let ring = tri!(segments("ring segments", t.ring_segments, 3));
                let tube = tri!(segments("tube segments", t.tube_segments, 3));
                tri!(placed(t.center, big + small));
                let (ni, nj) = if t.seam {
                    (ring + 1, tube + 1)
                } else {
                    (ring, tube)
                };
                Ok(Counts {
                    vertices: ni * nj,
                    triangles: 2 * ring * tube,
                    uvs: t.seam,
                })
            }
            Shape::Plane(p) => {
                let w = tri!(size("width", p.size[0]));
                let d = tri!(size("depth", p.size[1]));
                let nx = tri!(segments("subdivisions along x", p.subdivisions[0], 1));
                let nz = tri!(segments("subdivisions along z", p.subdivisions[1], 1));
                let mut k = 0;
                while k < 2 {
                    let r = p.uv_repeat[k];
                    if !finite(r) || abs(r) > 16000.0 {
                        return Err(ShapeError::BadSize {
                            what: "uv repeat",
                            value: r,
                        });
                    }
                    k += 1;
                }
                tri!(placed(p.center, max(w, d)));
                Ok(Counts {
                    vertices: (nx + 1) * (nz + 1),
                    triangles: 2 * nx * nz,
                    uvs: true,
                })
            }
            Shape::Quad(q) => {
                tri!(quad_frame(q));
                Ok(Counts {
                    vertices: 4,
                    triangles: 2,
                    uvs: true,
                })
            }
        }
    }

    /// Writes the shape into `out`, whose slices must have the lengths of [`Shape::counts`]
    /// (`uvs` may be `None`; a shape without texture coordinates needs `None`), with `u16`
    /// indices only for at most 65,536 vertices. Returns the counts.
    pub const fn write(&self, out: &mut MeshSlices<'_>) -> Result<Counts, ShapeError> {
        let counts = tri!(self.counts());
        let (v, t) = (counts.vertices, counts.triangles);
        tri!(check_len("positions", v, out.positions.len()));
        tri!(check_len("normals", v, out.normals.len()));
        if let Some(uvs) = &out.uvs {
            let want = if counts.uvs { v } else { 0 };
            tri!(check_len("uvs", want, uvs.len()));
        }
        match &out.indices {
            IndicesMut::U16(s) => {
                if v > 1 << 16 {
                    return Err(ShapeError::IndexWidth { vertices: v });
                }
                tri!(check_len("indices", t, s.len()));
            }
            IndicesMut::U32(s) => tri!(check_len("indices", t, s.len())),
        }
        let mut w = Writer { out, v: 0, t: 0 };
        match self {
            Shape::Cube(c) => write_cube(c, &mut w),
            Shape::Sphere(s) => write_sphere(s, &mut w),
            Shape::Torus(t) => write_torus(t, &mut w),
            Shape::Plane(p) => write_plane(p, &mut w),
            Shape::Quad(q) => match quad_frame(q) {
                Ok(frame) => write_quad(q, &frame, &mut w),
                Err(e) => return Err(e),
            },
        }
        Ok(counts)
    }
}

const fn check_len(what: &'static str, needed: usize, given: usize) -> Result<(), ShapeError> {
    if needed == given {
        Ok(())
    } else {
        Err(ShapeError::Storage {
            what,
            needed,
            given,
        })
    }
}

const fn write_cube(cube: &Cube, w: &mut Writer<'_, '_>) {
    let h = cube.size * 0.5;
    let c = cube.center;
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
    let mut f = 0;
    while f < 6 {
        let [n, r, u] = FACES[f];
        let mut k = 0;
        while k < 4 {
            let (a, b, t) = CORNERS[k];
            let mut p = [0.0; 3];
            let mut i = 0;
            while i < 3 {
                p[i] = c[i] + h * (n[i] + a * r[i] + b * u[i]);
                i += 1;
            }
            w.vertex(v3(p), v3(n), uv(t[0], t[1]));
            k += 1;
        }
        let base = 4 * f;
        w.triangle([base, base + 1, base + 2]);
        w.triangle([base, base + 2, base + 3]);
        f += 1;
    }
}

const fn write_sphere(s: &Sphere, w: &mut Writer<'_, '_>) {
    let (r, c) = (s.radius, s.center);
    let (stacks, slices) = (s.stacks as usize, s.slices as usize);
    let (per_ring, poles) = if s.seam {
        (slices + 1, slices)
    } else {
        (slices, 1)
    };
    // `u` runs left to right seen from outside, which is against `φ`.
    const fn u_of(j: f64, slices: usize) -> f64 {
        1.0 - j / slices as f64
    }
    let mut j = 0;
    while j < poles {
        let t = uv(u_of(j as f64 + 0.5, slices), 0.0);
        w.vertex(v3([c[0], c[1] + r, c[2]]), v3([0.0, 1.0, 0.0]), t);
        j += 1;
    }
    let ring_base = w.v;
    let mut i = 1;
    while i < stacks {
        let (st, ct) = sin_cos(PI * i as f64 / stacks as f64);
        let mut j = 0;
        while j < per_ring {
            let (sp, cp) = angle(j % slices, slices);
            // `c + radius·sin θ·cos φ` (products left to right), rounded once.
            let p = v3([c[0] + r * st * cp, c[1] + r * ct, c[2] + r * st * sp]);
            let n = v3([st * cp, ct, st * sp]);
            w.vertex(p, n, uv(u_of(j as f64, slices), i as f64 / stacks as f64));
            j += 1;
        }
        i += 1;
    }
    let south_base = w.v;
    j = 0;
    while j < poles {
        let t = uv(u_of(j as f64 + 0.5, slices), 1.0);
        w.vertex(v3([c[0], c[1] - r, c[2]]), v3([0.0, -1.0, 0.0]), t);
        j += 1;
    }
    // Vertex `j` of ring `i` (from 1), and of the pole vertices from `base`.
    let seam = s.seam;
    let ring = RingIndex {
        base: ring_base,
        per_ring,
        slices,
        seam,
    };
    j = 0;
    while j < slices {
        w.triangle([pole(0, j, seam), ring.at(1, j + 1), ring.at(1, j)]);
        j += 1;
    }
    i = 1;
    while i < stacks - 1 {
        j = 0;
        while j < slices {
            let (u0, u1, l0, l1) = (
                ring.at(i, j),
                ring.at(i, j + 1),
                ring.at(i + 1, j),
                ring.at(i + 1, j + 1),
            );
            w.triangle([u0, u1, l0]);
            w.triangle([u1, l1, l0]);
            j += 1;
        }
        i += 1;
    }
    j = 0;
    while j < slices {
        w.triangle([
            ring.at(stacks - 1, j),
            ring.at(stacks - 1, j + 1),
            pole(south_base, j, seam),
        ]);
        j += 1;
    }
}

/// The sphere's ring vertices: vertex `j` of ring `i` (rings from 1).
struct RingIndex {
    base: usize,
    per_ring: usize,
    slices: usize,
    seam: bool,
}

impl RingIndex {
    const fn at(&self, i: usize, j: usize) -> usize {
        let j = if self.seam { j } else { j % self.slices };
        self.base + (i - 1) * self.per_ring + j
    }
}

/// Pole vertex `j` of the poles from `base` (one shared vertex without a seam).
const fn pole(base: usize, j: usize, seam: bool) -> usize {
    base + if seam { j } else { 0 }
}

const fn write_torus(t: &Torus, w: &mut Writer<'_, '_>) {
    let (big, small, c) = (t.major, t.minor, t.center);
    let (ring, tube) = (t.ring_segments as usize, t.tube_segments as usize);
    let (ni, nj) = if t.seam {
        (ring + 1, tube + 1)
    } else {
        (ring, tube)
    };
    let mut i = 0;
    while i < ni {
        let (sp, cp) = angle(i % ring, ring);
        let mut j = 0;
        while j < nj {
            let (st, ct) = angle(j % tube, tube);
            let radial = big + small * ct;
            let p = v3([c[0] + radial * cp, c[1] + small * st, c[2] + radial * sp]);
            let n = v3([ct * cp, st, ct * sp]);
            // `u` against `φ` (left to right seen from outside), `v` down the outside of the
            // tube.
            w.vertex(
                p,
                n,
                uv(1.0 - i as f64 / ring as f64, 1.0 - j as f64 / tube as f64),
            );
            j += 1;
        }
        i += 1;
    }
    // Vertex `(i, j)`, wrapped around both seams when they are shared.
    const fn at(i: usize, j: usize, ring: usize, tube: usize, nj: usize, seam: bool) -> usize {
        if seam {
            i * nj + j
        } else {
            (i % ring) * nj + j % tube
        }
    }
    let seam = t.seam;
    i = 0;
    while i < ring {
        let mut j = 0;
        while j < tube {
            // Counter-clockwise from outside: (i, j) -> (i, j + 1) -> (i + 1, j).
            let (a, b) = (
                at(i, j, ring, tube, nj, seam),
                at(i, j + 1, ring, tube, nj, seam),
            );
            let (c, d) = (
                at(i + 1, j, ring, tube, nj, seam),
                at(i + 1, j + 1, ring, tube, nj, seam),
            );
            w.triangle([a, b, c]);
            w.triangle([b, d, c]);
            j += 1;
        }
        i += 1;
    }
}

const fn write_plane(p: &Plane, w: &mut Writer<'_, '_>) {
    let (wd, d, c) = (p.size[0], p.size[1], p.center);
    let (nx, nz) = (p.subdivisions[0] as usize, p.subdivisions[1] as usize);
    let [ru, rv] = p.uv_repeat;
    let (sx, sz, su, sv) = (
        wd / nx as f64,
        d / nz as f64,
        ru / nx as f64,
        rv / nz as f64,
    );
    let up = v3([0.0, 1.0, 0.0]);
    let mut k = 0;
    while k <= nz {
        let mut i = 0;
        while i <= nx {
            let pos = v3([
                c[0] + (-wd * 0.5 + sx * i as f64),
                c[1],
                c[2] + (-d * 0.5 + sz * k as f64),
            ]);
            w.vertex(pos, up, uv(su * i as f64, sv * k as f64));
            i += 1;
        }
        k += 1;
    }
    let row = nx + 1;
    k = 0;
    while k < nz {
        let mut i = 0;
        while i < nx {
            let a = k * row + i;
            let (b, c, d) = (a + row, a + 1, a + row + 1);
            // Counter-clockwise seen from +y: (x, z) -> (x, z + 1) -> (x + 1, z).
            w.triangle([a, b, c]);
            w.triangle([b, d, c]);
            i += 1;
        }
        k += 1;
    }
}

/// A quad's unit normal, right and up vectors and centre, validated.
#[derive(Clone, Copy)]
struct QuadFrame {
    n: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    center: [f64; 3],
}

const fn quad_frame(q: &Quad) -> Result<QuadFrame, ShapeError> {
    let hw = tri!(size("width", q.size[0])) * 0.5;
    let hh = tri!(size("height", q.size[1])) * 0.5;
    let f = q.facing;
    let len = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if !finite(len) || len == 0.0 {
        return Err(ShapeError::BadVector { what: "facing" });
    }
    let n = [f[0] / len, f[1] / len, f[2] / len];
    let (right, up) = if n[1] == 0.0 {
        // Horizontal normal: right = (n.z, 0, -n.x) is already unit, up is +y exactly.
        ([n[2], 0.0, -n[0]], [0.0, 1.0, 0.0])
    } else {
        let h = sqrt(n[0] * n[0] + n[2] * n[2]);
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
    let center = tri!(placed(q.center, max(hw, hh) * 1.5));
    Ok(QuadFrame {
        n,
        right,
        up,
        center,
    })
}

const fn write_quad(q: &Quad, frame: &QuadFrame, w: &mut Writer<'_, '_>) {
    let (hw, hh) = (q.size[0] * 0.5, q.size[1] * 0.5);
    let (c, right, up) = (frame.center, frame.right, frame.up);
    let corners = [
        (-hw, -hh, [0.0, 1.0]),
        (hw, -hh, [1.0, 1.0]),
        (hw, hh, [1.0, 0.0]),
        (-hw, hh, [0.0, 0.0]),
    ];
    let n = v3(frame.n);
    let mut k = 0;
    while k < 4 {
        let (a, b, t) = corners[k];
        let mut p = [0.0; 3];
        let mut i = 0;
        while i < 3 {
            p[i] = c[i] + (a * right[i] + b * up[i]);
            i += 1;
        }
        w.vertex(v3(p), n, uv(t[0], t[1]));
        k += 1;
    }
    w.triangle([0, 1, 2]);
    w.triangle([0, 2, 3]);
}

/// A generated shape as arrays of `V` vertices and `T` triangles with `u16` indices: the form
/// for `static` meshes ([module example](self)). `uvs` stays zero for a shape without them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshArrays<const V: usize, const T: usize> {
    /// Vertex positions.
    pub positions: [Vec3; V],
    /// Vertex normals.
    pub normals: [Vec3; V],
    /// Texture coordinates (zero for shapes without them).
    pub uvs: [[Scalar; 2]; V],
    /// Triangles.
    pub indices: [[u16; 3]; T],
}

impl<const V: usize, const T: usize> MeshArrays<V, T> {
    /// Generates `shape`; [`ShapeError::Storage`] when `V` or `T` is not its vertex or
    /// triangle count.
    pub const fn generate(shape: &Shape) -> Result<Self, ShapeError> {
        let zero = Vec3::from_bits(0, 0, 0);
        let mut m = MeshArrays {
            positions: [zero; V],
            normals: [zero; V],
            uvs: [[Scalar::ZERO; 2]; V],
            indices: [[0; 3]; T],
        };
        let has_uvs = tri!(shape.counts()).uvs;
        {
            let MeshArrays {
                positions,
                normals,
                uvs,
                indices,
            } = &mut m;
            let mut out = MeshSlices {
                positions,
                normals,
                uvs: if has_uvs { Some(uvs) } else { None },
                indices: IndicesMut::U16(indices),
            };
            tri!(shape.write(&mut out));
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn const_trig_matches_libm() {
        let mut x = -7.0;
        while x < 7.0 {
            let (s, c) = sin_cos(x);
            extern crate std;
            assert!((s - std::primitive::f64::sin(x)).abs() < 1e-14, "{x}");
            assert!((c - std::primitive::f64::cos(x)).abs() < 1e-14, "{x}");
            x += 0.01;
        }
    }

    #[test]
    fn const_sqrt_is_ieee_sqrt() {
        extern crate std;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let check = |x: f64| {
            let want = std::primitive::f64::sqrt(x);
            let got = sqrt(x);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{x:e}: {got:e} vs {want:e}"
            );
        };
        for _ in 0..200_000 {
            // Random bit patterns: every exponent, subnormals, and the values shapes use.
            check(f64::from_bits(next() >> 1));
            check((next() >> 11) as f64 / (1u64 << 40) as f64);
        }
        for x in [
            0.0,
            -0.0,
            1.0,
            2.0,
            4.0,
            8.45,
            1.69 + 6.76,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            f64::INFINITY,
            -1.0,
            f64::NAN,
        ] {
            check(x);
        }
        // Squares are exact.
        for k in 1..100_000u64 {
            assert_eq!(sqrt((k * k) as f64), k as f64);
        }
    }
}
