//! The design tools' figures: the stability map of law (24) and the family of relay solutions.

use super::{save, save_grid};
use crate::app::plot::{Dash, Figure, LegendPos, PlotError, Series};
use std::path::Path;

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
    // the paper's point as a labelled dot; the regions named by notes (text only)
    fig = fig
        .marker(marker.0, marker.1, "paper: a = b = 4")
        .note(a_hi * 0.75, b_top * 0.92, "two real negative eigenvalues")
        .note(
            a_hi * 0.75,
            b_top * 0.1,
            "asymptotically stable, oscillatory",
        )
        .note(
            maps.iter().map(|m| m.a_star).fold(f64::INFINITY, f64::min) * 0.5,
            b_top * 0.5,
            "unstable",
        )
        .x_range(0.0, a_hi)
        .y_range(0.0, b_top);
    save(&fig, path)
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
    save_grid(&[a, b], 2, path, (1800, 750))
}
