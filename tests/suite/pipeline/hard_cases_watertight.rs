//! The named hard-case suite, part 2: watertight meshes. Per-pixel hit counts are summed over
//! triangles rendered one by one (or in batches whose bounding boxes are disjoint, so that a
//! covered pixel names its triangle), and compared with the i128 reference and with what a
//! partition must give: every pixel of the covered area exactly once.

use crate::common::hard;

use crate::common::*;
use fixel::pipeline::{CullMode, Depth16};
use fixel::scenes::{s1_mvp, SPHERE_INDICES, SPHERE_POSITIONS};
use hard::*;

/// Per-pixel hits of every triangle rendered on its own, checked against the reference.
fn hits_each(scr: Screen, verts: &[Clip], tris: &[[u32; 3]], what: &str) -> Vec<u32> {
    let vs: Vec<(Clip, [i32; 0])> = verts.iter().map(|v| (*v, [])).collect();
    let mut got = vec![0u32; scr.pixels()];
    for t in tris {
        let tri = t.map(|i| vs[i as usize]);
        let want = pieces_cover(scr, &pipeline_pieces(scr, tri), CullMode::None);
        let f =
            render_probe::<0, Depth16>(scr, (scr.w, scr.h), &vs, &[*t], &always(CullMode::None));
        assert_eq!(
            f.hits(),
            want,
            "{what}: triangle {t:?} differs from the reference"
        );
        for (g, h) in got.iter_mut().zip(f.hits()) {
            *g += h;
        }
    }
    got
}

/// Hard: 64 spokes meet at a vertex placed exactly on the centre of pixel (32, 32), so that
/// centre lies on every spoke and only the top-left rule picks one triangle; the ring alternates
/// between 1.5 px and 50,000 px (far outside the guard band), so half the triangles are clipped
/// and their clipped pieces must still meet the unclipped neighbours without a crack.
#[test]
fn fan_of_64_around_a_vertex_exactly_at_a_pixel_centre() {
    let scr = Screen::new(64, 64, 8);
    let c = (32 * 256 + 128, 32 * 256 + 128);
    let mut verts = vec![scr.clip_at(c.0, c.1, ONE)];
    for k in 0..64 {
        let a = k as f64 * std::f64::consts::TAU / 64.0;
        let r = if k % 2 == 0 {
            1.5 * 256.0
        } else {
            50_000.0 * 256.0
        };
        let (x, y) = (
            (c.0 as f64 + r * a.cos()).round() as i64,
            (c.1 as f64 + r * a.sin()).round() as i64,
        );
        verts.push(scr.clip_at(x, y, ONE));
    }
    let tris: Vec<[u32; 3]> = (0..64u32).map(|k| [0, 1 + k, 1 + (k + 1) % 64]).collect();
    let hits = hits_each(scr, &verts, &tris, "fan of 64");
    assert!(hits.iter().all(|&h| h <= 1), "a pixel is hit twice");
    assert_eq!(
        hits[32 * 64 + 32],
        1,
        "the centre on every spoke is hit exactly once"
    );
    // The long spokes reach every pixel of the screen except in the thin wedges between
    // neighbouring long triangles near the centre; far from the centre everything is covered.
    for (k, &h) in hits.iter().enumerate() {
        let (x, y) = ((k % 64) as f64 + 0.5 - 32.5, (k / 64) as f64 + 0.5 - 32.5);
        if x.hypot(y) <= 1.0 {
            assert_eq!(h, 1, "pixel ({}, {}) near the centre", k % 64, k / 64);
        }
    }
}

