//! Compilation of many expressions at once into a flat instruction tape.
//!
//! [`Tape::compile`] lowers the shared expression DAG of all outputs (a whole mass matrix and
//! forcing vector, or a Jacobian: any list of outputs) to straight-line code:
//!
//! - identical subtrees are one node already (hash-consing); on top of that every instruction
//!   is *value-numbered*, so equal operations on equal operands (the partial product `a*b` of
//!   `a*b*c` and `a*b*d`, `x^2` inside `x^4 = (x^2)^2`) are computed once across all outputs;
//!   product factors are ordered by how many products use them, so shared prefixes are common;
//! - integer powers become multiplication chains (`x^2 -> x*x`, `x^-1 -> 1/x`),
//!   half-integer powers use `sqrt` (`x^(3/2) -> x*sqrt(x)`), negative powers in a product
//!   become one division (`a*b/(c*d)`);
//! - sums subtract negative terms (`a + (-1)*b -> a - b`) and fuse products into them
//!   (`acc + c*x` and `acc - x*y` are one multiply-add instruction);
//! - operations on constants are folded, unused values dropped;
//! - registers are allocated by liveness, so the work buffer ([`Tape::work_len`]) is a small
//!   fraction of the instruction count.
//!
//! [`Tape::eval`] runs the tape without allocating. The same lowered program is printed as
//! Rust source by [`crate::codegen::rust_source`].

use crate::expr::{Context, ExprId, FxMap, Func, Node};
use crate::number::Number;

/// Why a list of expressions cannot be compiled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// A symbol occurs in an output but is not among the inputs.
    #[error("symbol `{name}` occurs in output {output} but is not an input (add it to the inputs or substitute a value)")]
    UnknownSymbol { name: String, output: usize },
    /// An input is an expression, not a symbol.
    #[error("input {index} is not a symbol (inputs must be symbols such as coordinates, speeds, parameters or t)")]
    InputNotSymbol { index: usize },
    /// The same symbol is listed twice as an input.
    #[error("symbol `{name}` is listed twice as an input (positions {first} and {second})")]
    DuplicateInput {
        name: String,
        first: usize,
        second: usize,
    },
    /// An output contains `Undefined` (the result of an operation such as `1/0`).
    #[error("output {output} is undefined (it contains an undefined operation such as 1/0)")]
    Undefined { output: usize },
    /// The requested function name is not a Rust identifier.
    #[error("function name `{name}` is not a Rust identifier (letters, digits and `_`, not starting with a digit, not a keyword)")]
    InvalidName { name: String },
}

/// Operation codes of the tape and of the lowered program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub(crate) enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    Recip,
    Sqr,
    Sqrt,
    Powf,
    /// `a*b + c`.
    MulAdd,
    /// `c - a*b`.
    MulSub,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Abs,
    Sign,
}

impl Op {
    /// Number of value operands.
    pub(crate) fn arity(self) -> usize {
        match self {
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf => 2,
            Op::MulAdd | Op::MulSub => 3,
            _ => 1,
        }
    }

    /// Arithmetic operations this instruction stands for (multiply-adds count two).
    pub(crate) fn flops(self) -> usize {
        match self {
            Op::MulAdd | Op::MulSub => 2,
            _ => 1,
        }
    }

    fn commutative_ab(self) -> bool {
        matches!(self, Op::Add | Op::Mul | Op::MulAdd | Op::MulSub)
    }

    fn from_func(f: Func) -> Op {
        match f {
            Func::Sin => Op::Sin,
            Func::Cos => Op::Cos,
            Func::Tan => Op::Tan,
            Func::Exp => Op::Exp,
            Func::Ln => Op::Ln,
            Func::Abs => Op::Abs,
            Func::Sign => Op::Sign,
        }
    }

