//! The exact `f64` reference of a whole [`Scene`] (S1 in its scene form, and S3): coverage
//! and depth from [`ReferenceFrame`] (exact edge functions, top-left rule, perspective-correct
//! interpolation, 1/256-pixel snapping), and every pixel shaded in `f64` by [`super::shading`].
//!
//! # What the reference computes
//!
//! - **Geometry.** World positions `model·p` and normals (cofactor matrix of the model) in
//!   `f64`. Clip positions are the vertex stage's output: `M·p` of the Q16.16 matrix fixel
//!   uses ([`super::shading::fixel_mvp`]) and the Q16.16 positions, computed and kept exactly
//!   ([`super::shading::clip_fixed`]); the reference re-derives everything after that point.
//!   Vertices are snapped to the 1/256-pixel grid (half up), the rule of fixel's exact
//!   settings and of Direct3D: coverage is then exact rasterization of the snapped triangles.
//!   A second, coverage-only frame of the *ideal* geometry (unrounded clip positions, no
//!   snapping) gives [`SceneTruth::unsnapped`], what the 1/256 grid itself costs.
//!   Attributes per vertex: world position, world normal, `uv`, colour, all interpolated
//!   perspective-correctly at the pixel centre.
//! - **Lighting.** Every lit material (flat, Gouraud or Phong in the scene) is lit per pixel
//!   with the exact formula on the interpolated, renormalised normal: the reference of the
//!   shading knob is per-pixel lighting, so flat and Gouraud are measured against it.
//! - **Textures.** Exact bilinear filtering (fraction not rounded), the binding's wrap modes;
//!   texel values are the textures' own (`Texture::texel`). The texture-filter knob is
//!   measured against this: nearest sampling is an approximation of it.
//! - **Reflection** (static cube maps): `r = 2(v·n)n - v` on the renormalised normal, exact
//!   face selection and exact bilinear filtering clamped to the face.
//! - **Shadows.** Visibility at the pixel centre by an exact ray test: a receiver pixel is lit
//!   when the ray from its world position toward the light meets no triangle of any caster
//!   (Möller–Trumbore in `f64`, both facings, bounding-sphere rejection), and in shadow when
//!   it does or when its geometric normal faces away from the light. Visibility is 0 or 1:
//!   no kernel. A PCF kernel (fixel's default 2x2, or 3x3) averages map taps around the
//!   pixel, so along every shadow edge it gives partial visibility where the reference says
//!   0 or 1; that error is the filter's by design (it is what antialiases the edge), and the
//!   reference has no part in it. A 256² map also shifts the edge by up to about a texel.
//! - **Blending.** Blended objects are drawn after the opaque ones, farthest first (by their
//!   bounding-box centre, as fixel orders them), depth-tested against the opaque depth with
//!   no depth write; a fragment with alpha (texture × material) below 128 is discarded
//!   (`SurfaceFs::shade_over`), the rest blended as `(src·a + dst·(255 - a))/255` over the
//!   reference's own unrounded colour beneath.
//!
//! Not supported (an error): cut-out objects, dynamic reflections, point-light shadows,
//! effect switches other than all on. None of the scenes measured uses them.

use super::shading::{
    blend, clip_exact as clip_exact_of, clip_fixed, cross, dot, fixel_mvp, light, normalize,
    reflect, sub, v2, v3, CubeF, DirLight, LitMaterial, TexF, Wrap, V3,
};
use fixel::host::reference::{ClipMesh, DepthMode, DrawOptions, Mat4d, ReferenceFrame};
use fixel::mesh::Indices;
use fixel::scene::{
    shadow_light_space, Effects, Object, Opacity, Reflection, Scene, SceneLightSource,
    SceneTexture, Shading, ShadowFilterMode, WrapMode,
};
use fixel::shade::texture::{TexelFormat, Texture};

/// Attributes per vertex: world position (3), world normal (3), uv (2), colour (3).
const ATTRS: usize = 11;

