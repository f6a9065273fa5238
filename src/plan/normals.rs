//! Where the sampling planners (`icem`, `mppi`) take their standard normals from: the decision's
//! candidate stream when they plan, or a recorded sequence when an oracle test injects the draws
//! a reference implementation made (tests/icem_oracle.rs, tests/mppi_oracle.rs), so that one
//! decision of ours and one of the reference can be compared value by value.

use super::streams::DecisionStreams;
use crate::rng::{fill_standard_normals, standard_normal};

/// A source of standard normals, asked in the planner's order of draws.
pub trait Normals {
    /// `out.len()` standard normals, as [`fill_standard_normals`] draws them from the decision's
    /// candidate stream.
    fn fill(&mut self, streams: &mut DecisionStreams, out: &mut [f64]);
    /// One standard normal, as [`standard_normal`] draws it from that stream.
    fn one(&mut self, streams: &mut DecisionStreams) -> f64;
}

/// The planners' own source: the decision's candidate stream (`streams.candidates`).
pub struct CandidateStream;

impl Normals for CandidateStream {
    fn fill(&mut self, streams: &mut DecisionStreams, out: &mut [f64]) {
        fill_standard_normals(&mut streams.candidates, out);
    }
    fn one(&mut self, streams: &mut DecisionStreams) -> f64 {
        standard_normal(&mut streams.candidates)
    }
}

/// Recorded draws, handed out in order; asking for more than were recorded panics (an oracle
/// test whose reference drew fewer values than the planner asks for has found a difference).
pub struct Recorded {
    values: Vec<f64>,
    next: usize,
}

impl Recorded {
    pub fn new(values: Vec<f64>) -> Self {
        Self { values, next: 0 }
    }

    /// How many values have been handed out.
    pub fn used(&self) -> usize {
        self.next
    }

    fn take(&mut self, n: usize) -> &[f64] {
        let (start, end) = (self.next, self.next + n);
        assert!(end <= self.values.len(), "asked for draws {start}..{end} of {} recorded", self.values.len());
        self.next = end;
        &self.values[start..end]
    }
}

impl Normals for Recorded {
    fn fill(&mut self, _streams: &mut DecisionStreams, out: &mut [f64]) {
        out.copy_from_slice(self.take(out.len()));
    }
    fn one(&mut self, _streams: &mut DecisionStreams) -> f64 {
        self.take(1)[0]
    }
}
