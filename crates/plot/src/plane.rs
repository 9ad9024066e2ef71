//! Which plane of a sweep a map shows: the x and y axes (`--x`, `--y`; Omega0 and W0
//! by default), the values of every other swept axis (`--where NAME=VALUE`), and the
//! rows on that plane. A plane where only one axis varies is a 1-D sweep, drawn as a
//! line chart.

use super::*;
use drillsweep_model::Params;

/// How a parameter is shown on an axis: its label and the SI value of the unit shown
/// (W0 in kN: 1000).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisInfo {
    /// The column (a parameter name).
    pub column: String,
    /// The axis title, with the unit shown.
    pub label: String,
    /// Shown value = SI value / per_unit.
    pub per_unit: f64,
}

impl AxisInfo {
    /// The axis of parameter `name`.
    pub fn of(name: &str) -> AxisInfo {
        let (label, scale) = match name {
            "omega0" => ("Omega0, top-drive speed (rad/s)".to_string(), 1.0),
            "w0" => ("W0, weight on bit (kN)".to_string(), 1e3),
            n => {
                let row = drillsweep_sweep::params::table()
                    .into_iter()
                    .find(|r| r.name == n);
                match row {
                    Some(r) if r.unit == "-" => (format!("{n}, {}", r.description), 1.0),
                    Some(r) => (format!("{n}, {} ({})", r.description, r.unit), 1.0),
                    None => (n.to_string(), 1.0),
                }
            }
        };
        AxisInfo {
            column: name.to_string(),
            label,
            per_unit: scale,
        }
    }

    /// `v` (SI) in the unit shown.
    pub fn shown(&self, v: f64) -> f64 {
        if self.per_unit == 1.0 {
            v
        } else {
            v / self.per_unit
        }
    }

    /// The short label used when the chart is narrow: `Omega0 (rad/s)`.
    pub fn short_label(&self) -> String {
        match self.label.split_once(", ") {
            Some((name, rest)) => match rest.rfind(" (") {
                Some(i) => format!("{name}{}", &rest[i..]),
                None => name.to_string(),
            },
            None => self.label.clone(),
        }
    }
}

/// The plane chosen: its axes, the rows on it, and what is fixed.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// The x axis.
    pub x: AxisInfo,
    /// The y axis; `None` for a 1-D sweep along x.
    pub y: Option<AxisInfo>,
    /// The rows on the plane (indices into the file).
    pub rows: Vec<usize>,
    /// The other swept axes' values, `name = value`, for the title.
    pub fixed: Vec<String>,
}

impl Plane {
    /// Whether this is the (Omega0, W0) plane that lobes and frontier files overlay.
    pub fn is_default(&self) -> bool {
        self.x.column == "omega0" && self.y.as_ref().is_some_and(|y| y.column == "w0")
    }
}

fn distinct(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut d: Vec<f64> = v.collect();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
}

fn list(v: &[f64]) -> String {
    const MAX: usize = 12;
    let mut s: Vec<String> = v.iter().take(MAX).map(|x| format!("{x}")).collect();
    if v.len() > MAX {
        s.push(format!("... ({} values)", v.len()));
    }
    s.join(", ")
}

fn option_err(option: PlotOption, value: impl ToString, rule: impl Into<String>) -> Error {
    Error::Option {
        option,
        value: value.to_string(),
        rule: rule.into(),
    }
}

/// A `--where` value: `NAME=VALUE`.
pub fn parse_where(s: &str) -> Result<(String, f64)> {
    let bad = |r: &str| option_err(PlotOption::Where, s, r);
    let (n, v) = s
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=VALUE, e.g. kappa=0.03"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| bad("VALUE must be a number (SI units)"))?;
    Ok((n.trim().to_string(), v))
}

