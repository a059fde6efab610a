//! QMDP: value iteration on the full state, then `argmax_a Σ_y b(y) Q((x, y), a)` as an
//! alpha-vector policy with one vector per action per observed part.

use tandem_pomdp::{AlphaVectorPolicy, AlphaVectors, Momdp, value_at_initial};

use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{MdpArrays, Sweep};
use crate::error::SolverError;
use crate::mdp::value_iteration::ValueIteration;

/// QMDP (Littman, Cassandra & Kaelbling 1995): the MDP's Q values used as alpha vectors.
///
/// Each step is one value-iteration sweep. At the end, for every observed part x and action
/// a, the vector over x's hidden values is `values[i] = Q(states_of(x).start + i, a)`, with
/// Q computed from the final V. The value at a belief is an upper bound of the optimal
/// value (once converged); the action is the first in action order within 1e-9 of the best.
#[derive(Debug)]
pub struct Qmdp<'m> {
    vi: ValueIteration<'m>,
}

impl<'m> Qmdp<'m> {
    /// QMDP on `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        Ok(Qmdp {
            vi: ValueIteration::named("qmdp", model, sweep)?,
        })
    }

    /// Stops sweeping each closed part of the model once its residual is at most
    /// `residual` ([`ValueIteration::freezing_components`]).
    pub fn freezing_components(mut self, residual: f64) -> Self {
        self.vi = self.vi.freezing_components(residual);
        self
    }

    /// The current MDP values V(s).
    pub fn values(&self) -> &[f64] {
        self.vi.values()
    }
}

impl Solver for Qmdp<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "qmdp"
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.vi.sweep_once())
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.vi.model();
        let values = self.vi.into_values();
        let policy = qmdp_policy(model, &values);
        let value_b0 = value_at_initial(model, |b| policy.vectors.value(b)).unwrap_or(f64::NAN);
        Solution::new(policy, value_b0)
    }
}

/// The QMDP policy of `model` from MDP values `v` (one Bellman backup to get Q).
pub fn qmdp_policy(model: &Momdp, v: &[f64]) -> AlphaVectorPolicy {
    let mdp = MdpArrays::of_model(model);
    let n_a = model.num_actions();
    let mut q = vec![0.0; model.num_states() * n_a];
    for (s, row) in q.chunks_exact_mut(n_a).enumerate() {
        mdp.q_row(s, v, row);
    }
    let mut vector = Vec::new();
    let vectors = AlphaVectors::from_fn(model, |x, push| {
        let states = model.states_of(x);
        for a in 0..n_a {
            vector.clear();
            vector.extend(states.clone().map(|s| q[s * n_a + a]));
            push(a, &vector);
        }
    });
    AlphaVectorPolicy::new(vectors)
}
