//! Textures: wrap modes, nearest and bilinear filtering, formats, construction errors and the
//! per-triangle rebasing, each against the definitions in `fixel::shade::texture`'s module docs
//! (a slow `i64` reference for the sampling rules).

use fixel::math::Scalar;
use fixel::shade::texture::{
    format, rebase_lane, Bilinear, ClampToEdge, MirroredRepeat, Nearest, Repeat, Rgba8, Sampler,
    TexelFormat, Texture, TextureError, Wrap, MAX_SIZE,
};

const P: i64 = 1 << 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Repeat,
    Clamp,
    Mirror,
}
const MODES: [Mode; 3] = [Mode::Repeat, Mode::Clamp, Mode::Mirror];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Filt {
    Nearest,
    Bilinear,
}
const FILTERS: [Filt; 2] = [Filt::Nearest, Filt::Bilinear];

/// The library's sample, with the modes picked at run time (for the tests only).
fn sample<F: TexelFormat>(
    t: &Texture<'_, F>,
    f: Filt,
    mu: Mode,
    mv: Mode,
    u: i32,
    v: i32,
) -> Rgba8 {
    fn with_v<F: TexelFormat, Fi: fixel::shade::texture::Filter, WU: Wrap>(
        t: &Texture<'_, F>,
        mv: Mode,
        u: Scalar,
        v: Scalar,
    ) -> Rgba8 {
        match mv {
            Mode::Repeat => t.sample::<Fi, WU, Repeat>(u, v),
            Mode::Clamp => t.sample::<Fi, WU, ClampToEdge>(u, v),
            Mode::Mirror => t.sample::<Fi, WU, MirroredRepeat>(u, v),
        }
    }
    fn with_u<F: TexelFormat, Fi: fixel::shade::texture::Filter>(
        t: &Texture<'_, F>,
        mu: Mode,
        mv: Mode,
        u: Scalar,
        v: Scalar,
    ) -> Rgba8 {
        match mu {
            Mode::Repeat => with_v::<F, Fi, Repeat>(t, mv, u, v),
            Mode::Clamp => with_v::<F, Fi, ClampToEdge>(t, mv, u, v),
            Mode::Mirror => with_v::<F, Fi, MirroredRepeat>(t, mv, u, v),
        }
    }
    let (u, v) = (Scalar::from_bits(u), Scalar::from_bits(v));
    match f {
        Filt::Nearest => with_u::<F, Nearest>(t, mu, mv, u, v),
        Filt::Bilinear => with_u::<F, Bilinear>(t, mu, mv, u, v),
    }
}

/// Reference wrap of an integer texel index (the module docs' table).
fn wrap_ref(m: Mode, i: i64, n: i64) -> i64 {
    match m {
        Mode::Repeat => i.rem_euclid(n),
        Mode::Clamp => i.clamp(0, n - 1),
        Mode::Mirror => {
            let j = i.rem_euclid(2 * n);
            if j < n {
                j
            } else {
                2 * n - 1 - j
            }
        }
    }
}

/// Reference sample of a texture given as a texel lookup, straight from the definitions.
fn sample_ref(
    texel: &dyn Fn(i64, i64) -> Rgba8,
    (w, h): (i64, i64),
    f: Filt,
    (mu, mv): (Mode, Mode),
    (u, v): (i32, i32),
) -> Rgba8 {
    let (u, v) = (u as i64, v as i64);
    match f {
        Filt::Nearest => texel(
            wrap_ref(mu, (u * w).div_euclid(P), w),
            wrap_ref(mv, (v * h).div_euclid(P), h),
        ),
        Filt::Bilinear => {
            let (pu, pv) = (u * w - P / 2, v * h - P / 2);
            let (i0, j0) = (pu.div_euclid(P), pv.div_euclid(P));
            let a = (pu.rem_euclid(P) + 128) >> 8;
            let b = (pv.rem_euclid(P) + 128) >> 8;
            let taps = [
                (i0, j0, (256 - a) * (256 - b)),
                (i0 + 1, j0, a * (256 - b)),
                (i0, j0 + 1, (256 - a) * b),
                (i0 + 1, j0 + 1, a * b),
            ];
            let mut acc = [0i64; 4];
            for (i, j, wt) in taps {
                let c = texel(wrap_ref(mu, i, w), wrap_ref(mv, j, h));
                for (s, ch) in acc.iter_mut().zip([c.r, c.g, c.b, c.a]) {
                    *s += ch as i64 * wt;
                }
            }
            let ch = |s: i64| ((s + (1 << 15)) >> 16) as u8;
            Rgba8::new(ch(acc[0]), ch(acc[1]), ch(acc[2]), ch(acc[3]))
        }
    }
}

/// xorshift64: deterministic pseudo-random numbers.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn byte(&mut self) -> u8 {
        (self.next() >> 24) as u8
    }
}

/// A `w x h` Rgba8888 texture of pseudo-random texels.
fn random_rgba(w: u32, h: u32, seed: u64) -> Vec<u8> {
    let mut rng = Rng(seed);
    (0..w * h * 4).map(|_| rng.byte()).collect()
}

fn rgba_at(data: &[u8], w: i64) -> impl Fn(i64, i64) -> Rgba8 + '_ {
    move |x, y| {
        let i = ((y * w + x) * 4) as usize;
        Rgba8::new(data[i], data[i + 1], data[i + 2], data[i + 3])
    }
}

