//! Running fixel on a [`Scene`]: owned scene data, the knobs, preallocated buffers, timing,
//! coverage and the visible object per pixel.

use super::measure::Job;
use super::reference::SceneTruth;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::metrics::{compare, Measured, Metrics, Truth};
use fixel::host::FrameBuffer;
use fixel::order::SortEntry;
use fixel::pipeline::SubPixelBits;
use fixel::scene::{
    render, AttributePrecision, Camera, DepthMode, FilterMode, Object, Opacity, PerspectiveChoice,
    Plan, Scene, SceneBuffers, SceneLight, SceneMaterial, Settings, Shading, ShadowFilterMode,
};

/// A scene that owns its object and light lists.
#[derive(Clone)]
pub struct Owned {
    pub objects: Vec<Object<'static>>,
    pub lights: Vec<SceneLight>,
    pub ambient: f32,
    pub camera: Camera,
    pub clear: Rgb888,
    pub settings: Settings,
}

impl Owned {
    pub fn scene(&self) -> Scene<'_> {
        Scene::new(&self.objects, &self.lights, self.camera, self.settings)
            .with_ambient(self.ambient)
            .with_clear(self.clear)
    }

    /// S3 as measured: every effect on, the static sky.
    pub fn s3() -> Owned {
        let s3 = fixel::scenes::s3::scene(fixel::scene::Effects::ALL).expect("S3 is valid");
        let scene = s3.scene();
        Owned {
            objects: s3.objects.to_vec(),
            lights: s3.lights.to_vec(),
            ambient: scene.ambient,
            camera: scene.camera,
            clear: scene.clear,
            settings: scene.settings,
        }
    }
}

/// One accuracy knob at one setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Knob {
    SubPixel(u8),
    Depth(DepthMode),
    Perspective(PerspectiveChoice),
    Precision(AttributePrecision),
    /// The shading of every material that is Phong in the scene as built.
    Shading(Shading),
    Filter(FilterMode),
    Shadow(ShadowFilterMode),
}

impl Knob {
    /// The knob's name (the table's "knob" column).
    pub fn name(&self) -> &'static str {
        match self {
            Knob::SubPixel(_) => "sub-pixel bits",
            Knob::Depth(_) => "depth bits",
            Knob::Perspective(_) => "perspective",
            Knob::Precision(_) => "attribute precision",
            Knob::Shading(_) => "shading",
            Knob::Filter(_) => "texture filter",
            Knob::Shadow(_) => "shadow filter",
        }
    }

    /// The setting's name.
    pub fn setting(&self) -> String {
        match self {
            Knob::SubPixel(b) => format!("{b}"),
            Knob::Depth(DepthMode::Z16) => "Z16".into(),
            Knob::Depth(DepthMode::Z32) => "Z32".into(),
            Knob::Depth(DepthMode::Painter) => "painter".into(),
            Knob::Perspective(PerspectiveChoice::Affine) => "affine".into(),
            Knob::Perspective(PerspectiveChoice::Every16) => "every 16 px".into(),
            Knob::Perspective(PerspectiveChoice::Every8) => "every 8 px".into(),
            Knob::Perspective(PerspectiveChoice::Exact) => "exact".into(),
            Knob::Perspective(PerspectiveChoice::Adaptive) => "adaptive".into(),
            Knob::Precision(AttributePrecision::Q16) => "Q16.16".into(),
            Knob::Precision(AttributePrecision::Q21) => "Q11.21".into(),
            Knob::Shading(s) => format!("{s:?}"),
            Knob::Filter(f) => format!("{f:?}"),
            Knob::Shadow(ShadowFilterMode::None) => "1 tap".into(),
            Knob::Shadow(ShadowFilterMode::Pcf2x2) => "PCF 2x2".into(),
            Knob::Shadow(ShadowFilterMode::Pcf3x3) => "PCF 3x3".into(),
            Knob::Depth(other) => format!("{other:?}"),
            Knob::Perspective(other) => format!("{other:?}"),
            Knob::Precision(other) => format!("{other:?}"),
            Knob::Shadow(other) => format!("{other:?}"),
        }
    }

    /// Applies the setting to `o`, whose Phong materials are listed in `phong`.
    pub fn apply(&self, o: &mut Owned, phong: &[usize]) {
        let s = &mut o.settings;
        match *self {
            Knob::SubPixel(b) => s.subpixel = SubPixelBits::new(b).expect("0..=8 bits"),
            Knob::Depth(d) => s.depth = d,
            Knob::Perspective(p) => s.perspective = p,
            Knob::Precision(p) => s.precision = p,
            Knob::Filter(f) => s.filter = f,
            Knob::Shadow(f) => s.shadow_filter = f,
            Knob::Shading(sh) => {
                for &i in phong {
                    o.objects[i].material.shading = sh;
                }
            }
        }
    }

    /// Whether `o` already has this setting.
    pub fn is_set(&self, o: &Owned, phong: &[usize]) -> bool {
        let s = &o.settings;
        match *self {
            Knob::SubPixel(b) => s.subpixel == SubPixelBits::new(b).expect("0..=8 bits"),
            Knob::Depth(d) => s.depth == d,
            Knob::Perspective(p) => s.perspective == p,
            Knob::Precision(p) => s.precision == p,
            Knob::Filter(f) => s.filter == f,
            Knob::Shadow(f) => s.shadow_filter == f,
            Knob::Shading(sh) => phong.iter().all(|&i| o.objects[i].material.shading == sh),
        }
    }
}

