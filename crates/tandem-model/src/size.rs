//! Sizes known before enumerating: cheap statistics of a scenario, and upper bounds on its
//! reachable states and on the bytes of its enumerated MOMDP.
//!
//! The bounds count what the step semantics allow, class by class of the objects'
//! statuses (how many are on the floor, whether each agent holds one), without visiting a
//! single state:
//! - a state's intention is consistent with x: the held object while the human holds one,
//!   otherwise a floor object or `none` (f + 1 values with f objects on the floor), once
//!   for each of the T human types (the type never changes, so each type's states and
//!   rows are counted as for one model);
//! - both agents stand on distinct cells of the box's connected part of the grid; a free
//!   agent never stands on a floor object (it would have picked it up) and a loaded one
//!   never on the box (it would have dropped its load);
//! - a row (x, y, a_r) of the MOMDP has at most 5 (f + 1) successors while the human is
//!   free (five human moves, each to one x' with at most f + 1 intentions), and f + 5
//!   while it holds an object (only the one move onto the box frees it); a terminal row
//!   has one.
//!
//! The bounds are close: `grid-10` has 646,356 states (bound 656,106) and a MOMDP of
//! 407 MB (bound 453 MB); `paper` 20.3 MB (bound 25.0 MB); the loosest case measured is
//! the crowded `grid-3-k6` (six objects in nine cells), 28.9 MB against a bound of 63.8
//! MB. So what the bound refuses could not have been built within a few times the limit.

use crate::scenario::{Scenario, ScenarioError};

/// Sizes of a scenario computed without enumerating it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ScenarioStats {
    /// Width × height, walls included.
    pub cells: usize,
    /// Wall cells.
    pub walls: usize,
    /// The cells the agents can reach (the box's connected part of the grid).
    pub reachable_cells: usize,
    /// The objects k.
    pub objects: usize,
    /// The hidden values an x may have: T (k + 1) (every object, and `none`, for each of
    /// the T human types).
    pub hidden_values: usize,
    /// An upper bound on |X|, the reachable observed parts.
    pub observed_bound: u64,
    /// An upper bound on |S|, the reachable states (x, y).
    pub states_bound: u64,
    /// An upper bound on the stored transitions of the MOMDP.
    pub transitions_bound: u64,
    /// An upper bound on the bytes of the MOMDP's arrays (`tandem_pomdp::Momdp::bytes`).
    pub momdp_bytes_bound: u64,
}

impl ScenarioStats {
    /// Validates the scenario and computes its statistics in time linear in its cells.
    /// Counts past `u64::MAX` saturate.
    pub fn of(scenario: &Scenario) -> Result<ScenarioStats, ScenarioError> {
        scenario.validate()?;
        let (w, h) = (scenario.width as usize, scenario.height as usize);
        let n = reachable_from_box(scenario) as u128;
        let k = scenario.objects.len();
        let types = scenario.types().len() as u128;
        let (mut observed, mut states, mut entries) = (0u128, 0u128, 0u128);
        for robot_holds in [false, true] {
            for human_holds in [false, true] {
                let held = robot_holds as usize + human_holds as usize;
                if held > k {
                    continue;
                }
                let rest = k - held;
                // Which object each agent holds.
                let loads = if robot_holds { k as u128 } else { 1 }
                    * if human_holds {
                        (k - robot_holds as usize) as u128
                    } else {
                        1
                    };
                for f in 0..=rest {
                    let vectors = loads * binomial(rest, f);
                    let f128 = f as u128;
                    // Cells excluded for each agent: the box for a loaded one, the floor
                    // objects for a free one.
                    let excluded = |holds: bool| if holds { 1 } else { f128 };
                    let (ex_r, ex_h) = (excluded(robot_holds), excluded(human_holds));
                    let (a, b) = (n.saturating_sub(ex_r), n.saturating_sub(ex_h));
                    // Distinct cells: minus the pairs on one cell, at least n - ex_r - ex_h.
                    let pairs = (a * b).saturating_sub(n.saturating_sub(ex_r + ex_h));
                    let labels = types * if human_holds { 1 } else { f128 + 1 };
                    let terminal = held == 0 && f == 0;
                    let per_row = if terminal {
                        1
                    } else if human_holds {
                        f128 + 5
                    } else {
                        5 * (f128 + 1)
                    };
                    let x = vectors * pairs;
                    observed += x;
                    states += x * labels;
                    entries += x * labels * 5 * per_row;
                }
            }
        }
        // The arrays `Momdp::bytes` counts: row offsets (8 bytes a row, one more for the
        // end), successors (4 + 8), the empty observation table's one offset, rewards (8 a
        // row), each state's x (4), each x's first state (8, one more for the end) and the
        // initial distribution over x0's T (k + 1) hidden values (16 each).
        let rows = 5 * states;
        let bytes = 8 * (rows + 1)
            + 12 * entries
            + 8
            + 8 * rows
            + 4 * states
            + 8 * (observed + 1)
            + 16 * types * (k as u128 + 1);
        let sat = |v: u128| u64::try_from(v).unwrap_or(u64::MAX);
        Ok(ScenarioStats {
            cells: w * h,
            walls: scenario.walls.len(),
            reachable_cells: n as usize,
            objects: k,
            hidden_values: types as usize * (k + 1),
            observed_bound: sat(observed),
            states_bound: sat(states),
            transitions_bound: sat(entries),
            momdp_bytes_bound: sat(bytes),
        })
    }
}

/// An upper bound on the bytes of the scenario's enumerated MOMDP
/// ([`ScenarioStats::momdp_bytes_bound`]), computed without enumerating it.
pub fn momdp_bytes_bound(scenario: &Scenario) -> Result<u64, ScenarioError> {
    ScenarioStats::of(scenario).map(|s| s.momdp_bytes_bound)
}

/// C(n, r), exactly (n ≤ 16 here).
fn binomial(n: usize, r: usize) -> u128 {
    (0..r).fold(1u128, |acc, i| acc * (n - i) as u128 / (i as u128 + 1))
}

/// The number of non-wall cells connected to the box (a validated scenario's starts and
/// objects all are).
fn reachable_from_box(s: &Scenario) -> usize {
    let (w, h) = (s.width as usize, s.height as usize);
    let mut blocked = vec![false; w * h];
    for c in &s.walls {
        blocked[c.y as usize * w + c.x as usize] = true;
    }
    let start = s.box_cell.y as usize * w + s.box_cell.x as usize;
    blocked[start] = true;
    let mut stack = vec![start];
    let mut count = 0;
    while let Some(c) = stack.pop() {
        count += 1;
        let (x, y) = (c % w, c / w);
        let neighbours = [
            (y > 0).then(|| c - w),
            (y + 1 < h).then(|| c + w),
            (x + 1 < w).then(|| c + 1),
            (x > 0).then(|| c - 1),
        ];
        for n in neighbours.into_iter().flatten() {
            if !blocked[n] {
                blocked[n] = true;
                stack.push(n);
            }
        }
    }
    count
}
