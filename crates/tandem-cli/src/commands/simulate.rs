//! `tandem simulate`: a policy (or a baseline robot) against a human for many episodes,
//! every metric with its 95% interval, and with `--traces` every episode recorded as a JSON
//! line for `tandem fit`.

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use indicatif::ProgressBar;
use serde_json::json;
use tandem_humans::HumanKind;
use tandem_io::{Model, Output, model_file};
use tandem_pomdp::Policy;
use tandem_sim::{
    BatchConfig, BatchResult, DomainWorld, GenerativeWorld, Stat, Summary, episode_record,
    run_batch_traced,
};

use super::{batch, horizon, human_for, print_json, robot, summary_json, with_threads};
use crate::UsageError;
use crate::cli::SimulateArgs;
use crate::progress::episodes_bar;
use crate::render;

pub fn simulate(args: SimulateArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    if args.episodes == 0 {
        return Err(UsageError("--episodes must be at least 1".into()).into());
    }
    // Before any work: the traces are none of the inputs.
    let traces = args.traces.as_ref().map(|p| Output::flag("--traces", p));
    if let Some(out) = &traces {
        out.check(
            model_file(args.model.model.as_deref())
                .into_iter()
                .chain(args.policy.clone()),
        )?;
    }
    let (model, policy, solver) = robot(
        &args.model,
        args.policy.as_deref(),
        args.baseline,
        &interrupt,
    )?;
    let human = human_for(&model, args.human)?;
    let horizon = horizon(args.horizon, &model)?;
    let policy_name = match &args.policy {
        Some(p) => p.display().to_string(),
        None => solver.clone(),
    };
    let config = BatchConfig {
        episodes: args.episodes,
        seed: args.seed,
        horizon,
    };
    crate::keep_results_on_interrupt();
    let bar = episodes_bar(args.episodes, "simulating");
    let result = match &traces {
        Some(out) => with_threads(args.threads, || {
            batch_with_traces(&model, &*policy, human, config, &bar, &interrupt, out)
        })??,
        None => with_threads(args.threads, || {
            batch(&model, &*policy, human, config, &bar, &interrupt)
        })??,
    };
    bar.finish_and_clear();
    let s = &result.summary;
    let human_name = human.map_or("none".to_string(), |h| h.to_string());
    if args.json {
        print_json(&json!({
            "model": model.label(),
            "policy": policy_name,
            "solver": solver,
            "human": human_name,
            "episodes": s.episodes,
            "requested_episodes": args.episodes,
            "partial": result.partial,
            "seed": args.seed,
            "horizon": horizon,
            "metrics": summary_json(s),
        }))?;
    } else if args.csv {
        println!("metric,mean,std,ci95_low,ci95_high");
        for (name, st) in s
            .metrics()
            .into_iter()
            .chain(typed_metric(s))
            .filter(|_| s.episodes > 0)
        {
            println!(
                "{name},{},{},{},{}",
                st.mean, st.std, st.ci95[0], st.ci95[1]
            );
        }
    } else {
        println!(
            "{}: policy {} ({}), human {human_name}, {} episodes{}, seed {}, horizon {horizon}",
            model.label(),
            policy_name,
            solver,
            s.episodes,
            if result.partial {
                format!(" (PARTIAL: interrupted, {} requested)", args.episodes)
            } else {
                String::new()
            },
            args.seed
        );
        if s.episodes == 0 {
            println!("no episode finished before the interrupt");
        }
        let rows: Vec<Vec<String>> = s
            .metrics()
            .into_iter()
            .chain(typed_metric(s))
            .filter(|_| s.episodes > 0)
            .map(|(name, st)| {
                vec![
                    name.to_string(),
                    format!("{:.4}", st.mean),
                    format!("{:.4}", st.std),
                    format!("[{:.4}, {:.4}]", st.ci95[0], st.ci95[1]),
                ]
            })
            .collect();
        print!(
            "{}",
            render::table(&["metric", "mean", "std", "95% interval"], &rows)
        );
    }
    Ok(if result.partial {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

/// The `type_posterior` metric, where the batch has it.
pub(crate) fn typed_metric(s: &Summary) -> Option<(&'static str, &Stat)> {
    s.type_posterior.as_ref().map(|t| ("type_posterior", t))
}

/// A batch of a scenario's episodes whose records go, one JSON line each, to `path`
/// (atomically, after the batch; an interrupted batch writes the episodes it finished).
fn batch_with_traces(
    model: &Model,
    policy: &dyn Policy,
    human: Option<HumanKind>,
    config: BatchConfig,
    bar: &ProgressBar,
    interrupt: &AtomicBool,
    output: &Output,
) -> Result<BatchResult> {
    let (Some(d), Some(human)) = (model.semantics(), human) else {
        return Err(UsageError(format!(
            "--traces applies to scenarios only; {} is a plain POMDP with no human",
            model.label()
        ))
        .into());
    };
    let progress = |n: u64| bar.set_position(n);
    let keep = |_, trace: &tandem_sim::Trace| {
        episode_record(d, trace, Some(human))
            .map(|r| serde_json::to_string(&r).expect("records serialise"))
    };
    let (result, lines) = match model {
        // A scenario that was not enumerated: the same records from the generative world.
        Model::Generative { planner, .. } => run_batch_traced(
            || GenerativeWorld::of_kind(planner.generative(), human),
            policy,
            config,
            &progress,
            Some(interrupt),
            &keep,
        )?,
        Model::Scenario { domain, momdp, .. } => run_batch_traced(
            || DomainWorld::of_kind(domain, momdp, human),
            policy,
            config,
            &progress,
            Some(interrupt),
            &keep,
        )?,
        // `semantics` is `None` for a plain POMDP, refused above.
        Model::Pomdp { .. } => unreachable!("a plain POMDP has no domain"),
    };
    output.write(|f| {
        let mut w = std::io::BufWriter::new(f);
        for line in lines.iter().filter_map(|(_, l)| l.as_ref()) {
            writeln!(w, "{line}")?;
        }
        w.flush()
    })?;
    Ok(result)
}
