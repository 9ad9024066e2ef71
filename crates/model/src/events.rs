//! Events: zeros of affine switching functions, found exactly on each step's dense
//! output and located to the event tolerance.
//!
//! # Switching functions
//! Every switching function is affine in the state, `g(y) = c + sum_j w_j y_j`
//! ([`Affine`]). On one step the dense output of each component is a polynomial in the
//! step fraction theta, so `g` is one too, of degree 4 (5(4)) or 7 (8(5,3)). The locator
//! converts it to Bernstein form with a certified bound of its rounding error
//! ([`crate::bernstein`]) and decides by proofs alone: a step is clear when the bound
//! proves `g` on its side over the whole step; otherwise subdivision finds the first
//! place where `g` is provably on the other side and brackets it to the event tolerance.
//! Nothing is sampled.
//!
//! # The polynomial and its error bound
//! The polynomial of a step is the exact one of the stored dense-output data: with
//! `gA = g(y0)`, `gB = g(y1)` and `G_k = w . r_k` computed exactly from the f64 numbers
//! the integrator stored, `P(theta) = (1 - theta) gA + theta gB + theta (1 - theta)
//! Q(theta)` ([`crate::bernstein`]). Its Bernstein coefficients are computed in f64 with
//! the bound `err = 16 eps s`, `s = |c| + sum_j |w_j| (|y0_j| + |y1_j| + sum_k |r_kj|)`
//! (the derivation is at [`Bernstein::from_nested`]; it holds for forms of up to
//! [`MAX_TERMS`] terms), and every subdivision adds `3 d eps` times the largest
//! coefficient involved. For `g_c = a1 + x` at a chip of 1 mm, `err` is about 1e-17 m;
//! for `g_s = Omega0 + w` about `1e-14 Omega0`. A step is first tried with the cheap
//! bound `P >= min(gA, gB) - sum |G_k| / 4 > err` (proved at [`crate::bernstein::clears`]);
//! only steps it does not clear run the Bernstein search.
//!
//! # Sides
//! Each function has a side, `+1` or `-1`, the sign it has been seen to have. An event
//! is the function becoming **provably** of the other sign: the first such place in the
//! step, located as the end of a bracket of width `event_tol` (in time) whose start is
//! not provably on the other side. The direction of an event is the new side (+1
//! rising, -1 falling). A function whose reported direction is filtered out
//! ([`EventLocator::set_direction`]) changes side silently there and is watched for the
//! next crossing (within the same step too).
//!
//! # The rules
//! - **Crossing.** A dip to the other side by more than the certified rounding bound of
//!   the step's polynomial is a crossing and is located, however short it is (a dip
//!   narrower than `event_tol` is located inside itself): no sampled point decides.
//! - **Touch.** A minimum within the rounding bound of zero (a double root within
//!   round-off) is reported as no event: the function stays on its side. That includes
//!   a function that starts exactly at zero and moves to its side (a bit speed that is
//!   exactly 0 at a slip instant, with `w' = 0` and `w'' > 0`: its polynomial starts at 0
//!   with a slope within round-off of 0 and grows). Zero counts as the non-negative side.
//! - **Restart.** An event is placed on the post-crossing side, certified: the state the
//!   run restarts from (the dense output at the event time) gives the fired function a
//!   value provably of its new sign (by more than its own rounding bound,
//!   [`Affine::eval_bound`]); when the bracket end does not yet prove it, the event time
//!   is moved forward by the tolerance, doubling, up to the next event or the step end
//!   (if that fails too, the located time is kept and the rule for values within
//!   round-off below applies). At the restart each function's side is then **read from
//!   its value** at the restart state when it fired or its form changed (the system may
//!   switch phase in `on_event` and hand over new forms, e.g. `-g_c` after a bounce,
//!   which is then provably positive), and kept otherwise. So a function cannot re-fire
//!   at its restart point: it starts provably on its new side, and only a later, genuine
//!   crossing is an event. A bounce followed by a re-contact inside what would have been
//!   the same step is found in the step that starts at the bounce: `-g_c` starts
//!   provably positive there, and its fall back through zero, however soon, is a
//!   crossing. A value within round-off of zero at a restart (or at the start of a run)
//!   gets the side the direction filter arms (+1 for falling-only functions, -1 for
//!   rising-only); with both directions reported it gets, for a function that just fired
//!   with its form unchanged, its post-crossing side, and otherwise the side of its sign.
//! - **Simultaneous events.** Functions whose events lie within `event_tol` of the
//!   earliest fire together, at the latest of their located times.
//! - A system that reverses its motion at an event (a ball bouncing on the function it
//!   fired) makes the function cross back: that is a crossing like any other, so such a
//!   system reports only the falling direction (or puts the state on the surface).

