//! The exact number of characteristic roots right of a vertical line, by the argument
//! principle on `det Delta` (docs/model.md section 4), with a certified step control.
//!
//! # The bound on |l|
//!
//! `det Delta(l) = p_x p_t + E (k_c p_t - k_q L p_x)` with `p_x = M l^2 + C_a l + K_a`,
//! `p_t = I l^2 + C_t l + K_t`, `E = 1 - exp(-l tau0)` and `L = d0 / 2 pi`
//! ([`CharMatrix::det_and_derivative`]). Where `p_x p_t != 0`,
//!
//! ```text
//! det Delta = p_x p_t (1 + E (k_c / p_x - k_q L / p_t)),
//! ```
//!
//! so a root needs `1 <= |E| (k_c / |p_x| + k_q L / |p_t|)`. For `Re l >= sigma`,
//! `|exp(-l tau0)| = exp(-Re l tau0) <= exp(-sigma tau0)`, so `|E| <= 1 + exp(-sigma
//! tau0)`. At `|l| = r`, `|p_x| >= M r^2 - C_a r - K_a =: d_x(r)` and `|p_t| >= I r^2 -
//! C_t r - K_t =: d_t(r)` (reverse triangle inequality); both are positive and
//! increasing beyond their larger roots, whatever lies closer to the axial or torsional
//! resonances. So with
//!
//! ```text
//! h(r) = (1 + exp(-sigma tau0)) (k_c / d_x(r) + k_q L / d_t(r)),
//! ```
//!
//! decreasing from `+inf` to 0 beyond `r0 = max(larger roots of d_x, d_t)`, every `r`
//! with `h(r) < 1` bounds the roots: no root has `Re l >= sigma` and `|l| >= r`
//! ([`CharMatrix::radius_bound`] finds one with `h(R) <= 1/2`; on the arc then
//! `|det Delta| >= |p_x p_t| / 2 > 0`).
//!
//! # The contour
//!
//! The roots with `Re l > sigma` are the roots inside `D = {Re l > sigma, |l| < R}`
//! (taking `R > |sigma|`). `det Delta` is real on the real axis (real coefficients), so
//! its roots come in conjugate pairs and the argument change along the lower half of
//! the boundary of `D` equals that along the upper half. The walk goes once along the
//! upper half: the arc `R e^{i phi}` from `phi = 0` to where it meets `Re l = sigma`,
//! then down the line `Re l = sigma` to the real axis. Both ends are real values of
//! `det Delta`, so the argument change `A` is a multiple of `pi`, and the number of
//! roots in `D` (with multiplicity, a real root counted once) is `A / pi`.
//!
//! # The step rule
//!
//! From a point `z1` of the path, with `f = det Delta`, a step of path length `h` is
//! taken only if
//!
//! ```text
//! |f(z1)| - s_f > h (|f'(z1)| + s_f') + h^2 B2 / 2,
//! ```
//!
//! where `s_f`, `s_f'` bound the rounding errors of the computed values
//! ([`crate::charmat::Eval`]: 64 machine epsilons times the magnitudes of the terms,
//! including the rounding of the phase `l tau0`) and `B2` bounds `|f''|` on the piece
//! ([`CharMatrix::second_derivative_bound`], term by term from the closed form with
//! `|l| <= r` and `|exp(-l tau0)| <= exp(-s tau0)`, `r` and `s` the largest modulus and
//! smallest real part on the piece). Since `|f(z) - f(z1)| <= h |f'(z1)| + h^2 B2 / 2`
//! for every `z` on the piece (Taylor with the bound of `f''` along the chord, which
//! stays in the same region), the image of the piece lies in the open disc about
//! `f(z1)` of radius `|f(z1)|`, which excludes 0: the image cannot wind around 0
//! between the samples, and its argument changes by less than `pi/2`, the principal
//! `arg(f(z2) / f(z1))`. The step taken is 0.9 times the largest `h` the rule allows
//! (so no evaluation is ever rejected), and at most 4 times the previous one. On the
//! arc the path length is the arc length; the chord bound holds as the chord is
//! shorter and lies in the disc.
//!
//! # Certification
//!
//! Every sample must be at least 4 slacks from 0 (`|f| > 4 s_f`), so its computed
//! argument is within `asin(1/4)` of the true one, and each computed increment stays
//! below `pi/2 + 0.51 < pi`: it is the true increment plus the difference of the two
//! end errors, with no multiple of `2 pi` between them. Summed along the walk these
//! errors telescope, so the computed total differs from the true `A` by the errors at
//! the two ends only, at most `2 asin(1/4) < pi/4`; rounding `A / pi` to the nearest
//! integer is then unambiguous. The total is accumulated without a transcendental
//! per step: the walk counts the times the image crosses the negative real axis (a
//! chord crosses it when the imaginary part changes sign and the cross product says
//! so) and adds the arguments of the two ends. When a sample is within 4 slacks of 0,
//! or the allowed step falls below 1e-13 of `|l|`, the contour passes within
//! round-off of a root (a root on the line `Re l = sigma` to the precision of `f64`):
//! the result is [`CountFailure::NearRoot`], a value, and callers report the point as
//! uncertified.
//!
//! The same rule counts roots in rectangles ([`count_in_box`]) for the locator, and
//! along the real axis ([`count_real`]), where a piece on which `f'` keeps its sign
//! (`|f'(x1)| - s_f' > h B2`) holds one simple root exactly when `f` changes sign over
//! it.
//!
//! # Cost
//!
//! The steps are about `|f| / |f'|`: a fraction of the distance to the nearest root,
//! and about `1 / tau0` along the line, where `exp(-l tau0)` turns once per `2 pi /
//! tau0`. A count takes 45-65 evaluations at the NW2013 speeds (Omega0 1-40 rad/s),
//! about `1.6 R tau0` for long delays (170 at Omega0 = 0.5 rad/s); each evaluation is
//! one complex exponential and a few dozen flops.