/// A receiver pixel's shadow in the reference.
#[derive(Debug, Clone, Copy)]
pub struct Shadowing {
    /// Light visibility `0..=1`.
    pub visibility: f64,
    /// The pixel's colour with visibility 1 and with visibility 0.
    pub lit: V3,
    pub dark: V3,
}

/// How the reference decides shadows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadowTruth {
    /// An exact shadow map filtered like fixel's [`ShadowFilterMode`] (module docs): the truth of
    /// the shadow-mapping algorithm at the map's resolution.
    Map(ShadowFilterMode),
    /// Exact hard shadows: one ray from the pixel's surface point toward the light.
    Ray,
}

/// The sub-pixel grid of fixel's exact settings (and of Direct3D): `1/256` pixel.
pub const SUBPIXEL_BITS: u8 = 8;

/// The truth of a scene, per pixel, and what the reference counted.
pub struct SceneTruth {
    /// `0..255`-scale RGB, unrounded (the clear colour where nothing is drawn).
    pub rgb: Vec<[f64; 3]>,
    /// The visible object (index into the scene's objects); a blended object counts where it
    /// covers the background.
    pub ids: Vec<Option<u32>>,
    /// Opaque polygons covering each centre (culling applied, before the depth test).
    pub hits: Vec<u32>,
    /// Coverage of the opaque objects' ideal geometry (unrounded clip positions, no
    /// snapping), and of the same objects as the reference draws them (snapped).
    pub unsnapped: Vec<bool>,
    pub snapped: Vec<bool>,
    /// Per receiver pixel, its visibility and its colours fully lit and fully shadowed
    /// (blended objects in front included); `None` off receivers.
    pub shadow: Vec<Option<Shadowing>>,
    /// Receiver pixels, those of them fully in shadow, and those partly (a penumbra).
    pub receivers: usize,
    pub shadowed: usize,
    pub penumbra: usize,
    /// Pixels where a blended object is in front (kept by the alpha test / discarded).
    pub blended: usize,
    pub cut: usize,
}

fn tex_of<F: TexelFormat>(t: &Texture<'_, F>) -> TexF {
    let (w, h) = (t.width() as usize, t.height() as usize);
    let mut texels = Vec::with_capacity(w * h);
    for y in 0..h as u32 {
        for x in 0..w as u32 {
            let c = t.texel(x, y).unwrap_or_default();
            texels.push([c.r, c.g, c.b, c.a].map(f64::from));
        }
    }
    TexF {
        width: w,
        height: h,
        texels,
    }
}

fn scene_tex(t: &SceneTexture<'_>) -> Result<TexF, String> {
    Ok(match t {
        SceneTexture::Rgb565(t) => tex_of(t),
        SceneTexture::Rgb888(t) => tex_of(t),
        SceneTexture::Gray8(t) => tex_of(t),
        SceneTexture::Rgba8888(t) => tex_of(t),
        SceneTexture::Argb4444(t) => tex_of(t),
        SceneTexture::Palette8(t) => tex_of(t),
        other => {
            return Err(format!(
                "{other:?}: a texture format the reference does not read"
            ))
        }
    })
}

fn wrap(w: WrapMode) -> Result<Wrap, String> {
    match w {
        WrapMode::Repeat => Ok(Wrap::Repeat),
        WrapMode::Clamp => Ok(Wrap::Clamp),
        other => Err(format!("{other:?}: not supported by the reference")),
    }
}

/// One object ready for the reference: clip positions, attributes, triangles and, for casters,
/// world triangles.
struct Prepared {
    /// Exact clip positions (the vertex stage's output).
    clip: Vec<[f64; 4]>,
    /// Unrounded clip positions (ideal geometry).
    clip_exact: Vec<[f64; 4]>,
    attrs: Vec<f64>,
    tris: Vec<[u32; 3]>,
    world: Vec<V3>,
    centre: V3,
}

