//! The solver framework: a [`Solver`] performs one iteration per [`Solver::step`]; the shared
//! loop of [`run`] owns termination (residual target, iteration cap, wall-time limit, an
//! interrupt flag), calls the observer after every iteration and writes the [`Report`].

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::error::SolverError;
use crate::sweep::Sweep;

/// One solver: its state between iterations, the step that advances it, and the policy it
/// gives at the end.
///
/// A solver never decides when to stop; [`run`] does. `finish` must give a usable policy
/// from whatever state the solver is in, even before its first step.
pub trait Solver {
    /// The policy (or other result) the solver produces.
    type Output;

    /// The solver's name, as reports and policy files give it (`"qmdp"`, ...).
    fn name(&self) -> &'static str;

    /// The solver's own parameters, for the report and the policy file.
    fn parameters(&self) -> SolverParameters;

    /// Performs one iteration (one sweep) and returns the residual after it, or the bound
    /// gap for a bounded solver: the quantity [`Termination`]'s target applies to.
    fn step(&mut self) -> f64;

    /// The policy from the current state, with the solver's values at b0.
    fn finish(self) -> Solution<Self::Output>;

    /// The lower and upper bounds at b0 the solver holds now, for solvers that keep bounds
    /// (an infinite upper bound when it keeps only a lower one); the observer sees them after
    /// every iteration.
    fn bounds_b0(&self) -> Option<(f64, f64)> {
        None
    }

    /// The bytes the solver's growing structures (belief trees, point sets, vector sets)
    /// hold now, for solvers whose memory grows with every iteration; [`run`] stops with
    /// [`TerminationReason::MemoryLimit`] once it reaches [`Termination::memory_limit`].
    /// Solvers of fixed size return `None`: their size is checked before they are built.
    /// `Some(usize::MAX)` says the solver cannot go on within its own memory budget (an
    /// iteration it abandoned would have needed more); the loop then stops even without a
    /// limit.
    fn memory_bytes(&self) -> Option<usize> {
        None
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
}

/// The parameters a solver was run with (besides the termination settings), as reports and
/// policy files record them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
#[serde(rename_all = "kebab-case")]
pub enum SolverParameters {
    /// MDP value iteration on the full state.
    ValueIteration {
        /// The sweep kind.
        sweep: Sweep,
    },
    /// QMDP.
    Qmdp {
        /// The sweep kind.
        sweep: Sweep,
    },
    /// MMDP over joint actions `a_r * human_actions + a_h`.
    Mmdp {
        /// The sweep kind.
        sweep: Sweep,
        /// The number of robot actions.
        robot_actions: usize,
        /// The number of human actions.
        human_actions: usize,
    },
    /// The Freudenthal belief-grid MDP.
    BeliefMdp {
        /// The sweep kind.
        sweep: Sweep,
        /// The grid resolution m.
        resolution: u32,
    },
    /// The fast informed bound.
    Fib {
        /// The sweep kind.
        sweep: Sweep,
    },
    /// The best blind policy.
    Blind {
        /// The sweep kind.
        sweep: Sweep,
    },
    /// Point-based value iteration.
    Pbvi(crate::point_based::PbviConfig),
    /// Perseus.
    Perseus(crate::point_based::PerseusConfig),
    /// Heuristic search with bounds (SARSOP style).
    Sarsop(crate::search::SarsopConfig),
    /// Exact value iteration with incremental pruning.
    Exact(crate::exact::ExactConfig),
    /// POMCP, the online planner (no offline work).
    Pomcp {
        /// The planner's settings.
        config: crate::pomcp::PomcpConfig,
        /// The seed of the estimate at b0.
        seed: u64,
    },
}

/// When the loop of [`run`] stops.
///
/// The residual target is required; the iteration cap, the time limit and the interrupt flag
/// are optional and off unless set.
#[derive(Clone, Debug)]
pub struct Termination {
    residual_target: f64,
    max_iterations: Option<u64>,
    time_limit: Option<Duration>,
    memory_limit: Option<usize>,
    interrupt: Option<Arc<AtomicBool>>,
}

impl Termination {
    /// Stops once an iteration's residual (or gap) is at most `residual_target`, which must
    /// be finite and non-negative.
    pub fn new(residual_target: f64) -> Result<Termination, SolverError> {
        if !residual_target.is_finite() || residual_target < 0.0 {
            return Err(SolverError::InvalidParameter {
                name: "residual target",
                reason: format!("{residual_target} is not a finite number at least 0"),
            });
        }
        Ok(Termination {
            residual_target,
            max_iterations: None,
            time_limit: None,
            memory_limit: None,
            interrupt: None,
        })
    }

    /// Also stops after `n` iterations.
    pub fn max_iterations(mut self, n: u64) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Also stops once `limit` has elapsed (checked between iterations).
    pub fn time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }

