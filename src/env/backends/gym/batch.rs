//! All copies of a bridged environment: one or more workers (MetaDrive
//! allows one env per process, so it gets one worker per copy; other
//! families put every copy in one worker), each stepped with ONE message per
//! step. Requests go to every worker before any reply is read, so several
//! workers step in parallel. Used by [`super::GymEnv`] (one copy, no
//! autoreset) and by [`super::vec`], the bridge's `VecEnv` backend (same-step
//! autoreset done in the worker, mirroring Gymnasium 1.4.0
//! `vector/sync_vector_env.py`).

use serde::Deserialize;

use super::wire::{
    decode_rng, encode_rng, RngRecord, OP_GET_RNG, OP_INIT, OP_RENDER, OP_REPLAY, OP_RESET,
    OP_SET_RNG, OP_STEP, OP_STEP_AUTORESET, RNG_LEN,
};
use super::worker::Worker;
use super::GymConfig;
use crate::env::{EnvError, Frame, Pcg64, ReplayTape, Space, VecActions};

/// A space as the worker describes it.
#[derive(Debug, Deserialize)]
struct SpaceDesc {
    kind: String,
    #[serde(default)]
    n: usize,
    #[serde(default)]
    shape: Vec<usize>,
    #[serde(default)]
    dtype: String,
}

/// The worker's init reply (JSON part).
#[derive(Debug, Deserialize)]
struct InitReply {
    observation: SpaceDesc,
    action: SpaceDesc,
    max_episode_steps: Option<usize>,
    checkpoints: bool,
    #[serde(default)]
    versions: serde_json::Map<String, serde_json::Value>,
}

/// A copy's RNG as `Env::rng_state` reports it.
pub(crate) type RngResult = Result<Option<Pcg64>, EnvError>;

/// Observations and flags of one batched step.
#[derive(Debug, Default)]
pub(crate) struct BatchStep {
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// With autoreset: `(copy, final observation, RNG before the reset)` of
    /// every copy whose episode ended.
    pub ended: Vec<(usize, Vec<f32>, RngResult)>,
}

/// The copies and their workers.
pub(crate) struct GymBatch {
    name: String,
    workers: Vec<Worker>,
    /// Copies held by each worker.
    counts: Vec<usize>,
    n: usize,
    observation_space: Space,
    action_space: Space,
    obs_shape: Vec<usize>,
    obs_u8: bool,
    obs_dim: usize,
    act_dim: usize,
    max_episode_steps: Option<usize>,
    checkpoints: bool,
    versions: serde_json::Map<String, serde_json::Value>,
    /// Set before the first reset and after a failed call.
    needs_reset: bool,
    payload: Vec<u8>,
}

impl Drop for GymBatch {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.begin_quit();
        }
    }
}

fn f32s(b: &[u8]) -> impl Iterator<Item = f32> + '_ {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

fn space_of(d: &SpaceDesc, bounds: &[u8]) -> Space {
    if d.kind == "discrete" {
        Space::Discrete { n: d.n }
    } else {
        let k = bounds.len() / 8;
        Space::Box {
            low: f32s(&bounds[..4 * k]).collect(),
            high: f32s(&bounds[4 * k..]).collect(),
        }
    }
}

fn size_of(d: &SpaceDesc) -> usize {
    if d.kind == "discrete" {
        1
    } else {
        d.shape.iter().product()
    }
}

