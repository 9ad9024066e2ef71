//! Sweep specs: TOML in, a validated [`Spec`] out, and from it the typed plan of each
//! command ([`Spec::sweep`], [`Spec::lobes`], [`Spec::frontier`]).
//!
//! Parsing and validation are two steps: serde reads the raw spec ([`raw::RawSpec`];
//! unknown keys are rejected with their line and column), then every value goes
//! through the one validator of its setting ([`crate::settings`]). Every error names
//! the field, the value and the rule, with the line and column of the value.

mod axes;
mod plans;
pub mod raw;
mod tables;
mod text;

use crate::error::{Error, Result};
use crate::grid::{Axis, Grid};
use crate::io::OutputKind;
use crate::orbits::OrbitsSettings;
use crate::overrides::Overrides;
use crate::plan::{Outputs, SimulationPlan, Study};
use crate::settings::{self, LobesSettings, Setting, DEFAULT_MODES};
use axes::axis_def;
use drillsweep_model::params::Num;
use drillsweep_model::stability::StabilityOptions;
use drillsweep_model::Params;
use raw::RawSpec;
use std::ops::Range;
use std::path::Path;
use text::serde_message;
pub use text::{line_col, read_text, value_text};
use toml::{Spanned, Value};

/// The spec `drillsweep run` uses without a SPEC argument: the NW2013 stability map.
pub const DEFAULT_SPEC: &str = include_str!("../../../../sweeps/nw2013-lobes.toml");
/// The name shown for the embedded spec in messages.
pub const DEFAULT_SPEC_PATH: &str = "<embedded nw2013-lobes.toml>";

/// A spec error: where, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{message}", location.map(|(l, c)| format!("line {l}, column {c}: ")).unwrap_or_default())]
pub struct SpecError {
    /// 1-based line and column of the offending value, when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong, naming the field, the value and the rule.
    pub message: String,
}

impl SpecError {
    /// An error about the spec as a whole (no location).
    fn whole(message: &str) -> Self {
        SpecError {
            location: None,
            message: message.to_string(),
        }
    }
}

/// The spec text, for the locations of its errors.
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

/// A validated spec: its shared part and every table it has.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Name, base parameters, grid, output, text.
    pub study: Study,
    /// The output of each command (`[output]`, with the overrides' label).
    pub outputs: Outputs,
    /// `[stability]`, if present.
    pub stability: Option<StabilityOptions>,
    /// `[simulation]`, if present.
    pub simulation: Option<SimulationPlan>,
    /// `[lobes]`, if present.
    pub lobes: Option<LobesSettings>,
    /// `[frontier] tolerance` (N), if present.
    pub frontier: Option<f64>,
    /// `[orbits]`, if present.
    pub orbits: Option<OrbitsSettings>,
}

impl Spec {
    /// Parses and validates spec text (unknown keys rejected, every value checked).
    pub fn parse(src: &str) -> std::result::Result<Spec, SpecError> {
        Spec::parse_with(src, &Overrides::none())
    }

    /// Parses and validates spec text with the command line's `overrides` of its
    /// `[model]` table (a rig file, then `--set NAME=VALUE`), applied after `[model]` in
    /// that order, each checked as a `[model]` value is. A parameter swept in `[axes]`
    /// cannot be overridden; the rig's `modes` replaces a single N of the spec
    /// (`[axes] modes` with one value, `[lobes] modes`, `[orbits] modes`) and is refused
    /// against several. The overrides are recorded in the spec text of the plan (and so
    /// in the output's metadata and its resume hash) as comment lines, in the JSON of
    /// `drillsweep.overrides`, and in the name of every default output
    /// ([`Overrides::labelled`]).
    pub fn parse_with(src: &str, overrides: &Overrides) -> std::result::Result<Spec, SpecError> {
        let mut raw = toml::from_str::<RawSpec>(src).map_err(|e| SpecError {
            location: e.span().map(|s| line_col(src, s.start)),
            message: serde_message(src, e.span(), e.message()),
        })?;
        if overrides.is_empty() {
            return validate(&raw, src, overrides);
        }
        let mut text = src.to_string();
        if !text.ends_with('\n') {
            text.push('\n');
        }
        for g in overrides.given() {
            if raw.axes.contains_key(g.name) {
                return Err(SpecError::whole(&format!(
                    "{} is of a swept parameter (`axes.{}`): remove it from [axes] to fix its value",
                    overrides.describe(&g),
                    g.name
                )));
            }
            // Placed at the end of the text: an error in it has no line in the spec.
            let end = text.len()..text.len();
            raw.model
                .insert(g.name.to_string(), Spanned::new(end, Value::Float(g.value)));
        }
        text.push_str(&overrides.lines());
        validate(&raw, &text, overrides).map_err(|e| match e.location {
            Some((line, _)) if line > src.lines().count() => SpecError {
                location: None,
                message: format!("override: {}", e.message),
            },
            _ => e,
        })
    }

