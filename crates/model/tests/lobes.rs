//! The exact lobe diagram (`drillsweep_model::lobes`) of the NW2013 set, Omega0
//! 0.3-40 rad/s and W0 10-100 kN: each lobe is one continuous curve, clipped only by
//! the window; every Hopf point that the Galerkin scan finds (`boundary::hopf_points`)
//! lies on one of the lobes; `on_boundary` agrees with the stability at W0 +/- 0.1 %
//! (by the independent crossing count); and the double Hopf points have two pairs on
//! the axis at once.

mod common;
use common::crossing_count;
use drillsweep_model::boundary::{hopf_points, BoundaryOptions, Direction};
use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::count::CountStats;
use drillsweep_model::lobes::{crossings, hopf_facts, Lobe, LobeModel, LobeWindow};
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::{Galerkin, Params};
use std::sync::Arc;

fn nw2013() -> Params {
    Params {
        xi: 0.02,
        ..Params::default()
    }
}

const WIN: LobeWindow = LobeWindow {
    omega0: (0.3, 40.0),
    w0: (10e3, 100e3),
    resolution: 0.004,
};

fn scaled(omega0: f64, w0: f64) -> (f64, f64) {
    (
        (omega0 - WIN.omega0.0) / (WIN.omega0.1 - WIN.omega0.0),
        (w0 - WIN.w0.0) / (WIN.w0.1 - WIN.w0.0),
    )
}

fn inside(p: (f64, f64)) -> bool {
    (0.0..=1.0).contains(&p.0) && (0.0..=1.0).contains(&p.1)
}

fn diagram() -> (LobeModel, Vec<Lobe>) {
    let m = LobeModel::new(&nw2013());
    let lobes = m.trace(&WIN, &[]);
    (m, lobes)
}

#[test]
fn each_lobe_is_one_continuous_curve_clipped_only_by_the_window() {
    let (m, lobes) = diagram();
    assert!(lobes.len() >= 15, "{}", lobes.len());
    let families = m.families();
    for l in &lobes {
        let s = &l.samples;
        assert!(s.len() >= 40, "lobe {}: {} samples", l.id, s.len());
        // Samples in increasing omega, each piece continuous to the resolution.
        for w in s.windows(2) {
            assert!(w[1].omega > w[0].omega);
            if w[0].piece == w[1].piece {
                let (a, b) = (scaled(w[0].omega0, w[0].w0), scaled(w[1].omega0, w[1].w0));
                let chord = (b.0 - a.0).hypot(b.1 - a.1);
                assert!(
                    chord <= WIN.resolution * 1.000001,
                    "lobe {} at {:?}: {chord}",
                    l.id,
                    w[0]
                );
            }
        }
        // Outside the pieces the curve is outside the window: before the first, between
        // pieces and after the last, on a fine grid of its family's frequencies.
        let fam = families[l.family as usize];
        let mut gaps = vec![(fam.lo, s[0].omega)];
        for w in s.windows(2) {
            if w[0].piece != w[1].piece {
                gaps.push((w[0].omega, w[1].omega));
            }
        }
        gaps.push((s[s.len() - 1].omega, fam.hi));
        for (a, b) in gaps {
            for j in 1..2000 {
                let om = a + (b - a) * j as f64 / 2000.0;
                if let Some((x, y)) = m.point(om, l.index) {
                    let p = scaled(x, y);
                    // Within 1e-9 of an edge is the edge itself.
                    let strictly = p.0 > 1e-9 && p.0 < 1.0 - 1e-9 && p.1 > 1e-9 && p.1 < 1.0 - 1e-9;
                    assert!(
                        !strictly,
                        "lobe {} enters the window at omega {om} between pieces",
                        l.id
                    );
                }
            }
        }
        // Every piece starts and ends on an edge of the window: a few ulps of omega
        // beyond its end, the curve is outside.
        let leaves = |om: f64, dir: f64| {
            let beyond = om + dir * 4.0 * f64::EPSILON * om;
            m.point(beyond, l.index)
                .is_none_or(|(x, y)| !inside(scaled(x, y)))
        };
        for w in s.windows(2) {
            if w[0].piece != w[1].piece {
                assert!(
                    leaves(w[0].omega, 1.0) && leaves(w[1].omega, -1.0),
                    "lobe {}: {w:?}",
                    l.id
                );
            }
        }
        assert!(
            leaves(s[0].omega, -1.0) && leaves(s[s.len() - 1].omega, 1.0),
            "lobe {}",
            l.id
        );
    }
}

#[test]
fn every_hopf_point_of_the_galerkin_scan_lies_on_a_lobe() {
    let (m, lobes) = diagram();
    let base = nw2013();
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    let opts = BoundaryOptions {
        w0_range: WIN.w0,
        scan: 60,
        stability: StabilityOptions::default(),
        residual_tol: 1e-12,
    };
    let mut found = 0;
    for k in 0..120 {
        let omega0 = 0.3 * (40.0f64 / 0.3).powf(k as f64 / 119.0);
        for p in hopf_points(&base, omega0, &g, &mut ws, &opts) {
            found += 1;
            // The lobe through the scan's point: same frequency, same (Omega0, W0).
            let on = lobes.iter().find(|l| {
                m.point(p.omega, l.index).is_some_and(|(x, y)| {
                    (x - p.omega0).abs() <= 1e-9 * p.omega0 && (y - p.w0).abs() <= 1e-9 * p.w0
                }) && l.samples.first().unwrap().omega <= p.omega * (1.0 + 1e-11)
                    && p.omega <= l.samples.last().unwrap().omega * (1.0 + 1e-11)
                    && m.families()[l.family as usize].lo < p.omega
                    && p.omega < m.families()[l.family as usize].hi
            });
            assert!(on.is_some(), "scan point {p:?} is on no lobe");
        }
    }
    assert!(found > 80, "{found}");
}

