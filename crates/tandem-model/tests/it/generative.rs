//! The generative model against the enumerated MOMDP: a hand-checked step of the
//! corridor, then every row of small scenarios (successors, rewards, belief updates and
//! samples), scripted episodes whose beliefs must agree to 1e-12, random scenarios, and
//! states that do not belong to the model.

use proptest::prelude::*;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_model::{
    Action, Cell, DomainModel, Generative, Intention, IntentionDist, MAX_LABELS, Observed,
    Scenario, State, Status, Successors,
};
use tandem_pomdp::Belief;

use crate::model::{corridor, layout, walled};

/// The 2×2 of `model.rs`: box (0, 0), object (1, 1), robot (1, 0), human (0, 1).
fn two_by_two() -> DomainModel {
    layout(2, 2, &[], [0, 0], &[[1, 1]], [1, 0], [0, 1])
}

/// 16 objects in a 1×19 corridor, on cells 0 to 15; the human at 16, the box at 17, the
/// robot at 18. The robot can never pass the human, who clears the objects one by one
/// from the east: 38,267 states, few enough to enumerate, with all 17 intention labels.
pub(crate) fn sixteen_in_a_row() -> DomainModel {
    let objects: Vec<[u16; 2]> = (0..16).map(|x| [x, 0]).collect();
    layout(19, 1, &[], [17, 0], &objects, [18, 0], [16, 0])
}

fn generative(dm: &DomainModel) -> Generative {
    Generative::new(dm.domain().clone())
}

/// The point belief on label `label`.
fn point(label: usize) -> IntentionDist {
    let mut b = [0.0; MAX_LABELS];
    b[label] = 1.0;
    b
}

/// The MOMDP's belief at x as a distribution over labels.
fn labels_of(dm: &DomainModel, belief: &Belief) -> IntentionDist {
    let k = dm.domain().objects();
    let mut b = [0.0; MAX_LABELS];
    for (g, &p) in dm.space().intentions(belief.observed()).zip(belief.probs()) {
        b[g.label(k)] = p;
    }
    b
}

/// The MOMDP's belief at x from a distribution over labels (which must lie on x's
/// reachable intentions).
fn belief_at(dm: &DomainModel, x: usize, b: &IntentionDist) -> Belief {
    let k = dm.domain().objects();
    let probs: Vec<f64> = dm.space().intentions(x).map(|g| b[g.label(k)]).collect();
    let covered: f64 = probs.iter().sum();
    assert!((covered - 1.0).abs() < 1e-12, "mass outside x's intentions");
    Belief::from_raw(x, probs)
}

fn assert_close(a: &IntentionDist, b: &IntentionDist, what: &str) {
    for l in 0..MAX_LABELS {
        assert!(
            (a[l] - b[l]).abs() < 1e-12,
            "{what}: label {l}: {} vs {}\n{a:?}\n{b:?}",
            a[l],
            b[l]
        );
    }
}

