//! Renders the showcase to PNG files in `out/showcase/` and prints where they are.
//!
//! `cargo run --release --features std --example showcase`

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::prelude::*;
use fixel::scenes::{s1_mvp, sphere_mesh, SphereShading, S1_FLAT_COLOR};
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
        let state = RenderState {
            cull: CullMode::None,
            ..RenderState::default()
        };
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

    for p in &written {
        println!("wrote {}", p.display());
    }
}
