//! Proposition 1 (target-awareness separation), checked numerically in the first,
//! isotropic round. Slow in debug builds: run with `cargo test --release -- --ignored`.
//!
//! * A belief-only direction is independent of `x*`, so `E|a·x*| = sqrt(2/(πd))(1+o(1))`.
//! * A counterfactual direction `(x* − cf)/|x* − cf|` with `cf` from the isotropic prior has
//!   `a·x* = sqrt((1 − cf·x*)/2) → 1/√2`.
//! * Hence the teacher/EVR first-round gain ratio grows like `√d`: its log–log slope
//!   against `d` is ½.

use nalgebra::DVector;
use tomteach::core::belief::{Belief, Constraint, Proposals, Rejuvenation};
use tomteach::core::query::{
    evr_candidates, select_evr, select_teacher, teacher_candidates, Origin, QuerySettings,
};
use tomteach::core::rng::{SeedPath, TeachRng};
use tomteach::core::sphere::uniform_point;

const PURE: Rejuvenation = Rejuvenation {
    resample_below: 0.0,
    sweeps: 0,
    regeneration_sweeps: 25,
    target_acceptance: 0.3,
    proposals: Proposals::Blocked,
};

fn rng(d: usize, n: usize, trial: u64, stream: &str) -> TeachRng {
    SeedPath {
        seed: 2024,
        condition: None,
        d,
        particles: n,
        trial,
        stream,
    }
    .rng()
}

fn prior(d: usize, n: usize, trial: u64) -> Belief {
    let seed = SeedPath {
        seed: 2024,
        condition: None,
        d,
        particles: n,
        trial,
        stream: "prior",
    }
    .derive();
    Belief::uniform_prior(d, n, seed, PURE).unwrap()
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

#[test]
#[ignore = "statistical; run in release with --ignored"]
fn evr_directions_are_blind_to_the_target() {
    let (d, n, trials) = (20, 2000, 400);
    let settings = QuerySettings::default();
    let dots: Vec<f64> = (0..trials)
        .map(|t| {
            let b = prior(d, n, t);
            let target = uniform_point(d, &mut rng(d, n, t, "target"));
            let q = select_evr(&b, &settings, &mut rng(d, n, t, "select")).unwrap();
            q.direction.dot(&target).abs()
        })
        .collect();
    let expected = (2.0 / (std::f64::consts::PI * d as f64)).sqrt();
    let got = mean(&dots);
    assert!(
        (got / expected - 1.0).abs() < 0.10,
        "E|a·x*| = {got:.4}, sqrt(2/(πd)) = {expected:.4}"
    );
}

#[test]
#[ignore = "statistical; run in release with --ignored"]
fn counterfactual_directions_aim_at_the_target() {
    let settings = QuerySettings::default();
    for (d, n) in [(10, 1000), (20, 2000), (40, 4000)] {
        let mut dots = Vec::new();
        for t in 0..40 {
            let b = prior(d, n, t);
            let target = uniform_point(d, &mut rng(d, n, t, "target"));
            for (a, origin) in
                teacher_candidates(&b, &target, &settings, &mut rng(d, n, t, "select"))
            {
                if origin == Origin::Counterfactual {
                    dots.push(a.dot(&target));
                }
            }
        }
        let got = mean(&dots);
        let expected = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (got / expected - 1.0).abs() < 0.05,
            "d = {d}: mean a·x* = {got:.4}, 1/√2 = {expected:.4}"
        );
    }
}

#[test]
#[ignore = "statistical; run in release with --ignored"]
fn the_teacher_advantage_grows_with_dimension() {
    let settings = QuerySettings::default();
    let mut ratios = Vec::new();
    for (d, n) in [(10, 1000), (20, 2000), (40, 4000)] {
        let (mut teacher, mut evr) = (Vec::new(), Vec::new());
        for t in 0..300 {
            let b = prior(d, n, t);
            let target = uniform_point(d, &mut rng(d, n, t, "target"));
            let e = select_evr(&b, &settings, &mut rng(d, n, t, "evr")).unwrap();
            let q = select_teacher(&b, &target, &settings, &mut rng(d, n, t, "teacher")).unwrap();
            evr.push(gain(&b, &target, &e.direction));
            teacher.push(gain(&b, &target, &q.direction));
        }
        let ratio = mean(&teacher) / mean(&evr);
        eprintln!(
            "d = {d}: teacher gain {:.4}, EVR gain {:.4}, ratio {ratio:.2} (√d = {:.2})",
            mean(&teacher),
            mean(&evr),
            (d as f64).sqrt()
        );
        ratios.push(ratio);
    }
    assert!(
        ratios[0] < ratios[1] && ratios[1] < ratios[2],
        "ratios over d = 10, 20, 40: {ratios:?}"
    );
    // The ratio grows like √d: the least-squares slope of ln ratio against ln d is ½ in
    // theory (measured here: about 0.44). Monotonicity alone passes a teacher whose
    // advantage does not scale.
    let x: Vec<f64> = [10.0f64, 20.0, 40.0].iter().map(|d| d.ln()).collect();
    let y: Vec<f64> = ratios.iter().map(|r| r.ln()).collect();
    let (mx, my) = (mean(&x), mean(&y));
    let sxy: f64 = x.iter().zip(&y).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = x.iter().map(|x| (x - mx) * (x - mx)).sum();
    let slope = sxy / sxx;
    eprintln!("log–log slope {slope:.3}");
    assert!(
        (0.35..=0.65).contains(&slope),
        "log–log slope of the gain ratio against d is {slope:.3}, not ½ (ratios {ratios:?})"
    );
}

