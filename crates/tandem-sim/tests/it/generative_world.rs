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
