//! The machine's physical f32 peak: an FMA-throughput loop. cpuid does not say how many FMA
//! units a core has (one 512-bit unit, two, or 512-bit operations split over 256-bit units), so
//! the peak is measured: independent accumulators — more than the FMA latency times the units
//! — on every thread of the pool, at the widest vectors the CPU has.

use std::time::Instant;

/// Accumulators per thread: 16 registers of the 32 (AVX-512) or 12 of the 16 (AVX2) — enough to
/// hide a 4-cycle latency on two units.
const ACCUMULATORS_512: usize = 16;
const ACCUMULATORS_256: usize = 12;
const ITERATIONS: u64 = 20_000_000;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn fma_512(iterations: u64) -> f32 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm512_set1_ps(std::hint::black_box(0.999_999_9)), _mm512_set1_ps(std::hint::black_box(1e-7)));
    // Distinct starting values, or the compiler computes one chain for all.
    let mut acc: [__m512; ACCUMULATORS_512] = std::array::from_fn(|i| _mm512_set1_ps(std::hint::black_box(1.0 + i as f32)));
    for _ in 0..iterations {
        for x in acc.iter_mut() {
            *x = _mm512_fmadd_ps(*x, a, b);
        }
    }
    let sum = acc.iter().fold(_mm512_setzero_ps(), |s, &x| _mm512_add_ps(s, x));
    _mm512_reduce_add_ps(sum)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fma_256(iterations: u64) -> f32 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm256_set1_ps(std::hint::black_box(0.999_999_9)), _mm256_set1_ps(std::hint::black_box(1e-7)));
    let mut acc: [__m256; ACCUMULATORS_256] = std::array::from_fn(|i| _mm256_set1_ps(std::hint::black_box(1.0 + i as f32)));
    for _ in 0..iterations {
        for x in acc.iter_mut() {
            *x = _mm256_fmadd_ps(*x, a, b);
        }
    }
    let mut lanes = [0f32; 8];
    _mm256_storeu_ps(lanes.as_mut_ptr(), acc.iter().fold(_mm256_setzero_ps(), |s, &x| _mm256_add_ps(s, x)));
    lanes.iter().sum()
}

/// The best of 5 runs of the loop on `threads` threads at once, GFLOP/s, and the vectors it
/// used (`"512-bit"`, `"256-bit"`); `None` off x86-64 or without FMA.
pub fn fma_peak_gflops(threads: usize) -> Option<(f64, &'static str)> {
    #[cfg(target_arch = "x86_64")]
    {
        let (width, lanes, accumulators): (&'static str, usize, usize) = if std::arch::is_x86_feature_detected!("avx512f") {
            ("512-bit", 16, ACCUMULATORS_512)
        } else if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            ("256-bit", 8, ACCUMULATORS_256)
        } else {
            return None;
        };
        let run = || {
            // SAFETY: the feature each function enables was detected above.
            let sum = unsafe {
                if lanes == 16 {
                    fma_512(ITERATIONS)
                } else {
                    fma_256(ITERATIONS)
                }
            };
            std::hint::black_box(sum);
        };
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            std::thread::scope(|s| {
                for _ in 0..threads {
                    s.spawn(run);
                }
            });
            best = best.min(t.elapsed().as_secs_f64());
        }
        let flops = 2.0 * (lanes * accumulators * threads) as f64 * ITERATIONS as f64;
        Some((flops / best / 1e9, width))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = threads;
        None
    }
}
