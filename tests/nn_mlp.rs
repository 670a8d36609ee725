//! The MLP as one tape op (`Mlp::forward`, `Mlp::forward_frozen`) against
//! its layers' own ops chained (`Linear::forward_with`), bit for bit:
//! outputs, the input's gradient and every weight and bias gradient, for
//! trained and frozen networks, with the features read twice (as the twin
//! critics and the actor heads do) and at widths where the layers' products
//! run as two halves on two threads (`nn::kernel::SPLIT_MACS`). And the
//! twin critics' regression step (`TwinQ::regression`: the two critics on
//! two threads, on the MLP's plain-value passes) against the one taped
//! graph it stands for, `mse(Q1(x), y) + mse(Q2(x), y)` with dfdx's ops.

use dfdx::prelude::*;

use hirl::nn::{self, Activation, HasParams, Mlp, NetSpec, TwinQ, Weights, T2};

fn values(len: usize, seed: u32) -> Vec<f32> {
    (0..len)
        .map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) % 1000) as f32 / 500.0 - 1.0)
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn mlp_single_op_is_its_layers_chained_bit_for_bit() {
    let dev = Cpu::default();
    // (input, hidden, output, activation, output activation, batch)
    let cases = [
        (
            7,
            vec![400, 300],
            1,
            Activation::ReLU,
            Activation::Identity,
            256,
        ),
        (
            11,
            vec![256, 256],
            6,
            Activation::Tanh,
            Activation::Tanh,
            100,
        ),
        (4, vec![], 3, Activation::ReLU, Activation::Identity, 9),
    ];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for (input, hidden, out, act, out_act, batch) in cases.clone() {
            let spec = NetSpec::new(hidden).activation(act);
            let mlp = Mlp::new(&dev, input, out, &spec, out_act, &mut nn::seeded_rng(3)).unwrap();
            let x: T2 = dev.tensor_from_vec(values(batch * input, 5), (batch, input));
            let head: T2 = dev.tensor_from_vec(values(batch * out, 6), (batch, out));
            let loss = |f: T2<OwnedTape<f32, Cpu>>| {
                let g = f.with_empty_tape().square().mean();
                (f * head.clone()).sum() + g
            };
            for weights in [Weights::Train, Weights::Frozen] {
                pool.install(|| {
                    let fused = match weights {
                        Weights::Train => mlp.forward(x.leaky_trace()),
                        Weights::Frozen => mlp.forward_frozen(x.leaky_trace()),
                    }
                    .unwrap();
                    let mut h = x.leaky_trace();
                    let last = mlp.layers.len() - 1;
                    for (i, layer) in mlp.layers.iter().enumerate() {
                        let a = if i == last { out_act } else { act };
                        h = layer.forward_with(h, a, weights).unwrap();
                    }
                    let chained = h;
                    let what = format!("{input}->{out} x{batch} {weights:?} on {threads} threads");
                    assert_eq!(
                        bits(&fused.as_vec()),
                        bits(&chained.as_vec()),
                        "outputs, {what}"
                    );
                    let (mut g1, mut g2) = (loss(fused).backward(), loss(chained).backward());
                    let (a, b) = (g1.get(&x).as_vec(), g2.get(&x).as_vec());
                    assert_eq!(bits(&a), bits(&b), "input gradient, {what}");
                    assert!(a.iter().any(|&v| v != 0.0), "an input gradient, {what}");
                    for layer in &mlp.layers {
                        for p in layer.params() {
                            match weights {
                                Weights::Train => {
                                    let a = p.grad(&mut g1).unwrap().to_vec();
                                    let b = p.grad(&mut g2).unwrap().to_vec();
                                    assert_eq!(bits(&a), bits(&b), "parameter gradient, {what}");
                                    assert!(a.iter().any(|&v| v != 0.0), "a gradient, {what}");
                                }
                                Weights::Frozen => {
                                    let a = p.grad(&mut g1).unwrap();
                                    assert!(a.iter().all(|&v| v == 0.0), "frozen, {what}");
                                }
                            }
                        }
                    }
                });
            }
        }
    }
}

