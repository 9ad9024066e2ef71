//! Locating the roots of `det Delta` right of a line, certified by the exact count
//! ([`crate::count`]).
//!
//! Roots are found by Newton's method on `det Delta` from starts ("seeds"), kept when
//! Newton converges to a relative residual of 1e-11 or less, and merged when they
//! agree to 1e-9 relative. A set of such roots is *complete* right of a line when it
//! holds as many roots there as the count says (conjugates counted, real roots once).
//! Seeds only decide how fast the set becomes complete, never whether a verdict is
//! certified: when the seeds fall short, the missing roots are found by subdividing
//! the region with certified counts until each box holds at most one root that is not
//! known yet, and polishing from its centre ([`Locator::complete`]).
//!
//! The closed-form seeds ([`Locator::seed`]) follow the structure of the equation:
//! `det Delta = mix (G(l) - exp(-l tau0))` with `G = (p_x p_t + mix) / mix`, so every
//! root satisfies `l = -(Log G(l) + 2 pi i m) / tau0` for some integer `m`: one chain of
//! roots per `m`, `2 pi / tau0` apart in frequency. A few fixed-point steps of that map
//! from `i 2 pi k / tau0` (k = 0, 1, ... up to the radius bound) land next to the
//! chain roots when `tau0` is long; for short delays the roots sit near the undamped
//! axial and torsional modes and the slow real root, which are seeds too. Every seed is
//! a function of the parameters alone, so a result never depends on the order in
//! which points are computed.

use crate::charmat::{CharMatrix, C64};
use crate::count::{count_in_box, count_right_of, CountFailure, CountStats, Rect};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Newton stops when its step is below this times `max(1, |l|)`.
pub const NEWTON_TOL: f64 = 1e-15;
/// Newton iteration limit per start.
pub const NEWTON_MAX_ITER: u32 = 40;
/// A converged Newton iterate is a root when its relative residual is below this.
pub const ROOT_RESIDUAL: f64 = 1e-11;
/// Two roots closer than this times `max(1, |l|)` are one root.
pub const SAME_ROOT: f64 = 1e-9;
/// Largest subdivision depth (each level halves a box's longer side).
pub const MAX_DEPTH: u32 = 60;

/// One located root (`im >= 0`; a pair stands for itself and its conjugate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactRoot {
    /// The root (1/s); `im == 0` exactly for a real root.
    pub root: C64,
    /// The last Newton step (1/s): the root's error to first order.
    pub step: f64,
    /// Relative residual of `det Delta` at the root.
    pub residual: f64,
}

impl ExactRoot {
    /// How many roots this stands for: 2 for a pair, 1 for a real root.
    pub fn multiplicity(&self) -> usize {
        if self.root.im > 0.0 {
            2
        } else {
            1
        }
    }
}

/// The work of the exact machinery: counts, Newton runs, subdivision boxes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ExactStats {
    /// The counts' work.
    pub count: CountStats,
    /// Newton runs started.
    pub newton_runs: u32,
    /// Newton steps taken.
    pub newton_steps: u32,
    /// Boxes examined by the subdivision.
    pub boxes: u32,
}

/// Why the located roots carry no certificate.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LocateFailure {
    /// A count on the way failed.
    #[error(transparent)]
    Count(#[from] CountFailure),
    /// More roots were located in a region than it holds: two located values are one
    /// root (a multiple root, or one polished to less than 1e-9).
    #[error("{found} roots located where the count finds {counted}")]
    Mismatch {
        /// Roots located.
        found: usize,
        /// Roots counted.
        counted: usize,
    },
    /// A located root lies on the tolerance line to round-off: whether it counts as
    /// unstable is not decidable in `f64`.
    #[error("the root {at} lies on the tolerance line to round-off")]
    OnTheLine {
        /// The root (1/s).
        at: C64,
    },
    /// The subdivision reached its depth limit near `at` without isolating a root (a
    /// multiple or nearly multiple root).
    #[error("no isolated root near {at} after {MAX_DEPTH} subdivisions")]
    NotIsolated {
        /// The last box's centre (1/s).
        at: C64,
    },
}

