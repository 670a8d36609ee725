//! The HI-RL pieces shared by HI-DQN and HI-PPO: K-means concepts fitted on
//! the agent's own warm-up states (docs/method.md §3.1) and the discrete belief of
//! paper eq. 3, counted on every environment step (docs/method.md §3.5, 3.6).
//!
//! Until `concept_warmup` env steps have been seen, (state, action) pairs
//! are kept; then K-means is fitted on those states and all kept pairs are
//! counted, so the counts cover every env step from the start. Before the fit
//! every state has the uniform belief.
//!
//! Concepts are fitted on the observations the agent's networks see (after
//! observation normalisation where it is on); K-means standardises features
//! itself unless `concept_standardise` is off (the authors' raw pixels).
//! With `concept_features` (pixels only) the agent passes its network's
//! representation of each state instead (see [`CONCEPT_FEATURES_DOC`]).
//! K-means uses its own seed stream, so the HI layer never perturbs the
//! random numbers of the baseline agent it is added to.

use super::concepts::WarmupConcepts;
use crate::belief::{DiscreteBelief, DiscreteBeliefParams};
use crate::concept::FitPrecision;
use crate::config::{check, ConfigError};
use serde::{Deserialize, Serialize};

use super::AgentError;

/// What `concept_features = true` means, for the agents' docs and errors.
pub const CONCEPT_FEATURES_DOC: &str = "concepts cluster the network's representation of each \
    state (the features its heads read: the CNN encoder's output, after PPO's fc trunk where it \
    has one) instead of the raw pixels. Each state is represented by the network as it is when \
    the agent sees it: the warm-up sample mixes the encoder's versions of the warm-up period, and \
    later states are assigned with the encoder of their time, so concepts drift as it learns. \
    Pixels only; the default (false) is the authors' raw-pixel concepts";

/// Refuses `concept_features` without a CNN encoder (vector observations).
pub fn check_concept_features(on: bool, has_encoder: bool) -> Result<(), ConfigError> {
    check(
        !on || has_encoder,
        "concept_features",
        on,
        &format!("false for vector observations ({CONCEPT_FEATURES_DOC})"),
    )
}

/// The input of the concepts: `obs` itself, or the network's representation
/// of its rows (`concept_features`), computed by `represent`.
pub fn concept_input<'a>(
    obs: &'a [f32],
    features: bool,
    represent: impl FnOnce(&[f32]) -> Result<Vec<f32>, AgentError>,
) -> Result<std::borrow::Cow<'a, [f32]>, AgentError> {
    Ok(if features {
        std::borrow::Cow::Owned(represent(obs)?)
    } else {
        std::borrow::Cow::Borrowed(obs)
    })
}

/// Concept and belief settings of a discrete HI agent, keys HI-DQN and
/// HI-PPO share (flattened into their HI options, each agent with its own
/// defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HiDiscreteParams {
    /// HI: number of concepts K.
    pub n_concepts: usize,
    /// HI: env steps (over all envs) of own behaviour before K-means is fitted.
    pub concept_warmup: u64,
    /// HI: K-means on standardised features (false: on the raw
    /// observation, the authors' choice for pixels).
    pub concept_standardise: bool,
    /// HI: arithmetic of the K-means fit, "f64" (the default) or "f32" (on
    /// the warm-up sample in place, no f64 copy: the pixel presets' choice).
    #[serde(default)]
    pub concept_precision: FitPrecision,
    /// HI: Dirichlet pseudo-count of the belief (0: eq. 3 as written).
    pub pseudo_count: f64,
    /// HI: per-visit forgetting factor of the belief (1: none).
    pub forgetting: f64,
}

impl HiDiscreteParams {
    /// Range checks.
    pub fn check_ref(&self) -> Result<(), ConfigError> {
        super::concepts::validate_concept_keys(self.n_concepts, self.concept_warmup)?;
        check(
            self.pseudo_count.is_finite() && self.pseudo_count >= 0.0,
            "pseudo_count",
            self.pseudo_count,
            ">= 0",
        )?;
        check(
            self.forgetting > 0.0 && self.forgetting <= 1.0,
            "forgetting",
            self.forgetting,
            "(0, 1]",
        )
    }
}

/// Concepts plus the discrete belief over them.
#[derive(Debug, Clone)]
pub struct ConceptBelief {
    concepts: WarmupConcepts,
    n_actions: usize,
    warmup_actions: Vec<usize>,
    belief: DiscreteBelief,
    labels: Vec<usize>,
    row: Vec<f64>,
    /// Per replay slot, the id of the transition whose concept it holds and
    /// that concept ([`Self::belief_batch_replayed`]); empty until used.
    replayed: Vec<(u64, usize)>,
    /// Rows of a batch whose concept is not in `replayed`, and their states.
    misses: Vec<usize>,
    miss_states: Vec<f32>,
}

impl ConceptBelief {
    /// An unfitted concept belief; `seed` seeds K-means.
    pub fn new(
        params: HiDiscreteParams,
        obs_dim: usize,
        n_actions: usize,
        seed: u64,
    ) -> Result<Self, AgentError> {
        let belief = DiscreteBeliefParams::new(params.n_concepts, n_actions)
            .pseudo_count(params.pseudo_count)
            .forgetting(params.forgetting)
            .build()?;
        Ok(Self {
            concepts: WarmupConcepts::new(params.n_concepts, params.concept_warmup, obs_dim, seed)
                .standardise(params.concept_standardise)
                .precision(params.concept_precision),
            n_actions,
            warmup_actions: Vec::new(),
            belief,
            labels: Vec::new(),
            row: vec![0.0; n_actions],
            replayed: Vec::new(),
            misses: Vec::new(),
            miss_states: Vec::new(),
        })
    }

