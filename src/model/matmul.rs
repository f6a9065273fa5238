//! The fused executor's one matrix product, with the same bits on every x86-64 CPU with AVX2 and
//! FMA, AVX-512 or not, at the speed of the widest kernels the CPU has (docs/design.md §5).
//!
//! gemm 0.19.0 (the kernel candle calls) picks its kernels at run time: x86-v4 (16 lanes) where
//! the CPU has AVX-512, x86-v3 (8 lanes) otherwise. Its microkernel keeps one accumulator per
//! output element and adds along the depth in order, so the width changes how many outputs it
//! computes at once but not a bit of any of them; so do its column-major gemv and its k ≤ 2
//! `gevv`. Two of its paths sum one output across the lanes instead — the horizontal kernel
//! (m·n ≤ 256 with both operands contiguous along the depth) and the row-major gemv (n = 1 or
//! m = 1 with the same strides) — and those bits depend on the width. [`matmul`] sends exactly
//! the calls gemm would send down those two paths, by gemm's own dispatch predicate
//! ([`Route`]), to `model::fixed_order`, which sums them in the x86-v3 order on every CPU; every
//! other call goes to gemm. So the default build's results are those it gave when it ran the
//! x86-v3 kernels only, and `tests/matmul.rs` checks every route against a scalar model of that
//! order, bit for bit.
//!
//! A product deeper than [`DEPTH_CHUNK`] is cut into depth chunks summed in order: gemm's own
//! depth blocking above 512 follows the L1 cache's geometry (1,250 deep: 2 × 625 on a 48 KiB
//! 12-way L1, 3 × 417 on a 32 KiB 8-way one), which would make the reward model's gradient over
//! E·B rows, and so every result after it, differ between CPUs.

use gemm::{gemm, Parallelism};

use super::fixed_order;

/// A matrix operand of [`matmul`]: row-major as stored, or the transpose of what is stored.
#[derive(Clone, Copy)]
pub struct Operand<'a> {
    pub data: &'a [f32],
    pub transposed: bool,
}

impl<'a> Operand<'a> {
    pub fn plain(data: &'a [f32]) -> Self {
        Self { data, transposed: false }
    }
    pub fn transposed(data: &'a [f32]) -> Self {
        Self { data, transposed: true }
    }
    pub fn stored(data: &'a [f32], transposed: bool) -> Self {
        Self { data, transposed }
    }
    /// (row stride, column stride) of the `rows × cols` matrix this operand stands for.
    fn strides(&self, rows: usize, cols: usize) -> (isize, isize) {
        if self.transposed {
            (1, rows as isize)
        } else {
            (cols as isize, 1)
        }
    }
}

/// The deepest product gemm sums in one pass on every CPU: its depth block is `k` itself up to
/// 512 (`gemm_common::cache::kernel_params` takes the larger of 512 and an L1-derived size,
/// capped at `k`; the horizontal kernel's block is 1,024), so a chunk of at most this depth sums
/// in the same order everywhere.
pub const DEPTH_CHUNK: usize = 512;

/// `dst` [m, n] = lhs [m, k] · rhs [k, n] (or `+=` with `accumulate`), row-major. For k ≤
/// [`DEPTH_CHUNK`] with `accumulate = false` it is candle's `x.matmul(w)?` call on an x86-v3
/// CPU exactly (the same gemm, the same strides). A deeper product is summed chunk by chunk of
/// the depth, in order. `threads` > 1 lets gemm split the work over the current rayon pool:
/// same bits either way.
#[allow(clippy::too_many_arguments)]
pub fn matmul(dst: &mut [f32], m: usize, n: usize, k: usize, lhs: Operand, rhs: Operand, accumulate: bool, threads: usize) {
    assert!(dst.len() == m * n && lhs.data.len() == m * k && rhs.data.len() == k * n, "matmul shapes");
    if m == 0 || n == 0 {
        return;
    }
    let ((lhs_rs, lhs_cs), (rhs_rs, rhs_cs)) = (lhs.strides(m, k), rhs.strides(k, n));
    let mut start = 0;
    loop {
        let depth = (k - start).min(DEPTH_CHUNK);
        // SAFETY: the lengths are checked above against the strides' extents, and the chunk's
        // columns of lhs (rows of rhs) `start .. start + depth` lie inside them; `dst` is a
        // unique borrow, so it aliases neither operand.
        let product = unsafe {
            Product {
                m,
                n,
                k: depth,
                dst: dst.as_mut_ptr(),
                dst_cs: 1,
                dst_rs: n as isize,
                lhs: lhs.data.as_ptr().offset(start as isize * lhs_cs),
                lhs_cs,
                lhs_rs,
                rhs: rhs.data.as_ptr().offset(start as isize * rhs_rs),
                rhs_cs,
                rhs_rs,
            }
        };
        // The first chunk writes (or adds to) `dst` as asked; every later one adds to it.
        // SAFETY: as above.
        unsafe { product.run(accumulate || start > 0, threads) };
        start += depth;
        if start >= k {
            break;
        }
    }
}

