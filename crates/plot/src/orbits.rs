//! Charts of a `drillsweep orbits` file: the bifurcation diagram (a measure of the
//! orbits against W0, one line per branch, stable solid, unstable dashed, special
//! points marked), and the bistable ranges drawn over a stability map or a lobes chart
//! (the band from the fold of the cycles to the Hopf point shaded, the fold curve
//! drawn).

use super::*;

/// The measures a bifurcation diagram can show (`--y`), with their axis labels.
pub const MEASURES: [(&str, &str); 6] = [
    (columns::AMP_W, "amp_w, bit-speed amplitude (rad/s)"),
    (columns::AMP_X, "amp_x, axial amplitude (m)"),
    (columns::PERIOD, "period (s)"),
    (columns::MIN_CHIP, "min_chip, least chip / c0 (-)"),
    (
        columns::MIN_SPEED,
        "min_speed, least bit speed / Omega0 (-)",
    ),
    (
        columns::FLOQUET_MAX,
        "floquet_max, largest multiplier modulus (-)",
    ),
];

/// One branch: its Omega0, its points `(x, measure, stable)` in arclength order, and
/// its special points `(label, (x, measure))`; `x` is W0 in kN, or the value of the
/// continued parameter of a branch in another one.
pub(super) struct BranchLine {
    omega0: f64,
    points: Vec<(f64, f64, bool)>,
    specials: Vec<(String, (f64, f64))>,
}

/// The bifurcation diagram to draw.
pub(super) struct OrbitsChart {
    branches: Vec<BranchLine>,
    label: &'static str,
    /// The x axis: W0 in kN, or the continued parameter of the file in its unit.
    x_label: String,
}

/// The bistable ranges of an orbits file: `(Omega0 in rad/s, fold W0 in kN, Hopf W0 in
/// kN)` in Omega0 order, with the file's Omega0 values (to tell neighbours apart).
pub(super) struct Bistable {
    bands: Vec<(f64, f64, f64)>,
    omega0: Vec<f64>,
}

/// The rows of each branch of an orbits file, in file order.
fn branch_rows(t: &Table) -> Result<BTreeMap<u32, Vec<usize>>> {
    let branch = t.u32s(columns::BRANCH)?;
    let mut by: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (i, b) in branch.iter().enumerate() {
        let b = b.ok_or_else(|| t.bad(columns::BRANCH, "has a null".into()))?;
        by.entry(b).or_default().push(i);
    }
    Ok(by)
}

/// The measure of `--y` (default `amp_w`) and its label; `x` is the file's x axis, the
/// continued parameter (`w0` unless the file names another).
fn measure(a: &PlotOptions, x: &str) -> Result<(&'static str, &'static str)> {
    if let Some(given) = a.x.as_deref().filter(|g| *g != x) {
        return Err(bad(
            PlotOption::X,
            given,
            format!("a bifurcation diagram has its continued parameter (`{x}`) on its x axis"),
        ));
    }
    if !a.fixed.is_empty() {
        return Err(bad(
            PlotOption::Where,
            &a.fixed[0].0,
            "is for maps of sweep files; an orbits file draws every branch",
        ));
    }
    let want = a.y.as_deref().unwrap_or(columns::AMP_W);
    MEASURES
        .iter()
        .find(|(c, _)| *c == want)
        .copied()
        .ok_or_else(|| {
            let names: Vec<&str> = MEASURES.iter().map(|m| m.0).collect();
            bad(
                PlotOption::Y,
                want,
                format!("must be one of {}", names.join(", ")),
            )
        })
}

