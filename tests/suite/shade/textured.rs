//! The textured shader pairs of `fixel::shade::textured`, in the pipeline: every pixel of a
//! screen-filling quad is the texel (unlit) or the module's lit formula evaluated from the vertex
//! lighting (lit), exactly; rebasing, perspective correction, rejected vertices and lane
//! saturation.

use crate::common::hard::{Probe, Record};
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{Mat4, Mat4F, Scalar, Vec3};
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{Depth16, RenderState, Renderer, Stats, SubPixelBits, Viewport};
use fixel::prelude::*;
use fixel::shade::light::{normalize, Intensity, Light, Lighting, Lights, Material, Transforms};
use fixel::shade::perspective::{Exact, PerspectiveFs};
use fixel::shade::texture::{ClampToEdge, MirroredRepeat, Nearest, Repeat, Texture};
use fixel::shade::textured::{TexturedFs, TexturedLitFs, TexturedLitVs, TexturedVs};

/// 8x8 screen, 4x4 texture: each texel covers a 2x2 block of pixel centres.
const SIDE: u32 = 8;
const TEX: u32 = 4;

/// A deterministic 4x4 Rgb888 texture, all texels distinct.
fn texels() -> Vec<u8> {
    let mut x = 0x2545_f491_4f6c_dd1du64;
    (0..TEX * TEX * 3)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 32) as u8
        })
        .collect()
}

fn texel(data: &[u8], x: u32, y: u32) -> [u8; 3] {
    let i = ((y * TEX + x) * 3) as usize;
    [data[i], data[i + 1], data[i + 2]]
}

const POS: [Vec3; 4] = [
    Vec3::from_bits(-1 << 16, 1 << 16, 0),
    Vec3::from_bits(1 << 16, 1 << 16, 0),
    Vec3::from_bits(1 << 16, -1 << 16, 0),
    Vec3::from_bits(-1 << 16, -1 << 16, 0),
];
const NORMALS: [Vec3; 4] = [Vec3::from_bits(0, 0, 1 << 16); 4];
const TRIS: [[u16; 3]; 2] = [[0, 2, 1], [0, 3, 2]];

