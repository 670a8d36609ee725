//! Buffers that outlive the call that fills them and are reused after:
//! the copies a taped forward pass keeps for its backward pass (the
//! encoder's input, each conv layer's padded input). A fresh allocation of
//! megabytes costs a zeroing pass, or its page faults, on every update;
//! a dropped [`Reused`] goes back to a small pool instead. (Scratch space
//! that lives within one call is `implicit_gemm::with_buffer`'s.)

use std::sync::Mutex;

/// `len` f32 values in a pooled buffer (derefs to `[f32]`): what
/// [`super::Conv2d::forward_kept`] keeps for the backward pass.
#[derive(Debug)]
pub struct Reused {
    buf: Vec<f32>,
    len: usize,
    pool: &'static Pool,
}

/// Buffers of dropped [`Reused`] values, at most `max` values in all.
#[derive(Debug)]
pub(crate) struct Pool {
    buffers: Mutex<Vec<Vec<f32>>>,
    max: usize,
}

/// The pool of the nn layers: at most 256 MiB (a PPO minibatch's Atari
/// copies fit several times).
static POOL: Pool = Pool::new(1 << 26);

impl Pool {
    const fn new(max: usize) -> Self {
        Self {
            buffers: Mutex::new(Vec::new()),
            max,
        }
    }
}

impl Reused {
    /// `len` values holding whatever an earlier owner left (zeros in a
    /// new buffer): for a caller that writes every value before reading.
    pub(crate) fn stale(len: usize) -> Self {
        Self::stale_from(&POOL, len)
    }

    /// `len` zeros (the fill in pieces on rayon's threads): for a caller
    /// that adds into the buffer.
    pub(crate) fn zeroed(len: usize) -> Self {
        use rayon::prelude::*;
        let mut r = Self::stale(len);
        r.par_chunks_mut(1 << 16).for_each(|piece| piece.fill(0.0));
        r
    }

    fn stale_from(pool: &'static Pool, len: usize) -> Self {
        let pooled = pool.buffers.lock().ok().and_then(|mut held| {
            // The smallest buffer that is large enough.
            let i = (0..held.len())
                .filter(|&i| held[i].len() >= len)
                .min_by_key(|&i| held[i].len())?;
            Some(held.swap_remove(i))
        });
        let mut buf = pooled.unwrap_or_default();
        if buf.len() < len {
            buf.resize(len, 0.0);
        }
        Self { buf, len, pool }
    }
}

impl std::ops::Deref for Reused {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.buf[..self.len]
    }
}

impl std::ops::DerefMut for Reused {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.buf[..self.len]
    }
}

impl Drop for Reused {
    fn drop(&mut self) {
        let buf = std::mem::take(&mut self.buf);
        if let Ok(mut held) = self.pool.buffers.lock() {
            let values: usize = held.iter().map(Vec::len).sum();
            if values + buf.len() <= self.pool.max {
                held.push(buf);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_buffer_is_handed_out_again_with_its_values() {
        static POOL: Pool = Pool::new(1000);
        let mut a = Reused::stale_from(&POOL, 100);
        assert_eq!(a.len(), 100);
        a.fill(7.0);
        let ptr = a.as_ptr();
        drop(a);
        let b = Reused::stale_from(&POOL, 95);
        assert_eq!(b.len(), 95);
        assert_eq!(b.as_ptr(), ptr, "the pooled buffer is reused");
        assert!(b.iter().all(|&v| v == 7.0), "stale values stay");
        let c = Reused::stale_from(&POOL, 150);
        assert_ne!(c.as_ptr(), ptr, "a buffer in use is not handed out twice");
        assert!(c.iter().all(|&v| v == 0.0), "a new buffer is zeroed");
        // Of the two pooled buffers (100 and 150 values), the smallest
        // that fits is handed out.
        drop(b);
        drop(c);
        assert_eq!(Reused::stale_from(&POOL, 96).as_ptr(), ptr);
        // Past the pool's capacity a dropped buffer is freed, not kept.
        let big = Reused::stale_from(&POOL, 2000);
        drop(big);
        let held: usize = POOL.buffers.lock().unwrap().iter().map(Vec::len).sum();
        assert!(held <= 1000, "the pool holds {held} values");
    }

    #[test]
    fn zeroed_clears_what_an_earlier_owner_left() {
        let mut a = Reused::stale(300_000);
        a.fill(3.0);
        drop(a);
        let b = Reused::zeroed(290_000);
        assert_eq!(b.len(), 290_000);
        assert!(b.iter().all(|&v| v == 0.0));
    }
}
