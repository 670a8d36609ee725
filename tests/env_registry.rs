//! Registry, spaces and random-policy behaviour against the Gymnasium
//! random-policy statistics of docs/environments.md §12.

use hirl::env::{ids, make, spec, specs, Action, Env, Space};
use rand::SeedableRng;

#[test]
fn specs_list_limits_thresholds_and_spaces() {
    let all = specs();
    // Every Rust-built env (the MuJoCo v5 ones when the library is set up,
    // CarRacing on Box2D in builds with `--features box2d`).
    use hirl::env::Physics::{Box2d, Mujoco};
    let rust_rows = hirl::env::registrations()
        .iter()
        .filter(|r| matches!(r.make, hirl::env::Maker::Rust(_)))
        .filter(|r| !matches!(r.physics, Mujoco | Box2d) || r.make_unlimited().is_ok())
        .count();
    assert_eq!(all.len(), rust_rows);
    for id in [
        "CartPole-v1",
        "Acrobot-v1",
        "MountainCar-v0",
        "MountainCarContinuous-v0",
        "Pendulum-v1",
    ] {
        assert!(ids().contains(&id), "{id} registered");
    }
    let listed: Vec<&str> = ids();
    for s in &all {
        assert!(listed.contains(&s.id.as_str()), "{} not in ids()", s.id);
    }
    let cp = spec("CartPole-v1").unwrap();
    assert_eq!(cp.max_episode_steps, Some(500));
    assert_eq!(cp.reward_threshold, Some(475.0));
    assert_eq!(cp.action_space, Space::Discrete { n: 2 });
    assert_eq!(cp.observation_space.dim(), 4);
    let Space::Box { high, .. } = &cp.observation_space else {
        panic!()
    };
    assert_eq!(high[0], 4.8);
    assert_eq!(high[2], 0.41887903);
    assert!(high[1].is_infinite());
    let pe = spec("Pendulum-v1").unwrap();
    assert_eq!(pe.reward_threshold, None);
    assert_eq!(
        pe.action_space,
        Space::Box {
            low: vec![-2.0],
            high: vec![2.0]
        }
    );
    assert_eq!(
        spec("MountainCarContinuous-v0").unwrap().max_episode_steps,
        Some(999)
    );
    assert_eq!(spec("Acrobot-v1").unwrap().observation_space.dim(), 6);
    assert_eq!(
        spec("MountainCar-v0").unwrap().reward_threshold,
        Some(-110.0)
    );
    for s in &all {
        let env = make(&s.id).unwrap();
        assert_eq!(env.id(), s.id);
        assert_eq!(env.observation_space(), &s.observation_space);
    }
}

#[test]
fn space_contains_and_sample() {
    let d = Space::Discrete { n: 3 };
    assert!(d.contains(&[2.0]) && !d.contains(&[3.0]) && !d.contains(&[0.5]));
    assert!(d.contains_discrete(2) && !d.contains_discrete(3));
    let b = Space::Box {
        low: vec![-1.0, 0.0],
        high: vec![1.0, 2.0],
    };
    assert!(b.contains(&[0.0, 2.0]) && !b.contains(&[0.0, 2.1]) && !b.contains(&[0.0]));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for _ in 0..100 {
        assert!(b.contains(&b.sample(&mut rng)));
        assert!(d.contains(&d.sample(&mut rng)));
    }
}

/// Mean return of `n` episodes of uniform random actions (never out of range).
fn random_mean_return(id: &str, n: u64) -> (f64, f64) {
    let mut env = make(id).unwrap();
    let space = env.action_space().clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(555);
    let (mut total, mut len) = (0.0, 0.0);
    for seed in 0..n {
        env.reset(Some(seed)).unwrap();
        loop {
            let a = space.sample(&mut rng);
            let s = if space.is_discrete() {
                env.step(Action::Discrete(a[0] as usize))
            } else {
                env.step(Action::Continuous(&a))
            }
            .unwrap();
            total += s.reward;
            len += 1.0;
            if s.done() {
                break;
            }
        }
    }
    (total / n as f64, len / n as f64)
}

