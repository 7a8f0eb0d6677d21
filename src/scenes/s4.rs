//! Benchmark scene S4 `effects-240` (`docs/scenes.md`): S3 on a microcontroller.
//!
//! S3's objects, materials, light, textures and static sky cube map ([`super::s3`]), at
//! 240x240 in 240x16 bands, Rgb565 with a 16-bit depth buffer, a 128x128 shadow map, exact
//! perspective, bilinear filtering and 2x2 PCF. Frame `k` (0..200) orbits the camera about the
//! world `+y` axis through the look-at point by `k·2π/200`, keeping its height and distance
//! (right-handed, from `+z` towards `+x`; frame 0 is S3's camera).
//!
//! Each [`Variant`] switches effects off with [`Effects`] and names the renderer
//! [`Features`] it needs ([`Variant::features`], equal to the plan's: tested), so that a
//! firmware image renders a variant with a [`Profile`](crate::scene::Profile) of exactly
//! those features.
//!
//! ```
//! use fixel::scene::Plan;
//! use fixel::scenes::s4::{self, Variant};
//! let s4 = s4::scene(Variant::All).unwrap();
//! let scene = s4.scene(50);
//! let plan = Plan::new(&scene, 2).unwrap();
//! assert_eq!(plan.features(), Variant::All.features());
//! assert_eq!(plan.memory().total(), 240 * 16 * 4 + 128 * 128 * 2 + 2 * 8);
//! ```

use super::s3::{self, S3};
use crate::mesh::MeshError;
use crate::scene::{Effects, Features, Scene};

/// Output width.
pub const WIDTH: u32 = 240;
/// Output height.
pub const HEIGHT: u32 = 240;
/// Band height (15 bands).
pub const BAND_HEIGHT: u32 = 16;
/// Shadow-map size (square).
pub const SHADOW_MAP_SIZE: u32 = 128;
/// Frames in one orbit.
pub const FRAME_COUNT: u32 = 200;
/// The frames measured on the Cortex-M targets.
pub const FRAMES: [u32; 4] = [0, 50, 100, 150];

/// A variant of S4, named as on the firmware report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Every effect.
    All,
    /// No shadow map.
    NoShadow,
    /// No reflection (the ball is Phong-shaded in its colour).
    NoReflection,
    /// No blending (the pane is alpha-tested).
    NoTransparency,
    /// No texture (the material colours).
    NoTexture,
    /// Gouraud instead of Phong.
    NoPhong,
    /// Every effect off: a lit Gouraud scene.
    None,
}

impl Variant {
    /// Every variant, in report order.
    pub const ALL: [Variant; 7] = [
        Variant::All,
        Variant::NoShadow,
        Variant::NoReflection,
        Variant::NoTransparency,
        Variant::NoTexture,
        Variant::NoPhong,
        Variant::None,
    ];

    /// The name on the report and in frame files (`s4-all`, `s4-no-shadow`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Variant::All => "s4-all",
            Variant::NoShadow => "s4-no-shadow",
            Variant::NoReflection => "s4-no-reflection",
            Variant::NoTransparency => "s4-no-transparency",
            Variant::NoTexture => "s4-no-texture",
            Variant::NoPhong => "s4-no-phong",
            Variant::None => "s4-none",
        }
    }

    /// The effect switches of the variant.
    pub const fn effects(self) -> Effects {
        let all = Effects::ALL;
        match self {
            Variant::All => all,
            Variant::NoShadow => Effects {
                shadows: false,
                ..all
            },
            Variant::NoReflection => Effects {
                reflections: false,
                ..all
            },
            Variant::NoTransparency => Effects {
                transparency: false,
                ..all
            },
            Variant::NoTexture => Effects {
                textures: false,
                ..all
            },
            Variant::NoPhong => Effects {
                phong: false,
                ..all
            },
            Variant::None => Effects::NONE,
        }
    }

    /// The renderer features the variant's frames use.
    ///
    /// Every variant: a 16-bit depth buffer and the general shader's exact perspective
    /// (Q11.21). The floor is Gouraud-lit; with textures it samples the Rgb565 checker
    /// (bilinear, repeat), with shadows it receives the 2x2-PCF shadow. The torus is Phong
    /// (Gouraud without Phong); the ball reflects the static sky (bilinear), or is Phong
    /// (Gouraud) without reflections. The pane is unlit, textured from RGBA8888 clamped
    /// texels, blended (alpha-tested without transparency).
    pub const fn features(self) -> Features {
        let fx = self.effects();
        let mut f = Features::Z16
            .union(Features::EXACT)
            .union(Features::GOURAUD)
            .union(Features::UNLIT);
        if fx.shadows {
            f = f.union(Features::SHADOWS).union(Features::SHADOW_PCF2X2);
        }
        if fx.textures {
            f = f
                .union(Features::TEXTURE_RGB565)
                .union(Features::TEXTURE_RGBA8888)
                .union(Features::REPEAT)
                .union(Features::CLAMP)
                .union(Features::BILINEAR);
        }
        if fx.reflections {
            f = f
                .union(Features::STATIC_REFLECTION)
                .union(Features::BILINEAR);
        }
        if fx.phong {
            f = f.union(Features::PHONG);
        }
        if fx.transparency {
            f = f.union(Features::BLEND);
        } else {
            f = f.union(Features::CUTOUT);
        }
        f
    }
}

