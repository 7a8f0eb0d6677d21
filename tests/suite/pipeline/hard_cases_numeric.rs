//! The named hard-case suite, part 3: precision. Depth resolution (z-fighting), interpolation
//! next to the near plane, the largest values every fixed-point format admits pushed through
//! every product of setup and interpolation (checked against i128 / exact rationals), and
//! non-finite or out-of-range `f32` at the public boundary.
//!
//! Interpolated values are compared, pixel by pixel, with the exact plane through the snapped
//! vertices (`hard::exact_lane`, i128 barycentric weights), within the bound `crate::raster`
//! states: `(i + j)/2 + 2` lane units plus `2^-32` of the lane range. Varyings are affine in
//! screen space in this library (docs/numerics.md, Conventions), so that is what is tested; depth is
//! affine in screen space for any projection.

use crate::common::hard;

use crate::common::*;
use fixel::math::Mat4F;
use fixel::math::{sin_cos, to_scalar, FloatError, Mat4, MatrixError, Vec3, Vec4};
use fixel::mesh::VertexAttributes;
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::clip::clip_triangle;
use fixel::pipeline::viewport::Outcode;
use fixel::pipeline::Depth32;
use fixel::pipeline::{ClipVertex, CullMode, Depth16, RenderState, Renderer, Stats};
use fixel::prelude::*;
use hard::*;

const L: i32 = 1 << 30; // the varying limit 2^14 in Q16.16

fn perspective_clip(scr: Screen, near: f32, far: f32, p: [f32; 3]) -> Clip {
    let m = Mat4F::perspective(1.0, scr.w as f32 / scr.h as f32, near, far).unwrap();
    let c = m
        .to_fixed()
        .unwrap()
        .transform_point(Vec3::from_f32(p[0], p[1], p[2]).unwrap())
        .unwrap();
    [c.x, c.y, c.z, c.w].map(|s| s.to_bits() as i64)
}

// --- z-fighting ----------------------------------------------------------------------------------

/// `Δz = z²(f - n)/(f·n·2^b)` (crate::depth): the eye-space separation one step of a `b`-bit
/// buffer spans at distance `z`.
fn depth_step(z: f64, n: f64, f: f64, b: i32) -> f64 {
    z * z * (f - n) / (f * n * 2f64.powi(b))
}

/// Draws the plane at eye distance `z + d` (id 0) and then the one at `z` (id 1), both tilted
/// so their depth sweeps about eight steps across the screen, with Depth16 and `Less`; returns
/// the fraction of pixels where the nearer plane won.
fn nearer_wins(z: f64, d: f64) -> f64 {
    let scr = Screen::new(96, 64, 8);
    let step = depth_step(z, 0.1, 100.0, 16);
    let (hx, hy) = (z * 0.55 * 1.5 * 1.3, z * 0.55 * 1.3);
    let tilt = 4.0 * step / hx;
    let mut verts = Vec::new();
    for (id, off) in [(0, d), (1, 0.0)] {
        for (x, y) in [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)] {
            let ze = -(z + off + tilt * x);
            let c = perspective_clip(scr, 0.1, 100.0, [x as f32, y as f32, ze as f32]);
            verts.push((c, [id << 16]));
        }
    }
    let tris = [[0, 2, 1], [0, 3, 2], [4, 6, 5], [4, 7, 6]];
    let f = render_probe::<1, Depth16>(
        scr,
        (96, 64),
        &verts,
        &tris,
        &RenderState::DEFAULT.with_cull(CullMode::None),
    );
    assert!(f.px.iter().all(|p| p.hit), "the planes cover the screen");
    f.px.iter().filter(|p| p.v[0] == 1 << 16).count() as f64 / scr.pixels() as f64
}

