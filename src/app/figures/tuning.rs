//! The tuning contour: the feasible region of law (24)'s gains (a, b) under the limits (25)-(26),
//! the constraints that bound it, the criterion inside it and the optimum.

use super::save;
use crate::app::plot::{contour_lines, format_number, join_polylines, keep_where, GridRegion};
use crate::app::plot::{Dash, Figure, LegendPos, MarkerShape, PlotError, Polyline, Region, Series};
use crate::design::tuning::{Constraint, Evaluation, GridResult, Outcome as ProgramOutcome};
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// Samples per polyline segment when lines are cut at the edge of a region: a segment crosses at
/// most one grid cell, and eight samples place the cut within an eighth of it (a sixteenth on
/// average), well under the grid's own resolution.
const CUT_SAMPLES: usize = 8;

/// The part of the viridis ramp used for the iso-lines: its palest (yellow) end is hard to see on
/// white and on the light fill.
const RAMP_END: f64 = 0.85;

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

/// A limit of the tuning problem as drawn: its boundary's legend text and style, and the field whose
/// zero iso-line the boundary is (>= 0 where the limit is met).
struct Limit {
    label: String,
    color: (u8, u8, u8),
    dash: Dash,
    field: Vec<Vec<f64>>,
}

/// The limits of the grid's problem: each set constraint (its margin field, NaN where the program
/// failed), and the stop condition (+1 where the program stopped, -1 where it did not: by t_max, or
/// it failed), whose boundary is placed midway between the nodes.
fn limits(grid: &GridResult) -> Vec<Limit> {
    let mut out: Vec<Limit> = grid
        .limits
        .iter()
        .filter_map(|&(c, limit)| {
            let field = grid.margin_field(c)?;
            let (color, dash, label) = match c {
                Constraint::VMin => (
                    (214, 39, 40),
                    Dash::Dashed,
                    format!("V = V_min = {} m/s (25)", format_number(limit, 4)),
                ),
                Constraint::VMax => (
                    (255, 127, 14),
                    Dash::DashDot,
                    format!("V = V_max = {} m/s (25)", format_number(limit, 4)),
                ),
                Constraint::FMax => (
                    (140, 86, 75),
                    Dash::Solid,
                    format!("F_n = F_max = {} N (26)", format_number(limit, 4)),
                ),
                Constraint::NoRetraction => (
                    (148, 103, 189),
                    Dash::Dotted,
                    "V = 0 (onset of retraction)".to_string(),
                ),
            };
            Some(Limit {
                label,
                color,
                dash,
                field,
            })
        })
        .collect();
    out.push(Limit {
        label: "T = t_max (beyond: no stop by t_max)".to_string(),
        color: (70, 70, 70),
        dash: Dash::Solid,
        field: grid.field(|e| {
            if matches!(e.outcome, ProgramOutcome::Stopped) {
                1.0
            } else {
                -1.0
            }
        }),
    });
    out
}

/// The zero iso-lines of a field on the grid, as polylines.
fn zero_lines(grid: &GridResult, field: &[Vec<f64>]) -> Vec<Polyline> {
    contour_lines(&grid.a, &grid.b, field, &[0.0])
        .into_iter()
        .flat_map(|(_, l)| l)
        .collect()
}

/// A colour halfway to white (for the parts of a boundary away from the feasible region).
fn lighter((r, g, b): (u8, u8, u8)) -> (u8, u8, u8) {
    let l = |c: u8| ((u16::from(c) + 255) / 2) as u8;
    (l(r), l(g), l(b))
}

