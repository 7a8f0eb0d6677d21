//! S1 as a [`Scene`] (three variants), S1 through fixel's core API as `benches/s1.rs` runs it,
//! and the two peers, euc 0.5 and embedded-3dgfx 0.7, on the same frames.

use super::fixel_run::Owned;
use super::measure::Job;
use super::reference::SceneTruth;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::metrics::{compare, Measured, Metrics, Truth};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4F, Scalar};
use fixel::pipeline::{
    CullMode, Depth16, DepthState, DepthTest, PostVertex, RenderState, Renderer, ShadedMesh,
    SubPixelBits, Viewport,
};
use fixel::prelude::*;
use fixel::scene::{Camera, Object, SceneLight, SceneMaterial, Settings, Shading};
use fixel::scenes::{
    s1_mvp, s1_mvp_f32, sphere_mesh, S1_FLAT_COLOR, S1_FRAMES, SPHERE_COLORS, SPHERE_INDICES,
    SPHERE_POSITIONS,
};
use fixel::shade::{ConstantColor, GouraudFs, GouraudVs, TransformVs};

pub const W: u32 = 320;
pub const H: u32 = 240;

/// The S1 variants measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Unlit, the constant colour (255, 128, 0).
    Flat,
    /// Unlit, the per-vertex colours (`docs/scenes.md`: S1 `gouraud`).
    Gouraud,
    /// Lit: the sphere's normals, colour (255, 128, 0), specular 128, exponent 32, S3's light
    /// (travelling along (-1, -2, -1), white) and ambient 0.15; Phong by default.
    Lit,
}

impl Variant {
    pub fn name(&self) -> &'static str {
        match self {
            Variant::Flat => "S1 flat",
            Variant::Gouraud => "S1 gouraud",
            Variant::Lit => "S1 lit",
        }
    }
}

/// The frame-`frame` model rotation, as `scenes::s1_mvp` computes it.
pub fn model(frame: u32) -> Mat4F {
    let angle = (frame % S1_FRAMES) as f32 * (2.0 * core::f32::consts::PI / S1_FRAMES as f32);
    Mat4F::rotation_y(angle).expect("a rotation")
}

/// S1 frame `frame` as a scene: one object, the S1 camera, black background, 320x240 in one
/// tile, default settings.
pub fn scene(v: Variant, frame: u32) -> Owned {
    let mesh = sphere_mesh().expect("S1 mesh");
    let (mesh, material) = match v {
        Variant::Flat => (mesh, SceneMaterial::new(Shading::Unlit, S1_FLAT_COLOR)),
        Variant::Gouraud => (
            mesh,
            SceneMaterial::new(Shading::Unlit, Rgb888::WHITE).with_vertex_colors(true),
        ),
        Variant::Lit => (
            mesh.with_normals(&SPHERE_POSITIONS)
                .expect("unit sphere normals"),
            SceneMaterial::new(Shading::Phong, S1_FLAT_COLOR).with_specular(128, 32),
        ),
    };
    Owned {
        objects: vec![Object::new(mesh, model(frame), material)
            .with_cull(CullMode::Back)
            .with_shadows(false, false)],
        lights: vec![SceneLight::directional(
            fixel::scenes::s3::LIGHT_DIRECTION,
            Rgb888::WHITE,
        )],
        ambient: fixel::scenes::s3::AMBIENT,
        camera: Camera::new([0.0, 0.0, 2.2], [0.0; 3], 60.0, 0.1, 100.0),
        clear: Rgb888::BLACK,
        settings: Settings::new(W, H),
    }
}

/// A frame's output as the metrics want it: packed RGB, coverage, and optionally the number
/// of fragments each pixel received.
pub struct Frame {
    pub rgb: Vec<u8>,
    pub covered: Vec<bool>,
    pub writes: Option<Vec<u32>>,
}

impl Frame {
    /// The frame against the reference's `truth` (coverage, colour, double writes).
    pub fn measure(&self, truth: &SceneTruth) -> Result<Metrics, String> {
        let m = Measured {
            rgb: &self.rgb,
            covered: &self.covered,
            ids: None,
            writes: self.writes.as_deref(),
        };
        let t = Truth {
            rgb: &truth.rgb,
            ids: &truth.ids,
            hits: &truth.hits,
        };
        compare(&m, &t).map_err(|e| e.to_string())
    }
}

