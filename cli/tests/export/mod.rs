//! `fixel export`: the module it writes for the committed scene file is the committed default
//! module of `firmware/export` (so that it never goes stale) and rustfmt leaves it unchanged;
//! `fixel render` of the same scene file writes the committed `firmware/export/expected.png`;
//! and its refusals have their exit codes and messages.
//!
//! On the target, `tests-repo/tests/firmware.rs` (`cargo test -p fixel-tests-repo firmware`)
//! runs the image `firmware/export`, built with the committed module, under QEMU (Cortex-M4F,
//! `mps2-an386`) and compares its frame (8-bit RGB rows, `fixel_fw_common::RgbFile`: each
//! Rgb565 colour through embedded-graphics' `Into<Rgb888>`, the conversion of the simulator's
//! PNG) byte for byte with that PNG's pixels. With the two tests here, the chain says: the
//! export of the scene file renders on the Cortex-M4F exactly the simulator's PNG of it. The
//! image is built there with the other Cortex-M4F images, in one `cargo build`.

use super::{fails, fixel, ok, out_dir, p, rgb, root, text};

/// The scene file of these tests and the module committed from it.
const SCENE: &str = "cli/tests/cli_data/export.toml";
const COMMITTED: &str = "firmware/export/src/exported.rs";
/// The simulator's rendering of the scene file, the expected frame of the firmware test.
const EXPECTED: &str = "firmware/export/expected.png";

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

/// The firmware test compares the image's frame under QEMU with this committed PNG.
#[test]
fn render_of_the_scene_file_is_the_committed_firmware_expectation() {
    let d = out_dir("export_expected");
    let png = d.join("scene.png");
    ok(&["render", SCENE, "-o", p(&png), "-q"]);
    let regenerate =
        format!("regenerate it with\n  cargo run -p fixel-cli -- render {SCENE} -o {EXPECTED}");
    let (w, h, rendered) = rgb(&png);
    let (cw, ch, committed) = rgb(&root().join(EXPECTED));
    assert_eq!(
        (cw, ch),
        (w, h),
        "{EXPECTED} is not the size `fixel render {SCENE}` writes; {regenerate}"
    );
    let differing = (0..(w * h) as usize)
        .filter(|&i| rendered[3 * i..3 * i + 3] != committed[3 * i..3 * i + 3])
        .count();
    assert!(
        differing == 0,
        "{differing} pixels of {EXPECTED} differ from `fixel render {SCENE}`; {regenerate}"
    );
    // The file itself too: the simulator's PNG, not one of the same pixels written otherwise.
    assert!(
        std::fs::read(&png).unwrap() == std::fs::read(root().join(EXPECTED)).unwrap(),
        "{EXPECTED} has the pixels of `fixel render {SCENE}` but not its bytes; {regenerate}"
    );
}
