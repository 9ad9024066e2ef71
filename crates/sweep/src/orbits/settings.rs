//! The settings of `[orbits]`: as given ([`OrbitsInput`]) and validated
//! ([`OrbitsSettings`]). The rules of the branch's own settings are the model's
//! ([`BranchOptions::validate`]); the window, the parameter, the modes and the choice of
//! Hopf points are the sweep's.

use crate::settings::{
    at_most, modes, w0_window, InvalidSetting, Setting, DEFAULT_MODES, MAX_ORBITS_OMEGA0,
    MAX_ORBIT_POINTS,
};
use drillsweep_model::orbit::{BranchOptions, OrbitError, StopAfter};
use drillsweep_model::params::fmt_num;

/// Which Hopf points at each Omega0 start a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HopfChoice {
    /// The Hopf points on the stability boundary (every other root stable): the
    /// branches that decide what steady drilling coexists with. The default.
    Boundary,
    /// Every Hopf point in the window.
    All,
}

impl HopfChoice {
    /// The name in a spec.
    pub fn as_str(self) -> &'static str {
        match self {
            HopfChoice::Boundary => "boundary",
            HopfChoice::All => "all",
        }
    }
}

/// The settings of an `[orbits]` table as given; `None` takes the default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OrbitsInput {
    /// The Omega0 values (rad/s).
    pub omega0: Vec<f64>,
    /// The parameter continued (`w0`).
    pub parameter: Option<String>,
    /// The W0 window `{ from, to }` (N): where Hopf points are looked for and where the
    /// branch may go.
    pub w0: (Option<f64>, Option<f64>),
    /// Galerkin modes N.
    pub modes: Option<i64>,
    /// `boundary` or `all`.
    pub hopf: Option<String>,
    /// First arclength step (-).
    pub step: Option<f64>,
    /// Smallest arclength step (-).
    pub min_step: Option<f64>,
    /// Largest arclength step (-).
    pub max_step: Option<f64>,
    /// Rows per branch at most.
    pub max_points: Option<i64>,
    /// Bit-speed amplitude of the first orbit, a fraction of Omega0 (-).
    pub start_amplitude: Option<f64>,
    /// Whether branches go on through grazing and stick touch.
    pub through_switches: Option<bool>,
    /// `none` or `fold_and_touch`.
    pub stop_after: Option<String>,
}

/// Validated `[orbits]`.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitsSettings {
    /// The Omega0 values (rad/s), as given.
    pub omega0: Vec<f64>,
    /// Galerkin modes N.
    pub modes: usize,
    /// Which Hopf points start a branch.
    pub hopf: HopfChoice,
    /// The branch settings (with the W0 window as `w0_range`).
    pub branch: BranchOptions,
}

/// The setting of a field of [`BranchOptions`].
fn setting_of(field: &str) -> Setting {
    match field {
        "w0" => Setting::OrbitsW0,
        "step" => Setting::OrbitsStep,
        "min_step" => Setting::OrbitsMinStep,
        "max_step" => Setting::OrbitsMaxStep,
        "max_points" => Setting::OrbitsMaxPoints,
        "start_amplitude" => Setting::OrbitsStartAmplitude,
        _ => Setting::OrbitsStep,
    }
}

/// `[orbits] parameter`: `w0`, the default.
fn parameter(p: Option<&str>) -> Result<(), InvalidSetting> {
    match p {
        None | Some("w0") => Ok(()),
        Some(other) => Err(InvalidSetting::new(
            Setting::OrbitsParameter,
            other,
            "the parameter continued must be \"w0\" (the weight on bit, N)",
        )),
    }
}

/// `[orbits] hopf`: `boundary` (the default) or `all`.
fn hopf(h: Option<&str>) -> Result<HopfChoice, InvalidSetting> {
    match h {
        None | Some("boundary") => Ok(HopfChoice::Boundary),
        Some("all") => Ok(HopfChoice::All),
        Some(other) => Err(InvalidSetting::new(
            Setting::OrbitsHopf,
            other,
            "use \"boundary\" (the Hopf points on the stability boundary) or \"all\"",
        )),
    }
}

/// `[orbits] stop_after`: `none` (the default) or `fold_and_touch`.
fn stop_after(v: Option<&str>) -> Result<StopAfter, InvalidSetting> {
    match v {
        None | Some("none") => Ok(StopAfter::None),
        Some("fold_and_touch") => Ok(StopAfter::FoldAndTouch),
        Some(other) => Err(InvalidSetting::new(
            Setting::OrbitsStopAfter,
            other,
            "use \"none\" (run to max_points or the end of the w0 window) or \"fold_and_touch\" (stop once a branch has its fold and its first grazing or stick touch)",
        )),
    }
}

