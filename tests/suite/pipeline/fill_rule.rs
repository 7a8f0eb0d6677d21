//! Fill rule: shared edges and shared vertices are drawn exactly once, nothing is missed.
//!
//! Each triangle is rendered on its own (depth test off, no culling) into a [`StrictTarget`];
//! the hits are added up per pixel. Every triangle's coverage is also compared with the
//! brute-force reference of `common`.

use crate::common::*;
use fixel::pipeline::CullMode;

/// Checks that every pixel in `expect` (0 or 1 per pixel) is hit exactly once by the
/// triangles of `src` rendered one by one, no other pixel is hit, each triangle matches the
/// reference, and the whole mesh in one draw passes exactly that many fragments.
fn check_partition(scr: Screen, src: &ClipSource, expect: &[u32], what: &str) {
    let covs = hits_per_triangle(scr, src, CullMode::None);
    check_reference(scr, src, &covs, what);
    check_hits(scr, src, &covs, expect, what);
}

fn check_reference(scr: Screen, src: &ClipSource, covs: &[Vec<bool>], what: &str) {
    for (t, cov) in covs.iter().enumerate() {
        let want = reference(scr, src.tri(t), CullMode::None).unwrap();
        assert_same_coverage(scr, cov, &want, &format!("{what}: triangle {t}"));
    }
}

fn check_hits(scr: Screen, src: &ClipSource, covs: &[Vec<bool>], expect: &[u32], what: &str) {
    let hits = sum_hits(covs);
    let bad: Vec<(u32, u32, u32, u32)> = (0..scr.pixels())
        .filter(|&i| hits[i] != expect[i])
        .map(|i| (i as u32 % scr.w, i as u32 / scr.w, hits[i], expect[i]))
        .collect();
    assert!(
        bad.is_empty(),
        "{what}: {} pixels hit the wrong number of times, (x, y, hits, expected): {:?}",
        bad.len(),
        &bad[..bad.len().min(12)]
    );
    let (cov, stats) = render_coverage(scr, (scr.w, scr.h), src, CullMode::None);
    let expected: u32 = expect.iter().sum();
    assert_eq!(
        stats.fragments_passed, expected,
        "{what}: fragments in one draw"
    );
    assert_eq!(
        cov.iter().filter(|c| **c).count() as u32,
        expected,
        "{what}"
    );
}

fn rect_mask(scr: Screen, x0: u32, y0: u32, x1: u32, y1: u32) -> Vec<u32> {
    (0..scr.pixels() as u32)
        .map(|i| {
            let (x, y) = (i % scr.w, i / scr.w);
            (x0 <= x && x < x1 && y0 <= y && y < y1) as u32
        })
        .collect()
}

/// Builds a source from screen points in 1/256 pixel at w = 1 (raw `w1`).
fn source(scr: Screen, pts: &[(i64, i64)], tris: &[[u32; 3]], w1: i64) -> ClipSource {
    ClipSource {
        verts: pts.iter().map(|&(x, y)| scr.clip_at(x, y, w1)).collect(),
        tris: tris.to_vec(),
    }
}

#[test]
fn square_split_along_either_diagonal_is_hit_exactly_once() {
    for s in [8u8, 4, 0] {
        let scr = Screen::new(64, 48, s);
        // Corners on whole pixels: the diagonal runs through the pixel centres (k + 0.5, k + 0.5).
        let (a, b, c, d) = ((8, 8), (40, 8), (40, 40), (8, 40));
        let px = |p: (i64, i64)| (p.0 * 256, p.1 * 256);
        let pts = [px(a), px(b), px(c), px(d)];
        // Columns 8..40 and rows 8..40: the left and top sides are in, right and bottom out.
        let want = rect_mask(scr, 8, 8, 40, 40);
        assert_eq!(want.iter().sum::<u32>(), 1024);
        for (name, tris) in [
            ("diagonal a-c", [[0, 1, 2], [0, 2, 3]]),
            ("diagonal b-d", [[0, 1, 3], [1, 2, 3]]),
            ("diagonal a-c, reversed windings", [[0, 2, 1], [0, 3, 2]]),
            ("diagonal b-d, mixed windings", [[0, 3, 1], [1, 2, 3]]),
        ] {
            let src = source(scr, &pts, &tris, ONE);
            check_partition(scr, &src, &want, &format!("s={s} {name}"));
        }
    }
}

