//! Where a host listens: `NAME.sock` in the runtime directory (`directories`' runtime dir,
//! else a private `/tmp/tomteach-UID/`), the directory 0700 and the socket 0600 — or, with
//! `--group`, 0770/0660 and that group, in `/tmp/tomteach-UID/` (the runtime dir is private
//! to its user). No TCP. A socket left by a host that died is detected (nobody answers it)
//! and replaced; a live one of the same name is refused.

use std::fs;
use std::io;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::access::Access;

#[derive(Debug, Error)]
pub enum SocketError {
    #[error(
        "session name \"{0}\": use 1 to 64 letters, digits, '.', '_' or '-', not starting with '.'"
    )]
    Name(String),
    #[error("{}: {what}: {source}", path.display())]
    Io {
        path: PathBuf,
        what: &'static str,
        source: io::Error,
    },
    #[error("{}: belongs to uid {owner}, not to this user (uid {me}); refusing to use it", path.display())]
    NotOurs { path: PathBuf, owner: u32, me: u32 },
    #[error("a host is already running at {} (choose another --name, or join it)", path.display())]
    Live { path: PathBuf },
}

fn io_err<'a>(path: &'a Path, what: &'static str) -> impl FnOnce(io::Error) -> SocketError + 'a {
    move |source| SocketError::Io {
        path: path.to_path_buf(),
        what,
        source,
    }
}

/// The directory this user's sockets go in: `$XDG_RUNTIME_DIR/tomteach` where the platform
/// has a runtime directory and no group must reach it, else `/tmp/tomteach-UID`.
pub fn default_dir(group: bool) -> PathBuf {
    let runtime = directories::ProjectDirs::from("", "", "tomteach")
        .and_then(|p| p.runtime_dir().map(Path::to_path_buf));
    match runtime {
        Some(dir) if !group => dir,
        _ => private_tmp_dir(rustix::process::geteuid().as_raw()),
    }
}

/// `/tmp/tomteach-UID`.
pub fn private_tmp_dir(uid: u32) -> PathBuf {
    std::env::temp_dir().join(format!("tomteach-{uid}"))
}

/// The directories `join` looks in: this user's own (the runtime directory, and
/// `/tmp/tomteach-UID` where its own `--group` hosts listen), then `dir` — another user's
/// group directory it was pointed at (`--dir`). Never every `/tmp/tomteach-*`: another
/// user's directory is looked in only when asked for.
pub fn join_dirs(dir: Option<&Path>) -> Vec<PathBuf> {
    let mut dirs = vec![default_dir(false), default_dir(true)];
    dirs.extend(dir.map(Path::to_path_buf));
    dirs.dedup();
    dirs
}

/// What `join` found in the directories it looked in.
#[derive(Debug, Default, PartialEq)]
pub struct Found {
    /// Sessions that answer: (name, socket).
    pub running: Vec<(String, PathBuf)>,
    /// Sessions this user may not connect to (the socket's mode): (name, socket).
    pub denied: Vec<(String, PathBuf)>,
    /// Directories this user cannot read, and why.
    pub unreadable: Vec<(PathBuf, String)>,
}

/// What `join` finds in `dirs`: the sessions that answer, the ones this user may not
/// join, and the directories it cannot read (a directory that does not exist is none of
/// these). A socket nobody answers (a host that died) is left out.
pub fn discover(dirs: &[PathBuf]) -> Found {
    let mut found = Found::default();
    for dir in dirs {
        if let Err(e) = fs::read_dir(dir) {
            if e.kind() != io::ErrorKind::NotFound {
                found.unreadable.push((dir.clone(), e.to_string()));
            }
            continue;
        }
        for (name, path) in sockets_in(dir) {
            match UnixStream::connect(&path) {
                Ok(_) => found.running.push((name, path)),
                Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
                    found.denied.push((name, path))
                }
                Err(_) => {}
            }
        }
    }
    found
}

/// Who a runtime directory belongs to: its uid, and its group's name (from `/etc/group`,
/// else its number). Shown as the note that tells a user why they may not join.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Owner {
    pub uid: u32,
    pub group: String,
}

impl std::fmt::Display for Owner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Owner { uid, group } = self;
        write!(
            f,
            " (it belongs to uid {uid} and group {group}: only the members of {group} may join its sessions)"
        )
    }
}

/// Who owns `dir` (`None` when it cannot be read).
pub fn owner_of(dir: &Path) -> Option<Owner> {
    let meta = fs::metadata(dir).ok()?;
    let group = std::fs::read_to_string("/etc/group")
        .ok()
        .and_then(|t| super::access::group_name(&t, meta.gid()))
        .unwrap_or_else(|| meta.gid().to_string());
    Some(Owner {
        uid: meta.uid(),
        group,
    })
}

/// Why this user may not join what is in `dir`: who it belongs to, and the group that
/// may (from `/etc/group`, when it can be read); empty when `dir` cannot be read.
pub fn not_for_this_user(dir: &Path) -> String {
    owner_of(dir).map_or_else(String::new, |o| o.to_string())
}

