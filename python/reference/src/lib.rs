//! Reference values of hirl-core's public API for the Python package's tests.
//!
//! [`reference`] draws inputs from a seeded RNG, runs them through hirl-core
//! (the concept map, the three beliefs, fusion, the beta schedules, the
//! smoothing operators and a few of their errors) and returns inputs and
//! outputs as JSON. `tests/fixture.rs` keeps `python/tests/reference.json`
//! equal to it (`HIRL_BLESS=1` rewrites the file), and the pytest suite
//! (`python/tests/test_reference.py`) feeds the same inputs to the Python
//! bindings and compares. Non-finite numbers, which JSON lacks, are written
//! as the strings "inf", "-inf" and "nan" (NumPy parses them back).

use hirl_core::belief::{DirectionalBelief, DiscreteBeliefParams, GaussianBelief, VarianceFix};
use hirl_core::concept::{ConceptMap, KMeansConceptParams};
use hirl_core::fusion::{self, directional, gaussian, smoothing, BetaSchedule, Smoothing};
use num::Real;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

/// Errors of the reference generator: a hirl-core call that should succeed did not.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    /// A hirl-core call failed on a reference input.
    #[error("{case}: {message}")]
    Core { case: &'static str, message: String },
}

fn core<T, E: std::fmt::Display>(case: &'static str, r: Result<T, E>) -> Result<T, ReferenceError> {
    r.map_err(|e| ReferenceError::Core {
        case,
        message: e.to_string(),
    })
}

/// JSON numbers that may be non-finite.
mod num {
    use serde_json::{json, Value};

    /// A float as a JSON number, or "inf"/"-inf"/"nan".
    pub trait Real: Copy {
        fn to_json(self) -> Value;
    }

    impl Real for f64 {
        fn to_json(self) -> Value {
            if self.is_finite() {
                json!(self)
            } else if self.is_nan() {
                json!("nan")
            } else if self > 0.0 {
                json!("inf")
            } else {
                json!("-inf")
            }
        }
    }

    impl Real for f32 {
        fn to_json(self) -> Value {
            if self.is_finite() {
                json!(self)
            } else {
                f64::from(self).to_json()
            }
        }
    }
}

/// A flat row-major buffer as nested JSON rows of `width`.
fn rows<F: Real>(data: &[F], width: usize) -> Value {
    Value::Array(
        data.chunks(width)
            .map(|r| Value::Array(r.iter().map(|x| x.to_json()).collect()))
            .collect(),
    )
}

fn flat<F: Real>(data: &[F]) -> Value {
    Value::Array(data.iter().map(|x| x.to_json()).collect())
}

/// `n` probability vectors of length `a`, in f64.
fn prob_rows(rng: &mut ChaCha8Rng, n: usize, a: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(n * a);
    for _ in 0..n {
        let row: Vec<f64> = (0..a).map(|_| rng.gen_range(0.01..1.0)).collect();
        let s: f64 = row.iter().sum();
        v.extend(row.iter().map(|x| x / s));
    }
    v
}