use crate::bernstein::{Bernstein, NESTED_BOUND};

/// Largest number of terms of an [`Affine`] switching function.
pub const MAX_TERMS: usize = 4;

/// An affine switching function `g(y) = offset + sum_k weight_k y[index_k]` (units of g;
/// each weight in units of g per unit of its component).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    offset: f64,
    terms: [(usize, f64); MAX_TERMS],
    len: usize,
}

impl Affine {
    /// `offset + sum weight * y[index]` over `terms`.
    ///
    /// # Panics
    /// With more than [`MAX_TERMS`] terms (a programmer error).
    pub fn new(offset: f64, terms: &[(usize, f64)]) -> Self {
        assert!(terms.len() <= MAX_TERMS, "at most {MAX_TERMS} terms");
        let mut t = [(0, 0.0); MAX_TERMS];
        t[..terms.len()].copy_from_slice(terms);
        Affine {
            offset,
            terms: t,
            len: terms.len(),
        }
    }

    /// A function that never fires (the constant 1): for a switching function that has
    /// no meaning in the current phase of a system.
    pub const fn inactive() -> Self {
        Affine {
            offset: 1.0,
            terms: [(0, 0.0); MAX_TERMS],
            len: 0,
        }
    }

    /// True for a constant function (it can never change sign).
    pub fn is_constant(&self) -> bool {
        self.len == 0
    }

    /// The constant part (units of g).
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The terms `(index, weight)`.
    pub fn terms(&self) -> &[(usize, f64)] {
        &self.terms[..self.len]
    }

    /// `-g`, exactly: f64 rounding is symmetric, so `(-g).eval(y) == -(g.eval(y))` bit
    /// for bit.
    pub fn negated(&self) -> Self {
        let mut a = *self;
        a.offset = -a.offset;
        for t in &mut a.terms[..a.len] {
            t.1 = -t.1;
        }
        a
    }

    /// `g(y)` and the magnitude sum `|offset| + sum |w_j y_j|` of its terms.
    #[inline(always)]
    fn eval_mag(&self, y: &[f64]) -> (f64, f64) {
        let (mut v, mut m) = (self.offset, self.offset.abs());
        for &(j, w) in &self.terms[..self.len] {
            let p = w * y[j];
            v += p;
            m += p.abs();
        }
        (v, m)
    }

    /// `g(y)` (units of g).
    pub fn eval(&self, y: &[f64]) -> f64 {
        self.eval_mag(y).0
    }

    /// `g(y)` as computed in f64 and a bound `e` of its rounding error: the exact value
    /// of `offset + sum w_j y_j` (for the f64 numbers given) lies within `e` of it.
    /// `e = 4 eps (|offset| + sum |w_j y_j|)` covers the at most `2 MAX_TERMS` roundings
    /// (gamma_8 < 4.01 eps).
    pub fn eval_bound(&self, y: &[f64]) -> (f64, f64) {
        let (v, m) = self.eval_mag(y);
        (v, 4.0 * f64::EPSILON * m)
    }

