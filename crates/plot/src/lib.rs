//! Charts of drillsweep Parquet files, drawn with plotters to SVG or PNG, with an
//! embedded font (no system fonts, no C library), driven by a plain [`PlotOptions`].
//!
//! Four kinds of chart ([`Kind`]), picked from the file's columns or given:
//! - `stability`: the spectral abscissa (1/s) over (Omega0 in rad/s, W0 in kN) as a
//!   diverging colour map centred on zero (blue stable, red unstable, symmetric range),
//!   with the stability boundary on top: the rows of a `drillsweep lobes` file given
//!   as [`PlotOptions::boundary`], or else the zero contour of the grid by linear
//!   interpolation;
//! - `events`: the first event of a simulation sweep (bounce first, stick first, none,
//!   failed; invalid parameters grey), with a `drillsweep frontier` file's points on
//!   top when given as [`PlotOptions::frontier`];
//! - `convergence`: the rightmost root's error (1/s) against the number of Galerkin
//!   modes N on log-log axes, one line per (W0, Omega0) point, with an N^-2 reference;
//!   for a first-event map over several N (`--kind convergence` on a file with
//!   `outcome`), the fraction of cells whose first event differs from the largest N's;
//! - `lobes`: a `drillsweep lobes` file alone, W0* (kN) against Omega0 (rad/s),
//!   coloured by direction, double Hopf points marked.
//!
//! The pure parts (colour map, contour, curve linking, kind detection, reading the
//! grids) are functions of plain data; drawing is the last step, into memory, and the
//! bytes are written atomically by the sweep crate's writer (`.<name>.tmp` beside the
//! target, then renamed).
//!
//! Modules, in the order of the pipeline: [`table`] reads the file, [`data`] picks what
//! a chart shows, [`grid`] turns points into grids, contours and curves, [`colour`] maps
//! values to colours, and `draw` paints. This module holds the options, the kind
//! detection, rendering and [`plot`].

use arrow_array::{Array, Float64Array, StringArray, UInt32Array};
use drillsweep_sweep::columns;
use drillsweep_sweep::io::{read_file, write_atomic, ReadBack};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod categories;
pub mod colour;
mod convergence;
pub mod data;
mod draw;
mod draw_line;
mod draw_lobes;
pub mod error;
pub mod grid;
mod lobe_data;
pub mod orbits;
pub mod plane;
pub mod table;
pub mod trajectory;

use categories::*;
use colour::*;
use convergence::*;
use data::*;
use draw::*;
use draw_line::*;
use draw_lobes::*;
use lobe_data::*;
use orbits::*;
use plane::pick_plane;
use trajectory::*;
// Explicit, so that it wins over the `DrawResult` of plotters' prelude.
use draw::DrawResult;
pub use error::{Error, PlotOption, Result};
use grid::*;
pub use plane::{parse_where, AxisInfo, Plane};
use table::*;

/// The embedded font (DejaVu Sans, see `assets/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Spectral abscissa over (Omega0, W0), with the stability boundary.
    Stability,
    /// First event of the simulation over (Omega0, W0), with the frontier.
    Events,
    /// Rightmost-root error against N (log-log).
    Convergence,
    /// A `drillsweep lobes` file: W0* against Omega0.
    Lobes,
    /// A `drillsweep simulate --trajectory` file: time series with phases and events.
    Trajectory,
    /// The long-run regime of a run through stick-slip over (Omega0, W0), with the
    /// stability boundary.
    Regimes,
    /// The stick-slip severity over (Omega0, W0), in bands, with the stability boundary.
    Severity,
    /// A `drillsweep orbits` file: the bifurcation diagram of its branches.
    Orbits,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 8] = [
        Kind::Stability,
        Kind::Events,
        Kind::Convergence,
        Kind::Lobes,
        Kind::Trajectory,
        Kind::Regimes,
        Kind::Severity,
        Kind::Orbits,
    ];

    /// Its name (`--kind`).
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Stability => "stability",
            Kind::Events => "events",
            Kind::Convergence => "convergence",
            Kind::Lobes => "lobes",
            Kind::Trajectory => "trajectory",
            Kind::Regimes => "regimes",
            Kind::Severity => "severity",
            Kind::Orbits => "orbits",
        }
    }

    /// What the chart shows, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Stability => "stability map",
            Kind::Events => "first-event map",
            Kind::Convergence => "convergence plot",
            Kind::Lobes => "stability boundary chart",
            Kind::Trajectory => "trajectory chart",
            Kind::Regimes => "regime map",
            Kind::Severity => "severity map",
            Kind::Orbits => "bifurcation diagram",
        }
    }
}

