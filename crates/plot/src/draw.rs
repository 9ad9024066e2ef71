//! Drawing the charts with plotters: layout, axes, legends, cells and curves.

use super::*;

pub(super) type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A legend entry of the side panel.
pub(super) enum Legend {
    /// A filled square.
    Swatch(RGBColor, String),
    /// A line segment (colour, width).
    Line(RGBColor, u32, String),
    /// A dashed line.
    Dashed(RGBColor, String),
    /// A marker: filled circle with a black outline (colour).
    Dot(RGBColor, String),
    /// A triangle marker.
    Triangle(RGBColor, String),
    /// Plain text.
    Note(String),
}

/// The chart font at `size` px (DejaVu Sans, black).
///
/// The size is rounded down to an even number of pixels: plotters' glyph rasteriser
/// places each glyph at `size / 2 + top` truncated to whole pixels, so at odd sizes the
/// tall glyphs and the short ones (the decimal point) are truncated in opposite
/// directions and a PNG shows "1.5" with its point raised a pixel, like a middle dot.
/// At even sizes every offset is whole and every glyph sits on one baseline.
pub(super) fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, (size - size % 2) as f64).into_font()).color(&BLACK)
}

pub(super) fn register_font_once() -> DrawResult {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded font does not load".into())
    }
}

/// Draws the legend entries from pixel row `y` of the side panel down; returns the
/// row after the last one.
pub(super) fn draw_legend<DB: DrawingBackend>(
    side: &DrawingArea<DB, Shift>,
    x: i32,
    mut y: i32,
    items: &[Legend],
) -> DrawResult<i32>
where
    DB::ErrorType: 'static,
{
    let text = font(13).pos(Pos::new(HPos::Left, VPos::Center));
    for it in items {
        let (label, sym_w) = match it {
            Legend::Swatch(c, l) => {
                side.draw(&Rectangle::new([(x, y - 6), (x + 14, y + 7)], c.filled()))?;
                side.draw(&Rectangle::new(
                    [(x, y - 6), (x + 14, y + 7)],
                    BLACK.stroke_width(1),
                ))?;
                (l, 20)
            }
            Legend::Line(c, w, l) => {
                side.draw(&PathElement::new(
                    vec![(x, y), (x + 22, y)],
                    c.stroke_width(*w),
                ))?;
                (l, 28)
            }
            Legend::Dashed(c, l) => {
                for k in 0..3 {
                    side.draw(&PathElement::new(
                        vec![(x + k * 8, y), (x + k * 8 + 5, y)],
                        c.stroke_width(2),
                    ))?;
                }
                (l, 28)
            }
            Legend::Dot(c, l) => {
                side.draw(&Circle::new((x + 7, y), 5, c.filled()))?;
                side.draw(&Circle::new((x + 7, y), 5, BLACK.stroke_width(1)))?;
                (l, 20)
            }
            Legend::Triangle(c, l) => {
                side.draw(&TriangleMarker::new((x + 7, y), 9, BLACK.filled()))?;
                side.draw(&TriangleMarker::new((x + 7, y), 6, c.filled()))?;
                (l, 20)
            }
            Legend::Note(l) => (l, 0),
        };
        side.draw_text(label, &text, (x + sym_w, y))?;
        y += 22;
    }
    Ok(y)
}

/// Splits the root into the title, the plot and a side panel `side_w` wide.
pub(super) fn layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    side_w: u32,
) -> DrawResult<(DrawingArea<DB, Shift>, DrawingArea<DB, Shift>)>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    // Shrink the title until it fits the width.
    let mut size = 20u32;
    while size > 10 && root.estimate_text_size(title, &font(size))?.0 + 20 > w {
        size -= 1;
    }
    let body = root.titled(title, font(size))?;
    // A narrow chart keeps at least half its width for the plot.
    let side_w = side_w.min(w / 2);
    let (main, side) = body.split_horizontally(w.saturating_sub(side_w));
    Ok((main, side))
}

pub(super) fn kn_label(v: &f64) -> String {
    short(*v)
}

