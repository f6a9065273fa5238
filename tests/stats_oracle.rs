//! The confirmation tests against scipy and statsmodels (`tests/fixtures/stats/make_fixture.py`):
//! the one-sided paired t (`scipy.stats.ttest_rel` with `alternative`), TOST (statsmodels'
//! `ttost_paired`), Holm (statsmodels' `multipletests`) and Stouffer (`scipy.stats.combine_pvalues`
//! with weights), the exact sign-flip permutation test (`scipy.stats.permutation_test`), power,
//! seeds needed and the minimum detectable effect (statsmodels' `TTestPower`, scipy's `nct`) and
//! Clopper–Pearson (statsmodels' `proportion_confint(method="beta")`), every number within 1e-9
//! where the oracle is exact; seeds needed as whole numbers; the minimum detectable effect within
//! 1e-9 of the root of scipy's exact power (statsmodels' `solve_power`, which stops near 1e-7,
//! within 1e-6).

use crate::common::close;
use mcts_cem::analysis::stats::{
    clopper_pearson, holm, minimum_detectable, nct_cdf, one_sided_t, power, seeds_needed, seeds_needed_tost, sign_flip_p, stouffer, stouffer_weights, tost,
    tost_power, Side,
};
use serde::Deserialize;

#[derive(Deserialize)]
struct TCase {
    a: Vec<f64>,
    b: Vec<f64>,
    bound: f64,
    side: String,
    t: f64,
    p: f64,
}

#[derive(Deserialize)]
struct TostCase {
    a: Vec<f64>,
    b: Vec<f64>,
    margin: f64,
    p: f64,
    p_lower: f64,
    p_upper: f64,
}

#[derive(Deserialize)]
struct HolmCase {
    p: Vec<f64>,
    adjusted: Vec<f64>,
}

#[derive(Deserialize)]
struct StoufferCase {
    p: Vec<f64>,
    n: Vec<usize>,
    statistic: f64,
    p_combined: f64,
}

#[derive(Deserialize)]
struct PermutationCase {
    d: Vec<f64>,
    bound: f64,
    side: String,
    p: f64,
}

#[derive(Deserialize)]
struct PowerCase {
    d: f64,
    n: usize,
    alpha: f64,
    power: f64,
    nobs: f64,
    mde: f64,
    mde_statsmodels: f64,
}

#[derive(Deserialize)]
struct TostPowerCase {
    d: f64,
    m: f64,
    n: usize,
    alpha: f64,
    power: f64,
    simulated: f64,
    simulated_se: f64,
}

#[derive(Deserialize)]
struct NctCase {
    t: f64,
    df: f64,
    delta: f64,
    cdf: f64,
}

#[derive(Deserialize)]
struct ProportionCase {
    k: u64,
    n: u64,
    low: f64,
    high: f64,
}

#[derive(Deserialize)]
struct Fixture {
    t: Vec<TCase>,
    tost: Vec<TostCase>,
    holm: Vec<HolmCase>,
    stouffer: Vec<StoufferCase>,
    permutation: Vec<PermutationCase>,
    power: Vec<PowerCase>,
    tost_power: Vec<TostPowerCase>,
    nct: Vec<NctCase>,
    proportion: Vec<ProportionCase>,
}

fn side(name: &str) -> Side {
    if name == "greater" {
        Side::Greater
    } else {
        Side::Less
    }
}

