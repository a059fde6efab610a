//! Loading models and policies, and writing files atomically: the only file-system code of
//! the command line.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use tandem_model::{
    BuildError, Domain, DomainModel, DomainPlanner, Generative, Scenario, ScenarioError,
    ScenarioStats,
};
use tandem_pomdp::AlphaVectorPolicy;
use tandem_pomdp::Momdp;
use tandem_pomdp::format::pomdpx::parse_pomdpx_bytes;
use tandem_pomdp::format::sarsop_policy::read_sarsop_policy_bytes;
use tandem_pomdp::format::{ParseError, ParseOptions, SyntaxErrorKind, parse_pomdp_bytes};
use tandem_solvers::SolvedPolicy;
use tandem_solvers::policy_file::{self, PolicyFile};

use crate::UsageError;

/// A model named on the command line.
pub enum Model {
    /// An arranging-objects scenario, with its built domain and MOMDP.
    Scenario {
        /// The scenario's name (or file).
        label: String,
        /// The domain and its state space.
        domain: Box<DomainModel>,
        /// The explicit MOMDP.
        momdp: Arc<Momdp>,
    },
    /// A scenario that was not enumerated: its generative model, which the online planners
    /// and the greedy robot plan on.
    Generative {
        /// The scenario's name (or file).
        label: String,
        /// The generative model as online planners see it.
        planner: Arc<DomainPlanner>,
        /// Its sizes, computed without enumerating.
        stats: ScenarioStats,
        /// Why it was not enumerated, when it was asked to be and did not fit.
        refused: Option<BuildError>,
    },
    /// A `.pomdp` file.
    Pomdp {
        /// The file.
        label: String,
        /// The parsed model.
        momdp: Arc<Momdp>,
    },
}

/// Whether to enumerate a scenario's states when loading it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Enumerate {
    /// Always (the solvers but the online ones, export, run): a scenario too large for the
    /// memory limit is refused, naming the online planner.
    Always,
    /// If it fits the memory limit; otherwise keep its generative model (info).
    IfItFits,
    /// Never: its generative model only (online planners, the greedy robot).
    Never,
}

impl Model {
    /// The enumerated model the robot plans with, or why there is none (a scenario that was
    /// not enumerated: the error names the online planner).
    pub fn momdp(&self) -> Result<&Arc<Momdp>> {
        match self {
            Model::Scenario { momdp, .. } | Model::Pomdp { momdp, .. } => Ok(momdp),
            Model::Generative {
                refused: Some(e), ..
            } => Err(anyhow::Error::new(e.clone())),
            Model::Generative { label, .. } => bail!(
                "scenario {label} was not enumerated: only the online planners (`--solver \
                 online` or `pomcp`) and `--baseline greedy` plan on it without its states"
            ),
        }
    }

    /// How the model was named.
    pub fn label(&self) -> &str {
        match self {
            Model::Scenario { label, .. }
            | Model::Generative { label, .. }
            | Model::Pomdp { label, .. } => label,
        }
    }

    /// The enumerated domain, for a scenario that was enumerated.
    pub fn domain(&self) -> Option<&DomainModel> {
        match self {
            Model::Scenario { domain, .. } => Some(domain),
            Model::Generative { .. } | Model::Pomdp { .. } => None,
        }
    }

    /// The domain's semantics, for any scenario.
    pub fn semantics(&self) -> Option<&Domain> {
        match self {
            Model::Scenario { domain, .. } => Some(domain.domain()),
            Model::Generative { planner, .. } => Some(planner.generative().domain()),
            Model::Pomdp { .. } => None,
        }
    }

    /// Whether the model is a scenario (enumerated or not), which has a human.
    pub fn is_scenario(&self) -> bool {
        self.semantics().is_some()
    }

    /// The generative model, for a scenario that was not enumerated.
    pub fn planner(&self) -> Option<&Arc<DomainPlanner>> {
        match self {
            Model::Generative { planner, .. } => Some(planner),
            _ => None,
        }
    }
}

/// Limits on what a command may build, from `--max-memory`.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The most bytes a model (or belief grid) may take.
    pub max_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_bytes: ParseOptions::DEFAULT_MAX_BYTES,
        }
    }
}

