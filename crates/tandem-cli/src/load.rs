//! Loading models and policies, and writing files atomically: the only file-system code of
//! the command line.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use tandem_model::{BuildError, DomainModel, Scenario};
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
    /// A `.pomdp` file.
    Pomdp {
        /// The file.
        label: String,
        /// The parsed model.
        momdp: Arc<Momdp>,
    },
}

impl Model {
    /// The model the robot plans with.
    pub fn momdp(&self) -> &Arc<Momdp> {
        match self {
            Model::Scenario { momdp, .. } | Model::Pomdp { momdp, .. } => momdp,
        }
    }

    /// How the model was named.
    pub fn label(&self) -> &str {
        match self {
            Model::Scenario { label, .. } | Model::Pomdp { label, .. } => label,
        }
    }

    /// The domain, for a scenario.
    pub fn domain(&self) -> Option<&DomainModel> {
        match self {
            Model::Scenario { domain, .. } => Some(domain),
            Model::Pomdp { .. } => None,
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
/// `.pomdp` file; `paper` when none is given.
pub fn load_model(spec: Option<&str>, limits: Limits) -> Result<Model> {
    let spec = spec.unwrap_or("paper");
    if let Ok(scenario) = Scenario::embedded(spec) {
        return scenario_model(spec.to_string(), scenario, limits);
    }
    let path = PathBuf::from(spec);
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
    scenario_model(spec.to_string(), scenario, limits)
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
fn scenario_model(label: String, scenario: Scenario, limits: Limits) -> Result<Model> {
    let same_name = scenario.name == label;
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

/// Loads a policy file of at most `limit` bytes and checks it against the model: tandem's
/// own policy file, or SARSOP's `.policy` XML (alpha vectors with an action and an observed
/// value each), told apart by their first bytes.
pub fn load_policy(path: &Path, model: &Model, limit: u64) -> Result<LoadedPolicy> {
    let bytes = read_bounded(path, limit)?;
    let cannot = || format!("cannot use the policy {}", path.display());
    if looks_like_xml(&bytes) {
        let options = ParseOptions { max_bytes: limit };
        let vectors = read_sarsop_policy_bytes(&bytes, model.momdp(), &options)
            .with_context(|| format!("{}: not a SARSOP policy for this model", path.display()))
            .with_context(cannot)?;
        return Ok(LoadedPolicy {
            solver: "sarsop-file".to_string(),
            policy: SolvedPolicy::AlphaVectors(AlphaVectorPolicy::new(vectors)),
        });
    }
    let file = policy_file::decode(&bytes, model.momdp()).with_context(cannot)?;
    let solver = file.solver.clone();
    let policy = file.into_policy(model.momdp()).with_context(cannot)?;
    Ok(LoadedPolicy { solver, policy })
}

/// Loads a tandem policy file of at most `limit` bytes for the model (the file itself, not
/// yet a policy), for commands that convert it.
pub fn load_policy_file(path: &Path, model: &Model, limit: u64) -> Result<PolicyFile> {
    let bytes = read_bounded(path, limit)?;
    policy_file::decode(&bytes, model.momdp())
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
