//! The caster pass: the casters' depth from the light, drawn through the ordinary pipeline into
//! caller-provided 16-bit texels, with no colour at all.
//!
//! **Input → output.** Casters (meshes with [`CasterVs`], or any vertex source giving light
//! clip coordinates) → [`ShadowMap`] texels: each covered texel centre keeps the nearest
//! caster's depth as a [`Depth16`] value (`Less` test with writes; clipping and the top-left
//! rule as for any draw). [`ShadowMap::into_view`] ends the pass and hands the texels to the
//! lookup ([`ShadowView`]).
//!
//! # Formats
//!
//! | value | format | range |
//! |---|---|---|
//! | caster clip position | Q16.16, `w = 1` | `|x|, |y|, |z| <= 1` inside the bounds |
//! | texel | `u16`, [`Depth16`] stored value | `[1, 65534]`; `65535` ([`CLEAR`]) = nothing drawn |
//!
//! # Culling in the shadow pass
//!
//! [`ShadowMap::draw`] takes a [`CullMode`]. `CullMode::None` (the recommendation) stores the
//! nearest surface whatever its facing and works with open geometry (a single quad, a floor),
//! relying on the bias against acne. `CullMode::Front` stores only surfaces facing away from
//! the light: lit surfaces of closed meshes then never compare against themselves (no acne
//! there even without bias), but open casters facing the light cast no shadow at all.
//!
//! # RAM, and rendering in bands
//!
//! | map | full map | band of 16 rows |
//! |---|---:|---:|
//! | 64² | 8 KB | 2 KB |
//! | 128² | 32 KB | 4 KB |
//! | 256² | **128 KB** | 8 KB |
//! | 512² | 512 KB | 16 KB |
//!
//! A full map is `2 · size²` bytes: at 256² it does not fit a 64 KB MCU beside the frame's
//! tile buffers. The colour slice of the pass is `()` (zero bytes) and the pass needs no
//! storage besides the texels and the pipeline's usual stack; [`ShadowMap`] itself is 160
//! bytes on a 64-bit host, [`LightSpace`] 80, [`ShadowView`] 40. The options, in order of
//! preference:
//!
//! 1. a smaller map (128² = 32 KB): shadows at half the resolution, same cost per frame;
//! 2. a **band** of the map ([`ShadowMap::banded`], `2 · size · rows` bytes): the pass runs
//!    once per band ([`ShadowMap::set_band`]) and draws every caster again (geometry cost ×
//!    bands; the texel work in total is unchanged). A band's texels are the same bits as the
//!    full map's rows (tested). The lookup reads only the band and treats other rows as lit,
//!    so for each screen tile the caller renders the band holding the map rows its receivers
//!    project to ([`ShadowView::rows_for`] adds the filter's reach), then draws that tile: one
//!    shadow pass per screen tile, and the band must be tall enough for the rows any one tile
//!    needs (rows beyond it read as lit). That pays when screen tiles project onto few map
//!    rows (a light across the screen's rows); a light whose rows span the whole map in every
//!    tile gains nothing.
//! 3. 8-bit depth (half the RAM) would need a `Depth8` format in [`crate::pipeline::depth`]; at 255
//!    levels over the depth range its constant bias is at least one level, i.e. `1/255` of
//!    the depth range. Not implemented.

use super::filter::ShadowFilter;
use super::light_space::LightSpace;
use super::view::ShadowView;
use super::{ShadowBias, ShadowError, CLEAR};
use crate::math::{Mat4, Scalar};
use crate::mesh::{Mesh, VertexAttributes};
use crate::pipeline::assemble::{draw_in, LessDepth};
use crate::pipeline::raster::TileView;
use crate::pipeline::viewport::MAX_SCREEN_SIZE;
use crate::pipeline::CullMode;
use crate::pipeline::DepthState;
use crate::pipeline::{ClipVertex, FragmentShader, VertexShader};
use crate::pipeline::{Depth16, Stats};
use crate::pipeline::{OnTheFly, RenderState, VertexSource};
use crate::pipeline::{SubPixelBits, Viewport};
use core::ops::Range;

/// The shadow pass's vertex shader: `light · (model · p)`, the world position rounded to
/// Q16.16 in between exactly as [`LightSpace::world_position`] does. No varyings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CasterVs {
    /// Model-to-world matrix (affine).
    pub model: Mat4,
    /// The light's view-projection ([`LightSpace::matrix`]).
    pub light: Mat4,
}

