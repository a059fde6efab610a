//! Models as online planners see them: the belief-space step (every outcome of an action
//! from a belief, with its probability and exact posterior), a heuristic value and a default
//! action at any belief, and a particle step for planners that sample states.
//!
//! An [`OnlineModel`] need not be enumerated: the arranging-objects domain implements it
//! from its generative model (tandem-model), however many observed parts it has, and an
//! explicit [`crate::Momdp`] implements it with its own bounds (tandem-solvers). Planners
//! (tandem-solvers' `online` and POMCP) see nothing else of a model, so they run unchanged
//! on both.
//!
//! **Observed parts are numbered by the model.** An explicit model numbers x by its index; a
//! generative model by any stable `usize` code of x (the domain packs x into 64 bits). A
//! [`Belief`] handed to a planner of an online model means (that number, the distribution
//! over the hidden values the model lists for x), and a belief in the tree is sparse: the
//! hidden values of positive probability, by increasing local index ([`SparseBelief`]).

use rand::Rng;

use crate::belief::Belief;

/// A belief over the hidden values of one observed part, as its entries of positive
/// probability: `idx[i]` is a local hidden index (increasing), `p[i]` its probability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SparseBelief<'a> {
    /// The observed part, numbered by the model.
    pub observed: usize,
    /// Local indices of the hidden values with positive probability, increasing.
    pub idx: &'a [u32],
    /// Their probabilities (summing to 1).
    pub p: &'a [f64],
}

impl SparseBelief<'_> {
    /// The probability of local hidden index `i` (0 if it has no entry).
    pub fn prob(&self, i: u32) -> f64 {
        self.idx.binary_search(&i).map_or(0.0, |k| self.p[k])
    }

    /// The entries as (local index, probability) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.idx.iter().copied().zip(self.p.iter().copied())
    }
}

/// A dense belief's entries of positive probability, written into `idx` and `p` (cleared
/// first): the sparse form of `probs`.
pub fn sparse_entries(probs: &[f64], idx: &mut Vec<u32>, p: &mut Vec<f64>) {
    idx.clear();
    p.clear();
    for (i, &q) in probs.iter().enumerate() {
        if q > 0.0 {
            idx.push(i as u32);
            p.push(q);
        }
    }
}

/// The outcomes of one action from one belief, filled by [`OnlineModel::outcomes`] and
/// reused from call to call: outcome k has an observed part, an observation, a probability
/// and a posterior belief (sparse). Only outcomes of positive probability are listed, each
/// (x', z) once; their probabilities sum to 1 (to rounding).
#[derive(Clone, Debug, Default)]
pub struct Outcomes {
    expected_reward: f64,
    observed: Vec<usize>,
    observation: Vec<u32>,
    prob: Vec<f64>,
    /// Outcome k's posterior entries are `idx/p[start[k]..start[k + 1]]`.
    start: Vec<usize>,
    idx: Vec<u32>,
    p: Vec<f64>,
    /// Contributions gathered by [`Outcomes::add_part`] before [`Outcomes::finish_parts`].
    parts: Vec<OutcomePart>,
}

/// A contribution `b(y) · T((x, y), a, (x', y')) · O(a, (x', y'), z)` to outcome (x', z) and
/// its posterior entry y', for models that list them one by one ([`Outcomes::add_part`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutcomePart {
    /// The observed part x' reached.
    pub observed: usize,
    /// The observation z.
    pub observation: u32,
    /// The local index of y' among the hidden values of x'.
    pub hidden: u32,
    /// The probability mass.
    pub mass: f64,
}

impl Outcomes {
    /// An empty buffer.
    pub fn new() -> Outcomes {
        Outcomes {
            start: vec![0],
            ..Outcomes::default()
        }
    }

    /// Empties the buffer and sets the expected reward of the step, R(b, a).
    pub fn reset(&mut self, expected_reward: f64) {
        self.expected_reward = expected_reward;
        self.observed.clear();
        self.observation.clear();
        self.prob.clear();
        self.start.clear();
        self.start.push(0);
        self.idx.clear();
        self.p.clear();
        self.parts.clear();
    }

    /// Adds a contribution to an outcome (in any order); [`Outcomes::finish_parts`] then
    /// gathers them into outcomes.
    #[inline]
    pub fn add_part(&mut self, part: OutcomePart) {
        self.parts.push(part);
    }

