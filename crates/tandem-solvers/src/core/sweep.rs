//! The one sweep kernel of every value iteration here ([`sweep_entries`]: Gauss-Seidel in
//! place, or Jacobi in parallel over fixed chunks), and the Bellman backups over flat
//! compressed-sparse-row arrays that MDP value iteration, QMDP, the MMDP and the belief-grid
//! MDP sweep with it; the fast informed and blind bounds sweep their (s, a) tables with the
//! same kernel. [`Components`] finds an MDP's closed parts, which a [`ValueTable`] can stop
//! sweeping one by one as they converge.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{Momdp, first_best};

/// How a value-iteration sweep updates the values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sweep {
    /// In place, states in increasing order, so a backup already sees this sweep's new
    /// values of the states before it. Sequential; usually needs fewer sweeps.
    GaussSeidel,
    /// From the previous sweep's values only, in parallel (rayon) over fixed chunks of
    /// states. Each state's backup is computed the same way whatever thread runs it, and
    /// the residual is a maximum, so results are bit-identical on 1 thread or many.
    Jacobi,
}

/// Entries per parallel task of a Jacobi sweep. Fixed (not derived from the thread count) so
/// that the work split never depends on the machine (a Jacobi sweep's result does not depend
/// on the split at all: every entry is computed from the previous table alone, and the
/// residual is a maximum).
const JACOBI_CHUNK: usize = 2048;

/// The order in which one sweep of [`sweep_entries_in`] visits the entries: a [`Sweep`]. (The
/// search's starting tables sweep in their own order, asking the budget within a sweep:
/// `bounds/start.rs`.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pass {
    /// In place, entries in increasing order ([`Sweep::GaussSeidel`]).
    Forward,
    /// From the previous sweep's values only, in parallel over fixed chunks ([`Sweep::Jacobi`]).
    Jacobi,
}

impl From<Sweep> for Pass {
    fn from(sweep: Sweep) -> Self {
        match sweep {
            Sweep::GaussSeidel => Pass::Forward,
            Sweep::Jacobi => Pass::Jacobi,
        }
    }
}

/// One sweep over the entries of `table`, entry i becoming `backup(values, i, scratch)`;
/// returns the residual, the largest absolute change of an entry.
///
/// Gauss-Seidel updates in place in increasing order, so a backup sees this sweep's new
/// values of the entries before it. Jacobi reads the previous table only and writes `next`
/// (allocated here on first use, then swapped with `table`), in parallel over fixed chunks,
/// each with its own scratch: bit-identical on any number of threads.
pub(crate) fn sweep_entries<S, F>(
    table: &mut Vec<f64>,
    next: &mut Vec<f64>,
    sweep: Sweep,
    backup: F,
) -> f64
where
    S: Default,
    F: Fn(&[f64], usize, &mut S) -> f64 + Sync,
{
    sweep_entries_in(table, next, sweep.into(), backup)
}

/// A Gauss-Seidel sweep in place, visiting the entries in `order`.
#[inline]
fn gauss_seidel<S, F>(table: &mut [f64], order: impl Iterator<Item = usize>, backup: &F) -> f64
where
    S: Default,
    F: Fn(&[f64], usize, &mut S) -> f64,
{
    let mut scratch = S::default();
    let mut residual = 0.0f64;
    for i in order {
        let new = backup(table, i, &mut scratch);
        residual = residual.max((new - table[i]).abs());
        table[i] = new;
    }
    residual
}

/// [`sweep_entries`] in any [`Pass`] order.
pub(crate) fn sweep_entries_in<S, F>(
    table: &mut Vec<f64>,
    next: &mut Vec<f64>,
    pass: Pass,
    backup: F,
) -> f64
where
    S: Default,
    F: Fn(&[f64], usize, &mut S) -> f64 + Sync,
{
    let len = table.len();
    match pass {
        Pass::Forward => gauss_seidel(table, 0..len, &backup),
        Pass::Jacobi => {
            if next.len() != table.len() {
                *next = vec![0.0; table.len()];
            }
            let old: &[f64] = table;
            let residual = next
                .par_chunks_mut(JACOBI_CHUNK)
                .enumerate()
                .map(|(chunk, out)| {
                    let mut scratch = S::default();
                    let first = chunk * JACOBI_CHUNK;
                    let mut residual = 0.0f64;
                    for (i, o) in out.iter_mut().enumerate() {
                        let new = backup(old, first + i, &mut scratch);
                        residual = residual.max((new - old[first + i]).abs());
                        *o = new;
                    }
                    residual
                })
                .reduce(|| 0.0, f64::max);
            std::mem::swap(table, next);
            residual
        }
    }
}

