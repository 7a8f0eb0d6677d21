//! A triangle given directly in clip space (as a caller with its own vertex processing would
//! feed it), with a colour per corner, drawn through the whole pipeline: the near plane cuts
//! one corner off. Writes `out/clip_space.png` and prints what the frame did.
//!
//! `cargo run --example clip_space`
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::mesh::Indices;
use fixel::pipeline::{
    ClipSpaceMesh, ClipVertex, Depth16, RenderState, Renderer, SubPixelBits, Viewport,
};
use fixel::shade::GouraudFs;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // [x, y, z, w] in OpenGL clip space; the varyings are the colour lanes (0..=255). The
    // third corner is in front of the near plane (z < -w).
    let vertices = [
        ClipVertex::from_f64([-0.9, -0.8, 0.0, 1.0], [255.0, 40.0, 40.0])?,
        ClipVertex::from_f64([0.9, -0.8, 0.0, 1.0], [40.0, 255.0, 40.0])?,
        ClipVertex::from_f64([0.0, 0.45, -1.5, 0.5], [40.0, 40.0, 255.0])?,
    ];
    let triangles = [[0u16, 1, 2]];
    let mesh = ClipSpaceMesh::new(&vertices, Indices::U16(&triangles))?;

    let (w, h) = (320, 240);
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT)?;
    let (mut color, mut depth) = (vec![Rgb888::BLACK; 320 * 16], vec![0u16; 320 * 16]);
    let mut renderer =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(320, 16), &mut color, &mut depth)?;
    let mut frame = FrameBuffer::<Rgb888>::new(w, h);
    renderer.render(&mut frame, |tile| {
        tile.draw_source(&mesh, &GouraudFs, &RenderState::default())
    })?;
    std::fs::create_dir_all("out")?;
    frame.write_png("out/clip_space.png")?;
    let s = renderer.stats();
    println!(
        "out/clip_space.png: {} pixels drawn, {} clipped pieces rasterized over {} bands",
        s.fragments_passed, s.triangles_rasterized, s.tiles_flushed
    );
    Ok(())
}
