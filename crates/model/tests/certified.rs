//! Certified stability verdicts against independent references.
//!
//! - The number of characteristic roots right of the tolerance by the crossing-delay
//!   count (`common::crossing_count`): with the coefficients frozen,
//!   `det Delta = P(l) - Q(l) exp(-l tau0)` with `P = p_x p_t + mix`, `Q = mix`. At `tau0 = 0` it is
//!   `p_x p_t`, whose roots are all stable, and roots enter or leave the right
//!   half-plane only through `l = i omega` with `|P(i omega)| = |Q(i omega)|` (a
//!   quartic in `omega^2`, roots by faer's eigenvalues of its companion matrix), at the
//!   delays where `exp(-i omega tau) = P / Q`, to the right when `|P|^2 - |Q|^2`
//!   increases there (Cooke and van den Driessche 1986). Polynomial roots and phases:
//!   no contour, no Newton.
//! - The root locations by a Chebyshev pseudospectral discretisation of the delay
//!   equation's infinitesimal generator (first-order form in `(x, v, theta, w)`; Breda,
//!   Maset and Vermiglio 2005), eigenvalues by faer, with enough nodes for `|l| < R`.

mod common;
use common::crossing_count;
use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::stability::{
    RootSource, Stability, StabilityMethod, StabilityOptions, StabilityStatus, Workspace,
};
use drillsweep_model::{Model, Params};
use faer::Mat;
use proptest::prelude::*;
use std::f64::consts::PI;

/// Eigenvalues of the Chebyshev collocation of the delay equation's generator with
/// `k + 1` nodes on `[-tau0, 0]`.
fn pseudospectral(p: &Params, k: usize) -> Vec<C64> {
    let d = p.derived();
    let tau = d.tau0;
    let kd = d.k_torque * d.d0 / (2.0 * PI);
    // u' = A0 u(t) + A1 u(t - tau), u = (x, v, theta, w).
    let mut a0 = [[0.0; 4]; 4];
    let mut a1 = [[0.0; 4]; 4];
    a0[0][1] = 1.0;
    a0[1][0] = -(p.ka + d.k_cut) / p.mass;
    a0[1][1] = -d.c_a / p.mass;
    a0[1][2] = d.k_cut * kd / d.k_torque / p.mass;
    a1[1][0] = d.k_cut / p.mass;
    a1[1][2] = -d.k_cut * kd / d.k_torque / p.mass;
    a0[2][3] = 1.0;
    a0[3][0] = -d.k_torque / p.inertia;
    a0[3][2] = -(p.kt - kd) / p.inertia;
    a0[3][3] = -d.c_t / p.inertia;
    a1[3][0] = d.k_torque / p.inertia;
    a1[3][2] = -kd / p.inertia;
    // Chebyshev differentiation matrix on x_j = cos(j pi / k) (Trefethen), scaled to
    // theta = tau (x - 1) / 2.
    let x: Vec<f64> = (0..=k).map(|j| (j as f64 * PI / k as f64).cos()).collect();
    let c = |j: usize| {
        (if j == 0 || j == k { 2.0 } else { 1.0 }) * if j.is_multiple_of(2) { 1.0 } else { -1.0 }
    };
    let mut dm = vec![vec![0.0; k + 1]; k + 1];
    for i in 0..=k {
        for j in 0..=k {
            if i != j {
                dm[i][j] = c(i) / c(j) / (x[i] - x[j]);
            }
        }
        dm[i][i] = -(0..=k).filter(|&j| j != i).map(|j| dm[i][j]).sum::<f64>();
    }
    let n = 4 * (k + 1);
    let mut m = Mat::<f64>::zeros(n, n);
    for r in 0..4 {
        for s in 0..4 {
            m[(r, s)] = a0[r][s];
            m[(r, 4 * k + s)] += a1[r][s];
        }
    }
    for i in 1..=k {
        for j in 0..=k {
            for r in 0..4 {
                m[(4 * i + r, 4 * j + r)] = dm[i][j] * 2.0 / tau;
            }
        }
    }
    m.eigenvalues()
        .expect("pseudospectral eigenvalues")
        .into_iter()
        .map(|z| C64::new(z.re, z.im))
        .collect()
}

fn analyze(p: Params, n: usize, method: StabilityMethod) -> (Stability, Workspace) {
    let m = Model::with_modes(p, n).unwrap();
    let mut ws = Workspace::new(n);
    let s = ws.analyze(
        &m,
        &StabilityOptions {
            method,
            ..StabilityOptions::default()
        },
    );
    (s, ws)
}

fn point(w0: f64, omega0: f64, blades: f64) -> Params {
    Params {
        w0,
        omega0,
        blades,
        ..Params::default()
    }
}

/// Three points where a small-N Galerkin spectrum says stable or miscounts the
/// unstable roots: (params, N, exact count, rightmost root or NaN).
fn miscounted_points() -> [(Params, usize, usize, f64, f64); 3] {
    [
        (point(30e3, 0.5, 6.0), 4, 16, 0.99652, 20.0880),
        (point(8e3, 0.15, 3.0), 16, 74, 0.21422, 14.7028),
        (
            point(56570.031137557475, 0.5673328584082428, 6.0),
            16,
            14,
            f64::NAN,
            f64::NAN,
        ),
    ]
}

