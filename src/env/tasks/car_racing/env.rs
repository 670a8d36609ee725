//! The CarRacing environment: `reset` and `step` of `car_racing.py` on the
//! native track, car and renderer.

use super::car::World;
use super::render::{Hud, Renderer, Scene, STATE_H, STATE_W};
use super::track::{PolyKind, Track, BG_COLOR, GRASS_COLOR, PLAYFIELD, ROAD_COLOR};
use super::{ID_CONTINUOUS, ID_DISCRETE};
use crate::env::tasks::box2d::{check_phase, f32_box, Phase};
use crate::env::{check_buffer, Action, Env, EnvError, Frame, Pcg64, Space, StepOutcome};

/// `car_racing.FPS`.
const FPS: f64 = 50.0;
/// `lap_complete_percent`, the constructor's default.
const LAP_COMPLETE_PERCENT: f64 = 0.95;
/// Values in one observation (96 x 96 x 3).
const OBS_DIM: usize = STATE_H * STATE_W * 3;

/// One episode: the track, the Box2D world and the score.
struct Episode {
    track: Track,
    world: World,
    /// `road_poly` with the colours as they are now (a touched tile turns
    /// road grey).
    polys: Vec<([[f64; 2]; 4], [f64; 3])>,
    /// Index in `polys` of each tile.
    tile_poly: Vec<usize>,
    visited: Vec<bool>,
    tile_visited_count: usize,
    reward: f64,
    prev_reward: f64,
    t: f64,
    new_lap: bool,
}

/// The car's state, for comparisons with Gymnasium's (`hull.position`,
/// `hull.angle`, `hull.linearVelocity`, `hull.angularVelocity`, the wheels'
/// `omega`, `phase` and the steering joint's angle).
#[derive(Debug, Clone, PartialEq)]
pub struct CarState {
    /// Hull position.
    pub position: [f32; 2],
    /// Hull angle.
    pub angle: f32,
    /// Hull linear velocity.
    pub velocity: [f32; 2],
    /// Hull angular velocity.
    pub angular_velocity: f32,
    /// Each wheel's spin rate.
    pub wheel_omega: [f64; 4],
    /// Each wheel's rotation angle.
    pub wheel_phase: [f64; 4],
    /// The front-left wheel's joint angle.
    pub steering: f64,
    /// Tiles visited so far.
    pub tiles_visited: usize,
    /// Tiles of the track.
    pub tiles: usize,
    /// The episode's score so far (`env.reward`).
    pub score: f64,
}

/// Gymnasium's CarRacing-v3 (`lap_complete_percent=0.95`,
/// `domain_randomize=False`) on Box2D 2.3.1, without the time limit (the
/// registry adds Gymnasium's 1000 steps).
pub struct CarRacing {
    continuous: bool,
    observation_space: Space,
    action_space: Space,
    rng: Option<Pcg64>,
    episode: Option<Episode>,
    phase: Phase,
    renderer: Renderer,
    frame: Vec<u8>,
}

impl std::fmt::Debug for CarRacing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CarRacing")
            .field("continuous", &self.continuous)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl CarRacing {
    /// The task: 5 discrete actions (`continuous=False`, the paper's) or
    /// `Box([-1, 0, 0], [1, 1, 1])`.
    #[must_use]
    pub fn new(continuous: bool) -> Self {
        let action_space = if continuous {
            f32_box(&[-1.0, 0.0, 0.0], &[1.0, 1.0, 1.0])
        } else {
            Space::Discrete { n: 5 }
        };
        Self {
            continuous,
            observation_space: Space::Box {
                low: vec![0.0; OBS_DIM],
                high: vec![255.0; OBS_DIM],
            },
            action_space,
            rng: None,
            episode: None,
            phase: Phase::NeedsReset,
            renderer: Renderer::new(),
            frame: vec![0; OBS_DIM],
        }
    }

    /// The car and score now, `None` before the first reset.
    #[must_use]
    pub fn car_state(&self) -> Option<CarState> {
        let e = self.episode.as_ref()?;
        let (velocity, angular_velocity) = e.world.hull_velocity();
        let pose = e.world.hull_pose();
        let (wheel_phase, wheel_omega) = e.world.wheel_spin();
        Some(CarState {
            position: [pose.x, pose.y],
            angle: e.world.hull_angle(),
            velocity,
            angular_velocity,
            wheel_omega,
            wheel_phase,
            steering: e.world.steering_angle(),
            tiles_visited: e.tile_visited_count,
            tiles: e.track.tiles(),
            score: e.reward,
        })
    }

    /// The track of the current episode.
    #[must_use]
    pub fn track(&self) -> Option<&Track> {
        self.episode.as_ref().map(|e| &e.track)
    }

    /// The last frame, 96 x 96 x 3 bytes (Gymnasium's observation).
    #[must_use]
    pub fn frame(&self) -> &[u8] {
        &self.frame
    }

    /// Applies an action as `step` does.
    fn control(e: &mut Episode, continuous: bool, action: Action<'_>) {
        match action {
            Action::Continuous(a) if continuous => {
                e.world.steer(-f64::from(a[0]));
                e.world.gas(f64::from(a[1]));
                e.world.brake(f64::from(a[2]));
            }
            Action::Discrete(a) => {
                let is = |k: usize| if a == k { 1.0 } else { 0.0 };
                e.world.steer(-0.6 * is(1) + 0.6 * is(2));
                e.world.gas(0.2 * is(3));
                e.world.brake(0.8 * is(4));
            }
            Action::Continuous(_) => unreachable!("checked against the action space"),
        }
    }

    /// One `step(action)`; `None` is reset's first step.
    fn advance(&mut self, action: Option<Action<'_>>, obs: &mut [f32]) -> StepOutcome {
        let e = self.episode.as_mut().expect("reset before step");
        if let Some(a) = action {
            Self::control(e, self.continuous, a);
        }
        let n = e.track.tiles() as f64;
        for c in e.world.step(1.0 / FPS) {
            e.polys[e.tile_poly[c.tile]].1 = ROAD_COLOR;
            if c.begin && c.wheel.is_some() && !e.visited[c.tile] {
                e.visited[c.tile] = true;
                e.reward += 1000.0 / n;
                e.tile_visited_count += 1;
                if c.tile == 0 && e.tile_visited_count as f64 / n > LAP_COMPLETE_PERCENT {
                    e.new_lap = true;
                }
            }
        }
        e.t += 1.0 / FPS;
        render(&mut self.renderer, e, &mut self.frame);
        for (o, &b) in obs.iter_mut().zip(&self.frame) {
            *o = f32::from(b);
        }
        let mut out = StepOutcome {
            reward: 0.0,
            terminated: false,
            truncated: false,
        };
        if action.is_some() {
            e.reward -= 0.1;
            out.reward = e.reward - e.prev_reward;
            e.prev_reward = e.reward;
            if e.tile_visited_count == e.track.tiles() || e.new_lap {
                out.terminated = true;
            }
            let p = e.world.hull_pose();
            if f64::from(p.x).abs() > PLAYFIELD || f64::from(p.y).abs() > PLAYFIELD {
                out.terminated = true;
                out.reward = -100.0;
            }
        }
        out
    }
}

