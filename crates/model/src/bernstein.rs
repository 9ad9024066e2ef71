//! Polynomials on a step in Bernstein form with a certified bound of their rounding
//! error, and the search for the first point where one is provably negative: the root
//! isolation behind [`crate::events`].
//!
//! # The polynomial of a step
//! On one step the dense output of both Dormand-Prince pairs has the form
//! `u(theta) = (1 - theta) y0 + theta y1 + theta (1 - theta) Q(theta)` (exactly so for the
//! exact coefficients; `crate::integrate` stores it with `r2 = fl(y1 - y0)`, which differs
//! by rounding only), where `Q` is the nested form `r3 + theta (r4 + theta1 (r5 + ...))`
//! of degree `d - 2` (`d = 4` for 5(4), 7 for 8(5,3)). An affine function
//! `g(y) = c + w.y` of it is a polynomial of the same form with the coefficients
//! `gA = g(y0)`, `gB = g(y1)`, `G_k = w.r_k`. [`Bernstein::from_nested`] converts it to
//! Bernstein form, `P(theta) = sum_i b_i B_{i,d}(theta)` with
//! `B_{i,d} = C(d, i) theta^i (1 - theta)^(d - i)`:
//!
//! - `b_0 = gA`, `b_d = gB` (the ends of the step, exactly);
//! - `b_i = ((d - i) gA + i gB) / d + kappa_i q_{i-1}`, with `kappa_i = i (d - i) / (d (d - 1))`,
//!   since `theta (1 - theta) B_{j,d-2} = C(d-2, j) / C(d, j+1) B_{j+1,d}`;
//! - `q` are the Bernstein coefficients of `Q` (degree `m = d - 2`): the `j`-th nested
//!   coefficient multiplies `theta^a (1 - theta)^b` with `a = ceil(j/2)`, `b = floor(j/2)`,
//!   whose Bernstein coefficients are `C(m - a - b, i - a) / C(m, i)` for `a <= i <= m - b`
//!   (and 0 elsewhere): all in [0, 1].
//!
//! # What is proved
//! A [`Bernstein`] holds computed coefficients `c_i` and a bound `err` such that the
//! exact Bernstein coefficients `b_i` of the polynomial (the one the dense-output data
//! define, in exact arithmetic) satisfy `|c_i - b_i| <= err` for every `i`. By the convex
//! hull property, `min_i b_i <= P <= max_i b_i` on the interval, so `min_i c_i > err`
//! proves `P > 0` there, and the end coefficients are the end values. Subdivision (de
//! Casteljau) keeps the property: the exact map is a convex combination (error gain 1),
//! and each of its `d` levels adds at most `3 eps` times the largest magnitude involved
//! (see [`Bernstein::split_at`]), which is added to `err`.
//!
//! [`Bernstein::first_negative`] decides, by these proofs alone, where `P` first becomes
//! provably negative: no sampling decides anything.

/// Largest degree supported (8(5,3)'s `contd8`).
pub const MAX_DEGREE: usize = 7;

/// Deepest subdivision of the unit interval (intervals of width `2^-50`, below the
/// resolution of f64 times near 1).
pub const MAX_DEPTH: usize = 50;

const fn binomial(n: usize, k: usize) -> f64 {
    let mut r = 1.0;
    let mut i = 0;
    while i < k {
        r = r * (n - i) as f64 / (i + 1) as f64;
        i += 1;
    }
    r
}

/// `NESTED[m][i][j]`: Bernstein coefficient `i` (degree `m`) of the `j`-th nested
/// monomial `theta^ceil(j/2) (1 - theta)^floor(j/2)`, for `m = 0 ..= 5`. The entries are
/// ratios of small integers (exact up to one rounding each) in [0, 1].
const NESTED: [[[f64; 6]; 6]; 6] = nested_tables();

