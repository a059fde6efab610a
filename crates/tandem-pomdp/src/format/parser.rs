//! The `.pomdp` parser: a recursive-descent reading of pomdp-solve's grammar (`parser.y`).
//!
//! ```text
//! file      := preamble start? spec*
//! preamble  := ( discount: number | values: (reward|cost)
//!             | states: (INT | NAME+) | actions: (INT | NAME+) | observations: (INT | NAME+) )*
//! start     := start: (uniform | NAME | prob+) | start include: state+ | start exclude: state+
//! spec      := T: action ( : state ( : state prob | uniform | reset | prob{S} ) | uniform | identity | prob{S*S} )
//!            | O: action ( : state ( : obs prob | uniform | prob{Z} ) | uniform | prob{S*Z} )
//!            | R: action : state ( : state ( : obs number | number{Z} ) | number{S*Z} )
//! ```
//! `state`, `action` and `obs` are an index, a name or `*` (every one). A later value for an
//! entry replaces an earlier one; anything never given is 0. Rewards R(a, s, s', o) collapse
//! to R(s, a) = Σ_s' T(s, a, s') Σ_o O(a, s', o) R(a, s, s', o); when the last reward
//! statement covering (s, a) has `*` for both s' and o, R(s, a) is that value exactly.
//!
//! The work is linear in the file size plus the size of the model it describes (a line
//! like `T: a uniform` describes |S|² entries).

use crate::builder::RowEntries;
use crate::error::ModelError;
use crate::error::Place;
use crate::format::lexer::{Kw, Lexer, Pos, Tok};
use crate::format::position::line_col;
use crate::hash::FastMap;
use crate::model::{Momdp, MomdpParts, Names, ROW_TOLERANCE, SparseRows, first_bad_row};
use crate::{Bytes, Shown};

/// Limits that keep a file from exhausting memory: a file that would need more is refused
/// before the memory is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseOptions {
    /// The largest model, in bytes of its explicit tables, that a file may describe.
    pub max_bytes: u64,
}

impl ParseOptions {
    /// The default limit: 8 GiB.
    pub const DEFAULT_MAX_BYTES: u64 = 8 << 30;
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            max_bytes: Self::DEFAULT_MAX_BYTES,
        }
    }
}

/// What is wrong at a place in a `.pomdp` file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SyntaxErrorKind {
    /// A token that the grammar does not allow here.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the grammar allows.
        expected: &'static str,
        /// What the file has.
        found: String,
    },
    /// A name that is not declared.
    #[error("unknown {set} `{}`", Shown(name))]
    UnknownName {
        /// states, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
    },
    /// An index past the end of its set.
    #[error("{set} index {index} is out of range (there are {count})")]
    IndexOutOfRange {
        /// states, actions or observations.
        set: &'static str,
        /// The index as written.
        index: String,
        /// The size of the set.
        count: usize,
    },
    /// A name declared twice.
    #[error("{set} name `{}` is declared twice", Shown(name))]
    DuplicateName {
        /// states, actions or observations.
        set: &'static str,
        /// The name.
        name: String,
    },
    /// A count of zero.
    #[error("the number of {set} must be at least 1")]
    EmptySet {
        /// states, actions or observations.
        set: &'static str,
    },
    /// A probability outside [0, 1].
    #[error("{value} is not a probability (outside [0, 1])")]
    NotAProbability {
        /// The number as written.
        value: String,
    },
    /// A number too large to represent.
    #[error("number `{text}` is out of range")]
    NumberOutOfRange {
        /// The number as written.
        text: String,
    },
    /// A discount outside [0, 1].
    #[error("discount {value} is outside [0, 1]")]
    BadDiscount {
        /// The value.
        value: f64,
    },
    /// A matrix or vector with the wrong number of entries.
    #[error("{what} needs {expected} entries, found {found}")]
    EntryCount {
        /// What was being read.
        what: &'static str,
        /// How many it needs.
        expected: usize,
        /// How many there are (`expected + 1` means "more").
        found: String,
    },
    /// A preamble item missing when the first specification starts.
    #[error(
        "the preamble has no `{what}:` line (it must come before `start:`, `T:`, `O:` and `R:`)"
    )]
    Missing {
        /// Which item.
        what: &'static str,
    },
    /// A preamble item given twice.
    #[error("`{what}:` is given twice")]
    Repeated {
        /// Which item.
        what: &'static str,
    },
    /// A statement out of the format's order.
    #[error("`{what}` cannot come here: {rule}")]
    Misplaced {
        /// The statement.
        what: &'static str,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A keyword that this statement does not allow.
    #[error("`{what}` is not allowed in {context}")]
    NotAllowed {
        /// The keyword.
        what: &'static str,
        /// The statement.
        context: &'static str,
    },
    /// A distribution that does not sum to 1 (a row of T or O, or the start), placed at the
    /// statement that gave it last, or at the end of the file when none gives it.
    #[error(
        "{place} sums to {sum}, not 1 (tolerance 1e-5){}",
        if *given { "" } else { ": no statement gives it" }
    )]
    RowSum {
        /// Which row.
        place: Place,
        /// Its sum.
        sum: f64,
        /// Whether some statement gives the row.
        given: bool,
    },
    /// `start include:`/`exclude:` leaving no state.
    #[error("the start distribution includes no state")]
    EmptyStart,
    /// No `observations:` line: an MDP file.
    #[error(
        "the preamble has no `observations:` line; this is an MDP file, and tandem reads POMDP \
         files (add `observations: 1` and `O: * uniform` for a fully observed model)"
    )]
    NoObservations,
    /// The model described is larger than the limit.
    #[error(
        "the declared sizes are too large: the model needs at least {} ({estimate} bytes), \
         more than the limit of {} (raise it with --max-memory)",
        Bytes(*estimate),
        Bytes(*limit)
    )]
    TooLarge {
        /// The estimate.
        estimate: u64,
        /// The limit.
        limit: u64,
    },
    /// A count of states, actions or observations beyond what an index can number.
    #[error(
        "the declared sizes are too large: {count} {set} are more than tandem can number (at \
         most {max}), and would need at least {}",
        Bytes(*estimate)
    )]
    TooMany {
        /// states, actions or observations.
        set: &'static str,
        /// The count as written.
        count: String,
        /// The largest count accepted.
        max: u64,
        /// The bytes the count alone needs (16 per member), saturating at `u64::MAX`.
        estimate: u64,
    },
    /// Bytes that are not UTF-8 text.
    #[error("the file is not UTF-8 text")]
    NotUtf8,
    /// Nothing but whitespace and comments.
    #[error(
        "the file is empty: a .pomdp file starts with `discount:`, `values:`, `states:`, \
         `actions:` and `observations:`"
    )]
    EmptyFile,
}

