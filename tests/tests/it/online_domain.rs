//! The online planner on the domain, at fixed simulation counts (reproducible; `cargo xtask
//! compare-online` runs the same comparisons at 100 ms a step, for tens of minutes): on
//! `paper` and on `grid-5-k5` (308,088 states) it is within 2% of QMDP's mean discounted
//! return against the model human, or above it, over 1,000 episodes, and on `paper` no
//! better than the optimum allows (the search's upper bound at b0); on `grid-10-k8` and
//! `grid-20-k12`, which cannot be enumerated, it beats the greedy robot and POMCP with
//! uniform rollouts with 95% intervals apart.

use std::sync::Arc;

use xtask::compare::{Entry, greedy_of, in_generative_world, online_on, pomcp_on, qmdp_entry};

use tandem_model::{DomainModel, Generative, Scenario};
use tandem_sim::BatchConfig;
use tandem_solvers::{Budget, DecisionBudget, Problem, SolverSpec, Target, solve};

/// The simulations per decision of the fixed-budget comparisons.
const SIMULATIONS: u32 = 100;

fn config(scenario: &Scenario, episodes: u64, seed: u64) -> BatchConfig {
    BatchConfig {
        episodes,
        seed,
        horizon: scenario.horizon,
    }
}

fn show(e: &Entry) -> String {
    let s = &e.discounted_return;
    format!(
        "{} {}: {:.3} [{:.3}, {:.3}]",
        e.model, e.robot, s.mean, s.ci95[0], s.ci95[1]
    )
}

#[test]
fn online_is_within_two_percent_of_qmdp_on_paper_and_a_five_by_five_grid_with_five_objects() {
    for name in ["paper", "grid-5-k5"] {
        let scenario = Scenario::embedded(name).unwrap();
        let config = config(&scenario, 1000, 15);
        let qmdp = qmdp_entry(&scenario, config);
        let bound = (name == "paper").then(|| optimum_upper_bound(&scenario));
        let g = Generative::from_scenario(scenario).unwrap();
        let online = in_generative_world(
            &g,
            "online",
            &online_on(&g, DecisionBudget::Simulations(SIMULATIONS)),
            config,
        );
        assert_eq!(online.episodes, 1000);
        let (a, b) = (online.discounted_return.mean, qmdp.discounted_return.mean);
        assert!(
            a >= b - 0.02 * b.abs(),
            "{} is more than 2% below {}",
            show(&online),
            show(&qmdp)
        );
        if let Some(bound) = bound {
            // The simulated human is the model's own, so no robot's expected return passes
            // V*(b0): the interval must reach below an upper bound on it.
            for e in [&online, &qmdp] {
                assert!(
                    e.discounted_return.ci95[0] <= bound,
                    "{} lies above the optimum's upper bound {bound}",
                    show(e)
                );
            }
        }
    }
}

/// An upper bound on V*(b0) of an enumerable scenario, independent of the online planner:
/// the search's upper bound once its gap is 1% of its lower bound (a fixed number of
/// trials: the search is deterministic), plus what a return cut at the horizon may have
/// left out (γ^H max |R| / (1 − γ)), since simulated returns stop there.
fn optimum_upper_bound(scenario: &Scenario) -> f64 {
    let domain = DomainModel::new(scenario.clone()).unwrap();
    let momdp = Arc::new(domain.momdp());
    let spec: SolverSpec = "sarsop".parse().unwrap();
    let solved = solve(
        &spec.with_target(Target::RelativeGap(0.01)),
        &Problem::new(Arc::clone(&momdp)),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap();
    let upper = solved.report.upper_b0.unwrap();
    let gamma = momdp.discount();
    let r_max = momdp.rewards().iter().fold(0.0f64, |m, r| m.max(r.abs()));
    upper + gamma.powi(scenario.horizon as i32) * r_max / (1.0 - gamma)
}

#[test]
fn on_grids_too_large_to_enumerate_online_beats_greedy_and_pomcp_with_uniform_rollouts() {
    for (name, episodes) in [("grid-10-k8", 60), ("grid-20-k12", 24)] {
        let scenario = Scenario::embedded(name).unwrap();
        let config = config(&scenario, episodes, 16);
        let g = Generative::from_scenario(scenario).unwrap();
        let online = in_generative_world(
            &g,
            "online",
            &online_on(&g, DecisionBudget::Simulations(SIMULATIONS)),
            config,
        );
        let greedy = in_generative_world(&g, "greedy", &greedy_of(&g), config);
        let uniform = in_generative_world(
            &g,
            "pomcp, uniform rollouts",
            &pomcp_on(&g, SIMULATIONS, true),
            config,
        );
        for other in [&greedy, &uniform] {
            assert!(
                online.discounted_return.ci95[0] > other.discounted_return.ci95[1],
                "{} does not clear {}",
                show(&online),
                show(other)
            );
        }
    }
}