use crate::charmat::{CharMatrix, Eval, C64};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The margin of the radius bound: `h(R) <= Q` (see the module docs).
pub const RADIUS_MARGIN: f64 = 0.5;

/// Evaluations allowed for one count before it gives up (a count needs a few dozen at
/// the usual delays, a few thousand at tau0 ~ 60 s).
pub const MAX_EVALUATIONS: u64 = 2_000_000;

/// The work of one or more counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CountStats {
    /// Evaluations of `det Delta` and its derivative.
    pub evaluations: u64,
    /// Contours walked (half-plane counts, boxes and real segments).
    pub contours: u32,
}

impl CountStats {
    /// Adds another's work to this one.
    pub fn add(&mut self, o: CountStats) {
        self.evaluations += o.evaluations;
        self.contours += o.contours;
    }
}

/// Why a count has no certified result.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CountFailure {
    /// The contour passes within round-off of a root at `at` (1/s): the count is not
    /// decidable in `f64` on this contour.
    #[error("the contour passes within round-off of a root near {at}")]
    NearRoot {
        /// Where the walk stopped (1/s).
        at: C64,
    },
    /// More than [`MAX_EVALUATIONS`] evaluations.
    #[error("more than {evaluations} evaluations")]
    TooMuchWork {
        /// Evaluations spent.
        evaluations: u64,
    },
}

/// A certified count of the roots right of a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlaneCount {
    /// The line `Re l = sigma` (1/s).
    pub sigma: f64,
    /// The radius bound `R` (1/s): every root with `Re l > sigma` has `|l| < R`.
    pub radius: f64,
    /// Roots with `Re l > sigma`, conjugates counted separately, with multiplicity.
    pub roots: usize,
}

/// An axis-parallel rectangle `[re.0, re.1] x [im.0, im.1]` (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Real range (1/s).
    pub re: (f64, f64),
    /// Imaginary range (rad/s); `im.0 >= 0`.
    pub im: (f64, f64),
}

