//! Categorical maps of runs through stick-slip (docs/model.md section 7): the long-run
//! `regime` of each point, and its stick-slip `severity` in bands. Either has the
//! stability boundary on top: a `--boundary` lobes file, or else the zero contour of the
//! file's own `spectral_abscissa` when it has one.

use super::*;

/// A category of a map: its label and colour.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Category {
    pub(super) label: String,
    pub(super) colour: RGBColor,
}

fn cat(label: &str, (r, g, b): (u8, u8, u8)) -> Category {
    Category {
        label: label.to_string(),
        colour: RGBColor(r, g, b),
    }
}

/// The last categories of every map: rows without a value of their own.
const ENDED: usize = 0;
const FAILED: usize = 1;
const INVALID: usize = 2;

fn trailing(ended: &str) -> [Category; 3] {
    [
        cat(ended, (204, 121, 167)),
        cat("failed", (0, 0, 0)),
        cat("invalid_params", (170, 170, 170)),
    ]
}

/// The regimes in legend order, then the rows without one.
pub(super) fn regime_categories() -> Vec<Category> {
    let mut v = vec![
        cat("steady", (204, 235, 197)),
        cat("oscillating", (86, 180, 233)),
        cat("stick_slip", (0, 114, 178)),
        cat("bit_bounce", (230, 159, 0)),
        cat("stick_slip_and_bounce", (213, 94, 0)),
    ];
    v.extend(trailing("ended early (no regime)"));
    v
}

/// The severity bands (lower edges, -): below 0.01 is drilling without stick-slip, from
/// 1 on the bit stops in every cycle.
pub(super) const SEVERITY_BANDS: [f64; 6] = [0.0, 0.01, 0.25, 0.5, 1.0, 1.5];

/// The severity bands in order (a sequential palette, pale to dark), then the rows
/// without a severity.
pub(super) fn severity_categories() -> Vec<Category> {
    let colours = [
        (255, 255, 204),
        (254, 217, 118),
        (253, 141, 60),
        (227, 26, 28),
        (177, 0, 38),
        (90, 0, 30),
    ];
    let mut v: Vec<Category> = SEVERITY_BANDS
        .iter()
        .zip(colours)
        .enumerate()
        .map(|(k, (&lo, c))| match SEVERITY_BANDS.get(k + 1) {
            Some(hi) => cat(&format!("{} to {}", short(lo), short(*hi)), c),
            None => cat(&format!("{} and more", short(lo)), c),
        })
        .collect();
    v.extend(trailing("ended before its window"));
    v
}

/// The band of a severity value (-).
pub(super) fn severity_band(s: f64) -> usize {
    SEVERITY_BANDS.iter().rposition(|&lo| s >= lo).unwrap_or(0)
}

/// A categorical map: the category index of every point.
pub(super) struct CategoryChart {
    pub(super) grid: GridMap<usize>,
    pub(super) categories: Vec<Category>,
    /// What the categories are, above the legend.
    pub(super) heading: &'static str,
    pub(super) boundary: Option<Boundary>,
    /// The zero contour of the file's spectral abscissa (without `--boundary`).
    pub(super) contour: Vec<[(f64, f64); 2]>,
    /// The x and y axes.
    pub(super) axes: (AxisInfo, AxisInfo),
}

/// Which map of a long-run file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LongRunMap {
    /// The `regime` column.
    Regimes,
    /// The `severity` column, in bands.
    Severity,
}

/// The categories of `which`, its legend heading and title, and the category of each
/// row of `t` that has a value.
#[allow(clippy::type_complexity)]
fn long_run_values(
    t: &Table,
    which: LongRunMap,
) -> Result<(
    Vec<Category>,
    &'static str,
    &'static str,
    Vec<Option<usize>>,
)> {
    Ok(match which {
        LongRunMap::Regimes => {
            let cats = regime_categories();
            let regime = t.strs(columns::REGIME)?;
            let idx = regime
                .iter()
                .map(|r| {
                    r.as_deref()
                        .and_then(|r| cats.iter().position(|c| c.label == r))
                })
                .collect();
            (cats, "regime", "Regime", idx)
        }
        LongRunMap::Severity => {
            let sev = t.f64s(columns::SEVERITY)?;
            let idx = sev
                .iter()
                .map(|s| s.filter(|s| s.is_finite()).map(severity_band))
                .collect();
            (
                severity_categories(),
                "stick-slip severity",
                "Severity",
                idx,
            )
        }
    })
}

/// The zero contour of the file's own spectral abscissa on the plane's rows (x and y
/// values of every row), or none when the file has no stability columns.
fn own_boundary(
    t: &Table,
    rows: &[usize],
    (xv, yv): (&[f64], &[f64]),
) -> Result<Vec<[(f64, f64); 2]>> {
    if !t.has(columns::SPECTRAL_ABSCISSA) {
        return Ok(vec![]);
    }
    let sa = t.f64s(columns::SPECTRAL_ABSCISSA)?;
    let pts: Vec<(f64, f64, Option<f64>)> = rows
        .iter()
        .map(|&i| (xv[i], yv[i], sa[i].filter(|v| v.is_finite())))
        .collect();
    Ok(zero_contour(
        &GridMap::from_points(&pts).map_err(grid_err(t))?,
    ))
}