#[test]
fn the_corridors_first_step_by_hand() {
    // From x0 with b0, the robot waiting: the human heading for o0 goes west with
    // probability 1 / (1 + 3e^-2 + e^-4) and picks it up; with `none` it goes west with
    // 0.2. Any other move keeps x0 (east is blocked by the robot).
    let dm = corridor();
    let g = generative(&dm);
    let (x0, b0) = g.initial();
    let q = (-1.0f64).exp() / ((-1.0f64).exp() + 0.1);
    assert!((b0[0] - q).abs() < 1e-15 && (b0[1] - (1.0 - q)).abs() < 1e-15);
    let west = 1.0 / (1.0 + 3.0 * (-2.0f64).exp() + (-4.0f64).exp());
    let mut out = Successors::new();
    g.successors(x0, &b0, Action::Wait, &mut out);
    assert_eq!(out.len(), 2);
    let (stay, took) = (out.as_slice()[0], out.as_slice()[1]);
    // North comes first and stays; West reaches the object.
    assert_eq!(stay.next, x0);
    assert_eq!(took.next.status(0), Status::Human);
    let p_took = q * west + (1.0 - q) * 0.2;
    assert!((took.prob - p_took).abs() < 1e-15);
    assert!((stay.prob - (1.0 - p_took)).abs() < 1e-15);
    assert_eq!(took.belief, point(0));
    // Staying, o0 keeps its evidence q (1 - west) with 0.95 and so does `none`, (1 - q) 0.8;
    // 0.05 of both goes to the redraw (q, 1 - q) at the human's cell.
    let (e0, e1) = (q * (1.0 - west), (1.0 - q) * 0.8);
    let b0_next = 0.95 * e0 + 0.05 * (e0 + e1) * q;
    let b1_next = 0.95 * e1 + 0.05 * (e0 + e1) * (1.0 - q);
    assert!((stay.belief[0] - b0_next / (e0 + e1)).abs() < 1e-15);
    assert!((stay.belief[1] - b1_next / (e0 + e1)).abs() < 1e-15);
    // The human blocked trying east costs -20 whatever it intends.
    let east = (-4.0f64).exp() / (1.0 + 3.0 * (-2.0f64).exp() + (-4.0f64).exp());
    let blocked = -20.0 * (q * east + (1.0 - q) * 0.2);
    assert!((out.expected_reward() - blocked).abs() < 1e-12);
    assert!((stay.reward * stay.prob - blocked).abs() < 1e-12);
    assert_eq!(took.reward, 0.0);
    // The update to either x' is the successor's belief and probability.
    let mut b = [0.0; MAX_LABELS];
    assert!((g.update(x0, &b0, Action::Wait, took.next, &mut b) - took.prob).abs() < 1e-15);
    assert_eq!(b, took.belief);
}

/// Compares the generative model with the enumerated MOMDP on every row: successors with
/// point beliefs rebuild T((x, y), a, ·) and R((x, y), a); updates from the point beliefs
/// and from the uniform belief over x's intentions equal `Momdp::update`; samples land on
/// the row's support with the reward of their events.
fn check_every_row(dm: &DomainModel) {
    let g = generative(dm);
    let m = dm.momdp();
    let (d, sp) = (dm.domain(), dm.space());
    let k = d.objects();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut out = Successors::new();
    let mut post = [0.0; MAX_LABELS];
    for s in 0..sp.num_states() {
        let (x, y) = sp.decode(s);
        let xv = sp.observed(x);
        let label = y.label(k);
        for a in 0..5 {
            let a_r = Action::from_index(a);
            g.successors(xv, &point(label), a_r, &mut out);
            // The row, rebuilt: P(x') · b'(y') for every successor and label.
            let mut rebuilt: Vec<(usize, f64)> = Vec::new();
            for succ in &out {
                let xi = sp
                    .index_of(succ.next)
                    .expect("a successor the MOMDP reached");
                for (l, &p) in succ.belief.iter().enumerate() {
                    if p > 0.0 {
                        let s2 = sp.state_of_label(xi, l).expect("a reachable intention");
                        rebuilt.push((s2, succ.prob * p));
                    }
                }
            }
            rebuilt.sort_by_key(|e| e.0);
            let (next, p) = m.successors(s, a);
            assert_eq!(
                rebuilt.len(),
                next.len(),
                "state {s} action {a}: successors"
            );
            for (i, &(s2, q)) in rebuilt.iter().enumerate() {
                assert_eq!(s2, next[i] as usize, "state {s} action {a}");
                assert!((q - p[i]).abs() < 1e-12, "state {s} action {a} to {s2}");
            }
            let r = m.reward(s, a);
            assert!(
                (out.expected_reward() - r).abs() < 1e-12 * r.abs().max(1.0),
                "state {s} action {a}: reward {} vs {r}",
                out.expected_reward()
            );
            // Updates from the point belief, to every x' of the row.
            let point_belief = Belief::point(&m, s);
            for succ in &out {
                let xi = sp.index_of(succ.next).unwrap();
                let (expected, pe) = m.update(&point_belief, a, xi, 0).unwrap();
                let pg = g.update(xv, &point(label), a_r, succ.next, &mut post);
                assert!((pg - pe).abs() < 1e-12, "state {s} action {a}: P(x')");
                assert_close(&post, &labels_of(dm, &expected), "point update");
            }
            // A sample lands on the row with the reward of its events.
            let step = g.sample(State { x: xv, y }, a_r, &mut rng);
            let xi = sp
                .index_of(step.next.x)
                .expect("a sampled x' the MOMDP reached");
            let s2 = sp.state(xi, step.next.y).expect("a reachable intention");
            assert!(next.contains(&(s2 as u32)), "state {s} action {a}: sample");
            assert_eq!(step.reward, d.reward(step.events));
            if !d.is_terminal(xv) {
                assert_eq!(
                    d.resolve(xv, y, a_r, step.human),
                    (step.next.x, step.events)
                );
            }
        }
    }
    // Updates from the uniform belief over each x's intentions.
    for x in 0..sp.num_observed() {
        let xv = sp.observed(x);
        let n = sp.intentions(x).count() as f64;
        let mut b = [0.0; MAX_LABELS];
        for y in sp.intentions(x) {
            b[y.label(k)] = 1.0 / n;
        }
        let belief = belief_at(dm, x, &b);
        for a in 0..5 {
            let a_r = Action::from_index(a);
            g.successors(xv, &b, a_r, &mut out);
            let total: f64 = out.iter().map(|s| s.prob).sum();
            assert!((total - 1.0).abs() < 1e-12);
            let expected_r: f64 = sp
                .intentions(x)
                .map(|y| m.reward(sp.state(x, y).unwrap(), a) / n)
                .sum();
            assert!((out.expected_reward() - expected_r).abs() < 1e-9);
            for succ in &out {
                let xi = sp.index_of(succ.next).unwrap();
                let (expected, pe) = m.update(&belief, a, xi, 0).unwrap();
                let pg = g.update(xv, &b, a_r, succ.next, &mut post);
                assert!((pg - pe).abs() < 1e-12 && (succ.prob - pe).abs() < 1e-12);
                assert_close(&post, &labels_of(dm, &expected), "uniform update");
                assert_close(&succ.belief, &post, "successor's belief");
            }
        }
    }
}

