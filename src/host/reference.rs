//! An exact `f64` reference renderer: the ground truth for error measurements.
//!
//! Written from fixel's conventions, not from its code: nothing here calls the fixed-point
//! viewport, clipper, rasterizer or depth buffer. It has no fixed-point lanes and no tiles;
//! every quantity is an `f64` computed straight from the definitions. Vertices are used
//! exactly as given, or snapped to a sub-pixel grid ([`DrawOptions::subpixel_bits`]), the
//! convention of Direct3D's rasterization rules and of fixel's viewport.
//!
//! # Conventions (the same as fixel's)
//!
//! - Clip space is OpenGL's: column vectors, visible `z` in `[-w, w]`, front faces
//!   counter-clockwise in NDC. Matrices ([`Mat4d`]) use the same formulas as
//!   [`Mat4F`].
//! - Screen `x` grows right, `y` grows down: `sx = (x/w + 1)/2 · W`, `sy = (1 - y/w)/2 · H`.
//!   Pixel `(i, j)` is sampled at its centre `(i + 0.5, j + 0.5)`.
//! - Window depth is `(z/w + 1)/2`; a cleared pixel has depth `+∞`, so the far plane passes.
//!
//! # Clipping
//!
//! Each triangle is clipped (Sutherland–Hodgman, in homogeneous coordinates) against near
//! `z + w >= 0`, eye `w >= W_MIN` (`2^-16`, fixel's limit) and far `w - z >= 0`, in that order.
//! A new vertex on an edge is always computed from the inside end towards the outside end, and
//! a vertex exactly on a plane creates none, so two triangles sharing an edge create
//! bit-identical vertices on it. The side planes are not clipped: the projected polygon is
//! rasterized with exact edge functions over the pixel centres of the screen only, which is
//! what clipping against `|x|, |y| <= w` would give, without new vertices.
//!
//! # Snapping
//!
//! With [`DrawOptions::subpixel_bits`] `= Some(s)` every vertex of the clipped polygon is
//! moved to the nearest point of the `2^-s` pixel grid before coverage is decided, ties half
//! up: `sx = floor(((x + w)·W·2^s + w) / 2w) / 2^s` and `sy = floor(((w - y)·H·2^s + w) / 2w) / 2^s`,
//! the rule fixel's viewport states for its own vertices. The quotient is computed in `f64`
//! and then corrected by exact comparisons, so it is the exact floor whenever the products
//! involved are exact (clip coordinates on a dyadic grid such as Q16.16, `|x|, |w| < 2^15`:
//! every figure in this module's tests and the accuracy example). Facing, culling and the edge
//! functions then use the snapped points; on the grid of a screen up to 4096 pixels every
//! edge-function product is exact in `f64`, so ties follow the top-left rule exactly.
//! Attributes and depth are still interpolated over the unsnapped triangle (the difference is
//! below `2^-(s+1)` pixel of its gradient).
//!
//! # Coverage, culling and ties
//!
//! The clipped polygon is projected and consecutive equal points are merged. Its signed area
//! `A` (shoelace, screen coordinates) decides the facing: `A < 0` is front-facing (y is
//! flipped), `A > 0` back-facing, `A = 0` draws nothing. After culling the polygon is put in
//! the `A > 0` order, and a pixel centre `p` is covered when for every edge `a → b`,
//! `E(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)` is `> 0`, or `= 0` on a *top*
//! (`dy = 0, dx > 0`) or *left* (`dy < 0`) edge: fixel's top-left rule. The convex polygon is
//! tested as a whole (no fan triangulation), so there are no internal edges.
//!
//! **Ties.** `E` is evaluated in `f64`. When screen coordinates are dyadic numbers with fewer
//! than about 26 significant bits (every analytic test scene: `w` a power of two and vertices
//! on a fine binary grid), every product and difference is exact and ties are decided exactly
//! by the top-left rule. Otherwise a centre within about `1e-12` pixel of an edge is decided by
//! the rounded value. Each edge's function is computed in a canonical endpoint order
//! (lexicographically smaller endpoint first) and negated for the other direction, so the two
//! triangles that share an edge always see exactly opposite values: a centre near a shared edge
//! is covered by exactly one of them even when rounding decides it, and meshes stay watertight
//! (no gaps, no double hits) whatever the coordinates. The only remaining rounding hazard is a
//! centre within rounding distance of a vertex where several edges meet.
//!
//! # Interpolation
//!
//! - **Perspective-correct** ([`Interpolation::Perspective`]): for a centre `(cx, cy)` the
//!   clip-space barycentrics `b` of the *original* (unclipped) triangle solve
//!   `Σ b_i·(X_i - cx·w_i, Y_i - cy·w_i) = 0`, `Σ b_i = 1`, with `X_i = (x_i + w_i)·W/2` and
//!   `Y_i = (w_i - y_i)·H/2` the homogeneous screen coordinates; in closed form
//!   `b_i ∝ u_{i+1} × u_{i+2}` with `u_i` those 2D vectors. This is exact whatever the signs of
//!   the `w_i` (it needs no clipped vertex), and equals `(λ_i/w_i) / Σ(λ_j/w_j)` for screen
//!   barycentrics `λ` when all `w_i > 0`. Attributes are `Σ b_i·a_i`.
//! - **Affine** ([`Interpolation::Affine`]): screen-space barycentrics over the drawn polygon.
//!   An unclipped triangle is interpolated linearly between its three vertices. A clipped
//!   polygon is fan-triangulated from its first vertex, each new vertex carrying the attributes
//!   interpolated linearly in clip space; fixel triangulates clipped polygons by ear clipping,
//!   so the two may differ inside clipped triangles in this mode (and only there).
//! - **Depth** is `(z/w + 1)/2` with `z = Σ b_i z_i`, `w = Σ b_i w_i` in both modes (window
//!   depth is affine in screen space, so this is what any correct rasterizer interpolates).
//!   It is not clamped.
//!
//! # Depth test and counts
//!
//! [`DepthMode::Less`] keeps a fragment when its depth is strictly less than the stored one,
//! and writes it; [`DepthMode::None`] keeps every fragment (the last one drawn wins) and stores
//! its depth. Each pixel also counts the polygons that covered its centre after culling,
//! before the depth test ([`ReferenceFrame::hits`]): on a closed mesh drawn with back-face
//! culling any count above one is a double hit.
//!
//! ```
//! use fixel::host::reference::{ClipMesh, DrawOptions, ReferenceFrame};
//! use fixel::pipeline::CullMode;
//!
//! // Screen triangle (0, 0), (32, 0), (0, 32) px on a 64x64 screen, w = 1, z = 0.
//! let positions = [[-1.0, 1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 1.0]];
//! let mesh = ClipMesh { positions: &positions, attributes: &[], triangles: &[[0, 1, 2]] };
//! let mut frame = ReferenceFrame::new(64, 64, 0);
//! let opts = DrawOptions { cull: CullMode::None, ..DrawOptions::default() };
//! assert_eq!(frame.draw(&mesh, &opts), Ok(0));
//! // Centres with i + j + 1 < 32 (the hypotenuse is a right edge): 31·32/2.
//! assert_eq!(frame.covered_count(), 496);
//! assert_eq!(frame.depth(0, 0), Some(0.5));
//! let image = frame.shade([0.0; 3], |_| [255.0, 128.0, 0.0]);
//! assert_eq!(image.get(1, 1), Some([255.0, 128.0, 0.0]));
//! assert_eq!(image.get(40, 40), Some([0.0; 3]));
//! ```

