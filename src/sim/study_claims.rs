//! The human study's claims, checked on people's data (`study report`) or on simulated
//! studies (`study power`), in the verdict format of `sim`'s `claims.md`.
//!
//! Every team meets every condition, so each comparison is **paired within teams**: a
//! team's value in one condition minus its value in the other, with the Student-t 95%
//! interval of the mean difference over the teams that played both (`n − 1` degrees of
//! freedom; [`Interval::paired`], which is `scipy.stats.ttest_rel`'s interval). A team's
//! value in a block is its quantity averaged over the block's rounds `1..=T` (the prior,
//! round 0, is the same draw in every condition and is left out).
//!
//! * **P1**: every teacher-guided condition (no statement, mean, ToM-2) has a higher
//!   alignment than EVR.
//! * **Order**: ToM-2 > Mean > no statement in alignment (the paper's order, without
//!   Ideal, which people cannot be).
//! * **ToM-2 vs Mean**: ToM-2's modelled model error is lower than Mean's (Eq. 9 chooses
//!   the statement that minimises it).
//! * **Workload**: raw TLX is higher with statements (the mean of a team's Mean and ToM-2
//!   blocks) than without (its no-statement block): each statement is an interruption
//!   (the paper's Sec. 6.2). A team's TLX in a block is its participants' mean.
//! * **Position**: alignment in a team's last block is higher than in its first, whatever
//!   their conditions — learning across blocks, which the balanced order spreads evenly
//!   over the conditions but which a PASS here says is there.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::claims::Claim;
use super::condition::Condition;
use super::report::Stat;
use super::stats::{Interval, Verdict};

/// One condition block of one team, as the claims read it.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamBlock {
    pub team: String,
    pub condition: Condition,
    /// The block's place in the team's order, from 1.
    pub position: usize,
    /// The learner's alignment after each round `1..=T`.
    pub alignment: Vec<f64>,
    /// The mean over the seats of their modelled model error after each round `1..=T`
    /// (`None` without models: EVR).
    pub model_error: Vec<Option<f64>>,
    /// The block's raw TLX, the mean over the team's participants who handed it in.
    pub workload: Option<f64>,
}

impl TeamBlock {
    fn mean_alignment(&self) -> Option<f64> {
        mean(&self.alignment)
    }

    fn mean_model_error(&self) -> Option<f64> {
        let v: Option<Vec<f64>> = self.model_error.iter().copied().collect();
        v.and_then(|v| mean(&v))
    }
}

fn mean(v: &[f64]) -> Option<f64> {
    Stat::of(v).map(|s| s.mean)
}

/// One paired comparison of a claim: `a − b` over the teams that have both.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// `tom2 − evr`, `last − first`, …
    pub label: String,
    /// `alignment`, `model_error` or `workload`.
    pub quantity: &'static str,
    /// The per-team differences, by team code.
    pub diffs: BTreeMap<String, f64>,
    pub interval: Option<Interval>,
}

impl Comparison {
    pub fn verdict(&self) -> Verdict {
        self.interval.map_or(Verdict::Inconclusive, |i| i.verdict())
    }

    fn line(&self) -> String {
        match &self.interval {
            Some(i) => format!(
                "- {} ({}): {} → {}{}\n",
                self.label,
                self.quantity.replace('_', " "),
                i.describe(),
                i.verdict().label(),
                match (i.verdict(), i.trials_needed()) {
                    (Verdict::Inconclusive, Some(k)) =>
                        format!(" (about {k} teams would decide it at this spread)"),
                    _ => String::new(),
                }
            ),
            None => format!(
                "- {} ({}): no team has both\n",
                self.label,
                self.quantity.replace('_', " ")
            ),
        }
    }
}

/// A checked claim and the comparisons it is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyClaim {
    /// A short stable key (`p1`, `order`, `tom2_vs_mean`, `workload`, `position`).
    pub key: &'static str,
    pub claim: Claim,
    pub comparisons: Vec<Comparison>,
}

/// Per team: its block in `c`.
fn by_team(blocks: &[TeamBlock], c: Condition) -> BTreeMap<&str, &TeamBlock> {
    (blocks.iter())
        .filter(|b| b.condition == c)
        .map(|b| (b.team.as_str(), b))
        .collect()
}

fn paired(
    label: String,
    quantity: &'static str,
    a: &BTreeMap<&str, f64>,
    b: &BTreeMap<&str, f64>,
) -> Comparison {
    let diffs: BTreeMap<String, f64> = (a.iter())
        .filter_map(|(team, x)| b.get(team).map(|y| (team.to_string(), x - y)))
        .collect();
    let v: Vec<f64> = diffs.values().copied().collect();
    Comparison {
        label,
        quantity,
        interval: Interval::paired(&v),
        diffs,
    }
}

