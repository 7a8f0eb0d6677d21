//! Clipping: triangles through the near plane, with a vertex behind the eye (`w < 0`), through
//! the far plane, and far outside the guard band, against the brute-force reference of `common`
//! (exact clipping against near / eye / far, then every pixel centre of the screen).
//!
//! **Exactness.** The library rounds a clipped vertex to Q16.16 and the reference does not; a
//! rounded vertex can move an edge across a pixel centre. Every case here is built (or, for the
//! random ones, selected) so that each vertex the clip planes create lands exactly on a Q16.16
//! value: coordinates are multiples of 2^12 (or 2^9), and `reference` returns `NotExact` for a
//! case in which some `(b - a)·d_a / (d_a - d_b)` is not an integer. Guard-band cases must in
//! addition project every vertex without rounding (checked by `common::guard_premise`), so the
//! guard-clipped polygon has exactly the edges of the unclipped triangle.

use crate::common::*;
use fixel::pipeline::CullMode;

const U: i64 = 1 << 12; // 1/16 clip unit

/// Renders one triangle and compares it with the reference; returns the number of pixels.
fn check(scr: Screen, tri: [Clip; 3], cull: CullMode, what: &str) -> u32 {
    let want = reference(scr, tri, cull).expect("test case is exact by construction");
    let (cov, stats) = render_coverage(scr, (scr.w, scr.h), &ClipSource::triangle(tri), cull);
    assert_same_coverage(scr, &cov, &want, what);
    let n: u32 = want.iter().sum();
    assert_eq!(stats.fragments_passed, n, "{what}: fragments passed");
    assert_eq!(stats.triangles_in, 1, "{what}");
    // Tiles see the same pieces: a banded render must cover the same pixels.
    let (cov_t, stats_t) = render_coverage(scr, (scr.w, 5), &ClipSource::triangle(tri), cull);
    assert_eq!(cov_t, cov, "{what}: banded render differs");
    assert_eq!(stats_t.fragments_passed, n, "{what}: banded fragments");
    n
}

fn must_clip(scr: Screen, v: &Clip) -> bool {
    let (kx, ky) = scr.guard();
    let (x, y, z, w) = (v[0], v[1], v[2], v[3]);
    z < -w || z > w || w < 1 || x.abs() > kx * w || y.abs() > ky * w
}

/// All three vertices outside the same view-volume plane (or the eye plane).
fn trivially_rejected(tri: &[Clip; 3]) -> bool {
    let planes: [fn(&Clip) -> bool; 7] = [
        |v| v[0] < -v[3],
        |v| v[0] > v[3],
        |v| v[1] < -v[3],
        |v| v[1] > v[3],
        |v| v[2] < -v[3],
        |v| v[2] > v[3],
        |v| v[3] < 1,
    ];
    planes.iter().any(|out| tri.iter().all(out))
}

#[test]
fn guard_band_factor_is_as_documented() {
    for (w, h) in [(64, 48), (64, 64), (320, 240), (240, 240), (1, 4096)] {
        let scr = Screen::new(w, h, 8);
        assert_eq!(scr.viewport().guard_band(), scr.guard(), "{w}x{h}");
    }
}

#[test]
fn triangle_crossing_the_near_plane() {
    let scr = Screen::new(64, 48, 8);
    // C is in front of the near plane (z + w = -1); the crossing edges are cut at t = 1/2.
    let a = [-ONE / 2, -ONE / 2, 0, ONE];
    let b = [ONE / 2, -ONE / 2, 0, ONE];
    let c = [0, ONE / 2, -2 * ONE, ONE];
    for (tri, cull) in [([a, b, c], CullMode::None), ([a, c, b], CullMode::Front)] {
        // The cut passes through the midpoints (±1/4, 0): a quad over the lower half.
        let n = check(scr, tri, cull, "near quad");
        // Trapezoid y 24..36, x 24..40 at the top and 16..48 at the bottom, no centre on a
        // slanted side: 288 pixels (counted by hand with exact fractions).
        assert_eq!(n, 288, "near quad pixel count");
    }
    // Two vertices in front: a smaller triangle, tip (0, 1/2) kept.
    let a = [-ONE / 2, -ONE / 2, -2 * ONE, ONE];
    let b = [ONE / 2, -ONE / 2, -2 * ONE, ONE];
    let c = [0, ONE / 2, 0, ONE];
    check(scr, [a, b, c], CullMode::None, "near triangle");
    // Everything in front of the near plane: nothing.
    let far_out = [a, b, [0, ONE / 2, -2 * ONE, ONE]];
    assert_eq!(check(scr, far_out, CullMode::None, "all in front"), 0);
}

