//! Seeded, portable randomness.
//!
//! The generator is ChaCha8 ([`rand::rngs::ChaCha8Rng`]): its output is specified bit for
//! bit, so the same seed gives the same draws on any machine. Its whole state is a seed, a
//! stream number and a word position ([`RngState`]), which a save can store and restore.
//!
//! Seeds are never drawn from the clock. A [`SeedPath`] names what a generator is for —
//! the user's seed, the condition, `d`, `N`, the trial and a stream label — and hashes it
//! with SplitMix64 into a 64-bit seed, so every trial of every experiment has its own
//! independent, reproducible generators regardless of how trials are scheduled on threads.

use std::convert::Infallible;

use rand::rngs::ChaCha8Rng;
use rand::{SeedableRng, TryRng};
use serde::{Deserialize, Serialize};

/// The generator used everywhere in tomteach: ChaCha8, with its state comparable,
/// clonable and serialisable (as an [`RngState`]).
#[derive(Debug)]
pub struct TeachRng(ChaCha8Rng);

impl TryRng for TeachRng {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.0.try_next_u32()
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.0.try_next_u64()
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.0.try_fill_bytes(dst)
    }
}

impl Clone for TeachRng {
    fn clone(&self) -> Self {
        RngState::capture(self).restore()
    }
}

impl PartialEq for TeachRng {
    fn eq(&self, other: &Self) -> bool {
        RngState::capture(self) == RngState::capture(other)
    }
}

impl Serialize for TeachRng {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        RngState::capture(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for TeachRng {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(RngState::deserialize(d)?.restore())
    }
}

/// One SplitMix64 step: a bijective 64-bit mixer with good avalanche (Steele et al. 2014).
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Folds `value` into the running hash `h` (order-sensitive).
pub fn mix(h: u64, value: u64) -> u64 {
    splitmix64(h ^ splitmix64(value))
}

/// Hashes a string label (FNV-1a, then mixed) so streams can be named in code.
pub fn label_hash(label: &str) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in label.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01B3);
    }
    splitmix64(h)
}

/// What a generator is for. Two paths that differ in any field give unrelated seeds.
///
/// `condition` is `None` for streams that must be shared across conditions of one trial
/// (the target `x*` and the prior particles), so that conditions are compared on common
/// random numbers: the same trial index faces the same target from the same prior in every
/// condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SeedPath<'a> {
    pub seed: u64,
    pub condition: Option<&'a str>,
    pub d: usize,
    pub particles: usize,
    pub trial: u64,
    pub stream: &'a str,
}

impl SeedPath<'_> {
    /// The 64-bit seed this path names.
    pub fn derive(&self) -> u64 {
        let mut h = mix(0x7074_6561_6368_0001, self.seed);
        h = mix(h, self.condition.map_or(0, label_hash));
        h = mix(h, self.d as u64);
        h = mix(h, self.particles as u64);
        h = mix(h, self.trial);
        mix(h, label_hash(self.stream))
    }

    /// A generator seeded from this path.
    pub fn rng(&self) -> TeachRng {
        rng_from_seed(self.derive())
    }
}

/// A generator from a 64-bit seed (expanded by ChaCha's own `seed_from_u64`).
pub fn rng_from_seed(seed: u64) -> TeachRng {
    TeachRng(ChaCha8Rng::seed_from_u64(seed))
}

/// The complete state of a [`TeachRng`], for saving and bit-identical resumption.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    /// The number of 32-bit words drawn (ChaCha's block counter times 16 plus the index
    /// within the block), a JSON number.
    #[serde(with = "word_pos")]
    pub word_pos: u128,
}

