//! Reading SARSOP's older plane format, `MaxPlanesLowerBoundWithObservedState` (see the
//! module documentation of [`super`] for the layout and for how a plane that leaves entries
//! out is read).
//!
//! The text is read in one pass with the record's schema in hand (no tree is built): `#`
//! starts a comment that runs to the end of the line; a record is `{ key => value, ... }`
//! with keys of one or more words (`observed state val`); values are numbers, quoted
//! strings, lists `[ ... ]` and records; commas between items may be left out.

use crate::format::position::line_col;
use crate::model::Momdp;
use crate::policy::AlphaVectors;

use super::error::{Res, SarsopPolicyError, SarsopPolicyErrorKind as K};
use super::shape::{PerObserved, collect, vector_length};

/// Reads the planes of `src` for `model`, within `limit` bytes.
pub(super) fn read(src: &str, model: &Momdp, limit: u64) -> Res<AlphaVectors> {
    let mut r = Reader {
        lex: Lexer { src, pos: 0 },
        model,
        limit,
    };
    r.policy()
}

/// A token and the byte offset where it starts.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Tok<'a> {
    Open,
    Close,
    OpenList,
    CloseList,
    Comma,
    Arrow,
    Str(&'a str),
    Num(&'a str),
    Word(&'a str),
    Bad(char),
    Eof,
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match self {
            Tok::Open => "`{`".into(),
            Tok::Close => "`}`".into(),
            Tok::OpenList => "`[`".into(),
            Tok::CloseList => "`]`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Arrow => "`=>`".into(),
            Tok::Str(s) => format!("the string \"{s}\""),
            Tok::Num(s) => format!("the number `{s}`"),
            Tok::Word(s) => format!("`{s}`"),
            Tok::Bad(c) => format!("the character {c:?}"),
            Tok::Eof => "the end of the file".into(),
        }
    }
}

struct Lexer<'a> {
    src: &'a str,
    pos: usize,
}

impl<'a> Lexer<'a> {
    fn skip_space(&mut self) {
        let bytes = self.src.as_bytes();
        loop {
            while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.src[self.pos..].starts_with('\u{feff}') {
                self.pos += 3;
                continue;
            }
            if self.pos < bytes.len() && bytes[self.pos] == b'#' {
                while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            return;
        }
    }

    fn next(&mut self) -> (Tok<'a>, usize) {
        self.skip_space();
        let bytes = self.src.as_bytes();
        let start = self.pos;
        let Some(&b) = bytes.get(start) else {
            return (Tok::Eof, start);
        };
        let single = |t| (t, start);
        self.pos += 1;
        match b {
            b'{' => single(Tok::Open),
            b'}' => single(Tok::Close),
            b'[' => single(Tok::OpenList),
            b']' => single(Tok::CloseList),
            b',' => single(Tok::Comma),
            b'=' if bytes.get(self.pos) == Some(&b'>') => {
                self.pos += 1;
                single(Tok::Arrow)
            }
            b'"' => match self.src[self.pos..].find(['"', '\n']) {
                Some(len) if bytes[self.pos + len] == b'"' => {
                    let s = &self.src[self.pos..self.pos + len];
                    self.pos += len + 1;
                    (Tok::Str(s), start)
                }
                _ => {
                    self.pos = start;
                    self.pos += 1;
                    (Tok::Bad('"'), start)
                }
            },
            b'-' | b'+' | b'.' | b'0'..=b'9' => {
                while self.pos < bytes.len()
                    && (bytes[self.pos].is_ascii_alphanumeric()
                        || matches!(bytes[self.pos], b'.' | b'-' | b'+'))
                {
                    self.pos += 1;
                }
                (Tok::Num(&self.src[start..self.pos]), start)
            }
            b if b.is_ascii_alphabetic() || b == b'_' => {
                while self.pos < bytes.len()
                    && (bytes[self.pos].is_ascii_alphanumeric() || bytes[self.pos] == b'_')
                {
                    self.pos += 1;
                }
                (Tok::Word(&self.src[start..self.pos]), start)
            }
            _ => {
                let c = self.src[start..].chars().next().expect("not at the end");
                self.pos = start + c.len_utf8();
                (Tok::Bad(c), start)
            }
        }
    }

    fn peek(&mut self) -> (Tok<'a>, usize) {
        let saved = self.pos;
        let t = self.next();
        self.pos = saved;
        t
    }
}

/// The keys of the two records.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Key {
    PolicyType,
    NumPlanes,
    Planes,
    Action,
    Observed,
    NumEntries,
    Entries,
}

