//! What each chart shows, picked from a file: the grids, events, boundary points and
//! convergence series, with notes on what was chosen.

use super::*;

/// The first event at a grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Event {
    /// The bit bounced before it stuck.
    BounceFirst,
    /// The bit stuck before it bounced.
    StickFirst,
    /// Neither within the horizon.
    None,
    /// The simulation failed.
    Failed,
    /// The point's parameters are invalid (no simulation).
    InvalidParams,
}

impl Event {
    /// Every category, in legend order.
    pub const ALL: [Event; 5] = [
        Event::BounceFirst,
        Event::StickFirst,
        Event::None,
        Event::Failed,
        Event::InvalidParams,
    ];

    /// The category of a row from its `status` and `outcome` columns.
    pub fn of(status: Option<&str>, outcome: Option<&str>) -> Event {
        match (status, outcome) {
            (Some("invalid_params"), _) => Event::InvalidParams,
            (_, Some("bounce_first")) => Event::BounceFirst,
            (_, Some("stick_first")) => Event::StickFirst,
            (_, Some("none")) => Event::None,
            _ => Event::Failed,
        }
    }

    /// The label used in the files.
    pub fn as_str(self) -> &'static str {
        match self {
            Event::BounceFirst => "bounce_first",
            Event::StickFirst => "stick_first",
            Event::None => "none",
            Event::Failed => "failed",
            Event::InvalidParams => "invalid_params",
        }
    }

    /// Its colour (Okabe-Ito orange and blue for the two events, pale green for none,
    /// black for failed, grey for invalid parameters).
    pub fn colour(self) -> RGBColor {
        match self {
            Event::BounceFirst => RGBColor(230, 159, 0),
            Event::StickFirst => RGBColor(0, 114, 178),
            Event::None => RGBColor(204, 235, 197),
            Event::Failed => RGBColor(0, 0, 0),
            Event::InvalidParams => RGBColor(170, 170, 170),
        }
    }
}

/// Direction of a boundary point, for colours.
pub(super) fn direction_colour(d: &str) -> RGBColor {
    match d {
        "destabilising" => RGBColor(178, 24, 43),
        "stabilising" => RGBColor(33, 102, 172),
        _ => RGBColor(90, 90, 90),
    }
}

/// One continuous piece of a lobe of an exact lobes file, in increasing crossing
/// frequency: its points (rad/s, kN) and, per point, whether the crossing is
/// destabilising and whether it is on the stability boundary.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct LobeLine {
    pub(super) lobe: u32,
    pub(super) points: Vec<(f64, f64)>,
    pub(super) destabilising: Vec<bool>,
    pub(super) boundary: Vec<bool>,
}

/// A run of a lobe line in one style: (destabilising, on the boundary, points).
pub(super) type LobeRun = (bool, bool, Vec<(f64, f64)>);

impl LobeLine {
    /// Runs of consecutive segments with one style: (destabilising, on the boundary,
    /// points). A segment takes the style of its first point, and is on the boundary
    /// when both of its ends are.
    pub(super) fn runs(&self) -> Vec<LobeRun> {
        let mut out: Vec<LobeRun> = Vec::new();
        for i in 0..self.points.len().saturating_sub(1) {
            let style = (
                self.destabilising[i],
                self.boundary[i] && self.boundary[i + 1],
            );
            match out.last_mut() {
                Some(r) if (r.0, r.1) == style => r.2.push(self.points[i + 1]),
                _ => out.push((style.0, style.1, vec![self.points[i], self.points[i + 1]])),
            }
        }
        out
    }
}

/// A boundary read from a lobes file, in (rad/s, kN).
#[derive(Debug, Clone, Default)]
pub(super) struct Boundary {
    /// Curves of Hopf points (direction, points), linked between neighbouring Omega0
    /// values: files without a `lobe` column.
    pub(super) curves: Vec<(String, Vec<(f64, f64)>)>,
    /// The lobes of an exact lobes file (with `lobe`, `piece` and `on_boundary`).
    pub(super) lobes: Vec<LobeLine>,
    /// Double Hopf points.
    pub(super) double_hopf: Vec<(f64, f64)>,
    /// N of the file (0 when unknown).
    pub(super) modes: BTreeSet<u32>,
    pub(super) params: BTreeMap<String, f64>,
    pub(super) name: String,
}

