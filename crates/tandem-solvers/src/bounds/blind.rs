//! The best blind policy (Hauskrecht 2000): a lower bound with one alpha vector per action, the
//! value of repeating that action forever, `V_a(s) = R(s, a) + γ Σ_s' T(s, a, s') V_a(s')`.

use tandem_pomdp::{AlphaVectorPolicy, Momdp, value_at_initial};

use crate::bounds::{margin, table_vectors};
use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{Sweep, sweep_entries};
use crate::error::{SolverError, check_discounted};

/// The blind backup of entry (s, a): action a now and forever.
#[inline]
pub(crate) fn blind_backup(model: &Momdp, v: &[f64], s: usize, a: usize) -> f64 {
    let n_a = model.num_actions();
    let (next, probs) = model.successors(s, a);
    let mut acc = 0.0;
    for (&n, &p) in next.iter().zip(probs) {
        acc += p * v[n as usize * n_a + a];
    }
    model.reward(s, a) + model.discount() * acc
}

/// The best blind policy's bound: for every action a, the value V_a of taking a forever, a
/// lower bound on the optimal value (it is the value of a real policy: repeat a). It is a
/// solver whose output is that policy as alpha vectors, not itself a policy.
///
/// Each step is one sweep over the table V_a(s) and returns its residual. The policy acts
/// greedily on the vectors (one per action per observed part, the first action within 1e-9
/// of the best); its value at b0 is the best blind value there. The solution's `lower_b0`
/// subtracts the margin `γ r / (1 - γ)` of the last residual r, a guaranteed lower bound.
#[derive(Debug)]
pub struct BlindBound<'m> {
    model: &'m Momdp,
    /// V_a(s) at `s * actions + a`.
    v: Vec<f64>,
    next: Vec<f64>,
    sweep: Sweep,
    residual: f64,
}

impl<'m> BlindBound<'m> {
    /// The blind policies of `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        check_discounted("blind", model.discount())?;
        Ok(BlindBound {
            model,
            v: vec![0.0; model.num_states() * model.num_actions()],
            next: Vec::new(),
            sweep,
            residual: f64::INFINITY,
        })
    }

    /// The table V_a(s), indexed `s * actions + a`.
    pub fn values(&self) -> &[f64] {
        &self.v
    }

    pub(crate) fn sweep_once(&mut self) -> f64 {
        let model = self.model;
        let n_a = model.num_actions();
        self.residual = sweep_entries(
            &mut self.v,
            &mut self.next,
            self.sweep,
            |v, r, _: &mut ()| blind_backup(model, v, r / n_a, r % n_a),
        );
        self.residual
    }

    /// Sweeps until the residual is at most `target` (or `max_sweeps` sweeps), then lowers
    /// every entry by the margin of the last residual, so that the table is a guaranteed
    /// lower bound. Returns the table (`s * actions + a`).
    ///
    /// After the first sweep, `budget` is asked before each further one: the margin keeps
    /// the result a lower bound at whatever residual it stops.
    pub(crate) fn converged_lower(
        mut self,
        target: f64,
        max_sweeps: u64,
        budget: &Budget,
    ) -> Vec<f64> {
        let mut sweeps = 0;
        while self.residual > target
            && sweeps < max_sweeps
            && !(sweeps > 0 && budget.stop().is_some())
        {
            self.sweep_once();
            sweeps += 1;
        }
        let m = margin(self.model.discount(), self.residual);
        for v in &mut self.v {
            *v -= m;
        }
        self.v
    }
}

impl Solver for BlindBound<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "blind"
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.sweep_once())
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.model;
        let policy = AlphaVectorPolicy::new(table_vectors(model, &self.v));
        let value_b0 = value_at_initial(model, |b| policy.vectors.value(b)).unwrap_or(f64::NAN);
        let mut solution = Solution::new(policy, value_b0);
        solution.lower_b0 = self
            .residual
            .is_finite()
            .then(|| value_b0 - margin(model.discount(), self.residual));
        solution
    }
}
