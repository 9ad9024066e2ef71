//! The exact lobe diagram: every Hopf curve in the (Omega0, W0) plane in closed form,
//! parametrised by the crossing frequency, the way machining-chatter lobe diagrams are
//! drawn.
//!
//! # The closed form
//!
//! On the imaginary axis `l = i omega`, with `L = d0 / 2 pi` (the only place W0 enters)
//! and `theta = omega tau0`,
//!
//! ```text
//! det Delta(i omega) = P + L Q,   P = p_x p_t + E k_c p_t,   Q = -E k_q p_x,
//! E = 1 - exp(-i theta),   1 / E = 1/2 - (i/2) cot(theta / 2).
//! ```
//!
//! A Hopf point is a real `L = -P / Q = A (B - (i/2) cot(theta/2))` with `A = p_t /
//! k_q` and `B = 1/2 + k_c / p_x`, both functions of `omega` alone (not of Omega0 or
//! W0). `L` is real exactly when `cot(theta / 2) = c(omega) = 2 Im(A B) / Re(A)`, and
//! then `L(omega) = Re(A B) + (c/2) Im(A) = |A|^2 Re(B) / Re(A)`. So for each lobe
//! index `k = 0, 1, 2, ...`
//!
//! ```text
//! theta_k = 2 arccot(c) + 2 pi k,   tau0 = theta_k / omega,   Omega0 = 2 pi / (n tau0),
//! W0 = F_f + 2 pi L (zeta a eps + C_a Omega0 / 2 pi),   where L(omega) > 0,
//! ```
//!
//! with `arccot` in `(0, pi)`. `L > 0` on a few intervals of `omega` (the *families*)
//! between the torsional resonance `sqrt(K_t / I)` (where `Re A` and so `c` change
//! sign, and `L` is infinite) and the roots of `Re B` (where `L = 0`, `W0 = F_f`): the
//! torsional family below the resonance, the regenerative axial family above the axial
//! one. On each family `c` is continuous, so each `(family, k)` is one smooth curve:
//! a *lobe*. The module test checks `det Delta(i omega) = 0` on it to round-off.
//!
//! # Sampling
//!
//! Each lobe is sampled in `omega`: a uniform start (513 points per family), then
//! bisection wherever, in coordinates scaled to the window (`Omega0` and `W0` ranges
//! mapped to [0, 1]), a chord is longer than the resolution or the midpoint leaves the
//! chord by more than a quarter of it. Samples outside the window are dropped and the
//! exits and entries are located by bisection on `omega` to the last bit, so a lobe
//! inside the window is one or more continuous pieces ([`LobeSample::piece`]), each
//! starting and ending within a few ulps of `omega` of where it crosses an edge.

use crate::charmat::{CharMatrix, C64};
use crate::count::CountStats;
use crate::params::Params;
use std::f64::consts::PI;

/// The coefficients of the closed form, for one parameter set (everything but W0 and
/// Omega0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LobeModel {
    base: Params,
    c_a: f64,
    c_t: f64,
    k_c: f64,
    k_q: f64,
    f_f: f64,
}

/// A range of crossing frequencies (rad/s) on which `L(omega) > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Family {
    /// Lower end (rad/s), excluded.
    pub lo: f64,
    /// Upper end (rad/s), excluded.
    pub hi: f64,
}

/// One sample of a lobe inside the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LobeSample {
    /// Crossing frequency (rad/s), increasing along the lobe.
    pub omega: f64,
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// Weight on bit (N).
    pub w0: f64,
    /// Which continuous piece of the lobe inside the window (0, 1, ...).
    pub piece: u32,
}

/// One Hopf curve (lobe) inside the window.
#[derive(Debug, Clone, PartialEq)]
pub struct Lobe {
    /// Its id: 0, 1, ... over the lobes that enter the window, by family then index.
    pub id: u32,
    /// The family (0 for the lowest frequencies).
    pub family: u32,
    /// The lobe index `k` (`theta = 2 arccot c + 2 pi k`).
    pub index: u32,
    /// Samples in increasing `omega`.
    pub samples: Vec<LobeSample>,
}

