//! Every setting of a command in one place: its name, its key in a spec, its rule and
//! its default. A spec ([`crate::spec`]) and the command line (the `drillsweep` binary)
//! both resolve their values here, so that a setting has one rule and one default
//! wherever it is given.
//!
//! Where the model has the rule (`SimOptions::validate`, `StabilityOptions::validate`,
//! `Perturbation::validate`, `validate_modes`), the model's validator is the only
//! check, and its error is mapped to the [`Setting`]; the defaults are the model's
//! `Default` values. The rules that are the sweep's own (`[lobes]`, `[frontier]`,
//! `[output]`, run options) are written here and nowhere else.
//!
//! An [`InvalidSetting`] names the setting, the value and the rule; a spec words it
//! with the spec key and the line and column ([`InvalidSetting::spec_message`]), the
//! binary with the flag.

mod inputs;
mod lobes;
mod setting;

use crate::shard::Shard;
use drillsweep_model::params::{fmt_num, validate_modes, MAX_MODES};
use drillsweep_model::simulate::Perturbation;
pub use inputs::{lobes_tolerance, PerturbationInput, SimulationInput, StabilityInput};
pub use lobes::*;
pub use setting::{InvalidSetting, Setting, ValueKind};
use std::path::PathBuf;

/// Default number of Galerkin modes N: `--modes`, `[axes] modes`, `[lobes] modes`.
pub const DEFAULT_MODES: usize = 16;
/// Default trajectory sampling interval (s) of `drillsweep simulate --trajectory`.
pub const DEFAULT_SAMPLE_DT: f64 = 0.01;
/// The perturbation of a spec's `[simulation]` without a `perturbation` key: a kick of
/// `dv = 0.01` m/s. (On the command line the offsets are flags, each 0 when absent.)
pub const DEFAULT_SPEC_PERTURBATION: Perturbation = Perturbation::Offsets {
    dx: 0.0,
    dv: 0.01,
    dw: 0.0,
};
/// Largest `[output] row_group` (rows).
pub const MAX_ROW_GROUP: usize = 1 << 20;
/// Largest grid accepted (points), checked on the axis lengths before any axis is
/// made: 1e8 rows are about 30 GB of Parquet and, at a millisecond a point, more than
/// a day on one core. A larger study is several specs.
pub const MAX_POINTS: u64 = 100_000_000;

/// A number of Galerkin modes (`--modes`, `[axes] modes`, `[lobes] modes`): a whole
/// number in `1..=MAX_MODES` (the model's `validate_modes`).
pub fn modes(value: f64, setting: Setting) -> Result<usize, InvalidSetting> {
    validate_modes(value).map_err(|e| InvalidSetting {
        setting,
        value: fmt_num(value),
        rule: format!("must be a whole number in 1..={MAX_MODES}"),
        message: e.to_string(),
    })
}

/// A list setting of at most `max` values; `why` says what each value costs.
pub(crate) fn at_most(
    setting: Setting,
    len: usize,
    max: usize,
    why: &str,
) -> Result<(), InvalidSetting> {
    if len <= max {
        return Ok(());
    }
    Err(InvalidSetting::new(
        setting,
        len,
        format!("has {len} values, more than {max}: {why}"),
    ))
}

/// A W0 window `{ from, to }` (N) as given: finite, with `0 < from < to`.
pub(crate) fn w0_window(
    setting: Setting,
    w0: (Option<f64>, Option<f64>),
) -> Result<(f64, f64), InvalidSetting> {
    match w0 {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && 0.0 < a && a < b => Ok((a, b)),
        (a, b) => {
            let text = |x: Option<f64>| x.map_or_else(|| "(missing)".to_string(), fmt_num);
            Err(InvalidSetting::new(
                setting,
                format!("{{ from = {}, to = {} }}", text(a), text(b)),
                "must have finite from and to with 0 < from < to (N)",
            ))
        }
    }
}