/// Contour figure of a tuning grid, drawn so that the feasible region, the constraints that bound it
/// and the optimum are seen at once. Axes "a (dimensionless)" and "b (dimensionless)", ending at the
/// grid's box; the legend beside the plot. Written as PNG at `path`.
///
/// - The feasible region (where every limit is met) is a light green fill. Each limit is read from
///   its own field on the grid by marching squares: a constraint (25)-(26) from its margin (>= 0
///   where met, NaN where the program failed), the stop condition from +1 where the program
///   stopped and -1 where it did not stop by t_max (its boundary midway between the nodes). The fill
///   is the intersection of these regions, cell by cell, so its edge runs exactly along the
///   boundaries of the limits that bind.
/// - Each limit's boundary (the zero iso-line of its field) has its own colour and dash pattern,
///   thick where the other limits are met (there it bounds the feasible region), thin and lighter
///   elsewhere; a limit that bounds it nowhere is listed as such, with its thin line.
/// - The iso-lines of the criterion (viridis from plotters' colour maps, small values dark) are
///   drawn only inside the feasible region, at round levels over the criterion's range there.
/// - The feasible grid nodes are small grey plus signs (the resolution of the region), and the
///   optimum a labelled dot with its (a, b) and criterion, its label placed clear of the lines.
pub fn tune_contour(grid: &GridResult, optimum: &Evaluation, path: &Path) -> Result<(), PlotError> {
    let (a_lo, a_hi) = (grid.a[0], grid.a[grid.a.len() - 1]);
    let (b_lo, b_hi) = (grid.b[0], grid.b[grid.b.len() - 1]);
    let symbol = if grid.criterion_unit == "s" { "T" } else { "J" };
    let mut fig = Figure::new(
        format!(
            "Law (24): {} {symbol} ({}) over (a, b), V0 = {} m/s",
            grid.criterion_name,
            grid.criterion_unit,
            format_number(grid.v0, 4)
        ),
        "a (dimensionless)",
        "b (dimensionless)",
    )
    .size(1400, 900)
    .x_range(a_lo, a_hi)
    .y_range(b_lo, b_hi)
    .legend(LegendPos::OutsideRight);

    // The region where each limit is met, and the feasible region: where all are.
    let limits = limits(grid);
    let regions: Vec<GridRegion> = limits
        .iter()
        .map(|l| GridRegion::new(&grid.a, &grid.b, &l.field, 0.0))
        .collect();
    let feasible = regions[1..]
        .iter()
        .fold(regions[0].clone(), |acc, r| acc.intersect(r));
    fig = fig.region(
        Region::polygons("feasible region (all limits met)", feasible.polygons())
            .color(90, 180, 90)
            .opacity(0.3),
    );

    // Each limit's boundary: thick where the other limits are met (it bounds the feasible region
    // there), thin and lighter elsewhere.
    for (k, l) in limits.iter().enumerate() {
        let lines = zero_lines(grid, &l.field);
        if lines.is_empty() {
            continue;
        }
        let others = |p: (f64, f64)| {
            let met = regions
                .iter()
                .enumerate()
                .all(|(m, r)| m == k || r.contains(p));
            if met {
                1.0
            } else {
                -1.0
            }
        };
        let binding = keep_where(&lines, CUT_SAMPLES, others);
        let elsewhere = keep_where(&lines, CUT_SAMPLES, |p| -others(p));
        let (r, g, b) = l.color;
        let (lr, lg, lb) = lighter(l.color);
        // A limit that bounds the region nowhere is listed with its thin line.
        let (thin_label, thick_label) = if binding.is_empty() {
            (format!("{} (does not bind)", l.label), String::new())
        } else {
            (String::new(), l.label.clone())
        };
        fig = fig
            .series(
                Series::new(thin_label, join_polylines(&elsewhere))
                    .color(lr, lg, lb)
                    .dash(l.dash)
                    .width(1),
            )
            .series(
                Series::new(thick_label, join_polylines(&binding))
                    .color(r, g, b)
                    .dash(l.dash)
                    .width(3),
            );
    }

    // The feasible grid nodes.
    let nodes: Vec<(f64, f64)> = grid
        .evals
        .iter()
        .filter(|e| e.feasible())
        .map(|e| (e.a, e.b))
        .collect();
    if !nodes.is_empty() {
        fig = fig.series(
            Series::new(
                format!(
                    "feasible node of the {} x {} grid",
                    grid.a.len(),
                    grid.b.len()
                ),
                nodes,
            )
            .color(110, 110, 110)
            .width(1)
            .markers(MarkerShape::Plus)
            .no_line(),
        );
    }

    // Iso-lines of the criterion inside the feasible region, at levels over its range there.
    let z = grid.criterion_field();
    let inside: Vec<f64> = grid
        .evals
        .iter()
        .filter(|e| e.feasible() && e.criterion.is_finite())
        .map(|e| e.criterion)
        .collect();
    if let (Some(lo), Some(hi)) = (
        inside.iter().copied().reduce(f64::min),
        inside.iter().copied().reduce(f64::max),
    ) {
        let levels = nice_levels(lo, hi, 8);
        let nl = levels.len().max(2) - 1;
        let in_region = |p: (f64, f64)| if feasible.contains(p) { 1.0 } else { -1.0 };
        for (k, (level, lines)) in contour_lines(&grid.a, &grid.b, &z, &levels)
            .into_iter()
            .enumerate()
        {
            let kept = keep_where(&lines, CUT_SAMPLES, in_region);
            if kept.is_empty() {
                continue;
            }
            let c = ViridisRGB::get_color(RAMP_END * k as f64 / nl as f64);
            fig = fig.series(
                Series::new(
                    format!(
                        "{symbol} = {} {}",
                        format_number(level, 5),
                        grid.criterion_unit
                    ),
                    join_polylines(&kept),
                )
                .color(c.0, c.1, c.2)
                .width(2),
            );
        }
    }

    fig = fig.marker(
        optimum.a,
        optimum.b,
        format!(
            "optimum a = {}, b = {}: {symbol} = {} {}",
            format_number(optimum.a, 4),
            format_number(optimum.b, 4),
            format_number(optimum.criterion, 5),
            grid.criterion_unit
        ),
    );
    save(&fig, path)
}
