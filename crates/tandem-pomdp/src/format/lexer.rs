//! The tokens of Cassandra's `.pomdp` format (the lexer of pomdp-solve's `scanner.l`).
//!
//! Whitespace, including newlines, only separates tokens; `#` starts a comment that runs to
//! the end of the line. A number is an unsigned integer (`12`) or real (`1.`, `0.5`, `1e-3`,
//! `2.5E+2`); signs are tokens of their own. An identifier is a letter followed by letters,
//! digits, `-` and `_`; sixteen identifiers are keywords.

/// A keyword of the format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kw {
    Discount,
    Values,
    States,
    Actions,
    Observations,
    T,
    O,
    R,
    Uniform,
    Identity,
    Reward,
    Cost,
    Start,
    Include,
    Exclude,
    Reset,
}

impl Kw {
    fn from_ident(s: &[u8]) -> Option<Kw> {
        Some(match s {
            b"discount" => Kw::Discount,
            b"values" => Kw::Values,
            b"states" => Kw::States,
            b"actions" => Kw::Actions,
            b"observations" => Kw::Observations,
            b"T" => Kw::T,
            b"O" => Kw::O,
            b"R" => Kw::R,
            b"uniform" => Kw::Uniform,
            b"identity" => Kw::Identity,
            b"reward" => Kw::Reward,
            b"cost" => Kw::Cost,
            b"start" => Kw::Start,
            b"include" => Kw::Include,
            b"exclude" => Kw::Exclude,
            b"reset" => Kw::Reset,
            _ => return None,
        })
    }

    /// The keyword as written in a file.
    pub(crate) fn text(self) -> &'static str {
        match self {
            Kw::Discount => "discount",
            Kw::Values => "values",
            Kw::States => "states",
            Kw::Actions => "actions",
            Kw::Observations => "observations",
            Kw::T => "T",
            Kw::O => "O",
            Kw::R => "R",
            Kw::Uniform => "uniform",
            Kw::Identity => "identity",
            Kw::Reward => "reward",
            Kw::Cost => "cost",
            Kw::Start => "start",
            Kw::Include => "include",
            Kw::Exclude => "exclude",
            Kw::Reset => "reset",
        }
    }

    /// Whether `s` is a keyword (and so cannot be a name).
    pub(crate) fn is_keyword(s: &str) -> bool {
        Kw::from_ident(s.as_bytes()).is_some()
    }
}

/// A token; identifiers and numbers borrow their text from the input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tok<'a> {
    /// An unsigned integer literal, with its text.
    Int(&'a str),
    /// An unsigned real literal, with its text.
    Float(&'a str),
    Ident(&'a str),
    Kw(Kw),
    Colon,
    Star,
    Minus,
    Plus,
    /// A character that cannot start a token.
    Bad(char),
    Eof,
}

impl Tok<'_> {
    /// How the token is named in an error message.
    pub(crate) fn describe(&self) -> String {
        match self {
            Tok::Int(s) | Tok::Float(s) => format!("number `{s}`"),
            Tok::Ident(s) => format!("name `{s}`"),
            Tok::Kw(k) => format!("keyword `{}`", k.text()),
            Tok::Colon => "`:`".to_string(),
            Tok::Star => "`*`".to_string(),
            Tok::Minus => "`-`".to_string(),
            Tok::Plus => "`+`".to_string(),
            Tok::Bad(c) => format!("unexpected character {c:?}"),
            Tok::Eof => "the end of the file".to_string(),
        }
    }

    pub(crate) fn is_number(&self) -> bool {
        matches!(self, Tok::Int(_) | Tok::Float(_))
    }
}

/// A position in the input: the 1-based line, and byte offsets of the line's start and of
/// the position itself. The column is computed only when an error needs it, so that long
/// lines cost nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Pos {
    pub(crate) line: usize,
    line_start: usize,
    at: usize,
}

impl Pos {
    /// The byte offset of the position.
    pub(crate) fn at(&self) -> usize {
        self.at
    }

