//! Properties over random valid scenarios (small grids, random walls and objects): for
//! every reachable state, the invariants of the design hold; and changes to a scenario
//! file are accepted, or refused with the error of the change.

use proptest::prelude::*;
use tandem_model::{Action, Cell, DomainModel, Intention, Scenario, ScenarioError, Status};

prop_compose! {
    /// A small random scenario; most are valid, the rest are rejected by validation.
    fn scenario()(w in 2u16..5, h in 1u16..4)
        (cells in prop::collection::vec((0..w, 0..h), 4..9),
         walls in prop::collection::vec((0..w, 0..h), 0..3),
         objects in 1usize..3,
         switch in prop_oneof![Just(0.0), 0.0f64..0.3],
         idle in prop_oneof![Just(0.0), 0.0f64..0.5],
         rationality in 0.0f64..5.0,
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
        s.validate().ok().map(|_| s)
    }
}

proptest! {
    // A fixed seed: the same cases on every run and machine, so that CI never flakes; a
    // failure is reproducible from the test alone.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_reachable_state_keeps_the_invariants(s in scenario()) {
        prop_assume!(s.is_some(), "an invalid scenario");
        let s = s.unwrap();
        let dm = DomainModel::new(s).unwrap();
        let (d, sp) = (dm.domain(), dm.space());
        let k = d.objects();
        let m = dm.momdp();
        prop_assert_eq!(m.num_states(), sp.num_states());
        for s in 0..sp.num_states() {
            let (x, g) = sp.decode(s);
            prop_assert_eq!(sp.state(x, g), Some(s));
            let xv = sp.observed(x);
            prop_assert_eq!(sp.index_of(xv), Some(x));
            // The two agents never share a cell, and never stand on a wall.
            prop_assert_ne!(xv.robot(), xv.human());
            prop_assert!(!d.is_wall(xv.robot()) && !d.is_wall(xv.human()));
            // At most one load each; the intention is consistent with x.
            let held_by = |who| (0..k).filter(|&i| xv.status(i) == who).count();
            prop_assert!(held_by(Status::Robot) <= 1 && held_by(Status::Human) <= 1);
            prop_assert!(d.consistent_intentions(xv) & (1 << g.label(k)) != 0);
            if d.is_terminal(xv) {
                prop_assert_eq!(g, Intention::None);
            }
            for a in 0..5 {
                let (next, p) = m.successors(s, a);
                let total: f64 = p.iter().sum();
                prop_assert!((total - 1.0).abs() < 1e-12);
                prop_assert!(p.iter().all(|&q| q > 0.0));
                if d.is_terminal(xv) {
                    prop_assert_eq!(next, &[s as u32][..]);
                    prop_assert_eq!(m.reward(s, a), 0.0);
                }
            }
            // Every step from x: no shared cell, no swap.
            if !d.is_terminal(xv) {
                for a_r in Action::ALL {
                    for a_h in Action::ALL {
                        let (n, _) = d.resolve(xv, g, a_r, a_h);
                        prop_assert_ne!(n.robot(), n.human());
                        prop_assert!(!(n.robot() == xv.human() && n.human() == xv.robot()));
                    }
                }
            }
        }
    }
}

/// What a change to `paper`'s file does when it is the only one of its kind.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Still a valid scenario.
    Valid,
    /// Refused while reading the TOML (syntax, a type, a missing or unknown key).
    Toml,
    /// Refused by validation, naming this field.
    Field(&'static str),
}

use Expect::{Field, Toml, Valid};

/// A change: the line of `paper`'s file it replaces, the new text, and its outcome.
type Change = (&'static str, &'static str, Expect);

/// Changes to the grid, the box, the objects and the starts: each is judged against
/// `paper`'s layout, so at most one of them is applied at a time.
const LAYOUT: &[Change] = &[
    ("width = 5", "width = 0", Field("width")),
    ("width = 5", "width = 300", Field("width")),
    ("width = 5", "width = -1", Toml),
    ("width = 5", "width = 2.5", Toml),
    ("width = 5", "width = \"5\"", Toml),
    // One column: the box at [2, 2] falls outside.
    ("width = 5", "width = 1", Field("box")),
    ("height = 5", "height = 0", Field("height")),
    ("height = 5", "height = 1", Field("box")),
    ("height = 5", "height = 70000", Toml),
    ("walls = []", "walls = [[2, 1]]", Valid),
    ("walls = []", "walls = [[9, 9]]", Field("walls[0]")),
    (
        "walls = []",
        "walls = [[0, 1], [1, 0]]",
        Field("objects[0]"),
    ),
    ("walls = []", "walls = [[4, 4]]", Field("robot_start")),
    ("walls = []", "walls = 3", Toml),
    ("box = [2, 2]", "box = [0, 0]", Field("objects[0]")),
    ("box = [2, 2]", "box = [5, 5]", Field("box")),
    ("box = [2, 2]", "box = [2]", Toml),
    ("box = [2, 2]", "box = [2, 2, 7]", Toml),
    // A start may be the box.
    ("box = [2, 2]", "box = [2, 0]", Valid),
    ("box = [2, 2]", "box = []", Toml),
    (
        "objects = [[0, 0], [4, 0], [0, 4]]",
        "objects = []",
        Field("objects"),
    ),
    (
        "objects = [[0, 0], [4, 0], [0, 4]]",
        "objects = [[0, 0], [0, 0]]",
        Field("objects[1]"),
    ),
    (
        "objects = [[0, 0], [4, 0], [0, 4]]",
        "objects = [[2, 2]]",
        Field("objects[0]"),
    ),
    (
        "objects = [[0, 0], [4, 0], [0, 4]]",
        "objects = [[0, 0]]",
        Valid,
    ),
    (
        "objects = [[0, 0], [4, 0], [0, 4]]",
        "objects = [[0, 0, 1]]",
        Toml,
    ),
    (
        "robot_start = [4, 4]",
        "robot_start = [2, 0]",
        Field("human_start"),
    ),
    (
        "robot_start = [4, 4]",
        "robot_start = [0, 0]",
        Field("robot_start"),
    ),
    ("robot_start = [4, 4]", "robot_start = [2, 2]", Valid),
    (
        "robot_start = [4, 4]",
        "robot_start = [7, 1]",
        Field("robot_start"),
    ),
    (
        "human_start = [2, 0]",
        "human_start = [4, 4]",
        Field("human_start"),
    ),
    ("human_start = [2, 0]", "human_start = [2, 2]", Valid),
    (
        "human_start = [2, 0]",
        "human_start = [4, 0]",
        Field("human_start"),
    ),
];

