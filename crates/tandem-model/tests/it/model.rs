//! The explicit models of tiny scenarios, counted and written out by hand; the MOMDP
//! against a direct construction from the step function; the MMDP; the `.pomdp` export;
//! the `.pomdpx` export against SARSOP's loader rules and read back.

use tandem_model::{Action, Cell, DomainModel, HumanType, Intention, Scenario, Status, TypeKind};
use tandem_pomdp::format::pomdpx::SarsopLoad;
use tandem_pomdp::{Momdp, parse_pomdp, parse_pomdpx, to_pomdpx_string};

/// `paper`'s constants on another layout.
pub(crate) fn layout(
    width: u16,
    height: u16,
    walls: &[[u16; 2]],
    box_cell: [u16; 2],
    objects: &[[u16; 2]],
    robot: [u16; 2],
    human: [u16; 2],
) -> DomainModel {
    let mut s = Scenario::embedded("paper").unwrap();
    s.name = "test".into();
    s.width = width;
    s.height = height;
    s.walls = walls.iter().map(|&c| Cell::from(c)).collect();
    s.box_cell = box_cell.into();
    s.objects = objects.iter().map(|&c| Cell::from(c)).collect();
    s.robot_start = robot.into();
    s.human_start = human.into();
    DomainModel::new(s).unwrap()
}

/// A 1×3 corridor: object at 0, box at 1 (the human's start), robot at 2.
pub(crate) fn corridor() -> DomainModel {
    layout(3, 1, &[], [1, 0], &[[0, 0]], [2, 0], [1, 0])
}

fn names(dm: &DomainModel) -> Vec<String> {
    (0..dm.space().num_observed())
        .map(|x| dm.observed_name(x))
        .collect()
}

#[test]
fn the_corridor_has_four_observed_parts_and_five_states() {
    // The human can only go west and take the object, then deliver it; the robot can never
    // pass the human, so it never holds the object and only the human completes.
    let dm = corridor();
    assert_eq!(
        names(&dm),
        ["r2_0-h1_0-f", "r2_0-h0_0-h", "r1_0-h0_0-h", "r2_0-h1_0-b"]
    );
    let sp = dm.space();
    assert_eq!(
        sp.intentions(0).collect::<Vec<_>>(),
        [Intention::Object(0), Intention::None]
    );
    assert_eq!((sp.num_observed(), sp.num_states()), (4, 5));
}

#[test]
fn the_corridors_successors_written_out_by_hand() {
    let dm = corridor();
    let m = dm.momdp();
    // From (x0, intention o0): the human on cell 1 heads west to the object (β = 2):
    // distances after N, S, E, W, Wait are 1, 1, 2, 0, 1.
    let e2 = (-2.0f64).exp();
    let e4 = (-4.0f64).exp();
    let total = 1.0 + 3.0 * e2 + e4;
    let west = 1.0 / total;
    let east = e4 / total;
    // Staying (N, S, Wait, or E blocked by the robot) keeps the intention with 0.95, and
    // redraws with 0.05 at cell 1: o0 weight e^-1, none 0.1.
    let q = (-1.0f64).exp() / ((-1.0f64).exp() + 0.1);
    let stay = 1.0 - west;
    let expect_wait = [
        (0, stay * (0.95 + 0.05 * q)),
        (1, stay * 0.05 * (1.0 - q)),
        (2, west),
    ];
    let (next, p) = m.successors(0, Action::Wait.index());
    assert_eq!(next, [0, 1, 2]);
    for (i, &(s, pe)) in expect_wait.iter().enumerate() {
        assert_eq!(next[i] as usize, s);
        assert!((p[i] - pe).abs() < 1e-15, "to state {s}: {} vs {pe}", p[i]);
    }
    // Waiting, the only cost is the human being blocked when it tries east.
    assert!((m.reward(0, Action::Wait.index()) - (-20.0 * east)).abs() < 1e-12);
    // Moving west, the robot follows a human who took the object (state 3: r1 h0 holding),
    // and otherwise collides with it on the box.
    let (next, p) = m.successors(0, Action::West.index());
    assert_eq!(next, [0, 1, 3]);
    assert!((p[2] - west).abs() < 1e-15);
    assert!((m.reward(0, Action::West.index()) - (-50.0 * stay - 20.0 * east)).abs() < 1e-12);
    // North bumps into the edge whatever the human does.
    assert!((m.reward(0, Action::North.index()) - (-1.0 - 20.0 * east)).abs() < 1e-12);
    // The human holding the object at cell 0 with the robot on 2 delivers by moving east.
    let (next, p) = m.successors(2, Action::Wait.index());
    assert_eq!(next, [2, 4]);
    let east_to_box = 1.0 / (1.0 + 4.0 * e2);
    assert!((p[1] - east_to_box).abs() < 1e-15);
    assert!((m.reward(2, Action::Wait.index()) - 60.0 * east_to_box).abs() < 1e-12);
}