#[test]
fn square_with_fractional_corners_matches_the_polygon_rule() {
    let scr = Screen::new(64, 48, 8);
    // Corners at 1/4 and 1/2 pixels: sides at x = 10.25, 30.5 and y = 7.75, 29.5.
    let pts = [(2624, 1984), (7808, 1984), (7808, 7552), (2624, 7552)];
    // x centres 10.5..=29.5 (30.5 is on the right side: out), y centres 8.5..=28.5.
    let want = rect_mask(scr, 10, 8, 30, 29);
    for w1 in [ONE, 3 * ONE, 5 * ONE / 4] {
        let snapped: Vec<[i128; 2]> = pts
            .iter()
            .map(|&(x, y)| snap(scr, &scr.clip_at(x, y, w1)).0)
            .collect();
        assert_eq!(convex_polygon_cover(scr, &snapped), want);
        for tris in [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]] {
            check_partition(
                scr,
                &source(scr, &pts, &tris, w1),
                &want,
                "fractional square",
            );
        }
    }
}

#[test]
fn fan_of_sixteen_around_a_pixel_centre_is_hit_exactly_once() {
    let scr = Screen::new(64, 48, 8);
    // Centre exactly at the centre of pixel (32, 24); every spoke runs through pixel centres.
    let c = (32 * 256 + 128, 24 * 256 + 128);
    let ring: [(i64, i64); 16] = [
        (16, 0),
        (16, 8),
        (16, 16),
        (8, 16),
        (0, 16),
        (-8, 16),
        (-16, 16),
        (-16, 8),
        (-16, 0),
        (-16, -8),
        (-16, -16),
        (-8, -16),
        (0, -16),
        (8, -16),
        (16, -16),
        (16, -8),
    ];
    let mut pts = vec![c];
    pts.extend(
        ring.iter()
            .map(|&(dx, dy)| (c.0 + dx * 256, c.1 + dy * 256)),
    );
    let tris: Vec<[u32; 3]> = (0..16u32)
        .map(|i| {
            let (a, b) = (1 + i, 1 + (i + 1) % 16);
            // Alternate windings: with CullMode::None both must follow the same rule.
            if i % 2 == 0 {
                [0, a, b]
            } else {
                [0, b, a]
            }
        })
        .collect();
    // The ring is the square x in [16.5, 48.5], y in [8.5, 40.5].
    let want = rect_mask(scr, 16, 8, 48, 40);
    assert_eq!(want.iter().sum::<u32>(), 1024);
    check_partition(scr, &source(scr, &pts, &tris, ONE), &want, "square fan");
    // The centre pixel belongs to exactly one of the sixteen triangles.
    let covs = hits_per_triangle(scr, &source(scr, &pts, &tris, ONE), CullMode::None);
    let centre = (24 * 64 + 32) as usize;
    assert_eq!(covs.iter().filter(|c| c[centre]).count(), 1);
}

