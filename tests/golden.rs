//! Golden test: replays Gymnasium 1.4.0 reference trajectories, one harness
//! for every kind, dispatching on each episode's `env` field:
//!
//! - classic control (`tests/data/golden/*.jsonl`): exact float32
//!   observations, float64 state and rewards within 1e-9, identical flags
//!   and episode lengths; each episode is replayed from its `initial_state`
//!   and from `reset(Some(seed))`, which must reproduce it exactly;
//! - MuJoCo v5 (`tests/data/golden/mujoco/*.jsonl`, see the README there):
//!   `reset(seed)` must give `initial_qpos`, `initial_qvel` and
//!   `initial_obs`, and every step obs (the float32 observation is
//!   Gymnasium's float64 cast, and the env's float64 observation equals it),
//!   reward, flags, qpos, qvel and the numeric info terms, all bit for bit.
//!
//! `$HIRL_GOLDEN_DIR` adds every `*.jsonl` below it, recursively, of either
//! kind. An unknown env id is a failure. A failure names file, episode, step
//! and the first differing field. The v5 episodes need the MuJoCo library
//! (`scripts/setup-mujoco.sh`): without it their tests are listed as
//! ignored (the v5 episodes of `$HIRL_GOLDEN_DIR` are skipped with a
//! message), and fail when `HIRL_REQUIRE_SETUP=1`.

mod common;

use common::Json;
use hirl::env::backends;
use hirl::env::tasks::mujoco::{self, make_with_state};
use hirl::env::{make, Action, Env, TimeLimit};
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-9;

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
fn check_classic_episode(ep: &Json) -> (usize, usize, Vec<String>) {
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

// ---------------------------------------------------------------- MuJoCo v5

fn is_v5(id: &str) -> bool {
    mujoco::REGISTRATIONS.iter().any(|r| r.id == id)
}

fn bits_diff(what: &str, got: &[f64], want: &[f64]) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!(
            "{what} length: got {}, want {}",
            got.len(),
            want.len()
        ));
    }
    got.iter()
        .zip(want)
        .position(|(g, w)| g.to_bits() != w.to_bits())
        .map(|i| format!("{what}[{i}]: got {:e}, want {:e}", got[i], want[i]))
}

fn obs32_diff(what: &str, got: &[f32], want: &[f64]) -> Option<String> {
    if got.len() != want.len() {
        return Some(format!(
            "{what} length: got {}, want {}",
            got.len(),
            want.len()
        ));
    }
    got.iter()
        .zip(want)
        .position(|(g, w)| g.to_bits() != (*w as f32).to_bits())
        .map(|i| format!("{what}[{i}]: got {:e}, want {:e}", got[i], want[i] as f32))
}

fn field(j: &Json, name: &str) -> Result<Vec<f64>, String> {
    j.get(name)
        .and_then(Json::f64s)
        .ok_or_else(|| format!("missing or malformed {name:?}"))
}

/// Replays one v5 episode; the first mismatch as "step N: field ...".
fn check_v5_episode(ep: &Json, id: &str) -> Result<usize, String> {
    let max = mujoco::REGISTRATIONS
        .iter()
        .find(|r| r.id == id)
        .and_then(|r| r.max_episode_steps)
        .ok_or("not a v5 id")?;
    let inner = make_with_state(id)
        .ok_or("not a v5 id")?
        .map_err(|e| format!("make({id}): {e}"))?;
    let mut env = TimeLimit::new(inner, max).map_err(|e| e.to_string())?;
    let seed = ep
        .get("seed")
        .and_then(Json::u64)
        .ok_or("missing \"seed\"")?;
    let obs = env
        .reset(Some(seed))
        .map_err(|e| format!("reset(seed={seed}): {e}"))?;
    let at_reset = |d: String| format!("reset(seed={seed}): {d}");
    if let Some(d) = bits_diff(
        "initial_qpos",
        env.inner().qpos(),
        &field(ep, "initial_qpos")?,
    ) {
        return Err(at_reset(d));
    }
    if let Some(d) = bits_diff(
        "initial_qvel",
        env.inner().qvel(),
        &field(ep, "initial_qvel")?,
    ) {
        return Err(at_reset(d));
    }
    let want_obs = field(ep, "initial_obs")?;
    if let Some(d) = obs32_diff("initial_obs", &obs, &want_obs)
        .or_else(|| bits_diff("initial_obs (float64)", env.inner().obs_f64(), &want_obs))
    {
        return Err(at_reset(d));
    }
    let steps = ep.get("steps").and_then(Json::arr).ok_or("missing steps")?;
    for (t, st) in steps.iter().enumerate() {
        let at = |d: String| format!("step {}: {d}", t + 1);
        let action: Vec<f32> = field(st, "action")
            .map_err(at)?
            .into_iter()
            .map(|v| v as f32)
            .collect();
        let out = env
            .step(Action::Continuous(&action))
            .map_err(|e| at(format!("step() failed: {e}")))?;
        let want_obs = field(st, "obs").map_err(at)?;
        if let Some(d) = obs32_diff("obs", &out.obs, &want_obs)
            .or_else(|| bits_diff("obs (float64)", env.inner().obs_f64(), &want_obs))
        {
            return Err(at(d));
        }
        let want_r = st
            .get("reward")
            .and_then(Json::f64)
            .ok_or_else(|| at("missing reward".into()))?;
        if let Some(d) = bits_diff("reward", &[out.reward], &[want_r]) {
            return Err(at(d));
        }
        for (name, got) in [("terminated", out.terminated), ("truncated", out.truncated)] {
            let want = st
                .get(name)
                .and_then(Json::bool)
                .ok_or_else(|| at(format!("missing {name}")))?;
            if got != want {
                return Err(at(format!("{name}: got {got}, want {want}")));
            }
        }
        if let Some(d) = bits_diff("qpos", env.inner().qpos(), &field(st, "qpos").map_err(at)?) {
            return Err(at(d));
        }
        if let Some(d) = bits_diff("qvel", env.inner().qvel(), &field(st, "qvel").map_err(at)?) {
            return Err(at(d));
        }
        if let Some(Json::Obj(terms)) = st.get("info") {
            let info = env.inner().info();
            for (name, value) in terms {
                let want = value
                    .f64s()
                    .or_else(|| value.f64().map(|v| vec![v]))
                    .ok_or_else(|| at(format!("info.{name}: not numeric")))?;
                let got = info
                    .get(name)
                    .ok_or_else(|| at(format!("info.{name}: missing from ours")))?;
                if let Some(d) = bits_diff(&format!("info.{name}"), got, &want) {
                    return Err(at(d));
                }
            }
        }
        if out.done() && t + 1 != steps.len() {
            return Err(at(format!(
                "episode ended here, recorded length {}",
                steps.len()
            )));
        }
    }
    Ok(steps.len())
}

