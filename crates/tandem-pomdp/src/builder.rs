//! Building models entry by entry: [`PomdpBuilder`] for hand-written models, and the
//! last-value-wins entry table that the `.pomdp` parser shares with it.

use crate::error::ModelError;
use crate::model::{Momdp, MomdpParts, Names, SparseRows};

/// Probability entries given one at a time, where a later value for the same (row, column)
/// replaces an earlier one, and a whole row can be cleared (set to all zeros) at a point in
/// the sequence. Turned into sorted sparse rows at the end in O(n log n).
#[derive(Debug, Default)]
pub(crate) struct RowEntries {
    rows: usize,
    /// (row, column, sequence number, value).
    items: Vec<(u64, u32, u32, f64)>,
    /// For each row, the sequence number of its last clearing; entries before it are gone.
    cleared: Vec<u32>,
    seq: u32,
}

impl RowEntries {
    pub(crate) fn new(rows: usize) -> Self {
        RowEntries {
            rows,
            items: Vec::new(),
            cleared: vec![0; rows],
            seq: 1,
        }
    }

    /// Starts a new statement: entries and clears made until the next call share a sequence
    /// number, so that a statement's clear does not remove its own entries.
    pub(crate) fn next_statement(&mut self) {
        self.seq = self.seq.saturating_add(1);
    }

    /// The number of the last statement that gave row `row` an entry or cleared it, if any;
    /// the entries must have been sorted by [`RowEntries::sorted_rows`].
    pub(crate) fn last_statement(&self, row: usize) -> Option<u32> {
        let row = row as u64;
        let lo = self.items.partition_point(|e| e.0 < row);
        let hi = lo + self.items[lo..].partition_point(|e| e.0 == row);
        let given = self.items[lo..hi].iter().map(|e| e.2).max();
        let cleared = Some(self.cleared[row as usize]).filter(|&c| c > 0);
        given.max(cleared)
    }

    #[inline]
    pub(crate) fn set(&mut self, row: usize, col: u32, value: f64) {
        self.items.push((row as u64, col, self.seq, value));
    }

    #[inline]
    pub(crate) fn clear_row(&mut self, row: usize) {
        self.cleared[row] = self.seq;
    }

    /// The final rows: for each (row, column) the last value given after the row's last
    /// clearing, zeros dropped, columns increasing.
    pub(crate) fn into_rows(mut self) -> SparseRows {
        self.sorted_rows()
    }

    /// [`RowEntries::into_rows`], keeping the entries (sorted) for
    /// [`RowEntries::last_statement`].
    pub(crate) fn sorted_rows(&mut self) -> SparseRows {
        let already_sorted = self
            .items
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1));
        if !already_sorted {
            self.items
                .sort_unstable_by_key(|&(r, c, seq, _)| (r, c, seq));
        }
        let mut out = SparseRows::with_capacity(self.rows, self.items.len());
        let mut row = 0usize;
        let n = self.items.len();
        let mut i = 0;
        while i < n {
            let (r, c, _, _) = self.items[i];
            // The last entry for (r, c) is the one with the largest sequence number.
            let mut j = i;
            while j + 1 < n && self.items[j + 1].0 == r && self.items[j + 1].1 == c {
                j += 1;
            }
            let (_, _, seq, value) = self.items[j];
            let r = r as usize;
            while row < r {
                out.end_row();
                row += 1;
            }
            if seq >= self.cleared[r] && value != 0.0 {
                out.push(c, value);
            }
            i = j + 1;
        }
        while row < self.rows {
            out.end_row();
            row += 1;
        }
        out
    }
}

/// Builds a model from individual entries. Values not given are 0; a value given twice
/// keeps the last.
///
/// ```
/// use tandem_pomdp::{Names, PomdpBuilder};
/// let mut b = PomdpBuilder::new(Names::Count(2), Names::Count(1), Names::Count(1), 0.9);
/// b.transition(0, 0, 1, 1.0).transition(1, 0, 1, 1.0);
/// b.reward(0, 0, 1.0).initial(0, 1.0);
/// let m = b.build().unwrap();
/// assert_eq!(m.successors(0, 0), (&[1u32][..], &[1.0][..]));
/// ```
#[derive(Debug)]
pub struct PomdpBuilder {
    discount: f64,
    states: Names,
    actions: Names,
    observations: Names,
    observed: Names,
    observed_start: Vec<usize>,
    transitions: RowEntries,
    observation_rows: RowEntries,
    rewards: Vec<f64>,
    initial: Vec<(u32, f64)>,
    out_of_range: bool,
    any_observation: bool,
}

