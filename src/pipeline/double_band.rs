//! Double-buffered tiles: tile `N + 1` renders while tile `N` is still being sent.
//!
//! On a real panel the transfer of a frame is as long as rendering it: 240x240 Rgb565 is
//! 115,200 bytes, about 15 ms at a 62.5 MHz SPI clock. [`Renderer`](crate::pipeline::Renderer)
//! flushes each tile through a blocking `fill_contiguous`, so the CPU waits for the bus.
//! [`DoubleBandRenderer`] owns two colour buffers: it hands one finished tile to a
//! [`TileTransfer`] (a DMA channel, an interrupt-driven SPI) and renders the next tile into the
//! other buffer meanwhile. Only then does it wait for the transfer and hand over the new tile.
//!
//! **Input:** two colour buffers and one depth buffer (the depth of a finished tile is not
//! needed once it is sent), the viewport, a draw closure. **Output:** for each tile, in
//! row-major tile order, exactly one [`TileTransfer::start`] with the tile's rectangle (cut to
//! the screen, as [`Renderer`](crate::pipeline::Renderer) cuts it) and its pixels, row-major,
//! then one [`TileTransfer::finish`] before the next `start`: at most one transfer is in
//! flight, and the renderer never touches a buffer the sink holds (the sink owns it, as the
//! borrow checker sees it, until `finish` gives it back).
//!
//! **The same frames.** Every tile is cleared, drawn and counted exactly as
//! [`Renderer`](crate::pipeline::Renderer) does it (the same code), so the pixels a sink
//! receives are the pixels an ordinary renderer flushes, for every tile shape. One difference:
//! a tile no draw call wrote is sent as its cleared buffer, not as a `fill_solid` (a DMA
//! transfer of the clear colour costs what any other does); [`Stats::tiles_solid`] still counts
//! it.
//!
//! **No `async` variant.** The wait is one call, [`TileTransfer::finish`], made once per tile
//! after the next tile is drawn; an executor-based driver blocks on its transfer there (an
//! embassy SPI `write` future polled to completion). An `async fn render` would let other tasks
//! run during that wait, but the renderer is CPU-bound and the wait is at most the part of one
//! tile's transfer not hidden behind drawing the next, so it would buy little for a second,
//! duplicated frame loop.
//!
//! **RAM:** `tile_w · tile_h · (2 · size_of::<C>() + D::BYTES)` bytes: for 240x16 bands of
//! Rgb565 with 16-bit depth 23,040 bytes, against 15,360 for the single-buffered renderer.
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use embedded_graphics_core::{geometry::Size, pixelcolor::{Rgb565, RgbColor}};
//! use embedded_graphics_core::primitives::Rectangle;
//! use fixel::pipeline::{Blocking, Depth16, DoubleBandRenderer, SubPixelBits, Viewport};
//! use fixel::host::FrameBuffer;
//!
//! let vp = Viewport::new(32, 32, SubPixelBits::DEFAULT).unwrap();
//! let (mut a, mut b) = ([Rgb565::BLACK; 32 * 8], [Rgb565::BLACK; 32 * 8]);
//! let mut depth = [0u16; 32 * 8];
//! let mut r = DoubleBandRenderer::<Rgb565, Depth16>::new(vp, Size::new(32, 8), &mut a, &mut b, &mut depth)
//!     .unwrap();
//! r.set_clear_color(Rgb565::BLUE);
//! // Any DrawTarget is a (blocking) sink; a DMA driver implements `TileTransfer` itself.
//! let mut display = Blocking::new(FrameBuffer::<Rgb565>::new(32, 32));
//! r.render(&mut display, |_tile| {}).unwrap();
//! assert_eq!(r.stats().tiles_flushed, 4);
//! assert_eq!(display.target().get(31, 31), Some(Rgb565::BLUE));
//! # }
//! ```

use crate::pipeline::tile::{render_tile, tile_rect, validate};
use crate::pipeline::{ConfigError, DepthFormat, Stats, Tile, Viewport};
use core::fmt;
use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::PixelColor;
use embedded_graphics_core::primitives::Rectangle;

// The RAM figures above and in docs/firmware.md and README (single- and double-buffered, 16-bit depth).
const _: () = {
    use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888};
    const fn bytes(w: usize, h: usize, color: usize, buffers: usize) -> usize {
        w * h * (buffers * color + crate::pipeline::Depth16::BYTES)
    }
    let (c565, c888) = (
        core::mem::size_of::<Rgb565>(),
        core::mem::size_of::<Rgb888>(),
    );
    assert!(bytes(240, 16, c565, 2) == 23_040 && bytes(240, 16, c565, 1) == 15_360);
    assert!(bytes(240, 8, c565, 1) == 7_680 && bytes(240, 8, c565, 2) == 11_520);
    assert!(bytes(240, 8, c888, 2) == 19_200 && bytes(240, 16, c888, 2) == 38_400);
    assert!(bytes(320, 16, c565, 1) == 20_480 && bytes(320, 16, c565, 2) == 30_720);
    assert!(bytes(320, 16, c888, 2) == 51_200);
};

