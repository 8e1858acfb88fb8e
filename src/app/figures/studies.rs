//! The studies' figures: convergence in the segment length, work-precision, one-parameter sweeps and
//! the Monte Carlo distributions.

use super::{save_grid, PALETTE};
use crate::app::plot::{Dash, Figure, LegendPos, MarkerShape, PlotError, Series};
use crate::app::studies::Measure;
use std::path::Path;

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

/// Convergence in the segment length: each measure against the segment length (km), one series per
/// case, with each case's Richardson limit as a dashed line (`validation/` convergence study).
pub fn convergence(
    cases: &[(String, &crate::app::studies::convergence::Convergence)],
    path: &Path,
) -> Result<(), PlotError> {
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
    save_grid(&figs, 2, path, (1600, 1200))
}

/// Work-precision diagram, two panels against computing time, log-log, one series per method (points at
/// decreasing tolerance from left to right): the end point's largest difference from the reference, and
/// the energy balance residual's magnitude, with that of `default` (the scenario's own method: its label
/// and its residual, J) as a dashed line when the study ran it. Failed runs, and runs equal to the
/// reference (error 0, no place on a log axis), are left out. Errors are drawn as measured: near the
/// reference's own accuracy they stop falling (a floor of the reference, not of the method).
pub fn work_precision(
    title: &str,
    points: &[crate::app::studies::work_precision::WorkPoint],
    default: Option<(&str, f64)>,
    path: &Path,
) -> Result<(), PlotError> {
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
    let times: Vec<f64> = points
        .iter()
        .map(|p| p.wall_s)
        .filter(|t| t.is_finite() && *t > 0.0)
        .collect();
    let (t_lo, t_hi) = (
        times.iter().cloned().fold(f64::INFINITY, f64::min),
        times.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    type Of = fn(&crate::app::studies::work_precision::WorkPoint) -> f64;
    let panels: [(String, &str, Of); 2] = [
        (
            format!("{title}: end point"),
            "max end-point difference from the reference, m",
            |p| p.error_m,
        ),
        (
            "energy balance residual at the end".to_string(),
            "abs(energy balance residual), J",
            |p| p.energy_residual_j.abs(),
        ),
    ];
    let figs: Vec<Figure> = panels
        .iter()
        .enumerate()
        .map(|(k, (name, label, of))| {
            // one legend, beside the second panel, where it covers no data (the panels share the
            // colours)
            let mut f = Figure::new(name.as_str(), "computing time (one core), s", *label)
                .log_x(true)
                .log_y(true)
                .legend(if k == 0 {
                    LegendPos::None
                } else {
                    LegendPos::OutsideRight
                });
            for (i, m) in methods.iter().enumerate() {
                let col = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| p.method == *m && p.wall_s.is_finite())
                    .map(|p| (p.wall_s, of(p)))
                    .filter(|(_, e)| e.is_finite() && *e > 0.0)
                    .collect();
                f = f.series(
                    Series::new(*m, pts)
                        .color(col.0, col.1, col.2)
                        .markers(shapes[i % shapes.len()]),
                );
            }
            if let (1, Some((what, e))) = (k, default) {
                if e.is_finite() && e != 0.0 && t_lo < t_hi {
                    f = f.series(
                        Series::new(
                            format!("default: {what}, {:.1e} J", e.abs()),
                            [(t_lo, e.abs()), (t_hi, e.abs())],
                        )
                        .color(0, 0, 0)
                        .dash(Dash::Dashed)
                        .width(1),
                    );
                }
            }
            f
        })
        .collect();
    save_grid(&figs, 2, path, (2200, 800))
}

/// One-parameter sweeps: four measures against the swept parameter, one series per case.
pub fn sweep(
    x_label: &str,
    cases: &[crate::app::studies::sweep::SweepCase],
    path: &Path,
) -> Result<(), PlotError> {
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
    save_grid(&figs, 2, path, (1600, 1200))
}

/// Log axes are used for a quantity whose values span at least this ratio (two decades).
const LOG_SPAN: f64 = 100.0;

/// The lowest value drawn on a logarithmic axis is at most this many decades below the largest:
/// smaller values (and zeros) are drawn at that floor, and the axis description says so.
const LOG_DECADES: i32 = 6;

/// The ordinates of the empirical CDF: the fraction of runs at or below x, 0 to 1 (a little
/// headroom above 1 keeps the top step off the frame).
const CDF_TOP: f64 = 1.05;

/// How one reported quantity is drawn: on a log axis with a floor (values below it drawn at it), or
/// on a linear axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    Linear,
    /// Logarithmic; values below the floor (a power of ten) are drawn at it.
    Log {
        floor: f64,
    },
}

