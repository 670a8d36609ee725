//! Element-wise activation functions, applied to plain values by the layers
//! (forward in place, and backward from the outputs).

use super::{NnError, Result};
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

    /// Applies the activation in place to plain values (what the layers
    /// run): tanh and the sigmoid are the vectorised ones of `fastmath`,
    /// within 2.5e-7 of the exact values.
    pub fn apply_in_place(&self, x: &mut [f32]) {
        match *self {
            Activation::Identity => {}
            // Branch-free selects (they vectorise); NaN passes through, as
            // in `apply` (f32::max would hide it).
            Activation::ReLU => x
                .iter_mut()
                .for_each(|v| *v = if *v < 0.0 { 0.0 } else { *v }),
            Activation::Tanh => super::fastmath::tanh_in_place(x),
            Activation::LeakyReLU(s) => x
                .iter_mut()
                .for_each(|v| *v *= if *v < 0.0 { s } else { 1.0 }),
            Activation::Sigmoid => super::fastmath::sigmoid_in_place(x),
        }
    }

    /// Multiplies the gradients `g` by the activation's derivative, written
    /// in terms of its outputs `y` (every activation here has one: ReLU's is
    /// `y > 0`, tanh's `1 - y^2`, the sigmoid's `y (1 - y)`; leaky ReLU's
    /// slope needs `y < 0`, which holds for a slope in `(0, 1)`, and a zero
    /// slope makes it ReLU's).
    pub fn backprop_in_place(&self, y: &[f32], g: &mut [f32]) {
        debug_assert_eq!(y.len(), g.len());
        match *self {
            Activation::Identity => {}
            // Branch-free selects, so that the loops vectorise.
            Activation::ReLU => g
                .iter_mut()
                .zip(y)
                .for_each(|(g, &y)| *g = if y > 0.0 { *g } else { 0.0 }),
            Activation::Tanh => g.iter_mut().zip(y).for_each(|(g, &y)| *g *= 1.0 - y * y),
            Activation::LeakyReLU(s) => g
                .iter_mut()
                .zip(y)
                .for_each(|(g, &y)| *g *= if y > 0.0 { 1.0 } else { s }),
            Activation::Sigmoid => g.iter_mut().zip(y).for_each(|(g, &y)| *g *= y * (1.0 - y)),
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
