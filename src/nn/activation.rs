//! Element-wise activation functions, applied to taped or untaped tensors.

use super::{NnError, Result, Tp, T2};
use dfdx::tensor_ops::leakyrelu;
use serde::{Deserialize, Serialize};

/// An activation as a hyperparameter struct names it (`activation = "relu"`);
/// a name outside this list is a configuration error that lists the allowed
/// ones. `leaky_relu` is PyTorch's default slope 0.01.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActivationName {
    /// [`Activation::ReLU`].
    Relu,
    /// [`Activation::Tanh`].
    Tanh,
    /// [`Activation::LEAKY_RELU`].
    LeakyRelu,
    /// [`Activation::Sigmoid`].
    Sigmoid,
    /// [`Activation::Identity`].
    Identity,
}

impl From<ActivationName> for Activation {
    fn from(name: ActivationName) -> Self {
        match name {
            ActivationName::Relu => Activation::ReLU,
            ActivationName::Tanh => Activation::Tanh,
            ActivationName::LeakyRelu => Activation::LEAKY_RELU,
            ActivationName::Sigmoid => Activation::Sigmoid,
            ActivationName::Identity => Activation::Identity,
        }
    }
}

/// Activation applied after a layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// No activation (identity).
    Identity,
    /// `max(0, x)`.
    ReLU,
    /// `tanh(x)`.
    Tanh,
    /// `max(0, x) + slope * min(0, x)`; PyTorch's default slope is 0.01.
    LeakyReLU(f32),
    /// `1 / (1 + exp(-x))`.
    Sigmoid,
}

impl Activation {
    /// Leaky ReLU with PyTorch's default negative slope 0.01.
    pub const LEAKY_RELU: Activation = Activation::LeakyReLU(0.01);

    /// Checks parameters (the leaky slope must be finite and in `[0, 1)`).
    pub fn validate(&self) -> Result<()> {
        if let Activation::LeakyReLU(s) = *self {
            if !(s.is_finite() && (0.0..1.0).contains(&s)) {
                return Err(NnError::param("LeakyReLU slope", s, "[0, 1)"));
            }
        }
        Ok(())
    }

    /// Applies the activation.
    pub fn apply<T: Tp>(&self, x: T2<T>) -> T2<T> {
        match *self {
            Activation::Identity => x,
            Activation::ReLU => x.relu(),
            // tanh(x) = 2 sigmoid(2x) - 1: dfdx's tanh calls libm's tanhf per
            // element, which profiled at over half of a small-MLP PPO run;
            // the sigmoid path (one expf) is several times cheaper, and
            // agrees with tanh to within 2.5e-7 (tests/nn_core.rs).
            Activation::Tanh => ((x * 2.0).sigmoid() * 2.0) - 1.0,
            Activation::LeakyReLU(s) => leakyrelu(x, s),
            Activation::Sigmoid => x.sigmoid(),
        }
    }

    /// Applies the activation to a single value (used by the reference
    /// implementation in tests and by callers working on plain slices).
    pub fn apply_scalar(&self, x: f32) -> f32 {
        match *self {
            Activation::Identity => x,
            Activation::ReLU => x.max(0.0),
            Activation::Tanh => x.tanh(),
            Activation::LeakyReLU(s) => {
                if x >= 0.0 {
                    x
                } else {
                    s * x
                }
            }
            Activation::Sigmoid => 1.0 / (1.0 + (-x).exp()),
        }
    }
}
