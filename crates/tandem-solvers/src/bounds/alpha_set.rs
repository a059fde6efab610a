//! Lower-bound alpha vectors kept per observed part x, over x's hidden values, starting from
//! the best blind policy's vectors.
//!
//! Every observed part starts with the blind vectors (one per action, read from one shared
//! table, numbered 0..actions); a set of its own is made for x only when a vector is added
//! there. Vectors carry serial numbers that only grow, so callers can cache the best vector
//! at a belief and later scan only the vectors added since. A vector is removed only when a
//! newer one dominates it pointwise or when pruning finds it best at no belief that matters;
//! each removal is counted, so a cache can tell that its vector may be gone.
//!
//! Every vector here is the value of a conditional plan (the blind vectors of repeating one
//! action; a backed-up vector of one action followed by the plans of the vectors it was built
//! from), so each is a lower bound on the optimal value everywhere, and so is any subset.

use std::sync::Arc;

use tandem_pomdp::{AlphaVectors, Momdp};

use crate::core::branches::Dynamics;
use crate::core::sparse::sparse_dot;

/// A vector's serial number within its observed part.
pub(crate) type VectorId = u32;

/// Vectors per block of the transposed copy that dot products read.
const LANES: usize = 8;

const NO_SET: u32 = u32::MAX;

/// The vectors of one observed part.
///
/// Removed vectors are only marked dead (and skipped) until a quarter of the slots are dead,
/// then the set is compacted: removal is frequent (a new vector often dominates the one it
/// improves on) and compacting every time would copy the whole set.
#[derive(Clone, Debug, Default)]
pub(crate) struct VectorSet {
    len: usize,
    ids: Vec<VectorId>,
    actions: Vec<u32>,
    values: Vec<f64>,
    /// The sum of each vector's values (its value at the uniform belief, times the length).
    sums: Vec<f64>,
    dead: Vec<bool>,
    dead_count: usize,
    /// The live position with the largest sum (the default vector), if any is live.
    default: Option<usize>,
    next_id: VectorId,
    removals: u32,
    size_at_prune: usize,
    /// The vectors again, transposed in blocks of [`LANES`]: block j holds vectors
    /// `j * LANES..` as `len` rows of `LANES` values, so that the values of one hidden value
    /// in `LANES` vectors are adjacent and a sparse belief's dot products with all of them
    /// run over contiguous rows (the same products, in the same order, as one at a time).
    blocks: Vec<f64>,
}

impl VectorSet {
    /// Live vectors.
    fn count(&self) -> usize {
        self.ids.len() - self.dead_count
    }

    fn heap_bytes(&self) -> usize {
        use crate::core::memory::vec_bytes;
        vec_bytes(&self.ids)
            + vec_bytes(&self.actions)
            + vec_bytes(&self.values)
            + vec_bytes(&self.sums)
            + vec_bytes(&self.dead)
            + vec_bytes(&self.blocks)
    }

    fn vector(&self, k: usize) -> &[f64] {
        &self.values[k * self.len..(k + 1) * self.len]
    }

