//! The algorithm registry: HI variants and their baselines, keys, names.
//! The HI keys come from the HI structs of the agents' parameters
//! (`HiDqnParams`, ...), not from the registry, so that each test below can
//! see a baseline that takes an HI key, an HI variant that does not, or an
//! HI row that has drifted from its baseline.

mod pixels_common;

use hirl::agent::dqn::HiDqnParams;
use hirl::agent::ppo::HiPpoParams;
use hirl::agent::sac::HiSacParams;
use hirl::agent::td3::HiTd3Params;
use hirl::agent::{algorithm, algorithms, hi_pairs, ActionSupport, Algorithm, AnyAgent};
use hirl::config::ConfigError;
use hirl::env::{EnvSpec, Physics};
use std::collections::BTreeSet;

/// The HI keys of `family` with their defaults, from its HI struct (`None`:
/// the family has none listed here).
fn hi_struct_keys(family: &str) -> Option<toml::Table> {
    let table = match family {
        "dqn" => toml::Table::try_from(HiDqnParams::default()),
        "ppo" => toml::Table::try_from(HiPpoParams::default()),
        "sac" => toml::Table::try_from(HiSacParams::default()),
        "td3" => toml::Table::try_from(HiTd3Params::default()),
        _ => return None,
    };
    Some(table.unwrap())
}

/// The registered HI algorithms with their baselines and their family's HI
/// keys. Every family with an HI algorithm must have its HI struct in
/// [`hi_struct_keys`], and every struct there must be some registered HI
/// algorithm's.
fn hi_algorithms() -> Vec<(&'static Algorithm, &'static Algorithm, toml::Table)> {
    let pairs: Vec<_> = hi_pairs()
        .map(|(hi, base)| {
            let (hi, base) = (algorithm(hi).unwrap(), algorithm(base).unwrap());
            assert_eq!(hi.family(), base.family(), "{} vs {}", hi.name, base.name);
            let keys = hi_struct_keys(hi.family()).unwrap_or_else(|| {
                panic!(
                    "{} (family {}) has no HI struct in hi_struct_keys: add it",
                    hi.name,
                    hi.family()
                )
            });
            (hi, base, keys)
        })
        .collect();
    let families: BTreeSet<&str> = pairs.iter().map(|(hi, _, _)| hi.family()).collect();
    for f in ["dqn", "ppo", "sac", "td3"] {
        assert!(
            families.contains(f),
            "hi_struct_keys lists family {f}, which no registered HI algorithm has"
        );
    }
    pairs
}

/// A task where `a` acts: CartPole-v1 (discrete) or Pendulum-v1.
fn task_of(a: &Algorithm) -> EnvSpec {
    let id = match a.actions {
        ActionSupport::Continuous => "Pendulum-v1",
        ActionSupport::Discrete | ActionSupport::Both => "CartPole-v1",
    };
    hirl::env::spec(id).unwrap()
}

/// CarRacing-v3's spec (96x96x3 frames, 5 actions), without the bridge.
fn car_racing() -> EnvSpec {
    pixels_common::image_spec(
        "CarRacing-v3",
        [96, 96, 3],
        5,
        Physics::Gymnasium("gymnasium-box2d"),
    )
}

fn set(key: &str, value: &toml::Value) -> Vec<(String, toml::Value)> {
    vec![(key.to_string(), value.clone())]
}

#[test]
fn every_hi_key_is_refused_by_the_baseline_and_taken_by_the_hi_variant() {
    for (hi, base, keys) in hi_algorithms() {
        let env = task_of(hi);
        assert!(!keys.is_empty(), "{}: no HI keys", hi.name);
        for (key, value) in &keys {
            match base.check(&env, &set(key, value)) {
                Err(ConfigError::UnknownKey {
                    key: k, allowed, ..
                }) => {
                    assert_eq!(&k, key);
                    assert!(
                        !allowed.split(", ").any(|a| a == key),
                        "{}: `{key}` refused yet listed as allowed: {allowed}",
                        base.name
                    );
                }
                other => panic!("{} took the HI key `{key}`: {other:?}", base.name),
            }
            let resolved = hi
                .resolved(&env, &set(key, value))
                .unwrap_or_else(|e| panic!("{} refused its HI key `{key}`: {e}", hi.name));
            assert_eq!(resolved.get(key), Some(value), "{}.{key}", hi.name);
        }
    }
}