/// Counts fragments: each fragment adds one to the red channel of what is below it.
struct CountFs;

impl FragmentShader<0, Rgb888> for CountFs {
    const MAY_DISCARD: bool = false;
    const READS_TARGET: bool = true;

    fn shade(&self, _: &[Scalar; 0]) -> Option<Rgb888> {
        Some(Rgb888::new(1, 0, 0))
    }

    fn shade_over(&self, _: &[Scalar; 0], dst: &Rgb888) -> Option<Rgb888> {
        Some(Rgb888::new(dst.r().saturating_add(1), 0, 0))
    }
}

/// What the core path draws S1 with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Core {
    /// `TransformVs` + `ConstantColor`.
    Flat,
    /// `GouraudVs` + `GouraudFs`: colour linear in screen space (`benches/s1.rs`).
    Gouraud,
    /// The same colours perspective-corrected: `GouraudPerspectiveVs` (the clip `w`
    /// appended) and `PerspectiveFs<GouraudFs, Exact, 5>` (the exact setting).
    GouraudExact,
}

/// fixel's core API on S1, as `benches/s1.rs` runs it: a full-frame Rgb888 tile, 16-bit
/// depth, the vertex cache (`ShadedMesh`) and the shaders of [`Core`].
pub struct FixelCore {
    vp: Viewport,
    color: Vec<Rgb888>,
    depth: Vec<u16>,
    fb: FrameBuffer<Rgb888>,
    cache0: Vec<PostVertex<0>>,
    cache3: Vec<PostVertex<3>>,
    cache4: Vec<PostVertex<4>>,
}

impl FixelCore {
    pub fn new() -> FixelCore {
        let n = (W * H) as usize;
        FixelCore {
            vp: Viewport::new(W, H, SubPixelBits::DEFAULT).expect("320x240"),
            color: vec![Rgb888::BLACK; n],
            depth: vec![0; n],
            fb: FrameBuffer::new(W, H),
            cache0: vec![PostVertex::<0>::EMPTY; SPHERE_POSITIONS.len()],
            cache3: vec![PostVertex::<3>::EMPTY; SPHERE_POSITIONS.len()],
            cache4: vec![PostVertex::<4>::EMPTY; SPHERE_POSITIONS.len()],
        }
    }

    /// Renders frame `k` into the frame buffer.
    pub fn draw(&mut self, k: u32, shading: Core) {
        let mut r = Renderer::<Rgb888, Depth16>::new(
            self.vp,
            Size::new(W, H),
            &mut self.color,
            &mut self.depth,
        )
        .expect("full-frame tile");
        let mesh = sphere_mesh().expect("S1 mesh");
        let mvp = s1_mvp(k, W, H).expect("S1 matrix");
        let state = RenderState::default();
        let vp = self.vp;
        match shading {
            Core::Gouraud => {
                let vs = GouraudVs { mvp };
                let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut self.cache3).expect("cache");
                r.render(&mut self.fb, |t| t.draw_source(&sm, &GouraudFs, &state))
                    .expect("S1 renders");
            }
            Core::GouraudExact => {
                let vs = fixel::shade::GouraudPerspectiveVs { mvp };
                let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut self.cache4).expect("cache");
                let fs = fixel::shade::perspective::PerspectiveFs::<
                    _,
                    fixel::shade::perspective::Exact,
                    5,
                >::new(GouraudFs);
                r.render(&mut self.fb, |t| t.draw_source(&sm, &fs, &state))
                    .expect("S1 renders");
            }
            Core::Flat => {
                let vs = TransformVs { mvp };
                let sm = ShadedMesh::shade(&vp, &mesh, &vs, &mut self.cache0).expect("cache");
                let fs = ConstantColor(S1_FLAT_COLOR);
                r.render(&mut self.fb, |t| t.draw_source(&sm, &fs, &state))
                    .expect("S1 renders");
            }
        }
    }

    /// Frame `k` with its fragment counts (back faces culled, no depth test).
    pub fn frame(&mut self, k: u32, shading: Core) -> Frame {
        self.draw(k, shading);
        let rgb = self.fb.to_rgb8();
        let covered = fixel::host::metrics::mask_not_clear(&rgb, [0, 0, 0]);
        let mut r = Renderer::<Rgb888, Depth16>::new(
            self.vp,
            Size::new(W, H),
            &mut self.color,
            &mut self.depth,
        )
        .expect("full-frame tile");
        let mesh = sphere_mesh().expect("S1 mesh");
        let vs = TransformVs {
            mvp: s1_mvp(k, W, H).expect("S1 matrix"),
        };
        let state = RenderState::DEFAULT
            .with_cull(CullMode::Back)
            .with_depth(DepthState::new(DepthTest::Always, false));
        let mut counts = FrameBuffer::<Rgb888>::new(W, H);
        r.render(&mut counts, |t| t.draw(&mesh, &vs, &CountFs, &state))
            .expect("S1 renders");
        let writes = counts.pixels().iter().map(|c| u32::from(c.r())).collect();
        Frame {
            rgb,
            covered,
            writes: Some(writes),
        }
    }

    pub fn into_job<'a>(mut self, frames: &[u32], shading: Core) -> Job<'a> {
        Job {
            frames: frames.to_vec(),
            run: Box::new(move |k| {
                self.draw(k, shading);
                std::hint::black_box(self.fb.pixels().len());
            }),
        }
    }
}

