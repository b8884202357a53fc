//! Dormand–Prince 8(5,3) (DOP853) with its 7th-order dense output.
//!
//! Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., §II.10;
//! coefficients as in Hairer's `dop853.f` (the same values as SciPy's `DOP853`).

#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas; negated comparisons (`!(x > 0.0)`) deliberately reject NaN.

use super::driver::{error_norm, Attempt, Method, OdeRhs, Stepper};
use super::{OdeError, OdeOptions, OdeStats};

/// Explicit adaptive Runge–Kutta method of order 8 (DOP853), with 7th-order dense output.
///
/// The step is controlled by Hairer's combined 5th/3rd-order error estimate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dop853 {
    /// Tolerances and limits.
    pub options: OdeOptions,
}

impl Dop853 {
    /// DOP853 with the given options.
    pub fn new(options: OdeOptions) -> Self {
        Self { options }
    }
}

pub(super) const C: [f64; 16] = [
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    1.0,
    0.1,
    0.2,
    0.7777777777777778,
];
pub(super) const A: [[f64; 16]; 16] = [
    [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ],
    [
        0.05260015195876773,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.0197250569845379,
        0.0591751709536137,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.02958758547680685,
        0.0,
        0.08876275643042054,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.2413651341592667,
        0.0,
        -0.8845494793282861,
        0.924834003261792,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.037037037037037035,
        0.0,
        0.0,
        0.17082860872947386,
        0.12546768756682242,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.037109375,
        0.0,
        0.0,
        0.17025221101954405,
        0.06021653898045596,
        -0.017578125,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.03709200011850479,
        0.0,
        0.0,
        0.17038392571223998,
        0.10726203044637328,
        -0.015319437748624402,
        0.008273789163814023,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.6241109587160757,
        0.0,
        0.0,
        -3.3608926294469414,
        -0.868219346841726,
        27.59209969944671,
        20.154067550477894,
        -43.48988418106996,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.47766253643826434,
        0.0,
        0.0,
        -2.4881146199716677,
        -0.590290826836843,
        21.230051448181193,
        15.279233632882423,
        -33.28821096898486,
        -0.020331201708508627,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        -0.9371424300859873,
        0.0,
        0.0,
        5.186372428844064,
        1.0914373489967295,
        -8.149787010746927,
        -18.52006565999696,
        22.739487099350505,
        2.4936055526796523,
        -3.0467644718982196,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        2.273310147516538,
        0.0,
        0.0,
        -10.53449546673725,
        -2.0008720582248625,
        -17.9589318631188,
        27.94888452941996,
        -2.8589982771350235,
        -8.87285693353063,
        12.360567175794303,
        0.6433927460157636,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.054293734116568765,
        0.0,
        0.0,
        0.0,
        0.0,
        4.450312892752409,
        1.8915178993145003,
        -5.801203960010585,
        0.3111643669578199,
        -0.1521609496625161,
        0.20136540080403034,
        0.04471061572777259,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.056167502283047954,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.25350021021662483,
        -0.2462390374708025,
        -0.12419142326381637,
        0.15329179827876568,
        0.00820105229563469,
        0.007567897660545699,
        -0.008298,
        0.0,
        0.0,
        0.0,
    ],
    [
        0.03183464816350214,
        0.0,
        0.0,
        0.0,
        0.0,
        0.028300909672366776,
        0.053541988307438566,
        -0.05492374857139099,
        0.0,
        0.0,
        -0.00010834732869724932,
        0.0003825710908356584,
        -0.00034046500868740456,
        0.1413124436746325,
        0.0,
        0.0,
    ],
    [
        -0.42889630158379194,
        0.0,
        0.0,
        0.0,
        0.0,
        -4.697621415361164,
        7.683421196062599,
        4.06898981839711,
        0.3567271874552811,
        0.0,
        0.0,
        0.0,
        -0.0013990241651590145,
        2.9475147891527724,
        -9.15095847217987,
        0.0,
    ],
];
pub(super) const B: [f64; 12] = [
    0.054293734116568765,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    0.3111643669578199,
    -0.1521609496625161,
    0.20136540080403034,
    0.04471061572777259,
];
pub(super) const E3: [f64; 13] = [
    -0.18980075407240762,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    -0.42268232132379197,
    -0.1521609496625161,
    0.20136540080403034,
    0.022651792198360825,
    0.0,
];
pub(super) const E5: [f64; 13] = [
    0.01312004499419488,
    0.0,
    0.0,
    0.0,
    0.0,
    -1.2251564463762044,
    -0.4957589496572502,
    1.6643771824549864,
    -0.35032884874997366,
    0.3341791187130175,
    0.08192320648511571,
    -0.022355307863886294,
    0.0,
];
pub(super) const D: [[f64; 16]; 4] = [
    [
        -8.428938276109013,
        0.0,
        0.0,
        0.0,
        0.0,
        0.5667149535193777,
        -3.0689499459498917,
        2.38466765651207,
        2.117034582445028,
        -0.871391583777973,
        2.2404374302607883,
        0.6315787787694688,
        -0.08899033645133331,
        18.148505520854727,
        -9.194632392478356,
        -4.436036387594894,
    ],
    [
        10.427508642579134,
        0.0,
        0.0,
        0.0,
        0.0,
        242.28349177525817,
        165.20045171727028,
        -374.5467547226902,
        -22.113666853125306,
        7.733432668472264,
        -30.674084731089398,
        -9.332130526430229,
        15.697238121770845,
        -31.139403219565178,
        -9.35292435884448,
        35.81684148639408,
    ],
    [
        19.985053242002433,
        0.0,
        0.0,
        0.0,
        0.0,
        -387.0373087493518,
        -189.17813819516758,
        527.8081592054236,
        -11.57390253995963,
        6.8812326946963,
        -1.0006050966910838,
        0.7777137798053443,
        -2.778205752353508,
        -60.19669523126412,
        84.32040550667716,
        11.99229113618279,
    ],
    [
        -25.69393346270375,
        0.0,
        0.0,
        0.0,
        0.0,
        -154.18974869023643,
        -231.5293791760455,
        357.6391179106141,
        93.40532418362432,
        -37.45832313645163,
        104.0996495089623,
        29.8402934266605,
        -43.53345659001114,
        96.32455395918828,
        -39.17726167561544,
        -149.72683625798564,
    ],
];

