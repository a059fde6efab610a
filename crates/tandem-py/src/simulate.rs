//! `tandem.simulate`: batches of episodes through `tandem-sim`'s `run_batch`, called exactly
//! as `tandem simulate` calls it (the same worlds, horizon and seed), so that the numbers
//! are the command line's; the GIL released, Ctrl-C keeping the finished episodes.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use tandem_humans::HumanKind;
use tandem_pomdp::Policy;
use tandem_sim::{
    BatchConfig, BatchResult, DomainWorld, EpisodeMetrics, ModelWorld, Stat, run_batch,
};
use tandem_solvers::{Budget, SolvedPolicy};

use crate::error::{error, interrupted};
use crate::model::Model;
use crate::policy::Acting;
use crate::run::interruptible;

/// One metric of a batch: its mean, standard deviation and 95% interval of the mean.
#[pyclass(module = "tandem", frozen, get_all, eq)]
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// The mean over the episodes.
    mean: f64,
    /// The sample standard deviation (0 for one episode).
    std: f64,
    /// The normal 95% interval of the mean, mean ± 1.96 std / √n.
    ci95: (f64, f64),
}

#[pymethods]
impl Metric {
    /// A metric from its numbers.
    #[new]
    fn new(mean: f64, std: f64, ci95: (f64, f64)) -> Metric {
        Metric { mean, std, ci95 }
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let m = slf.get();
        let args = (m.mean, m.std, m.ci95).into_pyobject(slf.py())?;
        Ok((slf.get_type().into_any(), args))
    }

    fn __repr__(&self) -> String {
        format!(
            "Metric(mean={}, std={}, ci95=({}, {}))",
            self.mean, self.std, self.ci95.0, self.ci95.1
        )
    }

    /// The metric as `tandem simulate --json` writes it: `{"mean", "std", "ci95"}`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("mean", self.mean)?;
        d.set_item("std", self.std)?;
        d.set_item("ci95", vec![self.ci95.0, self.ci95.1])?;
        Ok(d)
    }
}

impl From<&Stat> for Metric {
    fn from(s: &Stat) -> Metric {
        Metric {
            mean: s.mean,
            std: s.std,
            ci95: (s.ci95[0], s.ci95[1]),
        }
    }
}

/// The result of `tandem.simulate`: what was run and every metric with its interval, the
/// fields of `tandem simulate --json`.
#[pyclass(module = "tandem", frozen, get_all)]
pub struct Simulation {
    /// The model's name.
    model: String,
    /// The solver of the policy.
    solver: String,
    /// The human (`none` for a model without one).
    human: String,
    /// Episodes finished.
    episodes: usize,
    /// Episodes asked for.
    requested_episodes: u64,
    /// Whether Ctrl-C stopped the batch before every episode finished.
    partial: bool,
    /// The batch seed.
    seed: u64,
    /// The cut-off of each episode, in steps.
    horizon: u32,
    /// Each metric by name (`steps`, `discounted_return`, `total_return`, `conflicts`,
    /// `collisions`, `human_blocked`, `took_intended`, `bumps`, `robot_deliveries`,
    /// `human_deliveries`, `completed`), in that order.
    metrics: Py<PyDict>,
    /// The finished episodes' own metrics (index order): name -> numpy array.
    per_episode: Py<PyDict>,
}

