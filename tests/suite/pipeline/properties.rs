//! Property tests (proptest, default configuration: 256 cases per property) over random
//! triangles and meshes whose clip coordinates span the whole admitted range: `w` from one raw
//! unit to `2^31 - 1` (and some `w <= 0`), `x`, `y` up to and past the guard band `K·w`, `z`
//! around `[-w, w]`, any screen size class and sub-pixel precision, varyings at the ±2^14 limit.
//! The test profile has overflow checks on, so "no panic" includes "no integer overflow".
//!
//! The reference for coverage is `raster_ref` (i128 edge functions at every pixel centre) on
//! the pieces the pipeline must produce (`hard::pipeline_pieces`: the library's clipper and
//! projection, each checked against exact arithmetic on the way).

use crate::common::hard;

use crate::common::*;
use fixel::pipeline::Depth32;
use fixel::pipeline::{CullMode, Depth16, RenderState};
use hard::*;
use proptest::prelude::*;

/// Parameters of one random clip vertex, turned into coordinates by [`vertex`].
#[derive(Debug, Clone, Copy)]
struct V {
    w_bits: u32,
    w_frac: u32,
    rx: f64,
    ry: f64,
    rz: f64,
    mode: u8,
    raw: [i32; 4],
    a: [i32; 3],
}

fn v_strategy() -> impl Strategy<Value = V> {
    (
        (
            0u32..31,
            any::<u32>(),
            -1.1f64..1.1,
            -1.1f64..1.1,
            -1.3f64..1.3,
        ),
        (
            0u8..8,
            any::<[i32; 4]>(),
            [
                -(1i32 << 30)..=(1 << 30),
                -(1i32 << 30)..=(1 << 30),
                -(1i32 << 30)..=(1 << 30),
            ],
        ),
    )
        .prop_map(|((w_bits, w_frac, rx, ry, rz), (mode, raw, a))| V {
            w_bits,
            w_frac,
            rx,
            ry,
            rz,
            mode,
            raw,
            a,
        })
}

/// `w` below `2^min_w_bits` is raised to it; every property now uses the whole range from one
/// raw unit (a clipper fold at tiny `w` was a bug, pinned by
/// `regression_clipped_polygon_folds_when_an_intersection_has_a_tiny_w`).
///
/// A clip vertex for `scr`: modes 0-3 inside the guard band (x, y = r·K·w, z = r·w with
/// |r| <= 1.1 and 1.3, so some are just outside), 4 near the screen, 5 at or behind the eye,
/// 6 the raw bits of any Q16.16 position, 7 on the guard planes exactly.
fn vertex(scr: Screen, v: &V, min_w_bits: u32) -> (Clip, [i32; 3]) {
    let (kx, ky) = scr.guard();
    let base = 1i64 << v.w_bits.max(min_w_bits);
    let w = (base + (v.w_frac as i64 % base)).min(i32::MAX as i64);
    let fit = |c: f64| (c.round() as i64).clamp(i32::MIN as i64, i32::MAX as i64);
    let p = match v.mode {
        0..=3 => [
            fit(v.rx * (kx * w) as f64),
            fit(v.ry * (ky * w) as f64),
            fit(v.rz * w as f64),
            w,
        ],
        4 => [
            fit(v.rx * w as f64),
            fit(v.ry * w as f64),
            fit(v.rz * w as f64),
            w,
        ],
        5 => [
            fit(v.rx * w as f64),
            fit(v.ry * w as f64),
            fit(v.rz * w as f64),
            -(w / 2),
        ],
        6 => v.raw.map(|c| c as i64),
        _ => [
            if v.rx < 0.0 { -kx * w } else { kx * w }.clamp(-(i32::MAX as i64), i32::MAX as i64),
            fit(v.ry * w as f64),
            0,
            w,
        ],
    };
    (p, v.a)
}

fn screen_strategy() -> impl Strategy<Value = Screen> {
    prop_oneof![
        (1u32..=40, 1u32..=40, 0u8..=8).prop_map(|(w, h, s)| Screen::new(w, h, s)),
        Just(Screen::new(64, 48, 8)),
        (0u8..=8).prop_map(|s| Screen::new(33, 3, s)),
    ]
}

fn cull_strategy() -> impl Strategy<Value = CullMode> {
    prop_oneof![
        Just(CullMode::None),
        Just(CullMode::Back),
        Just(CullMode::Front)
    ]
}

