//! Homogeneous clipping (Sutherland–Hodgman) before the perspective divide.
//!
//! **Input:** a triangle of [`ClipVertex`]es and the set of planes some vertex is outside of
//! ([`Outcode::MUST_CLIP`] bits). **Output:** a convex polygon of at most [`MAX_POLYGON`]
//! vertices, every one inside all requested planes, or an empty polygon.
//!
//! Planes, each as a signed distance that is `>= 0` inside (all in `i64`: `|K·w| < 2^45`):
//! near `z + w`, far `w - z`, eye `w - 2^-16`, and the guard band `K_x·w ± x`, `K_y·w ± y`
//! (see [`crate::pipeline::viewport`]). The view-volume side planes `±x <= w`, `±y <= w` are only used
//! for trivial rejection: inside the guard band the rasterizer's scissor does their job
//! exactly, without creating new vertices.
//!
//! **Watertightness.** A new vertex on edge `(a, b)` is always computed from the inside end
//! `a` towards the outside end `b`: `a + (b - a)·d_a / (d_a - d_b)`, exactly in `i128`
//! (`|b - a| < 2^32`, `d_a < 2^46`). Two triangles sharing an edge therefore create
//! bit-identical vertices on it, and an edge that is inside a plane is never touched by it.
//!
//! **Precision.** Homogeneous coordinates are scale-invariant, so the exact new position is
//! scaled by `2^k` (`k <= 30`) until its largest component has 30 significant bits, then each
//! component is rounded: the projected point moves by a relative `2^-30`, not by up to `1/w`
//! (without the scaling, a cut at `w ≈ 1` raw unit could move a vertex by hundreds of pixels and
//! fold the polygon). Varyings use the parameter `d_a / (d_a - d_b)` along the stored edge.
//! Rounding can leave a vertex one unit outside a plane; after the last plane every output
//! vertex is moved onto every requested plane it is outside of (`z = max(z, -w)` and so on), so
//! the output is inside all of them.
//! A vertex exactly on a plane (`d = 0`) counts as inside and creates no new vertex.

use crate::math::Scalar;
use crate::pipeline::viewport::{Outcode, W_MIN};
use crate::pipeline::ClipVertex;
use crate::pipeline::Viewport;
use heapless::Vec;

/// Largest polygon the clipper can produce: a triangle cut by the seven clip planes.
pub const MAX_POLYGON: usize = 3 + 7;

/// A clipped polygon: at most [`MAX_POLYGON`] vertices in order, or none. It reads as a
/// slice of [`ClipVertex`]es (`len`, `iter`, indexing).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Polygon<const N: usize>(Vec<ClipVertex<N>, MAX_POLYGON>);

impl<const N: usize> Polygon<N> {
    /// The vertices.
    pub fn as_slice(&self) -> &[ClipVertex<N>] {
        &self.0
    }
}

impl<const N: usize> core::ops::Deref for Polygon<N> {
    type Target = [ClipVertex<N>];
    fn deref(&self) -> &[ClipVertex<N>] {
        &self.0
    }
}

impl<'p, const N: usize> IntoIterator for &'p Polygon<N> {
    type Item = &'p ClipVertex<N>;
    type IntoIter = core::slice::Iter<'p, ClipVertex<N>>;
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
    Near,
    WMin,
    Far,
    Left,
    Right,
    Bottom,
    Top,
}

const PLANES: [(u16, Plane); 7] = [
    (Outcode::NEAR, Plane::Near),
    (Outcode::W_MIN, Plane::WMin),
    (Outcode::FAR, Plane::Far),
    (Outcode::GUARD_LEFT, Plane::Left),
    (Outcode::GUARD_RIGHT, Plane::Right),
    (Outcode::GUARD_BOTTOM, Plane::Bottom),
    (Outcode::GUARD_TOP, Plane::Top),
];

impl Plane {
    #[inline]
    fn distance(self, p: &[i32; 4], kx: i64, ky: i64) -> i64 {
        let (x, y, z, w) = (p[0] as i64, p[1] as i64, p[2] as i64, p[3] as i64);
        match self {
            Plane::Near => z + w,
            Plane::WMin => w - W_MIN as i64,
            Plane::Far => w - z,
            Plane::Left => kx * w + x,
            Plane::Right => kx * w - x,
            Plane::Bottom => ky * w + y,
            Plane::Top => ky * w - y,
        }
    }

    /// Moves a vertex that rounding left just outside back onto the plane.
    fn clamp(self, p: &mut [i32; 4], kx: i64, ky: i64) {
        let w = p[3] as i64;
        let sat = |v: i64| v.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
        match self {
            Plane::Near => p[2] = p[2].max(sat(-w)),
            Plane::WMin => p[3] = p[3].max(W_MIN),
            Plane::Far => p[2] = p[2].min(p[3]),
            Plane::Left => p[0] = p[0].max(sat(-kx * w)),
            Plane::Right => p[0] = p[0].min(sat(kx * w)),
            Plane::Bottom => p[1] = p[1].max(sat(-ky * w)),
            Plane::Top => p[1] = p[1].min(sat(ky * w)),
        }
    }
}

#[inline]
fn lerp(a: i32, b: i32, num: i128, den: i128) -> i32 {
    // |b - a| < 2^32 and 0 <= num < den < 2^47: the product fits easily; the result lies
    // between a and b, so it fits i32.
    let d = (b as i128 - a as i128) * num;
    let q = (2 * d + den).div_euclid(2 * den);
    (a as i128 + q) as i32
}

