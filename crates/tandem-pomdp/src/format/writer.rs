//! Writing a model in Cassandra's `.pomdp` format, so that parsing the output gives back the
//! same model bit for bit.
//!
//! Every number is written in Rust's shortest round-trip form; T and O are written one
//! non-zero entry per line; R(s, a) as `R: a : s : * : * r`, which reads back as exactly r.
//! A mixed-observability model is written as its [`Momdp::to_flat`] view.

use std::collections::HashSet;
use std::io::{self, Write};

use crate::format::lexer::Kw;
use crate::model::{Momdp, Names};

/// Why a model could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// A name that the format cannot hold (it must be a letter followed by letters, digits,
    /// `-` and `_`, and not a keyword).
    #[error("{set} name {name:?} cannot be written in the .pomdp format")]
    BadName {
        /// states, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
    },
    /// Two members of a set share a name.
    #[error("{set} name {name:?} is used twice")]
    DuplicateName {
        /// states, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
    },
    /// The output failed.
    #[error("writing failed: {0}")]
    Io(#[from] io::Error),
}

/// Whether `name` is an identifier of the format.
pub fn is_valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        && !Kw::is_keyword(name)
}

fn check_names(set: &'static str, names: &Names) -> Result<(), WriteError> {
    if let Names::List(v) = names {
        let mut seen = HashSet::with_capacity(v.len());
        for name in v {
            if !is_valid_name(name) {
                return Err(WriteError::BadName {
                    set,
                    name: name.clone(),
                });
            }
            if !seen.insert(name.as_str()) {
                return Err(WriteError::DuplicateName {
                    set,
                    name: name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// The model as the text of a `.pomdp` file.
pub fn to_pomdp_string(model: &Momdp) -> Result<String, WriteError> {
    let mut out = Vec::new();
    write_pomdp(model, &mut out)?;
    Ok(String::from_utf8(out).expect("the writer writes ASCII"))
}

/// Writes the model in the `.pomdp` format.
pub fn write_pomdp<W: Write>(model: &Momdp, out: W) -> Result<(), WriteError> {
    if !model.is_flat() {
        return write_pomdp(&model.to_flat(), out);
    }
    check_names("state", model.states())?;
    check_names("action", model.actions())?;
    check_names("observation", model.observations())?;
    let mut w = io::BufWriter::with_capacity(1 << 16, out);
    let (n_s, n_a) = (model.num_states(), model.num_actions());
    writeln!(w, "# written by tandem-pomdp")?;
    writeln!(w, "discount: {:?}", model.discount())?;
    writeln!(w, "values: reward")?;
    write_set(&mut w, "states", model.states())?;
    write_set(&mut w, "actions", model.actions())?;
    write_set(&mut w, "observations", model.observations())?;

    let state = |s: usize| model.states().name(s);
    let action = |a: usize| model.actions().name(a);
    let init = model.initial();
    if init.len() == 1 && init[0].1 == 1.0 {
        writeln!(w, "start include: {}", state(init[0].0 as usize))?;
    } else {
        write!(w, "start:")?;
        let mut k = 0;
        for s in 0..n_s {
            if k < init.len() && init[k].0 as usize == s {
                write!(w, " {:?}", init[k].1)?;
                k += 1;
            } else {
                write!(w, " 0")?;
            }
        }
        writeln!(w)?;
    }
    writeln!(w)?;
    let action_names: Vec<String> = (0..n_a).map(action).collect();
    for s in 0..n_s {
        let sn = state(s);
        for (a, an) in action_names.iter().enumerate() {
            let (next, probs) = model.successors(s, a);
            for (&n, &p) in next.iter().zip(probs) {
                writeln!(w, "T: {an} : {sn} : {} {p:?}", state(n as usize))?;
            }
        }
    }
    writeln!(w)?;
    for n in 0..n_s {
        let sn = state(n);
        // Rows equal across actions are written once with `*`.
        let first = model.observations_after(n, 0);
        if (1..n_a).all(|a| model.observations_after(n, a) == first) {
            for (&z, &p) in first.0.iter().zip(first.1) {
                writeln!(
                    w,
                    "O: * : {sn} : {} {p:?}",
                    model.observations().name(z as usize)
                )?;
            }
            continue;
        }
        for (a, an) in action_names.iter().enumerate() {
            let (zs, ps) = model.observations_after(n, a);
            for (&z, &p) in zs.iter().zip(ps) {
                writeln!(
                    w,
                    "O: {an} : {sn} : {} {p:?}",
                    model.observations().name(z as usize)
                )?;
            }
        }
    }
    writeln!(w)?;
    for s in 0..n_s {
        for (a, an) in action_names.iter().enumerate() {
            let r = model.reward(s, a);
            if r != 0.0 {
                writeln!(w, "R: {an} : {} : * : * {r:?}", state(s))?;
            }
        }
    }
    w.flush()?;
    Ok(())
}

fn write_set<W: Write>(w: &mut W, key: &str, names: &Names) -> io::Result<()> {
    match names {
        Names::Count(n) => writeln!(w, "{key}: {n}"),
        Names::List(v) => {
            write!(w, "{key}:")?;
            for name in v {
                write!(w, " {name}")?;
            }
            writeln!(w)
        }
    }
}
