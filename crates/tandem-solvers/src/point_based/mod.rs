//! Point-based value iteration over sparse beliefs: PBVI (Pineau, Gordon & Thrun 2003) with
//! its belief set grown by stochastic or greedy exploration, and Perseus (Spaan & Vlassis
//! 2005) with randomised backups over a belief set collected up front.
//!
//! Both keep alpha vectors per observed part x, over x's hidden values, start from the best
//! blind policy's vectors (a lower bound, and one that backups only raise), and back up at
//! beliefs (x, b(y)) whose outcomes branch on (x', z). A point's outcomes (the posteriors of
//! every action and outcome) are computed once, when the point joins the set. Every random
//! choice comes from a `rand_chacha` generator seeded by the configuration's seed, so a seed
//! fixes the result.
//!
//! The values at b0 are lower bounds: every vector is the value of a conditional plan. Each
//! step's residual is the largest change of the value at a belief point (including points
//! that joined in that step).
//!
//! This module holds what both share (the points with their outcomes, the point backup);
//! [`pbvi`] and [`perseus`] hold the two solvers.

pub(crate) mod pbvi;
pub(crate) mod perseus;

use std::hash::Hasher;

use rand_chacha::ChaCha8Rng;
use tandem_pomdp::hash::{FastHasher, FastMap};
use tandem_pomdp::{
    AlphaVectorPolicy, Momdp, first_best, sample_weighted, uniform_index, unit_f64,
};

use crate::bounds::alpha_set::{AlphaSet, VectorId};
use crate::bounds::{lower_start, start_sweep};
use crate::core::branches::{Branches, Dynamics};
use crate::core::budget::Budget;
use crate::core::run::Solution;
use crate::core::sparse::{BeliefArena, l1_distance, sparse_dot, sparse_of};
use crate::error::{SolverError, check_discounted};

/// Point backups between two looks at the budget within a step (a step of thousands of
/// points takes seconds; a few backups take well under a millisecond).
pub(crate) const BUDGET_EVERY: u32 = 4;

/// Two beliefs of the same x closer than this (in L1) count as the same point.
pub(crate) const SAME_POINT: f64 = 1e-9;

/// The outcomes of one action from one point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Edge {
    pub(crate) reward: f64,
    pub(crate) first: usize,
    pub(crate) len: usize,
}

/// Belief points with their outcomes.
#[derive(Debug)]
pub(crate) struct Points {
    pub(crate) beliefs: BeliefArena,
    /// Point k's edges are `edges[k * actions..(k + 1) * actions]`.
    pub(crate) edges: Vec<Edge>,
    /// Every outcome: (x', z), probability, and its posterior in `posteriors`.
    pub(crate) keys: Vec<(u32, u32)>,
    pub(crate) probs: Vec<f64>,
    pub(crate) posteriors: BeliefArena,
    /// The points of each x, by x (a sorted map from x to point indices).
    pub(crate) by_x: std::collections::BTreeMap<u32, Vec<u32>>,
    /// The points by the hash of their belief rounded to [`SAME_POINT`], so that finding a
    /// belief among the points costs one bucket, not a scan of every point of its x.
    index: FastMap<u64, Vec<u32>>,
}

impl Points {
    fn new() -> Self {
        Points {
            beliefs: BeliefArena::new(),
            edges: Vec::new(),
            keys: Vec::new(),
            probs: Vec::new(),
            posteriors: BeliefArena::new(),
            by_x: Default::default(),
            index: FastMap::default(),
        }
    }

    /// The index key of belief (x, b): its x and its entries rounded to [`SAME_POINT`].
    fn key(x: usize, idx: &[u32], p: &[f64]) -> u64 {
        let mut h = FastHasher::default();
        h.write_u32(x as u32);
        for (&i, &q) in idx.iter().zip(p) {
            h.write_u32(i);
            h.write_u64((q / SAME_POINT).round() as u64);
        }
        h.finish()
    }

    /// The point that is (almost, within [`SAME_POINT`] in L1) belief (x, b), found among the
    /// points whose rounded belief has the same key. (Two beliefs that close may round
    /// apart, rarely: both are then kept, which costs a point and changes no bound.)
    pub(crate) fn find(&self, x: usize, idx: &[u32], p: &[f64]) -> Option<u32> {
        self.index
            .get(&Points::key(x, idx, p))?
            .iter()
            .copied()
            .find(|&k| {
                let (kx, ki, kp) = self.beliefs.get(k as usize);
                kx == x && l1_distance(idx, p, ki, kp) <= SAME_POINT
            })
    }

    pub(crate) fn len(&self) -> usize {
        self.beliefs.len()
    }

    /// The smallest L1 distance from (x, b) to a point of x (2 when x has none).
    pub(crate) fn distance(&self, x: usize, idx: &[u32], p: &[f64]) -> f64 {
        let mut best = 2.0f64;
        if let Some(list) = self.by_x.get(&(x as u32)) {
            for &k in list {
                let (_, ki, kp) = self.beliefs.get(k as usize);
                best = best.min(l1_distance(idx, p, ki, kp));
            }
        }
        best
    }