pub(super) fn read_boundary(t: &Table, option: PlotOption) -> Result<Boundary> {
    for c in required(Kind::Lobes) {
        if !t.has(c) {
            return Err(Error::Option {
                option,
                value: t.path.display().to_string(),
                rule: format!("not a `drillsweep lobes` file: no column `{c}`"),
            });
        }
    }
    let om = t.f64s_required("omega0")?;
    let w0 = t.f64s_required("w0")?;
    let kind = t.strs("kind")?;
    let dir = t.strs("direction")?;
    if ["lobe", "piece", "on_boundary", "omega"]
        .iter()
        .all(|c| t.has(c))
    {
        return read_lobes(t, &om, &w0, &kind, &dir);
    }
    let mut hopf = Vec::new();
    let mut dh = Vec::new();
    for i in 0..om.len() {
        let p = (om[i], w0[i] / 1e3);
        if kind[i].as_deref() == Some("double_hopf") {
            dh.push(p);
        } else {
            hopf.push((p.0, p.1, dir[i].clone().unwrap_or_default()));
        }
    }
    let span = hopf.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max)
        - hopf.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    // Neighbouring Omega0 values only are joined; 15 % of the W0 span keeps the steep
    // sides of a lobe in one curve.
    let curves = link_curves(&hopf, (span * 0.15).max(1e-9));
    Ok(Boundary {
        curves,
        lobes: vec![],
        double_hopf: dh,
        modes: t.distinct_modes()?,
        params: t.params(),
        name: t.parameter_set(),
    })
}

/// The lobes of an exact lobes file: rows grouped by (lobe, piece), in increasing
/// `omega` (the curve's parameter).
fn read_lobes(
    t: &Table,
    om: &[f64],
    w0: &[f64],
    kind: &[Option<String>],
    dir: &[Option<String>],
) -> Result<Boundary> {
    let omega = t.f64s_required("omega")?;
    let lobe = t.u32s("lobe")?;
    let piece = t.u32s("piece")?;
    let on = t.bools("on_boundary")?;
    let mut by: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    let mut dh = Vec::new();
    for i in 0..om.len() {
        if kind[i].as_deref() == Some("double_hopf") {
            dh.push((om[i], w0[i] / 1e3));
        } else if let (Some(l), Some(p)) = (lobe[i], piece[i]) {
            by.entry((l, p)).or_default().push(i);
        }
    }
    let lobes = by
        .into_iter()
        .map(|((l, _), mut rows)| {
            rows.sort_by(|&a, &b| omega[a].total_cmp(&omega[b]));
            LobeLine {
                lobe: l,
                points: rows.iter().map(|&i| (om[i], w0[i] / 1e3)).collect(),
                destabilising: rows
                    .iter()
                    .map(|&i| dir[i].as_deref() == Some("destabilising"))
                    .collect(),
                boundary: rows.iter().map(|&i| on[i] == Some(true)).collect(),
            }
        })
        .collect();
    Ok(Boundary {
        curves: vec![],
        lobes,
        double_hopf: dh,
        modes: t.distinct_modes()?,
        params: t.params(),
        name: t.parameter_set(),
    })
}

/// Labelled curves, each a list of (Omega0 in rad/s, W0 in kN) points.
pub(super) type Curves = Vec<(String, Vec<(f64, f64)>)>;

/// The stability map to draw.
pub(super) struct StabilityChart {
    pub(super) grid: GridMap<f64>,
    pub(super) scale: Diverging,
    /// Boundary from a lobes file, or the grid's zero contour.
    pub(super) boundary: Option<Boundary>,
    pub(super) contour: Vec<[(f64, f64); 2]>,
    pub(super) missing: usize,
    /// The x and y axes.
    pub(super) axes: (AxisInfo, AxisInfo),
    /// The bistable ranges of an orbits file (`--orbits`).
    pub(super) bistable: Option<super::orbits::Bistable>,
}

