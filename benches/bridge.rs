//! `cargo bench --bench bridge`: environment steps per second through the
//! Gymnasium bridge (one copy, pinned to the caller's core and not) versus
//! the same loop in-process in Python, for CartPole-v1, LunarLander-v3,
//! Hopper-v5, MetaDrive-XTSC and ALE/Breakout-v5 (the training preset); plus
//! batched `VecEnv`s (8 CartPole copies in one worker, 4 MetaDrive copies in
//! four). Prints the median of 3 runs each.
//!
//! `HIRL_BENCH_ONLY=<substring>` runs only the matching envs;
//! `HIRL_BENCH_MAPS=1` instead times every paper MetaDrive map (one copy,
//! default pinning, 500 random steps). Needs the venv
//! of `scripts/setup-python-envs.sh` (or `HIRL_PYTHON`).

use std::time::Instant;

use hirl::env::gym::python::{python_available, python_path};
use hirl::env::gym::{paper_config, GymConfig, Pinning};
use hirl::env::{Action, Env, Space, VecActions};

const REPS: usize = 3;

struct Case {
    name: &'static str,
    /// Python expression making the env in-process.
    py_make: &'static str,
    steps: usize,
    config: fn() -> GymConfig,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "CartPole-v1",
            py_make: "gym.make('CartPole-v1')",
            steps: 30_000,
            config: || GymConfig::new("CartPole-v1", None).expect("config"),
        },
        Case {
            name: "LunarLander-v3",
            py_make: "gym.make('LunarLander-v3')",
            steps: 10_000,
            config: || paper_config("LunarLander-v3").expect("config"),
        },
        Case {
            name: "Hopper-v5",
            py_make: "gym.make('Hopper-v5')",
            steps: 10_000,
            config: || GymConfig::new("Hopper-v5", None).expect("config"),
        },
        Case {
            name: "MetaDrive-XTSC",
            py_make: "MetaDriveEnv(dict(map='XTSC', discrete_action=True, discrete_steering_dim=5, \
                      discrete_throttle_dim=5, traffic_density=0.5, num_scenarios=10, start_seed=0, \
                      accident_prob=0.1, horizon=3000, use_render=False, log_level=40))",
            steps: 400,
            config: || paper_config("MetaDrive-XTSC").expect("config"),
        },
        Case {
            name: "ALE/Breakout-v5",
            py_make: "AtariPre(gym.make('ALE/Breakout-v5', obs_type='grayscale'))",
            steps: 3_000,
            config: || paper_config("ALE/Breakout-v5").expect("config"),
        },
    ]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A small LCG for actions (the bench does not need Gymnasium's sampler).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }
    fn unit(&mut self) -> f32 {
        (self.next() % 2001) as f32 / 1000.0 - 1.0
    }
}

/// Steps/s of one bridged copy; run on a fresh thread so pinning does not
/// leak into the next measurement.
fn bridge_sps(case: &Case, pin: Pinning) -> f64 {
    bridge_sps_cfg((case.config)().pinning(pin), case.steps)
}

/// [`bridge_sps`] for a given config.
fn bridge_sps_cfg(cfg: GymConfig, steps: usize) -> f64 {
    std::thread::spawn(move || {
        let mut env = cfg.make().expect("make");
        let mut rng = Lcg(7);
        let space = env.action_space().clone();
        let mut act = vec![0.0f32; space.dim()];
        env.reset(Some(0)).expect("reset");
        let t0 = Instant::now();
        for _ in 0..steps {
            let a = match &space {
                Space::Discrete { n } => Action::Discrete(rng.next() as usize % n),
                Space::Box { .. } => {
                    act.iter_mut().for_each(|v| *v = rng.unit());
                    Action::Continuous(&act)
                }
            };
            if env.step(a).expect("step").done() {
                env.reset(None).expect("reset");
            }
        }
        steps as f64 / t0.elapsed().as_secs_f64()
    })
    .join()
    .expect("bench thread")
}

/// Steps/s (env steps, all copies) of an `n`-copy VecEnv: one message per
/// step per worker (CartPole: one worker for all; MetaDrive: one per copy).
fn vec_sps(cfg: GymConfig, n: usize, rounds: usize, pin: Pinning) -> f64 {
    std::thread::spawn(move || {
        let mut v = cfg.pinning(pin).make_vec(n).expect("make");
        v.reset(Some(0)).expect("reset");
        let k = v.action_space().n().expect("discrete");
        let mut rng = Lcg(3);
        let t0 = Instant::now();
        for _ in 0..rounds {
            let a: Vec<usize> = (0..n).map(|_| rng.next() as usize % k).collect();
            v.step(VecActions::Discrete(&a)).expect("step");
        }
        (rounds * n) as f64 / t0.elapsed().as_secs_f64()
    })
    .join()
    .expect("bench thread")
}