impl GymBatch {
    /// Starts the workers for `n` copies and reads the spaces.
    pub(crate) fn start(cfg: &GymConfig, n: usize) -> Result<Self, EnvError> {
        if n == 0 {
            return Err(EnvError::InvalidConfig {
                field: "num_envs",
                value: "0".into(),
                allowed: ">= 1",
            });
        }
        let python = cfg.python_value()?;
        let per = cfg.copies_per_worker(n).clamp(1, n);
        let mut counts = vec![per; n / per];
        if !n.is_multiple_of(per) {
            counts.push(n % per);
        }
        let core = cfg.pinning_value().core(counts.len());
        if let Some(core) = core {
            super::pin::pin(0, core);
        }
        let kwargs = serde_json::Value::Object(cfg.kwargs().clone()).to_string();
        let mut workers = Vec::with_capacity(counts.len());
        for _ in &counts {
            workers.push(Worker::spawn(&python, cfg.name(), &kwargs, core)?);
        }
        for (w, &c) in workers.iter_mut().zip(&counts) {
            w.send(OP_INIT, cfg.init_json(c).as_bytes())?;
        }
        let mut first: Option<(InitReply, Vec<u8>)> = None;
        for w in &mut workers {
            w.recv()?;
            let b = w.reply();
            if b.len() < 4 {
                return Err(w.broken("short init reply"));
            }
            let len = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
            if b.len() < 4 + len {
                return Err(w.broken("short init reply"));
            }
            let reply: InitReply = match serde_json::from_slice(&b[4..4 + len]) {
                Ok(r) => r,
                Err(e) => return Err(w.broken(&format!("init reply: {e}"))),
            };
            let bounds = b[4 + len..].to_vec();
            if first.is_none() {
                first = Some((reply, bounds));
            }
        }
        let Some((reply, bounds)) = first else {
            unreachable!("n >= 1 gives at least one worker")
        };
        let obs_size = size_of(&reply.observation);
        let act_size = size_of(&reply.action);
        let obs_bounds = if reply.observation.kind == "discrete" {
            0
        } else {
            8 * obs_size
        };
        let act_bounds = if reply.action.kind == "discrete" {
            0
        } else {
            8 * act_size
        };
        if bounds.len() != obs_bounds + act_bounds {
            return Err(workers[0].broken("space bounds of the wrong length"));
        }
        let observation_space = space_of(&reply.observation, &bounds[..obs_bounds]);
        let action_space = space_of(&reply.action, &bounds[obs_bounds..]);
        let obs_shape = if reply.observation.kind == "discrete" {
            vec![1]
        } else {
            reply.observation.shape.clone()
        };
        Ok(Self {
            name: cfg.name().to_string(),
            obs_u8: reply.observation.dtype == "u8",
            obs_dim: obs_size,
            act_dim: act_size,
            observation_space,
            action_space,
            obs_shape,
            max_episode_steps: reply.max_episode_steps,
            checkpoints: reply.checkpoints,
            versions: reply.versions,
            workers,
            counts,
            n,
            needs_reset: true,
            payload: Vec::new(),
        })
    }

    pub(crate) fn name(&self) -> &str {
        &self.name
    }
    pub(crate) fn num_envs(&self) -> usize {
        self.n
    }
    pub(crate) fn observation_space(&self) -> &Space {
        &self.observation_space
    }
    pub(crate) fn action_space(&self) -> &Space {
        &self.action_space
    }
    pub(crate) fn obs_shape(&self) -> &[usize] {
        &self.obs_shape
    }
    pub(crate) fn obs_is_u8(&self) -> bool {
        self.obs_u8
    }
    pub(crate) fn max_episode_steps(&self) -> Option<usize> {
        self.max_episode_steps
    }
    pub(crate) fn checkpoints(&self) -> bool {
        self.checkpoints
    }
    pub(crate) fn versions(&self) -> &serde_json::Map<String, serde_json::Value> {
        &self.versions
    }
    pub(crate) fn worker_pids(&self) -> Vec<u32> {
        self.workers.iter().map(Worker::pid).collect()
    }

    fn obs_bytes(&self) -> usize {
        if self.obs_u8 {
            self.obs_dim
        } else {
            4 * self.obs_dim
        }
    }

    fn decode_obs(&self, b: &[u8], out: &mut [f32]) {
        if self.obs_u8 {
            for (o, &v) in out.iter_mut().zip(b) {
                *o = f32::from(v);
            }
        } else {
            for (o, v) in out.iter_mut().zip(f32s(b)) {
                *o = v;
            }
        }
    }

    /// Sends `payloads[k]` to worker `k`, then collects every reply, calling
    /// `take(k, first_copy, reply)`. A failure marks the batch as needing a reset.
    fn round(
        &mut self,
        op: u8,
        payloads: &[std::ops::Range<usize>],
        mut take: impl FnMut(&Self, usize, usize, &[u8]) -> Result<(), String>,
    ) -> Result<(), EnvError> {
        // Every worker that got the request must be read from, even after an
        // error elsewhere, or its reply would answer the next request.
        let mut err = None;
        let mut sent = vec![false; self.workers.len()];
        for (k, r) in payloads.iter().enumerate() {
            let body = &self.payload[r.clone()];
            match self.workers[k].send(op, body) {
                Ok(()) => sent[k] = true,
                Err(e) => {
                    err.get_or_insert(e);
                }
            }
        }
        let mut first = 0;
        for (k, &was_sent) in sent.iter().enumerate() {
            if was_sent {
                match self.workers[k].recv() {
                    Ok(()) => {
                        if err.is_none() {
                            if let Err(what) = take(self, k, first, self.workers[k].reply()) {
                                err = Some(self.workers[k].broken(&what));
                            }
                        }
                    }
                    Err(e) => {
                        err.get_or_insert(e);
                    }
                }
            }
            first += self.counts[k];
        }
        let result = err.map_or(Ok(()), Err);
        if result.is_err() {
            self.needs_reset = true;
        }
        result
    }

