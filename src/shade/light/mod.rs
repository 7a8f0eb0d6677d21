//! Fixed-point lighting: ambient, Lambert diffuse and Blinn-Phong specular; the flat, Gouraud
//! and Phong lit shaders; vertex normals for meshes that have none.
//!
//! **Input → output.** [`Lights`] (an ambient term and up to `K` directional or point lights),
//! a [`Material`] and the eye position are combined once into a [`Lighting`], which evaluates
//! the lighting formula below for a normal and a position in world space and returns an
//! [`Rgb888`]. The shaders call it per face ([`FlatLitFs`]), per vertex ([`GouraudLitVs`]) or per
//! fragment ([`PhongFs`]). Everything after the `f32` constructors is integer arithmetic, so a
//! lit frame is bit-identical on every target.
//!
//! # The formula
//!
//! For each channel `c` of red, green and blue:
//!
//! ```text
//! colour_c = sat( round( B_c · (A_c + Σ_i kd·L_ic · max(0, n·l_i))
//!                       + w · Σ_i 255·ks·L_ic · max(0, n·h_i)^e ) )
//! ```
//!
//! - `B_c` the base colour channel in `0..=255` ([`Material::base`], or the `base` given to
//!   [`Lighting::light_with`], e.g. a texel);
//! - `A_c` the ambient intensity, `L_ic` light `i`'s intensity, `kd`, `ks` the material's diffuse
//!   and specular weights (all [`Intensity`], in `[0, 4]`), `e` the specular exponent (`1..=255`);
//! - `w = (s + (s >> 7)) / 256` the specular-map weight for a map value `s` in `0..=255`
//!   (`w = 1` for `s = 255`, `0` for `s = 0`; [`Lighting::shade`] uses `s = 255`);
//! - `n = normalize(normal)`, `v = normalize(eye - p)`, `l_i = normalize(-travel_i)` for a
//!   directional light (it travels along `travel_i`), `l_i = normalize(q_i - p)` for a point light
//!   at `q_i` (no attenuation), `h_i = normalize(l_i + v)`; a zero vector normalises to zero;
//! - `round` is half up, `sat` saturates to `0..=255`.
//!
//! In the terms of the issue: `diffuse_i = kd·L_i`, `specular · light_colour_i = 255·ks·L_i`.
//! The specular term is not gated by `n·l > 0` (as written). A face drawn from behind (culling
//! off) keeps its normal, which points away from the viewer: there is no two-sided lighting.
//!
//! # Formats
//!
//! | value | type | format | range |
//! |---|---|---|---|
//! | normals, positions, eye, light positions | `[i32; 3]`, [`Vec3`] | Q16.16 | positions clamped to `±2^14` |
//! | unit vectors `n, v, l, h` | [`Unit3`] | Q2.30 in `i32` | `|c| <= 2^30` |
//! | intensities `A, L, kd, ks` | [`Intensity`] | Q16.16 in `u32` | `[0, 4]`: raw `<= 2^18` |
//! | `D_ic = round(kd·L_ic)` | `u32` | Q8.24 | `<= 16`: raw `<= 2^28` |
//! | `S_ic = round(255·ks·L_ic)` | `u32` | Q16.16 colour units | `<= 4080`: raw `< 2^28` |
//! | `d_i = max(0, n·l_i)`, `x_i = max(0, n·h_i)`, `x_i^e` | `u32` | Q2.30 | `[0, 2^30]` |
//! | channel before rounding ([`Lighting::evaluate`]) | `u32` | Q16.16 colour units | saturated at `256.0` |
//!
//! # Bit budget (why nothing overflows)
//!
//! - **Normalisation** of `(x, y, z)` with `|x|, |y|, |z| <= 2^31`: `x² + y² + z² <= 3·2^62 < 2^64`
//!   in `u64`; `c · r` with the reciprocal root `r <= 2^31` is below `2^62` in `i64`. Wider
//!   inputs ([`normalize_wide`], face normals) are first shifted right until they fit.
//!   Differences of two clamped positions are `<= 2^31`, as is `l + v` (two unit vectors).
//! - **Dot products** of two [`Unit3`]: three products `<= 2^60`, sum `< 2^62` in `i64`, rounded
//!   to Q2.30 and clamped to `[0, 2^30]`.
//! - **Powers**: `x <= 2^30`, so `x·x <= 2^60` in `u64`; every product is rounded back to Q2.30.
//! - **Diffuse sum** (Q8.24 × Q2.30 = Q54): `A_c·2^38 <= 2^56`, each `D·d <= 2^58`, at most
//!   [`MAX_LIGHTS`] = 16 lights: `< 2^62 + 2^56 < 2^63` in `u64`. Shifted to Q30 (`< 2^39`) and
//!   multiplied by the base `B_c` with 8 fraction bits (`<= 255·2^8 < 2^16`,
//!   [`Lighting::evaluate_q8`]): `< 2^55`, shifted back by 8: `< 2^47`. (`D` keeps 24 fraction bits so that its rounding,
//!   `2^-25·255` colour units per light, stays far below the error bound with 16 lights.)
//! - **Specular sum** (Q46): each `S·x^e < 2^58`, 16 lights `< 2^62` in `u64`. Shifted to Q30
//!   (`< 2^46`), times `256·w <= 256` and shifted back by 8: `< 2^46`.
//! - **Total** `< 2^47 + 2^46 < 2^48` (Q30 colour units), then `>> 14` to Q16.16, saturated at
//!   `2^24` (256.0), rounded half up to an integer and saturated to 255.
//!
//! # Accuracy
//!
//! - [`rsqrt`]: a 256-entry table (512 bytes of flash) and two Newton steps, no division; the
//!   relative error is below `2^-29.5` for every `s >= 1` (tested over a dense sweep of the whole
//!   `u64` range and exhaustively for `s < 2^20`). [`normalize`] returns every component within
//!   [`NORMALIZE_ERROR_LSB`] = 2 units of `2^-30` of the exact `c/|v|` (`2^30·2^-29.5` plus the
//!   final rounding; dense sweep against `f64`, magnitudes from one raw unit to `i32::MAX`).
//! - [`spec_pow`]: `x^e` by square-and-multiply from the top bit of `e`, each product rounded
//!   to nearest: a power of two `2^k` (1..128) is exactly `k` squarings; other exponents add one
//!   multiplication per set bit below the top one. Error below `e/2 + 1` units of `2^-30`
//!   (tested against `f64` for every exponent; `44.5` seen for `e = 128`).
//! - [`Lighting::evaluate`] differs from the `f64` evaluation of the formula on the same inputs
//!   (the stored parameters, exact normalisations) by at most
//!   `EVALUATE_ERROR + Σ_i e·S_ic·2^-25 / |l_i + v|` colour units, [`EVALUATE_ERROR`] = `2^-7`.
//!   The first term covers the rounding of `D`, `S`, the dot products and the sums (below
//!   `2^-10` with 16 lights at full intensity); the second the error of the unit vectors
//!   (`2^-28` each) and of [`spec_pow`], amplified by the slope of `x^e` and by the conditioning
//!   of `h = normalize(l + v)`, which is poor only when the light is almost opposite the eye
//!   (`|l + v|` near 0; for `e = 32`, `255·ks·L = 255` the term is `2^-12 / |l + v|`).
//!   Tested on 60,000 random cases (0 to 4 directional and point lights, every exponent,
//!   normals of length `2^-12` to `2^6`, texel bases, specular-map values): worst error
//!   `8·10^-5` colour units; and for `|l + v|` down to `2^-11`. So the [`Rgb888`] result is the
//!   correctly rounded `f64` value, or 1 off where that value is within the allowance of a
//!   rounding tie: **at most 1 LSB per channel**.
//!
//! # The shaders
//!
//! | shading | vertex shader | fragment shader | lanes |
//! |---|---|---|---|
//! | flat | [`FlatLitVs`] (world position) | [`FlatLitFs`] (lights each face once in `prepare`) | 3 |
//! | Gouraud | [`GouraudLitVs`] (lights each vertex) | [`GouraudFs`], `GouraudRgb565Fs` | 3 |
//! | Phong | [`PhongVs`] (world normal, world position, clip `w`) | [`PhongFs`] (per fragment) | 7 |
//!
//! All take their matrices from [`Transforms`] (model, model-view-projection and the normal
//! matrix, which handles non-uniform scale). [`PhongVs`] writes clip `w` into its last lane, so
//! [`PhongFs`] can be wrapped in [`crate::shade::perspective::PerspectiveFs`] for perspective-correct
//! normals and positions. A textured shader written later calls [`Lighting::light_with`] with
//! the sampled texel as base colour and a specular-map value.
//!
//! ```
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb888, RgbColor}};
//! use fixel::shade::light::{Intensity, Light, Lighting, Lights, Material, PhongFs, PhongVs, Transforms};
//! use fixel::shade::perspective::{Exact, PerspectiveFs};
//! use fixel::math::{Mat4F, Vec3};
//! use fixel::pipeline::{CullMode, Depth16, RenderState, Renderer, SubPixelBits, Viewport};
//!
//! // The S1 sphere; on a unit sphere the normals are the positions.
//! let sphere = fixel::scenes::sphere_mesh().unwrap().with_normals(&fixel::scenes::SPHERE_POSITIONS).unwrap();
//! let proj = Mat4F::perspective(core::f32::consts::FRAC_PI_3, 1.0, 0.1, 100.0).unwrap();
//! let view = Mat4F::look_at([0.0, 0.0, 2.2], [0.0; 3], [0.0, 1.0, 0.0]).unwrap();
//! let transforms = Transforms::new(&Mat4F::IDENTITY, &proj.mul(&view)).unwrap();
//!
//! let mut lights = Lights::<2>::new(Intensity::rgb([0.15; 3]).unwrap());
//! lights.push(Light::directional([-1.0, -2.0, -1.0], [1.0; 3]).unwrap()).unwrap();
//! let material = Material::new(Rgb888::new(200, 60, 40), 1.0, 0.5, 32).unwrap();
//! let eye = Vec3::from_f32(0.0, 0.0, 2.2).unwrap();
//! let lighting = Lighting::new(&lights, &material, eye).unwrap();
//!
//! let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
//! let (mut color, mut depth) = ([Rgb888::BLACK; 64 * 16], [0u16; 64 * 16]);
//! let mut renderer = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 16), &mut color, &mut depth).unwrap();
//! let vs = PhongVs { transforms };
//! let fs = PerspectiveFs::<_, Exact>::new(PhongFs { lighting });
//! let mut fb = fixel::host::FrameBuffer::<Rgb888>::new(64, 64);
//! let state = RenderState { cull: CullMode::Back, ..RenderState::default() };
//! renderer.render(&mut fb, |tile| tile.draw(&sphere, &vs, &fs, &state)).unwrap();
//! // The light comes from the upper right front: that side is bright, the lower left dark.
//! let (lit, dark) = (fb.get(40, 22).unwrap(), fb.get(16, 46).unwrap());
//! assert!(lit.r() > 150, "{lit:?}");
//! assert_eq!(dark, Rgb888::new(30, 9, 6)); // ambient only: (200, 60, 40) · 0.15
//! ```

