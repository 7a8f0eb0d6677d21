//! The board's rendering code (`fixel_rp2040_st7789::draw_frame`) driven through mipidsi's ST7789
//! driver over a recording SPI bus and DC pin, on the host: the bytes the panel would receive
//! are checked against the host rendering of the same frame (one full-screen tile), and the command stream against
//! fixel's flush contract (one address window and one pixel stream per 240x16 band).

use core::cell::RefCell;
use core::convert::Infallible;
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::raw::{RawData, RawU16};
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{ErrorType as PinErrorType, OutputPin};
use embedded_hal::spi::{ErrorType as SpiErrorType, Operation, SpiDevice};
use fixel::pipeline::{SubPixelBits, Viewport};
use fixel_rp2040_st7789::{
    draw_frame, BandRenderer, Scene, BANDS, BAND_HEIGHT, BAND_PIXELS, HEIGHT, WIDTH,
};
use mipidsi::interface::SpiInterface;
use mipidsi::models::ST7789;
use mipidsi::options::ColorInversion;
use std::rc::Rc;

/// A whole frame in memory, as the host reference: the pixels `fill_contiguous` and
/// `fill_solid` write (the renderer never calls anything else).
struct FrameBuffer {
    pixels: Vec<Rgb565>,
}

impl FrameBuffer {
    fn new() -> Self {
        FrameBuffer {
            pixels: vec![Rgb565::default(); (WIDTH * HEIGHT) as usize],
        }
    }

    /// The frame in the panel's byte order: Rgb565 big-endian.
    fn be_bytes(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|&c| RawU16::from(c).into_inner().to_be_bytes())
            .collect()
    }
}

impl embedded_graphics_core::geometry::OriginDimensions for FrameBuffer {
    fn size(&self) -> Size {
        Size::new(WIDTH, HEIGHT)
    }
}

impl embedded_graphics_core::draw_target::DrawTarget for FrameBuffer {
    type Color = Rgb565;
    type Error = Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Infallible>
    where
        I: IntoIterator<Item = embedded_graphics_core::Pixel<Rgb565>>,
    {
        for embedded_graphics_core::Pixel(p, c) in pixels {
            if (0..WIDTH as i32).contains(&p.x) && (0..HEIGHT as i32).contains(&p.y) {
                self.pixels[(p.y as u32 * WIDTH + p.x as u32) as usize] = c;
            }
        }
        Ok(())
    }
}

/// What the panel sees: the DC level at each SPI write, and the bytes.
#[derive(Debug, Default)]
struct Wire {
    dc_high: bool,
    /// (DC high, bytes) per SPI write.
    writes: Vec<(bool, Vec<u8>)>,
}

#[derive(Clone)]
struct Spi(Rc<RefCell<Wire>>);
struct Dc(Rc<RefCell<Wire>>);
struct Rst;
struct NoDelay;

impl SpiErrorType for Spi {
    type Error = Infallible;
}

impl SpiDevice for Spi {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), Infallible> {
        let mut w = self.0.borrow_mut();
        for op in ops {
            match op {
                Operation::Write(bytes) => {
                    let dc = w.dc_high;
                    w.writes.push((dc, bytes.to_vec()));
                }
                other => panic!("the panel is write-only, got {other:?}"),
            }
        }
        Ok(())
    }
}

impl PinErrorType for Dc {
    type Error = Infallible;
}

impl OutputPin for Dc {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0.borrow_mut().dc_high = false;
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0.borrow_mut().dc_high = true;
        Ok(())
    }
}

impl PinErrorType for Rst {
    type Error = Infallible;
}

