//! The errors of the `.pomdpx` reader: what is wrong ([`PomdpxErrorKind`], which wraps the
//! XML level's [`XmlErrorKind`]) and where ([`PomdpxError`]).

use crate::Shown;
use crate::error::ModelError;
use crate::format::position::line_col;
use crate::format::xml::{Located, XmlErrorKind};

/// What is wrong at a place in a `.pomdpx` file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PomdpxErrorKind {
    /// A problem of the XML itself, or of its elements and attributes.
    #[error(transparent)]
    Xml(#[from] XmlErrorKind),
    /// A name that is not a declared variable.
    #[error(
        "<{element}> names `{}`, which is not a declared variable",
        Shown(name)
    )]
    UnknownVariable {
        /// The element naming it (`Var` or `Parent`).
        element: &'static str,
        /// The name.
        name: String,
    },
    /// A declared variable of the wrong kind for its place.
    #[error("<{element}> names `{}`, which is not {expected}", Shown(name))]
    WrongVariable {
        /// The element naming it.
        element: &'static str,
        /// The name.
        name: String,
        /// What it must be.
        expected: &'static str,
    },
    /// A parent that the variable's function cannot depend on.
    #[error(
        "`{}` cannot have `{}` as a parent: {reason}",
        Shown(variable),
        Shown(parent)
    )]
    BadParent {
        /// The variable.
        variable: String,
        /// The parent.
        parent: String,
        /// Why not.
        reason: &'static str,
    },
    /// A variable name used twice.
    #[error("the variable name `{}` is declared twice", Shown(name))]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A value listed twice in one variable.
    #[error("`{}` lists the value `{}` twice", Shown(variable), Shown(value))]
    DuplicateValue {
        /// The variable.
        variable: String,
        /// The value.
        value: String,
    },
    /// A `<NumValues>` that is not a whole number of at least 1.
    #[error(
        "`{}` is not a number of values (a whole number, at least 1)",
        Shown(text)
    )]
    BadCount {
        /// The text given.
        text: String,
    },
    /// A variable with no values.
    #[error("`{}` has no values", Shown(variable))]
    NoValues {
        /// The variable.
        variable: String,
    },
    /// No variable of a kind the model needs.
    #[error("<Variable> declares no <{element}>; a model needs at least one")]
    NoVariables {
        /// `StateVar` or `ActionVar`.
        element: &'static str,
    },
    /// A name in an instance that is not a value of its variable.
    #[error("`{}` is not a value of `{}`", Shown(value), Shown(variable))]
    UnknownValue {
        /// The variable at that position of the instance.
        variable: String,
        /// The item.
        value: String,
    },
    /// An instance with the wrong number of items.
    #[error(
        "this <Instance> of `{}` has {found} items; it needs {expected} ({layout})",
        Shown(variable)
    )]
    InstanceLength {
        /// The table's variable.
        variable: String,
        /// Items needed.
        expected: usize,
        /// Items found.
        found: usize,
        /// What the items stand for.
        layout: &'static str,
    },
    /// A table with the wrong number of numbers for its instance.
    #[error(
        "this <{table}> of `{}` has {found} numbers; its <Instance> needs {expected}",
        Shown(variable)
    )]
    TableLength {
        /// The table's variable.
        variable: String,
        /// `ProbTable` or `ValueTable`.
        table: &'static str,
        /// Numbers needed.
        expected: u64,
        /// Numbers found.
        found: usize,
    },
    /// A probability outside [0, 1].
    #[error("{} is not a probability (outside [0, 1])", Shown(text))]
    NotAProbability {
        /// The token.
        text: String,
    },
    /// `identity` or `uniform` where it cannot apply.
    #[error(
        "`{keyword}` cannot be used in this entry of `{}`: {reason}",
        Shown(variable)
    )]
    Keyword {
        /// The keyword.
        keyword: &'static str,
        /// The table's variable.
        variable: String,
        /// Why not.
        reason: &'static str,
    },
    /// A variable that no table gives.
    #[error("no <{element}> in <{section}> gives `{}`", Shown(variable))]
    MissingFunction {
        /// The variable.
        variable: String,
        /// `CondProb` or `Func`.
        element: &'static str,
        /// The section.
        section: &'static str,
    },
    /// A variable given by two tables of one section.
    #[error("`{}` is given a second time in <{section}>", Shown(variable))]
    RepeatedFunction {
        /// The variable.
        variable: String,
        /// The section.
        section: &'static str,
    },
    /// Variables of one time step that depend on each other in a cycle.
    #[error(
        "`{}` depends on itself within one step (its parents lead back to it)",
        Shown(variable)
    )]
    Cycle {
        /// A variable on the cycle.
        variable: String,
    },
    /// A distribution that does not sum to 1.
    #[error(
        "the distribution of `{}` {} sums to {sum}, not 1 (tolerance 1e-5)",
        Shown(variable),
        Shown(instance)
    )]
    RowSum {
        /// The variable.
        variable: String,
        /// The parent values, as "given `a`=x, `b`=y" (or "with no parents").
        instance: String,
        /// The sum.
        sum: f64,
    },
    /// A part of the format that tandem does not read.
    #[error("{what} is not supported")]
    Unsupported {
        /// What.
        what: &'static str,
    },
    /// A discount that is not a number in [0, 1].
    #[error("the discount `{}` is not a number in [0, 1]", Shown(text))]
    BadDiscount {
        /// The text given.
        text: String,
    },
    /// The model described is larger than the limit.
    #[error(
        "the model would need about {estimate} bytes, more than the limit of {limit} bytes \
         (raise it with --max-memory)"
    )]
    TooLarge {
        /// The estimate.
        estimate: u64,
        /// The limit.
        limit: u64,
    },
    /// More members than the model's indices can hold.
    #[error("the model would have more than 2^32 {what}")]
    TooMany {
        /// states, observations or actions.
        what: &'static str,
    },
}

/// Why a `.pomdpx` file was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PomdpxError {
    /// A problem at a place in the file.
    #[error("line {line}, column {column}: {kind}")]
    At {
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong.
        kind: PomdpxErrorKind,
    },
    /// The tables are well formed but the flattened model is not valid (a joint row that
    /// strays from 1 by more than the tolerance, say).
    #[error("{0}")]
    Model(#[from] ModelError),
}

impl PomdpxError {
    /// Whether the file was refused for the size of the model it describes (beyond the
    /// memory limit, or more members than an index can number) rather than for being
    /// invalid: a front end then says "too large for the limit", not "not a valid file".
    pub fn is_too_large(&self) -> bool {
        matches!(
            self,
            PomdpxError::At {
                kind: PomdpxErrorKind::TooLarge { .. } | PomdpxErrorKind::TooMany { .. },
                ..
            }
        )
    }
}

impl<K: Into<PomdpxErrorKind>> From<Located<K>> for PomdpxError {
    fn from(e: Located<K>) -> Self {
        PomdpxError::At {
            line: e.line,
            column: e.column,
            kind: e.kind.into(),
        }
    }
}

pub(super) type Result<T> = std::result::Result<T, PomdpxError>;

/// The error at byte offset `pos` of `src`.
pub(super) fn at(src: &str, pos: usize, kind: PomdpxErrorKind) -> PomdpxError {
    let (line, column) = line_col(src, pos);
    PomdpxError::At { line, column, kind }
}
