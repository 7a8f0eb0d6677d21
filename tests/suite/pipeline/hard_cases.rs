//! The named hard-case suite, part 1: coverage and clipping (part 2, watertight meshes, is
//! `pipeline::hard_cases_watertight`; part 3, precision and the public boundary,
//! `pipeline::hard_cases_numeric`).
//!
//! Every case compares with a brute-force reference: per-pixel hit counts from i128 edge
//! functions at every pixel centre of the screen on the snapped vertices ([`raster_ref`]), for
//! clipped triangles on the vertices of the library's `clip_triangle` (each checked to be inside
//! its planes and projected with the documented rounding, `hard::pipeline_pieces`) and in
//! addition against f64 clipping geometry (`hard::f64_cover`: certain-in pixels hit exactly
//! once, certain-out pixels never). Each render goes through a `StrictTarget` (no overdraw, no
//! write outside the screen) in a full-screen tile and in two odd tile shapes.
//! Textures do not exist yet: their hard cases (coordinates at ±1000.75 with repeat and mirror
//! wrap) are not here.

use crate::common::hard;

use crate::common::*;
use fixel::math::Mat4F;
use fixel::math::Vec3;
use fixel::pipeline::clip::clip_triangle;
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::{CullMode, Depth16, RenderState};
use hard::*;

/// Renders `tris` over `verts` triangle by triangle and as one draw in three tile shapes;
/// asserts per-pixel hit counts equal the reference's; returns the reference hits.
fn exact_case(
    scr: Screen,
    verts: &[Clip],
    tris: &[[u32; 3]],
    cull: CullMode,
    what: &str,
) -> Vec<u32> {
    let vs: Vec<(Clip, [i32; 0])> = verts.iter().map(|v| (*v, [])).collect();
    let mut want = vec![0u32; scr.pixels()];
    let mut got = vec![0u32; scr.pixels()];
    for t in tris {
        let tri = t.map(|i| vs[i as usize]);
        let r = pieces_cover(scr, &pipeline_pieces(scr, tri), cull);
        let f = render_probe::<0, Depth16>(scr, (scr.w, scr.h), &vs, &[*t], &always(cull));
        for k in 0..scr.pixels() {
            want[k] += r[k];
            got[k] += f.px[k].hit as u32;
        }
    }
    let bad: Vec<_> = (0..scr.pixels())
        .filter(|&k| got[k] != want[k])
        .map(|k| (k as u32 % scr.w, k as u32 / scr.w, got[k], want[k]))
        .collect();
    assert!(
        bad.is_empty(),
        "{what}: {} pixels differ (x, y, got, want): {:?}",
        bad.len(),
        &bad[..bad.len().min(10)]
    );
    let full = render_probe::<0, Depth16>(scr, (scr.w, scr.h), &vs, tris, &always(cull));
    assert_eq!(
        full.stats.fragments_passed,
        want.iter().sum::<u32>(),
        "{what}: fragments"
    );
    for tile in [(scr.w.min(13), scr.h.min(5)), (scr.w.min(7), scr.h)] {
        let f = render_probe::<0, Depth16>(scr, tile, &vs, tris, &always(cull));
        assert_eq!(
            f.px, full.px,
            "{what}: tiles {tile:?} differ from one full-screen tile"
        );
    }
    want
}

/// `exact_case` plus the f64 geometry check for one clipped triangle.
fn clipped_case(scr: Screen, tri: [Clip; 3], what: &str) -> (Vec<u32>, usize) {
    let hits = exact_case(scr, &tri, &[[0, 1, 2]], CullMode::None, what);
    let edge = assert_matches_f64(scr, &hits, &f64_cover(scr, tri), what);
    (hits, edge)
}

/// Clip position of a screen point given in `1/2^q` pixel on a `W x H` screen at `w`; asserts
/// the position is exactly representable (so snapping is exact and the reference is too).
fn exact_at(scr: Screen, x: i64, y: i64, q: u32, w: i64) -> Clip {
    let (sw, sh) = ((scr.w as i128) << q, (scr.h as i128) << q);
    let (nx, ny) = (
        (2 * x as i128 - sw) * w as i128,
        (sh - 2 * y as i128) * w as i128,
    );
    assert!(
        nx % sw == 0 && ny % sh == 0,
        "({x}, {y})/2^{q} is not exact at w = {w}"
    );
    [(nx / sw) as i64, (ny / sh) as i64, 0, w]
}

