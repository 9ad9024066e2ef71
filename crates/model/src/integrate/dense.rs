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

use crate::events::ROW;

/// The nested form at `(th, th1)` from the ends `y0`, `y1`, `r2 = y1 - y0` and the
/// coefficients `r` (`r3 ..`, `depth` of them): anchored at whichever end is nearer, so
/// that theta = 0 and theta = 1 return y0 and y1 bit for bit. For 5(4) this is exactly
/// `th * th1 * (r3 + th * (r4 + th1 * r5))` plus the anchor, operation for operation.
/// Every evaluation of the dense output goes through here (full rows and the switching
/// inputs' rows alike), so equal data give equal bits.
#[inline(always)]
fn nested(y0: f64, y1: f64, r2: f64, r: [f64; 6], depth: usize, th: f64, th1: f64) -> f64 {
    // Written out per depth (the same nesting as a loop from the innermost term).
    let acc = match depth {
        2 => r[0] + th * r[1],
        3 => r[0] + th * (r[1] + th1 * r[2]),
        _ => r[0] + th * (r[1] + th1 * (r[2] + th * (r[3] + th1 * (r[4] + th * r[5])))),
    };
    let q = th * th1 * acc;
    if th <= 0.5 {
        y0 + th * r2 + q
    } else {
        y1 - th1 * r2 + q
    }
}

/// `(theta, 1 - theta)` of time t on the step [t0, t1], each computed from its own end.
#[inline(always)]
pub(super) fn thetas(t0: f64, t1: f64, t: f64) -> (f64, f64) {
    let h = t1 - t0;
    ((t - t0) / h, (t1 - t) / h)
}

/// One switching input's row `[y0, y1, r3, ..]` (see [`crate::events::StepRows`]) at
/// `(th, th1)`: the same arithmetic as [`Dense::eval`] on the same data.
#[inline(always)]
pub(super) fn row_at(row: &[f64; ROW], depth: usize, th: f64, th1: f64) -> f64 {
    let r = [row[2], row[3], row[4], row[5], row[6], row[7]];
    nested(row[0], row[1], row[1] - row[0], r, depth, th, th1)
}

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
        thetas(self.t0, self.t1, t)
    }

    /// Component i at `(th, th1)`.
    #[inline(always)]
    fn at(&self, i: usize, th: f64, th1: f64) -> f64 {
        let r = &self.r;
        let ri = match self.depth {
            2 => [r[0][i], r[1][i], 0.0, 0.0, 0.0, 0.0],
            3 => [r[0][i], r[1][i], r[2][i], 0.0, 0.0, 0.0],
            _ => [r[0][i], r[1][i], r[2][i], r[3][i], r[4][i], r[5][i]],
        };
        nested(self.y0[i], self.y1[i], self.r2[i], ri, self.depth, th, th1)
    }

    /// Puts the switching inputs' rows (built for the event scan) into the extension,
    /// so that the restart state and the samples come from the polynomial the events
    /// were found on. `depth` must be the extension's own.
    pub(super) fn install_rows(&mut self, inputs: &[usize], rows: &[[f64; ROW]]) {
        for (&j, row) in inputs.iter().zip(rows) {
            self.y0[j] = row[0];
            self.y1[j] = row[1];
            self.r2[j] = row[1] - row[0];
            for k in 0..self.depth {
                self.r[k][j] = row[2 + k];
            }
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