    /// The sign of `g(y)` when provable (+1 or -1), else 0.
    pub fn certain_sign(&self, y: &[f64]) -> i8 {
        let (v, e) = self.eval_bound(y);
        if v > e {
            1
        } else if v < -e {
            -1
        } else {
            0
        }
    }
}

/// A located event of one switching function inside a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Index of the switching function.
    pub index: usize,
    /// The new side: +1 rising (negative to positive), -1 falling.
    pub direction: i8,
    /// Located time (s): the end of the bracket, where the function is provably on the
    /// new side; within `event_tol` (and the rounding bound) of the crossing.
    pub t: f64,
}

/// Entries of one switching input's row in [`StepRows`].
pub const ROW: usize = 8;

/// The dense output of one step for the components the switching functions read
/// ([`EventLocator::inputs`], in that order): per input `[u(t0), u(t1), r3, .., r8]`,
/// the ends and the coefficients of the nested form (see [`crate::bernstein`]), zero
/// past `depth`.
#[derive(Debug, Clone, Copy)]
pub struct StepRows<'a> {
    /// Start of the step (s).
    pub t0: f64,
    /// End of the step (s).
    pub t1: f64,
    /// Coefficients after `r2` in use, 1 ..= 6 (the degree is `depth + 1`).
    pub depth: usize,
    /// One row per switching input.
    pub rows: &'a [[f64; ROW]],
}

/// The step's data were not finite (NaN or infinite coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFiniteStep;

/// Forms, sides and the hits of the last scan; sized once in [`EventLocator::new`], so
/// that scanning never allocates.
#[derive(Debug, Clone)]
pub struct EventLocator {
    forms: Vec<Affine>,
    /// The state components the forms read, without repetition.
    inputs: Vec<usize>,
    /// For each form, the position in `inputs` of each of its terms.
    pos: Vec<[usize; MAX_TERMS]>,
    /// Per input, the magnitude sum of its row in the last scan.
    row_mag: Vec<f64>,
    side: Vec<i8>,
    filter: Vec<i8>,
    /// Time of a silent side change in the last scan (NaN: none).
    flip_t: Vec<f64>,
    /// Whether any `flip_t` is set.
    any_flip: bool,
    hits: Vec<Crossing>,
    /// Side each hit crossed from.
    hit_side: Vec<i8>,
    /// Steps that needed the Bernstein search (not cleared by the cheap bound).
    searched: u64,
}

/// `sum |row_k|`, in a fixed order (a bound: any order would do).
#[inline(always)]
fn magnitude(row: &[f64; ROW]) -> f64 {
    let mut a = [0.0f64; 4];
    for m in 0..4 {
        a[m] = row[m].abs() + row[m + 4].abs();
    }
    (a[0] + a[1]) + (a[2] + a[3])
}

/// [`clears`] for a polynomial `[gA, gB, G_3 .. G_8]` (zero past its depth).
#[inline(always)]
fn clears8(g: &[f64; ROW], err0: f64) -> bool {
    let s = ((g[2].abs() + g[3].abs()) + (g[4].abs() + g[5].abs())) + (g[6].abs() + g[7].abs());
    g[0].min(g[1]) - 0.25 * s > err0
}

/// The side given to a value within round-off of zero (see the module rules).
fn armed_side(filter: i8, v: f64) -> i8 {
    match filter {
        -1 => 1,
        1 => -1,
        _ => {
            if v >= 0.0 {
                1
            } else {
                -1
            }
        }
    }
}

impl EventLocator {
    /// Locator for `n` switching functions, all reporting both directions.
    pub fn new(n: usize) -> Self {
        EventLocator {
            forms: vec![Affine::inactive(); n],
            inputs: Vec::with_capacity(n * MAX_TERMS),
            pos: vec![[0; MAX_TERMS]; n],
            row_mag: Vec::with_capacity(n * MAX_TERMS),
            side: vec![1; n],
            filter: vec![0; n],
            flip_t: vec![f64::NAN; n],
            any_flip: false,
            hits: Vec::with_capacity(n),
            hit_side: Vec::with_capacity(n),
            searched: 0,
        }
    }

