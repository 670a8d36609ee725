//! Checkpoints: a small self-describing binary format of named f32 arrays,
//! used for network parameters and Adam state.
//!
//! Layout (little endian): magic `b"HIRLNN1\0"`, `u64` array count, then per
//! array `u32` name length, UTF-8 name, `u32` rank, `u64` dims, f32 data.

use super::{Adam, AdamState, HasParams, NnError, Result};
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"HIRLNN1\0";
const MAX_RANK: u32 = 8;

/// One named array of a checkpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedArray {
    /// Name, e.g. `"param.3"`.
    pub name: String,
    /// Dimensions.
    pub dims: Vec<usize>,
    /// Row-major values, `dims.product()` of them.
    pub data: Vec<f32>,
}

/// Writes arrays in the checkpoint format.
pub fn write_arrays<W: Write>(w: &mut W, arrays: &[NamedArray]) -> Result<()> {
    w.write_all(MAGIC)?;
    w.write_all(&(arrays.len() as u64).to_le_bytes())?;
    for a in arrays {
        let n: usize = a.dims.iter().product();
        if n != a.data.len() {
            return Err(NnError::shape("array data length", n, a.data.len()));
        }
        w.write_all(&(a.name.len() as u32).to_le_bytes())?;
        w.write_all(a.name.as_bytes())?;
        w.write_all(&(a.dims.len() as u32).to_le_bytes())?;
        for &d in &a.dims {
            w.write_all(&(d as u64).to_le_bytes())?;
        }
        let mut bytes = Vec::with_capacity(4 * n);
        for &x in &a.data {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
        w.write_all(&bytes)?;
    }
    Ok(())
}

fn read_u32<R: Read>(r: &mut R) -> Result<u32> {
    let mut b = [0u8; 4];
    r.read_exact(&mut b)?;
    Ok(u32::from_le_bytes(b))
}

fn read_u64<R: Read>(r: &mut R) -> Result<u64> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b)?;
    Ok(u64::from_le_bytes(b))
}

/// Reads arrays written by [`write_arrays`].
pub fn read_arrays<R: Read>(r: &mut R) -> Result<Vec<NamedArray>> {
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic)?;
    if &magic != MAGIC {
        return Err(NnError::Format(
            "bad magic (not a hirl nn checkpoint)".into(),
        ));
    }
    let count = read_u64(r)?;
    let mut out = Vec::new();
    for _ in 0..count {
        let len = read_u32(r)? as usize;
        if len > 4096 {
            return Err(NnError::Format(format!("array name length {len} > 4096")));
        }
        let mut name = vec![0u8; len];
        r.read_exact(&mut name)?;
        let name = String::from_utf8(name)
            .map_err(|_| NnError::Format("array name is not UTF-8".into()))?;
        let rank = read_u32(r)?;
        if rank > MAX_RANK {
            return Err(NnError::Format(format!("rank {rank} > {MAX_RANK}")));
        }
        let mut dims = Vec::with_capacity(rank as usize);
        for _ in 0..rank {
            dims.push(read_u64(r)? as usize);
        }
        let n = dims
            .iter()
            .try_fold(1usize, |acc, &d| acc.checked_mul(d))
            .ok_or_else(|| NnError::Format("array size overflows".into()))?;
        let mut bytes = vec![
            0u8;
            n.checked_mul(4)
                .ok_or_else(|| NnError::Format("array too large".into()))?
        ];
        r.read_exact(&mut bytes)?;
        let data = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        out.push(NamedArray { name, dims, data });
    }
    Ok(out)
}

fn param_arrays<N: HasParams + ?Sized>(net: &N) -> Vec<NamedArray> {
    net.params()
        .iter()
        .enumerate()
        .map(|(i, p)| NamedArray {
            name: format!("param.{i}"),
            dims: p.dims(),
            data: p.to_vec(),
        })
        .collect()
}

/// Writes `net`'s parameters.
pub fn write_params<N: HasParams + ?Sized, W: Write>(net: &N, w: &mut W) -> Result<()> {
    write_arrays(w, &param_arrays(net))
}

