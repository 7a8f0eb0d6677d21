//! The exact reference for clipped triangles (`crate::common::exact`), written from the
//! conventions, not from the library's code:
//!
//! - the visible part of a clip-space triangle is the triangle (as a set of 4D points
//!   `αA + βB + γC`, `α + β + γ = 1`, all `>= 0`) intersected with the seven clip half-spaces
//!   `w >= 1` (raw), `z >= -w`, `z <= w`, `|x| <= K_x·w`, `|y| <= K_y·w`. Every clip plane is
//!   affine in the barycentric coordinates, so the visible part is a convex polygon whose
//!   vertices are intersections of two constraint lines; each is computed by Cramer's rule from
//!   the original coefficients (no rounding, no growth: numerators below `2^96`) in big integers;
//! - each vertex is projected exactly (`screen_x = (x/w + 1)/2 · W`, y down) and snapped to
//!   `2^-s` pixel with round-half-up; the distance of the exact value from the nearest rounding
//!   tie is recorded (an implementation may round the other way within `1/16` of a tie);
//! - coverage of the snapped polygon is its winding number at every pixel centre, summed over
//!   the fan from its first vertex with the top-left rule on each (normalized) piece, so the
//!   rule is consistent for every orientation and shared diagonals cancel exactly;
//! - a snapped polygon that is not simple (after dropping vertices collinear with their
//!   neighbours, two edges that are not neighbours properly cross) is covered as its convex
//!   hull, found by gift wrapping, and not at all when its signed area is zero.
#![allow(dead_code)]

use crate::common::{raster_ref, Clip, Screen};
use fixel::pipeline::CullMode;
use std::cmp::Ordering;

/// A signed big integer (sign and little-endian `u32` magnitude, no leading zero limbs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Big {
    neg: bool,
    mag: Vec<u32>,
}

fn trim(m: &mut Vec<u32>) {
    while m.last() == Some(&0) {
        m.pop();
    }
}

fn cmp_mag(a: &[u32], b: &[u32]) -> Ordering {
    if a.len() != b.len() {
        return a.len().cmp(&b.len());
    }
    for k in (0..a.len()).rev() {
        if a[k] != b[k] {
            return a[k].cmp(&b[k]);
        }
    }
    Ordering::Equal
}

fn add_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(a.len().max(b.len()) + 1);
    let mut carry = 0u64;
    for k in 0..a.len().max(b.len()) {
        let s = *a.get(k).unwrap_or(&0) as u64 + *b.get(k).unwrap_or(&0) as u64 + carry;
        out.push(s as u32);
        carry = s >> 32;
    }
    out.push(carry as u32);
    trim(&mut out);
    out
}

/// `a - b` for `|a| >= |b|`.
fn sub_mag(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(a.len());
    let mut borrow = 0i64;
    for (k, &ak) in a.iter().enumerate() {
        let mut d = ak as i64 - *b.get(k).unwrap_or(&0) as i64 - borrow;
        borrow = 0;
        if d < 0 {
            d += 1 << 32;
            borrow = 1;
        }
        out.push(d as u32);
    }
    trim(&mut out);
    out
}

