//! Renders S3 variants in a loop for profilers: deterministic instruction counts with
//! `valgrind --tool=callgrind target/release/examples/profile_s3 <variant> <frames>`.
//!
//! Variants: `all`, `dynamic`, `no-shadow`, `no-reflection`, `no-transparency`, `no-texture`,
//! `no-phong`, `none`; each with the suffix `-affine` for `PerspectiveChoice::Affine`.

use fixel::scene::Effects;

fn main() {
    let mut args = std::env::args().skip(1);
    let variant = args.next().unwrap_or_else(|| "all".into());
    let frames: u32 = args.next().and_then(|f| f.parse().ok()).unwrap_or(1);
    let all = Effects::ALL;
    // `<variant>-affine`: the same with `PerspectiveChoice::Affine` (screen-linear lanes).
    let (name, affine) = match variant.strip_suffix("-affine") {
        Some(v) => (v, true),
        None => (variant.as_str(), false),
    };
    let (fx, dynamic) = match name {
        "all" => (all, false),
        "dynamic" => (all, true),
        "no-shadow" => (all.with_shadows(false), false),
        "no-reflection" => (all.with_reflections(false), false),
        "no-transparency" => (all.with_transparency(false), false),
        "no-texture" => (all.with_textures(false), false),
        "no-phong" => (all.with_phong(false), false),
        "none" => (Effects::NONE, false),
        other => {
            eprintln!("unknown variant {other}");
            std::process::exit(2);
        }
    };
    let mut s3 = fixel::scenes::s3::scene_with(fx, dynamic).expect("s3");
    if affine {
        s3.settings.perspective = fixel::scene::PerspectiveChoice::Affine;
    }
    let mut fragments = 0u64;
    for _ in 0..frames {
        let out = fixel::host::render_scene(&s3.scene()).expect("render");
        fragments += out.stats.frame.fragments_passed as u64;
    }
    println!("{variant}: {frames} frames, {fragments} fragments");
}
