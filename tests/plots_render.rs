//! Renders example figures with `tether_deploy::plots` and checks the files: PNG signature, the
//! requested pixel size (from the IHDR chunk), no temporary file left behind, and `NoData` (not a
//! panic, nothing written) for a figure without finite points. Logarithmic axes and point markers
//! are checked the same way, including zero and negative data on a log axis.
//!
//! Set `PLOTS_DEMO_DIR` to also copy the rendered PNGs there for a person to look at.

use std::f64::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};

use tether_deploy::app::plot::{
    format_number, render, render_grid, Dash, Figure, LegendPos, MarkerShape, PlotError, Series,
};

/// A fresh, empty directory for one test under Cargo's per-target temporary directory.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("plots_render")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    dir
}

/// Width and height from the IHDR chunk of a PNG file.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        bytes.len() > 24,
        "{} is too short for a PNG",
        path.display()
    );
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} lacks the PNG signature",
        path.display()
    );
    assert_eq!(
        &bytes[12..16],
        b"IHDR",
        "first chunk of {} is not IHDR",
        path.display()
    );
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// A fresh, empty directory under the system temporary directory, unique to this process and
/// test (for the logarithmic-axis tests).
fn unique_temp_dir(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!(
        "tether_deploy_plots_{name}_{}_{nanos}",
        std::process::id()
    ));
    let _ = fs::remove_dir_all(&dir);
    dir
}

/// Asserts that `dir` holds no temporary file (nothing hidden, nothing with "tmp" in its name).
fn assert_no_temp_files(dir: &Path) {
    for entry in fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with('.') && !name.contains(".tmp"),
            "temporary file {name} left in {}",
            dir.display()
        );
    }
}

fn demo_copy(path: &Path) {
    if let Ok(dir) = std::env::var("PLOTS_DEMO_DIR") {
        fs::create_dir_all(&dir).unwrap();
        fs::copy(path, Path::new(&dir).join(path.file_name().unwrap())).unwrap();
    }
}

/// Four series, one per dash style, with y values in the tens of thousands (negative too), so the
/// y tick labels are as wide as "-12000".
fn dash_figure() -> Figure {
    let t: Vec<f64> = (0..=600).map(|i| f64::from(i) * 0.05).collect();
    let curve = |a: f64, phase: f64| -> Vec<(f64, f64)> {
        t.iter()
            .map(|&t| (t, a * (0.4 * t + phase).sin() - 400.0 * t))
            .collect()
    };
    Figure::new("Dash styles", "time t, s", "along-track offset y, m")
        .series(Series::new("solid", curve(3000.0, 0.0)))
        .series(Series::new("dashed", curve(2500.0, 0.6)).dash(Dash::Dashed))
        .series(Series::new("dash-dot", curve(2000.0, 1.2)).dash(Dash::DashDot))
        .series(Series::new("dotted", curve(1500.0, 1.8)).dash(Dash::Dotted))
        .legend(LegendPos::LowerLeft)
}

/// A planar trajectory whose x extent is several times its y extent (an ellipse must stay an
/// ellipse of the right proportions), with start and end markers.
fn trajectory_figure() -> Figure {
    let pts: Vec<(f64, f64)> = (0..=2000)
        .map(|i| {
            let s = f64::from(i) / 2000.0 * 2.0 * PI * 1.75;
            let r = 1.0 - 0.25 * s / (2.0 * PI);
            (-6000.0 + 6000.0 * r * s.cos(), 1500.0 * r * s.sin())
        })
        .collect();
    let first = pts[0];
    let last = *pts.last().unwrap();
    Figure::new("Relative trajectory (equal aspect)", "x, m", "y, m")
        .series(Series::new("daughter spacecraft", pts).color(20, 60, 160))
        .series(
            Series::new(
                "reference circle r = 1000 m",
                (0..=360).map(|d| {
                    let a = f64::from(d).to_radians();
                    (-6000.0 + 1000.0 * a.cos(), 1000.0 * a.sin())
                }),
            )
            .dash(Dash::Dashed)
            .width(1),
        )
        .marker(first.0, first.1, "start")
        .marker(last.0, last.1, "end")
        .equal_aspect(true)
        .size(900, 700)
}

#[test]
fn four_dash_styles_render_at_default_size() {
    let dir = out_dir("dashes");
    let path = dir.join("dash_styles.png");
    let fig = dash_figure();
    assert_eq!(fig.size, (1000, 750));
    render(&fig, &path).unwrap();
    assert_eq!(png_size(&path), (1000, 750));
    // Rendering again replaces the file atomically.
    render(&fig, &path).unwrap();
    assert_eq!(png_size(&path), (1000, 750));
    assert_no_temp_files(&dir);
    demo_copy(&path);
}

