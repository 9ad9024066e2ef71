//! Hopf curves in the plane of any two parameters: the curves along which a root of the
//! exact equation sits on the imaginary axis, traced by pseudo-arclength continuation of
//! `det Delta(i omega; x, y) = 0` (two real equations in the three unknowns
//! `(omega, x, y)`). This is the general tracer; in the (Omega0, W0) plane
//! [`crate::lobes`] has the closed form, and a test holds the two together.
//!
//! # Starts
//! Every curve that crosses the window's edge starts from the Hopf points on the four
//! edges ([`crate::hopf::hopf_points_along`] along `y` at `x = x_lo, x_hi`, along `x` at
//! `y = y_lo, y_hi`). A curve traced from one edge to another ends at a start of that
//! edge, which is then not traced again. A closed curve wholly inside the window touches
//! no edge and is not found.
//!
//! # Continuation
//! The unknowns are scaled to `z = (omega / omega_s, x / (x_hi - x_lo), y / (y_hi -
//! y_lo))` (`omega_s` the start's frequency), so a step of `h` moves about `h` of the
//! window. The tangent is the cross product of the two rows of the Jacobian (`d / d
//! omega` analytic, `d / dx` and `d / dy` by central differences, which set the Newton
//! steps only: the residual is the exact determinant), oriented into the window at the
//! start and along the previous tangent after. Each point is corrected by Newton on the
//! two equations and the arclength condition, to a relative residual of `det Delta`
//! below [`CurveOptions::residual_tol`]; a step whose corrector fails is halved, one
//! that converges in three iterations or fewer grows by 1.5, up to
//! [`CurveOptions::max_step`]. Where the curve leaves the window its last point is put
//! on the edge exactly (the arclength condition replaced by the edge's).

use crate::charmat::{CharMatrix, C64};
use crate::hopf::{hopf_points_along, AlongOptions, AlongStats};
use crate::parameter::Parameter;
use crate::params::Params;

/// The plane and its window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// The first parameter and its window (its unit, `0 < lo < hi`).
    pub x: (Parameter, (f64, f64)),
    /// The second parameter and its window.
    pub y: (Parameter, (f64, f64)),
}

/// Settings of a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveOptions {
    /// Largest step, a fraction of the window (-).
    pub max_step: f64,
    /// Points per curve at most.
    pub max_points: usize,
    /// A point is kept when the relative residual of `det Delta` is below this.
    pub residual_tol: f64,
    /// The search for the starts on each edge.
    pub along: AlongOptions,
}

impl Default for CurveOptions {
    fn default() -> Self {
        CurveOptions {
            max_step: 5e-3,
            max_points: 100_000,
            residual_tol: 1e-11,
            along: AlongOptions::default(),
        }
    }
}

/// One point of a Hopf curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The first parameter's value (its unit).
    pub x: f64,
    /// The second parameter's value (its unit).
    pub y: f64,
    /// The crossing frequency (rad/s).
    pub omega: f64,
    /// Relative residual of `det Delta(i omega)`.
    pub residual: f64,
}

/// Why a curve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CurveEnd {
    /// It left the window (its last point is on the edge).
    LeftWindow,
    /// `max_points` points were traced.
    MaxPoints,
    /// The corrector failed at the smallest step (a turning point of the frequency to
    /// 0, parameters out of their range, or a singular Jacobian).
    StepTooSmall,
}

/// One Hopf curve, from an edge of the window.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfCurve {
    /// Its points in arclength order.
    pub points: Vec<CurvePoint>,
    /// Why it ended.
    pub end: CurveEnd,
}

/// The work of a trace.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CurveStats {
    /// The starts' searches.
    pub along: AlongStats,
    /// Corrector iterations.
    pub newton_iterations: u64,
    /// Steps refused and retried shorter.
    pub refused_steps: u64,
}

/// The smallest step (-): below it a corrector that fails ends the curve.
const MIN_STEP: f64 = 1e-9;

struct Tracer<'a> {
    base: &'a Params,
    plane: Plane,
    opts: &'a CurveOptions,
    /// Scales of `(omega, x, y)`.
    scale: [f64; 3],
    stats: CurveStats,
}

