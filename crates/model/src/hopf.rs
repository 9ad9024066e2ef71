//! The Hopf points of the exact equation along any one parameter: the values of `p` in a
//! window where a root of `det Delta(l; p)` crosses the imaginary axis, the other
//! parameters fixed. This is what a branch continued in `p` starts from
//! ([`crate::orbit::continue_along`]); in the (Omega0, W0) plane [`crate::lobes`] has the
//! closed form instead.
//!
//! # How the crossings are found
//! The window is sampled at `scan` equally spaced values. At each sample the roots right
//! of the imaginary axis are located and certified by the exact count
//! ([`crate::locate::exact_roots`]): every unstable root is known there. Each unstable
//! root with `Im > 0` at one end of an interval is followed to the other end by Newton
//! on `det Delta` (within a quarter of the chain spacing `n Omega0`); where it arrives
//! stable, it crossed in between. The crossing is then solved exactly: Newton on the
//! two real equations `det Delta(i omega; p) = 0` in `(omega, p)`, with `d det / dp` by
//! a central difference (it affects the rate of convergence only; the residual is the
//! exact determinant). An interval whose certified counts differ by more than the
//! crossings found is halved (up to [`MAX_HALVINGS`] times), so a count change is never
//! silently dropped; a root that leaves and comes back between two samples is not seen
//! (the counts agree), which is the scan's resolution. Values where the parameters break
//! their rules, or where the blade-passing delay spans more periods of the fastest
//! mechanical mode than the exact count is known to certify
//! ([`crate::params::CERTIFIED_DELAY`]; its work grows with the roots it must enclose,
//! about a second a value at 1e4 periods), are skipped and counted
//! ([`AlongStats::skipped`]).

use crate::boundary::Direction;
use crate::charmat::{CharMatrix, C64};
use crate::count::{count_right_of, CountStats};
use crate::locate::{exact_roots, ExactStats, Locator};
use crate::parameter::Parameter;
use crate::params::{Params, CERTIFIED_DELAY};
use crate::stability::RootKind;

/// The exact quantities of one Hopf point: the crossing root's kind (from its null
/// vector), the direction it crosses in as the parameter grows (`Re dl/dp` by the
/// implicit function theorem on `det Delta`), the relative residual of
/// `det Delta(i omega)`, and whether every other root is stable (the count right of
/// `tolerance` is 0; `None` if the count failed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfFacts {
    /// Axial or torsional.
    pub kind: RootKind,
    /// As the parameter grows.
    pub direction: Direction,
    /// `|det Delta(i omega)|` relative to its terms.
    pub residual: f64,
    /// No root right of the tolerance: the point is on the stability boundary.
    pub on_boundary: Option<bool>,
}

/// [`HopfFacts`] of the crossing at `i omega` (rad/s) of `cm`, where the root moves by
/// `dl` (1/s per unit of the parameter); the count's work is added to `stats`.
pub fn facts(
    cm: &CharMatrix,
    omega: f64,
    dl: C64,
    tolerance: f64,
    stats: &mut CountStats,
) -> HopfFacts {
    let l = C64::new(0.0, omega);
    let (ax, tor) = cm.null_energies(l);
    HopfFacts {
        kind: if ax >= tor {
            RootKind::Axial
        } else {
            RootKind::Torsional
        },
        direction: if dl.re > 0.0 {
            Direction::Destabilising
        } else {
            Direction::Stabilising
        },
        residual: cm.relative_residual(l),
        on_boundary: count_right_of(cm, tolerance, stats)
            .ok()
            .map(|c| c.roots == 0),
    }
}

/// One Hopf point along a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfAlong {
    /// The parameter's value there (its unit).
    pub value: f64,
    /// The crossing frequency (rad/s).
    pub omega: f64,
    /// Kind, direction (as the parameter grows), residual, on the boundary.
    pub facts: HopfFacts,
    /// Newton iterations of the exact solve.
    pub iterations: u32,
}

/// Settings of a search along a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlongOptions {
    /// Equally spaced samples of the window (>= 2).
    pub scan: usize,
    /// Real-part tolerance of `on_boundary` (1/s).
    pub tolerance: f64,
    /// A crossing is kept when the relative residual of `det Delta` is below this.
    pub residual_tol: f64,
}

impl Default for AlongOptions {
    fn default() -> Self {
        AlongOptions {
            scan: 200,
            tolerance: 1e-9,
            residual_tol: 1e-11,
        }
    }
}

/// Halvings of an interval whose counts are not explained by the crossings found.
pub const MAX_HALVINGS: u32 = 12;

/// The work of a search.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AlongStats {
    /// Values at which the roots were located and certified.
    pub samples: u32,
    /// Samples skipped: the parameters not valid there, the delay outside
    /// [`CERTIFIED_DELAY`], or the count not certified.
    pub skipped: u32,
    /// The exact machinery's work.
    pub exact: ExactStats,
}