/// Draws the episode's current frame.
fn render(renderer: &mut Renderer, e: &Episode, frame: &mut [u8]) {
    let ([vx, vy], angular_velocity) = e.world.hull_velocity();
    let (vx, vy) = (f64::from(vx), f64::from(vy));
    let (wheel_phase, wheel_omega) = e.world.wheel_spin();
    let scene = Scene {
        polys: &e.polys,
        bg_color: BG_COLOR,
        grass_color: GRASS_COLOR,
        hull: e.world.hull_pose(),
        hull_angle: e.world.hull_angle(),
        wheels: e.world.wheel_poses(),
        wheel_phase,
        t: e.t,
        hud: Hud {
            true_speed: (vx * vx + vy * vy).sqrt(),
            wheel_omega,
            steer_angle: e.world.steering_angle(),
            angular_velocity: f64::from(angular_velocity),
            reward: e.reward,
        },
    };
    renderer.render(&scene, frame);
}

impl Env for CarRacing {
    fn id(&self) -> &str {
        if self.continuous {
            ID_CONTINUOUS
        } else {
            ID_DISCRETE
        }
    }

    fn observation_space(&self) -> &Space {
        &self.observation_space
    }

    fn action_space(&self) -> &Space {
        &self.action_space
    }

    fn observation_shape(&self) -> Vec<usize> {
        vec![STATE_H, STATE_W, 3]
    }

    fn observation_is_u8(&self) -> bool {
        true
    }

    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        check_buffer(obs, OBS_DIM)?;
        let mut rng = Pcg64::for_reset(self.rng.take(), seed);
        let track = Track::generate(&mut rng);
        self.rng = Some(rng);
        let polys = track.polys.iter().map(|p| (p.vertices, p.color)).collect();
        let tile_poly = track
            .polys
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p.kind, PolyKind::Tile { .. }))
            .map(|(i, _)| i)
            .collect();
        self.episode = Some(Episode {
            world: World::new(&track),
            visited: vec![false; track.tiles()],
            track,
            polys,
            tile_poly,
            tile_visited_count: 0,
            reward: 0.0,
            prev_reward: 0.0,
            t: 0.0,
            new_lap: false,
        });
        // Gymnasium's reset returns `self.step(None)[0]`.
        let _ = self.advance(None, obs);
        self.phase = Phase::Running;
        Ok(())
    }

    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        check_phase(self.id(), self.phase)?;
        check_buffer(obs, OBS_DIM)?;
        self.action_space.check_action(self.id(), action)?;
        let out = self.advance(Some(action), obs);
        if out.terminated {
            self.phase = Phase::Ended;
        }
        Ok(out)
    }

    fn rng_state(&self) -> Result<Option<Pcg64>, EnvError> {
        Ok(self.rng.clone())
    }

    fn set_rng_state(&mut self, rng: Option<Pcg64>) -> Result<(), EnvError> {
        self.rng = rng;
        Ok(())
    }

    /// The 96x96 frame the last reset or step drew (the observation).
    fn render_rgb(&mut self) -> Result<Frame, EnvError> {
        if self.episode.is_none() {
            return Err(EnvError::ResetNeeded {
                env: self.id().to_string(),
            });
        }
        Frame::new(STATE_W, STATE_H, self.frame.clone())
    }
}
