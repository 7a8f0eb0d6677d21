//! Homogeneous clipping (Sutherland–Hodgman) before the perspective divide.
//!
//! **Input:** a triangle of [`ClipVertex`]es and the set of planes some vertex is outside of
//! ([`Outcode::MUST_CLIP`] bits). **Output:** a convex polygon of at most [`MAX_POLYGON`]
//! [`ClippedVertex`]es, every one inside all requested planes, or an empty polygon. An input
//! vertex that survives is passed on unchanged; a new vertex is kept in wide homogeneous
//! coordinates (below) and projected by [`Viewport::project_clipped`].
//!
//! Planes, each as a signed distance that is `>= 0` inside, in this order: eye `w - 2^-16`,
//! near `z + w`, far `w - z`, and the guard band `K_x·w ± x`, `K_y·w ± y` (see
//! [`crate::pipeline::viewport`]). The view-volume side planes `±x <= w`, `±y <= w` are only used
//! for trivial rejection: inside the guard band the rasterizer's scissor does their job
//! exactly, without creating new vertices.
//!
//! **The eye plane first.** Every plane but the eye plane is homogeneous (`d(λp) = λ·d(p)`),
//! so for them a vertex may be stored at any positive scale. The eye plane `w >= 2^-16` is
//! not: it is applied first, to the input vertices, whose scale is the true one, and every
//! later vertex is a positive combination of vertices with `w >= 2^-16`, so it satisfies the
//! eye plane exactly whatever its stored scale.
//!
//! **Wide vertices, bit budget.** Input vertices are Q32.32 ([`crate::math::ClipPosition`]):
//! components below `2^63`. A new vertex on edge `(a, b)` is computed from the inside end `a`
//! towards the outside end `b` as the exact homogeneous point `P = a·(d_a - d_b) + (b - a)·d_a`,
//! then scaled by a power of two (exact when the scale grows, rounded half up when it shrinks)
//! so that its largest component has exactly 79 significant bits; the stored components are
//! `i128` below `2^80`. Distances are then below `2^95` (`K <= 2^14`) and the products below
//! `2^80·2^96 + 2^81·2^95 < 2^178`, computed exactly in a 256-bit integer. There is no
//! division: a homogeneous point needs no denominator.
//!
//! **Varyings.** A stored vertex is `λ` times its true point; `λ` (1 for an input vertex) is
//! carried along as a fifth lane, combined like the position and scaled with it (`λ <= w`, as
//! every point has `w >= 2^-16`, raw `2^16`, so it never sets the scale). The varyings of a new
//! vertex are interpolated at the parameter of the true point along the true edge,
//! `t = λ_b·d_a / (λ_a·(d_a - d_b) + λ_b·d_a)` (both terms exact in 256 bits, then shortened to
//! 63 bits: relative error below `2^-62`). `λ` itself is rounded to half a unit: when the true
//! point's largest component has `b` bits, the stored one 79, `λ >= 2^(78 - b)` and its
//! relative error is below `2^(b - 79)`. With varyings spanning at most `2^31` raw units, the
//! new vertex's varyings are within one raw unit of the exact ones while `b <= 48` (clip
//! coordinates below `2^16`), and within `2^(b - 48)` raw units beyond (at most `2^15` raw,
//! half a unit of the varying, for clip coordinates near `2^31`).
//!
//! **Exactness argument.** Every new vertex is the exact clipped vertex rounded to a relative
//! `2^-79` of its largest component (a vertex built on another new vertex, when two or more
//! planes cut the same edge chain, accumulates one such rounding per plane, at most seven).
//! After the last plane `|x|, |y| <= K·w` and `|z| <= w`, so the largest component is at most
//! `K·w <= 2^14·w` and `w` keeps at least 64 significant bits: the roundings move the
//! projection by less than `7·2^-64·(1 + K)·W·2^s < 2^-30` sub-pixel units, and
//! [`Viewport::project_clipped`] snaps the stored point exactly (correctly rounded, half up).
//! The snapped vertex is therefore within `1/2 + 2^-30` units of the exact projection and is
//! the correctly rounded one except next to a tie (tested against exact rational arithmetic in
//! `tests/suite/pipeline/clip_exact.rs`, where the worst distance is reported).
//!
//! **Watertightness.** The cuts on an edge depend only on the edge's two end points and the
//! planes in order (a plane cuts an edge only when an end point is outside it, so both
//! triangles sharing the edge request it), and a new vertex is always computed from the inside
//! end. Two triangles sharing an edge therefore create bit-identical vertices on it, and an
//! edge that is inside a plane is never touched by it. Rounding can leave a new vertex just
//! outside a plane; after the last plane every output vertex is moved onto every requested
//! plane it is outside of (`z = max(z, -w)` and so on), so the output is inside all of them.
//! A vertex exactly on a plane (`d = 0`) counts as inside and creates no new vertex.

