//! Stability boundaries in the (Omega0, W0) plane by scanning: the weights on bit where
//! a verified root crosses the imaginary axis (Hopf points), refined on the exact
//! `det Delta`, and the double Hopf points where the critical root changes from one
//! lobe to the next. `drillsweep lobes` now draws the exact diagram of
//! [`crate::lobes`] instead; this scan stays as an independent check of it.
//!
//! The coarse part uses the Galerkin spectrum (it finds the crossings and labels the
//! root); the refinement solves `det Delta(i omega; W0) = 0` by Newton in the two real
//! unknowns `(omega, W0)`, so a boundary point is exact to round-off, not to N.

use crate::charmat::{CharMatrix, C64};
use crate::params::Params;
use crate::stability::{RootKind, StabilityOptions, StabilityStatus, Workspace};
use crate::system::Model;
use crate::Galerkin;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which way the crossing root moves as W0 grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Into the right half-plane as W0 grows.
    Destabilising,
    /// Into the left half-plane as W0 grows.
    Stabilising,
    /// Not a single crossing (a double Hopf point).
    None,
}

impl Direction {
    /// The label in the Parquet column.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Destabilising => "destabilising",
            Direction::Stabilising => "stabilising",
            Direction::None => "none",
        }
    }
}

/// What kind of boundary point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// A single pair on the axis; the crossing root's kind.
    Hopf(RootKind),
    /// Two pairs on the axis at once.
    DoubleHopf,
}

impl PointKind {
    /// The label in the `kind` column: `axial`, `torsional`, `surface`, `double_hopf`.
    pub fn as_str(self) -> &'static str {
        match self {
            PointKind::Hopf(k) => k.as_str(),
            PointKind::DoubleHopf => "double_hopf",
        }
    }
}

/// One boundary point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryPoint {
    /// Top-drive speed (rad/s).
    pub omega0: f64,
    /// Weight on bit (N).
    pub w0: f64,
    /// Crossing frequency (rad/s), `> 0`.
    pub omega: f64,
    /// Second crossing frequency of a double Hopf point (rad/s), else NaN.
    pub omega2: f64,
    /// The crossing root's kind, or double Hopf.
    pub kind: PointKind,
    /// As W0 grows.
    pub direction: Direction,
    /// `|det Delta(i omega)|` relative to the sum of its terms' magnitudes (max of both
    /// pairs for a double Hopf point).
    pub residual: f64,
    /// Newton iterations of the refinement (0 for a point of the closed form).
    pub iterations: u32,
    /// The lobe (Hopf curve) of `omega`, for a point of the exact lobe diagram
    /// ([`crate::lobes`]).
    pub lobe: Option<u32>,
    /// The lobe of `omega2`, for a double Hopf point of the diagram.
    pub lobe2: Option<u32>,
    /// Which continuous piece of its lobe inside the diagram's window.
    pub piece: Option<u32>,
    /// Every other root has `Re <= tolerance`, by the exact count: the point is on the
    /// stability boundary. `None` when not evaluated or the count failed.
    pub on_boundary: Option<bool>,
}

/// Settings of a boundary search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryOptions {
    /// The W0 bracket searched (N).
    pub w0_range: (f64, f64),
    /// Coarse W0 scan points per Omega0 (>= 2).
    pub scan: usize,
    /// Stability options of the coarse scan.
    pub stability: StabilityOptions,
    /// Newton stops when the relative residual is below this.
    pub residual_tol: f64,
}

/// One coarse scan point: the verified roots with `im > 0` at one W0.
struct ScanPoint {
    w0: f64,
    roots: Vec<(C64, RootKind)>,
}

fn with(base: &Params, omega0: f64, w0: f64) -> Params {
    Params {
        omega0,
        w0,
        ..*base
    }
}

