//! gymnasium-style sanity checks of an environment (`mcts-cem check-env`).

use super::{ActionBounds, Env};
use crate::rng::stream;

/// One check: what was claimed and whether it held (with a reason when it did not).
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub claim: &'static str,
    pub failure: Option<String>,
}

/// Run every check on environments made by `make` (fresh ones where a check needs two).
pub fn check_env(make: &dyn Fn() -> Box<dyn Env>, steps: usize) -> Vec<Check> {
    let mut checks = Vec::new();
    let mut env = make();
    let bounds = env.action_bounds().clone();
    let n_obs = env.observation_size();

    let mut failure = None;
    let mut rng = stream(&["check-env", "actions"]);
    let obs = env.reset(&mut stream(&["check-env", "reset"]));
    let mut all_obs = vec![obs];
    for _ in 0..steps {
        let step = env.step(&bounds.sample(&mut rng));
        if !step.reward.is_finite() {
            failure.get_or_insert(format!("reward {} is not finite", step.reward));
        }
        let done = step.terminated;
        all_obs.push(step.obs);
        if done {
            env.reset(&mut rng);
        }
    }
    for obs in &all_obs {
        if obs.len() != n_obs {
            failure.get_or_insert(format!("observation of size {}, declared {n_obs}", obs.len()));
        } else if obs.iter().any(|x| !x.is_finite()) {
            failure.get_or_insert(format!("observation {obs:?} is not finite"));
        }
    }
    checks.push(Check { claim: "observations are finite and of the declared size; rewards are finite", failure });

    let a = make().reset(&mut stream(&["check-env", "seeded"]));
    let b = make().reset(&mut stream(&["check-env", "seeded"]));
    let c = make().reset(&mut stream(&["check-env", "other"]));
    let failure = if a != b {
        Some(format!("two resets from the same stream gave {a:?} and {b:?}"))
    } else if a == c {
        Some("resets from different streams gave the same state".into())
    } else {
        None
    };
    checks.push(Check { claim: "seeded resets are reproducible (and differ across streams)", failure });

    let state = {
        let mut e = make();
        e.reset(&mut stream(&["check-env", "state"]));
        e.state()
    };
    let outside: Vec<f64> = bounds.high.iter().zip(&bounds.low).map(|(h, l)| h + 3.0 * (h - l)).collect();
    let clipped = ActionBounds::clip(&bounds, &outside);
    let step_from = |action: &[f64]| {
        let mut e = make();
        e.reset_to(&state);
        e.step(action)
    };
    let (x, y) = (step_from(&outside), step_from(&clipped));
    let failure = (x.obs != y.obs).then(|| format!("{outside:?} and {clipped:?} led to {:?} and {:?}", x.obs, y.obs));
    checks.push(Check { claim: "actions outside the bounds are clipped", failure });

    let mut actions_rng = stream(&["check-env", "replay"]);
    let actions: Vec<Vec<f64>> = (0..steps.min(50)).map(|_| bounds.sample(&mut actions_rng)).collect();
    let replay = || {
        let mut e = make();
        e.reset_to(&state);
        actions.iter().map(|a| e.step(a)).collect::<Vec<_>>()
    };
    let failure = (replay() != replay()).then(|| "two replays of the same actions from the same state differ".to_string());
    checks.push(Check { claim: "reset_to then step is reproducible", failure });

    let mut e = make();
    e.reset_to(&state);
    let failure = (e.state() != state).then(|| format!("reset_to({state:?}) then state() gave {:?}", e.state()));
    checks.push(Check { claim: "state() returns what reset_to set", failure });
    checks
}