    /// Number of switching functions.
    pub fn len(&self) -> usize {
        self.forms.len()
    }

    /// True when there are no switching functions.
    pub fn is_empty(&self) -> bool {
        self.forms.is_empty()
    }

    /// Only report crossings of function `i` in direction `dir` (+1 / -1); 0 reports both.
    /// Crossings in the other direction change its side silently.
    pub fn set_direction(&mut self, i: usize, dir: i8) {
        self.filter[i] = dir;
    }

    /// The current forms.
    pub fn forms(&self) -> &[Affine] {
        &self.forms
    }

    /// The state components the current forms read (each once): the rows of
    /// [`StepRows`] follow this order.
    pub fn inputs(&self) -> &[usize] {
        &self.inputs
    }

    /// Collects `inputs` and the term positions from the forms (allocation-free: the
    /// capacity holds every term of every form).
    fn refresh_inputs(&mut self) {
        self.inputs.clear();
        for (f, pos) in self.forms.iter().zip(&mut self.pos) {
            for (t, &(j, _)) in f.terms().iter().enumerate() {
                pos[t] = match self.inputs.iter().position(|&k| k == j) {
                    Some(p) => p,
                    None => {
                        self.inputs.push(j);
                        self.inputs.len() - 1
                    }
                };
            }
        }
        self.row_mag.clear();
        self.row_mag.resize(self.inputs.len(), 0.0);
    }

    /// The current sides (+1 / -1).
    pub fn sides(&self) -> &[i8] {
        &self.side
    }

    /// Steps so far that needed the Bernstein search of at least one function.
    pub fn searched(&self) -> u64 {
        self.searched
    }

    fn side_of(form: &Affine, y: &[f64], ambiguous: impl FnOnce(f64) -> i8) -> i8 {
        match form.certain_sign(y) {
            0 => ambiguous(form.eval(y)),
            s => s,
        }
    }

    /// Begin a run at state `y` with the forms `form(i)`: each side is read from the
    /// value (see the module rules).
    pub fn start(&mut self, y: &[f64], form: impl Fn(usize) -> Affine) {
        self.searched = 0;
        self.any_flip = false;
        self.flip_t.fill(f64::NAN);
        for i in 0..self.len() {
            let f = form(i);
            let filter = self.filter[i];
            self.side[i] = Self::side_of(&f, y, |v| armed_side(filter, v));
            self.forms[i] = f;
        }
        self.refresh_inputs();
    }

    /// The `k`-th hit of the last scan (sorted by time).
    pub fn hit(&self, k: usize) -> Crossing {
        self.hits[k]
    }

    /// The first `n` hits of the last scan.
    pub fn hits(&self, n: usize) -> &[Crossing] {
        &self.hits[..n]
    }

    /// Scans the step of `rows` for every function; `tol` (s) is the event tolerance.
    /// Returns how many functions fire together (0: none), available via
    /// [`hit`](Self::hit): those within `tol` of the earliest event. Sides are not
    /// changed here; see [`finish_step`](Self::finish_step) and
    /// [`restart`](Self::restart).
    #[inline(always)]
    pub fn scan(&mut self, rows: &StepRows, tol: f64) -> Result<usize, NonFiniteStep> {
        self.hits.clear();
        self.hit_side.clear();
        let data = &rows.rows[..self.inputs.len()];
        for (m, row) in self.row_mag.iter_mut().zip(data) {
            *m = magnitude(row);
        }
        // Almost every step is cleared by the cheap bound; only the others pay for the
        // Bernstein search, out of line.
        let mut clear = true;
        let mut finite = true;
        for i in 0..self.len() {
            if self.forms[i].len == 0 {
                continue;
            }
            let (g, err0) = self.polynomial(i, data);
            finite &= err0.is_finite();
            clear &= clears8(&g, err0);
        }
        if !finite {
            return Err(NonFiniteStep);
        }
        if clear {
            return Ok(0);
        }
        self.searched += 1;
        Ok(self.search(rows, tol))
    }

