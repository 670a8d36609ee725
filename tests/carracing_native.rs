//! The native CarRacing (`CarRacing-box2d`, Box2D 2.3.1 through wrapped2d)
//! against Gymnasium 1.4.0's CarRacing-v3 (pybox2d 2.3.10), under the same
//! action sequences (`tests/python/carracing_rollout.py`): the car's state
//! step by step, tiles, rewards, termination and frames.
//!
//! Built only with `--features box2d` (`scripts/setup-box2d.sh`); the
//! Gymnasium half is listed as ignored without the Python-envs venv, failing
//! under `HIRL_REQUIRE_SETUP=1`.
#![cfg(feature = "box2d")]

mod carracing_common;
mod pixels_common;
#[path = "python/mod.rs"]
mod python;

use carracing_common::{hex_value, Diff, MAX_FRAME_FAR, MAX_FRAME_MEAN, MAX_MEAN};
use hirl::env::car_racing::{CarRacing, CarState};
use hirl::env::{Action, Env};
use serde_json::Value;
use std::path::Path;

/// A scripted drive of `n` steps: full gas, then weaving with some gas,
/// braking, and a long turn that leaves the road.
fn continuous_actions(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| match i {
            0..=59 => [0.0, 1.0, 0.0],
            60..=119 => [((i as f32) * 0.2).sin() * 0.7, 0.4, 0.0],
            120..=149 => [0.3, 0.0, 0.6],
            150..=219 => [-0.9, 0.5, 0.0],
            _ => [
                ((i as f32) * 0.05).cos(),
                0.8,
                if i % 7 == 0 { 1.0 } else { 0.0 },
            ],
        })
        .collect()
}

/// The discrete counterpart: gas, steering both ways, brake, no-op.
fn discrete_actions(n: usize) -> Vec<usize> {
    const CYCLE: [usize; 12] = [3, 3, 3, 1, 1, 3, 0, 2, 2, 3, 4, 0];
    (0..n)
        .map(|i| {
            if i < 40 {
                3
            } else {
                CYCLE[(i / 3) % CYCLE.len()]
            }
        })
        .collect()
}

fn hexes(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(hex_value).collect()
}

/// One step of either side.
#[derive(Debug, Clone)]
struct Row {
    state: CarState,
    reward: f64,
    terminated: bool,
    frame: Option<Vec<u8>>,
}

fn row_of(v: &Value) -> Row {
    let p = hexes(&v["position"]);
    let vel = hexes(&v["velocity"]);
    let arr4 = |k: &str| -> [f64; 4] { hexes(&v[k]).try_into().expect("four wheels") };
    Row {
        state: CarState {
            position: [p[0] as f32, p[1] as f32],
            angle: hex_value(&v["angle"]) as f32,
            velocity: [vel[0] as f32, vel[1] as f32],
            angular_velocity: hex_value(&v["angular_velocity"]) as f32,
            wheel_omega: arr4("omega"),
            wheel_phase: arr4("phase"),
            steering: hex_value(&v["steering"]),
            tiles_visited: v["tiles_visited"].as_u64().expect("count") as usize,
            tiles: v["tiles"].as_u64().expect("count") as usize,
            score: hex_value(&v["score"]),
        },
        reward: v.get("reward").map_or(0.0, hex_value),
        terminated: v
            .get("terminated")
            .is_some_and(|t| t.as_bool() == Some(true)),
        frame: v.get("frame").map(|f| {
            let s = f.as_str().expect("hex bytes");
            (0..s.len() / 2)
                .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).expect("byte"))
                .collect()
        }),
    }
}

