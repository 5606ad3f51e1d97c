//! A study directory for the tests of `study run` (`tests/it/study_run.rs`,
//! `study_host.rs`, `study_run_tmux.rs`): the paper's design as `study init` writes it,
//! made small.

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::{read, tomteach};

/// The paper's design in `tmp/study`, made small — two conditions (two teams of the
/// Williams square), `rounds` rounds a condition block, a practice of `practice` rounds,
/// 100 particles — then `edit` applied to the protocol, which is checked.
pub fn small(
    tmp: &Path,
    rounds: usize,
    practice: usize,
    edit: impl Fn(String) -> String,
) -> PathBuf {
    let dir = tmp.join("study");
    tomteach()
        .args(["study", "init"])
        .arg(&dir)
        .assert()
        .success();
    let path = dir.join("protocol.toml");
    let text = read(&path)
        .replace(
            "rounds = 12 ",
            &format!("rounds = {rounds} \nparticles = 100"),
        )
        .replace("rounds = 4\n", &format!("rounds = {practice}\n"))
        .replace(
            r#"conditions = ["evr", "uninformed", "mean", "tom2"]"#,
            r#"conditions = ["uninformed", "tom2"]"#,
        )
        .replace("teams = 8 ", "teams = 2 ");
    std::fs::write(&path, edit(text)).unwrap();
    tomteach()
        .args(["study", "check"])
        .arg(&dir)
        .assert()
        .success();
    dir
}

/// An instrument of a protocol's own: a required item, an optional one (reverse-keyed), a
/// choice and free text.
pub const EFFORT: &str = r#"
[[instrument]]
name = "effort"

[[instrument.item]]
id = "effort"
text = "How much effort did teaching the robot take?"
from = 1
to = 7
low = "very little"
high = "a great deal"

[[instrument.item]]
id = "again"
text = "Would you teach this robot again?"
from = 1
to = 5
low = "never"
high = "gladly"
reverse = true
required = false

[[instrument.item]]
id = "helped"
text = "What helped you most?"
choices = ["the statements", "my partner", "nothing"]

[[instrument.item]]
id = "comments"
text = "Anything else?"
words = true
max_chars = 80
required = false
"#;

/// Every line of a JSON Lines file (`pages.jsonl`, a block's event log), parsed.
pub fn jsonl(path: &Path) -> Vec<Value> {
    read(path)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A protocol's team made of one participant and one simulated teacher.
pub fn with_a_simulated_partner(protocol: String) -> String {
    protocol.replace(
        r#"seats = ["person", "person"]"#,
        r#"seats = ["person", "sim"]"#,
    )
}
