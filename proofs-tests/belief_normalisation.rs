//! Claim 2 (paper eq. 3): the discrete belief `b(.|k)` is a probability vector
//! after any sequence of updates, equals the empirical action frequency of
//! the concept, and is uniform for a concept with no counts.

mod common;

use common::assert_probability;
use hirl_core::belief::{DiscreteBelief, DiscreteBeliefParams};
use proptest::prelude::*;

fn updates() -> impl Strategy<Value = (usize, usize, Vec<(usize, usize)>)> {
    (1usize..=12, 1usize..=8).prop_flat_map(|(k, a)| {
        (
            Just(k),
            Just(a),
            proptest::collection::vec((0..k, 0..a), 0..400),
        )
    })
}

proptest! {
    /// Eq. 3 with its options: every row is a probability vector at every time.
    #[test]
    fn claim2_belief_rows_are_probability_vectors(
        (k, a, seq) in updates(),
        alpha in prop_oneof![Just(0.0), 0.0..5.0f64],
        lambda in prop_oneof![Just(1.0), 0.01..=1.0f64],
    ) {
        let mut b = DiscreteBeliefParams::new(k, a).pseudo_count(alpha).forgetting(lambda).build().unwrap();
        for (step, &(c, act)) in seq.iter().enumerate() {
            b.update(c, act).unwrap();
            if step % 37 == 0 {
                for concept in 0..k {
                    assert_probability(&b.belief(concept).unwrap(), 1e-9)?;
                }
            }
        }
        for concept in 0..k {
            assert_probability(&b.belief(concept).unwrap(), 1e-9)?;
        }
    }

    /// Eq. 3 exactly: without options, b(a|k) is the frequency of a among the
    /// actions recorded in concept k, and uniform where nothing was recorded.
    #[test]
    fn claim2_belief_is_the_empirical_frequency((k, a, seq) in updates()) {
        let mut b = DiscreteBelief::new(k, a).unwrap();
        let mut counts = vec![vec![0usize; a]; k];
        for &(c, act) in &seq {
            b.update(c, act).unwrap();
            counts[c][act] += 1;
        }
        for (c, row_counts) in counts.iter().enumerate() {
            let total: usize = row_counts.iter().sum();
            let row = b.belief(c).unwrap();
            for act in 0..a {
                let want = if total == 0 { 1.0 / a as f64 } else { row_counts[act] as f64 / total as f64 };
                prop_assert!((row[act] - want).abs() < 1e-12, "b({}|{}) = {} != {}", act, c, row[act], want);
            }
        }
    }
}
