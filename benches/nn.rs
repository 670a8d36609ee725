//! Update-step benchmarks of the network layer at batch 256.
//!
//! - `dqn_update/*`: obs 4 -> [128, 128] ReLU -> 2 actions, target-network
//!   forward on next_obs, MSE on gathered Q, one Adam step.
//! - `critic_256/*`: 4 -> [256, 256] ReLU -> 1, MSE, one Adam step; the
//!   throughput is in FLOP (2 m n k per matmul, forward + backward including
//!   the input gradient dfdx computes), so criterion's `elem/s` is FLOP/s.
//! - `sac_update/runtime_dfdx`: a full SAC step (obs 3, act 1, [256, 256]):
//!   target computation, twin-critic update, actor update, Polyak update.
//!
//! - `kernel/*`: the layer op's matrix kernel (`hirl::nn::kernel`, gemm 0.19)
//!   at each product shape the agents use (forward `x W`, input gradient
//!   `g W^T`, weight gradient `x^T g`; m x k x n named), next to dfdx's own
//!   matmul (gemm 0.15) at the forward shapes; `elem/s` is FLOP/s.
//!
//! - `conv/*`: each conv layer of the three pixel encoders (Atari PPO at
//!   minibatch 256: SB3's NatureCNN `atari`, 4x84x84 -> 32 k8 s4 -> 64 k4 s2
//!   -> 64 k3 s1, and XuanCe's AC_CNN_Atari `atari_xuance`, the same with
//!   paddings 2, 1, 1;
//!   CarRacing DQN at batch 32: 96x96x3 -> 16 k8 s4 p2 -> 16 k4 s2 p1 ->
//!   32 k3 s1 p1), forward alone and forward + backward (the first layer
//!   skips its input gradient, as in the encoder); `elem/s` is FLOP/s of the
//!   products (2 per multiply-add: forward 1x, backward 2x, 1x for a layer
//!   without input gradient). Both run the layer as the encoder's one tape
//!   op does (`Conv2d::forward_kept`, then `Conv2d::backward_values` with
//!   `dL/dz = 1`, the gradient of torch's `relu(conv(x)).sum()`, and a
//!   zeroed input gradient as the encoder's pooled one), not the per-layer
//!   tape op `Conv2d::forward_with`, which no agent runs: its copies of the
//!   input and output and dfdx's serial sum on the calling thread took
//!   about a third of CarRacing layer 1's time. `benches/torch_conv.py`
//!   times torch's `nn.Conv2d` on the same shapes.
//!
//! `runtime_dfdx` is the chosen design (`hirl::nn`); `const_dfdx` is dfdx's
//! const-generic `Linear<I, O>` with dfdx's Adam, `handwritten` is a
//! hand-written forward/backward on ndarray (matrixmultiply) buffers. Run
//! with `RAYON_NUM_THREADS=1 cargo bench --bench nn`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dfdx::prelude::*;
use hirl::nn::{self, Adam, AdamConfig, NetSpec, QNetwork, SquashedGaussianActor, TwinQ, T2};
use std::hint::black_box;
use std::time::Duration;

const B: usize = 256;

fn dqn_flops(obs: usize, h: usize, a: usize) -> u64 {
    let f = 2 * B * (obs * h + h * h + h * a);
    // online forward + backward (2x) + target forward
    (4 * f) as u64
}

fn critic_flops(inp: usize, h: usize) -> u64 {
    (3 * 2 * B * (inp * h + h * h + h)) as u64
}

struct DqnB {
    q: QNetwork,
    target: QNetwork,
    opt: Adam,
    obs: T2,
    next_obs: T2,
    actions: Vec<usize>,
    rewards: Vec<f32>,
    y: Vec<f32>,
}

impl DqnB {
    fn new() -> Self {
        let dev = Cpu::default();
        let mut rng = nn::seeded_rng(0);
        let spec = NetSpec::new(vec![128, 128]);
        let q = QNetwork::new(&dev, 4, 2, &spec, &mut rng).unwrap();
        Self {
            target: nn::target_copy(&q),
            opt: Adam::new(AdamConfig::new(1e-3).unwrap(), &q),
            q,
            obs: dev.sample_normal_like(&(B, 4)),
            next_obs: dev.sample_normal_like(&(B, 4)),
            actions: (0..B).map(|i| i % 2).collect(),
            rewards: vec![1.0; B],
            y: vec![0.0; B],
        }
    }

