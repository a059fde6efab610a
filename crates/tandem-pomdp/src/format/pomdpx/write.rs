//! Writing any [`Momdp`] as a `.pomdpx` file that SARSOP and [`super::parse_pomdpx`] read
//! (see the module documentation for the layout and the padding of mixed models).
//!
//! Numbers are written in Rust's shortest round-trip form, one entry per non-zero value, so
//! that a plain POMDP reads back bit for bit.

use std::collections::HashSet;
use std::io::{self, BufWriter, Write};

use crate::format::xml::escape;

use super::emit::{Refs, close_cond, entry, open_cond, same_for_all_actions};
use crate::model::{Momdp, Names};

/// Why a model could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PomdpxWriteError {
    /// A name that cannot be a value of a `.pomdpx` variable.
    #[error("{set} name {name:?} cannot be written in a .pomdpx file: {reason}")]
    BadName {
        /// states, observed parts, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
        /// Why not.
        reason: &'static str,
    },
    /// Two members of a set share a name.
    #[error("{set} name {name:?} is used twice")]
    DuplicateName {
        /// states, observed parts, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
    },
    /// The output failed.
    #[error("writing failed: {0}")]
    Io(#[from] io::Error),
}

/// The model as the text of a `.pomdpx` file.
pub fn to_pomdpx_string(model: &Momdp) -> Result<String, PomdpxWriteError> {
    let mut out = Vec::new();
    write_pomdpx(model, &mut out)?;
    Ok(String::from_utf8(out).expect("the writer writes UTF-8"))
}

/// The values of one written variable: how it is declared and how entries refer to them.
struct Values {
    /// `<ValueEnum>` names (escaped), or `None` for `<NumValues>`.
    declared: Option<Vec<String>>,
    /// The item naming each value in an `<Instance>`.
    refs: Vec<String>,
}

impl Values {
    fn new(set: &'static str, names: &Names, prefix: char) -> Result<Values, PomdpxWriteError> {
        match names {
            Names::Count(n) => Ok(Values {
                declared: None,
                refs: (0..*n).map(|i| format!("{prefix}{i}")).collect(),
            }),
            Names::List(v) => {
                let mut seen = HashSet::with_capacity(v.len());
                for name in v {
                    check_name(set, name)?;
                    if !seen.insert(name.as_str()) {
                        return Err(PomdpxWriteError::DuplicateName {
                            set,
                            name: name.clone(),
                        });
                    }
                }
                let refs: Vec<String> = v.iter().map(|n| escape(n).into_owned()).collect();
                Ok(Values {
                    declared: Some(refs.clone()),
                    refs,
                })
            }
        }
    }

    fn declaration(&self, w: &mut impl Write) -> io::Result<()> {
        match &self.declared {
            Some(names) => {
                write!(w, "<ValueEnum>")?;
                for (i, n) in names.iter().enumerate() {
                    if i > 0 {
                        write!(w, " ")?;
                    }
                    write!(w, "{n}")?;
                }
                write!(w, "</ValueEnum>")
            }
            None => write!(w, "<NumValues>{}</NumValues>", self.refs.len()),
        }
    }
}

fn check_name(set: &'static str, name: &str) -> Result<(), PomdpxWriteError> {
    match super::emit::why_not_a_value(name) {
        Some(reason) => Err(PomdpxWriteError::BadName {
            set,
            name: name.to_string(),
            reason,
        }),
        None => Ok(()),
    }
}

