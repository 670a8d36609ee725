# Type stubs of the Rust extension hirl_core._native (python/src/*.rs).
# Each docstring here is the runtime one (tests/test_stubs.py checks that they
# agree and that every runtime name has a stub).

from typing import Literal, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
__all__ = [
    "BetaSchedule",
    "DirectionalBelief",
    "DiscreteBelief",
    "GaussianBelief",
    "KMeansConcepts",
    "__version__",
    "blend_action",
    "clipped_max",
    "clipped_softmax",
    "directional_step",
    "expectation",
    "fuse",
    "fuse_gaussian",
    "fusion_coefficient",
    "greedy",
    "softmax",
    "top_k_softmax",
    "_restore",
]

# Real arrays: float32 in, float32 out; any other real dtype is computed in float64.
_Real = NDArray[np.float32] | NDArray[np.float64]

@final
class KMeansConcepts:
    """A partition of the state space into K concepts c(s) in {0..K-1}: K-means
    (linfa, k-means++ initialisation) on features standardised with the
    fitting sample's mean and std, and the nearest centroid in that metric
    (paper section 4.1; docs/method.md §3.1). Build one with
    `KMeansConcepts.fit`. States are float32 (other dtypes are cast).
    """

    @staticmethod
    def fit(
        states: ArrayLike,
        n_concepts: int,
        *,
        seed: int = 0,
        max_iter: int = 300,
        tolerance: float = 1e-4,
        n_runs: int = 1,
        standardise: bool = True,
        precision: Literal["f64", "f32"] = "f64",
    ) -> KMeansConcepts:
        """Fits `n_concepts` concepts to the states of `states`, an (n, dim) array
        (the agent's own warm-up states by default in hirl). Defaults are
        scikit-learn's KMeans ones: at most 300 Lloyd iterations, tolerance
        1e-4, one k-means++ run. `precision="f32"` runs the fit in f32 on the
        states in place (no f64 copy: half the memory, several times faster on
        image-sized states; centroids differ from the f64 fit's in their last
        bits). A ValueError names the problem: K = 0, K larger than the number
        of (distinct) states, a NaN or infinite state, a zero dimension, an
        unknown precision.
        """
    def assign(self, state: ArrayLike) -> int:
        """The concept c(s) of one state, a (dim,) array."""
    def assign_batch(self, states: ArrayLike) -> NDArray[np.int64]:
        """The concepts of a batch of states, an (n, dim) array; returns an (n,)
        int64 array.
        """
    def refit(
        self,
        states: ArrayLike,
        n_concepts: int,
        *,
        seed: int = 0,
        max_iter: int = 300,
        tolerance: float = 1e-4,
        n_runs: int = 1,
        standardise: bool = True,
        precision: Literal["f64", "f32"] = "f64",
    ) -> tuple[KMeansConcepts, NDArray[np.int64], NDArray[np.int64]]:
        """Fits a new map on `states` with the given parameters and relates its
        concepts to this map's by nearest centroid (docs/method.md §3.1,
        "Refits"). Returns (new_map, new_to_old, old_to_new); carry a belief
        over with `belief.remap(new_to_old)`.
        """
    @property
    def n_concepts(self) -> int:
        """Number of concepts K."""
    @property
    def dim(self) -> int:
        """State dimension."""
    @property
    def centroids(self) -> NDArray[np.float32]:
        """The centroids in raw state coordinates, a (K, dim) float32 array."""
    @property
    def weights(self) -> NDArray[np.float32]:
        """The per-feature weights 1 / std_j^2 of the assignment metric, (dim,) float32."""
    @property
    def inertia(self) -> float:
        """The K-means inertia at fit time: the mean over the fitting states of the
        squared standardised distance to the nearest centroid (linfa's definition).
        """

