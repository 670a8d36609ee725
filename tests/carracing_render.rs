//! The native CarRacing-v3 observation (`hirl::env::car_racing::render`)
//! against Gymnasium 1.4.0's own frames.
//!
//! `tests/python/carracing_frames.py` runs Gymnasium's CarRacing-v3 (three
//! episodes: seeds 1 and 3 driving along the road and off it, seed 2 standing
//! still until the reward is negative, then onto the grass) and dumps, at
//! steps 0 (reset), 1, 10, 25 (the zoom animation), 50, 100, 200 and 300,
//! everything a [`Scene`] holds (bit-exact, `float.hex()`) with the frame
//! Gymnasium returned. Each scene is rendered here and compared: the HUD
//! rows (84..96: black bar, speed / ABS / steering / gyro bars, reward text)
//! must be bit-identical, and the view must stay within the bounds below,
//! set a little above what the renderer reaches (mean 0.18, max 72, 0.47%
//! of values off by more than 8; a renderer without the car, with the zoom
//! 10% off, or unflipped fails them). Listed as ignored without the
//! Python-envs venv; skips (one line) when its packages are missing, unless
//! `HIRL_REQUIRE_SETUP=1`.
//!
//! The second test needs no Python: a scene on an empty playfield whose
//! pixels are known (flat areas are exact).

mod carracing_common;
mod python;

use carracing_common::{
    hex_value, Diff, MAX_DIFF, MAX_FAR, MAX_FRAME_FAR, MAX_FRAME_MEAN, MAX_MEAN,
};

use hirl::env::car_racing::render::{
    Hud, Pose, Renderer, Scene, HULL_SHAPES, STATE_H, STATE_W, WHEEL_SHAPE,
};
use serde_json::Value;
use std::path::Path;

fn num(v: &Value) -> f64 {
    hex_value(v)
}

fn pose(v: &Value) -> Pose {
    let f = |k: &str| num(&v[k]) as f32;
    Pose {
        x: f("x"),
        y: f("y"),
        s: f("s"),
        c: f("c"),
    }
}

fn triple(v: &Value) -> [f64; 3] {
    [0, 1, 2].map(|i| num(&v[i]))
}

/// One dumped step: the scene's parts and Gymnasium's frame.
struct Frame {
    seed: i64,
    step: i64,
    polys: Vec<([[f64; 2]; 4], [f64; 3])>,
    bg: [f64; 3],
    grass: [f64; 3],
    hull: Pose,
    hull_angle: f32,
    wheels: [Pose; 4],
    phase: [f64; 4],
    t: f64,
    hud: Hud,
    obs: Vec<u8>,
    json: Value,
}

