//! Serializable reports of single-point commands (`stability`, `simulate`): the JSON
//! contract and the human-readable tables.

use drillsweep_model::locate::ExactStats;
use drillsweep_model::params::Num;
use drillsweep_model::simulate::{
    Perturbation, SimEvent, SimOptions, SimResult, SimStats, SimTermination,
};
use drillsweep_model::stability::{Root, Stability, StabilityStatus};
use drillsweep_model::{Derived, Model, Params};
use drillsweep_sweep::io::PerturbationRecord;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The steady cutting state, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct Steady {
    /// Depth of cut per revolution (m).
    pub d0: f64,
    /// Penetration rate (m/s).
    pub v0: f64,
    /// Steady twist (rad).
    pub phi_s: f64,
    /// Blade-passing delay (s).
    pub tau0: f64,
}

impl Steady {
    /// The steady state in one line, each number with 6 significant digits.
    pub fn line(&self) -> String {
        format!(
            "steady: d0 = {} m, V0 = {} m/s, phi_s = {} rad, tau0 = {} s",
            Num(self.d0),
            Num(self.v0),
            Num(self.phi_s),
            Num(self.tau0)
        )
    }
}

impl From<&Derived> for Steady {
    fn from(d: &Derived) -> Self {
        Steady {
            d0: d.d0,
            v0: d.v0,
            phi_s: d.phi_s,
            tau0: d.tau0,
        }
    }
}

/// The rightmost verified root.
#[derive(Debug, Clone, Serialize)]
pub struct Rightmost {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// `axial`, `torsional` or `surface`.
    pub kind: &'static str,
    /// Distance from the Galerkin eigenvalue to the polished root (1/s); for source
    /// `exact`, the last Newton step.
    pub error: f64,
    /// `galerkin` or `exact` (located on det Delta alone).
    pub source: &'static str,
}

/// One eigenvalue of the Galerkin model, polished when verified.
#[derive(Debug, Clone, Serialize)]
pub struct Eigenvalue {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Whether it is a true root of `det Delta`.
    pub verified: bool,
    /// Distance between the Galerkin value and the polished root (1/s).
    pub error: f64,
    /// `axial`, `torsional` or `surface`.
    pub kind: &'static str,
    /// The Galerkin eigenvalue's real part (1/s).
    pub galerkin_re: f64,
    /// The Galerkin eigenvalue's imaginary part (rad/s).
    pub galerkin_im: f64,
    /// Relative residual of `det Delta` at `(re, im)`.
    pub residual: f64,
    /// `galerkin` or `exact` (located on det Delta alone: no Galerkin value).
    pub source: &'static str,
}

impl From<&Root> for Eigenvalue {
    fn from(r: &Root) -> Self {
        Eigenvalue {
            re: r.re,
            im: r.im,
            verified: r.verified,
            error: r.error,
            kind: r.kind.as_str(),
            galerkin_re: r.galerkin_re,
            galerkin_im: r.galerkin_im,
            residual: r.residual,
            source: r.source.as_str(),
        }
    }
}

/// The JSON object of `drillsweep stability --json`.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityReport {
    /// Every parameter, resolved (SI).
    pub params: BTreeMap<&'static str, f64>,
    /// Number of Galerkin modes N.
    pub modes: usize,
    /// The steady state.
    pub steady: Steady,
    /// `converged`, `uncertified`, `eigen_no_convergence` or `no_verified_root`.
    pub status: &'static str,
    /// The same as `status`, under the name of its Parquet column.
    pub stability_status: &'static str,
    /// `galerkin` or `exact`.
    pub method: &'static str,
    /// No root with Re > tolerance, certified by the exact count; null without a
    /// verdict.
    pub stable: Option<bool>,
    /// Number of roots with Re > tolerance (conjugates counted); null without a verdict.
    pub n_unstable: Option<usize>,
    /// The same number by the argument principle on det Delta, independent of N; null
    /// when the count could not be made.
    pub n_unstable_exact: Option<usize>,
    /// Whether the reported roots account for every root the count finds.
    pub certified: bool,
    /// Every root with Re above this line (1/s) is listed; null when not certified.
    pub complete_right_of: Option<f64>,
    /// Why there is no verdict, and what would give one; null with a verdict.
    pub message: Option<String>,
    /// Largest real part of a root (1/s), certified; null without a verdict.
    pub spectral_abscissa: f64,
    /// The tolerance used (1/s).
    pub tolerance: f64,
    /// The rightmost verified root (without a verdict: the best one known).
    pub rightmost: Option<Rightmost>,
    /// Number of verified and of spurious roots.
    pub n_verified: usize,
    /// Number of spurious roots.
    pub n_spurious: usize,
    /// All roots, rightmost first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// The work of the exact count and locator: evaluations of det Delta, contours,
    /// Newton runs and steps, subdivision boxes.
    pub work: ExactStats,
}

