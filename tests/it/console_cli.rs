//! The console's flags and input files: a bad value exits 2 with a message naming the flag,
//! file or line, never a panic.

use predicates::str::contains;

use crate::util::tomteach;

#[test]
fn bad_flags_name_the_flag() {
    for (args, needle) in [
        (vec!["--condition", "tom3"], "--condition"),
        (vec!["--seats", "human,robot"], "--seats"),
        (vec!["--rationality", "0"], "--rationality"),
        (vec!["--emd-points", "0"], "--emd-points"),
        (vec!["--mode", "party"], "--mode"),
        (vec!["--rounds", "0"], "--rounds"),
        (vec!["--dims", "5", "--scenario", "table"], "--dims"),
        (vec!["--scenario", "nowhere"], "--scenario"),
        (vec!["--theme", "neon"], "--theme"),
        (vec!["--tie", "1"], "--tie: a tie band is from 0 to below 1"),
        (vec!["--tie", "x"], "--tie"),
        (
            vec!["--tie", "0.1", "--rationality", "inf"],
            "--tie: a tie band needs a finite rationality",
        ),
    ] {
        tomteach()
            .args(&args)
            .assert()
            .code(2)
            .stderr(contains(needle));
    }
}

#[test]
fn malformed_files_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let theme = dir.path().join("bad-theme.toml");
    std::fs::write(
        &theme,
        "name = \"x\"\n[query]\npositive = { fg = \"grene\" }\n",
    )
    .unwrap();
    tomteach()
        .args(["--theme", theme.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(contains("bad-theme.toml, line 3"))
        .stderr(contains("unknown colour 'grene'"));
    let scenario = dir.path().join("bad-scenario.toml");
    std::fs::write(
        &scenario,
        "name = \"k\"\n[[feature]]\nname = \"a\"\ntarget = \"high\"\n",
    )
    .unwrap();
    tomteach()
        .args(["--scenario", scenario.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(contains("bad-scenario.toml, line 4"));
}

#[test]
fn help_lists_the_console_flags_and_the_subcommand() {
    tomteach()
        .arg("--help")
        .assert()
        .success()
        .stdout(contains("--seats"))
        .stdout(contains("--theme"))
        .stdout(contains("sim"));
}