impl Rect {
    /// Whether `z` lies strictly inside (or, for a rectangle on the real axis, on its
    /// open bottom edge).
    pub fn contains(&self, z: C64) -> bool {
        let bottom = if self.im.0 == 0.0 {
            z.im >= 0.0
        } else {
            z.im > self.im.0
        };
        z.re > self.re.0 && z.re < self.re.1 && bottom && z.im < self.im.1
    }
}

/// A walk along a path: the current point, its values, and the net number of times
/// the image crossed the negative real axis (so that the argument change is
/// `arg(f_end) - arg(f_start) + 2 pi wraps` without a transcendental per step).
struct Walk<'a> {
    cm: &'a CharMatrix,
    z: C64,
    ev: Eval,
    f_start: C64,
    wraps: i64,
    stats: &'a mut CountStats,
    h: f64,
}

impl<'a> Walk<'a> {
    fn start(cm: &'a CharMatrix, z: C64, stats: &'a mut CountStats) -> Result<Self, CountFailure> {
        let ev = cm.eval(z);
        stats.evaluations += 1;
        stats.contours += 1;
        let w = Walk {
            cm,
            z,
            ev,
            f_start: ev.f,
            wraps: 0,
            stats,
            h: f64::INFINITY,
        };
        w.check_value()?;
        Ok(w)
    }

    /// Every sample must be at least 4 slacks from 0: then its computed argument is
    /// within asin(1/4) of the true one.
    fn check_value(&self) -> Result<(), CountFailure> {
        let a2 = self.ev.f.norm_sqr();
        let s = 4.0 * self.ev.slack_f;
        if !(a2 > s * s) || !a2.is_finite() {
            return Err(CountFailure::NearRoot { at: self.z });
        }
        Ok(())
    }

    /// The largest certified step from the current point, given `B2` on the piece.
    #[inline]
    fn allowed(&self, b2: f64) -> f64 {
        let a = self.ev.f.norm_sqr().sqrt() - self.ev.slack_f;
        let b = self.ev.df.norm_sqr().sqrt() + self.ev.slack_df;
        let c = 0.5 * b2 * (1.0 + 1e-12);
        0.9 * 2.0 * a / (b + (b * b + 4.0 * a * c).sqrt())
    }

    #[inline]
    fn advance(&mut self, z: C64) -> Result<(), CountFailure> {
        let ev = self.cm.eval(z);
        self.stats.evaluations += 1;
        if self.stats.evaluations > MAX_EVALUATIONS {
            return Err(CountFailure::TooMuchWork {
                evaluations: self.stats.evaluations,
            });
        }
        let (old, new) = (self.ev.f, ev.f);
        if (old.im >= 0.0) != (new.im >= 0.0) {
            // The chord from old to new meets the real axis at cross / (new.im -
            // old.im); it passes through the negative axis (the cut of atan2) when
            // the signs differ. Each rotation is less than pi (module docs).
            let cross = old.re * new.im - old.im * new.re;
            if old.im >= 0.0 && cross > 0.0 {
                self.wraps += 1;
            } else if old.im < 0.0 && cross < 0.0 {
                self.wraps -= 1;
            }
        }
        self.z = z;
        self.ev = ev;
        self.check_value()
    }

    fn too_small(&self, h: f64) -> bool {
        !(h > 1e-13 * (1.0 + self.z.norm_sqr().sqrt()))
    }

