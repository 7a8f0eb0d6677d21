//! S1 (`docs/scenes.md`): fixel flat and Gouraud at 320x240, full frame and 320x16 bands,
//! and euc 0.5 on the same scene in the same run. One iteration = one frame (clear, draw,
//! flush to a host frame buffer), cycling through the 200 animation frames.

use criterion::{criterion_group, criterion_main, Criterion};
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::Mat4;
use fixel::pipeline::{
    Depth16, PostVertex, RenderState, Renderer, ShadedMesh, SubPixelBits, Viewport,
};
use fixel::scenes::{
    s1_mvp, s1_mvp_f32, sphere_mesh, S1_FLAT_COLOR, SPHERE_COLORS, SPHERE_INDICES, SPHERE_POSITIONS,
};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};
use std::hint::black_box;

const W: u32 = 320;
const H: u32 = 240;

fn mvps() -> Vec<Mat4> {
    (0..200).map(|k| s1_mvp(k, W, H).unwrap()).collect()
}

fn fixel_frame(c: &mut Criterion, name: &str, tile_h: u32, gouraud: bool, cached: bool) {
    let vp = Viewport::new(W, H, SubPixelBits::DEFAULT).unwrap();
    let n = (W * tile_h) as usize;
    let mut color = vec![Rgb888::BLACK; n];
    let mut depth = vec![0u16; n];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(W, tile_h), &mut color, &mut depth).unwrap();
    let mesh = sphere_mesh().unwrap();
    let mvps = mvps();
    let mut fb = FrameBuffer::<Rgb888>::new(W, H);
    let state = RenderState::default();
    let mut cache0 = vec![PostVertex::<0>::EMPTY; mesh.vertex_count()];
    let mut cache3 = vec![PostVertex::<3>::EMPTY; mesh.vertex_count()];
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let mvp = mvps[k % 200];
            k += 1;
            match (gouraud, cached) {
                (false, false) => {
                    let (vs, fs) = (TransformVs { mvp }, ConstantColor(S1_FLAT_COLOR));
                    r.render(&mut fb, |t| t.draw(&mesh, &vs, &fs, &state))
                        .unwrap()
                }
                (true, false) => {
                    let vs = GouraudVs { mvp };
                    r.render(&mut fb, |t| t.draw(&mesh, &vs, &GouraudFs, &state))
                        .unwrap()
                }
                (false, true) => {
                    let vs = TransformVs { mvp };
                    let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache0).unwrap();
                    let fs = ConstantColor(S1_FLAT_COLOR);
                    r.render(&mut fb, |t| t.draw_source(&sm, &fs, &state))
                        .unwrap()
                }
                (true, true) => {
                    let vs = GouraudVs { mvp };
                    let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache3).unwrap();
                    r.render(&mut fb, |t| t.draw_source(&sm, &GouraudFs, &state))
                        .unwrap()
                }
            }
            black_box(fb.pixels().len())
        })
    });
}

struct EucSphere<'a> {
    mvp: vek::Mat4<f32>,
    positions: &'a [[f32; 3]],
    colors: &'a [[f32; 3]],
    flat: bool,
}

impl euc::Pipeline for EucSphere<'_> {
    type Vertex = u16;
    type VsOut = vek::Rgb<f32>;
    type Pixel = u32;

    #[inline(always)]
    fn vert(&self, i: &u16) -> ([f32; 4], Self::VsOut) {
        let p = self.positions[*i as usize];
        let c = self.colors[*i as usize];
        (
            (self.mvp * vek::Vec4::new(p[0], p[1], p[2], 1.0)).into_array(),
            vek::Rgb::new(c[0], c[1], c[2]),
        )
    }

    #[inline(always)]
    fn frag(&self, c: &Self::VsOut) -> u32 {
        if self.flat {
            0x00ff_8000
        } else {
            ((c.r as u32) << 16) | ((c.g as u32) << 8) | c.b as u32
        }
    }
}

fn euc_frame(c: &mut Criterion, name: &str, flat: bool) {
    use euc::{buffer::Buffer2d, rasterizer, Pipeline, Target};
    let positions: Vec<[f32; 3]> = SPHERE_POSITIONS
        .iter()
        .map(|p| [p.x.to_num(), p.y.to_num(), p.z.to_num()])
        .collect();
    let colors: Vec<[f32; 3]> = SPHERE_COLORS
        .iter()
        .map(|c| [c.r() as f32, c.g() as f32, c.b() as f32])
        .collect();
    let verts: Vec<u16> = SPHERE_INDICES.iter().flat_map(|t| *t).collect();
    let mvps: Vec<vek::Mat4<f32>> = (0..200)
        .map(|k| {
            let m = s1_mvp_f32(k, W, H).unwrap().0;
            vek::Mat4::new(
                m[0][0], m[0][1], m[0][2], m[0][3], m[1][0], m[1][1], m[1][2], m[1][3], m[2][0],
                m[2][1], m[2][2], m[2][3], m[3][0], m[3][1], m[3][2], m[3][3],
            )
        })
        .collect();
    let mut color = Buffer2d::new([W as usize, H as usize], 0u32);
    let mut depth = Buffer2d::new([W as usize, H as usize], 1.0f32);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            color.clear(0);
            depth.clear(1.0);
            EucSphere {
                mvp: mvps[k % 200],
                positions: &positions,
                colors: &colors,
                flat,
            }
            .draw::<rasterizer::Triangles<_, rasterizer::BackfaceCullingEnabled>, _>(
                &verts,
                &mut color,
                Some(&mut depth),
            );
            k += 1;
            black_box(color.as_ref().len())
        })
    });
    // Sanity: euc draws the sphere (about 35,150 pixels) with this setup.
    let lit = color.as_ref().iter().filter(|p| **p != 0).count();
    assert!((30_000..40_000).contains(&lit), "euc drew {lit} pixels");
}

fn benches(c: &mut Criterion) {
    fixel_frame(c, "s1/flat/fixel/full-frame", H, false, true);
    fixel_frame(c, "s1/gouraud/fixel/full-frame", H, true, true);
    fixel_frame(c, "s1/flat/fixel/full-frame-no-cache", H, false, false);
    fixel_frame(c, "s1/gouraud/fixel/full-frame-no-cache", H, true, false);
    fixel_frame(c, "s1/flat/fixel/bands-320x16", 16, false, true);
    fixel_frame(c, "s1/gouraud/fixel/bands-320x16", 16, true, true);
    euc_frame(c, "s1/flat/euc-0.5", true);
    euc_frame(c, "s1/gouraud/euc-0.5", false);
}

criterion_group! {
    name = s1;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(s1);
