//! The random streams of one decision (docs/design.md §5): one per purpose, each keyed on the
//! decision's identity (…, episode, step) and its purpose.
//!
//! Within a decision, CEM's candidates, the information gain's samples, sampled particles, the
//! tree's expansions and its rollouts never share a stream, so an ablation of λ or of the
//! estimator changes only the draws it touches (common random numbers), and because a stream is
//! a function of its key, any one decision can be re-run alone with the same draws.

use rand_chacha::ChaCha8Rng;

use crate::rng::stream;

/// The purposes, in the order [`DecisionStreams::new`] keys them.
pub const PURPOSES: [&str; 7] = ["cem-candidates", "ev-samples", "particles", "tree-expansion", "tree-rollout", "random-action", "rollout-ev-samples"];

pub struct DecisionStreams {
    /// CEM's candidate action sequences.
    pub candidates: ChaCha8Rng,
    /// The standard-normal draws of the information-gain estimator (seed Eq. 18).
    pub ev_samples: ChaCha8Rng,
    /// Sampled particles of CEM rollouts (`use_mean = false`).
    pub particles: ChaCha8Rng,
    /// The tree's child actions (expansion).
    pub expansion: ChaCha8Rng,
    /// The tree's rollout actions.
    pub rollout: ChaCha8Rng,
    /// A uniform random action (the `random` planner, seed episodes).
    pub action: ChaCha8Rng,
    /// The information gain's draws inside the tree's rollouts (`rollout_info_gain`): a stream
    /// of their own, so switching it on moves no other draw.
    pub rollout_ev_samples: ChaCha8Rng,
}

impl DecisionStreams {
    /// The streams of the decision named by `key` (its identity, episode and step): stream
    /// `(purpose, key…)` for each purpose.
    pub fn new(key: &[&str]) -> Self {
        let mut streams = PURPOSES.iter().map(|purpose| {
            let parts: Vec<&str> = std::iter::once(*purpose).chain(key.iter().copied()).collect();
            stream(&parts)
        });
        let mut next = || streams.next().expect("one stream per purpose");
        Self { candidates: next(), ev_samples: next(), particles: next(), expansion: next(), rollout: next(), action: next(), rollout_ev_samples: next() }
    }

    /// How many 32-bit words each stream has handed out, in [`PURPOSES`] order: what a test
    /// compares to show two decisions consumed the same draws.
    pub fn positions(&self) -> [u128; 7] {
        [&self.candidates, &self.ev_samples, &self.particles, &self.expansion, &self.rollout, &self.action, &self.rollout_ev_samples].map(|r| r.get_word_pos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn each_purpose_and_each_decision_has_its_own_stream() {
        let mut a = DecisionStreams::new(&["env", "planner", "0", "3", "7"]);
        let mut b = DecisionStreams::new(&["env", "planner", "0", "3", "8"]);
        let firsts = |s: &mut DecisionStreams| {
            [&mut s.candidates, &mut s.ev_samples, &mut s.particles, &mut s.expansion, &mut s.rollout, &mut s.action, &mut s.rollout_ev_samples]
                .map(|r| r.next_u64())
        };
        let (fa, fb) = (firsts(&mut a), firsts(&mut b));
        for i in 0..PURPOSES.len() {
            assert_ne!(fa[i], fb[i], "{}: another step, another stream", PURPOSES[i]);
            for j in 0..i {
                assert_ne!(fa[i], fa[j], "{} and {} differ", PURPOSES[i], PURPOSES[j]);
            }
        }
        assert_eq!(firsts(&mut DecisionStreams::new(&["env", "planner", "0", "3", "7"])), fa, "a stream is a function of its key");
    }
}
