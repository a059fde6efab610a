//! The run loop every iterative solver shares: a [`Solver`] performs one iteration per
//! [`Solver::step`] and says what happened as a [`Step`]; [`run`] owns when to stop (the
//! [`Convergence`] target and iteration cap, and the [`Budget`]'s deadline, interrupt flag and
//! memory limit), tells an observer about every completed iteration and writes the
//! [`Report`].
//!
//! This module knows no concrete solver: solvers depend on it, never the other way round.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::core::budget::{Budget, Stop};

/// What one call of [`Solver::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// A value-iteration-like iteration completed; its residual (the largest change of a
    /// value), to which a [`Target::Residual`] applies.
    Residual(f64),
    /// A bounded solver's iteration completed; its bounds at b0 now, to which a
    /// [`Target::Gap`] or [`Target::RelativeGap`] applies.
    Gap {
        /// The lower bound at b0.
        lower: f64,
        /// The upper bound at b0.
        upper: f64,
    },
    /// An iteration completed, but there is nothing yet to converge on (a point set that is
    /// still growing, say): the run cannot stop as converged after it.
    Incomplete,
    /// The iteration was abandoned for this reason and the solver kept its last complete
    /// state: it is not counted.
    Stopped(Stop),
}

/// When a run counts as converged.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// A [`Step::Residual`] at most this.
    Residual(f64),
    /// A [`Step::Gap`] whose `upper - lower` is at most this.
    Gap(f64),
    /// A [`Step::Gap`] whose `(upper - lower) / |lower|` is at most this (never while the
    /// lower bound is 0 and the gap is not).
    RelativeGap(f64),
}

impl Target {
    /// The target's number (a residual, a gap or a fraction).
    pub fn value(self) -> f64 {
        match self {
            Target::Residual(v) | Target::Gap(v) | Target::RelativeGap(v) => v,
        }
    }

    /// Whether it applies to gaps (and not to residuals).
    pub fn is_gap(self) -> bool {
        !matches!(self, Target::Residual(_))
    }

    /// Whether `step` meets the target. A step of the other kind never does.
    pub fn met_by(self, step: Step) -> bool {
        match (self, step) {
            (Target::Residual(t), Step::Residual(r)) => r <= t,
            (Target::Gap(t), Step::Gap { lower, upper }) => (upper - lower).max(0.0) <= t,
            (Target::RelativeGap(t), Step::Gap { lower, upper }) => relative_gap(lower, upper) <= t,
            _ => false,
        }
    }
}

/// `(upper - lower) / |lower|`, 0 when the gap is 0 (infinite while the lower bound is 0 and
/// the gap is not).
pub fn relative_gap(lower: f64, upper: f64) -> f64 {
    let gap = (upper - lower).max(0.0);
    if gap == 0.0 { 0.0 } else { gap / lower.abs() }
}

/// When the loop of [`run`] stops as converged, and after how many iterations at most.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// The target the last step must meet.
    pub target: Target,
    /// Stop after this many completed iterations.
    pub max_iterations: Option<u64>,
}

impl Convergence {
    /// A residual target, no iteration cap.
    pub fn residual(target: f64) -> Convergence {
        Convergence {
            target: Target::Residual(target),
            max_iterations: None,
        }
    }

    /// An absolute gap target, no iteration cap.
    pub fn gap(target: f64) -> Convergence {
        Convergence {
            target: Target::Gap(target),
            max_iterations: None,
        }
    }

    /// The same, stopping after `n` iterations at most.
    pub fn max_iterations(mut self, n: u64) -> Convergence {
        self.max_iterations = Some(n);
        self
    }
}

/// One iterative solver: its state between iterations, the step that advances it, and the
/// policy it gives at the end.
///
/// A solver never decides when to stop; [`run`] does. `finish` must give a usable policy
/// from whatever state the solver is in, even before its first step. A step that runs long
/// checks the budget it is handed and, when told to stop, returns [`Step::Stopped`] with its
/// last complete state kept.
pub trait Solver {
    /// The policy the solver produces.
    type Output;

    /// The solver's name, as reports and policy files give it (`"qmdp"`, ...).
    fn name(&self) -> &'static str;

    /// Performs one iteration within `budget`.
    fn step(&mut self, budget: &Budget) -> Step;

    /// The policy from the current state, with the solver's values at b0.
    fn finish(self) -> Solution<Self::Output>;