/// S4: S3's description with S4's settings ([`scene`]); [`S4::scene`] places the camera.
#[derive(Debug, Clone, Copy)]
pub struct S4 {
    s3: S3,
}

/// The variant's S4.
pub fn scene(variant: Variant) -> Result<S4, MeshError> {
    let mut s3 = s3::scene(variant.effects())?;
    let s = &mut s3.settings;
    s.width = WIDTH;
    s.height = HEIGHT;
    s.tile_width = WIDTH;
    s.tile_height = BAND_HEIGHT;
    s.shadow_map_size = SHADOW_MAP_SIZE;
    Ok(S4 { s3 })
}

impl S4 {
    /// The scene at frame `frame` (taken modulo [`FRAME_COUNT`]).
    pub fn scene(&self, frame: u32) -> Scene<'_> {
        let mut scene = self.s3.scene();
        scene.camera.eye = eye(frame);
        scene
    }
}

/// The eye of frame `frame`: S3's eye turned by `frame·2π/200` about the vertical line through
/// the look-at point (IEEE `f64`, the same bits on every target).
pub fn eye(frame: u32) -> [f32; 3] {
    let k = frame % FRAME_COUNT;
    if k == 0 {
        return s3::EYE;
    }
    let a = 2.0 * core::f64::consts::PI * k as f64 / FRAME_COUNT as f64;
    let (sin, cos) = crate::mesh::generate::sin_cos(a);
    let t = s3::TARGET.map(|c| c as f64);
    let dx = s3::EYE[0] as f64 - t[0];
    let dz = s3::EYE[2] as f64 - t[2];
    [
        (t[0] + dx * cos + dz * sin) as f32,
        s3::EYE[1],
        (t[2] - dx * sin + dz * cos) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Plan;

    #[test]
    fn features_are_the_plans() {
        for v in Variant::ALL {
            let s4 = scene(v).unwrap();
            for frame in FRAMES {
                let plan = Plan::new(&s4.scene(frame), 2).unwrap();
                assert_eq!(plan.features(), v.features(), "{} frame {frame}", v.name());
            }
        }
    }

    #[test]
    fn the_orbit_keeps_height_and_distance() {
        assert_eq!(eye(0), s3::EYE);
        assert_eq!(eye(200), s3::EYE);
        let d = |e: [f32; 3]| {
            let (x, z) = (e[0] as f64, e[2] as f64 - s3::TARGET[2] as f64);
            (x * x + z * z).sqrt()
        };
        for k in [1, 50, 77, 100, 150, 199] {
            let e = eye(k);
            assert_eq!(e[1], s3::EYE[1]);
            assert!((d(e) - 3.5).abs() < 1e-6, "{k}: {e:?}");
        }
        // A quarter turn from +z towards +x.
        let e = eye(50);
        assert!((e[0] - 3.5).abs() < 1e-6 && e[2].abs() < 1e-6, "{e:?}");
    }
}