// --- slivers ---------------------------------------------------------------------------------

/// Hard: 4000 px long and at most 1/256 px (one sub-pixel unit) wide, so every decision is a
/// sign of an edge function within 2^-8 px of a centre, and the long edge passes *exactly*
/// through the centres (400j - 560 + 0.5, j + 0.5): the top-left rule decides those. Its
/// bounding box is far above 2^15 units (the i64 edge path) while its area is tiny (a huge
/// `1/A` in setup).
#[test]
fn sliver_4000_px_long_one_subpixel_wide_at_its_fat_end() {
    let scr = Screen::new(4096, 16, 8);
    let w = 1 << 24;
    let at = |x: i64, y: i64| exact_at(scr, x, y, 8, w);
    let (a, b, c) = (
        at(40 * 256, 2 * 256),
        at(4040 * 256, 12 * 256),
        at(4040 * 256, 12 * 256 + 1),
    );
    let mut total = 0;
    for tri in [[a, b, c], [a, c, b]] {
        let hits = exact_case(scr, &tri, &[[0, 1, 2]], CullMode::None, "sliver");
        total = hits.iter().sum::<u32>();
        assert!(hits.iter().all(|&h| h <= 1));
    }
    // The sliver and its mirror image across the long edge share that edge: together they
    // must hit each centre on it exactly once.
    let d = at(4040 * 256, 12 * 256 - 1);
    let pair = exact_case(
        scr,
        &[a, b, c, d],
        &[[0, 1, 2], [0, 3, 1]],
        CullMode::None,
        "sliver pair",
    );
    assert!(
        pair.iter().all(|&h| h <= 1),
        "the shared long edge is drawn twice"
    );
    let on_edge = (2..=12).filter(|j| (400 * j - 560) < 4040).count() as u32;
    assert!(
        pair.iter().sum::<u32>() >= on_edge,
        "centres on the long edge: {on_edge}, total {total}"
    );
}

/// Hard: the fat end is under one sub-pixel unit: 1/512 px is an exact rounding tie (half up:
/// one unit wide), 1/1024 px rounds onto the long edge (zero area: nothing drawn, counted).
#[test]
fn sliver_under_a_subpixel_wide_snaps_to_one_unit_or_to_a_line() {
    let scr = Screen::new(4096, 16, 8);
    let w = 1 << 24;
    let at = |x: i64, y: i64| exact_at(scr, x, y, 10, w);
    let (a, b) = (at(40 * 1024, 2 * 1024), at(4040 * 1024, 12 * 1024));
    let tie = exact_case(
        scr,
        &[a, b, at(4040 * 1024, 12 * 1024 + 2)],
        &[[0, 1, 2]],
        CullMode::None,
        "1/512",
    );
    let unit = exact_case(
        scr,
        &[
            exact_at(scr, 40 * 256, 512, 8, w),
            exact_at(scr, 4040 * 256, 3072, 8, w),
            exact_at(scr, 4040 * 256, 3073, 8, w),
        ],
        &[[0, 1, 2]],
        CullMode::None,
        "1/256",
    );
    assert_eq!(tie, unit, "a 1/512 px tie rounds half up to one unit");
    let line = [a, b, at(4040 * 1024, 12 * 1024 + 1)];
    let f = render_probe::<0, Depth16>(
        scr,
        (4096, 16),
        &line.map(|v| (v, [])),
        &[[0, 1, 2]],
        &always(CullMode::None),
    );
    assert!(f.px.iter().all(|p| !p.hit));
    assert_eq!(f.stats.triangles_degenerate, 1);
}

// --- huge triangles --------------------------------------------------------------------------

