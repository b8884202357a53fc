//! SI units as dimension exponents, and dimensional analysis of model expressions.
//!
//! A unit string is a product of SI units with integer (or rational `^(1/2)`) powers and at most
//! one `/` (everything after it is in the denominator): `kg`, `N/m`, `kg*m^2`, `m/s^2`,
//! `N*m/rad`, `1` (dimensionless). Known units: `kg g m mm cm km s ms min h rad deg Hz N kN J W Pa`
//! (prefixes only where listed; scale factors are ignored: only the dimension is checked).
//! `rad` and `deg` are dimensionless.

use hamel_sym::{Context, ExprId, Node, SymbolId};

/// Exponents of mass (kg), length (m) and time (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dim(pub [f64; 3]);

impl Dim {
    pub const NONE: Dim = Dim([0.0, 0.0, 0.0]);
    /// kg m² s⁻² (joule).
    pub const ENERGY: Dim = Dim([1.0, 2.0, -2.0]);
    /// kg m² s⁻³ (watt): the unit of Rayleigh's dissipation function.
    pub const POWER: Dim = Dim([1.0, 2.0, -3.0]);
    /// s.
    pub const TIME: Dim = Dim([0.0, 0.0, 1.0]);
    /// kg.
    pub const MASS: Dim = Dim([1.0, 0.0, 0.0]);
    /// m.
    pub const LENGTH: Dim = Dim([0.0, 1.0, 0.0]);

    pub fn times(self, o: Dim) -> Dim {
        Dim([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    pub fn per(self, o: Dim) -> Dim {
        self.times(o.powf(-1.0))
    }
    pub fn powf(self, p: f64) -> Dim {
        Dim([self.0[0] * p, self.0[1] * p, self.0[2] * p])
    }
    pub fn same(self, o: Dim) -> bool {
        (0..3).all(|i| (self.0[i] - o.0[i]).abs() < 1e-9)
    }
}

impl std::fmt::Display for Dim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        for (i, u) in ["kg", "m", "s"].iter().enumerate() {
            let e = self.0[i];
            if e.abs() < 1e-9 {
                continue;
            }
            if (e - 1.0).abs() < 1e-9 {
                parts.push(u.to_string());
            } else if (e - e.round()).abs() < 1e-9 {
                parts.push(format!("{u}^{}", e.round() as i64));
            } else {
                parts.push(format!("{u}^{e}"));
            }
        }
        if parts.is_empty() {
            write!(f, "1 (dimensionless)")
        } else {
            write!(f, "{}", parts.join("*"))
        }
    }
}

fn base_unit(name: &str) -> Option<Dim> {
    Some(match name {
        "kg" | "g" => Dim::MASS,
        "m" | "mm" | "cm" | "km" => Dim::LENGTH,
        "s" | "ms" | "min" | "h" => Dim::TIME,
        "rad" | "deg" | "1" => Dim::NONE,
        "Hz" => Dim([0.0, 0.0, -1.0]),
        "N" | "kN" => Dim([1.0, 1.0, -2.0]),
        "J" => Dim::ENERGY,
        "W" => Dim::POWER,
        "Pa" => Dim([1.0, -1.0, -2.0]),
        _ => return None,
    })
}

fn parse_power(s: &str) -> Option<f64> {
    let s = s.trim();
    let s = s
        .strip_prefix('(')
        .and_then(|x| x.strip_suffix(')'))
        .unwrap_or(s);
    if let Some((n, d)) = s.split_once('/') {
        let n: f64 = n.trim().parse::<i32>().ok()? as f64;
        let d: f64 = d.trim().parse::<i32>().ok()? as f64;
        if d == 0.0 {
            return None;
        }
        Some(n / d)
    } else {
        Some(s.parse::<i32>().ok()? as f64)
    }
}

/// Parse a unit string into its dimension. The error message says what is wrong.
pub fn parse_unit(src: &str) -> Result<Dim, String> {
    let s = src.trim();
    if s.is_empty() {
        return Err("empty unit string (use \"1\" for dimensionless)".into());
    }
    // Split on a top-level '/' (not inside a parenthesised exponent).
    let mut depth = 0;
    let mut slash = None;
    for (i, ch) in s.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => depth -= 1,
            '/' if depth == 0 => {
                if slash.is_some() {
                    return Err(format!(
                        "unit `{src}` has more than one `/`: write e.g. `m/s^2` or `kg/(m*s)` as `kg/m/s` is ambiguous"
                    ));
                }
                slash = Some(i);
            }
            _ => {}
        }
    }
    let (num, den) = match slash {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s, None),
    };
    let mut d = product(num, src)?;
    if let Some(den) = den {
        let den = den.trim();
        let den = den
            .strip_prefix('(')
            .and_then(|x| x.strip_suffix(')'))
            .unwrap_or(den);
        d = d.per(product(den, src)?);
    }
    Ok(d)
}

