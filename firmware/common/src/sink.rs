//! [`FrameSink`]: the firmware's `DrawTarget`. It checks the flush contract, streams each tile's
//! pixels to a host file as little-endian `u16`, hashes the same bytes with FNV-1a 64 and
//! measures the time spent in it (the "flush" stage).

use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565};
use embedded_graphics_core::prelude::*;
use embedded_graphics_core::primitives::Rectangle;

use cortex_m_semihosting::hprintln;

use crate::semihost::HostFile;
use crate::{Clock, HEIGHT, WIDTH};

/// FNV-1a 64 offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a 64 prime.
pub const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// `h * FNV_PRIME` (mod 2^64) with 32x32->32 multiplies only.
///
/// FNV_PRIME = 2^40 + 0x1b3, so `h * p = h * 0x1b3 + (h << 40)`. The Cortex-M0 has no
/// 32x32->64 multiply: a plain `u64` product is a call to `__aeabi_lmul` (about 40
/// instructions); splitting the low word into 16-bit halves keeps every partial product below
/// 2^26 and costs about a dozen (measured with `run.sh`: it less than halves the M0's flush). On
/// the M4 (UMULL + MLA) the plain product is cheaper and is used. Checked by the host test: the
/// frame hashes must equal the host's FNV-1a of the same bytes.
#[cfg(no_umull)]
#[inline(always)]
pub fn fnv_mul(h: u64) -> u64 {
    const P: u32 = 0x1b3;
    let (lo, hi) = (h as u32, (h >> 32) as u32);
    let lo_lo = (lo & 0xffff) * P; // < 2^25
    let mid = (lo >> 16) * P + (lo_lo >> 16); // < 2^26; lo * P = mid * 2^16 + (lo_lo & 0xffff)
    let new_lo = (mid << 16) | (lo_lo & 0xffff);
    let new_hi = hi
        .wrapping_mul(P)
        .wrapping_add(mid >> 16)
        .wrapping_add(lo << 8);
    ((new_hi as u64) << 32) | new_lo as u64
}

/// `h * FNV_PRIME` (mod 2^64).
#[cfg(not(no_umull))]
#[inline(always)]
pub fn fnv_mul(h: u64) -> u64 {
    h.wrapping_mul(FNV_PRIME)
}

/// A broken flush contract, or a failed host write. No payload, so that the renderer's
/// `Result`s that carry it stay small on the Cortex-M0's stack: the details are printed when
/// the fault happens.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum FlushError {
    /// `fill_contiguous` with a rectangle that is not inside the 240x240 screen.
    OutsideScreen,
    /// `fill_contiguous` with an empty rectangle.
    EmptyTile,
    /// The colour iterator ended before the rectangle was full.
    ShortIterator,
    /// `draw_iter` was called: the renderer must flush whole tiles.
    PerPixelDraw,
    /// The semihosting write failed.
    HostWrite,
}

/// What a sink saw of one frame.
pub struct FrameSummary {
    /// FNV-1a 64 of the flushed bytes, in order.
    pub hash: u64,
    /// Tiles flushed.
    pub tiles: u32,
    /// Pixels flushed.
    pub pixels: u32,
    /// The first contract violation, if any (already printed).
    pub fault: Option<FlushError>,
}

/// See the module docs. `CHUNK` bytes of stack buffer per semihosting write.
pub struct FrameSink<'c, const CHUNK: usize> {
    clock: &'c Clock,
    file: HostFile,
    hash: u64,
    /// Ticks inside `fill_contiguous`; a frame's fit a `u32` on both boards (the M0's whole
    /// frame, 240 M instructions, is 3.8 M ticks).
    flush_ticks: u32,
    tiles: u16,
    pixels: u32,
    fault: Option<FlushError>,
}

impl<'c, const CHUNK: usize> FrameSink<'c, CHUNK> {
    const CHUNK_OK: () = assert!(CHUNK >= 2 && CHUNK & 1 == 0, "CHUNK must be even and >= 2");

    /// A sink writing to `file`.
    pub fn new(clock: &'c Clock, file: HostFile) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::CHUNK_OK;
        FrameSink {
            clock,
            file,
            hash: FNV_OFFSET,
            flush_ticks: 0,
            tiles: 0,
            pixels: 0,
            fault: None,
        }
    }

