//! The domain as a generative model, for planners that never enumerate the states: sample
//! a step from (x, y, a_r), update a belief over the intention exactly from (x, b, a_r, x'),
//! and list the successors of (x, b, a_r) with their probabilities and posteriors.
//!
//! The semantics are the enumerated MOMDP's, step for step: the human's action is drawn
//! from the robot's model of the human, [`Domain::resolve`] gives x' and the events, and
//! the next intention follows [`Domain::next_intention`]; a terminal x absorbs with reward
//! 0 and intention `none`. A belief is a [`HiddenDist`] over the hidden values: with one
//! human type, the labels of [`Intention::label`] (objects by index, then `none` at label
//! k; labels past k are 0); with T types (`[[human_types]]`), value `t · (k + 1) + label`
//! is type t with that intention, and each type moves by its own form (see
//! [`Domain::type_action_probs`]; the type never changes within an episode, so a state
//! drawn for planning is a type and a [`State`], see [`Generative::sample_as`]). A belief
//! has a fixed size and every call works on the stack: nothing here allocates.
//!
//! With one Boltzmann type (every scenario without `[[human_types]]`) each call computes
//! exactly what it did before types existed, bit for bit.
//!
//! A tree search calls these millions of times per second (`cargo bench -p tandem-model
//! --bench generative`). The calls trust their x to come from this model (its initial
//! state, a sample or a successor); an x from elsewhere can be checked once with
//! [`Generative::check`].

use rand::Rng;
use tandem_pomdp::{sample_weighted, uniform_index, unit_f64};

use crate::build::ACTIONS;
use crate::domain::Form;
use crate::domain::{Boltzmann, Domain};
use crate::limits::{HiddenDist, IntentionDist, MAX_HIDDEN, MAX_LABELS, MAX_OBJECTS};
use crate::scenario::{Scenario, ScenarioError};
use crate::state::{Action, Event, Events, Intention, Observed, Status};
use crate::types::Choice;

/// A full state of the domain: the observed part and the human's intention.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct State {
    /// The observed part.
    pub x: Observed,
    /// The hidden intention.
    pub y: Intention,
}

/// One sampled step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledStep {
    /// The state reached.
    pub next: State,
    /// The human's action drawn from the model (`Wait` from a terminal state, where none is
    /// drawn).
    pub human: Action,
    /// The events of the step.
    pub events: Events,
    /// The reward of the step: the scenario's constants for its events.
    pub reward: f64,
}

/// One possible outcome x' of a robot action from a belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Successor {
    /// The observed part reached.
    pub next: Observed,
    /// P(x' | x, b, a_r).
    pub prob: f64,
    /// The expected reward of the step given that it reached x'.
    pub reward: f64,
    /// The belief over the hidden values (the intention, with types (type, intention))
    /// after reaching x'.
    pub belief: HiddenDist,
}

impl Successor {
    const EMPTY: Successor = Successor {
        next: Observed::from_key(0),
        prob: 0.0,
        reward: 0.0,
        belief: [0.0; MAX_HIDDEN],
    };
}

/// The successors of (x, b, a_r): at most one per human action, each x' once, in the order
/// of the first human action (North, South, East, West, Wait) that reaches it; only those of
/// positive probability. A buffer for [`Generative::successors`], reused from call to call.
#[derive(Clone, Debug)]
pub struct Successors {
    len: usize,
    items: [Successor; ACTIONS],
    expected_reward: f64,
}

impl Default for Successors {
    fn default() -> Self {
        Successors::new()
    }
}

impl Successors {
    /// An empty buffer.
    pub fn new() -> Successors {
        Successors {
            len: 0,
            items: [Successor::EMPTY; ACTIONS],
            expected_reward: 0.0,
        }
    }

    /// The successors.
    #[inline]
    pub fn as_slice(&self) -> &[Successor] {
        &self.items[..self.len]
    }

    /// How many successors there are.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (never after a call to [`Generative::successors`] with a
    /// belief of positive mass).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The successors, in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Successor> {
        self.as_slice().iter()
    }

    /// R(x, b, a_r) = Σ_y b(y) R(x, y, a_r): the expected reward of the step.
    #[inline]
    pub fn expected_reward(&self) -> f64 {
        self.expected_reward
    }
}

