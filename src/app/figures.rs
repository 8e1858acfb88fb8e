//! The paper's figures, drawn from computed results (this module never calls a solver).

use crate::app::nominal::{body_positions, NominalResult};
use crate::app::plot::{contour_lines, format_number, join_polylines};
use crate::app::plot::{render, render_grid, Dash, Figure, LegendPos, PlotError, Series};
use crate::app::studies::Measure;
use crate::control::program::NominalProgram;
use crate::design::tuning::{Constraint, GridResult, Outcome as ProgramOutcome};
use std::path::Path;

fn trajectory(p: &NominalProgram<'_>, body: usize, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let t = p.t_start() + (p.t_end() - p.t_start()) * i as f64 / n as f64;
            let pt = p.at(t);
            let (b1, b2) = body_positions(p.model(), &pt.y);
            let b = if body == 1 { b1 } else { b2 };
            // abscissa: along-track (km); ordinate: local vertical (km)
            (b[1] * 1e-3, b[0] * 1e-3)
        })
        .collect()
}

/// Fig. 2: trajectories of both end bodies relative to the centre of mass in orbital axes, weighted
/// (solid) and weightless (dashed) tether.
pub fn fig2(r: &NominalResult<'_>, path: &Path) -> Result<(), PlotError> {
    let mut fig = Figure::new(
        "Fig. 2: end bodies relative to the centre of mass, law (24), a = b = 4",
        "along-track y_o, km",
        "local vertical x_o, km",
    )
    .equal_aspect(true)
    .size(900, 1100)
    .legend(LegendPos::LowerRight);
    let n = 2000;
    fig = fig
        .series(
            Series::new("body 1, weighted tether", trajectory(&r.program, 1, n))
                .color(0, 0, 200)
                .width(2),
        )
        .series(
            Series::new("body 2, weighted tether", trajectory(&r.program, 2, n))
                .color(200, 0, 0)
                .width(2),
        );
    if let Some(c) = &r.comparison {
        fig = fig
            .series(
                Series::new("body 1, weightless tether", trajectory(c, 1, n))
                    .dash(Dash::Dashed)
                    .color(0, 0, 200)
                    .width(2),
            )
            .series(
                Series::new("body 2, weightless tether", trajectory(c, 2, n))
                    .dash(Dash::Dashed)
                    .color(200, 0, 0)
                    .width(2),
            );
    }
    fig = fig.marker(0.0, 0.0, "C");
    render(&fig, path)
}

/// Fig. 3: v_e / m2 versus L for the models of the paper.
pub fn fig3(curves: &[crate::app::nominal::Curve], path: &Path) -> Result<(), PlotError> {
    let dashes = [Dash::Dotted, Dash::Dashed, Dash::Solid, Dash::DashDot];
    let mut fig = Figure::new(
        "Fig. 3: v_e / m2 versus tether length",
        "tether length L, km",
        "v_e / m2 (dimensionless)",
    )
    .legend(LegendPos::UpperLeft);
    for (i, (label, pts)) in curves.iter().enumerate() {
        fig = fig.series(
            Series::new(label.clone(), pts.clone())
                .dash(dashes[i % dashes.len()])
                .color(0, 0, 0)
                .width(2),
        );
    }
    render(&fig, path)
}

/// Fig. 4: (a) V(t) for the weighted (solid) and weightless (dashed) tether under the relay law;
/// (b) the length difference L_weighted(t) - L_weightless(t).
pub fn fig4(r: &NominalResult<'_>, path: &Path) -> Result<(), PlotError> {
    let p = &r.program;
    let n = 2000;
    let ts: Vec<f64> = (0..=n)
        .map(|i| p.t_start() + (p.t_end() - p.t_start()) * i as f64 / n as f64)
        .collect();
    let v: Vec<(f64, f64)> = ts.iter().map(|&t| (t, p.at(t).v())).collect();
    let mut a = Figure::new(
        "Fig. 4a: release rate V(t), relay law (27)",
        "time t, s",
        "V, m/s",
    )
    .legend(LegendPos::UpperLeft);
    a = a.series(
        Series::new("weighted tether (rho = 0.2 kg/km)", v)
            .color(0, 0, 0)
            .width(2),
    );
    let mut b = Figure::new(
        "Fig. 4b: length difference",
        "time t, s",
        "L_weighted - L_weightless, km",
    )
    .legend(LegendPos::None);
    if let Some(c) = &r.comparison {
        let vc: Vec<(f64, f64)> = ts.iter().map(|&t| (t, c.at(t).v())).collect();
        a = a.series(
            Series::new("weightless tether (rho = 0)", vc)
                .dash(Dash::Dashed)
                .color(0, 0, 0)
                .width(2),
        );
        let dl: Vec<(f64, f64)> = ts
            .iter()
            .map(|&t| (t, (p.at(t).l() - c.at(t).l()) * 1e-3))
            .collect();
        b = b.series(
            Series::new("L_weighted - L_weightless", dl)
                .color(0, 0, 0)
                .width(2),
        );
    }
    render_grid(&[a, b], 2, path, (1800, 750))
}

