//! The typed plan of each command from a validated [`Spec`]: what each command needs of
//! the spec, checked (`drillsweep run` an analysis, `lobes` and `orbits` one parameter
//! set and a bounded number of points, `frontier` a `w0` axis), with that command's
//! output and kind.

use super::{Spec, SpecError};
use crate::io::OutputKind;
use crate::orbits::OrbitsPlan;
use crate::plan::{Analyses, FrontierPlan, LobesPlan, Study, SweepPlan};
use crate::settings;
use drillsweep_model::lobes::LobeModel;
use drillsweep_model::params::Num;

impl Spec {
    /// The study of one command: the spec's, with that command's output and kind.
    fn study_for(&self, kind: OutputKind) -> Study {
        Study {
            output: self.outputs.of(kind).to_path_buf(),
            kind,
            ..self.study.clone()
        }
    }

    /// The plan of `drillsweep run`: needs `[stability]` and/or `[simulation]`.
    ///
    /// ```
    /// use drillsweep_sweep::spec::Spec;
    ///
    /// let spec = "name = \"m\"\n[axes]\nw0 = [2e4, 3e4]\nomega0 = { from = 1.0, to = 40.0, steps = 5 }\n";
    /// // Without an analysis there is nothing to run, and the error says what to add.
    /// let e = Spec::parse(spec).unwrap_err();
    /// assert!(e.to_string().contains("add a [stability], [simulation], [lobes] or [orbits] table"));
    /// let plan = Spec::parse(&format!("{spec}[stability]\n"))?.sweep()?;
    /// assert_eq!(plan.study.grid.len(), 10);
    /// assert!(plan.analyses.stability().is_some() && plan.analyses.simulation().is_none());
    /// // Every value is checked against its setting's rule, naming the key.
    /// let e = Spec::parse(&format!("{spec}[stability]\ntolerance = -1.0\n")).unwrap_err();
    /// assert!(e.to_string().contains("`stability.tolerance` = -1"), "{e}");
    /// # Ok::<(), drillsweep_sweep::spec::SpecError>(())
    /// ```
    pub fn sweep(self) -> std::result::Result<SweepPlan, SpecError> {
        let analyses = Analyses::of(self.stability, self.simulation).ok_or_else(|| {
            SpecError::whole("nothing for `drillsweep run` to compute: add a [stability] and/or a [simulation] table")
        })?;
        Ok(SweepPlan {
            study: self.study_for(OutputKind::Sweep),
            analyses,
        })
    }

    /// The plan of `drillsweep lobes`: needs `[lobes]`, and sweeps no other parameter
    /// than W0 and Omega0 (`Spec::one_parameter_set`).
    pub fn lobes(self) -> std::result::Result<LobesPlan, SpecError> {
        let Some(lobes) = self.lobes.clone() else {
            return Err(SpecError::whole(
                "no [lobes] table: `drillsweep lobes` needs one (see docs/spec.md)",
            ));
        };
        let study = self.one_parameter_set("lobes", OutputKind::Lobes)?;
        let lo = lobes.omega0.iter().copied().fold(f64::INFINITY, f64::min);
        let candidates = LobeModel::new(&study.base).candidate_lobes(lo);
        let bound = settings::lobe_points_bound(candidates, lobes.resolution, lobes.omega0.len());
        if !(bound <= settings::MAX_LOBE_POINTS) {
            return Err(SpecError::whole(&format!(
                "`lobes.resolution` = {} with the lowest `lobes.omega0` = {} rad/s: up to {} lobes \
                 can enter the window, so the diagram could have {} points, more than the limit of \
                 {}: raise the resolution or the lowest Omega0",
                Num(lobes.resolution),
                Num(lo),
                Num(candidates),
                Num(bound),
                Num(settings::MAX_LOBE_POINTS)
            )));
        }
        Ok(LobesPlan { study, lobes })
    }

