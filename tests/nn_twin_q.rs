//! The twin critics' regression step (`TwinQ::regression`: the two critics
//! on two threads, on plain values) against the one taped graph it stands
//! for, `mse(Q1(x), y) + mse(Q2(x), y)` with dfdx's ops, bit for bit: the
//! loss, Q1's values and every weight and bias gradient of both critics,
//! with one critic (DDPG) and two, on one thread and two, at the widths of
//! SAC and TD3 and at small odd ones.

use dfdx::prelude::*;

use hirl::nn::{self, Activation, HasParams, NetSpec, TwinQ, T2};

fn values(len: usize, seed: u32) -> Vec<f32> {
    (0..len)
        .map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) % 1000) as f32 / 500.0 - 1.0)
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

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
