//! The solver catalog: every solver of this crate by name, with its settings
//! ([`SolverSpec`]), and the one entry point [`solve`] that the command line, xtask, the tests
//! and library users all call.
//!
//! The run loop ([`crate::core::run`]) knows no solver; this module is the only place that
//! knows them all. Adding a solver is its own file or folder (a type implementing
//! [`Solver`](crate::Solver)) plus one entry here: a [`SolverKind`] variant with its settings,
//! its name in [`SolverKind::NAMES`] and [`SolverKind::name`], its defaults in
//! [`SolverKind::from_name`] and [`SolverKind::default_target`], and its arm of [`solve`]
//! (ARCHITECTURE.md, "Adding a solver", says the same with the CLI's part).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;

use rand::Rng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{AlphaVectorPolicy, Belief, JointMdp, Momdp, OnlineModel, Policy};

use crate::bounds::blind::BlindBound;
use crate::bounds::fib::FastInformedBound;
use crate::core::budget::Budget;
use crate::core::run::{Convergence, Progress, Report, RunOutput, Target, TerminationReason, run};
use crate::core::sweep::Sweep;
use crate::error::SolverError;
use crate::exact::{ExactConfig, IncrementalPruning};
use crate::grid::belief_mdp::{BeliefGridPolicy, BeliefMdp, BeliefMdpConfig};
use crate::mdp::mmdp::{JointActionPolicy, Mmdp};
use crate::mdp::qmdp::Qmdp;
use crate::mdp::value_iteration::{MdpPolicy, ValueIteration};
use crate::online::belief_tree::{OnlineConfig, OnlinePolicy};
use crate::online::explicit::ExplicitModel;
use crate::online::pomcp::{PomcpConfig, PomcpPolicy, Rollout};
use crate::point_based::pbvi::{Pbvi, PbviConfig};
use crate::point_based::perseus::{Perseus, PerseusConfig};
use crate::search::{SarsopStyleSearch, SearchConfig};

/// POMCP's settings as a specification holds them: those that default from the model (the
/// depth from its discount, the exploration constant from its rewards) stay `None` until
/// [`PomcpSettings::resolve`] meets the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PomcpSettings {
    /// Simulations per decision.
    pub simulations: u32,
    /// States drawn from the belief at each decision [default: the simulations; at most
    /// [`POMCP_MAX_PARTICLES`](crate::POMCP_MAX_PARTICLES), or the settings are refused].
    pub particles: Option<u32>,
    /// The most steps a simulation takes [default: until γ^t < 0.01, at most 1000]; also the
    /// rollout depth unless that is given.
    pub depth: Option<u32>,
    /// The most steps of a rollout from a new node [default: the depth].
    pub rollout_depth: Option<u32>,
    /// How rollouts act [default: the model's own actions and values, uniform random
    /// actions on an undiscounted model].
    pub rollout: Option<Rollout>,
    /// The UCB1 exploration constant [default: max R - min R of the model].
    pub exploration: Option<f64>,
    /// The seed of the estimate at b0 (a decision draws from the generator it is handed).
    pub seed: u64,
}

impl PomcpSettings {
    /// `simulations` per decision, every other setting from the model, seed 0.
    pub fn new(simulations: u32) -> Self {
        PomcpSettings {
            simulations,
            particles: None,
            depth: None,
            rollout_depth: None,
            rollout: None,
            exploration: None,
            seed: 0,
        }
    }

    /// The planner's settings on an explicit model.
    pub fn resolve(&self, model: &Momdp) -> PomcpConfig {
        self.apply(PomcpConfig::for_model(model, self.simulations))
    }

    /// The planner's settings on any online model.
    pub fn resolve_online(&self, model: &dyn OnlineModel) -> PomcpConfig {
        self.apply(PomcpConfig::for_online(model, self.simulations))
    }

