//! `drillsweep params`: every model parameter with its default, unit and rule; with
//! `--rig` or `--set`, the effective value of each (and where it comes from) and the
//! derived quantities of the steady state.

use super::write_report;
use crate::cli::ParamsArgs;
use crate::error::Result;
use drillsweep_model::params::fmt_num;
use drillsweep_model::Params;
use drillsweep_sweep::overrides::Overrides;
use drillsweep_sweep::params::{table, ParamInfo};
use drillsweep_sweep::settings::DEFAULT_MODES;
use serde::Serialize;
use std::io::Write;

/// The table: one row per parameter, columns aligned.
fn text(rows: &[ParamInfo]) -> String {
    let mut s = format!(
        "{:<8} {:>10} {:<9} {:<38} {}\n",
        "name", "default", "unit", "meaning", "rule"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<8} {:>10} {:<9} {:<38} {}; set by {}\n",
            r.name,
            format!("{}", r.default),
            r.unit,
            r.description,
            r.rule,
            r.set_by
        ));
    }
    s
}

/// One parameter's effective value.
#[derive(Debug, Serialize)]
struct Effective {
    name: &'static str,
    value: f64,
    default: f64,
    unit: &'static str,
    /// `default`, `rig` or `--set`.
    source: &'static str,
}

/// One derived quantity of the steady state.
#[derive(Debug, Serialize)]
struct DerivedValue {
    name: &'static str,
    value: f64,
    unit: &'static str,
    meaning: &'static str,
}

/// What `params --rig/--set` reports.
#[derive(Debug, Serialize)]
struct EffectiveReport {
    rig: Option<String>,
    rig_hash: Option<String>,
    params: Vec<Effective>,
    modes: usize,
    modes_source: &'static str,
    /// The derived quantities at the effective W0 and Omega0, or null when the
    /// parameters have no steady state (`invalid` says why).
    derived: Option<Vec<DerivedValue>>,
    invalid: Option<String>,
}

fn effective(o: &Overrides) -> EffectiveReport {
    let defaults = Params::default();
    let p = o.apply(defaults);
    let given = o.given();
    let params = table()
        .into_iter()
        .filter(|r| r.name != "modes")
        .map(|r| {
            let source = match given.iter().rev().find(|g| g.name == r.name) {
                Some(g) if g.by_set => "--set",
                Some(_) => "rig",
                None => "default",
            };
            Effective {
                name: r.name,
                value: p.get(r.name).unwrap_or(f64::NAN),
                default: r.default,
                unit: r.unit,
                source,
            }
        })
        .collect();
    let (derived, invalid) = match p.validate() {
        Ok(()) => {
            let d = p.derived();
            let v = |name, value, unit, meaning| DerivedValue {
                name,
                value,
                unit,
                meaning,
            };
            let list = vec![
                v("c_a", d.c_a, "N s/m", "axial damping 2 xi sqrt(K_a M)"),
                v(
                    "c_t",
                    d.c_t,
                    "N m s/rad",
                    "torsional damping 2 kappa sqrt(K_t I)",
                ),
                v("f_f", d.f_f, "N", "wear-flat friction force sigma a l"),
                v("t_f", d.t_f, "N m", "friction torque mu a gamma F_f / 2"),
                v("d0", d.d0, "m", "steady depth of cut per revolution"),
                v("v0", d.v0, "m/s", "steady rate of penetration"),
                v("c0", d.c0, "m", "steady chip per blade d0 / n"),
                v("phi_s", d.phi_s, "rad", "steady twist"),
                v("tau0", d.tau0, "s", "blade-passing delay 2 pi / (n Omega0)"),
            ];
            (Some(list), None)
        }
        Err(e) => (None, Some(e.to_string())),
    };
    EffectiveReport {
        rig: o.rig.as_ref().map(|r| r.path.display().to_string()),
        rig_hash: o.rig.as_ref().map(|r| r.hash.clone()),
        params,
        modes: o.modes().unwrap_or(DEFAULT_MODES),
        modes_source: if o.modes().is_some() {
            "rig"
        } else {
            "default"
        },
        derived,
        invalid,
    }
}

fn effective_text(r: &EffectiveReport) -> String {
    let mut s = match (&r.rig, &r.rig_hash) {
        (Some(p), Some(h)) => format!("rig {p} (rig_hash {h})\n"),
        _ => String::new(),
    };
    s.push_str(&format!(
        "{:<8} {:>12} {:>12} {:<9} {}\n",
        "name", "value", "default", "unit", "from"
    ));
    for p in &r.params {
        s.push_str(&format!(
            "{:<8} {:>12} {:>12} {:<9} {}\n",
            p.name,
            fmt_num(p.value),
            fmt_num(p.default),
            p.unit,
            p.source
        ));
    }
    s.push_str(&format!(
        "{:<8} {:>12} {:>12} {:<9} {}\n",
        "modes", r.modes, DEFAULT_MODES, "-", r.modes_source
    ));
    match (&r.derived, &r.invalid) {
        (Some(d), _) => {
            s.push_str("\nderived at these W0 and Omega0:\n");
            for q in d {
                s.push_str(&format!(
                    "{:<8} {:>12} {:<9} {}\n",
                    q.name,
                    fmt_num(q.value),
                    q.unit,
                    q.meaning
                ));
            }
        }
        (None, Some(why)) => s.push_str(&format!("\nno steady state at these values: {why}\n")),
        (None, None) => {}
    }
    s
}

/// `drillsweep params`.
pub fn params(a: &ParamsArgs, out: &mut dyn Write) -> Result<()> {
    let o = a.study.overrides()?;
    if o.is_empty() {
        let rows = table();
        return write_report(out, a.json, &rows, text(&rows));
    }
    let r = effective(&o);
    write_report(out, a.json, &r, effective_text(&r))
}
