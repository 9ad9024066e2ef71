//! Stability boundaries: refined Hopf points solve det Delta exactly and
//! agree with the Galerkin map to its resolution; double Hopf points have two pairs on
//! the axis at once.

use drillsweep_model::boundary::{
    crossings, double_hopf, hopf_points, BoundaryOptions, Direction, PointKind,
};
use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::{Galerkin, Model, Params};
use std::sync::Arc;

fn opts() -> BoundaryOptions {
    BoundaryOptions {
        w0_range: (10e3, 100e3),
        scan: 60,
        stability: StabilityOptions::default(),
        residual_tol: 1e-12,
    }
}

fn residual(omega0: f64, w0: f64, omega: f64) -> f64 {
    let p = Params {
        omega0,
        w0,
        ..Params::default()
    };
    CharMatrix::from_params(&p, &p.derived()).relative_residual(C64::new(0.0, omega))
}

#[test]
fn hopf_points_solve_det_delta_and_match_the_galerkin_map() {
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    for omega0 in [5.0, 12.0, 20.549, 38.0] {
        let pts = hopf_points(&Params::default(), omega0, &g, &mut ws, &opts());
        let p = pts
            .iter()
            .find(|p| p.direction == Direction::Destabilising)
            .unwrap_or_else(|| panic!("a destabilising point at {omega0}: {pts:?}"));
        assert!(p.residual < 1e-12 && residual(omega0, p.w0, p.omega) < 1e-9);
        assert_eq!(
            p.kind,
            PointKind::Hopf(drillsweep_model::stability::RootKind::Torsional)
        );
        // The Galerkin map at N = 16 on a 100 N grid gains one unstable pair exactly
        // between the grid points around W0* (at Omega0 = 5 the regenerative pair is
        // unstable already), and that pair is at omega to the map's accuracy.
        let below = (p.w0 / 100.0).floor() * 100.0;
        let verdict = |w0: f64, ws: &mut Workspace| {
            let m = Model::new(
                Params {
                    omega0,
                    w0,
                    ..Params::default()
                },
                g.clone(),
            )
            .unwrap();
            ws.analyze(&m, &StabilityOptions::default())
        };
        let a = verdict(below, &mut ws);
        let near = |ws: &Workspace| {
            *ws.roots()
                .iter()
                .filter(|r| r.verified && r.im > 0.0)
                .min_by(|x, y| (x.im - p.omega).abs().total_cmp(&(y.im - p.omega).abs()))
                .unwrap()
        };
        let ra = near(&ws);
        let b = verdict(below + 100.0, &mut ws);
        let rb = near(&ws);
        assert_eq!(b.n_unstable, a.n_unstable + 2, "{omega0}: W0* = {}", p.w0);
        assert!(ra.re < 0.0 && rb.re > 0.0, "{ra:?} {rb:?}");
        assert!((rb.im - p.omega).abs() < 1e-2 * p.omega);
        if omega0 > 10.0 {
            assert!(a.stable && !b.stable);
        }
    }
}

#[test]
fn double_hopf_point_is_found_where_two_lobes_cross() {
    // Near Omega0 = 8.74 rad/s the destabilising torsional curve (omega ~ 1.93) meets
    // the stabilising curve of the next lobe (omega ~ 26).
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    let base = Params::default();
    let a = hopf_points(&base, 8.7218, &g, &mut ws, &opts());
    let b = hopf_points(&base, 8.8195, &g, &mut ws, &opts());
    let guesses = crossings(&a, &b);
    assert_eq!(guesses.len(), 1, "{a:?} {b:?}");
    let dh = double_hopf(&base, &guesses[0], 1e-12).expect("converges");
    assert_eq!(dh.kind, PointKind::DoubleHopf);
    assert!(dh.omega0 > 8.7218 && dh.omega0 < 8.8195);
    let (lo, hi) = (dh.omega.min(dh.omega2), dh.omega.max(dh.omega2));
    assert!(
        (lo - 1.93).abs() < 0.05 && (hi - 26.3).abs() < 0.5,
        "{dh:?}"
    );
    assert!(residual(dh.omega0, dh.w0, dh.omega) < 1e-9);
    assert!(residual(dh.omega0, dh.w0, dh.omega2) < 1e-9);
    // No crossing where the curves do not swap.
    let c = hopf_points(&base, 8.9173, &g, &mut ws, &opts());
    assert!(crossings(&b, &c).is_empty());
}
