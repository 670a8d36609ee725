"""The bindings give hirl-core's own values (tests/reference.json, written by
the Rust test python/reference/tests/fixture.rs) on the same inputs.

The Python calls run the same Rust code on the same float32/float64 inputs, so
values must agree to the last bit; integer outputs (concepts, remaps) exactly.
"""

import numpy as np
import pytest

import hirl_core as hc


def arr(x, dtype=np.float64):
    """A fixture array; the strings "inf", "-inf", "nan" become floats."""
    return np.array(x, dtype=dtype)


def same(got, want, dtype=np.float64):
    got = np.asarray(got)
    assert got.dtype == dtype, (got.dtype, dtype)
    np.testing.assert_array_equal(got, arr(want, dtype))


def test_concept_map_fit_assign_refit(ref):
    c = ref["concepts"]
    states = arr(c["states"], np.float32)
    for case in c["cases"]:
        m = hc.KMeansConcepts.fit(
            states, case["n_concepts"], seed=case["seed"], standardise=case["standardise"]
        )
        assert (m.n_concepts, m.dim) == (case["n_concepts"], 3)
        same(m.centroids, case["centroids"], np.float32)
        same(m.weights, case["weights"], np.float32)
        assert m.inertia == case["inertia"]
        same(m.assign_batch(states), case["labels"], np.int64)
        assert [m.assign(q) for q in arr(c["queries"], np.float32)] == case["assigned"]
        r = case["refit"]
        new, new_to_old, old_to_new = m.refit(
            arr(c["refit_states"], np.float32), r["n_concepts"], seed=r["seed"]
        )
        same(new.centroids, r["centroids"], np.float32)
        same(new_to_old, r["new_to_old"], np.int64)
        same(old_to_new, r["old_to_new"], np.int64)


def test_float64_states_are_cast_to_float32_as_in_rust(ref):
    c = ref["concepts"]
    case = c["cases"][0]
    m = hc.KMeansConcepts.fit(np.array(c["states"]), case["n_concepts"], seed=case["seed"])
    same(m.centroids, case["centroids"], np.float32)


def test_discrete_belief_counts_and_probs(ref):
    d = ref["discrete_belief"]
    for case in d["cases"]:
        b = hc.DiscreteBelief(
            d["n_concepts"],
            d["n_actions"],
            pseudo_count=case["pseudo_count"],
            forgetting=case["forgetting"],
        )
        b.update_batch(d["concepts"], d["actions"])
        same(b.probs_batch(np.arange(d["n_concepts"])), case["probs"])
        for k in range(d["n_concepts"]):
            same(b.probs(k), case["probs"][k])
            same(b.counts(k), case["counts"][k])
            assert b.prob(k, 1) == case["probs"][k][1]
        # One pair at a time gives the same counts as the batch.
        one = hc.DiscreteBelief(
            d["n_concepts"],
            d["n_actions"],
            pseudo_count=case["pseudo_count"],
            forgetting=case["forgetting"],
        )
        for k, a in zip(d["concepts"], d["actions"]):
            one.update(k, a)
        same(one.probs_batch(np.arange(d["n_concepts"])), case["probs"])


def _gaussian(g, case):
    kwargs = {}
    if case["fix"] != "none":
        kwargs[case["fix"]] = case["fix_value"]
    return hc.GaussianBelief(g["n_concepts"], g["action_dim"], **kwargs)


def test_gaussian_belief_eq11_single_and_batch(ref):
    g = ref["gaussian_belief"]
    mu, var = arr(g["mu"]), arr(g["var"])
    for case in g["cases"]:
        one = _gaussian(g, case)
        for k, m, v in zip(g["concepts"], mu, var):
            one.update(k, m, v)
        same(one.means, case["means"])
        same(one.variances, case["variances"])
        for k in range(g["n_concepts"]):
            same(one.mean(k), case["means"][k])
            same(one.var(k), case["variances"][k])
        batch = _gaussian(g, case)
        batch.update_batch(g["concepts"], mu.astype(np.float32), var.astype(np.float32))
        same(batch.means, case["batch_means"])
        same(batch.variances, case["batch_variances"])


def test_directional_belief_ema(ref):
    d = ref["directional_belief"]
    g = arr(d["g"], np.float32)
    for case in d["cases"]:
        b = hc.DirectionalBelief(
            d["n_concepts"], d["action_dim"], d["eta"], raw_gradient=case["raw_gradient"]
        )
        b.update_batch(d["concepts"], g)
        same(b.directions, case["directions"], np.float32)
        one = hc.DirectionalBelief(
            d["n_concepts"], d["action_dim"], d["eta"], raw_gradient=case["raw_gradient"]
        )
        for k, row in zip(d["concepts"], g):
            one.update(k, row)
        for k in range(d["n_concepts"]):
            same(one.direction(k), case["directions"][k], np.float32)


