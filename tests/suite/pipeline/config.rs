//! Renderer configuration: buffer sizes (the RAM figures) and the typed configuration errors.

use crate::common::*;
use embedded_graphics_core::geometry::{Point, Size};
use embedded_graphics_core::pixelcolor::{Rgb565, Rgb888, RgbColor};
use fixel::host::{FrameBuffer, StrictError, StrictTarget};
use fixel::pipeline::viewport::{Dimension, MAX_SCREEN_SIZE};
use fixel::pipeline::{ConfigError, RenderError};
use fixel::pipeline::{Depth16, Depth32, Renderer, Stats, SubPixelBits, Viewport, ViewportError};

fn buffer_bytes<C, D>(w: u32, h: u32, tw: u32, th: u32) -> usize
where
    C: embedded_graphics_core::pixelcolor::PixelColor + Default,
    D: fixel::pipeline::DepthFormat,
{
    let vp = Viewport::new(w, h, SubPixelBits::DEFAULT).unwrap();
    let n = (tw * th) as usize;
    let (mut color, mut depth) = (vec![C::default(); n], vec![D::CLEAR; n]);
    let mut r = Renderer::<C, D>::new(vp, Size::new(tw, th), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::<C>::new(w, h);
    r.render(&mut fb, |_| {}).unwrap();
    r.stats().buffer_bytes
}

#[test]
fn buffer_bytes_are_the_ram_table() {
    // 240x16 bands, Rgb565 + Depth16: 3840 · (2 + 2).
    assert_eq!(buffer_bytes::<Rgb565, Depth16>(240, 240, 240, 16), 15_360);
    assert_eq!(buffer_bytes::<Rgb565, Depth32>(240, 240, 240, 16), 23_040);
    assert_eq!(buffer_bytes::<Rgb565, Depth16>(320, 240, 32, 32), 4_096);
    // Rgb888 is stored in a u32 by embedded-graphics: 4 bytes per pixel.
    assert_eq!(std::mem::size_of::<Rgb888>(), 4);
    assert_eq!(buffer_bytes::<Rgb888, Depth16>(320, 240, 320, 240), 460_800);
    assert_eq!(buffer_bytes::<Rgb888, Depth32>(320, 240, 320, 240), 614_400);
    // Buffers larger than a tile are allowed; the figure counts what a tile uses.
    let vp = Viewport::new(64, 64, SubPixelBits::DEFAULT).unwrap();
    let (mut c, mut d) = (vec![Rgb565::BLACK; 4096], vec![0u16; 4096]);
    let mut r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(8, 8), &mut c, &mut d).unwrap();
    r.render(&mut FrameBuffer::new(64, 64), |_| {}).unwrap();
    assert_eq!(r.stats().buffer_bytes, 256);
    assert_eq!(r.stats().tiles_flushed, 64);
}

#[test]
fn s2_uses_15360_bytes() {
    let mut color = vec![Rgb565::BLACK; 240 * 16];
    let mut depth = vec![0u16; 240 * 16];
    let mut stats = Stats::default();
    let mut fb = FrameBuffer::<Rgb565>::new(240, 240);
    fixel::scenes::render_s2_frame(
        0,
        fixel::scenes::SphereShading::Flat,
        &mut color,
        &mut depth,
        &mut fb,
        &mut stats,
    )
    .unwrap();
    assert_eq!(stats.buffer_bytes, 15_360);
}