/// A finite MDP as borrowed flat arrays: row `s * actions + a` of the CSR table
/// (`start`, `cols`, `probs`) lists the successors of (s, a); `rewards` has the same index.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MdpArrays<'a> {
    pub start: &'a [usize],
    pub cols: &'a [u32],
    pub probs: &'a [f64],
    pub rewards: &'a [f64],
    pub actions: usize,
    pub discount: f64,
}

impl<'a> MdpArrays<'a> {
    /// The arrays of a model's full state space.
    pub fn of_model(model: &'a Momdp) -> Self {
        let t = model.transition_rows();
        MdpArrays {
            start: &t.start,
            cols: &t.cols,
            probs: &t.probs,
            rewards: model.rewards(),
            actions: model.num_actions(),
            discount: model.discount(),
        }
    }

    /// The number of states.
    pub fn states(&self) -> usize {
        self.rewards.len() / self.actions
    }

    /// Q(s, a) = R(s, a) + γ Σ_s' T(s, a, s') v(s').
    #[inline]
    pub fn q(&self, s: usize, a: usize, v: &[f64]) -> f64 {
        let r = s * self.actions + a;
        let (lo, hi) = (self.start[r], self.start[r + 1]);
        let mut acc = 0.0;
        for (&c, &p) in self.cols[lo..hi].iter().zip(&self.probs[lo..hi]) {
            acc += p * v[c as usize];
        }
        self.rewards[r] + self.discount * acc
    }

    /// max_a Q(s, a).
    #[inline]
    pub fn backup(&self, s: usize, v: &[f64]) -> f64 {
        let base = s * self.actions;
        let bounds = &self.start[base..=base + self.actions];
        let rewards = &self.rewards[base..base + self.actions];
        let mut best = f64::NEG_INFINITY;
        for (a, &r) in rewards.iter().enumerate() {
            let (lo, hi) = (bounds[a], bounds[a + 1]);
            let mut acc = 0.0;
            for (&c, &p) in self.cols[lo..hi].iter().zip(&self.probs[lo..hi]) {
                acc += p * v[c as usize];
            }
            best = best.max(r + self.discount * acc);
        }
        best
    }

    /// max_a Q(s, a) with s's own value eliminated from each action's equation:
    /// `max_a (R(s, a) + γ Σ_{s' ≠ s} T(s, a, s') v(s')) / (1 - γ T(s, a, s))`, where
    /// `stay[a]` is T(s, a, s) ([`self_loops`]). Its fixed point is the same as
    /// [`MdpArrays::backup`]'s (at the optimum V(s) solves the equation of its best action
    /// and is at least the solution of every other's), and a state that mostly stays where
    /// it is (a human who waits) converges in one backup instead of in about
    /// 1 / (1 - γ T(s, a, s)) sweeps. An action without a self-loop gives exactly
    /// [`MdpArrays::q`].
    #[inline]
    pub fn backup_without_self_loop(&self, s: usize, v: &[f64], stay: &[f64]) -> f64 {
        let base = s * self.actions;
        let bounds = &self.start[base..=base + self.actions];
        let rewards = &self.rewards[base..base + self.actions];
        let mut best = f64::NEG_INFINITY;
        for ((a, &r), &stay) in rewards.iter().enumerate().zip(stay) {
            let (lo, hi) = (bounds[a], bounds[a + 1]);
            let mut acc = 0.0;
            for (&c, &p) in self.cols[lo..hi].iter().zip(&self.probs[lo..hi]) {
                acc += p * v[c as usize];
            }
            let q = if stay == 0.0 {
                r + self.discount * acc
            } else {
                (r + self.discount * (acc - stay * v[s])) / (1.0 - self.discount * stay)
            };
            best = best.max(q);
        }
        best
    }

