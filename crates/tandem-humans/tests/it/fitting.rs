//! Fitting types to recorded episodes: the fitter's likelihood equals the model forms'
//! forward recursion; a Boltzmann human's constants are recovered from a start away from
//! them, with standard errors that a finite-difference Hessian of the likelihood confirms;
//! fickle and noisy closest-first humans are recovered; kinds are told apart; 50/50 and
//! 70/30 mixtures give their weights from EM's equal start; a fit is the same for the same
//! seed.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::fit::{FitConfig, FitKind, episode_log_likelihood, fit, log_likelihoods};
use tandem_humans::record::{Episode, EpisodeRecord, RecordedStep, RecordedX, check_episode};
use tandem_humans::{ClosestFirst, Human, HumanKind};
use tandem_model::{
    Action, Domain, HumanModelParams, HumanType, Intention, Observed, Scenario, TypeKind,
};
use tandem_pomdp::{uniform_index, unit_f64};

/// `n` episodes of `human` on `scenario` against a robot moving at random, recorded and
/// read back as `tandem fit` reads them, cut off after `horizon` steps.
pub(crate) fn recorded(
    scenario: &Scenario,
    human: HumanKind,
    n: usize,
    seed: u64,
    horizon: usize,
) -> Vec<Episode> {
    recorded_with(scenario, &|| human.build(), human, n, seed, horizon)
}