/// A spec's `name`: not blank (surrounding space removed).
pub fn name(value: &str) -> Result<String, InvalidSetting> {
    let name = value.trim();
    if name.is_empty() {
        Err(InvalidSetting::new(
            Setting::Name,
            value,
            "must not be empty",
        ))
    } else {
        Ok(name.to_string())
    }
}

/// A count for messages: exact up to 1e12, then with 6 significant digits (`1e20`).
fn count_text(n: u128) -> String {
    if n < 1_000_000_000_000 {
        n.to_string()
    } else {
        fmt_num(n as f64)
    }
}

/// The size of a grid from its axis lengths (`(name, length)`, `modes` included): the
/// exact product, refused above [`MAX_POINTS`] with the true count (no saturation),
/// before any axis is made.
pub fn grid_size(axes: &[(&str, u64)]) -> Result<u64, InvalidSetting> {
    let exact = axes
        .iter()
        .try_fold(1u128, |acc, (_, n)| acc.checked_mul(*n as u128));
    match exact {
        Some(n) if n <= MAX_POINTS as u128 => Ok(n as u64),
        _ => {
            let count = exact.map_or_else(
                || {
                    let f: f64 = axes.iter().map(|(_, n)| *n as f64).product();
                    fmt_num(f)
                },
                count_text,
            );
            let factors = axes
                .iter()
                .map(|(k, n)| format!("{k} {}", count_text(*n as u128)))
                .collect::<Vec<_>>()
                .join(" x ");
            Err(InvalidSetting::new(
                Setting::GridSize,
                &count,
                format!(
                    "has {count} points ({factors}), more than the limit of {} points: use fewer steps or split the study into several specs",
                    count_text(MAX_POINTS as u128)
                ),
            ))
        }
    }
}

/// `[frontier] tolerance` (N): bisection stops when the W0 bracket is narrower.
pub fn frontier_tolerance(value: f64) -> Result<f64, InvalidSetting> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(InvalidSetting::new(
            Setting::FrontierTolerance,
            fmt_num(value),
            "must be finite and > 0 (N)",
        ))
    }
}

/// `[output] row_group` (rows per row group and per resume checkpoint): given, or 256
/// with simulation (slow points: frequent checkpoints) and 4096 without.
pub fn row_group(value: Option<i64>, simulation: bool) -> Result<usize, InvalidSetting> {
    match value {
        None if simulation => Ok(256),
        None => Ok(4096),
        Some(r) if (1..=MAX_ROW_GROUP as i64).contains(&r) => Ok(r as usize),
        Some(r) => Err(InvalidSetting::new(
            Setting::RowGroup,
            r,
            format!("must be in 1..={MAX_ROW_GROUP}"),
        )),
    }
}

/// `[output] path`: given (not blank), or `results/<name>.parquet`.
pub fn output_path(value: Option<&str>, name: &str) -> Result<PathBuf, InvalidSetting> {
    match value {
        Some(p) if p.trim().is_empty() => Err(InvalidSetting::new(
            Setting::OutputPath,
            p,
            "must not be empty",
        )),
        Some(p) => Ok(PathBuf::from(p)),
        None => Ok(PathBuf::from(format!("results/{name}.parquet"))),
    }
}

/// The tolerances of `drillsweep compare`: each finite and >= 0.
pub fn compare_tolerance(
    rtol: f64,
    atol: f64,
) -> Result<crate::compare::Tolerance, InvalidSetting> {
    for (setting, v) in [(Setting::CompareRtol, rtol), (Setting::CompareAtol, atol)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(InvalidSetting::new(setting, v, "must be finite and >= 0"));
        }
    }
    Ok(crate::compare::Tolerance { rtol, atol })
}

/// Most worker threads per available core: more only contend for the cores (1000
/// threads on 2 cores ran 40 times slower than 2).
pub const MAX_THREADS_PER_CORE: usize = 4;

