//! Gymnasium 1.4.0's MuJoCo v5 task arguments: the defaults of each
//! `*_v5.py` `__init__` (frame skip, reward weights, reset noise), by task.
//! The `*-v5` tasks of this module use them, and so do the rapier3d
//! stand-ins ([`tasks::rapier`](crate::env::tasks::rapier)), whose files keep
//! only what their rapier models add (the XML's timestep, densities, ...).
//! The health and termination ranges are in [`super::rules`].

/// `inverted_pendulum_v5.py`.
pub mod inverted_pendulum {
    /// `inverted_pendulum_v5.py`: `frame_skip=2`.
    pub const FRAME_SKIP: usize = 2;
    /// `reset_noise_scale=0.01`.
    pub const RESET_NOISE: f64 = 0.01;
}

/// `inverted_double_pendulum_v5.py`.
pub mod inverted_double_pendulum {
    /// `frame_skip=5`.
    pub const FRAME_SKIP: usize = 5;
    /// `reset_noise_scale=0.1`.
    pub const RESET_NOISE: f64 = 0.1;
    /// `healthy_reward=10.0`.
    pub const HEALTHY_REWARD: f64 = 10.0;
}

/// `reacher_v5.py`.
pub mod reacher {
    /// `frame_skip=2`.
    pub const FRAME_SKIP: usize = 2;
}

/// `pusher_v5.py`.
pub mod pusher {
    /// `frame_skip=5`.
    pub const FRAME_SKIP: usize = 5;
    /// `reward_near_weight=0.5`.
    pub const NEAR_WEIGHT: f64 = 0.5;
    /// `reward_dist_weight=1`.
    pub const DIST_WEIGHT: f64 = 1.0;
    /// `reward_control_weight=0.1`.
    pub const CTRL_WEIGHT: f64 = 0.1;
}

/// `swimmer_v5.py`.
pub mod swimmer {
    /// `frame_skip=4`.
    pub const FRAME_SKIP: usize = 4;
    /// `ctrl_cost_weight=1e-4`.
    pub const CTRL_COST_WEIGHT: f64 = 1e-4;
    /// `reset_noise_scale=0.1`.
    pub const RESET_NOISE: f64 = 0.1;
}

/// `hopper_v5.py`.
pub mod hopper {
    /// `frame_skip=4`.
    pub const FRAME_SKIP: usize = 4;
    /// `ctrl_cost_weight=1e-3`.
    pub const CTRL_COST_WEIGHT: f64 = 1e-3;
    /// `healthy_reward=1.0`.
    pub const HEALTHY_REWARD: f64 = 1.0;
    /// `reset_noise_scale=5e-3`.
    pub const RESET_NOISE: f64 = 5e-3;
}

/// `half_cheetah_v5.py`.
pub mod half_cheetah {
    /// `frame_skip=5`.
    pub const FRAME_SKIP: usize = 5;
    /// `ctrl_cost_weight=0.1`.
    pub const CTRL_COST_WEIGHT: f64 = 0.1;
    /// `reset_noise_scale=0.1`.
    pub const RESET_NOISE: f64 = 0.1;
}

/// `walker2d_v5.py`.
pub mod walker2d {
    /// `frame_skip=4`.
    pub const FRAME_SKIP: usize = 4;
    /// `ctrl_cost_weight=1e-3`.
    pub const CTRL_COST_WEIGHT: f64 = 1e-3;
    /// `healthy_reward=1.0`.
    pub const HEALTHY_REWARD: f64 = 1.0;
    /// `reset_noise_scale=5e-3`.
    pub const RESET_NOISE: f64 = 5e-3;
}

/// `ant_v5.py`.
pub mod ant {
    /// `frame_skip=5`.
    pub const FRAME_SKIP: usize = 5;
    /// `ctrl_cost_weight=0.5`.
    pub const CTRL_COST_WEIGHT: f64 = 0.5;
    /// `contact_cost_weight=5e-4`.
    pub const CONTACT_COST_WEIGHT: f64 = 5e-4;
    /// `healthy_reward=1.0`.
    pub const HEALTHY_REWARD: f64 = 1.0;
    /// `contact_force_range=(-1.0, 1.0)`.
    pub const CONTACT_FORCE_RANGE: (f64, f64) = (-1.0, 1.0);
    /// `reset_noise_scale=0.1`.
    pub const RESET_NOISE: f64 = 0.1;
}

/// `humanoid_v5.py`; `humanoidstandup_v5.py` has the same frame skip, control
/// weight, cost cap and reset noise, and its own impact weight.
pub mod humanoid {
    /// `frame_skip=5`.
    pub const FRAME_SKIP: usize = 5;
    /// `forward_reward_weight=1.25`.
    pub const FORWARD_WEIGHT: f64 = 1.25;
    /// `ctrl_cost_weight=0.1`.
    pub const CTRL_COST_WEIGHT: f64 = 0.1;
    /// `contact_cost_weight=5e-7`.
    pub const CONTACT_COST_WEIGHT: f64 = 5e-7;
    /// `contact_cost_range=(-inf, 10)`.
    pub const CONTACT_COST_MAX: f64 = 10.0;
    /// `healthy_reward=5.0`.
    pub const HEALTHY_REWARD: f64 = 5.0;
    /// `reset_noise_scale=1e-2`.
    pub const RESET_NOISE: f64 = 1e-2;
    /// `uph_cost_weight=1`, `ctrl_cost_weight=0.1`, `impact_cost_weight=0.5e-6`,
    /// `impact_cost_range=(-inf, 10)`.
    pub const STANDUP_IMPACT_WEIGHT: f64 = 0.5e-6;
}