    fn step(&mut self) -> f32 {
        let qn = self.target.forward(self.next_obs.clone()).unwrap().as_vec();
        for ((y, r), row) in self.y.iter_mut().zip(&self.rewards).zip(qn.chunks_exact(2)) {
            *y = r + 0.99 * row[0].max(row[1]);
        }
        let q_all = self.q.forward(self.obs.leaky_trace()).unwrap();
        let q_a = nn::gather(q_all, &self.actions).unwrap();
        let loss = nn::mse_to_target(q_a, &self.y).unwrap();
        let l = loss.array();
        let mut grads = loss.backward();
        self.opt.step(&mut self.q, &mut grads).unwrap();
        l
    }
}

struct CriticB {
    net: nn::Mlp,
    opt: Adam,
    x: T2,
    y: Vec<f32>,
}

impl CriticB {
    fn new() -> Self {
        let dev = Cpu::default();
        let spec = NetSpec::new(vec![256, 256]);
        let net = nn::Mlp::new(
            &dev,
            4,
            1,
            &spec,
            nn::Activation::Identity,
            &mut nn::seeded_rng(1),
        )
        .unwrap();
        Self {
            opt: Adam::new(AdamConfig::new(1e-3).unwrap(), &net),
            net,
            x: dev.sample_normal_like(&(B, 4)),
            y: (0..B).map(|i| (i as f32 * 0.1).sin()).collect(),
        }
    }

    fn step(&mut self) -> f32 {
        let out = self
            .net
            .forward(self.x.leaky_trace())
            .unwrap()
            .reshape_like(&(B,));
        let loss = nn::mse_to_target(out, &self.y).unwrap();
        let l = loss.array();
        let mut g = loss.backward();
        self.opt.step(&mut self.net, &mut g).unwrap();
        l
    }
}

struct SacB {
    dev: Cpu,
    actor: SquashedGaussianActor,
    critic: TwinQ,
    critic_target: TwinQ,
    actor_opt: Adam,
    critic_opt: Adam,
    obs: T2,
    next_obs: T2,
    actions: T2,
    rewards: Vec<f32>,
    not_done: Vec<f32>,
    y: Vec<f32>,
}

impl SacB {
    fn new() -> Self {
        let dev = Cpu::default();
        let mut rng = nn::seeded_rng(2);
        let spec = NetSpec::new(vec![256, 256]);
        let actor = SquashedGaussianActor::new(&dev, 3, 1, &spec, &mut rng).unwrap();
        let critic = TwinQ::new(&dev, 3, 1, &spec, &mut rng).unwrap();
        Self {
            actor_opt: Adam::new(AdamConfig::new(3e-4).unwrap(), &actor),
            critic_opt: Adam::new(AdamConfig::new(3e-4).unwrap(), &critic),
            critic_target: nn::target_copy(&critic),
            obs: dev.sample_normal_like(&(B, 3)),
            next_obs: dev.sample_normal_like(&(B, 3)),
            actions: dev.sample_uniform_like(&(B, 1)),
            rewards: vec![-1.0; B],
            not_done: vec![1.0; B],
            y: vec![0.0; B],
            actor,
            critic,
            dev,
        }
    }

