//! Integration tests of `hirl::buffer`: ring order, sampling, GAE.

use hirl::buffer::{
    ActionKind, AdvNorm, Batch, ObsEncoding, ReplayBuffer, RolloutBatch, RolloutBuffer, StepData,
};
use hirl::checkpoint::Archive;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn ring_overwrites_oldest_first() {
    let mut b = ReplayBuffer::new(3, 2, ActionKind::Discrete).unwrap();
    for k in 0..5 {
        let o = [k as f32, -(k as f32)];
        b.push_discrete(&o, k, k as f32 * 10.0, &o, false).unwrap();
    }
    assert_eq!(b.len(), 3);
    assert_eq!(b.position(), 2);
    // slots: 0 <- 3, 1 <- 4, 2 <- 2
    assert_eq!(b.obs_at(0).unwrap(), &[3.0, -3.0]);
    assert_eq!(b.obs_at(1).unwrap(), &[4.0, -4.0]);
    assert_eq!(b.obs_at(2).unwrap(), &[2.0, -2.0]);
    assert_eq!(b.reward_at(2).unwrap(), 20.0);
}

#[test]
fn samples_only_filled_slots_with_consistent_rows() {
    let mut b = ReplayBuffer::new(100, 3, ActionKind::Continuous { dim: 2 }).unwrap();
    for k in 0..10 {
        let o = [k as f32; 3];
        let n = [k as f32 + 0.5; 3];
        b.push(&o, &[k as f32, 1.0], k as f32, &n, k % 3 == 0)
            .unwrap();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut batch = Batch::default();
    let mut seen = [false; 10];
    for _ in 0..50 {
        b.sample_into(64, &mut rng, &mut batch).unwrap();
        assert_eq!(batch.len, 64);
        assert_eq!(batch.obs.len(), 64 * 3);
        assert_eq!(batch.actions.len(), 64 * 2);
        for (r, &i) in batch.indices.iter().enumerate() {
            assert!(i < 10);
            seen[i] = true;
            let k = i as f32;
            assert_eq!(&batch.obs[r * 3..r * 3 + 3], &[k; 3]);
            assert_eq!(&batch.next_obs[r * 3..r * 3 + 3], &[k + 0.5; 3]);
            assert_eq!(batch.actions[r * 2], k);
            assert_eq!(batch.rewards[r], k);
            assert_eq!(batch.terminated[r], if i % 3 == 0 { 1.0 } else { 0.0 });
        }
    }
    assert!(
        seen.iter().all(|&s| s),
        "uniform sampling should hit every slot"
    );
    // same seed, same samples
    let a = b.sample(16, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
    let c = b.sample(16, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
    assert_eq!(a, c);
}

#[test]
fn replay_validation() {
    assert!(ReplayBuffer::new(0, 2, ActionKind::Discrete).is_err());
    assert!(ReplayBuffer::new(4, 0, ActionKind::Discrete).is_err());
    assert!(ReplayBuffer::new(4, 2, ActionKind::Continuous { dim: 0 }).is_err());
    let mut b = ReplayBuffer::new(4, 2, ActionKind::Discrete).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert!(b.sample(4, &mut rng).is_err(), "empty buffer");
    assert!(
        b.push(&[0.0; 2], &[0.0], 0.0, &[0.0; 2], false).is_err(),
        "kind"
    );
    assert!(
        b.push_discrete(&[0.0; 3], 0, 0.0, &[0.0; 2], false)
            .is_err(),
        "obs len"
    );
    b.push_discrete(&[0.0; 2], 1, 0.0, &[0.0; 2], false)
        .unwrap();
    assert!(b.sample(0, &mut rng).is_err());
    assert_eq!(
        b.sample(3, &mut rng).unwrap().actions_discrete,
        vec![1, 1, 1]
    );
}

struct Row {
    r: f32,
    v: f32,
    term: bool,
    trunc: bool,
    fv: f32,
}

fn fill(buf: &mut RolloutBuffer, rows: &[Vec<Row>]) {
    // rows[t][e]
    for step in rows {
        let e = step.len();
        let obs = vec![0.0; e];
        let r: Vec<f32> = step.iter().map(|x| x.r).collect();
        let v: Vec<f32> = step.iter().map(|x| x.v).collect();
        let te: Vec<bool> = step.iter().map(|x| x.term).collect();
        let tr: Vec<bool> = step.iter().map(|x| x.trunc).collect();
        let fv: Vec<f32> = step.iter().map(|x| x.fv).collect();
        let lp = vec![0.0; e];
        let sd = StepData {
            obs: &obs,
            rewards: &r,
            terminated: &te,
            truncated: &tr,
            values: &v,
            log_probs: &lp,
            final_values: &fv,
        };
        buf.add_discrete(&sd, &vec![0; e]).unwrap();
    }
}

fn row(r: f32, v: f32, term: bool, trunc: bool, fv: f32) -> Row {
    Row {
        r,
        v,
        term,
        trunc,
        fv,
    }
}

#[test]
fn gae_hand_computed_with_termination_and_truncation() {
    // gamma 0.9, lambda 0.8 (gamma * lambda = 0.72), one env:
    // t4: 3 + 0.9*0.4 - 0.1 = 3.26                  A4 = 3.26
    // t3 (truncated, V(final) = 2): 1 + 1.8 - 0.3   A3 = 2.5
    // t2: 0 + 0.9*0.3 - 0.2 = 0.07                  A2 = 0.07 + 0.72*2.5 = 1.87
    // t1 (terminated): 2 - 1                        A1 = 1.0
    // t0: 1 + 0.9*1.0 - 0.5 = 1.4                   A0 = 1.4 + 0.72*1.0 = 2.12
    let mut buf = RolloutBuffer::new(5, 1, 1, ActionKind::Discrete).unwrap();
    fill(
        &mut buf,
        &[
            vec![row(1.0, 0.5, false, false, 0.0)],
            vec![row(2.0, 1.0, true, false, 0.0)],
            vec![row(0.0, 0.2, false, false, 0.0)],
            vec![row(1.0, 0.3, false, true, 2.0)],
            vec![row(3.0, 0.1, false, false, 0.0)],
        ],
    );
    assert!(buf.is_full());
    buf.compute_gae(&[0.4], 0.9, 0.8, AdvNorm::None).unwrap();
    let want_a = [2.12, 1.0, 1.87, 2.5, 3.26];
    let want_r = [2.62, 2.0, 2.07, 2.8, 3.36];
    for t in 0..5 {
        assert!(
            (buf.advantages().unwrap()[t] - want_a[t]).abs() < 1e-5,
            "A{t}"
        );
        assert!((buf.returns().unwrap()[t] - want_r[t]).abs() < 1e-5, "R{t}");
    }
}

fn random_rollout(
    seed: u64,
    n_steps: usize,
    n_envs: usize,
) -> (RolloutBuffer, Vec<Vec<Row>>, Vec<f32>) {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows: Vec<Vec<Row>> = (0..n_steps)
        .map(|_| {
            (0..n_envs)
                .map(|_| {
                    row(
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_bool(0.2),
                        false,
                        0.0,
                    )
                })
                .collect()
        })
        .collect();
    let last: Vec<f32> = (0..n_envs).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut buf = RolloutBuffer::new(n_steps, n_envs, 1, ActionKind::Discrete).unwrap();
    fill(&mut buf, &rows);
    (buf, rows, last)
}

#[test]
fn gae_lambda_one_is_monte_carlo_minus_values() {
    let (ns, ne, g) = (12, 3, 0.95f32);
    let (mut buf, rows, last) = random_rollout(1, ns, ne);
    buf.compute_gae(&last, g, 1.0, AdvNorm::None).unwrap();
    for e in 0..ne {
        let mut ret = last[e];
        for t in (0..ns).rev() {
            let x = &rows[t][e];
            ret = x.r + if x.term { 0.0 } else { g * ret };
            let a = buf.advantages().unwrap()[t * ne + e];
            assert!(
                (a - (ret - x.v)).abs() < 1e-4,
                "t{t} e{e}: {a} vs {}",
                ret - x.v
            );
            assert!((buf.returns().unwrap()[t * ne + e] - ret).abs() < 1e-4);
        }
    }
}

#[test]
fn gae_lambda_zero_is_td0() {
    let (ns, ne, g) = (10, 2, 0.9f32);
    let (mut buf, rows, last) = random_rollout(2, ns, ne);
    buf.compute_gae(&last, g, 0.0, AdvNorm::None).unwrap();
    for e in 0..ne {
        for t in 0..ns {
            let x = &rows[t][e];
            let next_v = if t + 1 < ns {
                rows[t + 1][e].v
            } else {
                last[e]
            };
            let td = x.r + if x.term { 0.0 } else { g * next_v } - x.v;
            assert!((buf.advantages().unwrap()[t * ne + e] - td).abs() < 1e-5);
        }
    }
}

#[test]
fn minibatches_cover_all_rows_and_normalise() {
    let (mut buf, _, last) = random_rollout(3, 8, 4);
    assert!(
        buf.fill_batch(&[0], &mut RolloutBatch::default()).is_err(),
        "before GAE"
    );
    buf.compute_gae(&last, 0.99, 0.95, AdvNorm::Buffer).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mbs = buf.minibatch_indices(10, &mut rng).unwrap();
    assert_eq!(mbs.len(), 4); // 32 rows -> 10, 10, 10, 2
    let mut all: Vec<usize> = mbs.concat();
    all.sort_unstable();
    assert_eq!(all, (0..32).collect::<Vec<_>>());
    let again = buf
        .minibatch_indices(10, &mut ChaCha8Rng::seed_from_u64(5))
        .unwrap();
    assert_eq!(mbs, again);
    let mut out = RolloutBatch::default();
    buf.fill_batch(&(0..32).collect::<Vec<_>>(), &mut out)
        .unwrap();
    let mean: f32 = out.advantages.iter().sum::<f32>() / 32.0;
    let var: f32 = out
        .advantages
        .iter()
        .map(|a| (a - mean).powi(2))
        .sum::<f32>()
        / 32.0;
    assert!(
        mean.abs() < 1e-5 && (var - 1.0).abs() < 1e-3,
        "mean {mean} var {var}"
    );
    assert!(buf.minibatch_indices(0, &mut rng).is_err());
    assert!(buf.compute_gae(&last, 1.5, 0.95, AdvNorm::None).is_err());
    assert!(buf.compute_gae(&[0.0], 0.99, 0.95, AdvNorm::None).is_err());
    buf.reset();
    assert_eq!(buf.steps(), 0);
}

#[test]
fn push_many_matches_single_pushes() {
    let mut a = ReplayBuffer::new(8, 2, ActionKind::Continuous { dim: 1 }).unwrap();
    let mut b = a.clone();
    let obs = [1.0, 2.0, 3.0, 4.0];
    let next = [5.0, 6.0, 7.0, 8.0];
    a.push_many(&obs, &[0.5, -0.5], &[1.0, 2.0], &next, &[false, true])
        .unwrap();
    b.push(&obs[..2], &[0.5], 1.0, &next[..2], false).unwrap();
    b.push(&obs[2..], &[-0.5], 2.0, &next[2..], true).unwrap();
    let mut rng1 = ChaCha8Rng::seed_from_u64(1);
    let mut rng2 = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(
        a.sample(6, &mut rng1).unwrap(),
        b.sample(6, &mut rng2).unwrap()
    );
    assert!(a
        .push_many(&obs, &[0.5], &[1.0, 2.0], &next, &[false, true])
        .is_err());
    let mut d = ReplayBuffer::new(8, 2, ActionKind::Discrete).unwrap();
    d.push_discrete_many(&obs, &[1, 0], &[1.0, 2.0], &next, &[false, false])
        .unwrap();
    assert_eq!(d.len(), 2);
    assert!(d
        .push_many(&obs, &[0.5, 0.5], &[1.0, 2.0], &next, &[false, true])
        .is_err());
}

/// Pixel observations stored as bytes: a sample is the same batch, bit for
/// bit, as from an f32 buffer fed the same transitions; a value that is no
/// byte is refused with its value named, and leaves the slot (here the
/// oldest transition, about to be overwritten) as it was; checkpoints
/// round-trip, and a byte checkpoint does not load into an f32 buffer.
#[test]
fn byte_observations_round_trip_and_refuse_non_pixels() {
    let d = 96 * 96 * 3;
    let kind = ActionKind::Discrete;
    let mut bytes = ReplayBuffer::with_obs_encoding(4, d, kind, ObsEncoding::Bytes).unwrap();
    let mut floats = ReplayBuffer::new(4, d, kind).unwrap();
    assert_eq!(bytes.obs_encoding(), ObsEncoding::Bytes);
    let frame =
        |k: usize| -> Vec<f32> { (0..d).map(|i| ((i * 7 + k * 31) % 256) as f32).collect() };
    for k in 0..6 {
        for b in [&mut bytes, &mut floats] {
            b.push_discrete(&frame(k), k % 3, k as f32, &frame(k + 1), k == 5)
                .unwrap();
        }
    }
    let sample = |b: &ReplayBuffer| b.sample(16, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
    assert_eq!(sample(&bytes), sample(&floats));

    let oldest = bytes.position();
    let before = bytes.obs_at(oldest).unwrap();
    for bad in [256.0, -1.0, 0.5, f32::NAN] {
        let mut next = frame(0);
        next[d - 1] = bad;
        let err = bytes
            .push_discrete(&frame(9), 0, 0.0, &next, false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("pixel observation value"), "{err}");
        assert_eq!(bytes.position(), oldest);
        assert_eq!(bytes.obs_at(oldest).unwrap(), before);
    }

    let saved = Archive::save(&mut bytes).unwrap();
    let mut loaded = ReplayBuffer::with_obs_encoding(4, d, kind, ObsEncoding::Bytes).unwrap();
    Archive::load(&mut loaded, &saved).unwrap();
    // The transitions round-trip; their ids are renumbered by the load.
    let without_ids = |mut b: Batch| {
        b.ids.clear();
        b
    };
    assert_eq!(without_ids(sample(&loaded)), without_ids(sample(&bytes)));
    let mut wrong = ReplayBuffer::new(4, d, kind).unwrap();
    assert!(Archive::load(&mut wrong, &saved).is_err());
}

/// Mean and population std of `xs`, in f64.
fn mean_std(xs: &[f32]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
    let v = xs.iter().map(|&x| (f64::from(x) - m).powi(2)).sum::<f64>() / n;
    (m, v.sqrt())
}

#[test]
fn minibatch_scope_uses_each_minibatchs_statistics_and_buffer_scope_the_rollouts() {
    let (mut raw, _, last) = random_rollout(7, 16, 4);
    raw.compute_gae(&last, 0.99, 0.95, AdvNorm::None).unwrap();
    let adv = raw.advantages().unwrap().to_vec();
    let (rm, rs) = mean_std(&adv);
    // A minibatch whose own statistics differ from the rollout's.
    let rows = [0usize, 5, 9, 13, 22, 40, 41, 63];
    let sub: Vec<f32> = rows.iter().map(|&i| adv[i]).collect();
    let (bm, bs) = mean_std(&sub);
    assert!(
        (bm - rm).abs() > 1e-3,
        "the test needs a minibatch off the rollout mean"
    );
    for (norm, (m, s)) in [(AdvNorm::Minibatch, (bm, bs)), (AdvNorm::Buffer, (rm, rs))] {
        let (mut buf, _, last) = random_rollout(7, 16, 4);
        buf.compute_gae(&last, 0.99, 0.95, norm).unwrap();
        let mut out = RolloutBatch::default();
        buf.fill_batch(&rows, &mut out).unwrap();
        for (got, &a) in out.advantages.iter().zip(&sub) {
            let want = (f64::from(a) - m) / (s + 1e-8);
            assert!(
                (f64::from(*got) - want).abs() < 1e-5,
                "{norm:?}: {got} vs {want}"
            );
        }
    }
}

/// The id of each sampled row names its stored transition: rows from one
/// slot share it until the slot is overwritten; after a checkpoint load the
/// restored transitions keep one id each, never one a later push gets.
#[test]
fn batch_ids_name_the_stored_transition() {
    let mut b = ReplayBuffer::new(4, 1, ActionKind::Discrete).unwrap();
    let push = |b: &mut ReplayBuffer, k: usize| {
        b.push_discrete(&[k as f32], 0, k as f32, &[k as f32], false)
            .unwrap()
    };
    for k in 0..4 {
        push(&mut b, k);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let ids_by_slot = |b: &ReplayBuffer, rng: &mut ChaCha8Rng| {
        let s = b.sample(64, rng).unwrap();
        let mut by_slot = [None; 4];
        for ((&slot, &id), &r) in s.indices.iter().zip(&s.ids).zip(&s.rewards) {
            assert_eq!(
                *by_slot[slot].get_or_insert((id, r)),
                (id, r),
                "slot {slot}"
            );
        }
        by_slot.map(|x| x.expect("64 draws reach every slot").0)
    };
    let before = ids_by_slot(&b, &mut rng);
    let distinct: std::collections::BTreeSet<u64> = before.iter().copied().collect();
    assert_eq!(distinct.len(), 4, "one id per transition: {before:?}");
    push(&mut b, 4); // overwrites slot 0
    let after = ids_by_slot(&b, &mut rng);
    assert_ne!(after[0], before[0], "slot 0 holds a new transition");
    assert_eq!(after[1..], before[1..]);

    let blob = Archive::save(&mut b).unwrap();
    let mut loaded = ReplayBuffer::new(4, 1, ActionKind::Discrete).unwrap();
    Archive::load(&mut loaded, &blob).unwrap();
    let restored = ids_by_slot(&loaded, &mut rng);
    let mut seen: std::collections::BTreeSet<u64> = restored.iter().copied().collect();
    assert_eq!(seen.len(), 4, "{restored:?}");
    for k in 5..9 {
        push(&mut loaded, k);
        let now = ids_by_slot(&loaded, &mut rng);
        let slot = (k - 4) % 4;
        assert!(
            seen.insert(now[slot]),
            "push {k}: id {} given before",
            now[slot]
        );
    }
}