/// A set of distinct roots and the buffers of the subdivision; reusable (no
/// allocation once its vectors have grown).
#[derive(Debug, Clone, Default)]
pub struct Locator {
    roots: Vec<ExactRoot>,
    stack: Vec<(Rect, usize, u32)>,
}

impl Locator {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets every root.
    pub fn clear(&mut self) {
        self.roots.clear();
        self.stack.clear();
    }

    /// The located roots (`im >= 0`), in the order found.
    pub fn roots(&self) -> &[ExactRoot] {
        &self.roots
    }

    /// Adds a root (its conjugate if `im < 0`) unless it is known; returns whether it
    /// was new.
    pub fn add(&mut self, r: ExactRoot) -> bool {
        let mut r = r;
        if r.root.im < 0.0 {
            r.root = r.root.conj();
        }
        let known = self
            .roots
            .iter()
            .any(|k| (k.root - r.root).norm() <= SAME_ROOT * r.root.norm().max(1.0));
        if !known {
            self.roots.push(r);
        }
        !known
    }

    /// Newton from `l0`; a converged root is added (see [`Locator::add`]) and returned.
    /// A run that closes in on a known root (within 1e-6 relative) stops there and
    /// returns it.
    /// A root within 1e-9 of the real axis is polished on the axis, where it stays
    /// real exactly, when that converges.
    pub fn newton(
        &mut self,
        cm: &CharMatrix,
        l0: C64,
        stats: &mut ExactStats,
    ) -> Option<ExactRoot> {
        let r = match polish(cm, l0, &self.roots, stats)? {
            Polished::Known(i) => return Some(self.roots[i]),
            Polished::New(r) => r,
        };
        let r = if r.root.im != 0.0 && r.root.im.abs() <= SAME_ROOT * r.root.norm().max(1.0) {
            match polish(cm, C64::new(r.root.re, 0.0), &[], stats) {
                Some(Polished::New(real)) => real,
                _ => r,
            }
        } else {
            r
        };
        self.add(r);
        Some(r)
    }

    /// Roots known with `Re > sigma`, conjugates counted.
    pub fn known_right_of(&self, sigma: f64) -> usize {
        self.roots
            .iter()
            .filter(|r| r.root.re > sigma)
            .map(|r| r.multiplicity())
            .sum()
    }

    /// The known root with the largest real part (the upper one of a pair).
    pub fn rightmost(&self) -> Option<ExactRoot> {
        self.roots.iter().copied().max_by(|a, b| {
            a.root
                .re
                .total_cmp(&b.root.re)
                .then(b.root.im.total_cmp(&a.root.im))
        })
    }

    /// Newton from the closed-form seeds (module docs) for roots up to `radius` (1/s).
    pub fn seed(&mut self, cm: &CharMatrix, radius: f64, stats: &mut ExactStats) {
        for w in cm.natural_frequencies() {
            self.newton(cm, C64::new(0.0, w), stats);
        }
        if let Some(x) = cm.slow_real_seed() {
            self.newton(cm, C64::new(x, 0.0), stats);
        }
        let tau = cm.tau0();
        let spacing = 2.0 * PI / tau;
        let chains = (radius / spacing).ceil().min(10_000.0) as usize;
        for k in 0..=chains {
            let mut l = C64::new(0.0, k as f64 * spacing);
            let mut ok = true;
            for _ in 0..3 {
                let base = -cm.chain_target(l).ln() / tau;
                let m = ((l.im - base.im) / spacing).round();
                let next = base + C64::new(0.0, m * spacing);
                if !(next.re.is_finite() && next.im.is_finite()) {
                    ok = false;
                    break;
                }
                l = next;
            }
            if ok && l.norm() <= 2.0 * radius {
                self.newton(cm, C64::new(l.re, l.im.abs()), stats);
            }
        }
    }

