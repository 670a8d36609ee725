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
//! | carracing-dqn: dqn / hi-dqn | one update of XuanCe's CarRacing DQN (batch 32), timed alone (on request) |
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
//! (`HIRL_BENCH_ONLY=atari-ppo`), with the GFLOP/s of the network's
//! products per env step (a rollout's forward pass and the update's epochs
//! of forward and backward passes); `HIRL_BENCH_ONLY=carracing-dqn` times
//! the CarRacing DQN and HI-DQN update alone on a fixed batch of frames
//! (needs `--features box2d`), in ms per update and GFLOP/s
//! (`HIRL_BENCH_DQN_PAIR=dqn,dqn`: DQN against itself, the pairing's control). The conv layers split their image chunks
//! over rayon's threads (`RAYON_NUM_THREADS`, default all cores), as
//! `hirl train` does.
//! `HIRL_BENCH_MARGINAL=1` also runs every variant at twice its steps and
//! prints the marginal env steps/s of the second half (`steps / (t(2 steps)
//! - t(steps))`, per run pair): what a long run sustains once one-off work
//! such as HI-PPO's K-means fit inside the first `steps` is paid.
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

/// FLOPs of one frame through a CNN's conv layers (`(filters, kernel,
/// stride, padding)` each, square) from `(channels, side)`: the forward
/// pass's total, its first layer's part, and the output (channels, side).
fn conv_flops(
    mut c: usize,
    mut side: usize,
    layers: &[(usize, usize, usize, usize)],
) -> (f64, f64, usize, usize) {
    let (mut total, mut first) = (0.0, 0.0);
    for (i, &(f, k, s, p)) in layers.iter().enumerate() {
        side = (side + 2 * p - k) / s + 1;
        let flops = 2.0 * (side * side * f * k * k * c) as f64;
        total += flops;
        if i == 0 {
            first = flops;
        }
        c = f;
    }
    (total, first, c, side)
}

