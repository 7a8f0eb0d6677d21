//! Clipped triangles against the exact reference (`crate::common::exact`: exact rational
//! clipping, exact projection, round-half-up snapping, top-left rule at pixel centres).
//!
//! Each named case is a triangle whose clipping once went wrong; the test asserts the exact
//! pixel set (and, where it matters, the stored depth), drawn by the renderer and by the
//! library's own pieces (`clip_triangle`, `Viewport::project_clipped`, `triangulate`) with
//! per-pixel hit counts.

use crate::common::exact::exact_cover;
use crate::common::hard::*;
use crate::common::*;
use fixel::pipeline::{CullMode, Depth16, DepthState, DepthTest, RenderState};

/// Renders `tri` alone (culling off, depth Always) and checks it pixel for pixel against the
/// exact reference: the drawn set is the reference's, no pixel is shaded twice, and the
/// library's pieces hit every pixel exactly as often as the reference's coverage says.
/// Returns the drawn pixels as `(x, y)`.
pub fn assert_exact(scr: Screen, tri: [Clip; 3], what: &str) -> Vec<(u32, u32)> {
    let (wind, tie) = exact_cover(scr, tri);
    assert!(
        tie > 1.0 / 256.0,
        "{what}: a vertex is within {tie} sub-pixel units of a rounding tie"
    );
    assert!(
        wind.iter().all(|&w| w == 0 || w == 1),
        "{what}: the reference covers a pixel more than once: {wind:?}"
    );
    let vs = tri.map(|v| (v, []));
    let f = render_probe::<0, Depth16>(
        scr,
        (scr.w, scr.h),
        &vs,
        &[[0, 1, 2]],
        &always(CullMode::None),
    );
    let drawn: Vec<(u32, u32)> = (0..scr.pixels())
        .filter(|&k| f.px[k].hit)
        .map(|k| (k as u32 % scr.w, k as u32 / scr.w))
        .collect();
    let want: Vec<(u32, u32)> = (0..scr.pixels())
        .filter(|&k| wind[k] > 0)
        .map(|k| (k as u32 % scr.w, k as u32 / scr.w))
        .collect();
    assert_eq!(
        drawn, want,
        "{what}: drawn pixels differ from the exact reference"
    );
    assert_eq!(
        f.stats.fragments_passed,
        drawn.len() as u32,
        "{what}: a pixel was shaded twice"
    );
    let hits = pieces_cover(scr, &pipeline_pieces(scr, vs), CullMode::None);
    for (k, (&h, &w)) in hits.iter().zip(&wind).enumerate() {
        assert_eq!(
            h as i32,
            w,
            "{what}: the library's pieces hit ({}, {}) {h} times",
            k as u32 % scr.w,
            k as u32 / scr.w
        );
    }
    drawn
}

/// The eye plane `w >= 2^-16` cuts the input triangle, not a rescaled copy of it: here the
/// visible part has zero area (`w >= 1` raw only on edge AB), so nothing is drawn. Testing the
/// eye plane on a vertex the near plane created and scaled by `2^k` kept a sliver with
/// `w < 1` raw and drew pixels (0, 1) and (0, 2).
#[test]
fn eye_plane_is_applied_to_the_true_scale() {
    let scr = Screen::new(3, 6, 7);
    let tri = [[0, 0, 7, 1], [-1, 0, -2, 1], [12, 10, 24, -8]];
    assert_eq!(assert_exact(scr, tri, "zero-area visible part"), vec![]);
    let scr = Screen::new(8, 15, 5);
    let tri = [
        [1, -18, 5, 19],
        [-1, -1, 1, 0],
        [58837, 40550, -172341, 57447],
    ];
    let drawn = assert_exact(scr, tri, "eye plane after the near plane");
    assert!(
        !drawn.contains(&(2, 14)),
        "pixel (2, 14) is outside the visible part"
    );
}

/// A vertex the near plane creates with `w` tiny next to `x` keeps all of `w`'s bits (wide
/// homogeneous coordinates), so the guard plane cuts along the right line: pixels (0, 5),
/// (1, 5), (6, 6) and (7, 6), whose centres are 0.07 to 0.31 px inside the exact region, are
/// drawn.
#[test]
fn tiny_w_next_to_large_x_keeps_its_bits() {
    let scr = Screen::new(23, 7, 6);
    let tri = [
        [-557994926, 12, 52438, 52440],
        [-13350218, 131595006, 153527509, 153527507],
        [3, -2067442196, -14, 1],
    ];
    let drawn = assert_exact(scr, tri, "tiny w next to large x");
    for p in [(0, 5), (1, 5), (6, 6), (7, 6)] {
        assert!(drawn.contains(&p), "pixel {p:?} is inside the exact region");
    }
}

