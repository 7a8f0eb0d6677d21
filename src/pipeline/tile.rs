//! Tiled rendering and the tile flush: the frame is drawn one tile at a time into small
//! caller-provided buffers, and each finished tile goes to a `DrawTarget` in one bulk call.
//!
//! **Input:** tile buffers (colour and depth slices of at least `tile_w · tile_h` entries),
//! the viewport, a draw closure. **Output:** for each tile, in row-major tile order, exactly
//! one `fill_contiguous` over the tile's rectangle (or one `fill_solid` with the clear colour
//! when no fragment was written), always inside the screen: tiles at the right and bottom
//! edges are cut to the screen.
//!
//! **Tile invariance.** The draw closure runs once per tile and every pixel value is an exact
//! integer function of its screen position (see [`crate::pipeline::raster`]), so the output is
//! bit-identical for every tile shape; a full-frame buffer is one tile the size of the screen.
//!
//! RAM: `tile_w · tile_h · (size_of::<C>() + D::BYTES)` bytes, e.g. 240x16 with Rgb565 and
//! 16-bit depth is 15,360 bytes.

use crate::math::SOFT_DIVIDE;
use crate::pipeline::assemble::{draw_cached, draw_in, AnyDepthState, DepthStates};
use crate::pipeline::raster::TileView;
use crate::pipeline::DepthFormat;
use crate::pipeline::FragmentShader;
use crate::pipeline::SetupCache;
use crate::pipeline::Stats;
use crate::pipeline::Viewport;
use crate::pipeline::{RenderState, VertexSource};
use core::fmt;
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Point, Size};
use embedded_graphics_core::pixelcolor::PixelColor;
use embedded_graphics_core::primitives::Rectangle;
use embedded_graphics_core::Pixel;

// The RAM figure above.
const _: () = assert!(
    240 * 16
        * (core::mem::size_of::<embedded_graphics_core::pixelcolor::Rgb565>()
            + crate::pipeline::Depth16::BYTES)
        == 15_360
);

/// Why a renderer could not be configured.
///
/// ```
/// use embedded_graphics_core::geometry::Size;
/// use fixel::pipeline::ConfigError;
/// let e = ConfigError::TileSize { tile: Size::new(300, 16), screen: Size::new(240, 240) };
/// assert_eq!(e.to_string(), "tile 300x16 is larger than the 240x240 screen");
/// let e = ConfigError::TileSize { tile: Size::new(0, 16), screen: Size::new(240, 240) };
/// assert_eq!(e.to_string(), "tile 0x16 has a zero side");
/// let e = ConfigError::BufferTooSmall { needed: 3840, given: 1000 };
/// assert_eq!(e.to_string(), "a tile buffer holds 1000 entries, the tile needs 3840");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A tile side is zero or larger than the screen.
    TileSize {
        /// The tile asked for.
        tile: Size,
        /// The screen (the viewport's size).
        screen: Size,
    },
    /// A buffer has fewer than `tile_w · tile_h` entries.
    BufferTooSmall {
        /// Entries needed.
        needed: usize,
        /// Entries given.
        given: usize,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::TileSize { tile, .. } if tile.width == 0 || tile.height == 0 => {
                write!(f, "tile {}x{} has a zero side", tile.width, tile.height)
            }
            ConfigError::TileSize { tile, screen } => write!(
                f,
                "tile {}x{} is larger than the {}x{} screen",
                tile.width, tile.height, screen.width, screen.height
            ),
            ConfigError::BufferTooSmall { needed, given } => write!(
                f,
                "a tile buffer holds {given} entries, the tile needs {needed}"
            ),
        }
    }
}

impl core::error::Error for ConfigError {}

