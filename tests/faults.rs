//! Fault injection: each case damages, swaps or doubles something a run
//! depends on (a checkpoint byte, its `.partial` CSV, its settings on
//! resume, a second process on the same output, a malformed spec or CSV, a
//! signal to the whole process group of a bridged run) and asserts either
//! the named error (file and way on) or an exact resume. Every run is a few
//! thousand CartPole-v1 steps of the `hirl` binary of this build.

mod bridge_common;
mod common;
mod interrupt;
use common::bin::{hirl, stderr, strings};
use interrupt::untimed_csv;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

fn dir(name: &str) -> PathBuf {
    common::scratch::scratch_dir("hirl-faults", name)
}

/// A small DQN run on CartPole-v1 writing `out`, then `extra` flags.
fn train_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a = strings(&[
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "dqn",
        "--steps",
        "3000",
        "--seed",
        "5",
        "--eval-every",
        "1000",
        "--eval-episodes",
        "2",
        "--set",
        "learning_starts=300",
        "--set",
        "net_arch=[32,32]",
        "--set",
        "batch_size=32",
        "--quiet",
        "--out",
    ]);
    a.push(out.display().to_string());
    a.extend(strings(extra));
    a
}

fn ckpt(out: &Path) -> PathBuf {
    hirl::run::setup::checkpoint_path(out)
}

/// Trains to 1500 of 3000 steps and leaves the checkpoint there.
fn paused(out: &Path, extra: &[&str]) {
    let mut flags = vec!["--stop-at", "1500"];
    flags.extend_from_slice(extra);
    let o = hirl(&train_args(out, &flags));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(ckpt(out).is_file());
}

/// Resumes `out` with `extra` and asserts it is refused naming `file`,
/// `needle` and the way on, leaving no complete CSV.
fn refused_resume(out: &Path, extra: &[&str], file: &Path, needle: &str) {
    let mut flags = vec!["--resume"];
    flags.extend_from_slice(extra);
    let o = hirl(&train_args(out, &flags));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(err.contains(needle), "{needle}: {err}");
    assert!(err.contains("delete"), "no way on: {err}");
    assert!(!out.exists(), "a refused resume wrote a complete CSV");
}

/// The offset of the payload of the scalar record `name` in checkpoint bytes.
fn record_payload(bytes: &[u8], tag: u8, name: &str) -> usize {
    let mut pat = vec![tag];
    pat.extend_from_slice(&(name.len() as u16).to_le_bytes());
    pat.extend_from_slice(name.as_bytes());
    bytes
        .windows(pat.len())
        .position(|w| w == pat)
        .map(|i| i + pat.len())
        .unwrap_or_else(|| panic!("no record `{name}`"))
}

