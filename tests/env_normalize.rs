//! RunningMeanStd and VecNormalize (SB3 semantics): convergence on known
//! streams, clipping, training switch, save/load round trip.

use hirl::env::{
    NormalizeConfig, NormalizeStats, RunningMeanStd, VecActions, VecEnv, VecNormalize,
};
use rand::{Rng, SeedableRng};

#[test]
fn running_mean_std_matches_the_exact_moments() {
    let mut rms = RunningMeanStd::new(2);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut all = Vec::new();
    for _ in 0..50 {
        let batch: Vec<f64> = (0..8)
            .flat_map(|_| [3.0 + 2.0 * rng.gen::<f64>(), -1.0 + 0.5 * rng.gen::<f64>()])
            .collect();
        rms.update(&batch);
        all.extend_from_slice(&batch);
    }
    for d in 0..2 {
        let xs: Vec<f64> = all.iter().skip(d).step_by(2).copied().collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        // the prior (mean 0, var 1, count 1e-4) shifts them by < 1e-5
        assert!((rms.mean[d] - mean).abs() < 1e-5, "mean {d}");
        assert!((rms.var[d] - var).abs() < 1e-5, "var {d}");
    }
    assert!((rms.count - 400.0 - 1e-4).abs() < 1e-9);
    // uniform(3, 5): mean 4, var 4/12; uniform(-1, -0.5): mean -0.75, var 0.25/12
    assert!((rms.mean[0] - 4.0).abs() < 0.1 && (rms.var[0] - 1.0 / 3.0).abs() < 0.05);
    assert!((rms.mean[1] + 0.75).abs() < 0.03 && (rms.var[1] - 0.25 / 12.0).abs() < 0.005);
}

#[test]
fn constant_stream_variance_vanishes() {
    let mut rms = RunningMeanStd::new(1);
    for _ in 0..1000 {
        rms.update(&[5.0f32]);
    }
    assert!((rms.mean[0] - 5.0).abs() < 1e-6);
    assert!(rms.var[0] < 1e-5, "{}", rms.var[0]);
}

#[test]
fn normalised_obs_are_standardised_and_clipped() {
    let venv = VecEnv::make("MountainCar-v0", 4).unwrap();
    let mut env = VecNormalize::new(venv, NormalizeConfig::default()).unwrap();
    env.reset(Some(0)).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let mut sum = [0.0f64; 2];
    let mut sq = [0.0f64; 2];
    let mut n = 0.0;
    for t in 0..2000 {
        let acts: Vec<usize> = (0..4).map(|_| rng.gen_range(0..3)).collect();
        let out = env.step(VecActions::Discrete(&acts)).unwrap();
        for x in &out.obs {
            assert!(x.abs() <= 10.0);
        }
        if t >= 1000 {
            for row in out.obs.chunks(2) {
                for d in 0..2 {
                    sum[d] += f64::from(row[d]);
                    sq[d] += f64::from(row[d]).powi(2);
                }
                n += 1.0;
            }
        }
        // rewards are the raw -1 divided by the return std, within the clip
        for (r, raw) in out.rewards.iter().zip(env.original_rewards()) {
            assert_eq!(*raw, -1.0);
            assert!(*r < 0.0 && *r >= -10.0);
        }
    }
    for d in 0..2 {
        let mean = sum[d] / n;
        let var = sq[d] / n - mean * mean;
        assert!(mean.abs() < 0.3, "dim {d}: mean {mean}");
        assert!((var - 1.0).abs() < 0.4, "dim {d}: var {var}");
    }
    assert!(env.stats().obs_rms.count > 8000.0);
}

#[test]
fn reward_scaling_uses_the_discounted_return_variance() {
    // CartPole rewards are all 1: the discounted return grows 1, 1.99, ...
    let venv = VecEnv::make("CartPole-v1", 1).unwrap();
    let cfg = NormalizeConfig::default().norm_obs(false).gamma(0.5);
    let mut env = VecNormalize::new(venv, cfg).unwrap();
    env.reset(Some(0)).unwrap();
    let mut rets = Vec::new();
    let mut r_acc = 0.0;
    for _ in 0..200 {
        let out = env.step(VecActions::Discrete(&[0])).unwrap();
        r_acc = r_acc * 0.5 + 1.0;
        rets.push(r_acc);
        let mut rms = RunningMeanStd::new(1);
        for x in &rets {
            rms.update(&[*x]);
        }
        let want = (1.0 / (rms.var[0] + 1e-8).sqrt()).clamp(-10.0, 10.0);
        assert!(
            (out.rewards[0] - want).abs() < 1e-9,
            "{} vs {want}",
            out.rewards[0]
        );
        if out.done(0) {
            r_acc = 0.0; // the return restarts at the episode end
        }
        // observations are untouched with norm_obs off
        assert_eq!(out.obs, env.original_obs());
    }
}

#[test]
fn evaluation_mode_freezes_statistics() {
    let venv = VecEnv::make("Acrobot-v1", 2).unwrap();
    let mut env = VecNormalize::new(venv, NormalizeConfig::default()).unwrap();
    env.reset(Some(3)).unwrap();
    for _ in 0..50 {
        env.step(VecActions::Discrete(&[0, 2])).unwrap();
    }
    env.set_training(false);
    let frozen = env.stats();
    for _ in 0..50 {
        env.step(VecActions::Discrete(&[2, 0])).unwrap();
    }
    env.reset(None).unwrap();
    assert_eq!(env.stats(), frozen);
}

#[test]
fn statistics_save_and_load_round_trip() {
    let venv = VecEnv::make("Pendulum-v1", 2).unwrap();
    let mut env = VecNormalize::new(venv, NormalizeConfig::default().gamma(0.9)).unwrap();
    env.reset(Some(1)).unwrap();
    for _ in 0..30 {
        env.step(VecActions::Continuous(&[1.0, -1.0])).unwrap();
    }
    let stats = env.stats();
    let dir = std::env::temp_dir().join(format!("hirl-env-normalize-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stats.json");
    env.save_stats(&path).unwrap();
    assert_eq!(NormalizeStats::load(&path).unwrap(), stats);

    let venv2 = VecEnv::make("Pendulum-v1", 2).unwrap();
    let mut env2 = VecNormalize::new(venv2, NormalizeConfig::default()).unwrap();
    env2.load_stats(&path).unwrap();
    assert_eq!(env2.stats(), stats);
    env.set_training(false);
    env2.set_training(false);
    assert_eq!(env.reset(Some(8)).unwrap(), env2.reset(Some(8)).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();

    // wrong dimension and a bad file are errors
    let venv3 = VecEnv::make("CartPole-v1", 1).unwrap();
    let mut env3 = VecNormalize::new(venv3, NormalizeConfig::default()).unwrap();
    assert!(env3.set_stats(stats).is_err());
    assert!(NormalizeStats::from_json("{").is_err());
    assert!(env3.load_stats(&dir.join("missing.json")).is_err());
}

#[test]
fn invalid_config_is_rejected_with_the_field_name() {
    let venv = VecEnv::make("CartPole-v1", 1).unwrap();
    let e = VecNormalize::new(venv, NormalizeConfig::default().gamma(1.5)).unwrap_err();
    assert!(e.to_string().contains("gamma"), "{e}");
    assert!(NormalizeConfig::default().clip_obs(0.0).validate().is_err());
    assert!(NormalizeConfig::default()
        .epsilon(f64::NAN)
        .validate()
        .is_err());
}
