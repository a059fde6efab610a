//! Exact value iteration with incremental pruning (Cassandra, Littman & Zhang 1997), per
//! observed part x, for tiny models: it validates the approximate solvers.
//!
//! One iteration turns the vector sets Γ(x') into new sets Γ'(x): for each action a and each
//! outcome (x', z) of a from x, the projections
//! `g_α(y) = γ Σ_s' T((x, y), a, s') O(a, s', z) α(s')` of every α ∈ Γ(x') are pruned, then
//! cross-summed into `R(·, a)` one outcome at a time, pruning after each sum (the
//! "incremental" part); the union over actions is pruned once more. Pruning removes pointwise
//! dominated vectors, then keeps only vectors that are the best somewhere on x's belief
//! simplex, found by Lark's filtering with one linear program per candidate
//! ([`crate::lp`]): a vector is kept when some belief b makes it beat every kept vector by
//! more than the tolerance.
//!
//! The iteration starts from the best blind policy's vectors, which no backup lowers, so the
//! values rise monotonically to the optimum. The step's residual is
//! `max_b (V_t+1(b) - V_t(b))` (one linear program per new vector) and, since the backup is a
//! γ-contraction, the optimum lies within `(γ r + e) / (1 - γ)` above V_t+1, e being what
//! the iteration's prunings may lose to their tolerance: the solution reports V_t+1(b0) as
//! `lower_b0` and that much more as `upper_b0`.
//!
//! An iteration that runs past the deadline, sees the interrupt flag (its linear programs
//! check between pivots), or would build a cross-sum larger than the memory limit, is
//! abandoned and the previous sets are kept, so a run always ends on a complete iterate.
//!
//! The linear programs are solved by the small dense simplex method of
//! [`crate::core::simplex`]: the programs have a few dozen variables, and it stops between
//! pivots.

use serde::{Deserialize, Serialize};
use tandem_pomdp::{AlphaVectorPolicy, AlphaVectors, Momdp};

use crate::bounds::{lower_start, margin};
use crate::core::branches::Dynamics;
use crate::core::budget::{Budget, Stop};
use crate::core::run::{Solution, Solver, Step};
use crate::core::simplex::{LinearProgram, LpOutcome, Relation};
use crate::core::sweep::Sweep;
use crate::error::{SolverError, check_discounted};

/// The most states a model may have for exact value iteration.
pub const EXACT_MAX_STATES: usize = 64;
/// The most bytes one cross-sum of exact value iteration may take unless the budget's memory
/// limit says otherwise.
pub const EXACT_DEFAULT_MEMORY: usize = 2 << 30;

/// The most hidden values an observed part may have (the dimension of its simplex).
pub const EXACT_MAX_HIDDEN: usize = 16;
/// The most actions.
pub const EXACT_MAX_ACTIONS: usize = 16;
/// The most outcomes (x', z) one action may have from one observed part.
pub const EXACT_MAX_OUTCOMES: usize = 32;

/// Exact value iteration's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactConfig {
    /// A vector is kept only if it beats the others somewhere by more than this times the
    /// value scale `max(1, max |R| / (1 - γ))` (the same margin serves pointwise dominance).
    /// Without it, vectors that differ by rounding only would all be kept, and the sets, and
    /// the cross-sums built from them, would grow without end.
    pub tolerance: f64,
}

impl ExactConfig {
    /// A relative tolerance of 1e-9.
    pub fn new() -> Self {
        ExactConfig { tolerance: 1e-9 }
    }
}

impl Default for ExactConfig {
    fn default() -> Self {
        ExactConfig::new()
    }
}

/// One vector: its action and values over x's hidden values.
#[derive(Clone, Debug, PartialEq)]
struct Alpha {
    action: u32,
    values: Vec<f64>,
}

