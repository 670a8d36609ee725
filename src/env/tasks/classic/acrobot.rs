//! Acrobot-v1, mirroring Gymnasium 1.4.0 `envs/classic_control/acrobot.py`
//! (docs/environments.md §5): one RK4 step of 0.2 s, "book" dynamics, angles
//! wrapped into [-pi, pi], float32-rounded initial state.

use super::{f32_box, pow2, Dynamics};
use crate::env::{Action, Pcg64, Space};
use std::f64::consts::PI;

const DT: f64 = 0.2;
const MAX_VEL_1: f64 = 4.0 * PI;
const MAX_VEL_2: f64 = 9.0 * PI;
const AVAIL_TORQUE: [f64; 3] = [-1.0, 0.0, 1.0];

/// Gymnasium's `book_or_nips` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AcrobotDynamics {
    /// Sutton & Barto's book equations (the default).
    #[default]
    Book,
    /// The NIPS paper's equations (no centripetal term in the 2nd joint).
    Nips,
}

/// Acrobot physics. State `[theta1, theta2, dtheta1, dtheta2]`.
#[derive(Debug, Clone, Default)]
pub struct Acrobot {
    state: [f64; 4],
    /// Which equations of motion (default: book).
    pub equations: AcrobotDynamics,
}

impl Acrobot {
    /// `_dsdt` for `m1 = m2 = l1 = 1, lc1 = lc2 = 0.5, I1 = I2 = 1, g = 9.8`,
    /// with Gymnasium's products folded exactly as Python evaluates them.
    #[inline]
    fn dsdt(&self, s: [f64; 4], a: f64) -> [f64; 4] {
        let [theta1, theta2, dtheta1, dtheta2] = s;
        let cos_t2 = theta2.cos();
        let sin_t2 = theta2.sin();
        let d1 = 0.25 + (1.25 + cos_t2) + 1.0 + 1.0;
        let d2 = (0.25 + 0.5 * cos_t2) + 1.0;
        let phi2 = 4.9 * (theta1 + theta2 - PI / 2.0).cos();
        let phi1 = -0.5 * pow2(dtheta2) * sin_t2 - dtheta2 * dtheta1 * sin_t2
            + 1.5 * 9.8 * (theta1 - PI / 2.0).cos()
            + phi2;
        let numerator = match self.equations {
            AcrobotDynamics::Book => a + d2 / d1 * phi1 - 0.5 * pow2(dtheta1) * sin_t2 - phi2,
            AcrobotDynamics::Nips => a + d2 / d1 * phi1 - phi2,
        };
        let ddtheta2 = numerator / (1.25 - pow2(d2) / d1);
        let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        [dtheta1, dtheta2, ddtheta1, ddtheta2]
    }
}

fn add_scaled(y: [f64; 4], h: f64, k: [f64; 4]) -> [f64; 4] {
    [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
    ]
}

/// `wrap(x, -pi, pi)`: shifts by 2 pi until inside.
fn wrap(mut x: f64) -> f64 {
    let diff = PI - (-PI);
    while x > PI {
        x -= diff;
    }
    while x < -PI {
        x += diff;
    }
    x
}

/// `bound(x, m, M) = min(max(x, m), M)`.
fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    let x = if m > x { m } else { x };
    if big_m < x {
        big_m
    } else {
        x
    }
}

impl Dynamics for Acrobot {
    const ID: &'static str = "Acrobot-v1";
    const STATE_DIM: usize = 4;

    fn observation_space(&self) -> Space {
        let high = [1.0, 1.0, 1.0, 1.0, MAX_VEL_1, MAX_VEL_2];
        let low = high.map(|v| -v);
        f32_box(&low, &high)
    }

    fn action_space(&self) -> Space {
        Space::Discrete { n: 3 }
    }

    fn sample_initial(&mut self, rng: &mut Pcg64) {
        // `uniform(-0.1, 0.1, size=4).astype(np.float32)`
        for s in &mut self.state {
            *s = rng.uniform(-0.1, 0.1) as f32 as f64;
        }
    }

    #[inline]
    fn advance(&mut self, action: Action<'_>) -> (f64, bool) {
        let a = match action {
            Action::Discrete(i) => AVAIL_TORQUE[i.min(2)],
            Action::Continuous(_) => 0.0,
        };
        // rk4(_dsdt, s_augmented, [0, dt]); the torque component has zero
        // derivative, so it stays `a` in every stage.
        let y0 = self.state;
        let h = DT - 0.0;
        let h2 = h / 2.0;
        let k1 = self.dsdt(y0, a);
        let k2 = self.dsdt(add_scaled(y0, h2, k1), a);
        let k3 = self.dsdt(add_scaled(y0, h2, k2), a);
        let k4 = self.dsdt(add_scaled(y0, h, k3), a);
        let c = h / 6.0;
        let mut y1 = [0.0; 4];
        for i in 0..4 {
            y1[i] = y0[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.state = [
            wrap(y1[0]),
            wrap(y1[1]),
            bound(y1[2], -MAX_VEL_1, MAX_VEL_1),
            bound(y1[3], -MAX_VEL_2, MAX_VEL_2),
        ];
        let s = self.state;
        let terminated = -s[0].cos() - (s[1] + s[0]).cos() > 1.0;
        (if terminated { 0.0 } else { -1.0 }, terminated)
    }

    #[inline]
    fn write_obs(&self, obs: &mut [f32]) {
        let s = self.state;
        obs[0] = s[0].cos() as f32;
        obs[1] = s[0].sin() as f32;
        obs[2] = s[1].cos() as f32;
        obs[3] = s[1].sin() as f32;
        obs[4] = s[2] as f32;
        obs[5] = s[3] as f32;
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
