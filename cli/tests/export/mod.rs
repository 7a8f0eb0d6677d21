//! `fixel export`: the module it writes for the committed scene file is the committed default
//! module of `firmware/export` (so that it never goes stale) and rustfmt leaves it unchanged,
//! its refusals have their exit codes and messages, and, on the target, the firmware image built with a freshly exported module
//! renders under QEMU (Cortex-M4F, `mps2-an386`) exactly the pixels of the simulator's PNG of
//! the same scene.
//!
//! The firmware writes the frame as 8-bit RGB rows (`fixel_fw_common::RgbFile`: each colour,
//! Rgb565 here, through embedded-graphics' `Into<Rgb888>`, the conversion of the simulator's
//! PNG), and the test compares those bytes with the PNG's pixel data, byte for byte. The build
//! and QEMU helpers are `tests-repo/tests/qemu.rs`, shared with the firmware images' tests.

use super::{fails, fixel, ok, out_dir, p, rgb, root, text};
use std::ffi::OsStr;

#[path = "../../../tests-repo/tests/qemu.rs"]
mod qemu;

/// The scene file of these tests and the module committed from it.
const SCENE: &str = "cli/tests/cli_data/export.toml";
const COMMITTED: &str = "firmware/export/src/exported.rs";

#[test]
fn export_of_the_scene_file_is_the_committed_firmware_module() {
    let module = ok(&["export", SCENE]);
    let committed = std::fs::read_to_string(root().join(COMMITTED)).unwrap();
    assert!(
        module == committed,
        "{COMMITTED} is not what `fixel export {SCENE}` writes now; regenerate it with\n  \
         cargo run -p fixel-cli -- export {SCENE} -o {COMMITTED}"
    );
    // The output file does not change the module (its header shows the command without it).
    let d = out_dir("export_file");
    let file = d.join("nested/scene.rs");
    ok(&["export", SCENE, "-o", p(&file)]);
    assert!(std::fs::read_to_string(&file).unwrap() == committed);
}

/// The committed module is as rustfmt lays it out, so that a crate keeping an exported module
/// as a `mod` file passes `cargo fmt --check` (the firmware image `include!`s it, which
/// `cargo fmt` does not follow, hence this check).
#[test]
fn committed_firmware_module_is_rustfmt_stable() {
    let out = std::process::Command::new("rustfmt")
        .args(["--edition", "2021", "--check", COMMITTED])
        .current_dir(root())
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run rustfmt ({e}): rust-toolchain.toml installs it with rustup")
        });
    assert!(
        out.status.success(),
        "rustfmt would change {COMMITTED} (so `fixel export` no longer writes rustfmt's \
         layout for it):\n{}{}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

#[test]
fn export_refusals_have_their_exit_codes() {
    fails(
        &["export", SCENE, "-o", "scene.txt"],
        2,
        &["-o scene.txt: fixel export writes a Rust module; name the file .rs"],
    );
    let out = fixel(&["export", "-"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("a scene from standard input cannot be exported"));
    fails(
        &["export", "cli/tests/cli_data/missing_png.toml"],
        4,
        &["no_such_texture.png"],
    );
    fails(
        &["export", "cli/tests/cli_data/tile_too_big.toml"],
        5,
        &["tile"],
    );
    fails(
        &["export", SCENE, "-o", "cli/tests/cli_data/small.toml/x.rs"],
        6,
        &["x.rs: cannot write the module"],
    );
}

#[test]
fn exported_scene_on_the_cortex_m4_is_the_simulators_png() {
    let (machine, target) = ("mps2-an386", "thumbv7em-none-eabihf");
    qemu::preflight(machine, target);
    let d = out_dir("export_firmware");
    let png = d.join("scene.png");
    ok(&["render", SCENE, "-o", p(&png), "-q"]);
    // The module lives outside `d` and is rewritten only when the export changes: the image is
    // then rebuilt only when its module is new.
    let module = d.with_file_name("export_module.rs");
    let text = ok(&["export", SCENE]);
    if std::fs::read_to_string(&module).ok().as_deref() != Some(text.as_str()) {
        std::fs::write(&module, &text).unwrap();
    }
    let elf = qemu::build(
        "fixel-fw-export",
        target,
        &[("FIXEL_EXPORTED_SCENE", OsStr::new(p(&module)))],
    );
    let frames = d.join("target/fw-out");
    std::fs::create_dir_all(&frames).unwrap();
    let stdout = qemu::run("export", machine, &elf, &d);
    let firmware = std::fs::read(frames.join("export-scene-0000.raw")).unwrap();
    let (w, h, host) = rgb(&png);
    assert_eq!(
        firmware.len(),
        (w * h * 3) as usize,
        "the firmware frame is not {w}x{h} RGB\n{stdout}"
    );
    let differing = (0..(w * h) as usize)
        .filter(|&i| firmware[3 * i..3 * i + 3] != host[3 * i..3 * i + 3])
        .collect::<Vec<_>>();
    if let Some(&first) = differing.first() {
        panic!(
            "{} of {} pixels differ from the simulator's PNG, the first at x {}, y {}: firmware \
             {:?}, simulator {:?}\n{stdout}",
            differing.len(),
            w * h,
            first % w as usize,
            first / w as usize,
            &firmware[3 * first..3 * first + 3],
            &host[3 * first..3 * first + 3]
        );
    }
}