    /// Reads and validates the spec file `path`; errors name the file.
    pub fn read(path: &Path) -> Result<Spec> {
        let text = read_text(path)?;
        Spec::parse(&text).map_err(|e| Error::spec(path.display(), e))
    }
}

/// Validates the raw spec; `src` is its text (for locations and the metadata), with the
/// lines of `overrides` already appended.
fn validate(
    raw: &RawSpec,
    src: &str,
    overrides: &Overrides,
) -> std::result::Result<Spec, SpecError> {
    let cx = Ctx { src };
    let name = settings::name(raw.name.get_ref())
        .map_err(|e| cx.err(Some(raw.name.span()), e.spec_message()))?;
    let grid = grid(&cx, raw, overrides.modes())?;
    let base = model(&cx, raw, &grid)?;
    let stability = raw
        .stability
        .as_ref()
        .map(|s| tables::stability(&cx, s))
        .transpose()?;
    let simulation = raw
        .simulation
        .as_ref()
        .map(|s| tables::simulation(&cx, s))
        .transpose()?;
    let lobes = raw
        .lobes
        .as_ref()
        .map(|l| tables::lobes(&cx, l, overrides.modes()))
        .transpose()?;
    let frontier = raw
        .frontier
        .as_ref()
        .map(|f| tables::frontier(&cx, &f.tolerance))
        .transpose()?;
    let orbits = raw
        .orbits
        .as_ref()
        .map(|o| tables::orbits(&cx, o, overrides.modes()))
        .transpose()?;
    if stability.is_none() && simulation.is_none() && lobes.is_none() && orbits.is_none() {
        return Err(SpecError::whole(
            "nothing to compute: add a [stability], [simulation], [lobes] or [orbits] table",
        ));
    }
    let out = raw.output.clone().unwrap_or_default();
    let serves = tables::Serves {
        run: stability.is_some() || simulation.is_some(),
        lobes: lobes.is_some(),
        frontier: frontier.is_some(),
        orbits: orbits.is_some(),
    };
    let (outputs, row_group) = tables::output(&cx, &out, &name, serves, simulation.is_some())?;
    let outputs = outputs.labelled(overrides);
    Ok(Spec {
        study: Study {
            name,
            base,
            grid,
            output: outputs.run.clone(),
            row_group,
            source: src.to_string(),
            kind: OutputKind::Sweep,
            overrides: overrides.clone(),
        },
        outputs,
        stability,
        simulation,
        lobes,
        frontier,
        orbits,
    })
}

/// The model defaults with `[model]` applied. Every value is checked against its
/// parameter's own rule; a parameter that is also an axis is refused (one place per
/// parameter); and the rules that join parameters (`W0 > F_f`, the derived
/// quantities) are checked when no axis takes part in them, since then they would
/// fail at every point of the grid alike.
fn model(cx: &Ctx, raw: &RawSpec, grid: &Grid) -> std::result::Result<Params, SpecError> {
    let mut base = Params::default();
    for (key, v) in &raw.model {
        let at = |m: String| cx.err(Some(v.span()), m);
        if key == "modes" {
            return Err(at(
                "`model.modes`: N is swept, put it in [axes] as `modes = [16]`".into(),
            ));
        }
        if raw.axes.contains_key(key) {
            return Err(at(format!(
                "`model.{key}` and `axes.{key}` both give `{key}`: keep one ([model] fixes a parameter, [axes] sweeps it)"
            )));
        }
        let x = as_f64(v.get_ref()).ok_or_else(|| {
            at(format!(
                "`model.{key}` = {} must be a number (SI units)",
                value_text(v.get_ref())
            ))
        })?;
        base.set(key, x)
            .map_err(|e| at(format!("`model.{key}`: {e}")))?;
        let field = Params::NAMES.iter().find(|n| **n == key).copied();
        if let Some(field) = field {
            Params::validate_field(field, x).map_err(|e| at(format!("`model.{key}`: {e}")))?;
        }
    }
    let mut varied = grid.axis_names();
    if raw.lobes.is_some() || raw.orbits.is_some() {
        // `drillsweep lobes` and `orbits` vary W0 and Omega0 over their own window.
        varied.extend(["w0", "omega0"]);
    }
    if let Err(e) = base.validate() {
        let fields = e.fields();
        if fields.iter().all(|f| !varied.contains(f)) {
            let span = fields
                .iter()
                .find_map(|f| raw.model.get(*f))
                .map(Spanned::span);
            let key = fields
                .iter()
                .find(|f| raw.model.contains_key(**f))
                .map_or_else(|| "[model]".to_string(), |f| format!("`model.{f}`"));
            return Err(cx.err(
                span,
                format!("{key}: {e} (no axis varies these, so every point would be invalid)"),
            ));
        }
    }
    Ok(base)
}

