//! Our `mppi` against facebookresearch/mbrl-lib's `MPPIOptimizer.optimize` transcribed in numpy
//! (`tests/fixtures/mppi/make_fixture.py`): two decisions of one episode on the hand-made model of
//! the iCEM oracle, the reference's truncated normals injected in the order it drew them (redraws
//! included). Every iteration's returns and return-weighted mean, the executed action (the mean's
//! first) and the mean carried to the next decision agree within 1e-9; the second decision starts
//! from our own first decision's memory, so the shift and the past action of the filter are
//! checked too.

use mcts_cem::env::ActionBounds;
use mcts_cem::plan::{mppi_fit_with_normals, DecisionStreams, MppiConfig, Recorded};
use serde::Deserialize;

use crate::common::clock::Clock;
use crate::common::{close, fixture_cases};

#[derive(Deserialize)]
struct Iteration {
    returns: Vec<f64>,
    mean: Vec<f64>,
}

#[derive(Deserialize)]
struct Decision {
    normals: Vec<f64>,
    action: Vec<f64>,
    iterations: Vec<Iteration>,
    next_mean: Vec<f64>,
}

#[derive(Deserialize)]
struct Case {
    horizon: usize,
    population: usize,
    iterations: usize,
    gamma: f64,
    beta: f64,
    low: Vec<f64>,
    high: Vec<f64>,
    decisions: Vec<Decision>,
}

#[test]
fn two_mppi_decisions_match_the_reference_optimizer_on_its_own_draws() {
    let cases: Vec<Case> = fixture_cases("tests/fixtures/mppi/decisions.json");
    assert_eq!(cases.len(), 2);
    let model = Clock { members: 3 };
    for case in &cases {
        let config = MppiConfig {
            horizon: case.horizon,
            population: case.population,
            iterations: case.iterations,
            gamma: case.gamma,
            beta: case.beta,
            lambda: 0.0,
            use_mean: true,
            ..MppiConfig::default()
        };
        let bounds = ActionBounds { low: case.low.clone(), high: case.high.clone() };
        let mut memory = None;
        for (d, decision) in case.decisions.iter().enumerate() {
            let what = |x: &str| format!("γ = {}, β = {}, decision {d}: {x}", case.gamma, case.beta);
            let mut normals = Recorded::new(decision.normals.clone());
            let mut streams = DecisionStreams::new(&["mppi-oracle", &d.to_string()]);
            let (fit, action, next) = mppi_fit_with_normals(&config, &model, &[0.0], &bounds, &mut streams, memory.as_ref(), &mut normals).unwrap();
            assert_eq!(normals.used(), decision.normals.len(), "{}", what("every recorded draw used, no more"));
            assert_eq!(fit.iterations.len(), decision.iterations.len());
            for (i, (ours, theirs)) in fit.iterations.iter().zip(&decision.iterations).enumerate() {
                close(&ours.elite_returns, &theirs.returns, &what(&format!("iteration {i}'s returns, best first")));
                close(&ours.mean, &theirs.mean, &what(&format!("iteration {i}'s mean")));
            }
            assert_eq!(fit.model_evals, (case.iterations * case.population * case.horizon * model.members) as u64);
            close(&action, &decision.action, &what("the executed action"));
            close(&next.mean, &decision.next_mean, &what("the mean carried to the next decision"));
            memory = Some(next);
        }
    }
}
