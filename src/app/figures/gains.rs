//! The gain design's figure (issue 15): empirical distribution functions of max |l - L| and of the end
//! body's offset for the paper's and the designed gains on the fresh sample, ideal and under the
//! scenario's sampled controller, with the objective's percentile marked on each curve.

use super::save_grid;
use crate::app::plot::{format_number, Dash, Figure, LegendPos, MarkerShape, PlotError, Series};
use crate::app::studies::gains::{tail_percentile, GainStats};
use std::path::Path;

/// A curve: its name, statistics, whether under the sampled controller, colour.
type Curve<'a> = (String, &'a GainStats, bool, (u8, u8, u8));
/// Which distribution of a [`GainStats`] a panel shows.
type Pick = fn(&GainStats) -> &Vec<f64>;

/// The empirical CDF of the finite values: (x_(i), i / n), i = 1..n, as a staircase.
fn ecdf(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let mut pts = Vec::with_capacity(2 * v.len());
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            break;
        }
        pts.push((*x, i as f64 / n));
        pts.push((*x, (i + 1) as f64 / n));
    }
    pts
}

/// Two panels (log x): the empirical CDFs of max |l - L| and of the end body's offset for the paper's
/// and the designed gains (`fresh`: ideal law, dashed; `sampled`: under the controller described by
/// `ctl`, solid; each [paper's, designed]); the percentile `q` marked on each curve (value in the
/// legend).
pub fn gain_distributions(
    fresh: &[GainStats; 2],
    sampled: &[GainStats],
    q: f64,
    ctl: &str,
    path: &Path,
) -> Result<(), PlotError> {
    let mut sets: Vec<Curve<'_>> = vec![
        ("paper's, ideal law".into(), &fresh[0], false, (0, 0, 0)),
        ("designed, ideal law".into(), &fresh[1], false, (200, 0, 0)),
    ];
    if let [a, b] = sampled {
        sets.push(("paper's, sampled".into(), a, true, (0, 0, 0)));
        sets.push(("designed, sampled".into(), b, true, (200, 0, 0)));
    }
    // the vertical axis runs to 1.3 so that the legend sits above the curves (which end at 1)
    let panels: [(&str, Pick); 2] = [
        ("max |l - L|, m", |s| &s.max_length_error),
        ("end body offset, m", |s| &s.end_body_offset),
    ];
    let figs: Vec<Figure> = panels
        .iter()
        .map(|(label, get)| {
            let mut f = Figure::new(
                format!("Empirical CDF of {label}, fresh sample; sampled: {ctl}"),
                *label,
                "fraction of runs",
            )
            .log_x(true)
            .y_range(0.0, 1.3)
            .legend(LegendPos::UpperLeft);
            for (name, st, sampled, col) in &sets {
                let v = get(st);
                let pq = tail_percentile(v, q);
                let n = v.len();
                let mut s = Series::new(
                    format!(
                        "{name} ({}, {n} runs): p{q} = {} m",
                        format_gains(st),
                        format_number(pq, 4)
                    ),
                    ecdf(v),
                )
                .color(col.0, col.1, col.2);
                if !sampled {
                    s = s.dash(Dash::Dashed).width(2);
                }
                f = f.series(s);
                if pq.is_finite() {
                    f = f.series(
                        Series::new("", [(pq, q / 100.0)])
                            .color(col.0, col.1, col.2)
                            .markers(if *sampled {
                                MarkerShape::Circle
                            } else {
                                MarkerShape::Square
                            })
                            .width(4)
                            .no_line(),
                    );
                }
            }
            f
        })
        .collect();
    save_grid(&figs, 1, path, (1400, 1300))
}

fn format_gains(s: &GainStats) -> String {
    format!("{}, {}", format_number(s.p_l, 4), format_number(s.p_v, 4))
}
