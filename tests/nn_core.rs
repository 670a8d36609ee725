//! Integration tests of `hirl::nn`: gradients, training, optimiser,
//! target updates, initialisation, checkpoints and heads.

use dfdx::prelude::*;

use hirl::nn::{self, Adam, AdamConfig, HasParams, Linear};
use hirl::nn::{Activation, Init, Mlp, NetSpec, T2};

fn dev() -> Cpu {
    Cpu::default()
}

fn params_flat<N: HasParams>(n: &N) -> Vec<Vec<f32>> {
    n.params().iter().map(|p| p.to_vec()).collect()
}

/// Loss `mean((f(x) - y)^2)` computed in f64 from an untaped forward pass.
fn loss_f64(net: &Mlp, x: &T2, y: &[f32]) -> f64 {
    let out = net.forward(x.clone()).unwrap().as_vec();
    out.iter()
        .zip(y)
        .map(|(&o, &t)| (f64::from(o) - f64::from(t)).powi(2))
        .sum::<f64>()
        / y.len() as f64
}

#[test]
fn gradients_match_finite_differences() {
    let dev = dev();
    let mut rng = nn::seeded_rng(7);
    let spec = NetSpec::new(vec![5, 4])
        .activation(Activation::Tanh)
        .init(Init::TorchDefault);
    let mut net = Mlp::new(&dev, 3, 2, &spec, Activation::Tanh, &mut rng).unwrap();
    let x: T2 = dev.sample_normal_like(&(6, 3));
    let y: Vec<f32> = (0..12).map(|i| (i as f32 * 0.37).sin() * 0.5).collect();
    // analytic
    let out = net.forward(x.leaky_trace()).unwrap().reshape_like(&(12,));
    let loss = nn::mse_to_target(out, &y).unwrap();
    let mut grads = dfdx::tensor_ops::Backward::backward(loss);
    let analytic: Vec<Vec<f32>> = net
        .params()
        .iter()
        .map(|p| p.grad(&mut grads).unwrap().to_vec())
        .collect();
    // numeric, central differences
    let h = 1e-2f32;
    let base = params_flat(&net);
    let mut worst = 0.0f64;
    for (pi, vals) in base.iter().enumerate() {
        for j in 0..vals.len() {
            let mut eval = |delta: f32| {
                let mut v = vals.clone();
                v[j] += delta;
                net.params_mut()[pi].copy_from(&v);
                let l = loss_f64(&net, &x, &y);
                net.params_mut()[pi].copy_from(vals);
                l
            };
            let num = (eval(h) - eval(-h)) / (2.0 * f64::from(h));
            let an = f64::from(analytic[pi][j]);
            let err = (num - an).abs() / (1e-3 + num.abs().max(an.abs()));
            worst = worst.max(err);
        }
    }
    assert!(worst < 2e-2, "worst relative gradient error {worst}");
}

#[test]
fn mlp_regresses_sine() {
    // Fit y = sin(2x) on [-1.5, 1.5]. Var(y) is about 0.49 there, so an MSE
    // below 0.01 means more than 98% of the variance is explained.
    let dev = dev();
    let mut rng = nn::seeded_rng(1);
    let spec = NetSpec::new(vec![32, 32]).activation(Activation::Tanh);
    let mut net = Mlp::new(&dev, 1, 1, &spec, Activation::Identity, &mut rng).unwrap();
    let mut opt = Adam::new(AdamConfig::new(3e-3).unwrap(), &net);
    let n = 128;
    let xs: Vec<f32> = (0..n)
        .map(|i| -1.5 + 3.0 * i as f32 / (n - 1) as f32)
        .collect();
    let ys: Vec<f32> = xs.iter().map(|x| (2.0 * x).sin()).collect();
    let x = nn::tensor2(&dev, &xs, n, 1).unwrap();
    let mut last = f32::MAX;
    for _ in 0..1500 {
        let out = net.forward(x.leaky_trace()).unwrap().reshape_like(&(n,));
        let loss = nn::mse_to_target(out, &ys).unwrap();
        last = loss.array();
        let mut g = dfdx::tensor_ops::Backward::backward(loss);
        opt.step(&mut net, &mut g).unwrap();
    }
    assert!(last < 0.01, "final MSE {last}");
}

