//! Statement policies (`--statements`): `fixed:u` is the paper's protocol to the byte,
//! `threshold:θ` and `gain:κ` spend the budget where the model error says it pays, and at
//! every hand-off statements sent + withheld is the policy's most.

use tomteach::core::reduction::EmdPoints;
use tomteach::core::statement::StatementPolicy;
use tomteach::sim::session::{Event, RoundMetrics, SeatSpec};
use tomteach::sim::{Condition, Session, SessionConfig};

fn config(condition: Condition, policy: StatementPolicy) -> SessionConfig {
    let mut c = SessionConfig {
        d: 5,
        particles: 300,
        rounds: 16,
        budget: 1,
        emd_points: EmdPoints::Reduced(60),
        seats: (1..=3)
            .map(|i| SeatSpec::simulated(format!("T{i}")))
            .collect(),
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(60);
    c.set_policy(policy);
    c
}

fn played(condition: Condition, policy: &str) -> Session {
    let mut s = Session::new(config(condition, policy.parse().unwrap())).unwrap();
    s.run_simulated().unwrap();
    assert!(s.is_finished());
    s
}

/// What the learner and the models went through, round by round.
fn trace(s: &Session) -> Vec<(f64, Vec<Option<f64>>)> {
    s.metrics()
        .iter()
        .map(|m| (m.alignment, m.model_emd.clone()))
        .collect()
}

fn counts(m: &RoundMetrics) -> (usize, usize) {
    (m.statements_sent, m.statements_withheld)
}

#[test]
fn fixed_u_is_the_budget_u_to_the_byte() {
    for condition in [Condition::Mean, Condition::Tom2] {
        let mut by_budget = config(condition, StatementPolicy::Fixed(1));
        by_budget.budget = 3;
        by_budget.statements = None;
        let by_policy = config(condition, StatementPolicy::Fixed(3));
        assert_eq!(by_policy, by_budget, "fixed:3 is the budget 3");
        let mut a = Session::new(by_budget).unwrap();
        a.run_simulated().unwrap();
        let b = played(condition, "fixed:3");
        assert_eq!(a.history(), b.history());
        let save = serde_json::to_string(&b.snapshot()).unwrap();
        assert_eq!(save, serde_json::to_string(&a.snapshot()).unwrap());
        assert!(!save.contains("\"statements\""), "fixed:u is not written");
    }
    let save =
        serde_json::to_string(&played(Condition::Tom2, "threshold:0.1@2").snapshot()).unwrap();
    assert!(save.contains("\"statements\":\"threshold:0.1@2\""));
}

#[test]
fn a_zero_threshold_is_the_fixed_budget_and_an_unreachable_one_is_no_statement() {
    for condition in [Condition::Mean, Condition::Tom2] {
        let fixed = played(condition, "fixed:2");
        let zero = played(condition, "threshold:0@2");
        assert_eq!(trace(&zero), trace(&fixed), "{condition}");
        let (f, z): (Vec<_>, Vec<_>) = (
            fixed.metrics().iter().map(counts).collect(),
            zero.metrics().iter().map(counts).collect(),
        );
        assert_eq!(z, f, "{condition}: the same statements sent and withheld");

        let none = played(condition, "fixed:0");
        let never = played(condition, "threshold:1000@2");
        assert_eq!(trace(&never), trace(&none), "{condition}");
        for m in never.metrics().iter().skip(1) {
            let starts = never.config().turn_order().starts_turn(m.round);
            assert_eq!(counts(m), if starts { (0, 2) } else { (0, 0) });
        }
        let reasons: Vec<&str> = never
            .history()
            .iter()
            .filter_map(|e| match e {
                Event::StatementWithheld {
                    policy: Some(note),
                    withheld: 2,
                    ..
                } => Some(note.reason.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(reasons.len(), 8, "one silence per hand-off");
        assert!(
            reasons
                .iter()
                .all(|r| r.contains("is below the threshold 1000: no statement")),
            "{reasons:?}"
        );
    }
}

#[test]
fn a_gain_policy_never_sends_a_statement_that_raises_the_model_error() {
    let mut stopped = 0;
    for condition in [Condition::Mean, Condition::Tom2] {
        for policy in ["gain:0@3", "gain:0.01@3"] {
            let s = played(condition, policy);
            let kappa = match policy.parse().unwrap() {
                StatementPolicy::Gain { kappa, .. } => kappa,
                _ => unreachable!(),
            };
            for e in s.history() {
                match e {
                    Event::StatementSent {
                        model_emd_before,
                        model_emd_after,
                        policy: Some(note),
                        ..
                    } => {
                        assert!(note.sent);
                        assert!(
                            model_emd_after < model_emd_before
                                && model_emd_before - model_emd_after >= kappa,
                            "{condition} {policy}: {model_emd_before} → {model_emd_after}"
                        );
                    }
                    Event::StatementSent { .. } => panic!("a sent statement without its note"),
                    Event::StatementWithheld {
                        policy: Some(note), ..
                    } => {
                        stopped += 1;
                        assert!(!note.sent && note.reason.ends_with("no statement"));
                    }
                    _ => {}
                }
            }
        }
    }
    assert!(stopped > 0, "the gain policies stopped at least once");
}

#[test]
fn statements_sent_plus_withheld_is_the_policys_most_at_every_hand_off() {
    for condition in [Condition::Mean, Condition::Tom2] {
        for (policy, most) in [
            ("threshold:0.05@3", 3),
            ("threshold:0.2", 1),
            ("gain:0.005@4", 4),
            ("fixed:2", 2),
        ] {
            let s = played(condition, policy);
            let mut per_round = vec![(0, 0); s.config().rounds + 1];
            for e in s.history() {
                match e {
                    Event::StatementSent { round, .. } => per_round[*round].0 += 1,
                    Event::StatementWithheld {
                        round, withheld, ..
                    } => per_round[*round].1 += withheld,
                    _ => {}
                }
            }
            for m in s.metrics().iter().skip(1) {
                let starts = s.config().turn_order().starts_turn(m.round);
                let want = if starts { most } else { 0 };
                assert_eq!(
                    m.statements_sent + m.statements_withheld,
                    want,
                    "{condition} {policy}, round {}",
                    m.round
                );
                assert_eq!(per_round[m.round], counts(m), "the events say the same");
            }
        }
    }
}

#[test]
fn a_policys_max_above_the_limit_is_refused() {
    let mut c = config(Condition::Tom2, StatementPolicy::Fixed(1));
    c.statements = Some("gain:0.1@65".parse().unwrap());
    c.budget = 1;
    let e = c.validate().unwrap_err();
    assert!(e.to_string().contains("statement policy"), "{e}");
}

/// A seat in study mode is sent no policy note (it speaks of the learner's model error)
/// unless it is shown the learner's state; the experimenter reads every note.
#[test]
fn a_study_seat_is_not_sent_the_policys_reasons() {
    use tomteach::sim::session::{Reveal, SessionView, Shown, Viewer};
    let s = played(Condition::Tom2, "threshold:0.3@2");
    let view = SessionView::of(&s);
    let mut shown = Shown::default();
    shown.absorb(s.history(), &view);
    let notes = |viewer: Viewer| {
        let v = shown.visible(&view, viewer);
        (
            v.inbox.len(),
            v.inbox.iter().filter(|i| i.policy.is_some()).count(),
        )
    };
    let (items, noted) = notes(Viewer::Everyone);
    assert!(items > 0 && noted == items, "{noted} of {items} noted");
    for seat in 0..3 {
        let (items, noted) = notes(Viewer::Seat(seat, Reveal::default()));
        assert!(items > 0);
        assert_eq!(noted, 0, "seat {seat} is sent no reasons");
        let shown_state = Reveal {
            learner_state: true,
            ..Reveal::default()
        };
        assert_eq!(notes(Viewer::Seat(seat, shown_state)).1, items);
    }
}

mod binary {
    use std::fs;
    use std::path::Path;

    use crate::util::{read, tomteach};

    /// `sim` on the tiny configuration, on two threads.
    fn sim(experiment: &str, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
        let extra: Vec<&str> = extra.iter().copied().chain(["--jobs", "2"]).collect();
        crate::util::sim(experiment, out, &extra)
    }

    #[test]
    fn sims_fixed_policies_are_its_budgets_to_the_byte() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("budgets"), dir.path().join("statements"));
        sim("fig2b", &a, &["--budgets", "0,2"]).success();
        sim("fig2b", &b, &["--statements", "fixed:0,fixed:2"]).success();
        for file in ["rounds.csv", "summary.csv", "plan.json"] {
            assert_eq!(read(&a.join(file)), read(&b.join(file)), "{file}");
        }
    }

    #[test]
    fn the_frontier_writes_its_table_figure_and_claims() {
        let dir = tempfile::tempdir().unwrap();
        let policies = "fixed:0,fixed:1,fixed:2,threshold:0@2,threshold:0.5@2,threshold:100@2,gain:0@2,gain:0.05@2";
        sim("frontier", dir.path(), &["--statements", policies]).success();
        let csv = read(&dir.path().join("frontier.csv"));
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap(),
            "statements,policy,level,max,trials,sent_per_turn_mean,sent_per_turn_lo,\
             sent_per_turn_hi,alignment_mean,alignment_lo,alignment_hi,model_emd_mean,\
             model_emd_lo,model_emd_hi,pareto"
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
        assert_eq!(names, policies.split(',').collect::<Vec<_>>());
        for r in &rows {
            assert_eq!(r.len(), 15, "{r:?}");
            assert_eq!(r[4], "2", "two trials");
            let v: Vec<f64> = r[5..14].iter().map(|x| x.parse().unwrap()).collect();
            for k in [0, 3, 6] {
                assert!(
                    v[k + 1] <= v[k] && v[k] <= v[k + 2],
                    "{r:?}: lo ≤ mean ≤ hi"
                );
            }
        }
        let sent = |name: &str| -> f64 {
            rows.iter().find(|r| r[0] == name).unwrap()[5]
                .parse()
                .unwrap()
        };
        // The zero threshold is the fixed budget, the unreachable one is silence.
        let (fixed2, zero) = (
            rows.iter().find(|r| r[0] == "fixed:2").unwrap(),
            rows.iter().find(|r| r[0] == "threshold:0@2").unwrap(),
        );
        assert_eq!(fixed2[5..14], zero[5..14]);
        assert_eq!(sent("threshold:100@2"), 0.0);
        assert_eq!(sent("fixed:0"), 0.0);
        // fixed:0 sends nothing: it is on both frontiers unless another point equals it.
        assert!(
            rows.iter().any(|r| !r[14].is_empty()),
            "some point is on a frontier"
        );
        let rounds = read(&dir.path().join("rounds.csv"));
        assert!(rounds
            .lines()
            .next()
            .unwrap()
            .ends_with(",rejected,statements"));
        for stem in ["frontier.png", "frontier.svg"] {
            let bytes = fs::read(dir.path().join(stem)).unwrap();
            assert!(bytes.len() > 1000, "{stem}");
        }
        assert!(fs::read(dir.path().join("frontier.png"))
            .unwrap()
            .starts_with(b"\x89PNG"));
        assert!(read(&dir.path().join("frontier.svg")).contains("Pareto frontier"));
        let claims = read(&dir.path().join("claims.md"));
        for family in ["threshold", "gain"] {
            assert!(
                claims.contains(&format!("Frontier ({family}): an adaptive policy beats a fixed budget at an equal number of statements")),
                "{claims}"
            );
        }
        assert!(
            claims.contains("Statement policies: fixed:0, fixed:1"),
            "{claims}"
        );
    }

    fn refused(args: &[&str], flag: &str, says: &str) {
        let out = tomteach().args(args).assert().code(2).get_output().clone();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && err.contains(says), "{args:?}: {err}");
    }

    #[test]
    fn bad_policies_exit_2_naming_the_flag() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().display().to_string();
        let script = dir.path().join("quit.script");
        fs::write(&script, "quit\n").unwrap();
        let script = script.display().to_string();
        for args in [
            vec!["--statements", "often:2"],
            vec!["play", &script, "--statements", "often:2"],
            vec![
                "sim",
                "frontier",
                "--statements",
                "fixed:1,often:2",
                "--out",
                &out,
            ],
        ] {
            refused(&args, "--statements", "unknown statement policy 'often:2'");
        }
        refused(
            &["--statements", "threshold:-0.5"],
            "--statements",
            "threshold θ '-0.5' is not a number of 0 or more",
        );
        refused(
            &["--statements", "gain:-1@2"],
            "--statements",
            "gain κ '-1'",
        );
        refused(
            &["--statements", "gain:0.1@-1"],
            "--statements",
            "'-1' is not a number of statements",
        );
        refused(
            &["--statements", "fixed:65"],
            "--statements",
            "between 0 and 64",
        );
        refused(
            &["play", &script, "--statements", "threshold:0.1@65"],
            "--statements",
            "between 0 and 64",
        );
        refused(
            &[
                "sim",
                "frontier",
                "--statements",
                "gain:0.1@65,fixed:1",
                "--out",
                &out,
            ],
            "--statements",
            "at most 64",
        );
    }
}

