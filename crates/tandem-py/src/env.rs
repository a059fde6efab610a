//! The native core of `tandem.env`'s Gymnasium and PettingZoo environments: one episode of
//! a scenario stepped from outside through `tandem_sim::Stepper`, so that an episode the
//! learner drives with a policy's actions is `tandem simulate`'s episode, the observation
//! written into a flat array in Rust, and the frames drawn here, so that a step costs one
//! call from Python.
//!
//! Either agent may be the learner's: the robot (the human is one of tandem's humans, or
//! driven too) or the human (a `tandem_humans::DrivenHuman`, whose intention follows
//! closest-first's rule; the robot is then a `tandem.Robot`, or driven too).

use std::fmt::Write as _;
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use tandem_humans::{DrivenHuman, Human, HumanInput, HumanKind};
use tandem_model::{Action, Domain, Generative, Status};
use tandem_sim::{
    DomainView, DomainWorld, EpisodeMetrics, GenerativeWorld, MetricValue, Outcome, ScenarioWorld,
    Stepper, World, event_names, text,
};

use crate::error::error;
use crate::load::max_bytes;
use crate::policy::Policy;
use crate::robot::{Robot, RobotCore, model_arg};
use tandem_io::Enumerate;

/// The world of an episode, as the robot tracks its belief: in the enumerated MOMDP, or
/// through the generative model.
type Sim = Stepper<ScenarioWorld<'static>>;

/// The fields of the observation before the objects' statuses.
const HEAD: usize = 6;

/// Pixels per cell of an `rgb_array` frame.
const CELL_PX: usize = 32;

/// The native part of a `tandem.env` environment (the Python classes wrap it): a scenario,
/// who plays each agent, and the episode in progress.
#[pyclass(module = "tandem", name = "_Env")]
pub struct Env {
    model: tandem_io::Model,
    /// The generative model, when beliefs are tracked through it.
    generative: Option<Arc<Generative>>,
    /// tandem's robot, or `None` when the learner plays the robot.
    robot: Option<Arc<RobotCore>>,
    /// tandem's human, or `None` when the learner plays the human.
    human: Option<HumanKind>,
    /// The driven human's input, while the learner plays the human.
    input: Option<HumanInput>,
    /// Whether the observation ends with the robot's belief over the intentions.
    belief: bool,
    horizon: u32,
    seed: u64,
    episode: u64,
    next_episode: u64,
    /// The episode in progress (in a mutex only so that the class is `Sync`: every use
    /// is through `&mut self`, which needs no lock).
    sim: Mutex<Option<Sim>>,
    last: Option<(usize, Outcome)>,
    /// The enumerated model's fingerprint, computed at the first `policy_action`.
    fingerprint: Option<u64>,
    obs: Vec<f32>,
}

impl Env {
    fn domain(&self) -> &Domain {
        self.model
            .semantics()
            .expect("an env's model is a scenario")
    }

    fn objects(&self) -> usize {
        self.domain().objects()
    }

    /// The episode in progress, or an error saying to reset.
    fn sim(&mut self) -> PyResult<&mut Sim> {
        episode(&mut self.sim)
    }

    /// A new world of the env's kind with the human of this episode.
    fn start(&mut self) -> PyResult<Sim> {
        let driven = || -> (Box<dyn Human>, HumanInput) {
            let (driven, input) = DrivenHuman::new();
            (Box::new(driven), input)
        };
        let fail = |e: tandem_sim::SimError| error(e.to_string());
        let (seed, episode, horizon) = (self.seed, self.episode, self.horizon);
        let sim = match (&self.generative, &self.model) {
            (Some(g), _) => {
                let g = Arc::clone(g);
                let world = match self.human {
                    Some(kind) => GenerativeWorld::of_kind(g, kind),
                    None => {
                        let (human, input) = driven();
                        self.input = Some(input);
                        GenerativeWorld::new(g, human)
                    }
                };
                Stepper::start(ScenarioWorld::Generative(world), seed, episode, horizon)
                    .map_err(fail)?
            }
            (None, tandem_io::Model::Scenario { domain, momdp, .. }) => {
                let (domain, momdp) = (Arc::clone(domain), Arc::clone(momdp));
                let world = match self.human {
                    Some(kind) => DomainWorld::of_kind(domain, momdp, kind),
                    None => {
                        let (human, input) = driven();
                        self.input = Some(input);
                        DomainWorld::new(domain, momdp, human)
                    }
                };
                Stepper::start(ScenarioWorld::Domain(world), seed, episode, horizon)
                    .map_err(fail)?
            }
            (None, _) => unreachable!("an env's model is a scenario"),
        };
        Ok(sim)
    }