    /// T(s, a, s) for every row s * actions + a.
    pub fn self_loops(&self) -> Vec<f64> {
        let mut stay = vec![0.0; self.rewards.len()];
        for (row, out) in stay.iter_mut().enumerate() {
            let s = (row / self.actions) as u32;
            let (lo, hi) = (self.start[row], self.start[row + 1]);
            for (&c, &p) in self.cols[lo..hi].iter().zip(&self.probs[lo..hi]) {
                if c == s {
                    *out += p;
                }
            }
        }
        stay
    }

    /// Q(s, ·) into `out` (of length `actions`).
    pub fn q_row(&self, s: usize, v: &[f64], out: &mut [f64]) {
        for (a, q) in out.iter_mut().enumerate() {
            *q = self.q(s, a, v);
        }
    }

    /// The greedy action of every state under `v` (tie rule: the first action within
    /// [`tandem_pomdp::TIE_TOLERANCE`] of the best) and its Q value.
    pub fn greedy(&self, v: &[f64]) -> (Vec<u32>, Vec<f64>) {
        let mut q = vec![0.0; self.actions];
        let n = self.states();
        let (mut actions, mut values) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for s in 0..n {
            self.q_row(s, v, &mut q);
            let a = first_best(&q).unwrap_or(0);
            actions.push(a as u32);
            values.push(q[a]);
        }
        (actions, values)
    }
}

/// A finite MDP that owns its arrays (the belief-grid MDP).
#[derive(Clone, Debug, Default)]
pub(crate) struct FiniteMdp {
    pub start: Vec<usize>,
    pub cols: Vec<u32>,
    pub probs: Vec<f64>,
    pub rewards: Vec<f64>,
    pub actions: usize,
    pub discount: f64,
}

impl FiniteMdp {
    pub fn arrays(&self) -> MdpArrays<'_> {
        MdpArrays {
            start: &self.start,
            cols: &self.cols,
            probs: &self.probs,
            rewards: &self.rewards,
            actions: self.actions,
            discount: self.discount,
        }
    }
}

/// The closed parts of an MDP: the weakly connected components of its transition graph
/// (states joined by any transition, either way). No transition leaves or enters a
/// component, so each one's values are a fixed point of its own: value iteration can stop
/// sweeping a component whose residual is small while the others go on. A model whose hidden
/// part includes a variable that never changes (the human's type) has one component per
/// value of it at least.
#[derive(Clone, Debug)]
pub(crate) struct Components {
    /// The component of each state, numbered in order of their first state.
    of_state: Vec<u32>,
    count: usize,
}

impl Components {
    /// The components of `mdp`, by union-find over its transitions (one pass over the CSR
    /// arrays, path halving, the smaller index as root).
    pub fn of(mdp: &MdpArrays<'_>) -> Components {
        let n = mdp.states();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                let up = parent[parent[i as usize] as usize];
                parent[i as usize] = up;
                i = up;
            }
            i
        }
        for s in 0..n {
            let rows = s * mdp.actions..(s + 1) * mdp.actions;
            let (lo, hi) = (mdp.start[rows.start], mdp.start[rows.end]);
            let mut root = find(&mut parent, s as u32);
            for &c in &mdp.cols[lo..hi] {
                let other = find(&mut parent, c);
                if other != root {
                    let (low, high) = (root.min(other), root.max(other));
                    parent[high as usize] = low;
                    root = low;
                }
            }
        }
        // Roots are each component's smallest state, so numbering roots in state order
        // numbers the components in order of their first state.
        let mut of_state = vec![0u32; n];
        let mut count = 0usize;
        for s in 0..n {
            let root = find(&mut parent, s as u32) as usize;
            of_state[s] = if root == s {
                count += 1;
                (count - 1) as u32
            } else {
                of_state[root]
            };
        }
        Components { of_state, count }
    }

    /// The number of components.
    pub fn count(&self) -> usize {
        self.count
    }
}

/// Whether a component whose last residual is `residual` is frozen (a NaN never is).
#[inline]
fn converged(residual: f64, freeze_at: f64) -> bool {
    residual <= freeze_at
}

