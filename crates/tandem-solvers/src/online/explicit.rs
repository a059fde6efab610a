//! An explicit [`Momdp`] as an [`OnlineModel`], with its own bounds as heuristics: the fast
//! informed bound (FIB) for values and default actions at beliefs, the best blind policy for
//! states, so that the online planners need no tuning on a `.pomdp` file.
//!
//! Why these choices (see ARCHITECTURE.md, "Decisions"):
//! - At a belief, FIB's value `max_a Σ_y b(y) Q_FIB((x, y), a)` is an upper bound that
//!   already accounts for the next observation; on Tiger a search one step deep with it
//!   opens the door at the optimal belief, and on the domain it is QMDP's value, tightened.
//! - At a state (a sampling planner's particle, whose hidden value the rollout would
//!   otherwise "know"), FIB's `max_a Q(s, a)` is as optimistic as the MDP: on Tiger it says
//!   +10 at every step, and a search comparing such leaves listens forever. The blind value
//!   `max_a V_a(s)` is the value of a real policy (repeat one action), pessimistic but never
//!   misleading about information, and its action is what the rollouts take.
//!
//! Both tables are converged to a residual of 1e-12 of the value scale and shifted by their
//! margin, as the search solvers' starting bounds are, within the set-up's budget.

use std::sync::Arc;

use rand::Rng;
use tandem_pomdp::online::{OutcomePart, Outcomes, Particle, ParticleStep, SparseBelief};
use tandem_pomdp::{Belief, Momdp, OnlineModel, first_best, sample_weighted};

use crate::bounds::{lower_start, start_sweep, upper_start};
use crate::core::budget::Budget;
use crate::error::SolverError;

/// An explicit model with its bounds, as online planners see it (see the module docs).
///
/// On an undiscounted model there are no bounds to compute: every heuristic value is 0 and
/// the default action is the first, so a planner there relies on its own simulations.
#[derive(Debug)]
pub struct ExplicitModel {
    model: Arc<Momdp>,
    /// Q_FIB(s, a) at `s * actions + a` (empty for an undiscounted model).
    fib: Vec<f64>,
    /// V_a(s), the value of repeating a forever, at `s * actions + a` (empty likewise).
    blind: Vec<f64>,
    absorbing: Vec<bool>,
}

impl ExplicitModel {
    /// The bytes of the bound tables of `model` (two f64 per state and action) and the
    /// absorbing flags, for a check against a memory limit before they are allocated.
    pub fn bytes_for(model: &Momdp) -> usize {
        model.num_states() * (model.num_actions() * 16 + 1)
    }