/// The scale for `values` (finite): logarithmic when the positive values span [`LOG_SPAN`] or
/// more, with the floor at the power of ten at or below the smallest positive value, but at most
/// [`LOG_DECADES`] decades below the largest.
fn scale_for(values: &[f64]) -> Scale {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min_pos = values
        .iter()
        .copied()
        .filter(|&v| v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !(max > 0.0 && min_pos.is_finite()) {
        return Scale::Linear;
    }
    let lowest = (max.log10().floor() as i32) - LOG_DECADES;
    let floor = 10f64.powi((min_pos.log10().floor() as i32).max(lowest));
    if max / floor >= LOG_SPAN {
        Scale::Log { floor }
    } else {
        Scale::Linear
    }
}

/// The empirical CDF of `sorted` (ascending) as a step polyline: at each value the fraction of runs
/// rises by 1/n, from 0 before the smallest to 1 at the largest.
fn ecdf(sorted: &[f64]) -> Vec<(f64, f64)> {
    let n = sorted.len() as f64;
    let mut pts = Vec::with_capacity(2 * sorted.len());
    for (k, &v) in sorted.iter().enumerate() {
        pts.push((v, k as f64 / n));
        pts.push((v, (k + 1) as f64 / n));
    }
    pts
}

/// Monte Carlo distributions of the reported quantities, one panel each: the empirical CDF of the
/// runs (fraction of runs with a value at or below x), with the 5 %, 50 % and 95 % percentiles
/// marked and labelled with their values.
///
/// A quantity whose values span two decades or more is drawn on a logarithmic x axis,
/// so that the body of the distribution and its tail are both visible; values below the axis'
/// floor, a power of ten at most six decades below the largest value (zeros included),
/// are drawn at the floor, which the legend says with their count. The percentiles are computed
/// from the values as they are ([`percentile`](crate::app::studies::monte_carlo::percentile)).
pub fn monte_carlo(title: &str, rows: &[[f64; 3]], path: &Path) -> Result<(), PlotError> {
    use crate::app::plot::format_number;
    use crate::app::studies::monte_carlo::{percentile, REPORTED};
    let figs: Vec<Figure> = REPORTED
        .iter()
        .enumerate()
        .map(|(j, (name, unit))| {
            let mut v: Vec<f64> = rows
                .iter()
                .map(|r| r[j])
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            let scale = scale_for(&v);
            let shown = |x: f64| match scale {
                Scale::Log { floor } => x.max(floor),
                Scale::Linear => x,
            };
            let below = match scale {
                Scale::Log { floor } => v.iter().filter(|&&x| x < floor).count(),
                Scale::Linear => 0,
            };
            let drawn: Vec<f64> = v.iter().map(|&x| shown(x)).collect();
            let mut cdf_label = format!("empirical CDF, {} runs", v.len());
            if let (Scale::Log { floor }, true) = (scale, below > 0) {
                cdf_label += &format!(
                    " ({below} below {} {unit} drawn at it)",
                    format_number(floor, 3)
                );
            }
            let log = matches!(scale, Scale::Log { .. });
            let mut f = Figure::new(
                format!("{title}: {name}"),
                format!("{name}, {unit}{}", if log { " (log scale)" } else { "" }),
                "fraction of runs with a value <= x",
            )
            .log_x(log)
            .y_range(0.0, CDF_TOP)
            // a CDF leaves the lower right free (large values are never a small fraction)
            .legend(LegendPos::LowerRight)
            .series(Series::new(cdf_label, ecdf(&drawn)).color(0, 0, 0).width(2));
            for (k, q) in [5.0, 50.0, 95.0].into_iter().enumerate() {
                let x = percentile(&v, q);
                if !x.is_finite() {
                    continue;
                }
                let label = if k == 0 {
                    "5, 50 and 95 % percentiles".to_string()
                } else {
                    String::new()
                };
                f = f
                    .series(
                        Series::new(label, [(shown(x), 0.0), (shown(x), q / 100.0)])
                            .color(200, 0, 0)
                            .dash(Dash::Dotted),
                    )
                    .marker(
                        shown(x),
                        q / 100.0,
                        format!("{q:.0} %: {} {unit}", format_number(x, 3)),
                    );
            }
            f
        })
        .collect();
    save_grid(&figs, 3, path, (1800, 600))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_scale_only_for_data_spanning_decades_with_an_honest_floor() {
        assert_eq!(scale_for(&[1.0, 2.0, 50.0]), Scale::Linear);
        assert_eq!(scale_for(&[0.012, 0.04, 12.0]), Scale::Log { floor: 0.01 });
        // A zero and a tiny value: the floor stops six decades below the largest value.
        let s = scale_for(&[0.0, 1e-12, 3.0, 4000.0]);
        assert_eq!(s, Scale::Log { floor: 1e-3 });
        assert_eq!(scale_for(&[0.0, 0.0]), Scale::Linear);
        let c = ecdf(&[1.0, 2.0]);
        assert_eq!(c, vec![(1.0, 0.0), (1.0, 0.5), (2.0, 0.5), (2.0, 1.0)]);
    }
}
