//! A reader that goes away (`tomteach inspect --json save.json | head`) ends every command
//! quietly, as it does any Unix tool: no panic, no backtrace, the status a shell shows for
//! a command ended by SIGPIPE (141) or success. Each kind of printer is run with its output
//! a pipe whose reading end is already closed, so the first write fails for certain.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves/v1-tom2-table.json")
}

/// A pipe nobody reads: its reading end is closed before the command starts (the stdin
/// of a `true` that has already exited, as `head` leaves it).
fn closed_pipe() -> Stdio {
    let mut reader = Command::new("true")
        .stdin(Stdio::piped())
        .spawn()
        .expect("true runs");
    let writer = reader.stdin.take().expect("its stdin");
    reader.wait().expect("true exits");
    writer.into()
}

/// Runs tomteach with stdout a closed pipe; stderr is captured.
fn stdout_closed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(closed_pipe())
        .stderr(Stdio::piped())
        .output()
        .expect("tomteach runs")
}

/// Quiet: nothing on stderr (no panic, no backtrace), and 0 or 141.
fn assert_quiet(what: &str, out: &Output) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.is_empty(),
        "{what}: a closed pipe printed on stderr:\n{stderr}"
    );
    assert!(
        matches!(out.status.code(), Some(0 | 141)),
        "{what}: status {:?}",
        out.status
    );
}

#[test]
fn inspect_ends_quietly_when_its_reader_has_gone() {
    let save = sample();
    let save = save.to_str().unwrap();
    assert_quiet(
        "inspect --json",
        &stdout_closed(&["inspect", "--json", save]),
    );
    assert_quiet("inspect", &stdout_closed(&["inspect", save]));
}

#[test]
fn export_to_standard_output_ends_quietly_when_its_reader_has_gone() {
    let save = sample();
    let out = stdout_closed(&["export", save.to_str().unwrap(), "--csv", "-"]);
    assert_quiet("export --csv -", &out);
}

#[test]
fn help_and_version_end_quietly_when_their_reader_has_gone() {
    for args in [
        &["--help"][..],
        &["--version"],
        &["sim", "--help"],
        &["host", "--help"],
    ] {
        assert_quiet(&args.join(" "), &stdout_closed(args));
    }
}

#[test]
fn join_list_ends_quietly_when_its_reader_has_gone() {
    // With no session running it prints nothing: still no panic, and success.
    let runtime = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args(["join", "--list"])
        .env("XDG_RUNTIME_DIR", runtime.path())
        .stdout(closed_pipe())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_quiet("join --list", &out);
}

#[test]
fn messages_on_a_closed_stderr_end_quietly() {
    // `tomteach sim … 2>&1 | head`: the sweep reports on stderr. A panic would exit 101.
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args([
            "sim",
            "fig2a",
            "--trials",
            "1",
            "--dims",
            "3",
            "--particles",
            "60",
            "--rounds",
            "2",
            "--emd-points",
            "20",
            "--out",
        ])
        .arg(dir.path())
        .stdout(Stdio::null())
        .stderr(closed_pipe())
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 141)),
        "sim with a closed stderr: {:?}",
        out.status
    );
    // An error message on a closed stderr: no panic either.
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args(["inspect", "/no/such/save.json"])
        .stdout(Stdio::null())
        .stderr(closed_pipe())
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(2 | 141)),
        "an error on a closed stderr: {:?}",
        out.status
    );
}