    /// The live positions.
    fn live(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.ids.len()).filter(|&k| !self.dead[k])
    }

    fn push(&mut self, id: VectorId, action: u32, values: &[f64]) {
        let k = self.ids.len();
        self.ids.push(id);
        self.actions.push(action);
        self.values.extend_from_slice(values);
        let sum = values.iter().sum();
        self.sums.push(sum);
        self.dead.push(false);
        if self.default.is_none_or(|d| sum > self.sums[d]) {
            self.default = Some(k);
        }
        self.place_in_block(k);
    }

    /// Copies vector k into its block of the transposed copy.
    fn place_in_block(&mut self, k: usize) {
        let (block, lane) = (k / LANES, k % LANES);
        if lane == 0 {
            self.blocks.resize((block + 1) * self.len * LANES, 0.0);
        }
        let base = block * self.len * LANES;
        for y in 0..self.len {
            self.blocks[base + y * LANES + lane] = self.values[k * self.len + y];
        }
    }

    /// The best live vector at the sparse belief (`idx`, `p`) among positions `begin..`, the
    /// first on a tie.
    fn best_in(&self, idx: &[u32], p: &[f64], begin: usize) -> Option<(VectorId, f64)> {
        let count = self.ids.len();
        let mut best: Option<(VectorId, f64)> = None;
        if count - begin.min(count) < LANES {
            // Too few to fill a block: one at a time (the same sums either way).
            for k in begin..count {
                if !self.dead[k] {
                    let v = sparse_dot(idx, p, self.vector(k));
                    if best.is_none_or(|(_, b)| v > b) {
                        best = Some((self.ids[k], v));
                    }
                }
            }
            return best;
        }
        let mut block = begin / LANES;
        while block * LANES < count {
            let base = block * self.len * LANES;
            let (rows, _) = self.blocks[base..base + self.len * LANES].as_chunks::<LANES>();
            let mut acc = [0.0f64; LANES];
            for (&i, &q) in idx.iter().zip(p) {
                let row = &rows[i as usize];
                for (a, v) in acc.iter_mut().zip(row) {
                    *a += q * v;
                }
            }
            for (lane, &v) in acc.iter().enumerate() {
                let k = block * LANES + lane;
                if k >= begin && k < count && !self.dead[k] && best.is_none_or(|(_, b)| v > b) {
                    best = Some((self.ids[k], v));
                }
            }
            block += 1;
        }
        best
    }

    /// The position of live vector `id`.
    fn position(&self, id: VectorId) -> Option<usize> {
        self.ids.binary_search(&id).ok().filter(|&k| !self.dead[k])
    }

    /// Marks the vectors at `positions` dead, then compacts if a quarter of the slots are.
    fn remove(&mut self, positions: impl IntoIterator<Item = usize>) {
        let mut any = false;
        for k in positions {
            if !self.dead[k] {
                self.dead[k] = true;
                self.dead_count += 1;
                any = true;
            }
        }
        if !any {
            return;
        }
        self.removals = self.removals.wrapping_add(1);
        if 4 * self.dead_count > self.ids.len() {
            self.compact();
        } else if self.default.is_some_and(|d| self.dead[d]) {
            self.default = self.best_sum();
        }
    }

    fn best_sum(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for k in self.live() {
            if best.is_none_or(|b| self.sums[k] > self.sums[b]) {
                best = Some(k);
            }
        }
        best
    }

    /// Drops the dead slots.
    fn compact(&mut self) {
        let mut out = 0;
        for k in 0..self.ids.len() {
            if !self.dead[k] {
                if out != k {
                    self.ids[out] = self.ids[k];
                    self.actions[out] = self.actions[k];
                    self.sums[out] = self.sums[k];
                    self.values
                        .copy_within(k * self.len..(k + 1) * self.len, out * self.len);
                }
                out += 1;
            }
        }
        self.ids.truncate(out);
        self.actions.truncate(out);
        self.sums.truncate(out);
        self.values.truncate(out * self.len);
        self.dead.clear();
        self.dead.resize(out, false);
        self.dead_count = 0;
        self.blocks.clear();
        for k in 0..out {
            self.place_in_block(k);
        }
        self.default = self.best_sum();
    }
}

/// The lower bound: the starting vectors everywhere (the blind ones, and where given the
/// observed-part policies'), and sets of their own where vectors were added.
#[derive(Clone, Debug)]
pub(crate) struct AlphaSet {
    /// The starting vectors of every x: one per action (the blind ones, numbered by their
    /// action), then the observed-part policies', if any (numbered from `n_a` on).
    seeds: usize,
    n_a: usize,
    n_s: usize,
    discount: f64,
    observed_start: Vec<usize>,
    /// Starting vector k's value in state s at `k * states + s` (shared by copies).
    blind: Arc<[f64]>,
    /// The observed-part policies' actions, policy p's at x at `p * observed parts + x`
    /// (empty without policies).
    policies: Arc<[u32]>,
    /// For each x, the starting vector with the best value at the uniform belief.
    blind_default: Arc<[u32]>,
    slot: Vec<u32>,
    sets: Vec<VectorSet>,
}

