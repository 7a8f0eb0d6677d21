//! The `f64` reference renderer against analytic answers: pixel counts of known shapes, the
//! top-left rule on shared edges and fans, plane depth, perspective-correct interpolation,
//! near-plane clipping, culling, the depth test; and S1 frame 0 against fixel.

use fixel::host::metrics::{compare, mask_not_clear, Measured, Truth};
use fixel::host::reference::{
    ClipMesh, DepthMode, DrawOptions, Interpolation, Mat4d, ReferenceError, ReferenceFrame,
};
use fixel::math::Mat4F;
use fixel::pipeline::CullMode;
use std::f64::consts::PI;

const NO_CULL: DrawOptions = DrawOptions {
    cull: CullMode::None,
    depth: DepthMode::Less,
    interpolation: Interpolation::Perspective,
    subpixel_bits: None,
};

/// Clip position (w = 1, z = `z`) of screen point `(sx, sy)` on a `w x h` screen.
fn at(w: u32, h: u32, sx: f64, sy: f64, z: f64) -> [f64; 4] {
    [2.0 * sx / w as f64 - 1.0, 1.0 - 2.0 * sy / h as f64, z, 1.0]
}

fn draw(frame: &mut ReferenceFrame, pos: &[[f64; 4]], tris: &[[u32; 3]], opts: &DrawOptions) {
    let mesh = ClipMesh {
        positions: pos,
        attributes: &[],
        triangles: tris,
    };
    frame.draw(&mesh, opts).unwrap();
}

/// Every pixel's hit count, as a predicate's expected 0/1.
fn assert_covers_exactly(frame: &ReferenceFrame, inside: impl Fn(u32, u32) -> bool) {
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            assert_eq!(frame.hits(x, y), inside(x, y) as u32, "pixel ({x}, {y})");
            assert_eq!(frame.id(x, y).is_some(), inside(x, y), "pixel ({x}, {y})");
        }
    }
}

#[test]
fn right_triangle_covers_its_analytic_pixels() {
    // (0, 0), (32, 0), (0, 32) px: the hypotenuse x + y = 32 is a right edge, so centres on
    // it are out: i + j <= 30, 31·32/2 = 496 pixels. Both windings.
    for tri in [[0, 1, 2], [0, 2, 1]] {
        let pos = [
            at(64, 64, 0.0, 0.0, 0.0),
            at(64, 64, 32.0, 0.0, 0.0),
            at(64, 64, 0.0, 32.0, 0.0),
        ];
        let mut f = ReferenceFrame::new(64, 64, 0);
        draw(&mut f, &pos, &[tri], &NO_CULL);
        assert_eq!(f.covered_count(), 496);
        assert_covers_exactly(&f, |x, y| x + y <= 30);
    }
    // The mirror image (32, 0), (32, 32), (0, 32): its hypotenuse is a left edge, so the 32
    // centres on it are in: i + j >= 31 within the 32x32 square, 32·33/2 = 528.
    let pos = [
        at(64, 64, 32.0, 0.0, 0.0),
        at(64, 64, 32.0, 32.0, 0.0),
        at(64, 64, 0.0, 32.0, 0.0),
    ];
    let mut f = ReferenceFrame::new(64, 64, 0);
    draw(&mut f, &pos, &[[0, 1, 2]], &NO_CULL);
    assert_eq!(f.covered_count(), 528);
    assert_covers_exactly(&f, |x, y| x < 32 && y < 32 && x + y >= 31);
}

#[test]
fn rectangle_of_known_area_covers_its_pixel_count() {
    // [0, 17.3] x [0, 9.9]: centres x < 17.3 (17 columns), y < 9.9 (10 rows).
    let (w, h) = (40, 30);
    let pos = [
        at(w, h, 0.0, 0.0, 0.0),
        at(w, h, 17.3, 0.0, 0.0),
        at(w, h, 17.3, 9.9, 0.0),
        at(w, h, 0.0, 9.9, 0.0),
    ];
    let mut f = ReferenceFrame::new(w, h, 0);
    draw(&mut f, &pos, &[[0, 1, 2], [0, 2, 3]], &NO_CULL);
    assert_eq!(f.covered_count(), 170);
    assert_eq!(f.double_hits(), 0);
    assert_covers_exactly(&f, |x, y| x < 17 && y < 10);
}

