//! `tandem export` and `tandem export-policy`: a model in another format (`.pomdp`,
//! `.pomdpx`), and a policy's alpha vectors as a SARSOP `.policy` file, written by the
//! output rule.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use tandem_io::{
    Enumerate, Output, check_policy_file, model_file, read_alpha_vector_file, solved_for,
};
use tandem_pomdp::Bytes;
use tandem_pomdp::format::pomdpx::{PomdpxWriteError, write_pomdpx};
use tandem_pomdp::format::sarsop_policy::{SarsopPolicyWriteError, write_sarsop_policy};
use tandem_solvers::policy_file::PolicyPayload;

use super::{limits, model_as};
use crate::UsageError;
use crate::cli::{ExportArgs, ExportFormat, ExportPolicyArgs};

pub fn export(args: ExportArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let output = Output::flag("-o", &args.output);
    output.check(model_file(args.model.model.as_deref()))?;
    let model = model_as(&args.model, Enumerate::Always, &interrupt)?;
    let m = model.momdp()?;
    output.write(|f| {
        let w = std::io::BufWriter::new(f);
        match args.format {
            ExportFormat::Pomdp => match model.domain() {
                Some(d) => d.export_pomdp(w),
                None => tandem_pomdp::write_pomdp(m, w),
            }
            .map_err(|e| match e {
                tandem_pomdp::format::WriteError::Io(io) => io,
                other => std::io::Error::other(other.to_string()),
            }),
            // A scenario's x is the observed variable, its hidden part the hidden one.
            ExportFormat::Pomdpx => {
                let named = model.domain().map(|d| d.named_momdp());
                let m = named.as_ref().unwrap_or(m);
                write_pomdpx(m, w).map_err(|e| match e {
                    PomdpxWriteError::Io(io) => io,
                    other => std::io::Error::other(other.to_string()),
                })
            }
        }
    })?;
    let m = model.momdp()?;
    let size = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .unwrap_or(0);
    // In a .pomdp file the observations are x' (times z for a model with several of each);
    // in a .pomdpx file x is a variable of its own.
    let observations = if m.is_flat() || args.format == ExportFormat::Pomdpx {
        m.num_observations()
    } else {
        m.num_observed() * m.num_observations()
    };
    eprintln!(
        "wrote {} ({}, {} states, {} actions, {observations} observations)",
        args.output.display(),
        Bytes(size),
        m.num_states(),
        m.num_actions(),
    );
    Ok(ExitCode::SUCCESS)
}

/// `tandem export-policy`: the policy is read (and refused without alpha vectors) before the
/// model is built; a policy for another model than the default `paper` asks for its model.
pub fn export_policy(args: ExportPolicyArgs, interrupt: Arc<AtomicBool>) -> Result<ExitCode> {
    let output = Output::flag("-o", &args.output);
    output.check(
        model_file(args.model.model.as_deref())
            .into_iter()
            .chain([args.policy.clone()]),
    )?;
    let limits = limits(args.model.max_memory, &interrupt);
    let file = read_alpha_vector_file(&args.policy, &limits)?;
    let model = model_as(&args.model, Enumerate::Always, &interrupt)?;
    if args.model.model.is_none() && !solved_for(&file, &model) {
        return Err(UsageError(format!(
            "{} was not solved for paper, the model export-policy takes when none is given: \
             name the model it was solved for (tandem export-policy {} MODEL --format sarsop \
             -o {})",
            args.policy.display(),
            args.policy.display(),
            args.output.display()
        ))
        .into());
    }
    let file = check_policy_file(file, &args.policy, &model)?;
    let PolicyPayload::AlphaVectors(table) = &file.payload else {
        return Err(anyhow::anyhow!(
            "{} holds no alpha vectors",
            args.policy.display()
        ));
    };
    let m = model.momdp()?;
    let policy = table.to_policy(m).map_err(|what| {
        anyhow::anyhow!("cannot use the policy {}: {what}", args.policy.display())
    })?;
    let name = model.label().to_string();
    output.write(|f| {
        write_sarsop_policy(&policy.vectors, m, &name, std::io::BufWriter::new(f)).map_err(|e| {
            match e {
                SarsopPolicyWriteError::Io(io) => io,
                other => std::io::Error::other(other.to_string()),
            }
        })
    })?;
    let size = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .unwrap_or(0);
    eprintln!(
        "wrote {} ({}, {} alpha vectors of {} over {} observed values)",
        args.output.display(),
        Bytes(size),
        policy.vectors.len(),
        file.solver,
        m.num_observed(),
    );
    Ok(ExitCode::SUCCESS)
}
