//! Viewport transform and snapping: `X = round_half_up((x/w + 1)/2 · W · 2^s)`, exactly, for
//! every `w` (stored in half sub-pixel units, so the result is `2X`).

use crate::common::*;
use fixel::pipeline::ClipVertex;
use fixel::pipeline::{SubPixelBits, Viewport};

fn project(vp: &Viewport, p: Clip) -> (i64, i64) {
    let v = ClipVertex::<0> {
        position: clip_position(p),
        varyings: [],
    };
    let s = vp.project(&v);
    (s.x as i64, s.y as i64)
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Vertices whose exact screen position is a rounding tie, `(k - 1/2)` sub-pixel units, with
/// `w` not a power of two: they must snap to `k` (half up) in both x and y.
#[test]
fn snap_ties_round_half_up_for_every_w() {
    let mut bad = Vec::new();
    let mut n = 0;
    for (w_px, h_px, s) in [(1u32, 1u32, 0u8), (320, 240, 8), (240, 240, 8), (64, 48, 4)] {
        let scr = Screen::new(w_px, h_px, s);
        let vp = scr.viewport();
        let (kx, ky) = scr.guard();
        let f = 1i64 << s;
        let l = w_px as i64 * h_px as i64 / gcd(w_px as i64, h_px as i64) * f;
        for j in [3i64, 5, 7, 11, 13, 97, 1001, 4095] {
            let w = j * l;
            if w >= 1 << 30 {
                continue;
            }
            for k in [1i64, 2, 3, 17, 100, 1000, 12345, 65_535, 1_000_001] {
                // (x + w)·W·2^s = w·(2k - 1)  <=>  x = w·(2k - 1)/(W·2^s) - w
                let x = w / (w_px as i64 * f) * (2 * k - 1) - w;
                let y = w - w / (h_px as i64 * f) * (2 * k - 1);
                if x.abs() > kx * w || y.abs() > ky * w || x.abs() >= 1 << 31 {
                    continue;
                }
                n += 1;
                let p = [x, y, 0, w];
                let (sx, sy) = snap(scr, &p).0.map(|v| v as i64).into();
                assert_eq!((sx, sy), (2 * k, 2 * k), "reference");
                let got = project(&vp, p);
                if got != (sx, sy) {
                    bad.push((w_px, h_px, s, w, k, got));
                }
            }
        }
    }
    assert_eq!(n, 253, "cases");
    assert!(
        bad.is_empty(),
        "{} of {n} ties did not round half up, (W, H, s, w, k, projected (x, y) in half units; \
         expected (2k, 2k)): {:?}",
        bad.len(),
        &bad[..bad.len().min(6)]
    );
}

#[test]
fn random_vertices_snap_like_the_reference() {
    let mut rng = Rng::new(99);
    for (w_px, h_px, s) in [(320u32, 240u32, 8u8), (64, 48, 0), (4096, 7, 5)] {
        let scr = Screen::new(w_px, h_px, s);
        let vp = scr.viewport();
        let (kx, ky) = scr.guard();
        for _ in 0..20_000 {
            let w = rng.range(1, (1 << 31) / kx.max(ky) - 1);
            let p = [rng.range(-kx * w, kx * w), rng.range(-ky * w, ky * w), 0, w];
            let (sx, sy) = snap(scr, &p).0.map(|v| v as i64).into();
            assert_eq!(project(&vp, p), (sx, sy), "{w_px}x{h_px} s={s} {p:?}");
        }
    }
}

#[test]
fn screen_corners_and_centre() {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    for w in [ONE, 3 * ONE, 7 * ONE / 5] {
        assert_eq!(project(&vp, [-w, w, 0, w]), (0, 0));
        assert_eq!(project(&vp, [w, -w, 0, w]), (320 * 512, 240 * 512));
        assert_eq!(project(&vp, [0, 0, 0, w]), (160 * 512, 120 * 512));
    }
}

/// Distance in sub-pixel units of a snapped coordinate (half units, as the library stores it)
/// from the exact value `n / d` (sub-pixel units, `d > 0`), exactly: `|2·got·d - 2n| / 2d`.
fn distance(got_half: i64, n: i128, d: i128) -> f64 {
    let got = got_half as i128; // 2 × sub-pixel units
    (got * d - 2 * n).abs() as f64 / (2 * d) as f64
}

/// The exact screen position of a Q32.32 clip position in sub-pixel units, as fractions
/// `(nx / d, ny / d)` (rational arithmetic in `i128`: numerators below `2^85`).
fn exact_q32(scr: Screen, p: [i64; 4]) -> (i128, i128, i128) {
    let [x, y, _, w] = p.map(|c| c as i128);
    let f = 1i128 << scr.s;
    (
        (x + w) * scr.w as i128 * f,
        (w - y) * scr.h as i128 * f,
        2 * w,
    )
}

/// Snapping from the exact product: a vertex shaded by `TransformVs` snaps to within
/// `1/2 + 2^-8` sub-pixel units of the exact projection of `M·p` (the Q16.16 matrix times the
/// Q16.16 position, before any rounding), at every `w` from the near plane (`0.1`) to the
/// far plane (`1000`) and across the guard band, checked in exact rational arithmetic; where
/// the exact value is not within `2^-8` of a tie the snapped vertex is its correct rounding.
#[test]
fn vertices_snap_from_the_exact_product_at_every_w() {
    use fixel::math::{Mat4F, Vec3};
    let mut rng = Rng::new(0x5a17);
    let (mut n, mut worst, mut correctly_rounded) = (0u32, 0f64, 0u32);
    for (w_px, h_px, s) in [
        (256u32, 256u32, 8u8),
        (320, 240, 8),
        (240, 240, 4),
        (7, 4096, 0),
    ] {
        let scr = Screen::new(w_px, h_px, s);
        let vp = scr.viewport();
        let (kx, ky) = scr.guard();
        for _ in 0..4000 {
            // w from 0.1 to 1000 (log-uniform), the point anywhere in the guard band.
            let w = 0.1 * 10f64.powf(rng.range(0, 4000) as f64 / 1000.0);
            // x/w anywhere in the guard band, as far as model positions (2^14) reach.
            let reach = |k: i64| (k as f64).min(10_000.0 / w);
            let u = |rng: &mut Rng, k: f64| (rng.range(-1000, 1000) as f64 / 1000.0) * k;
            let (ux, uy) = (u(&mut rng, reach(kx)), u(&mut rng, reach(ky)));
            // A perspective-like matrix with awkward entries: w = -0.37·z, x and y mixed,
            // z between the near and far planes.
            let m = Mat4F([
                [0.731, 0.013, -0.0571, 0.0],
                [-0.0213, 0.917, 0.0339, 0.0],
                [0.0, 0.0, -0.3, 0.01],
                [0.0, 0.0, -0.37, 0.0],
            ])
            .to_fixed()
            .unwrap();
            // Model position for the wanted w and screen point (then rounded to Q16.16).
            let z = -w / 0.37;
            let (x, y) = (ux * w / 0.731, uy * w / 0.917);
            let Ok(p) = Vec3::from_f32(x as f32, y as f32, z as f32) else {
                continue;
            };
            let clip = m.transform_clip(p).unwrap();
            let bits = clip.to_bits();
            // The exact product, recomputed in i128 from the raw operands.
            let raw = m.to_bits();
            let pv = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), 1 << 16].map(i128::from);
            let exact: Vec<i128> = raw
                .iter()
                .map(|r| (0..4).map(|c| i128::from(r[c]) * pv[c]).sum())
                .collect();
            assert_eq!(
                bits.map(i128::from).to_vec(),
                exact,
                "transform_clip is the exact product"
            );
            if vp.outcode(&clip).0 & fixel::pipeline::viewport::Outcode::MUST_CLIP != 0 {
                continue;
            }
            let sv = vp.project(&fixel::pipeline::ClipVertex::<0> {
                position: clip,
                varyings: [],
            });
            let (nx, ny, d) = exact_q32(scr, bits);
            for (got, num) in [(sv.x, nx), (sv.y, ny)] {
                let dist = distance(got as i64, num, d);
                worst = worst.max(dist);
                assert!(
                    dist <= 0.5 + 1.0 / 256.0,
                    "{w_px}x{h_px} s={s} {bits:?}: {dist} sub-pixel units from the exact projection"
                );
                // Away from a tie, the correct rounding (half up).
                let tie = ((2 * num).rem_euclid(2 * d) - d).abs();
                if tie * 256 > 2 * d {
                    let up = (2 * num + d).div_euclid(2 * d);
                    assert_eq!(got as i128, 2 * up, "{bits:?}: not the correct rounding");
                    correctly_rounded += 1;
                }
            }
            n += 1;
        }
    }
    eprintln!("{n} vertices, worst distance {worst:.6} sub-pixel units, {correctly_rounded} coordinates correctly rounded");
    assert!(n > 12_000, "{n} vertices in the view volume");
}

