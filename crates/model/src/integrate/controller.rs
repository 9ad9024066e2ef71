//! Step-size control, shared by both methods as in Hairer's codes: the PI controller
//! of accepted and rejected steps and the initial step `hinit`.

use super::step_loop::{Core, Scheme};
use super::{Options, Stats, System};

/// Safety factor of the step-size controller (both methods, as in Hairer's codes).
const SAFE: f64 = 0.9;

/// The PI step-size controller (pure I control when [`Scheme::BETA`] is 0): it
/// remembers the error norm of the last accepted step and whether the last attempt was
/// rejected.
#[derive(Debug, Clone, Copy)]
pub(super) struct Controller {
    /// Error norm of the last accepted step, at least 1e-4 (the PI term).
    facold: f64,
    /// Whether the last attempt was rejected (then the next step may not grow).
    reject: bool,
}

impl Controller {
    /// The state before the first step.
    pub(super) fn new() -> Self {
        Controller {
            facold: 1e-4,
            reject: false,
        }
    }

    /// The step (s) to retry with after an attempt of size `h` (s) was rejected with
    /// error norm `err > 1`.
    #[inline(always)]
    pub(super) fn rejected<M: Scheme>(&mut self, h: f64, err: f64) -> f64 {
        let fac11 = err.powf(M::EXPO1);
        self.reject = true;
        h / M::FACC1.min(fac11 / SAFE)
    }

    /// The next step (s, at most `h_max`) after a step of size `h` (s) was accepted with
    /// error norm `err <= 1`.
    #[inline(always)]
    pub(super) fn accepted<M: Scheme>(&mut self, h: f64, err: f64, h_max: f64) -> f64 {
        let fac11 = err.powf(M::EXPO1);
        let fac = if M::BETA == 0.0 {
            fac11 / SAFE
        } else {
            fac11 / self.facold.powf(M::BETA) / SAFE
        };
        let fac = M::FACC2.max(M::FACC1.min(fac));
        let mut h_next = (h / fac).min(h_max);
        self.facold = err.max(1e-4);
        if self.reject {
            h_next = h_next.min(h);
        }
        self.reject = false;
        h_next
    }
}

/// Hairer's `hinit`: an explicit Euler step probes the second derivative so that the
/// first step's local error is about the tolerance. Needs k1 = f(t, y); costs one rhs
/// call (into `k_end`, free at this point).
pub(super) fn hinit<M: Scheme, S: System>(
    c: &mut Core,
    sys: &S,
    t: f64,
    y: &[f64],
    opts: &Options,
    h_max: f64,
    stats: &mut Stats,
) -> f64 {
    let n = c.dim;
    let inv_n = 1.0 / n.max(1) as f64;
    let scale = &c.atol_scale;
    let sk = |i: usize| opts.atol * scale[i] + opts.rtol * y[i].abs();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        dnf += (c.k1[i] / sk(i)).powi(2) * inv_n;
        dny += (y[i] / sk(i)).powi(2) * inv_n;
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    for i in 0..n {
        c.ys[i] = y[i] + h * c.k1[i];
    }
    sys.rhs(t + h, &c.ys, &mut c.k_end);
    stats.rhs_calls += 1;
    let mut der2 = 0.0;
    for i in 0..n {
        der2 += ((c.k_end[i] - c.k1[i]) / sk(i)).powi(2) * inv_n;
    }
    let der12 = (der2.sqrt() / h).max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / M::ORDER)
    };
    let h = (100.0 * h).min(h1).min(h_max);
    // A non-finite probe (e.g. rhs undefined past t) must not poison the run.
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6f64.min(h_max)
    }
}