    /// Roots known inside `b` (each pair once, real roots on the bottom edge once).
    fn known_in(&self, b: &Rect) -> usize {
        self.roots.iter().filter(|r| b.contains(r.root)).count()
    }

    /// Locates every root right of `sigma`: the known ones plus, by subdivision, the
    /// missing ones, in the box `[sigma, radius] x [0, radius]` (every root with
    /// `Re > sigma` has `|l| < radius`). `counted` is the count right of `sigma`
    /// (conjugates counted); nothing is done when the known roots match it.
    pub fn complete_right_of(
        &mut self,
        cm: &CharMatrix,
        sigma: f64,
        radius: f64,
        counted: usize,
        stats: &mut ExactStats,
    ) -> Result<(), LocateFailure> {
        let known = self.known_right_of(sigma);
        if known == counted {
            return Ok(());
        }
        if known > counted {
            return Err(LocateFailure::Mismatch {
                found: known,
                counted,
            });
        }
        self.complete(
            cm,
            Rect {
                re: (sigma, radius),
                im: (0.0, radius),
            },
            stats,
        )
    }

    /// Locates every root in the box `b` (`b.im.0 == 0` or above the axis): counts it,
    /// then halves boxes that hold roots not yet known, trying Newton from the centre
    /// of each box with one missing root. Split lines that pass within round-off of a
    /// root are moved (to 0.45, 0.55, ... of the side).
    pub fn complete(
        &mut self,
        cm: &CharMatrix,
        b: Rect,
        stats: &mut ExactStats,
    ) -> Result<(), LocateFailure> {
        let n = count_in_box(cm, &b, &mut stats.count)?;
        self.stack.clear();
        self.stack.push((b, n, 0));
        while let Some((b, n, depth)) = self.stack.pop() {
            stats.boxes += 1;
            let known = self.known_in(&b);
            if known == n {
                continue;
            }
            if known > n {
                return Err(LocateFailure::Mismatch {
                    found: known,
                    counted: n,
                });
            }
            let centre = C64::new(0.5 * (b.re.0 + b.re.1), 0.5 * (b.im.0 + b.im.1));
            if n - known == 1 {
                self.newton(cm, centre, stats);
                if self.known_in(&b) == n {
                    continue;
                }
            }
            if depth >= MAX_DEPTH {
                return Err(LocateFailure::NotIsolated { at: centre });
            }
            for (c, m) in split(cm, &b, n, stats)? {
                if m > 0 {
                    self.stack.push((c, m, depth + 1));
                }
            }
        }
        Ok(())
    }
}

/// Halves `b` across its longer side, moving the line off round-off of a root; the
/// two counts must add up to `n`.
fn split(
    cm: &CharMatrix,
    b: &Rect,
    n: usize,
    stats: &mut ExactStats,
) -> Result<[(Rect, usize); 2], LocateFailure> {
    let (w, h) = (b.re.1 - b.re.0, b.im.1 - b.im.0);
    let mut last = CountFailure::NearRoot {
        at: C64::new(b.re.0, b.im.0),
    };
    for frac in [0.5, 0.45, 0.55, 0.4, 0.6, 0.35, 0.65] {
        let (x, y) = if w >= h {
            let x = b.re.0 + frac * w;
            (
                Rect {
                    re: (b.re.0, x),
                    im: b.im,
                },
                Rect {
                    re: (x, b.re.1),
                    im: b.im,
                },
            )
        } else {
            let y = b.im.0 + frac * h;
            (
                Rect {
                    re: b.re,
                    im: (b.im.0, y),
                },
                Rect {
                    re: b.re,
                    im: (y, b.im.1),
                },
            )
        };
        let cx = count_in_box(cm, &x, &mut stats.count);
        let cy = count_in_box(cm, &y, &mut stats.count);
        match (cx, cy) {
            (Ok(a), Ok(c)) if a + c == n => return Ok([(x, a), (y, c)]),
            (Ok(a), Ok(c)) => {
                return Err(LocateFailure::Mismatch {
                    found: a + c,
                    counted: n,
                })
            }
            (Err(e), _) | (_, Err(e)) => last = e,
        }
    }
    Err(last.into())
}