// ---- euc 0.5 ----

/// euc's S1 pipeline. Flat has no varying (`VsOut = ()`), so euc interpolates nothing per
/// pixel; Gouraud carries the vertex colour, which euc 0.5 always interpolates
/// perspective-correctly (it has no screen-linear mode).
struct EucSphere<'a, V> {
    mvp: vek::Mat4<f32>,
    positions: &'a [[f32; 3]],
    colors: &'a [[f32; 3]],
    /// No depth test (for counting fragments).
    counting: bool,
    varying: core::marker::PhantomData<V>,
}

/// What [`EucSphere`] interpolates: nothing (flat) or the vertex colour (Gouraud).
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
        // Rounded (`benches/s1.rs` truncates; rounding is the fair comparison of error).
        let ch = |v: f32| (v + 0.5).clamp(0.0, 255.0) as u32;
        (ch(self.r) << 16) | (ch(self.g) << 8) | ch(self.b)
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

    fn get_depth_strategy(&self) -> euc::DepthStrategy {
        if self.counting {
            euc::DepthStrategy::None
        } else {
            euc::DepthStrategy::IfLessWrite
        }
    }
}

/// A target that counts the fragments written to each pixel.
struct Counter {
    counts: Vec<u32>,
}

impl euc::Target for Counter {
    type Item = u32;

    fn size(&self) -> [usize; 2] {
        [W as usize, H as usize]
    }

    // euc's trait declares these `unsafe` (it does not check positions); both are bounds-checked
    // here.
    unsafe fn set(&mut self, pos: [usize; 2], _: u32) {
        if let Some(c) = self.counts.get_mut(pos[1] * W as usize + pos[0]) {
            *c += 1;
        }
    }

    unsafe fn get(&self, pos: [usize; 2]) -> u32 {
        self.counts
            .get(pos[1] * W as usize + pos[0])
            .copied()
            .unwrap_or(0)
    }

    fn clear(&mut self, fill: u32) {
        self.counts.fill(fill);
    }
}

/// euc 0.5 on S1, set up as in `benches/s1.rs`: `f32` positions and colours, the `f32` S1
/// matrix, a 320x240 `u32` colour buffer and `f32` depth buffer, back faces culled.
pub struct Euc {
    positions: Vec<[f32; 3]>,
    colors: Vec<[f32; 3]>,
    verts: Vec<u16>,
    color: euc::buffer::Buffer2d<u32>,
    depth: euc::buffer::Buffer2d<f32>,
}

fn vek_mat(k: u32) -> vek::Mat4<f32> {
    let m = s1_mvp_f32(k, W, H).expect("S1 matrix").0;
    vek::Mat4::new(
        m[0][0], m[0][1], m[0][2], m[0][3], m[1][0], m[1][1], m[1][2], m[1][3], m[2][0], m[2][1],
        m[2][2], m[2][3], m[3][0], m[3][1], m[3][2], m[3][3],
    )
}