#[test]
fn shared_edges_through_centres_cover_each_pixel_once() {
    // Rectangle [2.5, 10.5] x [3.5, 7.5]: every edge runs through pixel centres. Left and
    // top edges keep theirs: columns 2..=9, rows 3..=6, 32 pixels. Both diagonals: the one
    // from (2.5, 3.5) to (10.5, 7.5) passes through the centres (4.5, 4.5), (6.5, 5.5) and
    // (8.5, 6.5), the other through (6.5, 5.5).
    let (w, h) = (16, 12);
    let pos = [
        at(w, h, 2.5, 3.5, 0.0),
        at(w, h, 10.5, 3.5, 0.0),
        at(w, h, 10.5, 7.5, 0.0),
        at(w, h, 2.5, 7.5, 0.0),
    ];
    for tris in [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]] {
        let mut f = ReferenceFrame::new(w, h, 0);
        draw(&mut f, &pos, &tris, &NO_CULL);
        assert_eq!(f.covered_count(), 32);
        assert_eq!(f.double_hits(), 0);
        assert_covers_exactly(&f, |x, y| (2..10).contains(&x) && (3..7).contains(&y));
    }
}

#[test]
fn fan_around_a_pixel_centre_covers_the_screen_once() {
    // Hub on the centre (16.5, 16.5); spokes along the row, the column and both diagonals
    // through it, so centres lie on every spoke. The rim octagon encloses the 32x32 screen.
    let (w, h) = (32, 32);
    let rim = [
        (-15.5, -15.5),
        (16.5, -20.0),
        (48.5, -15.5),
        (60.0, 16.5),
        (48.5, 48.5),
        (16.5, 60.0),
        (-15.5, 48.5),
        (-20.0, 16.5),
    ];
    let mut pos = vec![at(w, h, 16.5, 16.5, 0.0)];
    pos.extend(rim.iter().map(|(x, y)| at(w, h, *x, *y, 0.0)));
    let tris: Vec<[u32; 3]> = (0..8).map(|k| [0, 1 + k, 1 + (k + 1) % 8]).collect();
    for opts in [
        NO_CULL,
        DrawOptions::default(),
        DrawOptions {
            cull: CullMode::Front,
            ..DrawOptions::default()
        },
    ] {
        let mut f = ReferenceFrame::new(w, h, 0);
        draw(&mut f, &pos, &tris, &opts);
        // Clockwise as seen on the screen (up-left, up, up-right, ...): positive area with
        // y down, clockwise in NDC: back faces.
        let expect = opts.cull != CullMode::Back;
        assert_covers_exactly(&f, |_, _| expect);
    }
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A jittered grid over `[-8, 40] x [-8, 32]` px (spacing 4, jitter at most 0.75 per axis, so
/// every cell stays convex), triangulated with random diagonals, on a 32x24 screen. `dyadic`: jitter in quarter pixels, some vertices on pixel centres, `w = 1`
/// (exact); otherwise arbitrary jitter and a random `w` per vertex (every projection rounds).
fn grid_mesh(rng: &mut Rng, dyadic: bool) -> (Vec<[f64; 4]>, Vec<[u32; 3]>) {
    let (w, h) = (32, 24);
    let (nx, ny) = (13, 11);
    let mut pos = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (bx, by) = (-8.0 + 4.0 * i as f64, -8.0 + 4.0 * j as f64);
            let inner = i > 0 && j > 0 && i < nx - 1 && j < ny - 1;
            let (jx, jy) = if !inner {
                (0.0, 0.0)
            } else if dyadic {
                if rng.next() % 3 == 0 {
                    (0.5, 0.5) // on a pixel centre
                } else {
                    (
                        (rng.next() % 7) as f64 * 0.25 - 0.75,
                        (rng.next() % 7) as f64 * 0.25 - 0.75,
                    )
                }
            } else {
                (rng.unit() * 1.5 - 0.75, rng.unit() * 1.5 - 0.75)
            };
            let p = at(w, h, bx + jx, by + jy, rng.unit() - 0.5);
            let s = if dyadic { 1.0 } else { 0.3 + 3.0 * rng.unit() };
            pos.push(p.map(|c| c * s));
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let v = |di: u32, dj: u32| (j + dj) * nx + i + di;
            if rng.next() % 2 == 0 {
                tris.push([v(0, 0), v(1, 0), v(1, 1)]);
                tris.push([v(0, 0), v(1, 1), v(0, 1)]);
            } else {
                tris.push([v(0, 0), v(1, 0), v(0, 1)]);
                tris.push([v(1, 0), v(1, 1), v(0, 1)]);
            }
        }
    }
    (pos, tris)
}

#[test]
fn random_triangulations_are_watertight() {
    let mut rng = Rng(7);
    for round in 0..16 {
        let (pos, tris) = grid_mesh(&mut rng, round % 2 == 0);
        let mut f = ReferenceFrame::new(32, 24, 0);
        draw(&mut f, &pos, &tris, &NO_CULL);
        assert_covers_exactly(&f, |_, _| true);
        assert_eq!(f.stats().fragments, 32 * 24, "round {round}");
    }
}

/// Projection with fov 90 degrees (`f = 1`), aspect 1, near 1, far 10.
fn proj_90(near: f64, far: f64) -> Mat4d {
    Mat4d::perspective(PI / 2.0, 1.0, near, far)
}