/// Why a frame drawn with [`Renderer::try_render`] stopped: the draw target's error `T` or
/// the draw closure's error `D`, passed through.
///
/// ```
/// use fixel::pipeline::{DrawError, RenderError};
/// let e: RenderError<core::convert::Infallible, DrawError> =
///     RenderError::Draw(DrawError::CacheTooSmall { needed: 1984, capacity: 100 });
/// assert_eq!(e.to_string(), "a draw failed: caller storage holds 100 entries, 1984 needed");
/// assert!(core::error::Error::source(&e).is_some());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RenderError<T, D> {
    /// The draw target failed.
    Target(T),
    /// The draw closure failed.
    Draw(D),
}

impl<T: fmt::Display, D: fmt::Display> fmt::Display for RenderError<T, D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::Target(e) => write!(f, "the draw target failed: {e}"),
            RenderError::Draw(e) => write!(f, "a draw failed: {e}"),
        }
    }
}

impl<T, D> core::error::Error for RenderError<T, D>
where
    T: core::error::Error + 'static,
    D: core::error::Error + 'static,
{
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            RenderError::Target(e) => Some(e),
            RenderError::Draw(e) => Some(e),
        }
    }
}

/// Renders frames tile by tile with caller-provided tile buffers.
///
/// ```
/// use embedded_graphics::mock_display::MockDisplay;
/// use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
/// use fixel::math::{Mat4, Vec3};
/// use fixel::mesh::{Indices, Mesh};
/// use fixel::pipeline::{Depth16, RenderState, Renderer, SubPixelBits, Viewport};
/// use fixel::shade::{ConstantColor, TransformVs};
///
/// let mut color = [Rgb565::BLACK; 8 * 4];
/// let mut depth = [0u16; 8 * 4];
/// let vp = Viewport::new(8, 8, SubPixelBits::DEFAULT).unwrap();
/// let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(8, 4), &mut color, &mut depth).unwrap();
///
/// static POS: [Vec3; 3] = [
///     Vec3::from_bits(-1 << 16, -1 << 16, 0),
///     Vec3::from_bits(1 << 16, -1 << 16, 0),
///     Vec3::from_bits(-1 << 16, 1 << 16, 0),
/// ];
/// static TRI: [[u16; 3]; 1] = [[0, 1, 2]];
/// let mesh = Mesh::new(&POS, Indices::U16(&TRI)).unwrap();
/// let vs = TransformVs { mvp: Mat4::IDENTITY };
/// let fs = ConstantColor(Rgb565::WHITE);
///
/// let mut display = MockDisplay::<Rgb565>::new();
/// r.render(&mut display, |tile| tile.draw(&mesh, &vs, &fs, &RenderState::default())).unwrap();
/// assert_eq!(r.stats().tiles_flushed, 2);
/// // Pixel centres strictly below the diagonal: 0 + 1 + ... + 7. The diagonal is a right
/// // edge, so the 8 centres exactly on it belong to the neighbouring triangle.
/// assert_eq!(r.stats().fragments_passed, 28);
/// ```
pub struct Renderer<'b, C, D: DepthFormat> {
    color: &'b mut [C],
    depth: &'b mut [D::Stored],
    viewport: Viewport,
    tile: Size,
    clear: C,
    stats: Stats,
}