/// The stability map of law (24) in the (a, b) plane: the lines a = a* and the curves b = b*(a) for the
/// readings of v_e in (24), with the paper's a = b = 4 marked. To the right of a = a* with b > 0 the end
/// state is asymptotically stable; above b*(a) two eigenvalues are real and negative.
pub fn stability_map(
    maps: &[crate::design::stability::StabilityMap],
    marker: (f64, f64),
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    use crate::design::stability::VeInLaw;
    let mut fig =
        Figure::new(title, "a (dimensionless)", "b (dimensionless)").legend(LegendPos::UpperLeft);
    let b_top = maps
        .iter()
        .flat_map(|m| m.b_star.iter().map(|p| p.1))
        .fold(0.0f64, f64::max)
        * 1.1;
    for m in maps {
        let (name, dash) = match m.ve {
            VeInLaw::Variable => ("v_e(L) in (24), as printed", Dash::Solid),
            VeInLaw::FrozenAtEnd => ("v_e(L_end) in (24)", Dash::Dashed),
        };
        fig = fig
            .series(
                Series::new(
                    format!("a = a* = {:.4}, {name}", m.a_star),
                    vec![(m.a_star, 0.0), (m.a_star, b_top)],
                )
                .dash(Dash::Dotted)
                .width(2),
            )
            .series(
                Series::new(format!("b = b*(a), {name}"), m.b_star.clone())
                    .dash(dash)
                    .width(2),
            );
    }
    let a_hi = maps
        .iter()
        .flat_map(|m| m.b_star.iter().map(|p| p.0))
        .fold(0.0f64, f64::max);
    fig = fig
        .marker(marker.0, marker.1, "paper: a = b = 4")
        .marker(a_hi * 0.75, b_top * 0.92, "two real negative eigenvalues")
        .marker(
            a_hi * 0.75,
            b_top * 0.1,
            "asymptotically stable, oscillatory",
        )
        .marker(
            maps.iter().map(|m| m.a_star).fold(f64::INFINITY, f64::min) * 0.5,
            b_top * 0.5,
            "unstable",
        )
        .x_range(0.0, a_hi)
        .y_range(0.0, b_top);
    render(&fig, path)
}

/// The family of relay solutions for one F_min: t_n and the end time versus F_max, with the paper's
/// F_max = 0.434 N, t_n = 4730 s marked.
pub fn relay_family(
    points: &[(f64, f64, f64)],
    paper: (f64, f64, f64),
    path: &Path,
) -> Result<(), PlotError> {
    let tn: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
    let te: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.2)).collect();
    let a = Figure::new(
        "Relay law (27): switching time of the solutions",
        "F_max, N",
        "t_n, s",
    )
    .series(
        Series::new("t_n(F_max): V = 0 at L_end", tn)
            .color(0, 0, 0)
            .width(2),
    )
    .marker(paper.0, paper.1, "paper")
    .legend(LegendPos::LowerRight);
    let b = Figure::new(
        "Relay law (27): end time of the solutions",
        "F_max, N",
        "end time, s",
    )
    .series(
        Series::new("end time (V = 0 at L_end)", te)
            .color(0, 0, 0)
            .width(2),
    )
    .marker(paper.0, paper.2, "paper: 1.5 h")
    .legend(LegendPos::UpperRight);
    render_grid(&[a, b], 2, path, (1800, 750))
}