use crate::math::Scalar;
use crate::pipeline::viewport::{Outcode, W_MIN};
use crate::pipeline::ClipVertex;
use crate::pipeline::Viewport;
use heapless::Vec;

/// Largest polygon the clipper can produce: a triangle cut by the seven clip planes.
pub const MAX_POLYGON: usize = 3 + 7;

/// Significant bits of the largest component of a new vertex.
const WIDE_BITS: u32 = 79;

/// A signed 256-bit integer `hi·2^128 + lo` (two's complement), for the products of
/// [`intersect`].
#[derive(Clone, Copy)]
struct I256 {
    hi: u128,
    lo: u128,
}

impl I256 {
    /// `a·b` exactly.
    fn mul(a: i128, b: i128) -> I256 {
        let (ua, ub) = (a.unsigned_abs(), b.unsigned_abs());
        let (a1, a0) = (ua >> 64, ua & u64::MAX as u128);
        let (b1, b0) = (ub >> 64, ub & u64::MAX as u128);
        let (p00, p01, p10, p11) = (a0 * b0, a0 * b1, a1 * b0, a1 * b1);
        let (mid, c1) = p01.overflowing_add(p10);
        let (lo, c2) = p00.overflowing_add(mid << 64);
        let hi = p11
            .wrapping_add(mid >> 64)
            .wrapping_add((c1 as u128) << 64)
            .wrapping_add(c2 as u128);
        let m = I256 { hi, lo };
        if (a < 0) != (b < 0) {
            m.neg()
        } else {
            m
        }
    }
    fn neg(self) -> I256 {
        let lo = (!self.lo).wrapping_add(1);
        let hi = (!self.hi).wrapping_add((lo == 0) as u128);
        I256 { hi, lo }
    }
    fn add(self, o: I256) -> I256 {
        let (lo, c) = self.lo.overflowing_add(o.lo);
        I256 {
            hi: self.hi.wrapping_add(o.hi).wrapping_add(c as u128),
            lo,
        }
    }
    fn is_neg(self) -> bool {
        self.hi >> 127 == 1
    }
    /// Sign and magnitude.
    fn abs(self) -> (bool, I256) {
        if self.is_neg() {
            (true, self.neg())
        } else {
            (false, self)
        }
    }
    /// Significant bits of a magnitude.
    fn bits(self) -> u32 {
        if self.hi != 0 {
            256 - self.hi.leading_zeros()
        } else {
            128 - self.lo.leading_zeros()
        }
    }
    /// A magnitude shifted right by `sh < 256`, truncated.
    fn shr(self, sh: u32) -> I256 {
        match sh {
            0 => self,
            1..=127 => I256 {
                hi: self.hi >> sh,
                lo: (self.lo >> sh) | (self.hi << (128 - sh)),
            },
            _ => I256 {
                hi: 0,
                lo: self.hi >> (sh - 128),
            },
        }
    }
    /// A magnitude shifted right by `1 <= sh < 256`, rounded half up.
    fn shr_round(self, sh: u32) -> u128 {
        let half = if sh > 128 {
            I256 {
                hi: 1 << (sh - 1 - 128),
                lo: 0,
            }
        } else {
            I256 {
                hi: 0,
                lo: 1 << (sh - 1),
            }
        };
        let v = self.add(half);
        if sh >= 128 {
            v.hi >> (sh - 128)
        } else {
            (v.lo >> sh) | (v.hi << (128 - sh))
        }
    }
}

