//! MountainCarContinuous-v0, mirroring Gymnasium 1.4.0
//! `envs/classic_control/continuous_mountain_car.py` (docs/environments.md §7).
//!
//! The Gymnasium env stores its state as a float32 array after every step,
//! so the first step after `reset` runs in float64 and every later step mostly
//! in float32 under NumPy 2's promotion rules (NEP 50: a float32 scalar with a
//! Python float is computed in float32, comparisons included). [`Num`] tracks
//! which of the two each intermediate value is, and every operation below
//! reproduces the NumPy type of its result.

use super::{f32_box, Dynamics};
use crate::env::{Action, Pcg64, Space};

const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.45;
const POWER: f64 = 0.0015;

/// A value that is either a NumPy float32 or a float64 / Python float.
#[derive(Debug, Clone, Copy)]
enum Num {
    F32(f32),
    F64(f64),
}

impl Num {
    fn value(self) -> f64 {
        match self {
            Num::F32(v) => f64::from(v),
            Num::F64(v) => v,
        }
    }

    /// `self > k` for a Python float `k`.
    fn gt(self, k: f64) -> bool {
        match self {
            Num::F32(v) => v > k as f32,
            Num::F64(v) => v > k,
        }
    }

    /// `self < k` for a Python float `k`.
    fn lt(self, k: f64) -> bool {
        match self {
            Num::F32(v) => v < k as f32,
            Num::F64(v) => v < k,
        }
    }

    /// `self == k` for a Python float `k`.
    fn eq(self, k: f64) -> bool {
        match self {
            Num::F32(v) => v == k as f32,
            Num::F64(v) => v == k,
        }
    }

    /// `self >= k` for a Python float `k`.
    fn ge(self, k: f64) -> bool {
        match self {
            Num::F32(v) => v >= k as f32,
            Num::F64(v) => v >= k,
        }
    }
}

/// MountainCarContinuous physics. State `[position, velocity]`.
#[derive(Debug, Clone, Default)]
pub struct MountainCarContinuous {
    position: f64,
    velocity: f64,
    /// The state is a float32 array (true after the first step).
    is_f32: bool,
    /// `goal_velocity` make-argument (default 0).
    pub goal_velocity: f64,
}

impl Dynamics for MountainCarContinuous {
    const ID: &'static str = "MountainCarContinuous-v0";
    const STATE_DIM: usize = 2;

    fn observation_space(&self) -> Space {
        f32_box(&[MIN_POSITION, -MAX_SPEED], &[MAX_POSITION, MAX_SPEED])
    }

    fn action_space(&self) -> Space {
        f32_box(&[-1.0], &[1.0])
    }

    fn sample_initial(&mut self, rng: &mut Pcg64) {
        self.position = rng.uniform(-0.6, -0.4);
        self.velocity = 0.0;
        self.is_f32 = false;
    }

    #[inline]
    fn advance(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Continuous(x) => x[0],
            Action::Discrete(_) => 0.0,
        };
        // force = min(max(action[0], -1.0), 1.0): Python builtins keep the
        // float32 action in range and return the Python float bound outside.
        let force = if -1.0 > a {
            Num::F64(-1.0)
        } else if 1.0 < a {
            Num::F64(1.0)
        } else {
            Num::F32(a)
        };
        let (position, velocity) = if self.is_f32 {
            (
                Num::F32(self.position as f32),
                Num::F32(self.velocity as f32),
            )
        } else {
            (Num::F64(self.position), Num::F64(self.velocity))
        };

        // velocity += force * power - 0.0025 * math.cos(3 * position)
        let arg = match position {
            Num::F32(p) => f64::from(3.0f32 * p),
            Num::F64(p) => 3.0 * p,
        };
        let c = 0.0025 * arg.cos();
        let rhs = match force {
            Num::F32(f) => Num::F32(f * (POWER as f32) - c as f32),
            Num::F64(f) => Num::F64(f * POWER - c),
        };
        let mut velocity = match velocity {
            Num::F32(v) => Num::F32(v + rhs.value() as f32),
            Num::F64(v) => Num::F64(v + rhs.value()),
        };
        if velocity.gt(MAX_SPEED) {
            velocity = Num::F64(MAX_SPEED);
        }
        if velocity.lt(-MAX_SPEED) {
            velocity = Num::F64(-MAX_SPEED);
        }
        // position += velocity
        let mut position = match position {
            Num::F32(p) => Num::F32(p + velocity.value() as f32),
            Num::F64(p) => Num::F64(p + velocity.value()),
        };
        if position.gt(MAX_POSITION) {
            position = Num::F64(MAX_POSITION);
        }
        if position.lt(MIN_POSITION) {
            position = Num::F64(MIN_POSITION);
        }
        if position.eq(MIN_POSITION) && velocity.value() < 0.0 {
            velocity = Num::F64(0.0);
        }
        let terminated = position.ge(GOAL_POSITION) && velocity.ge(self.goal_velocity);

        // reward = 100 if terminated, minus math.pow(action[0], 2) * 0.1 of
        // the unclipped action (exact in double for a float32 action).
        let a = f64::from(a);
        let reward = (if terminated { 100.0 } else { 0.0 }) - (a * a) * 0.1;

        // self.state = np.array([position, velocity], dtype=np.float32)
        self.position = f64::from(position.value() as f32);
        self.velocity = f64::from(velocity.value() as f32);
        self.is_f32 = true;
        (reward, terminated)
    }

    #[inline]
    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.position as f32;
        obs[1] = self.velocity as f32;
    }

    fn state(&self) -> Vec<f64> {
        vec![self.position, self.velocity]
    }

    /// Sets a float64 state, as right after `reset` (the next step runs in
    /// float64).
    fn set_state(&mut self, state: &[f64]) {
        self.position = state[0];
        self.velocity = state[1];
        self.is_f32 = false;
    }
}
