//! Simulating an alpha-vector policy on flat models (every state hidden, observations that
//! reveal most of it), the work SARSOP's `pomdpsim` does: 2,000 episodes of 135 steps (the
//! horizon at which γ^t falls below 1e-3 for γ = 0.95) on one thread, beliefs updated
//! exactly, the policy's action at every step.
//!
//! Run with `cargo bench -p tandem-sim --bench flat`. Two models:
//!
//! - `grid-3`'s flat export (`tandem export grid-3 --format pomdp`: 3,532 states, 2,380
//!   observations), with the search's policy after 400 trials;
//! - RockSample[7,8] (`../shared/pomdp/RockSample_7_8.pomdp`, 12,545 states; skipped with a
//!   note when the shared files are absent), with the search's policy after 100 trials.
//!
//! Target (issue 28): at least as fast as `pomdpsim` on one thread on the same work; on the
//! flat `grid-3` it took 24 s for the 2,000 episodes, model load included, with SARSOP's
//! policy. Each sample is the whole batch; the throughput is in simulated steps.

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::{Momdp, Policy, parse_pomdp};
use tandem_sim::{BatchConfig, ModelWorld, run_batch};
use tandem_solvers::{Budget, Problem, SolvedPolicy, SolverSpec, solve};

/// The batch of each sample: pomdpsim's 2,000 episodes of 135 steps.
const CONFIG: BatchConfig = BatchConfig {
    episodes: 2000,
    seed: 1,
    horizon: 135,
};

/// `grid-3` as its flat `.pomdp` export reads back.
fn grid3_flat() -> Momdp {
    let dm = DomainModel::new(Scenario::embedded("grid-3").unwrap()).unwrap();
    let mut text = Vec::new();
    dm.export_pomdp(&mut text).unwrap();
    parse_pomdp(std::str::from_utf8(&text).unwrap()).unwrap()
}

/// The search's policy after `trials` trials (deterministic: the same vectors every run).
fn search_policy(model: &Momdp, trials: u64) -> SolvedPolicy {
    let mut spec: SolverSpec = "sarsop".parse().unwrap();
    spec.convergence.max_iterations = Some(trials);
    solve(
        &spec,
        &Problem::new(model.clone()),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap()
    .policy
}

fn bench(c: &mut Criterion) {
    let mut cases = vec![("grid-3-flat", grid3_flat(), 400)];
    match tandem_testkit::shared_pomdp("RockSample_7_8.pomdp")
        .and_then(|p| std::fs::read_to_string(p).ok())
    {
        Some(text) => cases.push(("RockSample_7_8", parse_pomdp(&text).unwrap(), 100)),
        None => eprintln!("RockSample_7_8.pomdp not found beside the clone: skipped"),
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut group = c.benchmark_group("simulate-flat");
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    for (name, model, trials) in &cases {
        let policy = search_policy(model, *trials);
        let vectors = policy.alpha_vectors().map_or(0, |p| p.vectors.len());
        let batch = || {
            pool.install(|| {
                run_batch(|| ModelWorld::new(model), &policy, CONFIG, &|_| {}, None).unwrap()
            })
        };
        let result = batch();
        let steps: u64 = result.episodes.iter().map(|(_, m)| m.steps as u64).sum();
        let mean = result.summary.discounted_return;
        let b0 = model.initial_belief().unwrap();
        eprintln!(
            "{name}: {} states, {vectors} vectors, value at b0 {:.4}; {} episodes, {steps} \
             steps; discounted return {:.4} [{:.4}, {:.4}]",
            model.num_states(),
            policy.value(&b0).unwrap_or(f64::NAN),
            CONFIG.episodes,
            mean.mean,
            mean.ci95[0],
            mean.ci95[1]
        );
        group.throughput(Throughput::Elements(steps));
        group.bench_function(format!("{name}/2000-episodes-one-thread"), |b| {
            b.iter(batch)
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
