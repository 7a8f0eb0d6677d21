//! Shared firmware harness for fixel under QEMU.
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
//! Output, one line per frame (parsed by `run.sh` and `tests-repo/tests/firmware.rs`):
//! `frame 0 gouraud hash 0x… insns N flush N geometry N|n/a raster N shaded N tiles N raster/px X render/px X`
//! followed by `stack high-water N bytes …`. The process exits through semihosting with status 0
//! when every frame rendered and met the contract, 1 otherwise (also on panic or HardFault).
//!
//! Instruction counts: QEMU runs with `-icount shift=0`, so virtual time advances exactly 1 ns
//! per guest instruction. SysTick runs on the core clock QEMU gives the board (25 MHz on
//! mps2-an386, 16 MHz on the micro:bit), so one tick is 40 resp. 62.5 instructions; [`clock`]
//! converts and checks the ratio at start-up against a loop of known length. Stages: "flush" is
//! the time inside `fill_contiguous` (this harness's sink, not the library); "geometry" is the
//! per-frame vertex pass: for [`Geometry::Cached`] matrix, `ShadedMesh::shade` and triangle
//! bins, for [`Geometry::PerBand`] matrix and the one-byte triangle bins (`CompactBinnedMesh`,
//! shading through a 64-vertex cache); "raster" is the rest of the frame (band clears,
//! triangle setup, rasterization, and for [`Geometry::PerBand`] the vertices shaded again).
//!
//! Stack: while a frame renders, the harness keeps only [`FrameSink`] and the statistics live
//! above the library's frames (see `one_frame`); paths, report lines and formatting run before
//! and after, in their own frames.
#![no_std]

pub mod clock;
pub mod rgb_file;
pub mod semihost;
pub mod sink;
pub mod stack;

use core::panic::PanicInfo;

use cortex_m_semihosting::{debug, hprint, hprintln};
use embedded_graphics_core::geometry::Size;
use embedded_graphics_core::pixelcolor::Rgb565;
use embedded_graphics_core::prelude::RgbColor;
use fixel::math::{Mat4, Vec3};
use fixel::mesh::{Indices, Mesh};
use fixel::pipeline::{BinnedMesh, TriangleBin, VertexSource};
use fixel::pipeline::{CachedOnTheFly, CompactBinnedMesh, VertexCache};
use fixel::pipeline::{
    CullMode, Depth16, PostVertex, RenderState, Renderer, SetupCache, ShadedMesh, SubPixelBits,
    Viewport,
};
use fixel::prelude::*;
use fixel::scenes::{
    s1_mvp, sphere_mesh, S1_FLAT_COLOR, S2_ADAPTIVE_TOLERANCE, S2_BAND_HEIGHT, S2_HEIGHT, S2_WIDTH,
    SPHERE_TRIANGLES, SPHERE_VERTICES,
};
use fixel::shade::perspective::{Exact, PerspectiveFs, Subdivided};
use fixel::shade::{ConstantColor, GouraudVs, TransformVs};
use fixel::shade::{GouraudPerspectiveVs, GouraudRgb565Fs};

pub use clock::Clock;
pub use rgb_file::RgbFile;
pub use sink::{FlushError, FrameSink, FrameSummary};

/// Screen width of S2 in pixels.
pub const WIDTH: u32 = S2_WIDTH;
/// Screen height of S2 in pixels.
pub const HEIGHT: u32 = S2_HEIGHT;
/// Pixels in one 240x16 band (the S2 band): the size of each of the two band buffers of an
/// image that renders S2's bands as they are (the Cortex-M4). An image may use other band
/// heights ([`run`]'s `PIXELS`): the frames are the same bits for every tile shape.
pub const BAND_PIXELS: usize = (S2_WIDTH as usize) * (S2_BAND_HEIGHT as usize);
/// Slots of the vertex cache of [`Geometry::PerBand`] (20 bytes each with no varyings).
pub const PER_BAND_CACHE: usize = 64;
/// Set-up triangles carried from band to band ([`SetupCache`]) by [`Geometry::Cached`]: up
/// to 2,496 bytes of stack (104 bytes per entry with four varyings).
pub const SETUP_CACHE: usize = 24;
/// Set-up triangles carried from band to band by [`Geometry::PerBand`]: 480 bytes of stack
/// flat, 768 with three varyings (on the Cortex-M0, 16 entries take 15,716 of its 16,384 bytes
/// for 0.31M instructions fewer per flat frame than 8, `firmware/run.sh`).
pub const PER_BAND_SETUP_CACHE: usize = 8;
/// The S2 frames measured on the Cortex-M targets (`docs/scenes.md`).
pub const FRAMES: [u32; 4] = [0, 50, 100, 150];

