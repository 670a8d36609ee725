//! What the CLI says: errors that name what was given, what is allowed and
//! what to do (with a "did you mean" for near misses), warnings of budgets
//! that train nothing, exit status 2 for a missing simulator set-up, and
//! the help and `hirl list` laid out to be read.

mod bridge_common;
mod common;

use common::bin::{hirl, hirl_env};

/// Runs `args`, expects status 2, returns stderr.
fn refused(args: &[&str]) -> String {
    refused_env(args, &[])
}

fn refused_env(args: &[&str], env: &[(&str, &str)]) -> String {
    let o = hirl_env(args, env);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    err
}

fn train(env: &str, algo: &str, extra: &[&str]) -> Vec<String> {
    [
        "train", "--env", env, "--algo", algo, "--steps", "100", "--quiet",
    ]
    .iter()
    .chain(extra)
    .map(|s| s.to_string())
    .collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn errors_say_what_was_given_what_is_allowed_and_offer_the_near_miss() {
    let e = refused(&strs(&train(
        "CartPole-v1",
        "hi-dqn",
        &["--set", "beta_end=1.5"],
    )));
    assert!(
        e.contains("`beta_end` = 1.5 is out of range: allowed [0, 1]"),
        "{e}"
    );
    assert!(!e.contains("beta_start/"), "{e}");
    let e = refused(&strs(&train(
        "CartPole-v1",
        "hi-ppo",
        &["--set", "beta_steps=0"],
    )));
    assert!(
        e.contains("`beta_steps` = 0 is out of range: allowed >= 1"),
        "{e}"
    );

    let e = refused(&strs(&train(
        "CartPole-v1",
        "dqn",
        &["--env-kwargs", "{\"a\": 1}"],
    )));
    assert!(
        e.contains("CartPole-v1") && e.contains("gym:<id>") && !e.contains("kwargs ="),
        "{e}"
    );

    // A near miss is named, without the whole registry (that is `hirl list`).
    let e = refused(&strs(&train("CartPol-v1", "dqn", &[])));
    assert!(
        e.contains("did you mean `CartPole-v1`?") && e.contains("hirl list"),
        "{e}"
    );
    assert!(!e.contains("Humanoid-rapier"), "{e}");
    let e = refused(&strs(&train("hopper-v5", "dqn", &[])));
    assert!(e.contains("did you mean `Hopper-v5`?"), "{e}");
    let e = refused(&strs(&train("Nothing-Like-It", "dqn", &[])));
    assert!(
        !e.contains("did you mean") && e.contains("hirl list"),
        "{e}"
    );
    let e = refused(&strs(&train("CartPole-v1", "hi-dqm", &[])));
    assert!(e.contains("did you mean `hi-dqn`"), "{e}");
    let e = refused(&strs(&train(
        "CartPole-v1",
        "dqn",
        &["--set", "lerning_rate=1"],
    )));
    assert!(e.contains("did you mean `learning_rate`?"), "{e}");
    let e = refused(&["reproduce", "table1-discret", "--plan"]);
    assert!(e.contains("did you mean `table1-discrete`?"), "{e}");
}

#[test]
fn a_spec_key_typo_names_the_spec_file_the_env_and_the_run() {
    let dir = std::env::temp_dir().join(format!("hirl-cli-spec-typo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("typo")).unwrap();
    let spec = dir.join("typo/spec.toml");
    let write = |env_extra: &str, run_extra: &str| {
        std::fs::write(
            &spec,
            format!(
                "description = \"typo\"\nseeds = [1]\n[[env]]\nid = \"CartPole-v1\"\n\
                 full = {{ default = 1000 }}\nquick = {{ default = 1000 }}\n\
                 eval_every = {{ full = 500, quick = 500 }}\n{env_extra}\n\
                 [[run]]\nalgo = \"dqn\"\n[[run]]\nalgo = \"ppo\"\nlabel = \"my-ppo\"\n{run_extra}\n"
            ),
        )
        .unwrap()
    };
    let d = dir.display().to_string();
    for (env_extra, run_extra, table) in [
        (
            "run_set = { my-ppo = { clip_rnge = 0.1 } }",
            "",
            "`run_set.my-ppo` of the [[env]]",
        ),
        ("", "set = { clip_rnge = 0.1 }", "the [[run]]'s `set`"),
    ] {
        write(env_extra, run_extra);
        let e = refused(&["reproduce", "typo", "--plan", "--experiments", &d]);
        assert!(
            e.contains(&spec.display().to_string())
                && e.contains("run `my-ppo` on CartPole-v1")
                && e.contains(table)
                && e.contains("did you mean `clip_range`?"),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_budget_that_trains_nothing_is_warned_about_and_run() {
    let dir = std::env::temp_dir().join(format!("hirl-cli-warn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("warn.csv").display().to_string();
    let o = hirl(&strs(&train(
        "Pendulum-v1",
        "hi-sac",
        &["--eval-every", "100", "--eval-episodes", "1", "--out", &out],
    )));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(
            "warning: the budget of 100 env steps does not go past learning_starts = 10000"
        ),
        "{err}"
    );
    assert!(err.contains("concept_warmup = 10000"), "{err}");
    // Past both: no warning.
    let o = hirl(&strs(&train(
        "Pendulum-v1",
        "hi-sac",
        &[
            "--eval-every",
            "100",
            "--eval-episodes",
            "1",
            "--set",
            "learning_starts=50",
            "--set",
            "concept_warmup=50",
            "--set",
            "batch_size=16",
            "--out",
            &out,
            "--force",
        ],
    )));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("warning"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_simulator_set_up_is_a_configuration_error() {
    let empty = std::env::temp_dir().join(format!("hirl-cli-no-setup-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let nowhere = empty.join("python").display().to_string();
    let e = refused_env(
        &strs(&train("LunarLander-v3", "dqn", &[])),
        &[("HIRL_PYTHON", &nowhere)],
    );
    assert!(
        e.contains("scripts/setup-python-envs.sh") && e.contains(&nowhere),
        "{e}"
    );
    let e = refused_env(
        &strs(&train("Hopper-v5", "sac", &[])),
        &[("HIRL_MUJOCO_DIR", &empty.display().to_string())],
    );
    assert!(e.contains("scripts/setup-mujoco.sh"), "{e}");
    let _ = std::fs::remove_dir_all(empty);
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn an_unregistered_gymnasium_id_names_the_bridge_python() {
    if !bridge_common::need_python("an_unregistered_gymnasium_id_names_the_bridge_python") {
        return;
    }
    let python = hirl::env::gym::python::python_path().display().to_string();
    let e = refused(&strs(&train("gym:NoSuchEnv-v0", "dqn", &[])));
    assert!(
        e.contains("`NoSuchEnv-v0`")
            && e.contains("not registered in the bridge's Python")
            && e.contains(&python)
            && e.contains("gymnasium.registry"),
        "{e}"
    );
    assert!(!e.contains("CartPole-v1"), "no list of hirl's own ids: {e}");
}

#[test]
fn help_puts_each_example_on_its_own_line_and_names_every_algorithm() {
    let o = hirl(&["--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    let examples: Vec<&str> = help
        .lines()
        .skip_while(|l| *l != "Examples:")
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    assert!(examples.len() >= 6, "{help}");
    assert!(
        examples
            .iter()
            .all(|l| l.starts_with("  hirl ") && l.matches(" hirl ").count() == 1),
        "{help}"
    );
    let o = hirl(&["train", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    let algo = help
        .split("      --algo <ALGO>")
        .nth(1)
        .and_then(|s| s.split("\n\n").next())
        .unwrap();
    for a in hirl::agent::algorithms() {
        assert!(
            algo.contains(&format!(" {},", a.name)) || algo.contains(&format!(" {} ", a.name)),
            "{}: {algo}",
            a.name
        );
    }
}

#[test]
fn list_shows_set_up_status_and_wraps_the_hyperparameters() {
    let o = hirl(&["list"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !out.contains("warning") && !err.contains("settotalmass"),
        "{err}"
    );
    for r in hirl::env::registrations() {
        if !matches!(r.make, hirl::env::Maker::Bridge) {
            continue;
        }
        let line = out
            .lines()
            .skip_while(|l| l.split_whitespace().next() != Some(r.id))
            .take_while(|l| l.starts_with("      ") || l.split_whitespace().next() == Some(r.id))
            .collect::<Vec<_>>()
            .join(" ");
        let status = match hirl::env::missing_setup(r.id) {
            Some(script) => format!("needs {script}"),
            None => "set up".to_string(),
        };
        assert!(line.contains(&status), "{}: {line}", r.id);
    }
    // The hyperparameter lists: every line of an [algo] section fits.
    let mut in_algo = false;
    for l in out.lines() {
        if l.starts_with('[') {
            in_algo = true;
        } else if in_algo && !l.is_empty() {
            assert!(l.len() <= 100, "{} columns: {l}", l.len());
        }
    }
    assert!(out.contains("learning_rate=0.001") && out.contains("beta_end=0.25"));
}