impl<'a> IntoIterator for &'a Successors {
    type Item = &'a Successor;
    type IntoIter = std::slice::Iter<'a, Successor>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Why a state or belief handed to [`Generative::check`] does not belong to the model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StateError {
    /// An agent stands outside the grid or on a wall.
    #[error("the {agent}'s cell {cell} is {problem}")]
    Cell {
        /// `robot` or `human`.
        agent: &'static str,
        /// The cell index.
        cell: u16,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// Both agents on one cell.
    #[error("the robot and the human share cell {0}")]
    SharedCell(u16),
    /// An agent holds several objects.
    #[error("the {0} holds more than one object")]
    SeveralLoads(&'static str),
    /// An object past the scenario's objects has a status other than the floor's.
    #[error(
        "object {index} has a status, but the scenario's objects are numbered 0 to {}",
        .objects - 1
    )]
    NoSuchObject {
        /// The object's index.
        index: usize,
        /// The scenario's objects.
        objects: usize,
    },
    /// A belief entry is negative, not a number, or on an intention inconsistent with x.
    #[error("the belief gives label {label} the probability {value}: {problem}")]
    Belief {
        /// The label.
        label: usize,
        /// Its probability.
        value: f64,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// The belief does not sum to 1.
    #[error("the belief sums to {0}, not 1")]
    BeliefSum(f64),
}

/// The domain as a generative model (see the module docs). Cheap to share between
/// threads: every call takes `&self`.
#[derive(Clone, Debug)]
pub struct Generative {
    domain: Domain,
    /// The reward of every set of events, by [`Events::bits`].
    rewards: [f64; 128],
    /// Whether the model has one type and it is Boltzmann: the one-model fast paths.
    single: bool,
}

impl Generative {
    /// The generative model of a domain.
    pub fn new(domain: Domain) -> Generative {
        let rewards = std::array::from_fn(|bits| {
            domain.reward(
                Event::ALL
                    .into_iter()
                    .filter(|&e| bits & (1 << e as usize) != 0)
                    .collect(),
            )
        });
        Generative {
            single: domain.num_types() == 1 && domain.boltzmann_of(0).is_some(),
            rewards,
            domain,
        }
    }

    /// Validates the scenario and builds its domain's generative model (no enumeration).
    pub fn from_scenario(scenario: Scenario) -> Result<Generative, ScenarioError> {
        Domain::new(scenario).map(Generative::new)
    }

    /// The domain: cells, distances ([`Domain::distance`]), the step function.
    #[inline]
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The number of objects k; beliefs have k + 1 labels per type.
    #[inline]
    pub fn objects(&self) -> usize {
        self.domain.objects()
    }

    /// The number of human types T (1 without `[[human_types]]`).
    #[inline]
    pub fn types(&self) -> usize {
        self.domain.num_types()
    }

    /// The entries of a belief in use: T · (k + 1) (k + 1 with one type).
    #[inline]
    pub fn hidden_len(&self) -> usize {
        self.types() * (self.objects() + 1)
    }

    /// The index of hidden value (type t, intention g) in a belief: t · (k + 1) + label.
    #[inline]
    pub fn hidden_index(&self, t: usize, g: Intention) -> usize {
        let k = self.objects();
        t * (k + 1) + g.label(k)
    }

    /// The type and intention of hidden value `h`.
    #[inline]
    pub fn hidden_value(&self, h: usize) -> (usize, Intention) {
        let k = self.objects();
        (h / (k + 1), Intention::from_label(h % (k + 1), k))
    }

    /// The probability of type t under belief `b`.
    #[inline]
    pub fn type_probability(&self, b: &HiddenDist, t: usize) -> f64 {
        let l = self.objects() + 1;
        b[t * l..(t + 1) * l].iter().sum()
    }

    /// The Boltzmann model of the one-model case.
    #[inline]
    fn single_model(&self) -> Boltzmann<'_> {
        self.domain
            .boltzmann_of(0)
            .unwrap_or_else(|| self.domain.primary())
    }

