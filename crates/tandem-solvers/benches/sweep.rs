//! One value-iteration sweep on two generated sparse models, beside a plain copy of a buffer
//! as large as the transition arrays, to compare the sweep's streaming rate with memory
//! bandwidth:
//!
//! - `sweep`: 500 000 states, 5 actions, 8 successors per row near the state (20 million
//!   transitions), as in a grid world;
//! - `sweep random`: 100 000 states, 5 actions, 8 distinct successors drawn uniformly (4.0
//!   million transitions), the random sparse MDP on which numpy/scipy's Bellman operator (as
//!   pymdptoolbox runs it) does 1.4×10⁸ transitions/s on this machine.
//!
//! Run with `cargo bench -p tandem-solvers --bench sweep`. A sweep reads 12 bytes per
//! transition (a u32 column and an f64 probability) plus the row offsets and rewards;
//! targets: at least half the copy's bandwidth, and at least 3.2×10⁸ transitions/s for a
//! Gauss-Seidel sweep of the random model on one thread.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use tandem_pomdp::{Momdp, SparseRows};
use tandem_solvers::{Budget, Solver, Sweep, ValueIteration};

const STATES: usize = 500_000;
const ACTIONS: usize = 5;
const SUCCESSORS: usize = 8;

/// Successors near the state (within ±64, as in a grid world) and a few anywhere.
fn generated_model() -> Momdp {
    let mut rng = ChaCha8Rng::seed_from_u64(2009);
    let rows = STATES * ACTIONS;
    let mut transitions = SparseRows::with_capacity(rows, rows * SUCCESSORS);
    let mut rewards = Vec::with_capacity(rows);
    let mut cols = [0u32; SUCCESSORS];
    for s in 0..STATES {
        for _ in 0..ACTIONS {
            for (k, c) in cols.iter_mut().enumerate() {
                let far = k == SUCCESSORS - 1;
                let target = if far {
                    rng.next_u64() as usize % STATES
                } else {
                    (s + STATES + rng.next_u64() as usize % 129 - 64) % STATES
                };
                *c = target as u32;
            }
            cols.sort_unstable();
            let mut distinct = cols.to_vec();
            distinct.dedup();
            let p = 1.0 / distinct.len() as f64;
            for &c in &distinct {
                transitions.push(c, p);
            }
            transitions.end_row();
            rewards.push((rng.next_u64() % 2001) as f64 / 100.0 - 10.0);
        }
    }
    tandem_testkit::flat_mdp(0.95, ACTIONS, transitions, rewards)
}

/// 100 000 states, 5 actions, 8 distinct successors per row drawn uniformly.
fn random_model() -> Momdp {
    tandem_testkit::random_sparse(2013, 100_000, ACTIONS, SUCCESSORS, 0.95)
}

fn bench(c: &mut Criterion) {
    let random = random_model();
    let transitions = random.num_transitions() as u64;
    let mut group = c.benchmark_group("sweep random");
    group.sample_size(20);
    group.throughput(Throughput::Elements(transitions));
    for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
        let mut vi = ValueIteration::new(&random, sweep).expect("discounted");
        group.bench_function(format!("{sweep:?} ({transitions} transitions)"), |b| {
            b.iter(|| black_box(vi.step(&Budget::unlimited())))
        });
    }
    group.finish();

    let model = generated_model();
    let transitions = model.num_transitions() as u64;
    let mut group = c.benchmark_group("sweep");
    group.sample_size(20);
    group.throughput(Throughput::Elements(transitions));
    for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
        let mut vi = ValueIteration::new(&model, sweep).expect("discounted");
        group.bench_function(format!("{sweep:?} ({transitions} transitions)"), |b| {
            b.iter(|| black_box(vi.step(&Budget::unlimited())))
        });
    }
    group.finish();

    // The bytes a sweep streams through: columns and probabilities (offsets and rewards
    // come on top).
    let bytes = model.transition_rows().cols.len() * 4 + model.transition_rows().probs.len() * 8;
    let source = vec![1u8; bytes];
    let mut target = vec![0u8; bytes];
    let mut group = c.benchmark_group("memory");
    group.sample_size(20);
    group.throughput(Throughput::Bytes(bytes as u64));
    group.bench_function(format!("copy {} MB", bytes / 1_000_000), |b| {
        b.iter(|| {
            target.copy_from_slice(black_box(&source));
            black_box(&target);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