    /// Adds a point and computes its outcomes.
    pub(crate) fn push(
        &mut self,
        d: &Dynamics<'_>,
        branches: &mut Branches,
        x: usize,
        idx: &[u32],
        p: &[f64],
    ) {
        let k = self.beliefs.push(x, idx, p);
        self.by_x.entry(x as u32).or_default().push(k as u32);
        self.index
            .entry(Points::key(x, idx, p))
            .or_default()
            .push(k as u32);
        for a in 0..d.num_actions() {
            branches.compute(d, x, idx, p, a);
            let first = self.keys.len();
            for o in 0..branches.len() {
                let (key, prob, bi, bp) = branches.get(o);
                self.keys.push(key);
                self.probs.push(prob);
                self.posteriors.push(key.0 as usize, bi, bp);
            }
            self.edges.push(Edge {
                reward: d.reward(x, idx, p, a),
                first,
                len: branches.len(),
            });
        }
    }
}

/// Scratch of one backup.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pub(crate) q: Vec<f64>,
    pub(crate) ids: Vec<VectorId>,
    pub(crate) vector: Vec<f64>,
}

/// The backup at point k against `lower`: the best action, its vector in `scratch.vector`,
/// and the vector's value at the point.
pub(crate) fn backup_point(
    d: &Dynamics<'_>,
    lower: &AlphaSet,
    points: &Points,
    k: usize,
    scratch: &mut Scratch,
) -> (usize, f64) {
    let n_a = d.num_actions();
    let gamma = d.model.discount();
    scratch.q.clear();
    scratch.ids.clear();
    for a in 0..n_a {
        let e = points.edges[k * n_a + a];
        let mut future = 0.0;
        for o in e.first..e.first + e.len {
            let (xn, bi, bp) = points.posteriors.get(o);
            let (id, v) = lower
                .best_from(xn, bi, bp, 0)
                .expect("every observed part has a vector");
            scratch.ids.push(id);
            future += points.probs[o] * v;
        }
        scratch.q.push(e.reward + gamma * future);
    }
    let a = first_best(&scratch.q).unwrap_or(0);
    let e = points.edges[k * n_a + a];
    // The ids of action a's outcomes sit after those of the actions before it.
    let offset: usize = (0..a).map(|b| points.edges[k * n_a + b].len).sum();
    let (x, idx, p) = points.beliefs.get(k);
    let keys = &points.keys[e.first..e.first + e.len];
    let ids = &scratch.ids[offset..offset + e.len];
    let mut vector = std::mem::take(&mut scratch.vector);
    lower.backup_vector(d, x, a, keys, ids, &mut vector);
    let value = sparse_dot(idx, p, &vector);
    scratch.vector = vector;
    (a, value)
}

/// The value of `lower` at point k.
pub(crate) fn value_at(lower: &AlphaSet, points: &Points, k: usize) -> (VectorId, f64) {
    let (x, idx, p) = points.beliefs.get(k);
    lower
        .best_from(x, idx, p, 0)
        .expect("every observed part has a vector")
}

/// What PBVI and Perseus share: the model, the points and the current vectors.
#[derive(Debug)]
pub(crate) struct PointBased<'m> {
    pub(crate) dynamics: Dynamics<'m>,
    pub(crate) points: Points,
    pub(crate) lower: AlphaSet,
    /// The points of the initial beliefs, with their weights.
    pub(crate) initial: Vec<(f64, usize)>,
    pub(crate) branches: Branches,
    pub(crate) scratch: Scratch,
}

impl<'m> PointBased<'m> {
    pub(crate) fn new(
        name: &'static str,
        model: &'m Momdp,
        budget: &Budget,
    ) -> Result<Self, SolverError> {
        check_discounted(name, model.discount())?;
        let dynamics = Dynamics::new(model);
        let lower = AlphaSet::new(model, &lower_start(model, start_sweep(model), budget)?);
        let mut pb = PointBased {
            dynamics,
            points: Points::new(),
            lower,
            initial: Vec::new(),
            branches: Branches::default(),
            scratch: Scratch::default(),
        };
        for (w, b) in model.initial_beliefs() {
            let (idx, p) = sparse_of(b.probs());
            let k = pb.points.len();
            pb.points
                .push(&pb.dynamics, &mut pb.branches, b.observed(), &idx, &p);
            pb.initial.push((w, k));
        }
        Ok(pb)
    }

    pub(crate) fn value_b0(&self) -> f64 {
        self.initial
            .iter()
            .map(|&(w, k)| w * value_at(&self.lower, &self.points, k).1)
            .sum()
    }

    /// A sampled outcome of action `a` from point k: (x', idx, p) in the posterior arena.
    pub(crate) fn sample_outcome(&self, k: usize, a: usize, rng: &mut ChaCha8Rng) -> usize {
        let e = self.points.edges[k * self.dynamics.num_actions() + a];
        let probs = &self.points.probs[e.first..e.first + e.len];
        let total: f64 = probs.iter().sum();
        e.first + sample_weighted(rng, probs, total)
    }

