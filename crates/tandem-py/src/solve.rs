//! `tandem.solve` and `tandem.Report`: every solver of the catalog by name, its settings as
//! keyword arguments mapped onto the [`SolverSpec`] as `tandem solve` maps its flags, run
//! off the GIL within a [`Budget`] whose interrupt flag Ctrl-C sets.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use tandem_solvers::{
    Budget, Problem, Report as RustReport, SolverError, SolverKind, SolverSpec, Sweep, Target,
    TerminationReason,
};

use crate::error::{error, interrupted};
use crate::model::{Model, max_bytes};
use crate::policy::{Acting, Policy};
use crate::run::interruptible;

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

/// The kebab-case name of a termination, as `tandem solve --json` writes it.
fn termination_name(t: TerminationReason) -> String {
    match t {
        TerminationReason::Converged => "converged",
        TerminationReason::IterationLimit => "iteration-limit",
        TerminationReason::TimeLimit => "time-limit",
        TerminationReason::Interrupted => "interrupted",
        TerminationReason::MemoryLimit => "memory-limit",
        TerminationReason::Online => "online",
        // A reason added to the library after this binding: its words, not a guess.
        other => return other.to_string(),
    }
    .to_string()
}

impl From<&RustReport> for Report {
    fn from(r: &RustReport) -> Report {
        Report {
            solver: r.solver.clone(),
            termination: termination_name(r.termination),
            iterations: r.iterations,
            residual: r.residual,
            target_kind: match r.target {
                Target::Residual(_) => "residual",
                Target::Gap(_) => "gap",
                Target::RelativeGap(_) => "relative-gap",
            }
            .to_string(),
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

/// The keyword settings of `solve`, each applying to some solvers only.
pub struct Settings<'a, 'py> {
    /// The residual target.
    pub epsilon: Option<f64>,
    /// The gap target of the search: a number, or a string ending in `%`.
    pub target_gap: Option<&'a Bound<'py, PyAny>>,
    /// The iteration cap.
    pub max_iterations: Option<u64>,
    /// The sweep order: "gauss-seidel" or "jacobi".
    pub sweep: Option<String>,
    /// The belief-MDP's resolution.
    pub resolution: Option<u32>,
    /// Belief points of PBVI and Perseus.
    pub points: Option<usize>,
    /// The seed of PBVI, Perseus and POMCP.
    pub seed: Option<u64>,
    /// POMCP's simulations per decision.
    pub simulations: Option<u32>,
    /// POMCP's particles.
    pub particles: Option<u32>,
    /// POMCP's depth.
    pub depth: Option<u32>,
    /// POMCP's rollout depth.
    pub rollout_depth: Option<u32>,
    /// POMCP's exploration constant.
    pub exploration: Option<f64>,
}

/// A setting given to a solver it does not apply to.
fn not_for(setting: &str, applies: &str, solver: &str) -> PyErr {
    error(format!(
        "{setting}= applies to {applies} only, not to {solver}"
    ))
}

fn at_least_one(setting: &str, value: Option<u64>) -> PyResult<()> {
    if value == Some(0) {
        return Err(error(format!("{setting} must be at least 1")));
    }
    Ok(())
}

/// A gap target: a number at least 0, or a percentage of the lower bound as "1%".
fn target_gap(arg: &Bound<'_, PyAny>) -> PyResult<Target> {
    let bad = |s: &str| {
        error(format!(
            "`{s}` is not a gap: give a number at least 0, like 1e-3, or a percentage, like \"1%\""
        ))
    };
    let (value, relative) = if let Ok(s) = arg.cast::<PyString>() {
        let s = s.to_cow()?;
        let t = s.trim();
        match t.strip_suffix('%') {
            Some(n) => (n.trim().parse::<f64>().map_err(|_| bad(&s))?, true),
            None => (t.parse::<f64>().map_err(|_| bad(&s))?, false),
        }
    } else {
        let v: f64 = arg.extract().map_err(|_| bad(&arg.to_string()))?;
        (v, false)
    };
    if !(value.is_finite() && value >= 0.0) {
        return Err(bad(&arg.to_string()));
    }
    Ok(if relative {
        Target::RelativeGap(value / 100.0)
    } else {
        Target::Gap(value)
    })
}

/// The specification the settings describe: the named solver with its defaults, then each
/// setting applied where `tandem solve` applies the flag of the same name.
pub fn spec_from_settings(solver: &str, s: &Settings<'_, '_>) -> PyResult<SolverSpec> {
    let mut spec: SolverSpec = solver
        .parse()
        .map_err(|e: tandem_solvers::UnknownSolver| error(e.to_string()))?;
    let name = spec.name();
    at_least_one("points", s.points.map(|p| p as u64))?;
    at_least_one("simulations", s.simulations.map(u64::from))?;
    at_least_one("particles", s.particles.map(u64::from))?;
    at_least_one("depth", s.depth.map(u64::from))?;
    at_least_one("resolution", s.resolution.map(u64::from))?;
    if let Some(sweep) = &s.sweep {
        let sweep = match sweep.as_str() {
            "gauss-seidel" => Sweep::GaussSeidel,
            "jacobi" => Sweep::Jacobi,
            other => {
                return Err(error(format!(
                    "unknown sweep `{other}` (use gauss-seidel or jacobi)"
                )));
            }
        };
        match spec.solver.sweep_mut() {
            Some(slot) => *slot = sweep,
            None => {
                return Err(not_for(
                    "sweep",
                    "the value-iteration solvers (qmdp, mmdp, belief-mdp, fib, blind, \
                     value-iteration)",
                    name,
                ));
            }
        }
    }
    if let Some(m) = s.resolution {
        match &mut spec.solver {
            SolverKind::BeliefMdp(c) => c.resolution = m,
            _ => return Err(not_for("resolution", "belief-mdp", name)),
        }
    }
    if let Some(seed) = s.seed {
        match &mut spec.solver {
            SolverKind::Pbvi(c) => c.seed = seed,
            SolverKind::Perseus(c) => c.seed = seed,
            SolverKind::Pomcp(p) => p.seed = seed,
            _ => return Err(not_for("seed", "pbvi, perseus and pomcp", name)),
        }
    }
    if let Some(points) = s.points {
        match &mut spec.solver {
            SolverKind::Pbvi(c) => c.max_points = points,
            SolverKind::Perseus(c) => c.points = points,
            _ => return Err(not_for("points", "pbvi and perseus", name)),
        }
    }
    let pomcp_settings = [
        ("simulations", s.simulations.is_some()),
        ("particles", s.particles.is_some()),
        ("depth", s.depth.is_some()),
        ("rollout_depth", s.rollout_depth.is_some()),
        ("exploration", s.exploration.is_some()),
    ];
    match &mut spec.solver {
        SolverKind::Pomcp(p) => {
            if let Some(n) = s.simulations {
                p.simulations = n;
            }
            p.particles = s.particles;
            p.depth = s.depth;
            p.rollout_depth = s.rollout_depth;
            if let Some(c) = s.exploration {
                if !(c.is_finite() && c >= 0.0) {
                    return Err(error(format!(
                        "exploration={c}: the exploration constant must be a finite number at \
                         least 0"
                    )));
                }
                p.exploration = Some(c);
            }
        }
        _ => {
            if let Some((setting, _)) = pomcp_settings.iter().find(|(_, given)| *given) {
                return Err(not_for(setting, "pomcp", name));
            }
        }
    }
    match (spec.solver.measures_gap(), s.target_gap, s.epsilon) {
        (true, Some(g), _) => spec = spec.with_target(target_gap(g)?),
        (true, None, Some(_)) => {
            return Err(error(format!(
                "epsilon= is the residual target of the solvers that converge on a residual; \
                 {name} converges on its bound gap: give target_gap="
            )));
        }
        (true, None, None) => {}
        (false, Some(_), _) => return Err(not_for("target_gap", "sarsop", name)),
        (false, None, Some(e)) => {
            if !(e.is_finite() && e >= 0.0) {
                return Err(error(format!(
                    "epsilon={e}: the residual target must be a finite number at least 0"
                )));
            }
            spec = spec.with_target(Target::Residual(e));
        }
        (false, None, None) => {}
    }
    if let Some(n) = s.max_iterations {
        spec = spec.max_iterations(n);
    }
    Ok(spec)
}

/// Values above this would lose all precision (and sums of them overflow): the command
/// line's limit.
const MAX_VALUE: f64 = 1e300;

/// Refuses a model whose discounted values could overflow, as `tandem solve` does.
fn check_values(model: &Model) -> PyResult<()> {
    let m = &model.momdp;
    let bound = m.value_bound();
    if m.discount() < 1.0 && bound > MAX_VALUE {
        let (lo, hi) = m.reward_range();
        let size = if bound.is_finite() {
            format!("up to {bound:e}")
        } else {
            "beyond the range of floating point".to_string()
        };
        return Err(error(format!(
            "{}: rewards as large as {:e} with discount {} give values {size}, too large to \
             compute with (scale the rewards down)",
            model.label,
            lo.abs().max(hi.abs()),
            m.discount(),
        )));
    }
    Ok(())
}

/// Solves `model` with `solver` (any of tandem's: "qmdp", "mmdp", "belief-mdp", "fib",
/// "blind", "pbvi", "perseus", "sarsop", "exact", "pomcp", "value-iteration") and returns
/// the `Policy`, whose `report` says what the run computed. Settings are those of `tandem
/// solve`, each refused by a solver it does not apply to: `epsilon` (the residual target,
/// 1e-6 by default), `target_gap` (sarsop: a gap, or a percentage of the lower bound as
/// "1%"; 1e-3 by default), `max_iterations`, `time_limit` (seconds), `max_memory` (bytes
/// or "8G": what a belief grid, or what pbvi, perseus and sarsop grow, may take),
/// `threads` (for parallel sweeps), `sweep` ("gauss-seidel" or "jacobi"), `resolution`
/// (belief-mdp), `points` and `seed` (pbvi, perseus), `simulations`, `particles`, `depth`,
/// `rollout_depth`, `exploration` and `seed` (pomcp).
///
/// The GIL is released while it runs. Ctrl-C stops the solver within a second and raises
/// `tandem.Interrupted` (a `KeyboardInterrupt`) whose `partial` attribute is the best
/// policy so far (None if it was still setting up), with termination "interrupted".
#[pyfunction]
#[pyo3(signature = (model, solver = "qmdp", *, epsilon = None, target_gap = None, max_iterations = None, time_limit = None, max_memory = None, threads = None, sweep = None, resolution = None, points = None, seed = None, simulations = None, particles = None, depth = None, rollout_depth = None, exploration = None))]
#[allow(clippy::too_many_arguments)]
pub fn solve(
    py: Python<'_>,
    model: Bound<'_, Model>,
    solver: &str,
    epsilon: Option<f64>,
    target_gap: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<u64>,
    time_limit: Option<f64>,
    max_memory: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
    sweep: Option<String>,
    resolution: Option<u32>,
    points: Option<usize>,
    seed: Option<u64>,
    simulations: Option<u32>,
    particles: Option<u32>,
    depth: Option<u32>,
    rollout_depth: Option<u32>,
    exploration: Option<f64>,
) -> PyResult<Policy> {
    let settings = Settings {
        epsilon,
        target_gap,
        max_iterations,
        sweep,
        resolution,
        points,
        seed,
        simulations,
        particles,
        depth,
        rollout_depth,
        exploration,
    };
    let spec = spec_from_settings(solver, &settings)?;
    let m = model.get();
    check_values(m)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let limit = max_bytes(max_memory)?;
    let mut budget = Budget::unlimited()
        .with_interrupt(Arc::clone(&interrupt))
        .with_memory_limit(usize::try_from(limit).unwrap_or(usize::MAX));
    if let Some(s) = time_limit {
        let limit = Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| {
                error(format!(
                    "time_limit={s}: the time limit must be a positive number of seconds"
                ))
            })?;
        budget = budget.with_time_limit(limit);
    }
    let mut problem = Problem::new(Arc::clone(&m.momdp));
    if matches!(spec.solver, SolverKind::Mmdp { .. }) {
        let Some(domain) = &m.domain else {
            return Err(error(format!(
                "mmdp needs a scenario (it plans joint actions of the robot and the human); {} \
                 is a plain POMDP",
                m.label
            )));
        };
        let domain = Arc::clone(domain);
        problem = problem.with_joint(py.detach(|| domain.joint_mdp()));
    }
    let pool = match threads {
        None => None,
        Some(0) => return Err(error("threads must be at least 1")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| error(format!("cannot start the worker threads: {e}")))?,
        ),
    };
    let finished = interruptible(py, &interrupt, || {
        let run = || tandem_solvers::solve(&spec, &problem, &budget, |_| {});
        match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        }
    })?;
    let solved = match finished.value {
        Ok(solved) => solved,
        Err(SolverError::Stopped { .. }) if finished.signal.is_some() => {
            // Stopped while setting up: there is nothing to keep.
            let signal = finished.signal.expect("checked");
            if signal.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                return Err(interrupted(
                    py,
                    &format!(
                        "interrupted while {} was setting up: no policy yet",
                        spec.name()
                    ),
                    py.None().into_bound(py),
                ));
            }
            return Err(signal);
        }
        Err(e) => return Err(error(e.to_string())),
    };
    let report = Py::new(py, Report::from(&solved.report))?;
    let policy = Policy::new(
        model.clone().unbind(),
        Acting::Tandem {
            spec: solved.spec,
            policy: solved.policy,
        },
        solved.report.solver.clone(),
        Some(report),
    );
    match finished.signal {
        None => Ok(policy),
        Some(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => {
            let partial = Bound::new(py, policy)?;
            Err(interrupted(
                py,
                "interrupted: the best policy so far is in e.partial",
                partial.into_any(),
            ))
        }
        Some(other) => Err(other),
    }
}