/// The bifurcation diagram of an orbits file, and its title.
pub(super) fn orbits_chart(t: &Table, a: &PlotOptions) -> Result<(ChartData, String)> {
    if let Some(n) = a.modes {
        return Err(bad(
            PlotOption::Modes,
            n,
            "an orbits file has one N; --modes is for --kind stability or events",
        ));
    }
    // A branch in another parameter than W0 has it in `value`, named in `parameter`.
    let (x, x_label, against) = match t.strs(columns::PARAMETER) {
        Ok(names) if t.has(columns::VALUE) => {
            let name = names.iter().flatten().next().cloned().unwrap_or_default();
            let unit = drillsweep_model::Params::unit(&name).unwrap_or("?");
            let x = t.f64s_required(columns::VALUE)?;
            (x, format!("{name} ({unit})"), name)
        }
        _ => {
            let w0 = t.f64s_required(columns::W0)?;
            let kn = w0.iter().map(|w| w / 1e3).collect();
            (kn, "W0, weight on bit (kN)".to_string(), "W0".to_string())
        }
    };
    let name = if against == "W0" {
        "w0"
    } else {
        against.as_str()
    };
    let (column, label) = measure(a, name)?;
    let (om, y) = (t.f64s_required(columns::OMEGA0)?, t.f64s_required(column)?);
    let stable = t.bools(columns::STABLE)?;
    let special = t.strs(columns::SPECIAL)?;
    let branches = branch_rows(t)?
        .into_values()
        .map(|rows| BranchLine {
            omega0: om[rows[0]],
            points: rows
                .iter()
                .map(|&i| (x[i], y[i], stable[i] == Some(true)))
                .collect(),
            specials: rows
                .iter()
                .filter_map(|&i| {
                    let s = special[i].clone()?;
                    (s != "none").then_some((s, (x[i], y[i])))
                })
                .collect(),
        })
        .collect();
    let n = t.modes()?.first().copied().unwrap_or(0);
    let title = titled(
        &format!("Periodic orbits: {column} against {against}"),
        &t.parameter_set(),
        &format!("N = {n}"),
    );
    let chart = OrbitsChart {
        branches,
        label,
        x_label,
    };
    Ok((ChartData::Orbits(chart), title))
}

/// The bistable ranges of the orbits file `path` (the `--orbits` overlay): for each
/// subcritical branch from a Hopf point on the stability boundary whose cycle is stable
/// right after its fold, from the fold to the Hopf point.
pub(super) fn read_bistable(path: &Path) -> Result<Bistable> {
    let t = Table::read(path)?;
    let needed = [
        columns::BRANCH,
        columns::OMEGA0,
        columns::W0,
        columns::SPECIAL,
        columns::STABLE,
        columns::CRITICALITY,
        columns::HOPF_ON_BOUNDARY,
    ];
    if let Some(c) = needed.iter().find(|c| !t.has(c)) {
        return Err(bad(
            PlotOption::Orbits,
            path.display(),
            format!("is not a `drillsweep orbits` file (no column `{c}`)"),
        ));
    }
    if t.has(columns::PARAMETER) {
        return Err(bad(
            PlotOption::Orbits,
            path.display(),
            "holds branches in a parameter other than W0; the overlay draws bistable W0 ranges over the (Omega0, W0) plane",
        ));
    }
    let (w0, om) = (
        t.f64s_required(columns::W0)?,
        t.f64s_required(columns::OMEGA0)?,
    );
    let (stable, special, crit) = (
        t.bools(columns::STABLE)?,
        t.strs(columns::SPECIAL)?,
        t.strs(columns::CRITICALITY)?,
    );
    // Files of `hopf = "all"` hold branches from Hopf points off the boundary, where
    // steady drilling is unstable on both sides: no bistability there.
    let on = t.bools(columns::HOPF_ON_BOUNDARY)?;
    let is = |i: usize, s: &str| special[i].as_deref() == Some(s);
    let mut bands = Vec::new();
    for rows in branch_rows(&t)?.into_values() {
        let sub = crit[rows[0]].as_deref() == Some("subcritical") && on[rows[0]] == Some(true);
        let hopf = rows.iter().find(|&&i| is(i, "hopf"));
        let fold = rows.iter().position(|&i| is(i, "fold"));
        if let (true, Some(&h), Some(k)) = (sub, hopf, fold) {
            if rows.get(k + 1).is_some_and(|&i| stable[i] == Some(true)) {
                bands.push((om[h], w0[rows[k]] / 1e3, w0[h] / 1e3));
            }
        }
    }
    bands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut omega0: Vec<f64> = om.clone();
    omega0.sort_by(f64::total_cmp);
    omega0.dedup();
    Ok(Bistable { bands, omega0 })
}