    /// Writes the observation of the state now into `self.obs`.
    fn observe(&mut self) {
        let k = self.objects();
        let sim = self
            .sim
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .as_ref()
            .expect("observed after a reset");
        let x = sim.world().state();
        let d = self.model.semantics().expect("a scenario");
        let obs = &mut self.obs;
        let (rx, ry) = d.cell_xy(x.robot());
        let (hx, hy) = d.cell_xy(x.human());
        obs[0] = f32::from(rx);
        obs[1] = f32::from(ry);
        obs[2] = f32::from(hx);
        obs[3] = f32::from(hy);
        obs[4] = x.robot_load(k).map_or(0.0, |i| (i + 1) as f32);
        obs[5] = x.human_load(k).map_or(0.0, |i| (i + 1) as f32);
        for i in 0..k {
            obs[HEAD + i] = f32::from(x.status(i) as u8);
        }
        if self.belief {
            let marginal = &mut obs[HEAD + k..];
            marginal.iter_mut().for_each(|p| *p = 0.0);
            intention_marginal(sim, &self.model, k, marginal);
        }
    }

    fn observation<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        self.observe();
        PyArray1::from_slice(py, &self.obs)
    }

    /// One step with both agents' actions (`None` for the side tandem plays).
    fn advance(&mut self, robot: Option<i64>, human: Option<i64>) -> PyResult<Outcome> {
        let check = |a: i64, who: &str| {
            if (0..5).contains(&a) {
                Ok(a as usize)
            } else {
                Err(error(format!(
                    "the {who}'s action {a} is out of range: 0 North, 1 South, 2 East, 3 West, 4 \
                     Wait"
                )))
            }
        };
        let human = human.map(|a| check(a, "human")).transpose()?;
        let robot = robot.map(|a| check(a, "robot")).transpose()?;
        if let (Some(a), Some(input)) = (human, &self.input) {
            input.set(Action::from_index(a));
        }
        let core = self.robot.clone();
        let sim = self.sim()?;
        let action = match (robot, &core) {
            (Some(a), _) => a,
            (None, Some(core)) => sim.policy_action(core.policy()),
            (None, None) => return Err(error("the robot's action is missing")),
        };
        let out = sim.step(action).map_err(|e| error(e.to_string()))?;
        self.last = Some((action, out));
        Ok(out)
    }

    /// The step's result as Gymnasium returns it.
    fn result<'py>(&mut self, py: Python<'py>, out: Outcome) -> PyResult<Bound<'py, PyTuple>> {
        let obs = self.observation(py);
        let sim = self.sim()?;
        let (done, finished) = (sim.completed(), sim.finished());
        let info = PyDict::new(py);
        if finished {
            let metrics = sim.metrics().clone();
            info.set_item("episode", metrics_dict(py, &metrics)?)?;
        }
        (obs, out.reward, done, finished && !done, info).into_pyobject(py)
    }
}

/// The episode in progress, or an error saying to reset.
fn episode(sim: &mut Mutex<Option<Sim>>) -> PyResult<&mut Sim> {
    sim.get_mut()
        .unwrap_or_else(|p| p.into_inner())
        .as_mut()
        .ok_or_else(|| error("the environment has not been reset: call reset() first"))
}

/// Adds the belief's probability of each intention (summed over the types) into `out`.
fn intention_marginal(sim: &Sim, model: &tandem_io::Model, k: usize, out: &mut [f32]) {
    let b = sim.belief();
    match sim.world() {
        ScenarioWorld::Domain(_) => {
            let space = model
                .domain()
                .expect("a domain world's model is enumerated")
                .space();
            for ((_, g), &p) in space.hidden(b.observed()).zip(b.probs()) {
                out[g.label(k)] += p as f32;
            }
        }
        ScenarioWorld::Generative(_) => {
            for (h, &p) in b.probs().iter().enumerate() {
                out[h % (k + 1)] += p as f32;
            }
        }
    }
}

