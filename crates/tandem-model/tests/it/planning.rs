//! The domain as online planners see it: the relaxation's values worked out by hand on a
//! corridor, the planner's outcomes equal to the generative model's successors, its
//! particles and fingerprints, and the greedy robot's choices case by case.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_model::{
    Action, DomainModel, DomainPlanner, Generative, GreedyRobot, Intention, MAX_LABELS, Observed,
    Relaxation, Scenario, Status, Successors, belief_of, greedy_action,
};
use tandem_pomdp::online::{Outcomes, Particle, SparseBelief};
use tandem_pomdp::{OnlineModel, Policy};

use crate::model::layout;

/// A 1×7 corridor: object 0 at cell 0, the human at 1, the box at 3, the robot at 5,
/// object 1 at 6.
fn corridor7() -> DomainModel {
    layout(7, 1, &[], [3, 0], &[[0, 0], [6, 0]], [5, 0], [1, 0])
}

/// The human's pace at rationality 2: steps per cell, the inverse of its net progress
/// (one move closer with weight 1, the wait with e^-2, three moves away with e^-4 each).
fn pace() -> f64 {
    let (toward, wait, away) = (1.0, (-2.0f64).exp(), 3.0 * (-4.0f64).exp());
    (toward + wait + away) / (toward - away)
}

#[test]
fn the_relaxation_values_the_corridor_as_worked_out_by_hand() {
    let dm = corridor7();
    let d = dm.domain();
    let r = Relaxation::new(d);
    let x0 = d.initial();
    let g = 0.95f64;
    // The robot fetches object 1 (1 step) and boxes it (3 more): delivered at step 4. The
    // human heading for object 0 fetches it (1 cell) and boxes it (3 cells) at its pace.
    let human = (4.0 * pace()).round();
    assert_eq!(human, 5.0);
    let expected = 10.0 * g.powi(3) + 10.0 * g.powf(human - 1.0) + 50.0 * g.powf(human - 1.0);
    let v = r.value(d, x0, Intention::Object(0));
    assert!((v - expected).abs() < 1e-12, "{v} vs {expected}");
    // With no intention the human waits 1 / switch = 20 steps: the robot boxes object 1 at
    // step 4, then object 0 (3 cells out, 3 back) at step 10, which completes.
    let idle = r.value(d, x0, Intention::None);
    let expected_idle = 10.0 * g.powi(3) + 60.0 * g.powi(9);
    assert!((idle - expected_idle).abs() < 1e-12, "{idle}");
    // A belief's value is the expectation over its intentions.
    let mixed = r.belief_value(d, x0, &[0, 2], &[0.25, 0.75]);
    assert!((mixed - (0.25 * v + 0.75 * idle)).abs() < 1e-12);
    // Once everything is boxed, nothing is left to earn.
    let done = x0
        .with_status(0, Status::Boxed)
        .with_status(1, Status::Boxed);
    assert_eq!(r.value(d, done, Intention::None), 0.0);
}

#[test]
fn a_load_is_delivered_first_and_a_shorter_trip_is_worth_more() {
    let dm = corridor7();
    let d = dm.domain();
    let r = Relaxation::new(d);
    let x0 = d.initial();
    // The robot on the object's cell holding it, two cells from the box: delivered at 2.
    let holding = Observed::new(6, 1, &[Status::Floor, Status::Robot]);
    let v = r.value(d, holding, Intention::Object(0));
    assert!(v > r.value(d, x0, Intention::Object(0)));
    // A robot further from its object is worth less.
    let far = Observed::new(4, 1, &[Status::Floor, Status::Floor]);
    assert!(r.value(d, far, Intention::Object(0)) < r.value(d, x0, Intention::Object(0)));
}

#[test]
fn the_planners_outcomes_are_the_generative_models_successors() {
    let s = Scenario::embedded("paper").unwrap();
    let g = Generative::from_scenario(s).unwrap();
    let p = DomainPlanner::new(g.clone());
    let (x0, b0) = g.initial();
    let k = g.objects();
    let b = p.initial_belief();
    assert_eq!(b.observed(), x0.key() as usize);
    assert_eq!(b.probs(), &b0[..=k]);
    let (idx, probs): (Vec<u32>, Vec<f64>) = b
        .probs()
        .iter()
        .enumerate()
        .filter(|(_, q)| **q > 0.0)
        .map(|(i, &q)| (i as u32, q))
        .unzip();
    let sparse = SparseBelief {
        observed: b.observed(),
        idx: &idx,
        p: &probs,
    };
    let mut out = Outcomes::new();
    let mut next = Successors::new();
    for a in Action::ALL {
        p.outcomes(sparse, a.index(), &mut out);
        g.successors(x0, &b0, a, &mut next);
        assert_eq!(out.len(), next.len());
        assert_eq!(out.expected_reward(), next.expected_reward());
        for (o, s) in next.iter().enumerate() {
            let post = out.belief(o);
            assert_eq!(post.observed, s.next.key() as usize);
            assert_eq!(out.prob(o), s.prob);
            for label in 0..MAX_LABELS {
                assert_eq!(post.prob(label as u32), s.belief[label]);
            }
        }
    }
    assert_eq!(p.num_actions(), 5);
    assert_eq!(p.hidden_len(b.observed()), k + 1);
    assert!(!p.is_terminal(sparse));
    // The reward range bounds any step: every penalty at once, or two deliveries and the
    // completion.
    assert_eq!(p.reward_range(), (-121.0, 70.0));
}

