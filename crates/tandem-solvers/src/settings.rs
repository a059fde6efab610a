//! A solve's settings as a user gives them, by any front end ([`Settings`]), and the one
//! mapping of them onto a [`SolverSpec`]: [`SolverSpec::from_settings`] applies each setting
//! to the solver it belongs to and refuses a setting that does not apply, naming the
//! setting, the solvers it applies to and the solver given. Which setting applies to which
//! solver is [`Setting::applies`], a match over [`SolverKind`]: a new solver with a new
//! setting touches this crate only. Front ends only spell the settings ([`Spelling`]:
//! `--rollout-depth` on the command line, `rollout_depth=` in Python), so that both get the
//! same message for the same mistake.

use std::fmt;

use crate::catalog::{SolverKind, SolverSpec, UnknownSolver};
use crate::core::run::Target;
use crate::core::sweep::Sweep;
use crate::online::belief_tree::{DecisionBudget, MIN_TREE_BYTES, ONLINE_MAX_DEPTH};
use crate::online::pomcp::{POMCP_MAX_PARTICLES, Rollout};
use crate::search::UpperBound;

/// How a front end spells a setting in its messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Spelling {
    /// The command line's flags: `--rollout-depth`, `--epsilon 0.5`.
    Flag,
    /// Python's keyword arguments: `rollout_depth=`, `epsilon=0.5`.
    Keyword,
    /// Keys of a TOML file (the studio's study file): `rollout_depth`, `epsilon = 0.5`.
    Key,
}

impl Spelling {
    /// The setting `name` (kebab-case, as the command line's flag) in this spelling.
    pub fn name(self, name: &str) -> String {
        match self {
            Spelling::Flag => format!("--{name}"),
            Spelling::Keyword => format!("{}=", name.replace('-', "_")),
            Spelling::Key => name.replace('-', "_"),
        }
    }

    /// The setting `name` given `value`, in this spelling: `--epsilon nan`, `epsilon=nan`.
    pub fn with_value(self, name: &str, value: impl fmt::Display) -> String {
        match self {
            Spelling::Flag => format!("--{name} {value}"),
            Spelling::Keyword => format!("{}={value}", name.replace('-', "_")),
            Spelling::Key => format!("{} = {value}", name.replace('-', "_")),
        }
    }
}

/// One setting of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Setting {
    /// The residual target of the solvers that converge on a residual.
    Epsilon,
    /// The gap target of the search.
    TargetGap,
    /// The iteration cap.
    MaxIterations,
    /// The sweep order of value iteration.
    Sweep,
    /// The belief-MDP's grid resolution.
    Resolution,
    /// The seed of the randomised solvers.
    Seed,
    /// Belief points of PBVI and Perseus.
    Points,
    /// The search's upper-bound interpolation.
    Upper,
    /// Simulations per decision of the online planners.
    Simulations,
    /// Milliseconds per decision of `online`.
    TimePerStep,
    /// POMCP's particles.
    Particles,
    /// The online planners' depth.
    Depth,
    /// The online planners' rollout depth.
    RolloutDepth,
    /// POMCP's rollouts.
    Rollout,
    /// The online planners' exploration constant.
    Exploration,
    /// The memory of one decision's tree (`online`).
    DecisionMemory,
}

impl Setting {
    /// Every setting, in the order the command line lists them.
    pub const ALL: [Setting; 16] = [
        Setting::Epsilon,
        Setting::TargetGap,
        Setting::MaxIterations,
        Setting::Sweep,
        Setting::Resolution,
        Setting::Seed,
        Setting::Points,
        Setting::Upper,
        Setting::Simulations,
        Setting::TimePerStep,
        Setting::Particles,
        Setting::Depth,
        Setting::RolloutDepth,
        Setting::Rollout,
        Setting::Exploration,
        Setting::DecisionMemory,
    ];

