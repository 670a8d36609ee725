//! A convolutional encoder: the input scaled (raw pixels divided by 255),
//! conv layers with an activation after each, an optional adaptive max-pool,
//! then the flattened (channels-last) features that an [`super::Mlp`] head
//! reads.

use super::conv::{Conv2d, Conv2dSpec};
use super::image::ImageShape;
use super::pool::AdaptiveMaxPool2d;
use super::reuse::Reused;
use super::{Activation, HasParams, Init, NnError, ParamMut, ParamRef, Result, Tp, Weights, T2};
use dfdx::prelude::*;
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
/// last image, channels-last, as a flat feature vector. The input scale is
/// the first layer's ([`Conv2d::with_input_scale`]): it multiplies each
/// value as it copies the image for its products, so raw frames reach the
/// encoder without a scaled copy of their own.
#[derive(Debug, Clone)]
pub struct Cnn {
    /// Conv layers, input to output.
    pub convs: Vec<Conv2d>,
    /// Pool after the last conv layer.
    pub pool: Option<AdaptiveMaxPool2d>,
    /// Activation after every conv layer.
    pub activation: Activation,
}

/// The input batch of a taped pass: a buffer the pass owns (copied from a
/// tensor) or the caller's rows.
enum Input<'a> {
    Owned(Reused),
    Rows(&'a [f32]),
}

impl std::ops::Deref for Input<'_> {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        match self {
            Input::Owned(xs) => xs,
            Input::Rows(rows) => rows,
        }
    }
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
        for (i, &c) in spec.convs.iter().enumerate() {
            let mut layer = Conv2d::new(dev, shape, c, spec.init, rng)?;
            if i == 0 {
                layer = layer.with_input_scale(spec.input_scale)?;
            }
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
        })
    }

    /// The factor applied to every input value (the first layer's).
    pub fn input_scale(&self) -> f32 {
        self.convs[0].input_scale()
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

    /// Forward pass with the conv weights trained or frozen, as one tape
    /// operation for the whole encoder: the layers pass plain values to
    /// each other (no tensor, tape entry or gradient entry per layer), and
    /// the backward pass runs each layer's [`Conv2d::backward_values`] in
    /// turn. The arithmetic is that of the layers' own ops chained (the
    /// same bits; `tests/nn_conv.rs` checks both).
    pub fn forward_with<T: Tp>(&self, x: T2<T>, weights: Weights) -> Result<T2<T>> {
        let (x, tape) = x.split_tape();
        let (batch, in_dim) = *x.shape();
        if in_dim != self.in_dim() {
            return Err(NnError::shape("Cnn input columns", self.in_dim(), in_dim));
        }
        let mut xs = Reused::stale(batch * in_dim);
        x.copy_into(&mut xs);
        self.forward_taped(x.device(), Input::Owned(xs), batch, tape, weights)
    }

    /// [`Cnn::forward`] on `batch` row-major input rows with the tape
    /// `tape`, without a tensor of the rows: the first layer reads `rows`
    /// (its padded, scaled copy is the one pass over the frames where a
    /// tensor costs two more: its own copy and the encoder's). Same bits.
    pub fn forward_rows<T: Tp>(
        &self,
        dev: &Cpu,
        rows: &[f32],
        batch: usize,
        tape: T,
    ) -> Result<T2<T>> {
        if rows.len() != batch * self.in_dim() {
            return Err(NnError::shape(
                "Cnn input rows",
                format!("{batch} * {}", self.in_dim()),
                rows.len(),
            ));
        }
        self.forward_taped(dev, Input::Rows(rows), batch, tape, Weights::Train)
    }

    /// The taped forward pass on the input `x` (raw values) of `batch`
    /// images.
    fn forward_taped<T: Tp>(
        &self,
        dev: &Cpu,
        x: Input<'_>,
        batch: usize,
        mut tape: T,
        weights: Weights,
    ) -> Result<T2<T>> {
        // With a tape that trains the weights, each layer keeps the padded
        // copy of its input that its backward pass reads.
        let train = T::OWNS_TAPE && weights == Weights::Train;
        let (zs, kept) = self.conv_values(&x, batch, train)?;
        let last = &zs[zs.len() - 1];
        let (out, arg) = match &self.pool {
            Some(p) => {
                let (out, arg) = p.forward_values(last, batch)?;
                (out, Some(arg))
            }
            None => (last.clone(), None),
        };
        let z = dev.tensor_from_vec(out, (batch, self.out_dim()));
        if !T::OWNS_TAPE {
            return Ok(z.put_tape(tape));
        }
        // The first layer's input outlives the call only if its backward
        // pass reads it: weights that train, and no kept copy standing in.
        let first = &self.convs[0];
        let xs = match x {
            _ if !(train && first.backward_reads_input(batch, kept[0].is_some(), true, false)) => {
                None
            }
            Input::Owned(xs) => Some(xs),
            Input::Rows(rows) => {
                let mut xs = Reused::stale(rows.len());
                xs.copy_from_slice(rows);
                Some(xs)
            }
        };
        let net = self.clone();
        let z_key = z.clone();
        tape.add_backward_op(move |grads| {
            // The output's gradient, then each layer's input gradient in
            // turn (pooled buffers: no zeroed allocation per update).
            type Grad = Box<dyn std::ops::DerefMut<Target = [f32]>>;
            let mut g: Grad = Box::new(std::mem::take(&mut **grads.get_or_alloc_mut(&z_key)?));
            if let (Some(p), Some(arg)) = (&net.pool, &arg) {
                let mut gl = Reused::zeroed(zs[zs.len() - 1].len());
                p.backward_values(&g, arg, &mut gl);
                g = Box::new(gl);
            }
            for (i, layer) in net.convs.iter().enumerate().rev() {
                // Frozen weights: the first layer's backward pass would
                // compute nothing (the observation gets no gradient).
                if i == 0 && !train {
                    break;
                }
                let input = match i {
                    0 => xs.as_deref().unwrap_or(&[]),
                    _ => &zs[i - 1][..],
                };
                // The observation gets no gradient.
                let mut gx = (i > 0).then(|| Reused::zeroed(input.len()));
                layer.backward_values(
                    input,
                    kept[i].as_deref(),
                    &zs[i],
                    net.activation,
                    &mut g,
                    grads,
                    weights,
                    gx.as_deref_mut(),
                )?;
                if let Some(gx) = gx {
                    g = Box::new(gx);
                }
            }
            Ok(())
        });
        Ok(z.put_tape(tape))
    }

    /// Every conv layer's output for a (raw) input batch, input to output,
    /// and with `keep` the padded input copies the layers keep for their
    /// backward passes ([`Conv2d::forward_kept`]).
    #[allow(clippy::type_complexity)]
    fn conv_values(
        &self,
        x: &[f32],
        batch: usize,
        keep: bool,
    ) -> Result<(Vec<Vec<f32>>, Vec<Option<Reused>>)> {
        let mut zs: Vec<Vec<f32>> = Vec::with_capacity(self.convs.len());
        let mut kept = Vec::with_capacity(self.convs.len());
        for layer in &self.convs {
            let input = zs.last().map_or(x, Vec::as_slice);
            let (z, k) = layer.forward_kept(input, batch, self.activation, keep)?;
            zs.push(z);
            kept.push(k);
        }
        Ok((zs, kept))
    }

    /// Inference on a flat row-major batch, with no tape (same bits as
    /// [`Cnn::forward`]).
    pub fn forward_slice(&self, x: &[f32], batch: usize) -> Result<Vec<f32>> {
        let (mut zs, _) = self.conv_values(x, batch, false)?;
        let last = zs.pop().expect("a Cnn has at least one layer");
        match &self.pool {
            Some(p) => Ok(p.forward_values(&last, batch)?.0),
            None => Ok(last),
        }
    }
}

