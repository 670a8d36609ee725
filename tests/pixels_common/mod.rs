//! Shared helpers of the pixel-agent tests: an image environment's spec,
//! with no environment behind it.
#![allow(dead_code)]

use hirl::env::{EnvSpec, Physics, Space};

/// The spec of an environment `id` with observations of `shape` (values
/// 0-255) and `n_actions` discrete actions.
pub fn image_spec(id: &str, shape: [usize; 3], n_actions: usize, physics: Physics) -> EnvSpec {
    let dim = shape.iter().product();
    EnvSpec {
        id: id.to_string(),
        observation_space: Space::Box {
            low: vec![0.0; dim],
            high: vec![255.0; dim],
        },
        observation_shape: shape.to_vec(),
        action_space: Space::Discrete { n: n_actions },
        max_episode_steps: Some(1000),
        reward_threshold: None,
        physics,
    }
}