    /// The lower and upper bounds at b0 the solver holds now, for solvers that keep bounds
    /// (an infinite upper bound when it keeps only a lower one); the observer sees them after
    /// every iteration.
    fn bounds_b0(&self) -> Option<(f64, f64)> {
        None
    }

    /// The heap bytes the solver's growing structures (belief trees, point sets, vector
    /// sets) hold now; [`run`] stops with [`TerminationReason::MemoryLimit`] once they reach
    /// the budget's limit. Solvers of fixed size keep the default, 0: their size is checked
    /// before they are built.
    fn memory_bytes(&self) -> usize {
        0
    }
}

/// What a solver hands back when the loop stops.
#[derive(Clone, Debug)]
pub struct Solution<P> {
    /// The policy.
    pub policy: P,
    /// The solver's value at the initial belief.
    pub value_b0: f64,
    /// A lower bound at b0, for solvers that keep one.
    pub lower_b0: Option<f64>,
    /// An upper bound at b0, for solvers that keep one.
    pub upper_b0: Option<f64>,
    /// The number of belief-grid vertices, for grid solvers.
    pub grid_vertices: Option<usize>,
}

impl<P> Solution<P> {
    /// A solution with a value at b0 and no bounds or grid.
    pub fn new(policy: P, value_b0: f64) -> Self {
        Solution {
            policy,
            value_b0,
            lower_b0: None,
            upper_b0: None,
            grid_vertices: None,
        }
    }