proptest! {
    /// Any triangle: no panic, no overflow, and per-pixel hits equal to the reference; the same
    /// pixels in a random tile shape.
    #[test]
    fn coverage_equals_the_reference(scr in screen_strategy(), vs in [v_strategy(), v_strategy(), v_strategy()],
                                     cull in cull_strategy(), tile in (1u32..=64, 1u32..=64)) {
        let tri = vs.map(|v| vertex(scr, &v, 0));
        let verts: Vec<(Clip, [i32; 0])> = tri.iter().map(|t| (t.0, [])).collect();
        let want = pieces_cover(scr, &pipeline_pieces(scr, tri.map(|t| (t.0, []))), CullMode::None);
        // A clipped polygon never folds or overlaps, even when snapping made it
        // self-intersecting (regression_clipped_polygon_folds_when_an_intersection_has_a_tiny_w).
        prop_assert!(want.iter().all(|&h| h <= 1));
        let want = pieces_cover(scr, &pipeline_pieces(scr, tri.map(|t| (t.0, []))), cull);
        let f = render_probe::<0, Depth16>(scr, (scr.w, scr.h), &verts, &[[0, 1, 2]], &always(cull));
        prop_assert_eq!(f.hits(), want);
        prop_assert_eq!(f.stats.fragments_passed as usize, f.px.iter().filter(|p| p.hit).count());
        let tile = (tile.0.min(scr.w), tile.1.min(scr.h));
        let g = render_probe::<0, Depth16>(scr, tile, &verts, &[[0, 1, 2]], &always(cull));
        prop_assert_eq!(g.px, f.px);
    }

    /// Varyings and depth at every covered pixel within the documented error of the exact
    /// planes (so within min..max of the vertex values widened by that error), both depth
    /// formats; depth monotone along rows and columns wherever the exact plane is.
    #[test]
    fn interpolation_within_the_stated_error(scr in screen_strategy(), vs in [v_strategy(), v_strategy(), v_strategy()]) {
        let tri = vs.map(|mut v| { v.mode %= 5; vertex(scr, &v, 0) });
        let pieces = pipeline_pieces(scr, tri);
        prop_assert!(pieces_cover(scr, &pieces, CullMode::None).iter().all(|&h| h <= 1));
        let state = RenderState::DEFAULT.with_cull(CullMode::None);
        let f16 = render_probe::<3, Depth16>(scr, (scr.w, scr.h), &tri, &[[0, 1, 2]], &state);
        let f32_ = render_probe::<3, Depth32>(scr, (scr.w, scr.h), &tri, &[[0, 1, 2]], &state);
        prop_assert_eq!(f16.hits(), pieces_cover(scr, &pieces, CullMode::None));
        for p in &pieces {
            let mask = pieces_cover(scr, std::slice::from_ref(p), CullMode::None);
            check_varyings(scr, p, &f16.px, &mask, "Depth16 render");
            check_depth::<3, Depth16>(scr, p, &f16, &mask, 16, "Depth16");
            check_depth::<3, Depth32>(scr, p, &f32_, &mask, 6, "Depth32");
            if pieces.len() == 1 {
                monotone(scr, p, &f16.depth.iter().map(|&d| d as u64).collect::<Vec<_>>(), &mask)?;
                monotone(scr, p, &f32_.depth.iter().map(|&d| d as u64).collect::<Vec<_>>(), &mask)?;
            }
        }
    }

    /// A mesh of random triangles with depth test and writes on, rendered with four tile shapes:
    /// bit-identical frames (the winner of every depth test included).
    #[test]
    fn output_is_identical_for_every_tile_size(scr in screen_strategy(),
                                               vs in proptest::collection::vec(v_strategy(), 3..12),
                                               tiles in proptest::collection::vec((1u32..=64, 1u32..=64), 3),
                                               cull in cull_strategy()) {
        let verts: Vec<(Clip, [i32; 3])> = vs.iter().map(|v| vertex(scr, v, 0)).collect();
        let n = verts.len() as u32;
        let tris: Vec<[u32; 3]> = (0..n).map(|i| [i, (i + 1) % n, (i * 7 + 2) % n]).collect();
        let state = RenderState::DEFAULT.with_cull(cull);
        let full = render_probe::<3, Depth16>(scr, (scr.w, scr.h), &verts, &tris, &state);
        let full32 = render_probe::<3, Depth32>(scr, (scr.w, scr.h), &verts, &tris, &state);
        for t in tiles {
            let t = (t.0.min(scr.w), t.1.min(scr.h));
            prop_assert_eq!(&render_probe::<3, Depth16>(scr, t, &verts, &tris, &state).px, &full.px);
            prop_assert_eq!(&render_probe::<3, Depth32>(scr, t, &verts, &tris, &state).px, &full32.px);
        }
    }

    /// A random convex fan around a random centre whose ring runs along (or far beyond) the
    /// screen edges: every pixel hit exactly once, triangle by triangle.
    #[test]
    fn random_fans_partition_the_screen(c in (0i64..=64 * 256, 0i64..=64 * 256), ext in prop_oneof![Just(0i64), 1i64..1024, 1i64 << 22..1i64 << 25],
                                        cuts in proptest::collection::vec(1i64..1 << 20, 4..16), w_shift in 0u32..2) {
        let scr = Screen::new(64, 64, 8);
        let w = ONE << w_shift;
        let (lo, hi) = (-ext, 64 * 256 + ext);
        let corners = [(lo, lo), (hi, lo), (hi, hi), (lo, hi)];
        let mut ring = Vec::new();
        for s in 0..4 {
            let (a, b) = (corners[s], corners[(s + 1) % 4]);
            ring.push(a);
            let mut ts: Vec<i64> = cuts.iter().skip(s).step_by(4).copied().collect();
            ts.sort();
            ts.dedup();
            ring.extend(ts.iter().map(|t| (a.0 + (b.0 - a.0) * t / (1 << 20), a.1 + (b.1 - a.1) * t / (1 << 20))));
        }
        let mut verts = vec![(scr.clip_at(c.0, c.1, w), [])];
        verts.extend(ring.iter().map(|&(x, y)| (scr.clip_at(x, y, w), [])));
        let m = ring.len() as u32;
        let mut hits = vec![0u32; scr.pixels()];
        for k in 0..m {
            let t = [0, 1 + k, 1 + (k + 1) % m];
            let f = render_probe::<0, Depth16>(scr, (64, 64), &verts, &[t], &always(CullMode::None));
            let want = pieces_cover(scr, &pipeline_pieces(scr, t.map(|i| verts[i as usize])), CullMode::None);
            prop_assert_eq!(&f.hits(), &want);
            hits.iter_mut().zip(f.hits()).for_each(|(h, b)| *h += b);
        }
        prop_assert!(hits.iter().all(|&h| h == 1), "{} pixels not hit once", hits.iter().filter(|&&h| h != 1).count());
    }
}