fn prepare(scene: &Scene<'_>, o: &Object<'_>) -> Result<Prepared, String> {
    let s = &scene.settings;
    let mvp =
        fixel_mvp(&scene.camera, s.width, s.height, &o.model).map_err(|e| format!("{e:?}"))?;
    let model = Mat4d::from_f32(&o.model);
    let m = model.0;
    // Cofactor matrix of the upper 3x3 (proportional to the inverse transpose), signed by the
    // determinant so normals keep their side.
    let r = |i: usize| [m[i][0], m[i][1], m[i][2]];
    let cof = [cross(r(1), r(2)), cross(r(2), r(0)), cross(r(0), r(1))];
    let det = dot(r(0), cof[0]);
    let sign = if det < 0.0 { -1.0 } else { 1.0 };
    let mesh = &o.mesh;
    let n = mesh.vertex_count();
    let mut clip_exact = Vec::with_capacity(n);
    let (mut clip, mut attrs, mut world) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n * ATTRS),
        Vec::with_capacity(n),
    );
    for i in 0..n as u32 {
        let v = mesh.vertex(i).ok_or("vertex out of range")?;
        let p = v3(&v.position);
        clip.push(clip_fixed(&mvp, &v.position));
        clip_exact.push(clip_exact_of(&mvp, &v.position));
        let w = model.transform_point(p);
        let wp = [w[0], w[1], w[2]];
        world.push(wp);
        let nrm = v.normal.map(|n| v3(&n)).unwrap_or([0.0; 3]);
        // World normal = cof · n: the cofactor matrix is det · (inverse transpose).
        let wn = cof.map(|row| sign * dot(row, nrm));
        let uv = v.uv.map(|t| v2(&t)).unwrap_or([0.0; 2]);
        let c = v
            .color
            .map(|c| {
                use embedded_graphics_core::pixelcolor::RgbColor;
                [c.r(), c.g(), c.b()].map(f64::from)
            })
            .unwrap_or([0.0; 3]);
        attrs.extend_from_slice(&wp);
        attrs.extend_from_slice(&wn);
        attrs.extend_from_slice(&uv);
        attrs.extend_from_slice(&c);
    }
    let tris: Vec<[u32; 3]> = match mesh.indices() {
        Indices::U16(t) => t.iter().map(|t| t.map(u32::from)).collect(),
        Indices::U32(t) => t.to_vec(),
    };
    // Bounding-box centre in world space (fixel's object order for blending).
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in mesh.positions() {
        let p = v3(p);
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = model.transform_point([0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])));
    Ok(Prepared {
        clip,
        clip_exact,
        attrs,
        tris,
        world,
        centre: [c[0], c[1], c[2]],
    })
}

/// A caster's world triangles with a bounding sphere.
struct Caster {
    tris: Vec<[V3; 3]>,
    centre: V3,
    radius: f64,
}

impl Caster {
    fn new(p: &Prepared) -> Caster {
        let tris: Vec<[V3; 3]> = p
            .tris
            .iter()
            .map(|t| t.map(|i| p.world[i as usize]))
            .collect();
        let n = p.world.len().max(1) as f64;
        let mut c = [0.0; 3];
        for w in &p.world {
            for k in 0..3 {
                c[k] += w[k] / n;
            }
        }
        let radius = p
            .world
            .iter()
            .map(|w| dot(sub(*w, c), sub(*w, c)).sqrt())
            .fold(0.0, f64::max)
            * (1.0 + 1e-9);
        Caster {
            tris,
            centre: c,
            radius,
        }
    }

    /// Whether the ray `o + t·d` (`d` unit, `t > 0`) meets a triangle.
    fn blocks(&self, o: V3, d: V3) -> bool {
        let oc = sub(self.centre, o);
        let tc = dot(oc, d);
        if tc < -self.radius || dot(oc, oc) - tc * tc > self.radius * self.radius {
            return false;
        }
        self.tris.iter().any(|t| ray_hits(o, d, t))
    }
}

/// Möller–Trumbore: the ray meets the triangle at some `t > 1e-9` (edges included).
fn ray_hits(o: V3, d: V3, t: &[V3; 3]) -> bool {
    let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det == 0.0 {
        return false;
    }
    let inv = 1.0 / det;
    let s = sub(o, t[0]);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    dot(e2, q) * inv > 1e-9
}

