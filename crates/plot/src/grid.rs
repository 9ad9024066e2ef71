//! The (Omega0, W0) grids of a sweep, their cell edges, zero crossings and contours,
//! and the linking of boundary points into curves.

use super::*;

/// Values on a rectangular (Omega0, W0) grid: `xs` are the Omega0 values (rad/s) and
/// `ys` the W0 values (N), both ascending; `values[iy * xs.len() + ix]` is the value at
/// (`xs[ix]`, `ys[iy]`), None where there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap<T> {
    /// Omega0 values (rad/s), ascending.
    pub xs: Vec<f64>,
    /// W0 values (N), ascending.
    pub ys: Vec<f64>,
    /// Row-major values, W0 outer.
    pub values: Vec<Option<T>>,
    /// Row-major, whether a cell holds a point (with or without a value).
    pub present: Vec<bool>,
}

/// A grid point: Omega0 (rad/s), W0 (N) and its value, if any.
pub type GridPoint<T> = (f64, f64, Option<T>);

impl<T: Clone> GridMap<T> {
    /// The grid spanned by the points (x = Omega0, y = W0) with their values. A point
    /// given twice is an error (the file sweeps an axis besides W0, Omega0 and N).
    pub fn from_points(points: &[GridPoint<T>]) -> std::result::Result<Self, String> {
        let uniq = |f: &dyn Fn(&GridPoint<T>) -> f64| {
            let mut v: Vec<f64> = points.iter().map(f).filter(|v| v.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        };
        let xs = uniq(&|p| p.0);
        let ys = uniq(&|p| p.1);
        let mut values = vec![None; xs.len() * ys.len()];
        let mut seen = vec![false; values.len()];
        for (x, y, v) in points {
            let (Ok(ix), Ok(iy)) = (
                xs.binary_search_by(|a| a.total_cmp(x)),
                ys.binary_search_by(|a| a.total_cmp(y)),
            ) else {
                return Err(format!("a non-finite coordinate (omega0 {x}, w0 {y})"));
            };
            let k = iy * xs.len() + ix;
            if seen[k] {
                return Err(format!(
                    "two rows at omega0 = {x} rad/s, w0 = {y} N: the file sweeps another axis too, and a map shows the (Omega0, W0) plane only"
                ));
            }
            seen[k] = true;
            values[k] = v.clone();
        }
        Ok(GridMap {
            xs,
            ys,
            values,
            present: seen,
        })
    }

    /// Whether the points are scattered rather than a grid: fewer than half of the
    /// cells of `xs` x `ys` hold a point (a file of points that share no coordinates,
    /// such as random samples). Such points are drawn as markers.
    pub fn is_scattered(&self) -> bool {
        let points = self.present.iter().filter(|p| **p).count();
        self.xs.len() > 1 && self.ys.len() > 1 && 2 * points < self.values.len()
    }

    /// The points as (x, y, value), for markers.
    pub fn markers(&self) -> Vec<(f64, f64, Option<&T>)> {
        let mut out = Vec::new();
        for (iy, y) in self.ys.iter().enumerate() {
            for (ix, x) in self.xs.iter().enumerate() {
                if self.present[iy * self.xs.len() + ix] {
                    out.push((*x, *y, self.at(ix, iy)));
                }
            }
        }
        out
    }

    /// The value at (ix, iy).
    pub fn at(&self, ix: usize, iy: usize) -> Option<&T> {
        self.values[iy * self.xs.len() + ix].as_ref()
    }
}

/// Cell edges around ascending centres: midpoints between neighbours; at the ends,
/// half a step beyond the first and last centre when the centres are evenly spaced (a
/// range), and the first and last centre themselves otherwise (a list: half the
/// spacing to its neighbour would be an arbitrary width, and can leave the data's
/// bounds, below zero for W0 = [5 kN, 20 kN, ...]). One centre: +-0.5 % of it, or
/// +-0.5.
pub fn cell_edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![],
        1 => {
            let h = if c[0] != 0.0 { c[0].abs() * 0.005 } else { 0.5 };
            vec![c[0] - h, c[0] + h]
        }
        n => {
            let mut e = Vec::with_capacity(n + 1);
            let even = evenly_spaced(c);
            e.push(if even {
                c[0] - (c[1] - c[0]) / 2.0
            } else {
                c[0]
            });
            for w in c.windows(2) {
                e.push((w[0] + w[1]) / 2.0);
            }
            e.push(if even {
                c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0
            } else {
                c[n - 1]
            });
            e
        }
    }
}

