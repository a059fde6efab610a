//! Heuristic search with an upper and a lower bound, in the style of HSVI2 (Smith & Simmons
//! 2005) and SARSOP (Kurniawati, Hsu & Lee 2008), over beliefs (x, b(y)) of a
//! mixed-observability model.
//!
//! - **Bounds.** The lower bound is a set of alpha vectors per observed part x (over x's hidden
//!   values), starting from the best blind policy and, where the model has several observed
//!   parts, the values of one observed-part policy per position of a hidden value (see
//!   `bounds/start.rs`). The upper bound is the smaller of the fast
//!   informed bound and a sawtooth interpolation ([`Sawtooth`](crate::bounds::sawtooth::Sawtooth)) whose corners start at
//!   FIB's `max_a Q(s, a)`; so it starts at FIB and never exceeds it. Both starting bounds are
//!   iterated tightly and shifted by their convergence margin, so they are guaranteed bounds.
//! - **Belief tree.** Beliefs reached from b0 are nodes; a node's children, per action, are its
//!   outcomes (x', z) with their probability and posterior, computed once. Equal beliefs
//!   reached along different paths share a node. Each node caches its bounds and, because
//!   vectors and points carry growing serial numbers, refreshes them by scanning only what was
//!   added since.
//! - **Trials.** Each [`Solver::step`] is one trial: from b0, follow the action best by the
//!   upper bound and the outcome with the largest weighted excess gap, with SARSOP's targets
//!   L and U, until the node's gap is small (`≤ κ ε γ^-t`) or its upper bound cannot help the
//!   targets; then back both bounds up along the path, deepest first (a new alpha vector where
//!   the lower bound improves, a new sawtooth point or a lower corner where the upper bound
//!   does). The trial precision ε is `trial_fraction` times the gap at b0.
//! - **Corner trials and sweeps.** On flat models of at most 4,096 states some trials start
//!   from a corner (a belief certain of one state) instead of b0, since the upper bound
//!   everywhere leans on the corner values ([`CornerTrials`] says when); and on those
//!   models, once the trials have done enough work, the upper bound is swept over the
//!   whole belief graph, each node
//!   following the point it was interpolated from and the corners, each expanded node backed
//!   up from its children (GapMin's augmented model, Poupart, Kim & Kim 2011); a child's
//!   upper bound is scanned only when its action may be the best one; and a child's belief
//!   leaves its smallest entries to the corners (a tail of mass about 1e-3 of the relative
//!   gap), so that beliefs are sparse and shared.
//! - **Pruning.** A new vector removes the vectors of its x it dominates pointwise; when an
//!   x's vectors have grown by `prune_growth` since the last pruning, those best at none of
//!   x's expanded beliefs are dropped (SARSOP's pruning over the sampled beliefs), and the
//!   sawtooth points implied by another are dropped likewise, each point checked against
//!   the points stored after it and since the last pruning only (`Sawtooth::prune`).
//!
//! The files, one concern each (each imports only this file's struct and the leaf files, so
//! no two import each other): `settings.rs` ([`SearchConfig`], [`UpperBound`]); `node.rs`
//! (the graph's records: nodes, edges, children); `corners.rs` (when a trial starts from a
//! corner); `graph.rs` (nodes found or made, their starting bounds, expansion, tails);
//! `refresh.rs` (a node's bounds kept current, Q-values from the children); `trials.rs` (the
//! descent and the backups); `sweeps.rs` (the upper bound swept over the graph);
//! `pruning.rs`; and this file, the search's state, its set-up and the [`Solver`] impl.
//!
//! Each step is one trial and reports both bounds at b0 ([`Step::Gap`]), to which the run's
//! gap target applies (absolute, or relative to the lower bound); the observer sees both
//! bounds after every trial. A trial checks the budget at every step of its descent and
//! before every backup and, when told to stop, leaves the rest of its path without backups
//! (every bound it holds is still a bound); its pruning and sweeps check it too (every 1,024
//! nodes or 256 points, every 4,096 nodes) and stop with what they have done. The search is deterministic: it draws no random numbers, and every sum runs in a
//! fixed order.

mod corners;
mod graph;
mod node;
mod pruning;
mod refresh;
mod settings;
mod sweeps;
mod trials;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};
use tandem_pomdp::hash::FastMap;
use tandem_pomdp::{AlphaVectorPolicy, Momdp};

use self::corners::CornerTrials;
use self::node::{Child, Edge, Node, Tail};
pub use self::settings::{SearchConfig, UnknownUpperBound, UpperBound};
use crate::bounds::alpha_set::{AlphaSet, VectorId};
use crate::bounds::sawtooth::Sawtooth;
use crate::bounds::start::{StartSweeps, search_start};
use crate::core::branches::{Branches, Dynamics};
use crate::core::budget::Budget;
use crate::core::memory::{MemoryGauge, map_bytes, vec_bytes};
use crate::core::run::{Solution, Solver, Step};
use crate::core::simplex::PackingLp;
use crate::core::sparse::{BeliefArena, sparse_of};
use crate::error::{SolverError, check_discounted};