/// The objects whose material is Phong (what the shading knob changes).
pub fn phong_objects(o: &Owned) -> Vec<usize> {
    (0..o.objects.len())
        .filter(|&i| o.objects[i].material.shading == Shading::Phong)
        .collect()
}

/// Every buffer a plan asks for, owned.
pub struct Buffers {
    color: Vec<Rgb888>,
    depth16: Vec<u16>,
    depth32: Vec<u32>,
    shadow: Vec<u16>,
    environment: Vec<u16>,
    environment_band: Vec<Rgb565>,
    environment_depth: Vec<u16>,
    sort: Vec<SortEntry>,
}

impl Buffers {
    pub fn new(plan: &Plan<'_>, s: &Settings) -> Buffers {
        let n = plan.tile_pixels();
        Buffers {
            color: vec![Rgb888::BLACK; n],
            depth16: vec![0; if s.depth == DepthMode::Z16 { n } else { 0 }],
            depth32: vec![0; if s.depth == DepthMode::Z32 { n } else { 0 }],
            shadow: vec![0; plan.shadow_texels()],
            environment: vec![0; plan.environment_texels()],
            environment_band: vec![Rgb565::BLACK; plan.environment_band_texels()],
            environment_depth: vec![0; plan.environment_band_texels()],
            sort: vec![SortEntry::EMPTY; plan.sort_entries()],
        }
    }

    pub fn view(&mut self) -> SceneBuffers<'_, Rgb888> {
        SceneBuffers::new(&mut self.color)
            .with_depth16(&mut self.depth16)
            .with_depth32(&mut self.depth32)
            .with_shadow(&mut self.shadow)
            .with_environment(
                &mut self.environment,
                &mut self.environment_band,
                &mut self.environment_depth,
            )
            .with_sort(&mut self.sort)
    }
}

/// Renders one frame of `o` and returns packed RGB.
pub fn render_rgb(o: &Owned) -> Result<Vec<u8>, String> {
    let scene = o.scene();
    let plan = Plan::new(&scene, 4).map_err(|e| format!("{e:?}"))?;
    let mut b = Buffers::new(&plan, &o.settings);
    let mut fb = FrameBuffer::<Rgb888>::new(o.settings.width, o.settings.height);
    render(&plan, &mut b.view(), &mut fb).map_err(|e| format!("{e:?}"))?;
    Ok(fb.to_rgb8())
}

/// A timing job: one scene per frame (same settings), their plans and the buffers,
/// preallocated.
pub struct SceneJob {
    /// One plan per frame, each with its scene: the frames are leaked, so that the plans
    /// (made before timing) can borrow them for the rest of the run.
    plans: Vec<Plan<'static>>,
    buffers: Buffers,
    fb: FrameBuffer<Rgb888>,
}

