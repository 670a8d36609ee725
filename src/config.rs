//! Hyperparameter resolution: defaults, then a TOML file, then `--set key=value`
//! overrides, each key checked against the algorithm's own struct before
//! anything runs.
//!
//! An algorithm's hyperparameters are one serde struct with defaults (the
//! struct is the documentation) that implements [`ParamGuard`]. [`resolve`]
//! takes the algorithm's keys with their defaults as a TOML table, applies the
//! overrides key by key (an unknown key is an error that lists the allowed
//! ones), deserialises (a wrong type is an error naming the key), then checks
//! ranges once (an out-of-range value is an error naming the field and the
//! allowed range) and hands out the [`Checked`] parameters, the only kind an
//! agent's constructor takes.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt;

/// An error in a hyperparameter configuration; the CLI exits with status 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A key the algorithm does not take (`allowed`: the keys it takes,
    /// comma-separated).
    #[error(
        "unknown key `{key}` for algorithm `{algo}`; {}allowed keys: {allowed} \
         (`hirl list --algo {algo}` shows each with its default)",
        did_you_mean(key, allowed.split(", "))
    )]
    UnknownKey {
        key: String,
        algo: String,
        allowed: String,
    },
    /// A value of the wrong type.
    #[error("bad value for `{key}` of algorithm `{algo}`: {message}")]
    BadType {
        key: String,
        algo: String,
        message: String,
    },
    /// A value outside its allowed range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        field: &'static str,
        value: String,
        allowed: String,
    },
    /// A command-line value that does not parse (e.g. `--seeds 1,x`).
    #[error("`{flag} {value}`: expected {expected}")]
    BadArgument {
        flag: &'static str,
        value: String,
        expected: &'static str,
    },
    /// Checked settings with which an agent still could not be built.
    #[error("algorithm `{algo}` cannot be built with these settings: {message}")]
    Build { algo: String, message: String },
    /// An agent without a CNN encoder given image observations.
    #[error(
        "algorithm `{algo}` has MLP networks and cannot take the image observations of \
         `{env}` (shape {shape:?}); the DQN family (dqn, ddqn, dueling-dqn, hi-dqn) reads \
         pixels through a CNN encoder, the other algorithms do not yet"
    )]
    ImageObservations {
        algo: String,
        env: String,
        shape: Vec<usize>,
    },
    /// The environment refuses its options (e.g. bad `--env-kwargs`).
    #[error("environment: {0}")]
    Env(String),
    /// A `--set` argument without `=`.
    #[error("`--set {0}` is not of the form key=value")]
    BadSet(String),
    /// A configuration file that cannot be read or parsed.
    #[error("config file {path}: {message}")]
    File { path: String, message: String },
    /// Saved networks that cannot be read or do not fit the agent.
    #[error("networks file {path}: {message}")]
    Networks { path: String, message: String },
    /// A choice (algorithm, experiment, run label) that does not exist;
    /// `known` lists the choices, comma-separated, `context` (empty, or
    /// e.g. ` (env CartPole-v1)`) says where `value` was given.
    #[error(
        "unknown {what} `{value}`{context}; {}known: {known}",
        did_you_mean(value, known.split(", "))
    )]
    Unknown {
        what: &'static str,
        value: String,
        context: String,
        known: String,
    },
    /// An environment id that is not registered.
    #[error(
        "unknown environment `{id}`; {}`hirl list` shows every id, and gym:<id> runs any \
         Gymnasium id registered in the bridge's Python",
        did_you_mean(id, crate::env::ids())
    )]
    UnknownEnv { id: String },
    /// An error in one run of an experiment spec: the run's label, its
    /// environment and the table of the spec that holds the key, if known.
    #[error("run `{run}` on {env}{}: {source}", table.as_ref().map_or(String::new(), |t| format!(" (key from {t})")))]
    InRun {
        run: String,
        env: String,
        table: Option<String>,
        source: Box<ConfigError>,
    },
    /// An output file that exists already (`hirl train` does not write over it).
    #[error(
        "{path} exists already; write this run to another --out, add --force to replace \
         the file, or --resume to continue the run from its checkpoint"
    )]
    OutputExists { path: String },
    /// An algorithm that cannot act in the environment's action space.
    #[error("algorithm `{algo}` does not support {space} action spaces (environment `{env}`)")]
    Incompatible {
        algo: String,
        env: String,
        space: &'static str,
    },
}