/// Trials from the corners (the beliefs certain of one state) run only on flat models of
/// at most this many states (one node per state is made at the start).
const CORNER_TRIALS_MAX_STATES: usize = 4096;

/// Counters of a search, for reports and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Trials run.
    pub trials: u64,
    /// Belief nodes in the tree.
    pub nodes: usize,
    /// Nodes whose outcomes were computed.
    pub expanded: usize,
    /// Backups done (each of both bounds at one node).
    pub backups: u64,
    /// Alpha vectors stored beyond the blind ones.
    pub vectors: usize,
    /// Sawtooth points stored.
    pub points: usize,
    /// Trials that started from a corner (a belief certain of one state) instead of b0.
    pub corner_trials: u64,
    /// Sweeps of the upper bound over the belief graph.
    pub sweeps: u64,
    /// The sweeps of the starting bounds.
    pub start: StartSweeps,
}

/// The SARSOP-style heuristic search (in the manner of HSVI2 and SARSOP); see the module
/// documentation.
#[derive(Debug)]
pub struct SarsopStyleSearch<'m> {
    d: Dynamics<'m>,
    config: SearchConfig,
    fib: Vec<f64>,
    lower: AlphaSet,
    upper: Sawtooth,
    nodes: Vec<Node>,
    beliefs: BeliefArena,
    edges: Vec<Edge>,
    children: Vec<Child>,
    dedup: FastMap<u64, u32>,
    roots: Vec<(f64, u32)>,
    /// The expanded nodes of each observed part (the beliefs pruning keeps vectors for).
    expanded_of: FastMap<u32, Vec<u32>>,
    branches: Branches,
    dense: Vec<f64>,
    lp: PackingLp,
    path: Vec<u32>,
    q_lo: Vec<f64>,
    q_up: Vec<f64>,
    vector: Vec<f64>,
    ids: Vec<VectorId>,
    keys: Vec<(u32, u32)>,
    touched: Vec<u32>,
    fresh: Vec<u32>,
    /// Consecutive trials that improved no bound anywhere; each halves ε for the next.
    stalled: u32,
    corners: Option<CornerTrials>,
    /// Child bounds refreshed since the last sweep of the upper bound.
    refreshed: usize,
    /// Scratch: actions in order of their upper bound.
    order: Vec<usize>,
    /// The most probability a new child's belief moves into the corners, on the models with
    /// corner trials (set before each trial).
    tail_mass: f64,
    /// Per child (on the models with corner trials): what its posterior left to the corners
    /// and the bounds at the posterior itself ([`Tail`], [`SarsopStyleSearch::truncate`]).
    tails: Vec<Tail>,
    /// Whether posteriors leave tails to the corners: on the models with corner trials whose
    /// observations are noisy ([`graph::tails_pay`]).
    tails_on: bool,
    /// The entries the tails left to the corners (hidden value, posterior probability).
    tail_idx: Vec<u32>,
    tail_p: Vec<f64>,
    /// Scratch of [`SarsopStyleSearch::truncate`]: the kept belief and the entries' order.
    kept_idx: Vec<u32>,
    kept_p: Vec<f64>,
    by_mass: Vec<usize>,
    stats: SearchStats,
    memory: MemoryGauge,
}

