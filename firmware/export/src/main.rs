//! A scene exported by the simulator (`fixel export scene.toml -o module.rs`,
//! `docs/simulator.md`) on a Cortex-M4F (QEMU `mps2-an386`): the module is included as it is
//! written, planned with `Plan::new` and rendered with `render_with::<ExportedProfile, _, _>`,
//! the renderer compiled for exactly the scene's features.
//!
//! The module is `src/exported.rs` (`fixel export cli/tests/cli_data/export.toml`), or the file
//! `FIXEL_EXPORTED_SCENE` names at build time (see `build.rs`). Its buffers
//! (`scene::Buffers`, of the plan's sizes) are a local of [`run`], on the stack.
//!
//! The plan must need exactly the module's features (`ExportedProfile::FEATURES`) and bytes of
//! buffers (`BUFFER_BYTES`). Output: the frame as 8-bit RGB rows, the pixel data of the PNG `fixel render` writes for the
//! same scene (`target/fw-out/export-scene-0000.raw`, [`RgbFile`]), and the lines `plan …`,
//! `frame … shaded N` and `done: ok` (or `FAIL: …` and `done: FAILED`).
//! `tests-repo/tests/firmware.rs` compares the frame of the committed module byte for byte with
//! `expected.png`, the simulator's PNG of the module's scene file (`cli/tests/export/mod.rs`
//! checks that the module and the PNG are what `fixel export` and `fixel render` write for it).
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::hprintln;
use fixel::scene::{render_with, Plan, Profile};
use fixel_fw_common::semihost::{HostFile, PathBuf};
use fixel_fw_common::{exit, RgbFile};

/// The exported scene (`fixel export`), as written.
#[forbid(unsafe_code)]
mod scene {
    include!(env!("FIXEL_EXPORTED_MODULE"));
}

/// Pixels per semihosting write.
const ROW: usize = 64;

#[entry]
fn main() -> ! {
    run()
}

#[allow(unsafe_code)]
#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    fixel_fw_common::hard_fault(ef)
}

/// Renders the frame, prints the report and exits QEMU.
fn run() -> ! {
    let mut buffers = scene::Buffers::new();
    hprintln!(
        "fixel-fw export on mps2-an386: {}x{}, {} bytes of buffers, features {}",
        scene::WIDTH,
        scene::HEIGHT,
        scene::BUFFER_BYTES,
        scene::ExportedProfile::FEATURES
    );
    let plan = match Plan::new(&scene::SCENE, scene::COLOR_BYTES) {
        Ok(p) => p,
        Err(e) => {
            hprintln!("FAIL: Plan::new refused the scene: {}", e);
            exit(false)
        }
    };
    hprintln!(
        "plan {} passes, {} bytes, features {}",
        plan.passes().len(),
        plan.memory().total(),
        plan.features()
    );
    if plan.features() != scene::ExportedProfile::FEATURES {
        hprintln!("FAIL: the plan's features are not the module's profile");
        exit(false)
    }
    if plan.memory().total() != scene::BUFFER_BYTES {
        hprintln!(
            "FAIL: the plan needs {} bytes of buffers, the module says {}",
            plan.memory().total(),
            scene::BUFFER_BYTES
        );
        exit(false)
    }
    let path = PathBuf::frame("export", "scene", 0);
    let Ok(file) = HostFile::create(&path) else {
        hprintln!(
            "FAIL: cannot create host file {} (run from a directory with target/fw-out/)",
            path.as_str()
        );
        exit(false)
    };
    let mut sink = RgbFile::<scene::Color, ROW>::new(file, scene::WIDTH, scene::HEIGHT);
    let done =
        render_with::<scene::ExportedProfile, _, _>(&plan, &mut buffers.scene_buffers(), &mut sink);
    let ok = match done {
        Ok(stats) => {
            hprintln!(
                "frame {}x{} shaded {} tiles {}",
                scene::WIDTH,
                scene::HEIGHT,
                stats.frame.fragments_passed,
                stats.frame.tiles_flushed
            );
            sink.fault().is_none() && sink.pixels() == scene::WIDTH * scene::HEIGHT
        }
        Err(e) => {
            hprintln!("FAIL: the render returned an error: {:?}", e);
            false
        }
    };
    if sink.pixels() != scene::WIDTH * scene::HEIGHT {
        hprintln!(
            "FAIL: the tiles covered {} pixels, the screen has {}",
            sink.pixels(),
            scene::WIDTH * scene::HEIGHT
        );
    }
    hprintln!("{}", if ok { "done: ok" } else { "done: FAILED" });
    exit(ok)
}
