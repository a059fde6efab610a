//! The human agents: closest-first's paths on hand layouts, its re-targeting, fickle
//! switching, the model human's agreement with the model, and names.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_humans::{ClosestFirst, Human, HumanKind, HumanNameError, ModelHuman, RandomHuman};
use tandem_model::{Action, Cell, Domain, Intention, Observed, Scenario, Status};

fn domain(
    width: u16,
    height: u16,
    walls: &[[u16; 2]],
    objects: &[[u16; 2]],
    box_cell: [u16; 2],
    robot: [u16; 2],
    human: [u16; 2],
) -> Domain {
    let mut s = Scenario::embedded("paper").unwrap();
    s.width = width;
    s.height = height;
    s.walls = walls.iter().map(|&c| Cell::from(c)).collect();
    s.objects = objects.iter().map(|&c| Cell::from(c)).collect();
    s.box_cell = box_cell.into();
    s.robot_start = robot.into();
    s.human_start = human.into();
    Domain::new(s).unwrap()
}

/// Runs the human alone (the robot waits) and returns the human's cells, one per step,
/// until the mission is complete or `steps` pass.
fn walk(d: &Domain, human: &mut dyn Human, steps: usize) -> Vec<[u16; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut x = d.initial();
    human.reset(d, x, &mut rng);
    let mut cells = Vec::new();
    for _ in 0..steps {
        let g = human.intention();
        let a = human.act(d, x, &mut rng);
        x = d.resolve(x, g, Action::Wait, a).0;
        human.observe(d, x, &mut rng);
        let (cx, cy) = d.cell_xy(x.human());
        cells.push([cx, cy]);
        if d.is_terminal(x) {
            break;
        }
    }
    cells
}

#[test]
fn closest_first_goes_round_a_wall_to_the_nearest_object_then_to_the_box() {
    // 4×3, a wall at (1, 0) and (1, 1); the human at (0, 0), objects at (2, 0) (distance 6
    // round the wall) and (0, 2) (distance 2), the box at (3, 2), the robot parked at (3, 0).
    let d = domain(
        4,
        3,
        &[[1, 0], [1, 1]],
        &[[2, 0], [0, 2]],
        [3, 2],
        [3, 0],
        [0, 0],
    );
    let cells = walk(&d, &mut ClosestFirst::new(0.0), 40);
    // South twice to object 1 (ties in action order: South before East).
    assert_eq!(cells[..2], [[0, 1], [0, 2]]);
    // Then east along the bottom to the box.
    assert_eq!(cells[2..5], [[1, 2], [2, 2], [3, 2]]);
    // Then to object 0: North to (3, 1), the first move that shortens the path. North again
    // leads into the robot's cell (3, 0): closest-first ignores the robot, so it is
    // blocked and stays.
    assert_eq!(cells[5], [3, 1]);
    assert_eq!(
        cells[6],
        [3, 1],
        "blocked by the robot standing on its path"
    );
}