    fn apply(&self, defaults: PomcpConfig) -> PomcpConfig {
        let mut config = defaults;
        config.particles = self.particles.unwrap_or(
            self.simulations
                .min(crate::online::pomcp::POMCP_MAX_PARTICLES),
        );
        if let Some(d) = self.depth {
            config.max_depth = d;
            config.rollout_depth = d;
        }
        if let Some(d) = self.rollout_depth {
            config.rollout_depth = d;
        }
        if let Some(r) = self.rollout {
            config.rollout = r;
            // Uniform rollouts count 0 after their last step: they run to full depth unless
            // told otherwise, as in the paper.
            if r == Rollout::Uniform && self.rollout_depth.is_none() {
                config.rollout_depth = config.max_depth;
            }
        }
        if let Some(c) = self.exploration {
            config.exploration = c;
        }
        config
    }
}

/// The settings of `belief-tree`: the planner's (which policy files store) and the seed of its
/// estimate at b0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OnlineSettings {
    /// The planner's settings.
    pub planner: OnlineConfig,
    /// The seed of the estimate at b0 (it draws numbers only for rollouts).
    pub seed: u64,
}

impl OnlineSettings {
    /// The planner with these settings, seed 0.
    pub fn new(planner: OnlineConfig) -> Self {
        OnlineSettings { planner, seed: 0 }
    }
}

/// Which solver, with its own settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum SolverKind {
    /// MDP value iteration on the full state, as if the hidden part were seen.
    ValueIteration {
        /// The sweep order.
        sweep: Sweep,
    },
    /// QMDP.
    Qmdp {
        /// The sweep order.
        sweep: Sweep,
    },
    /// The MMDP over joint actions of robot and human (needs [`Problem::with_joint`]).
    Mmdp {
        /// The sweep order.
        sweep: Sweep,
    },
    /// The Freudenthal belief-grid MDP.
    BeliefMdp(BeliefMdpConfig),
    /// The fast informed bound.
    Fib {
        /// The sweep order.
        sweep: Sweep,
    },
    /// The best blind policy.
    Blind {
        /// The sweep order.
        sweep: Sweep,
    },
    /// Point-based value iteration.
    Pbvi(PbviConfig),
    /// Perseus.
    Perseus(PerseusConfig),
    /// The SARSOP-style search with both bounds.
    Sarsop(SearchConfig),
    /// Exact value iteration with incremental pruning (tiny models only).
    Exact(ExactConfig),
    /// POMCP, the particle-based online planner.
    Pomcp(PomcpSettings),
    /// `belief-tree` (alias `online`): the belief-tree search with exact branching and
    /// heuristic leaves.
    BeliefTree(OnlineSettings),
}

impl SolverKind {
    /// Every solver's name, in the catalog's order (the paper's three first).
    pub const NAMES: [&'static str; 12] = [
        "qmdp",
        "mmdp",
        "belief-mdp",
        "fib",
        "blind",
        "pbvi",
        "perseus",
        "sarsop",
        "exact",
        "pomcp",
        "belief-tree",
        "value-iteration",
    ];

    /// Other names a solver answers to, with the name each stands for: `online` was the
    /// belief-tree planner's name before it was named for what it is, and stays so that no
    /// script, study file or policy file breaks. Reports and policy files give the
    /// solver's name ([`SolverKind::name`]), never an alias.
    pub const ALIASES: [(&'static str, &'static str); 1] = [("online", "belief-tree")];