/// PPO's products per env step on a CNN policy whose forward pass per frame
/// is `fwd` FLOPs (`first` of them in the first layer, which computes no
/// input gradient): one forward pass in the rollout, then per epoch a
/// forward and a backward pass (twice the forward's products, less the
/// first layer's input gradient).
fn ppo_cnn_flops_per_step(fwd: f64, first: f64, epochs: f64) -> f64 {
    fwd + epochs * (fwd + 2.0 * fwd - first)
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
    // Atari PPO (4 epochs): the convs 32/64/64 (kernels 8/4/3, strides
    // 4/2/1) on 4x84x84, then fc 512 and the 18-wide heads (policy and value).
    let atari_ppo = |pads: [usize; 3]| {
        let layers = [
            (32, 8, 4, pads[0]),
            (64, 4, 2, pads[1]),
            (64, 3, 1, pads[2]),
        ];
        let (convs, first, c, side) = conv_flops(4, 84, &layers);
        let fwd = convs + mlp_flops(1.0, &[(c * side * side) as f64, 512.0, 19.0]);
        ppo_cnn_flops_per_step(fwd, first, 4.0)
    };
    let (atari_xuance, atari_nature) = (atari_ppo([2, 1, 1]), atari_ppo([0, 0, 0]));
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
            flops_per_step: Some(atari_xuance),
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
            flops_per_step: Some(atari_nature),
        },
    ];
    println!(
        "{:<14} {:<8} {:>10} {:>12} {:>12} {:>14}  runs",
        "env", "algo", "steps", "median sps", "GFLOP/s", "allocs/step"
    );
    let only = std::env::var("HIRL_BENCH_ONLY").ok();
    let with_marginal = std::env::var("HIRL_BENCH_MARGINAL").is_ok_and(|v| v == "1");
    if only.as_deref() == Some("carracing-dqn") {
        carracing_dqn_updates(runs, peak);
        return;
    }
    for case in cases.iter().filter(|c| match only.as_deref() {
        None => !c.on_request,
        Some(o) => c.name == o || (!c.on_request && c.algos.contains(&o)),
    }) {
        let mut sps = vec![Vec::new(); case.algos.len()];
        let mut marginal = vec![Vec::new(); case.algos.len()];
        let mut allocs = vec![0.0f64; case.algos.len()];
        // Env steps/s and training seconds (evaluation excluded) of one run.
        let run = |v: usize, algo: &str, steps: u64| {
            let mut sets: Vec<_> = case.sets.iter().map(|s| parse_set(s).unwrap()).collect();
            if v == 1 {
                sets.extend(case.hi_sets.iter().map(|s| parse_set(s).unwrap()));
            }
            let env = spec(case.env).unwrap();
            let agent = build(algo, &env, &sets, steps, 123).unwrap();
            let mut cfg = RunConfig::new(case.env, algo, steps, 123, steps * 10);
            cfg.eval_episodes = 1;
            let summary = train(&cfg, agent).unwrap();
            (
                summary.sps,
                summary.steps as f64 / summary.sps,
                summary.steps,
            )
        };
        for _ in 0..runs {
            for (v, algo) in case.algos.iter().enumerate() {
                let before = ALLOCATIONS.load(Ordering::Relaxed);
                let (rate, t, done) = run(v, algo, case.steps);
                sps[v].push(rate);
                allocs[v] =
                    (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / case.steps as f64;
                if with_marginal {
                    let (_, t2, done2) = run(v, algo, 2 * case.steps);
                    marginal[v].push((done2 - done) as f64 / (t2 - t));
                }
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
            if with_marginal {
                let mut m = marginal[v].clone();
                m.sort_by(|a, b| a.partial_cmp(b).unwrap());
                let all: Vec<String> = m.iter().map(|x| format!("{x:.0}")).collect();
                println!(
                    "{:<14} {:<8} {:>10} {:>12.0} {:>12} {:>14}  {} (marginal: steps {} to {})",
                    case.env,
                    algo,
                    2 * case.steps,
                    m[m.len() / 2],
                    "-",
                    "-",
                    all.join(" "),
                    case.steps,
                    2 * case.steps
                );
            }
        }
    }
}

/// Updates per timing of [`carracing_dqn_updates`].
const UPDATES: usize = 50;

/// Times one update of DQN and HI-DQN on CarRacing-box2d with XuanCe's
/// CarRacing settings (the task preset: batch 32, Basic_CNN 16/16/32 with
/// its max-pool, fc 512, 5 actions) on a fixed batch of random frames: ms
/// per update (median of `runs` timings of [`UPDATES`] updates each) and
/// the GFLOP/s of its products (Q's forward and backward at s, the target
/// network's forward at s'). HI-DQN's concepts are fitted first on 200
/// frames (K = 10); its update adds the concepts of s' and the belief. Each
/// update the batch holds 2 transitions never replayed before (new ids),
/// as in a run, where the 2 envs store 2 transitions per update and each
/// is replayed about 32 / 2 = 16 times: HI-DQN assigns those 2 s'.
fn carracing_dqn_updates(runs: usize, peak: f64) {
    use hirl::agent::AnyAgent;
    use hirl::buffer::Batch;
    use rand::{Rng, SeedableRng};
    let env = match spec("CarRacing-box2d") {
        Ok(env) => env,
        Err(e) => {
            println!("carracing-dqn: skipped ({e}; build with --features box2d)");
            return;
        }
    };
    let dim = env.observation_space.dim();
    // The max-pool leaves `c` features per frame, whatever the side.
    let (convs, first, c, _) = conv_flops(3, 96, &[(16, 8, 4, 2), (16, 4, 2, 1), (32, 3, 1, 1)]);
    let fwd = convs + mlp_flops(1.0, &[c as f64, 512.0, 5.0]);
    let batch = 32;
    let flops = batch as f64 * (fwd + 2.0 * fwd - first + fwd);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut frames = |n: usize| -> Vec<f32> {
        (0..n * dim)
            .map(|_| rng.gen_range(0..=255u8) as f32)
            .collect()
    };
    let mut b = Batch {
        len: batch,
        obs: frames(batch),
        actions: Vec::new(),
        actions_discrete: (0..batch).map(|i| i % 5).collect(),
        rewards: vec![0.5; batch],
        next_obs: frames(batch),
        terminated: vec![0.0; batch],
        indices: (0..batch).collect(),
        ids: (0..batch as u64).collect(),
    };
    let mut next_id = batch as u64;
    // Two rows of the batch become transitions not replayed before.
    let mut two_new = |b: &mut Batch| {
        for _ in 0..2 {
            let row = (next_id % batch as u64) as usize;
            b.ids[row] = next_id;
            next_id += 1;
        }
    };
    let warmup = frames(200);
    println!(
        "{:<16} {:<8} {:>14} {:>16}  timings (ms/update)",
        "env", "algo", "ms/update", "GFLOP/s"
    );
    // `HIRL_BENCH_DQN_PAIR=dqn,dqn` times DQN against itself: the control
    // that shows what the pairing alone does to the ratio.
    let pair = std::env::var("HIRL_BENCH_DQN_PAIR").unwrap_or_else(|_| "dqn,hi-dqn".into());
    let algos: Vec<&str> = pair.split(',').collect();
    assert!(
        algos.len() == 2 && algos.iter().all(|a| ["dqn", "hi-dqn"].contains(a)),
        "HIRL_BENCH_DQN_PAIR is two of dqn, hi-dqn (e.g. dqn,dqn), not {pair}"
    );
    let mut agents: Vec<_> = algos
        .iter()
        .map(|&algo| {
            let sets = [parse_set("concept_warmup=200").unwrap()];
            let sets = if algo == "hi-dqn" { &sets[..] } else { &[] };
            let Ok(AnyAgent::Off(mut agent)) = build(algo, &env, sets, 2_000_000, 123) else {
                panic!("{algo} builds as an off-policy agent on {}", env.id);
            };
            if algo == "hi-dqn" {
                agent.fit_concepts(&warmup).unwrap();
            }
            agent.update(&b, 100_000).unwrap();
            agent
        })
        .collect();
    // DQN and HI-DQN alternate, so that both see the same minutes of this
    // machine, and take turns at going first (each round's second run
    // finds the caches as the first left them); the ratio is the median of
    // the per-round ratios.
    let mut ms = vec![Vec::new(); algos.len()];
    for r in 0..runs {
        let mut order: Vec<_> = agents.iter_mut().zip(&mut ms).collect();
        if r % 2 == 1 {
            order.reverse();
        }
        for (agent, times) in order {
            let t = Instant::now();
            for u in 0..UPDATES {
                two_new(&mut b);
                agent
                    .update(&b, 100_000 + (r * UPDATES + u) as u64)
                    .unwrap();
            }
            times.push(t.elapsed().as_secs_f64() * 1e3 / UPDATES as f64);
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v[v.len() / 2]
    };
    for (algo, times) in algos.iter().zip(&ms) {
        let m = median(times);
        let g = flops / m / 1e6;
        let all: Vec<String> = times.iter().map(|x| format!("{x:.2}")).collect();
        println!(
            "{:<16} {:<8} {:>14.2} {:>16}  {}",
            env.id,
            algo,
            m,
            format!("{g:.1} ({:.0}%)", 100.0 * g / peak),
            all.join(" ")
        );
    }
    let ratios: Vec<f64> = ms[1].iter().zip(&ms[0]).map(|(h, d)| h / d).collect();
    let all: Vec<String> = ratios.iter().map(|x| format!("{x:.3}")).collect();
    println!(
        "{} (2nd) / {} (1st) per round: median {:.3} ({})",
        algos[1],
        algos[0],
        median(&ratios),
        all.join(" ")
    );
}
