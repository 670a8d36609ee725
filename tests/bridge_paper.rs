//! The paper's Python-simulated environments through the bridge
//! (`hirl::env::gym::paper`): LunarLander-v3 (discrete and continuous)
//! equals a direct Python replay bit for bit; the Atari preset's
//! evaluation variant without no-ops/FIRE equals Gymnasium's own
//! `AtariPreprocessing` + `FrameStackObservation`; a MetaDrive map, an Atari
//! game and CarRacing make, reset and step with the documented spaces;
//! MetaDrive is deterministic across two workers.
//!
//! Without the bridge's Python the tests are listed as ignored (needs
//! scripts/setup-python-envs.sh; see tests/setup_skips.rs); with
//! `HIRL_REQUIRE_SETUP=1` they run and fail.

mod bridge_common;
mod pixels_common;

use bridge_common::{need_python, parse_replay, run_python};
use hirl::env::gym::{paper_config, paper_envs, GymEnv};
use hirl::env::{Action, Env, Space, VecActions};
use pixels_common::train_csv;
use serde_json::json;

/// The Python side of a replay: `make` is a Python expression building the
/// env; actions are given per step; prints one line per step.
fn python_replay(make: &str, seed: u64, actions: &str, u8_obs: bool) -> String {
    let dtype = if u8_obs { "np.uint8" } else { "np.float32" };
    run_python(&format!(
        r#"
import struct, numpy as np, gymnasium as gym, ale_py
gym.register_envs(ale_py)
env = {make}
obs, _ = env.reset(seed={seed})
print(np.ascontiguousarray(obs, dtype={dtype}).tobytes().hex(), "0", 0, 0)
for a in {actions}:
    if isinstance(a, list):
        a = np.array(a, dtype=np.float32)
    obs, r, te, tr, _ = env.step(a)
    bits = struct.unpack("<Q", struct.pack("<d", float(r)))[0]
    print(np.ascontiguousarray(obs, dtype={dtype}).tobytes().hex(), "%x" % bits, int(te), int(tr))
    if te or tr:
        break
"#
    ))
}