fn intersect<const N: usize>(
    a: &ClipVertex<N>,
    b: &ClipVertex<N>,
    da: i64,
    db: i64,
    plane: Plane,
    kx: i64,
    ky: i64,
) -> ClipVertex<N> {
    let (num, den) = (da as i128, (da - db) as i128);
    let pa = a.position_bits();
    let pb = b.position_bits();
    // Exact position numerators: p_i = P_i / den with P_i = a_i·den + (b_i - a_i)·num
    // (|a_i·den| < 2^31·2^47, |(b_i - a_i)·num| < 2^32·2^46: |P_i| < 2^79).
    let mut exact = [0i128; 4];
    for i in 0..4 {
        exact[i] = pa[i] as i128 * den + (pb[i] as i128 - pa[i] as i128) * num;
    }
    // Homogeneous coordinates are scale-invariant: scale the new vertex by 2^k so that its
    // largest component has about 30 significant bits before rounding. Rounding each component
    // to a raw unit then moves its projection by a relative 2^-30 instead of up to 1/w, so a
    // vertex with a tiny w cannot fold the polygon. k = 30 - bits(max |P_i| / den) <= 30, so
    // |P_i·2^k| < 2^(bits + 47)·2^(30 - bits) = 2^77 and the result is below 2^31.
    let largest =
        exact.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0) / den.unsigned_abs().max(1);
    let bits = 128 - largest.leading_zeros();
    let k = 30u32.saturating_sub(bits);
    let mut p = [0i32; 4];
    for i in 0..4 {
        let scaled = exact[i] << k;
        p[i] = (2 * scaled + den).div_euclid(2 * den) as i32;
    }
    plane.clamp(&mut p, kx, ky);
    let mut varyings = a.varyings;
    for (v, (va, vb)) in varyings
        .iter_mut()
        .zip(a.varyings.iter().zip(b.varyings.iter()))
    {
        *v = Scalar::from_bits(lerp(va.to_bits(), vb.to_bits(), num, den));
    }
    ClipVertex {
        position: crate::math::Vec4::from_bits(p[0], p[1], p[2], p[3]),
        varyings,
    }
}

/// Clips triangle `tri` against every plane in `planes` (a set of [`Outcode::MUST_CLIP`] bits).
///
/// Returns the clipped polygon (empty when nothing is left).
///
/// ```
/// use fixel::pipeline::clip::clip_triangle;
/// use fixel::math::Vec4;
/// use fixel::pipeline::ClipVertex;
/// use fixel::pipeline::viewport::{Outcode, SubPixelBits, Viewport};
/// let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
/// let v = |x: f32, z: f32| ClipVertex::<0> { position: Vec4::from_f32(x, 0.0, z, 1.0).unwrap(), varyings: [] };
/// // One vertex in front of the near plane (z < -w): the triangle becomes a quad.
/// let poly = clip_triangle(&vp, [v(-0.5, 0.0), v(0.5, 0.0), v(0.0, -3.0)], Outcode::NEAR);
/// assert_eq!(poly.len(), 4);
/// assert!(poly.iter().all(|p| p.position.z >= -p.position.w));
/// ```
pub fn clip_triangle<const N: usize>(
    viewport: &Viewport,
    tri: [ClipVertex<N>; 3],
    planes: u16,
) -> Polygon<N> {
    let (kx, ky) = viewport.guard_band();
    let mut poly: Vec<ClipVertex<N>, MAX_POLYGON> = Vec::new();
    for v in tri {
        // Capacity is MAX_POLYGON >= 3.
        let _ = poly.push(v);
    }
    let mut next: Vec<ClipVertex<N>, MAX_POLYGON> = Vec::new();
    for (bit, plane) in PLANES {
        if planes & bit == 0 || poly.is_empty() {
            continue;
        }
        next.clear();
        let n = poly.len();
        for i in 0..n {
            let a = &poly[i];
            let b = &poly[(i + 1) % n];
            let da = plane.distance(&a.position_bits(), kx, ky);
            let db = plane.distance(&b.position_bits(), kx, ky);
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
        let mut p = v.position_bits();
        for (bit, plane) in PLANES {
            if planes & bit != 0 {
                plane.clamp(&mut p, kx, ky);
            }
        }
        v.position = crate::math::Vec4::from_bits(p[0], p[1], p[2], p[3]);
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
/// `xy` are the snapped vertices (`|x|, |y| < 2^23`: every cross product is below `2^48` and
/// the doubled area of ten vertices below `2^52`, in `i64`). Returns index triples, each with
/// the polygon's orientation or zero area. A polygon that snapping made self-intersecting (a
/// vertex moved across a nearly collinear edge, which takes vertices within a sub-pixel unit of
/// another edge) has no exact answer; when no ear is left the rest falls back to the fan, whose
/// pieces can then overlap by less than one sub-pixel unit's width.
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
    fn convex_polygon_gives_n_minus_2_triangles() {
        let p = [(0, 0), (10, 0), (12, 5), (10, 10), (0, 10)];
        assert_eq!(triangulate(&p).len(), 3);
        assert!(triangulate(&p[..2]).is_empty());
    }
}
