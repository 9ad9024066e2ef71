//! Detection and location of switching-function zero crossings on dense output.
//!
//! The integrator hands [`EventLocator::scan`] a closure that evaluates all
//! switching functions anywhere inside the last accepted step (through the
//! dense output, so no extra right-hand-side calls are needed).
//!
//! # Sign convention
//! A value `g >= 0` counts as the non-negative side, `g < 0` as negative. A
//! function that only touches zero from above therefore never "crosses", which
//! is what makes grazing contacts such as `g = (t-1)^2` silent (unless rounding
//! pushes a sample taken within ~sqrt(eps) of the touch point below zero; then
//! one event fires and the disarm rule keeps it from repeating).
//!
//! # Sampling
//! Besides the two step ends, `probes` equally spaced interior points are
//! sampled so that a function that dips through zero and comes back inside one
//! step is still seen. The cost is `probes` dense-output and switching
//! evaluations per step, which is cheap next to the six rhs calls of a step.
//!
//! # Disarm rule
//! After event `i` fires at `t*`, the restart state sits within rounding of
//! `g_i = 0` (on either side, and `on_event` may have reversed the motion), so
//! its sign says nothing. Function `i` is therefore *disarmed*: it can fire no
//! event until a sample with `|g_i| > noise_i` is seen, where
//! `noise_i = 8 * max(|g_i(t*, y*)|, eps * |g_i(s)|)`, `y*` is the state after
//! `on_event` and `s` the last sample before the crossing. At that sample the observed sign is adopted silently as the new
//! reference, so a bounce back through zero caused by `on_event` is not
//! reported as a second event. So that a short excursion (a low bounce) is not
//! skipped, every step that starts with a disarmed function gets an extra sample
//! at `ta + max(16 * tol, 1e-6 * h)`. Functions that did not fire keep their
//! normal reference sign, taken at the restart state.

/// Cap on root-finder iterations; Illinois normally needs fewer than 20.
const MAX_ITER: usize = 200;

/// A sign change of one switching function, located inside a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Index of the switching function.
    pub index: usize,
    /// +1 for negative to non-negative, -1 for non-negative to negative.
    pub direction: i8,
    /// Located time (s), on the post-crossing side of the root and within the
    /// event tolerance of it, so the truncated state has already crossed.
    pub t: f64,
}

/// Work buffers and arming state for event detection; sized once in [`EventLocator::new`].
#[derive(Debug, Clone)]
pub struct EventLocator {
    g_prev: Vec<f64>,
    g_cur: Vec<f64>,
    g_tmp: Vec<f64>,
    /// NaN while armed, otherwise the |g| level that must be exceeded to re-arm.
    noise: Vec<f64>,
    filter: Vec<i8>,
    hits: Vec<Crossing>,
}

fn nonneg(g: f64) -> bool {
    g >= 0.0
}

impl EventLocator {
    /// Locator for `n` switching functions, all armed and reporting both directions.
    pub fn new(n: usize) -> Self {
        EventLocator {
            g_prev: vec![0.0; n],
            g_cur: vec![0.0; n],
            g_tmp: vec![0.0; n],
            noise: vec![f64::NAN; n],
            filter: vec![0; n],
            hits: Vec::with_capacity(n),
        }
    }

    /// Number of switching functions.
    pub fn len(&self) -> usize {
        self.g_prev.len()
    }

    /// True when there are no switching functions.
    pub fn is_empty(&self) -> bool {
        self.g_prev.is_empty()
    }

    /// Only report crossings of function `i` in direction `dir` (+1 / -1); 0 reports both.
    /// Crossings in the other direction still update the reference sign silently.
    pub fn set_direction(&mut self, i: usize, dir: i8) {
        self.filter[i] = dir;
    }

    /// Begin a run: `eval` writes g at the initial state; every function is armed.
    pub fn start(&mut self, eval: impl FnOnce(&mut [f64])) {
        eval(&mut self.g_prev);
        self.noise.fill(f64::NAN);
    }

    /// Restart after the first `n_fired` hits of the last [`scan`](Self::scan) fired:
    /// `eval` writes g at the (possibly modified) restart state. Fired functions are
    /// disarmed per the module-level rule; already disarmed ones stay disarmed.
    pub fn restart(&mut self, eval: impl FnOnce(&mut [f64]), n_fired: usize) {
        eval(&mut self.g_cur);
        for hit in &self.hits[..n_fired] {
            let i = hit.index;
            self.noise[i] = 8.0 * self.g_cur[i].abs().max(f64::EPSILON * self.g_prev[i].abs());
        }
        std::mem::swap(&mut self.g_prev, &mut self.g_cur);
    }

