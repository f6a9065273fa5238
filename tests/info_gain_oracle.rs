//! The information gain against an independent implementation: numpy code written from the
//! formulas (seed Eq. 18 as rl-inference's `measures.py` computes it: deltas normalised by the
//! model's delta normaliser, one Gaussian sample per member and draw, a k-NN entropy less the
//! members' mean Gaussian entropy), fed the same raw deltas, variances, normaliser statistics
//! and standard-normal draws (`tests/fixtures/info_gain/make_fixture.py`).

use mcts_cem::plan::info_gain::{DeltaNormalizer, Estimator, InfoGain};
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    estimator: Estimator,
    members: usize,
    dim: usize,
    samples_per_member: usize,
    delta_mean: Vec<f64>,
    delta_var: Vec<f64>,
    norm_mean: Vec<f64>,
    norm_std: Vec<f64>,
    draws: Vec<f64>,
    ev: f64,
}

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

#[test]
fn epistemic_value_matches_numpy_for_every_estimator_within_1e_9() {
    let path = crate::common::repo().join("tests/fixtures/info_gain/ev.json");
    let fixture: Fixture = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(fixture.cases.len(), 18, "6 shapes × 3 estimators");
    for case in &fixture.cases {
        let d = case.dim;
        let norm = DeltaNormalizer::new(case.norm_mean.clone(), case.norm_std.clone());
        let mut gain = InfoGain::new(case.estimator, case.samples_per_member);
        for m in 0..case.members {
            // The fixture's deltas are f32 values, as the model predicts them.
            let f32s = |x: &[f64]| x[m * d..(m + 1) * d].iter().map(|&v| v as f32).collect::<Vec<f32>>();
            gain.push_member(&f32s(&case.delta_mean), &f32s(&case.delta_var), &norm);
        }
        let ev = gain.value_with_draws(d, &case.draws);
        let what = format!("{:?}, {} members, d = {d}, {} per member", case.estimator, case.members, case.samples_per_member);
        assert!((ev - case.ev).abs() < 1e-9, "{what}: ours {ev}, numpy {}", case.ev);
    }
}
