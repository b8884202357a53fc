//! Flutter and divergence of the 2-DOF quasi-steady typical section of the peer benchmark
//! (../shared/peer-bench/flutter.py; figures from BASELINE.md §4: numpy sweep of
//! 10 000 airspeeds U = i·4/10000, "first unstable 0.9380, interpolated 0.9376, ω = 0.9411";
//! steady aerodynamics "1.8428 (interp. 1.8424), ω = 0.5567"; quasi-steady without apparent
//! mass "1.7096 (interp. 1.7093), ω = 0.7645"; divergence "2.8284").
//!
//! Divergence in closed form: at λ = 0, det A = det(M⁻¹K(U)) = 0 with
//! K(U) = K0 + U² K2 = [[k_h, U² c_lα ρ b], [0, k_θ − U² c_lα ρ b² (½ + a)]], so
//! `U_D = sqrt(k_θ / (c_lα ρ b² (½ + a))) = b ω_θ sqrt(π μ r² / (c_lα (½ + a)))`
//! = sqrt(π·20·0.24 / (2π·0.3)) = sqrt(8) = 2.828427… (independent of the damping and mass).

// index loops mirror the matrix formulas being checked
#![allow(clippy::needless_range_loop)]

mod lin_models;

use faer::Par;
use hamel_num::boundary::{
    find_boundaries, BoundaryKind, BoundaryOptions, Direction, LinearStability,
};
use hamel_num::linalg::{eigenvalues, HessenbergQr};
use hamel_num::linearize::LinearizeOptions;
use hamel_num::sweep::{eigenvalue_sweep, eigenvalue_sweep_of_matrix, ParamRange};
use hamel_num::Dynamics;
use lin_models::{Aero, TypicalSection};

#[test]
fn state_matrix_of_the_model_equals_the_hand_built_one() {
    let ts = TypicalSection::new(Aero::QuasiSteady);
    let lin = hamel_num::linearize::linearize(
        &ts,
        0.0,
        &[0.0; 4],
        &[0.7],
        &["U"],
        &LinearizeOptions::default(),
    )
    .unwrap();
    let mut a = [0.0; 16];
    ts.state_matrix(0.7, &mut a);
    for k in 0..16 {
        assert!((lin.a.data[k] - a[k]).abs() < 1e-9, "entry {k}");
    }
    assert_eq!(ts.state_names()[1], "theta");
}

#[test]
fn flutter_and_divergence_of_the_quasi_steady_section() {
    let ts = TypicalSection::new(Aero::QuasiSteady);
    let ind = LinearStability::new(&ts, &[0.0; 4], &[0.0], "U").unwrap();
    let r = find_boundaries(&ind, 0.05, 4.0, &BoundaryOptions::default()).unwrap();
    let flutter: Vec<_> = r
        .boundaries
        .iter()
        .filter(|b| b.kind == BoundaryKind::Flutter)
        .collect();
    let div: Vec<_> = r
        .boundaries
        .iter()
        .filter(|b| b.kind == BoundaryKind::Divergence)
        .collect();
    // flutter: first destabilising crossing; figures' precision (4 digits; the numpy sweep step is 4e-4)
    let f = flutter[0];
    assert_eq!(f.direction, Direction::Destabilising);
    assert!(r.boundaries[0].kind == BoundaryKind::Flutter, "{r:#?}");
    assert!((f.value - 0.9376).abs() < 4e-4, "U_F = {}", f.value);
    assert!(
        f.value > 0.9376 - 4e-4 && f.value <= 0.9380,
        "between the bracketing figures"
    );
    assert!(
        (f.frequency_rad_s.unwrap() - 0.9411).abs() < 1e-3,
        "ω_F = {:?}",
        f.frequency_rad_s
    );
    // divergence: closed form to 1e-8 relative
    let ud = TypicalSection::divergence_speed();
    assert!((ud - 8f64.sqrt()).abs() < 1e-15);
    assert_eq!(div.len(), 1, "{r:#?}");
    assert!(
        (div[0].value - ud).abs() <= 1e-8 * ud,
        "U_D = {} vs {ud}",
        div[0].value
    );
    assert!((div[0].value - 2.8284).abs() < 1e-4);
    eprintln!("{r:#?}");
}

