//! `tandem run`: the paper's experiment in one command: solve with QMDP, MMDP and the
//! belief-MDP, and simulate each against each human.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Result;
use serde_json::{Value, json};
use tandem_humans::HumanKind;
use tandem_io::{Enumerate, Model};
use tandem_sim::BatchConfig;
use tandem_solvers::{SolverKind, TerminationReason};

use super::solve::{RunFlags, plan, run_solver};
use super::{batch, check_values, horizon, model_as, print_json, summary_json, with_threads};
use crate::UsageError;
use crate::cli::{RunArgs, SolverArgs};
use crate::progress::{episodes_bar, spinner};
use crate::render;

pub fn run(args: RunArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    if args.episodes == 0 {
        return Err(UsageError("--episodes must be at least 1".into()).into());
    }
    let model = model_as(&args.model, Enumerate::Always, &interrupt)?;
    check_values(&model)?;
    let horizon = horizon(args.horizon, &model)?;
    let humans: Vec<Option<HumanKind>> = if model.domain().is_some() {
        HumanKind::ALL.iter().copied().map(Some).collect()
    } else {
        vec![None]
    };
    let mut rows = Vec::new();
    let mut records = Vec::new();
    // Why the table is partial, if it is.
    let mut stopped: Option<String> = None;
    crate::keep_results_on_interrupt();
    for &solver in &SolverKind::NAMES[..3] {
        if solver == "mmdp" && model.domain().is_none() {
            eprintln!(
                "skipping mmdp: {} has no human to plan joint actions with",
                model.label()
            );
            continue;
        }
        let (report, policy) = match run_solve(&args, &model, solver, &interrupt)? {
            Ok(solved) => (solved.report, solved.policy),
            Err(why) => {
                stopped = Some(why);
                break;
            }
        };
        for &human in &humans {
            let config = BatchConfig {
                episodes: args.episodes,
                seed: args.seed,
                horizon,
            };
            let bar = episodes_bar(
                args.episodes,
                &format!(
                    "{solver} vs {}",
                    human.map_or("model".into(), |h| h.to_string())
                ),
            );
            let result = with_threads(args.threads, || {
                batch(&model, &policy, human, config, &bar, &interrupt)
            })??;
            bar.finish_and_clear();
            let s = &result.summary;
            let h = human.map_or("-".to_string(), |h| h.to_string());
            rows.push(render::run_row(
                solver,
                &h,
                report.value_b0,
                s,
                result.partial,
            ));
            if result.partial {
                stopped = Some(format!(
                    "interrupted: {solver} vs {h} has {} of {} episodes; the rows after it \
                     were not run",
                    s.episodes, args.episodes
                ));
            }
            records.push(json!({
                "solver": solver,
                "human": h,
                "value_b0": report.value_b0,
                "solve_seconds": report.elapsed_seconds,
                "episodes": s.episodes,
                "partial": result.partial,
                "metrics": summary_json(s),
            }));
            if interrupt.load(Ordering::Relaxed) {
                break;
            }
        }
        if interrupt.load(Ordering::Relaxed) {
            stopped.get_or_insert_with(|| "interrupted".to_string());
            break;
        }
    }
    print_run(&args, &model, horizon, &rows, records, stopped.as_deref())?;
    Ok(if stopped.is_some() || interrupt.load(Ordering::Relaxed) {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

/// Prints `run`'s table (or JSON), marked partial with the reason when `stopped` says why.
fn print_run(
    args: &RunArgs,
    model: &Model,
    horizon: u32,
    rows: &[Vec<String>],
    records: Vec<Value>,
    stopped: Option<&str>,
) -> Result<()> {
    if args.json {
        print_json(&json!({
            "partial": stopped.is_some(),
            "model": model.label(),
            "episodes": args.episodes,
            "seed": args.seed,
            "horizon": horizon,
            "resolution": args.resolution,
            "runs": records,
        }))?;
    } else {
        println!(
            "{}: {} episodes per row, seed {}, horizon {horizon}, belief-mdp resolution {}",
            model.label(),
            args.episodes,
            args.seed,
            args.resolution
        );
        print!(
            "{}",
            render::table(
                &[
                    "solver",
                    "human",
                    "V(b0)",
                    "discounted return",
                    "steps",
                    "done",
                    "conflicts",
                    "collisions",
                    "blocked",
                    "took",
                    "robot del.",
                    "human del.",
                ],
                rows
            )
        );
        println!(
            "(return: mean ± 95% half-width; conflicts = collisions + blocked + took intended)"
        );
        if let Some(why) = stopped {
            println!("PARTIAL: {why}");
        }
    }
    Ok(())
}

/// Solves `model` with one of the paper's solvers for `run`: the solved policy, or why the
/// run stops here (an interrupt while solving).
fn run_solve(
    args: &RunArgs,
    model: &Model,
    solver: &str,
    interrupt: &Arc<AtomicBool>,
) -> Result<std::result::Result<tandem_solvers::Solved, String>> {
    let flags = RunFlags {
        epsilon: Some(args.epsilon),
        max_iterations: None,
        time_limit: None,
        max_bytes: args.model.max_memory,
        sweep: Some("gauss-seidel".to_string()),
        resolution: (solver == "belief-mdp").then_some(args.resolution),
    };
    let plan = plan(&SolverArgs::named(solver), &flags, Arc::clone(interrupt))?;
    let bar = spinner(&format!("solving with {solver}"));
    let solved = with_threads(args.threads, || run_solver(model, &plan, &bar))?;
    bar.finish_and_clear();
    let solved = match solved {
        Err(e) if crate::is_interrupt(&e) => {
            return Ok(Err(format!(
                "interrupted while solving with {solver} ({e}); its rows and those after were \
                 not run"
            )));
        }
        other => other?,
    };
    if solved.report.termination == TerminationReason::Interrupted {
        return Ok(Err(format!(
            "interrupted while solving with {solver}; its rows and those after were not run"
        )));
    }
    Ok(Ok(solved))
}