    /// `model` with its bounds, computed within `budget` (which may stop them early after
    /// their first sweep: their margins keep them bounds). Refused before allocating when the
    /// tables would exceed the budget's memory limit.
    pub fn new(model: Arc<Momdp>, budget: &Budget) -> Result<ExplicitModel, SolverError> {
        let bytes = ExplicitModel::bytes_for(&model);
        if budget.over_memory(bytes) {
            return Err(SolverError::InvalidParameter {
                name: "memory",
                reason: format!(
                    "the online planners' bound tables of this model need {bytes} bytes, more \
                     than the memory limit of {} bytes",
                    budget.memory_limit().unwrap_or(0)
                ),
            });
        }
        let (fib, blind) = if model.discount() < 1.0 {
            (
                upper_start(&model, budget)?,
                lower_start(&model, start_sweep(&model), budget)?,
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let absorbing = (0..model.num_states())
            .map(|s| {
                (0..model.num_actions()).all(|a| {
                    let (next, probs) = model.successors(s, a);
                    next == [s as u32] && probs == [1.0] && model.reward(s, a) == 0.0
                })
            })
            .collect();
        Ok(ExplicitModel {
            model,
            fib,
            blind,
            absorbing,
        })
    }

    /// The model.
    pub fn model(&self) -> &Arc<Momdp> {
        &self.model
    }

    /// Whether the model had bounds to compute (it is discounted).
    pub fn has_bounds(&self) -> bool {
        !self.fib.is_empty()
    }

    /// The global state of a local hidden index at x.
    #[inline]
    fn state(&self, x: usize, local: u32) -> usize {
        self.model.states_of(x).start + local as usize
    }

    /// For each action, Σ_y b(y) table(s_y, a), into `out` (cleared first).
    fn per_action(&self, table: &[f64], b: SparseBelief<'_>, out: &mut [f64]) {
        let n_a = self.model.num_actions();
        out.fill(0.0);
        let first = self.model.states_of(b.observed).start;
        for (i, q) in b.iter() {
            let row = &table[(first + i as usize) * n_a..(first + i as usize + 1) * n_a];
            for (o, &v) in out.iter_mut().zip(row) {
                *o += q * v;
            }
        }
    }

    /// The best action and value of `table` at `b` (first within 1e-9 of the best).
    fn best(&self, table: &[f64], b: SparseBelief<'_>) -> (usize, f64) {
        if table.is_empty() {
            return (0, 0.0);
        }
        let n_a = self.model.num_actions();
        // A stack buffer for the usual handful of actions: this runs at every leaf.
        let mut small = [0.0; 32];
        let mut large = Vec::new();
        let values: &mut [f64] = if n_a <= small.len() {
            &mut small[..n_a]
        } else {
            large.resize(n_a, 0.0);
            &mut large
        };
        self.per_action(table, b, values);
        let a = first_best(values).unwrap_or(0);
        (a, values[a])
    }

    /// The best action and value of `table` at state s.
    fn best_at(&self, table: &[f64], s: usize) -> (usize, f64) {
        if table.is_empty() {
            return (0, 0.0);
        }
        let n_a = self.model.num_actions();
        let row = &table[s * n_a..(s + 1) * n_a];
        let a = first_best(row).unwrap_or(0);
        (a, row[a])
    }
}

impl OnlineModel for ExplicitModel {
    fn num_actions(&self) -> usize {
        self.model.num_actions()
    }

    fn discount(&self) -> f64 {
        self.model.discount()
    }

    fn reward_range(&self) -> (f64, f64) {
        self.model.reward_range()
    }

    fn fingerprint(&self) -> u64 {
        self.model.fingerprint()
    }

    fn initial_beliefs(&self) -> Vec<(f64, Belief)> {
        self.model.initial_beliefs()
    }

    fn hidden_len(&self, observed: usize) -> usize {
        self.model.hidden_len(observed)
    }

    fn is_terminal(&self, b: SparseBelief<'_>) -> bool {
        b.idx
            .iter()
            .all(|&i| self.absorbing[self.state(b.observed, i)])
    }

    fn outcomes(&self, b: SparseBelief<'_>, a: usize, out: &mut Outcomes) {
        let m = &*self.model;
        let first = m.states_of(b.observed).start;
        let mut reward = 0.0;
        for (i, q) in b.iter() {
            reward += q * m.reward(first + i as usize, a);
        }
        out.reset(reward);
        for (i, q) in b.iter() {
            let (next, probs) = m.successors(first + i as usize, a);
            for (&n, &p) in next.iter().zip(probs) {
                let n = n as usize;
                let x = m.observed_of(n);
                let hidden = (n - m.states_of(x).start) as u32;
                let (zs, pz) = m.observations_after(n, a);
                for (&z, &o) in zs.iter().zip(pz) {
                    out.add_part(OutcomePart {
                        observed: x,
                        observation: z,
                        hidden,
                        mass: q * p * o,
                    });
                }
            }
        }
        out.finish_parts();
    }

    fn leaf_value(&self, b: SparseBelief<'_>) -> f64 {
        self.best(&self.fib, b).1
    }

    fn default_action(&self, b: SparseBelief<'_>) -> usize {
        self.best(&self.fib, b).0
    }

    fn sample_particle(&self, b: SparseBelief<'_>, rng: &mut dyn Rng) -> Particle {
        let total: f64 = b.p.iter().sum();
        Particle {
            observed: b.observed,
            hidden: b.idx[sample_weighted(rng, b.p, total)],
        }
    }

    fn step_particle(&self, s: Particle, a: usize, rng: &mut dyn Rng) -> ParticleStep {
        let m = &*self.model;
        let step = m.sample_step(self.state(s.observed, s.hidden), a, rng);
        let x = m.observed_of(step.next);
        ParticleStep {
            next: Particle {
                observed: x,
                hidden: (step.next - m.states_of(x).start) as u32,
            },
            observation: step.observation as u32,
            reward: step.reward,
        }
    }

    fn particle_is_terminal(&self, s: Particle) -> bool {
        self.absorbing[self.state(s.observed, s.hidden)]
    }

    fn particle_value(&self, s: Particle) -> f64 {
        self.best_at(&self.blind, self.state(s.observed, s.hidden))
            .1
    }

    fn particle_action(&self, s: Particle) -> usize {
        self.best_at(&self.blind, self.state(s.observed, s.hidden))
            .0
    }
}