/// Stored depth along every row and column of the piece's pixels never moves against the
/// exact plane's direction (where the exact change between neighbours exceeds the error).
fn monotone<const N: usize>(
    scr: Screen,
    p: &[fixel::pipeline::viewport::ScreenVertex<N>; 3],
    depth: &[u64],
    mask: &[u32],
) -> Result<(), TestCaseError> {
    let v = p.map(|q| [q.x as i128, q.y as i128]);
    let a =
        p.map(|q| <Depth16 as fixel::pipeline::DepthFormat>::lane_from_q32(q.depth as u64) as i128);
    for j in 0..scr.h as i64 {
        for i in 0..scr.w as i64 {
            let k = (j * scr.w as i64 + i) as usize;
            for (di, dj) in [(1, 0), (0, 1)] {
                let (i2, j2) = (i + di, j + dj);
                if i2 >= scr.w as i64 || j2 >= scr.h as i64 {
                    continue;
                }
                let k2 = (j2 * scr.w as i64 + i2) as usize;
                if mask[k] == 0 || mask[k2] == 0 {
                    continue;
                }
                let d =
                    exact_lane(scr, v, a, i2, j2).unwrap() - exact_lane(scr, v, a, i, j).unwrap();
                if d.abs() < 1.0 {
                    continue;
                }
                let got = depth[k2] as i128 - depth[k] as i128;
                prop_assert!(
                    got == 0 || (got > 0) == (d > 0.0),
                    "depth moves against its plane at ({i}, {j}) -> ({i2}, {j2})"
                );
            }
        }
    }
    Ok(())
}
