//! Helpers for the hard-case suite and the property tests (`crate::common::hard`).
//!
//! - [`Probe`]: a "colour" that records whether a pixel was written and the varyings the
//!   fragment shader received there, so interpolation can be checked pixel by pixel.
//! - [`VTable`]: a vertex shader that feeds arbitrary clip positions *and* varyings through the
//!   public mesh path.
//! - [`render_probe`]: one render; with a full-screen tile the caller's depth buffer is the
//!   frame's depth buffer afterwards, so stored depth is observable too.
//! - [`pipeline_pieces`]: the triangles the pipeline rasterizes for one clip triangle, built from
//!   the library's public `clip_triangle` and `Viewport::project` (each checked separately
//!   against exact arithmetic), so that setup and raster can be compared pixel-exactly with the
//!   i128 reference ([`raster_ref`]) and with exact plane values ([`exact_lane`]).
//! - [`f64_cover`]: f64 geometry for clipping (near, eye, far, then projection), classifying
//!   pixel centres as certainly in, certainly out, or within the rounding margin of an edge.
#![allow(dead_code)]

use crate::common::clip_position;
use crate::common::{raster_ref, Clip, Screen};
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::PixelColor;
use fixel::host::StrictTarget;
use fixel::math::Scalar;
use fixel::math::Vec3;
use fixel::mesh::VertexAttributes;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::clip::{clip_triangle, ClippedVertex};
use fixel::pipeline::viewport::{Outcode, ScreenVertex};
use fixel::pipeline::DepthFormat;
use fixel::pipeline::{ClipVertex, CullMode, DepthState, DepthTest, RenderState, Renderer, Stats};
use fixel::prelude::*;

/// What one pixel received: written or not, and the varyings the fragment shader saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Probe<const N: usize> {
    pub hit: bool,
    pub v: [i32; N],
}

impl<const N: usize> Default for Probe<N> {
    fn default() -> Self {
        Probe {
            hit: false,
            v: [0; N],
        }
    }
}

impl<const N: usize> PixelColor for Probe<N> {
    type Raw = ();
}

/// Fragment shader recording the raw Q16.16 varyings.
pub struct Record;

impl<const N: usize> FragmentShader<N, Probe<N>> for Record {
    fn shade(&self, v: &[Scalar; N]) -> Option<Probe<N>> {
        Some(Probe {
            hit: true,
            v: v.map(|s| s.to_bits()),
        })
    }
}

/// Vertex `i` (mesh position `(i, 0, 0)` in raw bits) is shaded to `table[i]`.
pub struct VTable<'a, const N: usize>(pub &'a [(Clip, [i32; N])]);

impl<const N: usize> VertexShader<N> for VTable<'_, N> {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<N>> {
        let (p, a) = self.0.get(v.position.x.to_bits() as usize)?;
        Some(ClipVertex {
            position: clip_position(*p),
            varyings: a.map(Scalar::from_bits),
        })
    }
}

/// A clip vertex with varyings, as the library's clipper takes it.
pub fn cv<const N: usize>(p: Clip, a: [i32; N]) -> ClipVertex<N> {
    ClipVertex {
        position: clip_position(p),
        varyings: a.map(Scalar::from_bits),
    }
}

/// A rendered frame: per-pixel probes (through a [`StrictTarget`]: no overdraw, nothing
/// outside the screen, bulk flushes only), the depth buffer (full-screen tile only) and stats.
pub struct ProbeFrame<const N: usize, S> {
    pub px: Vec<Probe<N>>,
    pub depth: Vec<S>,
    pub stats: Stats,
}

impl<const N: usize, S> ProbeFrame<N, S> {
    pub fn hits(&self) -> Vec<u32> {
        self.px.iter().map(|p| p.hit as u32).collect()
    }
}