fn gymnasium_rollout(seed: u64, actions: &[Action<'_>], frames: &[usize]) -> Vec<Row> {
    let continuous = matches!(actions.first(), Some(Action::Continuous(_)));
    let acts: Vec<String> = actions
        .iter()
        .map(|a| match a {
            Action::Discrete(k) => k.to_string(),
            Action::Continuous(v) => v
                .iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(","),
        })
        .collect();
    let frames: Vec<String> = frames.iter().map(usize::to_string).collect();
    let args = [
        seed.to_string(),
        if continuous { "1" } else { "0" }.to_string(),
        frames.join(","),
        acts.join(";"),
    ];
    let args: Vec<&Path> = args.iter().map(Path::new).collect();
    python::run_checker("carracing_rollout.py", &args)
        .lines()
        .map(|l| row_of(&serde_json::from_str(l).expect("json line")))
        .collect()
}

fn native_rollout(seed: u64, actions: &[Action<'_>], frames: &[usize]) -> Vec<Row> {
    let continuous = matches!(actions.first(), Some(Action::Continuous(_)));
    let mut env = CarRacing::new(continuous);
    let mut obs = vec![0.0; 96 * 96 * 3];
    env.reset_into(Some(seed), &mut obs).expect("reset");
    let snap = |env: &CarRacing, step: usize, reward: f64, terminated: bool| Row {
        state: env.car_state().expect("state"),
        reward,
        terminated,
        frame: frames.contains(&step).then(|| env.frame().to_vec()),
    };
    let mut rows = vec![snap(&env, 0, 0.0, false)];
    for (i, &a) in actions.iter().enumerate() {
        let out = env.step_into(a, &mut obs).expect("step");
        rows.push(snap(&env, i + 1, out.reward, out.terminated));
        if out.terminated {
            break;
        }
    }
    rows
}

/// Largest |difference| of the hull position over the steps, and the first
/// step where any state value differs at all.
fn compare(native: &[Row], gym: &[Row]) -> (f64, Option<usize>) {
    let mut max_pos = 0.0f64;
    let mut first_diff = None;
    for (i, (n, g)) in native.iter().zip(gym).enumerate() {
        for k in 0..2 {
            max_pos = max_pos.max(f64::from((n.state.position[k] - g.state.position[k]).abs()));
        }
        if first_diff.is_none() && n.state != g.state {
            first_diff = Some(i);
        }
    }
    (max_pos, first_diff)
}

/// Runs both sides and asserts they are the same step for step, bit for
/// bit: the car's state, tiles, rewards and termination.
fn assert_same_episode(seed: u64, actions: &[Action<'_>]) -> usize {
    let gym = gymnasium_rollout(seed, actions, &[]);
    let native = native_rollout(seed, actions, &[]);
    let (max_pos, first) = compare(&native, &gym);
    eprintln!(
        "seed {seed}: {} steps, max |position difference| {max_pos:e}, first differing step {first:?}",
        gym.len() - 1
    );
    assert_eq!(native.len(), gym.len(), "seed {seed}: episode lengths");
    for (i, (n, g)) in native.iter().zip(&gym).enumerate() {
        assert_eq!(n.state, g.state, "seed {seed} step {i}: car state");
        assert_eq!(
            n.reward.to_bits(),
            g.reward.to_bits(),
            "seed {seed} step {i}: reward"
        );
        assert_eq!(
            n.terminated, g.terminated,
            "seed {seed} step {i}: termination"
        );
    }
    gym.len() - 1
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn continuous_drive_is_gymnasiums_bit_for_bit() {
    if !python::need_modules(
        "continuous_drive_is_gymnasiums_bit_for_bit",
        &["gymnasium", "Box2D"],
    ) {
        return;
    }
    let acts = continuous_actions(400);
    let actions: Vec<Action<'_>> = acts.iter().map(|a| Action::Continuous(a)).collect();
    for seed in [0, 1, 2, 36] {
        assert_same_episode(seed, &actions);
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn discrete_drive_is_gymnasiums_bit_for_bit() {
    if !python::need_modules(
        "discrete_drive_is_gymnasiums_bit_for_bit",
        &["gymnasium", "Box2D"],
    ) {
        return;
    }
    let actions: Vec<Action<'_>> = discrete_actions(400)
        .into_iter()
        .map(Action::Discrete)
        .collect();
    for seed in [3, 4, 5] {
        assert_same_episode(seed, &actions);
    }
}

/// Frames of the native env against Gymnasium's under the same drive
/// (the renderer's bounds of `tests/carracing_render.rs`, here end to end:
/// the native physics, tile colours and HUD feed the renderer).
#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn frames_follow_gymnasiums() {
    if !python::need_modules("frames_follow_gymnasiums", &["gymnasium", "Box2D"]) {
        return;
    }
    let acts = continuous_actions(300);
    let actions: Vec<Action<'_>> = acts.iter().map(|a| Action::Continuous(a)).collect();
    let steps = [0, 1, 10, 25, 50, 100, 150, 200, 250, 300];
    let mut all = Diff::default();
    for seed in [0, 1] {
        let gym = gymnasium_rollout(seed, &actions, &steps);
        let native = native_rollout(seed, &actions, &steps);
        for (n, g) in native.iter().zip(&gym) {
            let (Some(a), Some(b)) = (&n.frame, &g.frame) else {
                continue;
            };
            let mut d = Diff::default();
            d.add(a, b);
            all.add(a, b);
            eprintln!(
                "seed {seed}: frame mean {:.3} max {} >8 {:.4}",
                d.mean(),
                d.max,
                d.far()
            );
            assert!(
                d.mean() <= MAX_FRAME_MEAN && d.far() <= MAX_FRAME_FAR,
                "seed {seed}: {d:?}"
            );
        }
    }
    eprintln!(
        "all: mean {:.4} max {} >8 {:.5}",
        all.mean(),
        all.max,
        all.far()
    );
    assert_eq!(
        all.n,
        2 * steps.len() as u64 * 96 * 96 * 3,
        "every frame compared"
    );
    assert!(all.mean() <= MAX_MEAN, "{all:?}");
}

/// Gas 0.2 straight ahead (full gas spins the car) leaves the road and then
/// the playfield: the episode ends with -100 on the same step (Gymnasium:
/// step 273 on seed 8).
#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn leaving_the_playfield_ends_alike() {
    if !python::need_modules("leaving_the_playfield_ends_alike", &["gymnasium", "Box2D"]) {
        return;
    }
    let gas = [0.0f32, 0.2, 0.0];
    let actions = vec![Action::Continuous(&gas); 1000];
    let steps = assert_same_episode(8, &actions);
    assert!(steps < 1000, "the car never left the playfield");
    let native = native_rollout(8, &actions, &[]);
    let last = native.last().expect("steps");
    assert!(last.terminated && last.reward == -100.0, "{last:?}");
}

/// `hirl train --env CarRacing-box2d --algo hi-dqn` with the paper's
/// settings (XuanCe's CarRacing-v3 preset applies to the native id: its
/// CNN, 2 envs, buffer 20,000, ...), byte-stored frames and raw-pixel
/// concepts; a short budget (learning and K-means start after 100 steps).
#[test]
fn native_car_racing_trains_hi_dqn_from_pixels() {
    pixels_common::car_racing_hi_dqn_trains("CarRacing-box2d");
}
