//! The Rust side of "solve from Python within 5% of the same solve from Rust": QMDP on
//! `paper` to the default residual of 1e-6, as `tandem.solve(tandem.load("paper"), "qmdp")`
//! runs it (same specification, unlimited budget but for an interrupt flag, global rayon
//! pool). `benches/overhead.py` times the Python side; compare the two medians.
//!
//! Run with `cargo bench -p tandem-py --bench solve_paper`.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use tandem_model::{DomainModel, Scenario};
use tandem_solvers::{Budget, Problem, SolverSpec, solve};

fn bench(c: &mut Criterion) {
    let dm = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let problem = Problem::new(Arc::new(dm.momdp()));
    let spec: SolverSpec = "qmdp".parse().unwrap();
    let budget = Budget::unlimited().with_interrupt(Arc::new(AtomicBool::new(false)));
    let mut group = c.benchmark_group("rust");
    group.sample_size(20);
    group.bench_function("solve_paper_qmdp", |b| {
        b.iter(|| solve(&spec, &problem, &budget, |_| {}).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