#[test]
fn triangle_with_a_vertex_behind_the_eye() {
    let scr = Screen::new(64, 48, 8);
    // C has w = -1 (behind the eye), z + w = -2; A and B have w = 2, z + w = 2. The crossing
    // edges are cut at t = 1/2, at w = 1/2 and NDC x = -0.75 and 1.25, y = 0: exact.
    let a = [-ONE, -ONE / 2, 0, 2 * ONE];
    let b = [ONE, -ONE / 2, 0, 2 * ONE];
    let c = [ONE / 4, ONE / 2, -ONE, -ONE];
    for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
        check(scr, [a, b, c], cull, "w < 0");
        check(scr, [b, a, c], cull, "w < 0 reversed");
    }
    let n = check(scr, [a, b, c], CullMode::None, "w < 0");
    assert_eq!(n, 280, "the visible part");
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    /// Inside near and far, `w > 0`.
    In,
    /// In front of the near plane with `w > 0`.
    NearOut,
    /// Behind the eye (`w < 0`).
    Behind,
    /// On the eye plane (`w = 0`).
    Eye,
    /// Beyond the far plane.
    FarOut,
}

/// A vertex of the given kind whose near distance `z + w` and far distance `w - z` are `±α` or
/// `±3α`: a crossing edge is then cut at `t` = 1/4, 1/2 or 3/4, exactly (coordinates are
/// multiples of 2^12). Cuts of already-cut edges may still be inexact; those cases are skipped.
fn vertex(rng: &mut Rng, kind: Kind, alpha: i64) -> Clip {
    let (a, b) = (alpha, 3 * alpha);
    let (dn, df) = match kind {
        Kind::In => (rng.pick(&[a, b]), rng.pick(&[a, b])),
        Kind::NearOut => (-a, b),
        Kind::FarOut => (b, -a),
        Kind::Behind => rng.pick(&[(-b, a), (a, -b), (-a, -a), (-b, -a), (-a, -b)]),
        // (0, 0): w = z = 0, on the near and far planes; only the eye plane cuts it.
        Kind::Eye => rng.pick(&[(-a, a), (-b, b), (0, 0)]),
    };
    let (w, z) = ((dn + df) / 2, (dn - df) / 2);
    let m = (w.abs() / U).max(8);
    let (x, y) = (rng.range(-2 * m, 2 * m) * U, rng.range(-2 * m, 2 * m) * U);
    [x, y, z, w]
}

#[test]
fn random_clipped_triangles_match_the_reference() {
    use Kind::*;
    let scr = Screen::new(64, 48, 8);
    let mut rng = Rng::new(0x5eed);
    let shapes = [
        [In, In, NearOut],
        [In, NearOut, NearOut],
        [In, In, Behind],
        [In, Behind, Behind],
        [In, NearOut, Behind],
        [In, In, Eye],
        [In, In, FarOut],
        [In, FarOut, NearOut],
        [Behind, In, FarOut],
    ];
    let mut drawn = 0;
    for shape in shapes {
        let mut accepted = 0;
        let mut attempts = 0;
        while accepted < 80 {
            attempts += 1;
            assert!(attempts < 400_000, "{shape:?}: too few exact cases");
            let alpha = rng.pick(&[2 * U, 8 * U, 32 * U]);
            let tri = shape.map(|k| vertex(&mut rng, k, alpha));
            let cull = rng.pick(&[CullMode::None, CullMode::Back, CullMode::Front]);
            if reference(scr, tri, cull).is_err() {
                continue;
            }
            accepted += 1;
            let n = check(scr, tri, cull, &format!("{shape:?} {tri:?} {cull:?}"));
            drawn += (n > 0) as u32;
            let (_, stats) = render_coverage(scr, (64, 48), &ClipSource::triangle(tri), cull);
            assert!(tri.iter().any(|v| must_clip(scr, v)));
            let rejected = trivially_rejected(&tri);
            assert_eq!(
                stats.triangles_clipped, !rejected as u32,
                "{shape:?} {tri:?}"
            );
            if rejected {
                assert_eq!((stats.triangles_outside, n), (1, 0), "{shape:?} {tri:?}");
            }
        }
    }
    assert_eq!(drawn, 301, "cases that draw something");
}

/// A vertex `2^m` raw units from `a` along an axis, with a slope of `k / 64` across it.
fn far_from(a: Clip, m: u32, axis: usize, sign: i64, k: i64) -> Clip {
    let mut v = a;
    v[axis] += sign << m;
    v[1 - axis] += k << (m - 6);
    v
}

