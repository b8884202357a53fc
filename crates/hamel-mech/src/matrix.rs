//! Small dense symbolic matrices: product, transpose, determinant, inverse.
//!
//! Entries are [`ExprId`]s in one [`Context`]. The determinant and the inverse are
//! *fraction-free*: the matrix is first split into its independent diagonal blocks (connected
//! components of the sparsity pattern, so a kinematic map that acts separately on translations,
//! rotations and modal coordinates is inverted block by block), each block's determinant and
//! cofactors are computed without any division (Laplace expansion up to order 4, Bareiss
//! elimination with exact division above), every entry is brought to the simplifier's normal
//! form (which decides `sin² + cos² = 1`), and only the final `adj(A) / det(A)` divides. A
//! rotation matrix therefore inverts to its transpose exactly (its determinant simplifies to 1),
//! and the Euler-rate matrix inverts with the `1/cos θ` of its determinant as the only
//! denominator.

use hamel_sym::{Context, ExprId, Node};

/// A dense `rows × cols` matrix of expressions, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<ExprId>,
}

/// Why a matrix could not be inverted.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MatrixError {
    /// The matrix is not square.
    #[error("matrix is {rows}×{cols}, not square")]
    NotSquare { rows: usize, cols: usize },
    /// The determinant simplifies to zero identically.
    #[error(
        "matrix is singular: its determinant is identically zero (rows {rows:?} are dependent)"
    )]
    Singular {
        /// Rows of the singular diagonal block (0-based).
        rows: Vec<usize>,
    },
}

impl Matrix {
    /// A matrix from row-major entries (`data.len() == rows * cols`).
    pub fn new(rows: usize, cols: usize, data: Vec<ExprId>) -> Matrix {
        assert_eq!(data.len(), rows * cols, "matrix data length");
        Matrix { rows, cols, data }
    }