/// Clip-space input keeps the given values: an `f32` clip position with `|c| >= 2^-9` is held
/// exactly, and its vertex snaps to within `1/2 + 2^-8` sub-pixel units of the exact
/// projection of the given `f32` values, from `w = 0.1` to `w = 1000` and across the guard
/// band.
#[test]
fn f32_clip_positions_snap_from_the_given_values() {
    let mut rng = Rng::new(0xf32);
    let scr = Screen::new(256, 256, 8);
    let vp = scr.viewport();
    let (k, _) = scr.guard();
    let mut n = 0;
    for _ in 0..20_000 {
        let w = (0.1 * 10f64.powf(rng.range(0, 4000) as f64 / 1000.0)) as f32;
        let c =
            |rng: &mut Rng| (rng.range(-1_000_000, 1_000_000) as f64 / 1e6 * k as f64) as f32 * w;
        let (x, y) = (c(&mut rng), c(&mut rng));
        if x.abs() < 1.0 / 512.0 || y.abs() < 1.0 / 512.0 {
            continue;
        }
        let v = fixel::pipeline::ClipVertex::<0>::from_f32([x, y, 0.5 * w, w], []).unwrap();
        let bits = v.position_bits();
        for (b, f) in bits.iter().zip([x, y, 0.5 * w, w]) {
            assert_eq!(
                *b as f64,
                f as f64 * 4294967296.0,
                "{f} is not held exactly"
            );
        }
        if vp.outcode(&v.position).0 & fixel::pipeline::viewport::Outcode::MUST_CLIP != 0 {
            continue;
        }
        let sv = vp.project(&v);
        let (nx, ny, d) = exact_q32(scr, bits);
        for (got, num) in [(sv.x, nx), (sv.y, ny)] {
            let dist = distance(got as i64, num, d);
            assert!(dist <= 0.5 + 1.0 / 256.0, "{bits:?}: {dist} units off");
        }
        n += 1;
    }
    assert!(n > 15_000, "{n}");
}
