//! The sparse mixed-observability POMDP (`Momdp`) every solver works on.
//!
//! A state is a pair (x, y): x is observed, y is hidden. States are numbered densely so that
//! the states of one x are consecutive: state `s` of x has the local hidden index
//! `s - first_state(x)`. A plain POMDP is the case with a single x.
//!
//! Transitions are stored in compressed sparse rows, one row per (s, a) at index
//! `s * actions + a`, each listing successors (s', p) in increasing s'. Observations are stored
//! the same way per (s', a) over z, except when there is a single observation, which then has
//! probability 1 everywhere and is not stored at all.

use std::fmt;

use crate::error::{ModelError, Place};

/// How far a probability row may stray from 1 before it is an error (the `.pomdp` format's
/// own tolerance). Rows within it are renormalised.
pub const ROW_TOLERANCE: f64 = 1e-5;

/// The largest discounted value a model may have: values above it would lose all
/// precision, and sums of them overflow ([`Momdp::check_value_scale`]).
pub const MAX_VALUE: f64 = 1e300;

/// Below this distance from 1 a row is left exactly as given, so that renormalising is
/// idempotent and a written model reads back bit for bit.
const RENORMALISE_ABOVE: f64 = 1e-12;

/// Whether a row of `n` non-zero entries summing to `sum` is renormalised: only when it is
/// farther from 1 than both [`RENORMALISE_ABOVE`] and the rounding its entries and their
/// sum can carry (2 n ε). Dividing by the sum leaves a row within that rounding, so a
/// renormalised row is never renormalised again, however long it is (a uniform start over
/// 71,670 states sums to 1 only within 7e-12, and read back it changed in the last bit).
fn needs_renormalising(sum: f64, n: usize) -> bool {
    (sum - 1.0).abs() > RENORMALISE_ABOVE.max(2.0 * n as f64 * f64::EPSILON)
}

/// Names of the members of one set (states, actions, observations or observed parts).
///
/// `Count` sets are referred to by index only, as in `states: 11`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Names {
    /// `n` anonymous members, named by their index.
    Count(usize),
    /// Members with names, in order.
    List(Vec<String>),
}

impl Names {
    /// The number of members.
    pub fn len(&self) -> usize {
        match self {
            Names::Count(n) => *n,
            Names::List(v) => v.len(),
        }
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of member `i`, or its index when members have no names.
    pub fn name(&self, i: usize) -> String {
        match self {
            Names::Count(_) => i.to_string(),
            Names::List(v) => v.get(i).cloned().unwrap_or_else(|| i.to_string()),
        }
    }

    /// The explicit names, if there are any.
    pub fn as_list(&self) -> Option<&[String]> {
        match self {
            Names::Count(_) => None,
            Names::List(v) => Some(v),
        }
    }

    /// The index of the member called `name` (a linear search: meant for user input).
    pub fn find(&self, name: &str) -> Option<usize> {
        match self {
            Names::Count(n) => name.parse::<usize>().ok().filter(|i| i < n),
            Names::List(v) => v.iter().position(|s| s == name),
        }
    }
}

/// Compressed sparse rows of probabilities: row `r` holds `cols[start[r]..start[r + 1]]`.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SparseRows {
    /// Row offsets, one more than the number of rows.
    pub start: Vec<usize>,
    /// Column of each entry, increasing within a row.
    pub cols: Vec<u32>,
    /// Probability of each entry.
    pub probs: Vec<f64>,
}

impl SparseRows {
    /// An empty table with no rows.
    pub fn new() -> Self {
        SparseRows {
            start: vec![0],
            cols: Vec::new(),
            probs: Vec::new(),
        }
    }

    /// A table with room for `rows` rows and `entries` entries.
    pub fn with_capacity(rows: usize, entries: usize) -> Self {
        let mut start = Vec::with_capacity(rows + 1);
        start.push(0);
        SparseRows {
            start,
            cols: Vec::with_capacity(entries),
            probs: Vec::with_capacity(entries),
        }
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.start.len() - 1
    }