/// A clipped polygon at 8 sub-pixel bits and ordinary `w`: its snapped vertices are the
/// exact ones, and no pixel is shaded twice (pixel (4, 0) was, from a polygon that rounding of
/// the clipped vertices had made self-intersecting).
#[test]
fn clipped_polygon_shades_each_pixel_once() {
    let scr = Screen::new(9, 1, 8);
    let tri = [
        [26921, 105154771, -320820, -50033950],
        [-15120, -35051527, -394873, 45507465],
        [-15083, -70103259, 662764, -31511000],
    ];
    assert_exact(scr, tri, "8 bits, ordinary w");
}

/// A clipped polygon that snapping makes self-intersecting (two of its edges cross, at 4
/// sub-pixel bits and ordinary `w`) is drawn as the convex hull of its snapped vertices, each
/// pixel once: ear clipping of the crossing polygon would shade pixel (0, 4) twice.
#[test]
fn self_intersecting_snapped_polygon_shades_each_pixel_once() {
    use crate::common::exact::{exact_polygon, simple_polygon};
    let scr = Screen::new(2, 18, 4);
    let tri = [
        [-232783653436, -26453802930, 16551271943076, 16551271943077],
        [2, 505, -60390, 67065],
        [-1, 1, -2, 0],
    ];
    let xy: Vec<[i128; 2]> = exact_polygon(scr, tri).iter().map(|v| v.xy).collect();
    assert!(
        !simple_polygon(&xy).1,
        "the snapped polygon crosses itself: {xy:?}"
    );
    assert_eq!(
        assert_exact(scr, tri, "self-intersecting, 4 bits"),
        vec![(0, 4)]
    );
}

/// Depth16 stores values in `[1, 65534]` also at the near plane: the near-plane vertices'
/// depth is exactly 0 and the interpolated lane stays within its margin.
#[test]
fn depth16_at_the_near_plane_stays_in_range() {
    let scr = Screen::new(1, 31, 1);
    let tri = [
        [43113436, -10430670, 10778360, 10778359],
        [-38952492, 12565320, -19476244, 19476246],
        [0, -13891618, -16563083, 16563083],
    ];
    let drawn = assert_exact(scr, tri, "near plane, 1 bit");
    assert!(drawn.contains(&(0, 28)));
    let vs = tri.map(|v| (v, []));
    let state = RenderState::DEFAULT
        .with_cull(CullMode::None)
        .with_depth(DepthState::new(DepthTest::Always, true));
    let f = render_probe::<0, Depth16>(scr, (scr.w, scr.h), &vs, &[[0, 1, 2]], &state);
    for (k, (p, &d)) in f.px.iter().zip(&f.depth).enumerate() {
        if p.hit {
            assert!(
                (1..=65534).contains(&d),
                "pixel (0, {k}) stored depth {d}, outside [1, 65534]"
            );
        }
    }
}

/// The largest raw Q16.16 test coordinate, `2^46` (clip coordinates up to `2^30`).
const WIDE: i64 = 1 << 46;

/// A clip coordinate from one of the extreme classes: a few raw units, the scale of `w`,
/// anywhere in `i32`, or anywhere up to `2^46` raw (clip coordinates up to `2^30`).
fn extreme(rng: &mut Rng, w: i64) -> i64 {
    let m = w.unsigned_abs().max(1) as i64;
    let v = match rng.range(0, 4) {
        0 => rng.range(-4, 4),
        1 => rng.range(-2 * m, 2 * m),
        2 => rng.range(-(m / 64).max(1), (m / 64).max(1)),
        3 => rng.range(i32::MIN as i64 + 1, i32::MAX as i64),
        _ => rng.range(-WIDE, WIDE),
    };
    v.clamp(-WIDE, WIDE)
}

