//! The lighting formula: lights, material and eye folded into a [`Lighting`], evaluated for a
//! normal and a position.
//!
//! **Input → output.** [`Lighting::new`] takes [`Lights`], a [`Material`] and the eye position
//! (once per frame, or whenever one of them changes); [`Lighting::shade`],
//! [`Lighting::light_with`] and [`Lighting::light_unit`] evaluate the formula below for a
//! normal and a world position and return an [`Rgb888`]; [`Lighting::evaluate`] and
//! [`Lighting::evaluate_split`] return it before rounding. Integer arithmetic only.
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
//! Per light, the diffuse colour is `kd·L_i` and the specular colour `255·ks·L_i`. The specular
//! term is not gated by `n·l > 0`. A face drawn from behind (culling off) keeps its normal,
//! which points away from the viewer: there is no two-sided lighting.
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
//! The unit vectors, dot products and powers are bounded in [`super::unit`]. Then:
//!
//! - **Diffuse sum** (Q8.24 × Q2.30 = Q54): `A_c·2^38 <= 2^56`, each `D·d <= 2^58`, at most
//!   [`MAX_LIGHTS`](super::MAX_LIGHTS) = 16 lights: `< 2^62 + 2^56 < 2^63` in `u64`. Shifted to Q30 (`< 2^39`) and
//!   multiplied by the base `B_c` with 8 fraction bits (`<= 255·2^8 < 2^16`,
//!   [`Lighting::evaluate_q8`]): `< 2^55`, shifted back by 8: `< 2^47`. (`D` keeps 24 fraction
//!   bits so that its rounding, `2^-25·255` colour units per light, stays far below the error
//!   bound with 16 lights.)
//! - **Specular sum** (Q46): each `S·x^e < 2^58`, 16 lights `< 2^62` in `u64`. Shifted to Q30
//!   (`< 2^46`), times `256·w <= 256` and shifted back by 8: `< 2^46`.
//! - **Total** `< 2^47 + 2^46 < 2^48` (Q30 colour units), then `>> 14` to Q16.16, saturated at
//!   `2^24` (256.0), rounded half up to an integer and saturated to 255.
//!
//! # Accuracy
//!
//! [`Lighting::evaluate`] differs from the `f64` evaluation of the formula on the same inputs
//! (the stored parameters, exact normalisations) by at most
//! `EVALUATE_ERROR + Σ_i e·S_ic·2^-25 / |l_i + v|` colour units, [`EVALUATE_ERROR`] = `2^-7`.
//! The first term covers the rounding of `D`, `S`, the dot products and the sums (below
//! `2^-10` with 16 lights at full intensity); the second the error of the unit vectors
//! (`2^-28` each) and of [`spec_pow`], amplified by the slope of `x^e` and by the conditioning
//! of `h = normalize(l + v)`, which is poor only when the light is almost opposite the eye
//! (`|l + v|` near 0; for `e = 32`, `255·ks·L = 255` the term is `2^-12 / |l + v|`).
//! Tested on 60,000 random cases (0 to 4 directional and point lights, every exponent,
//! normals of length `2^-12` to `2^6`, texel bases, specular-map values): worst error
//! `8·10^-5` colour units; and for `|l + v|` down to `2^-11`. So the [`Rgb888`] result is the
//! correctly rounded `f64` value, or 1 off where that value is within the allowance of a
//! rounding tie: **at most 1 LSB per channel**.

use super::model::POSITION_RAW_LIMIT;
use super::model::{vec_bits, within_limit, Intensity, LightError, LightSource, Lights, Material};
use super::unit::{normalize, normalize31, spec_pow, Unit3};
use crate::math::Vec3;
use embedded_graphics_core::pixelcolor::{Rgb888, RgbColor};

/// The constant part of [`Lighting::evaluate`]'s error bound against the `f64` formula, in colour
/// units; the bound adds a term for the specular slope (module docs, accuracy; tested).
pub const EVALUATE_ERROR: f64 = 1.0 / 128.0;

/// One light with the material folded in (what [`Lighting`] keeps per light).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PreparedLight {
    point: bool,
    /// Directional: the unit vector towards the light (Q2.30). Point: its position (Q16.16).
    vec: [i32; 3],
    /// `D_c = round(kd·L_c)`, Q8.24, `<= 2^28`.
    diffuse: [u32; 3],
    /// `S_c = round(255·ks·L_c)`, Q16.16 colour units, `< 2^28`.
    specular: [u32; 3],
}

const NO_LIGHT: PreparedLight = PreparedLight {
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
    lights: [PreparedLight; K],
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
pub(super) fn clamp_position(p: [i32; 3]) -> [i32; 3] {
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
            material.diffuse().to_bits() as u64,
            material.specular().to_bits() as u64,
        );
        let mut out = Lighting {
            base: material.base(),
            ambient: lights.ambient().map(Intensity::to_bits),
            exponent: material.exponent(),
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
            *dst = PreparedLight {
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

    /// The Q54 diffuse and Q46 specular sums over the lights (module docs, bit budget).
    #[inline(always)]
    fn sums(&self, n: Unit3, p: [i32; 3]) -> ([u64; 3], [u64; 3]) {
        let p = clamp_position(p);
        let v = if self.specular {
            diff(self.eye, p)
        } else {
            Unit3::ZERO
        };
        // Q54 and Q46 sums (module docs, bit budget).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::light::{Light, MAX_LIGHTS};

    #[test]
    fn errors_say_what_is_wrong() {
        extern crate std;
        use crate::shade::light::{LightError, NormalsError};
        use std::string::ToString;
        assert_eq!(
            LightError::Exponent.to_string(),
            "the specular exponent is 0, it must be 1..=255"
        );
        let nan = LightError::Float(crate::math::FloatError::NotANumber);
        assert_eq!(
            nan.to_string(),
            "a light or material parameter is unusable (intensities and weights 0..=4, \
             positions within ±16384): the value is NaN"
        );
        assert!(core::error::Error::source(&nan).is_some());
        let e = NormalsError::LengthMismatch {
            positions: 4,
            normals: 3,
        };
        assert_eq!(
            e.to_string(),
            "3 normals for 4 positions: one per position is needed"
        );
        let e = crate::shade::shadow::ShadowError::StorageTooSmall {
            needed: 4096,
            given: 16,
        };
        assert_eq!(
            e.to_string(),
            "16 shadow texels given, the map (or band) needs 4096"
        );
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