    /// The zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Matrix {
        Matrix::new(rows, cols, vec![Context::ZERO; rows * cols])
    }

    /// The identity matrix.
    pub fn identity(n: usize) -> Matrix {
        let mut m = Matrix::zeros(n, n);
        for i in 0..n {
            m.set(i, i, Context::ONE);
        }
        m
    }

    /// A matrix from its rows (all of one length).
    pub fn from_rows(rows: &[Vec<ExprId>]) -> Matrix {
        let r = rows.len();
        let c = rows.first().map_or(0, |x| x.len());
        let mut data = Vec::with_capacity(r * c);
        for row in rows {
            assert_eq!(row.len(), c, "ragged rows");
            data.extend_from_slice(row);
        }
        Matrix::new(r, c, data)
    }

    /// The rows as vectors.
    pub fn to_rows(&self) -> Vec<Vec<ExprId>> {
        (0..self.rows)
            .map(|i| self.data[i * self.cols..(i + 1) * self.cols].to_vec())
            .collect()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> ExprId {
        assert!(i < self.rows && j < self.cols, "matrix index");
        self.data[i * self.cols + j]
    }

    /// Set entry `(i, j)`.
    pub fn set(&mut self, i: usize, j: usize, e: ExprId) {
        assert!(i < self.rows && j < self.cols, "matrix index");
        self.data[i * self.cols + j] = e;
    }

    /// The transpose.
    pub fn transpose(&self) -> Matrix {
        let mut t = Matrix::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                t.set(j, i, self.get(i, j));
            }
        }
        t
    }

    /// The matrix product `self · other` (entries not simplified; zero entries are skipped).
    pub fn mul(&self, ctx: &mut Context, other: &Matrix) -> Matrix {
        assert_eq!(self.cols, other.rows, "matrix product shapes");
        let mut out = Matrix::zeros(self.rows, other.cols);
        for i in 0..self.rows {
            for j in 0..other.cols {
                let mut terms = Vec::new();
                for k in 0..self.cols {
                    let a = self.get(i, k);
                    let b = other.get(k, j);
                    if !ctx.is_zero(a) && !ctx.is_zero(b) {
                        terms.push(ctx.mul(a, b));
                    }
                }
                let s = ctx.add_many(terms);
                out.set(i, j, s);
            }
        }
        out
    }

    /// The matrix–vector product `self · v`.
    pub fn mul_vec(&self, ctx: &mut Context, v: &[ExprId]) -> Vec<ExprId> {
        assert_eq!(self.cols, v.len(), "matrix-vector shapes");
        (0..self.rows)
            .map(|i| {
                let mut terms = Vec::new();
                for (k, &vk) in v.iter().enumerate() {
                    let a = self.get(i, k);
                    if !ctx.is_zero(a) && !ctx.is_zero(vk) {
                        terms.push(ctx.mul(a, vk));
                    }
                }
                ctx.add_many(terms)
            })
            .collect()
    }

    /// Apply `f` to every entry.
    pub fn map(
        &self,
        ctx: &mut Context,
        mut f: impl FnMut(&mut Context, ExprId) -> ExprId,
    ) -> Matrix {
        let data = self.data.iter().map(|&e| f(ctx, e)).collect();
        Matrix::new(self.rows, self.cols, data)
    }

    /// Every entry simplified.
    pub fn simplified(&self, ctx: &mut Context) -> Matrix {
        self.map(ctx, |c, e| c.simplify(e))
    }

    /// The independent diagonal blocks: groups of indices (sorted) such that the matrix has no
    /// nonzero entry coupling two groups (connected components of the symmetrised pattern).
    /// Only meaningful for square matrices.
    pub fn diagonal_blocks(&self, ctx: &Context) -> Vec<Vec<usize>> {
        assert_eq!(self.rows, self.cols, "diagonal blocks of a square matrix");
        let n = self.rows;
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for i in 0..n {
            for j in 0..n {
                if i != j && !ctx.is_zero(self.get(i, j)) {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    if a != b {
                        parent[a.max(b)] = a.min(b);
                    }
                }
            }
        }
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut root_of: Vec<Option<usize>> = vec![None; n];
        for i in 0..n {
            let r = find(&mut parent, i);
            match root_of[r] {
                Some(g) => groups[g].push(i),
                None => {
                    root_of[r] = Some(groups.len());
                    groups.push(vec![i]);
                }
            }
        }
        groups
    }

    /// The submatrix of the given rows and columns.
    pub fn submatrix(&self, rows: &[usize], cols: &[usize]) -> Matrix {
        let mut data = Vec::with_capacity(rows.len() * cols.len());
        for &i in rows {
            for &j in cols {
                data.push(self.get(i, j));
            }
        }
        Matrix::new(rows.len(), cols.len(), data)
    }

    /// The determinant, simplified (fraction-free; block by block).
    pub fn determinant(&self, ctx: &mut Context) -> Result<ExprId, MatrixError> {
        self.check_square()?;
        let blocks = self.diagonal_blocks(ctx);
        let mut dets = Vec::with_capacity(blocks.len());
        for b in &blocks {
            let sub = self.submatrix(b, b);
            dets.push(det_dense(ctx, &sub));
        }
        let d = ctx.mul_many(dets);
        Ok(ctx.simplify(d))
    }

    /// Whether the determinant is not identically zero.
    pub fn is_invertible(&self, ctx: &mut Context) -> bool {
        match self.determinant(ctx) {
            Ok(d) => !ctx.is_zero(d),
            Err(_) => false,
        }
    }

    /// The inverse, every entry simplified: `adj(A)/det(A)` block by block, the division
    /// carried out term by term when the determinant is a single product (so `cos θ / cos θ`
    /// cancels and `sin θ / cos θ` stays a readable `sin θ cos θ⁻¹`).
    pub fn inverse(&self, ctx: &mut Context) -> Result<Matrix, MatrixError> {
        self.check_square()?;
        let n = self.rows;
        let mut inv = Matrix::zeros(n, n);
        for b in self.diagonal_blocks(ctx) {
            let sub = self.submatrix(&b, &b);
            let k = b.len();
            let det = det_dense(ctx, &sub);
            let det = ctx.simplify(det);
            if ctx.is_zero(det) {
                return Err(MatrixError::Singular { rows: b });
            }
            if k == 1 {
                let e = ctx.div(Context::ONE, det);
                inv.set(b[0], b[0], ctx.simplify(e));
                continue;
            }
            for i in 0..k {
                for j in 0..k {
                    // inverse(i, j) = cofactor(j, i) / det
                    let rows: Vec<usize> = (0..k).filter(|&r| r != j).collect();
                    let cols: Vec<usize> = (0..k).filter(|&c| c != i).collect();
                    let minor = sub.submatrix(&rows, &cols);
                    let mut c = det_dense(ctx, &minor);
                    if (i + j) % 2 == 1 {
                        c = ctx.neg(c);
                    }
                    let c = ctx.simplify(c);
                    let e = exact_div(ctx, c, det);
                    inv.set(b[i], b[j], e);
                }
            }
        }
        Ok(inv)
    }

    fn check_square(&self) -> Result<(), MatrixError> {
        if self.rows != self.cols {
            return Err(MatrixError::NotSquare {
                rows: self.rows,
                cols: self.cols,
            });
        }
        Ok(())
    }
}