    fn step(&mut self) -> f32 {
        let alpha = 0.2f32;
        // target
        let eps: T2 = self.dev.sample_normal_like(&(B, 1));
        let (na, nlp) = self.actor.sample(self.next_obs.clone(), &eps).unwrap();
        let (q1t, q2t) = self
            .critic_target
            .forward(self.next_obs.clone(), na)
            .unwrap();
        let (q1t, q2t, nlp) = (q1t.as_vec(), q2t.as_vec(), nlp.as_vec());
        for i in 0..B {
            self.y[i] =
                self.rewards[i] + 0.99 * self.not_done[i] * (q1t[i].min(q2t[i]) - alpha * nlp[i]);
        }
        // critic
        let obs_t = self.obs.leaky_trace();
        let act_t = self.actions.retaped::<OwnedTape<f32, Cpu>>();
        let (q1, q2) = self.critic.forward(obs_t, act_t).unwrap();
        let loss =
            nn::mse_to_target(q1, &self.y).unwrap() + nn::mse_to_target(q2, &self.y).unwrap();
        let cl = loss.array();
        let mut g = loss.backward();
        self.critic_opt.step(&mut self.critic, &mut g).unwrap();
        // actor
        let eps: T2 = self.dev.sample_normal_like(&(B, 1));
        let (a, lp) = self.actor.sample(self.obs.leaky_trace(), &eps).unwrap();
        let obs_t = self.obs.retaped::<OwnedTape<f32, Cpu>>();
        let (q1, q2) = self.critic.forward(obs_t, a).unwrap();
        let loss = (lp * alpha - q1.minimum(q2)).mean();
        let mut g = loss.backward();
        self.actor_opt.step(&mut self.actor, &mut g).unwrap();
        nn::polyak_update(&mut self.critic_target, &self.critic, 0.005).unwrap();
        cl
    }
}

/// Alternative A: dfdx const-generic modules with dfdx's Adam.
mod const_dfdx {
    use super::B;
    use dfdx::optim::{Adam, AdamConfig, Optimizer};
    use dfdx::prelude::*;

    type QArch = (Linear<4, 128>, ReLU, Linear<128, 128>, ReLU, Linear<128, 2>);
    type CArch = (Linear<4, 256>, ReLU, Linear<256, 256>, ReLU, Linear<256, 1>);
    type X4 = Tensor<(usize, Const<4>), f32, Cpu>;

    fn cfg() -> AdamConfig {
        AdamConfig {
            lr: 1e-3,
            betas: [0.9, 0.999],
            eps: 1e-5,
            weight_decay: None,
        }
    }

    pub struct Dqn {
        dev: Cpu,
        q: <QArch as BuildOnDevice<Cpu, f32>>::Built,
        target: <QArch as BuildOnDevice<Cpu, f32>>::Built,
        opt: Adam<<QArch as BuildOnDevice<Cpu, f32>>::Built, f32, Cpu>,
        grads: Option<Gradients<f32, Cpu>>,
        obs: X4,
        next_obs: X4,
        actions: Vec<usize>,
    }

    impl Dqn {
        pub fn new() -> Self {
            let dev = Cpu::default();
            let q = dev.build_module::<QArch, f32>();
            Self {
                target: q.clone(),
                opt: Adam::new(&q, cfg()),
                grads: Some(q.alloc_grads()),
                q,
                obs: dev.sample_normal_like(&(B, Const)),
                next_obs: dev.sample_normal_like(&(B, Const)),
                actions: (0..B).map(|i| i % 2).collect(),
                dev,
            }
        }

        pub fn step(&mut self) -> f32 {
            let qn = self.target.forward(self.next_obs.clone()).as_vec();
            let y: Vec<f32> = qn
                .chunks_exact(2)
                .map(|r| 1.0 + 0.99 * r[0].max(r[1]))
                .collect();
            let y = self.dev.tensor_from_vec(y, (B,));
            let grads = self.grads.take().unwrap_or_else(|| self.q.alloc_grads());
            let q = self.q.forward(self.obs.clone().traced(grads));
            let idx = self.dev.tensor_from_vec(self.actions.clone(), (B,));
            let loss = mse_loss(q.select(idx), y);
            let l = loss.array();
            let mut grads = loss.backward();
            self.opt.update(&mut self.q, &grads).unwrap();
            self.q.zero_grads(&mut grads);
            self.grads = Some(grads);
            l
        }
    }

    pub struct Critic {
        net: <CArch as BuildOnDevice<Cpu, f32>>::Built,
        opt: Adam<<CArch as BuildOnDevice<Cpu, f32>>::Built, f32, Cpu>,
        grads: Option<Gradients<f32, Cpu>>,
        x: X4,
        y: Tensor<(usize, Const<1>), f32, Cpu>,
    }

