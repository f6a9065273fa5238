//! Element-wise loops at the CPU's widest vectors, with the bits of the baseline build.
//!
//! The crate is compiled for baseline x86-64, so a loop the compiler vectorises runs 4 f32 lanes
//! (SSE2) even where the CPU has 16 (AVX-512). A kernel written with [`widest_fn!`] is compiled
//! three times — for AVX-512F, for AVX2 and as built — and each call runs the widest copy the CPU
//! reports at run time. The bits stay those of the baseline build: every lane of an element-wise
//! loop does the same IEEE operations at any width — Rust never contracts `a * b + c` into an
//! FMA, the e^x of `model::elementwise` is plain arithmetic, and division and `sqrt` are
//! correctly rounded in every instruction set — so only how many elements run at once changes.
//! A loop that reduces (sums across elements) keeps its order too: Rust never reassociates float
//! arithmetic, so the compiler cannot vectorise across the reduction. One exception, by Rust's
//! rules: the sign and payload of a NaN *result* are unspecified, so a NaN may come out with
//! another sign at another width (NaN stays NaN; a NaN in a model means it has diverged, which
//! fails the trial). The unit tests below run each kernel's wide copies against its baseline
//! copy, bit for bit for every non-NaN result, special values included.

/// A vector width [`widest_fn!`] compiles for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Width {
    Avx512,
    Avx2,
    /// As the crate is built (baseline x86-64: SSE2).
    Baseline,
}

/// The widest [`Width`] this CPU has (`is_x86_feature_detected!` caches its answer). rustc's
/// `avx512f` target feature also enables AVX2, FMA and F16C, which CPUID reports apart (a virtual
/// machine may hide one): the AVX-512 copy runs only where all four are there.
#[inline]
pub fn widest() -> Width {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f") && has!("avx2") && has!("fma") && has!("f16c") {
            return Width::Avx512;
        }
        if has!("avx2") {
            return Width::Avx2;
        }
    }
    Width::Baseline
}

