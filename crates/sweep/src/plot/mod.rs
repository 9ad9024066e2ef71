//! `drillsweep plot`: charts of drillsweep Parquet files, drawn with plotters to SVG or
//! PNG, with an embedded font (no system fonts, no C library).
//!
//! Four kinds of chart, picked from the file's columns or by `--kind`:
//! - `stability`: the spectral abscissa (1/s) over (Omega0 in rad/s, W0 in kN) as a
//!   diverging colour map centred on zero (blue stable, red unstable, symmetric range),
//!   with the stability boundary on top: the rows of a `drillsweep lobes` file given
//!   with `--boundary`, or else the zero contour of the grid by linear interpolation;
//! - `events`: the first event of a simulation sweep (bounce first, stick first, none,
//!   failed; invalid parameters grey), with a `drillsweep frontier` file's points on
//!   top when given with `--frontier`;
//! - `convergence`: the rightmost root's error (1/s) against the number of Galerkin
//!   modes N on log-log axes, one line per (W0, Omega0) point, with an N^-2 reference;
//! - `lobes`: a `drillsweep lobes` file alone, W0* (kN) against Omega0 (rad/s),
//!   coloured by direction, double Hopf points marked.
//!
//! The pure parts (colour map, contour, curve linking, kind detection, reading the
//! grids) are functions of plain data; drawing is the last step, into memory, and the
//! bytes are written atomically (`.<name>.tmp` beside the target, then renamed).
//!
//! Modules, in the order of the pipeline: [`table`] reads the file, [`data`] picks what
//! a chart shows, [`grid`] turns points into grids, contours and curves, [`colour`] maps
//! values to colours, and `draw` paints. This module holds the command: its arguments,
//! the kind detection, rendering and the atomic write.

use crate::error::{Error, Result};
use crate::io::{read_file, write_atomic, ReadBack};
use arrow_array::{Array, Float64Array, StringArray, UInt32Array};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub mod colour;
pub mod data;
mod draw;
mod draw_lobes;
pub mod grid;
pub mod table;

pub use colour::*;
pub use data::*;
use draw::*;
use draw_lobes::*;
// Explicit, so that it wins over the `DrawResult` of plotters' prelude.
use draw::DrawResult;
pub use grid::*;
pub use table::*;

/// The embedded font (DejaVu Sans, see `assets/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// The family name every text style uses; the embedded font is registered under it.
const FAMILY: &str = "sans-serif";

/// Default chart width (px).
pub const DEFAULT_WIDTH: u32 = 900;
/// Default chart height (px).
pub const DEFAULT_HEIGHT: u32 = 600;
/// Smallest accepted chart side (px).
pub const MIN_SIDE: u32 = 300;
/// Largest accepted chart side (px).
pub const MAX_SIDE: u32 = 8000;
/// Decades of the symmetric-log colour scale: values with |v| below range * 10^-DECADES
/// (1/s) are on its linear part.
pub const SYMLOG_DECADES: f64 = 3.0;

/// The kind of chart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Spectral abscissa over (Omega0, W0), with the stability boundary.
    Stability,
    /// First event of the simulation over (Omega0, W0), with the frontier.
    Events,
    /// Rightmost-root error against N (log-log).
    Convergence,
    /// A `drillsweep lobes` file: W0* against Omega0.
    Lobes,
}

impl Kind {
    /// The name used by `--kind`.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Stability => "stability",
            Kind::Events => "events",
            Kind::Convergence => "convergence",
            Kind::Lobes => "lobes",
        }
    }

    /// What the chart shows, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Stability => "stability map",
            Kind::Events => "first-event map",
            Kind::Convergence => "convergence plot",
            Kind::Lobes => "stability boundary chart",
        }
    }
}

/// How the spectral abscissa is mapped onto the colour ramp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ColourScale {
    /// Symmetric logarithm: linear within +-range * 10^-3, logarithmic outside, so that
    /// small stable margins stay visible next to large growth rates.
    Symlog,
    /// Linear from -range to +range.
    Linear,
}

/// The image format, from the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (`.svg`).
    Svg,
    /// Portable network graphics, 8-bit RGB (`.png`).
    Png,
}

impl Format {
    /// The format of `path` from its extension (case-insensitive), or the flag error.
    pub fn of(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
        {
            Some(e) if e == "svg" => Ok(Format::Svg),
            Some(e) if e == "png" => Ok(Format::Png),
            _ => Err(Error::Flag {
                flag: "--output",
                value: path.display().to_string(),
                rule: "the chart's extension must be .svg or .png".into(),
            }),
        }
    }
}

