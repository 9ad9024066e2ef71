//! The convergence plot's data: the rightmost root's error against N per grid point,
//! and for first-event maps over several N the fraction of cells whose outcome
//! differs from the largest N's.

use super::*;

/// A sweep row for the convergence plot: W0 (N), Omega0 (rad/s), N, rightmost_re (1/s),
/// rightmost_error (1/s).
pub type ConvergenceRow = (f64, f64, u32, Option<f64>, Option<f64>);
/// One convergence line: its (W0 in N, Omega0 in rad/s) and its (N, value in 1/s)
/// points in increasing N.
pub type ConvergenceSeries = ((f64, f64), Vec<(f64, f64)>);

/// The convergence series: per (W0, Omega0) point, (N, rightmost_error) for every N
/// with a positive finite error; when no point has two such values, |rightmost_re(N) -
/// rightmost_re(N_max)| for N < N_max instead. Returns the series and what they show.
pub fn convergence_series(rows: &[ConvergenceRow]) -> (Vec<ConvergenceSeries>, &'static str) {
    type Entry = (u32, Option<f64>, Option<f64>);
    let mut by: BTreeMap<(u64, u64), Vec<Entry>> = BTreeMap::new();
    for &(w0, om, n, re, err) in rows {
        by.entry((w0.to_bits(), om.to_bits()))
            .or_default()
            .push((n, re, err));
    }
    let key = |k: &(u64, u64)| (f64::from_bits(k.0), f64::from_bits(k.1));
    let ok = |v: &f64| v.is_finite() && *v > 0.0;
    let mut errs: Vec<ConvergenceSeries> = by
        .iter()
        .map(|(k, v)| {
            let mut s: Vec<(f64, f64)> = v
                .iter()
                .filter_map(|&(n, _, e)| e.filter(ok).map(|e| (n as f64, e)))
                .collect();
            s.sort_by(|a, b| a.0.total_cmp(&b.0));
            (key(k), s)
        })
        .filter(|(_, s)| s.len() >= 2)
        .collect();
    if !errs.is_empty() {
        errs.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1)));
        return (errs, "rightmost_error: |Galerkin root - det Δ root| (1/s)");
    }
    let mut diffs: Vec<ConvergenceSeries> = by
        .iter()
        .filter_map(|(k, v)| {
            let (nmax, remax) = v
                .iter()
                .filter_map(|&(n, re, _)| re.filter(|r| r.is_finite()).map(|r| (n, r)))
                .max_by_key(|p| p.0)?;
            let mut s: Vec<(f64, f64)> = v
                .iter()
                .filter(|p| p.0 < nmax)
                .filter_map(|&(n, re, _)| re.map(|r| (n as f64, (r - remax).abs())))
                .filter(|p| ok(&p.1))
                .collect();
            s.sort_by(|a, b| a.0.total_cmp(&b.0));
            (s.len() >= 2).then(|| (key(k), s))
        })
        .collect();
    diffs.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1)));
    (diffs, "|rightmost_re(N) - rightmost_re(N_max)| (1/s)")
}

/// A first-event row for the class convergence: W0 (N), Omega0 (rad/s), N, and the
/// outcome (`bounce_first`, `stick_first`, `none`; failed runs are `None`).
pub type ClassRow = (f64, f64, u32, Option<String>);

/// The class convergence of a first-event map over several N: per N below the largest,
/// the fraction (-) of (W0, Omega0) cells, among those with an outcome at both, whose
/// outcome differs from the largest N's; one series over all cells and one over those
/// with Omega0 below the median Omega0 of the grid (where bit-bounce and stick are
/// closest). Zero fractions are left out (log axes).
pub fn class_series(rows: &[ClassRow]) -> Vec<(String, Vec<(f64, f64)>)> {
    let nmax = rows.iter().map(|r| r.2).max().unwrap_or(0);
    let mut finest: BTreeMap<(u64, u64), &str> = BTreeMap::new();
    let mut oms: Vec<f64> = Vec::new();
    for (w0, om, n, o) in rows {
        if *n == nmax {
            if let Some(o) = o {
                finest.insert((w0.to_bits(), om.to_bits()), o);
            }
            oms.push(*om);
        }
    }
    oms.sort_by(f64::total_cmp);
    oms.dedup();
    let median = oms.get(oms.len() / 2).copied().unwrap_or(f64::INFINITY);
    let mut count: BTreeMap<u32, [(u64, u64); 2]> = BTreeMap::new();
    for (w0, om, n, o) in rows {
        let (Some(o), Some(f)) = (o, finest.get(&(w0.to_bits(), om.to_bits()))) else {
            continue;
        };
        if *n == nmax {
            continue;
        }
        let c = count.entry(*n).or_default();
        let differs = u64::from(o != f);
        c[0].0 += differs;
        c[0].1 += 1;
        if *om < median {
            c[1].0 += differs;
            c[1].1 += 1;
        }
    }
    let series = |k: usize| -> Vec<(f64, f64)> {
        count
            .iter()
            .filter(|(_, c)| c[k].1 > 0 && c[k].0 > 0)
            .map(|(&n, c)| (n as f64, c[k].0 as f64 / c[k].1 as f64))
            .collect()
    };
    vec![
        ("all cells".to_string(), series(0)),
        (format!("Ω0 < {} rad/s", short(median)), series(1)),
    ]
    .into_iter()
    .filter(|s| !s.1.is_empty())
    .collect()
}