/// How many tick labels fit an axis `px` wide: one per 70 px, 2 to 10 (plotters'
/// default, which the default chart size keeps).
pub(super) fn tick_count(px: u32) -> usize {
    (px as usize / 70).clamp(2, 10)
}

/// Draws a map's axes on `main` over cell edges (shown units) and returns the chart.
pub(super) fn map_axes<'a, DB: DrawingBackend>(
    main: &'a DrawingArea<DB, Shift>,
    xe: &[f64],
    ye: &[f64],
    (xa, ya): &(AxisInfo, AxisInfo),
) -> DrawResult<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = (xe[0], xe[xe.len() - 1]);
    let (y0, y1) = (ye[0], ye[ye.len() - 1]);
    let mut chart = ChartBuilder::on(main)
        .margin(12)
        .margin_right(8)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    // A narrow chart takes the short axis titles (`Omega0 (rad/s)`), which fit.
    let (w, h) = main.dim_in_pixel();
    let (xd, yd) = if w < 500 || h < 400 {
        (xa.short_label(), ya.short_label())
    } else {
        (xa.label.clone(), ya.label.clone())
    };
    // On a narrow map the plotting area, not the panel, bounds the labels that fit
    // (about 35 px per label); the default size is unaffected.
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xd)
        .y_desc(yd)
        .x_labels(tick_count(w).min(pw as usize / 35).max(2))
        .y_labels(tick_count(h).min(ph as usize / 35).max(2))
        .x_label_formatter(&kn_label)
        .y_label_formatter(&kn_label)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .draw()?;
    Ok(chart)
}

/// The plot area's pixel rows relative to the side panel: (top, bottom).
pub(super) fn plot_rows<DB: DrawingBackend, CT: CoordTranslate>(
    plot: &DrawingArea<DB, CT>,
    side: &DrawingArea<DB, Shift>,
) -> (i32, i32) {
    let (_, yr) = plot.get_pixel_range();
    let base = side.get_base_pixel().1;
    (yr.start - base, yr.end - base)
}

/// Cell edges of a map in the units shown (W0 in kN).
pub(super) fn map_edges(
    xs: &[f64],
    ys: &[f64],
    (xa, ya): &(AxisInfo, AxisInfo),
) -> (Vec<f64>, Vec<f64>) {
    let shown = |v: &[f64], a: &AxisInfo| -> Vec<f64> {
        cell_edges(v).iter().map(|&x| a.shown(x)).collect()
    };
    (shown(xs, xa), shown(ys, ya))
}

/// The axis ranges of scattered points (shown units): their bounds padded by 4 %.
pub(super) fn scatter_edges(
    xs: &[f64],
    ys: &[f64],
    (xa, ya): &(AxisInfo, AxisInfo),
) -> (Vec<f64>, Vec<f64>) {
    let pad = |v: &[f64], a: &AxisInfo| {
        let r = padded([a.shown(v[0]), a.shown(v[v.len() - 1])].into_iter());
        vec![r.start, r.end]
    };
    (pad(xs, xa), pad(ys, ya))
}

/// Draws scattered points as markers, filled with `colour(value)` (a point without a
/// value in `none`), outlined in black.
pub(super) fn draw_markers<DB: DrawingBackend, T>(
    chart: &mut MapChart<'_, DB>,
    g: &GridMap<T>,
    (xa, ya): &(AxisInfo, AxisInfo),
    colour: impl Fn(Option<&T>) -> RGBColor,
) -> DrawResult
where
    DB::ErrorType: 'static,
    T: Clone,
{
    let m = g.markers();
    let at = |x: f64, y: f64| (xa.shown(x), ya.shown(y));
    chart.draw_series(
        m.iter()
            .map(|(x, y, v)| Circle::new(at(*x, *y), 5, colour(*v).filled())),
    )?;
    chart.draw_series(
        m.iter()
            .map(|(x, y, _)| Circle::new(at(*x, *y), 5, BLACK.stroke_width(1))),
    )?;
    Ok(())
}

