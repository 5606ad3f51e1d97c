//! The power of a study's claims (`tomteach study power`): how often each claim PASSes
//! over simulated studies of a number of teams, with a binomial 95% interval — what a
//! researcher asks before recruiting anyone.
//!
//! A simulated study's verdicts are a list of (claim, teams, verdict) ([`SimVerdicts`],
//! one file `sims/<index>.csv` each); [`tally`] counts them over the simulations into
//! [`PowerRow`]s (`power.csv`).

use std::collections::BTreeMap;

use super::stats::Verdict;

/// The standard normal's 97.5% quantile, for a two-sided 95% interval.
const Z: f64 = 1.959_963_984_540_054;

/// The Wilson score interval (Wilson 1927) of a binomial proportion, `k` successes of `n`
/// trials, at 95%: with `p̂ = k/n` and `z = 1.95996…` (the normal's 97.5% quantile),
///
/// ```text
///            p̂ + z²/(2n)            z    ┌ p̂(1 − p̂)    z²  ┐½
///   centre = ───────────,  half = ─────── │ ──────── + ───── │
///            1 + z²/n              1 + z²/n └    n        4n²  ┘
/// ```
///
/// and the interval is `centre ± half`. Unlike the normal approximation `p̂ ± z√(p̂(1−p̂)/n)`
/// it stays inside [0, 1] and does not shrink to a point at `p̂ = 0` or 1, where a power
/// analysis often is (a claim that passed in every one of 20 simulated studies has a lower
/// bound of 0.84, not 1). `None` for `n = 0`.
pub fn wilson(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 || k > n {
        return None;
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2 = Z * Z;
    let denominator = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denominator;
    let half = Z / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// One verdict of one simulated study: claim `claim` (its key, `p1`, …) on its first
/// `teams` teams.
#[derive(Debug, Clone, PartialEq)]
pub struct SimVerdict {
    pub claim: String,
    pub teams: usize,
    pub verdict: Verdict,
}

/// A simulated study's verdicts, each claim at each team count.
pub type SimVerdicts = Vec<SimVerdict>;

const SIM_COLUMNS: [&str; 3] = ["claim", "teams", "verdict"];

/// A simulated study's verdicts as CSV (`claim,teams,verdict`, the verdict as `claims.md`
/// writes it: PASS, FAIL, INCONCLUSIVE, NOT APPLICABLE).
pub fn sim_csv(verdicts: &[SimVerdict]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(SIM_COLUMNS).expect("writing to memory");
    for v in verdicts {
        w.write_record([
            v.claim.clone(),
            v.teams.to_string(),
            v.verdict.label().into(),
        ])
        .expect("writing to memory");
    }
    w.into_inner().expect("writing to memory")
}

fn verdict_of(label: &str) -> Option<Verdict> {
    [
        Verdict::Pass,
        Verdict::Fail,
        Verdict::Inconclusive,
        Verdict::NotApplicable,
    ]
    .into_iter()
    .find(|v| v.label() == label)
}

/// Parses what [`sim_csv`] wrote; what is not that is told with its line.
pub fn parse_sim_csv(bytes: &[u8]) -> Result<SimVerdicts, String> {
    let bad = |line: usize, what: String| format!("line {line}: {what}");
    let mut r = csv::Reader::from_reader(bytes);
    let header = r.headers().map_err(|e| bad(1, e.to_string()))?;
    if header.iter().ne(SIM_COLUMNS) {
        return Err(bad(
            1,
            format!("the header is not {}", SIM_COLUMNS.join(",")),
        ));
    }
    let mut out = Vec::new();
    for (i, record) in r.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(line, e.to_string()))?;
        let teams = (record[1].parse::<usize>())
            .map_err(|_| bad(line, format!("teams `{}` is not a count", &record[1])))?;
        let verdict = verdict_of(&record[2])
            .ok_or_else(|| bad(line, format!("`{}` is not a verdict", &record[2])))?;
        out.push(SimVerdict {
            claim: record[0].to_string(),
            teams,
            verdict,
        });
    }
    Ok(out)
}

/// A claim's power at a number of teams, over the simulated studies.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerRow {
    pub claim: String,
    pub teams: usize,
    pub sims: usize,
    pub pass: usize,
    pub fail: usize,
    pub inconclusive: usize,
    pub not_applicable: usize,
    /// `pass / (sims − not_applicable)` with its Wilson 95% interval ([`wilson`]); `None`
    /// where the claim applies to no simulated study (a claim whose data a simulation
    /// cannot make, such as the workload claim without TLX).
    pub power: Option<(f64, f64, f64)>,
}