/// Figs. 5a, 5b: the trajectory of the end body (body 2) relative to the releasing spacecraft (body 1),
/// in orbital axes: the nominal program, the chain with ideal separation (solid) and with the
/// separation error (dashed).
pub fn fig5(
    title: &str,
    program: &NominalProgram<'_>,
    ideal: &crate::chain::simulate::ChainRun,
    perturbed: &crate::chain::simulate::ChainRun,
    perturbed_label: &str,
    path: &Path,
) -> Result<(), PlotError> {
    use crate::chain::measures::{end_body_relative, nominal_end_body_relative};
    let n = 2000;
    let nominal: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = program.t_start() + (program.t_end() - program.t_start()) * i as f64 / n as f64;
            let b = nominal_end_body_relative(program, t);
            (b[1] * 1e-3, b[0] * 1e-3)
        })
        .collect();
    let chain = |r: &crate::chain::simulate::ChainRun| -> Vec<(f64, f64)> {
        r.samples
            .iter()
            .map(|s| {
                let b = end_body_relative(s);
                (b[1] * 1e-3, b[0] * 1e-3)
            })
            .collect()
    };
    let fig = Figure::new(title, "along-track y_o, km", "local vertical x_o, km")
        .equal_aspect(true)
        .size(1000, 1000)
        .legend(LegendPos::LowerRight)
        .series(
            Series::new("nominal program (20)-(22)", nominal)
                .color(120, 120, 120)
                .width(4),
        )
        .series(
            Series::new("chain model, ideal separation", chain(ideal))
                .color(0, 0, 0)
                .width(2),
        )
        .series(
            Series::new(perturbed_label, chain(perturbed))
                .dash(Dash::Dashed)
                .color(200, 0, 0)
                .width(2),
        )
        .marker(0.0, 0.0, "body 1");
    render(&fig, path)
}

/// A vertical range with 35 % headroom above the data (room for the legend at the top).
fn with_headroom(f: Figure) -> Figure {
    let ys: Vec<f64> = f
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite())
        .collect();
    if ys.is_empty() {
        return f;
    }
    let lo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { hi.abs().max(1e-9) };
    f.y_range(lo - 0.05 * span, hi + 0.35 * span)
}

const PALETTE: [(u8, u8, u8); 6] = [
    (0, 0, 0),
    (200, 0, 0),
    (0, 90, 200),
    (0, 150, 60),
    (160, 90, 0),
    (130, 0, 160),
];

/// Convergence in the segment length: each measure against the segment length (km), one series per
/// case, with each case's Richardson limit as a dashed line (`validation/` convergence study).
pub fn convergence(
    cases: &[(String, &crate::app::studies::convergence::Convergence)],
    path: &Path,
) -> Result<(), PlotError> {
    use crate::app::plot::MarkerShape;
    let panels = [
        (Measure::MaxLengthError, "max |l - L|, m"),
        (Measure::EndBodyOffset, "end point offset from nominal, m"),
        (Measure::FinalLengthError, "final l - L, m"),
        (Measure::SwingInPlane, "final in-plane swing amplitude, deg"),
    ];
    let figs: Vec<Figure> = panels
        .iter()
        .map(|(name, label)| {
            let mut f = Figure::new(
                format!("{label} vs segment length"),
                "segment length, km",
                *label,
            )
            .legend(LegendPos::UpperLeft);
            for (i, (case, c)) in cases.iter().enumerate() {
                let col = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = c
                    .segments
                    .iter()
                    .zip(&c.outcomes)
                    .map(|(s, o)| (s * 1e-3, o.measure(*name)))
                    .collect();
                let fit = c
                    .fits
                    .iter()
                    .find(|(n, _)| n == name.name())
                    .map(|(_, e)| *e);
                let rate = fit
                    .and_then(|e| e.rate)
                    .map_or("no rate".to_string(), |p| format!("p = {p:.2}"));
                f = f.series(
                    Series::new(format!("{case} ({rate})"), pts)
                        .color(col.0, col.1, col.2)
                        .markers(MarkerShape::Circle),
                );
                if let Some(lim) = fit.and_then(|e| e.limit) {
                    let hmax = c.segments.iter().cloned().fold(0.0, f64::max) * 1e-3;
                    f = f.series(
                        Series::new("", [(0.0, lim), (hmax, lim)])
                            .color(col.0, col.1, col.2)
                            .dash(Dash::Dashed)
                            .width(1),
                    );
                }
            }
            with_headroom(f)
        })
        .collect();
    render_grid(&figs, 2, path, (1600, 1200))
}