/// `widest_fn! { fn name(args) { body } }` defines `name(width, args)`, which runs `body`
/// compiled for `width` — callers pass [`widest()`], the tests every width the CPU has. The body
/// is inlined into each copy, so its loops vectorise at that copy's width. `width` must be one the
/// CPU has (the function checks, and falls back to the baseline copy otherwise).
macro_rules! widest_fn {
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$doc])*
        $vis fn $name(width: $crate::model::widest::Width, $($arg: $ty),*) {
            #[inline(always)]
            fn body($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f")]
            unsafe fn avx512($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            unsafe fn avx2($($arg: $ty),*) {
                body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            {
                use $crate::model::widest::{widest, Width};
                match (width, widest()) {
                    // SAFETY: the CPU has AVX-512F, AVX2, FMA and F16C (`widest` checked).
                    (Width::Avx512, Width::Avx512) => return unsafe { avx512($($arg),*) },
                    // SAFETY: the CPU has AVX2 (`widest` checked it for either answer).
                    (Width::Avx2, Width::Avx512 | Width::Avx2) => return unsafe { avx2($($arg),*) },
                    _ => {}
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = width;
            body($($arg),*)
        }
    };
}

pub(crate) use widest_fn;

#[cfg(test)]
mod tests {
    use super::super::adam::{update, Step};
    use super::super::backprop::{add_rows, times_derivative};
    use super::super::dense::{bias_activation, bias_keep_activation, Activation};
    use super::super::inference::delta_and_variance;
    use super::*;

    /// The widths the CPU has besides the baseline.
    fn wide() -> Vec<Width> {
        match widest() {
            Width::Avx512 => vec![Width::Avx512, Width::Avx2],
            Width::Avx2 => vec![Width::Avx2],
            Width::Baseline => vec![],
        }
    }

    /// A sweep over the activations' and e^x's whole range at irregular steps, then the special
    /// values: ±0, ±∞, NaN, subnormals, the clamp's bounds and beyond. 16·k + 13 long, so every
    /// width's loop also runs its tail.
    fn values() -> Vec<f32> {
        let mut v: Vec<f32> = (0..4000).map(|i| -120.0 + 240.0 * ((i as f32 * 0.618_034) % 1.0)).collect();
        v.extend((0..2000).map(|i| (i as f32 - 1000.0) * 0.003_7));
        let specials = [
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            1e-40,
            -1e-40,
            f32::MIN_POSITIVE,
            88.0,
            88.000_01,
            -87.336_54,
            -87.34,
            89.0,
            -104.0,
            f32::MAX,
            f32::MIN,
        ];
        v.extend(specials);
        while v.len() % 16 != 13 {
            v.push(0.5);
        }
        v
    }

    /// Bits, every NaN as one (its sign and payload are unspecified, see the module docs).
    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| if x.is_nan() { f32::NAN.to_bits() } else { x.to_bits() }).collect()
    }

    #[test]
    fn every_kernel_gives_the_baseline_bits_at_every_width_the_cpu_has() {
        let x = values();
        // The project needs AVX2 (README.md), so there is always a width to check.
        assert!(!wide().is_empty(), "no AVX2 here: nothing to compare");
        for width in wide() {
            // Layers: a bias of 29 columns (rows of any width's tail), every activation; column 3
            // is −0.0, so that −0.0 inputs reach ReLU's max as −0.0.
            let mut bias: Vec<f32> = (0..29).map(|i| (i as f32 - 14.0) * 0.37).collect();
            bias[3] = -0.0;
            let rows = x.len() / 29 * 29;
            for activation in [Activation::Silu, Activation::Relu, Activation::Identity] {
                let (mut base, mut wide) = (x[..rows].to_vec(), x[..rows].to_vec());
                bias_activation(Width::Baseline, &mut base, &bias, activation);
                bias_activation(width, &mut wide, &bias, activation);
                assert_eq!(bits(&base), bits(&wide), "bias_activation {activation:?} at {width:?}");
                let (mut base, mut wide, mut z_base, mut z_wide) = (x[..rows].to_vec(), x[..rows].to_vec(), vec![], vec![]);
                bias_keep_activation(Width::Baseline, &mut base, &bias, activation, &mut z_base);
                bias_keep_activation(width, &mut wide, &bias, activation, &mut z_wide);
                assert_eq!((bits(&base), bits(&z_base)), (bits(&wide), bits(&z_wide)), "bias_keep_activation {activation:?} at {width:?}");
                let (mut base, mut wide) = (x.clone(), x.clone());
                let pre: Vec<f32> = x.iter().rev().copied().collect();
                times_derivative(Width::Baseline, &mut base, &pre, activation);
                times_derivative(width, &mut wide, &pre, activation);
                assert_eq!(bits(&base), bits(&wide), "times_derivative {activation:?} at {width:?}");
            }
            let (mut base, mut wide) = (bias.clone(), bias.clone());
            add_rows(Width::Baseline, &mut base, &x[..rows]);
            add_rows(width, &mut wide, &x[..rows]);
            assert_eq!(bits(&base), bits(&wide), "add_rows at {width:?}");

            // The ensemble's output pass at HalfCheetah's state size (19: rows of 38).
            let s = 19;
            let delta_mean: Vec<f32> = (0..s).map(|k| k as f32 * 0.1 - 0.9).collect();
            let delta_std: Vec<f32> = (0..s).map(|k| 0.05 + k as f32 * 0.7).collect();
            let rows = x.len() / (2 * s);
            let out = &x[..rows * 2 * s];
            let mut got = [(vec![0f32; rows * s], vec![0f32; rows * s]), (vec![0f32; rows * s], vec![0f32; rows * s])];
            for (w, (delta, var)) in [Width::Baseline, width].into_iter().zip(got.iter_mut()) {
                delta_and_variance(w, out, &delta_mean, &delta_std, -5.0, 4.0, delta, var);
            }
            assert_eq!((bits(&got[0].0), bits(&got[0].1)), (bits(&got[1].0), bits(&got[1].1)), "delta_and_variance at {width:?}");

            // Adam on gradients, moments and parameters drawn from the sweep.
            let step = Step { coef: 0.73, b1: 0.9, b2: 0.999, bc1: 0.271, bc2: 0.002_997, lr: 1e-3, eps: 1e-8 };
            let moments = |shift: usize| -> Vec<f32> { x.iter().cycle().skip(shift).take(x.len()).map(|v| v.abs() * 1e-3).collect() };
            let mut runs = Vec::new();
            for w in [Width::Baseline, width] {
                let (mut theta, mut m, mut v) = (x.clone(), moments(7), moments(11));
                let grad: Vec<f32> = x.iter().rev().copied().collect();
                update(w, &mut theta, &grad, &mut m, &mut v, step);
                runs.push((bits(&theta), bits(&m), bits(&v)));
            }
            assert_eq!(runs[0], runs[1], "Adam's update at {width:?}");
        }
    }
}