#[test]
fn an_hi_algorithm_takes_its_baselines_keys_and_values_and_its_hi_keys() {
    for (hi, base, keys) in hi_algorithms() {
        let (kh, kb) = (hi.defaults(), base.defaults());
        let mut want = kb.clone();
        for (k, v) in &keys {
            assert!(
                want.insert(k.clone(), v.clone()).is_none(),
                "{}: HI key `{k}` is also a key of {}",
                hi.name,
                base.name
            );
        }
        assert_eq!(
            kh, want,
            "{} != {} + its family's HI keys at their defaults",
            hi.name, base.name
        );
    }
}

/// `a`'s and `b`'s resolved values on `env`, with the keys where they
/// differ (`hi` and the HI keys of an HI variant against its baseline).
fn differing_keys(a: &Algorithm, b: &Algorithm, env: &EnvSpec) -> BTreeSet<String> {
    let (ta, tb) = (a.resolved(env, &[]).unwrap(), b.resolved(env, &[]).unwrap());
    let keys: BTreeSet<&String> = ta.keys().chain(tb.keys()).collect();
    keys.into_iter()
        .filter(|k| ta.get(*k) != tb.get(*k))
        .cloned()
        .collect()
}

/// `a`'s task presets on `env` whose keys are not among `hi_keys`.
fn presets_but(
    a: &Algorithm,
    env: &str,
    hi_keys: &toml::Table,
) -> Vec<(&'static str, toml::Value, &'static str)> {
    a.env_presets(env)
        .into_iter()
        .filter(|(k, _, _)| !hi_keys.contains_key(*k))
        .collect()
}

#[test]
fn an_hi_algorithm_gets_its_baselines_task_presets() {
    for (hi, base, keys) in hi_algorithms() {
        for env in ["CarRacing-v3", "CarRacing-box2d", "ALE/Zaxxon-v5"] {
            assert_eq!(
                presets_but(hi, env, &keys),
                base.env_presets(env),
                "{} vs {} on {env}",
                hi.name,
                base.name
            );
            assert!(
                base.env_presets(env)
                    .iter()
                    .all(|(k, _, _)| !keys.contains_key(*k)),
                "{} on {env} gets an HI key",
                base.name
            );
        }
    }
    // The HI keys of the DQN files' preset reach hi-dqn (the authors'
    // 10,000 raw frames), and PPO's CarRacing network reaches hi-ppo.
    let hi_dqn = algorithm("hi-dqn").unwrap().env_presets("CarRacing-v3");
    assert!(hi_dqn
        .iter()
        .any(|(k, v, _)| *k == "concept_warmup" && *v == toml::Value::Integer(10_000)));
    let hi_ppo = algorithm("hi-ppo").unwrap().env_presets("CarRacing-v3");
    assert!(hi_ppo
        .iter()
        .any(|(k, v, _)| *k == "n_steps" && *v == toml::Value::Integer(256)));
}

#[test]
fn every_hi_algorithm_differs_from_its_baseline_in_the_hi_keys_only() {
    for (hi, base, keys) in hi_algorithms() {
        let mut envs = vec![task_of(hi)];
        if hi.images {
            envs.push(car_racing());
        }
        for env in &envs {
            let mut want: BTreeSet<String> = keys.keys().cloned().collect();
            want.insert("hi".into());
            // The run identity records every key of the family for both.
            let (th, tb) = (
                hi.resolved(env, &[]).unwrap(),
                base.resolved(env, &[]).unwrap(),
            );
            assert!(th.keys().eq(tb.keys()), "{} vs {}", hi.name, base.name);
            let differ = differing_keys(hi, base, env);
            assert!(
                differ.is_subset(&want),
                "{} vs {} on {}: {:?} differ",
                hi.name,
                base.name,
                env.id,
                &differ - &want
            );
            assert!(differ.contains("hi"), "{} on {}", hi.name, env.id);
        }
    }
}

