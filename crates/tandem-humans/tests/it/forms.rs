//! Each human type's model form against the simulated agent of its kind, step by step:
//! closest-first without noise is deterministic and equal to the agent on 10,000 random
//! steps, the random and model humans' distributions are the forms', and the fickle
//! agent's action and next target are drawn as its form says.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::{ClosestFirst, Human, HumanKind, ModelHuman, RandomHuman};
use tandem_model::{
    Action, Domain, HumanModelParams, HumanType, Intention, MAX_LABELS, Observed, Scenario,
    TypeKind,
};
use tandem_pomdp::uniform_index;

/// The index of each kind among [`typed`]'s types.
const MODEL: usize = 0;
const CLOSEST: usize = 1;
const RANDOM: usize = 2;
const FICKLE: usize = 3;

/// `scenario` with these types (prior 1 each), the deterministic ones without noise.
fn typed(mut s: Scenario, kinds: &[TypeKind]) -> Domain {
    s.human_types = kinds
        .iter()
        .enumerate()
        .map(|(i, kind)| HumanType {
            name: format!("t{i}"),
            prior: 1.0,
            kind: kind.clone(),
        })
        .collect();
    Domain::new(s).unwrap()
}

/// One type of each kind, in the order of the constants above.
fn four(s: Scenario, fickle_switch: f64) -> Domain {
    let model = TypeKind::Boltzmann(s.human_model.clone());
    typed(
        s,
        &[
            model,
            TypeKind::ClosestFirst { noise: 0.0 },
            TypeKind::Random,
            TypeKind::Fickle {
                switch: fickle_switch,
                noise: 0.0,
            },
        ],
    )
}

/// Random robot actions from x0, restarting when the mission is complete; calls `check`
/// with (x, the agent's intention, its action, x', its next intention) at every step.
fn drive(
    d: &Domain,
    human: &mut dyn Human,
    steps: usize,
    seed: u64,
    mut check: impl FnMut(Observed, Intention, Action, Observed, Intention),
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = d.initial();
    human.reset(d, x, &mut rng);
    for _ in 0..steps {
        if d.is_terminal(x) {
            x = d.initial();
            human.reset(d, x, &mut rng);
        }
        let g = human.intention();
        let a_h = human.act(d, x, &mut rng);
        let a_r = Action::from_index(uniform_index(&mut rng, 5));
        let (next, _) = d.resolve(x, g, a_r, a_h);
        human.observe(d, next, &mut rng);
        check(x, g, a_h, next, human.intention());
        x = next;
    }
}

fn point(label: usize) -> [f64; MAX_LABELS] {
    let mut p = [0.0; MAX_LABELS];
    p[label] = 1.0;
    p
}

#[test]
fn closest_first_without_noise_is_the_agent_on_ten_thousand_random_steps() {
    // Crowded grids too, where targets change often (one type: six objects and four
    // types would not fit a belief).
    for (d, t) in [
        (four(Scenario::embedded("paper").unwrap(), 0.1), CLOSEST),
        (
            typed(
                Scenario::embedded("grid-6-k5").unwrap(),
                &[TypeKind::ClosestFirst { noise: 0.0 }],
            ),
            0,
        ),
        (
            typed(
                Scenario::embedded("grid-4-k6").unwrap(),
                &[TypeKind::Random, TypeKind::ClosestFirst { noise: 0.0 }],
            ),
            1,
        ),
    ] {
        let k = d.objects();
        assert_eq!(d.type_initial(t), {
            let mut h = ClosestFirst::new(0.0);
            let mut rng = ChaCha8Rng::seed_from_u64(0);
            h.reset(&d, d.initial(), &mut rng);
            point(h.intention().label(k))
        });
        let mut agent = ClosestFirst::new(0.0);
        let mut next = [0.0; MAX_LABELS];
        let mut steps = 0;
        drive(&d, &mut agent, 10_000, 7, |x, g, a_h, x2, g2| {
            let p = d.type_action_probs(t, x, g);
            let mut expected = [0.0; 5];
            expected[a_h.index()] = 1.0;
            assert_eq!(p, expected, "the move at {x:?} with {g:?}");
            d.type_next_into(t, x, g, a_h, x2, &mut next);
            assert_eq!(next, point(g2.label(k)), "the next target at {x2:?}");
            steps += 1;
        });
        assert_eq!(steps, 10_000);
    }
}