/// The raw coordinate of `periods` (a multiple of 2^-16, written exactly).
fn raw(periods: f64) -> i32 {
    let r = periods * 65536.0;
    assert_eq!(r, r.round(), "{periods} is not a multiple of 2^-16");
    r as i32
}

/// -1000.25, 0, 0.999 (raw 65470, the nearest value) and 1000.75 periods, the coordinates the
/// wrap-mode tables below are written for, then 1.25 and -0.25.
fn stated_coordinates() -> [i32; 6] {
    [raw(-1000.25), 0, 65470, raw(1000.75), raw(1.25), raw(-0.25)]
}

#[test]
fn nearest_wrap_modes_at_stated_coordinates() {
    // Texel indices from the definitions: i = floor(u·W), then the wrap mode.
    // W = 4: u·W = -4001, 0, 3.996, 4003, 5, -1.
    // W = 5: u·W = -5001.25, 0, 4.995, 5003.75, 6.25, -1.25 -> floors -5002, 0, 4, 5003, 6, -2.
    // W = 3: floors -3001, 0, 2, 3002, 3, -1.
    let table: [(u32, [[u32; 6]; 3]); 3] = [
        // (W, [repeat, clamp, mirror])
        (
            4,
            [[3, 0, 3, 3, 1, 3], [0, 0, 3, 3, 3, 0], [0, 0, 3, 3, 2, 0]],
        ),
        (
            5,
            [[3, 0, 4, 3, 1, 3], [0, 0, 4, 4, 4, 0], [1, 0, 4, 3, 3, 1]],
        ),
        (
            3,
            [[2, 0, 2, 2, 0, 2], [0, 0, 2, 2, 2, 0], [0, 0, 2, 2, 2, 0]],
        ),
    ];
    for (w, expected) in table {
        // A w x w texture whose texel (x, y) is (x, y, 7, 200): samples name their texel.
        let data: Vec<u8> = (0..w * w)
            .flat_map(|i| [(i % w) as u8, (i / w) as u8, 7, 200])
            .collect();
        let t = Texture::rgba8888(w, w, &data).unwrap();
        for (m, want) in MODES.iter().zip(expected) {
            for (c, want) in stated_coordinates().into_iter().zip(want) {
                let mid = raw(0.5) + 1; // inside texel floor(W/2) on the other axis
                let along_u = sample(&t, Filt::Nearest, *m, Mode::Clamp, c, mid);
                let along_v = sample(&t, Filt::Nearest, Mode::Clamp, *m, mid, c);
                let other = (w / 2) as u8;
                assert_eq!(
                    along_u,
                    Rgba8::new(want as u8, other, 7, 200),
                    "u {m:?} W={w} {c}"
                );
                assert_eq!(
                    along_v,
                    Rgba8::new(other, want as u8, 7, 200),
                    "v {m:?} W={w} {c}"
                );
            }
        }
    }
}

#[test]
fn bilinear_wrap_modes_at_stated_coordinates() {
    // One row of four texels with red 10, 60, 110, 160.
    static ROW: [u8; 4] = [10, 60, 110, 160];
    let t = Texture::gray8(4, 1, &ROW).unwrap();
    // p = u·4 - 1/2: -4001.5, -0.5, 3.496 (fraction 32504/65536, weight 127), 4002.5.
    // Taps (repeat | clamp | mirror): -4002, -4001 -> (2, 3) | (0, 0) | (1, 0);
    // -1, 0 -> (3, 0) | (0, 0) | (0, 0); 3, 4 -> (3, 0) | (3, 3) | (3, 3);
    // 4002, 4003 -> (2, 3) | (3, 3) | (2, 3).
    // Half weights give (c0 + c1 + 1) >> 1; weight 127 of texel 0 against texel 3:
    // (160·129 + 10·127)·256 + 2^15 >> 16 = 86.
    let expected = [
        (Mode::Repeat, [135, 85, 86, 135]),
        (Mode::Clamp, [10, 10, 160, 160]),
        (Mode::Mirror, [35, 10, 160, 135]),
    ];
    for (m, want) in expected {
        for (c, want) in stated_coordinates().into_iter().zip(want) {
            let got = sample(&t, Filt::Bilinear, m, Mode::Repeat, c, 0);
            assert_eq!(got, Rgba8::opaque(want, want, want), "{m:?} {c}");
        }
    }
}

const SIZES: [(u32, u32); 8] = [
    (1, 1),
    (4, 4),
    (3, 5),
    (5, 3),
    (8, 2),
    (7, 1),
    (1, 6),
    (64, 3),
];

