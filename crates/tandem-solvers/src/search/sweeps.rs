//! Sweeps of the upper bound over the whole belief graph (GapMin's augmented model).

use super::SarsopStyleSearch;
use super::node::NONE;
use crate::core::budget::{Budget, Stop};

/// Rounds of each sweep of the upper bound over the belief graph.
const SWEEP_ROUNDS: usize = 3;

/// The upper bound is swept over the belief graph once `SWEEP_AFTER` times the child bounds
/// the trials refreshed since the last sweep reach the graph's nodes and children: a sweep
/// visits each node and child once with a few multiplications, a refresh scans new points.
const SWEEP_AFTER: usize = 4;

impl SarsopStyleSearch<'_> {
    /// Sweeps the upper bound over the belief graph, on the models with corner trials, once
    /// the trials have refreshed enough child bounds since the last sweep ([`SWEEP_AFTER`]).
    /// A sweep told to stop leaves the rest (every bound stays a bound); the run loop sees
    /// the same budget after the trial.
    pub(super) fn sweep_if_due(&mut self, budget: &Budget) {
        if self.corner_model()
            && SWEEP_AFTER * self.refreshed >= self.nodes.len() + self.children.len()
        {
            self.refreshed = 0;
            let _ = self.sweep_upper(SWEEP_ROUNDS, budget);
        }
    }

    /// Value iteration of the upper bound over the belief graph, in the manner of the
    /// augmented model of Poupart, Kim & Kim (2011): each round, every node's bound follows
    /// the point it was interpolated from and the corners ([`SarsopStyleSearch::followed`]),
    /// then every expanded node, newest first (deepest, mostly), is backed up from its
    /// children's bounds, and lowers its own point (or, certain of one state, its corner)
    /// in place. Trials back up one path; a sweep carries what they found around the
    /// graph's cycles (on Hallway, from the goal back to the start and on to every state).
    /// Every step keeps every bound a bound; no point is scanned.
    ///
    /// It checks `budget` every 4,096 nodes, from the first, and, told to stop, leaves the
    /// rest (every bound it holds is a bound) and returns the stop: on a flat model of 4,096
    /// states with a large graph a round can take seconds. A sweep stopped is not counted.
    pub(super) fn sweep_upper(&mut self, rounds: usize, budget: &Budget) -> Option<Stop> {
        let gamma = self.d.model.discount();
        let n_a = self.d.num_actions();
        let mut corners: Vec<(u32, u32, f64)> = Vec::new();
        for _ in 0..rounds {
            for n in 0..self.nodes.len() {
                if n % 4096 == 0
                    && let Some(stop) = budget.stop()
                {
                    return Some(stop);
                }
                let node = self.nodes[n];
                let x = node.x as usize;
                let (_, idx, p) = self.beliefs.get(n);
                let v = self.followed(x, idx, p, node.via, node.ratio);
                let by_lp = self.by_lp(idx.len());
                let epoch = self.upper.epoch(x);
                let node = &mut self.nodes[n];
                node.up = node.up.min(v).max(node.lo);
                if !by_lp {
                    // The bound holds the corners as they are now.
                    node.up_epoch = epoch;
                }
            }
            corners.clear();
            for n in (0..self.nodes.len()).rev() {
                if n % 4096 == 0
                    && let Some(stop) = budget.stop()
                {
                    return Some(stop);
                }
                let node = self.nodes[n];
                if node.edges == NONE {
                    continue;
                }
                let mut best = f64::NEG_INFINITY;
                for a in 0..n_a {
                    let e = self.edges[node.edges as usize + a];
                    let mut up = 0.0;
                    for c in e.first..e.first + e.len {
                        up += self.child_up(c as usize);
                    }
                    best = best.max(e.reward + gamma * up);
                }
                if best >= node.up - 1e-12 * (1.0 + node.up.abs()) {
                    continue;
                }
                let x = node.x as usize;
                let value = best.max(node.lo);
                self.nodes[n].up = value;
                let (_, idx, p) = self.beliefs.get(n);
                if idx.len() == 1 {
                    corners.push((node.x, idx[0], value));
                } else if node.own != NONE {
                    self.upper.lower_point(x, node.own, value);
                } else {
                    if let Some(id) = self.upper.insert(x, idx, p, value) {
                        self.nodes[n].own = id;
                    }
                }
            }
            // Corners fall together, after the round: each fall rewrites x's offsets.
            corners.sort_unstable_by_key(|&(x, y, _)| (x, y));
            for group in corners.chunk_by(|a, b| a.0 == b.0) {
                let values: Vec<(u32, f64)> = group.iter().map(|&(_, y, v)| (y, v)).collect();
                self.upper.lower_corners(group[0].0 as usize, &values);
            }
        }
        self.stats.sweeps += 1;
        None
    }
}