#[test]
fn the_crossing_count_reproduces_the_known_counts() {
    assert_eq!(crossing_count(&point(30e3, 9.425, 6.0)), Some(0));
    assert_eq!(crossing_count(&point(20e3, 31.416, 6.0)), Some(0));
    assert_eq!(crossing_count(&point(30e3, 4.0, 6.0)), Some(2));
    for (p, _, n, _, _) in miscounted_points() {
        assert_eq!(crossing_count(&p), Some(n));
    }
}

#[test]
fn points_where_galerkin_missed_roots_are_unstable_with_the_exact_count() {
    for (p, n, count, re, im) in miscounted_points() {
        for method in [StabilityMethod::Galerkin, StabilityMethod::Exact] {
            let (s, ws) = analyze(p, n, method);
            assert_eq!(s.status, StabilityStatus::Converged, "{method:?} {p:?}");
            assert!(s.certified && !s.stable);
            assert_eq!(s.n_unstable, count);
            assert_eq!(s.n_unstable_exact, Some(count));
            let rm = s.rightmost.unwrap();
            if re.is_finite() {
                assert!(
                    (rm.re - re).abs() < 5e-6 && (rm.im - im).abs() < 5e-5,
                    "{rm:?}"
                );
            }
            // Every root right of the tolerance is listed, verified, and a root.
            let listed: Vec<_> = ws
                .roots()
                .iter()
                .filter(|r| r.verified && r.re > 1e-9)
                .collect();
            assert_eq!(listed.len(), count);
            let cm = CharMatrix::new(&Model::with_modes(p, n).unwrap());
            for r in listed {
                assert!(cm.relative_residual(C64::new(r.re, r.im)) < 1e-12, "{r:?}");
            }
            if method == StabilityMethod::Galerkin {
                // The Galerkin spectrum at this N misses some: they come from det Delta.
                assert!(ws.roots().iter().any(|r| r.source == RootSource::Exact));
            }
        }
    }
}

#[test]
fn exact_mode_does_not_depend_on_the_number_of_modes() {
    for p in [
        point(30e3, 9.425, 6.0),
        point(30e3, 0.5, 6.0),
        point(60e3, 3.0, 4.0),
    ] {
        let (a, wa) = analyze(p, 2, StabilityMethod::Exact);
        let (b, wb) = analyze(p, 64, StabilityMethod::Exact);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        assert_eq!(format!("{:?}", wa.roots()), format!("{:?}", wb.roots()));
    }
}

#[test]
fn the_exact_rightmost_root_is_the_pseudospectral_one() {
    for p in [
        point(30e3, 9.425, 6.0),
        point(20e3, 31.416, 6.0),
        point(30e3, 4.0, 6.0),
        point(90e3, 12.0, 6.0),
        point(15e3, 2.0, 6.0),
    ] {
        let (s, ws) = analyze(p, 16, StabilityMethod::Exact);
        let rm = s.rightmost.unwrap();
        let ev = pseudospectral(&p, 80);
        let near = ev
            .iter()
            .min_by(|a, b| {
                (**a - C64::new(rm.re, rm.im))
                    .norm()
                    .total_cmp(&(**b - C64::new(rm.re, rm.im)).norm())
            })
            .unwrap();
        assert!(
            (near - C64::new(rm.re, rm.im)).norm() < 1e-8 * rm.im.abs().max(1.0),
            "{near} vs {rm:?}"
        );
        // Nothing of the discretisation lies right of it within the radius bound.
        for z in &ev {
            if z.norm() < 40.0 {
                assert!(z.re <= rm.re + 1e-8, "{z} right of {rm:?} at {p:?}");
            }
        }
        // And every listed root right of the certified line is an eigenvalue too.
        for r in ws.roots() {
            let d = ev
                .iter()
                .map(|z| (z - C64::new(r.re, r.im)).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-7 * r.im.abs().max(1.0), "{r:?}: {d}");
        }
    }
}

