//! `f64` shading for the references: the lighting formula, texture sampling and cube-map
//! lookup, written from the definitions in fixel's module docs (`src/shade/light/`,
//! `src/shade/texture.rs`, `src/shade/cubemap.rs`), not from its code. Nothing here rounds an
//! intermediate value: the results are the unrounded `0..255`-scale channels the 8-bit output
//! approximates.

use fixel::host::reference::Mat4d;
use fixel::math::{Mat4, Mat4F, MatrixError, Scalar, Vec3};
use fixel::scene::Camera;
use fixel::shade::light::Transforms;

pub type V3 = [f64; 3];

pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a / |a|`; the zero vector stays zero (the lighting docs' convention).
pub fn normalize(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    if l == 0.0 {
        a
    } else {
        scale(a, 1.0 / l)
    }
}

/// A Q16.16 vector as `f64` (exact).
pub fn v3(v: &Vec3) -> V3 {
    [v.x, v.y, v.z].map(|c| c.to_num::<f64>())
}

/// A Q16.16 pair as `f64` (exact).
pub fn v2(v: &[Scalar; 2]) -> [f64; 2] {
    v.map(|c| c.to_num::<f64>())
}

/// The model-view-projection matrix fixel draws an object of `camera` with: the scene's `f32`
/// camera (`perspective · look_at`, the order of `scene::render`), times `model`, rounded to
/// Q16.16 by [`Transforms`]. Feeding the reference the transform fixel applies leaves only
/// fixel's own arithmetic (lanes, interpolation, shading) in the comparison.
pub fn fixel_mvp(camera: &Camera, w: u32, h: u32, model: &Mat4F) -> Result<Mat4, MatrixError> {
    let fov = camera.fov_y_degrees * (core::f32::consts::PI / 180.0);
    let proj = Mat4F::perspective(fov, w as f32 / h as f32, camera.near, camera.far)?;
    let view = Mat4F::look_at(camera.eye, camera.target, camera.up)?;
    let t = Transforms::new(model, &proj.mul(&view))?;
    Ok(t.mvp())
}

/// `M·(p, 1)` in `f64`, unrounded (relative error about `2^-53`): the clip position of ideal
/// geometry, before the vertex stage rounds it.
pub fn clip_exact(m: &Mat4, p: &Vec3) -> [f64; 4] {
    Mat4d::from_fixed(m).transform_point(v3(p))
}

/// The clip position in the vertex stage's output format: `M·(p, 1)` of the Q16.16 operands
/// computed exactly (`i128`, recomputed here) and kept exactly, as Q32.32 does. This is the
/// input of the rasterization stage, the part of the pipeline the reference re-derives. Exact
/// in `f64` while the raw sum is below `2^53` (clip coordinates below `2^21`), which the
/// scenes measured keep.
pub fn clip_fixed(m: &Mat4, p: &Vec3) -> [f64; 4] {
    let v = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()].map(i128::from);
    m.to_bits().map(|r| {
        let acc = (0..3).map(|c| i128::from(r[c]) * v[c]).sum::<i128>() + (i128::from(r[3]) << 16);
        assert!(
            acc.unsigned_abs() < 1 << 53,
            "clip coordinate not exact in f64"
        );
        acc as f64 / 4294967296.0
    })
}

/// A directional light: the unit vector toward it and its colour (`0..1` per channel).
#[derive(Debug, Clone, Copy)]
pub struct DirLight {
    pub toward: V3,
    pub color: V3,
}

impl DirLight {
    /// The light travelling along `direction` with colour `rgb` (`0..=255`).
    pub fn new(direction: [f32; 3], rgb: [u8; 3]) -> DirLight {
        DirLight {
            toward: normalize(direction.map(|c| -f64::from(c))),
            color: rgb.map(|c| f64::from(c) / 255.0),
        }
    }
}

/// A material of the lighting formula.
#[derive(Debug, Clone, Copy)]
pub struct LitMaterial {
    pub kd: f64,
    pub ks: f64,
    pub shininess: f64,
}

/// The formula of `src/shade/light/`, in `f64`, with shadow visibility `vis` in `[0, 1]` scaling
/// the light terms (what fixel's general shader does: `ambient + vis·(lit - ambient)`):
///
/// `B_c·(A + vis·Σ kd·L_c·max(0, n·l)) + vis·Σ 255·ks·L_c·max(0, n·h)^e`, saturated to
/// `[0, 255]` and not rounded; `n = normalize(normal)`, `v = normalize(eye - p)`,
/// `h = normalize(l + v)`; the specular term is not gated by `n·l` (as the docs say).
#[allow(clippy::too_many_arguments)]
pub fn light(
    base: V3,
    ambient: f64,
    lights: &[DirLight],
    m: &LitMaterial,
    eye: V3,
    normal: V3,
    p: V3,
    vis: f64,
) -> V3 {
    let n = normalize(normal);
    let v = normalize(sub(eye, p));
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut diffuse = 0.0;
        let mut spec = 0.0;
        for l in lights {
            diffuse += m.kd * l.color[c] * dot(n, l.toward).max(0.0);
            let h = normalize(add(l.toward, v));
            spec += 255.0 * m.ks * l.color[c] * dot(n, h).max(0.0).powf(m.shininess);
        }
        *o = (base[c] * (ambient + vis * diffuse) + vis * spec).clamp(0.0, 255.0);
    }
    out
}

/// Texture coordinate wrapping (the two S3 uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// `i mod W` (floor modulo).
    Repeat,
    /// `clamp(i, 0, W - 1)`.
    Clamp,
}

fn wrap(i: i64, n: usize, w: Wrap) -> usize {
    match w {
        Wrap::Repeat => i.rem_euclid(n as i64) as usize,
        Wrap::Clamp => i.clamp(0, n as i64 - 1) as usize,
    }
}

/// A texture as the reference sees it: `width x height` texels as `0..255` RGBA, row 0 on top.
pub struct TexF {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<[f64; 4]>,
}

impl TexF {
    fn at(&self, x: usize, y: usize) -> [f64; 4] {
        self.texels[y * self.width + x]
    }

    /// Exact bilinear filtering at `(u, v)` (texture periods): texel-space position
    /// `p = u·W - 1/2`, taps `floor(p)` and `floor(p) + 1` each wrapped, weights the exact
    /// fractions (fixel rounds them to 8 bits and rounds the result).
    pub fn bilinear(&self, u: f64, v: f64, wu: Wrap, wv: Wrap) -> [f64; 4] {
        let (px, py) = (u * self.width as f64 - 0.5, v * self.height as f64 - 0.5);
        let (x0, y0) = (px.floor(), py.floor());
        let (fx, fy) = (px - x0, py - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let xs = [wrap(x0, self.width, wu), wrap(x0 + 1, self.width, wu)];
        let ys = [wrap(y0, self.height, wv), wrap(y0 + 1, self.height, wv)];
        let mut out = [0.0; 4];
        for (j, wy) in [1.0 - fy, fy].into_iter().enumerate() {
            for (i, wx) in [1.0 - fx, fx].into_iter().enumerate() {
                let t = self.at(xs[i], ys[j]);
                for k in 0..4 {
                    out[k] += wx * wy * t[k];
                }
            }
        }
        out
    }
}

/// A cube map: six faces +X, -X, +Y, -Y, +Z, -Z.
pub struct CubeF {
    pub faces: Vec<TexF>,
}

impl CubeF {
    /// The face and `(s, t)` of direction `d` (OpenGL's table, `src/shade/cubemap.rs`): the major
    /// axis is x when `|x| >= |y|, |z|`, else y when `|y| >= |z|`, else z; a zero component
    /// counts as positive; `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`.
    pub fn face_coords(d: V3) -> (usize, f64, f64) {
        let [x, y, z] = d;
        let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
        let (face, sc, tc, ma) = if ax >= ay && ax >= az {
            if x >= 0.0 {
                (0, -z, -y, ax)
            } else {
                (1, z, -y, ax)
            }
        } else if ay >= az {
            if y >= 0.0 {
                (2, x, z, ay)
            } else {
                (3, x, -z, ay)
            }
        } else if z >= 0.0 {
            (4, x, -y, az)
        } else {
            (5, -x, -y, az)
        };
        if ma == 0.0 {
            return (0, 0.5, 0.5);
        }
        (face, (sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5)
    }

    /// Exact bilinear sample along `d`, clamped to the edge of its face (no filtering across
    /// faces, as fixel's cube maps).
    pub fn bilinear(&self, d: V3) -> [f64; 4] {
        let (f, s, t) = CubeF::face_coords(d);
        self.faces[f].bilinear(s, t, Wrap::Clamp, Wrap::Clamp)
    }
}

/// The mirror direction `r = 2(v·n)n - v` with `n = normalize(normal)`,
/// `v = normalize(eye - p)` (`src/scene/render.rs`, `reflect`).
pub fn reflect(normal: V3, p: V3, eye: V3) -> V3 {
    let n = normalize(normal);
    let v = normalize(sub(eye, p));
    sub(scale(n, 2.0 * dot(v, n)), v)
}

/// `src/shade/blend.rs`'s blend in exact arithmetic: `(src·a + dst·(255 - a)) / 255`, `a` in `0..255`.
pub fn blend(src: V3, dst: V3, a: f64) -> V3 {
    [0, 1, 2].map(|k| (src[k] * a + dst[k] * (255.0 - a)) / 255.0)
}