/// A random clip-space vertex with extreme coordinates: `w` within a few raw units of 0, of
/// ordinary size or huge, or negative; `z` on or next to the near or far plane, inside, or
/// anywhere.
fn extreme_vertex(rng: &mut Rng) -> Clip {
    let w = match rng.range(0, 5) {
        0 => rng.range(-4, 4),
        1 => rng.range(1, 1 << 17),
        2 => rng.range(1 << 17, 1 << 24),
        3 => rng.range(1 << 24, i32::MAX as i64),
        4 => rng.range(1 << 31, WIDE),
        _ => -rng.range(1, WIDE),
    };
    let z = match rng.range(0, 3) {
        0 => -w + rng.range(-4, 4),
        1 => w + rng.range(-4, 4),
        2 => rng.range(-w.abs(), w.abs()),
        _ => rng.range(-WIDE, WIDE),
    }
    .clamp(-WIDE, WIDE);
    [extreme(rng, w), extreme(rng, w), z, w]
}

/// What a run of [`check_random`] saw.
#[derive(Debug, Default)]
struct Tally {
    triangles: u64,
    clipped: u64,
    near_tie: u64,
    /// Triangles whose snapped polygon is not simple (covered as its hull), at 0, 4 and 8
    /// sub-pixel bits.
    hull: [u64; 3],
    /// Of those, the ones whose hull reaches pixels outside the snapped polygon (winding
    /// number 0), and the most such pixels in one triangle.
    hull_beyond: [u64; 3],
    hull_beyond_px: usize,
    worst_snap: f64,
}

/// Checks one triangle: the library's pieces against the exact reference pixel for pixel
/// (when no vertex is within 2^-8 sub-pixel units of a tie and the snapped polygon is simple),
/// every snapped clipped vertex within `1/2 + 1/16` sub-pixel units of an exact vertex, and
/// no pixel hit twice, ever (a snapped polygon that is not simple is covered as its hull).
/// Returns the library's hits.
fn check_random(scr: Screen, tri: [Clip; 3], t: &mut Tally) -> Vec<u32> {
    use crate::common::exact::{exact_polygon, snapped_cover};
    t.triangles += 1;
    let vs = tri.map(|v| (v, []));
    let pieces = pipeline_pieces(scr, vs);
    let hits = pieces_cover(scr, &pieces, CullMode::None);
    assert!(
        hits.iter().all(|&h| h <= 1),
        "{tri:?} at {scr:?}: a pixel is hit twice"
    );
    let Some(planes) = planes_for(scr, &tri) else {
        assert!(hits.iter().all(|&h| h == 0));
        return hits;
    };
    let exact = exact_polygon(scr, tri);
    if planes != 0 {
        t.clipped += 1;
        // Every snapped vertex of the library's polygon is within 1/2 + 1/16 sub-pixel units
        // of the exact projection of some exact vertex.
        for p in &pieces {
            for v in p {
                let got = [v.x as f64 / 2.0, v.y as f64 / 2.0];
                let d = exact
                    .iter()
                    .map(|e| (got[0] - e.exact[0]).abs().max((got[1] - e.exact[1]).abs()))
                    .fold(f64::MAX, f64::min);
                t.worst_snap = t.worst_snap.max(d);
                assert!(
                    d <= 0.5 + 1.0 / 16.0,
                    "{tri:?} at {scr:?}: snapped vertex {got:?} is {d} units from every exact vertex"
                );
            }
        }
    }
    let tie = exact.iter().map(|v| v.tie).fold(0.5, f64::min);
    let xy: Vec<[i128; 2]> = exact.iter().map(|v| v.xy).collect();
    let (wind, by_hull) = snapped_cover(scr, &xy);
    if by_hull {
        t.hull[scr.s as usize / 4] += 1;
        let own = crate::common::exact::winding(scr, &xy);
        let beyond = own
            .iter()
            .zip(&wind)
            .filter(|&(&o, &h)| o == 0 && h > 0)
            .count();
        if beyond > 0 {
            t.hull_beyond[scr.s as usize / 4] += 1;
            t.hull_beyond_px = t.hull_beyond_px.max(beyond);
        }
    }
    if tie <= 1.0 / 256.0 {
        t.near_tie += 1;
        return hits;
    }
    for (k, (&h, &w)) in hits.iter().zip(&wind).enumerate() {
        assert_eq!(
            h as i32,
            w,
            "{tri:?} at {scr:?}: pixel ({}, {}) hit {h} times, exact {w}",
            k as u32 % scr.w,
            k as u32 / scr.w
        );
    }
    hits
}