/// The quad `x_e in [-0.9, 4]`, `y_e in [-10, 10]` in the eye-space plane `z_e = -(2 + x_e)`,
/// with attribute `u = (x_e + 0.9) / 4.9`.
fn slanted_quad() -> (Vec<[f64; 4]>, Vec<f64>, [[u32; 3]; 2]) {
    let p = proj_90(1.0, 10.0);
    let eye = [
        [-0.9, -10.0, -1.1],
        [4.0, -10.0, -6.0],
        [4.0, 10.0, -6.0],
        [-0.9, 10.0, -1.1],
    ];
    let pos = p.transform_points(&eye);
    let u = eye.iter().map(|e| (e[0] + 0.9) / 4.9).collect();
    (pos, u, [[0, 1, 2], [0, 2, 3]])
}

/// NDC x of the centre of column `i` on a 16-pixel screen.
fn ndc_x(i: u32) -> f64 {
    (i as f64 + 0.5) / 8.0 - 1.0
}

#[test]
fn plane_depth_and_perspective_correct_u_match_analytic_values() {
    // Along the ray through NDC (px, py), the eye distance on the plane is t = 2 / (1 - px),
    // so window depth is far/(far - near)·(1 - near/t) = (5/9)(1 + px) and x_e = 2px/(1 - px).
    let (pos, u, tris) = slanted_quad();
    let mesh = ClipMesh {
        positions: &pos,
        attributes: &u,
        triangles: &tris,
    };
    let mut f = ReferenceFrame::new(16, 16, 1);
    f.draw(&mesh, &NO_CULL).unwrap();
    let mut a = ReferenceFrame::new(16, 16, 1);
    let affine = DrawOptions {
        interpolation: Interpolation::Affine,
        ..NO_CULL
    };
    a.draw(&mesh, &affine).unwrap();
    // The quad spans NDC x from -0.9/1.1 = -0.818 to 4/6: column centres -0.8125 (column 1)
    // to 0.5625 (column 12), every row.
    let (left, right) = (-0.9 / 1.1, 4.0 / 6.0);
    assert_eq!(f.covered_count(), 12 * 16);
    assert_eq!(f.double_hits(), 0);
    for y in 0..16 {
        for x in 1..=12 {
            let px = ndc_x(x);
            let depth = f.depth(x, y).unwrap();
            assert!((depth - 5.0 / 9.0 * (1.0 + px)).abs() < 1e-14, "({x}, {y})");
            let xe = 2.0 * px / (1.0 - px);
            let u = f.values(x, y).unwrap()[0];
            assert!((u - (xe + 0.9) / 4.9).abs() < 1e-13, "({x}, {y}): {u}");
            // Screen-linear: the trapezoid's left and right sides are vertical, so affine u
            // is (px - left) / (right - left) in both triangles.
            let ua = a.values(x, y).unwrap()[0];
            assert!(
                (ua - (px - left) / (right - left)).abs() < 1e-13,
                "({x}, {y})"
            );
            // Depth does not depend on the attribute mode.
            assert_eq!(a.depth(x, y), Some(depth));
        }
    }
    // The two modes really differ (by up to 0.26 in u here).
    let gap = (f.values(7, 8).unwrap()[0] - a.values(7, 8).unwrap()[0]).abs();
    assert!(gap > 0.2, "{gap}");
}

/// The floor `y_e = -1` seen with fov 90 degrees, near 2, far 100: a triangle from behind the
/// eye (`w = -10`) to beyond the far plane.
fn floor_positions() -> Vec<[f64; 4]> {
    let p = proj_90(2.0, 100.0);
    p.transform_points(&[
        [-500.0, -1.0, -150.0],
        [500.0, -1.0, -150.0],
        [0.0, -1.0, 10.0],
        [0.0, -1.0, -150.0],
    ])
}

#[test]
fn near_and_far_clipping_leave_the_analytic_band() {
    // On the floor, eye distance t projects to NDC y = -1/t: the near line t = 2 is screen
    // y = 24 and the far line t = 100 is y = 16.16 on a 32x32 screen. Rows 16..=23, full
    // width (the triangle is wider than the view at every visible distance).
    let pos = floor_positions();
    let mut f = ReferenceFrame::new(32, 32, 0);
    draw(&mut f, &pos, &[[0, 1, 2]], &NO_CULL);
    assert_covers_exactly(&f, |_, y| (16..24).contains(&y));
    assert_eq!(f.stats().clipped, 1);
    // Depth on row j: t = 1 / -py, depth = 100/98·(1 - 2/t).
    for y in 16..24 {
        let py = 1.0 - (y as f64 + 0.5) / 16.0;
        let expect = 100.0 / 98.0 * (1.0 - 2.0 * -py);
        let d = f.depth(5, y).unwrap();
        assert!((d - expect).abs() < 1e-12, "row {y}: {d} vs {expect}");
    }
    // The same region split in two along a diagonal that itself crosses the eye plane.
    let mut g = ReferenceFrame::new(32, 32, 0);
    draw(&mut g, &pos, &[[0, 3, 2], [3, 1, 2]], &NO_CULL);
    assert_covers_exactly(&g, |_, y| (16..24).contains(&y));
    // Only the part behind the eye: nothing.
    let mut e = ReferenceFrame::new(32, 32, 0);
    let behind = proj_90(2.0, 100.0).transform_points(&[
        [-5.0, -1.0, 1.0],
        [5.0, -1.0, 1.0],
        [0.0, -1.0, 10.0],
    ]);
    draw(&mut e, &behind, &[[0, 1, 2]], &NO_CULL);
    assert_eq!((e.covered_count(), e.stats().empty), (0, 1));
}