/// The console's inbox says why the policy sent or withheld, in the experimenter's words.
mod console {
    use ratatui::crossterm::event::KeyEvent;

    use crate::util::screen;

    use tomteach::core::reduction::EmdPoints;
    use tomteach::sim::Condition;
    use tomteach::tui::app::{App, Msg, Tab};
    use tomteach::tui::args::{parse_seats, parse_statements, SessionArgs};
    use tomteach::tui::keymap::Key;
    use tomteach::tui::worker::Worker;
    use tomteach::tui::{settle, start};

    fn key(app: &mut App, worker: &mut Worker, name: &str) {
        let k: KeyEvent = Key::parse(name).unwrap().event();
        app.handle(Msg::Key(k));
        settle(app, worker);
    }

    #[test]
    fn the_inbox_says_why_a_statement_was_or_was_not_sent() {
        let args = SessionArgs {
            seats: Some(parse_seats("sim,human:Ben").unwrap()),
            condition: Some(Condition::Tom2),
            particles: Some(300),
            rounds: Some(8),
            seed: Some(3),
            emd_points: Some(EmdPoints::Reduced(50)),
            statements: Some(parse_statements("threshold:0.4@2").unwrap()),
            ..SessionArgs::default()
        };
        let mut setup = args.resolve().unwrap();
        setup.config.statement.scoring_points = EmdPoints::Reduced(50);
        setup.options.no_color = false;
        let (mut app, mut w) = start(setup).unwrap();
        for _ in 0..200 {
            if app.human_seat().is_some() {
                break;
            }
            app.handle(Msg::Tick(10_000));
            settle(&mut app, &mut w);
        }
        assert_eq!(app.human_seat(), Some(1));
        key(&mut app, &mut w, "Enter");
        key(&mut app, &mut w, "Tab");
        assert_eq!(app.ui().tab, Tab::Inbox);
        let s = screen(&app, 120, 40);
        assert!(s.contains("threshold:0.4@2 · scored model error"), "{s}");
        insta::assert_snapshot!("policy_inbox_120x40", s);
    }
}

