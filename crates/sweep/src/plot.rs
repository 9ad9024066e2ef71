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

use crate::error::{Error, Result};
use crate::sink::{read_file, tmp_path, ReadBack};
use arrow_array::{Array, Float64Array, StringArray, UInt32Array};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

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

// ---------------------------------------------------------------------------------
// Colour map

/// The diverging ramp (ColorBrewer RdBu, reversed): blue at -1, near-white at 0, red
/// at +1, at eleven evenly spaced stops.
const RAMP: [(u8, u8, u8); 11] = [
    (5, 48, 97),
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
    (103, 0, 31),
];

/// The colour of `t` in [-1, 1] on the diverging ramp (clamped; NaN maps to 0).
pub fn ramp(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(-1.0, 1.0) };
    let s = (t + 1.0) * 5.0; // 0..=10
    let i = (s.floor() as usize).min(9);
    let f = s - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A colour scale centred on zero with a symmetric range [-range, range] (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diverging {
    /// Half-width of the range (1/s), > 0: the largest |value| mapped.
    pub range: f64,
    /// Linear or symmetric-log.
    pub scale: ColourScale,
}

impl Diverging {
    /// The scale whose range is the largest finite |value| (1 when there is none or it
    /// is zero), so that zero is the centre and the extreme value of either sign ends
    /// the ramp.
    pub fn fit(values: impl IntoIterator<Item = f64>, scale: ColourScale) -> Self {
        let m = values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        Diverging {
            range: if m > 0.0 { m } else { 1.0 },
            scale,
        }
    }

    /// The linear threshold of the symmetric-log scale (1/s).
    pub fn linthresh(&self) -> f64 {
        self.range * 10f64.powf(-SYMLOG_DECADES)
    }

    /// `v` (1/s) mapped to [-1, 1]: odd (`normalise(-v) = -normalise(v)`), 0 at 0,
    /// +-1 at +-range, monotone.
    pub fn normalise(&self, v: f64) -> f64 {
        let v = v.clamp(-self.range, self.range);
        match self.scale {
            ColourScale::Linear => v / self.range,
            ColourScale::Symlog => {
                let c = self.linthresh();
                v.signum() * (v.abs() / c).ln_1p() / (self.range / c).ln_1p()
            }
        }
    }

    /// The inverse of [`Diverging::normalise`]: the value (1/s) at `t` in [-1, 1].
    pub fn value_at(&self, t: f64) -> f64 {
        let t = t.clamp(-1.0, 1.0);
        match self.scale {
            ColourScale::Linear => t * self.range,
            ColourScale::Symlog => {
                let c = self.linthresh();
                t.signum() * c * ((t.abs() * (self.range / c).ln_1p()).exp() - 1.0)
            }
        }
    }

    /// The colour of `v` (1/s).
    pub fn colour(&self, v: f64) -> RGBColor {
        ramp(self.normalise(v))
    }

    /// Values (1/s) to label on the colour bar, ascending: 0, +-range, and for the
    /// symmetric-log scale the powers of ten between the threshold and the range; for
    /// the linear one the halves.
    pub fn ticks(&self) -> Vec<f64> {
        let r = self.range;
        let mut pos = vec![r];
        match self.scale {
            ColourScale::Linear => pos.push(r / 2.0),
            ColourScale::Symlog => {
                let lo = (self.linthresh() * 3.0).log10().ceil() as i32;
                let hi = r.log10().floor() as i32;
                for k in lo..=hi {
                    let p = 10f64.powi(k);
                    // Keep labels apart from the end label.
                    if self.normalise(p) < 0.93 {
                        pos.push(p);
                    }
                }
            }
        }
        let mut out: Vec<f64> = pos.iter().map(|p| -p).collect();
        out.push(0.0);
        out.extend(pos);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }
}

// ---------------------------------------------------------------------------------
// Grids and contours

/// Values on a rectangular (Omega0, W0) grid: `xs` are the Omega0 values (rad/s) and
/// `ys` the W0 values (N), both ascending; `values[iy * xs.len() + ix]` is the value at
/// (`xs[ix]`, `ys[iy]`), None where there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap<T> {
    /// Omega0 values (rad/s), ascending.
    pub xs: Vec<f64>,
    /// W0 values (N), ascending.
    pub ys: Vec<f64>,
    /// Row-major values, W0 outer.
    pub values: Vec<Option<T>>,
}

/// A grid point: Omega0 (rad/s), W0 (N) and its value, if any.
pub type GridPoint<T> = (f64, f64, Option<T>);

