//! The table of model parameters a user can set (`drillsweep params`): each name with
//! its default, unit, meaning and rule.
//!
//! The names and defaults are the model's ([`Params::NAMES`], [`Params::default`]),
//! read here, not copied. The rules are [`Params::validate`]'s, worded for people;
//! the tests below check each wording against the validator (a value that breaks the
//! stated rule is refused by it, a value that keeps it is accepted), so the table
//! cannot drift from the model.

use drillsweep_model::params::MAX_MODES;
use drillsweep_model::Params;
use serde::Serialize;

/// One model parameter: how to set it, its default, unit and rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamInfo {
    /// The name (`--set NAME=VALUE`, `[model] NAME`, `[axes] NAME`, the Parquet column).
    pub name: &'static str,
    /// The model default, in `unit`.
    pub default: f64,
    /// The SI unit (`-` for a pure number).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The rule a value must keep.
    pub rule: String,
    /// Where it can be given: `--set`, `[model]`, `[axes]` (and for `w0`/`omega0`
    /// their own flags).
    pub set_by: &'static str,
}

/// Unit ([`Params::unit`]) and meaning of a parameter of [`Params::NAMES`].
fn unit_and_description(name: &str) -> (&'static str, &'static str) {
    let description = match name {
        "ka" => "axial stiffness K_a",
        "mass" => "axial mass M",
        "kt" => "torsional stiffness K_t",
        "inertia" => "rotational inertia I",
        "a" => "bit radius a",
        "l" => "wear-flat length l",
        "eps" => "rock intrinsic specific energy eps",
        "sigma" => "contact stress sigma",
        "mu" => "friction coefficient mu",
        "zeta" => "cutter inclination zeta",
        "xi" => "axial damping ratio xi",
        "kappa" => "torsional damping ratio kappa",
        "blades" => "number of blades n",
        "gamma" => "bit geometry number gamma",
        "w0" => "weight on bit W0",
        "omega0" => "top-drive speed Omega0",
        _ => "?",
    };
    (Params::unit(name).unwrap_or("?"), description)
}

/// The rule of a parameter of [`Params::NAMES`], as [`Params::validate`] applies it.
fn rule(name: &str) -> String {
    match name {
        "blades" => "a whole number in 1..=1000".into(),
        "gamma" => "finite and > 1".into(),
        "w0" => {
            let d = Params::default();
            format!(
                "finite and > F_f = sigma*a*l (the wear-flat friction force, {} N with \
                 the default sigma, a, l): otherwise there is no cutting steady state; and \
                 with a steady cut per revolution d0 below the bit radius a (W0 below \
                 about 2.1e5 N at the defaults)",
                d.sigma * d.a * d.l
            )
        }
        _ => "finite and > 0".into(),
    }
}

/// Every model parameter in the canonical order of [`Params::NAMES`], then the number
/// of Galerkin modes `modes` (not a [`Params`] field: `--modes` or `[axes] modes`).
pub fn table() -> Vec<ParamInfo> {
    let d = Params::default();
    let mut rows: Vec<ParamInfo> = d
        .entries()
        .into_iter()
        .map(|(name, default)| {
            let (unit, description) = unit_and_description(name);
            let set_by = match name {
                "w0" => "--set, --w0, [model], [axes]",
                "omega0" => "--set, --omega0, [model], [axes]",
                _ => "--set, [model], [axes]",
            };
            ParamInfo {
                name,
                default,
                unit,
                description,
                rule: rule(name),
                set_by,
            }
        })
        .collect();
    rows.push(ParamInfo {
        name: "modes",
        default: crate::settings::DEFAULT_MODES as f64,
        unit: "-",
        description: "number of Galerkin modes N (state dimension N + 4)",
        rule: format!("a whole number in 1..={MAX_MODES}"),
        set_by: "--modes, [axes] modes, [lobes] modes (not --set or [model])",
    });
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use drillsweep_model::params::validate_modes;

    fn with(name: &str, v: f64) -> Params {
        let mut p = Params::default();
        p.set(name, v).unwrap();
        p
    }

    #[test]
    fn every_parameter_is_listed_once_with_the_models_default() {
        let t = table();
        let names: Vec<_> = t.iter().map(|r| r.name).collect();
        let mut expected = Params::NAMES.to_vec();
        expected.push("modes");
        assert_eq!(names, expected);
        for r in &t[..Params::NAMES.len()] {
            assert_eq!(Some(r.default), Params::default().get(r.name), "{}", r.name);
            assert_ne!(r.unit, "?", "{}", r.name);
        }
        assert!(Params::default().validate().is_ok());
    }

    #[test]
    fn the_stated_rules_are_the_validators() {
        for r in table() {
            let refused: &[f64] = match r.rule.as_str() {
                "finite and > 0" => &[0.0, -1.0, f64::NAN, f64::INFINITY],
                "finite and > 1" => &[1.0, 0.5, f64::NAN],
                "a whole number in 1..=1000" => &[0.0, 2.5, 1001.0, f64::NAN],
                _ if r.name == "w0" => &[7000.0, 6999.0, 0.0, f64::NAN],
                _ => &[0.0, 1.5, (MAX_MODES + 1) as f64],
            };
            for &v in refused {
                let ok = if r.name == "modes" {
                    validate_modes(v).is_ok()
                } else {
                    with(r.name, v).validate().is_ok()
                };
                assert!(!ok, "{} = {v} is refused by the rule {:?}", r.name, r.rule);
            }
            // The default keeps the rule; so does a value just inside it.
            let inside = match r.name {
                "gamma" => 1.0001,
                "blades" => 1.0,
                "w0" => 7000.001,
                "modes" => MAX_MODES as f64,
                _ => 1e-3,
            };
            // (Its own rule: a value near 0 of `a` or `eps` keeps it, but makes the cut
            // of the default W0 deeper than the bit, which the rule of `w0` words.)
            let ok = match r.name {
                "modes" => validate_modes(inside).is_ok(),
                "w0" => with(r.name, inside).validate().is_ok(),
                name => Params::validate_field(
                    Params::NAMES.iter().copied().find(|n| *n == name).unwrap(),
                    inside,
                )
                .is_ok(),
            };
            assert!(ok, "{} = {inside} keeps the rule {:?}", r.name, r.rule);
        }
    }
}