impl AlongStats {
    /// Adds the work of `o`.
    pub fn add(&mut self, o: &AlongStats) {
        self.samples += o.samples;
        self.skipped += o.skipped;
        let (a, b) = (&mut self.exact, &o.exact);
        a.count.add(b.count);
        a.newton_runs += b.newton_runs;
        a.newton_steps += b.newton_steps;
        a.boxes += b.boxes;
    }
}

/// The roots at one value: `None` when the parameters are not valid there or the
/// count could not be certified.
struct Sample {
    value: f64,
    /// The chain spacing `n Omega0` there (rad/s).
    spacing: f64,
    cm: CharMatrix,
    n_unstable: usize,
    /// Unstable roots with `Im > 0`.
    unstable: Vec<C64>,
}

struct Search<'a> {
    base: &'a Params,
    param: Parameter,
    window: (f64, f64),
    opts: &'a AlongOptions,
    loc: Locator,
    stats: AlongStats,
    found: Vec<HopfAlong>,
}

impl Search<'_> {
    fn params(&self, v: f64) -> Option<Params> {
        let p = self.param.set(self.base, v);
        let (lo, hi) = CERTIFIED_DELAY;
        (p.validate().is_ok() && (lo..=hi).contains(&p.delay_periods())).then_some(p)
    }

    fn charmat(&self, v: f64) -> Option<CharMatrix> {
        self.params(v)
            .map(|p| CharMatrix::from_params(&p, &p.derived()))
    }

    fn sample(&mut self, v: f64) -> Option<Sample> {
        let s = self.certified_sample(v);
        if s.is_none() {
            self.stats.skipped += 1;
        }
        s
    }

    fn certified_sample(&mut self, v: f64) -> Option<Sample> {
        let p = self.params(v)?;
        let cm = CharMatrix::from_params(&p, &p.derived());
        self.stats.samples += 1;
        let cert = exact_roots(&cm, 0.0, &mut self.loc, &mut self.stats.exact);
        cert.certified.ok()?;
        let unstable = self
            .loc
            .roots()
            .iter()
            .filter(|r| r.root.re > 0.0 && r.root.im > 0.0)
            .map(|r| r.root)
            .collect();
        Some(Sample {
            value: v,
            spacing: (p.blades * p.omega0).max(1.0),
            cm,
            n_unstable: cert.n_unstable?,
            unstable,
        })
    }

    /// The crossings between `a` and `b` found by following each unstable root to the
    /// other end; returns how many were found.
    fn follow(&mut self, a: &Sample, b: &Sample) -> usize {
        let spacing = a.spacing.min(b.spacing);
        let mut n = 0;
        for (from, to) in [(a, b), (b, a)] {
            for &r in &from.unstable {
                let end = to.cm.newton(r, 1e-14, 60, 0.25 * spacing);
                if !(end.converged && end.root.re <= 0.0 && end.root.im > 0.0) {
                    continue;
                }
                let t = r.re / (r.re - end.root.re);
                let guess = (
                    from.value + t * (to.value - from.value),
                    r.im + t * (end.root.im - r.im),
                );
                if self.refine(guess) {
                    n += 1;
                }
            }
        }
        n
    }

    /// Newton on `det Delta(i omega; p) = 0` from `(p, omega)`; a converged crossing
    /// with a small residual is kept (once). Returns whether one was kept.
    fn refine(&mut self, (mut v, mut om): (f64, f64)) -> bool {
        for it in 1..=60 {
            let Some(cm) = self.charmat(v) else {
                return false;
            };
            let l = C64::new(0.0, om);
            let (f, df) = cm.det_and_derivative(l);
            let f_om = df * C64::new(0.0, 1.0);
            let Some(f_v) = self.det_derivative(v, l) else {
                return false;
            };
            let det = f_om.re * f_v.im - f_v.re * f_om.im;
            if det == 0.0 || !det.is_finite() {
                return false;
            }
            let d_om = -(f.re * f_v.im - f_v.re * f.im) / det;
            let d_v = -(f_om.re * f.im - f.re * f_om.im) / det;
            om += d_om;
            v += d_v;
            if !(om > 0.0 && v.is_finite() && om.is_finite()) {
                return false;
            }
            if d_om.abs() <= 1e-14 * om.max(1.0) && d_v.abs() <= 1e-14 * v.abs() {
                return self.keep(v, om, it);
            }
        }
        false
    }

    /// `d det Delta(l) / dp` at `v` by a central difference.
    fn det_derivative(&self, v: f64, l: C64) -> Option<C64> {
        let h = 1e-6 * v.abs();
        let (plus, minus) = (self.charmat(v + h)?, self.charmat(v - h)?);
        Some((plus.det(l) - minus.det(l)) / (2.0 * h))
    }

    fn keep(&mut self, v: f64, om: f64, iterations: u32) -> bool {
        let (lo, hi) = self.window;
        if !(lo..=hi).contains(&v) {
            return false;
        }
        let Some(cm) = self.charmat(v) else {
            return false;
        };
        let l = C64::new(0.0, om);
        if cm.relative_residual(l) > self.opts.residual_tol {
            return false;
        }
        let dup = self
            .found
            .iter()
            .any(|h| (h.value - v).abs() <= 1e-9 * v.abs() && (h.omega - om).abs() <= 1e-9 * om);
        if dup {
            return true;
        }
        let Some(f_v) = self.det_derivative(v, l) else {
            return false;
        };
        let dl = -f_v / cm.det_and_derivative(l).1;
        let facts = facts(
            &cm,
            om,
            dl,
            self.opts.tolerance,
            &mut self.stats.exact.count,
        );
        self.found.push(HopfAlong {
            value: v,
            omega: om,
            facts,
            iterations,
        });
        true
    }

    /// The crossings in `[a, b]`: followed, and halved while the counts are not
    /// explained.
    fn interval(&mut self, a: &Sample, b: &Sample, depth: u32) {
        let found = self.follow(a, b);
        let change = a.n_unstable.abs_diff(b.n_unstable);
        if found * 2 >= change || depth >= MAX_HALVINGS {
            return;
        }
        if let Some(mid) = self.sample(0.5 * (a.value + b.value)) {
            self.interval(a, &mid, depth + 1);
            self.interval(&mid, b, depth + 1);
        }
    }
}