/// Fills the map's cells (`xe`, `ye`: their edges) with `colour(ix, iy)`; `None`
/// leaves a cell empty.
pub(super) fn draw_cells<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    xe: &[f64],
    ye: &[f64],
    colour: impl Fn(usize, usize) -> Option<RGBColor>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let colour = &colour;
    chart.draw_series((0..ye.len() - 1).flat_map(|iy| {
        (0..xe.len() - 1).filter_map(move |ix| {
            colour(ix, iy).map(|col| {
                Rectangle::new([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])], col.filled())
            })
        })
    }))?;
    Ok(())
}

/// A map's chart: Omega0 (rad/s) on x, W0 (kN) on y.
pub(super) type MapChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The axes and the values of a map on `main`: one cell per grid point, or one marker
/// per point of a scattered set. `missing` colours a cell without a value (`None`:
/// not drawn); a marker without one is grey. Returns the chart and the cell edges
/// (shown units).
pub(super) fn draw_grid_map<'a, DB: DrawingBackend, T: Clone>(
    main: &'a DrawingArea<DB, Shift>,
    g: &GridMap<T>,
    axes: &(AxisInfo, AxisInfo),
    missing: Option<RGBColor>,
    colour: impl Fn(&T) -> RGBColor,
) -> DrawResult<(MapChart<'a, DB>, Vec<f64>, Vec<f64>)>
where
    DB::ErrorType: 'static,
{
    let scattered = g.is_scattered();
    let (xe, ye) = if scattered {
        scatter_edges(&g.xs, &g.ys, axes)
    } else {
        map_edges(&g.xs, &g.ys, axes)
    };
    let mut chart = map_axes(main, &xe, &ye, axes)?;
    if scattered {
        let grey = RGBColor(170, 170, 170);
        draw_markers(&mut chart, g, axes, |v| v.map_or(grey, &colour))?;
    } else {
        draw_cells(&mut chart, &xe, &ye, |ix, iy| {
            g.at(ix, iy).map(&colour).or(missing)
        })?;
    }
    Ok((chart, xe, ye))
}

pub(super) fn draw_stability<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &StabilityChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let grey = RGBColor(170, 170, 170);
    let (mut chart, xe, ye) =
        draw_grid_map(&main, &c.grid, &c.axes, Some(grey), |&v| c.scale.colour(v))?;
    let (xr, yr) = (xe[0]..=xe[xe.len() - 1], ye[0]..=ye[ye.len() - 1]);
    let inside = |p: &(f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    let mut legend = match &c.boundary {
        Some(b) => draw_boundary(&mut chart, b, &inside)?,
        None => {
            let kn = |p: (f64, f64)| (c.axes.0.shown(p.0), c.axes.1.shown(p.1));
            chart.draw_series(
                c.contour
                    .iter()
                    .map(|s| PathElement::new(vec![kn(s[0]), kn(s[1])], BLACK.stroke_width(2))),
            )?;
            vec![Legend::Line(BLACK, 2, "zero contour (grid)".into())]
        }
    };
    if let Some(b) = &c.bistable {
        legend.extend(draw_bistable(&mut chart, b)?);
    }
    if c.missing > 0 {
        legend.push(Legend::Swatch(grey, format!("no verdict ({})", c.missing)));
    }
    let rows = plot_rows(chart.plotting_area(), &side);
    draw_colour_bar(&side, rows, &c.scale, &legend)
}

/// Draws a lobes file's boundary on a stability map (curves, lobes, double Hopf points)
/// and returns its legend entries.
pub(super) fn draw_boundary<DB: DrawingBackend>(
    chart: &mut MapChart<'_, DB>,
    b: &Boundary,
    inside: &dyn Fn(&(f64, f64)) -> bool,
) -> DrawResult<Vec<Legend>>
where
    DB::ErrorType: 'static,
{
    for (_, pts) in &b.curves {
        // Break the curve where it leaves the map.
        for run in pts.split(|p| !inside(p)).filter(|r| !r.is_empty()) {
            if run.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(run[0], 2, BLACK.filled())))?;
            } else {
                chart.draw_series(LineSeries::new(run.iter().copied(), BLACK.stroke_width(2)))?;
            }
        }
    }
    let dark = RGBColor(40, 40, 40);
    draw_lobe_lines(chart, &b.lobes, inside, |destab, bold| {
        let (c, w) = if bold { (BLACK, 3) } else { (dark, 1) };
        (c, w, !destab)
    })?;
    let dh: Vec<(f64, f64)> = b
        .double_hopf
        .iter()
        .copied()
        .filter(|p| inside(p))
        .collect();
    chart.draw_series(
        dh.iter()
            .map(|&p| TriangleMarker::new(p, 11, BLACK.filled())),
    )?;
    chart.draw_series(
        dh.iter()
            .map(|&p| TriangleMarker::new(p, 7, RGBColor(255, 221, 0).filled())),
    )?;
    let n = b
        .modes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let mut legend = Vec::new();
    if b.lobes.is_empty() {
        legend.push(Legend::Line(BLACK, 2, format!("boundary, det Δ (N = {n})")));
    } else {
        legend.push(Legend::Line(BLACK, 3, "boundary, det Δ (exact)".into()));
        legend.push(Legend::Line(dark, 1, "other Hopf curves".into()));
        legend.push(Legend::Line(dark, 1, "solid: destabilising".into()));
        legend.push(Legend::Dashed(dark, "dashed: stabilising".into()));
    }
    if !b.double_hopf.is_empty() {
        legend.push(Legend::Triangle(
            RGBColor(255, 221, 0),
            "double Hopf".into(),
        ));
    }
    Ok(legend)
}