/// Hard: 16-bit depth at 90 of 100 units (near 0.1): one step is `Δz = 1.235` eye units. Two
/// surfaces resolve at every pixel once `d >= 1.5·Δz` (one step plus the worst interpolation
/// error of a quarter step per surface); `1.6·Δz` is tested, and `0.25·Δz` resolves only where a
/// step boundary happens to fall between them (about a quarter of the pixels).
#[test]
fn z_fighting_near_the_far_plane_resolves_from_one_and_a_half_depth_steps() {
    let z = 90.0;
    let step = depth_step(z, 0.1, 100.0, 16);
    assert!((step - 1.2349).abs() < 1e-3, "{step}");
    assert_eq!(
        nearer_wins(z, 1.6 * step),
        1.0,
        "d = 1.6 Δz must resolve everywhere"
    );
    let quarter = nearer_wins(z, 0.25 * step);
    assert!(
        quarter > 0.1 && quarter < 0.5,
        "d = Δz/4 resolved at {quarter} of the pixels"
    );
    assert_eq!(
        nearer_wins(z, 0.0),
        0.0,
        "coplanar: the first drawn keeps every pixel"
    );
}

// --- interpolation next to the near plane ------------------------------------------------------

/// Renders one triangle with `N` varyings (full-screen tile, depth `Less`) and checks every
/// piece's pixels: varyings and stored depth within the documented error of the exact planes.
fn check_interpolation<const N: usize, D>(
    scr: Screen,
    tri: [(Clip, [i32; N]); 3],
    shift: u32,
    what: &str,
) -> f64
where
    D: fixel::pipeline::DepthFormat,
    D::Stored: Into<u64>,
{
    let pieces = pipeline_pieces(scr, tri);
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    let f = render_probe::<N, D>(scr, (scr.w, scr.h), &tri, &[[0, 1, 2]], &state);
    let want = pieces_cover(scr, &pieces, CullMode::None);
    assert_eq!(
        f.hits(),
        want.iter().map(|&h| h.min(1)).collect::<Vec<_>>(),
        "{what}: coverage"
    );
    assert!(f.hits().iter().sum::<u32>() > 0, "{what}: nothing drawn");
    let mut worst = 0f64;
    for p in &pieces {
        let mask = pieces_cover(scr, std::slice::from_ref(p), CullMode::None);
        worst = worst.max(check_varyings(scr, p, &f.px, &mask, what));
        check_depth::<N, D>(scr, p, &f, &mask, shift, what);
    }
    worst
}

/// Hard: near = 1e-4 of far (0.01 and 100): one vertex on the near plane (w = 0.01, 655 raw
/// units, so its projection has only ~10 bits), two at 90 units; varyings at the format limits
/// and window depth from 0 to almost 1. No value may leave the vertex range (no blow-up) and
/// every pixel must be within the stated error of the exact screen-space planes.
#[test]
fn interpolation_with_a_vertex_at_a_near_plane_of_1e4_of_far() {
    let scr = Screen::new(96, 64, 8);
    let near = |p| perspective_clip(scr, 0.01, 100.0, p);
    for (k, v0) in [
        [0.0, -0.004, -0.01],
        [0.003, -0.002, -0.0101],
        [0.0, 0.0, -0.0100001],
    ]
    .into_iter()
    .enumerate()
    {
        let tri = [
            (near(v0), [0, 255 << 16, -L]),
            (near([-30.0, -5.0, -90.0]), [L, 0, 0]),
            (near([30.0, -5.0, -90.0]), [-L, 128 << 16, L]),
        ];
        assert!(tri[0].0[3] < 700, "w at the near plane: {}", tri[0].0[3]);
        let worst = check_interpolation::<3, Depth16>(scr, tri, 16, &format!("near 1e-4 #{k}"));
        assert!(worst < 64.0, "#{k}: worst error {worst} lane units");
        check_interpolation::<3, Depth32>(scr, tri, 6, &format!("near 1e-4 #{k}, Depth32"));
    }
}

// --- the largest admitted values --------------------------------------------------------------

/// Hard: the largest triangle the guard band admits without clipping (vertices on the guard
/// planes, `|X|` near `2^23` half sub-pixel units, area ~2^47: the `2^94` reciprocal path), with
/// varyings at ±2^14 (raw ±2^30, numerators near 2^55) and depth from the near plane to the far
/// plane (both depth formats' lane extremes).
#[test]
fn largest_values_across_the_whole_guard_band_match_exact_planes() {
    let scr = Screen::new(64, 64, 8);
    let k = scr.guard().0 * ONE;
    let a = ([-k, -k, -ONE, ONE], [L, -L, L]);
    let b = ([k, -k, ONE, ONE], [-L, L, L - 1]);
    let c = ([0, k, 0, ONE], [L, L, -L]);
    for tri in [[a, b, c], [a, c, b]] {
        check_interpolation::<3, Depth16>(scr, tri, 16, "guard band, Depth16");
        check_interpolation::<3, Depth32>(scr, tri, 6, "guard band, Depth32");
    }
}

