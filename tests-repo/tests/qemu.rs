//! Building the firmware images (`firmware/`, in release, in the firmware workspace's own target
//! directory `firmware/target`, so that the library is compiled once for each Cortex-M target)
//! and running one under `qemu-system-arm` with semihosting, a deterministic instruction counter
//! and a timeout. Used by the firmware test of this package (`firmware.rs`).
//!
//! The images of a target are built by one `cargo build` ([`IMAGES`]), the first time a test of
//! the process asks for any of them: the library is compiled once, then the images' crates (each
//! one codegen unit with fat LTO, single-threaded in LLVM) compile and link in parallel on the
//! cores, where one build per image would run them one after another.
//!
//! Missing tools are a failure, never a skip: the message says how to install them.
//! `FIXEL_QEMU_TIMEOUT` (seconds, default 600) bounds each QEMU run.

use std::ffi::OsString;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The firmware workspace, `firmware/` at the root of the repository (this package is
/// `tests-repo/` beside it).
pub fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware")
}

fn cargo() -> OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// Fails (with install instructions) when QEMU, its `machine` or the Rust `target` is missing.
pub fn preflight(machine: &str, target: &str) {
    let install_qemu =
        "install QEMU 7 or newer: `apt-get install -y qemu-system-arm` (Debian/Ubuntu), \
                        `dnf install qemu-system-arm` (Fedora) or `brew install qemu` (macOS)";
    match Command::new("qemu-system-arm")
        .args(["-machine", "help"])
        .output()
    {
        Err(e) => panic!("qemu-system-arm cannot be started ({e}): {install_qemu}"),
        Ok(o) if !o.status.success() => {
            panic!(
                "`qemu-system-arm -machine help` failed ({}): {install_qemu}",
                o.status
            )
        }
        Ok(o) => {
            let machines = String::from_utf8_lossy(&o.stdout);
            assert!(
                machines
                    .lines()
                    .any(|l| l.split_whitespace().next() == Some(machine)),
                "qemu-system-arm has no machine `{machine}`: {install_qemu}"
            );
        }
    }
    // The toolchain the firmware build will use: rustup resolves rust-toolchain.toml from the
    // firmware directory, as the nested `cargo build` will.
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .current_dir(firmware_dir())
        .output()
        .unwrap_or_else(|e| panic!("cannot run rustc: {e}"));
    let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
    assert!(
        sysroot
            .join("lib/rustlib")
            .join(target)
            .join("lib")
            .is_dir(),
        "the Rust target {target} is not installed in {}: run `rustup target add {target}`",
        sysroot.display(),
    );
}

/// The firmware images by target, in build order. The Cortex-M4F images come first: their build
/// keeps both cores busy, and the Cortex-M0 image's build (one crate, one core) then overlaps
/// the Cortex-M4F images' QEMU runs.
pub const IMAGES: [(&str, &[&str]); 2] = [
    (
        "thumbv7em-none-eabihf",
        &["fixel-fw-m4", "fixel-fw-s4", "fixel-fw-export"],
    ),
    ("thumbv6m-none-eabi", &["fixel-fw-m0"]),
];

/// The outcome of each target's build in [`IMAGES`], set once per test process.
static BUILT: [OnceLock<Result<(), String>>; 2] = [OnceLock::new(), OnceLock::new()];

/// Builds the images of `target` if this process has not (see [`IMAGES`]) and returns the ELF of
/// `package`. The targets before `target` in [`IMAGES`] are built first, whatever their outcome:
/// one build runs at a time (the builds share `firmware/target`), in the order of [`IMAGES`].
pub fn build(package: &str, target: &str) -> PathBuf {
    let index = IMAGES
        .iter()
        .position(|(t, packages)| *t == target && packages.contains(&package))
        .unwrap_or_else(|| panic!("{package} for {target} is not in qemu::IMAGES"));
    for (i, &(earlier, packages)) in IMAGES.iter().enumerate().take(index + 1) {
        let built = BUILT[i].get_or_init(|| build_target(earlier, packages));
        if i == index {
            if let Err(e) = built {
                panic!("{e}");
            }
        }
    }
    let elf = firmware_dir()
        .join("target")
        .join(target)
        .join("release")
        .join(package);
    assert!(elf.is_file(), "the build produced no {}", elf.display());
    elf
}