impl<T: Clone> GridMap<T> {
    /// The grid spanned by the points (x = Omega0, y = W0) with their values. A point
    /// given twice is an error (the file sweeps an axis besides W0, Omega0 and N).
    pub fn from_points(points: &[GridPoint<T>]) -> std::result::Result<Self, String> {
        let uniq = |f: &dyn Fn(&GridPoint<T>) -> f64| {
            let mut v: Vec<f64> = points.iter().map(f).filter(|v| v.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        };
        let xs = uniq(&|p| p.0);
        let ys = uniq(&|p| p.1);
        let mut values = vec![None; xs.len() * ys.len()];
        let mut seen = vec![false; values.len()];
        for (x, y, v) in points {
            let (Ok(ix), Ok(iy)) = (
                xs.binary_search_by(|a| a.total_cmp(x)),
                ys.binary_search_by(|a| a.total_cmp(y)),
            ) else {
                return Err(format!("a non-finite coordinate (omega0 {x}, w0 {y})"));
            };
            let k = iy * xs.len() + ix;
            if seen[k] {
                return Err(format!(
                    "two rows at omega0 = {x} rad/s, w0 = {y} N: the file sweeps another axis too, and a map shows the (Omega0, W0) plane only"
                ));
            }
            seen[k] = true;
            values[k] = v.clone();
        }
        Ok(GridMap { xs, ys, values })
    }

    /// The value at (ix, iy).
    pub fn at(&self, ix: usize, iy: usize) -> Option<&T> {
        self.values[iy * self.xs.len() + ix].as_ref()
    }
}

/// Cell edges around ascending centres: midpoints between neighbours, and half a step
/// beyond the ends (one centre: +-0.5 % of it, or +-0.5).
pub fn cell_edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![],
        1 => {
            let h = if c[0] != 0.0 { c[0].abs() * 0.005 } else { 0.5 };
            vec![c[0] - h, c[0] + h]
        }
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - (c[1] - c[0]) / 2.0);
            for w in c.windows(2) {
                e.push((w[0] + w[1]) / 2.0);
            }
            e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
            e
        }
    }
}

/// Where `v` changes sign between (a, va) and (b, vb), by linear interpolation; None
/// when both are on the same side (v > 0 is one side, v <= 0 the other).
fn crossing(a: f64, va: f64, b: f64, vb: f64) -> Option<f64> {
    if (va > 0.0) == (vb > 0.0) || !va.is_finite() || !vb.is_finite() {
        return None;
    }
    Some(a + (b - a) * va / (va - vb))
}

/// The zero crossings of the grid's values along W0: for every Omega0 (x) and every
/// pair of neighbouring W0 values whose values differ in sign, the W0 (N) where the
/// linear interpolation between them is zero. Returns (Omega0, W0) pairs, by Omega0
/// then W0.
pub fn zero_crossings_w0(g: &GridMap<f64>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for ix in 0..g.xs.len() {
        for iy in 0..g.ys.len().saturating_sub(1) {
            if let (Some(&a), Some(&b)) = (g.at(ix, iy), g.at(ix, iy + 1)) {
                if let Some(w) = crossing(g.ys[iy], a, g.ys[iy + 1], b) {
                    out.push((g.xs[ix], w));
                }
            }
        }
    }
    out
}

/// The zero contour of the grid's values as line segments in (Omega0, W0), by marching
/// squares: on every cell with four values, the crossings on its edges (linear
/// interpolation, as [`zero_crossings_w0`] along W0) joined pairwise; a saddle cell is
/// resolved by the mean of its corners. Zero-length pieces (a zero on a corner) are
/// dropped.
pub fn zero_contour(g: &GridMap<f64>) -> Vec<[(f64, f64); 2]> {
    let mut segs = Vec::new();
    for iy in 0..g.ys.len().saturating_sub(1) {
        for ix in 0..g.xs.len().saturating_sub(1) {
            let c = [(ix, iy), (ix + 1, iy), (ix + 1, iy + 1), (ix, iy + 1)];
            let v: Vec<f64> = c.iter().filter_map(|&(i, j)| g.at(i, j).copied()).collect();
            if v.len() < 4 || v.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let p = |k: usize| (g.xs[c[k].0], g.ys[c[k].1]);
            // Edge k joins corner k and corner k+1.
            let mut hits: [Option<(f64, f64)>; 4] = [None; 4];
            for k in 0..4 {
                let (a, b) = (p(k), p((k + 1) % 4));
                let (va, vb) = (v[k], v[(k + 1) % 4]);
                hits[k] = if a.1 == b.1 {
                    crossing(a.0, va, b.0, vb).map(|x| (x, a.1))
                } else {
                    crossing(a.1, va, b.1, vb).map(|y| (a.0, y))
                };
            }
            let found: Vec<(f64, f64)> = hits.iter().flatten().copied().collect();
            match found.len() {
                2 => segs.push([found[0], found[1]]),
                4 => {
                    let centre = v.iter().sum::<f64>() / 4.0;
                    let h = |k: usize| hits[k].expect("four hits");
                    if (centre > 0.0) == (v[0] > 0.0) {
                        // Corners 0 and 2 connect through the centre: cut off 1 and 3.
                        segs.push([h(0), h(1)]);
                        segs.push([h(2), h(3)]);
                    } else {
                        segs.push([h(3), h(0)]);
                        segs.push([h(1), h(2)]);
                    }
                }
                _ => {}
            }
        }
    }
    // A zero exactly on a corner gives a zero-length piece: nothing to draw.
    segs.retain(|s| s[0] != s[1]);
    segs
}

