//! Lighting (`fixel::shade::light`) against an `f64` evaluation of the formula in the module docs:
//! normalisation and reciprocal square root bounds, specular powers, the formula itself,
//! validation, vertex normals, and the flat, Gouraud and Phong shaders in rendered frames.

use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::raw::RawData;
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::FrameBuffer;
use fixel::math::{FloatError, Mat4F, MatrixError, Vec3};
use fixel::mesh::{Indices, Mesh, VertexAttributes};
use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer, Stats, SubPixelBits, Viewport};
use fixel::prelude::*;
use fixel::shade::light::*;
use fixel::shade::perspective::{Exact, PerspectiveFs};
use fixel::shade::GouraudFs;
use fixel::shade::GouraudRgb565Fs;
use std::collections::BTreeSet;

// ---- helpers --------------------------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in `[lo, hi)`.
    fn f(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

const Q: f64 = 65536.0;

fn raw(v: [f64; 3]) -> [i32; 3] {
    v.map(|c| (c * Q).round() as i32)
}

fn bits(v: Vec3) -> [i32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn f(v: [i32; 3]) -> [f64; 3] {
    v.map(|c| c as f64 / Q)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn len(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = len(a);
    if l == 0.0 {
        [0.0; 3]
    } else {
        a.map(|c| c / l)
    }
}

fn intensity(i: Intensity) -> f64 {
    i.to_bits() as f64 / Q
}

/// The formula of `fixel::shade::light`'s module docs in `f64`, on the stored (quantised) parameters,
/// with exact normalisations: the reference for every colour test. Also returns, per channel,
/// the error allowance of the module docs: `EVALUATE_ERROR + Σ_i e·S_ic·2^-25 / |l_i + v|`.
fn reference<const K: usize>(
    lights: &Lights<K>,
    m: &Material,
    eye: [f64; 3],
    base: Rgb888,
    spec_scale: u8,
    normal: [f64; 3],
    p: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let n = unit(normal);
    let v = unit(sub(eye, p));
    let (kd, ks, e) = (
        intensity(m.diffuse()),
        intensity(m.specular()),
        m.exponent(),
    );
    let amb = lights.ambient().map(intensity);
    let b = [base.r(), base.g(), base.b()].map(|c| c as f64);
    let w = (spec_scale as u32 + (spec_scale as u32 >> 7)) as f64 / 256.0;
    let mut diffuse = amb;
    let mut spec = [0.0; 3];
    let mut tol = [EVALUATE_ERROR; 3];
    for l in lights.lights() {
        let to_light = match l.source() {
            LightSource::Directional { travel } => unit(f(bits(travel)).map(|c| -c)),
            LightSource::Point { position } => unit(sub(f(bits(position)), p)),
            s => panic!("no reference for {s:?}"),
        };
        let c = l.color().map(intensity);
        let d = dot(n, to_light).max(0.0);
        let lv = add(to_light, v);
        let h = unit(lv);
        let x = dot(n, h).max(0.0).powi(e as i32);
        for k in 0..3 {
            diffuse[k] += kd * c[k] * d;
            let s = 255.0 * ks * c[k];
            spec[k] += s * x;
            if s > 0.0 {
                tol[k] += e as f64 * s * (-25f64).exp2() / len(lv).max(1e-30);
            }
        }
    }
    let mut out = [0.0; 3];
    for k in 0..3 {
        out[k] = b[k] * diffuse[k] + w * spec[k];
    }
    (out, tol)
}

fn channels(c: Rgb888) -> [u8; 3] {
    [c.r(), c.g(), c.b()]
}

/// Checks `got` (the Q16.16 channels of `evaluate`) and `rgb` (the rounded colour) against the
/// reference; returns the largest error seen in colour units.
fn check_channels(got: [u32; 3], rgb: Rgb888, want: [f64; 3], tol: [f64; 3], what: &str) -> f64 {
    let mut worst = 0f64;
    for k in 0..3 {
        let g = got[k] as f64 / Q;
        let w = want[k];
        if w >= 256.0 {
            // Saturated at 256.0.
            assert!(g >= 256.0 - tol[k], "{what}: channel {k} {g} vs {w}");
        } else {
            let err = (g - w).abs();
            worst = worst.max(err);
            assert!(
                err <= tol[k],
                "{what}: channel {k} {g} vs {w} (tol {})",
                tol[k]
            );
        }
        let rounded = (w + 0.5).floor().clamp(0.0, 255.0) as i32;
        let c = channels(rgb)[k] as i32;
        assert!((c - rounded).abs() <= 1, "{what}: channel {k} {c} vs {w}");
        let tie_distance = ((w - w.floor()) - 0.5).abs();
        if w < 255.0 && tie_distance > tol[k] {
            assert_eq!(c, rounded, "{what}: channel {k} {w}");
        }
    }
    worst
}

/// One full-frame tile of `w x h`, Rgb888, cleared to black.
fn render<const N: usize, VS, FS>(
    w: u32,
    h: u32,
    mesh: &Mesh<'_>,
    vs: &VS,
    fs: &FS,
    cull: CullMode,
) -> (FrameBuffer<Rgb888>, Stats)
where
    VS: VertexShader<N>,
    FS: FragmentShader<N, Rgb888>,
{
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let mut color = vec![Rgb888::BLACK; (w * h) as usize];
    let mut depth = vec![0u16; (w * h) as usize];
    let mut r =
        Renderer::<Rgb888, Depth16>::new(vp, Size::new(w, h), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::<Rgb888>::new(w, h);
    let state = RenderState::DEFAULT.with_cull(cull);
    r.render(&mut fb, |tile| tile.draw(mesh, vs, fs, &state))
        .unwrap();
    (fb, *r.stats())
}

fn camera(eye: [f32; 3], target: [f32; 3], w: u32, h: u32) -> Mat4F {
    let proj =
        Mat4F::perspective(std::f32::consts::FRAC_PI_3, w as f32 / h as f32, 0.1, 100.0).unwrap();
    let view = Mat4F::look_at(eye, target, [0.0, 1.0, 0.0]).unwrap();
    proj.mul(&view)
}

// ---- normalisation -------------------------------------------------------------------------

/// Every component of `normalize(v)` within `NORMALIZE_ERROR_LSB` units of `2^-30` of `f64`,
/// over random directions at every magnitude from one raw unit to `i32::MAX`.
#[test]
fn normalize_is_within_the_stated_lsb() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut worst = 0i64;
    let mut check = |v: [i32; 3]| {
        let u = normalize(v).to_bits();
        let l = len(v.map(|c| c as f64));
        for k in 0..3 {
            let want = v[k] as f64 / l * (1u64 << 30) as f64;
            let err = (u[k] as f64 - want).abs();
            worst = worst.max(err.ceil() as i64);
            assert!(err <= NORMALIZE_ERROR_LSB as f64, "{v:?}: {u:?} vs {want}");
        }
    };
    for i in 0..400_000u64 {
        // Magnitude 2^0 .. 2^31: components scaled by a random power of two.
        let bits_ = (i % 32) as i32;
        let scale = ((1i64 << bits_) - 1).max(1) as f64;
        let d = [rng.f(-1.0, 1.0), rng.f(-1.0, 1.0), rng.f(-1.0, 1.0)];
        let v = d.map(|c| (c * scale).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32);
        if v != [0; 3] {
            check(v);
        }
    }
    // Axes, extremes, tiny vectors.
    for v in [
        [1, 0, 0],
        [0, -1, 0],
        [0, 0, i32::MAX],
        [i32::MIN, 0, 0],
        [i32::MIN, i32::MIN, i32::MIN],
        [i32::MAX, i32::MIN, i32::MAX],
        [1, 1, 1],
        [1, -1, 0],
        [3, 4, 0],
        [i32::MAX, 1, 0],
    ] {
        check(v);
    }
    // Every small vector exhaustively: components in -12..=12.
    for x in -12..=12 {
        for y in -12..=12 {
            for z in -12..=12 {
                if [x, y, z] != [0; 3] {
                    check([x, y, z]);
                }
            }
        }
    }
    println!("normalize: worst {worst} LSB of 2^-30");
    assert!(normalize([0; 3]).is_zero());
    assert_eq!(normalize([0; 3]).to_bits(), [0; 3]);
}

/// `rsqrt` relative error below `2^-29.5` at random points of the whole `u64` range (the unit
/// test sweeps it densely; this checks the public contract on other points).
#[test]
fn rsqrt_contract() {
    let mut rng = Rng(0xdead_beef_cafe_f00d);
    // Powers of four have the root 1.0·2^31 exactly: the largest r.
    for k in 0..32 {
        let (r, kk) = rsqrt(1 << (2 * k));
        assert_eq!((r, kk), (1 << 31, 31 + k), "4^{k}");
    }
    for _ in 0..200_000 {
        let s = rng.next() >> rng.below(64);
        if s == 0 {
            continue;
        }
        let (r, k) = rsqrt(s);
        assert!((31..=62).contains(&k), "{s}");
        assert!((1u32 << 30..=1u32 << 31).contains(&r), "{s}: {r}");
        let got = r as f64 / (k as f64).exp2();
        let want = 1.0 / (s as f64).sqrt();
        assert!((got - want).abs() / want < (-29.5f64).exp2(), "{s}");
    }
}

#[test]
fn normalize_wide_handles_any_i64_and_face_normals_follow_the_winding() {
    for v in [
        [i64::MAX, 0, 0],
        [i64::MIN, i64::MIN, i64::MIN],
        [1 << 40, -(1 << 40), 0],
        [3, 4, 0],
    ] {
        let u = normalize_wide(v).to_bits();
        let l = len(v.map(|c| c as f64));
        for k in 0..3 {
            let want = v[k] as f64 / l * (1u64 << 30) as f64;
            // The pre-shift moves the direction by < 2^-29: 2 units, plus the normalisation.
            assert!(
                (u[k] as f64 - want).abs() <= 2.0 + NORMALIZE_ERROR_LSB as f64,
                "{v:?}"
            );
        }
    }
    assert!(normalize_wide([0; 3]).is_zero());
    let o = 1 << 16;
    // Counter-clockwise seen from +z: +z. Clockwise: -z.
    assert_eq!(
        face_normal([0, 0, 0], [o, 0, 0], [0, o, 0]).to_bits(),
        [0, 0, 1 << 30]
    );
    assert_eq!(
        face_normal([0, 0, 0], [0, o, 0], [o, 0, 0]).to_bits(),
        [0, 0, -(1 << 30)]
    );
    // Degenerate, and the widest possible triangle (edges of 2^32 raw units).
    assert!(face_normal([5, 5, 5], [5, 5, 5], [7, 7, 7]).is_zero());
    let n = face_normal(
        [i32::MIN, i32::MIN, 0],
        [i32::MAX, i32::MIN, 0],
        [i32::MIN, i32::MAX, 0],
    );
    assert_eq!(n.to_bits(), [0, 0, 1 << 30]);
}

// ---- specular powers -----------------------------------------------------------------------

/// `spec_pow(x, e)` within `e/2 + 1` units of `2^-30` of `x^e` for every exponent.
#[test]
fn spec_pow_error_for_every_exponent() {
    let one = (1u64 << 30) as f64;
    for e in 1..=255u8 {
        let mut worst = 0f64;
        for i in 0..=2000u32 {
            // Dense near 1, where high powers are sensitive.
            let xf = 1.0 - (i as f64 / 2000.0).powi(3);
            let x = (xf * one).round() as u32;
            let want = (x as f64 / one).powi(e as i32) * one;
            let err = (spec_pow(x, e) as f64 - want).abs();
            worst = worst.max(err);
            assert!(
                err <= e as f64 / 2.0 + 1.0,
                "{x} ^ {e}: {} vs {want}",
                spec_pow(x, e)
            );
        }
        if e.is_power_of_two() {
            println!("spec_pow e = {e}: worst {worst:.2} units of 2^-30");
        }
    }
}

/// The specular term alone at `n·h = cos θ` exactly (eye and light on the +z axis, so
/// `h = +z`): `255·cos^e θ`, for the powers of two 1..128 and some others.
#[test]
fn specular_exponents_through_the_formula() {
    let lights = Lights::<1>::from_slice(
        [Intensity::ZERO; 3],
        &[Light::directional([0.0, 0.0, -1.0], [1.0; 3]).unwrap()],
    )
    .unwrap();
    let eye = Vec3::from_f32(0.0, 0.0, 10.0).unwrap();
    for e in [1u8, 2, 4, 8, 16, 32, 64, 128, 3, 5, 7, 33, 100, 255] {
        let m = Material::new(Rgb888::BLACK, 0.0, 1.0, e).unwrap();
        let lighting = Lighting::new(&lights, &m, eye).unwrap();
        for i in 0..=60 {
            let t = i as f64 * 0.01;
            let normal = [t.sin(), 0.0, t.cos()];
            let nr = raw(normal.map(|c| c * 4.0));
            let n = normalize(nr);
            let got = lighting.evaluate(Rgb888::BLACK, 255, n, [0; 3]);
            let (want, tol) = reference(
                &lights,
                &m,
                f(bits(eye)),
                Rgb888::BLACK,
                255,
                f(nr),
                [0.0; 3],
            );
            check_channels(
                got,
                lighting.shade(nr, [0; 3]),
                want,
                tol,
                &format!("e = {e}, θ = {t}"),
            );
            // All three channels identical (white light, black base).
            assert_eq!(got[0], got[1]);
            assert_eq!(got[1], got[2]);
        }
    }
}

// ---- the formula ---------------------------------------------------------------------------

fn random_light(rng: &mut Rng) -> Light {
    let color = [rng.f(0.0, 2.0), rng.f(0.0, 2.0), rng.f(0.0, 2.0)].map(|c| c as f32);
    if rng.below(2) == 0 {
        loop {
            let t = [rng.f(-4.0, 4.0), rng.f(-4.0, 4.0), rng.f(-4.0, 4.0)];
            if len(t) > 0.1 {
                return Light::directional(t.map(|c| c as f32), color).unwrap();
            }
        }
    }
    let p = [rng.f(-8.0, 8.0), rng.f(-8.0, 8.0), rng.f(-8.0, 8.0)];
    Light::point(p.map(|c| c as f32), color).unwrap()
}

/// `evaluate` and the rounded colour against the `f64` formula: random lights (directional
/// and point, 0 to 4 of them), materials (every exponent), normals of every length, positions,
/// eyes and specular-map values. Error within `EVALUATE_ERROR + Σ e·S·2^-25/|l + v|` colour units
/// (module docs), the colour the correctly rounded value (or 1 off within that of a tie).
#[test]
fn formula_matches_f64() {
    let mut rng = Rng(0x0bad_cafe_1234_5678);
    let mut worst = 0f64;
    let mut cases = 0;
    let mut saturated_split = 0;
    for i in 0..60_000u32 {
        let amb = [rng.f(0.0, 0.6), rng.f(0.0, 0.6), rng.f(0.0, 0.6)].map(|c| c as f32);
        let mut lights = Lights::<4>::new(Intensity::rgb(amb).unwrap());
        for _ in 0..rng.below(5) {
            lights.push(random_light(&mut rng)).unwrap();
        }
        let base = Rgb888::new(
            rng.below(256) as u8,
            rng.below(256) as u8,
            rng.below(256) as u8,
        );
        let e = (i % 255 + 1) as u8;
        let ks = if rng.below(4) == 0 {
            0.0
        } else {
            rng.f(0.0, 2.0)
        };
        let m = Material::new(base, rng.f(0.0, 1.5) as f32, ks as f32, e).unwrap();
        let eye = [rng.f(-10.0, 10.0), rng.f(-10.0, 10.0), rng.f(-10.0, 10.0)];
        let eye_v = Vec3::from_f32(eye[0] as f32, eye[1] as f32, eye[2] as f32).unwrap();
        let lighting = Lighting::new(&lights, &m, eye_v).unwrap();
        // Normals from 2^-12 to 2^6 in length.
        let scale = (rng.f(-12.0, 6.0)).exp2();
        let dir = [rng.f(-1.0, 1.0), rng.f(-1.0, 1.0), rng.f(-1.0, 1.0)];
        let nr = raw(dir.map(|c| c * scale));
        let pr = raw([rng.f(-4.0, 4.0), rng.f(-4.0, 4.0), rng.f(-4.0, 4.0)]);
        let s = if i % 3 == 0 {
            255
        } else {
            rng.below(256) as u8
        };
        let tex = if i % 2 == 0 {
            m.base()
        } else {
            Rgb888::new(
                rng.below(256) as u8,
                rng.below(256) as u8,
                rng.below(256) as u8,
            )
        };
        let (want, tol) = reference(&lights, &m, f(bits(eye_v)), tex, s, f(nr), f(pr));
        let got = lighting.evaluate(tex, s, normalize(nr), pr);
        let rgb = lighting.light_with(tex, s, nr, pr);
        // The Q8 base: exactly `evaluate` for whole colours, and between the neighbouring
        // whole colours' results for a fraction (the formula is monotone in the base).
        let q8 = [tex.r(), tex.g(), tex.b()].map(|c| u16::from(c) << 8);
        assert_eq!(
            lighting.evaluate_q8(q8, s, normalize(nr), pr),
            got,
            "case {i}"
        );
        let frac = rng.below(256) as u16;
        let lo = [tex.r(), tex.g(), tex.b()].map(|c| c.min(254));
        let hi = lo.map(|c| c + 1);
        let between =
            lighting.evaluate_q8(lo.map(|c| (u16::from(c) << 8) + frac), s, normalize(nr), pr);
        let (a, b) = (
            lighting.evaluate(Rgb888::new(lo[0], lo[1], lo[2]), s, normalize(nr), pr),
            lighting.evaluate(Rgb888::new(hi[0], hi[1], hi[2]), s, normalize(nr), pr),
        );
        for k in 0..3 {
            assert!(
                a[k] <= between[k] && between[k] <= b[k],
                "case {i}: {a:?} {between:?} {b:?}"
            );
        }
        // The split light: the specular part exactly, the white-base diffuse part saturated
        // at twice full white instead of full white.
        let (sd, ss) = lighting.evaluate_split(normalize(nr), pr);
        assert_eq!(
            ss,
            lighting.evaluate(Rgb888::BLACK, 255, normalize(nr), pr),
            "case {i}"
        );
        assert_eq!(
            sd.map(|c| c.min(256 << 16)),
            lighting.evaluate(Rgb888::WHITE, 0, normalize(nr), pr),
            "case {i}"
        );
        assert!(sd.iter().all(|&c| c <= SPLIT_DIFFUSE_MAX), "case {i}");
        saturated_split += sd.iter().any(|&c| c > 256 << 16) as usize;
        if s == 255 && tex == m.base() {
            assert_eq!(lighting.shade(nr, pr), rgb);
        }
        worst = worst.max(check_channels(got, rgb, want, tol, &format!("case {i}")));
        cases += 1;
    }
    println!("formula: {cases} cases, worst error {worst:.5} colour units, {saturated_split} above full white");
    // The random lights exceed full white often enough to exercise the difference.
    assert_eq!(saturated_split, 17_401);
}

/// The error allowance is needed only for an ill-conditioned half vector: with `l` and `v`
/// almost opposite, the fixed-point result still stays within it.
#[test]
fn ill_conditioned_half_vector_stays_within_its_allowance() {
    let lights = Lights::<1>::from_slice(
        [Intensity::ZERO; 3],
        &[Light::directional([0.0, 0.0, 1.0], [1.0; 3]).unwrap()], // l = -z
    )
    .unwrap();
    let m = Material::new(Rgb888::BLACK, 0.0, 1.0, 8).unwrap();
    for k in 1..12 {
        // v at angle 2^-k from +z: |l + v| ≈ 2^-k.
        let a = (-(k as f64)).exp2();
        let eye = Vec3::from_f32((10.0 * a.sin()) as f32, 0.0, (10.0 * a.cos()) as f32).unwrap();
        let lighting = Lighting::new(&lights, &m, eye).unwrap();
        let nr = raw([1.0, 0.0, 0.0]);
        let (want, tol) = reference(
            &lights,
            &m,
            f(bits(eye)),
            Rgb888::BLACK,
            255,
            f(nr),
            [0.0; 3],
        );
        let got = lighting.evaluate(Rgb888::BLACK, 255, normalize(nr), [0; 3]);
        check_channels(
            got,
            lighting.shade(nr, [0; 3]),
            want,
            tol,
            &format!("k = {k}"),
        );
    }
}

/// Zero vectors: a zero normal gives ambient only; an eye at the point and a point light at
/// the point give zero `v` and `l` without panicking.
#[test]
fn zero_vectors_are_handled() {
    let p = Vec3::from_f32(1.0, 2.0, 3.0).unwrap();
    let lights = Lights::<2>::from_slice(
        Intensity::rgb([0.25, 0.5, 0.75]).unwrap(),
        &[
            Light::point([1.0, 2.0, 3.0], [1.0; 3]).unwrap(),
            Light::directional([0.0, -1.0, 0.0], [1.0; 3]).unwrap(),
        ],
    )
    .unwrap();
    let m = Material::new(Rgb888::new(100, 100, 100), 1.0, 1.0, 16).unwrap();
    let lighting = Lighting::new(&lights, &m, p).unwrap();
    assert_eq!(lighting.shade([0; 3], bits(p)), Rgb888::new(25, 50, 75));
    for nr in [[0, 1 << 16, 0], [0, -(1 << 16), 0], [1, 0, 0]] {
        let (want, tol) = reference(&lights, &m, f(bits(p)), m.base(), 255, f(nr), f(bits(p)));
        let got = lighting.evaluate(m.base(), 255, normalize(nr), bits(p));
        check_channels(
            got,
            lighting.shade(nr, bits(p)),
            want,
            tol,
            &format!("{nr:?}"),
        );
    }
    // Positions beyond the limit are clamped, not wrapped.
    let _ = lighting.shade([i32::MIN; 3], [i32::MIN, i32::MAX, 0]);
}

// ---- validation ----------------------------------------------------------------------------

#[test]
fn lights_full_is_an_error() {
    let sun = Light::directional([-1.0, -2.0, -1.0], [1.0; 3]).unwrap();
    let mut lights = Lights::<2>::new([Intensity::ZERO; 3]);
    assert_eq!(lights.push(sun), Ok(()));
    assert_eq!(lights.push(sun), Ok(()));
    assert_eq!(lights.push(sun), Err(LightError::Full));
    assert_eq!(lights.lights().len(), 2);
    assert_eq!(
        Lights::<2>::from_slice([Intensity::ZERO; 3], &[sun; 3]).unwrap_err(),
        LightError::Full
    );
    assert_eq!(
        Lights::<0>::new([Intensity::ZERO; 3]).push(sun),
        Err(LightError::Full)
    );
}

#[test]
fn non_finite_and_out_of_range_inputs_are_rejected() {
    use FloatError::*;
    let fl = LightError::Float;
    assert_eq!(Intensity::from_f32(f32::NAN), Err(NotANumber));
    assert_eq!(Intensity::from_f32(f32::INFINITY), Err(Infinite));
    assert_eq!(Intensity::from_f32(f32::NEG_INFINITY), Err(Infinite));
    assert_eq!(Intensity::from_f32(-1e-3), Err(OutOfRange));
    assert_eq!(Intensity::from_f32(4.001), Err(OutOfRange));
    assert_eq!(Intensity::from_f32(4.0), Ok(Intensity::MAX));
    assert_eq!(Intensity::from_bits((4 << 16) + 1), None);
    assert_eq!(Intensity::rgb([1.0, f32::NAN, 1.0]), Err(NotANumber));

    assert_eq!(
        Light::directional([f32::NAN, 1.0, 0.0], [1.0; 3]),
        Err(fl(NotANumber))
    );
    assert_eq!(
        Light::directional([0.0, f32::INFINITY, 0.0], [1.0; 3]),
        Err(fl(Infinite))
    );
    assert_eq!(
        Light::directional([1e6, 0.0, 0.0], [1.0; 3]),
        Err(fl(OutOfRange))
    );
    assert_eq!(
        Light::directional([0.0, -1.0, 0.0], [1.0, f32::NAN, 1.0]),
        Err(fl(NotANumber))
    );
    assert_eq!(
        Light::directional([0.0, -1.0, 0.0], [1.0, 5.0, 1.0]),
        Err(fl(OutOfRange))
    );
    assert_eq!(
        Light::directional([0.0; 3], [1.0; 3]),
        Err(LightError::ZeroDirection)
    );
    assert_eq!(
        Light::point([0.0, f32::NAN, 0.0], [1.0; 3]),
        Err(fl(NotANumber))
    );
    assert_eq!(
        Light::point([0.0, 0.0, -1e5], [1.0; 3]),
        Err(fl(OutOfRange))
    );
    assert_eq!(
        Light::point_fixed(Vec3::from_bits(0, (1 << 30) + 1, 0), [Intensity::ONE; 3]),
        Err(LightError::PositionOutOfRange)
    );

    let b = Rgb888::WHITE;
    assert_eq!(Material::new(b, f32::NAN, 0.0, 1), Err(fl(NotANumber)));
    assert_eq!(Material::new(b, 1.0, f32::INFINITY, 1), Err(fl(Infinite)));
    assert_eq!(Material::new(b, -0.5, 0.0, 1), Err(fl(OutOfRange)));
    assert_eq!(Material::new(b, 1.0, 1.0, 0), Err(LightError::Exponent));
    assert!(Material::new(b, 1.0, 1.0, 255).is_ok());

    let lights = Lights::<1>::new([Intensity::ZERO; 3]);
    let m = Material::new(b, 1.0, 1.0, 1).unwrap();
    assert_eq!(
        Lighting::new(&lights, &m, Vec3::from_bits(i32::MAX, 0, 0)),
        Err(LightError::PositionOutOfRange)
    );

    let mut nan = Mat4F::IDENTITY;
    nan.0[1][2] = f32::NAN;
    assert_eq!(
        Transforms::new(&nan, &Mat4F::IDENTITY),
        Err(MatrixError::Float(NotANumber))
    );
    assert_eq!(
        Transforms::new(&Mat4F::IDENTITY, &nan),
        Err(MatrixError::Float(NotANumber))
    );
    let mut projective = Mat4F::IDENTITY;
    projective.0[3][2] = -1.0;
    assert_eq!(
        Transforms::new(&projective, &Mat4F::IDENTITY),
        Err(MatrixError::Degenerate)
    );
    let flat = Mat4F::scale([1.0, 0.0, 1.0]).unwrap();
    assert_eq!(
        Transforms::new(&flat, &Mat4F::IDENTITY),
        Err(MatrixError::Degenerate)
    );
}

// ---- vertex normals ------------------------------------------------------------------------

/// The definition in `f64`: the normalised sum of the adjacent triangles' unit normals.
fn reference_normals(pos: &[Vec3], tris: &[[u16; 3]]) -> Vec<[f64; 3]> {
    let mut sum = vec![[0.0; 3]; pos.len()];
    for t in tris {
        let p = t.map(|i| f(bits(pos[i as usize])));
        let n = unit(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        for &i in t {
            sum[i as usize] = add(sum[i as usize], n);
        }
    }
    sum.into_iter().map(unit).collect()
}

fn assert_normals(pos: &[Vec3], tris: &[[u16; 3]]) -> usize {
    let mut out = vec![Vec3::default(); pos.len()];
    vertex_normals(pos, Indices::U16(tris), &mut out).unwrap();
    let wide: Vec<[u32; 3]> = tris.iter().map(|t| t.map(u32::from)).collect();
    let mut out32 = vec![Vec3::default(); pos.len()];
    vertex_normals(pos, Indices::U32(&wide), &mut out32).unwrap();
    assert_eq!(out, out32);
    let mut exact = 0;
    for (i, (got, want)) in out.iter().zip(reference_normals(pos, tris)).enumerate() {
        let want = raw(want);
        let got = bits(*got);
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() <= 1,
                "vertex {i}: {got:?} vs {want:?}"
            );
        }
        exact += usize::from(got == want);
    }
    exact
}

#[test]
fn averaged_normals_of_a_tetrahedron_cube_and_grid() {
    let o = 1 << 16;
    // Regular tetrahedron: every vertex normal is the vertex direction, ±1/sqrt(3).
    let tet = [
        Vec3::from_bits(o, o, o),
        Vec3::from_bits(o, -o, -o),
        Vec3::from_bits(-o, o, -o),
        Vec3::from_bits(-o, -o, o),
    ];
    let tet_t = [[0u16, 2, 3], [0, 3, 1], [0, 1, 2], [1, 3, 2]];
    let mut n = [Vec3::default(); 4];
    vertex_normals(&tet, Indices::U16(&tet_t), &mut n).unwrap();
    let k = 37837; // round(65536 / sqrt(3))
    for (p, n) in tet.iter().zip(n) {
        assert_eq!(bits(n), bits(*p).map(|c| c.signum() * k));
    }
    assert_eq!(assert_normals(&tet, &tet_t), 4);

    // Cube: each face split along a diagonal, so a corner touches 1 or 2 triangles per face.
    let cube: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::from_bits(
                if i & 1 != 0 { o } else { -o },
                if i & 2 != 0 { o } else { -o },
                if i & 4 != 0 { o } else { -o },
            )
        })
        .collect();
    let quads = [
        [0u16, 2, 6, 4],
        [1, 5, 7, 3],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 6, 7, 5],
    ];
    // Turned to face outwards (counter-clockwise seen from outside), keeping the first corner.
    let mut cube_t: Vec<[u16; 3]> = Vec::new();
    for q in quads {
        let p = q.map(|i| f(bits(cube[i as usize])));
        let outward = dot(cross(sub(p[1], p[0]), sub(p[2], p[0])), p[0]) > 0.0;
        let q = if outward { q } else { [q[0], q[3], q[2], q[1]] };
        cube_t.push([q[0], q[1], q[2]]);
        cube_t.push([q[0], q[2], q[3]]);
    }
    for t in &cube_t {
        let p = t.map(|i| f(bits(cube[i as usize])));
        let c = add(add(p[0], p[1]), p[2]);
        assert!(
            dot(cross(sub(p[1], p[0]), sub(p[2], p[0])), c) > 0.0,
            "{t:?}"
        );
    }
    let exact = assert_normals(&cube, &cube_t);
    // Corner 0 touches two triangles of each of its three faces: (-1, -1, -1)/sqrt(3).
    let mut n = vec![Vec3::default(); 8];
    vertex_normals(&cube, Indices::U16(&cube_t), &mut n).unwrap();
    assert_eq!(bits(n[0]), [-k, -k, -k]);
    println!("cube: {exact} of 8 normals exactly the rounded f64 value");

    // A flat 6x6 grid in the xz-plane facing +y: every normal exactly +y.
    let grid: Vec<Vec3> = (0..36)
        .map(|i| Vec3::from_bits((i % 6) * o, 0, (i / 6) * o))
        .collect();
    let mut grid_t = Vec::new();
    for z in 0..5u16 {
        for x in 0..5u16 {
            let (a, b, c, d) = (
                z * 6 + x,
                z * 6 + x + 1,
                (z + 1) * 6 + x,
                (z + 1) * 6 + x + 1,
            );
            grid_t.push([a, c, b]);
            grid_t.push([b, c, d]);
        }
    }
    let mut n = vec![Vec3::default(); 36];
    vertex_normals(&grid, Indices::U16(&grid_t), &mut n).unwrap();
    assert!(n.iter().all(|n| bits(*n) == [0, o, 0]), "{n:?}");
    // The same grid as a height field: within one raw unit of f64.
    let bumpy: Vec<Vec3> = grid
        .iter()
        .enumerate()
        .map(|(i, p)| {
            Vec3::from_bits(
                p.x.to_bits(),
                ((i * 7919) % 13) as i32 * 5000,
                p.z.to_bits(),
            )
        })
        .collect();
    let exact = assert_normals(&bumpy, &grid_t);
    println!("height field: {exact} of 36 normals exactly the rounded f64 value");
}

