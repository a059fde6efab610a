//! The subcommands: each validates its flags, calls the libraries and prints the result.

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result};
use indicatif::ProgressBar;
use serde_json::{Value, json};
use tandem_humans::HumanKind;
use tandem_model::Scenario;
use tandem_pomdp::Policy;
use tandem_pomdp::format::pomdpx::{PomdpxWriteError, write_pomdpx};
use tandem_pomdp::format::sarsop_policy::{SarsopPolicyWriteError, write_sarsop_policy};
use tandem_sim::{
    BatchConfig, BatchResult, DomainWorld, ModelWorld, Stat, Summary, run_batch, run_episode,
};
use tandem_solvers::policy_file::PolicyPayload;
use tandem_solvers::{Report, SolverKind, Target, TerminationReason};

use crate::UsageError;
use crate::cli::{
    Command, ExportArgs, ExportFormat, ExportPolicyArgs, InfoArgs, ModelArgs, RunArgs,
    SimulateArgs, SolveArgs, WatchArgs,
};
use crate::cli::{SolverArgs, SweepArg};
use crate::load::{
    Limits, Model, human_bytes, load_model, load_policy, load_policy_file, model_file, save_policy,
    write_atomic,
};
use crate::progress::{episodes_bar, spinner};
use crate::render;
use crate::solve::{RunFlags, plan, run_solver};
use crate::{flags, output};

/// Runs a subcommand.
pub fn run(command: Command, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    match command {
        Command::Scenarios => scenarios(),
        Command::Scenario { name } => scenario(&name),
        Command::Info(args) => info(args),
        Command::Solve(args) => solve_command(args, interrupt),
        Command::Simulate(args) => simulate(args, interrupt),
        Command::Run(args) => run_all(args, interrupt),
        Command::Watch(args) => watch(args),
        Command::Export(args) => export(args),
        Command::ExportPolicy(args) => export_policy(args),
        Command::Fit(args) => crate::fit::run(args),
    }
}

fn model(args: &ModelArgs) -> Result<Model> {
    // A phase of its own: building grid-12 takes seconds, and a Ctrl-C then exits at once.
    let bar = spinner(&format!(
        "loading {}",
        args.model.as_deref().unwrap_or("paper")
    ));
    let model = load_model(
        args.model.as_deref(),
        Limits {
            max_bytes: args.max_memory,
        },
    );
    bar.finish_and_clear();
    model
}

/// Runs `f` on a pool of `threads` workers, or on the global pool.
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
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

fn print_json(value: &Value) -> Result<()> {
    let mut out = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut out, value)?;
    writeln!(out)?;
    Ok(())
}

fn scenarios() -> Result<ExitCode> {
    let mut rows = Vec::new();
    for name in Scenario::embedded_names() {
        let s = Scenario::embedded(&name).expect("embedded names are valid");
        rows.push(vec![
            name.clone(),
            format!("{}×{}", s.width, s.height),
            s.objects.len().to_string(),
            s.walls.len().to_string(),
            if name == "paper" {
                "the paper's setting (= grid-5)".to_string()
            } else {
                String::new()
            },
        ]);
    }
    print!(
        "{}",
        render::table(&["scenario", "grid", "objects", "walls", ""], &rows)
    );
    Ok(ExitCode::SUCCESS)
}

fn scenario(name: &str) -> Result<ExitCode> {
    let s = Scenario::embedded(name).map_err(|e| UsageError(e.to_string()))?;
    print!("{}", s.to_toml());
    Ok(ExitCode::SUCCESS)
}

