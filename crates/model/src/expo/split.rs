//! The switching functions of an exponential step as a polynomial plus free transients,
//! and the search for their first zero on that form.
//!
//! On a step every surface mode is `c_k(z) = exp(-mu_k z) A_k + H sum_l P_kl(z) G_kl`
//! (with `G_kl = vp_k s1_l + vq_k s2_l`, `P_kl` the particular solutions of
//! [`super::integrals::particular`] and `A_k = c_k(0) - H sum_l P_kl(0) G_kl` the amplitude
//! of the mode's free transient). For the modes with `|mu_k| > MU_SPLIT` this is how the
//! contact function `g_c = x + a1` is written: its polynomial parts join `x(z)`, and the
//! transients stay as `Re(rho_k exp(-mu_k z))`, `rho_k = r_k A_k`. The slower modes are
//! entire functions of `z` of small growth; they join the polynomial as Taylor
//! polynomials of degree [`TAYLOR`], with a bound of the remainder. So on the step
//! ```text
//! g(z) = p(z) + sum_fast Re(rho_k exp(-mu_k z)) + r(z),     |r| <= tail,
//! ```
//! `p` a polynomial of degree at most 24. The bit speed is handled alike: its fast part is
//! bounded, its polynomial part certified by its Bernstein coefficients (see
//! [`Speed::floor`]).
//!
//! [`StepFunction::first_negative`] decides where `g` is first provably negative by
//! subdivision, every piece by one of two proofs: the Bernstein hull of `p` on the piece
//! beats the transients' envelope there, or the values at the piece's ends beat a bound
//! of `|g'|` over it. Nothing is sampled.

use super::basis::NODES;
use super::colloc::NodeData;
use super::integrals::particular;
use super::level::Rule;
use super::modal::ModalPhase;
use crate::charmat::C64;

/// Modes with `|mu| > MU_SPLIT` are written as transient plus polynomial.
pub const MU_SPLIT: f64 = 2.0;

/// Degree of the Taylor polynomials of the slow modes; with `|mu| <= 2` the remainder of
/// a unit coefficient is below `2 * 2^25 / 25! ~ 4e-18`.
pub const TAYLOR: usize = 24;

/// Coefficients of a polynomial of degree at most `DEG`.
pub const DEG: usize = 31;

/// `2 * 2^(TAYLOR+1) / (TAYLOR+1)!`: the Taylor remainder per unit coefficient.
fn taylor_tail() -> f64 {
    let mut f = 2.0;
    for k in 1..=TAYLOR + 1 {
        f *= 2.0 / k as f64;
    }
    f
}

/// A fast mode of a level: index, `mu`, and `H r vp P_l(0)`, `H r vq P_l(0)`.
#[derive(Debug, Clone)]
struct Fast {
    k: usize,
    mu: C64,
    mu_abs: f64,
    r: C64,
    rp0: [C64; NODES],
    rq0: [C64; NODES],
    /// Rounding bound of the particular solutions (sum of term magnitudes) times
    /// `H |r| (|vp| + |vq|)`.
    abs: f64,
}

/// A slow mode of a level: its Taylor coefficients.
#[derive(Debug, Clone)]
struct Slow {
    k: usize,
    /// `r (-mu)^n / n!`.
    free: [C64; TAYLOR + 1],
    /// `H r vp [z^n] e_l(z)`, per l.
    tp: [[C64; TAYLOR + 1]; NODES],
    /// `H r vq [z^n] e_l(z)`.
    tq: [[C64; TAYLOR + 1]; NODES],
    /// `|r|` and `H |r| sum_p |L[p, l]| p!` per l (for the remainder).
    r_abs: f64,
    e_abs: [f64; NODES],
}

/// The level data of the split (built with the level's weights).
#[derive(Debug, Clone)]
pub struct SplitLevel {
    fast: Vec<Fast>,
    slow: Vec<Slow>,
    /// `H Re sum_fast r vp P_l`, coefficients `pp[l][p]`.
    pp: [[f64; NODES]; NODES],
    /// `H Re sum_fast r vq P_l`.
    pq: [[f64; NODES]; NODES],
}