/// Whether ascending values are evenly spaced (linearly, to 1e-6 of the step): the
/// values of a `{ from, to, steps }` range.
pub fn evenly_spaced(c: &[f64]) -> bool {
    // Two values say nothing about a spacing.
    if c.len() < 3 {
        return false;
    }
    let step = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
    c.windows(2)
        .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-6 * step.abs())
}

/// Where `v` changes sign between (a, va) and (b, vb), by linear interpolation; None
/// when both are on the same side (v > 0 is one side, v <= 0 the other).
pub(super) fn crossing(a: f64, va: f64, b: f64, vb: f64) -> Option<f64> {
    if (va > 0.0) == (vb > 0.0) || !va.is_finite() || !vb.is_finite() {
        return None;
    }
    Some(a + (b - a) * va / (va - vb))
}

/// The zero crossings of the grid's values along W0: for every Omega0 (x) and every
/// pair of neighbouring W0 values whose values differ in sign, the W0 (N) where the
/// linear interpolation between them is zero. Returns (Omega0, W0) pairs, by Omega0
/// then W0.
pub fn zero_crossings_w0(g: &GridMap<f64>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for ix in 0..g.xs.len() {
        for iy in 0..g.ys.len().saturating_sub(1) {
            if let (Some(&a), Some(&b)) = (g.at(ix, iy), g.at(ix, iy + 1)) {
                if let Some(w) = crossing(g.ys[iy], a, g.ys[iy + 1], b) {
                    out.push((g.xs[ix], w));
                }
            }
        }
    }
    out
}

/// The zero contour of the grid's values as line segments in (Omega0, W0), by marching
/// squares: on every cell with four values, the crossings on its edges (linear
/// interpolation, as [`zero_crossings_w0`] along W0) joined pairwise; a saddle cell is
/// resolved by the mean of its corners. Zero-length pieces (a zero on a corner) are
/// dropped.
pub fn zero_contour(g: &GridMap<f64>) -> Vec<[(f64, f64); 2]> {
    let mut segs = Vec::new();
    for iy in 0..g.ys.len().saturating_sub(1) {
        for ix in 0..g.xs.len().saturating_sub(1) {
            let c = [(ix, iy), (ix + 1, iy), (ix + 1, iy + 1), (ix, iy + 1)];
            let v: Vec<f64> = c.iter().filter_map(|&(i, j)| g.at(i, j).copied()).collect();
            if v.len() < 4 || v.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let p = |k: usize| (g.xs[c[k].0], g.ys[c[k].1]);
            // Edge k joins corner k and corner k+1.
            let mut hits: [Option<(f64, f64)>; 4] = [None; 4];
            for k in 0..4 {
                let (a, b) = (p(k), p((k + 1) % 4));
                let (va, vb) = (v[k], v[(k + 1) % 4]);
                hits[k] = if a.1 == b.1 {
                    crossing(a.0, va, b.0, vb).map(|x| (x, a.1))
                } else {
                    crossing(a.1, va, b.1, vb).map(|y| (a.0, y))
                };
            }
            if let [Some(h0), Some(h1), Some(h2), Some(h3)] = hits {
                // A saddle: the value at the centre decides which corners connect.
                let centre = v.iter().sum::<f64>() / 4.0;
                if (centre > 0.0) == (v[0] > 0.0) {
                    // Corners 0 and 2 connect through the centre: cut off 1 and 3.
                    segs.push([h0, h1]);
                    segs.push([h2, h3]);
                } else {
                    segs.push([h3, h0]);
                    segs.push([h1, h2]);
                }
            } else if let [a, b] = hits.iter().flatten().copied().collect::<Vec<_>>()[..] {
                segs.push([a, b]);
            }
        }
    }
    // A zero exactly on a corner gives a zero-length piece: nothing to draw.
    segs.retain(|s| s[0] != s[1]);
    segs
}

