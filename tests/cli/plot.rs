//! `drillsweep plot` end-to-end: small stability, lobes,
//! simulation, frontier and convergence files made by the real binary, charted as SVG
//! and PNG; the files are checked for what a reader sees (title, axis labels, legend,
//! colours, size), and bad flags exit 2 with one line and no file.

use crate::common::*;
use std::path::Path;

const STABILITY: &str = r#"
name = "plot-stab"
[model]
xi = 0.02
[axes]
w0 = { from = 10e3, to = 100e3, steps = 10 }
omega0 = { from = 1.0, to = 40.0, steps = 12 }
modes = [8]
[stability]
tolerance = 1e-9
[output]
path = "stab.parquet"
"#;

const LOBES: &str = r#"
name = "plot-lobes"
[model]
xi = 0.02
[lobes]
omega0 = { from = 5.0, to = 38.0, steps = 12 }
w0 = { from = 10e3, to = 100e3 }
modes = 8
scan = 30
[output]
path = "lobes.parquet"
"#;

const EVENTS: &str = r#"
name = "plot-events"
[axes]
w0 = { from = 5e3, to = 100e3, steps = 6 }
omega0 = [2.0, 6.0, 12.0]
modes = [8]
[simulation]
horizon = 10.0
perturbation = { dv = 0.01 }
[frontier]
tolerance = 500.0
[output]
run = "events.parquet"
"#;

const CONVERGENCE: &str = r#"
name = "plot-conv"
[axes]
w0 = [20e3, 30e3]
omega0 = [4.0, 31.416]
modes = [4, 8, 16]
[stability]
tolerance = 1e-9
[output]
path = "conv.parquet"
"#;

pub(crate) fn make(d: &Path, file: &str, spec: &str, args: &[&str]) {
    std::fs::write(d.join(file), spec).unwrap();
    let mut a = args.to_vec();
    a.extend([file, "-q"]);
    let o = run_in(d, &a);
    assert!(o.status.success(), "{a:?}: {}", stderr(&o));
}

pub(crate) fn ok(d: &Path, args: &[&str]) -> String {
    let o = run_in(d, args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

pub(crate) fn svg(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        s.starts_with("<svg"),
        "{}: {}",
        path.display(),
        &s[..s.len().min(80)]
    );
    assert!(
        s.trim_end().ends_with("</svg>"),
        "{} is complete",
        path.display()
    );
    s
}

/// Width and height from the IHDR chunk, after checking the signature.
pub(crate) fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    // 8-bit RGB.
    assert_eq!((b[24], b[25]), (8, 2));
    assert_eq!(
        &b[b.len() - 8..b.len() - 4],
        b"IEND",
        "{} is complete",
        path.display()
    );
    (be(16), be(20))
}

/// The fill colours of the SVG's rectangles, as (r, g, b).
fn fills(s: &str) -> Vec<(u8, u8, u8)> {
    s.split("<rect")
        .skip(1)
        .filter_map(|r| {
            let r = &r[..r.find('>')?];
            let i = r.find("fill=\"#")? + 7;
            let h = &r[i..i + 6];
            let c = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).ok();
            Some((c(0)?, c(2)?, c(4)?))
        })
        .collect()
}

pub(crate) fn no_tmp_files(d: &Path) {
    for e in std::fs::read_dir(d).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.ends_with(".tmp"), "left a temporary file {n}");
    }
}

