//! The confirmation tests against scipy and statsmodels (`tests/fixtures/stats/make_fixture.py`):
//! the one-sided paired t (`scipy.stats.ttest_rel` with `alternative`), TOST (statsmodels'
//! `ttost_paired`), Holm (statsmodels' `multipletests`) and Stouffer (`scipy.stats.combine_pvalues`
//! with weights), every number within 1e-9.

use crate::common::close;
use mcts_cem::analysis::stats::{holm, one_sided_t, stouffer, stouffer_weights, tost, Side};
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
struct Fixture {
    t: Vec<TCase>,
    tost: Vec<TostCase>,
    holm: Vec<HolmCase>,
    stouffer: Vec<StoufferCase>,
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
        let side = if c.side == "greater" { Side::Greater } else { Side::Less };
        let ours = one_sided_t(&differences(&c.a, &c.b), c.bound, side);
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
