//! Experiment specs (`experiments/<name>/spec.toml`) and the run plan they
//! expand to: every (environment, run, seed), with its budget, evaluation
//! interval and hyperparameter overrides, validated before anything runs.
//!
//! ```toml
//! description = "Table 1 (discrete): HI-DQN vs DQN, DDQN, Dueling DQN, PPO"
//! seeds = [123, 321, 666]
//! eval_episodes = 10
//!
//! [[env]]
//! id = "CartPole-v1"
//! full = { default = 200000, ddqn = 300000 }   # env steps per run label
//! quick = { default = 20000 }
//! eval_every = { full = 10000, quick = 2000 }
//! set = { }                                    # overrides for every run on this env
//! eval_episodes = { full = 10, quick = 1 }     # optional: replaces the spec's on this env
//! extra_seeds = [1000, 2000]                   # beyond `seeds`, full budgets only
//!
//! [[run]]
//! label = "hi-dqn-beta0"   # file name and CSV `algo` column; default: algo
//! algo = "hi-dqn"
//! set = { beta_end = 0.0 }
//!
//! [[run]]                  # warm starts (ablation-warmstart)
//! label = "hi-dqn-from-pretrained"
//! algo = "hi-dqn"
//! init_from = "pretrain"       # networks of run `pretrain` (same env and seed) at its end
//! concepts_from = "pretrain"   # K-means on `expert_states` states of its greedy policy
//! ```
//!
//! Runs that others start from are run first and save their final networks
//! next to their CSV (`<env>__<label>__<seed>.networks`). Every run writes a
//! checkpoint every `checkpoint_every` env steps (default: a tenth of its
//! budget) and `hirl reproduce` resumes interrupted runs from it.

use crate::agent;
use crate::config::ConfigError;
use crate::env;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Budgets by run label, with a `default`.
#[derive(Debug, Clone, Deserialize)]
pub struct Budget(pub BTreeMap<String, u64>);

impl Budget {
    fn get(&self, label: &str) -> Option<u64> {
        self.0.get(label).or_else(|| self.0.get("default")).copied()
    }
}

/// Evaluation intervals of the two budgets.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalEvery {
    pub full: u64,
    pub quick: u64,
}

/// One environment of a spec.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvEntry {
    pub id: String,
    pub full: Budget,
    pub quick: Budget,
    pub eval_every: EvalEvery,
    #[serde(default)]
    pub set: toml::Table,
    /// Run labels to leave out on this environment.
    #[serde(default)]
    pub skip: Vec<String>,
    /// Checkpoint intervals (default: a tenth of each run's budget).
    #[serde(default)]
    pub checkpoint_every: Option<EvalEvery>,
    /// Overrides for one run label on this environment, applied after the
    /// run's own `set` (e.g. XuanCe's MuJoCo settings on the MuJoCo rows).
    #[serde(default)]
    pub run_set: BTreeMap<String, toml::Table>,
    /// Evaluation episodes on this environment (default: the spec's
    /// `eval_episodes` for both budgets), e.g. fewer for a quick budget on a
    /// slow simulator.
    #[serde(default)]
    pub eval_episodes: Option<EvalEvery>,
    /// Seeds run on this environment after the spec's `seeds` (the headline
    /// subset), with the full budgets only; `--seeds` replaces both.
    #[serde(default)]
    pub extra_seeds: Vec<u64>,
}

/// One algorithm configuration of a spec.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunEntry {
    pub algo: String,
    #[serde(default)]
    pub label: Option<String>,
    #[serde(default)]
    pub set: toml::Table,
    /// Start from the final networks of this run label (same env and seed).
    #[serde(default)]
    pub init_from: Option<String>,
    /// Fit the HI concepts on states of this run label's final greedy policy.
    #[serde(default)]
    pub concepts_from: Option<String>,
}

impl RunEntry {
    /// The label (defaults to the algorithm name).
    pub fn label(&self) -> &str {
        self.label.as_deref().unwrap_or(&self.algo)
    }
}