/// Counts `sims`' verdicts into one row per claim and team count: the claims in the order
/// the first simulation lists them, the team counts in increasing order.
pub fn tally(sims: &[SimVerdicts]) -> Vec<PowerRow> {
    let mut claims: Vec<String> = Vec::new();
    let mut counts: BTreeMap<(usize, usize), [usize; 4]> = BTreeMap::new();
    for sim in sims {
        for v in sim {
            let c = match claims.iter().position(|c| *c == v.claim) {
                Some(c) => c,
                None => {
                    claims.push(v.claim.clone());
                    claims.len() - 1
                }
            };
            let slot = match v.verdict {
                Verdict::Pass => 0,
                Verdict::Fail => 1,
                Verdict::Inconclusive => 2,
                Verdict::NotApplicable => 3,
            };
            counts.entry((c, v.teams)).or_default()[slot] += 1;
        }
    }
    (counts.into_iter())
        .map(|((c, teams), [pass, fail, inconclusive, not_applicable])| {
            let applies = pass + fail + inconclusive;
            PowerRow {
                claim: claims[c].clone(),
                teams,
                sims: applies + not_applicable,
                pass,
                fail,
                inconclusive,
                not_applicable,
                power: wilson(pass, applies).map(|(lo, hi)| (pass as f64 / applies as f64, lo, hi)),
            }
        })
        .collect()
}

/// `power.csv`: `claim,teams,sims,pass,fail,inconclusive,not_applicable,power,lo,hi`
/// (the last three empty where the claim applies to no simulated study).
pub fn power_csv(rows: &[PowerRow]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "claim",
        "teams",
        "sims",
        "pass",
        "fail",
        "inconclusive",
        "not_applicable",
        "power",
        "lo",
        "hi",
    ])
    .expect("writing to memory");
    for r in rows {
        let (power, lo, hi) = match r.power {
            Some((p, lo, hi)) => (format!("{p:?}"), format!("{lo:?}"), format!("{hi:?}")),
            None => Default::default(),
        };
        w.write_record([
            r.claim.clone(),
            r.teams.to_string(),
            r.sims.to_string(),
            r.pass.to_string(),
            r.fail.to_string(),
            r.inconclusive.to_string(),
            r.not_applicable.to_string(),
            power,
            lo,
            hi,
        ])
        .expect("writing to memory");
    }
    w.into_inner().expect("writing to memory")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Table I: 81 of 263 → [0.2553, 0.3662]; 15 of 148 → [0.0624,
        // 0.1605]; 0 of 10 → [0, 0.2775]; 10 of 10 → [0.7225, 1].
        let near = |(lo, hi): (f64, f64), (a, b): (f64, f64)| {
            assert!((lo - a).abs() < 5e-5 && (hi - b).abs() < 5e-5, "{lo} {hi}");
        };
        near(wilson(81, 263).unwrap(), (0.2553, 0.3662));
        near(wilson(15, 148).unwrap(), (0.0624, 0.1605));
        near(wilson(0, 10).unwrap(), (0.0, 0.2775));
        near(wilson(10, 10).unwrap(), (0.7225, 1.0));
        assert_eq!(wilson(0, 0), None);
    }

    #[test]
    fn a_tally_counts_each_claim_at_each_team_count_and_round_trips() {
        let v = |claim: &str, teams, verdict| SimVerdict {
            claim: claim.into(),
            teams,
            verdict,
        };
        let sims = vec![
            vec![
                v("p1", 8, Verdict::Pass),
                v("p1", 4, Verdict::Inconclusive),
                v("workload", 4, Verdict::NotApplicable),
            ],
            vec![
                v("p1", 8, Verdict::Pass),
                v("p1", 4, Verdict::Pass),
                v("workload", 4, Verdict::NotApplicable),
            ],
        ];
        let rows = tally(&sims);
        assert_eq!(rows.len(), 3);
        assert_eq!((rows[0].claim.as_str(), rows[0].teams), ("p1", 4));
        assert_eq!((rows[0].pass, rows[0].inconclusive), (1, 1));
        assert_eq!(rows[0].power.unwrap().0, 0.5);
        assert_eq!(rows[1].power.unwrap().0, 1.0);
        assert_eq!((rows[2].not_applicable, rows[2].power), (2, None));
        let csv = String::from_utf8(power_csv(&rows)).unwrap();
        assert!(csv.contains("\nworkload,4,2,0,0,0,2,,,\n"), "{csv}");

        assert_eq!(parse_sim_csv(&sim_csv(&sims[0])).unwrap(), sims[0]);
        let e = parse_sim_csv(b"claim,teams,verdict\np1,four,PASS\n").unwrap_err();
        assert_eq!(e, "line 2: teams `four` is not a count");
        let e = parse_sim_csv(b"claim,teams\np1,4\n").unwrap_err();
        assert!(e.starts_with("line 1: the header"), "{e}");
    }
}
