//! The integration tests of this crate, one module per feature, linked as one binary.

mod dynamics;
mod family;
mod generative;
mod model;
mod packing;
mod properties;
mod scenario;
mod size;
mod types;