fn random_params() -> impl Strategy<Value = (Params, usize)> {
    (
        8e3..120e3f64,
        (0.1f64.ln()..60f64.ln()),
        2usize..=64,
        (
            prop::option::of(0.005..0.2f64),
            prop::option::of(0.005..0.2f64),
            prop::option::of(1u32..=10),
            prop::option::of(1e5f64.ln()..4e6f64.ln()),
            prop::option::of(200f64.ln()..4000f64.ln()),
        ),
    )
        .prop_map(|(w0, lg, n, (xi, kappa, blades, ka, kt))| {
            let mut p = Params {
                w0,
                omega0: lg.exp(),
                ..Params::default()
            };
            if let Some(v) = xi {
                p.xi = v;
            }
            if let Some(v) = kappa {
                p.kappa = v;
            }
            if let Some(v) = blades {
                p.blades = v as f64;
            }
            if let Some(v) = ka {
                p.ka = v.exp();
            }
            if let Some(v) = kt {
                p.kt = v.exp();
            }
            (p, n)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// On random points the exact count equals the crossing-delay count, both methods
    /// give a verdict that agrees with it, and `stable` never comes with a root right
    /// of the tolerance.
    #[test]
    fn the_exact_count_matches_an_independent_count((p, n) in random_params()) {
        prop_assume!(p.validate().is_ok());
        let reference = crossing_count(&p);
        // A crossing within 1e-7 of tau0: a root on the axis to this count's precision.
        prop_assume!(reference.is_some());
        let reference = reference.unwrap();
        for method in [StabilityMethod::Galerkin, StabilityMethod::Exact] {
            let (s, _) = analyze(p, n, method);
            prop_assert!(!(s.stable && reference > 0), "{method:?}: stable with {reference} unstable roots");
            if let Some(k) = s.n_unstable_exact {
                prop_assert_eq!(k, reference, "{:?} at {:?}, N = {}", method, p, n);
            }
            if s.status == StabilityStatus::Converged {
                prop_assert_eq!(s.n_unstable, reference);
                prop_assert_eq!(s.stable, reference == 0);
                prop_assert!(s.certified);
            } else {
                prop_assert!(!s.stable && !s.certified);
            }
            prop_assert!(
                s.status == StabilityStatus::Converged,
                "{:?} not certified at {:?}, N = {}: {:?}", method, p, n, s.failure
            );
        }
    }
}

#[test]
fn the_exact_eigenvector_is_the_galerkin_one_where_both_exist() {
    // The slow torsional pair at the defaults, resolved by the Galerkin model at N = 64.
    let p = point(30e3, 9.425, 6.0);
    let n = 64;
    let m = Model::with_modes(p, n).unwrap();
    let mut ws = Workspace::new(n);
    ws.analyze(&m, &StabilityOptions::default());
    let g = *ws
        .roots()
        .iter()
        .find(|r| r.verified && r.im > 0.0)
        .unwrap();
    let (mut gr, mut gi) = (vec![0.0; n + 4], vec![0.0; n + 4]);
    assert!(ws.eigenvector(&g, &mut gr, &mut gi));
    let (mut er, mut ei) = (vec![0.0; n + 4], vec![0.0; n + 4]);
    drillsweep_model::modeshape::exact_eigenvector(
        &m.params,
        &m.derived,
        n,
        C64::new(g.re, g.im),
        &mut er,
        &mut ei,
    );
    let gv: Vec<C64> = gr.iter().zip(&gi).map(|(a, b)| C64::new(*a, *b)).collect();
    // faer's scaling is its own: both to unit 2-norm.
    let gn = gv.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let gv: Vec<C64> = gv.iter().map(|z| z / gn).collect();
    let ev: Vec<C64> = er.iter().zip(&ei).map(|(a, b)| C64::new(*a, *b)).collect();
    // Align the phases, then compare the bit's motion and the whole state (the
    // surface's sine coefficients included): 2.3e-9 apart at N = 64.
    let dot: C64 = gv.iter().zip(&ev).map(|(a, b)| a.conj() * b).sum();
    let c = dot.conj() / dot.norm();
    let diff = |k: std::ops::Range<usize>| {
        k.map(|i| (gv[i] - ev[i] * c).norm_sqr())
            .sum::<f64>()
            .sqrt()
    };
    let norm = gv.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    assert!(diff(0..4) < 1e-7 * norm, "{}", diff(0..4));
    assert!(diff(0..n + 4) < 1e-7 * norm, "{}", diff(0..n + 4));
    // And the workspace hands it out for a root the Galerkin spectrum missed.
    let low = point(30e3, 0.5, 6.0);
    let m4 = Model::with_modes(low, 4).unwrap();
    let mut w4 = Workspace::new(4);
    let s = w4.analyze(&m4, &StabilityOptions::default());
    let rm = s.rightmost.unwrap();
    assert_eq!(rm.source, RootSource::Exact);
    let (mut a, mut b) = (vec![0.0; 8], vec![0.0; 8]);
    assert!(w4.eigenvector(&rm, &mut a, &mut b));
    assert!(a.iter().chain(&b).all(|v| v.is_finite()) && a.iter().any(|v| *v != 0.0));
}

#[test]
fn an_eigenvector_start_follows_the_certified_rightmost_root() {
    // At N = 4 the Galerkin spectrum misses every unstable root at 0.5 rad/s; the
    // eigenvector perturbation still starts along the rightmost one.
    use drillsweep_model::simulate::{Perturbation, Simulator};
    let m = Model::with_modes(point(30e3, 0.5, 6.0), 4).unwrap();
    let mut sim = Simulator::new(4);
    let mut u = vec![0.0; 8];
    sim.initial_state(&m, &Perturbation::Eigenvector { amplitude: 1e-4 }, &mut u)
        .expect("a leading eigenvector");
    let steady = m.steady_state();
    let dx = (u[0] - steady[0]).abs();
    let dth = (u[2] - steady[2]).abs() * m.params.a;
    assert!(((dx.max(dth)) - 1e-4 * m.derived.c0).abs() < 1e-12 * m.derived.c0);
}
