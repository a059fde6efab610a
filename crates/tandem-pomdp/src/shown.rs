//! User text as a message shows it: [`Shown`] and [`escape`], the one rule every error that
//! echoes a name from a file (a state, an action, an observation, a variable, a scenario, a
//! trace field) writes it by, so that a NUL, an ESC or any other control character in a file
//! never reaches a terminal raw.
//!
//! A control character (Unicode's `Cc`: C0, DEL and C1) is written as Rust writes it in a
//! string literal (`\0`, `\t`, `\n`, `\r`, otherwise `\u{1b}`), and so are the invisible
//! characters that reorder text (the bidirectional marks, embeddings, overrides and
//! isolates), which could make a message read as something else. Everything else, other
//! scripts and symbols included, is shown as it is; a backslash is doubled only when the text
//! needs escaping, so that an ordinary name is shown exactly as written.
//!
//! [`ShownLines`] is the same rule for a multi-line message that quotes a file (another
//! parser's, with its caret under the source line): it keeps the line breaks `\n` and
//! escapes everything else the same way.
//!
//! ```
//! use tandem_pomdp::{Shown, ShownLines, escape};
//! assert_eq!(ShownLines("line\n\u{1b}x").to_string(), "line\n\\u{1b}x");
//! assert_eq!(format!("`{}`", Shown("left")), "`left`");
//! assert_eq!(format!("`{}`", Shown("a\u{1b}[2Jb\0")), "`a\\u{1b}[2Jb\\0`");
//! assert_eq!(escape("tiger-left"), "tiger-left");
//! ```

use std::borrow::Cow;
use std::fmt::{self, Write};

/// A user's text, displayed with its control characters escaped (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shown<'a>(pub &'a str);

/// A multi-line message quoting user text, displayed like [`Shown`] but keeping its line
/// breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShownLines<'a>(pub &'a str);

impl fmt::Display for ShownLines<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, line) in self.0.split('\n').enumerate() {
            if i > 0 {
                f.write_char('\n')?;
            }
            Shown(line).fmt(f)?;
        }
        Ok(())
    }
}

/// Whether `c` is shown escaped.
fn needs_escape(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
        )
}

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.0.chars().any(needs_escape) {
            return f.write_str(self.0);
        }
        for c in self.0.chars() {
            match c {
                '\0' => f.write_str("\\0")?,
                '\t' => f.write_str("\\t")?,
                '\n' => f.write_str("\\n")?,
                '\r' => f.write_str("\\r")?,
                '\\' => f.write_str("\\\\")?,
                c if needs_escape(c) => write!(f, "\\u{{{:x}}}", c as u32)?,
                c => f.write_char(c)?,
            }
        }
        Ok(())
    }
}

/// `text` as [`Shown`] displays it, borrowed when nothing needs escaping.
pub fn escape(text: &str) -> Cow<'_, str> {
    if text.chars().any(needs_escape) {
        Cow::Owned(Shown(text).to_string())
    } else {
        Cow::Borrowed(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_and_reordering_characters_are_escaped_and_nothing_else() {
        for (raw, shown) in [
            ("plain-name_1", "plain-name_1"),
            ("é 北 ✓", "é 北 ✓"),
            (r"C:\dir", r"C:\dir"),
            ("\0", r"\0"),
            ("a\u{1b}[31mred", r"a\u{1b}[31mred"),
            ("tab\there", r"tab\there"),
            ("line\r\nbreak", r"line\r\nbreak"),
            ("\u{7f}\u{85}", r"\u{7f}\u{85}"),
            ("evil\u{202e}txt.exe", r"evil\u{202e}txt.exe"),
            ("\\\u{1b}", r"\\\u{1b}"),
        ] {
            assert_eq!(Shown(raw).to_string(), shown, "{raw:?}");
            assert_eq!(escape(raw), shown, "{raw:?}");
            assert!(!shown.chars().any(needs_escape), "{shown:?}");
        }
    }
}