impl<C, D: DepthFormat> core::fmt::Debug for Renderer<'_, C, D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Renderer")
            .field("viewport", &self.viewport)
            .field("tile", &self.tile)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl<'b, C: PixelColor + Default, D: DepthFormat> Renderer<'b, C, D> {
    /// A renderer for `viewport` drawing `tile`-sized tiles into `color` and `depth`.
    ///
    /// Checks once that the tile fits the screen and the buffers hold a tile.
    pub fn new(
        viewport: Viewport,
        tile: Size,
        color: &'b mut [C],
        depth: &'b mut [D::Stored],
    ) -> Result<Self, ConfigError> {
        validate(&viewport, tile, color.len().min(depth.len()))?;
        Ok(Renderer {
            color,
            depth,
            viewport,
            tile,
            clear: C::default(),
            stats: Stats::default(),
        })
    }

    /// Sets the colour every tile is cleared to.
    pub fn set_clear_color(&mut self, c: C) {
        self.clear = c;
    }

    /// The viewport.
    pub fn viewport(&self) -> &Viewport {
        &self.viewport
    }

    /// Counters of the last [`Renderer::render`].
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Renders one frame: for every tile, clears it, runs `draw_calls` on it, flushes it to
    /// `target` with one bulk call. The target's errors pass through (the frame stops at the
    /// first).
    pub fn render<T, F>(&mut self, target: &mut T, mut draw_calls: F) -> Result<(), T::Error>
    where
        T: DrawTarget<Color = C>,
        F: FnMut(&mut Tile<'_, C, D>),
    {
        self.try_render(target, |tile| {
            draw_calls(tile);
            Ok::<(), core::convert::Infallible>(())
        })
        .map_err(|e| match e {
            RenderError::Target(e) => e,
            RenderError::Draw(never) => match never {},
        })
    }

    /// [`Renderer::render`] with draw calls that can fail, e.g. a per-tile
    /// [`crate::order::SortedMesh::sort`] into bounded storage: the first error of
    /// `draw_calls` stops the frame before that tile is flushed ([`RenderError::Draw`]), the
    /// target's errors pass through as [`RenderError::Target`].
    ///
    /// ```
    /// use embedded_graphics::mock_display::MockDisplay;
    /// use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
    /// use fixel::pipeline::RenderError;
    /// use fixel::pipeline::{Depth16, Renderer, SubPixelBits, Viewport};
    ///
    /// let mut color = [Rgb565::BLACK; 8 * 4];
    /// let mut depth = [0u16; 8 * 4];
    /// let vp = Viewport::new(8, 8, SubPixelBits::DEFAULT).unwrap();
    /// let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(8, 4), &mut color, &mut depth).unwrap();
    /// let mut display = MockDisplay::<Rgb565>::new();
    /// let e = r.try_render(&mut display, |tile| if tile.rect().top_left.y > 0 { Err("second band") } else { Ok(()) });
    /// assert_eq!(e, Err(RenderError::Draw("second band")));
    /// assert_eq!(r.stats().tiles_flushed, 1);
    /// ```
    pub fn try_render<T, F, E>(
        &mut self,
        target: &mut T,
        mut draw_calls: F,
    ) -> Result<(), RenderError<T::Error, E>>
    where
        T: DrawTarget<Color = C>,
        F: FnMut(&mut Tile<'_, C, D>) -> Result<(), E>,
    {
        self.stats = Stats {
            buffer_bytes: (self.tile.width * self.tile.height) as usize
                * (core::mem::size_of::<C>() + D::BYTES),
            ..Stats::default()
        };
        let (sw, sh) = (self.viewport.width(), self.viewport.height());
        let mut ty = 0;
        while ty < sh {
            let h = self.tile.height.min(sh - ty);
            let mut tx = 0;
            while tx < sw {
                let w = self.tile.width.min(sw - tx);
                let n = (w * h) as usize;
                let rect = tile_rect(tx, ty, w, h);
                let written = render_tile(
                    &mut self.color[..n],
                    &mut self.depth[..n],
                    self.clear,
                    rect,
                    &self.viewport,
                    &mut self.stats,
                    &mut draw_calls,
                )
                .map_err(RenderError::Draw)?;
                if written {
                    target
                        .fill_contiguous(&rect, self.color[..n].iter().copied())
                        .map_err(RenderError::Target)?;
                } else {
                    self.stats.tiles_solid = self.stats.tiles_solid.saturating_add(1);
                    target
                        .fill_solid(&rect, self.clear)
                        .map_err(RenderError::Target)?;
                }
                self.stats.tiles_flushed = self.stats.tiles_flushed.saturating_add(1);
                tx += w;
            }
            ty += h;
        }
        Ok(())
    }
}

/// One tile being drawn: the target of draw calls, 3D ([`Tile::draw`]) and 2D.
///
/// A tile is also an embedded-graphics [`DrawTarget`] in screen coordinates: its
/// [`OriginDimensions`] are the whole screen's, and what is drawn on it lands in the tile's
/// colour buffer where it overlaps the tile (pixels outside the tile are dropped, never an
/// error; depth is untouched). So 2D primitives and text drawn in the draw closure, after the
/// meshes, are composited into the same flush, on every tile of any size. Each call clips once:
/// `fill_solid` fills the clipped rows, `fill_contiguous` skips the colours outside the tile.
///
/// ```
/// # #[cfg(feature = "std")] {
/// use embedded_graphics::mono_font::{ascii::FONT_6X10, MonoTextStyle};
/// use embedded_graphics::prelude::*;
/// use embedded_graphics::primitives::{PrimitiveStyle, Rectangle};
/// use embedded_graphics::text::Text;
/// use embedded_graphics_core::pixelcolor::Rgb565;
/// use fixel::host::FrameBuffer;
/// use fixel::pipeline::{Depth16, Renderer, SubPixelBits, Viewport};
///
/// let vp = Viewport::new(48, 32, SubPixelBits::DEFAULT).unwrap();
/// let mut color = [Rgb565::BLACK; 48 * 8];
/// let mut depth = [0u16; 48 * 8];
/// let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(48, 8), &mut color, &mut depth).unwrap();
/// let mut fb = FrameBuffer::<Rgb565>::new(48, 32);
/// r.render(&mut fb, |tile| {
///     // 3D draw calls first (`tile.draw(...)`), then 2D on top, in screen coordinates: the
///     // rectangle spans two tiles, the text three.
///     let Ok(()) = Rectangle::new(Point::new(2, 4), Size::new(10, 6))
///         .into_styled(PrimitiveStyle::with_fill(Rgb565::RED))
///         .draw(tile);
///     let Ok(_) = Text::new("fixel", Point::new(4, 20), MonoTextStyle::new(&FONT_6X10, Rgb565::WHITE))
///         .draw(tile);
/// })
/// .unwrap();
/// assert_eq!(fb.get(2, 4), Some(Rgb565::RED));
/// assert_eq!(fb.get(11, 9), Some(Rgb565::RED));
/// assert_eq!(fb.get(12, 9), Some(Rgb565::BLACK));
/// assert!(fb.pixels()[16 * 48..24 * 48].contains(&Rgb565::WHITE));
/// # }
/// ```
pub struct Tile<'t, C, D: DepthFormat> {
    view: TileView<'t, C, D::Stored>,
    viewport: &'t Viewport,
    stats: &'t mut Stats,
    written: bool,
}

impl<C, D: DepthFormat> core::fmt::Debug for Tile<'_, C, D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Tile")
            .field("rect", &self.rect())
            .field("written", &self.written)
            .finish_non_exhaustive()
    }
}

