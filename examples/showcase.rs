//! Renders the showcase to PNG files in `out/showcase/` and prints where they are.
//!
//! `cargo run --release --features std --example showcase`

use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::Point;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use embedded_graphics_core::Pixel;
use fixel::host::FrameBuffer;
use fixel::math::Mat4F;
use fixel::pipeline::{
    CullMode, Depth16, Depth32, RenderState, Renderer, Stats, SubPixelBits, Viewport,
};
use fixel::scene::{DepthMode, Effects, FilterMode, PerspectiveChoice, Scene, Shading};
use fixel::scenes::s3;
use fixel::scenes::{s1_mvp, sphere_mesh, SphereShading, S1_FLAT_COLOR, S2_ADAPTIVE_TOLERANCE};
use fixel::shade::perspective::{Exact, PerspectiveFs, Subdivided};
use fixel::shade::GouraudPerspectiveVs;
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use std::path::{Path, PathBuf};

fn s1(frame: u32, shading: SphereShading, w: u32, h: u32) -> FrameBuffer<Rgb888> {
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).expect("viewport");
    let n = (w * h) as usize;
    let mut color = vec![Rgb888::BLACK; n];
    let mut depth = vec![0u16; n];
    let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, h), &mut color, &mut depth)
        .expect("renderer");
    let mesh = sphere_mesh().expect("mesh");
    let mvp = s1_mvp(frame, w, h).expect("matrix");
    let mut fb = FrameBuffer::new(w, h);
    let state = RenderState::default();
    match shading {
        SphereShading::Flat => r.render(&mut fb, |t| {
            t.draw(
                &mesh,
                &TransformVs { mvp },
                &ConstantColor(S1_FLAT_COLOR),
                &state,
            )
        }),
        SphereShading::Gouraud => r.render(&mut fb, |t| {
            t.draw(&mesh, &GouraudVs { mvp }, &GouraudFs, &state)
        }),
        SphereShading::GouraudExact => r.render(&mut fb, |t| {
            let fs = PerspectiveFs::<_, Exact, 5>::new(GouraudFs);
            t.draw(&mesh, &GouraudPerspectiveVs { mvp }, &fs, &state)
        }),
        SphereShading::GouraudEvery16 => r.render(&mut fb, |t| {
            let fs = PerspectiveFs::<_, Subdivided<4>, 5>::new(GouraudFs);
            t.draw(&mesh, &GouraudPerspectiveVs { mvp }, &fs, &state)
        }),
        SphereShading::GouraudAdaptive => r.render(&mut fb, |t| {
            let fs = PerspectiveFs::<_, Exact, 5>::adaptive(GouraudFs, S2_ADAPTIVE_TOLERANCE);
            t.draw(&mesh, &GouraudPerspectiveVs { mvp }, &fs, &state)
        }),
    }
    .expect("render");
    fb
}

fn save(
    dir: &Path,
    name: &str,
    fb: &FrameBuffer<impl Copy + Into<Rgb888>>,
    out: &mut Vec<PathBuf>,
) {
    let p = dir.join(name);
    fb.write_png(&p).expect("write png");
    out.push(p);
}

fn main() {
    let dir = PathBuf::from("out/showcase");
    std::fs::create_dir_all(&dir).expect("create out/showcase");
    let mut written = Vec::new();
    save(
        &dir,
        "s1-flat-0000.png",
        &s1(0, SphereShading::Flat, 320, 240),
        &mut written,
    );
    save(
        &dir,
        "s1-gouraud-0000.png",
        &s1(0, SphereShading::Gouraud, 320, 240),
        &mut written,
    );
    save(
        &dir,
        "s1-gouraud-0050.png",
        &s1(50, SphereShading::Gouraud, 320, 240),
        &mut written,
    );

    // The sphere 0.45 from the eye with the near plane at 0.5: near-plane clipping cuts a hole
    // into it, and with culling off the inside of the far half shows through.
    {
        let (w, h) = (320u32, 240u32);
        let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).expect("viewport");
        let mut color = vec![Rgb888::BLACK; (w * 32) as usize];
        let mut depth = vec![0u32; (w * 32) as usize];
        let mut r = Renderer::<Rgb888, Depth32>::new(vp, Size::new(w, 32), &mut color, &mut depth)
            .expect("renderer");
        let proj = Mat4F::perspective(std::f32::consts::PI / 3.0, w as f32 / h as f32, 0.5, 100.0)
            .expect("proj");
        let view =
            Mat4F::look_at([0.0, 0.1, 1.45], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]).expect("view");
        let mvp = proj.mul(&view).to_fixed().expect("mvp");
        let mesh = sphere_mesh().expect("mesh");
        let state = RenderState::DEFAULT.with_cull(CullMode::None);
        let mut fb = FrameBuffer::new(w, h);
        r.render(&mut fb, |t| {
            t.draw(&mesh, &GouraudVs { mvp }, &GouraudFs, &state)
        })
        .expect("render");
        println!(
            "near-plane view: {} triangles clipped",
            r.stats().triangles_clipped
        );
        save(&dir, "sphere-near-plane-clip.png", &fb, &mut written);
    }

    // S2 as the microcontroller renders it: 240x240 Rgb565 in 240x16 bands.
    let mut color = vec![Rgb565::BLACK; 240 * 16];
    let mut depth = vec![0u16; 240 * 16];
    let mut fb = FrameBuffer::<Rgb565>::new(240, 240);
    let mut stats = Stats::default();
    fixel::scenes::render_s2_frame(
        0,
        SphereShading::Gouraud,
        &mut color,
        &mut depth,
        &mut fb,
        &mut stats,
    )
    .expect("s2");
    save(&dir, "s2-gouraud-0000.png", &fb, &mut written);

    effects_showcase(&dir, &mut written);

    for p in &written {
        println!("wrote {}", p.display());
    }
}