#[test]
fn equal_aspect_trajectory_renders_at_requested_size() {
    let dir = out_dir("trajectory");
    // The parent directory does not exist yet: render creates it.
    let path = dir.join("nested").join("trajectory.png");
    render(&trajectory_figure(), &path).unwrap();
    assert_eq!(png_size(&path), (900, 700));
    assert_no_temp_files(path.parent().unwrap());
    demo_copy(&path);
}

#[test]
fn two_panel_grid_renders_at_requested_size() {
    let dir = out_dir("grid");
    let path = dir.join("grid_ab.png");
    let a = dash_figure();
    let mut a = a.legend(LegendPos::UpperRight);
    a.title = "(a) dash styles".into();
    let mut b = trajectory_figure();
    b.title =
        "(b) trajectory of the daughter spacecraft relative to the centre of mass, equal aspect"
            .into();
    render_grid(&[a, b], 2, &path, (1800, 700)).unwrap();
    assert_eq!(png_size(&path), (1800, 700));
    assert_no_temp_files(&dir);
    demo_copy(&path);
}

#[test]
fn explicit_ranges_clip_and_render() {
    let dir = out_dir("ranges");
    let path = dir.join("zoom.png");
    let pts: Vec<(f64, f64)> = (0..=1000)
        .map(|i| {
            let x = f64::from(i) * 0.01;
            (x, (3.0 * x).sin() * 1.0e-4 + 1000.0)
        })
        .collect();
    let fig = Figure::new("Zoom with explicit x range", "x", "y")
        .series(Series::new("small wiggle on a large value", pts).dash(Dash::DashDot))
        .series(Series::new(
            "",
            [(0.0, f64::NAN), (1.0, 1000.0), (2.0, f64::INFINITY)],
        ))
        .x_range(2.0, 6.0)
        .size(640, 480)
        .legend(LegendPos::UpperLeft);
    render(&fig, &path).unwrap();
    assert_eq!(png_size(&path), (640, 480));
    assert_no_temp_files(&dir);
    demo_copy(&path);
}

#[test]
fn nan_only_figure_is_no_data_and_writes_nothing() {
    let dir = out_dir("nodata");
    let path = dir.join("nan.png");
    let fig = Figure::new("only NaN", "x", "y").series(Series::new(
        "nan",
        [(f64::NAN, 1.0), (2.0, f64::NAN), (f64::INFINITY, 0.0)],
    ));
    match render(&fig, &path) {
        Err(PlotError::NoData { title }) => assert_eq!(title, "only NaN"),
        other => panic!("expected NoData, got {other:?}"),
    }
    assert!(
        !dir.exists(),
        "render created {} for a figure without data",
        dir.display()
    );

    let good = dash_figure();
    match render_grid(&[good, fig], 2, &path, (1200, 500)) {
        Err(PlotError::NoData { title }) => assert_eq!(title, "only NaN"),
        other => panic!("expected NoData, got {other:?}"),
    }
    assert!(
        !dir.exists(),
        "render_grid created {} for a figure without data",
        dir.display()
    );
}

#[test]
fn write_failure_is_io_error_and_leaves_no_temp_file() {
    let dir = out_dir("ioerr");
    fs::create_dir_all(&dir).unwrap();
    let blocker = dir.join("not_a_dir");
    fs::write(&blocker, b"x").unwrap();
    let err = render(&dash_figure(), &blocker.join("fig.png")).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "got {err:?}");
    // The target is an existing directory: the rename fails after rendering.
    let target = dir.join("occupied.png");
    fs::create_dir_all(target.join("child")).unwrap();
    let err = render(&dash_figure(), &target).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "got {err:?}");
    assert_no_temp_files(&dir);
}

#[test]
fn invalid_inputs_are_errors() {
    let dir = out_dir("invalid");
    let fig = dash_figure().size(0, 100);
    assert!(matches!(
        render(&fig, &dir.join("a.png")),
        Err(PlotError::InvalidInput(_))
    ));
    let fig = dash_figure().x_range(f64::NAN, 1.0);
    assert!(matches!(
        render(&fig, &dir.join("b.png")),
        Err(PlotError::InvalidInput(_))
    ));
    assert!(matches!(
        render_grid(&[], 1, &dir.join("c.png"), (100, 100)),
        Err(PlotError::InvalidInput(_))
    ));
    assert!(matches!(
        render_grid(&[dash_figure()], 0, &dir.join("d.png"), (100, 100)),
        Err(PlotError::InvalidInput(_))
    ));
    assert!(!dir.exists());
}

