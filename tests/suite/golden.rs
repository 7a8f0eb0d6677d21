//! Golden images: S1 frame 0 (320x240, Rgb888, Depth16, full frame) flat and Gouraud, pinned by
//! an FNV-1a 64 hash of the packed RGB bytes *and* by PNGs committed in `tests/golden/`;
//! S2 frame 0 (240x240 Rgb565, 240x16 bands) flat and Gouraud, pinned by hashes of the
//! little-endian Rgb565 bytes in flush order (the convention of the firmware test,
//! `tests-repo/tests/firmware.rs`); S3 (320x240 Rgb888 through `render_scene`) for every effect
//! set, pinned by the hash of its RGB bytes.
//!
//! A change that moves one pixel fails these tests. If the change is intended, regenerate with
//! `FIXEL_BLESS=1 cargo test --test suite golden`, look at the new PNGs, and update
//! the hash constants (the failure message prints the new values).

use crate::common::*;
use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565, Rgb888, RgbColor};
use fixel::host::{fnv1a64, read_png, render_scene, FrameBuffer};
use fixel::scene::Effects;
use fixel::scenes::s3;
use fixel::scenes::{render_s2_frame, SphereShading};
use std::path::PathBuf;

const S1_FLAT_HASH: u64 = 0xcdb1_002e_9116_6909;
const S1_GOURAUD_HASH: u64 = 0xbb5f_937a_91af_1af4;
const S2_FLAT_HASH: u64 = 0xcb13_93f3_004a_56c5;
const S2_GOURAUD_HASH: u64 = 0x09cc_d287_5ded_a181;
/// Non-black pixels of S1 frame 0 (`docs/scenes.md`: "covers about 35,150 pixels").
const S1_COVERED: usize = 35_156;

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

fn bless() -> bool {
    std::env::var_os("FIXEL_BLESS").is_some_and(|v| v == "1")
}

/// Compares `fb` pixel by pixel with the committed PNG (or writes it when blessing).
fn check_png(fb: &FrameBuffer<Rgb888>, name: &str) {
    let path = golden_path(name);
    if bless() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        fb.write_png(&path).unwrap();
        return;
    }
    let (w, h, rgb) = read_png(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; generate it with FIXEL_BLESS=1 cargo test --test suite golden",
            path.display()
        )
    });
    assert_eq!((w, h), (fb.width(), fb.height()), "{name}: size");
    let got = fb.to_rgb8();
    let diff: Vec<(u32, u32)> = (0..(w * h) as usize)
        .filter(|&i| got[3 * i..3 * i + 3] != rgb[3 * i..3 * i + 3])
        .map(|i| (i as u32 % w, i as u32 / w))
        .collect();
    assert!(
        diff.is_empty(),
        "{name}: {} pixels differ from the golden image, first at {:?}",
        diff.len(),
        &diff[..diff.len().min(8)]
    );
}

fn check_hash(what: &str, got: u64, want: u64) {
    assert!(
        bless() || got == want,
        "{what}: hash {got:#018x}, golden {want:#018x}"
    );
}

fn s1_golden(shading: Shading, name: &str, hash: u64) {
    let (fb, stats) = s1_full(shading);
    check_png(&fb, name);
    check_hash(name, fnv1a64(&fb.to_rgb8()), hash);
    let covered = fb.pixels().iter().filter(|c| **c != Rgb888::BLACK).count();
    assert_eq!(covered, S1_COVERED, "{name}");
    assert_eq!(stats.fragments_passed as usize, S1_COVERED, "{name}");
}

#[test]
fn s1_flat_frame0_matches_the_golden_image() {
    s1_golden(Shading::Flat, "s1-flat-0000.png", S1_FLAT_HASH);
}

#[test]
fn s1_gouraud_frame0_matches_the_golden_image() {
    s1_golden(Shading::Gouraud, "s1-gouraud-0000.png", S1_GOURAUD_HASH);
}

