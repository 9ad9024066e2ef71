//! Sweep specs: TOML in, a validated [`Plan`] out.
//!
//! Parsing and validation are two steps: serde reads the raw spec (unknown keys are
//! rejected with their line and column), then [`SweepSpec::plan`] checks every value
//! and builds a typed [`Plan`]. Every error names the field, the value and the rule,
//! with the line and column of the value.

use crate::grid::{Axis, Grid};
use drillsweep_model::integrate::Method;
use drillsweep_model::params::{validate_modes, MAX_MODES};
use drillsweep_model::simulate::Perturbation;
use drillsweep_model::stability::StabilityOptions;
use drillsweep_model::Params;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::PathBuf;
use toml::{Spanned, Value};

/// The spec `drillsweep run` uses without a SPEC argument: the NW2013 stability map.
pub const DEFAULT_SPEC: &str = include_str!("../../../sweeps/nw2013-lobes.toml");
/// The name shown for the embedded spec in messages.
pub const DEFAULT_SPEC_PATH: &str = "<embedded nw2013-lobes.toml>";

/// Default `[lobes] resolution`: chords of at most 1/250 of each axis (about 3 px on a
/// default chart).
pub const DEFAULT_LOBE_RESOLUTION: f64 = 0.004;

/// Largest grid accepted (points).
pub const MAX_POINTS: u64 = 1 << 32;

/// A spec error: where, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{message}", location.map(|(l, c)| format!("line {l}, column {c}: ")).unwrap_or_default())]
pub struct SpecError {
    /// 1-based line and column of the offending value, when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong, naming the field, the value and the rule.
    pub message: String,
}

/// The raw spec as written (see the README for every key).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the sweep (free text, stored in the output's metadata).
    pub name: Spanned<String>,
    /// Fixed overrides of the MODEL.md defaults, by parameter name (SI).
    #[serde(default)]
    pub model: BTreeMap<String, Spanned<Value>>,
    /// The axes: each a list, or an inclusive range `{ from, to, steps, spacing }`.
    #[serde(default)]
    pub axes: BTreeMap<String, Spanned<Value>>,
    /// Present: stability analysis on.
    pub stability: Option<RawStability>,
    /// Present: simulation on.
    pub simulation: Option<RawSimulation>,
    /// Output settings.
    pub output: Option<RawOutput>,
    /// Boundary search settings (`drillsweep lobes`).
    pub lobes: Option<RawLobes>,
    /// Frontier search settings (`drillsweep frontier`).
    pub frontier: Option<RawFrontier>,
}

/// `[lobes]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLobes {
    /// The Omega0 values (rad/s): a list or `{ from, to, steps, spacing }`.
    pub omega0: Spanned<Value>,
    /// The W0 bracket searched (N): `{ from, to }`.
    pub w0: Spanned<Value>,
    /// Galerkin modes, written to the `modes` column (the curves do not depend on N).
    pub modes: Option<Spanned<i64>>,
    /// Coarse W0 scan points per Omega0 of the former scan; accepted, not used.
    pub scan: Option<Spanned<i64>>,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: Option<Spanned<f64>>,
    /// Longest chord between samples, as a fraction of each axis of the window.
    pub resolution: Option<Spanned<f64>>,
}

/// `[frontier]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFrontier {
    /// Bisection stops when the W0 bracket is narrower than this (N).
    pub tolerance: Spanned<f64>,
}

/// Validated `[lobes]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LobesPlan {
    /// The Omega0 values (rad/s): the diagram spans the smallest to the largest, and
    /// holds the exact Hopf points at each value besides.
    pub omega0: Vec<f64>,
    /// The W0 bracket (N).
    pub w0_range: (f64, f64),
    /// N for the `modes` column (the exact curves do not depend on it).
    pub modes: usize,
    /// The former coarse scan's W0 points per Omega0 (validated, not used).
    pub scan: usize,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: f64,
    /// Longest chord between samples, a fraction of each axis of the window (-).
    pub resolution: f64,
}

