//! Parser for the text form of expressions used in model files and on the command line.
//!
//! ```text
//! 1/2*m*(r'^2 + r^2*theta'^2) - m*g*r*cos(theta)
//! ```
//!
//! Grammar (usual precedence, `^` right-associative, unary minus below `^`):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := ('+' | '-')* factor (('*' | '/') factor)*    -a*b = -(a*b)
//! factor  := ('+' | '-')* power              -x^2 = -(x^2)
//! power   := primary (('^' | '**') factor)?  x^y^z = x^(y^z), x^-2 allowed
//! primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! - **Names** start with a letter or `_` and continue with letters, digits and `_` (`theta`,
//!   `Omega`, `m_w`, `k_alpha`, `x_1`). `t` is time. Trailing primes are time derivatives:
//!   `r'`, `theta''` (this declares `r`, `theta` coordinates). `theta(t)` declares `theta` a
//!   coordinate and stands for it; `theta'(t)` is `theta'`.
//! - **Numbers** are exact: `3`, `0.5` (= 1/2), `1e-3` (= 1/1000), `2.5E6`, `.25` are read as
//!   exact decimal rationals whenever numerator and denominator fit `i128`; otherwise (`1e-60`,
//!   forty-digit integers) they become the nearest `f64`. A number outside the `f64` range is an
//!   error. `float(0.1)` is the `f64` constant 0.1 (also `float(1/3)`, `float(inf)`, `float(NaN)`):
//!   the text printer writes float constants that way so they read back as floats.
//! - **Functions**: `sin cos tan asin acos atan sinh cosh tanh exp ln (log) sqrt abs sign (sgn)
//!   float`, one argument each, and `atan2(y, x)` (the angle of the point `(x, y)`, as
//!   `f64::atan2`). A wrong number of arguments is an error at the function's name.
//!   `asin`/`acos` outside `[-1, 1]` (like `ln` of a negative number) are accepted and
//!   evaluate to `NaN`.
//! - **`pi`** is an ordinary (exact, symbolic) parameter named `pi`; nothing is assumed about
//!   its value here (the command line's `eval` supplies π when it is not set). `e` is an
//!   ordinary symbol too: write `exp(1)` for Euler's number.
//! - There is no implicit multiplication: `2x` is an error that suggests `2*x`.
//!
//! The result is the canonical form built by the [`Context`] constructors (sums through one
//! `add_many`, products through one `mul_many`, so a 10^6-term sum parses in linear time).
//! Division by an expression that is zero in canonical form (`1/(x - x)`), `0^-1` and `ln(0)`
//! are errors. Nesting deeper than [`ParseOptions::max_depth`] is an error, not a stack
//! overflow. Errors carry the 1-based column, counted in characters.

use crate::expr::{Context, ExprId, Func, Func2};
use crate::number::Number;

/// A parse failure: where (1-based column, in characters) and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct ParseError {
    /// 1-based column of the offending character (input length + 1 for "end of input").
    pub column: usize,
    /// What went wrong / what was expected.
    pub message: String,
}

/// Default nesting limit of [`parse`].
pub const DEFAULT_MAX_DEPTH: usize = 500;

/// Parser settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseOptions {
    /// Maximum nesting of parentheses, function calls and powers (`x^x^x…` counts one level per `^`).
    pub max_depth: usize,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            max_depth: DEFAULT_MAX_DEPTH,
        }
    }
}

/// Names the parser knows as functions (for error messages).
pub const KNOWN_FUNCTIONS: &str =
    "sin, cos, tan, asin, acos, atan, atan2, sinh, cosh, tanh, exp, ln (log), sqrt, abs, sign (sgn), float";

/// Parse `src` into a canonical expression of `ctx` with the default options.
pub fn parse(ctx: &mut Context, src: &str) -> Result<ExprId, ParseError> {
    parse_with(ctx, src, &ParseOptions::default())
}

/// Stack bytes one nesting level may take (generous: unoptimised builds have large frames).
const STACK_PER_LEVEL: usize = 4096;

