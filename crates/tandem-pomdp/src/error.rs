//! Typed errors of model validation and belief tracking.

use std::fmt;

use crate::Shown;

/// Where in a model a bad value sits, by the names of its states, actions and observations.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Place {
    /// T(s, a, s'); `next` is `None` for the whole row.
    Transition {
        /// The state s.
        state: String,
        /// The action a.
        action: String,
        /// The successor s', if the place is one entry.
        next: Option<String>,
    },
    /// O(a, s', z); `observation` is `None` for the whole row.
    Observation {
        /// The state s' reached.
        next: String,
        /// The action a.
        action: String,
        /// The observation z, if the place is one entry.
        observation: Option<String>,
    },
    /// R(s, a).
    Reward {
        /// The state s.
        state: String,
        /// The action a.
        action: String,
    },
    /// The initial distribution, or one entry of it.
    Initial {
        /// The state, if the place is one entry.
        state: Option<String>,
    },
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Names come from files and callers: shown with their control characters escaped.
        match self {
            Place::Transition {
                state,
                action,
                next: Some(next),
            } => write!(
                f,
                "T(s={}, a={}, s'={})",
                Shown(state),
                Shown(action),
                Shown(next)
            ),
            Place::Transition {
                state,
                action,
                next: None,
            } => write!(
                f,
                "the transition row T(s={}, a={}, ·)",
                Shown(state),
                Shown(action)
            ),
            Place::Observation {
                next,
                action,
                observation: Some(z),
            } => write!(
                f,
                "O(a={}, s'={}, z={})",
                Shown(action),
                Shown(next),
                Shown(z)
            ),
            Place::Observation {
                next,
                action,
                observation: None,
            } => write!(
                f,
                "the observation row O(a={}, s'={}, ·)",
                Shown(action),
                Shown(next)
            ),
            Place::Reward { state, action } => {
                write!(f, "R(s={}, a={})", Shown(state), Shown(action))
            }
            Place::Initial { state: Some(s) } => {
                write!(f, "the initial probability of {}", Shown(s))
            }
            Place::Initial { state: None } => write!(f, "the initial distribution"),
        }
    }
}

/// Why a model was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A set that must not be empty is.
    #[error("the model has no {set}")]
    Empty {
        /// Which set: states, actions, observations or observed parts.
        set: &'static str,
    },
    /// The discount is outside [0, 1].
    #[error("discount {value} is outside [0, 1]")]
    Discount {
        /// The value given.
        value: f64,
    },
    /// A probability is outside [0, 1] or not a number.
    #[error("{place} = {value} is not a probability (outside [0, 1])")]
    Probability {
        /// Where.
        place: Place,
        /// The value given.
        value: f64,
    },
    /// A distribution does not sum to 1 within the format's tolerance (1e-5).
    #[error("{place} sums to {sum}, not 1 (tolerance 1e-5)")]
    RowSum {
        /// Which row.
        place: Place,
        /// Its sum.
        sum: f64,
    },
    /// A value is NaN or infinite.
    #[error("{place} = {value} is not a finite number")]
    NotFinite {
        /// Where.
        place: Place,
        /// The value given.
        value: f64,
    },
    /// Rewards so large that the discounted values could overflow.
    #[error(
        "rewards as large as {reward:e} with discount {discount} give values {}, too large to \
         compute with (scale the rewards down)",
        if bound.is_finite() { format!("up to {bound:e}") } else { "beyond the range of floating point".to_string() }
    )]
    ValuesTooLarge {
        /// The largest |R(s, a)|.
        reward: f64,
        /// The discount.
        discount: f64,
        /// The bound on the values, max |R| / (1 - γ).
        bound: f64,
    },
    /// A model given as a joint-action MDP ([`crate::JointMdp`]) is not of that shape.
    #[error("not a joint-action MDP: {reason}")]
    NotJoint {
        /// What does not fit.
        reason: String,
    },
    /// The arrays handed to [`crate::Momdp::from_parts`] do not fit together (a programming
    /// error of the caller, not of a user's file).
    #[error("inconsistent model arrays: {what}")]
    Shape {
        /// What does not fit.
        what: &'static str,
    },
}

/// Why a belief could not be updated or used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BeliefError {
    /// The observed outcome has probability 0 under the belief and action.
    #[error(
        "the outcome (x'={observed}, z={observation}) has probability 0 after action {action} \
         from this belief"
    )]
    ImpossibleObservation {
        /// The action taken.
        action: usize,
        /// The observed part reached.
        observed: usize,
        /// The observation received.
        observation: usize,
    },
    /// The belief does not fit the model (wrong x or wrong length).
    #[error("belief over {len} values does not fit observed part {observed} of this model")]
    Mismatch {
        /// The belief's observed part.
        observed: usize,
        /// The belief's length.
        len: usize,
    },
    /// An index is out of range.
    #[error("{what} {index} is out of range (the model has {count})")]
    OutOfRange {
        /// Which kind of index.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many there are.
        count: usize,
    },
    /// The probabilities given are not a distribution.
    #[error("belief probabilities must be finite, non-negative and sum to 1 (sum {sum})")]
    NotADistribution {
        /// Their sum.
        sum: f64,
    },
}
