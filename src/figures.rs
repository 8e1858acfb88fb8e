//! The paper's figures, drawn from computed results (this module never calls a solver).

use crate::cases::{body_positions, NominalResult};
use crate::control::program::NominalProgram;
use crate::plots::{render, render_grid, Dash, Figure, LegendPos, PlotError, Series};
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
pub fn fig3(curves: &[crate::cases::Curve], path: &Path) -> Result<(), PlotError> {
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
