//! Networks as `.safetensors` files that PyTorch (or NumPy) can load:
//! tensors named `<network>.<parameter>` (`q.0.weight`, `actor.trunk.2.bias`,
//! names from [`Exportable::param_names`]), float32, weights `[out, in]` and
//! biases `[out]` as `nn.Linear` stores them, conv weights `[out, in, k, k]`
//! as `nn.Conv2d` does, and a `__metadata__` string
//! map holding `format` ([`FORMAT`]), `networks` (a JSON object of each
//! network's [`Exportable::architecture`]) and whatever the caller adds
//! (the run's algorithm, environment and observation normalisation).
//!
//! [`decode_into`] reads such a file back into networks of the same
//! layout; a missing, extra or differently shaped tensor is an error naming
//! it.

use super::conv::{conv_weight_from_torch, conv_weight_to_torch};
use super::export::{Exportable, TensorLayout};
use super::{NnError, Result};
use ::safetensors::tensor::{Dtype, SafeTensors, TensorView};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The `format` metadata entry of files hirl writes.
pub const FORMAT: &str = "hirl-networks/1";

fn st_err(e: ::safetensors::SafeTensorError) -> NnError {
    NnError::Format(format!("safetensors: {e:?}"))
}

/// `(name, shape, row-major f32 values)` of every parameter of `net`, as
/// exported (see [`TensorLayout`]: linear weights `[out, in]`, conv
/// weights `[out, in, k, k]`).
pub fn export_tensors(prefix: &str, net: &dyn Exportable) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let names = net.param_names();
    net.params()
        .iter()
        .zip(names)
        .zip(net.layouts())
        .map(|((p, name), layout)| {
            let data = p.to_vec();
            let full = format!("{prefix}.{name}");
            let dims = p.dims();
            match layout {
                TensorLayout::Linear => {
                    let (rows, cols) = (dims[0], dims[1]);
                    (full, vec![cols, rows], transpose(&data, rows, cols))
                }
                TensorLayout::Conv {
                    kernel,
                    in_channels,
                    out_channels,
                } => (
                    full,
                    vec![out_channels, in_channels, kernel, kernel],
                    conv_weight_to_torch(&data, kernel, in_channels, out_channels),
                ),
                TensorLayout::Plain => (full, dims, data),
            }
        })
        .collect()
}

/// Row-major `rows x cols` to row-major `cols x rows`.
fn transpose(data: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut out = vec![0.0; data.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = data[r * cols + c];
        }
    }
    out
}

/// The file bytes of `nets` (`(name, network)`), with `metadata` added to
/// the header's `format` and `networks` entries.
pub fn encode(
    nets: &[(&str, &dyn Exportable)],
    metadata: &BTreeMap<String, String>,
) -> Result<Vec<u8>> {
    let mut tensors: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    let mut archs = serde_json::Map::new();
    for (name, net) in nets {
        archs.insert(name.to_string(), net.architecture());
        for (n, dims, data) in export_tensors(name, *net) {
            tensors.push((n, dims, data.iter().flat_map(|x| x.to_le_bytes()).collect()));
        }
    }
    let mut info: HashMap<String, String> = metadata
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    info.insert("format".into(), FORMAT.into());
    info.insert(
        "networks".into(),
        serde_json::Value::Object(archs).to_string(),
    );
    let views = tensors
        .iter()
        .map(|(n, dims, bytes)| {
            TensorView::new(Dtype::F32, dims.clone(), bytes).map(|v| (n.clone(), v))
        })
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(st_err)?;
    ::safetensors::serialize(views, &Some(info)).map_err(st_err)
}

/// The `__metadata__` map of a safetensors file's bytes.
pub fn metadata(bytes: &[u8]) -> Result<BTreeMap<String, String>> {
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(st_err)?;
    Ok(meta
        .metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .collect())
}