fn values(
    blocks: &[TeamBlock],
    c: Condition,
    f: impl Fn(&TeamBlock) -> Option<f64>,
) -> BTreeMap<&str, f64> {
    (by_team(blocks, c).into_iter())
        .filter_map(|(t, b)| f(b).map(|v| (t, v)))
        .collect()
}

/// A condition's name in the claims and under the questionnaires' panels.
pub fn label(c: Condition) -> &'static str {
    match c {
        Condition::Evr => "EVR",
        Condition::Uninformed => "no statement",
        Condition::Mean => "Mean",
        Condition::Tom2 => "ToM-2",
        other => other.name(),
    }
}

/// The claim made of `comparisons`, or NOT APPLICABLE with `missing` when a condition it
/// needs is not in the study.
fn claim(
    key: &'static str,
    name: &str,
    present: &[Condition],
    needs: &[Condition],
    comparisons: impl FnOnce() -> Vec<Comparison>,
) -> StudyClaim {
    let absent: Vec<&str> = (needs.iter())
        .filter(|c| !present.contains(c))
        .map(|c| label(*c))
        .collect();
    if !absent.is_empty() {
        return StudyClaim {
            key,
            claim: Claim {
                name: name.into(),
                verdict: Verdict::NotApplicable,
                detail: format!("- the study has no {} block\n", absent.join(", no ")),
            },
            comparisons: Vec::new(),
        };
    }
    let comparisons = comparisons();
    let verdict = Verdict::all(comparisons.iter().map(Comparison::verdict));
    let detail: String = comparisons.iter().map(Comparison::line).collect();
    StudyClaim {
        key,
        claim: Claim {
            name: name.into(),
            verdict,
            detail,
        },
        comparisons,
    }
}

/// The study's claims on `blocks` (condition blocks only; practice is not analysed).
/// `workload` is false where the data holds no TLX (a simulated study): that claim is
/// then NOT APPLICABLE.
pub fn check(blocks: &[TeamBlock]) -> Vec<StudyClaim> {
    use Condition::{Evr, Mean, Tom2, Uninformed};
    let mut present: Vec<Condition> = blocks.iter().map(|b| b.condition).collect();
    present.sort_by_key(|c| c.name());
    present.dedup();
    if present.is_empty() {
        // No team yet: every claim undecided ("no team has both"), none ruled out.
        present = vec![Evr, Uninformed, Mean, Tom2];
    }
    let align = |c| values(blocks, c, TeamBlock::mean_alignment);
    let emd = |c| values(blocks, c, TeamBlock::mean_model_error);
    let tlx = |c| values(blocks, c, |b| b.workload);
    let versus = |a: Condition,
                  b: Condition,
                  q: &'static str,
                  x: &BTreeMap<&str, f64>,
                  y: &BTreeMap<&str, f64>| {
        paired(format!("{} − {}", label(a), label(b)), q, x, y)
    };
    let mut claims = Vec::new();
    let guided: Vec<Condition> = [Uninformed, Mean, Tom2]
        .into_iter()
        .filter(|c| present.contains(c))
        .collect();
    let p1_needs = if guided.is_empty() {
        vec![Evr, Uninformed]
    } else {
        vec![Evr]
    };
    claims.push(claim(
        "p1",
        "P1: teacher-guided conditions above EVR in alignment",
        &present,
        &p1_needs,
        || {
            guided
                .iter()
                .map(|&c| versus(c, Evr, "alignment", &align(c), &align(Evr)))
                .collect()
        },
    ));
    claims.push(claim(
        "order",
        "Order: ToM-2 > Mean > no statement in alignment",
        &present,
        &[Tom2, Mean, Uninformed],
        || {
            vec![
                versus(Tom2, Mean, "alignment", &align(Tom2), &align(Mean)),
                versus(
                    Mean,
                    Uninformed,
                    "alignment",
                    &align(Mean),
                    &align(Uninformed),
                ),
            ]
        },
    ));
    claims.push(claim(
        "tom2_vs_mean",
        "ToM-2 vs Mean: ToM-2's model error lower",
        &present,
        &[Tom2, Mean],
        || vec![versus(Mean, Tom2, "model_error", &emd(Mean), &emd(Tom2))],
    ));
    let any_tlx = blocks.iter().any(|b| b.workload.is_some());
    let mut workload = claim(
        "workload",
        "Workload: raw TLX higher with statements than without",
        &present,
        &[Uninformed],
        || {
            let with: Vec<BTreeMap<&str, f64>> = [Mean, Tom2]
                .into_iter()
                .filter(|c| present.contains(c))
                .map(tlx)
                .collect();
            let mut both: BTreeMap<&str, f64> = BTreeMap::new();
            if let Some(first) = with.first() {
                for (team, x) in first {
                    let all: Option<Vec<f64>> = with.iter().map(|m| m.get(team).copied()).collect();
                    if let Some(v) = all {
                        both.insert(*team, mean(&v).unwrap_or(*x));
                    }
                }
            }
            vec![paired(
                "with statements − no statement".into(),
                "workload",
                &both,
                &tlx(Uninformed),
            )]
        },
    );
    if workload.claim.verdict != Verdict::NotApplicable
        && !(present.contains(&Mean) || present.contains(&Tom2))
    {
        workload.claim.verdict = Verdict::NotApplicable;
        workload.claim.detail = "- the study has no statement condition (Mean, ToM-2)\n".into();
        workload.comparisons.clear();
    } else if !any_tlx && !blocks.is_empty() {
        workload.claim.verdict = Verdict::NotApplicable;
        workload.claim.detail =
            "- no TLX after the blocks (the protocol asks none, or the study is simulated)\n"
                .into();
        workload.comparisons.clear();
    }
    claims.push(workload);
    // Position: each team's last block against its first.
    let mut first: BTreeMap<&str, f64> = BTreeMap::new();
    let mut last: BTreeMap<&str, (usize, f64)> = BTreeMap::new();
    for b in blocks {
        let Some(a) = b.mean_alignment() else {
            continue;
        };
        if b.position == 1 {
            first.insert(&b.team, a);
        }
        let e = last.entry(&b.team).or_insert((0, a));
        if b.position >= e.0 {
            *e = (b.position, a);
        }
    }
    let last: BTreeMap<&str, f64> = (last.into_iter())
        .filter(|(_, (p, _))| *p > 1)
        .map(|(t, (_, a))| (t, a))
        .collect();
    let mut position = claim(
        "position",
        "Position: alignment in the last block above the first (learning across blocks)",
        &present,
        &[],
        || vec![paired("last − first".into(), "alignment", &last, &first)],
    );
    position.claim.detail.push_str(
        "- a check, not a prediction: the design puts every condition in every position equally often, so learning does not favour a condition, but a PASS says the people learned across blocks\n",
    );
    claims.push(position);
    claims
}