impl std::str::FromStr for Kind {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Kind, String> {
        Kind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                "must be stability, events, convergence, lobes, trajectory, regimes, severity or orbits"
                    .to_string()
            })
    }
}

/// How the spectral abscissa is mapped onto the colour ramp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourScale {
    /// Symmetric logarithm: linear within +-range * 10^-3, logarithmic outside, so that
    /// small stable margins stay visible next to large growth rates.
    #[default]
    Symlog,
    /// Linear from -range to +range.
    Linear,
}

impl ColourScale {
    /// Every scale.
    pub const ALL: [ColourScale; 2] = [ColourScale::Symlog, ColourScale::Linear];

    /// Its name (`--scale`).
    pub fn as_str(self) -> &'static str {
        match self {
            ColourScale::Symlog => "symlog",
            ColourScale::Linear => "linear",
        }
    }
}

impl std::str::FromStr for ColourScale {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<ColourScale, String> {
        ColourScale::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| "must be symlog or linear".to_string())
    }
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
    /// The format of `path` from its extension (case-insensitive), or the error naming
    /// the output.
    pub fn of(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
        {
            Some(e) if e == "svg" => Ok(Format::Svg),
            Some(e) if e == "png" => Ok(Format::Png),
            _ => Err(bad(
                PlotOption::Output,
                path.display(),
                "the chart's extension must be .svg or .png",
            )),
        }
    }
}

/// What to chart, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// A Parquet file written by `drillsweep run`, `lobes`, `frontier`, `orbits` or
    /// `simulate --trajectory`.
    pub input: PathBuf,
    /// The chart to write, `.svg` or `.png`; `None`: the input with `.svg`.
    pub output: Option<PathBuf>,
    /// The kind of chart; `None`: picked from the file's columns.
    pub kind: Option<Kind>,
    /// A `drillsweep lobes` file whose boundary is drawn on the stability map.
    pub boundary: Option<PathBuf>,
    /// A `drillsweep frontier` file whose points are drawn on the first-event map.
    pub frontier: Option<PathBuf>,
    /// A `drillsweep orbits` file whose bistable ranges are drawn on the stability map
    /// or the lobes chart.
    pub orbits: Option<PathBuf>,
    /// The N to map when the file holds several; `None`: the largest.
    pub modes: Option<u32>,
    /// Chart width (px), in `MIN_SIDE..=MAX_SIDE`.
    pub width: u32,
    /// Chart height (px), in `MIN_SIDE..=MAX_SIDE`.
    pub height: u32,
    /// Colour scale of the stability map.
    pub scale: ColourScale,
    /// The x axis of a map (a parameter column); `None`: Omega0.
    pub x: Option<String>,
    /// The y axis of a map (a parameter column); `None`: W0.
    pub y: Option<String>,
    /// The values of the other swept axes (name, SI value): required for each axis
    /// with several values besides x and y.
    pub fixed: Vec<(String, f64)>,
}

impl PlotOptions {
    /// The default chart of `input`: kind from the columns, `input` with `.svg`,
    /// [`DEFAULT_WIDTH`] x [`DEFAULT_HEIGHT`] px, symlog colours.
    pub fn new(input: impl Into<PathBuf>) -> Self {
        PlotOptions {
            input: input.into(),
            output: None,
            kind: None,
            boundary: None,
            frontier: None,
            orbits: None,
            modes: None,
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            scale: ColourScale::default(),
            x: None,
            y: None,
            fixed: Vec::new(),
        }
    }
}