    /// The initial observed part x0 and belief b0: each type's prior times its intention
    /// at x0 (with one Boltzmann type, the redraw at the human's start).
    pub fn initial(&self) -> (Observed, HiddenDist) {
        let d = &self.domain;
        if self.types() == 1 {
            return (d.initial(), d.type_initial(0));
        }
        let l = self.objects() + 1;
        let mut b = [0.0; MAX_HIDDEN];
        for t in 0..self.types() {
            let prior = d.human_type(t).prior;
            let dist = d.type_initial(t);
            for (o, &p) in b[t * l..(t + 1) * l].iter_mut().zip(&dist[..l]) {
                *o = prior * p;
            }
        }
        (d.initial(), b)
    }

    /// A state drawn from the initial distribution (its type drawn too and dropped: with
    /// several types, use [`Generative::sample_initial_typed`]).
    pub fn sample_initial<R: Rng + ?Sized>(&self, rng: &mut R) -> State {
        self.sample_initial_typed(rng).1
    }

    /// A type and a state drawn from the initial distribution.
    pub fn sample_initial_typed<R: Rng + ?Sized>(&self, rng: &mut R) -> (usize, State) {
        let (x, b) = self.initial();
        let (t, y) = self.sample_hidden(&b, rng);
        (t, State { x, y })
    }

    /// An intention drawn from a belief (with types, the intention of a drawn hidden value).
    #[inline]
    pub fn sample_intention<R: Rng + ?Sized>(&self, b: &HiddenDist, rng: &mut R) -> Intention {
        self.sample_hidden(b, rng).1
    }

    /// A hidden value (type, intention) drawn from a belief.
    #[inline]
    pub fn sample_hidden<R: Rng + ?Sized>(
        &self,
        b: &HiddenDist,
        rng: &mut R,
    ) -> (usize, Intention) {
        let n = self.hidden_len();
        let total: f64 = b[..n].iter().sum();
        self.hidden_value(sample_weighted(rng, &b[..n], total))
    }

    /// Whether every object is boxed.
    #[inline]
    pub fn is_terminal(&self, x: Observed) -> bool {
        self.domain.is_terminal(x)
    }

    /// The objects on the floor in x, a bit per object.
    #[inline]
    pub fn floor_objects(&self, x: Observed) -> u32 {
        x.floor_mask(self.objects())
    }

    /// The labels an intention may have in x, a bit per label
    /// ([`Domain::consistent_intentions`]).
    #[inline]
    pub fn consistent_labels(&self, x: Observed) -> u32 {
        self.domain.consistent_intentions(x)
    }

    /// The reward of a step's events (the scenario's constants, summed).
    #[inline]
    pub fn reward(&self, events: Events) -> f64 {
        self.rewards[events.bits() as usize]
    }

