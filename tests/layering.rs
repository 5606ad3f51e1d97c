//! The dependency rule: the numerical core, the simulation and persistence never import
//! the UI. Anything under `src/core`, `src/sim` or `src/persist` that names ratatui,
//! crossterm, the console or the player fails this test.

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

#[test]
fn core_sim_and_persist_never_name_the_ui() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    for layer in ["core", "sim", "persist"] {
        rust_files(&root.join(layer), &mut files);
        files.push(root.join(format!("{layer}.rs")));
    }
    assert!(files.len() > 4, "found only {files:?}");
    let mut offenders = Vec::new();
    for file in &files {
        let text = fs::read_to_string(file).unwrap_or_default();
        for (n, line) in text.lines().enumerate() {
            if ["ratatui", "crossterm", "crate::tui", "crate::script"]
                .iter()
                .any(|ui| line.contains(ui))
            {
                offenders.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "UI names in the model layers:\n{}",
        offenders.join("\n")
    );
}
