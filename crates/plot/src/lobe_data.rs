//! The boundary a chart draws on top: a `drillsweep lobes` file's points and exact
//! lobes (`--boundary`, or the lobes chart itself) and a `drillsweep frontier` file's
//! brackets (`--frontier`), read and grouped into curves.

use super::*;

/// Direction of a boundary point, for colours.
pub(super) fn direction_colour(d: &str) -> RGBColor {
    match d {
        "destabilising" => RGBColor(178, 24, 43),
        "stabilising" => RGBColor(33, 102, 172),
        _ => RGBColor(90, 90, 90),
    }
}

/// One continuous piece of a lobe of an exact lobes file, in increasing crossing
/// frequency: its points (rad/s, kN) and, per point, whether the crossing is
/// destabilising and whether it is on the stability boundary.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct LobeLine {
    pub(super) lobe: u32,
    pub(super) points: Vec<(f64, f64)>,
    pub(super) destabilising: Vec<bool>,
    pub(super) boundary: Vec<bool>,
}

/// A run of a lobe line in one style: (destabilising, on the boundary, points).
pub(super) type LobeRun = (bool, bool, Vec<(f64, f64)>);

impl LobeLine {
    /// Runs of consecutive segments with one style: (destabilising, on the boundary,
    /// points). A segment takes the style of its first point, and is on the boundary
    /// when both of its ends are.
    pub(super) fn runs(&self) -> Vec<LobeRun> {
        let mut out: Vec<LobeRun> = Vec::new();
        for i in 0..self.points.len().saturating_sub(1) {
            let style = (
                self.destabilising[i],
                self.boundary[i] && self.boundary[i + 1],
            );
            match out.last_mut() {
                Some(r) if (r.0, r.1) == style => r.2.push(self.points[i + 1]),
                _ => out.push((style.0, style.1, vec![self.points[i], self.points[i + 1]])),
            }
        }
        out
    }
}

/// A boundary read from a lobes file, in (rad/s, kN).
#[derive(Debug, Clone, Default)]
pub(super) struct Boundary {
    /// Curves of Hopf points (direction, points), linked between neighbouring Omega0
    /// values: files without a `lobe` column.
    pub(super) curves: Vec<(String, Vec<(f64, f64)>)>,
    /// The lobes of an exact lobes file (with `lobe`, `piece` and `on_boundary`).
    pub(super) lobes: Vec<LobeLine>,
    /// Double Hopf points.
    pub(super) double_hopf: Vec<(f64, f64)>,
    /// N of the file (0 when unknown).
    pub(super) modes: BTreeSet<u32>,
    pub(super) params: BTreeMap<String, f64>,
    pub(super) name: String,
}

pub(super) fn read_boundary(t: &Table, option: PlotOption) -> Result<Boundary> {
    for c in required(Kind::Lobes) {
        if !t.has(c) {
            return Err(Error::Option {
                option,
                value: t.path.display().to_string(),
                rule: format!("not a `drillsweep lobes` file: no column `{c}`"),
            });
        }
    }
    let om = t.f64s_required(columns::OMEGA0)?;
    let w0 = t.f64s_required(columns::W0)?;
    let kind = t.strs(columns::KIND)?;
    let dir = t.strs(columns::DIRECTION)?;
    if [
        columns::LOBE,
        columns::PIECE,
        columns::ON_BOUNDARY,
        columns::OMEGA,
    ]
    .iter()
    .all(|c| t.has(c))
    {
        return read_lobes(t, &om, &w0, &kind, &dir);
    }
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
        lobes: vec![],
        double_hopf: dh,
        modes: t.distinct_modes()?,
        params: t.params(),
        name: t.parameter_set(),
    })
}

/// The lobes of an exact lobes file: rows grouped by (lobe, piece), in increasing
/// `omega` (the curve's parameter).
fn read_lobes(
    t: &Table,
    om: &[f64],
    w0: &[f64],
    kind: &[Option<String>],
    dir: &[Option<String>],
) -> Result<Boundary> {
    let omega = t.f64s_required(columns::OMEGA)?;
    let lobe = t.u32s(columns::LOBE)?;
    let piece = t.u32s(columns::PIECE)?;
    let on = t.bools(columns::ON_BOUNDARY)?;
    let mut by: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    let mut dh = Vec::new();
    for i in 0..om.len() {
        if kind[i].as_deref() == Some("double_hopf") {
            dh.push((om[i], w0[i] / 1e3));
        } else if let (Some(l), Some(p)) = (lobe[i], piece[i]) {
            by.entry((l, p)).or_default().push(i);
        }
    }
    let lobes = by
        .into_iter()
        .map(|((l, _), mut rows)| {
            rows.sort_by(|&a, &b| omega[a].total_cmp(&omega[b]));
            LobeLine {
                lobe: l,
                points: rows.iter().map(|&i| (om[i], w0[i] / 1e3)).collect(),
                destabilising: rows
                    .iter()
                    .map(|&i| dir[i].as_deref() == Some("destabilising"))
                    .collect(),
                boundary: rows.iter().map(|&i| on[i] == Some(true)).collect(),
            }
        })
        .collect();
    Ok(Boundary {
        curves: vec![],
        lobes,
        double_hopf: dh,
        modes: t.distinct_modes()?,
        params: t.params(),
        name: t.parameter_set(),
    })
}

/// The `--boundary` lobes file drawn over a map of N = `n`, with a note for other base
/// parameters or another N than the map's; `None` without the option.
pub(super) fn boundary_overlay(
    t: &Table,
    a: &PlotOptions,
    n: u32,
    notes: &mut Vec<String>,
) -> Result<Option<Boundary>> {
    let Some(p) = &a.boundary else {
        return Ok(None);
    };
    let bt = Table::read(p)?;
    let b = read_boundary(&bt, PlotOption::Boundary)?;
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
    Ok(Some(b))
}

/// The frontier file `p` drawn over a first-event map of N = `n`: its points (the middle
/// of each W0 bracket, kN) linked into curves by outcome pair, and their number; a note
/// for the points of another N and for a simulation or base parameters unlike the map's.
pub(super) fn frontier_overlay(
    t: &Table,
    p: &Path,
    n: u32,
    grid: &GridMap<Event>,
    notes: &mut Vec<String>,
) -> Result<(Curves, usize)> {
    let ft = Table::read(p)?;
    for c in [
        columns::OMEGA0,
        columns::W0_LOW,
        columns::W0_HIGH,
        columns::OUTCOME_LOW,
        columns::OUTCOME_HIGH,
    ] {
        if !ft.has(c) {
            return Err(Error::Option {
                option: PlotOption::Frontier,
                value: p.display().to_string(),
                rule: format!("not a `drillsweep frontier` file: no column `{c}`"),
            });
        }
    }
    let fo = ft.f64s_required(columns::OMEGA0)?;
    let lo = ft.f64s_required(columns::W0_LOW)?;
    let hi = ft.f64s_required(columns::W0_HIGH)?;
    let ol = ft.strs(columns::OUTCOME_LOW)?;
    let oh = ft.strs(columns::OUTCOME_HIGH)?;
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
    let span =
        (grid.ys.last().copied().unwrap_or(0.0) - grid.ys.first().copied().unwrap_or(0.0)) / 1e3;
    Ok((link_curves(&pts, (span * 0.1).max(1e-9)), pts.len()))
}