#[test]
fn triangles_far_outside_the_guard_band_match_the_reference() {
    // 64x64: K = 256, the guard band is |x|, |y| <= 256·w, 8192 px beyond the screen.
    let scr = Screen::new(64, 64, 8);
    let mut rng = Rng::new(7);
    let mut accepted = 0;
    let mut attempts = 0;
    let mut farthest = 0i128;
    let (mut guard_clipped, mut drawn) = (0, 0);
    while accepted < 150 {
        attempts += 1;
        assert!(attempts < 50_000, "too few exact guard-band cases");
        let w = rng.pick(&[ONE, ONE / 2, 2 * ONE]);
        let q = 1i64 << 9;
        let onscreen = |rng: &mut Rng| {
            let (x, y) = (rng.range(-120, 120) * q, rng.range(-120, 120) * q);
            [x * w / ONE, y * w / ONE, 0, w]
        };
        let a = onscreen(&mut rng);
        let far = |rng: &mut Rng| {
            let m = rng.range(26, 29) as u32;
            far_from(
                a,
                m,
                rng.range(0, 1) as usize,
                rng.pick(&[-1, 1]),
                rng.range(-90, 90),
            )
        };
        let b = far(&mut rng);
        let c = if rng.coin() {
            far(&mut rng)
        } else {
            onscreen(&mut rng)
        };
        let tri = [a, b, c];
        let cull = rng.pick(&[CullMode::None, CullMode::Back, CullMode::Front]);
        if reference(scr, tri, cull).is_err() {
            continue;
        }
        accepted += 1;
        let n = check(scr, tri, cull, &format!("guard {tri:?} {cull:?}"));
        let (_, stats) = render_coverage(scr, (64, 64), &ClipSource::triangle(tri), cull);
        let clipped = tri.iter().any(|v| must_clip(scr, v));
        assert_eq!(stats.triangles_clipped, clipped as u32, "{tri:?}");
        guard_clipped += clipped as u32;
        drawn += (n > 0) as u32;
        for v in tri {
            let p = snap(scr, &v).0;
            farthest = farthest.max((p[0] / 512 - 32).abs().max((p[1] / 512 - 32).abs()));
        }
    }
    // Cases clipped at the guard band, cases that draw something, and the farthest snapped
    // vertex from the screen in pixels (beyond 1e5).
    assert_eq!((guard_clipped, drawn, farthest), (150, 105, 524_315));
}

#[test]
fn two_huge_triangles_across_the_guard_band_partition_the_screen() {
    // Vertices 2^30 raw units out: 524,288 pixels from the screen. The shared hypotenuse is
    // the screen diagonal x = y, through the pixel centres (k + 0.5, k + 0.5).
    let scr = Screen::new(64, 64, 8);
    for w in [ONE, ONE / 2] {
        let l = (1i64 << 30) * w / ONE;
        let (a, b, c, d) = ([-l, -l, 0, w], [l, -l, 0, w], [-l, l, 0, w], [l, l, 0, w]);
        for tri in [[a, b, c], [a, c, b]] {
            // Lower-left half: i < j; the diagonal is this triangle's right edge.
            assert_eq!(check(scr, tri, CullMode::None, "lower-left"), 64 * 63 / 2);
        }
        for tri in [[b, d, c], [b, c, d]] {
            // Upper-right half and the diagonal (a left edge here).
            assert_eq!(check(scr, tri, CullMode::None, "upper-right"), 64 * 65 / 2);
        }
        let src = ClipSource {
            verts: vec![a, b, c, d],
            tris: vec![[0, 1, 2], [1, 3, 2]],
        };
        let (cov, stats) = render_coverage(scr, (13, 9), &src, CullMode::None);
        assert!(cov.iter().all(|c| *c));
        assert_eq!(stats.fragments_passed, 64 * 64);
    }
}

#[test]
fn vertex_one_raw_unit_from_the_eye_is_clipped_at_the_guard_band() {
    // B = (2^30, 0, 0, 2^-16): x/w = 2^30, about 3.4e10 pixels to the right; unclipped, its
    // snapped coordinate would not fit the rasterizer's range. A is the screen centre, C is 16 px
    // above it. Whatever the rounding of the guard-band cut, the edge C-B stays within 2^-30 px
    // of the row y = 16 across the screen: exactly columns 32..64 x rows 16..32 are covered.
    let scr = Screen::new(64, 64, 8);
    let a = [0, 0, 0, ONE];
    for (b, c, rect) in [
        ([1 << 30, 0, 0, 1], [0, ONE / 2, 0, ONE], (32, 16, 64, 32)),
        ([0, 1 << 30, 0, 1], [ONE / 2, 0, 0, ONE], (32, 0, 48, 32)),
        (
            [-(1 << 30), 0, 0, 1],
            [0, -ONE / 2, 0, ONE],
            (0, 32, 32, 48),
        ),
    ] {
        for tri in [[a, b, c], [a, c, b]] {
            let (cov, st) =
                render_coverage(scr, (64, 64), &ClipSource::triangle(tri), CullMode::None);
            assert_eq!(st.triangles_clipped, 1);
            let (x0, y0, x1, y1) = rect;
            let want: Vec<u32> = (0..64 * 64)
                .map(|i| {
                    let (x, y) = (i % 64, i / 64);
                    (x0 <= x && x < x1 && y0 <= y && y < y1) as u32
                })
                .collect();
            assert_same_coverage(scr, &cov, &want, &format!("{tri:?}"));
        }
    }
}
