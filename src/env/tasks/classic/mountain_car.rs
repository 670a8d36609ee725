//! MountainCar-v0, mirroring Gymnasium 1.4.0
//! `envs/classic_control/mountain_car.py` (docs/environments.md §6): float64 state,
//! semi-implicit update, inelastic left wall.

use super::{f32_box, Dynamics};
use crate::env::{Action, Pcg64, Space};

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.5;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;

/// MountainCar physics. State `[position, velocity]`.
#[derive(Debug, Clone, Default)]
pub struct MountainCar {
    state: [f64; 2],
    /// `goal_velocity` make-argument (default 0).
    pub goal_velocity: f64,
}

impl Dynamics for MountainCar {
    const ID: &'static str = "MountainCar-v0";
    const STATE_DIM: usize = 2;

    fn observation_space(&self) -> Space {
        f32_box(&[MIN_POSITION, -MAX_SPEED], &[MAX_POSITION, MAX_SPEED])
    }

    fn action_space(&self) -> Space {
        Space::Discrete { n: 3 }
    }

    fn sample_initial(&mut self, rng: &mut Pcg64) {
        self.state = [rng.uniform(-0.6, -0.4), 0.0];
    }

    #[inline]
    fn advance(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Discrete(i) => i as f64,
            Action::Continuous(_) => 1.0,
        };
        let [mut position, mut velocity] = self.state;
        velocity += (a - 1.0) * FORCE + (3.0 * position).cos() * (-GRAVITY);
        velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = position.clamp(MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        let terminated = position >= GOAL_POSITION && velocity >= self.goal_velocity;
        self.state = [position, velocity];
        (-1.0, terminated)
    }

    #[inline]
    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.state[0] as f32;
        obs[1] = self.state[1] as f32;
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
