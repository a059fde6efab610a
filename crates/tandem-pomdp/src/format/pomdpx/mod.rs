//! SARSOP's `.pomdpx` format (PomdpX 1.0, the XML format of the APPL toolkit): reader and
//! writer.
//!
//! # What is read
//!
//! `<pomdpx>` with `<Discount>`, `<Variable>` (`<StateVar vnamePrev vnameCurr fullyObs>`,
//! `<ObsVar vname>`, `<ActionVar vname>`, `<RewardVar vname>`, each with `<ValueEnum>` or
//! `<NumValues>`), `<InitialStateBelief>`, `<StateTransitionFunction>`, `<ObsFunction>` and
//! `<RewardFunction>`; `<Description>` is skipped. Each `<CondProb>` (a distribution) or
//! `<Func>` (a reward) has `<Var>`, `<Parent>` and `<Parameter type="TBL">` with `<Entry>`s
//! of an `<Instance>` and a `<ProbTable>` or `<ValueTable>`. An instance names one value per
//! parent (then one for the variable itself, in a `<CondProb>`): a value's name, its index,
//! `*` (every value, sharing the table's numbers) or `-` (every value, each with its own
//! numbers, the first `-` varying slowest). A `<ProbTable>` may also be `identity` (the
//! instance has one `-` parent and `-` for the variable, of the same size) or `uniform`. A
//! later entry overrides an earlier one where they overlap; cells no entry gives are 0.
//! `<NumValues>n</NumValues>` names the values `s0 … s(n-1)` for a state variable, `o0 …`
//! for an observation and `a0 …` for an action, as SARSOP does; `<Parent>null</Parent>`
//! means no parents.
//!
//! The DBN may be any acyclic one: a state variable's next value may depend on the action,
//! on previous values and on other next values; an observation on the action, on next state
//! values and on other observations; the initial value of a state variable on other initial
//! values; a reward on anything. Not supported, each with its own message: decision-diagram
//! parameters (`type="DD"`) and SARSOP's `TerminalStateRewardVar`.
//!
//! # How it maps onto a [`Momdp`]
//!
//! The model is flattened to the product of the variables, in SARSOP's own order, so that
//! SARSOP's indices (its policies' `obsValue`, its vectors' entries) mean the same states:
//! the fully observed state variables, in the order declared, make the observed part x (the
//! last declared varying fastest); the others, likewise, the hidden part y; the state index
//! is `x * |Y| + y`, so that the states of each x are consecutive. A file with no fully
//! observed variable is a plain POMDP (one x). Joint actions and joint observations follow
//! the same rule; a file with no `<ObsVar>` has a single observation. Rewards that depend on
//! next-state values or on observations are taken in expectation,
//! `R(s, a) = Σ_s' T(s, a, s') Σ_z O(a, s', z) r(s, a, s', z)`, and several `<Func>` (one per
//! `<RewardVar>`) are summed. Names are the values' names joined by `-` (a set whose
//! variables all use `<NumValues>` has anonymous, numbered members).
//!
//! Every distribution the model uses (every row reached from a state with positive
//! probability) must sum to 1 within 1e-5; rows further than 1e-12 from 1 are renormalised,
//! as for `.pomdp` files. Errors name the line, the column and the variable.
//!
//! # What is written
//!
//! [`write_pomdpx`] writes any [`Momdp`], in tables that SARSOP's `pomdpsol` loads (its
//! loader's rules are in `docs/formats.md`; the tests check every export against an
//! emulation of that loader, `tandem_testkit::sarsop`). A plain POMDP is one hidden state
//! variable `state` (with parents `action state_0`); a mixed-observability model is a fully
//! observed variable `observed` with |X| values and a hidden variable `hidden` whose values
//! are the hidden values' names when every state is named `{x}-{value}` in one order (the
//! domain's intentions `o0 … none`), else `max_x hidden_len(x)` anonymous ones (see
//! `layout.rs`). Its transition is written as `T_X(x' | x, y, a) · T_Y(y' | …, x')`, T_Y with
//! the fewest parents that keep every row's numbers (`mixed.rs`); its initial belief as
//! P(x) · P(y | x), each cell once, P(y) without a parent when x0 is certain. The (x, v) no
//! state occupies are *padding*: reward 0, the first observation, initial probability 0,
//! and never reached (no row leads to one), so that the written model behaves exactly as
//! the original. Reading a written file gives back the model bit for bit when it is a plain
//! POMDP; a mixed one reads back with its padding states, and with each T equal to the
//! original's product `T_X · T_Y`, which the writer makes exact by choosing T_Y within a few
//! ulps wherever such a float exists. [`SarsopLoad`] gives the sizes SARSOP's loader
//! allocates for a model's file: for a mixed model it enumerates every (a, x, x', y), so
//! `paper` (|X| = 23,580) is beyond it whatever the tables.

mod doc;
mod emit;
mod entry;
mod error;
mod flatten;
mod layout;
mod mixed;
mod read;
mod sarsop;
mod table;
mod variables;
mod write;

pub use write::{PomdpxWriteError, to_pomdpx_string, write_pomdpx};

pub use error::{PomdpxError, PomdpxErrorKind};
pub use sarsop::SarsopLoad;

use crate::format::ParseOptions;
use crate::format::xml::XmlErrorKind;
use crate::model::Momdp;

use error::Result;

/// Parses a `.pomdpx` file held in memory, with the default limits.
pub fn parse_pomdpx(src: &str) -> Result<Momdp> {
    parse_pomdpx_with(src, &ParseOptions::default())
}

/// Parses a `.pomdpx` file held in memory, refusing before allocating a model whose
/// tables would exceed `options.max_bytes`.
pub fn parse_pomdpx_with(src: &str, options: &ParseOptions) -> Result<Momdp> {
    let doc = read::document(src, options)?;
    flatten::flatten(src, doc)
}

/// Parses a `.pomdpx` file from raw bytes: like [`parse_pomdpx_with`], but bytes that are
/// not UTF-8 are reported with their line and column.
pub fn parse_pomdpx_bytes(bytes: &[u8], options: &ParseOptions) -> Result<Momdp> {
    match crate::format::position::utf8(bytes) {
        Ok(src) => parse_pomdpx_with(src, options),
        Err((line, column)) => Err(PomdpxError::At {
            line,
            column,
            kind: XmlErrorKind::NotUtf8.into(),
        }),
    }
}