    /// The number of stored entries.
    pub fn entries(&self) -> usize {
        self.cols.len()
    }

    /// Appends one entry to the row being built.
    #[inline]
    pub fn push(&mut self, col: u32, p: f64) {
        self.cols.push(col);
        self.probs.push(p);
    }

    /// Closes the row being built.
    #[inline]
    pub fn end_row(&mut self) {
        self.start.push(self.cols.len());
    }

    /// The columns and probabilities of row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.start[r], self.start[r + 1]);
        (&self.cols[a..b], &self.probs[a..b])
    }

    /// Bytes used by the table's arrays.
    pub fn bytes(&self) -> usize {
        self.start.len() * std::mem::size_of::<usize>()
            + self.cols.len() * std::mem::size_of::<u32>()
            + self.probs.len() * std::mem::size_of::<f64>()
    }
}

/// The raw parts of a [`Momdp`], checked by [`Momdp::from_parts`].
#[derive(Clone, Debug)]
pub struct MomdpParts {
    /// Discount factor γ in [0, 1].
    pub discount: f64,
    /// The states (x, y) in order; their count is the number of states.
    pub states: Names,
    /// The actions.
    pub actions: Names,
    /// The observations z (of the hidden part).
    pub observations: Names,
    /// The observed parts x.
    pub observed: Names,
    /// For each x, its first state; `observed.len() + 1` offsets ending with the state count.
    /// A plain POMDP has `[0, states]`.
    pub observed_start: Vec<usize>,
    /// Transition rows, one per (s, a) at `s * actions + a`, over s'.
    pub transitions: SparseRows,
    /// Observation rows, one per (s', a) at `s' * actions + a`, over z. Ignored (and may be
    /// empty) when there is a single observation.
    pub observation_rows: SparseRows,
    /// Immediate rewards R(s, a) at `s * actions + a`.
    pub rewards: Vec<f64>,
    /// The initial distribution as (state, probability) pairs.
    pub initial: Vec<(u32, f64)>,
}

/// A sparse, validated mixed-observability POMDP.
///
/// Invariants (established by [`Momdp::from_parts`]): every probability is finite and in
/// [0, 1], every transition and observation row sums to 1 within 1e-12 (rows within the
/// format's tolerance of 1e-5 were renormalised), the initial distribution likewise, every
/// reward is finite, and the discount is in [0, 1].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Momdp {
    discount: f64,
    states: Names,
    actions: Names,
    observations: Names,
    observed: Names,
    observed_start: Vec<usize>,
    /// The x of each state.
    observed_of: Vec<u32>,
    transitions: SparseRows,
    observation_rows: SparseRows,
    rewards: Vec<f64>,
    initial: Vec<(u32, f64)>,
}