/// The parameters as an ordered name -> value map.
pub fn params_map(p: &Params) -> BTreeMap<&'static str, f64> {
    p.entries().into_iter().collect()
}

impl StabilityReport {
    /// Builds the report of one analysis.
    pub fn new(model: &Model, s: &Stability, roots: &[Root]) -> Self {
        let verdict = s.status == StabilityStatus::Converged;
        StabilityReport {
            params: params_map(&model.params),
            modes: model.modes(),
            steady: Steady::from(&model.derived),
            status: s.status.as_str(),
            stability_status: s.status.as_str(),
            method: s.method.as_str(),
            stable: verdict.then_some(s.stable),
            n_unstable: verdict.then_some(s.n_unstable),
            n_unstable_exact: s.n_unstable_exact,
            certified: s.certified,
            complete_right_of: s.certified.then_some(s.complete_right_of),
            message: drillsweep_sweep::point::stability_message(s, &model.params),
            spectral_abscissa: s.spectral_abscissa,
            tolerance: s.tolerance,
            rightmost: s.rightmost.map(|r| Rightmost {
                re: r.re,
                im: r.im,
                kind: r.kind.as_str(),
                error: r.error,
                source: r.source.as_str(),
            }),
            n_verified: s.n_verified,
            n_spurious: s.n_spurious,
            eigenvalues: roots.iter().map(Eigenvalue::from).collect(),
            work: s.work,
        }
    }

    /// The readable table of `drillsweep stability`: the point, the verdict, the count,
    /// then one line per root.
    pub fn table(&self) -> String {
        let mut o = self.summary();
        self.roots_table(&mut o);
        o
    }

    /// The lines above the roots: point, steady state, verdict, counts.
    fn summary(&self) -> String {
        let mut o = String::new();
        let p = &self.params;
        let _ = writeln!(
            o,
            "W0 = {} N, Omega0 = {} rad/s, N = {} modes, method {}",
            Num(p["w0"]),
            Num(p["omega0"]),
            self.modes,
            self.method
        );
        let _ = writeln!(o, "{}", self.steady.line());
        match (&self.rightmost, self.stable, self.n_unstable) {
            (Some(r), Some(stable), Some(n)) => {
                let _ = writeln!(
                    o,
                    "verdict: {} ({} unstable, tolerance {:e} 1/s, certified by the exact count); rightmost {:.6} {} {:.6} i ({}, {}, error {:.1e})",
                    if stable { "STABLE" } else { "UNSTABLE" },
                    n,
                    self.tolerance,
                    r.re,
                    if r.im < 0.0 { "-" } else { "+/-" },
                    r.im.abs(),
                    r.kind,
                    r.source,
                    r.error
                );
            }
            _ => {
                let _ = writeln!(
                    o,
                    "verdict: none ({})",
                    self.message.as_deref().unwrap_or(self.status)
                );
            }
        }
        let exact = self
            .eigenvalues
            .iter()
            .filter(|e| e.source == "exact")
            .count();
        let _ = write!(
            o,
            "{} roots: {} verified, {} spurious",
            self.eigenvalues.len(),
            self.n_verified,
            self.n_spurious
        );
        if exact > 0 && self.method == "galerkin" {
            let _ = write!(
                o,
                "; {exact} located on det Delta that the Galerkin spectrum missed"
            );
        }
        let _ = writeln!(
            o,
            "; exact count: {} evaluations of det Delta\n",
            self.work.count.evaluations
        );
        o
    }

    /// One line per root, under a header.
    fn roots_table(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "{:>14} {:>14}  {:<9} {:>9}  {:<10} {:>14} {:>14}",
            "re (1/s)", "im (rad/s)", "status", "error", "kind", "galerkin re", "galerkin im"
        );
        for e in &self.eigenvalues {
            let status = match (e.verified, e.source) {
                (true, "exact") => "exact",
                (true, _) => "verified",
                _ => "spurious",
            };
            let g = |v: f64| {
                if v.is_finite() {
                    format!("{v:>14.6}")
                } else {
                    format!("{:>14}", "-")
                }
            };
            let _ = writeln!(
                o,
                "{:>14.6} {:>14.6}  {:<9} {:>9.1e}  {:<10} {} {}",
                e.re,
                e.im,
                status,
                e.error,
                e.kind,
                g(e.galerkin_re),
                g(e.galerkin_im)
            );
        }
    }
}