/// The grid of `[axes]`: N values (default one, [`DEFAULT_MODES`], or the rig's
/// `rig_modes`) and the parameter axes in the canonical order of [`Params::NAMES`].
/// The number of points is checked ([`settings::grid_size`]) on the axes' lengths before
/// any range is made; then every value of every parameter axis is checked by its
/// parameter's own rule ([`Params::validate_field`]), so that a value that can never
/// be valid is an error before any work, not a row of `invalid_params`.
fn grid(cx: &Ctx, raw: &RawSpec, rig_modes: Option<usize>) -> std::result::Result<Grid, SpecError> {
    let mut defs = Vec::new();
    let mut modes = vec![rig_modes.unwrap_or(DEFAULT_MODES)];
    for (key, v) in &raw.axes {
        let def = axis_def(cx, &format!("axes.{key}"), v)?;
        if key == "modes" {
            let values = match def {
                axes::AxisDef::List(values) => values,
                range => {
                    settings::grid_size(&[("axes.modes", range.len())])
                        .map_err(|e| cx.err(Some(v.span()), e.spec_message()))?;
                    range.values()
                }
            };
            let given: Vec<usize> = values
                .iter()
                .map(|&m| {
                    settings::modes(m, Setting::Modes)
                        .map_err(|e| cx.err(Some(v.span()), e.spec_message()))
                })
                .collect::<std::result::Result<_, _>>()?;
            match rig_modes {
                Some(r) if given.len() > 1 => {
                    return Err(cx.err(
                        Some(v.span()),
                        format!(
                            "`axes.modes` sweeps {} values of N, but the rig fixes `modes = {r}`: \
                             remove `modes` from the rig, or from [axes]",
                            given.len()
                        ),
                    ))
                }
                // The rig's N replaces the spec's one N.
                Some(_) => {}
                None => modes = given,
            }
        } else {
            defs.push((axis_name(cx, key, v)?, def, v));
        }
    }
    let mut lengths = vec![("modes", modes.len() as u64)];
    lengths.extend(defs.iter().map(|(name, d, _)| (*name, d.len())));
    settings::grid_size(&lengths).map_err(|e| cx.err(None, e.spec_message()))?;
    let mut axes = Vec::with_capacity(defs.len());
    for (name, d, v) in defs {
        let values = d.values();
        for &x in &values {
            Params::validate_field(name, x).map_err(|e| {
                cx.err(
                    Some(v.span()),
                    format!("`axes.{name}` value {}: {e}", Num(x)),
                )
            })?;
        }
        axes.push(Axis { name, values });
    }
    axes.sort_by_key(|a| Params::NAMES.iter().position(|n| *n == a.name));
    Ok(Grid::new(modes, axes))
}

