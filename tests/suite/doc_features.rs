//! `cargo test --doc` passes without features: a doc example outside `host` and `scenes` that
//! uses `fixel::host` or `fixel::scenes` is compiled only with the features it needs. This test
//! reads every source file under `src/` and fails on such an example whose first line is not the
//! hidden gate `# #[cfg(feature = "std")] {` (or `scenes`, or `all(...)` of both), closed by a
//! hidden `# }` before the closing fence.

use std::path::{Path, PathBuf};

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

/// The text of a doc comment line (`//!` or `///`, one space after it dropped), if it is one.
fn doc_text(line: &str) -> Option<&str> {
    let t = line.trim_start();
    let rest = t.strip_prefix("//!").or_else(|| t.strip_prefix("///"))?;
    Some(rest.strip_prefix(' ').unwrap_or(rest))
}

#[test]
fn doc_examples_that_use_std_or_scenes_are_gated() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut violations = Vec::new();
    let mut examples = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        // Whole modules behind the features: their examples are compiled only with them.
        if rel.starts_with("host") || rel.starts_with("scenes") {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let mut i = 0;
        while i < lines.len() {
            let Some(fence) = doc_text(lines[i]).and_then(|t| t.strip_prefix("```")) else {
                i += 1;
                continue;
            };
            let rust = matches!(fence.trim(), "" | "rust");
            let start = i;
            i += 1;
            while i < lines.len() && doc_text(lines[i]).map(str::trim_end) != Some("```") {
                i += 1;
            }
            let body: Vec<&str> = lines[start + 1..i.min(lines.len())]
                .iter()
                .filter_map(|l| doc_text(l))
                .collect();
            i += 1;
            if !rust {
                continue;
            }
            examples += 1;
            let all = body.join("\n");
            let needs: Vec<&str> = [("fixel::host", "std"), ("fixel::scenes", "scenes")]
                .iter()
                .filter(|(path, _)| all.contains(path))
                .map(|(_, feature)| *feature)
                .collect();
            if needs.is_empty() {
                continue;
            }
            let gate = body.first().copied().unwrap_or("");
            let gated = gate.starts_with("# #[cfg(")
                && gate.ends_with(")] {")
                && needs
                    .iter()
                    .all(|f| gate.contains(&format!("feature = \"{f}\"")))
                && body.last().map(|l| l.trim()) == Some("# }");
            if !gated {
                let cond = match needs.as_slice() {
                    [one] => format!("feature = \"{one}\""),
                    _ => "all(feature = \"std\", feature = \"scenes\")".to_string(),
                };
                violations.push(format!(
                    "{}:{}: the example uses {}: begin it with `# #[cfg({cond})] {{` and end it with `# }}`",
                    rel.display(),
                    start + 1,
                    needs.join(" and ")
                ));
            }
        }
    }
    assert!(examples > 50, "only {examples} doc examples found");
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}