/// Joins points (x, y, key) into polylines along x: points at neighbouring x values
/// (in the sorted set of x values) with the same key are joined when their y differ by
/// at most `max_jump`, each point to the nearest such point, each at most once. Curves
/// come out in order of their first point; single points are curves of one point.
pub fn link_curves<K: PartialEq + Clone>(
    points: &[(f64, f64, K)],
    max_jump: f64,
) -> Vec<(K, Vec<(f64, f64)>)> {
    let mut xs: Vec<f64> = points
        .iter()
        .map(|p| p.0)
        .filter(|x| x.is_finite())
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut curves: Vec<(K, Vec<(f64, f64)>)> = Vec::new();
    // Curves ending at the previous x: their indices.
    let mut open: Vec<usize> = Vec::new();
    for x in xs {
        let mut col: Vec<&(f64, f64, K)> = points.iter().filter(|p| p.0 == x).collect();
        col.sort_by(|a, b| a.1.total_cmp(&b.1));
        // Candidate links (distance, point in column, open curve), nearest first.
        let mut cand = Vec::new();
        for (i, p) in col.iter().enumerate() {
            for &c in &open {
                let (k, pts) = &curves[c];
                let Some(tail) = pts.last() else {
                    continue;
                };
                let d = (tail.1 - p.1).abs();
                if *k == p.2 && d <= max_jump {
                    cand.push((d, i, c));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut taken_p = vec![None; col.len()];
        let mut taken_c = BTreeSet::new();
        for (_, i, c) in cand {
            if taken_p[i].is_none() && !taken_c.contains(&c) {
                taken_p[i] = Some(c);
                taken_c.insert(c);
            }
        }
        let mut next = Vec::with_capacity(col.len());
        for (i, p) in col.iter().enumerate() {
            let c = match taken_p[i] {
                Some(c) => {
                    curves[c].1.push((p.0, p.1));
                    c
                }
                None => {
                    curves.push((p.2.clone(), vec![(p.0, p.1)]));
                    curves.len() - 1
                }
            };
            next.push(c);
        }
        open = next;
    }
    curves
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_field(xs: &[f64], ys: &[f64], line: impl Fn(f64) -> f64) -> GridMap<f64> {
        let pts: Vec<(f64, f64, Option<f64>)> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
            .map(|(x, y)| (x, y, Some(y - line(x))))
            .collect();
        GridMap::from_points(&pts).unwrap()
    }

    #[test]
    fn marching_squares_contour_lies_on_the_zero_line() {
        let xs: Vec<f64> = (0..15).map(|i| i as f64 * 2.5).collect();
        let ys: Vec<f64> = (0..20).map(|i| 10e3 + i as f64 * 5e3).collect();
        let line = |x: f64| 80e3 - 1.5e3 * x;
        let g = linear_field(&xs, &ys, line);
        let segs = zero_contour(&g);
        assert!(segs.len() >= xs.len() - 1);
        for s in &segs {
            for p in s {
                assert!((p.1 - line(p.0)).abs() < 1e-6, "{p:?}");
            }
            assert!(s[0] != s[1]);
        }
        // The contour spans the whole Omega0 range.
        let xmin = segs
            .iter()
            .flat_map(|s| s.iter())
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min);
        let xmax = segs
            .iter()
            .flat_map(|s| s.iter())
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((xmin, xmax), (xs[0], xs[xs.len() - 1]));
        // No sign change, no contour.
        let flat = linear_field(&xs, &ys, |_| 0.0);
        assert!(zero_contour(&flat).is_empty());
    }

    #[test]
    fn saddle_cells_give_two_segments() {
        let g = GridMap::from_points(&[
            (0.0, 0.0, Some(1.0)),
            (1.0, 0.0, Some(-1.0)),
            (1.0, 1.0, Some(1.0)),
            (0.0, 1.0, Some(-1.0)),
        ])
        .unwrap();
        let s = zero_contour(&g);
        assert_eq!(s.len(), 2);
    }

    #[test]
    fn grid_rejects_duplicate_points_and_edges_bracket_centres() {
        let e = GridMap::from_points(&[(1.0, 2.0, Some(0.0)), (1.0, 2.0, Some(1.0))]).unwrap_err();
        assert!(e.contains("two rows at omega0 = 1"), "{e}");
        // A range: cells centred on its values; a list: cells within its bounds.
        assert_eq!(cell_edges(&[1.0, 2.0, 3.0]), vec![0.5, 1.5, 2.5, 3.5]);
        assert_eq!(cell_edges(&[1.0, 2.0, 4.0]), vec![1.0, 1.5, 3.0, 4.0]);
        let w0 = [5e3, 20e3, 30e3, 60e3];
        let e = cell_edges(&w0);
        assert_eq!((e[0], e[4]), (5e3, 60e3), "{e:?}");
        assert_eq!(cell_edges(&[5e3, 60e3]), vec![5e3, 32.5e3, 60e3]);
        assert_eq!(cell_edges(&[10.0]), vec![9.95, 10.05]);
        assert!(cell_edges(&[]).is_empty());
    }

    #[test]
    fn curves_link_neighbours_and_break_on_jumps() {
        let mut pts = Vec::new();
        for i in 0..10 {
            let x = i as f64;
            pts.push((x, 50.0 - x, "d"));
            pts.push((x, 20.0 + 0.5 * x, "d"));
            if i >= 5 {
                pts.push((x, 90.0, "s"));
            }
        }
        let c = link_curves(&pts, 3.0);
        assert_eq!(c.len(), 3, "{c:?}");
        assert_eq!(c[0].1.len(), 10);
        assert!(
            c[0].1.iter().all(|p| p.1 == 50.0 - p.0)
                || c[0].1.iter().all(|p| p.1 == 20.0 + 0.5 * p.0)
        );
        assert_eq!(
            c.iter()
                .filter(|c| c.0 == "s")
                .map(|c| c.1.len())
                .sum::<usize>(),
            5
        );
        // A jump larger than max_jump starts a new curve.
        let c = link_curves(&[(0.0, 1.0, 0), (1.0, 1.5, 0), (2.0, 9.0, 0)], 1.0);
        assert_eq!(c.len(), 2);
        // Different keys never join.
        assert_eq!(link_curves(&[(0.0, 1.0, 0), (1.0, 1.0, 1)], 1.0).len(), 2);
    }

    #[test]
    fn crossings_along_w0_are_linear_interpolation() {
        let xs: Vec<f64> = (0..9).map(|i| 1.0 + i as f64 * 4.0).collect();
        let ys: Vec<f64> = (0..12).map(|i| 10e3 + i as f64 * 8e3).collect();
        let line = |x: f64| 30e3 + 1.3e3 * x;
        let g = linear_field(&xs, &ys, line);
        let c = zero_crossings_w0(&g);
        // Every Omega0 whose line lies strictly inside the W0 range has one crossing.
        let expect = xs
            .iter()
            .filter(|&&x| line(x) > ys[0] && line(x) < ys[ys.len() - 1])
            .count();
        assert_eq!(c.len(), expect);
        for (x, w) in c {
            assert!((w - line(x)).abs() < 1e-6, "at {x}: {w} vs {}", line(x));
        }
        // Two sign changes in one column (a lobe): both found, in W0 order.
        let g = GridMap::from_points(&[
            (1.0, 0.0, Some(-1.0)),
            (1.0, 1.0, Some(1.0)),
            (1.0, 2.0, Some(3.0)),
            (1.0, 3.0, Some(-1.0)),
            (1.0, 4.0, None),
        ])
        .unwrap();
        assert_eq!(zero_crossings_w0(&g), vec![(1.0, 0.5), (1.0, 2.75)]);
        // A missing value breaks the pair; zero counts as the stable side.
        let g = GridMap::from_points(&[
            (1.0, 0.0, Some(0.0)),
            (1.0, 1.0, Some(2.0)),
            (1.0, 2.0, None),
            (1.0, 3.0, Some(-1.0)),
        ])
        .unwrap();
        assert_eq!(zero_crossings_w0(&g), vec![(1.0, 0.0)]);
    }
}