/// Renders `tris` over `verts` with `tile`-sized tiles.
pub fn render_probe<const N: usize, D: DepthFormat>(
    scr: Screen,
    tile: (u32, u32),
    verts: &[(Clip, [i32; N])],
    tris: &[[u32; 3]],
    state: &RenderState,
) -> ProbeFrame<N, D::Stored> {
    let n = (tile.0 * tile.1) as usize;
    let mut color = vec![Probe::<N>::default(); n];
    let mut depth = vec![D::CLEAR; n];
    let mut target = StrictTarget::<Probe<N>>::new(scr.w, scr.h);
    let ids: Vec<Vec3> = (0..verts.len() as i32)
        .map(|i| Vec3::from_bits(i, 0, 0))
        .collect();
    let mesh = Mesh::new(&ids, Indices::U32(tris)).unwrap();
    let vs = VTable(verts);
    let stats = {
        let mut r = Renderer::<Probe<N>, D>::new(
            scr.viewport(),
            Size::new(tile.0, tile.1),
            &mut color,
            &mut depth,
        )
        .unwrap();
        r.render(&mut target, |t| t.draw(&mesh, &vs, &Record, state))
            .unwrap_or_else(|e| panic!("render: {e:?}"));
        *r.stats()
    };
    assert!(target.complete(), "some pixel was never flushed");
    let full = tile == (scr.w, scr.h);
    ProbeFrame {
        px: target.frame.pixels().to_vec(),
        depth: if full { depth } else { Vec::new() },
        stats,
    }
}

/// Depth test Always without writes: coverage only.
pub fn always(cull: CullMode) -> RenderState {
    RenderState::DEFAULT
        .with_cull(cull)
        .with_depth(DepthState::new(DepthTest::Always, false))
}

// ---------------------------------------------------------------------------------------------
// Snapping, checked against exact arithmetic.

/// Exact window position of `v` in sub-pixel units (`2^-s` px) as the rational `(nx, ny) / d`.
fn exact_sub(scr: Screen, v: &Clip) -> (i128, i128, i128) {
    let (x, y, w) = (v[0] as i128, v[1] as i128, v[3] as i128);
    let f = 1i128 << scr.s;
    (
        (x + w) * scr.w as i128 * f,
        (w - y) * scr.h as i128 * f,
        2 * w,
    )
}

/// True when the library's snapped coordinate `got` (sub-pixel units) is the documented result
/// for `n / d`: rounded half up, or either neighbour when `n / d` lies within `2^-8` of a tie
/// (`fixel::pipeline::viewport`: the normalization of the clip position).
pub fn snap_ok(got: i128, n: i128, d: i128) -> bool {
    let up = (2 * n + d).div_euclid(2 * d);
    if got == up {
        return true;
    }
    // Distance of n/d from the tie floor(n/d) + 1/2, in units of 1/(2d).
    let dist = (2 * n.rem_euclid(d) - d).abs();
    let floor = n.div_euclid(d);
    (got == floor || got == floor + 1) && dist * 256 <= 2 * d
}

/// Projects with the library and asserts the result is the documented rounding of the exact
/// position; returns it in half sub-pixel units.
pub fn project_checked<const N: usize>(scr: Screen, v: &ClipVertex<N>) -> ScreenVertex<N> {
    let p = scr.viewport().project(v);
    // Q32.32: exact_sub is scale-invariant.
    let b = v.position_bits();
    let (nx, ny, d) = exact_sub(scr, &b);
    assert!(
        p.x % 2 == 0
            && p.y % 2 == 0
            && p.x.unsigned_abs() < 1 << 23
            && p.y.unsigned_abs() < 1 << 23,
        "projected {p:?} outside the exact range"
    );
    assert!(
        snap_ok(p.x as i128 / 2, nx, d) && snap_ok(p.y as i128 / 2, ny, d),
        "{b:?} projects to ({}, {}), exact ({nx}/{d}, {ny}/{d})",
        p.x,
        p.y
    );
    p
}

