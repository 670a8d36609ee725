//! Networks for all agents, built on dfdx 0.13 tensors with runtime shapes.
//!
//! Layers are runtime-sized (`Tensor<(usize, usize), f32, Cpu>` weights)
//! so that `net_arch`, observation and action sizes can come from configs;
//! dfdx provides the tensors, kernels (gemm) and reverse-mode autodiff,
//! while this module provides its own parameter list, [`Adam`], gradient
//! clipping, target-network updates and checkpoints.
//!
//! # Why runtime shapes (measured, batch 256, one core, see `benches/nn.rs`)
//!
//! dfdx's const-generic `Linear<I, O>` (option A) would need a registry of
//! every (environment, algorithm) shape; each instantiated training step
//! cost about 1 s of extra incremental compile time (2 shapes: 7.8 s, 25
//! shapes: 28 s), while this runtime-sized design (option B) compiles once
//! regardless of shapes (the whole `nn` + `buffer` layer adds about 2.3 s to
//! an incremental build of the library) and was not slower: CPU time per
//! DQN update (4 -> [128, 128] -> 2) A 0.93-1.06 ms, B 0.72-0.82 ms; per
//! [256, 256] critic update A 2.0-2.2 ms, B 1.8-2.2 ms (about 50 GFLOP/s).
//! A hand-written ndarray/matrixmultiply forward/backward (option C) took
//! 0.60-0.65 ms and 1.9-2.2 ms: faster only on the small network, not enough
//! to leave dfdx's autodiff. Two details mattered more than the choice: the
//! bias add is one custom tape op with contiguous loops (dfdx's broadcast
//! add and its backward use a slow strided index path), and Adam flushes
//! subnormal moments (they made Adam 20% of a DQN update).
//!
//! Training pattern (see `benches/nn.rs` and the tests). Import names
//! explicitly: `Adam`, `AdamConfig` and `Linear` also exist in
//! `dfdx::prelude`, so glob-importing both is ambiguous.
//!
//! ```
//! use dfdx::prelude::{Backward, Cpu, Trace};
//! use hirl::nn::{self, Adam, AdamConfig, NetSpec, QNetwork};
//! # fn main() -> Result<(), nn::NnError> {
//! let dev = Cpu::default();
//! let spec = NetSpec::new(vec![16]);
//! let mut q = QNetwork::new(&dev, 4, 2, &spec, &mut nn::seeded_rng(0))?;
//! let mut opt = Adam::new(AdamConfig::new(1e-3)?, &q);
//! let obs = nn::tensor2(&dev, &[0.1; 8], 2, 4)?;
//! let q_all = q.forward(obs.leaky_trace())?;
//! let q_a = nn::gather(q_all, &[0, 1])?;
//! let loss = nn::mse_to_target(q_a, &[1.0, -1.0])?;
//! let mut grads = loss.backward();
//! opt.step(&mut q, &mut grads)?;
//! # Ok(())
//! # }
//! ```

mod activation;
mod adam;
mod error;
mod export;
mod heads;
mod init;
mod io;
mod linear;
mod mlp;
mod ops;
mod params;
pub mod safetensors;

pub use activation::{Activation, ActivationName};
pub use adam::{Adam, AdamConfig, AdamState};
pub use error::{NnError, Result};
pub use export::{activation_name, mlp_architecture, mlp_names, Exportable};
pub use heads::{
    squashed_gaussian, DeterministicActor, DuelingQNetwork, QNetwork, SquashedGaussianActor, TwinQ,
    LOG_STD_MAX, LOG_STD_MIN,
};
pub use init::{orthogonal, Init};
pub use io::{
    load_params, persist_params, read_arrays, read_params, save_params, write_arrays, write_params,
    NamedArray,
};
pub use linear::Linear;
pub use mlp::{Mlp, NetSpec};
pub use ops::{
    argmax_rows, entropy, gather, log_softmax, mse_to_target, softmax, tensor1, tensor2, to_vec,
};
pub use params::{
    clip_grad_norm, grad_norm, hard_update, num_params, polyak_update, target_copy, HasParams,
    ParamMut, ParamRef,
};

use dfdx::tensor::{Cpu, NoneTape, Tape, Tensor};

/// A batch matrix `(rows, cols)` of f32 on the CPU, with tape `T`.
pub type T2<T = NoneTape> = Tensor<(usize, usize), f32, Cpu, T>;
/// A vector `(len,)` of f32 on the CPU, with tape `T`.
pub type T1<T = NoneTape> = Tensor<(usize,), f32, Cpu, T>;
/// The gradient store produced by `backward()`.
pub type Grads = dfdx::tensor::Gradients<f32, Cpu>;

/// Tapes accepted by forward passes: `NoneTape` (inference) or
/// `OwnedTape<f32, Cpu>` (training).
pub trait Tp: Tape<f32, Cpu> {}
impl<T: Tape<f32, Cpu>> Tp for T {}

/// The crate-wide RNG used for initialisation, seeded from a `u64`.
pub fn seeded_rng(seed: u64) -> rand_chacha::ChaCha8Rng {
    use rand::SeedableRng;
    rand_chacha::ChaCha8Rng::seed_from_u64(seed)
}