/// `cargo build --release -p <package>… --target <target>` in `firmware/`.
fn build_target(target: &str, packages: &[&str]) -> Result<(), String> {
    let mut cmd = Command::new(cargo());
    cmd.args(["build", "--release", "--target", target])
        .current_dir(firmware_dir());
    for package in packages {
        cmd.args(["-p", package]);
    }
    // The outer `cargo test` exports settings meant for the host build; the firmware has its own
    // (firmware/.cargo/config.toml links with -Tlink.x through target rustflags, which RUSTFLAGS
    // would replace; CARGO_INCREMENTAL=1 would make the images incremental builds of several
    // times the code, the exported scene's beyond its 2 MB of flash). FIXEL_FW_M0_RAM_KB (a
    // diagnostic build with more RAM) is removed too: the test holds the M0 image to the
    // micro:bit's real 16 KB, FIXEL_FW_S4_RAM_KB the S4 image to its 64 KB; and the images'
    // selections are their defaults: all seven S4 variants (no FIXEL_S4_VARIANT) and the committed
    // exported module (no FIXEL_EXPORTED_SCENE).
    for (key, _) in std::env::vars_os() {
        let k = key.to_string_lossy();
        if matches!(
            &*k,
            "RUSTFLAGS"
                | "CARGO_ENCODED_RUSTFLAGS"
                | "RUSTDOCFLAGS"
                | "CARGO_ENCODED_RUSTDOCFLAGS"
                | "CARGO_TARGET_DIR"
                | "CARGO_INCREMENTAL"
                | "CARGO_MAKEFLAGS"
                | "MAKEFLAGS"
                | "MFLAGS"
                | "FIXEL_FW_M0_RAM_KB"
                | "FIXEL_FW_S4_RAM_KB"
                | "FIXEL_S4_VARIANT"
                | "FIXEL_EXPORTED_SCENE"
        ) || k.starts_with("CARGO_BUILD_")
            || k.starts_with("CARGO_PROFILE_")
            || k.starts_with("CARGO_TARGET_")
        {
            cmd.env_remove(&key);
        }
    }
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let hint = if stderr.contains("may not be installed")
        || stderr.contains("can't find crate for `core`")
    {
        format!("\nthe Rust target is missing: run `rustup target add {target}`")
    } else {
        String::new()
    };
    Err(format!(
        "building {} for {target} failed ({}):{hint}\n{stderr}",
        packages.join(", "),
        out.status
    ))
}

/// Runs `elf` on QEMU's `machine` in `workdir` (semihosting's relative paths start there) and
/// returns its standard output; fails unless it exits with success and printed `done: ok`.
/// `name` names the image in messages.
pub fn run(name: &str, machine: &str, elf: &Path, workdir: &Path) -> String {
    let timeout = std::env::var("FIXEL_QEMU_TIMEOUT")
        .ok()
        .and_then(|s| s.parse().ok())
        .map(Duration::from_secs)
        .unwrap_or(Duration::from_secs(600));
    let mut child = Command::new("qemu-system-arm")
        .args(["-machine", machine, "-nographic", "-monitor", "none"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-icount", "shift=0,align=off,sleep=off"])
        .arg("-kernel")
        .arg(elf)
        .current_dir(workdir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start qemu-system-arm: {e}"));
    let stdout = reader(&mut child, true);
    let stderr = reader(&mut child, false);
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let stdout = stdout.join().unwrap();
    let stderr = stderr.join().unwrap();
    match status {
        None => panic!(
            "{name} did not finish within {timeout:?} under QEMU (FIXEL_QEMU_TIMEOUT raises it)\n{stdout}{stderr}"
        ),
        Some(s) if !s.success() || !stdout.contains("done: ok") => {
            let hint = if stderr.contains("Lockup") || stdout.contains("Lockup") {
                "\n(a lockup is a fault inside the HardFault handler, typically the stack running \
                 past the start of RAM; `FIXEL_FW_M0_RAM_KB=32 firmware/run.sh` links the M0 image \
                 with more RAM and reports what it needs)"
            } else {
                ""
            };
            panic!("{name} failed under QEMU ({s}):{hint}\n{stdout}{stderr}")
        }
        Some(_) => stdout,
    }
}

fn reader(child: &mut Child, stdout: bool) -> std::thread::JoinHandle<String> {
    let mut pipe: Box<dyn Read + Send> = if stdout {
        Box::new(child.stdout.take().unwrap())
    } else {
        Box::new(child.stderr.take().unwrap())
    };
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = pipe.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}