#[test]
fn plot_draws_every_kind_as_svg_and_png() {
    let d = scratch("plot");
    make(&d, "stab.toml", STABILITY, &["run"]);
    make(&d, "lobes.toml", LOBES, &["lobes"]);
    make(&d, "events.toml", EVENTS, &["run"]);
    make(
        &d,
        "events.toml",
        EVENTS,
        &["frontier", "-o", "frontier.parquet"],
    );
    make(&d, "conv.toml", CONVERGENCE, &["run"]);

    // Stability map, kind from the columns, default output FILE.svg, zero contour.
    let out = ok(&d, &["plot", "stab.parquet"]);
    assert!(
        out.contains("stability map (picked from the columns)"),
        "{out}"
    );
    let s = svg(&d.join("stab.svg"));
    for text in [
        "Stability map: plot-stab (xi = 0.02), N = 8",
        "Omega0, top-drive speed (rad/s)",
        "W0, weight on bit (kN)",
        "spectral abscissa (1/s), symlog",
        "zero contour (grid)",
    ] {
        assert!(s.contains(text), "stab.svg lacks {text:?}");
    }
    // Both stable (blue) and unstable (red) cells: this grid crosses the boundary.
    let f = fills(&s);
    assert!(
        f.iter().any(|c| c.2 as i32 > c.0 as i32 + 40),
        "a blue cell"
    );
    assert!(f.iter().any(|c| c.0 as i32 > c.2 as i32 + 40), "a red cell");
    assert!(
        f.len() >= 120,
        "one rectangle per cell at least: {}",
        f.len()
    );

    // With the refined boundary, as PNG at a requested size.
    let out = ok(
        &d,
        &[
            "plot",
            "stab.parquet",
            "-o",
            "stab.png",
            "--boundary",
            "lobes.parquet",
            "--width",
            "640",
            "--height",
            "480",
        ],
    );
    assert!(out.contains("stab.png: stability map"), "{out}");
    assert_eq!(png_size(&d.join("stab.png")), (640, 480));
    let with_boundary = ok(
        &d,
        &[
            "plot",
            "stab.parquet",
            "-o",
            "stab-b.svg",
            "--boundary",
            "lobes.parquet",
        ],
    );
    assert!(
        !with_boundary.contains("other base parameters"),
        "{with_boundary}"
    );
    let s = svg(&d.join("stab-b.svg"));
    // The exact diagram has no N: the boundary is bold, the other lobes thin, the
    // stabilising crossings dashed.
    assert!(s.contains("boundary, det Δ (exact)"));
    assert!(s.contains("dashed: stabilising"));
    assert!(!s.contains("zero contour"));
    // A linear colour scale on request.
    ok(
        &d,
        &["plot", "stab.parquet", "-o", "lin.svg", "--scale", "linear"],
    );
    assert!(svg(&d.join("lin.svg")).contains("spectral abscissa (1/s), linear"));

    // First-event map with the frontier.
    let out = ok(
        &d,
        &[
            "plot",
            "events.parquet",
            "-o",
            "events.svg",
            "--frontier",
            "frontier.parquet",
        ],
    );
    assert!(
        out.contains("first-event map (picked from the columns)"),
        "{out}"
    );
    let s = svg(&d.join("events.svg"));
    for text in [
        "First event: plot-events",
        "N = 8",
        "bounce_first (",
        "stick_first (",
        "frontier (",
        "W0, weight on bit (kN)",
    ] {
        assert!(s.contains(text), "events.svg lacks {text:?}");
    }
    // 5 kN is below F_f: the invalid_params row is in the legend, grey.
    assert!(
        s.contains("invalid_params (3)"),
        "three invalid points (one per Omega0)"
    );
    assert!(fills(&s).contains(&(170, 170, 170)));
    assert_eq!(
        png_size(&{
            ok(&d, &["plot", "events.parquet", "-o", "events.png"]);
            d.join("events.png")
        }),
        (900, 600)
    );

    // Lobes file alone.
    let out = ok(&d, &["plot", "lobes.parquet", "-o", "lobes.svg"]);
    assert!(
        out.contains("stability boundary chart (picked from the columns)"),
        "{out}"
    );
    let s = svg(&d.join("lobes.svg"));
    for text in [
        "Stability boundary W0*(Omega0): plot-lobes (xi = 0.02), N = 8",
        "destabilising (",
        "double Hopf (",
    ] {
        assert!(s.contains(text), "lobes.svg lacks {text:?}");
    }

    // Convergence: several N with stability.
    let out = ok(&d, &["plot", "conv.parquet", "-o", "conv.svg"]);
    assert!(
        out.contains("convergence plot (picked from the columns)"),
        "{out}"
    );
    let s = svg(&d.join("conv.svg"));
    for text in [
        "Convergence in N: plot-conv (default parameters), N = 4, 8, 16",
        "N, Galerkin modes (log scale)",
        "∝ N⁻² reference",
        "W0 20 kN, Ω0 4 rad/s",
    ] {
        assert!(s.contains(text), "conv.svg lacks {text:?}");
    }
    assert_eq!(
        png_size(&{
            ok(
                &d,
                &[
                    "plot",
                    "conv.parquet",
                    "-o",
                    "conv.png",
                    "--width",
                    "800",
                    "--height",
                    "500",
                ],
            );
            d.join("conv.png")
        }),
        (800, 500)
    );
    // One N of a several-N file as a stability map, said in the title and stdout.
    let out = ok(
        &d,
        &[
            "plot",
            "conv.parquet",
            "--kind",
            "stability",
            "--modes",
            "4",
            "-o",
            "n4.svg",
        ],
    );
    assert!(
        out.contains("--kind") && out.contains("mapped N = 4"),
        "{out}"
    );
    assert!(svg(&d.join("n4.svg")).contains("N = 4 (of 4, 8, 16)"));
    let out = ok(
        &d,
        &[
            "plot",
            "conv.parquet",
            "--kind",
            "stability",
            "-o",
            "n16.svg",
        ],
    );
    assert!(out.contains("mapped N = 16 (the largest"), "{out}");
    no_tmp_files(&d);
}

