//! Golden test: replays Gymnasium 1.4.0 reference trajectories
//! (`tests/data/golden/*.jsonl`, and `$HIRL_GOLDEN_DIR/*.jsonl` when set) and
//! demands exact float32 observations, float64 state and rewards within 1e-9,
//! and identical terminated/truncated flags and episode lengths.
//!
//! Each episode is replayed twice: from its recorded `initial_state` set
//! directly, and from `reset(Some(seed))`; the seeded reset must reproduce
//! `initial_state` and `initial_obs` exactly.

mod common;

use common::Json;
use hirl::env::{make, Action, Env};
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-9;

fn jsonl_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    v.sort();
    v
}

fn obs_diff(got: &[f32], want: &[f64]) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!(
            "obs length: got {}, want {}",
            got.len(),
            want.len()
        ));
    }
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let w32 = *w as f32;
        if g.to_bits() != w32.to_bits() {
            return Some(format!("obs[{i}]: got {g:e}, want {w32:e}"));
        }
    }
    None
}

fn state_diff(got: &[f64], want: &[f64], tol: f64) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!(
            "state length: got {}, want {}",
            got.len(),
            want.len()
        ));
    }
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        if (g - w).is_nan() || (g - w).abs() > tol {
            return Some(format!(
                "state[{i}]: got {g:e}, want {w:e} (|diff| {:e})",
                (g - w).abs()
            ));
        }
    }
    None
}

/// Replays one episode from its current start; returns the number of steps
/// and how many of them were not bit-identical in state or reward (allowed
/// within `TOL`), or the first mismatch.
fn replay(env: &mut dyn Env, ep: &Json) -> Result<(usize, usize), String> {
    let steps = ep.get("steps").and_then(Json::arr).ok_or("missing steps")?;
    let mut inexact = 0;
    for (t, st) in steps.iter().enumerate() {
        let step_no = t + 1;
        let a = st.get("action").ok_or("missing action")?;
        let cont: Vec<f32>;
        let action = if a.is_int() {
            Action::Discrete(a.u64().ok_or("bad discrete action")? as usize)
        } else {
            cont = a
                .f64s()
                .ok_or("bad continuous action")?
                .into_iter()
                .map(|v| v as f32)
                .collect();
            Action::Continuous(&cont)
        };
        let out = env
            .step(action)
            .map_err(|e| format!("step {step_no}: step() failed: {e}"))?;
        let want_obs = st.get("obs").and_then(Json::f64s).ok_or("bad obs")?;
        if let Some(d) = obs_diff(&out.obs, &want_obs) {
            return Err(format!("step {step_no}: {d}"));
        }
        let want_state = st.get("state").and_then(Json::f64s).ok_or("bad state")?;
        let got_state = env.state().ok_or("env has no state")?;
        if let Some(d) = state_diff(&got_state, &want_state, TOL) {
            return Err(format!("step {step_no}: {d}"));
        }
        let want_r = st.get("reward").and_then(Json::f64).ok_or("bad reward")?;
        if state_diff(&got_state, &want_state, 0.0).is_some()
            || out.reward.to_bits() != want_r.to_bits()
        {
            inexact += 1;
        }
        let dr = out.reward - want_r;
        if dr.is_nan() || dr.abs() > TOL {
            return Err(format!(
                "step {step_no}: reward: got {:e}, want {want_r:e}",
                out.reward
            ));
        }
        for (name, got) in [("terminated", out.terminated), ("truncated", out.truncated)] {
            let want = st.get(name).and_then(Json::bool).ok_or("bad flag")?;
            if got != want {
                return Err(format!("step {step_no}: {name}: got {got}, want {want}"));
            }
        }
        if out.done() && step_no != steps.len() {
            return Err(format!(
                "episode length: ours ended at step {step_no}, recorded length {}",
                steps.len()
            ));
        }
    }
    match steps.last() {
        Some(last) => {
            let done = last.get("terminated").and_then(Json::bool) == Some(true)
                || last.get("truncated").and_then(Json::bool) == Some(true);
            if !done {
                return Err(format!(
                    "episode length: recorded episode of {} steps does not end",
                    steps.len()
                ));
            }
        }
        None => return Err("episode has no steps".into()),
    }
    Ok((steps.len(), inexact))
}