    /// Ranges of `self.payload` per worker, filled by `fill(copy)` appending bytes.
    fn build(&mut self, mut fill: impl FnMut(&mut Vec<u8>, usize)) -> Vec<std::ops::Range<usize>> {
        let mut payload = std::mem::take(&mut self.payload);
        payload.clear();
        let mut ranges = Vec::with_capacity(self.counts.len());
        let mut copy = 0;
        for &c in &self.counts {
            let start = payload.len();
            for _ in 0..c {
                fill(&mut payload, copy);
                copy += 1;
            }
            ranges.push(start..payload.len());
        }
        self.payload = payload;
        ranges
    }

    /// Resets every copy with its seed; writes `n * obs_dim` observations.
    pub(crate) fn reset(&mut self, seeds: &[Option<u64>], obs: &mut [f32]) -> Result<(), EnvError> {
        debug_assert_eq!(seeds.len(), self.n);
        debug_assert_eq!(obs.len(), self.n * self.obs_dim);
        let ranges = self.build(|p, i| {
            p.push(u8::from(seeds[i].is_some()));
            p.extend_from_slice(&seeds[i].unwrap_or(0).to_le_bytes());
        });
        let ob = self.obs_bytes();
        let dim = self.obs_dim;
        self.round(OP_RESET, &ranges, |me, k, first, b| {
            let c = me.counts[k];
            if b.len() != c * ob {
                return Err(format!(
                    "reset reply of {} bytes, expected {}",
                    b.len(),
                    c * ob
                ));
            }
            for j in 0..c {
                let row = first + j;
                me.decode_obs(
                    &b[j * ob..(j + 1) * ob],
                    &mut obs[row * dim..(row + 1) * dim],
                );
            }
            Ok(())
        })?;
        self.needs_reset = false;
        Ok(())
    }

