//! Typed errors of the solvers: why a model or a parameter was refused before solving.

/// Why a solver refused to start.
///
/// Not converging is never an error: a solver that runs out of iterations, time or patience
/// returns its best policy with a [`crate::TerminationReason`] saying why it stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// The model's discount is 1 (or above, which a valid model never has).
    #[error(
        "{solver} refuses this model: its discount is {discount}, and a discounted solver \
         needs a discount below 1: without discounting, value iteration has no convergence \
         guarantee (the Bellman update is no longer a contraction, and values can grow \
         without bound), so it might never stop"
    )]
    Undiscounted {
        /// The solver that refused.
        solver: &'static str,
        /// The model's discount.
        discount: f64,
    },
    /// The belief grid would have more vertices than it can index.
    #[error(
        "the belief grid at resolution {resolution} would have {} vertices, more than the \
         {limit} a grid can index (lower the resolution)",
        count(*vertices)
    )]
    GridTooLarge {
        /// The resolution asked for.
        resolution: u32,
        /// The number of vertices it would have (saturating at `u128::MAX`).
        vertices: u128,
        /// The most vertices a grid may have.
        limit: u64,
    },
    /// The belief-grid MDP would need more memory than the budget's limit.
    #[error(
        "the belief-grid MDP at resolution {resolution} ({vertices} vertices) needs at least \
         {bytes} bytes, more than the memory limit of {limit} bytes (lower the resolution or \
         raise the limit)"
    )]
    GridTooManyBytes {
        /// The resolution asked for.
        resolution: u32,
        /// The number of grid vertices.
        vertices: u64,
        /// The bytes needed: an estimate before building, or what had been built when the
        /// limit was crossed.
        bytes: u64,
        /// The memory limit in bytes.
        limit: u64,
    },
    /// The solver needs something the problem does not have (the MMDP, a joint-action model
    /// of robot and human).
    #[error("{solver} cannot solve this problem: {reason}")]
    Unsupported {
        /// The solver.
        solver: &'static str,
        /// What is missing.
        reason: String,
    },
    /// The model is larger than the solver accepts (exact value iteration is for tiny models).
    #[error(
        "{solver} refuses this model: it has {size} {what}, more than the {limit} it accepts \
         ({solver} is exact and only practical on tiny models; use sarsop or pbvi instead)"
    )]
    ModelTooLarge {
        /// The solver that refused.
        solver: &'static str,
        /// What is too large (`"states"`, ...).
        what: &'static str,
        /// How many the model has.
        size: usize,
        /// The most the solver accepts.
        limit: usize,
    },
    /// A solver parameter is out of its range.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why it was refused.
        reason: String,
    },
    /// The model cannot be solved as it is (its values would overflow).
    #[error(transparent)]
    Model(#[from] tandem_pomdp::ModelError),
    /// The budget ran out (Ctrl-C, the deadline) before the solver had any policy to return.
    #[error("{stop} while {during}, before there was any policy to keep")]
    Stopped {
        /// What the solver was doing.
        during: &'static str,
        /// Why it stopped.
        stop: crate::core::budget::Stop,
    },
}

/// A vertex count for a message: exact, or a floor when it saturated.
fn count(vertices: u128) -> String {
    if vertices == u128::MAX {
        format!("more than {:.1e}", u128::MAX as f64)
    } else {
        vertices.to_string()
    }
}

/// Refuses an undiscounted model on behalf of `solver`.
pub(crate) fn check_discounted(solver: &'static str, discount: f64) -> Result<(), SolverError> {
    if discount < 1.0 {
        Ok(())
    } else {
        Err(SolverError::Undiscounted { solver, discount })
    }
}