/// The side panel of a stability map: the colour bar, aligned with the plot area's
/// pixel rows `(top, bottom)`, its ticks and label, then the legend.
fn draw_colour_bar<DB: DrawingBackend>(
    side: &DrawingArea<DB, Shift>,
    (top, bottom): (i32, i32),
    scale: &Diverging,
    legend: &[Legend],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let legend_h = 22 * legend.len() as i32 + 10;
    let bar_bottom = (bottom - legend_h - 40).max(top + 80);
    let (bx0, bx1) = (12, 34);
    let h = (bar_bottom - top).max(1);
    for py in top..bar_bottom {
        let t = 1.0 - 2.0 * (py - top) as f64 / h as f64;
        side.draw(&Rectangle::new(
            [(bx0, py), (bx1, py + 1)],
            ramp(t).filled(),
        ))?;
    }
    side.draw(&Rectangle::new(
        [(bx0, top), (bx1, bar_bottom)],
        BLACK.stroke_width(1),
    ))?;
    let label = font(12).pos(Pos::new(HPos::Left, VPos::Center));
    for v in scale.ticks() {
        let t = scale.normalise(v);
        let py = top + ((1.0 - t) / 2.0 * h as f64).round() as i32;
        side.draw(&PathElement::new(
            vec![(bx1, py), (bx1 + 4, py)],
            BLACK.stroke_width(1),
        ))?;
        let s = if v == 0.0 { "0".to_string() } else { short(v) };
        side.draw_text(&s, &label, (bx1 + 7, py))?;
    }
    let name = scale.scale.as_str();
    let rot = TextStyle::from(
        (FAMILY, 13.0)
            .into_font()
            .transform(FontTransform::Rotate270),
    )
    .color(&BLACK)
    .pos(Pos::new(HPos::Center, VPos::Center));
    side.draw_text(
        &format!("spectral abscissa (1/s), {name}"),
        &rot,
        (bx1 + 88, (top + bar_bottom) / 2),
    )?;
    let small = font(12).pos(Pos::new(HPos::Left, VPos::Center));
    side.draw_text("red: unstable", &small, (bx0, bar_bottom + 14))?;
    side.draw_text("blue: stable", &small, (bx0, bar_bottom + 30))?;
    draw_legend(side, bx0, bar_bottom + 56, legend)?;
    Ok(())
}