impl AlphaSet {
    /// The heap bytes of the sets of their own (the blind table is fixed and shared).
    pub fn heap_bytes(&self) -> usize {
        crate::core::memory::vec_bytes(&self.sets)
            + self.sets.iter().map(VectorSet::heap_bytes).sum::<usize>()
    }

    /// The blind bound from a table indexed `s * actions + a`.
    pub fn new(model: &Momdp, table: &[f64]) -> Self {
        Self::with_policies(model, table, &[])
    }

    /// The blind bound from a table indexed `s * actions + a`, and the vectors of
    /// observed-part policies (`actions` per x, `values` per state) beside the blind ones,
    /// numbered after them in the order given.
    pub fn with_policies(model: &Momdp, table: &[f64], policies: &[(&[u32], &[f64])]) -> Self {
        let (n_s, n_a) = (model.num_states(), model.num_actions());
        let seeds = n_a + policies.len();
        let mut blind = vec![0.0; n_s * seeds];
        for s in 0..n_s {
            for a in 0..n_a {
                blind[a * n_s + s] = table[s * n_a + a];
            }
        }
        for (k, (_, values)) in policies.iter().enumerate() {
            blind[(n_a + k) * n_s..(n_a + k + 1) * n_s].copy_from_slice(values);
        }
        let policy_actions: Vec<u32> = policies
            .iter()
            .flat_map(|(actions, _)| actions.iter().copied())
            .collect();
        let blind_default: Vec<u32> = (0..model.num_observed())
            .map(|x| {
                let r = model.states_of(x);
                let sums: Vec<f64> = (0..seeds)
                    .map(|k| blind[k * n_s + r.start..k * n_s + r.end].iter().sum())
                    .collect();
                tandem_pomdp::first_best(&sums).unwrap_or(0) as u32
            })
            .collect();
        AlphaSet {
            seeds,
            n_a,
            n_s,
            discount: model.discount(),
            observed_start: model.observed_starts().to_vec(),
            blind: blind.into(),
            policies: policy_actions.into(),
            blind_default: blind_default.into(),
            slot: vec![NO_SET; model.num_observed()],
            sets: Vec::new(),
        }
    }

    /// The same starting vectors and no set of any observed part's own.
    pub fn blind_only(&self) -> AlphaSet {
        AlphaSet {
            seeds: self.seeds,
            n_a: self.n_a,
            n_s: self.n_s,
            discount: self.discount,
            observed_start: self.observed_start.clone(),
            blind: Arc::clone(&self.blind),
            policies: self.policies.clone(),
            blind_default: Arc::clone(&self.blind_default),
            slot: vec![NO_SET; self.slot.len()],
            sets: Vec::new(),
        }
    }

    /// The action of starting vector `k` at x.
    #[inline]
    fn seed_action(&self, x: usize, k: usize) -> usize {
        if k < self.n_a {
            k
        } else {
            self.policies[(k - self.n_a) * self.slot.len() + x] as usize
        }
    }

    /// Starting vector `k` of x.
    #[inline]
    fn seed(&self, x: usize, k: usize) -> &[f64] {
        let r = self.observed_start[x]..self.observed_start[x + 1];
        &self.blind[k * self.n_s + r.start..k * self.n_s + r.end]
    }

    #[inline]
    fn set(&self, x: usize) -> Option<&VectorSet> {
        match self.slot[x] {
            NO_SET => None,
            k => Some(&self.sets[k as usize]),
        }
    }

