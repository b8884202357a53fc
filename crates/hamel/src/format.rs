//! Numbers for people: every human-readable number hamel prints (summaries, messages,
//! legends, `--help` defaults) goes through these functions, so output never shows
//! `2.988915e0`, `-0.000000`, `zeta = 0.02 1`, `0.00000000001` or a period of 1e-300 as
//! three hundred zeros.
//!
//! * [`fmt_sig`]: `digits` significant digits, trailing zeros dropped; plain notation for
//!   magnitudes in [1e-4, 1e6), otherwise scientific with a short mantissa (`1e-300`,
//!   `2.5e12`); `-0` (and anything that prints as zero) is `0`.
//! * [`fmt_quantity`] / [`fmt_assignment`]: a number with its unit, ` m/s` after a space,
//!   no unit for dimensionless quantities (unit `""`, `"1"` or `"-"`).
//! * [`fmt_exact`]: the shortest text that reads back as exactly the same f64 (for
//!   tolerances and other settings: `1e-11`, `0.001`); [`clap_default`] turns it into the
//!   `&'static str` a clap `default_value` needs.
//!
//! Machine-readable files (CSV, JSON) keep full precision and do not use these
//! (see [`crate::results::format_f64`]).
//!
//! ```
//! use hamel::format::{fmt_assignment, fmt_exact, fmt_quantity, fmt_sig};
//! assert_eq!(fmt_sig(2.988915, 4), "2.989");
//! assert_eq!(fmt_sig(-0.0, 6), "0");
//! assert_eq!(fmt_sig(1e-300, 6), "1e-300");
//! assert_eq!(fmt_quantity(23.4, "m/s"), "23.4 m/s");
//! assert_eq!(fmt_assignment("zeta", 0.02, "1"), "zeta = 0.02");
//! assert_eq!(fmt_exact(1e-11), "1e-11");
//! ```

/// Significant digits used by [`fmt_quantity`] and [`fmt_assignment`].
pub const DEFAULT_DIGITS: usize = 6;

/// Whether `unit` denotes a dimensionless quantity, printed without a unit: `""`, `"1"`
/// or `"-"` (surrounding blanks ignored).
pub fn is_dimensionless(unit: &str) -> bool {
    matches!(unit.trim(), "" | "1" | "-")
}

/// Non-finite values as text: `NaN`, `inf`, `-inf`.
fn non_finite(x: f64) -> Option<String> {
    if x.is_nan() {
        Some("NaN".into())
    } else if x.is_infinite() {
        Some(if x > 0.0 { "inf" } else { "-inf" }.into())
    } else {
        None
    }
}

/// Digits (without sign or point) and decimal exponent of `|x|` rounded to `digits`
/// significant digits: `123.456, 4` gives (`"1235"`, 2). `x` must be finite and non-zero.
fn rounded_digits(x: f64, digits: usize) -> (String, i32) {
    let s = format!("{:.*e}", digits - 1, x.abs());
    let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    (mantissa.replace('.', ""), exp)
}

/// `digits` and `exp` (the exponent of the first digit) in plain notation.
fn plain(digits: &str, exp: i32) -> String {
    let digits = digits.trim_end_matches('0');
    let digits = if digits.is_empty() { "0" } else { digits };
    if exp < 0 {
        format!("0.{}{digits}", "0".repeat((-exp - 1) as usize))
    } else {
        let int_len = exp as usize + 1;
        if digits.len() <= int_len {
            format!("{digits}{}", "0".repeat(int_len - digits.len()))
        } else {
            format!("{}.{}", &digits[..int_len], &digits[int_len..])
        }
    }
}

/// `digits` and `exp` in scientific notation with a trimmed mantissa: `1e-300`, `2.5e12`.
fn scientific(digits: &str, exp: i32) -> String {
    let digits = digits.trim_end_matches('0');
    let (first, rest) = digits.split_at(1.min(digits.len()));
    let first = if first.is_empty() { "0" } else { first };
    if rest.is_empty() {
        format!("{first}e{exp}")
    } else {
        format!("{first}.{rest}e{exp}")
    }
}

