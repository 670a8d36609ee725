//! Humanoid-v5 and HumanoidStandup-v5 (Gymnasium 1.4.0 `humanoid_v5.py`,
//! `humanoidstandup_v5.py`, default arguments), on MuJoCo.
//!
//! Observation (348): `qpos[2:]`, `qvel`, `cinert[1:]`, `cvel[1:]`,
//! `qfrc_actuator[6:]`, `cfrc_ext[1:]`. The control cost squares `data.ctrl`
//! (float64, the action as passed), the contact / impact cost is
//! `min(w * sum(cfrc_ext^2), 10)`; Humanoid's forward velocity is that of
//! `mass_center` (`body_mass`-weighted `xipos`).

use super::gymnasium::humanoid;
use super::numpy::{pairwise_sum, sum_sq_f64_with};
use super::rules;
use super::{put, Info, StepContext, V5Task};
use crate::env::backends::mujoco::Sim;
use crate::env::Pcg64;

fn add_uniform(rng: &mut Pcg64, x: &mut [f64], scale: f64) {
    for v in x {
        *v += rng.uniform(-scale, scale);
    }
}

fn humanoid_obs(sim: &Sim, obs: &mut [f64]) {
    let mut k = put(obs, 0, sim.qpos()[2..].iter().copied());
    k = put(obs, k, sim.qvel().iter().copied());
    k = put(obs, k, sim.cinert()[10..].iter().copied());
    k = put(obs, k, sim.cvel()[6..].iter().copied());
    k = put(obs, k, sim.qfrc_actuator()[6..].iter().copied());
    put(obs, k, sim.cfrc_ext()[6..].iter().copied());
}

/// `mass_center(model, data)[0:2]`: `np.sum(mass * xipos, axis=0) / np.sum(mass)`.
fn mass_center(sim: &Sim) -> [f64; 2] {
    let mass = sim.model().body_mass();
    let xipos = sim.xipos();
    let (mut x, mut y) = (0.0, 0.0);
    for (m, p) in mass.iter().zip(xipos.chunks_exact(3)) {
        x += m * p[0];
        y += m * p[1];
    }
    let total = pairwise_sum(mass);
    [x / total, y / total]
}

fn tendons(sim: &Sim, info: &mut Info) {
    info.push("tendon_length", sim.ten_length());
    info.push("tendon_velocity", sim.ten_velocity());
}

/// `Humanoid-v5`.
#[derive(Debug, Clone, Default)]
pub struct Humanoid {
    xy_before: [f64; 2],
}

impl V5Task for Humanoid {
    const ID: &'static str = "Humanoid-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/humanoid.xml");
    const FRAME_SKIP: usize = humanoid::FRAME_SKIP;
    const OBS_DIM: usize = 348;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = None;

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, humanoid::RESET_NOISE);
        add_uniform(rng, qvel, humanoid::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        humanoid_obs(sim, obs);
    }

    fn before_step(&mut self, sim: &Sim) {
        self.xy_before = mass_center(sim);
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let sim = ctx.sim;
        let q = sim.qpos();
        let after = mass_center(sim);
        let vx = rules::velocity(self.xy_before[0], after[0], ctx.dt);
        let vy = rules::velocity(self.xy_before[1], after[1], ctx.dt);
        let forward = humanoid::FORWARD_WEIGHT * vx;
        let healthy = rules::humanoid_healthy(q);
        let survive = if healthy {
            humanoid::HEALTHY_REWARD
        } else {
            0.0
        };
        let ctrl = humanoid::CTRL_COST_WEIGHT * sum_sq_f64_with(sim.ctrl(), |x| x);
        let contact = (humanoid::CONTACT_COST_WEIGHT * sum_sq_f64_with(sim.cfrc_ext(), |x| x))
            .min(humanoid::CONTACT_COST_MAX);
        let reward = (forward + survive) - (ctrl + contact);
        info.set("x_position", q[0]);
        info.set("y_position", q[1]);
        tendons(sim, info);
        info.set("distance_from_origin", super::numpy::norm(&q[..2]));
        info.set("x_velocity", vx);
        info.set("y_velocity", vy);
        info.set("reward_survive", survive);
        info.set("reward_forward", forward);
        info.set("reward_ctrl", -ctrl);
        info.set("reward_contact", -contact);
        (reward, !healthy)
    }
}

/// `HumanoidStandup-v5`.
#[derive(Debug, Clone, Default)]
pub struct HumanoidStandup;

impl V5Task for HumanoidStandup {
    const ID: &'static str = "HumanoidStandup-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/humanoidstandup.xml");
    const FRAME_SKIP: usize = humanoid::FRAME_SKIP;
    const OBS_DIM: usize = 348;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = None;

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, humanoid::RESET_NOISE);
        add_uniform(rng, qvel, humanoid::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        humanoid_obs(sim, obs);
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let sim = ctx.sim;
        let q = sim.qpos();
        let uph = (q[2] - 0.0) / sim.model().timestep();
        let ctrl = humanoid::CTRL_COST_WEIGHT * sum_sq_f64_with(sim.ctrl(), |x| x);
        let impact = (humanoid::STANDUP_IMPACT_WEIGHT * sum_sq_f64_with(sim.cfrc_ext(), |x| x))
            .min(humanoid::CONTACT_COST_MAX);
        let reward = uph - ctrl - impact + 1.0;
        info.set("x_position", q[0]);
        info.set("y_position", q[1]);
        info.set("z_distance_from_origin", q[2] - ctx.init_qpos[2]);
        tendons(sim, info);
        info.set("reward_linup", uph);
        info.set("reward_quadctrl", -ctrl);
        info.set("reward_impact", -impact);
        (reward, false)
    }
}