#[test]
fn vertex_normals_errors_and_unused_vertices() {
    let o = 1 << 16;
    let pos = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(o, 0, 0),
        Vec3::from_bits(0, o, 0),
        Vec3::from_bits(5, 5, 5), // used by no triangle
    ];
    let mut out = [Vec3::default(); 4];
    vertex_normals(&pos, Indices::U16(&[[0, 1, 2]]), &mut out).unwrap();
    assert_eq!(bits(out[0]), [0, 0, o]);
    assert_eq!(bits(out[3]), [0, 0, 0]);
    let mut short = [Vec3::default(); 3];
    assert_eq!(
        vertex_normals(&pos, Indices::U16(&[[0, 1, 2]]), &mut short),
        Err(NormalsError::LengthMismatch {
            positions: 4,
            normals: 3
        })
    );
    assert_eq!(
        vertex_normals(&pos, Indices::U32(&[[0, 1, 2], [0, 1, 4]]), &mut out),
        Err(NormalsError::IndexOutOfRange {
            triangle: 1,
            index: 4
        })
    );
    // A degenerate triangle adds nothing.
    vertex_normals(&pos, Indices::U16(&[[0, 1, 2], [0, 0, 1]]), &mut out).unwrap();
    assert_eq!(bits(out[1]), [0, 0, o]);
}

