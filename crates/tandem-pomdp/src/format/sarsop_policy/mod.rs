//! SARSOP's `.policy` files, in both of SARSOP's formats, read into and written from
//! [`AlphaVectors`] and checked against the model they are used with.
//!
//! # The XML format (what `pomdpsol` writes)
//!
//! Alpha vectors, each with an action and the value of the observed state variable
//! (`obsValue`) it belongs to:
//!
//! ```text
//! <?xml version="1.0" encoding="ISO-8859-1"?>
//! <Policy version="0.1" type="value" model="tiger">
//! <AlphaVector vectorLength="2" numObsValue="1" numVectors="2">
//! <Vector action="0" obsValue="0">-81.6 3.5 </Vector>
//! <SparseVector action="1" obsValue="0"><Entry>1 -12.5</Entry></SparseVector>
//! </AlphaVector> </Policy>
//! ```
//!
//! The indices are SARSOP's: `obsValue` is the observed part x (0 for a plain POMDP, where a
//! vector covers every state) and a vector's entries are the hidden values y of x, in the
//! order [`crate::format::pomdpx`] flattens them, so that a policy SARSOP solved from a
//! `.pomdpx` (or `.pomdp`) file applies to the model tandem reads from the same file. Every
//! vector has `vectorLength` entries, SARSOP's |Y|: for a model whose observed parts have
//! different numbers of hidden values, that is the largest, the length of the padded model
//! that [`crate::format::pomdpx::write_pomdpx`] writes, and the entries past
//! `hidden_len(x)` are the padding states' values, which are read and dropped. A
//! `<SparseVector>` lists `<Entry>index value</Entry>` pairs; the entries it leaves out are 0.
//!
//! # The plane format (SARSOP's older text format)
//!
//! `MaxPlanesLowerBoundWithObservedState`, the format of SARSOP's own
//! `examples/POMDPX/Tiger.policy`: `#` comments, then a brace-delimited record of
//! `key => value` pairs, whose `planes` hold an `action`, an `observed state val` (x) and
//! `entries`, a flat list of (hidden index, value) pairs:
//!
//! ```text
//! {
//!   policyType => "MaxPlanesLowerBoundWithObservedState",
//!   numPlanes => 1,
//!   planes => [
//!     { action => 0, observed state val => 0, numEntries => 2, entries => [ 0, 19.37, 1, 19.37 ] }
//!   ]
//! }
//! ```
//!
//! In that format a plane is *applicable* only to beliefs whose support lies within its
//! entries. A plane that leaves entries out is read with those entries set to
//! `min R / (1 − γ)`, a value no plan falls below: on the beliefs it applies to it is the
//! plane itself, and elsewhere it is a lower bound on the value of the plane's plan, so the
//! maximum over the vectors is still a lower bound and acts as the planes do where they
//! apply ([`read_sarsop_policy`] refuses such a plane when γ = 1, where no such value
//! exists).
//!
//! # Checks
//!
//! A file is refused, naming the line and column, when its vector length, its number of
//! observed values, an action or an observed value does not fit the model, when a number is
//! not finite, when a declared count (`numVectors`, `numPlanes`, `numEntries`) disagrees with
//! what is given, and when some observed part x has no vector at all (the first such x is
//! named): a policy must act everywhere. A file in neither format is refused naming both.

mod error;
mod planes;
mod shape;
mod vectors;
mod write;

pub use error::{SarsopPolicyError, SarsopPolicyErrorKind};
pub use shape::vector_length;
pub use write::{SarsopPolicyWriteError, to_sarsop_policy_string, write_sarsop_policy};

use crate::format::ParseOptions;
use crate::format::xml::XmlErrorKind;
use crate::model::Momdp;
use crate::policy::AlphaVectors;

use error::Res;

/// The two formats, told apart by their first character after a byte-order mark, blank
/// space and (in the plane format) `#` comments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Xml,
    Planes,
}

fn format_of(bytes: &[u8]) -> Option<Format> {
    let mut rest = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    loop {
        let start = rest.iter().position(|b| !b.is_ascii_whitespace())?;
        rest = &rest[start..];
        match rest[0] {
            b'<' => return Some(Format::Xml),
            b'{' => return Some(Format::Planes),
            b'#' => match rest.iter().position(|&b| b == b'\n') {
                Some(end) => rest = &rest[end..],
                None => return None,
            },
            _ => return None,
        }
    }
}

/// Whether `bytes` look like a SARSOP policy in either format (XML, or `#` comments and `{`
/// of the plane format), so that a front end can tell one from tandem's own policy files
/// (which start with their magic bytes) before reading it.
pub fn is_sarsop_policy(bytes: &[u8]) -> bool {
    format_of(bytes).is_some()
}

/// Reads a SARSOP policy held in memory for `model`, with the default memory limit.
pub fn read_sarsop_policy(src: &str, model: &Momdp) -> Res<AlphaVectors> {
    read_sarsop_policy_with(src, model, &ParseOptions::default())
}

/// Reads a SARSOP policy from raw bytes: like [`read_sarsop_policy_with`], but bytes that are
/// not UTF-8 are reported with their line and column.
pub fn read_sarsop_policy_bytes(
    bytes: &[u8],
    model: &Momdp,
    options: &ParseOptions,
) -> Res<AlphaVectors> {
    match crate::format::position::utf8(bytes) {
        Ok(src) => read_sarsop_policy_with(src, model, options),
        Err((line, column)) => Err(SarsopPolicyError {
            line,
            column,
            kind: XmlErrorKind::NotUtf8.into(),
        }),
    }
}

/// Reads a SARSOP policy in either format held in memory for `model`, refusing vectors that
/// would take more than `options.max_bytes`.
pub fn read_sarsop_policy_with(
    src: &str,
    model: &Momdp,
    options: &ParseOptions,
) -> Res<AlphaVectors> {
    match format_of(src.as_bytes()) {
        Some(Format::Xml) => vectors::read(src, model, options.max_bytes),
        Some(Format::Planes) => planes::read(src, model, options.max_bytes),
        None => {
            let first = src
                .char_indices()
                .find(|(_, c)| !c.is_whitespace() && *c != '\u{feff}')
                .map_or(src.len(), |(i, _)| i);
            let (line, column) = crate::format::position::line_col(src, first);
            Err(SarsopPolicyError {
                line,
                column,
                kind: SarsopPolicyErrorKind::NotAPolicy,
            })
        }
    }
}
