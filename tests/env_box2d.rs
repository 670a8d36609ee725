//! The rapier2d LunarLander-rapier, LunarLanderContinuous-rapier and
//! BipedalWalker-rapier held to Gymnasium 1.4.0's task definitions
//! (`box2d/lunar_lander.py`, `box2d/bipedal_walker.py`; docs/environments.md
//! §9, §10 and §12): observation layout and bounds, action checks, determinism,
//! terminations with their rewards, time limits, and random-policy returns
//! close to Gymnasium's.

use hirl::env::box2d::{BipedalWalker, LunarLander};
use hirl::env::{make, spec, Action, Env, EnvError, Pcg64, Space};

/// Uniform random action (integer for discrete spaces, per component for
/// boxes), from the caller's stream.
fn random_action(space: &Space, rng: &mut Pcg64, buf: &mut Vec<f32>) -> Option<usize> {
    match space {
        Space::Discrete { n } => Some((rng.next_u64() % *n as u64) as usize),
        Space::Box { low, high } => {
            buf.clear();
            for (l, h) in low.iter().zip(high) {
                buf.push(rng.uniform(f64::from(*l), f64::from(*h)) as f32);
            }
            None
        }
    }
}

struct Episode {
    ret: f64,
    len: usize,
    last_reward: f64,
    terminated: bool,
    truncated: bool,
    last_obs: Vec<f32>,
}

/// Runs one episode of `env` (from `make`) with `policy(obs) -> action`.
fn run<F: FnMut(&[f32]) -> (Option<usize>, Vec<f32>)>(
    env: &mut dyn Env,
    seed: u64,
    mut policy: F,
) -> Episode {
    let mut obs = env.reset(Some(seed)).unwrap();
    let mut ep = Episode {
        ret: 0.0,
        len: 0,
        last_reward: 0.0,
        terminated: false,
        truncated: false,
        last_obs: obs.clone(),
    };
    loop {
        let (d, c) = policy(&obs);
        let s = match d {
            Some(a) => env.step(Action::Discrete(a)).unwrap(),
            None => env.step(Action::Continuous(&c)).unwrap(),
        };
        ep.ret += s.reward;
        ep.len += 1;
        ep.last_reward = s.reward;
        obs = s.obs;
        if s.terminated || s.truncated {
            ep.terminated = s.terminated;
            ep.truncated = s.truncated;
            ep.last_obs = obs;
            return ep;
        }
    }
}

/// This suite's own lander controller: a PD law on the tilt (to steer
/// toward the pad centre) and on the sink rate (a target descent speed that
/// shrinks with height). Returns `(main, torque)` commands; a positive
/// torque command asks for counter-clockwise rotation.
fn lander_pd(o: &[f32]) -> (f64, f64) {
    let (x, y, vx, vy) = (
        f64::from(o[0]),
        f64::from(o[1]),
        f64::from(o[2]),
        f64::from(o[3]),
    );
    let (ang, w) = (f64::from(o[4]), f64::from(o[5]));
    let left = o[6] > 0.5;
    let right = o[7] > 0.5;
    if left && right {
        return (-1.0, 0.0);
    }
    // Tilt toward the centre (positive angle accelerates to -x under thrust).
    let tilt_goal = (0.5 * x + 1.0 * vx).clamp(-0.3, 0.3);
    let torque = 3.0 * (tilt_goal - ang) - 2.5 * w;
    let sink_goal = -0.35 * y.max(0.0) - 0.05;
    let main = if left || right {
        -1.0
    } else {
        8.0 * (sink_goal - vy)
    };
    (main, torque)
}

