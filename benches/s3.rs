//! Benchmark scene S3 (`docs/scenes.md`) at 320x240 Rgb888, one full-screen tile:
//!
//! - `s3_parts`: the torus alone, Phong vs Gouraud vs flat; the floor alone in the three
//!   perspective modes with nearest and bilinear filtering;
//! - `s3_effects`: the whole scene with every effect, and with each effect off.
//!
//! Buffers are allocated once, as the plan asks; each iteration renders one frame (clear
//! included) into a frame buffer. `cargo bench --bench s3`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
use fixel::host::FrameBuffer;
use fixel::order::SortEntry;
use fixel::scene::{
    render, Effects, FilterMode, Object, PerspectiveChoice, Plan, Scene, SceneBuffers, Shading,
};
use fixel::scenes::s3;
use std::hint::black_box;

/// Owned buffers for one scene's plan.
struct Buffers {
    color: Vec<Rgb888>,
    depth16: Vec<u16>,
    depth32: Vec<u32>,
    shadow: Vec<u16>,
    environment: Vec<u16>,
    band: Vec<Rgb565>,
    band_depth: Vec<u16>,
    sort: Vec<SortEntry>,
}

impl Buffers {
    fn new(plan: &Plan<'_>) -> Buffers {
        let n = plan.tile_pixels();
        Buffers {
            color: vec![Rgb888::default(); n],
            depth16: vec![0; n],
            depth32: vec![0; n],
            shadow: vec![0; plan.shadow_texels()],
            environment: vec![0; plan.environment_texels()],
            band: vec![Rgb565::default(); plan.environment_band_texels()],
            band_depth: vec![0; plan.environment_band_texels()],
            sort: vec![SortEntry::EMPTY; plan.sort_entries()],
        }
    }

    fn frame(&mut self, plan: &Plan<'_>, fb: &mut FrameBuffer<Rgb888>) {
        let mut b = SceneBuffers::new(&mut self.color)
            .with_depth16(&mut self.depth16)
            .with_depth32(&mut self.depth32)
            .with_shadow(&mut self.shadow)
            .with_environment(&mut self.environment, &mut self.band, &mut self.band_depth)
            .with_sort(&mut self.sort);
        render(plan, &mut b, fb).expect("render");
    }
}

fn run(c: &mut Criterion, group: &str, cases: Vec<(String, Scene<'_>)>) {
    let mut g = c.benchmark_group(group);
    g.sample_size(30);
    for (name, scene) in cases {
        let plan = Plan::new(&scene, core::mem::size_of::<Rgb888>()).expect("plan");
        eprintln!("{group}/{name}: buffers {} bytes", plan.memory().total());
        let mut bufs = Buffers::new(&plan);
        let mut fb = FrameBuffer::new(scene.settings.width, scene.settings.height);
        g.bench_with_input(BenchmarkId::from_parameter(&name), &plan, |b, plan| {
            b.iter(|| {
                bufs.frame(black_box(plan), &mut fb);
            })
        });
    }
    g.finish();
}

fn parts(c: &mut Criterion) {
    let full = s3::scene(Effects::ALL).expect("s3");
    let base = full.scene();
    let mut torus: Vec<(Shading, [Object<'static>; 1])> = Vec::new();
    for shading in [Shading::Phong, Shading::Gouraud, Shading::Flat] {
        let mut o = full.objects[1];
        o.material.shading = shading;
        o.casts_shadow = false;
        torus.push((shading, [o]));
    }
    let mut cases = Vec::new();
    for (shading, objects) in &torus {
        let mut scene = base;
        scene.objects = objects;
        cases.push((format!("torus-{shading:?}").to_lowercase(), scene));
    }
    let mut floor = full.objects[0];
    floor.receives_shadow = false;
    let floors = [floor];
    for (pname, p) in [
        ("affine", PerspectiveChoice::Affine),
        ("every16", PerspectiveChoice::Every16),
        ("exact", PerspectiveChoice::Exact),
    ] {
        for (fname, f) in [
            ("nearest", FilterMode::Nearest),
            ("bilinear", FilterMode::Bilinear),
        ] {
            let mut scene = {
                let mut scene = base;
                scene.objects = &floors;
                scene
            };
            scene.settings.perspective = p;
            scene.settings.filter = f;
            cases.push((format!("floor-{pname}-{fname}"), scene));
        }
    }
    run(c, "s3_parts", cases);
}

fn effects(c: &mut Criterion) {
    let variants: Vec<(&str, Effects, bool)> = vec![
        ("all", Effects::ALL, false),
        ("all-dynamic-reflection", Effects::ALL, true),
        ("no-shadow", Effects::ALL.with_shadows(false), false),
        ("no-reflection", Effects::ALL.with_reflections(false), false),
        (
            "no-transparency",
            Effects::ALL.with_transparency(false),
            false,
        ),
        ("no-texture", Effects::ALL.with_textures(false), false),
        ("no-phong", Effects::ALL.with_phong(false), false),
        ("none", Effects::NONE, false),
    ];
    let built: Vec<(&str, s3::S3)> = variants
        .iter()
        .map(|(n, fx, dynamic)| (*n, s3::scene_with(*fx, *dynamic).expect("s3")))
        .collect();
    let cases = built
        .iter()
        .map(|(n, s)| (n.to_string(), s.scene()))
        .collect();
    run(c, "s3_effects", cases);
}

criterion_group!(benches, parts, effects);
criterion_main!(benches);