#[test]
fn compact_number_format() {
    assert_eq!(format_number(-12000.0, 4), "-12000");
    assert_eq!(format_number(0.30000000000000004, 4), "0.3");
    assert_eq!(format_number(PI, 4), "3.142");
    assert_eq!(format_number(1.23456, 3), "1.23");
    assert_eq!(format_number(0.0, 4), "0");
    assert_eq!(format_number(-0.0, 4), "0");
    assert_eq!(format_number(150000.0, 4), "1.5e5");
    assert_eq!(format_number(1234567.0, 4), "1.235e6");
    assert_eq!(format_number(2.0e-6, 4), "2e-6");
    assert_eq!(format_number(0.00125, 4), "0.00125");
    assert_eq!(format_number(99999.7, 4), "1e5");
    assert_eq!(format_number(1000.2, 6), "1000.2");
    assert_eq!(format_number(f64::NAN, 4), "NaN");
}

#[test]
fn tiny_images_do_not_panic() {
    let dir = out_dir("tiny");
    for (w, h) in [(1, 1), (40, 30), (160, 120)] {
        let path = dir.join(format!("tiny_{w}x{h}.png"));
        let fig = trajectory_figure().size(w, h);
        // Too small to be useful, but it must be an image or an error, never a panic.
        if render(&fig, &path).is_ok() {
            assert_eq!(png_size(&path), (w, h));
        }
    }
    assert_no_temp_files(&dir);
}

#[test]
fn dense_series_renders() {
    let dir = out_dir("dense");
    let path = dir.join("dense.png");
    let n = 300_000;
    let pts = (0..n).map(|i| {
        let t = f64::from(i) / f64::from(n) * 40.0 * PI;
        (t.cos() * (1.0 + t), t.sin() * (1.0 + t))
    });
    let fig = Figure::new("300000-point spiral", "x", "y")
        .series(Series::new("spiral", pts).dash(Dash::DashDot).width(1))
        .equal_aspect(true);
    let t0 = std::time::Instant::now();
    render(&fig, &path).unwrap();
    eprintln!("dense render: {:?}", t0.elapsed());
    assert_eq!(png_size(&path), (1000, 750));
    demo_copy(&path);
}

/// A log-log figure over six decades (twelve on y) with four series: every marker shape, three
/// line styles and one marker-only series.
fn log_log_figure() -> Figure {
    let f: Vec<f64> = (0..=24)
        .map(|i| 10f64.powf(-2.0 + f64::from(i) * 0.25))
        .collect();
    Figure::new(
        "Power spectral density of the tether tension",
        "frequency f, Hz",
        "PSD, N\u{b2}/Hz",
    )
    .series(Series::new("3/f", f.iter().map(|&f| (f, 3.0 / f))).markers(MarkerShape::Circle))
    .series(
        Series::new("0.5/f\u{b2}", f.iter().map(|&f| (f, 0.5 / (f * f))))
            .dash(Dash::Dashed)
            .markers(MarkerShape::Square),
    )
    .series(
        Series::new("measured", f.iter().map(|&f| (f, 20.0 * f.sqrt())))
            .markers(MarkerShape::Triangle)
            .no_line(),
    )
    .series(
        Series::new("model", f.iter().map(|&f| (f, 26.0 * f.sqrt())))
            .dash(Dash::DashDot)
            .markers(MarkerShape::Cross)
            .width(1),
    )
    .log_x(true)
    .log_y(true)
    .legend(LegendPos::LowerLeft)
}