/// Hard: the two switches in setup, each tested on both sides with extreme lanes: the i32 edge
/// path below a `2^15`-unit bounding box (64 px) and the i64 path from it, and the `2^63`
/// reciprocal below area `2^31` and the `2^94` one from it (`A = 2^31` exactly).
#[test]
fn edge_path_and_reciprocal_path_switches() {
    let scr = Screen::new(256, 256, 8);
    // On a 256 px screen at w = 1, x raw = 2·x8 - 65536: every sub-pixel position is exact.
    let at = |x8: i64, y8: i64, z: i64| [2 * x8 - ONE, ONE - 2 * y8, z, ONE];
    let o = 10 * 256 + 37;
    for (what, dx, dy) in [
        ("bbox 2^15 - 2 units (i32 path)", 16383, 16383),
        ("bbox 2^15 units (i64 path)", 16384, 16384),
        ("area 2^31 - 2^17 (2^63 reciprocal)", 32768, 16383),
        ("area 2^31 (2^94 reciprocal)", 32768, 16384),
    ] {
        let tri = [
            (at(o, o, -ONE), [L, -L, 0]),
            (at(o + dx, o, ONE), [-L, L, L]),
            (at(o, o + dy, 0), [L - 1, L, -L]),
        ];
        for t in [tri, [tri[0], tri[2], tri[1]]] {
            check_interpolation::<3, Depth16>(scr, t, 16, what);
            check_interpolation::<3, Depth32>(scr, t, 6, what);
        }
    }
}

/// Hard: the matrix-vector product at its limits: entries at ±32767 and 2^-16, positions at
/// ±2^14, each product checked against i128 (exact, or `None` exactly when the result leaves
/// Q16.16).
#[test]
fn transform_products_at_the_limits_match_i128() {
    let entries = [
        32767.0f32,
        -32767.0,
        1.0,
        -1.0,
        1.0 / 65536.0,
        0.0,
        12345.678,
        -0.5,
    ];
    let coords = [16384.0f32, -16384.0, 0.0, 1.0 / 65536.0, -8191.99];
    let mut rng = Rng::new(77);
    let (mut some, mut none) = (0, 0);
    for _ in 0..4000 {
        let mut m = Mat4F::IDENTITY;
        for r in 0..4 {
            for c in 0..4 {
                m.0[r][c] = rng.pick(&entries);
            }
        }
        let fixed = m.to_fixed().unwrap();
        let p = Vec3::from_f32(rng.pick(&coords), rng.pick(&coords), rng.pick(&coords)).unwrap();
        let bits = fixed.to_bits();
        let pv = [p.x, p.y, p.z].map(|s| s.to_bits() as i128);
        let row = |r: &[i32; 4]| -> Option<i32> {
            let acc = r[0] as i128 * pv[0]
                + r[1] as i128 * pv[1]
                + r[2] as i128 * pv[2]
                + ((r[3] as i128) << 16);
            i32::try_from((acc + (1 << 15)) >> 16).ok()
        };
        let want: Option<Vec<i32>> = bits.iter().map(row).collect();
        let got = fixed
            .transform_point(p)
            .map(|v| [v.x, v.y, v.z, v.w].map(|s| s.to_bits()).to_vec());
        assert_eq!(got, want, "{m:?} · {p:?}");
        if got.is_some() {
            some += 1
        } else {
            none += 1
        }
    }
    assert_eq!((some, none), (435, 3_565), "fit, rejected");
}

