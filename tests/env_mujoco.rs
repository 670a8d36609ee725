//! MuJoCo-style tasks on rapier3d (`src/env/tasks/rapier`): dimensions, morphology
//! (masses against MuJoCo's compiled models), zero-action physics, reward
//! terms, determinism, action handling and time limits.

use hirl::env::tasks::rapier::{
    self, AntEnv, HalfCheetahEnv, HopperEnv, HumanoidEnv, HumanoidStandupEnv,
    InvertedDoublePendulumEnv, InvertedPendulumEnv, MujocoEnv, PusherEnv, ReacherEnv, SwimmerEnv,
    Task, Walker2dEnv,
};
use hirl::env::{ids, make, specs, Action, Env, EnvError, Space};
use rand::{rngs::StdRng, SeedableRng};

/// (id, obs dim, action dim, max steps) as in Gymnasium 1.4.0's v5 tasks.
const TASKS: [(&str, usize, usize, usize); 11] = [
    ("InvertedPendulum-rapier", 4, 1, 1000),
    ("InvertedDoublePendulum-rapier", 9, 1, 1000),
    ("Reacher-rapier", 10, 2, 50),
    ("Swimmer-rapier", 8, 2, 1000),
    ("Hopper-rapier", 11, 3, 1000),
    ("HalfCheetah-rapier", 17, 6, 1000),
    ("Walker2d-rapier", 17, 6, 1000),
    ("Ant-rapier", 105, 8, 1000),
    ("Pusher-rapier", 23, 7, 100),
    ("Humanoid-rapier", 348, 17, 1000),
    ("HumanoidStandup-rapier", 348, 17, 1000),
];

fn zeros(env: &dyn Env) -> Vec<f32> {
    vec![0.0; env.action_space().dim()]
}