#[test]
fn fan_of_twelve_with_irregular_ring_is_hit_exactly_once() {
    for s in [8u8, 5] {
        let scr = Screen::new(64, 48, s);
        let c = (30 * 256 + 128, 22 * 256 + 128);
        // Lattice offsets on a convex ring: every spoke passes through pixel centres.
        let ring: [(i64, i64); 12] = [
            (18, 0),
            (15, 9),
            (9, 15),
            (0, 18),
            (-10, 14),
            (-16, 7),
            (-18, -1),
            (-14, -11),
            (-6, -17),
            (3, -18),
            (11, -14),
            (16, -7),
        ];
        for i in 0..12 {
            let (p, q, r) = (ring[i], ring[(i + 1) % 12], ring[(i + 2) % 12]);
            let cross = (q.0 - p.0) * (r.1 - q.1) - (q.1 - p.1) * (r.0 - q.0);
            assert!(cross > 0, "test data: ring must be strictly convex at {i}");
        }
        let mut pts = vec![c];
        pts.extend(
            ring.iter()
                .map(|&(dx, dy)| (c.0 + dx * 256, c.1 + dy * 256)),
        );
        let tris: Vec<[u32; 3]> = (0..12u32).map(|i| [0, 1 + i, 1 + (i + 1) % 12]).collect();
        let src = source(scr, &pts, &tris, ONE);
        let poly: Vec<[i128; 2]> = src.verts[1..].iter().map(|v| snap(scr, v).0).collect();
        let want = convex_polygon_cover(scr, &poly);
        assert_eq!(want.iter().sum::<u32>(), 940, "s={s}");
        check_partition(scr, &src, &want, &format!("s={s} irregular fan"));
    }
}

/// A jittered grid over the whole screen (its outer ring on or beyond the screen edges), each
/// cell split along a random diagonal, each triangle with a random winding; vertex positions
/// quantized to `q`/256 pixel (coarse `q` puts many pixel centres exactly on edges); each
/// vertex gets its own `w`.
fn random_screen(scr: Screen, seed: u64, q: i64) -> ClipSource {
    let mut rng = Rng::new(seed);
    let (nx, ny) = (10i64, 8i64);
    let (w8, h8) = (scr.w as i64 * 256, scr.h as i64 * 256);
    let (cw, ch) = (w8 / nx, h8 / ny);
    let quant = |v: i64| v.div_euclid(q) * q;
    let mut verts = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let (mut x, mut y) = (i * w8 / nx, j * h8 / ny);
            let edge_x = i == 0 || i == nx;
            let edge_y = j == 0 || j == ny;
            if !edge_x {
                x = quant(x + rng.range(-cw / 5, cw / 5));
            } else if rng.coin() {
                // Push the boundary outwards by up to 3 pixels (no clipping: still far inside
                // the guard band), or leave it exactly on the screen edge.
                x += if i == 0 { -1 } else { 1 } * quant(rng.range(0, 3 * 256));
            }
            if !edge_y {
                y = quant(y + rng.range(-ch / 5, ch / 5));
            } else if rng.coin() {
                y += if j == 0 { -1 } else { 1 } * quant(rng.range(0, 3 * 256));
            }
            let w = rng.pick(&[ONE, ONE, 3 * ONE / 2, 2 * ONE, 3 * ONE, 7 * ONE / 3]);
            verts.push(scr.clip_at(x, y, w));
        }
    }
    let id = |i: i64, j: i64| (j * (nx + 1) + i) as u32;
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let pair = if rng.coin() {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            for [p, q, r] in pair {
                tris.push(if rng.coin() { [p, q, r] } else { [p, r, q] });
            }
        }
    }
    ClipSource { verts, tris }
}

const RANDOM_SCREENS: [(u64, i64, u8); 8] = [
    (1, 1, 8),
    (2, 32, 8),
    (3, 128, 8),
    (4, 256, 8),
    (5, 1, 4),
    (6, 128, 4),
    (7, 1, 0),
    (8, 64, 2),
];

#[test]
fn randomly_triangulated_screen_is_hit_exactly_once() {
    for (seed, q, s) in RANDOM_SCREENS {
        let scr = Screen::new(80, 60, s);
        let src = random_screen(scr, seed, q);
        assert_eq!(src.tris.len(), 160);
        // The test data is a partition of the screen: the reference hits every pixel once.
        let mut refhits = vec![0u32; scr.pixels()];
        for t in 0..src.tris.len() {
            let r = reference(scr, src.tri(t), CullMode::None).unwrap();
            refhits.iter_mut().zip(&r).for_each(|(a, b)| *a += b);
        }
        let all = vec![1u32; scr.pixels()];
        assert_eq!(refhits, all, "test data (seed {seed}) is not a partition");
        let covs = hits_per_triangle(scr, &src, CullMode::None);
        check_hits(scr, &src, &covs, &all, &format!("seed {seed} q {q} s {s}"));
    }
}