/// [`project_checked`] for a vertex of a clipped polygon (`Viewport::project_clipped`): the
/// documented rounding of the stored homogeneous point (exact round-half-up for a new vertex).
pub fn project_clipped_checked<const N: usize>(
    scr: Screen,
    v: &ClippedVertex<N>,
) -> ScreenVertex<N> {
    if let Some(input) = v.input() {
        return project_checked(scr, &input);
    }
    let p = scr.viewport().project_clipped(v);
    let [x, y, _, w] = v.position_bits();
    let f = 1i128 << scr.s;
    let (nx, ny, d) = (
        (x + w) * scr.w as i128 * f,
        (w - y) * scr.h as i128 * f,
        2 * w,
    );
    let up = |n: i128| (2 * n + d).div_euclid(2 * d);
    assert!(
        p.x.unsigned_abs() < 1 << 23 && p.y.unsigned_abs() < 1 << 23,
        "projected {p:?} outside the exact range"
    );
    assert_eq!(
        (p.x as i128 / 2, p.y as i128 / 2),
        (up(nx), up(ny)),
        "{:?} projects to ({}, {})",
        v.position_bits(),
        p.x,
        p.y
    );
    p
}

/// The pipeline's outcode rules, written from the docs: the planes a triangle is clipped
/// against, or `None` when it is trivially rejected.
pub fn planes_for(scr: Screen, tri: &[Clip; 3]) -> Option<u16> {
    let (kx, ky) = scr.guard();
    let code = |v: &Clip| {
        let (x, y, z, w) = (v[0], v[1], v[2], v[3]);
        let mut c = 0u16;
        for (out, bit) in [
            (x < -w, Outcode::LEFT),
            (x > w, Outcode::RIGHT),
            (y < -w, Outcode::BOTTOM),
            (y > w, Outcode::TOP),
            (z < -w, Outcode::NEAR),
            (z > w, Outcode::FAR),
            (w < 1, Outcode::W_MIN),
            (x < -kx * w, Outcode::GUARD_LEFT),
            (x > kx * w, Outcode::GUARD_RIGHT),
            (y < -ky * w, Outcode::GUARD_BOTTOM),
            (y > ky * w, Outcode::GUARD_TOP),
        ] {
            c |= out as u16 * bit;
        }
        c
    };
    let c = tri.map(|v| code(&v));
    if c[0] & c[1] & c[2] & Outcode::REJECT != 0 {
        return None;
    }
    Some((c[0] | c[1] | c[2]) & Outcode::MUST_CLIP)
}

/// Distances (inside when `>= 0`) of a clipped vertex's homogeneous position from every clip
/// plane, at the library's scale: raw Q32.32 for an input vertex, a positive multiple of it
/// (`λ >= 1`) for a new one, so the eye plane is `w >= 2^16` raw either way.
pub fn plane_distances_wide(scr: Screen, p: &[i128; 4]) -> [(u16, i128); 7] {
    let (kx, ky) = scr.guard();
    let (kx, ky) = (kx as i128, ky as i128);
    let [x, y, z, w] = *p;
    [
        (Outcode::NEAR, z + w),
        (Outcode::W_MIN, w - (1 << 16)),
        (Outcode::FAR, w - z),
        (Outcode::GUARD_LEFT, kx * w + x),
        (Outcode::GUARD_RIGHT, kx * w - x),
        (Outcode::GUARD_BOTTOM, ky * w + y),
        (Outcode::GUARD_TOP, ky * w - y),
    ]
}

