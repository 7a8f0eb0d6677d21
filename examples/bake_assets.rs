//! Bakes a PNG texture and an OBJ mesh into Rust source for flash, and prints what they cost:
//!
//! ```sh
//! cargo run --example bake_assets -- [texture.png] [mesh.obj] [out_dir] [--format rgb565]
//! ```
//!
//! Defaults: `tests/data/checker.png`, `tests/data/quad.obj`, `out/baked/`, `rgb565` (also
//! `rgb888`, `gray8`, `rgba8888`, `argb4444`, `palette8`). Each input becomes `<stem>.rs` in the
//! output directory, with names from the file stem (`checker.png` gives `CHECKER_TEXELS`).
//! Include a generated file as its own module: `mod checker { include!("checker.rs"); }`.
//! The committed example output in `firmware/common/src/baked/` is made with
//! `cargo run --example bake_assets -- tests/data/checker.png tests/data/quad.obj firmware/common/src/baked`.
use fixel::host::assets::{bake_mesh, bake_name, bake_texture, Image, MeshData, TexelEncoding};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The error and its causes, each after a ": ".
            let mut message = e.to_string();
            let mut cause = e.source();
            while let Some(c) = cause {
                message = format!("{message}: {c}");
                cause = c.source();
            }
            eprintln!("bake_assets: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut format = TexelEncoding::Rgb565;
    let mut positional = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        if arg == "--format" {
            let name = args.next().ok_or("--format needs a value")?;
            format = TexelEncoding::from_name(&name)
                .ok_or_else(|| format!("unknown format {name:?}"))?;
        } else {
            positional.push(PathBuf::from(arg));
        }
    }
    if positional.len() > 3 {
        return Err("usage: bake_assets [texture.png] [mesh.obj] [out_dir] [--format NAME]".into());
    }
    let mut positional = positional.into_iter();
    let png = positional
        .next()
        .unwrap_or_else(|| "tests/data/checker.png".into());
    let obj = positional
        .next()
        .unwrap_or_else(|| "tests/data/quad.obj".into());
    let out = positional.next().unwrap_or_else(|| "out/baked".into());
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;

    let texture = Image::load_png(&png)?.to_texture(format)?;
    let name = bake_name(&png);
    let path = write(&out, &name, &bake_texture(&name, &texture)?)?;
    println!(
        "{}: {name}, {}x{} {:?}, {} bytes of flash",
        path.display(),
        texture.width(),
        texture.height(),
        texture.format(),
        texture.flash_bytes()
    );

    let mesh = MeshData::load_obj(&obj)?;
    let name = bake_name(&obj);
    let path = write(&out, &name, &bake_mesh(&name, &mesh)?)?;
    println!(
        "{}: {name}, {} vertices{}{}, {} triangles ({} indices), {} bytes of flash",
        path.display(),
        mesh.positions().len(),
        if mesh.normals().is_some() {
            " + normals"
        } else {
            ""
        },
        if mesh.uvs().is_some() { " + uvs" } else { "" },
        mesh.indices().len(),
        if mesh.fits_u16() { "u16" } else { "u32" },
        mesh.flash_bytes()
    );
    Ok(())
}

fn write(dir: &Path, name: &str, source: &str) -> Result<PathBuf, String> {
    let path = dir.join(format!("{}.rs", name.to_ascii_lowercase()));
    std::fs::write(&path, source).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}
