//! Checkpoints and resume: a run stopped part-way (at a checkpoint, or
//! killed after one) and resumed writes the same CSV as an uninterrupted run
//! with the same seed, except the timing columns `wall_s` and `sps`. One case
//! per agent family and loop kind, on every env family (classic control,
//! Box2D, MuJoCo-on-rapier), with observation/reward normalisation and the HI
//! layer paused both before and after its K-means fit.

mod common;
use hirl::agent::build;
use hirl::config::parse_set;
use hirl::env::spec;
use hirl::run::csv_log::TIMING_COLUMNS;
use hirl::run::{train, CheckpointOptions, RunConfig, RunError};
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    common::scratch::scratch_dir("hirl-resume", name)
}

struct Case {
    env: &'static str,
    algo: &'static str,
    sets: &'static [&'static str],
    steps: u64,
    eval_every: u64,
}

impl Case {
    fn config(&self, out: &Path, every: u64, stop_at: Option<u64>) -> RunConfig {
        let mut cfg = RunConfig::new(self.env, self.algo, self.steps, 123, self.eval_every);
        cfg.eval_episodes = 2;
        cfg.out = Some(out.to_path_buf());
        cfg.checkpoint = CheckpointOptions {
            every,
            resume: true,
            stop_at,
            fingerprint: self.sets.join(" "),
            ..CheckpointOptions::default()
        };
        cfg
    }

    fn run(&self, cfg: &RunConfig) -> Result<(), RunError> {
        let overrides: Vec<_> = self.sets.iter().map(|s| parse_set(s).unwrap()).collect();
        let agent = build(
            self.algo,
            &spec(self.env).unwrap(),
            &overrides,
            self.steps,
            123,
        )
        .unwrap();
        train(cfg, agent).map(|_| ())
    }
}

/// The CSV without its timing columns.
fn comparable(path: &Path) -> Vec<Vec<String>> {
    let table = hirl::report::load::read_table(path).unwrap();
    let keep: Vec<usize> = (0..table.header.len())
        .filter(|&i| !TIMING_COLUMNS.contains(&table.header[i].as_str()))
        .collect();
    std::iter::once(&table.header)
        .chain(table.rows.iter().map(|(_, r)| r))
        .map(|f| keep.iter().map(|&i| f[i].clone()).collect())
        .collect()
}