/// One event, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct EventEntry {
    /// `bounce`, `recontact`, `stick`, `slip` or `lift_off`.
    pub kind: &'static str,
    /// Event time (s).
    pub t: f64,
}

/// The JSON object of `drillsweep simulate --json`.
#[derive(Debug, Clone, Serialize)]
pub struct SimulateReport {
    /// Every parameter, resolved (SI).
    pub params: BTreeMap<&'static str, f64>,
    /// Number of Galerkin modes N.
    pub modes: usize,
    /// The steady state.
    pub steady: Steady,
    /// The initial perturbation.
    pub perturbation: PerturbationRecord,
    /// Horizon (s).
    pub horizon: f64,
    /// Relative tolerance (-).
    pub rtol: f64,
    /// Absolute tolerance relative to the state scales (-).
    pub atol: f64,
    /// The integrator: `dop853`, `dopri5` or `expo`.
    pub method: &'static str,
    /// `bounce_first`, `stick_first`, `none` or `failed`.
    pub outcome: &'static str,
    /// Time of the first bit-bounce (s), or null.
    pub first_bounce: Option<f64>,
    /// Time of the stick (s), or null.
    pub first_stick: Option<f64>,
    /// Every event in order.
    pub events: Vec<EventEntry>,
    /// `reached_horizon`, `stick`, `reverse_rotation`, `step_too_small`, `non_finite`
    /// or `max_steps`.
    pub termination: &'static str,
    /// Time the run ended (s).
    pub t_end: f64,
    /// For `step_too_small`, the rejected step (s); else null.
    pub step_h: Option<f64>,
    /// Phase at the end: `cutting`, `interrupted` or `stick`.
    pub final_phase: &'static str,
    /// Where the run was to stop: `horizon` or `first_stick`.
    pub until: &'static str,
    /// The analysis window, a fraction of the horizon (-).
    pub window: f64,
    /// Start and end of the analysis window (s); null without long-run statistics
    /// (`until = first_stick`, or a run that ended before its window).
    pub window_start: Option<f64>,
    /// End of the analysis window (s).
    pub window_end: Option<f64>,
    /// Bit-bounces in the window (contact lost while cutting or stuck).
    pub n_bounce: Option<u32>,
    /// Sticks in the window.
    pub n_stick: Option<u32>,
    /// Slips in the window.
    pub n_slip: Option<u32>,
    /// Fraction of the window spent stuck (-).
    pub stick_fraction: Option<f64>,
    /// Fraction of the window spent off the rock (-).
    pub air_fraction: Option<f64>,
    /// `(max - min of Omega0 + w) / (2 Omega0)` over the window (-).
    pub severity: Option<f64>,
    /// `max(Omega0 + w) / Omega0` over the window (-).
    pub peak_speed_ratio: Option<f64>,
    /// `steady`, `oscillating`, `stick_slip`, `bit_bounce` or `stick_slip_and_bounce`;
    /// null for a run that did not reach its horizon.
    pub regime: Option<&'static str>,
    /// Decay rate of the bit-speed oscillation over the window (1/s), negative when it
    /// grows; null with events in the window (docs/model.md section 7).
    pub decay_rate: Option<f64>,
    /// Work counters: accepted, rejected, rhs_calls, events.
    pub stats: SimStats,
    /// Accepted steps (`stats.accepted`), under the name of its Parquet column.
    pub steps: u64,
    /// Rejected steps (`stats.rejected`), under the name of its Parquet column.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations (`stats.rhs_calls`), under the name of its Parquet
    /// column.
    pub rhs_calls: u64,
    /// Number of events (the length of `events`), as the Parquet column.
    pub n_events: usize,
    /// The trajectory file written, if any.
    pub trajectory: Option<String>,
    /// Number of trajectory samples written (0 without a file).
    pub samples: usize,
}