    #[inline]
    fn hidden_len(&self, x: usize) -> usize {
        self.observed_start[x + 1] - self.observed_start[x]
    }

    /// The number of vectors of x.
    pub fn count(&self, x: usize) -> usize {
        self.set(x).map_or(self.seeds, VectorSet::count)
    }

    /// The number of vectors over every observed part that has a set of its own.
    pub fn stored(&self) -> usize {
        self.sets.iter().map(VectorSet::count).sum()
    }

    /// The serial number the next vector of x will get.
    #[inline]
    pub fn next_id(&self, x: usize) -> VectorId {
        self.set(x).map_or(self.seeds as VectorId, |s| s.next_id)
    }

    /// How many times vectors of x were removed.
    #[inline]
    pub fn removals(&self, x: usize) -> u32 {
        self.set(x).map_or(0, |s| s.removals)
    }

    /// Whether vector `id` of x still exists.
    pub fn contains(&self, x: usize, id: VectorId) -> bool {
        match self.set(x) {
            None => (id as usize) < self.seeds,
            Some(s) => s.position(id).is_some(),
        }
    }

    /// Vector `id` of x: its action and values.
    #[inline]
    pub fn vector(&self, x: usize, id: VectorId) -> (usize, &[f64]) {
        match self.set(x) {
            None => (self.seed_action(x, id as usize), self.seed(x, id as usize)),
            Some(s) => {
                let k = s.position(id).expect("a vector id of this set");
                (s.actions[k] as usize, s.vector(k))
            }
        }
    }

    /// The vector of x best at the uniform belief (used for outcomes a backup cannot reach
    /// from its belief).
    #[inline]
    pub fn default_id(&self, x: usize) -> VectorId {
        match self.set(x).and_then(|s| s.default.map(|k| s.ids[k])) {
            Some(id) => id,
            None => self.blind_default[x],
        }
    }

    /// The best vector of x at the sparse belief (`idx`, `p`) among those numbered at least
    /// `from`, with its value; the first on a tie. `None` if there is none.
    pub fn best_from(
        &self,
        x: usize,
        idx: &[u32],
        p: &[f64],
        from: VectorId,
    ) -> Option<(VectorId, f64)> {
        let mut best: Option<(VectorId, f64)> = None;
        match self.set(x) {
            None => {
                for k in from as usize..self.seeds {
                    let v = sparse_dot(idx, p, self.seed(x, k));
                    if best.is_none_or(|(_, b)| v > b) {
                        best = Some((k as VectorId, v));
                    }
                }
            }
            Some(s) => {
                let begin = s.ids.partition_point(|&id| id < from);
                best = s.best_in(idx, p, begin);
            }
        }
        best
    }

    /// Makes a set of its own for x, holding the starting vectors (`with_blind`) or nothing.
    fn materialise(&mut self, x: usize, with_blind: bool) -> &mut VectorSet {
        if self.slot[x] == NO_SET {
            let len = self.hidden_len(x);
            let mut set = VectorSet {
                len,
                next_id: self.seeds as VectorId,
                ..VectorSet::default()
            };
            if with_blind {
                for k in 0..self.seeds {
                    set.push(
                        k as VectorId,
                        self.seed_action(x, k) as u32,
                        self.seed(x, k),
                    );
                }
            }
            set.size_at_prune = set.count();
            self.slot[x] = self.sets.len() as u32;
            self.sets.push(set);
        }
        &mut self.sets[self.slot[x] as usize]
    }

    /// Replaces x's vectors by none (point-based value iteration then adds the new ones).
    pub fn clear(&mut self, x: usize) {
        let set = self.materialise(x, false);
        let all: Vec<usize> = set.live().collect();
        set.remove(all);
        set.compact();
    }