const fn nested_tables() -> [[[f64; 6]; 6]; 6] {
    let mut t = [[[0.0; 6]; 6]; 6];
    let mut m: usize = 0;
    while m <= 5 {
        let mut j: usize = 0;
        while j <= m {
            let (a, b) = (j.div_ceil(2), j / 2);
            let mut i = a;
            while i + b <= m {
                // Integer binomials up to C(5, 2) = 10: exact in f64, so one rounding.
                t[m][i][j] = binomial(m - a - b, i - a) / binomial(m, i);
                i += 1;
            }
            j += 1;
        }
        m += 1;
    }
    t
}

/// A polynomial on the sub-interval `[lo, hi]` of a step's `[0, 1]` (in the step fraction
/// theta), in Bernstein form over that interval: `P(lo + s (hi - lo)) = sum_i b_i
/// B_{i,degree}(s)`, known through computed coefficients `c` with `|c_i - b_i| <= err`.
/// Values are in the units of the switching function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bernstein {
    /// Computed coefficients `c_0 ..= c_degree` (the rest unused, 0).
    pub c: [f64; MAX_DEGREE + 1],
    /// Degree d, 1 ..= 7.
    pub degree: usize,
    /// Bound of `|c_i - b_i|` for every i (>= 0; NaN when an input was not finite).
    pub err: f64,
    /// Start of the interval (step fraction, -).
    pub lo: f64,
    /// End of the interval (step fraction, -).
    pub hi: f64,
}

/// Rounding bound of [`Bernstein::from_nested`], as a multiple of `eps` times the
/// magnitude sum `s` its caller provides (see there).
pub const NESTED_BOUND: f64 = 16.0;

/// True when the nested form of [`Bernstein::from_nested`] is provably positive on the
/// whole step, by the cheap bound `P >= min(gA, gB) - sum |G_k| / 4` (`theta (1 - theta)
/// <= 1/4`, and `|Q| <= sum |G_k|` since every nesting level multiplies by `theta` or
/// `1 - theta` in [0, 1]). Same arguments as there. The rounding of this test is part of
/// `err0`: its two operations add at most `2 u (|gA| + |gB| + sum |G_k|)`, within the
/// `16 eps s` of `err0`.
#[inline]
pub fn clears(ga: f64, gb: f64, g: &[f64], err0: f64) -> bool {
    let mut sum = 0.0;
    for &x in g {
        sum += x.abs();
    }
    ga.min(gb) - 0.25 * sum > err0
}

impl Bernstein {
    /// The polynomial `(1 - theta) gA + theta gB + theta (1 - theta) Q(theta)` on the step
    /// [0, 1], with `Q = G_0 + theta (G_1 + theta1 (G_2 + theta (G_3 + ...)))` (the
    /// coefficients `g`, 1 ..= 6 of them, are the dense output's `r3, r4, ...` through the
    /// switching function; degree `g.len() + 1`).
    ///
    /// `err0` must bound the error of the inputs and of this conversion: with `s =
    /// |c| + sum |w_j| (|y0_j| + |y1_j|) + sum_k sum_j |w_j r_kj|` (form `c + w.y` of at
    /// most 4 terms), `err0 = 16 eps s` does ([`NESTED_BOUND`]). Derivation (u = eps/2,
    /// gamma_n = n u / (1 - n u)): `gA`, `gB` carry at most gamma_5 times their magnitude
    /// sums (4 products, 4 sums), each `G_k` gamma_4 times `sum_j |w_j r_kj|`; each `q_i`,
    /// a sum of at most 6 products by table entries in [0, 1] (each rounded once), adds
    /// gamma_7 times `sum |G_k|` to the propagated gamma_4 sum; each `b_i` adds at most 5
    /// more roundings on terms of size <= `|gA| + |gB| + sum |G_k|` (`kappa_i <= 1/3`).
    /// In all, below gamma_20 s < 10.01 eps s.
    pub fn from_nested(ga: f64, gb: f64, g: &[f64], err0: f64) -> Self {
        let m = g.len() - 1;
        let d = m + 2;
        debug_assert!(d <= MAX_DEGREE);
        let tab = &NESTED[m];
        let mut c = [0.0; MAX_DEGREE + 1];
        c[0] = ga;
        c[d] = gb;
        let df = d as f64;
        let kd = 1.0 / (df * (df - 1.0));
        for i in 1..d {
            let row = &tab[i - 1];
            let mut q = 0.0;
            for j in 0..=m {
                q += row[j] * g[j];
            }
            let fi = i as f64;
            let lin = ((df - fi) * ga + fi * gb) / df;
            c[i] = lin + (fi * (df - fi) * kd) * q;
        }
        Bernstein {
            c,
            degree: d,
            err: err0,
            lo: 0.0,
            hi: 1.0,
        }
    }

