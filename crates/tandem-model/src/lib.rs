//! The arranging-objects domain of Karami, Jeanpierre & Mouaddib (ICTAI 2009).
//!
//! A robot and a human gather objects into a box without a shared plan. The robot sees
//! both agents and every object (the observed part x) but not the human's intention (the
//! hidden part y). [`Domain::resolve`] is the one step function of the design; two views
//! are built on it:
//!
//! - **Enumerated**: [`DomainModel`] enumerates the reachable states ([`StateSpace`]) and
//!   builds the explicit sparse `tandem_pomdp::Momdp`, the joint-action MMDP and the
//!   `.pomdp` export. [`DomainModel::new_within`] first checks an upper bound on the
//!   MOMDP's bytes ([`ScenarioStats`], computed without enumerating) against a limit, and
//!   refuses with [`BuildError::TooLarge`], naming the online planner.
//! - **Generative**: [`Generative`] samples steps from (x, y, a_r), updates a belief over y
//!   exactly from (x, b, a_r, x') and lists the successors of (x, b, a_r), with the same
//!   semantics as the MOMDP and without a state space, for planners on scenarios far too
//!   large to enumerate. The hidden part is small (T (k + 1) values, a [`HiddenDist`] on
//!   the stack) even when x has astronomically many values.
//! - **Planning**: [`DomainPlanner`] is the generative model as online planners see it
//!   (`tandem_pomdp::OnlineModel`): the exact belief-space step, a heuristic value from a
//!   conflict-free relaxation of the mission ([`Relaxation`]) and the greedy robot's action
//!   ([`GreedyRobot`], the hand-written baseline) as its default, so that tandem-solvers'
//!   `belief-tree` and POMCP plan on scenarios that are never enumerated.
//!
//! # Human types
//!
//! The robot's model of the human is `[human_model]` (one Boltzmann model), or several
//! `[[human_types]]` ([`HumanType`]), each with a prior weight and a [`TypeKind`]:
//! `boltzmann` (the four constants of `[human_model]`, which one such type reproduces bit
//! for bit), `closest-first`, `random` and `fickle`, each with the semantics of the
//! simulated agent of that name in `tandem-humans`, which moves through the same
//! functions ([`Domain::nearest_object`], [`Domain::path_move`]). The hidden part is then
//! (type, intention): the type never changes, so every builder counts each type's states
//! and rows as for one model, and a belief learns the type from the human's moves.
//!
//! Decisions (the module `types` has the details):
//! - The deterministic kinds take a `noise`, the probability of a uniformly random move
//!   instead of the rule's ([`DEFAULT_NOISE`] = 0.05 when left out), so that one
//!   unexpected move never gives the true type probability 0; the target stays.
//! - Closest-first's target rule as a model: the intention of a free human is its target,
//!   kept while it lies on the floor and otherwise the nearest floor object (ties: the
//!   lowest index), exactly when the agent retargets; it is deterministic given the
//!   observed path, so with noise the model's uncertainty is only in the move. A fickle
//!   type first switches to another floor object with `switch` (uniformly), then moves:
//!   its move and next target are drawn together ([`Domain::type_joint_into`]).
//! - A `random` type's intention is `none` while free and the held object while holding,
//!   as every type's is (it decides nothing: the robot cannot take a held object).
//! - Priors must be above 0 and are normalised; T types with k objects need
//!   T (k + 1) ≤ [`MAX_HIDDEN`] = 17 hidden values, the size of a generative belief.
//! - With `[[human_types]]`, `[human_model]` stays the parameters of the simulated `model`
//!   human, so that the same human meets a robot with one model and one with types.
//!
//! # Limits
//!
//! A scenario has 1 to [`MAX_OBJECTS`] = 16 objects and sides of 1 to [`MAX_SIDE`] = 255
//! cells. Both come from the packing of [`Observed`] in 64 bits: two cells of 16 bits
//! (255 × 255 = 65,025 cells keep every index below 2^16) and two status bits per object
//! (16 objects fill the remaining 32 bits). Intentions have up to [`MAX_LABELS`] = 17
//! labels; label sets are `u32` masks.
//!
//! # Embedded scenarios
//!
//! `grid-3` ... `grid-12` (an N×N grid, the box at (N/2, N/2), objects at (0, 0),
//! (N-1, 0), (0, N-1), the robot at (N-1, N-1), the human at (N/2, 0)); `paper` is
//! `grid-5`. The family `grid-N-kK` (N from 3 to 255, K from 1 to 16 and at most N² - 3)
//! keeps `grid-N`'s box, starts and constants and places K objects ring by ring from the
//! grid's edge inwards: on each ring the corners first, in `grid-N`'s order (so
//! `grid-N-k3` is `grid-N` under another name), then ever finer midpoints of the ring,
//! skipping the box, the starts and cells already taken. The rule is written out exactly
//! in the [`embedded`] module.
//!
//! ```
//! use rand_chacha::ChaCha8Rng;
//! use rand_chacha::rand_core::SeedableRng;
//! use tandem_model::{Action, Generative, MAX_LABELS, Scenario, Successors};
//!
//! // Twelve objects on a 20×20 grid: up to 5.5 · 10^10 states by the bound, never enumerated.
//! let g = Generative::from_scenario(Scenario::embedded("grid-20-k12").unwrap()).unwrap();
//! let mut rng = ChaCha8Rng::seed_from_u64(1);
//! let (x0, b0) = g.initial();
//! let state = g.sample_initial(&mut rng);
//! let step = g.sample(state, Action::West, &mut rng);
//! // The robot sees x' and updates its belief over the human's intention exactly.
//! let mut b1 = [0.0; MAX_LABELS];
//! let p = g.update(x0, &b0, Action::West, step.next.x, &mut b1);
//! assert!(p > 0.0 && (b1.iter().sum::<f64>() - 1.0).abs() < 1e-12);
//! // Or every outcome at once, for a tree search.
//! let mut next = Successors::new();
//! g.successors(x0, &b0, Action::West, &mut next);
//! assert!(next.iter().any(|s| s.next == step.next.x));
//! ```

mod build;
mod domain;
pub mod embedded;
mod generative;
pub mod greedy;
mod limits;
#[cfg(target_pointer_width = "64")]
mod planning;
mod scenario;
mod size;
mod space;
mod state;
mod types;

pub use build::{ACTIONS, BuildError, DomainModel, ModelStats, action_names};
pub use domain::Domain;
pub use generative::{Generative, SampledStep, State, StateError, Successor, Successors};
pub use greedy::{GreedyRobot, greedy_action};
pub use limits::{HiddenDist, IntentionDist, MAX_HIDDEN, MAX_LABELS, MAX_OBJECTS, MAX_SIDE};
#[cfg(target_pointer_width = "64")]
pub use planning::{DomainPlanner, Relaxation, belief_of};
pub use scenario::{
    Cell, DEFAULT_FICKLE_SWITCH, DEFAULT_NOISE, HumanModelParams, HumanType, Rewards, Scenario,
    ScenarioError, TypeKind,
};
pub use size::{ScenarioStats, momdp_bytes_bound};
pub use space::StateSpace;
pub use state::{Action, Event, Events, Intention, Observed, Status};

/// The crate README's examples, compiled and run as doctests so that a stale one fails.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
