//! The tables made from a block's history — `answers`, `statements`, `rounds` and
//! `probes` ([`BlockRows`]) — and the columns and keys every table of a block's rows
//! shares. `study export` fills them from the blocks' saves, `study power` from the
//! sessions it plays: one code, so a simulated study has a real one's shapes.

use std::collections::BTreeMap;

use super::{Cell, Field, ForeignKey, Kind, Table};
use crate::persist::study::name;
use crate::sim::condition::Condition;
use crate::sim::probe_rows::{answer_text, asked, score_columns};
use crate::sim::session::{Event, SeatKind};
use crate::sim::walk::Block;

pub(super) fn condition_field(description: &str) -> Field {
    Field::new("condition", Kind::String, description).values(Condition::ALL.map(|c| c.name()))
}

pub(super) fn team_key() -> ForeignKey {
    ForeignKey {
        fields: vec!["team"],
        table: "teams",
        references: vec!["team"],
    }
}

pub(super) fn block_key() -> ForeignKey {
    ForeignKey {
        fields: vec!["team", "block"],
        table: "blocks",
        references: vec!["team", "block"],
    }
}

pub(super) fn participant_key() -> ForeignKey {
    ForeignKey {
        fields: vec!["participant"],
        table: "participants",
        references: vec!["participant"],
    }
}

/// A block's own columns, repeated in its rows so that each table stands alone.
pub(super) fn block_fields() -> Vec<Field> {
    vec![
        Field::new("team", Kind::String, "The team's code."),
        Field::new("block", Kind::Integer, "The block's number in the team's walk, from 1 (the practice block included)."),
        condition_field("The block's condition."),
        Field::new("position", Kind::Integer, "The block's place in the team's order of conditions, from 1; empty for a practice block."),
        Field::new("practice", Kind::Boolean, "A practice block, not analysed."),
    ]
}

pub(super) fn block_cells(team: &str, b: &Block) -> Vec<Cell> {
    vec![
        Cell::text(team),
        Cell::int(b.number),
        Cell::text(b.condition.name()),
        Cell::opt(b.position, Cell::int),
        Cell::Bool(b.practice),
    ]
}

/// The code of seat `seat` (`T03-P1`) if a participant sits in it.
pub(super) fn participant(team: &str, names: &[String], people: &[bool], seat: usize) -> Cell {
    match (names.get(seat), people.get(seat)) {
        (Some(n), Some(true)) => Cell::text(format!("{team}-{n}")),
        _ => Cell::Missing,
    }
}

/// The tables made from blocks' histories: `answers`, `statements` and `rounds`.
pub struct BlockRows {
    /// The scenario's features (the `query_*` columns).
    features: usize,
    pub answers: Table,
    pub statements: Table,
    pub rounds: Table,
    pub probes: Table,
}