    /// The operation on `f64` values (unused operands are ignored).
    #[inline(always)]
    pub(crate) fn apply(self, a: f64, b: f64, c: f64) -> f64 {
        match self {
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Div => a / b,
            Op::Neg => -a,
            Op::Recip => 1.0 / a,
            Op::Sqr => a * a,
            Op::Sqrt => a.sqrt(),
            Op::Powf => a.powf(b),
            Op::MulAdd => a * b + c,
            Op::MulSub => c - a * b,
            Op::Sin => a.sin(),
            Op::Cos => a.cos(),
            Op::Tan => a.tan(),
            Op::Exp => a.exp(),
            Op::Ln => a.ln(),
            Op::Abs => a.abs(),
            Op::Sign => Func::Sign.eval(a),
        }
    }
}

/// A value of the lowered program (static single assignment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Def {
    /// Input number `k`.
    Input(usize),
    /// A constant.
    Const(f64),
    /// An operation on earlier values (`arity` of the three are used).
    Op(Op, [u32; 3]),
}

/// The lowered straight-line program: values in definition order, outputs as value ids.
#[derive(Clone, Debug)]
pub(crate) struct Program {
    pub(crate) defs: Vec<Def>,
    pub(crate) outputs: Vec<u32>,
    pub(crate) n_inputs: usize,
}

const NONE: u32 = u32::MAX;

/// One part of a sum: a value with a sign, or a product `a*b` with a sign (fused).
#[derive(Clone, Copy)]
enum Part {
    Whole(u32, bool),
    Fused(u32, u32, bool),
}

struct Lower<'a> {
    ctx: &'a Context,
    defs: Vec<Def>,
    vn: FxMap<(Op, [u32; 3]), u32>,
    consts: FxMap<u64, u32>,
    val: Vec<u32>,
    inline: Vec<bool>,
    freq: Vec<u32>,
    input_of: FxMap<ExprId, usize>,
}

impl<'a> Lower<'a> {
    fn constant(&mut self, x: f64) -> u32 {
        let x = if x == 0.0 { 0.0 } else { x };
        let key = x.to_bits();
        if let Some(&v) = self.consts.get(&key) {
            return v;
        }
        let v = self.defs.len() as u32;
        self.defs.push(Def::Const(x));
        self.consts.insert(key, v);
        v
    }

    fn as_const(&self, v: u32) -> Option<f64> {
        match self.defs[v as usize] {
            Def::Const(x) => Some(x),
            _ => None,
        }
    }

    fn op(&mut self, op: Op, mut args: [u32; 3]) -> u32 {
        let n = op.arity();
        for a in args.iter_mut().skip(n) {
            *a = 0;
        }
        if op.commutative_ab() && args[0] > args[1] {
            args.swap(0, 1);
        }
        // constant folding
        let mut cv = [0.0; 3];
        if (0..n).all(|i| {
            self.as_const(args[i]).map(|x| cv[i] = x).is_some()
        }) {
            return self.constant(op.apply(cv[0], cv[1], cv[2]));
        }
        if let Some(&v) = self.vn.get(&(op, args)) {
            return v;
        }
        let v = self.defs.len() as u32;
        self.defs.push(Def::Op(op, args));
        self.vn.insert((op, args), v);
        v
    }

    fn value(&mut self, e: ExprId) -> Result<u32, CompileError> {
        let v = self.val[e.index()];
        if v != NONE {
            return Ok(v);
        }
        let v = self.lower_node(e)?;
        self.val[e.index()] = v;
        Ok(v)
    }

    fn pow_int(&mut self, x: u32, n: u128) -> u32 {
        debug_assert!(n >= 1);
        if n == 1 {
            x
        } else if n.is_multiple_of(2) {
            let h = self.pow_int(x, n / 2);
            self.op(Op::Sqr, [h, 0, 0])
        } else {
            let h = self.pow_int(x, n - 1);
            self.op(Op::Mul, [h, x, 0])
        }
    }