#[test]
fn a_two_by_two_has_27_observed_parts_and_30_states() {
    // Box (0,0), object (1,1), robot (1,0), human (0,1). With the object on the floor the
    // agents share the three other cells but cannot swap: 3 x, two intentions each. Once
    // an agent holds it: 9 x each way. Done: the deliverer on the box, the other anywhere
    // else: 6 x.
    let dm = layout(2, 2, &[], [0, 0], &[[1, 1]], [1, 0], [0, 1]);
    let sp = dm.space();
    assert_eq!((sp.num_observed(), sp.num_states()), (27, 30));
    let terminal: Vec<String> = names(&dm)
        .into_iter()
        .filter(|n| n.ends_with('b'))
        .collect();
    assert_eq!(terminal.len(), 6);
    assert!(
        terminal
            .iter()
            .all(|n| n.starts_with("r0_0") || n.contains("-h0_0-"))
    );
}

/// A 3×3 with a wall in the middle: box (1,0), objects (0,2) and (2,2).
pub(crate) fn walled() -> DomainModel {
    layout(3, 3, &[[1, 1]], [1, 0], &[[0, 2], [2, 2]], [2, 0], [0, 0])
}

#[test]
fn a_three_by_three_with_a_wall_never_puts_an_agent_on_it() {
    let dm = walled();
    let sp = dm.space();
    let wall = dm.domain().cell_index(1, 1);
    for x in 0..sp.num_observed() {
        let xv = sp.observed(x);
        assert_ne!(xv.robot(), wall);
        assert_ne!(xv.human(), wall);
    }
    insta::assert_snapshot!(format!(
        "observed parts: {}\nstates: {}\ntransitions: {}",
        sp.num_observed(),
        sp.num_states(),
        dm.momdp().num_transitions()
    ));
}

/// The successors of every state, built directly from `resolve`, `human_action_probs` and
/// `next_intention`, with a fresh call for every (state, a_r, a_h): the oracle for the
/// builder's caching.
fn direct(dm: &DomainModel, s: usize, a_r: usize) -> (Vec<(usize, f64)>, f64) {
    let (d, sp) = (dm.domain(), dm.space());
    let k = d.objects();
    let (x, g) = sp.decode(s);
    let xv = sp.observed(x);
    if d.is_terminal(xv) {
        return (vec![(s, 1.0)], 0.0);
    }
    let mut out: Vec<(usize, f64)> = Vec::new();
    let mut r = 0.0;
    for (a_h, &p) in d.human_action_probs(xv, g).iter().enumerate() {
        if p == 0.0 {
            continue;
        }
        let (next, ev) = d.resolve(xv, g, Action::from_index(a_r), Action::from_index(a_h));
        r += p * d.reward(ev);
        let xi = sp.index_of(next).unwrap();
        for (label, &q) in d.next_intention(g, next).iter().enumerate().take(k + 1) {
            if q > 0.0 {
                let s2 = sp.state_of_label(xi, label).unwrap();
                match out.iter_mut().find(|e| e.0 == s2) {
                    Some(e) => e.1 += p * q,
                    None => out.push((s2, p * q)),
                }
            }
        }
    }
    out.sort_by_key(|e| e.0);
    (out, r)
}

fn assert_matches_direct(dm: &DomainModel, m: &Momdp) {
    for s in 0..m.num_states() {
        for a in 0..5 {
            let (expected, r) = direct(dm, s, a);
            let (next, p) = m.successors(s, a);
            assert_eq!(next.len(), expected.len(), "state {s} action {a}");
            for i in 0..next.len() {
                assert_eq!(next[i] as usize, expected[i].0);
                assert!((p[i] - expected[i].1).abs() < 1e-12);
            }
            assert!(
                (m.reward(s, a) - r).abs() < 1e-9,
                "reward of state {s} action {a}"
            );
        }
    }
}