impl Frame {
    fn parse(line: &str) -> Self {
        let v: Value = serde_json::from_str(line).expect("json line");
        let polys = v["polys"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let q = [0, 1, 2, 3].map(|i| [num(&p[0][i][0]), num(&p[0][i][1])]);
                (q, triple(&p[1]))
            })
            .collect();
        let w = &v["wheels"];
        let hex = v["obs"].as_str().unwrap();
        let obs = (0..hex.len() / 2)
            .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
            .collect();
        Frame {
            seed: v["seed"].as_i64().unwrap(),
            step: v["step"].as_i64().unwrap(),
            polys,
            bg: triple(&v["bg"]),
            grass: triple(&v["grass"]),
            hull: pose(&v["hull"]),
            hull_angle: num(&v["hull"]["angle"]) as f32,
            wheels: [0, 1, 2, 3].map(|i| pose(&w[i])),
            phase: [0, 1, 2, 3].map(|i| num(&w[i]["phase"])),
            t: num(&v["t"]),
            hud: Hud {
                true_speed: num(&v["true_speed"]),
                wheel_omega: [0, 1, 2, 3].map(|i| num(&v["omega"][i])),
                steer_angle: num(&v["steer_angle"]),
                angular_velocity: num(&v["angular_velocity"]),
                reward: num(&v["reward"]),
            },
            obs,
            json: v,
        }
    }

    fn scene(&self) -> Scene<'_> {
        Scene {
            polys: &self.polys,
            bg_color: self.bg,
            grass_color: self.grass,
            hull: self.hull,
            hull_angle: self.hull_angle,
            wheels: self.wheels,
            wheel_phase: self.phase,
            t: self.t,
            hud: self.hud,
        }
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn frames_match_gymnasium() {
    if !python::need_modules(
        "carracing_render",
        &["gymnasium", "Box2D", "pygame", "numpy"],
    ) {
        return;
    }
    let runs = ["1:drive", "2:idle", "3:drive"].map(Path::new);
    let out = python::run_checker("carracing_frames.py", &runs);
    let frames: Vec<Frame> = out
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(Frame::parse)
        .collect();
    assert_eq!(frames.len(), 24, "3 episodes x 8 steps");

    // The fixture shapes are pybox2d's.
    let shape = |v: &Value| -> Vec<[f32; 2]> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| [num(&p[0]) as f32, num(&p[1]) as f32])
            .collect()
    };
    for (i, s) in HULL_SHAPES.iter().enumerate() {
        assert_eq!(
            shape(&frames[0].json["hull_shapes"][i]),
            s.to_vec(),
            "hull fixture {i}"
        );
    }
    assert_eq!(shape(&frames[0].json["wheel_shape"]), WHEEL_SHAPE.to_vec());
    // The scenes show what they should: a negative reward, kerbs, touched
    // tiles, a turning wheel.
    assert!(frames.iter().any(|f| f.hud.reward < -1.0));
    assert!(frames[0].polys.iter().any(|p| p.1 == [255.0, 0.0, 0.0]));
    assert!(frames.iter().any(|f| f.hud.wheel_omega[2] > 50.0));

    let mut r = Renderer::new();
    let mut obs = vec![0u8; STATE_W * STATE_H * 3];
    let hud = 84 * STATE_W * 3;
    let (mut all, mut zoom, mut zoomed) = (Diff::default(), Diff::default(), Diff::default());
    println!("seed step  mean   max  >8");
    for f in &frames {
        r.render(&f.scene(), &mut obs);
        let mut d = Diff::default();
        d.add(&obs, &f.obs);
        println!(
            "{:4} {:4} {:5.3} {:5} {:.4}",
            f.seed,
            f.step,
            d.mean(),
            d.max,
            d.far()
        );
        assert!(
            obs[hud..] == f.obs[hud..],
            "seed {} step {}: HUD rows differ",
            f.seed,
            f.step
        );
        assert!(
            d.mean() <= MAX_FRAME_MEAN,
            "seed {} step {}: mean {}",
            f.seed,
            f.step,
            d.mean()
        );
        assert!(
            d.far() <= MAX_FRAME_FAR,
            "seed {} step {}: >8 {}",
            f.seed,
            f.step,
            d.far()
        );
        all.add(&obs, &f.obs);
        if f.t < 1.0 {
            zoom.add(&obs, &f.obs);
        } else {
            zoomed.add(&obs, &f.obs);
        }
    }
    for (name, d) in [
        ("zooming (t < 1)", &zoom),
        ("zoomed (t >= 1)", &zoomed),
        ("all", &all),
    ] {
        println!(
            "{name}: mean {:.4} max {} >8 {:.5}",
            d.mean(),
            d.max,
            d.far()
        );
    }
    assert!(all.mean() <= MAX_MEAN, "mean {}", all.mean());
    assert!(all.max <= MAX_DIFF, "max {}", all.max);
    assert!(all.far() <= MAX_FAR, ">8 {}", all.far());
}