    /// Function `i`'s polynomial on the step, oriented by its side: `[gA, gB, G_3 ..
    /// G_8]` (zero past the depth) and the bound `err0` of [`Bernstein::from_nested`].
    /// One pass over the terms; `|w|` times the magnitude sum of the term's row is the
    /// sum of the magnitudes of its products (up to the rounding of the sums, which the
    /// margin of `NESTED_BOUND` covers).
    #[inline(always)]
    fn polynomial(&self, i: usize, data: &[[f64; ROW]]) -> ([f64; ROW], f64) {
        let f = &self.forms[i];
        let mut g = [0.0; ROW];
        g[0] = f.offset;
        g[1] = f.offset;
        let mut mag = 2.0 * f.offset.abs();
        let pos = &self.pos[i];
        for t in 0..f.len {
            let (p, w) = (pos[t], f.terms[t].1);
            let row = &data[p];
            for k in 0..ROW {
                g[k] += w * row[k];
            }
            mag += w.abs() * self.row_mag[p];
        }
        let s = f64::from(self.side[i]);
        for x in &mut g {
            *x *= s;
        }
        (g, NESTED_BOUND * f64::EPSILON * mag)
    }

    /// The Bernstein search of every function the cheap bound did not clear.
    #[inline(never)]
    fn search(&mut self, rows: &StepRows, tol: f64) -> usize {
        let (t0, t1) = (rows.t0, rows.t1);
        let data = &rows.rows[..self.inputs.len()];
        let h = t1 - t0;
        let tol_theta = tol / h;
        let depth = rows.depth.clamp(1, 6);
        for i in 0..self.len() {
            if self.forms[i].len == 0 {
                continue;
            }
            let (g, err0) = self.polynomial(i, data);
            if clears8(&g, err0) {
                continue;
            }
            let mut sigma = self.side[i];
            let mut p = Bernstein::from_nested(g[0], g[1], &g[2..2 + depth], err0);
            while let Some((_, b)) = p.first_negative(tol_theta) {
                let t = if b >= 1.0 { t1 } else { (t0 + b * h).min(t1) };
                let direction = -sigma;
                let wanted = self.filter[i];
                if wanted == 0 || wanted == direction {
                    self.hits.push(Crossing {
                        index: i,
                        direction,
                        t,
                    });
                    self.hit_side.push(sigma);
                    break;
                }
                // Filtered out: the function is on the other side from here on.
                self.flip_t[i] = t;
                self.any_flip = true;
                sigma = -sigma;
                if b >= 1.0 {
                    break;
                }
                let (_, right) = p.split_at((b - p.lo) / (p.hi - p.lo));
                p = right.negated();
            }
        }
        if self.hits.is_empty() {
            return 0;
        }
        // Sort hits (and their sides) by time: at most a handful, insertion sort.
        for k in 1..self.hits.len() {
            let mut j = k;
            while j > 0 && self.hits[j].t < self.hits[j - 1].t {
                self.hits.swap(j, j - 1);
                self.hit_side.swap(j, j - 1);
                j -= 1;
            }
        }
        let t_first = self.hits[0].t;
        self.hits
            .iter()
            .take_while(|c| c.t - t_first <= tol)
            .count()
    }

    /// The time of the first hit after the `n` that fire together (s), if any.
    pub fn next_hit_after(&self, n: usize) -> Option<f64> {
        self.hits.get(n).map(|c| c.t)
    }

    /// True when the state `y` is provably on the post-crossing side of each of the
    /// first `n` hits (for the forms they fired in): the restart certificate.
    pub fn certified(&self, n: usize, y: &[f64]) -> bool {
        (0..n).all(|k| {
            let i = self.hits[k].index;
            self.forms[i].certain_sign(y) == -self.hit_side[k]
        })
    }