/// Reads a file of at most `limit` bytes (`--max-memory`), with the path in the error: a
/// regular file larger than the limit is refused by its size before anything is read, and
/// a stream (a pipe, a device such as `/dev/zero`) is read to at most the limit.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let meta = match fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if fs::symlink_metadata(path).is_ok() {
                bail!(
                    "cannot read {}: it is a symbolic link to a file that does not exist",
                    path.display()
                );
            }
            bail!("cannot read {}: no such file", path.display());
        }
        // A link loop is `ELOOP`: "Too many levels of symbolic links".
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    if meta.is_dir() {
        bail!("{} is a directory, not a file", path.display());
    }
    if meta.is_file() && meta.len() > limit {
        bail!(
            "cannot read {}: it is {}, more than the limit of {} (raise it with --max-memory)",
            path.display(),
            human_bytes(meta.len()),
            human_bytes(limit)
        );
    }
    let file = fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut bytes = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    // One byte past the limit tells a stream that ends at the limit from a longer one.
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {}", path.display()))?;
    if bytes.len() as u64 > limit {
        bail!(
            "cannot read {}: it goes on past the limit of {} (a stream is read to at most \
             --max-memory; raise it to read more)",
            path.display(),
            human_bytes(limit)
        );
    }
    Ok(bytes)
}

/// The file's extension in lower case.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Loads the model named by `spec`: an embedded scenario, a scenario TOML file or a
/// `.pomdp` file; `paper` when none is given. Scenarios are enumerated.
pub fn load_model(spec: Option<&str>, limits: Limits) -> Result<Model> {
    load_model_as(spec, limits, Enumerate::Always)
}

/// [`load_model`], enumerating a scenario as `enumerate` says.
pub fn load_model_as(spec: Option<&str>, limits: Limits, enumerate: Enumerate) -> Result<Model> {
    let spec = spec.unwrap_or("paper");
    let path = PathBuf::from(spec);
    match Scenario::embedded(spec) {
        Ok(scenario) => return scenario_model(spec.to_string(), scenario, limits, enumerate),
        // A member of the grid-N-kK family beyond the limits, and no file of that name: the
        // limit it passes, by name.
        Err(e)
            if !matches!(e, ScenarioError::Unknown { .. })
                && fs::symlink_metadata(&path).is_err() =>
        {
            return Err(UsageError(format!("scenario {spec}: {e}")).into());
        }
        Err(_) => {}
    }
    // `symlink_metadata` so that a dangling link or a link loop is read (and reported as
    // such) rather than taken for a scenario name.
    if fs::symlink_metadata(&path).is_err() {
        let looks_like_a_name = !spec.contains(['/', '.', '\\']);
        if looks_like_a_name {
            let names = Scenario::embedded_names();
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let hint = tandem_humans::nearest(spec, &refs)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return Err(UsageError(format!(
                "`{spec}` is neither an embedded scenario{hint} nor a file; the embedded \
                 scenarios are {}",
                names.join(", ")
            ))
            .into());
        }
        bail!("cannot read {spec}: no such file");
    }
    let bytes = read_bounded(&path, limits.max_bytes)?;
    // The extension decides; without one, the content does.
    let format = match extension(&path).as_deref() {
        Some("pomdp") => Format::Pomdp,
        Some("pomdpx") | Some("xml") => Format::Pomdpx,
        Some("toml") => Format::Toml,
        _ if looks_like_xml(&bytes) => Format::Pomdpx,
        _ if looks_like_toml(&bytes) => Format::Toml,
        _ => Format::Pomdp,
    };
    if format == Format::Pomdpx {
        let options = ParseOptions {
            max_bytes: limits.max_bytes,
        };
        let momdp = parse_pomdpx_bytes(&bytes, &options)
            .with_context(|| format!("{} is not a valid .pomdpx file", path.display()))?;
        return Ok(Model::Pomdp {
            label: spec.to_string(),
            momdp: Arc::new(momdp),
        });
    }
    if format == Format::Pomdp {
        let options = ParseOptions {
            max_bytes: limits.max_bytes,
        };
        let momdp =
            parse_pomdp_bytes(&bytes, &options).map_err(|e| pomdp_error(&path, &bytes, e))?;
        return Ok(Model::Pomdp {
            label: spec.to_string(),
            momdp: Arc::new(momdp),
        });
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| anyhow::anyhow!("{} is not UTF-8 text", path.display()))?;
    let scenario = Scenario::from_toml(&text)
        .with_context(|| format!("{} is not a valid scenario", path.display()))?;
    scenario_model(spec.to_string(), scenario, limits, enumerate)
}

