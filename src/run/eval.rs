//! Evaluation (docs/evaluation.md): mean undiscounted return of N episodes of
//! the deterministic policy on a separate environment instance, seeded from
//! the run seed, with observations normalised by the training statistics
//! (frozen: evaluation never updates them).

use crate::agent::{Actions, AgentError, Policy};
use crate::env::{make_with, Action, Env, EnvError, EnvOptions, VecNormalize};

/// Offset of the evaluation env's seed from the run seed.
pub const EVAL_SEED_OFFSET: u64 = 10_000;

/// A separate environment for evaluation.
pub struct Evaluator {
    env: Box<dyn Env>,
    seed: Option<u64>,
    obs: Vec<f32>,
}

/// Errors while evaluating.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("evaluation env: {0}")]
    Env(#[from] EnvError),
    #[error("evaluation policy: {0}")]
    Agent(#[from] AgentError),
}

impl Evaluator {
    /// An evaluation instance of `env_id` (its evaluation variant: Atari
    /// plays whole games with raw scores); its first reset uses
    /// `run_seed + EVAL_SEED_OFFSET`.
    pub fn new(env_id: &str, opts: &EnvOptions, run_seed: u64) -> Result<Self, EnvError> {
        let env = make_with(env_id, &opts.clone().evaluation(true))?;
        let dim = env.observation_space().dim();
        Ok(Self {
            env,
            seed: Some(run_seed + EVAL_SEED_OFFSET),
            obs: vec![0.0; dim],
        })
    }

    /// Mean and (population) std of the return over `episodes` episodes.
    pub fn evaluate(
        &mut self,
        policy: &mut dyn Policy,
        norm: &VecNormalize,
        episodes: usize,
        step: u64,
    ) -> Result<(f64, f64), EvalError> {
        let mut returns = Vec::with_capacity(episodes);
        let mut input = self.obs.clone();
        for _ in 0..episodes {
            self.env.reset_into(self.seed.take(), &mut self.obs)?;
            let mut ret = 0.0;
            loop {
                input.copy_from_slice(&self.obs);
                norm.normalize_obs(&mut input);
                let out = match policy.act(&input, 1, false, step)? {
                    Actions::Discrete(a) => {
                        self.env.step_into(Action::Discrete(a[0]), &mut self.obs)?
                    }
                    Actions::Continuous(a) => {
                        self.env.step_into(Action::Continuous(&a), &mut self.obs)?
                    }
                };
                ret += out.reward;
                if out.done() {
                    break;
                }
            }
            returns.push(ret);
        }
        Ok(mean_std(&returns))
    }
}

/// Mean and population std.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

impl crate::checkpoint::Persist for Evaluator {
    /// The pending first seed and the env's RNG (evaluations end between
    /// episodes, so nothing else carries over).
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        use crate::checkpoint::CheckpointError;
        ar.opt_val("seed", &mut self.seed)?;
        let mut rng = self
            .env
            .rng_state()
            .map_err(|e| CheckpointError::Unsupported(e.to_string()))?;
        ar.option("rng", &mut rng, || Ok(crate::env::Pcg64::new(0, 0)))?;
        if ar.is_loading() {
            self.env
                .set_rng_state(rng)
                .map_err(|e| CheckpointError::invalid("rng", e))?;
        }
        Ok(())
    }
}
