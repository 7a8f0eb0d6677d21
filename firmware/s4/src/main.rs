//! fixel S4 `effects-240` (`docs/scenes.md`) on a Cortex-M4F (QEMU `mps2-an386`, 64 KB RAM
//! budget): S3's floor, torus, mirror ball and glass pane with its shadow map, static sky
//! reflection, transparency, textures and Phong shading, through the scene layer
//! (`fixel::scene::render_with`), at 240x240 in 240x16 bands.
//!
//! Meshes, textures and the sky cube map are `static` data of `fixel::scenes` (flash). The
//! buffers are locals of [`run`] (stack), so that the stack high-water mark includes them:
//! two 240x16 bands (Rgb565 colour, 16-bit depth), the 128x128 16-bit shadow map and the sort
//! entries of the blended pane.
//!
//! Built plainly, the image renders all seven variants (frames 0, 50, 100, 150 each) with one
//! renderer compiled for the union of their features; `tests-repo/tests/firmware.rs` compares
//! every frame with the host's. Built with `FIXEL_S4_VARIANT=<name>` (see `build.rs`) it
//! renders that variant alone with a renderer compiled for exactly its features
//! (`Variant::features`): `firmware/run.sh` links one such image per variant to report the
//! flash, RAM and instructions each effect costs.
//!
//! Output: per variant a `plan` line, per frame a line in the S2 images' format
//! (`frame F <variant> hash 0x… insns N flush N geometry n/a raster N shaded N tiles N …`,
//! parsed by `run.sh` and the host test; `insns` counts `Plan::new` and the render, `raster`
//! is `insns` without the flush), then `stack high-water …`.
#![no_std]
#![no_main]

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::hprintln;
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_graphics_core::prelude::RgbColor;
use fixel::order::SortEntry;
use fixel::scene::{render_with, Features, Plan, Profile, SceneBuffers};
use fixel::scenes::s4::{self, Variant, BAND_HEIGHT, FRAMES, HEIGHT, SHADOW_MAP_SIZE, WIDTH};
use fixel_fw_common::semihost::{self, HostFile, PathBuf, Text};
use fixel_fw_common::{stack, Clock, FrameSink};

/// Pixels of one 240x16 band.
const BAND_PIXELS: usize = (WIDTH * BAND_HEIGHT) as usize;
/// Texels of the shadow map: none when the renderer has no shadows.
const SHADOW_TEXELS: usize = if Selected::FEATURES.contains(Features::SHADOWS) {
    (SHADOW_MAP_SIZE * SHADOW_MAP_SIZE) as usize
} else {
    0
};
/// Sort entries: the triangles of the largest blended object (the pane); none when the
/// renderer has no blending.
const SORT_ENTRIES: usize = if Selected::FEATURES.contains(Features::BLEND) {
    2
} else {
    0
};
/// Bytes per semihosting write (one 240-pixel row).
const CHUNK: usize = 480;
/// SysTick input clock of QEMU's mps2 boards.
const SYSTICK_HZ: u32 = 25_000_000;

/// The renderer of variant `Variant::ALL[I]`: exactly its features.
#[allow(dead_code)]
struct Only<const I: usize>;

impl<const I: usize> Profile for Only<I> {
    const FEATURES: Features = Variant::ALL[I].features();
    /// The vertex cache's 768 bytes fit beside the bands, not beside the bands and the 32 KB
    /// shadow map as well (64 KB in all).
    const VERTEX_CACHE: bool = !Variant::ALL[I].features().contains(Features::SHADOWS);
}

/// The renderer of all seven variants: the union of their features.
#[allow(dead_code)]
struct Union;

impl Profile for Union {
    /// No room for the vertex cache beside the shadow map (as in [`Only`]).
    const VERTEX_CACHE: bool = false;
    const FEATURES: Features = {
        let mut f = Features::NONE;
        let mut i = 0;
        while i < Variant::ALL.len() {
            f = f.union(Variant::ALL[i].features());
            i += 1;
        }
        f
    };
}