fn product(s: &str, src: &str) -> Result<Dim, String> {
    let mut d = Dim::NONE;
    for factor in s.split(['*', '.', ' ']).filter(|f| !f.trim().is_empty()) {
        let (name, p) = match factor.split_once('^') {
            Some((n, p)) => (
                n.trim(),
                parse_power(p).ok_or_else(|| format!("bad exponent `{p}` in unit `{src}`"))?,
            ),
            None => (factor.trim(), 1.0),
        };
        let b = base_unit(name).ok_or_else(|| {
            format!(
                "unknown unit `{name}` in `{src}` (known: kg g m mm cm km s ms min h rad deg Hz N kN J W Pa, \
                 combined with `*`, `^` and one `/`)"
            )
        })?;
        d = d.times(b.powf(p));
    }
    Ok(d)
}

/// The dimension of an expression, given the dimension of each symbol (`None`: unknown, which
/// makes every expression containing it unknown and unchecked). `Err` names the offending
/// subexpression: a sum of unlike terms, a function of a dimensional argument, a dimensional
/// exponent.
pub fn dimension_of(
    ctx: &Context,
    e: ExprId,
    sym_dim: &dyn Fn(SymbolId) -> Option<Dim>,
) -> Result<Option<Dim>, String> {
    let order = ctx.topo_order(&[e]);
    let mut dims: hamel_sym::expr::FxMap<ExprId, Option<Dim>> = Default::default();
    for x in order {
        let d = match ctx.node(x) {
            // zero has every unit
            Node::Num(n) if n.is_zero() => None,
            Node::Num(_) => Some(Dim::NONE),
            Node::Undefined => None,
            Node::Sym(s) => sym_dim(*s),
            Node::Add(ts) => {
                let mut acc: Option<(Dim, ExprId)> = None;
                let mut unknown = false;
                for t in ts.iter() {
                    match dims[t] {
                        None => unknown = true,
                        Some(dt) => match acc {
                            None => acc = Some((dt, *t)),
                            Some((da, ta)) => {
                                if !da.same(dt) {
                                    return Err(format!(
                                        "adds terms of different units: `{}` is {} but `{}` is {}",
                                        show(ctx, ta),
                                        da,
                                        show(ctx, *t),
                                        dt
                                    ));
                                }
                            }
                        },
                    }
                }
                if unknown {
                    None
                } else {
                    acc.map(|a| a.0)
                }
            }
            Node::Mul(fs) => {
                let mut d = Some(Dim::NONE);
                for f in fs.iter() {
                    d = match (d, dims[f]) {
                        (Some(a), Some(b)) => Some(a.times(b)),
                        _ => None,
                    };
                }
                d
            }
            Node::Pow(b, ex) => {
                if let Some(de) = dims[ex] {
                    if !de.same(Dim::NONE) {
                        return Err(format!("exponent `{}` has units {}", show(ctx, *ex), de));
                    }
                }
                match (dims[b], ctx.as_number(*ex)) {
                    (Some(db), Some(n)) => Some(db.powf(n.to_f64())),
                    (Some(db), None) if db.same(Dim::NONE) => Some(Dim::NONE),
                    (Some(db), None) => {
                        return Err(format!(
                            "`{}` with units {} raised to a symbolic power",
                            show(ctx, *b),
                            db
                        ))
                    }
                    (None, _) => None,
                }
            }
            Node::Func(f, a) => {
                if let Some(da) = dims[a] {
                    if !da.same(Dim::NONE) && !matches!(f, hamel_sym::Func::Abs) {
                        return Err(format!(
                            "{}(...) of `{}` which has units {}",
                            f.name(),
                            show(ctx, *a),
                            da
                        ));
                    }
                }
                match f {
                    hamel_sym::Func::Abs => dims[a],
                    _ => Some(Dim::NONE),
                }
            }
            // atan2(y, x): an angle of two quantities of the same units
            Node::Func2(f, a, b) => {
                if let (Some(da), Some(db)) = (dims[a], dims[b]) {
                    if !da.same(db) {
                        return Err(format!(
                            "{}(...) of `{}` with units {} and `{}` with units {}",
                            f.name(),
                            show(ctx, *a),
                            da,
                            show(ctx, *b),
                            db
                        ));
                    }
                }
                Some(Dim::NONE)
            }
        };
        dims.insert(x, d);
    }
    Ok(dims[&e])
}