    /// The same solution with another policy.
    pub fn map<Q>(self, f: impl FnOnce(P) -> Q) -> Solution<Q> {
        Solution {
            policy: f(self.policy),
            value_b0: self.value_b0,
            lower_b0: self.lower_b0,
            upper_b0: self.upper_b0,
            grid_vertices: self.grid_vertices,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum TerminationReason {
    /// The residual (or gap) reached the target.
    Converged,
    /// The iteration cap was reached first.
    IterationLimit,
    /// The time limit was reached first.
    TimeLimit,
    /// The interrupt flag was set.
    Interrupted,
    /// A growing solver's structures reached the memory limit.
    MemoryLimit,
    /// The solver plans online, at every decision: it did no offline work to converge.
    Online,
}

impl From<Stop> for TerminationReason {
    fn from(stop: Stop) -> Self {
        match stop {
            Stop::Interrupted => TerminationReason::Interrupted,
            Stop::TimeLimit => TerminationReason::TimeLimit,
            Stop::MemoryLimit => TerminationReason::MemoryLimit,
        }
    }
}

impl TerminationReason {
    /// The reason's one name, kebab-case, as every front end and file writes it:
    /// `converged`, `iteration-limit`, `time-limit`, `interrupted`, `memory-limit`, `online`.
    pub fn as_str(self) -> &'static str {
        match self {
            TerminationReason::Converged => "converged",
            TerminationReason::IterationLimit => "iteration-limit",
            TerminationReason::TimeLimit => "time-limit",
            TerminationReason::Interrupted => "interrupted",
            TerminationReason::MemoryLimit => "memory-limit",
            TerminationReason::Online => "online",
        }
    }
}

impl std::fmt::Display for TerminationReason {
    /// [`TerminationReason::as_str`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What the observer is told after every completed iteration.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// The solver's name.
    pub solver: &'static str,
    /// Iterations completed so far (1 after the first).
    pub iteration: u64,
    /// The residual of this iteration, for solvers that measure one.
    pub residual: Option<f64>,
    /// The gap `upper - lower` at b0 after this iteration, for solvers that keep both bounds.
    pub gap: Option<f64>,
    /// Wall time since the run started (including any set-up the solver did first).
    pub elapsed: Duration,
    /// The lower bound at b0 after this iteration, for solvers that keep one.
    pub lower_b0: Option<f64>,
    /// The upper bound at b0 after this iteration, for solvers that keep one.
    pub upper_b0: Option<f64>,
}

/// What a run computed and why it stopped.
///
/// Its timing (`elapsed_seconds`) varies from run to run; snapshot tests must zero or redact
/// it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Report {
    /// The solver's name.
    pub solver: String,
    /// The target it ran to.
    pub target: Target,
    /// Why it stopped.
    pub termination: TerminationReason,
    /// Iterations (sweeps, stages, trials) completed; an abandoned one is not counted.
    pub iterations: u64,
    /// The residual of the last completed iteration, for solvers that measure one (`None`
    /// for bounded and online solvers, and before any iteration).
    pub residual: Option<f64>,
    /// The gap `upper - lower` at b0, where the solver keeps both bounds.
    pub gap_b0: Option<f64>,
    /// Wall time in seconds, set-up included.
    pub elapsed_seconds: f64,
    /// The solver's value at the initial belief.
    pub value_b0: f64,
    /// A lower bound at b0, for bounded solvers.
    pub lower_b0: Option<f64>,
    /// An upper bound at b0, for bounded solvers.
    pub upper_b0: Option<f64>,
    /// The number of belief-grid vertices, for grid solvers.
    pub grid_vertices: Option<usize>,
}

impl Report {
    /// The report of a solution computed without iterations (an online planner's estimate,
    /// say), with this termination.
    pub fn of_solution<P>(
        solver: &str,
        target: Target,
        termination: TerminationReason,
        started: Instant,
        solution: &Solution<P>,
    ) -> Report {
        Report {
            solver: solver.to_string(),
            target,
            termination,
            iterations: 0,
            residual: None,
            gap_b0: gap_of(solution.lower_b0, solution.upper_b0),
            elapsed_seconds: started.elapsed().as_secs_f64(),
            value_b0: solution.value_b0,
            lower_b0: solution.lower_b0,
            upper_b0: solution.upper_b0,
            grid_vertices: solution.grid_vertices,
        }
    }
}

fn gap_of(lower: Option<f64>, upper: Option<f64>) -> Option<f64> {
    match (lower, upper) {
        (Some(lo), Some(up)) if up.is_finite() && lo.is_finite() => Some((up - lo).max(0.0)),
        _ => None,
    }
}

/// A policy and the report of the run that computed it.
#[derive(Clone, Debug)]
pub struct RunOutput<P> {
    /// The policy.
    pub policy: P,
    /// The report.
    pub report: Report,
}

/// Runs `solver` until `convergence` or `budget` says stop, calling `observer` after every
/// completed iteration, and returns its policy with the report. The report's clock (and
/// nothing else: the budget's deadline is absolute) starts at `started`, so that a solver's
/// set-up counts in its time.
///
/// Checks, before each iteration, in this order: the interrupt flag, the iteration cap, the
/// deadline, the memory the solver holds; after each completed iteration, the target. So an
/// interrupt set before the first iteration stops at once, with the solver's initial policy.
pub fn run<S: Solver>(
    mut solver: S,
    convergence: &Convergence,
    budget: &Budget,
    started: Instant,
    mut observer: impl FnMut(&Progress),
) -> RunOutput<S::Output> {
    let name = solver.name();
    let mut iterations = 0u64;
    let mut residual = None;
    let termination = loop {
        if budget.interrupted() {
            break TerminationReason::Interrupted;
        }
        if convergence
            .max_iterations
            .is_some_and(|cap| iterations >= cap)
        {
            break TerminationReason::IterationLimit;
        }
        if budget.timed_out() {
            break TerminationReason::TimeLimit;
        }
        if budget.over_memory(solver.memory_bytes()) {
            break TerminationReason::MemoryLimit;
        }
        let step = solver.step(budget);
        if let Step::Stopped(stop) = step {
            break stop.into();
        }
        iterations += 1;
        residual = match step {
            Step::Residual(r) => Some(r),
            _ => None,
        };
        let bounds = solver.bounds_b0();
        let (lower, upper) = (
            bounds.map(|b| b.0),
            bounds.map(|b| b.1).filter(|u| u.is_finite()),
        );
        observer(&Progress {
            solver: name,
            iteration: iterations,
            residual,
            gap: gap_of(lower, upper),
            elapsed: started.elapsed(),
            lower_b0: lower,
            upper_b0: upper,
        });
        if convergence.target.met_by(step) {
            break TerminationReason::Converged;
        }
    };
    let solution = solver.finish();
    RunOutput {
        report: Report {
            solver: name.to_string(),
            target: convergence.target,
            termination,
            iterations,
            residual,
            gap_b0: gap_of(solution.lower_b0, solution.upper_b0),
            elapsed_seconds: started.elapsed().as_secs_f64(),
            value_b0: solution.value_b0,
            lower_b0: solution.lower_b0,
            upper_b0: solution.upper_b0,
            grid_vertices: solution.grid_vertices,
        },
        policy: solution.policy,
    }
}