fn concepts(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let dim = 3;
    let centres = [[0.0f32, 0.0, 0.0], [4.0, 40.0, -1.0], [-3.0, 10.0, 2.0]];
    let sample = |rng: &mut ChaCha8Rng, n: usize| -> Vec<f32> {
        (0..n)
            .flat_map(|i| {
                let c = centres[i % 3];
                [
                    c[0] + rng.gen_range(-1.0f32..1.0),
                    c[1] + rng.gen_range(-8.0f32..8.0),
                    c[2] + rng.gen_range(-0.5f32..0.5),
                ]
            })
            .collect()
    };
    let states = sample(rng, 120);
    let queries = sample(rng, 10);
    let refit_states = sample(rng, 90);
    let mut cases = Vec::new();
    for (n_concepts, seed, standardise) in [(4usize, 7u64, true), (3, 11, false)] {
        let params = KMeansConceptParams::new(n_concepts)
            .seed(seed)
            .standardise(standardise);
        let map = core("concepts.fit", params.fit(&states, dim))?;
        let mut labels = vec![0usize; 120];
        core(
            "concepts.assign_batch",
            map.assign_batch(&states, &mut labels),
        )?;
        let assigned = queries
            .chunks(dim)
            .map(|q| map.assign(q))
            .collect::<Result<Vec<_>, _>>();
        let assigned = core("concepts.assign", assigned)?;
        let centroids: Vec<f32> = (0..n_concepts)
            .flat_map(|k| map.centroid(k).to_vec())
            .collect();
        let refit_params = KMeansConceptParams::new(3).seed(seed + 1);
        let (refit, remap) = core("concepts.refit", map.refit(&refit_states, &refit_params))?;
        let refit_centroids: Vec<f32> = (0..3).flat_map(|k| refit.centroid(k).to_vec()).collect();
        cases.push(json!({
            "n_concepts": n_concepts,
            "seed": seed,
            "standardise": standardise,
            "centroids": rows(&centroids, dim),
            "weights": flat(map.weights()),
            "inertia": map.inertia(),
            "labels": labels,
            "assigned": assigned,
            "refit": {
                "n_concepts": 3,
                "seed": seed + 1,
                "centroids": rows(&refit_centroids, dim),
                "new_to_old": remap.new_to_old,
                "old_to_new": remap.old_to_new,
            },
        }));
    }
    Ok(json!({
        "states": rows(&states, dim),
        "queries": rows(&queries, dim),
        "refit_states": rows(&refit_states, dim),
        "cases": cases,
    }))
}

fn discrete_belief(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let (k, a) = (3usize, 4usize);
    let concepts: Vec<usize> = (0..60).map(|_| rng.gen_range(0..k - 1)).collect();
    let actions: Vec<usize> = (0..60).map(|_| rng.gen_range(0..a)).collect();
    let mut cases = Vec::new();
    for (pseudo_count, forgetting) in [(0.0, 1.0), (0.5, 1.0), (0.0, 0.9)] {
        let mut b = core(
            "discrete.build",
            DiscreteBeliefParams::new(k, a)
                .pseudo_count(pseudo_count)
                .forgetting(forgetting)
                .build(),
        )?;
        core("discrete.update_batch", b.update_batch(&concepts, &actions))?;
        let probs: Vec<f64> = (0..k)
            .flat_map(|c| (0..a).map(move |x| (c, x)))
            .map(|(c, x)| b.prob(c, x))
            .collect();
        let counts: Vec<f64> = (0..k).flat_map(|c| b.counts(c).to_vec()).collect();
        cases.push(json!({
            "pseudo_count": pseudo_count,
            "forgetting": forgetting,
            "probs": rows(&probs, a),
            "counts": rows(&counts, a),
        }));
    }
    Ok(json!({
        "n_concepts": k,
        "n_actions": a,
        "concepts": concepts,
        "actions": actions,
        "cases": cases,
    }))
}

fn gaussian_belief(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let (k, d, n) = (3usize, 2usize, 20usize);
    let concepts: Vec<usize> = (0..n).map(|_| rng.gen_range(0..k)).collect();
    let mu: Vec<f64> = (0..n * d).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let var: Vec<f64> = (0..n * d).map(|_| rng.gen_range(0.05..0.8)).collect();
    let mu32: Vec<f32> = mu.iter().map(|&x| x as f32).collect();
    let var32: Vec<f32> = var.iter().map(|&x| x as f32).collect();
    let fixes = [
        ("none", VarianceFix::None),
        ("precision_decay", VarianceFix::PrecisionDecay { rho: 0.9 }),
        ("variance_floor", VarianceFix::Floor { min_var: 0.05 }),
    ];
    let mut cases = Vec::new();
    for (name, fix) in fixes {
        let mut one = core("gaussian.new", GaussianBelief::new(k, d, fix))?;
        for (i, &c) in concepts.iter().enumerate() {
            let r = i * d..(i + 1) * d;
            core("gaussian.update", one.update(c, &mu[r.clone()], &var[r]))?;
        }
        let mut batch = core("gaussian.new", GaussianBelief::new(k, d, fix))?;
        core(
            "gaussian.update_from_batch",
            batch.update_from_batch(&concepts, &mu32, &var32),
        )?;
        let table = |g: &GaussianBelief, mean: bool| -> Vec<f64> {
            (0..k)
                .flat_map(|c| if mean { g.mean(c) } else { g.var(c) }.to_vec())
                .collect()
        };
        let fix_value = match fix {
            VarianceFix::None => Value::Null,
            VarianceFix::PrecisionDecay { rho } => json!(rho),
            VarianceFix::Floor { min_var } => json!(min_var),
        };
        cases.push(json!({
            "fix": name,
            "fix_value": fix_value,
            "means": rows(&table(&one, true), d),
            "variances": rows(&table(&one, false), d),
            "batch_means": rows(&table(&batch, true), d),
            "batch_variances": rows(&table(&batch, false), d),
        }));
    }
    Ok(json!({
        "n_concepts": k,
        "action_dim": d,
        "concepts": concepts,
        "mu": rows(&mu, d),
        "var": rows(&var, d),
        "cases": cases,
    }))
}

