//! Perspective-correct interpolation on a textured quad at a grazing angle, against an exact
//! `f64` evaluation at every covered pixel centre.
//!
//! The quad is a floor from 2 to 30 units in front of the eye, 0.5 below it, seen turned by
//! 0.35 radians so that `w` varies along each row (`w` from about 1 to 30). Its texture coordinates run `0..1` in
//! both directions. The fragment shader writes the interpolated `(u, v)` into the colour, with
//! 12 bits each (`1/4096` period), so the frame is the measurement.
//!
//! Errors are stated in texels of a 64x64 texture (`64·|Δu|`, the worse of `u` and `v`):
//! - exact: below 0.05 texel at every pixel (the 12-bit readout alone is up to 1/128 texel);
//! - affine: the known error of screen-space interpolation, more than 10 texels somewhere;
//! - every 16 and every 8 pixels: in between, and 8 is better than 16.
//!
//! Measured (2,210 pixels): exact 0.0225, every 8 0.0239, every 16 0.0246, affine 42.3 texels.
//! Along a row of this floor `1/w` changes slowly, so 8- and 16-pixel segments are nearly
//! exact; the affine error is the familiar bend of the checker lines.

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4, Mat4F, Scalar, Vec3};
use fixel::mesh::{Indices, Mesh, VertexAttributes};
use fixel::pipeline::{
    ClipVertex, CullMode, Depth16, RenderState, Renderer, SubPixelBits, Viewport,
};
use fixel::prelude::*;
use fixel::shade::perspective::{
    with_clip_w, Affine, Exact, PerspectiveFs, PerspectiveMode, Subdivided,
};
use fixel::shade::{ConstantColor, TransformVs};

const W: u32 = 160;
const H: u32 = 120;