    /// Adds a vector to x, unless an existing one is at least as large everywhere; removes
    /// the existing vectors it is at least as large as everywhere. Returns its id, or `None`
    /// when it was not added.
    pub fn insert(&mut self, x: usize, action: usize, values: &[f64]) -> Option<VectorId> {
        let set = self.materialise(x, true);
        debug_assert_eq!(values.len(), set.len);
        let mut dominated: Vec<usize> = Vec::new();
        for k in set.live() {
            // One pass for both directions, stopping once neither can hold.
            let (mut above, mut below) = (true, true);
            for (o, v) in set.vector(k).iter().zip(values) {
                above &= o >= v;
                below &= o <= v;
                if !above && !below {
                    break;
                }
            }
            if above {
                return None;
            }
            if below {
                dominated.push(k);
            }
        }
        set.remove(dominated);
        let id = set.next_id;
        set.next_id += 1;
        set.push(id, action as u32, values);
        Some(id)
    }

    /// Whether x's set has grown by more than `growth` (a fraction) since it was last pruned,
    /// and holds more than `floor` vectors.
    pub fn wants_pruning(&self, x: usize, growth: f64, floor: usize) -> bool {
        self.set(x).is_some_and(|s| {
            s.count() > floor && s.count() as f64 > (1.0 + growth) * s.size_at_prune as f64
        })
    }

    /// Keeps the vectors of x whose id satisfies `keep`; returns how many were removed.
    pub fn retain(&mut self, x: usize, keep: impl Fn(VectorId) -> bool) -> usize {
        let Some(k) = (self.slot[x] != NO_SET).then_some(self.slot[x] as usize) else {
            return 0;
        };
        let set = &mut self.sets[k];
        let before = set.count();
        let gone: Vec<usize> = set.live().filter(|&k| !keep(set.ids[k])).collect();
        set.remove(gone);
        set.compact();
        set.size_at_prune = set.count();
        before - set.count()
    }

    /// Every vector of x, as (id, action, values).
    pub fn vectors(&self, x: usize) -> Vec<(VectorId, usize, &[f64])> {
        match self.set(x) {
            None => (0..self.seeds as VectorId)
                .map(|id| {
                    let (a, v) = self.vector(x, id);
                    (id, a, v)
                })
                .collect(),
            Some(s) => s
                .live()
                .map(|k| (s.ids[k], s.actions[k] as usize, s.vector(k)))
                .collect(),
        }
    }

    /// The vectors as a policy's alpha vectors.
    pub fn to_alpha_vectors(&self, model: &Momdp) -> AlphaVectors {
        AlphaVectors::from_fn(model, |x, push| {
            for (_, a, v) in self.vectors(x) {
                push(a, v);
            }
        })
    }

    /// The backed-up vector of action `a` at x: for each hidden value y of x,
    /// `R((x, y), a) + γ Σ T · O · α_(x', z)(s')`, where α_(x', z) is vector `ids[k]` of x'
    /// for the outcome `keys[k] = (x', z)` (sorted), and x''s default vector for outcomes not
    /// listed (those the belief backed up at cannot reach).
    pub fn backup_vector(
        &self,
        d: &Dynamics<'_>,
        x: usize,
        a: usize,
        keys: &[(u32, u32)],
        ids: &[VectorId],
        out: &mut Vec<f64>,
    ) {
        out.clear();
        let states = self.observed_start[x]..self.observed_start[x + 1];
        for s in states {
            let row = d.row(s, a);
            let mut acc = 0.0;
            let mut i = row.start;
            while i < row.end {
                let key = d.group(i);
                let xn = key.0 as usize;
                let id = match keys.binary_search(&key) {
                    Ok(k) => ids[k],
                    Err(_) => self.default_id(xn),
                };
                let (_, v) = self.vector(xn, id);
                let mut part = 0.0;
                while i < row.end && d.group(i) == key {
                    let e = d.entry(i);
                    part += e.prob * v[d.local(e.next as usize)];
                    i += 1;
                }
                acc += part;
            }
            out.push(d.model.reward(s, a) + self.discount * acc);
        }
    }
}