/// Loads the tensors of `bytes` into `nets` (the layout [`encode`] writes):
/// every parameter must be present with its exported shape and dtype F32,
/// and the file may hold no other tensor. Nothing is changed on error.
pub fn decode_into(nets: &mut [(&str, &mut dyn Exportable)], bytes: &[u8]) -> Result<()> {
    let file = SafeTensors::deserialize(bytes).map_err(st_err)?;
    let mut values: Vec<Vec<Vec<f32>>> = Vec::with_capacity(nets.len());
    let mut expected = 0;
    for (name, net) in nets.iter() {
        let mut per_net = Vec::new();
        for ((full, dims, _), layout) in export_tensors(name, &**net).into_iter().zip(net.layouts())
        {
            expected += 1;
            let t = file
                .tensor(&full)
                .map_err(|_| NnError::Layout(format!("tensor `{full}` missing from the file")))?;
            if t.dtype() != Dtype::F32 || t.shape() != dims.as_slice() {
                return Err(NnError::Layout(format!(
                    "tensor `{full}`: file has {:?} {:?}, network expects F32 {dims:?}",
                    t.dtype(),
                    t.shape()
                )));
            }
            let data: Vec<f32> = t
                .data()
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            per_net.push(match layout {
                // Back from `[out, in]` to hirl's `[in, out]`.
                TensorLayout::Linear => transpose(&data, dims[0], dims[1]),
                TensorLayout::Conv {
                    kernel,
                    in_channels,
                    out_channels,
                } => conv_weight_from_torch(&data, kernel, in_channels, out_channels),
                TensorLayout::Plain => data,
            });
        }
        values.push(per_net);
    }
    if file.len() != expected {
        let known: Vec<String> = nets
            .iter()
            .flat_map(|(n, net)| export_tensors(n, &**net).into_iter().map(|t| t.0))
            .collect();
        let extra: Vec<&String> = file
            .names()
            .into_iter()
            .filter(|n| !known.contains(n))
            .collect();
        return Err(NnError::Layout(format!(
            "the file has tensors this agent does not: {extra:?}"
        )));
    }
    for ((_, net), per_net) in nets.iter_mut().zip(values) {
        for (mut p, v) in net.params_mut().into_iter().zip(per_net) {
            p.copy_from(&v);
        }
    }
    Ok(())
}

/// Writes [`encode`]'s bytes to `path` (temporary file, then rename).
pub fn save(
    path: &Path,
    nets: &[(&str, &dyn Exportable)],
    metadata: &BTreeMap<String, String>,
) -> Result<()> {
    super::io::atomic_write(path, &encode(nets, metadata)?)
}

/// Reads `path` into `nets` ([`decode_into`]); returns its metadata.
pub fn load(
    path: &Path,
    nets: &mut [(&str, &mut dyn Exportable)],
) -> Result<BTreeMap<String, String>> {
    let bytes = std::fs::read(path)?;
    decode_into(nets, &bytes)?;
    metadata(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{seeded_rng, NetSpec, QNetwork};
    use dfdx::prelude::Cpu;

    #[test]
    fn round_trips_and_transposes() {
        let dev = Cpu::default();
        let spec = NetSpec::new(vec![3]);
        let q = QNetwork::new(&dev, 2, 4, &spec, &mut seeded_rng(1)).unwrap();
        let meta = BTreeMap::from([("algo".to_string(), "dqn".to_string())]);
        let bytes = encode(&[("q", &q)], &meta).unwrap();
        let file = SafeTensors::deserialize(&bytes).unwrap();
        let w = file.tensor("q.0.weight").unwrap();
        assert_eq!(w.shape(), &[3, 2]);
        assert_eq!(file.tensor("q.2.bias").unwrap().shape(), &[4]);
        // Element [o, i] of the file is element [i, o] of hirl's weight.
        let hirl = q.mlp.layers[0].weight().as_vec();
        let first_row_second_col = f32::from_le_bytes(w.data()[4..8].try_into().unwrap());
        assert_eq!(first_row_second_col, hirl[3]);
        let m = metadata(&bytes).unwrap();
        assert_eq!(m["format"], FORMAT);
        assert_eq!(m["algo"], "dqn");
        let mut other = QNetwork::new(&dev, 2, 4, &spec, &mut seeded_rng(2)).unwrap();
        decode_into(&mut [("q", &mut other)], &bytes).unwrap();
        assert_eq!(
            other.infer(&[0.3, -1.0], 1).unwrap(),
            q.infer(&[0.3, -1.0], 1).unwrap()
        );
        let mut wrong = QNetwork::new(&dev, 2, 5, &spec, &mut seeded_rng(2)).unwrap();
        let err = decode_into(&mut [("q", &mut wrong)], &bytes).unwrap_err();
        assert!(err.to_string().contains("q.2.weight"), "{err}");
    }
}