    /// `base ^ exponent` for a numeric exponent.
    fn pow_num(&mut self, b: u32, x: Number) -> u32 {
        let neg = x.is_negative();
        let mag = if neg { x.neg() } else { x };
        let r = match mag {
            Number::Rational(p, 1) if p <= 1 << 20 => Some(self.pow_int(b, p as u128)),
            Number::Rational(p, 2) if p <= 1 << 20 => {
                let s = self.op(Op::Sqrt, [b, 0, 0]);
                Some(if p == 1 {
                    s
                } else {
                    let h = self.pow_int(b, (p as u128 - 1) / 2);
                    self.op(Op::Mul, [h, s, 0])
                })
            }
            _ => None,
        };
        match r {
            Some(r) if neg => self.op(Op::Recip, [r, 0, 0]),
            Some(r) => r,
            None => {
                let c = self.constant(x.to_f64());
                self.op(Op::Powf, [b, c, 0])
            }
        }
    }

    fn chain_mul(&mut self, vs: &[u32]) -> Option<u32> {
        let mut it = vs.iter();
        let mut acc = *it.next()?;
        for &v in it {
            acc = self.op(Op::Mul, [acc, v, 0]);
        }
        Some(acc)
    }

    /// Factors sorted for sharing (most used first) and split into numerator and
    /// denominator values.
    fn factor_values(&mut self, fs: &[ExprId]) -> Result<(Vec<u32>, Vec<u32>), CompileError> {
        let mut fs = fs.to_vec();
        fs.sort_by_key(|f| (std::cmp::Reverse(self.freq[f.index()]), *f));
        let mut nums = Vec::with_capacity(fs.len());
        let mut dens = Vec::new();
        for f in fs {
            if let Node::Pow(b, x) = self.ctx.node(f) {
                if let Some(n) = self.ctx.as_number(*x) {
                    if n.is_negative() && n.is_exact() {
                        let bv = self.value(*b)?;
                        dens.push(self.pow_num(bv, n.neg()));
                        continue;
                    }
                }
            }
            nums.push(self.value(f)?);
        }
        Ok((nums, dens))
    }

    fn quotient(&mut self, nums: &[u32], dens: &[u32]) -> u32 {
        let n = self.chain_mul(nums);
        let d = self.chain_mul(dens);
        match (n, d) {
            (Some(n), Some(d)) => self.op(Op::Div, [n, d, 0]),
            (None, Some(d)) => self.op(Op::Recip, [d, 0, 0]),
            (Some(n), None) => n,
            (None, None) => self.constant(1.0),
        }
    }

    /// Numeric coefficient and the other factors of a product node.
    fn split_product(&self, fs: &[ExprId]) -> (f64, Vec<ExprId>) {
        let mut c = 1.0;
        let mut rest = Vec::with_capacity(fs.len());
        for &f in fs {
            match self.ctx.as_number(f) {
                Some(n) => c *= n.to_f64(),
                None => rest.push(f),
            }
        }
        (c, rest)
    }

    fn sum_part(&mut self, t: ExprId) -> Result<Part, CompileError> {
        if let Node::Num(n) = self.ctx.node(t) {
            let x = n.to_f64();
            let c = self.constant(x.abs());
            return Ok(Part::Whole(c, x >= 0.0));
        }
        if !self.inline[t.index()] {
            return Ok(Part::Whole(self.value(t)?, true));
        }
        let Node::Mul(fs) = self.ctx.node(t) else {
            unreachable!("only products are inlined")
        };
        let (c, rest) = self.split_product(fs);
        let pos = c >= 0.0;
        let (nums, dens) = self.factor_values(&rest)?;
        let ca = c.abs();
        if ca != 1.0 {
            let p = self.quotient(&nums, &dens);
            let k = self.constant(ca);
            return Ok(Part::Fused(p, k, pos));
        }
        if dens.is_empty() && nums.len() >= 2 {
            let p = self.chain_mul(&nums[..nums.len() - 1]).expect("non-empty");
            return Ok(Part::Fused(p, nums[nums.len() - 1], pos));
        }
        let p = self.quotient(&nums, &dens);
        Ok(Part::Whole(p, pos))
    }

