//! The algorithm registry: HI variants and their baselines, keys, names.

use hirl::agent::{algorithm, algorithms, hi_pairs};
use std::collections::BTreeSet;

fn keys(name: &str) -> BTreeSet<String> {
    algorithm(name)
        .unwrap()
        .defaults()
        .keys()
        .cloned()
        .collect()
}

#[test]
fn each_hi_algorithm_adds_exactly_its_hi_keys_to_its_baseline() {
    let mut n = 0;
    for (hi, base) in hi_pairs() {
        let (kh, kb) = (keys(hi), keys(base));
        assert!(
            kb.is_subset(&kh),
            "{base} takes keys {hi} refuses: {:?}",
            &kb - &kh
        );
        let extra: BTreeSet<String> = kh.difference(&kb).cloned().collect();
        let declared: BTreeSet<String> = algorithm(hi)
            .unwrap()
            .hi_keys()
            .iter()
            .map(|k| k.to_string())
            .collect();
        assert_eq!(
            extra, declared,
            "{hi} vs {base}: keys minus baseline's != declared HI keys"
        );
        assert!(!extra.is_empty(), "{hi} has no HI keys");
        n += 1;
    }
    assert_eq!(n, 4, "HI pairs: hi-dqn, hi-ppo, hi-sac, hi-td3");
}

#[test]
fn names_are_unique_and_baselines_are_registered_non_hi_algorithms() {
    let names: BTreeSet<&str> = algorithms().iter().map(|a| a.name).collect();
    assert_eq!(names.len(), algorithms().len());
    for a in algorithms() {
        assert_eq!(a.is_hi(), a.name.starts_with("hi-"), "{}", a.name);
        if let Some(b) = a.baseline {
            assert!(
                !algorithm(b).unwrap().is_hi(),
                "{} baseline {b} is HI",
                a.name
            );
        }
    }
}

#[test]
fn flags_fixed_by_a_name_are_refused_as_overrides() {
    let env = hirl::env::spec("CartPole-v1").unwrap();
    for (algo, key) in [
        ("dqn", "double"),
        ("ddqn", "dueling"),
        ("hi-dqn", "hi"),
        ("ppo", "hi"),
    ] {
        let e = hirl::agent::check(algo, &env, &[(key.into(), toml::Value::Boolean(true))]);
        assert!(e.is_err(), "{algo} accepted {key}");
    }
    // A baseline refuses its HI variant's keys.
    let e = hirl::agent::check(
        "dqn",
        &env,
        &[("n_concepts".into(), toml::Value::Integer(4))],
    );
    assert!(e
        .unwrap_err()
        .to_string()
        .contains("unknown key `n_concepts`"));
}
