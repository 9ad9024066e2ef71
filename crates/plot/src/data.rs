//! What each chart shows, picked from a file: the grids and events, with notes on what
//! was chosen (the boundary drawn on top is `lobe_data`'s, the convergence
//! series `convergence`'s).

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
    if !t.has(columns::MODES) {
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
    let sa = t.f64s(columns::SPECTRAL_ABSCISSA)?;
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

pub(super) fn events_chart(
    t: &Table,
    a: &PlotOptions,
    notes: &mut Vec<String>,
) -> Result<(ChartData, String)> {
    let (plane, nlabel) = plane_of(t, a, notes)?;
    let status = t.strs(columns::STATUS)?;
    let outcome = t.strs(columns::OUTCOME)?;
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

#[cfg(test)]
mod tests {
    use super::*;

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
