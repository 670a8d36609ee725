//! What the agents that read pixels share: the image an observation shape
//! describes, and the CNN encoder their `cnn_*` keys describe (XuanCe's
//! four lists `filters`, `kernels`, `strides` and the padding, plus the pool,
//! the input scale and the conv layers' orthogonal gain), checked before
//! training starts. Each agent sets its own defaults (DQN's Basic_CNN,
//! PPO's AC_CNN_Atari); for vector observations the keys are unused.

use super::AgentError;
use crate::config::{check, ConfigError};
use crate::nn::{Activation, CnnSpec, ImageShape, Init};
use serde::{Deserialize, Serialize};

/// The CNN encoder of an agent that reads pixels: its `cnn_*` keys,
/// flattened into the agent's hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CnnParams {
    /// Pixels only: filters of each conv layer of the encoder.
    #[serde(rename = "cnn_filters")]
    pub filters: Vec<usize>,
    /// Pixels only: kernel side of each conv layer.
    #[serde(rename = "cnn_kernels")]
    pub kernels: Vec<usize>,
    /// Pixels only: stride of each conv layer.
    #[serde(rename = "cnn_strides")]
    pub strides: Vec<usize>,
    /// Pixels only: zero padding of each conv layer (XuanCe: `(k - s) // 2`).
    #[serde(rename = "cnn_paddings")]
    pub paddings: Vec<usize>,
    /// Pixels only: adaptive max-pool of the last conv layer to 1 x 1.
    #[serde(rename = "cnn_pool")]
    pub pool: bool,
    /// Pixels only: factor on the raw observation before the encoder.
    #[serde(rename = "cnn_input_scale")]
    pub input_scale: f64,
    /// Pixels only: orthogonal gain of the conv layers (and, in PPO, of the
    /// representation layers `rep_arch` on their features).
    #[serde(rename = "cnn_init_gain")]
    pub init_gain: f64,
}

impl CnnParams {
    /// The encoder these keys describe, with `activation` after every conv
    /// layer; every key is checked here (the agents' `check_ref` calls it).
    pub fn spec(&self, activation: Activation) -> Result<CnnSpec, ConfigError> {
        let bad = |field: &'static str, value: &[usize], allowed: &str| {
            Err(ConfigError::OutOfRange {
                field,
                value: format!("{value:?}"),
                allowed: allowed.into(),
            })
        };
        let n = self.filters.len();
        for (field, list) in [
            ("cnn_filters", &self.filters),
            ("cnn_kernels", &self.kernels),
            ("cnn_strides", &self.strides),
        ] {
            if list.is_empty() || list.contains(&0) {
                return bad(field, list, "at least one layer, every entry >= 1");
            }
        }
        for (field, list) in [
            ("cnn_kernels", &self.kernels),
            ("cnn_strides", &self.strides),
            ("cnn_paddings", &self.paddings),
        ] {
            if list.len() != n {
                return bad(
                    field,
                    list,
                    &format!("{n} entries, one per cnn_filters entry"),
                );
            }
        }
        check(
            self.input_scale.is_finite() && self.input_scale > 0.0,
            "cnn_input_scale",
            self.input_scale,
            "finite and > 0",
        )?;
        check(
            self.init_gain.is_finite() && self.init_gain >= 0.0,
            "cnn_init_gain",
            self.init_gain,
            "finite and >= 0",
        )?;
        let spec = CnnSpec::new(&self.filters, &self.kernels, &self.strides, &self.paddings)
            .map_err(|e| ConfigError::OutOfRange {
                field: "cnn_filters",
                value: e.to_string(),
                allowed: "a valid conv stack".into(),
            })?
            .activation(activation)
            .init(Init::Orthogonal {
                gain: self.init_gain as f32,
            })
            .input_scale(self.input_scale as f32);
        Ok(if self.pool { spec.pool(1, 1) } else { spec })
    }
}

/// The image an observation of shape `obs_shape` is (`None` for a vector);
/// any other shape is refused with the shapes that are read.
pub fn image_shape(obs_shape: &[usize]) -> Result<Option<ImageShape>, AgentError> {
    match obs_shape.len() {
        1 => Ok(None),
        _ => ImageShape::from_observation_shape(obs_shape)
            .map(Some)
            .ok_or_else(|| AgentError::UnsupportedObservationShape {
                shape: obs_shape.to_vec(),
            }),
    }
}
