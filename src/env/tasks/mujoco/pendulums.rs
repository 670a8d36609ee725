//! InvertedPendulum-v5 and InvertedDoublePendulum-v5 (Gymnasium 1.4.0
//! `inverted_pendulum_v5.py`, `inverted_double_pendulum_v5.py`, default
//! arguments), on MuJoCo.

use super::gymnasium::{inverted_double_pendulum as idp, inverted_pendulum as ip};
use super::numpy::clip;
use super::rules;
use super::{put, Info, StepContext, V5Task};
use crate::env::backends::mujoco::Sim;
use crate::env::{standard_normal, Pcg64};

/// `InvertedPendulum-v5`: observation `[qpos, qvel]`, reward 1 while alive.
#[derive(Debug, Clone, Default)]
pub struct InvertedPendulum;

impl V5Task for InvertedPendulum {
    const ID: &'static str = "InvertedPendulum-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/inverted_pendulum.xml");
    const FRAME_SKIP: usize = ip::FRAME_SKIP;
    const OBS_DIM: usize = 4;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(950.0);

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        for v in qpos.iter_mut().chain(qvel.iter_mut()) {
            *v += rng.uniform(-ip::RESET_NOISE, ip::RESET_NOISE);
        }
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        let k = put(obs, 0, sim.qpos().iter().copied());
        put(obs, k, sim.qvel().iter().copied());
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let terminated = rules::pendulum_terminated(ctx.sim.qpos(), ctx.sim.qvel());
        let reward = if terminated { 0.0 } else { 1.0 };
        info.set("reward_survive", reward);
        (reward, terminated)
    }
}

/// `InvertedDoublePendulum-v5`: observation `[qpos[:1], sin(qpos[1:]),
/// cos(qpos[1:]), clip(qvel), clip(qfrc_constraint)[:1]]`.
#[derive(Debug, Clone, Default)]
pub struct InvertedDoublePendulum;

impl V5Task for InvertedDoublePendulum {
    const ID: &'static str = "InvertedDoublePendulum-v5";
    const XML: &'static str =
        include_str!("../../../../assets/mujoco/inverted_double_pendulum.xml");
    const FRAME_SKIP: usize = idp::FRAME_SKIP;
    const OBS_DIM: usize = 9;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(9100.0);

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        for v in qpos.iter_mut() {
            *v += rng.uniform(-idp::RESET_NOISE, idp::RESET_NOISE);
        }
        for v in qvel.iter_mut() {
            *v += standard_normal(rng) * idp::RESET_NOISE;
        }
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        let q = sim.qpos();
        let mut k = put(obs, 0, [q[0]]);
        k = put(obs, k, q[1..].iter().map(|x| x.sin()));
        k = put(obs, k, q[1..].iter().map(|x| x.cos()));
        k = put(obs, k, sim.qvel().iter().map(|x| clip(*x, -10.0, 10.0)));
        put(obs, k, [clip(sim.qfrc_constraint()[0], -10.0, 10.0)]);
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let tip = &ctx.sim.site_xpos()[..3];
        let (x, y) = (tip[0], tip[2]);
        let terminated = rules::double_pendulum_terminated(y);
        let v = ctx.sim.qvel();
        let (v1, v2) = (v[1], v[2]);
        let dist = 0.01 * (x * x) + (y - 2.0) * (y - 2.0);
        let vel = 1e-3 * (v1 * v1) + 5e-3 * (v2 * v2);
        let alive = idp::HEALTHY_REWARD * if terminated { 0.0 } else { 1.0 };
        info.set("reward_survive", alive);
        info.set("distance_penalty", -dist);
        info.set("velocity_penalty", -vel);
        (alive - dist - vel, terminated)
    }
}