impl Momdp {
    /// Checks the parts and builds the model, renormalising rows that are within
    /// [`ROW_TOLERANCE`] of 1.
    pub fn from_parts(parts: MomdpParts) -> Result<Momdp, ModelError> {
        let MomdpParts {
            discount,
            states,
            actions,
            observations,
            observed,
            observed_start,
            mut transitions,
            mut observation_rows,
            rewards,
            mut initial,
        } = parts;
        if states.is_empty() {
            return Err(ModelError::Empty { set: "states" });
        }
        if actions.is_empty() {
            return Err(ModelError::Empty { set: "actions" });
        }
        if observations.is_empty() {
            return Err(ModelError::Empty {
                set: "observations",
            });
        }
        if observed.is_empty() {
            return Err(ModelError::Empty {
                set: "observed parts",
            });
        }
        if !discount.is_finite() || !(0.0..=1.0).contains(&discount) {
            return Err(ModelError::Discount { value: discount });
        }
        let (n_s, n_a, n_z) = (states.len(), actions.len(), observations.len());
        if n_s > u32::MAX as usize || n_z > u32::MAX as usize {
            return Err(ModelError::Shape {
                what: "more than 2^32 states or observations",
            });
        }
        // The observed parts partition the states into consecutive, non-empty ranges.
        if observed_start.len() != observed.len() + 1
            || observed_start[0] != 0
            || *observed_start.last().unwrap_or(&0) != n_s
            || observed_start.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(ModelError::Shape {
                what: "observed_start must rise strictly from 0 to the number of states",
            });
        }
        let mut observed_of = vec![0u32; n_s];
        for x in 0..observed.len() {
            observed_of[observed_start[x]..observed_start[x + 1]].fill(x as u32);
        }
        let model_names = NamesRef {
            states: &states,
            actions: &actions,
            observations: &observations,
        };
        check_rows(&mut transitions, n_s * n_a, n_s, |row, col| {
            Place::Transition {
                state: model_names.states.name(row / n_a),
                action: model_names.actions.name(row % n_a),
                next: col.map(|c| model_names.states.name(c)),
            }
        })?;
        // With a single observation every row must be [1]; a file may still spell it out.
        if n_z > 1 || observation_rows.rows() > 0 {
            check_rows(&mut observation_rows, n_s * n_a, n_z, |row, col| {
                Place::Observation {
                    next: model_names.states.name(row / n_a),
                    action: model_names.actions.name(row % n_a),
                    observation: col.map(|c| model_names.observations.name(c)),
                }
            })?;
        }
        if n_z == 1 {
            observation_rows = SparseRows::new();
        }
        if rewards.len() != n_s * n_a {
            return Err(ModelError::Shape {
                what: "rewards must hold one value per (state, action)",
            });
        }
        if let Some(i) = rewards.iter().position(|r| !r.is_finite()) {
            return Err(ModelError::NotFinite {
                place: Place::Reward {
                    state: states.name(i / n_a),
                    action: actions.name(i % n_a),
                },
                value: rewards[i],
            });
        }
        initial.sort_by_key(|&(s, _)| s);
        let mut sum = 0.0;
        for w in initial.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(ModelError::Shape {
                    what: "a state appears twice in the initial distribution",
                });
            }
        }
        for &(s, p) in &initial {
            if s as usize >= n_s {
                return Err(ModelError::Shape {
                    what: "an initial state is out of range",
                });
            }
            if !p.is_finite() || !(0.0..=1.0).contains(&p) {
                return Err(ModelError::Probability {
                    place: Place::Initial {
                        state: Some(states.name(s as usize)),
                    },
                    value: p,
                });
            }
            sum += p;
        }
        initial.retain(|&(_, p)| p > 0.0);
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(ModelError::RowSum {
                place: Place::Initial { state: None },
                sum,
            });
        }
        if needs_renormalising(sum, initial.len()) {
            for e in &mut initial {
                e.1 /= sum;
            }
        }
        Ok(Momdp {
            discount,
            states,
            actions,
            observations,
            observed,
            observed_start,
            observed_of,
            transitions,
            observation_rows,
            rewards,
            initial,
        })
    }

    /// Replaces every reward R(s, a) (indexed `s * actions + a`), checking that each is
    /// finite.
    pub fn replace_rewards(&mut self, rewards: Vec<f64>) -> Result<(), ModelError> {
        if rewards.len() != self.rewards.len() {
            return Err(ModelError::Shape {
                what: "rewards must hold one value per (state, action)",
            });
        }
        let n_a = self.num_actions();
        if let Some(i) = rewards.iter().position(|r| !r.is_finite()) {
            return Err(ModelError::NotFinite {
                place: Place::Reward {
                    state: self.states.name(i / n_a),
                    action: self.actions.name(i % n_a),
                },
                value: rewards[i],
            });
        }
        self.rewards = rewards;
        Ok(())
    }

    /// The discount factor γ.
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// The number of states (x, y).
    #[inline]
    pub fn num_states(&self) -> usize {
        self.observed_of.len()
    }

    /// The number of actions.
    #[inline]
    pub fn num_actions(&self) -> usize {
        self.actions.len()
    }

    /// The number of observations z.
    #[inline]
    pub fn num_observations(&self) -> usize {
        self.observations.len()
    }

    /// The number of observed parts x.
    #[inline]
    pub fn num_observed(&self) -> usize {
        self.observed.len()
    }

    /// The number of stored transitions (non-zero T entries).
    pub fn num_transitions(&self) -> usize {
        self.transitions.entries()
    }

    /// State names.
    pub fn states(&self) -> &Names {
        &self.states
    }

    /// Action names.
    pub fn actions(&self) -> &Names {
        &self.actions
    }

    /// Observation names.
    pub fn observations(&self) -> &Names {
        &self.observations
    }

    /// Names of the observed parts.
    pub fn observed(&self) -> &Names {
        &self.observed
    }

    /// Whether this is a plain POMDP (a single observed part).
    pub fn is_flat(&self) -> bool {
        self.num_observed() == 1
    }

    /// The observed part of state `s`.
    #[inline]
    pub fn observed_of(&self, s: usize) -> usize {
        self.observed_of[s] as usize
    }

    /// The states of observed part `x`, as a range of state indices.
    #[inline]
    pub fn states_of(&self, x: usize) -> std::ops::Range<usize> {
        self.observed_start[x]..self.observed_start[x + 1]
    }

    /// The offsets of each observed part's states (`num_observed() + 1` entries).
    pub fn observed_starts(&self) -> &[usize] {
        &self.observed_start
    }

    /// The number of hidden values of observed part `x`.
    #[inline]
    pub fn hidden_len(&self, x: usize) -> usize {
        self.observed_start[x + 1] - self.observed_start[x]
    }

    /// The successors of (s, a): states and probabilities, states increasing.
    #[inline]
    pub fn successors(&self, s: usize, a: usize) -> (&[u32], &[f64]) {
        self.transitions.row(s * self.num_actions() + a)
    }

    /// The whole transition table (rows `s * actions + a`).
    pub fn transition_rows(&self) -> &SparseRows {
        &self.transitions
    }

    /// The observations possible after reaching `next` by action `a`, with probabilities.
    /// With a single observation this is always `([0], [1.0])`.
    #[inline]
    pub fn observations_after(&self, next: usize, a: usize) -> (&[u32], &[f64]) {
        if self.num_observations() == 1 {
            (&[0], &[1.0])
        } else {
            self.observation_rows.row(next * self.num_actions() + a)
        }
    }

    /// O(a, s', z).
    pub fn observation_prob(&self, a: usize, next: usize, z: usize) -> f64 {
        let (zs, ps) = self.observations_after(next, a);
        match zs.binary_search(&(z as u32)) {
            Ok(i) => ps[i],
            Err(_) => 0.0,
        }
    }

    /// T(s, a, s').
    pub fn transition_prob(&self, s: usize, a: usize, next: usize) -> f64 {
        let (ns, ps) = self.successors(s, a);
        match ns.binary_search(&(next as u32)) {
            Ok(i) => ps[i],
            Err(_) => 0.0,
        }
    }

    /// R(s, a).
    #[inline]
    pub fn reward(&self, s: usize, a: usize) -> f64 {
        self.rewards[s * self.num_actions() + a]
    }

    /// All rewards, indexed `s * actions + a`.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// The initial distribution as (state, probability) pairs with positive probability,
    /// states increasing.
    pub fn initial(&self) -> &[(u32, f64)] {
        &self.initial
    }

    /// Bytes used by the model's arrays (names excluded).
    pub fn bytes(&self) -> usize {
        self.transitions.bytes()
            + self.observation_rows.bytes()
            + self.rewards.len() * 8
            + self.observed_of.len() * 4
            + self.observed_start.len() * 8
            + self.initial.len() * 16
    }

    /// The smallest and largest immediate reward.
    pub fn reward_range(&self) -> (f64, f64) {
        self.rewards
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
                (lo.min(r), hi.max(r))
            })
    }

    /// A bound on every discounted value: max |R(s, a)| / (1 - γ), infinite for γ = 1 or
    /// when the sum overflows. Solvers check it before iterating, so that enormous rewards
    /// give a clear refusal rather than infinities in the results.
    pub fn value_bound(&self) -> f64 {
        let (lo, hi) = self.reward_range();
        let r = lo.abs().max(hi.abs());
        if self.discount >= 1.0 {
            return f64::INFINITY;
        }
        r / (1.0 - self.discount)
    }

    /// Refuses a discounted model whose values could overflow: a [`Momdp::value_bound`]
    /// beyond [`MAX_VALUE`] would lose all precision, and sums of such values overflow.
    /// Every solver of `tandem-solvers` checks it before solving. (An undiscounted model's
    /// bound is infinite by definition; solvers refuse it for its discount.)
    pub fn check_value_scale(&self) -> Result<(), ModelError> {
        let bound = self.value_bound();
        if self.discount < 1.0 && bound > MAX_VALUE {
            let (lo, hi) = self.reward_range();
            return Err(ModelError::ValuesTooLarge {
                reward: lo.abs().max(hi.abs()),
                discount: self.discount,
                bound,
            });
        }
        Ok(())
    }

    /// Replaces the names of the states (the count must not change).
    pub fn set_state_names(&mut self, names: Vec<String>) -> Result<(), ModelError> {
        if names.len() != self.num_states() {
            return Err(ModelError::Shape {
                what: "one name per state",
            });
        }
        self.states = Names::List(names);
        Ok(())
    }

    /// Replaces the names of the observed parts (the count must not change).
    pub fn set_observed_names(&mut self, names: Vec<String>) -> Result<(), ModelError> {
        if names.len() != self.num_observed() {
            return Err(ModelError::Shape {
                what: "one name per observed part",
            });
        }
        self.observed = Names::List(names);
        Ok(())
    }

    /// The same model as a plain POMDP: one observed part, every state hidden, and an
    /// observation for each pair (x', z), numbered `x' * observations + z`. This is how a
    /// mixed-observability model is written to a `.pomdp` file.
    pub fn to_flat(&self) -> Momdp {
        if self.is_flat() {
            return self.clone();
        }
        let (n_s, n_a, n_z) = (
            self.num_states(),
            self.num_actions(),
            self.num_observations(),
        );
        let mut rows = SparseRows::with_capacity(n_s * n_a, n_s * n_a * n_z.min(4));
        for next in 0..n_s {
            let x = self.observed_of(next);
            for a in 0..n_a {
                let (zs, ps) = self.observations_after(next, a);
                for (&z, &p) in zs.iter().zip(ps) {
                    rows.push((x * n_z + z as usize) as u32, p);
                }
                rows.end_row();
            }
        }
        let observations = if n_z == 1 {
            match &self.observed {
                Names::List(v) => Names::List(v.clone()),
                Names::Count(n) => Names::List((0..*n).map(|x| format!("x{x}")).collect()),
            }
        } else {
            let mut v = Vec::with_capacity(self.num_observed() * n_z);
            for x in 0..self.num_observed() {
                for z in 0..n_z {
                    v.push(format!(
                        "{}-{}",
                        name_or_prefixed(&self.observed, x, "x"),
                        name_or_prefixed(&self.observations, z, "z")
                    ));
                }
            }
            Names::List(v)
        };
        Momdp {
            discount: self.discount,
            states: self.states.clone(),
            actions: self.actions.clone(),
            observations,
            observed: Names::Count(1),
            observed_start: vec![0, n_s],
            observed_of: vec![0; n_s],
            transitions: self.transitions.clone(),
            observation_rows: if self.num_observed() * n_z > 1 {
                rows
            } else {
                SparseRows::new()
            },
            rewards: self.rewards.clone(),
            initial: self.initial.clone(),
        }
    }

    /// A 64-bit fingerprint of everything that defines the model's dynamics (sizes,
    /// discount, every probability and reward, the initial distribution), but not its
    /// names. Policies carry it to refuse being used on another model.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::hash::Checksum64::new();
        h.write_u64(self.num_states() as u64);
        h.write_u64(self.num_actions() as u64);
        h.write_u64(self.num_observations() as u64);
        h.write_u64(self.discount.to_bits());
        for &o in &self.observed_start {
            h.write_u64(o as u64);
        }
        for rows in [&self.transitions, &self.observation_rows] {
            for &o in &rows.start {
                h.write_u64(o as u64);
            }
            for &c in &rows.cols {
                h.write_u32(c);
            }
            for &p in &rows.probs {
                h.write_u64(p.to_bits());
            }
        }
        for &r in &self.rewards {
            h.write_u64(r.to_bits());
        }
        for &(s, p) in &self.initial {
            h.write_u32(s);
            h.write_u64(p.to_bits());
        }
        h.finish()
    }
}