    /// The setting's name, kebab-case (the command line's flag without its dashes).
    pub fn name(self) -> &'static str {
        match self {
            Setting::Epsilon => "epsilon",
            Setting::TargetGap => "target-gap",
            Setting::MaxIterations => "max-iterations",
            Setting::Sweep => "sweep",
            Setting::Resolution => "resolution",
            Setting::Seed => "seed",
            Setting::Points => "points",
            Setting::Upper => "upper",
            Setting::Simulations => "simulations",
            Setting::TimePerStep => "time-per-step",
            Setting::Particles => "particles",
            Setting::Depth => "depth",
            Setting::RolloutDepth => "rollout-depth",
            Setting::Rollout => "rollout",
            Setting::Exploration => "exploration",
            Setting::DecisionMemory => "decision-memory",
        }
    }

    /// Whether the setting applies to `solver`.
    pub fn applies(self, solver: &SolverKind) -> bool {
        use SolverKind as K;
        match self {
            Setting::Epsilon => !solver.measures_gap(),
            Setting::TargetGap | Setting::Upper => matches!(solver, K::Sarsop(_)),
            Setting::MaxIterations => true,
            Setting::Sweep => solver.clone().sweep_mut().is_some(),
            Setting::Resolution => matches!(solver, K::BeliefMdp(_)),
            Setting::Seed => matches!(
                solver,
                K::Pbvi(_) | K::Perseus(_) | K::Pomcp(_) | K::BeliefTree(_)
            ),
            Setting::Points => matches!(solver, K::Pbvi(_) | K::Perseus(_)),
            Setting::Simulations
            | Setting::Depth
            | Setting::RolloutDepth
            | Setting::Exploration => matches!(solver, K::Pomcp(_) | K::BeliefTree(_)),
            Setting::Particles | Setting::Rollout => matches!(solver, K::Pomcp(_)),
            Setting::TimePerStep | Setting::DecisionMemory => matches!(solver, K::BeliefTree(_)),
        }
    }

    /// The solvers the setting applies to, for messages: `pbvi and perseus`.
    pub fn solvers(self) -> String {
        let names: Vec<&str> = SolverKind::NAMES
            .iter()
            .copied()
            .filter(|n| SolverKind::from_name(n).is_some_and(|k| self.applies(&k)))
            .collect();
        match names.split_last() {
            None => String::new(),
            Some((last, [])) => last.to_string(),
            Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        }
    }
}

impl SolverKind {
    /// The settings that apply to this solver, in [`Setting::ALL`]'s order, without
    /// `max-iterations` (which every solver takes): what `tandem solvers` and
    /// `tandem.solvers()` list.
    pub fn settings(&self) -> Vec<Setting> {
        Setting::ALL
            .iter()
            .copied()
            .filter(|s| s.applies(self) && *s != Setting::MaxIterations)
            .collect()
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The settings of a solve, each `None` where the user gave none (the solver's default
/// then holds). Front ends fill it from their flags or keywords and call
/// [`SolverSpec::from_settings`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// The residual target (value iteration, QMDP, MMDP, the belief-MDP, FIB, blind, PBVI,
    /// Perseus, exact) [default: 1e-6].
    pub epsilon: Option<f64>,
    /// The search's gap target at b0 [default: an absolute gap of 1e-3].
    pub target_gap: Option<Target>,
    /// Stop after this many iterations.
    pub max_iterations: Option<u64>,
    /// The sweep order of value iteration [default: Gauss-Seidel].
    pub sweep: Option<Sweep>,
    /// The belief-MDP's resolution [default: 2].
    pub resolution: Option<u32>,
    /// The seed of PBVI, Perseus, POMCP and `online` [default: 0].
    pub seed: Option<u64>,
    /// Belief points of PBVI (at most) and Perseus [default: 1000].
    pub points: Option<usize>,
    /// The search's upper bound between its points [default: sawtooth].
    pub upper: Option<UpperBound>,
    /// Simulations per decision of POMCP and `online` [default: 1000].
    pub simulations: Option<u32>,
    /// Milliseconds per decision of `online`, instead of simulations.
    pub time_per_step: Option<u64>,
    /// POMCP's particles [default: the simulations].
    pub particles: Option<u32>,
    /// The most steps of a simulation of POMCP and `online`.
    pub depth: Option<u32>,
    /// The most steps of a rollout of POMCP and `online`.
    pub rollout_depth: Option<u32>,
    /// POMCP's rollouts [default: model].
    pub rollout: Option<Rollout>,
    /// The exploration constant of POMCP (absolute) and `online` (relative to the reward
    /// range).
    pub exploration: Option<f64>,
    /// The most bytes one decision's tree of `online` may take [default: 256 MiB].
    pub decision_memory: Option<u64>,
}

/// A setting that is wrong, or given to a solver it does not apply to.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SettingsError {
    /// No solver has this name.
    UnknownSolver(UnknownSolver),
    /// The setting does not apply to the solver.
    NotFor {
        /// The setting.
        setting: Setting,
        /// The solver given.
        solver: &'static str,
    },
    /// The setting's value is out of its range.
    Invalid {
        /// The setting.
        setting: Setting,
        /// The value, as given.
        value: String,
        /// What it must be.
        problem: String,
    },
    /// A setting that counts something was given 0.
    Zero {
        /// The setting.
        setting: Setting,
    },
    /// Two settings that cannot be given together.
    Conflict {
        /// The first.
        setting: Setting,
        /// The second.
        other: Setting,
        /// Why.
        problem: String,
    },
}

impl SettingsError {
    fn invalid(setting: Setting, value: impl fmt::Display, problem: impl Into<String>) -> Self {
        SettingsError::Invalid {
            setting,
            value: value.to_string(),
            problem: problem.into(),
        }
    }