    /// Steps every copy (actions already checked by the caller); writes the
    /// next observations into `obs`.
    pub(crate) fn step(
        &mut self,
        actions: VecActions<'_>,
        autoreset: bool,
        obs: &mut [f32],
    ) -> Result<BatchStep, EnvError> {
        if self.needs_reset {
            return Err(EnvError::ResetNeeded {
                env: self.name.clone(),
            });
        }
        let ad = self.act_dim;
        let ranges = self.build(|p, i| match actions {
            VecActions::Discrete(a) => p.extend_from_slice(&(a[i] as i64).to_le_bytes()),
            VecActions::Continuous(a) => {
                for v in &a[i * ad..(i + 1) * ad] {
                    p.extend_from_slice(&v.to_le_bytes());
                }
            }
        });
        let n = self.n;
        let mut out = BatchStep {
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            ended: Vec::new(),
        };
        let ob = self.obs_bytes();
        let dim = self.obs_dim;
        let op = if autoreset {
            OP_STEP_AUTORESET
        } else {
            OP_STEP
        };
        self.round(op, &ranges, |me, k, first, b| {
            let c = me.counts[k];
            let fixed = c * 9 + c * ob;
            if b.len() < fixed {
                return Err(format!("step reply of {} bytes", b.len()));
            }
            let mut tail = fixed;
            for j in 0..c {
                let i = first + j;
                let mut r = [0u8; 8];
                r.copy_from_slice(&b[8 * j..8 * j + 8]);
                out.rewards[i] = f64::from_le_bytes(r);
                let flags = b[8 * c + j];
                out.terminated[i] = flags & 1 != 0;
                out.truncated[i] = flags & 2 != 0;
                let at = 9 * c + j * ob;
                me.decode_obs(&b[at..at + ob], &mut obs[i * dim..(i + 1) * dim]);
                if autoreset && flags & 3 != 0 {
                    if b.len() < tail + ob + RNG_LEN {
                        return Err("step reply lacks a final observation".into());
                    }
                    let mut fin = vec![0.0; dim];
                    me.decode_obs(&b[tail..tail + ob], &mut fin);
                    let rng = match decode_rng(&b[tail + ob..tail + ob + RNG_LEN])? {
                        RngRecord::Unseeded => Ok(None),
                        RngRecord::Pcg(p) => Ok(Some(p)),
                        RngRecord::Unsupported => Err(me.unsupported()),
                    };
                    out.ended.push((i, fin, rng));
                    tail += ob + RNG_LEN;
                }
            }
            if tail != b.len() {
                return Err(format!("step reply of {} bytes, expected {tail}", b.len()));
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// Test hook: every worker exits at once.
    pub(crate) fn debug_crash(&mut self) {
        for w in &mut self.workers {
            let _ = w.send(super::wire::OP_DIE, &[]);
        }
    }

    fn unsupported(&self) -> EnvError {
        EnvError::Unsupported {
            env: self.name.clone(),
            what: "checkpoints",
        }
    }

    /// Every copy's RNG (`Ok(None)`: never seeded).
    pub(crate) fn rng_states(&mut self) -> Result<Vec<RngResult>, EnvError> {
        let ranges = self.build(|_, _| {});
        let mut out: Vec<RngResult> = Vec::with_capacity(self.n);
        let needs = self.needs_reset;
        self.round(OP_GET_RNG, &ranges, |me, k, _, b| {
            let c = me.counts[k];
            if b.len() != c * RNG_LEN {
                return Err("RNG reply of the wrong length".into());
            }
            for j in 0..c {
                out.push(match decode_rng(&b[j * RNG_LEN..(j + 1) * RNG_LEN])? {
                    RngRecord::Unseeded => Ok(None),
                    RngRecord::Pcg(p) => Ok(Some(p)),
                    RngRecord::Unsupported => Err(me.unsupported()),
                });
            }
            Ok(())
        })?;
        self.needs_reset = needs;
        Ok(out)
    }

    /// Replaces every copy's RNG.
    pub(crate) fn set_rng_states(&mut self, rngs: &[Option<Pcg64>]) -> Result<(), EnvError> {
        if !self.checkpoints {
            return Err(self.unsupported());
        }
        let ranges = self.build(|p, i| encode_rng(rngs[i].as_ref(), p));
        let needs = self.needs_reset;
        self.round(OP_SET_RNG, &ranges, |_, _, _, _| Ok(()))?;
        self.needs_reset = needs;
        Ok(())
    }

    /// Every copy's current frame (the env must have been made with
    /// `render_mode="rgb_array"`; the worker says so otherwise). Reply per
    /// copy: u32 height, u32 width, then `height * width * 3` bytes.
    pub(crate) fn frames(&mut self) -> Result<Vec<Frame>, EnvError> {
        let ranges = self.build(|_, _| {});
        let mut out = Vec::with_capacity(self.n);
        let needs = self.needs_reset;
        self.round(OP_RENDER, &ranges, |me, k, _, b| {
            let mut at = 0;
            for _ in 0..me.counts[k] {
                let dims = b.get(at..at + 8).ok_or("short frame reply")?;
                let h = u32::from_le_bytes([dims[0], dims[1], dims[2], dims[3]]) as usize;
                let w = u32::from_le_bytes([dims[4], dims[5], dims[6], dims[7]]) as usize;
                at += 8;
                let rgb = b.get(at..at + h * w * 3).ok_or("short frame reply")?;
                at += h * w * 3;
                out.push(Frame::new(w, h, rgb.to_vec()).map_err(|e| e.to_string())?);
            }
            if at != b.len() {
                return Err(format!("frame reply of {} bytes, expected {at}", b.len()));
            }
            Ok(())
        })?;
        self.needs_reset = needs;
        Ok(out)
    }

    /// Restores every copy from its tape (RNG, reset seed, actions) in one
    /// message per worker; writes the current observations.
    pub(crate) fn replay(
        &mut self,
        tapes: &[ReplayTape<'_>],
        obs: &mut [f32],
    ) -> Result<(), EnvError> {
        if !self.checkpoints {
            return Err(self.unsupported());
        }
        let ad = self.act_dim.max(1);
        let discrete = self.action_space.is_discrete();
        let ranges = self.build(|p, i| {
            let t = &tapes[i];
            encode_rng(t.rng, p);
            p.push(u8::from(t.seed.is_some()));
            p.extend_from_slice(&t.seed.unwrap_or(0).to_le_bytes());
            if discrete {
                p.extend_from_slice(&(t.discrete.len() as u32).to_le_bytes());
                for &a in t.discrete {
                    p.extend_from_slice(&(a as i64).to_le_bytes());
                }
            } else {
                p.extend_from_slice(&((t.continuous.len() / ad) as u32).to_le_bytes());
                for v in t.continuous {
                    p.extend_from_slice(&v.to_le_bytes());
                }
            }
        });
        let ob = self.obs_bytes();
        let dim = self.obs_dim;
        self.round(OP_REPLAY, &ranges, |me, k, first, b| {
            let c = me.counts[k];
            if b.len() != c * ob {
                return Err("replay reply of the wrong length".into());
            }
            for j in 0..c {
                let row = first + j;
                me.decode_obs(
                    &b[j * ob..(j + 1) * ob],
                    &mut obs[row * dim..(row + 1) * dim],
                );
            }
            Ok(())
        })?;
        self.needs_reset = false;
        Ok(())
    }
}
