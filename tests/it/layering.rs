//! The dependency rule: `core → sim → persist → live → tui → script → cli`. A layer names only
//! the layers before it: the numerical core never imports the simulation, the simulation
//! never imports persistence, and nothing below the console imports `tui` or `script`;
//! the core, the simulation, persistence and the live layer never name a UI crate
//! (ratatui, crossterm).
//!
//! And no source file imports one that imports it back, directly or through others (`use`
//! items and inline `crate::`/`super::` paths outside test modules; `mod` declarations are
//! not imports).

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
const LAYERS: [&str; 7] = ["core", "sim", "persist", "live", "tui", "script", "cli"];

/// The names a file of `layer` must not use: every later layer's module path, and the UI
/// crates below the console.
fn forbidden(layer: &str) -> Vec<String> {
    let at = LAYERS.iter().position(|l| *l == layer).expect("a layer");
    let mut names: Vec<String> = LAYERS[at + 1..]
        .iter()
        .flat_map(|l| [format!("crate::{l}"), format!("tomteach::{l}")])
        .collect();
    if at < 4 {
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
    assert_eq!(offences("persist", "use crate::live::socket;").len(), 1);
    assert_eq!(offences("live", "use crate::tui::App;").len(), 1);
    assert_eq!(offences("live", "use ratatui::Frame;").len(), 1);
    // Earlier layers are allowed.
    assert!(offences("sim", "use crate::core::belief::Belief;").is_empty());
    assert!(offences("persist", "use crate::sim::Session;").is_empty());
    assert!(offences("live", "use crate::persist::store;").is_empty());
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

/// A source file's module path (`src/tui/app.rs` is `tui::app`; `lib.rs` and `main.rs` the
/// crate root).
fn module_of(root: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts == ["lib"] || parts == ["main"] {
        Vec::new()
    } else {
        parts
    }
}

/// The paths of a `use` tree (`a::{b, c::{d, self}}` gives `a::b`, `a::c::d`, `a::c`).
fn expand_use(tree: &str) -> Vec<Vec<String>> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap_or("");
        return vec![path
            .split("::")
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()];
    };
    let prefix: Vec<String> = tree[..open]
        .split("::")
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    let close = tree.rfind('}').filter(|&c| c > open).unwrap_or(tree.len());
    let inner = &tree[open + 1..close];
    let (mut items, mut depth, mut current) = (Vec::new(), 0, String::new());
    for ch in inner.chars() {
        match ch {
            ',' if depth == 0 => items.push(std::mem::take(&mut current)),
            '{' => (depth += 1, current.push(ch)).1,
            '}' => (depth -= 1, current.push(ch)).1,
            _ => current.push(ch),
        }
    }
    items.push(current);
    let mut out = Vec::new();
    for item in items.iter().filter(|i| !i.trim().is_empty()) {
        for sub in expand_use(item) {
            let mut p = prefix.clone();
            p.extend(sub.into_iter().filter(|s| s != "self"));
            out.push(p);
        }
    }
    out
}

/// `(start, end, name)` of each inline `mod name { … }` block.
fn inline_modules(text: &str) -> Vec<(usize, usize, String)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = text[at..].find("mod ").map(|i| i + at) {
        at = i + 4;
        let rest = &text[at..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let after = rest[name.len()..].trim_start();
        if name.is_empty()
            || !after.starts_with('{')
            || (i > 0 && bytes[i - 1].is_ascii_alphanumeric())
        {
            continue;
        }
        let start = at + name.len() + (rest[name.len()..].len() - after.len()) + 1;
        let (mut depth, mut end) = (1, start);
        for (k, ch) in text[start..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                end = start + k;
                break;
            }
        }
        out.push((start, end, name));
    }
    out
}