@final
class DiscreteBelief:
    """Paper eq. 3: b(a|k) = N(k, a) / sum_a' N(k, a'), the frequency of action a
    among the actions taken in states of concept k (HI-DQN, HI-PPO). A concept
    with no counts has the uniform belief 1/A. Options, both off by default as
    in the paper: a symmetric Dirichlet `pseudo_count` alpha >= 0,
    b(a|k) = (N(k,a) + alpha) / (N(k) + A alpha); a per-visit `forgetting`
    factor lambda in (0, 1] that scales concept k's counts before each count
    added to it (docs/method.md §3.2).
    """

    def __new__(
        cls,
        n_concepts: int,
        n_actions: int,
        *,
        pseudo_count: float = 0.0,
        forgetting: float = 1.0,
    ) -> DiscreteBelief: ...
    def update(self, concept: int, action: int) -> None:
        """Counts `action` taken in a state of concept `concept` (eq. 3)."""
    def update_batch(self, concepts: ArrayLike, actions: ArrayLike) -> None:
        """`update` for each pair of the 1-D integer arrays `concepts` and
        `actions`, in order. Every index is checked before any count changes.
        """
    def prob(self, concept: int, action: int) -> float:
        """b(action | concept)."""
    def probs(self, concept: int) -> NDArray[np.float64]:
        """b(. | concept), an (A,) float64 probability vector."""
    def probs_batch(self, concepts: ArrayLike) -> NDArray[np.float64]:
        """b(. | c) for each concept of the 1-D integer array `concepts`: an
        (n, A) float64 array (the belief rows of a replay batch's next states
        for the HI-Q target).
        """
    def counts(self, concept: int) -> NDArray[np.float64]:
        """The counts N(concept, .), an (A,) float64 array."""
    def remap(self, new_to_old: ArrayLike) -> DiscreteBelief:
        """The belief carried to a refitted concept map: new concept j takes the
        counts of old concept new_to_old[j] (see `KMeansConcepts.refit`).
        """
    @property
    def n_concepts(self) -> int:
        """Number of concepts K."""
    @property
    def n_actions(self) -> int:
        """Number of actions A."""
    @property
    def pseudo_count(self) -> float:
        """The Dirichlet pseudo-count alpha."""
    @property
    def forgetting(self) -> float:
        """The per-visit forgetting factor lambda (1 = none)."""

@final
class GaussianBelief:
    """Paper eq. 11 (HI-SAC): a Gaussian N(mu_e, var_e) per concept and action
    dimension, combined with the actor's N(mu_c, var_c) by the product of
    Gaussians, mu <- (var_c mu_e + var_e mu_c) / (var_c + var_e),
    var <- 1 / (1/var_c + 1/var_e); initially N(0, 1). Eq. 11 as written lets
    the variance collapse to 0; `precision_decay` rho in (0, 1) (the precision
    is multiplied by rho before each update) or `variance_floor` > 0 (the
    variance is raised to at least it after each update) are the two remedies
    of docs/method.md §3.7; at most one may be given.
    """

    def __new__(
        cls,
        n_concepts: int,
        action_dim: int,
        *,
        precision_decay: float | None = None,
        variance_floor: float | None = None,
    ) -> GaussianBelief: ...
    def update(self, concept: int, mu_c: ArrayLike, var_c: ArrayLike) -> None:
        """Eq. 11 for concept `concept` with the actor's mean `mu_c` and variance
        `var_c`, (d,) arrays (float64); every var_c must be > 0 and finite.
        """
    def update_batch(self, concepts: ArrayLike, mu: ArrayLike, var: ArrayLike) -> None:
        """The batch form used by HI-SAC (docs/method.md §3.7): for each concept
        present in the 1-D integer array `concepts`, the actor's means `mu` and
        variances `var` ((n, d) float32 arrays) are averaged over the rows of
        that concept and eq. 11 is applied once.
        """
    def mean(self, concept: int) -> NDArray[np.float64]:
        """The belief mean of `concept`, a (d,) float64 array."""
    def var(self, concept: int) -> NDArray[np.float64]:
        """The belief variance of `concept`, a (d,) float64 array."""
    @property
    def means(self) -> NDArray[np.float64]:
        """Every concept's mean, a (K, d) float64 array (index it with a batch's
        concepts to get the belief means of eq. 12).
        """
    @property
    def variances(self) -> NDArray[np.float64]:
        """Every concept's variance, a (K, d) float64 array."""
    def remap(self, new_to_old: ArrayLike) -> GaussianBelief:
        """The belief carried to a refitted concept map (see `KMeansConcepts.refit`)."""
    @property
    def n_concepts(self) -> int:
        """Number of concepts K."""
    @property
    def action_dim(self) -> int:
        """Action dimension d."""