/// Uninterrupted vs. paused at each of `stops` and resumed from there.
fn check(case: &Case, stops: &[u64]) {
    let d = dir(&format!("{}-{}", case.env, case.algo));
    let full = d.join("full.csv");
    case.run(&case.config(&full, 0, None)).unwrap();
    let pieces = d.join("pieces.csv");
    for &stop in stops {
        match case.run(&case.config(&pieces, case.eval_every, Some(stop))) {
            Err(RunError::Paused { step, checkpoint }) => {
                assert!(
                    step >= stop && checkpoint.is_file(),
                    "{step} {checkpoint:?}"
                );
            }
            other => panic!(
                "{} {}: expected a pause at {stop}, got {other:?}",
                case.env, case.algo
            ),
        }
        assert!(
            !pieces.exists(),
            "a paused run must not leave a complete CSV"
        );
    }
    case.run(&case.config(&pieces, case.eval_every, None))
        .unwrap();
    assert_eq!(
        comparable(&full),
        comparable(&pieces),
        "{} {}: resumed CSV differs",
        case.env,
        case.algo
    );
    assert!(
        !hirl::run::setup::checkpoint_path(&pieces).exists(),
        "the checkpoint of a complete run is deleted"
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn dqn_family_resumes_exactly() {
    let base = Case {
        env: "CartPole-v1",
        algo: "dqn",
        sets: &["learning_starts=500", "net_arch=[32,32]", "batch_size=32"],
        steps: 4000,
        eval_every: 1000,
    };
    check(&base, &[2000]);
    check(
        &Case {
            algo: "dueling-dqn",
            ..base
        },
        &[1500],
    );
    // HI-DQN paused before its K-means fit (at 600 < 1000 warm-up states) and after it.
    check(
        &Case {
            algo: "hi-dqn",
            sets: &[
                "learning_starts=500",
                "net_arch=[32,32]",
                "batch_size=32",
                "concept_warmup=1000",
            ],
            ..base
        },
        &[600, 2500],
    );
}

#[test]
fn on_policy_agents_resume_exactly() {
    let ppo = Case {
        env: "CartPole-v1",
        algo: "ppo",
        sets: &["n_envs=4", "n_steps=64", "batch_size=64", "n_epochs=2"],
        steps: 1024,
        eval_every: 256,
    };
    check(&ppo, &[512]);
    check(
        &Case {
            algo: "hi-ppo",
            sets: &[
                "n_envs=4",
                "n_steps=64",
                "batch_size=64",
                "n_epochs=2",
                "concept_warmup=300",
            ],
            ..ppo
        },
        &[256, 768],
    );
    check(
        &Case {
            algo: "a2c",
            sets: &["n_envs=4", "n_steps=32"],
            steps: 512,
            eval_every: 128,
            ..ppo
        },
        &[256],
    );
    // Continuous PPO with VecNormalize's running observation and reward statistics.
    check(
        &Case {
            env: "Pendulum-v1",
            sets: &["n_envs=4", "n_steps=64", "batch_size=64", "n_epochs=2"],
            ..ppo
        },
        &[512],
    );
}

const SMALL_CONTINUOUS: &[&str] = &[
    "net_arch=[32,32]",
    "critic_arch=[32,32]",
    "batch_size=32",
    "learning_starts=200",
    "n_envs=2",
];

#[test]
fn continuous_off_policy_agents_resume_exactly() {
    let sac = Case {
        env: "Pendulum-v1",
        algo: "sac",
        sets: SMALL_CONTINUOUS,
        steps: 800,
        eval_every: 200,
    };
    check(&sac, &[400]);
    check(&Case { algo: "td3", ..sac }, &[400]);
    check(
        &Case {
            algo: "ddpg",
            ..sac
        },
        &[400],
    );
    let hi = &[
        "net_arch=[32,32]",
        "critic_arch=[32,32]",
        "batch_size=32",
        "learning_starts=200",
        "n_envs=2",
        "concept_warmup=300",
        "n_concepts=5",
    ];
    check(
        &Case {
            algo: "hi-sac",
            sets: hi,
            ..sac
        },
        &[200, 600],
    );
    check(
        &Case {
            algo: "hi-td3",
            sets: hi,
            ..sac
        },
        &[200, 600],
    );
}

#[test]
fn box2d_and_rapier_envs_resume_exactly() {
    check(
        &Case {
            env: "LunarLander-rapier",
            algo: "dqn",
            sets: &[
                "learning_starts=300",
                "net_arch=[32,32]",
                "batch_size=32",
                "n_envs=2",
            ],
            steps: 1200,
            eval_every: 600,
        },
        &[600],
    );
    check(
        &Case {
            env: "InvertedPendulum-rapier",
            algo: "td3",
            sets: SMALL_CONTINUOUS,
            steps: 600,
            eval_every: 300,
        },
        &[300],
    );
}

/// The paper's MuJoCo rows (the native library): a checkpoint holds the
/// simulator state and every random stream, so a table run resumed from
/// one writes the CSV of an uninterrupted run.
#[test]
#[cfg_attr(not(hirl_mujoco), ignore = "needs scripts/setup-mujoco.sh")]
fn mujoco_v5_resumes_exactly() {
    const HI: &[&str] = &[
        "net_arch=[32,32]",
        "critic_arch=[32,32]",
        "batch_size=32",
        "learning_starts=200",
        "n_envs=2",
        "concept_warmup=200",
    ];
    for (algo, sets) in [("td3", SMALL_CONTINUOUS), ("hi-td3", HI)] {
        check(
            &Case {
                env: "Hopper-v5",
                algo,
                sets,
                steps: 600,
                eval_every: 300,
            },
            &[300],
        );
    }
}

#[test]
fn a_checkpoint_of_another_run_is_refused() {
    let d = dir("mismatch");
    let out = d.join("run.csv");
    let case = Case {
        env: "CartPole-v1",
        algo: "dqn",
        sets: &["learning_starts=200", "net_arch=[16]"],
        steps: 1000,
        eval_every: 500,
    };
    assert!(matches!(
        case.run(&case.config(&out, 500, Some(500))),
        Err(RunError::Paused { .. })
    ));
    let mut other_seed = case.config(&out, 500, None);
    other_seed.seed = 7;
    let e = case.run(&other_seed).unwrap_err();
    assert!(e.to_string().contains("seed=7"), "{e}");
    let e = Case {
        algo: "hi-dqn",
        ..case
    }
    .run(
        &Case {
            algo: "hi-dqn",
            ..case
        }
        .config(&out, 500, None),
    )
    .unwrap_err();
    assert!(e.to_string().contains("algo=hi-dqn"), "{e}");
    std::fs::remove_dir_all(d).unwrap();
}

/// A warm-started run (networks from another run, concepts fitted on expert
/// states) paused and resumed equals the uninterrupted one: the resume takes
/// the concepts from the checkpoint and does not apply the warm start again.
#[test]
fn warm_started_runs_resume_exactly() {
    use hirl::run::resume::expert_states;
    use hirl::run::WarmStart;
    let d = dir("warm");
    let sets: &[&str] = &["learning_starts=300", "net_arch=[32,32]", "batch_size=32"];
    let source = Case {
        env: "CartPole-v1",
        algo: "dqn",
        sets,
        steps: 3000,
        eval_every: 1000,
    };
    let networks = d.join("source.networks");
    let mut cfg = source.config(&d.join("source.csv"), 0, None);
    cfg.warm_start.save_networks = Some(networks.clone());
    source.run(&cfg).unwrap();
    let overrides: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let teacher = build("dqn", &spec("CartPole-v1").unwrap(), &overrides, 1, 123).unwrap();
    let states = expert_states(teacher, "CartPole-v1", &networks, 400, 123).unwrap();
    assert_eq!(states.len(), 400 * 4);
    let hi = Case {
        algo: "hi-dqn",
        sets: &[
            "learning_starts=300",
            "net_arch=[32,32]",
            "batch_size=32",
            "n_concepts=4",
        ],
        ..source
    };
    let warm = WarmStart {
        init_from: Some(networks.clone()),
        concept_states: Some(states),
        save_networks: None,
    };
    let (full, pieces) = (d.join("full.csv"), d.join("pieces.csv"));
    let mut cfg = hi.config(&full, 0, None);
    cfg.warm_start = warm.clone();
    hi.run(&cfg).unwrap();
    let mut cfg = hi.config(&pieces, 1000, Some(1500));
    cfg.warm_start = warm.clone();
    assert!(matches!(hi.run(&cfg), Err(RunError::Paused { .. })));
    let mut cfg = hi.config(&pieces, 1000, None);
    cfg.warm_start = WarmStart {
        // A resume must not need (or apply) the warm start again.
        init_from: Some(d.join("does-not-exist.networks")),
        ..warm
    };
    hi.run(&cfg).unwrap();
    assert_eq!(comparable(&full), comparable(&pieces));
    std::fs::remove_dir_all(d).unwrap();
}