/// Joins points (x, y, key) into polylines along x: points at neighbouring x values
/// (in the sorted set of x values) with the same key are joined when their y differ by
/// at most `max_jump`, each point to the nearest such point, each at most once. Curves
/// come out in order of their first point; single points are curves of one point.
pub fn link_curves<K: PartialEq + Clone>(
    points: &[(f64, f64, K)],
    max_jump: f64,
) -> Vec<(K, Vec<(f64, f64)>)> {
    let mut xs: Vec<f64> = points
        .iter()
        .map(|p| p.0)
        .filter(|x| x.is_finite())
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut curves: Vec<(K, Vec<(f64, f64)>)> = Vec::new();
    // Curves ending at the previous x: their indices.
    let mut open: Vec<usize> = Vec::new();
    for x in xs {
        let mut col: Vec<&(f64, f64, K)> = points.iter().filter(|p| p.0 == x).collect();
        col.sort_by(|a, b| a.1.total_cmp(&b.1));
        // Candidate links (distance, point in column, open curve), nearest first.
        let mut cand = Vec::new();
        for (i, p) in col.iter().enumerate() {
            for &c in &open {
                let (k, pts) = &curves[c];
                let tail = pts.last().expect("curves are not empty");
                let d = (tail.1 - p.1).abs();
                if *k == p.2 && d <= max_jump {
                    cand.push((d, i, c));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut taken_p = vec![None; col.len()];
        let mut taken_c = BTreeSet::new();
        for (_, i, c) in cand {
            if taken_p[i].is_none() && !taken_c.contains(&c) {
                taken_p[i] = Some(c);
                taken_c.insert(c);
            }
        }
        let mut next = Vec::with_capacity(col.len());
        for (i, p) in col.iter().enumerate() {
            let c = match taken_p[i] {
                Some(c) => {
                    curves[c].1.push((p.0, p.1));
                    c
                }
                None => {
                    curves.push((p.2.clone(), vec![(p.0, p.1)]));
                    curves.len() - 1
                }
            };
            next.push(c);
        }
        open = next;
    }
    curves
}

// ---------------------------------------------------------------------------------
// Reading columns

/// A Parquet file read for plotting: its batches, column names and metadata.
struct Table {
    path: PathBuf,
    rb: ReadBack,
    columns: Vec<String>,
}

impl Table {
    fn read(path: &Path) -> Result<Table> {
        let rb = read_file(path)?;
        let columns = rb
            .batches
            .first()
            .map(|b| {
                b.schema()
                    .fields()
                    .iter()
                    .map(|f| f.name().clone())
                    .collect()
            })
            .unwrap_or_default();
        Ok(Table {
            path: path.to_path_buf(),
            rb,
            columns,
        })
    }

    fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|s| s.as_str()).collect()
    }

    fn has(&self, c: &str) -> bool {
        self.columns.iter().any(|x| x == c)
    }

    fn meta(&self, key: &str) -> Option<&str> {
        self.rb
            .metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn bad(&self, column: &str, rule: String) -> Error {
        Error::Parquet {
            path: self.path.clone(),
            message: format!("column `{column}`: {rule}"),
        }
    }

    fn arrays<'a, A: Array + 'static>(&'a self, column: &str, ty: &str) -> Result<Vec<&'a A>> {
        let mut out = Vec::with_capacity(self.rb.batches.len());
        for b in &self.rb.batches {
            let col = b
                .column_by_name(column)
                .ok_or_else(|| self.bad(column, "missing".into()))?;
            let a = col.as_any().downcast_ref::<A>().ok_or_else(|| {
                self.bad(column, format!("expected {ty}, found {}", col.data_type()))
            })?;
            out.push(a);
        }
        Ok(out)
    }

    fn f64s(&self, column: &str) -> Result<Vec<Option<f64>>> {
        let a = self.arrays::<Float64Array>(column, "Float64")?;
        Ok(a.iter().flat_map(|a| a.iter()).collect())
    }

    fn u32s(&self, column: &str) -> Result<Vec<Option<u32>>> {
        let a = self.arrays::<UInt32Array>(column, "UInt32")?;
        Ok(a.iter().flat_map(|a| a.iter()).collect())
    }

    fn strs(&self, column: &str) -> Result<Vec<Option<String>>> {
        let a = self.arrays::<StringArray>(column, "Utf8")?;
        Ok(a.iter()
            .flat_map(|a| a.iter().map(|s| s.map(str::to_string)))
            .collect())
    }

    /// A column that must have no nulls.
    fn f64s_required(&self, column: &str) -> Result<Vec<f64>> {
        self.f64s(column)?
            .into_iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| self.bad(column, format!("null at row {i}"))))
            .collect()
    }

    fn modes(&self) -> Result<Vec<u32>> {
        if !self.has("modes") {
            return Ok(vec![0; self.rb.rows]);
        }
        self.u32s("modes")?
            .into_iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| self.bad("modes", format!("null at row {i}"))))
            .collect()
    }

    fn distinct_modes(&self) -> Result<BTreeSet<u32>> {
        Ok(self.modes()?.into_iter().collect())
    }

    /// The parameter set: the spec's name and its `[model]` overrides, e.g.
    /// `nw2013-lobes (xi = 0.02)`.
    fn parameter_set(&self) -> String {
        let name = self
            .meta("drillsweep.name")
            .map(str::to_string)
            .unwrap_or_else(|| {
                self.path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
        let overrides = self
            .meta("drillsweep.spec")
            .map(model_overrides)
            .unwrap_or_default();
        if overrides.is_empty() {
            format!("{name} (MODEL.md defaults)")
        } else {
            format!("{name} ({})", overrides.join(", "))
        }
    }

    fn params(&self) -> BTreeMap<String, f64> {
        self.meta("drillsweep.params")
            .and_then(|s| serde_json::from_str(s).ok())
            .unwrap_or_default()
    }
}

/// The `[model]` overrides of a spec's TOML text as `name = value` strings, in the
/// spec's order of keys (sorted); empty when there are none or the text does not parse.
pub fn model_overrides(spec: &str) -> Vec<String> {
    let Ok(t) = spec.parse::<toml::Table>() else {
        return vec![];
    };
    match t.get("model") {
        Some(toml::Value::Table(m)) => m
            .iter()
            .map(|(k, v)| match v {
                toml::Value::Float(f) => format!("{k} = {}", short(*f)),
                toml::Value::Integer(i) => format!("{k} = {i}"),
                other => format!("{k} = {other}"),
            })
            .collect(),
        _ => vec![],
    }
}

/// A number in at most 4 significant digits, without trailing zeros.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let e = format!("{v:.3e}");
        match e.split_once('e') {
            Some((m, x)) if m.contains('.') => {
                format!("{}e{x}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => e,
        }
    }
}

/// The `[simulation]` settings that differ between two specs' TOML texts, as
/// `key a vs b` (absent keys as `-`); empty when either has none.
pub fn simulation_differences(a: &str, b: &str) -> Vec<String> {
    let sim = |s: &str| match s.parse::<toml::Table>().ok()?.remove("simulation")? {
        toml::Value::Table(t) => Some(t),
        _ => None,
    };
    let (Some(a), Some(b)) = (sim(a), sim(b)) else {
        return vec![];
    };
    let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let show = |v: Option<&toml::Value>| match v {
        None => "-".to_string(),
        Some(toml::Value::Float(f)) => short(*f),
        Some(v) => v.to_string(),
    };
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("{k} {} vs {}", show(a.get(k)), show(b.get(k))))
        .collect()
}