/// A `static` computed at compile time equals the run-time result.
#[test]
fn vertex_normals_in_const_context() {
    const O: i32 = 1 << 16;
    static POS: [Vec3; 4] = [
        Vec3::from_bits(0, 0, 0),
        Vec3::from_bits(O, 0, 0),
        Vec3::from_bits(0, O, 0),
        Vec3::from_bits(0, 0, O),
    ];
    static TRI: [[u16; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    static NORMALS: [Vec3; 4] = {
        let mut n = [Vec3::from_bits(0, 0, 0); 4];
        match vertex_normals(&POS, Indices::U16(&TRI), &mut n) {
            Ok(()) => n,
            Err(_) => panic!("bad mesh"),
        }
    };
    let mut run = [Vec3::default(); 4];
    vertex_normals(&POS, Indices::U16(&TRI), &mut run).unwrap();
    assert_eq!(NORMALS, run);
    assert_eq!(assert_normals(&POS, &TRI), 4);
}

// ---- matrices ------------------------------------------------------------------------------

/// Normals through a non-uniform scale and a rotation follow the inverse transpose.
#[test]
fn normal_matrix_is_the_inverse_transpose() {
    let model = Mat4F::rotation_y(0.7)
        .unwrap()
        .mul(&Mat4F::scale([2.0, 0.5, 1.0]).unwrap())
        .mul(&Mat4F::rotation_x(-0.3).unwrap());
    let t = Transforms::new(&model, &Mat4F::IDENTITY).unwrap();
    // The inverse transpose in f64, from the f32 entries.
    let a: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| model.0[i][j] as f64).collect())
        .collect();
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let mut rng = Rng(77);
    for _ in 0..1000 {
        let n = [rng.f(-1.0, 1.0), rng.f(-1.0, 1.0), rng.f(-1.0, 1.0)];
        let want = unit([0, 1, 2].map(|i| (0..3).map(|j| c(i, j) * n[j]).sum::<f64>()));
        let nr = raw(n);
        let got = t
            .world_normal(Vec3::from_bits(nr[0], nr[1], nr[2]))
            .to_bits();
        // The normal matrix and the input are Q16.16: a direction error of a few 2^-16.
        for k in 0..3 {
            assert!(
                (got[k] as f64 / (1u64 << 30) as f64 - want[k]).abs()
                    < 4e-4 * (1.0 / len(n)).max(1.0),
                "{n:?}"
            );
        }
    }
    // A mirror keeps normals outside: det < 0 flips the cofactors back.
    let mirror =
        Transforms::new(&Mat4F::scale([-1.0, 1.0, 1.0]).unwrap(), &Mat4F::IDENTITY).unwrap();
    assert_eq!(
        mirror
            .world_normal(Vec3::from_bits(1 << 16, 0, 0))
            .to_bits(),
        [-(1 << 30), 0, 0]
    );
}

