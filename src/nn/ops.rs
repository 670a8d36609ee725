//! Small helpers agents need: slice <-> tensor conversion, (log-)softmax,
//! gather by action index, categorical entropy, row argmax, MSE to a target.

use super::{NnError, Result, Tp, T1, T2};
use dfdx::prelude::*;

/// Builds a `(rows, cols)` tensor from a row-major slice (one copy).
pub fn tensor2(dev: &Cpu, data: &[f32], rows: usize, cols: usize) -> Result<T2> {
    if data.len() != rows * cols {
        return Err(NnError::shape(
            "tensor2 data length",
            format!("{rows} * {cols} = {}", rows * cols),
            data.len(),
        ));
    }
    Ok(dev.tensor_from_vec(data.to_vec(), (rows, cols)))
}

/// Builds a `(len,)` tensor from a slice (one copy).
pub fn tensor1(dev: &Cpu, data: &[f32]) -> T1 {
    dev.tensor_from_vec(data.to_vec(), (data.len(),))
}

/// Copies any tensor's values out, row-major.
pub fn to_vec<S: Shape, T>(t: &Tensor<S, f32, Cpu, T>) -> Vec<f32> {
    t.as_vec()
}

/// Row-wise log-softmax of `(batch, n)` logits.
pub fn log_softmax<T: Tp>(logits: T2<T>) -> T2<T> {
    logits.log_softmax::<Axis<1>>()
}

/// Row-wise softmax of `(batch, n)` logits.
pub fn softmax<T: Tp>(logits: T2<T>) -> T2<T> {
    logits.softmax::<Axis<1>>()
}

/// `out[i] = x[i, idx[i]]` (for example Q(s, a) or log pi(a|s)).
pub fn gather<T: Tp>(x: T2<T>, idx: &[usize]) -> Result<T1<T>> {
    let (rows, cols) = *x.shape();
    if idx.len() != rows {
        return Err(NnError::shape("gather indices", rows, idx.len()));
    }
    if let Some(&bad) = idx.iter().find(|&&a| a >= cols) {
        return Err(NnError::param("gather index", bad, "< number of columns"));
    }
    let it = x.device().tensor_from_vec(idx.to_vec(), (rows,));
    Ok(x.select(it))
}

/// Entropy `-sum_a p log p` of the categorical given by each row of logits.
pub fn entropy<T: Tp>(logits: T2<T>) -> T1<T> {
    let lp = log_softmax(logits);
    let p = lp.with_empty_tape().exp();
    (p * lp).sum::<(usize,), Axis<1>>().negate()
}

/// Index of the largest value in each row of a row-major `(rows, cols)`
/// slice (first index on ties; NaN entries are never chosen over numbers).
pub fn argmax_rows(data: &[f32], cols: usize) -> Result<Vec<usize>> {
    if cols == 0 || !data.len().is_multiple_of(cols) {
        return Err(NnError::shape(
            "argmax_rows data length",
            format!("a multiple of cols = {cols} (cols >= 1)"),
            data.len(),
        ));
    }
    Ok(data
        .chunks_exact(cols)
        .map(|row| {
            let mut best = 0;
            for (j, &v) in row.iter().enumerate() {
                if v > row[best] || row[best].is_nan() && !v.is_nan() {
                    best = j;
                }
            }
            best
        })
        .collect())
}

/// Mean squared error between `pred` and a constant `target`.
pub fn mse_to_target<T: Tp>(pred: T1<T>, target: &[f32]) -> Result<Tensor<(), f32, Cpu, T>> {
    let n = pred.shape().0;
    if target.len() != n {
        return Err(NnError::shape("mse target length", n, target.len()));
    }
    let t = pred.device().tensor_from_vec(target.to_vec(), (n,));
    Ok((pred - t).square().mean())
}
