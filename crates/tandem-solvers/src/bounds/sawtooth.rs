//! The sawtooth upper bound (Hauskrecht 2000): corner values per state and, per observed part
//! x, a set of belief points with upper-bound values, interpolated at any belief.
//!
//! With corner values c (an upper bound on the value of each state known for certain) and
//! points (b_i, v_i) of x, the bound at a belief b of x is
//!
//! `V̄(b) = c·b + min(0, min_i (v_i - c·b_i) · min_{y ∈ supp b_i} b(y) / b_i(y))`.
//!
//! Why it is valid: with `r = min_y b(y) / b_i(y)`, `b = r b_i + (1 - r) b'` for a belief b',
//! and the optimal value is convex, so `V*(b) ≤ r v_i + (1 - r) c·b' = c·b + r (v_i - c·b_i)`.
//! Any corner values and points that are upper bounds give an upper bound, so points may be
//! dropped (pruning) and corners lowered at any time.
//!
//! Points carry serial numbers that only grow, so a caller can cache a bound at a belief and
//! later fold in just the points added since (the bound only decreases as points arrive).
//! Lowering the corner of a state y changes `c·b` and the offsets `v_i - c·b_i` of the points
//! with y in their support, but only where b(y) > 0 (elsewhere those points' ratio is 0), so
//! each x keeps a log of its lowered corners and a cache need start over only when one of
//! them lies in its belief's support.

use tandem_pomdp::{Belief, Momdp};

use crate::core::budget::{Budget, Every, Stop};
use crate::core::simplex::PackingLp;
use crate::core::sparse::sparse_of;

/// The interpolation by linear programming is used at beliefs with at most this many
/// non-zero entries (its program has a row per entry); the sawtooth elsewhere.
pub(crate) const LP_MAX_SUPPORT: usize = 16;

const NO_SET: u32 = u32::MAX;

/// The points of one observed part.
#[derive(Clone, Debug, Default)]
struct PointSet {
    /// Serial number of each point, increasing.
    ids: Vec<u32>,
    start: Vec<usize>,
    idx: Vec<u32>,
    p: Vec<f64>,
    /// The point's value.
    value: Vec<f64>,
    /// `value - c·b_i`, with the current corners.
    offset: Vec<f64>,
    next_id: u32,
    size_at_prune: usize,
    /// The points numbered below this were checked at the last complete pruning.
    checked_to: u32,
    /// For each hidden value y of x, the positions of the points whose most likely value is
    /// y, increasing. A point can lower the bound at b only if b(y) > 0 for its most likely
    /// y (its ratio is 0 otherwise), so a query visits only the buckets of b's support.
    buckets: Vec<Vec<u32>>,
    /// Each point's most likely hidden value and the inverse of its probability there.
    key: Vec<(u32, f64)>,
    /// The inverse of every stored probability (ratios multiply instead of dividing).
    inv: Vec<f64>,
}

impl PointSet {
    fn heap_bytes(&self) -> usize {
        use crate::core::memory::vec_bytes;
        vec_bytes(&self.ids)
            + vec_bytes(&self.start)
            + vec_bytes(&self.idx)
            + vec_bytes(&self.p)
            + vec_bytes(&self.value)
            + vec_bytes(&self.offset)
            + vec_bytes(&self.buckets)
            + self.buckets.iter().map(vec_bytes).sum::<usize>()
            + vec_bytes(&self.key)
            + vec_bytes(&self.inv)
    }

    fn new(len: usize) -> Self {
        PointSet {
            start: vec![0],
            buckets: vec![Vec::new(); len],
            ..PointSet::default()
        }
    }

    fn push(&mut self, id: u32, idx: &[u32], p: &[f64], value: f64, offset: f64) {
        let mut key = (idx[0], p[0]);
        for (&i, &q) in idx.iter().zip(p) {
            if q > key.1 {
                key = (i, q);
            }
        }
        self.buckets[key.0 as usize].push(self.ids.len() as u32);
        self.key.push((key.0, 1.0 / key.1));
        self.ids.push(id);
        self.idx.extend_from_slice(idx);
        self.p.extend_from_slice(p);
        self.inv.extend(p.iter().map(|q| 1.0 / q));
        self.start.push(self.idx.len());
        self.value.push(value);
        self.offset.push(offset);
    }

