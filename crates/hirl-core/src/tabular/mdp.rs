//! A finite MDP: `P(s'|s,a)`, expected reward `r(s,a)`, discount `gamma`.

use super::TabularError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A finite, discounted MDP with expected rewards.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteMdp {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    /// `P(s'|s,a)` row-major `[S, A, S]`.
    p: Vec<f64>,
    /// `r(s,a)` row-major `[S, A]`.
    r: Vec<f64>,
}

impl FiniteMdp {
    /// Builds and validates an MDP: every `P(.|s,a)` a probability vector
    /// (to 1e-9), rewards finite, `gamma` in `[0, 1)`.
    pub fn new(
        n_states: usize,
        n_actions: usize,
        gamma: f64,
        p: Vec<f64>,
        r: Vec<f64>,
    ) -> Result<Self, TabularError> {
        if n_states == 0 {
            return Err(TabularError::ZeroSize { name: "n_states" });
        }
        if n_actions == 0 {
            return Err(TabularError::ZeroSize { name: "n_actions" });
        }
        if !(0.0..1.0).contains(&gamma) {
            return Err(TabularError::OutOfRange {
                name: "gamma",
                value: gamma,
                range: "[0, 1)",
            });
        }
        let sa = n_states * n_actions;
        if p.len() != sa * n_states {
            return Err(TabularError::LengthMismatch {
                what: "p",
                got: p.len(),
                expected: sa * n_states,
            });
        }
        if r.len() != sa {
            return Err(TabularError::LengthMismatch {
                what: "r",
                got: r.len(),
                expected: sa,
            });
        }
        for (i, row) in p.chunks_exact(n_states).enumerate() {
            let sum: f64 = row.iter().sum();
            if row.iter().any(|&x| x.is_nan() || x < 0.0) || (sum - 1.0).abs() > 1e-9 {
                return Err(TabularError::NotStochastic {
                    state: i / n_actions,
                    action: i % n_actions,
                    sum,
                });
            }
        }
        if let Some(&x) = r.iter().find(|x| !x.is_finite()) {
            return Err(TabularError::OutOfRange {
                name: "r",
                value: x,
                range: "finite",
            });
        }
        Ok(Self {
            n_states,
            n_actions,
            gamma,
            p,
            r,
        })
    }

    /// A random MDP: each `(s, a)` leads to 1-3 random next states with random
    /// weights; rewards uniform in `[-1, 1]`. Same seed, same MDP.
    pub fn random(
        n_states: usize,
        n_actions: usize,
        gamma: f64,
        seed: u64,
    ) -> Result<Self, TabularError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sa = n_states * n_actions;
        let mut p = vec![0.0; sa * n_states];
        for row in p.chunks_exact_mut(n_states.max(1)) {
            let fanout = rng.gen_range(1..=3.min(n_states.max(1)));
            for _ in 0..fanout {
                let s2 = rng.gen_range(0..n_states);
                row[s2] += rng.gen_range(0.1..1.0);
            }
            let sum: f64 = row.iter().sum();
            row.iter_mut().for_each(|x| *x /= sum);
        }
        let r = (0..sa).map(|_| rng.gen_range(-1.0..=1.0)).collect();
        Self::new(n_states, n_actions, gamma, p, r)
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Discount factor.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// `P(.|s,a)`.
    pub fn transition(&self, s: usize, a: usize) -> &[f64] {
        let i = (s * self.n_actions + a) * self.n_states;
        &self.p[i..i + self.n_states]
    }

    /// `r(s,a)`.
    pub fn reward(&self, s: usize, a: usize) -> f64 {
        self.r[s * self.n_actions + a]
    }

