//! Running a solver by name on a loaded model, with a progress bar and an interrupt flag,
//! and turning its result into a policy file.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use tandem_solvers::policy_file::{AlphaVectorTable, PolicyFile, PolicyPayload};
use tandem_solvers::{
    BeliefMdpConfig, Progress, Report, Sweep, Termination, solve_belief_mdp, solve_mmdp, solve_qmdp,
};

use crate::UsageError;
use crate::load::Model;

/// The solvers the command line knows, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverName {
    /// QMDP.
    Qmdp,
    /// The MMDP over joint actions (scenarios only).
    Mmdp,
    /// The Freudenthal belief-grid MDP.
    BeliefMdp,
}

impl SolverName {
    /// Every solver, in order.
    pub const ALL: [SolverName; 3] = [SolverName::Qmdp, SolverName::Mmdp, SolverName::BeliefMdp];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SolverName::Qmdp => "qmdp",
            SolverName::Mmdp => "mmdp",
            SolverName::BeliefMdp => "belief-mdp",
        }
    }
}

impl fmt::Display for SolverName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown solver name, with the nearest known one.
#[derive(Clone, Debug, thiserror::Error)]
#[error("unknown solver `{name}`{hint}; the solvers are {known}")]
pub struct UnknownSolver {
    name: String,
    hint: String,
    known: String,
}

impl FromStr for SolverName {
    type Err = UnknownSolver;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        if let Some(k) = SolverName::ALL.into_iter().find(|k| k.name() == s) {
            return Ok(k);
        }
        let names: Vec<&str> = SolverName::ALL.iter().map(|k| k.name()).collect();
        Err(UnknownSolver {
            name: s.to_string(),
            hint: tandem_humans::nearest(s, &names)
                .map(|n| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default(),
            known: names.join(", "),
        })
    }
}

/// How to run a solver.
pub struct SolveConfig {
    /// Which solver.
    pub solver: SolverName,
    /// The belief-MDP's resolution.
    pub resolution: u32,
    /// The sweep order.
    pub sweep: Sweep,
    /// When to stop.
    pub termination: Termination,
    /// The memory limit of the belief grid.
    pub max_bytes: u64,
}

impl SolveConfig {
    /// Validates the solver flags.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        solver: SolverName,
        resolution: Option<u32>,
        epsilon: f64,
        time_limit: Option<f64>,
        max_iterations: Option<u64>,
        sweep: &str,
        max_bytes: u64,
        interrupt: Arc<AtomicBool>,
    ) -> Result<SolveConfig> {
        let sweep = match sweep {
            "gauss-seidel" => Sweep::GaussSeidel,
            "jacobi" => Sweep::Jacobi,
            other => {
                return Err(UsageError(format!(
                    "unknown sweep `{other}`; the sweeps are gauss-seidel and jacobi"
                ))
                .into());
            }
        };
        if resolution.is_some() && solver != SolverName::BeliefMdp {
            return Err(UsageError(format!(
                "--resolution applies to belief-mdp only, not to {solver}"
            ))
            .into());
        }
        let resolution = resolution.unwrap_or(2);
        if resolution == 0 {
            return Err(UsageError("--resolution must be at least 1".into()).into());
        }
        let mut termination = Termination::new(epsilon)
            .map_err(|e| UsageError(format!("--epsilon {epsilon}: {e}")))?
            .interrupt(interrupt);
        if let Some(s) = time_limit {
            if !(s.is_finite() && s > 0.0) {
                return Err(UsageError(format!(
                    "--time-limit {s}: the time limit must be a positive number of seconds"
                ))
                .into());
            }
            termination = termination.time_limit(Duration::from_secs_f64(s));
        }
        if let Some(n) = max_iterations {
            termination = termination.max_iterations(n);
        }
        Ok(SolveConfig {
            solver,
            resolution,
            sweep,
            termination,
            max_bytes,
        })
    }
}

/// A progress spinner on stderr (hidden when stderr is not a terminal).
pub fn spinner(prefix: &str) -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {prefix} {msg}").expect("a valid template"),
    );
    bar.set_prefix(prefix.to_string());
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

fn observer(bar: &ProgressBar) -> impl FnMut(&Progress) + '_ {
    move |p: &Progress| {
        bar.set_message(format!(
            "iteration {}  residual {:.3e}  {:.1} s",
            p.iteration,
            p.residual,
            p.elapsed.as_secs_f64()
        ))
    }
}

/// Runs the solver and returns its report and the policy file to save.
pub fn solve(
    model: &Model,
    config: &SolveConfig,
    bar: &ProgressBar,
) -> Result<(Report, PolicyFile)> {
    let momdp = model.momdp();
    let t = &config.termination;
    match config.solver {
        SolverName::Qmdp => {
            let solved = solve_qmdp(momdp, config.sweep, t, observer(bar))?;
            let payload =
                PolicyPayload::AlphaVectors(AlphaVectorTable::from_policy(&solved.policy));
            let file = PolicyFile::new(&solved.report, momdp, payload);
            Ok((solved.report, file))
        }
        SolverName::Mmdp => {
            let Some(domain) = model.domain() else {
                bail!(UsageError(format!(
                    "mmdp needs a scenario (it plans joint actions of the robot and the \
                     human); {} is a plain POMDP",
                    model.label()
                )));
            };
            let joint = domain.mmdp();
            let solved = solve_mmdp(&joint, 5, 5, config.sweep, t, observer(bar))?;
            let payload = PolicyPayload::JointAction(solved.policy.clone());
            let file = PolicyFile::new(&solved.report, momdp, payload);
            Ok((solved.report, file))
        }
        SolverName::BeliefMdp => {
            let mut bm = BeliefMdpConfig::new(config.resolution, config.sweep);
            bm.max_bytes = config.max_bytes;
            let solved = solve_belief_mdp(momdp, &bm, t, observer(bar))?;
            let payload = PolicyPayload::BeliefGrid(solved.policy.to_values());
            let file = PolicyFile::new(&solved.report, momdp, payload);
            Ok((solved.report, file))
        }
    }
}
