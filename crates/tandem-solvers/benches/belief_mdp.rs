//! The belief-MDP on Tiger at resolutions 10 and 100: building the grid MDP and solving it
//! to a residual of 1e-9.
//!
//! Run with `cargo bench -p tandem-solvers --bench belief_mdp`.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use tandem_pomdp::parse_pomdp;
use tandem_solvers::{BeliefMdpConfig, Sweep, Termination, solve_belief_mdp};

const TIGER: &str = "discount: 0.95 values: reward states: left right
actions: listen open-left open-right observations: hear-left hear-right
T: listen identity  T: open-left uniform  T: open-right uniform
O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
R: listen : * : * : * -1
R: open-left : left : * : * -100  R: open-left : right : * : * 10
R: open-right : left : * : * 10  R: open-right : right : * : * -100";

fn bench(c: &mut Criterion) {
    let tiger = Arc::new(parse_pomdp(TIGER).expect("Tiger parses"));
    let term = Termination::new(1e-9).expect("a valid target");
    let mut group = c.benchmark_group("belief-mdp tiger");
    for m in [10, 100] {
        let config = BeliefMdpConfig::new(m, Sweep::GaussSeidel);
        group.bench_function(format!("m={m}"), |b| {
            b.iter(|| {
                let solved = solve_belief_mdp(&tiger, &config, &term, |_| {}).expect("solves");
                black_box(solved.report.value_b0)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
