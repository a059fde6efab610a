//! Solving a loaded model as every front end does: the MOMDP (with the domain's joint
//! model for the MMDP), or an online planner on a scenario's generative model; its policy
//! file; and its report in the words of `tandem solve --json`, which the Python package's
//! `Report` and the studio give too.

use std::sync::Arc;

use serde_json::{Value, json};
use tandem_solvers::policy_file::PolicyFile;
use tandem_solvers::{
    Budget, Problem, Progress, Report, Solved, SolverError, SolverKind, SolverSpec, Spelling,
    Target, solve, solve_online,
};

use crate::error::{Error, Result};
use crate::source::Model;

/// Refuses a model whose discounted values could overflow (the solvers check it too; this
/// names the model and refuses before any work).
pub fn check_values(model: &Model) -> Result<()> {
    // A scenario that was not enumerated has the domain's validated constant rewards.
    let Ok(m) = model.momdp() else {
        return Ok(());
    };
    m.check_value_scale()
        .map_err(|e| Error::caused(model.label(), e))
}

/// Runs `spec` on `model` within `budget`: an online planner on a scenario that was not
/// enumerated plans on its generative model; the MMDP gets the domain's joint model (a
/// plain POMDP has none: refused). `spelling` names the memory limit in a belief grid's
/// refusal. A solver stopped before it had a policy is [`ErrorKind::Interrupted`] when the
/// budget's interrupt stopped it.
///
/// [`ErrorKind::Interrupted`]: crate::ErrorKind::Interrupted
pub fn solve_model(
    model: &Model,
    spec: &SolverSpec,
    budget: &Budget,
    spelling: Spelling,
    observer: impl FnMut(&Progress),
) -> Result<Solved> {
    let solved = if let Some(planner) = model.planner()
        && spec.solver.plans_online()
    {
        solve_online(spec, Arc::clone(planner) as _, budget)
    } else {
        let mut problem = Problem::new(Arc::clone(model.momdp()?));
        if matches!(spec.solver, SolverKind::Mmdp { .. }) {
            let Some(domain) = model.domain() else {
                return Err(Error::usage(format!(
                    "mmdp needs a scenario (it plans joint actions of the robot and the \
                     human); {} is a plain POMDP",
                    model.label()
                )));
            };
            problem = problem.with_joint(domain.joint_mdp());
        }
        solve(spec, &problem, budget, observer)
    };
    solved.map_err(|e| solver_error(e, spelling))
}

/// A solver's refusal in every front end's words: the belief grid's limits name their
/// setting, and a stop before any policy is an interrupt or a failure.
fn solver_error(e: SolverError, spelling: Spelling) -> Error {
    match e {
        SolverError::GridTooManyBytes { .. } => Error::failure(format!(
            "{e}; {} sets the limit",
            spelling.name("max-memory")
        )),
        SolverError::GridTooLarge { .. } => {
            Error::failure(format!("{e}; that is the most vertices a grid can number"))
        }
        SolverError::Stopped {
            stop: tandem_solvers::Stop::Interrupted,
            ..
        } => Error::interrupted(e.to_string()),
        other => Error::failure(other.to_string()),
    }
}

/// The policy file of a solve on `model`: for the generative model an online planner
/// planned on, or for the MOMDP.
pub fn policy_file(model: &Model, solved: &Solved) -> Result<PolicyFile> {
    Ok(match model.planner() {
        Some(p) => PolicyFile::of_online(solved, &**p),
        None => PolicyFile::of_solved(solved, model.momdp()?),
    })
}

/// The name of a target's kind: `residual`, `gap` or `relative-gap`.
pub fn target_kind(target: Target) -> &'static str {
    match target {
        Target::Residual(_) => "residual",
        Target::Gap(_) => "gap",
        Target::RelativeGap(_) => "relative-gap",
    }
}

/// A solve's report as `tandem solve --json` writes it (Python's `Report.to_dict` has the
/// same keys).
pub fn report_json(report: &Report) -> Value {
    json!({
        "solver": report.solver,
        "termination": report.termination.as_str(),
        "iterations": report.iterations,
        "residual": report.residual,
        "residual_target": report.target.value(),
        "target_kind": target_kind(report.target),
        "seconds": report.elapsed_seconds,
        "value_b0": report.value_b0,
        "lower_b0": report.lower_b0,
        "upper_b0": report.upper_b0,
        "gap_b0": report.gap_b0,
        "grid_vertices": report.grid_vertices,
    })
}