/// What `plot` drew.
#[derive(Debug, Clone)]
pub struct PlotSummary {
    /// The chart written.
    pub output: PathBuf,
    /// Its kind.
    pub kind: Kind,
    /// True when the kind was picked from the columns (no [`PlotOptions::kind`]).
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

/// The kind of chart that a file with these columns and this many distinct N values
/// makes: several N with stability is a convergence plot; stability columns make a
/// stability map; `outcome` a first-event map; the lobes columns a lobes chart. None
/// when no chart fits.
pub fn detect_kind(columns: &[&str], distinct_modes: usize) -> Option<Kind> {
    let has = |c: &str| columns.contains(&c);
    if has(columns::SPECTRAL_ABSCISSA) && has(columns::W0) && has(columns::OMEGA0) {
        if distinct_modes > 1 && has(columns::RIGHTMOST_RE) {
            Some(Kind::Convergence)
        } else {
            Some(Kind::Stability)
        }
    } else if has(columns::OUTCOME) && has(columns::W0) && has(columns::OMEGA0) {
        Some(Kind::Events)
    } else if has(columns::SPECIAL)
        && has(columns::FLOQUET_MAX)
        && has(columns::AMP_W)
        && has(columns::BRANCH)
    {
        Some(Kind::Orbits)
    } else if has(columns::OMEGA0)
        && has(columns::W0)
        && has(columns::KIND)
        && has(columns::DIRECTION)
    {
        Some(Kind::Lobes)
    } else if [
        columns::T,
        columns::V,
        columns::PHASE,
        columns::CHIP,
        columns::BIT_SPEED,
    ]
    .iter()
    .all(|c| has(c))
    {
        Some(Kind::Trajectory)
    } else {
        None
    }
}

/// The columns a kind needs.
fn required(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::Stability => &[
            columns::OMEGA0,
            columns::W0,
            columns::MODES,
            columns::SPECTRAL_ABSCISSA,
        ],
        Kind::Events => &[
            columns::OMEGA0,
            columns::W0,
            columns::MODES,
            columns::STATUS,
            columns::OUTCOME,
        ],
        Kind::Convergence => &[
            columns::OMEGA0,
            columns::W0,
            columns::MODES,
            columns::RIGHTMOST_RE,
            columns::RIGHTMOST_ERROR,
        ],
        Kind::Lobes => &[
            columns::OMEGA0,
            columns::W0,
            columns::KIND,
            columns::DIRECTION,
        ],
        Kind::Trajectory => &[
            columns::T,
            columns::V,
            columns::PHASE,
            columns::CHIP,
            columns::BIT_SPEED,
        ],
        Kind::Regimes => &[
            columns::OMEGA0,
            columns::W0,
            columns::MODES,
            columns::STATUS,
            columns::REGIME,
        ],
        Kind::Severity => &[
            columns::OMEGA0,
            columns::W0,
            columns::MODES,
            columns::STATUS,
            columns::SEVERITY,
        ],
        Kind::Orbits => &[
            columns::BRANCH,
            columns::OMEGA0,
            columns::W0,
            columns::SPECIAL,
            columns::STABLE,
            columns::AMP_W,
        ],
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

fn bad(option: PlotOption, value: impl ToString, rule: impl Into<String>) -> Error {
    Error::Option {
        option,
        value: value.to_string(),
        rule: rule.into(),
    }
}

/// Checks the options that do not need the file; the chart's path and format.
fn check_options(a: &PlotOptions) -> Result<(PathBuf, Format)> {
    for (option, v) in [(PlotOption::Width, a.width), (PlotOption::Height, a.height)] {
        if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
            return Err(bad(
                option,
                v,
                format!("must be between {MIN_SIDE} and {MAX_SIDE} px"),
            ));
        }
    }
    let output = a.output.clone().unwrap_or_else(|| default_output(&a.input));
    let format = Format::of(&output)?;
    if output == a.input {
        return Err(bad(
            PlotOption::Output,
            output.display(),
            "is the input file",
        ));
    }
    Ok((output, format))
}

/// The kind asked for (when the file has its columns), or the one its columns make.
fn choose_kind(t: &Table, a: &PlotOptions) -> Result<Kind> {
    let names = t.names();
    match (a.kind, detect_kind(&names, t.distinct_modes()?.len())) {
        // A first-event map over several N makes a class convergence plot.
        (Some(Kind::Convergence), _)
            if [
                columns::OMEGA0,
                columns::W0,
                columns::MODES,
                columns::STATUS,
                columns::OUTCOME,
            ]
            .iter()
            .all(|c| t.has(c)) =>
        {
            Ok(Kind::Convergence)
        }
        (Some(k), _) => match required(k).iter().find(|c| !t.has(c)) {
            Some(c) => Err(bad(
                PlotOption::Kind,
                k.as_str(),
                format!("{} has no column `{c}`", a.input.display()),
            )),
            None => Ok(k),
        },
        (None, Some(k)) => Ok(k),
        (None, None) => {
            let rule = if t.has(columns::W0_LOW) {
                "is a `drillsweep frontier` file: draw it over its sweep with `drillsweep plot SWEEP --frontier FILE`".to_string()
            } else {
                format!(
                    "has neither spectral_abscissa, outcome nor the lobes columns (it has {})",
                    names.join(", ")
                )
            };
            Err(bad(PlotOption::Input, a.input.display(), rule))
        }
    }
}

/// Refuses an overlay file given for another kind of chart.
fn check_overlays(a: &PlotOptions, kind: Kind) -> Result<()> {
    let maps = [Kind::Stability, Kind::Regimes, Kind::Severity];
    for (option, value, for_kind, kinds) in [
        (
            PlotOption::Boundary,
            &a.boundary,
            Kind::Stability,
            &maps[..],
        ),
        (
            PlotOption::Frontier,
            &a.frontier,
            Kind::Events,
            &[Kind::Events][..],
        ),
        (
            PlotOption::Orbits,
            &a.orbits,
            Kind::Stability,
            &[Kind::Stability, Kind::Lobes][..],
        ),
    ] {
        if let Some(v) = value.as_ref().filter(|_| !kinds.contains(&kind)) {
            return Err(bad(
                option,
                v.display(),
                format!(
                    "is for the {} (--kind {}), this is a {}",
                    for_kind.describe(),
                    for_kind.as_str(),
                    kind.describe()
                ),
            ));
        }
    }
    Ok(())
}

/// The lobes chart of a lobes file, and its title.
fn lobes_chart(t: &Table, a: &PlotOptions) -> Result<(ChartData, String)> {
    if let Some(n) = a.modes {
        return Err(bad(
            PlotOption::Modes,
            n,
            "a lobes file has one N; --modes is for --kind stability or events",
        ));
    }
    let b = read_boundary(t, PlotOption::Input)?;
    let n = b
        .modes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let title = format!("Stability boundary W0*(Omega0): {}, N = {n}", b.name);
    let bistable = a.orbits.as_deref().map(read_bistable).transpose()?;
    Ok((ChartData::Lobes(b, bistable), title))
}

/// Reads the file, builds the chart of the requested or detected kind and writes it
/// atomically as SVG or PNG.
pub fn plot(a: &PlotOptions) -> Result<PlotSummary> {
    let t0 = Instant::now();
    let (output, format) = check_options(a)?;
    let t = Table::read(&a.input)?;
    if t.rb.rows == 0 {
        return Err(bad(
            PlotOption::Input,
            a.input.display(),
            "has no rows: nothing to plot",
        ));
    }
    let kind = choose_kind(&t, a)?;
    check_overlays(a, kind)?;
    let mut notes = Vec::new();
    let (data, title) = match kind {
        Kind::Stability => stability_chart(&t, a, &mut notes)?,
        Kind::Events => events_chart(&t, a, &mut notes)?,
        Kind::Convergence => convergence_chart(&t, a)?,
        Kind::Lobes => lobes_chart(&t, a)?,
        Kind::Trajectory => trajectory_chart(&t, a)?,
        Kind::Regimes => category_chart(&t, a, LongRunMap::Regimes, &mut notes)?,
        Kind::Severity => category_chart(&t, a, LongRunMap::Severity, &mut notes)?,
        Kind::Orbits => orbits_chart(&t, a)?,
    };
    let bytes = render(&data, &title, format, (a.width, a.height)).map_err(|e| Error::Draw {
        path: output.clone(),
        message: e.to_string(),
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
    fn kinds_and_scales_parse_their_names() {
        for k in Kind::ALL {
            assert_eq!(k.as_str().parse::<Kind>(), Ok(k));
        }
        for s in ColourScale::ALL {
            assert_eq!(s.as_str().parse::<ColourScale>(), Ok(s));
        }
        assert!("pie".parse::<Kind>().is_err());
        assert!("log".parse::<ColourScale>().is_err());
    }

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
        let traj = [
            "t",
            "x",
            "v",
            "theta",
            "w",
            "a1",
            "phase",
            "chip",
            "bit_speed",
        ];
        assert_eq!(detect_kind(&traj, 0), Some(Kind::Trajectory));
        assert_eq!(detect_kind(&["t", "x"], 0), None);
    }

    #[test]
    fn formats_and_overrides() {
        assert_eq!(Format::of(Path::new("a/b.SVG")).unwrap(), Format::Svg);
        assert_eq!(Format::of(Path::new("b.png")).unwrap(), Format::Png);
        let e = Format::of(Path::new("b.pdf")).unwrap_err();
        assert!(
            matches!(&e, Error::Option { option: PlotOption::Output, value, .. } if value == "b.pdf"),
            "{e}"
        );
        assert!(e.to_string().contains(".svg or .png"), "{e}");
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