impl SceneJob {
    pub fn new(frames: Vec<Owned>) -> Result<SceneJob, String> {
        let frames: &'static [Owned] = Box::leak(frames.into_boxed_slice());
        let first = frames.first().ok_or("no frames")?;
        let plans = frames
            .iter()
            .map(|o| Plan::new(&o.scene(), 4).map_err(|e| format!("{e:?}")))
            .collect::<Result<Vec<_>, _>>()?;
        let buffers = Buffers::new(&plans[0], &first.settings);
        let fb = FrameBuffer::new(first.settings.width, first.settings.height);
        Ok(SceneJob { plans, buffers, fb })
    }

    /// Renders frame `k` (an index into the frames); a render error panics (every scene
    /// rendered once without error before it is timed).
    pub fn frame(&mut self, k: u32) {
        render(
            &self.plans[k as usize],
            &mut self.buffers.view(),
            &mut self.fb,
        )
        .expect("measured before, rendered without error");
        std::hint::black_box(self.fb.pixels().len());
    }

    /// The job for [`time_interleaved`](super::measure::time_interleaved).
    pub fn into_job<'a>(mut self) -> Job<'a> {
        Job {
            frames: (0..self.plans.len() as u32).collect(),
            run: Box::new(move |k| self.frame(k)),
        }
    }
}

/// Another clear colour than `c`.
fn other_clear(c: Rgb888) -> Rgb888 {
    if c == Rgb888::new(255, 0, 255) {
        Rgb888::new(0, 255, 0)
    } else {
        Rgb888::new(255, 0, 255)
    }
}

/// fixel's coverage: a pixel is drawn when it differs from the clear colour in a render
/// cleared to the scene's colour or in one cleared to another colour (a drawn pixel can
/// equal one clear colour by chance, not both, unless blended over the background with
/// alpha 0, which the alpha test discards).
pub fn coverage(o: &Owned, rgb: &[u8]) -> Result<Vec<bool>, String> {
    let mut other = o.clone();
    other.clear = other_clear(o.clear);
    let rgb2 = render_rgb(&other)?;
    let (a, b) = (o.clear, other.clear);
    Ok(rgb
        .chunks_exact(3)
        .zip(rgb2.chunks_exact(3))
        .map(|(p, q)| p != [a.r(), a.g(), a.b()] || q != [b.r(), b.g(), b.b()])
        .collect())
}

/// fixel's visible object per pixel, from a render of the same geometry and settings with
/// every opaque object unlit in a colour of its own and blended objects left out (depth
/// does not depend on the shader, so visibility is the same as in the real frame); pixels
/// covered only through a blended object get the first blended object's index.
pub fn visible_objects(o: &Owned, covered: &[bool]) -> Result<Vec<Option<u32>>, String> {
    let mut ids = o.clone();
    ids.clear = Rgb888::BLACK;
    let key = |i: usize| Rgb888::new(10 + i as u8, 200, 7);
    let mut kept = Vec::new();
    let mut blended = None;
    for (i, obj) in o.objects.iter().enumerate() {
        if obj.material.opacity == Opacity::Blend {
            blended.get_or_insert(i as u32);
            continue;
        }
        let mut obj = *obj;
        obj.material = SceneMaterial::new(Shading::Unlit, key(i));
        kept.push((i, obj));
    }
    ids.objects = kept.iter().map(|k| k.1).collect();
    let rgb = render_rgb(&ids)?;
    Ok(rgb
        .chunks_exact(3)
        .zip(covered)
        .map(|(p, c)| {
            let found = kept
                .iter()
                .find(|(i, _)| {
                    let k = key(*i);
                    p == [k.r(), k.g(), k.b()]
                })
                .map(|(i, _)| *i as u32);
            match found {
                Some(i) => Some(i),
                None if *c => blended,
                None => None,
            }
        })
        .collect())
}

/// fixel's frame of `o` measured against `truth`; with `depth_order`, also the pixels whose
/// visible object differs from the reference's.
pub fn measure(o: &Owned, truth: &SceneTruth, depth_order: bool) -> Result<Metrics, String> {
    let rgb = render_rgb(o)?;
    let covered = coverage(o, &rgb)?;
    let ids = if depth_order {
        Some(visible_objects(o, &covered)?)
    } else {
        None
    };
    let measured = Measured {
        rgb: &rgb,
        covered: &covered,
        ids: ids.as_deref(),
        writes: None,
    };
    let t = Truth {
        rgb: &truth.rgb,
        ids: &truth.ids,
        hits: &truth.hits,
    };
    compare(&measured, &t).map_err(|e| e.to_string())
}