use crate::math::{FloatError, Mat4, Mat4F, MatrixError, Scalar, Vec3};
use crate::mesh::{Indices, VertexAttributes};
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::shade::perspective::with_clip_w;
use crate::shade::GouraudFs;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};

/// Fraction bits of a [`Unit3`] component (Q2.30).
pub const UNIT_FRAC_BITS: u32 = 30;

/// The most lights a [`Lights`] can hold (a compile-time check on its capacity `K`); the bit
/// budget of the module docs assumes it.
pub const MAX_LIGHTS: usize = 16;

/// [`normalize`]'s worst error per component, in units of `2^-30` (tested).
pub const NORMALIZE_ERROR_LSB: i64 = 2;

/// The constant part of [`Lighting::evaluate`]'s error bound against the `f64` formula, in colour
/// units; the bound adds a term for the specular slope (module docs, accuracy; tested).
pub const EVALUATE_ERROR: f64 = 1.0 / 128.0;

/// Positions are clamped to `±2^30` raw (the position limit, `2^14`) before lighting.
const POSITION_RAW_LIMIT: i32 = 1 << 30;

// ---------------------------------------------------------------------------------------------
// Reciprocal square root and normalisation
// ---------------------------------------------------------------------------------------------

/// `sqrt(x)` for `x` in `[1, 4]`, by Newton steps from 2 (above the root), in `const` `f64`.
const fn sqrt_const(x: f64) -> f64 {
    let mut g = 2.0;
    let mut i = 0;
    while i < 8 {
        g = 0.5 * (g + x / g);
        i += 1;
    }
    g
}

/// The mantissa interval `[a, b)` of seed `i` (see [`RSQRT_SEEDS`]).
const fn seed_interval(i: usize) -> (f64, f64) {
    if i < 128 {
        (2.0 + i as f64 / 64.0, 2.0 + (i + 1) as f64 / 64.0)
    } else {
        let j = (i - 128) as f64;
        (1.0 + j / 128.0, 1.0 + (j + 1.0) / 128.0)
    }
}

/// Seeds of [`rsqrt`] in Q1.15: for the mantissa `m` in `[2, 4)` (entries 0..128, intervals of
/// `1/64`) and in `[1, 2)` (entries 128..256, intervals of `1/128`), `2 / (sqrt(a) + sqrt(b))`
/// for the interval `[a, b)`: the value whose relative error is the same at both ends, at most
/// `(sqrt(b/a) - 1)/(sqrt(b/a) + 1) < 2^-9` (plus `2^-16` for rounding to Q1.15).
static RSQRT_SEEDS: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let (a, b) = seed_interval(i);
        let y = 2.0 / (sqrt_const(a) + sqrt_const(b));
        t[i] = (y * 32768.0 + 0.5) as u16;
        i += 1;
    }
    t
};

// The flash quoted in the module docs.
const _: () = assert!(core::mem::size_of_val(&RSQRT_SEEDS) == 512);

/// The reciprocal square root of `s >= 1` as `(r, k)` with `1/sqrt(s) ≈ r / 2^k`,
/// `r` in `[2^30, 2^31]` and `k` in `[31, 62]`; `(0, 0)` for `s = 0`.
///
/// `s` is shifted left by an even amount `2j` to `m = s·2^(2j)` in `[2^62, 2^64)`; the
/// mantissa `m / 2^62` in `[1, 4)` selects a seed (256 entries, relative error below `2^-9`),
/// and two Newton steps `y ← y·(3 - m·y²)/2` in `u64` (every product below `2^63`, see the
/// code) bring it to `1.5·(1.5·2^-18)² < 2^-34` plus the rounding of the last steps: below
/// `2^-29.5` in all (tested over the whole range, worst seen `2^-30.05`). No division,
/// no loop that depends on the input: six 32x32->64-bit multiplies after the table lookup.
///
/// ```
/// use fixel::shade::light::rsqrt;
/// let (r, k) = rsqrt(1 << 32); // 1/sqrt(2^32) = 2^-16
/// assert!((r as f64 / (1u64 << k) as f64 - 1.0 / 65536.0).abs() < 1e-13);
/// assert_eq!(rsqrt(0), (0, 0));
/// ```
#[inline(always)]
pub const fn rsqrt(s: u64) -> (u32, u32) {
    if s == 0 {
        return (0, 0);
    }
    let lz = s.leading_zeros(); // 0..=63
    let full = s << lz; // [2^63, 2^64)
    let odd = lz & 1;
    // Even shift 2j = lz - odd: m = s·2^(2j) is `full` (mantissa in [2, 4)) or `full / 2`
    // (mantissa in [1, 2)); its top 32 bits are the mantissa in Q2.30.
    // Rounded to nearest (at most 2^32: `m·y2` below stays under 2^63).
    let m = ((full >> (31 + odd)) + 1) >> 1; // [2^30, 2^32]
    let idx = ((odd << 7) | ((full >> 56) as u32 & 127)) as usize;
    let mut y = (RSQRT_SEEDS[idx] as u64) << 16; // Q1.31, <= 2^31
    let mut i = 0;
    while i < 2 {
        // With y = Y·2^31, Y ≈ 1/sqrt(m') within 2^-9 (the seed; each Newton step lands below
        // the root): y² <= 2^62·(1 + 2^-8), and m·y2 = m'·Y²·2^62 <= 2^62·(1 + 2^-8).
        // Every shift rounds to nearest.
        let y2 = (y * y + (1 << 29)) >> 30; // Y²·2^32: 32 significant bits for every m'
        let t = (m * y2 + (1 << 31)) >> 32; // m'·Y² in Q2.30, ≈ 2^30
        let f = (3u64 << 30).saturating_sub(t); // 3 - m·y², Q2.30, < 3·2^30
        y = (y * f + (1 << 30)) >> 31; // Q1.31·Q2.30/2: y·f < 2^31·3·2^30 < 2^63
        i += 1;
    }
    (y as u32, 62 - (lz - odd) / 2)
}

/// A unit vector in Q2.30 (`2^30` = 1.0), or the zero vector.
///
/// Built only by [`normalize`], [`normalize_wide`] and [`face_normal`], so every component is
/// within `±2^30` and the length is 1 within [`NORMALIZE_ERROR_LSB`] units per component (or
/// 0 for [`Unit3::ZERO`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Unit3([i32; 3]);

impl Unit3 {
    /// The zero vector: what a zero input normalises to. It lights nothing (`n·l = 0`).
    pub const ZERO: Unit3 = Unit3([0; 3]);

    /// The raw Q2.30 components `[x, y, z]`.
    #[inline(always)]
    pub const fn to_bits(self) -> [i32; 3] {
        self.0
    }