// ---- shaders in rendered frames ------------------------------------------------------------

fn flat_lights() -> Lights<2> {
    Lights::from_slice(
        Intensity::rgb([0.1, 0.12, 0.14]).unwrap(),
        &[
            Light::directional([0.3, -1.0, -0.6], [0.9, 0.8, 0.7]).unwrap(),
            Light::point([1.0, 3.0, 2.0], [0.5, 0.5, 0.5]).unwrap(),
        ],
    )
    .unwrap()
}

/// A flat-lit triangle is one colour, the colour of the `f64` formula at its centroid with the
/// exact face normal (within the allowance, so at most 1 LSB off), in Rgb888 and Rgb565.
#[test]
fn flat_lit_triangle_is_uniformly_one_colour() {
    static POS: [Vec3; 3] = [
        Vec3::from_bits(-(1 << 16), -(1 << 16), 0),
        Vec3::from_bits(1 << 16, -(1 << 15), -(1 << 15)),
        Vec3::from_bits(0, 1 << 16, 1 << 14),
    ];
    static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let eye = [0.0f32, 0.5, 3.0];
    let transforms = Transforms::new(&Mat4F::IDENTITY, &camera(eye, [0.0; 3], 96, 80)).unwrap();
    let lights = flat_lights();
    let m = Material::new(Rgb888::new(200, 150, 90), 0.9, 0.6, 16).unwrap();
    let eye_v = Vec3::from_f32(eye[0], eye[1], eye[2]).unwrap();
    let lighting = Lighting::new(&lights, &m, eye_v).unwrap();
    let vs = FlatLitVs { transforms };
    let fs = FlatLitFs::new(lighting);
    let (fb, stats) = render(96, 80, &mesh, &vs, &fs, CullMode::Back);
    let colours: BTreeSet<[u8; 3]> = fb
        .pixels()
        .iter()
        .filter(|c| **c != Rgb888::BLACK)
        .map(|c| channels(*c))
        .collect();
    assert_eq!(colours.len(), 1, "{colours:?}");
    assert_eq!(
        stats.fragments_passed as usize,
        fb.pixels().iter().filter(|c| **c != Rgb888::BLACK).count()
    );
    assert_eq!(stats.fragments_passed, 795, "{stats:?}");
    let got = *colours.iter().next().unwrap();
    let p: Vec<[f64; 3]> = POS.iter().map(|v| f(bits(*v))).collect();
    let normal = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let centre = add(add(p[0], p[1]), p[2]).map(|c| c / 3.0);
    let (want, tol) = reference(&lights, &m, f(bits(eye_v)), m.base(), 255, normal, centre);
    let pos_raw = [bits(POS[0]), bits(POS[1]), bits(POS[2])];
    assert_eq!(got, channels(fs.face_color(&pos_raw)));
    for k in 0..3 {
        let rounded = (want[k] + 0.5).floor() as i32;
        assert!((got[k] as i32 - rounded).abs() <= 1, "{got:?} vs {want:?}");
        if ((want[k] - want[k].floor()) - 0.5).abs() > tol[k] + 1.0 / 65536.0 {
            assert_eq!(got[k] as i32, rounded, "{got:?} vs {want:?}");
        }
    }
    // Rgb565 through the table shader: one colour too, the conversion of the Rgb888 one.
    let fs565 = FlatLitFs {
        lighting,
        inner: GouraudRgb565Fs,
    };
    let vp = Viewport::new(96, 80, SubPixelBits::DEFAULT).unwrap();
    let mut color = vec![Rgb565::BLACK; 96 * 80];
    let mut depth = vec![0u16; 96 * 80];
    let mut r =
        Renderer::<Rgb565, Depth16>::new(vp, Size::new(96, 16), &mut color, &mut depth).unwrap();
    let mut fb565 = FrameBuffer::<Rgb565>::new(96, 80);
    r.render(&mut fb565, |tile| {
        tile.draw(&mesh, &vs, &fs565, &RenderState::default())
    })
    .unwrap();
    let c565: BTreeSet<u16> = fb565
        .pixels()
        .iter()
        .filter(|c| **c != Rgb565::BLACK)
        .map(|c| embedded_graphics_core::pixelcolor::raw::RawU16::from(*c).into_inner())
        .collect();
    let want565 = embedded_graphics_core::pixelcolor::raw::RawU16::from(Rgb565::from(Rgb888::new(
        got[0], got[1], got[2],
    )))
    .into_inner();
    assert_eq!(c565, BTreeSet::from([want565]));
}