fn quad(c: [Clip; 4]) -> (Vec<Clip>, Vec<[u32; 3]>) {
    (c.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

/// Hard: vertices exactly on the guard planes `|x| = K·w` are inside (no clipping) and project
/// to the limit of the exact range; the quad must cover every pixel exactly once.
#[test]
fn quad_exactly_on_the_guard_band_is_drawn_unclipped_and_covers_every_pixel_once() {
    let scr = Screen::new(64, 48, 8);
    let (kx, ky) = scr.guard();
    let (x, y) = (kx * ONE, ky * ONE);
    let (v, t) = quad([
        [-x, -y, 0, ONE],
        [x, -y, 0, ONE],
        [x, y, 0, ONE],
        [-x, y, 0, ONE],
    ]);
    let hits = exact_case(scr, &v, &t, CullMode::None, "on the guard band");
    assert!(hits.iter().all(|&h| h == 1));
    let f = render_probe::<0, Depth16>(
        scr,
        (64, 48),
        &v.iter().map(|v| (*v, [])).collect::<Vec<_>>(),
        &t,
        &always(CullMode::None),
    );
    assert_eq!(
        f.stats.triangles_clipped, 0,
        "on the plane counts as inside"
    );
}

/// Hard: one raw unit past the guard band: clipped, new vertices on the guard planes, and the
/// shared diagonal is cut identically in both triangles (watertight).
#[test]
fn quad_one_unit_past_the_guard_band_is_clipped_and_covers_every_pixel_once() {
    let scr = Screen::new(64, 48, 8);
    let (kx, ky) = scr.guard();
    let (x, y) = (kx * ONE + 1, ky * ONE + 1);
    let (v, t) = quad([
        [-x, -y, 0, ONE],
        [x, -y, 0, ONE],
        [x, y, 0, ONE],
        [-x, y, 0, ONE],
    ]);
    let hits = exact_case(scr, &v, &t, CullMode::None, "past the guard band");
    assert!(hits.iter().all(|&h| h == 1));
    let f = render_probe::<0, Depth16>(
        scr,
        (64, 48),
        &v.iter().map(|v| (*v, [])).collect::<Vec<_>>(),
        &t,
        &always(CullMode::None),
    );
    assert_eq!(f.stats.triangles_clipped, 2);
}

/// Hard: vertices 1e6 px away (x/w = ±32767 on a 64 px screen: 128 times the guard band), so
/// only clipping keeps the edge functions in range; the edges cross the screen at slopes that
/// put centres within 1/100 px of them.
#[test]
fn triangles_a_million_pixels_across_are_clipped_exactly() {
    let scr = Screen::new(64, 48, 8);
    let m = 32767 * ONE;
    let cases = [
        [[-m, -m / 3, 0, ONE], [m, -m / 7, 0, ONE], [0, m, 0, ONE]],
        [[-m, ONE / 3, 0, ONE], [m, -ONE / 5, 0, ONE], [m, m, 0, ONE]],
        [
            [-m, -m, 0, ONE],
            [m / 5, -m, 0, ONE],
            [m, m - 12345, 0, ONE],
        ],
    ];
    for (k, tri) in cases.into_iter().enumerate() {
        let (hits, edge) = clipped_case(scr, tri, &format!("1e6 px #{k}"));
        assert!(
            hits.iter().sum::<u32>() > 0 && edge < 64,
            "#{k}: {edge} pixels within the margin"
        );
    }
    // A quad made of two such triangles covers the screen exactly once.
    let (v, t) = quad([
        [-m, -m, 0, ONE],
        [m, -m + 5, 0, ONE],
        [m, m, 0, ONE],
        [-m + 3, m, 0, ONE],
    ]);
    assert!(exact_case(scr, &v, &t, CullMode::None, "1e6 px quad")
        .iter()
        .all(|&h| h == 1));
}

// --- the eye, w = 0 and the near plane ----------------------------------------------------------

/// Clip coordinates of eye-space points through the S1-like projection (fovy 1, near 0.1, far
/// 100), exactly as a vertex shader computes them.
fn eye(scr: Screen, p: [f32; 3]) -> Clip {
    let m = Mat4F::perspective(1.0, scr.w as f32 / scr.h as f32, 0.1, 100.0)
        .unwrap()
        .to_fixed()
        .unwrap();
    let c = m
        .transform_point(Vec3::from_f32(p[0], p[1], p[2]).unwrap())
        .unwrap();
    [c.x, c.y, c.z, c.w].map(|s| s.to_bits() as i64)
}

/// Hard: one vertex behind the eye (w < 0) projects to the wrong side if divided; the near plane
/// must cut both edges to it, and the floor-like triangle then reaches the screen bottom.
#[test]
fn vertex_behind_the_eye_is_clipped_at_the_near_plane() {
    let scr = Screen::new(64, 48, 8);
    let tri = [
        eye(scr, [-1.0, -0.5, -2.0]),
        eye(scr, [1.0, -0.5, -2.0]),
        eye(scr, [0.2, -0.5, 1.0]),
    ];
    assert!(tri[2][3] < 0);
    let (hits, edge) = clipped_case(scr, tri, "behind the eye");
    assert_eq!((hits.iter().sum::<u32>(), edge), (681, 0));
    // The mirrored triangle shares the edge to the vertex behind the eye: watertight.
    let (v, t) = (
        vec![tri[0], tri[1], tri[2], eye(scr, [-1.5, -0.5, 0.5])],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    assert!(
        exact_case(scr, &v, &t, CullMode::None, "behind the eye, pair")
            .iter()
            .all(|&h| h <= 1)
    );
}

/// Hard: the near-plane intersections of both edges to B land *exactly* on w = 0, z = 0 (points
/// at infinity); the eye plane w >= 2^-16 must then cut them, and the guard band the result.
#[test]
fn near_plane_intersections_exactly_on_w_zero() {
    let scr = Screen::new(64, 48, 8);
    let h = ONE / 2;
    let (a, b, c) = (
        [h / 2, h / 2, h, ONE],
        [-h, -h / 2, -h, -ONE],
        [h, -h, h, ONE],
    );
    let near = clip_triangle(&scr.viewport(), [a, b, c].map(|p| cv(p, [])), Outcode::NEAR);
    let at_infinity: Vec<_> = near.iter().filter(|v| v.position_bits()[3] == 0).collect();
    assert_eq!(
        at_infinity.len(),
        2,
        "both near-plane vertices are on w = 0"
    );
    let (hits, edge) = clipped_case(scr, [a, b, c], "w = 0 after near clipping");
    assert_eq!((hits.iter().sum::<u32>(), edge), (1_368, 0));
}

/// Hard: an input vertex exactly on w = 0 (and on the near plane, z = -w = 0) is a direction,
/// not a point: the triangle is a strip reaching to infinity along it.
#[test]
fn input_vertex_exactly_on_w_zero() {
    let scr = Screen::new(64, 48, 8);
    let tri = [
        [ONE / 8, ONE / 16, 0, 0],
        [-ONE / 2, -ONE / 2, 0, ONE],
        [ONE / 4, -ONE / 2, 0, ONE],
    ];
    let (hits, edge) = clipped_case(scr, tri, "vertex on w = 0");
    assert_eq!((hits.iter().sum::<u32>(), edge), (324, 0));
}

/// Hard: z = -w exactly is inside (no clip, no new vertex) and has window depth 0, the stored
/// minimum 1; one raw unit nearer is clipped.
#[test]
fn vertex_exactly_on_the_near_plane_is_not_clipped() {
    let scr = Screen::new(64, 48, 8);
    let w = ONE;
    let mk = |dz: i64| {
        [
            [-w / 2, -w / 2, -w - dz, w],
            [w / 2, -w / 2, 0, w],
            [0, w / 2, 0, w],
        ]
    };
    let vs: Vec<(Clip, [i32; 0])> = mk(0).iter().map(|v| (*v, [])).collect();
    let f = render_probe::<0, Depth16>(
        scr,
        (64, 48),
        &vs,
        &[[0, 1, 2]],
        &RenderState::DEFAULT.with_cull(CullMode::None),
    );
    assert_eq!(f.stats.triangles_clipped, 0);
    // The pixel centre nearest the vertex on the near plane stores 854 (of 65535), the only
    // value below 1000.
    assert_eq!(f.depth.iter().min(), Some(&854));
    assert_eq!(f.depth.iter().filter(|&&d| d < 1000).count(), 1);
    exact_case(
        scr,
        &mk(0),
        &[[0, 1, 2]],
        CullMode::None,
        "on the near plane",
    );
    let g = render_probe::<0, Depth16>(
        scr,
        (64, 48),
        &mk(1).map(|v| (v, [])),
        &[[0, 1, 2]],
        &always(CullMode::None),
    );
    assert_eq!(g.stats.triangles_clipped, 1);
    exact_case(
        scr,
        &mk(1),
        &[[0, 1, 2]],
        CullMode::None,
        "one unit in front of the near plane",
    );
}

/// Hard: a floor quad passing beside and under the camera crosses the near plane and leaves the
/// guard band sideways in the same triangles, so the clipper chains near, eye-free and side
/// planes; the shared diagonal must stay watertight.
#[test]
fn quad_crossing_the_near_and_a_side_plane_at_once() {
    let scr = Screen::new(64, 48, 8);
    let v = vec![
        eye(scr, [-3000.0, -1.0, -30.0]),
        eye(scr, [2.0, -1.0, -30.0]),
        eye(scr, [2.0, -1.0, 5.0]),
        eye(scr, [-3000.0, -1.0, 5.0]),
    ];
    let t = vec![[0u32, 1, 3], [1, 2, 3]];
    let hits = exact_case(scr, &v, &t, CullMode::None, "near + side");
    assert!(hits.iter().all(|&h| h <= 1));
    for tk in &t {
        let tri = tk.map(|i| v[i as usize]);
        assert!(planes_for(scr, &tri).unwrap() & (Outcode::NEAR | Outcode::GUARD_LEFT) != 0);
        let one = exact_case(scr, &tri, &[[0, 1, 2]], CullMode::None, "near + side, one");
        assert_matches_f64(scr, &one, &f64_cover(scr, tri), "near + side f64");
    }
}

/// Hard: a vertex exactly on each clip plane (near, far, the four view-volume sides, the four
/// guard planes, w = 2^-16) counts as inside: no clipping, no new vertex, exact coverage.
#[test]
fn vertices_exactly_on_each_clip_plane() {
    let scr = Screen::new(64, 48, 8);
    let (kx, ky) = scr.guard();
    let w = ONE;
    let base = [[-w / 4, -w / 4, 0, w], [w / 4, -w / 4, 0, w]];
    let on = [
        ("near", [0, w / 4, -w, w]),
        ("far", [0, w / 4, w, w]),
        ("left", [-w, w / 4, 0, w]),
        ("right", [w, w / 4, 0, w]),
        ("bottom", [0, -w, 0, w]),
        ("top", [0, w, 0, w]),
        ("guard left", [-kx * w, w / 4, 0, w]),
        ("guard right", [kx * w, w / 4, 0, w]),
        ("guard bottom", [0, -ky * w, 0, w]),
        ("guard top", [0, ky * w, 0, w]),
        ("w = 2^-16", [0, 0, 0, 1]),
        ("w = 2^-16 on the guard band", [kx, ky, 1, 1]),
    ];
    for (what, p) in on {
        let tri = [base[0], base[1], p];
        assert_eq!(planes_for(scr, &tri), Some(0), "{what}");
        let vs = tri.map(|v| (v, []));
        let f =
            render_probe::<0, Depth16>(scr, (64, 48), &vs, &[[0, 1, 2]], &always(CullMode::None));
        assert_eq!(f.stats.triangles_clipped, 0, "{what}");
        exact_case(scr, &tri, &[[0, 1, 2]], CullMode::None, what);
        // Asked to clip anyway, the clipper returns the triangle unchanged.
        let poly = clip_triangle(&scr.viewport(), tri.map(|v| cv(v, [])), Outcode::MUST_CLIP);
        let back: Vec<Clip> = poly
            .iter()
            .map(|v| v.position_bits().map(|c| c as i64 >> 16))
            .collect();
        assert_eq!(back, tri.to_vec(), "{what}: no new vertex");
    }
}

// --- zero area, sub-pixel ----------------------------------------------------------------------

/// Hard: distinct inputs that snap to one point or onto one line, at every scale: sub-sub-pixel
/// offsets, collinear across 4000 px (cross products near 2^45 that must cancel exactly), and
/// collinear across the whole guard band (i64 path).
#[test]
fn zero_area_after_snapping_at_every_scale() {
    let wide = Screen::new(4096, 16, 8);
    let s64 = Screen::new(64, 64, 8);
    let (kx, _) = s64.guard();
    let cases: Vec<(Screen, [Clip; 3], &str)> = vec![
        (
            wide,
            [
                exact_at(wide, 100 * 1024 + 512, 8704, 10, 1 << 24),
                exact_at(wide, 100 * 1024 + 513, 8704, 10, 1 << 24),
                exact_at(wide, 100 * 1024 + 512, 8705, 10, 1 << 24),
            ],
            "one point",
        ),
        (
            wide,
            [
                exact_at(wide, 0, 0, 8, 1 << 24),
                exact_at(wide, 3000 * 256, 9 * 256, 8, 1 << 24),
                exact_at(wide, 4000 * 256, 12 * 256, 8, 1 << 24),
            ],
            "collinear 4000 px",
        ),
        (
            wide,
            [
                exact_at(wide, 1, 1, 10, 1 << 24),
                exact_at(wide, 3000 * 1024 + 1, 9 * 1024, 10, 1 << 24),
                exact_at(wide, 4000 * 1024, 12 * 1024 + 1, 10, 1 << 24),
            ],
            "collinear after snapping",
        ),
        (
            s64,
            [
                [-kx * ONE, -kx * ONE, 0, ONE],
                [kx * ONE, kx * ONE, 0, ONE],
                [ONE, ONE, 0, ONE],
            ],
            "collinear across the guard band",
        ),
    ];
    for (scr, tri, what) in cases {
        for cull in [CullMode::None, CullMode::Back, CullMode::Front] {
            let f = render_probe::<0, Depth16>(
                scr,
                (scr.w, scr.h),
                &tri.map(|v| (v, [])),
                &[[0, 1, 2]],
                &always(cull),
            );
            assert!(f.px.iter().all(|p| !p.hit), "{what}: drawn");
            assert_eq!(f.stats.triangles_degenerate, 1, "{what}: {:?}", f.stats);
        }
    }
}

/// Hard: triangles smaller than a pixel hit at most one centre, and which one (if any) is a
/// decision at sub-pixel precision, ties included.
#[test]
fn subpixel_triangles_hit_zero_or_one_pixel() {
    let scr = Screen::new(16, 16, 8);
    let mut rng = Rng::new(4);
    let (mut zero, mut one) = (0, 0);
    for _ in 0..400 {
        let (cx, cy) = (rng.range(256, 15 * 256), rng.range(256, 15 * 256));
        let tri: [Clip; 3] = [0; 3].map(|_| {
            exact_at(
                scr,
                cx + rng.range(-120, 120),
                cy + rng.range(-120, 120),
                8,
                ONE,
            )
        });
        let hits = exact_case(scr, &tri, &[[0, 1, 2]], CullMode::None, "sub-pixel");
        match hits.iter().sum::<u32>() {
            0 => zero += 1,
            1 => one += 1,
            n => panic!("a sub-pixel triangle hit {n} pixels"),
        }
    }
    assert_eq!((zero, one), (364, 36));
}

/// Hard: one tiny triangle (3/16 px across) moved in 1/16 px steps around the centre of pixel
/// (8, 8): 36 positions, several putting the centre exactly on an edge or a vertex.
#[test]
fn thirty_six_tiny_triangles_shifted_by_a_sixteenth_around_a_pixel_centre() {
    let scr = Screen::new(16, 16, 8);
    let c = 8 * 256 + 128;
    let shape = [(-24, -16), (24, -16), (0, 32)]; // in 1/256 px: contains the centre
    let mut covered = 0;
    for k in -3..=2i64 {
        for l in -3..=2i64 {
            let tri = shape.map(|(x, y)| exact_at(scr, c + x + 16 * k, c + y + 16 * l, 8, ONE));
            for t in [[0u32, 1, 2], [0, 2, 1]] {
                let hits = exact_case(scr, &tri, &[t], CullMode::None, &format!("tiny ({k}, {l})"));
                assert!(hits.iter().sum::<u32>() <= 1);
                assert!(hits
                    .iter()
                    .enumerate()
                    .all(|(i, &h)| h == 0 || i == 8 * 16 + 8));
                covered += hits.iter().sum::<u32>();
            }
        }
    }
    // Both windings agree; the reference decides that 6 of the 36 positions cover the centre.
    assert_eq!(covered, 2 * 6);
}