    /// Walks the straight segment from the current point to `to`.
    fn segment(&mut self, to: C64) -> Result<(), CountFailure> {
        if self.z.re == to.re && to.im == 0.0 && self.z.im > 0.0 {
            return self.down_to_axis();
        }
        let vertical = self.z.re == to.re;
        let eb_line = self.cm.decay_bound(self.z.re);
        loop {
            let d = to - self.z;
            let rest = d.norm_sqr().sqrt();
            if rest == 0.0 {
                return Ok(());
            }
            let cap = rest.min(4.0 * self.h);
            let end = if cap >= rest {
                to
            } else {
                self.z + d * (cap / rest)
            };
            let eb = if vertical {
                eb_line
            } else {
                self.cm.decay_bound(self.z.re.min(end.re))
            };
            let r = self.z.norm_sqr().max(end.norm_sqr()).sqrt();
            let allowed = self.allowed(self.cm.second_derivative_bound_e(r, eb));
            let h = allowed.min(cap);
            if self.too_small(h) {
                return Err(CountFailure::NearRoot { at: self.z });
            }
            // A step cut short by the end of the piece does not slow the next one.
            self.h = if h >= rest { allowed } else { h };
            let next = if h >= rest {
                to
            } else {
                self.z + d * (h / rest)
            };
            self.advance(next)?;
        }
    }

    /// Walks the line `Re l = sigma` from the current point down to the real axis: the
    /// largest `|l|` of a step is at its top, the current point, and the decay bound
    /// is that of the line.
    fn down_to_axis(&mut self) -> Result<(), CountFailure> {
        let sigma = self.z.re;
        let eb = self.cm.decay_bound(sigma);
        while self.z.im > 0.0 {
            let y = self.z.im;
            let r = (sigma * sigma + y * y).sqrt();
            let allowed = self.allowed(self.cm.second_derivative_bound_e(r, eb));
            let h = allowed.min(y).min(4.0 * self.h);
            if self.too_small(h) {
                return Err(CountFailure::NearRoot { at: self.z });
            }
            self.h = if h >= y { allowed } else { h };
            let next = if h >= y { 0.0 } else { y - h };
            self.advance(C64::new(sigma, next))?;
        }
        Ok(())
    }

    /// Walks the arc `radius e^{i phi}` from the current angle `phi0` to `phi1 >
    /// phi0` (both in [0, pi]); the last point is `end` exactly.
    fn arc(&mut self, radius: f64, phi0: f64, phi1: f64, end: C64) -> Result<(), CountFailure> {
        let mut phi = phi0;
        while phi < phi1 {
            let cap = (radius * (phi1 - phi)).min(4.0 * self.h);
            // Re l = radius cos(phi) decreases along the arc on [0, pi].
            let s = radius * (phi + cap / radius).min(phi1).cos();
            let b2 = self.cm.second_derivative_bound(radius, s);
            let allowed = self.allowed(b2);
            let h = allowed.min(cap);
            if self.too_small(h) {
                return Err(CountFailure::NearRoot { at: self.z });
            }
            let next_phi = phi + h / radius;
            let next = if next_phi >= phi1 {
                end
            } else {
                let (sn, cs) = next_phi.sin_cos();
                C64::new(radius * cs, radius * sn)
            };
            self.h = if next_phi >= phi1 { allowed } else { h };
            phi = next_phi;
            self.advance(next)?;
        }
        Ok(())
    }

    /// The argument change divided by `unit` as a certified integer: the computed
    /// change differs from the true one by the errors of the two end values only (the
    /// per-step errors telescope), at most 2 asin(1/4) < unit / 4.
    fn finish(self, unit: f64) -> Result<i64, CountFailure> {
        let (a, b) = (self.f_start, self.ev.f);
        let arg = b.im.atan2(b.re) - a.im.atan2(a.re) + 2.0 * PI * self.wraps as f64;
        let n = (arg / unit).round();
        if (arg - n * unit).abs() < 0.25 * unit && n.is_finite() {
            Ok(n as i64)
        } else {
            Err(CountFailure::NearRoot { at: self.z })
        }
    }
}