#[test]
fn dimensions_and_spaces_match_gymnasium_v5() {
    for (id, obs, act, max) in TASKS {
        let env = make(id).unwrap();
        assert_eq!(env.observation_space().dim(), obs, "{id} obs");
        assert_eq!(env.action_space().dim(), act, "{id} action");
        assert_eq!(env.max_episode_steps(), Some(max), "{id} limit");
        let Space::Box { low, high } = env.action_space() else {
            panic!("{id}: continuous action space expected");
        };
        // ctrlrange of the XMLs: [-3, 3] InvertedPendulum, [-2, 2] Pusher, else [-1, 1]
        let bound = match id {
            "InvertedPendulum-rapier" => 3.0,
            "Pusher-rapier" => 2.0,
            "Humanoid-rapier" | "HumanoidStandup-rapier" => 0.4,
            _ => 1.0,
        };
        assert!(
            low.iter().all(|l| *l == -bound) && high.iter().all(|h| *h == bound),
            "{id}"
        );
        let o = make(id).unwrap().reset(Some(0)).unwrap();
        assert_eq!(o.len(), obs);
        assert!(o.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn registry_lists_the_rapier_tasks() {
    let all = ids();
    let sp = specs();
    for (id, ..) in TASKS {
        assert!(all.contains(&id), "{id} in ids()");
        assert!(sp.iter().any(|s| s.id == id), "{id} in specs()");
    }
    // classic ids are still there; Gymnasium's MuJoCo ids run on MuJoCo itself
    assert!(all.contains(&"CartPole-v1"));
    let v5 = hirl::env::registration("Hopper-v5").unwrap();
    assert_eq!(v5.physics, hirl::env::Physics::Mujoco);
    assert!(matches!(make("Hopper-v6"), Err(EnvError::UnknownId { .. })));
}

/// Total robot masses from MuJoCo 3's compiled Gymnasium models
/// (`sum(model.body_mass)`), which rapier must reproduce from the same geoms
/// and densities.
#[test]
fn masses_match_mujoco_compiled_models() {
    let cases: [(f64, f64); 11] = [
        (
            InvertedPendulumEnv::new().total_mass(),
            10.471976 + 5.018592,
        ),
        (
            InvertedDoublePendulumEnv::new().total_mass(),
            10.471976 + 2.0 * 4.198739,
        ),
        (
            ReacherEnv::new().total_mass(),
            2.0 * 0.035605 + 0.004189 + 0.003054,
        ),
        (SwimmerEnv::new().total_mass(), 3.0 * 35.604717),
        (
            HopperEnv::new().total_mass(),
            3.665191 + 4.057891 + 2.781357 + 5.315575,
        ),
        (HalfCheetahEnv::new().total_mass(), 14.0),
        (
            Walker2dEnv::new().total_mass(),
            3.665191 + 2.0 * (4.057891 + 2.781357 + 3.166725),
        ),
        (
            AntEnv::new().total_mass(),
            0.327249 + 4.0 * (2.0 * 0.039158 + 0.067592),
        ),
        (PusherEnv::new().total_mass(), 13.673004),
        (HumanoidEnv::new().total_mass(), 42.11603),
        (HumanoidStandupEnv::new().total_mass(), 42.11603),
    ];
    for (i, (got, want)) in cases.iter().enumerate() {
        assert!(
            (got - want).abs() / want < 5e-3,
            "case {i}: mass {got} vs MuJoCo {want}"
        );
    }
}

#[test]
fn frame_skip_and_dt_match_gymnasium() {
    assert!((InvertedPendulumEnv::new().dt() - 0.04).abs() < 1e-12);
    assert!((InvertedDoublePendulumEnv::new().dt() - 0.05).abs() < 1e-12);
    assert!((ReacherEnv::new().dt() - 0.02).abs() < 1e-12);
    assert!((SwimmerEnv::new().dt() - 0.04).abs() < 1e-12);
    assert!((HopperEnv::new().dt() - 0.008).abs() < 1e-12);
    assert!((HalfCheetahEnv::new().dt() - 0.05).abs() < 1e-12);
    assert!((Walker2dEnv::new().dt() - 0.008).abs() < 1e-12);
    assert!((AntEnv::new().dt() - 0.05).abs() < 1e-12);
}

/// Runs zero actions until the episode ends; returns (steps, last terminated).
fn run_zero(id: &str, seed: u64) -> (usize, bool, Vec<f32>) {
    let mut env = make(id).unwrap();
    env.reset(Some(seed)).unwrap();
    let a = zeros(&*env);
    for t in 1.. {
        let s = env.step(Action::Continuous(&a)).unwrap();
        if s.done() {
            return (t, s.terminated, s.obs);
        }
    }
    unreachable!()
}

#[test]
fn pendulums_fall_and_terminate_under_zero_action() {
    let (t, term, obs) = run_zero("InvertedPendulum-rapier", 0);
    assert!(term && t < 200, "InvertedPendulum ended at {t}");
    assert!(obs[1].abs() > 0.2);
    let (t, term, _) = run_zero("InvertedDoublePendulum-rapier", 0);
    assert!(term && t < 200, "InvertedDoublePendulum ended at {t}");
}

#[test]
fn walkers_fall_and_become_unhealthy_under_zero_action() {
    for id in ["Hopper-rapier", "Walker2d-rapier"] {
        let (t, term, _) = run_zero(id, 1);
        assert!(term && t < 1000, "{id} ended at {t} terminated={term}");
    }
    let mut env = HopperEnv::new();
    env.reset(Some(1)).unwrap();
    loop {
        let s = env.step(Action::Continuous(&[0.0; 3])).unwrap();
        if s.terminated {
            assert_eq!(env.reward_terms().survive, 0.0);
            assert!(!rapier::Hopper::is_healthy(env.qpos(), env.qvel()));
            break;
        }
        assert_eq!(env.reward_terms().survive, 1.0);
    }
}

#[test]
fn cheetah_stays_roughly_in_place_under_zero_action() {
    let mut env = HalfCheetahEnv::new();
    env.reset(Some(2)).unwrap();
    let a = [0.0f32; 6];
    for _ in 0..1000 {
        let s = env.step(Action::Continuous(&a)).unwrap();
        assert!(!s.terminated);
        let q = env.qpos();
        assert!(q[0].abs() < 0.5, "x drifted to {}", q[0]);
        assert!(q[1] > -0.5 && q[1] < 0.3, "rootz {}", q[1]);
    }
    // at rest on the floor by then
    assert!(
        env.qvel().iter().all(|v| v.abs() < 0.05),
        "{:?}",
        env.qvel()
    );
}

#[test]
fn ant_stands_and_reports_contact_forces() {
    let mut env = AntEnv::new();
    env.reset(Some(3)).unwrap();
    let a = [0.0f32; 8];
    let mut last = Vec::new();
    for _ in 0..100 {
        let s = env.step(Action::Continuous(&a)).unwrap();
        assert!(!s.terminated);
        last = s.obs;
    }
    let z = env.qpos()[2];
    assert!(z > 0.2 && z < 1.0, "torso z {z}");
    let cf = &last[27..];
    assert_eq!(cf.len(), 78);
    assert!(cf.iter().all(|x| (-1.0..=1.0).contains(x)));
    assert!(cf.iter().any(|x| *x != 0.0), "feet touch the floor");
    assert!(env.reward_terms().contact < 0.0);
}

#[test]
fn reacher_and_swimmer_do_not_terminate() {
    let (t, term, _) = run_zero("Reacher-rapier", 0);
    assert!(!term && t == 50);
    let (t, term, _) = run_zero("Swimmer-rapier", 0);
    assert!(!term && t == 1000);
}

fn check_terms<T: Task>(seed: u64, steps: usize) {
    let mut env = MujocoEnv::<T>::new();
    let mut rng = StdRng::seed_from_u64(seed);
    env.reset(Some(seed)).unwrap();
    for _ in 0..steps {
        let a = env.action_space().sample(&mut rng);
        let s = env.step(Action::Continuous(&a)).unwrap();
        let terms = env.reward_terms();
        assert_eq!(s.reward, terms.total(), "{}", T::ID);
        let ctrl: f64 = a.iter().map(|x| f64::from(*x) * f64::from(*x)).sum();
        assert!(
            terms.ctrl <= 0.0 && (ctrl == 0.0 || terms.ctrl < 0.0) || T::ID.contains("Pendulum")
        );
        if s.done() {
            env.reset(None).unwrap();
        }
    }
}

#[test]
fn reward_terms_add_up_to_the_reward() {
    check_terms::<rapier::InvertedPendulum>(0, 200);
    check_terms::<rapier::InvertedDoublePendulum>(0, 200);
    check_terms::<rapier::Reacher>(0, 200);
    check_terms::<rapier::Swimmer>(0, 200);
    check_terms::<rapier::Hopper>(0, 200);
    check_terms::<rapier::HalfCheetah>(0, 200);
    check_terms::<rapier::Walker2d>(0, 200);
    check_terms::<rapier::Ant>(0, 200);
    check_terms::<rapier::Pusher>(0, 200);
    check_terms::<rapier::Humanoid>(0, 200);
    check_terms::<rapier::HumanoidStandup>(0, 200);
}

#[test]
fn reward_weights_follow_gymnasium() {
    // HalfCheetah: forward - 0.1 * |a|^2
    let mut env = HalfCheetahEnv::new();
    env.reset(Some(0)).unwrap();
    let a = [0.5f32; 6];
    env.step(Action::Continuous(&a)).unwrap();
    assert!((env.reward_terms().ctrl + 0.1 * 6.0 * 0.25).abs() < 1e-9);
    // Hopper: 1e-3, healthy 1
    let mut env = HopperEnv::new();
    env.reset(Some(0)).unwrap();
    env.step(Action::Continuous(&[1.0, -1.0, 1.0])).unwrap();
    assert!((env.reward_terms().ctrl + 3e-3).abs() < 1e-12);
    assert_eq!(env.reward_terms().survive, 1.0);
    // Ant: 0.5
    let mut env = AntEnv::new();
    env.reset(Some(0)).unwrap();
    env.step(Action::Continuous(&[1.0; 8])).unwrap();
    assert!((env.reward_terms().ctrl + 4.0).abs() < 1e-12);
    // Reacher: distance is minus the fingertip-target distance
    let mut env = ReacherEnv::new();
    let obs = env.reset(Some(0)).unwrap();
    assert!(obs[8].hypot(obs[9]) > 0.0);
    env.step(Action::Continuous(&[0.0, 0.0])).unwrap();
    assert!(env.reward_terms().distance < 0.0);
    let g = env.task().goal;
    assert!(g[0].hypot(g[1]) < 0.2);
}

fn trajectory(id: &str, seed: u64, steps: usize) -> Vec<(Vec<f32>, f64, bool)> {
    let mut env = make(id).unwrap();
    let mut rng = StdRng::seed_from_u64(seed + 100);
    let mut out = vec![(env.reset(Some(seed)).unwrap(), 0.0, false)];
    for _ in 0..steps {
        let a = env.action_space().sample(&mut rng);
        let s = env.step(Action::Continuous(&a)).unwrap();
        let done = s.done();
        out.push((s.obs, s.reward, done));
        if done {
            out.push((env.reset(None).unwrap(), 0.0, false));
        }
    }
    out
}

#[test]
fn deterministic_under_a_seed() {
    for (id, ..) in TASKS {
        let a = trajectory(id, 7, 120);
        let b = trajectory(id, 7, 120);
        assert_eq!(a, b, "{id}");
        let c = trajectory(id, 8, 5);
        assert_ne!(a[0].0, c[0].0, "{id}: seeds 7 and 8 give the same reset");
    }
}

#[test]
fn reset_does_not_depend_on_history() {
    for (id, ..) in TASKS {
        let mut env = make(id).unwrap();
        let fresh = env.reset(Some(5)).unwrap();
        let mut rng = StdRng::seed_from_u64(1);
        for _ in 0..20 {
            let a = env.action_space().sample(&mut rng);
            if env.step(Action::Continuous(&a)).unwrap().done() {
                break;
            }
        }
        assert_eq!(env.reset(Some(5)).unwrap(), fresh, "{id}");
        let a = zeros(&*env);
        let s1 = env.step(Action::Continuous(&a)).unwrap();
        let mut env2 = make(id).unwrap();
        env2.reset(Some(5)).unwrap();
        let s2 = env2.step(Action::Continuous(&a)).unwrap();
        assert_eq!(s1, s2, "{id}: first step after reset");
    }
}

#[test]
fn out_of_range_actions_are_clipped_for_the_physics() {
    let mut a = HopperEnv::new();
    let mut b = HopperEnv::new();
    a.reset(Some(0)).unwrap();
    b.reset(Some(0)).unwrap();
    let sa = a.step(Action::Continuous(&[5.0, -7.0, 1.0])).unwrap();
    let sb = b.step(Action::Continuous(&[1.0, -1.0, 1.0])).unwrap();
    assert_eq!(sa.obs, sb.obs);
    // the control cost uses the action as passed, as Gymnasium's does
    assert!((a.reward_terms().ctrl + 1e-3 * 75.0).abs() < 1e-12);
    assert!((b.reward_terms().ctrl + 1e-3 * 3.0).abs() < 1e-12);
}

#[test]
fn bad_actions_and_order_errors() {
    for (id, ..) in TASKS {
        let mut env = make(id).unwrap();
        let a = zeros(&*env);
        assert!(matches!(
            env.step(Action::Continuous(&a)),
            Err(EnvError::ResetNeeded { .. })
        ));
        env.reset(Some(0)).unwrap();
        let long = vec![0.0; a.len() + 1];
        assert!(matches!(
            env.step(Action::Continuous(&long)),
            Err(EnvError::ActionLength { .. })
        ));
        let mut nan = a.clone();
        nan[0] = f32::NAN;
        assert!(matches!(
            env.step(Action::Continuous(&nan)),
            Err(EnvError::NanAction { index: 0, .. })
        ));
        assert!(matches!(
            env.step(Action::Discrete(0)),
            Err(EnvError::ActionKind { .. })
        ));
        // the env still works after rejected actions
        env.step(Action::Continuous(&a)).unwrap();
        let mut buf = vec![0.0; 3];
        assert!(matches!(
            env.step_into(Action::Continuous(&a), &mut buf),
            Err(EnvError::BufferLength { .. })
        ));
    }
    // stepping after termination
    let mut env = make("InvertedPendulum-rapier").unwrap();
    env.reset(Some(0)).unwrap();
    while !env.step(Action::Continuous(&[0.0])).unwrap().terminated {}
    assert!(matches!(
        env.step(Action::Continuous(&[0.0])),
        Err(EnvError::EpisodeEnded { .. })
    ));
}

#[test]
fn time_limit_truncates_at_1000_steps() {
    for id in ["HalfCheetah-rapier", "Swimmer-rapier"] {
        let mut env = make(id).unwrap();
        env.reset(Some(0)).unwrap();
        let a = zeros(&*env);
        for t in 1..=1000 {
            let s = env.step(Action::Continuous(&a)).unwrap();
            assert_eq!(s.truncated, t == 1000, "{id} step {t}");
            assert!(!s.terminated);
        }
        assert!(matches!(
            env.step(Action::Continuous(&a)),
            Err(EnvError::EpisodeEnded { .. })
        ));
    }
    let (t, term, _) = run_zero("Reacher-rapier", 0);
    assert_eq!((t, term), (50, false));
}

#[test]
fn state_round_trip() {
    for (id, ..) in TASKS {
        let mut env = make(id).unwrap();
        env.reset(Some(4)).unwrap();
        let a = zeros(&*env);
        env.step(Action::Continuous(&a)).unwrap();
        let s = env.state().unwrap();
        let mut other = make(id).unwrap();
        other.reset(Some(9)).unwrap();
        other.set_state(&s).unwrap();
        let back = other.state().unwrap();
        for (x, y) in s.iter().zip(&back) {
            assert!((x - y).abs() < 1e-4, "{id}: {s:?} vs {back:?}");
        }
        assert!(matches!(
            other.set_state(&s[1..]),
            Err(EnvError::InvalidState { .. })
        ));
    }
}

#[test]
fn reset_noise_scales() {
    // Hopper: qpos0 + U(-5e-3, 5e-3); HalfCheetah: qpos0 + U(-0.1, 0.1)
    let mut h = HopperEnv::new();
    h.reset(Some(11)).unwrap();
    let q0 = [0.0, 1.25, 0.0, 0.0, 0.0, 0.0];
    for (q, r) in h.qpos().iter().zip(q0) {
        assert!((q - r).abs() <= 5.01e-3, "{q} vs {r}");
    }
    let mut c = HalfCheetahEnv::new();
    c.reset(Some(11)).unwrap();
    assert!(c.qpos().iter().all(|q| q.abs() <= 0.1001));
    assert!(c.qpos().iter().any(|q| q.abs() > 5e-3));
}

/// A positive control accelerates its joint in the joint's positive direction
/// (MuJoCo: `qfrc_actuator = gear * ctrl` along the joint axis).
#[test]
fn motors_drive_their_joint_positively() {
    fn check<T: Task>(motor: usize, dof: usize) {
        let mut env = MujocoEnv::<T>::new();
        let n = env.action_space().dim();
        let mut plus = vec![0.0f32; n];
        plus[motor] = 1.0;
        let mut minus = vec![0.0f32; n];
        minus[motor] = -1.0;
        env.reset(Some(0)).unwrap();
        env.step(Action::Continuous(&plus)).unwrap();
        let vp = env.qvel()[dof];
        env.reset(Some(0)).unwrap();
        env.step(Action::Continuous(&minus)).unwrap();
        let vm = env.qvel()[dof];
        assert!(vp > vm + 1e-3, "{} motor {motor}: {vp} vs {vm}", T::ID);
    }
    check::<rapier::InvertedPendulum>(0, 0);
    check::<rapier::Reacher>(0, 0);
    check::<rapier::Reacher>(1, 1);
    check::<rapier::Swimmer>(0, 3);
    check::<rapier::Hopper>(0, 3);
    check::<rapier::Hopper>(2, 5);
    check::<rapier::HalfCheetah>(0, 3);
    check::<rapier::HalfCheetah>(5, 8);
    check::<rapier::Walker2d>(3, 6);
    check::<rapier::Ant>(0, 12);
    check::<rapier::Ant>(2, 6);
    check::<rapier::Pusher>(0, 0);
    check::<rapier::Pusher>(6, 6);
    check::<rapier::Humanoid>(0, 7);
    check::<rapier::Humanoid>(6, 12);
    check::<rapier::Humanoid>(16, 22);
}

/// Pusher: the object starts where Gymnasium puts it, and the wrist capsules
/// push it when they overlap it.
#[test]
fn pusher_reset_and_contact() {
    let mut env = PusherEnv::new();
    let obs = env.reset(Some(3)).unwrap();
    let c = env.task().cylinder_pos;
    assert!((-0.3..=0.0).contains(&c[0]) && (-0.2..=0.2).contains(&c[1]));
    assert!(c[0].hypot(c[1]) > 0.17);
    // object com = body pos (0.45, -0.05, -0.275) + (slidex, slidey)
    assert!((f64::from(obs[17]) - (0.45 + c[1])).abs() < 1e-5);
    assert!((f64::from(obs[18]) - (-0.05 + c[0])).abs() < 1e-5);
    assert!((f64::from(obs[20]) - 0.45).abs() < 1e-5 && (f64::from(obs[22]) + 0.323).abs() < 1e-5);
    // lower the wrist (shoulder lift 0.3915 rad) onto the object's height and
    // put the object on the wrist's cross bar
    let lift: f64 = 0.3915;
    let wrist_x = 0.1 + 0.721 * lift.cos();
    let mut state = vec![0.0; 22];
    state[1] = lift;
    state[7] = -0.6 + 0.05; // obj_slidey
    state[8] = wrist_x - 0.45; // obj_slidex
    env.set_state(&state).unwrap();
    let before = env.qpos()[7..9].to_vec();
    for _ in 0..3 {
        env.step(Action::Continuous(&[0.0; 7])).unwrap();
    }
    let moved = (env.qpos()[7] - before[0]).hypot(env.qpos()[8] - before[1]);
    assert!(moved > 1e-3, "object moved {moved}");
    // and without the overlap it stays
    state[8] += 0.5;
    env.set_state(&state).unwrap();
    let before = env.qpos()[7..9].to_vec();
    env.step(Action::Continuous(&[0.0; 7])).unwrap();
    assert!((env.qpos()[8] - before[1]).abs() < 1e-9);
}

/// Swimmer: MuJoCo's inertia-box fluid model gives thrust to a travelling
/// wave (without the fluid the swimmer could not move its centre of mass).
#[test]
fn swimmer_swims_with_a_travelling_wave() {
    let swim = |phase: f64| {
        let mut env = SwimmerEnv::new();
        env.reset(Some(0)).unwrap();
        let x0 = env.qpos()[0];
        for t in 0..300 {
            let w = 2.0 * std::f64::consts::PI * f64::from(t) * env.dt() / 1.0;
            let a = [w.sin() as f32, (w + phase).sin() as f32];
            env.step(Action::Continuous(&a)).unwrap();
        }
        env.qpos()[0] - x0
    };
    // a wave running from head to tail pushes the swimmer forward (+x);
    // the opposite wave does far less
    let (forward, backward) = (swim(-1.2), swim(1.2));
    assert!(forward > 0.5, "{forward}");
    assert!(forward > backward + 0.5, "{forward} {backward}");
}

/// Humanoid: MuJoCo's `cinert` of the torso at `qpos0` (from MuJoCo 3's
/// `mj_forward` on Gymnasium's humanoid.xml), the 348-long observation, and a
/// fall under zero action.
#[test]
fn humanoid_com_inertia_and_fall() {
    let mut env = HumanoidEnv::new();
    env.reset(Some(0)).unwrap();
    let mut state = vec![0.0; 24 + 23];
    state[2] = 1.4;
    state[3] = 1.0;
    let obs = env.set_state(&state).unwrap();
    let mujoco = [
        2.30293663,
        2.28652457,
        0.04393848,
        0.0,
        0.07270624,
        0.0,
        -0.15584402,
        0.0,
        4.35557169,
        8.90746237,
    ];
    let ours = &obs[45..55];
    for (k, (a, b)) in ours.iter().zip(mujoco).enumerate() {
        assert!(
            (f64::from(*a) - b).abs() < 0.02 * b.abs().max(1.0),
            "cinert[{k}] {a} vs {b}"
        );
    }
    env.reset(Some(0)).unwrap();
    let a = [0.0f32; 17];
    let mut t = 0;
    loop {
        t += 1;
        let s = env.step(Action::Continuous(&a)).unwrap();
        assert!(s.obs.iter().all(|x| x.is_finite()));
        if s.terminated {
            break;
        }
        assert!(t < 1000, "humanoid did not fall");
    }
    assert!(env.qpos()[2] <= 1.0);
}

/// HumanoidStandup: lying on the floor, zero action keeps it down (never
/// terminated), and the reward is the height over the MuJoCo timestep plus 1.
#[test]
fn humanoid_standup_lies_and_is_rewarded_for_height() {
    let mut env = HumanoidStandupEnv::new();
    env.reset(Some(0)).unwrap();
    let a = [0.0f32; 17];
    for _ in 0..200 {
        let s = env.step(Action::Continuous(&a)).unwrap();
        assert!(!s.terminated);
        assert!(s.obs.iter().all(|x| x.is_finite()));
    }
    let z = env.qpos()[2];
    assert!(z > 0.0 && z < 0.4, "torso z {z}");
    let t = env.reward_terms();
    assert!((t.forward - z / 0.003).abs() < 1e-9 && t.survive == 1.0);
}