impl<C, D: DepthFormat> Tile<'_, C, D> {
    /// The screen rectangle this tile covers.
    pub fn rect(&self) -> Rectangle {
        Rectangle::new(
            Point::new(self.view.x0, self.view.y0),
            Size::new(
                (self.view.x1 - self.view.x0) as u32,
                (self.view.y1 - self.view.y0) as u32,
            ),
        )
    }

    /// Draws `mesh`, shading its vertices with `vs` as triangles need them.
    pub fn draw<const N: usize, VS, FS>(
        &mut self,
        mesh: &crate::mesh::Mesh<'_>,
        vs: &VS,
        fs: &FS,
        state: &RenderState,
    ) where
        VS: crate::pipeline::VertexShader<N>,
        FS: FragmentShader<N, C>,
    {
        let src = crate::pipeline::OnTheFly { mesh, shader: vs };
        self.draw_source(&src, fs, state)
    }

    /// Draws from any vertex source, e.g. a [`crate::pipeline::ShadedMesh`] shaded once per frame.
    pub fn draw_source<const N: usize, S, FS>(&mut self, src: &S, fs: &FS, state: &RenderState)
    where
        S: VertexSource<N>,
        FS: FragmentShader<N, C>,
    {
        let passed = draw_in::<N, D, AnyDepthState, S, FS, C>(
            self.viewport,
            &mut self.view,
            src,
            fs,
            state,
            self.stats,
        );
        self.written |= passed > 0;
    }

    /// [`Tile::draw_source`] with `cache` carrying set-up triangles from this tile to the
    /// next: the same bits, with triangles that cross tiles set up once. Pass the same cache
    /// on every tile of the frame, for this draw call only ([`SetupCache`]).
    pub fn draw_source_cached<const N: usize, const K: usize, S, FS>(
        &mut self,
        src: &S,
        fs: &FS,
        state: &RenderState,
        cache: &mut SetupCache<D, N, K>,
    ) where
        S: VertexSource<N>,
        FS: FragmentShader<N, C>,
    {
        let passed = draw_cached::<N, K, D, S, FS, C>(
            self.viewport,
            &mut self.view,
            src,
            fs,
            state,
            self.stats,
            cache,
        );
        self.written |= passed > 0;
    }

    /// [`Tile::draw_source`] with the raster loops of the depth states `Z` only (the scene
    /// renderer's draws, which use one or two states).
    pub(crate) fn draw_source_in<Z, const N: usize, S, FS>(
        &mut self,
        src: &S,
        fs: &FS,
        state: &RenderState,
    ) where
        Z: DepthStates,
        S: VertexSource<N>,
        FS: FragmentShader<N, C>,
    {
        let passed =
            draw_in::<N, D, Z, S, FS, C>(self.viewport, &mut self.view, src, fs, state, self.stats);
        self.written |= passed > 0;
    }
}