/// The window of a diagram and its resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LobeWindow {
    /// Omega0 range (rad/s), `0 < lo < hi`.
    pub omega0: (f64, f64),
    /// W0 range (N), `lo < hi`.
    pub w0: (f64, f64),
    /// Longest chord between samples, as a fraction of each axis's span (-).
    pub resolution: f64,
}

impl LobeModel {
    /// The closed form for the parameters `base` (its `w0` and `omega0` are ignored).
    pub fn new(base: &Params) -> Self {
        let d = base.derived();
        LobeModel {
            base: *base,
            c_a: d.c_a,
            c_t: d.c_t,
            k_c: d.k_cut,
            k_q: d.k_torque,
            f_f: d.f_f,
        }
    }

    /// The parameters at `(omega0, w0)`.
    pub fn params(&self, omega0: f64, w0: f64) -> Params {
        Params {
            omega0,
            w0,
            ..self.base
        }
    }

    /// `(arccot c(omega), L(omega))`: the half phase in `(0, pi)` and `d0 / 2 pi` (m) of
    /// every Hopf point at `omega` (rad/s); `None` where `L <= 0` or is not finite.
    pub fn phase_lead(&self, omega: f64) -> Option<(f64, f64)> {
        let p = &self.base;
        let l = C64::new(0.0, omega);
        let px = (l * p.mass + self.c_a) * l + p.ka;
        let pt = (l * p.inertia + self.c_t) * l + p.kt;
        let a = pt / self.k_q;
        let b = C64::new(0.5, 0.0) + self.k_c / px;
        let ab = a * b;
        let lead = a.norm_sqr() * b.re / a.re;
        // arccot(c) = atan2(1, c), with c = 2 Im(AB) / Re(A) scaled by |Re A|.
        let phi = a.re.abs().atan2(a.re.signum() * 2.0 * ab.im);
        (lead > 0.0 && lead.is_finite() && phi.is_finite()).then_some((phi, lead))
    }

    /// The point `(Omega0, W0)` (rad/s, N) of lobe `k` at crossing frequency `omega`.
    pub fn point(&self, omega: f64, k: u32) -> Option<(f64, f64)> {
        let (phi, lead) = self.phase_lead(omega)?;
        let theta = 2.0 * phi + 2.0 * PI * k as f64;
        let omega0 = omega * 2.0 * PI / (self.base.blades * theta);
        let p = &self.base;
        let w0 = self.f_f + lead * (2.0 * PI * p.zeta * p.a * p.eps + self.c_a * omega0);
        Some((omega0, w0))
    }

    /// The families: the `omega` intervals where `L > 0`, between the breakpoints 0,
    /// `sqrt(K_t / I)` and the roots of `Re(B) |p_x|^2`, a quadratic in `omega^2`.
    pub fn families(&self) -> Vec<Family> {
        let p = &self.base;
        let mut br = vec![0.0, (p.kt / p.inertia).sqrt()];
        // (M^2/2) s^2 + (C_a^2/2 - K_a M - k_c M) s + K_a^2/2 + k_c K_a, s = omega^2.
        let qa = 0.5 * p.mass * p.mass;
        let qb = 0.5 * self.c_a * self.c_a - p.ka * p.mass - self.k_c * p.mass;
        let qc = 0.5 * p.ka * p.ka + self.k_c * p.ka;
        let disc = qb * qb - 4.0 * qa * qc;
        if disc > 0.0 {
            for s in [
                (-qb - disc.sqrt()) / (2.0 * qa),
                (-qb + disc.sqrt()) / (2.0 * qa),
            ] {
                if s > 0.0 {
                    br.push(s.sqrt());
                }
            }
        }
        br.sort_by(f64::total_cmp);
        br.dedup();
        let last = *br.last().expect("two breakpoints at least");
        br.push(4.0 * last.max(1.0));
        br.windows(2)
            .filter(|w| w[1] > w[0] && self.phase_lead(0.5 * (w[0] + w[1])).is_some())
            .map(|w| Family { lo: w[0], hi: w[1] })
            .collect()
    }