/// How a Newton run ended.
enum Polished {
    /// Converged to a new root.
    New(ExactRoot),
    /// Closed in on the known root with this index.
    Known(usize),
}

/// Newton on `det Delta` from `l0`: the root if it converged to the residual bound,
/// or the known root it closed in on. It stops when the step is below [`NEWTON_TOL`]
/// relative, or when it has reached round-off (the step no longer shrinks once below
/// 1e-9 relative).
fn polish(
    cm: &CharMatrix,
    l0: C64,
    known: &[ExactRoot],
    stats: &mut ExactStats,
) -> Option<Polished> {
    stats.newton_runs += 1;
    let mut l = l0;
    let mut prev = f64::INFINITY;
    let mut converged = false;
    let mut last = 0.0;
    for _ in 0..NEWTON_MAX_ITER {
        let (f, df) = cm.det_and_derivative(l);
        stats.newton_steps += 1;
        if f == C64::new(0.0, 0.0) {
            converged = true;
            last = 0.0;
            break;
        }
        let step = f / df;
        let s2 = step.norm_sqr();
        if !s2.is_finite() {
            return None;
        }
        l -= step;
        let scale2 = l.norm_sqr().max(1.0);
        last = s2.sqrt();
        if s2 <= NEWTON_TOL * NEWTON_TOL * scale2 || (s2 >= prev && s2 <= 1e-18 * scale2) {
            converged = true;
            break;
        }
        // Newton converges quadratically here: a root within 1e-6 that the step no
        // longer leaves is the known one.
        if s2 <= 1e-12 * scale2 {
            let lc = if l.im < 0.0 { l.conj() } else { l };
            if let Some(i) = known
                .iter()
                .position(|k| (k.root - lc).norm_sqr() <= 1e-12 * scale2)
            {
                return Some(Polished::Known(i));
            }
        }
        prev = s2;
    }
    if !(converged && l.re.is_finite() && l.im.is_finite()) {
        return None;
    }
    let residual = cm.relative_residual(l);
    (residual <= ROOT_RESIDUAL).then_some(Polished::New(ExactRoot {
        root: l,
        step: last,
        residual,
    }))
}

/// What [`certify`] established.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certification {
    /// Roots with `Re > tolerance`, conjugates counted; `None` when no count could be
    /// made.
    pub n_unstable: Option<usize>,
    /// `Ok(sigma_c)` when every root with `Re > sigma_c` is located; `sigma_c <=
    /// tolerance`, and `sigma_c` lies left of the rightmost root, so the rightmost root
    /// is certified too. Else why not.
    pub certified: Result<f64, LocateFailure>,
}

/// The smallest gap left of the rightmost known root where a certifying line goes
/// (1/s), and the step by which a line that failed moves left.
fn gap(s: f64) -> f64 {
    1e-3 * s.abs().max(1e-3)
}

/// Where the certifying line goes when a known root lies right of the tolerance: at
/// the tolerance, or midway between the known real parts on either side of it when
/// that is left of it (every root right of the line is then known, so the number
/// right of the tolerance is exact; the line keeps clear of the known roots).
fn line_at(loc: &Locator, tolerance: f64) -> f64 {
    let (mut below, mut above) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in loc.roots() {
        let x = r.root.re;
        if x <= tolerance {
            below = below.max(x);
        } else {
            above = above.min(x);
        }
    }
    if below.is_finite() {
        tolerance.min(0.5 * (below + above)).max(tolerance - 1.0)
    } else {
        tolerance
    }
}

