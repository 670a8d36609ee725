//! Atari evaluation ends its games: in evaluation mode the worker presses
//! FIRE after each life loss (games with a FIRE action, as SB3's
//! FireResetEnv does after EpisodicLifeEnv's life-loss reset), so a policy
//! that never presses FIRE still loses its lives and the game ends long
//! before ALE's 27,000-step truncation; an evaluation step cap cuts an
//! episode where asked. The training variant is untouched
//! (`tests/bridge_paper.rs`).
//!
//! Needs the Python-envs venv with ale-py (`scripts/setup-python-envs.sh`);
//! skips with one line without it unless `HIRL_REQUIRE_SETUP=1`.

mod bridge_common;

use bridge_common::{need_python, run_python};
use hirl::agent::{self, Actions, AgentError, Metrics, Policy};
use hirl::env::gym::paper_config;
use hirl::env::{self, Action, Env, EnvOptions};
use hirl::run::eval::{EpisodeEnd, EvalOptions, Evaluator, Unwatched};
use serde_json::json;

const BREAKOUT: &str = "ALE/Breakout-v5";

fn need_ale(test: &str) -> bool {
    if !need_python(test) {
        return false;
    }
    let found = run_python("import importlib.util as u; print(u.find_spec('ale_py') is not None)");
    if found.trim() == "True" {
        return true;
    }
    let msg =
        format!("{test}: no ale_py in the bridge's Python (run scripts/setup-python-envs.sh)");
    if std::env::var("HIRL_REQUIRE_SETUP").as_deref() == Ok("1") {
        panic!("HIRL_REQUIRE_SETUP=1 but {msg}");
    }
    eprintln!("skipped: {msg}");
    false
}

/// Always NOOP: never launches the ball itself.
struct Noop(Metrics);

impl Policy for Noop {
    fn act(&mut self, _: &[f32], n: usize, _: bool, _: u64) -> Result<Actions, AgentError> {
        Ok(Actions::Discrete(vec![0; n]))
    }
    fn metrics(&self) -> &Metrics {
        &self.0
    }
}

fn evaluator(opts: &EvalOptions) -> Evaluator {
    Evaluator::new(BREAKOUT, &EnvOptions::default(), 1)
        .unwrap()
        .with_options(opts)
}

#[test]
fn a_policy_that_never_fires_ends_its_game() {
    if !need_ale("atari eval noop") {
        return;
    }
    // Without the relaunch (the evaluation variant as it was): after the
    // first lost life the ball never comes back, the game stands still.
    let mut stuck = paper_config(BREAKOUT)
        .unwrap()
        .evaluation(true)
        .option("fire_on_life_loss", json!(false))
        .make()
        .unwrap();
    stuck.reset(Some(10_001)).unwrap();
    for t in 0..3000 {
        let s = stuck.step(Action::Discrete(0)).unwrap();
        assert!(
            !s.done(),
            "a NOOP game without relaunches ended at step {t}"
        );
    }
    // With it: the game ends, far within ALE's 27,000 steps.
    let eps = evaluator(&EvalOptions::default())
        .run_episodes(&mut Noop(Metrics::new(&[])), &|_| {}, 2, 0, &mut Unwatched)
        .unwrap();
    for e in &eps {
        assert_eq!(e.end, EpisodeEnd::Terminated, "{eps:?}");
        assert!(e.len < 3000, "{eps:?}");
    }
    // A step cap cuts a game, and the next episode is a new game.
    let capped = evaluator(&EvalOptions {
        max_steps: Some(50),
        ..EvalOptions::default()
    })
    .run_episodes(&mut Noop(Metrics::new(&[])), &|_| {}, 2, 0, &mut Unwatched)
    .unwrap();
    for e in &capped {
        assert_eq!((e.end, e.len), (EpisodeEnd::Capped, 50), "{capped:?}");
    }
}

#[test]
fn an_untrained_ppo_evaluation_episode_ends_within_the_cap() {
    if !need_ale("atari eval ppo") {
        return;
    }
    let spec = env::spec(BREAKOUT).unwrap();
    let mut agent = agent::build("ppo", &spec, &[], 4096, 1).unwrap();
    let cap = 27_000;
    let eps = evaluator(&EvalOptions {
        max_steps: Some(cap),
        ..EvalOptions::default()
    })
    .run_episodes(agent.policy_mut(), &|_| {}, 1, 0, &mut Unwatched)
    .unwrap();
    assert_eq!(eps[0].end, EpisodeEnd::Terminated, "{eps:?}");
    assert!(eps[0].len < cap, "{eps:?}");
}
