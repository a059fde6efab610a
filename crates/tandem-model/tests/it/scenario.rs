//! Scenarios: the embedded ones, TOML in and out, and every validation error with its
//! message.

use tandem_model::{Cell, Scenario, ScenarioError};

#[test]
fn embedded_scenarios_are_paper_and_grid_3_to_12() {
    let names = Scenario::embedded_names();
    assert_eq!(names[0], "paper");
    // The grid-N-kK examples that follow have their own tests (family.rs).
    assert_eq!(
        names[1..11],
        (3..=12).map(|n| format!("grid-{n}")).collect::<Vec<_>>()
    );
    for name in &names {
        let s = Scenario::embedded(name).unwrap();
        s.validate().unwrap();
    }
    let paper = Scenario::embedded("paper").unwrap();
    let grid5 = Scenario::embedded("grid-5").unwrap();
    assert_eq!(
        Scenario {
            name: "grid-5".into(),
            ..paper
        },
        grid5
    );
}

#[test]
fn grid_n_follows_the_design() {
    let s = Scenario::grid(7);
    assert_eq!((s.width, s.height), (7, 7));
    assert!(s.walls.is_empty());
    assert_eq!(s.box_cell, Cell::new(3, 3));
    assert_eq!(
        s.objects,
        vec![Cell::new(0, 0), Cell::new(6, 0), Cell::new(0, 6)]
    );
    assert_eq!(s.robot_start, Cell::new(6, 6));
    assert_eq!(s.human_start, Cell::new(3, 0));
    assert_eq!(s.discount, 0.95);
    assert_eq!(s.horizon, 200);
}

#[test]
fn toml_round_trips_and_the_paper_scenario_reads_as_documented() {
    let paper = Scenario::embedded("paper").unwrap();
    let text = paper.to_toml();
    assert_eq!(Scenario::from_toml(&text).unwrap(), paper);
    insta::assert_snapshot!(text);
}

#[test]
fn unknown_keys_and_bad_toml_are_errors_with_their_place() {
    let text = Scenario::embedded("paper").unwrap().to_toml();
    let typo = text.replace("switch =", "swich =");
    let e = Scenario::from_toml(&typo).unwrap_err().to_string();
    assert!(e.contains("unknown field `swich`"), "{e}");
    assert!(e.contains("line"), "{e}");
    let missing = text.replace("horizon = 200\n", "");
    let e = Scenario::from_toml(&missing).unwrap_err().to_string();
    assert!(e.contains("missing field `horizon`"), "{e}");
    let broken = text.replace("width = 5", "width = = 5");
    let e = Scenario::from_toml(&broken).unwrap_err().to_string();
    assert!(e.contains("line 2"), "{e}");
}