/// How an object's pixels are shaded.
struct Look {
    base: V3,
    alpha: f64,
    vertex_colors: bool,
    texture: Option<(TexF, Wrap, Wrap)>,
    lit: Option<LitMaterial>,
    mirror: Option<CubeF>,
    receives: bool,
}

fn look(o: &Object<'_>) -> Result<Look, String> {
    use embedded_graphics_core::pixelcolor::RgbColor;
    let m = &o.material;
    if m.opacity == Opacity::Cutout {
        return Err("cut-out materials are not supported by the reference".into());
    }
    let mirror = match m.reflection {
        Reflection::None => None,
        Reflection::Static(c) => Some(CubeF {
            faces: fixel::shade::cubemap::Face::ALL
                .iter()
                .map(|f| tex_of(c.face(*f)))
                .collect(),
        }),
        other => return Err(format!("{other:?} reflections are not supported")),
    };
    let texture = match m.texture {
        Some(b) => Some((scene_tex(&b.texture)?, wrap(b.wrap_u)?, wrap(b.wrap_v)?)),
        None => None,
    };
    let lit = (m.shading != Shading::Unlit).then(|| LitMaterial {
        kd: 1.0,
        ks: f64::from(m.specular) / 255.0,
        shininess: f64::from(m.shininess.clamp(1, 255)),
    });
    Ok(Look {
        base: [m.color.r(), m.color.g(), m.color.b()].map(f64::from),
        alpha: f64::from(m.alpha),
        vertex_colors: m.vertex_colors,
        texture,
        receives: o.receives_shadow && lit.is_some(),
        lit,
        mirror,
    })
}

/// Everything the pixel shader needs besides the object.
struct Lighting {
    ambient: f64,
    lights: Vec<DirLight>,
    eye: V3,
    /// The shadowing light's direction toward it, and the casters.
    shadow: Option<(V3, Vec<Caster>)>,
    /// The map the reference models (`None`: exact hard shadows).
    map: Option<MapModel>,
}

/// The shadow map as the reference models it: fixel's light matrix and size, exact caster
/// depths, fixel's filter.
struct MapModel {
    /// Rows 0 and 1 of the light's orthographic matrix (`ndc = row·(p, 1)`), as `f64`.
    rows: [[f64; 4]; 2],
    size: f64,
    filter: Taps,
}

/// The shadow filters the reference models.
#[derive(Clone, Copy)]
enum Taps {
    One,
    Pcf2x2,
    Pcf3x3,
}

impl Taps {
    fn of(filter: ShadowFilterMode) -> Result<Taps, String> {
        Ok(match filter {
            ShadowFilterMode::None => Taps::One,
            ShadowFilterMode::Pcf2x2 => Taps::Pcf2x2,
            ShadowFilterMode::Pcf3x3 => Taps::Pcf3x3,
            other => {
                return Err(format!(
                    "{other:?}: a shadow filter the reference does not model"
                ))
            }
        })
    }
}

impl MapModel {
    /// The point on the plane through `p` with normal `n` whose light-space `x, y` are at the
    /// centre of map texel `(i, j)`; `None` when the plane is parallel to the light.
    fn tap_point(&self, p: V3, n: V3, i: f64, j: f64) -> Option<V3> {
        let ndc_x = 2.0 * (i + 0.5) / self.size - 1.0;
        let ndc_y = 1.0 - 2.0 * (j + 0.5) / self.size;
        let [a, b] = self.rows;
        // Solve [a_xyz; b_xyz; n]·X = [ndc_x - a_w, ndc_y - b_w, n·p] by Cramer's rule.
        let m = [[a[0], a[1], a[2]], [b[0], b[1], b[2]], n];
        let r = [ndc_x - a[3], ndc_y - b[3], dot(n, p)];
        let det = dot(m[0], cross(m[1], m[2]));
        if det.abs() < 1e-12 {
            return None;
        }
        let solve = |k: usize| {
            let mut c = m;
            for (row, v) in c.iter_mut().zip(r) {
                row[k] = v;
            }
            dot(c[0], cross(c[1], c[2])) / det
        };
        let x = [solve(0), solve(1), solve(2)];
        Some(x)
    }