/// A shading variant of S2, named as in the frame files and the report.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Variant {
    /// One constant colour.
    Flat,
    /// Per-vertex colour, interpolated linearly in screen space.
    Gouraud,
    /// The same colours perspective-corrected at every pixel (the exact setting).
    GouraudExact,
    /// Perspective-corrected every 16 pixels of a span.
    GouraudEvery16,
    /// Corrected exactly where a triangle's screen-linear error may exceed half a colour step
    /// (`PerspectiveFs::adaptive`), linear elsewhere.
    GouraudAdaptive,
}

impl Variant {
    /// Lower-case name used in file names and output lines.
    pub const fn name(self) -> &'static str {
        match self {
            Variant::Flat => "flat",
            Variant::Gouraud => "gouraud",
            Variant::GouraudExact => "gouraud-exact",
            Variant::GouraudEvery16 => "gouraud-every16",
            Variant::GouraudAdaptive => "gouraud-adaptive",
        }
    }
}

/// How an image gets its post-transform vertices.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Geometry {
    /// No RAM per vertex (the Cortex-M0 image): vertices are shaded on the fly through a
    /// cache of [`PER_BAND_CACHE`] vertices (`CachedOnTheFly`), and a per-frame pass bins the
    /// triangles in one byte each (`CompactBinnedMesh`, back faces culled there), timed as
    /// "geometry". Each band then visits only its triangles and shades again the vertices
    /// that are not in the cache.
    PerBand,
    /// A per-frame pass shades the 994 vertices into a cache on the stack (16 or 28 bytes
    /// each) and bins the triangles by rows; the bands then read both. Timed as "geometry".
    Cached,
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
/// semihosting write (even, at least 2). `PIXELS` is the size of each band buffer, a whole
/// number of 240-pixel rows (the bands are `240 x PIXELS / 240`). `CACHED` selects [`Geometry::Cached`] (else
/// [`Geometry::PerBand`]); it is a const parameter so that an image contains only the path it
/// runs, and its stack analysis sees only that path.
pub fn run<const CHUNK: usize, const CACHED: bool, const PIXELS: usize>(board: &Board) -> ! {
    const { assert!(PIXELS >= WIDTH as usize && PIXELS.is_multiple_of(WIDTH as usize)) };
    // The band buffers are locals of this never-returning function: they live at the top of the
    // stack, so the stack high-water mark below includes them. Everything else runs in
    // out-of-line callees, so that this frame holds little besides the buffers.
    let mut color = [Rgb565::BLACK; PIXELS];
    let mut depth = [0u16; PIXELS];
    let painted = stack::paint();
    let ok = all_frames::<CHUNK, CACHED>(board, &mut color, &mut depth);
    finish(
        ok,
        painted,
        core::mem::size_of_val(&color) + core::mem::size_of_val(&depth),
    )
}

