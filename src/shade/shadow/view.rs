//! The lookup: the finished map as a fragment shader holds it, and the visibility of the light
//! at a fragment.
//!
//! **Input → output.** A fragment's interpolated [`LightSpace::lanes`](super::LightSpace::lanes)
//! and its `n·l` → a visibility `0..=255` from [`ShadowView::visibility`], through the bias and
//! the filter of [`super::filter`]. Never panics, for any input.
//!
//! # Formats and bit budget
//!
//! | value | format | range |
//! |---|---|---|
//! | fragment depth `F` | `i64`, Depth16 lane units (`2^-16` texel units) | `|F| < 2^39` |
//! | bias | `u64`, Depth16 lane units | `< 2^62` ([`super::filter`]) |
//!
//! - **Texel position** in `1/256` texel: `x8 = (u · size) >> 16`; `|u| <= 2^30` after the
//!   lookup's clamp and `size <= 2^12`, so the product is below `2^42`.
//! - **Fragment depth**, as the pipeline's [`Depth16`](crate::pipeline::Depth16) lane would hold it:
//!   `F = 2^16 + (d · (2^32 - 3·2^16)) >> 24` (`|d| <= 2^30`: product below `2^62`).
//! - **Compare.** A texel `t` stores `floor(Z / 2^16)` of the nearest caster's depth lane `Z`
//!   at its centre, so `Z < (t + 1)·2^16`. The tap is lit when `t == 65535` (nothing drawn)
//!   or `F - bias < (t + 1)·2^16`. A caster shadows the fragment only when it is nearer than
//!   `F - bias`; a surface compared with itself is lit whenever `bias` exceeds the depth
//!   difference between the sample point and the tap centre (below).

use super::filter::{ShadowFilter, TAN, TAN_MAX};
use super::CLEAR;
use crate::math::Scalar;
use core::ops::Range;

/// What the lookup needs of a [`ShadowMap`](super::ShadowMap): its texels (shared), the band and the bias.
/// `Copy` (32 bytes on a 32-bit target), so a fragment shader can hold one by value; from
/// [`ShadowMap::view`](super::ShadowMap::view) or, after the pass,
/// [`ShadowMap::into_view`](super::ShadowMap::into_view).
#[derive(Debug, Clone, Copy)]
pub struct ShadowView<'a> {
    /// The band's texels, `rows` rows of `size`.
    pub(super) texels: &'a [u16],
    pub(super) size: u32,
    pub(super) row0: u32,
    pub(super) rows: u32,
    pub(super) constant: u32,
    pub(super) slope_k: u64,
}