/// Why a `.pomdp` file was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseError {
    /// A problem at a place in the file.
    #[error("line {line}, column {column}: {kind}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// What is wrong.
        kind: SyntaxErrorKind,
    },
    /// The file is well formed but describes an invalid model (a row that does not sum to
    /// 1, say).
    #[error("{0}")]
    Model(#[from] ModelError),
}

impl ParseError {
    /// Whether the file was refused for the size of the model it declares (beyond the
    /// memory limit, or more members than an index can number) rather than for being
    /// invalid: a front end then says "too large for the limit", not "not a valid file".
    pub fn is_too_large(&self) -> bool {
        matches!(
            self,
            ParseError::Syntax {
                kind: SyntaxErrorKind::TooLarge { .. } | SyntaxErrorKind::TooMany { .. },
                ..
            }
        )
    }
}

type Result<T> = std::result::Result<T, ParseError>;

/// Parses a `.pomdp` file held in memory, with the default limits.
pub fn parse_pomdp(src: &str) -> Result<Momdp> {
    parse_pomdp_with(src, &ParseOptions::default())
}

/// Parses a `.pomdp` file from raw bytes: like [`parse_pomdp`], but bytes that are not UTF-8
/// are reported with their line and column.
pub fn parse_pomdp_bytes(bytes: &[u8], options: &ParseOptions) -> Result<Momdp> {
    match crate::format::position::utf8(bytes) {
        Ok(src) => parse_pomdp_with(src, options),
        Err((line, column)) => Err(ParseError::Syntax {
            line,
            column,
            kind: SyntaxErrorKind::NotUtf8,
        }),
    }
}

/// Parses a `.pomdp` file held in memory. A UTF-8 byte-order mark at the start is skipped
/// (editors on Windows write one); lines and columns are counted as the user sees them.
pub fn parse_pomdp_with(src: &str, options: &ParseOptions) -> Result<Momdp> {
    let src = src.strip_prefix('\u{feff}').unwrap_or(src);
    Parser::new(src, *options).file()
}

const WILD: u32 = u32::MAX;

/// A declared set and its name lookup.
struct Set<'a> {
    names: Names,
    lookup: FastMap<&'a str, u32>,
}

impl Set<'_> {
    fn len(&self) -> usize {
        self.names.len()
    }
}

/// A pattern over one set: one member or all of them.
#[derive(Clone, Copy)]
struct Pat(u32);

impl Pat {
    fn range(self, n: usize) -> std::ops::Range<usize> {
        if self.0 == WILD {
            0..n
        } else {
            self.0 as usize..self.0 as usize + 1
        }
    }
    fn count(self, n: usize) -> usize {
        if self.0 == WILD { n } else { 1 }
    }
}

struct Parser<'a> {
    src: &'a str,
    lex: Lexer<'a>,
    options: ParseOptions,
    discount: Option<f64>,
    cost: Option<bool>,
    states: Option<Set<'a>>,
    actions: Option<Set<'a>>,
    observations: Option<Set<'a>>,
}

/// The tables filled by the specifications, once the preamble fixed the sizes.
struct Tables {
    n_s: usize,
    n_a: usize,
    n_z: usize,
    start: Vec<f64>,
    trans: Statements,
    obs: Statements,
    /// Where the `start` statement is, if there is one.
    start_at: Option<usize>,
    /// Whether any `O:` statement was given.
    any_observation: bool,
    /// Reward rules by (a, s) pattern, then (s', o) pattern (`WILD` for `*`):
    /// (statement number, value).
    rewards: RewardRules,
    /// For each (a, s) pattern, the last statement with a specific s' or o.
    reward_detail: FastMap<[u32; 2], u32>,
    reward_seq: u32,
    entries: u64,
    max_entries: u64,
}

/// The two conditional tables of the format: T(s' | s, a) and O(z | a, s'), both with one
/// row per (state, action) at `state * actions + action`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cond {
    Transition,
    Observation,
}

