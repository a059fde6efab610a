//! Pruning: vectors best at none of an observed part's expanded beliefs, and sawtooth points
//! the others imply.

use super::SarsopStyleSearch;
use crate::bounds::alpha_set::VectorId;
use crate::core::budget::{Budget, Every, Stop};

/// Vectors or points of an observed part are only pruned once they number more than this.
const PRUNE_FLOOR: usize = 16;

impl SarsopStyleSearch<'_> {
    /// Prunes the vectors and points of the observed parts the last backups touched, where
    /// they have grown enough. Asks `budget` every 1,024 nodes brought up to date for the
    /// vectors and every 256 points checked (a pruning of TagAvoid's 30,000 points took
    /// seconds); told to stop, it keeps what it has not yet decided on (every vector and
    /// point is a bound) and returns the stop.
    pub(super) fn prune_touched(&mut self, budget: &Budget) -> Option<Stop> {
        let mut touched = std::mem::take(&mut self.touched);
        touched.sort_unstable();
        touched.dedup();
        let mut stopped = None;
        let mut every = Every::new(1024);
        'parts: for &x in &touched {
            let x = x as usize;
            if self
                .lower
                .wants_pruning(x, self.config.prune_growth, PRUNE_FLOOR)
            {
                let nodes = self
                    .expanded_of
                    .get(&(x as u32))
                    .cloned()
                    .unwrap_or_default();
                let mut keep: Vec<VectorId> = Vec::with_capacity(nodes.len());
                for &n in &nodes {
                    if let Some(stop) = every.stop(budget) {
                        stopped = Some(stop);
                        break 'parts;
                    }
                    self.refresh_lower(n);
                    keep.push(self.nodes[n as usize].lo_id);
                }
                keep.sort_unstable();
                keep.dedup();
                self.lower.retain(x, |id| keep.binary_search(&id).is_ok());
            }
            if self
                .upper
                .wants_pruning(x, self.config.prune_growth, PRUNE_FLOOR)
            {
                let (_, stop) = self.upper.prune(x, 1e-12, &mut self.dense, budget);
                if stop.is_some() {
                    stopped = stop;
                    break;
                }
            }
        }
        self.touched = touched;
        stopped
    }
}
