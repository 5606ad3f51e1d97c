use super::*;
use crate::core::query::fixtures::{balanced, taught};
use crate::core::rng::rng_from_seed;

/// A prior, and beliefs that absorbed 4, 8 and 12 hard constraints toward a random target.
fn beliefs(d: usize, seed: u64) -> Vec<Belief> {
    taught(d, seed, 500, 800)
}

/// Remark 1: under the noiseless oracle, information gain and volume removal pick from
/// EVR's balanced-cut family: on the same candidates, each one's query has the largest
/// `min(V(a), V(−a))` there is.
#[test]
fn info_gain_and_volume_removal_pick_the_balanced_cut_under_the_noiseless_oracle() {
    let settings = QuerySettings::default();
    for seed in 0..6 {
        for b in beliefs([3, 8, 20][seed as usize % 3], seed) {
            let rng = rng_from_seed(seed);
            let candidates = evr_candidates(&b, &settings, &mut rng.clone());
            let top = candidates
                .iter()
                .map(|(a, _)| balanced(&b, a))
                .fold(f64::NEG_INFINITY, f64::max);
            let evr = select_evr(&b, &settings, &mut rng.clone()).unwrap();
            for rule in [AcquisitionRule::InfoGain, AcquisitionRule::VolumeRemoval] {
                let none = ResponseModel::NOISELESS;
                let q = select(rule, &b, &none, &settings, &mut rng.clone()).unwrap();
                assert!(candidates.iter().any(|(a, _)| *a == q.direction));
                let cut = balanced(&b, &q.direction);
                assert!((cut - top).abs() < 1e-9, "{rule}: {cut} vs {top}");
                assert!(
                    (cut - evr.score).abs() < 1e-9,
                    "{rule}: {cut} vs EVR {}",
                    evr.score
                );
                // The score is the closed form of the remark.
                let v = q.removed_mass;
                let want = match rule {
                    AcquisitionRule::InfoGain => entropy(&[v, 1.0 - v]),
                    _ => 2.0 * v * (1.0 - v),
                };
                assert!(
                    (q.score - want).abs() < 1e-9,
                    "{rule}: {} vs {want}",
                    q.score
                );
            }
        }
    }
}

/// With a noisy teacher the answer noise `Σ w H(p_i)` enters information gain, and the
/// expected-entropy identity `I = H(p̄) − E H(p)` holds on the chosen query.
#[test]
fn info_gain_is_the_mutual_information_of_the_answer() {
    let settings = QuerySettings::default();
    let response = ResponseModel {
        rationality: Some(4.0),
        tie: 0.1,
    };
    let b = beliefs(6, 3).pop().unwrap();
    let q = select(
        AcquisitionRule::InfoGain,
        &b,
        &response,
        &settings,
        &mut rng_from_seed(9),
    )
    .unwrap();
    let mut mean = [0.0; 3];
    let mut noise = 0.0;
    for (i, &w) in b.weights().iter().enumerate() {
        let s = q.direction.dot(&DVector::from_column_slice(b.particle(i)));
        let p = response.probabilities(s);
        for (m, p) in mean.iter_mut().zip(p) {
            *m += w * p;
        }
        noise += w * entropy(&p);
    }
    let mi = entropy(&mean) - noise;
    assert!((q.score - mi).abs() < 1e-9, "{} vs {mi}", q.score);
    assert!(mi > 0.0 && mi < 3f64.ln());
}

/// Every rule returns a unit direction of the belief's dimension, with its removed mass,
/// and the same generator state gives the same query.
#[test]
fn every_rule_gives_a_unit_query_deterministically() {
    let settings = QuerySettings::default();
    let response = ResponseModel {
        rationality: Some(10.0),
        tie: 0.0,
    };
    for b in beliefs(8, 1) {
        for rule in AcquisitionRule::ALL {
            let one = select(rule, &b, &response, &settings, &mut rng_from_seed(4)).unwrap();
            let two = select(rule, &b, &response, &settings, &mut rng_from_seed(4)).unwrap();
            assert_eq!(one, two, "{rule}");
            assert_eq!(one.direction.len(), 8);
            assert!((one.direction.norm() - 1.0).abs() < 1e-12, "{rule}");
            assert!((one.removed_mass - b.removed_mass(&one.direction)).abs() < 1e-12);
            assert!(
                one.score.is_finite() && one.score >= 0.0,
                "{rule}: {}",
                one.score
            );
        }
    }
}

/// The committee's disagreement is the share of ordered member pairs that answer
/// differently: for a noiseless committee split `m` to `K − m`, `2m(K − m)/(K(K − 1))`.
#[test]
fn disagreement_counts_the_split_committee() {
    let b = beliefs(5, 2).remove(0);
    let a = uniform_point(5, &mut rng_from_seed(1));
    let committee: Vec<usize> = (0..COMMITTEE).collect();
    let m = committee
        .iter()
        .filter(|&&i| a.dot(&DVector::from_column_slice(b.particle(i))) >= 0.0)
        .count() as f64;
    let k = COMMITTEE as f64;
    let got = disagreement(
        &b,
        &[(a, Origin::Random)],
        &committee,
        &ResponseModel::NOISELESS,
    );
    assert!((got[0] - 2.0 * m * (k - m) / (k * (k - 1.0))).abs() < 1e-12);
}

#[test]
fn rule_names_round_trip() {
    for rule in AcquisitionRule::ALL {
        assert_eq!(rule.name().parse::<AcquisitionRule>(), Ok(rule));
        let json = serde_json::to_string(&rule).unwrap();
        assert_eq!(json, format!("\"{}\"", rule.name()));
    }
    let err = "bald".parse::<AcquisitionRule>().unwrap_err();
    assert_eq!(err, UnknownRule("bald".into()));
    assert!(err.to_string().contains("info-gain"), "{err}");
}
