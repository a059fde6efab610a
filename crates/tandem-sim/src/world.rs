//! Worlds: what the robot acts in. The domain world holds the true state and a human agent
//! and steps with the domain's own step function, the robot tracking its belief in the
//! enumerated MOMDP; the generative world does the same without any enumeration, tracking
//! the belief through the domain's generative model (for scenarios too large to enumerate,
//! and for policies that plan on the generative model); the model world samples any `Momdp`
//! (a `.pomdp` file, say) through its generative step.

use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tandem_humans::{Human, HumanKind};
use tandem_model::{Action, Domain, DomainModel, Event, Events, Intention, Observed, Status};
use tandem_pomdp::{Belief, BeliefError, Momdp};

use crate::SimError;

/// A model a world acts over: borrowed for a batch (a world per episode, the model on the
/// caller's stack), or shared for a world that outlives its caller's frame (a studio
/// session, a Python environment: `World<'static>`).
pub enum Held<'a, T> {
    /// Borrowed for the world's life.
    Borrowed(&'a T),
    /// Shared, owned in part by the world.
    Shared(std::sync::Arc<T>),
}

impl<T> std::ops::Deref for Held<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        match self {
            Held::Borrowed(t) => t,
            Held::Shared(t) => t,
        }
    }
}

impl<'a, T> From<&'a T> for Held<'a, T> {
    fn from(t: &'a T) -> Self {
        Held::Borrowed(t)
    }
}

impl<'a, T> From<&'a std::sync::Arc<T>> for Held<'a, T> {
    fn from(t: &'a std::sync::Arc<T>) -> Self {
        Held::Borrowed(t)
    }
}

impl<'a, T> From<&'a Box<T>> for Held<'a, T> {
    fn from(t: &'a Box<T>) -> Self {
        Held::Borrowed(t)
    }
}

impl<T> From<std::sync::Arc<T>> for Held<'static, T> {
    fn from(t: std::sync::Arc<T>) -> Self {
        Held::Shared(t)
    }
}

/// The start of an episode: the observed part the robot sees and its belief.
#[derive(Clone, Debug)]
pub struct Start {
    /// x0, as the world numbers it (the MOMDP index; in a generative world, the packed x).
    pub observed: usize,
    /// The robot's initial belief over x0's hidden values.
    pub belief: Belief,
}

/// What one step produced.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// The x' the robot sees, as the world numbers it.
    pub observed: usize,
    /// The observation z it receives.
    pub observation: usize,
    /// The reward of the step.
    pub reward: f64,
    /// The domain events of the step (none in a model world).
    pub events: Events,
    /// The human's action, in a domain world.
    pub human_action: Option<Action>,
    /// Whether the episode is over (every object boxed).
    pub done: bool,
}

/// The true state of a domain world, as traces record it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DomainView {
    /// The robot's cell.
    pub robot: [u16; 2],
    /// The human's cell.
    pub human: [u16; 2],
    /// The object the robot carries.
    pub robot_load: Option<usize>,
    /// The object the human carries.
    pub human_load: Option<usize>,
    /// Each object's status.
    pub objects: Vec<Status>,
    /// The human agent's own intention.
    pub human_intention: String,
}

/// Something the robot acts in, one episode at a time.
pub trait World {
    /// The discount of the returns.
    fn discount(&self) -> f64;

    /// Starts an episode.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError>;

    /// Applies the robot's action.
    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError>;

    /// The robot's belief after `action` from `belief` and the step's `outcome` (x' and z
    /// only: what the robot saw), written into `out` (whose buffers are reused: a belief the
    /// last update made, so that a sparse one is cleared where it held mass only); returns
    /// the outcome's probability under the robot's model, or
    /// `BeliefError::ImpossibleObservation` if it has none.
    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError>;

    /// The belief to restart from at x' when the robot's model gave the step probability 0.
    fn fallback_belief(&self, observed: usize) -> Belief;

    /// The true state, for traces (domain worlds only).
    fn view(&self) -> Option<DomainView> {
        None
    }

    /// Names of the hidden values of x, for traces.
    fn hidden_names(&self, observed: usize) -> Vec<String>;

    /// With several human types: the belief's marginals over the types and over the
    /// intentions, named, for traces (`None` with one type or no human).
    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        let _ = belief;
        None
    }

    /// The belief's probability of the true human's type, where the human is one of
    /// several listed types (`None` otherwise).
    fn type_posterior(&self, belief: &Belief) -> Option<f64> {
        let _ = belief;
        None
    }

    /// Names of the robot's actions.
    fn action_name(&self, action: usize) -> String;
}