/// Work-precision diagram: error against computing time, log-log, one series per method (points at
/// decreasing tolerance from left to right); failed runs, and runs equal to the reference (error 0, no
/// place on a log axis), are left out. Errors are drawn as measured: near the reference's own accuracy
/// they stop falling (a floor of the reference, not of the method).
pub fn work_precision(
    title: &str,
    points: &[crate::app::studies::work_precision::WorkPoint],
    path: &Path,
) -> Result<(), PlotError> {
    use crate::app::plot::MarkerShape;
    let shapes = [
        MarkerShape::Circle,
        MarkerShape::Square,
        MarkerShape::Triangle,
        MarkerShape::Cross,
        MarkerShape::Circle,
    ];
    let mut methods: Vec<&str> = Vec::new();
    for p in points {
        if !methods.contains(&p.method.as_str()) {
            methods.push(&p.method);
        }
    }
    let mut f = Figure::new(
        title,
        "computing time (one core), s",
        "max end-point difference from the reference, m",
    )
    .log_x(true)
    .log_y(true)
    .size(1100, 800)
    // lower left: fast and accurate, where no method of the study reaches (the upper right holds the
    // implicit methods' loosest tolerances)
    .legend(LegendPos::LowerLeft);
    for (i, m) in methods.iter().enumerate() {
        let col = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| {
                p.method == *m && p.error_m.is_finite() && p.error_m > 0.0 && p.wall_s.is_finite()
            })
            .map(|p| (p.wall_s, p.error_m))
            .collect();
        f = f.series(
            Series::new(*m, pts)
                .color(col.0, col.1, col.2)
                .markers(shapes[i % shapes.len()]),
        );
    }
    render(&f, path)
}

/// One-parameter sweeps: four measures against the swept parameter, one series per case.
pub fn sweep(
    x_label: &str,
    cases: &[crate::app::studies::sweep::SweepCase],
    path: &Path,
) -> Result<(), PlotError> {
    use crate::app::plot::MarkerShape;
    let panels = [
        (Measure::FinalLengthError, "final l - L, m"),
        (Measure::MaxLengthError, "max |l - L|, m"),
        (Measure::EndBodyOffset, "end point offset from nominal, m"),
        (Measure::SwingInPlane, "final in-plane swing amplitude, deg"),
    ];
    let figs: Vec<Figure> = panels
        .iter()
        .map(|(name, label)| {
            let mut f = Figure::new(*label, x_label, *label).legend(LegendPos::UpperLeft);
            for (i, (case, xs, os)) in cases.iter().enumerate() {
                let col = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = xs
                    .iter()
                    .zip(os)
                    .map(|(x, o)| (*x, o.measure(*name)))
                    .collect();
                f = f.series(
                    Series::new(case.clone(), pts)
                        .color(col.0, col.1, col.2)
                        .markers(MarkerShape::Circle),
                );
            }
            with_headroom(f)
        })
        .collect();
    render_grid(&figs, 2, path, (1600, 1200))
}

/// Histogram outline (a step polyline) of `values` over `bins` equal bins between their extremes.
fn histogram_outline(values: &[f64], bins: usize) -> Vec<(f64, f64)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Vec::new();
    }
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if hi <= lo {
        hi = lo + 1.0;
    }
    let w = (hi - lo) / bins as f64;
    let mut count = vec![0usize; bins];
    for x in &v {
        let i = (((x - lo) / w) as usize).min(bins - 1);
        count[i] += 1;
    }
    let mut pts = vec![(lo, 0.0)];
    for (i, c) in count.iter().enumerate() {
        let (a, b) = (lo + w * i as f64, lo + w * (i + 1) as f64);
        pts.push((a, *c as f64));
        pts.push((b, *c as f64));
    }
    pts.push((hi, 0.0));
    pts
}