/// The screen triangles the pipeline rasterizes for `tri` (clipped by the library's
/// `clip_triangle` when a vertex needs it, fan-triangulated from the first vertex, projected by
/// the library), after checking every clipped vertex is inside the planes it was clipped
/// against and every projection is the documented rounding.
pub fn pipeline_pieces<const N: usize>(
    scr: Screen,
    tri: [(Clip, [i32; N]); 3],
) -> Vec<[ScreenVertex<N>; 3]> {
    let pos = tri.map(|t| t.0);
    let Some(planes) = planes_for(scr, &pos) else {
        return Vec::new();
    };
    let cvs = tri.map(|(p, a)| cv(p, a));
    if planes == 0 {
        return vec![cvs.map(|v| project_checked(scr, &v))];
    }
    let poly = clip_triangle(&scr.viewport(), cvs, planes);
    assert!(
        poly.is_empty() || poly.len() >= 3,
        "polygon of {} vertices",
        poly.len()
    );
    for v in &poly {
        let b = v.position_bits();
        for (bit, d) in plane_distances_wide(scr, &b) {
            assert!(
                planes & bit == 0 || d >= 0,
                "clipped vertex {b:?} outside plane {bit} by {}",
                -d
            );
        }
    }
    let sv: Vec<ScreenVertex<N>> = poly
        .iter()
        .map(|v| project_clipped_checked(scr, v))
        .collect();
    let xy: Vec<(i32, i32)> = sv.iter().map(|v| (v.x, v.y)).collect();
    fixel::pipeline::clip::triangulate(&xy)
        .iter()
        .map(|t| t.map(|i| sv[i as usize]))
        .collect()
}

/// The i128 reference coverage of the pieces (per-pixel hit counts).
pub fn pieces_cover<const N: usize>(
    scr: Screen,
    pieces: &[[ScreenVertex<N>; 3]],
    cull: CullMode,
) -> Vec<u32> {
    let mut hits = vec![0u32; scr.pixels()];
    for p in pieces {
        raster_ref(scr, p.map(|v| [v.x as i128, v.y as i128]), cull, &mut hits);
    }
    hits
}

// ---------------------------------------------------------------------------------------------
// Exact plane values.

/// The exact value at pixel centre `(i, j)` of the affine function through the lane values
/// `a` at the snapped vertices `v` (half sub-pixel units): barycentric weights from i128 edge
/// functions. `None` for a zero-area triangle.
pub fn exact_lane(scr: Screen, v: [[i128; 2]; 3], a: [i128; 3], i: i64, j: i64) -> Option<f64> {
    let unit = 1i128 << scr.s;
    let p = [(2 * i as i128 + 1) * unit, (2 * j as i128 + 1) * unit];
    let e = |p0: [i128; 2], p1: [i128; 2]| {
        (p1[0] - p0[0]) * (p[1] - p0[1]) - (p1[1] - p0[1]) * (p[0] - p0[0])
    };
    let area =
        (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[2][0] - v[0][0]) * (v[1][1] - v[0][1]);
    if area == 0 {
        return None;
    }
    let num = a[0] * e(v[1], v[2]) + a[1] * e(v[2], v[0]) + a[2] * e(v[0], v[1]);
    Some(num as f64 / area as f64)
}

/// The documented interpolation error bound at pixel `(i, j)` of a triangle whose snapped
/// vertices are `v`: `(di + dj)/2 + 2` lane units, `di, dj` the offsets from the first pixel of
/// the screen-clamped bounding box, plus `2^-32` of the lane range.
pub fn lane_error_bound(scr: Screen, v: [[i128; 2]; 3], range: f64, i: i64, j: i64) -> f64 {
    let (sh, half) = (scr.s as i128 + 1, 1i128 << scr.s);
    let first = |m: i128| ((m - half + (1 << sh) - 1) >> sh).max(0) as i64;
    let x0 = first(v.iter().map(|p| p[0]).min().unwrap());
    let y0 = first(v.iter().map(|p| p[1]).min().unwrap());
    ((i - x0) + (j - y0)) as f64 / 2.0 + 2.0 + range * 2f64.powi(-32)
}