    /// The name `name` stands for: itself for a solver's name, the solver's for an alias,
    /// None for anything else.
    pub fn canonical(name: &str) -> Option<&'static str> {
        Self::NAMES
            .iter()
            .copied()
            .find(|&n| n == name)
            .or_else(|| {
                Self::ALIASES
                    .iter()
                    .find(|(alias, _)| *alias == name)
                    .map(|&(_, n)| n)
            })
    }

    /// The aliases of this solver (see [`SolverKind::ALIASES`]).
    pub fn aliases(&self) -> Vec<&'static str> {
        let name = self.name();
        Self::ALIASES
            .iter()
            .filter(|(_, n)| *n == name)
            .map(|&(alias, _)| alias)
            .collect()
    }

    /// The solver's name (as [`SolverKind::NAMES`], reports and policy files give it).
    pub fn name(&self) -> &'static str {
        match self {
            SolverKind::ValueIteration { .. } => "value-iteration",
            SolverKind::Qmdp { .. } => "qmdp",
            SolverKind::Mmdp { .. } => "mmdp",
            SolverKind::BeliefMdp(_) => "belief-mdp",
            SolverKind::Fib { .. } => "fib",
            SolverKind::Blind { .. } => "blind",
            SolverKind::Pbvi(_) => "pbvi",
            SolverKind::Perseus(_) => "perseus",
            SolverKind::Sarsop(_) => "sarsop",
            SolverKind::Exact(_) => "exact",
            SolverKind::Pomcp(_) => "pomcp",
            SolverKind::BeliefTree(_) => "belief-tree",
        }
    }

    /// What the solver is, in a line (for `tandem solvers` and the docs).
    pub fn description(&self) -> &'static str {
        match self {
            SolverKind::ValueIteration { .. } => {
                "MDP value iteration on the full state, as if the hidden part were seen"
            }
            SolverKind::Qmdp { .. } => "QMDP: the MDP's action values weighed by the belief",
            SolverKind::Mmdp { .. } => {
                "the MMDP over joint robot-human actions, the robot's part executed (scenarios)"
            }
            SolverKind::BeliefMdp(_) => {
                "the Freudenthal belief-grid MDP at a fixed resolution (Lovejoy)"
            }
            SolverKind::Fib { .. } => "the fast informed bound (an upper bound)",
            SolverKind::Blind { .. } => "the best blind policy (a lower bound)",
            SolverKind::Pbvi(_) => "point-based value iteration over a growing belief set",
            SolverKind::Perseus(_) => "Perseus: randomised point-based backups",
            SolverKind::Sarsop(_) => {
                "heuristic search with both bounds (SARSOP-style), anytime, to a gap target"
            }
            SolverKind::Exact(_) => "exact value iteration with incremental pruning (tiny models)",
            SolverKind::Pomcp(_) => "POMCP: Monte-Carlo tree search over particles, at every step",
            SolverKind::BeliefTree(_) => {
                "a belief-tree search with exact branching at every step, on any model size"
            }
        }
    }

    /// The solver called `name`, with its default settings.
    /// An alias ([`SolverKind::ALIASES`]) gives the solver it stands for.
    pub fn from_name(name: &str) -> Option<SolverKind> {
        let gs = Sweep::GaussSeidel;
        Some(match Self::canonical(name)? {
            "value-iteration" => SolverKind::ValueIteration { sweep: gs },
            "qmdp" => SolverKind::Qmdp { sweep: gs },
            "mmdp" => SolverKind::Mmdp { sweep: gs },
            "belief-mdp" => SolverKind::BeliefMdp(BeliefMdpConfig::default()),
            "fib" => SolverKind::Fib { sweep: gs },
            "blind" => SolverKind::Blind { sweep: gs },
            "pbvi" => SolverKind::Pbvi(PbviConfig::new(1000, 0)),
            "perseus" => SolverKind::Perseus(PerseusConfig::new(1000, 0)),
            "sarsop" => SolverKind::Sarsop(SearchConfig::default()),
            "exact" => SolverKind::Exact(ExactConfig::new()),
            "pomcp" => SolverKind::Pomcp(PomcpSettings::new(1000)),
            "belief-tree" => SolverKind::BeliefTree(OnlineSettings::new(
                OnlineConfig::simulations(ONLINE_DEFAULT_SIMULATIONS),
            )),
            _ => return None,
        })
    }

    /// The target a run of this solver stops at unless told otherwise: a gap of 1e-3 for the
    /// search, a residual of 1e-6 for the others (POMCP does no offline iterations).
    pub fn default_target(&self) -> Target {
        match self {
            SolverKind::Sarsop(_) => Target::Gap(1e-3),
            _ => Target::Residual(1e-6),
        }
    }

    /// Whether the solver's iterations report bounds (so that a gap target applies), rather
    /// than a residual.
    pub fn measures_gap(&self) -> bool {
        matches!(self, SolverKind::Sarsop(_))
    }

    /// Whether the solver plans online (a policy file holds its settings, not a solution;
    /// it needs no enumerated model: [`solve_online`] runs it on any [`OnlineModel`]).
    pub fn plans_online(&self) -> bool {
        matches!(self, SolverKind::Pomcp(_) | SolverKind::BeliefTree(_))
    }

    /// The sweep order, for the solvers that sweep.
    pub fn sweep_mut(&mut self) -> Option<&mut Sweep> {
        match self {
            SolverKind::ValueIteration { sweep }
            | SolverKind::Qmdp { sweep }
            | SolverKind::Mmdp { sweep }
            | SolverKind::Fib { sweep }
            | SolverKind::Blind { sweep }
            | SolverKind::BeliefMdp(BeliefMdpConfig { sweep, .. }) => Some(sweep),
            _ => None,
        }
    }
}

