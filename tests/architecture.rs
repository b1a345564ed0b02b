//! The top-level modules form a DAG in the order CONTRIBUTING.md draws:
//! each uses only the modules before it. Reads `crate::MODULE` paths in the
//! sources (every cross-module use in this crate is written that way).

use std::collections::BTreeSet;
use std::path::Path;

/// Bottom to top; a module may use only those before it.
const LAYERS: [&str; 10] = ["base", "scene", "geometry", "shading", "photons", "map", "render", "output", "pipeline", "cli"];

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// (from, to) for every `crate::to` written in a file of module `from`.
fn edges() -> BTreeSet<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut edges = BTreeSet::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.iter().next().unwrap().to_string_lossy().trim_end_matches(".rs").to_string();
        if first == "lib" || first == "main" {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for (i, _) in text.match_indices("crate::") {
            // `slowlight::crate` cannot occur; skip `$crate::` of macros.
            if text[..i].ends_with('$') {
                continue;
            }
            let to: String = text[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            if to != first && !to.is_empty() {
                edges.insert((first.clone(), to));
            }
        }
    }
    edges
}

#[test]
fn modules_only_use_the_layers_below_them() {
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m).unwrap_or_else(|| panic!("module '{m}' is not in LAYERS; add it where it belongs"));
    let edges = edges();
    assert!(edges.len() > 10, "too few uses found: {edges:?}");
    let bad: Vec<_> = edges.iter().filter(|(a, b)| rank(b) >= rank(a)).collect();
    assert!(bad.is_empty(), "uses against the layer order {LAYERS:?}: {bad:?}");
}

#[test]
fn contributing_shows_the_same_order() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("CONTRIBUTING.md")).unwrap();
    let line = format!("Layers, bottom to top: {}.", LAYERS.map(|l| format!("`{l}`")).join(" < "));
    assert!(text.contains(&line), "CONTRIBUTING.md should state: {line}");
}
