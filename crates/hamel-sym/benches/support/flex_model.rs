//! The free-flying flexible body of the peer benchmark (../shared/peer-bench/models.py,
//! `flex(N)`): kinetic energy built symbolically, and the same quantities written by hand.
//!
//! Body: inertial position (x, y, z), 3-2-1 Euler angles (psi, theta, phi: yaw z, pitch y,
//! roll x), N modal coordinates eta_i; 8 lumped masses m_p at body positions
//! r_p + sum_i Phi_i(p) eta_i. T = sum_p 1/2 m_p |d/dt(R0 + L_ib r_p)|^2 (J, with m in kg,
//! lengths in m, time in s).
//!
//! Shared (by `#[path]`) between the benchmark `kinetic_energy.rs` and the test that checks
//! the checked-in generated code `generated/flex_kinetic.rs` is current.

#![allow(dead_code, clippy::needless_range_loop, clippy::new_without_default)]

use hamel_sym::codegen::rust_source;
use hamel_sym::{Context, ExprId};

/// Mode counts of the benchmark.
pub const MODE_COUNTS: [usize; 4] = [1, 2, 4, 8];

/// The symbolic model for `n` modes.
pub struct FlexModel {
    pub n_modes: usize,
    /// Coordinates x, y, z, psi, theta, phi, eta1..etaN.
    pub q: Vec<ExprId>,
    /// Their time derivatives (speeds).
    pub qd: Vec<ExprId>,
    /// Masses m1..m8 (parameters).
    pub masses: Vec<ExprId>,
    /// Kinetic energy.
    pub t: ExprId,
}

impl FlexModel {
    /// Inputs of the compiled functions: q, then q', then the masses.
    pub fn inputs(&self) -> Vec<ExprId> {
        let mut v = self.q.clone();
        v.extend(&self.qd);
        v.extend(&self.masses);
        v
    }

    /// Number of inputs: 2 (6 + N) + 8.
    pub fn n_inputs(&self) -> usize {
        2 * (6 + self.n_modes) + P_MASSES
    }

