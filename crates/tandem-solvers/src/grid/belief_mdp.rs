//! The belief-MDP solver: a Freudenthal grid of resolution m over each belief simplex, whose
//! vertices are the states of a finite MDP (successor beliefs interpolated by barycentric
//! weights), solved by the same value iteration as everything else here.
//!
//! From vertex b of observed part x, action a leads with probability P(x', z | b, a) to the
//! posterior b'; b' is replaced by its interpolating vertices on the grid of x', weighted by
//! their barycentric weights. The reward is R(b, a) = Σ_y b(y) R((x, y), a). The values at
//! the vertices upper-bound the optimal value (Lovejoy 1991), and so does their
//! interpolation at any belief, because the optimal value is convex.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{Belief, Momdp, Policy, first_best, value_at_initial};

use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{FiniteMdp, Sweep, ValueTable};
use crate::error::{SolverError, check_discounted};
use crate::grid::branches::{BranchScratch, for_each_branch};
use crate::grid::freudenthal::{FreudenthalGrid, Interpolator, grid_vertices};

/// Vertices per parallel task while building the grid MDP; fixed so that the work split
/// never depends on the machine.
const BUILD_CHUNK_VERTICES: usize = 4096;

/// How the belief-MDP solver is set up.
///
/// Its size is bounded by the run's [`Budget`]: a grid MDP needing more bytes than the
/// budget's memory limit is refused, before building on a lower estimate, and while
/// building as soon as what was built crosses it; without a limit only the grid's index range
/// (2^32 - 1 vertices) bounds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefMdpConfig {
    /// The grid resolution m (at least 1): vertices have every b(y) in {0, 1/m, ..., 1}.
    pub resolution: u32,
    /// The sweep kind of its value iteration.
    pub sweep: Sweep,
}

impl BeliefMdpConfig {
    /// Resolution `resolution` and `sweep`.
    pub fn new(resolution: u32, sweep: Sweep) -> Self {
        BeliefMdpConfig { resolution, sweep }
    }
}

impl Default for BeliefMdpConfig {
    /// The paper's resolution 2, Gauss-Seidel sweeps.
    fn default() -> Self {
        BeliefMdpConfig::new(2, Sweep::GaussSeidel)
    }
}

/// The belief-grid MDP and its value iteration. Building it (in [`BeliefMdp::new`], in
/// parallel, within the run's budget) enumerates every vertex's successors once; each
/// [`Solver::step`] is then one sweep over the grid MDP.
pub struct BeliefMdp {
    model: Arc<Momdp>,
    grid: FreudenthalGrid,
    mdp: FiniteMdp,
    table: ValueTable,
    sweep: Sweep,
}

impl std::fmt::Debug for BeliefMdp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BeliefMdp")
            .field("resolution", &self.grid.resolution())
            .field("vertices", &self.grid.len())
            .field("transitions", &self.mdp.cols.len())
            .field("sweep", &self.sweep)
            .finish()
    }
}

