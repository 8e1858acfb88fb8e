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
    omega: f64,
    path: &Path,
) -> Result<(), PlotError> {
    use crate::chain::output::{end_body_relative, nominal_end_body_relative};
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
                let b = end_body_relative(s, omega);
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
