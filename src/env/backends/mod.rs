//! What runs a simulator this crate does not implement itself.
//!
//! - [`gym`]: the Gymnasium bridge, environments stepped in Python worker
//!   processes (Gymnasium 1.4.0's Box2D, MetaDrive, ALE and any `gym:<id>`);
//!   one [`VecBackend`](crate::env::VecBackend) beside the native vector env.
//! - [`mujoco`]: the MuJoCo 3.17.0 C library, loaded at run time (after
//!   `scripts/setup-mujoco.sh`), that the `*-v5` tasks of
//!   [`tasks::mujoco`](crate::env::tasks::mujoco) step.
//!
//! Both use only [`core`](crate::env::core) (the env interface, errors, the
//! vector env); the registry joins them with the tasks.

pub mod gym;
pub mod mujoco;