/// Continuous actions from [`lander_pd`]: main throttle in a0, and a1 < -0.5
/// fires the engine that turns counter-clockwise.
fn lander_pd_continuous(o: &[f32]) -> (Option<usize>, Vec<f32>) {
    let (main, torque) = lander_pd(o);
    let a1 = if torque.abs() > 0.1 {
        (-torque * 2.0).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    (None, vec![main.clamp(-1.0, 1.0) as f32, a1 as f32])
}

/// Discrete actions from [`lander_pd`]: the most urgent of main engine,
/// counter-clockwise (1) or clockwise (3) engine.
fn lander_pd_discrete(o: &[f32]) -> (Option<usize>, Vec<f32>) {
    let (main, torque) = lander_pd(o);
    let a = if main > 0.1 && main > torque.abs() {
        2
    } else if torque > 0.1 {
        1
    } else if torque < -0.1 {
        3
    } else {
        0
    };
    (Some(a), Vec::new())
}

fn ll() -> Box<dyn Env> {
    make("LunarLander-rapier").unwrap()
}
fn llc() -> Box<dyn Env> {
    make("LunarLanderContinuous-rapier").unwrap()
}
fn bw() -> Box<dyn Env> {
    make("BipedalWalker-rapier").unwrap()
}

#[test]
fn registry_spaces_limits_and_thresholds() {
    let s = spec("LunarLander-rapier").unwrap();
    assert_eq!(s.action_space, Space::Discrete { n: 4 });
    assert_eq!(s.observation_space.dim(), 8);
    assert_eq!(s.max_episode_steps, Some(1000));
    assert_eq!(s.reward_threshold, Some(200.0));
    let Space::Box { low, high } = &s.observation_space else {
        panic!("box obs")
    };
    assert_eq!(
        &high[..],
        &[2.5, 2.5, 10.0, 10.0, std::f32::consts::TAU, 10.0, 1.0, 1.0]
    );
    assert_eq!(low[0], -2.5);
    assert_eq!(low[6], 0.0);
    let s = spec("LunarLanderContinuous-rapier").unwrap();
    assert_eq!(
        s.action_space,
        Space::Box {
            low: vec![-1.0; 2],
            high: vec![1.0; 2]
        }
    );
    assert_eq!(s.max_episode_steps, Some(1000));
    let s = spec("BipedalWalker-rapier").unwrap();
    assert_eq!(
        s.action_space,
        Space::Box {
            low: vec![-1.0; 4],
            high: vec![1.0; 4]
        }
    );
    assert_eq!(s.observation_space.dim(), 24);
    assert_eq!(s.max_episode_steps, Some(1600));
    assert_eq!(s.reward_threshold, Some(300.0));
    let Space::Box { low, high } = &s.observation_space else {
        panic!("box obs")
    };
    assert_eq!(high[0], std::f32::consts::PI);
    assert_eq!(high[1], 5.0);
    assert_eq!(&low[14..], &[-1.0; 10]);
    assert_eq!(&high[14..], &[1.0; 10]);
    assert_eq!(ll().max_episode_steps(), Some(1000));
    assert_eq!(bw().max_episode_steps(), Some(1600));
    assert_eq!(bw().id(), "BipedalWalker-rapier");
    assert_eq!(llc().id(), "LunarLanderContinuous-rapier");
}

#[test]
fn lander_initial_observation_layout() {
    for seed in 0..5 {
        let o = ll().reset(Some(seed)).unwrap();
        assert_eq!(o.len(), 8);
        // Starts at the top centre: x = 10 (s0 ~ 0), y = 13.33 ->
        // s1 = (13.33 - (3.33 + 0.6)) / 6.67 ~ 1.41, after one step.
        assert!(o[0].abs() < 0.05, "s0 {}", o[0]);
        assert!((o[1] - 1.41).abs() < 0.05, "s1 {}", o[1]);
        assert!(o[4].abs() < 0.1, "angle {}", o[4]);
        assert_eq!(&o[6..], &[0.0, 0.0], "no leg contact in the air");
    }
}

#[test]
fn walker_initial_observation_layout() {
    let o = bw().reset(Some(0)).unwrap();
    assert_eq!(o.len(), 24);
    assert!(o[0].abs() < 0.1, "hull angle {}", o[0]);
    // Joint angles within their limits (knees reported as angle + 1).
    assert!(o[4] >= -0.85 && o[4] <= 1.15, "hip 1 {}", o[4]);
    assert!(o[6] >= -0.65 && o[6] <= 0.95, "knee 1 + 1 {}", o[6]);
    assert!(o[9] >= -0.85 && o[9] <= 1.15, "hip 2 {}", o[9]);
    assert!(o[11] >= -0.65 && o[11] <= 0.95, "knee 2 + 1 {}", o[11]);
    // Lidar: fractions; the downward rays see the flat start pad
    // (1.7 m below the hull, over a 5.33 m range).
    for (i, &l) in o[14..].iter().enumerate() {
        assert!((0.0..=1.0).contains(&l), "lidar {i} = {l}");
    }
    assert!(
        o[14] < 0.5,
        "first ray points down and hits the ground: {}",
        o[14]
    );
    assert!(o[14] <= o[23], "rays get longer as they turn forward");
}

#[test]
fn observations_stay_in_layout_under_random_actions() {
    for (id, n) in [
        ("LunarLander-rapier", 8usize),
        ("LunarLanderContinuous-rapier", 8),
        ("BipedalWalker-rapier", 24),
    ] {
        let mut env = make(id).unwrap();
        let space = env.action_space().clone();
        for seed in 0..3 {
            let mut rng = Pcg64::from_seed(77 + seed);
            let mut buf = Vec::new();
            let mut obs = env.reset(Some(seed)).unwrap();
            loop {
                assert_eq!(obs.len(), n);
                assert!(obs.iter().all(|v| v.is_finite()), "{id} {obs:?}");
                if n == 8 {
                    assert!(obs[6] == 0.0 || obs[6] == 1.0);
                    assert!(obs[7] == 0.0 || obs[7] == 1.0);
                    assert!(obs[0].abs() < 1.1 && obs[1].abs() < 2.5, "{obs:?}");
                } else {
                    assert!(obs[8] == 0.0 || obs[8] == 1.0);
                    assert!(obs[13] == 0.0 || obs[13] == 1.0);
                    assert!(obs[14..].iter().all(|l| (0.0..=1.0).contains(l)));
                    // Joint angles stay near their limits (hip [-0.8, 1.1],
                    // knee [-1.6, -0.1] reported + 1); the speed bounds of
                    // the space are not guaranteed (nor are they in
                    // Gymnasium: impacts can exceed them).
                    for k in [4usize, 9] {
                        assert!(obs[k] > -1.0 && obs[k] < 1.3, "{id} hip {}", obs[k]);
                    }
                    for k in [6usize, 11] {
                        assert!(obs[k] > -0.8 && obs[k] < 1.1, "{id} knee {}", obs[k]);
                    }
                }
                let d = random_action(&space, &mut rng, &mut buf);
                let s = match d {
                    Some(a) => env.step(Action::Discrete(a)).unwrap(),
                    None => env.step(Action::Continuous(&buf)).unwrap(),
                };
                obs = s.obs;
                if s.terminated || s.truncated {
                    break;
                }
            }
        }
    }
}

#[test]
fn same_seed_and_actions_give_the_same_trajectory() {
    for id in [
        "LunarLander-rapier",
        "LunarLanderContinuous-rapier",
        "BipedalWalker-rapier",
    ] {
        let trajectory = |seed: u64| {
            let mut env = make(id).unwrap();
            let space = env.action_space().clone();
            let mut rng = Pcg64::from_seed(99);
            let mut buf = Vec::new();
            let mut out = vec![env.reset(Some(seed)).unwrap()];
            let mut rewards = Vec::new();
            for _ in 0..300 {
                let d = random_action(&space, &mut rng, &mut buf);
                let s = match d {
                    Some(a) => env.step(Action::Discrete(a)).unwrap(),
                    None => env.step(Action::Continuous(&buf)).unwrap(),
                };
                rewards.push(s.reward.to_bits());
                let done = s.terminated || s.truncated;
                out.push(s.obs);
                if done {
                    // Resetting without a seed continues the stream.
                    out.push(env.reset(None).unwrap());
                }
            }
            (out, rewards)
        };
        let a = trajectory(5);
        let b = trajectory(5);
        assert_eq!(a, b, "{id}: same seed and actions must replay exactly");
        let c = trajectory(6);
        assert_ne!(a.0[0], c.0[0], "{id}: another seed gives another start");
    }
}

#[test]
fn reset_with_a_seed_restarts_the_stream() {
    let mut env = ll();
    let first = env.reset(Some(42)).unwrap();
    for _ in 0..10 {
        env.step(Action::Discrete(2)).unwrap();
    }
    assert_eq!(env.reset(Some(42)).unwrap(), first);
}

#[test]
fn bad_actions_are_errors() {
    let mut env = ll();
    assert!(matches!(
        env.step(Action::Discrete(0)),
        Err(EnvError::ResetNeeded { .. })
    ));
    env.reset(Some(0)).unwrap();
    assert!(matches!(
        env.step(Action::Discrete(4)),
        Err(EnvError::ActionOutOfRange {
            action: 4,
            n: 4,
            ..
        })
    ));
    assert!(matches!(
        env.step(Action::Continuous(&[0.0, 0.0])),
        Err(EnvError::ActionKind { .. })
    ));
    let mut env = llc();
    env.reset(Some(0)).unwrap();
    assert!(matches!(
        env.step(Action::Continuous(&[0.0])),
        Err(EnvError::ActionLength {
            got: 1,
            expected: 2,
            ..
        })
    ));
    assert!(matches!(
        env.step(Action::Continuous(&[0.0, f32::NAN])),
        Err(EnvError::NanAction { index: 1, .. })
    ));
    assert!(matches!(
        env.step(Action::Discrete(1)),
        Err(EnvError::ActionKind { .. })
    ));
    // Out-of-range continuous values are clipped, not errors.
    env.step(Action::Continuous(&[5.0, -7.0])).unwrap();
    let mut env = bw();
    env.reset(Some(0)).unwrap();
    assert!(matches!(
        env.step(Action::Continuous(&[0.0; 3])),
        Err(EnvError::ActionLength {
            got: 3,
            expected: 4,
            ..
        })
    ));
    assert!(matches!(
        env.step(Action::Continuous(&[f32::NAN, 0.0, 0.0, 0.0])),
        Err(EnvError::NanAction { index: 0, .. })
    ));
    env.step(Action::Continuous(&[2.0, -2.0, 0.5, 0.0]))
        .unwrap();
    let mut small = vec![0.0f32; 3];
    assert!(matches!(
        env.reset_into(Some(0), &mut small),
        Err(EnvError::BufferLength { .. })
    ));
    assert!(LunarLander::new(false).with_gravity(-13.0).is_err());
    assert!(LunarLander::new(false).with_gravity(0.0).is_err());
    assert!(LunarLander::new(false).with_gravity(-9.0).is_ok());
}

#[test]
fn stepping_after_the_end_is_an_error() {
    let mut env = ll();
    let ep = run(env.as_mut(), 0, |_| (Some(0), Vec::new()));
    assert!(ep.terminated);
    assert!(matches!(
        env.step(Action::Discrete(0)),
        Err(EnvError::EpisodeEnded { .. })
    ));
}

#[test]
fn idle_lander_falls_and_ends_with_crash_or_rest() {
    for (env, idle) in [(ll(), Some(0usize)), (llc(), None)] {
        let mut env = env;
        for seed in 0..5 {
            let start = env.reset(Some(seed)).unwrap();
            let ep = run(env.as_mut(), seed, |_| (idle, vec![0.0, 0.0]));
            assert!(
                ep.terminated && !ep.truncated,
                "seed {seed}: ends by itself"
            );
            assert!(
                ep.len < 300,
                "seed {seed}: falls within a few seconds ({})",
                ep.len
            );
            assert!(
                ep.last_reward == -100.0 || ep.last_reward == 100.0,
                "seed {seed}: last reward {}",
                ep.last_reward
            );
            assert!(ep.last_obs[1] < start[1] - 1.0, "seed {seed}: it fell");
            assert!(ep.ret < 0.0, "seed {seed}: shaped return {} < 0", ep.ret);
        }
    }
}

#[test]
fn controller_lands_between_the_flags() {
    let mut rets = Vec::new();
    for (make_env, discrete) in [(ll as fn() -> Box<dyn Env>, true), (llc, false)] {
        for seed in 0..5 {
            let mut env = make_env();
            let ep = if discrete {
                run(env.as_mut(), seed, lander_pd_discrete)
            } else {
                run(env.as_mut(), seed, lander_pd_continuous)
            };
            let x = 10.0 + 10.0 * ep.last_obs[0];
            assert!(ep.terminated, "seed {seed}: came to rest before the limit");
            assert_eq!(ep.last_reward, 100.0, "seed {seed}: at rest (+100)");
            assert!(
                x > 8.0 && x < 12.0,
                "seed {seed}: x = {x} between the flags"
            );
            assert_eq!(&ep.last_obs[6..], &[1.0, 1.0], "on both legs");
            assert!(
                ep.ret > 100.0,
                "seed {seed} discrete={discrete}: return {}",
                ep.ret
            );
            rets.push(ep.ret);
        }
    }
    eprintln!("controller returns: {rets:?}");
}

#[test]
fn leg_contact_flags_switch_on_at_touchdown() {
    let mut env = LunarLander::new(true);
    let mut obs = env.reset(Some(3)).unwrap();
    let (x1, x2, pad_y) = env.helipad().unwrap();
    assert_eq!((x1, x2), (8.0, 12.0));
    assert!((pad_y - 400.0 / 30.0 / 4.0).abs() < 1e-12);
    let mut first_contact = None;
    for t in 0..1000 {
        let (_, a) = lander_pd_continuous(&obs);
        let s = env.step(Action::Continuous(&a)).unwrap();
        if first_contact.is_none() && (s.obs[6] == 1.0 || s.obs[7] == 1.0) {
            first_contact = Some(t);
            // The lander is then about a leg length above the pad:
            // s1 = (y - (pad + 0.6)) / 6.67 close to 0.
            let (_, y) = env.lander_position().unwrap();
            assert!(
                y - pad_y < 0.8 && y - pad_y > 0.3,
                "touchdown height {}",
                y - pad_y
            );
        }
        obs = s.obs;
        if s.terminated {
            break;
        }
    }
    assert!(first_contact.is_some(), "legs touched the ground");
    assert_eq!(&obs[6..], &[1.0, 1.0]);
    assert!(!env.game_over(), "the body never touched");
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|r| (r - m) * (r - m)).sum::<f64>() / v.len() as f64;
    (m, var.sqrt())
}

