//! The errors of the `.policy` readers: what is wrong ([`SarsopPolicyErrorKind`], which
//! wraps the XML level's [`XmlErrorKind`]) and where ([`SarsopPolicyError`]).

use crate::Shown;
use crate::format::xml::{Located, XmlErrorKind};

/// What is wrong at a place in a `.policy` file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SarsopPolicyErrorKind {
    /// A problem of the XML itself, or of its elements and attributes.
    #[error(transparent)]
    Xml(#[from] XmlErrorKind),
    /// A policy that is not made of alpha vectors.
    #[error(
        "the policy is of type `{}`; only SARSOP's `value` policies can be read",
        Shown(found)
    )]
    WrongType {
        /// The type given.
        found: String,
    },
    /// A vector length that does not fit the model.
    #[error(
        "vectorLength is {found}, but this model's vectors have {expected} entries (its \
         hidden values per observed part, padded to the largest): is the policy for another \
         model?"
    )]
    VectorLength {
        /// The length declared.
        found: u64,
        /// The model's.
        expected: usize,
    },
    /// A number of observed values that does not fit the model.
    #[error(
        "numObsValue is {found}, but this model has {expected} observed values: is the \
         policy for another model?"
    )]
    ObservedCount {
        /// The number declared.
        found: u64,
        /// The model's.
        expected: usize,
    },
    /// An action index past the model's actions.
    #[error("action {action} is out of range: the model has {count} actions")]
    ActionOutOfRange {
        /// The index given.
        action: u64,
        /// The model's number of actions.
        count: usize,
    },
    /// An observed value past the model's.
    #[error("{key} {value} is out of range: the model has {count} observed values")]
    ObservedOutOfRange {
        /// The attribute or key that gave it (`obsValue`, `observed state val`).
        key: &'static str,
        /// The index given.
        value: u64,
        /// The model's number of observed parts.
        count: usize,
    },
    /// A dense vector with the wrong number of numbers.
    #[error("this <Vector> has {found} numbers; vectorLength is {expected}")]
    EntryCount {
        /// Numbers found.
        found: usize,
        /// The vector length.
        expected: usize,
    },
    /// A sparse entry that is not an index and a number.
    #[error(
        "an <Entry> of a <SparseVector> holds an index and a number, not `{}`",
        Shown(text)
    )]
    BadEntry {
        /// The entry's text.
        text: String,
    },
    /// A sparse entry past the vector's end.
    #[error("entry index {index} is out of range (vectorLength {len})")]
    IndexOutOfRange {
        /// The index given.
        index: u64,
        /// The vector length.
        len: usize,
    },
    /// `numVectors` disagrees with the vectors given.
    #[error("numVectors is {declared}, but the file has {found} vectors")]
    VectorCount {
        /// The number declared.
        declared: u64,
        /// The number read.
        found: usize,
    },
    /// An observed part without any vector.
    #[error(
        "observed value {observed} (`{}`) has no vector: a policy must cover every \
         observed value",
        Shown(name)
    )]
    NoVectors {
        /// The first observed part without a vector.
        observed: usize,
        /// Its name.
        name: String,
    },
    /// The vectors would exceed the memory limit.
    #[error(
        "the vectors would need about {estimate} bytes, more than the limit of {limit} bytes \
         (raise it with --max-memory)"
    )]
    TooLarge {
        /// The estimate.
        estimate: u64,
        /// The limit.
        limit: u64,
    },
    /// The file is in neither of SARSOP's formats.
    #[error(
        "not a SARSOP policy: it is neither XML (a <Policy> element) nor SARSOP's older \
         plane format (`policyType => \"MaxPlanesLowerBoundWithObservedState\"`)"
    )]
    NotAPolicy,
    /// Text that the plane format does not allow here.
    #[error("expected {expected}, found {}", Shown(found))]
    PlaneSyntax {
        /// What the format allows.
        expected: &'static str,
        /// What the file has.
        found: String,
    },
    /// A plane-format policy of another type.
    #[error(
        "the policy type is `{}`; tandem reads SARSOP's `MaxPlanesLowerBoundWithObservedState`",
        Shown(found)
    )]
    PlaneType {
        /// The type given.
        found: String,
    },
    /// A key the plane format does not have, or one given twice.
    #[error("`{}` is {problem}", Shown(key))]
    PlaneKey {
        /// The key.
        key: String,
        /// "not a key of ..." or "given twice".
        problem: &'static str,
    },
    /// A required key is missing.
    #[error("{inside} has no `{key}`")]
    PlaneMissing {
        /// The key.
        key: &'static str,
        /// The record lacking it.
        inside: &'static str,
    },
    /// A declared count that disagrees with what is given.
    #[error("{what} is {declared}, but {found} are given")]
    PlaneCount {
        /// `numPlanes` or `numEntries`.
        what: &'static str,
        /// The number declared.
        declared: u64,
        /// The number given.
        found: usize,
    },
    /// An entry index given twice in one plane.
    #[error("entry {index} is given twice in this plane")]
    DuplicateEntry {
        /// The index.
        index: u64,
    },
    /// A plane that leaves entries out, for a model with no lower bound on values.
    #[error(
        "this plane leaves out entries, which are read as the lowest value any plan can \
         have, min R / (1 - discount); with a discount of 1 there is none"
    )]
    PartialPlane,
}

/// Why a `.policy` file was refused: what is wrong, and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("line {line}, column {column}: {kind}")]
pub struct SarsopPolicyError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// What is wrong.
    pub kind: SarsopPolicyErrorKind,
}

impl SarsopPolicyError {
    /// Whether the file was refused for the memory its vectors would take rather than for
    /// being invalid.
    pub fn is_too_large(&self) -> bool {
        matches!(self.kind, SarsopPolicyErrorKind::TooLarge { .. })
    }
}

impl<K: Into<SarsopPolicyErrorKind>> From<Located<K>> for SarsopPolicyError {
    fn from(e: Located<K>) -> Self {
        SarsopPolicyError {
            line: e.line,
            column: e.column,
            kind: e.kind.into(),
        }
    }
}

pub(super) type Res<T> = std::result::Result<T, SarsopPolicyError>;