    /// Gathers the contributions added since [`Outcomes::reset`] into outcomes, in increasing
    /// (x', z), each posterior normalised and by increasing y'; outcomes of mass 0 are left
    /// out. The sort depends on the contributions only, so every sum is taken in one fixed
    /// order and the result is the same to the last bit whatever order they came in.
    pub fn finish_parts(&mut self) {
        let mut parts = std::mem::take(&mut self.parts);
        parts.sort_unstable_by(|a, b| {
            (a.observed, a.observation, a.hidden)
                .cmp(&(b.observed, b.observation, b.hidden))
                .then(a.mass.total_cmp(&b.mass))
        });
        let mut i = 0;
        while i < parts.len() {
            let (x, z) = (parts[i].observed, parts[i].observation);
            let begin = self.idx.len();
            let mut total = 0.0;
            while i < parts.len() && (parts[i].observed, parts[i].observation) == (x, z) {
                let y = parts[i].hidden;
                let mut mass = 0.0;
                while i < parts.len()
                    && (parts[i].observed, parts[i].observation, parts[i].hidden) == (x, z, y)
                {
                    mass += parts[i].mass;
                    i += 1;
                }
                if mass > 0.0 {
                    self.idx.push(y);
                    self.p.push(mass);
                    total += mass;
                }
            }
            if total > 0.0 {
                for q in &mut self.p[begin..] {
                    *q /= total;
                }
                self.observed.push(x);
                self.observation.push(z);
                self.prob.push(total);
                self.start.push(self.idx.len());
            } else {
                self.idx.truncate(begin);
                self.p.truncate(begin);
            }
        }
        parts.clear();
        self.parts = parts;
    }

    /// Adds an outcome: the observed part and observation reached, its probability, and its
    /// posterior entries (local index, probability), by increasing index.
    pub fn push(
        &mut self,
        observed: usize,
        observation: u32,
        prob: f64,
        posterior: impl IntoIterator<Item = (u32, f64)>,
    ) {
        for (i, q) in posterior {
            self.idx.push(i);
            self.p.push(q);
        }
        self.observed.push(observed);
        self.observation.push(observation);
        self.prob.push(prob);
        self.start.push(self.idx.len());
    }

    /// R(b, a) = Σ_y b(y) R(x, y, a): the expected reward of the step.
    #[inline]
    pub fn expected_reward(&self) -> f64 {
        self.expected_reward
    }

    /// The number of outcomes.
    #[inline]
    pub fn len(&self) -> usize {
        self.observed.len()
    }

    /// Whether there are none.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.observed.is_empty()
    }

    /// Outcome k's probability.
    #[inline]
    pub fn prob(&self, k: usize) -> f64 {
        self.prob[k]
    }

    /// Outcome k's observation z.
    #[inline]
    pub fn observation(&self, k: usize) -> u32 {
        self.observation[k]
    }

    /// Outcome k's posterior belief (at its observed part).
    #[inline]
    pub fn belief(&self, k: usize) -> SparseBelief<'_> {
        let r = self.start[k]..self.start[k + 1];
        SparseBelief {
            observed: self.observed[k],
            idx: &self.idx[r.clone()],
            p: &self.p[r],
        }
    }

    /// The total number of posterior entries over all outcomes (for memory estimates).
    #[inline]
    pub fn entries(&self) -> usize {
        self.idx.len()
    }
}

/// A sampled state of an online model: its observed part (numbered by the model) and the
/// local index of its hidden value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Particle {
    /// The observed part.
    pub observed: usize,
    /// The hidden value's local index among those of the observed part.
    pub hidden: u32,
}

/// One sampled step of a particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleStep {
    /// The state reached.
    pub next: Particle,
    /// The observation z received (0 in models whose observed part is the whole evidence).
    pub observation: u32,
    /// The reward of the step.
    pub reward: f64,
}

/// A model as online planners see it (see the module docs).
///
/// Every method takes `&self` and allocates nothing but into the buffers it is handed, so
/// that a search calls them millions of times on any number of threads. Beliefs handed in
/// come from the model itself: its initial beliefs, the posteriors of [`OnlineModel::outcomes`],
/// or a belief the caller checked against the model.
pub trait OnlineModel: Send + Sync + std::fmt::Debug {
    /// The number of actions.
    fn num_actions(&self) -> usize;

    /// The discount γ.
    fn discount(&self) -> f64;

    /// The smallest and largest immediate reward of a step (the scale of value differences
    /// a search must weigh).
    fn reward_range(&self) -> (f64, f64);

    /// A checksum of everything the model's dynamics depend on, to tie a policy file to the
    /// model it was made for.
    fn fingerprint(&self) -> u64;

    /// The initial distribution split by observed part: P(x0) and the belief given x0, as a
    /// [`Belief`] in the model's numbering (dense over x0's hidden values).
    fn initial_beliefs(&self) -> Vec<(f64, Belief)>;

    /// The number of hidden values the model lists for observed part x (the length of a
    /// dense belief there).
    fn hidden_len(&self, observed: usize) -> usize;