fn directional_belief(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let (k, d, n) = (3usize, 3usize, 25usize);
    let concepts: Vec<usize> = (0..n).map(|_| rng.gen_range(0..k)).collect();
    let mut g: Vec<f32> = (0..n * d).map(|_| rng.gen_range(-2.0f32..2.0)).collect();
    g[3 * d..4 * d].iter_mut().for_each(|x| *x = 0.0); // a zero gradient is skipped
    let mut cases = Vec::new();
    for raw in [false, true] {
        let mut b = core("directional.new", DirectionalBelief::new(k, d, 0.3))?;
        if raw {
            b = b.with_raw_gradient();
        }
        for (&c, row) in concepts.iter().zip(g.chunks(d)) {
            core("directional.update", b.update(c, row))?;
        }
        let dirs: Vec<f32> = (0..k).flat_map(|c| b.direction(c).to_vec()).collect();
        cases.push(json!({ "raw_gradient": raw, "directions": rows(&dirs, d) }));
    }
    Ok(json!({
        "n_concepts": k,
        "action_dim": d,
        "eta": 0.3f32,
        "concepts": concepts,
        "g": rows(&g, d),
        "cases": cases,
    }))
}

fn fusion_values(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let (n, a) = (6usize, 4usize);
    let z = prob_rows(rng, n, a);
    let b = prob_rows(rng, n, a);
    let fused = core("fuse", fusion::fuse(&z, &b, 0.3))?;
    let z32: Vec<f32> = z.iter().map(|&x| x as f32).collect();
    let b32: Vec<f32> = b.iter().map(|&x| x as f32).collect();
    let fused32 = core("fuse f32", fusion::fuse(&z32, &b32, 0.3f32))?;
    let mut q: Vec<f64> = (0..n * a).map(|_| rng.gen_range(-5.0..5.0)).collect();
    q[1] = f64::NEG_INFINITY;
    let mut p = fused.clone();
    p[0] += p[1]; // zero mass on the -inf entry: it must not poison the sum
    p[1] = 0.0;
    let expectation: Vec<f64> = p
        .chunks(a)
        .zip(q.chunks(a))
        .map(|(pr, qr)| fusion::expectation(pr, qr))
        .collect();

    let d = 2usize;
    let draw = |rng: &mut ChaCha8Rng, lo: f32, hi: f32| -> Vec<f32> {
        (0..n * d).map(|_| rng.gen_range(lo..hi)).collect()
    };
    let (mu_pi, var_pi, mu_b, var_b) = (
        draw(rng, -1.0, 1.0),
        draw(rng, 0.1, 1.0),
        draw(rng, -1.0, 1.0),
        draw(rng, 0.1, 1.0),
    );
    let (mut mu_out, mut var_out) = (vec![0.0f32; n * d], vec![0.0f32; n * d]);
    core(
        "fuse_gaussian",
        gaussian::fuse_gaussian_into(
            &mu_pi,
            &var_pi,
            &mu_b,
            &var_b,
            0.4,
            &mut mu_out,
            &mut var_out,
        ),
    )?;

    let dd = 3usize;
    let mut g: Vec<f32> = (0..n * dd).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
    g[..dd].iter_mut().for_each(|x| *x = 0.0); // zero gradient: beta 0, zero step
    let mut bel: Vec<f32> = (0..n * dd).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
    bel.chunks_mut(dd).for_each(directional::normalise_in_place);
    let act: Vec<f32> = (0..n * dd).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
    let c = 0.5f32;
    let mut step = vec![0.0f32; n * dd];
    let mut coefficient = Vec::new();
    let mut step_beta = Vec::new();
    for ((gr, br), o) in g.chunks(dd).zip(bel.chunks(dd)).zip(step.chunks_mut(dd)) {
        coefficient.push(directional::fusion_coefficient(br, gr));
        step_beta.push(directional::directional_step(gr, br, c, o));
    }
    let mut blended = vec![0.0f32; n * dd];
    directional::blend_action(&act, &step, &mut blended);

    Ok(json!({
        "fuse": {
            "z": rows(&z, a), "b": rows(&b, a), "beta": 0.3,
            "fused": rows(&fused, a), "fused_f32": rows(&fused32, a),
        },
        "expectation": { "p": rows(&p, a), "q": rows(&q, a), "values": flat(&expectation) },
        "gaussian": {
            "mu_pi": rows(&mu_pi, d), "var_pi": rows(&var_pi, d),
            "mu_b": rows(&mu_b, d), "var_b": rows(&var_b, d), "beta": 0.4f32,
            "mu": rows(&mu_out, d), "var": rows(&var_out, d),
        },
        "directional": {
            "g": rows(&g, dd), "b": rows(&bel, dd), "a": rows(&act, dd), "c": c,
            "coefficient": flat(&coefficient), "step": rows(&step, dd),
            "step_beta": flat(&step_beta), "blended": rows(&blended, dd),
        },
    }))
}