/// A short readable rendering of an expression for messages.
pub(crate) fn show(ctx: &Context, e: ExprId) -> String {
    let s = hamel_sym::print::to_text(ctx, e);
    if s.chars().count() > 80 {
        let cut: String = s.chars().take(77).collect();
        format!("{cut}...")
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_units() {
        assert!(parse_unit("N/m").unwrap().same(Dim([1.0, 0.0, -2.0])));
        assert!(parse_unit("kg*m^2").unwrap().same(Dim([1.0, 2.0, 0.0])));
        assert!(parse_unit("m/s^2").unwrap().same(Dim([0.0, 1.0, -2.0])));
        assert!(parse_unit("J").unwrap().same(Dim::ENERGY));
        assert!(parse_unit("N*m/rad").unwrap().same(Dim::ENERGY));
        assert!(parse_unit("rad").unwrap().same(Dim::NONE));
        assert!(parse_unit("kg/(m*s)").unwrap().same(Dim([1.0, -1.0, -1.0])));
        assert!(parse_unit("Hz").unwrap().same(Dim([0.0, 0.0, -1.0])));
    }

    #[test]
    fn bad_units_are_errors() {
        assert!(parse_unit("furlong").unwrap_err().contains("furlong"));
        assert!(parse_unit("m^x").is_err());
        assert!(parse_unit("").is_err());
        assert!(parse_unit("m/s/s").is_err());
    }

    #[test]
    fn atan2_takes_two_quantities_of_one_unit_and_is_an_angle() {
        let mut c = Context::new();
        let e = hamel_sym::parse(&mut c, "atan2(w, u)").unwrap();
        let f = hamel_sym::parse(&mut c, "atan2(w, l)").unwrap();
        let (w, u, l) = (c.lookup("w"), c.lookup("u"), c.lookup("l"));
        let speed = parse_unit("m/s").unwrap();
        let dim = |s: SymbolId| {
            let x = Some(c.symbol_info(s).expr());
            if x == w || x == u {
                Some(speed)
            } else if x == l {
                Some(parse_unit("m").unwrap())
            } else {
                None
            }
        };
        assert!(dimension_of(&c, e, &dim).unwrap().unwrap().same(Dim::NONE));
        let err = dimension_of(&c, f, &dim).unwrap_err();
        assert!(err.starts_with("atan2(...) of `w` with units"), "{err}");
    }
}
