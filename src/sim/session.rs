//! The step-able multi-teacher session (paper §6).
//!
//! # Protocol
//!
//! One query per round, `T` rounds. Seats take turns round robin, `K` consecutive rounds
//! each: round `r` (from 1) belongs to seat `⌊(r−1)/K⌋ mod S`, and a turn starts when
//! `(r−1) mod K = 0`. At the start of each turn, in the `mean` and `tom2` conditions, the
//! learner sends that seat `u` understanding statements, which update only that seat's
//! model. Then the round's query is made:
//!
//! * `evr`: the learner selects a balanced cut from its own belief and the seat answers it;
//! * teacher conditions: the seat's model yields a slate of candidates scored by removed
//!   mass; a simulated seat takes the best, a person picks one (or composes their own) and
//!   says which side they prefer. The answer, not the target, orients the constraint.
//!
//! The oriented constraint updates the learner and, in teacher conditions, the issuing
//! seat's model (its model is built only from what it taught and was told, so it goes
//! stale while others teach). In `ideal` every model is replaced by an exact copy of the
//! learner after every round. Each round ends with its metrics: alignment `x̄·x*`, every
//! seat's model error `EMD(model ‖ learner)` and the EMD's sampling floor.
//!
//! # Driving it
//!
//! [`Session::pending`] says what the session needs next; [`Session::act`] is the
//! rulebook every front end goes through: an [`Actor`] (the experimenter or a seat) asks
//! for an [`Intent`] and the session applies it, returning the events that followed, or
//! refuses it with a typed [`Refusal`] and changes nothing. [`Session::submit`] gives the
//! pending step a response with no rule but the step's own (simulations and tests). A simulated seat is answered with
//! [`Response::Simulated`]; any seat can be switched between human and simulated at any
//! time ([`Session::set_seat_kind`]).
//!
//! # Reproducibility
//!
//! Every generator is seeded from a [`SeedPath`](crate::core::rng::SeedPath) of (seed,
//! condition, d, N, trial, stream).
//! The target and the prior particles leave the condition out, so the conditions of one
//! trial are compared on common random numbers. Nothing depends on the clock or on threads.
//! [`Session::snapshot`] captures the complete state (every generator included) and
//! [`Session::restore`] continues from it bit for bit; saves are built on the pair.
//!
//! # Where things are
//!
//! `config` holds the settings and their validation; `event` what the session asks for,
//! is given and reports (with the round's statement counts); `protocol` the [`Session`]
//! and its rounds; `state` the snapshot and the checked restore; `turns` the round robin; `rules` the rulebook ([`Session::act`]);
//! `view` the plain copy a front end draws, `map` the beliefs a belief map draws; `shown`
//! what a viewer may see of it (the inbox, the models' errors as of now, the last message),
//! plain data for every pane. Everything public is re-exported here, and no
//! part imports this front.

mod config;
mod event;
mod map;
mod probing;
mod protocol;
mod rules;
mod shown;
mod state;
mod turns;
mod view;

pub use config::{
    check_tie, MetricScope, PersonTie, SeatKind, SeatSpec, SessionConfig, SessionError, Setting,
    SimulatedTeacher, TieError, DEFAULT_HUMAN_RATIONALITY, MAX_BUDGET, MAX_ROUNDS_PER_TURN,
    MAX_SEATS, MIN_PARTICLES_PER_DIM, UNRECORDED_EMD_SOLVER,
};
pub use event::{
    event_seat, fold_reported_emd, Event, Pending, Preference, Recipient, Response, RoundMetrics,
    RoundStatements,
};
pub use map::{BeliefMap, Boundary, Cloud, MAP_POINTS};
pub use protocol::{Seat, Session};
pub use rules::{Acted, Actor, Given, Intent, Refusal};
pub use shown::{Flash, FlashKind, InboxItem, Shown, Visible};
pub use state::{Generators, SessionState};
pub use turns::{Pacing, TurnOrder};
pub use view::{MessageForm, Reveal, SeatView, SessionView, UnknownItem, Viewer};
