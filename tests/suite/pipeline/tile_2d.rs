//! A tile as an embedded-graphics `DrawTarget`: 2D primitives and text drawn in screen
//! coordinates in the draw closure land on the frame exactly where they land when drawn
//! straight onto a frame buffer, for every tile size, composited over the 3D draw calls.

use embedded_graphics::mono_font::{ascii::FONT_6X10, MonoTextStyle, MonoTextStyleBuilder};
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{
    Circle, Line, PrimitiveStyle, PrimitiveStyleBuilder, Rectangle,
};
use embedded_graphics::text::Text;
use embedded_graphics_core::pixelcolor::Rgb565;
use fixel::host::FrameBuffer;
use fixel::pipeline::{Depth16, RenderState, Renderer, Stats, SubPixelBits, Viewport};
use fixel::shade::{GouraudFs, GouraudVs};
use std::convert::Infallible;

const W: u32 = 64;
const H: u32 = 40;

/// A frame buffer that takes single pixels only: the default `fill_contiguous` and
/// `fill_solid` of embedded-graphics, the reference for the tile's own.
struct PixelsOnly(FrameBuffer<Rgb565>);

impl OriginDimensions for PixelsOnly {
    fn size(&self) -> Size {
        self.0.size()
    }
}

impl DrawTarget for PixelsOnly {
    type Color = Rgb565;
    type Error = Infallible;
    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb565>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Infallible> {
        self.0.draw_iter(pixels)
    }
}

/// Colours `0, 1, 2, ...` as Rgb565 raw values.
fn ramp(n: u16) -> impl Iterator<Item = Rgb565> {
    (0..n).map(|i| Rgb565::new((i % 32) as u8, (i / 32 % 64) as u8, (i / 2048) as u8))
}

/// Every kind of call the embedded-graphics primitives make, straddling tiles and the screen
/// edges: `fill_solid` (filled rectangle, circle spans), `draw_iter` (line, text without
/// background), `fill_contiguous` (text with background, direct calls with a colour ramp, one
/// shorter than its area).
fn overlay<T: DrawTarget<Color = Rgb565, Error = Infallible>>(t: &mut T) {
    let Ok(()) = Rectangle::new(Point::new(-5, 3), Size::new(20, 10))
        .into_styled(PrimitiveStyle::with_fill(Rgb565::RED))
        .draw(t);
    let style = PrimitiveStyleBuilder::new()
        .fill_color(Rgb565::GREEN)
        .stroke_color(Rgb565::BLUE)
        .stroke_width(2)
        .build();
    let Ok(()) = Circle::new(Point::new(30, 5), 21)
        .into_styled(style)
        .draw(t);
    let Ok(()) = Line::new(Point::new(0, 39), Point::new(63, 0))
        .into_styled(PrimitiveStyle::with_stroke(Rgb565::WHITE, 1))
        .draw(t);
    let Ok(_) = Text::new(
        "over",
        Point::new(3, 24),
        MonoTextStyle::new(&FONT_6X10, Rgb565::YELLOW),
    )
    .draw(t);
    let boxed = MonoTextStyleBuilder::new()
        .font(&FONT_6X10)
        .text_color(Rgb565::BLACK)
        .background_color(Rgb565::CYAN)
        .build();
    let Ok(_) = Text::new("fixel 3D", Point::new(30, 36), boxed).draw(t);
    let Ok(()) = t.fill_contiguous(
        &Rectangle::new(Point::new(50, -3), Size::new(20, 12)),
        ramp(240),
    );
    let Ok(()) = t.fill_contiguous(
        &Rectangle::new(Point::new(10, 12), Size::new(30, 6)),
        ramp(100),
    );
    let Ok(()) = t.fill_contiguous(
        &Rectangle::new(Point::new(-3, 37), Size::new(5, 5)),
        ramp(25),
    );
}

