//! `tandem.Robot`: a robot for a scenario (a solved policy, an online planner with its
//! settings, or the greedy baseline) together with the model it acts in, which runs any
//! range of a batch's episodes against one of tandem's humans, as `tandem simulate` runs
//! them, and pickles through tandem's own formats. It is the unit a sweep ships to its
//! workers, and what the environments of `tandem.env` take as the robot or the partner.
//!
//! A robot that plans on the enumerated model acts in the domain world (its belief in the
//! MOMDP's numbering); the greedy baseline and an online planner of a scenario too large to
//! enumerate act in the generative world, as they do in the command line.

use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString, PyTuple};
use tandem_humans::HumanKind;
use tandem_io::{Enumerate, Limits, Spelling};
use tandem_model::{Generative, GreedyRobot};
use tandem_sim::{
    DomainWorld, EpisodeMetrics, GenerativeWorld, MetricValue, World, run_episode_until,
};
use tandem_solvers::policy_file::{self, PolicyFile, PolicyPayload};
use tandem_solvers::{Budget, Settings, SolvedPolicy, SolverSpec};

use crate::error::{Failure, error, interrupted};
use crate::load::{self, max_bytes};
use crate::model::Model;
use crate::policy::{Acting, Policy};
use crate::run::interruptible;
use crate::solve::{settings_error, target_gap, text, whole};

/// What decides the robot's actions. One per robot, behind an `Arc`, so the variants' sizes
/// do not matter.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Brain {
    /// A policy of tandem's solvers (`spec` is `None` for SARSOP's vectors).
    Solved {
        /// What it was solved with.
        spec: Option<SolverSpec>,
        /// The policy.
        policy: SolvedPolicy,
    },
    /// The hand-written baseline (`tandem simulate --baseline greedy`).
    Greedy(GreedyRobot),
}

/// A robot and the scenario it acts in; shared between the Python objects that hold it.
pub(crate) struct RobotCore {
    /// The scenario, enumerated or kept as its generative model.
    pub model: tandem_io::Model,
    /// Its generative model, when the robot's beliefs are in the generative numbering.
    pub generative: Option<Arc<Generative>>,
    /// What acts.
    pub brain: Brain,
    /// The solver's name (`greedy` for the baseline).
    pub solver: String,
    /// The robot's name in tables: the solver and the settings given.
    pub name: String,
}

impl RobotCore {
    /// The policy that acts, stopped between decisions (an online planner within a
    /// decision too) once `interrupt` is set.
    pub fn acting(&self, interrupt: &Arc<AtomicBool>) -> Box<dyn tandem_pomdp::Policy + '_> {
        match &self.brain {
            Brain::Greedy(g) => Box::new(g),
            Brain::Solved { policy, .. } => match policy {
                SolvedPolicy::Pomcp(_) | SolvedPolicy::Online(_) => Box::new(
                    policy
                        .clone()
                        .with_budget(Budget::unlimited().with_interrupt(Arc::clone(interrupt))),
                ),
                other => Box::new(other),
            },
        }
    }

    /// The policy that acts, as it is.
    pub fn policy(&self) -> &dyn tandem_pomdp::Policy {
        match &self.brain {
            Brain::Greedy(g) => g,
            Brain::Solved { policy, .. } => policy,
        }
    }

    /// The scenario's label.
    pub fn label(&self) -> &str {
        self.model.label()
    }

    /// The bytes that rebuild the brain against the model: a tandem policy file, SARSOP's
    /// XML, or nothing for the greedy robot.
    fn payload(&self) -> Result<Vec<u8>, Failure> {
        match &self.brain {
            Brain::Greedy(_) => Ok(Vec::new()),
            Brain::Solved {
                spec: Some(spec),
                policy,
            } => {
                let fingerprint = match (&self.model, policy) {
                    (tandem_io::Model::Generative { planner, .. }, _) => {
                        tandem_pomdp::OnlineModel::fingerprint(&**planner)
                    }
                    (model, _) => model.momdp()?.fingerprint(),
                };
                Ok(policy_file::encode(&PolicyFile {
                    solver: spec.name().to_string(),
                    spec: spec.clone(),
                    fingerprint,
                    payload: PolicyPayload::from(policy),
                }))
            }
            Brain::Solved { spec: None, policy } => {
                let vectors = policy
                    .alpha_vectors()
                    .ok_or_else(|| Failure::new("a policy without its solver's settings"))?;
                tandem_pomdp::format::sarsop_policy::to_sarsop_policy_string(
                    &vectors.vectors,
                    self.model.momdp()?,
                    self.label(),
                )
                .map(String::into_bytes)
                .map_err(|e| Failure::new(e.to_string()))
            }
        }
    }
}