    /// True once K-means has been fitted.
    pub fn fitted(&self) -> bool {
        self.concepts.fitted()
    }

    /// The belief counts.
    pub fn belief(&self) -> &DiscreteBelief {
        &self.belief
    }

    /// The concept `c(s)` of each row of `obs`; `None` before the fit.
    pub fn concepts_of(&self, obs: &[f32]) -> Result<Option<Vec<usize>>, AgentError> {
        let mut labels = Vec::new();
        Ok(self.concepts.assign(obs, &mut labels)?.then_some(labels))
    }

    /// Fits the concepts on `states` now (see [`WarmupConcepts::fit_now`]);
    /// the beliefs then count the agent's own actions from the next step on.
    pub fn fit_now(&mut self, states: &[f32]) -> Result<(), AgentError> {
        self.concepts.fit_now(states)?;
        self.warmup_actions.clear();
        self.replayed.clear();
        Ok(())
    }

    /// Counts the taken actions in the concepts of `obs` (eq. 3). Before the
    /// fit the pairs are kept, and counted all at once when K-means is fitted.
    pub fn observe(&mut self, obs: &[f32], actions: &[usize]) -> Result<(), AgentError> {
        if !self.concepts.fitted() {
            self.warmup_actions.extend_from_slice(actions);
            if let Some(obs) = self.concepts.observe(obs)? {
                let actions = std::mem::take(&mut self.warmup_actions);
                self.concepts.assign(&obs, &mut self.labels)?;
                self.belief.update_batch(&self.labels, &actions)?;
            }
            return Ok(());
        }
        self.concepts.assign(obs, &mut self.labels)?;
        self.belief.update_batch(&self.labels, actions)?;
        Ok(())
    }

    /// Writes `b(.|c(s))` for each row of `obs` into `out` (`n * n_actions`);
    /// uniform before the fit.
    pub fn belief_batch(&mut self, obs: &[f32], out: &mut [f32]) -> Result<(), AgentError> {
        if !self.concepts.assign(obs, &mut self.labels)? {
            out.iter_mut()
                .for_each(|o| *o = 1.0 / self.n_actions as f32);
            return Ok(());
        }
        self.write_beliefs(out)
    }

    /// [`Self::belief_batch`] of replayed states: row `i` of `obs` is the
    /// state of transition `ids[i]`, stored in replay slot `slots[i]`. The
    /// concept of a transition is assigned the first time it is replayed and
    /// kept with its id, so each stored state is assigned once, not every
    /// time it is sampled; a state's concept depends on that state alone,
    /// so the values are `belief_batch`'s. Without ids (a batch built by
    /// hand) every row is assigned.
    pub fn belief_batch_replayed(
        &mut self,
        obs: &[f32],
        slots: &[usize],
        ids: &[u64],
        out: &mut [f32],
    ) -> Result<(), AgentError> {
        if !self.concepts.fitted() || ids.len() != slots.len() || slots.is_empty() {
            return self.belief_batch(obs, out);
        }
        let dim = obs.len() / slots.len();
        self.misses.clear();
        self.miss_states.clear();
        for (i, (&slot, &id)) in slots.iter().zip(ids).enumerate() {
            if slot >= self.replayed.len() {
                self.replayed.resize(slot + 1, (u64::MAX, 0));
            }
            if self.replayed[slot].0 != id {
                self.misses.push(i);
                self.miss_states
                    .extend_from_slice(&obs[i * dim..(i + 1) * dim]);
            }
        }
        if !self.misses.is_empty() {
            self.concepts.assign(&self.miss_states, &mut self.labels)?;
            for (&i, &k) in self.misses.iter().zip(&self.labels) {
                self.replayed[slots[i]] = (ids[i], k);
            }
        }
        self.labels.clear();
        self.labels
            .extend(slots.iter().map(|&s| self.replayed[s].1));
        self.write_beliefs(out)
    }

    /// `b(.|k)` of each concept `k` of `labels` into the rows of `out`.
    fn write_beliefs(&mut self, out: &mut [f32]) -> Result<(), AgentError> {
        for (i, &k) in self.labels.iter().enumerate() {
            self.belief.belief_into(k, &mut self.row)?;
            for (o, &p) in out[i * self.n_actions..(i + 1) * self.n_actions]
                .iter_mut()
                .zip(&self.row)
            {
                *o = p as f32;
            }
        }
        Ok(())
    }
}

impl crate::checkpoint::Persist for ConceptBelief {
    fn persist(
        &mut self,
        ar: &mut crate::checkpoint::Archive,
    ) -> Result<(), crate::checkpoint::CheckpointError> {
        if ar.is_loading() {
            self.replayed.clear();
        }
        ar.section("concepts", &mut self.concepts)?;
        ar.vec("warmup_actions", &mut self.warmup_actions)?;
        ar.section("belief", &mut self.belief)
    }
}

#[cfg(test)]
mod count_tests;