#[test]
fn adam_first_step_and_quadratic_convergence() {
    let dev = dev();
    let mut rng = nn::seeded_rng(3);
    let mut lin = Linear::new(&dev, 3, 2, Init::TorchDefault, &mut rng).unwrap();
    let c: Vec<f32> = vec![0.5, -1.0, 2.0, 0.0, 1.5, -0.25];
    let ct = nn::tensor2(&dev, &c, 3, 2).unwrap();
    let lr = 0.01;
    let mut opt = Adam::new(AdamConfig::new(lr).unwrap().eps(1e-8), &lin);
    let before = lin.weight().as_vec();
    let quad = |lin: &Linear| {
        let d = lin.weight().leaky_trace() - ct.clone();
        d.square().sum()
    };
    let mut g = dfdx::tensor_ops::Backward::backward(quad(&lin));
    opt.step(&mut lin, &mut g).unwrap();
    // First bias-corrected Adam step moves each weight by lr * sign(grad).
    for ((b, a), t) in before.iter().zip(lin.weight().as_vec()).zip(&c) {
        let expected = b - lr * (b - t).signum();
        assert!((a - expected).abs() < 1e-6, "{a} vs {expected}");
    }
    for _ in 0..3000 {
        let mut g = dfdx::tensor_ops::Backward::backward(quad(&lin));
        opt.step(&mut lin, &mut g).unwrap();
    }
    for (a, t) in lin.weight().as_vec().iter().zip(&c) {
        assert!((a - t).abs() < 1e-2, "{a} vs target {t}");
    }
    assert_eq!(opt.state().step, 3001);
}

#[test]
fn adam_config_validation() {
    assert!(AdamConfig::new(0.0).is_err());
    assert!(AdamConfig::new(-1.0).is_err());
    assert!(AdamConfig::new(f32::NAN).is_err());
    assert!(AdamConfig::new(1e-3)
        .unwrap()
        .betas(1.0, 0.9)
        .validate()
        .is_err());
    assert!(AdamConfig::new(1e-3).unwrap().eps(0.0).validate().is_err());
}

#[test]
fn polyak_tau_one_equals_hard_copy_and_half_averages() {
    let dev = dev();
    let spec = NetSpec::new(vec![8]);
    let src = Mlp::new(
        &dev,
        3,
        2,
        &spec,
        Activation::Identity,
        &mut nn::seeded_rng(1),
    )
    .unwrap();
    let t0 = Mlp::new(
        &dev,
        3,
        2,
        &spec,
        Activation::Identity,
        &mut nn::seeded_rng(2),
    )
    .unwrap();
    let mut hard = t0.clone();
    nn::hard_update(&mut hard, &src).unwrap();
    let mut soft = t0.clone();
    nn::polyak_update(&mut soft, &src, 1.0).unwrap();
    assert_eq!(params_flat(&hard), params_flat(&src));
    assert_eq!(params_flat(&soft), params_flat(&hard));
    let mut half = t0.clone();
    nn::polyak_update(&mut half, &src, 0.5).unwrap();
    for ((h, s), t) in params_flat(&half)
        .iter()
        .flatten()
        .zip(params_flat(&src).iter().flatten())
        .zip(params_flat(&t0).iter().flatten())
    {
        assert!((h - 0.5 * (s + t)).abs() < 1e-6);
    }
    assert!(nn::polyak_update(&mut half, &src, 0.0).is_err());
    assert!(nn::polyak_update(&mut half, &src, 1.5).is_err());
    let other = Mlp::new(
        &dev,
        3,
        2,
        &NetSpec::new(vec![9]),
        Activation::Identity,
        &mut nn::seeded_rng(1),
    )
    .unwrap();
    assert!(nn::hard_update(&mut half, &other).is_err());
}