impl VertexShader<0> for CasterVs {
    #[inline]
    fn shade(&self, v: &VertexAttributes) -> Option<ClipVertex<0>> {
        let world = LightSpace::world_position(&self.model, v.position)?;
        let position = self.light.transform_clip(world)?;
        Some(ClipVertex {
            position,
            varyings: [],
        })
    }
}

/// The depth-only fragment shader of the pass: colour type `()`, never discards, shades
/// nothing.
#[derive(Debug, Clone, Copy)]
struct DepthOnly;

impl<const N: usize> FragmentShader<N, ()> for DepthOnly {
    const MAY_DISCARD: bool = false;
    #[inline(always)]
    fn shade(&self, _: &[Scalar; N]) -> Option<()> {
        Some(())
    }
    #[inline(always)]
    fn shade_span(&self, _: &mut [()], _: [Scalar; N], _: [Scalar; N]) {}
}

/// Work done by shadow passes (summed over the draws since the last clear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct ShadowStats {
    /// Triangles read from index buffers.
    pub triangles_in: u32,
    /// Triangles (or clipped pieces) set up and rasterized.
    pub triangles_rasterized: u32,
    /// Covered texel centres that were depth-tested.
    pub texels_tested: u32,
    /// Depth writes (a texel overwritten by a nearer caster counts each time).
    pub texels_written: u32,
}

impl ShadowStats {
    fn add(&mut self, o: &ShadowStats) {
        self.triangles_in = self.triangles_in.saturating_add(o.triangles_in);
        self.triangles_rasterized = self
            .triangles_rasterized
            .saturating_add(o.triangles_rasterized);
        self.texels_tested = self.texels_tested.saturating_add(o.texels_tested);
        self.texels_written = self.texels_written.saturating_add(o.texels_written);
    }
}

/// A shadow map over caller-provided texels: the whole `size x size` map, or a band of its
/// rows ([`ShadowMap::banded`]).
///
/// ```
/// use fixel::math::{Mat4, Scalar, Vec3};
/// use fixel::mesh::{Indices, Mesh};
/// use fixel::pipeline::CullMode;
/// use fixel::shade::shadow::{LightSpace, SingleTap, Pcf2x2, ShadowMap};
///
/// // A unit quad at height 1 facing up, lit from above; bounds: a sphere of radius 4.
/// static QUAD: [Vec3; 4] = [
///     Vec3::from_bits(-1 << 15, 1 << 16, 1 << 15),
///     Vec3::from_bits(1 << 15, 1 << 16, 1 << 15),
///     Vec3::from_bits(1 << 15, 1 << 16, -(1 << 15)),
///     Vec3::from_bits(-1 << 15, 1 << 16, -(1 << 15)),
/// ];
/// static TRI: [[u16; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
/// let occluder = Mesh::new(&QUAD, Indices::U16(&TRI)).unwrap();
/// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
/// let mut texels = [0u16; 64 * 64]; // 8 KB
/// let mut map = ShadowMap::new(&mut texels, 64, sun).unwrap();
/// let stats = map.draw(&occluder, &sun.caster(Mat4::IDENTITY), CullMode::None);
/// // The quad spans 1/8 of the map's 8-unit extent each way: 8 x 8 texel centres.
/// assert_eq!(stats.texels_written, 64);
///
/// let up = Scalar::ONE; // n·l of a floor facing the light
/// let under = sun.lanes(Vec3::from_f32(0.0, 0.0, 0.0).unwrap());
/// let beside = sun.lanes(Vec3::from_f32(2.0, 0.0, 0.0).unwrap());
/// assert_eq!(map.visibility::<SingleTap>(&under, up), 0);
/// // The pass is over: a shared, `Copy` view for fragment shaders.
/// let view = map.into_view();
/// assert_eq!(view.visibility::<Pcf2x2>(&beside, up), 255);
/// ```
pub struct ShadowMap<'a> {
    texels: &'a mut [u16],
    light: LightSpace,
    viewport: Viewport,
    size: u32,
    row0: u32,
    /// Rows of storage (the band height); the band is `row0 .. min(row0 + rows, size)`.
    rows: u32,
    /// Depth16 lane units per texel per unit of `tan θ` (module docs, "The bias").
    slope_unit: u64,
    bias: ShadowBias,
    /// `min(slope_unit · bias.slope >> 8, 2^40)`.
    slope_k: u64,
    stats: ShadowStats,
}

