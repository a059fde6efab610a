//! `online`, the belief-tree search with exact branching: on Tiger it listens at b0 and
//! opens the door away from the tiger once it heard it twice on one side; a budget of
//! simulations fixes the plan whatever the RNG; a decision keeps to its time, its interrupt
//! flag and its memory ceiling and still acts (counts and reasons; no clock); its estimate
//! at b0 lies between the search's lower bound and FIB on every shared file and falls as
//! the simulations grow; its Tiger policy's return, through the exact dynamic programming,
//! is within 3% of the optimum; bad settings are refused; and the explicit model it plans
//! on lists exactly the MOMDP's own outcomes.

use crate::common;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use common::{random_sparse, tiger};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::online::{Outcomes, SparseBelief};
use tandem_pomdp::{Belief, Momdp, OnlineModel, Policy};
use tandem_solvers::policy_file::{PolicyFile, decode};
use tandem_solvers::{
    Budget, DecisionBudget, ExplicitModel, OnlineConfig, OnlinePolicy, OnlineSettings, SolverKind,
    SolverSpec, Stop, TerminationReason, solve_online,
};

fn explicit(model: Momdp) -> Arc<dyn OnlineModel> {
    Arc::new(ExplicitModel::new(Arc::new(model), &Budget::unlimited()).unwrap())
}

fn planner(config: OnlineConfig) -> OnlinePolicy {
    OnlinePolicy::new(explicit(tiger()), config).unwrap()
}

