//! Pendulum-v1, mirroring Gymnasium 1.4.0 `envs/classic_control/pendulum.py`
//! (docs/environments.md §8): reward from the pre-step state, torque terms in
//! float32, semi-implicit Euler, theta never wrapped.

use super::{f32_box, pow2, powf2, Dynamics};
use crate::env::{Action, Pcg64, Space};
use std::f64::consts::PI;

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
const DT: f64 = 0.05;

/// Pendulum physics. State `[theta, theta_dot]`, theta = 0 upright.
#[derive(Debug, Clone)]
pub struct Pendulum {
    state: [f64; 2],
    /// Gravity `g` make-argument (default 10.0).
    pub g: f64,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self {
            state: [0.0; 2],
            g: 10.0,
        }
    }
}

/// `((x + pi) % (2 pi)) - pi` with Python's floor modulo.
#[inline]
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Dynamics for Pendulum {
    const ID: &'static str = "Pendulum-v1";
    const STATE_DIM: usize = 2;

    fn observation_space(&self) -> Space {
        f32_box(&[-1.0, -1.0, -MAX_SPEED], &[1.0, 1.0, MAX_SPEED])
    }

    fn action_space(&self) -> Space {
        f32_box(&[-MAX_TORQUE], &[MAX_TORQUE])
    }

    fn sample_initial(&mut self, rng: &mut Pcg64) {
        // uniform(low=-high, high=high) with high = [pi, 1.0]
        self.state = [rng.uniform(-PI, PI), rng.uniform(-1.0, 1.0)];
    }

    #[inline]
    fn advance(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Continuous(x) => x[0],
            Action::Discrete(_) => 0.0,
        };
        let [th, thdot] = self.state;
        // np.clip of a float32 array stays float32
        let u = a.clamp(-MAX_TORQUE as f32, MAX_TORQUE as f32);
        let costs = pow2(angle_normalize(th)) + 0.1 * pow2(thdot) + f64::from(0.001f32 * powf2(u));
        let l = 1.0;
        let m = 1.0;
        let newthdot = thdot
            + (3.0 * self.g / (2.0 * l) * th.sin() + f64::from((3.0 / (m * l * l)) as f32 * u))
                * DT;
        let newthdot = newthdot.clamp(-MAX_SPEED, MAX_SPEED);
        let newth = th + newthdot * DT;
        self.state = [newth, newthdot];
        (-costs, false)
    }

    #[inline]
    fn write_obs(&self, obs: &mut [f32]) {
        let [th, thdot] = self.state;
        obs[0] = th.cos() as f32;
        obs[1] = th.sin() as f32;
        obs[2] = thdot as f32;
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
