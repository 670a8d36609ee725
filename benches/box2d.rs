//! Step throughput of the rapier2d Box2D tasks (LunarLander-v3,
//! LunarLanderContinuous-v3, BipedalWalker-v3) through `make(id)` (the
//! registered `TimeLimit` around the env, as a `Box<dyn Env>`), with random
//! actions and resets included: an episode that ends is reset with
//! `reset(None)`, which rebuilds the rapier world.
//!
//! Each iteration runs `STEPS` steps; criterion reports elements/s = steps/s.
//! Gymnasium 1.4.0 (Box2D) on the development machine: about 25,700 steps/s
//! (LunarLander-v3) and 6,000 steps/s (BipedalWalker-v3).
//!
//! `car_racing/`: CarRacing natively (`CarRacing-box2d`: Box2D 2.3.1 and
//! the native renderer, needs `--features box2d`) next to `CarRacing-v3`
//! through the Gymnasium bridge (Python steps pybox2d and renders every frame
//! with pygame), random discrete actions, resets included; a case whose env
//! cannot be made says why and is skipped.
//!
//! Run: `CARGO_BUILD_JOBS=1 RAYON_NUM_THREADS=1 cargo bench --bench box2d`
//! (`--features box2d` for the native CarRacing).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hirl::env::{make, Action, Env, Pcg64, Space};
use std::time::Duration;

const STEPS: u64 = 2_000;
const N_ACTIONS: usize = 4096;

/// Pre-drawn uniform random actions, so that the RNG cost is not measured.
enum Actions {
    Discrete(Vec<usize>),
    /// `N_ACTIONS` rows of `dim` values.
    Continuous(Vec<f32>, usize),
}

fn actions(space: &Space, seed: u64) -> Actions {
    let mut rng = Pcg64::from_seed(seed);
    match space {
        Space::Discrete { n } => Actions::Discrete(
            (0..N_ACTIONS)
                .map(|_| (rng.next_u64() % *n as u64) as usize)
                .collect(),
        ),
        Space::Box { low, high } => {
            let mut v = Vec::with_capacity(N_ACTIONS * low.len());
            for _ in 0..N_ACTIONS {
                for (l, h) in low.iter().zip(high) {
                    v.push(rng.uniform(f64::from(*l), f64::from(*h)) as f32);
                }
            }
            Actions::Continuous(v, low.len())
        }
    }
}

fn run(env: &mut dyn Env, acts: &Actions, obs: &mut [f32], steps: u64) -> f64 {
    let mut total = 0.0;
    for t in 0..steps as usize {
        let i = t % N_ACTIONS;
        let a = match acts {
            Actions::Discrete(v) => Action::Discrete(v[i]),
            Actions::Continuous(v, d) => Action::Continuous(&v[i * d..(i + 1) * d]),
        };
        match env.step_into(a, obs) {
            Ok(o) => {
                total += o.reward;
                if o.done() && env.reset_into(None, obs).is_err() {
                    break;
                }
            }
            Err(_) => break,
        }
    }
    total
}

fn box2d(c: &mut Criterion) {
    for id in [
        "LunarLander-rapier",
        "LunarLanderContinuous-rapier",
        "BipedalWalker-rapier",
    ] {
        let Ok(mut env) = make(id) else { continue };
        let acts = actions(env.action_space(), 1);
        let mut obs = env.reset(Some(0)).unwrap_or_default();
        let mut g = c.benchmark_group("box2d");
        g.throughput(Throughput::Elements(STEPS));
        g.bench_function(BenchmarkId::from_parameter(id), |b| {
            b.iter(|| black_box(run(env.as_mut(), &acts, &mut obs, STEPS)));
        });
        g.finish();
    }
}

fn car_racing(c: &mut Criterion) {
    for (id, steps) in [("CarRacing-box2d", 1_000), ("CarRacing-v3", 100)] {
        let mut env = match make(id) {
            Ok(env) => env,
            Err(e) => {
                eprintln!("car_racing/{id}: skipped: {e}");
                continue;
            }
        };
        let acts = actions(env.action_space(), 1);
        let mut obs = env.reset(Some(0)).unwrap_or_default();
        let mut g = c.benchmark_group("car_racing");
        g.throughput(Throughput::Elements(steps));
        g.sample_size(10);
        g.bench_function(BenchmarkId::from_parameter(id), |b| {
            b.iter(|| black_box(run(env.as_mut(), &acts, &mut obs, steps)));
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(8));
    targets = box2d, car_racing
}
criterion_main!(benches);