/// Random-policy returns of 20 episodes (reset seeds 0..19, action stream
/// 555000 + seed as in docs/environments.md §12, though our action RNG differs).
fn random_returns(id: &str, episodes: u64) -> Vec<f64> {
    let mut env = make(id).unwrap();
    let space = env.action_space().clone();
    (0..episodes)
        .map(|seed| {
            let mut rng = Pcg64::from_seed(555_000 + seed);
            let mut buf = Vec::new();
            run(env.as_mut(), seed, |_| {
                let d = random_action(&space, &mut rng, &mut buf);
                (d, buf.clone())
            })
            .ret
        })
        .collect()
}

#[test]
fn random_policy_returns_near_gymnasium() {
    // docs/environments.md §12: mean and ddof-0 std of Gymnasium's 20 episodes.
    for (id, gym_mean, gym_std) in [
        ("LunarLander-rapier", -185.50, 117.99),
        ("LunarLanderContinuous-rapier", -244.43, 143.08),
        ("BipedalWalker-rapier", -99.72, 10.31),
    ] {
        let rets = random_returns(id, 20);
        let (m, s) = mean_std(&rets);
        eprintln!("{id}: random mean {m:.2} std {s:.2} (Gymnasium {gym_mean} +- {gym_std})");
        assert!(
            (m - gym_mean).abs() < 2.0 * gym_std,
            "{id}: mean {m:.2} vs Gymnasium {gym_mean} +- {gym_std}"
        );
    }
}