    impl Critic {
        pub fn new() -> Self {
            let dev = Cpu::default();
            let net = dev.build_module::<CArch, f32>();
            Self {
                opt: Adam::new(&net, cfg()),
                grads: Some(net.alloc_grads()),
                net,
                x: dev.sample_normal_like(&(B, Const)),
                y: dev.sample_normal_like(&(B, Const)),
            }
        }

        pub fn step(&mut self) -> f32 {
            let grads = self.grads.take().unwrap_or_else(|| self.net.alloc_grads());
            let out = self.net.forward(self.x.clone().traced(grads));
            let loss = mse_loss(out, self.y.clone());
            let l = loss.array();
            let mut grads = loss.backward();
            self.opt.update(&mut self.net, &grads).unwrap();
            self.net.zero_grads(&mut grads);
            self.grads = Some(grads);
            l
        }
    }
}

/// Alternative C: hand-written forward/backward with ndarray's
/// matrixmultiply GEMM and preallocated buffers.
mod handwritten {
    use super::B;
    use ndarray::linalg::general_mat_mul;
    use ndarray::{Array1, Array2, Axis, Zip};
    use rand::{Rng, SeedableRng};

    struct Layer {
        w: Array2<f32>,
        b: Array1<f32>,
        gw: Array2<f32>,
        gb: Array1<f32>,
        mw: Array2<f32>,
        vw: Array2<f32>,
        mb: Array1<f32>,
        vb: Array1<f32>,
    }

    pub struct Net {
        layers: Vec<Layer>,
        acts: Vec<Array2<f32>>,
        grads: Vec<Array2<f32>>,
        t: i32,
    }

    impl Net {
        pub fn new(sizes: &[usize], seed: u64) -> Self {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut layers = Vec::new();
            let mut acts = vec![Array2::zeros((B, sizes[0]))];
            let mut grads = vec![Array2::zeros((B, sizes[0]))];
            for w in sizes.windows(2) {
                let bound = 1.0 / (w[0] as f32).sqrt();
                layers.push(Layer {
                    w: Array2::from_shape_fn((w[0], w[1]), |_| rng.gen_range(-bound..bound)),
                    b: Array1::zeros(w[1]),
                    gw: Array2::zeros((w[0], w[1])),
                    gb: Array1::zeros(w[1]),
                    mw: Array2::zeros((w[0], w[1])),
                    vw: Array2::zeros((w[0], w[1])),
                    mb: Array1::zeros(w[1]),
                    vb: Array1::zeros(w[1]),
                });
                acts.push(Array2::zeros((B, w[1])));
                grads.push(Array2::zeros((B, w[1])));
            }
            Self {
                layers,
                acts,
                grads,
                t: 0,
            }
        }

        pub fn forward(&mut self, x: &Array2<f32>) -> &Array2<f32> {
            self.acts[0].assign(x);
            let n = self.layers.len();
            for i in 0..n {
                let (lo, hi) = self.acts.split_at_mut(i + 1);
                let out = &mut hi[0];
                out.assign(&self.layers[i].b.broadcast(out.raw_dim()).unwrap());
                general_mat_mul(1.0, &lo[i], &self.layers[i].w, 1.0, out);
                if i + 1 < n {
                    out.mapv_inplace(|v| v.max(0.0));
                }
            }
            &self.acts[n]
        }

        /// Backward from `grads[last]` (filled by the caller).
        pub fn backward(&mut self) {
            for i in (0..self.layers.len()).rev() {
                let (lo, hi) = self.grads.split_at_mut(i + 1);
                let dout = &hi[0];
                let l = &mut self.layers[i];
                general_mat_mul(1.0, &self.acts[i].t(), dout, 0.0, &mut l.gw);
                l.gb.assign(&dout.sum_axis(Axis(0)));
                if i > 0 {
                    let dx = &mut lo[i];
                    general_mat_mul(1.0, dout, &l.w.t(), 0.0, dx);
                    Zip::from(dx).and(&self.acts[i]).for_each(|d, &a| {
                        if a <= 0.0 {
                            *d = 0.0
                        }
                    });
                }
            }
        }

        pub fn out_grad(&mut self) -> &mut Array2<f32> {
            let n = self.grads.len() - 1;
            &mut self.grads[n]
        }