/// HI-Q on Double DQN as one row: the DQN family's HI option on ddqn's
/// row. It inherits ddqn's presets (the double target, its buffer, batch,
/// sync and epsilon schedule) and its task presets (CarRacing's network and
/// settings, with the HI keys of that preset), and differs from ddqn in the
/// HI keys only.
#[test]
fn hi_ddqn_is_one_row_that_inherits_ddqns_presets() {
    let ddqn = algorithm("ddqn").unwrap();
    let hi_ddqn = Algorithm::hi("hi-ddqn", "HI-Q on the Double DQN target", ddqn);
    assert!(hi_ddqn.is_hi());
    assert_eq!(
        (hi_ddqn.baseline(), hi_ddqn.family()),
        (Some("ddqn"), "dqn")
    );
    assert_eq!(hi_ddqn.config_file(), ddqn.config_file());
    let keys = hi_struct_keys("dqn").unwrap();

    let cartpole = hirl::env::spec("CartPole-v1").unwrap();
    for env in [&cartpole, &car_racing()] {
        let mut want: BTreeSet<String> = keys.keys().cloned().collect();
        want.insert("hi".into());
        let differ = differing_keys(&hi_ddqn, ddqn, env);
        assert!(differ.is_subset(&want), "{}: {differ:?}", env.id);
        let t = hi_ddqn.resolved(env, &[]).unwrap();
        assert_eq!(t["double"], toml::Value::Boolean(true), "{}", env.id);
        assert_eq!(t["hi"], toml::Value::Boolean(true), "{}", env.id);
        // hi-dqn has neither ddqn's target nor its presets.
        let hi_dqn = algorithm("hi-dqn").unwrap().resolved(env, &[]).unwrap();
        assert_eq!(hi_dqn["double"], toml::Value::Boolean(false));
    }
    let t = hi_ddqn.resolved(&cartpole, &[]).unwrap();
    assert_eq!(t["buffer_size"], toml::Value::Integer(200_000));
    assert_eq!(t["target_update_interval"], toml::Value::Integer(100));
    let t = hi_ddqn.resolved(&car_racing(), &[]).unwrap();
    assert_eq!(t["buffer_size"], toml::Value::Integer(20_000));
    assert_eq!(t["concept_warmup"], toml::Value::Integer(10_000));
    assert_eq!(t["concept_standardise"], toml::Value::Boolean(false));
    assert_eq!(t["concept_precision"], toml::Value::String("f32".into()));
    let vector = hi_ddqn.resolved(&cartpole, &[]).unwrap();
    assert_eq!(
        vector["concept_precision"],
        toml::Value::String("f64".into())
    );
    assert_eq!(
        presets_but(&hi_ddqn, "CarRacing-v3", &keys),
        ddqn.env_presets("CarRacing-v3")
    );

    // It takes the HI keys ddqn refuses, and builds an agent with concepts.
    let k4 = set("n_concepts", &toml::Value::Integer(4));
    assert!(ddqn.check(&cartpole, &k4).is_err());
    let states: Vec<f32> = (0..40).map(|i| (i as f32 * 0.37).sin()).collect();
    let concepts =
        |a: &Algorithm, o: &[(String, toml::Value)]| match a.build(&cartpole, o, 2_000, 1).unwrap()
        {
            AnyAgent::Off(mut agent) => agent.fit_concepts(&states),
            AnyAgent::On(_) => panic!("{} is off-policy", a.name),
        };
    concepts(&hi_ddqn, &k4).unwrap();
    assert!(concepts(ddqn, &[]).is_err());
}

#[test]
fn names_are_unique_and_baselines_are_registered_non_hi_algorithms() {
    let names: BTreeSet<&str> = algorithms().iter().map(|a| a.name).collect();
    assert_eq!(names.len(), algorithms().len());
    for a in algorithms() {
        assert_eq!(a.is_hi(), a.name.starts_with("hi-"), "{}", a.name);
        if let Some(b) = a.baseline() {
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

/// `adv_norm_scope` picks what PPO, HI-PPO and A2C hand the rollout buffer:
/// the rollout's statistics by default, each minibatch's with "minibatch"
/// (XuanCe's), none without `normalize_advantage`; other values are refused
/// before training with the allowed ones named.
#[test]
fn adv_norm_scope_reaches_the_on_policy_schedule() {
    use hirl::buffer::AdvNorm;
    let cartpole = hirl::env::spec("CartPole-v1").unwrap();
    let minibatch = set("adv_norm_scope", &toml::Value::String("minibatch".into()));
    let off = set("normalize_advantage", &toml::Value::Boolean(false));
    for name in ["ppo", "hi-ppo", "a2c"] {
        let a = algorithm(name).unwrap();
        let norm = |o: &[(String, toml::Value)]| match a.build(&cartpole, o, 2_000, 1).unwrap() {
            AnyAgent::On(agent) => agent.schedule().adv_norm,
            AnyAgent::Off(_) => panic!("{name} is on-policy"),
        };
        assert_eq!(norm(&[]), AdvNorm::Buffer, "{name} default");
        assert_eq!(norm(&minibatch), AdvNorm::Minibatch, "{name}");
        assert_eq!(norm(&off), AdvNorm::None, "{name}");
        let bad = set("adv_norm_scope", &toml::Value::String("batch".into()));
        let err = a.check(&cartpole, &bad).unwrap_err().to_string();
        assert!(
            err.contains("adv_norm_scope") && err.contains("minibatch"),
            "{name}: {err}"
        );
    }
}
