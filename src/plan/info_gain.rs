//! Epistemic value: how much the ensemble's members disagree about the next state.
//!
//! Seed paper Eq. (18): EV = H(aggregate) − (1/M) Σ_m H(p_m), where the aggregate is the mixture
//! of the members' Gaussian predictions, its entropy estimated from samples by the
//! Kozachenko–Leonenko k-nearest-neighbour estimator (Eq. 20, k = 3), and H(p_m) is the
//! closed-form entropy of member m's diagonal Gaussian (Eq. 21).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use statrs::function::gamma::{digamma, ln_gamma};

use crate::rng::fill_standard_normals;
#[cfg(test)]
use crate::rng::standard_normal;

/// The neighbour rank k of the seed paper (and Tschantz).
pub const K: usize = 3;
/// Variances are floored here before a log (Tschantz: 1e-8).
const MIN_VAR: f64 = 1e-8;

/// Which constants the Kozachenko–Leonenko estimate uses (docs/design.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// Eq. (20) with consistent constants: ψ(N) − ψ(k) + ln c_d + (d/N) Σ ln ε_i, ε_i twice the
    /// distance to the k-th neighbour and c_d the volume of the ball of *diameter* 1
    /// (Kraskov et al. 2004); the same as ln V_d (unit radius) with the plain distance.
    Kl,
    /// Eq. (20) exactly as printed: ε_i twice the distance but c_d the *unit-radius* ball, which
    /// is high by d·ln 2 (a constant: it changes EV's scale against the reward, not CEM's ranking).
    PaperLiteral,
    /// Tschantz's code: ln(N − 1) − ψ(3) + ln V_d + (d/N) Σ ln y_i + 0.5 with y_i the distance to
    /// the 2nd non-self neighbour (the 3rd entry of a sorted row that includes self).
    Tschantz,
}

/// ln of the volume of the unit-radius d-ball: (d/2) ln π − ln Γ(d/2 + 1).
fn ln_unit_ball(d: usize) -> f64 {
    let h = d as f64 / 2.0;
    h * std::f64::consts::PI.ln() - ln_gamma(h + 1.0)
}

/// Σ_i ln max(scale · r_i, MIN_POSITIVE), r_i the distance from sample i to its `rank`-th
/// nearest other sample (rank 1 = nearest); `row` is working space.
fn sum_ln_neighbour_distances(samples: &[f64], d: usize, rank: usize, scale: f64, row: &mut Vec<f64>) -> f64 {
    let n = samples.len() / d;
    let mut sum = 0.0;
    for i in 0..n {
        row.clear();
        let xi = &samples[i * d..(i + 1) * d];
        for j in (0..n).filter(|&j| j != i) {
            let xj = &samples[j * d..(j + 1) * d];
            row.push(xi.iter().zip(xj).map(|(a, b)| (a - b) * (a - b)).sum::<f64>());
        }
        let (_, kth, _) = row.select_nth_unstable_by(rank - 1, f64::total_cmp);
        sum += (scale * kth.sqrt()).max(f64::MIN_POSITIVE).ln();
    }
    sum
}

/// Kozachenko–Leonenko entropy (nats) of `samples`: N points of dimension `d`, row-major.
/// Coincident points (distance 0) are floored at the smallest positive float.
pub fn knn_entropy(samples: &[f64], d: usize, estimator: Estimator) -> f64 {
    knn_entropy_with(samples, d, estimator, &mut Vec::new())
}

fn knn_entropy_with(samples: &[f64], d: usize, estimator: Estimator, row: &mut Vec<f64>) -> f64 {
    let n = samples.len() / d;
    assert!(n > K, "the k-NN estimator needs more than {K} samples, got {n}");
    let nf = n as f64;
    let mut sum_ln = |rank: usize, scale: f64| -> f64 { sum_ln_neighbour_distances(samples, d, rank, scale, row) };
    let df = d as f64;
    match estimator {
        Estimator::Kl => digamma(nf) - digamma(K as f64) + ln_unit_ball(d) + df / nf * sum_ln(K, 1.0),
        Estimator::PaperLiteral => digamma(nf) - digamma(K as f64) + ln_unit_ball(d) + df / nf * sum_ln(K, 2.0),
        Estimator::Tschantz => (nf - 1.0).ln() - digamma(K as f64) + ln_unit_ball(d) + df / nf * sum_ln(K - 1, 1.0) + 0.5,
    }
}

/// Closed-form entropy of a diagonal Gaussian (Eq. 21): ½ Σ_d ln(2πe σ²_d).
pub fn gaussian_entropy(var: &[f64]) -> f64 {
    let two_pi_e = 2.0 * std::f64::consts::PI * std::f64::consts::E;
    0.5 * var.iter().map(|v| (two_pi_e * v.max(MIN_VAR)).ln()).sum::<f64>()
}

