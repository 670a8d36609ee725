"""The HI-RL layer of the hirl suite on NumPy arrays.

Bindings (pyo3) of the Rust crate ``hirl-core``: the concept map, the three
per-concept beliefs, fusion, the beta schedules and the smoothing operators of
"Conceptual Belief-Informed Reinforcement Learning" (HI-RL). Equation numbers
are the paper's as used in the hirl sources (docs/method.md §1.2 maps them to
the LaTeX labels).

- ``KMeansConcepts``: concepts c(s) (section 4.1): K-means fit, assignment.
- ``DiscreteBelief`` (eq. 3), ``GaussianBelief`` (eq. 11),
  ``DirectionalBelief`` (HI-TD3 EMA): the beliefs b_t(.|k).
- ``fuse`` (eq. 2), ``fuse_gaussian`` (eq. 12), ``fusion_coefficient``,
  ``directional_step``, ``blend_action`` (HI-TD3), ``expectation``.
- ``BetaSchedule``: beta_t of eq. 2.
- ``greedy``, ``softmax``, ``top_k_softmax`` (eq. 6), ``clipped_max``,
  ``clipped_softmax``: the smoothing operators of the HI-Q target.

Array functions treat the last axis as the action (or feature) axis and any
leading axes as a batch. Invalid arguments raise ``ValueError`` with the Rust
error's message.
"""

from ._native import (
    BetaSchedule,
    DirectionalBelief,
    DiscreteBelief,
    GaussianBelief,
    KMeansConcepts,
    __version__,
    blend_action,
    clipped_max,
    clipped_softmax,
    directional_step,
    expectation,
    fuse,
    fuse_gaussian,
    fusion_coefficient,
    greedy,
    softmax,
    top_k_softmax,
)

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
]