impl SimulateReport {
    /// Builds the report of one run.
    pub fn new(
        model: &Model,
        pert: &Perturbation,
        opts: &SimOptions,
        r: &SimResult,
        events: &[SimEvent],
    ) -> Self {
        SimulateReport {
            params: params_map(&model.params),
            modes: model.modes(),
            steady: Steady::from(&model.derived),
            perturbation: PerturbationRecord::from(pert),
            horizon: opts.horizon,
            rtol: opts.rtol,
            atol: opts.atol_or_default(),
            method: opts.method.as_str(),
            outcome: r.outcome.as_str(),
            first_bounce: r.first_bounce,
            first_stick: r.first_stick,
            events: events
                .iter()
                .map(|e| EventEntry {
                    kind: e.kind.as_str(),
                    t: e.t,
                })
                .collect(),
            termination: r.termination.as_str(),
            t_end: r.termination.t(),
            step_h: match r.termination {
                SimTermination::StepTooSmall { h, .. } => Some(h),
                _ => None,
            },
            final_phase: r.final_phase.as_str(),
            until: opts.until.as_str(),
            window: opts.window,
            window_start: r.long_run.map(|l| l.window_start),
            window_end: r.long_run.map(|l| l.window_end),
            n_bounce: r.long_run.map(|l| l.n_bounce),
            n_stick: r.long_run.map(|l| l.n_stick),
            n_slip: r.long_run.map(|l| l.n_slip),
            stick_fraction: r.long_run.map(|l| l.stick_fraction),
            air_fraction: r.long_run.map(|l| l.air_fraction),
            severity: r.long_run.map(|l| l.severity),
            peak_speed_ratio: r.long_run.map(|l| l.peak_speed_ratio),
            regime: r.long_run.and_then(|l| l.regime).map(|g| g.as_str()),
            decay_rate: r.long_run.and_then(|l| l.decay_rate),
            stats: r.stats,
            steps: r.stats.accepted,
            rejected_steps: r.stats.rejected,
            rhs_calls: r.stats.rhs_calls,
            n_events: events.len(),
            trajectory: None,
            samples: 0,
        }
    }

    /// The line of the long-run statistics, when the run has them.
    fn long_run_line(&self) -> Option<String> {
        let (a, b) = (self.window_start?, self.window_end?);
        let f = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4}"));
        let n = |x: Option<u32>| x.unwrap_or(0);
        Some(format!(
                "window {} to {} s: regime {}; {} bounces, {} sticks, stick fraction {}, air fraction {}, severity {}, peak speed {} x Omega0{}",
                Num(a),
                Num(b),
                self.regime.unwrap_or("- (the run ended early)"),
                n(self.n_bounce),
                n(self.n_stick),
                f(self.stick_fraction),
                f(self.air_fraction),
                f(self.severity),
                f(self.peak_speed_ratio),
                self.decay_rate
                    .map_or(String::new(), |r| format!(", decay rate {} 1/s", Num(r)))
            ))
    }

    /// The readable table of `drillsweep simulate`.
    pub fn table(&self) -> String {
        let mut o = String::new();
        let p = &self.params;
        let _ = writeln!(
            o,
            "W0 = {} N, Omega0 = {} rad/s, N = {} modes, horizon {} s, rtol {}, {}",
            Num(p["w0"]),
            Num(p["omega0"]),
            self.modes,
            Num(self.horizon),
            Num(self.rtol),
            self.method
        );
        let q = &self.perturbation;
        let _ = match q.eigenvector {
            Some(a) => writeln!(o, "start: leading eigenvector, amplitude {} c0", Num(a)),
            None => writeln!(
                o,
                "start: steady state + dx = {} m, dv = {} m/s, dw = {} rad/s",
                Num(q.dx.unwrap_or(0.0)),
                Num(q.dv.unwrap_or(0.0)),
                Num(q.dw.unwrap_or(0.0))
            ),
        };
        let fmt = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.9} s"));
        let _ = writeln!(
            o,
            "outcome: {}; first bounce {}, first stick {}",
            self.outcome,
            fmt(self.first_bounce),
            fmt(self.first_stick)
        );
        let _ = writeln!(
            o,
            "termination: {} at t = {:.9} s{}",
            self.termination,
            self.t_end,
            self.step_h
                .map_or(String::new(), |h| format!(" (step {h:e} s)"))
        );
        let s = &self.stats;
        let _ = writeln!(
            o,
            "work: {} accepted, {} rejected steps, {} rhs calls",
            s.accepted, s.rejected, s.rhs_calls
        );
        if let Some(line) = self.long_run_line() {
            let _ = writeln!(o, "{line}");
        }
        let _ = writeln!(o, "{} events:", self.events.len());
        // A long run has hundreds: the first ones here, all of them in --json.
        const SHOWN: usize = 30;
        for e in self.events.iter().take(SHOWN) {
            let _ = writeln!(o, "  {:<10} {:.9} s", e.kind, e.t);
        }
        if self.events.len() > SHOWN {
            let _ = writeln!(
                o,
                "  ... {} more (--json lists them all)",
                self.events.len() - SHOWN
            );
        }
        if let Some(path) = &self.trajectory {
            let _ = writeln!(o, "trajectory: {} samples -> {path}", self.samples);
        }
        o
    }
}