/// The model's delta normaliser (Welford mean and population std of the state changes it was
/// trained on): information gain is measured in its units, as rl-inference measures it
/// (`renormalize_state_delta_means` / `_vars`).
#[derive(Debug, Clone, PartialEq)]
pub struct DeltaNormalizer {
    pub mean: Vec<f64>,
    /// Floored at [`MIN_STD`].
    pub std: Vec<f64>,
}

/// The delta normaliser's std floor (Tschantz: 1e-8).
pub const MIN_STD: f64 = 1e-8;

impl DeltaNormalizer {
    pub fn new(mean: Vec<f64>, std: Vec<f64>) -> Self {
        Self { mean, std: std.into_iter().map(|s| s.max(MIN_STD)).collect() }
    }

    /// The identity: deltas measured in raw units (hand-made models in tests).
    pub fn identity(d: usize) -> Self {
        Self::new(vec![0.0; d], vec![1.0; d])
    }
}

/// Epistemic value of one predicted step, Eq. (18): H(aggregate) − (1/M) Σ_m H(p_m).
/// `means[m]`, `vars[m]` are member m's Gaussian (diagonal, already normalised); the
/// aggregate's entropy is estimated from `samples_per_member` draws of each member.
pub fn epistemic_value(means: &[&[f64]], vars: &[&[f64]], samples_per_member: usize, estimator: Estimator, rng: &mut ChaCha8Rng) -> f64 {
    let mut gain = InfoGain::new(estimator, samples_per_member);
    gain.members.extend(means.iter().zip(vars).flat_map(|(m, v)| m.iter().chain(v.iter()).copied()));
    gain.value(means[0].len(), rng)
}

/// The estimator with its working buffers, reused from call to call: a planner pushes each
/// member's predicted state change for one step ([`InfoGain::push_member`]) and calls
/// [`InfoGain::value`], with no allocation per candidate per step once the buffers have grown.
/// The one place CEM and the tree compute EV.
pub struct InfoGain {
    pub estimator: Estimator,
    pub samples_per_member: usize,
    /// Member after member: its d normalised delta means, then its d normalised variances.
    pub members: Vec<f64>,
    draws: Vec<f64>,
    samples: Vec<f64>,
    row: Vec<f64>,
}

impl InfoGain {
    pub fn new(estimator: Estimator, samples_per_member: usize) -> Self {
        Self { estimator, samples_per_member, members: Vec::new(), draws: Vec::new(), samples: Vec::new(), row: Vec::new() }
    }

    /// Add one member's predicted state change N(Δμ, Δvar) (raw units, as `Dynamics::step`
    /// returns it), normalised by the model's delta normaliser: μ̃ = (Δμ − mean)/std,
    /// ṽ = Δvar/std² (rl-inference's `measures.py`). Never a next state: the members' particles
    /// drift apart along a rollout, and that spread is not the members' disagreement.
    pub fn push_member(&mut self, delta_mean: &[f32], delta_var: &[f32], norm: &DeltaNormalizer) {
        let d = delta_mean.len();
        self.members.extend((0..d).map(|k| (delta_mean[k] as f64 - norm.mean[k]) / norm.std[k]));
        self.members.extend((0..d).map(|k| delta_var[k] as f64 / (norm.std[k] * norm.std[k])));
    }

    /// EV (Eq. 18) of the members in [`InfoGain::members`] (dimension `d`), which it clears;
    /// the estimator's standard-normal draws come from `rng`, member after member, sample after
    /// sample, dimension after dimension.
    pub fn value(&mut self, d: usize, rng: &mut ChaCha8Rng) -> f64 {
        let count = self.members.len() / 2 * self.samples_per_member;
        let mut draws = std::mem::take(&mut self.draws);
        draws.resize(count, 0.0);
        fill_standard_normals(rng, &mut draws);
        let ev = self.value_with_draws(d, &draws);
        self.draws = draws;
        ev
    }