#[test]
fn the_built_momdp_equals_a_direct_construction_from_the_step_function() {
    for dm in [
        corridor(),
        walled(),
        DomainModel::new(Scenario::grid(3)).unwrap(),
    ] {
        let m = dm.momdp();
        assert_matches_direct(&dm, &m);
    }
}

#[test]
fn terminal_states_absorb_with_reward_zero_and_every_row_sums_to_one() {
    let dm = walled();
    let m = dm.momdp();
    let sp = dm.space();
    let mut terminals = 0;
    for s in 0..m.num_states() {
        let (x, g) = sp.decode(s);
        let done = sp.observed(x).all_boxed(2);
        for a in 0..5 {
            let (next, p) = m.successors(s, a);
            let total: f64 = p.iter().sum();
            assert!((total - 1.0).abs() < 1e-12);
            if done {
                assert_eq!((next, p), (&[s as u32][..], &[1.0][..]));
                assert_eq!(m.reward(s, a), 0.0);
                assert_eq!(g, Intention::None);
            }
        }
        terminals += done as usize;
    }
    assert!(terminals > 0);
}

#[test]
fn the_initial_belief_is_the_redraw_at_the_humans_start() {
    let dm = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let m = dm.momdp();
    let b0 = m.initial_belief().unwrap();
    assert_eq!(b0.observed(), 0);
    let r = dm.domain().initial_intention();
    assert_eq!(b0.probs(), &r[..4]);
}

#[test]
fn the_mmdp_is_deterministic_over_25_joint_actions_in_the_momdps_x_order() {
    let dm = corridor();
    let mmdp = dm.mmdp();
    assert_eq!(mmdp.num_actions(), 25);
    assert_eq!(mmdp.num_states(), 4);
    assert_eq!(mmdp.actions().name(3 * 5 + 2), "west-east");
    for x in 0..4 {
        assert_eq!(mmdp.observed_of(x), x);
        for j in 0..25 {
            assert_eq!(mmdp.successors(x, j).0.len(), 1);
        }
    }
    // The joint plan "robot waits, human goes west" takes the object without a conflict.
    let wait_west = Action::Wait.index() * 5 + Action::West.index();
    assert_eq!(mmdp.successors(0, wait_west).0, [1]);
    assert_eq!(mmdp.reward(0, wait_west), 0.0);
    // "Robot west, human east": the human is blocked and the robot collides.
    let west_east = Action::West.index() * 5 + Action::East.index();
    assert_eq!(mmdp.reward(0, west_east), -70.0);
    // The human delivering from (h0, r2) completes: 10 + 50.
    let wait_east = Action::Wait.index() * 5 + Action::East.index();
    assert_eq!(mmdp.successors(1, wait_east).0, [3]);
    assert_eq!(mmdp.reward(1, wait_east), 60.0);
    assert_eq!(mmdp.successors(3, wait_east), (&[3u32][..], &[1.0][..]));
}

#[test]
fn the_exported_pomdp_parses_back_to_the_same_model() {
    for dm in [corridor(), walled()] {
        let mut text = Vec::new();
        dm.export_pomdp(&mut text).unwrap();
        let parsed = parse_pomdp(std::str::from_utf8(&text).unwrap()).unwrap();
        assert_eq!(parsed, dm.named_momdp().to_flat());
        // Observations are x': a flat POMDP whose belief update sees the robot's view.
        assert_eq!(parsed.num_observations(), dm.space().num_observed());
    }
    let mut text = Vec::new();
    corridor().export_pomdp(&mut text).unwrap();
    insta::assert_snapshot!(String::from_utf8(text).unwrap());
}