/// A world borrowed for the length of an episode (what [`crate::run_episode`] steps).
impl<W: World + ?Sized> World for &mut W {
    fn discount(&self) -> f64 {
        (**self).discount()
    }

    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError> {
        (**self).reset(rng)
    }

    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError> {
        (**self).step(action, rng)
    }

    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        (**self).update(belief, action, outcome, out)
    }

    fn fallback_belief(&self, observed: usize) -> Belief {
        (**self).fallback_belief(observed)
    }

    fn view(&self) -> Option<DomainView> {
        (**self).view()
    }

    fn hidden_names(&self, observed: usize) -> Vec<String> {
        (**self).hidden_names(observed)
    }

    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        (**self).marginals(belief)
    }

    fn type_posterior(&self, belief: &Belief) -> Option<f64> {
        (**self).type_posterior(belief)
    }

    fn action_name(&self, action: usize) -> String {
        (**self).action_name(action)
    }
}

/// The true state of a domain world, for traces.
fn domain_view(d: &Domain, x: Observed, human: &dyn Human) -> DomainView {
    let k = d.objects();
    let cell = |c: u16| {
        let (x, y) = d.cell_xy(c);
        [x, y]
    };
    DomainView {
        robot: cell(x.robot()),
        human: cell(x.human()),
        robot_load: x.robot_load(k),
        human_load: x.human_load(k),
        objects: (0..k).map(|i| x.status(i)).collect(),
        human_intention: human.intention().name(),
    }
}

/// A belief's marginals: over the human types, and over the intentions (each named).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Marginals {
    /// Each type's probability, in the scenario's order.
    pub types: Vec<(String, f64)>,
    /// Each intention's probability, summed over the types (`o0`, ..., `none`).
    pub intentions: Vec<(String, f64)>,
}

/// The arranging-objects mission with a simulated human.
pub struct DomainWorld<'a> {
    domain: Held<'a, DomainModel>,
    momdp: Held<'a, Momdp>,
    human: Box<dyn Human>,
    x: Observed,
    true_type: Option<usize>,
}

impl<'a> DomainWorld<'a> {
    /// A world over a built domain and its MOMDP (`domain.momdp()`), with this human.
    pub fn new(
        domain: impl Into<Held<'a, DomainModel>>,
        momdp: impl Into<Held<'a, Momdp>>,
        human: Box<dyn Human>,
    ) -> Self {
        let domain = domain.into();
        DomainWorld {
            x: domain.domain().initial(),
            domain,
            momdp: momdp.into(),
            human,
            true_type: None,
        }
    }

    /// A world with a human of this kind, which knows the human's type among the model's
    /// types ([`HumanKind::true_type`]) when there are several, for the `type_posterior`
    /// metric.
    pub fn of_kind(
        domain: impl Into<Held<'a, DomainModel>>,
        momdp: impl Into<Held<'a, Momdp>>,
        kind: HumanKind,
    ) -> Self {
        let world = DomainWorld::new(domain, momdp, kind.build());
        let d = world.domain.domain();
        let t = if d.num_types() > 1 {
            kind.true_type(d)
        } else {
            None
        };
        world.with_true_type(t)
    }

    /// The same world, its human being of type `t` of the model (`None`: unknown).
    pub fn with_true_type(mut self, t: Option<usize>) -> Self {
        self.true_type = t;
        self
    }

    /// The model's type of the simulated human, if known.
    pub fn true_type(&self) -> Option<usize> {
        self.true_type
    }

    /// The true observed part now.
    pub fn state(&self) -> Observed {
        self.x
    }
}

