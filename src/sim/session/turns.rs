//! The round robin: which seat plays a round, and where its turn begins.

/// Seats take turns in seat order, `K` consecutive rounds each: round `r` (from 1) belongs
/// to turn `⌊(r−1)/K⌋` and to seat `⌊(r−1)/K⌋ mod S`, and a turn starts when
/// `(r−1) mod K = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TurnOrder {
    /// `S`, the number of seats.
    pub seats: usize,
    /// `K`, consecutive rounds per turn.
    pub rounds_per_turn: usize,
    /// `T`, the number of rounds.
    pub rounds: usize,
}

impl TurnOrder {
    /// The turn (from 0) that round `round` (from 1) belongs to.
    pub fn turn_of(&self, round: usize) -> usize {
        (round.max(1) - 1) / self.rounds_per_turn.max(1)
    }

    /// The seat that plays round `round` (from 1).
    pub fn seat_of(&self, round: usize) -> usize {
        self.turn_of(round) % self.seats.max(1)
    }

    /// Whether a turn starts at round `round` (from 1).
    pub fn starts_turn(&self, round: usize) -> bool {
        (round.max(1) - 1) % self.rounds_per_turn.max(1) == 0
    }

    /// The first round of the turn that round `round` belongs to.
    pub fn turn_start(&self, round: usize) -> usize {
        round - (round.max(1) - 1) % self.rounds_per_turn.max(1)
    }

    /// The first round from `from` on that seat `seat` plays (`None` if it plays no more).
    pub fn next_round_of(&self, seat: usize, from: usize) -> Option<usize> {
        (from.max(1)..=self.rounds).find(|&r| self.seat_of(r) == seat)
    }

    /// Every seat once, in the order they play, starting with `from`.
    pub fn seats_from(&self, from: usize) -> impl Iterator<Item = usize> {
        let n = self.seats;
        (0..n).map(move |i| (from + i) % n)
    }
}