    /// Ticks spent inside `fill_contiguous` so far.
    pub fn flush_ticks(&self) -> u64 {
        self.flush_ticks as u64
    }

    /// What the sink saw so far.
    pub fn summary(&self) -> FrameSummary {
        FrameSummary {
            hash: self.hash,
            tiles: self.tiles as u32,
            pixels: self.pixels,
            fault: self.fault,
        }
    }

    /// Records (the first) and prints (every) contract violation.
    #[cold]
    #[inline(never)]
    fn fail(
        &mut self,
        e: FlushError,
        area: Option<&Rectangle>,
        got: u32,
    ) -> Result<(), FlushError> {
        if self.fault.is_none() {
            self.fault = Some(e);
        }
        match area {
            Some(a) => hprintln!(
                "FAIL: flush contract violated: {:?} at tile {} (area {:?}, {} colours delivered)",
                e,
                self.tiles,
                a,
                got
            ),
            None => hprintln!(
                "FAIL: flush contract violated: {:?} at tile {}",
                e,
                self.tiles
            ),
        }
        Err(e)
    }

    /// Out of line: its `CHUNK`-byte buffer then takes stack only while a tile is flushed, not
    /// in the frame of the renderer that calls `fill_contiguous`.
    #[inline(never)]
    fn stream<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), FlushError>
    where
        I: IntoIterator<Item = Rgb565>,
    {
        let Size { width, height } = area.size;
        if width == 0 || height == 0 {
            return self.fail(FlushError::EmptyTile, Some(area), 0);
        }
        let (x0, y0) = (area.top_left.x as i64, area.top_left.y as i64);
        if x0 < 0
            || y0 < 0
            || x0 + width as i64 > WIDTH as i64
            || y0 + height as i64 > HEIGHT as i64
        {
            return self.fail(FlushError::OutsideScreen, Some(area), 0);
        }
        // Inside a 240x240 screen: cannot overflow.
        let n = width * height;

        let mut buf = [0u8; CHUNK];
        let mut fill = 0;
        let mut got = 0u32;
        let mut hash = self.hash;
        let mut io_ok = true;
        for c in colors.into_iter().take(n as usize) {
            let [lo, hi] = c.into_storage().to_le_bytes();
            hash = fnv_mul(fnv_mul(hash ^ lo as u64) ^ hi as u64);
            buf[fill] = lo;
            buf[fill + 1] = hi;
            fill += 2;
            if fill == CHUNK {
                io_ok &= self.file.write_all(&buf).is_ok();
                fill = 0;
            }
            got += 1;
        }
        if fill > 0 {
            io_ok &= self.file.write_all(&buf[..fill]).is_ok();
        }
        self.hash = hash;
        self.tiles = self.tiles.saturating_add(1);
        self.pixels += got;
        if got != n {
            return self.fail(FlushError::ShortIterator, Some(area), got);
        }
        if !io_ok {
            return self.fail(FlushError::HostWrite, None, 0);
        }
        Ok(())
    }
}

impl<const CHUNK: usize> OriginDimensions for FrameSink<'_, CHUNK> {
    fn size(&self) -> Size {
        Size::new(WIDTH, HEIGHT)
    }
}

impl<const CHUNK: usize> DrawTarget for FrameSink<'_, CHUNK> {
    type Color = Rgb565;
    type Error = FlushError;

    fn draw_iter<I>(&mut self, _pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        self.fail(FlushError::PerPixelDraw, None, 0)
    }

    #[inline(never)]
    fn fill_contiguous<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Self::Color>,
    {
        let t0 = self.clock.now();
        let result = self.stream(area, colors);
        self.flush_ticks = self
            .flush_ticks
            .saturating_add((self.clock.now() - t0).min(u32::MAX as u64) as u32);
        result
    }
}

/// A `DrawTarget` that only counts the pixels it is given (for measurements of the renderer
/// without the flush).
#[derive(Default)]
pub struct CountingSink {
    /// Pixels flushed.
    pub pixels: u32,
}

impl OriginDimensions for CountingSink {
    fn size(&self) -> Size {
        Size::new(WIDTH, HEIGHT)
    }
}

impl DrawTarget for CountingSink {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        self.pixels += pixels.into_iter().count() as u32;
        Ok(())
    }

    fn fill_contiguous<I>(&mut self, area: &Rectangle, _colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Self::Color>,
    {
        self.pixels += area.size.width * area.size.height;
        Ok(())
    }
}
