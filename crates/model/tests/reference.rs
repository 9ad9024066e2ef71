//! Reference values of docs/model.md section 4 and what the stability analysis must do
//! with them: accuracy before and after polishing, the N^-2 convergence of
//! the rightmost root, spurious surface modes, and the smallest N.

use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::stability::{
    RootKind, Stability, StabilityOptions, StabilityStatus, Workspace,
};
use drillsweep_model::{Model, Params};

fn analyze(p: Params, n: usize) -> (Stability, Workspace, Model) {
    let m = Model::with_modes(p, n).unwrap();
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&m, &StabilityOptions::default());
    (s, ws, m)
}

fn point(w0: f64, omega0: f64) -> Params {
    Params {
        w0,
        omega0,
        ..Params::default()
    }
}

/// docs/model.md's table: (W0, Omega0, rightmost re, rightmost im), printed to 6 decimals.
const REFERENCE: [(f64, f64, f64, f64); 3] = [
    (30e3, 9.425, -0.051701, 2.185860),
    (20e3, 31.416, -0.044315, 2.256036),
    (30e3, 4.0, 3.586225, 19.028099),
];

#[test]
fn rightmost_roots_match_the_reference_table_after_polishing() {
    for &(w0, om, re, im) in &REFERENCE {
        let (s, _, m) = analyze(point(w0, om), 16);
        assert_eq!(s.status, StabilityStatus::Converged);
        let r = s.rightmost.unwrap();
        assert!(r.verified);
        // Agrees with the table to its printed digits...
        assert!(
            (r.re - re).abs() <= 5e-7 && (r.im - im).abs() <= 5e-7,
            "({w0}, {om}): {} {}",
            r.re,
            r.im
        );
        // ...and is a root of det Delta to round-off: Newton from it moves it < 1e-10.
        let cm = CharMatrix::new(&m);
        let again = cm.newton(C64::new(r.re, r.im), 1e-15, 20, 1.0);
        assert!(again.converged);
        assert!((again.root - C64::new(r.re, r.im)).norm() < 1e-10);
        assert!(r.residual < 1e-12, "residual {}", r.residual);
        assert_eq!(s.spectral_abscissa, r.re);
        assert_eq!(s.stable, re < 0.0);
        assert_eq!(s.n_unstable, if re < 0.0 { 0 } else { 2 });
    }
}

#[test]
fn rightmost_roots_match_the_reference_table_before_polishing() {
    // The Galerkin eigenvalue itself, at N = 16, for the two slow-mode points.
    for &(w0, om, re, im) in &REFERENCE[..2] {
        let (s, _, _) = analyze(point(w0, om), 16);
        let r = s.rightmost.unwrap();
        assert!(
            (r.galerkin_re - re).abs() < 1e-6 + 5e-7,
            "{}",
            r.galerkin_re
        );
        assert!(
            (r.galerkin_im - im).abs() < 1e-6 + 5e-7,
            "{}",
            r.galerkin_im
        );
        assert!(r.error < 1e-6, "error {}", r.error);
    }
    // The third point's root is a fast regenerative mode (|l tau0| ~ 5): at N = 16 the
    // Galerkin value is 9.2e-3 away, and it closes in at the N^-2 rate.
    let (s16, _, _) = analyze(point(30e3, 4.0), 16);
    let (s32, _, _) = analyze(point(30e3, 4.0), 32);
    let (e16, e32) = (s16.rightmost.unwrap().error, s32.rightmost.unwrap().error);
    assert!(e16 < 1e-2, "{e16}");
    assert!((3.5..4.5).contains(&(e16 / e32)), "ratio {}", e16 / e32);
}

#[test]
fn rightmost_root_converges_like_n_minus_2() {
    let errs: Vec<f64> = [4, 8, 16, 32]
        .iter()
        .map(|&n| analyze(point(30e3, 9.425), n).0.rightmost.unwrap().error)
        .collect();
    for w in errs.windows(2) {
        let rate = (w[0] / w[1]).log2();
        assert!((1.7..2.6).contains(&rate), "errors {errs:?}, rate {rate}");
    }
    assert!(errs[1] < 2e-6, "about 1e-6 at N = 8: {}", errs[1]);
}