/// The loss, Q1's values and every weight and bias gradient of both
/// critics, bit for bit, with one critic (DDPG) and two, on one thread and
/// two, at the widths of SAC and TD3 and at small odd ones.
#[test]
fn twin_regression_is_the_taped_graph_bit_for_bit() {
    let dev = Cpu::default();
    // (obs dim, act dim, hidden, activation, batch)
    let cases = [
        (3, 1, vec![400, 300], Activation::ReLU, 256),
        (17, 6, vec![256, 256], Activation::ReLU, 256),
        (5, 2, vec![7, 3], Activation::Tanh, 9),
    ];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for (od, ad, hidden, act, n) in cases.clone() {
            let spec = NetSpec::new(hidden).activation(act);
            let critic = TwinQ::new(&dev, od, ad, &spec, &mut nn::seeded_rng(11)).unwrap();
            let obs: T2 = dev.tensor_from_vec(values(n * od, 1), (n, od));
            let a: T2 = dev.tensor_from_vec(values(n * ad, 2), (n, ad));
            // Targets near the untrained critics' values and far from them.
            let y: Vec<f32> = values(n, 3).iter().map(|v| 4.0 * v).collect();
            for twin in [false, true] {
                let what = format!("{od}+{ad} x{n} twin={twin} on {threads} threads");
                pool.install(|| {
                    let step = critic.regression(&obs, &a, &y, twin).unwrap();
                    let x = TwinQ::concat(obs.leaky_trace(), a.clone().retaped()).unwrap();
                    let q1 = critic.q1.forward(x.with_empty_tape()).unwrap();
                    let q1 = q1.reshape_like(&(n,));
                    let q1_values = q1.as_vec();
                    let mut loss = nn::mse_to_target(q1, &y).unwrap();
                    if twin {
                        let q2 = critic.q2.forward(x).unwrap().reshape_like(&(n,));
                        loss = loss + nn::mse_to_target(q2, &y).unwrap();
                    }
                    assert_eq!(step.loss.to_bits(), loss.array().to_bits(), "loss, {what}");
                    assert_eq!(bits(&step.q1), bits(&q1_values), "Q1, {what}");
                    let mut taped = loss.backward();
                    let mut fused = step.grads;
                    for (i, p) in critic.params().iter().enumerate() {
                        let (a, b) = (p.grad(&mut fused).unwrap(), p.grad(&mut taped).unwrap());
                        assert!(a.iter().all(|v| v.is_finite()), "finite, {what}");
                        if i >= 2 * critic.q1.layers.len() && !twin {
                            assert!(a.iter().all(|&v| v == 0.0), "no Q2 gradient, {what}");
                        } else {
                            assert!(a.iter().any(|&v| v != 0.0), "tensor {i} learns, {what}");
                        }
                        assert_eq!(bits(a), bits(b), "gradient of tensor {i}, {what}");
                    }
                });
            }
        }
    }
}

#[test]
fn twin_regression_rejects_mismatched_rows() {
    let dev = Cpu::default();
    let spec = NetSpec::new(vec![8]);
    let critic = TwinQ::new(&dev, 3, 1, &spec, &mut nn::seeded_rng(1)).unwrap();
    let obs: T2 = dev.tensor_from_vec(values(12, 1), (4, 3));
    let a: T2 = dev.tensor_from_vec(values(3, 2), (3, 1));
    assert!(critic.regression(&obs, &a, &[0.0; 4], true).is_err());
    let a: T2 = dev.tensor_from_vec(values(4, 2), (4, 1));
    assert!(critic.regression(&obs, &a, &[0.0; 3], true).is_err());
    assert!(critic.regression(&obs, &a, &[0.0; 4], true).is_ok());
}