/// Parse with explicit options. Deep limits run the parser on a helper thread whose stack is
/// sized for the limit, so no configured limit can overflow the stack.
pub fn parse_with(ctx: &mut Context, src: &str, opts: &ParseOptions) -> Result<ExprId, ParseError> {
    if opts.max_depth <= DEFAULT_MAX_DEPTH {
        return run(ctx, src, opts.max_depth);
    }
    let stack = opts
        .max_depth
        .saturating_mul(STACK_PER_LEVEL)
        .saturating_add(1 << 20);
    std::thread::scope(|s| {
        let h = std::thread::Builder::new()
            .name("hamel-parse".into())
            .stack_size(stack)
            .spawn_scoped(s, || run(ctx, src, opts.max_depth));
        match h {
            Ok(h) => match h.join() {
                Ok(r) => r,
                Err(p) => std::panic::resume_unwind(p),
            },
            Err(_) => Err(ParseError {
                column: 1,
                message: format!(
                    "cannot reserve stack for nesting depth {} (lower ParseOptions::max_depth)",
                    opts.max_depth
                ),
            }),
        }
    })
}

fn run(ctx: &mut Context, src: &str, max_depth: usize) -> Result<ExprId, ParseError> {
    let mut lex = Lexer::new(src);
    let tok = lex.next_token()?;
    let mut p = Parser {
        ctx,
        lex,
        tok,
        prev: None,
        depth: 0,
        max_depth,
    };
    let e = p.expr()?;
    match p.tok.kind {
        Tok::End => {}
        Tok::RParen => return Err(p.err_here("unmatched ')'".to_string())),
        _ => {
            let hint = match (p.prev, p.tok.kind) {
                (Some(Tok::Num(_) | Tok::Ident(_) | Tok::RParen), Tok::Ident(_) | Tok::LParen) => {
                    " (there is no implicit multiplication: write `*`)"
                }
                _ => "",
            };
            let msg = format!(
                "expected an operator or the end of the input, found {}{hint}",
                describe(p.tok.kind)
            );
            return Err(p.err_here(msg));
        }
    }
    if e == Context::UNDEFINED {
        return Err(ParseError {
            column: 1,
            message: "the expression is undefined".into(),
        });
    }
    Ok(e)
}

// ----- lexer ---------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok<'a> {
    Num(&'a str),
    Ident(&'a str),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    End,
}

#[derive(Clone, Copy, Debug)]
struct Token<'a> {
    kind: Tok<'a>,
    /// 1-based column (characters).
    col: usize,
}

#[derive(Clone)]
struct Lexer<'a> {
    src: &'a str,
    /// Byte position.
    pos: usize,
    /// 1-based column of `pos`.
    col: usize,
}

fn is_name_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

impl<'a> Lexer<'a> {
    fn new(src: &'a str) -> Self {
        Lexer {
            src,
            pos: 0,
            col: 1,
        }
    }

    fn peek_char(&self) -> Option<char> {
        self.src[self.pos..].chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek_char()?;
        self.pos += c.len_utf8();
        self.col += 1;
        Some(c)
    }

    fn eat_while(&mut self, f: impl Fn(char) -> bool) {
        while let Some(c) = self.peek_char() {
            if !f(c) {
                break;
            }
            self.bump();
        }
    }

    fn next_token(&mut self) -> Result<Token<'a>, ParseError> {
        self.eat_while(char::is_whitespace);
        let start = self.pos;
        let col = self.col;
        let Some(c) = self.bump() else {
            return Ok(Token {
                kind: Tok::End,
                col,
            });
        };
        let kind = match c {
            '+' => Tok::Plus,
            '-' => Tok::Minus,
            '*' => {
                if self.peek_char() == Some('*') {
                    self.bump();
                    Tok::Caret
                } else {
                    Tok::Star
                }
            }
            '/' => Tok::Slash,
            '^' => Tok::Caret,
            '(' => Tok::LParen,
            ')' => Tok::RParen,
            ',' => Tok::Comma,
            '\'' => {
                return Err(ParseError {
                    column: col,
                    message: "a prime (') must directly follow a name, as in `x'`".into(),
                })
            }
            c if c.is_ascii_digit()
                || (c == '.' && self.peek_char().is_some_and(|d| d.is_ascii_digit())) =>
            {
                self.eat_while(|d| d.is_ascii_digit());
                if c != '.' && self.peek_char() == Some('.') {
                    self.bump();
                    self.eat_while(|d| d.is_ascii_digit());
                }
                if matches!(self.peek_char(), Some('e' | 'E')) {
                    let save = (self.pos, self.col);
                    self.bump();
                    if matches!(self.peek_char(), Some('+' | '-')) {
                        self.bump();
                    }
                    if self.peek_char().is_some_and(|d| d.is_ascii_digit()) {
                        self.eat_while(|d| d.is_ascii_digit());
                    } else {
                        (self.pos, self.col) = save;
                    }
                }
                Tok::Num(&self.src[start..self.pos])
            }
            c if is_name_start(c) => {
                self.eat_while(is_name_char);
                self.eat_while(|d| d == '\'');
                Tok::Ident(&self.src[start..self.pos])
            }
            '.' => {
                return Err(ParseError {
                    column: col,
                    message: "expected a digit after '.'".into(),
                })
            }
            other => {
                return Err(ParseError {
                    column: col,
                    message: format!("unexpected character `{other}`"),
                })
            }
        };
        Ok(Token { kind, col })
    }
}

