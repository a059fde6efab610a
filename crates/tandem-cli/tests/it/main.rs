//! The integration tests of this crate, one module per feature, linked as one binary.

mod bad_inputs;
mod cli;
mod common;
mod formats;
mod frontends;
mod interrupt;
mod numeric_flags;
mod online;
mod outputs;
mod solvers;
mod types;
