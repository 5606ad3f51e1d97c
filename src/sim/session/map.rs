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
