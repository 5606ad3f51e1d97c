//! The dependency rule: `core → sim → persist → tui → script → cli`. A layer names only
//! the layers before it: the numerical core never imports the simulation, the simulation
//! never imports persistence, and nothing below the console imports `tui` or `script`;
//! the core, the simulation and persistence never name a UI crate (ratatui, crossterm).

use std::fs;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The layers in dependency order.
const LAYERS: [&str; 6] = ["core", "sim", "persist", "tui", "script", "cli"];

/// The names a file of `layer` must not use: every later layer's module path, and the UI
/// crates below the console.
fn forbidden(layer: &str) -> Vec<String> {
    let at = LAYERS.iter().position(|l| *l == layer).expect("a layer");
    let mut names: Vec<String> = LAYERS[at + 1..]
        .iter()
        .flat_map(|l| [format!("crate::{l}"), format!("tomteach::{l}")])
        .collect();
    if at < 3 {
        names.extend(["ratatui".to_string(), "crossterm".to_string()]);
    }
    names
}

/// The lines of `text` that break `layer`'s rule (comments are code too: a doc link to a
/// later layer is a dependency of the docs).
fn offences(layer: &str, text: &str) -> Vec<(usize, String)> {
    let names = forbidden(layer);
    text.lines()
        .enumerate()
        .filter(|(_, line)| names.iter().any(|n| line.contains(n.as_str())))
        .map(|(n, line)| (n + 1, line.trim().to_string()))
        .collect()
}

#[test]
fn the_rule_catches_each_kind_of_breach() {
    assert_eq!(offences("core", "use crate::sim::Session;").len(), 1);
    assert_eq!(offences("core", "use crate::persist::save;").len(), 1);
    assert_eq!(offences("sim", "use crate::persist::save::load;").len(), 1);
    assert_eq!(offences("persist", "crate::tui::App").len(), 1);
    assert_eq!(offences("persist", "use crate::script::parse;").len(), 1);
    assert_eq!(offences("sim", "use ratatui::Frame;").len(), 1);
    assert_eq!(offences("tui", "use crate::script::run;").len(), 1);
    // Earlier layers are allowed.
    assert!(offences("sim", "use crate::core::belief::Belief;").is_empty());
    assert!(offences("persist", "use crate::sim::Session;").is_empty());
    assert!(offences("tui", "use ratatui::Frame; use crate::persist::save;").is_empty());
}

#[test]
fn each_layer_names_only_the_layers_before_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut checked = 0;
    let mut breaches = Vec::new();
    for layer in LAYERS {
        let mut files = Vec::new();
        rust_files(&root.join(layer), &mut files);
        files.push(root.join(format!("{layer}.rs")));
        for file in &files {
            let Ok(text) = fs::read_to_string(file) else {
                continue;
            };
            checked += 1;
            for (n, line) in offences(layer, &text) {
                breaches.push(format!("{}:{n}: {line}", file.display()));
            }
        }
    }
    assert!(checked > 30, "found only {checked} files");
    assert!(
        breaches.is_empty(),
        "a layer names a later one:\n{}",
        breaches.join("\n")
    );
}
