//! The robot with several human types: its belief learns the true type against each
//! listed kind, traces carry the marginals and become records that `tandem fit` reads, and
//! with one type nothing is added.

use tandem_humans::HumanKind;
use tandem_humans::fit::{FitConfig, FitKind, fit};
use tandem_humans::record::parse_episodes;
use tandem_model::{DomainModel, HumanModelParams, HumanType, Scenario, TypeKind};
use tandem_pomdp::Momdp;
use tandem_sim::{BatchConfig, DomainWorld, episode_record, run_batch, run_batch_traced};
use tandem_solvers::{Budget, Problem, SolvedPolicy, SolverSpec, Target, solve};

/// `paper` with the three types of the issue: rational (0.5), closest-first with noise
/// 0.05 (0.3), random (0.2).
pub(crate) fn typed_paper() -> DomainModel {
    let mut s = Scenario::embedded("paper").unwrap();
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
    DomainModel::new(s).unwrap()
}

fn qmdp(m: &Momdp) -> SolvedPolicy {
    let spec = "qmdp"
        .parse::<SolverSpec>()
        .unwrap()
        .with_target(Target::Residual(1e-6));
    solve(
        &spec,
        &Problem::new(m.clone()),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap()
    .policy
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn against_each_listed_kind_the_median_posterior_on_the_true_type_is_at_least_0_9() {
    let dm = typed_paper();
    let m = dm.momdp();
    let policy = qmdp(&m);
    let config = BatchConfig {
        episodes: 200,
        seed: 14,
        horizon: 200,
    };
    // Final medians measured: 0.996 (model), 0.9998 (closest-first), 0.985 (random).
    for (human, t) in [
        (HumanKind::Model, 0),
        (HumanKind::ClosestFirst, 1),
        (HumanKind::Random, 2),
    ] {
        let world = || DomainWorld::of_kind(&dm, &m, human);
        assert_eq!(world().true_type(), Some(t));
        // Every step's posterior on the true type, from the traces' marginals.
        let (result, paths) = run_batch_traced(world, &policy, config, &|_| {}, None, &|_, tr| {
            tr.steps
                .iter()
                .map(|s| s.marginals.as_ref().unwrap().types[t].1)
                .chain([tr.final_marginals.as_ref().unwrap().types[t].1])
                .collect::<Vec<f64>>()
        })
        .unwrap();
        let finals: Vec<f64> = result
            .episodes
            .iter()
            .map(|(_, e)| e.type_posterior.unwrap())
            .collect();
        assert!(median(finals.clone()) >= 0.9, "{human}: {}", median(finals));
        let stat = result.summary.type_posterior.unwrap();
        assert!(stat.mean > 0.8, "{human}: mean {}", stat.mean);
        // The traces end where the metric does; before any move the belief is the prior.
        for ((_, p), f) in paths.iter().zip(&finals) {
            assert_eq!(p.last(), Some(f));
            let prior = dm.domain().human_type(t).prior;
            assert!((p[0] - prior).abs() < 1e-12);
        }
        // The steps until the posterior first passes 0.9 (never: the episode's length).
        let steps: Vec<f64> = paths
            .iter()
            .map(|(_, p)| p.iter().position(|&q| q >= 0.9).unwrap_or(p.len()) as f64)
            .collect();
        // Measured (seed 14, 200 episodes): 5 steps against the model human, 4 against
        // the closest-first one, 23 against the random one, whose moves the rational
        // type with intention `none` explains almost as well until it carries an object
        // about at random.
        let bound = if human == HumanKind::Random {
            30.0
        } else {
            8.0
        };
        assert!(median(steps.clone()) <= bound, "{human}: {}", median(steps));
    }
    // The fickle human is none of the three types: no metric.
    let r = run_batch(
        || DomainWorld::of_kind(&dm, &m, HumanKind::Fickle { switch: 0.1 }),
        &policy,
        BatchConfig {
            episodes: 10,
            ..config
        },
        &|_| {},
        None,
    )
    .unwrap();
    assert!(r.episodes.iter().all(|(_, e)| e.type_posterior.is_none()));
    assert!(r.summary.type_posterior.is_none());
}

#[test]
fn with_one_type_there_is_no_type_posterior_and_no_marginals() {
    let dm = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let m = dm.momdp();
    let policy = qmdp(&m);
    let (result, traces) = run_batch_traced(
        || DomainWorld::of_kind(&dm, &m, HumanKind::Model),
        &policy,
        BatchConfig {
            episodes: 5,
            seed: 1,
            horizon: 200,
        },
        &|_| {},
        None,
        &|_, tr| tr.clone(),
    )
    .unwrap();
    assert!(result.summary.type_posterior.is_none());
    for (_, t) in &traces {
        assert!(t.final_marginals.is_none() && t.steps.iter().all(|s| s.marginals.is_none()));
        let json = serde_json::to_value(t).unwrap();
        assert!(json.get("final_marginals").is_none());
        assert!(json["metrics"].get("type_posterior").is_none());
    }
    // The traced batch is the untraced one.
    let plain = run_batch(
        || DomainWorld::of_kind(&dm, &m, HumanKind::Model),
        &policy,
        result.config,
        &|_| {},
        None,
    )
    .unwrap();
    assert_eq!(plain, result);
}

#[test]
fn traces_become_records_that_read_back_and_fit() {
    let dm = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let m = dm.momdp();
    let policy = qmdp(&m);
    let d = dm.domain();
    let config = BatchConfig {
        episodes: 300,
        seed: 5,
        horizon: 200,
    };
    let lines = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            run_batch_traced(
                || DomainWorld::of_kind(&dm, &m, HumanKind::Model),
                &policy,
                config,
                &|_| {},
                None,
                &|_, tr| {
                    serde_json::to_string(&episode_record(d, tr, Some(HumanKind::Model)).unwrap())
                        .unwrap()
                },
            )
            .unwrap()
            .1
            .into_iter()
            .map(|(_, l)| l)
            .collect::<Vec<String>>()
        })
    };
    let text = lines(1).join("\n");
    assert_eq!(
        lines(2).join("\n"),
        text,
        "the same records on any number of threads"
    );
    let episodes = parse_episodes(&text, d).unwrap();
    assert_eq!(episodes.len(), 300);
    assert_eq!(episodes[0].human_model, Some(HumanModelParams::PAPER));
    let f = fit(
        d,
        &episodes,
        &FitConfig::new(
            1,
            vec![FitKind::Boltzmann, FitKind::ClosestFirst, FitKind::Random],
        ),
    )
    .unwrap();
    assert_eq!(f.types[0].kind, FitKind::Boltzmann, "{:?}", f.candidates);
    let beta = &f.types[0].parameters[0];
    assert!(beta.ci95[0] < 2.0 && 2.0 < beta.ci95[1], "{beta:?}");
}
