//! The fused executor's matmul sums in one order on every CPU: gemm 0.19.0's x86-v3 order. The
//! reference below models that order in scalar code, path by path, from gemm's source
//! (`gemm_common::gemm::gemm_basic_generic`, `gevv`, `gemv`, `horizontal_kernel!` and the f32
//! x86-v3 `reduce_sum`); `f32::mul_add` is a correctly rounded FMA, as the hardware's is. On an
//! AVX2 machine this checks that the model is gemm's order; on an AVX-512 machine, where gemm runs
//! its 16-lane kernels, that `model::matmul` still sums in it — the two passing means the two
//! CPUs agree bit for bit.

use mcts_cem::model::{matmul, Operand, DEPTH_CHUNK};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One product: dst [m, n] (=|+=) lhs [m, k] · rhs [k, n], each operand stored as given or
/// transposed.
#[derive(Debug, Clone, Copy)]
struct Case {
    m: usize,
    n: usize,
    k: usize,
    lhs_transposed: bool,
    rhs_transposed: bool,
    accumulate: bool,
    threads: usize,
}

/// A stored matrix read as the logical `[rows, cols]` one: (address of (r, c)).
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rs: usize,
    cs: usize,
}

impl View<'_> {
    fn at(&self, r: usize, c: usize) -> f32 {
        self.data[r * self.rs + c * self.cs]
    }
}

fn view(data: &[f32], rows: usize, cols: usize, transposed: bool) -> View<'_> {
    if transposed {
        View { data, rs: 1, cs: rows }
    } else {
        View { data, rs: cols, cs: 1 }
    }
}

/// gemm's paths for an f32 product, as `gemm_basic_generic` tests for them.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Path {
    Horizontal,
    Gevv,
    GemvColMajor,
    GemvRowMajor,
    Microkernel,
}

/// The x86-v3 order of one depth chunk of `case`, into `dst` (row-major [m, n]).
fn reference_chunk(dst: &mut [f32], case: Case, lhs: View, rhs: View, start: usize, depth: usize, accumulate: bool) {
    let (m, n) = (case.m, case.n);
    // gemm computes a row-major destination as its transpose: dstᵀ [n, m] = rhsᵀ · lhsᵀ. In that
    // orientation `a(i, d)` is the left operand and `b(d, j)` the right one, with the depth
    // strides of each and the destination's strides in its own rows and columns.
    let transposed = n > 1;
    let (rows, cols) = if transposed { (n, m) } else { (m, n) };
    let a = |i: usize, d: usize| if transposed { rhs.at(start + d, i) } else { lhs.at(i, start + d) };
    let b = |d: usize, j: usize| if transposed { lhs.at(j, start + d) } else { rhs.at(start + d, j) };
    let (a_depth_stride, a_row_stride) = if transposed { (rhs.rs, rhs.cs) } else { (lhs.cs, lhs.rs) };
    let (b_depth_stride, b_col_stride) = if transposed { (lhs.cs, lhs.rs) } else { (rhs.rs, rhs.cs) };
    let (dst_row_stride, dst_col_stride) = if transposed { (1, n) } else { (n, 1) };
    let along_depth = a_depth_stride == 1 && b_depth_stride == 1;
    let path = match () {
        _ if along_depth && rows * cols <= 256 => Path::Horizontal,
        _ if depth <= 2 => Path::Gevv,
        _ if cols <= 1 && a_row_stride == 1 && dst_row_stride == 1 => Path::GemvColMajor,
        _ if cols <= 1 && along_depth => Path::GemvRowMajor,
        _ if rows <= 1 && b_col_stride == 1 && dst_col_stride == 1 => Path::GemvColMajor,
        _ if rows <= 1 && along_depth => Path::GemvRowMajor,
        _ => Path::Microkernel,
    };
    for i in 0..rows {
        for j in 0..cols {
            let out = &mut dst[if transposed { j * n + i } else { i * n + j }];
            let products = || (0..depth).map(|d| (a(i, d), b(d, j)));
            // The sum alone, or one rounded addition to what `dst` holds.
            let write_back = |sum: f32, held: f32| if accumulate { sum + held } else { sum };
            *out = match path {
                Path::Microkernel => write_back(products().fold(0.0f32, |acc, (x, y)| x.mul_add(y, acc)), *out),
                Path::Horizontal => write_back(lanes_then_reduce(&products().collect::<Vec<_>>()), *out),
                Path::GemvRowMajor => write_back(eight_accumulators(&products().collect::<Vec<_>>()), *out),
                // Into the destination itself, one depth after the other; the first product a
                // plain multiplication when there is nothing to add to.
                Path::GemvColMajor => products().enumerate().fold(*out, |acc, (d, (x, y))| if d == 0 && !accumulate { x * y } else { x.mul_add(y, acc) }),
                // Unfused: `|a, b, c| a * b + c`.
                Path::Gevv => {
                    products().fold(if accumulate { Some(*out) } else { None }, |acc, (x, y)| Some(acc.map_or(x * y, |c| x * y + c))).expect("depth ≥ 1")
                }
            };
        }
    }
}

