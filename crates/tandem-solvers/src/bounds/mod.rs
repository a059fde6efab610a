//! The two classic bounds that point-based and search solvers start from: the fast informed
//! bound (Hauskrecht 2000), an upper bound with one alpha vector per action per observed part,
//! and the best blind policy, a lower bound with one vector per action: the value of repeating
//! that action forever.
//!
//! Both are value iterations on (s, a) tables, starting at 0, whose residual is the largest
//! absolute change of an entry in a sweep:
//!
//! - FIB: `Q(s, a) = R(s, a) + γ Σ_(x', z) max_a' Σ_s' T(s, a, s') O(a, s', z) Q(s', a')`, the
//!   observation (x', z) seen before the next action is chosen but the hidden part not;
//! - blind: `V_a(s) = R(s, a) + γ Σ_s' T(s, a, s') V_a(s')`.
//!
//! Both operators are γ-contractions in the largest-entry norm, so after a sweep with residual
//! r the fixed point is within `γ r / (1 - γ)` of the table; the reports' `upper_b0` (FIB) and
//! `lower_b0` (blind) add or subtract that margin, so they are guaranteed bounds at any
//! residual, and the solvers that start from these bounds shift the tables by it.
//!
//! This tier also holds what the solvers above it start from ([`upper_start`],
//! [`lower_start`]: both bounds iterated tightly within the run's budget, then shifted by
//! their margin) and the bound structures they grow: the [`sawtooth`] upper bound and the
//! [`alpha_set`] of lower-bound vectors.

pub(crate) mod alpha_set;
pub(crate) mod blind;
pub(crate) mod fib;
pub(crate) mod sawtooth;
pub(crate) mod start;

use tandem_pomdp::{AlphaVectors, Momdp};

use crate::core::budget::Budget;
use crate::core::sweep::Sweep;
use crate::error::SolverError;

/// The margin `γ r / (1 - γ)` between a table with residual `r` and the fixed point.
pub(crate) fn margin(discount: f64, residual: f64) -> f64 {
    discount * residual / (1.0 - discount)
}

/// Alpha vectors from an (s, a) table: for each x, one vector per action over x's hidden
/// values.
fn table_vectors(model: &Momdp, table: &[f64]) -> AlphaVectors {
    let n_a = model.num_actions();
    let mut vector = Vec::new();
    AlphaVectors::from_fn(model, |x, push| {
        for a in 0..n_a {
            vector.clear();
            vector.extend(model.states_of(x).map(|s| table[s * n_a + a]));
            push(a, &vector);
        }
    })
}

/// The sweep kind of the starting bounds of the point-based and search solvers: Jacobi (in
/// parallel, bit-identical on any number of threads) on large models, where it is faster on
/// two cores despite needing more sweeps, Gauss-Seidel on small ones.
pub(crate) fn start_sweep(model: &Momdp) -> Sweep {
    if model.num_states() >= 20_000 {
        Sweep::Jacobi
    } else {
        Sweep::GaussSeidel
    }
}

/// The sweeps the starting bounds of the point-based and search solvers may take at most
/// (a model with a discount near 1 converges slowly; the margin keeps the bound valid).
pub(crate) const START_MAX_SWEEPS: u64 = 100_000;

/// The residual the starting bounds are iterated to, relative to the value scale
/// `max |R| / (1 - γ)` (the bounds are then shifted by their margin, so they stay valid).
const START_RESIDUAL: f64 = 1e-12;

/// The starting residual for `model`.
pub(crate) fn start_residual(model: &Momdp) -> f64 {
    let (lo, hi) = model.reward_range();
    let scale = lo.abs().max(hi.abs()).max(1.0) / (1.0 - model.discount());
    START_RESIDUAL * scale
}

/// The fast informed bound as a solver above this tier starts from: iterated to
/// [`start_residual`] (at most [`START_MAX_SWEEPS`] sweeps, fewer if `budget` says stop after
/// the first) and raised by its margin; the (s, a) table.
pub(crate) fn upper_start(model: &Momdp, budget: &Budget) -> Result<Vec<f64>, SolverError> {
    let (table, _) = fib::FastInformedBound::new(model, start_sweep(model))?.converged_upper(
        start_residual(model),
        START_MAX_SWEEPS,
        budget,
    );
    Ok(table)
}

/// The best blind policy as a solver above this tier starts from: iterated like
/// [`upper_start`] with `sweep` and lowered by its margin; the (s, a) table.
pub(crate) fn lower_start(
    model: &Momdp,
    sweep: Sweep,
    budget: &Budget,
) -> Result<Vec<f64>, SolverError> {
    Ok(blind::BlindBound::new(model, sweep)?.converged_lower(
        start_residual(model),
        START_MAX_SWEEPS,
        budget,
    ))
}