        pub fn adam(&mut self, lr: f32) {
            self.t += 1;
            let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-5f32);
            let bc1 = 1.0 - b1.powi(self.t);
            let bc2 = (1.0 - b2.powi(self.t)).sqrt();
            // flush subnormal moments, as hirl::nn::Adam does
            let fz = |x: f32| if x.abs() < f32::MIN_POSITIVE { 0.0 } else { x };
            let upd = |p: &mut f32, g: f32, m: &mut f32, v: &mut f32| {
                *m = fz(b1 * *m + (1.0 - b1) * g);
                *v = fz(b2 * *v + (1.0 - b2) * g * g);
                *p -= lr / bc1 * *m / (v.sqrt() / bc2 + eps);
            };
            for l in &mut self.layers {
                Zip::from(&mut l.w)
                    .and(&l.gw)
                    .and(&mut l.mw)
                    .and(&mut l.vw)
                    .for_each(|p, &g, m, v| upd(p, g, m, v));
                Zip::from(&mut l.b)
                    .and(&l.gb)
                    .and(&mut l.mb)
                    .and(&mut l.vb)
                    .for_each(|p, &g, m, v| upd(p, g, m, v));
            }
        }
    }

    pub struct Dqn {
        q: Net,
        target: Net,
        obs: Array2<f32>,
        next_obs: Array2<f32>,
        actions: Vec<usize>,
    }

    impl Dqn {
        pub fn new() -> Self {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            Self {
                q: Net::new(&[4, 128, 128, 2], 1),
                target: Net::new(&[4, 128, 128, 2], 1),
                obs: Array2::from_shape_fn((B, 4), |_| rng.gen::<f32>()),
                next_obs: Array2::from_shape_fn((B, 4), |_| rng.gen::<f32>()),
                actions: (0..B).map(|i| i % 2).collect(),
            }
        }

        pub fn step(&mut self) -> f32 {
            let qn = self.target.forward(&self.next_obs);
            let y: Vec<f32> = qn
                .rows()
                .into_iter()
                .map(|r| 1.0 + 0.99 * r[0].max(r[1]))
                .collect();
            self.q.forward(&self.obs);
            let q = self.q.acts.last().unwrap().clone();
            let g = self.q.out_grad();
            g.fill(0.0);
            let mut loss = 0.0;
            for i in 0..B {
                let d = q[[i, self.actions[i]]] - y[i];
                loss += d * d / B as f32;
                g[[i, self.actions[i]]] = 2.0 * d / B as f32;
            }
            self.q.backward();
            self.q.adam(1e-3);
            loss
        }
    }

    pub struct Critic {
        net: Net,
        x: Array2<f32>,
    }

    impl Critic {
        pub fn new() -> Self {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
            Self {
                net: Net::new(&[4, 256, 256, 1], 2),
                x: Array2::from_shape_fn((B, 4), |_| rng.gen::<f32>()),
            }
        }

        pub fn step(&mut self) -> f32 {
            let out = self.net.forward(&self.x).clone();
            let g = self.net.out_grad();
            let mut loss = 0.0;
            for i in 0..B {
                let d = out[[i, 0]] - 0.5;
                loss += d * d / B as f32;
                g[[i, 0]] = 2.0 * d / B as f32;
            }
            self.net.backward();
            self.net.adam(1e-3);
            loss
        }
    }
}

fn bench_dqn(c: &mut Criterion) {
    let mut g = c.benchmark_group("dqn_update");
    g.throughput(Throughput::Elements(1));
    let mut b = DqnB::new();
    g.bench_function("runtime_dfdx", |bch| bch.iter(|| black_box(b.step())));
    let mut a = const_dfdx::Dqn::new();
    g.bench_function("const_dfdx", |bch| bch.iter(|| black_box(a.step())));
    let mut h = handwritten::Dqn::new();
    g.bench_function("handwritten", |bch| bch.iter(|| black_box(h.step())));
    g.finish();
    let mut g = c.benchmark_group("dqn_update_flops");
    g.throughput(Throughput::Elements(dqn_flops(4, 128, 2)));
    g.bench_function("runtime_dfdx", |bch| bch.iter(|| black_box(b.step())));
    g.finish();
}