/// Reads parameters into `net`; names, count and shapes must match.
pub fn read_params<N: HasParams + ?Sized, R: Read>(net: &mut N, r: &mut R) -> Result<()> {
    let arrays = read_arrays(r)?;
    let mut params = net.params_mut();
    if arrays.len() != params.len() {
        return Err(NnError::Layout(format!(
            "checkpoint has {} tensors, network {}",
            arrays.len(),
            params.len()
        )));
    }
    for (i, (a, p)) in arrays.iter().zip(params.iter()).enumerate() {
        if a.name != format!("param.{i}") || a.dims != p.as_ref().dims() {
            return Err(NnError::Layout(format!(
                "tensor {i}: checkpoint `{}` {:?}, network {:?}",
                a.name,
                a.dims,
                p.as_ref().dims()
            )));
        }
    }
    for (a, p) in arrays.iter().zip(params.iter_mut()) {
        p.copy_from(&a.data);
    }
    Ok(())
}

/// Saves `net`'s parameters to `path` (written to a temporary file, then
/// renamed, so an interrupted save never leaves a truncated checkpoint).
pub fn save_params<N: HasParams + ?Sized>(net: &N, path: &Path) -> Result<()> {
    let mut buf = Vec::new();
    write_params(net, &mut buf)?;
    atomic_write(path, &buf)
}

/// Loads parameters saved by [`save_params`].
pub fn load_params<N: HasParams + ?Sized>(net: &mut N, path: &Path) -> Result<()> {
    let mut f = std::io::BufReader::new(std::fs::File::open(path)?);
    read_params(net, &mut f)
}

pub(super) fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(crate::checkpoint::write_atomic(path, bytes)?)
}

impl Adam {
    /// Writes the optimiser state (step count stored exactly as two u32
    /// halves reinterpreted as f32 bits, then `m.i` and `v.i` arrays).
    pub fn write_state<W: Write>(&self, w: &mut W) -> Result<()> {
        let s = self.state();
        let step = s.step;
        let mut arrays = vec![NamedArray {
            name: "step".into(),
            dims: vec![2],
            data: vec![
                f32::from_bits(step as u32),
                f32::from_bits((step >> 32) as u32),
            ],
        }];
        for (i, m) in s.m.iter().enumerate() {
            arrays.push(NamedArray {
                name: format!("m.{i}"),
                dims: vec![m.len()],
                data: m.clone(),
            });
        }
        for (i, v) in s.v.iter().enumerate() {
            arrays.push(NamedArray {
                name: format!("v.{i}"),
                dims: vec![v.len()],
                data: v.clone(),
            });
        }
        write_arrays(w, &arrays)
    }

    /// Reads state written by [`Adam::write_state`]; the layout must match.
    pub fn read_state<R: Read>(&mut self, r: &mut R) -> Result<()> {
        let arrays = read_arrays(r)?;
        let first = arrays
            .first()
            .filter(|a| a.name == "step" && a.data.len() == 2)
            .ok_or_else(|| NnError::Format("Adam state must start with `step`".into()))?;
        let step = u64::from(first.data[0].to_bits()) | (u64::from(first.data[1].to_bits()) << 32);
        let rest = &arrays[1..];
        if rest.len() % 2 != 0 {
            return Err(NnError::Format("Adam state has unpaired moments".into()));
        }
        let k = rest.len() / 2;
        let state = AdamState {
            step,
            m: rest[..k].iter().map(|a| a.data.clone()).collect(),
            v: rest[k..].iter().map(|a| a.data.clone()).collect(),
        };
        self.set_state(state)
    }
}

/// A network's parameters as one named record of a checkpoint archive
/// (this module's array format inside).
pub fn persist_params<N: HasParams + ?Sized>(
    ar: &mut crate::checkpoint::Archive,
    name: &str,
    net: &mut N,
) -> crate::checkpoint::Result<()> {
    use crate::checkpoint::CheckpointError;
    let mut b = Vec::new();
    if !ar.is_loading() {
        write_params(net, &mut b).map_err(|e| CheckpointError::invalid(name, e))?;
    }
    ar.bytes(name, &mut b)?;
    if ar.is_loading() {
        read_params(net, &mut b.as_slice()).map_err(|e| CheckpointError::invalid(name, e))?;
    }
    Ok(())
}