    /// The 1-based column in characters.
    pub(crate) fn column(&self, src: &str) -> usize {
        src.get(self.line_start..self.at)
            .map_or(self.at - self.line_start, |s| s.chars().count())
            + 1
    }
}

/// Splits the input into tokens with their positions, one token of lookahead.
pub(crate) struct Lexer<'a> {
    src: &'a str,
    bytes: &'a [u8],
    at: usize,
    line: usize,
    line_start: usize,
    peeked: Option<(Tok<'a>, Pos)>,
}

impl<'a> Lexer<'a> {
    pub(crate) fn new(src: &'a str) -> Self {
        Lexer {
            src,
            bytes: src.as_bytes(),
            at: 0,
            line: 1,
            line_start: 0,
            peeked: None,
        }
    }

    /// The next token without consuming it.
    pub(crate) fn peek(&mut self) -> (Tok<'a>, Pos) {
        if let Some(t) = self.peeked {
            return t;
        }
        let t = self.scan();
        self.peeked = Some(t);
        t
    }

    /// Consumes and returns the next token.
    pub(crate) fn next_token(&mut self) -> (Tok<'a>, Pos) {
        match self.peeked.take() {
            Some(t) => t,
            None => self.scan(),
        }
    }

    fn pos(&self, at: usize) -> Pos {
        Pos {
            line: self.line,
            line_start: self.line_start,
            at,
        }
    }

    fn scan(&mut self) -> (Tok<'a>, Pos) {
        let b = self.bytes;
        loop {
            match b.get(self.at) {
                None => return (Tok::Eof, self.pos(self.at)),
                Some(b'\n') => {
                    self.at += 1;
                    self.line += 1;
                    self.line_start = self.at;
                }
                Some(b' ' | b'\t' | b'\r') => self.at += 1,
                Some(b'#') => {
                    while self.at < b.len() && b[self.at] != b'\n' {
                        self.at += 1;
                    }
                }
                Some(_) => break,
            }
        }
        let start = self.at;
        let pos = self.pos(start);
        let c = b[start];
        let tok = match c {
            b':' => {
                self.at += 1;
                Tok::Colon
            }
            b'*' => {
                self.at += 1;
                Tok::Star
            }
            b'-' => {
                self.at += 1;
                Tok::Minus
            }
            b'+' => {
                self.at += 1;
                Tok::Plus
            }
            b'0'..=b'9' => self.number(start),
            b'a'..=b'z' | b'A'..=b'Z' => {
                let mut i = start + 1;
                while i < b.len()
                    && matches!(b[i], b'a'..=b'z' | b'A'..=b'Z' | b'0'..=b'9' | b'-' | b'_')
                {
                    i += 1;
                }
                self.at = i;
                let text = &b[start..i];
                match Kw::from_ident(text) {
                    Some(k) => Tok::Kw(k),
                    None => Tok::Ident(&self.src[start..i]),
                }
            }
            _ => {
                let ch = self.src[start..].chars().next().unwrap_or('?');
                self.at += ch.len_utf8();
                Tok::Bad(ch)
            }
        };
        (tok, pos)
    }

    /// Digit+ ( "." Digit* Exp? | Exp )? where Exp = [eE] [+-]? Digit+.
    fn number(&mut self, start: usize) -> Tok<'a> {
        let b = self.bytes;
        let digits = |mut i: usize| {
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            i
        };
        let exponent = |i: usize| -> Option<usize> {
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                let k = digits(j);
                if k > j {
                    return Some(k);
                }
            }
            None
        };
        let mut i = digits(start);
        let mut real = false;
        if i < b.len() && b[i] == b'.' {
            i = digits(i + 1);
            real = true;
            if let Some(k) = exponent(i) {
                i = k;
            }
        } else if let Some(k) = exponent(i) {
            i = k;
            real = true;
        }
        self.at = i;
        let text = &self.src[start..i];
        if real {
            Tok::Float(text)
        } else {
            Tok::Int(text)
        }
    }
}