/// A random convex fan over the rectangle `[lo, hi]` (1/256 px) around a random centre: ring
/// vertices at random positions along the rectangle's sides plus its four corners.
fn rect_fan(
    scr: Screen,
    rng: &mut Rng,
    lo: (i64, i64),
    hi: (i64, i64),
    w: i64,
) -> (Vec<Clip>, Vec<[u32; 3]>) {
    let c = (
        rng.range(0, scr.w as i64 * 256),
        rng.range(0, scr.h as i64 * 256),
    );
    // Walk the boundary clockwise on screen (y down): top, right, bottom, left.
    let per = 2 + rng.range(0, 4);
    let mut ring = Vec::new();
    let sides = [
        ((lo.0, lo.1), (hi.0, lo.1)),
        ((hi.0, lo.1), (hi.0, hi.1)),
        ((hi.0, hi.1), (lo.0, hi.1)),
        ((lo.0, hi.1), (lo.0, lo.1)),
    ];
    for (a, b) in sides {
        ring.push(a);
        let mut ts: Vec<i64> = (0..per).map(|_| rng.range(1, 1 << 20)).collect();
        ts.sort();
        ts.dedup();
        for t in ts {
            ring.push((
                a.0 + (b.0 - a.0) * t / (1 << 20),
                a.1 + (b.1 - a.1) * t / (1 << 20),
            ));
        }
    }
    let mut verts = vec![scr.clip_at(c.0, c.1, w)];
    verts.extend(ring.iter().map(|&(x, y)| scr.clip_at(x, y, w)));
    let n = ring.len() as u32;
    let tris = (0..n)
        .map(|k| {
            if rng.coin() {
                [0, 1 + k, 1 + (k + 1) % n]
            } else {
                [1 + k, 1 + (k + 1) % n, 0]
            }
        })
        .collect();
    (verts, tris)
}

/// Hard: fans whose rings run exactly along the screen edges (pixel boundaries, where the
/// top-left rule meets the scissor) and fans far beyond them (clipped at the guard band); the
/// union is the whole screen, so every pixel must be hit exactly once. `w` is a power of two so
/// the snapping of every ring vertex is exact.
#[test]
fn random_fans_over_the_whole_screen_hit_every_pixel_once() {
    let scr = Screen::new(64, 64, 8);
    let mut rng = Rng::new(0xfa11);
    let (sw, sh) = (64 * 256, 64 * 256);
    let mut triangles = 0;
    for round in 0..24 {
        let ext = match round % 3 {
            0 => 0,                     // exactly the screen edges
            1 => rng.range(1, 3 * 256), // just beyond them
            _ => rng.range(20_000, 100_000) * 256,
        };
        let w = ONE << rng.range(0, 2);
        let (v, t) = rect_fan(scr, &mut rng, (-ext, -ext), (sw + ext, sh + ext), w);
        triangles += t.len();
        let hits = hits_each(scr, &v, &t, &format!("fan {round}"));
        let bad = hits.iter().filter(|&&h| h != 1).count();
        assert_eq!(
            bad, 0,
            "fan {round} (extent {ext}): {bad} pixels not hit exactly once"
        );
    }
    assert_eq!(triangles, 492);
}

/// Projected bounding box `[x0, x1) x [y0, y1)` in pixels (one pixel of margin) of a triangle.
fn pixel_box(scr: Screen, tri: &[Clip; 3]) -> (u32, u32, u32, u32) {
    let vp = scr.viewport();
    let p = tri.map(|v| vp.project(&cv::<0>(v, [])));
    let unit = 1 << (scr.s + 1);
    let x0 = p.iter().map(|v| v.x / unit).min().unwrap() - 1;
    let x1 = p.iter().map(|v| v.x / unit).max().unwrap() + 2;
    let y0 = p.iter().map(|v| v.y / unit).min().unwrap() - 1;
    let y1 = p.iter().map(|v| v.y / unit).max().unwrap() + 2;
    let cl = |v: i32, m: u32| v.clamp(0, m as i32) as u32;
    (cl(x0, scr.w), cl(x1, scr.w), cl(y0, scr.h), cl(y1, scr.h))
}

/// Per-pixel hit counts of a mesh under `cull`, rendering it in batches of triangles with
/// disjoint pixel boxes (so each batch hits a pixel at most once and names the triangle).
fn mesh_hits(scr: Screen, verts: &[Clip], tris: &[[u32; 3]], cull: CullMode) -> Vec<u32> {
    let vs: Vec<(Clip, [i32; 0])> = verts.iter().map(|v| (*v, [])).collect();
    let mut batches: Vec<(Vec<bool>, Vec<[u32; 3]>)> = Vec::new();
    for t in tris {
        let (x0, x1, y0, y1) = pixel_box(scr, &t.map(|i| verts[i as usize]));
        let cells: Vec<usize> = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (y * scr.w + x) as usize))
            .collect();
        let slot = batches
            .iter()
            .position(|(occ, _)| cells.iter().all(|&c| !occ[c]));
        let slot = slot.unwrap_or_else(|| {
            batches.push((vec![false; scr.pixels()], Vec::new()));
            batches.len() - 1
        });
        cells.iter().for_each(|&c| batches[slot].0[c] = true);
        batches[slot].1.push(*t);
    }
    let mut hits = vec![0u32; scr.pixels()];
    for (_, batch) in &batches {
        let f = render_probe::<0, Depth16>(scr, (scr.w, scr.h), &vs, batch, &always(cull));
        hits.iter_mut().zip(f.hits()).for_each(|(h, b)| *h += b);
    }
    hits
}