    /// The lobes [`LobeModel::trace`] examines for a window starting at `omega0_lo`
    /// (rad/s): every lobe index of every family up to the last that can enter it. The
    /// work of a trace grows with it (and with the inverse of the resolution).
    pub fn candidate_lobes(&self, omega0_lo: f64) -> f64 {
        self.families()
            .iter()
            .map(|fam| (fam.hi / (self.base.blades * omega0_lo)).ceil() + 2.0)
            .sum()
    }

    /// Every lobe that enters `win`, sampled (module docs), plus the exact points where
    /// each lobe meets `Omega0 = v` for every `v` of `slices` inside the window (the
    /// sample's `omega0` is then `v` itself). A window of zero width holds the slice
    /// points only.
    pub fn trace(&self, win: &LobeWindow, slices: &[f64]) -> Vec<Lobe> {
        let mut out = Vec::new();
        for (fi, fam) in self.families().iter().enumerate() {
            // Omega0 <= omega / (n k): lobes beyond k_max stay left of the window.
            let k_max = (fam.hi / (self.base.blades * win.omega0.0)).ceil() as u32 + 1;
            for k in 0..=k_max {
                let samples = self.sample(fam, k, win, slices);
                if !samples.is_empty() {
                    out.push(Lobe {
                        id: out.len() as u32,
                        family: fi as u32,
                        index: k,
                        samples,
                    });
                }
            }
        }
        out
    }

    fn scaled(&self, omega: f64, k: u32, win: &LobeWindow) -> Option<(f64, f64)> {
        let (x, y) = self.point(omega, k)?;
        // A window of zero width is scaled as one 1e-3 of its Omega0 wide.
        let wx = (win.omega0.1 - win.omega0.0).max(1e-3 * win.omega0.1);
        Some((
            (x - win.omega0.0) / wx,
            (y - win.w0.0) / (win.w0.1 - win.w0.0),
        ))
    }

    /// The samples of lobe `k` of a family inside the window.
    fn sample(&self, fam: &Family, k: u32, win: &LobeWindow, slices: &[f64]) -> Vec<LobeSample> {
        const START: usize = 513;
        let span = fam.hi - fam.lo;
        let mut raw: Vec<(f64, (f64, f64))> = Vec::new();
        let mut prev: Option<(f64, (f64, f64))> = None;
        for j in 0..=START {
            // The ends themselves are excluded (L is 0 or infinite there).
            let t = (j as f64 / START as f64).clamp(1e-9, 1.0 - 1e-9);
            let om = fam.lo + span * t;
            let Some(p) = self.scaled(om, k, win) else {
                prev = None;
                continue;
            };
            if let Some(a) = prev {
                self.refine(a, (om, p), k, win, 0, &mut raw);
            }
            raw.push((om, p));
            prev = Some((om, p));
        }
        let mut out = if win.omega0.1 > win.omega0.0 {
            self.clip(&raw, k, win)
        } else {
            Vec::new()
        };
        for &v in slices {
            self.slice(&raw, k, v, win, &mut out);
        }
        out
    }