    fn lower_sum(&mut self, ts: &[ExprId]) -> Result<u32, CompileError> {
        let mut parts = Vec::with_capacity(ts.len());
        for &t in ts {
            parts.push(self.sum_part(t)?);
        }
        let positive = |p: &Part| match p {
            Part::Whole(_, s) | Part::Fused(_, _, s) => *s,
        };
        // positive parts first so the sum starts without a negation
        parts.sort_by_key(|p| !positive(p));
        let mut acc: Option<u32> = None;
        for p in parts {
            acc = Some(match (acc, p) {
                (None, Part::Whole(v, true)) => v,
                (None, Part::Whole(v, false)) => self.op(Op::Neg, [v, 0, 0]),
                (None, Part::Fused(a, b, s)) => {
                    let m = self.op(Op::Mul, [a, b, 0]);
                    if s {
                        m
                    } else {
                        self.op(Op::Neg, [m, 0, 0])
                    }
                }
                (Some(acc), Part::Whole(v, true)) => self.op(Op::Add, [acc, v, 0]),
                (Some(acc), Part::Whole(v, false)) => self.op(Op::Sub, [acc, v, 0]),
                (Some(acc), Part::Fused(a, b, true)) => self.op(Op::MulAdd, [a, b, acc]),
                (Some(acc), Part::Fused(a, b, false)) => self.op(Op::MulSub, [a, b, acc]),
            });
        }
        Ok(acc.unwrap_or_else(|| self.constant(0.0)))
    }

    fn lower_node(&mut self, e: ExprId) -> Result<u32, CompileError> {
        let ctx = self.ctx;
        Ok(match ctx.node(e) {
            Node::Num(n) => self.constant(n.to_f64()),
            Node::Sym(_) => match self.input_of.get(&e) {
                Some(&k) => {
                    let v = self.defs.len() as u32;
                    self.defs.push(Def::Input(k));
                    v
                }
                None => {
                    // the caller reports which output; here only the name is known
                    let name = ctx.symbol_name(ctx.symbol_id(e).expect("symbol"));
                    return Err(CompileError::UnknownSymbol {
                        name: name.to_string(),
                        output: usize::MAX,
                    });
                }
            },
            Node::Undefined => return Err(CompileError::Undefined { output: usize::MAX }),
            Node::Add(ts) => self.lower_sum(ts)?,
            Node::Mul(fs) => {
                let (c, rest) = self.split_product(fs);
                let (nums, dens) = self.factor_values(&rest)?;
                let p = self.quotient(&nums, &dens);
                if c == 1.0 {
                    p
                } else if c == -1.0 {
                    self.op(Op::Neg, [p, 0, 0])
                } else {
                    let k = self.constant(c);
                    self.op(Op::Mul, [p, k, 0])
                }
            }
            Node::Pow(b, x) => {
                let bv = self.value(*b)?;
                match ctx.as_number(*x) {
                    Some(n) if n.is_exact() => self.pow_num(bv, n),
                    _ => {
                        let xv = self.value(*x)?;
                        self.op(Op::Powf, [bv, xv, 0])
                    }
                }
            }
            Node::Func(f, a) => {
                let av = self.value(*a)?;
                self.op(Op::from_func(*f), [av, 0, 0])
            }
        })
    }
}

/// Check the inputs: symbols, no duplicates. Returns the map symbol node -> input position.
fn input_map(ctx: &Context, inputs: &[ExprId]) -> Result<FxMap<ExprId, usize>, CompileError> {
    let mut m = FxMap::default();
    for (i, &e) in inputs.iter().enumerate() {
        let Some(s) = ctx.symbol_id(e) else {
            return Err(CompileError::InputNotSymbol { index: i });
        };
        if let Some(&first) = m.get(&e) {
            return Err(CompileError::DuplicateInput {
                name: ctx.symbol_name(s).to_string(),
                first,
                second: i,
            });
        }
        m.insert(e, i);
    }
    Ok(m)
}

