//! iCEM's coloured noise against the `colorednoise` package itself (PyPI; what martius-lab/iCEM
//! calls): its `powerlaw_psd_gaussian` on injected frequency-domain normals, called with iCEM's
//! shape (candidates, action dims, horizon), and ours on the same normals, every value within
//! 1e-9 (`tests/fixtures/colored_noise/make_fixture.py`).

use mcts_cem::plan::ColoredNoise;
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    beta: f64,
    candidates: usize,
    dims: usize,
    horizon: usize,
    normals: Vec<f64>,
    series: Vec<f64>,
}

#[derive(Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

#[test]
fn coloured_noise_matches_the_colorednoise_package_on_the_same_normals_within_1e_9() {
    let path = crate::common::repo().join("tests/fixtures/colored_noise/noise.json");
    let fixture: Fixture = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(fixture.cases.len(), 5);
    for case in &fixture.cases {
        let noise = ColoredNoise::new(case.beta, case.horizon);
        let count = case.candidates * case.dims;
        assert_eq!(case.normals.len(), count * noise.normals_per_series(), "β = {}: the package drew what we would", case.beta);
        let ours = noise.series(count, &case.normals);
        assert_eq!(ours.len(), case.series.len());
        for (i, (a, b)) in ours.iter().zip(&case.series).enumerate() {
            assert!((a - b).abs() < 1e-9, "β = {}, n = {}, value {i}: ours {a}, the package's {b}", case.beta, case.horizon);
        }
        // Unit-variance in expectation: over this small sample, the spread is of order 1.
        let var = case.series.iter().map(|v| v * v).sum::<f64>() / case.series.len() as f64;
        assert!(var > 0.05 && var < 20.0, "β = {}: variance {var}", case.beta);
    }
}
