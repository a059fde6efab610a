//! The search's starting bounds at the domain's scale: four tables, each iterated from a
//! guaranteed bound towards its fixed point, and all but the first kept on their side of it,
//! so that they are bounds after every sweep and the budget may stop them at any sweep.
//!
//! - **Upper.** The MDP's values V (QMDP's, treating the hidden part as seen) from 0, raised
//!   by their margin `γ r / (1 - γ)` once the last sweep's change r is small; then the fast
//!   informed bound's table from QMDP's `Q(s, a) = R(s, a) + γ Σ T(s, a, s') V(s')`,
//!   downwards, `Q ← min(Q, FIB(Q))`. Since `Q_MDP ≥ Q_FIB ≥` the optimum and FIB's operator
//!   is monotone, every iterate lies above FIB's fixed point: the table is, entry by entry,
//!   the better of QMDP and FIB so far.
//! - **Lower.** Where the model has several observed parts, the values of policies of the
//!   observed part, from below: for each position i of a hidden value (up to
//!   [`MAX_POSITION_POLICIES`]), at each x the action QMDP finds best for x's i-th hidden
//!   value (on the domain, "act as if the human meant this object"; best on average over
//!   x's hidden values where x has fewer), each distinct policy once. Each is a plan the
//!   robot can follow whatever the hidden part, so its values are a lower-bound vector at
//!   each x, and at a belief the best of them is taken: far above the blind vectors on the
//!   domain, and above the one policy best on average over the hidden values that came
//!   before them (the lower bound at b0 after the first trial: on `grid-10` 10.88 instead
//!   of 3.05, on `paper` 27.90 instead of 18.01).
//!   And the best blind policy's values, `V_a ← max(V_a, R_a + γ T_a V_a)` from
//!   `min_s R(s, a) / (1 - γ)`.
//!
//! Each table is swept in place in decreasing state order (as
//! [`Pass::Ordered`](crate::core::sweep::Pass::Ordered) does): states are
//! numbered as a breadth-first search from the start finds them, so values flow mostly from
//! higher numbers to lower ones (on `paper` the MDP takes 45 sweeps to 1e-9 in this order, 53
//! in increasing order). Absorbing states (every action leads back with probability 1: the
//! domain's finished missions, RockSample's exit) have closed-form values and are never
//! backed up. The blind table is computed beside the others (rayon's two tasks never share a
//! table, so the result does not depend on the threads), and so are FIB and the policy once
//! the MDP's values are known.
//!
//! A table stops once a sweep changes no entry by more than its tolerance: by the
//! contraction it is then within `γ r / (1 - γ)` of its fixed point, however it started. The
//! tolerance is [`START_EXACT`] of the value scale `max |R| / (1 - γ)` on models of at most
//! [`START_EXACT_TRANSITIONS`] transitions, where that costs milliseconds, and the search's
//! `start_precision` of it above (on `paper`, 24 sweeps of the MDP instead of 45 at 1e-12).
//! On those large models the lower tables stop much sooner, since the trials lift the lower
//! bound within a second where the upper bound barely moves: the observed-part policies at
//! [`POLICY_COARSER`] times the tolerance (a hundredth of the value scale: on `grid-10` 113
//! sweeps over its four policies, beside FIB's 23, and the first trial 6.7 s into the solve;
//! at a thousandth they took 207 sweeps and the first trial came at 8.5 s, at a tenth 56
//! and 5.9 s, but on `paper` with three types a tenth left the lower bound at b0 after 5,000
//! trials at 32.60 instead of 32.88; a policy that waits forever climbs from
//! `min R / (1 - γ)` by only a factor γ a sweep, and is worth little anyway), and the blind
//! table beside them, which needs no precision to speak of, at [`BLIND_BESIDE_POLICY`] times (on
//! `grid-10`, 12 sweeps instead of 70).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{Momdp, first_best};

use crate::bounds::blind::blind_backup;
use crate::bounds::fib::fib_backup;
use crate::bounds::{START_MAX_SWEEPS, margin};
use crate::core::branches::Dynamics;
use crate::core::budget::Budget;
use crate::core::sweep::MdpArrays;

/// The tolerance of the starting tables of small models, relative to the value scale.
pub(crate) const START_EXACT: f64 = 1e-12;

/// Models with at most this many transitions iterate their starting tables to
/// [`START_EXACT`].
pub(crate) const START_EXACT_TRANSITIONS: usize = 1_000_000;