/// The generative model of a scenario, for a robot that acts on it.
fn generative_of(model: &tandem_io::Model) -> Result<Arc<Generative>, Failure> {
    if let Some(planner) = model.planner() {
        return Ok(Arc::new(planner.generative().clone()));
    }
    let scenario = model.scenario().ok_or_else(|| {
        Failure::new(format!(
            "{} is a plain POMDP: a robot here acts in a scenario",
            model.label()
        ))
    })?;
    Generative::from_scenario(scenario.clone())
        .map(Arc::new)
        .map_err(|e| Failure::new(e.to_string()))
}

/// Whether a robot of `model` with `brain` tracks its belief in the generative numbering.
fn plans_generatively(model: &tandem_io::Model, brain: &Brain) -> bool {
    matches!(brain, Brain::Greedy(_)) || model.planner().is_some()
}

/// A robot of a scenario from its parts, checking that the model is a scenario.
fn core(
    model: tandem_io::Model,
    brain: Brain,
    solver: String,
    name: String,
) -> Result<RobotCore, Failure> {
    if !model.is_scenario() {
        return Err(Failure::new(format!(
            "{} is a plain POMDP: a robot here acts in a scenario, against a human",
            model.label()
        )));
    }
    let generative = if plans_generatively(&model, &brain) {
        Some(generative_of(&model)?)
    } else {
        None
    };
    Ok(RobotCore {
        model,
        generative,
        brain,
        solver,
        name,
    })
}

/// The settings keywords of `tandem.solve` read from `kwargs` (the same names and checks),
/// with `time_limit` apart; an unknown keyword is refused, naming the known ones.
fn settings_of(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<(Settings, Option<f64>)> {
    let mut settings = Settings::default();
    let mut time_limit = None;
    let Some(kwargs) = kwargs else {
        return Ok((settings, time_limit));
    };
    for (key, value) in kwargs.iter() {
        let key: String = key.extract()?;
        let v = Some(&value);
        match key.as_str() {
            "epsilon" => settings.epsilon = Some(value.extract()?),
            "target_gap" => settings.target_gap = target_gap(v)?,
            "max_iterations" => settings.max_iterations = whole(&key, v)?,
            "sweep" => settings.sweep = text(v, tandem_solvers::parse_sweep)?,
            "resolution" => settings.resolution = whole(&key, v)?,
            "seed" => settings.seed = whole(&key, v)?,
            "points" => settings.points = whole(&key, v)?,
            "upper" => settings.upper = text(v, tandem_solvers::parse_upper)?,
            "simulations" => settings.simulations = whole(&key, v)?,
            "time_per_step" => settings.time_per_step = whole(&key, v)?,
            "particles" => settings.particles = whole(&key, v)?,
            "depth" => settings.depth = whole(&key, v)?,
            "rollout_depth" => settings.rollout_depth = whole(&key, v)?,
            "rollout" => settings.rollout = text(v, tandem_solvers::parse_rollout)?,
            "exploration" => settings.exploration = Some(value.extract()?),
            "decision_memory" => {
                settings.decision_memory = if value.cast::<PyString>().is_ok() {
                    text(v, tandem_solvers::parse_decision_memory)?
                } else {
                    whole(&key, v)?
                }
            }
            "time_limit" => time_limit = Some(value.extract()?),
            other => {
                return Err(error(format!(
                    "unknown setting {other}= (the settings of tandem.solve: epsilon, \
                     target_gap, max_iterations, time_limit, sweep, resolution, seed, points, \
                     upper, simulations, time_per_step, particles, depth, rollout_depth, \
                     rollout, exploration, decision_memory)"
                )));
            }
        }
    }
    Ok((settings, time_limit))
}

/// A robot's name from its solver and settings: `qmdp`, `online(simulations=200)`.
fn name_of(solver: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let Some(kwargs) = kwargs.filter(|k| !k.is_empty()) else {
        return Ok(solver.to_string());
    };
    let mut parts = Vec::new();
    for (k, v) in kwargs.iter() {
        parts.push(format!("{}={}", k.str()?, v.str()?));
    }
    parts.sort();
    Ok(format!("{solver}({})", parts.join(",")))
}

/// Builds (solves) the robot `solver` of `model` off the GIL, stopped by Ctrl-C.
fn solve_robot(
    py: Python<'_>,
    model: tandem_io::Model,
    solver: &str,
    name: String,
    settings: &Settings,
    time_limit: Option<f64>,
    max_bytes: u64,
) -> PyResult<RobotCore> {
    if solver == "greedy" {
        if *settings != Settings::default() || time_limit.is_some() {
            return Err(error("the greedy robot takes no settings"));
        }
        let generative = generative_of(&model)?;
        let brain = Brain::Greedy(GreedyRobot::new(generative));
        return Ok(core(model, brain, "greedy".into(), name)?);
    }
    let spec = SolverSpec::from_settings(solver, settings).map_err(settings_error)?;
    tandem_io::check_values(&model).map_err(Failure::from)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let mut budget = Budget::unlimited()
        .with_interrupt(Arc::clone(&interrupt))
        .with_memory_limit(usize::try_from(max_bytes).unwrap_or(usize::MAX));
    if let Some(s) = time_limit {
        budget = budget
            .with_time_limit(tandem_io::time_limit(s, Spelling::Keyword).map_err(Failure::from)?);
    }
    let finished = interruptible(py, &interrupt, || {
        tandem_io::solve_model(&model, &spec, &budget, Spelling::Keyword, |_| {})
    })?;
    if let Some(signal) = finished.signal {
        if signal.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
            return Err(interrupted(
                py,
                &format!("interrupted while solving {solver} for {}", model.label()),
                py.None().into_bound(py),
            ));
        }
        return Err(signal);
    }
    let solved = finished.value.map_err(Failure::from)?;
    let brain = Brain::Solved {
        spec: Some(solved.spec),
        policy: solved.policy,
    };
    Ok(core(model, brain, solved.report.solver, name)?)
}

