//! Sizes before enumeration: the statistics of a scenario, the bounds on its states and on
//! its MOMDP's bytes against the enumerated model, and the builder's refusal past a limit.

use proptest::prelude::*;
use tandem_model::{BuildError, DomainModel, Scenario, ScenarioStats, momdp_bytes_bound};

use crate::generative::small_scenario;

/// The statistics of a scenario against its enumerated model: every bound holds, and the
/// bytes bound is within `slack` times the real size.
fn check_bounds(s: Scenario, slack: f64) {
    let name = s.name.clone();
    let st = ScenarioStats::of(&s).unwrap();
    let dm = DomainModel::new(s).unwrap();
    let m = dm.momdp();
    let sp = dm.space();
    assert!(st.observed_bound >= sp.num_observed() as u64, "{name}: |X|");
    assert!(st.states_bound >= sp.num_states() as u64, "{name}: |S|");
    assert!(
        st.transitions_bound >= m.num_transitions() as u64,
        "{name}: T"
    );
    assert!(st.momdp_bytes_bound >= m.bytes() as u64, "{name}: bytes");
    assert!(
        st.momdp_bytes_bound as f64 <= slack * m.bytes() as f64,
        "{name}: a bound of {} for {} bytes",
        st.momdp_bytes_bound,
        m.bytes()
    );
}

#[test]
fn the_bounds_hold_and_are_close_on_the_embedded_grids() {
    for n in 3..=8 {
        check_bounds(Scenario::grid(n), 1.6);
    }
    // Crowded small grids block more moves, which the bound counts apart.
    for name in ["grid-3-k5", "grid-4-k6", "grid-5-k4", "grid-3-k6"] {
        check_bounds(Scenario::embedded(name).unwrap(), 2.5);
    }
}

#[test]
fn the_statistics_of_the_paper_by_hand() {
    // 25 cells, 3 objects. |X| class by class of statuses, times the pairs of distinct
    // cells allowed, a × b − (pairs on one cell), where a free agent avoids the f floor
    // objects and a loaded one the box:
    // - neither holds, f = 0..3 floor objects, C(3, f) ways:
    //   1 (25·25 − 25) + 3 (24·24 − 23) + 3 (23·23 − 21) + 1 (22·22 − 19) = 4,248;
    // - the robot holds one of 3, f = 0..2 of the other two on the floor:
    //   3 (24·25 − 24) + 6 (24·24 − 23) + 3 (24·23 − 22) = 6,636;
    // - the human holds one: the same, 6,636;
    // - both hold one (3 · 2 ways), the last on the floor or boxed: 2 · 6 (24·24 − 23) = 6,636.
    let st = ScenarioStats::of(&Scenario::embedded("paper").unwrap()).unwrap();
    assert_eq!(st.observed_bound, 4_248 + 3 * 6_636);
    assert_eq!(
        (
            st.cells,
            st.walls,
            st.reachable_cells,
            st.objects,
            st.hidden_values
        ),
        (25, 0, 25, 3, 4)
    );
    assert_eq!(
        momdp_bytes_bound(&Scenario::grid(5)),
        Ok(st.momdp_bytes_bound)
    );
}

#[test]
fn the_statistics_of_scenarios_too_large_to_enumerate() {
    let rows: Vec<(String, ScenarioStats)> =
        ["grid-12", "grid-10-k8", "grid-20-k12", "grid-32-k16"]
            .iter()
            .map(|name| {
                let s = Scenario::embedded(name).unwrap();
                (name.to_string(), ScenarioStats::of(&s).unwrap())
            })
            .collect();
    insta::assert_yaml_snapshot!(rows);
}

#[test]
fn walls_and_unreachable_parts_shrink_the_bound() {
    // A wall cutting off the grid's last column: those cells count for nothing.
    let mut s = Scenario::grid(5);
    let open = ScenarioStats::of(&s).unwrap();
    s.walls = (0..4).map(|y| tandem_model::Cell::new(3, y)).collect();
    s.robot_start = tandem_model::Cell::new(2, 4);
    s.walls.push(tandem_model::Cell::new(4, 4));
    s.walls.push(tandem_model::Cell::new(3, 4));
    s.objects[1] = tandem_model::Cell::new(1, 0);
    let walled = ScenarioStats::of(&s).unwrap();
    assert_eq!(walled.walls, 6);
    // Column 4 above the wall's end is cut off: 25 cells - 6 walls - 4 unreachable.
    assert_eq!(walled.reachable_cells, 15);
    assert!(walled.momdp_bytes_bound < open.momdp_bytes_bound);
    check_bounds(s, 2.0);
}

#[test]
fn an_invalid_scenario_has_no_statistics() {
    let mut s = Scenario::grid(5);
    s.objects.clear();
    assert!(ScenarioStats::of(&s).is_err());
    assert!(matches!(
        DomainModel::new_within(s, u64::MAX),
        Err(BuildError::Scenario(_))
    ));
}

#[test]
fn the_builder_refuses_past_the_limit_naming_the_online_planner() {
    let grid3 = Scenario::grid(3);
    let bound = momdp_bytes_bound(&grid3).unwrap();
    // At the bound it builds, and the model fits.
    let dm = DomainModel::new_within(grid3.clone(), bound).unwrap();
    assert!(dm.momdp().bytes() as u64 <= bound);
    // One byte less is refused, carrying the bound and the limit.
    match DomainModel::new_within(grid3, bound - 1) {
        Err(BuildError::TooLarge {
            bound: b, limit, ..
        }) => assert_eq!((b, limit), (bound, bound - 1)),
        other => panic!("{other:?}"),
    }
    let messages: String = [
        ("grid-12", 10_000_000),
        ("grid-20-k12", 8 << 30),
        ("grid-10-k8", 8 << 30),
    ]
    .iter()
    .map(|&(name, limit)| {
        let e = DomainModel::new_within(Scenario::embedded(name).unwrap(), limit).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("--solver belief-tree") && msg.contains("--max-memory"));
        format!("{name}:\n    {msg}\n")
    })
    .collect();
    insta::assert_snapshot!(messages);
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// On random small scenarios (walls, up to four objects), every bound holds.
    #[test]
    fn the_bounds_hold_on_random_scenarios(s in small_scenario()) {
        prop_assume!(s.is_some(), "an invalid scenario");
        let s = s.unwrap();
        let st = ScenarioStats::of(&s).unwrap();
        let dm = DomainModel::new(s).unwrap();
        let m = dm.momdp();
        prop_assert!(st.observed_bound >= dm.space().num_observed() as u64);
        prop_assert!(st.states_bound >= m.num_states() as u64);
        prop_assert!(st.transitions_bound >= m.num_transitions() as u64);
        prop_assert!(st.momdp_bytes_bound >= m.bytes() as u64);
    }
}
