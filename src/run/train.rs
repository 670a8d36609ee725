//! The two training loops: one for every off-policy agent, one for every
//! on-policy agent (XuanCe's counting, docs/method.md §3.10: one loop iteration steps
//! each of the `n_envs` environments once; `steps` count env steps over all
//! environments). Both evaluate every `eval_every` env steps, write one CSV
//! row per evaluation, show a progress bar, and end with a [`Summary`].

use super::networks;
use super::resume::{Checkpointer, LoopState};
use super::setup::{RunConfig, RunError, Summary};
use super::tracker::Tracker;
use crate::agent::{Actions, AnyAgent, Learner, Normalization, OffPolicyAgent, OnPolicyAgent};
use crate::buffer::{ActionKind, ObsEncoding, ReplayBuffer, RolloutBuffer, StepData};
use crate::env::{make_vec, EnvError, NormalizeConfig, Space, VecActions, VecNormalize};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Seed offset of the replay-sampling stream.
const SAMPLING_STREAM: u64 = 0x2545_F491;

/// Trains `agent` as `cfg` says, on a rayon pool of its own
/// (`RAYON_NUM_THREADS` threads, default all cores; `hirl reproduce` sets
/// cores / jobs). The loop runs on one of the pool's threads, so a layer's
/// product cut in two halves (`nn::kernel::SPLIT_MACS`) hands its second
/// half to the pool's other thread, still awake from the last one, instead
/// of sending both halves from outside the pool and sleeping until they are
/// done; each run of `hirl reproduce` keeps its threads to itself. The
/// threads change no value: the layers' splits keep every sum's order.
pub fn train(cfg: &RunConfig, agent: AnyAgent) -> Result<Summary, RunError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("hirl-run-{i}"))
        .stack_size(RUN_STACK_BYTES)
        .build()
        .map_err(|e| {
            RunError::Io(std::io::Error::other(format!(
                "starting the run's threads: {e}"
            )))
        })?;
    pool.install(|| match agent {
        AnyAgent::Off(mut a) => train_off_policy(cfg, a.as_mut()),
        AnyAgent::On(mut a) => train_on_policy(cfg, a.as_mut()),
    })
}

/// Stack of the run's threads: a main thread's 8 MiB (rayon's default is
/// 2 MiB), since the training loop now runs on one of them.
const RUN_STACK_BYTES: usize = 8 << 20;

fn make_venv(
    cfg: &RunConfig,
    n_envs: usize,
    norm: Normalization,
) -> Result<VecNormalize, EnvError> {
    let config = NormalizeConfig::default()
        .norm_obs(norm.obs)
        .norm_reward(norm.reward)
        .clip_obs(norm.clip)
        .clip_reward(norm.clip)
        .gamma(norm.gamma);
    VecNormalize::new(make_vec(&cfg.env, n_envs, &cfg.env_options)?, config)
}

fn action_kind(space: &Space) -> ActionKind {
    match space {
        Space::Discrete { .. } => ActionKind::Discrete,
        Space::Box { low, .. } => ActionKind::Continuous { dim: low.len() },
    }
}

fn vec_actions(a: &Actions) -> VecActions<'_> {
    match a {
        Actions::Discrete(v) => VecActions::Discrete(v),
        Actions::Continuous(v) => VecActions::Continuous(v),
    }
}