@final
class DirectionalBelief:
    """The HI-TD3 directional belief (appendix, eq. `td3_update`): per concept a
    unit direction b_k <- normalise((1 - eta) b_k + eta g_hat), the EMA of the
    normalised action-gradients g_hat = grad_a min(Q1, Q2) / |.| of its states
    (docs/method.md §3.8; `raw_gradient=True` uses the raw gradient, as the
    paper's equation). b_k starts at 0; the first update sets it to g_hat; a
    zero gradient leaves it unchanged.
    """

    def __new__(
        cls, n_concepts: int, action_dim: int, eta: float, *, raw_gradient: bool = False
    ) -> DirectionalBelief: ...
    def update(self, concept: int, g: ArrayLike) -> None:
        """One EMA step of concept `concept` towards the gradient `g`, a (d,)
        float32 array.
        """
    def update_batch(self, concepts: ArrayLike, g: ArrayLike) -> None:
        """`update` for each row of the (n, d) gradients `g` with the concept of
        the same row of the 1-D integer array `concepts`, in order.
        """
    def direction(self, concept: int) -> NDArray[np.float32]:
        """The direction of `concept`, a (d,) float32 array (zero until its first update)."""
    @property
    def directions(self) -> NDArray[np.float32]:
        """Every concept's direction, a (K, d) float32 array."""
    def remap(self, new_to_old: ArrayLike) -> DirectionalBelief:
        """The belief carried to a refitted concept map (see `KMeansConcepts.refit`)."""
    @property
    def n_concepts(self) -> int:
        """Number of concepts K."""
    @property
    def action_dim(self) -> int:
        """Action dimension d."""

@final
class BetaSchedule:
    """A monotone schedule for beta_t in [0, 1] with limit beta_star (paper eq. 2:
    B = (1 - beta_t) Z + beta_t b). Build one with `BetaSchedule.constant`,
    `BetaSchedule.linear` or `BetaSchedule.exponential`; the unit of t is the
    caller's (learner updates for HI-DQN, minibatch updates for HI-PPO, as in
    the authors' code). The authors' HI-DQN schedule min(t / 199000, 0.25) is
    `BetaSchedule.linear(0.0, 0.25, 49_750)`.
    """

    @staticmethod
    def constant(beta: float) -> BetaSchedule:
        """beta_t = beta for every t; `beta` in [0, 1]."""
    @staticmethod
    def linear(start: float, end: float, steps: int) -> BetaSchedule:
        """beta_t = start + (end - start) * min(t / steps, 1): a ramp up
        (end > start) or down (end < start), then constant at end. `start`
        and `end` in [0, 1], `steps` >= 1.
        """
    @staticmethod
    def exponential(start: float, end: float, timescale: float) -> BetaSchedule:
        """beta_t = end + (start - end) * exp(-t / timescale): an exponential
        approach to `end` from either side. `start` and `end` in [0, 1],
        `timescale` > 0.
        """
    @overload
    def value(self, t: int) -> float:
        """beta_t at step `t` (a non-negative int: a float is returned), or at
        every step of an integer array (a float64 array of its shape is returned).
        """
    @overload
    def value(self, t: ArrayLike) -> NDArray[np.float64]: ...
    @property
    def limit(self) -> float:
        """The limit beta_star = lim_{t -> inf} beta_t."""
    @property
    def is_zero(self) -> bool:
        """True when beta_t = 0 for every t (the HI agent reduces to its baseline's
        update with the smoothed target).
        """
    @property
    def kind(self) -> str:
        """"constant", "linear" or "exponential"."""