impl SplitLevel {
    /// The split of the modes of `modal` for steps of `h` sectors.
    pub fn new(rule: &Rule, modal: &ModalPhase, h: f64) -> Self {
        let zero = C64::new(0.0, 0.0);
        let mut fast = Vec::new();
        let mut slow = Vec::new();
        let mut pp = [[0.0; NODES]; NODES];
        let mut pq = [[0.0; NODES]; NODES];
        for k in 0..modal.len() {
            let mu = modal.lambda[k] * h;
            let (r, vp, vq) = (modal.r[k], modal.vp[k], modal.vq[k]);
            if mu.norm() > MU_SPLIT {
                let part = particular(mu, &rule.five);
                let mut f = Fast {
                    k,
                    mu,
                    mu_abs: mu.norm(),
                    r,
                    rp0: [zero; NODES],
                    rq0: [zero; NODES],
                    abs: part.abs * h * r.norm() * (vp.norm() + vq.norm()),
                };
                for l in 0..NODES {
                    f.rp0[l] = r * vp * part.pc[l][0] * h;
                    f.rq0[l] = r * vq * part.pc[l][0] * h;
                    for p in 0..NODES {
                        pp[l][p] += (r * vp * part.pc[l][p]).re * h;
                        pq[l][p] += (r * vq * part.pc[l][p]).re * h;
                    }
                }
                fast.push(f);
            } else {
                let mut s = Slow {
                    k,
                    free: [zero; TAYLOR + 1],
                    tp: [[zero; TAYLOR + 1]; NODES],
                    tq: [[zero; TAYLOR + 1]; NODES],
                    r_abs: r.norm(),
                    e_abs: [0.0; NODES],
                };
                // (-mu)^n / n!
                let mut pw = [zero; TAYLOR + 1];
                pw[0] = C64::new(1.0, 0.0);
                for n in 1..=TAYLOR {
                    pw[n] = pw[n - 1] * (-mu) / n as f64;
                }
                for n in 0..=TAYLOR {
                    s.free[n] = r * pw[n];
                }
                for l in 0..NODES {
                    let mut e_abs = 0.0;
                    let mut fact = 1.0; // p!
                    for p in 0..NODES {
                        if p > 0 {
                            fact *= p as f64;
                        }
                        let c = rule.five.coef[l][p] * fact;
                        e_abs += c.abs();
                        // [z^m] += c (-mu)^(m-p-1) / m!, m = n + p + 1.
                        // (-mu)^n / m! = pw[n] n! / m!.
                        let mut ratio = 1.0; // n! / m! built up from n = 0
                        for m in p + 1..=TAYLOR {
                            let n = m - p - 1;
                            if n == 0 {
                                ratio = 1.0;
                                for q in 1..=m {
                                    ratio /= q as f64;
                                }
                            } else {
                                ratio *= n as f64 / m as f64;
                            }
                            let t = pw[n] * (c * ratio) * h;
                            s.tp[l][m] += r * vp * t;
                            s.tq[l][m] += r * vq * t;
                        }
                    }
                    s.e_abs[l] = h * r.norm() * e_abs;
                }
                slow.push(s);
            }
        }
        SplitLevel { fast, slow, pp, pq }
    }
}

/// A switching function on one step in the split form, oriented (`sign`) so that the
/// event is a fall through zero.
#[derive(Debug, Clone)]
pub struct StepFunction {
    /// Polynomial coefficients in `z` (sign applied).
    p: [f64; DEG + 1],
    degree: usize,
    /// Transients (sign applied).
    modes: Vec<Term>,
    /// Taylor remainders plus the rounding bound of the representation.
    tail: f64,
    /// The subdivision's stack (kept, so that a search allocates nothing).
    stack: Vec<(f64, f64, [f64; DEG + 1])>,
}