/// Monte Carlo histograms of the reported quantities, one panel each, with the 5 %, 50 % and 95 %
/// percentiles marked.
pub fn monte_carlo(title: &str, rows: &[[f64; 3]], path: &Path) -> Result<(), PlotError> {
    use crate::app::studies::monte_carlo::{percentile, REPORTED};
    let bins = (rows.len() as f64).sqrt().ceil().clamp(5.0, 40.0) as usize;
    let figs: Vec<Figure> = REPORTED
        .iter()
        .enumerate()
        .map(|(j, (name, unit))| {
            let v: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            let h = histogram_outline(&v, bins);
            let top = h.iter().map(|p| p.1).fold(0.0, f64::max).max(1.0);
            let mut f = Figure::new(
                format!("{title}: {name}"),
                format!("{name}, {unit}"),
                "runs per bin",
            )
            .legend(LegendPos::UpperRight)
            .series(Series::new(format!("{} runs", v.len()), h).color(0, 0, 0));
            for (q, dash) in [
                (5.0, Dash::Dotted),
                (50.0, Dash::Dashed),
                (95.0, Dash::Dotted),
            ] {
                let x = percentile(&v, q);
                f = f.series(
                    Series::new(
                        format!(
                            "{q:.0} % percentile: {}",
                            crate::app::plot::format_number(x, 3)
                        ),
                        [(x, 0.0), (x, 1.05 * top)],
                    )
                    .color(200, 0, 0)
                    .dash(dash),
                );
            }
            f
        })
        .collect();
    render_grid(&figs, 3, path, (1800, 600))
}

/// "Nice" contour levels: about `n` round values strictly inside (lo, hi).
fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).floor() * step + step;
    let mut out = Vec::new();
    while v < hi && out.len() < 100 {
        if v > lo {
            out.push(v);
        }
        v += step;
    }
    out
}

