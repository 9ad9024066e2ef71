//! The tables of a spec into their settings: each value goes through the one validator
//! of its setting ([`crate::settings`]), and an error is placed at the value's line and
//! column.

use super::axes::axis_values;
use super::raw::{RawLobes, RawOrbits, RawOutput, RawPerturbation, RawSimulation, RawStability};
use super::{as_f64, Ctx, SpecError};
use crate::io::OutputKind;
use crate::orbits::{OrbitsInput, OrbitsSettings};
use crate::overrides::before_extension;
use crate::plan::{Outputs, SimulationPlan};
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
    window_in(cx, key, w0, "N")
}

/// The `{ from, to }` of `key` in `unit`, as far as given.
fn window_in(
    cx: &Ctx,
    key: &str,
    w0: &Spanned<Value>,
    unit: &str,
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
            format!(
                "`{key}` = {} must be a table {{ from, to }} ({unit})",
                super::value_text(other)
            ),
        )),
    }
}

/// `[orbits]`; the rig's `rig_modes` replaces `modes`.
pub(super) fn orbits(
    cx: &Ctx,
    o: &RawOrbits,
    rig_modes: Option<usize>,
) -> Result<OrbitsSettings, SpecError> {
    use settings::Setting::*;
    let text = |v: &Option<Spanned<String>>| v.as_ref().map(|s| s.get_ref().clone());
    let unit = text(&o.parameter)
        .and_then(|p| drillsweep_model::Params::unit(&p))
        .unwrap_or("the parameter's unit");
    let input = OrbitsInput {
        omega0: o
            .omega0
            .as_ref()
            .map(|v| axis_values(cx, "orbits.omega0", v))
            .transpose()?,
        parameter: text(&o.parameter),
        w0: o
            .w0
            .as_ref()
            .map(|v| window(cx, "orbits.w0", v))
            .transpose()?,
        window: o
            .window
            .as_ref()
            .map(|v| window_in(cx, "orbits.window", v, unit))
            .transpose()?,
        scan: o.scan.as_ref().map(|m| *m.get_ref()),
        modes: rig_modes
            .map(|m| m as i64)
            .or(o.modes.as_ref().map(|m| *m.get_ref())),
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
            OrbitsOmega0 | OrbitsOmega0Values => o.omega0.as_ref().map(|v| v.span()),
            OrbitsW0 => o.w0.as_ref().map(|v| v.span()),
            OrbitsWindow => o.window.as_ref().map(|v| v.span()),
            OrbitsScan => span(&o.scan),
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

/// `[lobes]`; the rig's `rig_modes` replaces `modes`.
pub(super) fn lobes(
    cx: &Ctx,
    l: &RawLobes,
    rig_modes: Option<usize>,
) -> Result<LobesSettings, SpecError> {
    use settings::Setting::*;
    let input = LobesInput {
        omega0: axis_values(cx, "lobes.omega0", &l.omega0)?,
        w0: window(cx, "lobes.w0", &l.w0)?,
        modes: rig_modes
            .map(|m| m as i64)
            .or(l.modes.as_ref().map(|m| *m.get_ref())),
        scan: l.scan.as_ref().map(|m| *m.get_ref()),
        tolerance: l.tolerance.as_ref().map(|m| *m.get_ref()),
        resolution: l.resolution.as_ref().map(|m| *m.get_ref()),
        criticality: l.criticality.as_ref().map(|m| m.get_ref().clone()),
    };
    input.settings().map_err(|e| {
        let where_ = match e.setting {
            LobesOmega0 | LobesOmega0Values => Some(l.omega0.span()),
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

/// The commands a spec serves: `run` with `[stability]` or `[simulation]`, and each of
/// `lobes`, `frontier`, `orbits` with its table.
#[derive(Debug, Clone, Copy)]
pub(super) struct Serves {
    pub run: bool,
    pub lobes: bool,
    pub frontier: bool,
    pub orbits: bool,
}

/// `[output]`: the file of each command, and the rows per row group. `path` (default
/// `results/<name>.parquet`) is the file of the spec's own command: `frontier` when it
/// has a `[frontier]` table, else `run` when it has `[stability]` or `[simulation]`,
/// else `lobes`, else `orbits`. Every command may be given its own file (`run`, `lobes`,
/// `frontier`, `orbits` keys); without, the others write `path` with `-<command>`
/// before the extension. Two commands the spec serves may not share a file.
pub(super) fn output(
    cx: &Ctx,
    out: &RawOutput,
    name: &str,
    serves: Serves,
    simulation: bool,
) -> Result<(Outputs, usize), SpecError> {
    let path = settings::output_path(out.path.as_ref().map(|p| p.get_ref().as_str()), name)
        .map_err(|e| cx.err(span(&out.path), e.spec_message()))?;
    let first = if serves.frontier {
        OutputKind::Frontier
    } else if serves.run {
        OutputKind::Sweep
    } else if serves.lobes {
        OutputKind::Lobes
    } else {
        OutputKind::Orbits
    };
    let of = |kind: OutputKind, key: &Option<Spanned<String>>| -> Result<PathBuf, SpecError> {
        match key {
            Some(p) => settings::output_path(Some(p.get_ref()), name).map_err(|e| {
                cx.err(
                    Some(p.span()),
                    e.spec_message()
                        .replace("output.path", &format!("output.{}", kind.command())),
                )
            }),
            None if kind == first => Ok(path.clone()),
            None => Ok(before_extension(&path, &format!("-{}", kind.command()))),
        }
    };
    let outputs = Outputs {
        own: first,
        run: of(OutputKind::Sweep, &out.run)?,
        lobes: of(OutputKind::Lobes, &out.lobes)?,
        frontier: of(OutputKind::Frontier, &out.frontier)?,
        orbits: of(OutputKind::Orbits, &out.orbits)?,
    };
    let served: Vec<(OutputKind, &Option<Spanned<String>>)> = [
        (serves.run, OutputKind::Sweep, &out.run),
        (serves.lobes, OutputKind::Lobes, &out.lobes),
        (serves.frontier, OutputKind::Frontier, &out.frontier),
        (serves.orbits, OutputKind::Orbits, &out.orbits),
    ]
    .into_iter()
    .filter(|(on, _, _)| *on)
    .map(|(_, k, key)| (k, key))
    .collect();
    for (i, (a, _)) in served.iter().enumerate() {
        for (b, key) in &served[i + 1..] {
            if outputs.of(*a) == outputs.of(*b) {
                return Err(cx.err(
                    span(key).or_else(|| span(&out.path)),
                    format!(
                        "`drillsweep {}` and `drillsweep {}` would both write {}: give `output.{}` another path",
                        a.command(),
                        b.command(),
                        outputs.of(*a).display(),
                        b.command()
                    ),
                ));
            }
        }
    }
    let row_group = settings::row_group(out.row_group.as_ref().map(|r| *r.get_ref()), simulation)
        .map_err(|e| cx.err(span(&out.row_group), e.spec_message()))?;
    Ok((outputs, row_group))
}