/// A floor triangle that reaches behind the eye is clipped at the near plane into several
/// pieces; they are coplanar, so with ambient and directional diffuse light (independent of the
/// position) every pixel has the same colour.
#[test]
fn clipped_pieces_of_a_flat_lit_triangle_share_the_colour() {
    static POS: [Vec3; 3] = [
        Vec3::from_bits(-50 << 16, -(1 << 16), 10 << 16),
        Vec3::from_bits(50 << 16, -(1 << 16), 10 << 16),
        Vec3::from_bits(0, -(1 << 16), -50 << 16),
    ];
    static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
    let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
    let transforms = Transforms::new(
        &Mat4F::IDENTITY,
        &camera([0.0; 3], [0.0, -0.3, -1.0], 80, 60),
    )
    .unwrap();
    let lights = Lights::<1>::from_slice(
        Intensity::rgb([0.1; 3]).unwrap(),
        &[Light::directional([0.3, -1.0, 0.2], [1.0; 3]).unwrap()],
    )
    .unwrap();
    let m = Material::new(Rgb888::new(90, 180, 240), 1.0, 0.0, 1).unwrap();
    let lighting = Lighting::new(&lights, &m, Vec3::default()).unwrap();
    let (fb, stats) = render(
        80,
        60,
        &mesh,
        &FlatLitVs { transforms },
        &FlatLitFs::new(lighting),
        CullMode::Back,
    );
    assert_eq!(stats.triangles_clipped, 1);
    assert_eq!(stats.triangles_rasterized, 2, "{stats:?}");
    let colours: BTreeSet<[u8; 3]> = fb
        .pixels()
        .iter()
        .filter(|c| **c != Rgb888::BLACK)
        .map(|c| channels(*c))
        .collect();
    assert_eq!(colours.len(), 1, "{colours:?}");
    let want = lighting.shade([0, 1 << 16, 0], [0; 3]);
    assert_eq!(colours.into_iter().next(), Some(channels(want)));
    assert_eq!(stats.fragments_passed, 3_518, "{stats:?}");
}

