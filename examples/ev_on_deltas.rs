//! The information gain of one real decision, per planning step, measured two ways: on the
//! members' predicted state *changes* (seed Eq. 18 as rl-inference computes it; what the
//! planners do) and, as this project once did by mistake, on the members' next states. At the
//! Sparse Mountain Car configuration of experiments/paper/sparse_mountain_car.toml: a model
//! trained on trial seed 0's seed episode, the CEM fit of the first planned decision, then its
//! mean plan rolled out with sampled particles; both measures see the same particles and draws.
//!
//!     cargo run --release --example ev_on_deltas

use mcts_cem::experiment::records::Phase;
use mcts_cem::experiment::{run_episode, EpisodeStreams, Manifest};
use mcts_cem::model::{train, ReplayBuffer};
use mcts_cem::plan::info_gain::{DeltaNormalizer, InfoGain};
use mcts_cem::plan::{cem_fit, next_states, CemConfig, Dynamics, RandomPlanner};
use mcts_cem::rng::{fill_standard_normals, stream};

fn main() {
    let path = std::path::Path::new("experiments/paper/sparse_mountain_car.toml");
    let trials = Manifest::load(path).expect("the paper manifest").trials().unwrap();
    let trial = trials.iter().find(|t| t.planner_label == "cem" && t.seed == 0).unwrap();
    let cem: &CemConfig = trial.planner.get().expect("a cem trial");
    let mut env = trial.env.build_agent_env();
    let mut buffer = ReplayBuffer::default();
    let seed_policy = RandomPlanner::new(env.action_bounds().clone());
    let streams = |step: usize| EpisodeStreams::decision(trial, Phase::Seed, 0, step);
    run_episode(&mut env, &seed_policy, None, &mut EpisodeStreams::reset(trial, 0), &streams, &mut buffer).unwrap();
    let config = trial.model.as_ref().unwrap();
    let (model, _) = train(&buffer, config, &mut EpisodeStreams::model_init(trial, 1), &mut EpisodeStreams::minibatches(trial, 1)).unwrap();
    let obs = env.reset(&mut EpisodeStreams::reset(trial, 1));
    let fit = cem_fit(cem, &model, &obs, env.action_bounds(), &mut EpisodeStreams::decision(trial, Phase::Plan, 1, 0)).unwrap();
    println!("Sparse Mountain Car, trial cem seed 0, first planned decision (episode 1, step 0): {} transitions, {} members", buffer.len(), model.members());
    println!("CEM fit: predicted return {:.3} = reward {:.3} + λ·EV {:.3}", fit.predicted_return, fit.predicted_reward, fit.predicted_ev);

    // The fitted mean plan, one candidate, each member its own sampled particle.
    let (e, s) = (model.members(), model.state_dim());
    let norm = model.delta_normalizer();
    let scale = DeltaNormalizer::new(vec![0.0; s], norm.std.clone());
    let mut states: Vec<f32> = (0..e).flat_map(|_| obs.iter().map(|&x| x as f32)).collect();
    let (mut on_deltas, mut on_next) = (InfoGain::new(cem.estimator, cem.samples_per_member), InfoGain::new(cem.estimator, cem.samples_per_member));
    let mut rng = stream(&["ev-on-deltas", "particles"]);
    let mut draws_rng = stream(&["ev-on-deltas", "draws"]);
    let (mut sum_new, mut sum_old) = (0.0, 0.0);
    println!("step  EV on state changes  EV on next states (the old bug)  members' spread of x (raw)");
    for t in 0..cem.horizon {
        let action = [fit.gaussian.mean[t] as f32];
        let (delta, var) = model.step(&states, &action, 1).unwrap();
        let next = next_states(&states, &delta);
        for m in 0..e {
            let at = m * s..(m + 1) * s;
            on_deltas.push_member(&delta[at.clone()], &var[at.clone()], &norm);
            // The old code: next states divided by the delta scale, no mean subtracted.
            on_next.push_member(&next[at.clone()], &var[at], &scale);
        }
        let mut draws = vec![0.0; e * cem.samples_per_member * s];
        fill_standard_normals(&mut draws_rng, &mut draws);
        let (new, old) = (on_deltas.value_with_draws(s, &draws), on_next.value_with_draws(s, &draws));
        let xs: Vec<f32> = (0..e).map(|m| next[m * s]).collect();
        let spread = xs.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b)) - xs.iter().fold(f32::INFINITY, |a, &b| a.min(b));
        println!("{t:>4}  {new:>19.3}  {old:>31.3}  {spread:>26.5}");
        (sum_new, sum_old) = (sum_new + new, sum_old + old);
        let mut noise = vec![0.0; next.len()];
        fill_standard_normals(&mut rng, &mut noise);
        states = next.iter().zip(&var).zip(&noise).map(|((&mu, &v), &z)| mu + v.max(0.0).sqrt() * z as f32).collect();
    }
    let h = cem.horizon as f64;
    println!("mean per step: {:.3} nats on state changes, {:.3} on next states (ln {e} = {:.3})", sum_new / h, sum_old / h, (e as f64).ln());
}
