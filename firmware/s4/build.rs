//! Puts this image's memory.x on the linker search path (cortex-m-rt's link.x includes it), and
//! selects the variants the image renders: `FIXEL_S4_VARIANT=<name>` (for example `s4-none`)
//! builds an image of that variant alone, with a renderer compiled for its features only
//! (`cfg(s4_variant = "<name>")`); unset, the image renders all seven with one renderer compiled
//! for their union.
use std::{env, fs, path::PathBuf};

const VARIANTS: [&str; 7] = [
    "s4-all",
    "s4-no-shadow",
    "s4-no-reflection",
    "s4-no-transparency",
    "s4-no-texture",
    "s4-no-phong",
    "s4-none",
];

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    // `FIXEL_FW_S4_RAM_KB=<n>` (diagnostic): link for n KB of RAM instead of memory.x's 64 KB,
    // to measure what an image that does not fit needs (QEMU's mps2-an386 has 4 MB there).
    println!("cargo:rerun-if-env-changed=FIXEL_FW_S4_RAM_KB");
    let memory = String::from_utf8(include_bytes!("memory.x").to_vec()).unwrap();
    let memory = match env::var("FIXEL_FW_S4_RAM_KB") {
        Ok(kb) if !kb.is_empty() => {
            let kb: u32 = kb.parse().expect("FIXEL_FW_S4_RAM_KB: a number of KB");
            memory.replace("LENGTH = 64K", &format!("LENGTH = {kb}K"))
        }
        _ => memory,
    };
    fs::write(out.join("memory.x"), memory).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=FIXEL_S4_VARIANT");
    let values: Vec<String> = VARIANTS.iter().map(|v| format!("\"{v}\"")).collect();
    println!(
        "cargo:rustc-check-cfg=cfg(s4_variant, values({}))",
        values.join(", ")
    );
    if let Ok(v) = env::var("FIXEL_S4_VARIANT") {
        if !v.is_empty() {
            assert!(
                VARIANTS.contains(&v.as_str()),
                "FIXEL_S4_VARIANT={v}: not one of {VARIANTS:?}"
            );
            println!("cargo:rustc-cfg=s4_variant=\"{v}\"");
        }
    }
}
