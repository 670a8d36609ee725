//! Observation and action spaces (`Space`), mirroring Gymnasium 1.4.0
//! `spaces/discrete.py` (`Discrete(n)`, start 0) and `spaces/box.py`
//! (`Box(low, high)`, float32 bounds).

use rand::Rng;
use serde::{Deserialize, Serialize};

/// A Gymnasium space: `Discrete(n)` (values `0..n`) or a float32 `Box`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Space {
    /// Integers `0..n`.
    Discrete {
        /// Number of values.
        n: usize,
    },
    /// Vectors `x` with `low[i] <= x[i] <= high[i]` (bounds may be infinite).
    Box {
        /// Lower bounds.
        low: Vec<f32>,
        /// Upper bounds.
        high: Vec<f32>,
    },
}

impl Space {
    /// Checks `action` against this space, with Gymnasium's `Env` rules made
    /// strict: a discrete index in range; a continuous vector of the right
    /// length without NaN (its values are clipped later, as Gymnasium does);
    /// the right kind. `env` names the environment in the error.
    pub fn check_action(
        &self,
        env: &str,
        action: super::Action<'_>,
    ) -> Result<(), super::EnvError> {
        use super::{Action, EnvError};
        match (self, action) {
            (Space::Discrete { n }, Action::Discrete(a)) if a >= *n => {
                Err(EnvError::ActionOutOfRange {
                    env: env.to_string(),
                    action: a,
                    n: *n,
                })
            }
            (Space::Box { low, .. }, Action::Continuous(x)) if x.len() != low.len() => {
                Err(EnvError::ActionLength {
                    env: env.to_string(),
                    got: x.len(),
                    expected: low.len(),
                })
            }
            (Space::Box { .. }, Action::Continuous(x)) => match x.iter().position(|v| v.is_nan()) {
                Some(index) => Err(EnvError::NanAction {
                    env: env.to_string(),
                    index,
                }),
                None => Ok(()),
            },
            (Space::Discrete { .. }, Action::Discrete(_)) => Ok(()),
            (space, a) => Err(EnvError::ActionKind {
                env: env.to_string(),
                expected: if space.is_discrete() {
                    "discrete"
                } else {
                    "continuous"
                },
                got: a.kind(),
            }),
        }
    }

    /// Length of an element: 1 for `Discrete` (one integer), the number of
    /// components for `Box`.
    #[must_use]
    pub fn dim(&self) -> usize {
        match self {
            Space::Discrete { .. } => 1,
            Space::Box { low, .. } => low.len(),
        }
    }

    /// Number of discrete values (`None` for a `Box`).
    #[must_use]
    pub fn n(&self) -> Option<usize> {
        match self {
            Space::Discrete { n } => Some(*n),
            Space::Box { .. } => None,
        }
    }

    /// `true` for `Discrete`.
    #[must_use]
    pub fn is_discrete(&self) -> bool {
        matches!(self, Space::Discrete { .. })
    }

    /// Whether `x` lies in the space (Gymnasium `contains`). For `Discrete`,
    /// `x` must be one value that is a whole number in `0..n`.
    #[must_use]
    pub fn contains(&self, x: &[f32]) -> bool {
        match self {
            Space::Discrete { n } => {
                x.len() == 1 && x[0] >= 0.0 && x[0].fract() == 0.0 && (x[0] as f64) < *n as f64
            }
            Space::Box { low, high } => {
                x.len() == low.len()
                    && x.iter()
                        .zip(low.iter().zip(high))
                        .all(|(v, (l, h))| *v >= *l && *v <= *h)
            }
        }
    }

    /// Whether a discrete action lies in the space.
    #[must_use]
    pub fn contains_discrete(&self, a: usize) -> bool {
        matches!(self, Space::Discrete { n } if a < *n)
    }

    /// Draws an element with the caller's RNG (not Gymnasium's space RNG, so
    /// the values differ from `space.sample()`): an index in `0..n` (as one
    /// f32) for `Discrete`; for a `Box`, uniform in `[low, high)` per
    /// component. An unbounded side is replaced by "bound +- 1" (Gymnasium
    /// draws from a normal or exponential there; no classic action space is
    /// unbounded).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f32> {
        match self {
            Space::Discrete { n } => vec![rng.gen_range(0..(*n).max(1)) as f32],
            Space::Box { low, high } => low
                .iter()
                .zip(high)
                .map(|(&l, &h)| match (l.is_finite(), h.is_finite()) {
                    (true, true) => l + (h - l) * rng.gen::<f32>(),
                    (true, false) => l + rng.gen::<f32>(),
                    (false, true) => h - rng.gen::<f32>(),
                    (false, false) => rng.gen_range(-1.0..=1.0),
                })
                .collect(),
        }
    }
}

/// The one value of `v`, if all of its values are the same.
fn uniform(v: &[f32]) -> Option<f32> {
    let first = *v.first()?;
    v.iter()
        .all(|x| x.to_bits() == first.to_bits())
        .then_some(first)
}

impl std::fmt::Display for Space {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Space::Discrete { n } => write!(f, "Discrete({n})"),
            // Gymnasium's repr: scalar bounds when they are uniform (an
            // image's 27,648 bounds would fill a screen), else the vectors.
            Space::Box { low, high } => match (uniform(low), uniform(high)) {
                (Some(l), Some(h)) if low.len() > 1 => {
                    write!(f, "Box({l:?}, {h:?}, ({},), float32)", low.len())
                }
                _ => write!(f, "Box({low:?}, {high:?}, ({},), float32)", low.len()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Space;

    #[test]
    fn display_is_gymnasiums_repr() {
        let image = Space::Box {
            low: vec![0.0; 27_648],
            high: vec![255.0; 27_648],
        };
        assert_eq!(image.to_string(), "Box(0.0, 255.0, (27648,), float32)");
        let mixed = Space::Box {
            low: vec![-1.0, 0.0],
            high: vec![1.0, 1.0],
        };
        assert_eq!(
            mixed.to_string(),
            "Box([-1.0, 0.0], [1.0, 1.0], (2,), float32)"
        );
        assert_eq!(Space::Discrete { n: 5 }.to_string(), "Discrete(5)");
    }
}
