//! Model parameters (docs/model.md section 1), their validation, and the derived quantities.
//!
//! All quantities are SI: N, m, kg, s, rad. The names of the fields are the names used
//! everywhere else (CLI `--set NAME=VALUE`, TOML specs, Parquet columns), so they are
//! part of the public contract.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The physical parameters of the two-degree-of-freedom drill-string model.
///
/// Defaults are Table 1 of the paper (Nandakumar & Wiercigroch 2012/2013), with
/// `W0 = 30 kN` and `Omega0 = 9.425 rad/s` (the first public reference point).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Axial stiffness `K_a` (N/m).
    pub ka: f64,
    /// Axial mass `M` (kg).
    pub mass: f64,
    /// Torsional stiffness `K_t` (N m/rad).
    pub kt: f64,
    /// Rotational inertia `I` (kg m^2).
    pub inertia: f64,
    /// Bit radius `a` (m).
    pub a: f64,
    /// Wear-flat length `l` (m).
    pub l: f64,
    /// Rock intrinsic specific energy `eps` (Pa).
    pub eps: f64,
    /// Contact stress `sigma` (Pa).
    pub sigma: f64,
    /// Friction coefficient `mu` (-).
    pub mu: f64,
    /// Cutter inclination `zeta` (-).
    pub zeta: f64,
    /// Axial damping ratio `xi` (-).
    pub xi: f64,
    /// Torsional damping ratio `kappa` (-).
    pub kappa: f64,
    /// Number of blades `n` (-), a whole number in 1..=[`MAX_BLADES`] (stored as `f64`
    /// so that it can be set and swept by name like every other parameter).
    pub blades: f64,
    /// Bit geometry number `gamma` (-), > 1.
    pub gamma: f64,
    /// Weight on bit `W0` (N).
    pub w0: f64,
    /// Top-drive speed `Omega0` (rad/s).
    pub omega0: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            ka: 5e5,
            mass: 30667.0,
            kt: 700.0,
            inertia: 130.0,
            a: 0.1,
            l: 0.001,
            eps: 50e6,
            sigma: 70e6,
            mu: 0.4,
            zeta: 0.4,
            xi: 0.02,
            kappa: 0.03,
            blades: 6.0,
            gamma: 2.0,
            w0: 30e3,
            omega0: 9.425,
        }
    }
}

/// Largest number of blades accepted: far more than any drag bit has, and the exact
/// count's delay (`tau0 = 2 pi / (n Omega0)`) stays in the range it certifies.
pub const MAX_BLADES: f64 = 1000.0;

/// The delay numbers where the exact count is known to certify (measured at the
/// defaults, docs/model.md section 4): the blade-passing delay `tau0` spans between
/// 1e-6 and 30 periods of the fastest mechanical mode ([`Params::delay_periods`]).
/// Beyond it the count's work grows with the number of roots it must enclose (about a
/// second a point at 1e4 periods).
pub const CERTIFIED_DELAY: (f64, f64) = (1e-6, 30.0);

/// Largest number of Galerkin modes accepted; beyond it the surface modes are far
/// stiffer than any use of the model needs, and the dense eigenproblem is slow.
pub const MAX_MODES: usize = 512;

