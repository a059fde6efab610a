//! `tandem.Report`: what a solve computed and why it stopped, with the keys of `tandem solve
//! --json` (`tandem-io`'s `report_json`; `test_solve.py` holds `to_dict` to the same keys).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use tandem_solvers::Report as RustReport;

/// What a solve computed and why it stopped (the fields of `tandem solve --json`).
#[pyclass(module = "tandem", frozen, get_all, eq)]
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The solver's name.
    solver: String,
    /// Why it stopped: "converged", "iteration-limit", "time-limit", "interrupted",
    /// "memory-limit" or "online" (POMCP, which plans at every decision).
    termination: String,
    /// Iterations completed (sweeps, stages, trials).
    iterations: u64,
    /// The residual of the last iteration, for the solvers that measure one.
    residual: Option<f64>,
    /// What the run stopped at: "residual", "gap" or "relative-gap".
    target_kind: String,
    /// The target's number.
    target: f64,
    /// Wall time in seconds, set-up included.
    seconds: f64,
    /// The policy's value at the initial belief.
    value_b0: f64,
    /// A guaranteed lower bound at b0, for the bounded solvers.
    lower_b0: Option<f64>,
    /// A guaranteed upper bound at b0, for the bounded solvers.
    upper_b0: Option<f64>,
    /// upper_b0 - lower_b0, where the solver keeps both.
    gap_b0: Option<f64>,
    /// The belief grid's vertices, for the belief-MDP.
    grid_vertices: Option<usize>,
}

impl From<&RustReport> for Report {
    fn from(r: &RustReport) -> Report {
        Report {
            solver: r.solver.clone(),
            termination: r.termination.as_str().to_string(),
            iterations: r.iterations,
            residual: r.residual,
            target_kind: tandem_io::target_kind(r.target).to_string(),
            target: r.target.value(),
            seconds: r.elapsed_seconds,
            value_b0: r.value_b0,
            lower_b0: r.lower_b0,
            upper_b0: r.upper_b0,
            gap_b0: r.gap_b0,
            grid_vertices: r.grid_vertices,
        }
    }
}

#[pymethods]
impl Report {
    /// The report as a dict, with the keys of `tandem solve --json` (`seconds`,
    /// `residual_target` for the target's number).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("solver", &self.solver)?;
        d.set_item("termination", &self.termination)?;
        d.set_item("iterations", self.iterations)?;
        d.set_item("residual", self.residual)?;
        d.set_item("residual_target", self.target)?;
        d.set_item("target_kind", &self.target_kind)?;
        d.set_item("seconds", self.seconds)?;
        d.set_item("value_b0", self.value_b0)?;
        d.set_item("lower_b0", self.lower_b0)?;
        d.set_item("upper_b0", self.upper_b0)?;
        d.set_item("gap_b0", self.gap_b0)?;
        d.set_item("grid_vertices", self.grid_vertices)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let opt = |v: Option<f64>| v.map_or("None".to_string(), |v| v.to_string());
        format!(
            "Report(solver={:?}, termination={:?}, iterations={}, residual={}, \
             target_kind={:?}, target={}, seconds={}, value_b0={}, lower_b0={}, upper_b0={}, \
             gap_b0={}, grid_vertices={})",
            self.solver,
            self.termination,
            self.iterations,
            opt(self.residual),
            self.target_kind,
            self.target,
            self.seconds,
            self.value_b0,
            opt(self.lower_b0),
            opt(self.upper_b0),
            opt(self.gap_b0),
            self.grid_vertices
                .map_or("None".to_string(), |v| v.to_string()),
        )
    }
}
