//! Gymnasium's environment RNG: NumPy `SeedSequence` + `PCG64` +
//! `Generator.random` / `Generator.uniform`, as created by
//! `gymnasium/utils/seeding.py::np_random(seed)` (that is,
//! `numpy.random.Generator(numpy.random.PCG64(numpy.random.SeedSequence(seed)))`).
//!
//! Written from NumPy's documented algorithms (`bit_generator.pyx`
//! `SeedSequence`, `pcg64.h` XSL-RR 128/64) and checked against the shared
//! test vectors (`tests/data/rng_vectors.json`).

use rand::RngCore;

const INIT_A: u32 = 0x43B0_D7E5;
const MULT_A: u32 = 0x931E_8875;
const INIT_B: u32 = 0x8B51_F9DD;
const MULT_B: u32 = 0x58F3_8DED;
const MIX_MULT_L: u32 = 0xCA01_F9DD;
const MIX_MULT_R: u32 = 0x4973_F715;
const XSHIFT: u32 = 16;
const POOL_SIZE: usize = 4;

/// NumPy's `SeedSequence` for a non-negative integer entropy and no spawn key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeedSequence {
    pool: [u32; POOL_SIZE],
}

fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut v = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    v = v.wrapping_mul(*hash_const);
    v ^ (v >> XSHIFT)
}

fn mix(x: u32, y: u32) -> u32 {
    let r = MIX_MULT_L
        .wrapping_mul(x)
        .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    r ^ (r >> XSHIFT)
}

impl SeedSequence {
    /// `SeedSequence(seed)`: the integer is split into little-endian 32-bit
    /// words (at least one word, so 0 gives `[0]`).
    #[must_use]
    pub fn new(seed: u64) -> Self {
        let lo = seed as u32;
        let hi = (seed >> 32) as u32;
        if hi == 0 {
            Self::from_words(&[lo])
        } else {
            Self::from_words(&[lo, hi])
        }
    }

    /// `SeedSequence` from entropy already split into 32-bit words.
    #[must_use]
    pub fn from_words(entropy: &[u32]) -> Self {
        let mut h = INIT_A;
        let mut pool = [0u32; POOL_SIZE];
        for (i, slot) in pool.iter_mut().enumerate() {
            *slot = hashmix(entropy.get(i).copied().unwrap_or(0), &mut h);
        }
        for src in 0..POOL_SIZE {
            for dst in 0..POOL_SIZE {
                if src != dst {
                    let hm = hashmix(pool[src], &mut h);
                    pool[dst] = mix(pool[dst], hm);
                }
            }
        }
        for &e in entropy.iter().skip(POOL_SIZE) {
            for slot in pool.iter_mut() {
                let hm = hashmix(e, &mut h);
                *slot = mix(*slot, hm);
            }
        }
        Self { pool }
    }

    /// The mixed entropy pool.
    #[must_use]
    pub fn pool(&self) -> [u32; POOL_SIZE] {
        self.pool
    }

    /// `generate_state(n, uint32)`.
    #[must_use]
    pub fn generate_state_u32(&self, n: usize) -> Vec<u32> {
        let mut h = INIT_B;
        (0..n)
            .map(|i| {
                let mut v = self.pool[i % POOL_SIZE] ^ h;
                h = h.wrapping_mul(MULT_B);
                v = v.wrapping_mul(h);
                v ^ (v >> XSHIFT)
            })
            .collect()
    }

    /// `generate_state(n, uint64)`: pairs of 32-bit words, little-endian.
    #[must_use]
    pub fn generate_state_u64(&self, n: usize) -> Vec<u64> {
        let w = self.generate_state_u32(2 * n);
        w.chunks_exact(2)
            .map(|p| u64::from(p[0]) | (u64::from(p[1]) << 32))
            .collect()
    }
}

/// Seed used by `reset(None)` on an environment that was never seeded.
///
/// Gymnasium seeds from OS entropy in that case; this crate chooses a fixed
/// seed instead so that every run is reproducible (docs/evaluation.md §6: one
/// seed decides everything). Pass `Some(seed)` to choose the stream.
pub const DEFAULT_SEED: u64 = 0;