fn name_or_prefixed(names: &Names, i: usize, prefix: &str) -> String {
    match names {
        Names::List(v) => v[i].clone(),
        Names::Count(_) => format!("{prefix}{i}"),
    }
}

struct NamesRef<'a> {
    states: &'a Names,
    actions: &'a Names,
    observations: &'a Names,
}

/// Checks a probability table row by row: shape, range, sorted distinct columns and sum;
/// renormalises rows within tolerance and drops zero entries.
fn check_rows(
    rows: &mut SparseRows,
    n_rows: usize,
    n_cols: usize,
    place: impl Fn(usize, Option<usize>) -> Place,
) -> Result<(), ModelError> {
    if rows.rows() != n_rows
        || rows.cols.len() != rows.probs.len()
        || rows.start[0] != 0
        || *rows.start.last().unwrap_or(&0) != rows.cols.len()
        || rows.start.windows(2).any(|w| w[0] > w[1])
    {
        return Err(ModelError::Shape {
            what: "a probability table has the wrong number of rows or bad offsets",
        });
    }
    let mut has_zero = false;
    for r in 0..n_rows {
        let (a, b) = (rows.start[r], rows.start[r + 1]);
        let mut sum = 0.0;
        for i in a..b {
            let (c, p) = (rows.cols[i], rows.probs[i]);
            if c as usize >= n_cols || (i > a && rows.cols[i - 1] >= c) {
                return Err(ModelError::Shape {
                    what: "row entries must have distinct, increasing, in-range columns",
                });
            }
            if !p.is_finite() || !(0.0..=1.0).contains(&p) {
                return Err(ModelError::Probability {
                    place: place(r, Some(c as usize)),
                    value: p,
                });
            }
            has_zero |= p == 0.0;
            sum += p;
        }
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(ModelError::RowSum {
                place: place(r, None),
                sum,
            });
        }
        if needs_renormalising(sum, b - a) {
            for p in &mut rows.probs[a..b] {
                *p /= sum;
            }
        }
    }
    if has_zero {
        drop_zeros(rows);
    }
    Ok(())
}

