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

use std::time::Instant;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{
    AlphaVectorPolicy, Momdp, first_best, sample_weighted, uniform_index, unit_f64,
};

use crate::bounds::{BlindPolicy, FastInformedBound, START_MAX_SWEEPS, start_sweep};
use crate::dynamics::{BeliefArena, Branches, Dynamics, l1_distance, sparse_dot, sparse_of};
use crate::error::{SolverError, check_discounted};
use crate::executor::{
    Progress, Solution, Solved, Solver, SolverParameters, Termination, run_since,
};
use crate::vectors::{LowerBound, VectorId};

/// Two beliefs of the same x closer than this (in L1) count as the same point.
const SAME_POINT: f64 = 1e-9;

/// A vector raises a point's value in Perseus when it adds more than this, relative to the
/// value's magnitude (at least 1).
const RAISES: f64 = 1e-12;

/// The residual the starting blind bound is iterated to, relative to the value scale
/// `max |R| / (1 - γ)` (the bound is then lowered by its margin, so it stays valid).
pub(crate) const START_RESIDUAL: f64 = 1e-12;

/// The starting residual for `model`.
pub(crate) fn start_residual(model: &Momdp) -> f64 {
    let (lo, hi) = model.reward_range();
    let scale = lo.abs().max(hi.abs()).max(1.0) / (1.0 - model.discount());
    START_RESIDUAL * scale
}

/// How PBVI grows its belief set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Expansion {
    /// From each point, one random action and one sampled outcome (PBVI's SSRA).
    Stochastic,
    /// From each point, one sampled outcome of every action, keeping the one farthest (in L1)
    /// from the set (PBVI's SSEA), a uniform choice among the farthest on a tie.
    Greedy,
}

/// PBVI's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PbviConfig {
    /// The belief set grows to at most this many points.
    pub max_points: usize,
    /// How the set grows.
    pub expansion: Expansion,
    /// The set grows after every `expand_every` backup sweeps (at least 1).
    pub expand_every: u32,
    /// The seed of the exploration.
    pub seed: u64,
}

impl PbviConfig {
    /// At most `max_points` points, greedy expansion after every 5 sweeps, and this seed.
    pub fn new(max_points: usize, seed: u64) -> Self {
        PbviConfig {
            max_points,
            expansion: Expansion::Greedy,
            expand_every: 5,
            seed,
        }
    }
}

/// Perseus's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerseusConfig {
    /// How many belief points to collect.
    pub points: usize,
    /// Random walks from b0 restart after this many steps.
    pub walk_length: u32,
    /// The share of walk steps (in [0, 1]) that take the action best for the fast informed
    /// bound at the current point; the others are uniform. Purely random walks rarely carry
    /// out a plan long enough for its value to flow back to b0 (vectors are per observed
    /// part, so a point-based value moves only along chains of points).
    pub guided: f64,
    /// The seed of the walks and of the backup order.
    pub seed: u64,
}

impl PerseusConfig {
    /// `points` points from walks of 50 steps, 90% of their steps guided, and this seed.
    pub fn new(points: usize, seed: u64) -> Self {
        PerseusConfig {
            points,
            walk_length: 50,
            guided: 0.9,
            seed,
        }
    }
}

/// The outcomes of one action from one point.
#[derive(Clone, Copy, Debug)]
struct Edge {
    reward: f64,
    first: usize,
    len: usize,
}

