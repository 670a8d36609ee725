//! Networks described for other frameworks: every parameter gets the name
//! PyTorch would give it, and every network a JSON description of its
//! architecture (layers, activations, how the heads combine), so a
//! `.safetensors` file ([`super::safetensors`]) can be loaded into an
//! equivalent PyTorch module.
//!
//! Names follow `nn.Sequential`: an [`Mlp`] with linear layers `L0, L1, L2`
//! and activations between them is `Sequential(L0, act, L1, act, L2)`, so
//! its layers are `0`, `2`, `4` (`0.weight`, `0.bias`, `2.weight`, ...);
//! heads prefix their parts (`trunk.0.weight`, `value.weight`,
//! `q1.2.bias`). A weight is exported as `nn.Linear` stores it, `[out, in]`
//! (hirl keeps `[in, out]`), a bias as `[out]`; a conv weight as
//! `nn.Conv2d` stores it, `[out, in, k, k]` (hirl keeps `[k * k * in, out]`
//! with rows `(ky, kx, c)`, [`TensorLayout::Conv`]). A [`Cnn`] encoder is
//! `Sequential(Conv, act, Conv, act, ..., [AdaptiveMaxPool2d])`, its convs
//! at `0`, `2`, `4`; a network with an encoder in front of a head names
//! them `encoder.*` and `head.*`.

use super::image::ImageLayout;
use super::{
    Activation, Cnn, DeterministicActor, DuelingQNetwork, HasParams, Linear, Mlp, ParamRef,
    QNetwork, Result, SquashedGaussianActor, TwinQ, LOG_STD_MAX, LOG_STD_MIN,
};
use serde_json::{json, Value};

/// A network that can leave hirl: PyTorch-style parameter names, an
/// architecture description, and its output on a batch (to check an
/// exported copy against).
pub trait Exportable: HasParams {
    /// The names of [`HasParams::params`], in the same order, relative to
    /// the network (`"0.weight"`).
    fn param_names(&self) -> Vec<String>;

    /// The architecture as JSON: `kind` and the parts it combines (see
    /// each implementation).
    fn architecture(&self) -> Value;

    /// The network's output on a row-major batch of `batch` inputs
    /// (`kind`-specific; see each implementation), row-major.
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>>;

    /// How each parameter of [`HasParams::params`] is exported (default:
    /// matrices as linear weights, vectors as they are).
    fn layouts(&self) -> Vec<TensorLayout> {
        self.params().iter().map(TensorLayout::of).collect()
    }
}

/// How one parameter is written to an exported file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TensorLayout {
    /// As stored (biases, vectors).
    Plain,
    /// A linear weight, stored `[in, out]`, exported `[out, in]`.
    Linear,
    /// A conv weight, stored `[k * k * in, out]` with rows `(ky, kx, c)`,
    /// exported `[out, in, k, k]`.
    Conv {
        /// Kernel side.
        kernel: usize,
        /// Input channels.
        in_channels: usize,
        /// Output channels.
        out_channels: usize,
    },
}

impl TensorLayout {
    /// The default layout of a parameter: matrices are linear weights.
    pub fn of(p: &ParamRef<'_>) -> Self {
        match p {
            ParamRef::Matrix(_) => TensorLayout::Linear,
            ParamRef::Vector(_) => TensorLayout::Plain,
        }
    }
}

/// Parameter names of a CNN encoder under `prefix` (`Sequential` indices).
pub fn cnn_names(cnn: &Cnn, prefix: &str) -> Vec<String> {
    (0..cnn.convs.len())
        .flat_map(|i| linear_names(&join(prefix, &(2 * i).to_string())))
        .collect()
}

/// Export layouts of a CNN encoder's parameters.
pub fn cnn_layouts(cnn: &Cnn) -> Vec<TensorLayout> {
    cnn.convs
        .iter()
        .flat_map(|l| {
            let s = l.spec();
            [
                TensorLayout::Conv {
                    kernel: s.kernel,
                    in_channels: l.input_shape().channels,
                    out_channels: s.out_channels,
                },
                TensorLayout::Plain,
            ]
        })
        .collect()
}