impl Cond {
    /// The set a row's entries range over.
    fn column_set(self) -> Which {
        match self {
            Cond::Transition => Which::State,
            Cond::Observation => Which::Observation,
        }
    }
    fn columns(self, t: &Tables) -> usize {
        match self {
            Cond::Transition => t.n_s,
            Cond::Observation => t.n_z,
        }
    }
    fn row_word(self) -> &'static str {
        match self {
            Cond::Transition => "a transition row",
            Cond::Observation => "an observation row",
        }
    }
    fn matrix_word(self) -> &'static str {
        match self {
            Cond::Transition => "a transition matrix",
            Cond::Observation => "an observation matrix",
        }
    }
    /// Where a keyword that this table does not allow in a row (`identity` for T, `reset`
    /// and `identity` for O) was found.
    fn row_context(self) -> &'static str {
        match self {
            Cond::Transition => "a transition row (`identity` is a whole matrix: `T: a identity`)",
            Cond::Observation => "an observation row",
        }
    }
    /// Where a keyword that this table does not allow for a whole matrix (`reset` for T,
    /// `reset` and `identity` for O) was found.
    fn matrix_context(self) -> &'static str {
        match self {
            Cond::Transition => "a whole transition matrix (`reset` is a row: `T: a : s reset`)",
            Cond::Observation => "an observation matrix",
        }
    }
}

/// A conditional table's entries, numbered by statement (the n-th `T:` or `O:` of the file
/// is statement n + 1 of its table), so that a row that does not sum to 1 is reported at
/// the statement that gave it last, found again in the text only then.
struct Statements {
    entries: RowEntries,
}

impl Statements {
    fn new(rows: usize) -> Self {
        Statements {
            entries: RowEntries::new(rows),
        }
    }

    fn next_statement(&mut self) {
        self.entries.next_statement();
    }
}

impl Tables {
    fn statements(&mut self, table: Cond) -> &mut Statements {
        match table {
            Cond::Transition => &mut self.trans,
            Cond::Observation => &mut self.obs,
        }
    }
}

impl<'a> Parser<'a> {
    fn new(src: &'a str, options: ParseOptions) -> Self {
        Parser {
            src,
            lex: Lexer::new(src),
            options,
            discount: None,
            cost: None,
            states: None,
            actions: None,
            observations: None,
        }
    }

    fn err<T>(&self, pos: Pos, kind: SyntaxErrorKind) -> Result<T> {
        Err(ParseError::Syntax {
            line: pos.line,
            column: pos.column(self.src),
            kind,
        })
    }