/// Where gemm 0.19.0's `gemm_basic_generic` sends an f32 product (after `gemm::gemm` has
/// transposed it to a column-major destination), in its order of tests.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Route {
    /// m·n ≤ 256, lhs contiguous along the depth (`lhs_cs = 1`) and rhs too (`rhs_rs = 1`):
    /// the horizontal kernel. Width-dependent.
    Horizontal,
    /// n ≤ 1 (or m ≤ 1, operands swapped) with both operands contiguous along the depth: the
    /// row-major gemv. Width-dependent.
    GemvRowMajor { swapped: bool },
    /// Everything else — k ≤ 2 (`gevv`), the column-major gemv, the microkernel: one
    /// accumulator per output, in depth order, at any width.
    Gemm,
}

/// One gemm call's arguments (f32, α and β fixed to plain assignment or accumulation).
struct Product {
    m: usize,
    n: usize,
    k: usize,
    dst: *mut f32,
    dst_cs: isize,
    dst_rs: isize,
    lhs: *const f32,
    lhs_cs: isize,
    lhs_rs: isize,
    rhs: *const f32,
    rhs_cs: isize,
    rhs_rs: isize,
}

impl Product {
    /// gemm's first step: a destination stored by rows is computed as dstᵀ = rhsᵀ · lhsᵀ.
    fn as_gemm_sees_it(&self) -> Self {
        if self.dst_cs.abs() < self.dst_rs.abs() {
            Self {
                m: self.n,
                n: self.m,
                k: self.k,
                dst: self.dst,
                dst_cs: self.dst_rs,
                dst_rs: self.dst_cs,
                lhs: self.rhs,
                lhs_cs: self.rhs_rs,
                lhs_rs: self.rhs_cs,
                rhs: self.lhs,
                rhs_cs: self.lhs_rs,
                rhs_rs: self.lhs_cs,
            }
        } else {
            Self { ..*self }
        }
    }

    /// gemm's dispatch predicate, test for test (`gemm_basic_generic`, x86, f32, no conjugates).
    fn route(&self) -> Route {
        let p = self.as_gemm_sees_it();
        debug_assert!(p.dst_cs >= 0 && p.dst_rs >= 0 && p.lhs_cs >= 0, "the fused executor's strides are positive");
        let depth_contiguous = p.lhs_cs == 1 && p.rhs_rs == 1;
        if p.k == 0 {
            Route::Gemm
        } else if depth_contiguous && p.m * p.n <= 16 * 16 {
            Route::Horizontal
        } else if p.k <= 2 || (p.n <= 1 && p.lhs_rs == 1 && p.dst_rs == 1) {
            Route::Gemm
        } else if p.n <= 1 && depth_contiguous {
            Route::GemvRowMajor { swapped: false }
        } else if p.m <= 1 && p.rhs_cs == 1 && p.dst_cs == 1 {
            Route::Gemm
        } else if p.m <= 1 && depth_contiguous {
            Route::GemvRowMajor { swapped: true }
        } else {
            Route::Gemm
        }
    }