    /// Visibility at the receiver point `p` (normal `n`): the filter's taps, each lit when the
    /// ray from its point on the receiver plane toward the light meets no caster.
    fn visibility(&self, p: V3, n: V3, toward: V3, casters: &[Caster]) -> f64 {
        let [a, b] = self.rows;
        let tx = (dot([a[0], a[1], a[2]], p) + a[3] + 1.0) * 0.5 * self.size;
        let ty = (1.0 - (dot([b[0], b[1], b[2]], p) + b[3])) * 0.5 * self.size;
        let lit = |i: f64, j: f64| -> f64 {
            if i < 0.0 || j < 0.0 || i >= self.size || j >= self.size {
                return 1.0;
            }
            match self.tap_point(p, n, i, j) {
                Some(q) if !casters.iter().any(|c| c.blocks(q, toward)) => 1.0,
                Some(_) => 0.0,
                None => 1.0,
            }
        };
        match self.filter {
            Taps::One => lit(tx.floor(), ty.floor()),
            Taps::Pcf2x2 => {
                let (x, y) = (tx - 0.5, ty - 0.5);
                let (i, j) = (x.floor(), y.floor());
                let (fx, fy) = (x - i, y - j);
                (1.0 - fx) * (1.0 - fy) * lit(i, j)
                    + fx * (1.0 - fy) * lit(i + 1.0, j)
                    + (1.0 - fx) * fy * lit(i, j + 1.0)
                    + fx * fy * lit(i + 1.0, j + 1.0)
            }
            Taps::Pcf3x3 => {
                let (i, j) = (tx.floor(), ty.floor());
                let mut n = 0.0;
                for dj in -1..=1 {
                    for di in -1..=1 {
                        n += lit(i + f64::from(di), j + f64::from(dj));
                    }
                }
                n / 9.0
            }
        }
    }
}

impl Look {
    /// Colour and alpha at a pixel with attributes `a`; the flag says whether the pixel is a
    /// receiver in shadow (`None`: not a receiver).
    /// Returns the colour, the alpha and, on a receiver, its shadowing.
    fn shade(&self, a: &[f64], env: &Lighting) -> (V3, f64, Option<Shadowing>) {
        let p = [a[0], a[1], a[2]];
        let n = [a[3], a[4], a[5]];
        if let Some(cube) = &self.mirror {
            let c = cube.bilinear(reflect(n, p, env.eye));
            return ([c[0], c[1], c[2]], self.alpha, None);
        }
        let mut base = if self.vertex_colors {
            [a[8], a[9], a[10]]
        } else {
            self.base
        };
        let mut alpha = self.alpha;
        if let Some((t, wu, wv)) = &self.texture {
            let tx = t.bilinear(a[6], a[7], *wu, *wv);
            base = [0, 1, 2].map(|k| tx[k] * base[k] / 255.0);
            alpha = tx[3] * alpha / 255.0;
        }
        let Some(m) = &self.lit else {
            return (base, alpha, None);
        };
        let lit = |vis: f64| light(base, env.ambient, &env.lights, m, env.eye, n, p, vis);
        match (&env.shadow, self.receives) {
            (Some((l, casters)), true) => {
                let un = normalize(n);
                let vis = if dot(un, *l) <= 0.0 {
                    0.0
                } else if let Some(map) = &env.map {
                    map.visibility(p, un, *l, casters)
                } else if casters.iter().any(|c| c.blocks(p, *l)) {
                    0.0
                } else {
                    1.0
                };
                let s = Shadowing {
                    visibility: vis,
                    lit: lit(1.0),
                    dark: lit(0.0),
                };
                (lit(vis), alpha, Some(s))
            }
            _ => (lit(1.0), alpha, None),
        }
    }
}

