use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4};

use nalgebra::DMatrix;

use super::*;
use crate::core::rejuvenation::Rejuvenation;
use crate::core::rng::rng_from_seed;

/// A belief of the unit columns `points` with `weights`.
fn belief(points: &[&[f64]], weights: &[f64]) -> Belief {
    let d = points[0].len();
    let m = DMatrix::from_fn(d, points.len(), |r, c| points[c][r]);
    Belief::from_particles(m, weights.to_vec(), 0, Rejuvenation::default()).unwrap()
}

/// Four particles: e₁, e₂, their bisector and e₃, a quarter each; the mean is
/// (¼ + s/4, ¼ + s/4, ¼) with s = 1/√2.
fn four() -> Belief {
    let s = FRAC_1_SQRT_2;
    belief(
        &[
            &[1.0, 0.0, 0.0],
            &[0.0, 1.0, 0.0],
            &[s, s, 0.0],
            &[0.0, 0.0, 1.0],
        ],
        &[0.25; 4],
    )
}

fn probe(kind: ProbeKind, pairs: Vec<Vec<f64>>) -> Probe {
    Probe {
        number: 1,
        seat: 0,
        kind,
        at: Moment::Handoff,
        round: 3,
        pairs,
    }
}

#[test]
fn a_schedule_reads_and_writes_kind_at_moment() {
    let s: Schedule = "weights@handoff, prediction@end,ranking@every:4"
        .parse()
        .unwrap();
    assert_eq!(
        s.0,
        vec![
            (ProbeKind::Weights, Moment::Handoff),
            (ProbeKind::Prediction, Moment::End),
            (ProbeKind::Ranking, Moment::Every(4)),
        ]
    );
    assert_eq!(
        s.to_string(),
        "weights@handoff,prediction@end,ranking@every:4"
    );
    assert_eq!(
        s.due(Moment::Every(4)).collect::<Vec<_>>(),
        [ProbeKind::Ranking]
    );
    assert_eq!(
        s.due(Moment::Handoff).collect::<Vec<_>>(),
        [ProbeKind::Weights]
    );
    assert_eq!(
        s.due(Moment::End).collect::<Vec<_>>(),
        [ProbeKind::Prediction]
    );
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(json, r#""weights@handoff,prediction@end,ranking@every:4""#);
    assert_eq!(serde_json::from_str::<Schedule>(&json).unwrap(), s);
    assert!("".parse::<Schedule>().unwrap().is_empty());
    let e = |s: &str| s.parse::<Schedule>().unwrap_err().to_string();
    assert_eq!(
        e("weights"),
        "'weights' is not KIND@WHEN (e.g. weights@handoff)"
    );
    assert_eq!(
        e("beliefs@end"),
        "'beliefs' is not a probe: write weights, ranking or prediction"
    );
    assert!(e("weights@every:0").starts_with("'every:0' is not a moment"));
    assert!(e("weights@lunch").starts_with("'lunch' is not a moment"));
    assert_eq!(
        e("weights@end,weights@end"),
        "'weights@end' is listed twice"
    );
}

#[test]
fn an_answer_that_does_not_fit_its_probe_is_named() {
    let w = probe(ProbeKind::Weights, Vec::new());
    let check = |a: ProbeAnswer, p: &Probe| a.check(p, 3).map_err(|e| e.to_string());
    let weights = |w: &[f64]| ProbeAnswer::Weights {
        weights: w.to_vec(),
    };
    assert_eq!(check(weights(&[0.5, -0.2, 1.0]), &w), Ok(()));
    assert_eq!(
        check(weights(&[0.5, -0.2]), &w),
        Err("2 values, one per feature (3) or pair is needed".into())
    );
    assert!(check(weights(&[0.0; 3]), &w).is_err(), "all zero");
    assert!(check(weights(&[1.5, 0.0, 0.0]), &w).is_err(), "above +1");
    assert!(check(weights(&[f64::NAN, 0.1, 0.0]), &w).is_err());
    assert_eq!(
        check(
            ProbeAnswer::Ranking {
                ranks: vec![1, 2, 3]
            },
            &w
        ),
        Err("a weights probe is up, not a ranking one".into())
    );
    let r = probe(ProbeKind::Ranking, Vec::new());
    let ranks = |r: &[usize]| ProbeAnswer::Ranking { ranks: r.to_vec() };
    assert_eq!(check(ranks(&[3, 1, 2]), &r), Ok(()));
    for bad in [&[1, 1, 2][..], &[0, 1, 2], &[1, 2, 4]] {
        assert_eq!(
            check(ranks(bad), &r),
            Err("the ranks are not 1 to 3, each once".into()),
            "{bad:?}"
        );
    }
    let p = probe(ProbeKind::Prediction, vec![vec![1.0, 0.0, 0.0]; 2]);
    let say = |c: &[(bool, u8)]| ProbeAnswer::Prediction {
        choices: (c.iter())
            .map(|&(a, confidence)| Predicted { a, confidence })
            .collect(),
    };
    assert_eq!(check(say(&[(true, 50), (false, 100)]), &p), Ok(()));
    assert!(check(say(&[(true, 49), (false, 100)]), &p).is_err());
    assert!(check(say(&[(true, 80), (false, 101)]), &p).is_err());
    assert!(check(say(&[(true, 80)]), &p).is_err(), "one per pair");
}

#[test]
fn each_answer_is_scored_as_computed_by_hand() {
    let b = four();
    let s = FRAC_1_SQRT_2;
    // Weights (+1, 0, 0): distances 0, π/2, π/4, π/2 a quarter each.
    let w = probe(ProbeKind::Weights, Vec::new());
    let answer = ProbeAnswer::Weights {
        weights: vec![0.5, 0.0, 0.0],
    };
    let ProbeScore::Weights { emd, angle } = score(&answer, &w, &b) else {
        panic!()
    };
    assert!(
        (emd - (2.0 * FRAC_PI_2 + FRAC_PI_4) / 4.0).abs() < 1e-15,
        "{emd}"
    );
    // The mean (m, m, ¼) with m = (1 + s)/4: cos θ = m / ‖mean‖.
    let m = (1.0 + s) / 4.0;
    let by_hand = (m / (2.0 * m * m + 1.0 / 16.0).sqrt()).acos();
    assert!((angle.unwrap() - by_hand).abs() < 1e-12);
    // Ranking: |x̄| = (m, m, ¼), m > ¼, so features 1 and 2 tie above 3. Ranks (1, 2, 3):
    // pairs (1,2) tied in the belief, (1,3) and (2,3) concordant: τ_b = 2 / √(3·2).
    let r = probe(ProbeKind::Ranking, Vec::new());
    let ranked = |ranks: Vec<usize>| match score(&ProbeAnswer::Ranking { ranks }, &r, &b) {
        ProbeScore::Ranking { tau } => tau.unwrap(),
        _ => panic!(),
    };
    assert!((ranked(vec![1, 2, 3]) - 2.0 / 6f64.sqrt()).abs() < 1e-15);
    assert!((ranked(vec![3, 2, 1]) + 2.0 / 6f64.sqrt()).abs() < 1e-15);
    // Prediction, A − B = e₃ − e₁: only e₃ (¼) prefers A, e₁ and the bisector B, e₂
    // sits on the cut (half of ¼): P(A) = ¼ + ⅛ = 0.375. Predicting B at 70 % is right,
    // Brier (0.7 − 0.625)²; predicting A at 90 %, wrong, (0.9 − 0.375)².
    let pair = vec![-1.0, 0.0, 1.0];
    let p = probe(ProbeKind::Prediction, vec![pair.clone(), pair]);
    let said = ProbeAnswer::Prediction {
        choices: vec![
            Predicted {
                a: false,
                confidence: 70,
            },
            Predicted {
                a: true,
                confidence: 90,
            },
        ],
    };
    let ProbeScore::Prediction { accuracy, brier } = score(&said, &p, &b) else {
        panic!()
    };
    assert_eq!(accuracy, Some(0.5));
    let by_hand = ((0.7f64 - 0.625).powi(2) + (0.9f64 - 0.375).powi(2)) / 2.0;
    assert!((brier - by_hand).abs() < 1e-15, "{brier}");
}

#[test]
fn a_noiseless_simulated_teacher_answers_its_models_mean_and_its_score_is_by_hand() {
    // The teacher's model: all its mass at e₁. Its answer to a weights probe is e₁, so the
    // measured model error against the learner's belief is the one worked out above.
    let model = belief(&[&[1.0, 0.0, 0.0]], &[1.0]);
    let w = probe(ProbeKind::Weights, Vec::new());
    let mut rng = rng_from_seed(7);
    let answer = simulated_answer(&w, &model, None, &mut rng);
    assert_eq!(
        answer,
        ProbeAnswer::Weights {
            weights: vec![1.0, 0.0, 0.0]
        }
    );
    assert_eq!(answer, model_answer(&w, &model));
    let ProbeScore::Weights { emd, .. } = score(&answer, &w, &four()) else {
        panic!()
    };
    assert!((emd - (2.0 * FRAC_PI_2 + FRAC_PI_4) / 4.0).abs() < 1e-15);
    // Its ranking puts e₁ first and breaks the tie of the others by feature order; its
    // prediction picks the side of e₁ at the model's own probability (all of it).
    let r = probe(ProbeKind::Ranking, Vec::new());
    assert_eq!(
        simulated_answer(&r, &model, None, &mut rng),
        ProbeAnswer::Ranking {
            ranks: vec![1, 2, 3]
        }
    );
    let p = probe(ProbeKind::Prediction, vec![vec![-1.0, 0.0, 1.0]]);
    assert_eq!(
        simulated_answer(&p, &model, None, &mut rng),
        ProbeAnswer::Prediction {
            choices: vec![Predicted {
                a: false,
                confidence: 100
            }]
        }
    );
}

#[test]
fn a_noisy_teachers_answers_scatter_with_one_over_beta_and_always_fit() {
    let model = four();
    let w = probe(ProbeKind::Weights, Vec::new());
    let mut rng = rng_from_seed(11);
    let exact = match model_answer(&w, &model) {
        ProbeAnswer::Weights { weights } => weights,
        _ => panic!(),
    };
    let spread = |beta: f64, rng: &mut crate::core::rng::TeachRng| {
        let mut total = 0.0;
        for _ in 0..200 {
            let a = simulated_answer(&w, &model, Some(beta), rng);
            assert_eq!(a.check(&w, 3), Ok(()));
            let ProbeScore::Weights { angle, .. } = score(&a, &w, &model) else {
                panic!()
            };
            total += angle.unwrap();
        }
        total / 200.0
    };
    let (precise, loose) = (spread(50.0, &mut rng), spread(2.0, &mut rng));
    assert!(precise < 0.05 && loose > 0.2, "{precise} {loose}");
    assert_eq!(exact.iter().fold(0.0f64, |m, x| m.max(x.abs())), 1.0);
}

#[test]
fn a_predictions_pairs_are_seeded_and_at_two_decimals() {
    let draw = |seed| {
        Probe::new(
            1,
            1,
            ProbeKind::Prediction,
            Moment::End,
            9,
            4,
            &mut rng_from_seed(seed),
        )
    };
    let p = draw(3);
    assert_eq!(p, draw(3));
    assert_ne!(p.pairs, draw(4).pairs);
    assert_eq!(p.pairs.len(), PREDICTION_PAIRS);
    for pair in &p.pairs {
        assert_eq!(pair.len(), 4);
        assert!(pair
            .iter()
            .all(|x| (x * 100.0 - (x * 100.0).round()).abs() < 1e-9));
    }
    let weights = Probe::new(
        1,
        1,
        ProbeKind::Weights,
        Moment::End,
        9,
        4,
        &mut rng_from_seed(3),
    );
    assert!(weights.pairs.is_empty());
}
