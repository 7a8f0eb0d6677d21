//! The firmware images render exactly what the host renders.
//!
//! For each image (`firmware/m4`: S2 on a Cortex-M4F on QEMU `mps2-an386`; `firmware/m0`: S2 on
//! a Cortex-M0 on QEMU `microbit`; `firmware/s4`: the seven S4 variants through the scene layer
//! on the Cortex-M4F, in 64 KB of RAM) this test builds the image in release (`qemu::build`: one
//! `cargo build --release -p … --target …` in `firmware/` for all the images of a target), runs
//! it under `qemu-system-arm` with semihosting and a timeout, and compares every frame file it
//! wrote (`target/fw-out/<image>-<variant>-<frame>.raw`, the little-endian Rgb565 bytes of every
//! flushed tile in flush order) byte for byte with the host's rendering of the same frame:
//! [`render_s2_frame`] into a target that records the same bytes, or
//! `fixel::host::render_scene_rgb565` for S4. It also checks the FNV-1a 64 hash and the
//! shaded-pixel count the firmware printed.
//!
//! `firmware/export` (a scene module written by `fixel export`, on the Cortex-M4F) is checked
//! against the simulator instead, through two committed files and three tests:
//!
//! 1. `cli/tests/export/mod.rs`: `fixel export cli/tests/cli_data/export.toml` writes the
//!    committed module `firmware/export/src/exported.rs` byte for byte;
//! 2. the same file: `fixel render cli/tests/cli_data/export.toml` writes the committed
//!    `firmware/export/expected.png` byte for byte;
//! 3. here ([`exported_scene_on_the_m4_is_the_simulators_png`]): the image, built with the
//!    committed module, writes under QEMU a frame of 8-bit RGB rows equal byte for byte to that
//!    PNG's pixels.
//!
//! So the exported module of the scene renders on the target exactly what the simulator renders
//! for it, and the image shares the Cortex-M4F build of the other images.
//!
//! Missing tools are a failure, never a skip: the message says how to install them.
//! `FIXEL_QEMU_TIMEOUT` (seconds, default 600) bounds each QEMU run. The build and QEMU helpers
//! are in `qemu.rs`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::qemu;

use embedded_graphics_core::draw_target::DrawTarget;
use embedded_graphics_core::geometry::{OriginDimensions, Size};
use embedded_graphics_core::pixelcolor::{IntoStorage, Rgb565};
use embedded_graphics_core::primitives::Rectangle;
use embedded_graphics_core::Pixel;
use fixel::scenes::s4::{self, Variant};
use fixel::scenes::{render_s2_frame, SphereShading, S2_BAND_HEIGHT, S2_HEIGHT, S2_WIDTH};

const FRAMES: [u32; 4] = [0, 50, 100, 150];

struct Image {
    name: &'static str,
    package: &'static str,
    target: &'static str,
    machine: &'static str,
    variants: &'static [(&'static str, HostFrame)],
}

/// What the host renders for a variant's frames.
#[derive(Clone, Copy)]
enum HostFrame {
    /// S2 with this shading (`render_s2_frame`).
    S2(SphereShading),
    /// S4's variant through the scene layer (`host::render_scene_rgb565`).
    S4(Variant),
}

const M4: Image = Image {
    name: "m4",
    package: "fixel-fw-m4",
    target: "thumbv7em-none-eabihf",
    machine: "mps2-an386",
    variants: &[
        ("flat", HostFrame::S2(SphereShading::Flat)),
        ("gouraud", HostFrame::S2(SphereShading::Gouraud)),
        (
            "gouraud-every16",
            HostFrame::S2(SphereShading::GouraudEvery16),
        ),
        ("gouraud-exact", HostFrame::S2(SphereShading::GouraudExact)),
        (
            "gouraud-adaptive",
            HostFrame::S2(SphereShading::GouraudAdaptive),
        ),
    ],
};

/// S4 on the Cortex-M4F: all seven variants through the scene layer, in one image whose
/// renderer is compiled for the union of their features (`firmware/s4`).
const S4: Image = Image {
    name: "m4",
    package: "fixel-fw-s4",
    target: "thumbv7em-none-eabihf",
    machine: "mps2-an386",
    variants: &[
        ("s4-all", HostFrame::S4(Variant::All)),
        ("s4-no-shadow", HostFrame::S4(Variant::NoShadow)),
        ("s4-no-reflection", HostFrame::S4(Variant::NoReflection)),
        ("s4-no-transparency", HostFrame::S4(Variant::NoTransparency)),
        ("s4-no-texture", HostFrame::S4(Variant::NoTexture)),
        ("s4-no-phong", HostFrame::S4(Variant::NoPhong)),
        ("s4-none", HostFrame::S4(Variant::None)),
    ],
};