fn compare(env: &mut GymEnv, seed: u64, actions: &[Action<'_>], want: &str, u8_obs: bool) {
    let want = parse_replay(want, u8_obs);
    let obs = env.reset(Some(seed)).unwrap();
    assert_eq!(obs, want[0].0, "reset obs");
    for (t, (a, w)) in actions.iter().zip(&want[1..]).enumerate() {
        let s = env.step(*a).unwrap();
        assert_eq!(s.obs, w.0, "step {}: obs", t + 1);
        assert_eq!(
            s.reward.to_bits(),
            w.1,
            "step {}: reward {}",
            t + 1,
            s.reward
        );
        assert_eq!((s.terminated, s.truncated), (w.2, w.3), "step {}", t + 1);
        if s.done() {
            assert_eq!(t + 2, want.len(), "episode length");
            return;
        }
    }
    assert_eq!(actions.len() + 1, want.len());
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn lunar_lander_equals_direct_python_replay() {
    if !need_python("lunar lander replay") {
        return;
    }
    let acts: Vec<usize> = (0..400).map(|t| (t * 7 / 3) % 4).collect();
    let want = python_replay(
        "gym.make('LunarLander-v3')",
        17,
        &format!("{acts:?}"),
        false,
    );
    let mut env = paper_config("LunarLander-v3").unwrap().make().unwrap();
    assert_eq!(env.id(), "LunarLander-v3");
    assert_eq!(env.action_space(), &Space::Discrete { n: 4 });
    assert_eq!(env.max_episode_steps(), Some(1000));
    let a: Vec<Action<'_>> = acts.iter().map(|&a| Action::Discrete(a)).collect();
    compare(&mut env, 17, &a, &want, false);

    let cont: Vec<[f32; 2]> = (0..300)
        .map(|t| [((t % 9) as f32 - 4.0) / 4.0, ((t % 5) as f32 - 2.0) / 2.0])
        .collect();
    let py_acts: Vec<Vec<f64>> = cont
        .iter()
        .map(|a| vec![a[0] as f64, a[1] as f64])
        .collect();
    let want = python_replay(
        "gym.make('LunarLander-v3', continuous=True)",
        5,
        &format!("{py_acts:?}"),
        false,
    );
    let mut env = paper_config("LunarLanderContinuous-v3")
        .unwrap()
        .make()
        .unwrap();
    assert_eq!(env.action_space().dim(), 2);
    let a: Vec<Action<'_>> = cont.iter().map(|a| Action::Continuous(a)).collect();
    compare(&mut env, 5, &a, &want, false);
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn atari_preset_equals_gymnasium_wrappers_where_they_coincide() {
    if !need_python("atari wrappers") {
        return;
    }
    // Evaluation variant, no no-ops, no FIRE: then XuanCe's preprocessing is
    // exactly Gymnasium's AtariPreprocessing (frame_skip=1 on an ALE env that
    // skips 4 itself, so no max-pooling; grayscale; INTER_AREA to 84x84) and
    // FrameStackObservation(4) (padding by the reset frame).
    let acts: Vec<usize> = (0..300).map(|t| (t / 4) % 4).collect();
    let want = python_replay(
        "gym.wrappers.FrameStackObservation(gym.wrappers.AtariPreprocessing(\
         gym.make('ALE/Breakout-v5', frameskip=4, repeat_action_probability=0.25), noop_max=0, \
         frame_skip=1, screen_size=84, terminal_on_life_loss=False, grayscale_obs=True), 4)",
        3,
        &format!("{acts:?}"),
        true,
    );
    let mut env = paper_config("ALE/Breakout-v5")
        .unwrap()
        .evaluation(true)
        .option("noop_max", json!(0))
        .option("fire", json!(false))
        .make()
        .unwrap();
    assert_eq!(env.observation_shape(), vec![4, 84, 84]);
    assert!(env.observation_is_u8());
    let a: Vec<Action<'_>> = acts.iter().map(|&a| Action::Discrete(a)).collect();
    compare(&mut env, 3, &a, &want, true);
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn atari_training_variant_clips_rewards_and_ends_at_life_loss() {
    if !need_python("atari training") {
        return;
    }
    let mut env = paper_config("ALE/Breakout-v5").unwrap().make().unwrap();
    assert_eq!(env.action_space(), &Space::Discrete { n: 4 });
    assert_eq!(env.observation_space().dim(), 4 * 84 * 84);
    assert!(
        env.rng_state().is_err(),
        "ALE keeps its own RNG: no checkpoints"
    );
    let obs = env.reset(Some(1)).unwrap();
    assert!(obs.iter().all(|&v| (0.0..=255.0).contains(&v)));
    let mut t = 0;
    let ended = loop {
        let s = env.step(Action::Discrete(t % 4)).unwrap();
        assert!(
            [-1.0, 0.0, 1.0].contains(&s.reward),
            "clipped reward {}",
            s.reward
        );
        t += 1;
        if s.done() {
            break s;
        }
        assert!(t < 5000, "no life lost in 5000 steps");
    };
    assert!(ended.terminated);
    // After a life loss the next reset continues the same game (episodic life).
    env.reset(None).unwrap();
    env.step(Action::Discrete(1)).unwrap();
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn metadrive_map_makes_resets_steps_and_is_deterministic() {
    if !need_python("metadrive") {
        return;
    }
    let run = || {
        let mut v = paper_config("MetaDrive-XTSC").unwrap().make_vec(2).unwrap();
        assert_eq!(v.observation_space().dim(), 259);
        assert_eq!(v.action_space(), &Space::Discrete { n: 25 });
        assert_eq!(v.max_episode_steps(), Some(3000));
        assert_eq!(v.worker_pids().len(), 2, "one MetaDrive per process");
        let mut all = v.reset(Some(7)).unwrap();
        for t in 0..60usize {
            let s = v
                .step(VecActions::Discrete(&[(t * 3) % 25, (t * 7) % 25]))
                .unwrap();
            all.extend_from_slice(&s.obs);
            all.extend(s.rewards.iter().map(|&r| r as f32));
        }
        all
    };
    let a = run();
    assert_eq!(a, run(), "same seed, same MetaDrive trajectories");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn car_racing_is_discrete_with_uint8_images() {
    if !need_python("car racing") {
        return;
    }
    let mut env = paper_config("CarRacing-v3").unwrap().make().unwrap();
    assert_eq!(env.action_space(), &Space::Discrete { n: 5 });
    assert_eq!(env.observation_shape(), vec![96, 96, 3]);
    assert!(env.observation_is_u8());
    env.reset(Some(0)).unwrap();
    for _ in 0..5 {
        env.step(Action::Discrete(3)).unwrap();
    }
}

/// XuanCe's CarRacing settings, byte-stored frames and raw-pixel concepts,
/// end to end on Gymnasium's task; a short budget (its settings for speed
/// only: learning and K-means start after 100 steps, one evaluation
/// episode at 0 and at 300 steps).
#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn car_racing_trains_hi_dqn_from_pixels() {
    if !need_python("car racing hi-dqn") {
        return;
    }
    pixels_common::car_racing_hi_dqn_trains("CarRacing-v3");
}

/// The paper's Atari PPO settings (the ALE/* task preset: AC_CNN_Atari, 8
/// envs, horizon 128) and raw-frame concepts, end to end on ALE's Amidar; a
/// short budget (two rollouts, one epoch each, K-means after the first
/// rollout, one whole-game evaluation episode at 0 and at the end). ALE
/// has no checkpoints: periodic ones (as `hirl reproduce` asks for) are
/// dropped with a note instead of failing the run.
#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn amidar_trains_hi_ppo_from_pixels() {
    if !need_python("amidar hi-ppo") {
        return;
    }
    let (header, rows) = train_csv(
        "amidar",
        &[
            "--env",
            "ALE/Amidar-v5",
            "--algo",
            "hi-ppo",
            "--steps",
            "2048",
            "--seed",
            "1",
            "--eval-every",
            "2048",
            "--eval-episodes",
            "1",
            "--checkpoint-every",
            "1024",
            "--set",
            "concept_warmup=1024",
            "--set",
            "n_epochs=1",
        ],
    );
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let last = rows.last().unwrap();
    assert_eq!(last[col("step")], "2048");
    let ret: f64 = last[col("eval_return_mean")].parse().unwrap();
    let loss: f64 = last[col("policy_loss")].parse().unwrap();
    assert!(
        ret.is_finite() && ret >= 0.0 && loss.is_finite(),
        "{last:?}"
    );
    // 2 rollouts x 4 minibatches: beta = 0.05 t / 2450 after t updates.
    let beta: f64 = last[col("beta")].parse().unwrap();
    assert!(
        beta > 0.0 && beta < 0.05 * 8.0 / 2450.0 + 1e-9,
        "beta {beta}"
    );
}

#[test]
fn metadata_table_lists_every_paper_id() {
    let ids: Vec<&str> = paper_envs().iter().map(|e| e.id).collect();
    assert_eq!(ids.len(), 19);
    for id in [
        "MetaDrive-SrOYCtryS",
        "ALE/Zaxxon-v5",
        "LunarLanderContinuous-v3",
    ] {
        assert!(ids.contains(&id), "{id}");
    }
    assert!(paper_config("MetaDrive-Nope").is_err());
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn metadrive_checkpoint_restores_exactly() {
    use hirl::checkpoint::Archive;
    if !need_python("metadrive checkpoint") {
        return;
    }
    let cfg = paper_config("MetaDrive-TOrSX").unwrap();
    let mut a = cfg.make_vec(1).unwrap();
    a.reset(Some(2)).unwrap();
    for t in 0..40usize {
        a.step(VecActions::Discrete(&[(t * 11) % 25])).unwrap();
    }
    let blob = Archive::save(&mut a).expect("save");
    let mut b = cfg.make_vec(1).unwrap();
    Archive::load(&mut b, &blob).expect("load");
    for t in 0..40usize {
        let acts = [(t * 5 + 3) % 25];
        let x = a.step(VecActions::Discrete(&acts)).unwrap();
        let y = b.step(VecActions::Discrete(&acts)).unwrap();
        assert_eq!(x, y, "step {t} after restore");
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn bipedal_walker_equals_direct_python_replay() {
    if !need_python("bipedal walker replay") {
        return;
    }
    let cont: Vec<[f32; 4]> = (0..250)
        .map(|t| {
            let f = |k: usize| (((t * (k + 3)) % 11) as f32 - 5.0) / 5.0;
            [f(0), f(1), f(2), f(3)]
        })
        .collect();
    let py: Vec<Vec<f64>> = cont
        .iter()
        .map(|a| a.iter().map(|&v| f64::from(v)).collect())
        .collect();
    let want = python_replay(
        "gym.make('BipedalWalker-v3')",
        21,
        &format!("{py:?}"),
        false,
    );
    let mut env = paper_config("BipedalWalker-v3").unwrap().make().unwrap();
    assert_eq!(env.observation_space().dim(), 24);
    assert_eq!(env.max_episode_steps(), Some(1600));
    let a: Vec<Action<'_>> = cont.iter().map(|a| Action::Continuous(a)).collect();
    compare(&mut env, 21, &a, &want, false);
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn one_killed_metadrive_worker_fails_the_batch_cleanly() {
    use hirl::env::EnvError;
    if !need_python("metadrive kill") {
        return;
    }
    let mut v = paper_config("MetaDrive-XTOC").unwrap().make_vec(2).unwrap();
    v.reset(Some(0)).unwrap();
    let pids = v.worker_pids();
    // SAFETY: kill(2) on our own child process.
    unsafe {
        libc::kill(pids[1] as i32, libc::SIGKILL);
    }
    let e = v.step(VecActions::Discrete(&[0, 0])).unwrap_err();
    assert!(matches!(e, EnvError::GymWorkerDied { .. }), "{e}");
    // The surviving worker's reply was read: the next call reports the dead
    // worker again, not a protocol error on the live one.
    let e = v.reset(Some(0)).unwrap_err();
    assert!(
        matches!(&e, EnvError::GymWorkerDied { detail, .. } if !detail.contains("protocol")),
        "{e}"
    );
}