fn schedules() -> Result<Value, ReferenceError> {
    let ts = [0u64, 1, 50, 100, 1_000, 20_000, 49_750, 100_000];
    let built = [
        ("constant", vec![0.2], BetaSchedule::constant(0.2)),
        (
            "linear",
            vec![0.0, 0.25, 49_750.0],
            BetaSchedule::linear(0.0, 0.25, 49_750),
        ),
        (
            "linear",
            vec![0.5, 0.1, 100.0],
            BetaSchedule::linear(0.5, 0.1, 100),
        ),
        (
            "exponential",
            vec![0.0, 0.3, 10.0],
            BetaSchedule::exponential(0.0, 0.3, 10.0),
        ),
    ];
    let mut cases = Vec::new();
    for (kind, args, s) in built {
        let s = core("beta schedule", s)?;
        let values: Vec<f64> = ts.iter().map(|&t| s.value(t)).collect();
        cases.push(json!({
            "kind": kind, "args": args, "values": values,
            "limit": s.limit(), "is_zero": s.is_zero(),
        }));
    }
    Ok(json!({ "t": ts, "cases": cases }))
}

/// Each operator on a batch of rows in one float type.
fn smoothed<F: num_traits::Float + Real>(q: &[F], a: usize) -> Result<Value, ReferenceError> {
    let ops: [(&str, Smoothing, f64); 6] = [
        ("greedy", Smoothing::Greedy, 1.0),
        ("softmax", Smoothing::Softmax, 0.5),
        ("top_k_softmax", Smoothing::TopKSoftmax { k: 2 }, 0.1),
        ("top_k_softmax", Smoothing::TopKSoftmax { k: 3 }, 2.0),
        ("clipped_max", Smoothing::ClippedMax, 0.2),
        ("softmax", Smoothing::Softmax, 10.0),
    ];
    let mut cases = Vec::new();
    for (name, op, tau) in ops {
        let mut out = vec![F::zero(); q.len()];
        let t = F::from(tau).unwrap_or_else(F::nan);
        for (qr, o) in q.chunks(a).zip(out.chunks_mut(a)) {
            core("smoothing", op.apply(qr, t, o))?;
        }
        let k = match op {
            Smoothing::TopKSoftmax { k } => json!(k),
            _ => Value::Null,
        };
        cases.push(json!({ "op": name, "k": k, "tau": tau, "out": rows(&out, a) }));
    }
    let index_set = [0usize, 2, 4];
    let mut out = vec![F::zero(); q.len()];
    for (qr, o) in q.chunks(a).zip(out.chunks_mut(a)) {
        core(
            "clipped_softmax",
            smoothing::clipped_softmax(qr, F::one(), &index_set, o),
        )?;
    }
    cases.push(json!({
        "op": "clipped_softmax", "index_set": index_set, "tau": 1.0, "out": rows(&out, a),
    }));
    Ok(Value::Array(cases))
}

