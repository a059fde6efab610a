//! The embedded scenario family `grid-N-kK`: k objects on an N×N grid, placed by a fixed
//! rule, with the box and the starts of `grid-N`.
//!
//! # The placement rule
//!
//! The grid is read as rings of cells, from the outer edge inwards: ring r is the border
//! of the square from (r, r) to (N-1-r, N-1-r), of side s = N - 2r. Its cells are numbered
//! clockwise from its north-west corner, t = 0, 1, ..., P - 1 with P = 4(s - 1) (a ring of
//! side 1 is its single cell): along the north edge eastwards, the east edge southwards,
//! the south edge westwards and the west edge northwards.
//!
//! On each ring, the candidate positions are, in this order:
//! 1. the corners in `grid-N`'s order: north-west (t = 0), north-east (t = P/4),
//!    south-west (t = 3P/4), then the remaining corner, south-east (t = P/2);
//! 2. for d = 3, 4, ...: t = ⌊j · P / 2^d⌋ for the odd j = 1, 3, ..., 2^d - 1 in
//!    increasing order (the midpoints between the positions already offered), until
//!    2^d ≥ P, by when every cell of the ring has been offered.
//!
//! A candidate is skipped when it is the box, a start or already holds an object; object i
//! is the i-th candidate kept. When a ring is used up the next one inwards follows, so
//! every cell but the box and the two starts is reached: an N×N grid holds up to
//! N² - 3 objects (6 on `grid-3`, 13 on `grid-4`, all 16 from `grid-5` on).
//!
//! On the outer ring the south-east corner is the robot's start and the north edge's middle
//! the human's, so the first three objects are `grid-N`'s: `grid-N-k3` is `grid-N` under
//! another name. For example `grid-10-k8` has objects at (0, 0), (9, 0), (0, 9), then
//! (4, 0), (9, 4), (5, 9), (0, 5) (the four edges' midpoints at d = 3, taken clockwise),
//! then (2, 0).

use crate::limits::{MAX_OBJECTS, MAX_SIDE};
use crate::scenario::{Cell, Scenario, ScenarioError};

/// The examples of the `grid-N-kK` family that [`Scenario::embedded_names`] lists:
/// `grid-6-k5` can still be enumerated; the others are for the online planner.
pub const FAMILY_EXAMPLES: [(u16, usize); 4] = [(6, 5), (10, 8), (20, 12), (32, 16)];

/// The smallest side of an embedded grid.
const MIN_SIDE: u16 = 3;

fn invalid(field: &str, problem: String) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.to_string(),
        problem,
    }
}

/// A decimal number written without sign or leading zeros, so that every scenario has one
/// name.
fn canonical_number(text: &str) -> Option<u64> {
    let canonical = !text.is_empty()
        && text.bytes().all(|b| b.is_ascii_digit())
        && (text == "0" || !text.starts_with('0'));
    canonical.then(|| text.parse().ok()).flatten()
}

/// `Some((n, k))` for a name of the form `grid-N-kK` (any numbers), `None` otherwise.
fn parse_family_name(name: &str) -> Option<(u64, u64)> {
    let (n, k) = name.strip_prefix("grid-")?.split_once("-k")?;
    Some((canonical_number(n)?, canonical_number(k)?))
}

/// The cell at position t of ring r of an N×N grid (see the module docs).
fn ring_cell(n: u16, r: u16, t: u64) -> Cell {
    let s = (n - 2 * r) as u64;
    if s == 1 {
        return Cell::new(r, r);
    }
    let e = s - 1;
    let (r64, far) = (r as u64, (n - 1 - r) as u64);
    let (x, y) = match t / e {
        0 => (r64 + t, r64),
        1 => (far, r64 + (t - e)),
        2 => (far - (t - 2 * e), far),
        _ => (r64, far - (t - 3 * e)),
    };
    Cell::new(x as u16, y as u16)
}

/// The candidate positions of a ring of perimeter p, in the rule's order (with repeats,
/// which the caller skips).
fn ring_positions(p: u64) -> impl Iterator<Item = u64> {
    let corners = [0, p / 4, 3 * p / 4, p / 2].into_iter();
    let depths = (3u32..)
        // Depth d is needed while depth d - 1 left gaps, i.e. while 2^(d-1) < p.
        .take_while(move |&d| (1u64 << (d - 1)) < p)
        .flat_map(move |d| (1..1u64 << d).step_by(2).map(move |j| (j * p) >> d));
    corners.chain(depths)
}

