//! Observation and reward normalisation for a [`VecEnv`], mirroring
//! Stable-Baselines3 `common/vec_env/vec_normalize.py::VecNormalize` and
//! `common/running_mean_std.py::RunningMeanStd`:
//!
//! - observations: running mean/variance of every observation returned
//!   (reset observations included), `clip((obs - mean) / sqrt(var + eps), +-clip_obs)`;
//! - rewards: divided by the running standard deviation of the discounted
//!   return `R <- gamma R + r` (reset to 0 at episode end), then clipped;
//! - statistics update only while `training` is on (turn it off to evaluate)
//!   and serialise with serde so a trained agent can be reloaded.

use super::{EnvError, Space, VecActions, VecEnv, VecStep};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Exact (de)serialisation of floats: written as their shortest round-trip
/// text in a JSON string and read back with the correctly rounded
/// `str::parse`, because serde_json's default float reader can be 1 ulp off.
/// Plain JSON numbers are accepted on input too.
mod exact {
    use serde::{Deserialize, Deserializer, Serializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum F {
        Text(String),
        Num(f64),
    }

    fn to_f64<E: serde::de::Error>(f: F) -> Result<f64, E> {
        match f {
            F::Text(s) => s
                .parse()
                .map_err(|_| E::custom(format!("not a number: {s:?}"))),
            F::Num(v) => Ok(v),
        }
    }

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{v:?}"))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        to_f64(F::deserialize(d)?)
    }

    pub mod vec {
        use super::{to_f64, F};
        use serde::{ser::SerializeSeq, Deserialize, Deserializer, Serializer};

        pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
            let mut seq = s.serialize_seq(Some(v.len()))?;
            for x in v {
                seq.serialize_element(&format!("{x:?}"))?;
            }
            seq.end()
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Vec::<F>::deserialize(d)?.into_iter().map(to_f64).collect()
        }
    }
}

/// Running mean and (population) variance with Chan's parallel update.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Mean per component.
    #[serde(with = "exact::vec")]
    pub mean: Vec<f64>,
    /// Variance per component.
    #[serde(with = "exact::vec")]
    pub var: Vec<f64>,
    /// Number of samples seen (starts at `1e-4`, as in SB3).
    #[serde(with = "exact")]
    pub count: f64,
}

impl RunningMeanStd {
    /// Mean 0, variance 1, count 1e-4 (SB3's `epsilon`).
    #[must_use]
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Number of components.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Adds a batch of `batch.len() / dim` rows (row-major). A batch whose
    /// length is not a multiple of `dim`, or is empty, is ignored.
    pub fn update<T: Copy + Into<f64>>(&mut self, batch: &[T]) {
        let dim = self.dim();
        if dim == 0 || batch.is_empty() || !batch.len().is_multiple_of(dim) {
            return;
        }
        let rows = batch.len() / dim;
        let bc = rows as f64;
        let mut bmean = vec![0.0; dim];
        for row in batch.chunks_exact(dim) {
            for (m, &x) in bmean.iter_mut().zip(row) {
                *m += x.into();
            }
        }
        bmean.iter_mut().for_each(|m| *m /= bc);
        let mut bvar = vec![0.0; dim];
        for row in batch.chunks_exact(dim) {
            for ((v, &x), m) in bvar.iter_mut().zip(row).zip(&bmean) {
                let d = x.into() - m;
                *v += d * d;
            }
        }
        bvar.iter_mut().for_each(|v| *v /= bc);
        let tot = self.count + bc;
        for i in 0..dim {
            let delta = bmean[i] - self.mean[i];
            let m2 =
                self.var[i] * self.count + bvar[i] * bc + delta * delta * self.count * bc / tot;
            self.mean[i] += delta * bc / tot;
            self.var[i] = m2 / tot;
        }
        self.count = tot;
    }
}

/// Settings of [`VecNormalize`] (SB3 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalizeConfig {
    /// Normalise observations (default true).
    pub norm_obs: bool,
    /// Scale rewards (default true).
    pub norm_reward: bool,
    /// Clip normalised observations to `+-clip_obs` (default 10).
    #[serde(with = "exact")]
    pub clip_obs: f64,
    /// Clip scaled rewards to `+-clip_reward` (default 10).
    #[serde(with = "exact")]
    pub clip_reward: f64,
    /// Discount of the return whose variance scales rewards (default 0.99).
    #[serde(with = "exact")]
    pub gamma: f64,
    /// Added to the variance before the square root (default 1e-8).
    #[serde(with = "exact")]
    pub epsilon: f64,
}

impl Default for NormalizeConfig {
    fn default() -> Self {
        Self {
            norm_obs: true,
            norm_reward: true,
            clip_obs: 10.0,
            clip_reward: 10.0,
            gamma: 0.99,
            epsilon: 1e-8,
        }
    }
}

