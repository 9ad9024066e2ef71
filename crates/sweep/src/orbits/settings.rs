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
use drillsweep_model::Parameter;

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
    /// The Omega0 values (rad/s); `None` when not given (a branch in Omega0).
    pub omega0: Option<Vec<f64>>,
    /// The parameter continued (`w0`, the default, or any continuous model parameter).
    pub parameter: Option<String>,
    /// The W0 window `{ from, to }` (N) of a branch in W0: where Hopf points are looked
    /// for and where the branch may go. `None` when not given.
    pub w0: Option<(Option<f64>, Option<f64>)>,
    /// The window `{ from, to }` of a branch in another parameter (its unit).
    pub window: Option<(Option<f64>, Option<f64>)>,
    /// Samples of that window for its Hopf points.
    pub scan: Option<i64>,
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
    /// The Omega0 values (rad/s), as given; empty for a branch in Omega0 (which starts
    /// from the model's W0 alone).
    pub omega0: Vec<f64>,
    /// The parameter continued.
    pub parameter: Parameter,
    /// Samples of the window where the Hopf points along a parameter other than W0 are
    /// looked for ([`drillsweep_model::hopf`]; along W0 the closed form is used).
    pub scan: usize,
    /// Galerkin modes N.
    pub modes: usize,
    /// Which Hopf points start a branch.
    pub hopf: HopfChoice,
    /// The branch settings (with the parameter's window as `window`).
    pub branch: BranchOptions,
}

/// The setting of a field of [`BranchOptions`].
fn setting_of(field: &str) -> Setting {
    match field {
        "window" => Setting::OrbitsW0,
        "step" => Setting::OrbitsStep,
        "min_step" => Setting::OrbitsMinStep,
        "max_step" => Setting::OrbitsMaxStep,
        "max_points" => Setting::OrbitsMaxPoints,
        "start_amplitude" => Setting::OrbitsStartAmplitude,
        _ => Setting::OrbitsStep,
    }
}

/// `[orbits] parameter`: `w0` (the default) or any continuous model parameter.
fn parameter(p: Option<&str>) -> Result<Parameter, InvalidSetting> {
    match p {
        None => Ok(Parameter::W0),
        Some(name) => Parameter::named(name).map_err(|e| {
            InvalidSetting::new(
                Setting::OrbitsParameter,
                name,
                format!(
                    "the parameter continued must be a continuous model parameter ({e}; `drillsweep params` lists them)"
                ),
            )
        }),
    }
}

/// Samples of a window at most: each is a certified location of the roots.
pub const MAX_ORBITS_SCAN: i64 = 100_000;
/// The default number of samples of a window.
pub const DEFAULT_ORBITS_SCAN: usize = 200;

/// The window of the continued parameter, and the Omega0 values: which keys a branch
/// in `param` takes, each checked by its rule.
fn window_and_speeds(
    input: &OrbitsInput,
    param: Parameter,
) -> Result<((f64, f64), Vec<f64>), InvalidSetting> {
    let name = param.name();
    if let (Some(v), true) = (input.scan, param == Parameter::W0) {
        return Err(InvalidSetting::new(
            Setting::OrbitsScan,
            v,
            "is for a branch in a parameter other than w0; along w0 the Hopf points come from the closed-form lobes",
        ));
    }
    let window = if param == Parameter::W0 {
        if let Some(w) = input.window {
            return Err(InvalidSetting::new(
                Setting::OrbitsWindow,
                window_text(w),
                "is the window of a parameter other than w0; a branch in w0 takes its window from `orbits.w0`",
            ));
        }
        let w0 = input.w0.unwrap_or((None, None));
        w0_window(Setting::OrbitsW0, w0)?
    } else {
        if let Some(w) = input.w0 {
            return Err(InvalidSetting::new(
                Setting::OrbitsW0,
                window_text(w),
                format!(
                    "is the window of a branch in w0; a branch in `{name}` has its window in `orbits.window` and the W0 of `[model] w0` (or the rig, or --set w0=...)"
                ),
            ));
        }
        match input.window.unwrap_or((None, None)) {
            (Some(a), Some(b)) if a.is_finite() && b.is_finite() && 0.0 < a && a < b => (a, b),
            w => {
                return Err(InvalidSetting::new(
                    Setting::OrbitsWindow,
                    window_text(w),
                    format!(
                    "must have finite from and to with 0 < from < to ({}, the unit of `{name}`)",
                    param.unit()
                ),
                ))
            }
        }
    };
    let speeds = match (&input.omega0, name) {
        (Some(v), "omega0") => {
            return Err(InvalidSetting::new(
                Setting::OrbitsOmega0,
                fmt_num(v.first().copied().unwrap_or(f64::NAN)),
                "is not taken by a branch in omega0, which is continued over `orbits.window` from the W0 of `[model] w0`",
            ))
        }
        (None, "omega0") => Vec::new(),
        (None, _) => {
            return Err(InvalidSetting::new(
                Setting::OrbitsOmega0,
                "(missing)",
                "must list the Omega0 values (rad/s) that start branches",
            ))
        }
        (Some(v), _) => v.clone(),
    };
    Ok((window, speeds))
}