/// What a robot's pickle holds; also the key of the process's cache of rebuilt robots.
#[derive(Clone, PartialEq, Eq, Hash)]
struct Pickled {
    kind: String,
    text: String,
    label: String,
    enumerated: bool,
    payload: Vec<u8>,
    solver: String,
    name: String,
}

/// Robots rebuilt in this process, newest last: a worker that unpickles the same robot for
/// every task of a sweep rebuilds its model (and decodes its policy) once.
static REBUILT: Mutex<Vec<(u64, Pickled, Arc<RobotCore>)>> = Mutex::new(Vec::new());

/// How many rebuilt robots a process keeps.
const REBUILT_KEPT: usize = 16;

fn rebuild(pickled: &Pickled, limits: &Limits) -> Result<RobotCore, Failure> {
    let enumerate = if pickled.enumerated {
        Enumerate::Always
    } else {
        Enumerate::Never
    };
    let model = tandem_io::model_from_text_as(
        &pickled.kind,
        &pickled.text,
        &pickled.label,
        limits,
        enumerate,
    )?;
    let brain = if pickled.solver == "greedy" && pickled.payload.is_empty() {
        Brain::Greedy(GreedyRobot::new(generative_of(&model)?))
    } else {
        let loaded = tandem_io::policy_from_bytes(
            Path::new(&pickled.name),
            &pickled.payload,
            &model,
            limits,
        )?;
        Brain::Solved {
            spec: loaded.spec,
            policy: loaded.policy,
        }
    };
    core(model, brain, pickled.solver.clone(), pickled.name.clone())
}

/// Restores a pickled robot (see `Robot.__reduce__`), rebuilding it once per process.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn _restore_robot(
    py: Python<'_>,
    kind: String,
    text: String,
    label: String,
    enumerated: bool,
    payload: Vec<u8>,
    solver: String,
    name: String,
) -> PyResult<Robot> {
    let pickled = Pickled {
        kind,
        text,
        label,
        enumerated,
        payload,
        solver,
        name,
    };
    let mut h = DefaultHasher::new();
    pickled.hash(&mut h);
    let key = h.finish();
    {
        let cache = REBUILT.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, _, core)) = cache.iter().find(|(k, p, _)| *k == key && *p == pickled) {
            return Ok(Robot {
                core: Arc::clone(core),
            });
        }
    }
    let core = load::interruptibly(py, tandem_io::DEFAULT_MAX_BYTES, &pickled.label, |l| {
        rebuild(&pickled, l)
    })?;
    let core = Arc::new(core);
    let mut cache = REBUILT.lock().unwrap_or_else(|p| p.into_inner());
    if cache.len() >= REBUILT_KEPT {
        cache.remove(0);
    }
    cache.push((key, pickled, Arc::clone(&core)));
    Ok(Robot { core })
}