/// `Selected`, the image's renderer profile, and `VARIANTS`, what it renders: the selected
/// variant with its own profile, or all seven with [`Union`].
macro_rules! variants {
    ($($name:literal => $i:literal),* $(,)?) => {
        $(
            #[cfg(s4_variant = $name)]
            type Selected = Only<$i>;
            #[cfg(s4_variant = $name)]
            const VARIANTS: &[Variant] = &[Variant::ALL[$i]];
        )*
        #[cfg(not(any($(s4_variant = $name),*)))]
        type Selected = Union;
        #[cfg(not(any($(s4_variant = $name),*)))]
        const VARIANTS: &[Variant] = &Variant::ALL;
    };
}

variants! {
    "s4-all" => 0,
    "s4-no-shadow" => 1,
    "s4-no-reflection" => 2,
    "s4-no-transparency" => 3,
    "s4-no-texture" => 4,
    "s4-no-phong" => 5,
    "s4-none" => 6,
}

#[entry]
fn main() -> ! {
    run()
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fixel_fw_common::hard_fault(ef)
}

/// The caller's buffers, passed down as one pointer.
struct Buffers<'a> {
    color: &'a mut [Rgb565],
    depth: &'a mut [u16],
    shadow: &'a mut [u16],
    sort: &'a mut [SortEntry],
}

struct Context<'a> {
    clock: &'a Clock,
}

/// Renders every frame, prints the report and exits QEMU. The buffers are locals of this
/// never-returning function: the top of the stack, counted in its high-water mark.
fn run() -> ! {
    let mut color = [Rgb565::BLACK; BAND_PIXELS];
    let mut depth = [0u16; BAND_PIXELS];
    let mut shadow = [0u16; SHADOW_TEXELS];
    let mut sort = [SortEntry::EMPTY; SORT_ENTRIES];
    let buffer_bytes = core::mem::size_of_val(&color)
        + core::mem::size_of_val(&depth)
        + core::mem::size_of_val(&shadow)
        + core::mem::size_of_val(&sort);
    let painted = stack::paint();
    let mut bufs = Buffers {
        color: &mut color,
        depth: &mut depth,
        shadow: &mut shadow,
        sort: &mut sort,
    };
    let ok = all_frames(&mut bufs);
    finish(ok, painted, buffer_bytes)
}

#[inline(never)]
fn all_frames(bufs: &mut Buffers<'_>) -> bool {
    let Some(cp) = cortex_m::Peripherals::take() else {
        return false;
    };
    let clock = Clock::start(cp.SYST, SYSTICK_HZ);
    hprintln!(
        "fixel-fw m4 on mps2-an386: S4 {}x{}, band {} px, RAM {} bytes, systick {} Hz",
        WIDTH,
        HEIGHT,
        BAND_PIXELS,
        stack::ram_bytes(),
        SYSTICK_HZ
    );
    let ok = clock.calibrate();
    let cx = Context { clock: &clock };
    let mut all = ok;
    for &v in VARIANTS {
        all &= variant_frames::<Selected>(&cx, v, bufs);
    }
    all
}

/// The four frames of `variant` with renderer profile `P`.
#[inline(never)]
fn variant_frames<P: Profile>(cx: &Context<'_>, variant: Variant, bufs: &mut Buffers<'_>) -> bool {
    let Ok(s4) = s4::scene(variant) else {
        hprintln!("FAIL: {}: the scene's meshes are invalid", variant.name());
        return false;
    };
    let mut ok = true;
    for frame in FRAMES {
        let Some(file) = open_frame_file(variant, frame) else {
            ok = false;
            continue;
        };
        let outcome = one_frame::<P>(cx, &s4, frame, file, bufs);
        ok &= report(variant, frame, &outcome);
    }
    ok
}

/// What one frame produced.
#[derive(Default)]
struct Outcome {
    hash: u64,
    /// Instructions of `Plan::new` and the render, flush included.
    total: u32,
    /// Instructions of `Plan::new`.
    plan: u32,
    /// Instructions inside the sink.
    flush: u32,
    shaded: u32,
    pixels: u32,
    tiles: u32,
    shadow_texels: u32,
    /// Bytes of every buffer the plan asks for.
    memory: u32,
    fault: Option<fixel_fw_common::FlushError>,
    /// Why the frame failed, if it did.
    error: Option<&'static str>,
}