#[test]
fn bad_tile_sizes_and_small_buffers_are_config_errors() {
    let vp = Viewport::new(320, 240, SubPixelBits::DEFAULT).unwrap();
    let (mut c, mut d) = (vec![Rgb565::BLACK; 320 * 241], vec![0u16; 320 * 241]);
    for (tw, th) in [
        (321, 16),
        (320, 241),
        (0, 16),
        (16, 0),
        (0, 0),
        (u32::MAX, 1),
    ] {
        let r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(tw, th), &mut c, &mut d);
        let tile_size = ConfigError::TileSize {
            tile: Size::new(tw, th),
            screen: Size::new(320, 240),
        };
        assert_eq!(r.err(), Some(tile_size), "{tw}x{th}");
    }
    assert!(Renderer::<Rgb565, Depth16>::new(vp, Size::new(320, 240), &mut c, &mut d).is_ok());
    let (mut c, mut d) = (vec![Rgb565::BLACK; 3839], vec![0u16; 3840]);
    let r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(240, 16), &mut c, &mut d);
    let small = ConfigError::BufferTooSmall {
        needed: 3840,
        given: 3839,
    };
    assert_eq!(r.err(), Some(small));
    let (mut c, mut d) = (vec![Rgb565::BLACK; 4000], vec![0u16; 100]);
    let r = Renderer::<Rgb565, Depth16>::new(vp, Size::new(240, 16), &mut c, &mut d);
    let small = ConfigError::BufferTooSmall {
        needed: 3840,
        given: 100,
    };
    assert_eq!(r.err(), Some(small));
    // Viewports and sub-pixel precision are checked at construction too.
    let size = |dimension, value| ViewportError::Size {
        dimension,
        value,
        max: MAX_SCREEN_SIZE,
    };
    let vp = |w, h| Viewport::new(w, h, SubPixelBits::DEFAULT);
    assert_eq!(vp(0, 1), Err(size(Dimension::Width, 0)));
    assert_eq!(vp(4097, 1), Err(size(Dimension::Width, 4097)));
    assert_eq!(vp(1, 0), Err(size(Dimension::Height, 0)));
    assert_eq!(vp(4096, 4097), Err(size(Dimension::Height, 4097)));
    assert_eq!(vp(0, 0), Err(size(Dimension::Width, 0)));
    assert!(vp(4096, 4096).is_ok());
    assert_eq!(
        vp(1, 4097).unwrap_err().to_string(),
        "the viewport height is 4097, it must be in 1..=4096"
    );
    assert!(SubPixelBits::new(9).is_none());
    assert_eq!(SubPixelBits::new(8), Some(SubPixelBits::DEFAULT));
}

#[test]
fn target_errors_pass_through() {
    // The target is 8 rows shorter than the viewport: the third 64x16 tile is out of bounds.
    let vp = Viewport::new(64, 48, SubPixelBits::DEFAULT).unwrap();
    let (mut c, mut d) = ([Rgb888::BLACK; 64 * 16], [0u16; 64 * 16]);
    let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(64, 16), &mut c, &mut d).unwrap();
    let mut st = StrictTarget::<Rgb888>::new(64, 40);
    let err = r.render(&mut st, |_| {}).unwrap_err();
    assert_eq!(err, StrictError::OutOfBounds(Point::new(0, 32)));
    assert_eq!(st.flushes.len(), 2);
    // The same through `try_render`, and a draw error stops the frame before its tile.
    let mut st = StrictTarget::<Rgb888>::new(64, 40);
    let err = r.try_render(&mut st, |_| Ok::<(), ()>(())).unwrap_err();
    assert_eq!(
        err,
        RenderError::Target(StrictError::OutOfBounds(Point::new(0, 32)))
    );
    let mut st = StrictTarget::<Rgb888>::new(64, 48);
    let err = r
        .try_render(&mut st, |t| {
            if t.rect().top_left.y == 16 {
                Err(7)
            } else {
                Ok(())
            }
        })
        .unwrap_err();
    assert_eq!(err, RenderError::Draw(7));
    assert_eq!(st.flushes.len(), 1);
}

#[test]
fn clear_colour_fills_empty_tiles() {
    let scr = Screen::new(16, 16, 8);
    let vp = scr.viewport();
    let (mut c, mut d) = ([Rgb888::BLACK; 64], [0u16; 64]);
    let mut r = Renderer::<Rgb888, Depth16>::new(vp, Size::new(8, 8), &mut c, &mut d).unwrap();
    r.set_clear_color(Rgb888::BLUE);
    let mut st = StrictTarget::<Rgb888>::new(16, 16);
    r.render(&mut st, |_| {}).unwrap();
    assert!(st.frame.pixels().iter().all(|p| *p == Rgb888::BLUE));
    assert_eq!((r.stats().tiles_flushed, r.stats().tiles_solid), (4, 4));
}
