//! The light and material model: intensities, directional and point lights, the light set,
//! and surface materials.
//!
//! **Input → output.** `f32` parameters (or fixed-point ones, in `const` context) are
//! validated once into [`Intensity`], [`Light`], [`Lights`] and [`Material`]; a
//! [`Lighting`](super::Lighting) folds them together for evaluation. Nothing here is
//! evaluated per pixel.
//!
//! # Formats
//!
//! | value | type | format | range |
//! |---|---|---|---|
//! | intensities `A, L` and weights `kd, ks` | [`Intensity`] | Q16.16 in `u32` | `[0, 4]`: raw `<= 2^18` |
//! | light positions, directions | [`Vec3`] | Q16.16 | positions within [`POSITION_LIMIT`](crate::math::POSITION_LIMIT) (`2^30` raw) |
//! | direction towards a directional light | [`Unit3`] | Q2.30 | `|c| <= 2^30` |
//! | base colour | [`Rgb888`] | 8 bits per channel | `0..=255` |
//! | specular exponent `e` | `u8` | integer | `1..=255` |
//!
//! At most [`MAX_LIGHTS`] lights: the sums of [`Lighting`](super::Lighting) are bounded for
//! that many (its bit budget).

use super::unit::{normalize31, Unit3};
use crate::math::{FloatError, Vec3};
use embedded_graphics_core::pixelcolor::Rgb888;

/// The most lights a [`Lights`] can hold (a compile-time check on its capacity `K`); the bit
/// budget of [`Lighting`](super::Lighting) assumes it.
pub const MAX_LIGHTS: usize = 16;

/// Positions are clamped to `±2^30` raw (the position limit, `2^14`) before lighting.
pub(super) const POSITION_RAW_LIMIT: i32 = 1 << 30;

/// Why a light, a material or a lighting set-up was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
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

impl core::fmt::Display for LightError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LightError::Float(e) => write!(
                f,
                "a light or material parameter is unusable (intensities and weights 0..=4, \
                 positions within ±16384): {e}"
            ),
            LightError::ZeroDirection => f.write_str("a directional light has a zero direction"),
            LightError::Exponent => f.write_str("the specular exponent is 0, it must be 1..=255"),
            LightError::Full => f.write_str("more lights than the light set holds"),
            LightError::PositionOutOfRange => {
                f.write_str("a position (eye or point light) is beyond ±16384")
            }
        }
    }
}

impl core::error::Error for LightError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            LightError::Float(e) => Some(e),
            _ => None,
        }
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
#[non_exhaustive]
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
    pub(super) source: LightSource,
    /// `normalize(-travel)` for a directional light; zero for a point light.
    pub(super) to_light: Unit3,
    pub(super) color: [Intensity; 3],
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

pub(super) const fn vec_bits(v: Vec3) -> [i32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

pub(super) const fn within_limit(v: Vec3) -> bool {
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
    /// `exponent` (`1..=255`; integers only, see [`spec_pow`](super::spec_pow)).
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
