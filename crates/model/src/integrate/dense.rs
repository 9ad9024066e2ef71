//! The continuous extension of one accepted step, shared by both methods, and the
//! fixed-interval sampler that reads it.
//!
//! Both Dormand-Prince extensions (Hairer's `contd5` and `contd8`) have the nested form
//!
//! `u(theta) = y0 + theta (r2 + theta1 (r3 + theta (r4 + theta1 (r5 + theta (r6 +
//! theta1 (r7 + theta r8))))))`, `theta1 = 1 - theta`,
//!
//! cut after `r5` for 5(4) and after `r8` for 8(5,3). Its first four coefficients
//! `y0, r2 = y1 - y0, r3 = h f0 - r2, r4 = r2 - h f1 - r3` are the cubic Hermite
//! interpolant of the step's ends, the same for both methods; the rest are the
//! method's higher-order corrections.

/// Continuous extension over the last accepted step [t0, t1].
#[derive(Debug, Clone)]
pub(super) struct Dense {
    pub(super) t0: f64,
    pub(super) t1: f64,
    pub(super) y0: Vec<f64>,
    pub(super) y1: Vec<f64>,
    pub(super) r2: Vec<f64>,
    /// `r3 .. r8`; only the first `depth` are in use.
    pub(super) r: [Vec<f64>; 6],
    /// Number of coefficients after `r2` in use: 3 for 5(4), 6 for 8(5,3), 2 for the
    /// cubic Hermite part alone.
    pub(super) depth: usize,
}

impl Dense {
    /// A zeroed extension of dimension `dim` using `depth` coefficients after `r2`.
    pub(super) fn new(dim: usize, depth: usize) -> Self {
        let z = || vec![0.0; dim];
        Dense {
            t0: 0.0,
            t1: 1.0,
            y0: z(),
            y1: z(),
            r2: z(),
            r: [z(), z(), z(), z(), z(), z()],
            depth,
        }
    }

    /// `(theta, 1 - theta)` of time t, each computed from its own end.
    #[inline(always)]
    fn thetas(&self, t: f64) -> (f64, f64) {
        let h = self.t1 - self.t0;
        ((t - self.t0) / h, (self.t1 - t) / h)
    }

    /// Component i; the form is anchored at whichever end is nearer so that theta = 0
    /// and theta = 1 return y0 and y1 bit for bit. For 5(4) this is exactly
    /// `th * th1 * (r3 + th * (r4 + th1 * r5))` plus the anchor, operation for
    /// operation.
    #[inline(always)]
    fn at(&self, i: usize, th: f64, th1: f64) -> f64 {
        let r = &self.r;
        // Written out per depth (the same nesting as a loop from the innermost term):
        // the event scan calls this on every step.
        let acc = match self.depth {
            2 => r[0][i] + th * r[1][i],
            3 => r[0][i] + th * (r[1][i] + th1 * r[2][i]),
            _ => {
                r[0][i]
                    + th * (r[1][i]
                        + th1 * (r[2][i] + th * (r[3][i] + th1 * (r[4][i] + th * r[5][i]))))
            }
        };
        let q = th * th1 * acc;
        if th <= 0.5 {
            self.y0[i] + th * self.r2[i] + q
        } else {
            self.y1[i] - th1 * self.r2[i] + q
        }
    }

    /// The dense output at time t.
    #[inline(always)]
    pub(super) fn eval(&self, t: f64, out: &mut [f64]) {
        let (th, th1) = self.thetas(t);
        for i in 0..out.len() {
            out[i] = self.at(i, th, th1);
        }
    }

    /// As [`Dense::eval`], for the listed components of `out` only.
    #[inline(always)]
    pub(super) fn eval_components(&self, t: f64, out: &mut [f64], comps: &[usize]) {
        let (th, th1) = self.thetas(t);
        for &i in comps {
            out[i] = self.at(i, th, th1);
        }
    }