static POS: [Vec3; 4] = [
    Vec3::from_bits(-2 << 16, -(1 << 15), -2 << 16),
    Vec3::from_bits(2 << 16, -(1 << 15), -2 << 16),
    Vec3::from_bits(2 << 16, -(1 << 15), -30 << 16),
    Vec3::from_bits(-2 << 16, -(1 << 15), -30 << 16),
];
static UV: [[Scalar; 2]; 4] = [
    [Scalar::ZERO, Scalar::ZERO],
    [Scalar::ONE, Scalar::ZERO],
    [Scalar::ONE, Scalar::ONE],
    [Scalar::ZERO, Scalar::ONE],
];
static TRI: [[u16; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

/// The projection, turned 0.35 radians about `+y` so that `w` varies along every row.
fn projection() -> Mat4F {
    Mat4F::perspective(core::f32::consts::FRAC_PI_3, W as f32 / H as f32, 0.5, 40.0)
        .unwrap()
        .mul(&Mat4F::rotation_y(0.35).unwrap())
}

/// Lanes `u, v` (periods) and clip `w` last.
struct UvVs(Mat4);
impl VertexShader<3> for UvVs {
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let uv = v.uv?;
        Some(with_clip_w(ClipVertex {
            position: self.0.transform_clip(v.position)?,
            varyings: [uv[0], uv[1], Scalar::ZERO],
        }))
    }
}

/// `(u, v)` with 12 bits each, packed into the 24 bits of the colour.
struct UvToColor;
impl FragmentShader<3, Rgb888> for UvToColor {
    const MAY_DISCARD: bool = false;
    fn shade(&self, v: &[Scalar; 3]) -> Option<Rgb888> {
        let q = |s: Scalar| ((s.to_bits() + 8) >> 4).clamp(0, 4095) as u32;
        let (u, w) = (q(v[0]), q(v[1]));
        let bits = u << 12 | w;
        Some(Rgb888::new(
            (bits >> 16) as u8,
            (bits >> 8) as u8,
            bits as u8,
        ))
    }
}

fn render<M: PerspectiveMode>() -> FrameBuffer<Rgb888> {
    let vp = Viewport::new(W, H, SubPixelBits::DEFAULT).unwrap();
    let mesh = Mesh::new(&POS, Indices::U16(&TRI))
        .unwrap()
        .with_uvs(&UV)
        .unwrap();
    let vs = UvVs(projection().to_fixed().unwrap());
    let fs = PerspectiveFs::<_, M>::new(UvToColor);
    let mut color = vec![Rgb888::BLACK; (W * 16) as usize];
    let mut depth = vec![0u16; (W * 16) as usize];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(W, 16), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(W, H);
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    r.render(&mut fb, |t| t.draw(&mesh, &vs, &fs, &state))
        .unwrap();
    fb
}

fn coverage() -> Vec<bool> {
    let vp = Viewport::new(W, H, SubPixelBits::DEFAULT).unwrap();
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let vs = TransformVs {
        mvp: projection().to_fixed().unwrap(),
    };
    let mut color = vec![Rgb888::BLACK; (W * H) as usize];
    let mut depth = vec![0u16; (W * H) as usize];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(W, H), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(W, H);
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    r.render(&mut fb, |t| {
        t.draw(&mesh, &vs, &ConstantColor(Rgb888::WHITE), &state)
    })
    .unwrap();
    fb.pixels().iter().map(|c| *c == Rgb888::WHITE).collect()
}

/// The exact `(u, v)` at the centre of pixel `(x, y)`: screen-space barycentrics of the
/// (unsnapped) projected triangle, then `Σλ·a/w / Σλ/w`.
fn exact_uv(x: u32, y: u32) -> Option<(f64, f64)> {
    let m = projection().0;
    let clip: Vec<[f64; 4]> = POS
        .iter()
        .map(|p| {
            let p = [p.x, p.y, p.z].map(|c| c.to_num::<f64>());
            let mut o = [0.0; 4];
            for (r, o) in o.iter_mut().enumerate() {
                *o = m[r][0] as f64 * p[0]
                    + m[r][1] as f64 * p[1]
                    + m[r][2] as f64 * p[2]
                    + m[r][3] as f64;
            }
            o
        })
        .collect();
    let scr: Vec<[f64; 2]> = clip
        .iter()
        .map(|c| {
            [
                (c[0] / c[3] + 1.0) * 0.5 * W as f64,
                (1.0 - c[1] / c[3]) * 0.5 * H as f64,
            ]
        })
        .collect();
    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
    for tri in TRI {
        let [a, b, c] = tri.map(|i| scr[i as usize]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        let l1 = ((px - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (py - a[1])) / area;
        let l2 = ((b[0] - a[0]) * (py - a[1]) - (px - a[0]) * (b[1] - a[1])) / area;
        let l0 = 1.0 - l1 - l2;
        if l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9 {
            continue;
        }
        let l = [l0, l1, l2];
        let (mut su, mut sv, mut sq) = (0.0, 0.0, 0.0);
        for (k, &i) in tri.iter().enumerate() {
            let q = l[k] / clip[i as usize][3];
            su += q * UV[i as usize][0].to_num::<f64>();
            sv += q * UV[i as usize][1].to_num::<f64>();
            sq += q;
        }
        return Some((su / sq, sv / sq));
    }
    None
}

/// The worst error in texels of a 64-texel texture over the covered pixels, and how many
/// pixels were compared.
fn worst_error(fb: &FrameBuffer<Rgb888>) -> (f64, usize) {
    let cov = coverage();
    let (mut worst, mut n) = (0f64, 0);
    for y in 0..H {
        for x in 0..W {
            if !cov[(y * W + x) as usize] {
                continue;
            }
            let c = fb.get(x, y).unwrap();
            let bits = (c.r() as u32) << 16 | (c.g() as u32) << 8 | c.b() as u32;
            let (u, v) = ((bits >> 12) as f64 / 4096.0, (bits & 4095) as f64 / 4096.0);
            let (eu, ev) = exact_uv(x, y).expect("covered pixel inside the exact quad");
            let e = (u - eu).abs().max((v - ev).abs()) * 64.0;
            if e > worst && std::env::var("PERSP_DEBUG").is_ok() {
                eprintln!("({x},{y}) got ({u:.5},{v:.5}) exact ({eu:.5},{ev:.5}) err {e:.3}");
            }
            worst = worst.max(e);
            n += 1;
        }
    }
    (worst, n)
}

#[test]
fn exact_mode_matches_f64_at_every_pixel() {
    let (worst, n) = worst_error(&render::<Exact>());
    assert_eq!(n, 2_210, "pixels compared");
    assert!(worst < 0.05, "exact: worst {worst} texel");
}

#[test]
fn affine_mode_shows_the_known_error_and_subdivision_lies_between() {
    let (exact, _) = worst_error(&render::<Exact>());
    let (affine, _) = worst_error(&render::<Affine>());
    let (every16, _) = worst_error(&render::<Subdivided<4>>());
    let (every8, _) = worst_error(&render::<Subdivided<3>>());
    eprintln!("worst texel error: exact {exact:.4}, every 8 {every8:.4}, every 16 {every16:.4}, affine {affine:.2}");
    assert!(affine > 10.0, "affine {affine}");
    assert!(exact < every8 && every8 < every16 && every16 < affine);
    assert!(every16 < 1.0, "every 16: {every16}");
}

#[test]
fn depth_is_the_same_in_every_mode() {
    // Depth never goes through the correction: the same pixels win in every mode (coverage
    // is identical, and with one surface the frames differ only in colour).
    let cov = coverage();
    for fb in [
        render::<Affine>(),
        render::<Exact>(),
        render::<Subdivided<4>>(),
    ] {
        let drawn: Vec<bool> = fb.pixels().iter().map(|c| *c != Rgb888::BLACK).collect();
        // A covered pixel would read as black only where it encodes (0, 0): none does.
        let differ = drawn.iter().zip(&cov).filter(|(d, c)| d != c).count();
        assert_eq!(differ, 0);
    }
}

// ---- adaptive correction on random triangles ----

/// Side of the square viewport of the adaptive test.
const A: u32 = 64;
/// Half a colour step: the tolerance of the adaptive test (raw Q16.16).
const HALF_STEP: i64 = 1 << 15;

/// Lane 0 (raw, below `2^24`) as the 24 bits of the colour.
struct Lane0Raw;
impl FragmentShader<2, Rgb888> for Lane0Raw {
    const MAY_DISCARD: bool = false;
    fn shade(&self, v: &[Scalar; 2]) -> Option<Rgb888> {
        let b = v[0].to_bits().clamp(0, 0xFF_FFFE) as u32;
        Some(Rgb888::new((b >> 16) as u8, (b >> 8) as u8, b as u8))
    }
}

/// One random triangle: screen positions on the sub-pixel grid (8 bits), `w` in whole units
/// and lane 0 (colour units below 251).
struct RandomTriangle {
    screen: [[i64; 2]; 3],
    w: [i64; 3],
    a: [i64; 3],
}

impl RandomTriangle {
    fn new(next: &mut impl FnMut(u64) -> i64) -> RandomTriangle {
        let base = 1 + next(48);
        let spread = [0, 1, 2, 4, 16][next(5) as usize];
        let range = [1, 4, 16, 64, 250][next(5) as usize] << 16;
        let low = next((250 << 16) - range as u64 + 1);
        let grid = (A as u64) << 8;
        RandomTriangle {
            screen: [0; 3].map(|_| [next(grid + 1), next(grid + 1)]),
            w: [0; 3].map(|_| base + next(spread + 1)),
            a: [0; 3].map(|_| low + next(range as u64 + 1)),
        }
    }

    /// The clip-space vertices that project exactly onto `screen` (`x/w = 2X/W - 1` with
    /// `W·2^8 = 2^14`, so `x = (2X - 2^14)·w·2^16 / 2^14` is an integer).
    fn vertices(&self) -> [ClipVertex<2>; 3] {
        core::array::from_fn(|i| {
            let [sx, sy] = self.screen[i];
            let w = self.w[i];
            let x = (2 * sx - (1 << 14)) * w * 4;
            let y = ((1 << 14) - 2 * sy) * w * 4;
            ClipVertex {
                position: fixel::math::ClipPosition::from_vec4(fixel::math::Vec4::from_bits(
                    x as i32,
                    y as i32,
                    0,
                    (w << 16) as i32,
                )),
                varyings: [
                    Scalar::from_bits(self.a[i] as i32),
                    Scalar::from_bits((w << 16) as i32),
                ],
            }
        })
    }

    /// Whether the adaptive test leaves it linear (the module's bound, in exact integers).
    fn linear(&self) -> bool {
        let a_spread = self.a.iter().max().unwrap() - self.a.iter().min().unwrap();
        let (w_min, w_max) = (*self.w.iter().min().unwrap(), *self.w.iter().max().unwrap());
        a_spread * (w_max - w_min) <= 4 * w_min * HALF_STEP
    }

    /// The perspective-correct lane 0 (raw) at the centre of pixel `(x, y)`, or `None` outside.
    fn correct(&self, x: u32, y: u32) -> Option<f64> {
        let s = self.screen.map(|p| p.map(|c| c as f64 / 256.0));
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let area =
            (s[1][0] - s[0][0]) * (s[2][1] - s[0][1]) - (s[2][0] - s[0][0]) * (s[1][1] - s[0][1]);
        let b1 =
            ((px - s[0][0]) * (s[2][1] - s[0][1]) - (s[2][0] - s[0][0]) * (py - s[0][1])) / area;
        let b2 =
            ((s[1][0] - s[0][0]) * (py - s[0][1]) - (px - s[0][0]) * (s[1][1] - s[0][1])) / area;
        let b = [1.0 - b1 - b2, b1, b2];
        if b.iter().any(|&b| b < -1e-9) {
            return None;
        }
        let q = [0, 1, 2].map(|i| b[i] / self.w[i] as f64);
        Some((0..3).map(|i| q[i] * self.a[i] as f64).sum::<f64>() / q.iter().sum::<f64>())
    }
}

/// The frame of one triangle, lane 0 readout per pixel (`None` where nothing was drawn).
fn render_triangle<FS: FragmentShader<2, Rgb888>>(t: &RandomTriangle, fs: &FS) -> Vec<Option<i64>> {
    let v = t.vertices();
    let mesh = fixel::pipeline::ClipSpaceMesh::new(&v, Indices::U16(&[[0, 1, 2]])).unwrap();
    let vp = Viewport::new(A, A, SubPixelBits::DEFAULT).unwrap();
    let (mut color, mut depth) = (
        vec![Rgb888::WHITE; (A * A) as usize],
        vec![0u16; (A * A) as usize],
    );
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(A, A), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(A, A);
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    r.render(&mut fb, |tile| tile.draw_source(&mesh, fs, &state))
        .unwrap();
    fb.pixels()
        .iter()
        .map(|c| {
            (*c != Rgb888::WHITE).then(|| (c.r() as i64) << 16 | (c.g() as i64) << 8 | c.b() as i64)
        })
        .collect()
}

/// The adaptive mode against exact `f64` at every covered pixel centre of 400 random
/// triangles: a triangle the bound leaves linear is drawn exactly as the affine mode draws it
/// and within half a colour step (plus the rasterizer's interpolation error, at most
/// `(i + j)/2 + 2 <= 66` raw units in a 64x64 box) of the correct value; a corrected one is
/// drawn exactly as the exact mode draws it.
#[test]
fn adaptive_mode_keeps_the_bound_it_promises_on_random_triangles() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1)) as i64
    };
    let adaptive =
        PerspectiveFs::<_, Exact, 5>::adaptive(Lane0Raw, Scalar::from_bits(HALF_STEP as i32));
    let exact = PerspectiveFs::<_, Exact, 5>::new(Lane0Raw);
    let affine = PerspectiveFs::<_, Affine, 5>::new(Lane0Raw);
    let (mut linear, mut corrected, mut pixels) = (0, 0, 0);
    let (mut worst_linear, mut worst_affine_elsewhere) = (0f64, 0f64);
    for _ in 0..400 {
        let t = RandomTriangle::new(&mut next);
        let got = render_triangle(&t, &adaptive);
        let reference = if t.linear() {
            render_triangle(&t, &affine)
        } else {
            render_triangle(&t, &exact)
        };
        assert!(got == reference, "adaptive differs from the mode it chose");
        let plain = render_triangle(&t, &affine);
        for (i, g) in got.iter().enumerate() {
            let Some(g) = *g else { continue };
            let (x, y) = (i as u32 % A, i as u32 / A);
            let Some(c) = t.correct(x, y) else { continue };
            pixels += 1;
            let e = (g as f64 - c).abs();
            if t.linear() {
                assert!(
                    e <= (HALF_STEP + 66) as f64,
                    "pixel ({x},{y}): {e} raw from correct"
                );
                worst_linear = worst_linear.max(e);
            } else if let Some(p) = plain[i] {
                worst_affine_elsewhere = worst_affine_elsewhere.max((p as f64 - c).abs());
            }
        }
        if t.linear() {
            linear += 1;
        } else {
            corrected += 1;
        }
    }
    eprintln!(
        "adaptive: {linear} linear, {corrected} corrected triangles, {pixels} pixels; worst linear \
         error {:.4} colour steps, affine error on the corrected ones up to {:.2}",
        worst_linear / 65536.0,
        worst_affine_elsewhere / 65536.0
    );
    assert!(
        linear >= 100 && corrected >= 100,
        "{linear} linear, {corrected} corrected"
    );
    assert!(pixels > 20_000, "{pixels} pixels compared");
    // The corrected triangles needed it: affine would have been off by more than the tolerance.
    assert!(worst_affine_elsewhere > HALF_STEP as f64);
}
