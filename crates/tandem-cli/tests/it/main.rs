//! The integration tests of this crate, one module per feature, linked as one binary.

mod bad_inputs;
mod cli;
mod common;
mod interrupt;
mod online;
mod solvers;
