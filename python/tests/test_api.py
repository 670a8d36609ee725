"""Behaviour of the bindings beyond the reference values: dtypes, batch shapes,
array layouts, argument checks (ValueError with the Rust message) and the
invariants of docs/method.md (probability vectors, atomic batch updates),
pickling."""

import pickle
from copy import deepcopy

import numpy as np
import pytest

import hirl_core as hc

RNG = np.random.default_rng(7)
Q = RNG.normal(size=(6, 5))


class ArrayWrapper:
    """An object with __array__, as a CPU torch tensor."""

    def __init__(self, a):
        self.a = a

    def __array__(self, dtype=None, copy=None):
        return self.a if dtype is None else self.a.astype(dtype)


def test_float32_stays_float32_and_everything_else_is_float64():
    assert hc.softmax(Q.astype(np.float32), 1.0).dtype == np.float32
    assert hc.softmax(Q, 1.0).dtype == np.float64
    assert hc.softmax([[1, 2, 3]], 1.0).dtype == np.float64  # ints, from a list
    mixed = hc.fuse(np.full(3, 1 / 3, np.float32), np.full(3, 1 / 3), 0.5)
    assert mixed.dtype == np.float64


@pytest.mark.parametrize(
    "op",
    [
        lambda q: hc.greedy(q),
        lambda q: hc.softmax(q, 0.7),
        lambda q: hc.top_k_softmax(q, 2, 0.3),
        lambda q: hc.clipped_max(q, 0.1),
        lambda q: hc.clipped_softmax(q, 0.5, [1, 3, 4]),
    ],
)
def test_smoothing_rows_are_probability_vectors_in_any_batch_shape(op):
    out = op(Q)
    assert out.shape == Q.shape
    np.testing.assert_allclose(out.sum(axis=-1), 1.0, rtol=1e-12)
    assert (out >= 0).all()
    rowwise = np.stack([op(row) for row in Q])
    np.testing.assert_array_equal(out, rowwise)
    np.testing.assert_array_equal(op(Q.reshape(2, 3, 5)), out.reshape(2, 3, 5))


def test_top_k_puts_mass_on_the_k_largest_only():
    out = hc.top_k_softmax(Q, 2, 0.5)
    top2 = np.argsort(-Q, axis=1, kind="stable")[:, :2]
    mask = np.zeros_like(Q, dtype=bool)
    np.put_along_axis(mask, top2, True, axis=1)
    assert (out[~mask] == 0).all() and (out[mask] > 0).all()
    np.testing.assert_array_equal(hc.greedy(Q).argmax(axis=1), Q.argmax(axis=1))


def test_layouts_and_array_likes_give_the_same_values():
    base = np.ascontiguousarray(Q[:, ::2])
    np.testing.assert_array_equal(hc.softmax(Q[:, ::2], 0.5), hc.softmax(base, 0.5))
    np.testing.assert_array_equal(hc.softmax(base.T.copy().T, 0.5), hc.softmax(base, 0.5))
    np.testing.assert_array_equal(hc.softmax(ArrayWrapper(base), 0.5), hc.softmax(base, 0.5))
    np.testing.assert_array_equal(hc.softmax(base.tolist(), 0.5), hc.softmax(base, 0.5))


def test_fusion_of_probability_vectors_is_a_probability_vector():
    z = hc.softmax(Q, 1.0)
    b = hc.softmax(RNG.normal(size=Q.shape), 1.0)
    for beta in (0.0, 0.25, 1.0):
        fused = hc.fuse(z, b, beta)
        np.testing.assert_allclose(fused, (1 - beta) * z + beta * b, rtol=1e-15)
        np.testing.assert_allclose(fused.sum(axis=1), 1.0, rtol=1e-12)


def test_expectation_ignores_zero_mass_on_minus_infinity():
    assert hc.expectation([1.0, 0.0], [2.0, -np.inf]) == 2.0
    e = hc.expectation(np.full((4, 3), 1 / 3), np.ones((4, 3)))
    assert e.shape == (4,)
    np.testing.assert_allclose(e, 1.0)