fn describe(t: Tok<'_>) -> String {
    match t {
        Tok::Num(s) => format!("number `{s}`"),
        Tok::Ident(s) => format!("name `{s}`"),
        Tok::Plus => "'+'".into(),
        Tok::Minus => "'-'".into(),
        Tok::Star => "'*'".into(),
        Tok::Slash => "'/'".into(),
        Tok::Caret => "'^'".into(),
        Tok::LParen => "'('".into(),
        Tok::RParen => "')'".into(),
        Tok::Comma => "','".into(),
        Tok::End => "end of input".into(),
    }
}

/// The exact value of a decimal literal (`12`, `0.25`, `1e-3`), or `None` when it does not fit
/// an `i128` rational.
fn exact_decimal(text: &str) -> Option<Number> {
    // fast path: a plain integer (no allocation)
    if text.len() <= 38 && text.bytes().all(|b| b.is_ascii_digit()) {
        return text.parse::<i128>().ok().map(Number::int);
    }
    let (mant, exp) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], &text[i + 1..]),
        None => (text, "0"),
    };
    // exponents beyond this range cannot be exact in i128 anyway
    let exp: i64 = match exp.parse::<i64>() {
        Ok(e) if e.abs() <= 10_000 => e,
        _ => return None,
    };
    let (int, frac) = match mant.find('.') {
        Some(i) => (&mant[..i], &mant[i + 1..]),
        None => (mant, ""),
    };
    let mut digits: String = int.chars().chain(frac.chars()).collect();
    let mut scale = exp - frac.len() as i64;
    while digits.len() > 1 && digits.ends_with('0') {
        digits.pop();
        scale += 1;
    }
    let digits = digits.trim_start_matches('0');
    if digits.is_empty() {
        return Some(Number::ZERO);
    }
    if digits.len() > 39 {
        return None;
    }
    let m: i128 = digits.parse().ok()?;
    if scale >= 0 {
        let p = 10i128.checked_pow(u32::try_from(scale).ok()?)?;
        Some(Number::int(m.checked_mul(p)?))
    } else {
        let p = 10i128.checked_pow(u32::try_from(-scale).ok()?)?;
        Number::rational(m, p)
    }
}

// ----- parser --------------------------------------------------------------------------------

struct Parser<'a, 'c> {
    ctx: &'c mut Context,
    lex: Lexer<'a>,
    tok: Token<'a>,
    prev: Option<Tok<'a>>,
    depth: usize,
    max_depth: usize,
}

type R<T> = Result<T, ParseError>;