    /// The `k`-th hit of the last scan (sorted by time).
    pub fn hit(&self, k: usize) -> Crossing {
        self.hits[k]
    }

    /// True when the interior probes of the coming scan provably cannot change its
    /// result, given bounds `g_lo[i] <= g_i <= g_hi[i]` on every value the scan's `eval`
    /// can return inside the step: every function is armed, and each interval lies on
    /// the side of the current reference sign (`g_lo >= 0` for a non-negative
    /// reference, `g_hi < 0` for a negative one; NaN bounds fail both tests).
    ///
    /// Proof that `scan` with 0 probes then equals `scan` with any number: with all
    /// functions armed there is no early sample, so both sample sets end at `tb`. A
    /// sample produces a hit only if some `nonneg(g_cur[i]) != nonneg(g_prev[i])`; by
    /// the bounds, every sample (interior or end) has the reference sign, and since no
    /// hit occurs the reference stays at that sign, so no sample hits in either scan.
    /// Re-arming is a no-op (every `noise` is NaN). Both scans return 0 and leave
    /// `g_prev = g(tb)` from the same `eval(tb)`.
    pub fn provably_quiet(&self, g_lo: &[f64], g_hi: &[f64]) -> bool {
        (0..self.len()).all(|i| {
            self.noise[i].is_nan()
                && if nonneg(self.g_prev[i]) {
                    g_lo[i] >= 0.0
                } else {
                    g_hi[i] < 0.0
                }
        })
    }

    /// Scan the accepted step [`ta`, `tb`] (s). `eval(t, g)` must write all switching
    /// functions at time `t` in the step. Returns how many functions cross at the
    /// earliest crossing time (within `tol` s of it); they are available via
    /// [`hit`](Self::hit). With no crossing, returns 0 and the reference becomes g(`tb`).
    pub fn scan(
        &mut self,
        ta: f64,
        tb: f64,
        probes: usize,
        tol: f64,
        eval: &mut dyn FnMut(f64, &mut [f64]),
    ) -> usize {
        self.hits.clear();
        let h = tb - ta;
        let parts = (probes + 1) as f64;
        let early = ta + (16.0 * tol).max(1e-6 * h);
        let use_early = self.noise.iter().any(|x| !x.is_nan()) && early < ta + h / parts;
        let n_samples = probes + 1 + usize::from(use_early);
        let mut s_prev = ta;
        for j in 0..n_samples {
            let m = j + 1 - usize::from(use_early);
            let ts = if use_early && j == 0 {
                early
            } else if m == probes + 1 {
                tb
            } else {
                ta + h * (m as f64 / parts)
            };
            eval(ts, &mut self.g_cur);
            for i in 0..self.len() {
                if !self.noise[i].is_nan() {
                    continue;
                }
                let (gp, gc) = (self.g_prev[i], self.g_cur[i]);
                if nonneg(gp) == nonneg(gc) {
                    continue;
                }
                let direction = if nonneg(gc) { 1 } else { -1 };
                if self.filter[i] != 0 && self.filter[i] != direction {
                    continue;
                }
                let g_tmp = &mut self.g_tmp;
                let f = |t: f64| {
                    eval(t, g_tmp);
                    g_tmp[i]
                };
                let t = illinois(f, s_prev, gp, ts, gc, tol);
                self.hits.push(Crossing {
                    index: i,
                    direction,
                    t,
                });
            }
            if !self.hits.is_empty() {
                self.hits.sort_unstable_by(|a, b| a.t.total_cmp(&b.t));
                let t_first = self.hits[0].t;
                return self
                    .hits
                    .iter()
                    .take_while(|c| c.t - t_first <= tol)
                    .count();
            }
            // Re-arming is committed only when no crossing truncates the step before ts.
            for i in 0..self.len() {
                if self.g_cur[i].abs() > self.noise[i] {
                    self.noise[i] = f64::NAN;
                }
            }
            std::mem::swap(&mut self.g_prev, &mut self.g_cur);
            s_prev = ts;
        }
        0
    }
}