#[test]
fn no_source_file_imports_one_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    files.sort();
    let modules: Vec<Vec<String>> = files.iter().map(|f| module_of(&root, f)).collect();
    let file_of = |path: &[String]| -> Option<usize> {
        (1..=path.len())
            .rev()
            .find_map(|n| modules.iter().position(|m| m.as_slice() == &path[..n]))
    };
    let mut imports = vec![std::collections::BTreeSet::new(); files.len()];
    for (i, file) in files.iter().enumerate() {
        if modules[i].is_empty() {
            continue;
        }
        let text = fs::read_to_string(file).unwrap();
        let text = text.split("#[cfg(test)]").next().unwrap_or("");
        let text: String = text
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n");
        let blocks = inline_modules(&text);
        let scope = |pos: usize| -> Vec<String> {
            let mut m = modules[i].clone();
            m.extend(
                blocks
                    .iter()
                    .filter(|(a, b, _)| *a <= pos && pos < *b)
                    .map(|(_, _, n)| n.clone()),
            );
            m
        };
        let absolute = |me: Vec<String>, path: Vec<String>| -> Option<Vec<String>> {
            let first = path.first()?.as_str();
            let (mut base, mut rest) = match first {
                "crate" => (Vec::new(), path[1..].to_vec()),
                "self" => (me, path[1..].to_vec()),
                "super" => (me, path),
                _ => {
                    let mut child = me.clone();
                    child.push(first.to_string());
                    modules.contains(&child).then_some((me, path))?
                }
            };
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest.remove(0);
            }
            base.extend(rest);
            Some(base)
        };
        let mut found = |me: Vec<String>, path: Vec<String>| {
            if let Some(j) = absolute(me, path).and_then(|p| file_of(&p)) {
                if j != i {
                    imports[i].insert(j);
                }
            }
        };
        let mut at = 0;
        while let Some(k) = text[at..].find("use ").map(|k| k + at) {
            at = k + 4;
            // Only a `use` item: the first word of its line, after any `pub(…)`.
            let line = &text[text[..k].rfind('\n').map_or(0, |n| n + 1)..k];
            let line = line.trim_start();
            if !(line.is_empty() || line.starts_with("pub") && line.ends_with(' ')) {
                continue;
            }
            let Some(end) = text[at..].find(';') else {
                break;
            };
            for path in expand_use(&text[at..at + end]) {
                found(scope(k), path);
            }
        }
        for word in ["crate::", "super::"] {
            let mut at = 0;
            while let Some(k) = text[at..].find(word).map(|k| k + at) {
                at = k + word.len();
                if text[..k]
                    .chars()
                    .last()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':')
                {
                    continue;
                }
                let path: Vec<String> = text[k..]
                    .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .next()
                    .unwrap_or("")
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect();
                found(scope(k), path);
            }
        }
    }
    // A file is in a cycle if it can reach itself.
    let mut cycles = Vec::new();
    for start in 0..files.len() {
        let mut seen = vec![false; files.len()];
        let mut stack: Vec<usize> = imports[start].iter().copied().collect();
        while let Some(f) = stack.pop() {
            if f == start {
                cycles.push(
                    files[start]
                        .strip_prefix(&root)
                        .unwrap()
                        .display()
                        .to_string(),
                );
                break;
            }
            if !std::mem::replace(&mut seen[f], true) {
                stack.extend(imports[f].iter().copied());
            }
        }
    }
    assert!(
        imports.iter().map(|s| s.len()).sum::<usize>() > 100,
        "the imports were not found"
    );
    assert!(cycles.is_empty(), "files in an import cycle: {cycles:?}");
}

/// No source file, its test module included, is over 800 lines: in `src/`, `tests/` and
/// `benches/`.
#[test]
fn no_source_file_is_over_800_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "the source files were not found");
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = fs::read_to_string(f).ok()?.lines().count();
            (lines > 800).then(|| format!("{} ({lines})", f.strip_prefix(root).unwrap().display()))
        })
        .collect();
    assert!(long.is_empty(), "files over 800 lines: {long:?}");
}