impl core::fmt::Debug for ShadowMap<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ShadowMap")
            .field("size", &self.size)
            .field("row0", &self.row0)
            .field("rows", &self.rows)
            .field("texels", &self.texels.len())
            .finish_non_exhaustive()
    }
}

impl<'a> ShadowMap<'a> {
    /// A full `size x size` map (`1 <= size <= 4096`) over `texels` (at least `size²`),
    /// cleared, with the default bias.
    pub fn new(texels: &'a mut [u16], size: u32, light: LightSpace) -> Result<Self, ShadowError> {
        Self::banded(texels, size, size, light)
    }

    /// A band of `rows` map rows (`1 <= rows <= size`) over `texels` (at least `size · rows`),
    /// starting at row 0 and cleared; move it with [`ShadowMap::set_band`].
    ///
    /// ```
    /// use fixel::shade::shadow::{LightSpace, ShadowError, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 256 * 16]; // 8 KB for a 256x256 map, 16 rows at a time
    /// let mut band = ShadowMap::banded(&mut texels, 256, 16, sun).unwrap();
    /// band.set_band(240).unwrap();
    /// assert_eq!(band.band(), 240..256);
    /// assert_eq!(band.set_band(256).err(), Some(ShadowError::Band));
    /// ```
    pub fn banded(
        texels: &'a mut [u16],
        size: u32,
        rows: u32,
        light: LightSpace,
    ) -> Result<Self, ShadowError> {
        if size == 0 || size > MAX_SCREEN_SIZE {
            return Err(ShadowError::MapSize);
        }
        if rows == 0 || rows > size {
            return Err(ShadowError::Band);
        }
        let needed = (size * rows) as usize;
        if texels.len() < needed {
            return Err(ShadowError::StorageTooSmall {
                needed,
                given: texels.len(),
            });
        }
        let viewport =
            Viewport::new(size, size, SubPixelBits::DEFAULT).map_err(|_| ShadowError::MapSize)?;
        // (2^32 - 3·2^16) · ratio < 2^32 · 2^23: fits u64.
        let slope_unit =
            ((((1u64 << 32) - 3 * (1 << 16)) * light.ratio as u64) >> 16).div_ceil(size as u64);
        let mut map = ShadowMap {
            texels: &mut texels[..needed],
            light,
            viewport,
            size,
            row0: 0,
            rows,
            slope_unit,
            bias: ShadowBias::DEFAULT,
            slope_k: 0,
            stats: ShadowStats::default(),
        };
        map.set_bias(ShadowBias::DEFAULT);
        map.clear();
        Ok(map)
    }

    /// Sets the lookup's bias (`slope` is clamped to `2^16`).
    pub fn set_bias(&mut self, bias: ShadowBias) {
        let slope = bias.slope.min(1 << 16);
        self.bias = ShadowBias { slope, ..bias };
        self.slope_k = (self.slope_unit.saturating_mul(slope as u64) >> 8).min(1 << 40);
    }

    /// The lookup's bias.
    pub fn bias(&self) -> ShadowBias {
        self.bias
    }

    /// Clears the band to [`CLEAR`] and resets the statistics.
    pub fn clear(&mut self) {
        self.texels.fill(CLEAR);
        self.stats = ShadowStats::default();
    }

    /// Moves the band to start at map row `row0` (`< size`) and clears it and the statistics;
    /// the last band of a map may be cut short ([`ShadowMap::band`]).
    pub fn set_band(&mut self, row0: u32) -> Result<(), ShadowError> {
        if row0 >= self.size {
            return Err(ShadowError::Band);
        }
        self.row0 = row0;
        self.clear();
        Ok(())
    }

    /// The map rows held: `row0 .. min(row0 + rows, size)`.
    pub fn band(&self) -> Range<u32> {
        self.row0..(self.row0 + self.rows).min(self.size)
    }

    /// Map side in texels.
    pub fn size(&self) -> u32 {
        self.size
    }

    /// The light.
    pub fn light(&self) -> &LightSpace {
        &self.light
    }

    /// The band's texels, row-major from its first row (`size` per row).
    pub fn texels(&self) -> &[u16] {
        let n = (self.band().len() as u32 * self.size) as usize;
        &self.texels[..n.min(self.texels.len())]
    }