/// A [`ValueTable`]'s components and which of them have converged.
#[derive(Clone, Debug)]
struct Split {
    components: Components,
    /// A component whose sweep changed no value by more than this is not swept again.
    freeze_at: f64,
    /// Each component's residual in the last sweep that visited it (infinite before the
    /// first); a component is frozen once it is at most `freeze_at`.
    residual: Vec<f64>,
    /// T(s, a, s) of every row ([`MdpArrays::self_loops`]).
    stay: Vec<f64>,
}

/// The values of value iteration, starting at V = 0, and the second buffer a Jacobi sweep
/// writes into (allocated once, up front).
///
/// With [`ValueTable::freeze_components`], a sweep skips the closed components of the MDP
/// ([`Components`]) whose last sweep changed no value by more than a threshold, and its
/// residual is the largest over the components of the residual of their last sweep, and
/// its backups eliminate each state's self-loop ([`MdpArrays::backup_without_self_loop`]:
/// the same fixed point, and a state that mostly waits settles at once). With one component
/// nothing changes: the plain sweep, bit for bit. (On the one-component models measured,
/// `paper` and `grid-8`, the elimination saved a few sweeps but cost more time than they
/// took; on typed `paper` it takes the closest-first type from 152 sweeps to 24.)
#[derive(Clone, Debug)]
pub(crate) struct ValueTable {
    values: Vec<f64>,
    next: Vec<f64>,
    split: Option<Split>,
}

impl ValueTable {
    pub fn new(states: usize, sweep: Sweep) -> Self {
        ValueTable {
            values: vec![0.0; states],
            next: match sweep {
                Sweep::GaussSeidel => Vec::new(),
                Sweep::Jacobi => vec![0.0; states],
            },
            split: None,
        }
    }

    /// Stops sweeping each closed component of `mdp` once a sweep of it changes no value by
    /// more than `residual` (nothing changes if `mdp` has one component).
    pub fn freeze_components(&mut self, mdp: &MdpArrays<'_>, residual: f64) {
        let components = Components::of(mdp);
        let count = components.count();
        self.split = (count > 1).then(|| Split {
            components,
            freeze_at: residual,
            residual: vec![f64::INFINITY; count],
            stay: mdp.self_loops(),
        });
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    pub fn into_values(self) -> Vec<f64> {
        self.values
    }

    /// One sweep; returns the residual: the largest absolute change of a value (with frozen
    /// components, the largest of every component's last residual).
    pub fn sweep(&mut self, mdp: &MdpArrays<'_>, sweep: Sweep) -> f64 {
        let Some(split) = &mut self.split else {
            return sweep_entries(
                &mut self.values,
                &mut self.next,
                sweep,
                |v, s, _: &mut ()| mdp.backup(s, v),
            );
        };
        let of_state = &split.components.of_state;
        let (last, freeze_at) = (&split.residual, split.freeze_at);
        let frozen = |c: u32| converged(last[c as usize], freeze_at);
        let n_a = mdp.actions;
        let backup =
            |s: usize, v: &[f64]| mdp.backup_without_self_loop(s, v, &split.stay[s * n_a..][..n_a]);
        let mut residual = vec![0.0f64; last.len()];
        match sweep {
            Sweep::GaussSeidel => {
                let v = &mut self.values;
                for (s, &c) in of_state.iter().enumerate() {
                    if !frozen(c) {
                        let new = backup(s, v);
                        let r = &mut residual[c as usize];
                        *r = r.max((new - v[s]).abs());
                        v[s] = new;
                    }
                }
            }
            Sweep::Jacobi => {
                sweep_entries(
                    &mut self.values,
                    &mut self.next,
                    sweep,
                    |v, s, _: &mut ()| {
                        if frozen(of_state[s]) {
                            v[s]
                        } else {
                            backup(s, v)
                        }
                    },
                );
                // `next` now holds the previous sweep's values.
                for ((&c, new), old) in of_state.iter().zip(&self.values).zip(&self.next) {
                    let r = &mut residual[c as usize];
                    *r = r.max((new - old).abs());
                }
            }
        }
        for (last, r) in split.residual.iter_mut().zip(residual) {
            if !converged(*last, split.freeze_at) {
                *last = r;
            }
        }
        split.residual.iter().copied().fold(0.0, f64::max)
    }
}
