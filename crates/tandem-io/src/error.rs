//! The one error of this crate: the message a user reads (the same words in every front
//! end), whether it is a usage error, and where in a file it happened.

use std::fmt;

/// What kind of failure an [`Error`] is, which decides a command's exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The request was wrong: an unknown name, a bad setting, an output that is an input
    /// (the command line's exit code 2).
    Usage,
    /// The request was fine but could not be done: a missing or bad file, a model too large
    /// for the limit (exit code 1).
    Failure,
    /// Ctrl-C came before there was anything to keep (exit code 130).
    Interrupted,
}

/// An error with the message a front end shows as it is (`error: MESSAGE` on the command
/// line, `str(e)` of a `tandem.Error` in Python), and the file, line and column where they
/// apply.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Error {
    /// Usage, failure or interrupt.
    pub kind: ErrorKind,
    /// The whole message, causes included (`cannot read x.pomdp: no such file`).
    pub message: String,
    /// The file the error is about, where there is one.
    pub file: Option<String>,
    /// The 1-based line in that file, where the error has one.
    pub line: Option<usize>,
    /// The 1-based column in that file, where the error has one.
    pub column: Option<usize>,
}

impl Error {
    fn of(kind: ErrorKind, message: impl Into<String>) -> Error {
        Error {
            kind,
            message: message.into(),
            file: None,
            line: None,
            column: None,
        }
    }

    /// A usage error.
    pub fn usage(message: impl Into<String>) -> Error {
        Error::of(ErrorKind::Usage, message)
    }

    /// A failure.
    pub fn failure(message: impl Into<String>) -> Error {
        Error::of(ErrorKind::Failure, message)
    }

    /// An interrupt before any result.
    pub fn interrupted(message: impl Into<String>) -> Error {
        Error::of(ErrorKind::Interrupted, message)
    }

    /// A failure whose message is `error`'s, with `context: ` before it.
    pub fn caused(context: impl fmt::Display, error: impl fmt::Display) -> Error {
        Error::failure(format!("{context}: {error}"))
    }

    /// Puts `context: ` before the message, as the command line chains an error's causes.
    pub fn context(mut self, context: impl fmt::Display) -> Error {
        self.message = format!("{context}: {}", self.message);
        self
    }

    /// Names the file the error is about (unless a deeper cause already named one).
    pub fn in_file(mut self, file: impl fmt::Display) -> Error {
        if self.file.is_none() {
            self.file = Some(file.to_string());
        }
        self
    }

    /// Sets the place in the file.
    pub fn at(mut self, line: usize, column: usize) -> Error {
        self.line = Some(line);
        self.column = Some(column);
        self
    }

    /// Takes the place from a message that names it as `line L, column C` (how the TOML
    /// reader reports where a scenario file is wrong).
    pub fn located_in_message(self) -> Error {
        match line_column_in(&self.message) {
            Some((line, column)) => self.at(line, column),
            None => self,
        }
    }

    /// The message with the command line's `--max-memory` (which the library crates' own
    /// messages name) spelled as `spelling` spells it.
    pub fn respelled(mut self, spelling: tandem_solvers::Spelling) -> Error {
        if spelling != tandem_solvers::Spelling::Flag {
            self.message = self
                .message
                .replace("--max-memory", &spelling.name("max-memory"));
        }
        self
    }

    /// Whether this is a usage error.
    pub fn is_usage(&self) -> bool {
        self.kind == ErrorKind::Usage
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// `line L, column C` anywhere in a message.
pub fn line_column_in(message: &str) -> Option<(usize, usize)> {
    let at = message.find("line ")?;
    let rest = &message[at + 5..];
    let digits = |s: &str| -> Option<(usize, usize)> {
        let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
        s[..end].parse().ok().map(|n| (n, end))
    };
    let (line, end) = digits(rest)?;
    let rest = rest[end..].strip_prefix(", column ")?;
    let (column, _) = digits(rest)?;
    Some((line, column))
}

/// A result of this crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_toml_message_gives_its_line_and_column() {
        assert_eq!(
            line_column_in("TOML parse error at line 3, column 7\n  |\n3 | x"),
            Some((3, 7))
        );
        assert_eq!(
            line_column_in("line 12, column 1: expected `:`"),
            Some((12, 1))
        );
    }

    #[test]
    fn a_message_without_a_place_gives_none() {
        assert_eq!(line_column_in("the model has no states"), None);
        assert_eq!(line_column_in("line 3 only"), None);
        assert_eq!(line_column_in("line x, column 2"), None);
    }

    #[test]
    fn context_comes_first_and_the_deepest_file_is_kept() {
        let e = Error::failure("line 1, column 2: bad")
            .in_file("inner.pomdp")
            .context("t.pomdp is not a valid .pomdp file")
            .in_file("outer");
        assert_eq!(
            e.message,
            "t.pomdp is not a valid .pomdp file: line 1, column 2: bad"
        );
        assert_eq!(e.file.as_deref(), Some("inner.pomdp"));
        assert_eq!(e.kind, ErrorKind::Failure);
    }
}