/// The plane of `t`'s rows in `rows` (those of the N mapped) that `a` asks for.
pub(super) fn pick_plane(t: &Table, a: &PlotOptions, rows: Vec<usize>) -> Result<Plane> {
    let params: Vec<&str> = Params::NAMES.iter().copied().filter(|n| t.has(n)).collect();
    let mut cols: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for p in &params {
        cols.insert(p, t.f64s_required(p)?);
    }
    for (opt, name) in [(PlotOption::X, &a.x), (PlotOption::Y, &a.y)] {
        if let Some(n) = name.as_deref().filter(|n| !params.contains(n)) {
            return Err(option_err(
                opt,
                n,
                format!(
                    "not a parameter column of the file (it has {})",
                    params.join(", ")
                ),
            ));
        }
    }
    // A default axis is never one that --where fixes: `--x kappa --where w0=40000`
    // is a line along kappa.
    let fixed_name = |n: &str| a.fixed.iter().any(|(f, _)| f == n);
    let x = a.x.clone().unwrap_or_else(|| {
        let free = |n: &&str| !fixed_name(n) && a.y.as_deref() != Some(*n);
        ["omega0", "w0"]
            .into_iter()
            .chain(params.iter().copied())
            .find(free)
            .unwrap_or("omega0")
            .into()
    });
    let y = match &a.y {
        Some(y) => Some(y.clone()),
        None => Some("w0".to_string()).filter(|y| !fixed_name(y) && *y != x),
    };
    if y.as_deref() == Some(x.as_str()) {
        return Err(option_err(
            PlotOption::Y,
            &x,
            "is the x axis too: pick another",
        ));
    }
    let (rows, fixed) = fix_where(a, &cols, &params, (&x, y.as_deref()), rows)?;
    one_value_off_axes(a, &cols, &params, (&x, y.as_deref()), &rows)?;
    let varies = |n: &str| {
        cols.get(n)
            .is_some_and(|c| distinct(rows.iter().map(|&i| c[i])).len() > 1)
    };
    let (x, y) = match (y, varies(&x)) {
        (None, _) => (x, None),
        (Some(y), vx) => match (vx, varies(&y)) {
            // A 1-D sweep: the line along the axis that varies (x unless only y does
            // and no --x asked for the other).
            (false, true) if a.x.is_none() => (y, None),
            (true, false) | (false, true) => (x, None),
            _ => (x, Some(y)),
        },
    };
    for n in std::iter::once(&x).chain(y.as_ref()) {
        if !cols.contains_key(n.as_str()) {
            return Err(option_err(
                PlotOption::Input,
                t.path.display(),
                format!("has no column `{n}`"),
            ));
        }
    }
    Ok(Plane {
        x: AxisInfo::of(&x),
        y: y.as_deref().map(AxisInfo::of),
        rows,
        fixed,
    })
}

/// The rows on the plane that `--where` fixes, and a label per fixed value.
fn fix_where(
    a: &PlotOptions,
    cols: &BTreeMap<&str, Vec<f64>>,
    params: &[&str],
    (x, y): (&str, Option<&str>),
    rows: Vec<usize>,
) -> Result<(Vec<usize>, Vec<String>)> {
    let mut rows = rows;
    let mut fixed = Vec::new();
    for (name, value) in &a.fixed {
        let Some(c) = cols.get(name.as_str()) else {
            return Err(option_err(
                PlotOption::Where,
                format!("{name}={value}"),
                format!(
                    "not a parameter column of the file (it has {})",
                    params.join(", ")
                ),
            ));
        };
        if *name == *x || y == Some(name.as_str()) {
            return Err(option_err(
                PlotOption::Where,
                format!("{name}={value}"),
                format!("`{name}` is an axis of the chart (--x or --y)"),
            ));
        }
        let values = distinct(rows.iter().map(|&i| c[i]));
        let close = |v: f64| (v - value).abs() <= 1e-9 * v.abs().max(value.abs());
        let Some(&hit) = values.iter().find(|&&v| close(v)) else {
            return Err(option_err(
                PlotOption::Where,
                format!("{name}={value}"),
                format!("the file has {name} = {} only", list(&values)),
            ));
        };
        rows.retain(|&i| c[i] == hit);
        fixed.push(format!("{name} = {}", short(hit)));
    }
    Ok((rows, fixed))
}

/// Refuses a plane on which an axis other than the chart's and the fixed ones still
/// takes more than one value.
fn one_value_off_axes(
    a: &PlotOptions,
    cols: &BTreeMap<&str, Vec<f64>>,
    params: &[&str],
    (x, y): (&str, Option<&str>),
    rows: &[usize],
) -> Result<()> {
    // Every other axis must have one value on the plane.
    for p in params {
        if *p == x || Some(*p) == y || a.fixed.iter().any(|(n, _)| n == p) {
            continue;
        }
        let values = distinct(rows.iter().map(|&i| cols[p][i]));
        if values.len() > 1 {
            return Err(option_err(
                PlotOption::Where,
                "",
                format!(
                    "the file sweeps `{p}` besides the chart's axes ({}): fix it with --where {p}=VALUE (values: {})",
                    std::iter::once(x).chain(y).collect::<Vec<_>>().join(", "),
                    list(&values)
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_are_labelled_with_their_units() {
        assert_eq!(AxisInfo::of("w0").per_unit, 1e3);
        assert_eq!(AxisInfo::of("w0").label, "W0, weight on bit (kN)");
        assert_eq!(
            AxisInfo::of("kappa").label,
            "kappa, torsional damping ratio kappa"
        );
        assert_eq!(AxisInfo::of("ka").label, "ka, axial stiffness K_a (N/m)");
        assert_eq!(AxisInfo::of("omega0").short_label(), "Omega0 (rad/s)");
        assert_eq!(AxisInfo::of("kappa").short_label(), "kappa");
        assert_eq!(parse_where("kappa=0.03").unwrap(), ("kappa".into(), 0.03));
        assert!(parse_where("kappa").is_err() && parse_where("kappa=x").is_err());
    }
}