/// How much coarser the blind table's tolerance is beside observed-part policies, on
/// models above [`START_EXACT_TRANSITIONS`].
pub(crate) const BLIND_BESIDE_POLICY: f64 = 1e5;

/// How much coarser the observed-part policies' tolerance is on models above
/// [`START_EXACT_TRANSITIONS`].
pub(crate) const POLICY_COARSER: f64 = 1e4;

/// States between two looks at the budget within a sweep of a starting table (a look is an
/// atomic load and a clock read), so that a deadline or Ctrl-C stops the set-up within a
/// small fraction of a second even where one sweep takes seconds; every table but the MDP's
/// is a bound after every backup (each moves only towards its fixed point from its side), so
/// a sweep may stop anywhere.
pub(crate) const CHECK_EVERY: usize = 4096;

/// The most observed-part policies the lower bound starts from (one per position of a
/// hidden value, the first ones): each takes a value per state.
pub(crate) const MAX_POSITION_POLICIES: usize = 16;

/// How many sweeps each starting table took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StartSweeps {
    /// Sweeps of the MDP's values (the upper bound's start).
    pub mdp: u64,
    /// Sweeps of the fast informed bound's table.
    pub fib: u64,
    /// Sweeps of the blind policies' table.
    pub blind: u64,
    /// Sweeps of the observed-part policies' values, added up over the policies (0 when
    /// the model has one observed part).
    pub policy: u64,
}

/// A policy of the observed part: one action per x, and its value at every state.
#[derive(Clone, Debug)]
pub(crate) struct ObservedPolicy {
    /// The action at each x.
    pub actions: Vec<u32>,
    /// The value of following it from each state, a lower bound.
    pub values: Vec<f64>,
}

/// The starting bounds of the search.
#[derive(Clone, Debug)]
pub(crate) struct StartBounds {
    /// An upper bound on the fast informed bound's table, entry by entry (`s * actions + a`).
    pub fib: Vec<f64>,
    /// A lower bound on the blind policies' values (`s * actions + a`).
    pub blind: Vec<f64>,
    /// The observed-part policies, where the model has more than one observed part (else
    /// none).
    pub policies: Vec<ObservedPolicy>,
    /// The sweeps each table took.
    pub sweeps: StartSweeps,
}

/// The states from which every action returns with probability 1.
fn absorbing_states(model: &Momdp) -> Vec<bool> {
    (0..model.num_states())
        .map(|s| {
            (0..model.num_actions()).all(|a| {
                let (next, probs) = model.successors(s, a);
                next == [s as u32] && probs == [1.0]
            })
        })
        .collect()
}

/// What the starting tables share.
struct Tables<'a> {
    model: &'a Momdp,
    mdp: MdpArrays<'a>,
    /// Whether each state is absorbing.
    fixed: Vec<bool>,
    /// The states in decreasing order.
    order: Vec<u32>,
    tolerance: f64,
    budget: &'a Budget,
}