pub(super) struct EventsChart {
    pub(super) grid: GridMap<Event>,
    pub(super) counts: BTreeMap<Event, usize>,
    pub(super) frontier: Curves,
    pub(super) frontier_points: usize,
    /// The x and y axes.
    pub(super) axes: (AxisInfo, AxisInfo),
}

pub(super) struct ConvergenceChart {
    pub(super) series: Vec<(String, Vec<(f64, f64)>)>,
    pub(super) quantity: String,
}

pub(super) enum ChartData {
    Stability(StabilityChart),
    Events(EventsChart),
    Convergence(ConvergenceChart),
    Lobes(Boundary, Option<super::orbits::Bistable>),
    Orbits(super::orbits::OrbitsChart),
    /// A 1-D sweep: the quantity against its one axis.
    Line(LineChart),
    /// A trajectory file's time series.
    Trajectory(TrajectoryChart),
    /// A categorical map (regimes, severity bands).
    Categories(super::categories::CategoryChart),
}

/// The N to map: `--modes` (which must be in the file) or the largest.
pub(super) fn pick_modes(
    t: &Table,
    want: Option<u32>,
    notes: &mut Vec<String>,
) -> Result<(u32, String)> {
    if !t.has("modes") {
        // A file without the column has no N to name (and nothing for --modes to pick).
        if let Some(n) = want {
            return Err(Error::Option {
                option: PlotOption::Modes,
                value: n.to_string(),
                rule: format!("{} has no `modes` column", t.path.display()),
            });
        }
        return Ok((0, String::new()));
    }
    let all = t.distinct_modes()?;
    let list = all
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let n = match want {
        Some(n) if all.contains(&n) => n,
        Some(n) => {
            return Err(Error::Option {
                option: PlotOption::Modes,
                value: n.to_string(),
                rule: format!("the file holds N = {list} only"),
            })
        }
        None => *all.iter().next_back().ok_or_else(|| Error::Option {
            option: PlotOption::Input,
            value: t.path.display().to_string(),
            rule: "has no rows: nothing to plot".into(),
        })?,
    };
    let label = if all.len() > 1 {
        let how = if want.is_some() {
            "--modes"
        } else {
            "the largest; --modes picks another"
        };
        notes.push(format!("the file holds N = {list}; mapped N = {n} ({how})"));
        format!("N = {n} (of {list})")
    } else {
        format!("N = {n}")
    };
    Ok((n, label))
}

pub(super) fn grid_err(t: &Table) -> impl Fn(String) -> Error + '_ {
    move |m| drillsweep_sweep::Error::damaged(&t.path, m).into()
}

/// The plane of the N mapped, and the title's N label with the plane's fixed values.
pub(super) fn plane_of(
    t: &Table,
    a: &PlotOptions,
    notes: &mut Vec<String>,
) -> Result<(Plane, String)> {
    let (n, nlabel) = pick_modes(t, a.modes, notes)?;
    let modes = t.modes()?;
    let rows = (0..modes.len()).filter(|&i| modes[i] == n).collect();
    let plane = pick_plane(t, a, rows)?;
    let mut label = nlabel;
    for f in &plane.fixed {
        if !label.is_empty() {
            label.push_str(", ");
        }
        label.push_str(f);
    }
    if !plane.is_default() {
        for (option, v) in [
            (PlotOption::Boundary, &a.boundary),
            (PlotOption::Frontier, &a.frontier),
            (PlotOption::Orbits, &a.orbits),
        ] {
            if let Some(p) = v {
                return Err(Error::Option {
                    option,
                    value: p.display().to_string(),
                    rule: "is drawn on the (Omega0, W0) plane only (--x omega0 --y w0)".into(),
                });
            }
        }
    }
    Ok((plane, label))
}

