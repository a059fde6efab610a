//! Fitting human types to 500 recorded episodes of `paper`.
//!
//! Run with `cargo bench -p tandem-humans --bench fit`. Target: one type (every default
//! kind tried, the best kept by BIC) fitted to 500 episodes of the model human within 2 s
//! on one core (the fitter is single-threaded). Also measured: two types fitted to a 50/50
//! mixture of model and closest-first humans (EM over six kind combinations).

use criterion::{Criterion, criterion_group, criterion_main};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::HumanKind;
use tandem_humans::fit::{FitConfig, FitKind, fit};
use tandem_humans::record::{Episode, EpisodeRecord, RecordedStep, RecordedX, check_episode};
use tandem_model::{Action, Domain, Scenario};
use tandem_pomdp::uniform_index;

/// `n` episodes of `human` on `paper` against a robot moving at random (up to 200 steps).
fn recorded(d: &Domain, human: HumanKind, n: usize, seed: u64) -> Vec<Episode> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut h = human.build();
            let mut x = d.initial();
            h.reset(d, x, &mut rng);
            let mut steps = Vec::new();
            while steps.len() < 200 && !d.is_terminal(x) {
                let g = h.intention();
                let a_h = h.act(d, x, &mut rng);
                let a_r = Action::from_index(uniform_index(&mut rng, 5));
                steps.push(RecordedStep {
                    x: RecordedX::of(d, x),
                    human: a_h,
                    robot: a_r,
                });
                x = d.resolve(x, g, a_r, a_h).0;
                h.observe(d, x, &mut rng);
            }
            let record = EpisodeRecord {
                scenario: d.scenario().name.clone(),
                seed: None,
                episode: None,
                human: Some(human),
                human_model: None,
                study: Default::default(),
                steps,
                end: RecordedX::of(d, x),
            };
            check_episode(&record, d, i + 1).expect("a recorded episode")
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let d = Domain::new(Scenario::embedded("paper").unwrap()).unwrap();
    let kinds = vec![FitKind::Boltzmann, FitKind::ClosestFirst, FitKind::Random];
    let model = recorded(&d, HumanKind::Model, 500, 1);
    let mut mixture = recorded(&d, HumanKind::Model, 250, 2);
    mixture.extend(recorded(&d, HumanKind::ClosestFirst, 250, 3));
    let moves = |e: &[Episode]| e.iter().map(|e| e.steps.len()).sum::<usize>();
    eprintln!(
        "500 episodes of the model human: {} moves; the mixture: {} moves",
        moves(&model),
        moves(&mixture)
    );
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    let one = FitConfig::new(1, kinds.clone());
    group.bench_function("paper-500-model-one-type", |b| {
        b.iter(|| fit(&d, &model, &one).unwrap())
    });
    let two = FitConfig::new(2, kinds);
    group.bench_function("paper-500-mixture-two-types", |b| {
        b.iter(|| fit(&d, &mixture, &two).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