/// The Gouraud lit vertex shader's lanes are the formula at the world normal and position of
/// the vertex (through a rotation and a translation), and a mesh without normals is rejected.
#[test]
fn gouraud_lit_vertices_carry_the_formula() {
    let model = Mat4F::translation([0.5, -0.25, 0.0])
        .unwrap()
        .mul(&Mat4F::rotation_y(0.9).unwrap());
    let transforms = Transforms::new(&model, &camera([0.0, 0.0, 3.0], [0.0; 3], 64, 64)).unwrap();
    let lights = flat_lights();
    let m = Material::new(Rgb888::new(220, 120, 60), 1.0, 0.7, 24).unwrap();
    let eye = Vec3::from_f32(0.0, 0.0, 3.0).unwrap();
    let lighting = Lighting::new(&lights, &m, eye).unwrap();
    let vs = GouraudLitVs {
        transforms,
        lighting,
    };
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let p = raw([rng.f(-1.0, 1.0), rng.f(-1.0, 1.0), rng.f(-1.0, 1.0)]);
        let n = raw([rng.f(-1.0, 1.0), rng.f(-1.0, 1.0), rng.f(-1.0, 1.0)]);
        let attrs = VertexAttributes {
            position: Vec3::from_bits(p[0], p[1], p[2]),
            color: None,
            normal: Some(Vec3::from_bits(n[0], n[1], n[2])),
            uv: None,
        };
        let out = vs.shade(&attrs).unwrap();
        let lanes = out.varyings.map(|l| l.to_bits());
        let wp = transforms.world_position(attrs.position).unwrap();
        let wn = transforms.world_normal(attrs.normal.unwrap());
        let c = lighting.light_unit(m.base(), 255, wn, wp);
        assert_eq!(
            lanes,
            [
                (c.r() as i32) << 16,
                (c.g() as i32) << 16,
                (c.b() as i32) << 16
            ]
        );
        // World normal and position in f64 (rotation: the normal turns like the position).
        let pf = model_apply(&model, f(p), 1.0);
        let nf = model_apply(&model, f(n), 0.0);
        let (want, _) = reference(&lights, &m, f(bits(eye)), m.base(), 255, nf, pf);
        for k in 0..3 {
            // Q16.16 matrices and positions: allow 1 LSB beyond rounding.
            assert!(
                (channels(c)[k] as f64 - want[k].min(255.0)).abs() <= 1.5,
                "{c:?} vs {want:?}"
            );
        }
    }
    let sphere = fixel::scenes::sphere_mesh().unwrap();
    let (_, stats) = render(64, 64, &sphere, &vs, &GouraudFs, CullMode::Back);
    assert_eq!(
        stats.triangles_rejected, stats.triangles_in,
        "no normals: every triangle rejected"
    );
    let sphere = sphere
        .with_normals(&fixel::scenes::SPHERE_POSITIONS)
        .unwrap();
    let (fb, stats) = render(64, 64, &sphere, &vs, &GouraudFs, CullMode::Back);
    assert_eq!(stats.triangles_rejected, 0);
    assert_eq!(
        fb.pixels().iter().filter(|c| **c != Rgb888::BLACK).count(),
        1_221
    );
}

