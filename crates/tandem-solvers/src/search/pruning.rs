//! Pruning: vectors best at none of an observed part's expanded beliefs, and sawtooth points
//! the others imply.

use super::SarsopStyleSearch;
use crate::bounds::alpha_set::VectorId;

/// Vectors or points of an observed part are only pruned once they number more than this.
const PRUNE_FLOOR: usize = 16;

impl SarsopStyleSearch<'_> {
    /// Prunes the vectors and points of the observed parts the last backups touched, where
    /// they have grown enough.
    pub(super) fn prune_touched(&mut self) {
        let mut touched = std::mem::take(&mut self.touched);
        touched.sort_unstable();
        touched.dedup();
        for &x in &touched {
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
                self.upper.prune(x, 1e-12, &mut self.dense);
            }
        }
        self.touched = touched;
    }
}