/// Hard: projection at the guard band's corners for every screen size class and every
/// sub-pixel precision, for `w` from 1 raw unit to `2^31 / K`: snapped positions must be the
/// documented rounding of the exact quotient, inside `2^23`, and depth within 2 units of
/// `2^32·(z + w)/2w`.
#[test]
fn projection_at_the_guard_band_limits_matches_exact_rounding() {
    for size in [1u32, 7, 64, 240, 320, 1000, 4095, 4096] {
        for s in 0..=8u8 {
            let scr = Screen::new(size, size, s);
            let (k, _) = scr.guard();
            for w in [1i64, 3, 255, ONE, ONE + 1, 3 * ONE / 2, i32::MAX as i64 / k] {
                for (x, y, z) in [
                    (k * w, -k * w, -w),
                    (-k * w, k * w, w),
                    (k * w - 1, 1, 0),
                    (0, 0, w / 3),
                ] {
                    let v = cv::<0>([x, y, z, w], []);
                    assert_eq!(
                        scr.viewport().outcode(&v.position).0 & Outcode::MUST_CLIP,
                        0
                    );
                    let p = project_checked(scr, &v);
                    let exact = ((z + w) as f64) / (2 * w) as f64 * 2f64.powi(32);
                    assert!(
                        (p.depth as f64 - exact.min(u32::MAX as f64)).abs() <= 2.0,
                        "depth {} vs {exact}",
                        p.depth
                    );
                }
            }
        }
    }
}

/// Hard: clipping at the extremes of Q16.16 (components near ±2^31, `w` from 1 to 2^31 - 1):
/// output vertices on the segment between input vertices (within a unit, allowing the clamp),
/// varyings between the endpoint values.
#[test]
fn clip_intersections_at_the_extremes_stay_between_their_endpoints() {
    let scr = Screen::new(64, 48, 8);
    let m = i32::MAX as i64;
    let mut rng = Rng::new(5);
    let ext = [m, -m, 1, -1, 0, m / 3, ONE, -ONE * 1000];
    for _ in 0..3000 {
        let tri: [(Clip, [i32; 2]); 3] = [0; 3].map(|_| {
            let p = [
                rng.pick(&ext),
                rng.pick(&ext),
                rng.pick(&ext),
                rng.pick(&[m, 1, 2, ONE, -m, 0]),
            ];
            (
                p,
                [
                    rng.pick(&[L, -L, 0]),
                    rng.range(-(L as i64), L as i64) as i32,
                ],
            )
        });
        let planes = Outcode::MUST_CLIP;
        let poly = clip_triangle(&scr.viewport(), tri.map(|(p, a)| cv(p, a)), planes);
        assert!(poly.is_empty() || (3..=10).contains(&poly.len()));
        for v in &poly {
            let b = v.position_bits();
            for (bit, d) in plane_distances_wide(scr, &b) {
                assert!(d >= 0, "{b:?} outside plane {bit}: {tri:?}");
            }
            for lane in 0..2 {
                let vals = tri.map(|t| t.1[lane]);
                let x = v.varyings[lane].to_bits();
                assert!(x >= *vals.iter().min().unwrap() && x <= *vals.iter().max().unwrap());
            }
        }
    }
}

// --- the public boundary ---------------------------------------------------------------------

/// A vertex shader taking `f32` clip positions: conversion errors reject the vertex.
struct F32Vs<'a>(&'a [[f32; 4]]);

impl VertexShader<0> for F32Vs<'_> {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<0>> {
        let p = self.0.get(v.position.x.to_bits() as usize)?;
        let position = fixel::math::ClipPosition::from_f32(*p).ok()?;
        Some(ClipVertex {
            position,
            varyings: [],
        })
    }
}