impl BlockRows {
    /// Empty tables for a study whose seats are named `seat_names` (`P1`, `S1`, …;
    /// `people` marks a participant's) on a scenario of `features`.
    pub fn new(seat_names: &[String], features: &[String]) -> BlockRows {
        let mut answer_fields = block_fields();
        answer_fields.extend([
            Field::new("round", Kind::Integer, "The round, from 1."),
            Field::new("seat", Kind::Integer, "The seat that answered, from 0."),
            Field::new("participant", Kind::String, "The participant in that seat; empty for a seat the protocol gives a simulated teacher."),
            Field::new("source", Kind::String, "Where the query came from: the learner's own (`counterfactual`, `eigenvector`, `particle_pair`, `random`; in EVR, the learner's choice) or written by the teacher (`composed`).")
                .values(["random", "particle_pair", "eigenvector", "counterfactual", "composed"]),
        ]);
        let mut columns: Vec<String> = Vec::new();
        for f in features {
            // Two names alike but for punctuation or case keep apart by their place.
            let mut column = feature_column(f);
            if columns.contains(&column) {
                column = format!("{column}_{}", columns.len() + 1);
            }
            columns.push(column.clone());
            answer_fields.push(Field::new(
                column,
                Kind::Number,
                format!(
                    "The query's difference A − B in the feature `{f}` (the query's unit vector)."
                ),
            ));
        }
        answer_fields.extend([
            Field::new("preference", Kind::String, "The answer: A preferred, B preferred, can't tell, or about equal (a simulated teacher with a tie band).")
                .values(["a", "b", "cant_tell", "about_equal"]),
            Field::new("response_ms", Kind::Integer, "From the query's first showing to the answer; empty where a simulated teacher answered.").unit("ms"),
            Field::new("agrees_with_target", Kind::Boolean, "The answer is the one the block's target reward gives; empty for can't tell."),
            Field::new("removed_mass", Kind::Number, "The share of the learner's belief the answer's constraint removed, V(a); empty when no constraint was applied."),
            Field::new("simulated", Kind::Boolean, "A simulated teacher answered: the protocol's simulated seat, a stand-in for a participant who left or dropped out, or a dry run's bot."),
            Field::new("after_reconnect", Kind::Boolean, "The participant's terminal had re-attached since the query was first shown (response_ms is then timed from that first showing)."),
        ]);
        let answers = Table::new(
            "answers",
            "One row per answer to a query, in the learner's choice (EVR) or picked or composed by the teacher.",
            answer_fields,
            vec!["team", "block", "round"],
            vec![block_key(), team_key()],
        );
        let mut statement_fields = block_fields();
        statement_fields.extend([
            Field::new("round", Kind::Integer, "The round whose hand-off sent the statement."),
            Field::new("number", Kind::Integer, "The statement's place among those sent at that hand-off, from 1."),
            Field::new("seat", Kind::Integer, "The seat the statement was sent to (its teacher's model is repaired), from 0."),
            Field::new("participant", Kind::String, "The participant in that seat; empty for a simulated seat."),
            Field::new("kind", Kind::String, "The statement: the learner's mean direction (`mean`) or the second-order choice (`tom2`, Eq. 9).")
                .values(["mean", "tom2"]),
            Field::new("learner_removed", Kind::Number, "The share of the learner's own belief the statement cuts off (0 for a true one)."),
            Field::new("model_emd_before", Kind::Number, "The seat's model error (EMD between the learner's model of the teacher and the learner's belief) before the statement, at the statement scoring resolution.").unit("radians"),
            Field::new("model_emd_after", Kind::Number, "The same after the statement.").unit("radians"),
            Field::new("reported_emd_before", Kind::Number, "The seat's model error before the statement as the rounds' metric measures it.").unit("radians"),
            Field::new("reported_emd_after", Kind::Number, "The same after the statement.").unit("radians"),
        ]);
        let statements = Table::new(
            "statements",
            "One row per understanding statement sent, in the mean and ToM-2 conditions.",
            statement_fields,
            vec!["team", "block", "round", "number"],
            vec![block_key(), team_key()],
        );
        let mut round_fields = block_fields();
        round_fields.extend([
            Field::new("round", Kind::Integer, "The round, from 0 (the prior, before any query)."),
            Field::new("seat", Kind::Integer, "The seat whose round it was, from 0; empty for round 0."),
            Field::new("participant", Kind::String, "The participant in that seat; empty for round 0 or a simulated seat."),
            Field::new("alignment", Kind::Number, "The learner's alignment with the target after the round: the cosine between its mean belief and the target reward."),
            Field::new("floor", Kind::Number, "The model error's sampling floor: the EMD between two independent reductions of the learner's belief.").unit("radians"),
            Field::new("removed_mass", Kind::Number, "The share of the learner's belief the round's constraint removed; empty when none was applied."),
            Field::new("statements_sent", Kind::Integer, "Statements sent at the start of the round."),
            Field::new("statements_withheld", Kind::Integer, "Statements the policy allowed at that hand-off and did not send."),
        ]);
        for name in seat_names {
            round_fields.push(Field::new(
                model_error_column(name),
                Kind::Number,
                format!("Seat {name}'s modelled model error after the round: the EMD between the learner's explicit model of that teacher and the learner's belief (Eq. 7); empty without a model (EVR)."),
            ).unit("radians"));
        }
        let rounds = Table::new(
            "rounds",
            "One row per round of every block: the learner's alignment and each seat's modelled model error.",
            round_fields,
            vec!["team", "block", "round"],
            vec![block_key(), team_key()],
        );
        let mut probe_fields = block_fields();
        probe_fields.extend([
            Field::new("number", Kind::Integer, "The probe's place among the block's probes answered, from 1."),
            Field::new("round", Kind::Integer, "The round it was put in (T + 1 for the block's end)."),
            Field::new("seat", Kind::Integer, "The seat asked, from 0."),
            Field::new("participant", Kind::String, "The participant in that seat; empty for a simulated seat."),
            Field::new("moment", Kind::String, "When it was put: at a hand-off, after a statement, every K rounds (`every:K`), or at the block's end."),
            Field::new("kind", Kind::String, "What it asks: the weight the teacher believes the learner gives each feature, a ranking of the features, or which of two queries the learner prefers.")
                .values(["weights", "ranking", "prediction"]),
            Field::new("pairs", Kind::String, "A prediction's pairs as asked, A − B in feature order: numbers separated by spaces, pairs by `;`."),
            Field::new("answer", Kind::String, "The answer: a weights probe's values (`0.5;-0.2;…`), a ranking's ranks (`3;1;2;…`), a prediction's choices with their confidence in % (`a:80;b:60;…`)."),
        ]);
        for (side, what) in [("measured", "the answer"), ("modelled", "the answer the learner's explicit model of that teacher gives (empty without a model: EVR)")] {
            probe_fields.extend([
                Field::new(format!("{side}_emd"), Kind::Number, format!("Weights: the EMD between the learner's belief and {what}, as a point on the sphere.")).unit("radians"),
                Field::new(format!("{side}_angle"), Kind::Number, format!("Weights: the angle between {what} and the learner's mean direction.")).unit("radians"),
                Field::new(format!("{side}_tau"), Kind::Number, format!("Ranking: Kendall's τ_b between {what} and the learner's mean weights.")),
                Field::new(format!("{side}_accuracy"), Kind::Number, format!("Prediction: the share of pairs where {what} picks the learner's more probable choice.")),
                Field::new(format!("{side}_brier"), Kind::Number, format!("Prediction: the Brier score of {what}'s confidences against the learner's choice probabilities.")),
            ]);
        }
        probe_fields.extend([
            Field::new("simulated", Kind::Boolean, "A simulated teacher answered (a stand-in, or a dry run's bot)."),
            Field::new("response_ms", Kind::Integer, "From the probe's first showing to the answer; empty where a simulated teacher answered.").unit("ms"),
            Field::new("after_reconnect", Kind::Boolean, "The participant's terminal had re-attached since the probe was first shown."),
        ]);
        let probes = Table::new(
            "probes",
            "One row per probe answered: what a teacher believes the learner believes, scored against the learner's belief beside what the learner's model of that teacher predicts (README, Probes).",
            probe_fields,
            vec!["team", "block", "number"],
            vec![block_key(), team_key()],
        );
        BlockRows {
            features: features.len(),
            answers,
            statements,
            rounds,
            probes,
        }
    }