/// A display link that sends a tile while the next one is rendered: a DMA channel or an
/// interrupt-driven bus.
///
/// The renderer calls `start` with a finished tile, renders the next tile into its other
/// buffer, then calls `finish` (which waits for the transfer to complete) before it starts the
/// next one; after the last tile it calls `finish` once more. So there is never more than one
/// transfer in flight, and `finish` is only called after a `start`.
///
/// `'b` is the lifetime of the renderer's buffers: `start` hands the buffer itself to the sink,
/// which gives it back from `finish`. A DMA implementation points its channel at the slice
/// and keeps it until the channel is done. Errors are reported by `finish`, which always gives
/// the buffer back, so a failed transfer never costs the renderer a buffer.
pub trait TileTransfer<'b, C> {
    /// A failed transfer.
    type Error;

    /// Begins sending the tile to the screen rectangle `area`: its colours are the first
    /// `area.size.width · area.size.height` of `buffer`, row-major (the buffer is a whole tile
    /// buffer; a tile cut at the screen's right or bottom edge uses a prefix of it).
    fn start(&mut self, area: Rectangle, buffer: &'b mut [C]);

    /// Waits until the transfer begun by the last [`TileTransfer::start`] is complete; gives
    /// its buffer back (the same slice, whole), with the transfer's outcome.
    fn finish(&mut self) -> (&'b mut [C], Result<(), Self::Error>);
}

/// Any [`DrawTarget`] as a [`TileTransfer`] that sends each tile at once, through one
/// `fill_contiguous` in `start` (its error is reported by the following `finish`). Nothing is
/// overlapped: this is the single-buffered renderer's flush, for displays without DMA and for
/// tests.
#[derive(Debug)]
pub struct Blocking<'b, T: DrawTarget> {
    target: T,
    held: Option<&'b mut [T::Color]>,
    result: Result<(), T::Error>,
}

impl<T: DrawTarget> Blocking<'_, T> {
    /// Wraps `target`.
    pub fn new(target: T) -> Self {
        Blocking {
            target,
            held: None,
            result: Ok(()),
        }
    }

    /// The wrapped target.
    pub fn target(&self) -> &T {
        &self.target
    }

    /// The wrapped target, given back.
    pub fn into_target(self) -> T {
        self.target
    }
}

impl<'b, T: DrawTarget> TileTransfer<'b, T::Color> for Blocking<'b, T> {
    type Error = T::Error;

    fn start(&mut self, area: Rectangle, buffer: &'b mut [T::Color]) {
        let n = area.size.width as usize * area.size.height as usize;
        self.result = self
            .target
            .fill_contiguous(&area, buffer.iter().copied().take(n));
        self.held = Some(buffer);
    }

    fn finish(&mut self) -> (&'b mut [T::Color], Result<(), T::Error>) {
        let result = core::mem::replace(&mut self.result, Ok(()));
        (self.held.take().unwrap_or_default(), result)
    }
}

/// Why a frame of [`DoubleBandRenderer::try_render`] stopped.
///
/// ```
/// use fixel::pipeline::TransferError;
/// let e: TransferError<&str, &str> = TransferError::BufferSwapped { needed: 3840, given: 16 };
/// assert_eq!(
///     e.to_string(),
///     "the tile transfer gave back a buffer of 16 colours, a tile needs 3840"
/// );
/// assert_eq!(TransferError::<&str, &str>::Transfer("spi").to_string(), "a tile transfer failed: spi");
/// assert_eq!(TransferError::<&str, &str>::Draw("sort").to_string(), "a draw failed: sort");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TransferError<T, D> {
    /// A transfer failed ([`TileTransfer::finish`] said so).
    Transfer(T),
    /// The draw closure failed.
    Draw(D),
    /// [`TileTransfer::finish`] gave back a buffer too short for a tile: not the one it was
    /// given. The frame stops there; the renderer keeps what it was given back.
    BufferSwapped {
        /// Colours in a tile.
        needed: usize,
        /// Colours in the buffer given back.
        given: usize,
    },
}

impl<T: fmt::Display, D: fmt::Display> fmt::Display for TransferError<T, D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TransferError::Transfer(e) => write!(f, "a tile transfer failed: {e}"),
            TransferError::Draw(e) => write!(f, "a draw failed: {e}"),
            TransferError::BufferSwapped { needed, given } => write!(
                f,
                "the tile transfer gave back a buffer of {given} colours, a tile needs {needed}"
            ),
        }
    }
}

impl<T, D> core::error::Error for TransferError<T, D>
where
    T: core::error::Error + 'static,
    D: core::error::Error + 'static,
{
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            TransferError::Transfer(e) => Some(e),
            TransferError::Draw(e) => Some(e),
            TransferError::BufferSwapped { .. } => None,
        }
    }
}