/// The horizontal kernel's order at 8 lanes: lane l sums the depths ≡ l (mod 8) with FMAs in
/// order, a masked last vector adding 0·0 to the lanes it does not reach, then
/// ((l0+l4)+(l2+l6)) + ((l1+l5)+(l3+l7)).
fn lanes_then_reduce(products: &[(f32, f32)]) -> f32 {
    let mut lane = [0.0f32; 8];
    for vector in products.chunks(8) {
        for (l, acc) in lane.iter_mut().enumerate() {
            let (x, y) = vector.get(l).copied().unwrap_or((0.0, 0.0));
            *acc = x.mul_add(y, *acc);
        }
    }
    ((lane[0] + lane[4]) + (lane[2] + lane[6])) + ((lane[1] + lane[5]) + (lane[3] + lane[7]))
}

/// The row-major gemv's order at 8 lanes: accumulator v (0..8), lane l takes depth 64·t + 8v + l
/// of every whole 64-deep block; the eight added ((0+1)+(2+3)) + ((4+5)+(6+7)) lane by lane; then
/// the remaining whole vectors into that sum; its lanes left to right; the rest scalar FMAs.
fn eight_accumulators(products: &[(f32, f32)]) -> f32 {
    let k = products.len();
    let (blocks, vectors) = (k / 64 * 64, k / 8 * 8);
    let mut acc = [[0.0f32; 8]; 8];
    for (d, &(x, y)) in products[..blocks].iter().enumerate() {
        let (v, l) = ((d % 64) / 8, d % 8);
        acc[v][l] = x.mul_add(y, acc[v][l]);
    }
    let mut lane: [f32; 8] = std::array::from_fn(|l| ((acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l])) + ((acc[4][l] + acc[5][l]) + (acc[6][l] + acc[7][l])));
    for (d, &(x, y)) in products[blocks..vectors].iter().enumerate() {
        lane[d % 8] = x.mul_add(y, lane[d % 8]);
    }
    let sum = lane[1..].iter().fold(lane[0], |s, &v| s + v);
    products[vectors..].iter().fold(sum, |s, &(x, y)| x.mul_add(y, s))
}

/// The whole product in the x86-v3 order: depth chunks of `DEPTH_CHUNK`, in order.
fn reference(case: Case, lhs: &[f32], rhs: &[f32], dst: &[f32]) -> Vec<f32> {
    let (l, r) = (view(lhs, case.m, case.k, case.lhs_transposed), view(rhs, case.k, case.n, case.rhs_transposed));
    let mut out = dst.to_vec();
    let mut start = 0;
    while start < case.k {
        let depth = (case.k - start).min(DEPTH_CHUNK);
        reference_chunk(&mut out, case, l, r, start, depth, case.accumulate || start > 0);
        start += depth;
    }
    out
}

/// Values of mixed sign and magnitude, so that any change of order shows in the last bits.
fn values(len: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
    (0..len).map(|_| rng.random_range(-1.0f32..1.0) * 2f32.powi(rng.random_range(-6..6))).collect()
}

