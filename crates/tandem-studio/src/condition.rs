//! A study's conditions made ready to play: each scenario loaded and each robot solved (or
//! its policy file read) once at start-up, through `tandem-io` as every front end does, and
//! the world a session of the condition steps in.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use serde_json::{Value, json};
use tandem_humans::{DrivenHuman, HumanInput};
use tandem_io::{
    Enumerate, Error, Limits, Model, Result, check_values, load_model, load_model_and_policy,
    solve_model,
};
use tandem_model::{DomainModel, Generative, GreedyRobot, Scenario};
use tandem_pomdp::{Momdp, Policy};
use tandem_sim::{DomainWorld, GenerativeWorld, ScenarioWorld};
use tandem_solvers::{Budget, Progress, SolverSpec, Spelling, TerminationReason};

use crate::study::{ConditionSpec, RobotSpec, Study};

/// What start-up reports while it loads and solves (the command line shows it on stderr).
#[derive(Debug)]
pub enum Startup<'a> {
    /// A condition's scenario is being loaded.
    Loading {
        /// The condition.
        condition: &'a str,
        /// Its scenario.
        scenario: &'a str,
    },
    /// A condition's robot is being solved.
    Solving {
        /// The condition.
        condition: &'a str,
        /// The solver.
        solver: String,
    },
    /// An iteration of that solve.
    Progress(&'a Progress),
    /// The condition is ready.
    Ready {
        /// The condition.
        condition: &'a str,
        /// The robot's name.
        robot: &'a str,
    },
}

/// The models a session's world is built on.
#[derive(Clone)]
pub enum Models {
    /// An enumerated scenario: the robot's belief lives in the MOMDP.
    Enumerated {
        /// The domain and its state space.
        domain: Arc<DomainModel>,
        /// The MOMDP.
        momdp: Arc<Momdp>,
    },
    /// A scenario kept as its generative model (online planners, the greedy robot).
    Generative(Arc<Generative>),
}

/// A condition ready to play.
pub struct Condition {
    /// What the study file says.
    pub spec: ConditionSpec,
    /// The scenario.
    pub scenario: Scenario,
    /// The models the world is built on.
    pub models: Models,
    /// The robot.
    pub policy: Arc<dyn Policy>,
    /// The robot's name as the export records it: the solver, `greedy`, or a policy file's
    /// solver and path (`"qmdp (robot.policy)"`).
    pub robot: String,
    /// The episode's cut-off.
    pub horizon: u32,
    /// Whether the robot plans at every step (`belief-tree`, `pomcp`, or a policy file of one).
    pub plans_online: bool,
    /// The grid as the page draws it.
    pub layout: Value,
}

impl Condition {
    /// The world of an episode of this condition, with a human driven from outside.
    pub fn world(&self) -> (ScenarioWorld<'static>, HumanInput) {
        let (human, input) = DrivenHuman::new();
        let arena = match &self.models {
            Models::Enumerated { domain, momdp } => ScenarioWorld::Domain(DomainWorld::new(
                Arc::clone(domain),
                Arc::clone(momdp),
                Box::new(human),
            )),
            Models::Generative(g) => {
                ScenarioWorld::Generative(GenerativeWorld::new(Arc::clone(g), Box::new(human)))
            }
        };
        (arena, input)
    }

    /// The domain's semantics.
    pub fn domain(&self) -> &tandem_model::Domain {
        match &self.models {
            Models::Enumerated { domain, .. } => domain.domain(),
            Models::Generative(g) => g.domain(),
        }
    }
}