    /// True for [`Unit3::ZERO`].
    pub const fn is_zero(self) -> bool {
        self.0[0] == 0 && self.0[1] == 0 && self.0[2] == 0
    }

    /// The components rounded (half up) to Q16.16.
    pub const fn to_vec3(self) -> Vec3 {
        const fn r(c: i32) -> i32 {
            (c + (1 << 13)) >> 14
        }
        Vec3::from_bits(r(self.0[0]), r(self.0[1]), r(self.0[2]))
    }

    /// `max(0, self·o)` in Q2.30, at most `2^30` (rounded half up; the three products are
    /// below `2^60` each).
    #[inline(always)]
    pub const fn dot_clamped(self, o: Unit3) -> u32 {
        let (a, b) = (self.0, o.0);
        let s = a[0] as i64 * b[0] as i64 + a[1] as i64 * b[1] as i64 + a[2] as i64 * b[2] as i64;
        let d = (s + (1 << 29)) >> 30;
        if d <= 0 {
            0
        } else if d >= 1 << 30 {
            1 << 30
        } else {
            d as u32
        }
    }
}

#[inline(always)]
const fn clamp30(v: i64) -> i32 {
    if v > 1 << 30 {
        1 << 30
    } else if v < -(1 << 30) {
        -(1 << 30)
    } else {
        v as i32
    }
}

/// Normalises `(x, y, z)` with `|x|, |y|, |z| <= 2^31` (module docs, bit budget).
#[inline(always)]
const fn normalize31(x: i64, y: i64, z: i64) -> Unit3 {
    // Each square <= 2^62, the sum <= 3·2^62 < 2^64.
    let s = (x * x) as u64 + (y * y) as u64 + (z * z) as u64;
    if s == 0 {
        return Unit3::ZERO;
    }
    let (r, k) = rsqrt(s);
    // c/sqrt(s) in Q2.30 = c·r·2^(30 - k), k in [31, 62]: a right shift by 1..=32.
    let sh = k - UNIT_FRAC_BITS;
    let half = 1i64 << (sh - 1);
    let r = r as i64; // <= 2^31: |c·r| <= 2^62
    Unit3([
        clamp30((x * r + half) >> sh),
        clamp30((y * r + half) >> sh),
        clamp30((z * r + half) >> sh),
    ])
}

/// Normalises a raw Q16.16 vector (any `i32` components) to a [`Unit3`]; the zero vector
/// gives [`Unit3::ZERO`]. Each component is within [`NORMALIZE_ERROR_LSB`] units of `2^-30` of
/// the exact value (tested). Usable in `const` context.
///
/// ```
/// use fixel::shade::light::normalize;
/// assert_eq!(normalize([0, 3 << 16, -(4 << 16)]).to_bits(), [0, 644245094, -858993459]); // (0, 0.6, -0.8)
/// assert!(normalize([0; 3]).is_zero());
/// assert_eq!(normalize([1, 0, 0]).to_bits(), [1 << 30, 0, 0]); // the tiniest vector
/// ```
#[inline(always)]
pub const fn normalize(v: [i32; 3]) -> Unit3 {
    normalize31(v[0] as i64, v[1] as i64, v[2] as i64)
}

/// Normalises an `i64` vector of any magnitude: it is first shifted right (arithmetic) until
/// its largest component fits 31 bits, which changes the direction by less than `2^-29`.
#[inline(always)]
pub const fn normalize_wide(v: [i64; 3]) -> Unit3 {
    let m = max3(
        v[0].unsigned_abs(),
        v[1].unsigned_abs(),
        v[2].unsigned_abs(),
    );
    let bits = 64 - m.leading_zeros();
    if bits <= 31 {
        return normalize31(v[0], v[1], v[2]);
    }
    let sh = bits - 31;
    normalize31(v[0] >> sh, v[1] >> sh, v[2] >> sh)
}

#[inline(always)]
const fn max3(a: u64, b: u64, c: u64) -> u64 {
    let m = if a > b { a } else { b };
    if m > c {
        m
    } else {
        c
    }
}

/// The unit normal of the triangle `p0, p1, p2` (raw Q16.16, any values): the direction of
/// `(p1 - p0) × (p2 - p0)`, which points towards a viewer who sees the vertices
/// counter-clockwise (right-handed). Zero for a degenerate triangle.
///
/// The edges are formed in `i64` (`< 2^32`) and shifted right together until they fit 30
/// bits (only triangles wider than `2^14` lose a bit), so each cross-product term is below
/// `2^60` and a component below `2^61`; the result goes through [`normalize_wide`].
///
/// ```
/// use fixel::shade::light::face_normal;
/// let n = face_normal([0, 0, 0], [1 << 16, 0, 0], [0, 1 << 16, 0]); // counter-clockwise in xy
/// assert_eq!(n.to_bits(), [0, 0, 1 << 30]);
/// ```
#[inline(always)]
pub const fn face_normal(p0: [i32; 3], p1: [i32; 3], p2: [i32; 3]) -> Unit3 {
    let mut e1 = [
        p1[0] as i64 - p0[0] as i64,
        p1[1] as i64 - p0[1] as i64,
        p1[2] as i64 - p0[2] as i64,
    ];
    let mut e2 = [
        p2[0] as i64 - p0[0] as i64,
        p2[1] as i64 - p0[1] as i64,
        p2[2] as i64 - p0[2] as i64,
    ];
    let m = max3(
        max3(
            e1[0].unsigned_abs(),
            e1[1].unsigned_abs(),
            e1[2].unsigned_abs(),
        ),
        max3(
            e2[0].unsigned_abs(),
            e2[1].unsigned_abs(),
            e2[2].unsigned_abs(),
        ),
        0,
    );
    let bits = 64 - m.leading_zeros();
    if bits > 30 {
        let sh = bits - 30;
        let mut k = 0;
        while k < 3 {
            e1[k] >>= sh;
            e2[k] >>= sh;
            k += 1;
        }
    }
    normalize_wide([
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ])
}

/// `x^e` for `x` in Q2.30 (`[0, 2^30]`, larger values are clamped) and `e >= 1`; `2^30` for
/// `e = 0`. Square-and-multiply from the top bit of `e`, every product rounded half up to
/// Q2.30 (`x·x <= 2^60`): a power of two `2^k` is exactly `k` squarings (7 for 128), other
/// exponents add one multiplication per further set bit. Error below `e/2 + 1` units of
/// `2^-30` (tested for every `e`).
///
/// ```
/// use fixel::shade::light::spec_pow;
/// assert_eq!(spec_pow(1 << 29, 4), 1 << 26); // 0.5^4 = 1/16
/// assert_eq!(spec_pow(1 << 30, 255), 1 << 30);
/// ```
#[inline(always)]
pub const fn spec_pow(x: u32, e: u8) -> u32 {
    let x = if x > 1 << 30 { 1u64 << 30 } else { x as u64 };
    if e == 0 {
        return 1 << 30;
    }
    let mut bit = 0x80u32 >> e.leading_zeros();
    let mut r = x;
    bit >>= 1;
    while bit != 0 && r != 0 {
        r = (r * r + (1 << 29)) >> 30;
        if e as u32 & bit != 0 {
            r = (r * x + (1 << 29)) >> 30;
        }
        bit >>= 1;
    }
    r as u32
}

// ---------------------------------------------------------------------------------------------
// Intensities, lights, materials
// ---------------------------------------------------------------------------------------------

/// Why a light, a material or a lighting set-up was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightError {
    /// A parameter was NaN, infinite or outside its range.
    Float(FloatError),
    /// A directional light with a zero direction.
    ZeroDirection,
    /// A specular exponent of 0 (the exponent is `1..=255`).
    Exponent,
    /// The [`Lights`] already holds its capacity `K`.
    Full,
    /// A position (eye, point light) beyond [`crate::math::POSITION_LIMIT`].
    PositionOutOfRange,
}

impl From<FloatError> for LightError {
    fn from(e: FloatError) -> Self {
        LightError::Float(e)
    }
}

/// A light intensity or material weight in `[0, 4]`, Q16.16 in a `u32` (raw `<= 2^18`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default, Hash)]
pub struct Intensity(u32);

impl Intensity {
    /// 0.
    pub const ZERO: Intensity = Intensity(0);
    /// 1.0.
    pub const ONE: Intensity = Intensity(1 << 16);
    /// 4.0, the largest intensity.
    pub const MAX: Intensity = Intensity(4 << 16);

    /// From raw Q16.16 bits; `None` above [`Intensity::MAX`].
    pub const fn from_bits(raw: u32) -> Option<Intensity> {
        if raw <= Intensity::MAX.0 {
            Some(Intensity(raw))
        } else {
            None
        }
    }

    /// The raw Q16.16 bits.
    pub const fn to_bits(self) -> u32 {
        self.0
    }

