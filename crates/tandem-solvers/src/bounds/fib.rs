//! The fast informed bound (Hauskrecht 2000): an upper bound with one alpha vector per action
//! per observed part, the value iteration of
//! `Q(s, a) = R(s, a) + γ Σ_(x', z) max_a' Σ_s' T(s, a, s') O(a, s', z) Q(s', a')`, the
//! observation (x', z) seen before the next action is chosen but the hidden part not.

use tandem_pomdp::{AlphaVectorPolicy, Momdp, value_at_initial};

use crate::bounds::{margin, table_vectors};
use crate::core::branches::Dynamics;
use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{Sweep, sweep_entries};
use crate::error::{SolverError, check_discounted};

/// The FIB backup of entry (s, a) from table `q` (indexed `s * actions + a`).
#[inline]
pub(crate) fn fib_backup(
    d: &Dynamics<'_>,
    q: &[f64],
    s: usize,
    a: usize,
    acc: &mut Vec<f64>,
) -> f64 {
    let n_a = d.num_actions();
    if acc.len() != n_a {
        acc.resize(n_a, 0.0);
    }
    let row = d.row(s, a);
    let mut total = 0.0;
    let mut i = row.start;
    while i < row.end {
        // The entries of one outcome (x', z) are consecutive: sum each action's values over
        // them, then take the best action.
        let first = d.entry(i);
        let key = (first.observed, first.observation);
        let qn = &q[first.next as usize * n_a..(first.next as usize + 1) * n_a];
        for (acc, &v) in acc.iter_mut().zip(qn) {
            *acc = first.prob * v;
        }
        i += 1;
        while i < row.end {
            let e = d.entry(i);
            if (e.observed, e.observation) != key {
                break;
            }
            let qn = &q[e.next as usize * n_a..(e.next as usize + 1) * n_a];
            for (acc, &v) in acc.iter_mut().zip(qn) {
                *acc += e.prob * v;
            }
            i += 1;
        }
        let mut best = acc[0];
        for &v in &acc[1..] {
            if v > best {
                best = v;
            }
        }
        total += best;
    }
    d.model.reward(s, a) + d.model.discount() * total
}

/// The fast informed bound (Hauskrecht 2000): an upper bound on the optimal value, tighter
/// than QMDP's, with one alpha vector per action per observed part.
///
/// Each step is one sweep over the table Q(s, a) and returns its residual. The policy acts
/// greedily on the vectors (the first action within 1e-9 of the best); its value at a belief
/// is `max_a Σ_y b(y) Q((x, y), a)`. The solution's `upper_b0` is that value at b0 plus the
/// margin `γ r / (1 - γ)` of the last residual r, a guaranteed upper bound.
#[derive(Debug)]
pub struct FastInformedBound<'m> {
    dynamics: Dynamics<'m>,
    q: Vec<f64>,
    next: Vec<f64>,
    sweep: Sweep,
    residual: f64,
}

impl<'m> FastInformedBound<'m> {
    /// The bound of `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        check_discounted("fib", model.discount())?;
        Ok(FastInformedBound {
            dynamics: Dynamics::new(model),
            q: vec![0.0; model.num_states() * model.num_actions()],
            next: Vec::new(),
            sweep,
            residual: f64::INFINITY,
        })
    }

    /// The table Q(s, a), indexed `s * actions + a`.
    pub fn q_values(&self) -> &[f64] {
        &self.q
    }

    /// One sweep; its residual.
    pub(crate) fn sweep_once(&mut self) -> f64 {
        let d = &self.dynamics;
        let n_a = d.num_actions();
        self.residual = sweep_entries(&mut self.q, &mut self.next, self.sweep, |q, r, acc| {
            fib_backup(d, q, r / n_a, r % n_a, acc)
        });
        self.residual
    }

    /// Sweeps until the residual is at most `target` (or `max_sweeps` sweeps), then raises
    /// every entry by the margin of the last residual, so that the table is a guaranteed
    /// upper bound. Returns the table and that margin.
    ///
    /// After the first sweep, `budget` is asked before each further one: the margin keeps
    /// the result an upper bound at whatever residual it stops.
    pub(crate) fn converged_upper(
        mut self,
        target: f64,
        max_sweeps: u64,
        budget: &Budget,
    ) -> (Vec<f64>, f64) {
        let mut sweeps = 0;
        while self.residual > target
            && sweeps < max_sweeps
            && !(sweeps > 0 && budget.stop().is_some())
        {
            self.sweep_once();
            sweeps += 1;
        }
        let m = margin(self.dynamics.model.discount(), self.residual);
        for v in &mut self.q {
            *v += m;
        }
        (self.q, m)
    }
}

impl Solver for FastInformedBound<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "fib"
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.sweep_once())
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.dynamics.model;
        let policy = AlphaVectorPolicy::new(table_vectors(model, &self.q));
        let value_b0 = value_at_initial(model, |b| policy.vectors.value(b)).unwrap_or(f64::NAN);
        let mut solution = Solution::new(policy, value_b0);
        solution.upper_b0 = self
            .residual
            .is_finite()
            .then(|| value_b0 + margin(model.discount(), self.residual));
        solution
    }
}