/// Exact value iteration with incremental pruning; see the module documentation.
#[derive(Debug)]
pub struct IncrementalPruning<'m> {
    d: Dynamics<'m>,
    config: ExactConfig,
    sets: Vec<Vec<Alpha>>,
    /// The outcomes (x', z) of each (x, a), sorted: `outcomes[x * actions + a]`.
    outcomes: Vec<Vec<(u32, u32)>>,
    residual: f64,
    /// The pruning tolerance in value units.
    tolerance: f64,
    /// The most value one iteration's prunings may lose at a belief.
    pruning_loss: f64,
}

impl<'m> IncrementalPruning<'m> {
    /// Exact value iteration on `model`; refuses a model whose discount is not below 1 and a
    /// model above the size limits ([`EXACT_MAX_STATES`], [`EXACT_MAX_HIDDEN`],
    /// [`EXACT_MAX_ACTIONS`], [`EXACT_MAX_OUTCOMES`]).
    pub fn new(model: &'m Momdp, config: ExactConfig) -> Result<Self, SolverError> {
        check_discounted("exact", model.discount())?;
        if !(config.tolerance.is_finite() && config.tolerance >= 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "tolerance",
                reason: format!("{} is not a finite number at least 0", config.tolerance),
            });
        }
        let too_large = |what, size, limit| SolverError::ModelTooLarge {
            solver: "exact",
            what,
            size,
            limit,
        };
        if model.num_states() > EXACT_MAX_STATES {
            return Err(too_large("states", model.num_states(), EXACT_MAX_STATES));
        }
        if model.num_actions() > EXACT_MAX_ACTIONS {
            return Err(too_large("actions", model.num_actions(), EXACT_MAX_ACTIONS));
        }
        let hidden = (0..model.num_observed())
            .map(|x| model.hidden_len(x))
            .max()
            .unwrap_or(0);
        if hidden > EXACT_MAX_HIDDEN {
            return Err(too_large(
                "hidden values in one observed part",
                hidden,
                EXACT_MAX_HIDDEN,
            ));
        }
        let d = Dynamics::new(model);
        let n_a = model.num_actions();
        let mut outcomes = Vec::with_capacity(model.num_observed() * n_a);
        for x in 0..model.num_observed() {
            for a in 0..n_a {
                let mut keys: Vec<(u32, u32)> = model
                    .states_of(x)
                    .flat_map(|s| d.row(s, a).map(|i| d.group(i)).collect::<Vec<_>>())
                    .collect();
                keys.sort_unstable();
                keys.dedup();
                if keys.len() > EXACT_MAX_OUTCOMES {
                    return Err(too_large(
                        "outcomes (x', z) of one action",
                        keys.len(),
                        EXACT_MAX_OUTCOMES,
                    ));
                }
                outcomes.push(keys);
            }
        }
        let table = lower_start(model, Sweep::GaussSeidel, &Budget::unlimited())?;
        let (lo, hi) = model.reward_range();
        let scale = (lo.abs().max(hi.abs()) / (1.0 - model.discount())).max(1.0);
        let tolerance = config.tolerance * scale;
        // Each action's incremental cross-sums prune once per outcome and the union once more:
        // each pruning may drop a vector that was better by up to the tolerance somewhere.
        let most_outcomes = outcomes.iter().map(Vec::len).max().unwrap_or(0);
        let pruning_loss = tolerance * (most_outcomes + 2) as f64;
        let sets = (0..model.num_observed())
            .map(|x| {
                let vectors = (0..n_a)
                    .map(|a| Alpha {
                        action: a as u32,
                        values: model.states_of(x).map(|s| table[s * n_a + a]).collect(),
                    })
                    .collect();
                prune(vectors, tolerance, &|| false).expect("no budget to run out of")
            })
            .collect();
        Ok(IncrementalPruning {
            d,
            config,
            sets,
            outcomes,
            residual: f64::INFINITY,
            tolerance,
            pruning_loss,
        })
    }

    fn set_bytes(&self) -> usize {
        self.sets
            .iter()
            .flatten()
            .map(|alpha| std::mem::size_of::<Alpha>() + alpha.values.capacity() * 8)
            .sum()
    }

    /// The settings.
    pub fn config(&self) -> &ExactConfig {
        &self.config
    }

    /// The number of vectors of observed part x.
    pub fn count(&self, x: usize) -> usize {
        self.sets[x].len()
    }

    /// How far above the current iterate the optimum can be: `(γ r + e) / (1 - γ)` with r the
    /// residual and e the pruning loss (the iterate is at most e below the exact backup of
    /// the previous one, and the backup is a γ-contraction).
    fn gap_bound(&self) -> f64 {
        let g = self.d.model.discount();
        margin(g, self.residual) + self.pruning_loss / (1.0 - g)
    }

    /// The value at b0 of the current sets.
    fn value_b0(&self) -> f64 {
        let model = self.d.model;
        model
            .initial_beliefs()
            .iter()
            .map(|(w, b)| {
                w * self.sets[b.observed()]
                    .iter()
                    .map(|alpha| b.dot(&alpha.values))
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .sum()
    }

    /// The new set of x, or why the budget ran out.
    fn backup_x(&self, x: usize, budget: &Budget) -> Result<Vec<Alpha>, Stop> {
        let out_of_budget = || budget.stop().is_some();
        // A pruning gives up only once the budget says stop, which it then keeps saying.
        let stopped = || budget.stop().unwrap_or(Stop::Interrupted);
        let memory_limit = budget.memory_limit().unwrap_or(EXACT_DEFAULT_MEMORY);
        let model = self.d.model;
        let n_a = model.num_actions();
        let gamma = model.discount();
        let states = model.states_of(x);
        let tol = self.tolerance;
        let mut union: Vec<Alpha> = Vec::new();
        for a in 0..n_a {
            let reward: Vec<f64> = states.clone().map(|s| model.reward(s, a)).collect();
            let mut acc = vec![Alpha {
                action: a as u32,
                values: reward,
            }];
            for &(xn, z) in &self.outcomes[x * n_a + a] {
                let projections: Vec<Alpha> = self.sets[xn as usize]
                    .iter()
                    .map(|alpha| {
                        let values = states
                            .clone()
                            .map(|s| {
                                let mut v = 0.0;
                                for i in self.d.row(s, a) {
                                    if self.d.group(i) == (xn, z) {
                                        let e = self.d.entry(i);
                                        v += e.prob * alpha.values[self.d.local(e.next as usize)];
                                    }
                                }
                                gamma * v
                            })
                            .collect();
                        Alpha {
                            action: a as u32,
                            values,
                        }
                    })
                    .collect();
                let projections = prune(projections, tol, &out_of_budget).ok_or_else(stopped)?;
                let count = acc.len() * projections.len();
                let bytes = count * (std::mem::size_of::<Alpha>() + states.len() * 8);
                if bytes > memory_limit {
                    return Err(Stop::MemoryLimit);
                }
                if let Some(stop) = budget.stop() {
                    return Err(stop);
                }
                let mut sum = Vec::with_capacity(count);
                for u in &acc {
                    for w in &projections {
                        sum.push(Alpha {
                            action: a as u32,
                            values: u.values.iter().zip(&w.values).map(|(p, q)| p + q).collect(),
                        });
                    }
                }
                acc = prune(sum, tol, &out_of_budget).ok_or_else(stopped)?;
            }
            union.extend(acc);
        }
        prune(union, tol, &out_of_budget).ok_or_else(stopped)
    }
}

impl Solver for IncrementalPruning<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "exact"
    }

    fn step(&mut self, budget: &Budget) -> Step {
        let mut new = Vec::with_capacity(self.sets.len());
        for x in 0..self.sets.len() {
            match self.backup_x(x, budget) {
                Ok(set) => new.push(set),
                Err(stop) => return Step::Stopped(stop),
            }
        }
        let mut residual = 0.0f64;
        for (x, set) in new.iter().enumerate() {
            for alpha in set {
                match advantage(alpha, &self.sets[x], &|| budget.stop().is_some()) {
                    Ok(a) => residual = residual.max(a),
                    Err(Abandoned) => {
                        return Step::Stopped(budget.stop().unwrap_or(Stop::Interrupted));
                    }
                }
            }
        }
        self.sets = new;
        self.residual = residual;
        Step::Residual(residual)
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.d.model;
        let value_b0 = self.value_b0();
        let vectors = AlphaVectors::from_fn(model, |x, push| {
            for alpha in &self.sets[x] {
                push(alpha.action as usize, &alpha.values);
            }
        });
        let mut solution = Solution::new(AlphaVectorPolicy::new(vectors), value_b0);
        solution.lower_b0 = Some(value_b0);
        solution.upper_b0 = self
            .residual
            .is_finite()
            .then(|| value_b0 + self.gap_bound());
        solution
    }

    fn memory_bytes(&self) -> usize {
        self.set_bytes()
    }

    fn bounds_b0(&self) -> Option<(f64, f64)> {
        let lo = self.value_b0();
        let up = if self.residual.is_finite() {
            lo + self.gap_bound()
        } else {
            f64::INFINITY
        };
        Some((lo, up))
    }
}

