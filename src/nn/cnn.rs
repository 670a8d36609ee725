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
        self.scale_input(&mut xs);
        self.forward_scaled(x.device(), xs, batch, tape, weights)
    }

    /// [`Cnn::forward`] on `batch` row-major input rows with the tape
    /// `tape`, without a tensor of the rows: the scaled copy the layers read
    /// is made straight from `rows` (one pass over the frames where a tensor
    /// costs two more: its own copy and the encoder's). Same bits.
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
        let mut xs = Reused::stale(rows.len());
        self.scaled_copy(rows, &mut xs);
        self.forward_scaled(dev, xs, batch, tape, Weights::Train)
    }

    /// The taped forward pass on the scaled input `xs` of `batch` images.
    fn forward_scaled<T: Tp>(
        &self,
        dev: &Cpu,
        xs: Reused,
        batch: usize,
        mut tape: T,
        weights: Weights,
    ) -> Result<T2<T>> {
        // With a tape that trains the weights, each layer keeps the padded
        // copy of its input that its backward pass reads.
        let keep = T::OWNS_TAPE && weights == Weights::Train;
        let (zs, kept) = self.conv_values(&xs, batch, keep)?;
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
                let input = if i == 0 { &xs[..] } else { &zs[i - 1][..] };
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

    /// Multiplies the input by the input scale (the same product as dfdx's
    /// `x * scale`), in pieces on rayon's threads (each value its own
    /// product: the same bits however the batch is cut).
    fn scale_input(&self, x: &mut [f32]) {
        use rayon::prelude::*;
        if self.input_scale != 1.0 {
            let s = self.input_scale;
            x.par_chunks_mut(1 << 16)
                .for_each(|piece| piece.iter_mut().for_each(|v| *v *= s));
        }
    }

    /// `dst = src * input_scale` value by value (the product of
    /// [`Cnn::scale_input`]), in pieces on rayon's threads.
    fn scaled_copy(&self, src: &[f32], dst: &mut [f32]) {
        use rayon::prelude::*;
        let s = self.input_scale;
        dst.par_chunks_mut(1 << 16)
            .zip(src.par_chunks(1 << 16))
            .for_each(|(d, x)| {
                if s == 1.0 {
                    d.copy_from_slice(x);
                } else {
                    d.iter_mut().zip(x).for_each(|(d, &x)| *d = x * s);
                }
            });
    }

    /// Every conv layer's output for an (already scaled) input batch, input
    /// to output, and with `keep` the padded input copies the layers keep
    /// for their backward passes ([`Conv2d::forward_kept`]).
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
        let mut scaled: Reused;
        let x = if self.input_scale == 1.0 {
            x
        } else {
            scaled = Reused::stale(x.len());
            self.scaled_copy(x, &mut scaled);
            &scaled
        };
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