    /// Validates and rounds (to nearest) an `f32` in `[0, 4]`.
    ///
    /// ```
    /// use fixel::shade::light::Intensity;
    /// use fixel::math::FloatError;
    /// assert_eq!(Intensity::from_f32(0.5).unwrap().to_bits(), 1 << 15);
    /// assert_eq!(Intensity::from_f32(f32::NAN), Err(FloatError::NotANumber));
    /// assert_eq!(Intensity::from_f32(-0.1), Err(FloatError::OutOfRange));
    /// assert_eq!(Intensity::from_f32(4.5), Err(FloatError::OutOfRange));
    /// ```
    pub fn from_f32(v: f32) -> Result<Intensity, FloatError> {
        if v.is_nan() {
            return Err(FloatError::NotANumber);
        }
        if v.is_infinite() {
            return Err(FloatError::Infinite);
        }
        if !(0.0..=4.0).contains(&v) {
            return Err(FloatError::OutOfRange);
        }
        // v·2^16 <= 2^18 is exact in f32, and so is adding one half.
        Ok(Intensity((v * 65536.0 + 0.5) as u32))
    }

    /// Three intensities (red, green, blue), each validated by [`Intensity::from_f32`].
    pub fn rgb(c: [f32; 3]) -> Result<[Intensity; 3], FloatError> {
        Ok([
            Intensity::from_f32(c[0])?,
            Intensity::from_f32(c[1])?,
            Intensity::from_f32(c[2])?,
        ])
    }
}

/// Where a light is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightSource {
    /// Infinitely far away, its light travelling along `travel` (so `l = -travel`, normalised).
    Directional {
        /// The direction the light travels (not normalised).
        travel: Vec3,
    },
    /// At `position` (world space), without attenuation.
    Point {
        /// World position, within the position limit.
        position: Vec3,
    },
}

/// A directional or point light with an RGB intensity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Light {
    source: LightSource,
    /// `normalize(-travel)` for a directional light; zero for a point light.
    to_light: Unit3,
    color: [Intensity; 3],
}

impl Light {
    /// A directional light travelling along `travel` (e.g. `[-1.0, -2.0, -1.0]`), with intensity
    /// `color` per channel in `[0, 4]`.
    ///
    /// ```
    /// use fixel::shade::light::{Light, LightError};
    /// use fixel::math::FloatError;
    /// let sun = Light::directional([-1.0, -2.0, -1.0], [1.0; 3]).unwrap();
    /// // l = (1, 2, 1)/sqrt(6), correctly rounded to Q2.30 here
    /// assert_eq!(sun.to_light().unwrap().to_bits(), [438353264, 876706528, 438353264]);
    /// assert_eq!(Light::directional([0.0; 3], [1.0; 3]), Err(LightError::ZeroDirection));
    /// assert_eq!(Light::directional([f32::NAN, 0.0, 1.0], [1.0; 3]), Err(LightError::Float(FloatError::NotANumber)));
    /// ```
    pub fn directional(travel: [f32; 3], color: [f32; 3]) -> Result<Light, LightError> {
        let travel = Vec3::from_f32(travel[0], travel[1], travel[2])?;
        Light::directional_fixed(travel, Intensity::rgb(color)?)
    }

    /// A point light at `position` (world space, within the position limit), intensity `color`.
    pub fn point(position: [f32; 3], color: [f32; 3]) -> Result<Light, LightError> {
        let position = Vec3::from_f32(position[0], position[1], position[2])?;
        Light::point_fixed(position, Intensity::rgb(color)?)
    }

    /// [`Light::directional`] from fixed-point values (usable in `const` context).
    pub const fn directional_fixed(
        travel: Vec3,
        color: [Intensity; 3],
    ) -> Result<Light, LightError> {
        let t = [travel.x.to_bits(), travel.y.to_bits(), travel.z.to_bits()];
        // -i32::MIN = 2^31 fits the 31-bit bound of the normalisation.
        let to_light = normalize31(-(t[0] as i64), -(t[1] as i64), -(t[2] as i64));
        if to_light.is_zero() {
            return Err(LightError::ZeroDirection);
        }
        Ok(Light {
            source: LightSource::Directional { travel },
            to_light,
            color,
        })
    }

    /// [`Light::point`] from fixed-point values (usable in `const` context).
    pub const fn point_fixed(position: Vec3, color: [Intensity; 3]) -> Result<Light, LightError> {
        if !within_limit(position) {
            return Err(LightError::PositionOutOfRange);
        }
        Ok(Light {
            source: LightSource::Point { position },
            to_light: Unit3::ZERO,
            color,
        })
    }

    /// Where the light is.
    pub const fn source(&self) -> LightSource {
        self.source
    }

    /// The intensity per channel.
    pub const fn color(&self) -> [Intensity; 3] {
        self.color
    }

    /// For a directional light, the unit vector towards it (`normalize(-travel)`).
    pub const fn to_light(&self) -> Option<Unit3> {
        match self.source {
            LightSource::Directional { .. } => Some(self.to_light),
            LightSource::Point { .. } => None,
        }
    }
}

const fn vec_bits(v: Vec3) -> [i32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

const fn within_limit(v: Vec3) -> bool {
    let b = vec_bits(v);
    let mut k = 0;
    while k < 3 {
        if b[k] > POSITION_RAW_LIMIT || b[k] < -POSITION_RAW_LIMIT {
            return false;
        }
        k += 1;
    }
    true
}

/// An ambient term and up to `K` lights (`K <= MAX_LIGHTS`, checked at compile time).
///
/// ```
/// use fixel::shade::light::{Intensity, Light, LightError, Lights};
/// let mut lights = Lights::<1>::new([Intensity::ZERO; 3]);
/// let sun = Light::directional([0.0, -1.0, 0.0], [1.0; 3]).unwrap();
/// assert_eq!(lights.push(sun), Ok(()));
/// assert_eq!(lights.push(sun), Err(LightError::Full));
/// assert_eq!(lights.lights().len(), 1);
/// ```
#[derive(Debug, Clone)]
pub struct Lights<const K: usize> {
    ambient: [Intensity; 3],
    lights: heapless::Vec<Light, K>,
}

impl<const K: usize> Lights<K> {
    /// No lights yet, ambient intensity `ambient` per channel.
    pub const fn new(ambient: [Intensity; 3]) -> Lights<K> {
        const {
            assert!(K <= MAX_LIGHTS, "Lights<K>: K <= MAX_LIGHTS (16)");
        }
        Lights {
            ambient,
            lights: heapless::Vec::new(),
        }
    }

    /// All of `lights`, or [`LightError::Full`] when there are more than `K`.
    pub fn from_slice(ambient: [Intensity; 3], lights: &[Light]) -> Result<Lights<K>, LightError> {
        let mut out = Lights::new(ambient);
        for l in lights {
            out.push(*l)?;
        }
        Ok(out)
    }

    /// Adds a light; [`LightError::Full`] (and no change) when `K` lights are there already.
    pub fn push(&mut self, light: Light) -> Result<(), LightError> {
        self.lights.push(light).map_err(|_| LightError::Full)
    }

    /// The lights, in the order they were added.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The ambient intensity per channel.
    pub const fn ambient(&self) -> [Intensity; 3] {
        self.ambient
    }
}

/// Surface properties: base colour, diffuse and specular weights, specular exponent.
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::shade::light::{LightError, Material};
/// let m = Material::new(Rgb888::new(200, 60, 40), 1.0, 0.5, 32).unwrap();
/// assert_eq!(m.exponent(), 32);
/// assert_eq!(Material::new(Rgb888::new(0, 0, 0), 1.0, 0.5, 0), Err(LightError::Exponent));
/// assert!(Material::new(Rgb888::new(0, 0, 0), f32::INFINITY, 0.5, 8).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Material {
    base: Rgb888,
    diffuse: Intensity,
    specular: Intensity,
    exponent: u8,
}

impl Material {
    /// A material with base colour `base`, diffuse weight `diffuse` (0 turns diffuse off, 1 is
    /// plain Lambert), specular weight `specular` (both in `[0, 4]`) and Blinn-Phong exponent
    /// `exponent` (`1..=255`; integers only, see [`spec_pow`]).
    pub fn new(
        base: Rgb888,
        diffuse: f32,
        specular: f32,
        exponent: u8,
    ) -> Result<Material, LightError> {
        Material::from_fixed(
            base,
            Intensity::from_f32(diffuse)?,
            Intensity::from_f32(specular)?,
            exponent,
        )
    }

    /// [`Material::new`] from fixed-point weights (usable in `const` context).
    pub const fn from_fixed(
        base: Rgb888,
        diffuse: Intensity,
        specular: Intensity,
        exponent: u8,
    ) -> Result<Material, LightError> {
        if exponent == 0 {
            return Err(LightError::Exponent);
        }
        Ok(Material {
            base,
            diffuse,
            specular,
            exponent,
        })
    }

    /// The base colour.
    pub const fn base(&self) -> Rgb888 {
        self.base
    }

