//! Policy files read against their model and written: tandem's own (bincode behind a
//! checksummed header, [`tandem_solvers::policy_file`]) and SARSOP's `.policy` (alpha
//! vectors with an action and an observed value each, as XML or in SARSOP's older plane
//! format), told apart by their first bytes.

use std::path::Path;
use std::sync::Arc;

use tandem_pomdp::AlphaVectorPolicy;
use tandem_pomdp::format::ParseOptions;
use tandem_pomdp::format::sarsop_policy::{is_sarsop_policy, read_sarsop_policy_bytes};
use tandem_solvers::policy_file::{self, PolicyFile, PolicyPayload};
use tandem_solvers::{SolvedPolicy, SolverSpec};

use crate::Limits;
use crate::error::{Error, Result};
use crate::output::Output;
use crate::read::read_bounded;
use crate::source::{Enumerate, Model, load_model};

/// A policy read from a file, and what computed it.
pub struct LoadedPolicy {
    /// The solver's name (`sarsop-file` for the vectors of a SARSOP `.policy` file).
    pub solver: String,
    /// What it was solved with, for a tandem policy file (`None` for SARSOP's vectors).
    pub spec: Option<SolverSpec>,
    /// The policy, ready to act on the model.
    pub policy: SolvedPolicy,
}

/// `cannot use the policy P: ...`.
fn cannot(path: &Path) -> String {
    format!("cannot use the policy {}", path.display())
}

/// The policy in `bytes` (read from `path`, which messages name), checked against the
/// model: tandem's own policy file, or SARSOP's `.policy` (XML or the plane format). On a scenario that was not
/// enumerated only an online planner's file applies.
pub fn policy_from_bytes(
    path: &Path,
    bytes: &[u8],
    model: &Model,
    limits: &Limits,
) -> Result<LoadedPolicy> {
    let cannot = || cannot(path);
    if is_sarsop_policy(bytes) {
        let momdp = model.momdp().map_err(|e| e.context(cannot()))?;
        let options = ParseOptions {
            max_bytes: limits.max_bytes,
        };
        let vectors = read_sarsop_policy_bytes(bytes, momdp, &options).map_err(|e| {
            let (line, column) = (e.line, e.column);
            Error::caused(
                format!("{}: not a SARSOP policy for this model", cannot()),
                e,
            )
            .at(line, column)
        })?;
        return Ok(LoadedPolicy {
            solver: "sarsop-file".to_string(),
            spec: None,
            policy: SolvedPolicy::AlphaVectors(AlphaVectorPolicy::new(vectors)),
        });
    }
    if let Some(planner) = model.planner() {
        let file = policy_file::decode_unchecked(bytes).map_err(|e| Error::caused(cannot(), e))?;
        let (solver, spec) = (file.solver.clone(), Some(file.spec.clone()));
        let policy = file
            .into_online_policy(Arc::clone(planner) as _)
            .map_err(|e| Error::caused(cannot(), e))?;
        return Ok(LoadedPolicy {
            solver,
            spec,
            policy,
        });
    }
    let momdp = model.momdp()?;
    let file = policy_file::decode(bytes, momdp).map_err(|e| Error::caused(cannot(), e))?;
    let (solver, spec) = (file.solver.clone(), Some(file.spec.clone()));
    let policy = file
        .into_policy(momdp)
        .map_err(|e| Error::caused(cannot(), e))?;
    Ok(LoadedPolicy {
        solver,
        spec,
        policy,
    })
}

/// The policy file `path`, checked against a model already loaded.
pub fn policy_for(path: &Path, model: &Model, limits: &Limits) -> Result<LoadedPolicy> {
    let bytes = read_bounded(path, limits)?;
    policy_from_bytes(path, &bytes, model, limits)
        .map_err(|e| e.in_file(path.display()).respelled(limits.spelling))
}