/// Belief points with their outcomes.
#[derive(Debug)]
struct Points {
    beliefs: BeliefArena,
    /// Point k's edges are `edges[k * actions..(k + 1) * actions]`.
    edges: Vec<Edge>,
    /// Every outcome: (x', z), probability, and its posterior in `posteriors`.
    keys: Vec<(u32, u32)>,
    probs: Vec<f64>,
    posteriors: BeliefArena,
    /// The points of each x, by x (a sorted map from x to point indices).
    by_x: std::collections::BTreeMap<u32, Vec<u32>>,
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
        }
    }

    fn len(&self) -> usize {
        self.beliefs.len()
    }

    /// The smallest L1 distance from (x, b) to a point of x (2 when x has none).
    fn distance(&self, x: usize, idx: &[u32], p: &[f64]) -> f64 {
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
    fn push(
        &mut self,
        d: &Dynamics<'_>,
        branches: &mut Branches,
        x: usize,
        idx: &[u32],
        p: &[f64],
    ) {
        let k = self.beliefs.push(x, idx, p);
        self.by_x.entry(x as u32).or_default().push(k as u32);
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
struct Scratch {
    q: Vec<f64>,
    ids: Vec<VectorId>,
    vector: Vec<f64>,
}

/// The backup at point k against `lower`: the best action, its vector in `scratch.vector`,
/// and the vector's value at the point.
fn backup_point(
    d: &Dynamics<'_>,
    lower: &LowerBound,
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
fn value_at(lower: &LowerBound, points: &Points, k: usize) -> (VectorId, f64) {
    let (x, idx, p) = points.beliefs.get(k);
    lower
        .best_from(x, idx, p, 0)
        .expect("every observed part has a vector")
}

/// The blind lower bound of a model, iterated tightly and lowered by its margin.
fn blind_start(model: &Momdp, stop: &dyn Fn() -> bool) -> Result<LowerBound, SolverError> {
    let table = BlindPolicy::new(model, start_sweep(model))?.converged_lower(
        start_residual(model),
        START_MAX_SWEEPS,
        stop,
    );
    Ok(LowerBound::new(model, &table))
}

/// What PBVI and Perseus share: the model, the points and the current vectors.
#[derive(Debug)]
struct PointBased<'m> {
    dynamics: Dynamics<'m>,
    points: Points,
    lower: LowerBound,
    /// The points of the initial beliefs, with their weights.
    initial: Vec<(f64, usize)>,
    branches: Branches,
    scratch: Scratch,
}

impl<'m> PointBased<'m> {
    fn new(
        name: &'static str,
        model: &'m Momdp,
        stop: &dyn Fn() -> bool,
    ) -> Result<Self, SolverError> {
        check_discounted(name, model.discount())?;
        let dynamics = Dynamics::new(model);
        let lower = blind_start(model, stop)?;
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

    fn value_b0(&self) -> f64 {
        self.initial
            .iter()
            .map(|&(w, k)| w * value_at(&self.lower, &self.points, k).1)
            .sum()
    }

    /// A sampled outcome of action `a` from point k: (x', idx, p) in the posterior arena.
    fn sample_outcome(&self, k: usize, a: usize, rng: &mut ChaCha8Rng) -> usize {
        let e = self.points.edges[k * self.dynamics.num_actions() + a];
        let probs = &self.points.probs[e.first..e.first + e.len];
        let total: f64 = probs.iter().sum();
        e.first + sample_weighted(rng, probs, total)
    }

    /// Whether every outcome of every point is already (almost) a point.
    fn closed(&self) -> bool {
        (0..self.points.posteriors.len()).all(|o| {
            let (x, idx, p) = self.points.posteriors.get(o);
            self.points.distance(x, idx, p) <= SAME_POINT
        })
    }

    /// Adds posterior `o` as a new point if it is not already (almost) in the set.
    fn add_posterior(&mut self, o: usize) -> bool {
        let (x, idx, p) = self.points.posteriors.get(o);
        if self.points.distance(x, idx, p) <= SAME_POINT {
            return false;
        }
        let (idx, p) = (idx.to_vec(), p.to_vec());
        self.points
            .push(&self.dynamics, &mut self.branches, x, &idx, &p);
        true
    }

    /// The largest change of the value at a point since `old` (the values before a step).
    fn largest_change(&self, old: &[f64]) -> f64 {
        old.iter().enumerate().fold(0.0f64, |r, (k, &before)| {
            r.max((value_at(&self.lower, &self.points, k).1 - before).abs())
        })
    }

    fn heap_bytes(&self) -> usize {
        use crate::dynamics::vec_bytes;
        let pts = &self.points;
        pts.beliefs.heap_bytes()
            + vec_bytes(&pts.edges)
            + vec_bytes(&pts.keys)
            + vec_bytes(&pts.probs)
            + pts.posteriors.heap_bytes()
            + pts.by_x.values().map(|v| vec_bytes(v) + 48).sum::<usize>()
            + self.lower.heap_bytes()
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let value_b0 = self.value_b0();
        let policy = AlphaVectorPolicy::new(self.lower.to_alpha_vectors(self.dynamics.model));
        let mut solution = Solution::new(policy, value_b0);
        solution.lower_b0 = Some(value_b0);
        solution
    }
}

/// PBVI: full backups at every point of a belief set that grows from {b0} by exploration.
///
/// Each step backs up every point once against the previous step's vectors; the new vectors
/// of an observed part replace its old ones (a point whose backup would lower its value keeps
/// its old best vector instead, so values at points never fall). Before every
/// `expand_every`-th step the set grows: each point proposes one successor (see
/// [`Expansion`]), added when it is not already in the set, until `max_points`.
///
/// While the set can still grow (it is not full, and its last expansion found new points or
/// some outcome of a point is not yet in it), a step reports an infinite residual, so that a
/// run cannot stop as converged on a set that is still incomplete.
#[derive(Debug)]
pub struct Pbvi<'m> {
    core: PointBased<'m>,
    config: PbviConfig,
    rng: ChaCha8Rng,
    steps: u64,
    /// Whether the last expansion found new points and the set is not full.
    growing: bool,
}

impl<'m> Pbvi<'m> {
    /// PBVI on `model`; refuses a model whose discount is not below 1, or a configuration
    /// without points or with `expand_every` 0.
    pub fn new(model: &'m Momdp, config: PbviConfig) -> Result<Self, SolverError> {
        Self::new_within(model, config, &Termination::new(0.0)?, Instant::now())
    }

    /// Like [`Pbvi::new`], but the starting blind bound stops iterating early (keeping a
    /// valid, looser bound) once `termination`'s interrupt flag is set or its time limit,
    /// counted from `started`, has passed; [`run_since`] then stops at once too.
    pub fn new_within(
        model: &'m Momdp,
        config: PbviConfig,
        termination: &Termination,
        started: Instant,
    ) -> Result<Self, SolverError> {
        if config.max_points == 0 {
            return Err(SolverError::InvalidParameter {
                name: "points",
                reason: "PBVI needs at least one belief point".into(),
            });
        }
        if config.expand_every == 0 {
            return Err(SolverError::InvalidParameter {
                name: "expand every",
                reason: "the belief set must grow after at least 1 sweep".into(),
            });
        }
        Ok(Pbvi {
            core: PointBased::new("pbvi", model, &|| termination.stop_requested(started))?,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            growing: config.max_points > 1,
            config,
            steps: 0,
        })
    }

    /// The number of belief points.
    pub fn points(&self) -> usize {
        self.core.points.len()
    }

    fn expand(&mut self) {
        let n = self.core.points.len();
        let n_a = self.core.dynamics.num_actions();
        for k in 0..n {
            if self.core.points.len() >= self.config.max_points {
                return;
            }
            let o = match self.config.expansion {
                Expansion::Stochastic => {
                    let a = uniform_index(&mut self.rng, n_a);
                    self.core.sample_outcome(k, a, &mut self.rng)
                }
                Expansion::Greedy => {
                    // The farthest candidate; ties (common on a mixed-observability model,
                    // where every candidate at an observed part without points is 2 away) go
                    // to a uniform choice among them, not to the first action.
                    let mut best = (f64::NEG_INFINITY, 0);
                    let mut ties = 0u32;
                    for a in 0..n_a {
                        let o = self.core.sample_outcome(k, a, &mut self.rng);
                        let (x, idx, p) = self.core.points.posteriors.get(o);
                        let dist = self.core.points.distance(x, idx, p);
                        if dist > best.0 + SAME_POINT {
                            best = (dist, o);
                            ties = 1;
                        } else if dist >= best.0 - SAME_POINT {
                            ties += 1;
                            if uniform_index(&mut self.rng, ties as usize) == 0 {
                                best.1 = o;
                            }
                        }
                    }
                    best.1
                }
            };
            self.core.add_posterior(o);
        }
    }
}

impl Solver for Pbvi<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "pbvi"
    }

    fn parameters(&self) -> SolverParameters {
        SolverParameters::Pbvi(self.config.clone())
    }

    fn step(&mut self) -> f64 {
        if self.steps > 0 && self.steps.is_multiple_of(self.config.expand_every as u64) {
            let before = self.core.points.len();
            self.expand();
            // An expansion may find nothing new by chance; the set is complete only when it
            // is full or holds every successor of every point.
            self.growing = self.core.points.len() < self.config.max_points
                && (self.core.points.len() > before || !self.core.closed());
        }
        self.steps += 1;
        let core = &mut self.core;
        let old: Vec<f64> = (0..core.points.len())
            .map(|k| value_at(&core.lower, &core.points, k).1)
            .collect();
        let mut new = core.lower.blind_only();
        for &x in core.points.by_x.keys() {
            new.clear(x as usize);
        }
        for (k, &before) in old.iter().enumerate() {
            let (a, value) = backup_point(
                &core.dynamics,
                &core.lower,
                &core.points,
                k,
                &mut core.scratch,
            );
            let x = core.points.beliefs.observed(k);
            if value >= before {
                new.insert(x, a, &core.scratch.vector);
            } else {
                let (id, _) = value_at(&core.lower, &core.points, k);
                let (a, v) = core.lower.vector(x, id);
                let v = v.to_vec();
                new.insert(x, a, &v);
            }
        }
        core.lower = new;
        if self.growing {
            return f64::INFINITY;
        }
        core.largest_change(&old)
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        self.core.finish()
    }

    fn bounds_b0(&self) -> Option<(f64, f64)> {
        Some((self.core.value_b0(), f64::INFINITY))
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(self.core.heap_bytes())
    }
}

