//! Building `paper` with three human types and solving it with QMDP, against `paper` with
//! its one model.
//!
//! Run with `cargo bench -p tandem-sim --bench types`. Target: the typed model (rational,
//! closest-first and random, the types of Figure 4) builds and solves within 3 times the
//! one-type time (the sizes are printed once).

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use tandem_model::{DomainModel, HumanModelParams, HumanType, Scenario, TypeKind};
use tandem_solvers::{Budget, Problem, SolverSpec, Target, solve};

fn scenario(typed: bool) -> Scenario {
    let mut s = Scenario::embedded("paper").unwrap();
    if typed {
        let ty = |name: &str, prior: f64, kind| HumanType {
            name: name.into(),
            prior,
            kind,
        };
        s.human_types = vec![
            ty(
                "rational",
                0.5,
                TypeKind::Boltzmann(HumanModelParams::PAPER),
            ),
            ty("closest-first", 0.3, TypeKind::ClosestFirst { noise: 0.05 }),
            ty("random", 0.2, TypeKind::Random),
        ];
    }
    s
}

/// Builds the MOMDP and solves it with QMDP (Gauss-Seidel to a residual of 1e-6, one
/// thread); returns V(b0).
fn build_and_solve(s: &Scenario) -> f64 {
    let dm = DomainModel::new(s.clone()).unwrap();
    let spec = "qmdp"
        .parse::<SolverSpec>()
        .unwrap()
        .with_target(Target::Residual(1e-6));
    let problem = Problem::new(Arc::new(dm.momdp()));
    solve(&spec, &problem, &Budget::unlimited(), |_| {})
        .unwrap()
        .report
        .value_b0
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("build-and-qmdp");
    group.sample_size(10);
    for (name, typed) in [("paper-one-type", false), ("paper-three-types", true)] {
        let s = scenario(typed);
        let dm = DomainModel::new(s.clone()).unwrap();
        let st = dm.stats(&dm.momdp());
        eprintln!(
            "{name}: |X| = {}, |S| = {}, transitions = {}, V(b0) = {:.4}",
            st.observed_states,
            st.states,
            st.transitions,
            build_and_solve(&s)
        );
        group.bench_function(name, |b| b.iter(|| build_and_solve(&s)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
