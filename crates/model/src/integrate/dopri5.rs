//! Dormand-Prince 5(4): the embedded pair RK5(4)7M of J. R. Dormand & P. J. Prince,
//! "A family of embedded Runge-Kutta formulae", J. Comput. Appl. Math. 6 (1980) 19-26,
//! used with FSAL and local extrapolation, with the 4th-order continuous extension of
//! Shampine (1986) as in Hairer's `dopri5.f` (`contd5`). Six right-hand sides per
//! attempt; the dense output is free.

use super::{Core, Options, Scheme, System};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output coefficients d1..d7 of dopri5.f (d2 = 0).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The stage buffers of 5(4); stage 7 (FSAL) is the core's `k_end`.
#[derive(Debug, Clone)]
pub(super) struct Dopri5 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
}

impl Dopri5 {
    pub(super) fn new(dim: usize) -> Self {
        let z = || vec![0.0; dim];
        Dopri5 {
            k2: z(),
            k3: z(),
            k4: z(),
            k5: z(),
            k6: z(),
        }
    }
}

impl Scheme for Dopri5 {
    const ORDER: f64 = 5.0;
    // Controller constants of dopri5.f: PI control with beta = 0.04, safety 0.9,
    // step ratio limited to [0.2, 10].
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - 0.04 * 0.75;
    const FACC1: f64 = 1.0 / 0.2;
    const FACC2: f64 = 1.0 / 10.0;
    const RHS_PER_ATTEMPT: u64 = 6;
    const RHS_PER_ACCEPT: u64 = 0;
    const DENSE_RHS: u64 = 0;
    const DEPTH: usize = 3;

