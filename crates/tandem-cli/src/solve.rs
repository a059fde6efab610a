//! From `tandem solve`'s flags to the catalog's [`SolverSpec`] and a [`Budget`], built once,
//! and running it on a loaded model with a progress spinner.
//!
//! The solver names come from the catalog ([`SolverKind::NAMES`]); this module only maps the
//! flags of solvers with settings onto their settings, refusing a flag given to a solver it
//! does not apply to.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use indicatif::ProgressBar;
use tandem_solvers::{
    Budget, DecisionBudget, POMCP_MAX_PARTICLES, Problem, Progress, Rollout, Solved, SolverError,
    SolverKind, SolverSpec, Sweep, Target, solve, solve_online,
};

use crate::UsageError;
use crate::cli::{RolloutArg, SolverArgs, SweepArg, TargetGap};
use crate::load::Model;

/// What a solve runs: the specification and the budget, validated from the flags.
pub struct SolvePlan {
    /// The solver, its settings and its target.
    pub spec: SolverSpec,
    /// The deadline, interrupt flag and memory limit.
    pub budget: Budget,
}

/// The solver-independent flags of a solve.
pub struct RunFlags {
    /// `--epsilon`: the residual target of the solvers that converge on a residual.
    pub epsilon: f64,
    /// `--max-iterations`.
    pub max_iterations: Option<u64>,
    /// `--time-limit`, in seconds.
    pub time_limit: Option<f64>,
    /// `--max-memory`, in bytes.
    pub max_bytes: u64,
    /// `--sweep`.
    pub sweep: Option<SweepArg>,
    /// `--resolution`.
    pub resolution: Option<u32>,
}

impl From<SweepArg> for Sweep {
    fn from(s: SweepArg) -> Sweep {
        match s {
            SweepArg::GaussSeidel => Sweep::GaussSeidel,
            SweepArg::Jacobi => Sweep::Jacobi,
        }
    }
}

/// A flag given to a solver it does not apply to.
fn not_for(flag: &str, applies: &str, solver: &str) -> anyhow::Error {
    UsageError(format!("{flag} applies to {applies} only, not to {solver}")).into()
}

/// Refuses 0 for a flag that counts something.
fn at_least_one(flag: &str, value: Option<u64>) -> Result<()> {
    if value == Some(0) {
        return Err(UsageError(format!("{flag} must be at least 1")).into());
    }
    Ok(())
}

/// Refuses POMCP particle counts over [`POMCP_MAX_PARTICLES`], naming the flag that sets
/// them: `--particles`, or `--simulations` when the particles default to the simulations.
fn check_particles(simulations: Option<u32>, particles: Option<u32>) -> Result<()> {
    match (simulations, particles) {
        (_, Some(p)) if p > POMCP_MAX_PARTICLES => Err(UsageError(format!(
            "--particles {p}: pomcp draws at most {POMCP_MAX_PARTICLES} (2^24) particles per \
             decision"
        ))
        .into()),
        (Some(n), None) if n > POMCP_MAX_PARTICLES => Err(UsageError(format!(
            "--simulations {n}: --particles defaults to the simulations, and pomcp draws at \
             most {POMCP_MAX_PARTICLES} (2^24) particles per decision; give --particles N with \
             N at most {POMCP_MAX_PARTICLES}"
        ))
        .into()),
        _ => Ok(()),
    }
}

