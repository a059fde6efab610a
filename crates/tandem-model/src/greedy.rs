//! The greedy robot: the baseline a user would write by hand, so that every figure can
//! show what planning buys.
//!
//! With a load, it heads for the box; free, it heads for the nearest floor object (by
//! shortest path, ties by object index) that is not the human's most likely intention under
//! its belief; if that leaves nothing, it waits. It moves along a shortest path, never into
//! the human's cell, and prefers waiting to bumping into a wall (ties between moves go to
//! the action order: North, South, East, West, Wait). It tracks the same exact belief as the
//! planners (it needs the most likely intention) but plans nothing.
//!
//! `tandem simulate SCENARIO --baseline greedy --human H ...` runs it (and `tandem watch`
//! with `--baseline greedy`); as a library, [`GreedyRobot`] is a `tandem_pomdp::Policy` on
//! beliefs in the numbering of [`crate::DomainPlanner`] (x by its packed value, intention
//! labels `0..=k`, or with human types T (k + 1) values of which it takes the marginal over
//! the intentions), which the simulator's generative world gives.

use std::sync::Arc;

use rand::Rng;
use tandem_pomdp::{Belief, Policy};

use crate::domain::Domain;
use crate::generative::Generative;
use crate::state::{Action, Observed};

/// The greedy robot's action at x, not heading for object `avoid` (the human's most likely
/// intention, if it is an object).
pub fn greedy_action(domain: &Domain, x: Observed, avoid: Option<usize>) -> Action {
    let k = domain.objects();
    let r = x.robot();
    let goal = if x.robot_load(k).is_some() {
        Some(k)
    } else {
        let mut best: Option<(u32, usize)> = None;
        let mut floor = x.floor_mask(k);
        while floor != 0 {
            let o = floor.trailing_zeros() as usize;
            floor &= floor - 1;
            if Some(o) == avoid {
                continue;
            }
            let d = domain.distance(o, r);
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, o));
            }
        }
        best.map(|(_, o)| o)
    };
    let Some(goal) = goal else {
        return Action::Wait;
    };
    let mut best = (u32::MAX, true);
    let mut choice = Action::Wait;
    for a in Action::ALL {
        let next = domain.next_cell(r, a);
        if next == x.human() {
            continue;
        }
        let bump = a != Action::Wait && next == r;
        let key = (domain.distance(goal, next), bump);
        if key < best {
            best = key;
            choice = a;
        }
    }
    choice
}

/// The greedy robot as a policy (see the module docs).
#[derive(Clone, Debug)]
pub struct GreedyRobot {
    generative: Arc<Generative>,
}

impl GreedyRobot {
    /// The greedy robot of a domain.
    pub fn new(generative: Arc<Generative>) -> GreedyRobot {
        GreedyRobot { generative }
    }

    /// Its action at x with belief `b` over the hidden values (the labels `0..=k` with one
    /// type; value h has label h mod (k + 1)).
    pub fn act(&self, x: Observed, b: &[f64]) -> Action {
        let k = self.generative.objects();
        let mut marginal = [0.0; crate::limits::MAX_LABELS];
        for (h, &q) in b.iter().enumerate() {
            marginal[h % (k + 1)] += q;
        }
        let mut avoid = None;
        let mut best = 0.0;
        for (label, &q) in marginal.iter().enumerate().take(k + 1) {
            if q > best {
                best = q;
                avoid = Some(label);
            }
        }
        greedy_action(
            self.generative.domain(),
            x,
            avoid.filter(|&label| label < k),
        )
    }
}

impl Policy for GreedyRobot {
    fn action(&self, belief: &Belief, _rng: &mut dyn Rng) -> usize {
        self.act(Observed::from_key(belief.observed() as u64), belief.probs())
            .index()
    }
}
