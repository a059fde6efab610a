//! Fitting types to recorded episodes: the fitter's likelihood equals the model forms'
//! forward recursion, a Boltzmann human's constants are recovered, kinds are told apart,
//! a 50/50 mixture gives its weights, and a fit is the same for the same seed.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::HumanKind;
use tandem_humans::fit::{FitConfig, FitKind, episode_log_likelihood, fit, log_likelihoods};
use tandem_humans::record::{Episode, EpisodeRecord, RecordedStep, RecordedX, check_episode};
use tandem_model::{Action, Domain, HumanModelParams, HumanType, Scenario, TypeKind};
use tandem_pomdp::uniform_index;

/// `n` episodes of `human` on `scenario` against a robot moving at random, recorded and
/// read back as `tandem fit` reads them, cut off after `horizon` steps.
pub(crate) fn recorded(
    scenario: &Scenario,
    human: HumanKind,
    n: usize,
    seed: u64,
    horizon: usize,
) -> Vec<Episode> {
    let d = Domain::new(scenario.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut h = human.build();
            let mut x = d.initial();
            h.reset(&d, x, &mut rng);
            let mut steps = Vec::new();
            while steps.len() < horizon && !d.is_terminal(x) {
                let g = h.intention();
                let a_h = h.act(&d, x, &mut rng);
                let a_r = Action::from_index(uniform_index(&mut rng, 5));
                steps.push(RecordedStep {
                    x: RecordedX::of(&d, x),
                    human: a_h,
                    robot: a_r,
                });
                x = d.resolve(x, g, a_r, a_h).0;
                h.observe(&d, x, &mut rng);
            }
            let record = EpisodeRecord {
                scenario: scenario.name.clone(),
                seed: Some(seed),
                episode: Some(i as u64),
                human: Some(human),
                human_model: None,
                study: Default::default(),
                steps,
                end: RecordedX::of(&d, x),
            };
            check_episode(&record, &d, i + 1).unwrap()
        })
        .collect()
}

fn paper() -> Scenario {
    Scenario::embedded("paper").unwrap()
}

fn all_kinds() -> Vec<FitKind> {
    vec![FitKind::Boltzmann, FitKind::ClosestFirst, FitKind::Random]
}

#[test]
fn the_fitters_likelihood_is_the_model_forms_forward_recursion() {
    // Episodes of every human, scored under one type of each kind with constants away from
    // the defaults; the fitter's tables and duals against the model's own functions.
    let kinds = [
        TypeKind::Boltzmann(HumanModelParams {
            rationality: 1.3,
            redraw_beta: 0.7,
            idle: 0.3,
            switch: 0.12,
        }),
        TypeKind::ClosestFirst { noise: 0.2 },
        TypeKind::Random,
        TypeKind::Fickle {
            switch: 0.25,
            noise: 0.15,
        },
    ];
    for name in ["paper", "grid-6-k5"] {
        let mut s = Scenario::embedded(name).unwrap();
        let mut episodes = Vec::new();
        for (i, h) in HumanKind::ALL.iter().enumerate() {
            episodes.extend(recorded(&s, *h, 5, i as u64, 60));
        }
        for kind in &kinds {
            s.human_types = vec![HumanType {
                name: "t".into(),
                prior: 1.0,
                kind: kind.clone(),
            }];
            let d = Domain::new(s.clone()).unwrap();
            let fast = log_likelihoods(&d, &episodes, kind);
            for (e, f) in episodes.iter().zip(fast) {
                let reference = episode_log_likelihood(&d, 0, e);
                assert!(
                    (f - reference).abs() <= 1e-9 * reference.abs().max(1.0),
                    "{name}, {}: {f} vs {reference}",
                    kind.name()
                );
            }
        }
    }
}