const PY_PRELUDE: &str = r#"
import sys, time, numpy as np, gymnasium as gym
import ale_py, cv2
gym.register_envs(ale_py)
try:
    from metadrive.envs.metadrive_env import MetaDriveEnv
except ImportError:
    pass
class AtariPre(gym.Wrapper):
    # the bridge's Atari work per step: resize + stack + sign
    def __init__(self, env):
        super().__init__(env); self.frames = []
    def reset(self, **kw):
        o, i = self.env.reset(**kw)
        f = cv2.resize(o, (84, 84), interpolation=cv2.INTER_AREA); self.frames = [f] * 4
        return np.stack(self.frames), i
    def step(self, a):
        o, r, te, tr, i = self.env.step(a)
        self.frames = self.frames[1:] + [cv2.resize(o, (84, 84), interpolation=cv2.INTER_AREA)]
        return np.stack(self.frames), float(np.sign(r)), te, tr, i
"#;

/// Steps/s of the same loop in-process in Python (median of `REPS`, one process).
fn python_sps(case: &Case) -> f64 {
    let script = format!(
        "{PY_PRELUDE}\nenv = {make}\nrng = np.random.default_rng(7)\nout = []\n\
         for rep in range({REPS}):\n    env.reset(seed=0)\n    t0 = time.perf_counter()\n\
         \x20   for _ in range({steps}):\n        a = env.action_space.sample()\n\
         \x20       o, r, te, tr, _ = env.step(a)\n        if te or tr:\n            env.reset()\n\
         \x20   out.append({steps} / (time.perf_counter() - t0))\n\
         print(sorted(out)[len(out) // 2])\nenv.close()\n",
        make = case.py_make,
        steps = case.steps,
    );
    let out = std::process::Command::new(python_path())
        .arg("-c")
        .arg(&script)
        .output()
        .expect("python");
    if !out.status.success() {
        eprintln!(
            "python bench failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return f64::NAN;
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .and_then(|l| l.trim().parse().ok())
        .unwrap_or(f64::NAN)
}

fn main() {
    if !python_available() {
        eprintln!(
            "bridge bench skipped: no Python at {} (run scripts/setup-python-envs.sh)",
            python_path().display()
        );
        return;
    }
    if std::env::var("HIRL_BENCH_MAPS").as_deref() == Ok("1") {
        for (map, _) in hirl::env::gym::paper::METADRIVE_MAPS {
            let id = format!("MetaDrive-{map}");
            let cfg = paper_config(&id).expect("config");
            let sps = bridge_sps_cfg(cfg, 500);
            println!("{id:<22} {sps:>8.0} steps/s");
        }
        return;
    }
    let only = std::env::var("HIRL_BENCH_ONLY").ok();
    println!(
        "{:<18} {:>14} {:>14} {:>14}",
        "env (steps/s)", "bridge pinned", "bridge free", "python"
    );
    for case in cases() {
        if only.as_deref().is_some_and(|o| !case.name.contains(o)) {
            continue;
        }
        let free = median((0..REPS).map(|_| bridge_sps(&case, Pinning::Off)).collect());
        let pinned = median(
            (0..REPS)
                .map(|_| bridge_sps(&case, Pinning::CurrentCore))
                .collect(),
        );
        let py = python_sps(&case);
        println!(
            "{:<18} {:>14.0} {:>14.0} {:>14.0}",
            case.name, pinned, free, py
        );
    }
    type VecCase = (&'static str, fn() -> GymConfig, usize, usize);
    let vecs: [VecCase; 2] = [
        (
            "CartPole-v1 x8",
            || GymConfig::new("CartPole-v1", None).expect("config"),
            8,
            10_000,
        ),
        (
            "MetaDrive-XTSC x4",
            || paper_config("MetaDrive-XTSC").expect("config"),
            4,
            100,
        ),
    ];
    for (name, cfg, n, rounds) in vecs {
        if only.as_deref().is_some_and(|o| !name.contains(o)) {
            continue;
        }
        let free = median(
            (0..REPS)
                .map(|_| vec_sps(cfg(), n, rounds, Pinning::Off))
                .collect(),
        );
        let pinned = median(
            (0..REPS)
                .map(|_| vec_sps(cfg(), n, rounds, Pinning::CurrentCore))
                .collect(),
        );
        println!("{name:<18} {pinned:>14.0} {free:>14.0} {:>14}", "-");
    }
}