/// A solver, its settings and when it stops: what [`solve`] runs.
///
/// `"sarsop".parse::<SolverSpec>()` gives a solver with its default settings and target;
/// [`SolverSpec::with_target`] and [`SolverSpec::max_iterations`] change when it stops.
///
/// ```
/// use tandem_solvers::{SolverKind, SolverSpec, Target};
/// let spec: SolverSpec = "sarsop".parse().unwrap();
/// assert_eq!(spec.convergence.target, Target::Gap(1e-3));
/// assert_eq!(spec.to_string(), "sarsop");
/// assert!("sarsopp".parse::<SolverSpec>().is_err());
/// assert_eq!(SolverKind::NAMES.len(), 12);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverSpec {
    /// The solver and its settings.
    pub solver: SolverKind,
    /// Its target and iteration cap.
    pub convergence: Convergence,
}

impl SolverSpec {
    /// `solver` with its default target and no iteration cap.
    pub fn new(solver: SolverKind) -> SolverSpec {
        SolverSpec {
            convergence: Convergence {
                target: solver.default_target(),
                max_iterations: None,
            },
            solver,
        }
    }

    /// The same, stopping at `target`.
    pub fn with_target(mut self, target: Target) -> SolverSpec {
        self.convergence.target = target;
        self
    }

    /// The same, stopping after `n` iterations at most.
    pub fn max_iterations(mut self, n: u64) -> SolverSpec {
        self.convergence.max_iterations = Some(n);
        self
    }

    /// The solver's name.
    pub fn name(&self) -> &'static str {
        self.solver.name()
    }

    /// Why this specification cannot run, if it cannot: a target that is not a finite
    /// number at least 0, or one of the kind the solver does not measure.
    pub fn check(&self) -> Result<(), SolverError> {
        let t = self.convergence.target;
        if !(t.value().is_finite() && t.value() >= 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "target",
                reason: format!("{} is not a finite number at least 0", t.value()),
            });
        }
        if t.is_gap() != self.solver.measures_gap() && !self.solver.plans_online() {
            return Err(SolverError::InvalidParameter {
                name: "target",
                reason: if t.is_gap() {
                    format!(
                        "{} converges on a residual; a gap target applies to sarsop",
                        self.name()
                    )
                } else {
                    format!("{} converges on its bound gap, not a residual", self.name())
                },
            });
        }
        Ok(())
    }
}

impl fmt::Display for SolverSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of [`SolverKind::NAMES`] (its message suggests the nearest).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown solver `{0}`{hint}; the solvers are {names}",
    hint = tandem_pomdp::nearest(&self.0, &SolverKind::NAMES)
        .map(|n| format!(" (did you mean `{n}`?)"))
        .unwrap_or_default(),
    names = SolverKind::NAMES.join(", ")
)]
pub struct UnknownSolver(pub String);