/// Hard: NaN, ±inf and out-of-range `f32` are typed errors at every conversion; a vertex that
/// fails rejects its triangles (counted, nothing drawn for them), the rest of the draw is
/// unaffected, and the next frame from the same renderer is bit-identical to a fresh one.
#[test]
fn non_finite_input_is_rejected_and_the_next_draw_is_clean() {
    use FloatError::*;
    assert_eq!(
        to_scalar(f32::MIN_POSITIVE / 4.0, 1.0).map(|s| s.to_bits()),
        Ok(0)
    );
    assert_eq!(to_scalar(-0.0, 1.0).map(|s| s.to_bits()), Ok(0));
    assert_eq!(Vec3::from_f32(16384.002, 0.0, 0.0), Err(OutOfRange));
    assert_eq!(Vec3::from_f32(f32::MAX, 0.0, 0.0), Err(OutOfRange));
    assert_eq!(Vec4::from_f32(0.0, 0.0, 0.0, 32767.004), Err(OutOfRange));
    assert_eq!(sin_cos(10_000.001), Err(OutOfRange));
    assert!(sin_cos(10_000.0).is_ok());
    // Finite parameters whose matrix overflows f32 are caught when converted.
    let huge = Mat4F::perspective(1.0, 1.0, 1.0, f32::MAX).unwrap();
    assert!(matches!(
        huge.to_fixed(),
        Err(MatrixError::Float(Infinite | NotANumber | OutOfRange))
    ));
    assert_eq!(
        Mat4F::orthographic(0.0, f32::NAN, 0.0, 1.0, 0.0, 1.0),
        Err(MatrixError::Float(NotANumber))
    );
    let _: Mat4 = Mat4F::orthographic(-1.0, 1.0, -1.0, 1.0, 0.0, 1.0)
        .unwrap()
        .to_fixed()
        .unwrap();

    let scr = Screen::new(32, 24, 8);
    let good = [
        [-0.9, -0.9, 0.0, 1.0],
        [0.9, -0.9, 0.0, 1.0],
        [0.0, 0.9, 0.5, 1.0],
        [0.9, 0.9, 0.0, 1.0],
    ];
    let bad = [
        [f32::NAN, 0.0, 0.0, 1.0],
        [0.0, f32::INFINITY, 0.0, 1.0],
        [0.0, 0.0, f32::NEG_INFINITY, 1.0],
        // Beyond the clip range of 2^31.
        [3e9, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, -1e10],
    ];
    let table: Vec<[f32; 4]> = good.iter().chain(bad.iter()).copied().collect();
    let mut tris: Vec<[u32; 3]> = vec![[0, 1, 2]];
    tris.extend((4..9).map(|b| [0, b, 3]));
    tris.push([1, 3, 2]);
    let (with_bad, st) = frame(scr, &table, &tris);
    assert_eq!(st.triangles_rejected, 5, "{st:?}");
    let (clean, _) = frame(scr, &table, &[[0, 1, 2], [1, 3, 2]]);
    assert_eq!(with_bad, clean, "rejected triangles drew something");
    // The same renderer, next frame: nothing left over from the rejected draw.
    let mut color = vec![Probe::<0>::default(); scr.pixels()];
    let mut depth = vec![0u16; scr.pixels()];
    let mut r = Renderer::<Probe<0>, Depth16>::new(
        scr.viewport(),
        Size::new(32, 24),
        &mut color,
        &mut depth,
    )
    .unwrap();
    let ids: Vec<Vec3> = (0..table.len() as i32)
        .map(|i| Vec3::from_bits(i, 0, 0))
        .collect();
    for (k, t) in [tris.clone(), vec![[0, 1, 2], [1, 3, 2]]]
        .iter()
        .enumerate()
    {
        let mesh = Mesh::new(&ids, Indices::U32(t)).unwrap();
        let mut target = fixel::host::StrictTarget::<Probe<0>>::new(32, 24);
        r.render(&mut target, |tile| {
            tile.draw(&mesh, &F32Vs(&table), &Record, &RenderState::default())
        })
        .unwrap();
        assert_eq!(target.frame.pixels(), &clean[..], "frame {k}");
        assert_eq!(r.stats().triangles_rejected, if k == 0 { 5 } else { 0 });
    }
}

use embedded_graphics_core::geometry::Size;

fn frame(scr: Screen, table: &[[f32; 4]], tris: &[[u32; 3]]) -> (Vec<Probe<0>>, Stats) {
    let mut color = vec![Probe::<0>::default(); scr.pixels()];
    let mut depth = vec![0u16; scr.pixels()];
    let mut r = Renderer::<Probe<0>, Depth16>::new(
        scr.viewport(),
        Size::new(scr.w, scr.h),
        &mut color,
        &mut depth,
    )
    .unwrap();
    let ids: Vec<Vec3> = (0..table.len() as i32)
        .map(|i| Vec3::from_bits(i, 0, 0))
        .collect();
    let mesh = Mesh::new(&ids, Indices::U32(tris)).unwrap();
    let mut target = fixel::host::StrictTarget::<Probe<0>>::new(scr.w, scr.h);
    r.render(&mut target, |t| {
        t.draw(&mesh, &F32Vs(table), &Record, &RenderState::default())
    })
    .unwrap();
    (target.frame.pixels().to_vec(), *r.stats())
}
