//! The example model `examples/pitch-plunge.toml` (a typical section with an added lag state and
//! a flap input), written from the model-file reference alone, and its case file: simulated,
//! linearised (A and B), trimmed, swept — each checked against the hand-written equations of
//! the typical section or a closed form.

use hamel::analysis::linearize::linearize;
use hamel::analysis::trim::{trim, TrimSettings};
use hamel::case::Case;
use hamel::session::{ModelSpec, Session};
use hamel_num::{Dynamics, Jacobian};
use std::path::{Path, PathBuf};

fn model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/pitch-plunge.toml")
}

fn session(set: &[(&str, f64)]) -> Session {
    let mut spec = ModelSpec::new(model_path().display().to_string());
    spec.set = set.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    Session::load(&spec).expect("the example model loads")
}

/// The model's values in SI (x_c is given in cm, K_h in kN/m).
struct P {
    m: f64,
    ic: f64,
    xc: f64,
    kh: f64,
    ka: f64,
    ch: f64,
    ca: f64,
    b: f64,
    s: f64,
    e: f64,
    cla: f64,
    cld: f64,
    cmd: f64,
    clag: f64,
    rho: f64,
    u: f64,
    g: f64,
}

fn values(s: &Session) -> P {
    let v = |n: &str| s.params[s.param_index(n).unwrap()];
    P {
        m: v("m"),
        ic: v("I_c"),
        xc: v("x_c"),
        kh: v("K_h"),
        ka: v("K_a"),
        ch: v("c_h"),
        ca: v("c_a"),
        b: v("b"),
        s: v("S"),
        e: v("e"),
        cla: v("CL_a"),
        cld: v("CL_d"),
        cmd: v("Cm_d"),
        clag: v("c_lag"),
        rho: v("rho"),
        u: v("U"),
        g: v("g"),
    }
}

/// The typical-section equations by hand: [m, m x_c; m x_c, I_c + m x_c²] [h''; α''] =
/// [−K_h h − c_h h' + m g − L; −K_a α − c_a α' + m g x_c + e L + q S 2b Cm_d δ],
/// L = q S CL_a Γ, Γ' = (α + h'/U + CL_d/CL_a δ − Γ) U/(c_lag b).
fn by_hand(p: &P, x: &[f64], delta: f64) -> Vec<f64> {
    let (h, a, hd, ad, gam) = (x[0], x[1], x[2], x[3], x[4]);
    let q = 0.5 * p.rho * p.u * p.u;
    let lift = q * p.s * p.cla * gam;
    let f1 = -p.kh * h - p.ch * hd + p.m * p.g - lift;
    let f2 =
        -p.ka * a - p.ca * ad + p.m * p.g * p.xc + p.e * lift + q * p.s * 2.0 * p.b * p.cmd * delta;
    let (m11, m12, m22) = (p.m, p.m * p.xc, p.ic + p.m * p.xc * p.xc);
    let det = m11 * m22 - m12 * m12;
    let hdd = (m22 * f1 - m12 * f2) / det;
    let add = (m11 * f2 - m12 * f1) / det;
    let gd = (a + hd / p.u + p.cld / p.cla * delta - gam) * p.u / (p.clag * p.b);
    vec![hd, ad, hdd, add, gd]
}

#[test]
fn units_convert_and_the_state_has_the_lag() {
    let s = session(&[]);
    let p = values(&s);
    assert_eq!(p.xc, 0.1, "x_c = 10 cm");
    assert_eq!(p.kh, 20_000.0, "K_h = 20 kN/m");
    assert_eq!(s.state_names(), ["h", "alpha", "h'", "alpha'", "Gamma"]);
    assert_eq!(s.compiled.input_names(), ["delta"]);
}

/// The compiled right-hand side is the hand-written one at arbitrary states and inputs; the
/// exact A and B agree with central differences of it.
#[test]
fn right_hand_side_a_and_b_match_the_hand_written_section() {
    let s = session(&[]);
    let p = values(&s);
    let kd = s.param_index("delta").unwrap();
    let mut rng = hamel_num::random::SplitMix64::new(42);
    for _ in 0..20 {
        let x: Vec<f64> = (0..5).map(|_| rng.uniform(-0.2, 0.2)).collect();
        let delta = rng.uniform(-0.1, 0.1);
        let mut pv = s.params.clone();
        pv[kd] = delta;
        let got = s.compiled.rhs(0.0, &x, &pv);
        let want = by_hand(&p, &x, delta);
        for i in 0..5 {
            assert!(
                (got[i] - want[i]).abs() < 1e-10 * (1.0 + want[i].abs()),
                "x'[{i}]: {} vs {}",
                got[i],
                want[i]
            );
        }
        let ss = linearize(&s, &x, &pv).unwrap();
        for k in 0..6 {
            let (mut up, mut dn) = (x.clone(), x.clone());
            let (mut pu, mut pd) = (pv.clone(), pv.clone());
            let h = 1e-6;
            if k < 5 {
                up[k] += h;
                dn[k] -= h;
            } else {
                pu[kd] += h;
                pd[kd] -= h;
            }
            let (fu, fd) = (by_hand(&p, &up, pu[kd]), by_hand(&p, &dn, pd[kd]));
            for i in 0..5 {
                let fdiff = (fu[i] - fd[i]) / (2.0 * h);
                let exact = if k < 5 { ss.a[i * 5 + k] } else { ss.b[i] };
                assert!(
                    (exact - fdiff).abs() < 1e-5 * (1.0 + fdiff.abs()),
                    "d x'[{i}] / d{k}: {exact} vs {fdiff}"
                );
            }
        }
        // and the Jacobian trait gives the same A
        let mut a = vec![0.0; 25];
        s.compiled.jacobian_into(0.0, &x, &pv, &mut a);
        assert_eq!(a, ss.a);
    }
}