/// Renders the reference of `scene` with shadows decided by `shadows` (see the module docs
/// for what is supported).
pub fn render(scene: &Scene<'_>, shadows: ShadowTruth) -> Result<SceneTruth, String> {
    use embedded_graphics_core::pixelcolor::RgbColor;
    let s = &scene.settings;
    if s.effects != Effects::ALL {
        return Err("the reference renders scenes with every effect on".into());
    }
    let (w, h) = (s.width, s.height);
    let npix = (w * h) as usize;
    let mut lights = Vec::new();
    let mut shadow_dir = None;
    for l in scene.lights {
        let rgb = [l.color.r(), l.color.g(), l.color.b()];
        match l.source {
            SceneLightSource::Directional { direction } => {
                let d = DirLight::new(direction, rgb);
                if l.casts_shadow && shadow_dir.is_none() {
                    shadow_dir = Some((d.toward, direction));
                }
                lights.push(d);
            }
            other => return Err(format!("{other:?}: only directional lights are supported")),
        }
    }
    let prepared: Vec<Prepared> = scene
        .objects
        .iter()
        .map(|o| prepare(scene, o))
        .collect::<Result<_, _>>()?;
    let looks: Vec<Look> = scene.objects.iter().map(look).collect::<Result<_, _>>()?;
    let any_receiver = looks.iter().any(|l| l.receives);
    let casters: Vec<Caster> = scene
        .objects
        .iter()
        .zip(&prepared)
        .filter(|(o, _)| o.casts_shadow)
        .map(|(_, p)| Caster::new(p))
        .collect();
    let map = match (shadows, shadow_dir) {
        (ShadowTruth::Map(filter), Some((_, direction))) => {
            let ls = shadow_light_space(scene, direction).map_err(|e| format!("{e:?}"))?;
            let m = Mat4d::from_fixed(ls.matrix()).0;
            Some(MapModel {
                rows: [m[0], m[1]],
                size: f64::from(s.shadow_map_size),
                filter: Taps::of(filter)?,
            })
        }
        _ => None,
    };
    let env = Lighting {
        ambient: f64::from(scene.ambient),
        lights,
        eye: scene.camera.eye.map(f64::from),
        map,
        shadow: shadow_dir
            .map(|(t, _)| t)
            .filter(|_| any_receiver && !casters.is_empty())
            .map(|d| (d, casters)),
    };

    // Opaque objects, one frame; triangle ids map back to objects.
    let mut opaque = ReferenceFrame::new(w, h, ATTRS);
    let mut unsnapped = ReferenceFrame::new(w, h, ATTRS);
    let mut owner: Vec<(u32, usize)> = Vec::new();
    for (i, (o, p)) in scene.objects.iter().zip(&prepared).enumerate() {
        if o.material.opacity == Opacity::Blend {
            continue;
        }
        let mesh = ClipMesh {
            positions: &p.clip,
            attributes: &p.attrs,
            triangles: &p.tris,
        };
        let opts = DrawOptions {
            cull: o.cull,
            subpixel_bits: Some(SUBPIXEL_BITS),
            ..DrawOptions::default()
        };
        let first = opaque.draw(&mesh, &opts).map_err(|e| e.to_string())?;
        owner.push((first, i));
        let ideal = ClipMesh {
            positions: &p.clip_exact,
            attributes: &p.attrs,
            triangles: &p.tris,
        };
        let opts = DrawOptions {
            cull: o.cull,
            ..DrawOptions::default()
        };
        unsnapped.draw(&ideal, &opts).map_err(|e| e.to_string())?;
    }
    let object_of = |id: u32| {
        owner
            .iter()
            .rev()
            .find(|(first, _)| id >= *first)
            .map(|(_, i)| *i)
    };
    let clear = [scene.clear.r(), scene.clear.g(), scene.clear.b()].map(f64::from);
    let mut truth = SceneTruth {
        rgb: vec![clear; npix],
        ids: vec![None; npix],
        hits: opaque.hit_counts().to_vec(),
        unsnapped: unsnapped.coverage(),
        snapped: opaque.coverage(),
        shadow: vec![None; npix],
        receivers: 0,
        shadowed: 0,
        penumbra: 0,
        blended: 0,
        cut: 0,
    };
    for y in 0..h {
        for x in 0..w {
            let Some(sample) = opaque.sample(x, y) else {
                continue;
            };
            let i = (y * w + x) as usize;
            let Some(obj) = object_of(sample.id) else {
                continue;
            };
            let (c, _, shadowed) = looks[obj].shade(sample.attributes, &env);
            truth.shadow[i] = shadowed;
            if let Some(sh) = shadowed {
                truth.receivers += 1;
                truth.shadowed += (sh.visibility == 0.0) as usize;
                truth.penumbra += (sh.visibility > 0.0 && sh.visibility < 1.0) as usize;
            }
            truth.rgb[i] = c;
            truth.ids[i] = Some(obj as u32);
        }
    }

    // Blended objects, farthest first.
    let mut blended: Vec<usize> = (0..scene.objects.len())
        .filter(|&i| scene.objects[i].material.opacity == Opacity::Blend)
        .collect();
    let dist = |i: usize| {
        let d = sub(prepared[i].centre, env.eye);
        dot(d, d)
    };
    blended.sort_by(|a, b| dist(*b).total_cmp(&dist(*a)).then(a.cmp(b)));
    for i in blended {
        let (o, p) = (&scene.objects[i], &prepared[i]);
        let mut frame = ReferenceFrame::new(w, h, ATTRS);
        let mesh = ClipMesh {
            positions: &p.clip,
            attributes: &p.attrs,
            triangles: &p.tris,
        };
        let opts = DrawOptions {
            cull: o.cull,
            depth: DepthMode::Less,
            subpixel_bits: Some(SUBPIXEL_BITS),
            ..DrawOptions::default()
        };
        frame.draw(&mesh, &opts).map_err(|e| e.to_string())?;
        for y in 0..h {
            for x in 0..w {
                let Some(sample) = frame.sample(x, y) else {
                    continue;
                };
                if opaque.depth(x, y).is_some_and(|d| sample.depth >= d) {
                    continue;
                }
                let k = (y * w + x) as usize;
                let (c, a, _) = looks[i].shade(sample.attributes, &env);
                // The test is `alpha < 128`; a bilinear mix of texels of alpha 128 can come
                // out a rounding error below it in f64, which is 128 exactly.
                if a < 128.0 - 1e-9 {
                    truth.cut += 1;
                    continue;
                }
                truth.blended += 1;
                truth.rgb[k] = blend(c, truth.rgb[k], a);
                if let Some(sh) = &mut truth.shadow[k] {
                    sh.lit = blend(c, sh.lit, a);
                    sh.dark = blend(c, sh.dark, a);
                }
                if truth.ids[k].is_none() {
                    truth.ids[k] = Some(i as u32);
                }
            }
        }
    }
    Ok(truth)
}

