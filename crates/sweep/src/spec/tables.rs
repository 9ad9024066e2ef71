//! The tables of a spec into their settings: each value goes through the one validator
//! of its setting ([`crate::settings`]), and an error is placed at the value's line and
//! column.

use super::axes::axis_values;
use super::raw::{RawLobes, RawOrbits, RawOutput, RawPerturbation, RawSimulation, RawStability};
use super::{as_f64, Ctx, SpecError};
use crate::orbits::{OrbitsInput, OrbitsSettings};
use crate::plan::SimulationPlan;
use crate::settings::{
    self, InvalidSetting, LobesInput, LobesSettings, PerturbationInput, SimulationInput,
    StabilityInput, DEFAULT_SPEC_PERTURBATION,
};
use drillsweep_model::stability::StabilityOptions;
use std::ops::Range;
use std::path::PathBuf;
use toml::{Spanned, Value};

fn span<T>(v: &Option<Spanned<T>>) -> Option<Range<usize>> {
    v.as_ref().map(Spanned::span)
}

/// Parses a text setting with its `FromStr` (the one rule of its names).
fn text<T: std::str::FromStr<Err = String>>(
    v: &Option<Spanned<String>>,
    setting: settings::Setting,
) -> Result<Option<T>, InvalidSetting> {
    v.as_ref()
        .map(|m| {
            m.get_ref()
                .parse()
                .map_err(|rule: String| InvalidSetting::new(setting, m.get_ref(), rule))
        })
        .transpose()
}

/// `[stability]`.
pub(super) fn stability(cx: &Ctx, s: &RawStability) -> Result<StabilityOptions, SpecError> {
    let at = |e: InvalidSetting| {
        let where_ = match e.setting {
            settings::Setting::Tolerance => span(&s.tolerance),
            settings::Setting::VerifyRadius => span(&s.verify_radius),
            _ => span(&s.method),
        };
        cx.err(where_, e.spec_message())
    };
    let input = StabilityInput {
        tolerance: s.tolerance.as_ref().map(|t| *t.get_ref()),
        verify_radius: s.verify_radius.as_ref().map(|r| *r.get_ref()),
        method: text(&s.method, settings::Setting::StabilityMethod).map_err(at)?,
    };
    input.options().map_err(at)
}

/// `[simulation]`.
pub(super) fn simulation(cx: &Ctx, s: &RawSimulation) -> Result<SimulationPlan, SpecError> {
    use settings::Setting::*;
    let pert_span = span(&s.perturbation);
    let at = |e: InvalidSetting| {
        let where_ = match e.setting {
            Horizon => span(&s.horizon),
            Rtol => span(&s.rtol),
            SimulationMethod => span(&s.method),
            MaxSteps => span(&s.max_steps),
            Until => span(&s.until),
            Window => span(&s.window),
            _ => pert_span.clone(),
        };
        cx.err(where_, e.spec_message())
    };
    let input = SimulationInput {
        horizon: s.horizon.as_ref().map(|h| *h.get_ref()),
        rtol: s.rtol.as_ref().map(|r| *r.get_ref()),
        method: text(&s.method, SimulationMethod).map_err(at)?,
        sample_dt: None,
        max_steps: s.max_steps.as_ref().map(|m| *m.get_ref()),
        until: text(&s.until, Until).map_err(at)?,
        window: s.window.as_ref().map(|w| *w.get_ref()),
    };
    let options = input.options().map_err(at)?;
    let perturbation = match &s.perturbation {
        None => DEFAULT_SPEC_PERTURBATION,
        Some(p) => {
            let RawPerturbation {
                dx,
                dv,
                dw,
                eigenvector,
            } = *p.get_ref();
            let given = PerturbationInput {
                dx,
                dv,
                dw,
                eigenvector,
            };
            if given.is_empty() {
                return Err(cx.err(
                    pert_span,
                    "`simulation.perturbation` is empty: give dx/dv/dw or eigenvector".into(),
                ));
            }
            given
                .resolve(DEFAULT_SPEC_PERTURBATION)
                .map_err(|e| cx.err(pert_span.clone(), e.spec_message()))?
        }
    };
    Ok(SimulationPlan {
        options,
        perturbation,
    })
}