#[inline(never)]
fn one_frame<P: Profile>(
    cx: &Context<'_>,
    s4: &s4::S4,
    frame: u32,
    file: HostFile,
    bufs: &mut Buffers<'_>,
) -> Outcome {
    let clock = cx.clock;
    let scene = s4.scene(frame);
    let t0 = clock.now();
    let plan = Plan::new(&scene, 2);
    let t1 = clock.now();
    let Ok(plan) = plan else {
        return Outcome {
            error: Some("Plan::new refused the scene"),
            ..Outcome::default()
        };
    };
    let mut buffers = SceneBuffers::new(&mut *bufs.color)
        .with_depth16(&mut *bufs.depth)
        .with_shadow(&mut *bufs.shadow)
        .with_sort(&mut *bufs.sort);
    let mut sink = FrameSink::<CHUNK>::new(clock, file);
    let t2 = clock.now();
    let done = render_with::<P, Rgb565, _>(&plan, &mut buffers, &mut sink);
    let t3 = clock.now();
    let seen = sink.summary();
    let (shaded, shadow_texels, error) = match &done {
        Ok(s) => (s.frame.fragments_passed, s.shadow_texels_written, None),
        Err(_) => (0, 0, Some("the render returned an error")),
    };
    Outcome {
        hash: seen.hash,
        total: clock.insns((t1 - t0) + (t3 - t2)) as u32,
        plan: clock.insns(t1 - t0) as u32,
        flush: clock.insns(sink.flush_ticks()) as u32,
        shaded,
        pixels: seen.pixels,
        tiles: seen.tiles,
        shadow_texels,
        memory: plan.memory().total() as u32,
        fault: seen.fault,
        error,
    }
}

/// Creates the frame's host file (`target/fw-out/m4-<variant>-<frame>.raw`).
#[inline(never)]
fn open_frame_file(variant: Variant, frame: u32) -> Option<HostFile> {
    let path = PathBuf::frame("m4", variant.name(), frame);
    match HostFile::create(&path) {
        Ok(f) => Some(f),
        Err(semihost::HostIoError) => {
            hprintln!(
                "FAIL: cannot create host file {} (run from a directory with target/fw-out/)",
                path.as_str()
            );
            None
        }
    }
}

/// Prints the frame's report line and checks it; `true` when the frame is good.
#[inline(never)]
fn report(variant: Variant, frame: u32, m: &Outcome) -> bool {
    let raster = m.total.saturating_sub(m.flush);
    let mut line = Text::<320>::new();
    line.push_fmt(format_args!(
        "frame {} {} hash {:#018x} insns {} flush {} geometry n/a raster {} shaded {} tiles {} plan {} shadow-texels {} buffers {} render/px ",
        frame,
        variant.name(),
        m.hash,
        m.total,
        m.flush,
        raster,
        m.shaded,
        m.tiles,
        m.plan,
        m.shadow_texels,
        m.memory
    ));
    line.push_tenths(raster as u64, m.shaded as u64);
    hprintln!("{}", line.as_str());
    let name = variant.name();
    if let Some(e) = m.error {
        hprintln!("FAIL: frame {} {}: {}", frame, name, e);
        return false;
    }
    if let Some(fault) = m.fault {
        hprintln!(
            "FAIL: frame {} {}: flush contract violated: {:?}",
            frame,
            name,
            fault
        );
        return false;
    }
    if m.pixels != WIDTH * HEIGHT {
        hprintln!(
            "FAIL: frame {} {}: tiles covered {} pixels, the screen has {}",
            frame,
            name,
            m.pixels,
            WIDTH * HEIGHT
        );
        return false;
    }
    true
}

/// Reports the stack high-water mark and exits.
#[inline(never)]
fn finish(mut ok: bool, painted: usize, buffers: usize) -> ! {
    let used = stack::high_water();
    hprintln!(
        "stack high-water {} bytes (scene buffers {} bytes of it), painted {} bytes, static {} bytes",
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
    fixel_fw_common::exit(ok)
}