/// A vertex of a clipped polygon: an input vertex unchanged, or a new vertex on a clip plane
/// in homogeneous coordinates at some positive scale (module docs: components below `2^80`).
///
/// ```
/// use fixel::math::ClipPosition;
/// use fixel::pipeline::clip::clip_triangle;
/// use fixel::pipeline::viewport::{Outcode, SubPixelBits, Viewport};
/// use fixel::pipeline::ClipVertex;
/// let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
/// let v = |x: f32, z: f32| ClipVertex::<0> { position: ClipPosition::from_f32([x, 0.0, z, 1.0]).unwrap(), varyings: [] };
/// let poly = clip_triangle(&vp, [v(-0.5, 0.0), v(0.5, 0.0), v(0.0, -3.0)], Outcode::NEAR);
/// assert!(poly[0].input().is_some());
/// let [x, _, z, w] = poly[2].position_bits();
/// assert!(poly[2].input().is_none() && z == -w && 3 * x == w); // x/w = 1/3 on z = -w
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClippedVertex<const N: usize> {
    position: [i128; 4],
    /// The stored scale `λ`: `position = λ·p` for the true point `p` (1 for an input vertex,
    /// up to rounding for a new one). `λ <= w` because every point has `w >= 2^-16`.
    scale: i128,
    input: bool,
    /// The varyings, interpolated along the clipped edges.
    pub varyings: [Scalar; N],
}

impl<const N: usize> ClippedVertex<N> {
    fn from_input(v: &ClipVertex<N>) -> Self {
        let p = v.position_bits();
        ClippedVertex {
            position: p.map(|c| c as i128),
            scale: 1,
            input: true,
            varyings: v.varyings,
        }
    }

    /// The homogeneous position `[x, y, z, w]`: raw Q32.32 for an input vertex, any positive
    /// multiple of the exact point (up to rounding) for a new one.
    pub fn position_bits(&self) -> [i128; 4] {
        self.position
    }

    /// The input vertex this is, unchanged (`None` for a vertex the clipper created).
    pub fn input(&self) -> Option<ClipVertex<N>> {
        if !self.input {
            return None;
        }
        // An input vertex keeps its i64 components (and the ClipPosition invariant).
        let position = crate::math::ClipPosition::from_bits(self.position.map(|c| c as i64))?;
        Some(ClipVertex {
            position,
            varyings: self.varyings,
        })
    }
}

/// A clipped polygon: at most [`MAX_POLYGON`] vertices in order, or none. It reads as a
/// slice of [`ClippedVertex`]es (`len`, `iter`, indexing).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Polygon<const N: usize>(Vec<ClippedVertex<N>, MAX_POLYGON>);

impl<const N: usize> Polygon<N> {
    /// The vertices.
    pub fn as_slice(&self) -> &[ClippedVertex<N>] {
        &self.0
    }
}

impl<const N: usize> core::ops::Deref for Polygon<N> {
    type Target = [ClippedVertex<N>];
    fn deref(&self) -> &[ClippedVertex<N>] {
        &self.0
    }
}

