//! A hand-off's statements, one at a time, as the statement policy decides: chosen
//! (eq. 5 or 6), measured before and after at the scoring resolution, sent, withheld or
//! taken back.

use rand::RngExt;

use super::Session;
use crate::core::belief::Constraint;
use crate::core::statement::{
    mean_statement, tom2_statement, PolicyNote, StatementKind, StatementPolicy, Tom2Choice,
};
use crate::sim::session::config::{MetricScope, SessionError};
use crate::sim::session::event::Event;

impl Session {
    /// One statement of a hand-off's at most `left`, as `policy` decides (see
    /// [`StatementPolicy`]); returns whether the policy goes on. Under `fixed:u` this is the
    /// paper's protocol: the statement is chosen (eq. 5 or 6) and sent unless it is a
    /// silence. `threshold:θ` first measures the incoming teacher's model error
    /// `D(model ‖ learner)` with the offset the selection will use, and stops below `θ`
    /// (so `threshold:0@u` is `fixed:u`, draw for draw); `gain:κ` applies the chosen statement, measures the model error after, and
    /// takes the statement back (and stops) unless it lowered the error by at least `κ`.
    /// Both compare EMDs to [`DECISION_TOLERANCE`](crate::core::transport::DECISION_TOLERANCE)
    /// ([`StatementPolicy::below_threshold`], [`StatementPolicy::gains_enough`]). A
    /// policy that stops counts its `left` statements withheld, so sent + withheld is the
    /// policy's most at every hand-off.
    pub(super) fn send_statement(
        &mut self,
        kind: StatementKind,
        policy: StatementPolicy,
        left: usize,
        round: usize,
        seat: usize,
        events: &mut Vec<Event>,
    ) -> Result<bool, SessionError> {
        let offset: f64 = self.statement_rng.random::<f64>();
        let points = self.config.statement.scoring_points;
        // The learner does not change while a statement is sent: its reduction is made once
        // for every model error measured here.
        let scoring = self.learner_reduction(points, offset);
        // The statement's effect is measured at the scoring resolution, with the offset the
        // selection used (for ToM-2, `before` is the baseline it scored against).
        let mut before = None;
        let mut note = None;
        if let StatementPolicy::Threshold { theta, .. } = policy {
            let error = self.model_error_of(seat, points, offset, scoring.as_ref())?;
            before = Some(error);
            if StatementPolicy::below_threshold(error, theta) {
                self.withhold(
                    round,
                    seat,
                    Some(error),
                    PolicyNote::new(policy, error, None, false),
                    left,
                    events,
                );
                return Ok(false);
            }
            note = Some(PolicyNote::new(policy, error, None, true));
        }
        let model = self.seats[seat]
            .model
            .as_ref()
            .expect("statement conditions give every seat a model");
        let (statement, baseline) = match kind {
            StatementKind::Mean => (
                mean_statement(&self.learner, self.config.statement.max_learner_cut),
                None,
            ),
            StatementKind::Tom2 => match tom2_statement(
                &self.learner,
                model,
                &self.config.statement,
                offset,
                &mut self.statement_rng,
                &mut self.solver,
            )? {
                Tom2Choice::Send(s) => (Some(s), None),
                Tom2Choice::Silence { baseline } => (None, Some(baseline)),
            },
        };
        let Some(statement) = statement else {
            if let StatementPolicy::Gain { .. } = policy {
                // Nothing to send lowers the model error: the policy stops here.
                let error = match baseline {
                    Some(b) => b,
                    None => self.model_error_of(seat, points, offset, scoring.as_ref())?,
                };
                let note = PolicyNote::new(policy, error, None, false);
                self.withhold(round, seat, baseline, note, left, events);
                return Ok(false);
            }
            self.round_statements.withheld += 1;
            events.push(Event::StatementWithheld {
                round,
                seat,
                baseline,
                policy: None,
                withheld: 1,
            });
            return Ok(true);
        };
        let before = match before {
            Some(b) => b,
            None => self.model_error_of(seat, points, offset, scoring.as_ref())?,
        };
        // Where every seat's error is reported (the console), the change is also measured
        // as the reported metric, so what a screen calls "model error" is one number.
        let reported = match (self.config.metric_scope, self.metrics.last()) {
            (MetricScope::AllSeats, Some(m)) => {
                let (p, o) = (self.config.emd_points, m.offset.unwrap_or(0.5));
                let l = self.learner_reduction(p, o);
                let before = self.model_error_of(seat, p, o, l.as_ref())?;
                Some((p, o, l, before))
            }
            _ => None,
        };
        let constraint = Constraint::hard(statement.direction.clone())?;
        let kept =
            matches!(policy, StatementPolicy::Gain { .. }).then(|| self.seats[seat].model.clone());
        let outcome = self.seats[seat]
            .model
            .as_mut()
            .expect("statement conditions give every seat a model")
            .absorb(&constraint)?;
        let after = self.model_error_of(seat, points, offset, scoring.as_ref())?;
        if let (StatementPolicy::Gain { kappa, .. }, Some(kept)) = (policy, kept) {
            let sent = StatementPolicy::gains_enough(before, after, kappa);
            note = Some(PolicyNote::new(policy, before, Some(after), sent));
            if !sent {
                // Not worth it: the model is as it was before the statement.
                self.seats[seat].model = kept;
                let note = note.expect("just set");
                self.withhold(round, seat, Some(before), note, left, events);
                return Ok(false);
            }
        }
        let (reported_emd_before, reported_emd_after) = match reported {
            Some((points, offset, l, before)) => (
                Some(before),
                Some(self.model_error_of(seat, points, offset, l.as_ref())?),
            ),
            None => (None, None),
        };
        self.round_statements.sent += 1;
        events.push(Event::StatementSent {
            round,
            seat,
            statement,
            outcome,
            model_emd_before: before,
            model_emd_after: after,
            reported_emd_before,
            reported_emd_after,
            policy: note,
        });
        Ok(true)
    }

    /// A policy's stop: the `left` statements it will not send this hand-off, withheld.
    fn withhold(
        &mut self,
        round: usize,
        seat: usize,
        baseline: Option<f64>,
        note: PolicyNote,
        left: usize,
        events: &mut Vec<Event>,
    ) {
        self.round_statements.withheld += left;
        events.push(Event::StatementWithheld {
            round,
            seat,
            baseline,
            policy: Some(note),
            withheld: left,
        });
    }
}
