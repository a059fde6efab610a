//! Human-behaviour agents for the arranging-objects domain, the recorded episodes of
//! humans ([`record`]) and the fitting of human types to them ([`fit`]).
//!
//! Every agent works with any valid scenario: up to 16 objects (`tandem_model::MAX_OBJECTS`)
//! and grids up to 255 cells a side, and none allocates while it acts.
//!
//! A [`Human`] is reset for an episode, sees the true observed part x, chooses its action,
//! sees the x' that the step produced, and tells its intention at any time. Every random
//! choice comes from the RNG the caller passes in, so an episode is reproducible from its
//! seed.

mod driven;
pub mod fit;
pub mod record;

use std::fmt;
use std::str::FromStr;

use rand::Rng;
use tandem_model::{Action, Domain, Intention, Observed, Status, TypeKind};
use tandem_pomdp::{sample_weighted, uniform_index, unit_f64};

pub use driven::{DrivenHuman, HumanInput};
pub use tandem_pomdp::nearest;

/// A simulated human.
pub trait Human: Send {
    /// Starts an episode from the initial x.
    fn reset(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng);

    /// The human's intention now, at the start of the step (what `TookIntended` is judged
    /// against).
    fn intention(&self) -> Intention;

    /// The action for this step, seeing the true x.
    fn act(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) -> Action;

    /// Sees the x' the step produced (and may revise its intention).
    fn observe(&mut self, domain: &Domain, next: Observed, rng: &mut dyn Rng);
}

/// The kinds of human, by their command-line names.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum HumanKind {
    /// Uniform over the five actions.
    Random,
    /// Nearest floor object, then the box.
    ClosestFirst,
    /// The robot's own model of the human.
    Model,
    /// Closest-first that switches target with probability `switch` per step.
    Fickle {
        /// The probability per step of switching to another floor object.
        switch: f64,
    },
}

/// The switch probability of `fickle` when none is given (the `fickle` human type's too).
pub const DEFAULT_FICKLE_SWITCH: f64 = tandem_model::DEFAULT_FICKLE_SWITCH;

impl HumanKind {
    /// The four kinds, with `fickle` at its default switch probability.
    pub const ALL: [HumanKind; 4] = [
        HumanKind::Random,
        HumanKind::ClosestFirst,
        HumanKind::Model,
        HumanKind::Fickle {
            switch: DEFAULT_FICKLE_SWITCH,
        },
    ];

    /// The names accepted by [`HumanKind::from_str`].
    pub const NAMES: [&'static str; 4] = ["random", "closest-first", "model", "fickle"];

    /// The command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            HumanKind::Random => "random",
            HumanKind::ClosestFirst => "closest-first",
            HumanKind::Model => "model",
            HumanKind::Fickle { .. } => "fickle",
        }
    }

    /// The robot's type (an index into the domain's human types) that models this human:
    /// the first type of the same kind whose constants are this human's (for `model`, the
    /// domain's `[human_model]`; for `fickle`, its switch probability), else the first of
    /// the same kind; `None` when no type has this kind.
    pub fn true_type(&self, domain: &Domain) -> Option<usize> {
        let types: Vec<&TypeKind> = (0..domain.num_types())
            .map(|t| &domain.human_type(t).kind)
            .collect();
        let same_kind = |k: &TypeKind| {
            matches!(
                (self, k),
                (HumanKind::Random, TypeKind::Random)
                    | (HumanKind::ClosestFirst, TypeKind::ClosestFirst { .. })
                    | (HumanKind::Model, TypeKind::Boltzmann(_))
                    | (HumanKind::Fickle { .. }, TypeKind::Fickle { .. })
            )
        };
        let exact = |k: &TypeKind| match (self, k) {
            (HumanKind::Model, TypeKind::Boltzmann(m)) => *m == domain.scenario().human_model,
            (HumanKind::Fickle { switch }, TypeKind::Fickle { switch: s, .. }) => s == switch,
            _ => same_kind(k),
        };
        types
            .iter()
            .position(|k| exact(k))
            .or_else(|| types.iter().position(|k| same_kind(k)))
    }

    /// A fresh agent of this kind.
    pub fn build(&self) -> Box<dyn Human> {
        match *self {
            HumanKind::Random => Box::new(RandomHuman),
            HumanKind::ClosestFirst => Box::new(ClosestFirst::new(0.0)),
            HumanKind::Model => Box::new(ModelHuman::default()),
            HumanKind::Fickle { switch } => Box::new(ClosestFirst::new(switch)),
        }
    }
}

impl fmt::Display for HumanKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HumanKind::Fickle { switch } if *switch != DEFAULT_FICKLE_SWITCH => {
                write!(f, "fickle:{switch}")
            }
            k => f.write_str(k.name()),
        }
    }
}

/// An unknown human name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("unknown human `{name}`{}; the humans are random, closest-first, model and fickle (or fickle:P)",
    suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
pub struct UnknownHuman {
    /// The name given.
    pub name: String,
    /// The nearest known name, if one is close.
    pub suggestion: Option<String>,
}

/// Why a human's name was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HumanNameError {
    /// No human has this name.
    #[error(transparent)]
    Unknown(#[from] UnknownHuman),
    /// `fickle:P` with a P that is not a probability.
    #[error(
        "`{given}`: the switch probability P of fickle:P must be a number in [0, 1], not `{p}`"
    )]
    SwitchProbability {
        /// The whole name given.
        given: String,
        /// The P given.
        p: String,
    },
}