/// One transient `Re(rho exp(-mu z))` with the magnitudes its bounds use.
#[derive(Debug, Clone, Copy)]
struct Term {
    rho: C64,
    mu: C64,
    /// `|rho|`, `|rho mu|`, `|rho| |mu|^2`.
    a0: f64,
    a1: f64,
    a2: f64,
}

/// Bernstein coefficients (degree `d`) of the monomial coefficients `p`.
fn to_bernstein(p: &[f64], d: usize, out: &mut [f64]) {
    // b_i = sum_{j <= i} C(i, j) / C(d, j) p_j.
    for i in 0..=d {
        let mut acc = 0.0;
        let mut cij = 1.0; // C(i, j)
        let mut cdj = 1.0; // C(d, j)
        for (j, &pj) in p.iter().enumerate().take(i + 1) {
            if j > 0 {
                cij *= (i + 1 - j) as f64 / j as f64;
                cdj *= (d + 1 - j) as f64 / j as f64;
            }
            acc += cij / cdj * pj;
        }
        out[i] = acc;
    }
}

/// Outcome of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Search {
    /// No point of the step is provably negative.
    Clear,
    /// The first provably negative point lies in `[a, b]` (step fractions), `g(b) < 0`.
    Crossing(f64, f64),
    /// The budget of evaluations was used up before a decision (the step is refused).
    Undecided,
}

/// The band around zero, relative to the size of the terms, in which the function that
/// has just fired may restart (see [`StepFunction::first_negative`]).
pub const RESTART: f64 = 1e-9;

/// Evaluations allowed per search.
const BUDGET: usize = 20_000;

impl StepFunction {
    /// An empty function (workspace for [`StepFunction::set_contact`]).
    pub fn new() -> Self {
        StepFunction {
            p: [0.0; DEG + 1],
            degree: 0,
            modes: Vec::new(),
            tail: 0.0,
            stack: Vec::with_capacity(64),
        }
    }

    /// Makes this the contact function `x + a1` of a step, times `sign` (+1 cutting, -1
    /// interrupted): from the start's `x0`, the modal surface at the start `c0`, the
    /// node data, the level's split and the step length `h`. Allocation-free after the
    /// first call with as many modes.
    #[allow(clippy::too_many_arguments)] // the step's data, one by one
    pub fn set_contact(
        &mut self,
        rule: &Rule,
        split: &SplitLevel,
        h: f64,
        x0: f64,
        c0: &[C64],
        data: &[NodeData; NODES],
        sign: f64,
    ) {
        let eps = f64::EPSILON;
        let mut p = [0.0; DEG + 1];
        // x(z) = x0 + H sum_i f_x,i int_0^z l_i.
        p[0] = x0;
        for (i, d) in data.iter().enumerate() {
            for (q, &c) in rule.five.coef[i].iter().enumerate() {
                p[q + 1] += h * d.f[0] * c / (q + 1) as f64;
            }
        }
        for (l, d) in data.iter().enumerate() {
            for q in 0..NODES {
                p[q] += d.s1 * split.pp[l][q] + d.s2 * split.pq[l][q];
            }
        }
        let mut tail = 0.0;
        let ttail = taylor_tail();
        for s in &split.slow {
            let ck = c0[s.k];
            for n in 0..=TAYLOR {
                let mut acc = s.free[n] * ck;
                for (l, d) in data.iter().enumerate() {
                    acc += s.tp[l][n] * d.s1 + s.tq[l][n] * d.s2;
                }
                p[n] += acc.re;
            }
            let forcing: f64 = (0..NODES)
                .map(|l| s.e_abs[l] * (data[l].s1.abs() + data[l].s2.abs()))
                .sum();
            tail += ttail * (s.r_abs * (ck.re.abs() + ck.im.abs()) + forcing);
        }
        self.modes.clear();
        let mut rho_abs = 0.0;
        for f in &split.fast {
            let mut rho = C64::new(0.0, 0.0);
            let mut g = 0.0f64;
            for (l, d) in data.iter().enumerate() {
                rho += f.rp0[l] * d.s1 + f.rq0[l] * d.s2;
                g = g.max(d.s1.abs() + d.s2.abs());
            }
            let rho = sign * (f.r * c0[f.k] - rho);
            let r_abs = rho.re.abs() + rho.im.abs();
            rho_abs += r_abs;
            // Rounding of the particular solutions and of A.
            tail += 32.0 * eps * (f.abs * g + r_abs);
            // |re| + |im| >= |rho|: an upper bound is all the envelopes need, and it
            // costs no square root.
            let (a0, m) = (rho.re.abs() + rho.im.abs(), f.mu_abs);
            self.modes.push(Term {
                rho,
                mu: f.mu,
                a0,
                a1: a0 * m,
                a2: a0 * m * m,
            });
        }
        let degree = if split.slow.is_empty() { NODES } else { TAYLOR };
        for c in p.iter_mut().take(degree + 1) {
            *c *= sign;
        }
        let sum_p: f64 = p.iter().map(|c| c.abs()).sum();
        tail += 8.0 * (degree + 2) as f64 * eps * sum_p + 8.0 * eps * rho_abs;
        self.p = p;
        self.degree = degree;
        self.tail = tail;
    }
}