/// [`recorded`] with the humans `make` builds (recorded as `label`).
fn recorded_with(
    scenario: &Scenario,
    make: &dyn Fn() -> Box<dyn Human>,
    label: HumanKind,
    n: usize,
    seed: u64,
    horizon: usize,
) -> Vec<Episode> {
    let human = label;
    let d = Domain::new(scenario.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut h = make();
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

/// (3.0, 0.5, 0.3, 0.1), the constants away from the paper's.
const AWAY: HumanModelParams = HumanModelParams {
    rationality: 3.0,
    redraw_beta: 0.5,
    idle: 0.3,
    switch: 0.1,
};

/// The Boltzmann constants fitted to `episodes` by a fit that starts from `start` (the
/// fitted scenario's `[human_model]`, where a Boltzmann type starts).
fn fit_boltzmann(start: &HumanModelParams, episodes: &[Episode]) -> tandem_humans::fit::Fit {
    let mut s = paper();
    s.human_model = start.clone();
    let f = fit(
        &Domain::new(s).unwrap(),
        episodes,
        &FitConfig::new(1, all_kinds()),
    )
    .unwrap();
    assert_eq!(f.types.len(), 1);
    assert_eq!(f.types[0].kind, FitKind::Boltzmann, "{:?}", f.candidates);
    assert!(f.converged);
    f
}

#[test]
fn a_boltzmann_humans_constants_are_recovered_from_a_start_away_from_them() {
    // The model human of `paper` against a robot that moves at random, 500 episodes of up
    // to 200 steps, generated with one set of constants and fitted from the other (the
    // paper's (2.0, 1.0, 0.1, 0.05) and (3.0, 0.5, 0.3, 0.1)): every estimate within three
    // standard errors of the truth, and every start more than three away, so that an
    // optimiser that does not move fails. With the paper's constants as the truth,
    // rationality within 10% and idle and switch within 0.02 too.
    for (truth, start, strict) in [
        (AWAY, HumanModelParams::PAPER, false),
        (HumanModelParams::PAPER, AWAY, true),
    ] {
        let mut s = paper();
        s.human_model = truth.clone();
        let episodes = recorded(&s, HumanKind::Model, 500, 11, 200);
        let f = fit_boltzmann(&start, &episodes);
        let t = &f.types[0];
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
        for (p, v, from) in [
            (beta, truth.rationality, start.rationality),
            (idle, truth.idle, start.idle),
            (switch, truth.switch, start.switch),
            (p("redraw_beta"), truth.redraw_beta, start.redraw_beta),
        ] {
            assert!(
                (p.value - v).abs() <= 3.0 * p.std_error,
                "{} {} ± {} for {v}",
                p.name,
                p.value,
                p.std_error
            );
            // An optimiser that never moved would fail the check above.
            assert!(
                (from - v).abs() > 3.0 * p.std_error,
                "{}: the start {from} is within three standard errors of the truth {v}",
                p.name
            );
            let half = (p.ci95[1] - p.ci95[0]) / 2.0;
            assert!((half - 1.96 * p.std_error).abs() < 1e-3 * half, "{p:?}");
        }
    }
}

/// The inverse of a symmetric positive definite matrix, by Gauss-Jordan elimination.
fn inverse(mut a: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        inv.swap(c, p);
        let d = a[c][c];
        for j in 0..n {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                for j in 0..n {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

#[test]
fn standard_errors_agree_with_a_finite_difference_hessian_of_the_likelihood() {
    // The fitter differentiates its exact gradient; here the log-likelihood itself (the
    // public per-episode values, summed) is differenced twice, independently of it.
    let mut s = paper();
    s.human_model = AWAY;
    let episodes = recorded(&s, HumanKind::Model, 200, 5, 200);
    let f = fit_boltzmann(&HumanModelParams::PAPER, &episodes);
    let t = &f.types[0];
    let theta: Vec<f64> = ["rationality", "redraw_beta", "idle", "switch"]
        .iter()
        .map(|n| t.parameters.iter().find(|p| &p.name == n).unwrap().value)
        .collect();
    let d = Domain::new(paper()).unwrap();
    let ll = |th: &[f64]| -> f64 {
        let kind = TypeKind::Boltzmann(HumanModelParams {
            rationality: th[0],
            redraw_beta: th[1],
            idle: th[2],
            switch: th[3],
        });
        log_likelihoods(&d, &episodes, &kind).iter().sum()
    };
    let h: Vec<f64> = theta.iter().map(|v| 1e-3 * v.abs().max(0.05)).collect();
    let mut info = vec![vec![0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let at = |si: f64, sj: f64| {
                let mut th = theta.clone();
                th[i] += si * h[i];
                th[j] += sj * h[j];
                ll(&th)
            };
            let second = if i == j {
                (at(1.0, 0.0) - 2.0 * ll(&theta) + at(-1.0, 0.0)) / (h[i] * h[i])
            } else {
                (at(1.0, 1.0) - at(1.0, -1.0) - at(-1.0, 1.0) + at(-1.0, -1.0))
                    / (4.0 * h[i] * h[j])
            };
            info[i][j] = -second;
        }
    }
    let cov = inverse(info);
    for (i, name) in ["rationality", "redraw_beta", "idle", "switch"]
        .iter()
        .enumerate()
    {
        let p = t.parameters.iter().find(|p| &p.name == name).unwrap();
        let se = cov[i][i].sqrt();
        assert!(
            (p.std_error - se).abs() <= 0.02 * se,
            "{name}: the fitter's standard error {} against {se} from the Hessian",
            p.std_error
        );
    }
}

#[test]
fn a_fickle_humans_switch_is_recovered() {
    // The fickle agent switching with probability 0.25 per step (the fit starts at 0.1):
    // told from closest-first, random and Boltzmann, its switch within three standard
    // errors, and its noise (the agent has none) small.
    let s = paper();
    let d = Domain::new(s.clone()).unwrap();
    let truth = 0.25;
    let episodes = recorded(&s, HumanKind::Fickle { switch: truth }, 300, 8, 200);
    let mut kinds = all_kinds();
    kinds.push(FitKind::Fickle);
    let f = fit(&d, &episodes, &FitConfig::new(1, kinds)).unwrap();
    let t = &f.types[0];
    assert_eq!(t.kind, FitKind::Fickle, "{:?}", f.candidates);
    let switch = t.parameters.iter().find(|p| p.name == "switch").unwrap();
    let noise = t.parameters.iter().find(|p| p.name == "noise").unwrap();
    assert!(
        (switch.value - truth).abs() <= 3.0 * switch.std_error,
        "switch {} ± {}",
        switch.value,
        switch.std_error
    );
    assert!(
        (tandem_model::DEFAULT_FICKLE_SWITCH - truth).abs() > 3.0 * switch.std_error,
        "the start is within three standard errors of the truth"
    );
    assert!(noise.value < 0.01, "noise {}", noise.value);
}

/// Closest-first that, with probability `noise`, moves uniformly at random instead of by
/// its rule (its target unchanged): the closest-first type's semantics with that noise.
struct Noisy {
    inner: ClosestFirst,
    noise: f64,
}

impl Human for Noisy {
    fn reset(&mut self, domain: &Domain, x: Observed, rng: &mut dyn rand::Rng) {
        self.inner.reset(domain, x, rng);
    }
    fn intention(&self) -> Intention {
        self.inner.intention()
    }
    fn act(&mut self, domain: &Domain, x: Observed, rng: &mut dyn rand::Rng) -> Action {
        let rule = self.inner.act(domain, x, rng);
        if unit_f64(rng) < self.noise {
            Action::from_index(uniform_index(rng, 5))
        } else {
            rule
        }
    }
    fn observe(&mut self, domain: &Domain, next: Observed, rng: &mut dyn rand::Rng) {
        self.inner.observe(domain, next, rng);
    }
}

#[test]
fn a_noisy_closest_first_humans_noise_is_recovered() {
    let s = paper();
    let d = Domain::new(s.clone()).unwrap();
    let truth = 0.2;
    let make = || -> Box<dyn Human> {
        Box::new(Noisy {
            inner: ClosestFirst::new(0.0),
            noise: truth,
        })
    };
    let episodes = recorded_with(&s, &make, HumanKind::ClosestFirst, 200, 9, 200);
    let f = fit(&d, &episodes, &FitConfig::new(1, all_kinds())).unwrap();
    let t = &f.types[0];
    assert_eq!(t.kind, FitKind::ClosestFirst, "{:?}", f.candidates);
    let noise = &t.parameters[0];
    assert!(
        (noise.value - truth).abs() <= 3.0 * noise.std_error,
        "noise {} ± {}",
        noise.value,
        noise.std_error
    );
    assert!(
        noise.ci95[0] <= truth && truth <= noise.ci95[1],
        "{noise:?}"
    );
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
fn a_70_30_mixture_gives_its_weights_from_an_equal_start() {
    // EM starts its two types at 50/50; the truth is 350 model humans and 150
    // closest-first ones.
    let s = paper();
    let d = Domain::new(s.clone()).unwrap();
    let mut episodes = recorded(&s, HumanKind::Model, 350, 31, 200);
    episodes.extend(recorded(&s, HumanKind::ClosestFirst, 150, 32, 200));
    let f = fit(&d, &episodes, &FitConfig::new(2, all_kinds())).unwrap();
    let kinds: Vec<FitKind> = f.types.iter().map(|t| t.kind).collect();
    assert_eq!(kinds, [FitKind::Boltzmann, FitKind::ClosestFirst]);
    for (t, truth) in f.types.iter().zip([0.7, 0.3]) {
        assert!((t.weight - truth).abs() <= 0.05, "{:?}", f.types);
        assert!(t.weight_ci95[0] <= truth && truth <= t.weight_ci95[1]);
    }
    let right = f
        .responsibilities
        .iter()
        .enumerate()
        .filter(|(e, r)| (r[0] > 0.5) == (*e < 350))
        .count();
    assert!(right >= 490, "{right} of 500 episodes");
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