#[test]
fn bilinear_at_every_texel_centre_is_the_texel() {
    for (si, (w, h)) in SIZES.into_iter().enumerate() {
        let data = random_rgba(w, h, 0x9E37_79B9 + si as u64);
        let t = Texture::rgba8888(w, h, &data).unwrap();
        let at = rgba_at(&data, w as i64);
        // The raw value nearest to the centre (i + 0.5)/n (exact for powers of two).
        let centre = |i: u32, n: u32| ((2 * i as i64 + 1) * P + n as i64) / (2 * n as i64);
        for mu in MODES {
            for mv in MODES {
                // Whole periods that map a centre to the same texel: any for repeat, even
                // numbers for mirror, none for clamp.
                let shifts = |m: Mode| match m {
                    Mode::Repeat => vec![0, 1, -1, 1000, -1001],
                    Mode::Mirror => vec![0, 2, -2, 1000, -1002],
                    Mode::Clamp => vec![0],
                };
                for y in 0..h {
                    for x in 0..w {
                        for ku in shifts(mu) {
                            for kv in shifts(mv) {
                                let u = (centre(x, w) + ku * P) as i32;
                                let v = (centre(y, h) + kv * P) as i32;
                                let got = sample(&t, Filt::Bilinear, mu, mv, u, v);
                                assert_eq!(
                                    got,
                                    at(x as i64, y as i64),
                                    "{w}x{h} {mu:?} {mv:?} ({x}, {y}) {ku} {kv}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn bilinear_half_way_is_the_rounded_mean() {
    for (w, h) in [(4u32, 4u32), (8, 2), (2, 8)] {
        let data = random_rgba(w, h, 77 + w as u64);
        let t = Texture::rgba8888(w, h, &data).unwrap();
        let at = rgba_at(&data, w as i64);
        let mean2 = |a: Rgba8, b: Rgba8| {
            let m = |p: u8, q: u8| ((p as u32 + q as u32 + 1) >> 1) as u8;
            Rgba8::new(m(a.r, b.r), m(a.g, b.g), m(a.b, b.b), m(a.a, b.a))
        };
        let mean4 = |a: Rgba8, b: Rgba8, c: Rgba8, d: Rgba8| {
            // Weights 2^14 each: (sum·2^14 + 2^15) >> 16 = (sum + 2) >> 2.
            let m = |p: u8, q: u8, r: u8, s: u8| {
                ((p as u32 + q as u32 + r as u32 + s as u32 + 2) >> 2) as u8
            };
            Rgba8::new(
                m(a.r, b.r, c.r, d.r),
                m(a.g, b.g, c.g, d.g),
                m(a.b, b.b, c.b, d.b),
                m(a.a, b.a, c.a, d.a),
            )
        };
        let (wi, hi) = (w as i64, h as i64);
        // Powers of two: the edge (i + 1)/W between texels i and i + 1 is exact.
        let edge = |i: i64, n: i64| ((i + 1) * P / n) as i32;
        let centre = |i: i64, n: i64| ((2 * i + 1) * P / (2 * n)) as i32;
        for y in 0..hi {
            for x in 0..wi {
                let (x1, y1) = ((x + 1) % wi, (y + 1) % hi);
                let horizontal = sample(
                    &t,
                    Filt::Bilinear,
                    Mode::Repeat,
                    Mode::Repeat,
                    edge(x, wi),
                    centre(y, hi),
                );
                assert_eq!(horizontal, mean2(at(x, y), at(x1, y)), "{w}x{h} ({x}, {y})");
                let vertical = sample(
                    &t,
                    Filt::Bilinear,
                    Mode::Repeat,
                    Mode::Repeat,
                    centre(x, wi),
                    edge(y, hi),
                );
                assert_eq!(vertical, mean2(at(x, y), at(x, y1)), "{w}x{h} ({x}, {y})");
                let corner = sample(
                    &t,
                    Filt::Bilinear,
                    Mode::Repeat,
                    Mode::Repeat,
                    edge(x, wi),
                    edge(y, hi),
                );
                let want = mean4(at(x, y), at(x1, y), at(x, y1), at(x1, y1));
                assert_eq!(corner, want, "{w}x{h} ({x}, {y})");
            }
        }
    }
}

/// Raw coordinates for sweeps: dense near 0 and 1 period, near ±1000 periods, and the ends of
/// `i32`.
fn sweep() -> Vec<i32> {
    let mut c: Vec<i32> = (-140_000..280_000).step_by(997).collect();
    for base in [-1000 * P, 1000 * P, 1 << 30, -(1 << 30)] {
        c.extend((-70_000..70_000).step_by(4099).map(|d| (base + d) as i32));
    }
    for d in 0..40 {
        c.push(i32::MIN + d);
        c.push(i32::MAX - d);
        c.push(P as i32 - 20 + d);
        c.push(-20 + d);
        c.push(2 * P as i32 - 20 + d);
    }
    c
}

#[test]
fn constant_texture_is_exact_under_bilinear_everywhere() {
    let k = [13u8, 200, 77, 129];
    let coords = sweep();
    for (w, h) in [(1u32, 1u32), (3, 5), (4, 4), (4096, 1), (1, 4096)] {
        let data: Vec<u8> = (0..w * h).flat_map(|_| k).collect();
        let t = Texture::rgba8888(w, h, &data).unwrap();
        for mu in MODES {
            for mv in MODES {
                for (n, &u) in coords.iter().enumerate() {
                    // Every u against a rotating handful of v (all pairs would be slow).
                    for &v in coords.iter().skip(n % 97).step_by(97) {
                        for f in FILTERS {
                            let got = sample(&t, f, mu, mv, u, v);
                            assert_eq!(got, Rgba8::new(k[0], k[1], k[2], k[3]), "{w}x{h} {u} {v}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn every_size_agrees_with_the_reference() {
    let coords = sweep();
    for (si, (w, h)) in SIZES
        .into_iter()
        .chain([(4096, 2), (2, 4096), (4095, 1), (255, 3)])
        .enumerate()
    {
        let data = random_rgba(w, h, 0xDEAD_BEEF ^ si as u64);
        let t = Texture::rgba8888(w, h, &data).unwrap();
        let at = rgba_at(&data, w as i64);
        for mu in MODES {
            for mv in MODES {
                for f in FILTERS {
                    for (n, &u) in coords.iter().enumerate() {
                        for &v in coords.iter().skip(n % 53).step_by(53) {
                            let got = sample(&t, f, mu, mv, u, v);
                            let want = sample_ref(&at, (w as i64, h as i64), f, (mu, mv), (u, v));
                            assert_eq!(got, want, "{w}x{h} {f:?} {mu:?} {mv:?} {u} {v}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn extreme_coordinates_match_the_reference_and_do_not_panic() {
    let extremes = [
        i32::MIN,
        i32::MIN + 1,
        i32::MIN + (1 << 15),
        -(1 << 30),
        -65537,
        -65536,
        -32769,
        -32768,
        -1,
        0,
        1,
        32767,
        32768,
        65535,
        65536,
        65537,
        131071,
        131072,
        1 << 30,
        i32::MAX - (1 << 15),
        i32::MAX - 1,
        i32::MAX,
    ];
    for (w, h) in [(1u32, 1u32), (3, 5), (4096, 1), (1, 4096), (2, 2)] {
        let data = random_rgba(w, h, 5 + w as u64);
        let t = Texture::rgba8888(w, h, &data).unwrap();
        let at = rgba_at(&data, w as i64);
        for mu in MODES {
            for mv in MODES {
                for f in FILTERS {
                    for u in extremes {
                        for v in extremes {
                            let got = sample(&t, f, mu, mv, u, v);
                            let want = sample_ref(&at, (w as i64, h as i64), f, (mu, mv), (u, v));
                            assert_eq!(got, want, "{w}x{h} {f:?} {mu:?} {mv:?} {u} {v}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn largest_texture_is_accepted_and_sampled() {
    let data: Vec<u8> = (0..4096u32 * 4096).map(|i| (i % 251) as u8).collect();
    let t = Texture::gray8(MAX_SIZE, MAX_SIZE, &data).unwrap();
    assert_eq!((t.width(), t.height()), (4096, 4096));
    // Texel (4095, 4095) is the last: index 2^24 - 1.
    let last = ((4096u32 * 4096 - 1) % 251) as u8;
    let top = Scalar::from_bits(i32::MAX);
    assert_eq!(
        t.nearest::<ClampToEdge, ClampToEdge>(top, top),
        Rgba8::opaque(last, last, last)
    );
    assert_eq!(
        t.bilinear::<ClampToEdge, ClampToEdge>(top, top),
        Rgba8::opaque(last, last, last)
    );
    // Repeat at -2^-16 periods: u·W = -1/16, texel 4095 of row 4095.
    let m = Scalar::from_bits(-1);
    assert_eq!(
        t.nearest::<Repeat, Repeat>(m, m),
        Rgba8::opaque(last, last, last)
    );
    assert_eq!(t.texel(4095, 4095), Some(Rgba8::opaque(last, last, last)));
    assert_eq!(t.texel(4096, 0), None);
    assert_eq!(t.texel(0, 4096), None);
}

#[test]
fn formats_decode_known_texels() {
    // Rgb565: pure channels, and r = 15, g = 32, b = 16 widened as round(c·255/max).
    static RGB565: [u16; 5] = [0xF800, 0x07E0, 0x001F, 0x7C10, 0xFFFF];
    let t = Texture::rgb565(5, 1, &RGB565).unwrap();
    let want = [
        Rgba8::opaque(255, 0, 0),
        Rgba8::opaque(0, 255, 0),
        Rgba8::opaque(0, 0, 255),
        Rgba8::opaque(123, 130, 132),
        Rgba8::opaque(255, 255, 255),
    ];
    for (x, w) in want.into_iter().enumerate() {
        assert_eq!(t.texel(x as u32, 0), Some(w), "rgb565 {x}");
    }

    static RGB888: [u8; 6] = [1, 2, 3, 250, 251, 252];
    let t = Texture::rgb888(1, 2, &RGB888).unwrap();
    assert_eq!(t.texel(0, 0), Some(Rgba8::opaque(1, 2, 3)));
    assert_eq!(t.texel(0, 1), Some(Rgba8::opaque(250, 251, 252)));

    static GRAY: [u8; 3] = [0, 77, 255];
    let t = Texture::gray8(3, 1, &GRAY).unwrap();
    assert_eq!(t.texel(1, 0), Some(Rgba8::opaque(77, 77, 77)));
    assert_eq!(t.texel(2, 0), Some(Rgba8::opaque(255, 255, 255)));

    static PALETTE: [[u8; 4]; 3] = [[0, 0, 0, 0], [10, 20, 30, 40], [255, 128, 0, 255]];
    static INDICES: [u8; 4] = [2, 0, 1, 2];
    let t = Texture::palette8(2, 2, &INDICES, &PALETTE).unwrap();
    assert_eq!(t.texel(0, 0), Some(Rgba8::new(255, 128, 0, 255)));
    assert_eq!(t.texel(1, 0), Some(Rgba8::new(0, 0, 0, 0)));
    assert_eq!(t.texel(0, 1), Some(Rgba8::new(10, 20, 30, 40)));
    assert_eq!(t.palette().len(), 3);

    static RGBA: [u8; 8] = [10, 20, 30, 40, 250, 0, 5, 255];
    let t = Texture::rgba8888(2, 1, &RGBA).unwrap();
    assert_eq!(t.texel(0, 0), Some(Rgba8::new(10, 20, 30, 40)));
    assert_eq!(t.texel(1, 0), Some(Rgba8::new(250, 0, 5, 255)));

    // Argb4444: nibbles widened by ·17.
    static ARGB: [u16; 3] = [0xF00F, 0x8A5C, 0x0000];
    let t = Texture::argb4444(3, 1, &ARGB).unwrap();
    assert_eq!(t.texel(0, 0), Some(Rgba8::new(0, 0, 255, 255)));
    assert_eq!(t.texel(1, 0), Some(Rgba8::new(170, 85, 204, 136)));
    assert_eq!(t.texel(2, 0), Some(Rgba8::new(0, 0, 0, 0)));
}

#[test]
fn alpha_is_filtered_only_for_formats_with_alpha() {
    // Half-way between an opaque and a transparent texel.
    static ARGB: [u16; 2] = [0xFFFF, 0x0FFF];
    let t = Texture::argb4444(2, 1, &ARGB).unwrap();
    let half = Scalar::from_num(0.5);
    assert_eq!(
        t.bilinear::<ClampToEdge, ClampToEdge>(half, half),
        Rgba8::new(255, 255, 255, 128)
    );
    static GRAY: [u8; 2] = [0, 255];
    let t = Texture::gray8(2, 1, &GRAY).unwrap();
    assert_eq!(
        t.bilinear::<ClampToEdge, ClampToEdge>(half, half),
        Rgba8::opaque(128, 128, 128)
    );
}

#[test]
fn rgb565_round_trips_through_rgba8_like_embedded_graphics() {
    use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565, Rgb888, RgbColor};
    let all: Vec<u16> = (0..=u16::MAX).collect();
    let t = Texture::rgb565(256, 256, &all).unwrap();
    for raw in 0..=u16::MAX {
        let (x, y) = ((raw % 256) as u32, (raw / 256) as u32);
        let got = t.texel(x, y).unwrap();
        let eg = Rgb888::from(Rgb565::from(
            embedded_graphics_core::pixelcolor::raw::RawU16::new(raw),
        ));
        assert_eq!(
            (got.r, got.g, got.b, got.a),
            (eg.r(), eg.g(), eg.b(), 255),
            "{raw:#06x}"
        );
        assert_eq!(Rgb565::from(got).into_storage(), raw, "{raw:#06x}");
        // The direct path gives the same colour at the texel's centre.
        let c = |i: u32| Scalar::from_bits(((2 * i + 1) << 15) as i32 / 256);
        assert_eq!(
            t.nearest_rgb565::<Repeat, Repeat>(c(x), c(y))
                .into_storage(),
            raw,
            "{raw:#06x}"
        );
    }
}

#[test]
fn bad_sizes_lengths_and_palettes_are_errors() {
    let size = |width, height| TextureError::Size { width, height };
    let data = [0u8; 16];
    let words = [0u16; 16];
    for (w, h) in [
        (0, 1),
        (1, 0),
        (0, 0),
        (4097, 1),
        (1, 4097),
        (u32::MAX, u32::MAX),
    ] {
        assert_eq!(Texture::gray8(w, h, &data).unwrap_err(), size(w, h));
        assert_eq!(Texture::rgb565(w, h, &words).unwrap_err(), size(w, h));
        assert_eq!(Texture::rgba8888(w, h, &data).unwrap_err(), size(w, h));
        assert_eq!(
            Texture::palette8(w, h, &data, &[[0; 4]]).unwrap_err(),
            size(w, h)
        );
    }
    let len = |expected, actual| TextureError::Length { expected, actual };
    assert_eq!(Texture::gray8(4, 2, &data[..7]).unwrap_err(), len(8, 7));
    assert_eq!(Texture::gray8(4, 2, &data[..9]).unwrap_err(), len(8, 9));
    assert_eq!(Texture::rgb888(2, 2, &data).unwrap_err(), len(12, 16));
    assert_eq!(
        Texture::rgba8888(2, 2, &data[..15]).unwrap_err(),
        len(16, 15)
    );
    assert_eq!(
        Texture::rgb565(4, 4, &words[..15]).unwrap_err(),
        len(16, 15)
    );
    assert_eq!(Texture::argb4444(1, 1, &words).unwrap_err(), len(1, 16));
    assert_eq!(
        Texture::gray8(4096, 4096, &data).unwrap_err(),
        len(1 << 24, 16)
    );
    assert!(Texture::rgb888(2, 2, &data[..12]).is_ok());
    assert!(Texture::gray8(4096, 1, &[0; 4096]).is_ok());

    let big = [[0u8; 4]; 257];
    assert_eq!(
        Texture::palette8(2, 2, &data[..4], &[]).unwrap_err(),
        TextureError::PaletteLength { len: 0 }
    );
    assert_eq!(
        Texture::palette8(2, 2, &data[..4], &big).unwrap_err(),
        TextureError::PaletteLength { len: 257 }
    );
    assert!(Texture::palette8(2, 2, &[255, 0, 1, 2], &big[..256]).is_ok());
    assert_eq!(
        Texture::palette8(2, 2, &[0, 1, 2, 3], &big[..3]).unwrap_err(),
        TextureError::IndexOutOfPalette { texel: 3, index: 3 }
    );
}

/// Construction in a `static` is checked at compile time.
static CHECKED: Texture<'static, format::Gray8> = match Texture::gray8(2, 1, &[10, 20]) {
    Ok(t) => t,
    Err(_) => panic!("bad texture"),
};

#[test]
fn static_texture_is_usable() {
    assert_eq!(CHECKED.texel(1, 0), Some(Rgba8::opaque(20, 20, 20)));
}

/// Every point a rasterizer lane could hold between the three vertices, as the rasterizer forms
/// it: vertex 0's value plus terms in the differences (`fixel::pipeline::raster`), here with weights
/// `α, β` in 1/256.
fn interpolated(c: [i32; 3]) -> Vec<i32> {
    let mut out = Vec::new();
    for a in (0..=256i64).step_by(32) {
        for b in (0..=256 - a).step_by(32) {
            let d1 = c[1] as i64 - c[0] as i64;
            let d2 = c[2] as i64 - c[0] as i64;
            out.push((c[0] as i64 + ((d1 * a + d2 * b) >> 8)) as i32);
        }
    }
    out
}

fn check_rebase<W: Wrap>(c: [i32; 3], period: i64, t: &Texture<'_, format::Rgba8888>) {
    let mut r = c;
    W::rebase(&mut r);
    let shift = r[0] as i64 - c[0] as i64;
    for i in 0..3 {
        assert_eq!(r[i] as i64 - c[i] as i64, shift, "{c:?}: one shift for all");
    }
    assert_eq!(shift % period, 0, "{c:?}: whole periods");
    let lo = *r.iter().min().unwrap() as i64;
    let hi = *r.iter().max().unwrap() as i64;
    if hi - lo + period <= 1 << 30 {
        assert!((0..period).contains(&lo), "{c:?} -> {r:?}");
    }
    assert!(hi <= 1 << 30 || r == c, "{c:?} -> {r:?}");
    for (a, b) in interpolated(c).into_iter().zip(interpolated(r)) {
        for v in [0, 19_661, -77_777] {
            assert_eq!(
                t.nearest::<W, Repeat>(Scalar::from_bits(a), Scalar::from_bits(v)),
                t.nearest::<W, Repeat>(Scalar::from_bits(b), Scalar::from_bits(v)),
                "{c:?} -> {r:?}: {a} {b}"
            );
            assert_eq!(
                t.bilinear::<W, Repeat>(Scalar::from_bits(a), Scalar::from_bits(v)),
                t.bilinear::<W, Repeat>(Scalar::from_bits(b), Scalar::from_bits(v)),
                "{c:?} -> {r:?}: {a} {b}"
            );
        }
    }
}

#[test]
fn rebasing_keeps_every_sample() {
    let data = random_rgba(5, 3, 31337);
    let t = Texture::rgba8888(5, 3, &data).unwrap();
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let lim = 1i64 << 30;
    for n in 0..4000 {
        // Small triangles far away, and triangles of any size within the varying limit.
        let c: [i32; 3] = if n % 2 == 0 {
            let base = (rng.next() % (2 * lim as u64 - (1 << 20))) as i64 - lim;
            [0, 1, 2].map(|_| (base + (rng.next() % (1 << 20)) as i64) as i32)
        } else {
            [0, 1, 2].map(|_| ((rng.next() % (2 * lim as u64 + 1)) as i64 - lim) as i32)
        };
        check_rebase::<Repeat>(c, P, &t);
        check_rebase::<MirroredRepeat>(c, 2 * P, &t);
        let mut k = c;
        ClampToEdge::rebase(&mut k);
        assert_eq!(k, c, "clamp leaves coordinates alone");
    }
    // Written-out cases.
    let mut c = [raw(-1000.25), raw(-999.5), raw(-1000.0)];
    Repeat::rebase(&mut c);
    assert_eq!(c, [raw(0.75), raw(1.5), raw(1.0)]);
    let mut c = [raw(-1000.25), raw(-999.5), raw(-1000.0)];
    MirroredRepeat::rebase(&mut c);
    assert_eq!(c, [raw(1.75), raw(2.5), raw(2.0)]);
    let mut c = [raw(1000.75), raw(1001.0), raw(1002.5)];
    MirroredRepeat::rebase(&mut c);
    assert_eq!(c, [raw(0.75), raw(1.0), raw(2.5)]);
    // Extremes: no panic; a span too large for the limit after rebasing is left alone.
    for c in [
        [i32::MIN, i32::MAX, 0],
        [i32::MIN, i32::MIN, i32::MIN],
        [i32::MAX, i32::MAX, i32::MAX],
        [-(1 << 30), 1 << 30, 0],
    ] {
        check_rebase::<Repeat>(c, P, &t);
        check_rebase::<MirroredRepeat>(c, 2 * P, &t);
    }
    let mut c = [i32::MIN, i32::MAX, 0];
    Repeat::rebase(&mut c);
    assert_eq!(c, [i32::MIN, i32::MAX, 0]);
    let mut c = [i32::MIN; 3];
    Repeat::rebase(&mut c);
    assert_eq!(c, [0; 3]);
    let mut c = [i32::MAX; 3];
    MirroredRepeat::rebase(&mut c);
    assert_eq!(c, [i32::MAX & 0x1_FFFF; 3]);
}

#[test]
fn sampler_rebases_only_its_lanes() {
    let s = Sampler::<Bilinear, Repeat, MirroredRepeat>::new();
    let mut lanes = [
        [raw(5.5), raw(-7.0), raw(9.25)],
        [raw(6.0), raw(-7.5), raw(9.5)],
        [raw(5.75), raw(-6.0), raw(9.0)],
    ];
    s.rebase(&mut lanes, 0, 2);
    assert_eq!(lanes.map(|l| l[0]), [raw(0.5), raw(1.0), raw(0.75)]);
    assert_eq!(lanes.map(|l| l[1]), [raw(-7.0), raw(-7.5), raw(-6.0)]);
    assert_eq!(lanes.map(|l| l[2]), [raw(1.25), raw(1.5), raw(1.0)]);
    let before = lanes;
    rebase_lane::<Repeat, 3>(&mut lanes, 3); // past the end: ignored
    assert_eq!(lanes, before);
}

mod pipeline {
    //! Rebasing in the pipeline's `prepare` hook renders the same image as not rebasing, and
    //! the same as a mesh whose coordinates were small to begin with.

    use super::{random_rgba, raw};
    use embedded_graphics_core::geometry::Size;
    use embedded_graphics_core::pixelcolor::Rgb565;
    use fixel::host::FrameBuffer;
    use fixel::math::{Mat4, Mat4F, Scalar, Vec3};
    use fixel::mesh::{Indices, Mesh, VertexAttributes};
    use fixel::pipeline::ClipVertex;
    use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
    use fixel::prelude::*;
    use fixel::shade::texture::{format, Bilinear, MirroredRepeat, Repeat, Sampler, Texture};

    struct UvVs(Mat4);
    impl VertexShader<2> for UvVs {
        fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<2>> {
            Some(ClipVertex {
                position: self.0.transform_clip(v.position)?,
                varyings: v.uv?,
            })
        }
    }

    struct TexFs<'a, const REBASE: bool>(Texture<'a, format::Rgba8888>);
    type S = Sampler<Bilinear, Repeat, MirroredRepeat>;
    impl<const REBASE: bool> FragmentShader<2, Rgb565> for TexFs<'_, REBASE> {
        const MAY_DISCARD: bool = false;
        const PREPARES: bool = REBASE;
        fn prepare(&self, lanes: &mut [[i32; 2]; 3]) {
            S::new().rebase(lanes, 0, 1);
        }
        fn shade(&self, v: &[Scalar; 2]) -> Option<Rgb565> {
            Some(S::new().sample(&self.0, v[0], v[1]).into())
        }
    }

    fn render<const REBASE: bool>(
        u0: f64,
        v0: f64,
        tex: Texture<'_, format::Rgba8888>,
    ) -> Vec<Rgb565> {
        let pos =
            [(-1, -1), (1, -1), (1, 1), (-1, 1)].map(|(x, y)| Vec3::from_bits(x << 16, y << 16, 0));
        // 3 periods across, 2 down, starting far from the origin.
        let uv = [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)].map(|(du, dv)| {
            [
                Scalar::from_bits(raw(u0 + du)),
                Scalar::from_bits(raw(v0 + dv)),
            ]
        });
        let tris = [[0u16, 1, 2], [0, 2, 3]];
        let mesh = Mesh::new(&pos, Indices::U16(&tris))
            .unwrap()
            .with_uvs(&uv)
            .unwrap();
        let vp = Viewport::new(64, 48, SubPixelBits::DEFAULT).unwrap();
        let mut color = [Rgb565::default(); 64 * 48];
        let mut depth = [0u16; 64 * 48];
        let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(64, 48), &mut color, &mut depth)
            .unwrap();
        let mut fb = FrameBuffer::<Rgb565>::new(64, 48);
        let vs = UvVs(Mat4F::IDENTITY.to_fixed().unwrap());
        r.render(&mut fb, |t| {
            t.draw(&mesh, &vs, &TexFs::<REBASE>(tex), &RenderState::default())
        })
        .unwrap();
        assert_eq!(r.stats().fragments_passed, 64 * 48);
        fb.pixels().to_vec()
    }

    #[test]
    fn rebasing_in_prepare_renders_the_same_image() {
        let data = random_rgba(5, 3, 4242);
        let tex = Texture::rgba8888(5, 3, &data).unwrap();
        // Repeat rebases u = -2000.75 to 0.25; mirror rebases v = 1001.25 by 1000 to 1.25.
        let small = render::<false>(0.25, 1.25, tex);
        assert_eq!(render::<false>(-2000.75, 1001.25, tex), small);
        assert_eq!(render::<true>(-2000.75, 1001.25, tex), small);
        let distinct: std::collections::HashSet<u16> = small
            .iter()
            .map(|c| embedded_graphics_core::pixelcolor::IntoStorage::into_storage(*c))
            .collect();
        assert!(
            distinct.len() > 100,
            "the image is textured ({} colours)",
            distinct.len()
        );
    }
}

/// `bilinear_q8` (Repeat on both axes) with the modes picked at run time.
fn sample_q8<F: TexelFormat>(t: &Texture<'_, F>, mu: Mode, mv: Mode, u: i32, v: i32) -> [u16; 4] {
    fn with_v<F: TexelFormat, WU: Wrap>(
        t: &Texture<'_, F>,
        mv: Mode,
        u: Scalar,
        v: Scalar,
    ) -> [u16; 4] {
        match mv {
            Mode::Repeat => t.bilinear_q8::<WU, Repeat>(u, v),
            Mode::Clamp => t.bilinear_q8::<WU, ClampToEdge>(u, v),
            Mode::Mirror => t.bilinear_q8::<WU, MirroredRepeat>(u, v),
        }
    }
    let (u, v) = (Scalar::from_bits(u), Scalar::from_bits(v));
    match mu {
        Mode::Repeat => with_v::<F, Repeat>(t, mv, u, v),
        Mode::Clamp => with_v::<F, ClampToEdge>(t, mv, u, v),
        Mode::Mirror => with_v::<F, MirroredRepeat>(t, mv, u, v),
    }
}

#[test]
fn bilinear_q8_is_the_exact_filter_to_within_its_weight_rounding() {
    // Against the unrounded bilinear filter of the same taps (f64 weights from the raw
    // position): the 12-bit weights move a weight by at most 2^-13 each way, so a channel by at
    // most 255·2·2^-13 = 0.062 LSB, plus half of the result's 1/256 step: 0.064 LSB. The 8-bit
    // `bilinear` is allowed 0.5 + 255·2·2^-9 = 1.5 LSB by the same argument.
    let coords = sweep();
    let mut worst = [0.0f64; 2];
    for (si, (w, h)) in [(64u32, 64u32), (5, 3), (256, 1), (1, 7)]
        .into_iter()
        .enumerate()
    {
        let data = random_rgba(w, h, 0xB11_1EA2 ^ si as u64);
        let t = Texture::rgba8888(w, h, &data).unwrap();
        let at = rgba_at(&data, w as i64);
        let (wi, hi) = (w as i64, h as i64);
        for mu in MODES {
            for mv in MODES {
                for (n, &u) in coords.iter().enumerate() {
                    for &v in coords.iter().skip(n % 61).step_by(61) {
                        // The definition's taps, for Clamp after clamping the coordinate.
                        let cl = |m: Mode, c: i32| {
                            if m == Mode::Clamp {
                                c.clamp(0, P as i32)
                            } else {
                                c
                            }
                        };
                        let (pu, pv) =
                            (cl(mu, u) as i64 * wi - P / 2, cl(mv, v) as i64 * hi - P / 2);
                        let (i0, j0) = (pu.div_euclid(P), pv.div_euclid(P));
                        let (fa, fb) = (
                            pu.rem_euclid(P) as f64 / P as f64,
                            pv.rem_euclid(P) as f64 / P as f64,
                        );
                        let mut exact = [0.0f64; 4];
                        for (di, dj, wt) in [
                            (0, 0, (1.0 - fa) * (1.0 - fb)),
                            (1, 0, fa * (1.0 - fb)),
                            (0, 1, (1.0 - fa) * fb),
                            (1, 1, fa * fb),
                        ] {
                            let c = at(wrap_ref(mu, i0 + di, wi), wrap_ref(mv, j0 + dj, hi));
                            for (e, ch) in exact.iter_mut().zip([c.r, c.g, c.b, c.a]) {
                                *e += wt * f64::from(ch);
                            }
                        }
                        let q8 = sample_q8(&t, mu, mv, u, v);
                        let b8 = sample(&t, Filt::Bilinear, mu, mv, u, v);
                        for k in 0..4 {
                            let e8 = (f64::from(q8[k]) / 256.0 - exact[k]).abs();
                            let e = (f64::from([b8.r, b8.g, b8.b, b8.a][k]) - exact[k]).abs();
                            worst[0] = worst[0].max(e8);
                            worst[1] = worst[1].max(e);
                            assert!(
                                e8 <= 0.064,
                                "{w}x{h} {mu:?} {mv:?} ({u}, {v}) channel {k}: {e8}"
                            );
                        }
                    }
                }
            }
        }
    }
    // Measured: 0.042 LSB for bilinear_q8, 1.20 LSB for the 8-bit filter.
    assert!(worst[1] > 0.5 && worst[1] <= 1.5, "{worst:?}");
    println!(
        "worst error: q8 {:.4} LSB, 8-bit {:.4} LSB",
        worst[0], worst[1]
    );
}

#[test]
fn bilinear_q8_at_texel_centres_and_on_constant_textures_is_exact() {
    let data = random_rgba(8, 4, 77);
    let t = Texture::rgba8888(8, 4, &data).unwrap();
    let at = rgba_at(&data, 8);
    for y in 0..4i64 {
        for x in 0..8i64 {
            let (u, v) = (
                (((2 * x + 1) * P) / 16) as i32,
                (((2 * y + 1) * P) / 8) as i32,
            );
            let c = at(x, y);
            assert_eq!(
                sample_q8(&t, Mode::Repeat, Mode::Repeat, u, v),
                [c.r, c.g, c.b, c.a].map(|c| u16::from(c) << 8)
            );
        }
    }
    let k = [13u8, 200, 77, 129];
    let flat: Vec<u8> = (0..64).flat_map(|_| k).collect();
    let t = Texture::rgba8888(8, 8, &flat).unwrap();
    for &u in sweep().iter().step_by(7) {
        for mu in MODES {
            assert_eq!(
                sample_q8(&t, mu, Mode::Mirror, u, u / 3),
                k.map(|c| u16::from(c) << 8)
            );
        }
    }
}
