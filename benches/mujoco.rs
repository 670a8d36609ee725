//! Step throughput of the MuJoCo-style tasks on rapier3d with uniform random
//! actions (pre-drawn), resetting when an episode ends. One iteration = one
//! env step; criterion reports the time per step (steps/s = 1 / time).

use criterion::{criterion_group, criterion_main, Criterion};
use hirl::env::{make, Action, Env};
use rand::{rngs::StdRng, SeedableRng};
use std::hint::black_box;

const IDS: [&str; 11] = [
    "InvertedPendulum-rapier",
    "InvertedDoublePendulum-rapier",
    "Reacher-rapier",
    "Swimmer-rapier",
    "Hopper-rapier",
    "HalfCheetah-rapier",
    "Walker2d-rapier",
    "Ant-rapier",
    "Pusher-rapier",
    "Humanoid-rapier",
    "HumanoidStandup-rapier",
];

fn bench_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("mujoco_step");
    for id in IDS {
        let mut env = make(id).expect("registered id");
        let mut rng = StdRng::seed_from_u64(0);
        let actions: Vec<Vec<f32>> = (0..4096)
            .map(|_| env.action_space().sample(&mut rng))
            .collect();
        let mut obs = vec![0.0f32; env.observation_space().dim()];
        env.reset_into(Some(0), &mut obs).expect("reset");
        let mut i = 0usize;
        group.bench_function(id, |b| {
            b.iter(|| {
                let a = &actions[i % actions.len()];
                i += 1;
                let out = env
                    .step_into(Action::Continuous(a), &mut obs)
                    .expect("valid action");
                if out.done() {
                    env.reset_into(None, &mut obs).expect("reset");
                }
                black_box(out.reward)
            });
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_steps
}
criterion_main!(benches);