impl Euc {
    pub fn new() -> Euc {
        Euc {
            positions: SPHERE_POSITIONS
                .iter()
                .map(|p| [p.x.to_num(), p.y.to_num(), p.z.to_num()])
                .collect(),
            colors: SPHERE_COLORS
                .iter()
                .map(|c| [c.r() as f32, c.g() as f32, c.b() as f32])
                .collect(),
            verts: SPHERE_INDICES.iter().flat_map(|t| *t).collect(),
            color: euc::buffer::Buffer2d::new([W as usize, H as usize], 0u32),
            depth: euc::buffer::Buffer2d::new([W as usize, H as usize], 1.0f32),
        }
    }

    fn pipeline<V>(&self, k: u32, counting: bool) -> EucSphere<'_, V> {
        EucSphere {
            mvp: vek_mat(k),
            positions: &self.positions,
            colors: &self.colors,
            counting,
            varying: core::marker::PhantomData,
        }
    }

    fn draw_with<V: EucVarying>(&mut self, k: u32) {
        use euc::{rasterizer, Pipeline, Target};
        self.color.clear(0);
        self.depth.clear(1.0);
        let p = EucSphere::<V> {
            mvp: vek_mat(k),
            positions: &self.positions,
            colors: &self.colors,
            counting: false,
            varying: core::marker::PhantomData,
        };
        p.draw::<rasterizer::Triangles<_, rasterizer::BackfaceCullingEnabled>, _>(
            &self.verts,
            &mut self.color,
            Some(&mut self.depth),
        );
    }

    /// Renders frame `k`: flat (no varying) or Gouraud (perspective-correct colour).
    pub fn draw(&mut self, k: u32, flat: bool) {
        if flat {
            self.draw_with::<()>(k)
        } else {
            self.draw_with::<vek::Rgb<f32>>(k)
        }
    }

    fn count<V: EucVarying>(&self, k: u32, counter: &mut Counter) {
        use euc::{rasterizer, Pipeline};
        self.pipeline::<V>(k, true).draw::<rasterizer::Triangles<
            euc::buffer::Buffer2d<f32>,
            rasterizer::BackfaceCullingEnabled,
        >, _>(&self.verts, counter, None);
    }

    /// Frame `k` (as [`Euc::draw`] renders it) with its fragment counts, counted in a second
    /// run (back faces culled, no depth test).
    pub fn frame(&mut self, k: u32, flat: bool) -> Frame {
        self.draw(k, flat);
        let rgb: Vec<u8> = self
            .color
            .as_ref()
            .iter()
            .flat_map(|p| [(p >> 16) as u8, (p >> 8) as u8, *p as u8])
            .collect();
        let covered = fixel::host::metrics::mask_not_clear(&rgb, [0, 0, 0]);
        let mut counter = Counter {
            counts: vec![0; (W * H) as usize],
        };
        if flat {
            self.count::<()>(k, &mut counter);
        } else {
            self.count::<vek::Rgb<f32>>(k, &mut counter);
        }
        Frame {
            rgb,
            covered,
            writes: Some(counter.counts),
        }
    }

    pub fn into_job<'a>(mut self, frames: &[u32], flat: bool) -> Job<'a> {
        Job {
            frames: frames.to_vec(),
            run: Box::new(move |k| {
                self.draw(k, flat);
                std::hint::black_box(self.color.as_ref().len());
            }),
        }
    }
}

// ---- embedded-3dgfx 0.7 ----

/// An Rgb565 frame: what embedded-3dgfx draws into (one `draw_iter` call per pixel).
struct Fb565 {
    pixels: Vec<Rgb565>,
}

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
                self.pixels[(p.y as u32 * W + p.x as u32) as usize] = c;
            }
        }
        Ok(())
    }
}

/// Counts the pixels sent to each position (for the untimed counting run).
struct Writes {
    counts: Vec<u32>,
}

impl embedded_graphics_core::geometry::OriginDimensions for Writes {
    fn size(&self) -> Size {
        Size::new(W, H)
    }
}

impl embedded_graphics_core::draw_target::DrawTarget for Writes {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = embedded_graphics_core::Pixel<Rgb565>>,
    {
        for embedded_graphics_core::Pixel(p, _) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < W && (p.y as u32) < H {
                self.counts[(p.y as u32 * W + p.x as u32) as usize] += 1;
            }
        }
        Ok(())
    }
}