    /// Leaves the 5th-order result in `y_new` and f(t+h, y_new) in `k_end`; returns
    /// the RMS error norm.
    #[inline(always)]
    fn attempt<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        opts: &Options,
    ) -> f64 {
        let n = c.dim;
        // Slices of exactly n elements, so that the loops below need no bounds checks.
        let (y, k1, k2, k3, k4, k5) = (
            &y[..n],
            &c.k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
            &mut self.k5[..n],
        );
        let (k6, k7) = (&mut self.k6[..n], &mut c.k_end[..n]);
        let (ys, yn, ascale) = (&mut c.ys[..n], &mut c.y_new[..n], &c.atol_scale[..n]);
        for i in 0..n {
            ys[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, ys, k2);
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, ys, k3);
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, ys, k4);
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, ys, k5);
        for i in 0..n {
            ys[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, ys, k6);
        for i in 0..n {
            yn[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(t + h, yn, k7);
        // The squared scaled errors are formed in a loop of their own, which vectorises
        // (divisions included), then summed serially in the order of i.
        let sq = &mut c.err_sq[..n];
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = opts.atol * ascale[i] + opts.rtol * y[i].abs().max(yn[i].abs());
            sq[i] = (e / sc) * (e / sc);
        }
        let mut sum = 0.0;
        for &q in sq.iter() {
            sum += q;
        }
        (sum / n.max(1) as f64).sqrt()
    }

    #[inline(always)]
    fn finish_accepted<S: System>(&mut self, _c: &mut Core, _sys: &S, _t_new: f64) {}

    /// contd5 for the accepted step [t, t_new] of size h (s).
    #[inline(always)]
    fn build_dense<S: System>(
        &mut self,
        c: &mut Core,
        _sys: &S,
        t: f64,
        t_new: f64,
        h: f64,
        y: &[f64],
    ) {
        let n = c.dim;
        let d = &mut c.dense;
        d.depth = Self::DEPTH;
        let (k1, k3, k4, k5, k6, k7) = (
            &c.k1[..n],
            &self.k3[..n],
            &self.k4[..n],
            &self.k5[..n],
            &self.k6[..n],
            &c.k_end[..n],
        );
        let (y, y_new) = (&y[..n], &c.y_new[..n]);
        let (y0, y1, r2) = (&mut d.y0[..n], &mut d.y1[..n], &mut d.r2[..n]);
        let [r3, r4, r5, ..] = &mut d.r;
        let (r3, r4, r5) = (&mut r3[..n], &mut r4[..n], &mut r5[..n]);
        d.t0 = t;
        d.t1 = t_new;
        for i in 0..n {
            let ydiff = y_new[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            y0[i] = y[i];
            y1[i] = y_new[i];
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    /// The rows of the switching inputs: the whole extension, from the stages (the
    /// formulas of [`Scheme::build_dense`], so the same bits).
    #[inline(always)]
    fn switching_rows<S: System>(
        &mut self,
        c: &mut Core,
        _sys: &S,
        _t: f64,
        h: f64,
        y: &[f64],
    ) -> bool {
        let mut finite = true;
        for (row, &i) in c.rows.iter_mut().zip(&c.inputs) {
            let (k1, k3, k4, k5, k6, k7) = (
                c.k1[i], self.k3[i], self.k4[i], self.k5[i], self.k6[i], c.k_end[i],
            );
            let ydiff = c.y_new[i] - y[i];
            let bspl = h * k1 - ydiff;
            let r5 = h * (D1 * k1 + D3 * k3 + D4 * k4 + D5 * k5 + D6 * k6 + D7 * k7);
            *row = [
                y[i],
                c.y_new[i],
                bspl,
                ydiff - h * k7 - bspl,
                r5,
                0.0,
                0.0,
                0.0,
            ];
            finite &= r5.is_finite();
        }
        finite
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row sums equal the nodes, and the weights satisfy the order conditions up to 5
    /// for the bushy and tall trees (a check on the transcription of the tableau).
    #[test]
    fn tableau_is_consistent() {
        let rows: [(f64, f64); 6] = [
            (C2, A21),
            (C3, A31 + A32),
            (C4, A41 + A42 + A43),
            (C5, A51 + A52 + A53 + A54),
            (1.0, A61 + A62 + A63 + A64 + A65),
            (1.0, A71 + A73 + A74 + A75 + A76),
        ];
        for (c, s) in rows {
            assert!((c - s).abs() < 1e-14, "{c} vs {s}");
        }
        let b = [A71, 0.0, A73, A74, A75, A76];
        let cs = [0.0, C2, C3, C4, C5, 1.0];
        for q in 1..=5 {
            let s: f64 = b.iter().zip(cs).map(|(b, c)| b * c.powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "q = {q}: {s}");
        }
        let e: f64 = E1 + E3 + E4 + E5 + E6 + E7;
        assert!(e.abs() < 1e-16, "error weights must sum to 0: {e}");
    }

    /// The stability region of the 5th-order solution reaches |z| = 1.0 on the
    /// imaginary axis and 1.9 at 90.64 degrees, the direction of the fastest NW2013
    /// surface modes at N = 16 (8(5,3): 6.0 for both; see its test of the same name).
    #[test]
    fn stability_reach_along_the_imaginary_axis() {
        let a: [&[f64]; 6] = [
            &[],
            &[A21],
            &[A31, A32],
            &[A41, A42, A43],
            &[A51, A52, A53, A54],
            &[A61, A62, A63, A64, A65],
        ];
        let b = [A71, 0.0, A73, A74, A75, A76];
        let r = |zr: f64, zi: f64| {
            let mut k = [(0.0f64, 0.0f64); 6];
            for i in 0..6 {
                let (mut sr, mut si) = (1.0, 0.0);
                for (j, &aij) in a[i].iter().enumerate() {
                    sr += aij * k[j].0;
                    si += aij * k[j].1;
                }
                k[i] = (zr * sr - zi * si, zr * si + zi * sr);
            }
            let (mut rr, mut ri) = (1.0, 0.0);
            for i in 0..6 {
                rr += b[i] * k[i].0;
                ri += b[i] * k[i].1;
            }
            rr.hypot(ri)
        };
        let reach = |deg: f64| {
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let (mut last, mut x) = (0.0, 0.0f64);
            while x < 5.0 {
                x += 1e-3;
                if r(x * c, x * s) <= 1.0 + 1e-12 {
                    last = x;
                } else if x > 0.5 {
                    break;
                }
            }
            last
        };
        let (imag, nw) = (reach(90.0), reach(90.64));
        assert!((0.95..1.05).contains(&imag), "{imag}");
        assert!((1.85..1.95).contains(&nw), "{nw}");
    }
}
