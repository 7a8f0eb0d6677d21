//! Renders S1 many times (for profilers): `cargo run --release --features std --example profile_s1 -- [gouraud] [frames]`.
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::pipeline::{
    Depth16, PostVertex, RenderState, Renderer, ShadedMesh, SubPixelBits, Viewport,
};
use fixel::scenes::{s1_mvp, sphere_mesh, S1_FLAT_COLOR};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let gouraud = args.iter().any(|a| a == "gouraud");
    let frames: usize = args
        .iter()
        .filter_map(|a| a.parse().ok())
        .next()
        .unwrap_or(2000);
    let (w, h) = (320, 240);
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mut color = vec![Rgb888::BLACK; (w * h) as usize];
    let mut depth = vec![0u16; (w * h) as usize];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, h), &mut color, &mut depth).unwrap();
    let mesh = sphere_mesh().unwrap();
    let mut cache = vec![PostVertex::<3>::EMPTY; mesh.vertex_count()];
    let mut cache0 = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let mut fb = FrameBuffer::<Rgb888>::new(w, h);
    let state = RenderState::default();
    let t = std::time::Instant::now();
    for k in 0..frames {
        let mvp = s1_mvp((k % 200) as u32, w, h).unwrap();
        let (gvs, fvs) = (GouraudVs { mvp }, TransformVs { mvp });
        if gouraud {
            let sm = ShadedMesh::shade(&vp, &mesh, &gvs, &mut cache).unwrap();
            r.render(&mut fb, |t| t.draw_source(&sm, &GouraudFs, &state))
                .unwrap();
        } else {
            let sm = ShadedMesh::shade(&vp, &mesh, &fvs, &mut cache0).unwrap();
            r.render(&mut fb, |t| {
                t.draw_source(&sm, &ConstantColor(S1_FLAT_COLOR), &state)
            })
            .unwrap();
        }
    }
    println!(
        "{:.1} us/frame",
        t.elapsed().as_secs_f64() * 1e6 / frames as f64
    );
}