/// `matmul` against the reference, bit for bit; the path's name for the message.
fn check(case: Case, rng: &mut ChaCha8Rng) {
    let (lhs, rhs, start) = (values(case.m * case.k, rng), values(case.k * case.n, rng), values(case.m * case.n, rng));
    let mut got = start.clone();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(case.threads).build().expect("pool");
    pool.install(|| {
        matmul(
            &mut got,
            case.m,
            case.n,
            case.k,
            Operand::stored(&lhs, case.lhs_transposed),
            Operand::stored(&rhs, case.rhs_transposed),
            case.accumulate,
            case.threads,
        )
    });
    let want = reference(case, &lhs, &rhs, &start);
    let differ = got.iter().zip(&want).filter(|(g, w)| g.to_bits() != w.to_bits()).count();
    assert_eq!(
        differ,
        0,
        "{case:?}: {differ} of {} outputs differ from the x86-v3 order (first: {:?})",
        got.len(),
        got.iter().zip(&want).find(|(g, w)| g.to_bits() != w.to_bits())
    );
}

fn plain(m: usize, n: usize, k: usize) -> Case {
    Case { m, n, k, lhs_transposed: false, rhs_transposed: false, accumulate: false, threads: 1 }
}

#[test]
fn the_models_products_sum_in_the_x86_v3_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    // The shapes measured on one Xeon (the last one differed between gemm's x86-v3 and v4).
    for (m, n, k) in [(500, 200, 200), (500, 200, 400), (1, 200, 400), (35, 64, 512), (64, 64, 600), (7, 5, 3), (200, 1, 400)] {
        check(plain(m, n, k), &mut rng);
    }
    // The forward pass at the paper's sizes: Sparse Mountain Car's and HalfCheetah's ensemble
    // member (3 → 200 and 23 → 400 hidden, out 2·S) and reward model (hidden → 1), from one tree
    // node to a CEM population of E·N rows.
    for rows in [1, 2, 31, 256, 257, 1500] {
        for (input, hidden, out) in [(3, 200, 4), (23, 400, 34)] {
            check(plain(rows, hidden, input), &mut rng);
            check(plain(rows, hidden, hidden), &mut rng);
            check(plain(rows, out, hidden), &mut rng);
            check(plain(rows, 1, hidden), &mut rng);
        }
    }
    // The backward pass (`model::backprop`): weight gradients inputᵀ · grad accumulated over
    // E·B rows (deeper than a chunk), and the gradient below, grad · Wᵀ, with two threads too.
    for (fan_in, fan_out, rows) in [(3, 200, 1250), (200, 1, 1250), (200, 200, 50), (23, 400, 1300), (400, 1, 7)] {
        for threads in [1, 2] {
            check(Case { m: fan_in, n: fan_out, k: rows, lhs_transposed: true, accumulate: true, threads, ..plain(0, 0, 0) }, &mut rng);
            check(Case { m: rows, n: fan_in, k: fan_out, rhs_transposed: true, threads, ..plain(0, 0, 0) }, &mut rng);
        }
    }
}

#[test]
fn a_few_hundred_random_products_sum_in_the_x86_v3_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(3232);
    // Log-uniform sizes, so that the small shapes of every width-dependent path come up often.
    let size = |rng: &mut ChaCha8Rng, max: f64| (max.ln() * rng.random::<f64>()).exp() as usize;
    let mut checked = 0;
    while checked < 300 {
        let (m, n, k) = (size(&mut rng, 400.0), size(&mut rng, 400.0), size(&mut rng, 1300.0));
        if m * n * k > 2_000_000 {
            continue;
        }
        let case = Case { m, n, k, lhs_transposed: rng.random(), rhs_transposed: rng.random(), accumulate: rng.random(), threads: rng.random_range(1..=2) };
        check(case, &mut rng);
        checked += 1;
    }
}

