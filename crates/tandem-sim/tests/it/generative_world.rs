//! The generative world against the domain world: the same robot, the same human and the
//! same seeds give the same episode, step for step, and the robot's belief tracked through
//! the generative model equals the one tracked in the enumerated MOMDP to 1e-12.

use rand::Rng;
use tandem_humans::HumanKind;
use tandem_model::{DomainModel, Generative, Scenario};
use tandem_pomdp::{Belief, Policy, uniform_index};
use tandem_sim::{DomainWorld, GenerativeWorld, World, run_episode};

/// A robot that draws its actions uniformly from its own stream: the same actions in both
/// worlds, whatever their beliefs.
struct Random;

impl Policy for Random {
    fn action(&self, _: &Belief, rng: &mut dyn Rng) -> usize {
        uniform_index(rng, 5)
    }
}

/// Every hidden value's probability of the first belief also in the second (0 where the
/// second has no such name), and nothing else in the second.
fn assert_same_belief(enumerated: &[(String, f64)], generative: &[(String, f64)], what: &str) {
    for (name, p) in generative {
        let q = enumerated
            .iter()
            .find(|(n, _)| n == name)
            .map_or(0.0, |(_, q)| *q);
        assert!((p - q).abs() < 1e-12, "{what}: {name}: {p} vs {q}");
    }
}

#[test]
fn the_generative_world_replays_the_domain_world_step_for_step() {
    for name in ["paper", "grid-4-k4"] {
        let scenario = Scenario::embedded(name).unwrap();
        let dm = DomainModel::new(scenario.clone()).unwrap();
        let momdp = dm.momdp();
        let g = Generative::from_scenario(scenario).unwrap();
        for human in [HumanKind::Model, HumanKind::ClosestFirst, HumanKind::Random] {
            for episode in 0..10 {
                let mut a = DomainWorld::new(&dm, &momdp, human.build());
                let mut b = GenerativeWorld::new(&g, human.build());
                assert_eq!(a.discount(), b.discount());
                let (ma, ta) = run_episode(&mut a, &Random, 11, episode, 60, true).unwrap();
                let (mb, tb) = run_episode(&mut b, &Random, 11, episode, 60, true).unwrap();
                assert_eq!(ma, mb, "{name} {human} episode {episode}");
                let (ta, tb) = (ta.unwrap(), tb.unwrap());
                assert_eq!(ta.steps.len(), tb.steps.len());
                for (sa, sb) in ta.steps.iter().zip(&tb.steps) {
                    let what = format!("{name} {human} episode {episode} step {}", sa.t);
                    assert_eq!(sa.state, sb.state, "{what}");
                    assert_eq!(sa.robot_action, sb.robot_action, "{what}");
                    assert_eq!(sa.human_action, sb.human_action, "{what}");
                    assert_eq!(sa.events, sb.events, "{what}");
                    assert_same_belief(&sa.belief, &sb.belief, &what);
                }
                assert_eq!(ta.final_state, tb.final_state);
                assert_same_belief(&ta.final_belief, &tb.final_belief, "final");
            }
        }
    }
}

/// The same names' marginals (types or intentions) to 1e-12.
fn assert_same_marginal(a: &[(String, f64)], b: &[(String, f64)], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for ((na, pa), (nb, pb)) in a.iter().zip(b) {
        assert_eq!(na, nb, "{what}");
        assert!((pa - pb).abs() < 1e-12, "{what}: {na}: {pa} vs {pb}");
    }
}

#[test]
fn with_human_types_the_generative_world_tracks_the_typed_belief_as_the_momdp_does() {
    // paper with three types: the hidden part is (type, intention) in both worlds, named
    // alike (`rational-o0`, ...), and the belief over it, its marginals and the posterior
    // on the true type agree step for step.
    let dm = crate::types::typed_paper();
    let momdp = dm.momdp();
    let g = Generative::new(dm.domain().clone());
    assert_eq!(g.hidden_len(), 3 * 4);
    for human in [HumanKind::Model, HumanKind::ClosestFirst, HumanKind::Random] {
        for episode in 0..6 {
            let mut a = DomainWorld::of_kind(&dm, &momdp, human);
            let mut b = GenerativeWorld::of_kind(&g, human);
            let (ma, ta) = run_episode(&mut a, &Random, 5, episode, 50, true).unwrap();
            let (mb, tb) = run_episode(&mut b, &Random, 5, episode, 50, true).unwrap();
            let what = format!("{human} episode {episode}");
            assert_eq!(ma.steps, mb.steps, "{what}");
            assert_eq!(ma.discounted_return, mb.discounted_return, "{what}");
            let (pa, pb) = (ma.type_posterior.unwrap(), mb.type_posterior.unwrap());
            assert!((pa - pb).abs() < 1e-12, "{what}: {pa} vs {pb}");
            let (ta, tb) = (ta.unwrap(), tb.unwrap());
            for (sa, sb) in ta.steps.iter().zip(&tb.steps) {
                let what = format!("{what} step {}", sa.t);
                assert_eq!(sa.state, sb.state, "{what}");
                assert_same_belief(&sa.belief, &sb.belief, &what);
                let (ka, kb) = (
                    sa.marginals.as_ref().unwrap(),
                    sb.marginals.as_ref().unwrap(),
                );
                assert_same_marginal(&ka.types, &kb.types, &what);
                assert_same_marginal(&ka.intentions, &kb.intentions, &what);
            }
            assert_same_belief(&ta.final_belief, &tb.final_belief, "final");
        }
    }
}