    fn expect_colon(&mut self) -> Result<()> {
        match self.lex.next_token() {
            (Tok::Colon, _) => Ok(()),
            (t, pos) => self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: "`:`",
                    found: t.describe(),
                },
            ),
        }
    }

    fn file(mut self) -> Result<Momdp> {
        if let (Tok::Eof, pos) = self.lex.peek() {
            return self.err(pos, SyntaxErrorKind::EmptyFile);
        }
        self.preamble()?;
        let (tok, pos) = self.lex.peek();
        let (n_s, n_a, n_z) = match (&self.states, &self.actions, &self.observations) {
            (None, _, _) => return self.err(pos, SyntaxErrorKind::Missing { what: "states" }),
            (_, None, _) => return self.err(pos, SyntaxErrorKind::Missing { what: "actions" }),
            (_, _, None) => return self.err(pos, SyntaxErrorKind::NoObservations),
            (Some(s), Some(a), Some(z)) => (s.len(), a.len(), z.len()),
        };
        if self.discount.is_none() {
            return self.err(pos, SyntaxErrorKind::Missing { what: "discount" });
        }
        // Per (s, a) row: two row offsets, a reward, two clearing marks, two start marks.
        let estimate = (n_s as u64)
            .saturating_mul(n_a as u64)
            .saturating_mul(48)
            .saturating_add((n_s as u64).saturating_mul(8));
        if estimate > self.options.max_bytes {
            return self.err(
                pos,
                SyntaxErrorKind::TooLarge {
                    estimate,
                    limit: self.options.max_bytes,
                },
            );
        }
        let mut t = Tables {
            n_s,
            n_a,
            n_z,
            start: vec![1.0 / n_s as f64; n_s],
            trans: Statements::new(n_s * n_a),
            obs: Statements::new(n_s * n_a),
            start_at: None,
            any_observation: false,
            rewards: FastMap::default(),
            reward_detail: FastMap::default(),
            reward_seq: 0,
            entries: 0,
            max_entries: (self.options.max_bytes.saturating_sub(estimate)) / 24,
        };
        if tok == Tok::Kw(Kw::Start) {
            self.start(&mut t)?;
        }
        loop {
            match self.lex.next_token() {
                (Tok::Kw(Kw::T), _) => self.conditional(&mut t, Cond::Transition)?,
                (Tok::Kw(Kw::O), _) => self.conditional(&mut t, Cond::Observation)?,
                (Tok::Kw(Kw::R), _) => self.reward(&mut t)?,
                (Tok::Eof, _) => break,
                (Tok::Kw(Kw::Start), pos) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::Misplaced {
                            what: "start",
                            rule: "the start distribution comes right after the preamble, \
                                   before any `T:`, `O:` or `R:`",
                        },
                    );
                }
                (
                    Tok::Kw(
                        k @ (Kw::Discount
                        | Kw::Values
                        | Kw::States
                        | Kw::Actions
                        | Kw::Observations),
                    ),
                    pos,
                ) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::Misplaced {
                            what: k.text(),
                            rule: "the preamble comes before `start:`, `T:`, `O:` and `R:`",
                        },
                    );
                }
                (tok, pos) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::Expected {
                            expected: "`T:`, `O:`, `R:` or the end of the file",
                            found: tok.describe(),
                        },
                    );
                }
            }
        }
        self.finish(t)
    }

    fn preamble(&mut self) -> Result<()> {
        // Whether the last item was a list of names, which another name would continue.
        let mut after_names = false;
        loop {
            let (tok, pos) = self.lex.peek();
            let kw = match tok {
                Tok::Kw(Kw::Start | Kw::T | Kw::O | Kw::R) | Tok::Eof => return Ok(()),
                Tok::Kw(
                    kw @ (Kw::Discount | Kw::Values | Kw::States | Kw::Actions | Kw::Observations),
                ) => kw,
                // Anything else is what stops the preamble, so it is reported where it is,
                // not as a missing `states:` line further on.
                other => {
                    let expected = if after_names {
                        "another name (names start with a letter), the next preamble item \
                         (`discount:`, `values:`, `states:`, `actions:`, `observations:`), or \
                         `start:`, `T:`, `O:`, `R:`"
                    } else {
                        "a preamble item (`discount:`, `values:`, `states:`, `actions:`, \
                         `observations:`), or `start:`, `T:`, `O:`, `R:` after it"
                    };
                    return self.err(
                        pos,
                        SyntaxErrorKind::Expected {
                            expected,
                            found: other.describe(),
                        },
                    );
                }
            };
            let repeated = match kw {
                Kw::Discount => self.discount.is_some(),
                Kw::Values => self.cost.is_some(),
                Kw::States => self.states.is_some(),
                Kw::Actions => self.actions.is_some(),
                _ => self.observations.is_some(),
            };
            self.lex.next_token();
            if repeated {
                return self.err(pos, SyntaxErrorKind::Repeated { what: kw.text() });
            }
            self.expect_colon()?;
            match kw {
                Kw::Discount => {
                    let (value, vpos) = self.number()?;
                    if !(0.0..=1.0).contains(&value) {
                        return self.err(vpos, SyntaxErrorKind::BadDiscount { value });
                    }
                    self.discount = Some(value);
                }
                Kw::Values => match self.lex.next_token() {
                    (Tok::Kw(Kw::Reward), _) => self.cost = Some(false),
                    (Tok::Kw(Kw::Cost), _) => self.cost = Some(true),
                    (t, p) => {
                        return self.err(
                            p,
                            SyntaxErrorKind::Expected {
                                expected: "`reward` or `cost`",
                                found: t.describe(),
                            },
                        );
                    }
                },
                // `states`, `actions` or `observations`, as matched above.
                _ => {
                    let set = self.set(kw.text())?;
                    after_names = matches!(set.names, Names::List(_));
                    match kw {
                        Kw::States => self.states = Some(set),
                        Kw::Actions => self.actions = Some(set),
                        _ => self.observations = Some(set),
                    }
                    continue;
                }
            }
            after_names = false;
        }
    }

    /// `INT` or `NAME+`.
    fn set(&mut self, what: &'static str) -> Result<Set<'a>> {
        match self.lex.next_token() {
            (Tok::Int(text), pos) => {
                // Indices are 32 bits, with u32::MAX kept for the wildcard.
                const MAX: u64 = u32::MAX as u64 - 1;
                let n: usize = match text.parse::<u64>() {
                    Ok(n) if n <= MAX => n as usize,
                    parsed => {
                        return self.err(
                            pos,
                            SyntaxErrorKind::TooMany {
                                set: what,
                                count: text.to_string(),
                                max: MAX,
                                estimate: parsed.map_or(u64::MAX, |n| n.saturating_mul(16)),
                            },
                        );
                    }
                };
                if n == 0 {
                    return self.err(pos, SyntaxErrorKind::EmptySet { set: what });
                }
                if (n as u64).saturating_mul(16) > self.options.max_bytes {
                    return self.err(
                        pos,
                        SyntaxErrorKind::TooLarge {
                            estimate: (n as u64).saturating_mul(16),
                            limit: self.options.max_bytes,
                        },
                    );
                }
                Ok(Set {
                    names: Names::Count(n),
                    lookup: FastMap::default(),
                })
            }
            (Tok::Ident(first), pos) => {
                let mut names = vec![first.to_string()];
                let mut lookup = FastMap::default();
                lookup.insert(first, 0u32);
                let _ = pos;
                while let (Tok::Ident(name), pos) = self.lex.peek() {
                    self.lex.next_token();
                    if lookup.insert(name, names.len() as u32).is_some() {
                        return self.err(
                            pos,
                            SyntaxErrorKind::DuplicateName {
                                set: what,
                                name: name.to_string(),
                            },
                        );
                    }
                    names.push(name.to_string());
                }
                Ok(Set {
                    names: Names::List(names),
                    lookup,
                })
            }
            (t, pos) => self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: "a count or a list of names",
                    found: t.describe(),
                },
            ),
        }
    }

    /// An optionally signed number.
    fn number(&mut self) -> Result<(f64, Pos)> {
        let (mut tok, pos) = self.lex.next_token();
        let mut sign = 1.0;
        if matches!(tok, Tok::Minus | Tok::Plus) {
            if tok == Tok::Minus {
                sign = -1.0;
            }
            tok = self.lex.next_token().0;
        }
        match tok {
            Tok::Int(text) | Tok::Float(text) => Ok((sign * self.value(text, pos)?, pos)),
            t => self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: "a number",
                    found: t.describe(),
                },
            ),
        }
    }

    fn value(&self, text: &str, pos: Pos) -> Result<f64> {
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => self.err(
                pos,
                SyntaxErrorKind::NumberOutOfRange {
                    text: text.to_string(),
                },
            ),
        }
    }

    /// An unsigned number in [0, 1].
    fn prob(&mut self) -> Result<f64> {
        match self.lex.next_token() {
            (Tok::Int(text) | Tok::Float(text), pos) => {
                let v = self.value(text, pos)?;
                if !(0.0..=1.0).contains(&v) {
                    return self.err(
                        pos,
                        SyntaxErrorKind::NotAProbability {
                            value: text.to_string(),
                        },
                    );
                }
                Ok(v)
            }
            (Tok::Minus, pos) => {
                let text = match self.lex.peek().0 {
                    Tok::Int(t) | Tok::Float(t) => format!("-{t}"),
                    _ => "-".to_string(),
                };
                self.err(pos, SyntaxErrorKind::NotAProbability { value: text })
            }
            (t, pos) => self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: "a probability",
                    found: t.describe(),
                },
            ),
        }
    }

    /// Reads probabilities while numbers follow, handing each to `f` with its index; checks
    /// that there are exactly `expected`.
    fn probs(
        &mut self,
        what: &'static str,
        expected: usize,
        mut f: impl FnMut(usize, f64),
    ) -> Result<()> {
        let mut k = 0;
        loop {
            let (tok, pos) = self.lex.peek();
            if !(tok.is_number() || tok == Tok::Minus) {
                if k != expected && matches!(tok, Tok::Ident(_) | Tok::Bad(_)) {
                    // A name inside a matrix (`NaN`, a typo) is the real problem.
                    return self.err(
                        pos,
                        SyntaxErrorKind::Expected {
                            expected: "a probability",
                            found: tok.describe(),
                        },
                    );
                }
                if k != expected {
                    return self.err(
                        pos,
                        SyntaxErrorKind::EntryCount {
                            what,
                            expected,
                            found: k.to_string(),
                        },
                    );
                }
                return Ok(());
            }
            if k == expected {
                return self.err(
                    pos,
                    SyntaxErrorKind::EntryCount {
                        what,
                        expected,
                        found: format!("more than {expected}"),
                    },
                );
            }
            let p = self.prob()?;
            f(k, p);
            k += 1;
        }
    }

    /// Like [`Parser::probs`] for signed numbers.
    fn numbers(
        &mut self,
        what: &'static str,
        expected: usize,
        mut f: impl FnMut(usize, f64),
    ) -> Result<()> {
        let mut k = 0;
        loop {
            let (tok, pos) = self.lex.peek();
            if !(tok.is_number() || matches!(tok, Tok::Minus | Tok::Plus)) {
                if k != expected && matches!(tok, Tok::Ident(_) | Tok::Bad(_)) {
                    return self.err(
                        pos,
                        SyntaxErrorKind::Expected {
                            expected: "a number",
                            found: tok.describe(),
                        },
                    );
                }
                if k != expected {
                    return self.err(
                        pos,
                        SyntaxErrorKind::EntryCount {
                            what,
                            expected,
                            found: k.to_string(),
                        },
                    );
                }
                return Ok(());
            }
            if k == expected {
                return self.err(
                    pos,
                    SyntaxErrorKind::EntryCount {
                        what,
                        expected,
                        found: format!("more than {expected}"),
                    },
                );
            }
            let (v, _) = self.number()?;
            f(k, v);
            k += 1;
        }
    }

    /// A member of a set: index, name or `*` (when `wild` allows it).
    fn member(&mut self, which: Which) -> Result<Pat> {
        let (tok, pos) = self.lex.next_token();
        let set = match which {
            Which::State => self.states.as_ref(),
            Which::Action => self.actions.as_ref(),
            Which::Observation => self.observations.as_ref(),
        }
        .expect("the preamble declared every set");
        let what = which.name();
        match tok {
            Tok::Star => Ok(Pat(WILD)),
            Tok::Int(text) => match text.parse::<usize>() {
                Ok(i) if i < set.len() => Ok(Pat(i as u32)),
                _ => self.err(
                    pos,
                    SyntaxErrorKind::IndexOutOfRange {
                        set: what,
                        index: text.to_string(),
                        count: set.len(),
                    },
                ),
            },
            Tok::Ident(name) => match set.lookup.get(name) {
                Some(&i) => Ok(Pat(i)),
                None => self.err(
                    pos,
                    SyntaxErrorKind::UnknownName {
                        set: what,
                        name: name.to_string(),
                    },
                ),
            },
            t => self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: which.expected(),
                    found: t.describe(),
                },
            ),
        }
    }

    fn start(&mut self, t: &mut Tables) -> Result<()> {
        let (_, keyword) = self.lex.next_token(); // `start`
        t.start_at = Some(keyword.at());
        let n_s = t.n_s;
        match self.lex.next_token() {
            (Tok::Colon, _) => match self.lex.peek() {
                (Tok::Kw(Kw::Uniform), _) => {
                    self.lex.next_token();
                }
                (Tok::Kw(Kw::Reset), pos) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::NotAllowed {
                            what: "reset",
                            context: "`start:`",
                        },
                    );
                }
                (Tok::Ident(_), _) => {
                    let Pat(s) = self.member(Which::State)?;
                    t.start = vec![0.0; n_s];
                    t.start[s as usize] = 1.0;
                }
                (tok, pos) if tok.is_number() => {
                    let _ = pos;
                    let mut start = vec![0.0; n_s];
                    self.probs("the start distribution", n_s, |k, p| start[k] = p)?;
                    t.start = start;
                }
                (tok, pos) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::Expected {
                            expected: "`uniform`, a state name or a probability for every state",
                            found: tok.describe(),
                        },
                    );
                }
            },
            (Tok::Kw(kw @ (Kw::Include | Kw::Exclude)), _) => {
                self.expect_colon()?;
                let include = kw == Kw::Include;
                let mut mark = vec![!include; n_s];
                let mut any = false;
                loop {
                    let (tok, pos) = self.lex.peek();
                    if !matches!(tok, Tok::Int(_) | Tok::Ident(_) | Tok::Star) {
                        if !any {
                            return self.err(
                                pos,
                                SyntaxErrorKind::Expected {
                                    expected: "a state",
                                    found: tok.describe(),
                                },
                            );
                        }
                        break;
                    }
                    any = true;
                    let pat = self.member(Which::State)?;
                    for s in pat.range(n_s) {
                        mark[s] = include;
                    }
                }
                let count = mark.iter().filter(|&&m| m).count();
                if count == 0 {
                    let pos = self.lex.peek().1;
                    return self.err(pos, SyntaxErrorKind::EmptyStart);
                }
                let p = 1.0 / count as f64;
                t.start = mark.iter().map(|&m| if m { p } else { 0.0 }).collect();
            }
            (tok, pos) => {
                return self.err(
                    pos,
                    SyntaxErrorKind::Expected {
                        expected: "`:`, `include` or `exclude`",
                        found: tok.describe(),
                    },
                );
            }
        }
        Ok(())
    }

    /// Refuses a statement that would add more entries than the memory limit allows.
    fn budget(&self, t: &mut Tables, entries: u64, pos: Pos) -> Result<()> {
        t.entries = t.entries.saturating_add(entries);
        if t.entries > t.max_entries {
            return self.err(
                pos,
                SyntaxErrorKind::TooLarge {
                    estimate: t.entries.saturating_mul(24),
                    limit: self.options.max_bytes,
                },
            );
        }
        Ok(())
    }

    /// A `T:` or an `O:` statement, after its keyword: the two conditional tables share
    /// one grammar (an action, then a row, a matrix or one entry), differing in their
    /// columns and in the keywords each allows.
    fn conditional(&mut self, t: &mut Tables, table: Cond) -> Result<()> {
        self.expect_colon()?;
        let (n_s, n_a) = (t.n_s, t.n_a);
        let n_c = table.columns(t);
        t.statements(table).next_statement();
        if table == Cond::Observation {
            t.any_observation = true;
        }
        let a = self.member(Which::Action)?;
        let (tok, pos) = self.lex.peek();
        if tok == Tok::Colon {
            self.lex.next_token();
            // The state of the row: s for T, s' for O.
            let s = self.member(Which::State)?;
            let (tok, pos) = self.lex.peek();
            let rows = a.count(n_a) * s.count(n_s);
            let each_row = |t: &mut Tables, f: &mut dyn FnMut(&mut RowEntries, usize)| {
                let entries = &mut t.statements(table).entries;
                for a in a.range(n_a) {
                    for s in s.range(n_s) {
                        f(entries, s * n_a + a);
                    }
                }
            };
            match tok {
                Tok::Colon => {
                    self.lex.next_token();
                    let c = self.member(table.column_set())?;
                    let p = self.prob()?;
                    self.budget(t, rows.saturating_mul(c.count(n_c)) as u64, pos)?;
                    each_row(t, &mut |e, row| {
                        for c in c.range(n_c) {
                            e.set(row, c as u32, p);
                        }
                    });
                }
                Tok::Kw(Kw::Uniform) => {
                    self.lex.next_token();
                    self.budget(t, rows.saturating_mul(n_c) as u64, pos)?;
                    let p = 1.0 / n_c as f64;
                    each_row(t, &mut |e, row| {
                        e.clear_row(row);
                        for c in 0..n_c {
                            e.set(row, c as u32, p);
                        }
                    });
                }
                Tok::Kw(Kw::Reset) if table == Cond::Transition => {
                    self.lex.next_token();
                    let support = t.start.iter().filter(|&&p| p > 0.0).count();
                    self.budget(t, rows.saturating_mul(support) as u64, pos)?;
                    let start = std::mem::take(&mut t.start);
                    each_row(t, &mut |e, row| {
                        e.clear_row(row);
                        for (n, &p) in start.iter().enumerate() {
                            if p > 0.0 {
                                e.set(row, n as u32, p);
                            }
                        }
                    });
                    t.start = start;
                }
                Tok::Kw(k @ (Kw::Reset | Kw::Identity)) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::NotAllowed {
                            what: k.text(),
                            context: table.row_context(),
                        },
                    );
                }
                _ => {
                    self.budget(t, rows.saturating_mul(n_c) as u64, pos)?;
                    let entries = &mut t.statements(table).entries;
                    self.probs(table.row_word(), n_c, |k, p| {
                        for a in a.range(n_a) {
                            for s in s.range(n_s) {
                                if k == 0 {
                                    entries.clear_row(s * n_a + a);
                                }
                                entries.set(s * n_a + a, k as u32, p);
                            }
                        }
                    })?;
                }
            }
        } else {
            let actions = a.count(n_a);
            match tok {
                Tok::Kw(Kw::Identity) if table == Cond::Transition => {
                    self.lex.next_token();
                    self.budget(t, actions.saturating_mul(n_s) as u64, pos)?;
                    let e = &mut t.statements(table).entries;
                    for a in a.range(n_a) {
                        for s in 0..n_s {
                            e.clear_row(s * n_a + a);
                            e.set(s * n_a + a, s as u32, 1.0);
                        }
                    }
                }
                Tok::Kw(Kw::Uniform) => {
                    self.lex.next_token();
                    self.budget(
                        t,
                        actions.saturating_mul(n_s).saturating_mul(n_c) as u64,
                        pos,
                    )?;
                    let p = 1.0 / n_c as f64;
                    let e = &mut t.statements(table).entries;
                    for a in a.range(n_a) {
                        for s in 0..n_s {
                            e.clear_row(s * n_a + a);
                            for c in 0..n_c {
                                e.set(s * n_a + a, c as u32, p);
                            }
                        }
                    }
                }
                Tok::Kw(k @ (Kw::Reset | Kw::Identity)) => {
                    return self.err(
                        pos,
                        SyntaxErrorKind::NotAllowed {
                            what: k.text(),
                            context: table.matrix_context(),
                        },
                    );
                }
                _ => {
                    self.budget(
                        t,
                        actions.saturating_mul(n_s).saturating_mul(n_c) as u64,
                        pos,
                    )?;
                    let entries = &mut t.statements(table).entries;
                    self.probs(table.matrix_word(), n_s.saturating_mul(n_c), |k, p| {
                        let (s, c) = (k / n_c, k % n_c);
                        for a in a.range(n_a) {
                            if c == 0 {
                                entries.clear_row(s * n_a + a);
                            }
                            entries.set(s * n_a + a, c as u32, p);
                        }
                    })?;
                }
            }
        }
        Ok(())
    }

    fn reward(&mut self, t: &mut Tables) -> Result<()> {
        self.expect_colon()?;
        let (n_s, n_z) = (t.n_s, t.n_z);
        t.reward_seq += 1;
        let seq = t.reward_seq;
        let a = self.member(Which::Action)?;
        let (tok, pos) = self.lex.peek();
        if tok != Tok::Colon {
            if tok.is_number() || matches!(tok, Tok::Minus | Tok::Plus) {
                return self.err(
                    pos,
                    SyntaxErrorKind::NotAllowed {
                        what: "R: action <matrix>",
                        context: "a POMDP file (it is the MDP form; write `R: a : s : s' : o value`)",
                    },
                );
            }
            return self.err(
                pos,
                SyntaxErrorKind::Expected {
                    expected: "`:`",
                    found: tok.describe(),
                },
            );
        }
        self.lex.next_token();
        let s = self.member(Which::State)?;
        let (tok, pos) = self.lex.peek();
        let put = |t: &mut Tables, next: u32, z: u32, v: f64| {
            t.rewards
                .entry([a.0, s.0])
                .or_default()
                .insert([next, z], (seq, v));
            if next != WILD || z != WILD {
                t.reward_detail.insert([a.0, s.0], seq);
            }
        };
        if tok == Tok::Colon {
            self.lex.next_token();
            let next = self.member(Which::State)?;
            let (tok, _) = self.lex.peek();
            if tok == Tok::Colon {
                self.lex.next_token();
                let z = self.member(Which::Observation)?;
                let (v, _) = self.number()?;
                self.budget(t, 1, pos)?;
                put(t, next.0, z.0, v);
            } else {
                self.budget(t, n_z as u64, pos)?;
                let mut values = Vec::with_capacity(n_z);
                self.numbers("a reward row (one value per observation)", n_z, |_, v| {
                    values.push(v)
                })?;
                for (z, v) in values.into_iter().enumerate() {
                    put(t, next.0, z as u32, v);
                }
            }
        } else {
            self.budget(t, n_s.saturating_mul(n_z) as u64, pos)?;
            let mut values = Vec::new();
            self.numbers(
                "a reward matrix (one row per next state, one value per observation)",
                n_s.saturating_mul(n_z),
                |_, v| values.push(v),
            )?;
            for (k, v) in values.into_iter().enumerate() {
                put(t, (k / n_z) as u32, (k % n_z) as u32, v);
            }
        }
        Ok(())
    }

    fn err_at<T>(&self, at: usize, kind: SyntaxErrorKind) -> Result<T> {
        let (line, column) = line_col(self.src, at);
        Err(ParseError::Syntax { line, column, kind })
    }

    /// Refuses the first row of a conditional table that does not sum to 1, at the
    /// statement that gave it last (or at the end of the file when none gives it), before
    /// the model checks it without knowing where it was written.
    fn check_sums(
        &self,
        st: &Statements,
        rows: &SparseRows,
        table: Cond,
        n_a: usize,
    ) -> Result<()> {
        let Some((row, sum)) = first_bad_row(rows) else {
            return Ok(());
        };
        let states = &self.states.as_ref().expect("checked").names;
        let actions = &self.actions.as_ref().expect("checked").names;
        let (state, action) = (states.name(row / n_a), actions.name(row % n_a));
        let place = match table {
            Cond::Transition => Place::Transition {
                state,
                action,
                next: None,
            },
            Cond::Observation => Place::Observation {
                next: state,
                action,
                observation: None,
            },
        };
        let (at, given) = match st.entries.last_statement(row) {
            // Statement numbers start at 2 (the first `next_statement` of a table).
            Some(seq) => (self.statement_at(table, seq.saturating_sub(1)), true),
            None => (self.src.len(), false),
        };
        self.err_at(at, SyntaxErrorKind::RowSum { place, sum, given })
    }

    /// The byte offset of the `n`-th (from 1) statement of `table` in the file: the `n`-th
    /// `T` (or `O`) keyword, which only starts statements.
    fn statement_at(&self, table: Cond, n: u32) -> usize {
        let keyword = match table {
            Cond::Transition => Kw::T,
            Cond::Observation => Kw::O,
        };
        let mut lex = Lexer::new(self.src);
        let mut seen = 0;
        loop {
            match lex.next_token() {
                (Tok::Eof, pos) => return pos.at(),
                (Tok::Kw(k), pos) if k == keyword => {
                    seen += 1;
                    if seen == n {
                        return pos.at();
                    }
                }
                _ => {}
            }
        }
    }

    fn finish(self, t: Tables) -> Result<Momdp> {
        let Tables {
            n_s,
            n_a,
            n_z,
            start,
            trans,
            obs,
            start_at,
            any_observation,
            rewards,
            reward_detail,
            ..
        } = t;
        let mut trans = trans;
        let transitions = trans.entries.sorted_rows();
        self.check_sums(&trans, &transitions, Cond::Transition, n_a)?;
        // The entries are no longer needed: free them before the model is built.
        drop(trans);
        // With a single observation and no `O:` line, the observation is certain: the rows
        // can only be [1], so they need not be spelled out.
        let observation_rows = if n_z == 1 && !any_observation {
            crate::model::SparseRows::new()
        } else {
            let mut obs = obs;
            let rows = obs.entries.sorted_rows();
            self.check_sums(&obs, &rows, Cond::Observation, n_a)?;
            drop(obs);
            rows
        };
        if let Some(at) = start_at {
            let sum = start.iter().fold(0.0, |acc, &p| acc + p);
            if (sum - 1.0).abs() > ROW_TOLERANCE {
                return self.err_at(
                    at,
                    SyntaxErrorKind::RowSum {
                        place: Place::Initial { state: None },
                        sum,
                        given: true,
                    },
                );
            }
        }
        let initial: Vec<(u32, f64)> = start
            .iter()
            .enumerate()
            .filter(|(_, p)| **p != 0.0)
            .map(|(s, &p)| (s as u32, p))
            .collect();
        let mut model = Momdp::from_parts(MomdpParts {
            discount: self.discount.expect("checked after the preamble"),
            states: self.states.expect("checked").names,
            actions: self.actions.expect("checked").names,
            observations: self.observations.expect("checked").names,
            observed: Names::Count(1),
            observed_start: vec![0, n_s],
            transitions,
            observation_rows,
            rewards: vec![0.0; n_s * n_a],
            initial,
        })?;
        let sign = if self.cost == Some(true) { -1.0 } else { 1.0 };
        let r = collapse_rewards(&model, &rewards, &reward_detail);
        model.replace_rewards(r.into_iter().map(|v| sign * v).collect())?;
        Ok(model)
    }
}

