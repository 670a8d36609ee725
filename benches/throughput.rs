//! Whole-run training throughput (env steps per second, evaluation time
//! excluded) on the configurations the Python peers are measured with
//! (`benches/sb3_throughput.py` runs SB3 on the same ones):
//!
//! | run | configuration |
//! | --- | --- |
//! | dqn / hi-dqn | CleanRL's DQN on CartPole-v1 |
//! | ppo / hi-ppo | rl-zoo's PPO on CartPole-v1 |
//! | sac / hi-sac | SB3's SAC defaults on Pendulum-v1 |
//! | td3 / hi-td3 | SB3's TD3 defaults on Pendulum-v1 |
//! | atari-ppo: ppo / hi-ppo | XuanCe's Atari PPO on ALE/Amidar-v5 (on request) |
//! | atari-ppo-nature: ppo | the same with SB3's NatureCNN network (on request) |
//!
//! `cargo bench --bench throughput` prints the median of `HIRL_BENCH_RUNS`
//! (default 3) runs per variant, baseline and HI interleaved so both see the
//! same machine load, each run on its own pool of `RAYON_NUM_THREADS`
//! threads (default all cores) as `hirl train` runs, where products of at
//! least `nn::kernel::SPLIT_MACS` multiply-adds run as two halves; for SAC
//! and TD3 the GFLOP/s achieved (the baseline's work per update times
//! updates per second) and its share of the kernel's single-thread peak,
//! measured first (above 100% when both cores work); and the heap
//! allocations per env step. `HIRL_BENCH_ONLY=ppo` (any algorithm name) runs one case; the
//! Atari cases (through the Gymnasium bridge) run only when named
//! (`HIRL_BENCH_ONLY=atari-ppo`). The conv layers split their image chunks
//! over rayon's threads (`RAYON_NUM_THREADS`, default all cores), as
//! `hirl train` does.
//! `scripts/speed-compare.sh` runs this and SB3 side by side.

use hirl::agent::build;
use hirl::config::parse_set;
use hirl::env::spec;
use hirl::run::{train, RunConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Counts heap allocations (the "allocs/step" column: every allocation of a
/// run, env steps and updates together, divided by its env steps).
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The kernel's single-thread GFLOP/s at 256x256x256 (best of 5 timings),
/// on a pool of one thread (on more, the product runs as two halves).
fn kernel_peak() -> f64 {
    use hirl::nn::kernel::{matmul, Layout as L};
    let n = 256;
    let (a, b) = (vec![0.5f32; n * n], vec![0.25f32; n * n]);
    let mut c = vec![0.0f32; n * n];
    let mut best = f64::MAX;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    one.install(|| {
        for _ in 0..5 {
            let t = Instant::now();
            for _ in 0..50 {
                matmul((n, n, n), &a, L::Plain, &b, L::Plain, &mut c, false);
            }
            best = best.min(t.elapsed().as_secs_f64() / 50.0);
        }
    });
    2.0 * (n * n * n) as f64 / best / 1e9
}

struct Case {
    /// The name `HIRL_BENCH_ONLY` selects it by (besides its algorithms).
    name: &'static str,
    /// Runs only when `HIRL_BENCH_ONLY` names it (bridged envs need
    /// `scripts/setup-python-envs.sh`).
    on_request: bool,
    env: &'static str,
    algos: &'static [&'static str],
    steps: u64,
    sets: &'static [&'static str],
    hi_sets: &'static [&'static str],
    /// Work per env step for the GFLOP/s estimate: (updates per step, FLOPs per update).
    flops_per_step: Option<f64>,
}

/// FLOPs of one forward pass of an MLP on a batch: 2 * batch * sum(in * out).
fn mlp_flops(batch: f64, sizes: &[f64]) -> f64 {
    2.0 * batch * sizes.windows(2).map(|w| w[0] * w[1]).sum::<f64>()
}

