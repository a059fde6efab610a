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
//!   large to enumerate. The hidden part is small (k + 1 values, an [`IntentionDist`] on
//!   the stack) even when x has astronomically many values.
//! - **Planning**: [`DomainPlanner`] is the generative model as online planners see it
//!   (`tandem_pomdp::OnlineModel`): the exact belief-space step, a heuristic value from a
//!   conflict-free relaxation of the mission ([`Relaxation`]) and the greedy robot's action
//!   ([`GreedyRobot`], the hand-written baseline) as its default, so that tandem-solvers'
//!   `online` and POMCP plan on scenarios that are never enumerated.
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
#[cfg(target_pointer_width = "64")]
mod planning;
mod scenario;
mod size;
mod space;
mod state;

pub use build::{ACTIONS, BuildError, DomainModel, ModelStats, action_names};
pub use domain::{Domain, IntentionDist, MAX_LABELS};
pub use generative::{Generative, State, StateError, Step, Successor, Successors};
pub use greedy::{GreedyRobot, greedy_action};
#[cfg(target_pointer_width = "64")]
pub use planning::{DomainPlanner, Relaxation, belief_of};
pub use scenario::{
    Cell, HumanModelParams, MAX_OBJECTS, MAX_SIDE, Rewards, Scenario, ScenarioError,
};
pub use size::{ScenarioStats, momdp_bytes_bound};
pub use space::StateSpace;
pub use state::{Action, Event, Events, Intention, Observed, Status};