    /// The same polynomial times -1 (exact).
    pub fn negated(&self) -> Self {
        let mut p = *self;
        for x in &mut p.c[..=p.degree] {
            *x = -*x;
        }
        p
    }

    /// Largest `|c_i|`.
    fn max_abs(&self) -> f64 {
        self.c[..=self.degree]
            .iter()
            .fold(0.0, |m: f64, x| m.max(x.abs()))
    }

    /// Splits at the interval fraction `s` in [0, 1] (de Casteljau): the polynomial on
    /// `[lo, lo + s (hi - lo)]` and on the rest.
    ///
    /// Error: each level computes `a + s (b - a)` for neighbours a, b of magnitude
    /// <= B = max |c_i| + err (all intermediate values are convex combinations of them):
    /// the exact map is a convex combination of the inputs (their errors propagate with
    /// gain 1) and its three roundings add at most `u (2 |s (b - a)| + |a + s(b - a)|) +
    /// O(u^2) <= 5.1 u B`; over `d` levels `< 3 d eps B`, which is added to `err`. The new
    /// ends `lo + s (hi - lo)` are rounded, so the pieces tile `[lo, hi]` exactly but each
    /// describes the polynomial on an interval whose inner end may differ from the stored
    /// one by an ulp; the decisions of [`Bernstein::first_negative`] are about the union
    /// or about end values, and the callers re-check every point they act on.
    pub fn split_at(&self, s: f64) -> (Self, Self) {
        let d = self.degree;
        let mut w = self.c;
        let mut left = *self;
        let mut right = *self;
        left.c[0] = w[0];
        right.c[d] = w[d];
        for r in 1..=d {
            for i in 0..=d - r {
                w[i] += s * (w[i + 1] - w[i]);
            }
            left.c[r] = w[0];
            right.c[d - r] = w[d - r];
        }
        let grow = 3.0 * d as f64 * f64::EPSILON * (self.max_abs() + self.err);
        let err = self.err + grow;
        let mid = if s == 0.5 {
            0.5 * (self.lo + self.hi)
        } else {
            self.lo + s * (self.hi - self.lo)
        };
        left.err = err;
        right.err = err;
        left.hi = mid;
        right.lo = mid;
        (left, right)
    }

    /// The first place where the polynomial is provably negative, as a bracket
    /// `(a, b)` of step fractions with `a <= b`: `b` is a point where it is provably
    /// negative, and nowhere before `a` is it provably negative; `b - a <= tol` unless
    /// the stretch before `b` is within round-off of zero (then `[a, b]` is that stretch).
    /// `None` when it is nowhere provably negative on the interval: either it is positive
    /// throughout, or its dips below zero are within the rounding bound (touches).
    ///
    /// Subdivision, depth first and left first, of the interval into pieces, each decided
    /// by its own coefficients: **positive** (`min c_i > err`: no root), **start
    /// negative** (`c_0 < -err`: the answer is the previous piece's start and this start),
    /// **within round-off** (`min c_i >= -err`: `P >= -2 err` there, no coefficient
    /// provably negative; a touch), **resolved** (width <= `tol` and `c_d < -err`: the
    /// answer is this piece), otherwise split in halves, down to [`MAX_DEPTH`] (then a
    /// piece counts as within round-off unless its end is provably negative). Every
    /// piece left of the answer was positive or within round-off, so no earlier point
    /// is provably negative by these bounds. Non-finite input makes every test false and
    /// ends in `None`; callers check finiteness first.
    pub fn first_negative(&self, tol: f64) -> Option<(f64, f64)> {
        let d = self.degree;
        let mut stack = [*self; MAX_DEPTH + 1];
        let mut depths = [0usize; MAX_DEPTH + 1];
        let mut top = 0;
        let mut node = *self;
        let mut depth = 0;
        let mut prev = self.lo;
        loop {
            let e = node.err;
            let mut leaf = true;
            if node.c[0] < -e {
                return Some((prev, node.lo));
            }
            let min = node.c[..=d].iter().fold(f64::INFINITY, |m, &x| m.min(x));
            if !(min > e) && min < -e {
                // Some coefficient is provably negative: maybe a root inside.
                let end_neg = node.c[d] < -e;
                if end_neg && (node.hi - node.lo <= tol || depth >= MAX_DEPTH) {
                    return Some((node.lo, node.hi));
                }
                if depth < MAX_DEPTH {
                    let (l, r) = node.split_at(0.5);
                    stack[top] = r;
                    depths[top] = depth + 1;
                    top += 1;
                    node = l;
                    depth += 1;
                    leaf = false;
                }
            }
            if leaf {
                prev = node.lo;
                if top == 0 {
                    break;
                }
                top -= 1;
                node = stack[top];
                depth = depths[top];
            }
        }
        if self.c[d] < -self.err {
            return Some((prev, self.hi));
        }
        None
    }