    /// Ends a step without events, or the part of a step before an event at `t_cut`
    /// (s): silent side changes up to `t_cut` are committed.
    pub fn finish_step(&mut self, t_cut: f64) {
        if !std::mem::take(&mut self.any_flip) {
            return;
        }
        for i in 0..self.len() {
            if self.flip_t[i] <= t_cut {
                self.side[i] = -self.side[i];
            }
            self.flip_t[i] = f64::NAN;
        }
    }

    /// Restart after the first `n_fired` hits fired, at state `y`, with the forms
    /// `form(i)` the system has now: fired functions and functions whose form changed
    /// take their side from their value; the others keep theirs (module rules).
    pub fn restart(&mut self, y: &[f64], n_fired: usize, form: impl Fn(usize) -> Affine) {
        for i in 0..self.len() {
            let f = form(i);
            let same = f == self.forms[i];
            let filter = self.filter[i];
            let fired = (0..n_fired).find(|&k| self.hits[k].index == i);
            if let Some(k) = fired {
                let before = self.hit_side[k];
                self.side[i] = Self::side_of(&f, y, |v| {
                    if filter == 0 && same {
                        -before
                    } else {
                        armed_side(filter, v)
                    }
                });
            } else if !same {
                self.side[i] = Self::side_of(&f, y, |v| armed_side(filter, v));
            }
            self.forms[i] = f;
        }
        self.refresh_inputs();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rows of a "step" whose dense output is given by the ends y0, y1 and the
    /// nested coefficients r (one Vec per coefficient), for the locator's inputs.
    fn rows(loc: &EventLocator, y0: &[f64], y1: &[f64], r: &[Vec<f64>]) -> Vec<[f64; ROW]> {
        loc.inputs()
            .iter()
            .map(|&j| {
                let mut row = [0.0; ROW];
                row[0] = y0[j];
                row[1] = y1[j];
                for (k, rk) in r.iter().enumerate() {
                    row[2 + k] = rk[j];
                }
                row
            })
            .collect()
    }

    fn scan(loc: &mut EventLocator, y0: &[f64], y1: &[f64], r: &[Vec<f64>]) -> usize {
        let rows = rows(loc, y0, y1, r);
        let step = StepRows {
            t0: 0.0,
            t1: 1.0,
            depth: r.len(),
            rows: &rows,
        };
        loc.scan(&step, 1e-12).unwrap()
    }

    #[test]
    fn affine_negation_is_exact_and_bounds_hold() {
        let f = Affine::new(0.3, &[(0, 1.0), (2, -0.7)]);
        let y = [0.1, 5.0, 1e-3];
        assert_eq!(f.negated().eval(&y), -f.eval(&y));
        let (v, e) = f.eval_bound(&y);
        assert!((v - (0.3 + 0.1 - 0.7e-3)).abs() <= e);
        assert_eq!(Affine::inactive().certain_sign(&y), 1);
    }

    #[test]
    fn earliest_crossing_wins_and_a_dip_inside_the_step_is_found() {
        // g0 = y[0] = (theta - 0.4)(theta - 0.6) on [0, 1]: ends positive, dips between.
        // Nested: y0 = 0.24, y1 = 0.24, Q = -1. g1 = 0.7 - y[1] with y[1] = theta.
        let y0 = [0.24, 0.0];
        let y1 = [0.24, 1.0];
        let r = vec![vec![-1.0, 0.0]];
        let mut loc = EventLocator::new(2);
        loc.start(&y0, |i| {
            if i == 0 {
                Affine::new(0.0, &[(0, 1.0)])
            } else {
                Affine::new(0.7, &[(1, -1.0)])
            }
        });
        let n = scan(&mut loc, &y0, &y1, &r);
        assert_eq!(n, 1);
        let c = loc.hit(0);
        assert_eq!((c.index, c.direction), (0, -1));
        assert!((c.t - 0.4).abs() <= 2e-12, "{}", c.t);
        assert_eq!(
            loc.next_hit_after(1).map(|t| (t - 0.7).abs() < 1e-11),
            Some(true)
        );
    }

    #[test]
    fn a_touch_within_round_off_is_no_event_and_zero_is_nonnegative() {
        // y = (theta - 1/2)^2 exactly, and y = theta^2 (starts at 0 with zero slope).
        let mut loc = EventLocator::new(1);
        let f = |_| Affine::new(0.0, &[(0, 1.0)]);
        for (y0, y1, q) in [(0.25, 0.25, -1.0), (0.0, 1.0, -1.0)] {
            loc.start(&[y0], f);
            assert_eq!(loc.sides(), &[1]);
            let r = vec![vec![q]];
            assert_eq!(scan(&mut loc, &[y0], &[y1], &r), 0);
        }
        // theta^2 - 1e-12 theta: a dip of 2.5e-25 below zero, within round-off.
        loc.start(&[0.0], f);
        let r = vec![vec![-1.0]];
        assert_eq!(scan(&mut loc, &[0.0], &[1.0 - 1e-12], &r), 0);
    }

    #[test]
    fn restart_reads_sides_from_values_so_nothing_refires() {
        // g = y[0] falls through zero at 0.3 (y = 0.3 - theta); the event is certified on
        // the post-crossing side, and a restart there with the same form sees side -1.
        let mut loc = EventLocator::new(1);
        let f = |_| Affine::new(0.0, &[(0, 1.0)]);
        loc.start(&[0.3], f);
        let r = vec![vec![0.0]];
        assert_eq!(scan(&mut loc, &[0.3], &[-0.7], &r), 1);
        let t = loc.hit(0).t;
        let y_star = [0.3 - t];
        assert!(
            t >= 0.3 && t - 0.3 < 1e-11 && loc.certified(1, &y_star),
            "{t}"
        );
        loc.restart(&y_star, 1, f);
        assert_eq!(loc.sides(), &[-1]);
        // A restart state within round-off of zero: both directions reported, same form:
        // the post-crossing side.
        loc.start(&[0.3], f);
        scan(&mut loc, &[0.3], &[-0.7], &r);
        loc.restart(&[0.0], 1, f);
        assert_eq!(loc.sides(), &[-1]);
        // A phase-oriented system hands over -g: provably positive at the restart.
        loc.start(&[0.3], f);
        scan(&mut loc, &[0.3], &[-0.7], &r);
        loc.restart(&y_star, 1, |_| Affine::new(0.0, &[(0, -1.0)]));
        assert_eq!(loc.sides(), &[1]);
    }

    #[test]
    fn filtered_direction_changes_side_silently_within_the_step() {
        // Rising only; y = (theta - 0.2)(theta - 0.7): the fall at 0.2 is silent, the
        // rise at 0.7 is reported.
        let y0 = [0.14];
        let y1 = [0.24];
        let r = vec![vec![-1.0]];
        let mut loc = EventLocator::new(1);
        loc.set_direction(0, 1);
        loc.start(&y0, |_| Affine::new(0.0, &[(0, 1.0)]));
        assert_eq!(loc.sides(), &[1]);
        assert_eq!(scan(&mut loc, &y0, &y1, &r), 1);
        let c = loc.hit(0);
        assert_eq!(c.direction, 1);
        assert!((c.t - 0.7).abs() < 2e-12, "{}", c.t);
        // Without the rise (y ends below zero), the fall alone is committed at step end.
        let y1 = [-0.06];
        let r = vec![vec![-0.7]];
        loc.start(&y0, |_| Affine::new(0.0, &[(0, 1.0)]));
        assert_eq!(scan(&mut loc, &y0, &y1, &r), 0);
        loc.finish_step(1.0);
        assert_eq!(loc.sides(), &[-1]);
    }
}