/// `max_b (α·b - max_β β·b)` over the belief simplex, by linear programming; if the program
/// does not solve, the bound `min_β max_i (α_i - β_i)` (at least as large, since
/// `max_β β·b ≥ β·b` for each β), so that the residual is never underestimated. `Err` once
/// `stop` says so.
fn advantage(alpha: &Alpha, set: &[Alpha], stop: &dyn Fn() -> bool) -> Result<f64, Abandoned> {
    Ok(match witness(alpha, set, stop)? {
        Some((delta, _)) => delta,
        None => set
            .iter()
            .map(|beta| {
                alpha
                    .values
                    .iter()
                    .zip(&beta.values)
                    .map(|(a, b)| a - b)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .fold(f64::INFINITY, f64::min),
    })
}

/// A linear program stopped midway because the budget ran out.
struct Abandoned;

/// The belief where `alpha` beats every vector of `others` by the most, and by how much:
/// `max δ s.t. (u - α)·b + δ ≤ 0 for u in others, Σ b = 1, b ≥ 0`. `None` when the program
/// did not solve (then callers keep the vector, to be safe); `Err` once `stop` says so.
fn witness(
    alpha: &Alpha,
    others: &[Alpha],
    stop: &dyn Fn() -> bool,
) -> Result<Option<(f64, Vec<f64>)>, Abandoned> {
    let n = alpha.values.len();
    if others.is_empty() {
        let mut b = vec![0.0; n];
        b[0] = 1.0;
        return Ok(Some((f64::INFINITY, b)));
    }
    // Variables: b_1..b_n, δ+ and δ-.
    let mut objective = vec![0.0; n + 2];
    objective[n] = 1.0;
    objective[n + 1] = -1.0;
    let mut lp = LinearProgram::maximize(objective);
    for u in others {
        let mut row: Vec<f64> = u
            .values
            .iter()
            .zip(&alpha.values)
            .map(|(u, a)| u - a)
            .collect();
        row.push(1.0);
        row.push(-1.0);
        lp.constraint(row, Relation::LessEq, 0.0);
    }
    let mut simplex = vec![1.0; n];
    simplex.push(0.0);
    simplex.push(0.0);
    lp.constraint(simplex, Relation::Equal, 1.0);
    match lp.solve_until(stop) {
        LpOutcome::Optimal { x, value } => Ok(Some((value, x[..n].to_vec()))),
        LpOutcome::Stopped => Err(Abandoned),
        _ => Ok(None),
    }
}

/// Whether `u` is preferred to `w` at a tie: the lexicographically larger vector wins, so
/// every belief has a unique winner.
fn lexicographically_larger(u: &[f64], w: &[f64]) -> bool {
    for (a, b) in u.iter().zip(w) {
        if a != b {
            return a > b;
        }
    }
    false
}

/// The position in `set` of the best vector at belief `b` (ties lexicographically).
fn best_at(set: &[Alpha], b: &[f64]) -> usize {
    let mut best = 0;
    let mut best_v = f64::NEG_INFINITY;
    for (k, alpha) in set.iter().enumerate() {
        let v: f64 = alpha.values.iter().zip(b).map(|(a, p)| a * p).sum();
        if v > best_v + 1e-12
            || (v >= best_v - 1e-12 && lexicographically_larger(&alpha.values, &set[best].values))
        {
            best = k;
            best_v = v;
        }
    }
    best
}

/// The smallest set with the same upper surface: pointwise-dominated vectors removed, then
/// Lark's filtering with witness programs; `None` once `out_of_budget` says so (it is asked
/// before every program and every 64 dominance checks).
fn prune(set: Vec<Alpha>, tolerance: f64, out_of_budget: &dyn Fn() -> bool) -> Option<Vec<Alpha>> {
    if set.len() <= 1 {
        return Some(set);
    }
    // Pointwise dominance (and duplicates: of two equal vectors the first stays).
    let mut candidates: Vec<Alpha> = Vec::with_capacity(set.len());
    'next: for (i, w) in set.into_iter().enumerate() {
        if i % 64 == 63 && out_of_budget() {
            return None;
        }
        for u in &candidates {
            if u.values
                .iter()
                .zip(&w.values)
                .all(|(u, w)| *u >= w - tolerance)
            {
                continue 'next;
            }
        }
        candidates.retain(|u| {
            !u.values
                .iter()
                .zip(&w.values)
                .all(|(u, w)| *u <= w + tolerance)
        });
        candidates.push(w);
    }
    if candidates.len() <= 1 {
        return Some(candidates);
    }
    let n = candidates[0].values.len();
    let mut kept: Vec<Alpha> = Vec::new();
    // The best vector at each corner belongs to the upper surface.
    for i in 0..n {
        if candidates.is_empty() {
            break;
        }
        let mut corner = vec![0.0; n];
        corner[i] = 1.0;
        let k = best_at(&candidates, &corner);
        kept.push(candidates.swap_remove(k));
    }
    while let Some(w) = candidates.last() {
        // A program over many kept vectors can take milliseconds: ask before each.
        if out_of_budget() {
            return None;
        }
        let Ok(found) = witness(w, &kept, out_of_budget) else {
            return None;
        };
        match found {
            Some((delta, b)) if delta > tolerance => {
                let k = best_at(&candidates, &b);
                kept.push(candidates.swap_remove(k));
            }
            Some(_) => {
                candidates.pop();
            }
            None => {
                let w = candidates.pop().expect("not empty");
                kept.push(w);
            }
        }
    }
    Some(kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha(v: &[f64]) -> Alpha {
        Alpha {
            action: 0,
            values: v.to_vec(),
        }
    }

    #[test]
    fn pruning_keeps_exactly_the_vectors_of_the_upper_surface() {
        // Over two states: (1, 0) and (0, 1) at the corners, (0.6, 0.6) wins in the middle,
        // (0.9, 0.05) is below the others everywhere though no single vector dominates it
        // pointwise, and (0.5, 0) is dominated pointwise.
        let set = vec![
            alpha(&[1.0, 0.0]),
            alpha(&[0.9, 0.05]),
            alpha(&[0.0, 1.0]),
            alpha(&[0.6, 0.6]),
            alpha(&[0.5, 0.0]),
        ];
        let mut kept: Vec<Vec<f64>> = prune(set, 1e-9, &|| false)
            .unwrap()
            .into_iter()
            .map(|a| a.values)
            .collect();
        kept.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(kept, vec![vec![0.0, 1.0], vec![0.6, 0.6], vec![1.0, 0.0]]);
    }

    #[test]
    fn a_vector_that_only_touches_the_surface_is_dropped() {
        // (0.5, 0.5) meets the surface of (1, 0) and (0, 1) at one belief and never beats it.
        let set = vec![alpha(&[1.0, 0.0]), alpha(&[0.0, 1.0]), alpha(&[0.5, 0.5])];
        assert_eq!(prune(set, 1e-9, &|| false).unwrap().len(), 2);
    }
}
