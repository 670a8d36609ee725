//! A default value fixed in a table: what an algorithm's name presets over
//! its family's defaults ([`super::registry`]) or a task presets over an
//! algorithm's ([`super::env_presets`]).

/// A value an algorithm's name sets over its family's defaults.
#[derive(Debug, Clone, Copy)]
pub enum Preset {
    /// A boolean (the family's flags, `double`, `hi`, ..., are fixed by
    /// the name and refused by `--set`).
    Flag(bool),
    /// A count (settable).
    Int(i64),
    /// A real number (settable).
    Float(f64),
    /// A list of counts (settable), e.g. `net_arch`.
    List(&'static [i64]),
    /// A name (settable), e.g. `activation`.
    Str(&'static str),
}

impl Preset {
    /// The value as TOML.
    #[must_use]
    pub fn value(self) -> toml::Value {
        match self {
            Preset::Flag(b) => toml::Value::Boolean(b),
            Preset::Int(i) => toml::Value::Integer(i),
            Preset::Float(x) => toml::Value::Float(x),
            Preset::List(v) => {
                toml::Value::Array(v.iter().map(|&i| toml::Value::Integer(i)).collect())
            }
            Preset::Str(s) => toml::Value::String(s.to_string()),
        }
    }
}