impl Bistable {
    /// The bands in runs over neighbouring Omega0 values of the file (a gap, where no
    /// branch is bistable, ends a run).
    fn runs(&self) -> Vec<Vec<(f64, f64, f64)>> {
        let index = |w: f64| self.omega0.iter().position(|&v| v == w);
        let mut out: Vec<Vec<(f64, f64, f64)>> = Vec::new();
        let mut last: Option<usize> = None;
        for &b in &self.bands {
            let i = index(b.0);
            match (out.last_mut(), last, i) {
                (Some(run), Some(l), Some(i)) if i == l + 1 => run.push(b),
                // A second band at the same Omega0 (another branch) is left out.
                (Some(_), Some(l), Some(i)) if i == l => continue,
                _ => out.push(vec![b]),
            }
            last = i;
        }
        out
    }
}

/// The colour of the bistable overlay.
const BISTABLE: RGBColor = RGBColor(230, 120, 0);

/// Draws the bistable ranges on a chart in (rad/s, kN) and returns their legend.
pub(super) fn draw_bistable<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    b: &Bistable,
) -> DrawResult<Vec<Legend>>
where
    DB::ErrorType: 'static,
{
    let fill = BISTABLE.mix(0.35).filled();
    for run in b.runs() {
        if run.len() == 1 {
            let (x, lo, hi) = run[0];
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, lo), (x, hi)],
                BISTABLE.stroke_width(3),
            )))?;
            continue;
        }
        let mut poly: Vec<(f64, f64)> = run.iter().map(|r| (r.0, r.1)).collect();
        poly.extend(run.iter().rev().map(|r| (r.0, r.2)));
        chart.draw_series(std::iter::once(Polygon::new(poly, fill)))?;
        chart.draw_series(LineSeries::new(
            run.iter().map(|r| (r.0, r.1)),
            BISTABLE.stroke_width(2),
        ))?;
    }
    Ok(vec![
        Legend::Swatch(
            over_white(BISTABLE, 0.35),
            format!("bistable ({} Omega0)", b.bands.len()),
        ),
        Legend::Line(BISTABLE, 2, "fold of cycles".into()),
    ])
}

/// `c` at opacity `alpha` over white (the swatch of a translucent fill).
fn over_white(c: RGBColor, alpha: f64) -> RGBColor {
    let m = |x: u8| (alpha * x as f64 + (1.0 - alpha) * 255.0).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// The colour of branch `k` of `n`, by its Omega0 order.
fn branch_colour(k: usize, n: usize) -> RGBColor {
    let t = if n > 1 {
        k as f64 / (n - 1) as f64
    } else {
        0.0
    };
    // The blue half and the red half of the ramp, skipping its pale middle.
    ramp(if t < 0.5 {
        -1.0 + 1.2 * t
    } else {
        0.4 + 1.2 * (t - 0.5)
    })
}

/// The marker of a special point.
fn draw_special<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    what: &str,
    p: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match what {
        "hopf" => chart.draw_series(std::iter::once(Circle::new(p, 4, BLACK.filled())))?,
        "fold" => chart.draw_series(std::iter::once(TriangleMarker::new(
            p,
            8,
            BISTABLE.filled(),
        )))?,
        "grazing" => chart.draw_series(std::iter::once(Circle::new(
            p,
            5,
            RGBColor(0, 120, 200).filled(),
        )))?,
        "stick_touch" => chart.draw_series(std::iter::once(Cross::new(
            p,
            5,
            RGBColor(200, 0, 0).stroke_width(2),
        )))?,
        _ => chart.draw_series(std::iter::once(Circle::new(
            p,
            5,
            RGBColor(120, 0, 160).stroke_width(2),
        )))?,
    };
    Ok(())
}