/// A draw area clipped to a tile: `[x0, x1) x [y0, y1)` in screen coordinates, non-empty.
struct Clipped {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

impl<C, D: DepthFormat> Tile<'_, C, D> {
    /// The tile's width in pixels (the row stride of its colour buffer).
    fn width(&self) -> usize {
        (self.view.x1 - self.view.x0) as usize
    }

    /// `area` cut to the tile, `None` when they do not overlap. In `i64`, so that no area
    /// (a corner near `i32::MAX`, a size near `u32::MAX`) can overflow.
    fn clip(&self, area: &Rectangle) -> Option<Clipped> {
        let (ax, ay) = (area.top_left.x as i64, area.top_left.y as i64);
        let x0 = ax.max(self.view.x0 as i64);
        let y0 = ay.max(self.view.y0 as i64);
        let x1 = (ax + area.size.width as i64).min(self.view.x1 as i64);
        let y1 = (ay + area.size.height as i64).min(self.view.y1 as i64);
        // Inside the tile, so each bound is an `i32`.
        (x0 < x1 && y0 < y1).then_some(Clipped {
            x0: x0 as i32,
            y0: y0 as i32,
            x1: x1 as i32,
            y1: y1 as i32,
        })
    }

    /// The colour buffer's row `y` from column `x0` to `x1` (screen coordinates inside the tile).
    fn row(&mut self, y: i32, x0: i32, x1: i32) -> &mut [C] {
        let w = self.width();
        let start = (y - self.view.y0) as usize * w + (x0 - self.view.x0) as usize;
        let end = start + (x1 - x0) as usize;
        self.view.color.get_mut(start..end).unwrap_or(&mut [])
    }
}

/// The whole screen: a tile takes screen coordinates.
impl<C, D: DepthFormat> OriginDimensions for Tile<'_, C, D> {
    fn size(&self) -> Size {
        Size::new(self.viewport.width(), self.viewport.height())
    }
}