/// A CNN encoder's description: `{"kind": "cnn", "conv": [layer names],
/// "input": [c, h, w], "input_layout": "hwc" | "chw", "input_scale",
/// "filters", "kernels", "strides", "paddings", "activation", "pool": [h, w]
/// or null, "flatten": "hwc"}`. Forward: input times `input_scale`, each
/// conv then the activation, the adaptive max-pool if any, then the last
/// image flattened channels-last (PyTorch's `nn.Flatten` on NCHW is
/// channels-first: permute to NHWC before flattening to match).
pub fn cnn_architecture(cnn: &Cnn, prefix: &str) -> Value {
    let input = cnn.convs[0].input_shape();
    let specs: Vec<_> = cnn.convs.iter().map(|l| l.spec()).collect();
    let mut v = json!({
        "kind": "cnn",
        "conv": (0..cnn.convs.len()).map(|i| join(prefix, &(2 * i).to_string())).collect::<Vec<_>>(),
        "input": [input.channels, input.height, input.width],
        "input_layout": match input.layout { ImageLayout::Hwc => "hwc", ImageLayout::Chw => "chw" },
        "input_scale": cnn.input_scale(),
        "filters": specs.iter().map(|s| s.out_channels).collect::<Vec<_>>(),
        "kernels": specs.iter().map(|s| s.kernel).collect::<Vec<_>>(),
        "strides": specs.iter().map(|s| s.stride).collect::<Vec<_>>(),
        "paddings": specs.iter().map(|s| s.padding).collect::<Vec<_>>(),
        "activation": activation_name(cnn.activation),
        "pool": cnn.pool.as_ref().map(|p| { let o = p.output_shape(); [o.height, o.width] }),
        "flatten": "hwc",
    });
    if let Activation::LeakyReLU(s) = cnn.activation {
        v["negative_slope"] = json!(s);
    }
    v
}

/// A CNN encoder alone; output: its features, channels-last.
impl Exportable for Cnn {
    fn param_names(&self) -> Vec<String> {
        cnn_names(self, "")
    }
    fn architecture(&self) -> Value {
        cnn_architecture(self, "")
    }
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
        self.forward_slice(input, batch)
    }
    fn layouts(&self) -> Vec<TensorLayout> {
        cnn_layouts(self)
    }
}

/// `name`, `name.weight` style joining (`prefix` may be empty).
fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// An activation's PyTorch-style name; a leaky ReLU's slope goes in the
/// description's `negative_slope`.
pub fn activation_name(a: Activation) -> &'static str {
    match a {
        Activation::Identity => "identity",
        Activation::ReLU => "relu",
        Activation::Tanh => "tanh",
        Activation::LeakyReLU(_) => "leaky_relu",
        Activation::Sigmoid => "sigmoid",
    }
}

fn linear_names(prefix: &str) -> [String; 2] {
    [join(prefix, "weight"), join(prefix, "bias")]
}

/// Parameter names of an MLP under `prefix` (`Sequential` indices).
pub fn mlp_names(mlp: &Mlp, prefix: &str) -> Vec<String> {
    (0..mlp.layers.len())
        .flat_map(|i| linear_names(&join(prefix, &(2 * i).to_string())))
        .collect()
}

/// An MLP's description: `{"kind": "mlp", "linear": [layer names], "sizes":
/// [in, hidden.., out], "activation", "output_activation"}` (plus
/// `negative_slope` for leaky ReLUs). Forward: every linear layer, the
/// activation after each but the last, `output_activation` after the last.
pub fn mlp_architecture(mlp: &Mlp, prefix: &str) -> Value {
    let mut sizes = vec![mlp.in_dim()];
    sizes.extend(mlp.layers.iter().map(Linear::out_dim));
    let mut v = json!({
        "kind": "mlp",
        "linear": (0..mlp.layers.len()).map(|i| join(prefix, &(2 * i).to_string())).collect::<Vec<_>>(),
        "sizes": sizes,
        "activation": activation_name(mlp.activation),
        "output_activation": activation_name(mlp.output_activation),
    });
    for a in [mlp.activation, mlp.output_activation] {
        if let Activation::LeakyReLU(s) = a {
            v["negative_slope"] = json!(s);
        }
    }
    v
}

fn linear_architecture(l: &Linear, name: &str) -> Value {
    json!({"kind": "linear", "name": name, "in": l.in_dim(), "out": l.out_dim()})
}