/// Solves `model` by PBVI.
pub fn solve_pbvi(
    model: &Momdp,
    config: PbviConfig,
    termination: &Termination,
    observer: impl FnMut(&Progress),
) -> Result<Solved<AlphaVectorPolicy>, SolverError> {
    let started = Instant::now();
    let solver = Pbvi::new_within(model, config, termination, started)?;
    Ok(run_since(started, solver, termination, observer))
}

/// Perseus: randomised point-based backups over a fixed belief set.
///
/// The set is collected up front by random walks from b0 (uniform random actions, sampled
/// outcomes, restarting after `walk_length` steps) until it holds `points` distinct beliefs
/// (or the walks stop finding new ones). Each step is one Perseus stage: until every point's
/// value has not fallen below its value at the start of the stage, back up a random point
/// not yet improved, keep the new vector if it does not lower that point's value (or else the
/// point's old best vector), and mark the points of the same x the vector improves.
#[derive(Debug)]
pub struct Perseus<'m> {
    core: PointBased<'m>,
    config: PerseusConfig,
    rng: ChaCha8Rng,
}

impl<'m> Perseus<'m> {
    /// Perseus on `model`, collecting its belief set now; refuses a model whose discount is
    /// not below 1, or a configuration without points or walk length.
    pub fn new(model: &'m Momdp, config: PerseusConfig) -> Result<Self, SolverError> {
        Self::new_within(model, config, &Termination::new(0.0)?, Instant::now())
    }