/// A flag that stops the episodes of `Robot.episodes` calls it is handed (from any thread):
/// how a sweep stops its local workers on Ctrl-C.
#[pyclass(module = "tandem", name = "_Cancel", frozen)]
pub struct Cancel {
    flag: Arc<AtomicBool>,
}

#[pymethods]
impl Cancel {
    #[new]
    fn new() -> Cancel {
        Cancel {
            flag: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Stops every run that holds this flag, within a step of each.
    fn set(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// Whether it was set.
    fn is_set(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }
}

/// A robot of a scenario: what acts (a policy solved by any of tandem's solvers, an online
/// planner with its settings, or the greedy baseline) with the scenario it acts in.
/// `Robot(scenario, "qmdp")` solves the scenario once; `Robot("grid-10-k8", "belief-tree",
/// simulations=200)` plans online on a scenario too large to enumerate; `Robot(scenario,
/// "greedy")` is `tandem simulate --baseline greedy`; `Robot.from_policy(policy)` wraps a
/// `tandem.Policy`. Settings are `tandem.solve`'s keywords. It runs any range of a batch's
/// episodes exactly as `tandem simulate` runs them, pickles (rebuilt once per process), and
/// is the robot, or the partner, of the environments of `tandem.env`.
#[pyclass(module = "tandem", frozen)]
pub struct Robot {
    pub(crate) core: Arc<RobotCore>,
}

#[pymethods]
impl Robot {
    /// The robot `robot` ("greedy", or a solver of `tandem.solve`) of `scenario` (a name, a
    /// scenario file, or a `tandem.Model` of a scenario), solved now, off the GIL, within
    /// `max_memory`; `name` is its name in tables (by default the solver and its
    /// settings). A scenario given by name is enumerated if it fits `max_memory` and kept
    /// as its generative model otherwise (only the online planners and the greedy robot act
    /// there).
    #[new]
    #[pyo3(signature = (scenario, robot = "qmdp", *, name = None, max_memory = None, **settings))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        robot: &str,
        name: Option<String>,
        max_memory: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Robot> {
        let limit = max_bytes(max_memory)?;
        let name = match name {
            Some(n) => n,
            None => name_of(robot, settings)?,
        };
        let (settings, time_limit) = settings_of(settings)?;
        let enumerate = if robot == "greedy" {
            Enumerate::Never
        } else {
            Enumerate::IfItFits
        };
        let model = model_arg(py, scenario, limit, enumerate)?;
        let core = solve_robot(py, model, robot, name, &settings, time_limit, limit)?;
        Ok(Robot {
            core: Arc::new(core),
        })
    }

    /// The robot that acts with `policy` (a `tandem.Policy` of a scenario); `name` defaults
    /// to its solver's.
    #[staticmethod]
    #[pyo3(signature = (policy, *, name = None))]
    fn from_policy(policy: &Bound<'_, Policy>, name: Option<String>) -> PyResult<Robot> {
        let p = policy.get();
        let brain = match &p.acting {
            Acting::Tandem { spec, policy } => Brain::Solved {
                spec: Some(spec.clone()),
                policy: policy.clone(),
            },
            Acting::Sarsop(v) => Brain::Solved {
                spec: None,
                policy: SolvedPolicy::AlphaVectors(v.clone()),
            },
        };
        let model = p.model.get().io_model();
        let core = core(
            model,
            brain,
            p.solver.clone(),
            name.unwrap_or_else(|| p.solver.clone()),
        )?;
        Ok(Robot {
            core: Arc::new(core),
        })
    }

    /// The robot's name in tables.
    #[getter]
    fn name(&self) -> &str {
        &self.core.name
    }

    /// The solver ("greedy" for the baseline).
    #[getter]
    fn solver(&self) -> &str {
        &self.core.solver
    }

    /// The scenario's name (or file).
    #[getter]
    fn scenario(&self) -> &str {
        self.core.label()
    }

    /// Whether the scenario was enumerated (False: the robot plans on its generative
    /// model).
    #[getter]
    fn enumerated(&self) -> bool {
        self.core.model.domain().is_some()
    }

    /// The scenario's horizon (the default cut-off of an episode, in steps).
    #[getter]
    fn horizon(&self) -> u32 {
        self.core
            .model
            .scenario()
            .expect("a robot's model is a scenario")
            .horizon
    }

    /// Runs episodes `start` .. `start + count` of the batch seeded `seed` against `human`
    /// ("random", "closest-first", "model", "fickle" or "fickle:P"), each exactly as
    /// episode i of `tandem simulate --seed SEED` (the same numbers), one after another on
    /// this thread with the GIL released; `horizon` defaults to the scenario's. Returns
    /// each metric as a numpy array in episode order (`episode`, `steps`,
    /// `discounted_return`, `total_return`, `conflicts`, `collisions`, `human_blocked`,
    /// `took_intended`, `bumps`, `robot_deliveries`, `human_deliveries`, `completed`,
    /// `belief_resets`, and `type_posterior` where the human is one of the model's types).
    /// Ctrl-C, or `cancel` (a flag from another thread), stops it within a step and raises
    /// `tandem.Interrupted`.
    #[pyo3(signature = (human, *, seed = 0, start = 0, count = 1, horizon = None, cancel = None))]
    #[allow(clippy::too_many_arguments)]
    fn episodes<'py>(
        &self,
        py: Python<'py>,
        human: &str,
        seed: u64,
        start: u64,
        count: u64,
        horizon: Option<u32>,
        cancel: Option<&Bound<'_, Cancel>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let kind: HumanKind = human
            .parse()
            .map_err(|e: tandem_humans::HumanNameError| error(format!("human={human:?}: {e}")))?;
        let horizon = match horizon {
            Some(0) => return Err(error("horizon must be at least 1")),
            Some(h) => h,
            None => self.horizon(),
        };
        if start.checked_add(count).is_none() {
            return Err(error(format!(
                "start={start} and count={count}: the episodes' indices overflow"
            )));
        }
        let interrupt = match cancel {
            Some(c) => Arc::clone(&c.get().flag),
            None => Arc::new(AtomicBool::new(false)),
        };
        let core = &*self.core;
        let finished = interruptible(py, &interrupt, || {
            run_range(core, kind, seed, start, count, horizon, &interrupt)
        })?;
        let stopped = finished.signal.is_some() || interrupt.load(Ordering::SeqCst);
        let episodes = finished.value.map_err(|e| error(e.to_string()))?;
        if stopped && episodes.len() < count as usize {
            if let Some(signal) = finished.signal
                && !signal.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py)
            {
                return Err(signal);
            }
            return Err(interrupted(
                py,
                &format!(
                    "interrupted: {} of {count} episodes finished",
                    episodes.len()
                ),
                py.None().into_bound(py),
            ));
        }
        columns(py, start, &episodes)
    }

    /// Pickles as the scenario's text and the policy's file (tandem's, or SARSOP's for
    /// vectors read from one); a process rebuilds a robot it has seen once.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let core = &*self.core;
        let scenario = core
            .model
            .scenario()
            .expect("a robot's model is a scenario");
        let (text, payload) =
            py.detach(|| Ok::<_, Failure>((scenario.to_toml(), core.payload()?)))?;
        let restore = py.import("tandem")?.getattr("_restore_robot")?;
        let args = (
            "scenario",
            text,
            core.label(),
            core.model.domain().is_some(),
            PyBytes::new(py, &payload),
            core.solver.as_str(),
            core.name.as_str(),
        )
            .into_pyobject(py)?;
        Ok((restore, args))
    }