/// The car on an empty playfield, zoomed in: its hull where `_render` puts
/// it (flipped: below the middle), flat areas exact, the HUD black but for
/// the text. Zoomed out, the car is a dot.
#[test]
fn empty_playfield_is_drawn_where_expected() {
    // The middle of a background cell (grass squares are the cells with
    // both indices even; this one is (-1, -1)).
    let g = 2000.0 / 6.0 / 20.0;
    let (x, y) = (-g / 2.0, -g / 2.0);
    let at = |dx: f64, dy: f64| Pose {
        x: (x + dx) as f32,
        y: (y + dy) as f32,
        s: 0.0,
        c: 1.0,
    };
    // car_dynamics.WHEELPOS * SIZE
    let wheels = [(-1.1, 1.6), (1.1, 1.6), (-1.1, -1.64), (1.1, -1.64)].map(|(a, b)| at(a, b));
    let scene = |t: f64| Scene {
        polys: &[],
        bg_color: [102.0, 204.0, 102.0],
        grass_color: [102.0, 230.0, 102.0],
        hull: at(0.0, 0.0),
        hull_angle: 0.0,
        wheels,
        wheel_phase: [0.0; 4],
        t,
        hud: Hud {
            true_speed: 0.0,
            wheel_omega: [0.0; 4],
            steer_angle: 0.0,
            angular_velocity: 0.0,
            reward: 0.0,
        },
    };
    let mut r = Renderer::new();
    let mut obs = vec![0u8; STATE_W * STATE_H * 3];
    let px = |obs: &[u8], row: usize, col: usize| {
        let i = (row * STATE_W + col) * 3;
        [obs[i], obs[i + 1], obs[i + 2]]
    };
    let red = |p: [u8; 3]| p[0] > 150 && p[1] < 60;

    r.render(&scene(1.0), &mut obs);
    // Zoom 16.2: the hull's centre at surface (500, 200), flipped to row
    // 599, output (71.9, 48.0). Output (73, 47) is inside its widest part.
    assert_eq!(
        px(&obs, 73, 47),
        [202, 0, 0],
        "hull (204, 0, 0), less smoothscale's 2"
    );
    // 10 world units right of the car: still its background cell.
    assert_eq!(px(&obs, 73, 58), [100, 202, 100]);
    // Up and to the right: grass square (0, 0).
    assert_eq!(px(&obs, 40, 75), [100, 228, 100]);
    // The wheels' black across the hull's side (front left at (-1.1, 1.6)).
    assert!(px(&obs, 69, 46)[1] < 120, "{:?}", px(&obs, 69, 46));
    // The hull spans 5 world units down (81 source rows: output rows 66.9
    // to 76.6) and 2.4 across (39 source columns: 46.2 to 49.8).
    let view = |obs: &[u8]| -> Vec<(usize, usize)> {
        let all = (0..84).flat_map(|row| (0..STATE_W).map(move |col| (row, col)));
        all.filter(|&(row, col)| red(px(obs, row, col))).collect()
    };
    let hull = view(&obs);
    let rows = (
        hull.iter().map(|p| p.0).min(),
        hull.iter().map(|p| p.0).max(),
    );
    let cols = (
        hull.iter().map(|p| p.1).min(),
        hull.iter().map(|p| p.1).max(),
    );
    assert_eq!(
        (rows, cols),
        ((Some(67), Some(75)), (Some(46), Some(49))),
        "{hull:?}"
    );
    assert!(hull.len() >= 12, "{hull:?}");
    // The HUD: black, no bars (all values 0), the text "0000" in columns
    // 0..12 of rows 84..96.
    for row in 84..STATE_H {
        for col in 12..STATE_W {
            assert_eq!(px(&obs, row, col), [0; 3], "HUD at ({row}, {col})");
        }
    }
    let text_max = (84..STATE_H).flat_map(|row| (0..12).map(move |col| (row, col)));
    assert!(
        text_max
            .map(|(row, col)| px(&obs, row, col)[0])
            .max()
            .unwrap()
            > 150
    );

    // t = 0.02 (reset's frame): zoom 0.91, the whole playfield (black
    // around it) and a car under one output pixel.
    r.render(&scene(0.02), &mut obs);
    assert!(view(&obs).len() <= 1, "{:?}", view(&obs));
    assert_eq!(px(&obs, 0, 0), [0; 3], "outside the playfield");
}
