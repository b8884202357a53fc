//! `hamel expr simplify|diff|dt|latex|eval EXPR [WRT] [--coord NAME]... [--set NAME=VALUE]...`
//!
//! Expressions use the parser's text form (`1/2*m*(r'^2 + r^2*theta'^2)`). Symbols written
//! with primes (`r'`) or as `theta(t)` are coordinates (functions of time) automatically;
//! `--coord NAME` declares others (so that `dt` differentiates them). `--set NAME=VALUE` gives
//! a symbol a value (also a derivative: `--set r'=0.3`); values are expressions themselves
//! (`--set m=1/2`, `--set k=2*pi`) and stay exact. `simplify`, `diff`, `dt` and `latex` apply the
//! values after the operation (so `diff` with respect to a set symbol is still meaningful);
//! `eval` needs a value for every symbol (all missing ones are listed) except `pi`, which is π
//! unless set.

use clap::{Args, Subcommand};
use hamel_sym::print::{to_latex, to_text};
use hamel_sym::{parse, Context, ExprId, ParseError};
use std::error::Error;
use std::fmt;

/// Arguments of `hamel expr`.
#[derive(Args, Debug)]
pub struct ExprArgs {
    #[command(subcommand)]
    op: Op,
}

/// Options shared by every `expr` operation.
#[derive(Args, Debug, Clone)]
struct Common {
    /// Declare NAME a coordinate (a function of time); repeatable, or comma-separated.
    #[arg(long = "coord", value_name = "NAME", value_delimiter = ',')]
    coords: Vec<String>,
    /// Give a symbol a value: NAME=VALUE (VALUE is an expression, kept exact); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

#[derive(Subcommand, Debug)]
enum Op {
    /// Simplify EXPR.
    Simplify {
        /// The expression (may start with '-').
        #[arg(allow_hyphen_values = true)]
        expr: String,
        #[command(flatten)]
        common: Common,
    },
    /// Partial derivative of EXPR with respect to WRT (a symbol such as `theta` or `theta'`).
    Diff {
        /// The expression (may start with '-').
        #[arg(allow_hyphen_values = true)]
        expr: String,
        /// The variable.
        #[arg(allow_hyphen_values = true)]
        wrt: String,
        #[command(flatten)]
        common: Common,
    },
    /// Total time derivative of EXPR (coordinates x -> x', x' -> x'').
    Dt {
        /// The expression (may start with '-').
        #[arg(allow_hyphen_values = true)]
        expr: String,
        #[command(flatten)]
        common: Common,
    },
    /// Print EXPR as LaTeX.
    Latex {
        /// The expression (may start with '-').
        #[arg(allow_hyphen_values = true)]
        expr: String,
        #[command(flatten)]
        common: Common,
    },
    /// Evaluate EXPR to a number (every symbol needs a value).
    Eval {
        /// The expression (may start with '-').
        #[arg(allow_hyphen_values = true)]
        expr: String,
        #[command(flatten)]
        common: Common,
    },
}

/// A user error of `hamel expr`, with the input it concerns.
#[derive(Debug)]
pub enum ExprError {
    /// A parse error in one of the inputs (`what` names it: "EXPR", "WRT", "--set m").
    Parse {
        what: String,
        src: String,
        err: ParseError,
    },
    /// Anything else, as a message.
    Message(String),
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExprError::Parse { what, src, err } => {
                writeln!(f, "in {what}: {err}")?;
                writeln!(f, "  {src}")?;
                write!(f, "  {}^", " ".repeat(err.column.saturating_sub(1)))
            }
            ExprError::Message(m) => f.write_str(m),
        }
    }
}

impl Error for ExprError {}

fn msg(s: impl Into<String>) -> ExprError {
    ExprError::Message(s.into())
}

fn parse_input(ctx: &mut Context, what: &str, src: &str) -> Result<ExprId, ExprError> {
    parse(ctx, src).map_err(|err| ExprError::Parse {
        what: what.to_string(),
        src: src.to_string(),
        err,
    })
}

fn is_name(s: &str) -> bool {
    let base = s.trim_end_matches('\'');
    let mut cs = base.chars();
    cs.next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && cs.all(|c| c.is_alphanumeric() || c == '_')
}

/// Declared coordinates and parsed `--set` values: `(symbol, value, name)`.
fn prepare(ctx: &mut Context, common: &Common) -> Result<Vec<(ExprId, ExprId, String)>, ExprError> {
    for c in &common.coords {
        let c = c.trim();
        if !is_name(c) || c.ends_with('\'') || c == "t" {
            return Err(msg(format!(
                "--coord `{c}` is not a coordinate name (a name like `theta` or `x_1`)"
            )));
        }
        ctx.coordinate(c);
    }
    let mut values = Vec::new();
    for s in &common.set {
        let Some((name, value)) = s.split_once('=') else {
            return Err(msg(format!("--set `{s}`: expected NAME=VALUE")));
        };
        let name = name.trim();
        if !is_name(name) {
            return Err(msg(format!("--set `{s}`: `{name}` is not a symbol name")));
        }
        let sym = ctx.symbol(name);
        if ctx.symbol_id(sym).is_none() {
            return Err(msg(format!(
                "--set `{s}`: `{name}` is not a symbol (a derivative of a constant is 0)"
            )));
        }
        let v = parse_input(ctx, &format!("--set {name}"), value)?;
        values.push((sym, v, name.to_string()));
    }
    Ok(values)
}