#[pymethods]
impl Simulation {
    /// A result from its fields (what unpickling calls; `tandem.simulate` makes them).
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: String,
        solver: String,
        human: String,
        episodes: usize,
        requested_episodes: u64,
        partial: bool,
        seed: u64,
        horizon: u32,
        metrics: Py<PyDict>,
        per_episode: Py<PyDict>,
    ) -> Simulation {
        Simulation {
            model,
            solver,
            human,
            episodes,
            requested_episodes,
            partial,
            seed,
            horizon,
            metrics,
            per_episode,
        }
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let s = slf.get();
        let args = (
            s.model.as_str(),
            s.solver.as_str(),
            s.human.as_str(),
            s.episodes,
            s.requested_episodes,
            s.partial,
            s.seed,
            s.horizon,
            s.metrics.clone_ref(py),
            s.per_episode.clone_ref(py),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }

    /// The result as `tandem simulate --json` writes it (without `policy`, the file name).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("model", &self.model)?;
        d.set_item("solver", &self.solver)?;
        d.set_item("human", &self.human)?;
        d.set_item("episodes", self.episodes)?;
        d.set_item("requested_episodes", self.requested_episodes)?;
        d.set_item("partial", self.partial)?;
        d.set_item("seed", self.seed)?;
        d.set_item("horizon", self.horizon)?;
        let metrics = PyDict::new(py);
        for (name, m) in self.metrics.bind(py).iter() {
            metrics.set_item(name, m.cast::<Metric>()?.get().to_dict(py)?)?;
        }
        d.set_item("metrics", metrics)?;
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let dr = match self.metrics.bind(py).get_item("discounted_return")? {
            Some(m) => Some(m.cast::<Metric>()?.get().mean),
            None => None,
        };
        Ok(format!(
            "<tandem.Simulation {}: {} episodes{} against {}, seed {}, discounted return {}>",
            self.model,
            self.episodes,
            if self.partial { " (partial)" } else { "" },
            self.human,
            self.seed,
            dr.map_or("-".to_string(), |v| format!("{v:.4}"))
        ))
    }
}

/// What a batch needs besides the model and the policy.
pub struct SimulateArgs {
    /// The human agent's name (scenarios only).
    pub human: Option<String>,
    /// Episodes to run.
    pub episodes: u64,
    /// The batch seed.
    pub seed: u64,
    /// The cut-off, or the model's default.
    pub horizon: Option<u32>,
    /// Worker threads, or rayon's global pool.
    pub threads: Option<usize>,
}

/// The horizon: the argument, the scenario's, or for a plain model the steps until γ^t
/// falls below 1e-3 (the command line's rule).
fn horizon(flag: Option<u32>, model: &Model) -> PyResult<u32> {
    if let Some(h) = flag {
        if h == 0 {
            return Err(error("horizon must be at least 1"));
        }
        return Ok(h);
    }
    match &model.domain {
        Some(d) => Ok(d.domain().scenario().horizon),
        None => {
            let g = model.momdp.discount();
            if g >= 1.0 {
                return Err(error(format!(
                    "{} is undiscounted: give horizon=",
                    model.label
                )));
            }
            if g <= 0.0 {
                return Ok(1);
            }
            Ok(((1e-3f64).ln() / g.ln()).ceil().max(1.0) as u32)
        }
    }
}

/// Checks `human` against the kind of model, as `--human` is checked.
fn human_for(model: &Model, human: Option<&str>) -> PyResult<Option<HumanKind>> {
    match (&model.domain, human) {
        (Some(_), None) => Err(error(
            "human= is required for a scenario: random, closest-first, model or fickle",
        )),
        (None, Some(_)) => Err(error(format!(
            "human= applies to scenarios only; {} is a plain POMDP with no human",
            model.label
        ))),
        (None, None) => Ok(None),
        (Some(_), Some(h)) => h
            .parse::<HumanKind>()
            .map(Some)
            .map_err(|e| error(e.to_string())),
    }
}

fn batch(
    model: &Model,
    policy: &dyn Policy,
    human: Option<HumanKind>,
    config: BatchConfig,
    interrupt: &AtomicBool,
) -> Result<BatchResult, tandem_sim::SimError> {
    let progress = |_: u64| {};
    match (&model.domain, human) {
        (Some(d), Some(h)) => run_batch(
            || DomainWorld::new(d, &model.momdp, h.build()),
            policy,
            config,
            &progress,
            Some(interrupt),
        ),
        _ => run_batch(
            || ModelWorld::new(&model.momdp),
            policy,
            config,
            &progress,
            Some(interrupt),
        ),
    }
}