/// How embedded-3dgfx is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmbPath {
    /// Flat, through the engine: `K3dMesh` in `RenderMode::Solid`, `K3dengine::record` into a
    /// `CommandBuffer`, `K3dengine::execute` with a `FrameCtx`. Per face, `record` tests the
    /// face normal in world space, transforms the three vertices again, clips against five
    /// planes and stores the primitive; `execute` then draws each one and tracks a dirty
    /// region.
    FlatRecord,
    /// Flat, immediate: each vertex once through `K3dengine::transform_point`, the engine's
    /// back-face test, and `draw_zbuffered` of a `ColoredTriangleWithDepth` per face (the
    /// pattern of the crate's `gouraud_demo`). The same image as [`EmbPath::FlatRecord`]
    /// (the example checks it on every frame measured).
    Flat,
    /// Vertex colours, immediate as [`EmbPath::Flat`] with a `GouraudTriangleWithDepth` per
    /// face: colour interpolated linearly in screen space, in Rgb565 (the engine has no
    /// render mode for unlit vertex colours).
    Gouraud,
}

/// embedded-3dgfx 0.7 on S1: the sphere as `f32` vertices with `f32` face normals (so that it
/// culls back faces), the S1 camera's `f32` view-projection written into the engine's camera,
/// the frame's rotation as the model matrix, an Rgb565 frame with a 16-bit depth buffer
/// (feature `depth-u16`, the crate's MCU recipe; fixel's default is 16-bit too), driven as
/// [`EmbPath`] says.
pub struct Emb3d {
    scene: Emb3dScene,
    fb: Fb565,
}

/// Everything of [`Emb3d`] but its frame buffer.
struct Emb3dScene {
    engine: embedded_3dgfx::prelude::K3dengine,
    vertices: Vec<[f32; 3]>,
    faces: Vec<[usize; 3]>,
    normals: Vec<[f32; 3]>,
    colors: Vec<Rgb565>,
    screen: Vec<Option<nalgebra::Point3<i32>>>,
    commands: Box<embedded_3dgfx::prelude::CommandBuffer<2048>>,
    zbuffer: Vec<embedded_3dgfx::prelude::ZDepth>,
}

impl Emb3dScene {
    fn draw_into<D>(&mut self, k: u32, path: EmbPath, fb: &mut D)
    where
        D: embedded_graphics_core::draw_target::DrawTarget<Color = Rgb565>
            + embedded_graphics_core::geometry::OriginDimensions,
        D::Error: core::fmt::Debug,
    {
        use embedded_3dgfx::pipeline::rasterize::draw::draw_zbuffered;
        use embedded_3dgfx::prelude::*;
        let model = {
            let m = model(k).0;
            nalgebra::Matrix4::from_fn(|i, j| m[i][j])
        };
        if path == EmbPath::FlatRecord {
            let geometry = Geometry {
                vertices: &self.vertices,
                faces: &self.faces,
                normals: &self.normals,
                ..Geometry::default()
            };
            let mut mesh = K3dMesh::new(geometry);
            mesh.set_color(Rgb565::from(S1_FLAT_COLOR));
            mesh.set_render_mode(RenderMode::Solid);
            mesh.model_matrix = model;
            self.engine
                .record(core::iter::once(&mesh), &mut self.commands, None)
                .expect("records");
            let mut ctx = FrameCtx {
                zbuffer: &mut self.zbuffer,
                width: W as usize,
                height: H as usize,
            };
            self.engine
                .execute::<_, 2048>(fb, &mut ctx, &self.commands, None)
                .expect("executes");
            return;
        }
        embedded_3dgfx::clear_zbuffer(&mut self.zbuffer, Z_MAX_VALUE);
        let transform = self.engine.camera.vp_matrix * model;
        for (s, v) in self.screen.iter_mut().zip(&self.vertices) {
            *s = self.engine.transform_point(v, transform);
        }
        let eye = self.engine.camera.position;
        let flat = Rgb565::from(S1_FLAT_COLOR);
        for (f, n) in self.faces.iter().zip(&self.normals) {
            // The engine's back-face test for `RenderMode::Solid`, in world space.
            let n = model.transform_vector(&nalgebra::Vector3::new(n[0], n[1], n[2]));
            let v0 = self.vertices[f[0]];
            let v0 = model.transform_point(&nalgebra::Point3::new(v0[0], v0[1], v0[2]));
            if (eye - v0).dot(&n) < 0.0 {
                continue;
            }
            let (Some(a), Some(b), Some(c)) =
                (self.screen[f[0]], self.screen[f[1]], self.screen[f[2]])
            else {
                continue;
            };
            let points = [a.xy(), b.xy(), c.xy()];
            let depths = [a.z as f32, b.z as f32, c.z as f32];
            let primitive = match path {
                EmbPath::Gouraud => DrawPrimitive::GouraudTriangleWithDepth {
                    points,
                    depths,
                    colors: f.map(|i| self.colors[i]),
                },
                _ => DrawPrimitive::ColoredTriangleWithDepth {
                    points,
                    depths,
                    color: flat,
                },
            };
            draw_zbuffered(primitive, fb, &mut self.zbuffer, W as usize);
        }
    }
}