    /// Adds the points of lobe `k` at `Omega0 = v` (by bisection on `omega` to the last
    /// bit, between the raw samples that bracket `v`) that lie in the window.
    fn slice(
        &self,
        raw: &[(f64, (f64, f64))],
        k: u32,
        v: f64,
        win: &LobeWindow,
        out: &mut Vec<LobeSample>,
    ) {
        if !(win.omega0.0..=win.omega0.1).contains(&v) {
            return;
        }
        let om0 = |om: f64| self.point(om, k).map(|p| p.0);
        // The raw samples are scaled like `scaled` does: compare in those units.
        let wx = (win.omega0.1 - win.omega0.0).max(1e-3 * win.omega0.1);
        let xv = (v - win.omega0.0) / wx;
        for w in raw.windows(2) {
            let (a, b) = (w[0].1 .0, w[1].1 .0);
            if (a - xv).signum() == (b - xv).signum() && a != xv {
                continue;
            }
            let (mut lo, mut hi) = (w[0].0, w[1].0);
            let below = a < xv;
            while hi - lo > 2.0 * f64::EPSILON * hi {
                let mid = 0.5 * (lo + hi);
                match om0(mid) {
                    Some(m) if (m < v) == below => lo = mid,
                    Some(_) => hi = mid,
                    None => break,
                }
            }
            let om = 0.5 * (lo + hi);
            let Some((_, w0)) = self.point(om, k) else {
                continue;
            };
            if !(win.w0.0..=win.w0.1).contains(&w0) {
                continue;
            }
            let at = out.partition_point(|s| s.omega < om);
            let piece = match (at.checked_sub(1).map(|i| out[i]), out.get(at)) {
                (Some(p), _) => p.piece,
                (None, Some(n)) => n.piece,
                (None, None) => 0,
            };
            // A slice on the window's edge replaces the clipped edge sample.
            let same = |s: &LobeSample| (s.omega - om).abs() <= 1e-9 * om;
            if at < out.len() && same(&out[at]) {
                out.remove(at);
            } else if at > 0 && same(&out[at - 1]) {
                out.remove(at - 1);
            }
            let at = out.partition_point(|s| s.omega < om);
            out.insert(
                at,
                LobeSample {
                    omega: om,
                    omega0: v,
                    w0,
                    piece,
                },
            );
        }
    }

    /// Bisects `(a, b)` where the chord is too long or the curve bends away from it,
    /// pushing the interior samples in order.
    fn refine(
        &self,
        a: (f64, (f64, f64)),
        b: (f64, (f64, f64)),
        k: u32,
        win: &LobeWindow,
        depth: u32,
        out: &mut Vec<(f64, (f64, f64))>,
    ) {
        let near = |p: (f64, f64)| (-0.5..=1.5).contains(&p.0) && (-0.5..=1.5).contains(&p.1);
        if depth >= 40 || !(near(a.1) || near(b.1)) {
            return;
        }
        let om = 0.5 * (a.0 + b.0);
        let Some(m) = self.scaled(om, k, win) else {
            return;
        };
        let (dx, dy) = (b.1 .0 - a.1 .0, b.1 .1 - a.1 .1);
        let chord = dx.hypot(dy);
        let off = if chord > 0.0 {
            ((m.0 - a.1 .0) * dy - (m.1 - a.1 .1) * dx).abs() / chord
        } else {
            (m.0 - a.1 .0).hypot(m.1 - a.1 .1)
        };
        if chord <= win.resolution && off <= 0.25 * win.resolution {
            return;
        }
        self.refine(a, (om, m), k, win, depth + 1, out);
        out.push((om, m));
        self.refine((om, m), b, k, win, depth + 1, out);
    }