def test_fuse_and_expectation(ref):
    f = ref["fusion"]["fuse"]
    same(hc.fuse(arr(f["z"]), arr(f["b"]), f["beta"]), f["fused"])
    z32, b32 = arr(f["z"], np.float32), arr(f["b"], np.float32)
    same(hc.fuse(z32, b32, f["beta"]), f["fused_f32"], np.float32)
    for i in range(len(f["z"])):  # one row at a time
        same(hc.fuse(arr(f["z"][i]), arr(f["b"][i]), f["beta"]), f["fused"][i])
    e = ref["fusion"]["expectation"]
    same(hc.expectation(arr(e["p"]), arr(e["q"])), e["values"])
    assert hc.expectation(arr(e["p"][0]), arr(e["q"][0])) == e["values"][0]


def test_gaussian_fusion_eq12(ref):
    g = ref["fusion"]["gaussian"]
    mu, var = hc.fuse_gaussian(g["mu_pi"], g["var_pi"], g["mu_b"], g["var_b"], g["beta"])
    same(mu, g["mu"], np.float32)
    same(var, g["var"], np.float32)


def test_directional_fusion(ref):
    d = ref["fusion"]["directional"]
    g, b, a = (arr(d[x], np.float32) for x in ("g", "b", "a"))
    same(hc.fusion_coefficient(b, g), d["coefficient"], np.float32)
    step, beta = hc.directional_step(g, b, d["c"])
    same(step, d["step"], np.float32)
    same(beta, d["step_beta"], np.float32)
    same(hc.blend_action(a, step), d["blended"], np.float32)
    s0, b0 = hc.directional_step(g[1], b[1], d["c"])
    same(s0, d["step"][1], np.float32)
    assert b0 == np.float32(d["step_beta"][1])
    assert hc.fusion_coefficient(b[1], g[1]) == np.float32(d["coefficient"][1])


def test_beta_schedules(ref):
    s = ref["schedules"]
    t = np.array(s["t"])
    for case in s["cases"]:
        args = case["args"]
        if case["kind"] == "linear":
            args = [args[0], args[1], int(args[2])]
        sched = getattr(hc.BetaSchedule, case["kind"])(*args)
        assert sched.kind == case["kind"]
        same(sched.value(t), case["values"])
        assert [sched.value(int(x)) for x in t] == case["values"]
        assert sched.limit == case["limit"]
        assert sched.is_zero == case["is_zero"]


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_smoothing_operators(ref, dtype):
    sm = ref["smoothing"]
    q = arr(sm["q"], dtype)
    for case in sm[dtype]:
        op = case["op"]
        if op == "greedy":
            out = hc.greedy(q)
        elif op == "top_k_softmax":
            out = hc.top_k_softmax(q, case["k"], case["tau"])
        elif op == "clipped_softmax":
            out = hc.clipped_softmax(q, case["tau"], case["index_set"])
        else:
            out = getattr(hc, op)(q, case["tau"])
        same(out, case["out"], np.dtype(dtype))


def test_errors_carry_the_rust_message(ref):
    e = ref["errors"]
    cases = {
        "top_k_too_large": lambda: hc.top_k_softmax([0.0, 1.0], 3, 1.0),
        "softmax_tau_zero": lambda: hc.softmax([0.0, 1.0], 0.0),
        "softmax_nan": lambda: hc.softmax([0.0, float("nan")], 1.0),
        "fuse_beta": lambda: hc.fuse([0.5, 0.5], [0.5, 0.5], 1.5),
        "discrete_zero_actions": lambda: hc.DiscreteBelief(2, 0),
        "discrete_forgetting": lambda: hc.DiscreteBelief(2, 2, forgetting=0.0),
        "kmeans_too_many": lambda: hc.KMeansConcepts.fit([[0.0], [1.0], [2.0], [3.0]], 5),
        "kmeans_nan": lambda: hc.KMeansConcepts.fit([[0.0, float("nan")], [2.0, 3.0]], 1),
        "gaussian_var_zero": lambda: hc.GaussianBelief(1, 1).update(0, [0.0], [0.0]),
        "directional_eta": lambda: hc.DirectionalBelief(1, 1, 1.5),
        "beta_steps": lambda: hc.BetaSchedule.linear(0.0, 0.5, 0),
    }
    assert set(cases) == set(e)
    for name, call in cases.items():
        assert e[name], name
        with pytest.raises(ValueError) as info:
            call()
        assert str(info.value) == e[name], name