/// `[stability]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStability {
    /// Real-part tolerance (1/s).
    pub tolerance: Option<Spanned<f64>>,
    /// Verification radius, a fraction of the root-chain spacing `2 pi / tau0`.
    pub verify_radius: Option<Spanned<f64>>,
    /// How the roots are found: `"galerkin"` (default) or `"exact"`.
    pub method: Option<Spanned<String>>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// Simulated time (s).
    pub horizon: Option<Spanned<f64>>,
    /// Relative tolerance of the integrator.
    pub rtol: Option<Spanned<f64>>,
    /// The Runge-Kutta pair: `"dop853"` (default) or `"dopri5"`.
    pub method: Option<Spanned<String>>,
    /// Initial perturbation: `{ dv = .. }`, `{ dx, dv, dw }` or `{ eigenvector = .. }`.
    pub perturbation: Option<Spanned<RawPerturbation>>,
}

/// `[simulation].perturbation`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPerturbation {
    /// Axial position offset (m).
    pub dx: Option<f64>,
    /// Axial speed offset (m/s).
    pub dv: Option<f64>,
    /// Bit speed offset (rad/s).
    pub dw: Option<f64>,
    /// Amplitude of the leading eigenvector, relative to the chip per blade c0.
    pub eigenvector: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Output Parquet path, relative to the working directory.
    pub path: Option<Spanned<String>>,
    /// Rows per Parquet row group (and per resume checkpoint).
    pub row_group: Option<Spanned<i64>>,
}

/// Validated `[simulation]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationPlan {
    /// Simulated time (s).
    pub horizon: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// The Runge-Kutta pair.
    pub method: Method,
    /// The initial perturbation.
    pub perturbation: Perturbation,
}

/// A validated sweep: what to compute at which points, and where to write it.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The spec's name.
    pub name: String,
    /// The defaults of MODEL.md with `[model]` applied.
    pub base: Params,
    /// The grid of points.
    pub grid: Grid,
    /// Stability options, if `[stability]` is present.
    pub stability: Option<StabilityOptions>,
    /// Simulation settings, if `[simulation]` is present.
    pub simulation: Option<SimulationPlan>,
    /// Output Parquet path.
    pub output: PathBuf,
    /// Rows per row group.
    pub row_group: usize,
    /// The spec's TOML text, stored in the output's metadata.
    pub source: String,
    /// `[lobes]`, if present.
    pub lobes: Option<LobesPlan>,
    /// `[frontier].tolerance` (N), if present.
    pub frontier_tolerance: Option<f64>,
}

/// 1-based (line, column) of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

struct Ctx<'a> {
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Option<Range<usize>>, message: String) -> SpecError {
        SpecError {
            location: span.map(|s| line_col(self.src, s.start)),
            message,
        }
    }
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Parses spec text (unknown keys rejected).
pub fn parse(src: &str) -> Result<SweepSpec, SpecError> {
    toml::from_str::<SweepSpec>(src).map_err(|e| SpecError {
        location: e.span().map(|s| line_col(src, s.start)),
        message: e.message().trim().replace('\n', "; "),
    })
}

/// Parses and validates spec text into a plan.
pub fn plan_from_str(src: &str) -> Result<Plan, SpecError> {
    parse(src)?.plan(src)
}