/// Checks the side and the number of objects of `grid-N-kK` against the limits, naming the
/// field and the limit.
fn check_family(name: &str, n: u64, k: u64) -> Result<(u16, usize), ScenarioError> {
    if !(MIN_SIDE as u64..=MAX_SIDE as u64).contains(&n) {
        return Err(invalid(
            "width",
            format!(
                "{name} asks for a side of {n}; the embedded grids are {MIN_SIDE} to {MAX_SIDE} \
                 cells on a side"
            ),
        ));
    }
    if k == 0 || k > MAX_OBJECTS as u64 {
        return Err(invalid(
            "objects",
            format!("{name} asks for {k} objects; there must be 1 to {MAX_OBJECTS}"),
        ));
    }
    let room = n * n - 3;
    if k > room {
        return Err(invalid(
            "objects",
            format!(
                "{name} asks for {k} objects; a {n}×{n} grid has room for {room} only (its cells \
                 less the box and the two starts)"
            ),
        ));
    }
    Ok((n as u16, k as usize))
}

impl Scenario {
    /// The names of the embedded scenarios: `paper`, then `grid-3` ... `grid-12`, then the
    /// examples of the `grid-N-kK` family (`grid-6-k5`, `grid-10-k8`, `grid-20-k12`,
    /// `grid-32-k16`); [`Scenario::embedded`] accepts every valid `grid-N-kK`, which are too
    /// many to list.
    pub fn embedded_names() -> Vec<String> {
        std::iter::once("paper".to_string())
            .chain((3..=12).map(|n| format!("grid-{n}")))
            .chain(
                FAMILY_EXAMPLES
                    .iter()
                    .map(|(n, k)| format!("grid-{n}-k{k}")),
            )
            .collect()
    }

    /// An embedded scenario by name. `paper` is `grid-5`, the paper's setting; `grid-N-kK`
    /// is [`Scenario::grid_with_objects`] for N from 3 to [`MAX_SIDE`] and K from 1 to
    /// [`MAX_OBJECTS`] (at most N² - 3), and a member that cannot be placed is refused
    /// naming the limit.
    pub fn embedded(name: &str) -> Result<Scenario, ScenarioError> {
        if let Some(member) = family_member(name) {
            return member;
        }
        if name == "paper" {
            let mut s = Scenario::grid(5);
            s.name = "paper".to_string();
            return Ok(s);
        }
        if let Some(n) = name
            .strip_prefix("grid-")
            .and_then(|n| n.parse::<u16>().ok())
            && (3..=12).contains(&n)
        {
            return Ok(Scenario::grid(n));
        }
        Err(ScenarioError::Unknown {
            name: name.to_string(),
            known: format!(
                "{}, and every grid-N-kK with N from 3 to {MAX_SIDE} and K from 1 to {MAX_OBJECTS}",
                Scenario::embedded_names().join(", ")
            ),
        })
    }

    /// `grid-N-kK`: `grid-N`'s grid, box, starts and constants with `k` objects placed by
    /// the rule of the module `embedded` (see the crate docs). Refused, naming the field
    /// and the limit: a side outside 3 to [`MAX_SIDE`] (`width`), and `k` outside 1 to
    /// [`MAX_OBJECTS`] or beyond the N² - 3 free cells (`objects`).
    pub fn grid_with_objects(n: u16, k: usize) -> Result<Scenario, ScenarioError> {
        let name = format!("grid-{n}-k{k}");
        let (n, k) = check_family(&name, n as u64, k as u64)?;
        let mut s = Scenario::grid(n);
        s.name = name;
        let taken = [s.box_cell, s.robot_start, s.human_start];
        let mut objects: Vec<Cell> = Vec::with_capacity(k);
        let mut used = vec![false; n as usize * n as usize];
        'rings: for r in 0..n.div_ceil(2) {
            let side = (n - 2 * r) as u64;
            let perimeter = if side == 1 { 1 } else { 4 * (side - 1) };
            for t in ring_positions(perimeter) {
                let c = ring_cell(n, r, t);
                let i = c.y as usize * n as usize + c.x as usize;
                if used[i] || taken.contains(&c) {
                    continue;
                }
                used[i] = true;
                objects.push(c);
                if objects.len() == k {
                    break 'rings;
                }
            }
        }
        // Every cell lies on a ring and every ring offers all its cells, so the room
        // checked above is always there.
        debug_assert_eq!(objects.len(), k);
        s.objects = objects;
        Ok(s)
    }
}

/// The embedded scenario of a `grid-N-kK` name: `None` if the name is not of that form,
/// the scenario or the reason it cannot be placed otherwise.
pub(crate) fn family_member(name: &str) -> Option<Result<Scenario, ScenarioError>> {
    let (n, k) = parse_family_name(name)?;
    Some(check_family(name, n, k).and_then(|(n, k)| Scenario::grid_with_objects(n, k)))
}
