//! The belief graph's records: a node (a belief with its cached bounds), an edge (an action's
//! outcomes at a node), a child (one outcome) and the tail a child's posterior left to the
//! corners.

use crate::bounds::alpha_set::VectorId;

pub(super) const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
pub(super) struct Node {
    pub(super) x: u32,
    /// The first of the node's `actions` edges, or `NONE` before it is expanded.
    pub(super) edges: u32,
    pub(super) lo: f64,
    pub(super) lo_id: VectorId,
    pub(super) lo_checked: VectorId,
    pub(super) lo_removals: u32,
    pub(super) up: f64,
    pub(super) up_checked: u32,
    pub(super) up_epoch: u32,
    /// The sawtooth point (its serial number) the node's interpolated bound came from, and
    /// its ratio at the node's belief, or `NONE`: `c·b + ratio · (v_i - c·b_i)` stays a bound
    /// as the point's value and the corners fall, so the bound follows them without a scan.
    pub(super) via: u32,
    pub(super) ratio: f64,
    /// The sawtooth point the node's own backups stored at its belief, or `NONE`.
    pub(super) own: u32,
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Edge {
    pub(super) reward: f64,
    pub(super) first: u32,
    pub(super) len: u32,
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Child {
    pub(super) prob: f64,
    pub(super) node: u32,
    pub(super) observation: u32,
}

/// What an outcome's posterior b left to the corners, on the models whose posteriors leave
/// tails (one per child there): b = keep · b_node + Σ_tail b(y) e_y, where b_node is the
/// belief of the child's node (the rest renormalised) and the tail's entries are in the
/// search's tail arena. The child's node holds the bounds at b_node; this holds what turns
/// them into bounds at b itself, the belief the trial would have reached:
/// - the upper bound `keep · V̄(b_node) + Σ_tail b(y) c(y)` (convexity), with the corners as
///   they were when the child was made (they only fall, so the sum stays a bound);
/// - the lower bound `α · b = keep · α·b_node + Σ_tail b(y) α(y)` for the node's vector α
///   (every vector is a lower bound everywhere), where α·b_node alone need not be one: a
///   plan for a belief that rules the tail's states out may do badly in them.
///
/// A child whose posterior was kept whole has `len` 0 and takes its node's bounds as they are.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tail {
    /// 1 − δ, the weight of the node's belief in the posterior.
    pub(super) keep: f64,
    /// Σ_tail b(y) c(y), with the corners when the child was made.
    pub(super) up: f64,
    /// The tail's entries in the arena.
    pub(super) first: u32,
    pub(super) len: u32,
    /// The lower bound at the posterior (`-inf` before the first refresh), the node's vector
    /// it was computed with, and that vector's value on the tail alone, Σ_tail b(y) α(y).
    pub(super) lo: f64,
    pub(super) lo_tail: f64,
    pub(super) lo_id: VectorId,
}

impl Tail {
    /// A posterior kept whole.
    pub(super) const WHOLE: Tail = Tail {
        keep: 1.0,
        up: 0.0,
        first: 0,
        len: 0,
        lo: f64::NEG_INFINITY,
        lo_tail: 0.0,
        lo_id: 0,
    };
}