impl Default for StepFunction {
    fn default() -> Self {
        Self::new()
    }
}

impl StepFunction {
    /// `g(z)` (the split form, without the remainder).
    pub fn eval(&self, z: f64) -> f64 {
        self.eval2(z).0
    }

    /// `g(z)` and `g'(z)`.
    fn eval2(&self, z: f64) -> (f64, f64) {
        let (mut v, mut d) = (0.0, 0.0);
        for &c in self.p[..=self.degree].iter().rev() {
            d = d * z + v;
            v = v * z + c;
        }
        for t in &self.modes {
            let e = t.rho * (-t.mu * z).exp();
            v += e.re;
            d -= (t.mu * e).re;
        }
        (v, d)
    }

    /// Bounds on `[lo, hi]` of `|g - p|` (with the remainder), `|(g - p)'|` and
    /// `|(g - p)''|`.
    fn envelopes(&self, lo: f64, hi: f64) -> (f64, f64, f64) {
        let (mut e0, mut e1, mut e2) = (self.tail, 0.0, 0.0);
        for t in &self.modes {
            let at = if t.mu.re >= 0.0 { lo } else { hi };
            let f = (-t.mu.re * at).exp();
            e0 += t.a0 * f;
            e1 += t.a1 * f;
            e2 += t.a2 * f;
        }
        (e0, e1, e2)
    }

    /// The bound on the whole step: `p`'s Bernstein minimum minus the envelope. Positive
    /// proves `g > 0` on [0, 1].
    pub fn margin(&self) -> f64 {
        let mut b = [0.0; DEG + 1];
        to_bernstein(&self.p, self.degree, &mut b);
        let min = b[..=self.degree]
            .iter()
            .fold(f64::INFINITY, |m, &x| m.min(x));
        min - self.envelopes(0.0, 1.0).0
    }

    /// The magnitude of the function's terms (for relative bounds).
    fn size(&self) -> f64 {
        let p: f64 = self.p[..=self.degree].iter().map(|c| c.abs()).sum();
        p + self.modes.iter().map(|t| t.a0).sum::<f64>()
    }

    /// Where `g` is first provably negative (below `-noise`) on [0, 1], bracketed to
    /// `tol` (a step fraction), or `Clear`.
    ///
    /// `noise` is the remainder and rounding bound; with `just_fired` (the step right
    /// after this function's event) it is at least `RESTART` times the size of the
    /// function's terms: the restart state comes from the dense output of the step
    /// before, whose evaluation of the surface agrees with this split form to about
    /// 1e-11 relative (measured at N = 64), so the function starts within that band of
    /// zero, on either side. A dip that small is a touch.
    ///
    /// Subdivision, left first. A piece is cleared by either proof: the Bernstein hull of
    /// `p` less the transients' envelope, or the concave bound
    /// `g(lo) + g'(lo) s - L2 s^2 / 2` at both ends, `L2` a bound of `|g''|` (from `p`'s
    /// second differences and the transients). A piece on which `g' < 0` is proved (by
    /// `g'(lo) + L2 w < 0`) holds at most one zero, located by the Illinois method on
    /// the bracket.
    pub fn first_negative(&mut self, tol: f64, just_fired: bool) -> Search {
        let mut stack = std::mem::take(&mut self.stack);
        let found = self.search(&mut stack, tol, just_fired);
        self.stack = stack;
        found
    }

