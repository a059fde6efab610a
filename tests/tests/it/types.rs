//! Human types across the crates: a prior of 1 on one type gives that type's single-model
//! values exactly, and every solver of the catalog runs unchanged on a typed model.

use std::sync::Arc;

use rand_chacha::rand_core::SeedableRng;

use tandem_model::{
    DomainModel, DomainPlanner, Generative, HumanModelParams, HumanType, Scenario, TypeKind,
};
use tandem_pomdp::{Belief, OnlineModel, Policy};
use tandem_solvers::{
    Budget, OnlineConfig, OnlineSettings, PomcpSettings, Problem, SolverKind, SolverSpec, Target,
    solve, solve_online,
};
use tandem_testkit::solving::{belief_mdp, pbvi, perseus, spec};

fn ty(name: &str, prior: f64, kind: TypeKind) -> HumanType {
    HumanType {
        name: name.into(),
        prior,
        kind,
    }
}

fn three_types() -> Vec<HumanType> {
    vec![
        ty(
            "rational",
            0.5,
            TypeKind::Boltzmann(HumanModelParams::PAPER),
        ),
        ty("closest-first", 0.3, TypeKind::ClosestFirst { noise: 0.05 }),
        ty("random", 0.2, TypeKind::Random),
    ]
}

/// QMDP to a residual of 1e-12, so that two models' values compare to 1e-9 whatever
/// number of sweeps each needs.
fn qmdp_values(dm: &DomainModel) -> (Arc<tandem_pomdp::Momdp>, tandem_solvers::SolvedPolicy) {
    let m = Arc::new(dm.momdp());
    let spec = spec("qmdp").with_target(Target::Residual(1e-12));
    let solved = solve(
        &spec,
        &Problem::new(Arc::clone(&m)),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap();
    (m, solved.policy)
}

#[test]
fn a_prior_of_one_on_a_type_gives_that_types_single_model_values() {
    // The type never changes, so the typed model is the types' models side by side: at
    // the belief that puts all its mass on type t (its intention at x0 as b0), QMDP's
    // value is the one-type model's V(b0), to 1e-9.
    let paper = Scenario::embedded("paper").unwrap();
    let mut s = paper.clone();
    s.human_types = three_types();
    let typed = DomainModel::new(s).unwrap();
    let (tm, tp) = qmdp_values(&typed);
    let sp = typed.space();
    let mut mixed = 0.0;
    for (t, single_type) in three_types().into_iter().enumerate() {
        let mut one = paper.clone();
        one.human_types = vec![HumanType {
            prior: 1.0,
            ..single_type
        }];
        let alone = DomainModel::new(one).unwrap();
        let (m, p) = qmdp_values(&alone);
        let single = p.value(&m.initial_belief().unwrap()).unwrap();
        let k = typed.domain().objects();
        let b0 = typed.domain().type_initial(t);
        let probs: Vec<f64> = sp
            .hidden(0)
            .map(|(u, g)| if u == t { b0[g.label(k)] } else { 0.0 })
            .collect();
        let value = tp.value(&Belief::new(&tm, 0, probs).unwrap()).unwrap();
        assert!(
            (value - single).abs() < 1e-9,
            "type {t}: {value} typed, {single} alone"
        );
        mixed += typed.domain().human_type(t).prior * single;
    }
    // b0 mixes them: QMDP's value is convex in the belief, so V(b0) is at most the
    // prior-weighted values of the types alone.
    let v0 = tp.value(&tm.initial_belief().unwrap()).unwrap();
    assert!(v0 <= mixed + 1e-9, "{v0} above {mixed}");
}

#[test]
fn every_solver_of_the_catalog_runs_on_a_typed_model() {
    // grid-3 with the three types: 3 × 4 hidden values per x.
    let mut s = Scenario::grid(3);
    s.human_types = three_types();
    let dm = DomainModel::new(s).unwrap();
    let m = Arc::new(dm.momdp());
    let problem = Problem::new(Arc::clone(&m)).with_joint(dm.joint_mdp());
    let mut pomcp = PomcpSettings::new(200);
    pomcp.seed = 3;
    let specs: Vec<SolverSpec> = vec![
        spec("qmdp"),
        spec("mmdp"),
        belief_mdp(1, tandem_solvers::Sweep::GaussSeidel),
        spec("fib"),
        spec("blind"),
        pbvi(100, 1).max_iterations(10),
        perseus(200, 1).max_iterations(10),
        spec("sarsop").max_iterations(200),
        spec("value-iteration"),
        SolverSpec::new(SolverKind::Pomcp(pomcp)),
        SolverSpec::new(SolverKind::BeliefTree(OnlineSettings::new(
            OnlineConfig::simulations(200),
        ))),
    ];
    let mut seen: Vec<&str> = Vec::new();
    let mut values = std::collections::BTreeMap::new();
    for spec in specs {
        let solved = solve(&spec, &problem, &Budget::unlimited(), |_| {})
            .unwrap_or_else(|e| panic!("{spec} refused the typed model: {e}"));
        let b0 = m.initial_belief().unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let a = solved.policy.action(&b0, &mut rng);
        assert!(a < 5);
        values.insert(solved.report.solver.clone(), solved.report.value_b0);
        seen.push(spec.solver.name());
    }
    // The bounds keep their order: blind ≤ the search's lower bound ≤ FIB ≤ QMDP.
    assert!(values["fib"] <= values["qmdp"] + 1e-9);
    assert!(values["blind"] <= values["sarsop"] + 1e-9);
    assert!(values["sarsop"] <= values["fib"] + 1e-9);
    // The online planner on the typed generative model (nothing enumerated) plans from the
    // same b0, over (type, intention) in Generative's numbering.
    let planner = Arc::new(DomainPlanner::new(Generative::new(dm.domain().clone())));
    let online = solve_online(
        &SolverSpec::new(SolverKind::BeliefTree(OnlineSettings::new(
            OnlineConfig::simulations(200),
        ))),
        Arc::clone(&planner) as Arc<dyn OnlineModel>,
        &Budget::unlimited(),
    )
    .unwrap();
    let b0 = planner.initial_belief();
    assert_eq!(b0.probs().len(), 3 * 4);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    assert!(online.policy.action(&b0, &mut rng) < 5);
    assert!(
        online.report.value_b0 > values["blind"],
        "{values:?} {}",
        online.report.value_b0
    );
    // Every catalog solver but exact (tiny models only) ran.
    for name in SolverKind::NAMES {
        if name != "exact" {
            assert!(seen.contains(&name), "{name} was not run");
        }
    }
}