    /// The setting the error is about, if it is about one.
    pub fn setting(&self) -> Option<Setting> {
        match self {
            SettingsError::UnknownSolver(_) => None,
            SettingsError::NotFor { setting, .. }
            | SettingsError::Zero { setting }
            | SettingsError::Invalid { setting, .. }
            | SettingsError::Conflict { setting, .. } => Some(*setting),
        }
    }

    /// The message in a front end's spelling of the settings.
    pub fn message(&self, spelling: Spelling) -> String {
        match self {
            SettingsError::UnknownSolver(e) => e.to_string(),
            SettingsError::NotFor { setting, solver } => {
                let hint = match setting {
                    Setting::Epsilon => format!(
                        " ({solver} converges on its bound gap: give {})",
                        spelling.name(Setting::TargetGap.name())
                    ),
                    _ => String::new(),
                };
                format!(
                    "{} applies to {} only, not to {solver}{hint}",
                    spelling.name(setting.name()),
                    setting.solvers()
                )
            }
            SettingsError::Zero { setting } => {
                format!("{} must be at least 1", spelling.name(setting.name()))
            }
            SettingsError::Invalid {
                setting,
                value,
                problem,
            } => format!(
                "{}: {}",
                spelling.with_value(setting.name(), value),
                spelled(problem, spelling)
            ),
            SettingsError::Conflict {
                setting,
                other,
                problem,
            } => format!(
                "{} and {} cannot be given together: {problem}",
                spelling.name(setting.name()),
                spelling.name(other.name())
            ),
        }
    }
}

impl fmt::Display for SettingsError {
    /// The message in the command line's spelling.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(Spelling::Flag))
    }
}

impl std::error::Error for SettingsError {}

/// `problem` with every `{setting}` in it (`{particles}`) spelled as `spelling` spells it.
fn spelled(problem: &str, spelling: Spelling) -> String {
    let mut out = problem.to_string();
    for setting in Setting::ALL {
        out = out.replace(
            &format!("{{{}}}", setting.name()),
            &spelling.name(setting.name()),
        );
    }
    out
}

/// A gap target as a user writes it: a number at least 0 (`1e-3`, an absolute gap), or a
/// percentage of the lower bound (`1%`).
pub fn parse_target_gap(s: &str) -> Result<Target, SettingsError> {
    let bad = || {
        SettingsError::invalid(
            Setting::TargetGap,
            s,
            "not a gap: give a number at least 0, like 1e-3, or a percentage, like 1%",
        )
    };
    let t = s.trim();
    let (number, relative) = match t.strip_suffix('%') {
        Some(n) => (n.trim(), true),
        None => (t, false),
    };
    let v: f64 = number.parse().map_err(|_| bad())?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(bad());
    }
    Ok(if relative {
        Target::RelativeGap(v / 100.0)
    } else {
        Target::Gap(v)
    })
}

/// The sweep order called `name` (`gauss-seidel` or `jacobi`).
pub fn parse_sweep(name: &str) -> Result<Sweep, SettingsError> {
    match name {
        "gauss-seidel" => Ok(Sweep::GaussSeidel),
        "jacobi" => Ok(Sweep::Jacobi),
        _ => Err(SettingsError::invalid(
            Setting::Sweep,
            name,
            "unknown sweep order (use gauss-seidel or jacobi)",
        )),
    }
}

/// POMCP's rollouts called `name` (`model` or `uniform`).
pub fn parse_rollout(name: &str) -> Result<Rollout, SettingsError> {
    match name {
        "model" => Ok(Rollout::Model),
        "uniform" => Ok(Rollout::Uniform),
        _ => Err(SettingsError::invalid(
            Setting::Rollout,
            name,
            "unknown rollout (use model or uniform)",
        )),
    }
}

