//! Writing [`AlphaVectors`] as SARSOP's XML `.policy` file, which SARSOP's `pomdpeval` and
//! tandem read.

use std::io::{self, Write};

use crate::format::xml::escape;
use crate::model::Momdp;
use crate::policy::AlphaVectors;

use super::shape::vector_length;

/// Why vectors could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SarsopPolicyWriteError {
    /// The vectors were not computed for this model.
    #[error(
        "the alpha vectors do not fit the model (its actions, observed parts or hidden values \
         differ)"
    )]
    Mismatch,
    /// The output failed.
    #[error("writing failed: {0}")]
    Io(#[from] io::Error),
}

/// The vectors as the text of a SARSOP `.policy` file.
pub fn to_sarsop_policy_string(
    vectors: &AlphaVectors,
    model: &Momdp,
    model_name: &str,
) -> Result<String, SarsopPolicyWriteError> {
    let mut out = Vec::new();
    write_sarsop_policy(vectors, model, model_name, &mut out)?;
    Ok(String::from_utf8(out).expect("the writer writes UTF-8"))
}

/// Writes the vectors as a SARSOP `.policy` file for `model` (named `model_name` in the
/// file, as SARSOP names the problem). Vectors of an observed part with fewer hidden values
/// than [`vector_length`] are padded with zeros, the value of the absorbing, zero-reward
/// padding states of the `.pomdpx` export. Numbers are written in Rust's shortest
/// round-trip form, each followed by a space as SARSOP's own reader needs.
pub fn write_sarsop_policy<W: Write>(
    vectors: &AlphaVectors,
    model: &Momdp,
    model_name: &str,
    out: W,
) -> Result<(), SarsopPolicyWriteError> {
    if !vectors.fits(model) {
        return Err(SarsopPolicyWriteError::Mismatch);
    }
    let mut w = io::BufWriter::with_capacity(1 << 16, out);
    let len = vector_length(model);
    writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>")?;
    writeln!(
        w,
        "<Policy version=\"0.1\" type=\"value\" model=\"{}\" \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" \
         xsi:noNamespaceSchemaLocation=\"policyx.xsd\">",
        escape(model_name)
    )?;
    writeln!(
        w,
        "<AlphaVector vectorLength=\"{len}\" numObsValue=\"{}\" numVectors=\"{}\">",
        model.num_observed(),
        vectors.len()
    )?;
    for x in 0..model.num_observed() {
        for (a, values) in vectors.vectors(x) {
            write!(w, "<Vector action=\"{a}\" obsValue=\"{x}\">")?;
            for v in values {
                write!(w, "{v:?} ")?;
            }
            for _ in values.len()..len {
                write!(w, "0 ")?;
            }
            writeln!(w, "</Vector>")?;
        }
    }
    writeln!(w, "</AlphaVector> </Policy>")?;
    w.flush()?;
    Ok(())
}
