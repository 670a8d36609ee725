//! Eq. 3's counts through `ConceptBelief::observe` with three environment
//! copies in different concepts: warm-up pairs counted at the fit, later
//! steps counted as they come, each copy in its own state's concept.

use super::*;
use crate::agent::hi_fixtures::{check_counts, direct_counts};

/// K = 2 concepts fitted on the first 6 states, plain counts.
fn two_concepts() -> HiDiscreteParams {
    HiDiscreteParams {
        n_concepts: 2,
        concept_warmup: 6,
        concept_standardise: true,
        concept_precision: crate::concept::FitPrecision::F64,
        pseudo_count: 0.0,
        forgetting: 1.0,
    }
}

#[test]
fn hi_belief_counts_every_env_copy_in_its_own_concept_after_the_warmup() {
    let params = two_concepts();
    let cb = std::cell::RefCell::new(ConceptBelief::new(params, 2, 3, 11).unwrap());
    check_counts(
        |obs, a| cb.borrow_mut().observe(obs, a).unwrap(),
        |s| cb.borrow().concepts_of(s).unwrap().map(|l| l[0]),
        |k| cb.borrow().belief().counts(k).to_vec(),
    );
    // eq. 3: b(a|k) = N(k, a) / sum_a' N(k, a').
    let cb = cb.borrow();
    let n = direct_counts();
    for (j, s) in [(0, [-3.0f32, 2.0]), (1, [3.0, -2.5])] {
        let k = cb.concepts_of(&s).unwrap().unwrap()[0];
        let total: f64 = n[j].iter().sum();
        for (a, &count) in n[j].iter().enumerate() {
            assert_eq!(cb.belief().prob(k, a), count / total);
        }
    }
}

#[test]
fn hi_belief_is_uniform_before_the_fit() {
    let params = two_concepts();
    let mut cb = ConceptBelief::new(params, 2, 3, 11).unwrap();
    let obs = [-3.0f32, 2.0, 3.0, -2.5];
    cb.observe(&obs, &[0, 2]).unwrap();
    let mut out = vec![f32::NAN; 2 * 3];
    cb.belief_batch(&obs, &mut out).unwrap();
    assert_eq!(out, vec![1.0 / 3.0; 6]);
}
