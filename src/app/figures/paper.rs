//! The paper's figures 2 to 5: trajectories, v_e / m2, the relay law's release rate, the chain model's
//! end body.

use super::{save, save_grid};
use crate::app::nominal::{body_positions, NominalResult};
use crate::app::plot::{Dash, Figure, LegendPos, PlotError, Series};
use crate::control::program::NominalProgram;
use std::path::Path;

/// Points of body `body` (1 or 2) relative to the centre of mass along a program, `n + 1` samples:
/// (along-track, local vertical) in km.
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
    save(&fig, path)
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
    save(&fig, path)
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
    save_grid(&[a, b], 2, path, (1800, 750))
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
    save(&fig, path)
}