impl<'m> SarsopStyleSearch<'m> {
    /// The search on `model`, with its starting bounds computed now within `budget` (which
    /// stops them iterating early, keeping valid, looser bounds: on a large model they take
    /// seconds, and the run loop then stops at once too); refuses a model whose discount is
    /// not below 1, or settings out of range.
    pub fn new(
        model: &'m Momdp,
        config: SearchConfig,
        budget: &Budget,
    ) -> Result<Self, SolverError> {
        check_discounted("sarsop", model.discount())?;
        for (name, v, ok) in [
            (
                "trial fraction",
                config.trial_fraction,
                config.trial_fraction > 0.0,
            ),
            ("kappa", config.kappa, config.kappa >= 0.0),
            (
                "prune growth",
                config.prune_growth,
                config.prune_growth >= 0.0,
            ),
            (
                "start precision",
                config.start_precision,
                config.start_precision > 0.0,
            ),
        ] {
            if !(v.is_finite() && ok) {
                return Err(SolverError::InvalidParameter {
                    name,
                    reason: format!("{v} is out of range"),
                });
            }
        }
        let start = search_start(model, config.start_precision, budget);
        let upper = Sawtooth::from_q(model, &start.fib);
        let policies: Vec<(&[u32], &[f64])> = start
            .policies
            .iter()
            .map(|p| (&p.actions[..], &p.values[..]))
            .collect();
        let lower = AlphaSet::with_policies(model, &start.blind, &policies);
        let fib = start.fib;
        let max_hidden = (0..model.num_observed())
            .map(|x| model.hidden_len(x))
            .max()
            .unwrap_or(1);
        let n_a = model.num_actions();
        let mut search = SarsopStyleSearch {
            d: Dynamics::new(model),
            config,
            fib,
            lower,
            upper,
            nodes: Vec::new(),
            beliefs: BeliefArena::new(),
            edges: Vec::new(),
            children: Vec::new(),
            dedup: FastMap::default(),
            roots: Vec::new(),
            expanded_of: FastMap::default(),
            branches: Branches::default(),
            dense: vec![0.0; max_hidden],
            lp: PackingLp::default(),
            path: Vec::new(),
            q_lo: vec![0.0; n_a],
            q_up: vec![0.0; n_a],
            vector: Vec::new(),
            ids: Vec::new(),
            keys: Vec::new(),
            touched: Vec::new(),
            fresh: Vec::new(),
            stalled: 0,
            corners: None,
            refreshed: 0,
            order: Vec::new(),
            tail_mass: 0.0,
            tails: Vec::new(),
            tails_on: false,
            tail_idx: Vec::new(),
            tail_p: Vec::new(),
            kept_idx: Vec::new(),
            kept_p: Vec::new(),
            by_mass: Vec::new(),
            stats: SearchStats {
                start: start.sweeps,
                ..SearchStats::default()
            },
            memory: MemoryGauge::default(),
        };
        for (w, b) in model.initial_beliefs() {
            let (idx, p) = sparse_of(b.probs());
            let node = search.node_for(b.observed(), &idx, &p);
            search.roots.push((w, node));
        }
        if model.num_observed() == 1 && model.num_states() <= CORNER_TRIALS_MAX_STATES {
            let nodes = (0..model.num_states() as u32)
                .map(|y| search.node_for(0, &[y], &[1.0]))
                .collect();
            search.corners = Some(CornerTrials::new(nodes));
            search.tails_on = graph::tails_pay(model);
        }
        Ok(search)
    }

    /// The bounds at b0 now: (lower, upper).
    pub fn bounds(&self) -> (f64, f64) {
        let mut lo = 0.0;
        let mut up = 0.0;
        for &(w, n) in &self.roots {
            let node = &self.nodes[n as usize];
            lo += w * node.lo;
            up += w * node.up;
        }
        (lo, up.max(lo))
    }

    /// The search's counters.
    pub fn stats(&self) -> SearchStats {
        SearchStats {
            nodes: self.nodes.len(),
            vectors: self.lower.stored(),
            points: self.upper.total_points(),
            ..self.stats
        }
    }

    /// Whether this is a flat model small enough for corner trials, and so also for sweeps
    /// of the upper bound, children scanned only when their action may be best
    /// ([`SarsopStyleSearch::q_values`]) and tails left to the corners
    /// ([`SarsopStyleSearch::truncate`]); on the domain's models a refresh costs about what
    /// a sweep's visit does, and these would cost more than they give.
    #[inline]
    fn corner_model(&self) -> bool {
        self.corners.is_some()
    }
}

impl Solver for SarsopStyleSearch<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "sarsop"
    }

    fn step(&mut self, budget: &Budget) -> Step {
        if let Err(stop) = self.trial(budget) {
            return Step::Stopped(stop);
        }
        let (lower, upper) = self.bounds();
        Step::Gap { lower, upper }
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let (lo, up) = self.bounds();
        let policy = AlphaVectorPolicy::new(self.lower.to_alpha_vectors(self.d.model));
        let mut solution = Solution::new(policy, lo);
        solution.lower_b0 = Some(lo);
        solution.upper_b0 = Some(up);
        solution
    }

    fn bounds_b0(&self) -> Option<(f64, f64)> {
        Some(self.bounds())
    }

    fn memory_bytes(&self) -> usize {
        self.memory.read(|| {
            vec_bytes(&self.nodes)
                + self.beliefs.heap_bytes()
                + vec_bytes(&self.edges)
                + vec_bytes(&self.children)
                + vec_bytes(&self.tails)
                + vec_bytes(&self.tail_idx)
                + vec_bytes(&self.tail_p)
                + map_bytes(&self.dedup)
                + map_bytes(&self.expanded_of)
                + self.expanded_of.values().map(vec_bytes).sum::<usize>()
                + self.lower.heap_bytes()
                + self.upper.heap_bytes()
        })
    }
}
