//! Loading models and policies, and writing files atomically: the only file-system code of
//! the command line.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use tandem_model::{
    BuildError, Domain, DomainModel, DomainPlanner, Generative, Scenario, ScenarioStats,
};
use tandem_pomdp::Momdp;
use tandem_pomdp::format::{ParseOptions, parse_pomdp_bytes};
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

/// Reads a file, with the path in the error.
fn read(path: &Path) -> Result<Vec<u8>> {
    if path.is_dir() {
        bail!("{} is a directory, not a file", path.display());
    }
    fs::read(path).with_context(|| format!("cannot read {}", path.display()))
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
    if let Ok(scenario) = Scenario::embedded(spec) {
        return scenario_model(spec.to_string(), scenario, limits, enumerate);
    }
    let path = PathBuf::from(spec);
    if !path.exists() {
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
    let bytes = read(&path)?;
    // The extension decides; without one, the content does.
    let pomdp = match extension(&path).as_deref() {
        Some("pomdp") => true,
        Some("toml") => false,
        _ => !looks_like_toml(&bytes),
    };
    if pomdp {
        let options = ParseOptions {
            max_bytes: limits.max_bytes,
        };
        let momdp = parse_pomdp_bytes(&bytes, &options)
            .with_context(|| format!("{} is not a valid .pomdp file", path.display()))?;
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

/// Loads a policy file and checks it against the model.
pub fn load_policy(path: &Path, model: &Model) -> Result<(PolicyFile, SolvedPolicy)> {
    let bytes = read(path)?;
    let cannot = || format!("cannot use the policy {}", path.display());
    if let Some(planner) = model.planner() {
        let file = policy_file::decode_unchecked(&bytes).with_context(cannot)?;
        let policy = file
            .clone()
            .into_online_policy(Arc::clone(planner) as _)
            .with_context(cannot)?;
        return Ok((file, policy));
    }
    let momdp = model.momdp()?;
    let file = policy_file::decode(&bytes, momdp).with_context(cannot)?;
    let policy = file.clone().into_policy(momdp).with_context(cannot)?;
    Ok((file, policy))
}

/// Loads the model `spec` for a policy file: without enumerating a scenario when the file
/// holds an online planner made for the scenario's generative model (`tandem solve
/// SCENARIO --solver online|pomcp`), enumerated otherwise; then the policy, checked
/// against it.
pub fn load_model_and_policy(
    spec: Option<&str>,
    limits: Limits,
    path: &Path,
) -> Result<(Model, PolicyFile, SolvedPolicy)> {
    let bytes = read(path)?;
    let peek = policy_file::decode_unchecked(&bytes)
        .with_context(|| format!("cannot use the policy {}", path.display()))?;
    let model = if peek.plans_online() {
        let generative = load_model_as(spec, limits, Enumerate::Never)?;
        match generative.planner() {
            // Made for the generative model: plan on it, enumerating nothing.
            Some(p) if tandem_pomdp::OnlineModel::fingerprint(&**p) == peek.fingerprint => {
                generative
            }
            // A .pomdp file, or an online policy made for the enumerated model.
            Some(_) => load_model(spec, limits)?,
            None => generative,
        }
    } else {
        load_model(spec, limits)?
    };
    let (file, policy) = load_policy(path, &model)?;
    Ok((model, file, policy))
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename,
/// so that a failed or interrupted write never leaves a broken file where a good one was.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> std::io::Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        write(&mut f)?;
        f.flush()?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Saves a policy file atomically.
pub fn save_policy(path: &Path, file: &PolicyFile) -> Result<u64> {
    let bytes = policy_file::encode(file);
    write_atomic(path, |f| f.write_all(&bytes))?;
    Ok(bytes.len() as u64)
}

/// A byte count for people: `512 B`, `1.5 MB`, `3.2 GB`.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "kB", "MB", "GB", "TB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Parses `--max-memory`: bytes with an optional unit (`500M`, `8G`, `2GiB`).
pub fn parse_bytes(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a size (try 500M or 8G)"))?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" => 1e3,
        "kib" => 1024.0,
        "m" | "mb" => 1e6,
        "mib" => 1024.0 * 1024.0,
        "g" | "gb" => 1e9,
        "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" => 1e12,
        _ => return Err(format!("`{s}` has an unknown unit (use K, M, G or T)")),
    };
    let bytes = value * scale;
    if !bytes.is_finite() || bytes < 1.0 {
        return Err(format!("`{s}` is not a positive size"));
    }
    Ok(bytes as u64)
}
