//! What a renderer's code can draw, chosen where the compiler sees it.
//!
//! A [`Scene`](super::Scene) is data: its materials, lights and settings are read at run time,
//! so a renderer that accepts any scene must contain every pixel loop any scene could call
//! for (every shading model, texture format, filter, wrap mode, perspective mode, depth
//! format and shadow filter, each monomorphised: about 600 raster loops). A firmware image
//! knows which scene it renders. It names the [`Features`] that scene needs in a
//! [`Profile`] and renders with [`render_with`](super::render_with); every feature that is
//! not in the profile is a `const` `false` in the renderer, so its branches, pixel loops,
//! shaders and passes are not generated at all: a profile without shadows has no shadow pass,
//! no shadow lookup and no shadow-map filter in its image.
//!
//! # Why a profile type of constant features
//!
//! - **One description of a scene.** The scene stays the same data for the host simulator
//!   (which renders any scene with [`Everything`]) and for firmware (which renders its own
//!   with its own profile). Nothing about a scene is written twice.
//! - **The check is exact.** [`Plan::features`](super::Plan::features) says which features a
//!   planned frame uses; [`render_with`](super::render_with) refuses, before any pixel is drawn
//!   and with [`SceneError::NotCompiled`](super::SceneError::NotCompiled) naming what is
//!   missing, a plan that needs a feature its profile lacks. A profile larger than the plan
//!   renders the same pixels (tested), only its image is larger.
//! - **Features are bits, not types.** A type per effect (a builder whose type grows with every
//!   effect) would make the renderer's signature as long as the effect list and every
//!   combination a distinct API. Bits in an associated `const` cost nothing at run time (each
//!   test folds to `true` or `false` when the renderer is monomorphised), compose with
//!   [`Features::union`] in `const` context, and are printed by the simulator
//!   (`fixel plan`) for the scene at hand.
//!
//! ```
//! use fixel::scene::{Features, Profile};
//! /// A lit, textured scene with a 16-bit depth buffer and exact perspective.
//! struct Dashboard;
//! impl Profile for Dashboard {
//!     const FEATURES: Features = Features::GOURAUD
//!         .union(Features::TEXTURE_RGB565)
//!         .union(Features::BILINEAR)
//!         .union(Features::REPEAT)
//!         .union(Features::EXACT)
//!         .union(Features::Z16);
//! }
//! assert!(Dashboard::FEATURES.contains(Features::GOURAUD));
//! assert!(!Dashboard::FEATURES.contains(Features::SHADOWS));
//! ```

use core::fmt;

/// A set of renderer features (a bit set; [module docs](self)).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Features(u32);

