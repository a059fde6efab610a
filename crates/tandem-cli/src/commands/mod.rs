//! The subcommands, one file each: each validates its flags, calls the libraries (models,
//! policies and output files through `tandem-io`, the layer every front end shares) and
//! prints the result. This file holds the dispatch and what several commands share: the
//! limits and the model of `ModelArgs`, the worker pool, the horizon, the human, the robot
//! and a batch of episodes.

mod export;
mod fit;
mod info;
mod run;
mod scenarios;
mod serve;
mod simulate;
mod solve;
mod study;
mod sweep;
mod watch;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use serde_json::{Value, json};
use tandem_humans::HumanKind;
use tandem_io::{Enumerate, Limits, Model, load_model, load_model_and_policy};
use tandem_model::GreedyRobot;
use tandem_pomdp::Policy;
use tandem_sim::{
    BatchConfig, BatchResult, DomainWorld, GenerativeWorld, ModelWorld, Stat, Summary, run_batch,
};

use crate::UsageError;
use crate::cli::{BaselineArg, Command, ModelArgs};
use crate::flags;
use crate::progress::spinner;

/// Runs a subcommand.
pub fn run(command: Command, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    match command {
        Command::Scenarios => scenarios::scenarios(),
        Command::Solvers { json } => scenarios::solvers(json),
        Command::Scenario { name } => scenarios::scenario(&name),
        Command::Info(args) => info::info(args, interrupt),
        Command::Solve(args) => solve::solve(*args, interrupt),
        Command::Simulate(args) => simulate::simulate(args, interrupt),
        Command::Run(args) => run::run(args, interrupt),
        Command::Watch(args) => watch::watch(args),
        Command::Export(args) => export::export(args, interrupt),
        Command::ExportPolicy(args) => export::export_policy(args, interrupt),
        Command::Fit(args) => fit::fit(args, interrupt),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Serve(args) => serve::serve(args, interrupt),
        Command::Study { command } => study::study(command),
    }
}

/// The limits of `--max-memory`, stopped by Ctrl-C.
fn limits(max_memory: u64, interrupt: &Arc<AtomicBool>) -> Limits {
    Limits::new(max_memory).with_interrupt(Arc::clone(interrupt))
}

/// Loads the model, enumerating a scenario as `enumerate` says.
fn model_as(args: &ModelArgs, enumerate: Enumerate, interrupt: &Arc<AtomicBool>) -> Result<Model> {
    // A phase of its own: building grid-12 takes seconds, and a Ctrl-C then exits at once.
    let bar = spinner(&format!(
        "loading {}",
        args.model.as_deref().unwrap_or("paper")
    ));
    let model = load_model(
        args.model.as_deref(),
        &limits(args.max_memory, interrupt),
        enumerate,
    );
    bar.finish_and_clear();
    Ok(model?)
}

/// Runs `f` on a pool of `threads` workers, or on the global pool.
pub(crate) fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(flags::threads(n)?)
                .build()
                .context("cannot start the worker threads")?;
            Ok(pool.install(f))
        }
    }
}

pub(crate) fn print_json(value: &Value) -> Result<()> {
    let mut out = std::io::stdout().lock();
    // As the io::Error it wraps, so that a closed stdout (`| head`) is seen as one.
    serde_json::to_writer_pretty(&mut out, value).map_err(std::io::Error::from)?;
    writeln!(out)?;
    Ok(())
}

/// Refuses a model whose discounted values could overflow (the solvers check it too; this
/// names the model and refuses before any work).
pub(crate) fn check_values(model: &Model) -> Result<()> {
    // A scenario that was not enumerated has the domain's validated constant rewards.
    let Ok(m) = model.momdp() else {
        return Ok(());
    };
    m.check_value_scale()
        .with_context(|| model.label().to_string())
}