impl BeliefMdp {
    /// Builds the grid MDP of `model` within `budget`. Refuses an undiscounted model, a
    /// resolution of 0, and a grid over the budget's memory limit (with its size and the
    /// limit); stops building with [`SolverError::Stopped`] soon after the budget's interrupt
    /// flag is set or its deadline passes (a large grid takes seconds to build, and there is
    /// no policy before it is built).
    pub fn new(
        model: Arc<Momdp>,
        config: &BeliefMdpConfig,
        budget: &Budget,
    ) -> Result<Self, SolverError> {
        check_discounted("belief-mdp", model.discount())?;
        // Sized before anything is allocated: the vertices are counted in closed form, and
        // a grid whose estimate (the MDP's rows and the grid's own tables) passes the limit
        // is refused at once, however large its resolution.
        let vertices = grid_vertices(&model, config.resolution);
        // Every row has at least one entry: rewards, offsets, one (column, probability),
        // and the two value buffers.
        let per_vertex = model.num_actions() as u128 * (8 + 8 + 12) + 16;
        let estimate = vertices
            .saturating_mul(per_vertex)
            .saturating_add(FreudenthalGrid::table_bytes(&model, config.resolution));
        let limit = budget.memory_limit().map_or(u64::MAX, |l| l as u64);
        if config.resolution > 0 && vertices <= u32::MAX as u128 && estimate > limit as u128 {
            return Err(SolverError::GridTooManyBytes {
                resolution: config.resolution,
                vertices: vertices as u64,
                bytes: u64::try_from(estimate).unwrap_or(u64::MAX),
                limit,
            });
        }
        let grid = FreudenthalGrid::new(&model, config.resolution, u64::MAX)?;
        let mdp = build(&model, &grid, limit, budget)?;
        Ok(BeliefMdp {
            table: ValueTable::new(grid.len(), config.sweep),
            model,
            grid,
            mdp,
            sweep: config.sweep,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &FreudenthalGrid {
        &self.grid
    }

    /// The number of stored transitions of the grid MDP.
    pub fn transitions(&self) -> usize {
        self.mdp.cols.len()
    }

    /// Bytes held by the grid MDP's arrays.
    pub fn bytes(&self) -> usize {
        mdp_bytes(
            self.mdp.start.len(),
            self.mdp.cols.len(),
            self.mdp.rewards.len(),
        )
    }

    /// The current values at the vertices.
    pub fn values(&self) -> &[f64] {
        self.table.values()
    }
}

fn mdp_bytes(rows: usize, entries: usize, rewards: usize) -> usize {
    rows * 8 + entries * 12 + rewards * 8
}

impl Solver for BeliefMdp {
    type Output = BeliefGridPolicy;

    fn name(&self) -> &'static str {
        "belief-mdp"
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.table.sweep(&self.mdp.arrays(), self.sweep))
    }

    fn finish(self) -> Solution<BeliefGridPolicy> {
        let vertices = self.grid.len();
        let policy = BeliefGridPolicy {
            model: self.model,
            grid: self.grid,
            values: self.table.into_values(),
        };
        let value_b0 =
            value_at_initial(&policy.model, |b| Some(policy.value_at(b))).unwrap_or(f64::NAN);
        let mut solution = Solution::new(policy, value_b0);
        solution.grid_vertices = Some(vertices);
        solution
    }
}

/// The rows of a run of consecutive observed parts.
#[derive(Default)]
struct Piece {
    /// The end of each row, relative to the piece's first entry.
    ends: Vec<usize>,
    cols: Vec<u32>,
    probs: Vec<f64>,
    rewards: Vec<f64>,
}

/// One row's entries before merging: (vertex, order of arrival, probability).
type RowEntry = (u32, u32, f64);

fn build(
    model: &Momdp,
    grid: &FreudenthalGrid,
    limit: u64,
    budget: &Budget,
) -> Result<FiniteMdp, SolverError> {
    let vertices = grid.len();
    let tasks: Vec<std::ops::Range<usize>> = (0..vertices)
        .step_by(BUILD_CHUNK_VERTICES)
        .map(|v| v..(v + BUILD_CHUNK_VERTICES).min(vertices))
        .collect();
    let built = AtomicU64::new(0);
    let over = AtomicBool::new(false);
    let pieces: Vec<Option<Piece>> = tasks
        .into_par_iter()
        .map(|range| {
            if budget.stop().is_some() {
                return None;
            }
            build_piece(model, grid, range, &built, &over, limit)
        })
        .collect();
    if let Some(stop) = budget.stop() {
        return Err(SolverError::Stopped {
            during: "building the belief grid",
            stop,
        });
    }
    if over.load(Ordering::Relaxed) || pieces.iter().any(Option::is_none) {
        return Err(SolverError::GridTooManyBytes {
            resolution: grid.resolution(),
            vertices: vertices as u64,
            bytes: built.load(Ordering::Relaxed),
            limit,
        });
    }
    let pieces: Vec<Piece> = pieces.into_iter().flatten().collect();
    let rows = vertices * model.num_actions();
    let entries: usize = pieces.iter().map(|p| p.cols.len()).sum();
    let mut mdp = FiniteMdp {
        start: Vec::with_capacity(rows + 1),
        cols: Vec::with_capacity(entries),
        probs: Vec::with_capacity(entries),
        rewards: Vec::with_capacity(rows),
        actions: model.num_actions(),
        discount: model.discount(),
    };
    mdp.start.push(0);
    for piece in pieces {
        let offset = mdp.cols.len();
        mdp.start.extend(piece.ends.iter().map(|e| e + offset));
        mdp.cols.extend_from_slice(&piece.cols);
        mdp.probs.extend_from_slice(&piece.probs);
        mdp.rewards.extend_from_slice(&piece.rewards);
    }
    debug_assert_eq!(mdp.start.len(), rows + 1);
    Ok(mdp)
}

/// How many bytes a task builds between two looks at the shared memory count.
const BUILD_REPORT_BYTES: u64 = 1 << 20;

/// The rows of `vertices`, or `None` once the memory limit is crossed (by this task or
/// all of them together).
fn build_piece(
    model: &Momdp,
    grid: &FreudenthalGrid,
    vertices: std::ops::Range<usize>,
    built: &AtomicU64,
    over: &AtomicBool,
    limit: u64,
) -> Option<Piece> {
    if over.load(Ordering::Relaxed) {
        return None;
    }
    let n_a = model.num_actions();
    let mut piece = Piece::default();
    let mut branches = BranchScratch::default();
    let mut interpolator = Interpolator::default();
    let mut row: Vec<RowEntry> = Vec::new();
    let mut counted = 0u64;
    grid.for_each_vertex(vertices, |x, b| {
        if over.load(Ordering::Relaxed) {
            return;
        }
        let first = model.states_of(x).start;
        for a in 0..n_a {
            let reward = b
                .iter()
                .enumerate()
                .filter(|(_, p)| **p > 0.0)
                .map(|(i, p)| p * model.reward(first + i, a))
                .sum();
            row.clear();
            for_each_branch(model, x, b, a, &mut branches, |xn, _, p, posterior| {
                grid.interpolate_into(xn, posterior, &mut interpolator, |v, w| {
                    let arrival = row.len() as u32;
                    row.push((v as u32, arrival, p * w));
                });
            });
            push_merged(&mut piece, &mut row);
            piece.rewards.push(reward);
        }
        let bytes = mdp_bytes(piece.ends.len(), piece.cols.len(), piece.rewards.len()) as u64;
        if bytes - counted >= BUILD_REPORT_BYTES {
            let total = built.fetch_add(bytes - counted, Ordering::Relaxed) + bytes - counted;
            counted = bytes;
            if total > limit {
                over.store(true, Ordering::Relaxed);
            }
        }
    });
    let bytes = mdp_bytes(piece.ends.len(), piece.cols.len(), piece.rewards.len()) as u64;
    let total = built.fetch_add(bytes - counted, Ordering::Relaxed) + bytes - counted;
    if total > limit {
        over.store(true, Ordering::Relaxed);
    }
    (!over.load(Ordering::Relaxed)).then_some(piece)
}

/// Appends `row` to `piece` as one CSR row, columns increasing, equal columns summed in
/// their order of arrival.
fn push_merged(piece: &mut Piece, row: &mut [RowEntry]) {
    row.sort_unstable_by_key(|&(v, arrival, _)| (v, arrival));
    let mut i = 0;
    while i < row.len() {
        let v = row[i].0;
        let mut p = 0.0;
        while i < row.len() && row[i].0 == v {
            p += row[i].2;
            i += 1;
        }
        piece.cols.push(v);
        piece.probs.push(p);
    }
    piece.ends.push(piece.cols.len());
}

/// The values of a belief-grid policy as a policy file stores them: the resolution and the
/// value at every vertex (the grid itself is rebuilt from the model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefGridValues {
    /// The grid resolution m.
    pub resolution: u32,
    /// The value at every vertex, in vertex order.
    pub values: Vec<f64>,
}

