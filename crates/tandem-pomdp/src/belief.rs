//! Beliefs over the hidden part of one observed part, and the exact belief update.
//!
//! With observed part x seen, the agent's belief is a distribution over the hidden values of
//! x only. After action a it sees x' and z, and
//! `b'(y') ∝ O(a, x', y', z) · Σ_y T((x, y), a, (x', y')) · b(y)`,
//! whose normaliser is the probability of the branch (x', z).
//!
//! A belief over many hidden values (a flat model's states) that an update made knows where
//! its non-zero entries are ([`Belief::support`]), and [`Momdp::update_belief`] and alpha
//! vectors then touch those entries only: on a flat model whose observations reveal most
//! of the state, a step costs the few states the belief holds, not all of them.

use crate::error::BeliefError;
use crate::model::Momdp;

/// Tolerance on the sum of a belief given by a caller.
const BELIEF_TOLERANCE: f64 = 1e-6;

/// Beliefs over fewer hidden values than this are updated densely: a scan of so few costs
/// less than keeping their support.
const SPARSE_MIN: usize = 64;

/// A belief: the observed part `x` and a distribution over its hidden values
/// (`probs[i]` is the probability of state `model.states_of(x).start + i`).
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Belief {
    observed: usize,
    probs: Vec<f64>,
    /// Where known (a belief [`Momdp::update_belief`] made sparse), the indices in
    /// increasing order of every entry that may be non-zero; never stored or compared.
    #[serde(skip)]
    support: Option<Vec<u32>>,
}

/// Beliefs are equal when their x and probabilities are (whether a support is known is
/// not part of the belief).
impl PartialEq for Belief {
    fn eq(&self, other: &Self) -> bool {
        self.observed == other.observed && self.probs == other.probs
    }
}

