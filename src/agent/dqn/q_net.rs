//! The DQN family's Q network: an optional CNN encoder (pixels) and a plain
//! or dueling MLP head, with its parameters, the Adam update and the
//! safetensors export. `dqn.rs` holds the algorithm.

use crate::agent::AgentError;
use crate::nn::{
    self, Cnn, DuelingQNetwork, HasParams, NetSpec, ParamMut, ParamRef, QNetwork, Tp, T2,
};
use dfdx::prelude::*;
use rand_chacha::ChaCha8Rng;

/// The head of the Q network: plain MLP or dueling.
#[allow(clippy::large_enum_variant)] // one per agent; boxing buys nothing
#[derive(Debug, Clone)]
enum QHead {
    Plain(QNetwork),
    Dueling(DuelingQNetwork),
}

impl QHead {
    fn forward<T: Tp>(&self, x: T2<T>) -> nn::Result<T2<T>> {
        match self {
            QHead::Plain(q) => q.forward(x),
            QHead::Dueling(q) => q.forward(x),
        }
    }

    fn exportable(&self) -> &dyn nn::Exportable {
        match self {
            QHead::Plain(q) => q,
            QHead::Dueling(q) => q,
        }
    }
}

impl HasParams for QHead {
    fn params(&self) -> Vec<ParamRef<'_>> {
        match self {
            QHead::Plain(q) => q.params(),
            QHead::Dueling(q) => q.params(),
        }
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        match self {
            QHead::Plain(q) => q.params_mut(),
            QHead::Dueling(q) => q.params_mut(),
        }
    }
}

/// The Q network: the head on the observation, or on a CNN encoder's
/// features for pixels.
#[derive(Debug, Clone)]
pub(super) struct QNet {
    encoder: Option<Cnn>,
    head: QHead,
}

impl QNet {
    /// The network on `encoder` (for image observations; `None` for
    /// vectors): a plain or `dueling` head from `head_in` inputs to
    /// `n_actions` values, its initial weights drawn from `init_rng`.
    pub(super) fn new(
        dev: &Cpu,
        encoder: Option<Cnn>,
        head_in: usize,
        n_actions: usize,
        spec: &NetSpec,
        dueling: bool,
        init_rng: &mut ChaCha8Rng,
    ) -> Result<Self, AgentError> {
        let head = if dueling {
            QHead::Dueling(DuelingQNetwork::new(
                dev, head_in, n_actions, spec, init_rng,
            )?)
        } else {
            QHead::Plain(QNetwork::new(dev, head_in, n_actions, spec, init_rng)?)
        };
        Ok(Self { encoder, head })
    }

    pub(super) fn forward<T: Tp>(&self, obs: T2<T>) -> nn::Result<T2<T>> {
        match &self.encoder {
            Some(cnn) => self.head.forward(cnn.forward(obs)?),
            None => self.head.forward(obs),
        }
    }

    /// The encoder's features of a flat batch of `n` observations, without a
    /// tape (HI-DQN's `concept_features`; `Dqn::new` refuses it without an
    /// encoder).
    pub(super) fn features(&self, obs: &[f32], n: usize) -> Result<Vec<f32>, AgentError> {
        let cnn = self
            .encoder
            .as_ref()
            .expect("concept_features needs an encoder");
        Ok(cnn.forward_slice(obs, n)?)
    }

    /// Q values of a flat batch of `n` observations, without a tape
    /// (acting and bootstrapping).
    pub(super) fn values(&self, dev: &Cpu, obs: &[f32], n: usize) -> nn::Result<Vec<f32>> {
        let features;
        let x = match &self.encoder {
            Some(cnn) => {
                features = cnn.forward_slice(obs, n)?;
                &features[..]
            }
            None => obs,
        };
        match &self.head {
            QHead::Plain(q) => q.mlp.forward_slice(x, n),
            QHead::Dueling(q) => {
                let x = nn::tensor2(dev, x, n, q.trunk.in_dim())?;
                Ok(q.forward(x)?.as_vec())
            }
        }
    }
}

impl HasParams for QNet {
    fn params(&self) -> Vec<ParamRef<'_>> {
        let mut p = self.encoder.as_ref().map_or_else(Vec::new, Cnn::params);
        p.extend(self.head.params());
        p
    }
    fn params_mut(&mut self) -> Vec<ParamMut<'_>> {
        let mut p = self
            .encoder
            .as_mut()
            .map_or_else(Vec::new, HasParams::params_mut);
        p.extend(self.head.params_mut());
        p
    }
}

/// Exported as the head it is (`mlp` or `dueling_q`); with an encoder as
/// `{"kind": "encoded", "encoder": cnn, "head": mlp or dueling_q}`, whose
/// parameters are `encoder.*` and `head.*` (names inside each part
/// relative to its prefix); output: the Q-values, `n_actions` per row.
impl nn::Exportable for QNet {
    fn param_names(&self) -> Vec<String> {
        let head = self.head.exportable().param_names();
        match &self.encoder {
            None => head,
            Some(cnn) => {
                let mut n = nn::cnn_names(cnn, "encoder");
                n.extend(head.into_iter().map(|h| format!("head.{h}")));
                n
            }
        }
    }
    fn architecture(&self) -> serde_json::Value {
        let head = self.head.exportable().architecture();
        match &self.encoder {
            None => head,
            Some(cnn) => serde_json::json!({
                "kind": "encoded",
                "encoder": nn::cnn_architecture(cnn, ""),
                "head": head,
            }),
        }
    }
    fn infer(&self, input: &[f32], batch: usize) -> nn::Result<Vec<f32>> {
        self.values(&Cpu::default(), input, batch)
    }
    fn layouts(&self) -> Vec<nn::TensorLayout> {
        let mut l = self.encoder.as_ref().map_or_else(Vec::new, nn::cnn_layouts);
        l.extend(self.head.exportable().layouts());
        l
    }
}
