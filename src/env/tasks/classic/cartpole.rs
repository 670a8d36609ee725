//! CartPole-v1, mirroring Gymnasium 1.4.0 `envs/classic_control/cartpole.py`
//! (docs/environments.md §4): explicit Euler by default, float64 state, float32 obs.

use super::{f32_box, Dynamics};
use crate::env::{Action, Pcg64, Space};

const GRAVITY: f64 = 9.8;
const MASSPOLE: f64 = 0.1;
const TOTAL_MASS: f64 = 0.1 + 1.0;
const LENGTH: f64 = 0.5;
const POLEMASS_LENGTH: f64 = 0.1 * 0.5;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
/// 12 degrees in radians, `12 * 2 * pi / 360`.
const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_THRESHOLD: f64 = 2.4;

/// Gymnasium's `kinematics_integrator` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CartPoleIntegrator {
    /// `"euler"` (the default): positions advance with the old velocities.
    #[default]
    Euler,
    /// Any other value: velocities first, then positions with the new ones.
    SemiImplicitEuler,
}

/// CartPole physics. State `[x, x_dot, theta, theta_dot]`.
#[derive(Debug, Clone, Default)]
pub struct CartPole {
    state: [f64; 4],
    /// Integrator (default explicit Euler).
    pub integrator: CartPoleIntegrator,
    /// `sutton_barto_reward=True`: 0 per step, -1 on the terminating step.
    pub sutton_barto_reward: bool,
}

impl Dynamics for CartPole {
    const ID: &'static str = "CartPole-v1";
    const STATE_DIM: usize = 4;

    fn observation_space(&self) -> Space {
        let high = [
            X_THRESHOLD * 2.0,
            f64::INFINITY,
            THETA_THRESHOLD * 2.0,
            f64::INFINITY,
        ];
        let low = high.map(|v| -v);
        f32_box(&low, &high)
    }

    fn action_space(&self) -> Space {
        Space::Discrete { n: 2 }
    }

    fn sample_initial(&mut self, rng: &mut Pcg64) {
        for s in &mut self.state {
            *s = rng.uniform(-0.05, 0.05);
        }
    }

    #[inline]
    #[allow(clippy::manual_range_contains)] // Gymnasium's exact tests (false for NaN)
    fn advance(&mut self, action: Action<'_>) -> (f64, bool) {
        let force = if matches!(action, Action::Discrete(1)) {
            FORCE_MAG
        } else {
            -FORCE_MAG
        };
        let [x, x_dot, theta, theta_dot] = self.state;
        let c = theta.cos();
        let s = theta.sin();
        let temp = (force + POLEMASS_LENGTH * (theta_dot * theta_dot) * s) / TOTAL_MASS;
        let thetaacc =
            (GRAVITY * s - c * temp) / (LENGTH * (4.0 / 3.0 - MASSPOLE * (c * c) / TOTAL_MASS));
        let xacc = temp - POLEMASS_LENGTH * thetaacc * c / TOTAL_MASS;
        self.state = match self.integrator {
            CartPoleIntegrator::Euler => [
                x + TAU * x_dot,
                x_dot + TAU * xacc,
                theta + TAU * theta_dot,
                theta_dot + TAU * thetaacc,
            ],
            CartPoleIntegrator::SemiImplicitEuler => {
                let x_dot = x_dot + TAU * xacc;
                let theta_dot = theta_dot + TAU * thetaacc;
                [x + TAU * x_dot, x_dot, theta + TAU * theta_dot, theta_dot]
            }
        };
        let [x, _, theta, _] = self.state;
        let terminated = x < -X_THRESHOLD
            || x > X_THRESHOLD
            || theta < -THETA_THRESHOLD
            || theta > THETA_THRESHOLD;
        let reward = match (self.sutton_barto_reward, terminated) {
            (false, _) => 1.0,
            (true, false) => 0.0,
            (true, true) => -1.0,
        };
        (reward, terminated)
    }

    #[inline]
    fn write_obs(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(self.state) {
            *o = s as f32;
        }
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
