//! `tandem solve`: the solve flags turned once into the catalog's [`Settings`] (the catalog
//! maps them onto the solver's [`SolverSpec`] and refuses what does not apply) and a
//! [`Budget`], run on the loaded model with a progress spinner, the policy written by the
//! output rule.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use indicatif::ProgressBar;
use serde_json::json;
use tandem_io::{Enumerate, Model, Output, model_file, report_json, save_policy};
use tandem_pomdp::Bytes;
use tandem_solvers::{
    Budget, Progress, Report, Settings, SettingsError, Solved, SolverSpec, Spelling, Target,
    TerminationReason, parse_rollout, parse_sweep, parse_upper,
};

use super::{check_values, model_as, print_json, with_threads};
use crate::UsageError;
use crate::cli::{SolveArgs, SolverArgs};
use crate::progress::spinner;
use crate::render;

/// The solver-independent flags of a solve.
pub struct RunFlags {
    /// `--epsilon`: the residual target of the solvers that converge on a residual.
    pub epsilon: Option<f64>,
    /// `--max-iterations`.
    pub max_iterations: Option<u64>,
    /// `--time-limit`, in seconds.
    pub time_limit: Option<f64>,
    /// `--max-memory`, in bytes.
    pub max_bytes: u64,
    /// `--sweep`, as given.
    pub sweep: Option<String>,
    /// `--resolution`.
    pub resolution: Option<u32>,
}

/// What a solve runs: the specification and the budget, validated from the flags.
pub struct SolvePlan {
    /// The solver, its settings and its target.
    pub spec: SolverSpec,
    /// The deadline, interrupt flag and memory limit.
    pub budget: Budget,
}

/// The catalog's settings that the flags give (each `None` where the flag is absent), the
/// names among them read by the catalog's own readers (so that a bad one gets the message
/// Python gets too).
fn settings(args: &SolverArgs, flags: &RunFlags) -> Result<Settings, SettingsError> {
    Ok(Settings {
        epsilon: flags.epsilon,
        target_gap: args.target_gap.map(|g| g.0),
        max_iterations: flags.max_iterations,
        sweep: parsed(&flags.sweep, parse_sweep)?,
        resolution: flags.resolution,
        seed: args.seed,
        points: args.points,
        upper: parsed(&args.upper, parse_upper)?,
        simulations: args.simulations,
        time_per_step: args.time_per_step,
        particles: args.particles,
        depth: args.depth,
        rollout_depth: args.rollout_depth,
        rollout: parsed(&args.rollout, parse_rollout)?,
        exploration: args.exploration,
        decision_memory: args.decision_memory,
    })
}

/// A named setting read by the catalog's reader `parse`, if given.
fn parsed<T>(
    given: &Option<String>,
    parse: fn(&str) -> Result<T, SettingsError>,
) -> Result<Option<T>, SettingsError> {
    given.as_deref().map(parse).transpose()
}

/// The specification and budget of a solve, from its flags.
pub fn plan(args: &SolverArgs, flags: &RunFlags, interrupt: Arc<AtomicBool>) -> Result<SolvePlan> {
    let spec = settings(args, flags)
        .and_then(|s| SolverSpec::from_settings(&args.solver, &s))
        .map_err(|e| UsageError(e.message(Spelling::Flag)))?;
    let mut budget = Budget::unlimited()
        .with_interrupt(interrupt)
        .with_memory_limit(usize::try_from(flags.max_bytes).unwrap_or(usize::MAX));
    if let Some(s) = flags.time_limit {
        budget = budget.with_time_limit(crate::flags::time_limit(s)?);
    }
    Ok(SolvePlan { spec, budget })
}

/// A solve's progress as the spinner shows it: the iteration, the residual or the gap, the
/// bounds at b0, the time.
pub(super) fn progress_message(p: &Progress) -> String {
    let measure = match (p.residual, p.gap) {
        (Some(r), _) => format!("  residual {r:.3e}"),
        (None, Some(g)) => format!("  gap {g:.3e}"),
        (None, None) => String::new(),
    };
    let bounds = match (p.lower_b0, p.upper_b0) {
        (Some(lo), Some(up)) => format!("  bounds [{lo:.6}, {up:.6}]"),
        (Some(lo), None) => format!("  lower {lo:.6}"),
        _ => String::new(),
    };
    format!(
        "iteration {}{measure}{bounds}  {:.1} s",
        p.iteration,
        p.elapsed.as_secs_f64()
    )
}

fn observer(bar: &ProgressBar) -> impl FnMut(&Progress) + '_ {
    move |p: &Progress| bar.set_message(progress_message(p))
}

/// Runs the plan's solver on `model`, its progress on `bar`.
pub fn run_solver(model: &Model, plan: &SolvePlan, bar: &ProgressBar) -> Result<Solved> {
    if model.planner().is_some() && plan.spec.solver.plans_online() {
        bar.set_message(format!("{}: estimating the value at b0", plan.spec));
    }
    Ok(tandem_io::solve_model(
        model,
        &plan.spec,
        &plan.budget,
        Spelling::Flag,
        observer(bar),
    )?)
}

/// The termination with what it was measured against, for the text report.
fn termination_text(report: &Report) -> String {
    let name = report.termination.as_str().to_string();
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

/// `tandem solve`.
pub fn solve(args: SolveArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let output = Output::flag("-o", &args.output);
    output.check(model_file(args.model.model.as_deref()))?;
    let flags = RunFlags {
        epsilon: args.epsilon,
        max_iterations: args.max_iterations,
        time_limit: args.time_limit,
        max_bytes: args.model.max_memory,
        sweep: args.sweep.clone(),
        resolution: args.resolution,
    };
    let plan = plan(&args.solver, &flags, Arc::clone(&interrupt))?;
    // The online planners never enumerate a scenario: they plan on its generative model.
    let enumerate = if plan.spec.solver.plans_online() {
        Enumerate::Never
    } else {
        Enumerate::Always
    };
    let model = model_as(&args.model, enumerate, &interrupt)?;
    check_values(&model)?;
    crate::keep_results_on_interrupt();
    let bar = spinner(&format!("solving {} with {}", model.label(), plan.spec));
    let solved = with_threads(args.threads, || run_solver(&model, &plan, &bar))??;
    bar.finish_and_clear();
    let file = tandem_io::policy_file(&model, &solved)?;
    let bytes = save_policy(&output, &file)?;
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
            format!("{} ({})", args.output.display(), Bytes(bytes)),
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
