//! The `sym!` macro for one-line identity tests (test support, not a modelling API).
//!
//! ```
//! use hamel_sym::sym;
//! sym!("d(sin(x)^2, x)" => "2*sin(x)*cos(x)");      // equal: `equivalent(lhs, rhs)`
//! sym!("expand((x + 1)^2)" =>> "x^2 + 2*x + 1");     // identical canonical form (same ExprId)
//! sym!(coords "x"; "dt(x^2)" => "2*x*x'");           // declare coordinates first
//! ```
//!
//! Both sides are read in one fresh [`Context`]. Operation calls may appear anywhere in a
//! side (`dt(d(L, x')) - d(L, x)`) and nest:
//!
//! | call | meaning |
//! |---|---|
//! | `d(e, x)`, `d(e, x, n)` | `∂e/∂x`, `∂^n e/∂x^n` (`x` may be a subexpression) |
//! | `dt(e)` | total time derivative |
//! | `expand(e)`, `simplify(e)`, `trigsimp(e)`, `together(e)`, `normal(e)` | the passes (`normal` = `trig_normal`) |
//! | `coeff(e, x, n)` | coefficient of `x^n` |
//! | `collect(e, x, y, …)` | collect in `x, y, …` |
//! | `subs(e, x = v, …)` | simultaneous substitution |
//! | `taylor(e, x = p, y = q, …, n)` | Taylor polynomial of total order `n` |
//!
//! `=>` passes when [`Context::equivalent`] holds (canonical form of `lhs − rhs` is zero, so
//! it is independent of how `simplify` chooses to write things); `=>>` passes when both
//! sides are the very same canonical expression (use it to pin down the exact form an
//! operation returns). A failure panics with both sides printed.

use crate::expr::{Context, ExprId, Node};

/// `sym!("lhs" => "rhs")`, `sym!("lhs" =>> "rhs")`, optionally `sym!(coords "x, y"; …)`.
#[macro_export]
macro_rules! sym {
    (coords $c:literal; $lhs:literal =>> $rhs:literal) => {
        $crate::testing::check($c, $lhs, $rhs, true)
    };
    (coords $c:literal; $lhs:literal => $rhs:literal) => {
        $crate::testing::check($c, $lhs, $rhs, false)
    };
    ($lhs:literal =>> $rhs:literal) => {
        $crate::testing::check("", $lhs, $rhs, true)
    };
    ($lhs:literal => $rhs:literal) => {
        $crate::testing::check("", $lhs, $rhs, false)
    };
}

/// The macro's worker: panics with a readable message when the identity fails.
pub fn check(coords: &str, lhs: &str, rhs: &str, identical: bool) {
    let mut ctx = Context::new();
    for c in coords.split(',').map(str::trim).filter(|c| !c.is_empty()) {
        ctx.coordinate(c);
    }
    let l = eval_side(&mut ctx, lhs).unwrap_or_else(|e| panic!("left side `{lhs}`: {e}"));
    let r = eval_side(&mut ctx, rhs).unwrap_or_else(|e| panic!("right side `{rhs}`: {e}"));
    let ok = if identical {
        l == r
    } else {
        ctx.equivalent(l, r)
    };
    if !ok {
        let diff = ctx.sub(l, r);
        let nf = ctx.trig_normal(diff);
        panic!(
            "sym! identity failed ({}):\n  `{lhs}`\n    gives {}\n  `{rhs}`\n    gives {}\n  normal form of the difference: {}",
            if identical { "=>>, identical" } else { "=>, equivalent" },
            show(&ctx, l),
            show(&ctx, r),
            show(&ctx, nf)
        );
    }
}

/// The operation names `eval_side` recognises.
const OPS: [&str; 11] = [
    "d", "dt", "expand", "simplify", "trigsimp", "together", "normal", "coeff", "collect", "subs",
    "taylor",
];

/// Read one side: an expression in the parser's syntax in which operation calls (see the
/// module docs) may appear anywhere (`dt(d(L, x')) - d(L, x)`); each call is evaluated, stood
/// in for by a placeholder symbol while the rest is parsed, and substituted back.
pub fn eval_side(ctx: &mut Context, src: &str) -> Result<ExprId, String> {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let s = src.trim();
    let b = s.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = String::with_capacity(s.len());
    let mut map = Vec::new();
    let mut i = 0;
    let mut copied = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_alphabetic() || b[i] == b'_')
            && (i == 0 || !(ident(b[i - 1]) || b[i - 1] == b'\''));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < b.len() && ident(b[j]) {
            j += 1;
        }
        if j < b.len() && b[j] == b'(' && OPS.contains(&&s[i..j]) {
            let mut depth = 0i32;
            let mut k = j;
            while k < b.len() {
                match b[k] {
                    b'(' => depth += 1,
                    b')' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                k += 1;
            }
            if k == b.len() {
                return Err(format!("unbalanced parentheses after `{}`", &s[i..j]));
            }
            let (name, args) = split_call(&s[i..=k]).ok_or("malformed call")?;
            let v = apply(ctx, name, &args)?;
            let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let ph_name = format!("__sym_op{n}");
            out.push_str(&s[copied..i]);
            out.push_str(&ph_name);
            map.push((ctx.symbol(&ph_name), v));
            i = k + 1;
            copied = i;
        } else {
            i = j;
        }
    }
    out.push_str(&s[copied..]);
    let e = crate::parse::parse(ctx, &out).map_err(|e| format!("{e} in `{out}`"))?;
    Ok(ctx.subs(e, &map))
}

