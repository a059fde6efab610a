//! The integration tests of this crate, one module per feature, linked as one binary.

mod belief;
mod format;
mod pomdpx;
mod properties;
mod sarsop_loader;
mod sarsop_policy;