/// NumPy's `PCG64` bit generator (PCG XSL-RR 128/64, not DXSM) with
/// `Generator.random()` doubles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pcg64 {
    state: u128,
    inc: u128,
    /// NumPy buffers the upper half of a 64-bit draw for `next_uint32`.
    buffered_u32: Option<u32>,
}

impl Pcg64 {
    /// The 128-bit LCG multiplier.
    pub const MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

    /// `pcg_setseq_128_srandom_r(initstate, initseq)`.
    #[must_use]
    pub fn new(initstate: u128, initseq: u128) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (initseq << 1) | 1,
            buffered_u32: None,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(initstate);
        rng.step();
        rng
    }

    /// `Generator(PCG64(SeedSequence(seed)))`, what Gymnasium's
    /// `reset(seed=seed)` builds.
    #[must_use]
    pub fn from_seed(seed: u64) -> Self {
        let w = SeedSequence::new(seed).generate_state_u64(4);
        let initstate = (u128::from(w[0]) << 64) | u128::from(w[1]);
        let initseq = (u128::from(w[2]) << 64) | u128::from(w[3]);
        Self::new(initstate, initseq)
    }

    /// The generator a `reset(seed)` draws from, given the env's current one
    /// (`env.unwrapped._np_random`, `None` before the first reset): a fresh
    /// [`Pcg64::from_seed`] for `Some(seed)`, else the current one, else (an
    /// env never seeded) one from [`DEFAULT_SEED`]. Every env's reset takes
    /// its generator from here, so they all follow the same rule.
    #[must_use]
    pub fn for_reset(current: Option<Pcg64>, seed: Option<u64>) -> Self {
        match (seed, current) {
            (Some(s), _) => Self::from_seed(s),
            (None, Some(rng)) => rng,
            (None, None) => Self::from_seed(DEFAULT_SEED),
        }
    }

    #[inline]
    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(Self::MULTIPLIER)
            .wrapping_add(self.inc);
    }

    /// The generator NumPy's state dict `{state, inc, has_uint32,
    /// uinteger}` describes: `buffered` is NumPy's `uinteger` when
    /// `has_uint32` is set. NumPy's 64-bit draws leave that buffer alone,
    /// so it need not be the high half of the last draw.
    #[must_use]
    pub fn from_parts(state: u128, inc: u128, buffered: Option<u32>) -> Self {
        Self {
            state,
            inc,
            buffered_u32: buffered,
        }
    }

    /// NumPy's `uinteger` while `has_uint32` is set, else `None`.
    #[must_use]
    pub fn buffered(&self) -> Option<u32> {
        self.buffered_u32
    }

    /// Current LCG state.
    #[must_use]
    pub fn state(&self) -> u128 {
        self.state
    }

    /// LCG increment (always odd).
    #[must_use]
    pub fn increment(&self) -> u128 {
        self.inc
    }

    /// Next 64-bit output: step, then XSL-RR of the new state.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let s = self.state;
        let value = ((s >> 64) as u64) ^ (s as u64);
        let rot = (s >> 122) as u32;
        value.rotate_right(rot)
    }

    /// `Generator.random()`: `(next_u64 >> 11) * 2^-53`, in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// `Generator.uniform(low, high)` for one element:
    /// `low + (high - low) * random()`.
    #[inline]
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let range = high - low;
        low + range * self.next_f64()
    }
}

impl RngCore for Pcg64 {
    /// NumPy's `next_uint32`: the low half of a fresh 64-bit draw, with the
    /// high half kept for the next call.
    fn next_u32(&mut self) -> u32 {
        if let Some(v) = self.buffered_u32.take() {
            return v;
        }
        let x = Pcg64::next_u64(self);
        self.buffered_u32 = Some((x >> 32) as u32);
        x as u32
    }

    fn next_u64(&mut self) -> u64 {
        Pcg64::next_u64(self)
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        for chunk in dest.chunks_mut(8) {
            let bytes = Pcg64::next_u64(self).to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), rand::Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

impl crate::checkpoint::Persist for Pcg64 {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.val("state", &mut self.state)?;
        ar.val("inc", &mut self.inc)?;
        ar.opt_val("buffered_u32", &mut self.buffered_u32)
    }
}
