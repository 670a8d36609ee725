//! Reacher-v5 and Pusher-v5 (Gymnasium 1.4.0 `reacher_v5.py`,
//! `pusher_v5.py`, default arguments), on MuJoCo.

use super::numpy::{norm, sum_sq_f32};
use super::{body, put, Info, StepContext, V5Task};
use crate::env::backends::mujoco::{Model, Sim};
use crate::env::{EnvError, Pcg64};

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `Reacher-v5`: the goal is drawn uniformly in the disc of radius 0.2.
#[derive(Debug, Clone, Default)]
pub struct Reacher {
    fingertip: usize,
    target: usize,
    goal: [f64; 2],
}

impl Reacher {
    /// The goal of the current episode.
    #[must_use]
    pub fn goal(&self) -> [f64; 2] {
        self.goal
    }

    fn vec(&self, sim: &Sim) -> [f64; 3] {
        sub(sim.body_xpos(self.fingertip), sim.body_xpos(self.target))
    }
}

impl V5Task for Reacher {
    const ID: &'static str = "Reacher-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/reacher.xml");
    const FRAME_SKIP: usize = super::gymnasium::reacher::FRAME_SKIP;
    const OBS_DIM: usize = 10;
    const MAX_EPISODE_STEPS: usize = 50;
    const REWARD_THRESHOLD: Option<f64> = Some(-3.75);

    fn bind(&mut self, model: &Model) -> Result<(), EnvError> {
        self.fingertip = body(model, Self::ID, "fingertip")?;
        self.target = body(model, Self::ID, "target")?;
        Ok(())
    }

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        for v in qpos.iter_mut() {
            *v += rng.uniform(-0.1, 0.1);
        }
        loop {
            self.goal = [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)];
            if norm(&self.goal) < 0.2 {
                break;
            }
        }
        let nq = qpos.len();
        qpos[nq - 2..].copy_from_slice(&self.goal);
        for v in qvel.iter_mut() {
            *v += rng.uniform(-0.005, 0.005);
        }
        let nv = qvel.len();
        qvel[nv - 2..].fill(0.0);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        let q = sim.qpos();
        let mut k = put(obs, 0, q[..2].iter().map(|x| x.cos()));
        k = put(obs, k, q[..2].iter().map(|x| x.sin()));
        k = put(obs, k, q[2..].iter().copied());
        k = put(obs, k, sim.qvel()[..2].iter().copied());
        let d = self.vec(sim);
        put(obs, k, [d[0], d[1]]);
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let dist = -norm(&self.vec(ctx.sim)) * 1.0;
        let ctrl = -sum_sq_f32(ctx.action) * 1.0;
        info.set("reward_dist", dist);
        info.set("reward_ctrl", f64::from(ctrl));
        (dist + f64::from(ctrl), false)
    }
}

/// `Pusher-v5` (`pusher_v5.xml`): the cylinder starts uniformly in
/// `[-0.3, 0] x [-0.2, 0.2]` at least 0.17 from the goal at the origin.
#[derive(Debug, Clone, Default)]
pub struct Pusher {
    tips_arm: usize,
    object: usize,
    goal: usize,
}

/// `reward_near_weight=0.5`, `reward_dist_weight=1`, `reward_control_weight=0.1`.
use super::gymnasium::pusher::{CTRL_WEIGHT, DIST_WEIGHT, NEAR_WEIGHT};

impl V5Task for Pusher {
    const ID: &'static str = "Pusher-v5";
    const XML: &'static str = include_str!("../../../../assets/mujoco/pusher_v5.xml");
    const FRAME_SKIP: usize = super::gymnasium::pusher::FRAME_SKIP;
    const OBS_DIM: usize = 23;
    const MAX_EPISODE_STEPS: usize = 100;
    const REWARD_THRESHOLD: Option<f64> = Some(0.0);

    fn bind(&mut self, model: &Model) -> Result<(), EnvError> {
        self.tips_arm = body(model, Self::ID, "tips_arm")?;
        self.object = body(model, Self::ID, "object")?;
        self.goal = body(model, Self::ID, "goal")?;
        Ok(())
    }

    fn reset_model(&mut self, rng: &mut Pcg64, qpos: &mut [f64], qvel: &mut [f64]) {
        let cylinder = loop {
            let c = [rng.uniform(-0.3, 0.0), rng.uniform(-0.2, 0.2)];
            if norm(&[c[0] - 0.0, c[1] - 0.0]) > 0.17 {
                break c;
            }
        };
        let nq = qpos.len();
        qpos[nq - 4..nq - 2].copy_from_slice(&cylinder);
        qpos[nq - 2..].fill(0.0);
        for v in qvel.iter_mut() {
            *v += rng.uniform(-0.005, 0.005);
        }
        let nv = qvel.len();
        qvel[nv - 4..].fill(0.0);
    }

    fn write_obs(&self, sim: &Sim, obs: &mut [f64]) {
        let mut k = put(obs, 0, sim.qpos()[..7].iter().copied());
        k = put(obs, k, sim.qvel()[..7].iter().copied());
        k = put(obs, k, sim.body_xpos(self.tips_arm));
        k = put(obs, k, sim.body_xpos(self.object));
        put(obs, k, sim.body_xpos(self.goal));
    }

    fn after_step(&mut self, ctx: &StepContext<'_>, info: &mut Info) -> (f64, bool) {
        let s = ctx.sim;
        let v1 = sub(s.body_xpos(self.object), s.body_xpos(self.tips_arm));
        let v2 = sub(s.body_xpos(self.object), s.body_xpos(self.goal));
        let near = -norm(&v1) * NEAR_WEIGHT;
        let dist = -norm(&v2) * DIST_WEIGHT;
        let ctrl = -sum_sq_f32(ctx.action) * CTRL_WEIGHT as f32;
        info.set("reward_dist", dist);
        info.set("reward_ctrl", f64::from(ctrl));
        info.set("reward_near", near);
        ((dist + f64::from(ctrl)) + near, false)
    }
}