    /// The diffuse weight `kd`.
    pub const fn diffuse(&self) -> Intensity {
        self.diffuse
    }

    /// The specular weight `ks`.
    pub const fn specular(&self) -> Intensity {
        self.specular
    }

    /// The specular exponent (`1..=255`).
    pub const fn exponent(&self) -> u8 {
        self.exponent
    }
}

// ---------------------------------------------------------------------------------------------
// The lighting formula
// ---------------------------------------------------------------------------------------------

/// One light with the material folded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Prepared {
    point: bool,
    /// Directional: the unit vector towards the light (Q2.30). Point: its position (Q16.16).
    vec: [i32; 3],
    /// `D_c = round(kd·L_c)`, Q8.24, `<= 2^28`.
    diffuse: [u32; 3],
    /// `S_c = round(255·ks·L_c)`, Q16.16 colour units, `< 2^28`.
    specular: [u32; 3],
}

const NO_LIGHT: Prepared = Prepared {
    point: false,
    vec: [0; 3],
    diffuse: [0; 3],
    specular: [0; 3],
};

/// Where [`Lighting::evaluate_split`] saturates the white-base diffuse light: twice full white,
/// `510 << 16` Q16.16 colour units (below `2^25` raw).
pub const SPLIT_DIFFUSE_MAX: u32 = 510 << 16;

/// Lights, material and eye combined once (per frame, or whenever one of them changes) into
/// what the lighting formula needs per evaluation (module docs).
///
/// ```
/// use embedded_graphics_core::pixelcolor::Rgb888;
/// use fixel::shade::light::{Intensity, Light, Lighting, Lights, Material};
/// use fixel::math::Vec3;
/// let lights = Lights::<1>::from_slice(
///     Intensity::rgb([0.2; 3]).unwrap(),
///     &[Light::directional([0.0, 0.0, -1.0], [1.0; 3]).unwrap()],
/// ).unwrap();
/// let material = Material::new(Rgb888::new(100, 200, 50), 1.0, 0.0, 1).unwrap();
/// let lighting = Lighting::new(&lights, &material, Vec3::from_f32(0.0, 0.0, 5.0).unwrap()).unwrap();
/// // A normal facing the light: base · (0.2 + 1.0), saturated.
/// assert_eq!(lighting.shade([0, 0, 1 << 16], [0; 3]), Rgb888::new(120, 240, 60));
/// // A normal facing away: ambient only.
/// assert_eq!(lighting.shade([0, 0, -(1 << 16)], [0; 3]), Rgb888::new(20, 40, 10));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lighting<const K: usize> {
    base: Rgb888,
    ambient: [u32; 3],
    exponent: u8,
    /// Some light has a non-zero specular term (otherwise `v` and `h` are never computed).
    specular: bool,
    eye: [i32; 3],
    count: usize,
    lights: [Prepared; K],
}

/// Round-half-up `a·b / 2^sh` for `a·b < 2^63`, `1 <= sh`, result below `2^32`.
const fn mul_shr(a: u64, b: u64, sh: u32) -> u32 {
    ((a * b + (1 << (sh - 1))) >> sh) as u32
}

/// `a - b` for two clamped positions, as the `i64` triple `normalize31` takes (`<= 2^31`).
#[inline(always)]
fn diff(a: [i32; 3], b: [i32; 3]) -> Unit3 {
    normalize31(
        a[0] as i64 - b[0] as i64,
        a[1] as i64 - b[1] as i64,
        a[2] as i64 - b[2] as i64,
    )
}

#[inline(always)]
fn clamp_position(p: [i32; 3]) -> [i32; 3] {
    p.map(|c| c.clamp(-POSITION_RAW_LIMIT, POSITION_RAW_LIMIT))
}

impl<const K: usize> Lighting<K> {
    /// Folds the material into the lights; `eye` is the world-space eye position (within the
    /// position limit, else [`LightError::PositionOutOfRange`]).
    pub fn new(
        lights: &Lights<K>,
        material: &Material,
        eye: Vec3,
    ) -> Result<Lighting<K>, LightError> {
        if !within_limit(eye) {
            return Err(LightError::PositionOutOfRange);
        }
        let (kd, ks) = (
            material.diffuse.to_bits() as u64,
            material.specular.to_bits() as u64,
        );
        let mut out = Lighting {
            base: material.base,
            ambient: lights.ambient.map(Intensity::to_bits),
            exponent: material.exponent,
            specular: false,
            eye: vec_bits(eye),
            count: 0,
            lights: [NO_LIGHT; K],
        };
        for (dst, l) in out.lights.iter_mut().zip(lights.lights()) {
            let (point, vec) = match l.source {
                LightSource::Directional { .. } => (false, l.to_light.0),
                LightSource::Point { position } => (true, vec_bits(position)),
            };
            // kd·L <= 2^36 (Q32, to Q24); 255·ks·L < 2^44 (Q32, to Q16).
            let c = l.color.map(|c| c.to_bits() as u64);
            *dst = Prepared {
                point,
                vec,
                diffuse: c.map(|c| mul_shr(kd, c, 8)),
                specular: c.map(|c| mul_shr(ks * 255, c, 16)),
            };
            out.specular |= dst.specular != [0; 3];
            out.count += 1;
        }
        Ok(out)
    }

    /// The material's base colour.
    pub const fn base(&self) -> Rgb888 {
        self.base
    }

    /// The eye position (raw Q16.16).
    pub const fn eye(&self) -> [i32; 3] {
        self.eye
    }

    /// The formula with the material's base colour and full specular weight, for a normal
    /// (raw Q16.16, any length, not necessarily unit) at world position `p` (raw Q16.16).
    #[inline]
    pub fn shade(&self, normal: [i32; 3], p: [i32; 3]) -> Rgb888 {
        self.light_unit(self.base, 255, normalize(normal), p)
    }

    /// The formula with base colour `base` (e.g. a diffuse-texture texel) and specular-map
    /// value `spec_scale` (`255` = the material's full specular weight, `0` = none): the seam
    /// for textured shaders.
    #[inline]
    pub fn light_with(
        &self,
        base: Rgb888,
        spec_scale: u8,
        normal: [i32; 3],
        p: [i32; 3],
    ) -> Rgb888 {
        self.light_unit(base, spec_scale, normalize(normal), p)
    }

    /// [`Lighting::light_with`] for a normal that is already a [`Unit3`].
    #[inline]
    pub fn light_unit(&self, base: Rgb888, spec_scale: u8, n: Unit3, p: [i32; 3]) -> Rgb888 {
        let q = self.evaluate(base, spec_scale, n, p);
        let ch = |v: u32| ((v + (1 << 15)) >> 16).min(255) as u8;
        Rgb888::new(ch(q[0]), ch(q[1]), ch(q[2]))
    }

    /// The formula before rounding: per channel, Q16.16 colour units (`255 << 16` is full
    /// brightness), saturated at `256 << 16`. Within the bound of the module docs
    /// (accuracy) of the exact value.
    #[inline]
    pub fn evaluate(&self, base: Rgb888, spec_scale: u8, n: Unit3, p: [i32; 3]) -> [u32; 3] {
        self.evaluate_q8(
            [base.r(), base.g(), base.b()].map(|c| (c as u16) << 8),
            spec_scale,
            n,
            p,
        )
    }

    /// [`Lighting::evaluate`] for a base colour with 8 fraction bits per channel (`255 << 8`
    /// is full, e.g. [`crate::shade::texture::Texture::bilinear_q8`]): the texel is scaled by the
    /// light before the one rounding of the result. For `base = c << 8` it equals
    /// `evaluate(c)` exactly (the shift below drops only the zero bits the `<< 8` added).
    #[inline]
    pub fn evaluate_q8(&self, base: [u16; 3], spec_scale: u8, n: Unit3, p: [i32; 3]) -> [u32; 3] {
        let (dsum, ssum) = self.sums(n, p);
        Self::channels(&dsum, &ssum, base, spec_scale, 256 << 16)
    }