#[test]
fn every_row_of_the_corridor_agrees() {
    check_every_row(&corridor());
}

#[test]
fn every_row_of_the_two_by_two_agrees() {
    check_every_row(&two_by_two());
}

#[test]
fn every_row_of_grid_3_agrees() {
    check_every_row(&DomainModel::new(Scenario::grid(3)).unwrap());
}

#[test]
fn every_row_of_the_walled_three_by_three_agrees() {
    check_every_row(&walled());
}

#[test]
fn every_row_with_sixteen_objects_agrees() {
    let dm = sixteen_in_a_row();
    // Every label occurs, `none` (label 16) included.
    let labels: u32 = (0..dm.space().num_observed())
        .map(|x| dm.space().mask(x))
        .fold(0, |a, m| a | m);
    assert_eq!(labels, (1 << 17) - 1);
    check_every_row(&dm);
}

/// Runs an episode with the robot's actions from `script` (cycled) and the human drawn from
/// the model, tracking the belief both ways; they must agree to 1e-12 at every step.
/// Returns the steps taken and the final belief.
fn scripted_episode(
    dm: &DomainModel,
    script: &[Action],
    seed: u64,
    steps: usize,
) -> (usize, IntentionDist) {
    let g = generative(dm);
    let m = dm.momdp();
    let sp = dm.space();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut state = g.sample_initial(&mut rng);
    let (_, mut b) = g.initial();
    let mut belief = m.initial_belief().unwrap();
    let mut probs = Vec::new();
    let mut next_b = [0.0; MAX_LABELS];
    for t in 0..steps {
        if g.is_terminal(state.x) {
            return (t, b);
        }
        let a_r = script[t % script.len()];
        let step = g.sample(state, a_r, &mut rng);
        let p = g.update(state.x, &b, a_r, step.next.x, &mut next_b);
        let xi = sp.index_of(step.next.x).unwrap();
        let pm = m
            .update_into(&belief, a_r.index(), xi, 0, &mut probs)
            .unwrap();
        belief = Belief::from_raw(xi, std::mem::take(&mut probs));
        assert!((p - pm).abs() < 1e-12, "step {t}: P(x') {p} vs {pm}");
        assert_close(&next_b, &labels_of(dm, &belief), &format!("step {t}"));
        // The true intention is always one the belief allows.
        assert!(next_b[step.next.y.label(dm.domain().objects())] > 0.0);
        b = next_b;
        state = step.next;
    }
    (steps, b)
}