/// The regime or severity map of a sweep file run with `until = "horizon"`.
pub(super) fn category_chart(
    t: &Table,
    a: &PlotOptions,
    which: LongRunMap,
    notes: &mut Vec<String>,
) -> Result<(ChartData, String)> {
    let (plane, nlabel) = plane_of(t, a, notes)?;
    let status = t.strs(columns::STATUS)?;
    let xv = t.f64s_required(&plane.x.column)?;
    let (categories, heading, title, values) = long_run_values(t, which)?;
    let base = categories.len() - 3;
    let category = |i: usize| match (status[i].as_deref(), values[i]) {
        (Some("invalid_params"), _) => base + INVALID,
        (_, Some(k)) => k,
        (Some("failed"), None) => base + FAILED,
        _ => base + ENDED,
    };
    if plane.rows.iter().all(|&i| values[i].is_none()) {
        return Err(bad(
            PlotOption::Kind,
            a.kind.map_or("", |k| k.as_str()),
            "the file has no long-run statistics: run it with [simulation] until = \"horizon\"",
        ));
    }
    let Some(yaxis) = plane.y.clone() else {
        return Err(bad(
            PlotOption::Kind,
            a.kind.map_or("", |k| k.as_str()),
            "is a map: the file sweeps one axis only (use --kind events for a line)",
        ));
    };
    let yv = t.f64s_required(&yaxis.column)?;
    let pts: Vec<(f64, f64, Option<usize>)> = plane
        .rows
        .iter()
        .map(|&i| (xv[i], yv[i], Some(category(i))))
        .collect();
    let grid = GridMap::from_points(&pts).map_err(grid_err(t))?;
    let n = t
        .modes()?
        .get(plane.rows.first().copied().unwrap_or(0))
        .copied()
        .unwrap_or(0);
    let boundary = boundary_overlay(t, a, n, notes)?;
    let contour = match boundary {
        None => own_boundary(t, &plane.rows, (&xv, &yv))?,
        Some(_) => vec![],
    };
    let title = titled(title, &t.parameter_set(), &nlabel);
    Ok((
        ChartData::Categories(CategoryChart {
            grid,
            categories,
            heading,
            boundary,
            contour,
            axes: (plane.x, yaxis),
        }),
        title,
    ))
}

/// Draws a categorical map with its boundary and a legend of the categories present.
pub(super) fn draw_categories<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &CategoryChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 210)?;
    let (mut chart, xe, ye) =
        draw_grid_map(&main, &c.grid, &c.axes, None, |&k| c.categories[k].colour)?;
    let (xr, yr) = (xe[0]..=xe[xe.len() - 1], ye[0]..=ye[ye.len() - 1]);
    let inside = |p: &(f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    let mut overlay = match &c.boundary {
        Some(b) => draw_boundary(&mut chart, b, &inside)?,
        None if !c.contour.is_empty() => {
            let kn = |p: (f64, f64)| (c.axes.0.shown(p.0), c.axes.1.shown(p.1));
            chart.draw_series(
                c.contour
                    .iter()
                    .map(|s| PathElement::new(vec![kn(s[0]), kn(s[1])], BLACK.stroke_width(2))),
            )?;
            vec![Legend::Line(BLACK, 2, "stability boundary (grid)".into())]
        }
        None => vec![],
    };
    let mut counts = vec![0usize; c.categories.len()];
    for &k in c.grid.values.iter().flatten() {
        counts[k] += 1;
    }
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    let mut legend: Vec<Legend> = c
        .categories
        .iter()
        .zip(&counts)
        .filter(|(_, &n)| n > 0)
        .map(|(k, n)| Legend::Swatch(k.colour, format!("{} ({n})", k.label)))
        .collect();
    legend.append(&mut overlay);
    legend.push(Legend::Note(format!(
        "{} grid points",
        counts.iter().sum::<usize>()
    )));
    side.draw_text(
        c.heading,
        &font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        (12, top + 6),
    )?;
    draw_legend(&side, 12, top + 32, &legend)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn severity_bands_take_their_lower_edge() {
        assert_eq!(severity_band(0.0), 0);
        assert_eq!(severity_band(0.009), 0);
        assert_eq!(severity_band(0.01), 1);
        assert_eq!(severity_band(0.99), 3);
        assert_eq!(severity_band(1.0), 4);
        assert_eq!(severity_band(7.0), 5);
        let cats = severity_categories();
        assert_eq!(cats[0].label, "0 to 0.01");
        assert_eq!(cats[5].label, "1.5 and more");
        assert_eq!(cats.len(), SEVERITY_BANDS.len() + 3);
    }

    #[test]
    fn regime_labels_are_the_column_values() {
        let cats = regime_categories();
        for r in drillsweep_model::simulate::Regime::ALL {
            assert!(cats.iter().any(|c| c.label == r.as_str()), "{}", r.as_str());
        }
    }
}