fn gram(w: &[f32], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
    // by_rows: G = W W^T (rows x rows); else G = W^T W (cols x cols)
    let k = if by_rows { rows } else { cols };
    let mut g = vec![0.0f64; k * k];
    for a in 0..k {
        for b in 0..k {
            g[a * k + b] = if by_rows {
                (0..cols)
                    .map(|j| f64::from(w[a * cols + j]) * f64::from(w[b * cols + j]))
                    .sum()
            } else {
                (0..rows)
                    .map(|i| f64::from(w[i * cols + a]) * f64::from(w[i * cols + b]))
                    .sum()
            };
        }
    }
    g
}

#[test]
fn orthogonal_init_is_orthonormal() {
    let dev = dev();
    let mut rng = nn::seeded_rng(11);
    for &(i, o, gain) in &[
        (8usize, 4usize, 1.0f32),
        (4, 8, 1.0),
        (64, 64, 2.0),
        (128, 2, 1.0),
    ] {
        let l = Linear::new(&dev, i, o, Init::Orthogonal { gain }, &mut rng).unwrap();
        assert!(l.bias().as_vec().iter().all(|&b| b == 0.0));
        // PyTorch layout W_pt = W^T is (out, in). Its rows are orthonormal
        // when out <= in, i.e. our stored (in, out) W has orthonormal columns.
        let w = l.weight().as_vec();
        let (g, k) = if o <= i {
            (gram(&w, i, o, false), o)
        } else {
            (gram(&w, i, o, true), i)
        };
        let g2 = f64::from(gain * gain);
        for a in 0..k {
            for b in 0..k {
                let e = if a == b { g2 } else { 0.0 };
                assert!(
                    (g[a * k + b] - e).abs() < 1e-4,
                    "({i},{o}) G[{a},{b}] = {}",
                    g[a * k + b]
                );
            }
        }
    }
}

#[test]
fn same_seed_same_network() {
    let dev = dev();
    let spec = NetSpec::new(vec![16, 16]);
    let a = Mlp::new(
        &dev,
        4,
        2,
        &spec,
        Activation::Identity,
        &mut nn::seeded_rng(5),
    )
    .unwrap();
    let b = Mlp::new(
        &dev,
        4,
        2,
        &spec,
        Activation::Identity,
        &mut nn::seeded_rng(5),
    )
    .unwrap();
    let c = Mlp::new(
        &dev,
        4,
        2,
        &spec,
        Activation::Identity,
        &mut nn::seeded_rng(6),
    )
    .unwrap();
    assert_eq!(params_flat(&a), params_flat(&b));
    assert_ne!(params_flat(&a), params_flat(&c));
    assert_eq!(nn::num_params(&a), 4 * 16 + 16 + 16 * 16 + 16 + 16 * 2 + 2);
}