/// Where the certifying line goes left of the rightmost known root `s`: midway to the
/// next known real part below it, at most `|s| / 2` (and 1/s) away, at least
/// [`gap`]. The walk slows down near roots close to the line (its steps are about the
/// distance to the nearest root), so the line keeps clear of the known ones; a root
/// the seeds missed between the line and `s` shows in the count like any other.
fn line_left_of(loc: &Locator, s: f64) -> f64 {
    let below = loc
        .roots()
        .iter()
        .map(|r| r.root.re)
        .filter(|&x| x < s - gap(s))
        .fold(f64::NEG_INFINITY, f64::max);
    let half = (0.5 * s.abs()).min(1.0);
    let mid = if below.is_finite() {
        0.5 * (s - below)
    } else {
        half
    };
    s - mid.min(half).max(gap(s))
}

/// Certifies the roots in `loc` with one count: on the line `sigma_c = min(tolerance,
/// s - gap)` left of the rightmost known root `s` (the gap keeps the line clear of
/// the known roots, see `line_left_of`), the count must equal the known
/// roots right of it. When it is larger, `extra` starts are tried with Newton, then the
/// closed-form seeds ([`Locator::seed`], unless `seeded`), then the missing roots are
/// located by subdivision ([`Locator::complete`]). Every root with
/// `Re > sigma_c` is then known, so the number with `Re > tolerance` is exact, and so is
/// the rightmost root. Without a known root the line moves left (-1, -4, -16, ... 1/s)
/// until a root turns up.
pub fn certify(
    cm: &CharMatrix,
    tolerance: f64,
    loc: &mut Locator,
    extra: &[C64],
    seeded: bool,
    stats: &mut ExactStats,
) -> Certification {
    let mut seeded = seeded;
    let mut probe = -1.0;
    let mut last = LocateFailure::NotIsolated {
        at: C64::new(tolerance, 0.0),
    };
    for _ in 0..16 {
        let s = loc.rightmost().map(|r| r.root.re);
        let mut sigma = match s {
            Some(s) if s <= tolerance => line_left_of(loc, s),
            Some(_) => line_at(loc, tolerance),
            None => tolerance.min(probe),
        };
        // A line within round-off of an unknown root: move it left, up to 3 times.
        let mut count = Err(CountFailure::NearRoot {
            at: C64::new(sigma, 0.0),
        });
        for k in 0..4 {
            count = count_right_of(cm, sigma, &mut stats.count);
            if count.is_ok() || sigma == tolerance && s.is_none() {
                break;
            }
            sigma -= gap(sigma) * 4f64.powi(k + 1);
        }
        let c = match count {
            Ok(c) => c,
            Err(e) => return unstable_by_count(cm, tolerance, loc, e.into(), stats),
        };
        if loc.known_right_of(sigma) < c.roots {
            for &z in extra {
                if z.re > sigma {
                    loc.newton(cm, z, stats);
                }
            }
        }
        if loc.known_right_of(sigma) < c.roots && !seeded {
            loc.seed(cm, c.radius, stats);
            seeded = true;
        }
        if let Err(e) = loc.complete_right_of(cm, sigma, c.radius, c.roots, stats) {
            return unstable_by_count(cm, tolerance, loc, e, stats);
        }
        if c.roots == 0 {
            // Nothing right of the line and no root known: look further left.
            probe = 4.0 * probe.min(sigma);
            last = LocateFailure::NotIsolated {
                at: C64::new(sigma, 0.0),
            };
            continue;
        }
        let n = loc.known_right_of(tolerance);
        let on_line = loc
            .roots()
            .iter()
            .find(|r| (r.root.re - tolerance).abs() <= 1e-12 * r.root.norm().max(1.0));
        if let Some(r) = on_line {
            // Only a count on the tolerance line itself could tell.
            let at = r.root;
            return unstable_by_count(cm, tolerance, loc, LocateFailure::OnTheLine { at }, stats);
        }
        return Certification {
            n_unstable: Some(n),
            certified: Ok(sigma),
        };
    }
    Certification {
        n_unstable: None,
        certified: Err(last),
    }
}