impl<C: PixelColor, D: DepthFormat> DrawTarget for Tile<'_, C, D> {
    type Color = C;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<C>>,
    {
        let (x0, y0, x1, y1) = (self.view.x0, self.view.y0, self.view.x1, self.view.y1);
        let w = self.width();
        for Pixel(p, c) in pixels {
            if p.x >= x0 && p.x < x1 && p.y >= y0 && p.y < y1 {
                let i = (p.y - y0) as usize * w + (p.x - x0) as usize;
                if let Some(px) = self.view.color.get_mut(i) {
                    *px = c;
                    self.written = true;
                }
            }
        }
        Ok(())
    }

    fn fill_contiguous<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = C>,
    {
        let Some(r) = self.clip(area) else {
            return Ok(());
        };
        let mut colors = colors.into_iter();
        // The colours run row by row over the whole area: skip the rows above the tile, then,
        // on each row inside, the columns left and right of it.
        let aw = area.size.width as usize;
        let n = (r.x1 - r.x0) as usize;
        let left = (r.x0 as i64 - area.top_left.x as i64) as usize;
        let right = aw - left - n;
        for _ in area.top_left.y as i64..r.y0 as i64 {
            skip(&mut colors, aw);
        }
        for y in r.y0..r.y1 {
            skip(&mut colors, left);
            let row = self.row(y, r.x0, r.x1);
            let mut filled = 0;
            for (px, c) in row.iter_mut().zip(&mut colors) {
                *px = c;
                filled += 1;
            }
            self.written |= filled > 0;
            if filled < n {
                break;
            }
            if y + 1 < r.y1 {
                skip(&mut colors, right);
            }
        }
        Ok(())
    }

    fn fill_solid(&mut self, area: &Rectangle, color: C) -> Result<(), Self::Error> {
        let Some(r) = self.clip(area) else {
            return Ok(());
        };
        for y in r.y0..r.y1 {
            fill(self.row(y, r.x0, r.x1), color);
        }
        self.written = true;
        Ok(())
    }
}

/// Checks a tile shape against the screen and the buffers (`given` entries in the smallest).
pub(crate) fn validate(viewport: &Viewport, tile: Size, given: usize) -> Result<(), ConfigError> {
    if tile.width == 0
        || tile.height == 0
        || tile.width > viewport.width()
        || tile.height > viewport.height()
    {
        return Err(ConfigError::TileSize {
            tile,
            screen: Size::new(viewport.width(), viewport.height()),
        });
    }
    let needed = (tile.width * tile.height) as usize;
    if given < needed {
        return Err(ConfigError::BufferTooSmall { needed, given });
    }
    Ok(())
}

/// The screen rectangle of the tile at `(x, y)`, `w x h` (inside the screen, so `i32`).
pub(crate) fn tile_rect(x: u32, y: u32, w: u32, h: u32) -> Rectangle {
    Rectangle::new(Point::new(x as i32, y as i32), Size::new(w, h))
}