fn window_text((a, b): (Option<f64>, Option<f64>)) -> String {
    let text = |x: Option<f64>| x.map_or_else(|| "(missing)".to_string(), fmt_num);
    format!("{{ from = {}, to = {} }}", text(a), text(b))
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
        let omega0 = self.omega0.as_deref().unwrap_or(&[]);
        if let Some(bad) = omega0.iter().find(|x| !(**x > 0.0 && x.is_finite())) {
            return Err(InvalidSetting::new(
                Setting::OrbitsOmega0,
                fmt_num(*bad),
                "must be finite and > 0 (rad/s)",
            ));
        }
        at_most(
            Setting::OrbitsOmega0Values,
            omega0.len(),
            MAX_ORBITS_OMEGA0,
            "each starts a branch of up to max_points orbits",
        )?;
        let parameter = parameter(self.parameter.as_deref())?;
        let (window, speeds) = window_and_speeds(self, parameter)?;
        let scan = match self.scan {
            None => DEFAULT_ORBITS_SCAN,
            Some(v) if (2..=MAX_ORBITS_SCAN).contains(&v) => v as usize,
            Some(v) => {
                return Err(InvalidSetting::new(
                    Setting::OrbitsScan,
                    v,
                    "must be in 2..=100000 (each sample locates and certifies the roots once)",
                ))
            }
        };
        let hopf = hopf(self.hopf.as_deref())?;
        let stop_after = stop_after(self.stop_after.as_deref())?;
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
            window,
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
            omega0: speeds,
            parameter,
            scan,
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
            omega0: Some(vec![12.0]),
            w0: Some((Some(40e3), Some(80e3))),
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
        assert_eq!(s.branch.window, (40e3, 80e3));
        assert_eq!((s.parameter, s.scan), (Parameter::W0, DEFAULT_ORBITS_SCAN));
        let s = OrbitsInput {
            parameter: Some("kt".into()),
            w0: None,
            window: Some((Some(300.0), Some(1500.0))),
            ..input()
        }
        .settings()
        .unwrap();
        assert_eq!(s.parameter.name(), "kt");
        assert_eq!(
            (s.branch.window, s.omega0.as_slice()),
            ((300.0, 1500.0), &[12.0][..])
        );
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
                    omega0: Some(vec![12.0, -1.0]),
                    ..input()
                },
                Setting::OrbitsOmega0,
                "> 0",
            ),
            (
                OrbitsInput {
                    parameter: Some("blades".into()),
                    ..input()
                },
                Setting::OrbitsParameter,
                "whole number",
            ),
            (
                OrbitsInput {
                    parameter: Some("torque".into()),
                    ..input()
                },
                Setting::OrbitsParameter,
                "unknown parameter",
            ),
            (
                OrbitsInput {
                    parameter: Some("kt".into()),
                    ..input()
                },
                Setting::OrbitsW0,
                "orbits.window",
            ),
            (
                OrbitsInput {
                    parameter: Some("kt".into()),
                    w0: None,
                    ..input()
                },
                Setting::OrbitsWindow,
                "N m/rad",
            ),
            (
                OrbitsInput {
                    scan: Some(100),
                    ..input()
                },
                Setting::OrbitsScan,
                "closed-form lobes",
            ),
            (
                OrbitsInput {
                    window: Some((Some(1.0), Some(2.0))),
                    ..input()
                },
                Setting::OrbitsWindow,
                "orbits.w0",
            ),
            (
                OrbitsInput {
                    parameter: Some("omega0".into()),
                    w0: None,
                    window: Some((Some(5.0), Some(20.0))),
                    ..input()
                },
                Setting::OrbitsOmega0,
                "not taken",
            ),
            (
                OrbitsInput {
                    parameter: Some("kappa".into()),
                    w0: None,
                    omega0: None,
                    window: Some((Some(0.01), Some(0.1))),
                    ..input()
                },
                Setting::OrbitsOmega0,
                "must list",
            ),
            (
                OrbitsInput {
                    parameter: Some("kappa".into()),
                    w0: None,
                    window: Some((Some(0.01), Some(0.1))),
                    scan: Some(1),
                    ..input()
                },
                Setting::OrbitsScan,
                "2..=",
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
                    w0: Some((Some(5e4), Some(4e4))),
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