impl Emb3d {
    pub fn new() -> Emb3d {
        use embedded_3dgfx::prelude::*;
        let vertices: Vec<[f32; 3]> = SPHERE_POSITIONS
            .iter()
            .map(|p| [p.x.to_num(), p.y.to_num(), p.z.to_num()])
            .collect();
        let faces: Vec<[usize; 3]> = SPHERE_INDICES.iter().map(|t| t.map(usize::from)).collect();
        let mut normals = vec![[0.0f32; 3]; faces.len()];
        Geometry::compute_face_normals_into(&vertices, &faces, &mut normals);
        let mut engine = K3dengine::new(W as u16, H as u16);
        engine.camera.set_fovy(core::f32::consts::PI / 3.0);
        engine.camera.set_near_far(0.1, 100.0);
        engine.camera.position.z = 2.2;
        // The S1 view-projection, f32 as fixel's scene builds it.
        let proj = Mat4F::perspective(core::f32::consts::PI / 3.0, W as f32 / H as f32, 0.1, 100.0)
            .expect("S1 projection");
        let view = Mat4F::look_at([0.0, 0.0, 2.2], [0.0; 3], [0.0, 1.0, 0.0]).expect("S1 view");
        let vp = proj.mul(&view).0;
        for (i, row) in vp.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                engine.camera.vp_matrix[(i, j)] = *v;
            }
        }
        let n = (W * H) as usize;
        Emb3d {
            scene: Emb3dScene {
                engine,
                screen: vec![None; vertices.len()],
                vertices,
                faces,
                normals,
                colors: SPHERE_COLORS.iter().map(|c| Rgb565::from(*c)).collect(),
                commands: Box::new(CommandBuffer::new()),
                zbuffer: vec![Z_MAX_VALUE; n],
            },
            fb: Fb565 {
                pixels: vec![Rgb565::BLACK; n],
            },
        }
    }

    /// Renders frame `k` into the frame buffer (cleared first, as is the depth buffer).
    pub fn draw(&mut self, k: u32, path: EmbPath) {
        self.fb.pixels.fill(Rgb565::BLACK);
        self.scene.draw_into(k, path, &mut self.fb);
    }

    /// Frame `k` as [`Emb3d::draw`] renders it, with the pixel writes of a second, untimed run
    /// into a counting target. embedded-3dgfx always tests depth, so the writes are those
    /// that pass its depth test (which undercounts double hits).
    pub fn frame(&mut self, k: u32, path: EmbPath) -> Frame {
        self.draw(k, path);
        let rgb: Vec<u8> = self
            .fb
            .pixels
            .iter()
            .flat_map(|p| {
                let c = Rgb888::from(*p);
                [c.r(), c.g(), c.b()]
            })
            .collect();
        let covered = fixel::host::metrics::mask_not_clear(&rgb, [0, 0, 0]);
        let mut writes = Writes {
            counts: vec![0; (W * H) as usize],
        };
        self.scene.draw_into(k, path, &mut writes);
        Frame {
            rgb,
            covered,
            writes: Some(writes.counts),
        }
    }

    pub fn into_job<'a>(mut self, frames: &[u32], path: EmbPath) -> Job<'a> {
        Job {
            frames: frames.to_vec(),
            run: Box::new(move |k| {
                self.draw(k, path);
                std::hint::black_box(self.fb.pixels.len());
            }),
        }
    }
}
