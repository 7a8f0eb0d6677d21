//! Homogeneous clipping (Sutherland–Hodgman) before the perspective divide.
//!
//! **Input:** a triangle of [`ClipVertex`]es and the set of planes some vertex is outside of
//! ([`Outcode::MUST_CLIP`] bits). **Output:** a convex polygon of at most [`MAX_POLYGON`]
//! vertices, every one inside all requested planes, or an empty polygon.
//!
//! Planes, each as a signed distance that is `>= 0` inside (all in `i64`: `|K·w| < 2^45`):
//! near `z + w`, far `w - z`, eye `w - 2^-16`, and the guard band `K_x·w ± x`, `K_y·w ± y`
//! (see [`crate::viewport`]). The view-volume side planes `±x <= w`, `±y <= w` are only used
//! for trivial rejection: inside the guard band the rasterizer's scissor does their job
//! exactly, without creating new vertices.
//!
//! **Watertightness.** A new vertex on edge `(a, b)` is always computed from the inside end
//! `a` towards the outside end `b`: `a + (b - a)·d_a / (d_a - d_b)`, in `i128`
//! (`|b - a| < 2^32`, `d_a < 2^46`) and rounded to nearest. Two triangles sharing an edge
//! therefore create bit-identical vertices on it, and an edge that is inside a plane is never
//! touched by it. Rounding can leave a new vertex one unit outside its plane; it is then
//! moved onto the plane (`z = max(z, -w)` and so on), so the output is strictly inside.
//! A vertex exactly on a plane (`d = 0`) counts as inside and creates no new vertex.

use crate::math::Scalar;
use crate::shader::ClipVertex;
use crate::viewport::{Outcode, Viewport, W_MIN};
use heapless::Vec;

/// Largest polygon the clipper can produce: a triangle cut by the seven clip planes.
pub const MAX_POLYGON: usize = 3 + 7;

/// A clipped polygon.
pub type Polygon<const N: usize> = Vec<ClipVertex<N>, MAX_POLYGON>;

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
    let mut p = [0i32; 4];
    for i in 0..4 {
        p[i] = lerp(pa[i], pb[i], num, den);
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
/// use fixel::clip::clip_triangle;
/// use fixel::math::Vec4;
/// use fixel::shader::ClipVertex;
/// use fixel::viewport::{Outcode, SubPixelBits, Viewport};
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
    let mut poly: Polygon<N> = Vec::new();
    for v in tri {
        // Capacity is MAX_POLYGON >= 3.
        let _ = poly.push(v);
    }
    let mut next: Polygon<N> = Vec::new();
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
    poly
}
