//! The integration tests of this crate, one module per feature, linked as one binary.

mod flat;
mod generative_world;
mod sim;
mod types;