impl World for DomainWorld<'_> {
    fn discount(&self) -> f64 {
        self.momdp.discount()
    }

    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        self.momdp
            .update_belief(belief, action, outcome.observed, outcome.observation, out)
    }

    fn action_name(&self, action: usize) -> String {
        self.momdp.actions().name(action)
    }

    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError> {
        let d = self.domain.domain();
        self.x = d.initial();
        self.human.reset(d, self.x, rng);
        let belief = self
            .momdp
            .initial_belief()
            .expect("the domain starts from a single x");
        Ok(Start {
            observed: 0,
            belief,
        })
    }

    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError> {
        let d = self.domain.domain();
        let (next, outcome) = domain_step(d, &mut *self.human, self.x, action, rng);
        self.x = next;
        let observed = self
            .domain
            .space()
            .index_of(next)
            .ok_or(SimError::OutsideModel)?;
        Ok(Outcome {
            observed,
            ..outcome
        })
    }

    fn fallback_belief(&self, observed: usize) -> Belief {
        // The model's prior at x': each type's prior times where its intention restarts
        // there (the redraw, for a Boltzmann type), over the hidden values reachable with
        // x'. With one type the prior is 1 and this is the redraw.
        let sp = self.domain.space();
        let d = self.domain.domain();
        let k = d.objects();
        let xv = sp.observed(observed);
        let restarts: Vec<tandem_model::IntentionDist> =
            (0..d.num_types()).map(|t| d.type_restart(t, xv)).collect();
        let mut probs: Vec<f64> = sp
            .hidden(observed)
            .map(|(t, g)| d.human_type(t).prior * restarts[t][g.label(k)])
            .collect();
        let total: f64 = probs.iter().sum();
        if total > 0.0 {
            probs.iter_mut().for_each(|p| *p /= total);
        } else {
            let n = probs.len() as f64;
            probs.iter_mut().for_each(|p| *p = 1.0 / n);
        }
        Belief::from_raw(observed, probs)
    }

    fn view(&self) -> Option<DomainView> {
        Some(domain_view(self.domain.domain(), self.x, &*self.human))
    }

    fn hidden_names(&self, observed: usize) -> Vec<String> {
        self.domain
            .space()
            .hidden(observed)
            .map(|(t, g)| self.domain.hidden_name(t, g))
            .collect()
    }

    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        let hidden = self.domain.space().hidden(belief.observed());
        marginals(
            self.domain.domain(),
            hidden.zip(belief.probs().iter().copied()),
        )
    }

    fn type_posterior(&self, belief: &Belief) -> Option<f64> {
        let t = self.true_type?;
        Some(
            self.domain
                .space()
                .hidden(belief.observed())
                .zip(belief.probs())
                .filter(|((u, _), _)| *u == t)
                .map(|(_, &p)| p)
                .sum(),
        )
    }
}

/// Any model, sampled through its generative step (no human, no events, no terminal).
pub struct ModelWorld<'a> {
    model: Held<'a, Momdp>,
    state: usize,
    initial: Vec<(f64, Belief)>,
}

impl<'a> ModelWorld<'a> {
    /// A world that samples `model`.
    pub fn new(model: impl Into<Held<'a, Momdp>>) -> Self {
        let model = model.into();
        ModelWorld {
            state: 0,
            initial: model.initial_beliefs(),
            model,
        }
    }
}

impl World for ModelWorld<'_> {
    fn discount(&self) -> f64 {
        self.model.discount()
    }

    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        self.model
            .update_belief(belief, action, outcome.observed, outcome.observation, out)
    }

    fn action_name(&self, action: usize) -> String {
        self.model.actions().name(action)
    }

    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError> {
        self.state = self.model.sample_initial(rng);
        let x = self.model.observed_of(self.state);
        let belief = self
            .initial
            .iter()
            .find(|(_, b)| b.observed() == x)
            .map(|(_, b)| b.clone())
            .expect("the sampled state has positive initial probability");
        Ok(Start {
            observed: x,
            belief,
        })
    }

    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError> {
        let step = self.model.sample_step(self.state, action, rng);
        self.state = step.next;
        Ok(Outcome {
            observed: self.model.observed_of(step.next),
            observation: step.observation,
            reward: step.reward,
            events: Events::NONE,
            human_action: None,
            done: false,
        })
    }

    fn fallback_belief(&self, observed: usize) -> Belief {
        let n = self.model.hidden_len(observed);
        Belief::from_raw(observed, vec![1.0 / n as f64; n])
    }

    fn hidden_names(&self, observed: usize) -> Vec<String> {
        self.model
            .states_of(observed)
            .map(|s| self.model.states().name(s))
            .collect()
    }
}

/// The arranging-objects mission with a simulated human, without enumeration: the true
/// state, the human and `Domain::resolve` as in [`DomainWorld`] (the same draws from the
/// same streams, so both worlds meet the same human), the robot's belief tracked exactly
/// through `tandem_model::Generative::update`. Beliefs are in the numbering of
/// `tandem_model::DomainPlanner`: x by its packed value, intention labels `0..=k`; so the
/// policies that act here are those that plan on that model (`online`, POMCP on it, the
/// greedy robot). On 64-bit targets only, as that numbering.
#[cfg(target_pointer_width = "64")]
pub struct GenerativeWorld<'a> {
    generative: Held<'a, tandem_model::Generative>,
    human: Box<dyn Human>,
    x: Observed,
    true_type: Option<usize>,
}

