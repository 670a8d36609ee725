//! The Gymnasium bridge (`hirl::env::gym`) on classic and MuJoCo envs:
//! CartPole-v1 through the bridge equals the crate's native CartPole-v1 and
//! the golden trajectories bit for bit; `gym:Hopper-v5` equals the MuJoCo
//! golden file (tests/data/bridge/hopper_v5.public.jsonl); determinism,
//! checkpoint RNG round trip, named errors for crashes, kills, Python
//! exceptions and bad kwargs.
//!
//! Without the bridge's Python the tests are listed as ignored (needs
//! scripts/setup-python-envs.sh; see tests/setup_skips.rs); with
//! `HIRL_REQUIRE_SETUP=1` they run and fail.

mod bridge_common;
mod common;

use bridge_common::need_python;
use common::Json;
use hirl::env::gym::{GymConfig, GymEnv};
use hirl::env::{make, Action, Env, EnvError, VecActions, VecEnv};
use serde_json::json;

fn f32s(v: Option<&Json>) -> Vec<f32> {
    v.and_then(Json::f64s)
        .expect("float array")
        .into_iter()
        .map(|x| x as f32)
        .collect()
}

/// Replays every episode of a golden file on `env`, demanding bit-exact
/// observations, rewards and flags (floats parsed correctly rounded by
/// `tests/common`). Returns the steps checked.
fn replay_golden(env: &mut dyn Env, path: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut steps_checked = 0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let ep = common::parse(line).expect("json line");
        let seed = ep.get("seed").and_then(Json::u64).expect("seed");
        let obs = env.reset(Some(seed)).expect("reset");
        assert_eq!(
            obs,
            f32s(ep.get("initial_obs")),
            "{path} seed {seed}: initial obs"
        );
        for (t, st) in ep
            .get("steps")
            .and_then(Json::arr)
            .expect("steps")
            .iter()
            .enumerate()
        {
            let a = st.get("action").expect("action");
            let cont: Vec<f32>;
            let act = if a.is_int() {
                Action::Discrete(a.u64().expect("action") as usize)
            } else {
                cont = f32s(Some(a));
                Action::Continuous(&cont)
            };
            let out = env.step(act).expect("step");
            let ctx = format!("{path} seed {seed} step {}", t + 1);
            assert_eq!(out.obs, f32s(st.get("obs")), "{ctx}: obs");
            let want = st.get("reward").and_then(Json::f64).expect("reward");
            assert_eq!(
                out.reward.to_bits(),
                want.to_bits(),
                "{ctx}: reward {} vs {want}",
                out.reward
            );
            assert_eq!(
                Some(out.terminated),
                st.get("terminated").and_then(Json::bool),
                "{ctx}"
            );
            assert_eq!(
                Some(out.truncated),
                st.get("truncated").and_then(Json::bool),
                "{ctx}"
            );
            steps_checked += 1;
        }
    }
    steps_checked
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn cartpole_through_the_bridge_matches_golden_and_native_bit_for_bit() {
    if !need_python("cartpole golden") {
        return;
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/golden/cartpole_v1.public.jsonl"
    );
    let mut bridged = GymEnv::new("CartPole-v1", None).unwrap();
    assert_eq!(bridged.id(), "gym:CartPole-v1");
    let mut native = make("CartPole-v1").unwrap();
    assert_eq!(bridged.observation_space(), native.observation_space());
    assert_eq!(bridged.action_space(), native.action_space());
    assert_eq!(bridged.max_episode_steps(), Some(500));
    let n = replay_golden(&mut bridged, path);
    let m = replay_golden(native.as_mut(), path);
    assert_eq!(n, m);
    assert!(n > 100, "only {n} steps checked");
    // Beyond the golden file: both envs side by side on fresh seeds.
    for seed in [5u64, 77, 1234] {
        let a = bridged.reset(Some(seed)).unwrap();
        let b = native.reset(Some(seed)).unwrap();
        assert_eq!(a, b);
        let mut t = 0usize;
        loop {
            let act = Action::Discrete((t * 7 + seed as usize) % 3 % 2);
            let x = bridged.step(act).unwrap();
            let y = native.step(act).unwrap();
            assert_eq!(x, y, "seed {seed} step {t}");
            t += 1;
            if x.done() {
                break;
            }
        }
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn hopper_v5_through_the_bridge_matches_mujoco_golden() {
    if !need_python("hopper golden") {
        return;
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bridge/hopper_v5.public.jsonl"
    );
    let mut env = GymEnv::new("Hopper-v5", None).unwrap();
    assert_eq!(env.observation_space().dim(), 11);
    assert_eq!(env.action_space().dim(), 3);
    let n = replay_golden(&mut env, path);
    assert!(n > 100, "only {n} steps checked");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn vec_env_on_the_bridge_equals_native_vec_env_with_autoreset() {
    if !need_python("vec cartpole") {
        return;
    }
    let mut bridged = GymConfig::new("CartPole-v1", None)
        .unwrap()
        .name_as("CartPole-v1")
        .make_vec(3)
        .unwrap();
    let mut native = VecEnv::make("CartPole-v1", 3).unwrap();
    assert!(bridged.is_bridged());
    assert_eq!(
        bridged.reset(Some(9)).unwrap(),
        native.reset(Some(9)).unwrap()
    );
    let mut ended = 0;
    for t in 0..400usize {
        let acts: Vec<usize> = (0..3).map(|i| (t * (i + 3) / 5) % 2).collect();
        let x = bridged.step(VecActions::Discrete(&acts)).unwrap();
        let y = native.step(VecActions::Discrete(&acts)).unwrap();
        assert_eq!(x, y, "step {t}");
        ended += x.episodes.len();
    }
    assert!(ended > 3, "autoreset was not exercised ({ended} episodes)");
    assert_eq!(bridged.episodes_done(), native.episodes_done());
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn same_seed_same_trajectory_across_two_workers() {
    if !need_python("determinism") {
        return;
    }
    let run = || {
        let mut v = GymConfig::new("LunarLander-v3", None)
            .unwrap()
            .make_vec(2)
            .unwrap();
        let mut all = v.reset(Some(42)).unwrap();
        for t in 0..300usize {
            let acts = [t % 4, (t / 3) % 4];
            let s = v.step(VecActions::Discrete(&acts)).unwrap();
            all.extend_from_slice(&s.obs);
            all.extend(s.rewards.iter().map(|&r| r as f32));
        }
        all
    };
    assert_eq!(run(), run());
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn rng_state_round_trips_and_resumes_exactly() {
    if !need_python("rng round trip") {
        return;
    }
    let mut env = GymEnv::new("LunarLander-v3", None).unwrap();
    assert_eq!(env.rng_state().unwrap(), None, "never reset: no RNG yet");
    env.reset(Some(3)).unwrap();
    let saved = env.rng_state().unwrap().expect("seeded");
    let a = env.reset(None).unwrap();
    let mut other = GymEnv::new("LunarLander-v3", None).unwrap();
    other.set_rng_state(Some(saved.clone())).unwrap();
    assert_eq!(other.rng_state().unwrap(), Some(saved));
    let b = other.reset(None).unwrap();
    assert_eq!(a, b, "same RNG, same reset(None)");
    for t in 0..50 {
        let x = env.step(Action::Discrete(t % 4)).unwrap();
        let y = other.step(Action::Discrete(t % 4)).unwrap();
        assert_eq!(x, y);
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn vec_env_checkpoint_restores_bridged_copies_exactly() {
    use hirl::checkpoint::Archive;
    if !need_python("vec checkpoint") {
        return;
    }
    let cfg = GymConfig::new("LunarLander-v3", None).unwrap();
    let mut a = cfg.make_vec(2).unwrap();
    a.reset(Some(11)).unwrap();
    for t in 0..150usize {
        a.step(VecActions::Discrete(&[t % 4, (t + 1) % 4])).unwrap();
    }
    let blob = Archive::save(&mut a).expect("save");
    let mut b = cfg.make_vec(2).unwrap();
    Archive::load(&mut b, &blob).expect("load");
    for t in 0..200usize {
        let acts = [(t * 3) % 4, (t + 2) % 4];
        let x = a.step(VecActions::Discrete(&acts)).unwrap();
        let y = b.step(VecActions::Discrete(&acts)).unwrap();
        assert_eq!(x, y, "step {t} after restore");
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn order_rules_and_action_checks_are_enforced() {
    if !need_python("order rules") {
        return;
    }
    let mut env = GymEnv::new("CartPole-v1", None).unwrap();
    assert!(matches!(
        env.step(Action::Discrete(0)),
        Err(EnvError::ResetNeeded { .. })
    ));
    env.reset(Some(0)).unwrap();
    assert!(matches!(
        env.step(Action::Discrete(2)),
        Err(EnvError::ActionOutOfRange { n: 2, .. })
    ));
    assert!(matches!(
        env.step(Action::Continuous(&[0.0])),
        Err(EnvError::ActionKind { .. })
    ));
    loop {
        if env.step(Action::Discrete(1)).unwrap().done() {
            break;
        }
    }
    assert!(matches!(
        env.step(Action::Discrete(1)),
        Err(EnvError::EpisodeEnded {
            terminated: true,
            ..
        })
    ));
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn crashed_worker_is_a_named_error_not_a_hang() {
    if !need_python("crash") {
        return;
    }
    let mut env = GymEnv::new("CartPole-v1", None).unwrap();
    env.reset(Some(0)).unwrap();
    env.debug_crash_worker();
    let e = env.step(Action::Discrete(0)).unwrap_err();
    assert!(matches!(e, EnvError::GymWorkerDied { .. }), "{e}");
    assert!(e.to_string().contains("exit status: 3"), "{e}");
    // Later calls fail fast with the same error.
    let e = env.reset(Some(0)).unwrap_err();
    assert!(matches!(e, EnvError::GymWorkerDied { .. }), "{e}");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn killed_worker_is_a_named_error_not_a_hang() {
    if !need_python("kill") {
        return;
    }
    let mut v = GymConfig::new("CartPole-v1", None)
        .unwrap()
        .make_vec(2)
        .unwrap();
    v.reset(Some(0)).unwrap();
    let pid = v.worker_pids()[0];
    // SAFETY: kill(2) on our own child process.
    unsafe {
        libc::kill(pid as i32, libc::SIGKILL);
    }
    let e = v.step(VecActions::Discrete(&[0, 1])).unwrap_err();
    assert!(matches!(e, EnvError::GymWorkerDied { .. }), "{e}");
    assert!(e.to_string().contains("signal: 9"), "{e}");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn python_exception_is_a_named_error() {
    if !need_python("python exception") {
        return;
    }
    // Blackjack-v1 observes a Tuple space, which the bridge does not carry:
    // the worker raises TypeError while describing it.
    let e = GymEnv::new("Blackjack-v1", None).unwrap_err();
    match &e {
        EnvError::GymPython {
            exception, phase, ..
        } => {
            assert_eq!(phase, "init", "{e}");
            assert_eq!(exception, "TypeError", "{e}");
        }
        other => panic!("expected GymPython, got {other}"),
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn invalid_kwargs_and_ids_are_typed_errors_up_front() {
    // Not a JSON object: no Python needed.
    assert!(matches!(
        GymConfig::new("CartPole-v1", Some(&json!([1, 2]))),
        Err(EnvError::GymInvalidKwargs { .. })
    ));
    assert!(matches!(
        GymConfig::with_kwargs_str("CartPole-v1", "{not json"),
        Err(EnvError::GymInvalidKwargs { .. })
    ));
    if !need_python("invalid kwargs") {
        return;
    }
    let cfg = GymConfig::new("CartPole-v1", Some(&json!({"no_such_argument": 1}))).unwrap();
    let e = cfg.check().unwrap_err();
    assert!(matches!(e, EnvError::GymInvalidKwargs { .. }), "{e}");
    let e = GymConfig::new("NoSuchEnv-v9", None)
        .unwrap()
        .check()
        .unwrap_err();
    assert!(matches!(e, EnvError::GymUnknownId { .. }), "{e}");
    let e = GymConfig::new("LunarLander-v3", Some(&json!({"gravity": 3.0})))
        .unwrap()
        .check()
        .unwrap_err();
    assert!(matches!(e, EnvError::GymInvalidKwargs { .. }), "{e}");
}

#[test]
fn missing_python_names_the_setup_script() {
    // A bridge pointed at a missing interpreter: no Python needed.
    let e = GymConfig::new("CartPole-v1", None)
        .unwrap()
        .python("/nonexistent/python3")
        .make()
        .unwrap_err();
    assert!(matches!(e, EnvError::PythonNotFound { .. }), "{e}");
    assert!(
        e.to_string().contains("scripts/setup-python-envs.sh"),
        "{e}"
    );
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn dropping_the_env_ends_its_worker() {
    if !need_python("drop") {
        return;
    }
    let mut v = GymConfig::new("CartPole-v1", None)
        .unwrap()
        .make_vec(2)
        .unwrap();
    v.reset(Some(0)).unwrap();
    let pid = v.worker_pids()[0] as i32;
    drop(v);
    // SAFETY: signal 0 only probes whether the process exists.
    let alive = unsafe { libc::kill(pid, 0) } == 0;
    assert!(!alive, "worker {pid} still running after drop");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn discrete_observations_cross_as_one_value() {
    if !need_python("discrete obs") {
        return;
    }
    let mut env = GymEnv::new("FrozenLake-v1", Some(&json!({"is_slippery": false}))).unwrap();
    assert_eq!(
        env.observation_space(),
        &hirl::env::Space::Discrete { n: 16 }
    );
    assert_eq!(env.reset(Some(0)).unwrap(), vec![0.0]);
    // Right, right, down: state 0 -> 1 -> 2 -> 6.
    let mut last = Vec::new();
    for a in [2, 2, 1] {
        last = env.step(Action::Discrete(a)).unwrap().obs;
    }
    assert_eq!(last, vec![6.0]);
}

#[test]
fn registry_ids_resolve_to_bridge_configs() {
    // No Python needed: resolution only builds configs.
    let c = GymConfig::for_id("gym:Hopper-v5", Some(&json!({"reset_noise_scale": 0.0})))
        .unwrap()
        .expect("gym id");
    assert_eq!((c.gym_id(), c.name()), ("Hopper-v5", "gym:Hopper-v5"));
    assert_eq!(c.kwargs()["reset_noise_scale"], json!(0.0));
    let c = GymConfig::for_id(
        "LunarLanderContinuous-v3",
        Some(&json!({"enable_wind": true})),
    )
    .unwrap()
    .expect("paper id");
    assert_eq!(c.gym_id(), "LunarLander-v3");
    assert_eq!(c.kwargs()["continuous"], json!(true));
    assert_eq!(c.kwargs()["enable_wind"], json!(true));
    assert!(GymConfig::for_id("CartPole-v1", None).unwrap().is_none());
    assert!(matches!(
        GymConfig::for_id("MetaDrive-XTSC", Some(&json!("x"))),
        Err(EnvError::GymInvalidKwargs { .. })
    ));
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn vec_env_make_routes_gym_ids_to_the_bridge() {
    if !need_python("VecEnv::make gym:") {
        return;
    }
    let mut v = VecEnv::make("gym:CartPole-v1", 2).unwrap();
    assert!(v.is_bridged());
    assert_eq!(v.id(), "gym:CartPole-v1");
    let mut n = VecEnv::make("CartPole-v1", 2).unwrap();
    assert!(!n.is_bridged());
    assert_eq!(v.reset(Some(4)).unwrap(), n.reset(Some(4)).unwrap());
}
