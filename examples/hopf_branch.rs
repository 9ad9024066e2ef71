//! The branch of periodic orbits born at the torsional Hopf point of the NW2013
//! parameter set at Omega0 = 12 rad/s, from Rust: the exact Hopf point from the lobe
//! diagram, the branch continued in W0 through its fold and its stick touch to the
//! first stick-slip orbit (docs/model.md section 8), and its special points printed
//! with the bistable range they bound.
//!
//! ```sh
//! cargo run --release --example hopf_branch
//! ```

use drillsweep_model::count::CountStats;
use drillsweep_model::lobes::{hopf_facts, LobeModel, LobeWindow};
use drillsweep_model::orbit::{continue_from_hopf, BranchOptions, Special, StopAfter};
use drillsweep_model::{Galerkin, Params};
use std::sync::Arc;

/// The exact Hopf point `(W0*, omega*)` (N, rad/s) on the stability boundary at
/// `omega0` (rad/s): from a lobe diagram of zero width, the one with `on_boundary`.
fn boundary_hopf(base: &Params, omega0: f64) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let lobes = LobeModel::new(base);
    let window = LobeWindow {
        omega0: (omega0, omega0),
        w0: (10e3, 100e3),
        resolution: 0.004,
    };
    let s = lobes
        .trace(&window, &[omega0])
        .into_iter()
        .flat_map(|l| l.samples)
        .find(|s| {
            let f = hopf_facts(
                &lobes,
                s.omega0,
                s.w0,
                s.omega,
                1e-9,
                &mut CountStats::default(),
            );
            f.on_boundary == Some(true)
        })
        .ok_or("no Hopf point on the boundary at this Omega0")?;
    Ok((s.w0, s.omega))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let omega0 = 12.0; // rad/s
    let base = Params::default();
    let (w0_star, omega_star) = boundary_hopf(&base, omega0)?;
    let galerkin = Arc::new(Galerkin::new(16));
    let opts = BranchOptions {
        window: (40e3, 80e3),
        // Through the stick touch into stick-slip, up to the first stick-slip orbit.
        stop_after: StopAfter::FoldAndTouch,
        ..BranchOptions::default()
    };
    let b = continue_from_hopf(&base, &galerkin, omega0, w0_star, omega_star, &opts)?;
    let c = &b.criticality;
    println!(
        "Hopf point W0* = {:.2} N (Galerkin {:.2} N), omega = {:.4} rad/s: {}, k_w = {:.5} rad^2/(s^2 N)",
        w0_star,
        c.w0,
        c.omega,
        c.criticality.map_or("not converged", |v| v.as_str()),
        c.k_w
    );
    println!(
        "{} rows, ended by {}; {} corrector iterations, {} integrator steps",
        b.rows.len(),
        b.end.as_str(),
        b.stats.newton_iterations,
        b.stats.steps
    );
    println!(
        "{:>12} {:>10} {:>12} {:>9} {:>9} {:>8}  special, phases",
        "W0 (N)", "period (s)", "amp_w (rad/s)", "min_chip", "min_speed", "stable"
    );
    for r in b
        .rows
        .iter()
        .filter(|r| r.special != Special::None || r.stick_fraction > 0.0)
    {
        println!(
            "{:>12.3} {:>10.6} {:>12.5} {:>9.4} {:>9.4} {:>8}  {}, {}",
            r.w0,
            r.period,
            r.amp_w,
            r.min_chip,
            r.min_speed,
            r.stable,
            r.special.as_str(),
            r.phases
        );
    }
    if let Some(fold) = b.rows.iter().find(|r| r.special == Special::Fold) {
        println!(
            "bistable: stable steady drilling and a stable cycle coexist for W0 in {:.1} .. {:.1} N",
            fold.w0, c.w0
        );
    }
    Ok(())
}