/// Loads and solves every condition of `study` within `limits`; `interrupt` stops a solve
/// (and, later, an online robot's decision when the server shuts down).
pub fn prepare(
    study: &Study,
    limits: &Limits,
    interrupt: &Arc<AtomicBool>,
    observer: &mut dyn FnMut(Startup<'_>),
) -> Result<Vec<Condition>> {
    study
        .conditions
        .iter()
        .enumerate()
        .map(|(i, spec)| {
            prepare_one(spec, limits, interrupt, observer).map_err(|mut e| {
                // The libraries name the command line's solver flag; a study names a robot.
                e.message = e
                    .message
                    .replace("`--solver belief-tree`", "`robot = \"belief-tree\"`");
                e.context(format!("condition {} (conditions[{i}])", spec.name))
            })
        })
        .collect()
}

fn prepare_one(
    spec: &ConditionSpec,
    limits: &Limits,
    interrupt: &Arc<AtomicBool>,
    observer: &mut dyn FnMut(Startup<'_>),
) -> Result<Condition> {
    observer(Startup::Loading {
        condition: &spec.name,
        scenario: &spec.scenario,
    });
    let scenario_spec = Some(spec.scenario.as_str());
    let decisions = || Budget::unlimited().with_interrupt(Arc::clone(interrupt));
    let (model, policy, robot, plans_online): (Model, Arc<dyn Policy>, String, bool) = match &spec
        .robot
    {
        RobotSpec::Greedy => {
            let model = load_model(scenario_spec, limits, Enumerate::Never)?;
            let generative = Arc::new(scenario_planner(&model)?.generative().clone());
            let greedy = GreedyRobot::new(Arc::clone(&generative));
            (model, Arc::new(greedy), "greedy".to_string(), false)
        }
        RobotSpec::PolicyFile(path) => {
            let (model, loaded) = load_model_and_policy(scenario_spec, limits, path)?;
            let name = format!("{} ({})", loaded.solver, path.display());
            let online = matches!(
                loaded.policy,
                tandem_solvers::SolvedPolicy::Online(_) | tandem_solvers::SolvedPolicy::Pomcp(_)
            );
            let policy = loaded.policy.with_budget(decisions());
            (model, Arc::new(policy), name, online)
        }
        RobotSpec::Solver {
            name,
            settings,
            time_limit,
        } => {
            let solver = SolverSpec::from_settings(name, settings)
                .map_err(|e| Error::usage(e.message(Spelling::Key)))?;
            let enumerate = if solver.solver.plans_online() {
                Enumerate::Never
            } else {
                Enumerate::Always
            };
            let model = load_model(scenario_spec, limits, enumerate)?;
            scenario_of(&model)?;
            check_values(&model)?;
            let mut budget = Budget::unlimited()
                .with_interrupt(Arc::clone(interrupt))
                .with_memory_limit(usize::try_from(limits.max_bytes).unwrap_or(usize::MAX));
            if let Some(s) = time_limit {
                budget = budget.with_time_limit(tandem_io::time_limit(*s, Spelling::Key)?);
            }
            observer(Startup::Solving {
                condition: &spec.name,
                solver: solver.to_string(),
            });
            let solved = solve_model(&model, &solver, &budget, Spelling::Key, |p| {
                observer(Startup::Progress(p))
            })?;
            if solved.report.termination == TerminationReason::Interrupted {
                return Err(Error::interrupted(
                    "interrupted while solving the robot: the studio did not start",
                ));
            }
            let policy = solved.policy.with_budget(decisions());
            (
                model,
                Arc::new(policy),
                name.clone(),
                solver.solver.plans_online(),
            )
        }
    };
    let scenario = scenario_of(&model)?.clone();
    let models = match &model {
        Model::Scenario { domain, momdp, .. } => Models::Enumerated {
            domain: Arc::clone(domain),
            momdp: Arc::clone(momdp),
        },
        Model::Generative { planner, .. } => {
            Models::Generative(Arc::new(planner.generative().clone()))
        }
        Model::Pomdp { .. } => unreachable!("scenario_of refused a plain POMDP"),
    };
    observer(Startup::Ready {
        condition: &spec.name,
        robot: &robot,
    });
    Ok(Condition {
        spec: spec.clone(),
        horizon: scenario.horizon,
        layout: layout(&scenario),
        scenario,
        models,
        policy,
        robot,
        plans_online,
    })
}

/// The scenario of a model, or why a plain POMDP cannot be played.
fn scenario_of(model: &Model) -> Result<&Scenario> {
    model.scenario().ok_or_else(|| {
        Error::usage(format!(
            "{} is a plain POMDP with no human for a person to play: the studio plays \
             scenarios (embedded ones or scenario TOML files)",
            model.label()
        ))
    })
}

/// The generative model of a scenario.
fn scenario_planner(model: &Model) -> Result<&Arc<tandem_model::DomainPlanner>> {
    scenario_of(model)?;
    model
        .planner()
        .ok_or_else(|| Error::failure(format!("{} was enumerated", model.label())))
}

/// The grid as the page draws it.
fn layout(s: &Scenario) -> Value {
    json!({
        "name": s.name,
        "width": s.width,
        "height": s.height,
        "walls": s.walls,
        "box": s.box_cell,
        "objects": s.objects,
    })
}