impl Big {
    pub fn zero() -> Big {
        Big {
            neg: false,
            mag: Vec::new(),
        }
    }
    pub fn from_i128(v: i128) -> Big {
        let mut m = v.unsigned_abs();
        let mut mag = Vec::new();
        while m != 0 {
            mag.push(m as u32);
            m >>= 32;
        }
        Big { neg: v < 0, mag }
    }
    pub fn signum(&self) -> i32 {
        if self.mag.is_empty() {
            0
        } else if self.neg {
            -1
        } else {
            1
        }
    }
    pub fn is_zero(&self) -> bool {
        self.mag.is_empty()
    }
    fn norm(mut self) -> Big {
        trim(&mut self.mag);
        if self.mag.is_empty() {
            self.neg = false;
        }
        self
    }
    pub fn neg(&self) -> Big {
        Big {
            neg: !self.neg,
            mag: self.mag.clone(),
        }
        .norm()
    }
    pub fn add(&self, o: &Big) -> Big {
        if self.neg == o.neg {
            return Big {
                neg: self.neg,
                mag: add_mag(&self.mag, &o.mag),
            }
            .norm();
        }
        match cmp_mag(&self.mag, &o.mag) {
            Ordering::Less => Big {
                neg: o.neg,
                mag: sub_mag(&o.mag, &self.mag),
            }
            .norm(),
            _ => Big {
                neg: self.neg,
                mag: sub_mag(&self.mag, &o.mag),
            }
            .norm(),
        }
    }
    pub fn sub(&self, o: &Big) -> Big {
        self.add(&o.neg())
    }
    pub fn mul(&self, o: &Big) -> Big {
        let mut out = vec![0u32; self.mag.len() + o.mag.len() + 1];
        for (i, &a) in self.mag.iter().enumerate() {
            let mut carry = 0u64;
            for (j, &b) in o.mag.iter().enumerate() {
                let t = out[i + j] as u64 + a as u64 * b as u64 + carry;
                out[i + j] = t as u32;
                carry = t >> 32;
            }
            let mut k = i + o.mag.len();
            while carry != 0 {
                let t = out[k] as u64 + carry;
                out[k] = t as u32;
                carry = t >> 32;
                k += 1;
            }
        }
        Big {
            neg: self.neg != o.neg,
            mag: out,
        }
        .norm()
    }
    pub fn mul_i(&self, k: i128) -> Big {
        self.mul(&Big::from_i128(k))
    }
    fn bits(&self) -> u32 {
        match self.mag.last() {
            None => 0,
            Some(&top) => 32 * (self.mag.len() as u32 - 1) + (32 - top.leading_zeros()),
        }
    }
    fn bit(&self, k: u32) -> bool {
        self.mag
            .get((k / 32) as usize)
            .is_some_and(|l| (l >> (k % 32)) & 1 == 1)
    }
    /// `(floor(self / d), self - d·floor(self / d))` for `d > 0`.
    pub fn div_floor(&self, d: &Big) -> (Big, Big) {
        assert!(d.signum() > 0);
        // Magnitude long division, then adjust for the sign.
        let mut q = vec![0u32; self.mag.len() + 1];
        let mut r = Big::zero();
        for k in (0..self.bits()).rev() {
            r = r.add(&r);
            if self.bit(k) {
                r = r.add(&Big::from_i128(1));
            }
            if cmp_mag(&r.mag, &d.mag) != Ordering::Less {
                r = r.sub(d);
                q[(k / 32) as usize] |= 1 << (k % 32);
            }
        }
        let q = Big { neg: false, mag: q }.norm();
        if !self.neg || r.is_zero() {
            let q = if self.neg { q.neg() } else { q };
            return (q, r);
        }
        // -(|n|) = -(q·d + r) = (-q - 1)·d + (d - r)
        (q.neg().sub(&Big::from_i128(1)), d.sub(&r))
    }
    pub fn to_i128(&self) -> i128 {
        assert!(self.bits() < 127, "value too large for i128");
        let mut m = 0i128;
        for &l in self.mag.iter().rev() {
            m = (m << 32) | l as i128;
        }
        if self.neg {
            -m
        } else {
            m
        }
    }
    pub fn to_f64(&self) -> f64 {
        let mut m = 0f64;
        for &l in self.mag.iter().rev() {
            m = m * 4294967296.0 + l as f64;
        }
        if self.neg {
            -m
        } else {
            m
        }
    }
}

/// A constraint line in barycentric coordinates `(α, β)` (`γ = 1 - α - β`):
/// `a·α + b·β + c >= 0` inside.
#[derive(Clone, Copy, Debug)]
struct Line {
    a: i128,
    b: i128,
    c: i128,
}

impl Line {
    /// The affine function with values `d` at A, B, C.
    fn from_values(d: [i128; 3]) -> Line {
        Line {
            a: d[0] - d[2],
            b: d[1] - d[2],
            c: d[2],
        }
    }
}

/// A polygon vertex: homogeneous barycentric coordinates `(b0, b1, b2)` with a positive sum.
#[derive(Clone, Debug)]
struct BVert {
    b: [Big; 3],
}

fn meet(l: Line, m: Line) -> BVert {
    // α = (b_l c_m - b_m c_l) / D, β = (c_l a_m - c_m a_l) / D, D = a_l b_m - a_m b_l
    // (|coefficients| < 2^48: every product below 2^97).
    let d = Big::from_i128(l.a)
        .mul_i(m.b)
        .sub(&Big::from_i128(m.a).mul_i(l.b));
    let na = Big::from_i128(l.b)
        .mul_i(m.c)
        .sub(&Big::from_i128(m.b).mul_i(l.c));
    let nb = Big::from_i128(l.c)
        .mul_i(m.a)
        .sub(&Big::from_i128(m.c).mul_i(l.a));
    assert!(
        !d.is_zero(),
        "parallel constraint lines cross a polygon edge"
    );
    let ng = d.sub(&na).sub(&nb);
    let mut b = [na, nb, ng];
    if d.signum() < 0 {
        b = b.map(|x| x.neg());
    }
    BVert { b }
}

