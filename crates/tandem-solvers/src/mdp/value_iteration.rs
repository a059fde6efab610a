//! MDP value iteration on the full state s = (x, y), as if y were seen, and its greedy table
//! [`MdpPolicy`].

use rand::Rng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{Belief, Momdp, Policy};

use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{MdpArrays, Sweep, ValueTable};
use crate::error::{SolverError, check_discounted};

/// Value iteration over the model's states, treating the whole state as observed. V starts
/// at 0; each [`Solver::step`] is one sweep, whose [`Step::Residual`] is the largest absolute
/// change of a value.
#[derive(Debug)]
pub struct ValueIteration<'m> {
    model: &'m Momdp,
    sweep: Sweep,
    table: ValueTable,
    name: &'static str,
}

impl<'m> ValueIteration<'m> {
    /// Value iteration on `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        Self::named("value-iteration", model, sweep)
    }

    /// The same, refusing on behalf of another solver built on it.
    pub(crate) fn named(
        name: &'static str,
        model: &'m Momdp,
        sweep: Sweep,
    ) -> Result<Self, SolverError> {
        check_discounted(name, model.discount())?;
        Ok(ValueIteration {
            model,
            sweep,
            table: ValueTable::new(model.num_states(), sweep),
            name,
        })
    }

    /// Stops sweeping each closed part of the model (a set of states that no transition
    /// leaves or enters, such as one human type of a typed scenario) once a sweep changes
    /// none of its values by more than `residual`; the step's residual is then the largest
    /// over the parts of their last sweep's residual. [`solve`](crate::solve) sets this to
    /// its residual target. With one closed part (every single-type scenario) the sweeps
    /// are exactly the plain ones. Costs one pass over the transitions, here.
    pub fn freezing_components(mut self, residual: f64) -> Self {
        self.table
            .freeze_components(&MdpArrays::of_model(self.model), residual);
        self
    }

    /// The current values V(s).
    pub fn values(&self) -> &[f64] {
        self.table.values()
    }

    /// The model.
    pub fn model(&self) -> &'m Momdp {
        self.model
    }

    /// The sweep kind.
    pub fn sweep_kind(&self) -> Sweep {
        self.sweep
    }

    /// One sweep; its residual.
    pub(crate) fn sweep_once(&mut self) -> f64 {
        self.table
            .sweep(&MdpArrays::of_model(self.model), self.sweep)
    }

    /// The values, giving up the solver.
    pub(crate) fn into_values(self) -> Vec<f64> {
        self.table.into_values()
    }
}

impl Solver for ValueIteration<'_> {
    type Output = MdpPolicy;

    fn name(&self) -> &'static str {
        self.name
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.sweep_once())
    }

    fn finish(self) -> Solution<MdpPolicy> {
        let model = self.model;
        let values = self.into_values();
        let (actions, _) = MdpArrays::of_model(model).greedy(&values);
        let value_b0 = model
            .initial()
            .iter()
            .map(|&(s, p)| p * values[s as usize])
            .sum();
        let policy = MdpPolicy {
            observed_start: model.observed_starts().to_vec(),
            actions,
            values,
        };
        Solution::new(policy, value_b0)
    }
}

/// The greedy table of MDP value iteration: for each state its value V(s) and the first
/// action (in action order) whose Q(s, a) is within 1e-9 of the best.
///
/// On a belief it acts as the *most likely state* policy: the action of the hidden value
/// with the largest probability (the first one on a tie); its value at a belief is
/// Σ_y b(y) V(x, y), the MDP upper bound.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MdpPolicy {
    /// The first state of each observed part, as in [`Momdp::observed_starts`].
    observed_start: Vec<usize>,
    actions: Vec<u32>,
    values: Vec<f64>,
}

impl MdpPolicy {
    /// The value V(s) of every state.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The greedy action of every state.
    pub fn actions(&self) -> &[u32] {
        &self.actions
    }

    /// Whether this table has the shape of `model` (same observed parts, states, and
    /// actions in range).
    pub fn fits(&self, model: &Momdp) -> bool {
        self.observed_start == model.observed_starts()
            && self.actions.len() == model.num_states()
            && self.values.len() == model.num_states()
            && self
                .actions
                .iter()
                .all(|&a| (a as usize) < model.num_actions())
    }

    /// The state the policy acts on at `belief`: the most likely hidden value.
    fn likely_state(&self, belief: &Belief) -> usize {
        let mut best = 0;
        for (i, &p) in belief.probs().iter().enumerate() {
            if p > belief.probs()[best] {
                best = i;
            }
        }
        self.observed_start[belief.observed()] + best
    }
}

impl Policy for MdpPolicy {
    fn action(&self, belief: &Belief, _rng: &mut dyn Rng) -> usize {
        self.actions[self.likely_state(belief)] as usize
    }

    fn value(&self, belief: &Belief) -> Option<f64> {
        let first = self.observed_start[belief.observed()];
        Some(belief.dot(&self.values[first..first + belief.probs().len()]))
    }
}
