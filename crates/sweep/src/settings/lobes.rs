//! The settings of `[lobes]`: as given ([`LobesInput`]) and validated
//! ([`LobesSettings`]), with the limits that bound what a diagram costs.

use super::{at_most, lobes_tolerance, modes, w0_window, InvalidSetting, Setting, DEFAULT_MODES};
use drillsweep_model::params::fmt_num;

/// Default `[lobes] resolution`: chords of at most 1/250 of each axis (about 3 px on a
/// default chart).
pub const DEFAULT_LOBE_RESOLUTION: f64 = 0.004;
/// Smallest `[lobes] resolution`: the points of a diagram grow as its inverse (the
/// NW2013 diagram has 6668 points at the default 0.004, 2.7e5 at this bound, about a
/// core-minute with criticality).
pub const MIN_LOBE_RESOLUTION: f64 = 1e-4;
/// Most `[lobes] omega0` values: each adds an exact point on every lobe it meets.
pub const MAX_LOBE_OMEGA0: usize = 100_000;
/// Most points of a lobe diagram, from the lobes its window can hold and its
/// resolution ([`lobe_points_bound`]): about 3 core-minutes with criticality.
pub const MAX_LOBE_POINTS: f64 = 1e6;
/// Most `[orbits] omega0` values: each starts a branch of up to `max_points` orbits
/// (about 2 core-seconds at N = 16 with the shipped settings).
pub const MAX_ORBITS_OMEGA0: usize = 10_000;
/// Largest `[orbits] max_points`: at about 30 ms an orbit (N = 16), 1e5 orbits are an
/// hour of one core per branch.
pub const MAX_ORBIT_POINTS: i64 = 100_000;

/// A bound on the points of a lobe diagram: every lobe its window can hold
/// (`candidates`, [`drillsweep_model::lobes::LobeModel::candidate_lobes`]) sampled at
/// most every `resolution` along a path of 2 window-widths, plus one exact point per
/// lobe and Omega0 value.
pub fn lobe_points_bound(candidates: f64, resolution: f64, omega0_values: usize) -> f64 {
    candidates * (2.0 / resolution + omega0_values as f64)
}

/// The settings of a `[lobes]` table as given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LobesInput {
    /// The Omega0 values (rad/s).
    pub omega0: Vec<f64>,
    /// The W0 window `{ from, to }` (N), as far as given.
    pub w0: (Option<f64>, Option<f64>),
    /// Modes for the `modes` column.
    pub modes: Option<i64>,
    /// The former coarse scan's points per Omega0.
    pub scan: Option<i64>,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: Option<f64>,
    /// Longest chord, a fraction of each axis of the window (-).
    pub resolution: Option<f64>,
    /// `all`, `boundary` or `none`.
    pub criticality: Option<String>,
}

/// At which Hopf points of a lobe diagram the criticality is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CriticalityScope {
    /// Every Hopf point (the default).
    All,
    /// The Hopf points on the stability boundary.
    Boundary,
    /// None: the diagram alone, at its own cost.
    None,
}

impl CriticalityScope {
    /// The name in a spec.
    pub fn as_str(self) -> &'static str {
        match self {
            CriticalityScope::All => "all",
            CriticalityScope::Boundary => "boundary",
            CriticalityScope::None => "none",
        }
    }
}

/// Validated `[lobes]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LobesSettings {
    /// The Omega0 values (rad/s): the diagram spans the smallest to the largest, and
    /// holds the exact Hopf points at each value besides.
    pub omega0: Vec<f64>,
    /// The W0 window (N).
    pub w0_range: (f64, f64),
    /// N for the `modes` column (the exact curves do not depend on it).
    pub modes: usize,
    /// `[lobes] scan`, the W0 points per Omega0 of a coarse scan that the exact lobes
    /// replaced: still accepted (and validated) so that older specs run, but without
    /// effect; the binary says so when it is given.
    pub scan: Option<usize>,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: f64,
    /// Longest chord between samples, a fraction of each axis of the window (-).
    pub resolution: f64,
    /// Where the criticality columns are computed.
    pub criticality: CriticalityScope,
}

impl LobesInput {
    /// The validated settings, with their defaults.
    pub fn settings(&self) -> Result<LobesSettings, InvalidSetting> {
        if let Some(bad) = self.omega0.iter().find(|x| !(**x > 0.0)) {
            return Err(InvalidSetting::new(
                Setting::LobesOmega0,
                fmt_num(*bad),
                "must be > 0 (rad/s)",
            ));
        }
        at_most(
            Setting::LobesOmega0Values,
            self.omega0.len(),
            MAX_LOBE_OMEGA0,
            "each adds an exact point on every lobe",
        )?;
        let w0_range = w0_window(Setting::LobesW0, self.w0)?;
        let modes = match self.modes {
            None => DEFAULT_MODES,
            Some(m) => modes(m as f64, Setting::LobesModes)?,
        };
        let scan = match self.scan {
            None => None,
            Some(v) if (2..=100_000).contains(&v) => Some(v as usize),
            Some(v) => {
                return Err(InvalidSetting::new(
                    Setting::LobesScan,
                    v,
                    "must be in 2..=100000",
                ))
            }
        };
        let resolution = match self.resolution {
            None => DEFAULT_LOBE_RESOLUTION,
            Some(r) if r.is_finite() && (MIN_LOBE_RESOLUTION..=0.1).contains(&r) => r,
            Some(r) => {
                return Err(InvalidSetting::new(
                    Setting::LobesResolution,
                    fmt_num(r),
                    "must be in [1e-4, 0.1]: the points of a diagram grow as 1 / resolution \
                     (the NW2013 diagram: 6668 points at 0.004, 2.7e5 and a core-minute at 1e-4)",
                ))
            }
        };
        let criticality = match self.criticality.as_deref() {
            None | Some("all") => CriticalityScope::All,
            Some("boundary") => CriticalityScope::Boundary,
            Some("none") => CriticalityScope::None,
            Some(other) => {
                return Err(InvalidSetting::new(
                    Setting::LobesCriticality,
                    other,
                    "use \"all\" (every Hopf point), \"boundary\" or \"none\"",
                ))
            }
        };
        Ok(LobesSettings {
            omega0: self.omega0.clone(),
            w0_range,
            modes,
            scan,
            tolerance: lobes_tolerance(self.tolerance)?,
            resolution,
            criticality,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lobes_settings_take_their_defaults() {
        let l = LobesInput {
            omega0: vec![1.0, 2.0],
            w0: (Some(1e4), Some(2e4)),
            ..Default::default()
        }
        .settings()
        .unwrap();
        assert_eq!(
            (l.modes, l.scan, l.tolerance, l.resolution),
            (DEFAULT_MODES, None, 1e-9, 0.004)
        );
        let e = LobesInput {
            omega0: vec![-1.0],
            w0: (Some(1e4), Some(2e4)),
            ..Default::default()
        }
        .settings()
        .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`lobes.omega0` value -1 must be > 0 (rad/s)"
        );
    }
}