/// The search's upper bound called `name` (`sawtooth` or `lp`).
pub fn parse_upper(name: &str) -> Result<UpperBound, SettingsError> {
    name.parse::<UpperBound>().map_err(|_| {
        SettingsError::invalid(
            Setting::Upper,
            name,
            format!(
                "unknown upper bound (use {})",
                UpperBound::NAMES.join(" or ")
            ),
        )
    })
}

/// A size in bytes as a user writes it (`64M`, `1GiB`), for `decision_memory`.
pub fn parse_decision_memory(s: &str) -> Result<u64, SettingsError> {
    tandem_pomdp::parse_bytes(s).map_err(|e| SettingsError::invalid(Setting::DecisionMemory, s, e))
}

/// `value` for a setting that counts something: at least 1.
fn at_least_one(setting: Setting, value: Option<u64>) -> Result<(), SettingsError> {
    match value {
        Some(0) => Err(SettingsError::Zero { setting }),
        _ => Ok(()),
    }
}

/// A finite number at least 0.
fn non_negative(setting: Setting, value: Option<f64>, what: &str) -> Result<(), SettingsError> {
    match value {
        Some(v) if !(v.is_finite() && v >= 0.0) => Err(SettingsError::invalid(
            setting,
            v,
            format!("{what} must be a finite number at least 0"),
        )),
        _ => Ok(()),
    }
}

impl Settings {
    /// The settings given (not `None`), in [`Setting::ALL`]'s order.
    pub fn given(&self) -> Vec<Setting> {
        let given = |s: Setting| -> bool {
            match s {
                Setting::Epsilon => self.epsilon.is_some(),
                Setting::TargetGap => self.target_gap.is_some(),
                Setting::MaxIterations => self.max_iterations.is_some(),
                Setting::Sweep => self.sweep.is_some(),
                Setting::Resolution => self.resolution.is_some(),
                Setting::Seed => self.seed.is_some(),
                Setting::Points => self.points.is_some(),
                Setting::Upper => self.upper.is_some(),
                Setting::Simulations => self.simulations.is_some(),
                Setting::TimePerStep => self.time_per_step.is_some(),
                Setting::Particles => self.particles.is_some(),
                Setting::Depth => self.depth.is_some(),
                Setting::RolloutDepth => self.rollout_depth.is_some(),
                Setting::Rollout => self.rollout.is_some(),
                Setting::Exploration => self.exploration.is_some(),
                Setting::DecisionMemory => self.decision_memory.is_some(),
            }
        };
        Setting::ALL.into_iter().filter(|&s| given(s)).collect()
    }

    /// Checks each value against its range, whatever the solver.
    fn check_values(&self) -> Result<(), SettingsError> {
        at_least_one(Setting::Points, self.points.map(|p| p as u64))?;
        at_least_one(Setting::Simulations, self.simulations.map(u64::from))?;
        at_least_one(Setting::TimePerStep, self.time_per_step)?;
        at_least_one(Setting::Particles, self.particles.map(u64::from))?;
        at_least_one(Setting::Depth, self.depth.map(u64::from))?;
        at_least_one(Setting::Resolution, self.resolution.map(u64::from))?;
        at_least_one(Setting::MaxIterations, self.max_iterations)?;
        non_negative(Setting::Epsilon, self.epsilon, "the residual target")?;
        non_negative(
            Setting::Exploration,
            self.exploration,
            "the exploration constant",
        )?;
        if let Some(t) = self.target_gap {
            if !t.is_gap() {
                return Err(SettingsError::invalid(
                    Setting::TargetGap,
                    t.value(),
                    "a gap target is a gap or a relative gap",
                ));
            }
            non_negative(Setting::TargetGap, Some(t.value()), "the gap target")?;
        }
        if let Some(d) = self.depth
            && d > ONLINE_MAX_DEPTH
        {
            return Err(SettingsError::invalid(
                Setting::Depth,
                d,
                format!("a simulation goes at most {ONLINE_MAX_DEPTH} steps deep"),
            ));
        }
        if let Some(d) = self.rollout_depth
            && d > ONLINE_MAX_DEPTH
        {
            return Err(SettingsError::invalid(
                Setting::RolloutDepth,
                d,
                format!("a rollout takes at most {ONLINE_MAX_DEPTH} steps"),
            ));
        }
        if let Some(bytes) = self.decision_memory
            && bytes < MIN_TREE_BYTES
        {
            return Err(SettingsError::invalid(
                Setting::DecisionMemory,
                tandem_pomdp::Bytes(bytes),
                format!(
                    "a decision's tree needs at least 64 KiB ({MIN_TREE_BYTES} bytes) to hold \
                     its root's children (in sizes K is 1000 bytes and KiB 1024: 64K is 64000 \
                     bytes, 64KiB is {MIN_TREE_BYTES})"
                ),
            ));
        }
        if self.simulations.is_some() && self.time_per_step.is_some() {
            return Err(SettingsError::Conflict {
                setting: Setting::Simulations,
                other: Setting::TimePerStep,
                problem: "a decision runs for a number of simulations or for a time".into(),
            });
        }
        Ok(())
    }
}

