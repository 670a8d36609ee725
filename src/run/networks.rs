//! Where a run's networks go and come from: `save_networks` writes hirl's
//! own format (exact, for warm starts and `concepts_from`) and, beside it,
//! a `.safetensors` copy other frameworks can load ([`crate::nn::safetensors`]:
//! PyTorch `nn.Linear` names and shapes, metadata with the architecture, the
//! run and the observation normalisation statistics); `init_from` and
//! `concepts_from` read either.

use super::eval::SavedEvaluation;
use super::setup::RunConfig;
use crate::agent::Learner;
use crate::checkpoint::{Archive, CheckpointError, Persist};
use crate::env::VecNormalize;
use crate::nn::{safetensors, Exportable};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An agent's networks as a [`Persist`] value (warm starts, hirl's format):
/// their architecture (kinds, layer sizes, activations), which loading
/// must match, then their parameters.
pub struct Networks<'a>(pub &'a mut dyn Learner);

impl Persist for Networks<'_> {
    fn persist(&mut self, ar: &mut Archive) -> Result<(), CheckpointError> {
        ar.expect("architecture", &architecture(self.0).to_string())?;
        self.0.persist_networks(ar)
    }
}

/// The architecture of every network of `agent`, by name (the
/// `networks` entry of a `.safetensors` file's metadata).
fn architecture(agent: &mut dyn Learner) -> serde_json::Value {
    agent
        .networks()
        .iter()
        .map(|(name, net)| (name.to_string(), net.architecture()))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// True for a `.safetensors` path.
pub fn is_safetensors(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "safetensors")
}

/// The `.safetensors` file written beside networks saved to `path`
/// (`path` itself if it ends in `.safetensors`).
pub fn safetensors_path(path: &Path) -> PathBuf {
    path.with_extension("safetensors")
}

fn nets_err(path: &Path, e: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::invalid(&path.display().to_string(), e)
}

/// Loads networks saved by a run (hirl's format, or `.safetensors` with
/// the layout [`save`] writes) into `agent`.
pub fn load(agent: &mut dyn Learner, path: &Path) -> Result<(), CheckpointError> {
    if !is_safetensors(path) {
        return Archive::load_file(&mut Networks(agent), path);
    }
    let bytes = std::fs::read(path).map_err(|e| nets_err(path, e))?;
    let meta = safetensors::metadata(&bytes).map_err(|e| nets_err(path, e))?;
    // Shapes first (the error names the tensor), then what shapes do not
    // show (activations, kinds); on an error the agent is not to be used.
    safetensors::decode_into(&mut agent.networks(), &bytes).map_err(|e| nets_err(path, e))?;
    let ours = architecture(agent);
    match meta
        .get("networks")
        .map(|n| serde_json::from_str::<serde_json::Value>(n))
    {
        Some(Ok(theirs)) if theirs == ours => Ok(()),
        Some(Ok(theirs)) => Err(nets_err(
            path,
            format!(
                "networks of another architecture: the file records {theirs}, \
                 this run has {ours}"
            ),
        )),
        _ => Err(nets_err(path, "no `networks` architecture in its metadata")),
    }
}

/// The metadata of a run's `.safetensors`: `env`, `run` (label), `seed`,
/// `steps`, `obs_normalization` (the JSON of the loop's `NormalizeStats`:
/// whether observations are normalised, mean, var, epsilon and clip,
/// applied as `clip((obs - mean) / sqrt(var + epsilon))`), and what `hirl
/// eval` needs to rebuild and replay the agent: `algo`, `overrides` (a JSON
/// list of `key=value` with TOML values, in the order applied), `budget`,
/// `env_kwargs` (JSON, if any) and `evaluation` (the evaluation these
/// networks were scored by, [`SavedEvaluation`] as JSON, if any).
pub fn metadata(
    cfg: &RunConfig,
    venv: &VecNormalize,
    step: u64,
    evaluation: Option<&SavedEvaluation>,
) -> BTreeMap<String, String> {
    let stats =
        serde_json::to_string(&venv.stats()).unwrap_or_else(|e| format!("\"unavailable: {e}\""));
    let overrides: Vec<String> = cfg
        .overrides
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let mut meta = BTreeMap::from([
        ("env".to_string(), cfg.env.clone()),
        ("run".to_string(), cfg.label.clone()),
        ("seed".to_string(), cfg.seed.to_string()),
        ("steps".to_string(), step.to_string()),
        ("obs_normalization".to_string(), stats),
        ("algo".to_string(), cfg.algo.clone()),
        (
            "overrides".to_string(),
            serde_json::json!(overrides).to_string(),
        ),
        ("budget".to_string(), cfg.steps.to_string()),
    ]);
    if let Some(k) = &cfg.env_options.kwargs {
        meta.insert("env_kwargs".to_string(), k.to_string());
    }
    if let Some(e) = evaluation {
        meta.insert("evaluation".to_string(), e.to_json().to_string());
    }
    meta
}

/// Saves `agent`'s networks to `path` (hirl's format) and to
/// [`safetensors_path`] with `metadata`; a `.safetensors` `path` gets only
/// the safetensors file.
pub fn save(
    agent: &mut dyn Learner,
    path: &Path,
    metadata: &BTreeMap<String, String>,
) -> Result<(), CheckpointError> {
    if !is_safetensors(path) {
        Archive::save_file(&mut Networks(&mut *agent), path)?;
    }
    let st = safetensors_path(path);
    let nets = agent.networks();
    let refs: Vec<(&str, &dyn Exportable)> = nets.iter().map(|(n, net)| (*n, &**net)).collect();
    safetensors::save(&st, &refs, metadata).map_err(|e| nets_err(&st, e))
}