impl<'p, const N: usize> IntoIterator for &'p Polygon<N> {
    type Item = &'p ClippedVertex<N>;
    type IntoIter = core::slice::Iter<'p, ClippedVertex<N>>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The triangles of a polygon from [`triangulate`]: at most `MAX_POLYGON - 2` index triples
/// into its vertices. It reads as a slice of triples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Triangulation(Vec<[u8; 3], { MAX_POLYGON - 2 }>);

impl Triangulation {
    /// The index triples.
    pub fn as_slice(&self) -> &[[u8; 3]] {
        &self.0
    }
}

impl core::ops::Deref for Triangulation {
    type Target = [[u8; 3]];
    fn deref(&self) -> &[[u8; 3]] {
        &self.0
    }
}

impl<'t> IntoIterator for &'t Triangulation {
    type Item = &'t [u8; 3];
    type IntoIter = core::slice::Iter<'t, [u8; 3]>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

#[derive(Clone, Copy)]
enum Plane {
    WMin,
    Near,
    Far,
    Left,
    Right,
    Bottom,
    Top,
}

const PLANES: [(u16, Plane); 7] = [
    (Outcode::W_MIN, Plane::WMin),
    (Outcode::NEAR, Plane::Near),
    (Outcode::FAR, Plane::Far),
    (Outcode::GUARD_LEFT, Plane::Left),
    (Outcode::GUARD_RIGHT, Plane::Right),
    (Outcode::GUARD_BOTTOM, Plane::Bottom),
    (Outcode::GUARD_TOP, Plane::Top),
];

impl Plane {
    /// Components below `2^80`, `K <= 2^14`: every distance is below `2^95`.
    #[inline]
    fn distance(self, p: &[i128; 4], kx: i128, ky: i128) -> i128 {
        let [x, y, z, w] = *p;
        match self {
            // Applied first, to input vertices only (module docs).
            Plane::WMin => w - W_MIN as i128,
            Plane::Near => z + w,
            Plane::Far => w - z,
            Plane::Left => kx * w + x,
            Plane::Right => kx * w - x,
            Plane::Bottom => ky * w + y,
            Plane::Top => ky * w - y,
        }
    }

