//! Units: dimensions, conversion to SI, and dimensional analysis of model expressions.
//!
//! A unit string is a product of units with integer (or rational `^(1/2)`) powers, separated by
//! `*`, `.` or spaces, and at most one `/` (everything after it is in the denominator): `kg`,
//! `N/m`, `kg*m^2`, `m/s^2`, `N m/deg`, `lbf/ft^2`, `kg/(m*s)`, `1` (dimensionless). Every
//! unit listed in [`UNITS`] converts to SI by its factor ([`Unit::scale_to_si`]); anything
//! else is refused. Angles (`rad`, `deg`) are dimensionless, but `deg` converts (`π/180`).
//! Temperatures are absolute (`K`); offset scales (°C, °F) are refused, since a factor cannot
//! convert them.

use hamel_sym::{Context, ExprId, Node, SymbolId};

/// Exponents of mass (kg), length (m), time (s) and temperature (K).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dim(pub [f64; 4]);

impl Dim {
    pub const NONE: Dim = Dim([0.0, 0.0, 0.0, 0.0]);
    /// kg m² s⁻² (joule).
    pub const ENERGY: Dim = Dim([1.0, 2.0, -2.0, 0.0]);
    /// kg m² s⁻³ (watt): the unit of Rayleigh's dissipation function.
    pub const POWER: Dim = Dim([1.0, 2.0, -3.0, 0.0]);
    /// s.
    pub const TIME: Dim = Dim([0.0, 0.0, 1.0, 0.0]);
    /// kg.
    pub const MASS: Dim = Dim([1.0, 0.0, 0.0, 0.0]);
    /// m.
    pub const LENGTH: Dim = Dim([0.0, 1.0, 0.0, 0.0]);
    /// kg m s⁻² (newton).
    pub const FORCE: Dim = Dim([1.0, 1.0, -2.0, 0.0]);
    /// kg m⁻¹ s⁻² (pascal).
    pub const PRESSURE: Dim = Dim([1.0, -1.0, -2.0, 0.0]);
    /// m s⁻¹.
    pub const SPEED: Dim = Dim([0.0, 1.0, -1.0, 0.0]);
    /// K.
    pub const TEMPERATURE: Dim = Dim([0.0, 0.0, 0.0, 1.0]);

    pub fn times(self, o: Dim) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i] + o.0[i]))
    }
    pub fn per(self, o: Dim) -> Dim {
        self.times(o.powf(-1.0))
    }
    pub fn powf(self, p: f64) -> Dim {
        Dim(self.0.map(|e| e * p))
    }
    pub fn same(self, o: Dim) -> bool {
        (0..4).all(|i| (self.0[i] - o.0[i]).abs() < 1e-9)
    }
    /// The SI base units of this dimension, `kg*m^2/s^2` style (`1` when dimensionless).
    pub fn si_string(self) -> String {
        let names = ["kg", "m", "s", "K"];
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (i, u) in names.iter().enumerate() {
            let e = self.0[i];
            if e.abs() < 1e-9 {
                continue;
            }
            let (list, e) = if e > 0.0 {
                (&mut num, e)
            } else {
                (&mut den, -e)
            };
            list.push(power_text(u, e));
        }
        match (num.is_empty(), den.is_empty()) {
            (true, true) => "1".into(),
            (false, true) => num.join("*"),
            (true, false) => format!("1/{}", paren(&den)),
            (false, false) => format!("{}/{}", num.join("*"), paren(&den)),
        }
    }
}

fn power_text(u: &str, e: f64) -> String {
    if (e - 1.0).abs() < 1e-9 {
        u.to_string()
    } else if (e - e.round()).abs() < 1e-9 {
        format!("{u}^{}", e.round() as i64)
    } else {
        format!("{u}^({e})")
    }
}

fn paren(parts: &[String]) -> String {
    if parts.len() == 1 {
        parts[0].clone()
    } else {
        format!("({})", parts.join("*"))
    }
}