/// The specification the flags describe: the named solver with its defaults, then each
/// flag applied to the setting it names.
pub fn spec_from_flags(args: &SolverArgs, flags: &RunFlags) -> Result<SolverSpec> {
    let mut spec: SolverSpec = args
        .solver
        .parse()
        .map_err(|e: tandem_solvers::UnknownSolver| UsageError(e.to_string()))?;
    let name = spec.name();
    at_least_one("--points", args.points.map(|p| p as u64))?;
    at_least_one("--simulations", args.simulations.map(u64::from))?;
    at_least_one("--time-per-step", args.time_per_step)?;
    at_least_one("--particles", args.particles.map(u64::from))?;
    at_least_one("--depth", args.depth.map(u64::from))?;
    at_least_one("--resolution", flags.resolution.map(u64::from))?;
    at_least_one("--max-iterations", flags.max_iterations)?;
    if matches!(spec.solver, SolverKind::Pomcp(_)) {
        check_particles(args.simulations, args.particles)?;
    }
    if let Some(sweep) = flags.sweep {
        match spec.solver.sweep_mut() {
            Some(s) => *s = sweep.into(),
            None => {
                return Err(not_for(
                    "--sweep",
                    "the value-iteration solvers (qmdp, mmdp, belief-mdp, fib, blind, \
                     value-iteration)",
                    name,
                ));
            }
        }
    }
    if let Some(m) = flags.resolution {
        match &mut spec.solver {
            SolverKind::BeliefMdp(c) => c.resolution = m,
            _ => return Err(not_for("--resolution", "belief-mdp", name)),
        }
    }
    if let Some(seed) = args.seed {
        match &mut spec.solver {
            SolverKind::Pbvi(c) => c.seed = seed,
            SolverKind::Perseus(c) => c.seed = seed,
            SolverKind::Pomcp(s) => s.seed = seed,
            SolverKind::Online(s) => s.seed = seed,
            _ => return Err(not_for("--seed", "pbvi, perseus, pomcp and online", name)),
        }
    }
    if let Some(points) = args.points {
        match &mut spec.solver {
            SolverKind::Pbvi(c) => c.max_points = points,
            SolverKind::Perseus(c) => c.points = points,
            _ => return Err(not_for("--points", "pbvi and perseus", name)),
        }
    }
    if let Some(upper) = args.upper {
        match &mut spec.solver {
            SolverKind::Sarsop(c) => c.upper = upper,
            _ => return Err(not_for("--upper", "sarsop", name)),
        }
    }
    if let Some(c) = args.exploration
        && !(c.is_finite() && c >= 0.0)
    {
        return Err(UsageError(format!(
            "--exploration {c}: the exploration constant must be a finite number at least 0"
        ))
        .into());
    }
    let online_flags = [
        (
            "--simulations",
            args.simulations.is_some(),
            "pomcp and online",
        ),
        ("--depth", args.depth.is_some(), "pomcp and online"),
        (
            "--rollout-depth",
            args.rollout_depth.is_some(),
            "pomcp and online",
        ),
        (
            "--exploration",
            args.exploration.is_some(),
            "pomcp and online",
        ),
        ("--particles", args.particles.is_some(), "pomcp"),
        ("--rollout", args.rollout.is_some(), "pomcp"),
        ("--time-per-step", args.time_per_step.is_some(), "online"),
        (
            "--decision-memory",
            args.decision_memory.is_some(),
            "online",
        ),
    ];
    let refuse_others = |applies: &[&str]| -> Result<()> {
        match online_flags
            .iter()
            .find(|(_, given, to)| *given && !applies.contains(to))
        {
            Some((flag, _, to)) => Err(not_for(flag, to, name)),
            None => Ok(()),
        }
    };
    match &mut spec.solver {
        SolverKind::Pomcp(s) => {
            refuse_others(&["pomcp and online", "pomcp"])?;
            if let Some(n) = args.simulations {
                s.simulations = n;
            }
            s.particles = args.particles;
            s.depth = args.depth;
            s.rollout_depth = args.rollout_depth;
            s.rollout = args.rollout.map(|r| match r {
                RolloutArg::Model => Rollout::Model,
                RolloutArg::Uniform => Rollout::Uniform,
            });
            s.exploration = args.exploration;
        }
        SolverKind::Online(s) => {
            refuse_others(&["pomcp and online", "online"])?;
            let c = &mut s.planner;
            if let Some(n) = args.simulations {
                c.budget = DecisionBudget::Simulations(n);
            }
            if let Some(millis) = args.time_per_step {
                c.budget = DecisionBudget::Time { millis };
            }
            c.max_depth = args.depth;
            if let Some(d) = args.rollout_depth {
                c.rollout_depth = d;
            }
            if let Some(e) = args.exploration {
                c.exploration = e;
            }
            if let Some(bytes) = args.decision_memory {
                c.max_tree_bytes = bytes;
            }
            c.check().map_err(|e| UsageError(format!("online: {e}")))?;
        }
        _ => refuse_others(&[])?,
    }
    match (spec.solver.measures_gap(), args.target_gap) {
        (true, Some(TargetGap::Absolute(g))) => spec = spec.with_target(Target::Gap(g)),
        (true, Some(TargetGap::Relative(g))) => spec = spec.with_target(Target::RelativeGap(g)),
        (true, None) => {}
        (false, Some(_)) => return Err(not_for("--target-gap", "sarsop", name)),
        (false, None) => {
            if !(flags.epsilon.is_finite() && flags.epsilon >= 0.0) {
                return Err(UsageError(format!(
                    "--epsilon {}: the residual target must be a finite number at least 0",
                    flags.epsilon
                ))
                .into());
            }
            spec = spec.with_target(Target::Residual(flags.epsilon));
        }
    }
    if let Some(n) = flags.max_iterations {
        spec = spec.max_iterations(n);
    }
    Ok(spec)
}