#[test]
fn a_boltzmann_humans_constants_are_recovered_from_500_episodes() {
    // The model human of `paper` against a robot that moves at random, 500 episodes of up
    // to 200 steps (43,800 moves): rationality within 10%, idle and switch within 0.02
    // (idle is the least determined, its standard error about 0.02 here); for both sets of
    // constants every estimate is within three standard errors of the truth (over seeds
    // the estimates of the second set scatter as their standard errors say: rationality
    // 3.02, 2.97, 3.03, 3.02, 2.91, 2.95 ± 0.045).
    for (truth, strict) in [
        (HumanModelParams::PAPER, true),
        (
            HumanModelParams {
                rationality: 3.0,
                redraw_beta: 0.5,
                idle: 0.3,
                switch: 0.1,
            },
            false,
        ),
    ] {
        let mut s = paper();
        s.human_model = truth.clone();
        let episodes = recorded(&s, HumanKind::Model, 500, 11, 200);
        let f = fit(
            &Domain::new(s).unwrap(),
            &episodes,
            &FitConfig::new(1, all_kinds()),
        )
        .unwrap();
        assert_eq!(f.types.len(), 1);
        let t = &f.types[0];
        assert_eq!(t.kind, FitKind::Boltzmann, "{:?}", f.candidates);
        let p = |name: &str| t.parameters.iter().find(|p| p.name == name).unwrap();
        let (beta, idle, switch) = (p("rationality"), p("idle"), p("switch"));
        if strict {
            assert!(
                (beta.value - truth.rationality).abs() <= 0.1 * truth.rationality,
                "rationality {} for {}",
                beta.value,
                truth.rationality
            );
            assert!(
                (idle.value - truth.idle).abs() <= 0.02,
                "idle {}",
                idle.value
            );
            assert!(
                (switch.value - truth.switch).abs() <= 0.02,
                "switch {}",
                switch.value
            );
        }
        for (p, v) in [
            (beta, truth.rationality),
            (idle, truth.idle),
            (switch, truth.switch),
            (p("redraw_beta"), truth.redraw_beta),
        ] {
            assert!(
                (p.value - v).abs() <= 3.0 * p.std_error,
                "{} {} ± {} for {v}",
                p.name,
                p.value,
                p.std_error
            );
            let half = (p.ci95[1] - p.ci95[0]) / 2.0;
            assert!((half - 1.96 * p.std_error).abs() < 1e-3 * half, "{p:?}");
        }
        assert!(f.converged);
    }
}

#[test]
fn each_simulated_human_is_fitted_as_its_own_kind() {
    let s = paper();
    let d = Domain::new(s.clone()).unwrap();
    for (human, kind) in [
        (HumanKind::Random, FitKind::Random),
        (HumanKind::ClosestFirst, FitKind::ClosestFirst),
        (HumanKind::Model, FitKind::Boltzmann),
    ] {
        let episodes = recorded(&s, human, 100, 3, 200);
        let f = fit(&d, &episodes, &FitConfig::new(1, all_kinds())).unwrap();
        assert_eq!(f.types[0].kind, kind, "{human}: {:?}", f.candidates);
    }
    // The closest-first agent never strays: its noise is 0, and the likelihood-ratio
    // interval is [0, 2.4 / (0.8 · moves)] or so.
    let episodes = recorded(&s, HumanKind::ClosestFirst, 100, 3, 200);
    let f = fit(
        &d,
        &episodes,
        &FitConfig::new(1, vec![FitKind::ClosestFirst]),
    )
    .unwrap();
    let noise = &f.types[0].parameters[0];
    assert_eq!(noise.value, 0.0);
    assert!(noise.ci95[0] == 0.0 && noise.ci95[1] < 0.01, "{noise:?}");
}

#[test]
fn a_50_50_mixture_of_model_and_closest_first_humans_gives_its_weights() {
    let s = paper();
    let d = Domain::new(s.clone()).unwrap();
    let mut episodes = recorded(&s, HumanKind::Model, 250, 21, 200);
    episodes.extend(recorded(&s, HumanKind::ClosestFirst, 250, 22, 200));
    let config = FitConfig::new(2, all_kinds());
    let f = fit(&d, &episodes, &config).unwrap();
    let kinds: Vec<FitKind> = f.types.iter().map(|t| t.kind).collect();
    assert_eq!(kinds, [FitKind::Boltzmann, FitKind::ClosestFirst]);
    for t in &f.types {
        assert!((t.weight - 0.5).abs() <= 0.05, "{:?}", f.types);
        assert!(t.weight_ci95[0] <= 0.5 && 0.5 <= t.weight_ci95[1]);
    }
    // Each episode goes to its own human's type.
    let right = f
        .responsibilities
        .iter()
        .enumerate()
        .filter(|(e, r)| (r[0] > 0.5) == (*e < 250))
        .count();
    assert!(right >= 490, "{right} of 500 episodes");
    // The same seed, the same fit, to the last bit.
    assert_eq!(fit(&d, &episodes, &config).unwrap(), f);
    // The written types are a valid scenario that solve takes.
    let mut typed = s;
    typed.human_types = f.human_types();
    typed.validate().unwrap();
    assert_eq!(typed.human_types[1].name, "closest-first");
}