    /// Whether every outcome of every point is already (almost) a point.
    pub(crate) fn closed(&self) -> bool {
        (0..self.points.posteriors.len()).all(|o| {
            let (x, idx, p) = self.points.posteriors.get(o);
            self.points.find(x, idx, p).is_some()
        })
    }

    /// The point of posterior `o`: the one already in the set, or a new one added for it;
    /// and whether it is new.
    pub(crate) fn point_of_posterior(&mut self, o: usize) -> (usize, bool) {
        let (x, idx, p) = self.points.posteriors.get(o);
        if let Some(k) = self.points.find(x, idx, p) {
            return (k as usize, false);
        }
        let (idx, p) = (idx.to_vec(), p.to_vec());
        self.points
            .push(&self.dynamics, &mut self.branches, x, &idx, &p);
        (self.points.len() - 1, true)
    }

    /// Adds posterior `o` as a new point if it is not already (almost) in the set.
    pub(crate) fn add_posterior(&mut self, o: usize) -> bool {
        self.point_of_posterior(o).1
    }

    /// The action best for the upper bound `fib` (indexed `s * actions + a`) at point k.
    fn guide(&self, fib: &[f64], k: usize) -> usize {
        let model = self.dynamics.model;
        let n_a = model.num_actions();
        let (x, idx, p) = self.points.beliefs.get(k);
        let first = model.states_of(x).start;
        let q: Vec<f64> = (0..n_a)
            .map(|a| {
                idx.iter()
                    .zip(p)
                    .map(|(&i, &q)| q * fib[(first + i as usize) * n_a + a])
                    .sum()
            })
            .collect();
        first_best(&q).unwrap_or(0)
    }

    /// Random walks from the initial beliefs (one drawn by its weight per walk), adding every
    /// new belief they reach, until the set holds `target` points, `steps` steps were taken,
    /// or `budget` says stop (asked every 256 steps, with the points' bytes). Each step takes
    /// the action best for the upper bound `fib` with probability `guided` (never when `fib`
    /// is empty), else a uniform one, and a sampled outcome; walks restart after
    /// `walk_length` steps.
    ///
    /// Guided walks carry plans out: alpha vectors are per observed part, so a value reaches
    /// b0 only along a chain of points, one per step of the plan, and purely random walks
    /// rarely make long chains.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn walks(
        &mut self,
        fib: &[f64],
        rng: &mut ChaCha8Rng,
        walk_length: u32,
        guided: f64,
        target: usize,
        mut steps: u64,
        budget: &Budget,
    ) {
        let n_a = self.dynamics.num_actions();
        let starts: Vec<usize> = self.initial.iter().map(|&(_, k)| k).collect();
        let weights: Vec<f64> = self.initial.iter().map(|&(w, _)| w).collect();
        let total: f64 = weights.iter().sum();
        let mut taken = 0u64;
        while self.points.len() < target && steps > 0 {
            let mut k = starts[sample_weighted(rng, &weights, total)];
            for _ in 0..walk_length {
                if self.points.len() >= target || steps == 0 {
                    break;
                }
                steps -= 1;
                taken += 1;
                if taken.is_multiple_of(256) && budget.stop_holding(self.heap_bytes()).is_some() {
                    return;
                }
                let a = if !fib.is_empty() && unit_f64(rng) < guided {
                    self.guide(fib, k)
                } else {
                    uniform_index(rng, n_a)
                };
                let o = self.sample_outcome(k, a, rng);
                k = self.point_of_posterior(o).0;
            }
        }
    }

    /// The largest change of the value at a point since `old` (the values before a step).
    pub(crate) fn largest_change(&self, old: &[f64]) -> f64 {
        old.iter().enumerate().fold(0.0f64, |r, (k, &before)| {
            r.max((value_at(&self.lower, &self.points, k).1 - before).abs())
        })
    }

    pub(crate) fn heap_bytes(&self) -> usize {
        use crate::core::memory::{map_bytes, vec_bytes};
        let pts = &self.points;
        pts.beliefs.heap_bytes()
            + vec_bytes(&pts.edges)
            + vec_bytes(&pts.keys)
            + vec_bytes(&pts.probs)
            + pts.posteriors.heap_bytes()
            + pts.by_x.values().map(|v| vec_bytes(v) + 48).sum::<usize>()
            + map_bytes(&pts.index)
            + pts.index.values().map(vec_bytes).sum::<usize>()
            + self.lower.heap_bytes()
    }

    pub(crate) fn finish(self) -> Solution<AlphaVectorPolicy> {
        let value_b0 = self.value_b0();
        let policy = AlphaVectorPolicy::new(self.lower.to_alpha_vectors(self.dynamics.model));
        let mut solution = Solution::new(policy, value_b0);
        solution.lower_b0 = Some(value_b0);
        solution
    }
}
