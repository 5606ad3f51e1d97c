//! Where saves live: the platform data directory (`directories`) unless `--save-dir` says
//! otherwise, a fresh name per session, and `--resume latest`.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// `…/tomteach/saves` in the platform data directory (`~/.local/share` on Linux).
pub fn default_dir() -> Option<PathBuf> {
    directories::ProjectDirs::from("", "", "tomteach").map(|p| p.data_dir().join("saves"))
}

/// A save name in `dir` not yet taken: `session-<unix seconds>[-n].json`.
pub fn new_save_path(dir: &Path) -> PathBuf {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut path = dir.join(format!("session-{secs}.json"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("session-{secs}-{n}.json"));
        n += 1;
    }
    path
}

/// The most recently written save in `dir`.
pub fn latest(dir: &Path) -> Result<PathBuf, String> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| format!("--resume latest: cannot read {}: {e}", dir.display()))?;
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "json")
                && p.file_name()
                    .is_some_and(|n| !n.to_string_lossy().starts_with('.'))
        })
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .max()
        .map(|(_, p)| p)
        .ok_or_else(|| format!("--resume latest: no saves in {}", dir.display()))
}