#[test]
fn clipped_polygons_interpolate_in_both_modes() {
    // w = 1 everywhere, so affine and perspective-correct interpolation agree, also over the
    // fan of a clipped polygon. Screen (0, 0) and (32, 0) at z = zt, (0, 32) at z = zb, so
    // z = zt + (zb - zt)·sy/32 and the near plane z = -1 cuts at sy = 16 (no centre on it).
    // zt = -3, zb = 1: a triangle is left, i + j <= 30 with j >= 16: 15 + ... + 1 = 120 pixels.
    // zt = 1, zb = -3: a quadrilateral, j <= 15: 31 + ... + 16 = 376 pixels.
    // Attributes (sx, sy): at a covered pixel they are its centre.
    let (w, h) = (32, 32);
    for (zt, zb, count) in [(-3.0, 1.0, 120), (1.0, -3.0, 376)] {
        let pos = [
            at(w, h, 0.0, 0.0, zt),
            at(w, h, 32.0, 0.0, zt),
            at(w, h, 0.0, 32.0, zb),
        ];
        let attributes = [0.0, 0.0, 32.0, 0.0, 0.0, 32.0];
        let mesh = ClipMesh {
            positions: &pos,
            attributes: &attributes,
            triangles: &[[0, 1, 2]],
        };
        let lower = zt < zb;
        for interpolation in [Interpolation::Perspective, Interpolation::Affine] {
            let mut f = ReferenceFrame::new(w, h, 2);
            let opts = DrawOptions {
                interpolation,
                ..NO_CULL
            };
            f.draw(&mesh, &opts).unwrap();
            assert_eq!((f.stats().clipped, f.covered_count()), (1, count));
            assert_covers_exactly(&f, |x, y| x + y <= 30 && (y >= 16) == lower);
            for (i, id) in f.ids().iter().enumerate() {
                let (x, y) = ((i % 32) as u32, (i / 32) as u32);
                if id.is_none() {
                    continue;
                }
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let v = f.values(x, y).unwrap();
                assert!(
                    (v[0] - cx).abs() < 1e-12 && (v[1] - cy).abs() < 1e-12,
                    "{v:?}"
                );
                let depth = (zt + (zb - zt) * cy / 32.0 + 1.0) / 2.0;
                assert!((f.depth(x, y).unwrap() - depth).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn culling_modes_keep_the_right_faces() {
    // Front: counter-clockwise in NDC = clockwise on screen (y down); 496 pixels top-left.
    // Back: the 528-pixel mirror triangle in the bottom right, clockwise in NDC.
    let (w, h) = (64, 64);
    let pos = [
        at(w, h, 0.0, 0.0, 0.0),
        at(w, h, 0.0, 32.0, 0.0),
        at(w, h, 32.0, 0.0, 0.0),
        at(w, h, 64.0, 32.0, 0.0),
        at(w, h, 64.0, 64.0, 0.0),
        at(w, h, 32.0, 64.0, 0.0),
    ];
    let tris = [[0, 1, 2], [3, 4, 5]];
    for (cull, front, back) in [
        (CullMode::None, true, true),
        (CullMode::Back, true, false),
        (CullMode::Front, false, true),
    ] {
        let mut f = ReferenceFrame::new(w, h, 0);
        draw(
            &mut f,
            &pos,
            &tris,
            &DrawOptions {
                cull,
                ..DrawOptions::default()
            },
        );
        let expect = 496 * front as usize + 528 * back as usize;
        assert_eq!(f.covered_count(), expect, "{cull:?}");
        assert_eq!(f.stats().culled, 2 - front as u64 - back as u64);
        assert_eq!(f.id(1, 1).is_some(), front);
        assert_eq!(f.id(62, 62).is_some(), back);
    }
    // Zero area draws nothing in any mode.
    let flat = [
        at(w, h, 0.0, 0.0, 0.0),
        at(w, h, 10.0, 10.0, 0.0),
        at(w, h, 20.0, 20.0, 0.0),
    ];
    let mut f = ReferenceFrame::new(w, h, 0);
    draw(&mut f, &flat, &[[0, 1, 2]], &NO_CULL);
    assert_eq!((f.covered_count(), f.stats().empty), (0, 1));
}

#[test]
fn depth_test_less_keeps_the_nearest_and_none_the_last() {
    // Two screen-filling triangle pairs: A at z = 0.5 (depth 0.75), B at z = -0.5 (0.25).
    let (w, h) = (8, 8);
    let quad = |z| {
        [
            at(w, h, 0.0, 0.0, z),
            at(w, h, 8.0, 0.0, z),
            at(w, h, 8.0, 8.0, z),
            at(w, h, 0.0, 8.0, z),
        ]
    };
    let tris = [[0u32, 1, 2], [0, 2, 3]];
    let (a, b) = (quad(0.5), quad(-0.5));
    for depth in [DepthMode::Less, DepthMode::None] {
        for a_first in [true, false] {
            let mut f = ReferenceFrame::new(w, h, 0);
            let opts = DrawOptions { depth, ..NO_CULL };
            let order = if a_first { [&a, &b] } else { [&b, &a] };
            for p in order {
                draw(&mut f, p, &tris, &opts);
            }
            // B is nearer; without a test the second draw (ids 2, 3) wins.
            let b_wins = depth == DepthMode::Less || a_first;
            let expect = if b_wins { 0.25 } else { 0.75 };
            let b_ids = if a_first { 2..4 } else { 0..2 };
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(f.depth(x, y), Some(expect));
                    assert_eq!(b_ids.contains(&f.id(x, y).unwrap()), b_wins);
                    assert_eq!(f.hits(x, y), 2);
                }
            }
            assert_eq!(f.double_hits(), 64);
        }
    }
    // Equal depth: strict less keeps the first surface.
    let mut f = ReferenceFrame::new(w, h, 0);
    draw(&mut f, &a, &tris, &NO_CULL);
    draw(&mut f, &a, &tris, &NO_CULL);
    assert!(f.ids().iter().all(|i| i.unwrap() < 2));
}

#[test]
fn invalid_meshes_are_rejected_and_draw_nothing() {
    let pos = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
    ];
    let mut f = ReferenceFrame::new(8, 8, 1);
    let bad = |positions: &[[f64; 4]], attributes: &[f64], triangles: &[[u32; 3]]| {
        let mut f = ReferenceFrame::new(8, 8, 1);
        let r = f.draw(
            &ClipMesh {
                positions,
                attributes,
                triangles,
            },
            &NO_CULL,
        );
        assert_eq!(f.covered_count(), 0);
        r
    };
    assert_eq!(
        bad(&pos, &[0.0; 2], &[[0, 1, 2]]),
        Err(ReferenceError::AttributeCount {
            expected: 3,
            given: 2
        })
    );
    assert_eq!(
        bad(&pos, &[0.0; 3], &[[0, 1, 2], [0, 1, 3]]),
        Err(ReferenceError::Index { triangle: 1 })
    );
    assert_eq!(
        bad(&pos, &[0.0, f64::NAN, 0.0], &[[0, 1, 2]]),
        Err(ReferenceError::NonFinite { vertex: 1 })
    );
    let mut far = pos;
    far[2][3] = 1e20;
    assert_eq!(
        bad(&far, &[0.0; 3], &[[0, 1, 2]]),
        Err(ReferenceError::OutOfRange { vertex: 2 })
    );
    // A valid draw returns consecutive ids.
    let mesh = ClipMesh {
        positions: &pos,
        attributes: &[0.0; 3],
        triangles: &[[0, 1, 2], [0, 2, 1]],
    };
    assert_eq!(f.draw(&mesh, &NO_CULL), Ok(0));
    assert_eq!(f.draw(&mesh, &NO_CULL), Ok(2));
}

#[test]
fn matrices_agree_with_mat4f() {
    let close = |a: Mat4d, b: Mat4F, tol: f64| {
        for (ra, rb) in a.0.iter().zip(b.0.iter()) {
            for (x, y) in ra.iter().zip(rb.iter()) {
                assert!(
                    (x - *y as f64).abs() <= tol * (1.0 + x.abs()),
                    "{a:?} vs {b:?}"
                );
            }
        }
    };
    close(
        Mat4d::perspective(PI / 3.0, 4.0 / 3.0, 0.1, 100.0),
        Mat4F::perspective(core::f32::consts::PI / 3.0, 4.0 / 3.0, 0.1, 100.0).unwrap(),
        1e-6,
    );
    close(
        Mat4d::look_at([1.0, 2.0, 3.0], [0.0, -0.5, 0.2], [0.0, 1.0, 0.0]),
        Mat4F::look_at([1.0, 2.0, 3.0], [0.0, -0.5, 0.2], [0.0, 1.0, 0.0]).unwrap(),
        1e-6,
    );
    for a in [0.0, 0.3, -2.0, 3.0] {
        close(
            Mat4d::rotation_x(a),
            Mat4F::rotation_x(a as f32).unwrap(),
            1e-6,
        );
        close(
            Mat4d::rotation_y(a),
            Mat4F::rotation_y(a as f32).unwrap(),
            1e-6,
        );
        close(
            Mat4d::rotation_z(a),
            Mat4F::rotation_z(a as f32).unwrap(),
            1e-6,
        );
    }
    let t = Mat4d::translation([1.0, -2.0, 3.0]).mul(&Mat4d::scale([2.0, 3.0, 4.0]));
    let tf = Mat4F::translation([1.0, -2.0, 3.0])
        .unwrap()
        .mul(&Mat4F::scale([2.0, 3.0, 4.0]).unwrap());
    close(t, tf, 0.0);
    assert_eq!(t.transform_point([1.0, 1.0, 1.0]), [3.0, 1.0, 7.0, 1.0]);
    // S1: the f64 build of the camera matches fixel's f32 matrix and its Q16.16 rounding.
    let s1 = Mat4d::perspective(PI / 3.0, 320.0 / 240.0, 0.1, 100.0)
        .mul(&Mat4d::look_at([0.0, 0.0, 2.2], [0.0; 3], [0.0, 1.0, 0.0]))
        .mul(&Mat4d::rotation_y(2.0 * PI * 17.0 / 200.0));
    close(s1, fixel::scenes::s1_mvp_f32(17, 320, 240).unwrap(), 1e-6);
    let fixed = Mat4d::from_fixed(&fixel::scenes::s1_mvp(17, 320, 240).unwrap());
    for (ra, rb) in fixed.0.iter().zip(s1.0.iter()) {
        for (x, y) in ra.iter().zip(rb.iter()) {
            assert!((x - y).abs() <= 1.0 / 131072.0 + 1e-6);
        }
    }
}

// ---- S1 against fixel ----

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::metrics::Metrics;
use fixel::host::FrameBuffer;
use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
use fixel::scenes::{
    s1_mvp, sphere_mesh, S1_FLAT_COLOR, SPHERE_COLORS, SPHERE_INDICES, SPHERE_POSITIONS,
};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};

/// S1 clip positions from fixel's own inputs: the Q16.16 positions and the Q16.16 matrix
/// (both exact in `f64`), so the only difference left is fixel's rounding and snapping.
fn s1_clip(frame: u32) -> Vec<[f64; 4]> {
    let mvp = Mat4d::from_fixed(&s1_mvp(frame, 320, 240).unwrap());
    let pts: Vec<[f64; 3]> = SPHERE_POSITIONS
        .iter()
        .map(|p| [p.x.to_num(), p.y.to_num(), p.z.to_num()])
        .collect();
    mvp.transform_points(&pts)
}

/// S1 clip positions as fixel's vertex stage outputs them: `M·p` of the Q16.16 matrix and
/// positions, computed exactly (`i128`, recomputed here rather than taken from
/// `Mat4::transform_clip`) and kept exactly (Q32.32; below `2^53` raw here, so exact in `f64`).
fn s1_clip_exact(frame: u32) -> Vec<[f64; 4]> {
    let m = s1_mvp(frame, 320, 240).unwrap().to_bits();
    SPHERE_POSITIONS
        .iter()
        .map(|p| {
            let v = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()].map(i128::from);
            m.map(|r| {
                let acc = (0..3).map(|c| i128::from(r[c]) * v[c]).sum::<i128>()
                    + (i128::from(r[3]) << 16);
                assert!(acc.unsigned_abs() < 1 << 53);
                acc as f64 / 4294967296.0
            })
        })
        .collect()
}