/// The claims as Markdown, in `sim`'s `claims.md` format.
pub fn markdown(header: &str, claims: &[StudyClaim]) -> String {
    let mut s = format!(
        "# Claims checked on this study's data\n\n{header}\n\n\
         Each comparison is a mean per-team difference, oriented so that the claim says it is \
         positive (every team meets every condition: the comparison is paired within teams), \
         with its Student-t 95% confidence interval over the teams that played both (a \
         team's value is its block's quantity averaged over rounds 1..T). PASS: the interval \
         lies above 0; FAIL: below 0; INCONCLUSIVE: it contains 0, with the teams a decision \
         would take at the observed spread. A claim made of several comparisons passes when \
         all pass and fails when any fails.\n\n"
    );
    for c in claims {
        let _ = writeln!(
            s,
            "## {} — {}\n\n{}",
            c.claim.verdict.label(),
            c.claim.name,
            c.claim.detail
        );
    }
    s
}

/// `claims.csv`: one row per comparison, for a machine (`scipy.stats.ttest_rel` on the
/// exported tables gives the same interval).
pub fn comparisons_csv(claims: &[StudyClaim]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:?}")
        } else {
            String::new()
        }
    };
    w.write_record([
        "claim",
        "verdict",
        "comparison",
        "quantity",
        "teams",
        "mean",
        "se",
        "df",
        "lo",
        "hi",
        "comparison_verdict",
    ])
    .expect("writing to memory");
    for c in claims {
        for k in &c.comparisons {
            let i = k.interval;
            let f = |g: fn(&Interval) -> f64| i.as_ref().map_or(String::new(), |i| num(g(i)));
            w.write_record([
                c.key.to_string(),
                c.claim.verdict.label().to_string(),
                k.label.clone(),
                k.quantity.to_string(),
                k.diffs.len().to_string(),
                f(|i| i.mean),
                f(|i| i.se),
                f(|i| i.df),
                f(|i| i.lo),
                f(|i| i.hi),
                k.verdict().label().to_string(),
            ])
            .expect("writing to memory");
        }
    }
    w.into_inner().expect("writing to memory")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Team `t`'s block in `c` at `position`, its alignment `a` every round and model
    /// error `e` (none in EVR), TLX `w`.
    fn block(t: usize, c: Condition, position: usize, a: f64, e: f64, w: f64) -> TeamBlock {
        TeamBlock {
            team: format!("T{t:02}"),
            condition: c,
            position,
            alignment: vec![a; 3],
            model_error: vec![(c != Condition::Evr).then_some(e); 3],
            workload: Some(w),
        }
    }

    fn study(teams: usize, effect: f64) -> Vec<TeamBlock> {
        use Condition::*;
        let mut b = Vec::new();
        for t in 0..teams {
            // Noise that differs by team and does not cancel in the differences.
            let n = |k: usize| ((t * 7 + k * 3) % 5) as f64 * 0.01;
            b.push(block(t, Evr, 1, 0.3 + n(0), 0.0, 50.0 + n(1)));
            b.push(block(
                t,
                Uninformed,
                2,
                0.3 + effect + n(1),
                0.6 + n(2),
                40.0 + n(2),
            ));
            b.push(block(
                t,
                Mean,
                3,
                0.3 + 2.0 * effect + n(2),
                0.5 + n(3),
                45.0 + 10.0 * n(3),
            ));
            b.push(block(
                t,
                Tom2,
                4,
                0.3 + 3.0 * effect + n(3),
                0.4 + n(4),
                46.0 + 10.0 * n(4),
            ));
        }
        b
    }

    #[test]
    fn clear_effects_pass_and_none_stays_undecided() {
        let claims = check(&study(8, 0.1));
        let verdict = |k: &str| claims.iter().find(|c| c.key == k).unwrap().claim.verdict;
        for k in ["p1", "order", "tom2_vs_mean", "workload", "position"] {
            assert_eq!(verdict(k), Verdict::Pass, "{k}: {}", markdown("", &claims));
        }
        let p1 = &claims[0].comparisons;
        assert_eq!(p1.len(), 3);
        assert_eq!(p1[2].label, "ToM-2 − EVR");
        assert_eq!(p1[2].diffs.len(), 8);
        // ToM-2 − EVR is 0.3 on average plus the noise's difference.
        assert!((p1[2].interval.unwrap().mean - 0.3).abs() < 0.05);
        let reversed = check(&study(8, -0.1));
        assert_eq!(reversed[1].claim.verdict, Verdict::Fail);
    }

    #[test]
    fn a_study_without_a_condition_says_which_claims_do_not_apply() {
        let two: Vec<TeamBlock> = study(4, 0.1)
            .into_iter()
            .filter(|b| matches!(b.condition, Condition::Uninformed | Condition::Tom2))
            .collect();
        let claims = check(&two);
        let c = |k: &str| claims.iter().find(|c| c.key == k).unwrap();
        assert_eq!(c("p1").claim.verdict, Verdict::NotApplicable);
        assert!(c("p1").claim.detail.contains("no EVR block"));
        assert_eq!(c("order").claim.verdict, Verdict::NotApplicable);
        assert_eq!(c("tom2_vs_mean").claim.verdict, Verdict::NotApplicable);
        assert_ne!(c("workload").claim.verdict, Verdict::NotApplicable);
        let mut none = two.clone();
        none.iter_mut().for_each(|b| b.workload = None);
        assert_eq!(check(&none)[3].claim.verdict, Verdict::NotApplicable);
    }

    #[test]
    fn no_team_yet_leaves_every_claim_undecided() {
        let claims = check(&[]);
        assert_eq!(claims.len(), 5);
        for c in &claims {
            assert_eq!(c.claim.verdict, Verdict::Inconclusive, "{}", c.claim.name);
            assert!(
                c.claim.detail.contains("no team has both"),
                "{}",
                c.claim.detail
            );
        }
    }

    #[test]
    fn a_team_without_both_conditions_is_left_out_of_that_comparison() {
        let mut s = study(5, 0.1);
        s.retain(|b| !(b.team == "T00" && b.condition == Condition::Evr));
        let claims = check(&s);
        assert_eq!(claims[0].comparisons[0].diffs.len(), 4);
        assert_eq!(claims[1].comparisons[0].diffs.len(), 5);
        let csv = String::from_utf8(comparisons_csv(&claims)).unwrap();
        assert!(csv.starts_with("claim,verdict,comparison,quantity,teams,mean"));
        assert!(
            csv.contains("p1,PASS,no statement − EVR,alignment,4,"),
            "{csv}"
        );
    }
}
