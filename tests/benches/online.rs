//! The online planner's decisions at fixed simulation counts, on one core: on `paper`, on
//! `grid-20-k12` (never enumerated: up to 5.5 · 10^10 states) and on the largest workspace
//! the domain allows, `grid-255-k16`; each from the beliefs met along one greedy episode
//! against the model human, so that decisions are timed where they are made.
//!
//! Run with `cargo bench -p tandem-tests --bench online`. Targets: at least 10 decisions a
//! second at the budget the test suite's 2% comparison with QMDP uses (100 simulations), and
//! at least 50,000 simulated steps a second inside the search (criterion prints the steps
//! as elem/s: a step is a belief and an action whose exact outcomes are listed). Also
//! printed once per case: the decision time at 1,000 simulations, to find the largest
//! workspace where a decision still takes under 100 ms.

use std::sync::Arc;
use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::HumanKind;
use tandem_model::{DomainPlanner, Generative, GreedyRobot, Scenario};
use tandem_pomdp::{Belief, OnlineModel};
use tandem_sim::{GenerativeWorld, run_episode};
use tandem_solvers::{OnlineConfig, OnlinePolicy};

/// The robot's beliefs along one episode of the greedy robot against the model human.
fn beliefs(g: &Generative) -> Vec<Belief> {
    let greedy = GreedyRobot::new(Arc::new(g.clone()));
    let mut world = GenerativeWorld::new(g, HumanKind::Model.build());
    let (_, trace) = run_episode(&mut world, &greedy, 3, 0, 40, true).unwrap();
    let trace = trace.unwrap();
    let k = g.objects();
    trace
        .steps
        .iter()
        .map(|s| {
            let probs: Vec<f64> = s.belief.iter().map(|(_, p)| *p).collect();
            assert_eq!(probs.len(), k + 1);
            Belief::from_raw(s.observed, probs)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for name in ["paper", "grid-20-k12", "grid-255-k16"] {
        let g = Generative::from_scenario(Scenario::embedded(name).unwrap()).unwrap();
        let model: Arc<dyn OnlineModel> = Arc::new(DomainPlanner::new(g.clone()));
        let points = beliefs(&g);
        let mut group = c.benchmark_group(format!("online/{name}"));
        group.sample_size(10);
        for simulations in [100u32, 1000] {
            let policy =
                OnlinePolicy::new(Arc::clone(&model), OnlineConfig::simulations(simulations))
                    .unwrap();
            // The steps a decision lists on average, for criterion's throughput, and one
            // pass over the beliefs timed by hand for the summary line.
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let started = Instant::now();
            let steps: u64 = points.iter().map(|b| policy.plan(b, &mut rng).steps).sum();
            let per_decision = started.elapsed().as_secs_f64() / points.len() as f64;
            let mean_steps = steps / points.len() as u64;
            eprintln!(
                "online {name} at {simulations} simulations: {:.2} ms a decision ({:.0} \
                 decisions/s), {mean_steps} steps a decision ({:.0} steps/s) on one core",
                per_decision * 1e3,
                1.0 / per_decision,
                mean_steps as f64 / per_decision
            );
            group.throughput(Throughput::Elements(mean_steps));
            let mut i = 0;
            group.bench_function(format!("{simulations} simulations"), |bench| {
                bench.iter(|| {
                    i = (i + 1) % points.len();
                    policy.plan(&points[i], &mut rng).action
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