def test_empty_batches_and_empty_action_sets():
    assert hc.softmax(np.zeros((0, 4)), 1.0).shape == (0, 4)
    assert hc.DiscreteBelief(2, 3).probs_batch(np.array([], dtype=np.int64)).shape == (0, 3)
    with pytest.raises(ValueError, match="q is empty"):
        hc.softmax(np.zeros((2, 0)), 1.0)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: hc.softmax(5.0, 1.0), "at least one dimension"),
        (lambda: hc.softmax(["a", "b"], 1.0), "must hold real numbers"),
        (lambda: hc.fuse([0.5, 0.5], [1.0, 0.0, 0.0], 0.5), "b has shape"),
        (lambda: hc.top_k_softmax([1.0, 2.0], -1, 1.0), "k = -1 is negative"),
        (lambda: hc.clipped_softmax([1.0, 2.0], 1.0, [0, 5]), "index_set"),
        (lambda: hc.clipped_max([1.0, 2.0], 1.5), "tau = 1.5"),
        (lambda: hc.fuse_gaussian([0.0], [1.0], [0.0, 1.0], [1.0], 0.5), "mu_b has shape"),
        (lambda: hc.KMeansConcepts.fit(np.zeros(10), 2), "states must be a 2-D array"),
        (lambda: hc.KMeansConcepts.fit(np.zeros((10, 2)), 0), "n_concepts = 0"),
        (lambda: hc.DiscreteBelief(2, 2).update(0, 2), "action = 2 is out of range 0..2"),
        (lambda: hc.DiscreteBelief(2, 2).prob(3, 0), "concept = 3 is out of range 0..2"),
        (lambda: hc.DiscreteBelief(2, 2).update_batch([0.0], [1]), "concept must hold integers"),
        (lambda: hc.DiscreteBelief(2, 2).update_batch([0, 1], [1]), "length mismatch"),
        (lambda: hc.GaussianBelief(2, 1, precision_decay=0.9, variance_floor=0.1), "at most one"),
        (lambda: hc.GaussianBelief(2, 1, precision_decay=1.0), "precision_decay"),
        (lambda: hc.GaussianBelief(2, 2).update_batch([0], [[0.0]], [[1.0]]), "mu has shape"),
        (lambda: hc.DirectionalBelief(2, 2, 0.5).update(0, [1.0]), "g has length 1"),
        (lambda: hc.BetaSchedule.constant(1.2), "beta = 1.2"),
        (lambda: hc.BetaSchedule.exponential(0.0, 0.5, 0.0), "beta_timescale"),
        (lambda: hc.BetaSchedule.constant(0.1).value(-1), "t = -1 is negative"),
    ],
)
def test_bad_arguments_are_value_errors_naming_the_problem(call, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(".", r"\.")):
        call()


def test_batch_updates_check_every_index_before_counting():
    b = hc.DiscreteBelief(2, 2)
    with pytest.raises(ValueError, match="concept = 7"):
        b.update_batch([0, 1, 7], [1, 1, 1])
    np.testing.assert_array_equal(b.counts(0), [0.0, 0.0])
    np.testing.assert_array_equal(b.probs(0), [0.5, 0.5])


def test_concepts_assign_like_the_nearest_standardised_centroid():
    states = RNG.normal(size=(300, 2)) * [1.0, 100.0]
    m = hc.KMeansConcepts.fit(states, 5, seed=3)
    std = states.astype(np.float32).std(axis=0)
    d = (((states[:, None, :] - m.centroids[None]) / std) ** 2).sum(axis=2)
    np.testing.assert_array_equal(m.assign_batch(states), d.argmin(axis=1))
    np.testing.assert_allclose(m.weights, 1 / std**2, rtol=1e-5)
    with pytest.raises(ValueError, match="state has length 3, expected 2"):
        m.assign([0.0, 1.0, 2.0])