/// A `.pomdp` parse error in the words of the command line: a model too large to load is
/// not "invalid", and a scenario file given a `.pomdp` name is pointed out.
fn pomdp_error(path: &Path, bytes: &[u8], e: ParseError) -> anyhow::Error {
    let too_large = matches!(
        &e,
        ParseError::Syntax {
            kind: SyntaxErrorKind::TooLarge { .. } | SyntaxErrorKind::TooMany { .. },
            ..
        }
    );
    if too_large {
        return anyhow::Error::new(e).context(format!("cannot load {}", path.display()));
    }
    let hint = if looks_like_toml(bytes) {
        " (it looks like a scenario TOML file: scenario files end in .toml)"
    } else {
        ""
    };
    anyhow::Error::new(e).context(format!(
        "{} is not a valid .pomdp file{hint}",
        path.display()
    ))
}

/// The formats a model file may be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Pomdp,
    Pomdpx,
    Toml,
}

/// XML (`.pomdpx`, a SARSOP `.policy`) starts with `<`, after an optional byte-order mark and
/// white space.
fn looks_like_xml(bytes: &[u8]) -> bool {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    bytes
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'<')
}

/// TOML files say `key = value`; `.pomdp` files say `key: value`.
fn looks_like_toml(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| l.contains('=') || l.starts_with('['))
}

/// Builds a scenario's domain and MOMDP, refusing before enumerating it a scenario whose
/// model could exceed the memory limit (tandem-model's bound, an upper bound on the
/// MOMDP's bytes; the refusal names the online planner and `--max-memory`).
fn scenario_model(
    label: String,
    scenario: Scenario,
    limits: Limits,
    enumerate: Enumerate,
) -> Result<Model> {
    let same_name = scenario.name == label;
    let generative = |refused: Option<BuildError>, scenario: Scenario| -> Result<Model> {
        let stats = ScenarioStats::of(&scenario)
            .with_context(|| format!("scenario {label} is not valid"))?;
        let g = Generative::from_scenario(scenario)
            .with_context(|| format!("scenario {label} is not valid"))?;
        Ok(Model::Generative {
            label: label.clone(),
            planner: Arc::new(DomainPlanner::new(g)),
            stats,
            refused,
        })
    };
    match enumerate {
        Enumerate::Never => return generative(None, scenario),
        Enumerate::IfItFits => {
            if let Ok(stats) = ScenarioStats::of(&scenario)
                && stats.momdp_bytes_bound > limits.max_bytes
            {
                let refused = BuildError::TooLarge {
                    name: scenario.name.clone(),
                    width: scenario.width,
                    height: scenario.height,
                    objects: scenario.objects.len(),
                    bound: stats.momdp_bytes_bound,
                    limit: limits.max_bytes,
                };
                return generative(Some(refused), scenario);
            }
        }
        Enumerate::Always => {}
    }
    let domain = DomainModel::new_within(scenario, limits.max_bytes).map_err(|e| {
        // The refusal names the scenario; a file's label says where it came from.
        let named = matches!(e, BuildError::TooLarge { .. }) && same_name;
        let e = anyhow::Error::new(e);
        if named {
            e
        } else {
            e.context(format!("scenario {label}"))
        }
    })?;
    let momdp = domain.momdp();
    Ok(Model::Scenario {
        label,
        domain: Box::new(domain),
        momdp: Arc::new(momdp),
    })
}

/// The file a model flag names, if it names one (an embedded scenario is no file).
pub fn model_file(spec: Option<&str>) -> Option<PathBuf> {
    spec.filter(|s| Scenario::embedded(s).is_err())
        .map(PathBuf::from)
}

/// A policy read from a file, and what computed it.
pub struct LoadedPolicy {
    /// The solver's name (`sarsop-file` for the vectors of a SARSOP `.policy` file).
    pub solver: String,
    /// The policy, ready to act on the model.
    pub policy: SolvedPolicy,
}