/// Whether `e` is a single product of powers (no sum at the top): a monomial divisor.
fn is_monomial(ctx: &Context, e: ExprId) -> bool {
    !matches!(ctx.node(e), Node::Add(_) | Node::Undefined)
}

/// `num / den`, simplified; when `den` is a monomial the division is distributed over the
/// terms of `num` (canonical products cancel common powers), which keeps the result a sum of
/// readable monomials; otherwise the quotient is simplified as a whole.
pub fn exact_div(ctx: &mut Context, num: ExprId, den: ExprId) -> ExprId {
    if ctx.is_zero(num) {
        return Context::ZERO;
    }
    if den == Context::ONE {
        return num;
    }
    if is_monomial(ctx, den) {
        let inv = ctx.powi(den, -1);
        let expanded = ctx.expand(num);
        let terms: Vec<ExprId> = ctx.terms(expanded);
        let parts: Vec<ExprId> = terms.into_iter().map(|t| ctx.mul(t, inv)).collect();
        return ctx.add_many(parts);
    }
    let q = ctx.div(num, den);
    ctx.simplify(q)
}

/// Determinant of a small dense block without division (Laplace expansion along the sparsest
/// row up to order 4, Bareiss elimination with exact division above). Not simplified at the
/// top level; sub-results are simplified so that sizes stay small.
fn det_dense(ctx: &mut Context, a: &Matrix) -> ExprId {
    let n = a.rows;
    match n {
        0 => Context::ONE,
        1 => a.get(0, 0),
        2 => {
            let p = ctx.mul(a.get(0, 0), a.get(1, 1));
            let q = ctx.mul(a.get(0, 1), a.get(1, 0));
            ctx.sub(p, q)
        }
        3 | 4 => {
            // expand along the row with most zeros
            let row = (0..n)
                .max_by_key(|&i| (0..n).filter(|&j| ctx.is_zero(a.get(i, j))).count())
                .expect("n > 0");
            let mut terms = Vec::new();
            for j in 0..n {
                let aij = a.get(row, j);
                if ctx.is_zero(aij) {
                    continue;
                }
                let rows: Vec<usize> = (0..n).filter(|&r| r != row).collect();
                let cols: Vec<usize> = (0..n).filter(|&c| c != j).collect();
                let m = det_dense(ctx, &a.submatrix(&rows, &cols));
                let mut t = ctx.mul(aij, m);
                if (row + j) % 2 == 1 {
                    t = ctx.neg(t);
                }
                terms.push(t);
            }
            ctx.add_many(terms)
        }
        _ => bareiss(ctx, a),
    }
}

