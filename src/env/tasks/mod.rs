//! The task families, each in its folder, built on [`core`](crate::env::core).
//!
//! - [`classic`]: CartPole-v1, Acrobot-v1, MountainCar-v0,
//!   MountainCarContinuous-v0 and Pendulum-v1 in Rust, bit for bit with
//!   Gymnasium.
//! - [`mujoco`]: the paper's MuJoCo tasks, `<Name>-v5` on the MuJoCo library
//!   ([`backends::mujoco`](crate::env::backends::mujoco)), bit for bit with
//!   Gymnasium; with the rules and Gymnasium task arguments the rapier3d
//!   stand-ins share.
//! - [`car_racing`]: CarRacing-v3 on Box2D 2.3.1 (`CarRacing-box2d`, the
//!   `box2d` feature).
//! - [`box2d`]: LunarLander and BipedalWalker on rapier2d (`*-rapier`).
//! - [`rapier`]: the `<Name>-rapier` stand-ins for the MuJoCo tasks on
//!   rapier3d, which need no set-up; their returns are comparable only within
//!   this suite.
//!
//! The paper's Box2D, MetaDrive and Atari environments run in Gymnasium
//! itself, through the bridge ([`backends::gym`](crate::env::backends::gym)).

pub mod box2d;
pub mod car_racing;
pub mod classic;
pub mod mujoco;
pub mod rapier;
