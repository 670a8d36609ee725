//! Bellman operators on a [`FiniteMdp`].
//!
//! - `T Q(s,a) = r(s,a) + gamma sum_s' P(s'|s,a) max_a' Q(s',a')` (greedy);
//! - `T_q Q(s,a) = r(s,a) + gamma sum_s' P(s'|s,a) sum_a' q(a'|s') Q(s',a')`
//!   (the Smoothed Bellman Operator of the appendix), where the distribution
//!   `q(.|s')` is given by a callback that may depend on `Q(s',.)` (softmax,
//!   top-k, HI fusion with a belief) or not (a fixed policy).

use super::{max_abs_diff, FiniteMdp, TabularError};
use crate::fusion::expectation;

/// Given the per-state backup values `v[s']`, writes `r + gamma P v` into `out`.
fn backup(mdp: &FiniteMdp, v: &[f64], out: &mut [f64]) {
    let (ns, na) = (mdp.n_states(), mdp.n_actions());
    for s in 0..ns {
        for a in 0..na {
            let ev: f64 = mdp.transition(s, a).iter().zip(v).map(|(p, x)| p * x).sum();
            out[s * na + a] = mdp.reward(s, a) + mdp.gamma() * ev;
        }
    }
}

/// The greedy Bellman optimality operator.
pub fn bellman_optimality(mdp: &FiniteMdp, q: &[f64], out: &mut [f64]) {
    let na = mdp.n_actions();
    let v: Vec<f64> = q
        .chunks_exact(na)
        .map(|row| row.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
        .collect();
    backup(mdp, &v, out);
}

/// The smoothed operator `T_q`; `dist(s', Q(s',.), out)` writes `q(.|s')`.
pub fn smoothed_bellman<D>(mdp: &FiniteMdp, q: &[f64], mut dist: D, out: &mut [f64])
where
    D: FnMut(usize, &[f64], &mut [f64]),
{
    let na = mdp.n_actions();
    let mut p = vec![0.0; na];
    let v: Vec<f64> = q
        .chunks_exact(na)
        .enumerate()
        .map(|(s, row)| {
            dist(s, row, &mut p);
            expectation(&p, row)
        })
        .collect();
    backup(mdp, &v, out);
}

/// `T_pi` for a fixed policy `policy` (row-major `[S, A]` probabilities).
pub fn policy_bellman(mdp: &FiniteMdp, q: &[f64], policy: &[f64], out: &mut [f64]) {
    let na = mdp.n_actions();
    smoothed_bellman(
        mdp,
        q,
        |s, _, p| p.copy_from_slice(&policy[s * na..(s + 1) * na]),
        out,
    );
}

/// Iterates `op` from `Q = 0` until successive iterates differ by at most
/// `tol` in the max norm; errors after `max_iter` iterations.
pub fn fixed_point<O>(
    mdp: &FiniteMdp,
    mut op: O,
    tol: f64,
    max_iter: usize,
    what: &'static str,
) -> Result<Vec<f64>, TabularError>
where
    O: FnMut(&[f64], &mut [f64]),
{
    let n = mdp.n_states() * mdp.n_actions();
    let (mut q, mut next) = (vec![0.0; n], vec![0.0; n]);
    let mut change = f64::INFINITY;
    for _ in 0..max_iter {
        op(&q, &mut next);
        change = max_abs_diff(&q, &next);
        std::mem::swap(&mut q, &mut next);
        if change <= tol {
            return Ok(q);
        }
    }
    Err(TabularError::NotConverged {
        what,
        iterations: max_iter,
        change,
    })
}

/// `Q*` by value iteration, to `tol` in the max norm of successive iterates
/// (so within `tol * gamma / (1 - gamma)` of the true fixed point).
pub fn value_iteration(mdp: &FiniteMdp, tol: f64) -> Result<Vec<f64>, TabularError> {
    fixed_point(
        mdp,
        |q, o| bellman_optimality(mdp, q, o),
        tol,
        1_000_000,
        "value iteration",
    )
}

/// `Q^pi` of a fixed policy, by iterating `T_pi`.
pub fn policy_evaluation(
    mdp: &FiniteMdp,
    policy: &[f64],
    tol: f64,
) -> Result<Vec<f64>, TabularError> {
    let n = mdp.n_states() * mdp.n_actions();
    if policy.len() != n {
        return Err(TabularError::LengthMismatch {
            what: "policy",
            got: policy.len(),
            expected: n,
        });
    }
    fixed_point(
        mdp,
        |q, o| policy_bellman(mdp, q, policy, o),
        tol,
        1_000_000,
        "policy evaluation",
    )
}

/// The greedy policy of `q` (one-hot on the first argmax of each row).
pub fn greedy_policy(q: &[f64], n_actions: usize) -> Vec<f64> {
    let mut pi = vec![0.0; q.len()];
    for (row, out) in q
        .chunks_exact(n_actions)
        .zip(pi.chunks_exact_mut(n_actions))
    {
        out[crate::fusion::smoothing::argmax(row)] = 1.0;
    }
    pi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One state, two actions with rewards 1 and 0: Q* = (1/(1-g), g/(1-g)).
    #[test]
    fn value_iteration_on_a_bandit_loop() {
        let mdp = FiniteMdp::new(1, 2, 0.9, vec![1.0, 1.0], vec![1.0, 0.0]).unwrap();
        let q = value_iteration(&mdp, 1e-12).unwrap();
        assert!(
            (q[0] - 10.0).abs() < 1e-9 && (q[1] - 9.0).abs() < 1e-9,
            "{q:?}"
        );
        let uniform = policy_evaluation(&mdp, &[0.5, 0.5], 1e-12).unwrap();
        assert!((uniform[0] - 5.5).abs() < 1e-9, "{uniform:?}");
    }

    /// Q^pi on a 3-state MDP satisfies Q = r + gamma P (pi . Q), computed here
    /// directly; the greedy policy is one-hot on the first argmax.
    #[test]
    fn policy_evaluation_solves_its_bellman_equation() {
        let mdp = FiniteMdp::random(3, 2, 0.8, 11).unwrap();
        let pi = vec![0.3, 0.7, 1.0, 0.0, 0.5, 0.5];
        let q = policy_evaluation(&mdp, &pi, 1e-13).unwrap();
        for s in 0..3 {
            for a in 0..2 {
                let next: f64 = (0..3)
                    .map(|s2| {
                        let v: f64 = (0..2).map(|a2| pi[s2 * 2 + a2] * q[s2 * 2 + a2]).sum();
                        mdp.transition(s, a)[s2] * v
                    })
                    .sum();
                let want = mdp.reward(s, a) + 0.8 * next;
                assert!((q[s * 2 + a] - want).abs() < 1e-9, "({s}, {a})");
            }
        }
        assert!(policy_evaluation(&mdp, &pi[..4], 1e-9).is_err());
        assert_eq!(
            greedy_policy(&[1.0, 3.0, 3.0, 2.0, 0.0, 0.0], 2),
            vec![0.0, 1.0, 1.0, 0.0, 1.0, 0.0]
        );
        let e = fixed_point(
            &mdp,
            |q, o| o.iter_mut().zip(q).for_each(|(o, x)| *o = x + 1.0),
            1e-9,
            5,
            "drift",
        )
        .unwrap_err();
        assert!(matches!(
            e,
            TabularError::NotConverged { iterations: 5, .. }
        ));
    }
}