/// A scenario file may set a policy in `[defaults]`; `--budget u` is `fixed:u` over it and
/// `--statements` replaces it.
#[test]
fn a_scenarios_policy_gives_way_to_the_flags() {
    use tomteach::tui::args::{parse_statements, SessionArgs};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("k.toml");
    std::fs::write(
        &file,
        "name = \"k\"\n[[feature]]\nname = \"a\"\n[[feature]]\nname = \"b\"\n[defaults]\nstatements = \"gain:0.01@3\"\n",
    )
    .unwrap();
    let args = |budget: Option<usize>, statements: Option<&str>| SessionArgs {
        scenario: Some(file.display().to_string()),
        budget,
        statements: statements.map(|s| parse_statements(s).unwrap()),
        ..SessionArgs::default()
    };
    let c = args(None, None).resolve().unwrap().config;
    assert_eq!(
        (c.statements.map(|p| p.to_string()), c.budget),
        (Some("gain:0.01@3".into()), 3)
    );
    let c = args(Some(2), None).resolve().unwrap().config;
    assert_eq!((c.statements, c.budget), (None, 2));
    let c = args(None, Some("threshold:0.5@1"))
        .resolve()
        .unwrap()
        .config;
    assert_eq!(
        c.statements.map(|p| p.to_string()),
        Some("threshold:0.5@1".into())
    );
}