#[test]
fn on_boundary_agrees_with_the_stability_either_side() {
    let (m, lobes) = diagram();
    let (mut checked, mut skipped) = (0, 0);
    for l in &lobes {
        for s in l.samples.iter().step_by(9) {
            let mut st = CountStats::default();
            let f = hopf_facts(&m, s.omega0, s.w0, s.omega, 1e-9, &mut st);
            let at = |w0: f64| Params {
                omega0: s.omega0,
                w0,
                ..nw2013()
            };
            // The crossing pair, followed by Newton on det Delta from i omega.
            let pair = |w0: f64| {
                let p = at(w0);
                let cm = CharMatrix::from_params(&p, &p.derived());
                let r = cm.newton(C64::new(0.0, s.omega), 1e-15, 60, 0.05 * s.omega);
                assert!(r.converged, "lobe {} at {s:?}", l.id);
                r.root.re
            };
            let count = |w0: f64| crossing_count(&at(w0)).expect("decidable");
            let (lo, hi) = (s.w0 * 0.999, s.w0 * 1.001);
            let (re_lo, re_hi) = (pair(lo), pair(hi));
            let unstable = |re: f64| if re > 1e-9 { 2 } else { 0 };
            // The other roots do not cross between the two: they are the count less
            // the pair, the same on both sides.
            let others_lo = count(lo) as i64 - unstable(re_lo);
            let others_hi = count(hi) as i64 - unstable(re_hi);
            assert!(others_lo >= 0 && others_hi >= 0);
            if others_lo != others_hi {
                // Another pair crosses within +/- 0.1 %: there must be another Hopf
                // point of the diagram at this Omega0 between the two.
                let slice = m.trace(
                    &LobeWindow {
                        omega0: (s.omega0, s.omega0),
                        w0: (lo, hi),
                        ..WIN
                    },
                    &[s.omega0],
                );
                let another = slice
                    .iter()
                    .flat_map(|o| o.samples.iter())
                    .any(|o| (o.omega - s.omega).abs() > 1e-6 * s.omega);
                assert!(
                    another,
                    "lobe {} at {s:?}: {others_lo} vs {others_hi}",
                    l.id
                );
                skipped += 1;
                continue;
            }
            assert_eq!(
                f.on_boundary,
                Some(others_lo == 0),
                "lobe {} at {s:?}",
                l.id
            );
            // The direction is that of the pair as W0 grows through the point.
            let (a, b) = (pair(s.w0 * (1.0 - 1e-7)), pair(s.w0 * (1.0 + 1e-7)));
            let destab = b > a;
            assert_eq!(
                f.direction == Direction::Destabilising,
                destab,
                "lobe {} at {s:?}",
                l.id
            );
            checked += 1;
        }
    }
    eprintln!("{checked} checked, {skipped} skipped");
    assert!(
        checked > 500 && skipped < checked / 10,
        "{checked} checked, {skipped} skipped"
    );
}

#[test]
fn double_hopf_points_have_two_pairs_on_the_axis() {
    let (m, lobes) = diagram();
    let cross = crossings(&m, &lobes, &WIN);
    assert!(cross.len() >= 5, "{cross:?}");
    // The crossing of the torsional lobe with the first axial one (boundary test of the
    // former scan: Omega0 in (8.7218, 8.8195), frequencies near 1.93 and 26.3).
    assert!(cross.iter().any(|c| {
        c.at.0 > 8.7218
            && c.at.0 < 8.8195
            && (c.omega.0 - 1.93).abs() < 0.05
            && (c.omega.1 - 26.3).abs() < 0.5
    }));
    let mut ws = Workspace::new(16);
    for c in &cross {
        let p = Params {
            omega0: c.at.0,
            w0: c.at.1,
            ..nw2013()
        };
        let cm = CharMatrix::from_params(&p, &p.derived());
        for om in [c.omega.0, c.omega.1] {
            let theta = om * p.derived().tau0;
            let e = (1.0 - C64::new(0.0, -theta).exp()).norm();
            let r = cm.relative_residual(C64::new(0.0, om));
            assert!(r < 1e-15 * (4.0 + theta / e), "{c:?}: {r}");
        }
        // Both pairs are on the axis: the exact analysis finds two roots within 1e-6 of
        // it near the two frequencies.
        let model = drillsweep_model::Model::new(p, Arc::new(Galerkin::new(16))).unwrap();
        let s = ws.analyze(
            &model,
            &StabilityOptions {
                method: drillsweep_model::stability::StabilityMethod::Exact,
                tolerance: 1e-6,
                ..StabilityOptions::default()
            },
        );
        let _ = s;
        for om in [c.omega.0, c.omega.1] {
            let r = cm.newton(C64::new(0.0, om), 1e-15, 50, 0.1);
            assert!(
                r.converged && r.root.re.abs() < 1e-9 && (r.root.im - om).abs() < 1e-9 * om,
                "{c:?}: {r:?}"
            );
        }
    }
}
