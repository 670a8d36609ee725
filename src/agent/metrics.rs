//! Training metrics: each agent declares its metrics once, as an enum
//! ([`metric_set!`]) whose variants name the CSV columns in order, and sets
//! them through [`AgentMetrics`], so that a metric the agent did not declare
//! does not compile. The loop reads the untyped [`Metrics`] (names and
//! values) through [`Policy::metrics`](super::Policy::metrics).

use std::marker::PhantomData;

/// The metrics of one agent: a `Copy` enum whose variant `i` is column
/// [`NAMES`](Self::NAMES)`[i]`. Written with `metric_set!`.
pub trait MetricSet: Copy {
    /// The column names, in CSV order.
    const NAMES: &'static [&'static str];
    /// The position of this metric in [`NAMES`](Self::NAMES).
    fn index(self) -> usize;
}

/// Declares an agent's metrics: an enum with one variant per CSV column,
/// each with its column name, in column order, and its [`MetricSet`] impl.
///
/// ```ignore
/// metric_set! {
///     /// DQN's metrics.
///     enum DqnMetric { Loss => "loss", QMean => "q_mean" }
/// }
/// ```
macro_rules! metric_set {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident { $($variant:ident => $column:literal),+ $(,)? }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis enum $name {
            $(
                #[doc = concat!("The `", $column, "` column.")]
                $variant,
            )+
        }

        impl $crate::agent::MetricSet for $name {
            const NAMES: &'static [&'static str] = &[$($column),+];
            fn index(self) -> usize {
                self as usize
            }
        }
    };
}
pub(crate) use metric_set;

/// Training metrics as the loop reads them: names and values, written to
/// the CSV in this order.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    names: &'static [&'static str],
    values: Vec<f64>,
}

impl Metrics {
    /// Metrics with these names, all undefined (NaN). An agent's own
    /// metrics are an [`AgentMetrics`]; this is for policies without any.
    pub fn new(names: &'static [&'static str]) -> Self {
        Self {
            names,
            values: vec![f64::NAN; names.len()],
        }
    }

    /// The declared names.
    pub fn names(&self) -> &'static [&'static str] {
        self.names
    }

    /// The values, in the order of [`names`](Self::names).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value of one metric by name (`None` for a name not declared).
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| *n == name)
            .map(|i| self.values[i])
    }
}

/// An agent's metrics, set by their [`MetricSet`] variant; they read as
/// [`Metrics`] (`Deref`).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentMetrics<M: MetricSet> {
    all: Metrics,
    set: PhantomData<M>,
}

impl<M: MetricSet> AgentMetrics<M> {
    /// Every metric of `M`, undefined (NaN) until set.
    pub fn new() -> Self {
        Self {
            all: Metrics::new(M::NAMES),
            set: PhantomData,
        }
    }

    /// Sets a metric.
    pub fn set(&mut self, metric: M, value: f64) {
        self.all.values[metric.index()] = value;
    }

    /// The value of a metric (NaN until set).
    pub fn value(&self, metric: M) -> f64 {
        self.all.values[metric.index()]
    }
}

impl<M: MetricSet> Default for AgentMetrics<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: MetricSet> std::ops::Deref for AgentMetrics<M> {
    type Target = Metrics;
    fn deref(&self) -> &Metrics {
        &self.all
    }
}

impl crate::checkpoint::Persist for Metrics {
    /// The values in column order; on loading, as many as both lists have.
    fn persist(&mut self, ar: &mut crate::checkpoint::Archive) -> crate::checkpoint::Result<()> {
        let mut v = self.values.clone();
        ar.slice("values", &mut v)?;
        if ar.is_loading() {
            for (dst, x) in self.values.iter_mut().zip(v) {
                *dst = x;
            }
        }
        Ok(())
    }
}

impl<M: MetricSet> crate::checkpoint::Persist for AgentMetrics<M> {
    fn persist(&mut self, ar: &mut crate::checkpoint::Archive) -> crate::checkpoint::Result<()> {
        self.all.persist(ar)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    metric_set! {
        /// Three columns.
        enum Demo { A => "a", Bee => "b_e", C => "c" }
    }

    #[test]
    fn variants_are_the_columns_in_order() {
        assert_eq!(Demo::NAMES, &["a", "b_e", "c"]);
        let mut m = AgentMetrics::<Demo>::new();
        m.set(Demo::Bee, 2.5);
        m.set(Demo::C, -1.0);
        assert_eq!(m.names(), &["a", "b_e", "c"]);
        assert!(m.value(Demo::A).is_nan() && m.values()[0].is_nan());
        assert_eq!(&m.values()[1..], &[2.5, -1.0]);
        assert_eq!(m.get("b_e"), Some(2.5));
        assert_eq!(m.value(Demo::C), -1.0);
        assert_eq!(m.get("d"), None);
    }
}
