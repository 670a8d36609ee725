//! The physics-independent rules of the MuJoCo tasks (Gymnasium 1.4.0
//! `*_v5.py`): health / termination tests and the forward velocity, written
//! once over `qpos` / `qvel` slices and used by both the MuJoCo tasks
//! (`<Name>-v5`, [`super`]) and the rapier3d stand-ins (`<Name>-rapier`,
//! [`tasks::rapier`](crate::env::tasks::rapier)). The health ranges are here
//! too (`rules::hopper::HEALTHY_Z`, ...); the weights and noise scales are in
//! [`super::gymnasium`].

/// The health and termination constants of `ant` (Gymnasium v5 defaults).
pub mod ant {
    /// `healthy_z_range=(0.2, 1.0)`.
    pub const HEALTHY_Z: (f64, f64) = (0.2, 1.0);
}

/// The health and termination constants of `hopper` (Gymnasium v5 defaults).
pub mod hopper {
    /// `healthy_state_range=(-100, 100)`.
    pub const HEALTHY_STATE: (f64, f64) = (-100.0, 100.0);
    /// `healthy_z_range=(0.7, inf)`.
    pub const HEALTHY_Z: (f64, f64) = (0.7, f64::INFINITY);
    /// `healthy_angle_range=(-0.2, 0.2)`.
    pub const HEALTHY_ANGLE: (f64, f64) = (-0.2, 0.2);
}

/// The health and termination constants of `humanoid` (Gymnasium v5 defaults).
pub mod humanoid {
    /// `healthy_z_range=(1.0, 2.0)`.
    pub const HEALTHY_Z: (f64, f64) = (1.0, 2.0);
}

/// The health and termination constants of `inverted_pendulum` (Gymnasium v5 defaults).
pub mod inverted_pendulum {
    /// Termination band on the pole angle (`np.abs(observation[1]) > 0.2`).
    pub const MAX_ANGLE: f64 = 0.2;
}

/// The health and termination constants of `walker2d` (Gymnasium v5 defaults).
pub mod walker2d {
    /// `healthy_z_range=(0.8, 2.0)`.
    pub const HEALTHY_Z: (f64, f64) = (0.8, 2.0);
    /// `healthy_angle_range=(-1, 1)`.
    pub const HEALTHY_ANGLE: (f64, f64) = (-1.0, 1.0);
}

/// Gymnasium's `set_state(qpos, qvel)` argument checks on a `[qpos, qvel]`
/// vector: its length is `nq + nv` and every value is finite; returns the
/// two halves.
pub fn split_state<'a>(
    env: &str,
    state: &'a [f64],
    nq: usize,
    nv: usize,
) -> Result<(&'a [f64], &'a [f64]), crate::env::EnvError> {
    use crate::env::EnvError;
    if state.len() != nq + nv {
        return Err(EnvError::InvalidState {
            env: env.to_string(),
            reason: format!("length {}, expected nq + nv = {}", state.len(), nq + nv),
        });
    }
    if let Some(i) = state.iter().position(|x| !x.is_finite()) {
        return Err(EnvError::InvalidState {
            env: env.to_string(),
            reason: format!("state[{i}] is not finite"),
        });
    }
    Ok(state.split_at(nq))
}

/// `(x_after - x_before) / dt`, Gymnasium's `x_velocity`.
#[must_use]
pub fn velocity(before: f64, after: f64, dt: f64) -> f64 {
    (after - before) / dt
}

/// `hopper_v5.py::is_healthy`: `state_vector()[2:]` within
/// `healthy_state_range`, z within `healthy_z_range`, the torso angle within
/// `healthy_angle_range` (all open intervals).
#[must_use]
pub fn hopper_healthy(qpos: &[f64], qvel: &[f64]) -> bool {
    let (lo, hi) = hopper::HEALTHY_STATE;
    let (z, angle) = (qpos[1], qpos[2]);
    let state_ok = qpos[2..].iter().chain(qvel).all(|s| lo < *s && *s < hi);
    state_ok
        && hopper::HEALTHY_Z.0 < z
        && z < hopper::HEALTHY_Z.1
        && hopper::HEALTHY_ANGLE.0 < angle
        && angle < hopper::HEALTHY_ANGLE.1
}

/// `walker2d_v5.py::is_healthy`: z and the torso angle within their ranges.
#[must_use]
pub fn walker_healthy(qpos: &[f64]) -> bool {
    let (z, angle) = (qpos[1], qpos[2]);
    walker2d::HEALTHY_Z.0 < z
        && z < walker2d::HEALTHY_Z.1
        && walker2d::HEALTHY_ANGLE.0 < angle
        && angle < walker2d::HEALTHY_ANGLE.1
}

/// `ant_v5.py::is_healthy`: the state is finite and `min_z <= z <= max_z`.
#[must_use]
pub fn ant_healthy(qpos: &[f64], qvel: &[f64]) -> bool {
    let finite = qpos.iter().chain(qvel).all(|x| x.is_finite());
    finite && ant::HEALTHY_Z.0 <= qpos[2] && qpos[2] <= ant::HEALTHY_Z.1
}

/// `humanoid_v5.py::is_healthy`: `min_z < qpos[2] < max_z`.
#[must_use]
pub fn humanoid_healthy(qpos: &[f64]) -> bool {
    humanoid::HEALTHY_Z.0 < qpos[2] && qpos[2] < humanoid::HEALTHY_Z.1
}

/// `inverted_pendulum_v5.py::step`: terminated when the observation
/// `[qpos, qvel]` is not finite or `|qpos[1]| > 0.2`.
#[must_use]
pub fn pendulum_terminated(qpos: &[f64], qvel: &[f64]) -> bool {
    let finite = qpos.iter().chain(qvel).all(|x| x.is_finite());
    !finite || qpos[1].abs() > inverted_pendulum::MAX_ANGLE
}

/// `inverted_double_pendulum_v5.py::step`: terminated when the tip height
/// `y <= 1`.
#[must_use]
pub fn double_pendulum_terminated(tip_y: f64) -> bool {
    tip_y <= 1.0
}

/// An observation element: float32 for the rapier tasks, float64 for the
/// v5 tasks (cast to float32 afterwards, which gives the same values).
pub trait ObsValue: Copy {
    /// The element for a float64 quantity.
    fn from_f64(x: f64) -> Self;
}

impl ObsValue for f32 {
    fn from_f64(x: f64) -> Self {
        x as f32
    }
}

impl ObsValue for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
}

/// The `_get_obs` head of the locomotion tasks: `qpos[skip:]` (the root
/// position coordinates excluded), then `qvel`, clipped to `[-c, c]` when
/// `clip_qvel` is `Some(c)` (Hopper, Walker2d). Returns the next index.
pub fn state_obs<T: ObsValue>(
    qpos: &[f64],
    qvel: &[f64],
    skip: usize,
    clip_qvel: Option<f64>,
    obs: &mut [T],
) -> usize {
    let mut k = 0;
    for x in &qpos[skip..] {
        obs[k] = T::from_f64(*x);
        k += 1;
    }
    for x in qvel {
        let v = clip_qvel.map_or(*x, |c| x.clamp(-c, c));
        obs[k] = T::from_f64(v);
        k += 1;
    }
    k
}