#[test]
fn plot_bad_input_is_one_line_exit_2_and_no_file() {
    let d = scratch("plot_bad");
    make(&d, "stab.toml", STABILITY, &["run"]);
    make(&d, "events.toml", EVENTS, &["run"]);
    make(
        &d,
        "events.toml",
        EVENTS,
        &["frontier", "-o", "frontier.parquet"],
    );
    // An existing chart is never replaced by a failed run.
    std::fs::write(d.join("keep.svg"), "old").unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["plot", "stab.parquet", "-o", "chart.pdf"],
            &["--output", "chart.pdf", ".svg or .png"],
        ),
        (
            &["plot", "stab.parquet", "-o", "chart"],
            &["--output", ".svg or .png"],
        ),
        (
            &["plot", "stab.parquet", "--kind", "pie", "-o", "keep.svg"],
            &["pie", "--kind"],
        ),
        (
            &["plot", "stab.parquet", "--kind", "events", "-o", "keep.svg"],
            &["--kind", "events", "outcome"],
        ),
        (
            &["plot", "stab.parquet", "--modes", "16", "-o", "keep.svg"],
            &["--modes", "16", "N = 8 only"],
        ),
        (
            &["plot", "stab.parquet", "--width", "10", "-o", "keep.svg"],
            &["--width", "10", "between"],
        ),
        (
            &[
                "plot",
                "stab.parquet",
                "--frontier",
                "frontier.parquet",
                "-o",
                "keep.svg",
            ],
            &["--frontier", "first-event map"],
        ),
        (
            &[
                "plot",
                "stab.parquet",
                "--boundary",
                "events.parquet",
                "-o",
                "keep.svg",
            ],
            &["--boundary", "events.parquet", "no column `kind`"],
        ),
        (
            &[
                "plot",
                "events.parquet",
                "--boundary",
                "stab.parquet",
                "-o",
                "keep.svg",
            ],
            &["--boundary", "stability map"],
        ),
        (
            &["plot", "frontier.parquet", "-o", "keep.svg"],
            &["frontier.parquet", "--frontier"],
        ),
        (
            &[
                "plot",
                "stab.parquet",
                "--kind",
                "convergence",
                "-o",
                "keep.svg",
            ],
            &[
                "--kind",
                "convergence",
                "needs several N, the file holds N = 8 only",
            ],
        ),
        (
            &[
                "plot",
                "events.parquet",
                "--kind",
                "lobes",
                "-o",
                "keep.svg",
            ],
            &["--kind", "lobes", "no column `kind`"],
        ),
        (
            &["plot", "stab.parquet", "-o", "stab.parquet"],
            &["--output"],
        ),
    ];
    for (args, needles) in cases {
        let o = run_in(&d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: one line: {e}");
        for n in *needles {
            assert!(e.contains(n), "{args:?}: {e} lacks {n:?}");
        }
        assert!(
            !e.contains("panicked") && !e.contains("internal error"),
            "{e}"
        );
    }
    assert_eq!(std::fs::read_to_string(d.join("keep.svg")).unwrap(), "old");
    assert!(!d.join("chart.pdf").exists() && !d.join("chart").exists());
    // The input is untouched by the attempt to overwrite it.
    ok(&d, &["plot", "stab.parquet", "-o", "fine.svg"]);
    // A missing input is bad input (exit 2) naming the file.
    let o = run_in(&d, &["plot", "nope.parquet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.parquet"), "{}", stderr(&o));
    // Not a Parquet file at all.
    std::fs::write(d.join("junk.parquet"), "not parquet").unwrap();
    let o = run_in(&d, &["plot", "junk.parquet"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
    assert!(!d.join("junk.svg").exists());
    no_tmp_files(&d);
}