/// The off-policy loop (DQN family; SAC, TD3, DDPG).
pub fn train_off_policy(
    cfg: &RunConfig,
    agent: &mut dyn OffPolicyAgent,
) -> Result<Summary, RunError> {
    let s = agent.schedule();
    let mut venv = make_venv(cfg, s.n_envs, agent.normalization())?;
    let obs_dim = venv.observation_space().dim();
    // Raw pixels (uint8 frames, not normalised) are stored one byte a value.
    let encoding = if venv.inner().observation_is_u8() && !agent.normalization().obs {
        ObsEncoding::Bytes
    } else {
        ObsEncoding::F32
    };
    let mut buffer = ReplayBuffer::with_obs_encoding(
        s.buffer_size,
        obs_dim,
        action_kind(venv.action_space()),
        encoding,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(SAMPLING_STREAM));
    let mut ckpt = Checkpointer::new(&cfg.checkpoint, cfg.out.as_deref());
    let header = cfg.header("off-policy");
    let resuming = ckpt.resume_file().is_some();
    let mut tracker = Tracker::new(cfg, agent.metrics().names(), resuming)?;
    let (mut obs, mut step, mut iteration) = (Vec::new(), 0u64, 0u64);
    // Everything the loop owns, borrowed for one checkpoint save or load.
    macro_rules! state {
        () => {
            LoopState {
                header: &header,
                agent: &mut *agent,
                venv: &mut venv,
                replay: Some((&mut buffer, &mut rng)),
                tracker: &mut tracker,
                obs: &mut obs,
                step: &mut step,
                iteration: &mut iteration,
            }
        };
    }
    if resuming {
        ckpt.load(&mut state!())?;
    } else {
        warm_start(cfg, &mut *agent)?;
        obs = venv.reset(Some(cfg.seed))?;
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    while step < cfg.steps {
        let actions = agent.act(&obs, s.n_envs, true, step)?;
        let out = venv.step(vec_actions(&actions))?;
        for i in 0..s.n_envs {
            // CRUCIAL: an ended episode's next state is its true final
            // observation; only termination stops the bootstrap.
            let next = out.final_obs[i]
                .as_deref()
                .unwrap_or_else(|| out.obs_row(i));
            let o = &obs[i * obs_dim..(i + 1) * obs_dim];
            let r = out.rewards[i] as f32;
            match &actions {
                Actions::Discrete(a) => {
                    buffer.push_discrete(o, a[i], r, next, out.terminated[i])?
                }
                Actions::Continuous(a) => {
                    let d = a.len() / s.n_envs;
                    buffer.push(o, &a[i * d..(i + 1) * d], r, next, out.terminated[i])?
                }
            }
        }
        agent.observe(&obs, &actions, step)?;
        step += s.n_envs as u64;
        iteration += 1;
        tracker.record_episodes(&out);
        obs = out.obs;
        if step >= s.learning_starts
            && iteration % s.train_freq == 0
            && buffer.len() >= s.batch_size.min(buffer.capacity())
        {
            for _ in 0..s.gradient_steps {
                let batch = buffer.sample(s.batch_size, &mut rng)?;
                agent.update(&batch, step)?;
            }
        }
        tracker.maybe_eval(step, agent, &venv, false)?;
        ckpt.maybe_save(&mut state!())?;
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    finish(cfg, agent, &venv, tracker, &ckpt, step)
}

/// The on-policy loop (PPO, HI-PPO, A2C).
pub fn train_on_policy(
    cfg: &RunConfig,
    agent: &mut dyn OnPolicyAgent,
) -> Result<Summary, RunError> {
    let s = agent.schedule();
    let mut venv = make_venv(cfg, s.n_envs, agent.normalization())?;
    let obs_dim = venv.observation_space().dim();
    let mut rollout = RolloutBuffer::new(
        s.n_steps,
        s.n_envs,
        obs_dim,
        action_kind(venv.action_space()),
    )?;
    let mut ckpt = Checkpointer::new(&cfg.checkpoint, cfg.out.as_deref());
    let header = cfg.header("on-policy");
    let resuming = ckpt.resume_file().is_some();
    let mut tracker = Tracker::new(cfg, agent.metrics().names(), resuming)?;
    let (mut obs, mut step, mut rollouts) = (Vec::new(), 0u64, 0u64);
    // Everything the loop owns, borrowed for one checkpoint save or load.
    macro_rules! state {
        () => {
            LoopState {
                header: &header,
                agent: &mut *agent,
                venv: &mut venv,
                replay: None,
                tracker: &mut tracker,
                obs: &mut obs,
                step: &mut step,
                iteration: &mut rollouts,
            }
        };
    }
    if resuming {
        ckpt.load(&mut state!())?;
    } else {
        warm_start(cfg, &mut *agent)?;
        obs = venv.reset(Some(cfg.seed))?;
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    while step < cfg.steps {
        rollout.reset();
        for _ in 0..s.n_steps {
            let rs = agent.act_rollout(&obs, s.n_envs, step)?;
            let out = venv.step(vec_actions(rs.env_actions.as_ref().unwrap_or(&rs.actions)))?;
            // V(true final obs) of truncated episodes, for their bootstrap.
            let mut final_values = vec![0.0f32; s.n_envs];
            for (i, v) in final_values.iter_mut().enumerate() {
                if out.truncated[i] && !out.terminated[i] {
                    if let Some(f) = &out.final_obs[i] {
                        *v = agent.values(f, 1)?[0];
                    }
                }
            }
            let rewards: Vec<f32> = out.rewards.iter().map(|&r| r as f32).collect();
            let data = StepData {
                obs: &obs,
                rewards: &rewards,
                terminated: &out.terminated,
                truncated: &out.truncated,
                values: &rs.values,
                log_probs: &rs.log_probs,
                final_values: &final_values,
            };
            match &rs.actions {
                Actions::Discrete(a) => rollout.add_discrete(&data, a)?,
                Actions::Continuous(a) => rollout.add(&data, a)?,
            }
            agent.observe(&obs, &rs.actions, step)?;
            step += s.n_envs as u64;
            tracker.record_episodes(&out);
            obs = out.obs;
        }
        let last_values = agent.values(&obs, s.n_envs)?;
        rollout.compute_gae(&last_values, s.gamma, s.gae_lambda, s.adv_norm)?;
        agent.update(&rollout, step)?;
        rollouts += 1;
        // Evaluations and checkpoints fall on rollout boundaries, after the update.
        tracker.maybe_eval(step, agent, &venv, false)?;
        ckpt.maybe_save(&mut state!())?;
    }
    if tracker.last_eval_step != Some(step) {
        tracker.maybe_eval(step, agent, &venv, true)?;
    }
    finish(cfg, agent, &venv, tracker, &ckpt, step)
}

/// Applies the warm start of a fresh (not resumed) run.
fn warm_start(cfg: &RunConfig, agent: &mut dyn Learner) -> Result<(), RunError> {
    if let Some(path) = &cfg.warm_start.init_from {
        networks::load(agent, path)?;
    }
    if let Some(states) = &cfg.warm_start.concept_states {
        agent.fit_concepts(states)?;
    }
    Ok(())
}

/// Saves the final networks if asked (also as `.safetensors`), completes
/// the CSV and drops the checkpoint.
fn finish(
    cfg: &RunConfig,
    agent: &mut dyn Learner,
    venv: &VecNormalize,
    tracker: Tracker,
    ckpt: &Checkpointer,
    step: u64,
) -> Result<Summary, RunError> {
    if let Some(path) = &cfg.warm_start.save_networks {
        let evaluation = tracker.last_evaluation();
        networks::save(
            agent,
            path,
            &networks::metadata(cfg, venv, step, evaluation),
        )?;
    }
    let summary = tracker.finish(step)?;
    ckpt.finish()?;
    Ok(summary)
}
