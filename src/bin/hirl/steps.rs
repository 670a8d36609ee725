//! Env-step counts as people write them, for the flags that take one
//! (`--steps`, `--eval-every`, `--checkpoint-every`, `--stop-at`, the
//! evaluation step caps): `200000`, `200_000`, `200,000`, `2e5`, `200k`,
//! `1.5M`, `2G`. A value must come out a whole number; a negative one is
//! refused with what a step count is.

/// What a step count may look like (the end of each error).
const FORMS: &str = "write it as e.g. 100000, 100_000, 100,000, 1e5, 100k or 1.5M";

/// Parses one step count (clap's value parser of the step flags).
pub fn parse(arg: &str) -> Result<u64, String> {
    let t = arg.trim();
    if t.starts_with('-') {
        return Err("must be a positive whole number of env steps".into());
    }
    let t = t.strip_prefix('+').unwrap_or(t);
    let bad = || format!("not a number of env steps; {FORMS}");
    // A unit suffix: thousands, millions, billions.
    let (body, unit) = match t.char_indices().last() {
        Some((i, 'k' | 'K')) => (&t[..i], 3),
        Some((i, 'm' | 'M')) => (&t[..i], 6),
        Some((i, 'g' | 'G' | 'b' | 'B')) => (&t[..i], 9),
        _ => (t, 0),
    };
    let (mantissa, exponent) = match body.find(['e', 'E']) {
        Some(i) => (&body[..i], body[i + 1..].parse::<i32>().map_err(|_| bad())?),
        None => (body, 0),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let int = grouped_digits(int).ok_or_else(bad)?;
    if (int.is_empty() && frac.is_empty()) || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    // The value is digits * 10^scale.
    let mut digits = format!("{int}{frac}");
    let mut scale = i64::from(exponent) + unit - frac.len() as i64;
    while scale < 0 && digits.ends_with('0') {
        digits.pop();
        scale += 1;
    }
    if scale < 0 {
        return Err(
            "not a whole number of env steps (a fraction needs a unit that makes it whole, \
             e.g. 2.5k or 1.5M)"
                .into(),
        );
    }
    let digits = digits.trim_start_matches('0');
    if digits.is_empty() {
        return Ok(0);
    }
    let too_large = || format!("too large: at most {} env steps", u64::MAX);
    let mut value: u64 = digits.parse().map_err(|_| too_large())?;
    for _ in 0..scale {
        value = value.checked_mul(10).ok_or_else(too_large)?;
    }
    Ok(value)
}

/// The digits of an integer part with `_` anywhere between digits, or `,`
/// between groups of three (`200,000`; `1,5` is refused, not read as 15).
fn grouped_digits(int: &str) -> Option<String> {
    let plain = int.replace('_', "");
    if int.starts_with('_') || int.ends_with('_') || int.contains("__") {
        return None;
    }
    if plain.contains(',') {
        let groups: Vec<&str> = plain.split(',').collect();
        let first = groups[0].len();
        if !(1..=3).contains(&first) || groups[1..].iter().any(|g| g.len() != 3) {
            return None;
        }
    }
    let digits = plain.replace(',', "");
    digits.bytes().all(|b| b.is_ascii_digit()).then_some(digits)
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn the_written_forms_of_a_step_count() {
        for (arg, steps) in [
            ("100000", 100_000),
            ("100_000", 100_000),
            ("1_000_000", 1_000_000),
            ("200,000", 200_000),
            ("1,000,000", 1_000_000),
            ("1e5", 100_000),
            ("2.5e4", 25_000),
            ("1E6", 1_000_000),
            ("100k", 100_000),
            ("100K", 100_000),
            ("1.5M", 1_500_000),
            ("1.5m", 1_500_000),
            ("2G", 2_000_000_000),
            ("0.25k", 250),
            ("1.50e1", 15),
            ("+3000", 3_000),
            (" 42 ", 42),
            ("0", 0),
        ] {
            assert_eq!(parse(arg), Ok(steps), "{arg}");
        }
    }

    #[test]
    fn what_is_not_a_step_count() {
        let negative = parse("-5").unwrap_err();
        assert!(
            negative.contains("positive whole number of env steps"),
            "{negative}"
        );
        assert!(parse("-1e5").is_err());
        for arg in ["1.5", "1.2345k", "1e-1", "2.5e0"] {
            let e = parse(arg).unwrap_err();
            assert!(e.contains("not a whole number"), "{arg}: {e}");
        }
        for arg in [
            "", "k", "abc", "1x", "1,5", "1,0000", "_1", "1__0", "1e", "1.2.3", "e5", "1kk",
        ] {
            let e = parse(arg).unwrap_err();
            assert!(e.contains("100k"), "{arg}: {e}");
        }
        assert!(parse("20G").is_ok());
        assert!(parse("1e30").unwrap_err().contains("too large"));
    }
}
