//! An estimate of what a plan costs to compute, in core-seconds, without computing it
//! (`drillsweep check`).
//!
//! The model is a per-point cost calibrated on this project's machine (see
//! BENCHMARKS.md, "cost model of `drillsweep check`"):
//! - a Galerkin stability point costs [`GALERKIN_US`] at the measured N, interpolated
//!   log-log between them and extrapolated as N^3 (the dense eigenproblem) above;
//! - an exact-method stability point costs [`EXACT_US`], independent of N;
//! - a simulation costs [`SIM_US_PER_SECOND`] per simulated second at N = 16 with
//!   dop853 (the mean over the bounce-vs-stick map, where many runs end at their first
//!   event), or [`SIM_US_PER_SECOND_HORIZON`] for runs that go on through stick-slip
//!   (`until = "horizon"`, the mean over the regime map), scaled by `(N + 4) / 20` (the
//!   state dimension) and by [`DOPRI5_FACTOR`] for dopri5;
//! - a frontier simulates its grid, then bisects one bracket per W0 line down to its
//!   tolerance;
//! - a lobe diagram costs [`LOBES_US_PER_OMEGA0`] per Omega0 value;
//! - an orbits run costs [`ORBITS_S_PER_OMEGA0`] per Omega0 value at N = 16, scaled by
//!   `(N / 16)^1.3`.
//!
//! The point costs vary with the parameters (low Omega0 and long delays are slower, an
//! early event ends a simulation sooner); the estimate is the order of magnitude, good
//! to within the factor measured on the shipped specs (BENCHMARKS.md).

use crate::plan::{Analyses, FrontierPlan, LobesPlan, SimulationPlan, SweepPlan};
use drillsweep_model::integrate::Method;
use drillsweep_model::simulate::Until;
use drillsweep_model::stability::{StabilityMethod, StabilityOptions};

/// Measured Galerkin stability points (N, microseconds on one core).
pub const GALERKIN_US: [(f64, f64); 4] = [(4.0, 20.8), (16.0, 98.9), (32.0, 311.8), (64.0, 1478.0)];
/// An exact-method stability point (us on one core), at Omega0 >= 2 rad/s.
pub const EXACT_US: f64 = 7.0;
/// A simulation at N = 16 with dop853, per simulated second (us on one core).
pub const SIM_US_PER_SECOND: f64 = 82.0;
/// A run to the horizon at N = 16 with dop853, per simulated second (us on one core):
/// `sweeps/regimes.toml`, 10^4 runs of 120 s in 108 s on 2 cores.
pub const SIM_US_PER_SECOND_HORIZON: f64 = 180.0;
/// Core seconds of the branches of one Omega0 value of `drillsweep orbits` at N = 16:
/// `sweeps/nw2013-orbits.toml` (40 values from 8 to 30 rad/s, 39 branches, 2442 orbits)
/// took 77 core-s (BENCHMARKS.md). The N = 8 run of the same branches at 12 and 20
/// rad/s took 0.78 s per value, hence the exponent 1.3 of the N scaling.
pub const ORBITS_S_PER_OMEGA0: f64 = 1.95;
/// How much slower dopri5 is than dop853 (-).
pub const DOPRI5_FACTOR: f64 = 2.2;
/// A lobe diagram, per Omega0 value (us on one core).
pub const LOBES_US_PER_OMEGA0: f64 = 430.0;

/// A Galerkin stability point at N modes (s on one core).
pub fn galerkin_seconds(n: usize) -> f64 {
    let n = n as f64;
    let t = &GALERKIN_US;
    let us = if n <= t[0].0 {
        t[0].1
    } else if let Some(w) = t.windows(2).find(|w| n <= w[1].0) {
        let (a, b) = (w[0], w[1]);
        let f = (n.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
        (a.1.ln() + f * (b.1.ln() - a.1.ln())).exp()
    } else {
        let last = t[t.len() - 1];
        last.1 * (n / last.0).powi(3)
    };
    us * 1e-6
}

/// A stability point (s on one core).
pub fn stability_seconds(o: &StabilityOptions, n: usize) -> f64 {
    match o.method {
        StabilityMethod::Galerkin => galerkin_seconds(n),
        StabilityMethod::Exact => EXACT_US * 1e-6,
    }
}

/// A first-event run at N = 64 with the exponential method, per simulated second (us on
/// one core): the mean over the bounce-vs-stick map (10^4 runs, 113 s on 2 cores); it
/// grows about like N^0.3 (the step count does not depend on N, the O(N) parts of a step
/// do).
pub const EXPO_US_PER_SECOND: f64 = 226.0;

/// A run to the horizon at N = 64 with the exponential method, per simulated second (us
/// on one core): the mean over a 20 x 20 regime map (120 s runs; most of it is dop853 in
/// the time clock near and in the stick phases).
pub const EXPO_US_PER_SECOND_HORIZON: f64 = 1740.0;

/// A simulation (s on one core).
pub fn simulation_seconds(s: &SimulationPlan, n: usize) -> f64 {
    let method = match s.options.method {
        Method::Dop853 => 1.0,
        Method::Dopri5 => DOPRI5_FACTOR,
        Method::Expo => {
            let per_second = match s.options.until {
                Until::FirstStick => EXPO_US_PER_SECOND,
                Until::Horizon => EXPO_US_PER_SECOND_HORIZON,
            };
            return per_second * 1e-6 * s.options.horizon * (n as f64 / 64.0).powf(0.3);
        }
    };
    let per_second = match s.options.until {
        Until::FirstStick => SIM_US_PER_SECOND,
        Until::Horizon => SIM_US_PER_SECOND_HORIZON,
    };
    per_second * 1e-6 * s.options.horizon * (n as f64 + 4.0) / 20.0 * method
}

/// The estimated cost of a plan.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cost {
    /// Computations (points, simulations or Omega0 values) the estimate counts.
    pub units: u64,
    /// Estimated compute time on one core (s).
    pub core_seconds: f64,
}

