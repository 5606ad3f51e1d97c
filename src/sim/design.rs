//! The orders in which a study's teams meet its conditions: a within-team design in which
//! each team plays every condition once, counterbalanced across teams.
//!
//! * **Williams** — a Latin square balanced for first-order carry-over: every condition
//!   is in every position equally often, and every condition directly follows every other
//!   equally often. For an even number of conditions `k` it takes `k` orders; for odd `k`
//!   no single square can be, and it takes `2k` (the square and its mirror image).
//!   Williams (1949), "Experimental designs balanced for the estimation of residual
//!   effects of treatments".
//! * **Latin** — the cyclic square: every condition in every position once in `k` orders,
//!   with no balance for carry-over.
//! * **Random** — each team's order an independent shuffle from the study's seed.
//! * **Fixed** — the orders the protocol lists, in turn.
//!
//! A design is a list of orders; team slot `s` plays order `s mod len` ([`Design::order`]),
//! so a study balanced over whole squares needs a multiple of [`Design::len`] teams.

use rand::rngs::ChaCha8Rng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// How the orders are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrderDesign {
    Williams,
    Latin,
    Random,
    Fixed,
}

impl OrderDesign {
    pub fn name(self) -> &'static str {
        match self {
            OrderDesign::Williams => "williams",
            OrderDesign::Latin => "latin",
            OrderDesign::Random => "random",
            OrderDesign::Fixed => "fixed",
        }
    }
}

/// The orders of a design, as indices into the study's list of conditions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Design {
    /// Orders used in turn.
    Orders(Vec<Vec<usize>>),
    /// A fresh shuffle of `k` conditions per team slot, drawn from `seed`.
    Random { k: usize, seed: u64 },
}

impl Design {
    /// `design` over `k` conditions (`fixed` takes its orders from the protocol, see
    /// [`Design::Orders`]).
    pub fn new(design: OrderDesign, k: usize, seed: u64) -> Design {
        match design {
            OrderDesign::Williams => Design::Orders(williams(k)),
            OrderDesign::Latin => Design::Orders(latin(k)),
            OrderDesign::Random => Design::Random { k, seed },
            OrderDesign::Fixed => Design::Orders(vec![(0..k).collect()]),
        }
    }

    /// How many orders make one balanced round of the design (1 for a random design).
    pub fn len(&self) -> usize {
        match self {
            Design::Orders(o) => o.len(),
            Design::Random { .. } => 1,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The order of team slot `slot`.
    pub fn order(&self, slot: usize) -> Vec<usize> {
        match self {
            Design::Orders(o) => o[slot % o.len()].clone(),
            Design::Random { k, seed } => {
                // One stream per slot: a slot's order does not depend on how many came
                // before it.
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                rng.set_stream(slot as u64 + 1);
                let mut order: Vec<usize> = (0..*k).collect();
                order.shuffle(&mut rng);
                order
            }
        }
    }
}

/// The cyclic Latin square: order `i` is `i, i+1, …` (mod `k`).
pub fn latin(k: usize) -> Vec<Vec<usize>> {
    (0..k)
        .map(|i| (0..k).map(|j| (i + j) % k).collect())
        .collect()
}

/// A Williams design over `k` conditions: the first order is `0, 1, k−1, 2, k−2, …` and
/// order `i` adds `i` to each entry (mod `k`); for odd `k` each order's reverse follows
/// the square, `2k` orders in all.
pub fn williams(k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return Vec::new();
    }
    let first: Vec<usize> = (0..k)
        .map(|j| {
            if j % 2 == 1 {
                j.div_ceil(2)
            } else {
                (k - j / 2) % k
            }
        })
        .collect();
    let square: Vec<Vec<usize>> = (0..k)
        .map(|i| first.iter().map(|c| (c + i) % k).collect())
        .collect();
    if k.is_multiple_of(2) {
        return square;
    }
    let mirror: Vec<Vec<usize>> = square
        .iter()
        .map(|o| o.iter().rev().copied().collect())
        .collect();
    square.into_iter().chain(mirror).collect()
}

/// How often each condition is in each position over `orders`: `[condition][position]`.
pub fn positions(orders: &[Vec<usize>], k: usize) -> Vec<Vec<usize>> {
    let mut count = vec![vec![0; k]; k];
    for order in orders {
        for (position, &c) in order.iter().enumerate() {
            count[c][position] += 1;
        }
    }
    count
}

/// How often each condition directly follows each other over `orders`: `[before][after]`.
pub fn successions(orders: &[Vec<usize>], k: usize) -> Vec<Vec<usize>> {
    let mut count = vec![vec![0; k]; k];
    for order in orders {
        for pair in order.windows(2) {
            count[pair[0]][pair[1]] += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_permutation(order: &[usize], k: usize) -> bool {
        let mut seen = vec![false; k];
        order.len() == k
            && order
                .iter()
                .all(|&c| c < k && !std::mem::replace(&mut seen[c], true))
    }

    #[test]
    fn williams_squares_balance_positions_and_carry_over_for_k_2_to_8() {
        for k in 2..=8 {
            let orders = williams(k);
            let n = if k % 2 == 0 { k } else { 2 * k };
            assert_eq!(orders.len(), n, "k = {k}");
            assert!(orders.iter().all(|o| is_permutation(o, k)), "k = {k}");
            // Every condition in every position n / k times.
            let per_position = n / k;
            for row in positions(&orders, k) {
                assert!(row.iter().all(|&c| c == per_position), "k = {k}: {row:?}");
            }
            // Every ordered pair of different conditions adjacent equally often.
            let follows = successions(&orders, k);
            let each = n * (k - 1) / (k * (k - 1));
            for (a, row) in follows.iter().enumerate() {
                for (b, &count) in row.iter().enumerate() {
                    let want = if a == b { 0 } else { each };
                    assert_eq!(count, want, "k = {k}: {a} then {b}");
                }
            }
        }
    }

    #[test]
    fn the_williams_square_for_four_conditions_is_the_textbook_one() {
        assert_eq!(
            williams(4),
            vec![
                vec![0, 1, 3, 2],
                vec![1, 2, 0, 3],
                vec![2, 3, 1, 0],
                vec![3, 0, 2, 1],
            ]
        );
    }

    #[test]
    fn the_latin_square_balances_positions_only() {
        for k in 2..=6 {
            let orders = latin(k);
            assert_eq!(orders.len(), k);
            for row in positions(&orders, k) {
                assert!(row.iter().all(|&c| c == 1));
            }
        }
        // Cyclic: 0 is always followed by 1 at k = 3, never by 2.
        assert_eq!(successions(&latin(3), 3)[0], vec![0, 2, 0]);
    }

    #[test]
    fn a_random_design_shuffles_each_slot_reproducibly() {
        let d = Design::new(OrderDesign::Random, 4, 7);
        let orders: Vec<Vec<usize>> = (0..6).map(|s| d.order(s)).collect();
        assert!(orders.iter().all(|o| is_permutation(o, 4)));
        assert!(orders.windows(2).any(|w| w[0] != w[1]), "{orders:?}");
        assert_eq!(orders[3], Design::new(OrderDesign::Random, 4, 7).order(3));
        assert_ne!(
            orders,
            (0..6)
                .map(|s| Design::new(OrderDesign::Random, 4, 8).order(s))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn slots_cycle_through_the_orders() {
        let d = Design::new(OrderDesign::Williams, 3, 0);
        assert_eq!(d.len(), 6);
        assert_eq!(d.order(7), d.order(1));
    }
}