#[test]
fn s1_flat_golden_frame_is_the_flat_colour_on_black() {
    let (fb, _) = s1_full(Shading::Flat);
    let flat = fixel::scenes::S1_FLAT_COLOR;
    assert!(fb
        .pixels()
        .iter()
        .all(|c| *c == flat || *c == Rgb888::BLACK));
    // The sphere is centred: the centre pixel is covered, the corners are not.
    assert_eq!(fb.get(160, 120), Some(flat));
    assert_eq!(fb.get(0, 0), Some(Rgb888::BLACK));
    assert_eq!(fb.get(319, 239), Some(Rgb888::BLACK));
}

fn s2_hash(shading: SphereShading) -> (u64, fixel::pipeline::Stats) {
    let mut color = vec![Rgb565::BLACK; 240 * 16];
    let mut depth = vec![0u16; 240 * 16];
    let mut fb = FrameBuffer::<Rgb565>::new(240, 240);
    let mut stats = fixel::pipeline::Stats::default();
    render_s2_frame(0, shading, &mut color, &mut depth, &mut fb, &mut stats).unwrap();
    // Full-width bands flushed top to bottom: flush order is row-major pixel order.
    let bytes: Vec<u8> = fb
        .pixels()
        .iter()
        .flat_map(|c| c.into_storage().to_le_bytes())
        .collect();
    (fnv1a64(&bytes), stats)
}

#[test]
fn s2_frame0_hashes() {
    let (flat, fs) = s2_hash(SphereShading::Flat);
    let (gouraud, gs) = s2_hash(SphereShading::Gouraud);
    check_hash("S2 flat", flat, S2_FLAT_HASH);
    check_hash("S2 gouraud", gouraud, S2_GOURAUD_HASH);
    assert_eq!(fs.fragments_passed, gs.fragments_passed);
    assert_eq!(fs.tiles_flushed, 15);
    assert_eq!(fs.buffer_bytes, 15_360);
}

/// S3 (320x240 Rgb888 through `render_scene`, one tile) per effect set: the name the benchmarks
/// and `examples/profile_s3.rs` use, the effects, the dynamic reflection, and the FNV-1a 64
/// hash of the frame's packed RGB bytes.
const S3_GOLDEN: [(&str, Effects, bool, u64); 8] = [
    ("all", Effects::ALL, false, 0x4b78_860d_02cc_fb1e),
    (
        "all-dynamic-reflection",
        Effects::ALL,
        true,
        0xfffe_cf6a_4561_1c07,
    ),
    (
        "no-shadow",
        Effects::ALL.with_shadows(false),
        false,
        0x4599_9dc9_5f11_1d49,
    ),
    (
        "no-reflection",
        Effects::ALL.with_reflections(false),
        false,
        0xa8a0_fdef_58f5_39fb,
    ),
    (
        "no-transparency",
        Effects::ALL.with_transparency(false),
        false,
        0x9239_c7a7_72a2_c513,
    ),
    (
        "no-texture",
        Effects::ALL.with_textures(false),
        false,
        0xdf15_f0e5_4ec9_326a,
    ),
    (
        "no-phong",
        Effects::ALL.with_phong(false),
        false,
        0xcb48_31be_11de_70c2,
    ),
    ("none", Effects::NONE, false, 0x8507_d616_95c5_db9d),
];

#[test]
fn s3_frame_hash_per_effect_set() {
    let mut got = Vec::new();
    for (name, effects, dynamic, _) in S3_GOLDEN {
        let s = s3::scene_with(effects, dynamic).unwrap();
        let out = render_scene(&s.scene()).unwrap();
        got.push((name, fnv1a64(&out.frame.to_rgb8())));
    }
    let want: Vec<(&str, u64)> = S3_GOLDEN.iter().map(|g| (g.0, g.3)).collect();
    // Every effect set gives its own frame.
    let mut distinct: Vec<u64> = got.iter().map(|g| g.1).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), S3_GOLDEN.len(), "{got:x?}");
    assert!(bless() || got == want, "S3 hashes {got:x?}");
}
