//! The words of the experimenter's overview that the host decides: whom or what the
//! session waits for.

use super::protocol::EmdProgress;

/// Whom the session waits for while it is `seat`'s (a person's) step: the person, while
/// they have not acted (`attached`: their terminal is; `ready`: they have read the hand-off
/// card); the host itself once they have (`computing`: the step is being computed, with a
/// full-belief EMD's progress when one runs) — never "waiting for Ana" while Ana waits for
/// the host.
pub fn waiting_for(
    seat: &str,
    attached: bool,
    ready: bool,
    computing: Option<Option<EmdProgress>>,
) -> String {
    match computing {
        Some(Some(p)) => format!(
            "computing {seat}'s step — exact EMD {}×{}, {:.0} of ~{:.0} s",
            p.sources,
            p.targets,
            p.elapsed_s,
            p.estimate_s.max(1.0)
        ),
        Some(None) => format!("computing {seat}'s step"),
        None if !attached => format!("waiting for {seat} — not connected"),
        None if !ready => format!("waiting for {seat} — hand-off card"),
        None => format!("waiting for {seat}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_being_computed_is_the_hosts_not_the_persons() {
        assert_eq!(waiting_for("Ana", true, true, None), "waiting for Ana");
        assert_eq!(
            waiting_for("Ana", false, false, None),
            "waiting for Ana — not connected"
        );
        assert_eq!(
            waiting_for("Ana", true, false, None),
            "waiting for Ana — hand-off card"
        );
        assert_eq!(
            waiting_for("Ana", true, true, Some(None)),
            "computing Ana's step"
        );
        let emd = EmdProgress {
            sources: 5000,
            targets: 4990,
            estimate_s: 31.6,
            elapsed_s: 12.2,
            progress: None,
        };
        assert_eq!(
            waiting_for("Ana", true, true, Some(Some(emd))),
            "computing Ana's step — exact EMD 5000×4990, 12 of ~32 s"
        );
    }
}