pub(super) fn stability_chart(
    t: &Table,
    a: &PlotOptions,
    notes: &mut Vec<String>,
) -> Result<(ChartData, String)> {
    let (plane, nlabel) = plane_of(t, a, notes)?;
    let sa = t.f64s("spectral_abscissa")?;
    let xv = t.f64s_required(&plane.x.column)?;
    let Some(yaxis) = plane.y.clone() else {
        let points = plane
            .rows
            .iter()
            .map(|&i| (xv[i], sa[i].filter(|v| v.is_finite())))
            .collect();
        let title = titled("Spectral abscissa", &t.parameter_set(), &nlabel);
        return Ok((
            ChartData::Line(LineChart::values(
                plane.x,
                "spectral abscissa (1/s): > 0 unstable",
                points,
            )),
            title,
        ));
    };
    let yv = t.f64s_required(&yaxis.column)?;
    let pts: Vec<(f64, f64, Option<f64>)> = plane
        .rows
        .iter()
        .map(|&i| (xv[i], yv[i], sa[i].filter(|v| v.is_finite())))
        .collect();
    let grid = GridMap::from_points(&pts).map_err(grid_err(t))?;
    // Points without a verdict (cells of a scattered file hold no point: not counted).
    let missing = grid
        .values
        .iter()
        .zip(&grid.present)
        .filter(|(v, p)| v.is_none() && **p)
        .count();
    let scale = Diverging::fit(grid.values.iter().flatten().copied(), a.scale);
    let n = t
        .modes()?
        .get(plane.rows.first().copied().unwrap_or(0))
        .copied()
        .unwrap_or(0);
    let boundary = boundary_overlay(t, a, n, notes)?;
    let contour = match boundary {
        Some(_) => vec![],
        None => zero_contour(&grid),
    };
    let title = titled("Stability map", &t.parameter_set(), &nlabel);
    Ok((
        ChartData::Stability(StabilityChart {
            grid,
            scale,
            boundary,
            contour,
            missing,
            axes: (plane.x, yaxis),
            bistable: a.orbits.as_deref().map(read_bistable).transpose()?,
        }),
        title,
    ))
}

/// The `--boundary` lobes file drawn over a map of N = `n`, with a note for other base
/// parameters or another N than the map's; `None` without the option.
pub(super) fn boundary_overlay(
    t: &Table,
    a: &PlotOptions,
    n: u32,
    notes: &mut Vec<String>,
) -> Result<Option<Boundary>> {
    let Some(p) = &a.boundary else {
        return Ok(None);
    };
    let bt = Table::read(p)?;
    let b = read_boundary(&bt, PlotOption::Boundary)?;
    let diff = param_differences(&t.params(), &b.params);
    if !diff.is_empty() {
        notes.push(format!(
            "--boundary {} has other base parameters than the map: {}",
            p.display(),
            diff.join(", ")
        ));
    }
    if !b.modes.is_empty() && !b.modes.contains(&n) {
        notes.push(format!(
            "--boundary {} is for N = {:?}, the map for N = {n}",
            p.display(),
            b.modes
        ));
    }
    Ok(Some(b))
}

/// The frontier file `p` drawn over a first-event map of N = `n`: its points (the middle
/// of each W0 bracket, kN) linked into curves by outcome pair, and their number; a note
/// for the points of another N and for a simulation or base parameters unlike the map's.
fn frontier_overlay(
    t: &Table,
    p: &Path,
    n: u32,
    grid: &GridMap<Event>,
    notes: &mut Vec<String>,
) -> Result<(Curves, usize)> {
    let ft = Table::read(p)?;
    for c in ["omega0", "w0_low", "w0_high", "outcome_low", "outcome_high"] {
        if !ft.has(c) {
            return Err(Error::Option {
                option: PlotOption::Frontier,
                value: p.display().to_string(),
                rule: format!("not a `drillsweep frontier` file: no column `{c}`"),
            });
        }
    }
    let fo = ft.f64s_required("omega0")?;
    let lo = ft.f64s_required("w0_low")?;
    let hi = ft.f64s_required("w0_high")?;
    let ol = ft.strs("outcome_low")?;
    let oh = ft.strs("outcome_high")?;
    let fm = ft.modes()?;
    let pts: Vec<(f64, f64, String)> = (0..fo.len())
        .filter(|&i| fm[i] == n || fm[i] == 0)
        .map(|i| {
            let key = format!(
                "{} | {}",
                ol[i].as_deref().unwrap_or("?"),
                oh[i].as_deref().unwrap_or("?")
            );
            (fo[i], (lo[i] + hi[i]) / 2e3, key)
        })
        .collect();
    if pts.len() < fo.len() {
        notes.push(format!(
            "--frontier: {} of {} points are for another N",
            fo.len() - pts.len(),
            fo.len()
        ));
    }
    let sim_diff = simulation_differences(
        t.meta("drillsweep.spec").unwrap_or(""),
        ft.meta("drillsweep.spec").unwrap_or(""),
    );
    if !sim_diff.is_empty() {
        notes.push(format!(
            "--frontier {} was simulated with another [simulation]: {}",
            p.display(),
            sim_diff.join(", ")
        ));
    }
    let diff = param_differences(&t.params(), &ft.params());
    if !diff.is_empty() {
        notes.push(format!(
            "--frontier {} has other base parameters than the map: {}",
            p.display(),
            diff.join(", ")
        ));
    }
    let span =
        (grid.ys.last().copied().unwrap_or(0.0) - grid.ys.first().copied().unwrap_or(0.0)) / 1e3;
    Ok((link_curves(&pts, (span * 0.1).max(1e-9)), pts.len()))
}

