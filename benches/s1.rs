//! S1 (`docs/scenes.md`): fixel flat and Gouraud at 320x240, full frame and 320x16 bands, and
//! the peers euc 0.5 and embedded-3dgfx 0.7 on the same scene in the same run, each on its
//! fastest path and paired by how it interpolates colour: `gouraud-linear` is screen-linear
//! (fixel's `GouraudVs` + `GouraudFs`, embedded-3dgfx's `GouraudTriangleWithDepth`),
//! `gouraud-perspective` perspective-correct (fixel's `GouraudPerspectiveVs` +
//! `PerspectiveFs<GouraudFs, Exact, 5>`, euc's colour varying). One iteration = one frame
//! (clear, draw, and for fixel the flush of its tile to a host frame buffer), cycling through
//! the 200 animation frames.

use criterion::{criterion_group, criterion_main, Criterion};
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4, Mat4F};
use fixel::pipeline::{
    Depth16, PostVertex, RenderState, Renderer, ShadedMesh, SubPixelBits, Viewport,
};
use fixel::scenes::{
    s1_mvp, s1_mvp_f32, sphere_mesh, S1_FLAT_COLOR, S1_FRAMES, SPHERE_COLORS, SPHERE_INDICES,
    SPHERE_POSITIONS,
};
use fixel::shade::perspective::{Exact, PerspectiveFs};
use fixel::shade::{ConstantColor, GouraudFs, GouraudPerspectiveVs, GouraudVs, TransformVs};
use std::hint::black_box;

const W: u32 = 320;
const H: u32 = 240;

fn mvps() -> Vec<Mat4> {
    (0..200).map(|k| s1_mvp(k, W, H).unwrap()).collect()
}

/// What fixel draws S1 with.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Shading {
    Flat,
    /// Colour linear in screen space.
    GouraudLinear,
    /// Colour perspective-correct, the exact setting.
    GouraudPerspective,
}

fn fixel_frame(c: &mut Criterion, name: &str, tile_h: u32, shading: Shading, cached: bool) {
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
    let mut cache4 = vec![PostVertex::<4>::EMPTY; mesh.vertex_count()];
    let exact = PerspectiveFs::<_, Exact, 5>::new(GouraudFs);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let mvp = mvps[k % 200];
            k += 1;
            match (shading, cached) {
                (Shading::Flat, false) => {
                    let (vs, fs) = (TransformVs { mvp }, ConstantColor(S1_FLAT_COLOR));
                    r.render(&mut fb, |t| t.draw(&mesh, &vs, &fs, &state))
                        .unwrap()
                }
                (Shading::GouraudLinear, false) => {
                    let vs = GouraudVs { mvp };
                    r.render(&mut fb, |t| t.draw(&mesh, &vs, &GouraudFs, &state))
                        .unwrap()
                }
                (Shading::GouraudPerspective, false) => {
                    let vs = GouraudPerspectiveVs { mvp };
                    r.render(&mut fb, |t| t.draw(&mesh, &vs, &exact, &state))
                        .unwrap()
                }
                (Shading::Flat, true) => {
                    let vs = TransformVs { mvp };
                    let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache0).unwrap();
                    let fs = ConstantColor(S1_FLAT_COLOR);
                    r.render(&mut fb, |t| t.draw_source(&sm, &fs, &state))
                        .unwrap()
                }
                (Shading::GouraudLinear, true) => {
                    let vs = GouraudVs { mvp };
                    let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache3).unwrap();
                    r.render(&mut fb, |t| t.draw_source(&sm, &GouraudFs, &state))
                        .unwrap()
                }
                (Shading::GouraudPerspective, true) => {
                    let vs = GouraudPerspectiveVs { mvp };
                    let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut cache4).unwrap();
                    r.render(&mut fb, |t| t.draw_source(&sm, &exact, &state))
                        .unwrap()
                }
            }
            black_box(fb.pixels().len())
        })
    });
}

