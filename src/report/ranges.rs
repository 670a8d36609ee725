//! Return ranges of the tasks, for two uses: clipping the bands of the
//! learning curves to returns the task can produce, and normalising scores
//! to [0, 1] (roughly) before aggregating across tasks (IQM and probability
//! of improvement, Agarwal et al. 2021).

/// The range of one task's episode return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReturnRange {
    /// Lowest return an episode can have (None: unbounded).
    pub min: Option<f64>,
    /// Highest return an episode can have (None: unbounded).
    pub max: Option<f64>,
    /// Scores map to (x - lo) / (hi - lo) across tasks.
    pub normalise: (f64, f64),
    /// Where `normalise` comes from, for RESULTS.md.
    pub note: &'static str,
}

/// Pendulum-v1's lowest reward per step: -(pi^2 + 0.1 * 8^2 + 0.001 * 2^2).
const PENDULUM_MIN_STEP: f64 = -(std::f64::consts::PI * std::f64::consts::PI + 6.4 + 0.004);

/// The range of `env`'s episode return, when known.
#[must_use]
pub fn return_range(env: &str) -> Option<ReturnRange> {
    Some(match env {
        "CartPole-v1" => ReturnRange {
            min: Some(0.0),
            max: Some(500.0),
            normalise: (0.0, 500.0),
            note: "the possible range [0, 500]",
        },
        "Acrobot-v1" => ReturnRange {
            min: Some(-500.0),
            max: Some(0.0),
            normalise: (-500.0, 0.0),
            note: "the possible range [-500, 0]",
        },
        "MountainCar-v0" => ReturnRange {
            min: Some(-200.0),
            max: Some(0.0),
            normalise: (-200.0, 0.0),
            note: "the possible range [-200, 0]",
        },
        "Pendulum-v1" => ReturnRange {
            min: Some(200.0 * PENDULUM_MIN_STEP),
            max: Some(0.0),
            normalise: (200.0 * PENDULUM_MIN_STEP, 0.0),
            note: "the possible range [-3254.7, 0]",
        },
        "LunarLander-v3" | "LunarLander-rapier" => ReturnRange {
            min: None,
            max: None,
            normalise: (-200.0, 200.0),
            note: "[-200, 200]: 200 is Gymnasium's solved threshold, -200 a conventional crash level (the return is unbounded)",
        },
        _ => return None,
    })
}

impl ReturnRange {
    /// `x` normalised with [`ReturnRange::normalise`].
    #[must_use]
    pub fn normalised(&self, x: f64) -> f64 {
        let (lo, hi) = self.normalise;
        (x - lo) / (hi - lo)
    }

    /// `x` clipped to the possible range.
    #[must_use]
    pub fn clip(&self, x: f64) -> f64 {
        let x = self.min.map_or(x, |m| x.max(m));
        self.max.map_or(x, |m| x.min(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_clip_and_normalise() {
        let c = return_range("CartPole-v1").unwrap();
        assert_eq!(c.clip(530.0), 500.0);
        assert_eq!(c.normalised(250.0), 0.5);
        let a = return_range("Acrobot-v1").unwrap();
        assert_eq!(a.normalised(-100.0), 0.8);
        let p = return_range("Pendulum-v1").unwrap();
        assert!((p.min.unwrap() + 3254.72).abs() < 0.01);
        assert!(return_range("Hopper-v5").is_none());
    }
}
