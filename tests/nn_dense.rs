//! The fused layer op (`Linear::forward_with`: `act(x W + b)` in one tape
//! entry on the gemm 0.19 kernel) against a reference built from dfdx's own
//! ops (matmul, broadcast add, activation), for every activation: values,
//! and the gradients of the input, the weight and the bias; and the frozen
//! path, which must give the same input gradient and no parameter gradient.

use dfdx::prelude::*;

use hirl::nn::{self, Activation, HasParams, Init, Linear, NetSpec, TwinQ, Weights, T2};

const ACTIVATIONS: [Activation; 5] = [
    Activation::Identity,
    Activation::ReLU,
    Activation::Tanh,
    Activation::LeakyReLU(0.01),
    Activation::Sigmoid,
];

/// Reference `act(x W + b)` from dfdx's generic ops (tanh as f32 tanh).
fn reference<T: nn::Tp>(x: T2<T>, layer: &Linear, act: Activation) -> T2<T> {
    let shape = (x.shape().0, layer.out_dim());
    let y = x.matmul(layer.weight().retaped::<T>())
        + layer
            .bias()
            .retaped::<T>()
            .broadcast_like::<_, Axis<0>>(&shape);
    match act {
        Activation::Identity => y,
        Activation::ReLU => y.relu(),
        Activation::Tanh => y.tanh(),
        Activation::LeakyReLU(s) => dfdx::tensor_ops::leakyrelu(y, s),
        Activation::Sigmoid => y.sigmoid(),
    }
}

fn close(what: &str, got: &[f32], want: &[f32], tol: f32) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{what}[{i}]: fused {g} vs reference {w}"
        );
    }
}

/// Values and all gradients of `sum(c * act(x W + b))` (c fixed, so every
/// output's gradient differs), fused vs reference, on shapes that exercise
/// the kernel's edge blocks.
#[test]
fn fused_layer_matches_dfdx_reference_for_every_activation() {
    let dev = Cpu::default();
    for &(rows, inp, out) in &[(1, 1, 1), (7, 3, 5), (33, 17, 65), (64, 128, 1)] {
        for act in ACTIVATIONS {
            let layer =
                Linear::new(&dev, inp, out, Init::TorchDefault, &mut nn::seeded_rng(3)).unwrap();
            let x: T2 = dev.sample_normal_like(&(rows, inp));
            let c: T2 = dev.sample_normal_like(&(rows, out));
            let mut results = Vec::new();
            for fused in [true, false] {
                let y = if fused {
                    layer
                        .forward_with(x.leaky_trace(), act, Weights::Train)
                        .unwrap()
                } else {
                    reference(x.leaky_trace(), &layer, act)
                };
                let values = y.as_vec();
                let g = (y * c.clone()).sum().backward();
                let gx = g.get(&x).as_vec();
                let gw = g.get(layer.weight()).as_vec();
                let gb = g.get(layer.bias()).as_vec();
                results.push((values, gx, gw, gb));
            }
            let (f, r) = (&results[0], &results[1]);
            let what = format!("{act:?} {rows}x{inp}x{out}");
            close(&format!("{what} values"), &f.0, &r.0, 1e-5);
            close(&format!("{what} dx"), &f.1, &r.1, 1e-4);
            close(&format!("{what} dW"), &f.2, &r.2, 1e-4);
            close(&format!("{what} db"), &f.3, &r.3, 1e-4);
            // The test's inputs reach the activation's interesting region.
            if act == Activation::ReLU && rows * out > 4 {
                assert!(f.0.contains(&0.0) && f.0.iter().any(|&v| v > 0.0));
            }
        }
    }
}

/// Frozen: the same input gradient as training, and the layer's weight and
/// bias get no gradient at all (no entry is written: they read as zeros).
#[test]
fn frozen_layer_gives_the_input_gradient_and_no_parameter_gradient() {
    let dev = Cpu::default();
    let layer = Linear::new(&dev, 6, 4, Init::TorchDefault, &mut nn::seeded_rng(5)).unwrap();
    let x: T2 = dev.sample_normal_like(&(9, 6));
    let run = |w: Weights| {
        let y = layer
            .forward_with(x.leaky_trace(), Activation::Tanh, w)
            .unwrap();
        let mut g = y.square().sum().backward();
        let gx = g.get(&x).as_vec();
        let gw: Vec<f32> = layer
            .params()
            .iter()
            .flat_map(|p| p.grad(&mut g).unwrap().to_vec())
            .collect();
        (gx, gw)
    };
    let (gx_train, gw_train) = run(Weights::Train);
    let (gx_frozen, gw_frozen) = run(Weights::Frozen);
    assert_eq!(gx_train, gx_frozen, "input gradients differ");
    assert!(gw_train.iter().any(|&v| v != 0.0));
    assert!(
        gw_frozen.iter().all(|&v| v == 0.0),
        "a frozen layer got a parameter gradient"
    );
}

/// The critic seen through the action (the SAC and TD3 actor steps): the
/// action's gradient is the same frozen or not, bit for bit, and the frozen
/// critics receive no gradient.
#[test]
fn frozen_twin_critics_pass_the_same_action_gradient() {
    let dev = Cpu::default();
    let critic = TwinQ::new(
        &dev,
        3,
        2,
        &NetSpec::new(vec![32, 32]),
        &mut nn::seeded_rng(9),
    )
    .unwrap();
    let obs: T2 = dev.sample_normal_like(&(16, 3));
    let act: T2 = dev.sample_normal_like(&(16, 2));
    let run = |frozen: bool| {
        let a = act.leaky_trace();
        let o = obs.clone().retaped();
        let (q1, q2) = if frozen {
            critic.forward_frozen(o, a).unwrap()
        } else {
            critic.forward(o, a).unwrap()
        };
        let mut g = q1.minimum(q2).sum().backward();
        let ga = g.get(&act).as_vec();
        let critic_grad: f32 = critic
            .params()
            .iter()
            .map(|p| p.grad(&mut g).unwrap().iter().map(|v| v.abs()).sum::<f32>())
            .sum();
        (ga, critic_grad)
    };
    let (ga, gc) = run(false);
    let (ga_frozen, gc_frozen) = run(true);
    assert_eq!(ga, ga_frozen);
    assert!(ga.iter().any(|&v| v != 0.0) && gc > 0.0);
    assert_eq!(gc_frozen, 0.0);
    // Q1 alone, frozen, carries the action's gradient too.
    let a = act.leaky_trace();
    let q1 = critic.forward_q1_frozen(obs.clone().retaped(), a).unwrap();
    let g = q1.sum().backward();
    assert!(g.get(&act).as_vec().iter().any(|&v| v != 0.0));
}

/// A NaN in the input stays a NaN through ReLU (the agents' finiteness
/// checks rely on it; `f32::max` would turn it into 0).
#[test]
fn relu_keeps_nan() {
    let mut v = [f32::NAN, -1.0, 2.0];
    Activation::ReLU.apply_in_place(&mut v);
    assert!(v[0].is_nan() && v[1] == 0.0 && v[2] == 2.0);
}