def test_refit_carries_beliefs_by_nearest_centroid():
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    a = centres[np.arange(90) % 3] + RNG.normal(scale=0.3, size=(90, 2))
    old = hc.KMeansConcepts.fit(a, 3, seed=1)
    belief = hc.DiscreteBelief(3, 3)
    belief.update_batch(old.assign_batch(centres), [0, 1, 2])
    new, new_to_old, old_to_new = old.refit(a[::-1].copy(), 3, seed=5)
    carried = belief.remap(new_to_old)
    for centre, action in zip(centres, [0, 1, 2]):
        assert carried.probs(new.assign(centre))[action] == 1.0
    np.testing.assert_array_equal(old_to_new[new_to_old], np.arange(3))
    g = hc.GaussianBelief(3, 1).remap(new_to_old)
    assert g.n_concepts == 3
    assert hc.DirectionalBelief(3, 2, 0.1).remap([0, 0]).n_concepts == 2


def test_gaussian_belief_collapses_without_a_fix_and_not_with_one():
    plain = hc.GaussianBelief(1, 1)
    floor = hc.GaussianBelief(1, 1, variance_floor=0.05)
    for _ in range(2000):
        plain.update(0, [0.3], [0.2])
        floor.update(0, [0.3], [0.2])
    assert plain.var(0)[0] < 1e-3
    assert floor.var(0)[0] == 0.05


def test_directional_step_has_length_c_and_blend_is_clamped():
    g = RNG.normal(size=(5, 3)).astype(np.float32)
    b = g / np.linalg.norm(g, axis=1, keepdims=True)
    step, beta = hc.directional_step(g, b, 0.05)
    np.testing.assert_allclose(np.linalg.norm(step, axis=1), 0.05, rtol=1e-5)
    np.testing.assert_allclose(beta, 1.0, rtol=1e-6)
    out = hc.blend_action(np.full((5, 3), 0.99, np.float32), np.ones((5, 3), np.float32))
    assert (out == 1.0).all()


def test_beta_schedule_values_repr_and_equality():
    s = hc.BetaSchedule.linear(0.0, 0.25, 49_750)
    t = np.arange(0, 200_000, 997)
    np.testing.assert_allclose(s.value(t), np.minimum(t / 199_000, 0.25), rtol=1e-12)
    assert s.value(np.array([[0, 49_750]])).shape == (1, 2)
    assert repr(s) == "BetaSchedule.linear(0.0, 0.25, 49750)"
    assert s == hc.BetaSchedule.linear(0.0, 0.25, 49_750)
    assert s != hc.BetaSchedule.linear(0.0, 0.25, 100)
    down = hc.BetaSchedule.linear(0.5, 0.1, 10)
    assert down.value(0) == 0.5 and down.value(100) == pytest.approx(0.1)
    assert hc.BetaSchedule.constant(0.0).is_zero


def _fitted():
    states = RNG.normal(size=(200, 3))
    concepts = hc.KMeansConcepts.fit(states, 4, seed=2)
    discrete = hc.DiscreteBelief(4, 3, pseudo_count=0.5, forgetting=0.9)
    discrete.update_batch(concepts.assign_batch(states), RNG.integers(0, 3, size=200))
    gaussian = hc.GaussianBelief(4, 2, variance_floor=0.01)
    gaussian.update_batch(
        concepts.assign_batch(states),
        RNG.normal(size=(200, 2)).astype(np.float32),
        np.full((200, 2), 0.3, np.float32),
    )
    directional = hc.DirectionalBelief(4, 2, 0.2, raw_gradient=True)
    directional.update_batch(concepts.assign_batch(states), RNG.normal(size=(200, 2)))
    return states, concepts, discrete, gaussian, directional