/// The first row of `rows` whose sum strays from 1 by more than [`ROW_TOLERANCE`], with
/// that sum, summed as [`Momdp::from_parts`] sums it.
pub(crate) fn first_bad_row(rows: &SparseRows) -> Option<(usize, f64)> {
    (0..rows.rows()).find_map(|r| {
        let sum = rows.probs[rows.start[r]..rows.start[r + 1]]
            .iter()
            .fold(0.0, |acc, &p| acc + p);
        ((sum - 1.0).abs() > ROW_TOLERANCE).then_some((r, sum))
    })
}

fn drop_zeros(rows: &mut SparseRows) {
    let mut out = 0;
    let mut row_start = 0;
    for r in 0..rows.rows() {
        let (a, b) = (row_start, rows.start[r + 1]);
        row_start = b;
        for i in a..b {
            if rows.probs[i] != 0.0 {
                rows.cols[out] = rows.cols[i];
                rows.probs[out] = rows.probs[i];
                out += 1;
            }
        }
        rows.start[r + 1] = out;
    }
    rows.cols.truncate(out);
    rows.probs.truncate(out);
}

impl fmt::Display for Momdp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} observed x {} states, {} actions, {} observations, {} transitions, discount {}",
            self.num_observed(),
            self.num_states(),
            self.num_actions(),
            self.num_observations(),
            self.num_transitions(),
            self.discount
        )
    }
}