impl Cost {
    /// The wall time on `threads` cores (s), assuming the points spread evenly.
    pub fn wall_seconds(&self, threads: usize) -> f64 {
        self.core_seconds / threads.max(1) as f64
    }
}

/// The points of each N of a grid with `per_mode` points per N value.
fn per_modes(modes: &[usize], per_mode: u64, cost: impl Fn(usize) -> f64) -> f64 {
    modes.iter().map(|&n| per_mode as f64 * cost(n)).sum()
}

/// `drillsweep run`.
pub fn sweep(plan: &SweepPlan) -> Cost {
    let g = &plan.study.grid;
    let per_mode = g.len() / g.modes.len().max(1) as u64;
    let point = |n: usize| {
        let s = match plan.analyses {
            Analyses::Stability(ref o) | Analyses::Both(ref o, _) => stability_seconds(o, n),
            Analyses::Simulation(_) => 0.0,
        };
        s + plan
            .analyses
            .simulation()
            .map_or(0.0, |m| simulation_seconds(m, n))
    };
    Cost {
        units: g.len(),
        core_seconds: per_modes(&g.modes, per_mode, point),
    }
}

/// `drillsweep frontier`: the grid, and one bisection per W0 line from the axis
/// spacing down to the tolerance.
pub fn frontier(plan: &FrontierPlan) -> Cost {
    let g = &plan.study.grid;
    let w = &g.axes[plan.w_axis].values;
    let spacing = (w[w.len() - 1] - w[0]).abs() / (w.len() - 1) as f64;
    let bisections = (spacing / plan.tolerance).log2().ceil().max(0.0) as u64;
    let lines = g.len() / w.len() as u64;
    let sims_per_mode = g.len() / g.modes.len() as u64 + lines / g.modes.len() as u64 * bisections;
    Cost {
        units: sims_per_mode * g.modes.len() as u64,
        core_seconds: per_modes(&g.modes, sims_per_mode, |n| {
            simulation_seconds(&plan.simulation, n)
        }),
    }
}

/// `drillsweep orbits`.
pub fn orbits(plan: &crate::orbits::OrbitsPlan) -> Cost {
    let o = &plan.orbits;
    let k = o.omega0.len() as u64;
    Cost {
        units: k,
        core_seconds: k as f64 * ORBITS_S_PER_OMEGA0 * (o.modes as f64 / 16.0).powf(1.3),
    }
}

/// `drillsweep lobes`.
pub fn lobes(plan: &LobesPlan) -> Cost {
    let k = plan.lobes.omega0.len() as u64;
    Cost {
        units: k,
        core_seconds: k as f64 * LOBES_US_PER_OMEGA0 * 1e-6,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_galerkin_cost_passes_through_its_measurements_and_grows_with_n() {
        for (n, us) in GALERKIN_US {
            let t = galerkin_seconds(n as usize) * 1e6;
            assert!((t - us).abs() < 1e-9 * us, "{n}: {t} against {us}");
        }
        let mut last = 0.0;
        for n in 1..=512 {
            let t = galerkin_seconds(n);
            assert!(t >= last, "{n}");
            last = t;
        }
        assert!((galerkin_seconds(128) / galerkin_seconds(64) - 8.0).abs() < 1e-9);
    }

    #[test]
    fn a_spec_costs_its_points() {
        let spec = |extra: &str| {
            crate::spec::Spec::parse(&format!(
                "name = \"c\"\n[axes]\nw0 = [2e4, 3e4]\nomega0 = [4.0, 9.0, 31.0]\nmodes = [16, 32]\n{extra}"
            ))
            .unwrap()
        };
        let c = sweep(&spec("[stability]\n").sweep().unwrap());
        assert_eq!(c.units, 12);
        let want = 6.0 * (98.9 + 311.8) * 1e-6;
        assert!((c.core_seconds - want).abs() < 1e-12, "{c:?}");
        // Runs that go on through stick-slip (the default) and first-event runs.
        let c = sweep(&spec("[simulation]\nhorizon = 10.0\n").sweep().unwrap());
        let want = 6.0 * 180e-6 * 10.0 * (20.0 + 36.0) / 20.0;
        assert!((c.core_seconds - want).abs() < 1e-12, "{c:?}");
        let first = "[simulation]\nhorizon = 10.0\nuntil = \"first_stick\"\n";
        let c = sweep(&spec(first).sweep().unwrap());
        let want = 6.0 * 82e-6 * 10.0 * (20.0 + 36.0) / 20.0;
        assert!((c.core_seconds - want).abs() < 1e-12, "{c:?}");
        let f = spec("[simulation]\nhorizon = 10.0\n[frontier]\ntolerance = 1250.0\n")
            .frontier()
            .unwrap();
        // A 10 kN spacing halved to 1250 N: 3 bisections on each of 3 lines per N.
        assert_eq!(frontier(&f).units, 2 * (6 + 3 * 3));
        assert!((c.wall_seconds(2) - c.core_seconds / 2.0).abs() < 1e-15);
    }
}