/// The belief-MDP's policy: values at the grid vertices, interpolated at any belief, and
/// one-step lookahead on them.
///
/// Its value at a belief is the interpolation; its action is
/// `argmax_a R(b, a) + γ Σ_(x', z) P(x', z | b, a) · V_interp(b')`, the first action in
/// action order within 1e-9 of the best. It keeps the model (shared) for the lookahead.
#[derive(Clone)]
pub struct BeliefGridPolicy {
    model: Arc<Momdp>,
    grid: FreudenthalGrid,
    values: Vec<f64>,
}

impl std::fmt::Debug for BeliefGridPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BeliefGridPolicy")
            .field("resolution", &self.grid.resolution())
            .field("vertices", &self.grid.len())
            .finish()
    }
}

impl BeliefGridPolicy {
    /// The policy of stored values over `model`: the grid is rebuilt from the model and
    /// the resolution, and must have exactly one value per vertex.
    pub fn from_values(model: Arc<Momdp>, stored: BeliefGridValues) -> Result<Self, SolverError> {
        let vertices = grid_vertices(&model, stored.resolution);
        if vertices != stored.values.len() as u128 {
            return Err(SolverError::InvalidParameter {
                name: "belief-grid values",
                reason: format!(
                    "{} values for a grid of {vertices} vertices at resolution {}",
                    stored.values.len(),
                    stored.resolution
                ),
            });
        }
        let grid = FreudenthalGrid::new(&model, stored.resolution, u64::MAX)?;
        Ok(BeliefGridPolicy {
            model,
            grid,
            values: stored.values,
        })
    }

