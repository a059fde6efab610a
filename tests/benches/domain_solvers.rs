//! The paper's solvers on the domain: QMDP and MMDP on `grid-5` and `grid-10` to a residual
//! of 1e-6, and the belief-MDP on `grid-3` ... `grid-5` at m = 2, 3, 4 (build and solve).
//!
//! Run with `cargo bench -p tandem-tests --bench domain_solvers`. Targets: QMDP on
//! `grid-10` within 10 s on 2 cores; the belief-MDP on `grid-5` at m = 4 within 60 s. The
//! sizes, iterations and transitions streamed per second are printed once per case.

use std::sync::Arc;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use tandem_model::{DomainModel, Scenario};
use tandem_solvers::{
    BeliefMdpConfig, Sweep, Termination, solve_belief_mdp, solve_mmdp, solve_qmdp,
};

fn termination() -> Termination {
    Termination::new(1e-6).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("domain");
    group.sample_size(10);
    for n in [5u16, 10] {
        let dm = DomainModel::new(Scenario::grid(n)).unwrap();
        let momdp = Arc::new(dm.momdp());
        let joint = dm.mmdp();
        let started = Instant::now();
        let q = solve_qmdp(&momdp, Sweep::GaussSeidel, &termination(), |_| {}).unwrap();
        let secs = started.elapsed().as_secs_f64();
        let sweeps = q.report.iterations as f64;
        eprintln!(
            "qmdp grid-{n}: {} states, {} transitions, {} sweeps in {secs:.3} s: {:.1} sweeps/s, {:.0} M transitions/s on one core",
            momdp.num_states(),
            momdp.num_transitions(),
            q.report.iterations,
            sweeps / secs,
            sweeps * momdp.num_transitions() as f64 / secs / 1e6
        );
        group.bench_function(format!("qmdp-gauss-seidel/grid-{n}"), |b| {
            b.iter(|| solve_qmdp(&momdp, Sweep::GaussSeidel, &termination(), |_| {}).unwrap())
        });
        group.bench_function(format!("qmdp-jacobi/grid-{n}"), |b| {
            b.iter(|| solve_qmdp(&momdp, Sweep::Jacobi, &termination(), |_| {}).unwrap())
        });
        group.bench_function(format!("mmdp/grid-{n}"), |b| {
            b.iter(|| solve_mmdp(&joint, 5, 5, Sweep::GaussSeidel, &termination(), |_| {}).unwrap())
        });
    }
    for n in [3u16, 4, 5] {
        let dm = DomainModel::new(Scenario::grid(n)).unwrap();
        let momdp = Arc::new(dm.momdp());
        for m in [2u32, 3, 4] {
            let config = BeliefMdpConfig::new(m, Sweep::GaussSeidel);
            let s = solve_belief_mdp(&momdp, &config, &termination(), |_| {}).unwrap();
            eprintln!(
                "belief-mdp grid-{n} m={m}: {} vertices, {} sweeps, {:.3} s, V(b0) = {:.4}",
                s.report.grid_vertices.unwrap_or(0),
                s.report.iterations,
                s.report.elapsed_seconds,
                s.report.value_b0
            );
            group.bench_function(format!("belief-mdp/grid-{n}/m={m}"), |b| {
                b.iter(|| solve_belief_mdp(&momdp, &config, &termination(), |_| {}).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