/// The frame with `draw` then the 2D overlay in every tile, in `tw x th` tiles.
fn tiled(
    tw: u32,
    th: u32,
    mut draw: impl FnMut(&mut fixel::pipeline::Tile<'_, Rgb565, Depth16>),
) -> (FrameBuffer<Rgb565>, Stats) {
    let vp = Viewport::new(W, H, SubPixelBits::DEFAULT).unwrap();
    let n = (tw * th) as usize;
    let (mut color, mut depth) = (vec![Rgb565::BLACK; n], vec![0u16; n]);
    let mut r =
        Renderer::<Rgb565, Depth16>::new(vp, Size::new(tw, th), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new(W, H);
    r.render(&mut fb, |tile| {
        assert_eq!(
            tile.bounding_box(),
            Rectangle::new(Point::zero(), Size::new(W, H))
        );
        draw(tile)
    })
    .unwrap();
    (fb, *r.stats())
}

#[test]
fn primitives_land_as_on_a_frame_buffer_for_every_tile_size() {
    let mut reference = PixelsOnly(FrameBuffer::new(W, H));
    overlay(&mut reference);
    let reference = reference.0;
    // Spot checks of the reference itself: the rectangle's corners, the circle's fill, the
    // ramp's colour at the screen's top right.
    assert_eq!(reference.get(0, 3), Some(Rgb565::RED));
    assert_eq!(reference.get(14, 11), Some(Rgb565::RED));
    assert_eq!(reference.get(36, 20), Some(Rgb565::GREEN));
    assert_eq!(reference.get(50, 0), ramp(61).last());
    for (tw, th) in [(W, H), (W, 8), (13, 7), (1, H), (W, 1)] {
        let (fb, stats) = tiled(tw, th, |tile| {
            overlay(tile);
        });
        assert!(
            fb == reference,
            "{tw}x{th}: the frame differs from the frame buffer's"
        );
        // The line crosses every band, so no band is flushed as a solid tile.
        if tw == W {
            assert_eq!(stats.tiles_solid, 0, "{tw}x{th}");
        }
    }
}

#[test]
fn untouched_tiles_stay_solid() {
    let (fb, stats) = tiled(W, 8, |tile| {
        let Ok(()) = Rectangle::new(Point::new(10, 17), Size::new(3, 2))
            .into_styled(PrimitiveStyle::with_fill(Rgb565::RED))
            .draw(tile);
    });
    assert_eq!((stats.tiles_flushed, stats.tiles_solid), (5, 4));
    let red: Vec<(u32, u32)> = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| fb.get(x, y) == Some(Rgb565::RED))
        .collect();
    assert_eq!(
        red,
        [(10, 17), (11, 17), (12, 17), (10, 18), (11, 18), (12, 18)]
    );
}

#[test]
fn overlay_composites_over_meshes_in_the_same_flush() {
    let sphere = fixel::scenes::sphere_mesh().unwrap();
    let vs = GouraudVs {
        mvp: fixel::scenes::s1_mvp(0, W, H).unwrap(),
    };
    let frame = |tw, th| {
        tiled(tw, th, |tile| {
            tile.draw(&sphere, &vs, &GouraudFs, &RenderState::default());
            overlay(tile);
        })
    };
    let (bands, stats) = frame(W, 8);
    let (odd, _) = frame(13, 7);
    assert!(
        bands == odd,
        "the composited frame depends on the tile size"
    );
    assert!(stats.fragments_passed > 500);
    // Sphere pixels survive where nothing 2D was drawn, and the overlay covers the sphere.
    let (sphere_only, _) = tiled(W, 8, |tile| {
        tile.draw(&sphere, &vs, &GouraudFs, &RenderState::default());
    });
    let mut reference = PixelsOnly(sphere_only.clone());
    overlay(&mut reference);
    assert!(
        bands == reference.0,
        "the overlay is not drawn over the 3D frame"
    );
    assert!(sphere_only
        .pixels()
        .iter()
        .zip(bands.pixels())
        .any(|(a, b)| a != b && *a != Rgb565::BLACK));
}

#[test]
fn extreme_areas_are_clipped_without_overflow() {
    for (tw, th) in [(W, 8), (13, 7)] {
        let (fb, stats) = tiled(tw, th, |tile| {
            // Covers the whole screen: x and y from -2^31 to 2^31 - 2.
            let Ok(()) = tile.fill_solid(
                &Rectangle::new(
                    Point::new(i32::MIN, i32::MIN),
                    Size::new(u32::MAX, u32::MAX),
                ),
                Rgb565::MAGENTA,
            );
            // Right of the screen, its far edge beyond `i32::MAX`.
            let Ok(()) = tile.fill_solid(
                &Rectangle::new(Point::new(i32::MAX - 5, 0), Size::new(u32::MAX, 3)),
                Rgb565::RED,
            );
            // The ten colours all fall far left of the screen.
            let Ok(()) = tile.fill_contiguous(
                &Rectangle::new(Point::new(i32::MIN, 2), Size::new(u32::MAX, 2)),
                ramp(10),
            );
            let Ok(()) = tile.draw_iter([
                Pixel(Point::new(i32::MIN, i32::MAX), Rgb565::RED),
                Pixel(Point::new(i32::MAX, i32::MIN), Rgb565::RED),
                Pixel(Point::new(-1, 0), Rgb565::RED),
                Pixel(Point::new(W as i32, 0), Rgb565::RED),
                Pixel(Point::new(5, 0), Rgb565::GREEN),
            ]);
        });
        assert_eq!(stats.tiles_solid, 0);
        for y in 0..H {
            for x in 0..W {
                let want = if (x, y) == (5, 0) {
                    Rgb565::GREEN
                } else {
                    Rgb565::MAGENTA
                };
                assert_eq!(fb.get(x, y), Some(want), "{tw}x{th} ({x}, {y})");
            }
        }
    }
}