fn model_apply(m: &Mat4F, p: [f64; 3], w: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|j| m.0[i][j] as f64 * p[j]).sum::<f64>() + m.0[i][3] as f64 * w)
}

/// A UV sphere of 64 stacks x 64 slices, normals = positions.
const FINE_V: usize = 2 + 63 * 64;
const FINE_T: usize = 2 * 64 + 62 * 64 * 2;
static FINE: fixel::mesh::generate::MeshArrays<FINE_V, FINE_T> = {
    use fixel::mesh::generate::{MeshArrays, Shape, Sphere};
    let fine = Sphere {
        stacks: 64,
        slices: 64,
        ..Sphere::DEFAULT
    };
    match MeshArrays::generate(&Shape::Sphere(fine)) {
        Ok(m) => m,
        Err(_) => panic!("a valid sphere"),
    }
};
static FINE_POS: &[Vec3; FINE_V] = &FINE.positions;
static FINE_IDX: &[[u16; 3]; FINE_T] = &FINE.indices;

/// Phong on a sphere: the brightest pixel of a specular-only render is the pixel whose centre
/// sees the point of the exact sphere where `n·h` is largest (computed by casting a ray
/// through every pixel centre), within one pixel (the tessellation and the interpolation of
/// the normals move the peak by a fraction of a pixel).
#[test]
fn phong_highlight_is_where_n_dot_h_is_largest() {
    let (w, h) = (128u32, 128u32);
    let mesh = Mesh::new(FINE_POS, Indices::U16(FINE_IDX))
        .unwrap()
        .with_normals(FINE_POS)
        .unwrap();
    let eye = [0.0f32, 0.0, 3.0];
    let vp_m = camera(eye, [0.0; 3], w, h);
    let transforms = Transforms::new(&Mat4F::IDENTITY, &vp_m).unwrap();
    let travel = [-1.0f32, -2.0, -1.0];
    let lights = Lights::<1>::from_slice(
        [Intensity::ZERO; 3],
        &[Light::directional(travel, [1.0; 3]).unwrap()],
    )
    .unwrap();
    let m = Material::new(Rgb888::BLACK, 0.0, 0.9, 128).unwrap();
    let eye_v = Vec3::from_f32(eye[0], eye[1], eye[2]).unwrap();
    let lighting = Lighting::new(&lights, &m, eye_v).unwrap();
    let fs = PerspectiveFs::<_, Exact>::new(PhongFs { lighting });
    let (fb, stats) = render(w, h, &mesh, &PhongVs { transforms }, &fs, CullMode::Back);
    assert_eq!(stats.triangles_rejected, 0);

    // The exact sphere, pixel by pixel: ray from the eye through the pixel centre.
    let l = unit(travel.map(|c| -c as f64));
    let eye_f = eye.map(|c| c as f64);
    let tan = (std::f64::consts::FRAC_PI_6).tan();
    let mut best = (f64::MIN, 0u32, 0u32);
    for j in 0..h {
        for i in 0..w {
            let x = ((i as f64 + 0.5) / w as f64 * 2.0 - 1.0) * tan;
            let y = (1.0 - (j as f64 + 0.5) / h as f64 * 2.0) * tan;
            let d = unit([x, y, -1.0]);
            // |eye + t d|² = 1.
            let b = dot(eye_f, d);
            let disc = b * b - (dot(eye_f, eye_f) - 1.0);
            if disc < 0.0 {
                continue;
            }
            let p = add(eye_f, d.map(|c| c * (-b - disc.sqrt())));
            let v = unit(sub(eye_f, p));
            let nh = dot(p, unit(add(l, v)));
            if nh > best.0 {
                best = (nh, i, j);
            }
        }
    }
    let peak = fb.pixels().iter().map(|c| c.r()).max().unwrap();
    let brightest: Vec<(u32, u32)> = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .filter(|&(i, j)| fb.get(i, j).unwrap().r() == peak)
        .collect();
    println!(
        "exact peak at {:?} (n·h = {}), rendered peak {peak} at {brightest:?}",
        (best.1, best.2),
        best.0
    );
    // 255·0.9 = 229.5 at n·h = 1: the exact maximum is within a hair of 1.
    assert!(best.0 > 0.9999);
    assert_eq!((peak, &brightest[..]), (229, &[(74, 42)][..]));
    for &(i, j) in &brightest {
        assert!(
            (i as i64 - best.1 as i64).abs() <= 1 && (j as i64 - best.2 as i64).abs() <= 1,
            "{i} {j} vs {best:?}"
        );
    }
    // Specular only, black base: every lit pixel is grey.
    assert!(fb.pixels().iter().all(|c| c.r() == c.g() && c.g() == c.b()));
}

