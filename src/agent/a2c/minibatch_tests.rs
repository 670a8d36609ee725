//! A2C's `n_epochs` x `n_minibatches`: XuanCe's count of gradient steps per
//! rollout, and the checks of the two keys.

use super::*;
use crate::agent::Actions;
use crate::buffer::{ActionKind, AdvNorm, StepData};

fn agent(n_epochs: usize, n_minibatches: usize) -> A2c {
    let p = A2cParams {
        rep_arch: vec![8],
        net_arch: vec![8],
        critic_arch: vec![8],
        n_envs: 4,
        n_steps: 25,
        n_epochs,
        n_minibatches,
        ..A2cParams::default()
    };
    let space = Space::Box {
        low: vec![-1.0; 2],
        high: vec![1.0; 2],
    };
    A2c::new(p.check().unwrap(), 3, &space, 11).unwrap()
}

/// A 25-step rollout of 4 copies (100 rows) from the agent's own policy.
fn rollout(a: &mut A2c) -> RolloutBuffer {
    let mut buf = RolloutBuffer::new(25, 4, 3, ActionKind::Continuous { dim: 2 }).unwrap();
    for t in 0..25 {
        let obs: Vec<f32> = (0..12)
            .map(|i| ((i + 5 * t) % 9) as f32 * 0.2 - 0.8)
            .collect();
        let step = a.act_rollout(&obs, 4, 0).unwrap();
        let Actions::Continuous(actions) = &step.actions else {
            panic!("continuous head")
        };
        let rewards: Vec<f32> = (0..4).map(|e| (t * e % 5) as f32 * 0.1).collect();
        let data = StepData {
            obs: &obs,
            rewards: &rewards,
            terminated: &[false; 4],
            truncated: &[false; 4],
            values: &step.values,
            log_probs: &step.log_probs,
            final_values: &[0.0; 4],
        };
        buf.add(&data, actions).unwrap();
    }
    buf.compute_gae(&[0.0; 4], 0.99, 0.95, AdvNorm::Buffer)
        .unwrap();
    buf
}

#[test]
fn gradient_steps_per_rollout_are_xuances_epochs_times_minibatches() {
    // 100 rows in minibatches of 100 / n: XuanCe's `range(0, 100, 100 // n)`.
    for (epochs, minibatches, steps) in [(1, 1, 1), (1, 4, 4), (1, 8, 9), (5, 8, 45), (2, 3, 8)] {
        let mut a = agent(epochs, minibatches);
        let buf = rollout(&mut a);
        a.update(&buf, 0).unwrap();
        assert_eq!(
            a.opt.state().step,
            steps,
            "{epochs} epochs of {minibatches} minibatches"
        );
    }
}

#[test]
fn minibatch_counts_are_checked() {
    for (epochs, minibatches) in [(0, 1), (1, 0), (1, 101)] {
        let p = A2cParams {
            n_envs: 4,
            n_steps: 25,
            n_epochs: epochs,
            n_minibatches: minibatches,
            ..A2cParams::default()
        };
        let err = p.check().expect_err("refused").to_string();
        let key = if epochs == 0 {
            "n_epochs"
        } else {
            "n_minibatches"
        };
        assert!(err.contains(key), "{err}");
    }
}
