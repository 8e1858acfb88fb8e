//! The Python module `tether_deploy._core`: scenarios, runs, design tools and studies of the library,
//! with numpy results. The pure-Python package `tether_deploy` (python/tether_deploy/) re-exports it
//! and defines the exceptions; `__init__.pyi` documents the API for editors.
//!
//! Every computation runs without the GIL (`Python::detach`), so Python threads run in parallel; the
//! tables are the CSV texts the command line writes, made by the same library functions.

mod convert;
mod design;
mod errors;
mod progress;
mod runs;
mod scenario;
mod studies;
mod table;

use pyo3::prelude::*;

/// The compiled part of tether_deploy (import `tether_deploy`, not this module).
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<table::Table>()?;
    m.add_class::<runs::NominalResult>()?;
    m.add_class::<runs::ChainResult>()?;
    m.add_class::<studies::MonteCarloResult>()?;
    m.add_function(wrap_pyfunction!(scenario::load, m)?)?;
    m.add_function(wrap_pyfunction!(table::read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_nominal, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_chain, m)?)?;
    m.add_function(wrap_pyfunction!(runs::ve_curves_fn, m)?)?;
    m.add_function(wrap_pyfunction!(runs::rust_nominal_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(design::a_star, m)?)?;
    m.add_function(wrap_pyfunction!(design::b_star, m)?)?;
    m.add_function(wrap_pyfunction!(design::eigenvalues, m)?)?;
    m.add_function(wrap_pyfunction!(design::stability_map, m)?)?;
    m.add_function(wrap_pyfunction!(design::stability, m)?)?;
    m.add_function(wrap_pyfunction!(design::relay_bvp, m)?)?;
    m.add_function(wrap_pyfunction!(design::relay_end_state, m)?)?;
    m.add_function(wrap_pyfunction!(design::tune, m)?)?;
    m.add_function(wrap_pyfunction!(design::evaluate_gains, m)?)?;
    m.add_function(wrap_pyfunction!(studies::convergence, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(studies::monte_carlo_shard, m)?)?;
    m.add_function(wrap_pyfunction!(studies::merge, m)?)?;
    m.add_function(wrap_pyfunction!(studies::code_version, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