/// The validation message for a modified `paper`.
fn error(change: impl FnOnce(&mut Scenario)) -> String {
    let mut s = Scenario::embedded("paper").unwrap();
    change(&mut s);
    match s.validate() {
        Ok(()) => panic!("accepted an invalid scenario: {s:?}"),
        Err(e @ ScenarioError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("unexpected kind of error: {e}"),
    }
}

#[test]
fn every_validation_error_names_its_field() {
    let cases: Vec<(&str, String)> = vec![
        (
            "object outside the grid",
            error(|s| s.objects[2] = Cell::new(5, 1)),
        ),
        (
            "object on a wall",
            error(|s| s.walls = vec![Cell::new(4, 0)]),
        ),
        (
            "object on the box",
            error(|s| s.objects[1] = Cell::new(2, 2)),
        ),
        (
            "object on another object",
            error(|s| s.objects[2] = Cell::new(0, 0)),
        ),
        (
            "object on the robot's start",
            error(|s| s.objects[1] = Cell::new(4, 4)),
        ),
        (
            "object on the human's start",
            error(|s| s.objects[0] = Cell::new(2, 0)),
        ),
        (
            "robot start on a wall",
            error(|s| s.walls = vec![Cell::new(4, 4)]),
        ),
        (
            "human start on a wall",
            error(|s| s.walls = vec![Cell::new(2, 0)]),
        ),
        (
            "starts on the same cell",
            error(|s| s.human_start = Cell::new(4, 4)),
        ),
        (
            "box outside the grid",
            error(|s| s.box_cell = Cell::new(9, 9)),
        ),
        (
            "wall outside the grid",
            error(|s| s.walls = vec![Cell::new(0, 7)]),
        ),
        ("no objects", error(|s| s.objects.clear())),
        (
            // Every free cell of rows 1 and 3, and of rows 0 and 4 but the starts: they would
            // fit on the grid, but not in the observed part's 64 bits.
            "seventeen objects",
            error(|s| {
                s.objects = (0..5)
                    .flat_map(|x| [Cell::new(x, 1), Cell::new(x, 3)])
                    .chain([0, 1, 3, 4].map(|x| Cell::new(x, 0)))
                    .chain([0, 1, 2].map(|x| Cell::new(x, 4)))
                    .collect();
                assert_eq!(s.objects.len(), 17);
            }),
        ),
        (
            "object unreachable",
            error(|s| s.walls = vec![Cell::new(1, 0), Cell::new(0, 1)]),
        ),
        (
            "box unreachable",
            error(|s| {
                s.walls = vec![
                    Cell::new(2, 1),
                    Cell::new(1, 2),
                    Cell::new(3, 2),
                    Cell::new(2, 3),
                ]
            }),
        ),
        (
            "negative rationality",
            error(|s| s.human_model.rationality = -1.0),
        ),
        (
            "negative redraw beta",
            error(|s| s.human_model.redraw_beta = -0.5),
        ),
        ("negative idle weight", error(|s| s.human_model.idle = -0.1)),
        ("switch above 1", error(|s| s.human_model.switch = 1.5)),
        ("discount of 1", error(|s| s.discount = 1.0)),
        ("negative discount", error(|s| s.discount = -0.1)),
        ("horizon of 0", error(|s| s.horizon = 0)),
        (
            "reward not finite",
            error(|s| s.rewards.collision = f64::NAN),
        ),
        ("empty grid", error(|s| s.width = 0)),
        ("grid wider than the limit", error(|s| s.width = 256)),
        ("grid taller than the limit", error(|s| s.height = 300)),
    ];
    let report: String = cases
        .iter()
        .map(|(name, msg)| format!("{name}:\n    {msg}\n"))
        .collect();
    insta::assert_snapshot!(report);
}

#[test]
fn an_unknown_embedded_name_lists_the_known_ones() {
    let e = Scenario::embedded("grid-13").unwrap_err().to_string();
    assert_eq!(
        e,
        "unknown scenario `grid-13` (embedded: paper, grid-3, grid-4, grid-5, grid-6, grid-7, \
         grid-8, grid-9, grid-10, grid-11, grid-12, grid-6-k5, grid-10-k8, grid-20-k12, \
         grid-32-k16, and every grid-N-kK with N from 3 to 255 and K from 1 to 16)"
    );
}

#[test]
fn a_cell_is_exactly_two_integers() {
    let text = Scenario::embedded("grid-3").unwrap().to_toml();
    for (from, to) in [
        ("box = [1, 1]", "box = [1, 1, \"x\"]"),
        ("robot_start = [2, 2]", "robot_start = [2, 2, 9, 9]"),
        ("objects = [[0, 0]", "objects = [[0, 0, 7]"),
        ("box = [1, 1]", "box = [1]"),
    ] {
        assert!(text.contains(from), "{from}");
        let e = Scenario::from_toml(&text.replacen(from, to, 1)).unwrap_err();
        let ScenarioError::Toml(message) = &e else {
            panic!("{to}: {e:?}")
        };
        assert!(
            message.contains("expected a cell: exactly two integers [x, y]"),
            "{to}: {message}"
        );
        assert!(message.contains("invalid length"), "{to}: {message}");
        assert!(message.contains("line"), "{to}: {message}");
    }
}

#[test]
fn rewards_and_the_human_model_default_to_the_designs_values_section_by_section_and_key_by_key() {
    let paper = Scenario::embedded("paper").unwrap();
    let full = paper.to_toml();
    let (head, _) = full
        .split_once("[rewards]")
        .expect("the sections come last");
    // Both sections left out.
    assert_eq!(Scenario::from_toml(head).unwrap(), paper);
    // One key of each given, the others defaulted.
    let partial = format!("{head}[rewards]\nbump = -3.0\n\n[human_model]\nswitch = 0.2\n");
    let s = Scenario::from_toml(&partial).unwrap();
    assert_eq!(s.rewards.bump, -3.0);
    assert_eq!(s.rewards.deliver, 10.0);
    assert_eq!(s.rewards.took_intended, -50.0);
    assert_eq!(s.human_model.switch, 0.2);
    assert_eq!(s.human_model.rationality, 2.0);
    assert_eq!(s.human_model.idle, 0.1);
    // Defaults are still validated values, and unknown keys in a section are still errors.
    let typo = format!("{head}[rewards]\nbumps = -3.0\n");
    let e = Scenario::from_toml(&typo).unwrap_err().to_string();
    assert!(e.contains("unknown field `bumps`"), "{e}");
}