/// A parsed `spec.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub description: String,
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    #[serde(default = "default_episodes")]
    pub eval_episodes: usize,
    /// States of the expert policy for `concepts_from` (the authors used 10,000).
    #[serde(default = "default_expert_states")]
    pub expert_states: usize,
    pub env: Vec<EnvEntry>,
    pub run: Vec<RunEntry>,
    /// Pairs `[first, second]` of run labels that RESULTS.md compares with
    /// the verdict rule (first in the role of HI), beyond the fixed HI pairs.
    #[serde(default)]
    pub compare: Vec<[String; 2]>,
}

fn default_seeds() -> Vec<u64> {
    vec![123, 321, 666]
}

fn default_episodes() -> usize {
    10
}

fn default_expert_states() -> usize {
    10_000
}

/// A run another run starts from.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub label: String,
    pub algo: String,
    pub overrides: Vec<(String, toml::Value)>,
}

/// One planned run.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Position in the plan of the whole spec (see [`super::plan`]): the
    /// `--run-index` and Slurm array task id that address this run.
    pub index: usize,
    pub env: String,
    pub label: String,
    pub algo: String,
    pub seed: u64,
    pub steps: u64,
    pub eval_every: u64,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    pub checkpoint_every: u64,
    pub overrides: Vec<(String, toml::Value)>,
    /// Networks to start from.
    pub init_from: Option<Source>,
    /// Policy whose states the concepts are fitted on.
    pub concepts_from: Option<Source>,
    /// Other runs start from this one: save its final networks.
    pub save_networks: bool,
}

impl PlannedRun {
    /// `<env>__<label>__<seed>.networks` under `dir`: the final networks of
    /// a run that others start from.
    pub fn networks_path(&self, dir: &Path) -> PathBuf {
        self.csv_path(dir).with_extension("networks")
    }

    /// The networks file of `source` for this run's env and seed.
    pub fn source_networks(&self, source: &Source, dir: &Path) -> PathBuf {
        PlannedRun {
            label: source.label.clone(),
            ..self.clone()
        }
        .networks_path(dir)
    }

    /// True when the run starts from another run's networks or policy.
    pub fn depends(&self) -> bool {
        self.init_from.is_some() || self.concepts_from.is_some()
    }

    /// Complete: its CSV exists (and its networks, if others need them).
    pub fn complete(&self, dir: &Path) -> bool {
        self.csv_path(dir).is_file() && (!self.save_networks || self.networks_path(dir).is_file())
    }
    /// `<env>__<label>__<seed>.csv` under `dir`.
    pub fn csv_path(&self, dir: &Path) -> PathBuf {
        dir.join(format!(
            "{}__{}__{}.csv",
            super::csv_log::env_in_file_name(&self.env),
            self.label,
            self.seed
        ))
    }
}

/// The experiments under `dir` (folders with a `spec.toml`), sorted.
pub fn list(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("spec.toml").is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    names
}

/// Reads and parses `dir/<name>/spec.toml`.
pub fn load(dir: &Path, name: &str) -> Result<Spec, ConfigError> {
    load_text(dir, name).map(|(spec, _)| spec)
}