    /// Adds block `block` of team `team` from its session's history.
    pub fn add(
        &mut self,
        team: &str,
        block: &Block,
        seat_names: &[String],
        people: &[bool],
        history: &[Event],
    ) {
        let who = |seat: usize| participant(team, seat_names, people, seat);
        let mut removed: BTreeMap<usize, Option<f64>> = BTreeMap::new();
        let mut posed: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for e in history {
            match e {
                Event::RoundCompleted(m) => {
                    removed.insert(m.round, m.removed_mass);
                }
                Event::QueryPosed { round, query, .. } => {
                    posed.insert(*round, query.direction.iter().copied().collect());
                }
                _ => {}
            }
        }
        let mut sent_at: BTreeMap<usize, usize> = BTreeMap::new();
        for (index, e) in history.iter().enumerate() {
            match e {
                Event::Probed {
                    round,
                    seat,
                    at,
                    answer,
                    measured,
                    modelled,
                    simulated,
                    response_ms,
                    after_reconnect,
                } => {
                    let pairs = asked(history, index).map_or(String::new(), |p| {
                        let pairs: Vec<String> = p.pairs.iter().map(|q| numbers(q)).collect();
                        pairs.join(";")
                    });
                    let mut row = block_cells(team, block);
                    row.extend([
                        Cell::int(
                            self.probes
                                .rows
                                .iter()
                                .filter(|r| r[..2] == row[..2])
                                .count()
                                + 1,
                        ),
                        Cell::int(*round),
                        Cell::int(*seat),
                        who(*seat),
                        Cell::text(at.to_string()),
                        Cell::text(answer.kind().name()),
                        if pairs.is_empty() {
                            Cell::Missing
                        } else {
                            Cell::Text(pairs)
                        },
                        Cell::text(answer_text(answer)),
                    ]);
                    row.extend(score_columns(Some(measured)).map(|x| Cell::opt(x, Cell::num)));
                    row.extend(score_columns(modelled.as_ref()).map(|x| Cell::opt(x, Cell::num)));
                    row.extend([
                        Cell::Bool(*simulated),
                        Cell::opt(*response_ms, Cell::int),
                        Cell::Bool(*after_reconnect),
                    ]);
                    self.probes.push(row);
                }
                Event::Answered {
                    round,
                    seat,
                    kind,
                    preference,
                    origin,
                    agrees_with_target,
                    response_ms,
                    after_reconnect,
                    ..
                } => {
                    let mut row = block_cells(team, block);
                    row.extend([
                        Cell::int(*round),
                        Cell::int(*seat),
                        who(*seat),
                        Cell::text(name(origin)),
                    ]);
                    let q = posed.get(round);
                    row.extend(
                        (0..self.features)
                            .map(|i| Cell::opt(q.and_then(|q| q.get(i)), |x| Cell::num(*x))),
                    );
                    row.extend([
                        Cell::text(name(preference)),
                        Cell::opt(*response_ms, Cell::int),
                        Cell::opt(*agrees_with_target, Cell::Bool),
                        Cell::opt(removed.get(round).copied().flatten(), Cell::num),
                        Cell::Bool(*kind == SeatKind::Simulated),
                        Cell::Bool(*after_reconnect),
                    ]);
                    self.answers.push(row);
                }
                Event::StatementSent {
                    round,
                    seat,
                    statement,
                    model_emd_before,
                    model_emd_after,
                    reported_emd_before,
                    reported_emd_after,
                    ..
                } => {
                    let number = sent_at.entry(*round).or_default();
                    *number += 1;
                    let mut row = block_cells(team, block);
                    row.extend([
                        Cell::int(*round),
                        Cell::int(*number),
                        Cell::int(*seat),
                        who(*seat),
                        Cell::text(name(&statement.kind)),
                        Cell::num(statement.learner_removed),
                        Cell::num(*model_emd_before),
                        Cell::num(*model_emd_after),
                        Cell::opt(*reported_emd_before, Cell::num),
                        Cell::opt(*reported_emd_after, Cell::num),
                    ]);
                    self.statements.push(row);
                }
                Event::RoundCompleted(m) => {
                    let mut row = block_cells(team, block);
                    row.extend([
                        Cell::int(m.round),
                        Cell::opt(m.seat, Cell::int),
                        Cell::opt(m.seat, who),
                        Cell::num(m.alignment),
                        Cell::num(m.floor),
                        Cell::opt(m.removed_mass, Cell::num),
                        Cell::int(m.statements_sent),
                        Cell::int(m.statements_withheld),
                    ]);
                    row.extend(
                        (0..seat_names.len())
                            .map(|s| Cell::opt(m.model_emd.get(s).copied().flatten(), Cell::num)),
                    );
                    self.rounds.push(row);
                }
                _ => {}
            }
        }
    }
}

/// Numbers at full precision, separated by spaces.
pub(super) fn numbers(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    s.join(" ")
}

/// The `answers` column of feature `name`'s part of the query (`query_plate_centred`):
/// lower case, every run of other characters than letters and digits one `_`.
pub fn feature_column(name: &str) -> String {
    let mut c = String::from("query_");
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() {
            c.push(ch.to_ascii_lowercase());
        } else if !c.ends_with('_') {
            c.push('_');
        }
    }
    c.trim_end_matches('_').to_string()
}

/// The `rounds` column of seat `name`'s model error (`model_emd_p1`).
pub fn model_error_column(name: &str) -> String {
    format!("model_emd_{}", name.to_lowercase())
}