impl Tracer<'_> {
    fn params(&self, z: &[f64; 3]) -> Option<Params> {
        let (x, y) = (self.plane.x.0, self.plane.y.0);
        let p = y.set(
            &x.set(self.base, z[1] * self.scale[1]),
            z[2] * self.scale[2],
        );
        p.validate().ok().map(|_| p)
    }

    fn charmat(&self, z: &[f64; 3]) -> Option<CharMatrix> {
        self.params(z)
            .map(|p| CharMatrix::from_params(&p, &p.derived()))
    }

    /// `det Delta` at `z` and its derivatives in the three scaled unknowns.
    fn eval(&self, z: &[f64; 3]) -> Option<(C64, [C64; 3])> {
        let cm = self.charmat(z)?;
        let l = C64::new(0.0, z[0] * self.scale[0]);
        let (f, df) = cm.det_and_derivative(l);
        let mut d = [
            df * C64::new(0.0, self.scale[0]),
            C64::default(),
            C64::default(),
        ];
        for (k, dk) in d.iter_mut().enumerate().skip(1) {
            let h = 1e-6 * z[k].abs().max(1e-3);
            let (mut up, mut dn) = (*z, *z);
            up[k] += h;
            dn[k] -= h;
            let (a, b) = (self.charmat(&up)?, self.charmat(&dn)?);
            *dk = (a.det(l) - b.det(l)) / (2.0 * h);
        }
        Some((f, d))
    }

    fn residual(&self, z: &[f64; 3]) -> f64 {
        self.charmat(z).map_or(f64::INFINITY, |cm| {
            cm.relative_residual(C64::new(0.0, z[0] * self.scale[0]))
        })
    }

    /// The unit tangent at `z`, oriented along `along`.
    fn tangent(&self, z: &[f64; 3], along: &[f64; 3]) -> Option<[f64; 3]> {
        let (_, d) = self.eval(z)?;
        let (a, b) = ([d[0].re, d[1].re, d[2].re], [d[0].im, d[1].im, d[2].im]);
        let mut t = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let n = t.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return None;
        }
        let sign = if dot(&t, along) < 0.0 { -1.0 } else { 1.0 };
        t.iter_mut().for_each(|x| *x *= sign / n);
        Some(t)
    }

    /// Newton from `z` on `det = 0` and the condition `row . z = rhs`; the point and
    /// its iterations, or `None`.
    fn correct(&mut self, mut z: [f64; 3], row: &[f64; 3], rhs: f64) -> Option<([f64; 3], u32)> {
        for it in 1..=12 {
            self.stats.newton_iterations += 1;
            let (f, d) = self.eval(&z)?;
            let m = [
                [d[0].re, d[1].re, d[2].re],
                [d[0].im, d[1].im, d[2].im],
                *row,
            ];
            let r = [f.re, f.im, dot(row, &z) - rhs];
            let dz = solve3(&m, &r)?;
            for k in 0..3 {
                z[k] -= dz[k];
            }
            let step = dz.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if step <= 1e-13 * z.iter().fold(1.0f64, |a, x| a.max(x.abs())) {
                let ok = z[0] > 0.0 && self.residual(&z) <= self.opts.residual_tol;
                return ok.then_some((z, it));
            }
        }
        None
    }

    fn inside(&self, z: &[f64; 3]) -> bool {
        let (x, y) = (z[1] * self.scale[1], z[2] * self.scale[2]);
        let ((_, (x0, x1)), (_, (y0, y1))) = (self.plane.x, self.plane.y);
        (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
    }

    /// The point where the step from `a` (inside) to `b` (outside) leaves the window:
    /// on the first edge it crosses, exactly.
    fn exit(&mut self, a: &[f64; 3], b: &[f64; 3]) -> Option<[f64; 3]> {
        let ((_, (x0, x1)), (_, (y0, y1))) = (self.plane.x, self.plane.y);
        let edges = [
            (1, x0 / self.scale[1]),
            (1, x1 / self.scale[1]),
            (2, y0 / self.scale[2]),
            (2, y1 / self.scale[2]),
        ];
        let (k, v, _) = edges
            .iter()
            .filter_map(|&(k, v)| {
                let t = (v - a[k]) / (b[k] - a[k]);
                (t.is_finite() && (0.0..=1.0).contains(&t)).then_some((k, v, t))
            })
            .min_by(|p, q| p.2.total_cmp(&q.2))?;
        let t = (v - a[k]) / (b[k] - a[k]);
        let guess = [0, 1, 2].map(|i| a[i] + t * (b[i] - a[i]));
        let mut row = [0.0; 3];
        row[k] = 1.0;
        self.correct(guess, &row, v).map(|(z, _)| z)
    }

    fn point(&self, z: &[f64; 3]) -> CurvePoint {
        CurvePoint {
            omega: z[0] * self.scale[0],
            x: z[1] * self.scale[1],
            y: z[2] * self.scale[2],
            residual: self.residual(z),
        }
    }

    /// The curve from the edge point `z0`, into the window along `inward`.
    fn trace(&mut self, z0: [f64; 3], inward: [f64; 3]) -> HopfCurve {
        let mut points = vec![self.point(&z0)];
        let (mut z, mut h) = (z0, self.opts.max_step * 0.2);
        let Some(mut t) = self.tangent(&z, &inward) else {
            return HopfCurve {
                points,
                end: CurveEnd::StepTooSmall,
            };
        };
        while points.len() < self.opts.max_points {
            let pred = [0, 1, 2].map(|k| z[k] + h * t[k]);
            let rhs = dot(&t, &pred);
            let next = self.correct(pred, &t, rhs);
            let Some((zn, it)) = next else {
                self.stats.refused_steps += 1;
                h *= 0.5;
                if h < MIN_STEP {
                    return HopfCurve {
                        points,
                        end: CurveEnd::StepTooSmall,
                    };
                }
                continue;
            };
            if !self.inside(&zn) {
                if let Some(e) = self.exit(&z, &zn) {
                    points.push(self.point(&e));
                }
                return HopfCurve {
                    points,
                    end: CurveEnd::LeftWindow,
                };
            }
            let Some(tn) = self.tangent(&zn, &t) else {
                return HopfCurve {
                    points,
                    end: CurveEnd::StepTooSmall,
                };
            };
            (z, t) = (zn, tn);
            points.push(self.point(&z));
            if it <= 3 {
                h = (1.5 * h).min(self.opts.max_step);
            }
        }
        HopfCurve {
            points,
            end: CurveEnd::MaxPoints,
        }
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `m x = r` by Gaussian elimination with partial pivoting; `None` if singular.
fn solve3(m: &[[f64; 3]; 3], r: &[f64; 3]) -> Option<[f64; 3]> {
    let mut a = [[0.0; 4]; 3];
    for i in 0..3 {
        a[i][..3].copy_from_slice(&m[i]);
        a[i][3] = r[i];
    }
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0) {
            return None;
        }
        a.swap(c, p);
        for i in c + 1..3 {
            let f = a[i][c] / a[c][c];
            for j in c..4 {
                a[i][j] -= f * a[c][j];
            }
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|j| a[i][j] * x[j]).sum();
        x[i] = (a[i][3] - s) / a[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Every Hopf curve of `det Delta` that crosses the edge of `plane`'s window, the other
/// parameters those of `base` (module docs), each from the first of its two edge points
/// in the order bottom, top, left, right edge, with the work done.
pub fn hopf_curves(
    base: &Params,
    plane: Plane,
    opts: &CurveOptions,
) -> (Vec<HopfCurve>, CurveStats) {
    let ((px, (x0, x1)), (py, (y0, y1))) = (plane.x, plane.y);
    let mut tr = Tracer {
        base,
        plane,
        opts,
        scale: [1.0, x1 - x0, y1 - y0],
        stats: CurveStats::default(),
    };
    // Edge starts: (x, y, omega, inward direction in (x, y)).
    let mut starts: Vec<(f64, f64, f64, [f64; 2])> = Vec::new();
    for (y, dir) in [(y0, 1.0), (y1, -1.0)] {
        let (found, st) = hopf_points_along(&py.set(base, y), px, (x0, x1), &opts.along);
        tr.stats.along.add(&st);
        starts.extend(found.iter().map(|h| (h.value, y, h.omega, [0.0, dir])));
    }
    for (x, dir) in [(x0, 1.0), (x1, -1.0)] {
        let (found, st) = hopf_points_along(&px.set(base, x), py, (y0, y1), &opts.along);
        tr.stats.along.add(&st);
        starts.extend(found.iter().map(|h| (x, h.value, h.omega, [dir, 0.0])));
    }
    let mut used = vec![false; starts.len()];
    let mut curves = Vec::new();
    for i in 0..starts.len() {
        if used[i] {
            continue;
        }
        let (x, y, om, dir) = starts[i];
        tr.scale[0] = om;
        let z0 = [1.0, x / tr.scale[1], y / tr.scale[2]];
        let curve = tr.trace(z0, [0.0, dir[0], dir[1]]);
        let last = *curve.points.last().expect("the start");
        for (j, s) in starts.iter().enumerate() {
            let same = |a: f64, b: f64, w: f64| (a - b).abs() <= 1e-7 * w;
            if j != i
                && same(s.0, last.x, x1 - x0)
                && same(s.1, last.y, y1 - y0)
                && same(s.2, last.omega, last.omega)
            {
                used[j] = true;
            }
        }
        used[i] = true;
        curves.push(curve);
    }
    (curves, tr.stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lobes::{LobeModel, LobeWindow};

    /// In the (Omega0, W0) plane the general tracer follows the closed-form lobes: every
    /// traced point is on a lobe of the closed form at its frequency (to 1e-10 of the
    /// window), and it finds as many curves as the closed form has pieces in the window.
    #[test]
    fn in_the_omega0_w0_plane_the_traced_curves_are_the_closed_form_lobes() {
        let base = Params::default();
        let plane = Plane {
            x: (Parameter::named("omega0").unwrap(), (0.5, 40.0)),
            y: (Parameter::W0, (10e3, 150e3)),
        };
        let (curves, stats) = hopf_curves(&base, plane, &CurveOptions::default());
        let model = LobeModel::new(&base);
        for c in &curves {
            assert_eq!(c.end, CurveEnd::LeftWindow, "{:?}", c.points.last());
            for p in &c.points {
                let on = (0..200).any(|k| {
                    model.point(p.omega, k).is_some_and(|(om0, w0)| {
                        (om0 - p.x).abs() <= 1e-10 * 39.5 && (w0 - p.y).abs() <= 1e-10 * 140e3
                    })
                });
                assert!(on, "{p:?} is on no closed-form lobe");
                assert!(p.residual <= 1e-11);
            }
        }
        let win = LobeWindow {
            omega0: (0.5, 40.0),
            w0: (10e3, 150e3),
            resolution: 1e-3,
        };
        let pieces: usize = model
            .trace(&win, &[])
            .iter()
            .map(|l| {
                l.samples
                    .iter()
                    .map(|s| s.piece)
                    .max()
                    .map_or(0, |m| m as usize + 1)
            })
            .sum();
        assert_eq!(curves.len(), pieces, "{stats:?}");
    }

    /// In the (kt, W0) plane at 12 rad/s, where no closed form is drawn, every traced
    /// point lies on the closed-form lobe in (Omega0, W0) of its own `kt`: at its
    /// frequency, some lobe passes through (12 rad/s, its W0) to 1e-10.
    #[test]
    fn in_the_kt_w0_plane_each_traced_point_is_on_the_closed_form_lobe_of_its_kt() {
        let base = Params {
            omega0: 12.0,
            ..Params::default()
        };
        let kt = Parameter::named("kt").unwrap();
        let plane = Plane {
            x: (kt, (300.0, 1500.0)),
            y: (Parameter::W0, (10e3, 150e3)),
        };
        let (curves, _) = hopf_curves(&base, plane, &CurveOptions::default());
        assert!(!curves.is_empty());
        let mut points = 0;
        for c in &curves {
            assert_eq!(c.end, CurveEnd::LeftWindow);
            for p in &c.points {
                let model = LobeModel::new(&kt.set(&base, p.x));
                let on = (0..200).any(|k| {
                    model.point(p.omega, k).is_some_and(|(om0, w0)| {
                        (om0 - 12.0).abs() <= 1e-10 * 12.0 && (w0 - p.y).abs() <= 1e-10 * 140e3
                    })
                });
                assert!(on, "{p:?} is on no closed-form lobe of its kt");
                points += 1;
            }
        }
        assert!(points > 100, "{points}");
    }
}