/// `drillsweep plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// A Parquet file written by `drillsweep run` or `drillsweep lobes`.
    #[arg(value_name = "FILE")]
    pub input: PathBuf,
    /// The chart to write: .svg or .png (default: FILE with .svg).
    #[arg(long, short = 'o', value_name = "CHART")]
    pub output: Option<PathBuf>,
    /// The kind of chart (default: picked from the file's columns).
    #[arg(long, value_enum)]
    pub kind: Option<Kind>,
    /// A `drillsweep lobes` file whose boundary is drawn on the stability map.
    #[arg(long, value_name = "LOBES")]
    pub boundary: Option<PathBuf>,
    /// A `drillsweep frontier` file whose points are drawn on the first-event map.
    #[arg(long, value_name = "FRONTIER")]
    pub frontier: Option<PathBuf>,
    /// The N to map when the file holds several (default: the largest).
    #[arg(long, value_name = "N")]
    pub modes: Option<u32>,
    /// Chart width (px).
    #[arg(long, default_value_t = DEFAULT_WIDTH, value_name = "PX")]
    pub width: u32,
    /// Chart height (px).
    #[arg(long, default_value_t = DEFAULT_HEIGHT, value_name = "PX")]
    pub height: u32,
    /// Colour scale of the stability map.
    #[arg(long, value_enum, default_value_t = ColourScale::Symlog)]
    pub scale: ColourScale,
}

/// What `plot` drew.
#[derive(Debug, Clone)]
pub struct PlotSummary {
    /// The chart written.
    pub output: PathBuf,
    /// Its kind.
    pub kind: Kind,
    /// True when the kind was picked from the columns (no `--kind`).
    pub detected: bool,
    /// Its format.
    pub format: Format,
    /// Its size (px).
    pub size: (u32, u32),
    /// The title drawn.
    pub title: String,
    /// Remarks for the user (which N was mapped, mismatched parameters, ...).
    pub notes: Vec<String>,
    /// Wall time (s).
    pub seconds: f64,
}

// ---------------------------------------------------------------------------------
// Kind detection

/// The kind of chart that a file with these columns and this many distinct N values
/// makes: several N with stability is a convergence plot; stability columns make a
/// stability map; `outcome` a first-event map; the lobes columns a lobes chart. None
/// when no chart fits.
pub fn detect_kind(columns: &[&str], distinct_modes: usize) -> Option<Kind> {
    let has = |c: &str| columns.contains(&c);
    if has("spectral_abscissa") && has("w0") && has("omega0") {
        if distinct_modes > 1 && has("rightmost_re") {
            Some(Kind::Convergence)
        } else {
            Some(Kind::Stability)
        }
    } else if has("outcome") && has("w0") && has("omega0") {
        Some(Kind::Events)
    } else if has("omega0") && has("w0") && has("kind") && has("direction") {
        Some(Kind::Lobes)
    } else {
        None
    }
}

/// The columns a kind needs.
fn required(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::Stability => &["omega0", "w0", "modes", "spectral_abscissa"],
        Kind::Events => &["omega0", "w0", "modes", "status", "outcome"],
        Kind::Convergence => &["omega0", "w0", "modes", "rightmost_re", "rightmost_error"],
        Kind::Lobes => &["omega0", "w0", "kind", "direction"],
    }
}

/// Renders the chart into the bytes of an SVG or PNG file.
fn render(
    data: &ChartData,
    title: &str,
    format: Format,
    (w, h): (u32, u32),
) -> DrawResult<Vec<u8>> {
    register_font_once()?;
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
                draw(&root, title, data)?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
                draw(&root, title, data)?;
            }
            let mut out = Vec::new();
            {
                let mut enc = png::Encoder::new(&mut out, w, h);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Best);
                enc.add_text_chunk("Title".into(), title.into())?;
                let mut wr = enc.write_header()?;
                wr.write_image_data(&buf)?;
            }
            Ok(out)
        }
    }
}

/// The default chart path: FILE with the extension `.svg`.
pub fn default_output(input: &Path) -> PathBuf {
    input.with_extension("svg")
}

/// Checks the flags that do not need the file.
fn check_flags(a: &PlotArgs) -> Result<(PathBuf, Format)> {
    for (flag, v) in [("--width", a.width), ("--height", a.height)] {
        if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
            return Err(Error::Flag {
                flag,
                value: v.to_string(),
                rule: format!("must be between {MIN_SIDE} and {MAX_SIDE} px"),
            });
        }
    }
    let output = a.output.clone().unwrap_or_else(|| default_output(&a.input));
    let format = Format::of(&output)?;
    if output == a.input {
        return Err(Error::Flag {
            flag: "--output",
            value: output.display().to_string(),
            rule: "is the input file".into(),
        });
    }
    Ok((output, format))
}