/// Observations on their way into a network that may start with a
/// [`Cnn`]: a tensor, or [`Rows`] that the encoder reads without a tensor
/// of them.
pub trait EncoderInput<T: Tp> {
    /// The encoder's output for these observations (`encoder: None`: the
    /// observations themselves as a tensor).
    fn encoded(self, encoder: Option<&Cnn>) -> Result<T2<T>>;
}

impl<T: Tp> EncoderInput<T> for T2<T> {
    fn encoded(self, encoder: Option<&Cnn>) -> Result<T2<T>> {
        match encoder {
            Some(cnn) => cnn.forward(self),
            None => Ok(self),
        }
    }
}

/// `n` row-major observation rows of `rows.len() / n` values and the tape
/// they start: for a [`Cnn`] the same bits as a tensor of the rows, one
/// copy of the frames instead of three ([`Cnn::forward_rows`]).
#[derive(Debug)]
pub struct Rows<'a, T> {
    /// The device the output tensors live on.
    pub dev: &'a Cpu,
    /// The observations, row after row.
    pub rows: &'a [f32],
    /// Number of rows.
    pub n: usize,
    /// The tape the pass records on (`NoneTape` for inference).
    pub tape: T,
}

impl<T: Tp> EncoderInput<T> for Rows<'_, T> {
    fn encoded(self, encoder: Option<&Cnn>) -> Result<T2<T>> {
        match encoder {
            Some(cnn) => cnn.forward_rows(self.dev, self.rows, self.n, self.tape),
            None => {
                let cols = self.rows.len().checked_div(self.n).unwrap_or(0);
                Ok(super::tensor2(self.dev, self.rows, self.n, cols)?.put_tape(self.tape))
            }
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