    /// The resolution and vertex values, for a policy file.
    pub fn to_values(&self) -> BeliefGridValues {
        BeliefGridValues {
            resolution: self.grid.resolution(),
            values: self.values.clone(),
        }
    }

    /// The grid.
    pub fn grid(&self) -> &FreudenthalGrid {
        &self.grid
    }

    /// The value at every vertex.
    pub fn vertex_values(&self) -> &[f64] {
        &self.values
    }

    /// The model the policy plans on.
    pub fn model(&self) -> &Arc<Momdp> {
        &self.model
    }

    /// The interpolated value at `belief`.
    pub fn value_at(&self, belief: &Belief) -> f64 {
        self.grid.interpolate_value(belief, &self.values)
    }

    /// The one-step lookahead value of every action at `belief`.
    pub fn q_values(&self, belief: &Belief) -> Vec<f64> {
        let model = &*self.model;
        let mut branches = BranchScratch::default();
        let mut interpolator = Interpolator::default();
        (0..model.num_actions())
            .map(|a| {
                let mut future = 0.0;
                for_each_branch(
                    model,
                    belief.observed(),
                    belief.probs(),
                    a,
                    &mut branches,
                    |xn, _, p, posterior| {
                        let mut v = 0.0;
                        self.grid
                            .interpolate_into(xn, posterior, &mut interpolator, |k, w| {
                                v += w * self.values[k]
                            });
                        future += p * v;
                    },
                );
                belief.expected_reward(model, a) + model.discount() * future
            })
            .collect()
    }
}

impl Policy for BeliefGridPolicy {
    fn action(&self, belief: &Belief, _rng: &mut dyn Rng) -> usize {
        first_best(&self.q_values(belief)).unwrap_or(0)
    }

    fn value(&self, belief: &Belief) -> Option<f64> {
        Some(self.value_at(belief))
    }
}