macro_rules! features {
    ($($(#[$doc:meta])* $name:ident = $bit:expr;)*) => {
        impl Features {
            $($(#[$doc])* pub const $name: Features = Features(1 << $bit);)*
            /// Every feature.
            pub const ALL: Features = Features(0 $(| (1 << $bit))*);
            /// Each feature with its name, in bit order.
            pub const NAMED: &'static [(&'static str, Features)] =
                &[$((stringify!($name), Features::$name)),*];
        }
    };
}

features! {
    /// Unlit draws: the material or texture colour as it is.
    UNLIT = 0;
    /// Unlit draws of the mesh's vertex colours.
    VERTEX_COLORS = 1;
    /// Flat shading: one lighting evaluation per face.
    FLAT = 2;
    /// Gouraud shading: lighting per vertex.
    GOURAUD = 3;
    /// Phong shading: lighting per fragment.
    PHONG = 4;
    /// Shadow maps: the shadow pass and the lookup in receiving draws.
    SHADOWS = 5;
    /// Shadow lookups with one comparison.
    SHADOW_SINGLE = 6;
    /// Shadow lookups with 2x2 percentage-closer filtering.
    SHADOW_PCF2X2 = 7;
    /// Shadow lookups with 3x3 percentage-closer filtering.
    SHADOW_PCF3X3 = 8;
    /// Reflections of a static cube map.
    STATIC_REFLECTION = 9;
    /// Reflections of an environment map rendered every frame (six more views).
    DYNAMIC_REFLECTION = 10;
    /// Alpha-tested draws (cut-outs).
    CUTOUT = 11;
    /// Alpha-blended draws, sorted back to front.
    BLEND = 12;
    /// Rgb565 textures.
    TEXTURE_RGB565 = 13;
    /// Rgb888 textures.
    TEXTURE_RGB888 = 14;
    /// 8-bit grey textures.
    TEXTURE_GRAY8 = 15;
    /// RGBA8888 textures.
    TEXTURE_RGBA8888 = 16;
    /// ARGB4444 textures.
    TEXTURE_ARGB4444 = 17;
    /// 8-bit palette textures.
    TEXTURE_PALETTE8 = 18;
    /// Nearest-texel filtering (textures and cube maps).
    NEAREST = 19;
    /// Bilinear filtering (textures and cube maps).
    BILINEAR = 20;
    /// Repeating texture coordinates.
    REPEAT = 21;
    /// Texture coordinates clamped to the edge.
    CLAMP = 22;
    /// Mirrored repeating texture coordinates.
    MIRROR = 23;
    /// Screen-linear interpolation in the general shader.
    AFFINE = 24;
    /// Perspective correction every 16 pixels.
    EVERY16 = 25;
    /// Perspective correction every 8 pixels.
    EVERY8 = 26;
    /// Exact perspective correction with Q11.21 lanes.
    EXACT = 27;
    /// Exact perspective correction with Q16.16 lanes.
    EXACT_Q16 = 28;
    /// A 16-bit depth buffer.
    Z16 = 29;
    /// A 32-bit depth buffer.
    Z32 = 30;
    /// No depth buffer: triangles sorted back to front.
    PAINTER = 31;
}

impl Features {
    /// No feature.
    pub const NONE: Features = Features(0);

    /// Both sets.
    pub const fn union(self, other: Features) -> Features {
        Features(self.0 | other.0)
    }

    /// This set without `other`'s features.
    pub const fn without(self, other: Features) -> Features {
        Features(self.0 & !other.0)
    }

    /// Whether every feature of `other` is in this set.
    pub const fn contains(self, other: Features) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether the sets share a feature.
    pub const fn intersects(self, other: Features) -> bool {
        self.0 & other.0 != 0
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The raw bits (bit `i` is the `i`-th entry of [`Features::NAMED`]).
    pub const fn bits(self) -> u32 {
        self.0
    }
}

impl fmt::Debug for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Features({self})")
    }
}

/// The feature names joined by ` | ` (`NONE` for the empty set), as in Rust source:
/// `Features::GOURAUD.union(Features::Z16)` prints `GOURAUD | Z16`.
impl fmt::Display for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("NONE");
        }
        let mut first = true;
        for (name, bit) in Features::NAMED {
            if self.contains(*bit) {
                if !first {
                    f.write_str(" | ")?;
                }
                f.write_str(name)?;
                first = false;
            }
        }
        Ok(())
    }
}

/// The features a renderer is compiled with ([module docs](self)).
pub trait Profile {
    /// What the renderer can draw.
    const FEATURES: Features;

    /// Whether draws of up to 7 lanes keep a 16-slot vertex cache per draw and tile: a vertex
    /// shared by neighbouring triangles is shaded about twice per tile instead of six times,
    /// for 768 bytes of stack while such a draw runs. The pixels are the same either way
    /// (a cached vertex holds the bits the shader computes again). On by default; a firmware
    /// image whose stack has no 768 bytes to spare turns it off.
    const VERTEX_CACHE: bool = true;
}

/// Every feature: renders any scene (the host simulator's profile).
#[derive(Debug, Clone, Copy, Default)]
pub struct Everything;

impl Profile for Everything {
    const FEATURES: Features = Features::ALL;
}

/// `P`'s features contain `f` (a constant after monomorphisation).
#[inline(always)]
pub(crate) const fn has<P: Profile>(f: Features) -> bool {
    P::FEATURES.contains(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::fmt::Write;

    #[test]
    fn names_follow_bits() {
        assert_eq!(Features::NAMED.len(), 32);
        for (i, (_, f)) in Features::NAMED.iter().enumerate() {
            assert_eq!(f.bits(), 1 << i);
        }
        assert_eq!(Features::ALL.bits(), u32::MAX);
    }

    #[test]
    fn set_operations_and_display() {
        let f = Features::GOURAUD.union(Features::Z16);
        assert!(f.contains(Features::GOURAUD) && !f.contains(Features::PHONG));
        assert!(f.intersects(Features::Z16.union(Features::Z32)));
        assert_eq!(f.without(Features::Z16), Features::GOURAUD);
        let mut s = heapless::String::<64>::new();
        write!(s, "{f}").unwrap();
        assert_eq!(s.as_str(), "GOURAUD | Z16");
        s.clear();
        write!(s, "{}", Features::NONE).unwrap();
        assert_eq!(s.as_str(), "NONE");
    }
}