use crate::math::{Mat4, Mat4F};
use crate::pipeline::CullMode;
use std::vec;
use std::vec::Vec;

/// Smallest `w` kept by clipping: `2^-16`, fixel's eye plane.
pub const W_MIN: f64 = 1.0 / 65536.0;

/// Largest accepted magnitude of a clip-space coordinate: `2^64`. Beyond it products in the
/// edge functions could overflow `f64` after projection (`w >= 2^-16`).
pub const POSITION_LIMIT: f64 = 18_446_744_073_709_551_616.0;

/// A 4x4 `f64` matrix, row-major, column vectors (`p' = M·p`), OpenGL conventions.
///
/// The constructors use the same formulas as [`Mat4F`]; they do not validate their
/// parameters (degenerate ones give non-finite entries, which [`ReferenceFrame::draw`]
/// rejects as [`ReferenceError::NonFinite`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mat4d(pub [[f64; 4]; 4]);

impl Mat4d {
    /// The identity matrix.
    pub const IDENTITY: Mat4d = Mat4d([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);

    /// Matrix product `self · rhs` (apply `rhs` first).
    pub fn mul(&self, rhs: &Mat4d) -> Mat4d {
        let mut out = [[0.0; 4]; 4];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..4).map(|k| self.0[i][k] * rhs.0[k][j]).sum();
            }
        }
        Mat4d(out)
    }

    /// OpenGL perspective projection (`gluPerspective`): vertical field of view `fovy` in
    /// radians, clip `z` in `[-w, w]` between `near` and `far`.
    pub fn perspective(fovy: f64, aspect: f64, near: f64, far: f64) -> Mat4d {
        let f = 1.0 / (fovy * 0.5).tan();
        let nf = near - far;
        Mat4d([
            [f / aspect, 0.0, 0.0, 0.0],
            [0.0, f, 0.0, 0.0],
            [0.0, 0.0, (far + near) / nf, 2.0 * far * near / nf],
            [0.0, 0.0, -1.0, 0.0],
        ])
    }

    /// Right-handed view matrix from `eye` towards `target` with `up` (`gluLookAt`).
    pub fn look_at(eye: [f64; 3], target: [f64; 3], up: [f64; 3]) -> Mat4d {
        let f = normalize(sub3(target, eye));
        let s = normalize(cross3(f, up));
        let u = cross3(s, f);
        Mat4d([
            [s[0], s[1], s[2], -dot3(s, eye)],
            [u[0], u[1], u[2], -dot3(u, eye)],
            [-f[0], -f[1], -f[2], dot3(f, eye)],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }

    /// Rotation about `+x` by `a` radians (counter-clockwise looking down the axis).
    pub fn rotation_x(a: f64) -> Mat4d {
        let (s, c) = a.sin_cos();
        Mat4d([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, c, -s, 0.0],
            [0.0, s, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }

    /// Rotation about `+y` by `a` radians.
    pub fn rotation_y(a: f64) -> Mat4d {
        let (s, c) = a.sin_cos();
        Mat4d([
            [c, 0.0, s, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-s, 0.0, c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }

    /// Rotation about `+z` by `a` radians.
    pub fn rotation_z(a: f64) -> Mat4d {
        let (s, c) = a.sin_cos();
        Mat4d([
            [c, -s, 0.0, 0.0],
            [s, c, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }

    /// Translation by `t`.
    pub fn translation(t: [f64; 3]) -> Mat4d {
        let mut m = Mat4d::IDENTITY;
        for (row, v) in m.0.iter_mut().zip(t) {
            row[3] = v;
        }
        m
    }

    /// Non-uniform scale by `s`.
    pub fn scale(s: [f64; 3]) -> Mat4d {
        let mut m = Mat4d::IDENTITY;
        for (i, v) in s.into_iter().enumerate() {
            m.0[i][i] = v;
        }
        m
    }

    /// The same matrix as an `f32` [`Mat4F`] (every `f32` is exact in `f64`).
    pub fn from_f32(m: &Mat4F) -> Mat4d {
        Mat4d(m.0.map(|row| row.map(f64::from)))
    }

    /// The same matrix as a fixed-point [`Mat4`] (Q16.16 entries, exact in `f64`): use it to
    /// feed the reference exactly the transform fixel applies.
    pub fn from_fixed(m: &Mat4) -> Mat4d {
        Mat4d(m.to_bits().map(|row| row.map(|v| f64::from(v) / 65536.0)))
    }

    /// `M·p` for a homogeneous point.
    pub fn transform(&self, p: [f64; 4]) -> [f64; 4] {
        self.0.map(|row| (0..4).map(|k| row[k] * p[k]).sum())
    }

    /// `M·(p, 1)`.
    pub fn transform_point(&self, p: [f64; 3]) -> [f64; 4] {
        self.transform([p[0], p[1], p[2], 1.0])
    }

    /// `M·(p, 1)` for every point: clip positions for a [`ClipMesh`].
    pub fn transform_points(&self, points: &[[f64; 3]]) -> Vec<[f64; 4]> {
        points.iter().map(|p| self.transform_point(*p)).collect()
    }
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot3(a, a).sqrt();
    a.map(|v| v / l)
}

/// Triangles in clip space with any number of `f64` attributes per vertex.
#[derive(Debug, Clone, Copy)]
pub struct ClipMesh<'a> {
    /// Clip-space positions `[x, y, z, w]`.
    pub positions: &'a [[f64; 4]],
    /// Vertex-major attributes: vertex `v`'s are `attributes[v·n .. (v + 1)·n]`, where `n` is
    /// the frame's attribute count ([`ReferenceFrame::attributes`]).
    pub attributes: &'a [f64],
    /// Vertex indices of each triangle.
    pub triangles: &'a [[u32; 3]],
}

/// The depth test of a draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DepthMode {
    /// Keep a fragment nearer than the stored depth (strict) and write its depth.
    #[default]
    Less,
    /// Keep every fragment (the last drawn wins) and store its depth.
    None,
}

/// How attributes are interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Perspective-correct (exact).
    #[default]
    Perspective,
    /// Linear in screen space (what fixel's `Affine` mode approximates).
    Affine,
}

/// The state of one draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DrawOptions {
    /// Which faces are discarded (default: back faces).
    pub cull: CullMode,
    /// The depth test (default: less, with write).
    pub depth: DepthMode,
    /// Attribute interpolation (default: perspective-correct).
    pub interpolation: Interpolation,
    /// Snap vertices to a grid of `2^-bits` pixel (module docs, "Snapping"); `None` (the
    /// default) uses them exactly. Bits above 24 are treated as 24.
    pub subpixel_bits: Option<u8>,
}

/// Why a draw was refused (nothing is drawn then).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ReferenceError {
    /// `attributes.len()` is not `positions.len() × frame.attributes()`.
    AttributeCount {
        /// The length needed.
        expected: usize,
        /// The length given.
        given: usize,
    },
    /// A triangle names a vertex that does not exist.
    Index {
        /// The triangle's index in the mesh.
        triangle: usize,
    },
    /// A vertex has a NaN or infinite coordinate or attribute.
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// A vertex has a coordinate beyond [`POSITION_LIMIT`].
    OutOfRange {
        /// The vertex.
        vertex: usize,
    },
    /// The frame's triangle ids would pass `u32::MAX`.
    TooManyTriangles,
}

impl std::fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReferenceError::AttributeCount { expected, given } => {
                write!(f, "attribute slice has {given} values, expected {expected}")
            }
            ReferenceError::Index { triangle } => {
                write!(f, "triangle {triangle} has an index out of range")
            }
            ReferenceError::NonFinite { vertex } => write!(f, "vertex {vertex} is not finite"),
            ReferenceError::OutOfRange { vertex } => {
                write!(f, "vertex {vertex} has a coordinate beyond 2^64")
            }
            ReferenceError::TooManyTriangles => write!(f, "more than 2^32 triangles in a frame"),
        }
    }
}

impl std::error::Error for ReferenceError {}

/// What the draws of a frame did, counted over all draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct ReferenceStats {
    /// Triangles submitted.
    pub triangles: u64,
    /// Triangles that had a vertex outside near, eye or far (clipped).
    pub clipped: u64,
    /// Triangles removed by the cull mode.
    pub culled: u64,
    /// Triangles with nothing left to draw: fully clipped, or zero area.
    pub empty: u64,
    /// Covered pixel centres (before the depth test).
    pub fragments: u64,
    /// Fragments that passed the depth test.
    pub written: u64,
}

