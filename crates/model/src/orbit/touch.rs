//! Grazing and stick touch along a branch: their location, and the way a branch goes on
//! through them as orbits of the switched system (docs/model.md section 8).

use super::branch::{normalise, Fail, Point, Problem, Section};
use super::shoot::PhaseLog;
use super::walk::side;
use super::{BranchEnd, Orbit, OrbitStats, Special};
use crate::system::Phase;
use faer::linalg::solvers::Solve;
use faer::Col;

impl Problem<'_> {
    /// Past the touch `t` found on the smooth branch: pushes its row (and a fold row at
    /// it when the branch turns back there in W0), and returns the first orbit through
    /// the switches. On a failure the touch row is pushed all the same.
    pub(super) fn pass_touch(
        &self,
        t: Point,
        ds: f64,
        rows: &mut Vec<Orbit>,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        let touch = t.row.clone();
        let p_in = t.tangent[self.d + 1];
        let p = self.leave_touch(t, ds, stats);
        let turned = p
            .as_ref()
            .is_ok_and(|p| (p.row.value - touch.value) * p_in < 0.0);
        let fold = turned.then(|| Orbit {
            special: Special::Fold,
            newton_iterations: 0,
            steps: 0,
            ..touch.clone()
        });
        rows.push(touch);
        rows.extend(fold);
        p
    }

    /// The first orbit through the switches past the touch `t` (located on the smooth
    /// branch). The flows go through the switches from here. The new segment changes
    /// the monodromy at once (a stick collapses the bit-speed direction), so the
    /// branch's tangent at `t` is the one of the Jacobian on the far side, taken at the
    /// smooth predictor just past `t` (whose flow enters the new segment). A step of
    /// `ds` at most is taken along it, in the direction that enters the new segment:
    /// ahead for a branch that crosses the touch, back for one that turns there (a
    /// nonsmooth fold, where the hyperplane ahead meets no orbit).
    pub(super) fn leave_touch(
        &self,
        t: Point,
        ds: f64,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        self.switched.set(true);
        let special = t.row.special;
        if special == Special::Grazing {
            return self.leave_grazing(&t, stats);
        }
        let entered = |log: &PhaseLog| {
            let want = match special {
                Special::Grazing => Phase::Interrupted,
                _ => Phase::Stick,
            };
            log.entries.iter().any(|e| e.1 == want)
        };
        let sec = self.section(&t.z)?;
        let mut far = None;
        for h in [1e-4, 1e-3, 1e-2] {
            let probe: Vec<f64> = t.z.iter().zip(&t.tangent).map(|(z, d)| z + h * d).collect();
            let (jac, _, log) = self.linearise(&probe, stats)?;
            if entered(&log) {
                far = Some(jac);
                break;
            }
        }
        let jac = far.ok_or(BranchEnd::StepTooSmall)?;
        let e = Col::from_fn(self.d + 2, |i| if i == self.d + 1 { 1.0 } else { 0.0 });
        let tan = self
            .bordered(&jac, &sec, &t.tangent)
            .partial_piv_lu()
            .solve(e);
        let mut tangent: Vec<f64> = (0..self.d + 2).map(|i| tan[i]).collect();
        if !tangent.iter().all(|x| x.is_finite()) {
            return Err(BranchEnd::LinearAlgebraFailed);
        }
        normalise(&mut tangent);
        let mut base = Point {
            jac,
            tangent,
            curvature: None,
            ..t
        };
        let in_new = |p: &Point| match special {
            Special::Grazing => p.row.interrupted_fraction > 0.0,
            _ => p.row.stick_fraction > 0.0,
        };
        let mut h = ds.min(self.opts.step);
        let mut last = BranchEnd::StepTooSmall;
        while h >= self.opts.min_step {
            for _ in 0..2 {
                match self.step_to(&base, h, &sec, Special::None, stats) {
                    Ok(mut p) if in_new(&p) => {
                        p.curvature = None;
                        return Ok(p);
                    }
                    Ok(_) => {}
                    Err(e) => last = e,
                }
                base.tangent.iter_mut().for_each(|x| *x = -*x);
                stats.refused_steps += 1;
            }
            h *= 0.25;
        }
        Err(last)
    }

    /// The end a located touch point stands for.
    pub(super) fn touch(&self, p: &Point) -> Option<BranchEnd> {
        let tol = 1e-9;
        if p.row.special == Special::Grazing
            || p.row.min_chip.abs() <= tol && p.row.min_chip <= p.row.min_speed
        {
            Some(BranchEnd::Grazing)
        } else if p.row.special == Special::StickTouch || p.row.min_speed.abs() <= tol {
            Some(BranchEnd::StickTouch)
        } else {
            None
        }
    }

    /// If the step from `k` to `new` (arclength `ds`) crosses grazing or stick touch
    /// (other than `skip`, the touch `k` is), the first of them, located. Through the
    /// switches the tests go on past zero: `min_chip` turns negative with bit-bounce,
    /// and the stick test is minus the stick fraction once the orbit sticks.
    pub(super) fn touch_between(
        &self,
        k: &Point,
        new: &Point,
        ds: f64,
        skip: Option<Special>,
        sec: &Section,
        stats: &mut OrbitStats,
    ) -> Result<Option<Point>, Fail> {
        let frac = |a: f64, b: f64| {
            if side(a) != side(b) {
                a / (a - b)
            } else {
                f64::INFINITY
            }
        };
        let chip = |p: &Point| p.row.min_chip;
        let (fc, fs) = match skip {
            Some(Special::Grazing) => (f64::INFINITY, frac(stick_test(k), stick_test(new))),
            Some(_) => (frac(chip(k), chip(new)), f64::INFINITY),
            None => (
                frac(chip(k), chip(new)),
                frac(stick_test(k), stick_test(new)),
            ),
        };
        if fc.is_infinite() && fs.is_infinite() {
            // No test changed sign, but a segment appeared or vanished elsewhere in the
            // period (a second stick, say): a touch of that segment.
            if skip.is_none() && self.switched.get() && k.row.phases != new.row.phases {
                return self
                    .locate_sequence_change(k, new, ds, sec, stats)
                    .map(Some);
            }
            return Ok(None);
        }
        let (special, test): (Special, &dyn Fn(&Point) -> f64) = if fc <= fs {
            (Special::Grazing, &chip)
        } else {
            (Special::StickTouch, &stick_test)
        };
        self.locate((k, new, ds), sec, test, 1e-10, special, stats)
            .map(Some)
    }
}