fn eval(l: Line, v: &BVert) -> Big {
    // a·α + b·β + c·(α + β + γ) in the homogeneous coordinates.
    let s = v.b[0].add(&v.b[1]).add(&v.b[2]);
    v.b[0].mul_i(l.a).add(&v.b[1].mul_i(l.b)).add(&s.mul_i(l.c))
}

/// One snapped vertex of the exact clipped polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactVertex {
    /// Snapped position in half sub-pixel units (`2^-(s+1)` px, even), as the library stores it.
    pub xy: [i128; 2],
    /// Exact projection in sub-pixel units (f64 approximation, for error reports).
    pub exact: [f64; 2],
    /// Distance of the exact value from the nearest rounding tie, in sub-pixel units
    /// (0.5 = exactly on the grid).
    pub tie: f64,
}

/// A clip plane's signed distance (inside `>= 0`) of a point, given `K_x` and `K_y`.
type PlaneFn = fn(&[i128; 4], i128, i128) -> i128;

/// The exact clipped polygon of `tri` (raw Q16.16 clip coordinates), snapped.
pub fn exact_polygon(scr: Screen, tri: [Clip; 3]) -> Vec<ExactVertex> {
    let (kx, ky) = scr.guard();
    let t = tri.map(|v| v.map(|c| c as i128));
    let (kx, ky) = (kx as i128, ky as i128);
    let planes: [PlaneFn; 7] = [
        |p, _, _| p[3] - 1,
        |p, _, _| p[2] + p[3],
        |p, _, _| p[3] - p[2],
        |p, kx, _| kx * p[3] + p[0],
        |p, kx, _| kx * p[3] - p[0],
        |p, _, ky| ky * p[3] + p[1],
        |p, _, ky| ky * p[3] - p[1],
    ];
    let one = Big::from_i128(1);
    let z = Big::zero();
    // Vertex with the line of its outgoing edge: A (edge AB on γ = 0), B (BC on α = 0),
    // C (CA on β = 0).
    let ga = Line { a: -1, b: -1, c: 1 };
    let al = Line { a: 1, b: 0, c: 0 };
    let be = Line { a: 0, b: 1, c: 0 };
    let mut poly: Vec<(BVert, Line)> = vec![
        (
            BVert {
                b: [one.clone(), z.clone(), z.clone()],
            },
            ga,
        ),
        (
            BVert {
                b: [z.clone(), one.clone(), z.clone()],
            },
            al,
        ),
        (
            BVert {
                b: [z.clone(), z.clone(), one.clone()],
            },
            be,
        ),
    ];
    for f in planes {
        if poly.is_empty() {
            break;
        }
        let pl = Line::from_values(t.map(|v| f(&v, kx, ky)));
        let d: Vec<i32> = poly.iter().map(|(v, _)| eval(pl, v).signum()).collect();
        let n = poly.len();
        let mut next = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            let (u, l) = &poly[i];
            if d[i] >= 0 {
                next.push((u.clone(), *l));
            }
            if (d[i] >= 0) != (d[j] >= 0) {
                let x = meet(*l, pl);
                if d[i] >= 0 {
                    // u inside, v outside: leave along the plane.
                    next.last_mut().unwrap().1 = *l;
                    next.push((x, pl));
                } else {
                    next.push((x, *l));
                }
            }
        }
        poly = if next.len() >= 3 { next } else { Vec::new() };
    }
    let f = 1i128 << scr.s;
    poly.iter()
        .map(|(v, _)| {
            let h: Vec<Big> = (0..4)
                .map(|k| {
                    v.b[0]
                        .mul_i(t[0][k])
                        .add(&v.b[1].mul_i(t[1][k]))
                        .add(&v.b[2].mul_i(t[2][k]))
                })
                .collect();
            let (x, y, w) = (&h[0], &h[1], &h[3]);
            assert!(w.signum() > 0, "a visible vertex has w <= 0");
            let w2 = w.add(w);
            let mut xy = [0i128; 2];
            let mut exact = [0f64; 2];
            let mut tie = f64::MAX;
            for (k, num) in [
                x.add(w).mul_i(scr.w as i128 * f),
                w.sub(y).mul_i(scr.h as i128 * f),
            ]
            .iter()
            .enumerate()
            {
                // round half up of num / 2w: floor((num + w) / 2w); remainder r of that
                // division: the value is r / 2w past the tie below.
                let (q, r) = num.add(w).div_floor(&w2);
                let r = r.to_f64() / w2.to_f64();
                xy[k] = 2 * q.to_i128();
                exact[k] = q.to_i128() as f64 - 0.5 + r;
                tie = tie.min(r.min(1.0 - r));
            }
            ExactVertex { xy, exact, tie }
        })
        .collect()
}