/// Counts the roots of `det Delta` with `Re l > sigma` (see the module docs), adding
/// the work to `stats`.
pub fn count_right_of(
    cm: &CharMatrix,
    sigma: f64,
    stats: &mut CountStats,
) -> Result<HalfPlaneCount, CountFailure> {
    let mut radius = cm.radius_bound(sigma, RADIUS_MARGIN);
    if !radius.is_finite() {
        return Err(CountFailure::TooMuchWork {
            evaluations: stats.evaluations,
        });
    }
    if sigma >= radius {
        // No root has Re >= sigma >= R.
        return Ok(HalfPlaneCount {
            sigma,
            radius,
            roots: 0,
        });
    }
    // h decreases beyond R, so a larger radius is a bound too; keep the line well
    // inside the disc.
    radius = radius.max(1.25 * sigma.abs());
    let top = (radius * radius - sigma * sigma).sqrt();
    let phi1 = (sigma / radius).acos();
    let mut w = Walk::start(cm, C64::new(radius, 0.0), stats)?;
    w.arc(radius, 0.0, phi1, C64::new(sigma, top))?;
    w.segment(C64::new(sigma, 0.0))?;
    let n = w.finish(PI)?;
    Ok(HalfPlaneCount {
        sigma,
        radius,
        roots: n.max(0) as usize,
    })
}

/// Counts the roots of `det Delta` in a rectangle with `im.0 >= 0`: for `im.0 > 0` the
/// roots strictly inside; for `im.0 == 0`, the roots with `Im l > 0` inside plus the
/// real roots on the open bottom edge (each once). Adds the work to `stats`.
pub fn count_in_box(
    cm: &CharMatrix,
    b: &Rect,
    stats: &mut CountStats,
) -> Result<usize, CountFailure> {
    let (a, bb) = b.re;
    let (c, d) = b.im;
    if c > 0.0 {
        let mut w = Walk::start(cm, C64::new(a, c), stats)?;
        w.segment(C64::new(bb, c))?;
        w.segment(C64::new(bb, d))?;
        w.segment(C64::new(a, d))?;
        w.segment(C64::new(a, c))?;
        let n = w.finish(2.0 * PI)?;
        return Ok(n.max(0) as usize);
    }
    // On the real axis: the symmetric rectangle [a, b] x [-d, d] holds
    // n_real + 2 n_upper roots, and its upper half path gives that count times pi.
    let mut w = Walk::start(cm, C64::new(bb, 0.0), stats)?;
    w.segment(C64::new(bb, d))?;
    w.segment(C64::new(a, d))?;
    w.segment(C64::new(a, 0.0))?;
    let sym = w.finish(PI)?.max(0) as usize;
    let real = count_real(cm, a, bb, stats)?;
    if real > sym || !(sym - real).is_multiple_of(2) {
        return Err(CountFailure::NearRoot {
            at: C64::new(a, 0.0),
        });
    }
    Ok(real + (sym - real) / 2)
}