#[test]
fn closest_first_breaks_distance_ties_by_object_index() {
    // Objects at (0, 0) and (2, 0), both at distance 1 from the human at (1, 0).
    let d = domain(3, 2, &[], &[[2, 0], [0, 0]], [1, 1], [2, 1], [1, 0]);
    let mut h = ClosestFirst::new(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    h.reset(&d, d.initial(), &mut rng);
    assert_eq!(h.intention(), Intention::Object(0));
    assert_eq!(h.act(&d, d.initial(), &mut rng), Action::East);
}

#[test]
fn closest_first_retargets_when_the_robot_takes_its_object() {
    let d = domain(5, 1, &[], &[[0, 0], [4, 0]], [2, 0], [3, 0], [1, 0]);
    let mut h = ClosestFirst::new(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let x = d.initial();
    h.reset(&d, x, &mut rng);
    assert_eq!(h.intention(), Intention::Object(0));
    // The robot takes object 0 (without moving, as far as this test cares).
    let taken = x.with_status(0, Status::Robot);
    h.observe(&d, taken, &mut rng);
    assert_eq!(h.intention(), Intention::Object(1));
    assert_eq!(h.act(&d, taken, &mut rng), Action::East);
    // Holding an object, its intention is that object and its goal the box.
    let holding = Observed::new(
        d.cell_index(3, 0),
        d.cell_index(0, 0),
        &[Status::Human, Status::Floor],
    );
    h.observe(&d, holding, &mut rng);
    assert_eq!(h.intention(), Intention::Object(0));
    assert_eq!(h.act(&d, holding, &mut rng), Action::East);
}

#[test]
fn closest_first_completes_alone_and_fickle_switches_targets() {
    let paper = Domain::new(Scenario::embedded("paper").unwrap()).unwrap();
    let cells = walk(&paper, &mut ClosestFirst::new(0.0), 200);
    assert!(
        cells.len() < 200,
        "closest-first alone finishes the mission"
    );
    // Always switching: the target changes at every step while the human is free, as it
    // walks (the robot waiting), until it picks an object up.
    let mut f = ClosestFirst::new(1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut x = paper.initial();
    f.reset(&paper, x, &mut rng);
    let k = paper.objects();
    let mut free_steps = 0;
    for _ in 0..50 {
        if x.human_load(k).is_some() {
            break;
        }
        let before = f.intention();
        let a = f.act(&paper, x, &mut rng);
        assert_ne!(f.intention(), before, "step {free_steps}");
        assert!(matches!(f.intention(), Intention::Object(_)));
        x = paper.resolve(x, f.intention(), Action::Wait, a).0;
        f.observe(&paper, x, &mut rng);
        free_steps += 1;
    }
    assert!(free_steps >= 5, "only {free_steps} free steps");
    // Never switching: the same walk keeps its first target until it holds it.
    let mut c = ClosestFirst::new(0.0);
    let mut x = paper.initial();
    c.reset(&paper, x, &mut rng);
    let first = c.intention();
    while x.human_load(k).is_none() {
        let a = c.act(&paper, x, &mut rng);
        assert_eq!(c.intention(), first);
        x = paper.resolve(x, c.intention(), Action::Wait, a).0;
        c.observe(&paper, x, &mut rng);
    }
}

#[test]
fn the_random_human_is_uniform_and_has_no_intention() {
    let paper = Domain::new(Scenario::embedded("paper").unwrap()).unwrap();
    let mut h = RandomHuman;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut counts = [0usize; 5];
    for _ in 0..50_000 {
        counts[h.act(&paper, paper.initial(), &mut rng).index()] += 1;
    }
    for c in counts {
        // 10,000 expected; 5 standard deviations is about 450.
        assert!((c as i64 - 10_000).abs() < 450, "{counts:?}");
    }
    assert_eq!(h.intention(), Intention::None);
}

#[test]
fn the_model_human_draws_its_actions_from_the_model() {
    let paper = Domain::new(Scenario::embedded("paper").unwrap()).unwrap();
    let mut h = ModelHuman::default();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let x = paper.initial();
    h.reset(&paper, x, &mut rng);
    let g = h.intention();
    let p = paper.human_action_probs(x, g);
    let n = 100_000;
    let mut counts = [0usize; 5];
    for _ in 0..n {
        counts[h.act(&paper, x, &mut rng).index()] += 1;
    }
    for a in 0..5 {
        let sd = (n as f64 * p[a] * (1.0 - p[a])).sqrt();
        assert!(
            (counts[a] as f64 - n as f64 * p[a]).abs() < 5.0 * sd + 1.0,
            "action {a}"
        );
    }
}

#[test]
fn human_names_parse_and_unknown_ones_suggest_the_nearest() {
    for (name, kind) in HumanKind::NAMES.iter().zip(HumanKind::ALL) {
        assert_eq!(name.parse::<HumanKind>().unwrap(), kind);
        assert_eq!(kind.to_string(), *name);
    }
    assert_eq!(
        "fickle:0.3".parse::<HumanKind>().unwrap(),
        HumanKind::Fickle { switch: 0.3 }
    );
    let e = "closest_first"
        .parse::<HumanKind>()
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "unknown human `closest_first` (did you mean `closest-first`?); the humans are random, \
         closest-first, model and fickle (or fickle:P)"
    );
    let e = "robot".parse::<HumanKind>().unwrap_err();
    assert!(
        matches!(&e, HumanNameError::Unknown(u) if u.suggestion.is_none()),
        "{e:?}"
    );
    // A fickle human with a P that is no probability is told so, not "unknown".
    for p in ["2", "-0.5", "nan", "x"] {
        let given = format!("fickle:{p}");
        let e = given.parse::<HumanKind>().unwrap_err();
        assert_eq!(
            e,
            HumanNameError::SwitchProbability {
                given: given.clone(),
                p: p.to_string()
            }
        );
        assert_eq!(
            e.to_string(),
            format!(
                "`{given}`: the switch probability P of fickle:P must be a number in [0, 1], not `{p}`"
            )
        );
    }
    assert_eq!(
        "fickle:1".parse::<HumanKind>().unwrap(),
        HumanKind::Fickle { switch: 1.0 }
    );
}