/// The horizon: the flag, the scenario's, or for a `.pomdp` model the steps until γ^t falls
/// below 1e-3.
pub(crate) fn horizon(flag: Option<u32>, model: &Model) -> Result<u32> {
    if let Some(h) = flag {
        if h == 0 {
            return Err(UsageError("--horizon must be at least 1".into()).into());
        }
        flags::warn_long_horizon(h, "--horizon");
        return Ok(h);
    }
    match model.semantics() {
        Some(d) => {
            let h = d.scenario().horizon;
            flags::warn_long_horizon(h, &format!("the horizon of {}", model.label()));
            Ok(h)
        }
        None => {
            let g = model.momdp()?.discount();
            if g >= 1.0 {
                return Err(UsageError(format!(
                    "{} is undiscounted: give --horizon",
                    model.label()
                ))
                .into());
            }
            if g <= 0.0 {
                return Ok(1);
            }
            Ok(flags::default_horizon(model.label(), g))
        }
    }
}

/// Checks `--human` against the kind of model.
pub(crate) fn human_for(model: &Model, human: Option<HumanKind>) -> Result<Option<HumanKind>> {
    match (model.is_scenario(), human) {
        (true, None) => Err(UsageError(
            "--human is required for a scenario: random, closest-first, model or fickle".into(),
        )
        .into()),
        (false, Some(_)) => Err(UsageError(format!(
            "--human applies to scenarios only; {} is a plain POMDP with no human",
            model.label()
        ))
        .into()),
        (_, h) => Ok(h),
    }
}

pub(crate) fn batch(
    model: &Model,
    policy: &dyn Policy,
    human: Option<HumanKind>,
    config: BatchConfig,
    bar: &ProgressBar,
    interrupt: &AtomicBool,
) -> Result<BatchResult> {
    let progress = |n: u64| bar.set_position(n);
    let result = match (model, human) {
        (Model::Generative { planner, .. }, Some(h)) => run_batch(
            || GenerativeWorld::of_kind(planner.generative(), h),
            policy,
            config,
            &progress,
            Some(interrupt),
        )?,
        (Model::Scenario { domain, momdp, .. }, Some(h)) => run_batch(
            || DomainWorld::of_kind(domain, momdp, h),
            policy,
            config,
            &progress,
            Some(interrupt),
        )?,
        _ => {
            let momdp = model.momdp()?;
            run_batch(
                || ModelWorld::new(momdp),
                policy,
                config,
                &progress,
                Some(interrupt),
            )?
        }
    };
    Ok(result)
}

/// The robot of `simulate` and `watch`: a policy file, or a hand-written baseline, with
/// the model it acts in (a baseline never enumerates the scenario) and its name.
pub(crate) fn robot(
    args: &ModelArgs,
    policy: Option<&Path>,
    baseline: Option<BaselineArg>,
    interrupt: &Arc<AtomicBool>,
) -> Result<(Model, Box<dyn Policy>, String)> {
    if let Some(BaselineArg::Greedy) = baseline {
        let model = load_model(
            args.model.as_deref(),
            &limits(args.max_memory, interrupt),
            Enumerate::Never,
        )?;
        let Some(planner) = model.planner() else {
            return Err(UsageError(format!(
                "--baseline greedy needs a scenario; {} is a plain POMDP",
                model.label()
            ))
            .into());
        };
        let greedy = GreedyRobot::new(Arc::new(planner.generative().clone()));
        return Ok((model, Box::new(greedy), "greedy".to_string()));
    }
    let path = policy.expect("clap requires --policy without --baseline");
    let (model, loaded) = load_model_and_policy(
        args.model.as_deref(),
        &limits(args.max_memory, interrupt),
        path,
    )?;
    // An online planner's decisions stop early on Ctrl-C too, so the batch sees it at once.
    let policy = loaded
        .policy
        .with_budget(tandem_solvers::Budget::unlimited().with_interrupt(Arc::clone(interrupt)));
    Ok((model, Box::new(policy), loaded.solver))
}

pub(crate) fn stat_json(s: &Stat) -> Value {
    json!({ "mean": s.mean, "std": s.std, "ci95": s.ci95 })
}

pub(crate) fn summary_json(summary: &Summary) -> Value {
    // No episode finished (an interrupt came first): no numbers, rather than zeros.
    if summary.episodes == 0 {
        return Value::Null;
    }
    let mut metrics = serde_json::Map::new();
    for (name, s) in summary.metrics() {
        metrics.insert(name.to_string(), stat_json(s));
    }
    if let Some(s) = &summary.type_posterior {
        metrics.insert("type_posterior".to_string(), stat_json(s));
    }
    Value::Object(metrics)
}