#[test]
fn save_load_round_trip_and_adam_state() {
    let dev = dev();
    let spec = NetSpec::new(vec![8, 8]);
    let mut a = nn::QNetwork::new(&dev, 4, 3, &spec, &mut nn::seeded_rng(1)).unwrap();
    let mut b = nn::QNetwork::new(&dev, 4, 3, &spec, &mut nn::seeded_rng(2)).unwrap();
    let dir = std::env::temp_dir().join(format!("hirl_nn_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("q.bin");
    nn::save_params(&a, &path).unwrap();
    nn::load_params(&mut b, &path).unwrap();
    assert_eq!(params_flat(&a), params_flat(&b));
    // Adam state
    let mut opt = Adam::new(AdamConfig::new(1e-3).unwrap(), &a);
    let x: T2 = dev.sample_normal_like(&(5, 4));
    let loss = a.forward(x.leaky_trace()).unwrap().square().mean();
    let mut g = dfdx::tensor_ops::Backward::backward(loss);
    opt.step(&mut a, &mut g).unwrap();
    let mut buf = Vec::new();
    opt.write_state(&mut buf).unwrap();
    let mut opt2 = Adam::new(AdamConfig::new(1e-3).unwrap(), &a);
    opt2.read_state(&mut buf.as_slice()).unwrap();
    assert_eq!(opt.state(), opt2.state());
    // layout mismatch is an error, not a panic
    let mut small = nn::QNetwork::new(&dev, 4, 2, &spec, &mut nn::seeded_rng(1)).unwrap();
    assert!(nn::load_params(&mut small, &path).is_err());
    assert!(nn::read_params(&mut small, &mut &b"garbage!"[..]).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dueling_is_value_plus_centred_advantage() {
    let dev = dev();
    let spec = NetSpec::new(vec![16, 8]);
    let net = nn::DuelingQNetwork::new(&dev, 5, 4, &spec, &mut nn::seeded_rng(9)).unwrap();
    let x: T2 = dev.sample_normal_like(&(7, 5));
    let (q, v, a) = net.forward_parts(x).unwrap();
    let (q, v, a) = (q.as_vec(), v.as_vec(), a.as_vec());
    for r in 0..7 {
        let row = &a[r * 4..(r + 1) * 4];
        let mean: f32 = row.iter().sum::<f32>() / 4.0;
        for j in 0..4 {
            assert!((q[r * 4 + j] - (v[r] + row[j] - mean)).abs() < 1e-5);
        }
    }
    assert!(
        nn::DuelingQNetwork::new(&dev, 5, 4, &NetSpec::new(vec![]), &mut nn::seeded_rng(0))
            .is_err()
    );
}

#[test]
fn categorical_helpers() {
    let dev = dev();
    let logits = nn::tensor2(&dev, &[1.0, 2.0, 3.0, 0.0, 0.0, 0.0], 2, 3).unwrap();
    let p = nn::softmax(logits.clone()).as_vec();
    let z: f32 = [1f32, 2., 3.].iter().map(|v| v.exp()).sum();
    assert!((p[2] - 3f32.exp() / z).abs() < 1e-6);
    let lp = nn::log_softmax(logits.clone()).as_vec();
    assert!((lp[0] - (1.0 - z.ln())).abs() < 1e-5);
    let h = nn::entropy(logits.clone()).as_vec();
    assert!((h[1] - 3f32.ln()).abs() < 1e-5);
    let expected_h0: f32 = -(0..3).map(|j| p[j] * lp[j]).sum::<f32>();
    assert!((h[0] - expected_h0).abs() < 1e-5);
    let g = nn::gather(logits.clone(), &[2, 0]).unwrap().as_vec();
    assert_eq!(g, vec![3.0, 0.0]);
    assert!(nn::gather(logits.clone(), &[3, 0]).is_err());
    assert!(nn::gather(logits, &[0]).is_err());
    assert_eq!(
        nn::argmax_rows(&[1.0, 5.0, 2.0, 7.0, 7.0, 0.0], 3).unwrap(),
        vec![1, 0]
    );
    assert!(nn::argmax_rows(&[1.0, 2.0], 0).is_err());
    assert!(nn::tensor2(&dev, &[1.0; 5], 2, 3).is_err());
}

#[test]
fn squashed_gaussian_log_prob_matches_formula() {
    let dev = dev();
    let actor = nn::SquashedGaussianActor::new(
        &dev,
        3,
        2,
        &NetSpec::new(vec![16, 16]),
        &mut nn::seeded_rng(4),
    )
    .unwrap();
    let obs: T2 = dev.sample_normal_like(&(5, 3));
    let eps: T2 = dev.sample_normal_like(&(5, 2));
    let (mean, log_std) = actor.mean_log_std(obs.clone()).unwrap();
    let (a, lp) = actor.sample(obs.clone(), &eps).unwrap();
    let (m, ls, e, a, lp) = (
        mean.as_vec(),
        log_std.as_vec(),
        eps.as_vec(),
        a.as_vec(),
        lp.as_vec(),
    );
    for (r, &lp_r) in lp.iter().enumerate() {
        let mut want = 0.0f64;
        for j in 0..2 {
            let k = r * 2 + j;
            let std = f64::from(ls[k]).exp();
            let u = f64::from(m[k]) + std * f64::from(e[k]);
            assert!((u.tanh() - f64::from(a[k])).abs() < 1e-5);
            let logn = -0.5 * f64::from(e[k]).powi(2)
                - f64::from(ls[k])
                - 0.5 * (2.0 * std::f64::consts::PI).ln();
            want += logn - (1.0 - u.tanh().powi(2) + 1e-6).ln();
        }
        assert!((want - f64::from(lp_r)).abs() < 1e-3, "{want} vs {lp_r}");
    }
    // gradients flow to the actor through the sample
    let (a, lp) = actor.sample(obs.leaky_trace(), &eps).unwrap();
    let loss = (a.sum::<(usize,), dfdx::shapes::Axis<1>>() + lp).mean();
    let mut g = dfdx::tensor_ops::Backward::backward(loss);
    assert!(nn::grad_norm(&actor, &mut g).unwrap() > 0.0);
}

#[test]
fn twin_q_deterministic_actor_and_clipping() {
    let dev = dev();
    let spec = NetSpec::new(vec![32, 32]);
    let actor = nn::DeterministicActor::new(&dev, 3, 2, &spec, &mut nn::seeded_rng(1)).unwrap();
    let critic = nn::TwinQ::new(&dev, 3, 2, &spec, &mut nn::seeded_rng(2)).unwrap();
    let obs: T2 = dev.sample_normal_like(&(6, 3));
    let act = actor.forward(obs.leaky_trace()).unwrap();
    assert!(act.as_vec().iter().all(|v| v.abs() <= 1.0));
    let obs_t: Tensor<(usize, usize), f32, Cpu, OwnedTape<f32, Cpu>> = obs.retaped();
    let q1 = critic.forward_q1(obs_t, act).unwrap();
    let loss = q1.mean().negate();
    let mut g = dfdx::tensor_ops::Backward::backward(loss);
    let norm = nn::grad_norm(&actor, &mut g).unwrap();
    assert!(norm > 0.0);
    let pre = nn::clip_grad_norm(&actor, &mut g, norm / 4.0).unwrap();
    assert!((pre - norm).abs() < 1e-6);
    let post = nn::grad_norm(&actor, &mut g).unwrap();
    assert!((post - norm / 4.0).abs() < 1e-3 * norm);
    assert!(nn::clip_grad_norm(&actor, &mut g, 0.0).is_err());
    let (a, b) = critic
        .forward(obs.clone(), dev.sample_normal_like(&(6, 2)))
        .unwrap();
    assert_eq!(a.shape().0, 6);
    assert_eq!(b.shape().0, 6);
}

#[test]
fn invalid_specs_are_errors() {
    let dev = dev();
    let mut rng = nn::seeded_rng(0);
    assert!(Mlp::new(
        &dev,
        4,
        2,
        &NetSpec::new(vec![64, 0]),
        Activation::Identity,
        &mut rng
    )
    .is_err());
    assert!(Mlp::new(
        &dev,
        0,
        2,
        &NetSpec::new(vec![64]),
        Activation::Identity,
        &mut rng
    )
    .is_err());
    assert!(Mlp::new(
        &dev,
        4,
        0,
        &NetSpec::new(vec![64]),
        Activation::Identity,
        &mut rng
    )
    .is_err());
    assert!(Mlp::new(
        &dev,
        4,
        2,
        &NetSpec::new(vec![8]).activation(Activation::LeakyReLU(-1.0)),
        Activation::Identity,
        &mut rng
    )
    .is_err());
    assert!(Mlp::new(
        &dev,
        4,
        2,
        &NetSpec::new(vec![8]).init(Init::Orthogonal { gain: -1.0 }),
        Activation::Identity,
        &mut rng
    )
    .is_err());
    let net = Mlp::new(
        &dev,
        4,
        2,
        &NetSpec::new(vec![8]).activation(Activation::LEAKY_RELU),
        Activation::Identity,
        &mut rng,
    )
    .unwrap();
    let wrong: T2 = dev.sample_normal_like(&(3, 5));
    assert!(net.forward(wrong).is_err());
    assert_eq!(net.forward_slice(&[0.0; 8], 2).unwrap().len(), 4);
}

#[test]
fn every_parameter_of_the_heads_receives_gradient() {
    let dev = dev();
    let spec = NetSpec::new(vec![16, 8]);
    let x: T2 = dev.sample_normal_like(&(9, 5));
    // dueling: value, advantage and trunk all get gradient through Q
    let duel = nn::DuelingQNetwork::new(&dev, 5, 3, &spec, &mut nn::seeded_rng(1)).unwrap();
    let q = duel.forward(x.leaky_trace()).unwrap();
    let loss = nn::gather(q, &[0, 1, 2, 0, 1, 2, 0, 1, 2])
        .unwrap()
        .square()
        .mean();
    let mut g = loss.backward();
    for (i, p) in duel.params().iter().enumerate() {
        let n: f32 = p.grad(&mut g).unwrap().iter().map(|v| v.abs()).sum();
        assert!(n > 0.0, "dueling parameter {i} has zero gradient");
    }
}

#[test]
fn greedy_actions_match_argmax() {
    let dev = dev();
    let spec = NetSpec::new(vec![8]);
    let q = nn::QNetwork::new(&dev, 2, 3, &spec, &mut nn::seeded_rng(1)).unwrap();
    let d = nn::DuelingQNetwork::new(&dev, 2, 3, &spec, &mut nn::seeded_rng(1)).unwrap();
    let obs = [0.3, -0.2, 1.0, 0.5, -1.0, 2.0];
    for (acts, qv) in [
        (
            q.greedy_actions(&obs, 3).unwrap(),
            q.forward(nn::tensor2(&dev, &obs, 3, 2).unwrap())
                .unwrap()
                .as_vec(),
        ),
        (
            d.greedy_actions(&obs, 3).unwrap(),
            d.forward(nn::tensor2(&dev, &obs, 3, 2).unwrap())
                .unwrap()
                .as_vec(),
        ),
    ] {
        for (r, &a) in acts.iter().enumerate() {
            let row = &qv[r * 3..r * 3 + 3];
            assert!(row.iter().all(|&v| v <= row[a]));
        }
    }
    assert!(q.greedy_actions(&obs, 2).is_err());
}

#[test]
fn target_copy_has_independent_gradients() {
    let dev = dev();
    let spec = NetSpec::new(vec![8]);
    let online = nn::QNetwork::new(&dev, 3, 2, &spec, &mut nn::seeded_rng(1)).unwrap();
    let target = nn::target_copy(&online);
    assert_eq!(params_flat(&online), params_flat(&target));
    let x: T2 = dev.sample_normal_like(&(4, 3));
    let alone = online.forward(x.leaky_trace()).unwrap().sum();
    let mut g1 = alone.backward();
    let both = online.forward(x.leaky_trace()).unwrap().sum()
        + target.forward(x.leaky_trace()).unwrap().sum();
    let mut g2 = both.backward();
    for p in online.params() {
        let a = p.grad(&mut g1).unwrap().to_vec();
        let b = p.grad(&mut g2).unwrap().to_vec();
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() < 1e-5,
                "target gradients leaked into online: {x} vs {y}"
            );
        }
    }
}

#[test]
fn adam_on_a_bare_vector_parameter() {
    // SAC-style temperature: minimise (log_alpha - 0.3)^2.
    let dev = dev();
    let mut log_alpha = nn::tensor1(&dev, &[0.0]);
    let mut opt = Adam::new(AdamConfig::new(0.05).unwrap(), &log_alpha);
    let target = nn::tensor1(&dev, &[0.3]);
    for _ in 0..500 {
        let loss = (log_alpha.leaky_trace() - target.clone()).square().sum();
        let mut g = loss.backward();
        opt.step(&mut log_alpha, &mut g).unwrap();
    }
    assert!((log_alpha.as_vec()[0] - 0.3).abs() < 1e-2);
}

/// `Activation::Tanh` runs on a vectorised `exp` (fast path): it must agree
/// with `f32::tanh`, in value and in gradient `1 - tanh^2` (from its output),
/// across the range, saturation included.
#[test]
fn tanh_activation_matches_f32_tanh() {
    let xs: Vec<f32> = (-2000..=2000).map(|i| i as f32 * 0.01).collect();
    let mut values = xs.clone();
    Activation::Tanh.apply_in_place(&mut values);
    let mut dy = vec![1.0f32; xs.len()];
    Activation::Tanh.backprop_in_place(&values, &mut dy);
    for (i, &xi) in xs.iter().enumerate() {
        let t = xi.tanh();
        assert!(
            (values[i] - t).abs() <= 2.5e-7,
            "tanh({xi}) = {} vs {t}",
            values[i]
        );
        assert!(
            (dy[i] - (1.0 - t * t)).abs() <= 1e-6,
            "tanh'({xi}) = {} vs {}",
            dy[i],
            1.0 - t * t
        );
        assert_eq!(Activation::Tanh.apply_scalar(xi), t);
    }
}

/// Adam and Polyak averaging on a network wide enough that its tensors
/// update on rayon's threads (a TD3 critic, 1.2e5 values): one thread and
/// two give the same bits, and every tensor follows the formulas (Adam's
/// first step, `tau * source + (1 - tau) * target`).
#[test]
fn adam_and_polyak_on_two_threads_are_the_one_thread_bits() {
    let dev = dev();
    let spec = NetSpec::new(vec![400, 300]);
    let net = |seed| {
        Mlp::new(
            &dev,
            4,
            1,
            &spec,
            Activation::Identity,
            &mut nn::seeded_rng(seed),
        )
        .unwrap()
    };
    let x = nn::tensor2(&dev, &vec![0.5f32; 32 * 4], 32, 4).unwrap();
    let (lr, tau) = (1e-3f32, 0.005f32);
    let mut results = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (mut online, mut target) = (net(1), net(2));
        let before = params_flat(&online);
        let target_before = params_flat(&target);
        let mut opt = Adam::new(AdamConfig::new(lr).unwrap().eps(1e-8), &online);
        let mut g = online
            .forward(x.leaky_trace())
            .unwrap()
            .square()
            .mean()
            .backward();
        let grads: Vec<Vec<f32>> = online
            .params()
            .iter()
            .map(|p| p.grad(&mut g).unwrap().to_vec())
            .collect();
        pool.install(|| {
            opt.step(&mut online, &mut g).unwrap();
            nn::polyak_update(&mut target, &online, tau).unwrap();
        });
        let (after, target_after) = (params_flat(&online), params_flat(&target));
        for (i, (a, (b, g))) in after.iter().zip(before.iter().zip(&grads)).enumerate() {
            for ((&a, &b), &g) in a.iter().zip(b).zip(g) {
                // First step: m_hat = g, v_hat = g^2, so the move is lr * g / (|g| + eps).
                let expected =
                    f64::from(b) - f64::from(lr) * f64::from(g) / (f64::from(g.abs()) + 1e-8);
                assert!(
                    (f64::from(a) - expected).abs() < 1e-6,
                    "tensor {i}: {a} vs {expected}"
                );
            }
            let blended: Vec<f32> = a
                .iter()
                .zip(&target_before[i])
                .map(|(&s, &t)| tau * s + (1.0 - tau) * t)
                .collect();
            assert_eq!(target_after[i], blended, "target tensor {i}");
        }
        assert!(grads.iter().all(|g| g.iter().any(|&v| v != 0.0)));
        results.push((after, target_after));
    }
    let bits = |v: &[Vec<f32>]| -> Vec<u32> { v.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&results[0].0), bits(&results[1].0), "Adam");
    assert_eq!(bits(&results[0].1), bits(&results[1].1), "Polyak");
}
