//! `tomteach sim fig3`: both files are written, the caption's model errors equal a
//! recomputation from the scene's beliefs, the ToM-2 statement drawn is the one the session
//! sent, and the figure is the same for the same seed.

use std::fs;
use std::path::Path;

use predicates::str::contains;

use crate::util::tomteach;
use tomteach::core::belief::Constraint;
use tomteach::core::reduction::{model_error, EmdPoints};
use tomteach::core::transport::TransportSolver;
use tomteach::sim::fig3::{self, Fig3Settings, FIG3_OFFSET};
use tomteach::sim::session::{Event, MetricScope, Response, Session, SessionConfig};
use tomteach::sim::Condition;

fn small() -> Fig3Settings {
    Fig3Settings {
        seed: 3,
        particles: 300,
        rounds: 12,
        emd_points: EmdPoints::Reduced(120),
    }
}

/// The number after `label` in `text`, as printed (three decimals).
fn number_after(text: &str, label: &str) -> f64 {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("'{label}' not in the text"))
        + label.len();
    let digits: String = text[at..]
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let digits = digits.trim_end_matches('.');
    digits
        .parse()
        .unwrap_or_else(|e| panic!("{label} '{digits}': {e}"))
}

fn run(out: &Path) {
    let s = small();
    tomteach()
        .args(["sim", "fig3", "--seed", &s.seed.to_string()])
        .args([
            "--particles",
            "300",
            "--rounds",
            "12",
            "--emd-points",
            "120",
        ])
        .arg("--out")
        .arg(out)
        .assert()
        .success()
        .stderr(contains("fig3.png and fig3.svg written"));
}

#[test]
fn fig3_writes_both_files_and_its_caption_is_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    run(dir.path());
    let png = fs::read(dir.path().join("fig3.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = fs::read_to_string(dir.path().join("fig3.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
    let shown = [
        number_after(&svg, "points):"),
        number_after(&svg, "after the mean statement"),
        number_after(&svg, "after the ToM-2 statement"),
    ];

    // Recompute: the scene's stale model, conditioned on each statement, against the
    // learner, with the figure's reduction.
    let scene = fig3::scene(&small())
        .unwrap()
        .expect("a turn with both statements");
    let mut solver = TransportSolver::new();
    let points = small().emd_points;
    let err = |model: &tomteach::core::belief::Belief, solver: &mut TransportSolver| {
        model_error(model, &scene.learner, points, FIG3_OFFSET, solver).unwrap()
    };
    let conditioned = |a: &nalgebra::DVector<f64>| {
        let mut m = scene.model.clone();
        m.absorb(&Constraint::hard(a.clone()).unwrap()).unwrap();
        m
    };
    let before = err(&scene.model, &mut solver);
    let mean = err(&conditioned(&scene.mean.direction), &mut solver);
    let tom2 = err(&conditioned(&scene.tom2.direction), &mut solver);
    for (shown, recomputed) in shown.iter().zip([before, mean, tom2]) {
        assert!(
            (shown - recomputed).abs() <= 0.0005 + 1e-12,
            "caption {shown} vs recomputed {recomputed}"
        );
    }
    assert!(
        tom2 < mean,
        "the scene is where ToM-2 beats the mean statement"
    );
    assert!(svg.contains(&format!("round {}", scene.round)));

    // The mean statement is x̄/|x̄| of the learner, and the ToM-2 statement the one the
    // session itself sent that round.
    let m = scene.learner.mean();
    assert!((scene.mean.direction.clone() - m.normalize()).norm() < 1e-12);
    let mut session = Session::new(SessionConfig {
        d: 3,
        particles: 300,
        rounds: 12,
        seed: 3,
        emd_points: points,
        metric_scope: MetricScope::ActiveSeat,
        ..SessionConfig::paper(Condition::Tom2)
    })
    .unwrap();
    session.run_simulated().unwrap();
    let sent = session.history().iter().find_map(|e| match e {
        Event::StatementSent {
            round, statement, ..
        } if *round == scene.round => Some(statement.direction.clone()),
        _ => None,
    });
    assert_eq!(sent, Some(scene.tom2.direction.clone()));
    assert!(session.submit(Response::Simulated).is_err(), "finished");
}

#[test]
fn fig3_is_deterministic_for_a_seed() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    fig3::write(a.path(), &small()).unwrap();
    fig3::write(b.path(), &small()).unwrap();
    for f in ["fig3.png", "fig3.svg"] {
        assert_eq!(
            fs::read(a.path().join(f)).unwrap(),
            fs::read(b.path().join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn fig3_refuses_flags_it_does_not_take() {
    let dir = tempfile::tempdir().unwrap();
    tomteach()
        .args(["sim", "fig3", "--trials", "3", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(contains("--trials: `sim fig3` is one d = 3 run"));
    tomteach()
        .args(["sim", "fig3", "--particles", "20", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(contains("--particles: at least 10·d = 30"));
}