/// When certification failed: the count right of `tolerance` alone, if it can be made.
fn unstable_by_count(
    cm: &CharMatrix,
    tolerance: f64,
    _loc: &Locator,
    why: LocateFailure,
    stats: &mut ExactStats,
) -> Certification {
    let n = count_right_of(cm, tolerance, &mut stats.count)
        .ok()
        .map(|c| c.roots);
    Certification {
        n_unstable: n,
        certified: Err(why),
    }
}

/// The rightmost roots of `det Delta` from the equation alone: the closed-form seeds
/// ([`Locator::seed`]) certified by [`certify`]. The roots are left in `loc`.
pub fn exact_roots(
    cm: &CharMatrix,
    tolerance: f64,
    loc: &mut Locator,
    stats: &mut ExactStats,
) -> Certification {
    loc.clear();
    let radius = cm.radius_bound(tolerance, crate::count::RADIUS_MARGIN);
    loc.seed(cm, radius, stats);
    certify(cm, tolerance, loc, &[], true, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn cm(w0: f64, omega0: f64, blades: f64) -> CharMatrix {
        let p = Params {
            w0,
            omega0,
            blades,
            ..Params::default()
        };
        CharMatrix::from_params(&p, &p.derived())
    }

    #[test]
    fn exact_roots_of_the_reference_points() {
        for (w0, om, re, im, n) in [
            (30e3, 9.425, -0.051701, 2.185860, 0),
            (20e3, 31.416, -0.044315, 2.256036, 0),
            (30e3, 4.0, 3.586225, 19.028099, 2),
            (30e3, 0.5, 0.99652, 20.0880, 16),
        ] {
            let c = cm(w0, om, 6.0);
            let mut loc = Locator::new();
            let mut st = ExactStats::default();
            let out = exact_roots(&c, 1e-9, &mut loc, &mut st);
            assert_eq!(out.n_unstable, Some(n), "{w0} {om}");
            let sigma = out.certified.unwrap();
            let r = loc.rightmost().unwrap().root;
            assert!((r.re - re).abs() < 5e-6 && (r.im - im).abs() < 5e-5, "{r}");
            assert_eq!(loc.known_right_of(1e-9), n);
            assert!(sigma <= 1e-9 && sigma < r.re);
            // One contour certifies the lot.
            assert_eq!(st.count.contours, 1, "{w0} {om}");
        }
    }

    #[test]
    fn certification_finds_the_roots_the_seeds_missed() {
        let c = cm(30e3, 0.5, 6.0);
        let mut st = ExactStats::default();
        let mut loc = Locator::new();
        // Only the slow torsional pair is known: 16 unstable roots are missing.
        loc.newton(&c, C64::new(-0.07, 2.18), &mut st);
        assert_eq!(loc.roots().len(), 1);
        let out = certify(&c, 1e-9, &mut loc, &[], true, &mut st);
        assert_eq!(out.n_unstable, Some(16));
        assert!(out.certified.is_ok());
        assert_eq!(loc.known_right_of(1e-9), 16);
        assert!(st.boxes > 8);
        for r in loc.roots() {
            assert!(r.residual <= ROOT_RESIDUAL);
        }
    }

    #[test]
    fn without_any_known_root_the_line_moves_left_to_the_rightmost() {
        let c = cm(30e3, 9.425, 6.0);
        let mut st = ExactStats::default();
        let mut loc = Locator::new();
        let out = certify(&c, 1e-9, &mut loc, &[], true, &mut st);
        assert_eq!(out.n_unstable, Some(0));
        let r = loc.rightmost().unwrap().root;
        assert!((r.re - -0.051701).abs() < 5e-7 && (r.im - 2.185860).abs() < 5e-7);
        assert!(out.certified.unwrap() < r.re);
    }
}
