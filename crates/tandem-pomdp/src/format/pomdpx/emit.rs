//! The pieces both `.pomdpx` writers (flat and mixed) are made of: a `<CondProb>` or
//! `<Func>` opened and closed, one entry, and the conditional probability that the reader's
//! product gives back exactly.

use std::io::{self, Write};

use crate::model::Momdp;

/// How the written variables' values are referred to in instances.
pub(super) struct Refs<'r> {
    /// The observed variable's values.
    pub(super) x: &'r [String],
    /// The hidden variable's values.
    pub(super) y: &'r [String],
    /// The action's values.
    pub(super) a: &'r [String],
    /// The observation's values, if there is an observation variable.
    pub(super) z: Option<&'r [String]>,
}

pub(super) fn open_cond(
    w: &mut impl Write,
    element: &str,
    var: &str,
    parents: &str,
) -> io::Result<()> {
    writeln!(
        w,
        "<{element}><Var>{var}</Var><Parent>{parents}</Parent><Parameter type=\"TBL\">"
    )
}

pub(super) fn close_cond(w: &mut impl Write, element: &str) -> io::Result<()> {
    writeln!(w, "</Parameter></{element}>")
}

pub(super) fn entry(
    w: &mut impl Write,
    instance: std::fmt::Arguments<'_>,
    p: f64,
) -> io::Result<()> {
    writeln!(
        w,
        "<Entry><Instance>{instance}</Instance><ProbTable>{p:?}</ProbTable></Entry>"
    )
}

/// The conditional probability r = p / q to write so that the reader's product `q * r`
/// gives back p exactly: the quotient or one of its nearest neighbours, where one works.
pub(super) fn conditional(p: f64, q: f64) -> f64 {
    let r = (p / q).min(1.0);
    if q * r == p {
        return r;
    }
    let (mut up, mut down) = (r, r);
    for _ in 0..4 {
        up = up.next_up();
        down = down.next_down();
        if up <= 1.0 && q * up == p {
            return up;
        }
        if q * down == p {
            return down;
        }
    }
    r
}

/// Observation rows of s' that are the same for every action are written once, with `*`.
pub(super) fn same_for_all_actions(model: &Momdp, next: usize) -> bool {
    let first = model.observations_after(next, 0);
    (1..model.num_actions()).all(|a| model.observations_after(next, a) == first)
}

/// Why `name` cannot be a value of a `.pomdpx` variable, if it cannot.
pub(super) fn why_not_a_value(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        Some("it is empty")
    } else if name == "*" || name == "-" {
        Some("`*` and `-` are the wildcards of an <Instance>")
    } else if name
        .chars()
        .any(|c| c.is_ascii_whitespace() || c.is_control())
    {
        Some("values are separated by whitespace, so a name cannot hold any")
    } else {
        None
    }
}