/// A belief `rounds` hard constraints past the prior: each one a uniformly random direction
/// oriented to keep `x*` (as the oracle orients it), absorbed with resample–move.
fn taught(d: usize, n: usize, trial: u64, rounds: usize) -> (Belief, DVector<f64>) {
    let target = uniform_point(d, &mut rng(d, n, trial, "target"));
    let seed = SeedPath {
        seed: 2024,
        condition: None,
        d,
        particles: n,
        trial,
        stream: "prior",
    }
    .derive();
    let mut b = Belief::uniform_prior(d, n, seed, Rejuvenation::default()).unwrap();
    let mut r = rng(d, n, trial, "taught");
    for _ in 0..rounds {
        let a = uniform_point(d, &mut r);
        let a = if a.dot(&target) < 0.0 { -a } else { a };
        b.absorb(&Constraint::hard(a).unwrap()).unwrap();
    }
    (b, target)
}

/// `V(a) = Σ_{a·x_i < 0} w_i` (§4.1), from the particles.
fn removed(b: &Belief, a: &DVector<f64>) -> f64 {
    (0..b.len())
        .filter(|&i| a.dot(&DVector::from_column_slice(b.particle(i))) < 0.0)
        .fold(0.0, |v, i| v + b.weights()[i])
}

/// The selections behind Proposition 1, on rounds after the first. In the isotropic first
/// round every central cut removes about half the mass, so any candidate is as good as the
/// argmax and the statistical tests above cannot tell a broken selection from a working one.
/// After 3 to 6 constraints the candidates' scores spread (checked: the best beats the first
/// candidate and the worst by clear margins in most trials), and EVR's query must attain the
/// max of `min(V(a), V(−a))` over its candidates (eq. 3) and the teacher's the max of `V(a)`
/// (eq. 4), with `V` computed here from the particles. Freed from hedging, the teacher's cut
/// then removes well over half the mass (§5: the objectives differ only in later rounds).
#[test]
fn after_the_first_round_evr_and_the_teacher_take_the_argmax_of_their_scores() {
    let settings = QuerySettings::default();
    let (d, n, trials) = (8, 600, 12);
    let (mut evr_spread, mut teacher_spread, mut teacher_removes_more) = (0, 0, 0);
    for t in 0..trials {
        let (b, target) = taught(d, n, t, 3 + t as usize % 4);
        let select = rng(d, n, t, "select");
        let balanced = |a: &DVector<f64>| removed(&b, a).min(removed(&b, &-a));
        let scores: Vec<f64> = evr_candidates(&b, &settings, &mut select.clone())
            .iter()
            .map(|(a, _)| balanced(a))
            .collect();
        let best = scores.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let worst = scores.iter().copied().fold(f64::INFINITY, f64::min);
        let q = select_evr(&b, &settings, &mut select.clone()).unwrap();
        assert!(
            (balanced(&q.direction) - best).abs() < 1e-12,
            "trial {t}: EVR's cut has min(V, V−) = {}, its best candidate {best}",
            balanced(&q.direction)
        );
        evr_spread += usize::from(best > scores[0] + 0.02 && best > worst + 0.2);

        let candidates = teacher_candidates(&b, &target, &settings, &mut select.clone());
        let masses: Vec<f64> = candidates.iter().map(|(a, _)| removed(&b, a)).collect();
        let most = masses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let least = masses.iter().copied().fold(f64::INFINITY, f64::min);
        let p = select_teacher(&b, &target, &settings, &mut select.clone()).unwrap();
        assert!(
            (removed(&b, &p.direction) - most).abs() < 1e-12,
            "trial {t}: the teacher's cut removes {}, its best candidate {most}",
            removed(&b, &p.direction)
        );
        assert!(p.direction.dot(&target) >= 0.0, "trial {t}: x* is cut off");
        teacher_spread += usize::from(most > masses[0] + 0.02 && most > least + 0.2);
        teacher_removes_more += usize::from(most > 0.6);
    }
    eprintln!(
        "of {trials} trials: EVR scores spread in {evr_spread}, the teacher's in \
         {teacher_spread}; the teacher removes over 0.6 in {teacher_removes_more}"
    );
    assert!(evr_spread >= trials as usize * 3 / 4, "EVR: {evr_spread}");
    assert!(
        teacher_spread >= trials as usize * 3 / 4,
        "teacher: {teacher_spread}"
    );
    assert!(
        teacher_removes_more >= trials as usize * 3 / 4,
        "teacher over 0.6: {teacher_removes_more}"
    );
}