/// Colour ramp for iso-lines: viridis from dark purple (small) to yellow-green (large), without its
/// palest end (hard to see on white).
fn ramp(s: f64) -> (u8, u8, u8) {
    let stops = [
        (0.0, (68.0, 1.0, 84.0)),
        (0.25, (59.0, 82.0, 139.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (0.75, (94.0, 201.0, 98.0)),
        (1.0, (170.0, 205.0, 30.0)),
    ];
    let s = s.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((s0, c0), (s1, c1)) = (w[0], w[1]);
        if s <= s1 {
            let f = (s - s0) / (s1 - s0);
            let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
            return (mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    (170, 205, 30)
}

/// Contour figure of a grid: iso-lines of the criterion (marching squares, [`contour_lines`]; drawn wherever
/// the program stopped, feasible or not), the boundary of each constraint (zero iso-line of its margin),
/// the boundary of the feasible region (zero iso-line of the smallest scaled margin, the programs that did
/// not stop counting as infeasible; a wide grey band under the constraint lines, so that it shows which
/// constraint bounds the region where), the feasible grid points (plus signs), the grid's box, and
/// `optimum` = (a, b) as a marker. Axes "a (dimensionless)" and "b (dimensionless)"; the horizontal axis is
/// extended past the grid to make room for the legend. Written as PNG at `path`.
pub fn tune_contour(grid: &GridResult, optimum: (f64, f64), path: &Path) -> Result<(), PlotError> {
    let (a_lo, a_hi) = (grid.a[0], grid.a[grid.a.len() - 1]);
    let (b_lo, b_hi) = (grid.b[0], grid.b[grid.b.len() - 1]);
    let z = grid.criterion_field();
    let finite: Vec<f64> = z
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let mut fig = Figure::new(
        format!(
            "Law (24): {} ({}) over (a, b), V0 = {} m/s",
            grid.criterion_name,
            grid.criterion_unit,
            format_number(grid.v0, 4)
        ),
        "a (dimensionless)",
        "b (dimensionless)",
    )
    .size(1300, 900)
    .x_range(a_lo, a_hi + 0.36 * (a_hi - a_lo))
    .y_range(b_lo, b_hi)
    .legend(LegendPos::UpperRight);
    // iso-lines of the criterion
    if let (Some(lo), Some(hi)) = (
        finite.iter().copied().reduce(f64::min),
        finite.iter().copied().reduce(f64::max),
    ) {
        let levels = nice_levels(lo, hi, 10);
        let nl = levels.len().max(2) - 1;
        for (k, (level, lines)) in contour_lines(&grid.a, &grid.b, &z, &levels)
            .into_iter()
            .enumerate()
        {
            if lines.is_empty() {
                continue;
            }
            let (r, g, b) = ramp(k as f64 / nl as f64);
            let label = format!(
                "{} = {} {}",
                if grid.criterion_unit == "s" { "T" } else { "J" },
                format_number(level, 5),
                grid.criterion_unit
            );
            fig = fig.series(
                Series::new(label, join_polylines(&lines))
                    .color(r, g, b)
                    .width(2),
            );
        }
    }
    // boundary of the feasible region: zero iso-line of the smallest scaled margin (-1 where the program
    // did not stop)
    let scale: Vec<(Constraint, f64)> = grid
        .limits
        .iter()
        .map(|(c, v)| (*c, if *v > 0.0 { *v } else { grid.v0 }))
        .collect();
    let feas = grid.field(|e| match e.outcome {
        ProgramOutcome::Stopped => e
            .margins
            .iter()
            .map(|m| {
                let s = scale
                    .iter()
                    .find(|(c, _)| *c == m.constraint)
                    .map_or(1.0, |(_, s)| *s);
                (m.margin / s).clamp(-1.0, 1.0)
            })
            .fold(1.0, f64::min),
        _ => -1.0,
    });
    let lines: Vec<Vec<(f64, f64)>> = contour_lines(&grid.a, &grid.b, &feas, &[0.0])
        .into_iter()
        .flat_map(|(_, l)| l)
        .collect();
    if !lines.is_empty() {
        fig = fig.series(
            Series::new("feasible region boundary", join_polylines(&lines))
                .color(175, 175, 175)
                .width(9),
        );
    }
    // the grid's box (no legend entry) and the feasible grid points (small black plus signs)
    fig = fig.series(
        Series::new(
            "",
            [
                (a_lo, b_lo),
                (a_hi, b_lo),
                (a_hi, b_hi),
                (a_lo, b_hi),
                (a_lo, b_lo),
            ],
        )
        .color(120, 120, 120)
        .width(1),
    );
    let (da, db) = grid.cell();
    let (ha, hb) = (0.16 * da, 0.16 * db);
    let mut plus = Vec::new();
    for e in grid.evals.iter().filter(|e| e.feasible()) {
        if !plus.is_empty() {
            plus.push((f64::NAN, f64::NAN));
        }
        plus.extend([(e.a - ha, e.b), (e.a + ha, e.b)]);
        plus.push((f64::NAN, f64::NAN));
        plus.extend([(e.a, e.b - hb), (e.a, e.b + hb)]);
    }
    if !plus.is_empty() {
        fig = fig.series(
            Series::new("feasible grid point", plus)
                .color(0, 0, 0)
                .width(1),
        );
    }
    // constraint boundaries
    let styles = [
        (Constraint::VMin, (214, 39, 40), Dash::Dashed),
        (Constraint::VMax, (255, 127, 14), Dash::Dashed),
        (Constraint::FMax, (140, 86, 75), Dash::DashDot),
        (Constraint::NoRetraction, (227, 119, 194), Dash::Dotted),
    ];
    for (c, (r, g, b), dash) in styles {
        let Some(field) = grid.margin_field(c) else {
            continue;
        };
        let lines = contour_lines(&grid.a, &grid.b, &field, &[0.0])
            .into_iter()
            .flat_map(|(_, l)| l)
            .collect::<Vec<_>>();
        if lines.is_empty() {
            continue;
        }
        let limit = grid
            .limits
            .iter()
            .find(|(k, _)| *k == c)
            .map_or(0.0, |(_, v)| *v);
        let label = match c {
            Constraint::VMin => format!("V = V_min = {} m/s", format_number(limit, 4)),
            Constraint::VMax => format!("V = V_max = {} m/s", format_number(limit, 4)),
            Constraint::FMax => format!("F_n = F_max = {} N", format_number(limit, 4)),
            Constraint::NoRetraction => "V = 0 (retraction onset)".to_string(),
        };
        fig = fig.series(
            Series::new(label, join_polylines(&lines))
                .color(r, g, b)
                .dash(dash)
                .width(3),
        );
    }
    fig = fig.marker(
        optimum.0,
        optimum.1,
        format!(
            "optimum a = {}, b = {}",
            format_number(optimum.0, 4),
            format_number(optimum.1, 4)
        ),
    );
    render(&fig, path)
}

/// The sampled controller's sweep (issue 15): max |l - L| and max |V_l - V| against the sampling period
/// (log axes), the ideal loop's values as dashed lines, and the predicted stability onsets of the
/// linearised loop (`predicted`: label and period, s) as vertical dotted lines; failed runs are left out.
pub fn controller_periods(
    title: &str,
    points: &[crate::app::studies::controller::PeriodPoint],
    predicted: &[(String, f64)],
    path: &Path,
) -> Result<(), PlotError> {
    use crate::app::plot::MarkerShape;
    let panels = [(0usize, "max |l - L|, m"), (1, "max |V_l - V|, m/s")];
    let figs: Vec<Figure> = panels
        .iter()
        .map(|(k, label)| {
            let val = |r: &(f64, f64, f64)| if *k == 0 { r.0 } else { r.1 };
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| match (&p.period, &p.result) {
                    (Some(t), Ok(r)) => Some((*t, val(r))),
                    _ => None,
                })
                .collect();
            let (xmin, xmax) = pts
                .iter()
                .fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.0), a.1.max(p.0)));
            let (ymin, ymax) = pts
                .iter()
                .fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.1), a.1.max(p.1)));
            let mut f = Figure::new(
                format!("{title}: {label}"),
                "sampling period T_s, s",
                *label,
            )
            .log_x(true)
            .log_y(true)
            .legend(LegendPos::UpperLeft);
            f = f.series(
                Series::new("sampled law (23), no delay, exact measurements", pts)
                    .color(0, 90, 200)
                    .markers(MarkerShape::Circle),
            );
            if let Some(Ok(r)) = points
                .iter()
                .find(|p| p.period.is_none())
                .map(|p| p.result.as_ref())
            {
                f = f.series(
                    Series::new("ideal (continuous) law", [(xmin, val(r)), (xmax, val(r))])
                        .color(0, 0, 0)
                        .dash(Dash::Dashed)
                        .width(1),
                );
            }
            for (i, (name, tc)) in predicted.iter().enumerate() {
                let col = PALETTE[(i + 2) % PALETTE.len()];
                f = f.series(
                    Series::new(
                        format!("predicted onset {name}: {}", format_number(*tc, 4)),
                        [(*tc, ymin * 0.5), (*tc, ymax * 2.0)],
                    )
                    .color(col.0, col.1, col.2)
                    .dash(Dash::Dotted)
                    .width(2),
                );
            }
            f
        })
        .collect();
    render_grid(&figs, 2, path, (1600, 650))
}

