//! Figure 2 (Olsen 1999, after McLachlan 1947): the Ince-Strutt chart of Mathieu's equation.
//! Its transition curves are the characteristic values a_r(q), b_r(q); here they are traced by
//! the general machinery (Floquet boundaries of the built-in `mathieu` model in `a` at fixed
//! `q`) and checked against Abramowitz & Stegun and against the reference routine
//! `hamel_num::mathieu`.

use crate::common::{log_multiplier, mathieu, params};
use hamel::analysis::boundary::{boundaries, CrossingDirection};
use hamel::analysis::floquet::FloquetSettings;
use hamel_num::boundary::BoundaryOptions;
use hamel_num::mathieu::{characteristic_value, Characteristic};

/// M. Abramowitz and I. A. Stegun, Handbook of Mathematical Functions (NBS AMS 55, 1964),
/// Table 20.1 "Characteristic values, joining factors, some critical values", q = 1 and 5, to
/// 9 decimals (the same values as `scipy.special.mathieu_a`/`mathieu_b` rounded); tolerance
/// 6e-10 = rounding of the 9th decimal plus 1e-10.
const TABLE_20_1: &[(Characteristic, f64, f64)] = &[
    (Characteristic::A(0), 1.0, -0.455138604),
    (Characteristic::B(1), 1.0, -0.110248817),
    (Characteristic::A(1), 1.0, 1.859108073),
    (Characteristic::B(2), 1.0, 3.917024773),
    (Characteristic::A(2), 1.0, 4.371300983),
    (Characteristic::A(0), 5.0, -5.800046021),
    (Characteristic::B(1), 5.0, -5.790080599),
    (Characteristic::A(1), 5.0, 1.858187542),
    (Characteristic::B(2), 5.0, 2.099460445),
    (Characteristic::A(2), 5.0, 7.449109740),
];

#[test]
fn reference_routine_against_abramowitz_stegun_table_20_1() {
    for &(c, q, v) in TABLE_20_1 {
        let a = characteristic_value(c, q).unwrap();
        assert!(
            (a - v).abs() < 6e-10,
            "{}({q}) = {a:.12}, A&S table 20.1: {v}",
            c.name()
        );
    }
}

/// The Floquet boundaries in `a` at q = 1 and q = 5 are the characteristic values to 1e-9.
#[test]
fn floquet_traced_transition_curves_are_the_characteristic_values() {
    for q in [1.0, 5.0] {
        let s = mathieu(&[("q", q), ("mu", 0.0)]);
        let p = params(&s, &[("q", q)]);
        let settings = FloquetSettings {
            rtol: 1e-13,
            atol: 1e-15,
            ..FloquetSettings::default()
        };
        // spacing 0.005 < the 0.01-wide stable band between a0(5) and b1(5)
        let opts = BoundaryOptions {
            samples: 3001,
            relative_tolerance: 1e-14,
            absolute_tolerance: 1e-14,
            ..BoundaryOptions::default()
        };
        let rep = boundaries(&settings, &s, &[0.0, 0.0], &p, "a", -7.0, 8.0, &opts).unwrap();
        let want: Vec<(Characteristic, f64)> = TABLE_20_1
            .iter()
            .filter(|t| t.1 == q)
            .map(|t| (t.0, t.2))
            .collect();
        assert_eq!(
            rep.crossings.len(),
            want.len(),
            "q = {q}: {:?}",
            rep.crossings
        );
        for (c, (which, table)) in rep.crossings.iter().zip(&want) {
            let exact = characteristic_value(*which, q).unwrap();
            assert!(
                (c.value - exact).abs() < 1e-9,
                "{}({q}): Floquet {:.12} vs recurrence {exact:.12}",
                which.name(),
                c.value
            );
            assert!(
                (c.value - table).abs() < 1.1e-9,
                "{}({q}): Floquet {:.12} vs A&S {table}",
                which.name(),
                c.value
            );
            // a_r bound unstable regions from above as a increases only for r >= 1; b_r from below
            let expect_dir = match which {
                Characteristic::A(_) => CrossingDirection::Restabilising,
                Characteristic::B(_) => CrossingDirection::Destabilising,
            };
            assert_eq!(c.direction, expect_dir, "{}({q})", which.name());
        }
    }
}

/// Damping lifts the tongues off the a axis: at a = 1 the damped principal region starts at
/// q = 2 mu to first order (growth rate q/2 - mu per unit time, A&S 20.2.25 with damping);
/// checked for mu = 0.05 to 1 %.
#[test]
fn damped_principal_region_starts_at_q_two_mu() {
    let mu = 0.05;
    let s = mathieu(&[("a", 1.0), ("mu", mu)]);
    let p = params(&s, &[("a", 1.0), ("mu", mu)]);
    let rep = boundaries(
        &FloquetSettings::default(),
        &s,
        &[0.0, 0.0],
        &p,
        "q",
        0.0,
        0.5,
        &BoundaryOptions::default(),
    )
    .unwrap();
    assert_eq!(rep.crossings.len(), 1, "{:?}", rep.crossings);
    let qc = rep.crossings[0].value;
    assert!((qc - 2.0 * mu).abs() < 0.01 * 2.0 * mu, "q_crit = {qc}");
    // and the undamped system is unstable there at once (inside the tongue)
    let s0 = mathieu(&[("a", 1.0)]);
    assert!(log_multiplier(&s0, &[("q", 0.5 * qc), ("mu", 0.0)]) > 0.0);
    assert!(log_multiplier(&s0, &[("q", 0.5 * qc), ("mu", mu)]) < 0.0);
}