/// Solves `det Delta(i omega; W0) = 0` by Newton on `(omega, W0)` from a guess. Returns
/// `(omega, W0, relative residual, iterations)` or `None` if it does not converge or
/// leaves the valid region (`W0 <= F_f`).
pub fn refine_hopf(
    base: &Params,
    omega0: f64,
    w0: f64,
    omega: f64,
    tol: f64,
) -> Option<(f64, f64, f64, u32)> {
    let (mut w0, mut om) = (w0, omega);
    let f_f = base.sigma * base.a * base.l;
    for it in 1..=60 {
        let p = with(base, omega0, w0);
        let d = p.derived();
        let cm = CharMatrix::from_params(&p, &d);
        let l = C64::new(0.0, om);
        let (f, df) = cm.det_and_derivative(l);
        // d/d omega = i det'(l); d/d W0 through lead = d0 / 2pi.
        let f_om = df * C64::new(0.0, 1.0);
        let f_w = cm.det_lead_derivative(l) * (cm.lead() / (w0 - f_f));
        // [Re f_om Re f_w; Im f_om Im f_w] [d_om; d_w] = -[Re f; Im f]
        let det = f_om.re * f_w.im - f_w.re * f_om.im;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let d_om = -(f.re * f_w.im - f_w.re * f.im) / det;
        let d_w = -(f_om.re * f.im - f.re * f_om.im) / det;
        om += d_om;
        w0 += d_w;
        if !(w0 > f_f && om > 0.0 && w0.is_finite() && om.is_finite()) {
            return None;
        }
        let small = d_om.abs() <= 1e-14 * om.abs().max(1.0) && d_w.abs() <= 1e-14 * w0;
        if small {
            let p = with(base, omega0, w0);
            let r = CharMatrix::from_params(&p, &p.derived()).relative_residual(C64::new(0.0, om));
            return (r <= tol).then_some((om, w0, r, it));
        }
    }
    None
}

/// All Hopf points of one Omega0 in the W0 bracket: a coarse Galerkin scan finds the
/// intervals where a verified root changes the sign of its real part, and each is
/// refined on `det Delta`. Sorted by W0.
pub fn hopf_points(
    base: &Params,
    omega0: f64,
    galerkin: &Arc<Galerkin>,
    ws: &mut Workspace,
    opts: &BoundaryOptions,
) -> Vec<BoundaryPoint> {
    let (lo, hi) = opts.w0_range;
    let n = opts.scan.max(2);
    let mut scan: Vec<ScanPoint> = Vec::with_capacity(n);
    for k in 0..n {
        let w0 = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let Ok(m) = Model::new(with(base, omega0, w0), galerkin.clone()) else {
            continue;
        };
        let s = ws.analyze(&m, &opts.stability);
        if s.status != StabilityStatus::Converged {
            continue;
        }
        let roots = ws
            .roots()
            .iter()
            .filter(|r| r.verified && r.im > 0.0)
            .map(|r| (C64::new(r.re, r.im), r.kind))
            .collect();
        scan.push(ScanPoint { w0, roots });
    }
    let mut out: Vec<BoundaryPoint> = Vec::new();
    // Root chains of the delay equation are 2 pi / tau0 = n Omega0 apart.
    let spacing = base.blades * omega0;
    for pair in scan.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        for &(ra, kind) in &a.roots {
            // The same root at the next scan point: the nearest verified one.
            let Some(&(rb, _)) = a_nearest(&b.roots, ra) else {
                continue;
            };
            if (rb - ra).norm() > 0.25 * spacing.max(1.0) {
                continue;
            }
            if (ra.re > 0.0) == (rb.re > 0.0) {
                continue;
            }
            let t = ra.re / (ra.re - rb.re);
            let w_guess = a.w0 + t * (b.w0 - a.w0);
            let om_guess = ra.im + t * (rb.im - ra.im);
            if let Some((om, w0, res, it)) =
                refine_hopf(base, omega0, w_guess, om_guess, opts.residual_tol)
            {
                let dup = out
                    .iter()
                    .any(|p| (p.w0 - w0).abs() <= 1e-9 * w0 && (p.omega - om).abs() <= 1e-9 * om);
                if !dup {
                    out.push(BoundaryPoint {
                        omega0,
                        w0,
                        omega: om,
                        omega2: f64::NAN,
                        kind: PointKind::Hopf(kind),
                        direction: if rb.re > ra.re {
                            Direction::Destabilising
                        } else {
                            Direction::Stabilising
                        },
                        residual: res,
                        iterations: it,
                        lobe: None,
                        lobe2: None,
                        piece: None,
                        on_boundary: None,
                    });
                }
            }
        }
    }
    out.sort_by(|x, y| x.w0.total_cmp(&y.w0));
    out
}

