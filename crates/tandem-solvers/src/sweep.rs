//! The value-iteration core shared by every solver here: Bellman backups over flat
//! compressed-sparse-row arrays, and Gauss-Seidel and Jacobi sweeps that allocate nothing.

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

/// States per parallel task of a Jacobi sweep. Fixed (not derived from the thread count) so
/// that the work split never depends on the machine.
const JACOBI_CHUNK: usize = 2048;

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

/// The values of value iteration, starting at V = 0, and the second buffer a Jacobi sweep
/// writes into (allocated once, up front).
#[derive(Clone, Debug)]
pub(crate) struct ValueTable {
    values: Vec<f64>,
    next: Vec<f64>,
}

impl ValueTable {
    pub fn new(states: usize, sweep: Sweep) -> Self {
        ValueTable {
            values: vec![0.0; states],
            next: match sweep {
                Sweep::GaussSeidel => Vec::new(),
                Sweep::Jacobi => vec![0.0; states],
            },
        }
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    pub fn into_values(self) -> Vec<f64> {
        self.values
    }

    /// One sweep; returns the residual: the largest absolute change of a value.
    pub fn sweep(&mut self, mdp: &MdpArrays<'_>, sweep: Sweep) -> f64 {
        match sweep {
            Sweep::GaussSeidel => gauss_seidel(mdp, &mut self.values),
            Sweep::Jacobi => {
                if self.next.len() != self.values.len() {
                    self.next = vec![0.0; self.values.len()];
                }
                let residual = jacobi(mdp, &self.values, &mut self.next);
                std::mem::swap(&mut self.values, &mut self.next);
                residual
            }
        }
    }
}

fn gauss_seidel(mdp: &MdpArrays<'_>, values: &mut [f64]) -> f64 {
    let mut residual = 0.0f64;
    for s in 0..values.len() {
        let new = mdp.backup(s, values);
        residual = residual.max((new - values[s]).abs());
        values[s] = new;
    }
    residual
}

fn jacobi(mdp: &MdpArrays<'_>, values: &[f64], next: &mut [f64]) -> f64 {
    next.par_chunks_mut(JACOBI_CHUNK)
        .enumerate()
        .map(|(chunk, out)| {
            let first = chunk * JACOBI_CHUNK;
            let mut residual = 0.0f64;
            for (i, o) in out.iter_mut().enumerate() {
                let s = first + i;
                let new = mdp.backup(s, values);
                residual = residual.max((new - values[s]).abs());
                *o = new;
            }
            residual
        })
        .reduce(|| 0.0, f64::max)
}
