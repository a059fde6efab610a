//! Worlds: what the robot acts in. The domain world holds the true state and a human agent
//! and steps with the domain's own step function; the model world samples any `Momdp`
//! (a `.pomdp` file, say) through its generative step.

use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tandem_humans::{Human, HumanKind};
use tandem_model::{Action, DomainModel, Event, Events, Intention, Observed, Status};
use tandem_pomdp::{Belief, Momdp};

use crate::SimError;

/// The start of an episode: the observed part the robot sees and its belief.
#[derive(Clone, Debug)]
pub struct Start {
    /// The MOMDP index of x0.
    pub observed: usize,
    /// The robot's initial belief over x0's hidden values.
    pub belief: Belief,
}

/// What one step produced.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    /// The MOMDP index of the x' the robot sees.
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
    /// The model the robot plans with and tracks its belief in.
    fn model(&self) -> &Momdp;

    /// Starts an episode.
    fn reset(&mut self, rng: &mut ChaCha8Rng) -> Result<Start, SimError>;

    /// Applies the robot's action.
    fn step(&mut self, action: usize, rng: &mut ChaCha8Rng) -> Result<Outcome, SimError>;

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
    fn action_name(&self, action: usize) -> String {
        self.model().actions().name(action)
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
    domain: &'a DomainModel,
    momdp: &'a Momdp,
    human: Box<dyn Human>,
    x: Observed,
    true_type: Option<usize>,
}

impl<'a> DomainWorld<'a> {
    /// A world over a built domain and its MOMDP (`domain.momdp()`), with this human.
    pub fn new(domain: &'a DomainModel, momdp: &'a Momdp, human: Box<dyn Human>) -> Self {
        DomainWorld {
            x: domain.domain().initial(),
            domain,
            momdp,
            human,
            true_type: None,
        }
    }

    /// A world with a human of this kind, which knows the human's type among the model's
    /// types ([`HumanKind::true_type`]) when there are several, for the `type_posterior`
    /// metric.
    pub fn of_kind(domain: &'a DomainModel, momdp: &'a Momdp, kind: HumanKind) -> Self {
        let d = domain.domain();
        let world = DomainWorld::new(domain, momdp, kind.build());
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
    fn model(&self) -> &Momdp {
        self.momdp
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
        let g = self.human.intention();
        let a_h = self.human.act(d, self.x, rng);
        let (next, events) = d.resolve(self.x, g, Action::from_index(action), a_h);
        self.human.observe(d, next, rng);
        self.x = next;
        let observed = self
            .domain
            .space()
            .index_of(next)
            .ok_or(SimError::OutsideModel)?;
        Ok(Outcome {
            observed,
            observation: 0,
            reward: d.reward(events),
            events,
            human_action: Some(a_h),
            done: d.is_terminal(next),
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
        let d = self.domain.domain();
        let k = d.objects();
        let cell = |c: u16| {
            let (x, y) = d.cell_xy(c);
            [x, y]
        };
        Some(DomainView {
            robot: cell(self.x.robot()),
            human: cell(self.x.human()),
            robot_load: self.x.robot_load(k),
            human_load: self.x.human_load(k),
            objects: (0..k).map(|i| self.x.status(i)).collect(),
            human_intention: self.human.intention().name(),
        })
    }

    fn hidden_names(&self, observed: usize) -> Vec<String> {
        self.domain
            .space()
            .hidden(observed)
            .map(|(t, g)| self.domain.hidden_name(t, g))
            .collect()
    }

    fn marginals(&self, belief: &Belief) -> Option<Marginals> {
        let d = self.domain.domain();
        if d.num_types() < 2 {
            return None;
        }
        let k = d.objects();
        let mut types = vec![0.0; d.num_types()];
        let mut intentions = vec![0.0; k + 1];
        for ((t, g), &p) in self
            .domain
            .space()
            .hidden(belief.observed())
            .zip(belief.probs())
        {
            types[t] += p;
            intentions[g.label(k)] += p;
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
    model: &'a Momdp,
    state: usize,
    initial: Vec<(f64, Belief)>,
}

impl<'a> ModelWorld<'a> {
    /// A world that samples `model`.
    pub fn new(model: &'a Momdp) -> Self {
        ModelWorld {
            model,
            state: 0,
            initial: model.initial_beliefs(),
        }
    }
}

impl World for ModelWorld<'_> {
    fn model(&self) -> &Momdp {
        self.model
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

/// The design's names of the events of a step.
pub fn event_names(events: Events) -> Vec<&'static str> {
    events.iter().map(Event::name).collect()
}
