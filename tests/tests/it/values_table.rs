//! Every solver's values at b0, to the last bit, on every shared benchmark file and on
//! `paper`, against a table recorded before the solver crate was reshaped: the reshape (and
//! any later refactoring) must not change a single result. Each value is written with Rust's
//! shortest round-trip formatting, so the table compares bit for bit.
//!
//! Iterative solvers run to a fixed iteration cap or their own convergence, never to a time
//! limit, and the online planners to a fixed number of simulations, so the table is the same
//! on any machine. (The pomcp rows changed twice since the table was recorded, with POMCP's
//! defaults: exact expected rewards at its nodes, the blind policy's values and actions in
//! its rollouts and a quarter of the reward range as its exploration constant, in place of
//! sampled rewards, uniform random rollouts and the whole range; then a tenth of the range.
//! The sarsop rows changed with the search's starting bounds of issue 18.)

use std::collections::BTreeMap;
use std::sync::Arc;

use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::{Momdp, parse_pomdp};
use tandem_solvers::{
    BeliefMdpConfig, Budget, OnlineConfig, OnlineSettings, PomcpSettings, Problem, Report,
    SolverError, SolverKind, SolverSpec, Sweep, Target, solve,
};
use tandem_testkit::solving::{pbvi, perseus, spec, with_sweep};
use tandem_testkit::{REFERENCES, shared_pomdp};

/// One solver's result on one model, every number in shortest round-trip form.
fn row(result: Result<Report, SolverError>) -> String {
    match result {
        Ok(r) => {
            let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:?}"));
            format!(
                "value {:?} lower {} upper {} iterations {}",
                r.value_b0,
                f(r.lower_b0),
                f(r.upper_b0),
                r.iterations
            )
        }
        Err(e) => format!("refused: {e}"),
    }
}

/// `spec` to a residual of 1e-6, at most `n` iterations.
fn capped(spec: SolverSpec, n: u64) -> SolverSpec {
    spec.with_target(Target::Residual(1e-6)).max_iterations(n)
}

/// Every solver but the MMDP on `problem`, with settings small enough for a test.
fn table_of(problem: &Problem, rows: &mut BTreeMap<String, String>, name: &str) {
    let model = &problem.model;
    let mut put = |solver: &str, spec: SolverSpec| {
        let result = solve(&spec, problem, &Budget::unlimited(), |_| {}).map(|s| s.report);
        rows.insert(format!("{name} {solver}"), row(result));
    };
    let residual = |name: &str| spec(name).with_target(Target::Residual(1e-6));
    put("value-iteration", residual("value-iteration"));
    put("qmdp", residual("qmdp"));
    put("qmdp jacobi", with_sweep(residual("qmdp"), Sweep::Jacobi));
    put("fib", residual("fib"));
    put("blind", residual("blind"));
    let m = if model.num_states() <= 100 { 2 } else { 1 };
    put(
        &format!("belief-mdp m={m}"),
        SolverSpec::new(SolverKind::BeliefMdp(BeliefMdpConfig::new(
            m,
            Sweep::GaussSeidel,
        ))),
    );
    put("pbvi", capped(pbvi(200, 1), 30));
    put("perseus", capped(perseus(300, 1), 30));
    put(
        "sarsop",
        spec("sarsop")
            .with_target(Target::Gap(1e-3))
            .max_iterations(300),
    );
    // Exact value iteration is for tiny models: eight iterations on 4x3 take minutes.
    if model.num_states() <= 4 {
        put("exact", capped(spec("exact"), 8));
    }
    let mut pomcp = PomcpSettings::new(300);
    pomcp.seed = 5;
    put("pomcp", SolverSpec::new(SolverKind::Pomcp(pomcp)));
    put(
        "online",
        SolverSpec::new(SolverKind::BeliefTree(OnlineSettings::new(
            OnlineConfig::simulations(300),
        ))),
    );
}

#[test]
fn every_solvers_values_at_b0_are_bit_identical_to_the_recorded_table() {
    let mut rows = BTreeMap::new();
    let domain = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let paper = Problem::new(domain.momdp()).with_joint(domain.joint_mdp());
    table_of(&paper, &mut rows, "paper");
    let mmdp = solve(&spec("mmdp"), &paper, &Budget::unlimited(), |_| {});
    rows.insert("paper mmdp".into(), row(mmdp.map(|s| s.report)));
    for r in REFERENCES {
        let Some(path) = shared_pomdp(r.file) else {
            return;
        };
        let model: Arc<Momdp> =
            Arc::new(parse_pomdp(&std::fs::read_to_string(path).unwrap()).unwrap());
        table_of(&Problem::new(model), &mut rows, r.file);
    }
    insta::assert_yaml_snapshot!(rows);
}