/// Random clip-space triangles and closed fans with extreme coordinates at 0, 4 and 8
/// sub-pixel bits, against the exact reference. `FIXEL_LONG_CASES=N` runs `N` cases (one case
/// is a triangle or a fan of three to six triangles) instead of the default 600.
#[test]
fn random_extreme_triangles_and_fans_are_exact() {
    let cases: u64 = std::env::var("FIXEL_LONG_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600);
    let mut rng = Rng::new(0x0c11_95ee_d5ee_d001);
    let mut t = Tally::default();
    let mut fans = 0u64;
    for case in 0..cases {
        let s = [0u8, 4, 8][(case % 3) as usize];
        let scr = Screen::new(rng.range(1, 24) as u32, rng.range(1, 24) as u32, s);
        if case % 4 != 3 {
            let tri = [0; 3].map(|_| extreme_vertex(&mut rng));
            check_random(scr, tri, &mut t);
            continue;
        }
        // A closed fan around a centre: each triangle exact, so the fan's shared edges (the
        // exact reference snaps each shared clipped vertex once) neither crack nor overlap.
        fans += 1;
        let c = extreme_vertex(&mut rng);
        let n = rng.range(3, 6) as usize;
        let ring: Vec<Clip> = (0..n).map(|_| extreme_vertex(&mut rng)).collect();
        for i in 0..n {
            check_random(scr, [c, ring[i], ring[(i + 1) % n]], &mut t);
        }
    }
    eprintln!("{cases} cases ({fans} fans): {t:?}");
    // Most triangles are compared: few are next to a rounding tie, and most are clipped.
    assert!(
        t.near_tie * 4 <= t.triangles && t.clipped * 2 >= t.triangles,
        "{t:?}"
    );
}

/// A random clip coordinate scale: `10^lo..10^hi` clip units, log-uniform, as raw Q16.16.
fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> i64 {
    let e = lo + (hi - lo) * rng.range(0, 1_000_000) as f64 / 1e6;
    (10f64.powf(e) * 65536.0) as i64
}

/// Big triangles with clip coordinates of `10^5`–`10^7` (far beyond the screen, the guard band
/// and any 16-bit integer part) and `w` from `0.1` to `10^3`, each with one vertex near the
/// view volume, drawn pixel for pixel as the exact reference draws them (8, 4 and 0 sub-pixel
/// bits; 64x64 and smaller screens, every tenth case 256x256).
#[test]
fn big_triangles_far_beyond_the_screen_draw_their_exact_visible_part() {
    let mut rng = Rng::new(0xb16_7a1);
    let (mut compared, mut drawn, mut skipped) = (0u32, 0usize, 0u32);
    for case in 0..240u32 {
        let s = [8u8, 4, 0][(case % 3) as usize];
        let scr = if case % 10 == 0 {
            Screen::new(256, 256, s)
        } else {
            Screen::new(rng.range(8, 64) as u32, rng.range(8, 64) as u32, s)
        };
        let signed = |rng: &mut Rng, m: i64| if rng.coin() { m } else { -m };
        // The near vertex: inside or just outside the view volume.
        let w0 = log_uniform(&mut rng, -1.0, 3.0);
        let near = [
            w0 / 1000 * rng.range(-1200, 1200),
            w0 / 1000 * rng.range(-1200, 1200),
            w0 / 1000 * rng.range(-999, 999),
            w0,
        ];
        let far = |rng: &mut Rng| -> Clip {
            let w = match rng.range(0, 3) {
                0 => -log_uniform(rng, -1.0, 3.0), // behind the eye
                _ => log_uniform(rng, -1.0, 3.0),
            };
            let big = log_uniform(rng, 5.0, 7.0);
            let other = big / 1000 * rng.range(-1000, 1000);
            let (x, y) = if rng.coin() {
                (big, other)
            } else {
                (other, big)
            };
            let z = match rng.range(0, 2) {
                0 => w.abs() / 1000 * rng.range(-999, 999),
                1 => {
                    let m = log_uniform(rng, 5.0, 7.0); // beyond the near or far plane
                    signed(rng, m)
                }
                _ => -w,
            };
            [signed(rng, x), signed(rng, y), z, w]
        };
        let tri = [near, far(&mut rng), far(&mut rng)];
        let (_, tie) = crate::common::exact::exact_cover(scr, tri);
        if tie <= 1.0 / 256.0 {
            skipped += 1;
            continue;
        }
        let got = assert_exact(scr, tri, &format!("case {case}: {tri:?} at {scr:?}"));
        drawn += got.len();
        compared += 1;
    }
    eprintln!("{compared} big triangles compared ({skipped} next to a tie), {drawn} pixels drawn");
    assert!(compared >= 200, "{compared} compared");
    // They are not just off screen: together they draw a good share of their screens.
    assert!(drawn > 50_000, "{drawn} pixels");
}