impl ConfigError {
    /// [`ConfigError::Unknown`] of `value` among `known`, given without context.
    pub fn unknown<'a>(
        what: &'static str,
        value: &str,
        known: impl IntoIterator<Item = &'a str>,
    ) -> Self {
        Self::Unknown {
            what,
            value: value.to_string(),
            context: String::new(),
            known: known.into_iter().collect::<Vec<_>>().join(", "),
        }
    }

    /// This [`ConfigError::Unknown`] with `context` (e.g. `env CartPole-v1`)
    /// saying where its value was given; other errors unchanged.
    #[must_use]
    pub fn given_in(self, where_: &str) -> Self {
        match self {
            Self::Unknown {
                what, value, known, ..
            } => Self::Unknown {
                what,
                value,
                context: format!(" ({where_})"),
                known,
            },
            other => other,
        }
    }

    /// The key an error names (an unknown or mistyped key, or the field
    /// of an out-of-range value).
    #[must_use]
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::UnknownKey { key, .. } | Self::BadType { key, .. } => Some(key),
            Self::OutOfRange { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// The choices of `known` closest to `value` in Levenshtein distance,
/// case ignored (at most three, each at most max(2, a third of `value`'s
/// length) edits away), as "did you mean `a` or `b`? ", or "" if none is.
pub fn did_you_mean<'a>(value: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let lower = value.to_lowercase();
    let limit = (value.chars().count() / 3).max(2);
    let mut close: Vec<(usize, &str)> = known
        .into_iter()
        .filter(|k| !k.is_empty() && *k != value)
        .map(|k| (strsim::levenshtein(&lower, &k.to_lowercase()), k))
        .filter(|(d, _)| *d <= limit)
        .collect();
    close.sort_by_key(|(d, _)| *d);
    close.truncate(3);
    if close.is_empty() {
        return String::new();
    }
    let names: Vec<String> = close.iter().map(|(_, k)| format!("`{k}`")).collect();
    format!("did you mean {}? ", names.join(" or "))
}

/// Range checks of a hyperparameter struct, as linfa's `ParamGuard`
/// separates unchecked from checked hyperparameters: [`ParamGuard::check`]
/// is the only way to a [`Checked`] value.
pub trait ParamGuard: Sized {
    /// Checks every field; the error names the field and the allowed range.
    fn check_ref(&self) -> Result<(), ConfigError>;

    /// The parameters, checked.
    fn check(self) -> Result<Checked<Self>, ConfigError> {
        self.check_ref()?;
        Ok(Checked(self))
    }
}

/// Hyperparameters that passed [`ParamGuard::check`]: what the agents'
/// constructors take, so that they never check again. Read through `Deref`;
/// [`Checked::into_inner`] gives the struct back (unchecked again).
#[derive(Debug, Clone, PartialEq)]
pub struct Checked<P>(P);

impl<P> Checked<P> {
    /// The checked struct itself.
    pub fn into_inner(self) -> P {
        self.0
    }
}

impl<P> std::ops::Deref for Checked<P> {
    type Target = P;

    fn deref(&self) -> &P {
        &self.0
    }
}

/// `Err(OutOfRange)` unless `ok`.
pub fn check(
    ok: bool,
    field: &'static str,
    value: impl fmt::Display,
    allowed: &str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value: value.to_string(),
            allowed: allowed.to_string(),
        })
    }
}

/// A value in `[lo, hi]`.
pub fn check_range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    check(
        value.is_finite() && value >= lo && value <= hi,
        field,
        value,
        &format!("[{lo}, {hi}]"),
    )
}

/// A value `> 0` that stays finite as the `f32` the networks and
/// optimisers compute in.
pub fn check_positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    check(
        value > 0.0 && (value as f32).is_finite(),
        field,
        value,
        &format!("> 0 and at most {:e} (a finite f32)", f32::MAX),
    )
}

/// A count `>= 1`.
pub fn check_count(field: &'static str, value: usize) -> Result<(), ConfigError> {
    check(value >= 1, field, value, ">= 1")
}

/// Splits `key=value` and parses the value as a TOML value (a bare word that
/// is not valid TOML is taken as a string, so `--set activation=relu` works).
pub fn parse_set(arg: &str) -> Result<(String, toml::Value), ConfigError> {
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| ConfigError::BadSet(arg.to_string()))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(ConfigError::BadSet(arg.to_string()));
    }
    let raw = raw.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    Ok((key.to_string(), value))
}

