//! Storage of observation rows in a buffer: as `f32`, or as one byte per
//! value for pixel observations (a CarRacing replay buffer of XuanCe's
//! 20,000 frames of 96x96x3 is 553 MB per observation array as bytes,
//! 2.2 GB as f32), converted back to the same `f32` values per batch.

use super::{BufferError, Result};
use crate::checkpoint::{Archive, CheckpointError};

/// How a buffer stores observation values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObsEncoding {
    /// Four bytes per value, any `f32`.
    #[default]
    F32,
    /// One byte per value: every value must be an integer in `0..=255`
    /// (raw pixels, not yet divided by 255), checked on push; reads give
    /// back exactly the values pushed.
    Bytes,
}

/// `rows x dim` observation values in one encoding.
#[derive(Debug, Clone)]
pub(crate) enum ObsStore {
    F32(Vec<f32>),
    Bytes(Vec<u8>),
}

impl ObsStore {
    /// Zeroed storage for `rows` rows of `dim` values.
    pub(crate) fn new(encoding: ObsEncoding, rows: usize, dim: usize) -> Self {
        match encoding {
            ObsEncoding::F32 => Self::F32(vec![0.0; rows * dim]),
            ObsEncoding::Bytes => Self::Bytes(vec![0; rows * dim]),
        }
    }

    /// The encoding.
    pub(crate) fn encoding(&self) -> ObsEncoding {
        match self {
            Self::F32(_) => ObsEncoding::F32,
            Self::Bytes(_) => ObsEncoding::Bytes,
        }
    }

    /// Checks that `values` can be stored (any `f32`; for bytes, integers
    /// in `0..=255`).
    pub(crate) fn check(&self, values: &[f32]) -> Result<()> {
        if let Self::Bytes(_) = self {
            if let Some(&bad) = values
                .iter()
                .find(|&&x| !(0.0..=255.0).contains(&x) || x.fract() != 0.0)
            {
                return Err(BufferError::param(
                    "pixel observation value",
                    bad,
                    "an integer in 0..=255 (ObsEncoding::Bytes)",
                ));
            }
        }
        Ok(())
    }

    /// Writes `values` (passed by [`ObsStore::check`]) as row `row`; the row
    /// length is `values.len()`.
    pub(crate) fn write(&mut self, row: usize, values: &[f32]) {
        let d = values.len();
        match self {
            Self::F32(v) => v[row * d..(row + 1) * d].copy_from_slice(values),
            Self::Bytes(v) => v[row * d..(row + 1) * d]
                .iter_mut()
                .zip(values)
                .for_each(|(b, &x)| *b = x as u8),
        }
    }

    /// Appends row `row` of length `d` to `out` as `f32`.
    pub(crate) fn extend_row(&self, row: usize, d: usize, out: &mut Vec<f32>) {
        match self {
            Self::F32(v) => out.extend_from_slice(&v[row * d..(row + 1) * d]),
            Self::Bytes(v) => out.extend(v[row * d..(row + 1) * d].iter().map(|&b| f32::from(b))),
        }
    }

    /// Saves or loads the first `n` values under `name`.
    pub(crate) fn persist(
        &mut self,
        ar: &mut Archive,
        name: &str,
        n: usize,
    ) -> std::result::Result<(), CheckpointError> {
        match self {
            Self::F32(v) => ar.prefix(name, v, n),
            Self::Bytes(v) => ar.prefix(name, v, n),
        }
    }
}
