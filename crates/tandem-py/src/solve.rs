//! `tandem.solve` and `tandem.Report`: every solver of the catalog by name, its settings as
//! keyword arguments mapped onto the [`SolverSpec`] as `tandem solve` maps its flags, run
//! off the GIL within a [`Budget`] whose interrupt flag Ctrl-C sets.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use pyo3::prelude::*;
use pyo3::types::PyString;
use tandem_solvers::{Budget, Settings, SettingsError, SolverSpec, Spelling, Target};

use crate::error::{Failure, error, interrupted};
use crate::load::max_bytes;
use crate::model::Model;
use crate::policy::{Acting, Policy};
use crate::report::Report;
use crate::run::interruptible;

/// An integer keyword argument: refused, naming the keyword, when it is not a whole number
/// (a bool is not one) or is out of `T`'s range; so that `points=-1` says which argument is
/// wrong rather than raising an `OverflowError` that does not.
pub fn whole<T: TryFrom<i128>>(name: &str, arg: Option<&Bound<'_, PyAny>>) -> PyResult<Option<T>> {
    let Some(arg) = arg else {
        return Ok(None);
    };
    let bad = |what: String| error(format!("{name}={what}: must be a whole number at least 0"));
    if arg.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad(arg.to_string()));
    }
    let n: i128 = arg
        .extract()
        .map_err(|_| bad(arg.repr().map_or_else(|_| "?".into(), |r| r.to_string())))?;
    T::try_from(n).map(Some).map_err(|_| {
        error(format!(
            "{name}={n}: out of range (a whole number at least 0, at most {})",
            max_of::<T>()
        ))
    })
}

/// The largest `T` an `i128` converts to, for messages.
fn max_of<T: TryFrom<i128>>() -> i128 {
    // The largest power of two less one that converts; integer types' maxima are of this form.
    (0..127)
        .rev()
        .map(|k| (1i128 << k) - 1 + (1i128 << k))
        .find(|&m| T::try_from(m).is_ok())
        .unwrap_or(0)
}

/// A string keyword argument parsed by `parse` (the catalog's readers).
pub(crate) fn text<T>(
    arg: Option<&Bound<'_, PyAny>>,
    parse: impl Fn(&str) -> Result<T, SettingsError>,
) -> PyResult<Option<T>> {
    let Some(arg) = arg else {
        return Ok(None);
    };
    let s: String = arg.str()?.to_string();
    parse(&s).map(Some).map_err(settings_error)
}

/// A settings error in Python's spelling.
pub(crate) fn settings_error(e: SettingsError) -> PyErr {
    error(e.message(Spelling::Keyword))
}