    /// The plan of `drillsweep orbits`: needs `[orbits]`, and sweeps no other parameter
    /// than W0 and Omega0 (`Spec::one_parameter_set`).
    pub fn orbits(self) -> std::result::Result<OrbitsPlan, SpecError> {
        let Some(orbits) = self.orbits.clone() else {
            return Err(SpecError::whole(
                "no [orbits] table: `drillsweep orbits` needs one (see docs/spec.md)",
            ));
        };
        let study = self.one_parameter_set("orbits", OutputKind::Orbits)?;
        // The Hopf points of each Omega0 come from the lobes that can reach it.
        let lo = orbits.omega0.iter().copied().fold(f64::INFINITY, f64::min);
        let candidates = LobeModel::new(&study.base).candidate_lobes(lo);
        let bound = candidates * orbits.omega0.len() as f64;
        if !(bound <= settings::MAX_LOBE_POINTS) {
            return Err(SpecError::whole(&format!(
                "the lowest `orbits.omega0` = {} rad/s: up to {} lobes can hold its Hopf points, \
                 {} for the {} Omega0 values, more than the limit of {}: raise the lowest Omega0",
                Num(lo),
                Num(candidates),
                Num(bound),
                orbits.omega0.len(),
                Num(settings::MAX_LOBE_POINTS)
            )));
        }
        Ok(OrbitsPlan { study, orbits })
    }

    /// The study of `drillsweep lobes` or `orbits`, which compute the (Omega0, W0) plane
    /// of one parameter set over their own window: an axis of one value fixes its
    /// parameter (as `[model]` would); an axis of several values of any parameter but
    /// `w0` and `omega0` is refused by name, since its values would be ignored. The
    /// `w0`, `omega0` and `modes` axes are the grid of `drillsweep run` and are not used
    /// ([`Study::unused_axes`] lists them).
    fn one_parameter_set(
        &self,
        command: &str,
        kind: OutputKind,
    ) -> std::result::Result<Study, SpecError> {
        let mut study = self.study_for(kind);
        for a in &study.grid.axes {
            if matches!(a.name, "w0" | "omega0") {
                continue;
            }
            if a.values.len() > 1 {
                return Err(SpecError::whole(&format!(
                    "`axes.{}` has {} values, but `drillsweep {command}` computes the (Omega0, W0) \
                     plane of one parameter set: fix `{}` in [model] (or with --set {}=VALUE) \
                     and run once per value",
                    a.name,
                    a.values.len(),
                    a.name,
                    a.name
                )));
            }
            // One value: a fixed parameter, already checked by its rule.
            let _ = study.base.set(a.name, a.values[0]);
        }
        study.grid = crate::grid::Grid::new(study.grid.modes.clone(), Vec::new());
        Ok(study)
    }

    /// The plan of `drillsweep frontier`: needs `[simulation]`, `[frontier]` and a `w0`
    /// axis with at least 2 values.
    pub fn frontier(self) -> std::result::Result<FrontierPlan, SpecError> {
        let (Some(simulation), Some(tolerance)) = (self.simulation, self.frontier) else {
            return Err(SpecError::whole("`drillsweep frontier` needs a [simulation] table and a [frontier] table with `tolerance` (N)"));
        };
        let axes = &self.study.grid.axes;
        let w_axis = axes
            .iter()
            .position(|a| a.name == "w0")
            .filter(|&i| axes[i].values.len() >= 2)
            .ok_or_else(|| {
                SpecError::whole(
                    "`drillsweep frontier` needs a `w0` axis with at least 2 values in [axes]",
                )
            })?;
        // The frontier separates the first events: every run stops at its first stick,
        // whatever `until` says (the outcome is the same either way, at a fraction of
        // the cost).
        let mut simulation = simulation;
        simulation.options.until = drillsweep_model::simulate::Until::FirstStick;
        Ok(FrontierPlan {
            study: self.study_for(OutputKind::Frontier),
            simulation,
            tolerance,
            w_axis,
        })
    }
}