/// `drillsweep plot`: reads the file, builds the chart of the requested or detected
/// kind and writes it atomically as SVG or PNG.
pub fn plot(a: &PlotArgs) -> Result<PlotSummary> {
    let t0 = Instant::now();
    let (output, format) = check_flags(a)?;
    let t = Table::read(&a.input)?;
    if t.rb.rows == 0 {
        return Err(Error::Flag {
            flag: "FILE",
            value: a.input.display().to_string(),
            rule: "has no rows: nothing to plot".into(),
        });
    }
    let names = t.names();
    let detected = detect_kind(&names, t.distinct_modes()?.len());
    let kind = match (a.kind, detected) {
        (Some(k), _) => {
            if let Some(c) = required(k).iter().find(|c| !t.has(c)) {
                return Err(Error::Flag {
                    flag: "--kind",
                    value: k.as_str().into(),
                    rule: format!("{} has no column `{c}`", a.input.display()),
                });
            }
            k
        }
        (None, Some(k)) => k,
        (None, None) => {
            let rule = if t.has("w0_low") {
                "is a `drillsweep frontier` file: draw it over its sweep with `drillsweep plot SWEEP --frontier FILE`".to_string()
            } else {
                format!(
                    "has neither spectral_abscissa, outcome nor the lobes columns (it has {})",
                    names.join(", ")
                )
            };
            return Err(Error::Flag {
                flag: "FILE",
                value: a.input.display().to_string(),
                rule,
            });
        }
    };
    let misplaced = |flag: &'static str, value: &Option<PathBuf>, for_kind: Kind| -> Result<()> {
        match value {
            Some(v) if kind != for_kind => Err(Error::Flag {
                flag,
                value: v.display().to_string(),
                rule: format!(
                    "is for the {} (--kind {}), this is a {}",
                    for_kind.describe(),
                    for_kind.as_str(),
                    kind.describe()
                ),
            }),
            _ => Ok(()),
        }
    };
    misplaced("--boundary", &a.boundary, Kind::Stability)?;
    misplaced("--frontier", &a.frontier, Kind::Events)?;
    let mut notes = Vec::new();
    let (data, title) = match kind {
        Kind::Stability => stability_chart(&t, a, &mut notes)?,
        Kind::Events => events_chart(&t, a, &mut notes)?,
        Kind::Convergence => convergence_chart(&t, a)?,
        Kind::Lobes => {
            if let Some(n) = a.modes {
                return Err(Error::Flag {
                    flag: "--modes",
                    value: n.to_string(),
                    rule: "a lobes file has one N; --modes is for --kind stability or events"
                        .into(),
                });
            }
            let b = read_boundary(&t, "FILE")?;
            let n = b
                .modes
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            let title = format!("Stability boundary W0*(Omega0): {}, N = {n}", b.name);
            (ChartData::Lobes(b), title)
        }
    };
    let bytes = render(&data, &title, format, (a.width, a.height)).map_err(|e| Error::Io {
        path: output.clone(),
        source: std::io::Error::other(format!("drawing the chart: {e}")),
    })?;
    write_atomic(&output, &bytes)?;
    Ok(PlotSummary {
        output,
        kind,
        detected: a.kind.is_none(),
        format,
        size: (a.width, a.height),
        title,
        notes,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kind_from_columns() {
        let sweep = [
            "point_id",
            "modes",
            "w0",
            "omega0",
            "status",
            "spectral_abscissa",
            "rightmost_re",
            "rightmost_error",
        ];
        assert_eq!(detect_kind(&sweep, 1), Some(Kind::Stability));
        assert_eq!(detect_kind(&sweep, 3), Some(Kind::Convergence));
        let sim = [
            "point_id",
            "modes",
            "w0",
            "omega0",
            "status",
            "outcome",
            "first_bounce",
        ];
        assert_eq!(detect_kind(&sim, 1), Some(Kind::Events));
        assert_eq!(detect_kind(&sim, 2), Some(Kind::Events));
        let both: Vec<&str> = sweep.iter().chain(sim.iter()).copied().collect();
        assert_eq!(detect_kind(&both, 1), Some(Kind::Stability));
        let lobes = [
            "omega0",
            "w0",
            "omega",
            "omega2",
            "kind",
            "direction",
            "residual",
            "modes",
        ];
        assert_eq!(detect_kind(&lobes, 1), Some(Kind::Lobes));
        let frontier = [
            "omega0",
            "w0_low",
            "w0_high",
            "outcome_low",
            "outcome_high",
            "modes",
        ];
        assert_eq!(detect_kind(&frontier, 1), None);
        assert_eq!(detect_kind(&["t", "x"], 0), None);
    }

    #[test]
    fn formats_and_overrides() {
        assert_eq!(Format::of(Path::new("a/b.SVG")).unwrap(), Format::Svg);
        assert_eq!(Format::of(Path::new("b.png")).unwrap(), Format::Png);
        let e = Format::of(Path::new("b.pdf")).unwrap_err().to_string();
        assert!(
            e.contains("--output") && e.contains("b.pdf") && e.contains(".svg or .png"),
            "{e}"
        );
        assert!(Format::of(Path::new("noext")).is_err());
        assert_eq!(
            model_overrides("name = \"x\"\n[model]\nxi = 0.02\nblades = 4\n"),
            vec!["blades = 4", "xi = 0.02"]
        );
        assert!(model_overrides("name = \"x\"").is_empty());
        assert_eq!(short(0.02), "0.02");
        assert_eq!(short(31.416), "31.42");
        assert_eq!(short(45.0), "45");
        assert_eq!(short(-3.8586), "-3.859");
        assert_eq!(short(1e-8), "1e-8");
        assert_eq!(short(2.5e6), "2.5e6");
    }
}