/// Why a parameter set (or a parameter name) is rejected. Every variant names the
/// field, the value and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The name is not one of [`Params::NAMES`].
    #[error("unknown parameter `{name}` (known: {known})", known = Params::NAMES.join(", "))]
    UnknownName {
        /// The name given.
        name: String,
    },
    /// The parameter is a whole number (`blades`) and cannot be continued.
    #[error("parameter `{name}` is a whole number and cannot be continued; choose a continuous parameter")]
    NotContinuous {
        /// The name given.
        name: &'static str,
    },
    /// A parameter is NaN or infinite.
    #[error("parameter `{field}` = {} must be finite", Num(*value))]
    NotFinite {
        /// Parameter name.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    #[error("parameter `{field}` = {} must be > 0", Num(*value))]
    NotPositive {
        /// Parameter name.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// `blades` is not a whole number in 1..=[`MAX_BLADES`].
    #[error("parameter `blades` = {} must be a whole number in 1..=1000 (drag bits have up to a few dozen blades)", Num(*value))]
    BladesNotWhole {
        /// Value given.
        value: f64,
    },
    /// `gamma <= 1`.
    #[error("parameter `gamma` = {} must be > 1 (bit geometry number)", Num(*value))]
    GammaNotAboveOne {
        /// Value given.
        value: f64,
    },
    /// `W0 <= F_f`: the weight on bit does not exceed the wear-flat friction force, so
    /// there is no cutting steady state (`d0 <= 0`).
    #[error(
        "parameter `w0` = {} N must exceed the friction force F_f = sigma*a*l = {} N: \
         otherwise there is no cutting steady state (d0 <= 0)",
        Num(*w0),
        Num(*f_f)
    )]
    NoCuttingSteadyState {
        /// Weight on bit given (N).
        w0: f64,
        /// Friction force `F_f = sigma a l` (N).
        f_f: f64,
    },
    /// The steady cut per revolution is at least the bit radius: far outside the cutting
    /// law, which is that of a cut much shallower than the bit.
    #[error(
        "the steady depth of cut per revolution d0 = {} m (at `w0` = {} N) must be below the \
         bit radius `a` = {} m: a deeper cut is outside the cutting law; lower `w0`, or check \
         `eps`, `zeta` and `a`",
        Num(*d0),
        Num(*w0),
        Num(*a)
    )]
    CutTooDeep {
        /// The steady depth of cut per revolution (m).
        d0: f64,
        /// The bit radius (m).
        a: f64,
        /// The weight on bit (N).
        w0: f64,
    },
    /// The number of Galerkin modes is out of range.
    #[error("`modes` = {} must be a whole number in 1..={max}", Num(*value), max = MAX_MODES)]
    Modes {
        /// Value given.
        value: f64,
    },
    /// A derived quantity (docs/model.md section 1) is not finite, or so large or so small
    /// that a product of two such numbers leaves the range of `f64`: the parameters
    /// are valid one by one but absurd together.
    #[error(
        "derived quantity `{quantity}` = {} {unit} (from {}) must be finite with magnitude \
         in [{}, {}]: check the parameters it is computed from",
        Num(*value),
        inputs.iter().map(|(n, v)| format!("{n} = {}", Num(*v))).collect::<Vec<_>>().join(", "),
        Num(MIN_DERIVED_MAGNITUDE),
        Num(MAX_DERIVED_MAGNITUDE)
    )]
    DerivedOutOfRange {
        /// The derived quantity (`d0`, `phi_s`, ...).
        quantity: &'static str,
        /// Its value (in `unit`).
        value: f64,
        /// Its SI unit.
        unit: &'static str,
        /// The parameters it is computed from, with their values.
        inputs: Vec<(&'static str, f64)>,
    },
}

impl ParamError {
    /// The parameters the violated rule is about (empty for an unknown name or N).
    pub fn fields(&self) -> Vec<&'static str> {
        match self {
            ParamError::UnknownName { .. } | ParamError::Modes { .. } => Vec::new(),
            ParamError::NotContinuous { name } => vec![name],
            ParamError::NotFinite { field, .. } | ParamError::NotPositive { field, .. } => {
                vec![field]
            }
            ParamError::BladesNotWhole { .. } => vec!["blades"],
            ParamError::GammaNotAboveOne { .. } => vec!["gamma"],
            ParamError::NoCuttingSteadyState { .. } => vec!["w0", "sigma", "a", "l"],
            ParamError::CutTooDeep { .. } => {
                vec![
                    "w0", "a", "eps", "zeta", "sigma", "l", "xi", "ka", "mass", "omega0",
                ]
            }
            ParamError::DerivedOutOfRange { inputs, .. } => {
                inputs.iter().map(|(n, _)| *n).collect()
            }
        }
    }
}

/// Largest magnitude accepted for a derived quantity: about `sqrt(f64::MAX) / 1e4`, so
/// that the square of a state scale (an error norm, a Jacobian product) stays finite.
pub const MAX_DERIVED_MAGNITUDE: f64 = 1e150;
/// Smallest non-zero magnitude accepted for a derived quantity (the reciprocal of
/// [`MAX_DERIVED_MAGNITUDE`]): a product of two stays a normal `f64`.
pub const MIN_DERIVED_MAGNITUDE: f64 = 1e-150;