impl OrbitsInput {
    /// The validated settings, with their defaults.
    pub fn settings(&self) -> Result<OrbitsSettings, InvalidSetting> {
        if let Some(bad) = self.omega0.iter().find(|x| !(**x > 0.0 && x.is_finite())) {
            return Err(InvalidSetting::new(
                Setting::OrbitsOmega0,
                fmt_num(*bad),
                "must be finite and > 0 (rad/s)",
            ));
        }
        at_most(
            Setting::OrbitsOmega0Values,
            self.omega0.len(),
            MAX_ORBITS_OMEGA0,
            "each starts a branch of up to max_points orbits",
        )?;
        parameter(self.parameter.as_deref())?;
        let hopf = hopf(self.hopf.as_deref())?;
        let stop_after = stop_after(self.stop_after.as_deref())?;
        let w0_range = w0_window(Setting::OrbitsW0, self.w0)?;
        let modes = match self.modes {
            None => DEFAULT_MODES,
            Some(m) => modes(m as f64, Setting::OrbitsModes)?,
        };
        let d = BranchOptions::default();
        let max_points = match self.max_points {
            None => d.max_points,
            Some(v) if (2..=MAX_ORBIT_POINTS).contains(&v) => v as usize,
            Some(v) => {
                return Err(InvalidSetting::new(
                    Setting::OrbitsMaxPoints,
                    v,
                    "must be in 2..=100000 (at about 30 ms an orbit, 1e5 are an hour of one core per branch)",
                ))
            }
        };
        let branch = BranchOptions {
            w0_range,
            step: self.step.unwrap_or(d.step),
            min_step: self.min_step.unwrap_or(d.min_step),
            max_step: self.max_step.unwrap_or(d.max_step),
            max_points,
            start_amplitude: self.start_amplitude.unwrap_or(d.start_amplitude),
            through_switches: self.through_switches.unwrap_or(d.through_switches),
            stop_after,
            ..d
        };
        branch.validate().map_err(|e| match e {
            OrbitError::Setting { field, value, rule } => InvalidSetting {
                setting: setting_of(field),
                value: fmt_num(value),
                rule: rule.to_string(),
                message: e.to_string(),
            },
            other => InvalidSetting::new(Setting::OrbitsStep, "", other.to_string()),
        })?;
        Ok(OrbitsSettings {
            omega0: self.omega0.clone(),
            modes,
            hopf,
            branch,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input() -> OrbitsInput {
        OrbitsInput {
            omega0: vec![12.0],
            w0: (Some(40e3), Some(80e3)),
            ..OrbitsInput::default()
        }
    }

    #[test]
    fn defaults_are_the_models() {
        let s = input().settings().unwrap();
        assert_eq!(s.modes, DEFAULT_MODES);
        assert_eq!(s.hopf, HopfChoice::Boundary);
        let d = BranchOptions::default();
        assert_eq!((s.branch.step, s.branch.max_points), (d.step, d.max_points));
        assert_eq!(s.branch.w0_range, (40e3, 80e3));
        assert_eq!(
            (s.branch.through_switches, s.branch.stop_after),
            (true, StopAfter::None)
        );
        let s = OrbitsInput {
            through_switches: Some(false),
            stop_after: Some("fold_and_touch".into()),
            ..input()
        }
        .settings()
        .unwrap();
        assert_eq!(
            (s.branch.through_switches, s.branch.stop_after),
            (false, StopAfter::FoldAndTouch)
        );
    }

    #[test]
    fn each_bad_value_is_refused_with_its_setting_and_rule() {
        let cases: Vec<(OrbitsInput, Setting, &str)> = vec![
            (
                OrbitsInput {
                    omega0: vec![12.0, -1.0],
                    ..input()
                },
                Setting::OrbitsOmega0,
                "> 0",
            ),
            (
                OrbitsInput {
                    parameter: Some("kappa".into()),
                    ..input()
                },
                Setting::OrbitsParameter,
                "\"w0\"",
            ),
            (
                OrbitsInput {
                    hopf: Some("some".into()),
                    ..input()
                },
                Setting::OrbitsHopf,
                "\"all\"",
            ),
            (
                OrbitsInput {
                    w0: (Some(5e4), Some(4e4)),
                    ..input()
                },
                Setting::OrbitsW0,
                "from < to",
            ),
            (
                OrbitsInput {
                    modes: Some(0),
                    ..input()
                },
                Setting::OrbitsModes,
                "whole number",
            ),
            (
                OrbitsInput {
                    step: Some(-0.1),
                    ..input()
                },
                Setting::OrbitsStep,
                "> 0",
            ),
            (
                OrbitsInput {
                    step: Some(0.5),
                    ..input()
                },
                Setting::OrbitsStep,
                "[min_step, max_step]",
            ),
            (
                OrbitsInput {
                    max_step: Some(f64::NAN),
                    ..input()
                },
                Setting::OrbitsMaxStep,
                "finite",
            ),
            (
                OrbitsInput {
                    max_points: Some(1),
                    ..input()
                },
                Setting::OrbitsMaxPoints,
                "2..=",
            ),
            (
                OrbitsInput {
                    start_amplitude: Some(0.7),
                    ..input()
                },
                Setting::OrbitsStartAmplitude,
                "(0, 0.5)",
            ),
            (
                OrbitsInput {
                    stop_after: Some("fold".into()),
                    ..input()
                },
                Setting::OrbitsStopAfter,
                "\"fold_and_touch\"",
            ),
        ];
        for (inp, setting, rule) in cases {
            let e = inp.settings().unwrap_err();
            assert_eq!(e.setting, setting, "{e:?}");
            assert!(e.rule.contains(rule), "{e:?}");
        }
    }
}