    fn __repr__(&self) -> String {
        format!(
            "<tandem.Robot {} of {} ({})>",
            self.core.name,
            self.core.label(),
            if self.enumerated() {
                "enumerated"
            } else {
                "generative"
            }
        )
    }
}

/// The scenario of a robot or an environment: a `tandem.Model`, or a name or path loaded as
/// every front end loads it, enumerated as `enumerate` says (never for the greedy robot, as
/// `--baseline greedy`; otherwise if it fits the limit).
pub(crate) fn model_arg(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    limit: u64,
    enumerate: Enumerate,
) -> PyResult<tandem_io::Model> {
    if let Ok(m) = scenario.cast::<Model>() {
        return Ok(m.get().io_model());
    }
    let spec: std::path::PathBuf = scenario.extract().map_err(|_| {
        error(format!(
            "a scenario is a name, a path or a tandem.Model, not {}",
            scenario
                .get_type()
                .name()
                .map_or("?".into(), |n| n.to_string())
        ))
    })?;
    let spec = spec.to_string_lossy().into_owned();
    load::interruptibly(py, limit, &spec, |l| {
        tandem_io::load_model(Some(&spec), l, enumerate).map_err(Failure::from)
    })
}

/// Runs episodes `start..start + count` of `core` against `kind`, in order, until the
/// interrupt.
fn run_range(
    core: &RobotCore,
    kind: HumanKind,
    seed: u64,
    start: u64,
    count: u64,
    horizon: u32,
    interrupt: &Arc<AtomicBool>,
) -> Result<Vec<EpisodeMetrics>, tandem_sim::SimError> {
    let policy = core.acting(interrupt);
    match (&core.generative, &core.model) {
        (Some(g), _) => {
            let mut world = GenerativeWorld::of_kind(g, kind);
            episodes_in(&mut world, &*policy, seed, start, count, horizon, interrupt)
        }
        (None, tandem_io::Model::Scenario { domain, momdp, .. }) => {
            let mut world = DomainWorld::of_kind(domain, momdp, kind);
            episodes_in(&mut world, &*policy, seed, start, count, horizon, interrupt)
        }
        (None, _) => unreachable!("a robot's model is a scenario"),
    }
}