#[test]
fn spurious_surface_modes_are_flagged_at_n64() {
    let (s, ws, _) = analyze(point(30e3, 9.425), 64);
    let near: Vec<_> = ws
        .roots()
        .iter()
        .filter(|r| (r.galerkin_re + 1.2).abs() < 0.1 && (r.galerkin_im.abs() - 1724.0).abs() < 2.0)
        .collect();
    assert_eq!(near.len(), 2, "the pair near -1.2 +/- 1724 i");
    for r in near {
        assert!(!r.verified);
        assert_eq!(r.kind, RootKind::Surface);
        assert!(r.error > 10.0);
    }
    let rm = s.rightmost.unwrap();
    assert!(rm.verified && (rm.re - -0.051701).abs() < 5e-7);
    // Every verified root is physical, and every fast unverified one is a surface mode.
    for r in ws.roots() {
        if r.verified {
            assert_ne!(r.kind, RootKind::Surface, "{r:?}");
        }
        if !r.verified && r.im.abs() > 500.0 {
            assert_eq!(r.kind, RootKind::Surface, "{r:?}");
        }
    }
}

#[test]
fn spurious_roots_right_of_the_physical_do_not_set_the_abscissa() {
    // With strong torsional damping and N = 400 the spurious surface modes (about
    // -0.22 +/- 11212 i) lie right of every true root (-0.381 +/- 27.8 i).
    let mut p = point(30e3, 9.425);
    p.kappa = 0.5;
    let (s, ws, _) = analyze(p, 400);
    let first = ws.roots()[0];
    assert!(!first.verified && first.re > -0.3, "{first:?}");
    assert!(
        (s.spectral_abscissa - -0.381165).abs() < 1e-5,
        "{}",
        s.spectral_abscissa
    );
    assert!(s.stable);
}

#[test]
fn one_and_two_modes_still_give_a_verdict() {
    for n in [1, 2] {
        let (s, ws, _) = analyze(point(30e3, 9.425), n);
        assert_eq!(ws.roots().len(), n + 4);
        assert_eq!(s.status, StabilityStatus::Converged);
        let r = s.rightmost.unwrap();
        assert!((r.re - -0.051701).abs() < 5e-7, "N = {n}: {r:?}");
        assert!(r.error < 1e-3);
        assert!(s.stable);
    }
    // N = 2 already sees the regenerative instability at Omega0 = 4 (2.33 + 21.4 i,
    // 2.15 from the true root): it must be verified, not called spurious, so that the
    // verdict is not a false `stable`.
    let (s, _, _) = analyze(point(30e3, 4.0), 2);
    assert!(!s.stable);
    assert!((s.spectral_abscissa - 3.586225).abs() < 5e-7);
}

#[test]
fn labels_follow_the_eigenvector() {
    // The slow mode at the default parameters is torsional.
    let (s, _, _) = analyze(point(30e3, 9.425), 16);
    assert_eq!(s.rightmost.unwrap().kind, RootKind::Torsional);
    // With a very stiff torsional spring the regenerative mode becomes axial.
    let mut p = point(30e3, 4.0);
    p.kt = 1e6;
    let (_, ws, _) = analyze(p, 16);
    let axial = ws
        .roots()
        .iter()
        .filter(|r| r.verified && r.kind == RootKind::Axial)
        .count();
    assert!(axial >= 2, "{:?}", ws.roots());
}

#[test]
fn workspace_reuse_is_deterministic() {
    let m1 = Model::with_modes(point(30e3, 4.0), 16).unwrap();
    let m2 = Model::with_modes(point(20e3, 31.416), 16).unwrap();
    let mut ws = Workspace::new(16);
    let o = StabilityOptions::default();
    let a = ws.analyze(&m1, &o);
    let ra = ws.roots().to_vec();
    ws.analyze(&m2, &o);
    let b = ws.analyze(&m1, &o);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(format!("{ra:?}"), format!("{:?}", ws.roots()));
}