/// Worker threads: given (in `1..=MAX_THREADS_PER_CORE x cores`), or every core. The
/// cores are what this process may use (`std::thread::available_parallelism`: the
/// affinity mask and cgroup quota, as under SLURM).
pub fn threads(value: Option<usize>) -> Result<usize, InvalidSetting> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    match value {
        Some(0) => Err(InvalidSetting::new(Setting::Threads, 0, "must be >= 1")),
        Some(k) if k > max => Err(InvalidSetting::new(
            Setting::Threads,
            k,
            format!(
                "must be at most {max} ({MAX_THREADS_PER_CORE} per available core, {cores} here): more threads only contend for the cores"
            ),
        )),
        Some(k) => Ok(k),
        None => Ok(cores),
    }
}

/// `--shard K/N` of a grid of `points` points: the format `K/N` with `0 <= K < N`,
/// and `N <= points` (a shard without points is a wasted task).
pub fn shard(value: &str, points: u64) -> Result<Shard, InvalidSetting> {
    let s: Shard = value
        .parse()
        .map_err(|e: crate::shard::BadShard| InvalidSetting::new(Setting::Shard, value, e.0))?;
    if s.count > points {
        return Err(InvalidSetting::new(
            Setting::Shard,
            value,
            format!(
                "N = {} must not exceed the grid's {points} points (a shard without points is a wasted task)",
                s.count
            ),
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use drillsweep_model::simulate::SimOptions;
    use drillsweep_model::stability::StabilityOptions;

    #[test]
    fn defaults_are_the_models() {
        let o = SimulationInput::default().options().unwrap();
        assert_eq!(o, SimOptions::default());
        assert_eq!((o.horizon, o.rtol), (100.0, 1e-8));
        let s = StabilityInput::default().options().unwrap();
        assert_eq!(s, StabilityOptions::default());
        assert_eq!(lobes_tolerance(None).unwrap(), s.tolerance);
    }

    #[test]
    fn one_rule_names_the_setting_value_and_rule() {
        let e = SimulationInput {
            rtol: Some(0.05),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(e.setting, Setting::Rtol);
        assert_eq!(
            e.spec_message(),
            "`simulation.rtol` = 0.05 must be in [1e-14, 1e-2]"
        );
        assert_eq!(
            e.message,
            "simulation option `rtol` = 0.05 must be in [1e-14, 1e-2]"
        );
        let e = StabilityInput {
            verify_radius: Some(2.0),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`stability.verify_radius` = 2 must be in (0, 1]"
        );
        let e = StabilityInput {
            tolerance: Some(-1.0),
            ..Default::default()
        }
        .options()
        .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`stability.tolerance` = -1 must be finite and >= 0"
        );
        assert_eq!(e.message, "`tolerance` = -1 must be finite and >= 0");
        let e = lobes_tolerance(Some(f64::NAN)).unwrap_err();
        assert_eq!(e.setting, Setting::LobesTolerance);
        assert!(e
            .spec_message()
            .starts_with("`lobes.tolerance` = NaN must be"));
    }

    #[test]
    fn a_perturbation_is_offsets_or_an_eigenvector() {
        let p = |dv, eigenvector| PerturbationInput {
            dv,
            eigenvector,
            ..Default::default()
        };
        assert_eq!(
            p(None, None).resolve(DEFAULT_SPEC_PERTURBATION).unwrap(),
            DEFAULT_SPEC_PERTURBATION
        );
        assert_eq!(
            p(Some(0.5), None)
                .resolve(DEFAULT_SPEC_PERTURBATION)
                .unwrap(),
            Perturbation::Offsets {
                dx: 0.0,
                dv: 0.5,
                dw: 0.0
            }
        );
        let e = p(Some(0.5), Some(1e-4))
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert!(e.rule.contains("not both"), "{e}");
        let e = p(None, Some(0.0))
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert_eq!(e.setting, Setting::Eigenvector);
        assert!(e.rule.starts_with("must be nonzero"), "{e}");
        // A negative amplitude starts on the other side of the steady state, in a spec
        // as on the command line.
        assert_eq!(
            p(None, Some(-1e-4)).resolve(DEFAULT_SPEC_PERTURBATION),
            Ok(Perturbation::Eigenvector { amplitude: -1e-4 })
        );
        let e = p(Some(f64::NAN), None)
            .resolve(DEFAULT_SPEC_PERTURBATION)
            .unwrap_err();
        assert_eq!(
            e.spec_message(),
            "`simulation.perturbation.dv` = NaN must be finite"
        );
    }

    #[test]
    fn grid_size_is_checked_exactly_before_any_axis_is_made() {
        assert_eq!(grid_size(&[("modes", 1), ("w0", 400)]).unwrap(), 400);
        assert_eq!(
            grid_size(&[("modes", 1), ("w0", MAX_POINTS)]).unwrap(),
            MAX_POINTS
        );
        let e = grid_size(&[("modes", 1), ("w0", 1 << 32)]).unwrap_err();
        assert!(
            e.spec_message()
                .starts_with("`grid` has 4294967296 points (modes 1 x w0 4294967296)"),
            "{}",
            e.spec_message()
        );
        // 1e20 points: the true count, not a saturated u64.
        let e = grid_size(&[("w0", 10_000_000_000), ("omega0", 10_000_000_000)]).unwrap_err();
        assert!(e.rule.contains("has 1e20 points"), "{}", e.rule);
        // Beyond u128 too.
        let big = [("a", u64::MAX), ("b", u64::MAX), ("c", u64::MAX)];
        let e = grid_size(&big).unwrap_err();
        assert!(
            e.rule.contains("has 6.27710e57") || e.rule.contains("has 6.2771e57"),
            "{}",
            e.rule
        );
    }

    #[test]
    fn the_step_limit_defaults_to_the_models_and_is_at_least_one() {
        let o = |m| {
            SimulationInput {
                max_steps: m,
                ..Default::default()
            }
            .options()
        };
        assert_eq!(o(None).unwrap().max_steps, 10_000_000);
        assert_eq!(o(Some(5)).unwrap().max_steps, 5);
        for bad in [0, -3] {
            let e = o(Some(bad)).unwrap_err();
            assert_eq!(e.setting, Setting::MaxSteps);
            assert!(
                e.spec_message()
                    .starts_with(&format!("`simulation.max_steps` = {bad} must be")),
                "{e}"
            );
        }
    }

    #[test]
    fn run_settings() {
        assert_eq!(row_group(None, true).unwrap(), 256);
        assert_eq!(row_group(None, false).unwrap(), 4096);
        assert!(row_group(Some(0), false).is_err());
        assert_eq!(
            output_path(None, "x").unwrap(),
            PathBuf::from("results/x.parquet")
        );
        let e = output_path(Some(" "), "x").unwrap_err();
        assert_eq!(e.spec_message(), "`output.path` must not be empty");
        assert_eq!(name(" t ").unwrap(), "t");
        assert!(threads(Some(0)).is_err());
        let e = threads(Some(100_000)).unwrap_err();
        assert!(e.rule.starts_with("must be at most"), "{}", e.rule);
        assert_eq!(threads(Some(1)).unwrap(), 1);
        assert_eq!(
            shard("1/24", 24).unwrap(),
            Shard {
                index: 1,
                count: 24
            }
        );
        let e = shard("0/25", 24).unwrap_err();
        assert_eq!(
            e.rule,
            "N = 25 must not exceed the grid's 24 points (a shard without points is a wasted task)"
        );
        let e = shard("0/2/3", 24).unwrap_err();
        assert!(e.rule.contains("K/N"), "{}", e.rule);
        assert!(!e.rule.contains(">= 0"), "{}", e.rule);
        assert!(threads(None).unwrap() >= 1);
        assert_eq!(
            modes(600.0, Setting::Modes).unwrap_err().spec_message(),
            "`axes.modes` value 600 must be a whole number in 1..=512"
        );
    }
}
