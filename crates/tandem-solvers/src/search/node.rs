//! The belief graph's records: a node (a belief with its cached bounds), an edge (an action's
//! outcomes at a node) and a child (one outcome).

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