fn episodes_in<W: World>(
    world: &mut W,
    policy: &dyn tandem_pomdp::Policy,
    seed: u64,
    start: u64,
    count: u64,
    horizon: u32,
    interrupt: &AtomicBool,
) -> Result<Vec<EpisodeMetrics>, tandem_sim::SimError> {
    let mut out = Vec::with_capacity(count.min(1 << 20) as usize);
    for i in start..start + count {
        match run_episode_until(world, policy, seed, i, horizon, false, Some(interrupt))? {
            Some((m, _)) => out.push(m),
            None => break,
        }
    }
    Ok(out)
}

/// The episodes' metrics as numpy columns, with their indices from `start`, in the order
/// of `tandem simulate`'s metrics: counts as integers, returns as floats, `completed` as
/// booleans.
pub(crate) fn columns<'py>(
    py: Python<'py>,
    start: u64,
    episodes: &[EpisodeMetrics],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = episodes.len() as u64;
    d.set_item(
        "episode",
        PyArray1::from_vec(py, (start..start + n).collect()),
    )?;
    let named: Vec<_> = episodes.iter().map(EpisodeMetrics::named).collect();
    // Each column's kind, the same for every episode (the default metrics' kinds).
    for (i, (name, kind)) in EpisodeMetrics::default().named().into_iter().enumerate() {
        let column = named.iter().map(|m| m[i].1);
        match kind {
            // A u32 count is exact as an f64.
            MetricValue::Count(_) => {
                let counts: Vec<i64> = column.map(|v| v.as_f64() as i64).collect();
                d.set_item(name, PyArray1::from_vec(py, counts))?
            }
            MetricValue::Real(_) => {
                let values: Vec<f64> = column.map(MetricValue::as_f64).collect();
                d.set_item(name, PyArray1::from_vec(py, values))?
            }
            MetricValue::Flag(_) => {
                let flags: Vec<bool> = column.map(|v| v == MetricValue::Flag(true)).collect();
                d.set_item(name, PyArray1::from_vec(py, flags))?
            }
        }
    }
    if !episodes.is_empty() && episodes.iter().all(|m| m.type_posterior.is_some()) {
        let posteriors: Vec<f64> = episodes.iter().filter_map(|m| m.type_posterior).collect();
        d.set_item("type_posterior", PyArray1::from_vec(py, posteriors))?;
    }
    Ok(d)
}

/// The mean, standard deviation and 95% interval of `values` in their order, computed as
/// `tandem simulate` computes each metric's (so that a sweep's summary equals it to the
/// last bit): `(mean, std, low, high)`.
#[pyfunction]
pub fn _stat(values: Vec<f64>) -> (f64, f64, f64, f64) {
    let s = tandem_sim::Stat::of(&values);
    (s.mean, s.std, s.ci95[0], s.ci95[1])
}

/// The text of a sweep file, read as every front end reads an input (within `max_memory`
/// bytes, 8G by default; a path that is no regular file is refused).
#[pyfunction]
#[pyo3(signature = (path, *, max_memory = None))]
pub fn _read_text(
    py: Python<'_>,
    path: std::path::PathBuf,
    max_memory: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let limit = max_bytes(max_memory)?;
    let shown = path.display().to_string();
    let bytes = load::interruptibly(py, limit, &shown, |l| {
        tandem_io::read_bounded(&path, l).map_err(|e| Failure::from(e).in_file(shown.clone()))
    })?;
    String::from_utf8(bytes).map_err(|e| {
        Failure::new(format!("{shown}: not UTF-8 text ({e})"))
            .in_file(shown.clone())
            .into()
    })
}