impl Tables<'_> {
    /// `r` per step forever.
    fn forever(&self, r: f64) -> f64 {
        r / (1.0 - self.model.discount())
    }

    /// Sweeps `table` with `backup` in place, in decreasing state order, until a sweep changes
    /// no entry by more than `tolerance`, at most [`START_MAX_SWEEPS`] times, asking the
    /// budget every [`CHECK_EVERY`] states (from the first): the number of complete sweeps,
    /// the last complete sweep's change, and whether it ended by itself (`false`: the budget
    /// stopped it, perhaps within a sweep). The backups are those of
    /// [`sweep_entries_in`](crate::core::sweep::sweep_entries_in)'s ordered pass, in the same
    /// order.
    fn iterate<S: Default>(
        &self,
        table: &mut [f64],
        tolerance: f64,
        backup: impl Fn(&[f64], usize, &mut S) -> f64,
    ) -> (u64, f64, bool) {
        let width = table.len() / self.order.len().max(1);
        let mut sweeps = 0;
        let mut change = f64::INFINITY;
        while sweeps < START_MAX_SWEEPS {
            let mut scratch = S::default();
            let mut residual = 0.0f64;
            for (k, &s) in self.order.iter().enumerate() {
                if k % CHECK_EVERY == 0 && self.budget.stop().is_some() {
                    return (sweeps, change, false);
                }
                let s = s as usize;
                for r in s * width..(s + 1) * width {
                    let new = backup(table, r, &mut scratch);
                    residual = residual.max((new - table[r]).abs());
                    table[r] = new;
                }
            }
            change = residual;
            sweeps += 1;
            if change <= tolerance {
                break;
            }
        }
        (sweeps, change, true)
    }

    /// The MDP's values from 0, raised by their margin: above the MDP's fixed point (a
    /// Gauss-Seidel sweep is a γ-contraction too), hence above FIB's; exact at absorbing
    /// states. Stopped by the budget before a complete sweep met the tolerance, the largest
    /// reward forever instead (at every state but the absorbing ones).
    fn mdp_values(&self) -> (Vec<f64>, u64) {
        let (model, mdp, fixed) = (self.model, &self.mdp, &self.fixed);
        let best = |s: usize| {
            (0..model.num_actions())
                .map(|a| model.reward(s, a))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let mut v: Vec<f64> = (0..model.num_states())
            .map(|s| if fixed[s] { self.forever(best(s)) } else { 0.0 })
            .collect();
        let (sweeps, change, finished) =
            self.iterate(&mut v, self.tolerance, |v, s, _: &mut ()| {
                if fixed[s] { v[s] } else { mdp.backup(s, v) }
            });
        if !finished {
            // Values iterated from 0 are a bound only once raised by a complete sweep's
            // margin: stopped, take the largest reward forever, an upper bound everywhere.
            let top = (0..model.num_states())
                .map(best)
                .fold(f64::NEG_INFINITY, f64::max);
            for (s, v) in v.iter_mut().enumerate() {
                if !fixed[s] {
                    *v = self.forever(top);
                }
            }
            return (v, sweeps);
        }
        let m = margin(model.discount(), change);
        for (s, v) in v.iter_mut().enumerate() {
            if !fixed[s] {
                *v += m;
            }
        }
        (v, sweeps)
    }

    /// FIB's table from QMDP's (`q`, from values above the MDP's fixed point), downwards.
    fn fib(&self, q: &mut [f64]) -> u64 {
        let n_a = self.model.num_actions();
        let d = Dynamics::new(self.model);
        let fixed = &self.fixed;
        self.iterate(q, self.tolerance, |q, r, acc| {
            let (s, a) = (r / n_a, r % n_a);
            if fixed[s] {
                q[r]
            } else {
                q[r].min(fib_backup(&d, q, s, a, acc))
            }
        })
        .0
    }

    /// The values of following `actions` (one per x) forever, from below, to `tolerance`.
    fn policy(&self, actions: &[u32], tolerance: f64) -> (Vec<f64>, u64) {
        let (model, mdp, fixed) = (self.model, &self.mdp, &self.fixed);
        let action: Vec<u32> = (0..model.num_states())
            .map(|s| actions[model.observed_of(s)])
            .collect();
        let low = (0..model.num_states())
            .map(|s| model.reward(s, action[s] as usize))
            .fold(f64::INFINITY, f64::min);
        let mut v: Vec<f64> = (0..model.num_states())
            .map(|s| {
                let a = action[s] as usize;
                self.forever(if fixed[s] { model.reward(s, a) } else { low })
            })
            .collect();
        let (sweeps, _, _) = self.iterate(&mut v, tolerance, |v, s, _: &mut ()| {
            if fixed[s] {
                v[s]
            } else {
                v[s].max(mdp.q(s, action[s] as usize, v))
            }
        });
        (v, sweeps)
    }

    /// The blind policies' table, from below, to `tolerance`.
    fn blind(&self, tolerance: f64) -> (Vec<f64>, u64) {
        let (model, fixed) = (self.model, &self.fixed);
        let (n_s, n_a) = (model.num_states(), model.num_actions());
        let worst: Vec<f64> = (0..n_a)
            .map(|a| {
                (0..n_s)
                    .map(|s| model.reward(s, a))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mut v: Vec<f64> = (0..n_s * n_a)
            .map(|r| {
                let (s, a) = (r / n_a, r % n_a);
                self.forever(if fixed[s] {
                    model.reward(s, a)
                } else {
                    worst[a]
                })
            })
            .collect();
        let (sweeps, _, _) = self.iterate(&mut v, tolerance, |v, r, _: &mut ()| {
            let (s, a) = (r / n_a, r % n_a);
            if fixed[s] {
                v[r]
            } else {
                v[r].max(blind_backup(model, v, s, a))
            }
        });
        (v, sweeps)
    }
}

/// At each x, the action best on average over x's hidden values by the table `q`
/// (`s * actions + a`), the first on a tie.
fn best_on_average(model: &Momdp, q: &[f64]) -> Vec<u32> {
    let n_a = model.num_actions();
    let mut sums = vec![0.0; n_a];
    (0..model.num_observed())
        .map(|x| {
            sums.fill(0.0);
            for s in model.states_of(x) {
                for (a, sum) in sums.iter_mut().enumerate() {
                    *sum += q[s * n_a + a];
                }
            }
            first_best(&sums).unwrap_or(0) as u32
        })
        .collect()
}

/// The observed-part policies whose values start the lower bound: for each position i of a
/// hidden value (the first [`MAX_POSITION_POLICIES`]), at each x the action `q` finds best
/// for x's i-th hidden value, or best on average where x has fewer; each listed once.
fn position_policies(model: &Momdp, q: &[f64]) -> Vec<Vec<u32>> {
    let n_a = model.num_actions();
    let average = best_on_average(model, q);
    let positions = (0..model.num_observed())
        .map(|x| model.hidden_len(x))
        .max()
        .unwrap_or(0)
        .min(MAX_POSITION_POLICIES);
    let mut policies: Vec<Vec<u32>> = Vec::with_capacity(positions);
    for i in 0..positions {
        let actions: Vec<u32> = (0..model.num_observed())
            .map(|x| {
                let states = model.states_of(x);
                if i < states.len() {
                    let s = states.start + i;
                    first_best(&q[s * n_a..(s + 1) * n_a]).unwrap_or(0) as u32
                } else {
                    average[x]
                }
            })
            .collect();
        if !policies.contains(&actions) {
            policies.push(actions);
        }
    }
    policies
}

/// The starting bounds of `model`, each table iterated to the tolerance the module
/// documentation describes (`precision` of the value scale on large models) or until
/// `budget` says stop (it is asked every [`CHECK_EVERY`] states, from the first: each table
/// is a bound whenever it stops, the MDP's through its fallback).
pub(crate) fn search_start(model: &Momdp, precision: f64, budget: &Budget) -> StartBounds {
    let n_a = model.num_actions();
    let relative = if model.num_transitions() <= START_EXACT_TRANSITIONS {
        START_EXACT
    } else {
        precision
    };
    let observed_policy = model.num_observed() > 1;
    let tables = Tables {
        model,
        mdp: MdpArrays::of_model(model),
        fixed: absorbing_states(model),
        order: (0..model.num_states() as u32).rev().collect(),
        tolerance: relative * model.value_bound().max(1.0),
        budget,
    };
    let coarse = relative > START_EXACT;
    let blind_tolerance = if observed_policy && coarse {
        tables.tolerance * BLIND_BESIDE_POLICY
    } else {
        tables.tolerance
    };
    let policy_tolerance = if coarse {
        tables.tolerance * POLICY_COARSER
    } else {
        tables.tolerance
    };
    let ((fib, policies, mut sweeps), (blind, blind_sweeps)) = rayon::join(
        || {
            let (v, mdp) = tables.mdp_values();
            let mut fib = vec![0.0; model.num_states() * n_a];
            for (r, q) in fib.iter_mut().enumerate() {
                *q = tables.mdp.q(r / n_a, r % n_a, &v);
            }
            drop(v);
            let candidates = if observed_policy {
                position_policies(model, &fib)
            } else {
                Vec::new()
            };
            // Each policy is its own task, so the results do not depend on the threads.
            let (fib_sweeps, evaluated) = rayon::join(
                || tables.fib(&mut fib),
                || {
                    candidates
                        .into_par_iter()
                        .map(|actions| (tables.policy(&actions, policy_tolerance), actions))
                        .collect::<Vec<_>>()
                },
            );
            let sweeps = StartSweeps {
                mdp,
                fib: fib_sweeps,
                policy: evaluated.iter().map(|((_, n), _)| *n).sum(),
                blind: 0,
            };
            let policies = evaluated
                .into_iter()
                .map(|((values, _), actions)| ObservedPolicy { actions, values })
                .collect();
            (fib, policies, sweeps)
        },
        || tables.blind(blind_tolerance),
    );
    sweeps.blind = blind_sweeps;
    StartBounds {
        fib,
        blind,
        policies,
        sweeps,
    }
}