impl FromStr for SolverSpec {
    type Err = UnknownSolver;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::from_name(s)
            .map(SolverSpec::new)
            .ok_or_else(|| UnknownSolver(s.to_string()))
    }
}

/// What a solver is given: the model the robot plans with and, for the MMDP, the
/// joint-action model of robot and human over the same observed parts.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The model.
    pub model: Arc<Momdp>,
    /// The joint-action MDP, where there is one.
    pub joint: Option<Arc<JointMdp>>,
}

impl Problem {
    /// The problem of `model` alone.
    pub fn new(model: impl Into<Arc<Momdp>>) -> Problem {
        Problem {
            model: model.into(),
            joint: None,
        }
    }

    /// The same problem with its joint-action model.
    pub fn with_joint(mut self, joint: impl Into<Arc<JointMdp>>) -> Problem {
        self.joint = Some(joint.into());
        self
    }
}

impl From<Momdp> for Problem {
    fn from(model: Momdp) -> Problem {
        Problem::new(model)
    }
}

impl From<Arc<Momdp>> for Problem {
    fn from(model: Arc<Momdp>) -> Problem {
        Problem::new(model)
    }
}

/// A policy of any kind the solvers make, acting on the model it was solved for (or loaded
/// with).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum SolvedPolicy {
    /// Alpha vectors per observed part (QMDP, the bounds, point-based, search, exact).
    AlphaVectors(AlphaVectorPolicy),
    /// The MMDP's joint action per observed part (the robot's part executed).
    JointAction(JointActionPolicy),
    /// The belief-MDP's grid values with one-step lookahead.
    BeliefGrid(BeliefGridPolicy),
    /// MDP value iteration's greedy table.
    Mdp(MdpPolicy),
    /// POMCP, planning at every decision.
    Pomcp(PomcpPolicy),
    /// `belief-tree`, planning at every decision.
    Online(OnlinePolicy),
}

impl SolvedPolicy {
    fn inner(&self) -> &dyn Policy {
        match self {
            SolvedPolicy::AlphaVectors(p) => p,
            SolvedPolicy::JointAction(p) => p,
            SolvedPolicy::BeliefGrid(p) => p,
            SolvedPolicy::Mdp(p) => p,
            SolvedPolicy::Pomcp(p) => p,
            SolvedPolicy::Online(p) => p,
        }
    }

    /// The alpha vectors, for the policies that are alpha vectors.
    pub fn alpha_vectors(&self) -> Option<&AlphaVectorPolicy> {
        match self {
            SolvedPolicy::AlphaVectors(p) => Some(p),
            _ => None,
        }
    }

    /// The same policy, whose online decisions (if it plans online) stop early when `budget`
    /// says stop.
    pub fn with_budget(self, budget: Budget) -> SolvedPolicy {
        match self {
            SolvedPolicy::Pomcp(p) => SolvedPolicy::Pomcp(p.with_budget(budget)),
            SolvedPolicy::Online(p) => SolvedPolicy::Online(p.with_budget(budget)),
            other => other,
        }
    }
}

impl Policy for SolvedPolicy {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        self.inner().action(belief, rng)
    }

    fn value(&self, belief: &Belief) -> Option<f64> {
        self.inner().value(belief)
    }
}

/// A solved policy, the specification it was solved with, and the report of the run.
#[derive(Clone, Debug)]
pub struct Solved {
    /// What was run.
    pub spec: SolverSpec,
    /// The policy.
    pub policy: SolvedPolicy,
    /// What the run computed and why it stopped.
    pub report: Report,
}