/// R(s, a) from the reward rules; see the module documentation.
fn collapse_rewards(
    model: &Momdp,
    rules: &RewardRules,
    detail: &FastMap<[u32; 2], u32>,
) -> Vec<f64> {
    let (n_s, n_a) = (model.num_states(), model.num_actions());
    let mut out = vec![0.0; n_s * n_a];
    if rules.is_empty() {
        return out;
    }
    let mut heads: Vec<&FastMap<[u32; 2], (u32, f64)>> = Vec::with_capacity(4);
    for s in 0..n_s {
        for a in 0..n_a {
            let keys = [
                [a as u32, s as u32],
                [a as u32, WILD],
                [WILD, s as u32],
                [WILD, WILD],
            ];
            heads.clear();
            heads.extend(keys.iter().filter_map(|k| rules.get(k)));
            let full = heads
                .iter()
                .filter_map(|h| h.get(&[WILD, WILD]).copied())
                .max_by_key(|&(seq, _)| seq);
            let detailed = keys.iter().filter_map(|k| detail.get(k).copied()).max();
            let value = match (full, detailed) {
                (None, None) => 0.0,
                (Some((_, v)), None) => v,
                (Some((fs, v)), Some(ds)) if fs > ds => v,
                _ => {
                    let (next, probs) = model.successors(s, a);
                    let mut total = 0.0;
                    for (&n, &p) in next.iter().zip(probs) {
                        let (zs, pz) = model.observations_after(n as usize, a);
                        for (&z, &q) in zs.iter().zip(pz) {
                            let mut best: Option<(u32, f64)> = None;
                            for h in &heads {
                                for tail in [[n, z], [n, WILD], [WILD, z], [WILD, WILD]] {
                                    if let Some(&r) = h.get(&tail)
                                        && best.is_none_or(|b| r.0 > b.0)
                                    {
                                        best = Some(r);
                                    }
                                }
                            }
                            if let Some((_, v)) = best {
                                total += p * q * v;
                            }
                        }
                    }
                    total
                }
            };
            out[s * n_a + a] = value;
        }
    }
    out
}

/// Reward rules by (a, s) pattern, then (s', o) pattern: (statement number, value).
type RewardRules = FastMap<[u32; 2], FastMap<[u32; 2], (u32, f64)>>;

#[derive(Clone, Copy)]
enum Which {
    State,
    Action,
    Observation,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::State => "state",
            Which::Action => "action",
            Which::Observation => "observation",
        }
    }
    fn expected(self) -> &'static str {
        match self {
            Which::State => "a state (index, name or `*`)",
            Which::Action => "an action (index, name or `*`)",
            Which::Observation => "an observation (index, name or `*`)",
        }
    }
}
