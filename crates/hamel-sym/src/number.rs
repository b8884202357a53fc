//! Numbers of the expression engine: exact rationals over `i128` and `f64` constants.
//!
//! Rational arithmetic is exact; an operation whose exact result would overflow `i128` falls
//! back to the nearest `f64` (documented, deliberate: derived equations of motion never get
//! near that size in practice, and a float keeps the result usable). Any operation with a float
//! operand gives a float.

use std::cmp::Ordering;
use std::fmt;

/// An exact rational `num/den` (`den > 0`, lowest terms) or an `f64`.
#[derive(Clone, Copy, Debug)]
pub enum Number {
    Rational(i128, i128),
    Float(f64),
}

/// Greatest common divisor of `|a|` and `|b|`; safe for `i128::MIN` (whose gcd with anything
/// but a power of two fits in `i128`; `gcd(MIN, 0)` and `gcd(MIN, MIN)` saturate to `i128::MAX`,
/// which only makes a reduction fall through to the float fallback).
fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        let r = a % b;
        a = b;
        b = r;
    }
    i128::try_from(a).unwrap_or(i128::MAX)
}

// `add`, `mul`, … are named like the operator traits on purpose; `div` and `recip` are
// fallible (division by zero), so the traits would not fit all of them.
#[allow(clippy::should_implement_trait)]
impl Number {
    pub const ZERO: Number = Number::Rational(0, 1);
    pub const ONE: Number = Number::Rational(1, 1);
    pub const MINUS_ONE: Number = Number::Rational(-1, 1);

    /// The integer `n`.
    pub fn int(n: i128) -> Number {
        Number::Rational(n, 1)
    }

    /// `num/den` in lowest terms; `None` when `den == 0`.
    pub fn rational(num: i128, den: i128) -> Option<Number> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den);
        let (mut n, mut d) = (num / g.max(1), den / g.max(1));
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Number::Rational(n, d))
    }

    /// An `f64` constant; `-0.0` is normalised to `0.0` so equal values hash alike.
    pub fn float(x: f64) -> Number {
        Number::Float(if x == 0.0 {
            0.0
        } else if x.is_nan() {
            f64::NAN
        } else {
            x
        })
    }

    pub fn to_f64(self) -> f64 {
        match self {
            Number::Rational(n, d) => n as f64 / d as f64,
            Number::Float(x) => x,
        }
    }

    pub fn is_zero(self) -> bool {
        match self {
            Number::Rational(n, _) => n == 0,
            Number::Float(x) => x == 0.0,
        }
    }

    pub fn is_one(self) -> bool {
        matches!(self, Number::Rational(1, 1)) || matches!(self, Number::Float(x) if x == 1.0)
    }

    pub fn is_negative(self) -> bool {
        match self {
            Number::Rational(n, _) => n < 0,
            Number::Float(x) => x < 0.0,
        }
    }

    /// `Some(n)` when the number is an exact integer.
    pub fn as_integer(self) -> Option<i128> {
        match self {
            Number::Rational(n, 1) => Some(n),
            _ => None,
        }
    }

    pub fn is_exact(self) -> bool {
        matches!(self, Number::Rational(..))
    }

    pub fn neg(self) -> Number {
        match self {
            Number::Rational(n, d) => match n.checked_neg() {
                Some(m) => Number::Rational(m, d),
                None => Number::float(-(n as f64) / d as f64),
            },
            Number::Float(x) => Number::float(-x),
        }
    }

    pub fn add(self, o: Number) -> Number {
        match (self, o) {
            (Number::Rational(a, b), Number::Rational(c, d)) => {
                let g = gcd(b, d);
                let r = (|| {
                    let bd = b.checked_div(g)?.checked_mul(d)?;
                    let num = a.checked_mul(d / g)?.checked_add(c.checked_mul(b / g)?)?;
                    Number::rational(num, bd)
                })();
                r.unwrap_or_else(|| Number::float(self.to_f64() + o.to_f64()))
            }
            _ => Number::float(self.to_f64() + o.to_f64()),
        }
    }

    pub fn sub(self, o: Number) -> Number {
        self.add(o.neg())
    }

    pub fn mul(self, o: Number) -> Number {
        match (self, o) {
            (Number::Rational(a, b), Number::Rational(c, d)) => {
                let g1 = gcd(a, d).max(1);
                let g2 = gcd(c, b).max(1);
                let r = (|| {
                    let n = (a / g1).checked_mul(c / g2)?;
                    let m = (b / g2).checked_mul(d / g1)?;
                    Number::rational(n, m)
                })();
                r.unwrap_or_else(|| Number::float(self.to_f64() * o.to_f64()))
            }
            _ => Number::float(self.to_f64() * o.to_f64()),
        }
    }

    /// `1/self`; `None` for zero.
    pub fn recip(self) -> Option<Number> {
        match self {
            Number::Rational(0, _) => None,
            Number::Rational(n, d) => Number::rational(d, n),
            Number::Float(0.0) => None,
            Number::Float(x) => Some(Number::float(1.0 / x)),
        }
    }

    /// `self / o`; `None` for division by zero.
    pub fn div(self, o: Number) -> Option<Number> {
        Some(self.mul(o.recip()?))
    }

    /// `self^e` for an integer exponent; `None` for `0^negative` or an exact result too large
    /// to be worth keeping exact (then the caller keeps the power symbolic).
    pub fn powi(self, e: i128) -> Option<Number> {
        if e < 0 {
            return self.recip()?.powi(-e);
        }
        match self {
            Number::Float(x) => Some(Number::float(x.powf(e as f64))),
            Number::Rational(n, d) => {
                let e32 = u32::try_from(e).ok()?;
                let nn = n.checked_pow(e32)?;
                let dd = d.checked_pow(e32)?;
                Number::rational(nn, dd)
            }
        }
    }

    /// Exact `k`-th root of a rational when it exists (`4/9 -> 2/3` for k = 2).
    pub fn exact_root(self, k: u32) -> Option<Number> {
        let Number::Rational(n, d) = self else {
            return None;
        };
        if n < 0 && k.is_multiple_of(2) {
            return None;
        }
        let root = |v: i128| -> Option<i128> {
            let neg = v < 0;
            let a = v.unsigned_abs();
            let mut r = (a as f64).powf(1.0 / k as f64).round() as u128;
            for cand in [r.saturating_sub(1), r, r + 1] {
                if cand.checked_pow(k) == Some(a) {
                    r = cand;
                    let r = r as i128;
                    return Some(if neg { -r } else { r });
                }
            }
            None
        };
        Number::rational(root(n)?, root(d)?)
    }

    /// Total order used for canonical sorting (floats after rationals, by value).
    pub fn total_cmp(self, o: Number) -> Ordering {
        match (self, o) {
            (Number::Rational(a, b), Number::Rational(c, d)) => {
                // compare a/b with c/d without overflow where possible
                match (a.checked_mul(d), c.checked_mul(b)) {
                    (Some(x), Some(y)) => x.cmp(&y),
                    _ => self.to_f64().total_cmp(&o.to_f64()),
                }
            }
            (Number::Rational(..), Number::Float(_)) => Ordering::Less,
            (Number::Float(_), Number::Rational(..)) => Ordering::Greater,
            (Number::Float(x), Number::Float(y)) => x.total_cmp(&y),
        }
    }
}