/// Counts the real roots of `det Delta` in the open interval `(a, b)`, certified: a
/// piece is either free of roots by the step rule, or one on which `f'` keeps its sign
/// (`|f'(x1)| - s_f' > h B2`), holding one simple root exactly when `f` changes sign.
pub fn count_real(
    cm: &CharMatrix,
    a: f64,
    b: f64,
    stats: &mut CountStats,
) -> Result<usize, CountFailure> {
    let mut w = Walk::start(cm, C64::new(a, 0.0), stats)?;
    let mut roots = 0;
    let mut h_prev = f64::INFINITY;
    while w.z.re < b {
        let rest = b - w.z.re;
        let cap = rest.min(4.0 * h_prev);
        let b2 = cm.second_derivative_bound(w.z.re.abs().max((w.z.re + cap).abs()), w.z.re);
        let free = w.allowed(b2);
        let mono = 0.9 * (w.ev.df.norm_sqr().sqrt() - w.ev.slack_df) / (b2 * (1.0 + 1e-12));
        let h = free.max(mono).min(cap);
        if w.too_small(h) {
            return Err(CountFailure::NearRoot { at: w.z });
        }
        h_prev = h;
        let x = if h >= rest { b } else { w.z.re + h };
        let before = w.ev.f.re;
        w.advance(C64::new(x, 0.0))?;
        if (before > 0.0) != (w.ev.f.re > 0.0) {
            if h > free {
                roots += 1;
            } else {
                // Cannot happen on a root-free piece: the values disagree with the rule.
                return Err(CountFailure::NearRoot { at: w.z });
            }
        }
    }
    Ok(roots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::system::Model;

    fn cm(p: Params) -> CharMatrix {
        CharMatrix::new(&Model::with_modes(p, 1).unwrap())
    }

    fn at(w0: f64, omega0: f64) -> Params {
        Params {
            w0,
            omega0,
            ..Params::default()
        }
    }

    fn count(p: Params, sigma: f64) -> usize {
        let mut s = CountStats::default();
        count_right_of(&cm(p), sigma, &mut s).unwrap().roots
    }

    #[test]
    fn det_delta_stays_away_from_zero_beyond_the_radius_bound() {
        // |det| >= |p_x p_t| (1 - h(R)) >= |p_x p_t| / 2 for |l| >= R, Re l >= sigma.
        for (p, sigma) in [
            (at(30e3, 9.425), 0.0),
            (at(8e3, 0.15), -0.1),
            (at(120e3, 60.0), 0.0),
            (at(60e3, 0.3), -0.2),
        ] {
            let c = cm(p);
            let d = p.derived();
            let r = c.radius_bound(sigma, RADIUS_MARGIN);
            for k in 0..400 {
                let phi = -PI / 2.0 + PI * k as f64 / 399.0;
                for scale in [1.0, 1.01, 1.5, 4.0] {
                    let l = C64::from_polar(r * scale, phi);
                    if l.re < sigma {
                        continue;
                    }
                    let px = (l * p.mass + d.c_a) * l + p.ka;
                    let pt = (l * p.inertia + d.c_t) * l + p.kt;
                    let f = c.det(l).norm();
                    assert!(f >= 0.5 * (px * pt).norm() * (1.0 - 1e-12), "{l}");
                }
            }
        }
    }

    #[test]
    fn reference_points_have_the_known_number_of_unstable_roots() {
        assert_eq!(count(at(30e3, 9.425), 1e-9), 0);
        assert_eq!(count(at(20e3, 31.416), 1e-9), 0);
        assert_eq!(count(at(30e3, 4.0), 1e-9), 2);
        // The rightmost pair at (30 kN, 9.425) is -0.051701 +/- 2.185860 i.
        assert_eq!(count(at(30e3, 9.425), -0.0518), 2);
        assert_eq!(count(at(30e3, 9.425), -0.0516), 0);
    }

    #[test]
    fn a_line_through_a_root_is_a_failure_value() {
        // A real root: f(x) = 0 for real x; find one at Omega0 = 0.5 near -0.0232.
        let c = cm(at(30e3, 0.5));
        let r = c.newton(C64::new(-0.0232, 0.0), 1e-15, 50, 1.0);
        assert!(r.converged && r.root.im == 0.0);
        let mut s = CountStats::default();
        let e = count_right_of(&c, r.root.re, &mut s).unwrap_err();
        assert!(matches!(e, CountFailure::NearRoot { .. }), "{e:?}");
        assert!(s.evaluations >= 1);
    }

    #[test]
    fn box_counts_add_up_to_the_half_plane_count() {
        let c = cm(at(30e3, 0.5));
        let mut s = CountStats::default();
        let all = count_right_of(&c, 1e-9, &mut s).unwrap();
        let r = all.radius;
        let split = 10.3;
        let lower = count_in_box(
            &c,
            &Rect {
                re: (1e-9, r),
                im: (0.0, split),
            },
            &mut s,
        )
        .unwrap();
        let upper = count_in_box(
            &c,
            &Rect {
                re: (1e-9, r),
                im: (split, r),
            },
            &mut s,
        )
        .unwrap();
        // No real roots right of 0 here, so the upper half holds half of them.
        assert_eq!(2 * (lower + upper), all.roots);
        assert_eq!(count_real(&c, 1e-9, r, &mut s).unwrap(), 0);
        // The real root near -0.0232 and none left of it down to -0.02325.
        assert_eq!(count_real(&c, -0.03, -0.02, &mut s).unwrap(), 1);
    }
}