/// The `{ from, to }` of `[lobes] w0` or `[orbits] w0` (`key`), as far as given.
fn window(
    cx: &Ctx,
    key: &str,
    w0: &Spanned<Value>,
) -> Result<(Option<f64>, Option<f64>), SpecError> {
    match w0.get_ref() {
        Value::Table(t) => {
            if let Some(k) = t.keys().find(|k| *k != "from" && *k != "to") {
                return Err(cx.err(
                    Some(w0.span()),
                    format!("`{key}.{k}`: unknown key (expected from, to)"),
                ));
            }
            let g = |k: &str| t.get(k).and_then(as_f64);
            Ok((g("from"), g("to")))
        }
        other => Err(cx.err(
            Some(w0.span()),
            format!("`{key}` = {other} must be a table {{ from, to }} (N)"),
        )),
    }
}

/// `[orbits]`.
pub(super) fn orbits(cx: &Ctx, o: &RawOrbits) -> Result<OrbitsSettings, SpecError> {
    use settings::Setting::*;
    let text = |v: &Option<Spanned<String>>| v.as_ref().map(|s| s.get_ref().clone());
    let input = OrbitsInput {
        omega0: axis_values(cx, "orbits.omega0", &o.omega0)?,
        parameter: text(&o.parameter),
        w0: window(cx, "orbits.w0", &o.w0)?,
        modes: o.modes.as_ref().map(|m| *m.get_ref()),
        hopf: text(&o.hopf),
        step: o.step.as_ref().map(|m| *m.get_ref()),
        min_step: o.min_step.as_ref().map(|m| *m.get_ref()),
        max_step: o.max_step.as_ref().map(|m| *m.get_ref()),
        max_points: o.max_points.as_ref().map(|m| *m.get_ref()),
        start_amplitude: o.start_amplitude.as_ref().map(|m| *m.get_ref()),
        through_switches: o.through_switches.as_ref().map(|m| *m.get_ref()),
        stop_after: text(&o.stop_after),
    };
    input.settings().map_err(|e| {
        let where_ = match e.setting {
            OrbitsOmega0 => Some(o.omega0.span()),
            OrbitsW0 => Some(o.w0.span()),
            OrbitsParameter => span(&o.parameter),
            OrbitsHopf => span(&o.hopf),
            OrbitsModes => span(&o.modes),
            OrbitsMinStep => span(&o.min_step),
            OrbitsMaxStep => span(&o.max_step),
            OrbitsMaxPoints => span(&o.max_points),
            OrbitsStartAmplitude => span(&o.start_amplitude),
            OrbitsStopAfter => span(&o.stop_after),
            _ => span(&o.step),
        };
        cx.err(where_, e.spec_message())
    })
}

/// `[lobes]`.
pub(super) fn lobes(cx: &Ctx, l: &RawLobes) -> Result<LobesSettings, SpecError> {
    use settings::Setting::*;
    let input = LobesInput {
        omega0: axis_values(cx, "lobes.omega0", &l.omega0)?,
        w0: window(cx, "lobes.w0", &l.w0)?,
        modes: l.modes.as_ref().map(|m| *m.get_ref()),
        scan: l.scan.as_ref().map(|m| *m.get_ref()),
        tolerance: l.tolerance.as_ref().map(|m| *m.get_ref()),
        resolution: l.resolution.as_ref().map(|m| *m.get_ref()),
        criticality: l.criticality.as_ref().map(|m| m.get_ref().clone()),
    };
    input.settings().map_err(|e| {
        let where_ = match e.setting {
            LobesOmega0 => Some(l.omega0.span()),
            LobesW0 => Some(l.w0.span()),
            LobesModes => span(&l.modes),
            LobesScan => span(&l.scan),
            LobesTolerance => span(&l.tolerance),
            LobesCriticality => span(&l.criticality),
            _ => span(&l.resolution),
        };
        cx.err(where_, e.spec_message())
    })
}

/// `[frontier] tolerance` (N).
pub(super) fn frontier(cx: &Ctx, tolerance: &Spanned<f64>) -> Result<f64, SpecError> {
    settings::frontier_tolerance(*tolerance.get_ref())
        .map_err(|e| cx.err(Some(tolerance.span()), e.spec_message()))
}

/// `[output]`: the path and the rows per row group.
pub(super) fn output(
    cx: &Ctx,
    out: &RawOutput,
    name: &str,
    simulation: bool,
) -> Result<(PathBuf, usize), SpecError> {
    let path = settings::output_path(out.path.as_ref().map(|p| p.get_ref().as_str()), name)
        .map_err(|e| cx.err(span(&out.path), e.spec_message()))?;
    let row_group = settings::row_group(out.row_group.as_ref().map(|r| *r.get_ref()), simulation)
        .map_err(|e| cx.err(span(&out.row_group), e.spec_message()))?;
    Ok((path, row_group))
}