/// Trim at zero pitch by flap: moment balance −m g x_c = q S δ (e CL_d + 2b Cm_d), then
/// Γ = CL_d/CL_a δ and K_h h = m g − q S CL_d δ (closed forms of the equations above).
#[test]
fn flap_trim_at_zero_pitch_matches_the_closed_form() {
    let s = session(&[]);
    let p = values(&s);
    let x0 = s.initial_state(&[]).unwrap();
    let st = TrimSettings {
        free: vec!["h".into(), "Gamma".into(), "delta".into()],
        targets: vec![],
    };
    let rep = trim(&s, &x0, &s.params, &st).unwrap();
    let q = 0.5 * p.rho * p.u * p.u;
    let delta = -p.m * p.g * p.xc / (q * p.s * (p.e * p.cld + 2.0 * p.b * p.cmd));
    let gamma = p.cld / p.cla * delta;
    let h = (p.m * p.g - q * p.s * p.cld * delta) / p.kh;
    let got = |n: &str| rep.solution.get(n).unwrap();
    assert!(
        (got("delta") - delta).abs() < 1e-9 * delta.abs(),
        "{} vs {delta}",
        got("delta")
    );
    assert!((got("Gamma") - gamma).abs() < 1e-9 * gamma.abs());
    assert!((got("h") - h).abs() < 1e-9 * h.abs());
    assert!((delta - 0.0333673).abs() < 1e-6);
    // an impossible target (pitch rate at a fixed non-zero alpha') is named
    let x1 = s.initial_state(&[("alpha'".into(), 1.0)]).unwrap();
    let e = trim(&s, &x1, &s.params, &st).unwrap_err().to_string();
    assert!(e.contains("alpha'"), "{e}");
}

/// Every boundary in U, each root tracked by its own order statistic: the flutter does not hide
/// the divergence behind it, which is at the closed form U_D = sqrt(2 K_a / (rho S CL_a e))
/// (static: the lag does not enter) to 1e-8.
#[test]
fn flutter_does_not_hide_the_divergence() {
    use hamel::analysis::boundary::{boundaries, CrossingKind};
    use hamel::analysis::modes::ModesSettings;
    let s = session(&[("g", 0.0)]);
    let p = values(&s);
    let x0 = s.initial_state(&[]).unwrap();
    let rep = boundaries(
        &ModesSettings::default(),
        &s,
        &x0,
        &s.params,
        "U",
        5.0,
        120.0,
        &hamel_num::boundary::BoundaryOptions::default(),
    )
    .unwrap();
    let kinds: Vec<CrossingKind> = rep.crossings.iter().map(|c| c.kind).collect();
    assert_eq!(
        kinds,
        [CrossingKind::Flutter, CrossingKind::Divergence],
        "{:?}",
        rep.crossings
    );
    let ud = (2.0 * p.ka / (p.rho * p.s * p.cla * p.e)).sqrt();
    assert!(
        (rep.crossings[1].value - ud).abs() < 1e-8 * ud,
        "{} vs {ud}",
        rep.crossings[1].value
    );
    assert!(rep.crossings[0].value < ud);
    assert!(rep.json()["resolution"].as_f64().unwrap() > 0.0);
}

/// The case file runs every analysis (modes, sweep, boundary, simulation, trim with A and B).
#[test]
fn the_case_file_runs() {
    let case_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/pitch-plunge.case.toml");
    let case = Case::from_path(&case_path).unwrap();
    let out = std::env::temp_dir().join(format!("hamel-example-pp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let sum = case.run(&out, false, &|_| None).unwrap();
    assert_eq!(sum.derivations, 1);
    for f in [
        "modes-40.json",
        "speed-sweep.csv",
        "boundaries.json",
        "response.csv",
        "trim.json",
        "trim-state-space.json",
        "trim-state-space-B.csv",
        "model-pitch-plunge.toml",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let trim_row = sum.rows.iter().find(|r| r.name == "trim").unwrap();
    assert!(
        trim_row.result.contains("delta = 0.0333673 rad"),
        "{}",
        trim_row.result
    );
    let _ = std::fs::remove_dir_all(&out);
}
