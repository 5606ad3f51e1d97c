//! Bad input through the binary: each refusal exits 2 with a message naming the flag, file
//! or line, before any terminal is touched (so these run without a tty); and what `--resume`
//! does with a file it did not write and with flags it ignores.

use std::path::{Path, PathBuf};

use predicates::prelude::PredicateBooleanExt;
use predicates::str::{contains, is_match};

use crate::util::tomteach;

/// Runs `args` and asserts exit 2 with exactly `message` on stderr.
fn refused(args: &[&str], message: &str) {
    let out = tomteach().args(args).assert().code(2).get_output().clone();
    assert_eq!(String::from_utf8_lossy(&out.stderr), message, "{args:?}");
    assert!(out.stdout.is_empty(), "{args:?}");
}

fn quit_script(dir: &Path) -> String {
    let path = dir.join("quit.script");
    std::fs::write(&path, "quit\n").unwrap();
    path.display().to_string()
}

#[test]
fn too_few_particles_are_refused_with_the_minimum() {
    let dir = tempfile::tempdir().unwrap();
    let script = quit_script(dir.path());
    refused(
        &["--particles", "1"],
        "tomteach: error: --particles: at least 10·d = 70 particles are needed for d = 7 (got 1)\n",
    );
    refused(
        &["play", &script, "--particles", "1"],
        "tomteach: error: --particles: at least 10·d = 70 particles are needed for d = 7 (got 1)\n",
    );
    refused(
        &["--dims", "20", "--particles", "199"],
        "tomteach: error: --particles: at least 10·d = 200 particles are needed for d = 20 (got 199)\n",
    );
    let out = dir.path().join("out");
    refused(
        &[
            "sim",
            "fig2a",
            "--dims",
            "4,8",
            "--particles",
            "40,79",
            "--out",
            out.to_str().unwrap(),
        ],
        "tomteach: error: --particles: at least 10·d = 80 particles are needed for d = 8 (got 79)\n",
    );
    assert!(!out.exists());
    // The minimum itself is fine.
    tomteach()
        .args(["play", &script, "--particles", "70", "--emd-points", "20"])
        .assert()
        .success();
}

#[test]
fn negative_numbers_name_the_flag_and_what_it_expects() {
    let dir = tempfile::tempdir().unwrap();
    let script = quit_script(dir.path());
    refused(
        &["--rounds", "-3"],
        "error: --rounds expects a whole number ≥ 1, got -3\n",
    );
    refused(
        &["--budget", "-1"],
        "error: --budget expects a whole number from 0 to 64, got -1\n",
    );
    refused(
        &["play", &script, "--rounds", "-3"],
        "error: --rounds expects a whole number ≥ 1, got -3\n",
    );
    refused(
        &["--turns-per-seat", "two"],
        "error: --turns-per-seat expects a whole number from 1 to 10000, got two\n",
    );
    refused(
        &["--seed", "-1"],
        "error: --seed expects a whole number ≥ 0, got -1\n",
    );
    refused(
        &["--particles", "-5"],
        "error: --particles expects a whole number ≥ 10·d, got -5\n",
    );
    refused(
        &["sim", "fig2a", "--rounds", "-3", "--out", "x"],
        "error: --rounds expects a whole number ≥ 1, got -3\n",
    );
    refused(
        &["sim", "fig2b", "--budgets", "0,-1", "--out", "x"],
        "error: --budgets expects a whole number from 0 to 64, got -1\n",
    );
    // In range but invalid: the settings' own check names the flag.
    refused(
        &["--rounds", "0"],
        "tomteach: error: --rounds: rounds must be at least 1 (got 0)\n",
    );
}

fn scenario_file(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("kitchen.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"kitchen\"\n[[feature]]\nname = \"kettle near sink\"\n[[feature]]\nname = \"clear counter\"\n{body}"
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_scenario_default_is_blamed_on_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario_file(dir.path(), "[defaults]\ncondition = \"evr\"\nrounds = 0\n");
    let p = path.display();
    refused(
        &["--scenario", path.to_str().unwrap()],
        &format!(
            "tomteach: error: scenario file {p}, line 8: [defaults] rounds must be at least 1 (got 0)\n"
        ),
    );
    let path = scenario_file(dir.path(), "[defaults]\nparticles = 5\n");
    refused(
        &["--scenario", path.to_str().unwrap()],
        &format!(
            "tomteach: error: scenario file {p}, line 7: [defaults] particles must be at least 10·d = 20 (d = 2 features) (got 5)\n"
        ),
    );
    let path = scenario_file(dir.path(), "[[feature]]\nname = \"Kettle near sink\"\n");
    refused(
        &["--scenario", path.to_str().unwrap()],
        &format!(
            "tomteach: error: scenario file {p}, line 7: feature name 'Kettle near sink' is used twice (first at line 3); feature names must differ\n"
        ),
    );
}

#[test]
fn a_keys_file_that_binds_a_key_twice_or_strands_an_action_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("keys.toml");
    let k = keys.display();
    std::fs::write(&keys, "prefer-a = [\"b\"]\n").unwrap();
    refused(
        &["--keys", keys.to_str().unwrap()],
        &format!("tomteach: error: keys file {k}, line 1: key 'b' is bound to both prefer-a and prefer-b (a key can do one thing)\n"),
    );
    std::fs::write(&keys, "# the answers\nprefer-a = [\"y\"]\ncompose = []\n").unwrap();
    refused(
        &["--keys", keys.to_str().unwrap()],
        &format!(
            "tomteach: error: keys file {k}, line 3: compose has no key left (give it at least one)\n"
        ),
    );
}