/// Clears one tile's buffers (exactly the tile's pixels) and runs the draw calls on it;
/// `Ok(true)` when anything was written. Both renderers draw every tile through this.
pub(crate) fn render_tile<C: Copy, D: DepthFormat, F, E>(
    color: &mut [C],
    depth: &mut [D::Stored],
    clear_color: C,
    rect: Rectangle,
    viewport: &Viewport,
    stats: &mut Stats,
    draw_calls: &mut F,
) -> Result<bool, E>
where
    F: FnMut(&mut Tile<'_, C, D>) -> Result<(), E>,
{
    clear(color, clear_color, depth, D::CLEAR);
    let mut tile = Tile {
        view: TileView {
            color,
            depth,
            x0: rect.top_left.x,
            y0: rect.top_left.y,
            x1: rect.top_left.x + rect.size.width as i32,
            y1: rect.top_left.y + rect.size.height as i32,
        },
        viewport,
        stats,
        written: false,
    };
    draw_calls(&mut tile)?;
    Ok(tile.written)
}

/// Drops the next `n` items of `it`.
fn skip<I: Iterator>(it: &mut I, n: usize) {
    if let Some(last) = n.checked_sub(1) {
        it.nth(last);
    }
}

/// Clears a tile's buffers. Out of line: the fill loops then take no registers or stack in
/// the tile loop, which is on the draw calls' stack path.
#[inline(never)]
fn clear<C: Copy, S: Copy>(color: &mut [C], c: C, depth: &mut [S], d: S) {
    fill(color, c);
    fill_constant(depth, d);
}

// The colour sizes quoted below.
const _: () = {
    use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
    assert!(core::mem::size_of::<Rgb565>() == 2 && core::mem::size_of::<Rgb888>() == 4);
};

/// `buf.fill(v)` for two-byte values, the listed number of stores per loop step.
macro_rules! fill_chunks {
    ($buf:expr, $v:expr, $($i:literal)*) => {{
        let mut chunks = $buf.chunks_exact_mut([$($i),*].len());
        for c in &mut chunks {
            $(c[$i] = $v;)*
        }
        chunks.into_remainder().fill($v);
    }};
}

/// Fills `buf` with `v`. Two-byte values (Rgb565) are stored sixteen per loop step: on the
/// Cortex-M4 that is 18 instructions per 16 pixels (`llvm-objdump -d` of `tile::clear` in the
/// firmware image), against 3 per pixel for `slice::fill` with a runtime colour and 2.2 for
/// doubling copies through the runtime's `memcpy`. Other sizes use doubling copies
/// ([`fill_doubling`]); for `Rgb888` (4 bytes: 24 bits of colour in a `u32`), a plain `fill`
/// stores one element at a time and is several times slower.
fn fill<T: Copy>(buf: &mut [T], v: T) {
    if core::mem::size_of::<T>() == 2 {
        fill_chunks!(buf, v, 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15);
    } else {
        fill_doubling(buf, v);
    }
}

/// [`fill`] for values that are a constant where it is inlined (the depth buffer's clear
/// value): eight two-byte values per loop step, which the optimizer turns into four 32-bit
/// stores (7 instructions per 8 depths on the Cortex-M4, as above). More per step become a
/// `memset` call per step: sixteen on the Cortex-M4, eight on ARMv6-M (the cores without a
/// divider, [`SOFT_DIVIDE`]), which store four.
#[inline(always)]
fn fill_constant<T: Copy>(buf: &mut [T], v: T) {
    if core::mem::size_of::<T>() != 2 {
        fill_doubling(buf, v);
    } else if SOFT_DIVIDE {
        fill_chunks!(buf, v, 0 1 2 3);
    } else {
        fill_chunks!(buf, v, 0 1 2 3 4 5 6 7);
    }
}

/// Fills `buf` with `v` by doubling copies: after the first element, each step copies the
/// filled prefix behind itself (`copy_from_slice` between the two halves of a split).
fn fill_doubling<T: Copy>(buf: &mut [T], v: T) {
    let Some(first) = buf.first_mut() else { return };
    *first = v;
    let mut done = 1;
    while done < buf.len() {
        let n = done.min(buf.len() - done);
        let (filled, rest) = buf.split_at_mut(done);
        rest[..n].copy_from_slice(&filled[..n]);
        done += n;
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn two_byte_fills_fill_every_length() {
        for len in 0..70 {
            let (mut a, mut b) = ([0u16; 70], [0u16; 70]);
            super::fill(&mut a[..len], 7);
            super::fill_constant(&mut b[..len], u16::MAX);
            assert!(a[..len].iter().all(|v| *v == 7) && a[len..].iter().all(|v| *v == 0));
            assert!(b[..len].iter().all(|v| *v == u16::MAX) && b[len..].iter().all(|v| *v == 0));
        }
    }

    #[test]
    fn doubling_fill_fills_every_length() {
        for len in 0..70 {
            let mut b = [0u8; 70];
            super::fill(&mut b[..len], 7);
            assert!(b[..len].iter().all(|v| *v == 7));
            assert!(b[len..].iter().all(|v| *v == 0));
        }
    }
}