    /// Value at the interval fraction `s` in [0, 1] with a bound of its error: the
    /// returned `(v, e)` satisfy `|v - P| <= e` (de Casteljau, see
    /// [`Bernstein::split_at`] for the bound).
    pub fn eval(&self, s: f64) -> (f64, f64) {
        let d = self.degree;
        let mut w = self.c;
        for r in 1..=d {
            for i in 0..=d - r {
                w[i] += s * (w[i + 1] - w[i]);
            }
        }
        let e = self.err + 3.0 * d as f64 * f64::EPSILON * (self.max_abs() + self.err);
        (w[0], e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nested form in f64 with theta1 = 1 - theta (for tests): `Q = G0 + th (G1 +
    /// th1 (G2 + th (...)))`, as `crate::integrate` evaluates it.
    fn nested(ga: f64, gb: f64, g: &[f64], th: f64) -> f64 {
        let th1 = 1.0 - th;
        let mut q = g[g.len() - 1];
        for j in (0..g.len() - 1).rev() {
            let f = if j % 2 == 0 { th } else { th1 };
            q = g[j] + f * q;
        }
        (1.0 - th) * ga + th * gb + th * th1 * q
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    #[test]
    fn nested_tables_reproduce_the_monomials() {
        // sum_i NESTED[m][i][j] B_{i,m}(theta) = theta^a (1-theta)^b at many theta.
        for m in 0..=5usize {
            for j in 0..=m {
                let (a, b) = (j.div_ceil(2), j / 2);
                for k in 0..=20 {
                    let th = k as f64 / 20.0;
                    let mono = th.powi(a as i32) * (1.0 - th).powi(b as i32);
                    let mut s = 0.0;
                    for i in 0..=m {
                        s += NESTED[m][i][j]
                            * binomial(m, i)
                            * th.powi(i as i32)
                            * (1.0 - th).powi((m - i) as i32);
                    }
                    assert!(
                        (s - mono).abs() < 1e-14,
                        "m {m} j {j} th {th}: {s} vs {mono}"
                    );
                }
            }
        }
    }

    #[test]
    fn bernstein_form_equals_the_nested_form() {
        let mut seed = 7;
        for depth in 1..=6 {
            for _ in 0..200 {
                let ga = lcg(&mut seed);
                let gb = lcg(&mut seed);
                let g: Vec<f64> = (0..depth).map(|_| 3.0 * lcg(&mut seed)).collect();
                let p = Bernstein::from_nested(ga, gb, &g, 0.0);
                assert_eq!(p.degree, depth + 1);
                assert_eq!((p.c[0], p.c[p.degree]), (ga, gb));
                for k in 0..=16 {
                    let th = k as f64 / 16.0;
                    let (v, _) = p.eval(th);
                    let want = nested(ga, gb, &g, th);
                    assert!(
                        (v - want).abs() < 1e-14,
                        "depth {depth} th {th}: {v} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn splitting_keeps_the_polynomial_and_bounds_its_rounding() {
        let mut seed = 11;
        for _ in 0..500 {
            let g: Vec<f64> = (0..6).map(|_| lcg(&mut seed)).collect();
            let p = Bernstein::from_nested(lcg(&mut seed), lcg(&mut seed), &g, 0.0);
            let s = 0.5 * (lcg(&mut seed) + 1.0);
            let (l, r) = p.split_at(s);
            assert!(l.err > 0.0 && l.err < 1e-13);
            for k in 0..=8 {
                let u = k as f64 / 8.0;
                let (vl, el) = l.eval(u);
                let (vp, _) = p.eval(s * u);
                assert!((vl - vp).abs() <= el + 1e-15, "{vl} {vp}");
                let (vr, er) = r.eval(u);
                let (vq, _) = p.eval(s + (1.0 - s) * u);
                assert!((vr - vq).abs() <= er + 1e-15, "{vr} {vq}");
            }
        }
    }

    /// `(theta - a)(theta - b)` shifted by `depth`: a dip of `depth` below zero.
    fn dip(a: f64, b: f64, shift: f64) -> Bernstein {
        // As a nested form: gA = ab + shift, gB = (1-a)(1-b) + shift, and
        // P - linear = theta(1-theta) * (-1) (the quadratic's leading term).
        let ga = a * b + shift;
        let gb = (1.0 - a) * (1.0 - b) + shift;
        Bernstein::from_nested(ga, gb, &[-1.0], 16.0 * f64::EPSILON * 4.0)
    }

    #[test]
    fn finds_the_first_of_two_crossings_and_none_for_a_touch() {
        // (t - 0.3)(t - 0.6) is negative on (0.3, 0.6).
        let p = dip(0.3, 0.6, 0.0);
        let (a, b) = p.first_negative(1e-12).unwrap();
        assert!(
            b - a <= 1e-12 && (0.3 - 1e-12..0.3 + 2e-12).contains(&b),
            "{a} {b}"
        );
        // A positive parabola: no crossing.
        assert!(dip(0.3, 0.6, 0.1).first_negative(1e-12).is_none());
        // A double root (touch) at 0.5: (theta - 1/2)^2, exactly representable coefficients.
        let touch = Bernstein::from_nested(0.25, 0.25, &[-1.0], 1e-16);
        assert!(touch.first_negative(1e-12).is_none());
        // The smallest provable dip below zero is found, located inside the dip.
        for depth in [1e-3, 1e-6, 1e-10, 1e-13] {
            let p = dip(0.45, 0.45, -depth);
            let (_, b) = p.first_negative(1e-12).expect("dip found");
            let root = 0.45 - depth.sqrt();
            assert!(
                b >= root - 1e-12 && b <= 0.45 + 1e-12,
                "depth {depth}: {b} vs {root}"
            );
        }
        // A start inside the dip is a crossing at the start.
        let p = Bernstein::from_nested(-1.0, 1.0, &[0.0], 1e-16);
        assert_eq!(p.first_negative(1e-12), Some((0.0, 0.0)));
        // A crossing at the very end.
        let p = Bernstein::from_nested(1.0, -1e-3, &[1.0], 1e-16);
        let (_, b) = p.first_negative(1e-9).unwrap();
        assert!(b > 0.999, "{b}");
    }

    #[test]
    fn clears_is_a_sufficient_positivity_test() {
        let mut seed = 3;
        for _ in 0..2000 {
            let g: Vec<f64> = (0..6).map(|_| 0.3 * lcg(&mut seed)).collect();
            let (ga, gb) = (lcg(&mut seed) + 1.0, lcg(&mut seed) + 1.0);
            if clears(ga, gb, &g, 1e-15) {
                let p = Bernstein::from_nested(ga, gb, &g, 1e-15);
                assert!(p.first_negative(1e-12).is_none());
                for k in 0..=100 {
                    assert!(nested(ga, gb, &g, k as f64 / 100.0) > 0.0);
                }
            }
        }
    }
}
