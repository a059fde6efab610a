//! The solvers of tandem for any model given as a [`tandem_pomdp::Momdp`] (a `.pomdp` file
//! or a domain), and policy files: the paper's MDP value iteration, QMDP, MMDP and
//! Freudenthal belief-grid MDP; the fast informed and blind bounds ([`solve_fib`],
//! [`solve_blind`]) and the [`Sawtooth`] bound; PBVI and Perseus ([`solve_pbvi`],
//! [`solve_perseus`]); a heuristic search with both bounds in the style of HSVI2 / SARSOP
//! ([`solve_sarsop`]); exact value iteration with incremental pruning ([`solve_exact`], on
//! the small simplex method of [`lp`]); and the online planner POMCP ([`PomcpPolicy`]).
//! Alpha vectors and sawtooth points are kept per observed part x over x's hidden values, so
//! mixed observability shrinks every belief to the hidden part.
//!
//! Every solver implements [`Solver`]: one iteration per [`Solver::step`]. The shared loop
//! [`run`] owns termination ([`Termination`]: residual target, iteration cap, time limit,
//! interrupt flag), tells an observer about every iteration ([`Progress`]) and returns the
//! policy with a [`Report`]. Not converging is a [`TerminationReason`], never an error;
//! errors ([`SolverError`]) are refusals before solving, such as an undiscounted model.
//! Libraries never print and never touch the file system.
//!
//! ```
//! use tandem_pomdp::{Policy, parse_pomdp};
//! use tandem_solvers::{Sweep, Termination, TerminationReason, solve_qmdp};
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
//! let solved = solve_qmdp(&tiger, Sweep::GaussSeidel, &Termination::new(1e-9).unwrap(), |_| {})
//!     .unwrap();
//! assert_eq!(solved.report.termination, TerminationReason::Converged);
//! assert!((solved.report.value_b0 - 189.0).abs() < 1e-6);
//! let b0 = tiger.initial_belief().unwrap();
//! assert_eq!(solved.policy.vectors.action(&b0), Some(0)); // listen
//! ```

mod belief_mdp;
mod bounds;
mod branches;
mod dynamics;
mod error;
mod exact;
mod executor;
mod grid;
pub mod lp;
mod mmdp;
mod point_based;
pub mod policy_file;
mod pomcp;
mod qmdp;
mod sawtooth;
mod search;
mod sweep;
mod value_iteration;
mod vectors;

pub use belief_mdp::{
    BeliefGridPolicy, BeliefGridValues, BeliefMdp, BeliefMdpConfig, DEFAULT_MAX_BYTES,
    DEFAULT_MAX_VERTICES, solve_belief_mdp,
};
pub use bounds::{BlindPolicy, FastInformedBound, solve_blind, solve_fib};
pub use error::SolverError;
pub use exact::{
    EXACT_DEFAULT_MEMORY, EXACT_MAX_ACTIONS, EXACT_MAX_HIDDEN, EXACT_MAX_OUTCOMES,
    EXACT_MAX_STATES, ExactConfig, IncrementalPruning, solve_exact,
};
pub use executor::{
    Progress, Report, Solution, Solved, Solver, SolverParameters, Termination, TerminationReason,
    run, run_since,
};
pub use grid::{FreudenthalGrid, grid_vertices, simplex_vertices};
pub use mmdp::{JointActionPolicy, Mmdp, solve_mmdp};
pub use point_based::{
    Expansion, Pbvi, PbviConfig, Perseus, PerseusConfig, solve_pbvi, solve_perseus,
};
pub use policy_file::{LoadedPolicy, PolicyFile, PolicyFileError, PolicyPayload};
pub use pomcp::{
    POMCP_MAX_DEPTH, POMCP_MAX_PARTICLES, Plan, PomcpConfig, PomcpPolicy, PomcpSolver, solve_pomcp,
};
pub use qmdp::{Qmdp, qmdp_policy, solve_qmdp};
pub use sawtooth::Sawtooth;
pub use search::{GapMeasure, Sarsop, SarsopConfig, SearchStats, solve_sarsop};
pub use sweep::Sweep;
pub use value_iteration::{MdpPolicy, ValueIteration, solve_mdp};
