//! Proposition 1 against every belief-only acquisition rule (Remark 1): in the first,
//! isotropic round none of them can aim at `x*`, so each one's `E|a·x*|` is
//! `√(2/(πd))(1 + o(1))` and the teacher's first-round gain over each grows like `√d`
//! (log–log slope ½). Slow in debug builds: run with `cargo test --release -- --ignored`.

use nalgebra::DVector;
use tomteach::core::acquisition::{select, AcquisitionRule};
use tomteach::core::belief::{Belief, Constraint, Proposals, Rejuvenation};
use tomteach::core::query::{select_teacher, QuerySettings};
use tomteach::core::response::ResponseModel;
use tomteach::core::rng::{SeedPath, TeachRng};
use tomteach::core::sphere::uniform_point;

const PURE: Rejuvenation = Rejuvenation {
    resample_below: 0.0,
    sweeps: 0,
    regeneration_sweeps: 25,
    target_acceptance: 0.3,
    proposals: Proposals::Blocked,
};

fn path(d: usize, n: usize, trial: u64, stream: &str) -> SeedPath<'_> {
    SeedPath {
        seed: 77,
        condition: None,
        d,
        particles: n,
        trial,
        stream,
    }
}

fn rng(d: usize, n: usize, trial: u64, stream: &str) -> TeachRng {
    path(d, n, trial, stream).rng()
}

fn prior(d: usize, n: usize, trial: u64) -> Belief {
    Belief::uniform_prior(d, n, path(d, n, trial, "prior").derive(), PURE).unwrap()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn gain(belief: &Belief, target: &DVector<f64>, a: &DVector<f64>) -> f64 {
    let a = if a.dot(target) < 0.0 { -a } else { a.clone() };
    let mut after = belief.clone();
    after.absorb(&Constraint::hard(a).unwrap()).unwrap();
    after.alignment(target) - belief.alignment(target)
}

/// With 1000 trials the mean of `|a·x*|` has a relative standard error of about 2.4%
/// (`|u₁|` has a coefficient of variation near 0.76), and the exact mean exceeds
/// `√(2/(πd))` by 2.5% at d = 10 and less above: the 10% margin is three standard errors
/// beyond that bias.
#[test]
#[ignore = "statistical; run in release with --ignored"]
fn no_belief_only_rule_aims_at_the_target() {
    let settings = QuerySettings::default();
    let trials = 1000;
    for d in [10, 20, 40] {
        let n = 100 * d;
        let expected = (2.0 / (std::f64::consts::PI * d as f64)).sqrt();
        let cases: Vec<(Belief, DVector<f64>)> = (0..trials)
            .map(|t| {
                (
                    prior(d, n, t),
                    uniform_point(d, &mut rng(d, n, t, "target")),
                )
            })
            .collect();
        for rule in AcquisitionRule::ALL {
            let dots: Vec<f64> = cases
                .iter()
                .enumerate()
                .map(|(t, (b, target))| {
                    let none = ResponseModel::NOISELESS;
                    let mut r = rng(d, n, t as u64, rule.name());
                    let q = select(rule, b, &none, &settings, &mut r).unwrap();
                    q.direction.dot(target).abs()
                })
                .collect();
            let got = mean(&dots);
            eprintln!("d = {d}, {rule}: E|a·x*| = {got:.4}, √(2/(πd)) = {expected:.4}");
            assert!(
                (got / expected - 1.0).abs() < 0.10,
                "d = {d}, {rule}: E|a·x*| = {got:.4}, √(2/(πd)) = {expected:.4}"
            );
        }
    }
}

/// The teacher/rule first-round gain ratio against `d`: its least-squares log–log slope
/// lies in [0.35, 0.65] for every belief-only rule (½ in theory; EVR's measures about 0.44
/// in `tests/proposition1.rs`).
#[test]
#[ignore = "statistical; run in release with --ignored"]
fn the_teacher_advantage_over_every_rule_grows_like_root_d() {
    let settings = QuerySettings::default();
    let dims = [10usize, 20, 40];
    let mut ratios = vec![Vec::new(); AcquisitionRule::ALL.len()];
    for d in dims {
        let n = 100 * d;
        let mut teacher = Vec::new();
        let mut rules = vec![Vec::new(); AcquisitionRule::ALL.len()];
        for t in 0..300 {
            let b = prior(d, n, t);
            let target = uniform_point(d, &mut rng(d, n, t, "target"));
            let q = select_teacher(&b, &target, &settings, &mut rng(d, n, t, "teacher")).unwrap();
            teacher.push(gain(&b, &target, &q.direction));
            for (k, rule) in AcquisitionRule::ALL.into_iter().enumerate() {
                let none = ResponseModel::NOISELESS;
                let mut r = rng(d, n, t, rule.name());
                let e = select(rule, &b, &none, &settings, &mut r).unwrap();
                rules[k].push(gain(&b, &target, &e.direction));
            }
        }
        for (k, g) in rules.iter().enumerate() {
            ratios[k].push(mean(&teacher) / mean(g));
        }
    }
    let x: Vec<f64> = dims.iter().map(|&d| (d as f64).ln()).collect();
    for (rule, r) in AcquisitionRule::ALL.into_iter().zip(&ratios) {
        let y: Vec<f64> = r.iter().map(|r| r.ln()).collect();
        let (mx, my) = (mean(&x), mean(&y));
        let sxy: f64 = x.iter().zip(&y).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = x.iter().map(|x| (x - mx) * (x - mx)).sum();
        let slope = sxy / sxx;
        eprintln!("{rule}: ratios {r:.2?}, log–log slope {slope:.3}");
        assert!(
            (0.35..=0.65).contains(&slope),
            "{rule}: log–log slope {slope:.3} (ratios over d = 10, 20, 40: {r:?})"
        );
    }
}

/// Every rule is a learner-guided condition: the learner asks, a person or a simulated
/// seat answers, and the session plays to its end without teacher models.
#[test]
fn every_rule_is_a_condition_a_session_plays() {
    use tomteach::core::reduction::EmdPoints;
    use tomteach::sim::session::{Preference, SeatSpec};
    use tomteach::sim::{Condition, Pending, Response, Session, SessionConfig};
    for rule in AcquisitionRule::ALL {
        let condition: Condition = rule.name().parse().unwrap();
        assert_eq!(condition.rule(), Some(rule));
        let mut s = Session::new(SessionConfig {
            d: 4,
            particles: 200,
            rounds: 6,
            emd_points: EmdPoints::Reduced(40),
            seats: vec![SeatSpec::human("Ana", Some(8.0)), SeatSpec::simulated("T2")],
            ..SessionConfig::paper(condition)
        })
        .unwrap();
        assert!(matches!(s.pending(), Pending::Answer { .. }), "{rule}");
        s.submit(Response::Answer {
            preference: Preference::A,
            response_ms: Some(900),
        })
        .unwrap();
        while !s.is_finished() {
            if s.awaits_simulated() {
                s.run_simulated().unwrap();
            } else {
                let preference = Preference::B;
                s.submit(Response::Answer {
                    preference,
                    response_ms: None,
                })
                .unwrap();
            }
        }
        assert_eq!(s.metrics().len(), 7, "{rule}");
        assert!(s.seats().iter().all(|seat| seat.model.is_none()));
        let a = s.metrics().last().unwrap().alignment;
        assert!(a.is_finite() && a.abs() <= 1.0, "{rule}: {a}");
    }
}