    /// Boxes `lo[i] <= eval(t)[i] <= hi[i]` (for the listed components, all when `comps`
    /// is `None`) that contain every value [`Dense::eval`] or [`Dense::eval_components`]
    /// returns, in f64, for any t in [t0, t1], widened by `margin` times the sum of the
    /// magnitudes of the coefficients in use (`margin = 0` for the plain bound).
    ///
    /// Proof (margin 0). Both evaluate, with th = fl((t - t0)/h) and th1 = fl((t1 - t)/h),
    /// which lie in [0, 1] for t in [t0, t1] (rounding is monotone and t - t0, t1 - t are
    /// in [0, h]), the nested `acc` over r3 .. r_{depth+2}, `q = th*th1*acc`, and then
    /// `y0 + th*r2 + q` (th <= 1/2) or `y1 - th1*r2 + q`. In exact arithmetic with any
    /// th, th1 in [0, 1]: |acc| <= sum |r_j|, so |q| <= sum |r_j|, and |th*r2| <= |r2|;
    /// since r2 = fl(y1 - y0) (the dense output is built with y1 = y_new, r2 = y_new - y),
    /// |y1 - th1*r2 - (y0 + th*r2)| = |(y1 - y0 - r2) + (1 - th - th1)*r2| <= u|r2| + |r2|
    /// (u = eps/2; th + th1 lies in [0, 2]). Hence the exact value of either branch lies
    /// within rad = c + |r2| of y0, with c = |r2| + sum |r_j| (the second |r2| covers the
    /// other anchor). The f64 evaluation adds at most 2 depth + 3 <= 15 roundings, each of
    /// relative size u, on terms bounded by S = |y0| + |y1| + 2c, so its error is at most
    /// gamma_15 * S < 8 eps * S. We widen by 32 eps * S, which also covers the few
    /// roundings of computing `rad`, `S` and `y0 -+ (rad + 32 eps S)` themselves (each
    /// below u times a quantity <= 2S). So `lo = y0 - w`, `hi = y0 + w` with
    /// `w = rad + 32 eps S` contain every evaluated value. Non-finite coefficients give
    /// NaN or infinite bounds, which the caller must treat as "unknown".
    ///
    /// With `margin > 0` the boxes also hold for any extension that differs from this
    /// one by at most `margin * c` (used for the cubic Hermite part of 8(5,3), whose
    /// missing higher-order terms are assumed to be that small; see `super::dop853`).
    #[inline(always)]
    pub(super) fn range(
        &self,
        comps: Option<&[usize]>,
        margin: f64,
        lo: &mut [f64],
        hi: &mut [f64],
    ) {
        match comps {
            Some(cs) => {
                for &i in cs {
                    self.range_one(i, margin, lo, hi);
                }
            }
            None => {
                for i in 0..self.y0.len() {
                    self.range_one(i, margin, lo, hi);
                }
            }
        }
    }

    #[inline(always)]
    fn range_one(&self, i: usize, margin: f64, lo: &mut [f64], hi: &mut [f64]) {
        let (y0, y1, r2) = (self.y0[i], self.y1[i], self.r2[i].abs());
        let r = &self.r;
        let c = r2 + r[0][i].abs() + r[1][i].abs();
        let c = match self.depth {
            2 => c,
            3 => c + r[2][i].abs(),
            _ => c + r[2][i].abs() + r[3][i].abs() + r[4][i].abs() + r[5][i].abs(),
        };
        let c = if margin > 0.0 { c + margin * c } else { c };
        let s = y0.abs() + y1.abs() + 2.0 * c;
        let w = (c + r2) + 32.0 * f64::EPSILON * s;
        lo[i] = y0 - w;
        hi[i] = y0 + w;
    }
}

/// Fixed-interval observer sampling driven from the dense output.
pub(super) struct Sampler {
    pub(super) t0: f64,
    pub(super) dt: f64,
    pub(super) k: u64,
    pub(super) t_end: f64,
    pub(super) limit: f64,
}

impl Sampler {
    pub(super) fn emit(
        &mut self,
        upto: f64,
        d: &Dense,
        buf: &mut [f64],
        obs: &mut dyn FnMut(f64, &[f64]),
    ) {
        // t0 + k*dt can land an ulp past t_end; such a last sample still belongs to the run.
        let bound = if upto >= self.t_end { self.limit } else { upto };
        loop {
            let ts = self.t0 + self.k as f64 * self.dt;
            if ts > bound {
                break;
            }
            d.eval(ts, buf);
            obs(ts, buf);
            self.k += 1;
        }
    }
}
