//! Branches continued in a parameter other than W0 (`kt`, `kappa`): their Hopf points
//! against the closed-form lobes, their cycles against simulation, and the parameter
//! sensitivity through stick against finite differences.

use super::shoot::{variational, Sensitivity, DERIVATIVE_SCALE};
use super::switched_tests::{run_through, switched_end};
use super::tests::assert_last_cycles_are;
use super::*;
use crate::hopf::{hopf_points_along, AlongOptions, HopfAlong};
use crate::integrate::Options;
use crate::lobes::{LobeModel, LobeWindow};
use crate::parameter::Parameter;
use crate::simulate::state_scales;
use crate::system::Model;
use crate::{Galerkin, Params};
use std::sync::Arc;

/// The line the branches start from: 12 rad/s, 50 kN.
fn line() -> Params {
    Params {
        omega0: 12.0,
        w0: 50e3,
        ..Params::default()
    }
}

/// The one Hopf point on the stability boundary along `name` in `window`.
fn boundary_hopf(name: &str, window: (f64, f64)) -> HopfAlong {
    let p = Parameter::named(name).unwrap();
    let (found, _) = hopf_points_along(&line(), p, window, &AlongOptions::default());
    let on: Vec<_> = found
        .into_iter()
        .filter(|h| h.facts.on_boundary == Some(true))
        .collect();
    assert_eq!(on.len(), 1, "{on:?}");
    on[0]
}

/// The closed form of the lobes at the parameter value `h` of `name`: it must have a
/// Hopf point at the line's W0 with the same frequency (an independent method: the
/// (Omega0, W0) curves in closed form against Newton along the parameter).
fn assert_on_the_closed_form_lobes(name: &str, h: &HopfAlong) {
    let p = Parameter::named(name).unwrap().set(&line(), h.value);
    let win = LobeWindow {
        omega0: (12.0, 12.0),
        w0: (20e3, 120e3),
        resolution: 1e-3,
    };
    let hit = LobeModel::new(&p)
        .trace(&win, &[12.0])
        .iter()
        .flat_map(|l| l.samples.iter())
        .any(|s| {
            (s.w0 - 50e3).abs() <= 1e-10 * 50e3 && (s.omega - h.omega).abs() <= 1e-9 * h.omega
        });
    assert!(
        hit,
        "{name} = {} is not on a closed-form lobe at 50 kN",
        h.value
    );
}

fn branch_along(name: &str, window: (f64, f64), opts: BranchOptions) -> (HopfAlong, Branch) {
    let h = boundary_hopf(name, window);
    let g = Arc::new(Galerkin::new(16));
    let p = Parameter::named(name).unwrap();
    let b = continue_along(
        &line(),
        &g,
        p,
        (h.value, h.omega),
        &BranchOptions { window, ..opts },
    )
    .unwrap();
    (h, b)
}

/// The model of the line at `value` of `name`, N = 16.
fn model(name: &str, value: f64) -> Model {
    Model::with_modes(Parameter::named(name).unwrap().set(&line(), value), 16).unwrap()
}

/// A stable cycle past the fold, run for 40 periods by `simulate` from its start (with
/// the other Runge-Kutta pair, at rtol 1e-12), keeps
/// its period and amplitude to 1e-6.
fn assert_stable_cycle_is_an_attractor(name: &str, b: &Branch) {
    let k = b
        .rows
        .iter()
        .position(|r| r.special == Special::Fold)
        .expect("a fold");
    let r = b.rows[k + 1..]
        .iter()
        .find(|r| r.stable && r.special == Special::None && r.stick_fraction == 0.0)
        .expect("a stable cycle past the fold");
    // `simulate` with the other Runge-Kutta pair (the branch uses the 8(5,3) one).
    let m = model(name, r.value);
    let (tr, _) = run_through(&m, &r.start, 40.0 * r.period, r.period / 4096.0);
    assert_last_cycles_are(&tr, r);
}

