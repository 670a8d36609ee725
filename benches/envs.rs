//! Step throughput of the five classic-control environments with random
//! actions, resets included (an episode that ends is reset with
//! `reset(None)`), through two paths:
//!
//! - `dyn`: `make(id)` (a `Box<dyn Env>` around `TimeLimit<Classic<_>>`),
//!   allocation-free `step_into`;
//! - `static`: the concrete `TimeLimit<Classic<_>>`, `step_into`;
//! - `alloc`: `make(id)` with the allocating `step` (returns a `Step`).
//!
//! Each iteration runs `STEPS` steps; criterion reports elements/s = steps/s.
//! Run: `CARGO_BUILD_JOBS=1 cargo bench --bench envs`.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hirl::env::{
    make, AcrobotEnv, Action, CartPoleEnv, Env, MountainCarContinuousEnv, MountainCarEnv, Pcg64,
    PendulumEnv, Space, TimeLimit,
};
use std::time::Duration;

const STEPS: u64 = 10_000;
const N_ACTIONS: usize = 4096;

/// Pre-drawn random actions (uniform over the action space), so that the
/// RNG cost is not measured.
enum Actions {
    Discrete(Vec<usize>),
    Continuous(Vec<f32>),
}

fn actions(space: &Space, seed: u64) -> Actions {
    let mut rng = Pcg64::from_seed(seed);
    match space {
        Space::Discrete { n } => Actions::Discrete(
            (0..N_ACTIONS)
                .map(|_| (rng.next_u64() % *n as u64) as usize)
                .collect(),
        ),
        Space::Box { low, high } => Actions::Continuous(
            (0..N_ACTIONS)
                .map(|_| rng.uniform(f64::from(low[0]), f64::from(high[0])) as f32)
                .collect(),
        ),
    }
}

#[inline]
fn run<E: Env + ?Sized>(env: &mut E, acts: &Actions, obs: &mut [f32], steps: u64) -> f64 {
    let mut total = 0.0;
    for t in 0..steps as usize {
        let i = t % N_ACTIONS;
        let a = match acts {
            Actions::Discrete(v) => Action::Discrete(v[i]),
            Actions::Continuous(v) => Action::Continuous(std::slice::from_ref(&v[i])),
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

fn run_alloc(env: &mut dyn Env, acts: &Actions, steps: u64) -> f64 {
    let mut total = 0.0;
    for t in 0..steps as usize {
        let i = t % N_ACTIONS;
        let a = match acts {
            Actions::Discrete(v) => Action::Discrete(v[i]),
            Actions::Continuous(v) => Action::Continuous(std::slice::from_ref(&v[i])),
        };
        match env.step(a) {
            Ok(s) => {
                total += s.reward + f64::from(s.obs[0]);
                if s.done() && env.reset(None).is_err() {
                    break;
                }
            }
            Err(_) => break,
        }
    }
    total
}

fn bench_static<E: Env>(c: &mut Criterion, mut env: E) {
    let id = env.id().to_string();
    let acts = actions(env.action_space(), 1);
    let mut obs = env.reset(Some(0)).unwrap_or_default();
    let mut g = c.benchmark_group("static");
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function(BenchmarkId::from_parameter(&id), |b| {
        b.iter(|| black_box(run(&mut env, &acts, &mut obs, STEPS)));
    });
    g.finish();
}

fn envs(c: &mut Criterion) {
    // Classic control only: the rapier tasks have their own benches.
    for id in [
        "CartPole-v1",
        "Acrobot-v1",
        "MountainCar-v0",
        "MountainCarContinuous-v0",
        "Pendulum-v1",
    ] {
        let Ok(mut env) = make(id) else { continue };
        let acts = actions(env.action_space(), 1);
        let mut obs = env.reset(Some(0)).unwrap_or_default();
        let mut g = c.benchmark_group("dyn");
        g.throughput(Throughput::Elements(STEPS));
        g.bench_function(BenchmarkId::from_parameter(id), |b| {
            b.iter(|| black_box(run(env.as_mut(), &acts, &mut obs, STEPS)));
        });
        g.finish();

        let mut g = c.benchmark_group("alloc");
        g.throughput(Throughput::Elements(STEPS));
        g.bench_function(BenchmarkId::from_parameter(id), |b| {
            b.iter(|| black_box(run_alloc(env.as_mut(), &acts, STEPS)));
        });
        g.finish();
    }
    if let Ok(e) = TimeLimit::new(CartPoleEnv::new(), 500) {
        bench_static(c, e);
    }
    if let Ok(e) = TimeLimit::new(AcrobotEnv::new(), 500) {
        bench_static(c, e);
    }
    if let Ok(e) = TimeLimit::new(MountainCarEnv::new(), 200) {
        bench_static(c, e);
    }
    if let Ok(e) = TimeLimit::new(MountainCarContinuousEnv::new(), 999) {
        bench_static(c, e);
    }
    if let Ok(e) = TimeLimit::new(PendulumEnv::new(), 200) {
        bench_static(c, e);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = envs
}
criterion_main!(benches);
