//! Hot paths of the HI-RL layer at the sizes the agents use.
//!
//! `cargo bench --bench hirl_layer`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hirl::belief::{DiscreteBelief, GaussianBelief, VarianceFix};
use hirl::concept::{ConceptMap, KMeansConceptParams};
use hirl::fusion::{fuse_into, smoothing};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn states(n: usize, d: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * d).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

fn bench(c: &mut Criterion) {
    let (dim, k, batch) = (8, 10, 256);
    let concepts = KMeansConceptParams::new(k)
        .seed(1)
        .fit(&states(2_000, dim, 0), dim)
        .unwrap();
    let x = states(batch, dim, 1);
    let mut labels = vec![0usize; batch];
    c.bench_function("concept_assign_batch_256x8_k10", |b| {
        b.iter(|| concepts.assign_batch(black_box(&x), &mut labels).unwrap())
    });

    // HI-PPO's minibatch on Atari: 256 stacked 4x84x84 frames.
    let frame = 4 * 84 * 84;
    let pixels = KMeansConceptParams::new(k)
        .seed(1)
        .standardise(false)
        .fit(&states(200, frame, 4), frame)
        .unwrap();
    let frames = states(batch, frame, 5);
    c.bench_function("concept_assign_batch_256_frames_k10", |b| {
        b.iter(|| {
            pixels
                .assign_batch(black_box(&frames), &mut labels)
                .unwrap()
        })
    });

    // HI-DQN on CarRacing: the 32 next states of an update, and the 2 states
    // (one per env copy) of an env step; 96x96x3 frames.
    let car = 96 * 96 * 3;
    let car_map = KMeansConceptParams::new(k)
        .seed(1)
        .standardise(false)
        .fit(&states(200, car, 6), car)
        .unwrap();
    for rows in [32, 2] {
        let frames = states(rows, car, 7);
        let mut labels = vec![0usize; rows];
        c.bench_function(
            &format!("concept_assign_batch_{rows}_carracing_frames_k10"),
            |b| {
                b.iter(|| {
                    car_map
                        .assign_batch(black_box(&frames), &mut labels)
                        .unwrap()
                })
            },
        );
    }

    let mut belief = DiscreteBelief::new(k, 4).unwrap();
    let mut t = 0usize;
    c.bench_function("discrete_belief_update", |b| {
        b.iter(|| {
            t = t.wrapping_add(7);
            belief.update(black_box(t % k), black_box(t % 4)).unwrap()
        })
    });

    let q = states(batch, 4, 2);
    let mut z = vec![0.0f32; 4];
    let mut bk = vec![0.0f32; 4];
    let mut out = vec![0.0f32; batch * 4];
    c.bench_function("topk_softmax_fusion_batch_256x4", |b| {
        b.iter(|| {
            for i in 0..batch {
                smoothing::top_k_softmax(&q[i * 4..i * 4 + 4], 2, 0.5, &mut z).unwrap();
                belief.belief_into(labels[i], &mut bk).unwrap();
                fuse_into(&z, &bk, 0.25, &mut out[i * 4..i * 4 + 4]).unwrap();
            }
            black_box(&out);
        })
    });

    let mut g = GaussianBelief::new(k, 6, VarianceFix::None).unwrap();
    let (mu, var) = (vec![0.1f64; 6], vec![0.5f64; 6]);
    c.bench_function("gaussian_belief_update_6d", |b| {
        b.iter(|| {
            g.update(black_box(3), black_box(&mu), black_box(&var))
                .unwrap()
        })
    });
    let (mub, varb) = (states(batch, 6, 3), vec![0.5f32; batch * 6]);
    c.bench_function("gaussian_belief_update_from_batch_256x6", |b| {
        b.iter(|| {
            g.update_from_batch(black_box(&labels), &mub, &varb)
                .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