/// An MLP is `Sequential(Linear, act, ..., Linear[, output act])`; its
/// output is the last layer's (after `output_activation`).
impl Exportable for Mlp {
    fn param_names(&self) -> Vec<String> {
        mlp_names(self, "")
    }
    fn architecture(&self) -> Value {
        mlp_architecture(self, "")
    }
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
        self.forward_slice(input, batch)
    }
}

/// Heads that are one MLP (`self.mlp`) are exported as it.
macro_rules! exported_as_mlp {
    ($(#[$doc:meta])* $t:ty) => {
        $(#[$doc])*
        impl Exportable for $t {
            fn param_names(&self) -> Vec<String> {
                self.mlp.param_names()
            }
            fn architecture(&self) -> Value {
                self.mlp.architecture()
            }
            fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
                self.mlp.forward_slice(input, batch)
            }
        }
    };
}

exported_as_mlp!(
    /// `Q(s, .)` as an MLP; output: the Q-values, `n_actions` per row.
    QNetwork
);
exported_as_mlp!(
    /// An MLP with a tanh output; output: the action in `[-1, 1]`,
    /// `act_dim` per row.
    DeterministicActor
);

/// `{"kind": "dueling_q", "trunk": mlp, "value": linear, "advantage":
/// linear}`: `Q = V + A - mean_a A` on the trunk's features; output: the
/// Q-values, `n_actions` per row.
impl Exportable for DuelingQNetwork {
    fn param_names(&self) -> Vec<String> {
        let mut n = mlp_names(&self.trunk, "trunk");
        n.extend(linear_names("value"));
        n.extend(linear_names("advantage"));
        n
    }
    fn architecture(&self) -> Value {
        json!({
            "kind": "dueling_q",
            "trunk": mlp_architecture(&self.trunk, "trunk"),
            "value": linear_architecture(&self.value, "value"),
            "advantage": linear_architecture(&self.advantage, "advantage"),
        })
    }
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
        let dev = self.value.weight().device().clone();
        let x = super::tensor2(&dev, input, batch, self.trunk.in_dim())?;
        Ok(self.forward(x)?.as_vec())
    }
}

/// `{"kind": "squashed_gaussian_actor", "trunk": mlp, "mean": linear,
/// "log_std": linear, "log_std_min", "log_std_max"}`: the pre-tanh Gaussian
/// has mean `mean(f)` and log-std `clamp(log_std(f))`; output: the
/// deterministic action `tanh(mean)`, `act_dim` per row.
impl Exportable for SquashedGaussianActor {
    fn param_names(&self) -> Vec<String> {
        let mut n = mlp_names(&self.trunk, "trunk");
        n.extend(linear_names("mean"));
        n.extend(linear_names("log_std"));
        n
    }
    fn architecture(&self) -> Value {
        json!({
            "kind": "squashed_gaussian_actor",
            "trunk": mlp_architecture(&self.trunk, "trunk"),
            "mean": linear_architecture(&self.mean, "mean"),
            "log_std": linear_architecture(&self.log_std, "log_std"),
            "log_std_min": LOG_STD_MIN,
            "log_std_max": LOG_STD_MAX,
        })
    }
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
        let dev = self.mean.weight().device().clone();
        let x = super::tensor2(&dev, input, batch, self.trunk.in_dim())?;
        Ok(self.deterministic(x)?.as_vec())
    }
}

/// `{"kind": "twin_q", "q1": mlp, "q2": mlp}` on `concat(obs, action)`;
/// input rows are `obs_dim + act_dim` wide; output: `[Q1, Q2]` per row.
impl Exportable for TwinQ {
    fn param_names(&self) -> Vec<String> {
        let mut n = mlp_names(&self.q1, "q1");
        n.extend(mlp_names(&self.q2, "q2"));
        n
    }
    fn architecture(&self) -> Value {
        json!({
            "kind": "twin_q",
            "q1": mlp_architecture(&self.q1, "q1"),
            "q2": mlp_architecture(&self.q2, "q2"),
        })
    }
    fn infer(&self, input: &[f32], batch: usize) -> Result<Vec<f32>> {
        let q1 = self.q1.forward_slice(input, batch)?;
        let q2 = self.q2.forward_slice(input, batch)?;
        Ok(q1.into_iter().zip(q2).flat_map(|(a, b)| [a, b]).collect())
    }
}
