//! The `tandem` command line as a library, so that its tests can read the flags through
//! clap's own introspection ([`cli::Cli`] with `clap::CommandFactory`); the binary
//! (`src/main.rs`) only calls [`main`]. Flags are parsed by clap, validated into
//! configurations, and handed to library code; this crate alone touches the file system,
//! the terminal and signals.
//!
//! Exit codes: 0 on success, 1 when a command fails (a missing or bad file, a policy for
//! another model), 2 for a usage error (an unknown name, a bad flag value), 130 when
//! interrupted, 141 when the reader of stdout left (`| head`), as SIGPIPE would.

pub mod cli;
mod commands;
mod flags;
mod progress;
mod render;

use std::any::TypeId;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{CommandFactory, FromArgMatches};

// The value types of the flags, named so that tests can classify every flag.
pub use cli::{ExportFormat, TargetGap};
pub use progress::ProgressMode;

/// An error in how the command was used (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// The whole program: parses the command line, runs the command and turns its outcome into
/// the exit code.
pub fn main() -> ExitCode {
    // A bug must still end with one line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        // `tandem scenarios | head`: the reader left; stop quietly, as a program killed by
        // SIGPIPE does (Rust ignores the signal, so the write fails and `println!` panics).
        if info.to_string().contains("Broken pipe") {
            std::process::exit(141);
        }
        eprintln!("error: internal error (a bug in tandem, please report it): {info}");
    }));
    let parsed = command()
        .try_get_matches()
        .and_then(|m| cli::Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) => {
            let code = e.exit_code();
            let _ = e.print();
            return ExitCode::from(code.clamp(0, 255) as u8);
        }
    };
    progress::set_mode(cli.progress);
    let interrupt = Arc::new(AtomicBool::new(false));
    install_interrupt(Arc::clone(&interrupt));
    match commands::run(cli.command, interrupt) {
        Ok(code) => code,
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            // The reader of stdout left (`| head`): stop quietly, as SIGPIPE would.
            ExitCode::from(141)
        }
        Err(e) => {
            let usage = e.downcast_ref::<UsageError>().is_some()
                || e.downcast_ref::<tandem_io::Error>()
                    .is_some_and(tandem_io::Error::is_usage);
            let interrupted = is_interrupt(&e);
            // Names and bytes from files never reach the terminal raw (NUL, ESC...).
            eprintln!("error: {}", tandem_io::printable(&chain(&e)));
            ExitCode::from(match (usage, interrupted) {
                (true, _) => 2,
                (_, true) => 130,
                _ => 1,
            })
        }
    }
}

/// The command line as clap describes it ([`cli::Cli`]), with one change: a numeric flag
/// takes the next word as its value even when it starts with `-`, so that `--max-memory -1`
/// or `--epsilon -inf` reach the flag's own check (which names the flag and its range)
/// instead of being taken for unknown short flags.
pub fn command() -> clap::Command {
    fn numeric(arg: &clap::Arg) -> bool {
        let id = arg.get_value_parser().type_id();
        [
            TypeId::of::<u32>(),
            TypeId::of::<u64>(),
            TypeId::of::<usize>(),
            TypeId::of::<f64>(),
            TypeId::of::<TargetGap>(),
        ]
        .iter()
        .any(|t| id == *t)
    }
    let hyphens = |arg: clap::Arg| {
        if numeric(&arg) {
            arg.allow_hyphen_values(true)
        } else {
            arg
        }
    };
    cli::Cli::command()
        .mut_args(hyphens)
        .mut_subcommands(move |sub| sub.mut_args(hyphens))
}

/// Whether an error is a refusal to go on after Ctrl-C (before there was a result).
pub(crate) fn is_interrupt(e: &anyhow::Error) -> bool {
    e.downcast_ref::<tandem_io::Error>()
        .is_some_and(|e| e.kind == tandem_io::ErrorKind::Interrupted)
        || matches!(
            e.downcast_ref::<tandem_solvers::SolverError>(),
            Some(tandem_solvers::SolverError::Stopped {
                stop: tandem_solvers::Stop::Interrupted,
                ..
            })
        )
}

/// The error and its causes on one line: `cannot use the policy p: ... : ...`.
fn chain(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if !parts.last().is_some_and(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}

/// Set once a command has started work whose results a Ctrl-C keeps (a solve, a batch of
/// episodes); until then (reading files, building a model) there is nothing to keep.
static KEEPING: AtomicBool = AtomicBool::new(false);

/// From now on, Ctrl-C stops the work and keeps its results instead of exiting at once.
pub(crate) fn keep_results_on_interrupt() {
    KEEPING.store(true, Ordering::SeqCst);
}

/// Before [`keep_results_on_interrupt`], Ctrl-C exits at once (130) with nothing written.
/// After it, the first Ctrl-C sets the flag (solvers and batches stop and keep what they
/// have); a second one exits at once.
fn install_interrupt(flag: Arc<AtomicBool>) {
    let _ = ctrlc::set_handler(move || {
        if !KEEPING.load(Ordering::SeqCst) {
            eprintln!("\ninterrupted before any result: exiting, nothing written");
            std::process::exit(130);
        }
        if flag.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted twice: exiting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: stopping and keeping the results so far (Ctrl-C again to quit)");
    });
}
