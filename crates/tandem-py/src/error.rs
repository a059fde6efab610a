//! `tandem.Error` and the conversion of every library error into it, with the command
//! line's message and, where the error has them, the file, line and column as attributes.

use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;

pyo3::create_exception!(
    tandem,
    Error,
    PyException,
    "Every error of tandem: a missing or bad file, a bad model, a policy for another model, a \
     bad setting. `str(e)` is the message the `tandem` command prints; `e.file`, `e.line` and \
     `e.column` locate the problem in a file (each None where it does not apply)."
);

pyo3::create_exception!(
    tandem,
    Interrupted,
    PyKeyboardInterrupt,
    "Ctrl-C during `solve` or `simulate`: a `KeyboardInterrupt` that keeps the work done so \
     far in `e.partial` (the best policy so far, or the finished episodes' results)."
);

/// A failure on its way to Python: the message and where in a file it happened.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// The message, as the command line prints it after `error: `.
    pub message: String,
    /// The file, where one was read.
    pub file: Option<String>,
    /// The 1-based line, where the error has one.
    pub line: Option<usize>,
    /// The 1-based column, where the error has one.
    pub column: Option<usize>,
}

impl Failure {
    /// A failure with a message only.
    pub fn new(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
            file: None,
            line: None,
            column: None,
        }
    }

    /// Puts `context: ` before the message, as the command line chains an error's causes.
    pub fn context(mut self, context: impl std::fmt::Display) -> Failure {
        self.message = format!("{context}: {}", self.message);
        self
    }

    /// Names the file.
    pub fn in_file(mut self, file: impl Into<String>) -> Failure {
        self.file = Some(file.into());
        self
    }

    /// Sets the place in the file.
    pub fn at(mut self, line: usize, column: usize) -> Failure {
        self.line = Some(line);
        self.column = Some(column);
        self
    }
}

impl From<tandem_io::Error> for Failure {
    fn from(e: tandem_io::Error) -> Failure {
        Failure {
            message: e.message,
            file: e.file,
            line: e.line,
            column: e.column,
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<Failure> for PyErr {
    fn from(failure: Failure) -> PyErr {
        Python::attach(|py| {
            // Names and bytes from files never reach a terminal raw (NUL, ESC...).
            let err = Error::new_err(tandem_io::printable(&failure.message));
            let value = err.value(py);
            // Setting attributes on a fresh exception instance cannot fail short of memory
            // exhaustion, which Python reports on its own; the message is what matters.
            let _ = value.setattr("file", failure.file.as_deref());
            let _ = value.setattr("line", failure.line);
            let _ = value.setattr("column", failure.column);
            err
        })
    }
}

/// A `tandem.Error` with a message only.
pub fn error(message: impl Into<String>) -> PyErr {
    Failure::new(message).into()
}

/// A `tandem.Interrupted` (a `KeyboardInterrupt`) carrying the partial result in `partial`.
pub fn interrupted(py: Python<'_>, message: &str, partial: Bound<'_, PyAny>) -> PyErr {
    let err = Interrupted::new_err(tandem_io::printable(message));
    // As for `Error`'s attributes, this cannot fail on a fresh exception instance.
    let _ = err.value(py).setattr("partial", partial);
    err
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_comes_first_as_in_the_command_line() {
        let f = Failure::new("line 1, column 2: bad").context("t.pomdp is not a valid .pomdp file");
        assert_eq!(
            f.message,
            "t.pomdp is not a valid .pomdp file: line 1, column 2: bad"
        );
    }
}