#[test]
fn log_log_figure_with_markers_renders() {
    let fig = log_log_figure();
    assert!(fig.log_x && fig.log_y);
    assert_eq!(fig.series[0].marker, Some(MarkerShape::Circle));
    assert!(fig.series[0].line);
    assert!(!fig.series[2].line);
    let dir = unique_temp_dir("loglog");
    let path = dir.join("plots_log_example.png");
    render(&fig, &path).unwrap();
    assert!(fs::metadata(&path).unwrap().len() > 0);
    assert_eq!(png_size(&path), (1000, 750));
    assert_no_temp_files(&dir);
    demo_copy(&path);

    // Log axes and markers in grid panels and at other sizes, including explicit ranges in data
    // units and spans of less than a decade.
    let narrow = Figure::new("narrow", "x", "y")
        .series(Series::new("a", [(2.0, 3.0), (3.0, 3.5), (7.0, 4.0)]).markers(MarkerShape::Cross))
        .log_x(true)
        .log_y(true);
    let ranged = log_log_figure().x_range(0.1, 10.0).y_range(1e-3, 1e3);
    let semi = Figure::new("semi-log", "t, s", "error")
        .series(Series::new(
            "e",
            (0..50).map(|i| (f64::from(i), (-0.3 * f64::from(i)).exp())),
        ))
        .log_y(true);
    // One point (a degenerate range), sixty decades, and a span of under two decades.
    let single = Figure::new("one point", "x", "y")
        .series(Series::new("p", [(300.0, 0.02)]).markers(MarkerShape::Triangle))
        .log_x(true)
        .log_y(true);
    let wide = Figure::new("sixty decades", "x", "y")
        .series(Series::new(
            "w",
            (-30..=30).map(|k| (10f64.powi(k), f64::from(k * k) + 1.0)),
        ))
        .log_x(true);
    let short = Figure::new("under two decades", "x", "y")
        .series(
            Series::new(
                "s",
                (0..20).map(|i| (0.15 + 0.45 * f64::from(i), 0.2 + f64::from(i))),
            )
            .markers(MarkerShape::Circle)
            .width(3),
        )
        .log_x(true)
        .log_y(true);
    let grid = dir.join("plots_log_grid.png");
    render_grid(
        &[narrow, ranged, semi, log_log_figure(), single, wide, short],
        2,
        &grid,
        (1400, 1800),
    )
    .unwrap();
    assert_eq!(png_size(&grid), (1400, 1800));
    for (w, h) in [(1, 1), (60, 40), (300, 200)] {
        let path = dir.join(format!("log_{w}x{h}.png"));
        if render(&log_log_figure().size(w, h), &path).is_ok() {
            assert_eq!(png_size(&path), (w, h));
        }
    }
    assert_no_temp_files(&dir);
    demo_copy(&grid);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn log_axis_skips_zero_and_negative_points() {
    let dir = unique_temp_dir("lognonpos");
    let path = dir.join("plots_log_nonpositive.png");
    let pts = [
        (0.0, 1.0),
        (1.0, 2.0),
        (2.0, -3.0),
        (3.0, 0.0),
        (4.0, 5.0),
        (-1.0, 7.0),
        (10.0, 50.0),
        (f64::NAN, 1.0),
        (100.0, 1e3),
    ];
    let fig = Figure::new("zeros and negatives on log axes", "x", "y")
        .series(Series::new("with gaps", pts).markers(MarkerShape::Square))
        .series(Series::new(
            "non-positive only",
            [(-5.0, -5.0), (-1.0, 0.0)],
        ))
        .marker(0.0, 10.0, "not shown")
        .marker(10.0, 10.0, "shown")
        .log_x(true)
        .log_y(true);
    render(&fig, &path).unwrap();
    assert!(fs::metadata(&path).unwrap().len() > 0);
    assert_eq!(png_size(&path), (1000, 750));
    demo_copy(&path);
    // One log axis only: negative y values stay on the linear axis.
    let semi = fig.clone().log_y(false);
    render(&semi, &path).unwrap();
    assert_eq!(png_size(&path), (1000, 750));
    assert_no_temp_files(&dir);

    // An explicit range on a log axis must be positive.
    let bad = fig.x_range(0.0, 10.0);
    assert!(matches!(
        render(&bad, &dir.join("bad.png")),
        Err(PlotError::InvalidInput(_))
    ));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn log_axis_without_positive_data_is_no_data() {
    let dir = unique_temp_dir("lognodata");
    let path = dir.join("nodata.png");
    let fig = Figure::new("nothing positive", "x", "y")
        .series(
            Series::new("s", [(0.0, 1.0), (-1.0, 2.0), (-2.0, 3.0)]).markers(MarkerShape::Circle),
        )
        .marker(-1.0, 1.0, "negative")
        .log_x(true);
    match render(&fig, &path) {
        Err(PlotError::NoData { title }) => assert_eq!(title, "nothing positive"),
        other => panic!("expected NoData, got {other:?}"),
    }
    let fig_y = Figure::new("nothing positive in y", "x", "y")
        .series(Series::new("s", [(1.0, 0.0), (2.0, -2.0)]))
        .log_y(true)
        .y_range(1.0, 10.0);
    match render_grid(&[log_log_figure(), fig_y], 2, &path, (1200, 500)) {
        Err(PlotError::NoData { title }) => assert_eq!(title, "nothing positive in y"),
        other => panic!("expected NoData, got {other:?}"),
    }
    assert!(
        !dir.exists(),
        "render created {} for a figure without data",
        dir.display()
    );
}