/// The axis ranges of a bifurcation diagram, padded by 4 %.
fn diagram_ranges(c: &OrbitsChart) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let pts = c.branches.iter().flat_map(|b| b.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y, _) in pts.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let pad = |a: f64, b: f64| {
        if b > a {
            (b - a) * 0.04
        } else {
            a.abs().max(1e-3) * 0.05
        }
    };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    (x0 - px..x1 + px, y0 - py..y1 + py)
}

/// Draws the bifurcation diagram.
pub(super) fn draw_orbits<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &OrbitsChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 210)?;
    let (xs, ys) = diagram_ranges(c);
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(xs, ys)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label.as_str())
        .y_desc(c.label)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(218, 218, 218))
        .draw()?;
    let n = c.branches.len();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    for (k, b) in c.branches.iter().enumerate() {
        let col = branch_colour(k, n);
        // Runs of one stability; each run shares its end point with the next.
        let mut start = 0;
        for i in 1..=b.points.len() {
            if i == b.points.len() || b.points[i].2 != b.points[start].2 {
                let end = i.min(b.points.len() - 1);
                let run: Vec<(f64, f64)> =
                    b.points[start..=end].iter().map(|p| (p.0, p.1)).collect();
                if b.points[start].2 {
                    chart.draw_series(LineSeries::new(run, col.stroke_width(2)))?;
                } else {
                    chart.draw_series(DashedLineSeries::new(run, 6, 4, col.stroke_width(2)))?;
                }
                start = i;
            }
        }
        for (what, p) in &b.specials {
            draw_special(&mut chart, what, *p)?;
            seen.insert(what.clone());
        }
    }
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    draw_legend(&side, 12, top + 8, &orbits_legend(c, &seen))?;
    Ok(())
}

/// The legend of a bifurcation diagram: line styles, the special points drawn
/// (`seen`), and the branches' colours.
fn orbits_legend(c: &OrbitsChart, seen: &BTreeSet<String>) -> Vec<Legend> {
    let n = c.branches.len();
    let mut legend = vec![
        Legend::Line(RGBColor(60, 60, 60), 2, "stable orbits".into()),
        Legend::Dashed(RGBColor(60, 60, 60), "unstable orbits".into()),
    ];
    for (what, l) in [
        ("hopf", Legend::Dot(BLACK, "Hopf point".into())),
        ("fold", Legend::Triangle(BISTABLE, "fold".into())),
        (
            "grazing",
            Legend::Dot(RGBColor(0, 120, 200), "grazing".into()),
        ),
        (
            "stick_touch",
            Legend::Line(RGBColor(200, 0, 0), 2, "x: stick touch".into()),
        ),
        ("period_doubling", Legend::Note("o: period doubling".into())),
        ("torus", Legend::Note("o: torus".into())),
    ] {
        if seen.contains(what) {
            legend.push(l);
        }
    }
    if n <= 8 {
        for (k, b) in c.branches.iter().enumerate() {
            legend.push(Legend::Line(
                branch_colour(k, n),
                2,
                format!("Omega0 = {} rad/s", short(b.omega0)),
            ));
        }
    } else if let (Some(a), Some(b)) = (c.branches.first(), c.branches.last()) {
        legend.push(Legend::Note(format!("{n} branches, blue to red:")));
        legend.push(Legend::Note(format!(
            "Omega0 {} to {} rad/s",
            short(a.omega0),
            short(b.omega0)
        )));
    }
    legend
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bistable_runs_break_at_gaps_and_skip_second_bands() {
        let b = Bistable {
            bands: vec![
                (1.0, 10.0, 11.0),
                (2.0, 10.5, 11.5),
                (2.0, 30.0, 31.0),
                (4.0, 9.0, 9.5),
            ],
            omega0: vec![1.0, 2.0, 3.0, 4.0],
        };
        let runs = b.runs();
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(1.0, 10.0, 11.0), (2.0, 10.5, 11.5)]);
        assert_eq!(runs[1], vec![(4.0, 9.0, 9.5)]);
    }

    #[test]
    fn branch_colours_run_from_blue_to_red() {
        let (a, b) = (branch_colour(0, 5), branch_colour(4, 5));
        assert!(a.2 > a.0 && b.0 > b.2, "{a:?} {b:?}");
    }
}