impl SweepSpec {
    /// Validates the raw spec into a [`Plan`]; `src` is its text (for locations and
    /// the metadata).
    pub fn plan(&self, src: &str) -> Result<Plan, SpecError> {
        let cx = Ctx { src };
        let name = self.name.get_ref().trim().to_string();
        if name.is_empty() {
            return Err(cx.err(Some(self.name.span()), "`name` must not be empty".into()));
        }

        let mut base = Params::default();
        for (key, v) in &self.model {
            if key == "modes" {
                return Err(cx.err(
                    Some(v.span()),
                    "`model.modes`: N is swept, put it in [axes] as `modes = [16]`".into(),
                ));
            }
            let x = as_f64(v.get_ref()).ok_or_else(|| {
                cx.err(
                    Some(v.span()),
                    format!(
                        "`model.{key}` = {} must be a number (SI units)",
                        v.get_ref()
                    ),
                )
            })?;
            base.set(key, x)
                .map_err(|e| cx.err(Some(v.span()), format!("`model.{key}`: {e}")))?;
        }

        let mut axes = Vec::new();
        let mut modes = vec![16usize];
        for (key, v) in &self.axes {
            let values = axis_values(&cx, &format!("axes.{key}"), v)?;
            if key == "modes" {
                modes = values
                    .iter()
                    .map(|&m| {
                        validate_modes(m).map_err(|_| {
                            cx.err(
                                Some(v.span()),
                                format!("`axes.modes` value {m} must be a whole number in 1..={MAX_MODES}"),
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?;
            } else {
                let pname = Params::NAMES
                    .iter()
                    .find(|n| **n == key.as_str())
                    .ok_or_else(|| {
                        cx.err(
                            Some(v.span()),
                            format!(
                                "`axes.{key}`: unknown axis (known: modes, {})",
                                Params::NAMES.join(", ")
                            ),
                        )
                    })?;
                axes.push(Axis {
                    name: pname,
                    values,
                });
            }
        }
        // Canonical order: parameter axes in the order of Params::NAMES.
        axes.sort_by_key(|a| Params::NAMES.iter().position(|n| *n == a.name));
        let grid = Grid::new(modes, axes);
        if grid.len() > MAX_POINTS {
            return Err(cx.err(
                None,
                format!(
                    "the grid has {} points, more than the limit {MAX_POINTS}",
                    grid.len()
                ),
            ));
        }

        let stability = self
            .stability
            .as_ref()
            .map(|s| {
                let mut o = StabilityOptions::default();
                if let Some(t) = &s.tolerance {
                    o.tolerance = *t.get_ref();
                    if !(o.tolerance.is_finite() && o.tolerance >= 0.0) {
                        return Err(cx.err(
                            Some(t.span()),
                            format!(
                                "`stability.tolerance` = {} must be finite and >= 0 (1/s)",
                                o.tolerance
                            ),
                        ));
                    }
                }
                if let Some(r) = &s.verify_radius {
                    o.verify_radius = *r.get_ref();
                    if !(o.verify_radius.is_finite()
                        && o.verify_radius > 0.0
                        && o.verify_radius <= 1.0)
                    {
                        return Err(cx.err(
                            Some(r.span()),
                            format!(
                                "`stability.verify_radius` = {} must be in (0, 1]",
                                o.verify_radius
                            ),
                        ));
                    }
                }
                if let Some(m) = &s.method {
                    o.method = m.get_ref().parse().map_err(|rule| {
                        cx.err(
                            Some(m.span()),
                            format!("`stability.method` = \"{}\": {rule}", m.get_ref()),
                        )
                    })?;
                }
                Ok(o)
            })
            .transpose()?;

        let simulation = self
            .simulation
            .as_ref()
            .map(|s| simulation_plan(&cx, s))
            .transpose()?;
        let lobes = self
            .lobes
            .as_ref()
            .map(|l| lobes_plan(&cx, l))
            .transpose()?;
        let frontier_tolerance = self
            .frontier
            .as_ref()
            .map(|f| {
                let v = *f.tolerance.get_ref();
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(cx.err(
                        Some(f.tolerance.span()),
                        format!("`frontier.tolerance` = {v} must be finite and > 0 (N)"),
                    ))
                }
            })
            .transpose()?;
        if stability.is_none() && simulation.is_none() && lobes.is_none() {
            return Err(cx.err(
                None,
                "nothing to compute: add a [stability], [simulation] or [lobes] table".into(),
            ));
        }

        let out = self.output.clone().unwrap_or_default();
        let output = match &out.path {
            Some(p) if p.get_ref().trim().is_empty() => {
                return Err(cx.err(Some(p.span()), "`output.path` must not be empty".into()))
            }
            Some(p) => PathBuf::from(p.get_ref()),
            None => PathBuf::from(format!("results/{name}.parquet")),
        };
        let default_rg = if simulation.is_some() { 256 } else { 4096 };
        let row_group = match &out.row_group {
            Some(r) if *r.get_ref() < 1 || *r.get_ref() > 1 << 20 => {
                return Err(cx.err(
                    Some(r.span()),
                    format!(
                        "`output.row_group` = {} must be in 1..=1048576",
                        r.get_ref()
                    ),
                ))
            }
            Some(r) => *r.get_ref() as usize,
            None => default_rg,
        };

        Ok(Plan {
            name,
            base,
            grid,
            stability,
            simulation,
            output,
            row_group,
            source: src.to_string(),
            lobes,
            frontier_tolerance,
        })
    }
}

fn lobes_plan(cx: &Ctx, l: &RawLobes) -> Result<LobesPlan, SpecError> {
    let omega0 = axis_values(cx, "lobes.omega0", &l.omega0)?;
    if let Some(bad) = omega0.iter().find(|x| **x <= 0.0) {
        return Err(cx.err(
            Some(l.omega0.span()),
            format!("`lobes.omega0` value {bad} must be > 0 (rad/s)"),
        ));
    }
    let w = match l.w0.get_ref() {
        Value::Table(t) => {
            for k in t.keys() {
                if k != "from" && k != "to" {
                    return Err(cx.err(
                        Some(l.w0.span()),
                        format!("`lobes.w0.{k}`: unknown key (expected from, to)"),
                    ));
                }
            }
            let g = |k: &str| t.get(k).and_then(as_f64);
            match (g("from"), g("to")) {
                (Some(a), Some(b)) if a.is_finite() && b.is_finite() && 0.0 < a && a < b => (a, b),
                (a, b) => {
                    return Err(cx.err(
                        Some(l.w0.span()),
                        format!(
                        "`lobes.w0` = {{ from = {a:?}, to = {b:?} }} must have 0 < from < to (N)"
                    ),
                    ))
                }
            }
        }
        other => {
            return Err(cx.err(
                Some(l.w0.span()),
                format!("`lobes.w0` = {other} must be a table {{ from, to }} (N)"),
            ))
        }
    };
    let modes = match &l.modes {
        None => 16,
        Some(m) => validate_modes(*m.get_ref() as f64).map_err(|_| {
            cx.err(
                Some(m.span()),
                format!(
                    "`lobes.modes` = {} must be a whole number in 1..={MAX_MODES}",
                    m.get_ref()
                ),
            )
        })?,
    };
    let scan = match &l.scan {
        None => 60,
        Some(v) if (2..=100_000).contains(v.get_ref()) => *v.get_ref() as usize,
        Some(v) => {
            return Err(cx.err(
                Some(v.span()),
                format!("`lobes.scan` = {} must be in 2..=100000", v.get_ref()),
            ))
        }
    };
    let tolerance = match &l.tolerance {
        None => 1e-9,
        Some(t) if t.get_ref().is_finite() && *t.get_ref() >= 0.0 => *t.get_ref(),
        Some(t) => {
            return Err(cx.err(
                Some(t.span()),
                format!(
                    "`lobes.tolerance` = {} must be finite and >= 0 (1/s)",
                    t.get_ref()
                ),
            ))
        }
    };
    let resolution = match &l.resolution {
        None => DEFAULT_LOBE_RESOLUTION,
        Some(r) if r.get_ref().is_finite() && *r.get_ref() > 0.0 && *r.get_ref() <= 0.1 => {
            *r.get_ref()
        }
        Some(r) => {
            return Err(cx.err(
                Some(r.span()),
                format!("`lobes.resolution` = {} must be in (0, 0.1]", r.get_ref()),
            ))
        }
    };
    Ok(LobesPlan {
        omega0,
        w0_range: w,
        modes,
        scan,
        tolerance,
        resolution,
    })
}

fn simulation_plan(cx: &Ctx, s: &RawSimulation) -> Result<SimulationPlan, SpecError> {
    let horizon = s.horizon.as_ref().map_or(Ok(100.0), |h| {
        let v = *h.get_ref();
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(cx.err(
                Some(h.span()),
                format!("`simulation.horizon` = {v} must be finite and > 0 (s)"),
            ))
        }
    })?;
    let rtol = s.rtol.as_ref().map_or(Ok(1e-8), |r| {
        let v = *r.get_ref();
        if v.is_finite() && (1e-14..=1e-2).contains(&v) {
            Ok(v)
        } else {
            Err(cx.err(
                Some(r.span()),
                format!("`simulation.rtol` = {v} must be in [1e-14, 1e-2]"),
            ))
        }
    })?;
    let method = match &s.method {
        None => Method::default(),
        Some(m) => m.get_ref().parse().map_err(|rule| {
            cx.err(
                Some(m.span()),
                format!("`simulation.method` = \"{}\": {rule}", m.get_ref()),
            )
        })?,
    };
    let perturbation = match &s.perturbation {
        None => Perturbation::Offsets {
            dx: 0.0,
            dv: 0.01,
            dw: 0.0,
        },
        Some(p) => {
            let r = p.get_ref();
            let span = || Some(p.span());
            let any_offset = r.dx.is_some() || r.dv.is_some() || r.dw.is_some();
            for (k, v) in [
                ("dx", r.dx),
                ("dv", r.dv),
                ("dw", r.dw),
                ("eigenvector", r.eigenvector),
            ] {
                if let Some(v) = v {
                    if !v.is_finite() {
                        return Err(cx.err(
                            span(),
                            format!("`simulation.perturbation.{k}` = {v} must be finite"),
                        ));
                    }
                }
            }
            match (r.eigenvector, any_offset) {
                (Some(_), true) => return Err(cx.err(
                    span(),
                    "`simulation.perturbation`: give either `eigenvector` or dx/dv/dw, not both"
                        .into(),
                )),
                (Some(a), false) if a <= 0.0 => {
                    return Err(cx.err(
                        span(),
                        format!("`simulation.perturbation.eigenvector` = {a} must be > 0"),
                    ))
                }
                (Some(a), false) => Perturbation::Eigenvector { amplitude: a },
                (None, false) => {
                    return Err(cx.err(
                        span(),
                        "`simulation.perturbation` is empty: give dx/dv/dw or eigenvector".into(),
                    ))
                }
                (None, true) => Perturbation::Offsets {
                    dx: r.dx.unwrap_or(0.0),
                    dv: r.dv.unwrap_or(0.0),
                    dw: r.dw.unwrap_or(0.0),
                },
            }
        }
    };
    Ok(SimulationPlan {
        horizon,
        rtol,
        method,
        perturbation,
    })
}

/// The values of one axis: a list of numbers, or `{ from, to, steps, spacing }`.
fn axis_values(cx: &Ctx, key: &str, v: &Spanned<Value>) -> Result<Vec<f64>, SpecError> {
    let span = || Some(v.span());
    let values = match v.get_ref() {
        Value::Array(items) => {
            if items.is_empty() {
                return Err(cx.err(span(), format!("`{key}` is an empty list")));
            }
            items
                .iter()
                .map(|x| {
                    as_f64(x).ok_or_else(|| {
                        cx.err(span(), format!("`{key}`: list item {x} must be a number"))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?
        }
        Value::Integer(_) | Value::Float(_) => vec![as_f64(v.get_ref()).unwrap_or(f64::NAN)],
        Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "steps", "spacing"].contains(&k.as_str()) {
                    return Err(cx.err(
                        span(),
                        format!("`{key}.{k}`: unknown key (expected from, to, steps, spacing)"),
                    ));
                }
            }
            let num = |k: &str| -> Result<f64, SpecError> {
                t.get(k).and_then(as_f64).ok_or_else(|| {
                    cx.err(span(), format!("`{key}.{k}` is missing or not a number"))
                })
            };
            let (from, to) = (num("from")?, num("to")?);
            let steps = match t.get("steps") {
                Some(Value::Integer(s)) if *s >= 1 => *s as u64,
                Some(s) => {
                    return Err(cx.err(
                        span(),
                        format!("`{key}.steps` = {s} must be a whole number >= 1"),
                    ))
                }
                None => return Err(cx.err(span(), format!("`{key}.steps` is missing"))),
            };
            if steps > MAX_POINTS {
                return Err(cx.err(
                    span(),
                    format!("`{key}.steps` = {steps} is more than {MAX_POINTS}"),
                ));
            }
            let log = match t.get("spacing") {
                None => false,
                Some(Value::String(s)) if s == "linear" => false,
                Some(Value::String(s)) if s == "log" => true,
                Some(s) => {
                    return Err(cx.err(
                        span(),
                        format!("`{key}.spacing` = {s} must be \"linear\" or \"log\""),
                    ))
                }
            };
            if !(from.is_finite() && to.is_finite()) {
                return Err(cx.err(
                    span(),
                    format!("`{key}`: from = {from} and to = {to} must be finite"),
                ));
            }
            if steps == 1 && from != to {
                return Err(cx.err(
                    span(),
                    format!("`{key}`: steps = 1 needs from == to (got {from} and {to})"),
                ));
            }
            if log && !(from > 0.0 && to > 0.0) {
                return Err(cx.err(
                    span(),
                    format!("`{key}`: log spacing needs from > 0 and to > 0 (got {from} and {to})"),
                ));
            }
            crate::grid::range(from, to, steps as usize, log)
        }
        other => {
            return Err(cx.err(
                span(),
                format!(
                    "`{key}` = {other} must be a list of numbers or a table {{ from, to, steps }}"
                ),
            ))
        }
    };
    if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
        return Err(cx.err(span(), format!("`{key}`: value {bad} must be finite")));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
name = "t"
[model]
xi = 0.02
[axes]
w0 = { from = 10e3, to = 100e3, steps = 4 }
omega0 = [1, 2.5]
modes = [8, 16]
[stability]
tolerance = 1e-9
"#;

    #[test]
    fn plan_of_a_valid_spec() {
        let p = plan_from_str(OK).unwrap();
        assert_eq!(p.name, "t");
        assert_eq!(p.grid.len(), 4 * 2 * 2);
        assert_eq!(p.output, PathBuf::from("results/t.parquet"));
        assert_eq!(p.grid.axes[0].name, "w0");
        assert_eq!(p.grid.axes[0].values, vec![10e3, 40e3, 70e3, 100e3]);
        assert_eq!(p.grid.axes[1].name, "omega0");
        assert_eq!(p.row_group, 4096);
        assert!(p.simulation.is_none());
    }

    fn err(src: &str) -> String {
        plan_from_str(src).unwrap_err().to_string()
    }

    #[test]
    fn unknown_keys_are_rejected_with_location() {
        let e = err("name = \"t\"\n[stability]\ntolerence = 1e-9\n");
        assert!(e.starts_with("line 3, column 1:"), "{e}");
        assert!(e.contains("tolerence"), "{e}");
        let e = err("name = \"t\"\nfoo = 1\n[stability]\n");
        assert!(e.starts_with("line 2"), "{e}");
    }

    #[test]
    fn bad_values_name_field_value_and_rule() {
        let e = err("name = \"t\"\n[axes]\nw0 = { from = 1, to = 2, steps = 0 }\n[stability]\n");
        assert!(
            e.contains("line 3") && e.contains("`axes.w0.steps` = 0"),
            "{e}"
        );
        let e = err("name = \"t\"\n[axes]\nspeed = [1]\n[stability]\n");
        assert!(e.contains("`axes.speed`: unknown axis"), "{e}");
        let e = err("name = \"t\"\n[model]\nxi = \"a\"\n[stability]\n");
        assert!(e.contains("`model.xi`"), "{e}");
        let e = err("name = \"t\"\n[model]\nzeta2 = 1\n[stability]\n");
        assert!(e.contains("unknown parameter `zeta2`"), "{e}");
        let e = err("name = \"t\"\n[axes]\nmodes = [0]\n[stability]\n");
        assert!(e.contains("`axes.modes` value 0"), "{e}");
        let e = err("name = \"t\"\n[axes]\nomega0 = { from = 0, to = 2, steps = 3, spacing = \"log\" }\n[stability]\n");
        assert!(e.contains("log spacing"), "{e}");
        let e = err("name = \"t\"\n");
        assert!(e.contains("nothing to compute"), "{e}");
        let e =
            err("name = \"t\"\n[simulation]\nperturbation = { dv = 0.01, eigenvector = 1e-4 }\n");
        assert!(e.contains("not both"), "{e}");
        let e = err("name = \"t\"\n[simulation]\nrtol = 0.5\n");
        assert!(e.contains("`simulation.rtol` = 0.5"), "{e}");
        let e = err("name = \"t\"\n[simulation]\nmethod = \"rk4\"\n");
        assert!(
            e.starts_with("line 3")
                && e.contains("`simulation.method` = \"rk4\"")
                && e.contains("dopri5"),
            "{e}"
        );
    }

    #[test]
    fn simulation_method_defaults_to_dop853() {
        let plan = |extra: &str| {
            plan_from_str(&format!("name = \"t\"\n[simulation]\n{extra}"))
                .unwrap()
                .simulation
                .unwrap()
                .method
        };
        assert_eq!(plan(""), Method::Dop853);
        assert_eq!(plan("method = \"dopri5\"\n"), Method::Dopri5);
        assert_eq!(plan("method = \"dop853\"\n"), Method::Dop853);
    }

    #[test]
    fn stability_method_defaults_to_galerkin_and_is_checked() {
        use drillsweep_model::stability::StabilityMethod;
        let plan = |extra: &str| {
            plan_from_str(&format!("name = \"t\"\n[stability]\n{extra}"))
                .map(|p| p.stability.unwrap().method)
        };
        assert_eq!(plan("").unwrap(), StabilityMethod::Galerkin);
        assert_eq!(
            plan("method = \"exact\"\n").unwrap(),
            StabilityMethod::Exact
        );
        let e = plan("method = \"qr\"\n").unwrap_err().to_string();
        assert!(
            e.starts_with("line 3") && e.contains("`stability.method` = \"qr\""),
            "{e}"
        );
    }

    #[test]
    fn embedded_default_spec_is_valid() {
        let p = plan_from_str(DEFAULT_SPEC).unwrap();
        assert!(p.stability.is_some());
        assert!(p.grid.len() > 1000);
    }
}
