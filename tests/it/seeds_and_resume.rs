//! Issue 21, items 4 and 9: a new console or host session draws a fresh seed unless
//! `--seed` is given (a resumed one keeps its save's; `play` keeps 0), and the command a
//! host prints to resume it carries every flag it was started with.

use clap::Parser;
use tomteach::cli::live::host_resume_command;
use tomteach::cli::{Cli, Command};
use tomteach::tui::args::SessionArgs;

fn host_args(line: &str) -> tomteach::cli::live::HostArgs {
    let words: Vec<&str> = line.split_whitespace().collect();
    match Cli::try_parse_from(words).unwrap().command {
        Some(Command::Host(args)) => args,
        other => panic!("not a host command: {other:?}"),
    }
}

#[test]
fn a_new_session_without_seed_draws_a_fresh_one() {
    let none = SessionArgs::default();
    let (a, b) = (none.with_fresh_seed().seed, none.with_fresh_seed().seed);
    assert!(a.is_some() && b.is_some());
    assert_ne!(
        a, b,
        "two sessions started with the same flags got one seed"
    );
    let a = none.with_fresh_seed().resolve().unwrap().config.seed;
    let b = none.with_fresh_seed().resolve().unwrap().config.seed;
    assert_ne!(a, b);
    // --seed S keeps reproducibility.
    let seeded = SessionArgs {
        seed: Some(7),
        ..SessionArgs::default()
    };
    assert_eq!(seeded.with_fresh_seed().resolve().unwrap().config.seed, 7);
    // A resumed session keeps its save's seed: none is drawn (nor warned about).
    let resumed = SessionArgs {
        resume: Some("latest".into()),
        ..SessionArgs::default()
    };
    assert_eq!(resumed.with_fresh_seed().seed, None);
    assert!(resumed.with_fresh_seed().ignored_by_resume().is_empty());
    // Without the fresh draw (`play`, `sim`), the fixed default stays.
    assert_eq!(none.resolve().unwrap().config.seed, 0);
}

#[test]
fn play_keeps_its_fixed_default_seed() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("s.script");
    std::fs::write(&script, "expect-round 1\n").unwrap();
    let saves = dir.path().join("saves");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .arg("play")
        .arg(&script)
        .args(["--seats", "sim,sim", "--rounds", "2", "--particles", "100"])
        .arg("--save-dir")
        .arg(&saves)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let save = std::fs::read_dir(&saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .expect("a save");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(save).unwrap()).unwrap();
    assert_eq!(v["settings"]["seed"], 0);
}

/// Issue 21, item 9: `q` printed `tomteach host --name pilot --resume latest`, which
/// looked in the default save directory and left out the group.
#[test]
fn the_hosts_resume_command_carries_every_flag_it_needs() {
    let dir = tempfile::tempdir().unwrap();
    let saves = dir.path().join("saves");
    let save = saves.join("session-1.json");
    let started = host_args(&format!(
        "tomteach host --name pilot --group lab --clients demo --theme monochrome --seats human:Ana,sim --seed 3 --save-dir {}",
        saves.display()
    ));
    let command = host_resume_command(&started, &save);
    let resumed = host_args(&command);
    assert_eq!(resumed.name, "pilot");
    assert_eq!(resumed.group.as_deref(), Some("lab"));
    assert_eq!(resumed.clients, tomteach::cli::live::Clients::Demo);
    assert_eq!(resumed.session.save_dir.as_deref(), Some(saves.as_path()));
    assert_eq!(resumed.session.theme.as_deref(), Some("monochrome"));
    assert_eq!(
        resumed.session.resume.as_deref(),
        Some(save.to_str().unwrap()),
        "the save itself, not whichever is latest: {command}"
    );
    // The session's own settings come from the save: the command does not repeat them.
    assert!(resumed.session.ignored_by_resume().is_empty(), "{command}");
    // A relative save directory is made absolute, so the command works from anywhere.
    let relative = host_args("tomteach host --name p --save-dir rel/saves");
    let command = host_resume_command(&relative, std::path::Path::new("rel/saves/s.json"));
    let cwd = std::env::current_dir().unwrap();
    assert!(
        command.contains(&format!("--save-dir {}", cwd.join("rel/saves").display())),
        "{command}"
    );
    // A path a shell would split is quoted.
    let odd = host_resume_command(
        &host_args("tomteach host --name p --socket /tmp/x.sock"),
        std::path::Path::new("/my saves/s.json"),
    );
    assert!(
        odd.ends_with("--socket /tmp/x.sock --resume '/my saves/s.json'"),
        "{odd}"
    );
}
