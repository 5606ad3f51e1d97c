//! Where saves live: the platform data directory (`directories`) unless `--save-dir` says
//! otherwise, a fresh name per session, and `--resume latest`.

use std::fs::OpenOptions;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// `…/tomteach/saves` in the platform data directory (`~/.local/share` on Linux).
pub fn default_dir() -> Option<PathBuf> {
    directories::ProjectDirs::from("", "", "tomteach").map(|p| p.data_dir().join("saves"))
}

/// A fresh save name in `dir`, claimed: `session-<unix seconds>[-n].json`, created empty
/// with `create_new` so two sessions started in the same second (two consoles, a restart)
/// never share a save, whatever the race. Creates `dir` if needed; if the directory cannot
/// be written, the first name is returned unclaimed and opening the save reports why.
pub fn new_save_path(dir: &Path) -> PathBuf {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    claim(dir, &format!("session-{secs}"))
}

/// Claims `<stem>.json`, or `<stem>-2.json`, `<stem>-3.json`, … if taken.
fn claim(dir: &Path, stem: &str) -> PathBuf {
    let _ = std::fs::create_dir_all(dir);
    let first = dir.join(format!("{stem}.json"));
    let mut path = first.clone();
    for n in 2.. {
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(_) => return path,
            Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                path = dir.join(format!("{stem}-{n}.json"));
            }
            Err(_) => return first,
        }
    }
    unreachable!("some suffix is free")
}

/// Removes a claimed save that was never written (the session did not start).
pub fn release(path: &Path) {
    if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
        let _ = std::fs::remove_file(path);
    }
}

/// Why `--resume latest` found no save; the message names the directory.
#[derive(Debug, thiserror::Error)]
pub enum LatestError {
    #[error("--resume latest: cannot read {}: {source}", dir.display())]
    Unreadable {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("--resume latest: no saves in {}", dir.display())]
    NoSaves { dir: PathBuf },
}

/// The most recently written save in `dir`.
pub fn latest(dir: &Path) -> Result<PathBuf, LatestError> {
    let entries = std::fs::read_dir(dir).map_err(|source| LatestError::Unreadable {
        dir: dir.to_path_buf(),
        source,
    })?;
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "json")
                && std::fs::metadata(p).is_ok_and(|m| m.len() > 0)
                && p.file_name()
                    .is_some_and(|n| !n.to_string_lossy().starts_with('.'))
        })
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .max()
        .map(|(_, p)| p)
        .ok_or_else(|| LatestError::NoSaves {
            dir: dir.to_path_buf(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sessions_started_in_the_same_second_get_their_own_saves() {
        let dir = tempfile::tempdir().unwrap();
        let a = claim(dir.path(), "session-100");
        let b = claim(dir.path(), "session-100");
        assert_eq!(a, dir.path().join("session-100.json"));
        assert_eq!(b, dir.path().join("session-100-2.json"));
        // Racing threads: every claim is a different file, and each exists.
        let paths: Vec<PathBuf> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..8)
                .map(|_| s.spawn(|| new_save_path(dir.path())))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let distinct: std::collections::BTreeSet<_> = paths.iter().collect();
        assert_eq!(distinct.len(), 8, "{paths:?}");
        assert!(paths.iter().all(|p| p.exists()));
        // A claim never written is released; `latest` skips claimed, unwritten files.
        std::fs::write(&a, "{}").unwrap();
        assert_eq!(latest(dir.path()).unwrap(), a);
        release(&b);
        assert!(!b.exists());
        release(&a);
        assert!(a.exists(), "a written save is kept");
    }

    #[test]
    fn latest_tells_an_empty_directory_from_an_unreadable_one() {
        let dir = tempfile::tempdir().unwrap();
        // Only claimed, unwritten and hidden files: no save.
        claim(dir.path(), "session-1");
        std::fs::write(dir.path().join(".hidden.json"), "{}").unwrap();
        let e = latest(dir.path()).unwrap_err();
        assert!(
            matches!(&e, LatestError::NoSaves { dir: named } if named == dir.path()),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!("--resume latest: no saves in {}", dir.path().display())
        );
        let missing = dir.path().join("nowhere");
        match latest(&missing) {
            Err(LatestError::Unreadable { dir, source }) => {
                assert_eq!(dir, missing);
                assert_eq!(source.kind(), ErrorKind::NotFound);
            }
            other => panic!("{other:?}"),
        }
    }
}
