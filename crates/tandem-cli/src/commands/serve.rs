//! `tandem serve`: starts the studio (`tandem-studio`) on a study file or the default
//! study, its start-up (loading, solving) shown on stderr, and prints the two lines a
//! script waits for: `listening on http://HOST:PORT`, then `admin token: TOKEN`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use indicatif::ProgressBar;
use tandem_studio::{Options, Startup, Studio, Study};

use super::limits;
use crate::cli::ServeArgs;
use crate::progress::spinner;

/// The database beside the study file (`pilot.toml` → `pilot.db`), or `tandem-studio.db`.
fn default_db(study: Option<&Path>) -> PathBuf {
    match study {
        Some(p) => p.with_extension("db"),
        None => PathBuf::from("tandem-studio.db"),
    }
}

fn report(bar: &ProgressBar, event: Startup<'_>) {
    match event {
        Startup::Loading {
            condition,
            scenario,
        } => bar.set_message(format!("{condition}: loading {scenario}")),
        Startup::Solving { condition, solver } => {
            bar.set_message(format!("{condition}: solving with {solver}"))
        }
        Startup::Progress(p) => bar.set_message(super::solve::progress_message(p)),
        Startup::Ready { condition, robot } => {
            bar.println(format!("condition {condition}: robot {robot}, ready"))
        }
    }
}

/// `tandem serve`.
pub fn serve(args: ServeArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let limits = limits(args.max_memory, &interrupt);
    let study = match &args.study {
        Some(p) => Study::load(p, &limits)?,
        None => Study::default_study(),
    };
    let db = args
        .db
        .clone()
        .unwrap_or_else(|| default_db(args.study.as_deref()));
    let token = std::env::var("TANDEM_ADMIN_TOKEN")
        .ok()
        .filter(|t| !t.is_empty());
    let options = Options {
        addr: args.addr.clone(),
        db: db.clone(),
        token,
        replay: args.replay.clone(),
        limits,
        interrupt: Arc::clone(&interrupt),
    };
    let bar = spinner("starting the studio:");
    let started = Studio::start(study, args.study.as_deref(), options, &mut |e| {
        report(&bar, e)
    });
    bar.finish_and_clear();
    let studio = started?;
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "listening on {}", studio.url())?;
        writeln!(out, "admin token: {}", studio.token())?;
        out.flush()?;
    }
    eprintln!(
        "database {} ({} participants so far); the page is {}/, the admin page {}/admin; \
         Ctrl-C stops",
        db.display(),
        studio.participants(),
        studio.url(),
        studio.url()
    );
    // From now on Ctrl-C shuts the server down gracefully instead of exiting at once.
    crate::keep_results_on_interrupt();
    studio.run()?;
    eprintln!("stopped; every acknowledged step is in {}", db.display());
    Ok(ExitCode::SUCCESS)
}