/// Whether the v5 episodes can run; `Err` is the skip / failure message.
fn mujoco_ready() -> Result<(), String> {
    backends::mujoco::available().map_err(|e| e.to_string())
}

fn require_setup() -> bool {
    std::env::var("HIRL_REQUIRE_SETUP").is_ok_and(|v| v == "1")
}

// ------------------------------------------------------------------ harness

/// `*.jsonl` files in `dir` (below it too when `recursive`), sorted.
fn jsonl_files(dir: &Path, recursive: bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries =
            std::fs::read_dir(&d).unwrap_or_else(|e| panic!("cannot read {}: {e}", d.display()));
        for e in entries.filter_map(Result::ok) {
            let p = e.path();
            if p.is_dir() {
                if recursive {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "jsonl") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Totals of a check.
#[derive(Debug, Default)]
struct Tally {
    episodes: usize,
    steps: usize,
    inexact: usize,
    v5_episodes: usize,
    skipped_v5: usize,
    failures: Vec<String>,
}

/// Checks every episode of `path`, adding to `tally`.
fn check_file(path: &Path, tally: &mut Tally) {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            tally.failures.push(format!("{}: {e}", path.display()));
            return;
        }
    };
    for (idx, line) in text.lines().filter(|l| !l.trim().is_empty()).enumerate() {
        let ep = match common::parse(line) {
            Ok(j) => j,
            Err(e) => {
                tally
                    .failures
                    .push(format!("{} episode {idx}: JSON: {e}", path.display()));
                continue;
            }
        };
        let id = ep.get("env").and_then(Json::str).unwrap_or("?").to_string();
        let fail = |e: &str| format!("{} episode {idx} ({id}): {e}", path.display());
        if is_v5(&id) {
            if let Err(why) = mujoco_ready() {
                if require_setup() {
                    tally
                        .failures
                        .push(fail(&format!("HIRL_REQUIRE_SETUP=1 but {why}")));
                } else {
                    tally.skipped_v5 += 1;
                }
                continue;
            }
            tally.episodes += 1;
            tally.v5_episodes += 1;
            match check_v5_episode(&ep, &id) {
                Ok(n) => tally.steps += n,
                Err(e) => tally.failures.push(fail(&e)),
            }
        } else {
            let (n, k, errs) = check_classic_episode(&ep);
            tally.episodes += 1;
            tally.steps += n;
            tally.inexact += k;
            tally.failures.extend(errs.iter().map(|e| fail(e)));
        }
    }
}

fn check_files(files: &[PathBuf]) -> Tally {
    let mut tally = Tally::default();
    for f in files {
        check_file(f, &mut tally);
    }
    tally
}

/// Checks `files` and panics with every failure; returns the tally.
fn assert_files(what: &str, files: &[PathBuf]) -> Tally {
    assert!(!files.is_empty(), "no *.jsonl golden files in {what}");
    let tally = check_files(files);
    assert!(
        tally.failures.is_empty(),
        "{} golden mismatch(es):\n{}",
        tally.failures.len(),
        tally.failures.join("\n")
    );
    if tally.skipped_v5 > 0 {
        eprintln!(
            "golden: {} MuJoCo v5 episode(s) in {what} skipped: {} \
             (run scripts/setup-mujoco.sh)",
            tally.skipped_v5,
            mujoco_ready().err().unwrap_or_default()
        );
    }
    eprintln!(
        "golden: {} files, {} episodes ({} v5), {} steps match in {what} \
         ({} classic steps within 1e-9 but not bit-identical in state/reward)",
        files.len(),
        tally.episodes,
        tally.v5_episodes,
        tally.steps,
        tally.inexact
    );
    tally
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden")
}

#[test]
fn golden_public_trajectories_match_gymnasium() {
    let dir = data_dir();
    let t = assert_files(&dir.display().to_string(), &jsonl_files(&dir, false));
    // the public set: 5 envs x 5 episodes
    assert!(t.episodes >= 25, "only {} episodes", t.episodes);
    assert!(t.steps > 9000, "only {} steps", t.steps);
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn golden_mujoco_v5_trajectories_match_gymnasium() {
    let dir = data_dir().join("mujoco");
    let files = jsonl_files(&dir, false);
    assert_eq!(files.len(), 11, "one file per v5 task in {}", dir.display());
    let t = assert_files(&dir.display().to_string(), &files);
    if t.skipped_v5 == 0 {
        // 11 tasks x 3 episodes, every task present
        assert_eq!(t.v5_episodes, 33);
    }
}

#[test]
fn golden_extra_dir_from_env_var() {
    match std::env::var_os("HIRL_GOLDEN_DIR") {
        Some(dir) => {
            let dir = Path::new(&dir);
            let t = assert_files(&dir.display().to_string(), &jsonl_files(dir, true));
            assert!(t.episodes + t.skipped_v5 > 0);
        }
        None => eprintln!("HIRL_GOLDEN_DIR not set: no extra golden files checked"),
    }
}

/// Replaces the `n`-th number after `"key":` in `line` by a different value.
fn corrupt(line: &str, key: &str, n: usize) -> Option<String> {
    let pat = format!("\"{key}\": ");
    let mut from = 0;
    let mut pos = None;
    for _ in 0..=n {
        let k = line[from..].find(&pat)? + from;
        pos = Some(k + pat.len());
        from = k + pat.len();
    }
    let mut start = pos?;
    while line[start..].starts_with(['[', ' ']) {
        start += 1;
    }
    let len = line[start..].find([',', ']', '}'])?;
    let old: f64 = line[start..start + len].parse().ok()?;
    let new = if old == 0.0 {
        1e-3
    } else {
        old * (1.0 + 1e-12) + 1e-300
    };
    Some(format!("{}{new:?}{}", &line[..start], &line[start + len..]))
}

#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
#[test]
fn golden_detects_a_corrupted_value_in_every_file() {
    let dir = data_dir().join("mujoco");
    if let Err(why) = mujoco_ready() {
        assert!(!require_setup(), "HIRL_REQUIRE_SETUP=1 but {why}");
        eprintln!("skipped: {why} (run scripts/setup-mujoco.sh)");
        return;
    }
    let tmp = std::env::temp_dir().join(format!("hirl-golden-corrupt-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let keys = [
        "initial_qpos",
        "initial_qvel",
        "initial_obs",
        "obs",
        "reward",
        "qpos",
        "qvel",
        "reward_ctrl",
    ];
    for (i, path) in jsonl_files(&dir, false).iter().enumerate() {
        let text = std::fs::read_to_string(path).expect("golden file");
        let first = text.lines().next().expect("an episode");
        // a different field per file, a step in the middle of the episode
        let key = keys[i % keys.len()];
        let bad = corrupt(first, key, 3).or_else(|| corrupt(first, key, 0));
        let bad = bad.unwrap_or_else(|| panic!("{}: no {key} to corrupt", path.display()));
        assert_ne!(bad, first);
        let out = tmp.join(path.file_name().expect("name"));
        std::fs::write(&out, format!("{bad}\n")).expect("write");
        let t = check_files(std::slice::from_ref(&out));
        let want = key.trim_start_matches("reward_");
        assert!(
            t.failures.len() == 1 && t.failures[0].contains(want),
            "{}: corrupting {key} gave {:?}",
            path.display(),
            t.failures
        );
        assert!(t.failures[0].contains("episode 0"), "{:?}", t.failures);
    }
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn golden_unknown_env_is_a_failure() {
    let tmp =
        std::env::temp_dir().join(format!("hirl-golden-unknown-{}.jsonl", std::process::id()));
    std::fs::write(
        &tmp,
        "{\"env\": \"NoSuchEnv-v9\", \"seed\": 0, \"steps\": []}\n",
    )
    .expect("write");
    let t = check_files(std::slice::from_ref(&tmp));
    std::fs::remove_file(&tmp).ok();
    assert_eq!(t.failures.len(), 1, "{:?}", t.failures);
    assert!(t.failures[0].contains("NoSuchEnv-v9"), "{:?}", t.failures);
}
