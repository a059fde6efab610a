//! Beliefs over the hidden part of one observed part, and the exact belief update.
//!
//! With observed part x seen, the agent's belief is a distribution over the hidden values of
//! x only. After action a it sees x' and z, and
//! `b'(y') ∝ O(a, x', y', z) · Σ_y T((x, y), a, (x', y')) · b(y)`,
//! whose normaliser is the probability of the branch (x', z).

use crate::error::BeliefError;
use crate::model::Momdp;

/// Tolerance on the sum of a belief given by a caller.
const BELIEF_TOLERANCE: f64 = 1e-6;

/// A belief: the observed part `x` and a distribution over its hidden values
/// (`probs[i]` is the probability of state `model.states_of(x).start + i`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Belief {
    observed: usize,
    probs: Vec<f64>,
}

impl Belief {
    /// A belief over the hidden values of `observed`, checked against the model.
    pub fn new(model: &Momdp, observed: usize, probs: Vec<f64>) -> Result<Belief, BeliefError> {
        if observed >= model.num_observed() {
            return Err(BeliefError::OutOfRange {
                what: "observed part",
                index: observed,
                count: model.num_observed(),
            });
        }
        if probs.len() != model.hidden_len(observed) {
            return Err(BeliefError::Mismatch {
                observed,
                len: probs.len(),
            });
        }
        let sum: f64 = probs.iter().sum();
        if probs.iter().any(|p| !p.is_finite() || *p < 0.0) || (sum - 1.0).abs() > BELIEF_TOLERANCE
        {
            return Err(BeliefError::NotADistribution { sum });
        }
        Ok(Belief { observed, probs })
    }

    /// Builds a belief without checks; the caller guarantees a distribution over the hidden
    /// values of `observed`.
    pub fn from_raw(observed: usize, probs: Vec<f64>) -> Belief {
        Belief { observed, probs }
    }

    /// The belief that is certain of state `s`.
    pub fn point(model: &Momdp, s: usize) -> Belief {
        let x = model.observed_of(s);
        let mut probs = vec![0.0; model.hidden_len(x)];
        probs[s - model.states_of(x).start] = 1.0;
        Belief { observed: x, probs }
    }

    /// The observed part x.
    #[inline]
    pub fn observed(&self) -> usize {
        self.observed
    }

    /// The probabilities of the hidden values of x.
    #[inline]
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }

    /// Mutable access for in-place updates; the caller keeps it a distribution.
    pub fn probs_mut(&mut self) -> &mut Vec<f64> {
        &mut self.probs
    }

    /// The probabilities, by value (to reuse the buffer).
    pub fn into_probs(self) -> Vec<f64> {
        self.probs
    }

    /// The global state index of hidden value `i`.
    #[inline]
    pub fn state(&self, model: &Momdp, i: usize) -> usize {
        model.states_of(self.observed).start + i
    }

    /// Σ_y b(y) v(x, y) for a vector `v` over the hidden values of x.
    #[inline]
    pub fn dot(&self, v: &[f64]) -> f64 {
        self.probs.iter().zip(v).map(|(p, q)| p * q).sum()
    }

    /// The expected immediate reward of action `a`.
    pub fn expected_reward(&self, model: &Momdp, a: usize) -> f64 {
        let first = model.states_of(self.observed).start;
        self.probs
            .iter()
            .enumerate()
            .filter(|(_, p)| **p > 0.0)
            .map(|(i, p)| p * model.reward(first + i, a))
            .sum()
    }
}

/// One possible outcome of an action from a belief.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// The observed part reached.
    pub observed: usize,
    /// The observation received.
    pub observation: usize,
    /// The probability of this outcome.
    pub prob: f64,
    /// The belief after it.
    pub belief: Belief,
}

impl Momdp {
    /// The initial distribution split by observed part: for each x0 with positive
    /// probability, P(x0) and the belief over its hidden values given x0.
    pub fn initial_beliefs(&self) -> Vec<(f64, Belief)> {
        let mut out: Vec<(f64, Belief)> = Vec::new();
        for &(s, p) in self.initial() {
            let s = s as usize;
            let x = self.observed_of(s);
            if out.last().map(|(_, b)| b.observed) != Some(x) {
                out.push((0.0, Belief::from_raw(x, vec![0.0; self.hidden_len(x)])));
            }
            let (w, b) = out.last_mut().expect("pushed above");
            *w += p;
            b.probs[s - self.states_of(x).start] += p;
        }
        for (w, b) in &mut out {
            for p in &mut b.probs {
                *p /= *w;
            }
        }
        out
    }

    /// The belief at the start when the initial distribution lies on a single observed
    /// part (always so for a plain POMDP); `None` otherwise.
    pub fn initial_belief(&self) -> Option<Belief> {
        let mut v = self.initial_beliefs();
        if v.len() == 1 {
            v.pop().map(|(_, b)| b)
        } else {
            None
        }
    }