/// Serde for [`RngState::word_pos`] as a 64-bit number. ChaCha8 counts words in a `u128`,
/// but a position of `2^64` words takes `2^64` draws (centuries at any speed), so every
/// real position fits in a `u64`. Writing it as one keeps the JSON number as it was and
/// lets a state be read from serde's buffered content (`#[serde(flatten)]`, internally
/// tagged enums), which cannot hold a `u128`. A position beyond `u64::MAX` is refused on
/// writing, and one that is not a whole number below `2^64` on reading, each with a message
/// saying so.
mod word_pos {
    use serde::de::Unexpected;
    use serde::ser::Error as _;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(pos: &u128, s: S) -> Result<S::Ok, S::Error> {
        let pos = u64::try_from(*pos).map_err(|_| {
            S::Error::custom(format!(
                "the generator's word position {pos} is beyond 2^64 and cannot be saved"
            ))
        })?;
        s.serialize_u64(pos)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u128, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = u128;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a generator word position, a whole number below 2^64")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u128, E> {
                Ok(u128::from(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u128, E> {
                u64::try_from(v)
                    .map(u128::from)
                    .map_err(|_| E::invalid_value(Unexpected::Signed(v), &self))
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<u128, E> {
                Err(E::invalid_value(Unexpected::Float(v), &self))
            }
        }
        d.deserialize_u64(Visitor)
    }
}

impl RngState {
    pub fn capture(rng: &TeachRng) -> Self {
        RngState {
            seed: rng.0.get_seed(),
            stream: rng.0.get_stream(),
            word_pos: rng.0.get_word_pos(),
        }
    }

    pub fn restore(&self) -> TeachRng {
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos);
        TeachRng(rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn paths_that_differ_give_different_seeds() {
        let base = SeedPath {
            seed: 7,
            condition: Some("tom2"),
            d: 20,
            particles: 5000,
            trial: 3,
            stream: "select",
        };
        let variants = [
            SeedPath { seed: 8, ..base },
            SeedPath {
                condition: None,
                ..base
            },
            SeedPath {
                condition: Some("evr"),
                ..base
            },
            SeedPath { d: 21, ..base },
            SeedPath {
                particles: 5001,
                ..base
            },
            SeedPath { trial: 4, ..base },
            SeedPath {
                stream: "prior",
                ..base
            },
        ];
        for v in variants {
            assert_ne!(v.derive(), base.derive(), "{v:?}");
        }
        assert_eq!(base.derive(), base.derive());
    }

    #[test]
    fn golden_values_pin_the_generator() {
        // Recorded constants: if any of these changes, every saved seed and published figure
        // changes with it. The paths are those of fig2a's trial 0 at the paper's settings.
        let path = |condition, stream| SeedPath {
            seed: 0,
            condition,
            d: 20,
            particles: 5000,
            trial: 0,
            stream,
        };
        let seeds = [
            path(None, "target").derive(),
            path(None, "prior").derive(),
            path(Some("tom2"), "statement").derive(),
            SeedPath {
                seed: 42,
                trial: 7,
                ..path(Some("evr"), "learner")
            }
            .derive(),
        ];
        assert_eq!(
            seeds,
            [
                0xda90_3987_7a55_0904,
                0x7453_5171_560d_36a7,
                0xb355_a953_6722_d37c,
                0x1495_5153_0845_8ae6
            ]
        );
        let mut rng = path(None, "target").rng();
        let draws: Vec<u64> = (0..3).map(|_| rng.random::<u64>()).collect();
        assert_eq!(
            draws,
            [
                0x6824_2d37_2adc_fee3,
                0xc376_b42f_d17a_2047,
                0x28ae_bd4d_e699_608b
            ]
        );
        assert_eq!(rng.random::<f64>(), 0.18411329301888002);
        assert_eq!(rng_from_seed(0).random::<u64>(), 0xb585_f767_a79a_3b6c);
        // The target x* of that trial (drawn through the normal sampler).
        let target = crate::core::sphere::uniform_point(20, &mut path(None, "target").rng());
        assert_eq!(
            (target[0], target[19]),
            (-0.03376205877972348, 0.01777321051384089)
        );
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(label_hash(""), splitmix64(0xCBF2_9CE4_8422_2325));
    }

    #[test]
    fn state_round_trips_mid_stream() {
        let mut rng = rng_from_seed(99);
        for _ in 0..37 {
            let _: u32 = rng.random();
        }
        let state = RngState::capture(&rng);
        let mut resumed = state.restore();
        for _ in 0..100 {
            assert_eq!(rng.random::<u64>(), resumed.random::<u64>());
        }
    }

    #[test]
    fn the_word_position_is_a_json_number_that_survives_buffered_content() {
        let mut rng = rng_from_seed(5);
        for _ in 0..19 {
            let _: u32 = rng.random();
        }
        let state = RngState::capture(&rng);
        let json = serde_json::to_string(&state).unwrap();
        assert!(json.ends_with(",\"stream\":0,\"word_pos\":19}"), "{json}");
        // A flattened struct is read through serde's buffered content, which has no u128.
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Outer {
            name: String,
            #[serde(flatten)]
            state: RngState,
        }
        let outer = Outer {
            name: "x".into(),
            state,
        };
        let json = serde_json::to_string(&outer).unwrap();
        assert_eq!(serde_json::from_str::<Outer>(&json).unwrap(), outer);
        let big = RngState {
            word_pos: u128::from(u64::MAX) + 1,
            ..state
        };
        let err = serde_json::to_string(&big).unwrap_err().to_string();
        assert_eq!(
            err,
            "the generator's word position 18446744073709551616 is beyond 2^64 and cannot be saved"
        );
        let edge = RngState {
            word_pos: u128::from(u64::MAX),
            ..state
        };
        let json = serde_json::to_string(&edge).unwrap();
        assert_eq!(serde_json::from_str::<RngState>(&json).unwrap(), edge);
        for bad in ["18446744073709551616", "-1", "2.5"] {
            let json = json.replace("18446744073709551615", bad);
            let err = serde_json::from_str::<RngState>(&json)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("expected a generator word position, a whole number below 2^64"),
                "{bad}: {err}"
            );
        }
    }
}