    /// Samples a step from (x, y) under robot action `a_r` as the first type (the only
    /// one without `[[human_types]]`): see [`Generative::sample_as`].
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, s: State, a_r: Action, rng: &mut R) -> SampledStep {
        self.sample_as(0, s, a_r, rng)
    }

    /// Samples a step from (x, y) under robot action `a_r` for a human of type t: the
    /// human's action from the type's form, the step through [`Domain::resolve`], then the
    /// next intention. From a terminal x the state stays (with intention `none`), with no
    /// event and reward 0, and nothing is drawn.
    #[inline]
    pub fn sample_as<R: Rng + ?Sized>(
        &self,
        t: usize,
        s: State,
        a_r: Action,
        rng: &mut R,
    ) -> SampledStep {
        let d = &self.domain;
        if d.is_terminal(s.x) {
            return SampledStep {
                next: State {
                    x: s.x,
                    y: Intention::None,
                },
                human: Action::Wait,
                events: Events::NONE,
                reward: 0.0,
            };
        }
        let k = self.objects();
        let (a_h, x, events, y) = match d.form(t) {
            Form::Boltzmann { .. } => {
                let b = d.boltzmann_of(t).expect("a Boltzmann form");
                let ph = b.action_probs(d, s.x, s.y);
                let a_h = Action::from_index(sample_weighted(rng, &ph, 1.0));
                let (x, events) = d.resolve(s.x, s.y, a_r, a_h);
                let y = self.sample_boltzmann_next(&b, s.y, x, rng);
                (a_h, x, events, y)
            }
            Form::Rule { switch, noise } => {
                // The agent's own order: the target (switched or not), then the move.
                let mut choices = [Choice::default(); MAX_LABELS];
                let n = d.rule_choices(s.x, s.y, switch, &mut choices);
                let c = if n == 1 {
                    choices[0].label
                } else {
                    let w: [f64; MAX_LABELS] = std::array::from_fn(|i| choices[i].weight);
                    choices[sample_weighted(rng, &w[..n], 1.0)].label
                };
                let a_h = if noise > 0.0 && unit_f64(rng) < noise {
                    Action::from_index(uniform_index(rng, ACTIONS))
                } else {
                    d.rule_move(s.x, c)
                };
                let (x, events) = d.resolve(s.x, s.y, a_r, a_h);
                (a_h, x, events, Intention::from_label(d.rule_next(c, x), k))
            }
            Form::Random => {
                let a_h = Action::from_index(uniform_index(rng, ACTIONS));
                let (x, events) = d.resolve(s.x, s.y, a_r, a_h);
                let y = x
                    .human_load(k)
                    .map_or(Intention::None, |i| Intention::Object(i as u8));
                (a_h, x, events, y)
            }
        };
        SampledStep {
            next: State { x, y },
            human: a_h,
            events,
            reward: self.reward(events),
        }
    }

    /// Draws the intention after a step with intention g that reached x', with the
    /// probabilities of [`Domain::next_intention`] (the first type's, if it is Boltzmann).
    #[inline]
    pub fn sample_next_intention<R: Rng + ?Sized>(
        &self,
        g: Intention,
        next: Observed,
        rng: &mut R,
    ) -> Intention {
        self.sample_boltzmann_next(&self.single_model(), g, next, rng)
    }

    #[inline]
    fn sample_boltzmann_next<R: Rng + ?Sized>(
        &self,
        b: &Boltzmann<'_>,
        g: Intention,
        next: Observed,
        rng: &mut R,
    ) -> Intention {
        let k = self.objects();
        if let Some(i) = next.human_load(k) {
            return Intention::Object(i as u8);
        }
        match g {
            Intention::Object(i) if next.status(i as usize) != Status::Floor => {
                self.sample_redraw(b, next, rng)
            }
            // Kept with 1 - switch; with switch a redraw, which may give g again.
            _ if b.switch > 0.0 && unit_f64(rng) < b.switch => self.sample_redraw(b, next, rng),
            _ => g,
        }
    }

    /// Draws from the redraw distribution at the human's cell of x ([`Domain::redraw`]).
    #[inline]
    fn sample_redraw<R: Rng + ?Sized>(
        &self,
        b: &Boltzmann<'_>,
        x: Observed,
        rng: &mut R,
    ) -> Intention {
        let d = &self.domain;
        let c = x.human();
        let floor = x.floor_mask(self.objects());
        let mut total = 0.0;
        let mut bits = floor;
        while bits != 0 {
            total += b.redraw_weight(d, bits.trailing_zeros() as usize, c);
            bits &= bits - 1;
        }
        if total == 0.0 {
            return Intention::None;
        }
        let mut u = unit_f64(rng) * (total + b.idle);
        let mut bits = floor;
        let mut last = 0;
        while bits != 0 {
            let g = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let w = b.redraw_weight(d, g, c);
            if u < w {
                return Intention::Object(g as u8);
            }
            u -= w;
            if w > 0.0 {
                last = g;
            }
        }
        // What is left is `none`'s weight, or rounding when `idle` is 0.
        if b.idle > 0.0 {
            Intention::None
        } else {
            Intention::Object(last as u8)
        }
    }

    /// The successors x' of x under `a_r` for each human action, with the events of a step
    /// without intention (`TookIntended` is the one event that depends on it, see
    /// [`Domain::robot_picked`]).
    #[inline]
    fn steps(&self, x: Observed, a_r: Action) -> [(Observed, Events); ACTIONS] {
        std::array::from_fn(|a_h| {
            self.domain
                .resolve(x, Intention::None, a_r, Action::from_index(a_h))
        })
    }

    /// The belief at a terminal x: `none` for each type, with the type's probability under
    /// `b` (with one type, `none` with probability 1).
    fn terminal_belief(&self, b: &HiddenDist, out: &mut HiddenDist) {
        let k = self.objects();
        *out = [0.0; MAX_HIDDEN];
        if self.types() == 1 {
            out[k] = 1.0;
            return;
        }
        let total: f64 = b[..self.hidden_len()].iter().sum();
        for t in 0..self.types() {
            out[t * (k + 1) + k] = self.type_probability(b, t) / total;
        }
    }

    /// The exact belief update: from belief `b` over the hidden values at x, robot action
    /// `a_r` and the x' seen, writes b'(y') ∝ Σ_y b(y) Σ_{a_h → x'} P(a_h, y' | x, y) (for a
    /// Boltzmann type P(a_h | x, y) P(y' | y, x')) into `out` and returns
    /// P(x' | x, b, a_r). An x' that cannot follow (probability 0) returns 0 and leaves
    /// `out` all zero. From a terminal x, x' = x has probability 1 and the belief `none`
    /// (for each type, with its probability).
    ///
    /// Equal to `tandem_pomdp::Momdp::update` on the enumerated model to rounding (the
    /// tests check 1e-12).
    pub fn update(
        &self,
        x: Observed,
        b: &HiddenDist,
        a_r: Action,
        next: Observed,
        out: &mut HiddenDist,
    ) -> f64 {
        let d = &self.domain;
        let k = self.objects();
        *out = [0.0; MAX_HIDDEN];
        if d.is_terminal(x) {
            if next != x {
                return 0.0;
            }
            self.terminal_belief(b, out);
            return 1.0;
        }
        let steps = self.steps(x, a_r);
        let mut reaches = [false; ACTIONS];
        for (r, s) in reaches.iter_mut().zip(&steps) {
            *r = s.0 == next;
        }
        if !reaches.contains(&true) {
            return 0.0;
        }
        if !self.single {
            return self.update_typed(x, b, &reaches, next, out);
        }
        let model = self.single_model();
        // The evidence of each intention: the mass of the human moves that reach x'.
        let mut evidence = [0.0; MAX_LABELS];
        for (label, (&p, e)) in b[..=k].iter().zip(&mut evidence).enumerate() {
            if p == 0.0 {
                continue;
            }
            let ph = model.action_probs(d, x, Intention::from_label(label, k));
            let mut moves = 0.0;
            for (a_h, &q) in ph.iter().enumerate() {
                if reaches[a_h] {
                    moves += q;
                }
            }
            *e = p * moves;
        }
        self.posterior(&model, &evidence, next, out)
    }

    /// [`Generative::update`] for several types or a type that is not Boltzmann.
    fn update_typed(
        &self,
        x: Observed,
        b: &HiddenDist,
        reaches: &[bool; ACTIONS],
        next: Observed,
        out: &mut HiddenDist,
    ) -> f64 {
        let d = &self.domain;
        let k = self.objects();
        let l = k + 1;
        let mut joint = [0.0; MAX_LABELS];
        let mut total = 0.0;
        for t in 0..self.types() {
            let block = t * l..(t + 1) * l;
            let model = d.boltzmann_of(t);
            let mut evidence = [0.0; MAX_LABELS];
            for (label, &p) in b[block.clone()].iter().enumerate() {
                if p == 0.0 {
                    continue;
                }
                let g = Intention::from_label(label, k);
                match &model {
                    Some(m) => {
                        let ph = m.action_probs(d, x, g);
                        let moves: f64 = (0..ACTIONS).filter(|&a| reaches[a]).map(|a| ph[a]).sum();
                        evidence[label] = p * moves;
                    }
                    None => {
                        for a_h in (0..ACTIONS).filter(|&a| reaches[a]) {
                            let q = d.type_joint_into(
                                t,
                                x,
                                g,
                                Action::from_index(a_h),
                                next,
                                &mut joint,
                            );
                            total += p * q;
                            for (o, &j) in out[block.clone()].iter_mut().zip(&joint[..l]) {
                                *o += p * j;
                            }
                        }
                    }
                }
            }
            if let Some(m) = &model {
                total += self.push_block(m, &evidence, next, &mut out[block]);
            }
        }
        normalise(out, self.hidden_len(), total)
    }

    /// Pushes the evidence over the intention at the start of a step through the next
    /// intention's rules at x' into `out`, normalised; returns the evidence's total mass (0,
    /// with `out` zero, if there is none).
    #[inline]
    fn posterior(
        &self,
        model: &Boltzmann<'_>,
        evidence: &IntentionDist,
        next: Observed,
        out: &mut HiddenDist,
    ) -> f64 {
        let k = self.objects();
        let total: f64 = evidence[..=k].iter().sum();
        if total <= 0.0 || total.is_nan() {
            *out = [0.0; MAX_HIDDEN];
            return 0.0;
        }
        if let Some(i) = next.human_load(k) {
            *out = [0.0; MAX_HIDDEN];
            out[i] = 1.0;
            return total;
        }
        // Every intention either keeps its label with 1 - switch (an object still on the
        // floor, or `none`) or goes to the redraw at x'; the redraw's mass is shared.
        let mut redrawn = 0.0;
        for (label, &e) in evidence[..=k].iter().enumerate() {
            if e == 0.0 {
                continue;
            }
            let gone = label < k && next.status(label) != Status::Floor;
            if gone {
                redrawn += e;
            } else {
                out[label] += (1.0 - model.switch) * e;
                redrawn += model.switch * e;
            }
        }
        if redrawn > 0.0 {
            let mut r = [0.0; MAX_LABELS];
            model.redraw_into(&self.domain, next, &mut r);
            for (o, &q) in out[..=k].iter_mut().zip(&r[..=k]) {
                *o += redrawn * q;
            }
        }
        let sum: f64 = out[..=k].iter().sum();
        for o in &mut out[..=k] {
            *o /= sum;
        }
        total
    }

    /// [`Generative::posterior`] for one type's block of a typed belief, unnormalised
    /// (added into `out`); returns the block's evidence.
    fn push_block(
        &self,
        model: &Boltzmann<'_>,
        evidence: &IntentionDist,
        next: Observed,
        out: &mut [f64],
    ) -> f64 {
        let k = self.objects();
        let total: f64 = evidence[..=k].iter().sum();
        if total <= 0.0 || total.is_nan() {
            return 0.0;
        }
        if let Some(i) = next.human_load(k) {
            out[i] += total;
            return total;
        }
        let mut redrawn = 0.0;
        for (label, &e) in evidence[..=k].iter().enumerate() {
            if e == 0.0 {
                continue;
            }
            let gone = label < k && next.status(label) != Status::Floor;
            if gone {
                redrawn += e;
            } else {
                out[label] += (1.0 - model.switch) * e;
                redrawn += model.switch * e;
            }
        }
        if redrawn > 0.0 {
            let mut r = [0.0; MAX_LABELS];
            model.redraw_into(&self.domain, next, &mut r);
            for (o, &q) in out[..=k].iter_mut().zip(&r[..=k]) {
                *o += redrawn * q;
            }
        }
        total
    }

    /// R(x, b, a_r) = Σ_y b(y) Σ_{a_h} P(a_h | x, y) r(events): the expected reward of a
    /// step from a belief (0 from a terminal x).
    pub fn expected_reward(&self, x: Observed, b: &HiddenDist, a_r: Action) -> f64 {
        let mut out = Successors::new();
        self.successors(x, b, a_r, &mut out);
        out.expected_reward
    }

    /// Every x' that action `a_r` can reach from belief `b` at x, with its probability, the
    /// expected reward given x' and the posterior belief, written into `out` (see
    /// [`Successors`]). The probabilities sum to the belief's mass (1, to rounding). From a
    /// terminal x: x itself, with probability 1, reward 0 and the belief `none` (for each
    /// type, with its probability).
    pub fn successors(&self, x: Observed, b: &HiddenDist, a_r: Action, out: &mut Successors) {
        let d = &self.domain;
        let k = self.objects();
        out.len = 0;
        out.expected_reward = 0.0;
        if d.is_terminal(x) {
            let mut belief = [0.0; MAX_HIDDEN];
            self.terminal_belief(b, &mut belief);
            out.items[0] = Successor {
                next: x,
                prob: 1.0,
                reward: 0.0,
                belief,
            };
            out.len = 1;
            return;
        }
        let steps = self.steps(x, a_r);
        // Group the human moves by the x' they reach, in order of first appearance.
        let mut group = [0usize; ACTIONS];
        let mut groups = 0;
        for a_h in 0..ACTIONS {
            group[a_h] = match (0..a_h).find(|&j| steps[j].0 == steps[a_h].0) {
                Some(j) => group[j],
                None => {
                    groups += 1;
                    groups - 1
                }
            };
        }
        let picked: [Option<usize>; ACTIONS] =
            std::array::from_fn(|a_h| d.robot_picked(x, steps[a_h].0));
        let base: [f64; ACTIONS] = std::array::from_fn(|a_h| self.reward(steps[a_h].1));
        if !self.single {
            self.successors_typed(x, b, &steps, &group, groups, &picked, &base, out);
            return;
        }
        let model = self.single_model();
        let mut evidence = [[0.0; MAX_LABELS]; ACTIONS];
        let mut reward = [0.0; ACTIONS];
        for (label, &p) in b[..=k].iter().enumerate() {
            if p == 0.0 {
                continue;
            }
            let ph = model.action_probs(d, x, Intention::from_label(label, k));
            for a_h in 0..ACTIONS {
                let m = p * ph[a_h];
                if m == 0.0 {
                    continue;
                }
                evidence[group[a_h]][label] += m;
                let r = if picked[a_h] == Some(label) {
                    // TookIntended: this move takes the object the human intends.
                    let mut events = steps[a_h].1;
                    events.insert(Event::TookIntended);
                    self.reward(events)
                } else {
                    base[a_h]
                };
                reward[group[a_h]] += m * r;
            }
        }
        for g in 0..groups {
            let a_h = group
                .iter()
                .position(|&j| j == g)
                .expect("every group has a move");
            let next = steps[a_h].0;
            let mut belief = [0.0; MAX_HIDDEN];
            let prob = self.posterior(&model, &evidence[g], next, &mut belief);
            out.expected_reward += reward[g];
            if prob > 0.0 {
                out.items[out.len] = Successor {
                    next,
                    prob,
                    reward: reward[g] / prob,
                    belief,
                };
                out.len += 1;
            }
        }
    }

    /// [`Generative::successors`] for several types or a type that is not Boltzmann.
    #[allow(clippy::too_many_arguments)]
    fn successors_typed(
        &self,
        x: Observed,
        b: &HiddenDist,
        steps: &[(Observed, Events); ACTIONS],
        group: &[usize; ACTIONS],
        groups: usize,
        picked: &[Option<usize>; ACTIONS],
        base: &[f64; ACTIONS],
        out: &mut Successors,
    ) {
        let d = &self.domain;
        let k = self.objects();
        let l = k + 1;
        // Per group: the unnormalised posterior, its mass and its reward mass.
        let mut mass = [[0.0; MAX_HIDDEN]; ACTIONS];
        let mut prob = [0.0; ACTIONS];
        let mut reward = [0.0; ACTIONS];
        let mut joint = [0.0; MAX_LABELS];
        for t in 0..self.types() {
            let model = d.boltzmann_of(t);
            let mut evidence = [[0.0; MAX_LABELS]; ACTIONS];
            for label in 0..l {
                let p = b[t * l + label];
                if p == 0.0 {
                    continue;
                }
                let g = Intention::from_label(label, k);
                let ph = d.type_action_probs(t, x, g);
                for a_h in 0..ACTIONS {
                    let m = p * ph[a_h];
                    if m == 0.0 {
                        continue;
                    }
                    let j = group[a_h];
                    let r = if picked[a_h] == Some(label) {
                        let mut events = steps[a_h].1;
                        events.insert(Event::TookIntended);
                        self.reward(events)
                    } else {
                        base[a_h]
                    };
                    reward[j] += m * r;
                    if model.is_some() {
                        evidence[j][label] += m;
                    } else {
                        let q = d.type_joint_into(
                            t,
                            x,
                            g,
                            Action::from_index(a_h),
                            steps[a_h].0,
                            &mut joint,
                        );
                        prob[j] += p * q;
                        for (o, &v) in mass[j][t * l..(t + 1) * l].iter_mut().zip(&joint[..l]) {
                            *o += p * v;
                        }
                    }
                }
            }
            if let Some(m) = &model {
                for j in 0..groups {
                    let a_h = group.iter().position(|&i| i == j).expect("a move");
                    prob[j] += self.push_block(
                        m,
                        &evidence[j],
                        steps[a_h].0,
                        &mut mass[j][t * l..(t + 1) * l],
                    );
                }
            }
        }
        for j in 0..groups {
            let a_h = group.iter().position(|&i| i == j).expect("a move");
            out.expected_reward += reward[j];
            let mut belief = mass[j];
            if normalise(&mut belief, self.hidden_len(), prob[j]) > 0.0 {
                out.items[out.len] = Successor {
                    next: steps[a_h].0,
                    prob: prob[j],
                    reward: reward[j] / prob[j],
                    belief,
                };
                out.len += 1;
            }
        }
    }

    /// Checks that x is a state of this model's grid (agents on distinct non-wall cells, at
    /// most one load each, no status past the scenario's objects) and that `b` is a belief
    /// over intentions consistent with x; for an x or belief that did not come from the
    /// model, before handing it to the other calls. With types, the label of a
    /// [`StateError::Belief`] is the hidden value's index.
    pub fn check(&self, x: Observed, b: &HiddenDist) -> Result<(), StateError> {
        let d = &self.domain;
        let k = self.objects();
        for (agent, cell) in [("robot", x.robot()), ("human", x.human())] {
            if cell as usize >= d.cells() {
                return Err(StateError::Cell {
                    agent,
                    cell,
                    problem: "outside the grid",
                });
            }
            if d.is_wall(cell) {
                return Err(StateError::Cell {
                    agent,
                    cell,
                    problem: "a wall",
                });
            }
        }
        if x.robot() == x.human() {
            return Err(StateError::SharedCell(x.robot()));
        }
        for index in k..MAX_OBJECTS {
            if x.status(index) != Status::Floor {
                return Err(StateError::NoSuchObject { index, objects: k });
            }
        }
        for (agent, s) in [("robot", Status::Robot), ("human", Status::Human)] {
            if x.mask_of(k, s).count_ones() > 1 {
                return Err(StateError::SeveralLoads(agent));
            }
        }
        let n = self.hidden_len();
        let mut sum = 0.0;
        for (label, &value) in b.iter().enumerate() {
            // `label` is a hidden value: type label / (k + 1), intention label % (k + 1).
            let consistent = label < n && {
                let (t, g) = self.hidden_value(label);
                d.type_consistent(t, x) & (1 << g.label(k)) != 0
            };
            let problem = if value.is_nan() || value < 0.0 {
                "not a probability"
            } else if value > 0.0 && !consistent {
                "an intention inconsistent with x"
            } else {
                sum += value;
                continue;
            };
            return Err(StateError::Belief {
                label,
                value,
                problem,
            });
        }
        if (sum - 1.0).abs() > 1e-9 {
            return Err(StateError::BeliefSum(sum));
        }
        Ok(())
    }
}

/// Divides the first `n` entries of `out` by their sum and returns `total`; leaves `out`
/// zero and returns 0 when there is no mass.
#[inline]
fn normalise(out: &mut HiddenDist, n: usize, total: f64) -> f64 {
    let sum: f64 = out[..n].iter().sum();
    if total <= 0.0 || total.is_nan() || sum <= 0.0 {
        *out = [0.0; MAX_HIDDEN];
        return 0.0;
    }
    for o in &mut out[..n] {
        *o /= sum;
    }
    total
}