/// [`Owner`]'s note, or nothing.
fn note(owner: &Option<Owner>) -> String {
    owner.as_ref().map_or_else(String::new, Owner::to_string)
}

/// A session `join` cannot reach by its name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FindError {
    /// It runs, but this user may not connect to its socket.
    #[error("a session \"{name}\" is running at {}, but this user may not join it{}", path.display(), note(owner))]
    Denied {
        name: String,
        path: PathBuf,
        owner: Option<Owner>,
    },
    /// A directory it may be in cannot be read by this user.
    #[error("{} cannot be read by this user, so session \"{name}\" cannot be joined from it{}", dir.display(), note(owner))]
    Unreadable {
        name: String,
        dir: PathBuf,
        owner: Option<Owner>,
    },
    /// It runs in none of `looked`.
    #[error(
        "no session \"{name}\" is running in {} (tomteach join --list; a host another user started with --group listens in /tmp/tomteach-UID: join with --dir /tmp/tomteach-UID)",
        looked.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(" or ")
    )]
    NotRunning { name: String, looked: Vec<PathBuf> },
}

/// The socket of session `name` among what was found in `dirs`, or what to tell the
/// user: that it exists but this user may not join it, that a directory cannot be read, or
/// that no such session runs where `join` looked.
pub fn find_session(found: &Found, dirs: &[PathBuf], name: &str) -> Result<PathBuf, FindError> {
    if let Some((_, p)) = found.running.iter().find(|(n, _)| n == name) {
        return Ok(p.clone());
    }
    if let Some((_, p)) = found.denied.iter().find(|(n, _)| n == name) {
        return Err(FindError::Denied {
            name: name.to_string(),
            path: p.clone(),
            owner: p.parent().and_then(owner_of),
        });
    }
    // A directory that cannot be listed may still be passed through to a socket in it.
    for (dir, _) in &found.unreadable {
        let Ok(path) = socket_path(dir, name) else {
            continue;
        };
        match UnixStream::connect(&path) {
            Ok(_) => return Ok(path),
            Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
                return Err(FindError::Unreadable {
                    name: name.to_string(),
                    dir: dir.clone(),
                    owner: owner_of(dir),
                })
            }
            Err(_) => {}
        }
    }
    Err(FindError::NotRunning {
        name: name.to_string(),
        looked: dirs.to_vec(),
    })
}

/// Checks a session name (it becomes a file name).
pub fn check_name(name: &str) -> Result<(), SocketError> {
    let ok = (1..=64).contains(&name.len())
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    if ok {
        Ok(())
    } else {
        Err(SocketError::Name(name.to_string()))
    }
}

/// `DIR/NAME.sock`.
pub fn socket_path(dir: &Path, name: &str) -> Result<PathBuf, SocketError> {
    check_name(name)?;
    Ok(dir.join(format!("{name}.sock")))
}

/// The session sockets in `dir`, by name.
pub fn sockets_in(dir: &Path) -> Vec<(String, PathBuf)> {
    let mut out: Vec<(String, PathBuf)> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let path = e.path();
            let name = path
                .file_name()?
                .to_str()?
                .strip_suffix(".sock")?
                .to_string();
            Some((name, path))
        })
        .collect();
    out.sort();
    out
}

/// Creates `dir` (and its parents) if needed and gives it the access's mode and group. A
/// directory that belongs to another user is refused (someone may have made it first).
fn prepare_dir(dir: &Path, access: &Access) -> Result<(), SocketError> {
    fs::create_dir_all(dir).map_err(io_err(dir, "cannot create the socket directory"))?;
    let meta = fs::metadata(dir).map_err(io_err(dir, "cannot read the socket directory"))?;
    if meta.uid() != access.owner {
        return Err(SocketError::NotOurs {
            path: dir.to_path_buf(),
            owner: meta.uid(),
            me: access.owner,
        });
    }
    fs::set_permissions(dir, fs::Permissions::from_mode(access.dir_mode()))
        .map_err(io_err(dir, "cannot set the socket directory's mode"))?;
    if let Some(g) = access.group {
        std::os::unix::fs::chown(dir, None, Some(g))
            .map_err(io_err(dir, "cannot give the socket directory to the group"))?;
    }
    Ok(())
}

/// A bound socket; its file is removed when it is dropped.
#[derive(Debug)]
pub struct Listening {
    pub listener: UnixListener,
    pub path: PathBuf,
    /// The socket file's inode, so a later host's socket of the same name is never removed.
    ino: u64,
}