#[cfg(target_pointer_width = "32")]
const _: () = assert!(core::mem::size_of::<ShadowView<'static>>() == 32);

impl ShadowView<'_> {
    /// Map side in texels.
    pub const fn size(&self) -> u32 {
        self.size
    }

    /// The stored texel at map column `i`, row `j`; [`CLEAR`] outside the map or the band.
    #[inline(always)]
    pub fn texel(&self, i: i64, j: i64) -> u16 {
        let (size, rows) = (self.size as u64, self.rows as u64);
        let (x, y) = (i as u64, j.wrapping_sub(self.row0 as i64) as u64);
        // Negative values wrap to huge unsigned ones, so one comparison per axis.
        if x >= size || y >= rows {
            return CLEAR;
        }
        self.texels
            .get((y * size + x) as usize)
            .copied()
            .unwrap_or(CLEAR)
    }

    /// The bias the lookup with filter `F` applies at `n_dot_l` (module docs, "The bias"), in
    /// Depth16 lane units (`2^16` = one texel depth unit).
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::shadow::{LightSpace, SingleTap, Pcf3x3, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 64 * 64];
    /// let map = ShadowMap::new(&mut texels, 64, sun).unwrap();
    /// // Facing the light: the constant alone, 4 units.
    /// let view = map.view();
    /// assert_eq!(view.depth_bias::<SingleTap>(Scalar::ONE), 4 << 16);
    /// // Wider filters and steeper receivers need more.
    /// let half = Scalar::from_num(0.5);
    /// assert!(view.depth_bias::<Pcf3x3>(half) > view.depth_bias::<SingleTap>(half));
    /// ```
    #[inline(always)]
    pub fn depth_bias<F: ShadowFilter>(&self, n_dot_l: Scalar) -> u64 {
        let i = (n_dot_l.to_bits().clamp(0, 1 << 16) >> 8) as usize;
        let tan = TAN.get(i).copied().unwrap_or(TAN_MAX) as u64;
        ((self.constant as u64) << 8) + ((self.slope_k * tan * F::REACH_Q8) >> 16)
    }

    /// Visibility of the light at a fragment, `0` (shadowed) to `255` (lit), with filter `F`.
    ///
    /// `lanes` are the fragment's [`LightSpace::lanes`](super::LightSpace::lanes), interpolated (perspective-correct);
    /// `n_dot_l` is the cosine between the surface's geometric normal and
    /// [`LightSpace::toward_light`](super::LightSpace::toward_light) (it scales the bias; pass `Scalar::ONE` when unknown and
    /// raise [`ShadowBias::constant`](super::ShadowBias::constant) instead). `n_dot_l <= 0` returns 0: the surface faces
    /// away from the light. Points outside the map, outside the band, or over texels where
    /// nothing was drawn are lit. Never panics, for any input.
    #[inline]
    pub fn visibility<F: ShadowFilter>(&self, lanes: &[Scalar; 3], n_dot_l: Scalar) -> u8 {
        if n_dot_l.to_bits() <= 0 {
            return 0;
        }
        let lim = 1i64 << 30;
        let [u, v, d] = lanes.map(|l| (l.to_bits() as i64).clamp(-lim, lim));
        let size = self.size as i64;
        // |u|, |v| <= 2^30, size <= 2^12: below 2^42.
        let (x8, y8) = ((u * size) >> 16, (v * size) >> 16);
        // As a Depth16 lane: 2^16 + d·(2^32 - 3·2^16) / 2^24; |d·2^32| <= 2^62.
        let f = (1i64 << 16) + ((d * ((1i64 << 32) - 3 * (1 << 16))) >> 24);
        // bias < 2^62 (module docs), f > -2^39: no overflow.
        let threshold = f - self.depth_bias::<F>(n_dot_l) as i64;
        F::filter(x8, y8, |i, j| {
            let t = self.texel(i, j);
            t == CLEAR || threshold < ((t as i64 + 1) << 16)
        })
    }

    /// The map rows that lookups with filter `F` read for fragments whose `v` lane lies in
    /// `v_min ..= v_max`, cut to the map: the band to render for those fragments.
    ///
    /// ```
    /// use fixel::math::Scalar;
    /// use fixel::shade::shadow::{LightSpace, SingleTap, Pcf3x3, ShadowMap};
    /// let sun = LightSpace::directional_sphere([0.0, -1.0, 0.0], [0.0; 3], 4.0).unwrap();
    /// let mut texels = [0u16; 64 * 64];
    /// let map = ShadowMap::new(&mut texels, 64, sun).unwrap();
    /// let (a, b) = (Scalar::from_bits(1 << 22), Scalar::from_bits(1 << 23)); // 1/4 .. 1/2
    /// assert_eq!(map.view().rows_for::<SingleTap>(a, b), 16..33);
    /// assert_eq!(map.view().rows_for::<Pcf3x3>(a, b), 15..34);
    /// ```
    pub fn rows_for<F: ShadowFilter>(&self, v_min: Scalar, v_max: Scalar) -> Range<u32> {
        let lim = 1i64 << 30;
        let size = self.size as i64;
        let row = |v: Scalar| ((v.to_bits() as i64).clamp(-lim, lim) * size) >> 24;
        let around = F::ROWS_AROUND as i64;
        let lo = (row(v_min) - around).clamp(0, size);
        let hi = (row(v_max) + around + 1).clamp(0, size);
        lo as u32..hi.max(lo) as u32
    }
}