impl NormalizeConfig {
    /// Sets `norm_obs`.
    #[must_use]
    pub fn norm_obs(mut self, on: bool) -> Self {
        self.norm_obs = on;
        self
    }
    /// Sets `norm_reward`.
    #[must_use]
    pub fn norm_reward(mut self, on: bool) -> Self {
        self.norm_reward = on;
        self
    }
    /// Sets `clip_obs`.
    #[must_use]
    pub fn clip_obs(mut self, v: f64) -> Self {
        self.clip_obs = v;
        self
    }
    /// Sets `clip_reward`.
    #[must_use]
    pub fn clip_reward(mut self, v: f64) -> Self {
        self.clip_reward = v;
        self
    }
    /// Sets `gamma`.
    #[must_use]
    pub fn gamma(mut self, v: f64) -> Self {
        self.gamma = v;
        self
    }
    /// Sets `epsilon`.
    #[must_use]
    pub fn epsilon(mut self, v: f64) -> Self {
        self.epsilon = v;
        self
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), EnvError> {
        let bad = |field, v: f64, allowed| EnvError::InvalidConfig {
            field,
            value: v.to_string(),
            allowed,
        };
        if self.clip_obs.is_nan() || self.clip_obs <= 0.0 {
            return Err(bad("clip_obs", self.clip_obs, "> 0"));
        }
        if self.clip_reward.is_nan() || self.clip_reward <= 0.0 {
            return Err(bad("clip_reward", self.clip_reward, "> 0"));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(bad("gamma", self.gamma, "[0, 1]"));
        }
        if !(self.epsilon > 0.0 && self.epsilon.is_finite()) {
            return Err(bad("epsilon", self.epsilon, "> 0 and finite"));
        }
        Ok(())
    }
}

/// Everything needed to restore a [`VecNormalize`]: save after training,
/// load for evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NormalizeStats {
    /// Settings.
    pub config: NormalizeConfig,
    /// Observation statistics.
    pub obs_rms: RunningMeanStd,
    /// Discounted-return statistics (one component).
    pub ret_rms: RunningMeanStd,
}

impl NormalizeStats {
    /// JSON text.
    pub fn to_json(&self) -> Result<String, EnvError> {
        serde_json::to_string_pretty(self).map_err(|e| EnvError::Serde(e.to_string()))
    }

    /// Parses JSON text.
    pub fn from_json(s: &str) -> Result<Self, EnvError> {
        serde_json::from_str(s).map_err(|e| EnvError::Serde(e.to_string()))
    }

    /// Writes JSON to `path` atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<(), EnvError> {
        let io = |source| EnvError::Io {
            path: path.display().to_string(),
            source,
        };
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, self.to_json()?).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads JSON from `path`.
    pub fn load(path: &Path) -> Result<Self, EnvError> {
        let text = std::fs::read_to_string(path).map_err(|source| EnvError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_json(&text)
    }
}

impl NormalizeStats {
    /// Normalises observations in place as a [`VecNormalize`] holding these
    /// statistics does (evaluating saved networks without their env).
    pub fn normalize_obs(&self, obs: &mut [f32]) {
        normalize_rows(&self.config, &self.obs_rms, obs);
    }
}

/// `clip((obs - mean) / sqrt(var + epsilon))` per row of `rms.dim()`
/// (nothing when observation normalisation is off).
fn normalize_rows(config: &NormalizeConfig, rms: &RunningMeanStd, obs: &mut [f32]) {
    let dim = rms.dim();
    if !config.norm_obs || dim == 0 {
        return;
    }
    for row in obs.chunks_exact_mut(dim) {
        for ((x, m), v) in row.iter_mut().zip(&rms.mean).zip(&rms.var) {
            let z = (f64::from(*x) - m) / (v + config.epsilon).sqrt();
            *x = z.clamp(-config.clip_obs, config.clip_obs) as f32;
        }
    }
}

/// A [`VecEnv`] whose observations and rewards are normalised (SB3's
/// `VecNormalize`). [`VecStep::episodes`] keep the raw returns.
#[derive(Debug)]
pub struct VecNormalize {
    venv: VecEnv,
    config: NormalizeConfig,
    obs_rms: RunningMeanStd,
    ret_rms: RunningMeanStd,
    returns: Vec<f64>,
    training: bool,
    raw_obs: Vec<f32>,
    raw_rewards: Vec<f64>,
}

impl VecNormalize {
    /// Wraps `venv` with training mode on; errors if `config` is out of
    /// range (see [`NormalizeConfig::validate`]).
    pub fn new(venv: VecEnv, config: NormalizeConfig) -> Result<Self, EnvError> {
        config.validate()?;
        let n = venv.num_envs();
        let dim = venv.obs_dim();
        Ok(Self {
            venv,
            config,
            obs_rms: RunningMeanStd::new(dim),
            ret_rms: RunningMeanStd::new(1),
            returns: vec![0.0; n],
            training: true,
            raw_obs: Vec::new(),
            raw_rewards: Vec::new(),
        })
    }

    /// Turns statistics updates on (training) or off (evaluation).
    pub fn set_training(&mut self, on: bool) {
        self.training = on;
    }

    /// Whether statistics update.
    #[must_use]
    pub fn training(&self) -> bool {
        self.training
    }