    /// [`StepFunction::first_negative`] with its stack.
    fn search(
        &self,
        stack: &mut Vec<(f64, f64, [f64; DEG + 1])>,
        tol: f64,
        just_fired: bool,
    ) -> Search {
        let d = self.degree;
        let mut b0 = [0.0; DEG + 1];
        to_bernstein(&self.p, d, &mut b0);
        stack.clear();
        stack.push((0.0, 1.0, b0));
        let mut evals = 0usize;
        let noise = if just_fired {
            self.tail.max(RESTART * self.size())
        } else {
            self.tail
        };
        while let Some((lo, hi, b)) = stack.pop() {
            evals += 1;
            if evals > BUDGET {
                return Search::Undecided;
            }
            let w = hi - lo;
            let (e0, _, e2) = self.envelopes(lo, hi);
            let min = b[..=d].iter().fold(f64::INFINITY, |m, &x| m.min(x));
            if min - e0 > -noise {
                continue;
            }
            let (g, dg) = self.eval2(lo);
            if g < -noise {
                return Search::Crossing(lo, lo);
            }
            let mut p2 = 0.0f64;
            for i in 0..d.saturating_sub(1) {
                p2 = p2.max((b[i + 2] - 2.0 * b[i + 1] + b[i]).abs());
            }
            let l2 = p2 * (d * d.saturating_sub(1)) as f64 / (w * w) + e2;
            if g + dg * w - 0.5 * l2 * w * w > -noise {
                continue; // the concave bound clears the piece
            }
            if dg + l2 * w < 0.0 {
                // Decreasing on the piece: one zero at most.
                let gh = self.eval(hi);
                if gh >= -noise {
                    continue;
                }
                return self.illinois(lo, g + noise, hi, gh + noise, noise, tol);
            }
            if w <= tol {
                if self.eval(hi) < -noise {
                    return Search::Crossing(lo, hi);
                }
                continue; // within the band over a piece of width tol: a touch
            }
            let (l, r) = split_half(&b, d);
            let mid = 0.5 * (lo + hi);
            stack.push((mid, hi, r));
            stack.push((lo, mid, l));
        }
        Search::Clear
    }