/// `u, v` from `(u0, v0)` at the top left to `(u0 + 1, v0 + 1)` at the bottom right.
fn uvs(u0: f64, v0: f64) -> [[Scalar; 2]; 4] {
    [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .map(|(du, dv)| [Scalar::from_num(u0 + du), Scalar::from_num(v0 + dv)])
}

fn render<const N: usize, VS, FS>(mesh: &Mesh<'_>, vs: &VS, fs: &FS) -> (Vec<Rgb888>, Stats)
where
    VS: VertexShader<N>,
    FS: FragmentShader<N, Rgb888>,
{
    let vp = Viewport::new(SIDE, SIDE, SubPixelBits::DEFAULT).unwrap();
    let n = (SIDE * SIDE) as usize;
    let (mut color, mut depth) = (vec![Rgb888::default(); n], vec![0u16; n]);
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(SIDE, 4), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::<Rgb888>::new(SIDE, SIDE);
    r.render(&mut fb, |t| t.draw(mesh, vs, fs, &RenderState::default()))
        .unwrap();
    (fb.pixels().to_vec(), *r.stats())
}

#[test]
fn unlit_pixels_are_the_texels() {
    let data = texels();
    let tex = Texture::rgb888(TEX, TEX, &data).unwrap();
    let uv = uvs(0.0, 0.0);
    let mesh = Mesh::new(&POS, Indices::U16(&TRIS))
        .unwrap()
        .with_uvs(&uv)
        .unwrap();
    let vs = TexturedVs {
        mvp: Mat4::IDENTITY,
    };
    let fs = TexturedFs::<_, Nearest, Repeat>::new(tex);
    let (px, stats) = render(&mesh, &vs, &fs);
    assert_eq!(stats.fragments_passed, SIDE * SIDE);
    for y in 0..SIDE {
        for x in 0..SIDE {
            let [r, g, b] = texel(&data, x / 2, y / 2);
            assert_eq!(
                px[(y * SIDE + x) as usize],
                Rgb888::new(r, g, b),
                "({x}, {y})"
            );
        }
    }
    // Far from the origin: the per-triangle rebasing keeps every pixel (repeat and mirror by
    // their periods: -1000 and +1000 are whole periods of both).
    let far = uvs(-1000.0, 1000.0);
    let mesh_far = Mesh::new(&POS, Indices::U16(&TRIS))
        .unwrap()
        .with_uvs(&far)
        .unwrap();
    assert_eq!(render(&mesh_far, &vs, &fs).0, px);
    let mirror = TexturedFs::<_, Nearest, MirroredRepeat>::new(tex);
    assert_eq!(render(&mesh_far, &vs, &mirror).0, px);
    // Perspective-correct on a face-on quad (w = 1 everywhere): the same texels.
    let persp = PerspectiveFs::<_, Exact>::new(fs);
    assert_eq!(render(&mesh, &vs, &persp).0, px);
}

#[test]
fn unlit_clamp_and_rgb565_targets() {
    // Coordinates 0.5..1.5: with ClampToEdge the right and bottom halves are the edge texels.
    let data = texels();
    let tex = Texture::rgb888(TEX, TEX, &data).unwrap();
    let uv = uvs(0.5, 0.5);
    let mesh = Mesh::new(&POS, Indices::U16(&TRIS))
        .unwrap()
        .with_uvs(&uv)
        .unwrap();
    let vs = TexturedVs {
        mvp: Mat4::IDENTITY,
    };
    let fs = TexturedFs::<_, Nearest, ClampToEdge>::new(tex);
    let (px, _) = render(&mesh, &vs, &fs);
    for y in 0..SIDE {
        for x in 0..SIDE {
            let [r, g, b] = texel(&data, (2 + x / 2).min(3), (2 + y / 2).min(3));
            assert_eq!(
                px[(y * SIDE + x) as usize],
                Rgb888::new(r, g, b),
                "({x}, {y})"
            );
        }
    }
    // An Rgb565 target gets embedded-graphics' conversion of the same colour.
    let c: Option<Rgb565> = fs.shade(&[Scalar::ZERO, Scalar::ZERO, Scalar::ONE]);
    let [r, g, b] = texel(&data, 0, 0);
    assert_eq!(c, Some(Rgb565::from(Rgb888::new(r, g, b))));
}

#[test]
fn a_vertex_without_uvs_or_normals_is_rejected() {
    let mesh = Mesh::new(&POS, Indices::U16(&TRIS)).unwrap();
    let data = texels();
    let tex = Texture::rgb888(TEX, TEX, &data).unwrap();
    let vs = TexturedVs {
        mvp: Mat4::IDENTITY,
    };
    let (_, stats) = render(&mesh, &vs, &TexturedFs::<_, Nearest, Repeat>::new(tex));
    // Both triangles, in each of the two 8x4 bands.
    assert_eq!((stats.triangles_rejected, stats.fragments_passed), (4, 0));

    let uv = uvs(0.0, 0.0);
    let no_normals = mesh.with_uvs(&uv).unwrap();
    let (lighting, transforms) = lit_setup();
    let vs = TexturedLitVs {
        transforms,
        lighting,
    };
    let fs = TexturedLitFs::<_, Nearest, Repeat>::new(tex);
    let (_, stats) = render(&no_normals, &vs, &fs);
    assert_eq!((stats.triangles_rejected, stats.fragments_passed), (4, 0));
}

/// Ambient 0.3 (0.4 blue), one directional light straight into the screen, a specular term.
fn lit_setup() -> (Lighting<1>, Transforms) {
    let lights = Lights::<1>::from_slice(
        Intensity::rgb([0.3, 0.3, 0.4]).unwrap(),
        &[Light::directional([0.0, 0.0, -1.0], [0.9, 0.6, 1.0]).unwrap()],
    )
    .unwrap();
    let material = Material::new(Rgb888::new(255, 255, 255), 1.0, 0.25, 16).unwrap();
    let eye = Vec3::from_f32(0.0, 0.0, 4.0).unwrap();
    let lighting = Lighting::new(&lights, &material, eye).unwrap();
    let transforms = Transforms::new(&Mat4F::IDENTITY, &Mat4F::IDENTITY).unwrap();
    (lighting, transforms)
}

#[test]
fn lit_pixels_are_the_texel_times_the_vertex_light_plus_specular() {
    let data = texels();
    let tex = Texture::rgb888(TEX, TEX, &data).unwrap();
    let uv = uvs(0.0, 0.0);
    let mesh = Mesh::new(&POS, Indices::U16(&TRIS))
        .unwrap()
        .with_normals(&NORMALS)
        .unwrap()
        .with_uvs(&uv)
        .unwrap();
    let (lighting, transforms) = lit_setup();
    let vs = TexturedLitVs {
        transforms,
        lighting,
    };
    let fs = TexturedLitFs::<_, Nearest, Repeat>::new(tex);
    let (px, stats) = render(&mesh, &vs, &fs);
    assert_eq!(stats.fragments_passed, SIDE * SIDE);

    // Every vertex faces the light the same way, but the specular term depends on the vertex's
    // position (the eye is at x = y = 0), so the specular lanes vary across the quad. A vertex's
    // lanes are round(d / 255) and round(s / 255) of the split lighting:
    let lanes_at = |p: Vec3| {
        let a = fixel::mesh::VertexAttributes {
            position: p,
            color: None,
            normal: Some(NORMALS[0]),
            uv: Some([Scalar::ZERO; 2]),
        };
        vs.shade(&a).unwrap().varyings.map(|l| l.to_bits())
    };
    let corner = lanes_at(POS[0]);
    let n = normalize([0, 0, 1 << 16]);
    let p = [POS[0].x.to_bits(), POS[0].y.to_bits(), 0];
    let (d, s) = lighting.evaluate_split(n, p);
    for c in 0..3 {
        assert_eq!(corner[2 + c], ((d[c] + 127) / 255) as i32);
        assert_eq!(corner[5 + c], ((s[c] + 127) / 255) as i32);
    }
    // Diffuse: 0.3 + 0.9 = 1.2 red, 0.3 + 0.6 = 0.9 green, 0.4 + 1.0 = 1.4 blue, everywhere.
    for (c, want) in [1.2, 0.9, 1.4].into_iter().enumerate() {
        assert!(
            (corner[2 + c] as f64 / 65536.0 - want).abs() < 1e-4,
            "{corner:?}"
        );
    }

    // The formula at every pixel, from the lanes the pipeline interpolates there (recorded by a
    // probe shader in the same pipeline: the specular lanes vary across the quad).
    let vp = Viewport::new(SIDE, SIDE, SubPixelBits::DEFAULT).unwrap();
    let n_px = (SIDE * SIDE) as usize;
    let (mut color, mut depth) = (vec![Probe::<9>::default(); n_px], vec![0u16; n_px]);
    let mut r =
        Renderer::<Probe<9>, Depth16>::new(vp, Size::new(SIDE, 4), &mut color, &mut depth).unwrap();
    let mut lanes = FrameBuffer::<Probe<9>>::new(SIDE, SIDE);
    r.render(&mut lanes, |t| {
        t.draw(&mesh, &vs, &Record, &RenderState::default())
    })
    .unwrap();
    let mut distinct = std::collections::BTreeSet::new();
    for y in 0..SIDE {
        for x in 0..SIDE {
            let l = lanes.get(x, y).unwrap().v;
            let t = texel(&data, x / 2, y / 2);
            let ch = |c: usize| {
                let q = t[c] as i64 * l[2 + c].clamp(0, 1 << 17) as i64
                    + 255 * l[5 + c].clamp(0, 1 << 17) as i64
                    + (1 << 15);
                (q >> 16).min(255) as u8
            };
            let want = Rgb888::new(ch(0), ch(1), ch(2));
            let got = px[(y * SIDE + x) as usize];
            assert_eq!(got, want, "({x}, {y}) lanes {l:?}");
            assert_eq!(fs.color(&l.map(Scalar::from_bits)), want);
            distinct.insert(got);
        }
    }
    assert!(distinct.len() >= 16, "textured: {} colours", distinct.len());
    // At the quad's centre the lanes are those of a vertex at the centre (the specular lanes are
    // symmetric), and the colour is the lighting formula with the texel as base, within 1 LSB.
    let centre = lanes_at(Vec3::from_bits(0, 0, 0));
    for c in 0..3 {
        assert_eq!(centre[2 + c], corner[2 + c]);
    }
    let t = texel(&data, 1, 1);
    let exact = lighting.light_unit(Rgb888::new(t[0], t[1], t[2]), 255, n, [0; 3]);
    let via = fs.color(&{
        let mut l = centre;
        l[0] = 1 << 14; // u, v = 0.25: texel (1, 1)
        l[1] = 1 << 14;
        l.map(Scalar::from_bits)
    });
    for (a, b) in [
        (exact.r(), via.r()),
        (exact.g(), via.g()),
        (exact.b(), via.b()),
    ] {
        assert!(a.abs_diff(b) <= 1, "{exact:?} {via:?}");
    }
}

#[test]
fn lit_lanes_saturate_instead_of_overflowing() {
    static WHITE: [u8; 3] = [255, 255, 255];
    let fs = TexturedLitFs::<_, Nearest, Repeat>::new(Texture::rgb888(1, 1, &WHITE).unwrap());
    let lanes = |l: i32, s: i32| [0, 0, l, l, l, s, s, s, 1 << 16].map(Scalar::from_bits);
    assert_eq!(
        fs.color(&lanes(i32::MAX, i32::MAX)),
        Rgb888::new(255, 255, 255)
    );
    assert_eq!(fs.color(&lanes(i32::MIN, i32::MIN)), Rgb888::new(0, 0, 0));
    assert_eq!(fs.color(&lanes(1 << 16, 0)), Rgb888::new(255, 255, 255));
    assert_eq!(fs.color(&lanes(1 << 15, 0)), Rgb888::new(128, 128, 128)); // 127.5 rounds up
    assert_eq!(fs.color(&lanes(0, 1 << 15)), Rgb888::new(128, 128, 128));
}
