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
        (round.max(1) - 1).is_multiple_of(self.rounds_per_turn.max(1))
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

#[cfg(test)]
mod tests {
    use super::TurnOrder;

    #[test]
    fn rounds_go_round_robin_k_at_a_time() {
        let order = TurnOrder {
            seats: 3,
            rounds_per_turn: 2,
            rounds: 9,
        };
        let seats: Vec<usize> = (1..=9).map(|r| order.seat_of(r)).collect();
        assert_eq!(seats, [0, 0, 1, 1, 2, 2, 0, 0, 1]);
        let starts: Vec<usize> = (1..=9).filter(|&r| order.starts_turn(r)).collect();
        assert_eq!(starts, [1, 3, 5, 7, 9]);
        assert_eq!(order.turn_start(4), 3);
        assert_eq!(order.turn_of(4), 1);
        assert_eq!(order.next_round_of(0, 2), Some(2));
        assert_eq!(order.next_round_of(2, 7), None);
        assert_eq!(order.seats_from(2).collect::<Vec<_>>(), [2, 0, 1]);
    }
}

/// A simulated seat's pace: its step is due `pace_ms` after it could first be played (the
/// step before answered, play resumed, the seat switched), counting only the time in which
/// it could be — no step is computing, play is not paused and a simulated seat's round is
/// up. The console counts its ticks with it and the host its wall time, so both pace alike.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Pacing {
    waited_ms: u64,
}

impl Pacing {
    /// `ms` have passed, in which a simulated step could be played (`may`) or not; returns
    /// whether the step is due. Time in which it could not be played starts the count over.
    pub fn pass(&mut self, ms: u64, may: bool, pace_ms: u64) -> bool {
        if !may {
            self.waited_ms = 0;
            return false;
        }
        self.waited_ms = self.waited_ms.saturating_add(ms);
        self.waited_ms >= pace_ms
    }

    /// Milliseconds until the step is due, while one could be played.
    pub fn due_in(&self, pace_ms: u64) -> u64 {
        pace_ms.saturating_sub(self.waited_ms)
    }

    /// A step was sent, or the seats changed: the count starts over.
    pub fn restart(&mut self) {
        self.waited_ms = 0;
    }
}