#[test]
fn the_random_and_model_humans_move_as_their_forms_say() {
    let d = four(Scenario::embedded("paper").unwrap(), 0.1);
    let k = d.objects();
    drive(&d, &mut RandomHuman, 2000, 1, |x, g, _, x2, _| {
        assert_eq!(g, Intention::None);
        assert_eq!(d.type_action_probs(RANDOM, x, g), [0.2; 5]);
        let mut next = [0.0; MAX_LABELS];
        d.type_next_into(RANDOM, x, g, Action::Wait, x2, &mut next);
        assert_eq!(next, point(x2.human_load(k).unwrap_or(k)));
    });
    // The model human draws its moves from the domain's own Boltzmann model, which the
    // type with `[human_model]`'s constants is.
    drive(
        &d,
        &mut ModelHuman::default(),
        2000,
        2,
        |x, g, _, x2, g2| {
            assert_eq!(d.type_action_probs(MODEL, x, g), d.human_action_probs(x, g));
            let mut next = [0.0; MAX_LABELS];
            d.type_next_into(MODEL, x, g, Action::Wait, x2, &mut next);
            assert_eq!(next, d.next_intention(g, x2));
            assert!(next[g2.label(k)] > 0.0);
        },
    );
}

#[test]
fn the_fickle_agent_draws_its_move_and_next_target_as_its_form_says() {
    // At a handful of states, many draws of the agent's step (cloned each time) give
    // frequencies of (move, next target) within 4.5 standard errors of the form's joint.
    let switch = 0.4;
    let d = typed(
        Scenario::embedded("grid-6-k5").unwrap(),
        &[TypeKind::Fickle { switch, noise: 0.0 }],
    );
    let k = d.objects();
    let mut states: Vec<(Observed, ClosestFirst)> = Vec::new();
    let mut agent = ClosestFirst::new(switch);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut x = d.initial();
    agent.reset(&d, x, &mut rng);
    for t in 0..200 {
        if d.is_terminal(x) {
            break;
        }
        if t % 25 == 0 {
            states.push((x, agent.clone()));
        }
        let g = agent.intention();
        let a = agent.act(&d, x, &mut rng);
        let next = d.resolve(x, g, Action::Wait, a).0;
        agent.observe(&d, next, &mut rng);
        x = next;
    }
    assert!(states.len() >= 4);
    let draws = 20_000;
    for (x, agent) in &states {
        let g = agent.intention();
        let mut counts = vec![[0u32; MAX_LABELS]; 5];
        for i in 0..draws {
            let mut a = agent.clone();
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + i);
            let a_h = a.act(&d, *x, &mut rng);
            let x2 = d.resolve(*x, g, Action::Wait, a_h).0;
            a.observe(&d, x2, &mut rng);
            counts[a_h.index()][a.intention().label(k)] += 1;
        }
        let mut joint = [0.0; MAX_LABELS];
        let p = d.type_action_probs(0, *x, g);
        for a_h in Action::ALL {
            let x2 = d.resolve(*x, g, Action::Wait, a_h).0;
            let pa = d.type_joint_into(0, *x, g, a_h, x2, &mut joint);
            assert!((pa - p[a_h.index()]).abs() < 1e-12);
            for label in 0..=k {
                let f = counts[a_h.index()][label] as f64 / draws as f64;
                let se = (joint[label] * (1.0 - joint[label]) / draws as f64).sqrt();
                assert!(
                    (f - joint[label]).abs() <= 4.5 * se + 1e-12,
                    "{a_h} then {label}: {f} drawn, {} by the form",
                    joint[label]
                );
            }
        }
    }
}

#[test]
fn each_human_knows_its_type() {
    let d = four(Scenario::embedded("paper").unwrap(), 0.1);
    assert_eq!(HumanKind::Model.true_type(&d), Some(MODEL));
    assert_eq!(HumanKind::ClosestFirst.true_type(&d), Some(CLOSEST));
    assert_eq!(HumanKind::Random.true_type(&d), Some(RANDOM));
    assert_eq!(
        HumanKind::Fickle { switch: 0.1 }.true_type(&d),
        Some(FICKLE)
    );
    // A fickle human of another switch is still the fickle type; without such a type, none.
    assert_eq!(
        HumanKind::Fickle { switch: 0.3 }.true_type(&d),
        Some(FICKLE)
    );
    let mut s = Scenario::embedded("paper").unwrap();
    s.human_types = vec![
        HumanType {
            name: "other".into(),
            prior: 1.0,
            kind: TypeKind::Boltzmann(HumanModelParams {
                rationality: 5.0,
                ..HumanModelParams::PAPER
            }),
        },
        HumanType {
            name: "model".into(),
            prior: 1.0,
            kind: TypeKind::Boltzmann(HumanModelParams::PAPER),
        },
    ];
    let d = Domain::new(s).unwrap();
    assert_eq!(
        HumanKind::Model.true_type(&d),
        Some(1),
        "the exact constants first"
    );
    assert_eq!(HumanKind::Random.true_type(&d), None);
}
