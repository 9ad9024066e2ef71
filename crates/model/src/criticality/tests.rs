use super::*;

fn with(base: &Params, omega0: f64, w0: f64) -> Params {
    Params {
        omega0,
        w0,
        ..*base
    }
}
use crate::boundary::{hopf_points, BoundaryOptions, Direction, PointKind};
use crate::charmat::CharMatrix;
use crate::stability::{RootKind, StabilityOptions, Workspace};
use faer::linalg::solvers::DenseSolveCore;

/// The destabilising torsional Hopf point `(W0*, omega*)` of `det Delta` at `omega0`
/// (docs/model.md defaults), found by the boundary search (also the start of the
/// branch tests of [`crate::orbit`]).
pub(crate) fn torsional_point(omega0: f64) -> (f64, f64) {
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    let opts = BoundaryOptions {
        w0_range: (10e3, 100e3),
        scan: 60,
        stability: StabilityOptions::default(),
        residual_tol: 1e-12,
    };
    let pts = hopf_points(&Params::default(), omega0, &g, &mut ws, &opts);
    let p = pts
        .iter()
        .find(|p| {
            p.direction == Direction::Destabilising
                && p.kind == PointKind::Hopf(RootKind::Torsional)
        })
        .unwrap_or_else(|| panic!("torsional point at {omega0}: {pts:?}"));
    (p.w0, p.omega)
}