/// Loads the model `spec` for the policy file `path`: without enumerating a scenario when
/// the file holds an online planner made for the scenario's generative model (`tandem
/// solve SCENARIO --solver belief-tree|pomcp`), enumerated otherwise; then the policy, checked
/// against it. A policy for another model is said to be one before the model is built (a
/// scenario too large to enumerate is not the policy's model).
pub fn load_model_and_policy(
    spec: Option<&str>,
    limits: &Limits,
    path: &Path,
) -> Result<(Model, LoadedPolicy)> {
    let bytes = read_bounded(path, limits)?;
    let at = |e: Error| e.in_file(path.display());
    let peek = if is_sarsop_policy(&bytes) {
        None
    } else {
        Some(
            policy_file::decode_unchecked(&bytes)
                .map_err(|e| at(Error::caused(cannot(path), e)))?,
        )
    };
    let model = match peek {
        Some(peek) => {
            let generative = load_model(spec, limits, Enumerate::Never)?;
            match generative.planner() {
                // Made for the generative model: plan on it, enumerating nothing.
                Some(p)
                    if peek.plans_online()
                        && tandem_pomdp::OnlineModel::fingerprint(&**p) == peek.fingerprint =>
                {
                    generative
                }
                // A scenario: the policy is for its enumerated model, or for another one.
                Some(_) => {
                    if let Model::Generative { stats, label, .. } = &generative
                        && stats.momdp_bytes_bound > limits.max_bytes
                    {
                        return Err(at(Error::failure(format!(
                            "{}: it was solved for another model than {label} (whose model, \
                             at most {}, is too large to enumerate within the limit of {}, so \
                             it cannot be the policy's model); give the model the policy was \
                             solved for",
                            cannot(path),
                            tandem_pomdp::Bytes(stats.momdp_bytes_bound),
                            tandem_pomdp::Bytes(limits.max_bytes)
                        ))));
                    }
                    load_model(spec, limits, Enumerate::Always)?
                }
                // A .pomdp file.
                None => generative,
            }
        }
        None => load_model(spec, limits, Enumerate::Always)?,
    };
    let policy = policy_from_bytes(path, &bytes, &model, limits).map_err(at)?;
    Ok((model, policy))
}

/// Reads a tandem policy file that holds alpha vectors, for commands that convert it (the
/// file itself, not yet checked against a model): a policy without alpha vectors is refused
/// first, naming the solvers that have them.
pub fn read_alpha_vector_file(path: &Path, limits: &Limits) -> Result<PolicyFile> {
    let bytes = read_bounded(path, limits)?;
    let at = |e: Error| e.in_file(path.display());
    if is_sarsop_policy(&bytes) {
        return Err(at(Error::usage(format!(
            "{} is a SARSOP .policy file already; export-policy converts tandem's policy \
             files",
            path.display()
        ))));
    }
    let file =
        policy_file::decode_unchecked(&bytes).map_err(|e| at(Error::caused(cannot(path), e)))?;
    if !matches!(file.payload, PolicyPayload::AlphaVectors(_)) {
        return Err(at(Error::usage(format!(
            "{} holds a {} ({} policy), which has no alpha vectors to write as a SARSOP \
             policy; the solvers with alpha vectors are qmdp, fib, blind, pbvi, perseus, sarsop \
             and exact",
            path.display(),
            file.payload.kind(),
            file.solver
        ))));
    }
    Ok(file)
}

/// Whether a policy file was solved for `model` (its fingerprint is the model's).
pub fn solved_for(file: &PolicyFile, model: &Model) -> bool {
    model
        .momdp()
        .is_ok_and(|m| m.fingerprint() == file.fingerprint)
}

/// Checks a policy file read from `path` against the model (fingerprint, sizes).
pub fn check_policy_file(file: PolicyFile, path: &Path, model: &Model) -> Result<PolicyFile> {
    let momdp = model.momdp()?;
    policy_file::decode(&policy_file::encode(&file), momdp)
        .map_err(|e| Error::caused(cannot(path), e).in_file(path.display()))
}

/// Saves a policy file by the output rule; returns its size.
pub fn save_policy(output: &Output, file: &PolicyFile) -> Result<u64> {
    let bytes = policy_file::encode(file);
    output.write_bytes(&bytes)?;
    Ok(bytes.len() as u64)
}