/// euc's S1 pipeline: flat has no varying (nothing to interpolate per pixel), Gouraud the
/// vertex colour (which euc 0.5 always interpolates perspective-correctly).
struct EucSphere<'a, V> {
    mvp: vek::Mat4<f32>,
    positions: &'a [[f32; 3]],
    colors: &'a [[f32; 3]],
    varying: core::marker::PhantomData<V>,
}

trait EucVarying: Clone + euc::Interpolate {
    fn of(c: [f32; 3]) -> Self;
    fn pixel(&self) -> u32;
}

impl EucVarying for () {
    #[inline(always)]
    fn of(_: [f32; 3]) {}

    #[inline(always)]
    fn pixel(&self) -> u32 {
        0x00ff_8000
    }
}

impl EucVarying for vek::Rgb<f32> {
    #[inline(always)]
    fn of(c: [f32; 3]) -> Self {
        vek::Rgb::new(c[0], c[1], c[2])
    }

    #[inline(always)]
    fn pixel(&self) -> u32 {
        ((self.r as u32) << 16) | ((self.g as u32) << 8) | self.b as u32
    }
}

impl<V: EucVarying> euc::Pipeline for EucSphere<'_, V> {
    type Vertex = u16;
    type VsOut = V;
    type Pixel = u32;

    #[inline(always)]
    fn vert(&self, i: &u16) -> ([f32; 4], V) {
        let p = self.positions[*i as usize];
        (
            (self.mvp * vek::Vec4::new(p[0], p[1], p[2], 1.0)).into_array(),
            V::of(self.colors[*i as usize]),
        )
    }

    #[inline(always)]
    fn frag(&self, v: &V) -> u32 {
        v.pixel()
    }
}