/// An episode's metrics as a dict, with `tandem.simulate`'s names.
fn metrics_dict<'py>(py: Python<'py>, m: &EpisodeMetrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in m.named() {
        match value {
            MetricValue::Count(n) => d.set_item(name, n)?,
            MetricValue::Real(v) => d.set_item(name, v)?,
            MetricValue::Flag(b) => d.set_item(name, b)?,
        }
    }
    if let Some(t) = m.type_posterior {
        d.set_item("type_posterior", t)?;
    }
    Ok(d)
}

#[pymethods]
impl Env {
    /// An environment of `scenario` (a name, a scenario file or a `tandem.Model`; or None
    /// with `robot`, whose scenario it is): `human` is tandem's human (None: the learner
    /// plays it), `robot` a `tandem.Robot` (None: the learner plays it); `belief` adds the
    /// robot's belief over the intentions to the observation; `horizon` defaults to the
    /// scenario's. A scenario given by name is enumerated if it fits `max_memory` (always
    /// with `enumerate=True`, never with `enumerate=False`: the belief is then tracked
    /// through the generative model, which builds nothing).
    #[new]
    #[pyo3(signature = (scenario = None, *, human = None, robot = None, belief = false, horizon = None, max_memory = None, enumerate = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyAny>>,
        human: Option<&str>,
        robot: Option<&Bound<'_, Robot>>,
        belief: bool,
        horizon: Option<u32>,
        max_memory: Option<&Bound<'_, PyAny>>,
        enumerate: Option<bool>,
    ) -> PyResult<Env> {
        let limit = max_bytes(max_memory)?;
        let human = match human {
            None => None,
            Some(h) => Some(
                h.parse::<HumanKind>()
                    .map_err(|e| error(format!("human={h:?}: {e}")))?,
            ),
        };
        let robot = robot.map(|r| Arc::clone(&r.get().core));
        let (model, generative) = match (&robot, scenario) {
            (Some(core), scenario) => {
                if let Some(s) = scenario {
                    let given = model_arg(py, s, limit, Enumerate::Never)?;
                    if given.scenario() != core.model.scenario() {
                        return Err(error(format!(
                            "the robot acts in {}, not in {}",
                            core.label(),
                            given.label()
                        )));
                    }
                }
                (core.model.clone(), core.generative.clone())
            }
            (None, Some(s)) => {
                let enumerate = match enumerate {
                    None => Enumerate::IfItFits,
                    Some(true) => Enumerate::Always,
                    Some(false) => Enumerate::Never,
                };
                let model = model_arg(py, s, limit, enumerate)?;
                if !model.is_scenario() {
                    return Err(error(format!(
                        "{} is a plain POMDP: an environment is a scenario of the mission",
                        model.label()
                    )));
                }
                let generative = model.planner().map(|p| Arc::new(p.generative().clone()));
                (model, generative)
            }
            (None, None) => return Err(error("give a scenario (or a robot, which has one)")),
        };
        let d = model.semantics().expect("checked: a scenario");
        let horizon = match horizon {
            Some(0) => return Err(error("horizon must be at least 1")),
            Some(h) => h,
            None => d.scenario().horizon,
        };
        let k = d.objects();
        let len = HEAD + k + if belief { k + 1 } else { 0 };
        Ok(Env {
            model,
            generative,
            robot,
            human,
            input: None,
            belief,
            horizon,
            seed: 0,
            episode: 0,
            next_episode: 0,
            sim: Mutex::new(None),
            last: None,
            fingerprint: None,
            obs: vec![0.0; len],
        })
    }

    /// Starts an episode: with `seed`, episode 0 of the batch seeded `seed` (or `episode`
    /// of it); without, the next episode of the current batch (0 after a first reset).
    /// Episode i of seed s is episode i of `tandem simulate --seed s`. Returns the
    /// observation.
    #[pyo3(signature = (seed = None, episode = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        episode: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        if let Some(s) = seed {
            self.seed = s;
            self.next_episode = 0;
        }
        self.episode = episode.unwrap_or(self.next_episode);
        self.next_episode = self.episode.saturating_add(1);
        let sim = self.start()?;
        *self.sim.get_mut().unwrap_or_else(|p| p.into_inner()) = Some(sim);
        self.last = None;
        Ok(self.observation(py))
    }

    /// One step with the learner's action (the robot's, or the human's when the robot is
    /// tandem's): `(observation, reward, terminated, truncated, info)`, `info` holding the
    /// episode's metrics (`tandem.simulate`'s names) under "episode" once it is over.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let out = match (&self.robot, self.human) {
            (None, Some(_)) => self.advance(Some(action), None)?,
            (Some(_), None) => self.advance(None, Some(action))?,
            _ => {
                return Err(error(
                    "step() takes the one learner's action; with two learners use step_joint()",
                ));
            }
        };
        self.result(py, out)
    }

    /// One step with both agents' actions, `None` for an agent tandem plays: the same
    /// tuple as `step`.
    #[pyo3(signature = (robot = None, human = None))]
    fn step_joint<'py>(
        &mut self,
        py: Python<'py>,
        robot: Option<i64>,
        human: Option<i64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        if robot.is_some() == self.robot.is_some() {
            return Err(error(if self.robot.is_some() {
                "tandem's robot acts on its own: give no robot action"
            } else {
                "the robot's action is missing"
            }));
        }
        if human.is_some() == self.human.is_some() {
            return Err(error(if self.human.is_some() {
                "tandem's human acts on its own: give no human action"
            } else {
                "the human's action is missing"
            }));
        }
        let out = self.advance(robot, human)?;
        self.result(py, out)
    }

    /// The action `policy` (a `tandem.Policy` of the environment's enumerated model, or a
    /// `tandem.Robot` of its scenario) takes at the robot's belief now, drawn from the
    /// episode's robot stream as `tandem simulate` draws it: stepping with it reproduces
    /// `tandem simulate`'s episode.
    fn policy_action(&mut self, policy: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(r) = policy.cast::<Robot>() {
            let core = Arc::clone(&r.get().core);
            let same = core.model.scenario() == self.model.scenario()
                && core.generative.is_some() == self.generative.is_some();
            if !same {
                return Err(error(format!(
                    "the robot acts in {} ({}), not in this environment's {} ({})",
                    core.label(),
                    numbering(core.generative.is_some()),
                    self.model.label(),
                    numbering(self.generative.is_some())
                )));
            }
            let sim = self.sim()?;
            return Ok(sim.policy_action(core.policy()));
        }
        let p = policy
            .cast::<Policy>()
            .map_err(|_| error("policy_action takes a tandem.Policy or a tandem.Robot"))?;
        let p = p.get();
        let mine = match (&self.generative, self.model.momdp()) {
            (None, Ok(m)) => m,
            _ => {
                return Err(error(format!(
                    "this environment tracks the belief without enumerating {}: act with a \
                     tandem.Robot of it (an online planner or the greedy robot)",
                    self.model.label()
                )));
            }
        };
        let model = p.model.get();
        let same = Arc::ptr_eq(&model.momdp, mine) || {
            let f = *self.fingerprint.get_or_insert_with(|| mine.fingerprint());
            f == model.fingerprint_value()
        };
        if !same {
            return Err(error(format!(
                "the policy acts on {}, not on this environment's {}",
                model.label,
                self.model.label()
            )));
        }
        let sim = self.sim()?;
        if let ScenarioWorld::Generative(_) = sim.world() {
            return Err(error(
                "this environment tracks its belief through the generative model: an enumerated policy cannot act in it",
            ));
        }
        Ok(sim.policy_action(p.acting.policy()))
    }

    /// The frame of the state now, in `tandem watch`'s characters: the step, the grid, the
    /// loads, the robot's belief over the intentions, and the last step's actions and
    /// events.
    fn render_ansi(&mut self) -> PyResult<String> {
        let horizon = self.horizon;
        let last = self.last;
        let sim = episode(&mut self.sim)?;
        let (t, view) = (sim.t(), sim.world().view());
        let view = view.expect("a domain world has a view");
        let (belief, marginals) = {
            let b = sim.belief();
            let names = sim.world().hidden_names(b.observed());
            let named: Vec<(String, f64)> =
                names.into_iter().zip(b.probs().iter().copied()).collect();
            (named, sim.world().marginals(b))
        };
        let d = self.domain();
        let mut out = String::new();
        let _ = writeln!(out, "step {t} of at most {horizon}");
        out.push_str(&text::state(d, &view, &belief, marginals.as_ref()));
        match last {
            Some((a, o)) => {
                let events = event_names(o.events);
                let _ = writeln!(
                    out,
                    "actions: robot {}, human {}; events: {}; reward {}",
                    Action::from_index(a).name(),
                    o.human_action.map_or("?", Action::name),
                    if events.is_empty() {
                        "none".to_string()
                    } else {
                        events.join(", ")
                    },
                    o.reward
                );
            }
            None => {
                let _ = writeln!(out, "actions: none yet");
            }
        }
        Ok(out)
    }

    /// The frame of the state now as an RGB image, (height · 32, width · 32, 3) uint8:
    /// walls dark, the box brown, each object a coloured diamond, the robot a blue square
    /// and the human a red disc, a carried object a small diamond on its carrier.
    fn render_rgb<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.sim()?;
        let view = sim.world().view().expect("a domain world has a view");
        let d = self.domain();
        let s = d.scenario();
        let (w, h) = (usize::from(s.width), usize::from(s.height));
        let image = rgb(d, &view);
        Ok(PyArray1::from_vec(py, image)
            .reshape([h * CELL_PX, w * CELL_PX, 3])?
            .into_any())
    }

    /// The observation's length: 6 + k, and k + 1 more with the belief.
    #[getter]
    fn size(&self) -> usize {
        self.obs.len()
    }

    /// The lowest value of each field of the observation.
    #[getter]
    fn low(&self) -> Vec<f32> {
        vec![0.0; self.obs.len()]
    }

    /// The highest value of each field of the observation.
    #[getter]
    fn high(&self) -> Vec<f32> {
        let d = self.domain();
        let (w, h) = (
            f32::from(d.scenario().width),
            f32::from(d.scenario().height),
        );
        let k = d.objects();
        let mut high = vec![w - 1.0, h - 1.0, w - 1.0, h - 1.0, k as f32, k as f32];
        high.extend(std::iter::repeat_n(3.0, k));
        if self.belief {
            high.extend(std::iter::repeat_n(1.0, k + 1));
        }
        high
    }

    /// The name of each field of the observation: `robot_x`, `robot_y`, `human_x`,
    /// `human_y`, `robot_load`, `human_load`, `status_0` ..., and with the belief
    /// `belief_o0` ... `belief_none`.
    #[getter]
    fn names(&self) -> Vec<String> {
        let k = self.objects();
        let mut names: Vec<String> = [
            "robot_x",
            "robot_y",
            "human_x",
            "human_y",
            "robot_load",
            "human_load",
        ]
        .map(String::from)
        .to_vec();
        names.extend((0..k).map(|i| format!("status_{i}")));
        if self.belief {
            names.extend((0..=k).map(|l| {
                format!(
                    "belief_{}",
                    tandem_model::Intention::from_label(l, k).name()
                )
            }));
        }
        names
    }

    /// The number of objects k.
    #[getter]
    fn objects_count(&self) -> usize {
        self.objects()
    }

    /// The grid's (width, height).
    #[getter]
    fn shape(&self) -> (u16, u16) {
        let s = self.domain().scenario();
        (s.width, s.height)
    }

    /// The cut-off of an episode, in steps.
    #[getter]
    fn horizon(&self) -> u32 {
        self.horizon
    }

    /// The scenario's name (or file).
    #[getter]
    fn scenario(&self) -> String {
        self.model.label().to_string()
    }

    /// Whether the robot's belief is tracked in the enumerated model (False: through the
    /// generative model).
    #[getter]
    fn enumerated(&self) -> bool {
        self.generative.is_none()
    }

    /// The batch seed of the episodes.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The index of the episode in progress in its batch.
    #[getter]
    fn episode(&self) -> u64 {
        self.episode
    }

    /// Steps taken in the episode.
    #[getter]
    fn t(&mut self) -> u32 {
        self.sim
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .as_ref()
            .map_or(0, |sim| sim.t())
    }

    /// The episode's metrics so far (`tandem.simulate`'s names).
    fn metrics<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.sim()?;
        let m = sim.metrics().clone();
        metrics_dict(py, &m)
    }

    /// The events of the last step, by the design's names.
    fn events(&self) -> Vec<&'static str> {
        self.last.map_or(Vec::new(), |(_, o)| event_names(o.events))
    }

    /// The actions of the last step, (robot, human), or None before the first.
    fn last_actions(&self) -> Option<(usize, Option<usize>)> {
        self.last
            .map(|(a, o)| (a, o.human_action.map(Action::index)))
    }
}