    /// The diffuse light for a white base and the specular light, from one pass over the
    /// lights, for shaders that scale the diffuse part per pixel (a texel, a shadow) and add
    /// the specular part: the specular part is exactly `evaluate(BLACK, 255, n, p)`; the
    /// diffuse part is `evaluate(WHITE, 0, n, p)` saturated at *twice* full white
    /// ([`SPLIT_DIFFUSE_MAX`], `510 << 16`) instead of at full white. A base `b` times the
    /// light `L` must saturate at the end, not in the light: `b·L` reaches 255 only at
    /// `L = 255/b`, so the light must be kept above full white; at twice full white the
    /// product is exact for every base of at least 128, and the lane stays below `2^25` raw
    /// (the perspective headroom's bound).
    ///
    /// ```
    /// use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};
    /// use fixel::shade::light::{normalize, Intensity, Light, Lighting, Lights, Material};
    /// use fixel::math::Vec3;
    /// let lights = Lights::<1>::from_slice(
    ///     Intensity::rgb([0.2; 3]).unwrap(),
    ///     &[Light::directional([0.0, -1.0, -1.0], [1.0; 3]).unwrap()],
    /// ).unwrap();
    /// let m = Material::new(Rgb888::new(200, 60, 40), 1.0, 0.5, 32).unwrap();
    /// let l = Lighting::new(&lights, &m, Vec3::from_f32(0.0, 0.0, 5.0).unwrap()).unwrap();
    /// // Facing the light: 0.2 + 1.0 = 1.2 times full white.
    /// let (n, p) = (normalize([0, 1 << 16, 1 << 16]), [0; 3]);
    /// let (d, s) = l.evaluate_split(n, p);
    /// assert_eq!(s, l.evaluate(Rgb888::BLACK, 255, n, p));
    /// assert_eq!(l.evaluate(Rgb888::WHITE, 0, n, p), [256 << 16; 3]); // saturated
    /// assert!(d.iter().all(|&c| (c as i64 - (306 << 16)).abs() < 64)); // 1.2 · 255
    /// ```
    #[inline]
    pub fn evaluate_split(&self, n: Unit3, p: [i32; 3]) -> ([u32; 3], [u32; 3]) {
        let (dsum, ssum) = self.sums(n, p);
        (
            Self::channels(&dsum, &ssum, [255 << 8; 3], 0, SPLIT_DIFFUSE_MAX),
            Self::channels(&dsum, &ssum, [0; 3], 255, 256 << 16),
        )
    }

    /// The Q54 diffuse and Q46 specular sums over the lights (bit budget in the module docs).
    #[inline(always)]
    fn sums(&self, n: Unit3, p: [i32; 3]) -> ([u64; 3], [u64; 3]) {
        let p = clamp_position(p);
        let v = if self.specular {
            diff(self.eye, p)
        } else {
            Unit3::ZERO
        };
        // Q54 and Q46 sums (bit budget in the module docs).
        let mut dsum = self.ambient.map(|a| (a as u64) << 38);
        let mut ssum = [0u64; 3];
        for l in self.lights.iter().take(self.count) {
            let to_light = if l.point {
                diff(l.vec, p)
            } else {
                Unit3(l.vec)
            };
            let d = n.dot_clamped(to_light) as u64;
            dsum[0] += l.diffuse[0] as u64 * d;
            dsum[1] += l.diffuse[1] as u64 * d;
            dsum[2] += l.diffuse[2] as u64 * d;
            if self.specular {
                // Two unit vectors: each component of the sum is within 2^31.
                let (a, b) = (to_light.0, v.0);
                let h = normalize31(
                    a[0] as i64 + b[0] as i64,
                    a[1] as i64 + b[1] as i64,
                    a[2] as i64 + b[2] as i64,
                );
                let x = spec_pow(n.dot_clamped(h), self.exponent) as u64;
                ssum[0] += l.specular[0] as u64 * x;
                ssum[1] += l.specular[1] as u64 * x;
                ssum[2] += l.specular[2] as u64 * x;
            }
        }
        (dsum, ssum)
    }

    /// The result channels from the sums: base (Q8) times diffuse plus `spec_scale` times
    /// specular, Q16.16 colour units, saturated at `max`.
    #[inline(always)]
    fn channels(
        dsum: &[u64; 3],
        ssum: &[u64; 3],
        base: [u16; 3],
        spec_scale: u8,
        max: u32,
    ) -> [u32; 3] {
        let w = spec_scale as u64 + (spec_scale as u64 >> 7); // 0..=256
        let ch = |k: usize| -> u32 {
            // base < 2^16 (Q8), dsum >> 24 < 2^39 (module docs): the product is below 2^55.
            let total = ((base[k] as u64 * (dsum[k] >> 24)) >> 8) + (((ssum[k] >> 16) * w) >> 8);
            (total >> 14).min(max as u64) as u32
        };
        [ch(0), ch(1), ch(2)]
    }
}

// ---------------------------------------------------------------------------------------------
// Matrices for the lit vertex shaders
// ---------------------------------------------------------------------------------------------

/// The matrices of the lit vertex shaders: model (to world space), model-view-projection, and
/// the normal matrix.
///
/// The normal matrix is the cofactor matrix of the model's upper 3x3 times the sign of its
/// determinant, scaled so that its largest entry is 1: proportional to the inverse transpose,
/// so normals stay perpendicular to surfaces under non-uniform scale and shear, and the
/// direction is all that matters (shaders renormalise). Its raw entries are within `±2^16`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transforms {
    model: Mat4,
    mvp: Mat4,
    normal: [[i32; 3]; 3],
}

impl Transforms {
    /// From the model matrix and the view-projection matrix (`mvp = view_proj · model`, formed
    /// in `f32`). The model must be affine (last row `0 0 0 1`) and invertible, else
    /// [`MatrixError::Degenerate`]; entries that do not fit Q16.16 are
    /// [`MatrixError::Float`].
    ///
    /// ```
    /// use fixel::shade::light::Transforms;
    /// use fixel::math::{Mat4F, MatrixError};
    /// let t = Transforms::new(&Mat4F::scale([2.0, 1.0, 1.0]).unwrap(), &Mat4F::IDENTITY).unwrap();
    /// assert_eq!(t.normal_matrix()[0][0], 1 << 15); // inverse transpose, largest entry 1
    /// assert_eq!(Transforms::new(&Mat4F::scale([0.0, 1.0, 1.0]).unwrap(), &Mat4F::IDENTITY), Err(MatrixError::Degenerate));
    /// ```
    pub fn new(model: &Mat4F, view_proj: &Mat4F) -> Result<Transforms, MatrixError> {
        let a = &model.0;
        for v in a.iter().flatten().chain(view_proj.0.iter().flatten()) {
            if v.is_nan() {
                return Err(MatrixError::Float(FloatError::NotANumber));
            }
            if v.is_infinite() {
                return Err(MatrixError::Float(FloatError::Infinite));
            }
        }
        if a[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(MatrixError::Degenerate);
        }
        let cof = [
            [
                a[1][1] * a[2][2] - a[1][2] * a[2][1],
                a[1][2] * a[2][0] - a[1][0] * a[2][2],
                a[1][0] * a[2][1] - a[1][1] * a[2][0],
            ],
            [
                a[0][2] * a[2][1] - a[0][1] * a[2][2],
                a[0][0] * a[2][2] - a[0][2] * a[2][0],
                a[0][1] * a[2][0] - a[0][0] * a[2][1],
            ],
            [
                a[0][1] * a[1][2] - a[0][2] * a[1][1],
                a[0][2] * a[1][0] - a[0][0] * a[1][2],
                a[0][0] * a[1][1] - a[0][1] * a[1][0],
            ],
        ];
        let det = a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2];
        let max = cof
            .iter()
            .flatten()
            .fold(0.0f32, |m, c| if c.abs() > m { c.abs() } else { m });
        if det == 0.0 || !det.is_finite() || max == 0.0 || !max.is_finite() {
            return Err(MatrixError::Degenerate);
        }
        let mut normal = [[0i32; 3]; 3];
        for (row, src) in normal.iter_mut().zip(cof.iter()) {
            for (d, s) in row.iter_mut().zip(src.iter()) {
                // |s| <= max, so the correctly rounded quotient is within [-1, 1].
                let v = if det < 0.0 { -s / max } else { s / max };
                *d = crate::math::to_scalar(v, 1.0)?.to_bits();
            }
        }
        Ok(Transforms {
            model: model.to_fixed()?,
            mvp: view_proj.mul(model).to_fixed()?,
            normal,
        })
    }

    /// The model matrix.
    pub const fn model(&self) -> Mat4 {
        self.model
    }

    /// The model-view-projection matrix.
    pub const fn mvp(&self) -> Mat4 {
        self.mvp
    }

    /// The normal matrix (raw Q16.16, entries within `±2^16`).
    pub const fn normal_matrix(&self) -> [[i32; 3]; 3] {
        self.normal
    }

    /// The world position of a model point (raw Q16.16, rounded like
    /// [`Mat4::transform_point`]); `None` beyond the position limit `2^14`, which the lanes
    /// and the lighting need.
    #[inline(always)]
    pub fn world_position(&self, p: Vec3) -> Option<[i32; 3]> {
        let m = self.model.to_bits();
        let (x, y, z) = (
            p.x.to_bits() as i64,
            p.y.to_bits() as i64,
            p.z.to_bits() as i64,
        );
        // The bound of `Mat4::transform_point`: each term < 2^61, the sum < 2^63.
        let row = |r: &[i32; 4]| -> Option<i32> {
            let acc = r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z + ((r[3] as i64) << 16);
            let v = (acc + (1 << 15)) >> 16;
            if (-(POSITION_RAW_LIMIT as i64)..=POSITION_RAW_LIMIT as i64).contains(&v) {
                Some(v as i32)
            } else {
                None
            }
        };
        Some([row(&m[0])?, row(&m[1])?, row(&m[2])?])
    }

    /// The world-space unit normal of a model normal (any `i32` components): the normal matrix
    /// times `n` (entries `<= 2^16`, so each sum is below `3·2^47` in `i64`), normalised.
    #[inline(always)]
    pub fn world_normal(&self, n: Vec3) -> Unit3 {
        let (x, y, z) = (
            n.x.to_bits() as i64,
            n.y.to_bits() as i64,
            n.z.to_bits() as i64,
        );
        let row = |r: &[i32; 3]| r[0] as i64 * x + r[1] as i64 * y + r[2] as i64 * z;
        normalize_wide([
            row(&self.normal[0]),
            row(&self.normal[1]),
            row(&self.normal[2]),
        ])
    }
}