/// The parameter an axis key names.
fn axis_name(
    cx: &Ctx,
    key: &str,
    v: &Spanned<Value>,
) -> std::result::Result<&'static str, SpecError> {
    Params::NAMES
        .iter()
        .find(|n| **n == key)
        .copied()
        .ok_or_else(|| {
            cx.err(
                Some(v.span()),
                format!(
                    "`axes.{key}`: unknown axis (known: modes, {})",
                    Params::NAMES.join(", ")
                ),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::text::not_utf8;
    use super::*;
    use drillsweep_model::integrate::Method;
    use std::path::PathBuf;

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
        let s = Spec::parse(OK).unwrap();
        assert!(s.simulation.is_none());
        let p = s.study;
        assert_eq!(p.name, "t");
        assert_eq!(p.grid.len(), 4 * 2 * 2);
        assert_eq!(p.output, PathBuf::from("results/t.parquet"));
        assert_eq!(p.grid.axes[0].name, "w0");
        assert_eq!(p.grid.axes[0].values, vec![10e3, 40e3, 70e3, 100e3]);
        assert_eq!(p.grid.axes[1].name, "omega0");
        assert_eq!(p.row_group, 4096);
    }

    fn err(src: &str) -> String {
        Spec::parse(src).unwrap_err().to_string()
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
            Spec::parse(&format!("name = \"t\"\n[simulation]\n{extra}"))
                .unwrap()
                .simulation
                .unwrap()
                .options
                .method
        };
        assert_eq!(plan(""), Method::Dop853);
        assert_eq!(plan("method = \"dopri5\"\n"), Method::Dopri5);
        assert_eq!(plan("method = \"dop853\"\n"), Method::Dop853);
        assert_eq!(plan("method = \"expo\"\n"), Method::Expo);
    }

    #[test]
    fn stability_method_defaults_to_galerkin_and_is_checked() {
        use drillsweep_model::stability::StabilityMethod;
        let plan = |extra: &str| {
            Spec::parse(&format!("name = \"t\"\n[stability]\n{extra}"))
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
    fn type_errors_name_the_key_and_no_rust_type() {
        let e = err("name = \"t\"\n[output]\nrow_group = 1.5\n[stability]\n");
        assert!(
            e.starts_with("line 3, column 13: `output.row_group`: invalid type: number `1.5`, expected a whole number"),
            "{e}"
        );
        let e = err("name = \"t\"\n[simulation]\nperturbation = 5\n");
        assert!(e.contains("`simulation.perturbation`"), "{e}");
        assert!(!e.contains("Raw") && !e.contains("i64"), "{e}");
        assert!(e.contains("expected a table such as { dv = 0.01 }"), "{e}");
    }

    #[test]
    fn a_spec_that_is_not_utf8_is_placed_at_its_first_bad_byte() {
        let e = String::from_utf8(b"name = \"t\"\n# caf\xe9\n".to_vec()).unwrap_err();
        let e = not_utf8(&e);
        assert_eq!(e.location, Some((2, 6)));
        assert!(
            e.to_string()
                .starts_with("line 2, column 6: the spec is not UTF-8 text: byte 16 (0xe9)"),
            "{e}"
        );
    }

    #[test]
    fn embedded_default_spec_is_valid() {
        let p = Spec::parse(DEFAULT_SPEC).unwrap().sweep().unwrap();
        assert!(p.analyses.stability().is_some());
        assert!(p.study.grid.len() > 1000);
    }

    #[test]
    fn each_command_takes_the_tables_it_needs() {
        let only_lobes = "name = \"t\"\n[lobes]\nomega0 = [1.0]\nw0 = { from = 1e4, to = 2e4 }\n";
        let e = Spec::parse(only_lobes).unwrap().sweep().unwrap_err();
        assert!(e.message.contains("nothing for `drillsweep run`"), "{e}");
        assert_eq!(
            Spec::parse(only_lobes)
                .unwrap()
                .lobes()
                .unwrap()
                .lobes
                .modes,
            16
        );
        let e = Spec::parse(OK).unwrap().lobes().unwrap_err();
        assert!(e.message.contains("no [lobes] table"), "{e}");
        let e = Spec::parse(OK).unwrap().frontier().unwrap_err();
        assert!(e.message.contains("[frontier]"), "{e}");
        let f = "name = \"t\"\n[axes]\nw0 = [1e4, 2e4]\nomega0 = [3.0]\n[simulation]\n[frontier]\ntolerance = 5\n";
        let p = Spec::parse(f).unwrap().frontier().unwrap();
        assert_eq!((p.w_axis, p.tolerance, p.study.row_group), (0, 5.0, 256));
        let one = f.replace("w0 = [1e4, 2e4]", "w0 = [1e4]");
        let e = Spec::parse(&one).unwrap().frontier().unwrap_err();
        assert!(e.message.contains("at least 2 values"), "{e}");
    }
}