/// The stick test of a point: `min_speed` while the orbit does not stick, minus its
/// stick fraction once it does (continuous through 0 at the touch).
fn stick_test(p: &Point) -> f64 {
    if p.row.stick_fraction > 0.0 {
        -p.row.stick_fraction
    } else {
        p.row.min_speed
    }
}

/// Bisection steps at most when locating a change of the phase sequence.
const SEQUENCE_BISECTIONS: u32 = 40;

impl Problem<'_> {
    /// The touch between `k` and `new` (arclength `s_hi` along `k`'s tangent) where the
    /// phase sequence of the orbit changes with no test changing sign: bisection on the
    /// arclength to `1e-9 s_hi`, each trial one corrector solve. Returns the last orbit
    /// with `k`'s sequence, marked `stick_touch` if the number of stick segments changed
    /// and `grazing` otherwise.
    fn locate_sequence_change(
        &self,
        k: &Point,
        new: &Point,
        s_hi: f64,
        sec: &Section,
        stats: &mut OrbitStats,
    ) -> Result<Point, Fail> {
        let count =
            |p: &Point, phase: &str| p.row.phases.split(',').filter(|x| *x == phase).count();
        let special = if count(k, "stick") != count(new, "stick") {
            Special::StickTouch
        } else {
            Special::Grazing
        };
        let before = *stats;
        let (mut lo, mut hi) = ((0.0, k.z.clone()), (s_hi, new.z.clone()));
        let mut best: Option<Point> = None;
        for _ in 0..SEQUENCE_BISECTIONS {
            if hi.0 - lo.0 <= 1e-9 * s_hi {
                break;
            }
            let s = 0.5 * (lo.0 + hi.0);
            let start: Vec<f64> = lo.1.iter().zip(&hi.1).map(|(a, b)| 0.5 * (a + b)).collect();
            let z_pred: Vec<f64> = k.z.iter().zip(&k.tangent).map(|(z, t)| z + s * t).collect();
            stats.locate_solves += 1;
            let (z, r, it) = self.correct((&z_pred, &start), &k.tangent, &k.jac, sec, stats)?;
            let p = self.accept(z, (r, it), sec, &k.tangent, special, stats)?;
            if p.row.phases == k.row.phases {
                lo = (s, p.z.clone());
                best = Some(p);
            } else {
                hi = (s, p.z.clone());
            }
        }
        let mut p = best.ok_or(BranchEnd::StepTooSmall)?;
        p.row.charge(&before, stats);
        Ok(p)
    }
}
