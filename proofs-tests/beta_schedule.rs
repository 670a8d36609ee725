//! The beta schedule of eq. 2 (`ceof`, paper lines 178-182): "beta_t in
//! [0, 1] is an adaptive parameter monotonic in t, satisfying
//! lim beta_t = beta* with beta* in [0, 1]".
//!
//! The paper also says beta "increases gradually throughout training" (HI-PPO,
//! line 252) and that HI-PPO "exploit[s] conceptual priors early on" (line
//! 410), which needs a decreasing beta. What we implement (docs/method.md
//! §3.3): every schedule is monotone, in the direction from `start` to `end`
//! (increasing when `end > start`, decreasing when `end < start`); the agents'
//! defaults are the authors' increasing ramps. Both directions are tested.

use hirl_core::fusion::BetaSchedule;
use proptest::prelude::*;

fn schedules() -> impl Strategy<Value = BetaSchedule> {
    prop_oneof![
        (0.0..=1.0f64).prop_map(|beta| BetaSchedule::constant(beta).unwrap()),
        (0.0..=1.0f64, 0.0..=1.0f64, 1u64..100_000)
            .prop_map(|(s, e, n)| BetaSchedule::linear(s, e, n).unwrap()),
        (0.0..=1.0f64, 0.0..=1.0f64, 0.1..1e5f64)
            .prop_map(|(s, e, tc)| BetaSchedule::exponential(s, e, tc).unwrap()),
    ]
}

fn ends(s: &BetaSchedule) -> (f64, f64) {
    match *s {
        BetaSchedule::Constant { beta } => (beta, beta),
        BetaSchedule::Linear { start, end, .. } | BetaSchedule::Exponential { start, end, .. } => {
            (start, end)
        }
    }
}

proptest! {
    /// beta_t in [0, 1] at every t; beta_0 = start; monotone from start
    /// towards end (non-decreasing if end >= start, non-increasing otherwise),
    /// never past end; the limit is `limit()` = end = beta*.
    #[test]
    fn claim_beta_schedule_in_unit_interval_monotone_with_limit(
        s in schedules(),
        mut ts in proptest::collection::vec(0u64..10_000_000, 1..40),
    ) {
        let (start, end) = ends(&s);
        prop_assert_eq!(s.limit(), end);
        prop_assert!((s.value(0) - start).abs() < 1e-12);
        ts.sort_unstable();
        let up = end >= start;
        let mut last = s.value(0);
        for &t in &ts {
            let b = s.value(t);
            prop_assert!((0.0..=1.0).contains(&b), "beta_{} = {}", t, b);
            if up {
                prop_assert!(b >= last - 1e-15 && b <= end + 1e-12, "beta_{} = {} after {} (up to {})", t, b, last, end);
            } else {
                prop_assert!(b <= last + 1e-15 && b >= end - 1e-12, "beta_{} = {} after {} (down to {})", t, b, last, end);
            }
            last = b;
        }
        // The limit: far out every schedule is at beta* (to 1e-9).
        prop_assert!((s.value(u64::MAX / 2) - end).abs() < 1e-9, "{}", s.value(u64::MAX / 2));
        prop_assert_eq!(s.is_zero(), start == 0.0 && end == 0.0);
    }

    /// The formulas of docs/method.md §3.3: linear `start + (end - start)
    /// min(t / steps, 1)`, exponential `end + (start - end) exp(-t / timescale)`.
    #[test]
    fn claim_beta_schedule_formulas(
        start in 0.0..=1.0f64,
        end in 0.0..=1.0f64,
        steps in 1u64..10_000,
        timescale in 0.1..1e4f64,
        t in 0u64..50_000,
    ) {
        let lin = BetaSchedule::linear(start, end, steps).unwrap();
        let want = start + (end - start) * (t as f64 / steps as f64).min(1.0);
        prop_assert!((lin.value(t) - want).abs() < 1e-12);
        let exp = BetaSchedule::exponential(start, end, timescale).unwrap();
        let want = end + (start - end) * (-(t as f64) / timescale).exp();
        prop_assert!((exp.value(t) - want).abs() < 1e-12);
    }
}

/// The authors' defaults (docs/method.md §3.3) increase to their limit, as
/// "increases gradually" (line 252) says: HI-DQN min(t / 199000, 0.25) in
/// learner updates, HI-PPO min(t / 49000, 0.05) in minibatch updates.
#[test]
fn claim_beta_schedule_authors_defaults_increase() {
    let dqn = BetaSchedule::linear(0.0, 0.25, 49_750).unwrap();
    let ppo = BetaSchedule::linear(0.0, 0.05, 2_450).unwrap();
    for t in [0u64, 1, 100, 2_449, 2_450, 10_000, 49_750, 1_000_000] {
        assert!((dqn.value(t) - (t as f64 / 199_000.0).min(0.25)).abs() < 1e-12);
        assert!((ppo.value(t) - (t as f64 / 49_000.0).min(0.05)).abs() < 1e-12);
    }
    assert!(dqn.value(1) > dqn.value(0) && ppo.value(1) > ppo.value(0));
}

/// Out-of-range schedules are refused (beta_t must stay in [0, 1]).
#[test]
fn claim_beta_schedule_rejects_weights_outside_unit_interval() {
    assert!(BetaSchedule::constant(1.5).is_err());
    assert!(BetaSchedule::constant(f64::NAN).is_err());
    assert!(BetaSchedule::linear(-0.1, 0.5, 10).is_err());
    assert!(BetaSchedule::linear(0.1, 0.5, 0).is_err());
    assert!(BetaSchedule::exponential(0.1, 1.1, 10.0).is_err());
    assert!(BetaSchedule::exponential(0.1, 0.5, 0.0).is_err());
    assert!(BetaSchedule::exponential(0.1, 0.5, f64::INFINITY).is_err());
}