    /// The exact belief update after action `a`, seeing `observed` (x') and `observation`
    /// (z). Returns the new belief and the probability of that outcome.
    pub fn update(
        &self,
        belief: &Belief,
        a: usize,
        observed: usize,
        observation: usize,
    ) -> Result<(Belief, f64), BeliefError> {
        let mut out = Vec::new();
        let p = self.update_into(belief, a, observed, observation, &mut out)?;
        Ok((Belief::from_raw(observed, out), p))
    }

    /// [`Momdp::update`] into a caller's buffer, which is resized to the hidden values of x';
    /// returns the probability of the outcome. Allocates nothing once the buffer is large
    /// enough.
    pub fn update_into(
        &self,
        belief: &Belief,
        a: usize,
        observed: usize,
        observation: usize,
        out: &mut Vec<f64>,
    ) -> Result<f64, BeliefError> {
        self.check_step(belief, a)?;
        if observed >= self.num_observed() {
            return Err(BeliefError::OutOfRange {
                what: "observed part",
                index: observed,
                count: self.num_observed(),
            });
        }
        if observation >= self.num_observations() {
            return Err(BeliefError::OutOfRange {
                what: "observation",
                index: observation,
                count: self.num_observations(),
            });
        }
        let target = self.states_of(observed);
        out.clear();
        out.resize(target.len(), 0.0);
        let first = self.states_of(belief.observed).start;
        let single_z = self.num_observations() == 1;
        for (i, &py) in belief.probs.iter().enumerate() {
            if py == 0.0 {
                continue;
            }
            let (next, probs) = self.successors(first + i, a);
            for (&n, &p) in next.iter().zip(probs) {
                let n = n as usize;
                if n < target.start || n >= target.end {
                    continue;
                }
                let o = if single_z {
                    1.0
                } else {
                    self.observation_prob(a, n, observation)
                };
                out[n - target.start] += py * p * o;
            }
        }
        let total: f64 = out.iter().sum();
        // `total` may be NaN only if the model held NaN, which validation excludes.
        if total <= 0.0 || total.is_nan() {
            return Err(BeliefError::ImpossibleObservation {
                action: a,
                observed,
                observation,
            });
        }
        for p in out.iter_mut() {
            *p /= total;
        }
        Ok(total)
    }

    /// Every outcome (x', z) of action `a` from `belief` with positive probability, in
    /// increasing (x', z), with its probability and posterior belief. The probabilities sum
    /// to 1.
    pub fn branches(&self, belief: &Belief, a: usize) -> Result<Vec<Branch>, BeliefError> {
        self.check_step(belief, a)?;
        // Collect (x', z, s', mass) contributions, then group them.
        let first = self.states_of(belief.observed).start;
        let mut parts: Vec<(u32, u32, u32, f64)> = Vec::new();
        for (i, &py) in belief.probs.iter().enumerate() {
            if py == 0.0 {
                continue;
            }
            let (next, probs) = self.successors(first + i, a);
            for (&n, &p) in next.iter().zip(probs) {
                let x = self.observed_of(n as usize) as u32;
                let (zs, ps) = self.observations_after(n as usize, a);
                for (&z, &pz) in zs.iter().zip(ps) {
                    parts.push((x, z, n, py * p * pz));
                }
            }
        }
        parts.sort_unstable_by_key(|&(x, z, n, _)| (x, z, n));
        let mut out: Vec<Branch> = Vec::new();
        let mut i = 0;
        while i < parts.len() {
            let (x, z) = (parts[i].0 as usize, parts[i].1 as usize);
            let range = self.states_of(x);
            let mut probs = vec![0.0; range.len()];
            let mut total = 0.0;
            while i < parts.len() && parts[i].0 as usize == x && parts[i].1 as usize == z {
                probs[parts[i].2 as usize - range.start] += parts[i].3;
                total += parts[i].3;
                i += 1;
            }
            if total > 0.0 {
                for p in &mut probs {
                    *p /= total;
                }
                out.push(Branch {
                    observed: x,
                    observation: z,
                    prob: total,
                    belief: Belief::from_raw(x, probs),
                });
            }
        }
        Ok(out)
    }

    fn check_step(&self, belief: &Belief, a: usize) -> Result<(), BeliefError> {
        if a >= self.num_actions() {
            return Err(BeliefError::OutOfRange {
                what: "action",
                index: a,
                count: self.num_actions(),
            });
        }
        if belief.observed >= self.num_observed()
            || belief.probs.len() != self.hidden_len(belief.observed)
        {
            return Err(BeliefError::Mismatch {
                observed: belief.observed,
                len: belief.probs.len(),
            });
        }
        Ok(())
    }
}
