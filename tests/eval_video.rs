//! `hirl eval --video DIR`: the first episode as an animated GIF that
//! decodes to one frame per step plus the reset's, each of the env's frame
//! size. Frames come from the env where it draws them (CarRacing-box2d,
//! with `--features box2d`), else from Gymnasium through the bridge (skips
//! with one line without the Python-envs venv unless `HIRL_REQUIRE_SETUP=1`).

mod bridge_common;
mod common;

use bridge_common::need_python;
use common::scratch::scratch_dir;
use std::fs::File;
use std::path::Path;

/// Width, height and frame count of a GIF, checking every frame's size.
fn gif_frames(path: &Path) -> (u16, u16, usize) {
    let mut d = gif::DecodeOptions::new()
        .read_info(File::open(path).unwrap())
        .unwrap();
    let (w, h) = (d.width(), d.height());
    let mut n = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (w, h), "frame {n}");
        n += 1;
    }
    (w, h, n)
}

#[test]
fn frame_sources_are_named() {
    use hirl::run::video::frame_source;
    // Classic control draws nothing here: Gymnasium's twin draws the frames.
    let s = frame_source("CartPole-v1", None).unwrap();
    assert_eq!(s.env, "gym:CartPole-v1");
    assert_eq!(
        s.options.kwargs,
        Some(serde_json::json!({"render_mode": "rgb_array"}))
    );
    assert!(s.note.unwrap().contains("Gymnasium's CartPole-v1"));
    // Bridged ids keep their id and kwargs.
    let s = frame_source("gym:Acrobot-v1", Some(&serde_json::json!({"x": 1}))).unwrap();
    assert_eq!(s.env, "gym:Acrobot-v1");
    assert_eq!(
        s.options.kwargs,
        Some(serde_json::json!({"x": 1, "render_mode": "rgb_array"}))
    );
    // A substitute physics has no renderer and no Gymnasium twin.
    let e = frame_source("LunarLander-rapier", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("draws no frames") && e.contains("no video"),
        "{e}"
    );
    let e = frame_source("MetaDrive-XTSC", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("MetaDrive"), "{e}");
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn a_bridged_episode_is_written_as_a_gif() {
    if !need_python("eval video") {
        return;
    }
    let dir = scratch_dir("hirl-eval-video", "cartpole");
    let nets = dir.join("dqn.networks");
    let run = |args: &[&str]| {
        let out = common::bin::hirl(args);
        let stdout = String::from_utf8(out.stdout).unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    run(&[
        "train",
        "--env",
        "CartPole-v1",
        "--algo",
        "dqn",
        "--steps",
        "1000",
        "--seed",
        "3",
        "--quiet",
        "--save-networks",
        nets.to_str().unwrap(),
        "--out",
        dir.join("dqn.csv").to_str().unwrap(),
    ]);
    let videos = dir.join("videos");
    let out = run(&[
        "eval",
        "--networks",
        nets.to_str().unwrap(),
        "--episodes",
        "2",
        "--video",
        videos.to_str().unwrap(),
    ]);
    // episode 1: return R, length L (...)
    let len: usize = out
        .lines()
        .find_map(|l| l.strip_prefix("episode 1: "))
        .and_then(|l| l.split("length ").nth(1))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let gif = videos.join("CartPole-v1__dqn__3.gif");
    assert!(out.contains(&format!("video: {}", gif.display())), "{out}");
    let (w, h, n) = gif_frames(&gif);
    assert_eq!((w, h), (600, 400), "Gymnasium's CartPole frame");
    assert!(n >= 2);
    assert_eq!(
        n,
        len + 1,
        "the reset's frame and one per step of episode 1"
    );
}

/// CarRacing-box2d draws its own 96x96 frames (the observations).
#[cfg(feature = "box2d")]
#[test]
fn a_native_episode_is_written_from_the_envs_own_frames() {
    use hirl::env::{self, EnvOptions};
    use hirl::run::eval::{EvalOptions, Evaluator};
    use hirl::run::video::{frame_source, GifRecorder};
    let s = frame_source("CarRacing-box2d", None).unwrap();
    assert_eq!((s.env.as_str(), s.note), ("CarRacing-box2d", None));
    let spec = env::spec("CarRacing-box2d").unwrap();
    let mut agent = hirl::agent::build("dqn", &spec, &[], 1000, 1).unwrap();
    let dir = scratch_dir("hirl-eval-video", "carracing");
    let path = dir.join("car.gif");
    let mut rec = GifRecorder::new(&path, 0);
    let eps = Evaluator::new("CarRacing-box2d", &EnvOptions::default(), 1)
        .unwrap()
        .with_options(&EvalOptions {
            max_steps: Some(30),
            ..EvalOptions::default()
        })
        .run_episodes(agent.policy_mut(), &|_| {}, 1, 0, &mut rec)
        .unwrap();
    assert_eq!(rec.frames() as u64, eps[0].len + 1);
    rec.finish().unwrap();
    let (w, h, n) = gif_frames(&path);
    assert_eq!((w, h), (96, 96));
    assert_eq!(n as u64, eps[0].len + 1);
}