/// Phong lanes: unit normal in Q16.16, world position, clip `w` last.
#[test]
fn phong_vertex_lanes() {
    let model = Mat4F::translation([0.0, 1.0, 0.0])
        .unwrap()
        .mul(&Mat4F::scale([2.0, 2.0, 2.0]).unwrap());
    let transforms = Transforms::new(&model, &camera([0.0, 0.0, 5.0], [0.0; 3], 32, 32)).unwrap();
    let vs = PhongVs { transforms };
    let attrs = VertexAttributes {
        position: Vec3::from_bits(1 << 16, 0, 0),
        color: None,
        normal: Some(Vec3::from_bits(3 << 16, 0, 0)),
        uv: None,
    };
    let out = vs.shade(&attrs).unwrap();
    let lanes = out.varyings.map(|l| l.to_bits());
    assert_eq!(&lanes[..6], &[1 << 16, 0, 0, 2 << 16, 1 << 16, 0]);
    assert_eq!(lanes[6], out.position.w_scalar().to_bits());
    assert!(vs
        .shade(&VertexAttributes {
            normal: None,
            ..attrs
        })
        .is_none());
    // A world position beyond the position limit is rejected.
    let far = Transforms::new(
        &Mat4F::translation([16000.0, 0.0, 0.0]).unwrap(),
        &Mat4F::IDENTITY,
    )
    .unwrap();
    let big = VertexAttributes {
        position: Vec3::from_bits(1000 << 16, 0, 0),
        ..attrs
    };
    assert!(PhongVs { transforms: far }.shade(&big).is_none());
}

/// The same frame in one full-screen tile and in 24x16 tiles, for all three lit shaders
/// (flat lights each face again in every tile: the colour must not depend on the tile).
#[test]
fn lit_frames_are_tile_invariant() {
    fn frame<const N: usize, VS, FS>(tile: Size, mesh: &Mesh<'_>, vs: &VS, fs: &FS) -> Vec<Rgb888>
    where
        VS: VertexShader<N>,
        FS: FragmentShader<N, Rgb888>,
    {
        let vp = Viewport::new(72, 56, SubPixelBits::DEFAULT).unwrap();
        let mut color = vec![Rgb888::BLACK; 72 * 56];
        let mut depth = vec![0u16; 72 * 56];
        let mut r = Renderer::<Rgb888, Depth16>::new(vp, tile, &mut color, &mut depth).unwrap();
        let mut fb = FrameBuffer::<Rgb888>::new(72, 56);
        let state = RenderState::default();
        r.render(&mut fb, |t| t.draw(mesh, vs, fs, &state)).unwrap();
        fb.pixels().to_vec()
    }
    let sphere = fixel::scenes::sphere_mesh()
        .unwrap()
        .with_normals(&fixel::scenes::SPHERE_POSITIONS)
        .unwrap();
    let model = Mat4F::rotation_y(0.4).unwrap();
    let transforms = Transforms::new(&model, &camera([0.0, 0.3, 2.4], [0.0; 3], 72, 56)).unwrap();
    let m = Material::new(Rgb888::new(200, 60, 40), 1.0, 0.5, 32).unwrap();
    let eye = Vec3::from_f32(0.0, 0.3, 2.4).unwrap();
    let lighting = Lighting::new(&flat_lights(), &m, eye).unwrap();
    let (full, bands) = (Size::new(72, 56), Size::new(24, 16));
    let flat = (FlatLitVs { transforms }, FlatLitFs::new(lighting));
    let a = frame(full, &sphere, &flat.0, &flat.1);
    assert_eq!(a, frame(bands, &sphere, &flat.0, &flat.1));
    let gouraud = GouraudLitVs {
        transforms,
        lighting,
    };
    let b = frame(full, &sphere, &gouraud, &GouraudFs);
    assert_eq!(b, frame(bands, &sphere, &gouraud, &GouraudFs));
    let phong = PerspectiveFs::<_, Exact>::new(PhongFs { lighting });
    let c = frame(full, &sphere, &PhongVs { transforms }, &phong);
    assert_eq!(c, frame(bands, &sphere, &PhongVs { transforms }, &phong));
    // Three different images of the same sphere, each covering the same pixels.
    let covered = |img: &[Rgb888]| img.iter().filter(|c| **c != Rgb888::BLACK).count();
    assert_eq!(covered(&a), 1_521);
    assert_eq!(covered(&a), covered(&b));
    assert_eq!(covered(&a), covered(&c));
    assert!(a != b && b != c && a != c);
}