fn main() {
    // As the `hirl` binary does (process-wide malloc thresholds).
    hirl::run::allocator::tune_allocator();
    let runs: usize = std::env::var("HIRL_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    // Work per update of the baselines (HI adds its belief passes on top).
    // SAC, obs 3, act 1, batch 256, [256, 256]: the two critics' fwd+bwd
    // (x3), the target critics' fwd, the actor's fwd at s', its fwd+bwd
    // (x3) at s, and the frozen critics' fwd + input gradient (x2).
    let critic = mlp_flops(256.0, &[4.0, 256.0, 256.0, 1.0]);
    let actor = mlp_flops(256.0, &[3.0, 256.0, 256.0, 2.0]);
    let sac = 2.0 * critic * 3.0 + 2.0 * critic + actor + actor * 3.0 + 2.0 * critic * 2.0;
    // TD3, [400, 300]: as SAC, the actor step (every second update) through
    // Q1 alone.
    let td3_critic = mlp_flops(256.0, &[4.0, 400.0, 300.0, 1.0]);
    let td3_actor = mlp_flops(256.0, &[3.0, 400.0, 300.0, 1.0]);
    let td3 = 2.0 * td3_critic * 3.0
        + 2.0 * td3_critic
        + td3_actor
        + 0.5 * (td3_actor * 3.0 + td3_critic * 2.0);
    let peak = kernel_peak();
    println!(
        "kernel: gemm 0.19, {}; single-thread peak {peak:.0} GFLOP/s at 256x256x256 (forward shape)",
        hirl::nn::kernel::isa()
    );
    let cases = [
        Case {
            name: "dqn",
            on_request: false,
            env: "CartPole-v1",
            algos: &["dqn", "hi-dqn"],
            steps: 60_000,
            sets: &[
                "n_envs=1",
                "learning_rate=2.5e-4",
                "adam_eps=1e-8",
                "buffer_size=10000",
                "batch_size=128",
                "train_freq=10",
                "target_update_interval=50",
                "exploration_initial_eps=1.0",
                "exploration_final_eps=0.05",
                "exploration_fraction=0.5",
                "learning_starts=10000",
                "net_arch=[120, 84]",
            ],
            hi_sets: &["concept_warmup=10000"],
            flops_per_step: None,
        },
        Case {
            name: "ppo",
            on_request: false,
            env: "CartPole-v1",
            algos: &["ppo", "hi-ppo"],
            steps: 60_000,
            sets: &[
                "n_envs=8",
                "n_steps=32",
                "batch_size=256",
                "n_epochs=20",
                "gae_lambda=0.8",
                "gamma=0.98",
                "learning_rate=1e-3",
                "linear_decay=true",
                "clip_range=0.2",
                "ent_coef=0.0",
                "vf_coef=0.5",
                "rep_arch=[]",
                "net_arch=[64, 64]",
                "critic_arch=[64, 64]",
                "activation=tanh",
                "normalize_obs=false",
                "normalize_reward=false",
            ],
            hi_sets: &["concept_warmup=256"],
            flops_per_step: None,
        },
        Case {
            name: "sac",
            on_request: false,
            env: "Pendulum-v1",
            algos: &["sac", "hi-sac"],
            steps: 2_000,
            sets: &[
                "n_envs=1",
                "learning_rate=3e-4",
                "critic_learning_rate=3e-4",
                "adam_eps=1e-8",
                "batch_size=256",
                "learning_starts=100",
                "tau=0.005",
            ],
            hi_sets: &["concept_warmup=100"],
            flops_per_step: Some(sac),
        },
        Case {
            name: "td3",
            on_request: false,
            env: "Pendulum-v1",
            algos: &["td3", "hi-td3"],
            steps: 2_000,
            // SB3's actor maximises Q1 (`critic.q1_forward`); hirl's default
            // is the paper's min(Q1, Q2).
            sets: &[
                "n_envs=1",
                "learning_rate=1e-3",
                "critic_learning_rate=1e-3",
                "adam_eps=1e-8",
                "learning_starts=100",
                "actor_q=q1",
            ],
            hi_sets: &["concept_warmup=100", "n_concepts=10"],
            flops_per_step: Some(td3),
        },
        // The paper's Atari PPO (XuanCe's ppo/atari.yaml through the task
        // preset: 8 envs, horizon 128, 4 epochs of 4 minibatches, the
        // AC_CNN_Atari network with padding (k - s) // 2, 6400 features).
        Case {
            name: "atari-ppo",
            on_request: true,
            env: "ALE/Amidar-v5",
            algos: &["ppo", "hi-ppo"],
            steps: 16_384,
            sets: &[],
            hi_sets: &[],
            flops_per_step: None,
        },
        // The same with SB3's CnnPolicy network (NatureCNN: no padding,
        // 3136 features), the configuration SB3 runs in
        // `sb3_throughput.py atari-ppo`.
        Case {
            name: "atari-ppo-nature",
            on_request: true,
            env: "ALE/Amidar-v5",
            algos: &["ppo"],
            steps: 16_384,
            sets: &["cnn_paddings=[0, 0, 0]"],
            hi_sets: &[],
            flops_per_step: None,
        },
    ];
    println!(
        "{:<14} {:<8} {:>10} {:>12} {:>12} {:>14}  runs",
        "env", "algo", "steps", "median sps", "GFLOP/s", "allocs/step"
    );
    let only = std::env::var("HIRL_BENCH_ONLY").ok();
    for case in cases.iter().filter(|c| match only.as_deref() {
        None => !c.on_request,
        Some(o) => c.name == o || (!c.on_request && c.algos.contains(&o)),
    }) {
        let mut sps = vec![Vec::new(); case.algos.len()];
        let mut allocs = vec![0.0f64; case.algos.len()];
        for _ in 0..runs {
            for (v, algo) in case.algos.iter().enumerate() {
                let mut sets: Vec<_> = case.sets.iter().map(|s| parse_set(s).unwrap()).collect();
                if v == 1 {
                    sets.extend(case.hi_sets.iter().map(|s| parse_set(s).unwrap()));
                }
                let env = spec(case.env).unwrap();
                let agent = build(algo, &env, &sets, case.steps, 123).unwrap();
                let mut cfg = RunConfig::new(case.env, algo, case.steps, 123, case.steps * 10);
                cfg.eval_episodes = 1;
                let before = ALLOCATIONS.load(Ordering::Relaxed);
                sps[v].push(train(&cfg, agent).unwrap().sps);
                allocs[v] =
                    (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / case.steps as f64;
            }
        }
        for (v, algo) in case.algos.iter().enumerate() {
            let mut s = sps[v].clone();
            s.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let median = s[s.len() / 2];
            let gflops = case.flops_per_step.map_or("-".to_string(), |f| {
                let g = f * median / 1e9;
                format!("{g:.1} ({:.0}%)", 100.0 * g / peak)
            });
            let all: Vec<String> = s.iter().map(|x| format!("{x:.0}")).collect();
            println!(
                "{:<14} {:<8} {:>10} {:>12.0} {:>12} {:>14.1}  {}",
                case.env,
                algo,
                case.steps,
                median,
                gflops,
                allocs[v],
                all.join(" ")
            );
        }
    }
}
