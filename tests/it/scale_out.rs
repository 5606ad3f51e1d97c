//! Scale-out: a sweep split into 4 shards run through GNU parallel by
//! `examples/parallel-sweep.sh`, then merged, gives byte-for-byte the files of one run; and
//! the SLURM array script runs its task's shard. Skipped where GNU parallel is not
//! installed, except under CI (the `CI` variable set), where that fails.

use std::path::Path;
use std::process::Command;

use crate::util::read;

const TINY: [&str; 10] = [
    "--trials",
    "4",
    "--dims",
    "4",
    "--particles",
    "150",
    "--rounds",
    "5",
    "--emd-points",
    "40",
];

fn binary() -> &'static str {
    env!("CARGO_BIN_EXE_tomteach")
}

/// Whether GNU parallel is installed (and not, say, moreutils' `parallel`).
fn gnu_parallel() -> bool {
    let found = Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("GNU parallel"));
    if !found {
        assert!(
            std::env::var_os("CI").is_none(),
            "GNU parallel is not installed, and CI is set: this test must run"
        );
        eprintln!("GNU parallel not installed; skipped");
    }
    found
}

#[test]
fn four_shards_through_gnu_parallel_merge_into_exactly_one_run() {
    if !gnu_parallel() {
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let single = root.path().join("single");
    let status = Command::new(binary())
        .args(["sim", "fig2a"])
        .args(TINY)
        .arg("--quiet")
        .arg("--out")
        .arg(&single)
        .status()
        .unwrap();
    assert!(status.success());

    // An output path with a space: the script must quote what it hands to parallel.
    let merged = root.path().join("four shards");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/parallel-sweep.sh");
    let output = Command::new("bash")
        .arg(&script)
        .arg("fig2a")
        .arg(&merged)
        .arg("4")
        .args(TINY)
        .env("TOMTEACH", binary())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for k in 1..=4 {
        let shard = root.path().join(format!("four shards-shard{k}"));
        let rows = read(&shard.join("rounds.csv")).lines().count();
        // Each shard holds one of the four trials of each of the 5 conditions (6 rows each).
        assert_eq!(rows, 1 + 5 * 6, "shard {k}");
    }
    for file in ["rounds.csv", "summary.csv", "claims.md"] {
        assert_eq!(read(&single.join(file)), read(&merged.join(file)), "{file}");
    }
    assert!(merged.join("fig2a.png").exists());
}

#[test]
fn the_slurm_array_script_runs_its_tasks_shard() {
    let root = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/slurm-sweep.sh");
    let out = root.path().join("sweep");
    let sim_args = TINY.join(" ");
    for task in ["1", "2"] {
        let status = Command::new("bash")
            .arg(&script)
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("SHARDS", "2")
            .env("EXPERIMENT", "fig2c")
            .env("OUT", &out)
            .env("TOMTEACH", binary())
            .env("SIM_ARGS", &sim_args)
            .status()
            .unwrap();
        assert!(status.success(), "task {task}");
    }
    let single = root.path().join("single");
    let status = Command::new(binary())
        .args(["sim", "fig2c"])
        .args(TINY)
        .arg("--quiet")
        .arg("--out")
        .arg(&single)
        .status()
        .unwrap();
    assert!(status.success());
    let merged = root.path().join("merged");
    let status = Command::new(binary())
        .args(["sim", "merge"])
        .arg(root.path().join("sweep-1"))
        .arg(root.path().join("sweep-2"))
        .arg("--out")
        .arg(&merged)
        .status()
        .unwrap();
    assert!(status.success());
    for file in ["rounds.csv", "summary.csv", "claims.md"] {
        assert_eq!(read(&single.join(file)), read(&merged.join(file)), "{file}");
    }
}
