//! `join` as a user the host's access rule leaves out: the test runs the real binary as
//! `nobody` (`setpriv`, so it needs root; skipped otherwise) against a socket in a group
//! directory it may not read, and checks that it is told so — not that no session runs —
//! and that `join` looks only where it is pointed (`--dir`), not in every
//! `/tmp/tomteach-*`.

use std::os::unix::fs::PermissionsExt;
use std::os::unix::net::UnixListener;
use std::path::Path;
use std::process::{Command, Output};

fn can_switch_user() -> bool {
    let root = std::fs::read_to_string("/proc/self/status")
        .unwrap_or_default()
        .lines()
        .any(|l| l.starts_with("Uid:") && l.split_whitespace().nth(1) == Some("0"));
    let setpriv = Command::new("setpriv").arg("--version").output().is_ok();
    if !(root && setpriv) {
        eprintln!("needs root and setpriv to run join as another user; skipped");
    }
    root && setpriv
}

/// `tomteach ARGS` as uid/gid 65534 with `tmp` as its temporary and runtime directory.
fn as_nobody(tmp: &Path, args: &[&str]) -> Output {
    Command::new("setpriv")
        .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
        .arg(env!("CARGO_BIN_EXE_tomteach"))
        .args(args)
        .env("TMPDIR", tmp)
        .env("XDG_RUNTIME_DIR", tmp.join("nobody-run"))
        .output()
        .unwrap()
}

fn chmod(p: &Path, mode: u32) {
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_user_outside_the_group_is_told_it_may_not_join_not_that_nothing_runs() {
    if !can_switch_user() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    chmod(tmp.path(), 0o755);
    // A host started with --group: its directory 0770, its socket 0660, group root.
    let dir = tmp.path().join("tomteach-0");
    std::fs::create_dir(&dir).unwrap();
    let socket = dir.join("paper.sock");
    let _listener = UnixListener::bind(&socket).unwrap();
    chmod(&socket, 0o660);
    chmod(&dir, 0o770);
    let d = dir.to_str().unwrap();

    let out = as_nobody(tmp.path(), &["join", "paper", "--seat", "Ana", "--dir", d]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot be read by this user") && err.contains("group root"),
        "{err}"
    );
    assert!(!err.contains("no session"), "{err}");
    let out = as_nobody(tmp.path(), &["join", "--list", "--dir", d]);
    let (list, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        list.contains(&format!("{d}: cannot be read by this user")),
        "{list}"
    );

    // The directory readable, the socket not: the session is there, and not for them.
    chmod(&dir, 0o775);
    let out = as_nobody(tmp.path(), &["join", "paper", "--seat", "Ana", "--dir", d]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a session \"paper\" is running at")
            && err.contains("this user may not join it"),
        "{err}"
    );
    let out = as_nobody(tmp.path(), &["join", "--list", "--dir", d]);
    let (list, _) = text(&out);
    assert!(
        list.contains("paper") && list.contains("a session this user may not join"),
        "{list}"
    );

    // Not pointed at it, join does not look in another user's directory at all.
    let out = as_nobody(tmp.path(), &["join", "--list"]);
    let (list, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        !list.contains("paper") && !list.contains("tomteach-0"),
        "{list}"
    );
    let out = as_nobody(tmp.path(), &["join", "paper", "--seat", "Ana"]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no session \"paper\" is running in") && err.contains("--dir"),
        "{err}"
    );
}