impl Listening {
    /// Binds `path` with `access`'s modes: its directory is prepared first, a stale socket
    /// there is replaced and a live one refused.
    pub fn bind(path: &Path, access: &Access) -> Result<Self, SocketError> {
        let dir = path.parent().unwrap_or(Path::new("."));
        prepare_dir(dir, access)?;
        if fs::symlink_metadata(path).is_ok() {
            if UnixStream::connect(path).is_ok() {
                return Err(SocketError::Live {
                    path: path.to_path_buf(),
                });
            }
            fs::remove_file(path).map_err(io_err(path, "cannot remove the stale socket"))?;
        }
        let listener = UnixListener::bind(path).map_err(io_err(path, "cannot listen"))?;
        fs::set_permissions(path, fs::Permissions::from_mode(access.socket_mode()))
            .map_err(io_err(path, "cannot set the socket's mode"))?;
        if let Some(g) = access.group {
            std::os::unix::fs::chown(path, None, Some(g))
                .map_err(io_err(path, "cannot give the socket to the group"))?;
        }
        let ino = fs::metadata(path)
            .map_err(io_err(path, "cannot read the socket"))?
            .ino();
        Ok(Listening {
            listener,
            path: path.to_path_buf(),
            ino,
        })
    }
}

impl Drop for Listening {
    fn drop(&mut self) {
        if fs::metadata(&self.path).is_ok_and(|m| m.ino() == self.ino) {
            let _ = fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::access::peer_of;

    #[test]
    fn names_become_file_names_only_when_plain() {
        for ok in ["pilot-3", "a", "Study_2.b"] {
            assert!(check_name(ok).is_ok(), "{ok}");
        }
        for bad in ["", ".hidden", "a/b", "../x", "sp ace", &"x".repeat(65)] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_socket_is_private_stale_ones_are_replaced_and_live_ones_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let path = socket_path(&dir, "pilot").unwrap();
        let access = Access::owner_only();
        let first = Listening::bind(&path, &access).unwrap();
        let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&dir), 0o700);
        assert_eq!(mode(&path), 0o600);
        assert!(matches!(
            Listening::bind(&path, &access),
            Err(SocketError::Live { .. })
        ));
        // The peer's credentials are this process's own.
        let client = UnixStream::connect(&path).unwrap();
        let (server, _) = first.listener.accept().unwrap();
        let peer = peer_of(&server).unwrap();
        assert!(access.admits(&peer));
        assert_eq!(peer.pid, Some(std::process::id()));
        drop((client, server));
        // A host that died leaves its socket behind: nobody answers, so it is replaced.
        let stale = UnixListener::bind(dir.join("stale.sock")).unwrap();
        drop(stale);
        assert!(dir.join("stale.sock").exists());
        let again = Listening::bind(&dir.join("stale.sock"), &access).unwrap();
        assert_eq!(sockets_in(&dir).len(), 2);
        drop(again);
        drop(first);
        assert!(sockets_in(&dir).is_empty(), "a host removes its socket");
    }

    #[test]
    fn with_a_group_the_modes_open_to_it() {
        let tmp = tempfile::tempdir().unwrap();
        let gid = fs::metadata(tmp.path()).unwrap().gid();
        let access = Access {
            group: Some(gid),
            ..Access::owner_only()
        };
        let path = tmp.path().join("g").join("s.sock");
        let l = Listening::bind(&path, &access).unwrap();
        let meta = |p: &Path| fs::metadata(p).unwrap();
        assert_eq!(
            meta(path.parent().unwrap()).permissions().mode() & 0o777,
            0o770
        );
        assert_eq!(meta(&path).permissions().mode() & 0o777, 0o660);
        assert_eq!(meta(&path).gid(), gid);
        drop(l);
    }

    #[test]
    fn a_session_not_found_says_where_join_looked_and_one_denied_where_it_runs() {
        let tmp = tempfile::tempdir().unwrap();
        let dirs = vec![tmp.path().join("a"), tmp.path().join("b")];
        let found = Found {
            running: vec![("pilot".into(), tmp.path().join("a/pilot.sock"))],
            denied: vec![("paper".into(), tmp.path().join("pilot.sock"))],
            unreadable: Vec::new(),
        };
        assert_eq!(
            find_session(&found, &dirs, "pilot").unwrap(),
            tmp.path().join("a/pilot.sock")
        );
        let e = find_session(&found, &dirs, "other").unwrap_err();
        assert_eq!(
            e,
            FindError::NotRunning {
                name: "other".into(),
                looked: dirs.clone()
            }
        );
        assert!(
            e.to_string().starts_with(&format!(
                "no session \"other\" is running in {} or {} (tomteach join --list;",
                dirs[0].display(),
                dirs[1].display()
            )),
            "{e}"
        );
        // The socket's directory is this user's own: its owner is named.
        let e = find_session(&found, &dirs, "paper").unwrap_err();
        let FindError::Denied { path, owner, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(path, &tmp.path().join("pilot.sock"));
        assert_eq!(
            owner.as_ref().map(|o| o.uid),
            Some(rustix::process::getuid().as_raw())
        );
        assert!(
            e.to_string()
                .contains("but this user may not join it (it belongs to uid"),
            "{e}"
        );
    }
}