/// Writes the model in the `.pomdpx` format.
pub fn write_pomdpx<W: Write>(model: &Momdp, out: W) -> Result<(), PomdpxWriteError> {
    let mut w = BufWriter::with_capacity(1 << 16, out);
    let actions = Values::new("action", model.actions(), 'a')?;
    // A single anonymous observation needs no variable; a named one keeps its name.
    let observations = match model.observations() {
        Names::Count(1) => None,
        names => Some(Values::new("observation", names, 'o')?),
    };
    writeln!(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>")?;
    writeln!(w, "<pomdpx version=\"1.0\" id=\"tandem\">")?;
    writeln!(w, "<Description>written by tandem-pomdp</Description>")?;
    writeln!(w, "<Discount>{:?}</Discount>", model.discount())?;
    if model.is_flat() {
        let states = Values::new("state", model.states(), 's')?;
        write_variables(
            &mut w,
            &[("state", false, &states)],
            &observations,
            &actions,
        )?;
        write_flat(&mut w, model, &states, &observations, &actions)?;
    } else {
        let observed = Values::new("observed part", model.observed(), 's')?;
        let layout = super::layout::Layout::of(model);
        let hidden = match &layout.names {
            Some(names) => Values::new("hidden", &Names::List(names.clone()), 's')?,
            None => Values::new("hidden", &Names::Count(layout.width), 's')?,
        };
        write_variables(
            &mut w,
            &[("observed", true, &observed), ("hidden", false, &hidden)],
            &observations,
            &actions,
        )?;
        let refs = Refs {
            x: &observed.refs,
            y: &hidden.refs,
            a: &actions.refs,
            z: observations.as_ref().map(|o| &o.refs[..]),
        };
        super::mixed::write_mixed(&mut w, model, &layout, &refs)?;
    }
    writeln!(w, "</pomdpx>")?;
    w.flush()?;
    Ok(())
}

fn write_variables(
    w: &mut impl Write,
    states: &[(&str, bool, &Values)],
    observations: &Option<Values>,
    actions: &Values,
) -> io::Result<()> {
    writeln!(w, "<Variable>")?;
    for (name, observed, values) in states {
        write!(
            w,
            "<StateVar vnamePrev=\"{name}_0\" vnameCurr=\"{name}_1\" fullyObs=\"{observed}\">"
        )?;
        values.declaration(w)?;
        writeln!(w, "</StateVar>")?;
    }
    if let Some(obs) = observations {
        write!(w, "<ObsVar vname=\"obs\">")?;
        obs.declaration(w)?;
        writeln!(w, "</ObsVar>")?;
    }
    write!(w, "<ActionVar vname=\"action\">")?;
    actions.declaration(w)?;
    writeln!(w, "</ActionVar>")?;
    writeln!(w, "<RewardVar vname=\"reward\"/>")?;
    writeln!(w, "</Variable>")
}

fn write_flat(
    w: &mut impl Write,
    model: &Momdp,
    states: &Values,
    observations: &Option<Values>,
    actions: &Values,
) -> io::Result<()> {
    let s = &states.refs;
    let a = &actions.refs;
    writeln!(w, "<InitialStateBelief>")?;
    open_cond(w, "CondProb", "state_0", "null")?;
    for &(st, p) in model.initial() {
        entry(w, format_args!("{}", s[st as usize]), p)?;
    }
    close_cond(w, "CondProb")?;
    writeln!(w, "</InitialStateBelief>")?;

    writeln!(w, "<StateTransitionFunction>")?;
    open_cond(w, "CondProb", "state_1", "action state_0")?;
    for (st, sn) in s.iter().enumerate() {
        for (ai, an) in a.iter().enumerate() {
            let (next, probs) = model.successors(st, ai);
            for (&n, &p) in next.iter().zip(probs) {
                entry(w, format_args!("{an} {sn} {}", s[n as usize]), p)?;
            }
        }
    }
    close_cond(w, "CondProb")?;
    writeln!(w, "</StateTransitionFunction>")?;

    if let Some(obs) = observations {
        let z = &obs.refs;
        writeln!(w, "<ObsFunction>")?;
        open_cond(w, "CondProb", "obs", "action state_1")?;
        for (next, sn) in s.iter().enumerate() {
            if same_for_all_actions(model, next) {
                let (zs, ps) = model.observations_after(next, 0);
                for (&zi, &p) in zs.iter().zip(ps) {
                    entry(w, format_args!("* {sn} {}", z[zi as usize]), p)?;
                }
                continue;
            }
            for (ai, an) in a.iter().enumerate() {
                let (zs, ps) = model.observations_after(next, ai);
                for (&zi, &p) in zs.iter().zip(ps) {
                    entry(w, format_args!("{an} {sn} {}", z[zi as usize]), p)?;
                }
            }
        }
        close_cond(w, "CondProb")?;
        writeln!(w, "</ObsFunction>")?;
    }

    writeln!(w, "<RewardFunction>")?;
    open_cond(w, "Func", "reward", "action state_0")?;
    for (st, sn) in s.iter().enumerate() {
        for (ai, an) in a.iter().enumerate() {
            let r = model.reward(st, ai);
            if r != 0.0 {
                writeln!(
                    w,
                    "<Entry><Instance>{an} {sn}</Instance><ValueTable>{r:?}</ValueTable></Entry>"
                )?;
            }
        }
    }
    close_cond(w, "Func")?;
    writeln!(w, "</RewardFunction>")
}