/// One covered pixel of a [`ReferenceFrame`], as a shading closure sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<'a> {
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// The visible triangle's id.
    pub id: u32,
    /// Window depth `(z/w + 1)/2` of the visible surface.
    pub depth: f64,
    /// Its interpolated attributes.
    pub attributes: &'a [f64],
}

/// The result of reference rendering: per pixel, the visible triangle, its depth and
/// interpolated attributes, and how many polygons covered the centre.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceFrame {
    width: u32,
    height: u32,
    attributes: usize,
    ids: Vec<Option<u32>>,
    depth: Vec<f64>,
    values: Vec<f64>,
    hits: Vec<u32>,
    next_id: u32,
    stats: ReferenceStats,
}

/// A clipped polygon vertex: clip position and its clip-space barycentrics in the original
/// triangle (for affine interpolation).
#[derive(Debug, Clone, Copy)]
struct PolyVertex {
    c: [f64; 4],
    b: [f64; 3],
}

/// One edge of the drawn polygon, in canonical form: `E(p) = sign·(dx·(p.y - oy) - dy·(p.x - ox))`.
#[derive(Debug, Clone, Copy)]
struct Edge {
    ox: f64,
    oy: f64,
    dx: f64,
    dy: f64,
    sign: f64,
    top_left: bool,
}

