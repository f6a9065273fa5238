//! The two summation orders of gemm 0.19.0 that depend on the CPU's vector width, written out at
//! the width of its x86-v3 (AVX2 + FMA) kernels, so that they give the same bits on every CPU
//! with FMA, AVX-512 or not (`model::matmul` routes to them; docs/design.md §5).
//!
//! Both are dot products of two contiguous rows of length `k`. Every other product gemm computes
//! (its microkernel, its column-major gemv, its k ≤ 2 `gevv`) keeps one accumulator per output
//! element and adds along the depth in order, so its bits do not depend on the width and gemm
//! keeps them. The arithmetic here is the kernels' own — correctly rounded FMAs and additions in
//! a fixed order — so a lane array and a hardware vector give the same result; the FMA target
//! feature only decides whether `f32::mul_add` is one instruction or a libm call.

/// The lanes of an x86-v3 f32 vector: the width the default build's kernels had.
const LANES: usize = 8;

/// gemm's horizontal kernel (`horizontal_kernel!`, products with m·n ≤ 256, both operands
/// contiguous along the depth) at 8 lanes: lane `l` accumulates the depths `d ≡ l (mod 8)` with
/// FMAs in order, the last partial vector masked (its missing lanes add `0·0`), then the x86-v3
/// `reduce_sum`: ((a₀+a₄)+(a₂+a₆)) + ((a₁+a₅)+(a₃+a₇)).
pub fn horizontal_dot(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA, the only feature the function enables.
        return unsafe { horizontal_dot_fma(a, b) };
    }
    horizontal_dot_lanes(a, b)
}

/// gemm's row-major gemv (`mixed_gemv_rowmajor`, n = 1 or m = 1 products not taken by the
/// horizontal kernel) at 8 lanes: eight vector accumulators over 64-deep blocks, added pairwise
/// ((0+1)+(2+3)) + ((4+5)+(6+7)); one accumulator over the remaining whole vectors; its lanes
/// added left to right; the last `k mod 8` depths with scalar FMAs.
pub fn gemv_rowmajor_dot(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA, the only feature the function enables.
        return unsafe { gemv_rowmajor_dot_fma(a, b) };
    }
    gemv_rowmajor_dot_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn horizontal_dot_fma(a: &[f32], b: &[f32]) -> f32 {
    horizontal_dot_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn gemv_rowmajor_dot_fma(a: &[f32], b: &[f32]) -> f32 {
    gemv_rowmajor_dot_lanes(a, b)
}

/// One vector FMA: `acc[l] = a[l]·b[l] + acc[l]`, rounded once.
#[inline(always)]
fn fma_lanes(acc: &mut [f32; LANES], a: &[f32], b: &[f32]) {
    for l in 0..LANES {
        acc[l] = a[l].mul_add(b[l], acc[l]);
    }
}

#[inline(always)]
fn add_lanes(x: [f32; LANES], y: [f32; LANES]) -> [f32; LANES] {
    std::array::from_fn(|l| x[l] + y[l])
}

#[inline(always)]
fn horizontal_dot_lanes(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len(), "dot product operands");
    let k = a.len();
    let whole = k / LANES * LANES;
    let mut acc = [0.0f32; LANES];
    for d in (0..whole).step_by(LANES) {
        fma_lanes(&mut acc, &a[d..d + LANES], &b[d..d + LANES]);
    }
    if whole < k {
        // The masked load: lanes past the end read 0.
        let (mut ta, mut tb) = ([0.0f32; LANES], [0.0f32; LANES]);
        ta[..k - whole].copy_from_slice(&a[whole..]);
        tb[..k - whole].copy_from_slice(&b[whole..]);
        fma_lanes(&mut acc, &ta, &tb);
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

#[inline(always)]
fn gemv_rowmajor_dot_lanes(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len(), "dot product operands");
    let k = a.len();
    let block = 8 * LANES;
    let (blocks, whole) = (k / block * block, k / LANES * LANES);
    let mut accs = [[0.0f32; LANES]; 8];
    for d in (0..blocks).step_by(block) {
        for (j, acc) in accs.iter_mut().enumerate() {
            let at = d + j * LANES;
            fma_lanes(acc, &a[at..at + LANES], &b[at..at + LANES]);
        }
    }
    let [a0, a1, a2, a3, a4, a5, a6, a7] = accs;
    let mut acc = add_lanes(add_lanes(add_lanes(a0, a1), add_lanes(a2, a3)), add_lanes(add_lanes(a4, a5), add_lanes(a6, a7)));
    for d in (blocks..whole).step_by(LANES) {
        fma_lanes(&mut acc, &a[d..d + LANES], &b[d..d + LANES]);
    }
    let mut sum = acc[0];
    for &lane in &acc[1..] {
        sum += lane;
    }
    for d in whole..k {
        sum = a[d].mul_add(b[d], sum);
    }
    sum
}