#[inline(never)]
fn all_frames<const CHUNK: usize, const CACHED: bool>(
    board: &Board,
    color: &mut [Rgb565],
    depth: &mut [u16],
) -> bool {
    let Some(cp) = cortex_m::Peripherals::take() else {
        return false;
    };
    let clock = Clock::start(cp.SYST, board.systick_hz);
    let geometry = if CACHED {
        Geometry::Cached
    } else {
        Geometry::PerBand
    };
    banner(board, geometry, color.len());
    let mut ok = clock.calibrate();
    let cx = Context {
        board,
        clock: &clock,
    };
    let mut bufs = Bands { color, depth };
    let bufs = &mut bufs;
    for &variant in board.variants {
        let flat = ConstantColor(Rgb565::from(S1_FLAT_COLOR));
        ok &= match (geometry, variant) {
            (Geometry::PerBand, Variant::Flat) => {
                per_band::<CHUNK, 0, TransformVs, _>(&cx, variant, &flat, bufs)
            }
            (Geometry::PerBand, Variant::Gouraud) => {
                per_band::<CHUNK, 3, GouraudVs, _>(&cx, variant, &GouraudRgb565Fs, bufs)
            }
            (Geometry::Cached, Variant::Flat) => {
                cached::<CHUNK, 0, TransformVs, _>(&cx, variant, &flat, bufs)
            }
            (Geometry::Cached, Variant::Gouraud) => {
                cached::<CHUNK, 3, GouraudVs, _>(&cx, variant, &GouraudRgb565Fs, bufs)
            }
            (Geometry::PerBand, Variant::GouraudExact) => {
                let fs = PerspectiveFs::<_, Exact, 5>::new(GouraudRgb565Fs);
                per_band::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
            (Geometry::PerBand, Variant::GouraudEvery16) => {
                let fs = PerspectiveFs::<_, Subdivided<4>, 5>::new(GouraudRgb565Fs);
                per_band::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
            (Geometry::Cached, Variant::GouraudExact) => {
                let fs = PerspectiveFs::<_, Exact, 5>::new(GouraudRgb565Fs);
                cached::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
            (Geometry::Cached, Variant::GouraudEvery16) => {
                let fs = PerspectiveFs::<_, Subdivided<4>, 5>::new(GouraudRgb565Fs);
                cached::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
            (Geometry::PerBand, Variant::GouraudAdaptive) => {
                let fs =
                    PerspectiveFs::<_, Exact, 5>::adaptive(GouraudRgb565Fs, S2_ADAPTIVE_TOLERANCE);
                per_band::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
            (Geometry::Cached, Variant::GouraudAdaptive) => {
                let fs =
                    PerspectiveFs::<_, Exact, 5>::adaptive(GouraudRgb565Fs, S2_ADAPTIVE_TOLERANCE);
                cached::<CHUNK, 4, GouraudPerspectiveVs, _>(&cx, variant, &fs, bufs)
            }
        };
    }
    if CACHED {
        for &variant in board.variants {
            pixel_loop(&cx, variant, bufs);
        }
    }
    ok
}

/// Two quads of two triangles, one colour per corner: the full screen, and its left half.
static QUAD_POSITIONS: [Vec3; 6] = [
    Vec3::from_bits(-1 << 16, -1 << 16, 0),
    Vec3::from_bits(1 << 16, -1 << 16, 0),
    Vec3::from_bits(1 << 16, 1 << 16, 0),
    Vec3::from_bits(-1 << 16, 1 << 16, 0),
    Vec3::from_bits(0, -1 << 16, 0),
    Vec3::from_bits(0, 1 << 16, 0),
];
static FULL_QUAD: [[u16; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
static HALF_QUAD: [[u16; 3]; 2] = [[0, 4, 5], [0, 5, 3]];
static QUAD_COLORS: [embedded_graphics_core::pixelcolor::Rgb888; 6] = [
    embedded_graphics_core::pixelcolor::Rgb888::new(255, 0, 0),
    embedded_graphics_core::pixelcolor::Rgb888::new(0, 255, 0),
    embedded_graphics_core::pixelcolor::Rgb888::new(0, 0, 255),
    embedded_graphics_core::pixelcolor::Rgb888::new(255, 255, 255),
    embedded_graphics_core::pixelcolor::Rgb888::new(128, 128, 0),
    embedded_graphics_core::pixelcolor::Rgb888::new(128, 128, 255),
];

/// The pixel loops' cost, measured: the full-screen quad and its left half, rendered like S2
/// (240x16 bands) into a sink that only counts. Both have the same bands, triangles and rows,
/// so the difference of their instruction counts over the difference of their pixel counts is
/// the cost of the per-pixel loops alone (span setup, row, triangle and band costs cancel).
/// Prints `pixel-loop <variant> full N half N pixels N per-px X`.
#[inline(never)]
fn pixel_loop(cx: &Context<'_>, variant: Variant, bufs: &mut Bands<'_>) {
    let full = quad_frame(cx, variant, bufs, &FULL_QUAD);
    let half = quad_frame(cx, variant, bufs, &HALF_QUAD);
    let (Some((fi, fp)), Some((hi, hp))) = (full, half) else {
        hprintln!("pixel-loop {}: render failed", variant.name());
        return;
    };
    hprint!(
        "pixel-loop {} full {} half {} pixels {} per-px ",
        variant.name(),
        fi,
        hi,
        fp - hp
    );
    print_tenths(fi.saturating_sub(hi), fp - hp);
    hprintln!();
}

/// Renders one quad frame; `(instructions, pixels written)`.
fn quad_frame(
    cx: &Context<'_>,
    variant: Variant,
    bufs: &mut Bands<'_>,
    quad: &'static [[u16; 3]],
) -> Option<(u32, u32)> {
    let mesh = Mesh::new(&QUAD_POSITIONS, Indices::U16(quad))
        .and_then(|m| m.with_colors(&QUAD_COLORS))
        .ok()?;
    let band = Size::new(S2_WIDTH, bufs.rows());
    let (color, depth) = (&mut *bufs.color, &mut *bufs.depth);
    let mut r = Renderer::<Rgb565, Depth16>::new(s2_viewport()?, band, color, depth).ok()?;
    let state = RenderState::DEFAULT.with_cull(CullMode::None);
    let mut sink = sink::CountingSink::default();
    let t0 = cx.clock.now();
    let done = match variant {
        Variant::Flat => {
            let vs = TransformVs {
                mvp: Mat4::IDENTITY,
            };
            let fs = ConstantColor(Rgb565::from(S1_FLAT_COLOR));
            r.render(&mut sink, |tile| tile.draw(&mesh, &vs, &fs, &state))
        }
        Variant::Gouraud => {
            let vs = GouraudVs {
                mvp: Mat4::IDENTITY,
            };
            r.render(&mut sink, |tile| {
                tile.draw(&mesh, &vs, &GouraudRgb565Fs, &state)
            })
        }
        Variant::GouraudExact => {
            let vs = GouraudPerspectiveVs {
                mvp: Mat4::IDENTITY,
            };
            let fs = PerspectiveFs::<_, Exact, 5>::new(GouraudRgb565Fs);
            r.render(&mut sink, |tile| tile.draw(&mesh, &vs, &fs, &state))
        }
        Variant::GouraudEvery16 => {
            let vs = GouraudPerspectiveVs {
                mvp: Mat4::IDENTITY,
            };
            let fs = PerspectiveFs::<_, Subdivided<4>, 5>::new(GouraudRgb565Fs);
            r.render(&mut sink, |tile| tile.draw(&mesh, &vs, &fs, &state))
        }
        Variant::GouraudAdaptive => {
            let vs = GouraudPerspectiveVs {
                mvp: Mat4::IDENTITY,
            };
            let fs = PerspectiveFs::<_, Exact, 5>::adaptive(GouraudRgb565Fs, S2_ADAPTIVE_TOLERANCE);
            r.render(&mut sink, |tile| tile.draw(&mesh, &vs, &fs, &state))
        }
    };
    let insns = cx.clock.insns(cx.clock.now() - t0) as u32;
    done.ok()?;
    Some((insns, r.stats().fragments_passed))
}

#[inline(never)]
fn banner(board: &Board, geometry: Geometry, band_pixels: usize) {
    hprintln!(
        "fixel-fw {} on {}: S2 {}x{}, band {} px, RAM {} bytes, systick {} Hz, geometry {:?}",
        board.name,
        board.machine,
        WIDTH,
        HEIGHT,
        band_pixels,
        stack::ram_bytes(),
        board.systick_hz,
        geometry
    );
}

/// Reports the stack high-water mark and exits.
#[inline(never)]
fn finish(mut ok: bool, painted: usize, buffers: usize) -> ! {
    let used = stack::high_water();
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

/// A vertex shader whose matrix [`set_mvp`] can write in place.
trait WithMvp {
    /// The shader with the identity matrix.
    fn new() -> Self;
    /// Its matrix.
    fn mvp_mut(&mut self) -> &mut Mat4;
}

impl WithMvp for TransformVs {
    fn new() -> Self {
        TransformVs {
            mvp: Mat4::IDENTITY,
        }
    }
    fn mvp_mut(&mut self) -> &mut Mat4 {
        &mut self.mvp
    }
}

impl WithMvp for GouraudPerspectiveVs {
    fn new() -> Self {
        GouraudPerspectiveVs {
            mvp: Mat4::IDENTITY,
        }
    }
    fn mvp_mut(&mut self) -> &mut Mat4 {
        &mut self.mvp
    }
}

impl WithMvp for GouraudVs {
    fn new() -> Self {
        GouraudVs {
            mvp: Mat4::IDENTITY,
        }
    }
    fn mvp_mut(&mut self) -> &mut Mat4 {
        &mut self.mvp
    }
}

/// Writes the S2 matrix of `frame` into `out`. Out of line, so that the `Result` that
/// `s1_mvp` returns (68 bytes) takes stack only during this call, not in the caller's frame
/// for the whole frame.
#[inline(never)]
fn set_mvp(frame: u32, out: &mut Mat4) -> bool {
    match s1_mvp(frame, S2_WIDTH, S2_HEIGHT) {
        Ok(m) => {
            *out = m;
            true
        }
        Err(_) => false,
    }
}

/// The two band buffers, passed down as one pointer (fewer arguments, less stack on the
/// Cortex-M0).
struct Bands<'a> {
    color: &'a mut [Rgb565],
    depth: &'a mut [u16],
}

impl Bands<'_> {
    /// Rows of one band.
    fn rows(&self) -> u32 {
        (self.color.len() / WIDTH as usize) as u32
    }
}

/// What every frame needs from [`run`].
struct Context<'a> {
    board: &'a Board,
    clock: &'a Clock,
}

/// What one frame produced: the measurements and what the sink saw. Compact (32 bytes: it is
/// returned through the frames that are live during rendering); instruction counts of one
/// frame fit a `u32` on both boards.
#[derive(Default)]
struct Outcome {
    /// FNV-1a 64 of the flushed bytes, in order.
    hash: u64,
    /// Instructions of the whole frame, flush included.
    total: u32,
    /// Instructions inside the sink.
    flush: u32,
    /// Instructions of the geometry stage; `u32::MAX` when there is none ([`Geometry::PerBand`]).
    geometry: u32,
    /// Fragments written.
    shaded: u32,
    /// Pixels flushed.
    pixels: u32,
    /// Tiles flushed.
    tiles: u8,
    /// The first contract violation, if any (already printed).
    fault: Option<FlushError>,
    /// The frame ran (host file created, renderer built) and the renderer returned `Ok`.
    rendered: bool,
}

/// The S2 viewport (`Viewport::new` checks its arguments; these always pass).
fn s2_viewport() -> Option<Viewport> {
    Viewport::new(S2_WIDTH, S2_HEIGHT, SubPixelBits::DEFAULT).ok()
}

/// [`Geometry::PerBand`]: per frame, the one-byte bins through a vertex cache; every band
/// shades again the vertices of its triangles that are not in the cache.
///
/// The stack is the budget here (16 KB in all on the Cortex-M0, the band buffers, the bins
/// and the vertex cache most of it), so
/// a frame runs in two levels: this loop holds the vertex shader, and calls [`set_mvp`] (whose
/// soft-float temporaries are then not stacked on the renderer's) and [`report`] (whose
/// formatting is not either); [`per_band_frame`] holds the mesh, the sink and the renderer;
/// the library's draw call runs below that. Inlined into [`all_frames`]: one frame fewer
/// (measured: 32 bytes less stack high-water on the Cortex-M0).
#[inline(always)]
fn per_band<const CHUNK: usize, const N: usize, VS, FS>(
    cx: &Context<'_>,
    variant: Variant,
    fs: &FS,
    bufs: &mut Bands<'_>,
) -> bool
where
    VS: VertexShader<N> + WithMvp,
    FS: FragmentShader<N, Rgb565>,
{
    let mut ok = true;
    // By index: iterating the array by value would copy it into this (stack-critical) frame.
    #[allow(clippy::needless_range_loop)]
    for i in 0..FRAMES.len() {
        let frame = FRAMES[i];
        let mut vs = VS::new();
        let t0 = cx.clock.now();
        let mvp_ok = set_mvp(frame, vs.mvp_mut());
        let matrix = cx.clock.now() - t0;
        let Some(file) = open_frame_file(cx, variant, frame) else {
            ok = false;
            continue;
        };
        let outcome = per_band_frame::<CHUNK, N, _, _>(cx, file, matrix as u32, &vs, fs, bufs);
        ok &= mvp_ok && report(variant, frame, &outcome);
    }
    ok
}

/// One frame of [`per_band`]: the bins (timed as geometry, with the matrix), then the bands.
/// The mesh is validated here, outside the timed part (a program does that once; here it
/// keeps the mesh off the outer frame); the vertex cache, the bins and a [`SetupCache`] of
/// [`PER_BAND_SETUP_CACHE`] entries are on this frame.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn per_band_frame<const CHUNK: usize, const N: usize, VS, FS>(
    cx: &Context<'_>,
    file: semihost::HostFile,
    before: u32,
    vs: &VS,
    fs: &FS,
    bufs: &mut Bands<'_>,
) -> Outcome
where
    VS: VertexShader<N>,
    FS: FragmentShader<N, Rgb565>,
{
    let (Ok(mesh), Some(vp)) = (sphere_mesh(), s2_viewport()) else {
        return Outcome::default();
    };
    let mut cache = VertexCache::<N, PER_BAND_CACHE>::new();
    let mut bins = [0u8; SPHERE_TRIANGLES];
    let clock = cx.clock;
    let t0 = clock.now();
    let src = CachedOnTheFly::new(&mesh, vs, &mut cache);
    let Ok(binned) = CompactBinnedMesh::bin(&vp, &src, CullMode::Back, &mut bins) else {
        return Outcome::default();
    };
    let geometry = clock.now() - t0 + before as u64;
    let g = clock.insns(geometry) as u32;
    let mut setups = SetupCache::<Depth16, N, PER_BAND_SETUP_CACHE>::new();
    let cache = Some(&mut setups);
    bands::<CHUNK, N, PER_BAND_SETUP_CACHE, _, _>(
        cx,
        file,
        geometry as u32,
        &binned,
        fs,
        bufs,
        g,
        cache,
    )
}

/// [`Geometry::Cached`]: per frame, `ShadedMesh::shade` into a cache and `BinnedMesh::bin`
/// into triangle bins, both on this function's stack frame (one per variant, so the flat and
/// Gouraud caches are never live together), timed as the geometry stage; then the bands,
/// with a [`SetupCache`] of [`SETUP_CACHE`] entries (on this frame too).
#[inline(never)]
fn cached<const CHUNK: usize, const N: usize, VS, FS>(
    cx: &Context<'_>,
    variant: Variant,
    fs: &FS,
    bufs: &mut Bands<'_>,
) -> bool
where
    VS: VertexShader<N> + WithMvp,
    FS: FragmentShader<N, Rgb565>,
{
    let (Ok(mesh), Some(vp)) = (sphere_mesh(), s2_viewport()) else {
        return false;
    };
    let mut cache = [PostVertex::<N>::EMPTY; SPHERE_VERTICES];
    let mut bins = [TriangleBin::EMPTY; SPHERE_TRIANGLES];
    let mut setups = SetupCache::<Depth16, N, SETUP_CACHE>::new();
    let mut ok = true;
    for frame in FRAMES {
        let clock = cx.clock;
        let mut vs = VS::new();
        let t0 = clock.now();
        let shaded = match set_mvp(frame, vs.mvp_mut()) {
            true => ShadedMesh::shade(&vp, &mesh, &vs, &mut cache).ok(),
            false => None,
        };
        let binned = shaded
            .as_ref()
            .and_then(|shaded| BinnedMesh::bin(&vp, shaded, &mut bins).ok());
        let geometry = clock.now() - t0;
        let outcome = match (binned, open_frame_file(cx, variant, frame)) {
            (Some(binned), Some(file)) => {
                let g = clock.insns(geometry) as u32;
                setups.clear();
                let cache = Some(&mut setups);
                bands::<CHUNK, N, SETUP_CACHE, _, _>(
                    cx,
                    file,
                    geometry as u32,
                    &binned,
                    fs,
                    bufs,
                    g,
                    cache,
                )
            }
            _ => Outcome::default(),
        };
        ok &= report(variant, frame, &outcome);
    }
    ok
}

/// Renders the 15 bands of one frame from `src` into a new sink on the frame's host file and
/// times them: the library's `Renderer` over the two band buffers, one `draw_source` per band.
/// `before` (ticks of the matrix and geometry work) is added to the total. With `cache`, the
/// bands carry set-up triangles to the next (`draw_source_cached`, the same bits).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bands<const CHUNK: usize, const N: usize, const K: usize, Src, FS>(
    cx: &Context<'_>,
    file: semihost::HostFile,
    before: u32,
    src: &Src,
    fs: &FS,
    bufs: &mut Bands<'_>,
    geometry: u32,
    mut cache: Option<&mut SetupCache<Depth16, N, K>>,
) -> Outcome
where
    Src: VertexSource<N>,
    FS: FragmentShader<N, Rgb565>,
{
    let clock = cx.clock;
    let mut sink = FrameSink::<CHUNK>::new(clock, file);
    let band = Size::new(S2_WIDTH, bufs.rows());
    let (color, depth) = (&mut *bufs.color, &mut *bufs.depth);
    let Some(mut r) =
        s2_viewport().and_then(|vp| Renderer::<Rgb565, Depth16>::new(vp, band, color, depth).ok())
    else {
        return Outcome::default();
    };
    let state = RenderState::default();
    let t0 = clock.now();
    let done = r.render(&mut sink, |tile| match cache.as_deref_mut() {
        Some(c) => tile.draw_source_cached(src, fs, &state, c),
        None => tile.draw_source(src, fs, &state),
    });
    let ticks = clock.now() - t0 + before as u64;
    let seen = sink.summary();
    Outcome {
        hash: seen.hash,
        total: clock.insns(ticks) as u32,
        flush: clock.insns(sink.flush_ticks()) as u32,
        geometry,
        shaded: r.stats().fragments_passed,
        pixels: seen.pixels,
        tiles: seen.tiles as u8,
        fault: seen.fault,
        rendered: done.is_ok(),
    }
}

/// Creates the frame's host file (`None` and a FAIL line when the host refuses it). Called
/// from the outer loops: the path formatting goes through `core::fmt`, whose depth the renderer
/// should not add to.
#[inline(never)]
fn open_frame_file(cx: &Context<'_>, variant: Variant, frame: u32) -> Option<semihost::HostFile> {
    let path = semihost::PathBuf::frame(cx.board.name, variant.name(), frame);
    match semihost::HostFile::create(&path) {
        Ok(f) => Some(f),
        Err(semihost::HostIoError) => {
            hprintln!(
                "FAIL: cannot create host file {} (run from a directory with target/fw-out/, e.g. via qemu-run.sh)",
                path.as_str()
            );
            None
        }
    }
}

/// Prints `num / den` with one decimal (`n/a` when `den` is 0).
fn print_tenths(num: u32, den: u32) {
    match (num as u64 * 10 + den as u64 / 2).checked_div(den as u64) {
        Some(t) => hprint!("{}.{}", (t / 10) as u32, (t % 10) as u32),
        None => hprint!("n/a"),
    }
}

/// Prints the frame's report line and checks the flush contract; `true` when the frame is good.
#[inline(never)]
fn report(variant: Variant, frame: u32, m: &Outcome) -> bool {
    let (total, flush, shaded) = (m.total as u64, m.flush as u64, m.shaded);
    let geometry = (m.geometry != u32::MAX).then_some(m.geometry as u64);
    let raster = total - flush.min(total) - geometry.unwrap_or(0).min(total - flush.min(total));
    let mut line = semihost::Line::new();
    line.push_fmt(format_args!(
        "frame {} {} hash {:#018x} insns {} flush {} geometry ",
        frame,
        variant.name(),
        m.hash,
        total,
        flush
    ));
    match geometry {
        Some(g) => line.push_fmt(format_args!("{}", g)),
        None => line.push_fmt(format_args!("n/a")),
    }
    line.push_fmt(format_args!(
        " raster {} shaded {} tiles {} raster/px ",
        raster, shaded, m.tiles
    ));
    line.push_tenths(raster, shaded as u64);
    line.push_fmt(format_args!(" render/px "));
    line.push_tenths(total - flush, shaded as u64);
    hprintln!("{}", line.as_str());

    let name = variant.name();
    if let Some(fault) = m.fault {
        hprintln!(
            "FAIL: frame {} {}: flush contract violated: {:?}",
            frame,
            name,
            fault
        );
        return false;
    }
    if !m.rendered {
        hprintln!(
            "FAIL: frame {} {}: the render returned an error",
            frame,
            name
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
