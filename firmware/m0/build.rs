//! Puts this image's memory.x on the linker search path (cortex-m-rt's link.x includes it).
//!
//! Diagnostic: `FIXEL_FW_M0_RAM_KB=<n>` links for n KB of RAM instead of the micro:bit's 16, so
//! that a build that does not fit can still run (QEMU's nRF51 takes
//! `-global nrf51-soc.sram-size=<bytes>`; qemu-run.sh and run.sh pass it) and report how much
//! it needs. The test (tests-repo/tests/firmware.rs) always builds without it.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    let mut memory = include_str!("memory.x").to_string();
    println!("cargo:rerun-if-env-changed=FIXEL_FW_M0_RAM_KB");
    if let Ok(kb) = env::var("FIXEL_FW_M0_RAM_KB") {
        let kb: u32 = kb
            .parse()
            .expect("FIXEL_FW_M0_RAM_KB must be a number of KB");
        let budget = "LENGTH = 16K";
        assert!(memory.contains(budget));
        memory = memory.replace(budget, &format!("LENGTH = {kb}K"));
        println!("cargo:warning=diagnostic build: {kb} KB of RAM, not the micro:bit's 16 KB");
    }
    fs::write(out.join("memory.x"), memory).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
}