def fuse(z: ArrayLike, b: ArrayLike, beta: float) -> _Real:
    """Paper eq. 2: B(.|s) = (1 - beta) Z(.|s) + beta b(.|c(s)), elementwise over
    arrays `z` and `b` of the same shape (the last axis holds the actions; any
    leading axes are a batch). `beta` must be in [0, 1]. If every row of `z`
    and `b` is a probability vector, so is every row of the result. float32
    inputs give float32, anything else float64.
    """

def expectation(p: ArrayLike, q: ArrayLike) -> float | _Real:
    """sum_a p(a) q(a) over the last axis: the smoothed backup of the HI-Q
    target y = r + gamma sum_a B(a|s') Q(s', a) (docs/method.md §3.5). An
    action with p(a) = 0 contributes nothing, even where q(a) = -inf. Returns a
    float for 1-D input, else an array of the leading shape.
    """

def fuse_gaussian(
    mu_pi: ArrayLike, var_pi: ArrayLike, mu_b: ArrayLike, var_b: ArrayLike, beta: float
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Paper eq. 12 (HI-SAC): the fused mean and variance
    mu_B = (1 - beta) mu_pi + beta mu_b, var_B = (1 - beta) var_pi + beta var_b,
    elementwise over float32 arrays of one shape. This is a moment
    interpolation, not the mixture of the two Gaussians: eq. 13 samples from
    N(mu_B, var_B). Returns (mu_B, var_B).
    """

def fusion_coefficient(b: ArrayLike, g: ArrayLike) -> float | NDArray[np.float32]:
    """HI-TD3 similarity weight (appendix, eq. `td3_beta`): beta =
    clamp(b . g_hat, 0, 1) per row, with g_hat = g / |g| and `b` the unit
    belief direction of the state's concept; 0 for a zero gradient. Returns a
    float for 1-D input, else an array of the leading shape.
    """

def directional_step(
    g: ArrayLike, b: ArrayLike, c: float
) -> tuple[NDArray[np.float32], float | NDArray[np.float32]]:
    """HI-TD3 fused direction (appendix, eq. `td3_belief`): per row,
    B = c * normalise((1 - beta) g_hat + beta b) with beta from
    `fusion_coefficient(b, g)`. Returns (B, beta): B with the shape of `g`,
    beta a float for 1-D input, else an array of the leading shape.
    """

def blend_action(a: ArrayLike, step: ArrayLike) -> NDArray[np.float32]:
    """HI-TD3 blended action (appendix, eq. `td3_blend`):
    a_blend = clamp(a + step, -1, 1), elementwise over float32 arrays of one shape.
    """

def greedy(q: ArrayLike) -> _Real:
    """One-hot on the argmax of each row of `q` (DQN's max backup; the first index
    on ties, as numpy.argmax).
    """

def softmax(q: ArrayLike, tau: float) -> _Real:
    """exp(Q(a)/tau) / sum_b exp(Q(b)/tau) over each row of `q` (appendix table
    "Smoothing strategies"), computed with the maximum subtracted. -inf entries
    get 0; a row whose maximum is +inf is uniform over its +inf entries; an
    all -inf row is uniform. `tau` must be finite and > 0.
    """

def top_k_softmax(q: ArrayLike, k: int, tau: float) -> _Real:
    """Paper eq. 6: the softmax at temperature `tau` over the `k` largest
    Q-values of each row, 0 elsewhere (ties at the k-th place go to the lower
    index). The authors' HI-DQN uses k = 2 on the target network's Q(s', .).
    `k` must be in 1..=A.
    """

def clipped_max(q: ArrayLike, tau: float) -> _Real:
    """1 - tau on the argmax of each row, tau / (A - 1) on every other action
    (appendix table "Smoothing strategies"); `tau` in [0, 1]; [1] when A = 1.
    """

def clipped_softmax(q: ArrayLike, tau: float, index_set: ArrayLike) -> _Real:
    """The softmax at temperature `tau` over the actions in `index_set`, 0
    outside (appendix table "Smoothing strategies": the clipped softmax with
    inverse temperature 1/tau). The same index set is used for every row.
    """

def _restore(kind: str, state: str) -> object:
    """Rebuilds a pickled object (the inverse of the classes' `__reduce__`)."""
