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