pub(super) fn convergence_chart(t: &Table, a: &PlotOptions) -> Result<(ChartData, String)> {
    if a.modes.is_some() {
        return Err(Error::Option {
            option: PlotOption::Modes,
            value: a.modes.unwrap_or(0).to_string(),
            rule: "a convergence plot shows every N; --modes is for --kind stability or events"
                .into(),
        });
    }
    let all = t.distinct_modes()?;
    if all.len() < 2 {
        return Err(Error::Option {
            option: PlotOption::Kind,
            value: "convergence".into(),
            rule: format!(
                "needs several N, the file holds N = {} only",
                all.iter()
                    .map(|n| n.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let modes = t.modes()?;
    let om = t.f64s_required(columns::OMEGA0)?;
    let w0 = t.f64s_required(columns::W0)?;
    let list = all
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if !t.has(columns::RIGHTMOST_RE) && t.has(columns::OUTCOME) {
        // A first-event map: how its classes converge.
        let outcome = t.strs(columns::OUTCOME)?;
        let status = t.strs(columns::STATUS)?;
        let rows: Vec<ClassRow> = (0..om.len())
            .map(|i| {
                let ok = status[i].as_deref() == Some("ok");
                (w0[i], om[i], modes[i], outcome[i].clone().filter(|_| ok))
            })
            .collect();
        let series = class_series(&rows);
        if series.is_empty() {
            return Err(drillsweep_sweep::Error::damaged(
                &t.path,
                "every cell has the first event of the largest N at every N: nothing to draw on log axes",
            )
            .into());
        }
        let nmax = all.iter().max().copied().unwrap_or(0);
        let title = format!(
            "First-event classes in N: {}, N = {list}",
            t.parameter_set()
        );
        let quantity = format!("fraction of cells whose first event differs from N = {nmax}");
        return Ok((
            ChartData::Convergence(ConvergenceChart { series, quantity }),
            title,
        ));
    }
    let re = t.f64s(columns::RIGHTMOST_RE)?;
    let err = t.f64s(columns::RIGHTMOST_ERROR)?;
    let rows: Vec<_> = (0..om.len())
        .map(|i| (w0[i], om[i], modes[i], re[i], err[i]))
        .collect();
    let (series, quantity) = convergence_series(&rows);
    if series.is_empty() {
        return Err(drillsweep_sweep::Error::damaged(
            &t.path,
            "no (W0, Omega0) point has a positive rightmost_error or a change of rightmost_re at two N or more: nothing to draw on log axes",
        )
        .into());
    }
    let series = series
        .into_iter()
        .map(|((w, o), s)| {
            (
                format!("W0 {} kN, Ω0 {} rad/s", short(w / 1e3), short(o)),
                s,
            )
        })
        .collect();
    let title = format!("Convergence in N: {}, N = {list}", t.parameter_set());
    Ok((
        ChartData::Convergence(ConvergenceChart {
            series,
            quantity: quantity.to_string(),
        }),
        title,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergence_uses_errors_then_falls_back_to_changes() {
        let mut rows = Vec::new();
        for &n in &[4u32, 8, 16, 32] {
            let e = 1.0 / (n * n) as f64;
            rows.push((20e3, 4.0, n, Some(-0.1 + e), Some(e)));
            rows.push((30e3, 4.0, n, Some(0.2 + e), None));
        }
        let (s, q) = convergence_series(&rows);
        assert!(q.starts_with("rightmost_error"));
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].0, (20e3, 4.0));
        assert_eq!(s[0].1.len(), 4);
        assert_eq!(s[0].1[0], (4.0, 1.0 / 16.0));
        let no_err: Vec<_> = rows.iter().map(|r| (r.0, r.1, r.2, r.3, None)).collect();
        let (s, q) = convergence_series(&no_err);
        assert!(q.starts_with("|rightmost_re"));
        assert_eq!(s.len(), 2);
        // N = 4, 8, 16 against N_max = 32.
        assert_eq!(s[0].1.len(), 3);
        assert!((s[0].1[0].1 - (1.0 / 16.0 - 1.0 / 1024.0)).abs() < 1e-15);
    }

    #[test]
    fn class_convergence_counts_cells_that_differ_from_the_finest_n() {
        // 4 cells (2 W0 x 2 Omega0); at N = 8 two differ (one at the low Omega0), at
        // N = 16 none; a failed run (None) is left out of the count.
        let o = |s: &str| Some(s.to_string());
        let mut rows: Vec<ClassRow> = Vec::new();
        for (w0, om, fine) in [
            (1.0, 2.0, "stick_first"),
            (2.0, 2.0, "bounce_first"),
            (1.0, 9.0, "none"),
            (2.0, 9.0, "none"),
        ] {
            rows.push((w0, om, 32, o(fine)));
            rows.push((w0, om, 16, o(fine)));
            let coarse = match (w0, om) {
                (1.0, 2.0) => o("bounce_first"),
                (2.0, 9.0) => o("bounce_first"),
                (2.0, 2.0) => None,
                _ => o(fine),
            };
            rows.push((w0, om, 8, coarse));
        }
        let s = class_series(&rows);
        assert_eq!(s.len(), 2, "{s:?}");
        assert_eq!(s[0].0, "all cells");
        assert_eq!(s[0].1, vec![(8.0, 2.0 / 3.0)]);
        // The median Omega0 is 9: the low cells are those at 2, one of which counts.
        assert_eq!(s[1].1, vec![(8.0, 1.0)]);
    }
}