impl std::fmt::Display for Dim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        for (i, u) in ["kg", "m", "s", "K"].iter().enumerate() {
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

/// One known unit: its name, dimension, factor to SI and the SI unit it converts to.
#[derive(Clone, Copy, Debug)]
pub struct KnownUnit {
    /// As written in a unit string.
    pub name: &'static str,
    pub dim: Dim,
    /// `value_in_SI = value × scale_to_si`.
    pub scale_to_si: f64,
    /// The SI unit of the same kind (`m` for `ft`, `rad` for `deg`, `Pa` for `psi`).
    pub si_name: &'static str,
    /// What it is, for the reference.
    pub what: &'static str,
}

const LB: f64 = 0.453_592_37; // kg, exact (international pound, 1959)
const FT: f64 = 0.3048; // m, exact (international foot, 1959)
const G0: f64 = 9.806_65; // m/s², standard gravity, exact (CGPM 1901)
const LBF: f64 = LB * G0; // N: 4.4482216152605
const NMI: f64 = 1852.0; // m, exact

const fn u(
    name: &'static str,
    dim: Dim,
    scale_to_si: f64,
    si_name: &'static str,
    what: &'static str,
) -> KnownUnit {
    KnownUnit {
        name,
        dim,
        scale_to_si,
        si_name,
        what,
    }
}

/// Every unit a unit string may use. Exact factors from the definitions (NIST SP 811, 2008,
/// Appendix B): `in` = 0.0254 m, `ft` = 0.3048 m, `mi` = 1609.344 m, `nmi` = 1852 m,
/// `lb` = 0.45359237 kg, `lbf` = lb × 9.80665 m/s², `slug` = lbf·s²/ft, `psi` = lbf/in²,
/// `psf` = lbf/ft², `kt` = nmi/h.
pub const UNITS: &[KnownUnit] = &[
    u("1", Dim::NONE, 1.0, "1", "dimensionless"),
    u("kg", Dim::MASS, 1.0, "kg", "kilogram"),
    u("g", Dim::MASS, 1e-3, "kg", "gram"),
    u("lb", Dim::MASS, LB, "kg", "pound (mass)"),
    u("slug", Dim::MASS, LBF / FT, "kg", "slug (lbf s^2/ft)"),
    u("m", Dim::LENGTH, 1.0, "m", "metre"),
    u("mm", Dim::LENGTH, 1e-3, "m", "millimetre"),
    u("cm", Dim::LENGTH, 1e-2, "m", "centimetre"),
    u("km", Dim::LENGTH, 1e3, "m", "kilometre"),
    u("in", Dim::LENGTH, 0.0254, "m", "inch"),
    u("ft", Dim::LENGTH, FT, "m", "foot"),
    u("mi", Dim::LENGTH, 1609.344, "m", "statute mile"),
    u("nmi", Dim::LENGTH, NMI, "m", "nautical mile"),
    u("s", Dim::TIME, 1.0, "s", "second"),
    u("ms", Dim::TIME, 1e-3, "s", "millisecond"),
    u("min", Dim::TIME, 60.0, "s", "minute"),
    u("h", Dim::TIME, 3600.0, "s", "hour"),
    u("rad", Dim::NONE, 1.0, "rad", "radian"),
    u(
        "deg",
        Dim::NONE,
        std::f64::consts::PI / 180.0,
        "rad",
        "degree",
    ),
    u("Hz", Dim([0.0, 0.0, -1.0, 0.0]), 1.0, "Hz", "hertz (1/s)"),
    u("N", Dim::FORCE, 1.0, "N", "newton"),
    u("kN", Dim::FORCE, 1e3, "N", "kilonewton"),
    u("lbf", Dim::FORCE, LBF, "N", "pound-force"),
    u("Pa", Dim::PRESSURE, 1.0, "Pa", "pascal"),
    u("kPa", Dim::PRESSURE, 1e3, "Pa", "kilopascal"),
    u(
        "psi",
        Dim::PRESSURE,
        LBF / (0.0254 * 0.0254),
        "Pa",
        "lbf/in^2",
    ),
    u("psf", Dim::PRESSURE, LBF / (FT * FT), "Pa", "lbf/ft^2"),
    u("J", Dim::ENERGY, 1.0, "J", "joule"),
    u("W", Dim::POWER, 1.0, "W", "watt"),
    u("kt", Dim::SPEED, NMI / 3600.0, "m/s", "knot (nmi/h)"),
    u("K", Dim::TEMPERATURE, 1.0, "K", "kelvin"),
];

/// A parsed unit string: its dimension, its factor to SI and the SI unit it converts to.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// The unit as written (trimmed).
    pub text: String,
    pub dim: Dim,
    /// `value_in_SI = value × scale_to_si` (`1/3.6` for `km/h`, `π/180` for `deg`).
    pub scale_to_si: f64,
    /// The SI unit the value converts to, factor by factor: `m/s` for `km/h`, `N*m/rad` for
    /// `N m/deg`, `N/m^2` for `lbf/ft^2`.
    pub si: String,
}

