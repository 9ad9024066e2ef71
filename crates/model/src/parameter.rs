//! One model parameter chosen by name: the parameter a branch of cycles is continued in
//! and a Hopf point is located along (docs/model.md section 8).
//!
//! Any parameter of [`Params::NAMES`] that varies continuously can be continued; the
//! number of blades cannot (it is a whole number). What the engines need to know of the
//! parameter is how it enters the field: W0 enters only through the steady state's
//! constant terms, so `df/dW0` does not depend on the state, and the guards' forms do
//! not depend on W0. Every other parameter is treated in general: `df/dp` is evaluated
//! along the orbit, and the guards' dependence on `p` enters the saltation of the
//! parameter sensitivity.

use crate::params::{ParamError, Params};

/// A continuous model parameter, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Parameter {
    name: &'static str,
}

impl Parameter {
    /// The weight on bit `W0` (N).
    pub const W0: Parameter = Parameter { name: "w0" };

    /// The parameter called `name`: one of [`Params::NAMES`] other than `blades`.
    pub fn named(name: &str) -> Result<Self, ParamError> {
        match Params::NAMES.iter().find(|n| **n == name) {
            Some(&"blades") => Err(ParamError::NotContinuous { name: "blades" }),
            Some(n) => Ok(Parameter { name: n }),
            None => Err(ParamError::UnknownName {
                name: name.to_string(),
            }),
        }
    }

    /// Its name, as in [`Params::NAMES`].
    pub fn name(self) -> &'static str {
        self.name
    }

    /// Its SI unit (`-` for a pure number).
    pub fn unit(self) -> &'static str {
        Params::unit(self.name).unwrap_or("?")
    }

    /// Its value in `p` (its unit).
    pub fn of(self, p: &Params) -> f64 {
        p.get(self.name).unwrap_or(f64::NAN)
    }

    /// `p` with this parameter set to `value` (its unit); not validated.
    pub fn set(self, p: &Params, value: f64) -> Params {
        let mut q = *p;
        // The name is one of `Params::NAMES` by construction.
        let _ = q.set(self.name, value);
        q
    }

    /// Whether `df/dp` is the same at every state and the guards' forms do not depend
    /// on `p` (true of W0 alone: it enters the field only through constant terms).
    pub fn enters_as_a_constant(self) -> bool {
        self == Self::W0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{form, Guard};
    use crate::system::{Model, Phase};

    #[test]
    fn every_continuous_parameter_is_found_by_name_and_blades_is_refused() {
        for name in Params::NAMES {
            match Parameter::named(name) {
                Ok(p) => {
                    assert_eq!(p.name(), name);
                    let q = p.set(&Params::default(), 1.5 * p.of(&Params::default()));
                    assert_eq!(
                        q.get(name),
                        Some(1.5 * Params::default().get(name).unwrap())
                    );
                    assert_ne!(p.unit(), "?");
                }
                Err(e) => {
                    assert_eq!(name, "blades");
                    assert!(e.to_string().contains("whole number"), "{e}");
                }
            }
        }
        assert!(matches!(
            Parameter::named("torque"),
            Err(ParamError::UnknownName { .. })
        ));
    }

    /// The shortcut W0 takes is true of W0 alone: the guards' forms do not move with it,
    /// and they do move with `kt` and `omega0`.
    #[test]
    fn only_w0_leaves_the_guards_where_they_are() {
        let base = Params {
            w0: 50e3,
            omega0: 12.0,
            ..Params::default()
        };
        let forms = |p: Params| {
            let m = Model::with_modes(p, 4).unwrap();
            [Phase::Cutting, Phase::Stick]
                .into_iter()
                .flat_map(|ph| {
                    [Guard::Contact, Guard::BitSpeed, Guard::Slip]
                        .map(|g| format!("{:?}", form(&m, ph, g)))
                })
                .collect::<Vec<_>>()
        };
        for (name, moves) in [("w0", false), ("kt", true), ("omega0", true)] {
            let p = Parameter::named(name).unwrap();
            let other = p.set(&base, 1.01 * p.of(&base));
            assert_eq!(forms(base) != forms(other), moves, "{name}");
            assert_eq!(p.enters_as_a_constant(), !moves);
        }
    }
}