def test_every_class_pickles_and_deep_copies_to_an_equal_object():
    states, concepts, discrete, gaussian, directional = _fitted()
    for obj in (concepts, discrete, gaussian, directional):
        for copy in (pickle.loads(pickle.dumps(obj)), deepcopy(obj)):
            assert type(copy) is type(obj) and repr(copy) == repr(obj)
    c = pickle.loads(pickle.dumps(concepts))
    np.testing.assert_array_equal(c.centroids, concepts.centroids)
    np.testing.assert_array_equal(c.assign_batch(states), concepts.assign_batch(states))
    d = pickle.loads(pickle.dumps(discrete))
    np.testing.assert_array_equal(d.probs_batch(range(4)), discrete.probs_batch(range(4)))
    d.update(0, 1)  # the copy is independent and keeps its options
    assert d.forgetting == 0.9 and not np.array_equal(d.counts(0), discrete.counts(0))
    g = pickle.loads(pickle.dumps(gaussian))
    np.testing.assert_array_equal(g.means, gaussian.means)
    np.testing.assert_array_equal(g.variances, gaussian.variances)
    r = pickle.loads(pickle.dumps(directional))
    np.testing.assert_array_equal(r.directions, directional.directions)
    for s in (
        hc.BetaSchedule.constant(0.2),
        hc.BetaSchedule.linear(0.5, 0.1, 100),
        hc.BetaSchedule.exponential(0.0, 0.3, 10.0),
    ):
        assert pickle.loads(pickle.dumps(s)) == s


@pytest.mark.parametrize(
    "kind, state, message",
    [
        ("DiscreteBelief", "{", "does not parse"),
        ("Nope", "{}", "unknown state kind"),
        ("KMeansConcepts", '{"n_concepts": 2, "dim": 2, "centroids": [0.0], "weights": [1.0, 1.0], "inertia": 0.0}', "centroids has length 1, expected 4"),
        ("KMeansConcepts", '{"n_concepts": 2, "dim": 0, "centroids": [], "weights": [], "inertia": 0.0}', "dim = 0"),
        ("DirectionalBelief", '{"n_concepts": 1, "dim": 1, "eta": 3.0, "normalise_gradient": true, "dirs": [0.0]}', "eta = 3"),
        ("BetaSchedule", '{"kind": "constant", "beta": 2.0}', "beta = 2"),
    ],
)
def test_damaged_pickled_states_are_value_errors(kind, state, message):
    restore = hc.DiscreteBelief(1, 1).__reduce__()[0]
    with pytest.raises(ValueError, match=message):
        restore(kind, state)


def test_f32_fit_finds_the_f64_fits_concepts_and_refuses_other_precisions():
    centres = np.array([[0.0, 0.0, 0.0], [8.0, 0.0, 1.0], [0.0, 8.0, -1.0], [8.0, 8.0, 0.0]])
    states = centres[np.arange(400) % 4] + RNG.normal(scale=0.5, size=(400, 3))
    f64 = hc.KMeansConcepts.fit(states, 4, seed=2)
    f32 = hc.KMeansConcepts.fit(states, 4, seed=2, precision="f32")
    a32, a64 = f32.assign_batch(states), f64.assign_batch(states)
    # The same partition, maybe numbered otherwise: each f32 concept is one f64 concept.
    perm = {int(k): int(a64[a32 == k][0]) for k in range(4)}
    assert sorted(perm.values()) == [0, 1, 2, 3]
    np.testing.assert_array_equal([perm[int(k)] for k in a32], a64)
    order = [perm[k] for k in range(4)]
    np.testing.assert_allclose(f32.centroids, f64.centroids[order], rtol=1e-4, atol=1e-4)
    new, _, _ = f64.refit(states, 4, seed=2, precision="f32")
    np.testing.assert_array_equal(new.assign_batch(states), f32.assign_batch(states))
    with pytest.raises(ValueError, match='precision must be "f64" or "f32", got "f16"'):
        hc.KMeansConcepts.fit(states, 4, precision="f16")