fn a_nearest(roots: &[(C64, RootKind)], z: C64) -> Option<&(C64, RootKind)> {
    roots
        .iter()
        .min_by(|x, y| (x.0 - z).norm().total_cmp(&(y.0 - z).norm()))
}

/// A starting guess for a double Hopf point: `(Omega0, W0, omega_a, omega_b)` in
/// (rad/s, N, rad/s, rad/s), and the Omega0 interval it must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleHopfGuess {
    /// `(Omega0, W0, omega_a, omega_b)`.
    pub x: [f64; 4],
    /// The Omega0 bracket (rad/s).
    pub omega0_range: (f64, f64),
}

/// Where two Hopf curves of different lobes cross between neighbouring Omega0 values:
/// the curves are followed from `a` (at one Omega0) to `b` (at the next) by kind,
/// direction and frequency (within 10 %); two curves whose frequencies differ by more
/// than 5 % and whose order in W0 swaps have two pairs on the axis at once in between.
pub fn crossings(a: &[BoundaryPoint], b: &[BoundaryPoint]) -> Vec<DoubleHopfGuess> {
    let follow = |p: &BoundaryPoint| {
        b.iter()
            .filter(|q| q.kind == p.kind && q.direction == p.direction)
            .filter(|q| (q.omega - p.omega).abs() <= 0.1 * q.omega.max(p.omega))
            .min_by(|x, y| (x.w0 - p.w0).abs().total_cmp(&(y.w0 - p.w0).abs()))
    };
    let curves: Vec<(&BoundaryPoint, &BoundaryPoint)> = a
        .iter()
        .filter(|p| matches!(p.kind, PointKind::Hopf(_)))
        .filter_map(|p| follow(p).map(|q| (p, q)))
        .collect();
    let mut out = Vec::new();
    for (i, &(p1, q1)) in curves.iter().enumerate() {
        for &(p2, q2) in &curves[i + 1..] {
            if (p1.omega - p2.omega).abs() <= 0.05 * p1.omega.max(p2.omega) {
                continue;
            }
            let (d0, d1) = (p1.w0 - p2.w0, q1.w0 - q2.w0);
            if d0 * d1 >= 0.0 {
                continue;
            }
            let t = d0 / (d0 - d1);
            let lerp = |u: f64, v: f64| u + t * (v - u);
            out.push(DoubleHopfGuess {
                x: [
                    lerp(p1.omega0, q1.omega0),
                    lerp(p1.w0, q1.w0),
                    lerp(p1.omega, q1.omega),
                    lerp(p2.omega, q2.omega),
                ],
                omega0_range: (p1.omega0.min(q1.omega0), p1.omega0.max(q1.omega0)),
            });
        }
    }
    out
}

