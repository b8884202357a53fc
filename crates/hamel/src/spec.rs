//! The small text forms users type on the command line and in case files:
//! numbers (`2*pi`, `1/3`), assignments (`name=value`), ranges (`name=start:stop:count`)
//! and intervals (`name=lo:hi`). Errors name the flag or key and what was expected.

use hamel_num::sweep::ParamRange;

/// A malformed command-line or case-file value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} `{text}`: {expected}")]
pub struct SpecError {
    /// The flag or key (`--vary`, `analysis[2].x`).
    pub what: String,
    /// The text given.
    pub text: String,
    /// What was expected.
    pub expected: String,
}

fn err(what: &str, text: &str, expected: impl Into<String>) -> SpecError {
    SpecError {
        what: what.to_string(),
        text: text.to_string(),
        expected: expected.into(),
    }
}

/// Split `name=value` at the first `=`.
pub fn split_assignment<'a>(what: &str, s: &'a str) -> Result<(&'a str, &'a str), SpecError> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => Ok((k.trim(), v.trim())),
        _ => Err(err(what, s, "expected NAME=VALUE")),
    }
}

/// A number: a float, or an expression of numbers (`2*pi`, `1/3`, `sqrt(2)`).
pub fn parse_number(what: &str, s: &str) -> Result<f64, SpecError> {
    if let Ok(v) = s.trim().parse::<f64>() {
        if v.is_finite() {
            return Ok(v);
        }
        return Err(err(what, s, "expected a finite number"));
    }
    let mut ctx = hamel_sym::Context::new();
    let e =
        hamel_sym::parse(&mut ctx, s).map_err(|e| err(what, s, format!("not a number: {e}")))?;
    let none = |_s: hamel_sym::SymbolId| None;
    let v = ctx
        .eval(e, &none)
        .map_err(|e| err(what, s, format!("not a number: {e}")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(what, s, format!("is {v}, expected a finite number")))
    }
}

/// `name=value` pairs with numeric values.
pub fn parse_assignments(what: &str, items: &[String]) -> Result<Vec<(String, f64)>, SpecError> {
    items
        .iter()
        .map(|s| {
            let (k, v) = split_assignment(what, s)?;
            Ok((k.to_string(), parse_number(&format!("{what} {k}"), v)?))
        })
        .collect()
}

/// `name=start:stop:count` (count ≥ 1; finite ends).
pub fn parse_range(what: &str, s: &str) -> Result<(String, ParamRange), SpecError> {
    let (name, spec) = split_assignment(what, s)?;
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 3 {
        return Err(err(what, s, "expected NAME=START:STOP:COUNT"));
    }
    let start = parse_number(&format!("{what} {name} start"), parts[0])?;
    let stop = parse_number(&format!("{what} {name} stop"), parts[1])?;
    let count: usize = parts[2].trim().parse().map_err(|_| {
        err(
            what,
            s,
            format!("COUNT `{}` is not a whole number", parts[2]),
        )
    })?;
    if count > 1 && start == stop {
        return Err(err(
            what,
            s,
            "START equals STOP: give a range, or COUNT 1 for one point",
        ));
    }
    let r = ParamRange::new(start, stop, count);
    r.validate(name).map_err(|e| err(what, s, e.to_string()))?;
    Ok((name.to_string(), r))
}

/// `name=lo:hi` with `lo < hi`.
pub fn parse_interval(what: &str, s: &str) -> Result<(String, f64, f64), SpecError> {
    let (name, spec) = split_assignment(what, s)?;
    let parts: Vec<&str> = spec.split(':').collect();
    if parts.len() != 2 {
        return Err(err(what, s, "expected NAME=LO:HI"));
    }
    let lo = parse_number(&format!("{what} {name} lo"), parts[0])?;
    let hi = parse_number(&format!("{what} {name} hi"), parts[1])?;
    if lo >= hi {
        return Err(err(what, s, "expected LO < HI"));
    }
    Ok((name.to_string(), lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_ranges_and_intervals() {
        assert_eq!(parse_number("--set m", "1/4").unwrap(), 0.25);
        assert_eq!(parse_number("--set m", "2.5e-3").unwrap(), 2.5e-3);
        assert!(parse_number("--set m", "1/0").is_err());
        assert!(parse_number("--set m", "x+1")
            .unwrap_err()
            .to_string()
            .contains("--set m"));
        let (n, r) = parse_range("--vary", "Omega=0:20:11").unwrap();
        assert_eq!(n, "Omega");
        assert_eq!(r.values()[10], 20.0);
        assert!(parse_range("--vary", "Omega=0:20:0").is_err());
        assert!(parse_range("--vary", "Omega=0:20").is_err());
        assert!(parse_range("--vary", "Omega=0:20:x").is_err());
        assert!(parse_range("--vary", "k=100:100:3").is_err());
        assert!(parse_range("--vary", "k=100:100:1").is_ok());
        assert_eq!(
            parse_interval("--vary", "k=1:2").unwrap(),
            ("k".to_string(), 1.0, 2.0)
        );
        assert!(parse_interval("--vary", "k=2:1").is_err());
        assert!(parse_assignments("--set", &["m".into()]).is_err());
    }
}