/// The base parameters that differ between two files (ignoring W0 and Omega0, which
/// are axes), as `name a vs b`.
fn param_differences(a: &BTreeMap<String, f64>, b: &BTreeMap<String, f64>) -> Vec<String> {
    a.iter()
        .filter(|(k, _)| k.as_str() != "w0" && k.as_str() != "omega0")
        .filter_map(|(k, va)| {
            let vb = b.get(k)?;
            ((va - vb).abs() > 1e-12 * va.abs().max(vb.abs()))
                .then(|| format!("{k} {} vs {}", short(*va), short(*vb)))
        })
        .collect()
}

// ---------------------------------------------------------------------------------
// Chart data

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
fn direction_colour(d: &str) -> RGBColor {
    match d {
        "destabilising" => RGBColor(178, 24, 43),
        "stabilising" => RGBColor(33, 102, 172),
        _ => RGBColor(90, 90, 90),
    }
}

/// A boundary read from a lobes file, in (rad/s, kN).
#[derive(Debug, Clone, Default)]
struct Boundary {
    /// Curves of Hopf points (direction, points).
    curves: Vec<(String, Vec<(f64, f64)>)>,
    /// Double Hopf points.
    double_hopf: Vec<(f64, f64)>,
    /// N of the file (0 when unknown).
    modes: BTreeSet<u32>,
    params: BTreeMap<String, f64>,
    name: String,
}

fn read_boundary(t: &Table, flag: &'static str) -> Result<Boundary> {
    for c in required(Kind::Lobes) {
        if !t.has(c) {
            return Err(Error::Flag {
                flag,
                value: t.path.display().to_string(),
                rule: format!("not a `drillsweep lobes` file: no column `{c}`"),
            });
        }
    }
    let om = t.f64s_required("omega0")?;
    let w0 = t.f64s_required("w0")?;
    let kind = t.strs("kind")?;
    let dir = t.strs("direction")?;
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
        double_hopf: dh,
        modes: t.distinct_modes()?,
        params: t.params(),
        name: t.parameter_set(),
    })
}

/// The stability map to draw.
struct StabilityChart {
    grid: GridMap<f64>,
    scale: Diverging,
    /// Boundary from a lobes file, or the grid's zero contour.
    boundary: Option<Boundary>,
    contour: Vec<[(f64, f64); 2]>,
    missing: usize,
}

struct EventsChart {
    grid: GridMap<Event>,
    counts: BTreeMap<Event, usize>,
    frontier: Vec<(String, Vec<(f64, f64)>)>,
    frontier_points: usize,
}

struct ConvergenceChart {
    series: Vec<(String, Vec<(f64, f64)>)>,
    quantity: &'static str,
}

enum ChartData {
    Stability(StabilityChart),
    Events(EventsChart),
    Convergence(ConvergenceChart),
    Lobes(Boundary),
}

