//! The bridge's binary pipe protocol (the Rust half; the Python half is
//! `worker.py`): a frame is a 5-byte header (u8 op or status, u32
//! little-endian payload length) and the payload. Also the 38-byte RNG
//! record that carries a NumPy `PCG64` state (`bit_generator.state`) across
//! the pipe, converted to and from the crate's [`Pcg64`].

use std::io::{Read, Write};

use crate::env::Pcg64;

/// Request: init (JSON config).
pub(crate) const OP_INIT: u8 = b'I';
/// Request: reset every copy (per copy: u8 has_seed, u64 seed).
pub(crate) const OP_RESET: u8 = b'R';
/// Request: step every copy, no autoreset.
pub(crate) const OP_STEP: u8 = b'S';
/// Request: step every copy with same-step autoreset.
pub(crate) const OP_STEP_AUTORESET: u8 = b'A';
/// Request: the copies' RNG records.
pub(crate) const OP_GET_RNG: u8 = b'G';
/// Request: replace the copies' RNGs.
pub(crate) const OP_SET_RNG: u8 = b'H';
/// Request: per copy, set the RNG, reset and replay actions (checkpoint restore).
pub(crate) const OP_REPLAY: u8 = b'P';
/// Request: every copy's `env.render()` frame (`render_mode="rgb_array"`).
pub(crate) const OP_RENDER: u8 = b'F';
/// Request: close the envs and exit.
pub(crate) const OP_QUIT: u8 = b'Q';
/// Request (tests only): exit at once with status 3, as a crashing simulator would.
pub(crate) const OP_DIE: u8 = b'K';

/// Reply status: the request succeeded.
pub(crate) const STATUS_OK: u8 = 0;

/// Length of one RNG record.
pub(crate) const RNG_LEN: usize = 38;

/// Writes one frame.
pub(crate) fn write_frame(w: &mut impl Write, op: u8, payload: &[u8]) -> std::io::Result<()> {
    let len = u32::try_from(payload.len())
        .map_err(|_| std::io::Error::other("bridge message longer than 4 GiB"))?;
    let mut header = [0u8; 5];
    header[0] = op;
    header[1..].copy_from_slice(&len.to_le_bytes());
    w.write_all(&header)?;
    w.write_all(payload)?;
    w.flush()
}

/// Reads one frame into `buf` (resized to the payload) and returns its status.
pub(crate) fn read_frame(r: &mut impl Read, buf: &mut Vec<u8>) -> std::io::Result<u8> {
    let mut header = [0u8; 5];
    r.read_exact(&mut header)?;
    let len = u32::from_le_bytes([header[1], header[2], header[3], header[4]]) as usize;
    buf.resize(len, 0);
    r.read_exact(buf)?;
    Ok(header[0])
}

/// What a worker reports about one copy's RNG.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum RngRecord {
    /// Never seeded (`env.unwrapped._np_random is None`).
    Unseeded,
    /// A PCG64 generator.
    Pcg(Pcg64),
    /// The env's randomness is not all in one PCG64 (ALE, non-PCG64 generators).
    Unsupported,
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

/// The crate's `Pcg64` holding exactly NumPy's `{state, inc, has_uint32,
/// uinteger}` (`buffered`: `uinteger` when `has_uint32` is set).
pub(crate) fn pcg_from_numpy(
    state: u128,
    inc: u128,
    buffered: Option<u32>,
) -> Result<Pcg64, String> {
    if inc & 1 == 0 {
        return Err(format!("PCG64 increment {inc:#x} is even"));
    }
    Ok(Pcg64::from_parts(state, inc, buffered))
}

/// `(state, inc, buffered u32)` of a `Pcg64`, as NumPy's state dict holds them.
pub(crate) fn pcg_to_numpy(rng: &Pcg64) -> (u128, u128, Option<u32>) {
    (rng.state(), rng.increment(), rng.buffered())
}

/// Decodes one record.
pub(crate) fn decode_rng(b: &[u8]) -> Result<RngRecord, String> {
    if b.len() < RNG_LEN {
        return Err(format!("RNG record of {} bytes", b.len()));
    }
    match b[0] {
        0 => Ok(RngRecord::Unseeded),
        2 => Ok(RngRecord::Unsupported),
        1 => {
            let state = u128::from(u64_at(b, 1)) | (u128::from(u64_at(b, 9)) << 64);
            let inc = u128::from(u64_at(b, 17)) | (u128::from(u64_at(b, 25)) << 64);
            let mut w = [0u8; 4];
            w.copy_from_slice(&b[34..38]);
            let buffered = (b[33] != 0).then_some(u32::from_le_bytes(w));
            pcg_from_numpy(state, inc, buffered).map(RngRecord::Pcg)
        }
        t => Err(format!("RNG record tag {t}")),
    }
}

/// Appends the record of `rng` (`None`: never seeded).
pub(crate) fn encode_rng(rng: Option<&Pcg64>, out: &mut Vec<u8>) {
    let start = out.len();
    out.resize(start + RNG_LEN, 0);
    let b = &mut out[start..];
    if let Some(rng) = rng {
        let (state, inc, buffered) = pcg_to_numpy(rng);
        b[0] = 1;
        b[1..9].copy_from_slice(&(state as u64).to_le_bytes());
        b[9..17].copy_from_slice(&((state >> 64) as u64).to_le_bytes());
        b[17..25].copy_from_slice(&(inc as u64).to_le_bytes());
        b[25..33].copy_from_slice(&((inc >> 64) as u64).to_le_bytes());
        if let Some(u) = buffered {
            b[33] = 1;
            b[34..38].copy_from_slice(&u.to_le_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numpy_state_round_trips_through_pcg64() {
        let mut rng = Pcg64::from_seed(42);
        for _ in 0..3 {
            let (s, i, b) = pcg_to_numpy(&rng);
            let back = pcg_from_numpy(s, i, b).unwrap();
            assert_eq!(back, rng);
            let mut out = Vec::new();
            encode_rng(Some(&rng), &mut out);
            assert_eq!(decode_rng(&out).unwrap(), RngRecord::Pcg(rng.clone()));
            let _ = rand::RngCore::next_u32(&mut rng);
        }
        // NumPy's 64-bit draws keep a buffered half from an earlier 32-bit
        // draw (BipedalWalker-v3's reset mixes both): still the same state.
        while rng.buffered().is_none() {
            let _ = rand::RngCore::next_u32(&mut rng);
        }
        let _ = rng.next_f64();
        let (s, i, b) = pcg_to_numpy(&rng);
        assert!(b.is_some());
        let back = pcg_from_numpy(s, i, b).unwrap();
        assert_eq!(back, rng);
        let mut out = Vec::new();
        encode_rng(Some(&rng), &mut out);
        let RngRecord::Pcg(mut decoded) = decode_rng(&out).unwrap() else {
            panic!("not a PCG64 record");
        };
        assert_eq!(
            rand::RngCore::next_u32(&mut decoded),
            rand::RngCore::next_u32(&mut rng)
        );
        assert_eq!(decoded, rng);
        assert!(pcg_from_numpy(s, i & !1, b).is_err());
        let mut out = Vec::new();
        encode_rng(None, &mut out);
        assert_eq!(decode_rng(&out).unwrap(), RngRecord::Unseeded);
    }
}
