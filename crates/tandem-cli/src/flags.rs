//! The bounds of numeric flags that clap's types do not express: time limits that fit a
//! clock, a sane number of threads, the cap on a derived horizon. Each refusal is a usage
//! error (exit 2) naming the flag and the bound.

use std::time::Duration;

use anyhow::Result;

use crate::UsageError;

/// The longest `--time-limit`, in seconds: 10^9 s, about 31 years. Longer ones cannot be
/// added to a clock's reading on every platform, and mean "no limit" anyway.
pub const MAX_TIME_LIMIT_SECONDS: f64 = 1e9;

/// The most worker threads `--threads` may ask for. The work is CPU-bound, so threads
/// beyond the cores only add scheduling and start-up costs, which grow with the square of
/// the count in rayon's work stealing (10,000 threads made 100 Tiger episodes take a
/// minute); 256 is more cores than any machine this runs on.
pub const MAX_THREADS: usize = 256;

/// The longest horizon derived from a `.pomdp` model's discount (the steps until γ^t falls
/// below 1e-3): 100,000 steps, which a discount of 0.99993 already reaches. A discount
/// closer to 1 would make every episode run for billions of steps.
pub const MAX_DEFAULT_HORIZON: u32 = 100_000;

/// A number as a user would write it: `1e300`, not three hundred digits.
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// `--time-limit S` as a duration: finite, positive, at most [`MAX_TIME_LIMIT_SECONDS`].
pub fn time_limit(seconds: f64) -> Result<Duration> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIME_LIMIT_SECONDS) {
        return Err(UsageError(format!(
            "--time-limit {}: the time limit must be a positive number of seconds, at \
             most {MAX_TIME_LIMIT_SECONDS:e} (about 31 years)",
            short(seconds)
        ))
        .into());
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// `--threads T`: at least 1 and at most [`MAX_THREADS`].
pub fn threads(n: usize) -> Result<usize> {
    if n == 0 {
        return Err(UsageError("--threads must be at least 1".into()).into());
    }
    if n > MAX_THREADS {
        return Err(UsageError(format!(
            "--threads {n}: at most {MAX_THREADS} threads (threads beyond the machine's cores \
             only slow the work down)"
        ))
        .into());
    }
    Ok(n)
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