fn euc_frame<V: EucVarying>(c: &mut Criterion, name: &str) {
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
            EucSphere::<V> {
                mvp: mvps[k % 200],
                positions: &positions,
                colors: &colors,
                varying: core::marker::PhantomData,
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

/// The Rgb565 frame embedded-3dgfx draws into (one `draw_iter` call per pixel).
struct Fb565(Vec<Rgb565>);

impl embedded_graphics_core::geometry::OriginDimensions for Fb565 {
    fn size(&self) -> Size {
        Size::new(W, H)
    }
}

impl embedded_graphics_core::draw_target::DrawTarget for Fb565 {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = embedded_graphics_core::Pixel<Rgb565>>,
    {
        for embedded_graphics_core::Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < W && (p.y as u32) < H {
                self.0[(p.y as u32 * W + p.x as u32) as usize] = c;
            }
        }
        Ok(())
    }
}

/// embedded-3dgfx 0.7 on its fastest path for S1 (`examples/accuracy.rs` measures its paths):
/// each vertex once through `K3dengine::transform_point`, the engine's world-space back-face
/// test on the face normals, `draw_zbuffered` per face; flat or with the vertex colours
/// (screen-linear, Rgb565). The S1 camera's `f32` view-projection, 16-bit depth.
fn emb3d_frame(c: &mut Criterion, name: &str, gouraud: bool) {
    use embedded_3dgfx::pipeline::rasterize::draw::draw_zbuffered;
    use embedded_3dgfx::prelude::*;
    let vertices: Vec<[f32; 3]> = SPHERE_POSITIONS
        .iter()
        .map(|p| [p.x.to_num(), p.y.to_num(), p.z.to_num()])
        .collect();
    let faces: Vec<[usize; 3]> = SPHERE_INDICES.iter().map(|t| t.map(usize::from)).collect();
    let mut normals = vec![[0.0f32; 3]; faces.len()];
    Geometry::compute_face_normals_into(&vertices, &faces, &mut normals);
    let colors: Vec<Rgb565> = SPHERE_COLORS.iter().map(|c| Rgb565::from(*c)).collect();
    let mut engine = K3dengine::new(W as u16, H as u16);
    engine.camera.set_fovy(core::f32::consts::PI / 3.0);
    engine.camera.set_near_far(0.1, 100.0);
    engine.camera.position.z = 2.2;
    let proj =
        Mat4F::perspective(core::f32::consts::PI / 3.0, W as f32 / H as f32, 0.1, 100.0).unwrap();
    let view = Mat4F::look_at([0.0, 0.0, 2.2], [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
    let vp = proj.mul(&view).0;
    engine.camera.vp_matrix = nalgebra::Matrix4::from_fn(|i, j| vp[i][j]);
    let models: Vec<nalgebra::Matrix4<f32>> = (0..200)
        .map(|k| {
            let angle = (k % S1_FRAMES) as f32 * (2.0 * core::f32::consts::PI / S1_FRAMES as f32);
            let m = Mat4F::rotation_y(angle).unwrap().0;
            nalgebra::Matrix4::from_fn(|i, j| m[i][j])
        })
        .collect();
    let mut fb = Fb565(vec![Rgb565::BLACK; (W * H) as usize]);
    let mut zbuffer = vec![Z_MAX_VALUE; (W * H) as usize];
    let mut screen = vec![None; vertices.len()];
    let flat = Rgb565::from(S1_FLAT_COLOR);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let model = models[k % 200];
            k += 1;
            fb.0.fill(Rgb565::BLACK);
            embedded_3dgfx::clear_zbuffer(&mut zbuffer, Z_MAX_VALUE);
            let transform = engine.camera.vp_matrix * model;
            for (s, v) in screen.iter_mut().zip(&vertices) {
                *s = engine.transform_point(v, transform);
            }
            for (f, n) in faces.iter().zip(&normals) {
                let n = model.transform_vector(&nalgebra::Vector3::new(n[0], n[1], n[2]));
                let v0 = vertices[f[0]];
                let v0 = model.transform_point(&nalgebra::Point3::new(v0[0], v0[1], v0[2]));
                if (engine.camera.position - v0).dot(&n) < 0.0 {
                    continue;
                }
                let (Some(a), Some(b), Some(c)) = (screen[f[0]], screen[f[1]], screen[f[2]]) else {
                    continue;
                };
                let points = [a.xy(), b.xy(), c.xy()];
                let depths = [a.z as f32, b.z as f32, c.z as f32];
                let primitive = if gouraud {
                    DrawPrimitive::GouraudTriangleWithDepth {
                        points,
                        depths,
                        colors: f.map(|i| colors[i]),
                    }
                } else {
                    DrawPrimitive::ColoredTriangleWithDepth {
                        points,
                        depths,
                        color: flat,
                    }
                };
                draw_zbuffered(primitive, &mut fb, &mut zbuffer, W as usize);
            }
            black_box(fb.0.len())
        })
    });
    // Sanity: embedded-3dgfx draws the sphere (about 35,000 pixels) with this setup.
    let lit = fb.0.iter().filter(|p| **p != Rgb565::BLACK).count();
    assert!(
        (30_000..40_000).contains(&lit),
        "embedded-3dgfx drew {lit} pixels"
    );
}

fn benches(c: &mut Criterion) {
    use Shading::{Flat, GouraudLinear, GouraudPerspective};
    fixel_frame(c, "s1/flat/fixel/full-frame", H, Flat, true);
    fixel_frame(
        c,
        "s1/gouraud-linear/fixel/full-frame",
        H,
        GouraudLinear,
        true,
    );
    fixel_frame(
        c,
        "s1/gouraud-perspective/fixel/full-frame",
        H,
        GouraudPerspective,
        true,
    );
    fixel_frame(c, "s1/flat/fixel/full-frame-no-cache", H, Flat, false);
    fixel_frame(
        c,
        "s1/gouraud-linear/fixel/full-frame-no-cache",
        H,
        GouraudLinear,
        false,
    );
    fixel_frame(c, "s1/flat/fixel/bands-320x16", 16, Flat, true);
    fixel_frame(
        c,
        "s1/gouraud-linear/fixel/bands-320x16",
        16,
        GouraudLinear,
        true,
    );
    euc_frame::<()>(c, "s1/flat/euc-0.5");
    euc_frame::<vek::Rgb<f32>>(c, "s1/gouraud-perspective/euc-0.5");
    emb3d_frame(c, "s1/flat/embedded-3dgfx-0.7", false);
    emb3d_frame(c, "s1/gouraud-linear/embedded-3dgfx-0.7", true);
}

criterion_group! {
    name = s1;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(s1);