fn smoothing_values(rng: &mut ChaCha8Rng) -> Result<Value, ReferenceError> {
    let (n, a) = (8usize, 5usize);
    let mut q: Vec<f64> = (0..n * a).map(|_| rng.gen_range(-3.0..3.0)).collect();
    // Rows with the edge cases of docs/method.md §3.4.
    q[a..2 * a].copy_from_slice(&[1.0, 2.0, 2.0, 2.0, 0.0]); // ties
    q[2 * a + 1] = f64::NEG_INFINITY;
    q[3 * a..4 * a].copy_from_slice(&[f64::INFINITY, 0.0, f64::INFINITY, -1.0, 0.0]);
    q[4 * a..5 * a].fill(f64::NEG_INFINITY);
    let q32: Vec<f32> = q.iter().map(|&x| x as f32).collect();
    Ok(json!({
        "q": rows(&q, a),
        "float64": smoothed(&q, a)?,
        "float32": smoothed(&q32, a)?,
    }))
}

/// The message of a call that must fail ("" if it did not).
fn msg<T, E: std::fmt::Display>(r: Result<T, E>) -> String {
    r.err().map(|e| e.to_string()).unwrap_or_default()
}

/// The messages of a few invalid calls (the Python ValueError must carry them).
fn errors() -> Value {
    let mut out = [0.0f64; 2];
    json!({
        "top_k_too_large": msg(smoothing::top_k_softmax(&[0.0, 1.0], 3, 1.0, &mut out)),
        "softmax_tau_zero": msg(smoothing::softmax(&[0.0, 1.0], 0.0, &mut out)),
        "softmax_nan": msg(smoothing::softmax(&[0.0, f64::NAN], 1.0, &mut out)),
        "fuse_beta": msg(fusion::fuse(&[0.5, 0.5], &[0.5, 0.5], 1.5)),
        "discrete_zero_actions": msg(DiscreteBeliefParams::new(2, 0).build()),
        "discrete_forgetting": msg(DiscreteBeliefParams::new(2, 2).forgetting(0.0).build()),
        "kmeans_too_many": msg(KMeansConceptParams::new(5).fit(&[0.0, 1.0, 2.0, 3.0], 1)),
        "kmeans_nan": msg(KMeansConceptParams::new(1).fit(&[0.0, f32::NAN, 2.0, 3.0], 2)),
        "gaussian_var_zero": msg(GaussianBelief::new(1, 1, VarianceFix::None)
            .and_then(|mut g| g.update(0, &[0.0], &[0.0]))),
        "directional_eta": msg(DirectionalBelief::new(1, 1, 1.5)),
        "beta_steps": msg(BetaSchedule::linear(0.0, 0.5, 0)),
    })
}

/// Every reference value, deterministic (seeded) and independent of the machine.
pub fn reference() -> Result<Value, ReferenceError> {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    Ok(json!({
        "about": "generated by python/reference (cargo test -p hirl-core-reference); do not edit",
        "concepts": concepts(&mut rng)?,
        "discrete_belief": discrete_belief(&mut rng)?,
        "gaussian_belief": gaussian_belief(&mut rng)?,
        "directional_belief": directional_belief(&mut rng)?,
        "fusion": fusion_values(&mut rng)?,
        "schedules": schedules()?,
        "smoothing": smoothing_values(&mut rng)?,
        "errors": errors(),
    }))
}
