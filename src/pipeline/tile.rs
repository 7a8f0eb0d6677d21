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

use crate::pipeline::assemble::draw;
use crate::pipeline::raster::TileView;
use crate::pipeline::DepthFormat;
use crate::pipeline::FragmentShader;
use crate::pipeline::Stats;
use crate::pipeline::Viewport;
use crate::pipeline::{RenderState, VertexSource};
use core::fmt;
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{Point, Size};
use embedded_graphics_core::pixelcolor::PixelColor;
use embedded_graphics_core::primitives::Rectangle;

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
/// use fixel::prelude::*;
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
        let given = color.len().min(depth.len());
        if given < needed {
            return Err(ConfigError::BufferTooSmall { needed, given });
        }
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
    /// use fixel::prelude::*;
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
                let (color, depth) = (&mut self.color[..n], &mut self.depth[..n]);
                clear(color, self.clear, depth, D::CLEAR);
                let mut tile = Tile {
                    view: TileView {
                        color,
                        depth,
                        x0: tx as i32,
                        y0: ty as i32,
                        x1: (tx + w) as i32,
                        y1: (ty + h) as i32,
                    },
                    viewport: &self.viewport,
                    stats: &mut self.stats,
                    written: false,
                };
                draw_calls(&mut tile).map_err(RenderError::Draw)?;
                let written = tile.written;
                let rect = Rectangle::new(Point::new(tx as i32, ty as i32), Size::new(w, h));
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

/// One tile being drawn: the target of draw calls.
pub struct Tile<'t, C, D: DepthFormat> {
    view: TileView<'t, C, D::Stored>,
    viewport: &'t Viewport,
    stats: &'t mut Stats,
    written: bool,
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
        let passed =
            draw::<N, D, S, FS, C>(self.viewport, &mut self.view, src, fs, state, self.stats);
        self.written |= passed > 0;
    }
}

/// Clears a tile's buffers. Out of line: the fill loops then take no registers or stack in
/// the tile loop, which is on the draw calls' stack path.
#[inline(never)]
fn clear<C: Copy, S: Copy>(color: &mut [C], c: C, depth: &mut [S], d: S) {
    fill(color, c);
    fill(depth, d);
}

/// Fills `buf` with `v`. Two-byte values (Rgb565, 16-bit depth) are stored four per loop step
/// (a constant becomes a `memset`); on the Cortex-M4 that is 1.5 instructions per pixel,
/// against 3 for `slice::fill` with a runtime colour and 2.2 for doubling copies through the
/// runtime's `memcpy`. Other sizes use doubling copies: after the first element, each step
/// copies the filled prefix behind itself (`copy_from_slice` between the two halves of a
/// split); for 3-byte colours like `Rgb888`, a plain `fill` stores one element at a time and
/// is several times slower.
fn fill<T: Copy>(buf: &mut [T], v: T) {
    if core::mem::size_of::<T>() == 2 {
        let mut chunks = buf.chunks_exact_mut(4);
        for c in &mut chunks {
            c[0] = v;
            c[1] = v;
            c[2] = v;
            c[3] = v;
        }
        chunks.into_remainder().fill(v);
        return;
    }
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
    fn doubling_fill_fills_every_length() {
        for len in 0..70 {
            let mut b = [0u8; 70];
            super::fill(&mut b[..len], 7);
            assert!(b[..len].iter().all(|v| *v == 7));
            assert!(b[len..].iter().all(|v| *v == 0));
        }
    }
}
