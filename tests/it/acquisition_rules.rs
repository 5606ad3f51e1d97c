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
/// in `tests/it/proposition1.rs`).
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

/// Information gain (Bıyık et al., CoRL 2019) under a noisy teacher is the mutual
/// information between the answer `q` and `x`,
/// `I(q; x) = Σ_i w_i Σ_q p_i(q) ln(p_i(q) / p̄(q))`, `p̄(q) = Σ_i w_i p_i(q)`, with
/// `p_i(A) = σ(β(a·x_i − τ))`, `p_i(B) = σ(β(−a·x_i − τ))` and "about equal" the rest.
/// Computed here in that (KL) form, from `σ` written out, on a seven-particle belief: the
/// rule's query is the argmax of it over the EVR candidates and its score is its value.
/// Volume removal's `1 − Σ_q p̄(q)²` is checked alongside. A score that drops the answer
/// noise `Σ w H(p_i)`, adds it, or a response model that drops `β` fails by far more than
/// the tolerance at these settings.
#[test]
fn info_gain_is_the_mutual_information_of_the_answer_under_a_noisy_teacher() {
    use nalgebra::DMatrix;
    use tomteach::core::query::evr_candidates;
    use tomteach::core::rng::rng_from_seed;
    let sigmoid = |z: f64| 1.0 / (1.0 + (-z).exp());
    let columns = [
        [0.9, 0.3, 0.1],
        [0.7, 0.6, -0.2],
        [0.8, -0.1, 0.5],
        [0.2, 0.9, 0.3],
        [-0.4, 0.8, 0.4],
        [0.5, 0.2, -0.8],
        [0.6, -0.7, 0.2],
    ];
    let weights = vec![0.3, 0.2, 0.15, 0.1, 0.1, 0.1, 0.05];
    let points = DMatrix::from_fn(3, columns.len(), |r, c| columns[c][r]);
    let b = Belief::from_particles(points, weights.clone(), 5, PURE).unwrap();
    let settings = QuerySettings {
        random_directions: 24,
        particle_pairs: 12,
        eigenvectors: 3,
        counterfactuals: 0,
    };
    for (beta, tie) in [(2.0, 0.0), (6.0, 0.2)] {
        let response = ResponseModel {
            rationality: Some(beta),
            tie,
        };
        // The answer distribution of each particle at a candidate, from the definition.
        let answers = |a: &DVector<f64>| -> Vec<[f64; 3]> {
            (0..columns.len())
                .map(|i| {
                    let s = a.dot(&DVector::from_column_slice(b.particle(i)));
                    let (pa, pb) = (sigmoid(beta * (s - tie)), sigmoid(beta * (-s - tie)));
                    // Without a band the answer is A or B (σ(z) + σ(−z) = 1 up to rounding).
                    let pt = if tie > 0.0 { 1.0 - pa - pb } else { 0.0 };
                    [pa, pb, pt]
                })
                .collect()
        };
        let predicted = |p: &[[f64; 3]]| -> [f64; 3] {
            let mut m = [0.0; 3];
            for (w, p) in weights.iter().zip(p) {
                for (m, p) in m.iter_mut().zip(p) {
                    *m += w * p;
                }
            }
            m
        };
        let information = |a: &DVector<f64>| -> f64 {
            let p = answers(a);
            let m = predicted(&p);
            let mut i = 0.0;
            for (w, p) in weights.iter().zip(&p) {
                for (p, m) in p.iter().zip(&m) {
                    if *p > 0.0 {
                        i += w * p * (p / m).ln();
                    }
                }
            }
            i
        };
        let removal = |a: &DVector<f64>| -> f64 {
            1.0 - predicted(&answers(a)).iter().map(|m| m * m).sum::<f64>()
        };
        let rng = rng_from_seed(41);
        let candidates = evr_candidates(&b, &settings, &mut rng.clone());
        for (rule, score) in [
            (
                AcquisitionRule::InfoGain,
                &information as &dyn Fn(&DVector<f64>) -> f64,
            ),
            (AcquisitionRule::VolumeRemoval, &removal),
        ] {
            let values: Vec<f64> = candidates.iter().map(|(a, _)| score(a)).collect();
            let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let bottom = values.iter().copied().fold(f64::INFINITY, f64::min);
            let q = select(rule, &b, &response, &settings, &mut rng.clone()).unwrap();
            let own = score(&q.direction);
            assert!(
                (q.score - own).abs() < 1e-12,
                "β {beta}, τ {tie}, {rule}: score {} vs the definition's {own}",
                q.score
            );
            assert!(
                (own - top).abs() < 1e-12,
                "β {beta}, τ {tie}, {rule}: chose {own}, the best candidate has {top}"
            );
            // The candidates differ, so the argmax is a real choice.
            assert!(top > bottom + 0.05, "{rule}: scores {bottom}…{top}");
        }
    }
}