    /// The product, written to `dst` or (`accumulate`) added to it.
    ///
    /// # Safety
    /// The pointers and strides must describe valid matrices of the product's shape, `dst` not
    /// aliasing the operands.
    unsafe fn run(&self, accumulate: bool, threads: usize) {
        let dot = match self.route() {
            Route::Gemm => {
                let parallelism = if threads > 1 { Parallelism::Rayon(threads) } else { Parallelism::None };
                let alpha = if accumulate { 1.0 } else { 0.0 };
                let (lhs_cs, lhs_rs, rhs_cs, rhs_rs) = (self.lhs_cs, self.lhs_rs, self.rhs_cs, self.rhs_rs);
                gemm(
                    self.m,
                    self.n,
                    self.k,
                    self.dst,
                    self.dst_cs,
                    self.dst_rs,
                    accumulate,
                    self.lhs,
                    lhs_cs,
                    lhs_rs,
                    self.rhs,
                    rhs_cs,
                    rhs_rs,
                    alpha,
                    1.0,
                    false,
                    false,
                    false,
                    parallelism,
                );
                return;
            }
            Route::Horizontal => fixed_order::horizontal_dot,
            Route::GemvRowMajor { .. } => fixed_order::gemv_rowmajor_dot,
        };
        // Each output (i, j) is the dot product of lhs row i and rhs column j, both contiguous
        // along the depth on these routes (operands in gemm's orientation; the swapped gemv's
        // roles only exchange the factors of each product, which commute).
        let p = self.as_gemm_sees_it();
        for j in 0..p.n {
            for i in 0..p.m {
                let a = std::slice::from_raw_parts(p.lhs.offset(i as isize * p.lhs_rs), p.k);
                let b = std::slice::from_raw_parts(p.rhs.offset(j as isize * p.rhs_cs), p.k);
                let out = p.dst.offset(i as isize * p.dst_rs + j as isize * p.dst_cs);
                let sum = dot(a, b);
                // gemm's write-back on both routes: the sum alone, or one rounded addition.
                *out = if accumulate { sum + *out } else { sum };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reward_models_last_layer_takes_both_width_dependent_routes() {
        // hidden → 1 over `rows` rows: [rows, 200] · [200, 1].
        let layer = |rows: usize| Product {
            m: rows,
            n: 1,
            k: 200,
            dst: std::ptr::null_mut(),
            dst_cs: 1,
            dst_rs: 1,
            lhs: std::ptr::null(),
            lhs_cs: 1,
            lhs_rs: 200,
            rhs: std::ptr::null(),
            rhs_cs: 1,
            rhs_rs: 1,
        };
        assert_eq!(layer(1).route(), Route::Horizontal, "a tree node");
        assert_eq!(layer(256).route(), Route::Horizontal);
        assert_eq!(layer(257).route(), Route::GemvRowMajor { swapped: false }, "a CEM population");
        // A hidden layer [rows, 200] · [200, 200] is the microkernel's at any row count.
        let hidden = |rows: usize| Product { n: 200, dst_rs: 200, rhs_rs: 200, ..layer(rows) };
        assert_eq!(hidden(1).route(), Route::Gemm);
        assert_eq!(hidden(1500).route(), Route::Gemm);
    }

    /// A deterministic, sign-mixed test matrix.
    fn filled(len: usize, salt: u32) -> Vec<f32> {
        (0..len as u32).map(|i| ((i.wrapping_mul(2_654_435_761) ^ salt) % 2001) as f32 / 1000.0 - 1.0).collect()
    }

    #[test]
    fn a_deep_product_is_the_in_order_sum_of_its_512_deep_chunks() {
        // The reward model's first-layer weight gradient at Sparse Mountain Car's size: inputᵀ
        // [3, E·B = 1250] · grad [1250, 200], lhs given transposed as backprop gives it.
        let (m, n, k) = (3, 200, 1250);
        let (input, grad) = (filled(k * m, 1), filled(k * n, 2));
        let mut got = vec![0.0; m * n];
        matmul(&mut got, m, n, k, Operand::transposed(&input), Operand::plain(&grad), false, 1);
        // The chunks 0..512, 512..1024, 1024..1250 as separate contiguous products, added in order.
        let mut want = vec![0.0; m * n];
        for (i, start) in [0, 512, 1024].into_iter().enumerate() {
            let depth = (k - start).min(DEPTH_CHUNK);
            let chunk_input = input[start * m..(start + depth) * m].to_vec();
            let chunk_grad = grad[start * n..(start + depth) * n].to_vec();
            matmul(&mut want, m, n, depth, Operand::transposed(&chunk_input), Operand::plain(&chunk_grad), i > 0, 1);
        }
        assert_eq!(got, want);
        // Two threads: the same bits; accumulating adds the whole product once more.
        let mut two = vec![0.0; m * n];
        matmul(&mut two, m, n, k, Operand::transposed(&input), Operand::plain(&grad), false, 2);
        assert_eq!(two, got);
        let mut again = got.clone();
        matmul(&mut again, m, n, k, Operand::transposed(&input), Operand::plain(&grad), true, 1);
        let close = again.iter().zip(&got).all(|(a, g)| (a - 2.0 * g).abs() <= 1e-4 * g.abs().max(1.0));
        assert!(close, "accumulate adds the product to dst");
        // A product no deeper than a chunk is one gemm call, as before.
        let mut shallow = vec![0.0; m * n];
        matmul(&mut shallow, m, n, 512, Operand::transposed(&input[..512 * m]), Operand::plain(&grad[..512 * n]), false, 1);
        assert_eq!(shallow, want_first_chunk(&input, &grad, m, n));
    }

    /// The first 512-deep chunk computed by gemm directly (no chunking).
    fn want_first_chunk(input: &[f32], grad: &[f32], m: usize, n: usize) -> Vec<f32> {
        let mut dst = vec![0.0f32; m * n];
        // SAFETY: dst is [m, n]; input is stored [512, m] (read transposed), grad [512, n].
        unsafe {
            gemm(
                m,
                n,
                512,
                dst.as_mut_ptr(),
                1,
                n as isize,
                false,
                input.as_ptr(),
                m as isize,
                1,
                grad.as_ptr(),
                1,
                n as isize,
                0.0,
                1.0,
                false,
                false,
                false,
                Parallelism::None,
            );
        }
        dst
    }
}
