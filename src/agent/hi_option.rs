//! The HI options of a family's hyperparameters as flat keys beside the
//! baseline's: `#[serde(flatten, with = "crate::agent::hi_option")]` on the
//! struct's `hi: Option<H>` field. The flag key `hi` (fixed by the
//! algorithm's name, refused by `--set`) says whether the variant has them:
//! `hi = false` and none of `H`'s keys for the baseline, so that the
//! baseline's table of keys has no HI key to set; `hi = true` and every key
//! of `H` for the HI variant. Type errors in an HI key read as they do for
//! any other key.

use serde::de::{Deserialize, DeserializeOwned, Deserializer, Error as _};
use serde::ser::{Error as _, SerializeMap, Serializer};
use serde::Serialize;

/// The flag key.
pub const FLAG: &str = "hi";

/// `hi = <is some>` and, when some, the keys of `H`.
pub fn serialize<H: Serialize, S: Serializer>(hi: &Option<H>, s: S) -> Result<S::Ok, S::Error> {
    let mut map = s.serialize_map(None)?;
    map.serialize_entry(FLAG, &hi.is_some())?;
    if let Some(h) = hi {
        for (key, value) in &toml::Table::try_from(h).map_err(S::Error::custom)? {
            map.serialize_entry(key, value)?;
        }
    }
    map.end()
}

/// `Some(H)` from the keys beside `hi = true`, `None` without it.
pub fn deserialize<'de, H: DeserializeOwned, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<H>, D::Error> {
    let mut rest = toml::Table::deserialize(d)?;
    match rest.remove(FLAG) {
        None | Some(toml::Value::Boolean(false)) => Ok(None),
        Some(toml::Value::Boolean(true)) => toml::Value::Table(rest)
            .try_into()
            .map(Some)
            .map_err(|e: toml::de::Error| D::Error::custom(e.message())),
        Some(other) => Err(D::Error::custom(format!(
            "invalid type: {}, expected a boolean",
            other.type_str()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use crate::agent::dqn::{DqnParams, HiDqnParams};
    use crate::config::to_table;

    fn parse(t: &toml::Table) -> Result<DqnParams, String> {
        toml::Value::Table(t.clone())
            .try_into()
            .map_err(|e: toml::de::Error| e.message().to_string())
    }

    #[test]
    fn the_baseline_has_the_flag_and_no_hi_key_the_variant_every_one() {
        let hi_keys = to_table(&HiDqnParams::default());
        let base = to_table(&DqnParams::default());
        assert_eq!(base["hi"], toml::Value::Boolean(false));
        assert!(hi_keys.keys().all(|k| !base.contains_key(k)));
        assert_eq!(parse(&base).unwrap(), DqnParams::default());

        let on = DqnParams {
            hi: Some(HiDqnParams::default()),
            ..DqnParams::default()
        };
        let t = to_table(&on);
        assert_eq!(t["hi"], toml::Value::Boolean(true));
        assert_eq!(t.len(), base.len() + hi_keys.len());
        for (k, v) in &hi_keys {
            assert_eq!(t.get(k), Some(v), "{k}");
        }
        assert_eq!(parse(&t).unwrap(), on);
    }

    #[test]
    fn a_bad_or_missing_hi_key_is_an_error_not_a_baseline() {
        let t = to_table(&DqnParams {
            hi: Some(HiDqnParams::default()),
            ..DqnParams::default()
        });
        let mut bad = t.clone();
        bad.insert("smoothing".into(), toml::Value::String("bogus".into()));
        let e = parse(&bad).unwrap_err();
        assert!(e.starts_with("unknown variant `bogus`"), "{e}");
        let mut bad = t.clone();
        bad.insert("top_k".into(), toml::Value::String("x".into()));
        assert_eq!(
            parse(&bad).unwrap_err(),
            "invalid type: string \"x\", expected usize"
        );
        let mut missing = t;
        missing.remove("top_k");
        assert!(parse(&missing).unwrap_err().contains("top_k"));
    }
}