impl Edge {
    /// The oriented edge `a → b` (inside on the positive side).
    fn new(a: [f64; 2], b: [f64; 2]) -> Edge {
        let (odx, ody) = (b[0] - a[0], b[1] - a[1]);
        let top_left = ody < 0.0 || (ody == 0.0 && odx > 0.0);
        let forward = a[0] < b[0] || (a[0] == b[0] && a[1] <= b[1]);
        let (o, e, sign) = if forward { (a, b, 1.0) } else { (b, a, -1.0) };
        Edge {
            ox: o[0],
            oy: o[1],
            dx: e[0] - o[0],
            dy: e[1] - o[1],
            sign,
            top_left,
        }
    }

    fn covers(&self, px: f64, py: f64) -> bool {
        let e = self.sign * (self.dx * (py - self.oy) - self.dy * (px - self.ox));
        e > 0.0 || (e == 0.0 && self.top_left)
    }
}

/// `floor(n / d)` for `d > 0`: the `f64` quotient, corrected by one exact comparison each
/// way (exact when `n` and `q·d` are exactly representable, module docs).
fn floor_div(n: f64, d: f64) -> f64 {
    let mut q = (n / d).floor();
    if (q + 1.0) * d <= n {
        q += 1.0;
    } else if q * d > n {
        q -= 1.0;
    }
    q
}

fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Sutherland–Hodgman against near, eye and far, each new vertex from the inside end.
fn clip(tri: [[f64; 4]; 3]) -> Vec<PolyVertex> {
    let planes: [fn(&[f64; 4]) -> f64; 3] = [|c| c[2] + c[3], |c| c[3] - W_MIN, |c| c[3] - c[2]];
    let mut poly: Vec<PolyVertex> = (0..3)
        .map(|i| {
            let mut b = [0.0; 3];
            b[i] = 1.0;
            PolyVertex { c: tri[i], b }
        })
        .collect();
    for plane in planes {
        if poly.iter().all(|v| plane(&v.c) >= 0.0) {
            continue;
        }
        let mut out = Vec::with_capacity(poly.len() + 1);
        for (k, cur) in poly.iter().enumerate() {
            let next = &poly[(k + 1) % poly.len()];
            let (dc, dn) = (plane(&cur.c), plane(&next.c));
            if dc >= 0.0 {
                out.push(*cur);
            }
            if (dc >= 0.0) != (dn >= 0.0) {
                let (a, b, da, db) = if dc >= 0.0 {
                    (cur, next, dc, dn)
                } else {
                    (next, cur, dn, dc)
                };
                // A vertex exactly on the plane is inside and creates no new vertex.
                if da > 0.0 {
                    let t = da / (da - db);
                    out.push(PolyVertex {
                        c: core::array::from_fn(|i| a.c[i] + (b.c[i] - a.c[i]) * t),
                        b: core::array::from_fn(|i| a.b[i] + (b.b[i] - a.b[i]) * t),
                    });
                }
            }
        }
        poly = out;
        if poly.len() < 3 {
            poly.clear();
            break;
        }
    }
    poly
}