fn analyse(omega0: f64, n: usize) -> (HopfCriticality, HopfNormalForm) {
    let (w0, om) = torsional_point(omega0);
    let g = Arc::new(Galerkin::new(n));
    let (row, nf) = hopf_normal_form(&Params::default(), &g, omega0, w0, om, &Default::default())
        .expect("valid input");
    assert_eq!(row.status, CriticalityStatus::Converged, "{row:?}");
    (row, nf.expect("vectors on success"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// For a quadratic field, `f(u+p+q) - f(u+p-q) - f(u-p+q) + f(u-p-q) = 4 B(p, q)`
/// exactly (up to round-off) for any steps: [`quadratic_form`] against [`Model::rhs`],
/// on real directions and, through bilinearity, on complex ones.
#[test]
fn quadratic_form_is_the_second_difference_of_the_field() {
    for n in [1usize, 2, 7, 16, 33] {
        let p = Params {
            w0: 40e3,
            omega0: 17.0,
            ..Params::default()
        };
        let m = Model::with_modes(p, n).unwrap();
        let dim = m.dim();
        let c0 = m.derived.c0;
        // Directions of the size of a vibration: a tenth of a chip, a tenth of Omega0.
        let scale = |i: usize| match i {
            X => 0.1 * c0,
            crate::system::V => 0.1 * c0 * p.omega0,
            crate::system::THETA => 0.3,
            W => 0.1 * p.omega0,
            _ => 0.1 * c0,
        };
        let dir = |seed: f64| -> Vec<f64> {
            (0..dim)
                .map(|i| scale(i) * (seed * (i as f64 + 1.0)).sin())
                .collect()
        };
        let u = m.steady_state();
        let rhs = |sp: f64, sq: f64, pv: &[f64], qv: &[f64]| -> Vec<f64> {
            let x: Vec<f64> = (0..dim).map(|i| u[i] + sp * pv[i] + sq * qv[i]).collect();
            let mut f = vec![0.0; dim];
            m.rhs(Phase::Cutting, &x, &mut f);
            f
        };
        let second = |pv: &[f64], qv: &[f64]| -> Vec<f64> {
            let (a, b, c, d) = (
                rhs(1., 1., pv, qv),
                rhs(1., -1., pv, qv),
                rhs(-1., 1., pv, qv),
                rhs(-1., -1., pv, qv),
            );
            (0..dim)
                .map(|i| (a[i] - b[i] - c[i] + d[i]) / 4.0)
                .collect()
        };
        let cplx = |v: &[f64]| -> Vec<C64> { v.iter().map(|&x| C64::new(x, 0.0)).collect() };
        let (pr, pi, qr, qi) = (dir(0.7), dir(1.9), dir(2.3), dir(3.1));
        let mut out = vec![C64::new(0.0, 0.0); dim];
        // Real directions.
        quadratic_form(&m, &cplx(&pr), &cplx(&qr), &mut out);
        let fd = second(&pr, &qr);
        // Scale of the surface rows: the transport term at the perturbed speed.
        let row_scale = m.derived.blades_per_rad * (0.1 * p.omega0) * c0 * 10.0 * n as f64;
        for i in 0..dim {
            assert!(out[i].im == 0.0);
            assert!(
                (out[i].re - fd[i]).abs() <= 1e-10 * row_scale,
                "N={n} row {i}: B = {} vs second difference {}",
                out[i].re,
                fd[i]
            );
        }
        // Complex directions: B(pr + i pi, qr + i qi) from four real second differences.
        let p_c: Vec<C64> = (0..dim).map(|i| C64::new(pr[i], pi[i])).collect();
        let q_c: Vec<C64> = (0..dim).map(|i| C64::new(qr[i], qi[i])).collect();
        quadratic_form(&m, &p_c, &q_c, &mut out);
        let (rr, ii, ri, ir) = (
            second(&pr, &qr),
            second(&pi, &qi),
            second(&pr, &qi),
            second(&pi, &qr),
        );
        for i in 0..dim {
            let want = C64::new(rr[i] - ii[i], ri[i] + ir[i]);
            assert!(
                (out[i] - want).norm() <= 1e-10 * row_scale,
                "N={n} row {i} (complex)"
            );
        }
        // Symmetric.
        let mut sw = vec![C64::new(0.0, 0.0); dim];
        quadratic_form(&m, &q_c, &p_c, &mut sw);
        assert_eq!(out, sw);
    }
}

/// `alpha' + i omega' = <p, (dA/dW0) q>` against a central difference of the Galerkin
/// eigenvalue in W0, and against the exact delay equation's
/// `d lambda / d W0 = -(d det / d W0) / (d det / d lambda)` at `(W0*, i omega*)`
/// (which the Galerkin value approaches like the roots, `~N^-2`).
#[test]
fn eigenvalue_derivative_matches_differences_and_the_delay_equation() {
    for omega0 in [12.0, 30.0] {
        let (w0s, oms) = torsional_point(omega0);
        let (row, nf) = analyse(omega0, 16);
        let g = nf.model.galerkin.clone();
        let mut spec = Spectrum::new(g.dim());
        let h = 10.0;
        let at = |w0: f64, spec: &mut Spectrum| {
            let m = Model::new(with(&Params::default(), omega0, w0), g.clone()).unwrap();
            spec.nearest(&steady_jacobian(&m), C64::new(0.0, row.omega))
                .unwrap()
        };
        let fd = (at(row.w0 + h, &mut spec) - at(row.w0 - h, &mut spec)) / (2.0 * h);
        assert!(
            rel(row.alpha_prime, fd.re) < 1e-6,
            "{} vs FD {}",
            row.alpha_prime,
            fd.re
        );
        assert!(
            rel(row.omega_prime, fd.im) < 1e-6,
            "{} vs FD {}",
            row.omega_prime,
            fd.im
        );

        let p = with(&Params::default(), omega0, w0s);
        let cm = CharMatrix::from_params(&p, &p.derived());
        let l = C64::new(0.0, oms);
        let (_, ddet) = cm.det_and_derivative(l);
        let d_w0 = cm.det_lead_derivative(l) * (cm.lead() / (w0s - p.derived().f_f));
        let exact = -d_w0 / ddet;
        assert!(exact.re > 0.0, "destabilising");
        assert!(
            rel(row.alpha_prime, exact.re) < 1e-5,
            "{} vs DDE {}",
            row.alpha_prime,
            exact.re
        );
        assert!(
            rel(row.omega_prime, exact.im) < 1e-5,
            "{} vs DDE {}",
            row.omega_prime,
            exact.im
        );
    }
}

/// The Galerkin Hopf point has its pair on the axis to the eigenvalue solver's
/// resolution, and moves onto the exact `W0*` like `N^-2`.
#[test]
fn galerkin_hopf_point_is_on_the_axis_and_converges_to_the_exact_one() {
    let shift: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| {
            let (row, nf) = analyse(20.0, n);
            let noise = 64.0 * f64::EPSILON * lyapunov::frobenius(&nf.jacobian);
            assert!(row.re_lambda.abs() <= noise, "{} > {noise}", row.re_lambda);
            assert!(row.eigen_residual < 1e-13);
            assert!((row.omega - row.omega_exact).abs() < 1e-5 * row.omega_exact);
            row.w0 - row.w0_exact
        })
        .collect();
    assert!(shift[0] > 0.0 && shift[0] < 0.1, "{shift:?} (N)");
    for s in shift.windows(2) {
        let rate = (s[0] / s[1]).log2();
        assert!((1.8..2.3).contains(&rate), "{shift:?}: rate {rate}");
    }
}

/// The torsional Hopf of the NW2013 set is subcritical along the
/// boundary from Omega0 = 12 to 30 rad/s, with `l1` far from degenerate, and `l1`,
/// `k_w` are converged in N: the N = 16 against 32 differences follow the `N^-2`
/// rate of the roots (a quarter of them remains between 32 and 64), so the N = 16
/// values are within `(4/3) |d_16,32|` (at most 2e-4 relative) of the limit.
#[test]
fn torsional_hopf_is_subcritical_and_converged_in_n_from_12_to_30_rad_s() {
    for omega0 in [12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0] {
        let rows: Vec<HopfCriticality> =
            [16, 32, 64].iter().map(|&n| analyse(omega0, n).0).collect();
        for r in &rows {
            assert_eq!(r.criticality, Some(Criticality::Subcritical), "{r:?}");
            assert!(r.l1 > 0.2 * r.l1_scale, "{r:?}");
            assert!(r.k_w < 0.0 && r.alpha_prime > 0.0);
        }
        for (name, get) in [
            (
                "l1",
                (|r: &HopfCriticality| r.l1) as fn(&HopfCriticality) -> f64,
            ),
            ("k_w", |r| r.k_w),
        ] {
            let (v16, v32, v64) = (get(&rows[0]), get(&rows[1]), get(&rows[2]));
            let (d1, d2) = (rel(v16, v32), rel(v32, v64));
            // Measured 6e-6 (30 rad/s) .. 1.44e-4 (12 rad/s), the same for both (k_w
            // inherits the error of l1; alpha' and q_w converge faster): twice the
            // largest, with the rate check below making it an error estimate.
            assert!(d1 < 3e-4, "{name} at {omega0}: N=16 vs 32 differ by {d1:e}");
            assert!(
                (3.0..5.5).contains(&(d1 / d2)),
                "{name} at {omega0}: {d1:e} then {d2:e}"
            );
        }
    }
}

fn norm1(m: &Mat<C64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].norm()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Backs the `degenerate_tol` of the module docs: the matrices solved in the formula
/// have a 1-norm condition below 1e7 at the torsional Hopf points for N <= 64
/// (measured 5.9e5 .. 3.8e6, growing with N), and the eigenvalue condition `|p| |q|`
/// is about 1e2.
#[test]
fn solve_matrices_are_well_conditioned() {
    for omega0 in [12.0, 30.0] {
        for n in [16, 64] {
            let (row, nf) = analyse(omega0, n);
            let a = &nf.jacobian;
            let d = a.nrows();
            let shifted = |s: f64| {
                Mat::from_fn(d, d, |i, j| {
                    C64::new(a[(i, j)], 0.0)
                        - if i == j {
                            C64::new(0.0, s)
                        } else {
                            C64::new(0.0, 0.0)
                        }
                })
            };
            for m in [shifted(0.0), shifted(2.0 * row.omega)] {
                let k = norm1(&m) * norm1(&m.partial_piv_lu().inverse());
                assert!(k < 1e7, "{omega0} N={n}: condition {k:e}");
            }
            let pn: f64 = nf
                .lyapunov
                .pair
                .p
                .iter()
                .map(|z| z.norm_sqr())
                .sum::<f64>()
                .sqrt();
            assert!(pn < 1e3, "{pn}");
        }
    }
}

#[test]
fn verdict_follows_the_sign_and_the_threshold() {
    let (w0, om) = torsional_point(20.0);
    let g = Arc::new(Galerkin::new(16));
    let run = |tol: f64| {
        let o = CriticalityOptions {
            degenerate_tol: tol,
            ..Default::default()
        };
        hopf_criticality(&Params::default(), &g, 20.0, w0, om, &o).unwrap()
    };
    let r = run(0.0);
    let ratio = r.l1 / r.l1_scale; // 0.37
    assert_eq!(run(0.9 * ratio).criticality, Some(Criticality::Subcritical));
    assert_eq!(run(1.1 * ratio).criticality, Some(Criticality::Degenerate));
    // k_w and l1_w are the normalisation-free forms of l1.
    assert!(rel(r.k_w, -r.alpha_prime / (r.omega * r.l1_w)) < 1e-14);
}

#[test]
fn failures_are_statuses_and_bad_input_is_an_error() {
    let (w0, om) = torsional_point(20.0);
    let g = Arc::new(Galerkin::new(16));
    let base = Params::default();
    let o = CriticalityOptions::default();
    // No Galerkin pair near 7 rad/s.
    let r = hopf_criticality(&base, &g, 20.0, w0, 7.0, &o).unwrap();
    assert_eq!(r.status, CriticalityStatus::NoPairOnAxis);
    assert!(r.l1.is_nan() && r.k_w.is_nan() && r.criticality.is_none());
    assert_eq!(r.stats.eigen_decompositions, 1);
    // Too few Newton iterations to converge.
    let one = CriticalityOptions {
        newton_max_iter: 1,
        ..o
    };
    let r = hopf_criticality(&base, &g, 20.0, w0, om, &one).unwrap();
    assert_eq!(r.status, CriticalityStatus::NoConvergence);
    assert_eq!(r.stats.newton_iterations, 1);
    // Bad input names the field.
    let e = hopf_criticality(&base, &g, 20.0, f64::NAN, om, &o).unwrap_err();
    assert!(e.to_string().contains("`w0` = NaN"), "{e}");
    let e = hopf_criticality(&base, &g, 20.0, 5000.0, om, &o).unwrap_err();
    assert!(matches!(
        e,
        CriticalityError::Params(ParamError::NoCuttingSteadyState { .. })
    ));
    let bad = CriticalityOptions {
        pair_radius: -1.0,
        ..o
    };
    let e = hopf_criticality(&base, &g, 20.0, w0, om, &bad).unwrap_err();
    assert!(e.to_string().contains("`pair_radius` = -1"), "{e}");
}