/// Runs the batch off the GIL; Ctrl-C raises `tandem.Interrupted` whose `partial` is the
/// `Simulation` of the episodes finished.
pub fn simulate(
    py: Python<'_>,
    model: &Model,
    policy: &dyn Policy,
    solver: &str,
    args: SimulateArgs,
    interrupt: Arc<AtomicBool>,
) -> PyResult<Simulation> {
    let human = human_for(model, args.human.as_deref())?;
    let horizon = horizon(args.horizon, model)?;
    if args.episodes == 0 {
        return Err(error("episodes must be at least 1"));
    }
    let pool = match args.threads {
        None => None,
        Some(0) => return Err(error("threads must be at least 1")),
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| error(format!("cannot start the worker threads: {e}")))?,
        ),
    };
    let config = BatchConfig {
        episodes: args.episodes,
        seed: args.seed,
        horizon,
    };
    let flag = Arc::clone(&interrupt);
    let finished = interruptible(py, &interrupt, move || {
        let run = || batch(model, policy, human, config, &flag);
        match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        }
    })?;
    let result = finished.value.map_err(|e| error(e.to_string()))?;
    let human_name = human.map_or("none".to_string(), |h| h.to_string());
    let simulation = to_simulation(py, model, solver, &human_name, &args, horizon, &result)?;
    match finished.signal {
        None => Ok(simulation),
        Some(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => {
            let partial = Bound::new(py, simulation)?;
            Err(interrupted(
                py,
                &format!(
                    "interrupted: {} of {} episodes finished (in e.partial)",
                    result.summary.episodes, args.episodes
                ),
                partial.into_any(),
            ))
        }
        Some(other) => Err(other),
    }
}

fn to_simulation(
    py: Python<'_>,
    model: &Model,
    solver: &str,
    human: &str,
    args: &SimulateArgs,
    horizon: u32,
    result: &BatchResult,
) -> PyResult<Simulation> {
    let s = &result.summary;
    let metrics = PyDict::new(py);
    for (name, stat) in s.metrics() {
        metrics.set_item(name, Metric::from(stat))?;
    }
    let per_episode = PyDict::new(py);
    let named: Vec<_> = result.episodes.iter().map(|(_, m)| m.named()).collect();
    for (i, name) in EpisodeMetrics::NAMES.into_iter().enumerate() {
        let values: Vec<f64> = named.iter().map(|m| m[i].1.as_f64()).collect();
        per_episode.set_item(name, PyArray1::from_vec(py, values))?;
    }
    per_episode.set_item(
        "index",
        PyArray1::from_vec(py, result.episodes.iter().map(|(i, _)| *i).collect()),
    )?;
    Ok(Simulation {
        model: model.label.clone(),
        solver: solver.to_string(),
        human: human.to_string(),
        episodes: s.episodes,
        requested_episodes: args.episodes,
        partial: result.partial,
        seed: args.seed,
        horizon,
        metrics: metrics.unbind(),
        per_episode: per_episode.unbind(),
    })
}

/// Simulates `policy` on `model` for `episodes` episodes from batch seed `seed`, exactly as
/// `tandem simulate` does (the same numbers for the same seed, on any number of threads):
/// `human` is required for a scenario ("random", "closest-first", "model", "fickle" or
/// "fickle:P") and refused for a plain POMDP; `horizon` defaults to the scenario's, or to
/// the steps until γ^t < 1e-3; `threads` to every core.
///
/// The GIL is released while it runs. Ctrl-C raises `tandem.Interrupted` (a
/// `KeyboardInterrupt`) within a second; its `partial` attribute is the `Simulation` of the
/// episodes finished.
#[pyfunction]
#[pyo3(name = "simulate", signature = (model, policy, *, human = None, episodes = 1000, seed = 0, horizon = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_py(
    py: Python<'_>,
    model: &Bound<'_, Model>,
    policy: &Bound<'_, crate::policy::Policy>,
    human: Option<String>,
    episodes: u64,
    seed: u64,
    horizon: Option<u32>,
    threads: Option<usize>,
) -> PyResult<Simulation> {
    let (model, policy) = (model.get(), policy.get());
    if !policy.model.get().same_as(model) {
        return Err(error(format!(
            "the policy acts on {}, not on {}",
            policy.model.get().label,
            model.label
        )));
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    // An online planner's decisions stop early on Ctrl-C too, so that the batch sees it at
    // once (as `tandem simulate` does it).
    let budgeted;
    let acting: &dyn Policy = match &policy.acting {
        Acting::Tandem {
            policy: p @ SolvedPolicy::Pomcp(_),
            ..
        } => {
            budgeted = p
                .clone()
                .with_budget(Budget::unlimited().with_interrupt(Arc::clone(&interrupt)));
            &budgeted
        }
        other => other.policy(),
    };
    simulate(
        py,
        model,
        acting,
        &policy.solver,
        SimulateArgs {
            human,
            episodes,
            seed,
            horizon,
            threads,
        },
        interrupt,
    )
}