#[test]
fn a_flipped_checkpoint_byte_is_refused_naming_the_file() {
    let d = dir("flip");
    let out = d.join("run.csv");
    paused(&out, &[]);
    let good = std::fs::read(ckpt(&out)).unwrap();
    // The step counter (tag 3: u64), a byte in the middle (the replay
    // buffer), and the last byte.
    let step = record_payload(&good, 3, "step");
    for at in [step, good.len() / 2, good.len() - 1] {
        let mut bad = good.clone();
        bad[at] ^= 0x01;
        std::fs::write(ckpt(&out), &bad).unwrap();
        refused_resume(&out, &[], &ckpt(&out), "damaged");
    }
    // The undamaged checkpoint still resumes.
    std::fs::write(ckpt(&out), &good).unwrap();
    let o = hirl(&train_args(&out, &["--resume"]));
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_checkpoint_of_the_format_without_checksum_is_refused_by_name() {
    let d = dir("v1");
    let out = d.join("run.csv");
    paused(&out, &[]);
    let mut bytes = std::fs::read(ckpt(&out)).unwrap();
    bytes[..8].copy_from_slice(b"HIRLCKP1");
    std::fs::write(ckpt(&out), &bytes).unwrap();
    refused_resume(&out, &[], &ckpt(&out), "format 1");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn an_edited_partial_csv_is_refused_on_resume() {
    let d = dir("partial");
    let out = d.join("run.csv");
    paused(&out, &[]);
    let partial = hirl::run::csv_log::partial_path(&out);
    let text = std::fs::read_to_string(&partial).unwrap();
    // Another value in the row at step 1000 (before the checkpoint).
    let edited = text.replacen(",1000,", ",1001,", 1);
    assert_ne!(edited, text);
    std::fs::write(&partial, edited).unwrap();
    refused_resume(&out, &[], &partial, "CRC-32C");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_resume_with_another_experiment_or_hyperparameter_is_refused() {
    let d = dir("identity");
    let out = d.join("run.csv");
    paused(&out, &["--experiment", "first"]);
    refused_resume(
        &out,
        &["--experiment", "second"],
        &ckpt(&out),
        "experiment=second",
    );
    refused_resume(
        &out,
        &["--experiment", "first", "--set", "gamma=0.98"],
        &ckpt(&out),
        "gamma=0.98",
    );
    let o = hirl(&train_args(&out, &["--resume", "--experiment", "first"]));
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_resume_from_other_warm_start_networks_is_refused() {
    let d = dir("warm");
    let nets = d.join("source.networks");
    let save = |seed: &str| {
        let mut a = train_args(&d.join(format!("source{seed}.csv")), &[]);
        a.extend(strings(&["--save-networks", &nets.display().to_string()]));
        let i = a.iter().position(|x| x == "--seed").unwrap();
        a[i + 1] = seed.into();
        let o = hirl(&a);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    save("1");
    let out = d.join("run.csv");
    let init = nets.display().to_string();
    paused(&out, &["--init-from", &init]);
    // The same path now holds another run's networks.
    save("2");
    refused_resume(&out, &["--init-from", &init], &ckpt(&out), "init_from");
    std::fs::remove_dir_all(d).unwrap();
}

/// Starts `args` and waits for `file` to appear.
fn start_until(args: &[String], file: &Path) -> std::process::Child {
    let mut child = common::bin::hirl_command(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while !file.exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended before {file:?}");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

#[test]
fn a_second_train_on_the_same_output_refuses() {
    let d = dir("second");
    let out = d.join("run.csv");
    let long = {
        let mut a = train_args(&out, &["--checkpoint-every", "1000"]);
        let i = a.iter().position(|x| x == "--steps").unwrap();
        a[i + 1] = "200000".into();
        a
    };
    let mut first = start_until(&long, &hirl::run::csv_log::partial_path(&out));
    let o = hirl(&train_args(&out, &["--resume"]));
    let pid = first.id();
    first.kill().unwrap();
    first.wait().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("(pid {pid})")) && err.contains("run.csv.lock"),
        "{err}"
    );
    // The OS released the killed process's lock: the output is free again.
    let o = hirl(&train_args(&out, &[]));
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(d).unwrap();
}

const SPEC: &str = r#"
description = "two processes on one folder"
seeds = [1, 2]
[[env]]
id = "CartPole-v1"
full = { default = 2000 }
quick = { default = 2000, ppo = 1024 }
eval_every = { full = 1000, quick = 500 }
checkpoint_every = { full = 500, quick = 500 }
eval_episodes = { full = 2, quick = 2 }
[[run]]
algo = "dqn"
set = { learning_starts = 300, net_arch = [32, 32], batch_size = 32 }
[[run]]
algo = "hi-dqn"
set = { learning_starts = 300, net_arch = [32, 32], batch_size = 32, concept_warmup = 500 }
[[run]]
algo = "hi-dqn"
label = "hi-dqn-warm"
init_from = "dqn"
set = { learning_starts = 300, net_arch = [32, 32], batch_size = 32, concept_warmup = 500 }
[[run]]
algo = "ppo"
set = { n_envs = 4, n_steps = 64, batch_size = 64, n_epochs = 2, net_arch = [32, 32] }
"#;

fn experiments(d: &Path, name: &str, spec: &str) -> PathBuf {
    let e = d.join("experiments");
    std::fs::create_dir_all(e.join(name)).unwrap();
    std::fs::write(e.join(name).join("spec.toml"), spec).unwrap();
    e
}

fn reproduce_args(experiments: &Path, out: &Path) -> Vec<String> {
    strings(&[
        "reproduce",
        "share",
        "--quick",
        "--jobs",
        "1",
        "--quiet",
        "--experiments",
        &experiments.display().to_string(),
        "--out",
        &out.display().to_string(),
    ])
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn two_reproduce_processes_on_one_folder_share_the_work() {
    let d = dir("share");
    let e = experiments(&d, "share", SPEC);
    let single = d.join("single");
    let o = hirl(&reproduce_args(&e, &single));
    assert!(o.status.success(), "{}", stderr(&o));
    let shared = d.join("shared");
    let spawn = || {
        common::bin::hirl_command(&reproduce_args(&e, &shared))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    for child in [a, b] {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (one, two) = (single.join("share"), shared.join("share"));
    assert_eq!(files(&one), files(&two), "stray or missing files");
    for f in files(&one).iter().filter(|f| f.ends_with(".csv")) {
        assert_eq!(untimed_csv(&one.join(f)), untimed_csv(&two.join(f)), "{f}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

fn spec_error(spec: &str, needle: &str) {
    let d = dir(&format!("spec-{}", needle.len()));
    let e = experiments(&d, "share", spec);
    let o = hirl(&reproduce_args(&e, &d.join("out")));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("spec.toml") && err.contains(needle),
        "{needle}: {err}"
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn malformed_specs_are_spec_errors_naming_the_file() {
    // A typo in a budget key would silently give that run the default.
    spec_error(&SPEC.replace("ppo = 1024", "ppoo = 1024"), "ppoo");
    // Two [[run]]s with one label would write one CSV.
    spec_error(
        &format!("{SPEC}[[run]]\nalgo = \"dqn\"\nset = {{ gamma = 0.9 }}\n"),
        "`dqn` twice",
    );
}

#[test]
fn figures_refuses_a_non_finite_or_impossible_evaluation() {
    let header = "experiment,env,algo,seed,step,wall_s,eval_return_mean,eval_return_std,episodes";
    for (bad, why) in [
        ("inf", "not a finite number"),
        ("NaN", "not a finite number"),
        ("", "not a finite number"),
        ("1e300", "[0, 500]"),
    ] {
        let d = dir(&format!("figures-{}", bad.len()));
        let res = d.join("results").join("exp");
        std::fs::create_dir_all(&res).unwrap();
        let csv = res.join("CartPole-v1__dqn__1.csv");
        std::fs::write(
            &csv,
            format!(
                "{header}\nexp,CartPole-v1,dqn,1,1000,1.0,20.5,1,4\nexp,CartPole-v1,dqn,1,2000,2.0,{bad},1,8\n"
            ),
        )
        .unwrap();
        let mut args = Vec::new();
        for sub in ["results", "figures", "experiments"] {
            args.push(format!("--{sub}"));
            args.push(d.join(sub).display().to_string());
        }
        let o = Command::new(env!("CARGO_BIN_EXE_figures"))
            .args(&args)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "`{bad}`: {err}");
        assert!(
            err.contains("CartPole-v1__dqn__1.csv:3:") && err.contains(why),
            "`{bad}`: {err}"
        );
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_learning_rate_beyond_f32_is_a_configuration_error() {
    let d = dir("lr");
    let o = hirl(&train_args(
        &d.join("run.csv"),
        &["--set", "learning_rate=1e39"],
    ));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("learning_rate") && err.contains("finite f32"),
        "{err}"
    );
    std::fs::remove_dir_all(d).unwrap();
}

/// A bridged run (Gymnasium's CartPole-v1 in Python workers) whose whole
/// process group gets SIGTERM, as Slurm signals a job step: the workers
/// outlive the signal, the run checkpoints and exits 75, and the same
/// command resumes to the CSV of an uninterrupted run.
#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn a_bridged_run_survives_a_process_group_sigterm() {
    if !bridge_common::need_python("a_bridged_run_survives_a_process_group_sigterm") {
        return;
    }
    let d = dir("pgterm");
    let args = |out: &Path| {
        let mut a = train_args(out, &["--checkpoint-every", "500", "--resume"]);
        let i = a.iter().position(|x| x == "CartPole-v1").unwrap();
        a[i] = "gym:CartPole-v1".into();
        a
    };
    let full = d.join("full.csv");
    let o = hirl(&args(&full));
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("run.csv");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hirl"));
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let child = cmd
        .args(args(&out))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pgid = child.id() as i32;
    while !ckpt(&out).exists() {
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: kill(2) of the process group this test created.
    assert_eq!(unsafe { libc::kill(-pgid, libc::SIGTERM) }, 0);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(75), "{}", stderr(&o));
    let o = hirl(&args(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(untimed_csv(&full), untimed_csv(&out));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn init_from_networks_of_another_activation_is_refused() {
    let d = dir("activation");
    let nets = d.join("relu.networks");
    let mut a = train_args(&d.join("source.csv"), &[]);
    a.extend(strings(&["--save-networks", &nets.display().to_string()]));
    let o = hirl(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    for file in [nets.clone(), nets.with_extension("safetensors")] {
        let f = file.display().to_string();
        let o = hirl(&train_args(
            &d.join("run.csv"),
            &["--init-from", &f, "--set", "activation=tanh"],
        ));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(&f) && err.contains("architecture"), "{err}");
        assert!(err.contains("tanh") || err.contains("Tanh"), "{err}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

/// The bridged CartPole-v1 of [`train_args`].
fn bridged(args: Vec<String>) -> Vec<String> {
    args.into_iter()
        .map(|a| match a.as_str() {
            "CartPole-v1" => "gym:CartPole-v1".to_string(),
            _ => a,
        })
        .collect()
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn a_resume_with_other_env_kwargs_is_refused() {
    if !bridge_common::need_python("a_resume_with_other_env_kwargs_is_refused") {
        return;
    }
    let d = dir("kwargs");
    let out = d.join("run.csv");
    let kwargs = ["--env-kwargs", r#"{"max_episode_steps": 15}"#];
    let mut first = bridged(train_args(&out, &["--stop-at", "1500"]));
    first.extend(strings(&kwargs));
    let o = hirl(&first);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = hirl(&bridged(train_args(&out, &["--resume"])));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&ckpt(&out).display().to_string()) && err.contains("max_episode_steps"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(d).unwrap();
}

/// The pids whose parent is `pid`.
fn children(pid: u32) -> Vec<i32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<i32>().ok())
        .filter(|p| {
            std::fs::read_to_string(format!("/proc/{p}/stat")).is_ok_and(|s| {
                // `pid (comm) state ppid ...`; comm may hold spaces.
                s.rsplit_once(')')
                    .and_then(|(_, rest)| rest.split_whitespace().nth(1)?.parse::<u32>().ok())
                    == Some(pid)
            })
        })
        .collect()
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn a_stopped_worker_is_a_named_error_after_the_timeout() {
    if !bridge_common::need_python("a_stopped_worker_is_a_named_error_after_the_timeout") {
        return;
    }
    let d = dir("sigstop");
    let out = d.join("run.csv");
    let mut args = bridged(train_args(&out, &["--checkpoint-every", "500"]));
    let i = args.iter().position(|x| x == "--steps").unwrap();
    args[i + 1] = "200000".into();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hirl"))
        .args(&args)
        .env("HIRL_WORKER_TIMEOUT_S", "2")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while !ckpt(&out).exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended early");
        std::thread::sleep(Duration::from_millis(5));
    }
    let workers = children(child.id());
    assert!(!workers.is_empty(), "no worker processes");
    for &w in &workers {
        // SAFETY: kill(2) of this test's own grandchildren.
        unsafe { libc::kill(w, libc::SIGSTOP) };
    }
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if started.elapsed() > Duration::from_secs(60) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    for &w in &workers {
        // SAFETY: as above; the stopped workers that were not timed out.
        unsafe { libc::kill(w, libc::SIGKILL) };
    }
    let Some(status) = status else {
        child.kill().unwrap();
        child.wait().unwrap();
        panic!("hirl hangs on a stopped worker");
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        err.contains("no reply within 2 s") && err.contains("--resume"),
        "{err}"
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_checkpoint_of_other_declared_numerics_is_refused() {
    let d = dir("numerics");
    let out = d.join("run.csv");
    paused(&out, &[]);
    // The same checkpoint as if another build's numerics had written it:
    // its identity's `numerics=` changed, the checksum made valid again.
    let file = ckpt(&out);
    let mut bytes = std::fs::read(&file).unwrap();
    let ours = format!("numerics={}", hirl::run::setup::NUMERICS);
    let other = format!("numerics={}", "x".repeat(hirl::run::setup::NUMERICS.len()));
    let at = bytes
        .windows(ours.len())
        .position(|w| w == ours.as_bytes())
        .expect("the checkpoint records the build's numerics");
    bytes[at..at + ours.len()].copy_from_slice(other.as_bytes());
    let crc = crc32c::crc32c(&bytes[12..]);
    bytes[8..12].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(&file, &bytes).unwrap();
    refused_resume(&out, &[], &file, &ours);
    std::fs::remove_dir_all(d).unwrap();
}