impl SolverSpec {
    /// The solver `name` with its defaults, then every setting given applied to it: a
    /// setting the solver does not have is refused (naming it, the solvers it applies to
    /// and the solver given), and so is a value out of its range.
    pub fn from_settings(name: &str, settings: &Settings) -> Result<SolverSpec, SettingsError> {
        let mut spec: SolverSpec = name.parse().map_err(SettingsError::UnknownSolver)?;
        settings.check_values()?;
        let solver = spec.name();
        if let Some(&setting) = settings.given().iter().find(|s| !s.applies(&spec.solver)) {
            return Err(SettingsError::NotFor { setting, solver });
        }
        let s = settings;
        if let Some(sweep) = s.sweep
            && let Some(slot) = spec.solver.sweep_mut()
        {
            *slot = sweep;
        }
        match &mut spec.solver {
            SolverKind::BeliefMdp(c) => {
                if let Some(m) = s.resolution {
                    c.resolution = m;
                }
            }
            SolverKind::Pbvi(c) => {
                if let Some(seed) = s.seed {
                    c.seed = seed;
                }
                if let Some(p) = s.points {
                    c.max_points = p;
                }
            }
            SolverKind::Perseus(c) => {
                if let Some(seed) = s.seed {
                    c.seed = seed;
                }
                if let Some(p) = s.points {
                    c.points = p;
                }
            }
            SolverKind::Sarsop(c) => {
                if let Some(upper) = s.upper {
                    c.upper = upper;
                }
            }
            SolverKind::Pomcp(p) => {
                match (s.simulations, s.particles) {
                    (_, Some(n)) if n > POMCP_MAX_PARTICLES => {
                        return Err(SettingsError::invalid(
                            Setting::Particles,
                            n,
                            format!(
                                "pomcp draws at most {POMCP_MAX_PARTICLES} (2^24) particles per \
                                 decision"
                            ),
                        ));
                    }
                    (Some(n), None) if n > POMCP_MAX_PARTICLES => {
                        return Err(SettingsError::invalid(
                            Setting::Simulations,
                            n,
                            format!(
                                "{{particles}} defaults to the simulations, and pomcp draws at \
                                 most {POMCP_MAX_PARTICLES} (2^24) particles per decision; give \
                                 {{particles}} N with N at most {POMCP_MAX_PARTICLES}"
                            ),
                        ));
                    }
                    _ => {}
                }
                if let Some(seed) = s.seed {
                    p.seed = seed;
                }
                if let Some(n) = s.simulations {
                    p.simulations = n;
                }
                p.particles = s.particles;
                p.depth = s.depth;
                p.rollout_depth = s.rollout_depth;
                p.rollout = s.rollout;
                p.exploration = s.exploration;
            }
            SolverKind::BeliefTree(o) => {
                if let Some(seed) = s.seed {
                    o.seed = seed;
                }
                let c = &mut o.planner;
                if let Some(n) = s.simulations {
                    c.budget = DecisionBudget::Simulations(n);
                }
                if let Some(millis) = s.time_per_step {
                    c.budget = DecisionBudget::Time { millis };
                }
                c.max_depth = s.depth;
                if let Some(d) = s.rollout_depth {
                    c.rollout_depth = d;
                }
                if let Some(e) = s.exploration {
                    c.exploration = e;
                }
                if let Some(bytes) = s.decision_memory {
                    c.max_tree_bytes = bytes;
                }
            }
            _ => {}
        }
        if let Some(t) = s.target_gap {
            spec = spec.with_target(t);
        }
        if let Some(e) = s.epsilon {
            spec = spec.with_target(Target::Residual(e));
        }
        if let Some(n) = s.max_iterations {
            spec = spec.max_iterations(n);
        }
        Ok(spec)
    }
}