/// The branch in `kt` at 12 rad/s and 50 kN: its Hopf point is the root of the exact
/// `det Delta` (on the closed-form lobe of that `kt`), the Galerkin one is within the
/// truncation error of it, the first orbit follows the amplitude law in `kt`, and the
/// stable cycle past the fold is an attractor of `simulate`.
#[test]
fn a_branch_in_kt_starts_on_the_exact_hopf_point_and_folds_into_a_simulated_cycle() {
    let opts = BranchOptions {
        through_switches: false,
        max_points: 80,
        ..Default::default()
    };
    let (h, b) = branch_along("kt", (300.0, 1500.0), opts);
    assert!(h.facts.residual <= 1e-12, "{h:?}");
    assert_on_the_closed_form_lobes("kt", &h);
    let c = &b.criticality;
    assert_eq!(
        c.criticality,
        Some(crate::criticality::Criticality::Subcritical)
    );
    assert_eq!((c.value_exact, c.w0), (h.value, 50e3));
    assert!((c.value - h.value).abs() <= 1e-5 * h.value, "{c:?}");
    let (hopf, first) = (&b.rows[0], &b.rows[1]);
    assert_eq!(
        (hopf.special, hopf.value, hopf.w0),
        (Special::Hopf, c.value, 50e3)
    );
    let law = c.k_w * (first.value - c.value);
    assert!(
        (law - first.amp_w.powi(2)).abs() <= 0.03 * law,
        "{law} vs {}",
        first.amp_w
    );
    assert!(b.rows.iter().all(|r| r.w0 == 50e3 && r.omega0 == 12.0));
    assert!(b.rows.iter().all(|r| r.residual <= 1e-11), "{:?}", b.end);
    assert_eq!(b.end, BranchEnd::StickTouch);
    assert_stable_cycle_is_an_attractor("kt", &b);
}

/// The same for the torsional damping ratio `kappa`.
#[test]
fn a_branch_in_kappa_starts_on_the_exact_hopf_point_and_folds_into_a_simulated_cycle() {
    let opts = BranchOptions {
        through_switches: false,
        max_points: 80,
        ..Default::default()
    };
    let (h, b) = branch_along("kappa", (0.005, 0.1), opts);
    assert!(h.facts.residual <= 1e-12, "{h:?}");
    assert_on_the_closed_form_lobes("kappa", &h);
    assert_eq!(b.criticality.value_exact, h.value);
    assert!(b.rows.iter().all(|r| r.residual <= 1e-11), "{:?}", b.end);
    assert_stable_cycle_is_an_attractor("kappa", &b);
}

/// Through stick the guards move with the parameter: the bit-speed guard
/// `Omega0 + w` and the stick's reset `w = -Omega0` with Omega0, the slip guard
/// (`kt theta + ...`) with `kt`. At a stick-slip orbit of the `kt` branch, the
/// sensitivity `psi = du(T)/dp` of the variational flow (with the guard's own move in
/// its saltation) matches central differences of the plain switched flow at `p +- dp`,
/// for `p = kt` and `p = omega0`.
#[test]
fn the_sensitivity_through_stick_matches_finite_differences_of_the_switched_flow() {
    let opts = BranchOptions {
        max_points: 60,
        ..Default::default()
    };
    let (_, b) = branch_along("kt", (300.0, 1500.0), opts);
    let r = b
        .rows
        .iter()
        .find(|r| r.stick_fraction > 0.005)
        .unwrap_or_else(|| panic!("a stick-slip orbit, {:?}", b.end));
    let at = Parameter::named("kt").unwrap().set(&line(), r.value);
    for (name, dp) in [("kt", 1e-3), ("omega0", 1e-6)] {
        let p = Parameter::named(name).unwrap();
        let model = |v: f64| Model::with_modes(p.set(&at, v), 16).unwrap();
        let v = p.of(&at);
        let models = (&model(v), &model(v + dp), &model(v - dp));
        let worst = sensitivity_error(&r.start, r.period, models, (v, dp));
        assert!(worst < 1e-3, "{name}: largest scaled difference {worst:e}");
    }
}

/// The largest difference between `psi` of the variational flow of `m` from `u0` over
/// `period` and the central difference of the switched flow of `plus` and `minus`
/// (the model at `v +- dp`), in the state's scales per 1 % of `v`.
fn sensitivity_error(
    u0: &[f64],
    period: f64,
    (m, plus, minus): (&Model, &Model, &Model),
    (v, dp): (f64, f64),
) -> f64 {
    let opts = Options {
        rtol: 1e-13,
        atol: 1e-13,
        ..Options::default()
    };
    let sens = Sensitivity {
        plus,
        minus,
        dp,
        constant: false,
    };
    let mut stats = OrbitStats::default();
    let (lin, log) = variational(
        m,
        sens,
        u0,
        (period, true),
        &opts,
        DERIVATIVE_SCALE,
        &mut stats,
    )
    .unwrap();
    assert_eq!(log.segments(period).phases, "cutting,stick");
    let (fu, fd) = (
        switched_end(plus, u0, period, &opts),
        switched_end(minus, u0, period, &opts),
    );
    let mut scale = vec![0.0; m.dim()];
    state_scales(m, &mut scale);
    let unit = 0.01 * v;
    (0..8)
        .map(|i| ((fu[i] - fd[i]) / (2.0 * dp) - lin.psi[i]).abs() * unit / scale[i])
        .fold(0.0, f64::max)
}
