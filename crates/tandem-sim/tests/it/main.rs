//! The integration tests of this crate, one module per feature, linked as one binary.

mod sim;
mod types;