/// Hard: the S1 sphere (3,968 triangles, many of them slivers near the silhouette, 994 shared
/// vertices). With culling on, a closed mesh must hit every pixel inside its silhouette exactly
/// once and nothing outside; and since a closed oriented surface covers every point equally
/// often with front and back faces, the front-face and back-face hit counts must agree at
/// *every* pixel, silhouette included: an exact statement about snapping plus the fill rule.
#[test]
fn s1_sphere_has_no_crack_and_no_double_hit() {
    let scr = Screen::new(320, 240, 8);
    let mvp = s1_mvp(0, 320, 240).unwrap();
    let verts: Vec<Clip> = SPHERE_POSITIONS
        .iter()
        .map(|p| {
            let c = mvp.transform_point(*p).unwrap();
            [c.x, c.y, c.z, c.w].map(|s| s.to_bits() as i64)
        })
        .collect();
    let tris: Vec<[u32; 3]> = SPHERE_INDICES.iter().map(|t| t.map(|i| i as u32)).collect();
    assert!(tris
        .iter()
        .all(|t| planes_for(scr, &t.map(|i| verts[i as usize])) == Some(0)));
    let front = mesh_hits(scr, &verts, &tris, CullMode::Back);
    let back = mesh_hits(scr, &verts, &tris, CullMode::Front);
    assert_eq!(
        front, back,
        "front and back faces cover the plane differently"
    );
    // Silhouette: the convex hull of the snapped vertices (the sphere mesh is convex).
    let vp = scr.viewport();
    let pts: Vec<[f64; 2]> = verts
        .iter()
        .map(|v| {
            let p = vp.project(&cv::<0>(*v, []));
            [p.x as f64 / 512.0, p.y as f64 / 512.0]
        })
        .collect();
    let hull = convex_hull(&pts);
    let (mut inside, mut band) = (0, 0);
    for (k, &h) in front.iter().enumerate() {
        let c = [(k % 320) as f64 + 0.5, (k / 320) as f64 + 0.5];
        let d = hull_distance(&hull, c);
        if d > 1.0 {
            assert_eq!(
                h,
                1,
                "pixel ({}, {}) inside the silhouette hit {h} times",
                k % 320,
                k / 320
            );
            inside += 1;
        } else if d < -1.0 {
            assert_eq!(
                h,
                0,
                "pixel ({}, {}) outside the silhouette",
                k % 320,
                k / 320
            );
        } else {
            assert!(
                h <= 1,
                "pixel ({}, {}) on the silhouette hit {h} times",
                k % 320,
                k / 320
            );
            band += 1;
        }
    }
    assert!(
        inside > 20_000 && band < 2_000,
        "{inside} inside, {band} on the silhouette"
    );
    // One draw of the whole mesh covers exactly the pixels with a front hit.
    let vs: Vec<(Clip, [i32; 0])> = verts.iter().map(|v| (*v, [])).collect();
    let f = render_probe::<0, Depth16>(scr, (320, 240), &vs, &tris, &always(CullMode::Back));
    assert_eq!(f.hits(), front);
}

/// Convex hull (Andrew's monotone chain), clockwise on screen.
fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    p.dedup();
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Signed distance of `c` inside the convex polygon `hull` (positive inside).
fn hull_distance(hull: &[[f64; 2]], c: [f64; 2]) -> f64 {
    let n = hull.len();
    (0..n)
        .map(|k| {
            let (a, b) = (hull[k], hull[(k + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            (dx * (c[1] - a[1]) - dy * (c[0] - a[0])) / dx.hypot(dy)
        })
        .fold(f64::INFINITY, f64::min)
}