/// Distance in pixels from the screen point `(px, py)` to the nearest projected triangle edge
/// of any object of `scene` (triangles with a vertex at `w <= 0` are skipped): how close to an
/// edge a coverage mismatch is.
pub fn nearest_edge(scene: &Scene<'_>, px: f64, py: f64) -> Result<f64, String> {
    let (w, h) = (
        f64::from(scene.settings.width),
        f64::from(scene.settings.height),
    );
    let mut best = f64::INFINITY;
    for o in scene.objects {
        let p = prepare(scene, o)?;
        let screen: Vec<Option<[f64; 2]>> = p
            .clip
            .iter()
            .map(|c| {
                (c[3] > 0.0).then(|| [(c[0] / c[3] + 1.0) * 0.5 * w, (1.0 - c[1] / c[3]) * 0.5 * h])
            })
            .collect();
        for t in &p.tris {
            let Some(v) = t
                .iter()
                .map(|i| screen[*i as usize])
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            for k in 0..3 {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let l2 = dx * dx + dy * dy;
                let s = if l2 > 0.0 {
                    (((px - a[0]) * dx + (py - a[1]) * dy) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (a[0] + s * dx - px, a[1] + s * dy - py);
                best = best.min((ex * ex + ey * ey).sqrt());
            }
        }
    }
    Ok(best)
}