impl Key {
    fn name(self) -> &'static str {
        match self {
            Key::PolicyType => "policyType",
            Key::NumPlanes => "numPlanes",
            Key::Planes => "planes",
            Key::Action => "action",
            Key::Observed => "observed state val",
            Key::NumEntries => "numEntries",
            Key::Entries => "entries",
        }
    }
}

struct Reader<'a, 'm> {
    lex: Lexer<'a>,
    model: &'m Momdp,
    limit: u64,
}

/// One plane as read.
struct Plane {
    action: Option<(u64, usize)>,
    observed: Option<(u64, usize)>,
    num_entries: Option<(u64, usize)>,
    entries: Option<Vec<(u64, f64, usize)>>,
}

impl<'a> Reader<'a, '_> {
    fn err<T>(&self, pos: usize, kind: K) -> Res<T> {
        let (line, column) = line_col(self.lex.src, pos);
        Err(SarsopPolicyError { line, column, kind })
    }

    fn expect(&mut self, tok: Tok<'static>, expected: &'static str) -> Res<usize> {
        let (t, pos) = self.lex.next();
        if t != tok {
            return self.err(
                pos,
                K::PlaneSyntax {
                    expected,
                    found: t.describe(),
                },
            );
        }
        Ok(pos)
    }

    /// The next key of a record (`None` at its `}`), with its `=>` read.
    fn key(&mut self, keys: &[Key], record: &'static str) -> Res<Option<(Key, usize)>> {
        let (t, pos) = self.lex.next();
        let mut words = match t {
            Tok::Close => return Ok(None),
            Tok::Word(w) => vec![w],
            t => {
                return self.err(
                    pos,
                    K::PlaneSyntax {
                        expected: "a key or `}`",
                        found: t.describe(),
                    },
                );
            }
        };
        while let (Tok::Word(w), _) = self.lex.peek() {
            self.lex.next();
            words.push(w);
        }
        let name = words.join(" ");
        self.expect(Tok::Arrow, "`=>` after the key")?;
        match keys.iter().find(|k| k.name() == name) {
            Some(&k) => Ok(Some((k, pos))),
            None => self.err(
                pos,
                K::PlaneKey {
                    key: name,
                    problem: record,
                },
            ),
        }
    }

    /// A `,` between items, which may be left out.
    fn comma(&mut self) {
        if self.lex.peek().0 == Tok::Comma {
            self.lex.next();
        }
    }

    fn whole(&mut self) -> Res<(u64, usize)> {
        let (t, pos) = self.lex.next();
        match t {
            Tok::Num(s) if !s.starts_with('+') => match s.parse::<u64>() {
                Ok(n) => Ok((n, pos)),
                Err(_) => self.err(
                    pos,
                    K::PlaneSyntax {
                        expected: "a whole number",
                        found: t.describe(),
                    },
                ),
            },
            t => self.err(
                pos,
                K::PlaneSyntax {
                    expected: "a whole number",
                    found: t.describe(),
                },
            ),
        }
    }

    fn finite(&mut self) -> Res<(f64, usize)> {
        let (t, pos) = self.lex.next();
        let Tok::Num(s) = t else {
            return self.err(
                pos,
                K::PlaneSyntax {
                    expected: "a number",
                    found: t.describe(),
                },
            );
        };
        match crate::format::xml::finite_number(s) {
            Ok(v) => Ok((v, pos)),
            Err(kind) => self.err(pos, kind.into()),
        }
    }

    fn repeated<T>(&self, key: Key, pos: usize) -> Res<T> {
        self.err(
            pos,
            K::PlaneKey {
                key: key.name().to_string(),
                problem: "given twice",
            },
        )
    }

    fn policy(&mut self) -> Res<AlphaVectors> {
        let open = self.expect(Tok::Open, "`{`, the start of the policy")?;
        let mut policy_type = false;
        let mut declared: Option<(u64, usize)> = None;
        let mut per_x: Option<(Vec<PerObserved>, usize, usize)> = None;
        const KEYS: [Key; 3] = [Key::PolicyType, Key::NumPlanes, Key::Planes];
        while let Some((key, pos)) = self.key(&KEYS, "not a key of the policy record")? {
            match key {
                Key::PolicyType => {
                    if policy_type {
                        return self.repeated(key, pos);
                    }
                    let (t, tpos) = self.lex.next();
                    match t {
                        Tok::Str("MaxPlanesLowerBoundWithObservedState") => policy_type = true,
                        Tok::Str(s) => {
                            return self.err(
                                tpos,
                                K::PlaneType {
                                    found: s.to_string(),
                                },
                            );
                        }
                        t => {
                            return self.err(
                                tpos,
                                K::PlaneSyntax {
                                    expected: "the policy type, a quoted string",
                                    found: t.describe(),
                                },
                            );
                        }
                    }
                }
                Key::NumPlanes => {
                    if declared.is_some() {
                        return self.repeated(key, pos);
                    }
                    declared = Some(self.whole()?);
                }
                _ => {
                    if per_x.is_some() {
                        return self.repeated(key, pos);
                    }
                    per_x = Some(self.planes()?);
                }
            }
            self.comma();
        }
        let (t, pos) = self.lex.next();
        if t != Tok::Eof {
            return self.err(
                pos,
                K::PlaneSyntax {
                    expected: "the end of the file after the policy's `}`",
                    found: t.describe(),
                },
            );
        }
        let missing = |r: &Self, key: Key| {
            r.err(
                open,
                K::PlaneMissing {
                    key: key.name(),
                    inside: "the policy record",
                },
            )
        };
        if !policy_type {
            return missing(self, Key::PolicyType);
        }
        let Some((per_x, found, end)) = per_x else {
            return missing(self, Key::Planes);
        };
        if let Some((declared, dpos)) = declared
            && declared != found as u64
        {
            return self.err(
                dpos,
                K::PlaneCount {
                    what: "numPlanes",
                    declared,
                    found,
                },
            );
        }
        if let Some(x) = per_x.iter().position(|v| v.actions.is_empty()) {
            return self.err(
                end,
                K::NoVectors {
                    observed: x,
                    name: self.model.observed().name(x),
                },
            );
        }
        Ok(collect(self.model, &per_x))
    }

    /// The list of planes: the vectors by observed part, their number, and the position of
    /// the list's `]`.
    fn planes(&mut self) -> Res<(Vec<PerObserved>, usize, usize)> {
        self.expect(Tok::OpenList, "`[`, the start of the list of planes")?;
        let model = self.model;
        let mut per_x: Vec<PerObserved> = (0..model.num_observed())
            .map(|_| PerObserved::default())
            .collect();
        let mut found = 0;
        let mut used = 0u64;
        let lower = lowest_value(model);
        loop {
            let (t, pos) = self.lex.next();
            match t {
                Tok::CloseList => return Ok((per_x, found, pos)),
                Tok::Open => {}
                t => {
                    return self.err(
                        pos,
                        K::PlaneSyntax {
                            expected: "a plane `{` or the list's `]`",
                            found: t.describe(),
                        },
                    );
                }
            }
            let plane = self.plane()?;
            let (x, a) = self.check(&plane, pos)?;
            let len = model.hidden_len(x);
            used = used.saturating_add(len as u64 * 8 + 4);
            if used > self.limit {
                return self.err(
                    pos,
                    K::TooLarge {
                        estimate: used,
                        limit: self.limit,
                    },
                );
            }
            let entries = plane.entries.expect("checked");
            let mut row = vec![f64::NAN; len];
            let width = vector_length(model);
            for &(i, v, ipos) in &entries {
                if i >= width as u64 {
                    return self.err(
                        ipos,
                        K::IndexOutOfRange {
                            index: i,
                            len: width,
                        },
                    );
                }
                // Entries past hidden_len(x) belong to padding states: dropped.
                if let Some(slot) = row.get_mut(i as usize) {
                    if !slot.is_nan() {
                        return self.err(ipos, K::DuplicateEntry { index: i });
                    }
                    *slot = v;
                }
            }
            if row.iter().any(|v| v.is_nan()) {
                let Some(lower) = lower else {
                    return self.err(pos, K::PartialPlane);
                };
                for v in row.iter_mut().filter(|v| v.is_nan()) {
                    *v = lower;
                }
            }
            per_x[x].actions.push(a as u32);
            per_x[x].values.extend_from_slice(&row);
            found += 1;
            self.comma();
        }
    }

    /// One plane's record, after its `{`.
    fn plane(&mut self) -> Res<Plane> {
        let mut p = Plane {
            action: None,
            observed: None,
            num_entries: None,
            entries: None,
        };
        const KEYS: [Key; 4] = [Key::Action, Key::Observed, Key::NumEntries, Key::Entries];
        while let Some((key, pos)) = self.key(&KEYS, "not a key of a plane")? {
            let slot = match key {
                Key::Action => &mut p.action,
                Key::Observed => &mut p.observed,
                Key::NumEntries => &mut p.num_entries,
                _ => {
                    if p.entries.is_some() {
                        return self.repeated(key, pos);
                    }
                    p.entries = Some(self.entries()?);
                    self.comma();
                    continue;
                }
            };
            if slot.is_some() {
                return self.repeated(key, pos);
            }
            let value = self.whole()?;
            match key {
                Key::Action => p.action = Some(value),
                Key::Observed => p.observed = Some(value),
                _ => p.num_entries = Some(value),
            }
            self.comma();
        }
        Ok(p)
    }

    /// `[ index, value, index, value, ... ]`.
    fn entries(&mut self) -> Res<Vec<(u64, f64, usize)>> {
        self.expect(Tok::OpenList, "`[`, the start of the entries")?;
        let mut out = Vec::new();
        loop {
            if let (Tok::CloseList, _) = self.lex.peek() {
                self.lex.next();
                return Ok(out);
            }
            let (i, ipos) = self.whole()?;
            self.comma();
            let (v, _) = self.finite()?;
            self.comma();
            out.push((i, v, ipos));
        }
    }

    /// A plane's observed part and action, checked against the model.
    fn check(&self, p: &Plane, pos: usize) -> Res<(usize, u64)> {
        let missing = |key: Key| {
            self.err(
                pos,
                K::PlaneMissing {
                    key: key.name(),
                    inside: "this plane",
                },
            )
        };
        let Some((a, apos)) = p.action else {
            return missing(Key::Action);
        };
        let Some((x, xpos)) = p.observed else {
            return missing(Key::Observed);
        };
        let Some(entries) = &p.entries else {
            return missing(Key::Entries);
        };
        let (n_x, n_a) = (self.model.num_observed(), self.model.num_actions());
        if a >= n_a as u64 {
            return self.err(
                apos,
                K::ActionOutOfRange {
                    action: a,
                    count: n_a,
                },
            );
        }
        if x >= n_x as u64 {
            return self.err(
                xpos,
                K::ObservedOutOfRange {
                    key: "observed state val",
                    value: x,
                    count: n_x,
                },
            );
        }
        if let Some((declared, npos)) = p.num_entries
            && declared != entries.len() as u64
        {
            return self.err(
                npos,
                K::PlaneCount {
                    what: "numEntries",
                    declared,
                    found: entries.len(),
                },
            );
        }
        Ok((x as usize, a))
    }
}

/// The lowest value any plan can have in `model`, `min R / (1 − γ)` (every step earns at
/// least min R), or `None` when γ = 1.
fn lowest_value(model: &Momdp) -> Option<f64> {
    let gamma = model.discount();
    if gamma >= 1.0 {
        return None;
    }
    let min_r = (0..model.num_states())
        .flat_map(|s| (0..model.num_actions()).map(move |a| (s, a)))
        .map(|(s, a)| model.reward(s, a))
        .fold(f64::INFINITY, f64::min);
    Some(min_r / (1.0 - gamma))
}