/// Renders frames tile by tile into two colour buffers, sending one tile while the next is
/// drawn (module docs).
pub struct DoubleBandRenderer<'b, C, D: DepthFormat> {
    buffers: [&'b mut [C]; 2],
    depth: &'b mut [D::Stored],
    viewport: Viewport,
    tile: Size,
    clear: C,
    stats: Stats,
}

impl<C, D: DepthFormat> core::fmt::Debug for DoubleBandRenderer<'_, C, D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DoubleBandRenderer")
            .field("viewport", &self.viewport)
            .field("tile", &self.tile)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl<'b, C: PixelColor + Default, D: DepthFormat> DoubleBandRenderer<'b, C, D> {
    /// A renderer for `viewport` drawing `tile`-sized tiles alternately into `front` and
    /// `back`, with one `depth` buffer.
    ///
    /// Checks once, as [`Renderer::new`](crate::pipeline::Renderer::new) does, that the tile
    /// fits the screen and that each of the three buffers holds a tile.
    pub fn new(
        viewport: Viewport,
        tile: Size,
        front: &'b mut [C],
        back: &'b mut [C],
        depth: &'b mut [D::Stored],
    ) -> Result<Self, ConfigError> {
        validate(
            &viewport,
            tile,
            front.len().min(back.len()).min(depth.len()),
        )?;
        Ok(DoubleBandRenderer {
            buffers: [front, back],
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

    /// Counters of the last frame.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Renders one frame: for every tile, clears it, runs `draw_calls` on it and hands it to
    /// `sink`, while the previous tile's transfer runs. The first failed transfer stops the
    /// frame.
    pub fn render<S, F>(
        &mut self,
        sink: &mut S,
        mut draw_calls: F,
    ) -> Result<(), TransferError<S::Error, core::convert::Infallible>>
    where
        S: TileTransfer<'b, C>,
        F: FnMut(&mut Tile<'_, C, D>),
    {
        self.try_render(sink, |tile| {
            draw_calls(tile);
            Ok(())
        })
    }

    /// [`DoubleBandRenderer::render`] with draw calls that can fail: the first error of
    /// `draw_calls` stops the frame before that tile is sent ([`TransferError::Draw`]); a
    /// failed transfer stops it as [`TransferError::Transfer`]. Either way the transfer in
    /// flight is finished first, so both buffers are back for the next frame.
    pub fn try_render<S, F, E>(
        &mut self,
        sink: &mut S,
        mut draw_calls: F,
    ) -> Result<(), TransferError<S::Error, E>>
    where
        S: TileTransfer<'b, C>,
        F: FnMut(&mut Tile<'_, C, D>) -> Result<(), E>,
    {
        let tile_len = (self.tile.width * self.tile.height) as usize;
        self.stats = Stats {
            buffer_bytes: tile_len * (2 * core::mem::size_of::<C>() + D::BYTES),
            ..Stats::default()
        };
        let [front, back] = &mut self.buffers;
        // `spare` is drawn into; the other buffer is in the sink (`in_flight`) or in `idle`.
        let mut spare: &'b mut [C] = core::mem::take(front);
        let mut idle: &'b mut [C] = core::mem::take(back);
        let mut in_flight = false;
        let (sw, sh) = (self.viewport.width(), self.viewport.height());
        let mut outcome = Ok(());
        let mut ty = 0;
        'frame: while ty < sh {
            let h = self.tile.height.min(sh - ty);
            let mut tx = 0;
            while tx < sw {
                let w = self.tile.width.min(sw - tx);
                let rect = tile_rect(tx, ty, w, h);
                let n = (w * h) as usize;
                let (Some(color), Some(depth)) = (spare.get_mut(..n), self.depth.get_mut(..n))
                else {
                    outcome = Err(TransferError::BufferSwapped {
                        needed: tile_len,
                        given: spare.len(),
                    });
                    break 'frame;
                };
                let drawn = render_tile(
                    color,
                    depth,
                    self.clear,
                    rect,
                    &self.viewport,
                    &mut self.stats,
                    &mut draw_calls,
                );
                let written = match drawn {
                    Ok(written) => written,
                    Err(e) => {
                        outcome = Err(TransferError::Draw(e));
                        break 'frame;
                    }
                };
                if in_flight {
                    let (given_back, result) = sink.finish();
                    in_flight = false;
                    idle = given_back;
                    if let Err(e) = result {
                        outcome = Err(TransferError::Transfer(e));
                        break 'frame;
                    }
                }
                if !written {
                    self.stats.tiles_solid = self.stats.tiles_solid.saturating_add(1);
                }
                let drawn = core::mem::replace(&mut spare, core::mem::take(&mut idle));
                sink.start(rect, drawn);
                in_flight = true;
                self.stats.tiles_flushed = self.stats.tiles_flushed.saturating_add(1);
                tx += w;
            }
            ty += h;
        }
        if in_flight {
            let (given_back, result) = sink.finish();
            idle = given_back;
            if let (Err(e), Ok(())) = (result, &outcome) {
                outcome = Err(TransferError::Transfer(e));
            }
        }
        self.buffers = [spare, idle];
        outcome
    }
}