/// Solves for a double Hopf point, `det Delta(i omega_a) = det Delta(i omega_b) = 0` at
/// one `(Omega0, W0)`, by Newton in four real unknowns with a finite-difference
/// Jacobian, from `guess`. `None` if it does not converge inside the guess's Omega0
/// bracket, to two distinct frequencies, with relative residuals below `tol`.
pub fn double_hopf(base: &Params, guess: &DoubleHopfGuess, tol: f64) -> Option<BoundaryPoint> {
    let f_f = base.sigma * base.a * base.l;
    let eval = |x: &[f64; 4]| -> Option<[f64; 4]> {
        let (om0, w0, oa, ob) = (x[0], x[1], x[2], x[3]);
        if !(om0 > 0.0 && w0 > f_f && oa > 0.0 && ob > 0.0) {
            return None;
        }
        let p = with(base, om0, w0);
        let cm = CharMatrix::from_params(&p, &p.derived());
        // Each determinant divided by the magnitude of its terms, so that both
        // equations weigh alike whatever the frequency.
        let scaled = |om: f64| {
            let l = C64::new(0.0, om);
            let f = cm.det(l);
            let r = cm.relative_residual(l);
            let size = if r > 0.0 { f.norm() / r } else { 1.0 };
            f / size.max(1e-300)
        };
        let (fa, fb) = (scaled(oa), scaled(ob));
        Some([fa.re, fa.im, fb.re, fb.im])
    };
    let mut x = guess.x;
    for it in 1..=60 {
        let f = eval(&x)?;
        let mut j = [[0.0; 4]; 4];
        for c in 0..4 {
            let h = 1e-7 * x[c].abs().max(1e-3);
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let (fp, fm) = (eval(&xp)?, eval(&xm)?);
            for r in 0..4 {
                j[r][c] = (fp[r] - fm[r]) / (2.0 * h);
            }
        }
        let dx = solve4(j, f.map(|v| -v))?;
        for c in 0..4 {
            x[c] += dx[c];
        }
        if (0..4).all(|c| dx[c].abs() <= 1e-12 * x[c].abs().max(1.0)) {
            let (om0, w0, oa, ob) = (x[0], x[1], x[2], x[3]);
            let (lo, hi) = guess.omega0_range;
            if !(om0 >= lo && om0 <= hi) || (oa - ob).abs() < 1e-6 * oa.max(ob) {
                return None;
            }
            let p = with(base, om0, w0);
            let cm = CharMatrix::from_params(&p, &p.derived());
            let res = cm
                .relative_residual(C64::new(0.0, oa))
                .max(cm.relative_residual(C64::new(0.0, ob)));
            return (res <= tol).then_some(BoundaryPoint {
                omega0: om0,
                w0,
                omega: oa,
                omega2: ob,
                kind: PointKind::DoubleHopf,
                direction: Direction::None,
                residual: res,
                iterations: it,
                lobe: None,
                lobe2: None,
                piece: None,
                on_boundary: None,
            });
        }
    }
    None
}

/// Solves `a x = b` (4 x 4, row-major) by Gaussian elimination with partial pivoting;
/// `None` when a pivot is zero (a singular matrix).
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for k in 0..4 {
        let p = (k..4)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap_or(k);
        if a[p][k] == 0.0 {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..4 {
            let f = a[i][k] / a[k][k];
            for c in k..4 {
                a[i][c] -= f * a[k][c];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 4];
    for k in (0..4).rev() {
        let s: f64 = (k + 1..4).map(|c| a[k][c] * x[c]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve4_solves_and_refuses_a_singular_matrix() {
        // A permuted, non-symmetric system with a zero leading entry (pivoting needed).
        let a = [
            [0.0, 2.0, -1.0, 3.0],
            [4.0, 1.0, 0.5, -2.0],
            [-1.0, 3.0, 2.0, 1.0],
            [2.0, -1.0, 1.0, 5.0],
        ];
        let want = [1.5, -2.0, 0.25, 3.0];
        let b = a.map(|row| (0..4).map(|c| row[c] * want[c]).sum::<f64>());
        let x = solve4(a, b).unwrap();
        for c in 0..4 {
            assert!((x[c] - want[c]).abs() < 1e-14, "{x:?}");
        }
        // The last row twice the second: elimination leaves an exactly zero row.
        let singular = [a[0], a[1], a[2], a[1].map(|v| 2.0 * v)];
        assert_eq!(solve4(singular, b), None);
    }
}