/// Asserts that `back` (read from the `.pomdpx` export of `m`) has every state of `m` under
/// its name with the same rows: the same successors and rewards, and each T the product
/// T_X · T_Y of the file, which equals the original exactly where a float T_Y makes it so
/// and otherwise within an ulp (the writer's documented guarantee).
fn assert_reads_back(m: &Momdp, back: &Momdp) {
    let index = |model: &Momdp, name: &str| model.states().find(name).unwrap();
    let to_back: Vec<usize> = (0..m.num_states())
        .map(|s| index(back, &m.states().name(s)))
        .collect();
    assert_eq!(back.num_observed(), m.num_observed());
    for s in 0..m.num_states() {
        let b = to_back[s];
        assert_eq!(back.observed_of(b), m.observed_of(s));
        for a in 0..m.num_actions() {
            let (next, probs) = m.successors(s, a);
            let mut expected: Vec<(u32, f64)> = next
                .iter()
                .zip(probs)
                .map(|(&n, &p)| (to_back[n as usize] as u32, p))
                .collect();
            expected.sort_by_key(|e| e.0);
            let (bn, bp) = back.successors(b, a);
            assert_eq!(bn.len(), expected.len(), "T({}, {a})", m.states().name(s));
            for ((&n, &p), &(en, ep)) in bn.iter().zip(bp).zip(&expected) {
                assert_eq!(n, en, "T({}, {a})", m.states().name(s));
                assert!(
                    (p - ep).abs() <= 2.0 * f64::EPSILON * ep,
                    "T({}, {a}): {p} for {ep}",
                    m.states().name(s)
                );
            }
            assert_eq!(back.reward(b, a), m.reward(s, a));
        }
    }
    let mut init: Vec<(u32, f64)> = m
        .initial()
        .iter()
        .map(|&(s, p)| (to_back[s as usize] as u32, p))
        .collect();
    init.sort_by_key(|e| e.0);
    assert_eq!(back.initial().len(), init.len());
    for (&(s, p), &(es, ep)) in back.initial().iter().zip(&init) {
        assert_eq!(s, es);
        assert!(
            (p - ep).abs() <= 2.0 * f64::EPSILON * ep,
            "b0: {p} for {ep}"
        );
    }
}

#[test]
fn the_pomdpx_export_keeps_sarsops_loader_rules_and_reads_back_to_the_same_model() {
    let two_by_two = || layout(2, 2, &[], [0, 0], &[[1, 1]], [1, 0], [0, 1]);
    let mut typed = two_by_two().domain().scenario().clone();
    typed.human_types = vec![
        HumanType {
            name: "rational".into(),
            prior: 0.6,
            kind: TypeKind::Boltzmann(tandem_model::HumanModelParams::PAPER),
        },
        HumanType {
            name: "cf".into(),
            prior: 0.4,
            kind: TypeKind::ClosestFirst { noise: 0.05 },
        },
    ];
    for dm in [
        corridor(),
        two_by_two(),
        walled(),
        DomainModel::new(typed).unwrap(),
    ] {
        let m = dm.named_momdp();
        let text = to_pomdpx_string(&m).unwrap();
        let sarsop = tandem_testkit::sarsop::sarsop_load(&text)
            .unwrap_or_else(|e| panic!("SARSOP refuses: {e}"));
        let back = parse_pomdpx(&text).unwrap();
        assert_eq!(sarsop.sizes[0], back.num_states());
        for (s, &p) in sarsop.initial.iter().enumerate() {
            let q = back
                .initial()
                .iter()
                .find(|e| e.0 as usize == s)
                .map_or(0.0, |e| e.1);
            assert!((p - q).abs() < 1e-12, "b0({s}): SARSOP {p}, tandem {q}");
        }
        assert_reads_back(&m, &back);
        // One start: the hidden variable's initial belief has no parent.
        assert!(text.contains("<Var>hidden_0</Var><Parent>null</Parent>"));
    }
}

/// SARSOP's loader is quadratic in |X| for a mixed model (it enumerates every (a, x, x', y)):
/// `paper` is beyond it whatever the tables, which is what a front end warns of.
#[test]
fn sarsops_loader_cannot_take_paper_as_a_mixed_model() {
    let small = SarsopLoad::of(&corridor().named_momdp());
    assert!(small.rows_fit());
    assert_eq!(small.combinations, 5 * 4 * 4 * 2);
    let paper = DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap();
    let load = SarsopLoad::of(&paper.named_momdp());
    assert_eq!(load.combinations, 5 * 23_580u128 * 23_580 * 4);
    assert_eq!(load.matrices, 2 * 5 * 23_580u128 * 23_580);
    assert!(!load.rows_fit(), "{load:?}");
}