impl PartialEq for Number {
    fn eq(&self, o: &Number) -> bool {
        match (self, o) {
            (Number::Rational(a, b), Number::Rational(c, d)) => a == c && b == d,
            (Number::Float(x), Number::Float(y)) => x.to_bits() == y.to_bits(),
            _ => false,
        }
    }
}
impl Eq for Number {}

impl std::hash::Hash for Number {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        match self {
            Number::Rational(n, d) => {
                0u8.hash(h);
                n.hash(h);
                d.hash(h);
            }
            Number::Float(x) => {
                1u8.hash(h);
                x.to_bits().hash(h);
            }
        }
    }
}

impl fmt::Display for Number {
    /// Parser-readable: `3`, `-1/2`, floats in Rust's shortest round-trip form (always with a
    /// `.` or exponent so they read back as floats).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Number::Rational(n, 1) => write!(f, "{n}"),
            Number::Rational(n, d) => write!(f, "{n}/{d}"),
            Number::Float(x) => {
                let s = format!("{x:?}");
                f.write_str(&s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rational_arithmetic_is_exact_and_reduced() {
        let a = Number::rational(1, 3).unwrap();
        let b = Number::rational(1, 6).unwrap();
        assert_eq!(a.add(b), Number::rational(1, 2).unwrap());
        assert_eq!(a.mul(b), Number::rational(1, 18).unwrap());
        assert_eq!(a.div(b), Some(Number::int(2)));
        assert_eq!(Number::rational(2, -4), Number::rational(-1, 2));
        assert_eq!(Number::int(0).recip(), None);
        assert_eq!(
            Number::rational(2, 3).unwrap().powi(-2),
            Number::rational(9, 4)
        );
        assert_eq!(
            Number::rational(4, 9).unwrap().exact_root(2),
            Number::rational(2, 3)
        );
        assert_eq!(Number::int(2).exact_root(2), None);
    }

    #[test]
    fn extreme_integers_do_not_panic() {
        let min = Number::int(i128::MIN);
        let r = min.add(Number::int(-1));
        assert!(matches!(r, Number::Float(_)));
        assert!(Number::rational(i128::MIN, -1).is_none());
        assert_eq!(
            Number::rational(i128::MIN, 2),
            Some(Number::int(i128::MIN / 2))
        );
        let _ = min.mul(min).neg().sub(Number::int(i128::MAX));
        assert!(
            matches!(Number::float(f64::NAN), Number::Float(x) if x.to_bits() == f64::NAN.to_bits())
        );
    }

    #[test]
    fn overflow_falls_back_to_float() {
        let big = Number::int(i128::MAX / 2);
        let r = big.mul(Number::int(4));
        assert!(matches!(r, Number::Float(_)));
        assert!((r.to_f64() - 2.0 * i128::MAX as f64).abs() / r.to_f64() < 1e-12);
    }
}