fn fixture() -> Fixture {
    let path = crate::common::repo().join("tests/fixtures/stats/cases.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn differences(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a - b).collect()
}

#[test]
fn one_sided_paired_t_matches_scipy_ttest_rel() {
    let f = fixture();
    assert!(f.t.len() >= 40);
    for (i, c) in f.t.iter().enumerate() {
        let ours = one_sided_t(&differences(&c.a, &c.b), c.bound, side(&c.side));
        let what = format!("case {i} (n = {}, bound {}, {})", c.a.len(), c.bound, c.side);
        close(&[ours.t], &[c.t], &format!("{what}: t"));
        // p is a probability: absolute error.
        assert!((ours.p - c.p).abs() <= 1e-9, "{what}: p ours {}, scipy's {}", ours.p, c.p);
        if c.p < 1e-10 {
            assert!((ours.p / c.p - 1.0).abs() < 1e-6, "{what}: the far tail keeps its digits: {} vs {}", ours.p, c.p);
        }
    }
}

#[test]
fn tost_matches_statsmodels_ttost_paired() {
    for (i, c) in fixture().tost.iter().enumerate() {
        let ours = tost(&differences(&c.a, &c.b), c.margin);
        close(&[ours.p, ours.lower.p, ours.upper.p], &[c.p, c.p_lower, c.p_upper], &format!("TOST case {i} (n = {}, ±{})", c.a.len(), c.margin));
    }
}

#[test]
fn holm_matches_statsmodels_multipletests() {
    for (i, c) in fixture().holm.iter().enumerate() {
        close(&holm(&c.p), &c.adjusted, &format!("Holm case {i}"));
    }
}

#[test]
fn stouffer_matches_scipy_combine_pvalues() {
    for (i, c) in fixture().stouffer.iter().enumerate() {
        let (z, p) = stouffer(&c.p, &stouffer_weights(&c.n));
        close(&[z, p], &[c.statistic, c.p_combined], &format!("Stouffer case {i}"));
    }
}

#[test]
fn the_sign_flip_test_matches_scipy_permutation_test_exactly() {
    let f = fixture();
    assert!(f.permutation.len() >= 30);
    for (i, c) in f.permutation.iter().enumerate() {
        let ours = sign_flip_p(&c.d, c.bound, side(&c.side), "oracle").unwrap();
        close(&[ours], &[c.p], &format!("permutation case {i} (n = {}, bound {}, {})", c.d.len(), c.bound, c.side));
    }
}

#[test]
fn power_seeds_needed_and_the_minimum_detectable_effect_match_statsmodels() {
    let f = fixture();
    for c in &f.nct {
        close(&[nct_cdf(c.t, c.df, c.delta)], &[c.cdf], &format!("nct.cdf({}, {}, {})", c.t, c.df, c.delta));
    }
    for c in &f.power {
        let what = format!("d = {}, n = {}, α = {}", c.d, c.n, c.alpha);
        close(&[power(c.d, c.n, c.alpha)], &[c.power], &format!("{what}: power"));
        assert_eq!(seeds_needed(c.d, c.alpha, 0.8), Some((c.nobs.ceil() as usize).max(2)), "{what}: seeds needed (statsmodels' nobs {})", c.nobs);
        let mde = minimum_detectable(c.n, c.alpha, 0.8);
        close(&[mde], &[c.mde], &format!("{what}: minimum detectable effect (scipy's exact root)"));
        assert!((mde - c.mde_statsmodels).abs() < 1e-6, "{what}: ours {mde}, statsmodels' solve_power {}", c.mde_statsmodels);
    }
}

#[test]
fn tosts_power_is_scipys_closed_form_and_a_lower_bound_a_simulation_confirms() {
    for c in &fixture().tost_power {
        let what = format!("d = {}, ±{}, n = {}, α = {}", c.d, c.m, c.n, c.alpha);
        let ours = tost_power(c.d, c.m, c.n, c.alpha);
        close(&[ours], &[c.power], &format!("{what}: the closed form (scipy's nct)"));
        // The closed form leaves out both tests failing at once: never above the simulated power
        // (beyond its Monte Carlo error), and from 10 seeds on within it.
        assert!(ours <= c.simulated + 4.0 * c.simulated_se, "{what}: {ours} above the simulation's {}", c.simulated);
        if c.n >= 10 {
            assert!((ours - c.simulated).abs() <= 4.0 * c.simulated_se + 1e-3, "{what}: {ours} vs simulated {}", c.simulated);
        }
        // The seeds it asks for reach the power, one fewer does not.
        let n = seeds_needed_tost(c.d, c.m, c.alpha, 0.8).expect("|d| < m");
        assert!(tost_power(c.d, c.m, n, c.alpha) >= 0.8 && (n == 2 || tost_power(c.d, c.m, n - 1, c.alpha) < 0.8), "{what}: {n} seeds");
    }
    assert_eq!(seeds_needed_tost(1.0, 1.0, 0.025, 0.8), None, "a truth on the margin shows no equivalence");
}

#[test]
fn clopper_pearson_matches_statsmodels_proportion_confint_beta() {
    for c in &fixture().proportion {
        let (low, high) = clopper_pearson(c.k, c.n, 0.05);
        close(&[low, high], &[c.low, c.high], &format!("{} of {}", c.k, c.n));
    }
}
