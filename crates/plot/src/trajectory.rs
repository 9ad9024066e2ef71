//! Trajectory charts (`drillsweep plot TRAJECTORY.parquet`, a file of `drillsweep
//! simulate --trajectory`): three time-series panels, the bit speed `Omega0 + w`
//! (rad/s), the axial velocity `V0 + v` (m/s) and the chip per blade (mm), with the
//! interrupted phases (bit-bounce) shaded and the events marked.
//!
//! The events are the metadata key `drillsweep.events`, a JSON array of `{"kind":
//! "bounce", "t": 0.858}` (located on the dense output by the simulator); a file
//! without it has its phase changes from the `phase` column instead, placed at the
//! first sample of the new phase (to within one sampling interval) and named for the
//! phase they enter.

use super::*;
use drillsweep_model::Params;

/// An event marked on the chart: its kind and time (s).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct Marker {
    /// `bounce`, `recontact`, `stick`, ...
    pub kind: String,
    /// Time (s).
    pub t: f64,
}

/// The chart of a trajectory file.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TrajectoryChart {
    pub(super) t: Vec<f64>,
    /// Bit speed (rad/s), axial velocity (m/s), chip (mm).
    pub(super) panels: [(String, Vec<f64>); 3],
    /// (start, end) times (s) of the interrupted phases.
    pub(super) interrupted: Vec<(f64, f64)>,
    /// (start, end) times (s) of the stick phases.
    pub(super) stuck: Vec<(f64, f64)>,
    pub(super) events: Vec<Marker>,
    /// Where the events come from, for the legend.
    pub(super) events_from: &'static str,
}

/// The intervals of `t` where `interrupted(i)` holds: from the first sample in the
/// phase to the first sample after it (or the last sample).
pub fn phase_intervals(t: &[f64], interrupted: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for i in 0..t.len() {
        match (interrupted[i], start) {
            (true, None) => start = Some(t[i]),
            (false, Some(s)) => {
                out.push((s, t[i]));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&e)) = (start, t.last()) {
        out.push((s, e));
    }
    out
}

/// The phase changes of the `phase` column: `bounce` into `interrupted`, `recontact`
/// into `cutting`, at the first sample of the new phase.
pub fn phase_changes(t: &[f64], phase: &[Option<String>]) -> Vec<Marker> {
    let mut out = Vec::new();
    for i in 1..t.len() {
        if phase[i] != phase[i - 1] {
            let kind = match phase[i].as_deref() {
                Some("interrupted") if phase[i - 1].as_deref() == Some("stick") => "lift_off",
                Some("interrupted") => "bounce",
                Some("cutting") if phase[i - 1].as_deref() == Some("stick") => "slip",
                Some("cutting") => "recontact",
                Some(other) => other,
                None => "phase change",
            };
            out.push(Marker {
                kind: kind.to_string(),
                t: t[i],
            });
        }
    }
    out
}

/// Refuses the options of a sweep's maps for a trajectory file, naming the option.
fn refuse_map_options(t: &Table, a: &PlotOptions) -> Result<()> {
    for (option, given) in [
        (PlotOption::Boundary, a.boundary.is_some()),
        (PlotOption::Frontier, a.frontier.is_some()),
        (PlotOption::Modes, a.modes.is_some()),
        (PlotOption::X, a.x.is_some()),
        (PlotOption::Y, a.y.is_some()),
        (PlotOption::Where, !a.fixed.is_empty()),
    ] {
        if given {
            return Err(Error::Option {
                option,
                value: t.path.display().to_string(),
                rule: "is for the maps of a sweep; a trajectory chart has none".into(),
            });
        }
    }
    Ok(())
}

/// The trajectory chart of a file, and its title.
pub(super) fn trajectory_chart(t: &Table, a: &PlotOptions) -> Result<(ChartData, String)> {
    refuse_map_options(t, a)?;
    let time = t.f64s_required(columns::T)?;
    let v = t.f64s_required(columns::V)?;
    let chip = t.f64s_required(columns::CHIP)?;
    let bit = t.f64s_required(columns::BIT_SPEED)?;
    let phase = t.strs(columns::PHASE)?;
    let params: Option<Params> = t
        .meta("drillsweep.params")
        .and_then(|s| serde_json::from_str(s).ok());
    // The axial state is the offset from the steady penetration rate V0.
    let v0 = params.map_or(0.0, |p| p.derived().v0);
    let (events, events_from) = match t.meta("drillsweep.events") {
        Some(s) => (
            serde_json::from_str::<Vec<Marker>>(s).map_err(|e| {
                drillsweep_sweep::Error::damaged(
                    &t.path,
                    format!("metadata `drillsweep.events` is not a list of {{kind, t}}: {e}"),
                )
            })?,
            "events (located)",
        ),
        None => (phase_changes(&time, &phase), "phase changes (sampled)"),
    };
    let intervals = |name: &str| {
        let inside: Vec<bool> = phase.iter().map(|p| p.as_deref() == Some(name)).collect();
        phase_intervals(&time, &inside)
    };
    let chart = TrajectoryChart {
        interrupted: intervals("interrupted"),
        stuck: intervals("stick"),
        panels: [
            ("bit speed Omega0 + w (rad/s)".into(), bit),
            (
                "axial velocity V0 + v (m/s)".into(),
                v.iter().map(|x| x + v0).collect(),
            ),
            (
                "chip per blade (mm)".into(),
                chip.iter().map(|c| c * 1e3).collect(),
            ),
        ],
        t: time,
        events,
        events_from,
    };
    let mut title = "Trajectory".to_string();
    if let Some(p) = params {
        title.push_str(&format!(
            ": W0 {} kN, Omega0 {} rad/s",
            short(p.w0 / 1e3),
            short(p.omega0)
        ));
    }
    if let Some(n) = t.meta("drillsweep.modes") {
        title.push_str(&format!(", N = {n}"));
    }
    if let Some(o) = t.meta("drillsweep.outcome") {
        // The outcome's names are the Parquet column's; `none` reads better in words.
        let o = if o == "none" { "no event" } else { o };
        title.push_str(&format!(", {o}"));
    }
    Ok((ChartData::Trajectory(chart), title))
}

/// Marker colours by event kind.
fn event_colour(kind: &str) -> RGBColor {
    match kind {
        "bounce" => RGBColor(230, 159, 0),
        "recontact" => RGBColor(0, 158, 115),
        "stick" => RGBColor(0, 114, 178),
        "slip" => RGBColor(204, 121, 167),
        "lift_off" => RGBColor(213, 94, 0),
        _ => RGBColor(120, 120, 120),
    }
}

pub(super) fn draw_trajectory<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &TrajectoryChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 170)?;
    let panels = main.split_evenly((3, 1));
    let tr = padded(c.t.iter().copied());
    let (tr0, tr1) = (
        c.t.first().copied().unwrap_or(0.0),
        c.t.last().copied().unwrap_or(1.0),
    );
    let tr = if tr1 > tr0 { tr0..tr1 } else { tr };
    let shade = RGBColor(225, 225, 225);
    let stick_shade = RGBColor(205, 225, 245);
    let mut top = None;
    for (k, (area, (label, ys))) in panels.iter().zip(&c.panels).enumerate() {
        let yr = padded(ys.iter().copied());
        let last = k == 2;
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .margin_right(10)
            .x_label_area_size(if last { 40 } else { 8 })
            .y_label_area_size(72)
            .build_cartesian_2d(tr.clone(), yr.clone())?;
        let mut mesh = chart.configure_mesh();
        mesh.x_labels(tick_count(area.dim_in_pixel().0))
            .y_labels(4)
            .x_label_formatter(&kn_label)
            .y_label_formatter(&kn_label)
            .y_desc(label.as_str())
            .label_style(font(12))
            .axis_desc_style(font(12))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(235, 235, 235));
        if last {
            mesh.x_desc("t (s)");
        } else {
            mesh.x_label_formatter(&|_| String::new());
        }
        mesh.draw()?;
        chart.draw_series(
            c.interrupted
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, yr.start), (b, yr.end)], shade.filled())),
        )?;
        chart.draw_series(
            c.stuck
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, yr.start), (b, yr.end)], stick_shade.filled())),
        )?;
        chart.draw_series(LineSeries::new(
            c.t.iter().copied().zip(ys.iter().copied()),
            LINES[0].stroke_width(1),
        ))?;
        for e in &c.events {
            chart.draw_series(DashedLineSeries::new(
                [(e.t, yr.start), (e.t, yr.end)],
                4,
                3,
                event_colour(&e.kind).stroke_width(1),
            ))?;
        }
        if top.is_none() {
            top = Some(plot_rows(chart.plotting_area(), &side).0);
        }
    }
    let legend = trajectory_legend(c, shade, stick_shade);
    draw_legend(&side, 8, top.unwrap_or(30) + 8, &legend)?;
    Ok(())
}