/// Winding number of the snapped polygon at every pixel centre (top-left rule).
pub fn winding(scr: Screen, poly: &[[i128; 2]]) -> Vec<i32> {
    let mut wind = vec![0i32; scr.pixels()];
    if poly.len() < 3 {
        return wind;
    }
    let area = |a: [i128; 2], b: [i128; 2], c: [i128; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    };
    for k in 2..poly.len() {
        let tri = [poly[0], poly[k - 1], poly[k]];
        let sign = area(tri[0], tri[1], tri[2]).signum() as i32;
        let mut hits = vec![0u32; scr.pixels()];
        raster_ref(scr, tri, CullMode::None, &mut hits);
        for (w, h) in wind.iter_mut().zip(hits) {
            *w += sign * h as i32;
        }
    }
    // Orient so that the polygon's interior counts positive.
    let total: i32 = wind.iter().map(|w| w.signum()).sum();
    if total < 0 {
        for w in wind.iter_mut() {
            *w = -*w;
        }
    }
    wind
}

fn cross(o: [i128; 2], a: [i128; 2], b: [i128; 2]) -> i128 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// `poly` without the vertices collinear with their two neighbours (repeatedly), and whether
/// the rest is simple: no two edges that are not neighbours cross (touching is allowed).
pub fn simple_polygon(poly: &[[i128; 2]]) -> (Vec<[i128; 2]>, bool) {
    let mut p = poly.to_vec();
    while p.len() >= 3 {
        let m = p.len();
        match (0..m).find(|&k| cross(p[(k + m - 1) % m], p[k], p[(k + 1) % m]) == 0) {
            Some(k) => {
                p.remove(k);
            }
            None => break,
        }
    }
    if p.len() < 3 {
        return (Vec::new(), true);
    }
    let m = p.len();
    for i in 0..m {
        for j in 0..m {
            let neighbours = j == i || j == (i + 1) % m || i == (j + 1) % m;
            if neighbours {
                continue;
            }
            let (a, b, c, d) = (p[i], p[(i + 1) % m], p[j], p[(j + 1) % m]);
            let crossing = cross(a, b, c).signum() * cross(a, b, d).signum() < 0
                && cross(c, d, a).signum() * cross(c, d, b).signum() < 0;
            if crossing {
                return (p, false);
            }
        }
    }
    (p, true)
}

/// The convex hull of `pts` by gift wrapping, counter-clockwise (in the `cross > 0` sense),
/// from the smallest point; fewer than three points when they are collinear.
pub fn hull(pts: &[[i128; 2]]) -> Vec<[i128; 2]> {
    let Some(&start) = pts.iter().min() else {
        return Vec::new();
    };
    let mut out = vec![start];
    let mut cur = start;
    loop {
        // The next hull vertex: every point on the left of (cur, next) or on the segment.
        let mut next = cur;
        for &q in pts {
            if q == cur {
                continue;
            }
            let c = cross(cur, next, q);
            let further = (q[0] - cur[0]).pow(2) + (q[1] - cur[1]).pow(2)
                > (next[0] - cur[0]).pow(2) + (next[1] - cur[1]).pow(2);
            if next == cur || c < 0 || (c == 0 && further) {
                next = q;
            }
        }
        if next == start || next == cur || out.len() > pts.len() {
            break;
        }
        out.push(next);
        cur = next;
    }
    out
}

/// Coverage of a snapped polygon: its winding number at every pixel centre when it is simple,
/// else its convex hull's (nothing when its signed area is zero). Also says whether the hull
/// was taken.
pub fn snapped_cover(scr: Screen, poly: &[[i128; 2]]) -> (Vec<i32>, bool) {
    let (reduced, simple) = simple_polygon(poly);
    if simple {
        return (winding(scr, poly), false);
    }
    let area: i128 = (1..reduced.len() - 1)
        .map(|k| cross(reduced[0], reduced[k], reduced[k + 1]))
        .sum();
    if area == 0 {
        return (vec![0; scr.pixels()], true);
    }
    (winding(scr, &hull(&reduced)), true)
}

/// The exact reference coverage of one clip-space triangle (culling off): per pixel, the
/// coverage of its exactly clipped, snapped polygon ([`snapped_cover`]), and the smallest
/// distance of a vertex from a rounding tie (sub-pixel units).
pub fn exact_cover(scr: Screen, tri: [Clip; 3]) -> (Vec<i32>, f64) {
    let poly = exact_polygon(scr, tri);
    let tie = poly.iter().map(|v| v.tie).fold(0.5, f64::min);
    let xy: Vec<[i128; 2]> = poly.iter().map(|v| v.xy).collect();
    (snapped_cover(scr, &xy).0, tie)
}