    /// The wrapped vector env.
    #[must_use]
    pub fn inner(&self) -> &VecEnv {
        &self.venv
    }

    /// Number of copies.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }

    /// Observation space of one copy (before normalisation).
    #[must_use]
    pub fn observation_space(&self) -> &Space {
        self.venv.observation_space()
    }

    /// Action space of one copy.
    #[must_use]
    pub fn action_space(&self) -> &Space {
        self.venv.action_space()
    }

    /// Unnormalised observations of the last reset or step.
    #[must_use]
    pub fn original_obs(&self) -> &[f32] {
        &self.raw_obs
    }

    /// Unscaled rewards of the last step.
    #[must_use]
    pub fn original_rewards(&self) -> &[f64] {
        &self.raw_rewards
    }

    /// Current statistics (clone), for saving.
    #[must_use]
    pub fn stats(&self) -> NormalizeStats {
        NormalizeStats {
            config: self.config,
            obs_rms: self.obs_rms.clone(),
            ret_rms: self.ret_rms.clone(),
        }
    }

    /// Replaces the statistics and settings (e.g. loaded for evaluation).
    pub fn set_stats(&mut self, stats: NormalizeStats) -> Result<(), EnvError> {
        stats.config.validate()?;
        if stats.obs_rms.dim() != self.venv.obs_dim() || stats.ret_rms.dim() != 1 {
            return Err(EnvError::InvalidConfig {
                field: "obs_rms",
                value: format!("dim {}", stats.obs_rms.dim()),
                allowed: "the observation length of the wrapped env (ret_rms: 1)",
            });
        }
        self.config = stats.config;
        self.obs_rms = stats.obs_rms;
        self.ret_rms = stats.ret_rms;
        Ok(())
    }

    /// Saves the statistics as JSON.
    pub fn save_stats(&self, path: &Path) -> Result<(), EnvError> {
        self.stats().save(path)
    }

    /// Loads statistics saved by [`VecNormalize::save_stats`].
    pub fn load_stats(&mut self, path: &Path) -> Result<(), EnvError> {
        self.set_stats(NormalizeStats::load(path)?)
    }

    /// Normalises observations in place with the current statistics
    /// (rows of `obs_dim`), without updating them.
    pub fn normalize_obs(&self, obs: &mut [f32]) {
        normalize_rows(&self.config, &self.obs_rms, obs);
    }

    /// Scales one reward with the current return statistics.
    #[must_use]
    pub fn normalize_reward(&self, r: f64) -> f64 {
        if !self.config.norm_reward {
            return r;
        }
        (r / (self.ret_rms.var[0] + self.config.epsilon).sqrt())
            .clamp(-self.config.clip_reward, self.config.clip_reward)
    }

    /// Resets every copy (see [`VecEnv::reset`]) and returns normalised
    /// observations; the discounted returns restart at 0.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>, EnvError> {
        let mut obs = self.venv.reset(seed)?;
        self.raw_obs.clone_from(&obs);
        self.returns.iter_mut().for_each(|r| *r = 0.0);
        if self.training && self.config.norm_obs {
            self.obs_rms.update(&obs);
        }
        self.normalize_obs(&mut obs);
        Ok(obs)
    }

    /// Steps every copy and normalises `obs`, `final_obs` and `rewards`.
    pub fn step(&mut self, actions: VecActions<'_>) -> Result<VecStep, EnvError> {
        let mut out = self.venv.step(actions)?;
        self.raw_obs.clone_from(&out.obs);
        self.raw_rewards.clone_from(&out.rewards);
        if self.training && self.config.norm_obs {
            self.obs_rms.update(&out.obs);
        }
        self.normalize_obs(&mut out.obs);
        if self.training {
            for (ret, r) in self.returns.iter_mut().zip(&out.rewards) {
                *ret = *ret * self.config.gamma + r;
            }
            self.ret_rms.update(&self.returns);
        }
        for r in &mut out.rewards {
            *r = self.normalize_reward(*r);
        }
        for i in 0..out.num_envs() {
            if out.done(i) {
                if let Some(f) = out.final_obs[i].as_mut() {
                    self.normalize_obs(f);
                }
                self.returns[i] = 0.0;
            }
        }
        Ok(out)
    }
}

impl crate::checkpoint::Persist for RunningMeanStd {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.slice("mean", &mut self.mean)?;
        ar.slice("var", &mut self.var)?;
        ar.val("count", &mut self.count)
    }
}

impl crate::checkpoint::Persist for VecNormalize {
    /// The running statistics, the discounted returns of the reward scaling
    /// and the last raw step, then the wrapped [`VecEnv`].
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        ar.section("obs_rms", &mut self.obs_rms)?;
        ar.section("ret_rms", &mut self.ret_rms)?;
        ar.slice("returns", &mut self.returns)?;
        ar.val("training", &mut self.training)?;
        ar.vec("raw_obs", &mut self.raw_obs)?;
        ar.vec("raw_rewards", &mut self.raw_rewards)?;
        ar.section("venv", &mut self.venv)
    }
}
