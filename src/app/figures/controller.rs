//! The sampled controller's figures (issue 15): the errors against the sampling period with the
//! linearised loop's predicted onsets, and a time history of measured against true length and rate.

use super::{save_grid, PALETTE};
use crate::app::plot::{format_number, Dash, Figure, LegendPos, PlotError, Series};
use std::path::Path;

/// The sampled controller's sweep (issue 15): max |l - L| and max |V_l - V| against the sampling period
/// (log axes), the ideal loop's values as dashed lines, and the predicted stability onsets of the
/// linearised loop (`predicted`: label and period, s) as vertical dotted lines; failed runs are left out.
pub fn controller_periods(
    title: &str,
    points: &[crate::app::studies::controller::PeriodPoint],
    predicted: &[(String, f64)],
    path: &Path,
) -> Result<(), PlotError> {
    controller_sweep(
        title,
        "sampling period T_s, s",
        "sampled law (23), no delay, exact measurements",
        "onset",
        points,
        predicted,
        path,
    )
}

/// The sampled controller's delay sweep (issue 15): as [`controller_periods`] against the delay tau
/// (`points[i].period` holds the delay, s) at the sampling period `period` (s), with the predicted
/// critical delays of the linearised loop.
pub fn controller_delays(
    title: &str,
    period: f64,
    points: &[crate::app::studies::controller::PeriodPoint],
    predicted: &[(String, f64)],
    path: &Path,
) -> Result<(), PlotError> {
    controller_sweep(
        title,
        "delay tau, s",
        &format!("sampled law (23), T_s = {period} s, exact measurements"),
        "critical delay",
        points,
        predicted,
        path,
    )
}

fn controller_sweep(
    title: &str,
    x_label: &str,
    sweep_label: &str,
    what: &str,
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
            let mut f = Figure::new(format!("{title}: {label}"), x_label, *label)
                .log_x(true)
                .log_y(true)
                .legend(LegendPos::UpperLeft);
            // headroom above the data for the legend: the log axis spans half again the data's decades
            let (lo, hi) = (ymin * 0.5, ymax * 2.0);
            if ymax > 0.0 && ymin.is_finite() {
                f = f.y_range(lo, hi * (hi / lo).powf(0.5));
            }
            f = f.series(
                Series::new(sweep_label, pts)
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
                        format!("predicted {what}, {name}: {} s", format_number(*tc, 4)),
                        [(*tc, lo), (*tc, hi)],
                    )
                    .color(col.0, col.1, col.2)
                    .dash(Dash::Dotted)
                    .width(2),
                );
            }
            f
        })
        .collect();
    save_grid(&figs, 2, path, (1600, 650))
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
    save_grid(&[fl, fv], 1, path, (1400, 1000))
}
