//! The firmware image: a Raspberry Pi Pico (RP2040) driving an ST7789 240x240 panel over SPI1
//! through mipidsi, showing the rotating cube of the library part (`src/lib.rs`) frame after
//! frame. Wiring, clocks, memory and flashing: README.md.
//!
//! Start-up unwraps (taking the peripherals, the clocks, the SPI device, the panel's init
//! sequence, the scene's constants) stop the board with the panic handler, before the first
//! frame. The render loop has no unwrap and nothing that panics: a frame that fails is counted
//! and the next one is drawn.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]
// No unsafe code but the boot loader's placement (`link_section` counts as unsafe).
#![deny(unsafe_code)]

#[cfg(target_os = "none")]
mod board {
    use embedded_hal::digital::OutputPin;
    use embedded_hal_bus::spi::ExclusiveDevice;
    use fixel::pipeline::{SubPixelBits, Viewport};
    use fixel_rp2040_st7789::{
        draw_frame, BandRenderer, Scene, BAND_HEIGHT, BAND_PIXELS, HEIGHT, WIDTH,
    };
    use mipidsi::interface::SpiInterface;
    use mipidsi::models::ST7789;
    use mipidsi::options::ColorInversion;
    use rp2040_hal as hal;
    use rp2040_hal::fugit::RateExtU32;
    use rp2040_hal::pac;
    use rp2040_hal::Clock;

    /// The second-stage bootloader for the Pico's W25Q16 flash, first 256 bytes of the image.
    #[allow(unsafe_code)]
    #[link_section = ".boot2"]
    #[used]
    pub static BOOT2_FIRMWARE: [u8; 256] = rp2040_boot2::BOOT_LOADER_W25Q080;

    /// The Pico's crystal.
    const XTAL_FREQ_HZ: u32 = 12_000_000;

    /// The SPI clock asked for: the ST7789's fastest write clock (16 ns cycle) and the RP2040's
    /// fastest (`clk_peri / 2` at the default 125 MHz).
    const SPI_HZ: u32 = 62_500_000;

    #[hal::entry]
    fn main() -> ! {
        let mut pac = pac::Peripherals::take().unwrap();
        let mut watchdog = hal::Watchdog::new(pac.WATCHDOG);
        let Ok(clocks) = hal::clocks::init_clocks_and_plls(
            XTAL_FREQ_HZ,
            pac.XOSC,
            pac.CLOCKS,
            pac.PLL_SYS,
            pac.PLL_USB,
            &mut pac.RESETS,
            &mut watchdog,
        ) else {
            panic!("clock setup failed");
        };
        let sio = hal::Sio::new(pac.SIO);
        let pins = hal::gpio::Pins::new(
            pac.IO_BANK0,
            pac.PADS_BANK0,
            sio.gpio_bank0,
            &mut pac.RESETS,
        );
        let mut timer = hal::Timer::new(pac.TIMER, &mut pac.RESETS, &clocks);

        // SPI1 on GP10 (SCK) and GP11 (MOSI); the panel sends nothing back.
        let sck = pins.gpio10.into_function::<hal::gpio::FunctionSpi>();
        let mosi = pins.gpio11.into_function::<hal::gpio::FunctionSpi>();
        let spi = hal::spi::Spi::<_, _, _, 8>::new(pac.SPI1, (mosi, sck)).init(
            &mut pac.RESETS,
            clocks.peripheral_clock.freq(),
            SPI_HZ.Hz(),
            embedded_hal::spi::MODE_3,
        );
        let cs = pins.gpio9.into_push_pull_output();
        let dc = pins.gpio8.into_push_pull_output();
        let rst = pins.gpio12.into_push_pull_output();
        let mut backlight = pins.gpio13.into_push_pull_output();

        let spi = ExclusiveDevice::new_no_delay(spi, cs).unwrap();
        // mipidsi gathers pixel bytes here before each SPI write: 512 bytes = 256 pixels.
        let mut spi_buffer = [0u8; 512];
        let interface = SpiInterface::new(spi, dc, &mut spi_buffer);
        let mut display = mipidsi::Builder::new(ST7789, interface)
            .display_size(WIDTH as u16, HEIGHT as u16)
            .invert_colors(ColorInversion::Inverted)
            .reset_pin(rst)
            .init(&mut timer)
            .unwrap();
        backlight.set_high().unwrap();

        // The two band buffers, 15,360 bytes, on the stack of a `main` that never returns.
        let mut color = [embedded_graphics_core::pixelcolor::Rgb565::default(); BAND_PIXELS];
        let mut depth = [0u16; BAND_PIXELS];
        let viewport = Viewport::new(WIDTH, HEIGHT, SubPixelBits::DEFAULT).unwrap();
        let band = embedded_graphics_core::geometry::Size::new(WIDTH, BAND_HEIGHT);
        let mut renderer = BandRenderer::new(viewport, band, &mut color, &mut depth).unwrap();
        let scene = Scene::new().unwrap();

        let mut frame: u32 = 0;
        let mut failed: u32 = 0;
        loop {
            if draw_frame(&scene, &mut renderer, &mut display, frame).is_err() {
                failed = failed.wrapping_add(1);
            }
            frame = frame.wrapping_add(1);
            core::hint::black_box(failed);
        }
    }

    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        loop {
            cortex_m::asm::nop();
        }
    }
}

/// On the host the image is never run: the library part is tested through `tests/panel.rs`.
#[cfg(not(target_os = "none"))]
fn main() {}