#[test]
fn the_candle_executors_products_sum_in_the_same_order() {
    // The candle executor's layers go through the same product (`model::candle_matmul`): its
    // reward model — the last layer hidden → 1 takes the horizontal kernel up to 256 rows and
    // the row-major gemv above — is the fused one bit for bit (bias and relu are exact), and its
    // ensemble, which measures every trial's `model_error`, runs the same products as the
    // fused ensemble.
    use candle_core::{Device, Tensor};
    use mcts_cem::model::{EnsembleShape, Parameters, RewardModel, Workspace};
    let shape = EnsembleShape { members: 5, input: 3, output: 2, hidden: 200, min_logvar: -5.0, max_logvar: -1.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let params = Parameters::init(shape, true, &mut rng);
    let candle = RewardModel::from_parameters(&params, &Device::Cpu).expect("reward model").expect("with a reward model");
    let (arch, values_of) = params.reward_model().expect("with a reward model");
    for rows in [1, 2, 40, 256, 257, 1500] {
        let x = values(rows * 3, &mut rng);
        let got: Vec<f32> = candle
            .forward(&Tensor::from_slice(&x, (rows, 3), &Device::Cpu).expect("x"))
            .and_then(|r| r.flatten_all())
            .and_then(|r| r.to_vec1())
            .expect("candle forward");
        let want = arch.forward(values_of, &x, rows, &mut Workspace::default(), 1, false).to_vec();
        assert!(got.iter().zip(&want).all(|(g, w)| g.to_bits() == w.to_bits()), "{rows} rows: candle's reward model differs from the fused one");
    }
}

#[test]
fn where_gemm_runs_its_x86_v3_kernels_they_are_the_reference_order() {
    // The reference is checked against gemm itself, on the paths `model::fixed_order` takes over
    // (so that the two cannot share a misreading of gemm's source): only where gemm runs its
    // x86-v3 kernels, i.e. on a CPU without AVX-512 (on one with it, gemm's own horizontal and
    // row-major kernels sum in 16 lanes, which is why the routing exists).
    if std::arch::is_x86_feature_detected!("avx512f") {
        return;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0x3e3);
    // (m, n, k, lhs transposed, rhs transposed): the horizontal kernel (m·n ≤ 256, both operands
    // contiguous along the depth) and the row-major gemv (one column, more than 256 rows).
    let mut shapes = vec![
        (200, 1, 400, false, false),
        (1, 1, 200, false, false),
        (256, 1, 200, false, false),
        (257, 1, 200, false, false),
        (1500, 1, 400, false, false),
        (96, 1, 356, false, true),
        (7, 9, 33, false, true),
        (16, 16, 512, false, true),
    ];
    for _ in 0..100 {
        let (m, n) = (rng.random_range(1..=16), rng.random_range(1..=16));
        shapes.push((m, n, rng.random_range(3..=512), false, true));
        shapes.push((rng.random_range(257..=700), 1, rng.random_range(3..=512), false, rng.random()));
    }
    for (m, n, k, lhs_transposed, rhs_transposed) in shapes {
        let case = Case { m, n, k, lhs_transposed, rhs_transposed, accumulate: rng.random(), threads: 1 };
        let (lhs, rhs, start) = (values(m * k, &mut rng), values(k * n, &mut rng), values(m * n, &mut rng));
        let (l, r) = (view(&lhs, m, k, lhs_transposed), view(&rhs, k, n, rhs_transposed));
        let mut got = start.clone();
        // SAFETY: the views' strides address exactly the m·k and k·n values given; dst is [m, n].
        unsafe {
            gemm::gemm(
                m,
                n,
                k,
                got.as_mut_ptr(),
                1,
                n as isize,
                case.accumulate,
                lhs.as_ptr(),
                l.cs as isize,
                l.rs as isize,
                rhs.as_ptr(),
                r.cs as isize,
                r.rs as isize,
                if case.accumulate { 1.0 } else { 0.0 },
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            );
        }
        let want = reference(case, &lhs, &rhs, &start);
        assert!(got.iter().zip(&want).all(|(g, w)| g.to_bits() == w.to_bits()), "{case:?}: gemm's x86-v3 kernels differ from the reference");
    }
}
