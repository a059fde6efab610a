//! The integration tests of this crate, one module per feature, linked as one binary.

mod belief_mdp;
mod bounds;
mod common;
mod corner_trials;
mod exact;
mod framework;
mod mmdp;
mod online;
mod point_based;
mod policy_files;
mod pomcp;
mod properties;
mod qmdp;
mod search;
mod search_exact;
mod start_bounds;
mod upper_bounds;
mod value_iteration;