    /// Build the kinetic energy for `n` modes.
    pub fn build(c: &mut Context, n: usize) -> FlexModel {
        assert!((1..=N_MODES_MAX).contains(&n));
        let mut names: Vec<String> = ["x", "y", "z", "psi", "theta", "phi"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        names.extend((1..=n).map(|i| format!("eta{i}")));
        let q: Vec<ExprId> = names.iter().map(|s| c.coordinate(s)).collect();
        let qd: Vec<ExprId> = names.iter().map(|s| c.symbol(&format!("{s}'"))).collect();
        let masses: Vec<ExprId> = (1..=P_MASSES).map(|p| c.symbol(&format!("m{p}"))).collect();
        let l = rotation_321(c, q[3], q[4], q[5]);
        let mut terms = Vec::new();
        for p in 0..P_MASSES {
            // body position of mass p
            let mut rb = [Context::ZERO; 3];
            for (j, r) in rb.iter_mut().enumerate() {
                let mut ts = vec![c.rational(POSITIONS[p][j], 100)];
                for i in 0..n {
                    let phi = c.rational(MODES[i][p][j], 100);
                    ts.push(c.mul(phi, q[6 + i]));
                }
                *r = c.add_many(ts);
            }
            // inertial position and its velocity
            let mut v2 = Vec::new();
            for k in 0..3 {
                let mut ts = vec![q[k]];
                for j in 0..3 {
                    ts.push(c.mul(l[k][j], rb[j]));
                }
                let rk = c.add_many(ts);
                let vk = c.dt(rk);
                v2.push(c.powi(vk, 2));
            }
            let sum = c.add_many(v2);
            terms.push(c.mul_many([Context::HALF, masses[p], sum]));
        }
        let t = c.add_many(terms);
        FlexModel {
            n_modes: n,
            q,
            qd,
            masses,
            t,
        }
    }

    /// The generalized momenta dT/dq'_j (one output per speed).
    pub fn momenta(&self, c: &mut Context, t: ExprId) -> Vec<ExprId> {
        self.qd.iter().map(|&v| c.diff(t, v)).collect()
    }

    /// Extra parameters of the equations of motion: gravity g, then modal stiffnesses k_i.
    pub fn eom_parameters(&self, c: &mut Context) -> Vec<ExprId> {
        let mut v = vec![c.symbol("g")];
        v.extend((1..=self.n_modes).map(|i| c.symbol(&format!("k{i}"))));
        v
    }

    /// Lagrange's equations M q'' = f of the peer model (V = -g sum m_p z_p + 1/2 sum k_i
    /// eta_i^2, z down), from the momenta p: M_jk = dp_j/dq'_k (upper triangle, row by row)
    /// and f_j = dL/dq_j - sum_k dp_j/dq_k q'_k. One memoising differentiator per variable.
    pub fn mass_and_forcing(&self, c: &mut Context, p: &[ExprId]) -> (Vec<ExprId>, Vec<ExprId>) {
        let nq = self.q.len();
        let params = self.eom_parameters(c);
        let g = params[0];
        // potential energy
        let l = rotation_321(c, self.q[3], self.q[4], self.q[5]);
        let mut vt = Vec::new();
        for pm in 0..P_MASSES {
            let mut ts = vec![self.q[2]];
            for j in 0..3 {
                let mut rs = vec![c.rational(POSITIONS[pm][j], 100)];
                for i in 0..self.n_modes {
                    let phi = c.rational(MODES[i][pm][j], 100);
                    rs.push(c.mul(phi, self.q[6 + i]));
                }
                let r = c.add_many(rs);
                ts.push(c.mul(l[2][j], r));
            }
            let zp = c.add_many(ts);
            let mg = c.mul_many([Context::MINUS_ONE, g, self.masses[pm], zp]);
            vt.push(mg);
        }
        for i in 0..self.n_modes {
            let e2 = c.powi(self.q[6 + i], 2);
            vt.push(c.mul_many([Context::HALF, params[1 + i], e2]));
        }
        let v = c.add_many(vt);
        let lag = c.sub(self.t, v);
        let mut m = Vec::new();
        let mut dpdq: Vec<Vec<ExprId>> = Vec::new();
        for k in 0..nq {
            let mut dv = hamel_sym::Differentiator::partial(c, self.qd[k]);
            let col = dv.diff_many(c, p);
            let mut dq = hamel_sym::Differentiator::partial(c, self.q[k]);
            dpdq.push(dq.diff_many(c, p));
            m.push(col);
        }
        let mut upper = Vec::new();
        for j in 0..nq {
            for k in j..nq {
                upper.push(m[k][j]);
            }
        }
        let mut f = Vec::new();
        for j in 0..nq {
            let mut ts = vec![c.diff(lag, self.q[j])];
            for k in 0..nq {
                let t = c.mul(dpdq[k][j], self.qd[k]);
                ts.push(c.neg(t));
            }
            f.push(c.add_many(ts));
        }
        (upper, f)
    }
}

/// Body-to-inertial rotation matrix of 3-2-1 Euler angles, L = Rz(psi) Ry(theta) Rx(phi).
pub fn rotation_321(c: &mut Context, psi: ExprId, theta: ExprId, phi: ExprId) -> [[ExprId; 3]; 3] {
    let (sps, cps) = (c.sin(psi), c.cos(psi));
    let (sth, cth) = (c.sin(theta), c.cos(theta));
    let (sph, cph) = (c.sin(phi), c.cos(phi));
    let m = |c: &mut Context, fs: &[ExprId]| c.mul_many(fs.iter().copied());
    let l00 = m(c, &[cth, cps]);
    let a = m(c, &[sph, sth, cps]);
    let b = m(c, &[cph, sps]);
    let l01 = c.sub(a, b);
    let a = m(c, &[cph, sth, cps]);
    let b = m(c, &[sph, sps]);
    let l02 = c.add(a, b);
    let l10 = m(c, &[cth, sps]);
    let a = m(c, &[sph, sth, sps]);
    let b = m(c, &[cph, cps]);
    let l11 = c.add(a, b);
    let a = m(c, &[cph, sth, sps]);
    let b = m(c, &[sph, cps]);
    let l12 = c.sub(a, b);
    let l20 = c.neg(sth);
    let l21 = m(c, &[sph, cth]);
    let l22 = m(c, &[cph, cth]);
    [[l00, l01, l02], [l10, l11, l12], [l20, l21, l22]]
}

/// Function names of the generated code for `n` modes: (T, dT/dq').
pub fn generated_names(n: usize) -> (String, String) {
    (
        format!("flex{n}_kinetic_energy"),
        format!("flex{n}_momenta"),
    )
}

/// The text of `generated/flex_kinetic.rs`: T and dT/dq' for every mode count, through
/// `hamel_sym::codegen::rust_source`.
pub fn generated_source() -> String {
    let mut s = String::from(
        "// @generated by hamel-sym `rust_source` from benches/support/flex_model.rs (`generated_source`):\n\
         // kinetic energy T and momenta dT/dq' of the free-flying flexible body, N = 1, 2, 4, 8.\n\
         // Inputs: q (x, y, z, psi, theta, phi, eta1..etaN), q', masses m1..m8.\n\
         // Regenerate: HAMEL_BLESS=1 cargo test -p hamel-sym --test compile generated_benchmark_code\n\n",
    );
    for n in MODE_COUNTS {
        let mut c = Context::new();
        let model = FlexModel::build(&mut c, n);
        let inputs = model.inputs();
        let p = model.momenta(&mut c, model.t);
        let (tn, pn) = generated_names(n);
        s.push_str(&rust_source(&c, &tn, &inputs, &[model.t]).expect("T compiles"));
        s.push('\n');
        s.push_str(&rust_source(&c, &pn, &inputs, &p).expect("momenta compile"));
        s.push('\n');
    }
    s
}

// ----- the same by hand ------------------------------------------------------------------

/// Numeric model data for `N` modes, in metres.
pub struct FlexData<const N: usize> {
    pub pos: [[f64; 3]; P_MASSES],
    pub modes: [[[f64; 3]; P_MASSES]; N],
}

impl<const N: usize> FlexData<N> {
    pub fn new() -> Self {
        let mut pos = [[0.0; 3]; P_MASSES];
        let mut modes = [[[0.0; 3]; P_MASSES]; N];
        for p in 0..P_MASSES {
            for j in 0..3 {
                pos[p][j] = POSITIONS[p][j] as f64 / 100.0;
                for i in 0..N {
                    modes[i][p][j] = MODES[i][p][j] as f64 / 100.0;
                }
            }
        }
        FlexData { pos, modes }
    }
}

/// Kinetic energy written by hand: rotation matrix, body rates, velocity of every mass,
/// sum of 1/2 m v^2. `inp` as the compiled functions (q, q', masses).
#[inline(never)]
pub fn kinetic_energy_by_hand<const N: usize>(d: &FlexData<N>, inp: &[f64]) -> f64 {
    let nq = 6 + N;
    let (q, qd, m) = (&inp[..nq], &inp[nq..2 * nq], &inp[2 * nq..]);
    let (sps, cps) = q[3].sin_cos();
    let (sth, cth) = q[4].sin_cos();
    let (sph, cph) = q[5].sin_cos();
    let l = [
        [
            cth * cps,
            sph * sth * cps - cph * sps,
            cph * sth * cps + sph * sps,
        ],
        [
            cth * sps,
            sph * sth * sps + cph * cps,
            cph * sth * sps - sph * cps,
        ],
        [-sth, sph * cth, cph * cth],
    ];
    // body angular velocity from the Euler rates
    let (psd, thd, phd) = (qd[3], qd[4], qd[5]);
    let w = [
        phd - psd * sth,
        thd * cph + psd * cth * sph,
        psd * cth * cph - thd * sph,
    ];
    let mut t = 0.0;
    for p in 0..P_MASSES {
        let mut r = d.pos[p];
        let mut rd = [0.0; 3];
        for i in 0..N {
            for j in 0..3 {
                r[j] += d.modes[i][p][j] * q[6 + i];
                rd[j] += d.modes[i][p][j] * qd[6 + i];
            }
        }
        // body-frame velocity relative to the reference point: w x r + r'
        let u = [
            w[1] * r[2] - w[2] * r[1] + rd[0],
            w[2] * r[0] - w[0] * r[2] + rd[1],
            w[0] * r[1] - w[1] * r[0] + rd[2],
        ];
        let mut v2 = 0.0;
        for k in 0..3 {
            let vk = qd[k] + l[k][0] * u[0] + l[k][1] * u[1] + l[k][2] * u[2];
            v2 += vk * vk;
        }
        t += 0.5 * m[p] * v2;
    }
    t
}

/// Generalized momenta dT/dq' written by hand (body-frame velocities, linear and angular
/// momentum, modal momenta). `out` has 6 + N entries.
#[inline(never)]
pub fn momenta_by_hand<const N: usize>(d: &FlexData<N>, inp: &[f64], out: &mut [f64]) {
    let nq = 6 + N;
    let (q, qd, m) = (&inp[..nq], &inp[nq..2 * nq], &inp[2 * nq..]);
    let (sps, cps) = q[3].sin_cos();
    let (sth, cth) = q[4].sin_cos();
    let (sph, cph) = q[5].sin_cos();
    let l = [
        [
            cth * cps,
            sph * sth * cps - cph * sps,
            cph * sth * cps + sph * sps,
        ],
        [
            cth * sps,
            sph * sth * sps + cph * cps,
            cph * sth * sps - sph * cps,
        ],
        [-sth, sph * cth, cph * cth],
    ];
    let (psd, thd, phd) = (qd[3], qd[4], qd[5]);
    let w = [
        phd - psd * sth,
        thd * cph + psd * cth * sph,
        psd * cth * cph - thd * sph,
    ];
    // reference-point velocity in body axes: L^T R0'
    let vb = [
        l[0][0] * qd[0] + l[1][0] * qd[1] + l[2][0] * qd[2],
        l[0][1] * qd[0] + l[1][1] * qd[1] + l[2][1] * qd[2],
        l[0][2] * qd[0] + l[1][2] * qd[1] + l[2][2] * qd[2],
    ];
    let mut lin = [0.0; 3];
    let mut ang = [0.0; 3];
    let mut modal = [0.0; N];
    for p in 0..P_MASSES {
        let mut r = d.pos[p];
        let mut rd = [0.0; 3];
        for i in 0..N {
            for j in 0..3 {
                r[j] += d.modes[i][p][j] * q[6 + i];
                rd[j] += d.modes[i][p][j] * qd[6 + i];
            }
        }
        let v = [
            vb[0] + w[1] * r[2] - w[2] * r[1] + rd[0],
            vb[1] + w[2] * r[0] - w[0] * r[2] + rd[1],
            vb[2] + w[0] * r[1] - w[1] * r[0] + rd[2],
        ];
        let mv = [m[p] * v[0], m[p] * v[1], m[p] * v[2]];
        for j in 0..3 {
            lin[j] += mv[j];
        }
        ang[0] += r[1] * mv[2] - r[2] * mv[1];
        ang[1] += r[2] * mv[0] - r[0] * mv[2];
        ang[2] += r[0] * mv[1] - r[1] * mv[0];
        for i in 0..N {
            let ph = &d.modes[i][p];
            modal[i] += ph[0] * mv[0] + ph[1] * mv[1] + ph[2] * mv[2];
        }
    }
    for k in 0..3 {
        out[k] = l[k][0] * lin[0] + l[k][1] * lin[1] + l[k][2] * lin[2];
    }
    // dw/dpsi' = (-s theta, c theta s phi, c theta c phi), dw/dtheta' = (0, c phi, -s phi),
    // dw/dphi' = (1, 0, 0)
    out[3] = -sth * ang[0] + cth * sph * ang[1] + cth * cph * ang[2];
    out[4] = cph * ang[1] - sph * ang[2];
    out[5] = ang[0];
    out[6..6 + N].copy_from_slice(&modal);
}

/// A reproducible input point: angles and rates of order one, modal amplitudes of a few
/// centimetres, masses 5..12 kg.
pub fn sample_inputs(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let nq = 6 + n;
    let mut v = Vec::with_capacity(2 * nq + P_MASSES);
    for k in 0..nq {
        v.push(if k < 3 {
            10.0 * (next() - 0.5)
        } else if k < 6 {
            2.0 * (next() - 0.5)
        } else {
            0.1 * (next() - 0.5)
        });
    }
    for k in 0..nq {
        // rates: 50 m/s scale for the translation, order one for angles and modes
        v.push(if k < 3 {
            50.0 * (next() - 0.5)
        } else {
            next() - 0.5
        });
    }
    for _ in 0..P_MASSES {
        v.push(5.0 + 7.0 * next());
    }
    v
}

// ----- data --------------------------------------------------------------------------------

// Lumped-mass positions and mode shapes of the free-flying flexible body benchmark.
//
// Origin: ../shared/peer-bench/flex_data.json (peer benchmark `models.py`, numpy seed
// 20240601, rounded to two decimals); copied verbatim here as integers in hundredths, so the
// values are the exact rationals n/100 the SymPy baseline uses.

/// Number of lumped masses.
pub const P_MASSES: usize = 8;
/// Number of mode shapes available.
pub const N_MODES_MAX: usize = 8;
/// `POSITIONS[p][j]`: body-axis position of mass p, component j (x, y, z), in cm (1/100 m).
pub const POSITIONS: [[i64; 3]; P_MASSES] = [
    [96, 488, -13],
    [252, -388, -3],
    [-97, 408, 63],
    [37, 48, -66],
    [53, 1273, 95],
    [97, -579, -58],
    [-97, -658, 46],
    [-340, -592, -65],
];
/// `MODES[i][p][j]`: displacement of mass p, component j, per unit modal coordinate eta_i,
/// in hundredths.
pub const MODES: [[[i64; 3]; P_MASSES]; N_MODES_MAX] = [
    [
        [-142, -13, -2],
        [0, -99, -37],
        [65, -71, 55],
        [66, -143, -65],
        [66, 49, 18],
        [-35, 11, 187],
        [-22, 58, -42],
        [-20, 65, -93],
    ],
    [
        [-24, -61, -86],
        [18, 124, 22],
        [-38, -145, 82],
        [21, -63, 86],
        [157, -163, 59],
        [85, 58, 160],
        [63, -90, 380],
        [15, 148, 197],
    ],
    [
        [88, -180, -170],
        [-68, 3, -139],
        [-94, -45, -48],
        [19, 7, -4],
        [-62, -83, -191],
        [127, 20, 37],
        [-172, 75, -9],
        [97, -69, 100],
    ],
    [
        [144, -17, -30],
        [-40, 14, 274],
        [-5, 65, -148],
        [-233, 16, -10],
        [122, -233, 42],
        [-175, 176, 76],
        [-98, 73, 89],
        [12, 154, 97],
    ],
    [
        [-8, -43, 74],
        [-61, -262, -37],
        [-174, 102, 11],
        [59, 117, -3],
        [-2, 45, 239],
        [-21, -42, 13],
        [76, -22, -28],
        [83, 205, 136],
    ],
    [
        [-171, -6, 136],
        [-102, 24, 74],
        [-108, -135, -79],
        [134, -14, 25],
        [-65, -3, -198],
        [-44, 34, -159],
        [0, -16, 82],
        [-260, -14, 33],
    ],
    [
        [-11, 33, -123],
        [183, 102, 37],
        [123, -36, 103],
        [-106, 160, 101],
        [-89, -87, 63],
        [2, 113, -1],
        [21, -3, 6],
        [-76, -117, 58],
    ],
    [
        [30, -157, -45],
        [106, 1, -110],
        [30, -90, -37],
        [126, -169, 31],
        [145, 30, 83],
        [-191, -55, -79],
        [-112, -20, -22],
        [65, -80, 1],
    ],
];
