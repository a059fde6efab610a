//! The bounds of numeric flags that clap's types do not express: time limits that fit a
//! clock and a sane number of threads (`tandem-io`'s rules, which Python shares), the cap on
//! a derived horizon. Each refusal is a usage error (exit 2) naming the flag and the bound.

use std::time::Duration;

use anyhow::Result;
use tandem_io::Spelling;

/// The longest horizon derived from a `.pomdp` model's discount (the steps until γ^t falls
/// below 1e-3): 100,000 steps, which a discount of 0.99993 already reaches. A discount
/// closer to 1 would make every episode run for billions of steps.
pub const MAX_DEFAULT_HORIZON: u32 = 100_000;

/// `--time-limit S` as a duration: finite, positive, at most
/// [`tandem_io::MAX_TIME_LIMIT_SECONDS`].
pub fn time_limit(seconds: f64) -> Result<Duration> {
    Ok(tandem_io::time_limit(seconds, Spelling::Flag)?)
}

/// `--threads T`: at least 1 and at most [`tandem_io::MAX_THREADS`].
pub fn threads(n: usize) -> Result<usize> {
    Ok(tandem_io::threads(n as u64, Spelling::Flag)?)
}

/// The horizon of a `.pomdp` model with discount `gamma` in (0, 1): the steps until γ^t
/// falls below 1e-3, capped at [`MAX_DEFAULT_HORIZON`] with a warning that says so.
pub fn default_horizon(label: &str, gamma: f64) -> u32 {
    let steps = ((1e-3f64).ln() / gamma.ln()).ceil().max(1.0);
    if steps > MAX_DEFAULT_HORIZON as f64 {
        eprintln!(
            "warning: {label} has discount {gamma}, so γ^t falls below 1e-3 only after {steps:.3e} \
             steps; episodes are cut off at {MAX_DEFAULT_HORIZON} steps instead (give \
             --horizon to choose)"
        );
        return MAX_DEFAULT_HORIZON;
    }
    steps as u32
}

/// Warns about a horizon the user chose (`--horizon` or the scenario's) that is longer than
/// [`MAX_DEFAULT_HORIZON`]: it is kept, but an episode that never ends runs that long.
pub fn warn_long_horizon(horizon: u32, source: &str) {
    if horizon > MAX_DEFAULT_HORIZON {
        eprintln!(
            "warning: {source} {horizon} is long: an episode that does not complete runs for \
             {horizon} steps (Ctrl-C stops between steps and keeps the finished episodes)"
        );
    }
}