    /// The samples inside the window, with the exits and entries located by bisection.
    fn clip(&self, raw: &[(f64, (f64, f64))], k: u32, win: &LobeWindow) -> Vec<LobeSample> {
        let inside = |p: (f64, f64)| (0.0..=1.0).contains(&p.0) && (0.0..=1.0).contains(&p.1);
        let mut out: Vec<LobeSample> = Vec::new();
        let mut piece = 0;
        let push = |om: f64, piece: u32, out: &mut Vec<LobeSample>| {
            if let Some((omega0, w0)) = self.point(om, k) {
                out.push(LobeSample {
                    omega: om,
                    omega0,
                    w0,
                    piece,
                });
            }
        };
        for i in 0..raw.len() {
            let (om, p) = raw[i];
            let now = inside(p);
            if i > 0 && inside(raw[i - 1].1) != now {
                // Bisect on omega to the last bit for the edge; keep the end inside
                // the window.
                let was = !now;
                let (mut lo, mut hi) = (raw[i - 1].0, om);
                while hi - lo > 2.0 * f64::EPSILON * hi {
                    let mid = 0.5 * (lo + hi);
                    if self.scaled(mid, k, win).is_some_and(inside) == was {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                push(if was { lo } else { hi }, piece, &mut out);
                if was {
                    piece += 1;
                }
            }
            if now {
                push(om, piece, &mut out);
            }
        }
        // Number the pieces from 0 without gaps.
        let mut last = None;
        let mut next = 0;
        for s in out.iter_mut() {
            if last != Some(s.piece) {
                last = Some(s.piece);
                next += 1;
            }
            s.piece = next - 1;
        }
        out
    }
}

pub use crate::hopf::HopfFacts;

/// [`HopfFacts`] at `(omega0, w0)` for the crossing frequency `omega`, the direction as
/// W0 grows; the count's work is added to `stats`.
pub fn hopf_facts(
    model: &LobeModel,
    omega0: f64,
    w0: f64,
    omega: f64,
    tolerance: f64,
    stats: &mut CountStats,
) -> HopfFacts {
    let p = model.params(omega0, w0);
    let d = p.derived();
    let cm = CharMatrix::from_params(&p, &d);
    let l = C64::new(0.0, omega);
    let (_, df) = cm.det_and_derivative(l);
    let f_w = cm.det_lead_derivative(l) * (cm.lead() / (w0 - d.f_f));
    crate::hopf::facts(&cm, omega, -f_w / df, tolerance, stats)
}

/// A crossing of two lobes (or of one lobe with itself) between samples: the lobes,
/// and the two frequencies and the point where their polylines cross.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LobeCrossing {
    /// The lobes (`a <= b`).
    pub lobes: (u32, u32),
    /// Lobe indices `k` of the two.
    pub index: (u32, u32),
    /// The crossing frequencies (rad/s) on each.
    pub omega: (f64, f64),
    /// The point (rad/s, N).
    pub at: (f64, f64),
}

/// Where two lobes cross: segment intersections of their sampled pieces (scaled to
/// the window), refined by Newton on `(omega_a, omega_b)` so that both closed forms
/// give the same `(Omega0, W0)` to 1e-13 relative. Each is a double Hopf point: two
/// pairs of roots on the imaginary axis at once.
pub fn crossings(model: &LobeModel, lobes: &[Lobe], win: &LobeWindow) -> Vec<LobeCrossing> {
    // Segments bucketed in a G x G grid over the window (scaled to [0, 1]^2), so that
    // only segments sharing a cell are intersected.
    const G: usize = 64;
    let sx = win.omega0.1 - win.omega0.0;
    let sy = win.w0.1 - win.w0.0;
    let sc = |s: &LobeSample| ((s.omega0 - win.omega0.0) / sx, (s.w0 - win.w0.0) / sy);
    let cell = |v: f64| ((v * G as f64).floor().max(0.0) as usize).min(G - 1);
    // (lobe, segment index, p0, p1)
    type Seg = (usize, usize, (f64, f64), (f64, f64));
    let mut segs: Vec<Seg> = Vec::new();
    for (li, l) in lobes.iter().enumerate() {
        for (i, w) in l.samples.windows(2).enumerate() {
            if w[0].piece == w[1].piece {
                segs.push((li, i, sc(&w[0]), sc(&w[1])));
            }
        }
    }
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); G * G];
    for (k, &(_, _, p0, p1)) in segs.iter().enumerate() {
        for cx in cell(p0.0.min(p1.0))..=cell(p0.0.max(p1.0)) {
            for cy in cell(p0.1.min(p1.1))..=cell(p0.1.max(p1.1)) {
                grid[cy * G + cx].push(k as u32);
            }
        }
    }
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for c in &grid {
        for (x, &a) in c.iter().enumerate() {
            for &b in &c[x + 1..] {
                let (sa, sb) = (&segs[a as usize], &segs[b as usize]);
                let neighbours = sa.0 == sb.0 && sa.1.abs_diff(sb.1) <= 1;
                if !neighbours && intersect(sa.2, sa.3, sb.2, sb.3).is_some() {
                    pairs.push((a.min(b), a.max(b)));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut out: Vec<LobeCrossing> = Vec::new();
    for (a, b) in pairs {
        let (sa, sb) = (&segs[a as usize], &segs[b as usize]);
        // Lobe order (a <= b) so that the rows do not depend on the bucketing.
        let (sa, sb) = if (sa.0, sa.1) <= (sb.0, sb.1) {
            (sa, sb)
        } else {
            (sb, sa)
        };
        let Some((s, t)) = intersect(sa.2, sa.3, sb.2, sb.3) else {
            continue;
        };
        let (la, lb) = (&lobes[sa.0], &lobes[sb.0]);
        let lerp = |x: f64, y: f64, u: f64| x + u * (y - x);
        let oa = lerp(la.samples[sa.1].omega, la.samples[sa.1 + 1].omega, s);
        let ob = lerp(lb.samples[sb.1].omega, lb.samples[sb.1 + 1].omega, t);
        if let Some(c) = refine_crossing(model, (la, lb), (oa, ob), win) {
            let dup = out.iter().any(|o| {
                o.lobes == c.lobes
                    && (o.omega.0 - c.omega.0).abs() <= 1e-9 * c.omega.0
                    && (o.omega.1 - c.omega.1).abs() <= 1e-9 * c.omega.1
            });
            if !dup {
                out.push(c);
            }
        }
    }
    out.sort_by(|x, y| x.at.0.total_cmp(&y.at.0).then(x.at.1.total_cmp(&y.at.1)));
    out
}

/// Parameters `(s, t)` in [0, 1]^2 where segments `p0 p1` and `q0 q1` cross.
fn intersect(p0: (f64, f64), p1: (f64, f64), q0: (f64, f64), q1: (f64, f64)) -> Option<(f64, f64)> {
    if p0.0.max(p1.0) < q0.0.min(q1.0)
        || q0.0.max(q1.0) < p0.0.min(p1.0)
        || p0.1.max(p1.1) < q0.1.min(q1.1)
        || q0.1.max(q1.1) < p0.1.min(p1.1)
    {
        return None;
    }
    let (r, s) = ((p1.0 - p0.0, p1.1 - p0.1), (q1.0 - q0.0, q1.1 - q0.1));
    let den = r.0 * s.1 - r.1 * s.0;
    if den == 0.0 {
        return None;
    }
    let (dx, dy) = (q0.0 - p0.0, q0.1 - p0.1);
    let u = (dx * s.1 - dy * s.0) / den;
    let v = (dx * r.1 - dy * r.0) / den;
    ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some((u, v))
}

/// Newton on `(omega_a, omega_b)`: `point_a(omega_a) = point_b(omega_b)`, scaled to the
/// window, with central-difference derivatives.
fn refine_crossing(
    model: &LobeModel,
    (la, lb): (&Lobe, &Lobe),
    (mut oa, mut ob): (f64, f64),
    win: &LobeWindow,
) -> Option<LobeCrossing> {
    let sx = win.omega0.1 - win.omega0.0;
    let sy = win.w0.1 - win.w0.0;
    let f = |om: f64, k: u32| model.point(om, k).map(|(x, y)| (x / sx, y / sy));
    for _ in 0..50 {
        let (pa, pb) = (f(oa, la.index)?, f(ob, lb.index)?);
        let (ha, hb) = (1e-7 * oa, 1e-7 * ob);
        let da = {
            let (u, v) = (f(oa + ha, la.index)?, f(oa - ha, la.index)?);
            ((u.0 - v.0) / (2.0 * ha), (u.1 - v.1) / (2.0 * ha))
        };
        let db = {
            let (u, v) = (f(ob + hb, lb.index)?, f(ob - hb, lb.index)?);
            ((u.0 - v.0) / (2.0 * hb), (u.1 - v.1) / (2.0 * hb))
        };
        // [da, -db] [d_oa, d_ob] = pb - pa.
        let (rx, ry) = (pb.0 - pa.0, pb.1 - pa.1);
        let det = da.0 * -db.1 - -db.0 * da.1;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let d_oa = (rx * -db.1 - -db.0 * ry) / det;
        let d_ob = (da.0 * ry - da.1 * rx) / det;
        oa += d_oa;
        ob += d_ob;
        if !(oa > 0.0 && ob > 0.0) {
            return None;
        }
        if d_oa.abs() <= 1e-14 * oa && d_ob.abs() <= 1e-14 * ob {
            let (x, y) = model.point(oa, la.index)?;
            let inside =
                (win.omega0.0..=win.omega0.1).contains(&x) && (win.w0.0..=win.w0.1).contains(&y);
            let distinct = (oa - ob).abs() > 1e-6 * oa.max(ob);
            return (inside && distinct).then_some(LobeCrossing {
                lobes: (la.id, lb.id),
                index: (la.index, lb.index),
                omega: (oa, ob),
                at: (x, y),
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_of_every_lobe_is_a_root_on_the_imaginary_axis() {
        // Newton on (omega, W0) at the sample's Omega0 (an independent solve of
        // det Delta(i omega) = 0, with the derivatives of the characteristic matrix)
        // stays on the sample.
        let base = Params::default();
        let m = LobeModel::new(&base);
        let win = LobeWindow {
            omega0: (0.3, 40.0),
            w0: (10e3, 100e3),
            resolution: 0.004,
        };
        let lobes = m.trace(&win, &[]);
        assert!(lobes.len() > 10, "{}", lobes.len());
        for l in &lobes {
            for s in l.samples.iter().step_by(7) {
                let (om, w0) = newton_on_axis(&base, s.omega0, s.w0 * 1.001, s.omega * 0.999);
                assert!((om - s.omega).abs() <= 1e-10 * om, "{s:?}: {om}");
                assert!((w0 - s.w0).abs() <= 1e-10 * w0, "{s:?}: {w0}");
                // Exact to round-off: the phase theta = omega tau0 is rounded relative
                // to itself, so E = 1 - exp(-i theta) is known to eps theta / |E|
                // relative (large near the torsional resonance, where E is small).
                let p = m.params(s.omega0, s.w0);
                let cm = CharMatrix::from_params(&p, &p.derived());
                let r = cm.relative_residual(C64::new(0.0, s.omega));
                let theta = s.omega * p.derived().tau0;
                let e = (1.0 - C64::new(0.0, -theta).exp()).norm();
                assert!(r < 1e-15 * (4.0 + theta / e), "lobe {} at {s:?}: {r}", l.id);
            }
        }
    }

    /// 40 Newton steps on `det Delta(i omega; W0) = 0` in `(omega, W0)` at fixed Omega0.
    fn newton_on_axis(base: &Params, omega0: f64, w0: f64, omega: f64) -> (f64, f64) {
        let (mut w0, mut om) = (w0, omega);
        for _ in 0..40 {
            let p = Params {
                omega0,
                w0,
                ..*base
            };
            let d = p.derived();
            let cm = CharMatrix::from_params(&p, &d);
            let l = C64::new(0.0, om);
            let (f, df) = cm.det_and_derivative(l);
            let f_om = df * C64::new(0.0, 1.0);
            let f_w = cm.det_lead_derivative(l) * (cm.lead() / (w0 - d.f_f));
            let det = f_om.re * f_w.im - f_w.re * f_om.im;
            om -= (f.re * f_w.im - f_w.re * f.im) / det;
            w0 -= (f_om.re * f.im - f.re * f_om.im) / det;
        }
        (om, w0)
    }

    #[test]
    fn families_bracket_the_torsional_and_axial_frequencies() {
        let m = LobeModel::new(&Params::default());
        let f = m.families();
        assert_eq!(f.len(), 2, "{f:?}");
        let wt = (700.0f64 / 130.0).sqrt();
        assert!(f[0].lo == 0.0 && (f[0].hi - wt).abs() < 1e-12);
        assert!(
            f[1].lo > (5e5f64 / 30667.0).sqrt() && f[1].hi < 30.0,
            "{f:?}"
        );
    }
}
