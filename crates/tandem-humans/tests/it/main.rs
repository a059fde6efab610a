//! The integration tests of this crate, one module per feature, linked as one binary.

mod fitting;
mod forms;
mod humans;
mod large;
mod records;