/// Tiger's belief that the tiger is on the left with probability `left`.
fn belief(left: f64) -> Belief {
    Belief::from_raw(0, vec![left, 1.0 - left])
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[test]
fn on_tiger_it_listens_until_it_heard_the_tiger_twice_on_one_side_then_opens_the_other_door() {
    let p = planner(OnlineConfig::simulations(300));
    // b(left) after d more hears on the left than on the right: 0.85^d / (0.85^d + 0.15^d).
    let after = |d: i32| 0.85f64.powi(d) / (0.85f64.powi(d) + 0.15f64.powi(d));
    let (listen, open_left, open_right) = (0, 1, 2);
    assert_eq!(p.action(&belief(0.5), &mut rng(1)), listen);
    assert_eq!(p.action(&belief(after(1)), &mut rng(1)), listen);
    assert_eq!(p.action(&belief(after(-1)), &mut rng(1)), listen);
    assert_eq!(p.action(&belief(after(2)), &mut rng(1)), open_right);
    assert_eq!(p.action(&belief(after(-2)), &mut rng(1)), open_left);
}

#[test]
fn a_budget_of_simulations_fixes_the_plan_whatever_the_rng() {
    let p = planner(OnlineConfig::simulations(500));
    let a = p.plan(&belief(0.5), &mut rng(1));
    let b = p.plan(&belief(0.5), &mut rng(99));
    assert_eq!(a, b);
    assert_eq!(a.simulations, 500);
    // Every trial goes through one root action; the value is that action's Q.
    assert_eq!(a.visits.iter().sum::<u32>(), 500);
    assert_eq!(a.value, a.q[a.action]);
    assert_eq!(a.stopped, None);
    // Each expansion lists the outcomes of the three actions: two hears after listening,
    // one reset after opening a door (Tiger's observations after opening are uniform).
    assert!(a.steps >= 3 * 500 && a.nodes > 500, "{a:?}");
}

#[test]
fn a_time_budget_plans_until_its_time_is_spent_and_an_interrupt_stops_it_at_once() {
    // Counts and reasons only: how long a decision takes belongs to the benchmarks.
    let p = planner(OnlineConfig::new(DecisionBudget::Time { millis: 20 }));
    let plan = p.plan(&belief(0.5), &mut rng(1));
    assert!(plan.simulations > 0);
    // Spending its time is what a time budget is for, not an early stop.
    assert_eq!(plan.stopped, None);
    // An interrupt set before a decision of a hundred million trials stops it at its first
    // look at the budget, and it still acts.
    let flag = Arc::new(AtomicBool::new(true));
    let p = planner(OnlineConfig::simulations(100_000_000))
        .with_budget(Budget::unlimited().with_interrupt(flag));
    let plan = p.plan(&belief(0.5), &mut rng(1));
    assert_eq!(plan.stopped, Some(Stop::Interrupted));
    assert!(plan.simulations < 1000, "{}", plan.simulations);
    assert!(plan.action < 3);
}

/// Online's estimate at b0 of `model` with `simulations` per decision (seed 4).
fn estimate(model: &Arc<Momdp>, simulations: u32) -> f64 {
    let mut settings = OnlineSettings::new(OnlineConfig::simulations(simulations));
    settings.seed = 4;
    let spec = SolverSpec::new(SolverKind::BeliefTree(settings));
    common::run_spec(&spec, model).report.value_b0
}

#[test]
fn on_every_shared_file_its_estimate_lies_between_the_searchs_lower_bound_and_fib_and_falls() {
    // Its leaves take FIB's value and its backups are exact, so the estimate is at most FIB
    // and, where the tree has looked at every action, at least the optimum.
    let mut files = 0;
    for r in tandem_testkit::REFERENCES
        .iter()
        .filter(|r| r.discount < 1.0)
    {
        let Some(path) = tandem_testkit::shared_pomdp(r.file) else {
            return;
        };
        let model =
            Arc::new(tandem_pomdp::parse_pomdp(&std::fs::read_to_string(path).unwrap()).unwrap());
        let fib = common::run_spec(&common::spec("fib"), &model)
            .report
            .value_b0;
        let search = common::run_spec(
            &common::spec("sarsop")
                .with_target(tandem_solvers::Target::Gap(0.0))
                .max_iterations(100),
            &model,
        );
        let lower = search.report.lower_b0.unwrap();
        let estimates: Vec<f64> = [100, 1000, 4000]
            .iter()
            .map(|&n| estimate(&model, n))
            .collect();
        // Online's own FIB table is iterated to its own precision (and shifted by its margin):
        // within a millionth of the value of the catalog's.
        let tol = 1e-6 * (1.0 + fib.abs());
        for &e in &estimates {
            assert!(
                lower <= e + tol && e <= fib + tol,
                "{}: estimates {estimates:?} outside [{lower}, {fib}]",
                r.file
            );
        }
        assert!(
            estimates.windows(2).all(|w| w[1] <= w[0] + tol),
            "{}: the estimate rose with the simulations: {estimates:?}",
            r.file
        );
        files += 1;
    }
    assert!(files >= 8, "{files} files");
}

#[test]
fn on_tiger_its_return_through_the_exact_dynamic_programming_is_within_three_percent_of_the_optimum()
 {
    // Online's action after d net hears on the left (d = 0 at b0), for every d twenty steps
    // can reach; the return of that stationary policy over 20 steps from b0, computed
    // exactly, against the optimum over 20 steps (11.88; online plans for the discounted
    // infinite horizon, and its policy's 20-step return is 11.64, 2.1% below).
    let p = planner(OnlineConfig::simulations(300));
    let actions: Vec<usize> = (-20..=20)
        .map(|d| p.action(&belief(tandem_testkit::tiger_left(d)), &mut rng(1)))
        .collect();
    let policy = |d: i32| {
        let mut row = [0.0; 3];
        row[actions[(d.clamp(-20, 20) + 20) as usize]] = 1.0;
        row
    };
    let value = tandem_testkit::tiger_value_of(20, &policy);
    let optimum = tandem_testkit::tiger_optimum(20);
    assert!(
        value >= optimum - 0.03 * optimum.abs() && value <= optimum + 1e-9,
        "online's return {value}, the optimum {optimum}"
    );
}

#[test]
fn a_decision_never_grows_its_tree_past_its_memory_ceiling() {
    let mut config = OnlineConfig::simulations(10_000_000);
    config.max_tree_bytes = 64 << 10;
    let plan = planner(config).plan(&belief(0.5), &mut rng(1));
    assert_eq!(plan.stopped, Some(Stop::MemoryLimit));
    assert!(plan.tree_bytes <= 64 << 10, "{}", plan.tree_bytes);
    assert!(plan.simulations > 0 && plan.simulations < 10_000_000);
    // The budget's own memory limit applies too, whichever is lower.
    let p = planner(OnlineConfig::simulations(10_000_000))
        .with_budget(Budget::unlimited().with_memory_limit(100 << 10));
    let plan = p.plan(&belief(0.5), &mut rng(1));
    assert_eq!(plan.stopped, Some(Stop::MemoryLimit));
    assert!(plan.tree_bytes <= 100 << 10);
}

#[test]
fn bad_settings_and_undiscounted_models_are_refused() {
    let refused = |config: OnlineConfig| {
        OnlinePolicy::new(explicit(tiger()), config)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        refused(OnlineConfig::simulations(0)),
        "invalid simulations: the online planner needs at least one simulation per decision"
    );
    assert_eq!(
        refused(OnlineConfig::new(DecisionBudget::Time { millis: 0 })),
        "invalid time per step: the online planner needs at least 1 ms per decision"
    );
    let mut c = OnlineConfig::simulations(10);
    c.exploration = f64::NAN;
    assert!(refused(c).contains("exploration"));
    let mut c = OnlineConfig::simulations(10);
    c.max_depth = Some(0);
    assert!(refused(c).contains("depth"));
    let err = OnlinePolicy::new(
        explicit(common::tiger_with_discount(1.0)),
        OnlineConfig::simulations(10),
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .starts_with("belief-tree refuses this model"),
        "{err}"
    );
}

#[test]
fn the_explicit_model_lists_the_momdps_own_outcomes_and_posteriors() {
    let models = [
        tiger(),
        random_sparse(1, 6, 3, 3, 0.9),
        random_sparse(2, 9, 2, 4, 0.95),
    ];
    let mut out = Outcomes::new();
    let mut rng = rng(5);
    for model in models {
        let online = ExplicitModel::new(Arc::new(model.clone()), &Budget::unlimited()).unwrap();
        let n = model.hidden_len(0);
        for _ in 0..20 {
            // A random belief with some zeros.
            let mut probs: Vec<f64> = (0..n)
                .map(|i| {
                    let u = tandem_pomdp::unit_f64(&mut rng);
                    if i % 3 == 2 { 0.0 } else { u + 0.01 }
                })
                .collect();
            let total: f64 = probs.iter().sum();
            probs.iter_mut().for_each(|p| *p /= total);
            let b = Belief::from_raw(0, probs.clone());
            let (mut idx, mut p) = (Vec::new(), Vec::new());
            tandem_pomdp::online::sparse_entries(&probs, &mut idx, &mut p);
            let sparse = SparseBelief {
                observed: 0,
                idx: &idx,
                p: &p,
            };
            for a in 0..model.num_actions() {
                online.outcomes(sparse, a, &mut out);
                let branches = model.branches(&b, a).unwrap();
                assert_eq!(out.len(), branches.len());
                assert!((out.expected_reward() - b.expected_reward(&model, a)).abs() < 1e-12);
                for (k, branch) in branches.iter().enumerate() {
                    assert_eq!(out.belief(k).observed, branch.observed);
                    assert_eq!(out.observation(k) as usize, branch.observation);
                    assert!((out.prob(k) - branch.prob).abs() < 1e-12);
                    for (i, &q) in branch.belief.probs().iter().enumerate() {
                        assert!((out.belief(k).prob(i as u32) - q).abs() < 1e-12);
                    }
                }
            }
        }
    }
}

#[test]
fn the_catalog_estimates_the_value_at_b0_and_a_policy_file_keeps_the_settings() {
    let model = Arc::new(tiger());
    let mut settings = OnlineSettings::new(OnlineConfig::simulations(200));
    settings.seed = 4;
    let spec = SolverSpec::new(SolverKind::BeliefTree(settings));
    let solved = common::run_spec(&spec, &model);
    assert_eq!(solved.report.termination, TerminationReason::Online);
    assert_eq!(solved.report.iterations, 0);
    let b0 = model.initial_belief().unwrap();
    let plan = planner(OnlineConfig::simulations(200)).plan(&b0, &mut rng(4));
    assert_eq!(solved.report.value_b0, plan.value);
    // The file holds the settings; loaded, the policy plans as the solved one does.
    let file = PolicyFile::of_solved(&solved, &model);
    let bytes = tandem_solvers::policy_file::encode(&file);
    let loaded = decode(&bytes, &model).unwrap().into_policy(&model).unwrap();
    assert_eq!(
        loaded.action(&belief(0.97), &mut rng(1)),
        solved.policy.action(&belief(0.97), &mut rng(1))
    );
    // Through the online entry point, a solver that needs the enumerated model is refused.
    let err = solve_online(
        &"qmdp".parse().unwrap(),
        explicit(tiger()),
        &Budget::unlimited(),
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("it needs the enumerated model"),
        "{err}"
    );
}
