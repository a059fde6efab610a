//! The long comparisons of `cargo xtask compare-online`, too slow for the test suite (tens
//! of minutes), whose figures the documentation quotes:
//!
//! 1. `online` at a time budget per step (100 ms by default) against QMDP on `paper` and on
//!    `grid-5-k5` (308,088 states), against the model human, over at least 1,000
//!    episodes: is its mean discounted return within 2% of QMDP's, or above it?
//! 2. On `grid-10-k8` and `grid-20-k12`, which cannot be enumerated: `online` against the
//!    greedy robot and POMCP with uniform rollouts (and POMCP with its defaults), against
//!    the model human: are the 95% intervals apart?
//! 3. POMCP with its defaults on Tiger, 1,000 simulations a step, over 20 steps, against
//!    the optimum over 20 steps (by dynamic programming over the beliefs Tiger can reach).
//!
//! With a time budget the planner's results depend on the machine and its load (the test
//! suite runs the same comparisons at fixed simulation counts, which are reproducible).

use std::sync::Arc;

use serde::Serialize;
use tandem_humans::HumanKind;
use tandem_model::{DomainModel, DomainPlanner, Generative, GreedyRobot, Scenario};
use tandem_pomdp::{Momdp, OnlineModel, Policy};
use tandem_sim::{BatchConfig, DomainWorld, GenerativeWorld, ModelWorld, Stat, run_batch};
use tandem_solvers::{
    Budget, DecisionBudget, OnlineConfig, OnlinePolicy, PomcpConfig, PomcpPolicy, PomcpSettings,
    Problem, Rollout, SolverKind, SolverSpec, Target, solve,
};

/// One robot's result in a comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entry {
    /// The scenario or model.
    pub model: String,
    /// The robot and its budget.
    pub robot: String,
    /// Episodes run.
    pub episodes: u64,
    /// Its discounted return.
    pub discounted_return: Stat,
    /// Its conflicts per episode.
    pub conflicts: Stat,
    /// Wall time of the batch, in seconds.
    pub seconds: f64,
}

/// The online planner on a scenario's generative model with a decision budget.
pub fn online_on(generative: &Generative, budget: DecisionBudget) -> OnlinePolicy {
    let model: Arc<dyn OnlineModel> = Arc::new(DomainPlanner::new(generative.clone()));
    OnlinePolicy::new(model, OnlineConfig::new(budget)).expect("valid settings")
}

/// Runs `policy` in the generative world of `generative` against the model human.
pub fn in_generative_world(
    generative: &Generative,
    robot: &str,
    policy: &dyn Policy,
    config: BatchConfig,
) -> Entry {
    let started = std::time::Instant::now();
    let r = run_batch(
        || GenerativeWorld::new(generative, HumanKind::Model.build()),
        policy,
        config,
        &|_| {},
        None,
    )
    .expect("the generative world tracks every belief");
    entry(
        &generative.domain().scenario().name,
        robot,
        r.summary,
        started,
    )
}

fn entry(model: &str, robot: &str, s: tandem_sim::Summary, started: std::time::Instant) -> Entry {
    Entry {
        model: model.to_string(),
        robot: robot.to_string(),
        episodes: s.episodes as u64,
        discounted_return: s.discounted_return,
        conflicts: s.conflicts,
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// QMDP on a scenario's enumerated model against the model human.
pub fn qmdp_entry(scenario: &Scenario, config: BatchConfig) -> Entry {
    let started = std::time::Instant::now();
    let domain = DomainModel::new(scenario.clone()).expect("an enumerable scenario");
    let momdp = Arc::new(domain.momdp());
    let spec: SolverSpec = "qmdp".parse().expect("a solver");
    let solved = solve(
        &spec.with_target(Target::Residual(1e-6)),
        &Problem::new(Arc::clone(&momdp)),
        &Budget::unlimited(),
        |_| {},
    )
    .expect("QMDP solves enumerable scenarios");
    let r = run_batch(
        || DomainWorld::new(&domain, &momdp, HumanKind::Model.build()),
        &solved.policy,
        config,
        &|_| {},
        None,
    )
    .expect("the model's own human stays inside the model");
    entry(&scenario.name, "qmdp", r.summary, started)
}

/// POMCP on a scenario's generative model, with uniform rollouts (the paper's) or its
/// defaults.
pub fn pomcp_on(generative: &Generative, simulations: u32, uniform: bool) -> PomcpPolicy {
    let model: Arc<dyn OnlineModel> = Arc::new(DomainPlanner::new(generative.clone()));
    let mut config = PomcpConfig::for_online(&*model, simulations);
    if uniform {
        config.rollout = Rollout::Uniform;
        config.rollout_depth = config.max_depth;
    }
    PomcpPolicy::on(model, config).expect("valid settings")
}

/// POMCP with its defaults on Tiger (`tiger`: the parsed model) at `simulations` a step over
/// `horizon` steps.
pub fn pomcp_on_tiger(tiger: &Arc<Momdp>, simulations: u32, episodes: u64, horizon: u32) -> Entry {
    let started = std::time::Instant::now();
    let spec = SolverSpec::new(SolverKind::Pomcp(PomcpSettings::new(simulations)));
    let solved = solve(
        &spec,
        &Problem::new(Arc::clone(tiger)),
        &Budget::unlimited(),
        |_| {},
    )
    .expect("POMCP plans on Tiger");
    let config = BatchConfig {
        episodes,
        seed: 20,
        horizon,
    };
    let r = run_batch(
        || ModelWorld::new(tiger),
        &solved.policy,
        config,
        &|_| {},
        None,
    )
    .expect("a model world never fails");
    entry(
        "tiger.95.POMDP",
        &format!("pomcp ({simulations} simulations)"),
        r.summary,
        started,
    )
}

/// The greedy robot of a scenario.
pub fn greedy_of(generative: &Generative) -> GreedyRobot {
    GreedyRobot::new(Arc::new(generative.clone()))
}