/// Reads a TOML file of hyperparameters.
pub fn read_table(path: &std::path::Path) -> Result<toml::Table, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    toml::from_str(&text).map_err(|e| ConfigError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// `p` as a TOML table of its keys (flattened groups inline).
pub fn to_table<P: Serialize>(p: &P) -> toml::Table {
    toml::Table::try_from(p).expect("hyperparameters serialise to TOML")
}

/// `table` (an algorithm's keys with their defaults) overridden by
/// `overrides` in order (a key not in `table`, or `hidden`, is refused as
/// unknown for this algorithm), deserialised and checked.
pub fn resolve<P>(
    algo: &str,
    mut table: toml::Table,
    overrides: &[(String, toml::Value)],
    hidden: &[&str],
) -> Result<Checked<P>, ConfigError>
where
    P: DeserializeOwned + ParamGuard,
{
    for (key, value) in overrides {
        if !table.contains_key(key) || hidden.contains(&key.as_str()) {
            let allowed: Vec<&str> = table
                .keys()
                .map(|k| k.as_str())
                .filter(|k| !hidden.contains(k))
                .collect();
            return Err(ConfigError::UnknownKey {
                key: key.clone(),
                algo: algo.to_string(),
                allowed: allowed.join(", "),
            });
        }
        let slot = table.get_mut(key).expect("checked above");
        // Integers are accepted where floats are expected (`--set learning_rate=1`).
        *slot = match (&*slot, value) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(*i as f64),
            _ => value.clone(),
        };
        // Deserialise now, so that a type error is attributed to this key.
        if let Err(e) = toml::Value::Table(table.clone()).try_into::<P>() {
            return Err(ConfigError::BadType {
                key: key.clone(),
                algo: algo.to_string(),
                message: e.message().to_string(),
            });
        }
    }
    let params: P = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::BadType {
            key: "(defaults)".into(),
            algo: algo.to_string(),
            message: e.message().to_string(),
        })?;
    params.check()
}

/// Flattens a TOML value for display in `hirl list` and CSV headers.
pub fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Demo {
        learning_rate: f64,
        net_arch: Vec<usize>,
        double: bool,
        activation: String,
    }

    impl Default for Demo {
        fn default() -> Self {
            Self {
                learning_rate: 1e-3,
                net_arch: vec![64, 64],
                double: false,
                activation: "relu".into(),
            }
        }
    }

    impl ParamGuard for Demo {
        fn check_ref(&self) -> Result<(), ConfigError> {
            check_positive("learning_rate", self.learning_rate)
        }
    }

    fn sets(args: &[&str]) -> Vec<(String, toml::Value)> {
        args.iter().map(|a| parse_set(a).unwrap()).collect()
    }

    #[test]
    fn overrides_apply_in_order() {
        let p: Checked<Demo> = resolve(
            "demo",
            to_table(&Demo::default()),
            &sets(&[
                "learning_rate=1",
                "net_arch=[8, 8, 8]",
                "double=true",
                "activation=tanh",
            ]),
            &[],
        )
        .unwrap();
        assert_eq!(p.learning_rate, 1.0);
        assert_eq!(p.net_arch, vec![8, 8, 8]);
        assert!(p.double);
        assert_eq!(p.activation, "tanh");
    }

    #[test]
    fn checked_parameters_come_from_check_only() {
        let bad = Demo {
            learning_rate: 0.0,
            ..Demo::default()
        };
        assert!(matches!(
            bad.check(),
            Err(ConfigError::OutOfRange {
                field: "learning_rate",
                ..
            })
        ));
        let good = Demo::default().check().unwrap();
        assert_eq!(good.learning_rate, 1e-3);
        assert_eq!(good.into_inner(), Demo::default());
    }

    #[test]
    fn errors_name_the_key() {
        let e = resolve::<Demo>(
            "demo",
            to_table(&Demo::default()),
            &sets(&["lerning_rate=1"]),
            &[],
        )
        .unwrap_err();
        assert!(
            matches!(&e, ConfigError::UnknownKey { key, .. } if key == "lerning_rate"),
            "{e}"
        );
        assert!(
            e.to_string().contains("learning_rate"),
            "allowed keys listed: {e}"
        );
        let e = resolve::<Demo>(
            "demo",
            to_table(&Demo::default()),
            &sets(&["double=3"]),
            &[],
        )
        .unwrap_err();
        assert!(
            matches!(&e, ConfigError::BadType { key, .. } if key == "double"),
            "{e}"
        );
        let e = resolve::<Demo>(
            "demo",
            to_table(&Demo::default()),
            &sets(&["learning_rate=-1"]),
            &[],
        )
        .unwrap_err();
        assert!(
            matches!(
                &e,
                ConfigError::OutOfRange {
                    field: "learning_rate",
                    ..
                }
            ),
            "{e}"
        );
        assert!(matches!(parse_set("novalue"), Err(ConfigError::BadSet(_))));
        let e = resolve::<Demo>(
            "demo",
            to_table(&Demo::default()),
            &sets(&["double=true"]),
            &["double"],
        )
        .unwrap_err();
        assert!(
            matches!(&e, ConfigError::UnknownKey { key, allowed, .. } if key == "double" && !allowed.contains("double")),
            "{e}"
        );
    }
}