    /// Whether the belief is terminal: every action leads back to it with probability 1 and
    /// reward 0, so its value is 0.
    fn is_terminal(&self, belief: SparseBelief<'_>) -> bool;

    /// Every outcome (x', z) of action `a` from `belief`, with its probability and exact
    /// posterior, and the expected reward of the step, written into `out`.
    fn outcomes(&self, belief: SparseBelief<'_>, a: usize, out: &mut Outcomes);

    /// A heuristic estimate of the value at `belief`, computed without enumerating the
    /// model: the value of a search's leaves.
    fn leaf_value(&self, belief: SparseBelief<'_>) -> f64;

    /// A reasonable action at `belief` without search: the action of rollouts, and of a
    /// decision that had no budget to plan.
    fn default_action(&self, belief: SparseBelief<'_>) -> usize;

    /// A state drawn from `belief`.
    fn sample_particle(&self, belief: SparseBelief<'_>, rng: &mut dyn Rng) -> Particle;

    /// A step of state `s` under action `a`, drawn from the model's dynamics.
    fn step_particle(&self, s: Particle, a: usize, rng: &mut dyn Rng) -> ParticleStep;

    /// Whether state `s` absorbs: every action leads back to it with probability 1 and
    /// reward 0.
    fn particle_is_terminal(&self, s: Particle) -> bool;

    /// A heuristic estimate of the value at state `s` (as if its hidden value were known
    /// now): the value of a sampling planner's leaves.
    fn particle_value(&self, s: Particle) -> f64;

    /// A reasonable action at state `s`: the action of a sampling planner's rollouts.
    fn particle_action(&self, s: Particle) -> usize;
}

impl<M: OnlineModel + ?Sized> OnlineModel for std::sync::Arc<M> {
    fn num_actions(&self) -> usize {
        (**self).num_actions()
    }
    fn discount(&self) -> f64 {
        (**self).discount()
    }
    fn reward_range(&self) -> (f64, f64) {
        (**self).reward_range()
    }
    fn fingerprint(&self) -> u64 {
        (**self).fingerprint()
    }
    fn initial_beliefs(&self) -> Vec<(f64, Belief)> {
        (**self).initial_beliefs()
    }
    fn hidden_len(&self, observed: usize) -> usize {
        (**self).hidden_len(observed)
    }
    fn is_terminal(&self, belief: SparseBelief<'_>) -> bool {
        (**self).is_terminal(belief)
    }
    fn outcomes(&self, belief: SparseBelief<'_>, a: usize, out: &mut Outcomes) {
        (**self).outcomes(belief, a, out)
    }
    fn leaf_value(&self, belief: SparseBelief<'_>) -> f64 {
        (**self).leaf_value(belief)
    }
    fn default_action(&self, belief: SparseBelief<'_>) -> usize {
        (**self).default_action(belief)
    }
    fn sample_particle(&self, belief: SparseBelief<'_>, rng: &mut dyn Rng) -> Particle {
        (**self).sample_particle(belief, rng)
    }
    fn step_particle(&self, s: Particle, a: usize, rng: &mut dyn Rng) -> ParticleStep {
        (**self).step_particle(s, a, rng)
    }
    fn particle_is_terminal(&self, s: Particle) -> bool {
        (**self).particle_is_terminal(s)
    }
    fn particle_value(&self, s: Particle) -> f64 {
        (**self).particle_value(s)
    }
    fn particle_action(&self, s: Particle) -> usize {
        (**self).particle_action(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_keep_each_posterior_with_its_outcome() {
        let mut out = Outcomes::new();
        out.reset(-1.5);
        out.push(7, 0, 0.25, [(0, 1.0)]);
        out.push(9, 2, 0.75, [(1, 0.5), (3, 0.5)]);
        assert_eq!(out.len(), 2);
        assert_eq!(out.expected_reward(), -1.5);
        let b = out.belief(1);
        assert_eq!((b.observed, b.idx, b.p), (9, &[1, 3][..], &[0.5, 0.5][..]));
        assert_eq!(b.prob(3), 0.5);
        assert_eq!(b.prob(2), 0.0);
        assert_eq!(out.observation(1), 2);
        assert_eq!(out.entries(), 3);
        out.reset(0.0);
        assert!(out.is_empty());
    }

    #[test]
    fn parts_are_gathered_by_outcome_whatever_their_order() {
        let part = |observed, observation, hidden, mass| OutcomePart {
            observed,
            observation,
            hidden,
            mass,
        };
        let mut out = Outcomes::new();
        out.reset(0.0);
        for p in [
            part(3, 1, 2, 0.125),
            part(1, 0, 0, 0.25),
            part(3, 1, 0, 0.125),
            part(3, 1, 2, 0.25),
            part(1, 0, 0, 0.25),
            part(2, 0, 0, 0.0),
        ] {
            out.add_part(p);
        }
        out.finish_parts();
        assert_eq!(out.len(), 2);
        assert_eq!((out.prob(0), out.prob(1)), (0.5, 0.5));
        let b = out.belief(1);
        assert_eq!(
            (b.observed, b.idx, b.p),
            (3, &[0, 2][..], &[0.25, 0.75][..])
        );
        assert_eq!(out.observation(1), 1);
    }

    #[test]
    fn sparse_entries_keep_only_positive_probabilities() {
        let (mut idx, mut p) = (vec![5], vec![0.1]);
        sparse_entries(&[0.0, 0.25, 0.0, 0.75], &mut idx, &mut p);
        assert_eq!((idx, p), (vec![1, 3], vec![0.25, 0.75]));
    }
}