// ---------------------------------------------------------------------------------------------
// Shaders
// ---------------------------------------------------------------------------------------------

/// `round(v) << 16` per channel: a colour as three Q16.16 lanes.
#[inline(always)]
fn color_lanes(c: Rgb888) -> [i32; 3] {
    [
        (c.r() as i32) << 16,
        (c.g() as i32) << 16,
        (c.b() as i32) << 16,
    ]
}

/// Flat lit, vertex side: the clip position and the world position in 3 lanes, which
/// [`FlatLitFs`] turns into one colour per face. Needs no normals.
///
/// A vertex whose world position is beyond the position limit is rejected (`None`).
#[derive(Debug, Clone, Copy)]
pub struct FlatLitVs {
    /// Model and model-view-projection matrices.
    pub transforms: Transforms,
}

impl VertexShader<3> for FlatLitVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let p = self.transforms.world_position(v.position)?;
        Some(ClipVertex {
            position: self.transforms.mvp.transform_point(v.position)?,
            varyings: p.map(Scalar::from_bits),
        })
    }
}

/// Flat lit, fragment side: in [`FragmentShader::prepare`] (once per triangle and tile) the
/// face normal comes from the three world positions ([`face_normal`]: counter-clockwise is
/// front), the face is lit once at its centroid, and the lanes are overwritten with that colour
/// at all three vertices, so the plane is constant; `inner` ([`GouraudFs`] by default,
/// `GouraudRgb565Fs` for Rgb565 targets) then writes it.
///
/// Clipped pieces of a triangle are coplanar: their normals differ only by the rounding of the
/// clipped world positions to Q16.16 (a direction change of about `2^-17` divided by the edge
/// length), far below what moves a colour by 1 LSB except for slivers, so with ambient and
/// directional diffuse light they get the same colour (tested with a triangle cut by the near
/// plane). Point lights and specular terms also depend on the lighting position, which is each
/// piece's own centroid, so there the pieces can differ.
///
/// `prepare` runs once per triangle and tile (a triangle that spans several tiles is lit once in
/// each, with the same result).
#[derive(Debug, Clone, Copy)]
pub struct FlatLitFs<const K: usize, F = GouraudFs> {
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
    /// The shader that writes the colour lanes.
    pub inner: F,
}

impl<const K: usize> FlatLitFs<K> {
    /// Writes through [`GouraudFs`].
    pub const fn new(lighting: Lighting<K>) -> Self {
        FlatLitFs {
            lighting,
            inner: GouraudFs,
        }
    }
}

impl<const K: usize, F> FlatLitFs<K, F> {
    /// The colour of the face with world positions `p` (raw Q16.16): what `prepare` writes.
    #[inline]
    pub fn face_color(&self, p: &[[i32; 3]; 3]) -> Rgb888 {
        let n = face_normal(p[0], p[1], p[2]);
        let c = p.map(clamp_position);
        // The centroid, within one raw unit: s·(2^32 + 2)/3 >> 32 with |s| <= 3·2^30, so the
        // product is below 2^62.
        let third = |k: usize| {
            let s = c[0][k] as i64 + c[1][k] as i64 + c[2][k] as i64;
            ((s * 0x5555_5556) >> 32) as i32
        };
        let centre = [third(0), third(1), third(2)];
        self.lighting.light_unit(self.lighting.base, 255, n, centre)
    }
}

impl<const K: usize, C, F: FragmentShader<3, C>> FragmentShader<3, C> for FlatLitFs<K, F> {
    const MAY_DISCARD: bool = F::MAY_DISCARD;
    const PREPARES: bool = true;

    #[inline]
    fn prepare(&self, lanes: &mut [[i32; 3]; 3]) {
        let c = color_lanes(self.face_color(lanes));
        *lanes = [c; 3];
        if F::PREPARES {
            self.inner.prepare(lanes);
        }
    }

    #[inline(always)]
    fn shade(&self, varyings: &[Scalar; 3]) -> Option<C> {
        self.inner.shade(varyings)
    }

    #[inline(always)]
    fn shade_span(&self, out: &mut [C], varyings: [Scalar; 3], steps: [Scalar; 3]) {
        self.inner.shade_span(out, varyings, steps)
    }
}

/// Gouraud lit: lights every vertex (world normal from the normal matrix, world position) with
/// the material's base colour, and passes the colour on as three lanes for [`GouraudFs`] or
/// `GouraudRgb565Fs`.
///
/// A vertex without a normal, or beyond the position limit in world space, is rejected
/// (`None`): give the mesh normals ([`vertex_normals`] computes them).
#[derive(Debug, Clone, Copy)]
pub struct GouraudLitVs<const K: usize> {
    /// Model, model-view-projection and normal matrices.
    pub transforms: Transforms,
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
}

impl<const K: usize> VertexShader<3> for GouraudLitVs<K> {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<3>> {
        let p = self.transforms.world_position(v.position)?;
        let n = self.transforms.world_normal(v.normal?);
        let c = self.lighting.light_unit(self.lighting.base, 255, n, p);
        Some(ClipVertex {
            position: self.transforms.mvp.transform_point(v.position)?,
            varyings: color_lanes(c).map(Scalar::from_bits),
        })
    }
}

/// Phong, vertex side: 7 lanes, the world unit normal (Q16.16, lanes 0..3), the world position
/// (lanes 3..6) and clip `w` (lane 6, the [`crate::shade::perspective`] convention).
///
/// A vertex without a normal, or beyond the position limit in world space, is rejected.
#[derive(Debug, Clone, Copy)]
pub struct PhongVs {
    /// Model, model-view-projection and normal matrices.
    pub transforms: Transforms,
}

impl VertexShader<7> for PhongVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<7>> {
        let p = self.transforms.world_position(v.position)?;
        let n = self.transforms.world_normal(v.normal?).to_vec3();
        let z = Scalar::ZERO;
        Some(with_clip_w(ClipVertex {
            position: self.transforms.mvp.transform_point(v.position)?,
            varyings: [
                n.x,
                n.y,
                n.z,
                Scalar::from_bits(p[0]),
                Scalar::from_bits(p[1]),
                Scalar::from_bits(p[2]),
                z,
            ],
        }))
    }
}

/// Phong, fragment side: renormalises the interpolated normal (lanes 0..3) and evaluates the
/// formula at the interpolated world position (lanes 3..6); lane 6 is ignored. Wrap it in
/// [`crate::shade::perspective::PerspectiveFs`] for perspective-correct lanes. Per fragment: two
/// normalisations (`n`, `v`) and per light one more (`h`; two for a point light), no division.
#[derive(Debug, Clone, Copy)]
pub struct PhongFs<const K: usize> {
    /// Lights, material and eye.
    pub lighting: Lighting<K>,
}

impl<const K: usize, C: From<Rgb888>> FragmentShader<7, C> for PhongFs<K> {
    const MAY_DISCARD: bool = false;

    #[inline]
    fn shade(&self, v: &[Scalar; 7]) -> Option<C> {
        let n = normalize([v[0].to_bits(), v[1].to_bits(), v[2].to_bits()]);
        let p = [v[3].to_bits(), v[4].to_bits(), v[5].to_bits()];
        Some(C::from(self.lighting.light_unit(
            self.lighting.base,
            255,
            n,
            p,
        )))
    }
}

// ---------------------------------------------------------------------------------------------
// Vertex normals
// ---------------------------------------------------------------------------------------------

/// Why [`vertex_normals`] failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalsError {
    /// `out` does not have one entry per position.
    LengthMismatch {
        /// Number of positions.
        positions: usize,
        /// Length of `out`.
        normals: usize,
    },
    /// Triangle `triangle` names a vertex past the end of the positions.
    IndexOutOfRange {
        /// The offending triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
    },
    /// A vertex is used by `2^24` triangles or more.
    TooManyTriangles {
        /// The vertex.
        vertex: usize,
    },
}

/// Triangle `t`'s indices (the caller checks `t` against the length).
const fn tri(indices: &Indices<'_>, t: usize) -> [u32; 3] {
    match indices {
        Indices::U16(s) => [s[t][0] as u32, s[t][1] as u32, s[t][2] as u32],
        Indices::U32(s) => s[t],
    }
}