    /// Like [`Perseus::new`], but collecting stops early, keeping the points collected so
    /// far, once `termination`'s interrupt flag is set, its time limit (counted from
    /// `started`) has passed or its memory limit is reached: collecting a large set takes
    /// time and memory, and [`run_since`] then stops at once for the same reason.
    pub fn new_within(
        model: &'m Momdp,
        config: PerseusConfig,
        termination: &Termination,
        started: Instant,
    ) -> Result<Self, SolverError> {
        if config.points == 0 || config.walk_length == 0 {
            return Err(SolverError::InvalidParameter {
                name: if config.points == 0 {
                    "points"
                } else {
                    "walk length"
                },
                reason: "Perseus needs at least one belief point and one step per walk".into(),
            });
        }
        if !(0.0..=1.0).contains(&config.guided) {
            return Err(SolverError::InvalidParameter {
                name: "guided share",
                reason: format!("{} is not in [0, 1]", config.guided),
            });
        }
        let mut perseus = Perseus {
            core: PointBased::new("perseus", model, &|| termination.stop_requested(started))?,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
        };
        let fib = if perseus.config.guided > 0.0 {
            FastInformedBound::new(model, start_sweep(model))?
                .converged_upper(start_residual(model), START_MAX_SWEEPS, &|| {
                    termination.stop_requested(started)
                })
                .0
        } else {
            Vec::new()
        };
        perseus.collect(&fib, termination, started);
        Ok(perseus)
    }

    /// The number of belief points.
    pub fn points(&self) -> usize {
        self.core.points.len()
    }

