//! `tandem sweep`: a sweep file run by the Python package (`python3 -m tandem.sweep`, or the
//! interpreter TANDEM_PYTHON names), since the sweep's results are an Arrow table written
//! as a Parquet dataset and its executors (Dask, Ray) are Python's: one implementation,
//! which this command hands its flags to. A missing interpreter or package is said plainly.

use std::ffi::OsString;
use std::process::{Command, ExitCode};

use anyhow::{Result, anyhow};

use crate::cli::SweepArgs;

/// What to install when the package is missing.
const INSTALL: &str = "the sweep runs in tandem's Python package: install it with \
                       `pip install ./crates/tandem-py pyarrow` (and dask distributed or ray to \
                       run on them), or name its interpreter with TANDEM_PYTHON";

pub fn sweep(args: SweepArgs) -> Result<ExitCode> {
    let python = std::env::var_os("TANDEM_PYTHON").unwrap_or_else(|| OsString::from("python3"));
    let shown = python.to_string_lossy().into_owned();
    let probe = Command::new(&python)
        .args(["-c", "import tandem.sweep, pyarrow"])
        .output()
        .map_err(|e| anyhow!("cannot run {shown}: {e}; {INSTALL}"))?;
    if !probe.status.success() {
        let stderr = String::from_utf8_lossy(&probe.stderr);
        let why = stderr.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("");
        return Err(anyhow!(
            "{shown} cannot import tandem.sweep ({why}); {INSTALL}"
        ));
    }
    let mut command = Command::new(&python);
    command.args(["-m", "tandem.sweep"]).arg(&args.file);
    if let Some(out) = &args.output {
        command.arg("--output").arg(out);
    }
    if let Some(n) = args.workers {
        command.arg("--workers").arg(n.to_string());
    }
    if let Some(address) = &args.dask {
        command.arg("--dask").arg(address);
    }
    if args.ray {
        command.arg("--ray");
    }
    command.arg("--max-memory").arg(args.max_memory.to_string());
    if args.json {
        command.arg("--json");
    }
    // Ctrl-C reaches the sweep too (the terminal signals the whole group), which stops and
    // keeps its finished tasks: wait for it rather than exit first.
    crate::keep_results_on_interrupt();
    let status = command
        .status()
        .map_err(|e| anyhow!("cannot run {shown}: {e}"))?;
    Ok(ExitCode::from(
        status.code().map_or(130, |c| c.clamp(0, 255) as u8),
    ))
}
