//! Mode tracking of a three-degree-of-freedom system through a veering and a crossing, against
//! the closed-form eigenvalues and eigenvectors.
//!
//! Unit masses; `x1` and `x2` are grounded by springs `k1` (swept) and `k2`, and joined by a
//! spring `c`; `x3` is grounded by `k3` and uncoupled:
//!
//! ```text
//!     x1'' = −(k1 + c) x1 + c x2,   x2'' = c x1 − (k2 + c) x2,   x3'' = −k3 x3
//! ```
//!
//! The coupled pair has `ω±² = (k1 + k2 + 2c)/2 ± √(((k1 − k2)/2)² + c²)` with displacement
//! shapes `(c, k1 + c − ω²)`: as `k1` passes `k2` the two branches veer (closest approach
//! `2c`) and exchange shapes (x1-like becomes x2-like and back). The upper branch then crosses
//! `ω3² = k3` exactly (no coupling), at `k1 ≈ 2.889` for the values here. Tracking must follow
//! each continuous branch: every tracked slot keeps its closed-form eigenvalue (1e-7 rad/s) and
//! the shape of its family (MAC ≥ 0.9999 against the closed-form shape), while a tracker that
//! kept the frequency order would swap the `x3` mode with the upper branch at the crossing
//! (checked below: the frequency rank of `x3` changes along the sweep).

use hamel_num::linalg::Complex;
use hamel_num::sweep::{modes_sweep, ModesSweepOptions, ParamRange};
use hamel_num::track::mac;
use hamel_num::Dynamics;

struct VeerAndCross;

impl Dynamics for VeerAndCross {
    fn nstates(&self) -> usize {
        6
    }
    fn nparams(&self) -> usize {
        4
    }
    fn rhs_into(&self, _t: f64, x: &[f64], p: &[f64], dx: &mut [f64]) {
        let (k1, k2, k3, c) = (p[0], p[1], p[2], p[3]);
        dx[..3].copy_from_slice(&x[3..]);
        dx[3] = -(k1 + c) * x[0] + c * x[1];
        dx[4] = c * x[0] - (k2 + c) * x[1];
        dx[5] = -k3 * x[2];
    }
    fn state_names(&self) -> Vec<String> {
        ["x1", "x2", "x3", "x1'", "x2'", "x3'"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn param_names(&self) -> Vec<String> {
        ["k1", "k2", "k3", "c"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
}

const K2: f64 = 2.0;
const K3: f64 = 3.0;
const C: f64 = 0.1;

/// The three branches: lower and upper of the coupled pair, and the uncoupled `x3`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Branch {
    Lower,
    Upper,
    X3,
}

/// Closed form: `(ω (rad/s), displacement shape)` of a branch at `k1`.
fn closed_form(branch: Branch, k1: f64) -> (f64, [f64; 3]) {
    let mean = (k1 + K2 + 2.0 * C) / 2.0;
    let half_gap = (((k1 - K2) / 2.0).powi(2) + C * C).sqrt();
    let pair = |w2: f64| (w2.sqrt(), [C, k1 + C - w2, 0.0]);
    match branch {
        Branch::Lower => pair(mean - half_gap),
        Branch::Upper => pair(mean + half_gap),
        Branch::X3 => (K3.sqrt(), [0.0, 0.0, 1.0]),
    }
}

fn displacement(shape: &[Complex]) -> Vec<Complex> {
    shape[..3].to_vec()
}

fn real(v: [f64; 3]) -> Vec<Complex> {
    v.iter().map(|&x| Complex::new(x, 0.0)).collect()
}

#[test]
fn tracking_follows_a_veering_and_a_crossing_in_three_degrees_of_freedom() {
    // 61 values, none at the crossing k1 ≈ 2.889 (closest |ω+² − k3| below is 4e-3)
    let range = ParamRange::new(1.013, 4.0, 61);
    let s = modes_sweep(
        &VeerAndCross,
        &[0.0; 6],
        &[1.0, K2, K3, C],
        "k1",
        &range,
        &ModesSweepOptions::default(),
        None,
    )
    .unwrap();
    assert_eq!(s.points.len(), 61);
    let ks = range.values();
    for &k1 in &ks {
        let (w, _) = closed_form(Branch::Upper, k1);
        assert!(
            (w * w - K3).abs() > 1e-3,
            "k1 = {k1} too close to the crossing"
        );
    }
    // the branch of each slot, from its shape at the first point
    let first = &s.points[0];
    let branch_of: Vec<Branch> = first
        .modes
        .iter()
        .map(|m| {
            let d = displacement(&m.shape);
            [Branch::Lower, Branch::Upper, Branch::X3]
                .into_iter()
                .max_by(|a, b| {
                    let ma = mac(&d, &real(closed_form(*a, ks[0]).1));
                    let mb = mac(&d, &real(closed_form(*b, ks[0]).1));
                    ma.total_cmp(&mb)
                })
                .unwrap()
        })
        .collect();
    for b in [Branch::Lower, Branch::Upper, Branch::X3] {
        assert_eq!(
            branch_of.iter().filter(|x| **x == b).count(),
            2,
            "{branch_of:?}"
        );
    }
    let sign: Vec<f64> = first
        .modes
        .iter()
        .map(|m| m.eigenvalue.im.signum())
        .collect();
    for (k, pt) in s.points.iter().enumerate() {
        let k1 = ks[k];
        for (j, m) in pt.modes.iter().enumerate() {
            let (w, shape) = closed_form(branch_of[j], k1);
            assert!(
                m.eigenvalue.re.abs() < 1e-7 && (m.eigenvalue.im.abs() - w).abs() < 1e-7,
                "k1 = {k1}: slot {j} ({:?}) has λ = {:?}, closed form ±{w}i",
                branch_of[j],
                m.eigenvalue
            );
            assert_eq!(
                m.eigenvalue.im.signum(),
                sign[j],
                "k1 = {k1}: slot {j} switched to the conjugate"
            );
            let fit = mac(&displacement(&m.shape), &real(shape));
            assert!(
                fit > 0.9999,
                "k1 = {k1}: slot {j} ({:?}) MAC {fit} with its closed-form shape",
                branch_of[j]
            );
        }
    }
    // the branches did exchange shapes through the veering (x1-like ↔ x2-like) ...
    let e1 = real([1.0, 0.0, 0.0]);
    let e2 = real([0.0, 1.0, 0.0]);
    let slot = |b: Branch| branch_of.iter().position(|x| *x == b).unwrap();
    let (lo, up) = (slot(Branch::Lower), slot(Branch::Upper));
    let last = s.points.last().unwrap();
    assert!(mac(&displacement(&first.modes[lo].shape), &e1) > 0.99);
    assert!(mac(&displacement(&last.modes[lo].shape), &e2) > 0.99);
    assert!(mac(&displacement(&first.modes[up].shape), &e2) > 0.99);
    assert!(mac(&displacement(&last.modes[up].shape), &e1) > 0.99);
    // ... and the upper branch crossed x3, so the frequency rank of x3 changed: ordering by
    // frequency instead of tracking would have failed the checks above
    let rank_of_x3 = |pt: &hamel_num::modes::ModesResult| {
        let x3 = slot(Branch::X3);
        let w3 = pt.modes[x3].eigenvalue.im.abs();
        pt.modes
            .iter()
            .filter(|m| m.eigenvalue.im > 0.0 && m.eigenvalue.im < w3 - 1e-9)
            .count()
    };
    assert_eq!(rank_of_x3(first), 2, "x3 highest at the start");
    assert_eq!(rank_of_x3(last), 1, "x3 in the middle at the end");
}