/// A gap target: a number at least 0, or a string: a number, or a percentage of the lower
/// bound as "1%".
pub(crate) fn target_gap(arg: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Target>> {
    let Some(arg) = arg else {
        return Ok(None);
    };
    let given = if let Ok(s) = arg.cast::<PyString>() {
        s.to_cow()?.into_owned()
    } else if arg.is_instance_of::<pyo3::types::PyBool>() {
        arg.to_string()
    } else {
        match arg.extract::<f64>() {
            Ok(v) => v.to_string(),
            Err(_) => arg.to_string(),
        }
    };
    tandem_solvers::parse_target_gap(&given)
        .map(Some)
        .map_err(settings_error)
}

/// Solves `model` with `solver` (any of tandem's: "qmdp", "mmdp", "belief-mdp", "fib",
/// "blind", "pbvi", "perseus", "sarsop", "exact", "pomcp", "belief-tree" (alias "online"),
/// "value-iteration") and returns the `Policy`, whose `report` says what the run computed.
/// Settings are those of `tandem solve`, each refused by a solver it does not apply to:
/// `epsilon` (the residual target, 1e-6 by default), `target_gap` (sarsop: a gap, or a percentage of the lower bound as
/// "1%"; 1e-3 by default), `max_iterations`, `time_limit` (seconds), `max_memory` (bytes
/// or "8G": what a belief grid, or what pbvi, perseus and sarsop grow, may take),
/// `threads` (for parallel sweeps), `sweep` ("gauss-seidel" or "jacobi"), `resolution`
/// (belief-mdp), `points` and `seed` (pbvi, perseus), `simulations`, `particles`, `depth`,
/// `rollout_depth`, `exploration` and `seed` (pomcp; all but `particles` also belief-tree,
/// whose `exploration` is a fraction of the reward range).
///
/// The GIL is released while it runs. Ctrl-C stops the solver within a second and raises
/// `tandem.Interrupted` (a `KeyboardInterrupt`) whose `partial` attribute is the best
/// policy so far (None if it was still setting up), with termination "interrupted".
#[pyfunction]
#[pyo3(signature = (model, solver = "qmdp", *, epsilon = None, target_gap = None, max_iterations = None, time_limit = None, max_memory = None, threads = None, sweep = None, resolution = None, points = None, seed = None, upper = None, simulations = None, time_per_step = None, particles = None, depth = None, rollout_depth = None, rollout = None, exploration = None, decision_memory = None))]
#[allow(clippy::too_many_arguments)]
pub fn solve(
    py: Python<'_>,
    model: Bound<'_, Model>,
    solver: &str,
    epsilon: Option<f64>,
    target_gap: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    time_limit: Option<f64>,
    max_memory: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
    sweep: Option<&Bound<'_, PyAny>>,
    resolution: Option<&Bound<'_, PyAny>>,
    points: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    upper: Option<&Bound<'_, PyAny>>,
    simulations: Option<&Bound<'_, PyAny>>,
    time_per_step: Option<&Bound<'_, PyAny>>,
    particles: Option<&Bound<'_, PyAny>>,
    depth: Option<&Bound<'_, PyAny>>,
    rollout_depth: Option<&Bound<'_, PyAny>>,
    rollout: Option<&Bound<'_, PyAny>>,
    exploration: Option<f64>,
    decision_memory: Option<&Bound<'_, PyAny>>,
) -> PyResult<Policy> {
    let settings = Settings {
        epsilon,
        target_gap: self::target_gap(target_gap)?,
        max_iterations: whole("max_iterations", max_iterations)?,
        sweep: text(sweep, tandem_solvers::parse_sweep)?,
        resolution: whole("resolution", resolution)?,
        seed: whole("seed", seed)?,
        points: whole("points", points)?,
        upper: text(upper, tandem_solvers::parse_upper)?,
        simulations: whole("simulations", simulations)?,
        time_per_step: whole("time_per_step", time_per_step)?,
        particles: whole("particles", particles)?,
        depth: whole("depth", depth)?,
        rollout_depth: whole("rollout_depth", rollout_depth)?,
        rollout: text(rollout, tandem_solvers::parse_rollout)?,
        exploration,
        decision_memory: match decision_memory {
            None => None,
            Some(arg) if arg.cast::<PyString>().is_ok() => {
                text(Some(arg), tandem_solvers::parse_decision_memory)?
            }
            Some(arg) => whole("decision_memory", Some(arg))?,
        },
    };
    let spec = SolverSpec::from_settings(solver, &settings).map_err(settings_error)?;
    let m = model.get();
    let io = m.io_model();
    tandem_io::check_values(&io).map_err(Failure::from)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let limit = max_bytes(max_memory)?;
    let mut budget = Budget::unlimited()
        .with_interrupt(Arc::clone(&interrupt))
        .with_memory_limit(usize::try_from(limit).unwrap_or(usize::MAX));
    if let Some(s) = time_limit {
        budget = budget
            .with_time_limit(tandem_io::time_limit(s, Spelling::Keyword).map_err(Failure::from)?);
    }
    let threads = match whole::<u64>("threads", threads)? {
        None => None,
        Some(n) => Some(tandem_io::threads(n, Spelling::Keyword).map_err(Failure::from)?),
    };
    let pool = tandem_io::thread_pool(threads).map_err(Failure::from)?;
    let finished = interruptible(py, &interrupt, || {
        let run = || tandem_io::solve_model(&io, &spec, &budget, Spelling::Keyword, |_| {});
        match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        }
    })?;
    let solved = match finished.value {
        Ok(solved) => solved,
        Err(e) if finished.signal.is_some() && e.kind == tandem_io::ErrorKind::Interrupted => {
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
        Err(e) => return Err(Failure::from(e).into()),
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