#[test]
fn settings_beyond_the_machines_memory_are_refused_up_front() {
    if !Path::new("/proc/meminfo").exists() {
        return; // No memory figure to compare with: no check.
    }
    let dir = tempfile::tempdir().unwrap();
    let script = quit_script(dir.path());
    let expected = |need: &str, whose: &str| {
        is_match(format!(
            "^tomteach: error: --particles 500000 with --emd-points full{whose} asks for about {need} GB of memory, but this machine has [0-9]+\\.[0-9] GB available \\(of [0-9]+\\.[0-9] GB\\)\n$"
        ))
        .unwrap()
    };
    // 500 000 particles: 1 TB of f32 costs (at 50 000, 10 GB, which some machines have).
    for args in [
        vec!["--emd-points", "full", "--particles", "500000"],
        vec![
            "play",
            &script,
            "--emd-points",
            "full",
            "--particles",
            "500000",
        ],
    ] {
        tomteach()
            .args(&args)
            .assert()
            .code(2)
            .stderr(expected("1000.4", ""));
    }
    let out = dir.path().join("out");
    tomteach()
        .args(["sim", "fig2c", "--dims", "4", "--particles", "500000"])
        .args(["--emd-points", "full", "--jobs", "2", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(expected("2000.6", ", 2 runs at once \\(--jobs\\),"));
    assert!(!out.exists());
}

fn sample_save() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves/v1-tom2-table.json")
}

fn saves_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == "json"));
    v.sort();
    v
}

#[test]
fn resuming_a_file_outside_the_save_directory_continues_into_a_new_save() {
    let dir = tempfile::tempdir().unwrap();
    let sample = sample_save();
    let bytes = std::fs::read(&sample).unwrap();
    let mtime = std::fs::metadata(&sample).unwrap().modified().unwrap();
    let saves = dir.path().join("saves");
    let script = dir.path().join("teach.script");
    std::fs::write(
        &script,
        "expect-round 7\nkey Enter\nkey a\nexpect-round 8\n",
    )
    .unwrap();
    tomteach()
        .arg("play")
        .arg(&script)
        .arg("--resume")
        .arg(&sample)
        .arg("--save-dir")
        .arg(&saves)
        .assert()
        .success()
        .stderr(contains("is outside the save directory"));
    assert_eq!(std::fs::read(&sample).unwrap(), bytes, "the sample changed");
    assert_eq!(
        std::fs::metadata(&sample).unwrap().modified().unwrap(),
        mtime
    );
    let new = saves_in(&saves);
    assert_eq!(new.len(), 1, "{new:?}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&new[0]).unwrap()).unwrap();
    assert_eq!(v["round"], 8, "the new save continues the session");
    // Its event log holds the whole session, from round 0.
    let log = std::fs::read_to_string(new[0].with_extension("events.jsonl")).unwrap();
    assert!(log.lines().next().unwrap().contains("\"round\":0"), "{log}");

    // The new save is in the save directory, so resuming it continues it in place.
    std::fs::write(&script, "expect-round 8\n").unwrap();
    tomteach()
        .arg("play")
        .arg(&script)
        .args(["--resume", "latest", "--save-dir"])
        .arg(&saves)
        .assert()
        .success()
        .stderr(contains("outside").not());
    assert_eq!(saves_in(&saves), new);
}

#[test]
fn resume_warns_about_the_session_flags_it_ignores() {
    let dir = tempfile::tempdir().unwrap();
    let script = quit_script(dir.path());
    let sample = sample_save();
    let bytes = std::fs::read(&sample).unwrap();
    let out = tomteach()
        .arg("play")
        .arg(&script)
        .arg("--resume")
        .arg(&sample)
        .args(["--condition", "evr", "--rounds", "3", "--particles", "1"])
        .args(["--theme", "monochrome"])
        .assert()
        .success()
        .get_output()
        .clone();
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "tomteach: warning: --resume continues with the save's own settings; ignoring --condition, --particles, --rounds\n"
    );
    // Without a save directory (`play` has none by default) nothing is written.
    assert_eq!(std::fs::read(&sample).unwrap(), bytes);
}
