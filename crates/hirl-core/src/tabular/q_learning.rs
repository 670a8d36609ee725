//! Tabular Q-learning with a smoothed target (the setting of the appendix
//! convergence lemma): at step t a pair `(s, a)` is drawn uniformly (a
//! generative model, so every pair is visited infinitely often), `s' ~ P`,
//! and
//!
//! `Q(s,a) <- Q(s,a) + alpha_t (r(s,a) + gamma sum_a' q_t(a'|s') Q(s',a') - Q(s,a))`
//!
//! with `alpha_t = 1 / N(s,a)^omega` (Robbins-Monro for omega in (1/2, 1];
//! omega = 1 is the lemma's example `1/N`). `q_t` comes from a callback, so
//! the same loop runs softmax with a decaying temperature, the greedy target,
//! or the HI fusion with a belief.

use super::{FiniteMdp, TabularError};
use crate::fusion::expectation;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Temperature `tau_t = tau0 / (1 + decay t)`, which goes to 0 when `decay > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperatureSchedule {
    /// Initial temperature (> 0).
    pub tau0: f64,
    /// Decay rate (>= 0; 0 keeps the temperature constant).
    pub decay: f64,
}

impl TemperatureSchedule {
    /// `tau_t`.
    pub fn value(&self, t: u64) -> f64 {
        self.tau0 / (1.0 + self.decay * t as f64)
    }
}

/// Step size rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepSize {
    /// `1 / N(s,a)`.
    Harmonic,
    /// `1 / N(s,a)^omega`, omega in (1/2, 1].
    Polynomial(f64),
}

/// Settings of [`q_learning`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QLearningConfig {
    /// Number of updates.
    pub steps: u64,
    /// Step size rule.
    pub step_size: StepSize,
    /// Seed of the sampling.
    pub seed: u64,
}

/// Runs smoothed Q-learning from `Q = 0`; `target(t, s', Q(s',.), out)` writes `q_t(.|s')`.
pub fn q_learning<D>(
    mdp: &FiniteMdp,
    cfg: &QLearningConfig,
    target: D,
) -> Result<Vec<f64>, TabularError>
where
    D: FnMut(u64, usize, &[f64], &mut [f64]),
{
    q_learning_observed(mdp, cfg, target, |_, _| {})
}

/// [`q_learning`] that also calls `observe(t, Q_{t+1})` after every update,
/// so a caller can check a property of every iterate (e.g. the proof's
/// boundedness step `|Q_t| <= R_max / (1 - gamma)`).
pub fn q_learning_observed<D, O>(
    mdp: &FiniteMdp,
    cfg: &QLearningConfig,
    mut target: D,
    mut observe: O,
) -> Result<Vec<f64>, TabularError>
where
    D: FnMut(u64, usize, &[f64], &mut [f64]),
    O: FnMut(u64, &[f64]),
{
    let omega = match cfg.step_size {
        StepSize::Harmonic => 1.0,
        StepSize::Polynomial(w) if w > 0.5 && w <= 1.0 => w,
        StepSize::Polynomial(w) => {
            return Err(TabularError::OutOfRange {
                name: "omega",
                value: w,
                range: "(0.5, 1]",
            })
        }
    };
    let (ns, na) = (mdp.n_states(), mdp.n_actions());
    let mut q = vec![0.0; ns * na];
    let mut visits = vec![0u64; ns * na];
    let mut dist = vec![0.0; na];
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    for t in 0..cfg.steps {
        let s = rng.gen_range(0..ns);
        let a = rng.gen_range(0..na);
        let s2 = mdp.sample_next(s, a, &mut rng);
        let row = &q[s2 * na..(s2 + 1) * na];
        target(t, s2, row, &mut dist);
        let y = mdp.reward(s, a) + mdp.gamma() * expectation(&dist, row);
        let i = s * na + a;
        visits[i] += 1;
        let alpha = (visits[i] as f64).powf(-omega);
        q[i] += alpha * (y - q[i]);
        observe(t, &q);
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_size_exponent_outside_robbins_monro_is_refused() {
        let mdp = FiniteMdp::new(1, 1, 0.5, vec![1.0], vec![1.0]).unwrap();
        for w in [0.3, 0.5, 1.5, f64::NAN] {
            let cfg = QLearningConfig {
                steps: 1,
                step_size: StepSize::Polynomial(w),
                seed: 0,
            };
            assert!(
                q_learning(&mdp, &cfg, |_, _, _, o| o[0] = 1.0).is_err(),
                "omega = {w}"
            );
        }
        let cfg = QLearningConfig {
            steps: 1,
            step_size: StepSize::Polynomial(1.0),
            seed: 0,
        };
        // One update with alpha = 1: Q = r + gamma Q(s') = 1 (from Q = 0).
        assert_eq!(
            q_learning(&mdp, &cfg, |_, _, _, o| o[0] = 1.0).unwrap(),
            vec![1.0]
        );
    }
}