#[test]
fn particles_step_through_the_generative_model_with_the_same_draws() {
    let g = Generative::from_scenario(Scenario::embedded("paper").unwrap()).unwrap();
    let p = DomainPlanner::new(g.clone());
    let k = g.objects();
    let x0 = g.initial().0;
    let s = Particle {
        observed: x0.key() as usize,
        hidden: 1,
    };
    let step = p.step_particle(s, Action::West.index(), &mut ChaCha8Rng::seed_from_u64(3));
    let direct = g.sample(
        tandem_model::State {
            x: x0,
            y: Intention::Object(1),
        },
        Action::West,
        &mut ChaCha8Rng::seed_from_u64(3),
    );
    assert_eq!(step.next.observed, direct.next.x.key() as usize);
    assert_eq!(step.next.hidden as usize, direct.next.y.label(k));
    assert_eq!(step.reward, direct.reward);
    assert_eq!(step.observation, 0);
}

#[test]
fn the_fingerprint_is_the_scenarios_dynamics_not_its_name() {
    let fp = |name: &str| {
        let mut s = Scenario::embedded(name).unwrap();
        if name == "grid-5" {
            s.name = "paper".into();
        }
        planner_of(s).fingerprint()
    };
    let paper = fp("paper");
    assert_eq!(
        paper,
        planner_of(Scenario::embedded("grid-5").unwrap()).fingerprint()
    );
    assert_ne!(paper, fp("grid-6"));
    let mut tweaked = Scenario::embedded("paper").unwrap();
    tweaked.rewards.collision = -49.0;
    assert_ne!(paper, planner_of(tweaked).fingerprint());
}

fn planner_of(s: Scenario) -> DomainPlanner {
    DomainPlanner::new(Generative::from_scenario(s).unwrap())
}

#[test]
fn the_greedy_robot_heads_for_the_nearest_object_the_human_does_not_want_then_the_box() {
    let dm = corridor7();
    let d = dm.domain();
    let x0 = d.initial();
    // Object 1 (east, one step) is nearer than object 0: east, whatever the human wants but
    // object 1.
    assert_eq!(greedy_action(d, x0, None), Action::East);
    assert_eq!(greedy_action(d, x0, Some(0)), Action::East);
    // If the human is likely after object 1, the robot heads for object 0 instead.
    assert_eq!(greedy_action(d, x0, Some(1)), Action::West);
    // Loaded, it heads for the box.
    let holding = Observed::new(6, 1, &[Status::Floor, Status::Robot]);
    assert_eq!(greedy_action(d, holding, Some(0)), Action::West);
    // If only the human's object is left, it waits rather than take it.
    let one_left = Observed::new(5, 1, &[Status::Floor, Status::Boxed]);
    assert_eq!(greedy_action(d, one_left, Some(0)), Action::Wait);
    // It never steps into the human: with the human on its way west it waits.
    let blocked = Observed::new(5, 4, &[Status::Floor, Status::Boxed]);
    assert_eq!(greedy_action(d, blocked, None), Action::Wait);
}

#[test]
fn the_greedy_robot_waits_rather_than_bump_and_acts_on_the_planners_beliefs() {
    // A 1×4 corridor: the human at 0, the box at 1, the one object at 2, the robot at the
    // east end.
    let dm = layout(4, 1, &[], [1, 0], &[[2, 0]], [3, 0], [0, 0]);
    let d = dm.domain();
    let x0 = d.initial();
    // North, south and east all bump; west is the object the human wants: wait.
    assert_eq!(greedy_action(d, x0, Some(0)), Action::Wait);
    assert_eq!(greedy_action(d, x0, None), Action::West);
    let g = Generative::new(d.clone());
    let robot = GreedyRobot::new(std::sync::Arc::new(g.clone()));
    let (x, b) = g.initial();
    let belief = belief_of(x, &b, g.hidden_len());
    // b0 here: object 0 with weight e^-2, none with 0.1: the object is the most likely.
    assert!(b[0] > b[1]);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    assert_eq!(robot.action(&belief, &mut rng), Action::Wait.index());
    // As the planner's default action, with the same rule.
    let p = DomainPlanner::new(g);
    let sparse = SparseBelief {
        observed: belief.observed(),
        idx: &[0, 1],
        p: &belief.probs()[..2],
    };
    assert_eq!(p.default_action(sparse), Action::Wait.index());
}