/// The N to map: `--modes` (which must be in the file) or the largest.
fn pick_modes(t: &Table, want: Option<u32>, notes: &mut Vec<String>) -> Result<(u32, String)> {
    let all = t.distinct_modes()?;
    let list = all
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let n = match want {
        Some(n) if all.contains(&n) => n,
        Some(n) => {
            return Err(Error::Flag {
                flag: "--modes",
                value: n.to_string(),
                rule: format!("the file holds N = {list} only"),
            })
        }
        None => *all.iter().next_back().ok_or_else(|| Error::Flag {
            flag: "FILE",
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

fn grid_err(t: &Table) -> impl Fn(String) -> Error + '_ {
    move |m| Error::Parquet {
        path: t.path.clone(),
        message: m,
    }
}

fn stability_chart(
    t: &Table,
    a: &PlotArgs,
    notes: &mut Vec<String>,
) -> Result<(ChartData, String)> {
    let (n, nlabel) = pick_modes(t, a.modes, notes)?;
    let modes = t.modes()?;
    let om = t.f64s_required("omega0")?;
    let w0 = t.f64s_required("w0")?;
    let sa = t.f64s("spectral_abscissa")?;
    let pts: Vec<(f64, f64, Option<f64>)> = (0..om.len())
        .filter(|&i| modes[i] == n)
        .map(|i| (om[i], w0[i], sa[i].filter(|v| v.is_finite())))
        .collect();
    let grid = GridMap::from_points(&pts).map_err(grid_err(t))?;
    let missing = grid.values.iter().filter(|v| v.is_none()).count();
    let scale = Diverging::fit(grid.values.iter().flatten().copied(), a.scale);
    let (boundary, contour) = match &a.boundary {
        Some(p) => {
            let bt = Table::read(p)?;
            let b = read_boundary(&bt, "--boundary")?;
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
            (Some(b), vec![])
        }
        None => (None, zero_contour(&grid)),
    };
    let title = format!("Stability map: {}, {nlabel}", t.parameter_set());
    Ok((
        ChartData::Stability(StabilityChart {
            grid,
            scale,
            boundary,
            contour,
            missing,
        }),
        title,
    ))
}

fn events_chart(t: &Table, a: &PlotArgs, notes: &mut Vec<String>) -> Result<(ChartData, String)> {
    let (n, nlabel) = pick_modes(t, a.modes, notes)?;
    let modes = t.modes()?;
    let om = t.f64s_required("omega0")?;
    let w0 = t.f64s_required("w0")?;
    let status = t.strs("status")?;
    let outcome = t.strs("outcome")?;
    let pts: Vec<(f64, f64, Option<Event>)> = (0..om.len())
        .filter(|&i| modes[i] == n)
        .map(|i| {
            (
                om[i],
                w0[i],
                Some(Event::of(status[i].as_deref(), outcome[i].as_deref())),
            )
        })
        .collect();
    let grid = GridMap::from_points(&pts).map_err(grid_err(t))?;
    let mut counts = BTreeMap::new();
    for e in grid.values.iter().flatten() {
        *counts.entry(*e).or_insert(0) += 1;
    }
    let (mut frontier, mut frontier_points) = (vec![], 0);
    if let Some(p) = &a.frontier {
        let ft = Table::read(p)?;
        for c in ["omega0", "w0_low", "w0_high", "outcome_low", "outcome_high"] {
            if !ft.has(c) {
                return Err(Error::Flag {
                    flag: "--frontier",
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
        frontier_points = pts.len();
        let span = (grid.ys.last().copied().unwrap_or(0.0)
            - grid.ys.first().copied().unwrap_or(0.0))
            / 1e3;
        frontier = link_curves(&pts, (span * 0.1).max(1e-9));
    }
    let title = format!("First event: {}, {nlabel}", t.parameter_set());
    Ok((
        ChartData::Events(EventsChart {
            grid,
            counts,
            frontier,
            frontier_points,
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

fn convergence_chart(t: &Table, a: &PlotArgs) -> Result<(ChartData, String)> {
    if a.modes.is_some() {
        return Err(Error::Flag {
            flag: "--modes",
            value: a.modes.unwrap_or(0).to_string(),
            rule: "a convergence plot shows every N; --modes is for --kind stability or events"
                .into(),
        });
    }
    let all = t.distinct_modes()?;
    if all.len() < 2 {
        return Err(Error::Flag {
            flag: "--kind",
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
    let re = t.f64s("rightmost_re")?;
    let err = t.f64s("rightmost_error")?;
    let rows: Vec<_> = (0..om.len())
        .map(|i| (w0[i], om[i], modes[i], re[i], err[i]))
        .collect();
    let (series, quantity) = convergence_series(&rows);
    if series.is_empty() {
        return Err(Error::Parquet {
            path: t.path.clone(),
            message: "no (W0, Omega0) point has a positive rightmost_error or a change of rightmost_re at two N or more: nothing to draw on log axes".into(),
        });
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
    let list = all
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let title = format!("Convergence in N: {}, N = {list}", t.parameter_set());
    Ok((
        ChartData::Convergence(ConvergenceChart { series, quantity }),
        title,
    ))
}

// ---------------------------------------------------------------------------------
// Drawing

type DrawResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A legend entry of the side panel.
enum Legend {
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

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size as f64).into_font()).color(&BLACK)
}

fn register_font_once() -> DrawResult {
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
fn draw_legend<DB: DrawingBackend>(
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
fn layout<DB: DrawingBackend>(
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
    let (main, side) = body.split_horizontally(w.saturating_sub(side_w));
    Ok((main, side))
}

fn kn_label(v: &f64) -> String {
    short(*v)
}

/// Draws a map's axes on `main` over cell edges (rad/s, kN) and returns the chart.
fn map_axes<'a, DB: DrawingBackend>(
    main: &'a DrawingArea<DB, Shift>,
    xe: &[f64],
    ye: &[f64],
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
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("Omega0, top-drive speed (rad/s)")
        .y_desc("W0, weight on bit (kN)")
        .x_label_formatter(&kn_label)
        .y_label_formatter(&kn_label)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .draw()?;
    Ok(chart)
}

/// The plot area's pixel rows relative to the side panel: (top, bottom).
fn plot_rows<DB: DrawingBackend, CT: CoordTranslate>(
    plot: &DrawingArea<DB, CT>,
    side: &DrawingArea<DB, Shift>,
) -> (i32, i32) {
    let (_, yr) = plot.get_pixel_range();
    let base = side.get_base_pixel().1;
    (yr.start - base, yr.end - base)
}

/// Cell edges of a map: Omega0 (rad/s) on x, W0 in kN on y.
fn map_edges(xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let ye = cell_edges(ys).iter().map(|y| y / 1e3).collect();
    (cell_edges(xs), ye)
}

/// Fills the map's cells (`xe`, `ye`: their edges) with `colour(ix, iy)`; `None`
/// leaves a cell empty.
fn draw_cells<DB: DrawingBackend>(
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

fn draw_stability<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &StabilityChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let g = &c.grid;
    let (xe, ye) = map_edges(&g.xs, &g.ys);
    let mut chart = map_axes(&main, &xe, &ye)?;
    let grey = RGBColor(170, 170, 170);
    draw_cells(&mut chart, &xe, &ye, |ix, iy| {
        Some(g.at(ix, iy).map_or(grey, |&v| c.scale.colour(v)))
    })?;
    let (xr, yr) = (xe[0]..=xe[xe.len() - 1], ye[0]..=ye[ye.len() - 1]);
    let inside = |p: &(f64, f64)| xr.contains(&p.0) && yr.contains(&p.1);
    let mut legend = Vec::new();
    match &c.boundary {
        Some(b) => {
            for (_, pts) in &b.curves {
                // Break the curve where it leaves the map.
                for run in pts.split(|p| !inside(p)).filter(|r| !r.is_empty()) {
                    if run.len() == 1 {
                        chart.draw_series(std::iter::once(Circle::new(
                            run[0],
                            2,
                            BLACK.filled(),
                        )))?;
                    } else {
                        chart.draw_series(LineSeries::new(
                            run.iter().copied(),
                            BLACK.stroke_width(2),
                        ))?;
                    }
                }
            }
            let dh: Vec<(f64, f64)> = b.double_hopf.iter().copied().filter(inside).collect();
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
            legend.push(Legend::Line(BLACK, 2, format!("boundary, det Δ (N = {n})")));
            if !b.double_hopf.is_empty() {
                legend.push(Legend::Triangle(
                    RGBColor(255, 221, 0),
                    "double Hopf".into(),
                ));
            }
        }
        None => {
            let kn = |p: (f64, f64)| (p.0, p.1 / 1e3);
            chart.draw_series(
                c.contour
                    .iter()
                    .map(|s| PathElement::new(vec![kn(s[0]), kn(s[1])], BLACK.stroke_width(2))),
            )?;
            legend.push(Legend::Line(BLACK, 2, "zero contour (grid)".into()));
        }
    }
    if c.missing > 0 {
        legend.push(Legend::Swatch(grey, format!("no verdict ({})", c.missing)));
    }
    // The colour bar, aligned with the plot area.
    let (top, bottom) = plot_rows(chart.plotting_area(), &side);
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
    for v in c.scale.ticks() {
        let t = c.scale.normalise(v);
        let py = top + ((1.0 - t) / 2.0 * h as f64).round() as i32;
        side.draw(&PathElement::new(
            vec![(bx1, py), (bx1 + 4, py)],
            BLACK.stroke_width(1),
        ))?;
        let s = if v == 0.0 { "0".to_string() } else { short(v) };
        side.draw_text(&s, &label, (bx1 + 7, py))?;
    }
    let scale = match c.scale.scale {
        ColourScale::Symlog => "symlog",
        ColourScale::Linear => "linear",
    };
    let rot = TextStyle::from(
        (FAMILY, 13.0)
            .into_font()
            .transform(FontTransform::Rotate270),
    )
    .color(&BLACK)
    .pos(Pos::new(HPos::Center, VPos::Center));
    side.draw_text(
        &format!("spectral abscissa (1/s), {scale}"),
        &rot,
        (bx1 + 88, (top + bar_bottom) / 2),
    )?;
    let small = font(12).pos(Pos::new(HPos::Left, VPos::Center));
    side.draw_text("red: unstable", &small, (bx0, bar_bottom + 14))?;
    side.draw_text("blue: stable", &small, (bx0, bar_bottom + 30))?;
    draw_legend(&side, bx0, bar_bottom + 56, &legend)?;
    Ok(())
}

fn draw_events<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &EventsChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let g = &c.grid;
    let (xe, ye) = map_edges(&g.xs, &g.ys);
    let mut chart = map_axes(&main, &xe, &ye)?;
    draw_cells(&mut chart, &xe, &ye, |ix, iy| {
        g.at(ix, iy).map(|e| e.colour())
    })?;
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
        g.values.iter().flatten().count()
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
const LINES: [RGBColor; 10] = [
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
const LEGEND_MAX: usize = 14;

fn draw_convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &ConvergenceChart,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 230)?;
    let all = c.series.iter().flat_map(|s| s.1.iter());
    let (mut n0, mut n1, mut e0, mut e1) = (f64::INFINITY, 0.0_f64, f64::INFINITY, 0.0_f64);
    for &(n, e) in all {
        n0 = n0.min(n);
        n1 = n1.max(n);
        e0 = e0.min(e);
        e1 = e1.max(e);
    }
    // The N^-2 reference through the geometric mean of the values at the smallest N.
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
        .y_desc(c.quantity)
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

fn draw_lobes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    b: &Boundary,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (main, side) = layout(root, title, 190)?;
    let pts = b
        .curves
        .iter()
        .flat_map(|c| c.1.iter())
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
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x0 - px..x1 + px, y0 - py..y1 + py)?;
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
    let mut legend: Vec<Legend> = counts
        .iter()
        .map(|(d, n)| Legend::Line(direction_colour(d), 2, format!("{d} ({n})")))
        .collect();
    legend.push(Legend::Triangle(
        RGBColor(255, 221, 0),
        format!("double Hopf ({})", b.double_hopf.len()),
    ));
    legend.push(Legend::Note("direction: as W0 grows".into()));
    let (top, _) = plot_rows(chart.plotting_area(), &side);
    draw_legend(&side, 12, top + 8, &legend)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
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
        ChartData::Lobes(b) => draw_lobes(root, title, b),
    }?;
    root.present()?;
    Ok(())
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

/// Writes `bytes` to `target` atomically: `.<name>.tmp` beside it, synced, renamed.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = tmp_path(target);
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(&tmp, e));
    }
    std::fs::rename(&tmp, target).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(target, e)
    })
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
    fn ramp_is_centred_and_diverging() {
        assert_eq!(ramp(0.0), RGBColor(247, 247, 247));
        assert_eq!(ramp(-1.0), RGBColor(5, 48, 97));
        assert_eq!(ramp(1.0), RGBColor(103, 0, 31));
        for k in 1..=20 {
            let t = k as f64 / 20.0;
            let (b, r) = (ramp(-t), ramp(t));
            assert!(b.2 > b.0, "negative side is blue at {t}: {b:?}");
            assert!(r.0 > r.2, "positive side is red at {t}: {r:?}");
        }
        // Darker (further from white) as |t| grows, on both sides.
        let dark = |c: RGBColor| 3 * 255 - (c.0 as i32 + c.1 as i32 + c.2 as i32);
        for k in 1..20 {
            let (t0, t1) = (k as f64 / 20.0, (k + 1) as f64 / 20.0);
            assert!(dark(ramp(t1)) >= dark(ramp(t0)));
            assert!(dark(ramp(-t1)) >= dark(ramp(-t0)));
        }
        assert_eq!(ramp(5.0), ramp(1.0));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
    }

    #[test]
    fn diverging_scale_is_symmetric_about_zero() {
        for scale in [ColourScale::Linear, ColourScale::Symlog] {
            // Mostly positive data still gets a symmetric range.
            let d = Diverging::fit([-0.07, 0.01, 3.86, f64::NAN, 1.0], scale);
            assert_eq!(d.range, 3.86);
            assert_eq!(d.normalise(0.0), 0.0);
            assert_eq!(d.colour(0.0), ramp(0.0));
            assert!((d.normalise(3.86) - 1.0).abs() < 1e-12);
            assert!((d.normalise(-3.86) + 1.0).abs() < 1e-12);
            let mut last = -2.0;
            for k in -100..=100 {
                let v = 3.86 * k as f64 / 100.0;
                let t = d.normalise(v);
                assert!((t + d.normalise(-v)).abs() < 1e-12, "odd at {v}");
                assert!(t > last, "monotone at {v}");
                last = t;
                assert!((d.value_at(t) - v).abs() < 1e-9 * 3.86, "inverse at {v}");
            }
            let ticks = d.ticks();
            assert!(ticks.contains(&0.0) && ticks.contains(&3.86) && ticks.contains(&-3.86));
            for &v in &ticks {
                assert!(ticks.contains(&-v), "tick {v} mirrored");
            }
        }
        let s = Diverging::fit([-0.07, 3.86], ColourScale::Symlog);
        // The small stable margin stays visible: well away from the centre colour.
        assert!(s.normalise(-0.07) < -0.3);
        assert!(Diverging::fit([-0.07, 3.86], ColourScale::Linear).normalise(-0.07) > -0.05);
        assert_eq!(
            Diverging::fit([0.0, f64::NAN], ColourScale::Linear).range,
            1.0
        );
    }

    fn linear_field(xs: &[f64], ys: &[f64], line: impl Fn(f64) -> f64) -> GridMap<f64> {
        let pts: Vec<(f64, f64, Option<f64>)> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
            .map(|(x, y)| (x, y, Some(y - line(x))))
            .collect();
        GridMap::from_points(&pts).unwrap()
    }

    #[test]
    fn crossings_along_w0_are_linear_interpolation() {
        let xs: Vec<f64> = (0..9).map(|i| 1.0 + i as f64 * 4.0).collect();
        let ys: Vec<f64> = (0..12).map(|i| 10e3 + i as f64 * 8e3).collect();
        let line = |x: f64| 30e3 + 1.3e3 * x;
        let g = linear_field(&xs, &ys, line);
        let c = zero_crossings_w0(&g);
        // Every Omega0 whose line lies strictly inside the W0 range has one crossing.
        let expect = xs
            .iter()
            .filter(|&&x| line(x) > ys[0] && line(x) < ys[ys.len() - 1])
            .count();
        assert_eq!(c.len(), expect);
        for (x, w) in c {
            assert!((w - line(x)).abs() < 1e-6, "at {x}: {w} vs {}", line(x));
        }
        // Two sign changes in one column (a lobe): both found, in W0 order.
        let g = GridMap::from_points(&[
            (1.0, 0.0, Some(-1.0)),
            (1.0, 1.0, Some(1.0)),
            (1.0, 2.0, Some(3.0)),
            (1.0, 3.0, Some(-1.0)),
            (1.0, 4.0, None),
        ])
        .unwrap();
        assert_eq!(zero_crossings_w0(&g), vec![(1.0, 0.5), (1.0, 2.75)]);
        // A missing value breaks the pair; zero counts as the stable side.
        let g = GridMap::from_points(&[
            (1.0, 0.0, Some(0.0)),
            (1.0, 1.0, Some(2.0)),
            (1.0, 2.0, None),
            (1.0, 3.0, Some(-1.0)),
        ])
        .unwrap();
        assert_eq!(zero_crossings_w0(&g), vec![(1.0, 0.0)]);
    }

    #[test]
    fn marching_squares_contour_lies_on_the_zero_line() {
        let xs: Vec<f64> = (0..15).map(|i| i as f64 * 2.5).collect();
        let ys: Vec<f64> = (0..20).map(|i| 10e3 + i as f64 * 5e3).collect();
        let line = |x: f64| 80e3 - 1.5e3 * x;
        let g = linear_field(&xs, &ys, line);
        let segs = zero_contour(&g);
        assert!(segs.len() >= xs.len() - 1);
        for s in &segs {
            for p in s {
                assert!((p.1 - line(p.0)).abs() < 1e-6, "{p:?}");
            }
            assert!(s[0] != s[1]);
        }
        // The contour spans the whole Omega0 range.
        let xmin = segs
            .iter()
            .flat_map(|s| s.iter())
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min);
        let xmax = segs
            .iter()
            .flat_map(|s| s.iter())
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((xmin, xmax), (xs[0], xs[xs.len() - 1]));
        // No sign change, no contour.
        let flat = linear_field(&xs, &ys, |_| 0.0);
        assert!(zero_contour(&flat).is_empty());
    }

    #[test]
    fn saddle_cells_give_two_segments() {
        let g = GridMap::from_points(&[
            (0.0, 0.0, Some(1.0)),
            (1.0, 0.0, Some(-1.0)),
            (1.0, 1.0, Some(1.0)),
            (0.0, 1.0, Some(-1.0)),
        ])
        .unwrap();
        let s = zero_contour(&g);
        assert_eq!(s.len(), 2);
    }

    #[test]
    fn grid_rejects_duplicate_points_and_edges_bracket_centres() {
        let e = GridMap::from_points(&[(1.0, 2.0, Some(0.0)), (1.0, 2.0, Some(1.0))]).unwrap_err();
        assert!(e.contains("two rows at omega0 = 1"), "{e}");
        assert_eq!(cell_edges(&[1.0, 2.0, 4.0]), vec![0.5, 1.5, 3.0, 5.0]);
        assert_eq!(cell_edges(&[10.0]), vec![9.95, 10.05]);
        assert!(cell_edges(&[]).is_empty());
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
        assert_eq!(detect_kind(&["t", "x"], 0), None);
    }

    #[test]
    fn curves_link_neighbours_and_break_on_jumps() {
        let mut pts = Vec::new();
        for i in 0..10 {
            let x = i as f64;
            pts.push((x, 50.0 - x, "d"));
            pts.push((x, 20.0 + 0.5 * x, "d"));
            if i >= 5 {
                pts.push((x, 90.0, "s"));
            }
        }
        let c = link_curves(&pts, 3.0);
        assert_eq!(c.len(), 3, "{c:?}");
        assert_eq!(c[0].1.len(), 10);
        assert!(
            c[0].1.iter().all(|p| p.1 == 50.0 - p.0)
                || c[0].1.iter().all(|p| p.1 == 20.0 + 0.5 * p.0)
        );
        assert_eq!(
            c.iter()
                .filter(|c| c.0 == "s")
                .map(|c| c.1.len())
                .sum::<usize>(),
            5
        );
        // A jump larger than max_jump starts a new curve.
        let c = link_curves(&[(0.0, 1.0, 0), (1.0, 1.5, 0), (2.0, 9.0, 0)], 1.0);
        assert_eq!(c.len(), 2);
        // Different keys never join.
        assert_eq!(link_curves(&[(0.0, 1.0, 0), (1.0, 1.0, 1)], 1.0).len(), 2);
    }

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

    #[test]
    fn simulation_settings_are_compared() {
        let a = "[simulation]\nhorizon = 100.0\nrtol = 1e-8\n";
        let b = "[simulation]\nhorizon = 20.0\nrtol = 1e-8\n[frontier]\ntolerance = 50.0\n";
        assert_eq!(simulation_differences(a, b), vec!["horizon 100 vs 20"]);
        assert!(simulation_differences(a, a).is_empty());
        assert!(simulation_differences(a, "name = \"x\"").is_empty());
        let c = "[simulation]\nhorizon = 100.0\n";
        assert_eq!(simulation_differences(a, c), vec!["rtol 1e-8 vs -"]);
    }

    #[test]
    fn atomic_write_leaves_only_the_finished_file() {
        let dir = std::env::temp_dir().join(format!("drillsweep-plot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let target = dir.join("sub/chart.svg");
        write_atomic(&target, b"<svg/>").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"<svg/>");
        assert!(!tmp_path(&target).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
