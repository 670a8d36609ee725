//! Networks as `.safetensors`: `save_networks` writes one beside hirl's own
//! file for every agent kind (plain and dueling Q, shared actor-critic with
//! categorical and Gaussian heads, squashed-Gaussian and deterministic
//! actors, twin critics); loading it (`init_from`) gives the same networks
//! as loading hirl's file; and, with the Python-envs venv, NumPy rebuilds
//! each network from the file alone (PyTorch `nn.Linear` names and shapes,
//! architecture and observation normalisation from the metadata) and gets
//! hirl's Q-values / action means / values for the same raw observations
//! (`tests/python/check_safetensors.py`).
//!
//! The Python half skips (one line) when the venv or its `safetensors`
//! package is missing, unless `HIRL_REQUIRE_SETUP=1`.

mod python;

mod common;
use hirl::agent::{build, AnyAgent};
use hirl::config::parse_set;
use hirl::env::{self, make, make_vec, Action, EnvOptions, NormalizeStats, Space, VecNormalize};
use hirl::run::launch::{prepare, LaunchError, RunRequest};
use hirl::run::networks;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    common::scratch::scratch_dir("hirl-st", name)
}

struct Case {
    env: &'static str,
    algo: &'static str,
    sets: &'static [&'static str],
    steps: u64,
}

const OFF_POLICY: &[&str] = &["learning_starts=200", "batch_size=32", "net_arch=[64,64]"];

const CASES: &[Case] = &[
    Case {
        env: "CartPole-v1",
        algo: "dqn",
        sets: OFF_POLICY,
        steps: 600,
    },
    Case {
        env: "CartPole-v1",
        algo: "dueling-dqn",
        sets: OFF_POLICY,
        steps: 600,
    },
    Case {
        env: "CartPole-v1",
        algo: "hi-ppo",
        sets: &[],
        steps: 1000,
    },
    Case {
        env: "Pendulum-v1",
        algo: "ppo",
        sets: &[],
        steps: 1000,
    },
    Case {
        // The Gaussian mean through tanh onto Pendulum's +-2.
        env: "Pendulum-v1",
        algo: "a2c",
        sets: &["mean_activation=\"tanh\""],
        steps: 600,
    },
    Case {
        env: "Pendulum-v1",
        algo: "sac",
        sets: OFF_POLICY,
        steps: 600,
    },
    Case {
        env: "Pendulum-v1",
        algo: "td3",
        sets: OFF_POLICY,
        steps: 600,
    },
];

impl Case {
    fn overrides(&self) -> Vec<(String, toml::Value)> {
        self.sets.iter().map(|s| parse_set(s).unwrap()).collect()
    }

    fn agent(&self, seed: u64) -> AnyAgent {
        build(
            self.algo,
            &env::spec(self.env).unwrap(),
            &self.overrides(),
            self.steps,
            seed,
        )
        .unwrap()
    }

    /// Trains briefly with `save_networks = <dir>/net.networks`.
    fn train(&self, d: &Path) -> PathBuf {
        let saved = d.join("net.networks");
        let mut r = RunRequest::new(self.env, self.algo, self.steps, 11);
        r.overrides = self.overrides();
        r.eval_every = self.steps;
        r.eval_episodes = 1;
        r.save_networks = Some(saved.clone());
        prepare(r).unwrap().train().unwrap();
        saved
    }
}

/// Raw observations of `env` (a few steps from several seeds) and, for the
/// critics, one action per observation in `[-1, 1]`.
fn observations(env: &str) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let mut e = make(env).unwrap();
    let (mut obs, mut acts) = (Vec::new(), Vec::new());
    for seed in 0..6u64 {
        obs.push(e.reset(Some(seed)).unwrap());
        for k in 0..2 {
            let a = ((seed * 3 + k) as f32 * 0.37).sin();
            let out = match e.action_space() {
                Space::Discrete { .. } => e.step(Action::Discrete(k as usize % 2)).unwrap(),
                Space::Box { .. } => e.step(Action::Continuous(&[a])).unwrap(),
            };
            obs.push(out.obs);
        }
    }
    for (i, o) in obs.iter().enumerate() {
        let d = match e.action_space() {
            Space::Box { low, .. } => low.len(),
            Space::Discrete { .. } => 1,
        };
        acts.push((0..d).map(|j| ((i + j) as f32 * 0.61).cos()).collect());
        assert!(!o.is_empty());
    }
    (obs, acts)
}

