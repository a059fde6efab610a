//! The generic core of tandem: sparse mixed-observability POMDPs, beliefs, policies, and
//! the file formats other POMDP tools use: Cassandra's `.pomdp` ([`mod@format`]), SARSOP's
//! factored `.pomdpx` ([`format::pomdpx`], read and written, fully observed state variables
//! becoming the observed part x) and SARSOP's `.policy` alpha vectors
//! ([`format::sarsop_policy`], read and written, checked against the model).
//!
//! Online planners see a model through [`OnlineModel`] ([`mod@online`]): its belief-space
//! step, heuristic leaf values and default actions, and a particle step, so that they run on
//! models too large to enumerate as well as on a [`Momdp`].
//!
//! A [`Momdp`] has states (x, y) where x is seen and y is hidden; a plain POMDP is the case
//! with a single x. Solvers work on it through its sparse rows ([`Momdp::successors`],
//! [`Momdp::observations_after`], [`Momdp::reward`]); agents track a [`Belief`] over the
//! hidden part of the current x with [`Momdp::update`]; a [`Policy`] maps beliefs to actions.
//!
//! ```
//! use tandem_pomdp::{Belief, parse_pomdp};
//! let tiger = parse_pomdp(
//!     "discount: 0.95 values: reward states: left right actions: listen open-left open-right
//!      observations: hear-left hear-right
//!      T: listen identity  T: open-left uniform  T: open-right uniform
//!      O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
//!      R: listen : * : * : * -1
//!      R: open-left : left : * : * -100  R: open-left : right : * : * 10
//!      R: open-right : left : * : * 10  R: open-right : right : * : * -100",
//! )
//! .unwrap();
//! let b0 = tiger.initial_belief().unwrap();
//! let (b1, p) = tiger.update(&b0, 0, 0, 0).unwrap();
//! assert!((p - 0.5).abs() < 1e-12);
//! assert!((b1.probs()[0] - 0.85).abs() < 1e-12);
//! ```

mod belief;
mod builder;
mod bytes;
mod error;
pub mod format;
mod generative;
pub mod hash;
mod joint;
mod model;
mod nearest;
pub mod online;
mod policy;

pub use belief::{Belief, Branch};
pub use builder::PomdpBuilder;
pub use bytes::{Bytes, parse_bytes};
pub use error::{BeliefError, ModelError, Place};
pub use format::pomdpx::{PomdpxError, parse_pomdpx, to_pomdpx_string, write_pomdpx};
pub use format::sarsop_policy::{read_sarsop_policy, write_sarsop_policy};
pub use format::{ParseError, parse_pomdp, to_pomdp_string, write_pomdp};
pub use generative::{Step, sample_weighted, uniform_index, unit_f64};
pub use joint::JointMdp;
pub use model::{MAX_VALUE, Momdp, MomdpParts, Names, ROW_TOLERANCE, SparseRows};
pub use nearest::nearest;
pub use online::{OnlineModel, OutcomePart, Outcomes, Particle, ParticleStep, SparseBelief};
pub use policy::{
    AlphaVectorPolicy, AlphaVectors, Policy, TIE_TOLERANCE, first_best, value_at_initial,
};