    /// Moves a vertex that rounding left just outside back onto the plane; `true` when it
    /// moved.
    fn clamp(self, p: &mut [i128; 4], kx: i128, ky: i128) -> bool {
        let w = p[3];
        let old = *p;
        match self {
            Plane::WMin => p[3] = p[3].max(W_MIN as i128),
            Plane::Near => p[2] = p[2].max(-w),
            Plane::Far => p[2] = p[2].min(w),
            Plane::Left => p[0] = p[0].max(-kx * w),
            Plane::Right => p[0] = p[0].min(kx * w),
            Plane::Bottom => p[1] = p[1].max(-ky * w),
            Plane::Top => p[1] = p[1].min(ky * w),
        }
        *p != old
    }
}

/// `a + (b - a)·num/den` rounded to nearest, for `0 <= num <= den`, `den > 0`.
#[inline(never)]
fn lerp(a: i32, b: i32, num: I256, den: I256) -> i32 {
    // Both shortened to 63 bits by the same shift (relative error of the parameter below
    // 2^-62). Then |b - a| < 2^32 and 0 <= num <= den < 2^63: the products fit i128; the
    // result lies between a and b, so it fits i32.
    let sh = den.bits().saturating_sub(63);
    let (num, den) = (num.shr(sh).lo as i128, den.shr(sh).lo as i128);
    if den == 0 {
        return a;
    }
    let d = (b as i128 - a as i128) * num;
    let q = (2 * d + den).div_euclid(2 * den);
    (a as i128 + q) as i32
}

/// `p` (position and scale) scaled by a power of two so that its largest component has
/// [`WIDE_BITS`] significant bits (magnitudes rounded half up when the scale shrinks).
#[inline]
fn normalize(p: [I256; 5]) -> [i128; 5] {
    let parts = p.map(I256::abs);
    let bits = parts.iter().map(|(_, m)| m.bits()).max().unwrap_or(0);
    if bits == 0 {
        return [0; 5];
    }
    let mut out = [0i128; 5];
    for (o, (neg, m)) in out.iter_mut().zip(parts) {
        let mag = if bits > WIDE_BITS {
            m.shr_round(bits - WIDE_BITS)
        } else {
            m.lo << (WIDE_BITS - bits)
        } as i128;
        *o = if neg { -mag } else { mag };
    }
    out
}

fn intersect<const N: usize>(
    a: &ClippedVertex<N>,
    b: &ClippedVertex<N>,
    da: i128,
    db: i128,
    plane: Plane,
    kx: i128,
    ky: i128,
) -> ClippedVertex<N> {
    let cut = cut_edge(
        [&a.position, &b.position],
        [a.scale, b.scale],
        [da, db],
        plane,
        [kx, ky],
    );
    let mut varyings = a.varyings;
    for (v, (va, vb)) in varyings
        .iter_mut()
        .zip(a.varyings.iter().zip(b.varyings.iter()))
    {
        *v = Scalar::from_bits(lerp(va.to_bits(), vb.to_bits(), cut.t_num, cut.t_den));
    }
    ClippedVertex {
        position: cut.position,
        scale: cut.scale,
        input: false,
        varyings,
    }
}

/// Where a plane cuts an edge: the new vertex's position and scale, and the varyings'
/// parameter `t_num / t_den` along the true edge.
struct Cut {
    position: [i128; 4],
    scale: i128,
    t_num: I256,
    t_den: I256,
}

/// The part of [`intersect`] that does not depend on the lane count: one copy in an image
/// whatever lane counts it clips.
#[inline(never)]
fn cut_edge(
    position: [&[i128; 4]; 2],
    scale: [i128; 2],
    [da, db]: [i128; 2],
    plane: Plane,
    [kx, ky]: [i128; 2],
) -> Cut {
    let (num, den) = (da, da - db);
    // The exact homogeneous point, den times a + (b - a)·num/den (module docs: below 2^178),
    // and its scale, the same combination of the ends' scales.
    let mut exact = [I256 { hi: 0, lo: 0 }; 5];
    for (i, e) in exact.iter_mut().enumerate() {
        let (pa, pb) = if i < 4 {
            (position[0][i], position[1][i])
        } else {
            (scale[0], scale[1])
        };
        *e = I256::mul(pa, den).add(I256::mul(pb - pa, num));
    }
    // The varyings' parameter along the true edge: the point is
    // (λ_a·(den - num)·a_true + λ_b·num·b_true) / λ, with λ = λ_a·(den - num) + λ_b·num.
    let t_num = I256::mul(num, scale[1]);
    let t_den = exact[4];
    let n = normalize(exact);
    let mut p = [n[0], n[1], n[2], n[3]];
    plane.clamp(&mut p, kx, ky);
    Cut {
        position: p,
        scale: n[4].max(1),
        t_num,
        t_den,
    }
}

/// Clips triangle `tri` against every plane in `planes` (a set of [`Outcode::MUST_CLIP`] bits).
///
/// Returns the clipped polygon (empty when nothing is left).
///
/// ```
/// use fixel::pipeline::clip::clip_triangle;
/// use fixel::math::ClipPosition;
/// use fixel::pipeline::ClipVertex;
/// use fixel::pipeline::viewport::{Outcode, SubPixelBits, Viewport};
/// let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
/// let v = |x: f32, z: f32| ClipVertex::<0> { position: ClipPosition::from_f32([x, 0.0, z, 1.0]).unwrap(), varyings: [] };
/// // One vertex in front of the near plane (z < -w): the triangle becomes a quad.
/// let poly = clip_triangle(&vp, [v(-0.5, 0.0), v(0.5, 0.0), v(0.0, -3.0)], Outcode::NEAR);
/// assert_eq!(poly.len(), 4);
/// assert!(poly.iter().all(|p| p.position_bits()[2] >= -p.position_bits()[3]));
/// ```
pub fn clip_triangle<const N: usize>(
    viewport: &Viewport,
    tri: [ClipVertex<N>; 3],
    planes: u16,
) -> Polygon<N> {
    let (kx, ky) = viewport.guard_band();
    let (kx, ky) = (kx as i128, ky as i128);
    let mut poly: Vec<ClippedVertex<N>, MAX_POLYGON> = Vec::new();
    for v in &tri {
        // Capacity is MAX_POLYGON >= 3.
        let _ = poly.push(ClippedVertex::from_input(v));
    }
    let mut next: Vec<ClippedVertex<N>, MAX_POLYGON> = Vec::new();
    for (bit, plane) in PLANES {
        if planes & bit == 0 || poly.is_empty() {
            continue;
        }
        next.clear();
        let n = poly.len();
        for i in 0..n {
            let a = &poly[i];
            let b = &poly[(i + 1) % n];
            let da = plane.distance(&a.position, kx, ky);
            let db = plane.distance(&b.position, kx, ky);
            if da >= 0 {
                let _ = next.push(*a);
            }
            if (da >= 0) != (db >= 0) {
                let v = if da >= 0 {
                    intersect(a, b, da, db, plane, kx, ky)
                } else {
                    intersect(b, a, db, da, plane, kx, ky)
                };
                // Each plane adds at most one vertex to a convex polygon; MAX_POLYGON counts
                // one per plane, so the push cannot fail.
                let _ = next.push(v);
            }
        }
        core::mem::swap(&mut poly, &mut next);
        if poly.len() < 3 {
            poly.clear();
        }
    }
    // A later plane's rounding can move a vertex made by an earlier plane just outside that
    // plane again; clamping every output vertex against every requested plane restores the
    // invariant (per vertex and deterministic, so shared edges stay bit-identical).
    for v in poly.iter_mut() {
        for (bit, plane) in PLANES {
            if planes & bit != 0 && plane.clamp(&mut v.position, kx, ky) {
                v.input = false;
            }
        }
    }
    Polygon(poly)
}

/// Triangulates a clipped polygon after snapping.
///
/// Snapping moves each vertex by up to half a sub-pixel unit, so a convex clipped polygon can
/// come out slightly non-convex (with `s = 0` and vertices a pixel apart, easily). A fan from
/// the first vertex would then contain a reversed piece and two pieces that overlap: a pixel
/// drawn twice. Ear clipping triangulates any simple polygon exactly, so the pieces cover the
/// snapped polygon once and keep its boundary (shared with neighbouring triangles) unchanged.
///
/// A polygon thinner than a sub-pixel unit can come out of snapping *self-intersecting*: two
/// of its edges that are not neighbours cross. Such a polygon has no coverage that pieces of
/// it reproduce once (its winding number is 2 or -1 next to the crossing, and ear clipping can
/// return overlapping pieces), so it is replaced by the convex hull of its
/// snapped vertices, triangulated as a fan: each pixel is covered at most once, and the hull
/// lies between the exact clipped polygon shrunk and grown by half a sub-pixel unit in `x` and
/// `y` (each snapped vertex is within that square of its exact vertex, and the exact polygon is
/// convex), so no pixel deeper than that inside the exact polygon is lost and none further
/// outside is drawn. A self-intersecting polygon whose signed area is zero has no orientation
/// and no pieces, like a degenerate snapped triangle.
///
/// `xy` are the snapped vertices (`|x|, |y| < 2^23`: every cross product is below `2^48` and
/// the doubled area of ten vertices below `2^52`, in `i64`). Returns index triples, each with
/// the polygon's orientation (the sign of its signed area). Vertices collinear with their two
/// neighbours are dropped first (below); a polygon of fewer than three vertices after that has
/// zero area and no pieces.
///
/// ```
/// use fixel::pipeline::clip::triangulate;
/// // Edges (0, 1) and (2, 3) cross, and the two lobes cancel: zero signed area, no pieces.
/// let bow_tie = [(0, 0), (8, 8), (8, 0), (0, 8)];
/// assert!(triangulate(&bow_tie).is_empty());
/// // One vertex moved: the crossing stays, the signed area is -8, and the pieces are the
/// // hull (0, 0), (8, 0), (8, 9), (0, 8) in the polygon's (clockwise) orientation.
/// let twisted = [(0, 0), (8, 9), (8, 0), (0, 8)];
/// assert_eq!(triangulate(&twisted).as_slice(), &[[3, 1, 2], [3, 2, 0]]);
/// ```
pub fn triangulate(xy: &[(i32, i32)]) -> Triangulation {
    let mut out = Vec::new();
    let n = xy.len().min(MAX_POLYGON);
    if n < 3 {
        return Triangulation(out);
    }
    let cross = |o: usize, a: usize, b: usize| -> i64 {
        let (ox, oy) = (xy[o].0 as i64, xy[o].1 as i64);
        (xy[a].0 as i64 - ox) * (xy[b].1 as i64 - oy)
            - (xy[a].1 as i64 - oy) * (xy[b].0 as i64 - ox)
    };
    let mut area = 0i64;
    for i in 1..n - 1 {
        area += cross(0, i, i + 1);
    }
    let sign = area.signum();
    let mut idx: Vec<u8, MAX_POLYGON> = (0..n as u8).collect();
    // Vertices collinear with their neighbours go first: a vertex between them changes
    // nothing, and a spike (the polygon doubling back along one line, when snapping puts three
    // nearly collinear vertices onto one line) covers no area; its two overlapping edges would
    // otherwise bound two pieces that overlap. Removing either keeps the signed area and the
    // pixels on every remaining edge (the same line, the same direction).
    while idx.len() >= 3 {
        let m = idx.len();
        let flat = (0..m).find(|&k| {
            cross(
                idx[(k + m - 1) % m] as usize,
                idx[k] as usize,
                idx[(k + 1) % m] as usize,
            ) == 0
        });
        let Some(k) = flat else { break };
        idx.remove(k);
    }
    if idx.len() < 3 {
        return Triangulation(out);
    }
    if !is_simple(&idx, &cross) {
        if sign != 0 {
            let hull = convex_hull(&idx, &cross, xy, sign);
            for k in 1..hull.len().saturating_sub(1) {
                let _ = out.push([hull[0], hull[k], hull[k + 1]]);
            }
        }
        return Triangulation(out);
    }
    while idx.len() > 3 {
        let m = idx.len();
        let mut ear = None;
        for k in 0..m {
            let (p, c, q) = (
                idx[(k + m - 1) % m] as usize,
                idx[k] as usize,
                idx[(k + 1) % m] as usize,
            );
            let turn = cross(p, c, q) * sign;
            if turn < 0 {
                continue;
            }
            // No other vertex inside or on the candidate ear (a zero-area ear has none inside).
            let blocked = turn > 0
                && idx.iter().map(|&j| j as usize).any(|j| {
                    j != p && j != c && j != q && {
                        let (d0, d1, d2) = (
                            cross(p, c, j) * sign,
                            cross(c, q, j) * sign,
                            cross(q, p, j) * sign,
                        );
                        d0 >= 0 && d1 >= 0 && d2 >= 0
                    }
                });
            if !blocked {
                ear = Some(k);
                break;
            }
        }
        // A simple polygon always has an ear (two-ears theorem); the fan below is only
        // reached if none was found.
        let Some(k) = ear else { break };
        let m = idx.len();
        let _ = out.push([idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]]);
        idx.remove(k);
    }
    // The last triangle, or the fan of what is left when no ear was found.
    for k in 1..idx.len() - 1 {
        let _ = out.push([idx[0], idx[k], idx[k + 1]]);
    }
    Triangulation(out)
}

/// Is the polygon `idx` (indices into `xy`) simple in the sense that matters here: no two of
/// its edges that are not neighbours properly cross? (Edges that only touch, as when two
/// vertices snap to one point, leave a polygon that ear clipping covers once.)
fn is_simple(idx: &[u8], cross: &impl Fn(usize, usize, usize) -> i64) -> bool {
    let m = idx.len();
    let at = |k: usize| idx[k % m] as usize;
    for i in 0..m {
        for j in i + 2..m {
            if i == 0 && j == m - 1 {
                continue; // neighbours through the closing edge
            }
            let (a, b, c, d) = (at(i), at(i + 1), at(j), at(j + 1));
            let apart = cross(a, b, c).signum() * cross(a, b, d).signum() >= 0
                || cross(c, d, a).signum() * cross(c, d, b).signum() >= 0;
            if !apart {
                return false;
            }
        }
    }
    true
}

/// The convex hull of the vertices `idx` (Andrew's monotone chain; no three hull vertices
/// collinear), in the orientation `sign` (the sign of `cross` along it).
fn convex_hull(
    idx: &[u8],
    cross: &impl Fn(usize, usize, usize) -> i64,
    xy: &[(i32, i32)],
    sign: i64,
) -> Vec<u8, { 2 * MAX_POLYGON }> {
    // Sorted by (x, y), by insertion: at most ten points, and no sort routine in the image.
    let mut pts: Vec<u8, MAX_POLYGON> = Vec::new();
    for &i in idx {
        let key = xy[i as usize];
        let at = pts
            .iter()
            .position(|&j| xy[j as usize] > key)
            .unwrap_or(pts.len());
        let _ = pts.insert(at, i);
    }
    let mut hull: Vec<u8, { 2 * MAX_POLYGON }> = Vec::new();
    // Lower chain left to right, then upper chain right to left, each turning with cross > 0.
    // The hull holds at most one more index than there are points (the first, repeated at
    // the end), so no push fails.
    for pass in 0..2 {
        let floor = if pass == 0 { 2 } else { hull.len() + 1 };
        let order: &mut dyn Iterator<Item = &u8> = if pass == 0 {
            &mut pts.iter()
        } else {
            &mut pts.iter().rev().skip(1)
        };
        for &p in order {
            while hull.len() >= floor {
                let l = hull.len();
                if cross(hull[l - 2] as usize, hull[l - 1] as usize, p as usize) > 0 {
                    break;
                }
                hull.pop();
            }
            let _ = hull.push(p);
        }
    }
    hull.pop();
    if sign < 0 {
        hull.reverse();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::triangulate;

    #[test]
    fn snapped_polygon_with_a_dent_is_triangulated_without_overlap() {
        // Snapping pushed (5, 2) inwards: the fan from (0, 0) would contain the reversed piece
        // (0,0),(10,10),(5,2) and overlap; ear clipping must not.
        let p = [(0, 0), (10, 0), (10, 10), (5, 2), (0, 10)];
        let tris = triangulate(&p);
        assert_eq!(tris.len(), 3);
        let area = |t: &[u8; 3]| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            (b.0 as i64 - a.0 as i64) * (c.1 as i64 - a.1 as i64)
                - (b.1 as i64 - a.1 as i64) * (c.0 as i64 - a.0 as i64)
        };
        let total: i64 = tris.iter().map(area).sum();
        let poly: i64 = (1..4u8).map(|i| area(&[0, i, i + 1])).sum();
        assert_eq!(total, poly);
        // Every piece has the polygon's orientation (or none): no reversed piece.
        assert!(tris.iter().all(|t| area(t).signum() * poly.signum() >= 0));
    }

    #[test]
    fn self_intersecting_polygon_is_covered_by_its_hull_once() {
        // Edges (1, 2) and (3, 0) cross; the lobes' doubled areas are 100 and -120, and the
        // hull is (0, 0), (10, 0), (12, 12), (0, 10), doubled area 240.
        let p = [(0, 0), (10, 0), (0, 10), (12, 12)];
        let tris = triangulate(&p);
        let area = |t: &[u8; 3]| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            (b.0 as i64 - a.0 as i64) * (c.1 as i64 - a.1 as i64)
                - (b.1 as i64 - a.1 as i64) * (c.0 as i64 - a.0 as i64)
        };
        assert_eq!(tris.len(), 2);
        // Clockwise like the polygon's signed area (-20), and together the hull.
        assert!(tris.iter().all(|t| area(t) < 0));
        assert_eq!(tris.iter().map(area).sum::<i64>(), -240);
    }

    #[test]
    fn convex_polygon_gives_n_minus_2_triangles() {
        let p = [(0, 0), (10, 0), (12, 5), (10, 10), (0, 10)];
        assert_eq!(triangulate(&p).len(), 3);
        assert!(triangulate(&p[..2]).is_empty());
    }
}
