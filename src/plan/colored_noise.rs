//! Temporally coloured Gaussian noise, iCEM's action-sequence noise (Pinneri et al. 2020,
//! "Sample-efficient Cross-Entropy Method for Real-time Planning", §3.1): along the horizon its
//! power spectral density falls as 1/f^β — β = 0 is white noise, a larger β gives smoother,
//! lower-frequency action sequences (docs/design.md §9).
//!
//! Computed as the `colorednoise` package's `powerlaw_psd_gaussian` (version 2.2.0, what the
//! iCEM reference calls; `tests/fixtures/colored_noise/` holds its outputs on given normals):
//! with n steps and the frequencies f_k = k · (1/n), k = 0 … ⌊n/2⌋, the zero frequency scaled as
//! the first (f_0 := f_1), amplitudes s_k = f_k^(−β/2); the spectrum X_k = s_k (z_k + i z'_k) of
//! standard normals z (all real parts drawn first, then all imaginary parts), the zero frequency
//! (and for even n the Nyquist frequency) real with its magnitude × √2; the series is the
//! inverse real DFT of X divided by σ = 2 √(Σ_{k≥1} w_k²) / n, where w_k = s_k except that the
//! Nyquist term's is halved for even n. (Versions before 2.1 lacked the two √2: the variance at
//! n = 30 is then 1.027 for β = 0.25 instead of 1.068.)

/// The noise of one length and exponent: its amplitudes, normaliser and DFT table.
#[derive(Debug, Clone)]
pub struct ColoredNoise {
    beta: f64,
    n: usize,
    /// s_k, k = 0 … ⌊n/2⌋ (the reference's `s_scale`).
    scale: Vec<f64>,
    sigma: f64,
    /// cos and sin of 2π j / n, j = 0 … n − 1.
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl ColoredNoise {
    /// The noise of exponent `beta` ≥ 0 over `n` steps, n ≥ 2 for β > 0 (β = 0: plain standard
    /// normals, as the reference draws them without the spectrum).
    pub fn new(beta: f64, n: usize) -> Self {
        assert!(beta >= 0.0 && (n >= 2 || (beta == 0.0 && n >= 1)), "coloured noise needs β ≥ 0, and n ≥ 2 steps for β > 0");
        if beta == 0.0 {
            return Self { beta, n, scale: Vec::new(), sigma: 1.0, cos: Vec::new(), sin: Vec::new() };
        }
        let m = n / 2 + 1;
        let step = 1.0 / n as f64;
        let mut f: Vec<f64> = (0..m).map(|k| k as f64 * step).collect();
        // The cutoff f_min = 1/n: every frequency below it (only f_0) takes f_min's scale.
        let below = f.iter().filter(|&&x| x < step).count();
        if below > 0 && below < m {
            let at = f[below];
            f[..below].iter_mut().for_each(|x| *x = at);
        }
        let scale: Vec<f64> = f.iter().map(|&x| x.powf(-beta / 2.0)).collect();
        let mut w: Vec<f64> = scale[1..].to_vec();
        if let Some(last) = w.last_mut() {
            *last *= (1 + n % 2) as f64 / 2.0;
        }
        let sigma = 2.0 * w.iter().map(|x| x * x).sum::<f64>().sqrt() / n as f64;
        let angle = |j: usize| 2.0 * std::f64::consts::PI * j as f64 / n as f64;
        Self { beta, n, scale, sigma, cos: (0..n).map(|j| angle(j).cos()).collect(), sin: (0..n).map(|j| angle(j).sin()).collect() }
    }

    /// Whether this is white noise (β = 0): the normals themselves.
    pub fn is_white(&self) -> bool {
        self.beta == 0.0
    }

    /// The steps of one series.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Never: a series has at least two steps.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Standard normals one series takes: n for white noise, else a real and an imaginary part
    /// per frequency.
    pub fn normals_per_series(&self) -> usize {
        if self.beta == 0.0 {
            self.n
        } else {
            2 * self.scale.len()
        }
    }

    /// `count` series, series-major, from `normals` (`count · normals_per_series()` standard
    /// normals in the reference's order: for coloured noise every series' real parts, then
    /// every series' imaginary parts; for white noise the values themselves).
    pub fn series(&self, count: usize, normals: &[f64]) -> Vec<f64> {
        assert_eq!(normals.len(), count * self.normals_per_series(), "normals for {count} series");
        if self.beta == 0.0 {
            return normals.to_vec();
        }
        let (n, m) = (self.n, self.scale.len());
        let (real, imag) = normals.split_at(count * m);
        let mut out = vec![0.0; count * n];
        let mut spectrum = vec![(0.0, 0.0); m];
        for c in 0..count {
            for k in 0..m {
                spectrum[k] = (self.scale[k] * real[c * m + k], self.scale[k] * imag[c * m + k]);
            }
            spectrum[0] = (spectrum[0].0 * std::f64::consts::SQRT_2, 0.0);
            if n % 2 == 0 {
                spectrum[m - 1] = (spectrum[m - 1].0 * std::f64::consts::SQRT_2, 0.0);
            }
            for (t, y) in out[c * n..(c + 1) * n].iter_mut().enumerate() {
                *y = self.inverse_dft(&spectrum, t) / self.sigma;
            }
        }
        out
    }

    /// Step `t` of the inverse real DFT of the half spectrum `x` (numpy's `irfft`: the
    /// zero-frequency and, for even n, Nyquist imaginary parts ignored).
    fn inverse_dft(&self, x: &[(f64, f64)], t: usize) -> f64 {
        let (n, m) = (self.n, x.len());
        let paired = if n % 2 == 0 { m - 1 } else { m };
        let mut sum = x[0].0;
        for (k, &(re, im)) in x.iter().enumerate().take(paired).skip(1) {
            let j = (k * t) % n;
            sum += 2.0 * (re * self.cos[j] - im * self.sin[j]);
        }
        if n % 2 == 0 {
            sum += x[m - 1].0 * self.cos[(n / 2 * t) % n];
        }
        sum / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_is_the_normals_themselves() {
        let noise = ColoredNoise::new(0.0, 5);
        let z = [0.1, -0.2, 0.3, 1.5, -2.0, 0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(noise.series(2, &z), z.to_vec());
    }

    #[test]
    fn a_single_frequency_is_a_cosine_at_that_frequency() {
        // Only f_1's real part: the series is 2·s_1·cos(2πt/n)/(nσ), every step.
        let noise = ColoredNoise::new(2.0, 8);
        let m = 5;
        let mut z = vec![0.0; 2 * m];
        z[1] = 1.0;
        let y = noise.series(1, &z);
        for (t, &v) in y.iter().enumerate() {
            let want = 2.0 * noise.scale[1] * (2.0 * std::f64::consts::PI * t as f64 / 8.0).cos() / 8.0 / noise.sigma;
            assert!((v - want).abs() < 1e-12, "{t}: {v} vs {want}");
        }
    }
}
