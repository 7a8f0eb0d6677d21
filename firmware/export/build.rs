//! Puts this image's memory.x on the linker search path (cortex-m-rt's link.x includes it), and
//! names the scene module the image includes: `FIXEL_EXPORTED_SCENE=<path>` (a module written by
//! `fixel export`; a relative path is relative to this directory), or unset the committed
//! `src/exported.rs`. The path reaches the code as `FIXEL_EXPORTED_MODULE`.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=FIXEL_EXPORTED_SCENE");
    let here = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").unwrap());
    let module = match env::var_os("FIXEL_EXPORTED_SCENE") {
        Some(p) if !p.is_empty() => here.join(p),
        _ => here.join("src/exported.rs"),
    };
    assert!(
        module.is_file(),
        "FIXEL_EXPORTED_SCENE: {} is not a file (write one with `fixel export SCENE.toml -o FILE.rs`)",
        module.display()
    );
    println!("cargo:rerun-if-changed={}", module.display());
    println!("cargo:rustc-env=FIXEL_EXPORTED_MODULE={}", module.display());
}
