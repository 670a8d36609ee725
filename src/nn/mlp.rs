//! Multi-layer perceptron with configurable hidden sizes and activations.

use super::linear::{dense_backward, put_grad, take_grad, DenseGrads, ParamGrads};
use super::{
    Activation, HasParams, Init, Linear, NnError, ParamMut, ParamRef, Result, Tp, Weights, T2,
};
use dfdx::prelude::*;
use rand::Rng;

/// Hidden-layer specification shared by all network heads.
#[derive(Debug, Clone, PartialEq)]
pub struct NetSpec {
    /// Hidden layer sizes (`net_arch`), each `>= 1`. May be empty (a single
    /// affine map).
    pub hidden: Vec<usize>,
    /// Activation after every hidden layer.
    pub activation: Activation,
    /// Initialisation of the hidden layers.
    pub init: Init,
    /// Initialisation of the output layer (`None`: same as `init`).
    pub output_init: Option<Init>,
}

impl NetSpec {
    /// Hidden sizes with XuanCe's defaults: ReLU, orthogonal gain 1, zero bias.
    #[must_use]
    pub fn new(hidden: Vec<usize>) -> Self {
        Self {
            hidden,
            activation: Activation::ReLU,
            init: Init::default(),
            output_init: None,
        }
    }

    /// Sets the hidden activation.
    #[must_use]
    pub fn activation(mut self, activation: Activation) -> Self {
        self.activation = activation;
        self
    }

    /// Sets the initialisation of all layers.
    #[must_use]
    pub fn init(mut self, init: Init) -> Self {
        self.init = init;
        self
    }

    /// Sets a different initialisation for the output layer (for example
    /// orthogonal gain 0.01 for a policy head).
    #[must_use]
    pub fn output_init(mut self, init: Init) -> Self {
        self.output_init = Some(init);
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if let Some(&h) = self.hidden.iter().find(|&&h| h == 0) {
            return Err(NnError::param("net_arch entry", h, ">= 1"));
        }
        self.activation.validate()?;
        self.init.validate()?;
        if let Some(i) = self.output_init {
            i.validate()?;
        }
        Ok(())
    }
}

/// `in -> hidden[0] -> ... -> out` with `activation` after each hidden layer
/// and `output_activation` after the last.
#[derive(Debug, Clone)]
pub struct Mlp {
    /// Layers, input to output.
    pub layers: Vec<Linear>,
    /// Hidden activation.
    pub activation: Activation,
    /// Output activation.
    pub output_activation: Activation,
}

impl Mlp {
    /// Builds an MLP, drawing all weights from `rng`.
    pub fn new<R: Rng + ?Sized>(
        dev: &Cpu,
        in_dim: usize,
        out_dim: usize,
        spec: &NetSpec,
        output_activation: Activation,
        rng: &mut R,
    ) -> Result<Self> {
        spec.validate()?;
        output_activation.validate()?;
        if in_dim == 0 {
            return Err(NnError::param("in_dim", in_dim, ">= 1"));
        }
        if out_dim == 0 {
            return Err(NnError::param("out_dim", out_dim, ">= 1"));
        }
        let mut layers = Vec::with_capacity(spec.hidden.len() + 1);
        let mut prev = in_dim;
        for &h in &spec.hidden {
            layers.push(Linear::new(dev, prev, h, spec.init, rng)?);
            prev = h;
        }
        let out_init = spec.output_init.unwrap_or(spec.init);
        layers.push(Linear::new(dev, prev, out_dim, out_init, rng)?);
        Ok(Self {
            layers,
            activation: spec.activation,
            output_activation,
        })
    }