#[test]
fn randomly_triangulated_screen_matches_the_reference() {
    for (seed, q, s) in RANDOM_SCREENS {
        let scr = Screen::new(80, 60, s);
        let src = random_screen(scr, seed, q);
        let covs = hits_per_triangle(scr, &src, CullMode::None);
        check_reference(scr, &src, &covs, &format!("seed {seed} q {q} s {s}"));
    }
}

/// Regression: `Viewport::project` divides through the reciprocal `floor(2^63 / w)`, which is
/// inexact unless `w` is a power of two, and rounds a snap tie *down*. Here `w = 1.5` and the
/// top vertices sit exactly half a sub-pixel unit below row 20's centre (y = 20.5 + 0.5/256 px):
/// rounded half up they snap to 20.5 + 1/256 and row 20 is not covered; rounded down they
/// snap onto the centre, and the (top) edge takes the whole row.
#[test]
fn regression_snap_tie_rounds_half_up_when_w_is_not_a_power_of_two() {
    let scr = Screen::new(64, 48, 8);
    let w = 3 * ONE / 2;
    // screen y·256 = (w - y)·48·128 / w = (98304 - y) / 16 = 20·256 + 128.5
    let yt = w - 16 * (20 * 256) - 2056;
    assert_eq!((w - yt) * 2, 16 * (2 * 20 * 256 + 257));
    let a = [-67584, yt, 0, w]; // (10 px, 20.50195 px)
    let b = [24576, yt, 0, w]; // (40 px, same)
    let c = [-21504, -24576, 0, w]; // (25 px, 30 px)
    for v in [a, b] {
        let (p, exact) = snap(scr, &v);
        assert!(!exact);
        assert_eq!(p[1], 2 * (20 * 256 + 129), "reference rounds the tie up");
    }
    for tri in [[a, b, c], [b, a, c]] {
        let (cov, _) = render_coverage(scr, (64, 48), &ClipSource::triangle(tri), CullMode::None);
        let row20 = (0..64).filter(|&x| cov[20 * 64 + x]).count();
        assert_eq!(row20, 0, "row 20 lies above the snapped top edge");
        let want = reference(scr, tri, CullMode::None).unwrap();
        assert_same_coverage(scr, &cov, &want, "tie at w = 1.5");
    }
    // The same geometry at w = 1 (an exact reciprocal) has no tie and agrees.
    let one = [a, b, c].map(|v| v.map(|c| c * 2 / 3));
    let (cov, _) = render_coverage(scr, (64, 48), &ClipSource::triangle(one), CullMode::None);
    assert_same_coverage(
        scr,
        &cov,
        &reference(scr, one, CullMode::None).unwrap(),
        "w = 1",
    );
}

#[test]
fn randomly_triangulated_screen_in_odd_tiles_is_hit_exactly_once() {
    // One draw of the whole mesh, through 7x5 tiles: every pixel written once (StrictTarget
    // checks the flushes), every pixel covered, exactly W·H fragments.
    let scr = Screen::new(80, 60, 8);
    for seed in 10..14u64 {
        let src = random_screen(scr, seed, 64);
        let (cov, stats) = render_coverage(scr, (7, 5), &src, CullMode::None);
        assert!(cov.iter().all(|c| *c), "seed {seed}: a pixel was missed");
        assert_eq!(stats.fragments_passed, 80 * 60, "seed {seed}");
        assert_eq!(stats.tiles_flushed, 12 * 12);
    }
}