#[cfg(target_pointer_width = "64")]
impl<'a> GenerativeWorld<'a> {
    /// A world over a generative model, with this human.
    pub fn new(
        generative: impl Into<Held<'a, tandem_model::Generative>>,
        human: Box<dyn Human>,
    ) -> Self {
        let generative = generative.into();
        GenerativeWorld {
            x: generative.domain().initial(),
            generative,
            human,
            true_type: None,
        }
    }

    /// A world with a human of this kind, which knows the human's type among the model's
    /// types ([`HumanKind::true_type`]) when there are several, for the `type_posterior`
    /// metric (as [`DomainWorld::of_kind`]).
    pub fn of_kind(
        generative: impl Into<Held<'a, tandem_model::Generative>>,
        kind: HumanKind,
    ) -> Self {
        let mut world = GenerativeWorld::new(generative, kind.build());
        let d = world.generative.domain();
        world.true_type = if d.num_types() > 1 {
            kind.true_type(d)
        } else {
            None
        };
        world
    }

    /// The true observed part now.
    pub fn state(&self) -> Observed {
        self.x
    }
}

#[cfg(target_pointer_width = "64")]
impl World for GenerativeWorld<'_> {
    fn discount(&self) -> f64 {
        self.generative.domain().scenario().discount
    }

    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError> {
        let d = self.generative.domain();
        let (x, b) = self.generative.initial();
        self.x = x;
        self.human.reset(d, x, rng);
        let belief = tandem_model::belief_of(x, &b, self.generative.hidden_len());
        Ok(Start {
            observed: belief.observed(),
            belief,
        })
    }

    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError> {
        let d = self.generative.domain();
        let (next, outcome) = domain_step(d, &mut *self.human, self.x, action, rng);
        self.x = next;
        Ok(Outcome {
            observed: next.key() as usize,
            ..outcome
        })
    }

    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        let n = self.generative.hidden_len();
        let mut b = [0.0; tandem_model::MAX_HIDDEN];
        for (q, &p) in b.iter_mut().zip(belief.probs()) {
            *q = p;
        }
        let mut next = [0.0; tandem_model::MAX_HIDDEN];
        let x = Observed::from_key(belief.observed() as u64);
        let x_next = Observed::from_key(outcome.observed as u64);
        let p = self
            .generative
            .update(x, &b, Action::from_index(action), x_next, &mut next);
        if p <= 0.0 {
            return Err(BeliefError::ImpossibleObservation {
                action,
                observed: outcome.observed,
                observation: outcome.observation,
            });
        }
        out.rewrite(outcome.observed).extend_from_slice(&next[..n]);
        Ok(p)
    }

    fn fallback_belief(&self, observed: usize) -> Belief {
        // The model's prior at x': each type's prior times where its intention restarts
        // there (the redraw, for a Boltzmann type), over the intentions x' allows, as in
        // `DomainWorld`. With one type the prior is 1 and this is the redraw.
        let d = self.generative.domain();
        let x = Observed::from_key(observed as u64);
        let k = d.objects();
        let l = k + 1;
        let n = self.generative.hidden_len();
        let allowed = d.consistent_intentions(x);
        let mut prior = [0.0; tandem_model::MAX_HIDDEN];
        for t in 0..d.num_types() {
            let restart = d.type_restart(t, x);
            let w = d.human_type(t).prior;
            for label in 0..l {
                if allowed & (1 << label) != 0 {
                    prior[t * l + label] = w * restart[label];
                }
            }
        }
        let total: f64 = prior[..n].iter().sum();
        if total > 0.0 {
            prior[..n].iter_mut().for_each(|p| *p /= total);
        } else {
            let m = (allowed.count_ones() as usize * d.num_types()) as f64;
            for (h, p) in prior[..n].iter_mut().enumerate() {
                *p = if allowed & (1 << (h % l)) != 0 {
                    1.0 / m
                } else {
                    0.0
                };
            }
        }
        tandem_model::belief_of(x, &prior, n)
    }

    fn view(&self) -> Option<DomainView> {
        Some(domain_view(self.generative.domain(), self.x, &*self.human))
    }

    fn hidden_names(&self, _observed: usize) -> Vec<String> {
        let g = &*self.generative;
        let d = g.domain();
        (0..g.hidden_len())
            .map(|h| {
                let (t, intention) = g.hidden_value(h);
                if d.num_types() == 1 {
                    intention.name()
                } else {
                    format!("{}-{}", d.human_type(t).name, intention.name())
                }
            })
            .collect()
    }

    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        let g = &*self.generative;
        let hidden = (0..belief.probs().len()).map(|h| g.hidden_value(h));
        marginals(g.domain(), hidden.zip(belief.probs().iter().copied()))
    }

    fn type_posterior(&self, belief: &Belief) -> Option<f64> {
        let t = self.true_type?;
        let l = self.generative.objects() + 1;
        Some(belief.probs()[t * l..(t + 1) * l].iter().sum())
    }

    fn action_name(&self, action: usize) -> String {
        Action::from_index(action).name().to_string()
    }
}

