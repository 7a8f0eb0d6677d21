//! The crate's layers (`src/lib.rs`, "Layers") import one way: a module uses only its own
//! layer and the layers below it. This test reads every source file under `src/` and fails on
//! a `crate::` path (outside comments) that points at a higher layer.

use std::path::{Path, PathBuf};

/// Layers from the bottom up; `src/lib.rs` (the crate root) may use any.
const LAYERS: [&str; 8] = [
    "math", "mesh", "pipeline", "order", "shade", "scene", "scenes", "host",
];

fn rank(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| *l == module)
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn imports_point_down_the_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut violations = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = top.trim_end_matches(".rs");
        let Some(own) = rank(module) else {
            assert!(
                module == "lib",
                "{}: not in a layer of LAYERS",
                rel.display()
            );
            continue;
        };
        checked += 1;
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for (i, _) in code.match_indices("crate::") {
                let after = &code[i + "crate::".len()..];
                let name: String = after
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if let Some(r) = rank(&name) {
                    if r > own {
                        violations.push(format!(
                            "{}:{}: layer `{module}` uses `crate::{name}`",
                            rel.display(),
                            n + 1
                        ));
                    }
                }
            }
        }
    }
    assert!(checked > 30, "read only {checked} files");
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}