#[test]
fn random_policy_returns_match_gymnasium_statistics() {
    // docs/environments.md §12 (100 episodes): CartPole 22.16 (std 9.4),
    // Acrobot -497.4, MountainCar -200, MountainCarContinuous -33.36 (std
    // 0.92), Pendulum -1194.6 (std 278.5). Our action RNG differs from
    // NumPy's, so the bands allow a few standard errors.
    let (cp, cp_len) = random_mean_return("CartPole-v1", 100);
    assert!((cp - 22.16).abs() < 3.0, "CartPole {cp}");
    assert_eq!(cp, cp_len);
    let (ac, _) = random_mean_return("Acrobot-v1", 30);
    assert!(ac < -470.0, "Acrobot {ac}");
    let (mc, mc_len) = random_mean_return("MountainCar-v0", 20);
    assert_eq!((mc, mc_len), (-200.0, 200.0));
    let (mcc, mcc_len) = random_mean_return("MountainCarContinuous-v0", 20);
    assert!((mcc + 33.36).abs() < 1.0, "MountainCarContinuous {mcc}");
    assert_eq!(mcc_len, 999.0);
    let (pe, _) = random_mean_return("Pendulum-v1", 100);
    assert!((pe + 1194.6).abs() < 120.0, "Pendulum {pe}");
}

#[test]
fn mountain_car_continuous_penalises_the_unclipped_action() {
    let mut a = make("MountainCarContinuous-v0").unwrap();
    let mut b = make("MountainCarContinuous-v0").unwrap();
    a.reset(Some(0)).unwrap();
    b.reset(Some(0)).unwrap();
    let sa = a.step(Action::Continuous(&[3.0])).unwrap();
    let sb = b.step(Action::Continuous(&[1.0])).unwrap();
    assert_eq!(sa.obs, sb.obs, "the physics sees the clipped force");
    assert_eq!(sa.reward, -0.9);
    assert_eq!(sb.reward, -0.1);
}

#[test]
fn pendulum_clips_torque_in_reward_and_physics() {
    let mut a = make("Pendulum-v1").unwrap();
    let mut b = make("Pendulum-v1").unwrap();
    a.reset(Some(0)).unwrap();
    b.reset(Some(0)).unwrap();
    let sa = a.step(Action::Continuous(&[5.0])).unwrap();
    let sb = b.step(Action::Continuous(&[2.0])).unwrap();
    assert_eq!(sa, sb);
}

#[test]
fn every_registration_makes_its_own_id_with_its_time_limit() {
    use hirl::env::{Maker, Physics};
    let regs = hirl::env::registrations();
    let unique: std::collections::BTreeSet<&str> = regs.iter().map(|r| r.id).collect();
    assert_eq!(unique.len(), regs.len(), "duplicate ids");
    // Rust-built rows (MuJoCo v5 only where the library is set up, the
    // Box2D rows only with `--features box2d`; the bridged rows are checked
    // in tests/bridge_paper.rs).
    for r in regs.iter().filter(|r| matches!(r.make, Maker::Rust(_))) {
        let Ok(raw) = r.make_unlimited() else {
            let optional = r.physics == Physics::Mujoco
                || (r.physics == Physics::Box2d && !cfg!(feature = "box2d"));
            assert!(optional, "{} cannot be made", r.id);
            continue;
        };
        assert_eq!(raw.id(), r.id, "constructor of {} makes {}", r.id, raw.id());
        let env = make(r.id).unwrap();
        assert_eq!(env.max_episode_steps(), r.max_episode_steps, "{}", r.id);
    }
    // Substitute physics is named in the id, never under a Gymnasium id.
    for r in regs {
        assert_eq!(
            r.id.ends_with("-rapier"),
            !r.physics.is_paper_simulator(),
            "{}: {:?}",
            r.id,
            r.physics
        );
    }
    // Every paper environment has a row: 5 classic control, 4 Box2D,
    // 11 MuJoCo, 7 MetaDrive maps, 8 Atari games; and CarRacing on Box2D
    // natively, discrete and continuous.
    let paper = regs
        .iter()
        .filter(|r| r.physics.is_paper_simulator())
        .count();
    assert_eq!(paper, 37, "rows on the paper's own simulators");
}