    /// EV with the standard-normal draws given ([members × samples_per_member × d], the order
    /// [`InfoGain::value`] draws them in): sample j of member m is μ̃_m + √ṽ_m · z_mj.
    pub fn value_with_draws(&mut self, d: usize, draws: &[f64]) -> f64 {
        self.samples.clear();
        let members = self.members.len() / (2 * d);
        assert_eq!(draws.len(), members * self.samples_per_member * d, "one draw per member, sample and dimension");
        let mut z = draws.chunks_exact(d);
        for member in self.members.chunks_exact(2 * d) {
            let (mu, var) = member.split_at(d);
            for _ in 0..self.samples_per_member {
                let z = z.next().expect("counted above");
                self.samples.extend((0..d).map(|k| mu[k] + var[k].max(0.0).sqrt() * z[k]));
            }
        }
        let entropies = self.members.chunks_exact(2 * d).map(|member| gaussian_entropy(&member[d..])).sum::<f64>() / members as f64;
        self.members.clear();
        knn_entropy_with(&self.samples, d, self.estimator, &mut self.row) - entropies
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;

    /// N samples of N(0, diag(σ²)) with σ_j = 0.5 + j/d (or 1 when `isotropic`), and its
    /// closed-form entropy.
    fn gaussian_with(n: usize, d: usize, key: &str, isotropic: bool) -> (Vec<f64>, f64) {
        let var: Vec<f64> = (0..d).map(|j| if isotropic { 1.0 } else { (0.5 + j as f64 / d as f64).powi(2) }).collect();
        let mut rng = stream(&["entropy", key]);
        let samples = (0..n).flat_map(|_| var.iter().map(|v| v.sqrt() * standard_normal(&mut rng)).collect::<Vec<_>>()).collect();
        (samples, gaussian_entropy(&var))
    }

    fn gaussian(n: usize, d: usize, key: &str) -> (Vec<f64>, f64) {
        gaussian_with(n, d, key, false)
    }

    /// Mean error of the estimate over `reps` independent sample sets.
    fn bias(n: usize, d: usize, isotropic: bool, reps: usize) -> f64 {
        (0..reps)
            .map(|r| {
                let (s, h) = gaussian_with(n, d, &format!("{n}-{d}-{r}"), isotropic);
                knn_entropy(&s, d, Estimator::Kl) - h
            })
            .sum::<f64>()
            / reps as f64
    }

    #[test]
    fn kl_estimates_gaussian_entropies_with_bias_shrinking_in_n() {
        // Tolerances at N = 5000: the k-NN estimator's bias grows with d and with anisotropy
        // (about 0.7 nats for an isotropic Gaussian at d = 19, docs/design.md §2; 1.2 measured when
        // the standard deviations span 0.5–1.45).
        for (d, isotropic, tol) in [(1, false, 0.05), (2, false, 0.08), (19, true, 1.0), (19, false, 1.5)] {
            let small = bias(10, d, isotropic, 20).abs();
            let mid = bias(200, d, isotropic, 4).abs();
            let large = bias(5000, d, isotropic, 1).abs();
            eprintln!("d = {d} (isotropic: {isotropic}): |bias| {small:.3} nats at N = 10, {mid:.3} at 200, {large:.3} at 5000");
            assert!(large < tol, "d = {d}: bias {large} at N = 5000 (tolerance {tol})");
            if d == 19 {
                assert!(large < mid && mid < small, "d = {d}: the bias shrinks with N");
            } else {
                // In one or two dimensions the bias is within the sampling noise at every N.
                assert!(small < 0.15 && mid < 0.15, "d = {d}: {small}, {mid}");
            }
        }
    }

    #[test]
    fn paper_literal_is_kl_plus_d_ln_2_and_tschantz_is_close_to_kl() {
        let (s, h) = gaussian(2000, 19, "literal");
        let kl = knn_entropy(&s, 19, Estimator::Kl);
        let literal = knn_entropy(&s, 19, Estimator::PaperLiteral);
        assert!((literal - kl - 19.0 * 2f64.ln()).abs() < 1e-9, "{literal} − {kl} = d ln 2");
        let tschantz = knn_entropy(&s, 19, Estimator::Tschantz);
        assert!((tschantz - h).abs() < 1.5 && (tschantz - kl).abs() < 1.0, "tschantz {tschantz}, kl {kl}, true {h}");
    }

    #[test]
    fn epistemic_value_is_zero_when_members_agree_and_grows_with_disagreement() {
        let d = 3;
        let var = vec![0.04; d];
        let ev = |spread: f64, spm: usize| -> f64 {
            let means: Vec<Vec<f64>> = (0..5).map(|m| vec![spread * m as f64; d]).collect();
            let m: Vec<&[f64]> = means.iter().map(|v| v.as_slice()).collect();
            let v: Vec<&[f64]> = (0..5).map(|_| var.as_slice()).collect();
            epistemic_value(&m, &v, spm, Estimator::Kl, &mut stream(&["ev", &spread.to_string()]))
        };
        let agree = ev(0.0, 400);
        assert!(agree.abs() < 0.1, "EV {agree} when all members predict the same Gaussian");
        let (small, large) = (ev(0.2, 400), ev(1.0, 400));
        assert!(agree < small && small < large, "EV grows with disagreement: {agree} < {small} < {large}");
    }
}