fn bench_critic(c: &mut Criterion) {
    let mut g = c.benchmark_group("critic_256");
    g.throughput(Throughput::Elements(critic_flops(4, 256)));
    let mut b = CriticB::new();
    g.bench_function("runtime_dfdx", |bch| bch.iter(|| black_box(b.step())));
    let mut a = const_dfdx::Critic::new();
    g.bench_function("const_dfdx", |bch| bch.iter(|| black_box(a.step())));
    let mut h = handwritten::Critic::new();
    g.bench_function("handwritten", |bch| bch.iter(|| black_box(h.step())));
    g.finish();
}

fn bench_sac(c: &mut Criterion) {
    let mut g = c.benchmark_group("sac_update");
    g.throughput(Throughput::Elements(1));
    let mut s = SacB::new();
    g.bench_function("runtime_dfdx", |bch| bch.iter(|| black_box(s.step())));
    g.finish();
}

fn bench_kernel(c: &mut Criterion) {
    use hirl::nn::kernel::{matmul, Layout::*};
    let mut g = c.benchmark_group("kernel");
    // (name, m, k, n, lhs layout, rhs layout): SAC's [256, 256] critic and
    // TD3's [400, 300] one at batch 256.
    let shapes = [
        ("sac_fwd_256x256x256", 256, 256, 256, Plain, Plain),
        ("sac_dx_256x256x256", 256, 256, 256, Plain, Transposed),
        ("sac_dw_256x256x256", 256, 256, 256, Transposed, Plain),
        ("sac_head_256x256x1", 256, 256, 1, Plain, Plain),
        ("td3_fwd_256x400x300", 256, 400, 300, Plain, Plain),
        ("td3_dx_256x300x400", 256, 300, 400, Plain, Transposed),
        ("td3_dw_400x256x300", 400, 256, 300, Transposed, Plain),
    ];
    for (name, m, k, n, la, lb) in shapes {
        let (a, b) = (vec![0.5f32; m * k], vec![0.25f32; k * n]);
        let mut out = vec![0.0f32; m * n];
        g.throughput(Throughput::Elements((2 * m * k * n) as u64));
        g.bench_function(format!("gemm019/{name}"), |bch| {
            bch.iter(|| matmul((m, k, n), &a, la, &b, lb, &mut out, false))
        });
        if la == Plain && lb == Plain {
            let dev = Cpu::default();
            let x: T2 = dev.tensor_from_vec(a.clone(), (m, k));
            let w: T2 = dev.tensor_from_vec(b.clone(), (k, n));
            g.bench_function(format!("dfdx_gemm015/{name}"), |bch| {
                bch.iter(|| black_box(x.clone().matmul(w.clone())))
            });
        }
    }
    g.finish();
}

