//! The element-wise kernels of every path — the planners' forward pass, training's forward and
//! backward — in plain f32 arithmetic: e^x by range reduction and a polynomial (Cephes' `expf`)
//! instead of a libm call, so that loops over them vectorise, and so that every CPU, vector
//! width and lane computes the same bits (no FMA contraction, no table), which lets
//! `model::widest` run the loops calling them at the CPU's widest vectors.
//! Within 2 ulp of libm's `expf` (tested).

/// ln 2 split for Cody–Waite reduction: C1 + C2 = ln 2, C1 exact in few bits.
const C1: f32 = 0.693_359_4;
const C2: f32 = -2.121_944_4e-4;
const LOG2E: f32 = std::f32::consts::LOG2_E;
/// e^88 is finite in f32 and 2^127 its largest scale; e^−87.3 is the smallest normal.
const HI: f32 = 88.0;
const LO: f32 = -87.336_54;

/// 1.5·2^23: adding it rounds an f32 of magnitude below 2^22 to an integer (ties to even), which
/// then sits in the low mantissa bits: a floor without a libm call, so the loop vectorises on
/// the baseline x86-64 target (SSE2).
const ROUNDER: f32 = 12_582_912.0;

/// e^x (Cephes `expf`): x = n·ln 2 + r with |r| ≤ ½ ln 2 (n the nearest integer to x·log₂e),
/// e^r by a degree-6 polynomial, times 2^n built in the exponent bits. Clamped to
/// [−87.34, 88]; NaN stays NaN.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let x = x.clamp(LO, HI); // NaN stays NaN
    let t = x * LOG2E + ROUNDER;
    let n = t - ROUNDER;
    let r = x - n * C1 - n * C2;
    let z = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_2e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r + 1.666_666_5e-1) * r + 0.5; // Cephes' 5.0000001e-1, which is 0.5 in f32
    let y = p * z + r + 1.0;
    // n + 127 in the exponent field: t's low mantissa bits hold n (offset by ROUNDER's).
    let exponent = (t.to_bits() as i32 - ROUNDER.to_bits() as i32 + 127) as u32;
    y * f32::from_bits(exponent << 23)
}

/// The logistic function 1 / (1 + e^(−z)).
#[inline(always)]
pub fn sigmoid(z: f32) -> f32 {
    1.0 / (1.0 + exp(-z))
}

/// swish (SiLU), z·σ(z), computed as z / (1 + e^(−z)).
#[inline(always)]
pub fn swish(z: f32) -> f32 {
    z / (1.0 + exp(-z))
}

/// d swish / dz = σ(z)(1 + z(1 − σ(z))).
#[inline(always)]
pub fn swish_grad(z: f32) -> f32 {
    let s = sigmoid(z);
    s * (1.0 + z * (1.0 - s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f32, b: f32) -> u32 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
    }

    #[test]
    fn exp_is_within_2_ulp_of_libm_over_its_range() {
        let mut worst = (0, 0.0f32);
        let mut x = -87.0f32;
        while x < 88.0 {
            let u = ulps(exp(x), x.exp());
            if u > worst.0 {
                worst = (u, x);
            }
            x += 0.000_731;
        }
        assert!(worst.0 <= 2, "{} ulp at x = {}", worst.0, worst.1);
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(f32::NAN).is_nan() && exp(1000.0).is_finite() && exp(-1000.0) > 0.0);
    }

    #[test]
    fn swish_and_its_gradient_agree_with_their_definitions() {
        for z in [-30.0f32, -4.0, -0.5, 0.0, 0.25, 3.0, 40.0] {
            let s = 1.0 / (1.0 + (-z as f64).exp());
            assert!((swish(z) as f64 - z as f64 * s).abs() <= 1e-6 * (1.0 + z.abs() as f64), "swish({z})");
            let grad = s * (1.0 + z as f64 * (1.0 - s));
            assert!((swish_grad(z) as f64 - grad).abs() < 1e-6, "swish'({z})");
            assert!((sigmoid(z) as f64 - s).abs() < 1e-7, "σ({z})");
        }
    }
}
