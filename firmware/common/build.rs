//! `cfg(no_umull)` on ARMv6-M (Cortex-M0/M0+), which has no 32x32->64 multiply.
fn main() {
    println!("cargo:rustc-check-cfg=cfg(no_umull)");
    if std::env::var("TARGET").is_ok_and(|t| t.starts_with("thumbv6m")) {
        println!("cargo:rustc-cfg=no_umull");
    }
}