/// A number for messages: at most 6 significant digits, in plain notation for
/// magnitudes in [1e-4, 1e6) (`30000`, `0.02`, `9.425`) and in `{:e}` notation
/// otherwise (`4.98e301`, `5e-12`); `NaN`, `inf` and `-inf` as Rust writes them.
///
/// ```
/// use drillsweep_model::params::Num;
/// assert_eq!(Num(30e3).to_string(), "30000");
/// assert_eq!(Num(1e308).to_string(), "1e308");
/// assert_eq!(Num(4.98123456e301).to_string(), "4.98123e301");
/// assert_eq!(Num(5e-12).to_string(), "5e-12");
/// assert_eq!(Num(0.1 + 0.2).to_string(), "0.3");
/// assert_eq!(Num(-4.735640123).to_string(), "-4.73564");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        // Rounded to 6 significant digits; the shortest text of that double has at
        // most those digits.
        let sci = format!("{x:.5e}");
        let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        if (-4..6).contains(&exp) {
            let rounded: f64 = sci.parse().unwrap_or(x);
            write!(f, "{rounded}")
        } else {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            write!(f, "{m}e{exp}")
        }
    }
}

/// `x` with at most 6 significant digits (see [`Num`]).
pub fn fmt_num(x: f64) -> String {
    Num(x).to_string()
}

impl Params {
    /// The parameter names, in the canonical order used for columns and metadata.
    pub const NAMES: [&'static str; 16] = [
        "ka", "mass", "kt", "inertia", "a", "l", "eps", "sigma", "mu", "zeta", "xi", "kappa",
        "blades", "gamma", "w0", "omega0",
    ];

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "ka" => &mut self.ka,
            "mass" => &mut self.mass,
            "kt" => &mut self.kt,
            "inertia" => &mut self.inertia,
            "a" => &mut self.a,
            "l" => &mut self.l,
            "eps" => &mut self.eps,
            "sigma" => &mut self.sigma,
            "mu" => &mut self.mu,
            "zeta" => &mut self.zeta,
            "xi" => &mut self.xi,
            "kappa" => &mut self.kappa,
            "blades" => &mut self.blades,
            "gamma" => &mut self.gamma,
            "w0" => &mut self.w0,
            "omega0" => &mut self.omega0,
            _ => return None,
        })
    }

    /// The SI unit of the parameter called `name` (`-` for a pure number), or `None`
    /// for an unknown name.
    pub fn unit(name: &str) -> Option<&'static str> {
        Some(match name {
            "ka" => "N/m",
            "mass" => "kg",
            "kt" => "N m/rad",
            "inertia" => "kg m^2",
            "a" | "l" => "m",
            "eps" | "sigma" => "Pa",
            "mu" | "zeta" | "xi" | "kappa" | "blades" | "gamma" => "-",
            "w0" => "N",
            "omega0" => "rad/s",
            _ => return None,
        })
    }

    /// Sets the parameter called `name` (one of [`Params::NAMES`]) to `value` (SI units).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        match self.slot(name) {
            Some(s) => {
                *s = value;
                Ok(())
            }
            None => Err(ParamError::UnknownName {
                name: name.to_string(),
            }),
        }
    }

    /// The value of the parameter called `name`, or `None` for an unknown name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut copy = *self;
        copy.slot(name).map(|v| *v)
    }

    /// `(name, value)` pairs in the order of [`Params::NAMES`].
    pub fn entries(&self) -> [(&'static str, f64); 16] {
        Self::NAMES.map(|n| (n, self.get(n).unwrap_or(f64::NAN)))
    }

    /// Checks the rules of docs/model.md section 1: every parameter finite and > 0, `blades`
    /// whole, `gamma > 1` and `W0 > F_f`; every derived quantity finite with a magnitude
    /// in [[`MIN_DERIVED_MAGNITUDE`], [`MAX_DERIVED_MAGNITUDE`]]
    /// ([`ParamError::DerivedOutOfRange`]); and a steady cut per revolution shallower
    /// than the bit radius, `d0 < a` ([`ParamError::CutTooDeep`]). The first violation
    /// found is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in self.entries() {
            Self::validate_field(field, value)?;
        }
        let f_f = self.sigma * self.a * self.l;
        if self.w0 <= f_f {
            return Err(ParamError::NoCuttingSteadyState { w0: self.w0, f_f });
        }
        let d = self.derived();
        d.check(self)?;
        if d.d0 >= self.a {
            return Err(ParamError::CutTooDeep {
                d0: d.d0,
                a: self.a,
                w0: self.w0,
            });
        }
        Ok(())
    }

    /// The rule of one parameter on its own (`field` one of [`Params::NAMES`]):
    /// finite and > 0, `blades` a whole number, `gamma > 1`. The rules that join
    /// several parameters (`W0 > F_f`, the derived quantities) are in
    /// [`Params::validate`].
    pub fn validate_field(field: &'static str, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NotFinite { field, value });
        }
        if value <= 0.0 {
            return Err(ParamError::NotPositive { field, value });
        }
        if field == "blades" && (value.fract() != 0.0 || !(1.0..=MAX_BLADES).contains(&value)) {
            return Err(ParamError::BladesNotWhole { value });
        }
        if field == "gamma" && value <= 1.0 {
            return Err(ParamError::GammaNotAboveOne { value });
        }
        Ok(())
    }

    /// The periods of the fastest mechanical mode (`max(sqrt(K_a / M), sqrt(K_t / I))`)
    /// that the blade-passing delay `tau0 = 2 pi / (n Omega0)` spans (-); see
    /// [`CERTIFIED_DELAY`].
    pub fn delay_periods(&self) -> f64 {
        let fastest = (self.ka / self.mass)
            .sqrt()
            .max((self.kt / self.inertia).sqrt());
        let tau0 = 2.0 * PI / (self.blades * self.omega0);
        tau0 * fastest / (2.0 * PI)
    }

    /// The derived quantities. Meaningful only for parameters that pass
    /// [`Params::validate`].
    pub fn derived(&self) -> Derived {
        Derived::new(self)
    }
}