/// Attach the output number to an error found while lowering.
fn locate(
    ctx: &Context,
    outputs: &[ExprId],
    input_of: &FxMap<ExprId, usize>,
    err: CompileError,
) -> CompileError {
    match err {
        CompileError::UnknownSymbol { name, .. } => {
            let output = outputs
                .iter()
                .position(|&o| {
                    ctx.any_node(o, |n| match n {
                        Node::Sym(s) => {
                            ctx.symbol_name(*s) == name
                                && !input_of.contains_key(&ctx.symbol_info(*s).expr())
                        }
                        _ => false,
                    })
                })
                .unwrap_or(0);
            CompileError::UnknownSymbol { name, output }
        }
        CompileError::Undefined { .. } => CompileError::Undefined {
            output: outputs
                .iter()
                .position(|&o| ctx.contains_undefined(o))
                .unwrap_or(0),
        },
        e => e,
    }
}

/// Lower the outputs to a dead-code-free SSA program.
pub(crate) fn lower(
    ctx: &Context,
    inputs: &[ExprId],
    outputs: &[ExprId],
) -> Result<Program, CompileError> {
    let input_of = input_map(ctx, inputs)?;
    let topo = ctx.topo_order(outputs);
    let n = ctx.len();
    let mut uses = vec![0u32; n];
    let mut add_parent = vec![false; n];
    let mut freq = vec![0u32; n];
    let mut kids = Vec::new();
    for &e in &topo {
        kids.clear();
        ctx.push_children(e, &mut kids);
        let node = ctx.node(e);
        for &k in &kids {
            uses[k.index()] += 1;
            match node {
                Node::Add(_) => add_parent[k.index()] = true,
                Node::Mul(_) => freq[k.index()] += 1,
                _ => {}
            }
        }
    }
    for &o in outputs {
        uses[o.index()] += 1;
    }
    let inline: Vec<bool> = (0..n)
        .map(|i| uses[i] == 1 && add_parent[i] && matches!(ctx.node(ExprId(i as u32)), Node::Mul(_)))
        .collect();
    let mut lw = Lower {
        ctx,
        defs: Vec::with_capacity(topo.len() * 2 + inputs.len()),
        vn: FxMap::default(),
        consts: FxMap::default(),
        val: vec![NONE; n],
        inline,
        freq,
        input_of,
    };
    let mut outs = Vec::with_capacity(outputs.len());
    let mut run = || -> Result<(), CompileError> {
        for &e in &topo {
            if !lw.inline[e.index()] {
                lw.value(e)?;
            }
        }
        for &o in outputs {
            outs.push(lw.value(o)?);
        }
        Ok(())
    };
    if let Err(err) = run() {
        return Err(locate(ctx, outputs, &lw.input_of, err));
    }
    Ok(eliminate_dead(&lw.defs, &outs, inputs.len()))
}

