//! The shared tier every solver builds on: the run loop and its report ([`run`]), the budget
//! ([`budget`]), the one sweep kernel ([`sweep`]), the one enumeration of outcome branches
//! ([`branches`]), sparse beliefs ([`sparse`]), memory accounting ([`memory`]) and the small
//! dense simplex method ([`simplex`]: exact value iteration's pruning programs and the
//! search's interpolation of its upper bound). It knows no concrete solver.

pub(crate) mod branches;
pub(crate) mod budget;
pub(crate) mod memory;
pub(crate) mod run;
pub(crate) mod simplex;
pub(crate) mod sparse;
pub(crate) mod sweep;