    /// Input size.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim()
    }

    /// Output size.
    pub fn out_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].out_dim()
    }

    /// Forward pass on a batch `(batch, in_dim)`; pass `x.leaky_trace()` (or
    /// `x.traced(grads)`) to record a tape, a plain tensor for inference.
    pub fn forward<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        self.forward_with(x, Weights::Train)
    }

    /// Forward pass whose backward gives only the input's gradient: the
    /// network's parameters get none (a critic held fixed while the actor
    /// learns through it).
    pub fn forward_frozen<T: Tp>(&self, x: T2<T>) -> Result<T2<T>> {
        self.forward_with(x, Weights::Frozen)
    }

    /// The whole network as one tape operation: the forward pass keeps
    /// every layer's output as plain values ([`Mlp::forward_kept`]), the
    /// backward pass runs the layers' [`dense_backward`] from the last to
    /// the first ([`Mlp::backward_kept`]). The same products and sums in the
    /// same order as the layers' own ops chained (`tests/nn_mlp.rs`),
    /// without a tensor, copy or gradient entry per layer.
    fn forward_with<T: Tp>(&self, x: T2<T>, weights: Weights) -> Result<T2<T>> {
        let (x, mut tape) = x.split_tape();
        let (rows, in_dim) = *x.shape();
        if in_dim != self.in_dim() {
            return Err(NnError::shape("Mlp input columns", self.in_dim(), in_dim));
        }
        let mut xs = vec![0.0f32; rows * in_dim];
        x.copy_into(&mut xs);
        let mut acts = self.forward_kept(xs, rows)?;
        let dev = x.device().clone();
        if !T::OWNS_TAPE {
            let out = acts.pop().unwrap_or_default();
            return Ok(dev
                .tensor_from_vec(out, (rows, self.out_dim()))
                .put_tape(tape));
        }
        let z = dev.tensor_from_vec(acts[acts.len() - 1].clone(), (rows, self.out_dim()));
        let z_key = z.clone();
        let net = self.clone();
        tape.add_backward_op(move |grads| {
            let g: Vec<f32> = std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?);
            let mut params = Vec::with_capacity(net.layers.len());
            for layer in &net.layers {
                params.push(layer.take_grads(grads, weights)?);
            }
            let mut gx = take_grad(grads, &x)?;
            net.backward_kept(&acts, g, &mut params, Some(&mut gx));
            put_grad(grads, &x, gx)?;
            for (layer, p) in net.layers.iter().zip(params) {
                layer.put_grads(grads, p)?;
            }
            Ok(())
        });
        Ok(z.put_tape(tape))
    }

    /// The forward pass on plain row-major values `xs` `(rows, in_dim)`,
    /// keeping what the backward pass reads: `acts[0]` is `xs`, `acts[l +
    /// 1]` layer `l`'s output (the last is the network's output).
    pub(crate) fn forward_kept(&self, xs: Vec<f32>, rows: usize) -> Result<Vec<Vec<f32>>> {
        let mut acts = Vec::with_capacity(self.layers.len() + 1);
        acts.push(xs);
        for (i, layer) in self.layers.iter().enumerate() {
            let z = layer.forward_values(&acts[i], rows, self.layer_activation(i))?;
            acts.push(z);
        }
        Ok(acts)
    }

    /// The backward pass of [`Mlp::forward_kept`]'s `acts` for `g`, the
    /// gradient of the output: layer `l`'s weight and bias gradients are
    /// summed into `params[l]` (`None`: held fixed), the input's into
    /// `input` (`None`: not computed).
    pub(crate) fn backward_kept(
        &self,
        acts: &[Vec<f32>],
        mut g: Vec<f32>,
        params: &mut [ParamGrads],
        mut input: Option<&mut [f32]>,
    ) {
        for (i, layer) in self.layers.iter().enumerate().rev() {
            // The first layer sums into the input's gradient, the others
            // into a new buffer: the next layer's g.
            let mut gx = Vec::new();
            let sums = if i == 0 {
                DenseGrads::new(&mut params[i], input.take())
            } else {
                gx.resize(acts[i].len(), 0.0);
                DenseGrads::new(&mut params[i], Some(&mut gx))
            };
            let values = layer.values();
            let act = self.layer_activation(i);
            dense_backward(&values, &acts[i], &acts[i + 1], act, &mut g, sums);
            g = gx;
        }
    }

    /// Layer `i`'s activation: the hidden one, the output one after the last.
    fn layer_activation(&self, i: usize) -> Activation {
        if i + 1 == self.layers.len() {
            self.output_activation
        } else {
            self.activation
        }
    }

    /// Inference on a flat row-major batch; returns `(batch * out_dim)` values
    /// (no tape and no tensors: the layers' plain path, same bits as
    /// [`Mlp::forward`]).
    pub fn forward_slice(&self, x: &[f32], batch: usize) -> Result<Vec<f32>> {
        let last = self.layers.len() - 1;
        let mut h = self.layers[0].forward_values(
            x,
            batch,
            if last == 0 {
                self.output_activation
            } else {
                self.activation
            },
        )?;
        for (i, layer) in self.layers.iter().enumerate().skip(1) {
            let act = if i == last {
                self.output_activation
            } else {
                self.activation
            };
            h = layer.forward_values(&h, batch, act)?;
        }
        Ok(h)
    }
}

impl HasParams for Mlp {
    fn params(&self) -> Vec<ParamRef<'_>> {
        self.layers.iter().flat_map(|l| l.params()).collect()
    }

    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        self.layers
            .iter_mut()
            .flat_map(|l| l.params_mut())
            .collect()
    }
}