/// The Cortex-M0 image renders S2 flat only: the Gouraud variant does not fit beside the band
/// buffers in its 16 KB of RAM (see `firmware/m0/src/main.rs`).
const M0: Image = Image {
    name: "m0",
    package: "fixel-fw-m0",
    target: "thumbv6m-none-eabi",
    machine: "microbit",
    variants: &[
        ("flat", HostFrame::S2(SphereShading::Flat)),
        ("gouraud", HostFrame::S2(SphereShading::Gouraud)),
    ],
};

#[test]
fn m4_frames_are_bit_identical_to_host() {
    check_image(&M4);
}

#[test]
fn m0_frames_are_bit_identical_to_host() {
    check_image(&M0);
}

#[test]
fn s4_frames_on_the_m4_are_bit_identical_to_host() {
    check_image(&S4);
}

/// The committed simulator rendering of `cli/tests/cli_data/export.toml` (see the module docs).
const EXPORT_EXPECTED: &str = "export/expected.png";

#[test]
fn exported_scene_on_the_m4_is_the_simulators_png() {
    let (package, machine, target) = ("fixel-fw-export", "mps2-an386", "thumbv7em-none-eabihf");
    qemu::preflight(machine, target);
    let elf = qemu::build(package, target);
    let (workdir, out_dir) = workdir(package);
    let stdout = qemu::run("export", machine, &elf, &workdir);
    let frame = out_dir.join("export-scene-0000.raw");
    let firmware = std::fs::read(&frame)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}\n{stdout}", frame.display()));
    let png = qemu::firmware_dir().join(EXPORT_EXPECTED);
    let (w, h, expected) = fixel::host::read_png(&png)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", png.display()));
    assert_eq!(
        firmware.len(),
        (w * h * 3) as usize,
        "the firmware frame is not {w}x{h} RGB, the size of firmware/{EXPORT_EXPECTED}\n{stdout}"
    );
    let differing = (0..(w * h) as usize)
        .filter(|&i| firmware[3 * i..3 * i + 3] != expected[3 * i..3 * i + 3])
        .collect::<Vec<_>>();
    if let Some(&first) = differing.first() {
        panic!(
            "{} of {} pixels of {} differ from firmware/{EXPORT_EXPECTED}, the first at x {}, \
             y {}: firmware {:?}, simulator {:?}\n{stdout}",
            differing.len(),
            w * h,
            frame.display(),
            first % w as usize,
            first / w as usize,
            &firmware[3 * first..3 * first + 3],
            &expected[3 * first..3 * first + 3]
        );
    }
}

/// The directory QEMU runs `package` in (semihosting's relative paths start there) and its
/// empty `target/fw-out`, where the image writes its frames.
fn workdir(package: &str) -> (PathBuf, PathBuf) {
    let workdir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("firmware_qemu")
        .join(package);
    let out_dir = workdir.join("target/fw-out");
    let _ = std::fs::remove_dir_all(&out_dir);
    std::fs::create_dir_all(&out_dir).unwrap();
    (workdir, out_dir)
}