/// DOP853 work arrays (16 stages, dense-output coefficients).
pub(crate) struct Dop853Stepper {
    n: usize,
    k: Vec<f64>,
    y: Vec<f64>,
    cont: Vec<f64>,
    worst: usize,
}

impl Dop853Stepper {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            k: vec![0.0; 16 * n],
            y: vec![0.0; n],
            cont: vec![0.0; 7 * n],
            worst: 0,
        }
    }

    /// `y = x + h * sum_{j<s} A[s][j] k_j`, then `k_s = f(t + c_s h, y)`.
    #[inline(always)]
    fn stage<R: OdeRhs>(&mut self, rhs: &mut R, s: usize, t: f64, x: &[f64], h: f64) {
        let n = self.n;
        let (done, rest) = self.k.split_at_mut(s * n);
        let y = &mut self.y[..n];
        y.copy_from_slice(&x[..n]);
        for j in 0..s {
            let a = A[s][j];
            if a != 0.0 {
                let ha = h * a;
                for (yi, kj) in y.iter_mut().zip(&done[j * n..(j + 1) * n]) {
                    *yi += ha * kj;
                }
            }
        }
        rhs.eval(t + C[s] * h, y, &mut rest[..n]);
    }
}

impl Dop853Stepper {
    /// The 8th-order step without error estimate: `x_new`, `f_new = f(t + h, x_new)`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step_only<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f: &[f64],
        h: f64,
        x_new: &mut [f64],
        f_new: &mut [f64],
    ) {
        let n = self.n;
        self.k[..n].copy_from_slice(f);
        for s in 1..12 {
            self.stage(rhs, s, t, x, h);
        }
        x_new.copy_from_slice(x);
        for j in 0..12 {
            let b = B[j];
            if b != 0.0 {
                let hb = h * b;
                for (xi, kj) in x_new.iter_mut().zip(&self.k[j * n..(j + 1) * n]) {
                    *xi += hb * kj;
                }
            }
        }
        rhs.eval(t + h, x_new, f_new);
        self.k[12 * n..13 * n].copy_from_slice(f_new);
    }
}

impl Stepper for Dop853Stepper {
    const ERROR_ORDER: f64 = 7.0;

    fn attempt<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        f: &[f64],
        h: f64,
        opts: &OdeOptions,
        x_new: &mut [f64],
        f_new: &mut [f64],
        _stats: &mut OdeStats,
    ) -> Result<Attempt, OdeError> {
        let n = self.n;
        self.step_only(rhs, t, x, f, h, x_new, f_new);
        // Hairer's combined estimate: |h| err5^2 / sqrt(err5^2 + 0.01 err3^2).
        let k = &self.k;
        let comb = |e: &[f64; 13], i: usize| {
            let mut acc = 0.0;
            for j in 0..13 {
                if e[j] != 0.0 {
                    acc += e[j] * k[j * n + i];
                }
            }
            acc
        };
        let (e5, worst) = error_norm(|i| comb(&E5, i), x, x_new, opts);
        let (e3, _) = error_norm(|i| comb(&E3, i), x, x_new, opts);
        self.worst = worst;
        let (e5sq, e3sq) = (e5 * e5, e3 * e3);
        let err = if e5sq == 0.0 && e3sq == 0.0 {
            0.0
        } else {
            h.abs() * e5sq / (e5sq + 0.01 * e3sq).sqrt()
        };
        Ok(Attempt::Error(err))
    }

    fn prepare_dense<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t: f64,
        x: &[f64],
        _f: &[f64],
        h: f64,
        x_new: &[f64],
        f_new: &[f64],
    ) {
        let n = self.n;
        for s in 13..16 {
            self.stage(rhs, s, t, x, h);
        }
        let k = &self.k;
        for i in 0..n {
            let dy = x_new[i] - x[i];
            let f_old = k[i];
            self.cont[i] = dy;
            self.cont[n + i] = h * f_old - dy;
            self.cont[2 * n + i] = 2.0 * dy - h * (f_new[i] + f_old);
            for r in 0..4 {
                let mut acc = 0.0;
                for j in 0..16 {
                    let d = D[r][j];
                    if d != 0.0 {
                        acc += d * k[j * n + i];
                    }
                }
                self.cont[(3 + r) * n + i] = h * acc;
            }
        }
    }

    fn dense(&self, theta: f64, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let mut y = 0.0;
            for (m, r) in (0..7).rev().enumerate() {
                y += self.cont[r * n + i];
                y *= if m % 2 == 0 { theta } else { 1.0 - theta };
            }
            out[i] = x[i] + y;
        }
    }

    fn worst_state(&self) -> usize {
        self.worst
    }
}

impl Method for Dop853 {
    type Stepper = Dop853Stepper;
    const NAME: &'static str = "DOP853";
    fn options(&self) -> &OdeOptions {
        &self.options
    }
    fn stepper(&self, n: usize) -> Dop853Stepper {
        Dop853Stepper::new(n)
    }
}
