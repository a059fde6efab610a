//! The native module `tandem._tandem` of the Python package `tandem`: models, beliefs,
//! solvers, policies and the simulator of the tandem crates, with numpy arrays in and out.
//! The package's `__init__.py` re-exports it; `_tandem.pyi` types it.
//!
//! Errors reach Python as `tandem.Error` with the command line's messages; the GIL is
//! released while anything long runs (parsing, building, solving, simulating).

mod arrays;
mod belief;
mod env;
mod error;
mod load;
mod model;
mod policy;
mod report;
mod robot;
mod run;
mod simulate;
mod solve;

use pyo3::prelude::*;
use tandem_model::Scenario;

use crate::error::error;

/// The names of the embedded scenarios: `paper` (the paper's setting, `grid-5`), then
/// `grid-3` ... `grid-12`.
#[pyfunction]
fn scenarios() -> Vec<String> {
    Scenario::embedded_names()
}

/// The TOML text of an embedded scenario: a starting point for a scenario file of one's
/// own (`tandem scenario NAME` prints the same).
#[pyfunction]
fn scenario(name: &str) -> PyResult<String> {
    Scenario::embedded(name)
        .map(|s| s.to_toml())
        .map_err(|e| error(e.to_string()))
}

/// The solver catalog: for each solver (in `tandem solvers`' order) its name, what it is,
/// the keyword settings `tandem.solve` takes for it (beside `max_iterations`,
/// `time_limit`, `max_memory` and `threads`, which every solver takes). `tandem.solve`
/// also takes the aliases of `tandem solvers` (`"online"` for `"belief-tree"`).
#[pyfunction]
fn solvers() -> Vec<(String, String, Vec<String>)> {
    use tandem_solvers::SolverKind;
    SolverKind::NAMES
        .iter()
        .filter_map(|&name| SolverKind::from_name(name).map(|k| (name, k)))
        .map(|(name, kind)| {
            let settings = kind
                .settings()
                .iter()
                .map(|s| s.name().replace('-', "_"))
                .collect();
            (name.to_string(), kind.description().to_string(), settings)
        })
        .collect()
}

/// The native part of the `tandem` package.
#[pymodule]
#[pyo3(name = "_tandem")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // An episode's metrics by name, in order (tandem_sim's one list), for tandem.sweep.
    m.add("_METRICS", tandem_sim::EpisodeMetrics::NAMES.to_vec())?;
    m.add("Error", py.get_type::<error::Error>())?;
    m.add("Interrupted", py.get_type::<error::Interrupted>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::Csr>()?;
    m.add_class::<belief::Belief>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<report::Report>()?;
    m.add_class::<simulate::Metric>()?;
    m.add_class::<simulate::Simulation>()?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::Cancel>()?;
    m.add_class::<env::Env>()?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(model::_restore_model, m)?)?;
    m.add_function(wrap_pyfunction!(policy::_restore_policy, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_py, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_restore_robot, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_stat, m)?)?;
    m.add_function(wrap_pyfunction!(robot::_read_text, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(solvers, m)?)?;
    m.add_function(wrap_pyfunction!(scenario, m)?)?;
    Ok(())
}