/// Runs the solver of `spec` on `problem` within `budget`, calling `observer` after every
/// completed iteration, and returns the policy with the report.
///
/// The report's clock starts here, so set-up (starting bounds, belief grids, point
/// collection) counts in its time, and the budget's deadline and memory limit bound set-up
/// as they bound the iterations. Errors are refusals before solving (an undiscounted model,
/// values that could overflow ([`tandem_pomdp::Momdp::check_value_scale`]), a model too
/// large for the solver, settings out of range) or a stop during a set-up that has no policy
/// to keep yet ([`SolverError::Stopped`]).
///
/// ```
/// use tandem_pomdp::parse_pomdp;
/// use tandem_solvers::{Budget, Problem, SolverSpec, TerminationReason, solve};
/// let tiger = parse_pomdp(
///     "discount: 0.95 values: reward states: left right actions: listen open-left open-right
///      observations: hear-left hear-right
///      T: listen identity  T: open-left uniform  T: open-right uniform
///      O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
///      R: listen : * : * : * -1
///      R: open-left : left : * : * -100  R: open-left : right : * : * 10
///      R: open-right : left : * : * 10  R: open-right : right : * : * -100",
/// )
/// .unwrap();
/// let spec: SolverSpec = "sarsop".parse().unwrap();
/// let solved = solve(&spec, &Problem::new(tiger), &Budget::unlimited(), |_| {}).unwrap();
/// assert_eq!(solved.report.termination, TerminationReason::Converged);
/// let (lo, up) = (solved.report.lower_b0.unwrap(), solved.report.upper_b0.unwrap());
/// assert!(lo <= 19.372 && 19.371 <= up && up - lo <= 1e-3);
/// ```
pub fn solve(
    spec: &SolverSpec,
    problem: &Problem,
    budget: &Budget,
    observer: impl FnMut(&Progress),
) -> Result<Solved, SolverError> {
    let started = Instant::now();
    spec.check()?;
    let model = &problem.model;
    model.check_value_scale()?;
    let c = &spec.convergence;
    let alpha = |o: RunOutput<AlphaVectorPolicy>| (SolvedPolicy::AlphaVectors(o.policy), o.report);
    // Value iteration's target is a residual (`check` refuses a gap): each closed part of
    // the model stops being swept once its residual meets it.
    let residual = c.target.value();
    let (policy, report) = match &spec.solver {
        SolverKind::ValueIteration { sweep } => {
            let vi = ValueIteration::new(model, *sweep)?.freezing_components(residual);
            let o = run(vi, c, budget, started, observer);
            (SolvedPolicy::Mdp(o.policy), o.report)
        }
        SolverKind::Qmdp { sweep } => {
            let qmdp = Qmdp::new(model, *sweep)?.freezing_components(residual);
            alpha(run(qmdp, c, budget, started, observer))
        }
        SolverKind::Mmdp { sweep } => {
            let joint = problem
                .joint
                .as_ref()
                .ok_or_else(|| SolverError::Unsupported {
                    solver: "mmdp",
                    reason:
                        "it plans joint actions of the robot and the human, and the problem has \
                         no joint-action model (a scenario has one; a plain POMDP has not)"
                            .into(),
                })?;
            let mmdp = Mmdp::new(joint, *sweep)?.freezing_components(residual);
            let o = run(mmdp, c, budget, started, observer);
            (SolvedPolicy::JointAction(o.policy), o.report)
        }
        SolverKind::BeliefMdp(config) => {
            let solver = BeliefMdp::new(Arc::clone(model), config, budget)?;
            let o = run(solver, c, budget, started, observer);
            (SolvedPolicy::BeliefGrid(o.policy), o.report)
        }
        SolverKind::Fib { sweep } => alpha(run(
            FastInformedBound::new(model, *sweep)?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Blind { sweep } => alpha(run(
            BlindBound::new(model, *sweep)?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Pbvi(config) => alpha(run(
            Pbvi::new(model, config.clone(), budget)?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Perseus(config) => alpha(run(
            Perseus::new(model, config.clone(), budget)?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Sarsop(config) => alpha(run(
            SarsopStyleSearch::new(model, config.clone(), budget)?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Exact(config) => alpha(run(
            IncrementalPruning::new(model, config.clone())?,
            c,
            budget,
            started,
            observer,
        )),
        SolverKind::Pomcp(_) | SolverKind::BeliefTree(_) => {
            // The online planners see the explicit model with its bounds as heuristics.
            let explicit: Arc<dyn OnlineModel> =
                Arc::new(ExplicitModel::new(Arc::clone(model), budget)?);
            return plan_online(spec, explicit, budget, started);
        }
    };
    Ok(Solved {
        spec: spec.clone(),
        policy,
        report,
    })
}

/// The simulations per decision of `belief-tree` unless told otherwise.
pub const ONLINE_DEFAULT_SIMULATIONS: u32 = 1000;

/// Runs an online planner (`pomcp` or `belief-tree`) on any [`OnlineModel`], one that was never
/// enumerated included: it checks the settings and estimates the value at b0 by planning at
/// each initial belief with the seed of the settings; the policy plans at every decision.
/// Refuses, naming the enumerated model, a solver that needs one.
///
/// ```
/// use std::sync::Arc;
/// use tandem_pomdp::{OnlineModel, parse_pomdp};
/// use tandem_solvers::{Budget, ExplicitModel, SolverSpec, TerminationReason, solve_online};
/// let tiger = parse_pomdp(
///     "discount: 0.95 values: reward states: left right actions: listen open-left open-right
///      observations: hear-left hear-right
///      T: listen identity  T: open-left uniform  T: open-right uniform
///      O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
///      R: listen : * : * : * -1
///      R: open-left : left : * : * -100  R: open-left : right : * : * 10
///      R: open-right : left : * : * 10  R: open-right : right : * : * -100",
/// )
/// .unwrap();
/// let model: Arc<dyn OnlineModel> =
///     Arc::new(ExplicitModel::new(Arc::new(tiger), &Budget::unlimited()).unwrap());
/// let spec: SolverSpec = "belief-tree".parse().unwrap();
/// let solved = solve_online(&spec, model, &Budget::unlimited()).unwrap();
/// assert_eq!(solved.report.termination, TerminationReason::Online);
/// // A search over the belief tree finds more than listening forever (-20).
/// assert!(solved.report.value_b0 > 0.0);
/// ```
pub fn solve_online(
    spec: &SolverSpec,
    model: Arc<dyn OnlineModel>,
    budget: &Budget,
) -> Result<Solved, SolverError> {
    plan_online(spec, model, budget, Instant::now())
}

fn plan_online(
    spec: &SolverSpec,
    model: Arc<dyn OnlineModel>,
    budget: &Budget,
    started: Instant,
) -> Result<Solved, SolverError> {
    spec.check()?;
    let c = &spec.convergence;
    let (policy, value_b0, stop) = match &spec.solver {
        SolverKind::Pomcp(settings) => {
            let config = settings.resolve_online(&*model);
            let (policy, value, stop) =
                crate::online::pomcp::estimate_b0(model, config, settings.seed, budget)?;
            (SolvedPolicy::Pomcp(policy), value, stop)
        }
        SolverKind::BeliefTree(settings) => {
            let (policy, value, stop) = crate::online::belief_tree::estimate_b0(
                model,
                settings.planner.clone(),
                settings.seed,
                budget,
            )?;
            (SolvedPolicy::Online(policy), value, stop)
        }
        other => {
            return Err(SolverError::Unsupported {
                solver: other.name(),
                reason: "it needs the enumerated model; of the solvers, only pomcp and online \
                         plan on a model given by its belief-space step"
                    .into(),
            });
        }
    };
    let solution = crate::core::run::Solution::new((), value_b0);
    let termination = stop.map_or(TerminationReason::Online, Into::into);
    let report = Report::of_solution(spec.name(), c.target, termination, started, &solution);
    Ok(Solved {
        spec: spec.clone(),
        policy,
        report,
    })
}