/// Checks every covered pixel of a one-triangle (or one-piece) render: varyings within the
/// documented error of the exact plane and within min..max of the vertex values widened by that
/// error; returns the largest error seen in lane units.
/// Only pixels with `mask[k] > 0` are checked (the piece's own pixels when a triangle was
/// clipped into several).
pub fn check_varyings<const N: usize>(
    scr: Screen,
    piece: &[ScreenVertex<N>; 3],
    frame: &[Probe<N>],
    mask: &[u32],
    what: &str,
) -> f64 {
    let v = piece.map(|p| [p.x as i128, p.y as i128]);
    let mut worst = 0f64;
    for (k, px) in frame
        .iter()
        .enumerate()
        .filter(|&(k, p)| p.hit && mask[k] > 0)
    {
        let (i, j) = ((k as u32 % scr.w) as i64, (k as u32 / scr.w) as i64);
        for lane in 0..N {
            let a = piece.map(|p| p.varyings[lane] as i128);
            let (lo, hi) = (
                *a.iter().min().unwrap() as f64,
                *a.iter().max().unwrap() as f64,
            );
            let want = exact_lane(scr, v, a, i, j).unwrap();
            let bound = lane_error_bound(scr, v, hi - lo, i, j);
            let got = px.v[lane] as f64;
            let err = (got - want).abs();
            worst = worst.max(err);
            assert!(
                err <= bound && got >= lo - bound && got <= hi + bound,
                "{what}: lane {lane} at ({i}, {j}) is {got}, exact {want}, bound {bound}, range {lo}..{hi}"
            );
        }
    }
    worst
}

/// Checks the stored depth of every covered pixel against the exact window-depth plane:
/// `stored = lane >> shift` with `lane` within the error bound of the exact lane plane.
pub fn check_depth<const N: usize, D>(
    scr: Screen,
    piece: &[ScreenVertex<N>; 3],
    frame: &ProbeFrame<N, D::Stored>,
    mask: &[u32],
    shift: u32,
    what: &str,
) where
    D: DepthFormat,
    D::Stored: Into<u64>,
{
    let v = piece.map(|p| [p.x as i128, p.y as i128]);
    let a = piece.map(|p| D::lane_from_q32(p.depth as u64) as i128);
    let (lo, hi) = (*a.iter().min().unwrap(), *a.iter().max().unwrap());
    for k in (0..frame.px.len()).filter(|&k| frame.px[k].hit && mask[k] > 0) {
        let (i, j) = ((k as u32 % scr.w) as i64, (k as u32 / scr.w) as i64);
        let want = exact_lane(scr, v, a, i, j).unwrap();
        let bound = lane_error_bound(scr, v, (hi - lo) as f64, i, j);
        let got: u64 = frame.depth[k].into();
        let unit = (1u64 << shift) as f64;
        let (smin, smax) = (
            ((want - bound) / unit).floor(),
            ((want + bound) / unit).floor(),
        );
        assert!(
            got as f64 >= smin && got as f64 <= smax,
            "{what}: depth at ({i}, {j}) stored {got}, exact lane {want} (stored {}), bound {bound}",
            want / unit
        );
        assert!(
            got as f64 >= (lo as f64 / unit).floor() - 1.0
                && got as f64 <= (hi as f64 / unit) + 1.0,
            "{what}: depth {got} outside the vertex range"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// f64 geometry for clipping.

/// Whether a pixel centre is certainly inside, certainly outside, or within the margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    In,
    Out,
    Edge,
}

/// A vertex in f64 raw clip units with the rounding error it may carry (raw units, in x/y
/// and in w): zero for input vertices, one unit (half a unit of rounding, half of clamping
/// slack) for vertices a plane created; a vertex on the eye plane `w = 1` has an exact `w`.
type FVert = ([f64; 4], f64, f64);

/// Sutherland–Hodgman in f64 against one plane (inside when `dist >= 0`).
fn clip_f64(poly: &[FVert], dist: impl Fn(&[f64; 4]) -> f64, exact_w: bool) -> Vec<FVert> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (dist(&a.0), dist(&b.0));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            let p = [0, 1, 2, 3].map(|k| a.0[k] + (b.0[k] - a.0[k]) * t);
            out.push((p, 1.0, if exact_w { 0.0 } else { 1.0 }));
        }
    }
    out
}

/// Parameter range `[t0, t1]` of the segment `a -> b` inside the rectangle, if any.
fn visible(a: [f64; 2], b: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0f64, 1f64);
    for k in 0..2 {
        let d = b[k] - a[k];
        if d == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (mut u, mut v) = ((lo[k] - a[k]) / d, (hi[k] - a[k]) / d);
        if u > v {
            std::mem::swap(&mut u, &mut v);
        }
        t0 = t0.max(u);
        t1 = t1.min(v);
    }
    (t0 <= t1).then_some((t0, t1))
}