/// `x` with `digits` significant digits (at least 1), trailing zeros dropped: plain
/// notation when the rounded value's magnitude is in [1e-4, 1e6) (`2.989`, `0.00012`,
/// `123000`), otherwise scientific (`1e-300`, `2.5e12`). Zero, `-0` and values that print
/// as zero are `0` (never `-0`); `NaN`, `inf`, `-inf` as such.
pub fn fmt_sig(x: f64, digits: usize) -> String {
    if let Some(s) = non_finite(x) {
        return s;
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    let (ds, exp) = rounded_digits(x, digits);
    let body = if (-4..6).contains(&exp) {
        plain(&ds, exp)
    } else {
        scientific(&ds, exp)
    };
    if x < 0.0 {
        format!("-{body}")
    } else {
        body
    }
}

/// `value` with [`DEFAULT_DIGITS`] significant digits and its unit after a space
/// (`23.4 m/s`); a dimensionless unit (see [`is_dimensionless`]) is omitted (`0.02`).
pub fn fmt_quantity(value: f64, unit: &str) -> String {
    fmt_quantity_sig(value, unit, DEFAULT_DIGITS)
}

/// [`fmt_quantity`] with `digits` significant digits.
pub fn fmt_quantity_sig(value: f64, unit: &str, digits: usize) -> String {
    let v = fmt_sig(value, digits);
    if is_dimensionless(unit) {
        v
    } else {
        format!("{v} {}", unit.trim())
    }
}

/// `name = value unit` as in summaries: `U = 23.4 m/s`, `zeta = 0.02`.
pub fn fmt_assignment(name: &str, value: f64, unit: &str) -> String {
    format!("{name} = {}", fmt_quantity(value, unit))
}

/// A complex number (an eigenvalue) with `digits` significant digits per part:
/// `-0.5 + 6.28i`, `-0.5 - 6.28i`, `3` for a real one (`-0` imaginary parts count as 0).
pub fn fmt_complex(re: f64, im: f64, digits: usize) -> String {
    let r = fmt_sig(re, digits);
    let i = fmt_sig(im.abs(), digits);
    if i == "0" {
        r
    } else if im < 0.0 {
        format!("{r} - {i}i")
    } else if im.is_nan() {
        format!("{r} + NaNi")
    } else {
        format!("{r} + {i}i")
    }
}

/// The shortest text that parses back to exactly `x` (for tolerances and settings that
/// must be shown as given): plain when the magnitude is in [1e-3, 1e6) (`0.001`, `0.5`,
/// `100`), otherwise scientific (`1e-11`, `2.5e-8`, `1e300`); `-0` is `0`.
pub fn fmt_exact(x: f64) -> String {
    if let Some(s) = non_finite(x) {
        return s;
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A tolerance as shown in messages and `--help`: [`fmt_exact`] (`1e-11`, never
/// `0.00000000001`).
pub fn fmt_tolerance(x: f64) -> String {
    fmt_exact(x)
}

/// `fmt_exact(x)` as a `&'static str`, for clap's `default_value = ...` (whose `--help`
/// then shows `[default: 1e-11]` instead of `default_value_t`'s `0.00000000001`). The
/// string is leaked: call it while building the command line, not in a loop.
pub fn clap_default(x: f64) -> &'static str {
    Box::leak(fmt_exact(x).into_boxed_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_without_exponent_noise() {
        // issue 9 item 13: `2.988915e0` was printed for a plain number.
        assert_eq!(fmt_sig(2.988915, 7), "2.988915");
        assert_eq!(fmt_sig(2.988915, 4), "2.989");
        assert_eq!(fmt_sig(2.5, 6), "2.5");
        assert_eq!(fmt_sig(100.0, 6), "100");
        assert_eq!(fmt_sig(123456.0, 3), "123000");
        assert_eq!(fmt_sig(999999.0, 3), "1e6");
        assert_eq!(fmt_sig(9.9996, 4), "10");
        assert_eq!(fmt_sig(0.00012345, 3), "0.000123");
        assert_eq!(fmt_sig(-1.5e-5, 3), "-1.5e-5");
        assert_eq!(fmt_sig(6.02214076e23, 4), "6.022e23");
        assert_eq!(fmt_sig(1.0 / 3.0, 0), "0.3");
        assert_eq!(fmt_sig(f64::NAN, 3), "NaN");
        assert_eq!(fmt_sig(f64::NEG_INFINITY, 3), "-inf");
        // The printed digits are the value rounded: read back within half a unit.
        for &x in &[std::f64::consts::PI, -2.4516, 4.2e-7, 8.5e9, 0.1 + 0.2] {
            let s = fmt_sig(x, 5);
            let back: f64 = s.parse().unwrap();
            assert!((back - x).abs() <= 0.5e-4 * x.abs(), "{x} -> {s}");
        }
    }

    #[test]
    fn negative_zero_is_zero() {
        // issue 9 item 13: `-0.000000`.
        assert_eq!(fmt_sig(-0.0, 6), "0");
        assert_eq!(fmt_quantity(-0.0, "m"), "0 m");
        assert_eq!(fmt_exact(-0.0), "0");
        assert_eq!(fmt_complex(-0.0, -0.0, 4), "0");
        assert_eq!(fmt_complex(-0.5, -0.0, 4), "-0.5");
    }

    #[test]
    fn tiny_and_huge_magnitudes_are_scientific() {
        // issue 9 item 13: a period of 1e-300 printed with ~300 zeros.
        assert_eq!(fmt_sig(1e-300, 6), "1e-300");
        assert_eq!(fmt_sig(1.25e300, 6), "1.25e300");
        assert_eq!(fmt_sig(5e-324, 6), "4.94066e-324");
        assert_eq!(fmt_sig(f64::MAX, 3), "1.8e308");
        assert!(fmt_sig(1e-300, 17).len() < 25);
        assert_eq!(fmt_quantity(1e-300, "s"), "1e-300 s");
    }

    #[test]
    fn units_follow_after_a_space_and_dimensionless_is_bare() {
        // issue 9 item 13: `zeta = 0.02 1`.
        assert_eq!(fmt_assignment("zeta", 0.02, "1"), "zeta = 0.02");
        assert_eq!(fmt_assignment("zeta", 0.02, ""), "zeta = 0.02");
        assert_eq!(fmt_assignment("zeta", 0.02, "-"), "zeta = 0.02");
        assert_eq!(fmt_assignment("U", 23.4, "m/s"), "U = 23.4 m/s");
        assert_eq!(fmt_quantity(50.0, " N m/rad "), "50 N m/rad");
        assert_eq!(fmt_quantity_sig(49.123456, "m/s", 3), "49.1 m/s");
        assert_eq!(fmt_complex(-0.5, 6.2791, 3), "-0.5 + 6.28i");
        assert_eq!(fmt_complex(-0.5, -6.2791, 3), "-0.5 - 6.28i");
    }

    #[test]
    fn tolerances_read_back_exactly_and_are_short() {
        // issue 9 item 13: rtol shown as `0.00000000001` in --help.
        assert_eq!(fmt_tolerance(1e-11), "1e-11");
        assert_eq!(fmt_tolerance(1e-9), "1e-9");
        assert_eq!(fmt_tolerance(2.5e-8), "2.5e-8");
        assert_eq!(fmt_tolerance(0.001), "0.001");
        assert_eq!(fmt_exact(1e12), "1e12");
        assert_eq!(fmt_exact(0.5), "0.5");
        assert_eq!(clap_default(1e-11), "1e-11");
        for &x in &[
            1e-11,
            1.0 / 3.0,
            1e-300,
            123456.789,
            7e15,
            f64::MIN_POSITIVE,
        ] {
            let s = fmt_exact(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }
}