impl Unit {
    /// Whether the unit is SI already (factor 1).
    pub fn is_si(&self) -> bool {
        self.scale_to_si == 1.0
    }
}

/// A value in `unit` converted to SI.
pub fn to_si(value: f64, unit: &Unit) -> f64 {
    value * unit.scale_to_si
}

/// A value in SI converted to `unit`.
pub fn from_si(value: f64, unit: &Unit) -> f64 {
    value / unit.scale_to_si
}

fn lookup(name: &str) -> Option<&'static KnownUnit> {
    UNITS.iter().find(|u| u.name == name)
}

fn known_list() -> String {
    UNITS
        .iter()
        .filter(|u| u.name != "1")
        .map(|u| u.name)
        .collect::<Vec<_>>()
        .join(" ")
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

/// Parse a unit string (see the module doc). The error says what is wrong and lists the
/// units that convert.
pub fn parse_unit(src: &str) -> Result<Unit, String> {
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
    let (mut dim, mut scale, num_si) = product(num, src)?;
    let mut si = num_si.join("*");
    if let Some(den) = den {
        let den = den.trim();
        let den = den
            .strip_prefix('(')
            .and_then(|x| x.strip_suffix(')'))
            .unwrap_or(den);
        // a parenthesised denominator may hold a quotient of its own: `N/(km/h)`
        let d = parse_unit(den).map_err(|e| format!("in the denominator of `{src}`: {e}"))?;
        dim = dim.per(d.dim);
        scale /= d.scale_to_si;
        if si.is_empty() {
            si = "1".into();
        }
        let simple = !d.si.contains(['*', '/', ' ']);
        si = if simple {
            format!("{si}/{}", d.si)
        } else {
            format!("{si}/({})", d.si)
        };
    }
    if si.is_empty() {
        si = "1".into();
    }
    Ok(Unit {
        text: s.to_string(),
        dim,
        scale_to_si: scale,
        si,
    })
}

/// Dimension, factor and SI factor names of a product of units.
fn product(s: &str, src: &str) -> Result<(Dim, f64, Vec<String>), String> {
    let mut d = Dim::NONE;
    let mut scale = 1.0;
    let mut si = Vec::new();
    for factor in s.split(['*', '.', ' ']).filter(|f| !f.trim().is_empty()) {
        let (name, p) = match factor.split_once('^') {
            Some((n, p)) => (
                n.trim(),
                parse_power(p).ok_or_else(|| format!("bad exponent `{p}` in unit `{src}`"))?,
            ),
            None => (factor.trim(), 1.0),
        };
        if ["degC", "°C", "degF", "°F", "celsius", "fahrenheit"].contains(&name) {
            return Err(format!(
                "unit `{name}` in `{src}`: temperature scales with an offset (°C, °F) do not convert by a factor; give absolute temperatures in kelvin (`K`)"
            ));
        }
        let b = lookup(name).ok_or_else(|| {
            format!(
                "unknown unit `{name}` in `{src}` (units that convert to SI: {}; combined with `*` or spaces, `^` and one `/`)",
                known_list()
            )
        })?;
        d = d.times(b.dim.powf(p));
        scale *= if p == p.round() && p.abs() < 64.0 {
            b.scale_to_si.powi(p as i32)
        } else {
            b.scale_to_si.powf(p)
        };
        if b.si_name != "1" {
            // `kt` converts to `m/s`: parenthesise composite SI names under a power
            let base = if b.si_name.contains('/') && (p - 1.0).abs() > 1e-9 {
                format!("({})", b.si_name)
            } else {
                b.si_name.to_string()
            };
            si.push(power_text(&base, p));
        }
    }
    Ok((d, scale, si))
}

/// A quantity typed as `VALUE` or `VALUE UNIT` (`50`, `50 km/h`, `5 deg`, `-3.2e-1 N m/deg`)
/// for something declared in `declared` (its unit in the model file; `None`: no unit given
/// there), converted to SI. A bare number is in the declared unit (as the model file's own
/// values are); a given unit must have the declared unit's dimension. `what` names the
/// quantity in messages (`parameter U`).
pub fn quantity_to_si(text: &str, declared: Option<&str>, what: &str) -> Result<f64, String> {
    let t = text.trim();
    // the number is the longest prefix that parses
    let split = t
        .char_indices()
        .map(|(i, _)| i)
        .chain([t.len()])
        .rev()
        .find(|&i| t[..i].trim().parse::<f64>().is_ok());
    let Some(i) = split else {
        return Err(format!(
            "{what}: `{t}` is not a number with an optional unit (e.g. `50` or `50 km/h`)"
        ));
    };
    let value: f64 = t[..i].trim().parse().expect("checked");
    if !value.is_finite() {
        return Err(format!("{what}: `{t}` is not a finite number"));
    }
    let unit_text = t[i..].trim();
    value_to_si(
        value,
        (!unit_text.is_empty()).then_some(unit_text),
        declared,
        what,
    )
}

/// `value` in the unit `given` (`None`: a bare number, in the declared unit) for something
/// declared in `declared` (`None`: no unit declared, so a bare number is SI), in SI. A given
/// unit must have the declared dimension. `what` names the quantity in messages.
pub fn value_to_si(
    value: f64,
    given: Option<&str>,
    declared: Option<&str>,
    what: &str,
) -> Result<f64, String> {
    let declared = match declared {
        Some(d) => Some(parse_unit(d).map_err(|e| format!("{what}: declared unit: {e}"))?),
        None => None,
    };
    let Some(given) = given else {
        return Ok(match &declared {
            Some(d) => to_si(value, d),
            None => value,
        });
    };
    let given = parse_unit(given).map_err(|e| format!("{what}: {e}"))?;
    if let Some(d) = &declared {
        if !d.dim.same(given.dim) {
            return Err(format!(
                "{what} is declared in `{}` ({}) but `{}` is {}: give a unit of the same kind",
                d.text, d.dim, given.text, given.dim
            ));
        }
    }
    Ok(to_si(value, &given))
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

    fn dim(s: &str) -> Dim {
        parse_unit(s).unwrap().dim
    }

    #[test]
    fn common_units() {
        assert!(dim("N/m").same(Dim([1.0, 0.0, -2.0, 0.0])));
        assert!(dim("kg*m^2").same(Dim([1.0, 2.0, 0.0, 0.0])));
        assert!(dim("m/s^2").same(Dim([0.0, 1.0, -2.0, 0.0])));
        assert!(dim("J").same(Dim::ENERGY));
        assert!(dim("N*m/rad").same(Dim::ENERGY));
        assert!(dim("rad").same(Dim::NONE));
        assert!(dim("kg/(m*s)").same(Dim([1.0, -1.0, -1.0, 0.0])));
        assert!(dim("Hz").same(Dim([0.0, 0.0, -1.0, 0.0])));
        assert!(dim("K").same(Dim([0.0, 0.0, 0.0, 1.0])));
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
        let speed = parse_unit("m/s").unwrap().dim;
        let dim = |s: SymbolId| {
            let x = Some(c.symbol_info(s).expr());
            if x == w || x == u {
                Some(speed)
            } else if x == l {
                Some(parse_unit("m").unwrap().dim)
            } else {
                None
            }
        };
        assert!(dimension_of(&c, e, &dim).unwrap().unwrap().same(Dim::NONE));
        let err = dimension_of(&c, f, &dim).unwrap_err();
        assert!(err.starts_with("atan2(...) of `w` with units"), "{err}");
    }
}