#[test]
fn walker_fall_ends_the_episode_with_minus_100() {
    // Random actions make the walker fall in most episodes (Gymnasium: 14
    // of 20); every fall must end the episode with reward -100 on that step.
    let mut falls = 0;
    for seed in 0..8u64 {
        let mut env = BipedalWalker::new();
        let mut rng = Pcg64::from_seed(555_000 + seed);
        let space = env.action_space().clone();
        let mut buf = Vec::new();
        env.reset(Some(seed)).unwrap();
        for _ in 0..1600 {
            random_action(&space, &mut rng, &mut buf);
            let s = env.step(Action::Continuous(&buf)).unwrap();
            if s.terminated {
                let (x, _) = env.hull_position().unwrap();
                assert!(env.game_over() || x < 0.0, "seed {seed}: fell");
                assert_eq!(s.reward, -100.0, "seed {seed}: fall step reward");
                falls += 1;
                break;
            }
            assert!(!env.game_over(), "a fall always terminates");
        }
    }
    assert!(falls >= 4, "random walkers fall ({falls} of 8)");
}

/// Holds the joints at fixed angles with the sign/torque motor rule.
fn stand(o: &[f32]) -> (Option<usize>, Vec<f32>) {
    let goal = [
        (4usize, 5usize, 0.0f32),
        (6, 7, 0.6),
        (9, 10, 0.0),
        (11, 12, 0.6),
    ];
    let a = goal
        .iter()
        .map(|&(ia, iv, g)| (4.0 * (g - o[ia]) - 0.5 * o[iv]).clamp(-1.0, 1.0))
        .collect();
    (None, a)
}