fn s1_triangles() -> Vec<[u32; 3]> {
    SPHERE_INDICES.iter().map(|t| t.map(u32::from)).collect()
}

/// S1 drawn by the reference, vertex colours as attributes.
fn s1_reference(frame: u32, interpolation: Interpolation) -> ReferenceFrame {
    s1_reference_of(&s1_clip(frame), interpolation, None)
}

fn s1_reference_of(
    pos: &[[f64; 4]],
    interpolation: Interpolation,
    subpixel_bits: Option<u8>,
) -> ReferenceFrame {
    let colors: Vec<f64> = SPHERE_COLORS
        .iter()
        .flat_map(|c| [c.r(), c.g(), c.b()].map(f64::from))
        .collect();
    let mut f = ReferenceFrame::new(320, 240, 3);
    let opts = DrawOptions {
        interpolation,
        subpixel_bits,
        ..DrawOptions::default()
    };
    let tris = s1_triangles();
    let mesh = ClipMesh {
        positions: pos,
        attributes: &colors,
        triangles: &tris,
    };
    f.draw(&mesh, &opts).unwrap();
    f
}

/// S1 drawn by fixel (full-frame tile, Depth16), as packed RGB on black.
fn s1_fixel(frame: u32, gouraud: bool) -> Vec<u8> {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let mut color = vec![Rgb888::BLACK; 320 * 240];
    let mut depth = vec![0u16; 320 * 240];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(320, 240), &mut color, &mut depth).unwrap();
    let mesh = sphere_mesh().unwrap();
    let mvp = s1_mvp(frame, 320, 240).unwrap();
    let mut fb = FrameBuffer::<Rgb888>::new(320, 240);
    let state = RenderState::default();
    r.render(&mut fb, |tile| {
        if gouraud {
            tile.draw(&mesh, &GouraudVs { mvp }, &GouraudFs, &state)
        } else {
            let fs = ConstantColor(S1_FLAT_COLOR);
            tile.draw(&mesh, &TransformVs { mvp }, &fs, &state)
        }
    })
    .unwrap();
    fb.to_rgb8()
}