/// The policy in `bytes` (read from `path`, at most `limit` bytes), checked against the
/// model: tandem's own policy file, or SARSOP's `.policy` XML (alpha vectors with an action
/// and an observed value each), told apart by their first bytes. On a scenario that was not
/// enumerated only an online planner's file (`tandem solve SCENARIO --solver
/// online|pomcp`) applies.
fn policy_from_bytes(path: &Path, bytes: &[u8], model: &Model, limit: u64) -> Result<LoadedPolicy> {
    let cannot = || format!("cannot use the policy {}", path.display());
    if looks_like_xml(bytes) {
        let momdp = model.momdp().with_context(cannot)?;
        let options = ParseOptions { max_bytes: limit };
        let vectors = read_sarsop_policy_bytes(bytes, momdp, &options)
            .with_context(|| format!("{}: not a SARSOP policy for this model", path.display()))
            .with_context(cannot)?;
        return Ok(LoadedPolicy {
            solver: "sarsop-file".to_string(),
            policy: SolvedPolicy::AlphaVectors(AlphaVectorPolicy::new(vectors)),
        });
    }
    if let Some(planner) = model.planner() {
        let file = policy_file::decode_unchecked(bytes).with_context(cannot)?;
        let solver = file.solver.clone();
        let policy = file
            .into_online_policy(Arc::clone(planner) as _)
            .with_context(cannot)?;
        return Ok(LoadedPolicy { solver, policy });
    }
    let momdp = model.momdp()?;
    let file = policy_file::decode(bytes, momdp).with_context(cannot)?;
    let solver = file.solver.clone();
    let policy = file.into_policy(momdp).with_context(cannot)?;
    Ok(LoadedPolicy { solver, policy })
}

/// Loads the model `spec` for a policy file of at most `limits.max_bytes` bytes: without
/// enumerating a scenario when the file holds an online planner made for the scenario's
/// generative model (`tandem solve SCENARIO --solver online|pomcp`), enumerated otherwise;
/// then the policy, checked against it.
pub fn load_model_and_policy(
    spec: Option<&str>,
    limits: Limits,
    path: &Path,
) -> Result<(Model, LoadedPolicy)> {
    let bytes = read_bounded(path, limits.max_bytes)?;
    let cannot = || format!("cannot use the policy {}", path.display());
    let peek = if looks_like_xml(&bytes) {
        None
    } else {
        Some(policy_file::decode_unchecked(&bytes).with_context(cannot)?)
    };
    let model = match peek {
        Some(peek) if peek.plans_online() => {
            let generative = load_model_as(spec, limits, Enumerate::Never)?;
            match generative.planner() {
                // Made for the generative model: plan on it, enumerating nothing.
                Some(p) if tandem_pomdp::OnlineModel::fingerprint(&**p) == peek.fingerprint => {
                    generative
                }
                // An online policy made for the enumerated model.
                Some(_) => load_model(spec, limits)?,
                // A .pomdp file.
                None => generative,
            }
        }
        _ => load_model(spec, limits)?,
    };
    let policy = policy_from_bytes(path, &bytes, &model, limits.max_bytes)?;
    Ok((model, policy))
}

/// Loads a tandem policy file of at most `limit` bytes for the model (the file itself, not
/// yet a policy), for commands that convert it.
pub fn load_policy_file(path: &Path, model: &Model, limit: u64) -> Result<PolicyFile> {
    let bytes = read_bounded(path, limit)?;
    policy_file::decode(&bytes, model.momdp()?)
        .with_context(|| format!("cannot use the policy {}", path.display()))
}

/// Writes an output file by the rule of [`crate::output`]: atomically for a regular file
/// (keeping its permissions, through a symbolic link), directly for a device or FIFO.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> std::io::Result<()>,
) -> Result<()> {
    crate::output::write(path, write)
}

/// Saves a policy file atomically.
pub fn save_policy(path: &Path, file: &PolicyFile) -> Result<u64> {
    let bytes = policy_file::encode(file);
    write_atomic(path, |f| f.write_all(&bytes))?;
    Ok(bytes.len() as u64)
}

/// A byte count for people: `512 B`, `1.5 MB`, `3.2 GB` (tandem-pomdp's [`Bytes`], so
/// that every message names sizes alike).
///
/// [`Bytes`]: tandem_pomdp::Bytes
pub fn human_bytes(b: u64) -> String {
    tandem_pomdp::Bytes(b).to_string()
}

/// Parses `--max-memory`: bytes with an optional unit (`500M`, `8G`, `2GiB`), as
/// [`tandem_pomdp::parse_bytes`] reads them.
pub fn parse_bytes(s: &str) -> std::result::Result<u64, String> {
    tandem_pomdp::parse_bytes(s)
}