    /// The zero of the decreasing `f = g + noise` in `[a, b]` (`fa >= 0 > fb`), bracketed
    /// to `tol`.
    fn illinois(
        &self,
        mut a: f64,
        mut fa: f64,
        mut b: f64,
        mut fb: f64,
        noise: f64,
        tol: f64,
    ) -> Search {
        let mut side = 0i8;
        for _ in 0..200 {
            if b - a <= tol {
                break;
            }
            let mut z = b - fb * (b - a) / (fb - fa);
            if !(z > a && z < b) {
                z = 0.5 * (a + b);
            }
            let fz = self.eval(z) + noise;
            if fz < 0.0 {
                b = z;
                fb = fz;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = z;
                fa = fz;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        // Illinois can stall one end far from the zero: finish by bisection.
        while b - a > tol {
            let z = 0.5 * (a + b);
            if !(z > a && z < b) {
                break;
            }
            if self.eval(z) + noise < 0.0 {
                b = z;
            } else {
                a = z;
            }
        }
        Search::Crossing(a, b)
    }
}

/// De Casteljau at 1/2.
fn split_half(b: &[f64; DEG + 1], d: usize) -> ([f64; DEG + 1], [f64; DEG + 1]) {
    let mut w = *b;
    let mut left = [0.0; DEG + 1];
    let mut right = [0.0; DEG + 1];
    left[0] = w[0];
    right[d] = w[d];
    for r in 1..=d {
        for i in 0..=d - r {
            w[i] = 0.5 * (w[i] + w[i + 1]);
        }
        left[r] = w[0];
        right[d - r] = w[d - r];
    }
    (left, right)
}

/// The bit speed of a step split like its contact function: `Omega0 + w(z)` (rad/s) is
/// the polynomial `q` (monomial coefficients in `z`) plus a transient part whose size is
/// at most `bound`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Speed {
    /// Polynomial part.
    pub q: [f64; DEG + 1],
    /// Bound of the transient part and of the remainders (rad/s).
    pub bound: f64,
}

impl Speed {
    /// The bit speed of a step from its start's `x0`, `w0` (and `Omega0`), node data,
    /// `beta_w` (1/s^2 per metre of `a1`) and the step's contact function with sign +1
    /// (its transients are those of `a1`):
    /// `Omega0 + w(0) + H int (q_w + beta_w tau p_a1)` plus
    /// `H |beta_w| max tau sum_k |rho_k| int_0^1 |exp(-mu_k z)|`.
    #[allow(clippy::too_many_arguments)] // the step's data, one by one
    pub fn new(
        rule: &Rule,
        h: f64,
        omega0: f64,
        x0: f64,
        w0: f64,
        beta_w: f64,
        data: &[NodeData; NODES],
        contact: &StepFunction,
    ) -> Self {
        let mut q = [0.0; DEG + 1];
        q[0] = omega0 + w0;
        let mut tau = [0.0; NODES];
        for (i, d) in data.iter().enumerate() {
            for (p, &c) in rule.five.coef[i].iter().enumerate() {
                q[p + 1] += h * d.f[3] * c / (p + 1) as f64;
                tau[p] += d.tau * c;
            }
        }
        let mut bound = 0.0;
        if beta_w != 0.0 {
            // The a1 part of the contact polynomial: p minus x(z).
            let mut pa = contact.p;
            pa[0] -= x0;
            for (i, d) in data.iter().enumerate() {
                for (p, &c) in rule.five.coef[i].iter().enumerate() {
                    pa[p + 1] -= h * d.f[0] * c / (p + 1) as f64;
                }
            }
            for (i, &t) in tau.iter().enumerate() {
                for (j, &a) in pa.iter().enumerate().take(contact.degree + 1) {
                    let k = i + j + 1;
                    if k <= DEG {
                        q[k] += h * beta_w * t * a / k as f64;
                    }
                }
            }
            let mut tb = [0.0; DEG + 1];
            to_bernstein(&tau, NODES - 1, &mut tb);
            let tau_max = tb[..NODES].iter().fold(0.0f64, |m, &x| m.max(x.abs()));
            let mut fast = 0.0;
            for t in &contact.modes {
                let a = t.mu.re;
                let integral = if a.abs() < 1e-12 {
                    1.0
                } else {
                    -(-a).exp_m1() / a
                };
                fast += t.a0 * integral;
            }
            bound = h * beta_w.abs() * tau_max * (fast + contact.tail);
        }
        let sum: f64 = q.iter().map(|c| c.abs()).sum();
        bound += 8.0 * (DEG + 2) as f64 * f64::EPSILON * sum;
        Speed { q, bound }
    }

    /// A lower bound over the step: the Bernstein minimum of `q` less `bound`.
    pub fn floor(&self) -> f64 {
        let mut b = [0.0; DEG + 1];
        to_bernstein(&self.q, DEG, &mut b);
        b.iter().fold(f64::INFINITY, |m, &x| m.min(x)) - self.bound
    }

    /// The polynomial part at `z` (within `bound` of the dense output's bit speed).
    pub fn at(&self, z: f64) -> f64 {
        self.q.iter().rev().fold(0.0, |acc, &c| acc * z + c)
    }
}