/// Illinois (modified regula falsi) root of `f` between `a` and `b` (s), whose values
/// `fa`, `fb` lie on opposite sides of zero. Returns a point on `b`'s side within
/// `tol` (s) of the sign change; stops early when the bracket reaches f64 resolution.
pub fn illinois(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
) -> f64 {
    let side_a = nonneg(fa);
    let mut kept = 0i8; // which end survived the previous iteration: -1 a, +1 b
    let mut width_before = f64::INFINITY;
    for it in 0..MAX_ITER {
        let width = (b - a).abs();
        if width <= tol {
            break;
        }
        let mid = 0.5 * (a + b);
        if mid == a || mid == b {
            break;
        }
        let mut c = b - fb * (b - a) / (fb - fa);
        // Bisect when the secant leaves the bracket or when two iterations failed
        // to halve the bracket, so convergence never degrades below bisection.
        if !(c > a.min(b) && c < a.max(b)) || (it % 2 == 0 && width > 0.5 * width_before) {
            c = mid;
        }
        if it % 2 == 0 {
            width_before = width;
        }
        let fc = f(c);
        if nonneg(fc) == side_a {
            a = c;
            fa = fc;
            if kept == 1 {
                fb *= 0.5;
            }
            kept = 1;
        } else {
            b = c;
            fb = fc;
            if kept == -1 {
                fa *= 0.5;
            }
            kept = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illinois_finds_root_to_tolerance() {
        let mut calls = 0;
        let f = |t: f64| {
            calls += 1;
            t.cos()
        };
        let r = illinois(f, 1.0, 1f64.cos(), 2.0, 2f64.cos(), 1e-12);
        assert!((r - std::f64::consts::FRAC_PI_2).abs() <= 1e-12);
        assert!(
            r >= std::f64::consts::FRAC_PI_2 - 1e-15,
            "must be on b's side"
        );
        assert!(calls < 40, "calls = {calls}");
    }

    #[test]
    fn probes_catch_double_crossing_and_earliest_wins() {
        let mut loc = EventLocator::new(2);
        // g0 dips below zero on (0.4, 0.6); g1 crosses at 0.7. Both ends positive for g0.
        let mut eval = |t: f64, g: &mut [f64]| {
            g[0] = (t - 0.5) * (t - 0.5) - 0.01;
            g[1] = 0.7 - t;
        };
        loc.start(|g| eval(0.0, g));
        let n = loc.scan(0.0, 1.0, 3, 1e-12, &mut eval);
        assert_eq!(n, 1);
        let c = loc.hit(0);
        assert_eq!((c.index, c.direction), (0, -1));
        assert!((c.t - 0.4).abs() <= 1e-12);
    }

    #[test]
    fn provably_quiet_needs_the_reference_side_and_armed_functions() {
        let mut loc = EventLocator::new(2);
        let mut eval = |t: f64, g: &mut [f64]| {
            g[0] = 1.0 - t; // reference +1, reaches 0 at t = 1
            g[1] = t - 5.0; // reference -5
        };
        loc.start(|g| eval(0.0, g));
        assert!(loc.provably_quiet(&[0.0, -6.0], &[2.0, -1e-300]));
        assert!(!loc.provably_quiet(&[-1e-300, -6.0], &[2.0, -1.0]));
        assert!(!loc.provably_quiet(&[0.5, -6.0], &[2.0, 0.0]));
        assert!(!loc.provably_quiet(&[f64::NAN, -6.0], &[2.0, -1.0]));
        // A quiet step scanned with 0 probes leaves the same reference as with 3.
        let mut other = loc.clone();
        assert_eq!(loc.scan(0.0, 0.5, 0, 1e-12, &mut eval), 0);
        assert_eq!(other.scan(0.0, 0.5, 3, 1e-12, &mut eval), 0);
        assert_eq!(loc.g_prev, other.g_prev);
        // After a fired event the function is disarmed: never quiet until re-armed.
        assert_eq!(loc.scan(0.5, 2.0, 3, 1e-12, &mut eval), 1);
        loc.restart(|g| eval(1.0, g), 1);
        assert!(!loc.provably_quiet(&[-2.0, -6.0], &[-1.0, -1.0]));
    }

    #[test]
    fn fired_function_is_disarmed_at_restart() {
        let mut loc = EventLocator::new(1);
        let mut eval = |t: f64, g: &mut [f64]| g[0] = t - 0.3;
        loc.start(|g| eval(0.0, g));
        assert_eq!(loc.scan(0.0, 1.0, 3, 1e-12, &mut eval), 1);
        let t_star = loc.hit(0).t;
        // Restart with a state sitting a hair on the pre-crossing side: no re-fire.
        let mut bounce = |t: f64, g: &mut [f64]| g[0] = -1e-17 + (t - t_star).abs();
        loc.restart(|g| g[0] = -1e-17, 1);
        assert_eq!(loc.scan(t_star, t_star + 1.0, 3, 1e-12, &mut bounce), 0);
        // Re-armed afterwards: a genuine later crossing is reported.
        let mut fall = |t: f64, g: &mut [f64]| g[0] = 2.0 - t;
        assert_eq!(loc.scan(t_star + 1.0, 3.0, 3, 1e-12, &mut fall), 1);
    }
}
