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
            position: self.0.transform_point(v.position)?,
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