/// Checks one episode; returns (steps replayed, steps not bit-exact,
/// failure messages).
fn check_episode(ep: &Json) -> (usize, usize, Vec<String>) {
    let mut errs = Vec::new();
    let Some(id) = ep.get("env").and_then(Json::str) else {
        return (0, 0, vec!["missing \"env\"".into()]);
    };
    let (Some(init_state), Some(init_obs)) = (
        ep.get("initial_state").and_then(Json::f64s),
        ep.get("initial_obs").and_then(Json::f64s),
    ) else {
        return (0, 0, vec!["missing initial_state/initial_obs".into()]);
    };
    let mut env = match make(id) {
        Ok(e) => e,
        Err(e) => return (0, 0, vec![format!("make({id}): {e}")]),
    };
    let mut steps = 0;
    let mut inexact = 0;
    // 1. from the recorded initial state
    match env.set_state(&init_state) {
        Ok(obs) => {
            if let Some(d) = obs_diff(&obs, &init_obs) {
                errs.push(format!("set_state(initial_state): {d}"));
            }
            match replay(env.as_mut(), ep) {
                Ok((n, k)) => {
                    steps += n;
                    inexact += k;
                }
                Err(e) => errs.push(format!("from initial_state: {e}")),
            }
        }
        Err(e) => errs.push(format!("set_state: {e}")),
    }
    // 2. from reset(seed)
    if let Some(seed) = ep.get("seed").and_then(Json::u64) {
        match env.reset(Some(seed)) {
            Ok(obs) => {
                let mut ok = true;
                if let Some(d) = obs_diff(&obs, &init_obs) {
                    errs.push(format!("reset(seed={seed}) vs initial_obs: {d}"));
                    ok = false;
                }
                let st = env.state().unwrap_or_default();
                if let Some(d) = state_diff(&st, &init_state, 0.0) {
                    errs.push(format!("reset(seed={seed}) vs initial_state: {d}"));
                    ok = false;
                }
                if ok {
                    if let Err(e) = replay(env.as_mut(), ep) {
                        errs.push(format!("from reset(seed={seed}): {e}"));
                    }
                }
            }
            Err(e) => errs.push(format!("reset(seed={seed}): {e}")),
        }
    }
    (steps, inexact, errs)
}

/// Runs every episode of every file; returns (episodes, steps).
fn check_dir(dir: &Path) -> (usize, usize) {
    let files = jsonl_files(dir);
    assert!(
        !files.is_empty(),
        "no *.jsonl golden files in {}",
        dir.display()
    );
    let mut failures = Vec::new();
    let (mut n_ep, mut n_steps, mut n_inexact) = (0, 0, 0);
    for path in &files {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for (idx, line) in text.lines().filter(|l| !l.trim().is_empty()).enumerate() {
            let ep = match common::parse(line) {
                Ok(j) => j,
                Err(e) => {
                    failures.push(format!("{} episode {idx}: JSON: {e}", path.display()));
                    continue;
                }
            };
            let env = ep.get("env").and_then(Json::str).unwrap_or("?").to_string();
            let (n, k, errs) = check_episode(&ep);
            n_ep += 1;
            n_steps += n;
            n_inexact += k;
            for e in errs {
                failures.push(format!("{} episode {idx} ({env}): {e}", path.display()));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} golden mismatch(es):\n{}",
        failures.len(),
        failures.join("\n")
    );
    eprintln!(
        "golden: {} files, {n_ep} episodes, {n_steps} steps match in {} \
         ({n_inexact} steps within 1e-9 but not bit-identical in state/reward)",
        files.len(),
        dir.display()
    );
    (n_ep, n_steps)
}

#[test]
fn golden_public_trajectories_match_gymnasium() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden");
    let (episodes, steps) = check_dir(&dir);
    // the public set: 5 envs x 5 episodes
    assert!(episodes >= 25, "only {episodes} episodes");
    assert!(steps > 9000, "only {steps} steps");
}

#[test]
fn golden_extra_dir_from_env_var() {
    match std::env::var_os("HIRL_GOLDEN_DIR") {
        Some(dir) => {
            let (episodes, _) = check_dir(Path::new(&dir));
            assert!(episodes > 0);
        }
        None => eprintln!("HIRL_GOLDEN_DIR not set: no extra golden files checked"),
    }
}
