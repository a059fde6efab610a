//! One trial: the descent from b0 (or a corner) along the upper bound's best action and the
//! outcome of largest weighted excess gap, and the backups on the way back.

use tandem_pomdp::first_best;

use super::SarsopStyleSearch;
use super::node::{NONE, Tail};
use crate::core::budget::{Budget, Stop};
use crate::core::sparse::sparse_dot;

impl SarsopStyleSearch<'_> {
    /// One trial: sample a path, then back up along it; `Err` with the reason when the budget
    /// said stop during the descent or the backups (the rest of the path is then left
    /// without backups; every bound it holds is still a bound). Pruning and sweeps told to
    /// stop end early too, and the trial counts: its backups are done.
    pub(super) fn trial(&mut self, budget: &Budget) -> Result<(), Stop> {
        let gamma = self.d.model.discount();
        let (lo0, up0) = self.bounds();
        self.set_tail_mass(lo0, up0);
        let epsilon = self.config.trial_fraction
            * (up0 - lo0).max(0.0)
            * 0.5f64.powi(self.stalled.min(60) as i32);
        // The virtual root over the initial beliefs: pick the one with the largest weighted
        // gap, and give it the targets that would move the whole to L0 and L0 + ε.
        let mut pick = 0;
        let mut best = f64::NEG_INFINITY;
        for (i, &(w, r)) in self.roots.iter().enumerate() {
            let node = &self.nodes[r as usize];
            let score = w * (node.up - node.lo);
            if score > best {
                best = score;
                pick = i;
            }
        }
        let (w, root) = self.roots[pick];
        let (mut rest_lo, mut rest_up) = (0.0, 0.0);
        for (i, &(wj, r)) in self.roots.iter().enumerate() {
            if i != pick {
                rest_lo += wj * self.nodes[r as usize].lo;
                rest_up += wj * self.nodes[r as usize].up;
            }
        }
        let mut target_lo = (lo0 - rest_lo) / w;
        let mut target_up = (lo0 + epsilon - rest_up) / w;
        let mut node = root;
        let mut threshold = epsilon;
        // Or from a corner, with the targets SARSOP gives a root: its own gap times the
        // trial fraction.
        let corner = self.pick_corner();
        if let Some((_, c, _, gap)) = corner {
            self.stats.corner_trials += 1;
            node = c;
            threshold = self.config.trial_fraction * gap;
            target_lo = self.nodes[c as usize].lo;
            target_up = target_lo + threshold;
        }
        self.path.clear();
        for _ in 0..self.config.max_depth {
            if let Some(stop) = budget.stop() {
                return Err(stop);
            }
            self.expand(node);
            self.q_values(node);
            self.refresh_lower(node);
            self.refresh_upper(node);
            let q_lo_max = self.q_lo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let q_up_max = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // The backed-up upper value is a valid bound at this belief: keep it in the node
            // (the sawtooth point is added on the way back, for nodes on the path).
            let n = &mut self.nodes[node as usize];
            n.up = n.up.min(q_up_max).max(n.lo);
            let (v_lo, v_up) = (n.lo, n.up);
            if v_up - v_lo <= self.config.kappa * threshold
                || (v_up <= target_lo && v_up <= target_up.max(v_lo + threshold))
            {
                break;
            }
            let l_prime = target_lo.max(q_lo_max);
            let u_prime = target_up.max(q_lo_max + threshold);
            let a = first_best(&self.q_up).unwrap_or(0);
            let e = self.edges[self.nodes[node as usize].edges as usize + a];
            let next_threshold = threshold / gamma;
            let mut pick = e.first;
            let mut best = f64::NEG_INFINITY;
            for c in e.first..e.first + e.len {
                let child = self.children[c as usize];
                let cn = &self.nodes[child.node as usize];
                let score = child.prob * (cn.up - cn.lo - next_threshold);
                if score > best {
                    best = score;
                    pick = c;
                }
            }
            let (mut lt, mut ut) = ((l_prime - e.reward) / gamma, (u_prime - e.reward) / gamma);
            for c in e.first..e.first + e.len {
                if c != pick {
                    lt -= self.child_lo(c as usize);
                    ut -= self.child_up(c as usize);
                }
            }
            let chosen = self.children[pick as usize];
            // Targets at the posterior, turned into targets at the chosen node's belief.
            let tail = self
                .tails
                .get(pick as usize)
                .copied()
                .unwrap_or(Tail::WHOLE);
            self.path.push(node);
            target_lo = (lt / chosen.prob - tail.lo_tail) / tail.keep;
            target_up = (ut / chosen.prob - tail.up) / tail.keep;
            node = chosen.node;
            threshold = next_threshold;
        }
        self.touched.clear();
        if let Some(stop) = self.back_up_path(budget) {
            return Err(stop);
        }
        self.prune_touched(budget);
        if let Some((i, c, before, gap)) = corner {
            let after = self.nodes[c as usize].up;
            let trial = self.stats.trials;
            if let Some(corners) = &mut self.corners {
                corners.record(i, trial, before, gap, after);
            }
        }
        self.sweep_if_due(budget);
        // Vectors and points added deeper down may also tighten the bounds at the roots.
        for i in 0..self.roots.len() {
            let r = self.roots[i].1;
            self.refresh_lower(r);
            self.refresh_upper(r);
        }
        // A trial that improved nothing anywhere would repeat itself forever: halve ε for
        // the next one until one does improve something.
        if self.touched.is_empty() {
            self.stalled += 1;
        } else {
            self.stalled = 0;
        }
        self.stats.trials += 1;
        Ok(())
    }

    /// Backs up the trial's path, deepest first, asking `budget` before each backup (one on
    /// a large flat model costs milliseconds, a vector over every state, and a path can be
    /// hundreds deep); told to stop, it leaves the rest of the path as it is and returns
    /// the stop.
    pub(super) fn back_up_path(&mut self, budget: &Budget) -> Option<Stop> {
        let path = std::mem::take(&mut self.path);
        let mut stopped = None;
        for &n in path.iter().rev() {
            stopped = budget.stop();
            if stopped.is_some() {
                break;
            }
            self.backup(n);
        }
        self.path = path;
        stopped
    }

    /// Backs both bounds up at expanded node n.
    pub(super) fn backup(&mut self, n: u32) {
        self.q_values(n);
        self.refresh_lower(n);
        self.refresh_upper(n);
        self.stats.backups += 1;
        let node = self.nodes[n as usize];
        let x = node.x as usize;
        // The upper bound: a sawtooth point (or a corner) at b.
        let q_up_max = self.q_up.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if q_up_max < node.up - 1e-12 * (1.0 + node.up.abs()) {
            let (_, idx, p) = self.beliefs.get(n as usize);
            let value = q_up_max.max(node.lo);
            // The node's earlier point falls too, for the bounds that follow it.
            if node.own != NONE {
                self.upper.lower_point(x, node.own, value);
            }
            let own = self.upper.insert(x, idx, p, value);
            let node = &mut self.nodes[n as usize];
            node.up = value;
            if let Some(id) = own {
                node.own = id;
            }
            self.touched.push(x as u32);
        }
        // The lower bound: a new vector for the best action by the lower bound.
        let a = first_best(&self.q_lo).unwrap_or(0);
        if self.q_lo[a] > node.lo + 1e-12 * (1.0 + node.lo.abs()) {
            let e = self.edges[node.edges as usize + a];
            self.keys.clear();
            self.ids.clear();
            for c in e.first..e.first + e.len {
                let child = self.children[c as usize];
                let cn = &self.nodes[child.node as usize];
                self.keys.push((cn.x, child.observation));
                self.ids.push(cn.lo_id);
            }
            let mut vector = std::mem::take(&mut self.vector);
            self.lower
                .backup_vector(&self.d, x, a, &self.keys, &self.ids, &mut vector);
            let (_, idx, p) = self.beliefs.get(n as usize);
            let value = sparse_dot(idx, p, &vector);
            if value > node.lo
                && let Some(id) = self.lower.insert(x, a, &vector)
            {
                let node = &mut self.nodes[n as usize];
                node.lo = value;
                node.lo_id = id;
                node.up = node.up.max(value);
                self.touched.push(x as u32);
            }
            self.vector = vector;
        }
        // Keep the node's removal count current: its own vector is the newest.
        let removals = self.lower.removals(x);
        self.nodes[n as usize].lo_removals = removals;
    }

    /// The corner this trial starts from, if it is a corner trial: its index, node, upper
    /// bound and gap (the unwaiting corner of largest gap, the first on a tie).
    pub(super) fn pick_corner(&mut self) -> Option<(usize, u32, f64, f64)> {
        let trial = self.stats.trials;
        let mut corners = self.corners.take()?;
        let mut best = None;
        if trial >= corners.next {
            for (i, &c) in corners.nodes.iter().enumerate() {
                if corners.wait[i] > trial {
                    continue;
                }
                self.refresh_lower(c);
                self.refresh_upper(c);
                let node = &self.nodes[c as usize];
                let gap = node.up - node.lo;
                if gap > 0.0 && best.is_none_or(|(_, _, _, g)| gap > g) {
                    best = Some((i, c, node.up, gap));
                }
            }
        }
        if best.is_none() && trial >= corners.next {
            // Every corner waits: try again after a period.
            corners.next = trial + corners.period;
        }
        self.corners = Some(corners);
        best
    }
}
