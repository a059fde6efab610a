//! The one layer under every front end of tandem (the `tandem` command, the Python package,
//! xtask, the web studio): what they all read and write, with one set of rules and one set
//! of messages.
//!
//! - [`source`]: a model by name or path (an embedded scenario, a scenario TOML file, a
//!   `.pomdp` or `.pomdpx` file; the content decides where the extension does not), built
//!   within [`Limits`], or kept as its generative model where it is not enumerated;
//! - [`policy`]: policy files (tandem's own, SARSOP's `.policy`) read against their model,
//!   and written;
//! - [`traces`]: recorded episodes (`simulate --traces`, the studio's export) read within
//!   limits;
//! - [`output`]: the rule every output file follows (atomic, links followed, read-only files,
//!   devices and FIFOs respected, never an input);
//! - [`read`]: input files read within a byte limit and an interrupt;
//! - [`solving`]: a loaded model solved as every front end solves it, its policy file, and
//!   its report in the words of `tandem solve --json`.
//!
//! Errors are one type, [`Error`], whose message is what a user reads in every front end;
//! its [`ErrorKind`] tells a usage error from a failure. Settings of solvers are the
//! solver catalog's ([`tandem_solvers::Settings`]); a front end's [`Spelling`] names them
//! (and the memory limit) in messages.
//!
//! **Architecture Invariant:** the only library crate that touches the file system; no
//! front end opens a model, policy or traces file, or writes an output, but through it.

pub mod error;
pub mod output;
pub mod policy;
pub mod read;
pub mod solving;
pub mod source;
pub mod traces;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

pub use error::{Error, ErrorKind, Result};
pub use output::Output;
pub use policy::{
    LoadedPolicy, check_policy_file, load_model_and_policy, policy_for, policy_from_bytes,
    read_alpha_vector_file, save_policy, solved_for,
};
pub use read::read_bounded;
pub use solving::{check_values, policy_file, report_json, solve_model, target_kind};
pub use source::{Enumerate, Model, load_model, load_scenario, model_file, model_from_text};
pub use tandem_solvers::Spelling;
pub use traces::read_traces;

/// The byte limit when none is given: 8 GB, the command line's `--max-memory 8G`.
pub const DEFAULT_MAX_BYTES: u64 = 8_000_000_000;

/// What reading and building may take: a byte limit (`--max-memory`, `max_memory=`), an
/// interrupt flag that stops a read or a build, and how the front end spells the limit's
/// setting in messages.
#[derive(Clone, Debug)]
pub struct Limits {
    /// The most bytes a file read, or a model built, may take.
    pub max_bytes: u64,
    /// Set by Ctrl-C; a read stops at its next chunk.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// How messages name the limit's setting.
    pub spelling: Spelling,
}

impl Limits {
    /// `max_bytes`, no interrupt, the command line's spelling.
    pub fn new(max_bytes: u64) -> Limits {
        Limits {
            max_bytes,
            interrupt: None,
            spelling: Spelling::Flag,
        }
    }

    /// The same limits, stopped by `interrupt`.
    pub fn with_interrupt(mut self, interrupt: Arc<AtomicBool>) -> Limits {
        self.interrupt = Some(interrupt);
        self
    }

    /// The same limits, named in `spelling`.
    pub fn spelled(mut self, spelling: Spelling) -> Limits {
        self.spelling = spelling;
        self
    }

    /// The memory limit's setting as the front end spells it: `--max-memory`, `max_memory=`.
    pub fn memory_setting(&self) -> String {
        self.spelling.name("max-memory")
    }

    /// Whether the interrupt flag is set.
    pub fn interrupted(&self) -> bool {
        self.interrupt
            .as_deref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

impl Default for Limits {
    fn default() -> Limits {
        Limits::new(DEFAULT_MAX_BYTES)
    }
}

/// A name or a byte from a file, made safe to print: control characters (NUL, ESC, ...)
/// are written as escapes, so that no message echoes raw bytes to a terminal.
pub fn shown(text: &str) -> String {
    escaped(text, false)
}

/// A whole message made safe to print, as every front end shows it: control characters
/// are escaped but for the line breaks and tabs of a message that spans lines (a TOML
/// error's excerpt of the file).
pub fn printable(message: &str) -> String {
    escaped(message, true)
}

fn escaped(text: &str, keep_lines: bool) -> String {
    let unsafe_char = |c: char| c.is_control() && !(keep_lines && (c == '\n' || c == '\t'));
    if !text.chars().any(unsafe_char) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if unsafe_char(c) {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// The longest time limit, in seconds: 10^9 s, about 31 years. Longer ones cannot be added
/// to a clock's reading on every platform, and mean "no limit" anyway.
pub const MAX_TIME_LIMIT_SECONDS: f64 = 1e9;

/// The most worker threads a run may ask for. The work is CPU-bound, so threads beyond the
/// cores only add scheduling and start-up costs, which grow with the square of the count
/// in rayon's work stealing (10,000 threads made 100 Tiger episodes take a minute); 256 is
/// more cores than any machine this runs on.
pub const MAX_THREADS: usize = 256;

/// A number as a user would write it: `1e300`, not three hundred digits.
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A time limit of `seconds`: finite, positive, at most [`MAX_TIME_LIMIT_SECONDS`]; a usage
/// error naming the setting as `spelling` spells it otherwise.
pub fn time_limit(seconds: f64, spelling: Spelling) -> Result<std::time::Duration> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIME_LIMIT_SECONDS) {
        return Err(Error::usage(format!(
            "{}: the time limit must be a positive number of seconds, at most \
             {MAX_TIME_LIMIT_SECONDS:e} (about 31 years)",
            spelling.with_value("time-limit", short(seconds))
        )));
    }
    Ok(std::time::Duration::from_secs_f64(seconds))
}

/// A number of worker threads: at least 1 and at most [`MAX_THREADS`].
pub fn threads(n: u64, spelling: Spelling) -> Result<usize> {
    if n == 0 {
        return Err(Error::usage(format!(
            "{} must be at least 1",
            spelling.name("threads")
        )));
    }
    if n > MAX_THREADS as u64 {
        return Err(Error::usage(format!(
            "{}: at most {MAX_THREADS} threads (threads beyond the machine's cores only slow \
             the work down)",
            spelling.with_value("threads", n)
        )));
    }
    Ok(n as usize)
}

/// A pool of `threads` workers, or `None` for rayon's global pool.
pub fn thread_pool(threads: Option<usize>) -> Result<Option<rayon::ThreadPool>> {
    let Some(n) = threads else {
        return Ok(None);
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map(Some)
        .map_err(|e| Error::failure(format!("cannot start the worker threads: {e}")))
}