/// Distance in pixels from `(cx, cy)` to the nearest triangle edge of the projected mesh.
fn edge_distance(pos: &[[f64; 4]], tris: &[[u32; 3]], cx: f64, cy: f64) -> f64 {
    let scr: Vec<[f64; 2]> = pos
        .iter()
        .map(|c| [(c[0] / c[3] + 1.0) * 160.0, (1.0 - c[1] / c[3]) * 120.0])
        .collect();
    let mut best = f64::INFINITY;
    for t in tris {
        for k in 0..3 {
            let (a, b) = (scr[t[k] as usize], scr[t[(k + 1) % 3] as usize]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let l2 = dx * dx + dy * dy;
            let s = (((cx - a[0]) * dx + (cy - a[1]) * dy) / l2).clamp(0.0, 1.0);
            let (ex, ey) = (a[0] + s * dx - cx, a[1] + s * dy - cy);
            best = best.min((ex * ex + ey * ey).sqrt());
        }
    }
    best
}

fn s1_flat_metrics(frame: u32) -> (Metrics, ReferenceFrame, Vec<bool>) {
    let reference = s1_reference(frame, Interpolation::Perspective);
    let image = reference.shade([0.0; 3], |_| [255.0, 128.0, 0.0]);
    let rgb = s1_fixel(frame, false);
    let covered = mask_not_clear(&rgb, [0, 0, 0]);
    let m = compare(
        &Measured::new(&rgb, &covered),
        &Truth::new(&reference, &image),
    )
    .unwrap();
    (m, reference, covered)
}

#[test]
fn s1_frame0_coverage_matches_fixel() {
    let (m, reference, _) = s1_flat_metrics(0);
    // Convex and closed: with back faces culled, no centre is covered twice.
    assert_eq!(reference.double_hits(), 0);
    // Measured: the exact reference covers the same 35,156 pixels as fixel, none missing or
    // extra, and the flat colour is exact everywhere.
    assert_eq!((m.covered_truth, m.covered_measured), (35_156, 35_156));
    assert_eq!((m.missing, m.extra), (0, 0));
    assert_eq!((m.max_error, m.psnr), (0.0, f64::INFINITY));
}

#[test]
fn s1_coverage_mismatches_are_all_within_snapping_distance() {
    // Two roundings move fixel's vertices: clip coordinates to Q16.16 (2^-17 per component
    // with w >= 1.2 here: below 0.002 px) and snapping to 1/256 px (at most sqrt(2)/512 =
    // 0.0028 px), so a centre can only change sides within 0.005 px of an edge. Measured over
    // these 20 frames: 16 mismatched pixels (2 in each of 8 frames); over all 200 frames, 222
    // (at most 4 per frame, about 1.1 per frame of 35,150 covered), the farthest 0.00208 px
    // from an edge.
    let tris = s1_triangles();
    let mut per_frame = Vec::new();
    for frame in (0..200).step_by(10) {
        let (m, reference, covered) = s1_flat_metrics(frame);
        assert_eq!(reference.double_hits(), 0, "frame {frame}");
        per_frame.push(m.mismatches());
        let pos = s1_clip(frame);
        for (i, c) in covered.iter().enumerate() {
            if *c != reference.ids()[i].is_some() {
                let (cx, cy) = ((i % 320) as f64 + 0.5, (i / 320) as f64 + 0.5);
                let d = edge_distance(&pos, &tris, cx, cy);
                assert!(d < 0.005, "frame {frame}, pixel {i}: {d} px from an edge");
            }
        }
    }
    assert_eq!(
        per_frame,
        [0, 0, 2, 2, 0, 0, 0, 2, 2, 0, 0, 0, 2, 2, 0, 0, 0, 2, 2, 0],
        "mismatched pixels in frames 0, 10, .., 190"
    );
}

#[test]
fn s1_coverage_equals_the_snapped_reference_on_every_frame() {
    // The same input (the vertex stage's exact clip positions) and the same rule (snap to
    // 1/256 px, half up; top-left rule): the fixed-point rasterizer must then cover exactly
    // the centres the f64 reference covers, on every one of the 200 frames. The unsnapped
    // reference of the test above differs by 222 pixels over the same frames.
    let mut covered_total = 0;
    for frame in 0..200 {
        let reference = s1_reference_of(&s1_clip_exact(frame), Interpolation::Perspective, Some(8));
        let image = reference.shade([0.0; 3], |_| [255.0, 128.0, 0.0]);
        let rgb = s1_fixel(frame, false);
        let covered = mask_not_clear(&rgb, [0, 0, 0]);
        let m = compare(
            &Measured::new(&rgb, &covered),
            &Truth::new(&reference, &image),
        )
        .unwrap();
        assert_eq!((m.missing, m.extra), (0, 0), "frame {frame}: {m}");
        assert_eq!(reference.double_hits(), 0, "frame {frame}");
        covered_total += m.covered_measured;
    }
    // Measured: 35,191 covered pixels per frame on average.
    assert_eq!(covered_total / 200, 35_191);
}

#[test]
fn snapping_moves_vertices_to_the_grid_half_up() {
    // A right triangle whose corners sit 0.3 px and 0.5 px off the 1-px grid (0 sub-pixel
    // bits): x = 2.3 snaps to 2, x = 10.5 to 11 (half up), y = 2.5 to 3, y = 12.3 to 12. The
    // snapped triangle (2, 3), (11, 3), (2, 12) covers the centres with i >= 2, j >= 3 and
    // (i + 0.5 - 2) + (j + 0.5 - 3) < 9 (the hypotenuse is a right edge): with
    // i = 2 + a, j = 3 + b, the pairs a + b <= 7, 36 of them.
    let (w, h) = (16, 16);
    let pos = [
        at(w, h, 2.3, 2.5, 0.0),
        at(w, h, 10.5, 2.5, 0.0),
        at(w, h, 2.3, 12.3, 0.0),
    ];
    let count = |bits: Option<u8>| {
        let mut f = ReferenceFrame::new(w, h, 0);
        let opts = DrawOptions {
            subpixel_bits: bits,
            ..NO_CULL
        };
        draw(&mut f, &pos, &[[0, 1, 2]], &opts);
        f.covered_count()
    };
    let snapped = count(Some(0));
    let manual = (0..16)
        .flat_map(|j| (0..16).map(move |i| (i, j)))
        .filter(|&(i, j)| {
            let (x, y) = (i as f64 + 0.5 - 2.0, j as f64 + 0.5 - 3.0);
            x > 0.0 && y > 0.0 && x + y < 9.0
        })
        .count();
    assert_eq!(snapped, manual);
    assert_eq!(snapped, 36);
    // Unsnapped, the triangle is 8.2 x 9.8 px and covers other centres.
    assert_ne!(count(None), snapped);
}

#[test]
fn s1_frame0_gouraud_against_the_reference() {
    // fixel's Gouraud lanes are interpolated linearly in screen space. Measured: against the
    // affine reference the largest error is 0.597 LSB (0.5 of it is rounding to 8 bits) and no
    // channel is off by more than 1 LSB; against the perspective-correct reference it is
    // 1.014 LSB (2 pixels over 1 LSB), the cost of not correcting Gouraud colours.
    let rgb = s1_fixel(0, true);
    let covered = mask_not_clear(&rgb, [0, 0, 0]);
    let mut rows = Vec::new();
    for (interp, max, over) in [
        (Interpolation::Affine, 0.6, 0),
        (Interpolation::Perspective, 1.02, 2),
    ] {
        let reference = s1_reference(0, interp);
        let image = reference.shade([0.0; 3], |s| {
            [s.attributes[0], s.attributes[1], s.attributes[2]]
        });
        let measured = Measured::new(&rgb, &covered);
        let m = compare(&measured, &Truth::new(&reference, &image)).unwrap();
        assert_eq!(m.mismatches(), 0);
        assert!(m.max_error <= max, "{interp:?}: {m}");
        assert!(m.off_by_more_than_1 <= over, "{interp:?}: {m}");
        rows.push(m.markdown_row(&format!("S1 gouraud vs {interp:?}")));
        let m8 = compare(&measured, &Truth::new(&reference, &image.rounded())).unwrap();
        // Against the ideal 8-bit image, no channel is more than 1 LSB off.
        assert!(m8.max_error <= 1.0, "{interp:?} rounded: {m8}");
        rows.push(m8.markdown_row(&format!("S1 gouraud vs {interp:?}, rounded")));
    }
    println!("{}", Metrics::MARKDOWN_HEADER);
    for r in rows {
        println!("{r}");
    }
}