const fn tri_count(indices: &Indices<'_>) -> usize {
    match indices {
        Indices::U16(s) => s.len(),
        Indices::U32(s) => s.len(),
    }
}

/// Vertex normals for a mesh without them: each vertex gets the normalised sum of the unit
/// normals ([`face_normal`]) of the triangles that use it, each triangle counted once (not
/// weighted by area or angle; degenerate triangles add nothing; a vertex no triangle uses gets
/// the zero vector). Computed once into `out`, one entry per position, as Q16.16 unit vectors.
/// A `const fn`, so normals of `static` meshes can be computed at compile time.
///
/// **Arithmetic.** Pass 1 counts each vertex's triangles into `out` and validates the indices;
/// with `b` the bits of the largest count (`< 2^24`), pass 2 adds the Q2.30 face normals
/// rounded to Q(30 - b): a sum of fewer than `2^b` terms of magnitude `<= 2^(30 - b)` stays below
/// `2^30`, so it cannot overflow the `i32` components of `out`. Pass 3 normalises each sum and
/// rounds it to Q16.16: every component is within 1 raw unit of the exact normalised sum of the
/// exact unit face normals (tested on a tetrahedron, a cube and a grid).
///
/// ```
/// use fixel::shade::light::vertex_normals;
/// use fixel::math::Vec3;
/// use fixel::mesh::Indices;
/// const O: i32 = 1 << 16;
/// static POS: [Vec3; 4] = [Vec3::from_bits(O, O, O), Vec3::from_bits(O, -O, -O), Vec3::from_bits(-O, O, -O), Vec3::from_bits(-O, -O, O)];
/// static TRI: [[u16; 3]; 4] = [[0, 2, 3], [0, 3, 1], [0, 1, 2], [1, 3, 2]];
/// // At compile time:
/// static NORMALS: [Vec3; 4] = {
///     let mut n = [Vec3::from_bits(0, 0, 0); 4];
///     match vertex_normals(&POS, Indices::U16(&TRI), &mut n) {
///         Ok(()) => n,
///         Err(_) => panic!("bad mesh"),
///     }
/// };
/// let k = 37837; // 65536 / sqrt(3), rounded: the normals point away from the centre
/// assert_eq!(NORMALS[0], Vec3::from_bits(k, k, k));
/// assert_eq!(NORMALS[3], Vec3::from_bits(-k, -k, k));
/// let mut short = [Vec3::default(); 3];
/// assert!(vertex_normals(&POS, Indices::U16(&TRI), &mut short).is_err());
/// ```
pub const fn vertex_normals(
    positions: &[Vec3],
    indices: Indices<'_>,
    out: &mut [Vec3],
) -> Result<(), NormalsError> {
    let n = positions.len();
    if out.len() != n {
        return Err(NormalsError::LengthMismatch {
            positions: n,
            normals: out.len(),
        });
    }
    let zero = Vec3::from_bits(0, 0, 0);
    let mut i = 0;
    while i < n {
        out[i] = zero;
        i += 1;
    }
    // Pass 1: validate, count the triangles of each vertex (in x).
    let t_len = tri_count(&indices);
    let mut t = 0;
    let mut max = 0i32;
    while t < t_len {
        let idx = tri(&indices, t);
        let mut k = 0;
        while k < 3 {
            let v = idx[k] as usize;
            if v >= n {
                return Err(NormalsError::IndexOutOfRange {
                    triangle: t,
                    index: idx[k],
                });
            }
            let c = out[v].x.to_bits() + 1;
            if c >= 1 << 24 {
                return Err(NormalsError::TooManyTriangles { vertex: v });
            }
            if c > max {
                max = c;
            }
            out[v] = Vec3::from_bits(c, 0, 0);
            k += 1;
        }
        t += 1;
    }
    let b = 32 - max.leading_zeros(); // max < 2^b, b <= 24
    i = 0;
    while i < n {
        out[i] = zero;
        i += 1;
    }
    // Pass 2: sums of the face normals in Q(30 - b).
    let half = if b == 0 { 0 } else { 1i32 << (b - 1) };
    t = 0;
    while t < t_len {
        let idx = tri(&indices, t);
        let p = [
            vec_bits(positions[idx[0] as usize]),
            vec_bits(positions[idx[1] as usize]),
            vec_bits(positions[idx[2] as usize]),
        ];
        let f = face_normal(p[0], p[1], p[2]).0;
        // |f| <= 2^30, so the rounded term is <= 2^(30 - b) in magnitude.
        let c = [(f[0] + half) >> b, (f[1] + half) >> b, (f[2] + half) >> b];
        let mut k = 0;
        while k < 3 {
            let v = idx[k] as usize;
            let s = vec_bits(out[v]);
            // Fewer than 2^b terms of at most 2^(30 - b): below 2^30 (see the docs).
            out[v] = Vec3::from_bits(
                s[0].wrapping_add(c[0]),
                s[1].wrapping_add(c[1]),
                s[2].wrapping_add(c[2]),
            );
            k += 1;
        }
        t += 1;
    }
    // Pass 3: normalise.
    i = 0;
    while i < n {
        out[i] = normalize(vec_bits(out[i])).to_vec3();
        i += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel_err(s: u64) -> f64 {
        let (r, k) = rsqrt(s);
        assert!(
            (1 << 30..=1 << 31).contains(&r) && (31..=62).contains(&k),
            "{s}"
        );
        let got = r as f64 / (k as f64).exp2();
        let want = 1.0 / (s as f64).sqrt();
        (got - want).abs() / want
    }

    #[test]
    fn rsqrt_relative_error_below_2_pow_minus_29_5() {
        let bound = (-29.5f64).exp2();
        let mut worst = 0f64;
        // Exhaustive for small s: every table interval at every exponent up to 2^20.
        for s in 1..1u64 << 20 {
            worst = worst.max(rel_err(s));
        }
        // Dense sweep over the whole range: every exponent, 4096 mantissas each, plus both
        // ends of every seed interval.
        for e in 0..64u32 {
            for j in 0..4096u128 {
                let s = (1u64 << e) + ((j << e) >> 12) as u64;
                worst = worst.max(rel_err(s));
            }
            for j in 0..=64u128 {
                let s = (1u128 << e) + ((j << e) >> 6);
                for s in [s - 1, s, s + 1] {
                    if s >= 1 && s <= u64::MAX as u128 {
                        worst = worst.max(rel_err(s as u64));
                    }
                }
            }
        }
        for s in [u64::MAX, 3 << 62, (3 << 62) - 1, 1 << 63, (1 << 63) - 1] {
            worst = worst.max(rel_err(s));
        }
        assert!(worst < bound, "{worst:e}");
    }

    #[test]
    fn seeds_are_within_2_pow_minus_9() {
        for (i, &y) in RSQRT_SEEDS.iter().enumerate() {
            let (a, b) = seed_interval(i);
            let y = y as f64 / 32768.0;
            for x in [a, b] {
                let e = (y * f64::sqrt(x) - 1.0).abs();
                assert!(e < 1.0 / 512.0 + 1.0 / 65536.0, "{i} {e}");
            }
        }
    }

    #[test]
    fn power_of_two_exponents_are_repeated_squaring() {
        for x in [0u32, 1, 12345, 1 << 29, 1_000_000_000, 1 << 30] {
            let mut r = x as u64;
            for k in 0..8 {
                assert_eq!(spec_pow(x, 1 << k) as u64, r, "{x} 2^{k}");
                r = (r * r + (1 << 29)) >> 30;
            }
        }
        assert_eq!(spec_pow(u32::MAX, 3), 1 << 30);
        assert_eq!(spec_pow(1 << 29, 0), 1 << 30);
    }

    #[test]
    fn worst_case_sums_do_not_overflow() {
        // 16 lights at full intensity, full weights, white base, every light along the normal:
        // overflow checks are on in the test profile.
        let mut lights = Lights::<MAX_LIGHTS>::new([Intensity::MAX; 3]);
        for _ in 0..MAX_LIGHTS {
            let l = Light::directional([0.0, 0.0, -1.0], [4.0; 3]).unwrap();
            lights.push(l).unwrap();
        }
        let m = Material::from_fixed(
            Rgb888::new(255, 255, 255),
            Intensity::MAX,
            Intensity::MAX,
            1,
        )
        .unwrap();
        let eye = Vec3::from_bits(0, 0, 1 << 30);
        let l = Lighting::new(&lights, &m, eye).unwrap();
        let n = normalize([0, 0, 1 << 16]);
        assert_eq!(l.evaluate(m.base(), 255, n, [0, 0, 0]), [256 << 16; 3]);
        assert_eq!(l.evaluate(m.base(), 255, n, [i32::MIN; 3]), [256 << 16; 3]);
        assert_eq!(
            l.shade([i32::MAX; 3], [i32::MAX; 3]),
            Rgb888::new(255, 255, 255)
        );
    }
}