pub(super) fn draw_events<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &EventsChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let (mut chart, xe, ye) = draw_grid_map(&main, &c.grid, &c.axes, None, |e| e.colour())?;
    let (xr, yr) = (xe[0]..=xe[xe.len() - 1], ye[0]..=ye[ye.len() - 1]);
    let inside = |p: &(f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    for (_, pts) in &c.frontier {
        for run in pts.split(|p| !inside(p)).filter(|r| r.len() > 1) {
            chart.draw_series(LineSeries::new(run.iter().copied(), BLACK.stroke_width(1)))?;
        }
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(inside).collect();
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, WHITE.filled())))?;
        chart.draw_series(
            pts.iter()
                .map(|&p| Circle::new(p, 4, BLACK.stroke_width(1))),
        )?;
    }
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    let mut legend: Vec<Legend> = Event::ALL
        .iter()
        .filter(|e| {
            c.counts.contains_key(e)
                || matches!(e, Event::BounceFirst | Event::StickFirst | Event::None)
        })
        .map(|e| {
            Legend::Swatch(
                e.colour(),
                format!("{} ({})", e.as_str(), c.counts.get(e).copied().unwrap_or(0)),
            )
        })
        .collect();
    if !c.frontier.is_empty() {
        legend.push(Legend::Dot(
            WHITE,
            format!("frontier ({} points)", c.frontier_points),
        ));
    }
    legend.push(Legend::Note(format!(
        "{} grid points",
        c.grid.values.iter().flatten().count()
    )));
    side.draw_text(
        "first event",
        &font(14).pos(Pos::new(HPos::Left, VPos::Center)),
        (12, top + 6),
    )?;
    draw_legend(&side, 12, top + 32, &legend)?;
    Ok(())
}

/// Ten distinguishable line colours (Tableau 10).
pub(super) const LINES: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The largest number of series named in a legend.
pub(super) const LEGEND_MAX: usize = 14;

/// The ranges of a convergence plot, N in `n0..=n1` and the error in `e0..=e1` (1/s),
/// the N^-2 reference included, and the reference's value at `n0`: the geometric mean
/// of the series' values at the smallest N.
fn convergence_ranges(c: &ConvergenceChart) -> (f64, f64, f64, f64, f64) {
    let all = c.series.iter().flat_map(|s| s.1.iter());
    let (mut n0, mut n1, mut e0, mut e1) = (f64::INFINITY, 0.0_f64, f64::INFINITY, 0.0_f64);
    for &(n, e) in all {
        n0 = n0.min(n);
        n1 = n1.max(n);
        e0 = e0.min(e);
        e1 = e1.max(e);
    }
    let first: Vec<f64> = c
        .series
        .iter()
        .filter(|s| s.1[0].0 == n0)
        .map(|s| s.1[0].1)
        .collect();
    let anchor = (first.iter().map(|v| v.ln()).sum::<f64>() / first.len().max(1) as f64).exp();
    let reference = |n: f64| anchor * (n0 / n).powi(2);
    e0 = e0.min(reference(n1));
    e1 = e1.max(reference(n0));
    (n0, n1, e0, e1, anchor)
}

