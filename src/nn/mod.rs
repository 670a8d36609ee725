//! Networks for all agents, built on dfdx 0.13 tensors with runtime shapes.
//!
//! Layers are runtime-sized (`Tensor<(usize, usize), f32, Cpu>` weights)
//! so that `net_arch`, observation and action sizes can come from configs;
//! dfdx provides the tensors and reverse-mode autodiff, while this module
//! provides its own layer op, matrix kernel, parameter list, [`Adam`],
//! gradient clipping, target-network updates and checkpoints.
//!
//! # The layer op (`benches/throughput.rs`, `tests/nn_dense.rs`)
//!
//! Each layer is one tape entry, `act(x W + b)` with a hand-written backward
//! ([`Linear::forward_with`]), on gemm 0.19's AVX-512 kernels chosen at run
//! time ([`kernel`]); dfdx's own matmul calls gemm 0.15, whose AVX-512 path
//! needs nightly Rust. A frozen network ([`Weights::Frozen`]: a critic seen
//! through the actor's action) skips its weight gradients; inference runs
//! on plain slices with no tensors ([`Mlp::forward_slice`]); each layer keeps
//! a plain copy of its parameters, dropped by `params_mut`; tanh and the
//! sigmoid run on a vectorised `exp`. Measured on this machine (one thread,
//! CPU time of the throughput bench's runs), from the previous design
//! (dfdx matmul, broadcast bias op, dfdx activations) to this one: see
//! docs/benchmarks.md.
//!
//! # Pixels
//!
//! [`Conv2d`] is the same kind of tape op for a convolution: the product of
//! each image's unfolded (im2col) matrix with the `(k * k * C, filters)`
//! weight, read straight from the image on AVX-512 or AVX2 (implicit
//! products with gemm's summation order) and unfolded for the same kernel
//! elsewhere, with channels-last outputs ([`ImageShape`]; the first
//! layer also reads channels-first rows, as Gymnasium stacks Atari frames),
//! frozen weights and a skipped input gradient for the observation layer.
//! [`AdaptiveMaxPool2d`] bins as PyTorch does; [`Cnn`] chains them from
//! XuanCe's `filters` / `kernels` / `strides` lists. `tests/nn_conv.rs`
//! checks values and gradients against direct loops and finite
//! differences; `cargo bench --bench nn -- conv` and
//! `benches/torch_conv.py` time the paper's layer shapes.
//!
//! # Why runtime shapes (measured, batch 256, one core, see `benches/nn.rs`)
//!
//! dfdx's const-generic `Linear<I, O>` (option A) would need a registry of
//! every (environment, algorithm) shape; each instantiated training step
//! cost about 1 s of extra incremental compile time (2 shapes: 7.8 s, 25
//! shapes: 28 s), while this runtime-sized design (option B) compiles once
//! regardless of shapes. Adam flushes subnormal moments (they made Adam 20%
//! of a DQN update).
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
mod affine;
mod cnn;
mod conv;
mod error;
mod export;
mod fastmath;
mod heads;
mod image;
mod implicit_gemm;
mod init;
mod io;
pub mod kernel;
mod linear;
mod mlp;
mod ops;
mod params;
mod pool;
mod reuse;
pub mod safetensors;

pub use activation::{Activation, ActivationName};
pub use adam::{Adam, AdamConfig, AdamState};
pub use cnn::{Cnn, CnnSpec, EncoderInput, Rows};
pub use conv::{
    conv_weight_from_torch, conv_weight_to_torch, Conv2d, Conv2dSpec, InputGrad, COL_CHUNK,
};
pub use error::{NnError, Result};
pub use export::{
    activation_name, cnn_architecture, cnn_layouts, cnn_names, mlp_architecture, mlp_names,
    Exportable, TensorLayout,
};
pub use heads::{
    squashed_gaussian, CriticStep, DeterministicActor, DuelingQNetwork, QNetwork,
    SquashedGaussianActor, TwinQ, LOG_STD_MAX, LOG_STD_MIN,
};
pub use image::{ImageLayout, ImageShape};
pub use init::{orthogonal, Init};
pub use io::{
    load_params, persist_params, read_arrays, read_params, save_params, write_arrays, write_params,
    NamedArray,
};
pub use linear::{Linear, Weights};
pub use mlp::{Mlp, NetSpec};
pub use ops::{
    argmax_rows, entropy, gather, log_softmax, mse_to_target, softmax, tensor1, tensor2, to_vec,
};
pub use params::{
    clip_grad_norm, grad_norm, hard_update, num_params, polyak_update, target_copy, HasParams,
    ParamMut, ParamRef,
};
pub use pool::AdaptiveMaxPool2d;
pub use reuse::Reused;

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
