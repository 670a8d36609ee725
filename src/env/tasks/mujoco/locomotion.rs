//! Hopper-v5, Walker2d-v5, HalfCheetah-v5, Swimmer-v5 and Ant-v5 (Gymnasium
//! 1.4.0 `hopper_v5.py`, `walker2d_v5.py`, `half_cheetah_v5.py`,
//! `swimmer_v5.py`, `ant_v5.py`, default arguments), on MuJoCo.
//!
//! Reward arithmetic follows Gymnasium's types: the control cost
//! `w * np.sum(np.square(action))` is float32 (float32 action, NEP 50), the
//! forward and healthy terms float64, `reward = rewards - costs`.

use super::gymnasium::{ant, half_cheetah, hopper, swimmer, walker2d};
use super::numpy::{clip, norm, pairwise_sum, sum_sq_f32};
use super::rules;
use super::{body, put, Info, StepContext, V5Task};
use crate::env::backends::mujoco::{Model, Sim};
use crate::env::{standard_normal, EnvError, Pcg64};

fn add_uniform(rng: &mut Pcg64, x: &mut [f64], scale: f64) {
    for v in x {
        *v += rng.uniform(-scale, scale);
    }
}

fn add_normal(rng: &mut Pcg64, x: &mut [f64], scale: f64) {
    for v in x {
        *v += scale * standard_normal(rng);
    }
}

/// `ctrl_cost_weight * np.sum(np.square(action))` in float32.
fn ctrl_cost(weight: f64, action: &[f32]) -> f32 {
    weight as f32 * sum_sq_f32(action)
}

/// `[qpos[skip:], maybe clip(qvel, -10, 10)]` (the rule the rapier tasks use).
fn planar_obs(sim: &Sim, obs: &mut [f64], skip: usize, clip_qvel: bool) -> usize {
    rules::state_obs(sim.qpos(), sim.qvel(), skip, clip_qvel.then_some(10.0), obs)
}

/// The hopper / walker step: forward + healthy - ctrl.
fn hop_walk(
    ctx: &StepContext<'_>,
    x_before: f64,
    healthy: bool,
    weight: f64,
    info: &mut Info,
) -> (f64, bool) {
    let q = ctx.sim.qpos();
    let x_velocity = rules::velocity(x_before, q[0], ctx.dt);
    let forward = 1.0 * x_velocity;
    let survive = if healthy { 1.0 } else { 0.0 };
    let ctrl = ctrl_cost(weight, ctx.action);
    let reward = (forward + survive) - f64::from(ctrl);
    info.set("x_position", q[0]);
    info.set("z_distance_from_origin", q[1] - ctx.init_qpos[1]);
    info.set("x_velocity", x_velocity);
    info.set("reward_forward", forward);
    info.set("reward_ctrl", f64::from(-ctrl));
    info.set("reward_survive", survive);
    (reward, !healthy)
}

/// `Hopper-v5`.
#[derive(Debug, Clone, Default)]
pub struct Hopper {
    x_before: f64,
}

impl V5Task for Hopper {
    const ID: &'static str = "Hopper-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/hopper.xml");
    const FRAME_SKIP: usize = hopper::FRAME_SKIP;
    const OBS_DIM: usize = 11;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(3800.0);

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, hopper::RESET_NOISE);
        add_uniform(rng, qvel, hopper::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        planar_obs(sim, obs, 1, true);
    }

    fn before_step(&mut self, sim: &Sim) {
        self.x_before = sim.qpos()[0];
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let healthy = rules::hopper_healthy(ctx.sim.qpos(), ctx.sim.qvel());
        hop_walk(ctx, self.x_before, healthy, hopper::CTRL_COST_WEIGHT, info)
    }
}

/// `Walker2d-v5`.
#[derive(Debug, Clone, Default)]
pub struct Walker2d {
    x_before: f64,
}

impl V5Task for Walker2d {
    const ID: &'static str = "Walker2d-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/walker2d_v5.xml");
    const FRAME_SKIP: usize = walker2d::FRAME_SKIP;
    const OBS_DIM: usize = 17;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = None;

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, walker2d::RESET_NOISE);
        add_uniform(rng, qvel, walker2d::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        planar_obs(sim, obs, 1, true);
    }

    fn before_step(&mut self, sim: &Sim) {
        self.x_before = sim.qpos()[0];
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let healthy = rules::walker_healthy(ctx.sim.qpos());
        hop_walk(
            ctx,
            self.x_before,
            healthy,
            walker2d::CTRL_COST_WEIGHT,
            info,
        )
    }
}

/// `HalfCheetah-v5`.
#[derive(Debug, Clone, Default)]
pub struct HalfCheetah {
    x_before: f64,
}