    /// Also stops once a growing solver's structures hold `bytes` or more (see
    /// [`Solver::memory_bytes`]; checked between iterations), keeping what it has.
    pub fn memory_limit(mut self, bytes: usize) -> Self {
        self.memory_limit = Some(bytes);
        self
    }

    /// The memory limit, if any.
    pub fn memory_limit_bytes(&self) -> Option<usize> {
        self.memory_limit
    }

    /// Also stops once `flag` is set (checked between iterations), e.g. by a Ctrl-C
    /// handler.
    pub fn interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// The residual target.
    pub fn residual_target(&self) -> f64 {
        self.residual_target
    }

    /// The time limit, if any.
    pub fn time_limit_duration(&self) -> Option<Duration> {
        self.time_limit
    }

    /// The interrupt flag, if any.
    pub fn interrupt_flag(&self) -> Option<&Arc<AtomicBool>> {
        self.interrupt.as_ref()
    }

    /// Whether the interrupt flag is set or the time limit, counted from `started`, has
    /// passed: what a solver's long set-up checks to stop early.
    pub fn stop_requested(&self, started: Instant) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
            || self
                .time_limit
                .is_some_and(|limit| started.elapsed() >= limit)
    }
}

/// Why the loop stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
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
}

impl std::fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TerminationReason::Converged => "converged",
            TerminationReason::IterationLimit => "iteration limit reached",
            TerminationReason::TimeLimit => "time limit reached",
            TerminationReason::Interrupted => "interrupted",
            TerminationReason::MemoryLimit => "memory limit reached",
        })
    }
}

/// What the observer is told after every iteration.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// The solver's name.
    pub solver: &'static str,
    /// Iterations done so far (1 after the first).
    pub iteration: u64,
    /// The residual (or bound gap) after this iteration.
    pub residual: f64,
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
    /// The solver's parameters.
    pub parameters: SolverParameters,
    /// The residual target it ran to.
    pub residual_target: f64,
    /// Why it stopped.
    pub termination: TerminationReason,
    /// Iterations (sweeps) done.
    pub iterations: u64,
    /// The residual (or bound gap) of the last iteration; infinite if none ran.
    pub residual: f64,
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

/// A policy and the report of the run that computed it.
#[derive(Clone, Debug)]
pub struct Solved<P> {
    /// The policy.
    pub policy: P,
    /// The report.
    pub report: Report,
}

/// Runs `solver` until `termination` says stop, calling `observer` after every iteration,
/// and returns its policy with the report. The clock starts now.
pub fn run<S: Solver>(
    solver: S,
    termination: &Termination,
    observer: impl FnMut(&Progress),
) -> Solved<S::Output> {
    run_since(Instant::now(), solver, termination, observer)
}

/// [`run`] with the clock started at `started`, so that a solver's set-up (building a grid,
/// say) counts against the time limit and in the report.
///
/// Checks, before each iteration, in this order: the interrupt flag, the iteration cap, the
/// time limit, the memory limit; after each iteration, the residual target. So an interrupt set before the
/// first iteration stops at once, with the solver's initial policy.
pub fn run_since<S: Solver>(
    started: Instant,
    mut solver: S,
    termination: &Termination,
    mut observer: impl FnMut(&Progress),
) -> Solved<S::Output> {
    let name = solver.name();
    let parameters = solver.parameters();
    let mut iterations = 0u64;
    let mut residual = f64::INFINITY;
    let termination_reason = loop {
        if termination
            .interrupt
            .as_ref()
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
        {
            break TerminationReason::Interrupted;
        }
        if termination
            .max_iterations
            .is_some_and(|cap| iterations >= cap)
        {
            break TerminationReason::IterationLimit;
        }
        if termination
            .time_limit
            .is_some_and(|limit| started.elapsed() >= limit)
        {
            break TerminationReason::TimeLimit;
        }
        if let Some(bytes) = solver.memory_bytes()
            && (bytes == usize::MAX || termination.memory_limit.is_some_and(|l| bytes >= l))
        {
            break TerminationReason::MemoryLimit;
        }
        residual = solver.step();
        iterations += 1;
        let bounds = solver.bounds_b0();
        observer(&Progress {
            solver: name,
            iteration: iterations,
            residual,
            elapsed: started.elapsed(),
            lower_b0: bounds.map(|b| b.0),
            upper_b0: bounds.map(|b| b.1).filter(|u| u.is_finite()),
        });
        if residual <= termination.residual_target {
            break TerminationReason::Converged;
        }
    };
    let solution = solver.finish();
    Solved {
        policy: solution.policy,
        report: Report {
            solver: name.to_string(),
            parameters,
            residual_target: termination.residual_target,
            termination: termination_reason,
            iterations,
            residual,
            elapsed_seconds: started.elapsed().as_secs_f64(),
            value_b0: solution.value_b0,
            lower_b0: solution.lower_b0,
            upper_b0: solution.upper_b0,
            grid_vertices: solution.grid_vertices,
        },
    }
}
