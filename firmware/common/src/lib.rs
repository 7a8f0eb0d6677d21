//! Shared firmware harness for fixel under QEMU (issue 3).
//!
//! Each image (`fixel-fw-m4`, `fixel-fw-m0`) is a `#[entry]` that calls [`run`] with its
//! [`Board`]. [`run`] renders S2 frames 0, 50, 100 and 150 for every variant of the board into a
//! [`FrameSink`], which
//! - checks the flush contract (one `fill_contiguous` per tile, every tile non-empty and inside
//!   the 240x240 screen, exactly one colour per pixel of the tile, the tile areas of a frame add
//!   up to 240*240 pixels, no per-pixel `draw_iter`),
//! - streams the tile's pixels as little-endian `u16` to a host file through semihosting
//!   (`target/fw-out/<board>-<variant>-<frame:04>.raw`, relative to QEMU's working directory),
//! - folds the same bytes into an FNV-1a 64 hash,
//! - times itself (the "flush" stage).
//!
//! Output, one line per frame (parsed by `run.sh` and `tests/firmware_qemu.rs`):
//! `frame 0 gouraud hash 0x… insns N flush N geometry N|n/a raster N shaded N tiles N raster/px X render/px X`
//! followed by `stack high-water N bytes …`. The process exits through semihosting with status 0
//! when every frame rendered and met the contract, 1 otherwise (also on panic or HardFault).
//!
//! Instruction counts: QEMU runs with `-icount shift=0`, so virtual time advances exactly 1 ns
//! per guest instruction. SysTick runs on the core clock QEMU gives the board (25 MHz on
//! mps2-an386, 16 MHz on the micro:bit), so one tick is 40 resp. 62.5 instructions; [`clock`]
//! converts and checks the ratio at start-up against a loop of known length. Stages: "flush" is
//! the time inside `fill_contiguous` (this harness's sink, not the library); "geometry" would be a
//! separately callable vertex pass, which `render_s2_frame` does not have (it shades vertices per
//! triangle and band), so it prints `n/a` and "raster" is everything else in the frame.
#![no_std]

pub mod clock;
pub mod semihost;
pub mod sink;
pub mod stack;

use core::panic::PanicInfo;

use cortex_m_semihosting::{debug, hprintln};
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_graphics_core::prelude::RgbColor;
use fixel::scenes::{render_s2_frame, SphereShading, S2_BAND_HEIGHT, S2_HEIGHT, S2_WIDTH};

pub use clock::Clock;
pub use sink::{FlushError, FrameSink};

/// Screen width of S2 in pixels.
pub const WIDTH: u32 = S2_WIDTH;
/// Screen height of S2 in pixels.
pub const HEIGHT: u32 = S2_HEIGHT;
/// Pixels in one 240x16 band: the size of each of the two band buffers.
pub const BAND_PIXELS: usize = (S2_WIDTH as usize) * (S2_BAND_HEIGHT as usize);
/// The S2 frames measured on the Cortex-M targets (shared/SCENES.md).
pub const FRAMES: [u32; 4] = [0, 50, 100, 150];

/// A shading variant of S2, named as in the frame files and the report.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Variant {
    /// One constant colour.
    Flat,
    /// Per-vertex colour, interpolated.
    Gouraud,
}

impl Variant {
    /// Lower-case name used in file names and output lines.
    pub const fn name(self) -> &'static str {
        match self {
            Variant::Flat => "flat",
            Variant::Gouraud => "gouraud",
        }
    }

    fn shading(self) -> SphereShading {
        match self {
            Variant::Flat => SphereShading::Flat,
            Variant::Gouraud => SphereShading::Gouraud,
        }
    }
}

/// What differs between the images.
pub struct Board {
    /// Image name, prefix of the frame files (`m4`, `m0`).
    pub name: &'static str,
    /// QEMU machine, for the banner only.
    pub machine: &'static str,
    /// Variants rendered, each for all of [`FRAMES`].
    pub variants: &'static [Variant],
    /// SysTick input clock (the core clock QEMU models for the board), in Hz.
    pub systick_hz: u32,
}

