//! What a belief map draws: a reduction of the learner's belief and of each teacher's model
//! of it, `x*`, and the boundaries of the latest query and of the latest statement sent to
//! each seat. A plain copy; [`super::Viewer::belief_map`] filters it for a viewer (in study
//! mode a seat sees its own model, its own query and the statements addressed to it, and
//! neither the learner's belief nor `x*`).

use serde::{Deserialize, Serialize};

use crate::core::belief::{systematic_indices, Belief};

use super::event::Event;
use super::protocol::Session;

/// Points a belief is reduced to for drawing. A systematic reduction picks a particle of
/// weight `w` about `w · MAP_POINTS` times, so weight shows as density.
pub const MAP_POINTS: usize = 400;

/// The reduction offset of the map's points (fixed, so a map is a function of the beliefs).
const MAP_OFFSET: f64 = 0.5;

/// A belief as the map draws it: equally weighted points and the belief's mean `x̄`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Cloud {
    pub points: Vec<Vec<f64>>,
    /// `x̄ = Σ w_i x_i` of the whole belief (not of the points).
    pub mean: Vec<f64>,
}

impl Cloud {
    /// `belief` reduced to at most [`MAP_POINTS`] points.
    pub fn of(belief: &Belief) -> Cloud {
        let n = MAP_POINTS.min(belief.len());
        let points = systematic_indices(belief.weights(), n, MAP_OFFSET)
            .into_iter()
            .map(|i| belief.particle(i).to_vec())
            .collect();
        Cloud {
            points,
            mean: belief.mean().iter().copied().collect(),
        }
    }
}

/// A constraint boundary `a·x = 0` to trace: the oriented direction, with its round and the
/// seat it came from (a query) or went to (a statement).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    pub round: usize,
    pub seat: usize,
    pub direction: Vec<f64>,
}

/// Everything a belief map may draw (see the module docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BeliefMap {
    /// The learner's belief (`None` where the viewer may not see it).
    pub learner: Option<Cloud>,
    /// Each seat's model, in seat order (`None` without a model or where hidden).
    pub models: Vec<Option<Cloud>>,
    /// The unit target `x*` (`None` where hidden).
    pub target: Option<Vec<f64>>,
    /// The latest answered query, as its answer oriented it.
    pub query: Option<Boundary>,
    /// The latest statement sent to each seat, in seat order.
    pub statements: Vec<Option<Boundary>>,
}

impl BeliefMap {
    pub fn of(session: &Session) -> BeliefMap {
        let seats = session.seats().len();
        let mut query = None;
        let mut statements: Vec<Option<Boundary>> = vec![None; seats];
        for e in session.history().iter().rev() {
            match e {
                Event::Answered {
                    round,
                    seat,
                    direction: Some(a),
                    ..
                } if query.is_none() => {
                    query = Some(Boundary {
                        round: *round,
                        seat: *seat,
                        direction: a.iter().copied().collect(),
                    });
                }
                Event::StatementSent {
                    round,
                    seat,
                    statement,
                    ..
                } if statements.get(*seat).is_some_and(Option::is_none) => {
                    statements[*seat] = Some(Boundary {
                        round: *round,
                        seat: *seat,
                        direction: statement.direction.iter().copied().collect(),
                    });
                }
                _ => {}
            }
        }
        BeliefMap {
            learner: Some(Cloud::of(session.learner())),
            models: session
                .seats()
                .iter()
                .map(|s| s.model.as_ref().map(Cloud::of))
                .collect(),
            target: Some(session.target().iter().copied().collect()),
            query,
            statements,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::reduction::EmdPoints;
    use crate::sim::session::{Response, SessionConfig};
    use crate::sim::Condition;

    #[test]
    fn the_map_holds_the_latest_query_and_each_seats_latest_statement() {
        let mut config = SessionConfig {
            d: 3,
            particles: 90,
            rounds: 8,
            emd_points: EmdPoints::Reduced(30),
            ..SessionConfig::paper(Condition::Tom2)
        };
        config.statement.scoring_points = EmdPoints::Reduced(30);
        let mut session = Session::new(config).unwrap();
        for _ in 0..6 {
            session.submit(Response::Simulated).unwrap();
        }
        let map = BeliefMap::of(&session);
        let learner = map.learner.as_ref().unwrap();
        assert_eq!(learner.points.len(), 90);
        assert_eq!(learner.mean, session.learner().mean().as_slice());
        assert_eq!(map.models.len(), 4);
        let last_answer = session.history().iter().rev().find_map(|e| match e {
            Event::Answered {
                round,
                direction: Some(a),
                ..
            } => Some((*round, a.as_slice().to_vec())),
            _ => None,
        });
        let q = map.query.as_ref().unwrap();
        assert_eq!(Some((q.round, q.direction.clone())), last_answer);
        for (seat, b) in map.statements.iter().enumerate() {
            let latest = session.history().iter().rev().find_map(|e| match e {
                Event::StatementSent { round, seat: s, .. } if *s == seat => Some(*round),
                _ => None,
            });
            assert_eq!(b.as_ref().map(|b| b.round), latest, "seat {seat}");
        }
        assert_eq!(map.target.as_deref(), Some(session.target().as_slice()));
    }
}