/// Every Hopf point of `det Delta` for `param` in `window` (its unit, `0 < lo < hi`),
/// the other parameters those of `base` (module docs), sorted by value, with the work
/// done. Values where the parameters are not valid are skipped.
pub fn hopf_points_along(
    base: &Params,
    param: Parameter,
    window: (f64, f64),
    opts: &AlongOptions,
) -> (Vec<HopfAlong>, AlongStats) {
    let mut s = Search {
        base,
        param,
        window,
        opts,
        loc: Locator::new(),
        stats: AlongStats::default(),
        found: Vec::new(),
    };
    let (lo, hi) = window;
    let n = opts.scan.max(2);
    let mut prev: Option<Sample> = None;
    for k in 0..n {
        let v = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let Some(cur) = s.sample(v) else {
            prev = None;
            continue;
        };
        if let Some(p) = &prev {
            s.interval(p, &cur, 0);
        }
        prev = Some(cur);
    }
    let mut found = s.found;
    found.sort_by(|x, y| {
        x.value
            .total_cmp(&y.value)
            .then(x.omega.total_cmp(&y.omega))
    });
    (found, s.stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lobes::LobeModel;

    /// Along W0, the search finds the closed form's Hopf points: the same values to
    /// 1e-10 relative (two independent methods: sampling and Newton against the
    /// closed-form lobes).
    #[test]
    fn along_w0_the_crossings_are_the_closed_forms() {
        let base = Params {
            omega0: 12.0,
            ..Params::default()
        };
        let (found, stats) = hopf_points_along(
            &base,
            Parameter::W0,
            (20e3, 120e3),
            &AlongOptions::default(),
        );
        let model = LobeModel::new(&base);
        let win = crate::lobes::LobeWindow {
            omega0: (12.0, 12.0),
            w0: (20e3, 120e3),
            resolution: 1e-3,
        };
        let exact: Vec<(f64, f64)> = model
            .trace(&win, &[12.0])
            .iter()
            .flat_map(|l| l.samples.iter())
            .map(|s| (s.w0, s.omega))
            .collect();
        assert!(!exact.is_empty() && stats.samples >= 200);
        assert_eq!(found.len(), exact.len(), "{found:?} vs {exact:?}");
        for h in &found {
            let near = exact.iter().any(|(w0, om)| {
                (w0 - h.value).abs() <= 1e-10 * w0 && (om - h.omega).abs() <= 1e-9 * om
            });
            assert!(near, "{h:?} not in {exact:?}");
            assert!(h.facts.residual <= 1e-11);
        }
    }

    /// A window that reaches far past the delays the count is known to certify (kt up
    /// to 9.2e18 N m/rad: the torsional mode 1e4 times faster than the delay) is not
    /// searched there: those samples are skipped and counted, at no cost.
    #[test]
    fn samples_beyond_the_certified_delay_are_skipped_and_counted() {
        let base = Params {
            omega0: 12.0,
            w0: 50e3,
            ..Params::default()
        };
        let kt = Parameter::named("kt").unwrap();
        let (found, stats) =
            hopf_points_along(&base, kt, (300.0, 9.2e18), &AlongOptions::default());
        assert!(found.is_empty(), "{found:?}");
        assert_eq!((stats.samples, stats.skipped), (1, 199), "{stats:?}");
        assert!(stats.exact.count.evaluations > 0);
    }
}