/// Order the values for short lifetimes and drop those no output depends on: a post-order
/// walk from the outputs that visits the operand needing more registers first (Sethi-Ullman
/// numbers), so a long sum evaluates term by term instead of computing every term first.
fn eliminate_dead(defs: &[Def], outputs: &[u32], n_inputs: usize) -> Program {
    let mut need = vec![0u32; defs.len()];
    for (i, d) in defs.iter().enumerate() {
        if let Def::Op(op, a) = d {
            let mut ns: Vec<u32> = a[..op.arity()].iter().map(|&x| need[x as usize]).collect();
            ns.sort_unstable_by(|x, y| y.cmp(x));
            need[i] = ns
                .iter()
                .enumerate()
                .map(|(k, &n)| n + k as u32)
                .max()
                .unwrap_or(0)
                .max(1);
        }
    }
    let mut new_id = vec![NONE; defs.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(u32, bool)> = Vec::new();
    for &o in outputs {
        stack.push((o, false));
        while let Some((v, expanded)) = stack.pop() {
            if new_id[v as usize] != NONE {
                continue;
            }
            match defs[v as usize] {
                Def::Op(op, a) if !expanded => {
                    stack.push((v, true));
                    let mut ops: Vec<u32> = a[..op.arity()].to_vec();
                    // visited first = pushed last
                    ops.sort_by_key(|&x| need[x as usize]);
                    for x in ops {
                        if new_id[x as usize] == NONE {
                            stack.push((x, false));
                        }
                    }
                }
                Def::Op(op, a) => {
                    let mut b = [0; 3];
                    for k in 0..op.arity() {
                        b[k] = new_id[a[k] as usize];
                    }
                    new_id[v as usize] = out.len() as u32;
                    out.push(Def::Op(op, b));
                }
                d => {
                    new_id[v as usize] = out.len() as u32;
                    out.push(d);
                }
            }
        }
    }
    Program {
        defs: out,
        outputs: outputs.iter().map(|&o| new_id[o as usize]).collect(),
        n_inputs,
    }
}

impl Program {
    /// Arithmetic operations of the program.
    pub(crate) fn op_count(&self) -> usize {
        self.defs
            .iter()
            .map(|d| match d {
                Def::Op(op, _) => op.flops(),
                _ => 0,
            })
            .sum()
    }
}

/// One tape instruction: `work[dst] = op(work[a], work[b], work[c])`.
#[derive(Clone, Copy, Debug)]
struct Instr {
    op: Op,
    dst: u32,
    a: u32,
    b: u32,
    c: u32,
}

/// Many expressions compiled into one flat instruction tape (see the module docs).
///
/// Evaluation reads the inputs in the order given to [`Tape::compile`], writes the outputs in
/// their order, and needs a work buffer of at least [`Tape::work_len`] values.
#[derive(Clone, Debug)]
pub struct Tape {
    n_inputs: usize,
    consts: Vec<f64>,
    code: Vec<Instr>,
    out_slots: Vec<u32>,
    work_len: usize,
    op_count: usize,
}

impl Tape {
    /// Compile `outputs` as functions of the symbols `inputs` (coordinates, speeds,
    /// parameters, `t`). Fails when an output contains a symbol that is not an input, when
    /// an input is not a symbol or is repeated, or when an output is undefined.
    pub fn compile(
        ctx: &Context,
        inputs: &[ExprId],
        outputs: &[ExprId],
    ) -> Result<Tape, CompileError> {
        let prog = lower(ctx, inputs, outputs)?;
        Ok(Tape::from_program(&prog))
    }

    fn from_program(p: &Program) -> Tape {
        let ni = p.n_inputs;
        let nv = p.defs.len();
        // last use of every value (outputs live to the end)
        let mut last = vec![0usize; nv];
        for (i, d) in p.defs.iter().enumerate() {
            if let Def::Op(op, a) = d {
                for &x in &a[..op.arity()] {
                    last[x as usize] = i;
                }
            }
        }
        for &o in &p.outputs {
            last[o as usize] = usize::MAX;
        }
        let mut slot = vec![NONE; nv];
        let mut consts = Vec::new();
        for (i, d) in p.defs.iter().enumerate() {
            if let Def::Input(k) = d {
                slot[i] = *k as u32;
            }
        }
        for (i, d) in p.defs.iter().enumerate() {
            if let Def::Const(x) = d {
                slot[i] = (ni + consts.len()) as u32;
                consts.push(*x);
            }
        }
        let mut next = (ni + consts.len()) as u32;
        let mut free: Vec<u32> = Vec::new();
        let mut code = Vec::new();
        let mut op_count = 0;
        for (i, d) in p.defs.iter().enumerate() {
            let Def::Op(op, a) = *d else { continue };
            let n = op.arity();
            let mut s = [0u32; 3];
            for k in 0..n {
                s[k] = slot[a[k] as usize];
            }
            // operands whose life ends here free their slot before the result is placed
            for k in 0..n {
                let x = a[k] as usize;
                if last[x] == i
                    && matches!(p.defs[x], Def::Op(..))
                    && !a[..k].contains(&a[k])
                {
                    free.push(slot[x]);
                }
            }
            let dst = free.pop().unwrap_or_else(|| {
                next += 1;
                next - 1
            });
            slot[i] = dst;
            op_count += op.flops();
            code.push(Instr {
                op,
                dst,
                a: s[0],
                b: s[1],
                c: s[2],
            });
        }
        Tape {
            n_inputs: ni,
            consts,
            code,
            out_slots: p.outputs.iter().map(|&o| slot[o as usize]).collect(),
            work_len: next as usize,
            op_count,
        }
    }

    /// Number of inputs.
    pub fn num_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs.
    pub fn num_outputs(&self) -> usize {
        self.out_slots.len()
    }

    /// Length of the work buffer [`Tape::eval`] needs.
    pub fn work_len(&self) -> usize {
        self.work_len
    }

    /// Number of instructions.
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// Whether the tape has no instructions (every output is an input or a constant).
    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }

    /// Arithmetic operations per evaluation after common-subexpression elimination
    /// (a multiply-add counts two; functions, powers and negations one each).
    pub fn op_count(&self) -> usize {
        self.op_count
    }

    /// A work buffer of the right length.
    pub fn work_buffer(&self) -> Vec<f64> {
        vec![0.0; self.work_len]
    }

    /// Evaluate all outputs at `inputs` without allocating.
    ///
    /// Panics if `inputs.len() != num_inputs()`, `work.len() < work_len()` or
    /// `outputs.len() != num_outputs()` (programming errors).
    pub fn eval(&self, inputs: &[f64], work: &mut [f64], outputs: &mut [f64]) {
        let ni = self.n_inputs;
        assert_eq!(inputs.len(), ni, "Tape::eval: wrong number of inputs");
        assert!(
            work.len() >= self.work_len,
            "Tape::eval: work buffer shorter than work_len()"
        );
        assert_eq!(
            outputs.len(),
            self.out_slots.len(),
            "Tape::eval: wrong number of outputs"
        );
        work[..ni].copy_from_slice(inputs);
        work[ni..ni + self.consts.len()].copy_from_slice(&self.consts);
        let w = work.as_mut_ptr();
        for ins in &self.code {
            // SAFETY: `from_program` assigns every slot below `work_len` (inputs, constants,
            // then registers), the operands of an instruction are the used slots of its op's
            // arity, and `work.len() >= work_len` was asserted above.
            unsafe {
                let r = |i: u32| *w.add(i as usize);
                let v = match ins.op {
                    Op::Add => r(ins.a) + r(ins.b),
                    Op::Sub => r(ins.a) - r(ins.b),
                    Op::Mul => r(ins.a) * r(ins.b),
                    Op::Div => r(ins.a) / r(ins.b),
                    Op::Neg => -r(ins.a),
                    Op::Recip => 1.0 / r(ins.a),
                    Op::Sqr => {
                        let x = r(ins.a);
                        x * x
                    }
                    Op::Sqrt => r(ins.a).sqrt(),
                    Op::Powf => r(ins.a).powf(r(ins.b)),
                    Op::MulAdd => r(ins.a) * r(ins.b) + r(ins.c),
                    Op::MulSub => r(ins.c) - r(ins.a) * r(ins.b),
                    Op::Sin => r(ins.a).sin(),
                    Op::Cos => r(ins.a).cos(),
                    Op::Tan => r(ins.a).tan(),
                    Op::Exp => r(ins.a).exp(),
                    Op::Ln => r(ins.a).ln(),
                    Op::Abs => r(ins.a).abs(),
                    Op::Sign => Func::Sign.eval(r(ins.a)),
                };
                *w.add(ins.dst as usize) = v;
            }
        }
        for (o, &s) in outputs.iter_mut().zip(&self.out_slots) {
            *o = work[s as usize];
        }
    }

    /// Evaluate into a new vector (allocates; for tests and one-off use).
    pub fn eval_to_vec(&self, inputs: &[f64]) -> Vec<f64> {
        let mut work = self.work_buffer();
        let mut out = vec![0.0; self.num_outputs()];
        self.eval(inputs, &mut work, &mut out);
        out
    }
}

/// Whether `name` is a usable Rust identifier (used by code generation).
pub(crate) fn is_rust_identifier(name: &str) -> bool {
    const KEYWORDS: &[&str] = &[
        "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
        "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
        "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super",
        "trait", "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box",
        "do", "final", "macro", "override", "priv", "try", "typeof", "unsized", "virtual",
        "yield", "_",
    ];
    let mut chars = name.chars();
    let Some(first) = chars.next() else {
        return false;
    };
    (first.is_ascii_alphabetic() || first == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&name)
}