pub(super) fn draw_convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &ConvergenceChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 230)?;
    let (n0, n1, e0, e1, anchor) = convergence_ranges(c);
    let reference = |n: f64| anchor * (n0 / n).powi(2);
    // Linear coordinates on log2 N and log10 value, so that the ticks are exactly the
    // powers of two (N) and of ten (value).
    let (l0, l1) = (n0.log2(), n1.log2());
    let (m0, m1) = ((e0 / 3.0).log10(), (e1 * 3.0).log10());
    let lg = |p: &(f64, f64)| (p.0.log2(), p.1.log10());
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(l0 - 0.3..l1 + 0.3, m0..m1)?;
    let near_int = |v: f64| (v - v.round()).abs() < 1e-6;
    let x_fmt = |v: &f64| {
        if near_int(*v) {
            format!("{}", 2f64.powi(v.round() as i32))
        } else {
            String::new()
        }
    };
    let y_fmt = |v: &f64| {
        if near_int(*v) {
            format!("1e{}", v.round() as i32)
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc("N, Galerkin modes (log scale)")
        .y_desc(c.quantity.as_str())
        .x_labels(((l1 - l0 + 0.6) * 2.0).ceil() as usize + 1)
        .y_labels(((m1 - m0) * 2.0).ceil() as usize + 1)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()?;
    let mut legend = Vec::new();
    for (i, (label, pts)) in c.series.iter().enumerate() {
        let col = LINES[i % LINES.len()];
        // Later series thinner, so that coinciding lines stay visible.
        let width = if c.series.len() > 1 {
            4 - (3 * i / c.series.len()) as u32
        } else {
            2
        };
        chart.draw_series(LineSeries::new(pts.iter().map(lg), col.stroke_width(width)))?;
        chart.draw_series(
            pts.iter()
                .map(|p| Circle::new(lg(p), 3 + width as i32 / 2, col.filled())),
        )?;
        if i < LEGEND_MAX {
            legend.push(Legend::Line(col, width, label.clone()));
        }
    }
    if c.series.len() > LEGEND_MAX {
        legend.push(Legend::Note(format!(
            "and {} more points",
            c.series.len() - LEGEND_MAX
        )));
    }
    let refpts = vec![lg(&(n0, reference(n0))), lg(&(n1, reference(n1)))];
    chart.draw_series(DashedLineSeries::new(refpts, 8, 5, BLACK.stroke_width(2)))?;
    legend.push(Legend::Dashed(BLACK, "∝ N⁻² reference".into()));
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    draw_legend(&side, 8, top + 8, &legend)?;
    Ok(())
}

pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    data: &ChartData,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match data {
        ChartData::Stability(c) => draw_stability(root, title, c),
        ChartData::Events(c) => draw_events(root, title, c),
        ChartData::Convergence(c) => draw_convergence(root, title, c),
        ChartData::Lobes(b, bistable) => draw_lobes(root, title, b, bistable.as_ref()),
        ChartData::Orbits(c) => draw_orbits(root, title, c),
        ChartData::Line(c) => draw_line(root, title, c),
        ChartData::Trajectory(c) => draw_trajectory(root, title, c),
        ChartData::Categories(c) => draw_categories(root, title, c),
    }?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lowest dark pixel row of each run of dark columns (a glyph) in an RGB
    /// buffer `w` wide: (first column, lowest row).
    fn glyph_bottoms(buf: &[u8], w: usize, h: usize) -> Vec<(usize, usize)> {
        let dark = |x: usize, y: usize| buf[3 * (y * w + x)] < 128;
        let bottom = |x: usize| (0..h).rev().find(|&y| dark(x, y));
        let mut out: Vec<(usize, usize)> = Vec::new();
        let mut in_glyph = false;
        for x in 0..w {
            match bottom(x) {
                Some(b) if in_glyph => {
                    let last = out.last_mut().expect("a glyph is open");
                    last.1 = last.1.max(b);
                }
                Some(b) => {
                    out.push((x, b));
                    in_glyph = true;
                }
                None => in_glyph = false,
            }
        }
        out
    }

    #[test]
    fn decimal_points_sit_on_the_baseline_in_png_at_every_size() {
        register_font_once().unwrap();
        for size in 10..=20 {
            let (w, h) = (120usize, 40usize);
            let mut buf = vec![0u8; w * h * 3];
            {
                let root =
                    BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
                root.fill(&WHITE).unwrap();
                root.draw_text("1.1", &font(size), (10, 5)).unwrap();
                root.present().unwrap();
            }
            let g = glyph_bottoms(&buf, w, h);
            assert_eq!(g.len(), 3, "size {size}: three glyphs, {g:?}");
            assert_eq!(g[1].1, g[0].1, "size {size}: the point's bottom {g:?}");
            assert_eq!(g[2].1, g[0].1, "size {size}: {g:?}");
        }
    }
}
