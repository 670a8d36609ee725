//! A convolutional encoder: the input scaled (raw pixels divided by 255),
//! conv layers with an activation after each, an optional adaptive max-pool,
//! then the flattened (channels-last) features that an [`super::Mlp`] head
//! reads.

use super::conv::{Conv2d, Conv2dSpec, InputGrad};
use super::image::ImageShape;
use super::pool::AdaptiveMaxPool2d;
use super::{Activation, HasParams, Init, NnError, ParamMut, ParamRef, Result, Tp, Weights, T2};
use dfdx::prelude::{Cpu, PutTape, SplitTape};
use rand::Rng;

/// Layers of a [`Cnn`]: one [`Conv2dSpec`] per conv layer, the activation
/// after each, their initialisation and the pool after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct CnnSpec {
    /// Conv layers, input to output.
    pub convs: Vec<Conv2dSpec>,
    /// Activation after every conv layer.
    pub activation: Activation,
    /// Initialisation of every conv layer.
    pub init: Init,
    /// Output bins `(height, width)` of an adaptive max-pool after the last
    /// conv layer, if any.
    pub pool: Option<(usize, usize)>,
    /// Factor applied to every input value before the first layer (1:
    /// none; `1 / 255` for raw pixels).
    pub input_scale: f32,
}

impl CnnSpec {
    /// Conv layers with `filters[i]`, `kernels[i]`, `strides[i]` and
    /// `paddings[i]` (XuanCe's four lists), ReLU and orthogonal init with
    /// gain 1, no pool.
    pub fn new(
        filters: &[usize],
        kernels: &[usize],
        strides: &[usize],
        paddings: &[usize],
    ) -> Result<Self> {
        let n = filters.len();
        if n == 0 {
            return Err(NnError::param("cnn filters", "[]", "at least one layer"));
        }
        for (what, len) in [
            ("cnn kernels", kernels.len()),
            ("cnn strides", strides.len()),
            ("cnn paddings", paddings.len()),
        ] {
            if len != n {
                return Err(NnError::shape(what, n, len));
            }
        }
        let convs = (0..n)
            .map(|i| Conv2dSpec::new(filters[i], kernels[i], strides[i]).padding(paddings[i]))
            .collect();
        Ok(Self {
            convs,
            activation: Activation::ReLU,
            init: Init::default(),
            pool: None,
            input_scale: 1.0,
        })
    }

    /// Sets the activation after every conv layer.
    #[must_use]
    pub fn activation(mut self, activation: Activation) -> Self {
        self.activation = activation;
        self
    }

    /// Sets the initialisation of every conv layer.
    #[must_use]
    pub fn init(mut self, init: Init) -> Self {
        self.init = init;
        self
    }

    /// Adds an adaptive max-pool to `height x width` after the last layer.
    #[must_use]
    pub fn pool(mut self, height: usize, width: usize) -> Self {
        self.pool = Some((height, width));
        self
    }

    /// Multiplies every input value by `scale` before the first layer.
    #[must_use]
    pub fn input_scale(mut self, scale: f32) -> Self {
        self.input_scale = scale;
        self
    }
}

/// Conv layers, then an optional adaptive max-pool; the output row is the
/// last image, channels-last, as a flat feature vector.
#[derive(Debug, Clone)]
pub struct Cnn {
    /// Conv layers, input to output.
    pub convs: Vec<Conv2d>,
    /// Pool after the last conv layer.
    pub pool: Option<AdaptiveMaxPool2d>,
    /// Activation after every conv layer.
    pub activation: Activation,
    /// Factor applied to the input before the first layer.
    pub input_scale: f32,
}

impl Cnn {
    /// Builds the encoder for images of shape `input`, drawing the weights
    /// from `rng`; every size is checked here.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        input: ImageShape,
        spec: &CnnSpec,
        rng: &mut R,
    ) -> Result<Self> {
        spec.activation.validate()?;
        if !(spec.input_scale.is_finite() && spec.input_scale > 0.0) {
            return Err(NnError::param(
                "cnn input_scale",
                spec.input_scale,
                "finite and > 0",
            ));
        }
        let mut convs = Vec::with_capacity(spec.convs.len());
        let mut shape = input;
        for &c in &spec.convs {
            let layer = Conv2d::new(dev, shape, c, spec.init, rng)?;
            shape = layer.output_shape();
            convs.push(layer);
        }
        let pool = spec
            .pool
            .map(|(h, w)| AdaptiveMaxPool2d::new(shape, h, w))
            .transpose()?;
        Ok(Self {
            convs,
            pool,
            activation: spec.activation,
            input_scale: spec.input_scale,
        })
    }

    /// Values per input row (one image).
    pub fn in_dim(&self) -> usize {
        self.convs[0].in_dim()
    }

    /// Features per output row.
    pub fn out_dim(&self) -> usize {
        match &self.pool {
            Some(p) => p.output_shape().len(),
            None => self.convs[self.convs.len() - 1].out_dim(),
        }
    }

    /// Forward pass on a batch `(batch, C * H * W)`: trace the input to
    /// record a tape (the input gets no gradient: it is the observation).
    pub fn forward<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        self.forward_with(x, Weights::Train)
    }

    /// Forward pass with the conv weights trained or frozen.
    pub fn forward_with<T: Tp>(&self, x: T2<T>, weights: Weights) -> Result<T2<T>> {
        // The scaling is off the tape: the observation gets no gradient.
        let mut h = if self.input_scale == 1.0 {
            x
        } else {
            let (x, tape) = x.split_tape();
            (x * self.input_scale).put_tape(tape)
        };
        for (i, layer) in self.convs.iter().enumerate() {
            let input_grad = if i == 0 {
                InputGrad::Skipped
            } else {
                InputGrad::Needed
            };
            h = layer.forward_with(h, self.activation, weights, input_grad)?;
        }
        match &self.pool {
            Some(p) => p.forward(h),
            None => Ok(h),
        }
    }

    /// Inference on a flat row-major batch, with no tape (same bits as
    /// [`Cnn::forward`]).
    pub fn forward_slice(&self, x: &[f32], batch: usize) -> Result<Vec<f32>> {
        let scaled: Vec<f32>;
        let x = if self.input_scale == 1.0 {
            x
        } else {
            scaled = x.iter().map(|&v| v * self.input_scale).collect();
            &scaled
        };
        let mut h = self.convs[0].forward_values(x, batch, self.activation)?;
        for layer in &self.convs[1..] {
            h = layer.forward_values(&h, batch, self.activation)?;
        }
        match &self.pool {
            Some(p) => Ok(p.forward_values(&h, batch)?.0),
            None => Ok(h),
        }
    }
}

impl HasParams for Cnn {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.convs.iter().flat_map(|l| l.params()).collect()
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.convs.iter_mut().flat_map(|l| l.params_mut()).collect()
    }
}