impl ReferenceFrame {
    /// An empty `width x height` frame whose meshes carry `attributes` values per vertex.
    pub fn new(width: u32, height: u32, attributes: usize) -> ReferenceFrame {
        let n = width as usize * height as usize;
        ReferenceFrame {
            width,
            height,
            attributes,
            ids: vec![None; n],
            depth: vec![f64::INFINITY; n],
            values: vec![0.0; n * attributes],
            hits: vec![0; n],
            next_id: 0,
            stats: ReferenceStats::default(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Attributes per vertex (and per pixel).
    pub fn attributes(&self) -> usize {
        self.attributes
    }

    /// What the draws so far did.
    pub fn stats(&self) -> &ReferenceStats {
        &self.stats
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        (x < self.width && y < self.height).then(|| y as usize * self.width as usize + x as usize)
    }

    /// The visible triangle at `(x, y)`: `None` when uncovered or outside the frame.
    pub fn id(&self, x: u32, y: u32) -> Option<u32> {
        self.index(x, y).and_then(|i| self.ids[i])
    }

    /// The window depth at a covered pixel.
    pub fn depth(&self, x: u32, y: u32) -> Option<f64> {
        self.index(x, y)
            .filter(|i| self.ids[*i].is_some())
            .map(|i| self.depth[i])
    }

    /// The interpolated attributes at a covered pixel.
    pub fn values(&self, x: u32, y: u32) -> Option<&[f64]> {
        let i = self.index(x, y).filter(|i| self.ids[*i].is_some())?;
        Some(&self.values[i * self.attributes..(i + 1) * self.attributes])
    }

    /// How many polygons (after culling, before the depth test) covered the centre of `(x, y)`.
    pub fn hits(&self, x: u32, y: u32) -> u32 {
        self.index(x, y).map_or(0, |i| self.hits[i])
    }

    /// The covered pixel `(x, y)` as a [`Sample`].
    pub fn sample(&self, x: u32, y: u32) -> Option<Sample<'_>> {
        let i = self.index(x, y)?;
        Some(Sample {
            x,
            y,
            id: self.ids[i]?,
            depth: self.depth[i],
            attributes: &self.values[i * self.attributes..(i + 1) * self.attributes],
        })
    }

    /// Visible triangle per pixel, row-major.
    pub fn ids(&self) -> &[Option<u32>] {
        &self.ids
    }

    /// Covering polygon count per pixel, row-major.
    pub fn hit_counts(&self) -> &[u32] {
        &self.hits
    }

    /// Depth per pixel, row-major (`+∞` where uncovered).
    pub fn depths(&self) -> &[f64] {
        &self.depth
    }

    /// Which pixels are covered, row-major.
    pub fn coverage(&self) -> Vec<bool> {
        self.ids.iter().map(Option::is_some).collect()
    }

    /// Number of covered pixels.
    pub fn covered_count(&self) -> usize {
        self.ids.iter().filter(|i| i.is_some()).count()
    }

    /// Number of pixels whose centre more than one polygon covered.
    pub fn double_hits(&self) -> usize {
        self.hits.iter().filter(|h| **h > 1).count()
    }

    /// Draws a mesh; returns the id of its first triangle (triangle `t` of the mesh gets id
    /// `first + t`; ids continue across draws). The mesh is validated first: on an error
    /// nothing is drawn.
    pub fn draw(&mut self, mesh: &ClipMesh<'_>, opts: &DrawOptions) -> Result<u32, ReferenceError> {
        let n = self.attributes;
        let expected = mesh.positions.len().saturating_mul(n);
        if mesh.attributes.len() != expected {
            return Err(ReferenceError::AttributeCount {
                expected,
                given: mesh.attributes.len(),
            });
        }
        for (v, p) in mesh.positions.iter().enumerate() {
            let a = &mesh.attributes[v * n..(v + 1) * n];
            if p.iter().chain(a).any(|c| !c.is_finite()) {
                return Err(ReferenceError::NonFinite { vertex: v });
            }
            if p.iter().any(|c| c.abs() > POSITION_LIMIT) {
                return Err(ReferenceError::OutOfRange { vertex: v });
            }
        }
        if let Some(t) = mesh
            .triangles
            .iter()
            .position(|t| t.iter().any(|i| *i as usize >= mesh.positions.len()))
        {
            return Err(ReferenceError::Index { triangle: t });
        }
        let first = self.next_id;
        self.next_id = u32::try_from(mesh.triangles.len())
            .ok()
            .and_then(|c| first.checked_add(c))
            .ok_or(ReferenceError::TooManyTriangles)?;
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let pos = tri.map(|i| mesh.positions[i as usize]);
            let attrs = tri.map(|i| &mesh.attributes[i as usize * n..(i as usize + 1) * n]);
            self.triangle(first + t as u32, pos, attrs, opts);
        }
        Ok(first)
    }

    fn triangle(&mut self, id: u32, pos: [[f64; 4]; 3], attrs: [&[f64]; 3], opts: &DrawOptions) {
        self.stats.triangles += 1;
        let (wf, hf) = (f64::from(self.width), f64::from(self.height));
        if pos
            .iter()
            .any(|c| c[2] + c[3] < 0.0 || c[3] < W_MIN || c[3] - c[2] < 0.0)
        {
            self.stats.clipped += 1;
        }
        let poly = clip(pos);
        // Project, merging consecutive equal points.
        let mut verts: Vec<PolyVertex> = Vec::with_capacity(poly.len());
        let mut screen: Vec<[f64; 2]> = Vec::with_capacity(poly.len());
        for v in &poly {
            let s = match opts.subpixel_bits {
                None => [
                    (v.c[0] / v.c[3] + 1.0) * 0.5 * wf,
                    (1.0 - v.c[1] / v.c[3]) * 0.5 * hf,
                ],
                Some(bits) => {
                    let g = f64::from(1u32 << bits.min(24));
                    let (x, y, w) = (v.c[0], v.c[1], v.c[3]);
                    [
                        floor_div((x + w) * wf * g + w, 2.0 * w) / g,
                        floor_div((w - y) * hf * g + w, 2.0 * w) / g,
                    ]
                }
            };
            if screen.last() != Some(&s) {
                screen.push(s);
                verts.push(*v);
            }
        }
        while screen.len() > 1 && screen.first() == screen.last() {
            screen.pop();
            verts.pop();
        }
        let area: f64 = if screen.len() < 3 {
            0.0
        } else {
            (1..screen.len() - 1)
                .map(|k| {
                    let a = [screen[k][0] - screen[0][0], screen[k][1] - screen[0][1]];
                    let b = [
                        screen[k + 1][0] - screen[0][0],
                        screen[k + 1][1] - screen[0][1],
                    ];
                    cross2(a, b)
                })
                .sum()
        };
        // Without a positive or negative area (zero, or NaN from an overflow) nothing is drawn.
        if area == 0.0 || area.is_nan() {
            self.stats.empty += 1;
            return;
        }
        let front = area < 0.0;
        let culled = match opts.cull {
            CullMode::None => false,
            CullMode::Back => !front,
            CullMode::Front => front,
        };
        if culled {
            self.stats.culled += 1;
            return;
        }
        let m = screen.len();
        let edges: Vec<Edge> = (0..m)
            .map(|k| {
                let (a, b) = (screen[k], screen[(k + 1) % m]);
                if front {
                    Edge::new(b, a)
                } else {
                    Edge::new(a, b)
                }
            })
            .collect();
        // Homogeneous screen coordinates of the original vertices.
        let hom = pos.map(|c| [(c[0] + c[3]) * 0.5 * wf, (c[3] - c[1]) * 0.5 * hf, c[3]]);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for s in &screen {
            for d in 0..2 {
                lo[d] = lo[d].min(s[d]);
                hi[d] = hi[d].max(s[d]);
            }
        }
        // Pixel range whose centres lie in the bounding box, clamped to the screen.
        let range = |lo: f64, hi: f64, size: u32| -> (u32, u32) {
            let a = (lo - 0.5).ceil().clamp(0.0, f64::from(size));
            let b = (hi - 0.5).floor().clamp(-1.0, f64::from(size) - 1.0);
            (a as u32, (b + 1.0) as u32)
        };
        let (x0, x1) = range(lo[0], hi[0], self.width);
        let (y0, y1) = range(lo[1], hi[1], self.height);
        let n = self.attributes;
        for y in y0..y1 {
            let cy = f64::from(y) + 0.5;
            for x in x0..x1 {
                let cx = f64::from(x) + 0.5;
                if !edges.iter().all(|e| e.covers(cx, cy)) {
                    continue;
                }
                self.stats.fragments += 1;
                let i = y as usize * self.width as usize + x as usize;
                self.hits[i] += 1;
                let affine = || affine_weights(&screen, &verts, [cx, cy]);
                let b = perspective_weights(&hom, cx, cy).unwrap_or_else(affine);
                let z: f64 = (0..3).map(|k| b[k] * pos[k][2]).sum();
                let w: f64 = (0..3).map(|k| b[k] * pos[k][3]).sum();
                let depth = (z / w + 1.0) * 0.5;
                let pass = match opts.depth {
                    DepthMode::Less => depth < self.depth[i],
                    DepthMode::None => true,
                };
                if !pass {
                    continue;
                }
                self.stats.written += 1;
                self.ids[i] = Some(id);
                self.depth[i] = depth;
                let wa = match opts.interpolation {
                    Interpolation::Perspective => b,
                    Interpolation::Affine => affine(),
                };
                for (a, out) in self.values[i * n..(i + 1) * n].iter_mut().enumerate() {
                    *out = (0..3).map(|k| wa[k] * attrs[k][a]).sum();
                }
            }
        }
    }

    /// Colours every pixel: `shade` for covered ones (attributes in, `0..255`-scale RGB out),
    /// `background` for the rest.
    pub fn shade<F: FnMut(&Sample<'_>) -> [f64; 3]>(
        &self,
        background: [f64; 3],
        mut shade: F,
    ) -> RefImage {
        let mut pixels = Vec::with_capacity(self.ids.len());
        for y in 0..self.height {
            for x in 0..self.width {
                pixels.push(self.sample(x, y).map_or(background, |s| shade(&s)));
            }
        }
        RefImage {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// Clip-space barycentrics of the original triangle at screen point `(cx, cy)`; `None` when
/// the triangle is seen edge-on there (not the case at a covered centre unless rounding says so).
fn perspective_weights(hom: &[[f64; 3]; 3], cx: f64, cy: f64) -> Option<[f64; 3]> {
    let u = hom.map(|h| [h[0] - cx * h[2], h[1] - cy * h[2]]);
    let c = [cross2(u[1], u[2]), cross2(u[2], u[0]), cross2(u[0], u[1])];
    let s = c[0] + c[1] + c[2];
    (s != 0.0 && s.is_finite()).then(|| c.map(|v| v / s))
}

/// Screen-space interpolation over the fan of the drawn polygon from its first vertex, as
/// weights of the original triangle's vertices.
fn affine_weights(screen: &[[f64; 2]], verts: &[PolyVertex], p: [f64; 2]) -> [f64; 3] {
    let mut best = (f64::NEG_INFINITY, [1.0 / 3.0; 3]);
    for k in 1..screen.len() - 1 {
        let (a, b, c) = (screen[0], screen[k], screen[k + 1]);
        let d = cross2([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
        if d == 0.0 {
            continue;
        }
        let rel = |q: [f64; 2]| [q[0] - p[0], q[1] - p[1]];
        let l = [
            cross2(rel(b), rel(c)) / d,
            cross2(rel(c), rel(a)) / d,
            cross2(rel(a), rel(b)) / d,
        ];
        let min = l[0].min(l[1]).min(l[2]);
        if min > best.0 {
            let v = [verts[0].b, verts[k].b, verts[k + 1].b];
            best = (
                min,
                core::array::from_fn(|i| (0..3).map(|j| l[j] * v[j][i]).sum()),
            );
        }
    }
    best.1
}

/// An `f64` RGB image on the `0..255` scale (the reference colours, not rounded).
#[derive(Debug, Clone, PartialEq)]
pub struct RefImage {
    width: u32,
    height: u32,
    pixels: Vec<[f64; 3]>,
}

impl RefImage {
    /// A `width x height` image filled with `fill`.
    pub fn new(width: u32, height: u32, fill: [f64; 3]) -> RefImage {
        RefImage {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// Packed 8-bit RGB as an image; `None` when `rgb` is not `3·width·height` bytes.
    pub fn from_rgb8(width: u32, height: u32, rgb: &[u8]) -> Option<RefImage> {
        (rgb.len() == 3 * width as usize * height as usize).then(|| RefImage {
            width,
            height,
            pixels: rgb
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]].map(f64::from))
                .collect(),
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[[f64; 3]] {
        &self.pixels
    }

    /// The pixel at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> Option<[f64; 3]> {
        (x < self.width && y < self.height)
            .then(|| self.pixels[y as usize * self.width as usize + x as usize])
    }

    /// Sets the pixel at `(x, y)` (ignored outside the image).
    pub fn set(&mut self, x: u32, y: u32, c: [f64; 3]) {
        if x < self.width && y < self.height {
            self.pixels[y as usize * self.width as usize + x as usize] = c;
        }
    }

    /// The ideal 8-bit image: every channel rounded half up and saturated to `0..=255`
    /// (NaN becomes 0), still as `f64`.
    pub fn rounded(&self) -> RefImage {
        RefImage {
            width: self.width,
            height: self.height,
            pixels: self
                .pixels
                .iter()
                .map(|p| p.map(|v| f64::from(to_u8(v))))
                .collect(),
        }
    }

    /// Packed 8-bit RGB, rounded as in [`RefImage::rounded`] (for PNG output).
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.pixels.iter().flat_map(|p| p.map(to_u8)).collect()
    }
}

fn to_u8(v: f64) -> u8 {
    // `as` saturates and maps NaN to 0.
    (v + 0.5).floor().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::ReferenceError;
    use std::string::ToString;

    #[test]
    fn error_messages() {
        let e = ReferenceError::AttributeCount {
            expected: 9,
            given: 8,
        };
        assert_eq!(e.to_string(), "attribute slice has 8 values, expected 9");
        let e = ReferenceError::Index { triangle: 4 };
        assert_eq!(e.to_string(), "triangle 4 has an index out of range");
        let e = ReferenceError::NonFinite { vertex: 2 };
        assert_eq!(e.to_string(), "vertex 2 is not finite");
        let e = ReferenceError::OutOfRange { vertex: 1 };
        assert_eq!(e.to_string(), "vertex 1 has a coordinate beyond 2^64");
        let e = ReferenceError::TooManyTriangles;
        assert_eq!(e.to_string(), "more than 2^32 triangles in a frame");
    }
}