/// Checks a number of Galerkin modes given as a real number (from a spec or a flag).
pub fn validate_modes(value: f64) -> Result<usize, ParamError> {
    if value.is_finite() && value.fract() == 0.0 && value >= 1.0 && value <= MAX_MODES as f64 {
        Ok(value as usize)
    } else {
        Err(ParamError::Modes { value })
    }
}

/// Quantities derived from [`Params`]; computed here and nowhere else.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Derived {
    /// Axial damping `C_a = 2 xi sqrt(K_a M)` (N s/m).
    pub c_a: f64,
    /// Torsional damping `C_t = 2 kappa sqrt(K_t I)` (N m s/rad).
    pub c_t: f64,
    /// Wear-flat friction force `F_f = sigma a l` (N).
    pub f_f: f64,
    /// Friction torque `T_f = mu a gamma F_f / 2` (N m).
    pub t_f: f64,
    /// Steady depth of cut per revolution `d0` (m).
    pub d0: f64,
    /// Steady penetration rate `V0 = Omega0 d0 / (2 pi)` (m/s).
    pub v0: f64,
    /// Steady chip per blade `c0 = d0 / n` (m).
    pub c0: f64,
    /// Steady twist `phi_s` (rad).
    pub phi_s: f64,
    /// Blade-passing delay `tau0 = 2 pi / (n Omega0)` (s).
    pub tau0: f64,
    /// Axial cutting stiffness `zeta eps a n` (N/m): the force per metre of chip per blade.
    pub k_cut: f64,
    /// Torque per metre of chip per blade `eps a^2 n / 2` (N m/m).
    pub k_torque: f64,
    /// `1 / M` (1/kg): the right-hand side multiplies instead of dividing, a division
    /// being several times the latency of a multiplication.
    pub inv_mass: f64,
    /// `1 / I` (1/(kg m^2)), for the same reason.
    pub inv_inertia: f64,
    /// Blade passes per radian `n / (2 pi)` (1/rad): the transport speed of the surface
    /// is `omega = n (Omega0 + w) / (2 pi)` (1/s, sectors per second).
    pub blades_per_rad: f64,
}