/// How a belief is numbered, for messages.
fn numbering(generative: bool) -> &'static str {
    if generative {
        "its belief tracked by the generative model"
    } else {
        "its belief tracked in the enumerated model"
    }
}

/// The colour of object i.
fn object_colour(i: usize) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 8] = [
        [230, 159, 0],
        [0, 158, 115],
        [204, 121, 167],
        [240, 228, 66],
        [86, 180, 233],
        [213, 94, 0],
        [120, 94, 240],
        [100, 143, 255],
    ];
    PALETTE[i % PALETTE.len()]
}

/// The frame as RGB bytes, row by row.
fn rgb(d: &Domain, view: &DomainView) -> Vec<u8> {
    let s = d.scenario();
    let (w, h) = (usize::from(s.width), usize::from(s.height));
    let stride = w * CELL_PX * 3;
    let mut img = vec![0u8; h * CELL_PX * stride];
    // Paints the pixels of cell (cx, cy) whose offset (px, py) in the cell satisfies `inside`.
    let mut paint = |cx: usize, cy: usize, colour: [u8; 3], inside: &dyn Fn(i32, i32) -> bool| {
        for py in 0..CELL_PX {
            for px in 0..CELL_PX {
                if inside(px as i32, py as i32) {
                    let at = (cy * CELL_PX + py) * stride + (cx * CELL_PX + px) * 3;
                    img[at..at + 3].copy_from_slice(&colour);
                }
            }
        }
    };
    let half = (CELL_PX / 2) as i32;
    let full = |_: i32, _: i32| true;
    let tile = |px: i32, py: i32| px > 0 && py > 0;
    let diamond = |r: i32| move |px: i32, py: i32| (px - half).abs() + (py - half).abs() <= r;
    let square = |px: i32, py: i32| {
        (4..CELL_PX as i32 - 4).contains(&px) && (4..CELL_PX as i32 - 4).contains(&py)
    };
    let disc = |px: i32, py: i32| (px - half).pow(2) + (py - half).pow(2) <= (half - 3).pow(2);
    for cy in 0..h {
        for cx in 0..w {
            let c = d.cell_index(cx as u16, cy as u16);
            paint(cx, cy, [200, 200, 200], &full);
            let floor = if d.is_wall(c) {
                [60, 60, 60]
            } else if c == d.box_cell() {
                [150, 100, 50]
            } else {
                [240, 240, 240]
            };
            paint(cx, cy, floor, &tile);
        }
    }
    for (i, &status) in view.objects.iter().enumerate() {
        if status == Status::Floor {
            let (cx, cy) = d.cell_xy(d.object_cell(i));
            paint(
                usize::from(cx),
                usize::from(cy),
                object_colour(i),
                &diamond(half - 5),
            );
        }
    }
    let robot = (usize::from(view.robot[0]), usize::from(view.robot[1]));
    paint(robot.0, robot.1, [40, 90, 200], &square);
    let human = (usize::from(view.human[0]), usize::from(view.human[1]));
    paint(human.0, human.1, [200, 50, 50], &disc);
    for ((cx, cy), load) in [(robot, view.robot_load), (human, view.human_load)] {
        if let Some(i) = load {
            paint(cx, cy, object_colour(i), &diamond(half / 2));
        }
    }
    img
}
