//! The grid of a sweep: the Cartesian product of its axes, in a fixed order.
//!
//! Order (this is what `point_id` counts): `modes` is the slowest axis, then the
//! parameter axes in the canonical order of [`Params::NAMES`] (`ka, mass, kt, inertia,
//! a, l, eps, sigma, mu, zeta, xi, kappa, blades, gamma, w0, omega0`); the last axis
//! varies fastest. A spec's `w0` x `omega0` map therefore reshapes row-major into
//! `[modes][w0][omega0]`.

use drillsweep_model::Params;

/// One swept parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The parameter's name (one of [`Params::NAMES`]).
    pub name: &'static str,
    /// Its values (SI).
    pub values: Vec<f64>,
}

/// The grid: N values and parameter axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The values of N, slowest axis.
    pub modes: Vec<usize>,
    /// Parameter axes in canonical order.
    pub axes: Vec<Axis>,
}

/// One point of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    /// Position in the grid order.
    pub id: u64,
    /// Number of Galerkin modes.
    pub modes: usize,
    /// The parameters, not yet validated.
    pub params: Params,
}

/// `steps` values from `from` to `to` inclusive, linear or geometric. The end points
/// are exact.
pub fn range(from: f64, to: f64, steps: usize, log: bool) -> Vec<f64> {
    if steps == 1 {
        return vec![from];
    }
    let last = (steps - 1) as f64;
    (0..steps)
        .map(|i| {
            if i == 0 {
                from
            } else if i == steps - 1 {
                to
            } else if log {
                (from.ln() + (to.ln() - from.ln()) * i as f64 / last).exp()
            } else {
                from + (to - from) * i as f64 / last
            }
        })
        .collect()
}

impl Grid {
    /// A grid from N values and parameter axes (already in canonical order).
    pub fn new(modes: Vec<usize>, axes: Vec<Axis>) -> Self {
        Grid { modes, axes }
    }

    /// Number of points (saturating at `u64::MAX`).
    pub fn len(&self) -> u64 {
        self.axes.iter().fold(self.modes.len() as u64, |acc, a| {
            acc.saturating_mul(a.values.len() as u64)
        })
    }

    /// Whether the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point `id` (< `len()`), with `base` for every parameter that is not an axis.
    pub fn point(&self, id: u64, base: &Params) -> GridPoint {
        let mut p = *base;
        let mut rest = id;
        for a in self.axes.iter().rev() {
            let n = a.values.len() as u64;
            let v = a.values[(rest % n) as usize];
            rest /= n;
            // Names come from Params::NAMES, so setting cannot fail.
            let _ = p.set(a.name, v);
        }
        GridPoint {
            id,
            modes: self.modes[(rest % self.modes.len() as u64) as usize],
            params: p,
        }
    }

    /// The names of the swept parameters, in the canonical order (`modes` not included).
    pub fn axis_names(&self) -> Vec<&'static str> {
        self.axes.iter().map(|a| a.name).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_ids_follow_the_documented_order() {
        let g = Grid::new(
            vec![8, 16],
            vec![
                Axis {
                    name: "w0",
                    values: vec![1e4, 2e4, 3e4],
                },
                Axis {
                    name: "omega0",
                    values: vec![1.0, 2.0],
                },
            ],
        );
        assert_eq!(g.len(), 12);
        let b = Params::default();
        let p = g.point(0, &b);
        assert_eq!((p.modes, p.params.w0, p.params.omega0), (8, 1e4, 1.0));
        let p = g.point(1, &b);
        assert_eq!((p.modes, p.params.w0, p.params.omega0), (8, 1e4, 2.0));
        let p = g.point(2, &b);
        assert_eq!((p.modes, p.params.w0, p.params.omega0), (8, 2e4, 1.0));
        let p = g.point(11, &b);
        assert_eq!((p.modes, p.params.w0, p.params.omega0), (16, 3e4, 2.0));
        assert_eq!(p.params.xi, b.xi);
    }

    #[test]
    fn ranges_hit_their_end_points() {
        assert_eq!(range(1.0, 40.0, 79, false)[78], 40.0);
        let r = range(1.0, 100.0, 3, true);
        assert_eq!(r[0], 1.0);
        assert!((r[1] - 10.0).abs() < 1e-12);
        assert_eq!(r[2], 100.0);
        assert_eq!(range(5.0, 5.0, 1, false), vec![5.0]);
    }
}
