//! The solvers of tandem for any model given as a [`tandem_pomdp::Momdp`] (a `.pomdp` file
//! or a domain), and policy files: the paper's MDP value iteration, QMDP, MMDP and
//! Freudenthal belief-grid MDP; the fast informed and blind bounds and the sawtooth bound;
//! PBVI and Perseus; a SARSOP-style heuristic search with both bounds; exact value
//! iteration with incremental pruning; and the online planners `belief-tree` and POMCP. Alpha vectors and
//! sawtooth points are kept per observed part x over x's hidden values, so mixed
//! observability shrinks every belief to the hidden part.
//!
//! **One entry point.** A [`SolverSpec`] names a solver with its settings and target
//! (`"qmdp".parse()` gives the defaults; [`SolverKind::NAMES`] lists them all), and
//! [`solve`] runs it on a [`Problem`] within a [`Budget`] (deadline, interrupt flag, memory
//! limit), calling an observer after every iteration ([`Progress`]). It returns the policy
//! ([`SolvedPolicy`], a [`tandem_pomdp::Policy`]) with a [`Report`] of what was measured:
//! a residual for value iteration, bounds and their gap for bounded solvers, `belief-tree` for
//! POMCP. Not converging is a [`TerminationReason`], never an error; errors
//! ([`SolverError`]) are refusals before solving, such as an undiscounted model.
//!
//! **Tiers**, each depending only on those before it: `core` (the run loop, the budget, the
//! report, the sweep kernel, outcome branches, memory accounting), `mdp` (value iteration,
//! QMDP, MMDP), `grid` (the Freudenthal grid and the belief-MDP), `bounds` (FIB, blind,
//! sawtooth, alpha-vector sets, the starting bounds), `point_based` (PBVI, Perseus), `search`
//! (the SARSOP-style search), `exact` (incremental pruning on its private simplex), `online`
//! (`belief-tree`, a belief-tree search with exact branching, and POMCP, both on any
//! [`tandem_pomdp::OnlineModel`]: [`solve_online`] runs them on models that were never
//! enumerated); then the catalog and [`policy_file`]. Every solver type is public too, for
//! callers who drive [`run`] themselves.
//!
//! Libraries never print and never touch the file system.
//!
//! ```
//! use tandem_pomdp::{Policy, parse_pomdp};
//! use tandem_solvers::{Budget, Problem, SolverSpec, TerminationReason, solve};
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
//! let spec: SolverSpec = "qmdp".parse().unwrap();
//! let problem = Problem::new(tiger);
//! let solved = solve(&spec, &problem, &Budget::unlimited(), |_| {}).unwrap();
//! assert_eq!(solved.report.termination, TerminationReason::Converged);
//! assert!((solved.report.value_b0 - 189.0).abs() < 1e-4);
//! let b0 = problem.model.initial_belief().unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! # use rand_chacha::rand_core::SeedableRng;
//! assert_eq!(solved.policy.action(&b0, &mut rng), 0); // listen
//! ```

mod bounds;
mod catalog;
mod core;
mod error;
mod exact;
mod grid;
mod mdp;
mod online;
mod point_based;
pub mod policy_file;
mod search;
mod settings;

/// The crate's README, whose example runs as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// The user guide's page on adding a solver, whose example runs as a doctest.
#[doc = include_str!("../../../docs/adding-a-solver.md")]
#[cfg(doctest)]
pub struct AddingASolverDoctests;

pub use bounds::blind::BlindBound;
pub use bounds::fib::FastInformedBound;
pub use bounds::sawtooth::Sawtooth;
pub use bounds::start::StartSweeps;
pub use catalog::{
    ONLINE_DEFAULT_SIMULATIONS, OnlineSettings, PomcpSettings, Problem, Solved, SolvedPolicy,
    SolverKind, SolverSpec, UnknownSolver, solve, solve_online,
};
pub use core::budget::{Budget, Stop};
pub use core::run::{
    Convergence, Progress, Report, RunOutput, Solution, Solver, Step, Target, TerminationReason,
    relative_gap, run,
};
pub use core::sweep::Sweep;
pub use error::SolverError;
pub use exact::{
    EXACT_DEFAULT_MEMORY, EXACT_MAX_ACTIONS, EXACT_MAX_HIDDEN, EXACT_MAX_OUTCOMES,
    EXACT_MAX_STATES, ExactConfig, IncrementalPruning,
};
pub use grid::belief_mdp::{BeliefGridPolicy, BeliefGridValues, BeliefMdp, BeliefMdpConfig};
pub use grid::freudenthal::{FreudenthalGrid, grid_vertices, simplex_vertices};
pub use mdp::mmdp::{JointActionPolicy, Mmdp};
pub use mdp::qmdp::{Qmdp, qmdp_policy};
pub use mdp::value_iteration::{MdpPolicy, ValueIteration};
pub use online::belief_tree::{
    DecisionBudget, ONLINE_DEFAULT_EXPLORATION, ONLINE_DEFAULT_TREE_BYTES, ONLINE_MAX_DEPTH,
    OnlineConfig, OnlinePlan, OnlinePolicy,
};
pub use online::explicit::ExplicitModel;
pub use online::pomcp::{
    EXPLORATION_SHARE, POMCP_MAX_DEPTH, POMCP_MAX_PARTICLES, Plan, PomcpConfig, PomcpPolicy,
    Rollout,
};
pub use point_based::pbvi::{Expansion, Pbvi, PbviConfig};
pub use point_based::perseus::{Perseus, PerseusConfig};
pub use search::{SarsopStyleSearch, SearchConfig, SearchStats, UnknownUpperBound, UpperBound};
pub use settings::{
    Setting, Settings, SettingsError, Spelling, parse_decision_memory, parse_rollout, parse_sweep,
    parse_target_gap, parse_upper,
};
