//! The figures, drawn from computed results (this module never calls a solver), in four rooms:
//! [`paper`] (Figs. 2-5 of the paper), [`design`] (the stability map of law (24), the family of relay
//! solutions), [`tuning`] (the tuning contour) and [`studies`] (convergence, work-precision, sweeps,
//! Monte Carlo).
//!
//! Every function renders with [`crate::app::plot`] and writes the PNG atomically through
//! [`crate::app::io::write_atomic`] (the commands also stage it in a `FileSet`).

use crate::app::io::{write_atomic, WriteError};
use crate::app::plot::{render_grid_png, render_png, Figure, PlotError};
use std::path::Path;

pub mod controller;
pub mod design;
pub mod gains;
pub mod mission;
pub mod paper;
pub mod studies;
pub mod tuning;

pub use controller::{controller_delays, controller_history, controller_periods};
pub use design::{relay_family, stability_map};
pub use gains::gain_distributions;
pub use paper::{fig2, fig3, fig4, fig5};
pub use studies::{convergence, monte_carlo, sweep, work_precision};
pub use tuning::tune_contour;

/// Colours of the cases in the studies' figures: black, red, blue, green, brown, purple, teal (seven,
/// so that the work-precision study's seven methods each have their own).
const PALETTE: [(u8, u8, u8); 7] = [
    (0, 0, 0),
    (200, 0, 0),
    (0, 90, 200),
    (0, 150, 60),
    (160, 90, 0),
    (130, 0, 160),
    (0, 150, 160),
];

/// A failed write as the plot error it is reported as.
fn write_error(e: WriteError) -> PlotError {
    PlotError::Io {
        path: e.path,
        source: e.source,
    }
}

/// Renders `fig` and writes it to `path` atomically.
fn save(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    write_atomic(path, &render_png(fig)?).map_err(write_error)
}

/// Renders `figs` as panels (`cols` per row, `size` px in all) and writes them to `path` atomically.
fn save_grid(figs: &[Figure], cols: usize, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    write_atomic(path, &render_grid_png(figs, cols, size)?).map_err(write_error)
}
