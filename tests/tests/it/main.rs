//! The integration tests of this crate, one module per feature, linked as one binary.

mod bounds_shared;
mod domain_point_based;
mod domain_solvers;
mod figures;
mod fuzz_seeds;
mod pomcp_tiger;
mod shared_files;
mod solvers_shared;
mod types;
mod values_table;