/// The derived quantities that are checked, each with its unit and the parameters it
/// is computed from.
const DERIVED_INPUTS: [(&str, &str, &[&str]); 9] = [
    ("c_a", "N s/m", &["xi", "ka", "mass"]),
    ("c_t", "N m s/rad", &["kappa", "kt", "inertia"]),
    ("f_f", "N", &["sigma", "a", "l"]),
    ("t_f", "N m", &["mu", "a", "gamma", "sigma", "l"]),
    (
        "d0",
        "m",
        &[
            "w0", "sigma", "a", "l", "zeta", "eps", "xi", "ka", "mass", "omega0",
        ],
    ),
    (
        "v0",
        "m/s",
        &[
            "omega0", "w0", "sigma", "a", "l", "zeta", "eps", "xi", "ka", "mass",
        ],
    ),
    (
        "c0",
        "m",
        &["w0", "blades", "sigma", "a", "l", "zeta", "eps"],
    ),
    (
        "phi_s",
        "rad",
        &[
            "kt", "a", "eps", "w0", "mu", "gamma", "sigma", "l", "kappa", "inertia", "omega0",
        ],
    ),
    ("tau0", "s", &["blades", "omega0"]),
];

impl Derived {
    /// Checks that every derived quantity is finite with a magnitude in
    /// [[`MIN_DERIVED_MAGNITUDE`], [`MAX_DERIVED_MAGNITUDE`]]; `p` are the parameters
    /// they were computed from (named in the error).
    pub fn check(&self, p: &Params) -> Result<(), ParamError> {
        let values = [
            self.c_a, self.c_t, self.f_f, self.t_f, self.d0, self.v0, self.c0, self.phi_s,
            self.tau0,
        ];
        for ((quantity, unit, inputs), value) in DERIVED_INPUTS.into_iter().zip(values) {
            let m = value.abs();
            if !(MIN_DERIVED_MAGNITUDE..=MAX_DERIVED_MAGNITUDE).contains(&m) {
                return Err(ParamError::DerivedOutOfRange {
                    quantity,
                    value,
                    unit,
                    inputs: inputs
                        .iter()
                        .map(|n| (*n, p.get(n).unwrap_or(f64::NAN)))
                        .collect(),
                });
            }
        }
        Ok(())
    }

