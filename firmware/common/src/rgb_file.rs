//! [`RgbFile`]: a `DrawTarget` of any screen size and colour that writes the frame to a host
//! file as 8-bit RGB, row by row from the top, three bytes per pixel: the pixel data of the PNG
//! the simulator (`fixel render`) writes for the same frame. Each colour becomes `Rgb888`
//! through embedded-graphics' conversion, the one the simulator's PNG uses (an Rgb565 frame's
//! bytes are exact there too). Each tile row is written at its place in the file, so tiles
//! may have any shape and order.
//!
//! It checks the flush contract as [`crate::FrameSink`] does (tiles inside the screen, one
//! colour per pixel, no per-pixel `draw_iter`) for a screen of the size it is given.

use core::marker::PhantomData;

use cortex_m_semihosting::hprintln;
use embedded_graphics_core::pixelcolor::{PixelColor, Rgb888, RgbColor};
use embedded_graphics_core::prelude::*;
use embedded_graphics_core::primitives::Rectangle;

use crate::semihost::HostFile;
use crate::FlushError;

/// See the module docs. `ROW` pixels are written per semihosting call (3·`ROW` bytes of stack
/// while a tile is flushed).
pub struct RgbFile<C, const ROW: usize> {
    file: HostFile,
    width: u32,
    height: u32,
    pixels: u32,
    fault: Option<FlushError>,
    color: PhantomData<C>,
}

impl<C, const ROW: usize> RgbFile<C, ROW> {
    /// A `width x height` screen written to `file`.
    pub fn new(file: HostFile, width: u32, height: u32) -> Self {
        RgbFile {
            file,
            width,
            height,
            pixels: 0,
            fault: None,
            color: PhantomData,
        }
    }

    /// Pixels flushed so far.
    pub fn pixels(&self) -> u32 {
        self.pixels
    }

    /// The first contract violation or failed write, if any (already printed).
    pub fn fault(&self) -> Option<FlushError> {
        self.fault
    }

    #[cold]
    #[inline(never)]
    fn fail(&mut self, e: FlushError, area: Option<&Rectangle>) -> Result<(), FlushError> {
        if self.fault.is_none() {
            self.fault = Some(e);
        }
        hprintln!("FAIL: flush contract violated: {:?} (area {:?})", e, area);
        Err(e)
    }
}

impl<C, const ROW: usize> OriginDimensions for RgbFile<C, ROW> {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl<C: PixelColor + Into<Rgb888>, const ROW: usize> DrawTarget for RgbFile<C, ROW> {
    type Color = C;
    type Error = FlushError;

    fn draw_iter<I>(&mut self, _pixels: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<C>>,
    {
        self.fail(FlushError::PerPixelDraw, None)
    }

    #[inline(never)]
    fn fill_contiguous<I>(&mut self, area: &Rectangle, colors: I) -> Result<(), Self::Error>
    where
        I: IntoIterator<Item = C>,
    {
        let Size { width, height } = area.size;
        if width == 0 || height == 0 {
            return self.fail(FlushError::EmptyTile, Some(area));
        }
        let (x0, y0) = (area.top_left.x as i64, area.top_left.y as i64);
        if x0 < 0
            || y0 < 0
            || x0 + width as i64 > self.width as i64
            || y0 + height as i64 > self.height as i64
        {
            return self.fail(FlushError::OutsideScreen, Some(area));
        }
        let mut colors = colors.into_iter();
        let mut buf = [[0u8; 3]; ROW];
        let mut io_ok = true;
        for row in 0..height as usize {
            let start = ((y0 as usize + row) * self.width as usize + x0 as usize) * 3;
            io_ok &= self.file.seek(start).is_ok();
            let mut left = width as usize;
            while left > 0 {
                let n = left.min(ROW);
                for px in buf.iter_mut().take(n) {
                    let Some(c) = colors.next() else {
                        return self.fail(FlushError::ShortIterator, Some(area));
                    };
                    let c: Rgb888 = c.into();
                    *px = [c.r(), c.g(), c.b()];
                }
                io_ok &= self.file.write_all(buf[..n].as_flattened()).is_ok();
                left -= n;
            }
        }
        self.pixels += width * height;
        if !io_ok {
            return self.fail(FlushError::HostWrite, None);
        }
        Ok(())
    }
}