/// `obs` normalised as the run's loop did, with the statistics saved in
/// the file's metadata.
fn normalise(env: &str, meta: &BTreeMap<String, String>, obs: &[Vec<f32>]) -> Vec<f32> {
    let stats = NormalizeStats::from_json(&meta["obs_normalization"]).unwrap();
    let mut venv = VecNormalize::new(
        make_vec(env, 1, &EnvOptions::default()).unwrap(),
        stats.config,
    )
    .unwrap();
    venv.set_stats(stats).unwrap();
    let mut flat: Vec<f32> = obs.concat();
    venv.normalize_obs(&mut flat);
    flat
}

fn check(case: &Case) {
    let d = dir(case.algo);
    let saved = case.train(&d);
    let st = networks::safetensors_path(&saved);
    assert!(
        saved.is_file() && st.is_file(),
        "{} {}",
        case.algo,
        st.display()
    );
    let bytes = std::fs::read(&st).unwrap();
    let meta = hirl::nn::safetensors::metadata(&bytes).unwrap();
    assert_eq!(meta["format"], hirl::nn::safetensors::FORMAT);
    assert_eq!(
        (meta["env"].as_str(), meta["run"].as_str()),
        (case.env, case.algo)
    );
    // Env steps done (on-policy runs end on a rollout boundary).
    assert!(meta["steps"].parse::<u64>().unwrap() >= case.steps);
    let archs: serde_json::Value = serde_json::from_str(&meta["networks"]).unwrap();

    // Loading the .safetensors equals loading hirl's own file.
    let (mut from_st, mut from_hirl) = (case.agent(901), case.agent(902));
    networks::load(from_st.learner_mut(), &st).unwrap();
    networks::load(from_hirl.learner_mut(), &saved).unwrap();
    let (raw, acts) = observations(case.env);
    let n = raw.len();
    let norm = normalise(case.env, &meta, &raw);
    let obs_dim = raw[0].len();
    let mut expected = serde_json::Map::new();
    let mut a_nets = from_st.learner_mut().networks();
    let mut b_nets = from_hirl.learner_mut().networks();
    assert_eq!(a_nets.len(), archs.as_object().unwrap().len());
    for ((name, a), (_, b)) in a_nets.iter_mut().zip(b_nets.iter_mut()) {
        assert!(
            archs.get(*name).is_some(),
            "{name} has no architecture entry"
        );
        let input: Vec<f32> = if archs[*name]["kind"] == "twin_q" {
            (0..n)
                .flat_map(|i| {
                    let o = &norm[i * obs_dim..(i + 1) * obs_dim];
                    o.iter().chain(&acts[i]).copied().collect::<Vec<_>>()
                })
                .collect()
        } else {
            norm.clone()
        };
        let out = a.infer(&input, n).unwrap();
        assert_eq!(
            out,
            b.infer(&input, n).unwrap(),
            "{} {name}: .safetensors and hirl's file load differently",
            case.algo
        );
        assert!(out.iter().all(|x| x.is_finite()));
        expected.insert(name.to_string(), json!(out));
    }
    let cases = d.join("cases.json");
    let body = json!({"obs": raw, "actions": acts, "expected": expected});
    std::fs::write(&cases, body.to_string()).unwrap();
    if python::need_modules("safetensors_match_numpy", &["safetensors", "numpy"]) {
        eprint!(
            "{}: {}",
            case.algo,
            python::run_checker("check_safetensors.py", &[&st, &cases])
        );
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn every_agent_kind_exports_networks_numpy_reproduces() {
    for case in CASES {
        check(case);
    }
}

#[test]
fn init_from_accepts_safetensors_of_the_same_layout_only() {
    let d = dir("init-from");
    let case = &CASES[0];
    let saved = case.train(&d);
    let st = networks::safetensors_path(&saved);
    let mut r = RunRequest::new(case.env, case.algo, 100, 3);
    r.overrides = case.overrides();
    r.init_from = Some(st.clone());
    let run = prepare(r.clone()).expect("same layout loads");
    drop(run);
    // Another hidden size: a configuration error naming the tensor.
    r.overrides.push(parse_set("net_arch=[16]").unwrap());
    match prepare(r) {
        Err(LaunchError::Config(e)) => {
            let msg = e.to_string();
            assert!(msg.contains("q.0.weight"), "{msg}");
        }
        Err(e) => panic!("expected a configuration error, got {e}"),
        Ok(_) => panic!("a network of another shape loaded"),
    }
    // A file that is not safetensors at all is refused with the same kind of error.
    let junk = d.join("junk.safetensors");
    std::fs::write(&junk, b"not a safetensors file").unwrap();
    let mut r = RunRequest::new(case.env, case.algo, 100, 3);
    r.init_from = Some(junk);
    assert!(matches!(prepare(r), Err(LaunchError::Config(_))));
    std::fs::remove_dir_all(d).unwrap();
}