impl std::fmt::Debug for Belief {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Belief")
            .field("observed", &self.observed)
            .field("probs", &self.probs)
            .finish()
    }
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
        Ok(Belief::from_raw(observed, probs))
    }

    /// Builds a belief without checks; the caller guarantees a distribution over the hidden
    /// values of `observed`.
    pub fn from_raw(observed: usize, probs: Vec<f64>) -> Belief {
        Belief {
            observed,
            probs,
            support: None,
        }
    }

    /// The belief that is certain of state `s`.
    pub fn point(model: &Momdp, s: usize) -> Belief {
        let x = model.observed_of(s);
        let mut probs = vec![0.0; model.hidden_len(x)];
        probs[s - model.states_of(x).start] = 1.0;
        Belief::from_raw(x, probs)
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

    /// Where known, the indices of every entry that may be non-zero, in increasing order
    /// (some of them may be zero); `None`: any entry may be.
    #[inline]
    pub fn support(&self) -> Option<&[u32]> {
        self.support.as_deref()
    }

    /// Calls `f(i, b(y_i))` for every non-zero entry in increasing order of i: over the
    /// support where it is known, over every entry otherwise.
    #[inline]
    pub fn for_each_nonzero(&self, mut f: impl FnMut(usize, f64)) {
        match &self.support {
            Some(support) => {
                for &i in support {
                    let p = self.probs[i as usize];
                    if p != 0.0 {
                        f(i as usize, p);
                    }
                }
            }
            None => {
                for (i, &p) in self.probs.iter().enumerate() {
                    if p != 0.0 {
                        f(i, p);
                    }
                }
            }
        }
    }

    /// Mutable access for in-place updates; the caller keeps it a distribution (the support
    /// is forgotten).
    pub fn probs_mut(&mut self) -> &mut Vec<f64> {
        self.support = None;
        &mut self.probs
    }

    /// This belief's buffer, emptied, for a belief at `observed` whose probabilities the
    /// caller writes in (keeping them a distribution over the hidden values of `observed`).
    pub fn rewrite(&mut self, observed: usize) -> &mut Vec<f64> {
        self.observed = observed;
        self.support = None;
        self.probs.clear();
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
        self.check_outcome(belief, a, observed, observation)?;
        out.clear();
        out.resize(self.hidden_len(observed), 0.0);
        self.accumulate(belief, a, observed, observation, out, None);
        normalise(out, None).ok_or(BeliefError::ImpossibleObservation {
            action: a,
            observed,
            observation,
        })
    }

    /// [`Momdp::update`] into `out`, whose buffers are reused (what it held is replaced),
    /// the same posterior to the last bit. Over many hidden values (a flat model's states)
    /// the posterior keeps its support, and both the update from it and the clearing of
    /// `out` touch only the entries it lists: a step from a belief of k non-zero entries
    /// costs their successors, not the hidden values. On an error `out` holds no belief,
    /// only its buffers.
    pub fn update_belief(
        &self,
        belief: &Belief,
        a: usize,
        observed: usize,
        observation: usize,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        self.check_outcome(belief, a, observed, observation)?;
        let n = self.hidden_len(observed);
        let mut support = out.support.take();
        let probs = &mut out.probs;
        match &support {
            // Zero only what the buffer's last belief may have held.
            Some(old) if probs.len() == n => {
                for &i in old {
                    probs[i as usize] = 0.0;
                }
            }
            _ => {
                probs.clear();
                probs.resize(n, 0.0);
            }
        }
        out.observed = observed;
        let mut touched = (n >= SPARSE_MIN).then(|| {
            let mut t = support.take().unwrap_or_default();
            t.clear();
            t
        });
        self.accumulate(belief, a, observed, observation, probs, touched.as_mut());
        if let Some(t) = &mut touched {
            // Over a quarter of the values, a scan is as cheap as the list.
            if t.len() > n / 4 {
                touched = None;
            } else {
                t.sort_unstable();
            }
        }
        let total = normalise(probs, touched.as_deref());
        out.support = touched;
        total.ok_or(BeliefError::ImpossibleObservation {
            action: a,
            observed,
            observation,
        })
    }

    /// Adds `b(y) T(y, a, y') O(a, y', z)` into `out[y']` over x' (`out` the hidden values
    /// of `observed`), from the belief's non-zero entries in increasing order and each one's
    /// successors in order; with `touched`, every entry made non-zero is pushed onto it
    /// once.
    fn accumulate(
        &self,
        belief: &Belief,
        a: usize,
        observed: usize,
        observation: usize,
        out: &mut [f64],
        mut touched: Option<&mut Vec<u32>>,
    ) {
        let target = self.states_of(observed);
        let first = self.states_of(belief.observed).start;
        let single_z = self.num_observations() == 1;
        belief.for_each_nonzero(|i, py| {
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
                let mass = py * p * o;
                // Adding nothing changes nothing (entries are never -0).
                if mass == 0.0 {
                    continue;
                }
                let entry = &mut out[n - target.start];
                if *entry == 0.0
                    && let Some(t) = touched.as_deref_mut()
                {
                    t.push((n - target.start) as u32);
                }
                *entry += mass;
            }
        });
    }

    fn check_outcome(
        &self,
        belief: &Belief,
        a: usize,
        observed: usize,
        observation: usize,
    ) -> Result<(), BeliefError> {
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
        Ok(())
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

/// Divides the entries by their sum (over `support` only, where given: every other entry is
/// zero), summed in increasing order of index as a plain sum of them all would be; returns
/// the sum, or `None` when it is not positive (the outcome is impossible).
fn normalise(probs: &mut [f64], support: Option<&[u32]>) -> Option<f64> {
    let total: f64 = match support {
        Some(s) => s.iter().map(|&i| probs[i as usize]).sum(),
        None => probs.iter().sum(),
    };
    // `total` may be NaN only if the model held NaN, which validation excludes.
    if total <= 0.0 || total.is_nan() {
        return None;
    }
    match support {
        Some(s) => s.iter().for_each(|&i| probs[i as usize] /= total),
        None => probs.iter_mut().for_each(|p| *p /= total),
    }
    Some(total)
}