fn apply_values(ctx: &mut Context, e: ExprId, values: &[(ExprId, ExprId, String)]) -> ExprId {
    if values.is_empty() {
        return e;
    }
    let map: Vec<(ExprId, ExprId)> = values.iter().map(|(s, v, _)| (*s, *v)).collect();
    let r = ctx.subs(e, &map);
    ctx.simplify(r)
}

fn check_defined(ctx: &Context, e: ExprId) -> Result<ExprId, ExprError> {
    if ctx.contains_undefined(e) {
        return Err(msg(
            "the result is undefined (a division by zero or similar after the operation)",
        ));
    }
    Ok(e)
}

/// Run `hamel expr …`: prints the result alone on the last line of standard output.
pub fn run(args: ExprArgs) -> Result<(), Box<dyn Error>> {
    let out = compute(&args.op)?;
    println!("{out}");
    Ok(())
}

fn compute(op: &Op) -> Result<String, ExprError> {
    let mut ctx = Context::new();
    match op {
        Op::Simplify { expr, common } => {
            let values = prepare(&mut ctx, common)?;
            let e = parse_input(&mut ctx, "EXPR", expr)?;
            let s = ctx.simplify(e);
            let r = apply_values(&mut ctx, s, &values);
            Ok(to_text(&ctx, check_defined(&ctx, r)?))
        }
        Op::Diff { expr, wrt, common } => {
            let values = prepare(&mut ctx, common)?;
            let e = parse_input(&mut ctx, "EXPR", expr)?;
            let w = parse_input(&mut ctx, "WRT", wrt)?;
            if ctx.as_number(w).is_some() {
                return Err(msg(format!(
                    "cannot differentiate with respect to the constant `{wrt}`"
                )));
            }
            let d = ctx.diff(e, w);
            let s = ctx.simplify(d);
            let r = apply_values(&mut ctx, s, &values);
            Ok(to_text(&ctx, check_defined(&ctx, r)?))
        }
        Op::Dt { expr, common } => {
            let values = prepare(&mut ctx, common)?;
            let e = parse_input(&mut ctx, "EXPR", expr)?;
            let d = ctx.dt(e);
            let s = ctx.simplify(d);
            let r = apply_values(&mut ctx, s, &values);
            Ok(to_text(&ctx, check_defined(&ctx, r)?))
        }
        Op::Latex { expr, common } => {
            let values = prepare(&mut ctx, common)?;
            let e = parse_input(&mut ctx, "EXPR", expr)?;
            let r = if values.is_empty() {
                e
            } else {
                apply_values(&mut ctx, e, &values)
            };
            Ok(to_latex(&ctx, check_defined(&ctx, r)?))
        }
        Op::Eval { expr, common } => {
            let values = prepare(&mut ctx, common)?;
            let e = parse_input(&mut ctx, "EXPR", expr)?;
            eval(&mut ctx, e, &values)
        }
    }
}

fn eval(
    ctx: &mut Context,
    e: ExprId,
    values: &[(ExprId, ExprId, String)],
) -> Result<String, ExprError> {
    // numeric values of the --set symbols (each must be a constant expression)
    let mut numeric: Vec<(ExprId, f64)> = Vec::new();
    for (s, v, name) in values {
        let x = ctx
            .eval(*v, &|_| None)
            .map_err(|err| msg(format!("--set {name}: the value must be a number ({err})")))?;
        numeric.push((*s, x));
    }
    if ctx
        .lookup("pi")
        .is_some_and(|pi| !numeric.iter().any(|(s, _)| *s == pi))
    {
        let pi = ctx.symbol("pi");
        numeric.push((pi, std::f64::consts::PI));
    }
    let missing: Vec<String> = ctx
        .free_symbols(e)
        .into_iter()
        .filter(|s| {
            let x = ctx.symbol_info(*s).expr();
            !numeric.iter().any(|(k, _)| *k == x)
        })
        .map(|s| ctx.symbol_name(s).to_string())
        .collect();
    if !missing.is_empty() {
        let mut missing = missing;
        missing.sort();
        return Err(msg(format!(
            "no value for {}: give {} with --set NAME=VALUE",
            missing
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", "),
            if missing.len() == 1 { "it" } else { "them" }
        )));
    }
    let lookup = |s: hamel_sym::SymbolId| {
        let x = ctx.symbol_info(s).expr();
        numeric.iter().find(|(k, _)| *k == x).map(|(_, v)| *v)
    };
    let v = ctx
        .eval(e, &lookup)
        .map_err(|err| msg(format!("cannot evaluate: {err}")))?;
    Ok(format!("{v:?}"))
}
