//! Our `icem` against martius-lab/iCEM's `MpcICem` transcribed in numpy
//! (`tests/fixtures/icem/make_fixture.py`): two decisions of one episode on a hand-made model, the
//! reference's standard normals injected in the order it drew them (coloured noise β = 3 and 0.25,
//! white noise β = 0; a fourth case whose population reaches its floor of 2 · elites). Every iteration's population, elites (the kept ones from the iteration
//! before among them), refit mean and std, the executed action, and what the next decision starts
//! from (the shifted mean, the elites) agree within 1e-9; the second decision starts from our own
//! first decision's memory, so the warm start and the shifted elites are checked too.

use mcts_cem::env::ActionBounds;
use mcts_cem::plan::{icem_fit_with_normals, CemConfig, DecisionStreams, IcemConfig, IcemSettings, Recorded};
use serde::Deserialize;

use crate::common::clock::Clock;
use crate::common::{close, fixture_cases};

#[derive(Deserialize)]
struct Iteration {
    simulated: usize,
    population: usize,
    elite_returns: Vec<f64>,
    mean: Vec<f64>,
    std: Vec<f64>,
}

#[derive(Deserialize)]
struct Decision {
    normals: Vec<f64>,
    action: Vec<f64>,
    iterations: Vec<Iteration>,
    next_mean: Vec<f64>,
    elites: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Settings {
    horizon: usize,
    opt_iterations: usize,
    num_sim_traj: usize,
    elites_size: usize,
    noise_beta: f64,
    factor_decrease_num: f64,
    alpha: f64,
    init_std: f64,
    use_mean_actions: bool,
    fraction_elites_reused: f64,
}

#[derive(Deserialize)]
struct Case {
    settings: Settings,
    low: Vec<f64>,
    high: Vec<f64>,
    decisions: Vec<Decision>,
}

#[test]
fn two_icem_decisions_match_the_reference_controller_on_its_own_draws() {
    let cases: Vec<Case> = fixture_cases("tests/fixtures/icem/decisions.json");
    assert_eq!(cases.len(), 4);
    let model = Clock { members: 2 };
    for case in &cases {
        let p = &case.settings;
        let config = IcemConfig {
            cem: CemConfig {
                horizon: p.horizon,
                iterations: p.opt_iterations,
                candidates: p.num_sim_traj,
                top_k: p.elites_size,
                lambda: 0.0,
                use_mean: true,
                ..CemConfig::default()
            },
            icem: IcemSettings {
                beta: p.noise_beta,
                decay: p.factor_decrease_num,
                keep_fraction: p.fraction_elites_reused,
                alpha: p.alpha,
                init_std: p.init_std,
                use_mean_actions: p.use_mean_actions,
            },
        };
        let bounds = ActionBounds { low: case.low.clone(), high: case.high.clone() };
        let mut memory = None;
        for (d, decision) in case.decisions.iter().enumerate() {
            let what = |x: &str| format!("β = {}, decision {d}: {x}", p.noise_beta);
            let mut normals = Recorded::new(decision.normals.clone());
            let mut streams = DecisionStreams::new(&["icem-oracle", &d.to_string()]);
            let out = icem_fit_with_normals(&config, &model, &[0.0], &bounds, &mut streams, memory.as_ref(), &mut normals).unwrap();
            assert_eq!(normals.used(), decision.normals.len(), "{}", what("every recorded draw used, no more"));
            assert_eq!(out.fit.iterations.len(), decision.iterations.len());
            for (i, (ours, theirs)) in out.fit.iterations.iter().zip(&decision.iterations).enumerate() {
                close(&ours.elite_returns, &theirs.elite_returns, &what(&format!("iteration {i}'s elite returns (of {} paths)", theirs.population)));
                close(&ours.mean, &theirs.mean, &what(&format!("iteration {i}'s mean")));
                close(&ours.std, &theirs.std, &what(&format!("iteration {i}'s std")));
            }
            // Only what was simulated is counted: the kept elites carry their returns.
            let simulated: usize = decision.iterations.iter().map(|it| it.simulated).sum();
            assert_eq!(out.fit.model_evals, (simulated * p.horizon * model.members) as u64, "{}", what("model evaluations"));
            close(&out.action, &decision.action, &what("the executed action"));
            close(&out.memory.mean, &decision.next_mean, &what("the next decision's mean"));
            assert_eq!(out.memory.elites.len(), decision.elites.len(), "{}", what("elites"));
            for (e, (ours, theirs)) in out.memory.elites.iter().zip(&decision.elites).enumerate() {
                close(ours, theirs, &what(&format!("elite {e}")));
            }
            memory = Some(out.memory);
        }
    }
}