    /// Work done since the last clear.
    pub fn stats(&self) -> &ShadowStats {
        &self.stats
    }

    /// The viewport of the shadow pass (`size x size`, 8 sub-pixel bits), e.g. for a
    /// [`ShadedMesh`](crate::pipeline::ShadedMesh) drawn with [`ShadowMap::draw_source`].
    pub fn viewport(&self) -> &Viewport {
        &self.viewport
    }

    /// Draws `mesh` into the band with `vs` (which must output light clip coordinates, e.g.
    /// [`LightSpace::caster`]): depth only, `Less` test with writes, face culling `cull`
    /// (module docs). Returns this draw's work, also added to [`ShadowMap::stats`].
    pub fn draw<const N: usize, VS: VertexShader<N>>(
        &mut self,
        mesh: &Mesh<'_>,
        vs: &VS,
        cull: CullMode,
    ) -> ShadowStats {
        self.draw_source(&OnTheFly { mesh, shader: vs }, cull)
    }

    /// [`ShadowMap::draw`] from any vertex source.
    pub fn draw_source<const N: usize, S: VertexSource<N>>(
        &mut self,
        src: &S,
        cull: CullMode,
    ) -> ShadowStats {
        let band = self.band();
        let n = (band.len() as u32 * self.size) as usize;
        // Zero-sized colour: the slice takes no memory whatever its length.
        let mut units = [(); (MAX_SCREEN_SIZE * MAX_SCREEN_SIZE) as usize];
        let (Some(color), Some(depth)) = (units.get_mut(..n), self.texels.get_mut(..n)) else {
            return ShadowStats::default();
        };
        let mut view = TileView {
            color,
            depth,
            x0: 0,
            y0: band.start as i32,
            x1: self.size as i32,
            y1: band.end as i32,
        };
        let state = RenderState {
            cull,
            depth: DepthState::DEFAULT,
        };
        let mut stats = Stats::default();
        draw_in::<N, Depth16, LessDepth<true>, S, DepthOnly, ()>(
            &self.viewport,
            &mut view,
            src,
            &DepthOnly,
            &state,
            &mut stats,
        );
        let s = ShadowStats {
            triangles_in: stats.triangles_in,
            triangles_rasterized: stats.triangles_rasterized,
            texels_tested: stats.fragments_tested,
            texels_written: stats.fragments_passed,
        };
        self.stats.add(&s);
        s
    }

    /// The lookup's view of the map ([`ShadowView`]).
    #[inline(always)]
    pub fn view(&self) -> ShadowView<'_> {
        self.view_parts(&*self.texels)
    }

    /// Ends the shadow pass: the map becomes a [`ShadowView`] that borrows the texels for
    /// `'a` (shared), `Copy`, for fragment shaders.
    pub fn into_view(self) -> ShadowView<'a> {
        let parts = self.view_parts(&[]);
        let n = (parts.rows * parts.size) as usize;
        let texels: &'a [u16] = self.texels;
        ShadowView {
            texels: &texels[..n.min(texels.len())],
            ..parts
        }
    }

    fn view_parts<'s>(&self, texels: &'s [u16]) -> ShadowView<'s> {
        let band = self.band();
        let n = (band.len() as u32 * self.size) as usize;
        ShadowView {
            texels: &texels[..n.min(texels.len())],
            size: self.size,
            row0: band.start,
            rows: band.len() as u32,
            constant: self.bias.constant,
            slope_k: self.slope_k,
        }
    }

    /// [`ShadowView::texel`].
    #[inline]
    pub fn texel(&self, i: i64, j: i64) -> u16 {
        self.view().texel(i, j)
    }

    /// [`ShadowView::depth_bias`].
    #[inline]
    pub fn depth_bias<F: ShadowFilter>(&self, n_dot_l: Scalar) -> u64 {
        self.view().depth_bias::<F>(n_dot_l)
    }

    /// [`ShadowView::visibility`].
    #[inline]
    pub fn visibility<F: ShadowFilter>(&self, lanes: &[Scalar; 3], n_dot_l: Scalar) -> u8 {
        self.view().visibility::<F>(lanes, n_dot_l)
    }

    /// [`ShadowView::rows_for`].
    pub fn rows_for<F: ShadowFilter>(&self, v_min: Scalar, v_max: Scalar) -> Range<u32> {
        self.view().rows_for::<F>(v_min, v_max)
    }
}