impl PomdpBuilder {
    /// A plain POMDP (a single observed part) with these sets and discount.
    pub fn new(states: Names, actions: Names, observations: Names, discount: f64) -> Self {
        let (n_s, n_a) = (states.len(), actions.len());
        PomdpBuilder {
            discount,
            observed: Names::Count(1),
            observed_start: vec![0, n_s],
            transitions: RowEntries::new(n_s * n_a),
            observation_rows: RowEntries::new(n_s * n_a),
            rewards: vec![0.0; n_s * n_a],
            initial: Vec::new(),
            states,
            actions,
            observations,
            out_of_range: false,
            any_observation: false,
        }
    }

    /// Makes it a mixed-observability model: `starts` gives the first state of each
    /// observed part (and ends with the number of states).
    pub fn observed_parts(mut self, observed: Names, starts: Vec<usize>) -> Self {
        self.observed = observed;
        self.observed_start = starts;
        self
    }

    fn in_range(&mut self, s: usize, a: usize) -> bool {
        let ok = s < self.states.len() && a < self.actions.len();
        self.out_of_range |= !ok;
        ok
    }

    /// Sets T(s, a, s') = p.
    pub fn transition(&mut self, s: usize, a: usize, next: usize, p: f64) -> &mut Self {
        if self.in_range(s, a) && next < self.states.len() {
            self.transitions.next_statement();
            self.transitions
                .set(s * self.actions.len() + a, next as u32, p);
        } else {
            self.out_of_range = true;
        }
        self
    }

    /// Sets O(a, s', z) = p.
    pub fn observation(&mut self, a: usize, next: usize, z: usize, p: f64) -> &mut Self {
        if self.in_range(next, a) && z < self.observations.len() {
            self.any_observation = true;
            self.observation_rows.next_statement();
            self.observation_rows
                .set(next * self.actions.len() + a, z as u32, p);
        } else {
            self.out_of_range = true;
        }
        self
    }

    /// Sets R(s, a) = r.
    pub fn reward(&mut self, s: usize, a: usize, r: f64) -> &mut Self {
        if self.in_range(s, a) {
            self.rewards[s * self.actions.len() + a] = r;
        }
        self
    }

    /// Sets the initial probability of state s.
    pub fn initial(&mut self, s: usize, p: f64) -> &mut Self {
        if s < self.states.len() {
            self.initial.push((s as u32, p));
        } else {
            self.out_of_range = true;
        }
        self
    }

    /// Checks and builds the model. With a single observation, observation entries may be
    /// left out (the observation then has probability 1 everywhere).
    pub fn build(self) -> Result<Momdp, ModelError> {
        let observation_rows = if self.observations.len() == 1 && !self.any_observation {
            SparseRows::new()
        } else {
            self.observation_rows.into_rows()
        };
        if self.out_of_range {
            return Err(ModelError::Shape {
                what: "an entry names a state, action or observation out of range",
            });
        }
        // The last value given for a state wins: a stable sort keeps them in order.
        let mut initial = self.initial;
        initial.sort_by_key(|&(s, _)| s);
        let mut dedup: Vec<(u32, f64)> = Vec::with_capacity(initial.len());
        for (s, p) in initial {
            match dedup.last_mut() {
                Some(last) if last.0 == s => last.1 = p,
                _ => dedup.push((s, p)),
            }
        }
        Momdp::from_parts(MomdpParts {
            discount: self.discount,
            states: self.states,
            actions: self.actions,
            observations: self.observations,
            observed: self.observed,
            observed_start: self.observed_start,
            transitions: self.transitions.into_rows(),
            observation_rows,
            rewards: self.rewards,
            initial: dedup,
        })
    }
}