/// [`load`], also returning the spec's text (for its hash).
pub fn load_text(dir: &Path, name: &str) -> Result<(Spec, String), ConfigError> {
    let path = dir.join(name).join("spec.toml");
    if !path.is_file() {
        let known = list(dir);
        return Err(
            ConfigError::unknown("experiment", name, known.iter().map(String::as_str))
                .given_in(&format!("no {}", path.display())),
        );
    }
    let text = std::fs::read_to_string(&path).map_err(|e| ConfigError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let spec = toml::from_str(&text).map_err(|e| ConfigError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok((spec, text))
}

fn table_overrides(t: &toml::Table) -> Vec<(String, toml::Value)> {
    t.iter().map(|(k, v)| (k.clone(), v.clone())).collect()
}

/// Expands a spec into runs (env-major, then run, then seed) and validates
/// each against its environment and algorithm; `seeds` replaces the spec's
/// (its `seeds` and, with the full budgets, each env's `extra_seeds`).
pub fn plan(
    spec: &Spec,
    quick: bool,
    seeds: Option<&[u64]>,
) -> Result<Vec<PlannedRun>, ConfigError> {
    plan_envs(spec, quick, seeds, |_| true)
}

/// [`plan`] of only the environments `keep` accepts; the others are not
/// checked but keep their place in the numbering, so a run has the same
/// [`PlannedRun::index`] whichever environments are planned.
pub fn plan_envs(
    spec: &Spec,
    quick: bool,
    seeds: Option<&[u64]>,
    keep: impl Fn(&EnvEntry) -> bool,
) -> Result<Vec<PlannedRun>, ConfigError> {
    check_names(spec)?;
    let chosen = seeds;
    let seeds = seeds.unwrap_or(&spec.seeds);
    if seeds.is_empty() {
        return Err(ConfigError::OutOfRange {
            field: "seeds",
            value: "[]".into(),
            allowed: "at least one seed".into(),
        });
    }
    for label in spec.compare.iter().flatten() {
        if !spec.run.iter().any(|r| r.label() == label) {
            return Err(ConfigError::unknown(
                "run label in `compare`",
                label,
                spec.run.iter().map(RunEntry::label),
            ));
        }
    }
    let mut runs = Vec::new();
    let mut index = 0;
    for e in &spec.env {
        let on_env: Vec<&RunEntry> = spec
            .run
            .iter()
            .filter(|r| !e.skip.iter().any(|s| s == r.label()))
            .collect();
        let mut env_seeds = seeds.to_vec();
        if chosen.is_none() && !quick {
            env_seeds.extend(&e.extra_seeds);
        }
        if let Some(dup) = env_seeds
            .iter()
            .enumerate()
            .find(|(i, s)| env_seeds[..*i].contains(s))
        {
            return Err(ConfigError::OutOfRange {
                field: if chosen.is_some() {
                    "--seeds"
                } else {
                    "seeds/extra_seeds"
                },
                value: format!("{} twice on {}", dup.1, e.id),
                allowed: "seeds that differ from each other".into(),
            });
        }
        if !keep(e) {
            index += on_env.len() * env_seeds.len();
            continue;
        }
        if let Some(label) = e
            .run_set
            .keys()
            .find(|l| !on_env.iter().any(|r| r.label() == *l))
        {
            return Err(ConfigError::unknown(
                "run label in run_set",
                label,
                on_env.iter().map(|r| r.label()),
            )
            .given_in(&format!("env {}", e.id)));
        }
        // An unknown id, or a simulator whose set-up is missing (the error
        // names the set-up script): either way nothing runs.
        let env_spec = env::spec(&e.id).map_err(|err| match err {
            env::EnvError::UnknownId { .. } => ConfigError::UnknownEnv { id: e.id.clone() },
            other => ConfigError::Env(other.to_string()),
        })?;
        let eval_every = if quick {
            e.eval_every.quick
        } else {
            e.eval_every.full
        };
        for r in &on_env {
            let overrides = run_overrides(e, r);
            agent::check(&r.algo, &env_spec, &overrides).map_err(|err| in_run(err, e, r))?;
            let source = |field: &'static str, label: &Option<String>| {
                label
                    .as_ref()
                    .map(|l| find_source(field, l, r, &on_env, e))
                    .transpose()
            };
            let init_from = source("init_from", &r.init_from)?;
            let concepts_from = source("concepts_from", &r.concepts_from)?;
            if let Some(src) = &init_from {
                check_networks_match(src, r, &overrides, &env_spec)?;
            }
            if concepts_from.is_some() && !agent::algorithm(&r.algo)?.is_hi() {
                return Err(ConfigError::OutOfRange {
                    field: "concepts_from",
                    value: format!("on `{}` ({})", r.label(), r.algo),
                    allowed: "an HI algorithm (it fits the concepts)".into(),
                });
            }
            let save_networks = on_env.iter().any(|o| {
                o.init_from.as_deref() == Some(r.label())
                    || o.concepts_from.as_deref() == Some(r.label())
            });
            let budget = if quick { &e.quick } else { &e.full };
            let steps = budget
                .get(r.label())
                .ok_or_else(|| ConfigError::OutOfRange {
                    field: "budget",
                    value: format!("none for `{}` on {}", r.label(), e.id),
                    allowed: "a `default` entry or one per run label".into(),
                })?;
            if steps == 0 || eval_every == 0 {
                return Err(ConfigError::OutOfRange {
                    field: "budget/eval_every",
                    value: "0".into(),
                    allowed: ">= 1".into(),
                });
            }
            let checkpoint_every = match &e.checkpoint_every {
                Some(c) if quick => c.quick,
                Some(c) => c.full,
                None => steps.div_ceil(10),
            };
            let eval_episodes = match &e.eval_episodes {
                Some(n) if quick => n.quick,
                Some(n) => n.full,
                None => spec.eval_episodes as u64,
            };
            if eval_episodes == 0 {
                return Err(ConfigError::OutOfRange {
                    field: "eval_episodes",
                    value: format!("0 on {}", e.id),
                    allowed: ">= 1".into(),
                });
            }
            for &seed in &env_seeds {
                runs.push(PlannedRun {
                    index,
                    env: e.id.clone(),
                    label: r.label().to_string(),
                    algo: r.algo.clone(),
                    seed,
                    steps,
                    eval_every,
                    eval_episodes: eval_episodes as usize,
                    checkpoint_every,
                    overrides: overrides.clone(),
                    init_from: init_from.clone(),
                    concepts_from: concepts_from.clone(),
                    save_networks,
                });
                index += 1;
            }
        }
    }
    Ok(runs)
}

/// Each (env, label) names one run, and every label a budget map or `skip`
/// names is a run label (a typo would silently use the default).
fn check_names(spec: &Spec) -> Result<(), ConfigError> {
    let labels: Vec<&str> = spec.run.iter().map(RunEntry::label).collect();
    if let Some(dup) = labels
        .iter()
        .enumerate()
        .find(|(i, l)| labels[..*i].contains(l))
    {
        return Err(ConfigError::OutOfRange {
            field: "[[run]] label",
            value: format!("`{}` twice", dup.1),
            allowed: "one [[run]] per label (two would write one CSV); give one a `label`".into(),
        });
    }
    for (i, e) in spec.env.iter().enumerate() {
        if spec.env[..i].iter().any(|o| o.id == e.id) {
            return Err(ConfigError::OutOfRange {
                field: "[[env]] id",
                value: format!("`{}` twice", e.id),
                allowed: "one [[env]] per environment".into(),
            });
        }
        let budgets = [("full", &e.full), ("quick", &e.quick)];
        for (which, budget) in budgets {
            if let Some(k) = budget
                .0
                .keys()
                .find(|k| *k != "default" && !labels.contains(&k.as_str()))
            {
                let known = std::iter::once("default").chain(labels.iter().copied());
                return Err(ConfigError::unknown("run label in a budget", k, known)
                    .given_in(&format!("`{which}` of env {}", e.id)));
            }
        }
        if let Some(k) = e.skip.iter().find(|k| !labels.contains(&k.as_str())) {
            return Err(
                ConfigError::unknown("run label in skip", k, labels.iter().copied())
                    .given_in(&format!("env {}", e.id)),
            );
        }
    }
    Ok(())
}

/// `err` of run `r` on `e`, naming the run, the env and the table whose
/// key it is (the last that sets it: `run_set`, the run's `set`, the env's).
fn in_run(err: ConfigError, e: &EnvEntry, r: &RunEntry) -> ConfigError {
    let table = err.key().and_then(|k| {
        if e.run_set.get(r.label()).is_some_and(|t| t.contains_key(k)) {
            Some(format!("`run_set.{}` of the [[env]]", r.label()))
        } else if r.set.contains_key(k) {
            Some("the [[run]]'s `set`".to_string())
        } else {
            e.set
                .contains_key(k)
                .then(|| "the [[env]]'s `set`".to_string())
        }
    });
    ConfigError::InRun {
        run: r.label().to_string(),
        env: e.id.clone(),
        table,
        source: Box::new(err),
    }
}

fn run_overrides(e: &EnvEntry, r: &RunEntry) -> Vec<(String, toml::Value)> {
    let mut overrides = table_overrides(&e.set);
    overrides.extend(table_overrides(&r.set));
    if let Some(t) = e.run_set.get(r.label()) {
        overrides.extend(table_overrides(t));
    }
    overrides
}

/// The run labelled `label` on env `e`, as a source of `r`: it must exist
/// there and start from scratch itself (warm starts are one level deep).
fn find_source(
    field: &'static str,
    label: &str,
    r: &RunEntry,
    on_env: &[&RunEntry],
    e: &EnvEntry,
) -> Result<Source, ConfigError> {
    let src = on_env.iter().find(|o| o.label() == label).ok_or_else(|| {
        ConfigError::unknown(field, label, on_env.iter().map(|o| o.label())).given_in(&format!(
            "in run `{}` on {}",
            r.label(),
            e.id
        ))
    })?;
    if src.init_from.is_some() || src.concepts_from.is_some() || src.label() == r.label() {
        return Err(ConfigError::OutOfRange {
            field,
            value: format!("`{label}` for `{}`", r.label()),
            allowed: "another run that starts from scratch".into(),
        });
    }
    Ok(Source {
        label: label.to_string(),
        algo: src.algo.clone(),
        overrides: run_overrides(e, src),
    })
}

/// The networks of `src` must load into `r`'s agent (same layers and shapes):
/// both are built and one's networks are copied into the other.
fn check_networks_match(
    src: &Source,
    r: &RunEntry,
    overrides: &[(String, toml::Value)],
    env: &env::EnvSpec,
) -> Result<(), ConfigError> {
    use crate::checkpoint::Archive;
    use crate::run::resume::Networks;
    let build = |algo: &str, o: &[(String, toml::Value)]| {
        agent::build(algo, env, o, 1, 0).map_err(|e| match e {
            agent::BuildError::Config(e) => e,
            agent::BuildError::Agent(e) => ConfigError::Build {
                algo: algo.to_string(),
                message: e.to_string(),
            },
        })
    };
    let (mut a, mut b) = (
        build(&src.algo, &src.overrides)?,
        build(&r.algo, overrides)?,
    );
    Archive::save(&mut Networks(a.learner_mut()))
        .and_then(|bytes| Archive::load(&mut Networks(b.learner_mut()), &bytes))
        .map_err(|e| ConfigError::OutOfRange {
            field: "init_from",
            value: format!(
                "`{}` ({}) into `{}` ({})",
                src.label,
                src.algo,
                r.label(),
                r.algo
            ),
            allowed: format!("networks of the same layers and shapes ({e})"),
        })
}

/// Parses `--seeds 1,2,3`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, ConfigError> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| ConfigError::BadArgument {
                    flag: "--seeds",
                    value: s.to_string(),
                    expected: "comma-separated whole numbers, e.g. 123,321,666",
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
description = "t"
seeds = [1, 2]
[[env]]
id = "CartPole-v1"
full = { default = 1000, ppo = 2000 }
quick = { default = 100 }
eval_every = { full = 500, quick = 50 }
[[run]]
algo = "dqn"
[[run]]
algo = "ppo"
[[run]]
algo = "hi-dqn"
label = "hi-dqn-beta0"
set = { beta_end = 0.0 }
"#;

    #[test]
    fn expands_env_run_seed() {
        let spec: Spec = toml::from_str(SPEC).unwrap();
        let runs = plan(&spec, false, None).unwrap();
        assert_eq!(runs.len(), 6);
        assert_eq!(runs[2].label, "ppo");
        assert_eq!(runs[2].steps, 2000);
        assert_eq!(runs[5].label, "hi-dqn-beta0");
        assert_eq!(runs[5].overrides.len(), 1);
        let quick = plan(&spec, true, Some(&[7])).unwrap();
        assert_eq!(quick.len(), 3);
        assert!(quick
            .iter()
            .all(|r| r.steps == 100 && r.eval_every == 50 && r.seed == 7));
    }

    #[test]
    fn eval_episodes_per_env_override_the_spec() {
        let spec: Spec = toml::from_str(SPEC).unwrap();
        assert!(plan(&spec, true, None)
            .unwrap()
            .iter()
            .all(|r| r.eval_episodes == spec.eval_episodes));
        let text = SPEC.replace(
            "eval_every = { full = 500, quick = 50 }",
            "eval_every = { full = 500, quick = 50 }\neval_episodes = { full = 4, quick = 1 }",
        );
        let spec: Spec = toml::from_str(&text).unwrap();
        assert!(plan(&spec, true, None)
            .unwrap()
            .iter()
            .all(|r| r.eval_episodes == 1));
        assert!(plan(&spec, false, None)
            .unwrap()
            .iter()
            .all(|r| r.eval_episodes == 4));
        let zero = text.replace("quick = 1 }", "quick = 0 }");
        let e = plan(&toml::from_str(&zero).unwrap(), true, None).unwrap_err();
        assert!(e.to_string().contains("eval_episodes"), "{e}");
    }

    #[test]
    fn extra_seeds_run_after_the_headline_seeds_with_full_budgets_only() {
        let extra = SPEC.replace(
            "eval_every = { full = 500, quick = 50 }",
            "eval_every = { full = 500, quick = 50 }\nextra_seeds = [5, 6]",
        );
        let spec: Spec = toml::from_str(&extra).unwrap();
        let seeds = |runs: &[PlannedRun]| -> Vec<u64> {
            runs.iter()
                .filter(|r| r.label == "dqn")
                .map(|r| r.seed)
                .collect()
        };
        assert_eq!(seeds(&plan(&spec, false, None).unwrap()), [1, 2, 5, 6]);
        assert_eq!(seeds(&plan(&spec, true, None).unwrap()), [1, 2]);
        assert_eq!(seeds(&plan(&spec, false, Some(&[9])).unwrap()), [9]);
        let dup: Spec = toml::from_str(&extra.replace("[5, 6]", "[5, 2]")).unwrap();
        let e = plan(&dup, false, None).unwrap_err();
        assert!(e.to_string().contains("extra_seeds"), "{e}");
    }

    #[test]
    fn invalid_specs_are_named_errors() {
        let bad_algo = SPEC.replace("algo = \"ppo\"", "algo = \"ppoo\"");
        let e = plan(&toml::from_str(&bad_algo).unwrap(), false, None).unwrap_err();
        assert!(e.to_string().contains("ppoo"), "{e}");
        let bad_env = SPEC.replace("CartPole-v1", "CartPole-v0");
        let e = plan(&toml::from_str(&bad_env).unwrap(), false, None).unwrap_err();
        assert!(e.to_string().contains("CartPole-v0"), "{e}");
        let bad_key = SPEC.replace("beta_end = 0.0", "beta_ende = 0.0");
        let e = plan(&toml::from_str(&bad_key).unwrap(), false, None).unwrap_err();
        assert!(e.to_string().contains("beta_ende"), "{e}");
        assert!(toml::from_str::<Spec>(&SPEC.replace("seeds", "sedes")).is_err());
    }

    #[test]
    fn duplicate_runs_and_unknown_budget_labels_are_refused() {
        let plan_of = |text: &str| plan(&toml::from_str(text).unwrap(), true, None);
        let typo = SPEC.replace(
            "quick = { default = 100 }",
            "quick = { default = 100, dqm = 10 }",
        );
        let e = plan_of(&typo).unwrap_err();
        assert!(e.to_string().contains("dqm"), "{e}");
        let twice = format!("{SPEC}[[run]]\nalgo = \"ppo\"\n");
        let e = plan_of(&twice).unwrap_err();
        assert!(e.to_string().contains("`ppo` twice"), "{e}");
        let skip = SPEC.replace("eval_every = {", "skip = [\"dqnn\"]\neval_every = {");
        let e = plan_of(&skip).unwrap_err();
        assert!(e.to_string().contains("dqnn"), "{e}");
        let e = plan(&toml::from_str(SPEC).unwrap(), true, Some(&[1, 1])).unwrap_err();
        assert!(e.to_string().contains("--seeds"), "{e}");
    }
}