/// Renders every frame of every variant, prints the report and exits QEMU.
///
/// `CHUNK` is the size in bytes of the stack buffer the sink collects pixels in before each
/// semihosting write (even, at least 2).
pub fn run<const CHUNK: usize>(board: &Board) -> ! {
    // The band buffers are locals of this never-returning function: they live at the top of the
    // stack, so the stack high-water mark below includes them.
    let mut color = [Rgb565::BLACK; BAND_PIXELS];
    let mut depth = [0u16; BAND_PIXELS];
    let painted = stack::paint();

    let cp = cortex_m::Peripherals::take().unwrap();
    let clock = Clock::start(cp.SYST, board.systick_hz);
    hprintln!(
        "fixel-fw {} on {}: S2 {}x{}, band {} px, RAM {} bytes, systick {} Hz",
        board.name,
        board.machine,
        WIDTH,
        HEIGHT,
        BAND_PIXELS,
        stack::ram_bytes(),
        board.systick_hz
    );
    let mut ok = clock.calibrate();

    for &variant in board.variants {
        for frame in FRAMES {
            ok &= render_one::<CHUNK>(board, &clock, variant, frame, &mut color, &mut depth);
        }
    }

    let used = stack::high_water();
    let buffers = core::mem::size_of_val(&color) + core::mem::size_of_val(&depth);
    hprintln!(
        "stack high-water {} bytes (band buffers {} bytes of it), painted {} bytes, static {} bytes",
        used.used,
        buffers,
        painted,
        used.static_bytes
    );
    if used.overflowed {
        hprintln!("FAIL: the stack reached the end of .bss (overflow)");
        ok = false;
    }
    hprintln!("{}", if ok { "done: ok" } else { "done: FAILED" });
    exit(ok)
}

/// Out of line, so that the stack frames of the library (inlined into it) and of [`run`] (which
/// holds the band buffers) stay apart in a disassembly.
#[inline(never)]
fn render_one<const CHUNK: usize>(
    board: &Board,
    clock: &Clock,
    variant: Variant,
    frame: u32,
    color: &mut [Rgb565],
    depth: &mut [u16],
) -> bool {
    let path = semihost::PathBuf::frame(board.name, variant.name(), frame);
    let file = match semihost::HostFile::create(&path) {
        Ok(f) => f,
        Err(semihost::HostIoError) => {
            hprintln!(
                "FAIL: cannot create host file {} (run from a directory with target/fw-out/, e.g. via qemu-run.sh)",
                path.as_str()
            );
            return false;
        }
    };
    let mut sink = FrameSink::<CHUNK>::new(clock, file);
    let mut stats = fixel::Stats::default();

    let t0 = clock.now();
    let result = render_s2_frame(
        frame,
        variant.shading(),
        color,
        depth,
        &mut sink,
        &mut stats,
    );
    let t1 = clock.now();

    let total = clock.insns(t1 - t0);
    let flush = clock.insns(sink.flush_ticks());
    let (hash, tiles, pixels, fault) = sink.finish();
    let report = FrameReport {
        frame,
        variant,
        hash,
        total,
        flush,
        // The library exposes no separately callable geometry pass: raster = total - flush.
        geometry: None,
        shaded: stats.fragments_passed,
        tiles,
    };
    report.print();

    let mut ok = true;
    if let Some(fault) = fault {
        hprintln!(
            "FAIL: frame {} {}: flush contract violated: {:?}",
            frame,
            variant.name(),
            fault
        );
        ok = false;
    } else if result.is_err() {
        hprintln!(
            "FAIL: frame {} {}: render_s2_frame returned an error",
            frame,
            variant.name()
        );
        ok = false;
    }
    if ok && pixels != WIDTH * HEIGHT {
        hprintln!(
            "FAIL: frame {} {}: tiles covered {} pixels, the screen has {}",
            frame,
            variant.name(),
            pixels,
            WIDTH * HEIGHT
        );
        ok = false;
    }
    ok
}

/// The measurements of one frame.
struct FrameReport {
    frame: u32,
    variant: Variant,
    hash: u64,
    total: u64,
    flush: u64,
    geometry: Option<u64>,
    shaded: u32,
    tiles: u32,
}

impl FrameReport {
    /// Kept out of line so that its line buffer is not on the stack while the frame renders.
    #[inline(never)]
    fn print(&self) {
        let raster = self.total - self.flush - self.geometry.unwrap_or(0);
        let mut line = semihost::Line::new();
        line.push_fmt(format_args!(
            "frame {} {} hash {:#018x} insns {} flush {} geometry ",
            self.frame,
            self.variant.name(),
            self.hash,
            self.total,
            self.flush
        ));
        match self.geometry {
            Some(g) => line.push_fmt(format_args!("{}", g)),
            None => line.push_fmt(format_args!("n/a")),
        }
        line.push_fmt(format_args!(
            " raster {} shaded {} tiles {} raster/px ",
            raster, self.shaded, self.tiles
        ));
        line.push_tenths(raster, self.shaded as u64);
        line.push_fmt(format_args!(" render/px "));
        line.push_tenths(self.total - self.flush, self.shaded as u64);
        hprintln!("{}", line.as_str());
    }
}

/// Ends the QEMU session with exit status 0 (`ok`) or 1.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        core::hint::spin_loop();
    }
}

/// HardFault body for the images' `#[exception] HardFault`: report and exit with failure.
pub fn hard_fault(ef: &cortex_m_rt::ExceptionFrame) -> ! {
    hprintln!(
        "FAIL: HardFault at pc {:#010x} lr {:#010x}",
        ef.pc(),
        ef.lr()
    );
    exit(false)
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    hprintln!("FAIL: panic: {}", info);
    exit(false)
}