fn info(args: InfoArgs) -> Result<ExitCode> {
    let model = model(&args.model)?;
    let m = model.momdp();
    let mmdp_states = model.domain().map(|d| d.mmdp().num_states());
    if args.json {
        let mut v = json!({
            "model": model.label(),
            "kind": if model.domain().is_some() { "scenario" } else { "pomdp" },
            "observed_states": m.num_observed(),
            "states": m.num_states(),
            "actions": m.num_actions(),
            "observations": m.num_observations(),
            "transitions": m.num_transitions(),
            "bytes": m.bytes(),
            "discount": m.discount(),
        });
        if let Some(n) = mmdp_states {
            v["mmdp_states"] = json!(n);
        }
        if let Some(types) = human_types_json(&model) {
            v["human_types"] = types;
        }
        print_json(&v)?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", model.label());
    if let Some(d) = model.domain() {
        print!("{}", render::scenario_grid(d.domain()));
        println!("R robot start, H human start, (i) object i, [B] box, ### wall");
    }
    let mut rows = vec![
        ("observed parts |X|", m.num_observed().to_string()),
        ("states |S|", m.num_states().to_string()),
        ("actions", m.num_actions().to_string()),
        ("observations", m.num_observations().to_string()),
        ("transitions", m.num_transitions().to_string()),
        ("memory", human_bytes(m.bytes() as u64)),
        ("discount", m.discount().to_string()),
    ];
    if let Some(n) = mmdp_states {
        rows.push(("MMDP states", n.to_string()));
    }
    if let Some(d) = model
        .domain()
        .filter(|d| !d.domain().scenario().human_types.is_empty())
    {
        let d = d.domain();
        rows.push((
            "hidden values per x",
            format!("{} types × {} intentions", d.num_types(), d.objects() + 1),
        ));
        for t in 0..d.num_types() {
            let h = d.human_type(t);
            rows.push((
                if t == 0 { "human types" } else { "" },
                format!("{} (prior {:.4}): {}", h.name, h.prior, h.kind),
            ));
        }
    }
    print!("{}", render::pairs(&rows));
    Ok(ExitCode::SUCCESS)
}

/// A scenario's `[[human_types]]` for `info --json` (priors normalised); `None` without.
fn human_types_json(model: &Model) -> Option<Value> {
    let d = model.domain()?.domain();
    if d.scenario().human_types.is_empty() {
        return None;
    }
    let types: Vec<Value> = (0..d.num_types())
        .map(|t| {
            let h = d.human_type(t);
            let mut v = json!({ "name": h.name, "prior": h.prior, "kind": h.kind.name() });
            for (key, value) in h.kind.parameters() {
                v[key] = json!(value);
            }
            v
        })
        .collect();
    Some(Value::Array(types))
}

/// The kebab-case name of a termination, as serde writes it.
fn termination_name(t: &TerminationReason) -> String {
    match serde_json::to_value(t) {
        Ok(Value::String(name)) => name,
        _ => format!("{t:?}"),
    }
}

fn report_json(report: &Report) -> Value {
    json!({
        "solver": report.solver,
        "termination": termination_name(&report.termination),
        "iterations": report.iterations,
        "residual": report.residual,
        "residual_target": report.target.value(),
        "target_kind": match report.target {
            Target::Residual(_) => "residual",
            Target::Gap(_) => "gap",
            Target::RelativeGap(_) => "relative-gap",
        },
        "seconds": report.elapsed_seconds,
        "value_b0": report.value_b0,
        "lower_b0": report.lower_b0,
        "upper_b0": report.upper_b0,
        "gap_b0": report.gap_b0,
        "grid_vertices": report.grid_vertices,
    })
}

/// The termination with what it was measured against, for the text report.
fn termination_text(report: &Report) -> String {
    let name = termination_name(&report.termination);
    match (report.target, report.residual, report.gap_b0) {
        (_, _, _) if report.termination == TerminationReason::Online => name,
        (Target::Residual(t), Some(r), _) => format!("{name} (residual {r:.3e}, target {t:.0e})"),
        (Target::Residual(t), None, _) => {
            format!("{name} (no iteration completed, target {t:.0e})")
        }
        (Target::Gap(t), _, Some(g)) => format!("{name} (gap {g:.3e}, target {t:.0e})"),
        (Target::RelativeGap(t), _, Some(g)) => format!(
            "{name} (gap {g:.3e}, {:.3}% of the lower bound, target {:.3}%)",
            100.0 * g / report.lower_b0.unwrap_or(f64::NAN).abs(),
            100.0 * t
        ),
        (t, _, None) => format!("{name} (target {:.0e})", t.value()),
    }
}

/// Refuses a model whose discounted values could overflow (the solvers check it too; this
/// names the model and refuses before any work).
fn check_values(model: &Model) -> Result<()> {
    model
        .momdp()
        .check_value_scale()
        .with_context(|| model.label().to_string())
}

fn solve_command(args: SolveArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    output::check(&args.output, model_file(args.model.model.as_deref()))?;
    let model = model(&args.model)?;
    check_values(&model)?;
    let flags = RunFlags {
        epsilon: args.epsilon,
        max_iterations: args.max_iterations,
        time_limit: args.time_limit,
        max_bytes: args.model.max_memory,
        sweep: args.sweep,
        resolution: args.resolution,
    };
    let plan = plan(&args.solver, &flags, Arc::clone(&interrupt))?;
    crate::keep_results_on_interrupt();
    let bar = spinner(&format!("solving {} with {}", model.label(), plan.spec));
    let solved = with_threads(args.threads, || run_solver(&model, &plan, &bar))??;
    bar.finish_and_clear();
    let file = tandem_solvers::policy_file::PolicyFile::of_solved(&solved, model.momdp());
    let bytes = save_policy(&args.output, &file)?;
    let report = &solved.report;
    let interrupted = report.termination == TerminationReason::Interrupted;
    if args.json {
        let mut v = report_json(report);
        v["model"] = json!(model.label());
        v["output"] = json!(args.output.display().to_string());
        v["policy_bytes"] = json!(bytes);
        print_json(&v)?;
    } else {
        let mut rows = vec![
            ("solver", report.solver.clone()),
            ("model", model.label().to_string()),
            ("termination", termination_text(report)),
            ("iterations", report.iterations.to_string()),
            ("time", format!("{:.3} s", report.elapsed_seconds)),
            ("V(b0)", format!("{:.6}", report.value_b0)),
        ];
        if let Some(lo) = report.lower_b0 {
            rows.push(("lower bound at b0", format!("{lo:.6}")));
        }
        if let Some(hi) = report.upper_b0 {
            rows.push(("upper bound at b0", format!("{hi:.6}")));
        }
        if let Some(n) = report.grid_vertices {
            rows.push(("grid vertices", n.to_string()));
        }
        rows.push((
            "policy",
            format!("{} ({})", args.output.display(), human_bytes(bytes)),
        ));
        print!("{}", render::pairs(&rows));
    }
    if interrupted {
        eprintln!("interrupted: wrote the best policy so far");
    }
    Ok(if interrupted {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

/// The horizon: the flag, the scenario's, or for a `.pomdp` model the steps until γ^t falls
/// below 1e-3.
fn horizon(flag: Option<u32>, model: &Model) -> Result<u32> {
    if let Some(h) = flag {
        if h == 0 {
            return Err(UsageError("--horizon must be at least 1".into()).into());
        }
        flags::warn_long_horizon(h, "--horizon");
        return Ok(h);
    }
    match model.domain() {
        Some(d) => {
            let h = d.domain().scenario().horizon;
            flags::warn_long_horizon(h, &format!("the horizon of {}", model.label()));
            Ok(h)
        }
        None => {
            let g = model.momdp().discount();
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
fn human_for(model: &Model, human: Option<HumanKind>) -> Result<Option<HumanKind>> {
    match (model.domain(), human) {
        (Some(_), None) => Err(UsageError(
            "--human is required for a scenario: random, closest-first, model or fickle".into(),
        )
        .into()),
        (None, Some(_)) => Err(UsageError(format!(
            "--human applies to scenarios only; {} is a plain POMDP with no human",
            model.label()
        ))
        .into()),
        (_, h) => Ok(h),
    }
}

fn batch(
    model: &Model,
    policy: &dyn Policy,
    human: Option<HumanKind>,
    config: BatchConfig,
    bar: &ProgressBar,
    interrupt: &AtomicBool,
) -> Result<BatchResult> {
    let progress = |n: u64| bar.set_position(n);
    let result = match (model.domain(), human) {
        (Some(d), Some(h)) => run_batch(
            || DomainWorld::of_kind(d, model.momdp(), h),
            policy,
            config,
            &progress,
            Some(interrupt),
        )?,
        _ => run_batch(
            || ModelWorld::new(model.momdp()),
            policy,
            config,
            &progress,
            Some(interrupt),
        )?,
    };
    Ok(result)
}

fn stat_json(s: &Stat) -> Value {
    json!({ "mean": s.mean, "std": s.std, "ci95": s.ci95 })
}

fn summary_json(summary: &Summary) -> Value {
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

fn simulate(args: SimulateArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let model = model(&args.model)?;
    let human = human_for(&model, args.human)?;
    let horizon = horizon(args.horizon, &model)?;
    if args.episodes == 0 {
        return Err(UsageError("--episodes must be at least 1".into()).into());
    }
    let loaded = load_policy(&args.policy, &model, args.model.max_memory)?;
    // An online planner's decisions stop early on Ctrl-C too, so the batch sees it at once.
    let policy = loaded
        .policy
        .with_budget(tandem_solvers::Budget::unlimited().with_interrupt(Arc::clone(&interrupt)));
    let config = BatchConfig {
        episodes: args.episodes,
        seed: args.seed,
        horizon,
    };
    crate::keep_results_on_interrupt();
    let bar = episodes_bar(args.episodes, "simulating");
    let result = match &args.traces {
        Some(path) => with_threads(args.threads, || {
            crate::fit::batch_with_traces(&model, &policy, human, config, &bar, &interrupt, path)
        })??,
        None => with_threads(args.threads, || {
            batch(&model, &policy, human, config, &bar, &interrupt)
        })??,
    };
    bar.finish_and_clear();
    let s = &result.summary;
    let human_name = human.map_or("none".to_string(), |h| h.to_string());
    if args.json {
        print_json(&json!({
            "model": model.label(),
            "policy": args.policy.display().to_string(),
            "solver": loaded.solver,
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
            args.policy.display(),
            loaded.solver,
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
fn typed_metric(s: &Summary) -> Option<(&'static str, &Stat)> {
    s.type_posterior.as_ref().map(|t| ("type_posterior", t))
}

fn run_all(args: RunArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    if args.episodes == 0 {
        return Err(UsageError("--episodes must be at least 1".into()).into());
    }
    let model = model(&args.model)?;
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
        epsilon: args.epsilon,
        max_iterations: None,
        time_limit: None,
        max_bytes: args.model.max_memory,
        sweep: Some(SweepArg::GaussSeidel),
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

fn watch(args: WatchArgs) -> Result<ExitCode> {
    let model = model(&args.model)?;
    let human = human_for(&model, args.human)?;
    let horizon = horizon(args.horizon, &model)?;
    let policy = load_policy(&args.policy, &model, args.model.max_memory)?.policy;
    let (_, trace) = match (model.domain(), human) {
        (Some(d), Some(h)) => {
            let mut world = DomainWorld::of_kind(d, model.momdp(), h);
            run_episode(&mut world, &policy, args.seed, 0, horizon, true)?
        }
        _ => {
            let mut world = ModelWorld::new(model.momdp());
            run_episode(&mut world, &policy, args.seed, 0, horizon, true)?
        }
    };
    let trace = trace.expect("traced");
    let domain = model.domain().map(|d| d.domain());
    let plain = args.frames || !render::stdout_draws_in_place();
    let mut out = std::io::stdout().lock();
    for t in 0..=trace.steps.len() {
        let frame = render::frame(domain, &trace, t, horizon);
        if plain {
            if t > 0 {
                writeln!(out)?;
            }
            write!(out, "{frame}")?;
        } else {
            // Clear the screen and draw in place.
            write!(out, "\x1b[2J\x1b[H{frame}")?;
            out.flush()?;
            if t < trace.steps.len() {
                std::thread::sleep(Duration::from_millis(args.delay));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn export(args: ExportArgs) -> Result<ExitCode> {
    output::check(&args.output, model_file(args.model.model.as_deref()))?;
    let model = model(&args.model)?;
    write_atomic(&args.output, |f| {
        let w = std::io::BufWriter::new(f);
        match args.format {
            ExportFormat::Pomdp => match model.domain() {
                Some(d) => d.export_pomdp(w),
                None => tandem_pomdp::write_pomdp(model.momdp(), w),
            }
            .map_err(|e| match e {
                tandem_pomdp::format::WriteError::Io(io) => io,
                other => std::io::Error::other(other.to_string()),
            }),
            // A scenario's x is the observed variable, its hidden part the hidden one.
            ExportFormat::Pomdpx => {
                let named = model.domain().map(|d| d.named_momdp());
                let m = named.as_ref().unwrap_or(model.momdp());
                write_pomdpx(m, w).map_err(|e| match e {
                    PomdpxWriteError::Io(io) => io,
                    other => std::io::Error::other(other.to_string()),
                })
            }
        }
    })?;
    let m = model.momdp();
    let size = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .unwrap_or(0);
    // In a .pomdp file the observations are x' (times z for a model with several of each);
    // in a .pomdpx file x is a variable of its own.
    let observations = if m.is_flat() || args.format == ExportFormat::Pomdpx {
        m.num_observations()
    } else {
        m.num_observed() * m.num_observations()
    };
    eprintln!(
        "wrote {} ({}, {} states, {} actions, {observations} observations)",
        args.output.display(),
        human_bytes(size),
        m.num_states(),
        m.num_actions(),
    );
    Ok(ExitCode::SUCCESS)
}

fn export_policy(args: ExportPolicyArgs) -> Result<ExitCode> {
    let inputs = model_file(args.model.model.as_deref())
        .into_iter()
        .chain([args.policy.clone()]);
    output::check(&args.output, inputs)?;
    let model = model(&args.model)?;
    let file = load_policy_file(&args.policy, &model, args.model.max_memory)?;
    let PolicyPayload::AlphaVectors(table) = &file.payload else {
        return Err(UsageError(format!(
            "{} holds a {} ({} policy), which has no alpha vectors to write as a SARSOP \
             policy; the solvers with alpha vectors are qmdp, fib, blind, pbvi, perseus, sarsop \
             and exact",
            args.policy.display(),
            file.payload.kind(),
            file.solver
        ))
        .into());
    };
    let policy = table.to_policy(model.momdp()).map_err(|what| {
        anyhow::anyhow!("cannot use the policy {}: {what}", args.policy.display())
    })?;
    let name = model.label().to_string();
    write_atomic(&args.output, |f| {
        write_sarsop_policy(
            &policy.vectors,
            model.momdp(),
            &name,
            std::io::BufWriter::new(f),
        )
        .map_err(|e| match e {
            SarsopPolicyWriteError::Io(io) => io,
            other => std::io::Error::other(other.to_string()),
        })
    })?;
    let size = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .unwrap_or(0);
    eprintln!(
        "wrote {} ({}, {} alpha vectors of {} over {} observed values)",
        args.output.display(),
        human_bytes(size),
        policy.vectors.len(),
        file.solver,
        model.momdp().num_observed(),
    );
    Ok(ExitCode::SUCCESS)
}
