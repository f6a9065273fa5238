//! The candle executor's matrix product: on the CPU, `model::matmul` as a candle op with its
//! gradient, so that candle's products sum in the one order of the fused path on every CPU
//! (candle's own `matmul` calls the same gemm, whose horizontal and row-major gemv kernels — the
//! reward model's last layer, hidden → 1 — sum in a width-dependent order where the CPU has
//! AVX-512). On another device, candle's own `matmul`. (Not candle's own CPU `matmul` bit for bit
//! where candle would fold a batch-invariant rhs into one product of b·m rows: this op computes
//! batch by batch. The executor's ensemble has a weight per member, so it never folds.)

use candle_core::{CpuStorage, CustomOp2, Layout, Result, Shape, Tensor};

use super::matmul::{matmul, Operand};

/// `lhs` [.., m, k] · `rhs` [.., k, n] with the same leading (batch) dimensions.
pub fn product(lhs: &Tensor, rhs: &Tensor) -> Result<Tensor> {
    if lhs.device().is_cpu() {
        // Strides the op does not read (a broadcast batch, say) are made contiguous first.
        let laid_out = |t: &Tensor| if placement(t.layout()).is_some() { Ok(t.clone()) } else { t.contiguous() };
        laid_out(lhs)?.apply_op2(&laid_out(rhs)?, FixedOrderMatMul)
    } else {
        lhs.matmul(rhs)
    }
}

struct FixedOrderMatMul;

/// Where one operand's matrices lie in its storage: (offset, batch stride, stored transposed).
/// `None` for strides that are neither a row-major matrix nor a transposed one.
fn placement(layout: &Layout) -> Option<(usize, usize, bool)> {
    let (dims, strides) = (layout.dims(), layout.stride());
    let r = dims.len();
    let (rows, cols) = (dims[r - 2], dims[r - 1]);
    let (rs, cs) = (strides[r - 2], strides[r - 1]);
    let batch_stride = if r == 3 { strides[0] } else { 0 };
    if r > 3 || (r == 3 && dims[0] > 1 && batch_stride < rows * cols) {
        return None;
    }
    let plain = (cols <= 1 || cs == 1) && (rows <= 1 || rs == cols);
    let transposed = (rows <= 1 || rs == 1) && (cols <= 1 || cs == rows);
    (plain || transposed).then_some((layout.start_offset(), batch_stride, !plain))
}

impl CustomOp2 for FixedOrderMatMul {
    fn name(&self) -> &'static str {
        "fixed-order-matmul"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let (d1, d2) = (l1.dims(), l2.dims());
        let r = d1.len();
        if r < 2 || d2.len() != r || d1[..r - 2] != d2[..r - 2] || d1[r - 1] != d2[r - 2] {
            candle_core::bail!("fixed-order matmul: shapes {d1:?} · {d2:?}");
        }
        let (m, k, n) = (d1[r - 2], d1[r - 1], d2[r - 1]);
        let batch: usize = d1[..r - 2].iter().product();
        let (Some((o1, b1, t1)), Some((o2, b2, t2))) = (placement(l1), placement(l2)) else {
            candle_core::bail!("fixed-order matmul: strides {:?} · {:?}", l1.stride(), l2.stride());
        };
        let (lhs, rhs) = (s1.as_slice::<f32>()?, s2.as_slice::<f32>()?);
        let mut out = vec![0.0f32; batch * m * n];
        for (b, dst) in out.chunks_exact_mut(m * n).enumerate() {
            let a = &lhs[o1 + b * b1..o1 + b * b1 + m * k];
            let w = &rhs[o2 + b * b2..o2 + b * b2 + k * n];
            matmul(dst, m, n, k, Operand::stored(a, t1), Operand::stored(w, t2), false, candle_core::utils::get_num_threads());
        }
        let mut dims = d1[..r - 2].to_vec();
        dims.extend([m, n]);
        Ok((CpuStorage::F32(out), Shape::from(dims)))
    }

    /// d(lhs) = grad · rhsᵀ, d(rhs) = lhsᵀ · grad, through the same product.
    fn bwd(&self, lhs: &Tensor, rhs: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<(Option<Tensor>, Option<Tensor>)> {
        Ok((Some(product(grad, &rhs.t()?)?), Some(product(&lhs.t()?, grad)?)))
    }
}
