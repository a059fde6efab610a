//! The solvers of tandem: MDP value iteration, QMDP, MMDP and the Freudenthal belief-grid
//! MDP, for any model given as a [`tandem_pomdp::Momdp`] (a `.pomdp` file or a domain), and
//! policy files.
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
mod branches;
mod error;
mod executor;
mod grid;
mod mmdp;
pub mod policy_file;
mod qmdp;
mod sweep;
mod value_iteration;

pub use belief_mdp::{
    BeliefGridPolicy, BeliefGridValues, BeliefMdp, BeliefMdpConfig, DEFAULT_MAX_BYTES,
    DEFAULT_MAX_VERTICES, solve_belief_mdp,
};
pub use error::SolverError;
pub use executor::{
    Progress, Report, Solution, Solved, Solver, SolverParameters, Termination, TerminationReason,
    run, run_since,
};
pub use grid::{FreudenthalGrid, grid_vertices, simplex_vertices};
pub use mmdp::{JointActionPolicy, Mmdp, solve_mmdp};
pub use policy_file::{LoadedPolicy, PolicyFile, PolicyFileError, PolicyPayload};
pub use qmdp::{Qmdp, qmdp_policy, solve_qmdp};
pub use sweep::Sweep;
pub use value_iteration::{MdpPolicy, ValueIteration, solve_mdp};