/// A scenario's world, enumerated or not: what a front end that drives episodes step by
/// step holds (a studio session, a Python environment), whichever model the robot tracks
/// its belief in.
#[cfg(target_pointer_width = "64")]
pub enum ScenarioWorld<'a> {
    /// Over the enumerated MOMDP.
    Domain(DomainWorld<'a>),
    /// Over the generative model.
    Generative(GenerativeWorld<'a>),
}

#[cfg(target_pointer_width = "64")]
impl ScenarioWorld<'_> {
    /// The true observed part now.
    pub fn state(&self) -> tandem_model::Observed {
        match self {
            ScenarioWorld::Domain(w) => w.state(),
            ScenarioWorld::Generative(w) => w.state(),
        }
    }

    fn inner(&self) -> &dyn World {
        match self {
            ScenarioWorld::Domain(w) => w,
            ScenarioWorld::Generative(w) => w,
        }
    }

    fn inner_mut(&mut self) -> &mut dyn World {
        match self {
            ScenarioWorld::Domain(w) => w,
            ScenarioWorld::Generative(w) => w,
        }
    }
}

#[cfg(target_pointer_width = "64")]
impl World for ScenarioWorld<'_> {
    fn discount(&self) -> f64 {
        self.inner().discount()
    }
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError> {
        self.inner_mut().reset(rng)
    }
    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError> {
        self.inner_mut().step(action, rng)
    }
    fn update(
        &self,
        belief: &Belief,
        action: usize,
        outcome: &Outcome,
        out: &mut Belief,
    ) -> Result<f64, BeliefError> {
        self.inner().update(belief, action, outcome, out)
    }
    fn fallback_belief(&self, observed: usize) -> Belief {
        self.inner().fallback_belief(observed)
    }
    fn view(&self) -> Option<DomainView> {
        self.inner().view()
    }
    fn hidden_names(&self, observed: usize) -> Vec<String> {
        self.inner().hidden_names(observed)
    }
    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        self.inner().marginals(belief)
    }
    fn type_posterior(&self, belief: &Belief) -> Option<f64> {
        self.inner().type_posterior(belief)
    }
    fn action_name(&self, action: usize) -> String {
        self.inner().action_name(action)
    }
}

/// The design's names of the events of a step.
pub fn event_names(events: Events) -> Vec<&'static str> {
    events.iter().map(Event::name).collect()
}

/// The belief's marginals over the human's types and intentions, from its probability of
/// every hidden value (type, intention); None with a single type.
fn marginals(
    d: &Domain,
    hidden: impl Iterator<Item = ((usize, Intention), f64)>,
) -> Option<Marginals> {
    if d.num_types() < 2 {
        return None;
    }
    let k = d.objects();
    let mut types = vec![0.0; d.num_types()];
    let mut intentions = vec![0.0; k + 1];
    for ((t, intention), p) in hidden {
        types[t] += p;
        intentions[intention.label(k)] += p;
    }
    Some(Marginals {
        types: types
            .into_iter()
            .enumerate()
            .map(|(t, p)| (d.human_type(t).name.clone(), p))
            .collect(),
        intentions: intentions
            .into_iter()
            .enumerate()
            .map(|(l, p)| (Intention::from_label(l, k).name(), p))
            .collect(),
    })
}

/// One step of the mission from `x`: the human acts, `resolve` applies both actions, the
/// human sees the result. Returns x' and the outcome with x' not yet numbered (`observed`
/// 0), which each world numbers its own way.
fn domain_step(
    d: &Domain,
    human: &mut dyn Human,
    x: Observed,
    action: usize,
    rng: &mut ChaCha8Rng,
) -> (Observed, Outcome) {
    let g = human.intention();
    let a_h = human.act(d, x, rng);
    let (next, events) = d.resolve(x, g, Action::from_index(action), a_h);
    human.observe(d, next, rng);
    let outcome = Outcome {
        observed: 0,
        observation: 0,
        reward: d.reward(events),
        events,
        human_action: Some(a_h),
        done: d.is_terminal(next),
    };
    (next, outcome)
}