pub(super) fn events_chart(
    t: &Table,
    a: &PlotOptions,
    notes: &mut Vec<String>,
) -> Result<(ChartData, String)> {
    let (plane, nlabel) = plane_of(t, a, notes)?;
    let status = t.strs("status")?;
    let outcome = t.strs("outcome")?;
    let event = |i: usize| Event::of(status[i].as_deref(), outcome[i].as_deref());
    let xv = t.f64s_required(&plane.x.column)?;
    let Some(yaxis) = plane.y.clone() else {
        let points = plane.rows.iter().map(|&i| (xv[i], event(i))).collect();
        let title = titled("First event", &t.parameter_set(), &nlabel);
        return Ok((ChartData::Line(LineChart::events(plane.x, points)), title));
    };
    let yv = t.f64s_required(&yaxis.column)?;
    let pts: Vec<(f64, f64, Option<Event>)> = plane
        .rows
        .iter()
        .map(|&i| (xv[i], yv[i], Some(event(i))))
        .collect();
    let grid = GridMap::from_points(&pts).map_err(grid_err(t))?;
    let mut counts = BTreeMap::new();
    for e in grid.values.iter().flatten() {
        *counts.entry(*e).or_insert(0) += 1;
    }
    let n = t
        .modes()?
        .get(plane.rows.first().copied().unwrap_or(0))
        .copied()
        .unwrap_or(0);
    let (frontier, frontier_points) = match &a.frontier {
        Some(p) => frontier_overlay(t, p, n, &grid, notes)?,
        None => (vec![], 0),
    };
    let title = titled("First event", &t.parameter_set(), &nlabel);
    Ok((
        ChartData::Events(EventsChart {
            grid,
            counts,
            frontier,
            frontier_points,
            axes: (plane.x, yaxis),
        }),
        title,
    ))
}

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
    let om = t.f64s_required("omega0")?;
    let w0 = t.f64s_required("w0")?;
    let list = all
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if !t.has("rightmost_re") && t.has("outcome") {
        // A first-event map: how its classes converge.
        let outcome = t.strs("outcome")?;
        let status = t.strs("status")?;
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
    let re = t.f64s("rightmost_re")?;
    let err = t.f64s("rightmost_error")?;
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

    #[test]
    fn events_from_status_and_outcome() {
        assert_eq!(
            Event::of(Some("ok"), Some("bounce_first")),
            Event::BounceFirst
        );
        assert_eq!(
            Event::of(Some("ok"), Some("stick_first")),
            Event::StickFirst
        );
        assert_eq!(Event::of(Some("ok"), Some("none")), Event::None);
        assert_eq!(Event::of(Some("failed"), Some("failed")), Event::Failed);
        assert_eq!(Event::of(Some("failed"), None), Event::Failed);
        assert_eq!(
            Event::of(Some("invalid_params"), None),
            Event::InvalidParams
        );
        let colours: BTreeSet<(u8, u8, u8)> = Event::ALL
            .iter()
            .map(|e| {
                let c = e.colour();
                (c.0, c.1, c.2)
            })
            .collect();
        assert_eq!(colours.len(), Event::ALL.len());
    }
}
