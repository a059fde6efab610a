//! A node's bounds kept current: the lower bound with the vectors added (or removed) since it
//! was last looked at, the upper bound with the points added and corners lowered since, and
//! the Q-values of an expanded node from its children.

use super::SarsopStyleSearch;
use super::node::NONE;
use super::settings::UpperBound;
use crate::bounds::sawtooth::LP_MAX_SUPPORT;
use crate::core::sparse::sparse_dot;

impl SarsopStyleSearch<'_> {
    /// The FIB value of a sparse belief of x.
    pub(super) fn fib_value(&self, x: usize, idx: &[u32], p: &[f64]) -> f64 {
        let n_a = self.d.num_actions();
        let first = self.d.model.states_of(x).start;
        let mut best = f64::NEG_INFINITY;
        for a in 0..n_a {
            let mut v = 0.0;
            for (&i, &q) in idx.iter().zip(p) {
                v += q * self.fib[(first + i as usize) * n_a + a];
            }
            best = best.max(v);
        }
        best
    }

    /// Whether the upper bound at a belief of `support` non-zero entries is interpolated by
    /// linear programming.
    #[inline]
    pub(super) fn by_lp(&self, support: usize) -> bool {
        self.config.upper == UpperBound::Lp && support <= LP_MAX_SUPPORT
    }

    /// Brings node n's lower bound up to date with the vectors of its x.
    pub(super) fn refresh_lower(&mut self, n: u32) {
        let node = self.nodes[n as usize];
        let x = node.x as usize;
        let removals = self.lower.removals(x);
        let next = self.lower.next_id(x);
        if node.lo_removals == removals && node.lo_checked == next {
            return;
        }
        let (_, idx, p) = self.beliefs.get(n as usize);
        let mut node = node;
        if node.lo_removals != removals && !self.lower.contains(x, node.lo_id) {
            let (id, v) = self
                .lower
                .best_from(x, idx, p, 0)
                .expect("every observed part has a vector");
            node.lo_id = id;
            node.lo = v;
        } else if let Some((id, v)) = self.lower.best_from(x, idx, p, node.lo_checked)
            && v > node.lo
        {
            node.lo_id = id;
            node.lo = v;
        }
        node.lo_checked = next;
        node.lo_removals = removals;
        self.nodes[n as usize] = node;
    }

    /// `c·b + ratio · (v_i - c·b_i)` with the current corners and point `via`'s current value
    /// (the corners alone if the point is gone or `via` is `NONE`): an upper bound at b,
    /// since b = ratio · b_i + Σ_y (b(y) - ratio · b_i(y)) e_y with non-negative weights.
    pub(super) fn followed(&self, x: usize, idx: &[u32], p: &[f64], via: u32, ratio: f64) -> f64 {
        let base = self.upper.corner_value(x, idx, p);
        match via {
            NONE => base,
            id => base + self.upper.offset_of(x, id).map_or(0.0, |o| ratio * o),
        }
    }

    /// Brings node n's upper bound up to date with the points and corners of its x.
    pub(super) fn refresh_upper(&mut self, n: u32) {
        let node = self.nodes[n as usize];
        let x = node.x as usize;
        let epoch = self.upper.epoch(x);
        let next = self.upper.next_id(x);
        if node.up_epoch == epoch && node.up_checked == next {
            return;
        }
        let (_, idx, p) = self.beliefs.get(n as usize);
        let lowered =
            node.up_epoch != epoch && self.upper.corners_lowered_in(x, node.up_epoch, idx);
        let v = if self.by_lp(idx.len()) {
            // The program's optimum moves with any point that can take part in it, so it is
            // solved again, over every point, when one has arrived (or a corner fell).
            if lowered
                || self
                    .upper
                    .any_within_from(x, idx, p, node.up_checked, &mut self.dense)
            {
                self.fib_value(x, idx, p).min(self.upper.lp_value(
                    x,
                    idx,
                    p,
                    &mut self.dense,
                    &mut self.lp,
                ))
            } else {
                f64::INFINITY
            }
        } else {
            // The points new since the last look; where corners in b's support fell, the
            // bound follows its point and the new corners (a point that was not the best
            // under the old corners may be now: the price of not scanning them all again).
            let base = self.upper.corner_value(x, idx, p);
            let (offset, arg) =
                self.upper
                    .min_offset_arg_from(x, idx, p, node.up_checked, &mut self.dense);
            let mut v = base + offset;
            if let Some((id, ratio)) = arg
                && v < node.up
            {
                let node = &mut self.nodes[n as usize];
                node.via = id;
                node.ratio = ratio;
            }
            if lowered {
                v = v.min(self.followed(x, idx, p, node.via, node.ratio));
            }
            v
        };
        let node = &mut self.nodes[n as usize];
        node.up = node.up.min(v).max(node.lo);
        node.up_checked = next;
        node.up_epoch = epoch;
    }

    /// The upper bound's share of child `c` in its action's value: its probability times an
    /// upper bound at its posterior.
    #[inline]
    pub(super) fn child_up(&self, c: usize) -> f64 {
        let child = self.children[c];
        let up = self.nodes[child.node as usize].up;
        match self.tails.get(c) {
            Some(t) => child.prob * (t.keep * up + t.up),
            None => child.prob * up,
        }
    }

    /// The lower bound's share of child `c` in its action's value: its probability times a
    /// lower bound at its posterior (its node's where the posterior was kept whole), as last
    /// refreshed.
    #[inline]
    pub(super) fn child_lo(&self, c: usize) -> f64 {
        let child = self.children[c];
        match self.tails.get(c) {
            Some(t) if t.len > 0 => child.prob * t.lo,
            _ => child.prob * self.nodes[child.node as usize].lo,
        }
    }

    /// Brings child `c`'s lower bound up to date: its node's, and where its posterior left a
    /// tail, the node's vector α at the posterior itself, `keep · α·b_node + Σ_tail b(y) α(y)`
    /// (a lower bound there, as every vector is everywhere), recomputed when the node's
    /// vector changes.
    pub(super) fn refresh_child_lower(&mut self, c: usize) {
        let node = self.children[c].node;
        self.refresh_lower(node);
        let Some(&t) = self.tails.get(c).filter(|t| t.len > 0) else {
            return;
        };
        let n = self.nodes[node as usize];
        if t.lo_id == n.lo_id && t.lo > f64::NEG_INFINITY {
            return;
        }
        let tail = t.first as usize..(t.first + t.len) as usize;
        let alpha = self.lower.vector(n.x as usize, n.lo_id).1;
        let lo_tail = sparse_dot(&self.tail_idx[tail.clone()], &self.tail_p[tail], alpha);
        let t = &mut self.tails[c];
        t.lo_id = n.lo_id;
        t.lo_tail = lo_tail;
        t.lo = t.keep * n.lo + lo_tail;
    }

    /// Q̲(b, a) and Q̄(b, a) of every action at expanded node n, into `q_lo` and `q_up`, with
    /// the children brought up to date.
    pub(super) fn q_values(&mut self, n: u32) {
        let gamma = self.d.model.discount();
        let first_edge = self.nodes[n as usize].edges as usize;
        let lazy = self.corner_model();
        for a in 0..self.d.num_actions() {
            let e = self.edges[first_edge + a];
            let (mut lo, mut up) = (0.0, 0.0);
            for c in e.first..e.first + e.len {
                let child = self.children[c as usize];
                self.refresh_child_lower(c as usize);
                if !lazy {
                    self.refresh_upper(child.node);
                    self.refreshed += 1;
                }
                lo += self.child_lo(c as usize);
                up += self.child_up(c as usize);
            }
            self.q_lo[a] = e.reward + gamma * lo;
            self.q_up[a] = e.reward + gamma * up;
        }
        if !lazy {
            return;
        }
        // The children's upper bounds only fall when refreshed, so an action whose value
        // from the bounds as they stand is already below the best refreshed one cannot
        // become the best: refresh action by action, the highest first, until the next is.
        let mut order = std::mem::take(&mut self.order);
        order.clear();
        order.extend(0..self.d.num_actions());
        let q_up = &self.q_up;
        order.sort_by(|&a, &b| q_up[b].total_cmp(&q_up[a]).then(a.cmp(&b)));
        let mut best = f64::NEG_INFINITY;
        for &a in &order {
            if self.q_up[a] < best {
                break;
            }
            let e = self.edges[first_edge + a];
            let mut up = 0.0;
            for c in e.first..e.first + e.len {
                self.refresh_upper(self.children[c as usize].node);
                self.refreshed += 1;
                up += self.child_up(c as usize);
            }
            self.q_up[a] = e.reward + gamma * up;
            best = best.max(self.q_up[a]);
        }
        self.order = order;
    }
}