fn check_image(image: &Image) {
    qemu::preflight(image.machine, image.target);
    let elf = qemu::build(image.package, image.target);
    let (workdir, out_dir) = workdir(image.package);
    let stdout = qemu::run(image.name, image.machine, &elf, &workdir);
    let reports = parse_frames(&stdout);

    let mut failures = Vec::new();
    for &(variant, host_frame) in image.variants {
        for frame in FRAMES {
            let file = out_dir.join(format!("{}-{variant}-{frame:04}.raw", image.name));
            let what = format!("{} {variant} frame {frame}", image.name);
            let Some(report) = reports.get(&(variant.to_string(), frame)) else {
                failures.push(format!("{what}: the firmware printed no report line"));
                continue;
            };
            let firmware = match std::fs::read(&file) {
                Ok(b) => b,
                Err(e) => {
                    failures.push(format!("{what}: cannot read {}: {e}", file.display()));
                    continue;
                }
            };
            let (host, host_stats) = match host_frame {
                HostFrame::S2(shading) => render_on_host(frame, shading),
                HostFrame::S4(v) => render_s4_on_host(frame, v),
            };
            if firmware != host {
                let host_file =
                    out_dir.join(format!("host-{}-{variant}-{frame:04}.raw", image.name));
                std::fs::write(&host_file, &host).unwrap();
                failures.push(format!(
                    "{what}: {} differs from the host rendering (saved as {}): {}",
                    file.display(),
                    host_file.display(),
                    describe_difference(&firmware, &host)
                ));
            }
            let host_hash = fnv1a64(&host);
            if report.hash != host_hash {
                failures.push(format!(
                    "{what}: firmware hash {:#018x}, host hash of the same frame {host_hash:#018x}",
                    report.hash
                ));
            }
            if report.shaded != host_stats.fragments_passed {
                failures.push(format!(
                    "{what}: firmware shaded {} pixels, host {}",
                    report.shaded, host_stats.fragments_passed
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} firmware frames do not match the host:\n{}\n--- firmware output ---\n{stdout}",
        image.name,
        failures.join("\n")
    );
}

// ---- firmware output ----

struct Report {
    hash: u64,
    shaded: u32,
}

/// `frame <n> <variant> hash 0x… insns … shaded <n> …` lines, by (variant, frame).
fn parse_frames(stdout: &str) -> BTreeMap<(String, u32), Report> {
    let mut out = BTreeMap::new();
    for line in stdout.lines().filter(|l| l.starts_with("frame ")) {
        let t: Vec<&str> = line.split_whitespace().collect();
        let field = |key: &str| {
            t.iter()
                .position(|&w| w == key)
                .and_then(|i| t.get(i + 1))
                .unwrap_or_else(|| panic!("no `{key}` in firmware line `{line}`"))
        };
        let hash = u64::from_str_radix(field("hash").trim_start_matches("0x"), 16).unwrap();
        let shaded = field("shaded").parse().unwrap();
        out.insert(
            (t[2].to_string(), t[1].parse().unwrap()),
            Report { hash, shaded },
        );
    }
    out
}

// ---- host rendering ----

/// Records what the firmware's sink writes: each tile's pixels as little-endian u16, in order.
struct Recorder {
    bytes: Vec<u8>,
}

impl OriginDimensions for Recorder {
    fn size(&self) -> Size {
        Size::new(S2_WIDTH, S2_HEIGHT)
    }
}

impl DrawTarget for Recorder {
    type Color = Rgb565;
    type Error = core::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb565>>>(
        &mut self,
        _: I,
    ) -> Result<(), Self::Error> {
        panic!("the renderer drew single pixels: tiles must be flushed with fill_contiguous");
    }

    fn fill_contiguous<I: IntoIterator<Item = Rgb565>>(
        &mut self,
        area: &Rectangle,
        colors: I,
    ) -> Result<(), Self::Error> {
        let screen = Rectangle::new(Default::default(), self.size());
        assert!(
            area.size.width > 0 && area.size.height > 0 && screen.intersection(area) == *area,
            "tile {area:?} is empty or not inside the screen"
        );
        let n = (area.size.width * area.size.height) as usize;
        let before = self.bytes.len();
        for c in colors.into_iter().take(n) {
            self.bytes
                .extend_from_slice(&c.into_storage().to_le_bytes());
        }
        assert_eq!(
            self.bytes.len() - before,
            2 * n,
            "tile {area:?}: too few colours"
        );
        Ok(())
    }
}

/// S4's frame as the firmware streams it. Its 240x16 bands span the screen's width, so the
/// bands in flush order are the frame's rows in order: the frame buffer's little-endian Rgb565
/// bytes.
fn render_s4_on_host(frame: u32, v: Variant) -> (Vec<u8>, fixel::pipeline::Stats) {
    let s4 = s4::scene(v).unwrap();
    let scene = s4.scene(frame);
    assert_eq!(scene.settings.tile_width, scene.settings.width);
    let out = fixel::host::render_scene_rgb565(&scene)
        .unwrap_or_else(|e| panic!("host S4 {} frame {frame}: {e}", v.name()));
    let bytes = out
        .frame
        .pixels()
        .iter()
        .flat_map(|c| c.into_storage().to_le_bytes())
        .collect();
    (bytes, out.stats.frame)
}

fn render_on_host(frame: u32, shading: SphereShading) -> (Vec<u8>, fixel::pipeline::Stats) {
    let band = (S2_WIDTH * S2_BAND_HEIGHT) as usize;
    let mut color = vec![Rgb565::new(0, 0, 0); band];
    let mut depth = vec![0u16; band];
    let mut target = Recorder { bytes: Vec::new() };
    let mut stats = fixel::pipeline::Stats::default();
    if render_s2_frame(
        frame,
        shading,
        &mut color,
        &mut depth,
        &mut target,
        &mut stats,
    )
    .is_err()
    {
        panic!("host render_s2_frame({frame}) failed");
    }
    (target.bytes, stats)
}

fn describe_difference(firmware: &[u8], host: &[u8]) -> String {
    let px = |b: &[u8], i: usize| {
        b.get(2 * i..2 * i + 2)
            .map(|p| u16::from_le_bytes([p[0], p[1]]))
    };
    let show = |p: Option<u16>| p.map_or("none".to_string(), |v| format!("{v:#06x}"));
    let pixels = firmware.len().max(host.len()) / 2;
    let differing: Vec<usize> = (0..pixels)
        .filter(|&i| px(firmware, i) != px(host, i))
        .collect();
    let Some(&first) = differing.first() else {
        return format!(
            "{} vs {} bytes (a trailing odd byte)",
            firmware.len(),
            host.len()
        );
    };
    format!(
        "{} vs {} bytes; {} pixels differ, the first at flushed pixel {first} (x {}, y {} if the tiles are \
         full-width bands in order): firmware {}, host {}",
        firmware.len(),
        host.len(),
        differing.len(),
        first % S2_WIDTH as usize,
        first / S2_WIDTH as usize,
        show(px(firmware, first)),
        show(px(host, first))
    )
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