#[test]
fn time_limits_truncate_at_1000_and_1600() {
    // A lander that hovers: holds its altitude and attitude.
    let hover = |o: &[f32]| {
        let main = 4.0 * (1.0 - o[1]) - 8.0 * o[3];
        let torque = 3.0 * (0.3 * o[0] + 0.8 * o[2] - o[4]) - 2.0 * o[5];
        let a1 = if torque.abs() > 0.05 {
            -2.0 * torque
        } else {
            0.0
        };
        (None, vec![main.clamp(-1.0, 1.0), a1.clamp(-1.0, 1.0)])
    };
    let mut env = llc();
    let ep = run(env.as_mut(), 2, hover);
    assert_eq!(ep.len, 1000);
    assert!(ep.truncated && !ep.terminated);
    let mut env = bw();
    let ep = run(env.as_mut(), 2, stand);
    assert_eq!(ep.len, 1600, "standing walker lasts the limit");
    assert!(ep.truncated && !ep.terminated);
    assert!(
        ep.ret < 0.0 && ep.ret > -100.0,
        "torque cost only: {}",
        ep.ret
    );
}

#[test]
fn walker_moving_forward_is_rewarded() {
    // Over the first steps of a fall forward or backward, the shaped reward
    // follows 130 * dx / 30 (no torque with zero actions).
    let mut env = BipedalWalker::new();
    env.reset(Some(0)).unwrap();
    let (x0, _) = env.hull_position().unwrap();
    let mut total = 0.0;
    let mut angle = 0.0;
    for _ in 0..10 {
        let s = env.step(Action::Continuous(&[0.0; 4])).unwrap();
        total += s.reward;
        angle = f64::from(s.obs[0]);
        assert!(!s.terminated);
    }
    let (x1, _) = env.hull_position().unwrap();
    let expected = 130.0 * (x1 - x0) / 30.0 - 5.0 * angle.abs();
    // The reset step's shaping uses the reset angle; allow for it.
    assert!((total - expected).abs() < 0.5, "{total} vs {expected}");
}

/// The 100-episode random-policy statistics of docs/environments.md §9 and §10 (not
/// asserted; run with `--ignored --nocapture` to compare by eye).
#[test]
#[ignore]
fn random_policy_returns_100_episodes() {
    for (id, gym_mean, gym_std) in [
        ("LunarLander-rapier", -180.08, 107.13),
        ("LunarLanderContinuous-rapier", -219.41, 129.80),
        ("BipedalWalker-rapier", -100.01, 12.38),
    ] {
        let rets = random_returns(id, 100);
        let (m, s) = mean_std(&rets);
        eprintln!(
            "{id}: 100 random episodes, mean {m:.2} std {s:.2} (Gymnasium {gym_mean} +- {gym_std})"
        );
    }
}
