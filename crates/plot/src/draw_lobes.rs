//! Drawing lobe diagrams: the lobes chart, and the lobe lines that the stability map
//! draws too (each lobe as a line, the stability boundary bold, the direction told
//! apart by colour or dashes).

use super::*;

/// The axis ranges of a lobes chart: every point drawn, padded by 4 % (5 % of the value
/// when a range is a single value).
fn lobes_ranges(b: &Boundary) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let pts = b
        .curves
        .iter()
        .flat_map(|c| c.1.iter())
        .chain(b.lobes.iter().flat_map(|l| l.points.iter()))
        .chain(b.double_hopf.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = |a: f64, b: f64| {
        if b > a {
            (b - a) * 0.04
        } else {
            a.abs().max(1.0) * 0.05
        }
    };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    (x0 - px..x1 + px, y0 - py..y1 + py)
}

pub(super) fn draw_lobes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    b: &Boundary,
    bistable: Option<&Bistable>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let (xs, ys) = lobes_ranges(b);
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(xs, ys)?;
    chart
        .configure_mesh()
        .x_desc("Omega0, top-drive speed (rad/s)")
        .y_desc("W0*, boundary weight on bit (kN)")
        .x_label_formatter(&kn_label)
        .y_label_formatter(&kn_label)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(218, 218, 218))
        .draw()?;
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for (dir, pts) in &b.curves {
        *counts.entry(dir.as_str()).or_insert(0) += pts.len();
        let col = direction_colour(dir);
        if pts.len() > 1 {
            chart.draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2)))?;
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, col.filled())))?;
    }
    for l in &b.lobes {
        for (i, d) in l.destabilising.iter().enumerate() {
            let key = if *d { "destabilising" } else { "stabilising" };
            *counts.entry(key).or_insert(0) += 1;
            if l.boundary[i] {
                *counts.entry("on the stability boundary").or_insert(0) += 1;
            }
        }
    }
    draw_lobe_lines(&mut chart, &b.lobes, &|_| true, |destab, bold| {
        let c = direction_colour(if destab {
            "destabilising"
        } else {
            "stabilising"
        });
        (c, if bold { 3 } else { 1 }, false)
    })?;
    // A black triangle under a smaller yellow one: the outline.
    let dh = &b.double_hopf;
    chart.draw_series(
        dh.iter()
            .map(|&p| TriangleMarker::new(p, 11, BLACK.filled())),
    )?;
    chart.draw_series(
        dh.iter()
            .map(|&p| TriangleMarker::new(p, 7, RGBColor(255, 221, 0).filled())),
    )?;
    let mut legend = lobes_legend(&counts, b.double_hopf.len());
    if let Some(bi) = bistable {
        legend.extend(draw_bistable(&mut chart, bi)?);
    }
    legend.push(Legend::Note("direction: as W0 grows".into()));
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    draw_legend(&side, 12, top + 8, &legend)?;
    Ok(())
}

/// The legend of a lobes chart: each direction with its count, the boundary, the
/// double Hopf points.
fn lobes_legend(counts: &BTreeMap<&str, usize>, double_hopf: usize) -> Vec<Legend> {
    let mut legend: Vec<Legend> = counts
        .iter()
        .map(|(d, n)| match *d {
            "on the stability boundary" => Legend::Line(BLACK, 3, format!("bold: boundary ({n})")),
            _ => Legend::Line(direction_colour(d), 2, format!("{d} ({n})")),
        })
        .collect();
    legend.push(Legend::Triangle(
        RGBColor(255, 221, 0),
        format!("double Hopf ({})", double_hopf),
    ));
    legend
}

/// Draws lobe lines run by run, with `style(destabilising, on_boundary)` giving the
/// colour, the width and whether the run is dashed; runs are broken where they leave
/// `inside`.
pub(super) fn draw_lobe_lines<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    lines: &[LobeLine],
    inside: &dyn Fn(&(f64, f64)) -> bool,
    style: impl Fn(bool, bool) -> (RGBColor, u32, bool),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    // Thin lines first, so that the bold boundary is drawn over them.
    for bold_pass in [false, true] {
        for l in lines {
            for (destab, bold, pts) in l.runs() {
                if bold != bold_pass {
                    continue;
                }
                let (c, w, dashed) = style(destab, bold);
                for run in pts.split(|p| !inside(p)).filter(|r| r.len() > 1) {
                    if dashed {
                        chart.draw_series(DashedLineSeries::new(
                            run.iter().copied(),
                            3 * w + 4,
                            2 * w + 2,
                            c.stroke_width(w),
                        ))?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(run.iter().copied(), c.stroke_width(w)))?;
                    }
                }
            }
        }
    }
    Ok(())
}