/// Bareiss fraction-free elimination: every division is exact in exact arithmetic; the
/// divisions go through [`exact_div`] after simplification.
fn bareiss(ctx: &mut Context, a: &Matrix) -> ExprId {
    let n = a.rows;
    let mut m: Vec<Vec<ExprId>> = a.to_rows();
    let mut sign = false;
    let mut prev = Context::ONE;
    for k in 0..n {
        // pivot: a nonzero entry in column k at or below row k, smallest first
        let mut best: Option<(usize, usize)> = None;
        for (i, row) in m.iter_mut().enumerate().skip(k) {
            let e = ctx.simplify(row[k]);
            row[k] = e;
            if ctx.is_zero(e) {
                continue;
            }
            let size = if ctx.as_number(e).is_some() {
                0
            } else {
                ctx.dag_size(&[e])
            };
            if best.is_none_or(|(_, s)| size < s) {
                best = Some((i, size));
            }
        }
        let Some((p, _)) = best else {
            return Context::ZERO;
        };
        if p != k {
            m.swap(p, k);
            sign = !sign;
        }
        let pivot = m[k][k];
        for i in (k + 1)..n {
            for j in (k + 1)..n {
                let x = ctx.mul(pivot, m[i][j]);
                let y = ctx.mul(m[i][k], m[k][j]);
                let d = ctx.sub(x, y);
                let d = ctx.simplify(d);
                m[i][j] = exact_div(ctx, d, prev);
            }
            m[i][k] = Context::ZERO;
        }
        prev = pivot;
    }
    let d = m[n - 1][n - 1];
    if sign {
        ctx.neg(d)
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hamel_sym::{parse, SymbolId};

    fn m(ctx: &mut Context, rows: &[&[&str]]) -> Matrix {
        let rows: Vec<Vec<ExprId>> = rows
            .iter()
            .map(|r| r.iter().map(|s| parse(ctx, s).expect("parses")).collect())
            .collect();
        Matrix::from_rows(&rows)
    }

    /// The 3-2-1 direction-cosine matrix L_bi (NED to body).
    fn l_bi(ctx: &mut Context) -> Matrix {
        m(
            ctx,
            &[
                &["cos(th)*cos(ps)", "cos(th)*sin(ps)", "-sin(th)"],
                &[
                    "sin(ph)*sin(th)*cos(ps) - cos(ph)*sin(ps)",
                    "sin(ph)*sin(th)*sin(ps) + cos(ph)*cos(ps)",
                    "sin(ph)*cos(th)",
                ],
                &[
                    "cos(ph)*sin(th)*cos(ps) + sin(ph)*sin(ps)",
                    "cos(ph)*sin(th)*sin(ps) - sin(ph)*cos(ps)",
                    "cos(ph)*cos(th)",
                ],
            ],
        )
    }

    #[test]
    fn rotation_matrix_inverts_to_its_transpose_exactly() {
        let mut ctx = Context::new();
        let l = l_bi(&mut ctx);
        assert_eq!(l.determinant(&mut ctx).unwrap(), Context::ONE);
        let inv = l.inverse(&mut ctx).unwrap();
        let lt = l.transpose();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    ctx.equivalent(inv.get(i, j), lt.get(i, j)),
                    "inverse({i},{j})"
                );
            }
        }
    }

    #[test]
    fn euler_rate_matrix_has_det_cos_theta_and_a_true_inverse() {
        let mut ctx = Context::new();
        // rows p q r, columns psi' theta' phi'
        let a = m(
            &mut ctx,
            &[
                &["-sin(th)", "0", "1"],
                &["cos(th)*sin(ph)", "cos(ph)", "0"],
                &["cos(th)*cos(ph)", "-sin(ph)", "0"],
            ],
        );
        let d = a.determinant(&mut ctx).unwrap();
        let expect = parse(&mut ctx, "-cos(th)").unwrap();
        assert!(ctx.equivalent(d, expect));
        let g = a.inverse(&mut ctx).unwrap();
        let prod = a.mul(&mut ctx, &g);
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { Context::ONE } else { Context::ZERO };
                let e = ctx.simplify(prod.get(i, j));
                assert_eq!(e, want, "(A G)({i},{j})");
            }
        }
        // psi' = (q sin φ + r cos φ)/cos θ: only 1/cos θ as a denominator
        let psi_dot = parse(&mut ctx, "sin(ph)/cos(th)").unwrap();
        assert!(ctx.equivalent(g.get(0, 1), psi_dot));
    }

    #[test]
    fn singular_matrix_is_reported_with_its_block() {
        let mut ctx = Context::new();
        let a = m(
            &mut ctx,
            &[
                &["1", "0", "0"],
                &["0", "sin(x)^2", "cos(x)^2"],
                &["0", "1 - cos(x)^2", "1 - sin(x)^2"],
            ],
        );
        assert!(!a.is_invertible(&mut ctx));
        match a.inverse(&mut ctx) {
            Err(MatrixError::Singular { rows }) => assert_eq!(rows, vec![1, 2]),
            other => panic!("expected singular, got {other:?}"),
        }
        let r = Matrix::zeros(2, 3);
        assert!(matches!(
            r.determinant(&mut ctx),
            Err(MatrixError::NotSquare { rows: 2, cols: 3 })
        ));
    }

    #[test]
    fn bareiss_determinant_of_a_dense_5x5_matches_numeric_elimination() {
        let mut ctx = Context::new();
        let rows: Vec<Vec<String>> = (0..5)
            .map(|i| {
                (0..5)
                    .map(|j| match (i + 2 * j) % 4 {
                        0 => format!("a + {}", i * j + 1),
                        1 => format!("sin(b)*{}", i + j + 1),
                        2 => format!("c^2 - {}", j),
                        _ => format!("{} + a*c", 2 * i + 1),
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<Vec<&str>> = rows
            .iter()
            .map(|r| r.iter().map(|s| s.as_str()).collect())
            .collect();
        let slices: Vec<&[&str]> = refs.iter().map(|r| r.as_slice()).collect();
        let a = m(&mut ctx, &slices);
        assert_eq!(a.diagonal_blocks(&ctx).len(), 1);
        let d = a.determinant(&mut ctx).unwrap();
        let (sa, sb, sc) = (
            ctx.symbol_id(ctx.lookup("a").unwrap()).unwrap(),
            ctx.symbol_id(ctx.lookup("b").unwrap()).unwrap(),
            ctx.symbol_id(ctx.lookup("c").unwrap()).unwrap(),
        );
        for (va, vb, vc) in [(0.3, 1.1, -0.7), (1.7, -0.4, 0.9)] {
            let val = |s: SymbolId| {
                Some(if s == sa {
                    va
                } else if s == sb {
                    vb
                } else if s == sc {
                    vc
                } else {
                    return None;
                })
            };
            let mut x: Vec<Vec<f64>> = (0..5)
                .map(|i| {
                    (0..5)
                        .map(|j| ctx.eval(a.get(i, j), &val).unwrap())
                        .collect()
                })
                .collect();
            // partial-pivoting Gaussian elimination
            let mut det = 1.0;
            for k in 0..5 {
                let p = (k..5)
                    .max_by(|&i, &j| x[i][k].abs().total_cmp(&x[j][k].abs()))
                    .unwrap();
                if p != k {
                    x.swap(p, k);
                    det = -det;
                }
                det *= x[k][k];
                let pivot_row = x[k].clone();
                for row in x.iter_mut().skip(k + 1) {
                    let f = row[k] / pivot_row[k];
                    for (xj, pj) in row.iter_mut().zip(&pivot_row).skip(k) {
                        *xj -= f * pj;
                    }
                }
            }
            let sym = ctx.eval(d, &val).unwrap();
            assert!(
                (sym - det).abs() <= 1e-9 * (1.0 + det.abs()),
                "{sym} vs {det}"
            );
        }
    }

    #[test]
    fn diagonal_blocks_split_translation_rotation_and_modes() {
        let mut ctx = Context::new();
        let a = m(
            &mut ctx,
            &[
                &["1", "0", "x", "0"],
                &["0", "2", "0", "y"],
                &["z", "0", "3", "0"],
                &["0", "0", "0", "4"],
            ],
        );
        assert_eq!(a.diagonal_blocks(&ctx), vec![vec![0, 2], vec![1, 3]]);
    }
}