#[test]
fn steady_aerodynamics_coalescence_flutter() {
    let ts = TypicalSection::new(Aero::Steady);
    let mut ind = LinearStability::new(&ts, &[0.0; 4], &[0.0], "U").unwrap();
    // undamped below flutter: roots on the imaginary axis up to round-off; shift the metric as
    // the peer script does (λ − 1e-9) so round-off cannot flip its sign
    ind.growth_offset = 1e-9;
    let r = find_boundaries(&ind, 0.05, 2.5, &BoundaryOptions::default()).unwrap();
    let f = &r.boundaries[0];
    assert_eq!(f.kind, BoundaryKind::Flutter, "{r:#?}");
    assert_eq!(f.channels.len(), 2);
    // the sampled figures bracket it: 1.8424 (interp.) ≤ U_F ≤ 1.8428 (first unstable)
    assert!(
        f.value >= 1.8424 - 1e-4 && f.value <= 1.8428,
        "U_F = {}",
        f.value
    );
    assert!(
        (f.frequency_rad_s.unwrap() - 0.5567).abs() < 1e-3,
        "{:?}",
        f.frequency_rad_s
    );
}

#[test]
fn sweep_reproduces_the_peer_first_unstable_speed() {
    // the same 10 000-point sweep as flutter.py, through the Dynamics (central differences)
    // and through the hand-built matrix, both with the Hessenberg–QR kernel
    let ts = TypicalSection::new(Aero::QuasiSteady);
    let range = ParamRange::new(4.0 / 10000.0, 4.0, 10000);
    let s = eigenvalue_sweep(
        &ts,
        &[0.0; 4],
        &[0.0],
        "U",
        &range,
        &LinearizeOptions::default(),
        None,
    )
    .unwrap();
    let d = eigenvalue_sweep_of_matrix("U", 4, &range, |u, a| ts.state_matrix(u, a), None).unwrap();
    let first = |g: &[f64]| g.iter().position(|&r| r > 0.0).unwrap();
    let i = first(&s.max_growth_rate);
    assert_eq!(i, first(&d.max_growth_rate));
    assert!(
        (s.values[i] - 0.9380).abs() < 1e-12,
        "first unstable U = {}",
        s.values[i]
    );
    let (u0, u1, r0, r1) = (
        s.values[i - 1],
        s.values[i],
        s.max_growth_rate[i - 1],
        s.max_growth_rate[i],
    );
    let interp = u0 - r0 * (u1 - u0) / (r1 - r0);
    assert!((interp - 0.9376).abs() < 5e-5, "interpolated {interp}");
    // every point agrees with faer's general eigenvalue solver
    let mut qr = HessenbergQr::new(4);
    let (mut re, mut im) = ([0.0; 4], [0.0; 4]);
    let mut sweeps = 0;
    for k in (0..10000).step_by(97) {
        let mut a = [0.0; 16];
        ts.state_matrix(range.value(k), &mut a);
        let mut f = eigenvalues(&a, 4, Par::Seq).unwrap();
        f.sort_by(|x, y| hamel_num::modes::eigenvalue_order(*x, *y));
        qr.eigenvalues(&a, &mut re, &mut im).unwrap();
        sweeps += qr.last_sweeps;
        for (z, w) in d.at(k).iter().zip(&f) {
            assert!(
                (z.re - w.re).abs() < 1e-10 && (z.im - w.im).abs() < 1e-10,
                "U = {}",
                range.value(k)
            );
        }
    }
    // 104 matrices; a 4x4 needs a handful of double-shift sweeps (diagnostic, and a bound
    // that would catch a shift strategy that stopped converging quadratically)
    let mean = sweeps as f64 / 104.0;
    eprintln!("mean QR sweeps per 4x4 matrix: {mean}");
    assert!(mean < 12.0, "{mean}");
}

#[test]
fn quasi_steady_without_apparent_mass() {
    let ts = TypicalSection::new(Aero::QuasiSteadyNoApparentMass);
    let ind = LinearStability::new(&ts, &[0.0; 4], &[0.0], "U").unwrap();
    let r = find_boundaries(&ind, 0.05, 4.0, &BoundaryOptions::default()).unwrap();
    let f = &r.boundaries[0];
    assert_eq!(f.kind, BoundaryKind::Flutter, "{r:#?}");
    assert_eq!(f.direction, Direction::Destabilising);
    // figures' precision: first unstable 1.7096 on a 4e-4 grid, interpolated 1.7093
    assert!(
        f.value > 1.7096 - 4e-4 && f.value <= 1.7096,
        "U_F = {}",
        f.value
    );
    assert!((f.value - 1.7093).abs() < 1e-4, "U_F = {}", f.value);
    assert!((f.frequency_rad_s.unwrap() - 0.7645).abs() < 1e-3);
    // the divergence speed does not depend on the aerodynamic damping or mass
    let d: Vec<_> = r
        .boundaries
        .iter()
        .filter(|b| b.kind == BoundaryKind::Divergence)
        .collect();
    assert_eq!(d.len(), 1, "{r:#?}");
    let ud = TypicalSection::divergence_speed();
    assert!((d[0].value - ud).abs() <= 1e-8 * ud);
}