impl V5Task for HalfCheetah {
    const ID: &'static str = "HalfCheetah-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/half_cheetah.xml");
    const FRAME_SKIP: usize = half_cheetah::FRAME_SKIP;
    const OBS_DIM: usize = 17;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(4800.0);

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, half_cheetah::RESET_NOISE);
        add_normal(rng, qvel, half_cheetah::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        planar_obs(sim, obs, 1, false);
    }

    fn before_step(&mut self, sim: &Sim) {
        self.x_before = sim.qpos()[0];
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let q = ctx.sim.qpos();
        let x_velocity = rules::velocity(self.x_before, q[0], ctx.dt);
        let forward = 1.0 * x_velocity;
        let ctrl = ctrl_cost(half_cheetah::CTRL_COST_WEIGHT, ctx.action);
        info.set("x_position", q[0]);
        info.set("x_velocity", x_velocity);
        info.set("reward_forward", forward);
        info.set("reward_ctrl", f64::from(-ctrl));
        (forward - f64::from(ctrl), false)
    }
}

/// `Swimmer-v5`.
#[derive(Debug, Clone, Default)]
pub struct Swimmer {
    xy_before: [f64; 2],
}

impl V5Task for Swimmer {
    const ID: &'static str = "Swimmer-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/swimmer.xml");
    const FRAME_SKIP: usize = swimmer::FRAME_SKIP;
    const OBS_DIM: usize = 8;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(360.0);

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, swimmer::RESET_NOISE);
        add_uniform(rng, qvel, swimmer::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        planar_obs(sim, obs, 2, false);
    }

    fn before_step(&mut self, sim: &Sim) {
        self.xy_before = [sim.qpos()[0], sim.qpos()[1]];
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let q = ctx.sim.qpos();
        let vx = rules::velocity(self.xy_before[0], q[0], ctx.dt);
        let vy = rules::velocity(self.xy_before[1], q[1], ctx.dt);
        let forward = 1.0 * vx;
        let ctrl = ctrl_cost(swimmer::CTRL_COST_WEIGHT, ctx.action);
        info.set("x_position", q[0]);
        info.set("y_position", q[1]);
        info.set("distance_from_origin", norm(&q[..2]));
        info.set("x_velocity", vx);
        info.set("y_velocity", vy);
        info.set("reward_forward", forward);
        info.set("reward_ctrl", f64::from(-ctrl));
        (forward - f64::from(ctrl), false)
    }
}

/// `Ant-v5` (`main_body=1`, cfrc_ext in the observation).
#[derive(Debug, Clone, Default)]
pub struct Ant {
    main_body: usize,
    xy_before: [f64; 2],
    squares: Vec<f64>,
}

impl V5Task for Ant {
    const ID: &'static str = "Ant-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/ant.xml");
    const FRAME_SKIP: usize = ant::FRAME_SKIP;
    const OBS_DIM: usize = 105;
    const MAX_EPISODE_STEPS: usize = 1000;
    const REWARD_THRESHOLD: Option<f64> = Some(6000.0);

    fn bind(&mut self, model: &Model) -> Result<(), EnvError> {
        // `main_body=1` is a body index; check it names the torso
        let torso = body(model, Self::ID, "torso")?;
        self.main_body = 1;
        if torso != self.main_body {
            return Err(EnvError::MujocoModel {
                env: Self::ID.into(),
                reason: format!("body 1 is not the torso (torso is {torso})"),
            });
        }
        Ok(())
    }

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        add_uniform(rng, qpos, ant::RESET_NOISE);
        add_normal(rng, qvel, ant::RESET_NOISE);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        let k = planar_obs(sim, obs, 2, false);
        let (lo, hi) = ant::CONTACT_FORCE_RANGE;
        put(obs, k, sim.cfrc_ext()[6..].iter().map(|x| clip(*x, lo, hi)));
    }

    fn before_step(&mut self, sim: &Sim) {
        let p = sim.body_xpos(self.main_body);
        self.xy_before = [p[0], p[1]];
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let (q, v) = (ctx.sim.qpos(), ctx.sim.qvel());
        let p = ctx.sim.body_xpos(self.main_body);
        let vx = rules::velocity(self.xy_before[0], p[0], ctx.dt);
        let vy = rules::velocity(self.xy_before[1], p[1], ctx.dt);
        let healthy = rules::ant_healthy(q, v);
        let forward = vx * 1.0;
        let survive = if healthy { ant::HEALTHY_REWARD } else { 0.0 };
        let ctrl = ctrl_cost(ant::CTRL_COST_WEIGHT, ctx.action);
        let (lo, hi) = ant::CONTACT_FORCE_RANGE;
        self.squares.clear();
        self.squares.extend(ctx.sim.cfrc_ext().iter().map(|x| {
            let c = clip(*x, lo, hi);
            c * c
        }));
        let contact = ant::CONTACT_COST_WEIGHT * pairwise_sum(&self.squares);
        let reward = (forward + survive) - (f64::from(ctrl) + contact);
        info.set("x_position", q[0]);
        info.set("y_position", q[1]);
        info.set("distance_from_origin", norm(&q[..2]));
        info.set("x_velocity", vx);
        info.set("y_velocity", vy);
        info.set("reward_forward", forward);
        info.set("reward_ctrl", f64::from(-ctrl));
        info.set("reward_contact", -contact);
        info.set("reward_survive", survive);
        (reward, !healthy)
    }
}