/// Measured against true length and rate over time (issue 15): the errors l - L and V_l - V of the
/// true mechanism state and of the controller's measurements at each sample (`log`, with the program's
/// (L, V) at each sample in `nominal`).
pub fn controller_history(
    title: &str,
    log: &[crate::control::sampled::Record],
    nominal: &[(f64, f64)],
    path: &Path,
) -> Result<(), PlotError> {
    let t0 = log.first().map_or(0.0, |r| r.t);
    let series =
        |f: &dyn Fn(&crate::control::sampled::Record, &(f64, f64)) -> f64| -> Vec<(f64, f64)> {
            log.iter()
                .zip(nominal)
                .map(|(r, n)| (r.t - t0, f(r, n)))
                .collect()
        };
    let fl = Figure::new(
        format!("{title}: length"),
        "time from the start, s",
        "l - L, m",
    )
    .legend(LegendPos::UpperRight)
    .series(
        Series::new("measured l_m - L", series(&|r, n| r.l_meas - n.0))
            .color(200, 0, 0)
            .width(1),
    )
    .series(Series::new("true l - L", series(&|r, n| r.l_true - n.0)).color(0, 0, 0));
    let fv = Figure::new(
        format!("{title}: rate"),
        "time from the start, s",
        "V_l - V, m/s",
    )
    .legend(LegendPos::UpperRight)
    .series(
        Series::new("measured V_m - V", series(&|r, n| r.v_meas - n.1))
            .color(200, 0, 0)
            .width(1),
    )
    .series(Series::new("true V_l - V", series(&|r, n| r.v_true - n.1)).color(0, 0, 0));
    render_grid(&[fl, fv], 1, path, (1400, 1000))
}