    /// The action best for the upper bound `fib` (indexed `s * actions + a`) at point k.
    fn guide(&self, fib: &[f64], k: usize) -> usize {
        let model = self.core.dynamics.model;
        let n_a = model.num_actions();
        let (x, idx, p) = self.core.points.beliefs.get(k);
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

    fn collect(&mut self, fib: &[f64], termination: &Termination, started: Instant) {
        let stop = |core: &PointBased<'_>| {
            termination.stop_requested(started)
                || termination
                    .memory_limit_bytes()
                    .is_some_and(|limit| core.heap_bytes() >= limit)
        };
        let mut steps = 0u64;
        let n_a = self.core.dynamics.num_actions();
        let starts: Vec<(f64, usize)> = self.core.initial.clone();
        let weights: Vec<f64> = starts.iter().map(|&(w, _)| w).collect();
        let total: f64 = weights.iter().sum();
        // Walks stop when a budget of steps runs out, for belief spaces with few beliefs.
        let mut budget = 50 * self.config.points as u64 + 1000;
        while self.core.points.len() < self.config.points && budget > 0 {
            let mut k = starts[sample_weighted(&mut self.rng, &weights, total)].1;
            for _ in 0..self.config.walk_length {
                if self.core.points.len() >= self.config.points || budget == 0 {
                    break;
                }
                budget -= 1;
                steps += 1;
                if steps.is_multiple_of(256) && stop(&self.core) {
                    return;
                }
                let a = if !fib.is_empty() && unit_f64(&mut self.rng) < self.config.guided {
                    self.guide(fib, k)
                } else {
                    uniform_index(&mut self.rng, n_a)
                };
                let o = self.core.sample_outcome(k, a, &mut self.rng);
                let (x, idx, p) = self.core.points.posteriors.get(o);
                let found = self.core.points.by_x.get(&(x as u32)).and_then(|list| {
                    list.iter().copied().find(|&j| {
                        let (_, ji, jp) = self.core.points.beliefs.get(j as usize);
                        l1_distance(idx, p, ji, jp) <= SAME_POINT
                    })
                });
                k = match found {
                    Some(j) => j as usize,
                    None => {
                        self.core.add_posterior(o);
                        self.core.points.len() - 1
                    }
                };
            }
        }
    }
}

impl Solver for Perseus<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "perseus"
    }

    fn parameters(&self) -> SolverParameters {
        SolverParameters::Perseus(self.config.clone())
    }

    fn step(&mut self) -> f64 {
        let core = &mut self.core;
        let n = core.points.len();
        let old: Vec<f64> = (0..n)
            .map(|k| value_at(&core.lower, &core.points, k).1)
            .collect();
        let mut new = core.lower.blind_only();
        for &x in core.points.by_x.keys() {
            new.clear(x as usize);
        }
        let mut improved = vec![false; n];
        let mut todo: Vec<u32> = (0..n as u32).collect();
        while !todo.is_empty() {
            let pick = uniform_index(&mut self.rng, todo.len());
            let k = todo[pick] as usize;
            let x = core.points.beliefs.observed(k);
            let (a, value) = backup_point(
                &core.dynamics,
                &core.lower,
                &core.points,
                k,
                &mut core.scratch,
            );
            let vector = if value >= old[k] {
                (a, std::mem::take(&mut core.scratch.vector))
            } else {
                let (id, _) = value_at(&core.lower, &core.points, k);
                let (a, v) = core.lower.vector(x, id);
                (a, v.to_vec())
            };
            new.insert(x, vector.0, &vector.1);
            improved[k] = true;
            // Another point is done only if the new vector raises its value: a vector that
            // merely ties (the blind vectors are fixed points of their own backups) would
            // otherwise end the step before any point gained anything.
            for &j in &core.points.by_x[&(x as u32)] {
                let j = j as usize;
                if !improved[j] {
                    let (_, ji, jp) = core.points.beliefs.get(j);
                    let gain = sparse_dot(ji, jp, &vector.1) - old[j];
                    if gain > RAISES * old[j].abs().max(1.0) {
                        improved[j] = true;
                    }
                }
            }
            todo.retain(|&j| !improved[j as usize]);
            core.scratch.vector = vector.1;
        }
        core.lower = new;
        core.largest_change(&old)
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        self.core.finish()
    }

    fn bounds_b0(&self) -> Option<(f64, f64)> {
        Some((self.core.value_b0(), f64::INFINITY))
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(self.core.heap_bytes())
    }
}

/// Solves `model` by Perseus.
pub fn solve_perseus(
    model: &Momdp,
    config: PerseusConfig,
    termination: &Termination,
    observer: impl FnMut(&Progress),
) -> Result<Solved<AlphaVectorPolicy>, SolverError> {
    let started = Instant::now();
    let solver = Perseus::new_within(model, config, termination, started)?;
    Ok(run_since(started, solver, termination, observer))
}