/// The budget the flags describe: the time limit, the interrupt flag, and `--max-memory` as
/// the limit of what the solvers grow (and of belief grids).
pub fn budget_from_flags(flags: &RunFlags, interrupt: Arc<AtomicBool>) -> Result<Budget> {
    let mut budget = Budget::unlimited()
        .with_interrupt(interrupt)
        .with_memory_limit(usize::try_from(flags.max_bytes).unwrap_or(usize::MAX));
    if let Some(s) = flags.time_limit {
        budget = budget.with_time_limit(crate::flags::time_limit(s)?);
    }
    Ok(budget)
}

/// The specification and budget of a solve, from its flags.
pub fn plan(args: &SolverArgs, flags: &RunFlags, interrupt: Arc<AtomicBool>) -> Result<SolvePlan> {
    Ok(SolvePlan {
        spec: spec_from_flags(args, flags)?,
        budget: budget_from_flags(flags, interrupt)?,
    })
}

fn observer(bar: &ProgressBar) -> impl FnMut(&Progress) + '_ {
    move |p: &Progress| {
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
        bar.set_message(format!(
            "iteration {}{measure}{bounds}  {:.1} s",
            p.iteration,
            p.elapsed.as_secs_f64()
        ))
    }
}

/// Runs the plan's solver on `model`: the MOMDP, with the domain's joint-action model for the
/// MMDP (which a plain POMDP does not have); an online planner on a scenario that was not
/// enumerated plans on its generative model.
pub fn run_solver(model: &Model, plan: &SolvePlan, bar: &ProgressBar) -> Result<Solved> {
    if let Some(planner) = model.planner()
        && plan.spec.solver.is_online()
    {
        bar.set_message(format!("{}: estimating the value at b0", plan.spec));
        return Ok(solve_online(
            &plan.spec,
            Arc::clone(planner) as _,
            &plan.budget,
        )?);
    }
    let mut problem = Problem::new(Arc::clone(model.momdp()?));
    if matches!(plan.spec.solver, SolverKind::Mmdp { .. }) {
        let Some(domain) = model.domain() else {
            return Err(UsageError(format!(
                "mmdp needs a scenario (it plans joint actions of the robot and the human); {} \
                 is a plain POMDP",
                model.label()
            ))
            .into());
        };
        problem = problem.with_joint(domain.joint_mdp());
    }
    solve(&plan.spec, &problem, &plan.budget, observer(bar)).map_err(grid_hint)
}

/// Names the flag behind the belief grid's limits: `--max-memory` sets the byte limit, and
/// the vertex limit is the most vertices a grid can number.
fn grid_hint(e: SolverError) -> anyhow::Error {
    match e {
        SolverError::GridTooManyBytes { .. } => anyhow::anyhow!("{e}; --max-memory sets the limit"),
        SolverError::GridTooLarge { .. } => {
            anyhow::anyhow!("{e}; that is the most vertices a grid can number")
        }
        other => other.into(),
    }
}