    /// `R_max = max |r(s,a)|`.
    pub fn r_max(&self) -> f64 {
        self.r.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Samples `s' ~ P(.|s,a)`.
    pub fn sample_next<R: Rng>(&self, s: usize, a: usize, rng: &mut R) -> usize {
        let u: f64 = rng.gen();
        let mut acc = 0.0;
        let row = self.transition(s, a);
        for (s2, &p) in row.iter().enumerate() {
            acc += p;
            if u < acc {
                return s2;
            }
        }
        // Rounding: the last state with positive probability.
        row.iter().rposition(|&p| p > 0.0).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_mdps_are_valid_and_reproducible() {
        let a = FiniteMdp::random(5, 3, 0.9, 42).unwrap();
        let b = FiniteMdp::random(5, 3, 0.9, 42).unwrap();
        assert_eq!(a, b);
        assert!(a.r_max() <= 1.0);
    }

    #[test]
    fn invalid_mdps_are_named() {
        let e = FiniteMdp::new(1, 1, 1.0, vec![1.0], vec![0.0]).unwrap_err();
        assert!(e.to_string().contains("gamma"));
        let e = FiniteMdp::new(1, 1, 0.5, vec![0.5], vec![0.0]).unwrap_err();
        assert!(matches!(e, TabularError::NotStochastic { .. }));
        let e = FiniteMdp::new(0, 1, 0.5, vec![], vec![]).unwrap_err();
        assert!(e.to_string().contains("n_states"));
    }

    #[test]
    fn r_max_rewards_and_the_sampling_fallback() {
        let m = FiniteMdp::new(1, 2, 0.5, vec![1.0, 1.0], vec![0.5, -0.7]).unwrap();
        assert_eq!(m.r_max(), 0.7);
        let r = FiniteMdp::random(5, 3, 0.9, 1).unwrap();
        let rewards: Vec<f64> = (0..5)
            .flat_map(|s| (0..3).map(move |a| (s, a)))
            .map(|(s, a)| r.reward(s, a))
            .collect();
        assert!(
            rewards.iter().any(|&x| x < 0.0) && rewards.iter().any(|&x| x > 0.0),
            "{rewards:?}"
        );
        // A row that sums to 1 - 1e-10 (within the 1e-9 check) and a draw u
        // = 1 - 2^-53 above every partial sum: the last state with positive
        // probability, not a zero-probability one.
        let m =
            FiniteMdp::new(2, 1, 0.5, vec![1.0 - 1e-10, 0.0, 0.5, 0.5], vec![0.0, 0.0]).unwrap();
        let mut top = rand::rngs::mock::StepRng::new(u64::MAX, 0);
        assert_eq!(m.sample_next(0, 0, &mut top), 0);
        let mut low = rand::rngs::mock::StepRng::new(0, 0);
        assert_eq!(m.sample_next(1, 0, &mut low), 0);
        assert_eq!(m.sample_next(1, 0, &mut top), 1);
        // u = 0 never lands on a state of probability 0.
        let z = FiniteMdp::new(2, 1, 0.5, vec![0.0, 1.0, 1.0, 0.0], vec![0.0, 0.0]).unwrap();
        assert_eq!(z.sample_next(0, 0, &mut low), 1);
        assert_eq!((m.n_states(), m.n_actions(), m.gamma()), (2, 1, 0.5));
        assert_eq!(m.transition(1, 0), &[0.5, 0.5]);
    }

    #[test]
    fn transitions_rewards_and_the_sampling_fallback_read_the_given_rows() {
        // 3 states x 2 actions: row (s, a) of P is one-hot on (s + a) % 3,
        // r(s, a) = 10 s + a, so a wrong (s, a) index reads another row.
        let (ns, na) = (3, 2);
        let mut p = vec![0.0; ns * na * ns];
        let mut r = Vec::new();
        for s in 0..ns {
            for a in 0..na {
                p[(s * na + a) * ns + (s + a) % ns] = 1.0;
                r.push((10 * s + a) as f64);
            }
        }
        let m = FiniteMdp::new(ns, na, 0.9, p, r).unwrap();
        for s in 0..ns {
            for a in 0..na {
                let mut want = vec![0.0; ns];
                want[(s + a) % ns] = 1.0;
                assert_eq!(m.transition(s, a), want.as_slice(), "P(.|{s},{a})");
                assert_eq!(m.reward(s, a), (10 * s + a) as f64, "r({s},{a})");
            }
        }
        // A draw above every partial sum of a row whose last state of
        // positive probability is not its first: that state, 1.
        let rows = vec![0.5, 0.5 - 1e-10, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
        let m = FiniteMdp::new(3, 1, 0.5, rows, vec![0.0; 3]).unwrap();
        let mut top = rand::rngs::mock::StepRng::new(u64::MAX, 0);
        assert_eq!(m.sample_next(0, 0, &mut top), 1);
    }
}