/// f64 reference for a clipped triangle given in raw clip units: clip against near, eye
/// (`w >= 1` raw) and far, project, and classify every pixel centre against each projected
/// edge with that edge's margin: the screen displacement the documented vertex rounding can
/// cause on the visible part of the edge, plus two sub-pixel units of snapping. Cases using it
/// are built so that rounding errors do not compound across planes. A mesh covering the
/// polygon must hit every `In` pixel exactly once and no `Out` pixel.
pub fn f64_cover(scr: Screen, tri: [Clip; 3]) -> Vec<Class> {
    let t: Vec<FVert> = tri
        .iter()
        .map(|v| (v.map(|c| c as f64), 0.0, 0.0))
        .collect();
    let p = clip_f64(&t, |v| v[2] + v[3], false);
    let p = clip_f64(&p, |v| v[3] - 1.0, true);
    let p = clip_f64(&p, |v| v[3] - v[2], false);
    let mut out = vec![Class::Out; scr.pixels()];
    if p.len() < 3 {
        return out;
    }
    let (sw, sh) = (scr.w as f64, scr.h as f64);
    let snap = 2.0 / (1u32 << scr.s) as f64;
    let pts: Vec<([f64; 2], f64)> = p
        .iter()
        .map(|(v, ex, ew)| {
            let (x, y) = (v[0] / v[3], v[1] / v[3]);
            let e = f64::hypot(
                sw / 2.0 * (ex + x.abs() * ew) / v[3],
                sh / 2.0 * (ex + y.abs() * ew) / v[3],
            );
            ([(x + 1.0) / 2.0 * sw, (1.0 - y) / 2.0 * sh], e)
        })
        .collect();
    let n = pts.len();
    let area: f64 = (0..n)
        .map(|i| {
            let (a, b) = (pts[i].0, pts[(i + 1) % n].0);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    let sign = area.signum();
    let edges: Vec<([f64; 2], [f64; 2], f64)> = (0..n)
        .filter_map(|k| {
            let ((a, ea), (b, eb)) = (pts[k], pts[(k + 1) % n]);
            if a == b {
                return None;
            }
            let m = match visible(a, b, [-2.0, -2.0], [sw + 2.0, sh + 2.0]) {
                Some((t0, t1)) => f64::max((1.0 - t0) * ea + t0 * eb, (1.0 - t1) * ea + t1 * eb),
                None => ea.max(eb),
            };
            Some((a, b, m + snap))
        })
        .collect();
    for j in 0..scr.h {
        for i in 0..scr.w {
            let c = [i as f64 + 0.5, j as f64 + 0.5];
            let mut cls = Class::In;
            for &(a, b, m) in &edges {
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let d = sign * (dx * (c[1] - a[1]) - dy * (c[0] - a[0])) / dx.hypot(dy);
                if d < -m {
                    cls = Class::Out;
                    break;
                }
                if d <= m {
                    cls = Class::Edge;
                }
            }
            out[(j * scr.w + i) as usize] = cls;
        }
    }
    out
}

/// Asserts `hits` is 1 on every certainly-inside pixel and 0 on every certainly-outside one;
/// returns the number of pixels within the margin.
pub fn assert_matches_f64(scr: Screen, hits: &[u32], cls: &[Class], what: &str) -> usize {
    let mut edge = 0;
    for (k, (&h, &c)) in hits.iter().zip(cls).enumerate() {
        let (i, j) = (k as u32 % scr.w, k as u32 / scr.w);
        match c {
            Class::In => assert_eq!(h, 1, "{what}: ({i}, {j}) is inside the f64 polygon"),
            Class::Out => assert_eq!(h, 0, "{what}: ({i}, {j}) is outside the f64 polygon"),
            Class::Edge => {
                assert!(h <= 1, "{what}: ({i}, {j}) hit {h} times");
                edge += 1;
            }
        }
    }
    edge
}