#[test]
fn statuses_and_loads_stay_consistent() {
    let dm = walled();
    let sp = dm.space();
    for s in 0..sp.num_states() {
        let (x, g) = sp.decode(s);
        let xv = sp.observed(x);
        let holding = xv.human_load(2);
        match holding {
            Some(i) => assert_eq!(g, Intention::Object(i as u8)),
            None => {
                if let Intention::Object(i) = g {
                    assert_eq!(xv.status(i as usize), Status::Floor);
                }
            }
        }
    }
}

#[test]
fn the_two_by_twos_successors_written_out_by_hand() {
    // Box (0,0), object (1,1), robot (1,0), human (0,1) heading for the object (β = 2):
    // N reaches the box (distance 2), S and W bump into the edge (1), E takes the object
    // (0), Wait stays (1). The robot waits.
    let dm = layout(2, 2, &[], [0, 0], &[[1, 1]], [1, 0], [0, 1]);
    let (d, sp) = (dm.domain(), dm.space());
    let m = dm.momdp();
    let e = |v: f64| v.exp();
    let total = 1.0 + 3.0 * e(-2.0) + e(-4.0);
    let (east, north, stay) = (1.0 / total, e(-4.0) / total, 3.0 * e(-2.0) / total);
    // After a step that leaves the object on the floor the intention is kept with 0.95,
    // else redrawn at the human's cell: object weight e^-d (d = 1 from (0,1), 2 from the
    // box) against idle 0.1.
    let redraw = |d: f64| e(-d) / (e(-d) + 0.1);
    let state = |robot: [u16; 2], human: [u16; 2], status: Status, g: Intention| {
        let x = tandem_model::Observed::new(
            d.cell_index(robot[0], robot[1]),
            d.cell_index(human[0], human[1]),
            &[status],
        );
        sp.state(sp.index_of(x).unwrap(), g).unwrap()
    };
    let o0 = Intention::Object(0);
    let mut expected = [
        (
            state([1, 0], [0, 1], Status::Floor, o0),
            stay * (0.95 + 0.05 * redraw(1.0)),
        ),
        (
            state([1, 0], [0, 1], Status::Floor, Intention::None),
            stay * 0.05 * (1.0 - redraw(1.0)),
        ),
        (
            state([1, 0], [0, 0], Status::Floor, o0),
            north * (0.95 + 0.05 * redraw(2.0)),
        ),
        (
            state([1, 0], [0, 0], Status::Floor, Intention::None),
            north * 0.05 * (1.0 - redraw(2.0)),
        ),
        (state([1, 0], [1, 1], Status::Human, o0), east),
    ];
    expected.sort_by_key(|e| e.0);
    let s0 = state([1, 0], [0, 1], Status::Floor, o0);
    let (next, p) = m.successors(s0, Action::Wait.index());
    assert_eq!(next.len(), 5);
    for (i, &(s, pe)) in expected.iter().enumerate() {
        assert_eq!(next[i] as usize, s);
        assert!((p[i] - pe).abs() < 1e-15, "to state {s}: {} vs {pe}", p[i]);
    }
    // No event when the robot waits: the human never moves into it here.
    assert_eq!(m.reward(s0, Action::Wait.index()), 0.0);
}

/// A build asked to stop gives up at its next look at the flag, in the enumeration and in
/// the MOMDP's build alike (a Ctrl-C while grid-12 is built), and one never asked to stop is
/// the plain build.
#[test]
fn a_build_that_is_asked_to_stop_gives_up_in_either_phase() {
    use std::cell::Cell;
    let scenario = tandem_model::Scenario::embedded("grid-6").unwrap();
    let stopped = tandem_model::DomainModel::new_within_until(scenario.clone(), u64::MAX, &|| true);
    assert_eq!(stopped.err(), Some(tandem_model::BuildError::Stopped));
    let domain =
        tandem_model::DomainModel::new_within_until(scenario, u64::MAX, &|| false).unwrap();
    // Asked after the first look: the build stops partway.
    let looks = Cell::new(0);
    let stop = || {
        looks.set(looks.get() + 1);
        looks.get() > 1
    };
    assert!(domain.momdp_until(&stop).is_none());
    assert_eq!(looks.get(), 2);
    assert_eq!(domain.momdp_until(&|| false).unwrap(), domain.momdp());
}
