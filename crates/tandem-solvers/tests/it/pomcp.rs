//! POMCP as a planner: a seed fixes its plan, every simulation is counted at the root, it
//! listens at Tiger's b0, its "solve" step estimates the value there, and bad settings are
//! refused. (Episodes in the simulator are in `tests/tests/pomcp_tiger.rs`.)

use crate::common;

use std::sync::Arc;

use common::tiger;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use std::sync::atomic::AtomicBool;
use tandem_pomdp::Policy;

use tandem_solvers::{
    Budget, PomcpConfig, PomcpPolicy, PomcpSettings, SolverKind, SolverSpec, Stop,
    TerminationReason,
};

fn planner(simulations: u32) -> PomcpPolicy {
    let model = Arc::new(tiger());
    let mut config = PomcpConfig::for_model(&model, simulations);
    config.rollout_depth = 3;
    config.particles = simulations.min(1000);
    PomcpPolicy::new(model, config).unwrap()
}

#[test]
fn a_seed_fixes_the_plan_and_the_root_counts_every_simulation() {
    let p = planner(3000);
    let b0 = tiger().initial_belief().unwrap();
    let a = p.plan(&b0, &mut ChaCha8Rng::seed_from_u64(5));
    let b = p.plan(&b0, &mut ChaCha8Rng::seed_from_u64(5));
    assert_eq!(a, b);
    assert_eq!(a.visits.iter().sum::<u32>(), 3000);
    assert_eq!(a.value, a.q[a.action]);
    // Listening is the only sensible first move.
    assert_eq!(a.action, 0);
    assert_eq!(p.action(&b0, &mut ChaCha8Rng::seed_from_u64(6)), 0);
}

#[test]
fn the_solve_step_plans_at_b0_with_its_seed() {
    let model = Arc::new(tiger());
    let config = PomcpConfig::for_model(&model, 500);
    // A tenth of the reward range, 10 - (-100).
    assert_eq!(config.exploration, 11.0);
    assert_eq!(config.max_depth, 90);
    let mut settings = PomcpSettings::new(500);
    settings.seed = 3;
    assert_eq!(settings.resolve(&model), config);
    let spec = SolverSpec::new(SolverKind::Pomcp(settings));
    let a = common::run_spec(&spec, &model);
    let b = common::run_spec(&spec, &model);
    // It plans online: nothing was iterated offline, and the report says so.
    assert_eq!(a.report.termination, TerminationReason::Online);
    assert_eq!(a.report.iterations, 0);
    assert_eq!(a.report.value_b0, b.report.value_b0);
    // The estimate is the plan's value at b0 with the same seed.
    let planner = PomcpPolicy::new(Arc::clone(&model), config).unwrap();
    let b0 = model.initial_belief().unwrap();
    let plan = planner.plan(&b0, &mut ChaCha8Rng::seed_from_u64(3));
    assert_eq!(a.report.value_b0, plan.value);
}

#[test]
fn bad_settings_are_refused() {
    let model = Arc::new(tiger());
    let mut config = PomcpConfig::for_model(&model, 10);
    config.simulations = 0;
    let err = PomcpPolicy::new(Arc::clone(&model), config).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid simulations: POMCP needs at least one simulation per decision"
    );
    let mut config = PomcpConfig::for_model(&model, 10);
    config.exploration = f64::NAN;
    assert!(PomcpPolicy::new(model, config).is_err());
}

#[test]
fn a_decision_stops_early_when_its_budget_says_so_and_still_acts() {
    // A hundred million simulations would take minutes: an interrupt set before planning
    // stops the decision at its first look at the budget, with the few simulations done.
    let p = planner(100_000_000)
        .with_budget(Budget::unlimited().with_interrupt(Arc::new(AtomicBool::new(true))));
    let b0 = tiger().initial_belief().unwrap();
    let budget = Budget::unlimited().with_interrupt(Arc::new(AtomicBool::new(true)));
    let (plan, stop) = p.plan_within(&b0, &mut ChaCha8Rng::seed_from_u64(1), &budget);
    assert_eq!(stop, Some(Stop::Interrupted));
    let simulated: u32 = plan.visits.iter().sum();
    assert!(simulated > 0 && simulated < 1000, "{simulated}");
    assert!(p.action(&b0, &mut ChaCha8Rng::seed_from_u64(1)) < 3);
    // A memory limit below what the tree grows to stops it too.
    let budget = Budget::unlimited().with_memory_limit(1 << 16);
    let (plan, stop) =
        planner(100_000_000).plan_within(&b0, &mut ChaCha8Rng::seed_from_u64(1), &budget);
    assert_eq!(stop, Some(Stop::MemoryLimit));
    assert!(plan.visits.iter().sum::<u32>() < 100_000_000);
}