fn bench_conv(c: &mut Criterion) {
    use hirl::nn::{
        Activation, Conv2d, Conv2dSpec, ImageLayout, ImageShape, Init, InputGrad, Weights,
    };
    use rayon::prelude::*;
    let mut g = c.benchmark_group("conv");
    let atari = ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap();
    let car = ImageShape::new(3, 96, 96, ImageLayout::Hwc).unwrap();
    // (name, batch, input, spec); each layer's input is the previous output.
    let mut layers = Vec::new();
    for (net, batch, input, specs) in [
        (
            "atari",
            256,
            atari,
            [
                Conv2dSpec::new(32, 8, 4),
                Conv2dSpec::new(64, 4, 2),
                Conv2dSpec::new(64, 3, 1),
            ],
        ),
        (
            "atari_xuance",
            256,
            atari,
            [
                Conv2dSpec::new(32, 8, 4).padding(2),
                Conv2dSpec::new(64, 4, 2).padding(1),
                Conv2dSpec::new(64, 3, 1).padding(1),
            ],
        ),
        (
            "carracing",
            32,
            car,
            [
                Conv2dSpec::new(16, 8, 4).padding(2),
                Conv2dSpec::new(16, 4, 2).padding(1),
                Conv2dSpec::new(32, 3, 1).padding(1),
            ],
        ),
    ] {
        let mut shape = input;
        for (i, spec) in specs.into_iter().enumerate() {
            layers.push((
                format!("{net}_l{}_b{batch}", i + 1),
                batch,
                shape,
                spec,
                i == 0,
            ));
            shape = spec.output_shape(&shape).unwrap();
        }
    }
    let dev = Cpu::default();
    for (name, batch, input, spec, first) in layers {
        let layer =
            Conv2d::new(&dev, input, spec, Init::default(), &mut nn::seeded_rng(0)).unwrap();
        let out = layer.output_shape();
        let macs = batch
            * out.height
            * out.width
            * out.channels
            * spec.kernel
            * spec.kernel
            * input.channels;
        let x = vec![0.5f32; batch * input.len()];
        g.throughput(Throughput::Elements((2 * macs) as u64));
        g.bench_function(format!("forward/{name}"), |bch| {
            bch.iter(|| black_box(layer.forward_values(&x, batch, Activation::ReLU).unwrap()))
        });
        let input_grad = if first {
            InputGrad::Skipped
        } else {
            InputGrad::Needed
        };
        let passes = if first { 4 } else { 6 };
        g.throughput(Throughput::Elements((passes * macs) as u64));
        let mut grads = nn::Grads::leaky();
        let mut gz = vec![0.0f32; batch * out.len()];
        let mut gx = (input_grad == InputGrad::Needed).then(|| vec![0.0f32; x.len()]);
        g.bench_function(format!("forward_backward/{name}"), |bch| {
            bch.iter(|| {
                let (z, kept) = layer
                    .forward_kept(&x, batch, Activation::ReLU, true)
                    .unwrap();
                gz.fill(1.0);
                if let Some(gx) = gx.as_mut() {
                    gx.par_chunks_mut(1 << 16).for_each(|p| p.fill(0.0));
                }
                layer
                    .backward_values(
                        &x,
                        kept.as_deref(),
                        &z,
                        Activation::ReLU,
                        &mut gz,
                        &mut grads,
                        Weights::Train,
                        gx.as_deref_mut(),
                    )
                    .unwrap();
                black_box(gz[0])
            })
        });
    }
    g.finish();
}

/// A whole Atari encoder and head, forward and backward at batch 256 as a
/// PPO minibatch runs it: input / 255, the three conv layers, fc 512 and a
/// 10-wide output, loss = sum. `nature`: SB3's NatureCNN (no padding);
/// `xuance`: AC_CNN_Atari (padding (k - s) // 2). `benches/torch_conv.py`
/// times torch's same networks.
fn bench_encoder(c: &mut Criterion) {
    use hirl::nn::{Activation, Cnn, CnnSpec, ImageLayout, ImageShape, Mlp};
    let mut g = c.benchmark_group("encoder");
    let dev = Cpu::default();
    let shape = ImageShape::new(4, 84, 84, ImageLayout::Chw).unwrap();
    let batch = 256;
    let x: Vec<f32> = (0..batch * shape.len()).map(|i| (i % 251) as f32).collect();
    let xt: T2 = dev.tensor_from_vec(x, (batch, shape.len()));
    for (name, pad) in [("nature", [0, 0, 0]), ("xuance", [2, 1, 1])] {
        let spec = CnnSpec::new(&[32, 64, 64], &[8, 4, 3], &[4, 2, 1], &pad)
            .unwrap()
            .input_scale(1.0 / 255.0);
        let mut rng = nn::seeded_rng(0);
        let cnn = Cnn::new(&dev, shape, &spec, &mut rng).unwrap();
        let head_spec = NetSpec::new(vec![512]);
        let head = Mlp::new(
            &dev,
            cnn.out_dim(),
            10,
            &head_spec,
            Activation::Identity,
            &mut rng,
        )
        .unwrap();
        g.bench_function(format!("forward_backward/atari_{name}_b{batch}"), |bch| {
            bch.iter(|| {
                let h = cnn.forward(xt.leaky_trace()).unwrap();
                black_box(head.forward(h).unwrap().sum().backward())
            })
        });
    }
    g.finish();
}

fn config() -> Criterion {
    hirl::run::allocator::tune_allocator();
    Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_dqn, bench_critic, bench_sac, bench_kernel, bench_conv, bench_encoder
}
criterion_main!(benches);
