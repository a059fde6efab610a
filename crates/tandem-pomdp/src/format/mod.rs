//! File formats: Cassandra's `.pomdp` (parser and writer, below), SARSOP's `.pomdpx`
//! ([`pomdpx`]) and SARSOP's `.policy` alpha vectors ([`sarsop_policy`]).
//!
//! The format is read as pomdp-solve's grammar defines it, with the details real files rely
//! on: rows need only sum to 1 within 1e-5 (they are renormalised), a value given twice keeps
//! the last, anything unspecified is 0, `*` is a wildcard anywhere, numbers like `1.` and
//! `1e-3` are legal, the start belief defaults to uniform, and `values: cost` negates the
//! rewards. Two liberties: `values:` may be omitted (rewards are then assumed), and files
//! without `observations:` (MDP files) are refused with a message that says so.

mod lexer;
mod parser;
pub mod pomdpx;
mod position;
pub mod sarsop_policy;
mod writer;
mod xml;

pub use parser::{
    ParseError, ParseOptions, SyntaxErrorKind, parse_pomdp, parse_pomdp_bytes, parse_pomdp_with,
};
pub use writer::{WriteError, is_valid_name, to_pomdp_string, write_pomdp};
