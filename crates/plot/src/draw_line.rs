//! Line charts of 1-D sweeps: a quantity against the one swept axis (the spectral
//! abscissa, with its zero line), or the first event at each value as markers on the
//! rows of the categories. Only the points of the file are drawn: no band, no cells.

use super::*;

/// One point of a line chart: x (SI) and, for values, the y value (None: no value).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum LinePoints {
    /// Numbers, joined by a line where consecutive ones exist.
    Values(Vec<(f64, Option<f64>)>),
    /// The first event at each x.
    Events(Vec<(f64, Event)>),
}

/// A 1-D sweep's chart.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LineChart {
    pub(super) x: AxisInfo,
    pub(super) quantity: &'static str,
    pub(super) points: LinePoints,
}

impl LineChart {
    /// A quantity against x, the points sorted by x.
    pub(super) fn values(
        x: AxisInfo,
        quantity: &'static str,
        mut points: Vec<(f64, Option<f64>)>,
    ) -> Self {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        LineChart {
            x,
            quantity,
            points: LinePoints::Values(points),
        }
    }

    /// The first event against x, sorted by x.
    pub(super) fn events(x: AxisInfo, mut points: Vec<(f64, Event)>) -> Self {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        LineChart {
            x,
            quantity: "first event",
            points: LinePoints::Events(points),
        }
    }

    /// The x range (shown units), padded by 4 % (5 % of the value for one point).
    fn x_range(&self) -> std::ops::Range<f64> {
        let xs: Vec<f64> = match &self.points {
            LinePoints::Values(p) => p.iter().map(|q| q.0).collect(),
            LinePoints::Events(p) => p.iter().map(|q| q.0).collect(),
        };
        padded(xs.iter().map(|&x| self.x.shown(x)))
    }
}

/// The range of values padded by 4 % (5 % of the value, or 1, for a single value).
pub(super) fn padded(v: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        a = a.min(x);
        b = b.max(x);
    }
    if !a.is_finite() {
        return -1.0..1.0;
    }
    let p = if b > a {
        (b - a) * 0.04
    } else {
        a.abs().max(1.0) * 0.05
    };
    a - p..b + p
}

pub(super) fn draw_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &LineChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let narrow = main.dim_in_pixel().0 < 500;
    let xdesc = if narrow {
        c.x.short_label()
    } else {
        c.x.label.clone()
    };
    match &c.points {
        LinePoints::Values(pts) => draw_values(&main, &side, c, xdesc, pts),
        LinePoints::Events(pts) => draw_events(&main, &side, c, xdesc, pts),
    }
}

/// A quantity against x: the zero line, the runs of consecutive values, and a dot per
/// value coloured by its sign.
fn draw_values<DB: DrawingBackend>(
    main: &DrawingArea<DB, Shift>,
    side: &DrawingArea<DB, Shift>,
    c: &LineChart,
    xdesc: String,
    pts: &[(f64, Option<f64>)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let xr = c.x_range();
    let s = |x: f64| c.x.shown(x);
    let yr = padded(pts.iter().filter_map(|p| p.1).chain([0.0]));
    let mut chart = ChartBuilder::on(main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.clone(), yr)?;
    chart
        .configure_mesh()
        .x_desc(xdesc)
        .y_desc(c.quantity)
        .x_labels(tick_count(main.dim_in_pixel().0))
        .x_label_formatter(&kn_label)
        .y_label_formatter(&kn_label)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(218, 218, 218))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(xr.start, 0.0), (xr.end, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    // Lines join consecutive points with values only.
    for run in pts.split(|p| p.1.is_none()).filter(|r| r.len() > 1) {
        chart.draw_series(LineSeries::new(
            run.iter().map(|p| (s(p.0), p.1.unwrap_or(0.0))),
            LINES[0].stroke_width(2),
        ))?;
    }
    chart.draw_series(pts.iter().filter_map(|p| {
        p.1.map(|v| {
            let col = if v > 0.0 {
                RGBColor(178, 24, 43)
            } else {
                RGBColor(33, 102, 172)
            };
            Circle::new((s(p.0), v), 4, col.filled())
        })
    }))?;
    let missing = pts.iter().filter(|p| p.1.is_none()).count();
    let mut legend = vec![
        Legend::Dot(RGBColor(178, 24, 43), "unstable (> 0)".into()),
        Legend::Dot(RGBColor(33, 102, 172), "stable (<= 0)".into()),
    ];
    if missing > 0 {
        legend.push(Legend::Note(format!("{missing} without a verdict")));
    }
    legend.push(Legend::Note(format!("{} points", pts.len())));
    let rows = plot_rows(chart.plotting_area(), side);
    draw_legend(side, 12, rows.0 + 8, &legend)?;
    Ok(())
}

/// The first event at each x, as markers on the rows of the event categories.
fn draw_events<DB: DrawingBackend>(
    main: &DrawingArea<DB, Shift>,
    side: &DrawingArea<DB, Shift>,
    c: &LineChart,
    xdesc: String,
    pts: &[(f64, Event)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let xr = c.x_range();
    let s = |x: f64| c.x.shown(x);
    let cats = Event::ALL;
    let mut chart = ChartBuilder::on(main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(110)
        .build_cartesian_2d(xr, -0.5..cats.len() as f64 - 0.5)?;
    let y_fmt = |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < cats.len() {
            cats[k as usize].as_str().to_string()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc(xdesc)
        .x_labels(tick_count(main.dim_in_pixel().0))
        .y_labels(cats.len() * 2 + 1)
        .x_label_formatter(&kn_label)
        .y_label_formatter(&y_fmt)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()?;
    let row = |e: Event| cats.iter().position(|c| *c == e).unwrap_or(0) as f64;
    chart.draw_series(
        pts.iter()
            .map(|(x, e)| Circle::new((s(*x), row(*e)), 5, e.colour().filled())),
    )?;
    chart.draw_series(
        pts.iter()
            .map(|(x, e)| Circle::new((s(*x), row(*e)), 5, BLACK.stroke_width(1))),
    )?;
    let legend = vec![Legend::Note(format!("{} points", pts.len()))];
    let rows = plot_rows(chart.plotting_area(), side);
    draw_legend(side, 12, rows.0 + 8, &legend)?;
    Ok(())
}