fn apply(ctx: &mut Context, name: &str, args: &[&str]) -> Result<ExprId, String> {
    let want = |n: usize| -> Result<(), String> {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!("{name}(…) takes {n} arguments, got {}", args.len()))
        }
    };
    let int = |s: &str| -> Result<i64, String> {
        s.trim()
            .parse::<i64>()
            .map_err(|_| format!("{name}(…): `{s}` is not an integer"))
    };
    let pair = |ctx: &mut Context, s: &str| -> Result<(ExprId, ExprId), String> {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| format!("{name}(…): expected `x = value`, got `{s}`"))?;
        Ok((eval_side(ctx, k)?, eval_side(ctx, v)?))
    };
    if args.is_empty() {
        return Err(format!("{name}(…) needs arguments"));
    }
    let e = eval_side(ctx, args[0])?;
    Ok(match name {
        "d" => {
            if args.len() != 2 && args.len() != 3 {
                return Err("d(e, x) or d(e, x, n)".into());
            }
            let x = eval_side(ctx, args[1])?;
            let n = if args.len() == 3 { int(args[2])? } else { 1 };
            let mut r = e;
            for _ in 0..n {
                r = ctx.diff(r, x);
            }
            r
        }
        "dt" => {
            want(1)?;
            ctx.dt(e)
        }
        "expand" => {
            want(1)?;
            ctx.expand(e)
        }
        "simplify" => {
            want(1)?;
            ctx.simplify(e)
        }
        "trigsimp" => {
            want(1)?;
            ctx.trigsimp(e)
        }
        "together" => {
            want(1)?;
            ctx.together(e)
        }
        "normal" => {
            want(1)?;
            ctx.trig_normal(e)
        }
        "coeff" => {
            want(3)?;
            let x = eval_side(ctx, args[1])?;
            let n = int(args[2])?;
            ctx.coefficient(e, x, n)
        }
        "collect" => {
            let mut xs = Vec::new();
            for a in &args[1..] {
                xs.push(eval_side(ctx, a)?);
            }
            ctx.collect(e, &xs)
        }
        "subs" => {
            let mut map = Vec::new();
            for a in &args[1..] {
                map.push(pair(ctx, a)?);
            }
            ctx.subs(e, &map)
        }
        "taylor" => {
            if args.len() < 3 {
                return Err("taylor(e, x = p, …, order)".into());
            }
            let n = int(args[args.len() - 1])?;
            let mut map = Vec::new();
            for a in &args[1..args.len() - 1] {
                map.push(pair(ctx, a)?);
            }
            ctx.taylor(e, &map, n.max(0) as u32)
        }
        _ => unreachable!("checked by the caller"),
    })
}

/// `name(a, b, …)` covering the whole string → `(name, [a, b, …])` split at top-level commas.
fn split_call(s: &str) -> Option<(&str, Vec<&str>)> {
    let open = s.find('(')?;
    let name = &s[..open];
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return None;
    }
    if !s.ends_with(')') {
        return None;
    }
    let inner = &s[open + 1..s.len() - 1];
    let mut depth = 0i32;
    let mut args = Vec::new();
    let mut start = 0;
    for (i, ch) in inner.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth < 0 {
                    return None; // `f(a) + g(b)`: the first `(` closes early
                }
            }
            ',' if depth == 0 => {
                args.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if depth != 0 {
        return None;
    }
    args.push(&inner[start..]);
    Some((name, args))
}

/// A plain text rendering for failure messages (test support; recursion is fine here).
pub fn show(ctx: &Context, e: ExprId) -> String {
    match ctx.node(e) {
        Node::Num(n) => {
            if n.is_negative() || matches!(n, crate::Number::Rational(_, d) if *d != 1) {
                format!("({n})")
            } else {
                n.to_string()
            }
        }
        Node::Sym(s) => ctx.symbol_name(*s).to_string(),
        Node::Undefined => "undefined".into(),
        Node::Add(ts) => {
            let v: Vec<String> = ts.iter().map(|&t| show(ctx, t)).collect();
            format!("({})", v.join(" + "))
        }
        Node::Mul(fs) => {
            let v: Vec<String> = fs.iter().map(|&f| show(ctx, f)).collect();
            v.join("*")
        }
        Node::Pow(b, x) => format!("{}^{}", show(ctx, *b), show(ctx, *x)),
        Node::Func(f, a) => format!("{}({})", f.name(), strip(show(ctx, *a))),
        Node::Func2(f, a, b) => format!(
            "{}({}, {})",
            f.name(),
            strip(show(ctx, *a)),
            strip(show(ctx, *b))
        ),
    }
}

fn strip(s: String) -> String {
    if s.starts_with('(') && s.ends_with(')') {
        s[1..s.len() - 1].to_string()
    } else {
        s
    }
}