impl OutputPin for Rst {
    fn set_low(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

impl DelayNs for NoDelay {
    fn delay_ns(&mut self, _: u32) {}
}

/// One command (a byte sent with DC low) and the data bytes sent after it with DC high.
#[derive(Debug, PartialEq)]
struct Command {
    code: u8,
    data: Vec<u8>,
}

/// The wire's writes as commands; data before any command is an error.
fn commands(w: &Wire) -> Vec<Command> {
    let mut out: Vec<Command> = Vec::new();
    for (dc_high, bytes) in &w.writes {
        if *dc_high {
            let last = out.last_mut().expect("data bytes before any command");
            last.data.extend_from_slice(bytes);
        } else {
            assert_eq!(bytes.len(), 1, "a command is one byte: {bytes:?}");
            out.push(Command {
                code: bytes[0],
                data: Vec::new(),
            });
        }
    }
    out
}

const CASET: u8 = 0x2A;
const RASET: u8 = 0x2B;
const RAMWR: u8 = 0x2C;

/// The frame rendered on the host in one full-screen tile into a frame buffer, in the panel's
/// byte order: Rgb565 big-endian.
fn host_frame(scene: &Scene, frame: u32) -> Vec<u8> {
    let vp = Viewport::new(WIDTH, HEIGHT, SubPixelBits::DEFAULT).unwrap();
    let n = (WIDTH * HEIGHT) as usize;
    let (mut color, mut depth) = (vec![Rgb565::default(); n], vec![0u16; n]);
    let mut r = BandRenderer::new(vp, Size::new(WIDTH, HEIGHT), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new();
    draw_frame(scene, &mut r, &mut fb, frame).unwrap();
    fb.be_bytes()
}

fn be16(a: u32, b: u32) -> Vec<u8> {
    let (a, b) = (a as u16, b as u16);
    [a.to_be_bytes(), b.to_be_bytes()].concat()
}

#[test]
fn every_band_is_one_window_and_the_bytes_are_the_host_frame() {
    let wire = Rc::new(RefCell::new(Wire::default()));
    let mut spi_buffer = [0u8; 512];
    let interface = SpiInterface::new(Spi(wire.clone()), Dc(wire.clone()), &mut spi_buffer);
    let mut display = mipidsi::Builder::new(ST7789, interface)
        .display_size(WIDTH as u16, HEIGHT as u16)
        .invert_colors(ColorInversion::Inverted)
        .reset_pin(Rst)
        .init(&mut NoDelay)
        .unwrap();
    assert!(
        !commands(&wire.borrow()).is_empty(),
        "the init sequence went over the wire"
    );

    let scene = Scene::new().unwrap();
    let mut color = [Rgb565::default(); BAND_PIXELS];
    let mut depth = [0u16; BAND_PIXELS];
    let vp = Viewport::new(WIDTH, HEIGHT, SubPixelBits::DEFAULT).unwrap();
    let mut renderer =
        BandRenderer::new(vp, Size::new(WIDTH, BAND_HEIGHT), &mut color, &mut depth).unwrap();

    for frame in [0, 45, 101] {
        wire.borrow_mut().writes.clear();
        draw_frame(&scene, &mut renderer, &mut display, frame).unwrap();
        let stats = *renderer.stats();
        assert_eq!(stats.tiles_flushed, BANDS);
        let cmds = commands(&wire.borrow());

        // (b) Exactly 15 windows: CASET, RASET, RAMWR per band, nothing else.
        assert_eq!(cmds.len(), 3 * BANDS as usize, "frame {frame}");
        let mut pixels = Vec::with_capacity((WIDTH * HEIGHT * 2) as usize);
        for (band, c) in cmds.chunks(3).enumerate() {
            let y0 = band as u32 * BAND_HEIGHT;
            assert_eq!(c[0].code, CASET, "frame {frame} band {band}");
            assert_eq!(c[0].data, be16(0, WIDTH - 1), "frame {frame} band {band}");
            assert_eq!(c[1].code, RASET, "frame {frame} band {band}");
            assert_eq!(
                c[1].data,
                be16(y0, y0 + BAND_HEIGHT - 1),
                "frame {frame} band {band}"
            );
            assert_eq!(c[2].code, RAMWR, "frame {frame} band {band}");
            assert_eq!(
                c[2].data.len(),
                BAND_PIXELS * 2,
                "frame {frame} band {band}"
            );
            pixels.extend_from_slice(&c[2].data);
        }

        // (a) The pixel bytes are the host rendering, byte for byte.
        let host = host_frame(&scene, frame);
        assert_eq!(pixels.len(), host.len());
        if let Some(i) = pixels.iter().zip(&host).position(|(a, b)| a != b) {
            let p = i / 2;
            panic!(
                "frame {frame}: first differing byte {i} (pixel {}, {})",
                p as u32 % WIDTH,
                p as u32 / WIDTH
            );
        }

        // The frame shows the cube: textured and lit (many colours), on a black background,
        // with the bands above and below it sent as solid fills.
        let distinct: std::collections::HashSet<&[u8]> = host.chunks(2).collect();
        assert!(
            distinct.len() > 60,
            "frame {frame}: {} colours",
            distinct.len()
        );
        assert!(stats.fragments_passed > 10_000, "frame {frame}: {stats:?}");
        assert!(host.chunks(2).any(|c| c == [0, 0]), "frame {frame}");
    }
}

#[test]
fn the_scene_renders_the_same_in_any_band_height() {
    // The bands are a memory choice only: 240x16 and 240x40 give the same frame.
    let scene = Scene::new().unwrap();
    let vp = Viewport::new(WIDTH, HEIGHT, SubPixelBits::DEFAULT).unwrap();
    let (mut color, mut depth) = ([Rgb565::default(); 240 * 40], [0u16; 240 * 40]);
    let mut r = BandRenderer::new(vp, Size::new(WIDTH, 40), &mut color, &mut depth).unwrap();
    let mut fb = FrameBuffer::new();
    draw_frame(&scene, &mut r, &mut fb, 7).unwrap();
    assert_eq!(fb.be_bytes(), host_frame(&scene, 7));
}