/// Changes to the constants, the name and the sections: independent of the layout and of
/// each other (no two change the same key).
const CONSTANTS: &[Change] = &[
    ("discount = 0.95", "discount = 1.0", Field("discount")),
    ("discount = 0.95", "discount = -0.5", Field("discount")),
    ("discount = 0.95", "discount = nan", Field("discount")),
    ("discount = 0.95", "discount = inf", Field("discount")),
    ("discount = 0.95", "discount = 0.0", Valid),
    ("horizon = 200", "horizon = 0", Field("horizon")),
    ("horizon = 200", "horizon = -3", Toml),
    ("horizon = 200", "horizon = 1", Valid),
    ("deliver = 10.0", "deliver = nan", Field("rewards.deliver")),
    ("deliver = 10.0", "deliver = inf", Field("rewards.deliver")),
    ("deliver = 10.0", "deliver = -1e308", Valid),
    (
        "rationality = 2.0",
        "rationality = -2.0",
        Field("human_model.rationality"),
    ),
    (
        "rationality = 2.0",
        "rationality = nan",
        Field("human_model.rationality"),
    ),
    ("rationality = 2.0", "rationality = 0.0", Valid),
    ("rationality = 2.0", "rationality = 1e6", Valid),
    (
        "redraw_beta = 1.0",
        "redraw_beta = -1.0",
        Field("human_model.redraw_beta"),
    ),
    ("redraw_beta = 1.0", "redraw_beta = 0.0", Valid),
    ("idle = 0.1", "idle = -0.1", Field("human_model.idle")),
    ("idle = 0.1", "idle = inf", Field("human_model.idle")),
    ("idle = 0.1", "idle = 0.0", Valid),
    ("switch = 0.05", "switch = 1.5", Field("human_model.switch")),
    (
        "switch = 0.05",
        "switch = -0.01",
        Field("human_model.switch"),
    ),
    ("switch = 0.05", "switch = 1.0", Valid),
    ("switch = 0.05", "switch = 0.0", Valid),
    ("name = \"paper\"", "name = 3", Toml),
    ("name = \"paper\"", "", Toml),
    ("name = \"paper\"", "name = \"\"", Valid),
    ("[human_model]", "[human]", Toml),
    ("[human_model]", "[human_model]\nextra = 1", Toml),
];

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Changes to a valid scenario file: the valid ones (half the cases have only those) are
    /// accepted and read back; a case with one refused change is refused with that change's
    /// error, naming its field (validation) or its line (TOML).
    #[test]
    fn changed_scenario_files_are_accepted_or_refused_with_the_error_of_the_change(
        valid in prop::collection::vec(0..CONSTANTS.len(), 0..4),
        layout in prop::option::of(0..LAYOUT.len()),
        refused in prop::option::of(0..CONSTANTS.len()),
    ) {
        let paper = Scenario::embedded("paper").unwrap();
        let mut text = paper.to_toml();
        // The one change that may be refused, and the valid ones on other keys.
        let mut changes: Vec<Change> = Vec::new();
        if let Some(i) = refused.filter(|&i| CONSTANTS[i].2 != Valid) {
            changes.push(CONSTANTS[i]);
        }
        if let Some(i) = layout
            && (changes.is_empty() || LAYOUT[i].2 == Valid)
        {
            changes.push(LAYOUT[i]);
        }
        for i in valid {
            let c = CONSTANTS[i];
            if c.2 == Valid && changes.iter().all(|d| d.0 != c.0) {
                changes.push(c);
            }
        }
        for (from, to, _) in &changes {
            prop_assert!(text.contains(from), "{} is not in paper's file", from);
            text = text.replacen(from, to, 1);
        }
        let expected = changes.iter().map(|c| c.2).find(|e| *e != Valid).unwrap_or(Valid);
        match (expected, Scenario::from_toml(&text)) {
            (Valid, Ok(s)) => {
                prop_assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s.clone());
                prop_assert_eq!(s == paper, changes.is_empty());
            }
            (Toml, Err(ScenarioError::Toml(message))) => {
                prop_assert!(message.contains("line"), "{}", message);
            }
            (Field(field), Err(ScenarioError::Invalid { field: named, .. })) => {
                prop_assert_eq!(named, field, "{:?}", changes);
            }
            (expected, got) => {
                prop_assert!(false, "{:?} expected {:?}, got {:?}", changes, expected, got);
            }
        }
    }
}
