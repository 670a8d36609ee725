//! SeedSequence + PCG64 against the shared NumPy test vectors
//! (`tests/data/rng_vectors.json`, from `shared/golden/rng_vectors.json`), and
//! the Gymnasium reset-seeding semantics built on them.

mod common;

use common::Json;
use hirl::env::{make, Env, Pcg64, SeedSequence};

fn vectors() -> Vec<Json> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rng_vectors.json");
    let text = std::fs::read_to_string(path).expect("rng_vectors.json");
    let j = common::parse(&text).expect("valid JSON");
    j.get("vectors")
        .and_then(Json::arr)
        .expect("vectors")
        .to_vec()
}

#[test]
fn seed_sequence_pool_and_state_match_numpy() {
    let vs = vectors();
    assert_eq!(vs.len(), 12);
    for v in &vs {
        let seed = v.get("seed").and_then(Json::u64).unwrap();
        let ss = SeedSequence::new(seed);
        let pool: Vec<u64> = v
            .get("seed_sequence_pool_u32")
            .unwrap()
            .arr()
            .unwrap()
            .iter()
            .map(|x| x.u64().unwrap())
            .collect();
        let got: Vec<u64> = ss.pool().iter().map(|&w| u64::from(w)).collect();
        assert_eq!(got, pool, "pool, seed {seed}");
        let words: Vec<u64> = v
            .get("generate_state_4_u64")
            .unwrap()
            .arr()
            .unwrap()
            .iter()
            .map(|x| x.u64().unwrap())
            .collect();
        assert_eq!(
            ss.generate_state_u64(4),
            words,
            "generate_state, seed {seed}"
        );
    }
}

#[test]
fn pcg64_state_outputs_and_doubles_match_numpy() {
    for v in &vectors() {
        let seed = v.get("seed").and_then(Json::u64).unwrap();
        let mut rng = Pcg64::from_seed(seed);
        assert_eq!(
            rng.state(),
            v.get("pcg64_state_after_seeding").unwrap().u128().unwrap(),
            "state, seed {seed}"
        );
        assert_eq!(
            rng.increment(),
            v.get("pcg64_inc").unwrap().u128().unwrap(),
            "inc, seed {seed}"
        );
        let mut dbl = rng.clone();
        for (i, want) in v
            .get("first_8_next_u64")
            .unwrap()
            .arr()
            .unwrap()
            .iter()
            .enumerate()
        {
            assert_eq!(
                rng.next_u64(),
                want.u64().unwrap(),
                "next_u64 #{i}, seed {seed}"
            );
        }
        for (i, want) in v
            .get("first_8_next_double")
            .unwrap()
            .arr()
            .unwrap()
            .iter()
            .enumerate()
        {
            let w = want.f64().unwrap();
            assert_eq!(
                dbl.next_f64().to_bits(),
                w.to_bits(),
                "next_double #{i}, seed {seed}"
            );
        }
    }
}

#[test]
fn multiplier_constant_matches_vector_file() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rng_vectors.json");
    let j = common::parse(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(
        j.get("pcg64_multiplier").unwrap().u128().unwrap(),
        Pcg64::MULTIPLIER
    );
}

fn doubles(seed: u64) -> Vec<f64> {
    let v = vectors()
        .into_iter()
        .find(|v| v.get("seed").and_then(Json::u64) == Some(seed))
        .expect("seed in vectors");
    v.get("first_8_next_double").unwrap().f64s().unwrap()
}

#[test]
fn reset_seed_draws_initial_state_from_the_numpy_stream() {
    let u = doubles(1000);
    let mut env = make("CartPole-v1").unwrap();
    env.reset(Some(1000)).unwrap();
    let want: Vec<f64> = u[..4].iter().map(|x| -0.05 + 0.1 * x).collect();
    assert_eq!(env.state().unwrap(), want);

    let mut env = make("Pendulum-v1").unwrap();
    env.reset(Some(1000)).unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(
        env.state().unwrap(),
        vec![-pi + (pi - (-pi)) * u[0], -1.0 + 2.0 * u[1]]
    );

    let mut env = make("Acrobot-v1").unwrap();
    env.reset(Some(1000)).unwrap();
    let want: Vec<f64> = u[..4]
        .iter()
        .map(|x| f64::from((-0.1 + 0.2 * x) as f32))
        .collect();
    assert_eq!(
        env.state().unwrap(),
        want,
        "Acrobot's initial state is rounded to float32"
    );
}

#[test]
fn reset_none_continues_the_stream_after_a_seeded_reset() {
    let u = doubles(3);
    let mut env = make("CartPole-v1").unwrap();
    env.reset(Some(3)).unwrap();
    env.reset(None).unwrap();
    let want: Vec<f64> = u[4..8].iter().map(|x| -0.05 + 0.1 * x).collect();
    assert_eq!(env.state().unwrap(), want);

    // MountainCar draws one double per reset
    let mut env = make("MountainCar-v0").unwrap();
    env.reset(Some(3)).unwrap();
    env.reset(None).unwrap();
    env.reset(None).unwrap();
    assert_eq!(
        env.state().unwrap(),
        vec![-0.6 + (-0.4 - (-0.6)) * u[2], 0.0]
    );
}

#[test]
fn reset_none_on_a_fresh_env_is_deterministic() {
    let mut a = make("CartPole-v1").unwrap();
    let mut b = make("CartPole-v1").unwrap();
    let oa = a.reset(None).unwrap();
    assert_eq!(oa, b.reset(None).unwrap());
    let mut c = make("CartPole-v1").unwrap();
    assert_eq!(oa, c.reset(Some(hirl::env::DEFAULT_SEED)).unwrap());
}

#[test]
fn reseeding_restarts_the_stream() {
    let mut env = make("Acrobot-v1").unwrap();
    let first = env.reset(Some(42)).unwrap();
    let second = env.reset(None).unwrap();
    assert_ne!(first, second);
    assert_eq!(env.reset(Some(42)).unwrap(), first);
}