/// The legend of a trajectory chart: the phase shades, each event kind with its count,
/// where the events come from, and the number of samples.
fn trajectory_legend(c: &TrajectoryChart, shade: RGBColor, stick_shade: RGBColor) -> Vec<Legend> {
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &c.events {
        *kinds.entry(e.kind.as_str()).or_insert(0) += 1;
    }
    let mut legend = vec![Legend::Swatch(shade, "interrupted (bounce)".into())];
    if !c.stuck.is_empty() {
        legend.push(Legend::Swatch(stick_shade, "stick".into()));
    }
    for (k, n) in kinds {
        legend.push(Legend::Dashed(event_colour(k), format!("{k} ({n})")));
    }
    legend.push(Legend::Note(c.events_from.into()));
    legend.push(Legend::Note(format!("{} samples", c.t.len())));
    legend
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_become_intervals_and_changes() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let ph: Vec<Option<String>> = [
            "cutting",
            "interrupted",
            "interrupted",
            "cutting",
            "interrupted",
            "interrupted",
        ]
        .iter()
        .map(|s| Some(s.to_string()))
        .collect();
        let b: Vec<bool> = ph
            .iter()
            .map(|p| p.as_deref() == Some("interrupted"))
            .collect();
        assert_eq!(phase_intervals(&t, &b), vec![(1.0, 3.0), (4.0, 5.0)]);
        let ch = phase_changes(&t, &ph);
        let kinds: Vec<(&str, f64)> = ch.iter().map(|m| (m.kind.as_str(), m.t)).collect();
        assert_eq!(
            kinds,
            vec![("bounce", 1.0), ("recontact", 3.0), ("bounce", 4.0)]
        );
        let m: Vec<Marker> =
            serde_json::from_str(r#"[{"kind":"bounce","t":0.858},{"kind":"stick","t":2.5}]"#)
                .unwrap();
        assert_eq!(
            m[1],
            Marker {
                kind: "stick".into(),
                t: 2.5
            }
        );
    }
}
