//! The studio's integration tests, one module per feature, linked as one binary: the API on
//! an in-process server bound to 127.0.0.1:0, the study file's errors, the fit loop, and a
//! real browser.

mod api;
mod browser;
mod common;
mod fit_loop;
mod study_errors;