impl<'a> Parser<'a, '_> {
    fn advance(&mut self) -> R<Token<'a>> {
        let t = self.tok;
        self.prev = Some(t.kind);
        self.tok = self.lex.next_token()?;
        Ok(t)
    }

    fn err_here(&self, message: String) -> ParseError {
        ParseError {
            column: self.tok.col,
            message,
        }
    }

    fn enter(&mut self) -> R<()> {
        self.depth += 1;
        if self.depth > self.max_depth {
            return Err(self.err_here(format!(
                "expression nested deeper than {} levels (the parser's depth limit)",
                self.max_depth
            )));
        }
        Ok(())
    }

    fn expr(&mut self) -> R<ExprId> {
        self.enter()?;
        let first = self.term()?;
        let mut terms: Vec<ExprId> = Vec::new();
        loop {
            let neg = match self.tok.kind {
                Tok::Plus => false,
                Tok::Minus => true,
                _ => break,
            };
            if terms.is_empty() {
                terms.push(first);
            }
            self.advance()?;
            let t = self.term()?;
            terms.push(if neg { self.ctx.neg(t) } else { t });
        }
        self.depth -= 1;
        Ok(if terms.is_empty() {
            first
        } else {
            self.ctx.add_many(terms)
        })
    }

    /// A product. A leading sign applies to the whole product (`-a*b = -(a*b)`): the same
    /// value as `(-a)*b`, and the canonical form the printer's `-(x + y)/x` stands for.
    fn term(&mut self) -> R<ExprId> {
        let neg = self.signs()?;
        let first = self.power()?;
        let mut factors: Vec<ExprId> = Vec::new();
        loop {
            let div = match self.tok.kind {
                Tok::Star => false,
                Tok::Slash => true,
                _ => break,
            };
            if factors.is_empty() {
                factors.push(first);
            }
            let op = self.advance()?;
            let f = self.unary()?;
            if div {
                if self.ctx.is_zero(f) {
                    return Err(ParseError {
                        column: op.col,
                        message: "division by zero (the divisor simplifies to 0)".into(),
                    });
                }
                let r = self.ctx.pow(f, Context::MINUS_ONE);
                factors.push(r);
            } else {
                factors.push(f);
            }
        }
        let prod = if factors.is_empty() {
            first
        } else {
            self.ctx.mul_many(factors)
        };
        Ok(if neg { self.ctx.neg(prod) } else { prod })
    }

    /// Leading `+` / `-` signs (a loop, not nesting): whether they negate.
    fn signs(&mut self) -> R<bool> {
        let mut neg = false;
        loop {
            match self.tok.kind {
                Tok::Plus => {}
                Tok::Minus => neg = !neg,
                _ => break,
            }
            self.advance()?;
        }
        Ok(neg)
    }

    fn unary(&mut self) -> R<ExprId> {
        let neg = self.signs()?;
        let p = self.power()?;
        Ok(if neg { self.ctx.neg(p) } else { p })
    }

    fn power(&mut self) -> R<ExprId> {
        let base = self.primary()?;
        if self.tok.kind != Tok::Caret {
            return Ok(base);
        }
        let op = self.advance()?;
        self.enter()?;
        let ex = self.unary()?;
        self.depth -= 1;
        let r = self.ctx.pow(base, ex);
        if r == Context::UNDEFINED {
            return Err(ParseError {
                column: op.col,
                message: "undefined power: zero raised to a negative power".into(),
            });
        }
        Ok(r)
    }

    fn expected_expression(&self) -> ParseError {
        let after = match self.prev {
            Some(
                k @ (Tok::Plus
                | Tok::Minus
                | Tok::Star
                | Tok::Slash
                | Tok::Caret
                | Tok::LParen
                | Tok::Comma),
            ) => format!(" after {}", describe(k)),
            _ => String::new(),
        };
        self.err_here(format!(
            "expected an expression{after}, found {}",
            describe(self.tok.kind)
        ))
    }

    fn primary(&mut self) -> R<ExprId> {
        match self.tok.kind {
            Tok::Num(text) => {
                let t = self.advance()?;
                self.number(text, t.col)
            }
            Tok::Ident(name) => {
                let t = self.advance()?;
                if self.tok.kind == Tok::LParen {
                    self.call(name, t.col)
                } else {
                    if is_function_name(name) {
                        return Err(self.err_here(format!(
                            "expected '(' after function `{name}`, found {}",
                            describe(self.tok.kind)
                        )));
                    }
                    Ok(self.ctx.symbol(name))
                }
            }
            Tok::LParen => {
                let open = self.advance()?;
                let e = self.expr()?;
                self.close(open.col)?;
                Ok(e)
            }
            _ => Err(self.expected_expression()),
        }
    }

    fn close(&mut self, open_col: usize) -> R<()> {
        match self.tok.kind {
            Tok::RParen => {
                self.advance()?;
                Ok(())
            }
            Tok::End => Err(self.err_here(format!("unclosed '(' opened at column {open_col}"))),
            k => Err(self.err_here(format!(
                "expected ')' to close '(' opened at column {open_col}, found {}",
                describe(k)
            ))),
        }
    }

    fn number(&mut self, text: &str, col: usize) -> R<ExprId> {
        if let Some(n) = exact_decimal(text) {
            return Ok(self.ctx.number(n));
        }
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() && (x != 0.0 || text_is_zero(text)) => Ok(self.ctx.float(x)),
            _ => Err(ParseError {
                column: col,
                message: format!("number `{text}` is outside the range of f64"),
            }),
        }
    }

    /// `name(` has been read; the current token is `(`.
    fn call(&mut self, name: &'a str, col: usize) -> R<ExprId> {
        let open = self.tok;
        if name == "float" {
            if let Some(e) = self.float_literal()? {
                return Ok(e);
            }
        }
        let func = Func::from_name(name);
        let func2 = Func2::from_name(name);
        if !is_function_name(name) {
            // `theta(t)`: a coordinate written as a function of time
            let mut look = self.lex.clone();
            let a = look.next_token()?;
            let b = look.next_token()?;
            if a.kind == Tok::Ident("t") && b.kind == Tok::RParen {
                if name.trim_end_matches('\'') == "t" {
                    return Err(ParseError {
                        column: col,
                        message: "`t` is time, not a function of time".into(),
                    });
                }
                self.lex = look;
                self.tok = self.lex.next_token()?;
                self.prev = Some(Tok::RParen);
                let base = name.trim_end_matches('\'');
                self.ctx.coordinate(base);
                return Ok(self.ctx.symbol(name));
            }
            return Err(ParseError {
                column: col,
                message: format!(
                    "unknown function `{name}`; known: {KNOWN_FUNCTIONS}; `{}(t)` declares a coordinate",
                    name.trim_end_matches('\'')
                ),
            });
        }
        self.advance()?; // '('
        self.enter()?;
        let mut args = vec![self.expr()?];
        while self.tok.kind == Tok::Comma {
            self.advance()?;
            args.push(self.expr()?);
        }
        self.depth -= 1;
        self.close(open.col)?;
        if let Some(f) = func2 {
            if args.len() != 2 {
                return Err(ParseError {
                    column: col,
                    message: format!("`{name}` takes two arguments, found {}", args.len()),
                });
            }
            let r = self.ctx.func2(f, args[0], args[1]);
            if r == Context::UNDEFINED {
                return Err(ParseError {
                    column: col,
                    message: format!("`{name}` is undefined at these arguments"),
                });
            }
            return Ok(r);
        }
        if args.len() != 1 {
            return Err(ParseError {
                column: col,
                message: format!("`{name}` takes one argument, found {}", args.len()),
            });
        }
        let a = args[0];
        let r = match (func, name) {
            (Some(f), _) => self.ctx.func(f, a),
            (None, "sqrt") => self.ctx.sqrt(a),
            _ => match self.ctx.as_number(a) {
                Some(n) => self.ctx.float(n.to_f64()),
                None => {
                    return Err(ParseError {
                        column: col,
                        message: "`float` needs a constant number, as in `float(0.1)`".into(),
                    })
                }
            },
        };
        if r == Context::UNDEFINED {
            return Err(ParseError {
                column: col,
                message: format!("`{name}` is undefined at this argument"),
            });
        }
        Ok(r)
    }

    /// `float(<literal>)` with a plain (signed) decimal literal, `inf` or `NaN`: read with the
    /// correctly rounded `f64` parser. `None` (nothing consumed) for any other argument.
    fn float_literal(&mut self) -> R<Option<ExprId>> {
        let rest = &self.lex.src[self.lex.pos..];
        let Some(close) = rest.find(')') else {
            return Ok(None);
        };
        let inner = rest[..close].trim();
        let literal_like = !inner.is_empty()
            && inner
                .chars()
                .all(|c| c.is_ascii_digit() || ".+-eE".contains(c) || "infatyINFATY".contains(c));
        if !literal_like {
            return Ok(None);
        }
        let Ok(x) = inner.parse::<f64>() else {
            return Ok(None);
        };
        let consumed = &rest[..close + 1];
        self.lex.pos += consumed.len();
        self.lex.col += consumed.chars().count();
        self.prev = Some(Tok::RParen);
        self.tok = self.lex.next_token()?;
        Ok(Some(self.ctx.float(x)))
    }
}

/// Whether `name` is a built-in function (so it needs parentheses and cannot be a symbol).
fn is_function_name(name: &str) -> bool {
    Func::from_name(name).is_some()
        || Func2::from_name(name).is_some()
        || name == "sqrt"
        || name == "float"
}

fn text_is_zero(text: &str) -> bool {
    let mant = match text.find(['e', 'E']) {
        Some(i) => &text[..i],
        None => text,
    };
    mant.chars().all(|c| c == '0' || c == '.')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(exact_decimal("0.5"), Number::rational(1, 2));
        assert_eq!(exact_decimal("1e-3"), Number::rational(1, 1000));
        assert_eq!(exact_decimal("2.50E2"), Some(Number::int(250)));
        assert_eq!(exact_decimal(".25"), Number::rational(1, 4));
        assert_eq!(exact_decimal("000"), Some(Number::ZERO));
        assert_eq!(
            exact_decimal("100000000000000000000000000000000000000000000e-10"),
            Some(Number::int(10i128.pow(34)))
        );
        assert_eq!(exact_decimal("1e-60"), None);
        assert_eq!(exact_decimal("1e99999999999999999999999"), None);
    }
}
