//! The MLP as one tape op (`Mlp::forward`, `Mlp::forward_frozen`) against
//! its layers' own ops chained (`Linear::forward_with`), bit for bit:
//! outputs, the input's gradient and every weight and bias gradient, for
//! trained and frozen networks, with the features read twice (as the twin
//! critics and the actor heads do) and at widths where the layers' products
//! run as two halves on two threads (`nn::kernel::SPLIT_MACS`).

use dfdx::prelude::*;

use hirl::nn::{self, Activation, HasParams, Mlp, NetSpec, Weights, T2};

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