impl FromStr for HumanKind {
    type Err = HumanNameError;

    /// `random`, `closest-first`, `model`, `fickle` or `fickle:P` with P in [0, 1].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "random" => return Ok(HumanKind::Random),
            "closest-first" => return Ok(HumanKind::ClosestFirst),
            "model" => return Ok(HumanKind::Model),
            "fickle" => {
                return Ok(HumanKind::Fickle {
                    switch: DEFAULT_FICKLE_SWITCH,
                });
            }
            _ => {}
        }
        if let Some(p) = s.strip_prefix("fickle:") {
            return match p.parse::<f64>() {
                Ok(switch) if (0.0..=1.0).contains(&switch) => Ok(HumanKind::Fickle { switch }),
                _ => Err(HumanNameError::SwitchProbability {
                    given: s.to_string(),
                    p: p.to_string(),
                }),
            };
        }
        Err(UnknownHuman {
            name: s.to_string(),
            suggestion: nearest(s, &HumanKind::NAMES).map(str::to_string),
        }
        .into())
    }
}

/// Uniform over the five actions, with no intention.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomHuman;

impl Human for RandomHuman {
    fn reset(&mut self, _: &Domain, _: Observed, _: &mut dyn Rng) {}

    fn intention(&self) -> Intention {
        Intention::None
    }

    fn act(&mut self, _: &Domain, _: Observed, rng: &mut dyn Rng) -> Action {
        Action::from_index(uniform_index(rng, 5))
    }

    fn observe(&mut self, _: &Domain, _: Observed, _: &mut dyn Rng) {}
}

/// Closest-first: heads for its target object along a shortest path (over non-wall cells,
/// agents ignored), then for the box.
///
/// The target is the nearest floor object (ties: lowest object index,
/// [`Domain::nearest_object`]), chosen when the human is free and has no target, and
/// chosen again when its target leaves the floor (the robot took it). Of the moves that
/// shorten the path, the first in action order is taken ([`Domain::path_move`]). The
/// `closest-first` and `fickle` human types of `tandem-model` are this rule as a model,
/// through the same two functions.
/// With `switch > 0` (the `fickle` human), each step with the human free it switches, with
/// that probability, to another floor object chosen uniformly.
#[derive(Clone, Debug)]
pub struct ClosestFirst {
    switch: f64,
    target: Option<usize>,
    holding: Option<usize>,
}

impl ClosestFirst {
    /// A closest-first human; `switch` > 0 makes it fickle.
    pub fn new(switch: f64) -> Self {
        ClosestFirst {
            switch,
            target: None,
            holding: None,
        }
    }

    fn retarget(&mut self, domain: &Domain, x: Observed) {
        let k = domain.objects();
        self.holding = x.human_load(k);
        if self.holding.is_some() {
            self.target = None;
        } else if self.target.is_none_or(|t| x.status(t) != Status::Floor) {
            self.target = domain.nearest_object(x);
        }
    }
}

impl Human for ClosestFirst {
    fn reset(&mut self, domain: &Domain, x: Observed, _: &mut dyn Rng) {
        self.target = None;
        self.retarget(domain, x);
    }

    fn intention(&self) -> Intention {
        match self.holding.or(self.target) {
            Some(i) => Intention::Object(i as u8),
            None => Intention::None,
        }
    }

    fn act(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) -> Action {
        self.retarget(domain, x);
        if self.switch > 0.0 && self.holding.is_none() {
            // The other floor objects as a bit set (up to 16 objects): the j-th set bit is
            // the j-th in index order, as a list would have it, without allocating.
            let mut others = x.floor_mask(domain.objects());
            if let Some(t) = self.target {
                others &= !(1 << t);
            }
            if others != 0 && unit_f64(rng) < self.switch {
                let j = uniform_index(rng, others.count_ones() as usize);
                for _ in 0..j {
                    others &= others - 1;
                }
                self.target = Some(others.trailing_zeros() as usize);
            }
        }
        let goal = match (self.holding, self.target) {
            (Some(_), _) => domain.objects(),
            (None, Some(t)) => t,
            (None, None) => return Action::Wait,
        };
        domain.path_move(goal, x.human())
    }

    fn observe(&mut self, domain: &Domain, next: Observed, _: &mut dyn Rng) {
        self.retarget(domain, next);
    }
}

/// The robot's own model of the human: the intention drawn at the start from the redraw,
/// actions drawn from the Boltzmann model, the intention updated by the model's rules.
#[derive(Clone, Debug)]
pub struct ModelHuman {
    intention: Intention,
}

impl Default for ModelHuman {
    fn default() -> Self {
        ModelHuman {
            intention: Intention::None,
        }
    }
}

fn sample_intention(
    domain: &Domain,
    dist: &tandem_model::IntentionDist,
    rng: &mut dyn Rng,
) -> Intention {
    let k = domain.objects();
    let label = sample_weighted(rng, &dist[..=k], 1.0);
    Intention::from_label(label, k)
}

impl Human for ModelHuman {
    fn reset(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) {
        self.intention = sample_intention(domain, &domain.redraw(x), rng);
    }

    fn intention(&self) -> Intention {
        self.intention
    }

    fn act(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) -> Action {
        let p = domain.human_action_probs(x, self.intention);
        Action::from_index(sample_weighted(rng, &p, 1.0))
    }

    fn observe(&mut self, domain: &Domain, next: Observed, rng: &mut dyn Rng) {
        let dist = domain.next_intention(self.intention, next);
        self.intention = sample_intention(domain, &dist, rng);
    }
}