    /// The smallest `offset_k · ratio_k(b)` (or 0) over the points k numbered at least
    /// `from`, other than `skip`, for which `keep(k)`, with `dense` holding b; with the point
    /// that gives it: its serial number and ratio at b (`None` when no point lowers the
    /// corners' value).
    fn min_offset_arg(
        &self,
        idx: &[u32],
        dense: &[f64],
        from: u32,
        skip: Option<usize>,
        keep: impl Fn(usize) -> bool,
    ) -> (f64, Option<(u32, f64)>) {
        let mut best = 0.0f64;
        let mut arg = None;
        let first = self.ids.partition_point(|&id| id < from);
        let fresh = self.ids.len() - first;
        let mut visit = |k: usize, best: &mut f64| {
            if skip != Some(k)
                && keep(k)
                && let Some(ratio) = self.consider(k, dense, best)
            {
                arg = Some((self.ids[k], ratio));
            }
        };
        if fresh <= 4 * idx.len() {
            // Few points to look at: visit them in order rather than bucket by bucket.
            for k in first..self.ids.len() {
                visit(k, &mut best);
            }
        } else {
            for &y in idx {
                for k in self.bucket_from(y, first) {
                    visit(k, &mut best);
                }
            }
        }
        (best, arg)
    }

    /// The position of the point numbered `id`, if it is still stored.
    fn position(&self, id: u32) -> Option<usize> {
        self.ids.binary_search(&id).ok()
    }

    /// The points at positions `first` on in the bucket of hidden value `y` (the points
    /// whose most likely value is y), in order.
    #[inline]
    fn bucket_from(&self, y: u32, first: usize) -> impl Iterator<Item = usize> + '_ {
        let bucket = &self.buckets[y as usize];
        let begin = if first == 0 {
            0
        } else {
            bucket.partition_point(|&k| (k as usize) < first)
        };
        bucket[begin..].iter().map(|&k| k as usize)
    }

    /// Lowers `best` to point k's `offset · ratio(b)` if that is smaller (`dense` holds b),
    /// returning the ratio when it does.
    #[inline]
    fn consider(&self, k: usize, dense: &[f64], best: &mut f64) -> Option<f64> {
        let offset = self.offset[k];
        if offset >= *best {
            return None;
        }
        // `offset · ratio < best` needs `ratio > best / offset`; the ratio only falls as the
        // point's entries are scanned, so stop as soon as it is down to that.
        let limit = *best / offset;
        let (y, inv_y) = self.key[k];
        let mut ratio = dense[y as usize] * inv_y;
        if ratio <= limit {
            return None;
        }
        let r = self.start[k]..self.start[k + 1];
        for (&i, &inv) in self.idx[r.clone()].iter().zip(&self.inv[r]) {
            let q = dense[i as usize] * inv;
            if q < ratio {
                ratio = q;
                if ratio <= limit {
                    return None;
                }
            }
        }
        *best = offset * ratio;
        Some(ratio)
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn point(&self, k: usize) -> (&[u32], &[f64]) {
        let r = self.start[k]..self.start[k + 1];
        (&self.idx[r.clone()], &self.p[r])
    }
}

/// Corner values and belief points, per observed part.
#[derive(Clone, Debug)]
pub struct Sawtooth {
    observed_start: Vec<usize>,
    corners: Vec<f64>,
    /// For each x, the hidden values whose corner was lowered, in order.
    lowered: Vec<Vec<u32>>,
    slot: Vec<u32>,
    sets: Vec<PointSet>,
}

impl Sawtooth {
    /// The heap bytes of the points stored (the corners are fixed).
    pub fn heap_bytes(&self) -> usize {
        use crate::core::memory::vec_bytes;
        vec_bytes(&self.lowered)
            + self.lowered.iter().map(vec_bytes).sum::<usize>()
            + vec_bytes(&self.sets)
            + self.sets.iter().map(PointSet::heap_bytes).sum::<usize>()
    }