#[test]
fn a_scripted_episode_on_paper_tracks_the_momdps_belief() {
    use Action::{North, Wait, West};
    let dm = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    // The robot heads north-west, towards object 0, while the model human goes its own
    // way; four seeds, 60 steps each.
    let script = [
        North, West, North, Wait, West, North, North, West, West, Wait,
    ];
    for seed in 0..4 {
        let (steps, b) = scripted_episode(&dm, &script, seed, 60);
        let total: f64 = b.iter().sum();
        assert!(steps > 0 && (total - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_scripted_episode_with_sixteen_objects_tracks_the_momdps_belief() {
    let dm = sixteen_in_a_row();
    // The robot mostly waits at the east end and now and then steps onto the box and
    // back, in the human's way, while the human clears the row: the belief over 17 labels
    // narrows as the objects go, down to `none` alone.
    let script: Vec<Action> = [Action::Wait; 8]
        .into_iter()
        .chain([Action::West, Action::East])
        .collect();
    let (steps, b) = scripted_episode(&dm, &script, 11, 5000);
    assert!((100..5000).contains(&steps), "{steps} steps");
    assert_eq!(b, point(16), "done: only `none` is left");
}

#[test]
fn terminal_states_absorb() {
    let dm = corridor();
    let g = generative(&dm);
    let done = dm.space().observed(3);
    assert!(g.is_terminal(done));
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let step = g.sample(
        State {
            x: done,
            y: Intention::None,
        },
        Action::East,
        &mut rng,
    );
    assert_eq!(
        (step.next.x, step.next.y, step.reward),
        (done, Intention::None, 0.0)
    );
    assert!(step.events.is_empty());
    let mut out = Successors::new();
    g.successors(done, &point(1), Action::West, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(
        (out.as_slice()[0].next, out.as_slice()[0].prob),
        (done, 1.0)
    );
    let mut b = [0.0; MAX_LABELS];
    assert_eq!(g.update(done, &point(1), Action::North, done, &mut b), 1.0);
    assert_eq!(b, point(1));
    assert_eq!(
        g.update(
            done,
            &point(1),
            Action::North,
            dm.space().observed(0),
            &mut b
        ),
        0.0
    );
    assert_eq!(b, [0.0; MAX_LABELS]);
}

#[test]
fn an_impossible_successor_has_probability_zero() {
    let dm = corridor();
    let g = generative(&dm);
    let (x0, b0) = g.initial();
    // The robot cannot reach the west end in one step.
    let far = Observed::new(0, 1, &[Status::Floor]);
    let mut b = [1.0; MAX_LABELS];
    assert_eq!(g.update(x0, &b0, Action::West, far, &mut b), 0.0);
    assert_eq!(b, [0.0; MAX_LABELS]);
}

#[test]
fn samples_follow_the_models_probabilities() {
    // From x0 of the corridor with intention o0, the robot waiting: the human picks up the
    // object (going west) with probability 1 / (1 + 3e^-2 + e^-4) ≈ 0.67; otherwise the
    // intention stays o0 with 0.95 + 0.05 q, q = e^-1 / (e^-1 + 0.1).
    let dm = corridor();
    let g = generative(&dm);
    let (x0, _) = g.initial();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 100_000;
    let (mut took, mut kept, mut stayed) = (0, 0, 0);
    for _ in 0..n {
        let step = g.sample(
            State {
                x: x0,
                y: Intention::Object(0),
            },
            Action::Wait,
            &mut rng,
        );
        if step.next.x.status(0) == Status::Human {
            took += 1;
            assert_eq!(step.next.y, Intention::Object(0));
        } else {
            stayed += 1;
            kept += (step.next.y == Intention::Object(0)) as usize;
        }
    }
    let west = 1.0 / (1.0 + 3.0 * (-2.0f64).exp() + (-4.0f64).exp());
    let q = (-1.0f64).exp() / ((-1.0f64).exp() + 0.1);
    let within = |count: usize, total: usize, p: f64| {
        let sd = (p * (1.0 - p) / total as f64).sqrt();
        ((count as f64 / total as f64) - p).abs() < 5.0 * sd
    };
    assert!(within(took, n, west), "{took} of {n}");
    assert!(within(kept, stayed, 0.95 + 0.05 * q), "{kept} of {stayed}");
}

/// A distribution over labels from its first entries.
fn dist(values: &[f64]) -> IntentionDist {
    let mut b = [0.0; MAX_LABELS];
    b[..values.len()].copy_from_slice(values);
    b
}

#[test]
fn states_from_elsewhere_are_checked() {
    // The corridor: cells 0, 1, 2, one object (labels o0 = 0, none = 1).
    let dm = corridor();
    let g = generative(&dm);
    let (x0, b0) = g.initial();
    assert_eq!(g.check(x0, &b0), Ok(()));
    let two = generative(&walled());
    let cases = [
        (
            "robot off the grid",
            &g,
            Observed::new(5, 1, &[Status::Floor]),
            b0,
        ),
        (
            "agents on one cell",
            &g,
            Observed::new(1, 1, &[Status::Floor]),
            b0,
        ),
        (
            "a second object in a one-object scenario",
            &g,
            Observed::new(2, 1, &[Status::Floor, Status::Robot]),
            b0,
        ),
        (
            "the robot holding two objects",
            &two,
            Observed::new(2, 0, &[Status::Robot, Status::Robot]),
            dist(&[0.0, 0.0, 1.0]),
        ),
        (
            "`none` while the human holds o0",
            &g,
            Observed::new(2, 0, &[Status::Human]),
            b0,
        ),
        ("a label past k + 1", &g, x0, point(2)),
        ("a negative probability", &g, x0, dist(&[-0.5, 1.5])),
        ("a belief summing to 0.9", &g, x0, dist(&[0.5, 0.4])),
    ];
    let rows: String = cases
        .iter()
        .map(|(what, g, x, b)| {
            let msg = match g.check(*x, b) {
                Ok(()) => "accepted".to_string(),
                Err(e) => e.to_string(),
            };
            format!("{what}:\n    {msg}\n")
        })
        .collect();
    insta::assert_snapshot!(rows);
}

prop_compose! {
    /// A small random scenario with one to four objects, walls and random constants; some
    /// are invalid (`None`).
    pub(crate) fn small_scenario()(w in 2u16..5, h in 1u16..4)
        (cells in prop::collection::vec((0..w, 0..h), 5..12),
         walls in prop::collection::vec((0..w, 0..h), 0..3),
         objects in 1usize..5,
         switch in prop_oneof![Just(0.0), Just(1.0), 0.0f64..0.3],
         idle in prop_oneof![Just(0.0), 0.0f64..0.5],
         rationality in 0.0f64..5.0,
         redraw_beta in 0.0f64..3.0,
         w in Just(w), h in Just(h))
        -> Option<Scenario>
    {
        let mut distinct: Vec<Cell> = Vec::new();
        for (x, y) in cells {
            let c = Cell::new(x, y);
            if !distinct.contains(&c) {
                distinct.push(c);
            }
        }
        if distinct.len() < objects + 3 {
            return None;
        }
        let mut s = Scenario::grid(3);
        s.name = "random".into();
        s.width = w;
        s.height = h;
        s.box_cell = distinct[0];
        s.robot_start = distinct[1];
        s.human_start = distinct[2];
        s.objects = distinct[3..3 + objects].to_vec();
        s.walls = walls
            .into_iter()
            .map(|(x, y)| Cell::new(x, y))
            .filter(|c| !distinct[..3 + objects].contains(c))
            .collect();
        s.human_model.switch = switch;
        s.human_model.idle = idle;
        s.human_model.rationality = rationality;
        s.human_model.redraw_beta = redraw_beta;
        s.validate().ok().map(|_| s)
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// On random small scenarios, the generative model and the enumerated MOMDP agree on
    /// every row and every belief update.
    #[test]
    fn generative_and_enumerated_agree_on_random_scenarios(s in small_scenario()) {
        prop_assume!(s.is_some(), "an invalid scenario");
        check_every_row(&DomainModel::new(s.unwrap()).unwrap());
    }
}
