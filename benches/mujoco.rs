//! Step throughput of the MuJoCo tasks with uniform random actions
//! (pre-drawn), resetting when an episode ends (time limits included): the
//! eleven `-rapier` tasks (rapier3d) and the eleven `-v5` tasks (the MuJoCo
//! 3.17.0 library; skipped with a message when `scripts/setup-mujoco.sh` has
//! not been run). One iteration = one env step; criterion reports the time
//! per step (steps/s = 1 / time). Gymnasium's own figures for the v5 tasks:
//! `python benches/gymnasium_mujoco_speed.py` in the golden venv.

use criterion::{criterion_group, criterion_main, Criterion};
use hirl::env::backends;
use hirl::env::tasks::{mujoco, rapier};
use hirl::env::Registration;
use hirl::env::{Action, Env};
use rand::{rngs::StdRng, SeedableRng};
use std::hint::black_box;

fn bench_one(c: &mut Criterion, group: &str, r: &Registration) {
    let mut env = hirl::env::make(r.id).expect("registered env");
    let mut rng = StdRng::seed_from_u64(0);
    let actions: Vec<Vec<f32>> = (0..4096)
        .map(|_| env.action_space().sample(&mut rng))
        .collect();
    let mut obs = vec![0.0f32; env.observation_space().dim()];
    env.reset_into(Some(0), &mut obs).expect("reset");
    let mut i = 0usize;
    c.benchmark_group(group).bench_function(r.id, |b| {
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

fn bench_steps(c: &mut Criterion) {
    for r in &rapier::REGISTRATIONS {
        bench_one(c, "mujoco_step", r);
    }
    match backends::mujoco::available() {
        Ok(()) => {
            for r in &mujoco::REGISTRATIONS {
                bench_one(c, "mujoco_v5_step", r);
            }
        }
        Err(e) => eprintln!("v5 tasks skipped: {e}"),
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_steps
}
criterion_main!(benches);