    /// Computes every derived quantity of docs/model.md section 1.
    pub fn new(p: &Params) -> Self {
        let c_a = 2.0 * p.xi * (p.ka * p.mass).sqrt();
        let c_t = 2.0 * p.kappa * (p.kt * p.inertia).sqrt();
        let f_f = p.sigma * p.a * p.l;
        let t_f = p.mu * p.a * p.gamma * f_f / 2.0;
        let d0 = (p.w0 - f_f) / (p.zeta * p.a * p.eps + c_a * p.omega0 / (2.0 * PI));
        let v0 = p.omega0 * d0 / (2.0 * PI);
        let c0 = d0 / p.blades;
        let phi_s = -(p.a * p.a * p.eps * d0
            + p.mu * p.gamma * p.a * p.a * p.sigma * p.l
            + 2.0 * c_t * p.omega0)
            / (2.0 * p.kt);
        let tau0 = 2.0 * PI / (p.blades * p.omega0);
        Derived {
            c_a,
            c_t,
            f_f,
            t_f,
            d0,
            v0,
            c0,
            phi_s,
            tau0,
            k_cut: p.zeta * p.eps * p.a * p.blades,
            k_torque: p.eps * p.a * p.a * p.blades / 2.0,
            inv_mass: 1.0 / p.mass,
            inv_inertia: 1.0 / p.inertia,
            blades_per_rad: p.blades / (2.0 * PI),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_steady_values() {
        // docs/model.md section 4 table.
        let d = Params::default().derived();
        assert!((d.d0 - 0.0114574).abs() < 5e-8, "d0 = {}", d.d0);
        assert!((d.phi_s - -4.73564).abs() < 5e-6, "phi_s = {}", d.phi_s);
        let p = Params {
            w0: 20e3,
            omega0: 31.416,
            ..Params::default()
        };
        let d = p.derived();
        assert!((d.d0 - 0.0064205).abs() < 5e-8, "d0 = {}", d.d0);
        assert!((d.phi_s - -3.50535).abs() < 5e-6, "phi_s = {}", d.phi_s);
    }

    #[test]
    fn validation_names_field_value_and_rule() {
        let with = |name: &str, v: f64| {
            let mut p = Params::default();
            p.set(name, v).unwrap();
            p.validate()
        };
        let e = with("w0", 5000.0).unwrap_err();
        assert_eq!(
            e,
            ParamError::NoCuttingSteadyState {
                w0: 5000.0,
                f_f: 7000.0
            }
        );
        assert!(e.to_string().contains("7000"));
        assert!(with("xi", -1.0)
            .unwrap_err()
            .to_string()
            .contains("`xi` = -1"));
        assert!(matches!(
            with("blades", 2.5),
            Err(ParamError::BladesNotWhole { .. })
        ));
        assert!(matches!(
            with("gamma", 1.0),
            Err(ParamError::GammaNotAboveOne { .. })
        ));
        assert!(matches!(
            with("kt", f64::NAN),
            Err(ParamError::NotFinite { field: "kt", .. })
        ));
        assert!(Params::default().validate().is_ok());
    }

    #[test]
    fn set_and_get_by_name() {
        let mut p = Params::default();
        for (i, n) in Params::NAMES.iter().enumerate() {
            p.set(n, i as f64 + 0.5).unwrap();
        }
        for (i, n) in Params::NAMES.iter().enumerate() {
            assert_eq!(p.get(n), Some(i as f64 + 0.5));
        }
        assert!(matches!(
            p.set("W0", 1.0),
            Err(ParamError::UnknownName { .. })
        ));
    }

    #[test]
    fn absurd_parameters_are_refused_by_their_derived_quantities() {
        let p = Params {
            w0: 1e308,
            ..Params::default()
        };
        let e = p.validate().unwrap_err();
        let ParamError::DerivedOutOfRange {
            quantity, inputs, ..
        } = &e
        else {
            panic!("{e}")
        };
        assert_eq!(*quantity, "d0");
        assert!(inputs.contains(&("w0", 1e308)));
        let text = e.to_string();
        assert!(text.starts_with("derived quantity `d0` = 4.98"), "{text}");
        assert!(text.contains("w0 = 1e308") && text.len() < 400, "{text}");
        let p = Params {
            omega0: 1e308,
            ..Params::default()
        };
        let e = p.validate().unwrap_err();
        assert!(matches!(e, ParamError::DerivedOutOfRange { .. }), "{e}");
        assert!(e.to_string().contains("omega0 = 1e308"), "{e}");
        // Small but sane values pass: d0 = 5e-12 m is a valid (if tiny) cut.
        let f_f = Params::default().derived().f_f;
        let p = Params {
            w0: f_f * (1.0 + 1e-9),
            ..Params::default()
        };
        assert!(p.validate().is_ok());
        assert!(p.derived().d0 < 1e-10);
    }

    #[test]
    fn a_cut_as_deep_as_the_bit_radius_is_refused() {
        // d0 = (W0 - F_f) / (zeta a eps + C_a Omega0 / 2 pi): 0.1 m at about 207 kN.
        let at = |w0: f64| Params {
            w0,
            ..Params::default()
        };
        assert!(at(200e3).validate().is_ok());
        let e = at(250e3).validate().unwrap_err();
        assert!(matches!(e, ParamError::CutTooDeep { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("d0 = 0.121") && text.contains("`a` = 0.1 m"),
            "{text}"
        );
        assert!(e.fields().contains(&"w0"));
        // A wider bit takes the same weight.
        let wide = Params {
            a: 0.2,
            ..at(250e3)
        };
        assert!(wide.validate().is_ok());
    }

    #[test]
    fn numbers_in_messages_have_at_most_six_significant_digits() {
        for (x, text) in [
            (30e3, "30000"),
            (0.02, "0.02"),
            (1e-4, "0.0001"),
            (123456.7, "123457"),
            (1e6, "1e6"),
            (5e-12, "5e-12"),
            (-1e308, "-1e308"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
            (0.0, "0"),
        ] {
            assert_eq!(fmt_num(x), text);
        }
        let e = Params::validate_field("xi", -5.0).unwrap_err();
        assert_eq!(e.to_string(), "parameter `xi` = -5 must be > 0");
        let e = Params::validate_field("w0", 1e300 * 1e10).unwrap_err();
        assert_eq!(e.to_string(), "parameter `w0` = inf must be finite");
    }

    #[test]
    fn modes_rule() {
        assert_eq!(validate_modes(16.0), Ok(16));
        assert!(validate_modes(0.0).is_err());
        assert!(validate_modes(2.5).is_err());
        assert!(validate_modes(1e9).is_err());
    }
}
