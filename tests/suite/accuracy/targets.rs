//! The accuracy targets of `results/accuracy.md` as exact assertions: fixel at its exact
//! settings against the example's `f64` reference (the same modules the accuracy example runs,
//! included by path), on S3 and on S1 frames through the scene path and the core path.

use super::fixel_run::{self, Owned};
use super::reference::{self, SceneTruth, ShadowTruth};
use super::s1;
use fixel::host::metrics::Metrics;
use fixel::scene::ShadowFilterMode;

fn truth_of(o: &Owned) -> SceneTruth {
    reference::render(&o.scene(), ShadowTruth::Map(o.settings.shadow_filter)).unwrap()
}

fn against(truth: &SceneTruth, f: &s1::Frame) -> Metrics {
    f.measure(truth).unwrap()
}

#[test]
fn s3_at_exact_settings_matches_the_reference() {
    let o = Owned::s3();
    assert_eq!(o.settings.shadow_filter, ShadowFilterMode::Pcf2x2);
    let truth = truth_of(&o);
    let m = fixel_run::measure(&o, &truth, true).unwrap();
    // Zero coverage mismatches and zero depth-order errors, every pixel compared.
    assert_eq!((m.missing, m.extra), (0, 0), "{m}");
    assert_eq!(m.depth_order_errors, Some(0), "{m}");
    assert_eq!(m.compared, 38_522);
    // Measured: 10 pixels over 1 LSB (8 on the floor, 2 on the ball), none over 1.5 LSB:
    // 99.974% within 1 LSB against the 99.9% target.
    assert_eq!(m.off_by_more_than_1, 10, "{m}");
    assert!(m.max_error < 1.5, "{m}");
    assert!(m.within_1 >= 0.999);
    // The ideal (unsnapped) geometry differs from the snapped one by exactly one pixel.
    let grid = truth
        .snapped
        .iter()
        .zip(&truth.unsnapped)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(grid, 1);
}

#[test]
fn s3_shadow_reference_sees_the_shadow_and_its_penumbra() {
    // The exact shadow map of the reference: the receiver (floor) pixels, those fully in
    // shadow and those in the 2x2 filter's penumbra, as measured; and exact hard shadows shade
    // the same pixels fully or not at all.
    let o = Owned::s3();
    let map = truth_of(&o);
    assert_eq!(
        (map.receivers, map.shadowed, map.penumbra),
        (32_309, 1_599, 756)
    );
    let hard = reference::render(&o.scene(), ShadowTruth::Ray).unwrap();
    assert_eq!(hard.receivers, 32_309);
    assert_eq!(hard.penumbra, 0);
    // Hard shadows lie inside the map's shadow-or-penumbra and outside its full shadow:
    // the 2x2 filter's penumbra straddles the exact edge (a texel is 6.4/256 world units).
    assert_eq!(hard.shadowed, 1_757);
    assert!(map.shadowed < hard.shadowed && hard.shadowed < map.shadowed + map.penumbra);
}

#[test]
fn s1_scene_path_at_exact_settings_matches_the_reference() {
    for v in [s1::Variant::Flat, s1::Variant::Gouraud, s1::Variant::Lit] {
        for k in [0, 50, 100, 150] {
            let o = s1::scene(v, k);
            let truth = truth_of(&o);
            let m = fixel_run::measure(&o, &truth, false).unwrap();
            assert_eq!((m.missing, m.extra), (0, 0), "{v:?} frame {k}: {m}");
            assert_eq!(m.off_by_more_than_1, 0, "{v:?} frame {k}: {m}");
        }
    }
}

#[test]
fn s1_core_path_and_euc_against_the_reference() {
    // The core path at exact settings (perspective-correct colour for gouraud) against euc
    // 0.5 on the same frames: fixel has no error of any kind; euc's unsnapped vertices put a
    // few centres on the other side of the snapped edges. Counts measured over these frames.
    let mut euc = s1::Euc::new();
    let mut euc_mismatches = 0;
    for k in [0, 20, 30, 40] {
        let flat = truth_of(&s1::scene(s1::Variant::Flat, k));
        let gouraud = truth_of(&s1::scene(s1::Variant::Gouraud, k));
        for (truth, core) in [(&flat, s1::Core::Flat), (&gouraud, s1::Core::GouraudExact)] {
            let m = against(truth, &s1::FixelCore::new().frame(k, core));
            assert_eq!((m.missing, m.extra), (0, 0), "{core:?} frame {k}: {m}");
            assert_eq!(m.double_hits_measured, Some(0));
            assert_eq!(m.off_by_more_than_1, 0, "{core:?} frame {k}: {m}");
        }
        // Screen-linear colour is within 1.2 LSB of the perspective-correct truth.
        let m = against(&gouraud, &s1::FixelCore::new().frame(k, s1::Core::Gouraud));
        assert!(m.max_error < 1.2, "{m}");
        let m = against(&flat, &euc.frame(k, true));
        assert_eq!(m.double_hits_measured, Some(0));
        euc_mismatches += m.mismatches();
    }
    assert_eq!(euc_mismatches, 4);
}