    /// A bound with these corner values (one per state of `model`) and no point.
    ///
    /// # Panics
    /// If there is not one corner value per state.
    pub fn new(model: &Momdp, corners: Vec<f64>) -> Self {
        assert_eq!(
            corners.len(),
            model.num_states(),
            "one corner value per state"
        );
        Sawtooth {
            observed_start: model.observed_starts().to_vec(),
            corners,
            lowered: vec![Vec::new(); model.num_observed()],
            slot: vec![NO_SET; model.num_observed()],
            sets: Vec::new(),
        }
    }

    /// A bound whose corners are `max_a Q(s, a)` of an upper-bound table (FIB's, say),
    /// indexed `s * actions + a`.
    pub fn from_q(model: &Momdp, q: &[f64]) -> Self {
        let n_a = model.num_actions();
        let corners = q
            .chunks_exact(n_a)
            .map(|row| row.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect();
        Sawtooth::new(model, corners)
    }

    /// The corner value of state `s`.
    pub fn corner(&self, s: usize) -> f64 {
        self.corners[s]
    }

    /// The number of points of observed part `x`.
    pub fn points(&self, x: usize) -> usize {
        match self.slot[x] {
            NO_SET => 0,
            k => self.sets[k as usize].len(),
        }
    }

    /// The number of points over every observed part.
    pub fn total_points(&self) -> usize {
        self.sets.iter().map(PointSet::len).sum()
    }

    /// The bound at `belief`.
    pub fn value(&self, belief: &Belief) -> f64 {
        let (idx, p) = sparse_of(belief.probs());
        let mut dense = vec![0.0; belief.probs().len()];
        self.value_from(belief.observed(), &idx, &p, 0, &mut dense)
    }

    /// Adds the point (`belief`, `value`): a belief certain of one state lowers that corner
    /// instead. Returns whether the bound changed (a value not below the bound at the belief
    /// changes nothing and is not stored).
    pub fn add(&mut self, belief: &Belief, value: f64) -> bool {
        let (idx, p) = sparse_of(belief.probs());
        let mut dense = vec![0.0; belief.probs().len()];
        if value >= self.value_from(belief.observed(), &idx, &p, 0, &mut dense) {
            return false;
        }
        self.insert(belief.observed(), &idx, &p, value);
        true
    }

    /// x's epoch: the number of times a corner of x was lowered.
    #[inline]
    pub(crate) fn epoch(&self, x: usize) -> u32 {
        self.lowered[x].len() as u32
    }

    /// Whether a corner lowered since epoch `since` of x is in the support `idx` (sorted).
    #[inline]
    pub(crate) fn corners_lowered_in(&self, x: usize, since: u32, idx: &[u32]) -> bool {
        self.lowered[x][since as usize..]
            .iter()
            .any(|y| idx.binary_search(y).is_ok())
    }

    /// The serial number the next point of x will get.
    #[inline]
    pub(crate) fn next_id(&self, x: usize) -> u32 {
        match self.slot[x] {
            NO_SET => 0,
            k => self.sets[k as usize].next_id,
        }
    }

    /// `c·b` for a sparse belief of x.
    #[inline]
    pub(crate) fn corner_value(&self, x: usize, idx: &[u32], p: &[f64]) -> f64 {
        let c = &self.corners[self.observed_start[x]..];
        let mut acc = 0.0;
        for (&i, &q) in idx.iter().zip(p) {
            acc += q * c[i as usize];
        }
        acc
    }

    /// The bound at the sparse belief (`idx`, `p`) of x from the corners and the points with
    /// serial number at least `from` only. `dense` is scratch of at least x's hidden length,
    /// all zeros, and is left all zeros.
    pub(crate) fn value_from(
        &self,
        x: usize,
        idx: &[u32],
        p: &[f64],
        from: u32,
        dense: &mut [f64],
    ) -> f64 {
        let base = self.corner_value(x, idx, p);
        base + self.min_offset_arg_from(x, idx, p, from, dense).0
    }

    /// `min(0, min_i offset_i · ratio_i(b))` over the points of x numbered at least `from`,
    /// with the point that gives it: its serial number and its ratio at b, so that
    /// `c·b + ratio · offset(point)` follows the point's value and the corners as they fall
    /// ([`Sawtooth::offset_of`]). `dense` as for [`Sawtooth::value_from`].
    pub(crate) fn min_offset_arg_from(
        &self,
        x: usize,
        idx: &[u32],
        p: &[f64],
        from: u32,
        dense: &mut [f64],
    ) -> (f64, Option<(u32, f64)>) {
        let set = match self.slot[x] {
            NO_SET => return (0.0, None),
            k => &self.sets[k as usize],
        };
        if set.ids.last().is_none_or(|&last| last < from) {
            return (0.0, None);
        }
        for (&i, &q) in idx.iter().zip(p) {
            dense[i as usize] = q;
        }
        let best = set.min_offset_arg(idx, dense, from, None, |_| true);
        for &i in idx {
            dense[i as usize] = 0.0;
        }
        best
    }

    /// The offset `v - c·b_i` of x's point numbered `id`, with the current corners, if the
    /// point is still stored.
    #[inline]
    pub(crate) fn offset_of(&self, x: usize, id: u32) -> Option<f64> {
        match self.slot[x] {
            NO_SET => None,
            k => {
                let set = &self.sets[k as usize];
                set.position(id).map(|j| set.offset[j])
            }
        }
    }

    /// Lowers the value of x's point numbered `id` to `value` (a new upper bound at its
    /// belief), if it is still stored and the value is lower. Bounds cached from it before
    /// do not see the change; those that keep the point and ratio they were computed from
    /// do, through [`Sawtooth::offset_of`].
    pub(crate) fn lower_point(&mut self, x: usize, id: u32, value: f64) {
        if let NO_SET = self.slot[x] {
            return;
        }
        let set = &mut self.sets[self.slot[x] as usize];
        if let Some(j) = set.position(id)
            && value < set.value[j]
        {
            set.offset[j] -= set.value[j] - value;
            set.value[j] = value;
        }
    }

    /// The points of x that can lower the bound at the sparse belief (`idx`, `p`), those whose
    /// support lies within b's and whose value is below the corners' there, numbered at
    /// least `from`: calls `each(position)` for each. `dense` holds b.
    fn within(set: &PointSet, idx: &[u32], dense: &[f64], from: u32, mut each: impl FnMut(usize)) {
        let first = set.ids.partition_point(|&id| id < from);
        // A point's support lies within b's only if its most likely value does, so the
        // buckets of b's support hold every candidate, each once.
        for &y in idx {
            for k in set.bucket_from(y, first) {
                if set.offset[k] < 0.0 {
                    let r = set.start[k]..set.start[k + 1];
                    if set.idx[r].iter().all(|&i| dense[i as usize] > 0.0) {
                        each(k);
                    }
                }
            }
        }
    }

    /// Whether a point of x numbered at least `from` can lower the bound at the sparse belief
    /// (`idx`, `p`). `dense` as for [`Sawtooth::value_from`].
    pub(crate) fn any_within_from(
        &self,
        x: usize,
        idx: &[u32],
        p: &[f64],
        from: u32,
        dense: &mut [f64],
    ) -> bool {
        let set = match self.slot[x] {
            NO_SET => return false,
            k => &self.sets[k as usize],
        };
        if set.ids.last().is_none_or(|&last| last < from) {
            return false;
        }
        for (&i, &q) in idx.iter().zip(p) {
            dense[i as usize] = q;
        }
        let mut any = false;
        Self::within(set, idx, dense, from, |_| any = true);
        for &i in idx {
            dense[i as usize] = 0.0;
        }
        any
    }

    /// The bound at the sparse belief (`idx`, `p`) of x by linear programming (Poupart, Kim
    /// & Kim 2011): the lowest value at b of a convex combination of x's points and corners
    /// that averages to b,
    /// `c·b + min Σ_i λ_i (v_i - c·b_i) subject to Σ_i λ_i b_i ≤ b, λ ≥ 0`,
    /// the corners taking up the rest (the slack). Only points whose support lies within b's
    /// can take part, so the program has a row per non-zero entry of b. It is never above the
    /// sawtooth's bound (which takes one point at a time), and any feasible λ gives an upper
    /// bound by convexity, so a solve that stops before its optimum is still one. `dense` as
    /// for [`Sawtooth::value_from`]; `lp` is the program's scratch.
    pub(crate) fn lp_value(
        &self,
        x: usize,
        idx: &[u32],
        p: &[f64],
        dense: &mut [f64],
        lp: &mut PackingLp,
    ) -> f64 {
        let base = self.corner_value(x, idx, p);
        let set = match self.slot[x] {
            NO_SET => return base,
            k => &self.sets[k as usize],
        };
        for (&i, &q) in idx.iter().zip(p) {
            dense[i as usize] = q;
        }
        lp.reset(p);
        let mut single = 0.0f64;
        Self::within(set, idx, dense, 0, |k| {
            let _ = set.consider(k, dense, &mut single);
            let r = set.start[k]..set.start[k + 1];
            let rows = set.idx[r.clone()].iter().map(|i| {
                idx.binary_search(i)
                    .expect("the point's support lies within the belief's")
            });
            lp.variable(-set.offset[k], rows.zip(set.p[r].iter().copied()));
        });
        for &i in idx {
            dense[i as usize] = 0.0;
        }
        let offset = if lp.variables() > 1 {
            single.min(-lp.solve())
        } else {
            single
        };
        base + offset
    }

    /// Stores the point (b, v) of x, or lowers the corner when b is certain of one state. The
    /// caller checked that v improves on the bound at b. Returns the point's serial number
    /// (`None` for a corner).
    pub(crate) fn insert(&mut self, x: usize, idx: &[u32], p: &[f64], value: f64) -> Option<u32> {
        if idx.len() == 1 {
            self.lower_corners(x, &[(idx[0], value)]);
            return None;
        }
        if self.slot[x] == NO_SET {
            self.slot[x] = self.sets.len() as u32;
            let len = self.observed_start[x + 1] - self.observed_start[x];
            self.sets.push(PointSet::new(len));
        }
        let offset = value - self.corner_value(x, idx, p);
        let set = &mut self.sets[self.slot[x] as usize];
        let id = set.next_id;
        set.next_id += 1;
        set.push(id, idx, p, value, offset);
        Some(id)
    }

    /// Lowers the corners of x's hidden values `y` to the values given (where lower), then
    /// brings the points' offsets up to date once.
    pub(crate) fn lower_corners(&mut self, x: usize, values: &[(u32, f64)]) {
        let mut any = false;
        for &(y, value) in values {
            let s = self.observed_start[x] + y as usize;
            if value < self.corners[s] {
                self.corners[s] = value;
                self.lowered[x].push(y);
                any = true;
            }
        }
        if any {
            self.refresh_offsets(x);
        }
    }

    fn refresh_offsets(&mut self, x: usize) {
        if self.slot[x] == NO_SET {
            return;
        }
        let k = self.slot[x] as usize;
        let mut set = std::mem::take(&mut self.sets[k]);
        for j in 0..set.len() {
            let (idx, p) = set.point(j);
            set.offset[j] = set.value[j] - self.corner_value(x, idx, p);
        }
        self.sets[k] = set;
    }

    /// Whether x's points have grown by more than `growth` (a fraction) since they were last
    /// pruned, and number more than `floor`.
    pub(crate) fn wants_pruning(&self, x: usize, growth: f64, floor: usize) -> bool {
        match self.slot[x] {
            NO_SET => false,
            k => {
                let set = &self.sets[k as usize];
                set.len() > floor && set.len() as f64 > (1.0 + growth) * set.size_at_prune as f64
            }
        }
    }

    /// Drops the points of x whose value another kept point (and the corners) already gives
    /// at their belief, within `tolerance`. `dense` as for [`Sawtooth::value_from`]. Returns
    /// how many were dropped, and the budget's stop if it said stop first.
    ///
    /// Only what may have changed since the last pruning is looked at: a point is stored only
    /// below what the points before it give at its belief, so it is checked against the
    /// points after it only, and a point that was there at the last pruning (and checked
    /// then against those before the next one) against the points stored since. (A point
    /// that a lowered value or corner would now imply may stay: dropping a point is only
    /// ever to save time, never needed for a bound, and a full scan of every point against
    /// every other took two thirds of a minute of TagAvoid.) Asks `budget` every 256
    /// points; told to stop, it drops what it found so far (a bound with fewer points is
    /// still a bound) and checks the rest at the next pruning.
    pub(crate) fn prune(
        &mut self,
        x: usize,
        tolerance: f64,
        dense: &mut [f64],
        budget: &Budget,
    ) -> (usize, Option<Stop>) {
        if self.slot[x] == NO_SET {
            return (0, None);
        }
        let k = self.slot[x] as usize;
        let set = std::mem::take(&mut self.sets[k]);
        let n = set.len();
        let mut keep = vec![true; n];
        let mut every = Every::new(256);
        let mut stopped = None;
        let newest = set.ids.last().copied().unwrap_or(0);
        for j in 0..n {
            if let Some(stop) = every.stop(budget) {
                stopped = Some(stop);
                break;
            }
            let from = (set.ids[j] + 1).max(set.checked_to);
            if from > newest {
                continue;
            }
            let (idx, p) = set.point(j);
            for (&i, &q) in idx.iter().zip(p) {
                dense[i as usize] = q;
            }
            let base = self.corner_value(x, idx, p);
            let (others, _) = set.min_offset_arg(idx, dense, from, None, |k| keep[k]);
            for &i in idx {
                dense[i as usize] = 0.0;
            }
            if base + others <= set.value[j] + tolerance {
                keep[j] = false;
            }
        }
        let dropped = keep.iter().filter(|&&k| !k).count();
        let mut out = if dropped > 0 {
            let mut out = PointSet::new(set.buckets.len());
            out.next_id = set.next_id;
            out.checked_to = set.checked_to;
            for j in (0..n).filter(|&j| keep[j]) {
                let (idx, p) = set.point(j);
                out.push(set.ids[j], idx, p, set.value[j], set.offset[j]);
            }
            out
        } else {
            set
        };
        if stopped.is_none() {
            out.checked_to = out.next_id;
        }
        out.size_at_prune = out.len();
        self.sets[k] = out;
        (dropped, stopped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_pomdp::{Names, PomdpBuilder};

    fn two_states() -> Momdp {
        let mut b = PomdpBuilder::new(Names::Count(2), Names::Count(1), Names::Count(1), 0.5);
        b.transition(0, 0, 0, 1.0).transition(1, 0, 1, 1.0);
        b.initial(0, 1.0);
        b.build().unwrap()
    }

    /// Corners 10 and 20 and a point at (0.5, 0.5) of value 12, 3 below the corners' line
    /// there: the model, the bound and the point's belief.
    fn corners_and_a_point_at_the_middle() -> (Momdp, Sawtooth, Belief) {
        let model = two_states();
        let mut st = Sawtooth::new(&model, vec![10.0, 20.0]);
        let mid = Belief::new(&model, 0, vec![0.5, 0.5]).unwrap();
        assert!(st.add(&mid, 12.0));
        (model, st, mid)
    }

    #[test]
    fn the_interpolation_is_the_corners_lowered_by_the_tightest_point() {
        // At (0.75, 0.25): 12.5 on the corners' line, ratio min(0.75/0.5, 0.25/0.5) = 0.5, so
        // 12.5 - 1.5 = 11.
        let (model, mut st, mid) = corners_and_a_point_at_the_middle();
        assert!((st.value(&mid) - 12.0).abs() < 1e-12);
        let b = Belief::new(&model, 0, vec![0.75, 0.25]).unwrap();
        assert!((st.value(&b) - 11.0).abs() < 1e-12);
        // A corner belief is the corner value, untouched by the point.
        let corner = Belief::new(&model, 0, vec![1.0, 0.0]).unwrap();
        assert!((st.value(&corner) - 10.0).abs() < 1e-12);
        // A point above the bound changes nothing; a certain belief lowers its corner.
        assert!(!st.add(&b, 11.5));
        assert!(st.add(&corner, 8.0));
        assert_eq!(st.corner(0), 8.0);
        // Offsets follow the new corner: the line at mid is 14, the point 2 below it.
        assert!((st.value(&mid) - 12.0).abs() < 1e-12);
        // At (0.75, 0.25) the line gives 11 and the point 0.5 · 2 less.
        assert!((st.value(&b) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn pruning_drops_points_the_others_already_imply() {
        let model = two_states();
        let mut st = Sawtooth::new(&model, vec![10.0, 10.0]);
        let mid = Belief::new(&model, 0, vec![0.5, 0.5]).unwrap();
        let near = Belief::new(&model, 0, vec![0.6, 0.4]).unwrap();
        assert!(st.add(&near, 9.0));
        assert!(st.add(&mid, 5.0));
        // The point at mid implies 10 - 5 · min(0.6/0.5, 0.4/0.5) = 6 at `near`, below 9.
        let mut dense = vec![0.0; 2];
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &Budget::unlimited()),
            (1, None)
        );
        assert_eq!(st.points(0), 1);
        assert!((st.value(&near) - 6.0).abs() < 1e-12);
        assert!((st.value(&mid) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_pruning_checks_the_points_stored_since_the_last_and_stops_when_told() {
        let model = two_states();
        let mut st = Sawtooth::new(&model, vec![10.0, 10.0]);
        let mid = Belief::new(&model, 0, vec![0.5, 0.5]).unwrap();
        let near = Belief::new(&model, 0, vec![0.6, 0.4]).unwrap();
        assert!(st.add(&near, 9.0));
        assert!(st.add(&mid, 5.0));
        let mut dense = vec![0.0; 2];
        // Told to stop, it drops nothing, whether the deadline passed or Ctrl-C was pressed.
        let expired = Budget::unlimited().with_deadline(std::time::Instant::now());
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &expired),
            (0, Some(Stop::TimeLimit))
        );
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
        let interrupted = Budget::unlimited().with_interrupt(flag);
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &interrupted),
            (0, Some(Stop::Interrupted))
        );
        assert_eq!(st.points(0), 2);
        // The point at mid, stored after the one at `near`, implies it (6 there, below 9).
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &Budget::unlimited()),
            (1, None)
        );
        // A point stored since, at (0.55, 0.45) with value 2 (below the 5.5 that mid's
        // point gives there), implies mid's: 10 - 8 · min(0.5/0.55, 0.5/0.45) ≈ 2.73 ≤ 5.
        let close = Belief::new(&model, 0, vec![0.55, 0.45]).unwrap();
        assert!(st.add(&close, 2.0));
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &Budget::unlimited()),
            (1, None)
        );
        assert_eq!(st.points(0), 1);
        assert!((st.value(&mid) - (10.0 - 8.0 * 0.5 / 0.55)).abs() < 1e-12);
        // Nothing stored since: nothing to drop.
        assert_eq!(
            st.prune(0, 1e-12, &mut dense, &Budget::unlimited()),
            (0, None)
        );
    }

    #[test]
    fn a_bound_follows_the_point_it_came_from_as_the_point_and_the_corners_fall() {
        // At b = (0.75, 0.25) the point's ratio is 0.5: 12.5 - 1.5 = 11, from point 0.
        let (model, mut st, mid) = corners_and_a_point_at_the_middle();
        let (idx, p) = (vec![0u32, 1], vec![0.75, 0.25]);
        let mut dense = vec![0.0; 2];
        let (offset, arg) = st.min_offset_arg_from(0, &idx, &p, 0, &mut dense);
        assert_eq!(arg, Some((0, 0.5)));
        assert!((st.corner_value(0, &idx, &p) + offset - 11.0).abs() < 1e-12);
        // The point falls to 10: its offset is now -5, and c·b + 0.5 · (-5) = 10 at b.
        st.lower_point(0, 0, 10.0);
        assert_eq!(st.offset_of(0, 0), Some(-5.0));
        assert!((st.value(&mid) - 10.0).abs() < 1e-12);
        // A higher value changes nothing; an unknown point has no offset.
        st.lower_point(0, 0, 11.0);
        assert_eq!(st.offset_of(0, 0), Some(-5.0));
        assert_eq!(st.offset_of(0, 7), None);
        // Both corners fall together, by 2 and 4: the line at mid is 12, the point 2 below;
        // at b the line gives 10 and the point 0.5 · 2 less.
        st.lower_corners(0, &[(0, 8.0), (1, 16.0)]);
        assert_eq!((st.corner(0), st.corner(1)), (8.0, 16.0));
        assert_eq!(st.offset_of(0, 0), Some(-2.0));
        let b = Belief::new(&model, 0, vec![0.75, 0.25]).unwrap();
        assert!((st.value(&b) - 9.0).abs() < 1e-12);
        assert_eq!(st.epoch(0), 2, "two corners were lowered");
    }

    fn three_states() -> Momdp {
        let mut b = PomdpBuilder::new(Names::Count(3), Names::Count(1), Names::Count(1), 0.5);
        for s in 0..3 {
            b.transition(s, 0, s, 1.0);
        }
        b.initial(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn linear_programming_combines_points_that_the_sawtooth_takes_one_at_a_time() {
        // Corners 10 each; points (1/2, 1/2, 0) and (0, 1/2, 1/2) at 6, each 4 below the
        // corners. At b = (1/4, 1/2, 1/4), their average, the sawtooth takes half of one
        // point (ratio min(0.25/0.5, 0.5/0.5)): 10 - 2 = 8. The program takes half of each:
        // 10 - 2 - 2 = 6, the value convexity allows and no lower.
        let model = three_states();
        let mut st = Sawtooth::new(&model, vec![10.0; 3]);
        assert!(st.add(&Belief::new(&model, 0, vec![0.5, 0.5, 0.0]).unwrap(), 6.0));
        assert!(st.add(&Belief::new(&model, 0, vec![0.0, 0.5, 0.5]).unwrap(), 6.0));
        let b = Belief::new(&model, 0, vec![0.25, 0.5, 0.25]).unwrap();
        assert!((st.value(&b) - 8.0).abs() < 1e-12);
        let (idx, p) = sparse_of(b.probs());
        let (mut dense, mut lp) = (vec![0.0; 3], PackingLp::default());
        assert!((st.lp_value(0, &idx, &p, &mut dense, &mut lp) - 6.0).abs() < 1e-12);
        assert!(
            dense.iter().all(|&v| v == 0.0),
            "the scratch is left zeroed"
        );
        // A point whose support reaches beyond the belief's takes no part: at (1/2, 1/2, 0)
        // only the first point does, and the bound is its value.
        let edge = [0u32, 1];
        let v = st.lp_value(0, &edge, &[0.5, 0.5], &mut dense, &mut lp);
        assert!((v - 6.0).abs() < 1e-12, "{v}");
        // At a corner only the corner counts.
        assert_eq!(st.lp_value(0, &[2], &[1.0], &mut dense, &mut lp), 10.0);
        // The points new since a serial number that can take part at a belief.
        assert!(st.any_within_from(0, &idx, &p, 1, &mut dense));
        assert!(!st.any_within_from(0, &edge, &[0.5, 0.5], 1, &mut dense));
        assert!(!st.any_within_from(0, &idx, &p, 2, &mut dense));
    }
}