/// Renders a scene on the host with the buffers its plan asks for.
fn scene_frame(scene: &Scene<'_>) -> FrameBuffer<Rgb888> {
    fixel::host::render_scene(scene)
        .expect("render scene")
        .frame
}

/// Frames side by side, left to right.
fn hstack(frames: &[FrameBuffer<Rgb888>]) -> FrameBuffer<Rgb888> {
    let h = frames.iter().map(|f| f.height()).max().unwrap_or(0);
    let w = frames.iter().map(|f| f.width()).sum();
    let mut out = FrameBuffer::new(w, h);
    let mut x0 = 0i32;
    for f in frames {
        let pixels = (0..f.height()).flat_map(|y| {
            (0..f.width()).map(move |x| {
                Pixel(
                    Point::new(x0 + x as i32, y as i32),
                    f.get(x, y).unwrap_or(Rgb888::BLACK),
                )
            })
        });
        out.draw_iter(pixels).expect("frame buffer");
        x0 += f.width() as i32;
    }
    out
}

/// The effect views: the lit torus, the grazing floor in the three perspective modes,
/// filtering, S3 with every effect and with each effect off, and the painter's algorithm.
fn effects_showcase(dir: &Path, written: &mut Vec<PathBuf>) {
    let full = s3::scene(Effects::ALL).expect("s3");
    let base = full.scene();

    // The torus lit three ways.
    let frames: Vec<_> = [Shading::Phong, Shading::Gouraud, Shading::Flat]
        .iter()
        .map(|&shading| {
            let mut o = full.objects[1];
            o.material.shading = shading;
            let objects = [o];
            scene_frame(&{
                let mut scene = base;
                scene.objects = &objects;
                scene
            })
        })
        .collect();
    save(
        dir,
        "torus-phong-gouraud-flat.png",
        &hstack(&frames),
        written,
    );

    // The floor at a grazing angle: affine, exact every 16 pixels, exact.
    let mut floor = full.objects[0];
    floor.receives_shadow = false;
    let floors = [floor];
    let mut grazing = base.camera;
    grazing.eye = [0.0, -0.8, 2.9];
    grazing.target = [0.4, -1.0, -3.0];
    let frames: Vec<_> = [
        PerspectiveChoice::Affine,
        PerspectiveChoice::Every16,
        PerspectiveChoice::Exact,
    ]
    .iter()
    .map(|&p| {
        let mut scene = base;
        scene.objects = &floors;
        scene.camera = grazing;
        scene.settings.perspective = p;
        scene_frame(&scene)
    })
    .collect();
    save(
        dir,
        "floor-affine-every16-exact.png",
        &hstack(&frames),
        written,
    );

    // Magnified texels: nearest and bilinear.
    let mut close = base.camera;
    close.eye = [0.3, -0.88, 0.5];
    close.target = [0.25, -1.0, 0.0];
    let frames: Vec<_> = [FilterMode::Nearest, FilterMode::Bilinear]
        .iter()
        .map(|&f| {
            let mut scene = base;
            scene.objects = &floors;
            scene.camera = close;
            scene.settings.filter = f;
            scene_frame(&scene)
        })
        .collect();
    save(dir, "floor-nearest-bilinear.png", &hstack(&frames), written);

    // S3 with every effect, the dynamic environment map, and each effect off.
    let variants: [(&str, Effects, bool); 8] = [
        ("s3-all.png", Effects::ALL, false),
        ("s3-dynamic-reflection.png", Effects::ALL, true),
        ("s3-no-shadow.png", Effects::ALL.with_shadows(false), false),
        (
            "s3-no-reflection.png",
            Effects::ALL.with_reflections(false),
            false,
        ),
        (
            "s3-no-transparency.png",
            Effects::ALL.with_transparency(false),
            false,
        ),
        (
            "s3-no-texture.png",
            Effects::ALL.with_textures(false),
            false,
        ),
        ("s3-no-phong.png", Effects::ALL.with_phong(false), false),
        ("s3-none.png", Effects::NONE, false),
    ];
    for (name, fx, dynamic) in variants {
        let s = s3::scene_with(fx, dynamic).expect("s3");
        let out = fixel::host::render_scene(&s.scene()).expect("render");
        println!(
            "{name}: {} bytes of buffers, {} shadow texels, {} cube faces, {} sort entries",
            out.plan.memory().total(),
            out.stats.shadow_texels_written,
            out.stats.cube_faces_rendered,
            out.stats.sort_entries
        );
        save(dir, name, &out.frame, written);
    }

    // The painter's algorithm (no depth buffer) next to the z-buffer, on S3 without its
    // transparency: objects ordered by their centres, triangles within each by depth. The
    // torus overlaps itself in cycles, which no triangle order can draw right.
    let s = s3::scene(Effects::ALL.with_transparency(false)).expect("s3");
    let z = scene_frame(&s.scene());
    let mut painter = s.scene();
    painter.settings.depth = DepthMode::Painter;
    let p = scene_frame(&painter);
    let wrong = z
        .pixels()
        .iter()
        .zip(p.pixels())
        .filter(|(a, b)| a != b)
        .count();
    println!("painter's algorithm: {wrong} pixels differ from the z-buffer image");
    save(dir, "s3-zbuffer-vs-painter.png", &hstack(&[z, p]), written);
}
