//! Models by name or path, the one loader of every front end: an embedded scenario
//! (`paper`, `grid-N`, the family `grid-N-kK`), a scenario TOML file, a `.pomdp` or a
//! `.pomdpx` file. The extension decides the format; without one the content does. A
//! scenario is enumerated into its MOMDP within the byte limit, or kept as its generative
//! model ([`Enumerate`]).

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use tandem_model::{
    BuildError, Domain, DomainModel, DomainPlanner, Generative, Scenario, ScenarioError,
    ScenarioStats,
};
use tandem_pomdp::Momdp;
use tandem_pomdp::format::pomdpx::{PomdpxError, parse_pomdpx_bytes};
use tandem_pomdp::format::{ParseError, ParseOptions, parse_pomdp_bytes};

use crate::error::{Error, Result};
use crate::read::read_bounded;
use crate::{Limits, shown};

/// A model named by a user.
#[derive(Clone)]
pub enum Model {
    /// An arranging-objects scenario, with its built domain and MOMDP.
    Scenario {
        /// The scenario's name (or file).
        label: String,
        /// The domain and its state space.
        domain: Arc<DomainModel>,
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
    /// A `.pomdp` or `.pomdpx` file.
    Pomdp {
        /// The file.
        label: String,
        /// The parsed model.
        momdp: Arc<Momdp>,
        /// A `.pomdpx` file's text as read (a mixed-observability model written back by the
        /// writer would gain padding states, so the text is what reproduces it); `None` for
        /// a `.pomdp` file, which the writer reproduces bit for bit.
        pomdpx: Option<Arc<str>>,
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
            } => Err(Error::failure(e.to_string())),
            Model::Generative { label, .. } => Err(Error::usage(format!(
                "scenario {label} was not enumerated: only the online planners (`belief-tree` or \
                 `pomcp`) and the greedy robot plan on it without its states"
            ))),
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
    pub fn domain(&self) -> Option<&Arc<DomainModel>> {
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

    /// The scenario, for any scenario.
    pub fn scenario(&self) -> Option<&Scenario> {
        self.semantics().map(Domain::scenario)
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

/// The file a model name names, if it names one (an embedded scenario is no file): the
/// input that no output may replace.
pub fn model_file(spec: Option<&str>) -> Option<PathBuf> {
    spec.filter(|s| Scenario::embedded(s).is_err())
        .map(PathBuf::from)
}

/// The formats a model file may be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Pomdp,
    Pomdpx,
    Toml,
}

/// The file's extension in lower case.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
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
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| l.contains('=') || l.starts_with('['))
}

/// The format of a file: its extension, or without a known one its content.
fn format_of(path: &Path, bytes: &[u8]) -> Format {
    match extension(path).as_deref() {
        Some("pomdp") => Format::Pomdp,
        Some("pomdpx") | Some("xml") => Format::Pomdpx,
        Some("toml") => Format::Toml,
        _ if looks_like_xml(bytes) => Format::Pomdpx,
        _ if looks_like_toml(bytes) => Format::Toml,
        _ => Format::Pomdp,
    }
}

/// A name that is no embedded scenario and no file: a usage error that names the limits
/// of the `grid-N` names for one that looks like them, and otherwise the nearest name.
fn unknown_name(spec: &str) -> Error {
    if let Some(why) = grid_name_limits(spec) {
        return Error::usage(why);
    }
    let names = Scenario::embedded_names();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let hint = tandem_humans::nearest(spec, &refs)
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    Error::usage(format!(
        "`{}` is neither an embedded scenario{hint} nor a file; the embedded scenarios are {}",
        shown(spec),
        names.join(", ")
    ))
}

/// For `grid-N` with N outside 3 to 12, or `grid-N-kK` with numbers too large to read, the
/// limits the name passes (a nearest name would mislead: `grid-13` is not a typo of
/// `grid-3`).
fn grid_name_limits(spec: &str) -> Option<String> {
    use tandem_model::{MAX_OBJECTS, MAX_SIDE};
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let rest = spec.strip_prefix("grid-")?;
    let family = format!(
        "the family grid-N-kK has N from 3 to {MAX_SIDE} cells on a side and K from 1 to \
         {MAX_OBJECTS} objects"
    );
    match rest.split_once("-k") {
        Some((n, k)) if digits(n) && digits(k) => Some(format!(
            "scenario {spec}: a number in the name is too large; {family}"
        )),
        None if digits(rest) => Some(format!(
            "scenario {spec}: grid-N is embedded for N from 3 to 12 only; {family} (for \
             example grid-{rest}-k3, if {rest} is at most {MAX_SIDE})"
        )),
        _ => None,
    }
}

/// How a name resolves: an embedded scenario, or a file to read.
enum Named {
    Embedded(Scenario),
    File(PathBuf),
}

/// Resolves a model name: an embedded scenario (a member of the `grid-N-kK` family beyond
/// its limits is refused naming the limit it passes, unless a file has that name), or a
/// path that exists (a dangling link or a link loop counts, and is reported as such when
/// read), or a usage error for a name that looks like neither.
fn resolve_name(spec: &str) -> Result<Named> {
    let path = PathBuf::from(spec);
    // `symlink_metadata` so that a dangling link or a link loop is read (and reported as
    // such) rather than taken for a scenario name.
    let exists = fs::symlink_metadata(&path).is_ok();
    match Scenario::embedded(spec) {
        Ok(scenario) => return Ok(Named::Embedded(scenario)),
        Err(e) if !matches!(e, ScenarioError::Unknown { .. }) && !exists => {
            return Err(Error::usage(format!("scenario {}: {e}", shown(spec))));
        }
        Err(_) => {}
    }
    if !exists {
        if !spec.contains(['/', '.', '\\']) {
            return Err(unknown_name(spec));
        }
        return Err(
            Error::failure(format!("cannot read {}: no such file", shown(spec))).in_file(spec),
        );
    }
    Ok(Named::File(path))
}

/// Loads the model `spec` names (`paper` when `None`) within `limits`, enumerating a
/// scenario as `enumerate` says.
pub fn load_model(spec: Option<&str>, limits: &Limits, enumerate: Enumerate) -> Result<Model> {
    load_model_spelled(spec, limits, enumerate).map_err(|e| e.respelled(limits.spelling))
}

fn load_model_spelled(spec: Option<&str>, limits: &Limits, enumerate: Enumerate) -> Result<Model> {
    let spec = spec.unwrap_or("paper");
    let path = match resolve_name(spec)? {
        Named::Embedded(scenario) => {
            return scenario_model(spec.to_string(), scenario, limits, enumerate);
        }
        Named::File(path) => path,
    };
    let bytes = read_bounded(&path, limits)?;
    let label = spec.to_string();
    from_bytes(
        label,
        &path.display().to_string(),
        &bytes,
        format_of(&path, &bytes),
        limits,
        enumerate,
    )
    .map_err(|e| e.in_file(path.display()))
}

/// A model from the text of its file (`kind` is `scenario`, `pomdp` or `pomdpx`), named
/// `label`: what a pickled model or a model given as text is rebuilt from.
pub fn model_from_text(kind: &str, text: &str, label: &str, limits: &Limits) -> Result<Model> {
    model_from_text_as(kind, text, label, limits, Enumerate::Always)
}

/// [`model_from_text`], enumerating a scenario as `enumerate` says: what a pickled robot
/// of a scenario too large to enumerate (kept as its generative model) is rebuilt from.
pub fn model_from_text_as(
    kind: &str,
    text: &str,
    label: &str,
    limits: &Limits,
    enumerate: Enumerate,
) -> Result<Model> {
    let format = match kind {
        "scenario" | "toml" => Format::Toml,
        "pomdp" => Format::Pomdp,
        "pomdpx" => Format::Pomdpx,
        other => {
            return Err(Error::usage(format!(
                "unknown model format `{}` (use scenario, pomdp or pomdpx)",
                shown(other)
            )));
        }
    };
    if text.len() as u64 > limits.max_bytes {
        return Err(Error::failure(format!(
            "cannot load {label}: its text is {}, more than the limit of {} (raise it with {})",
            tandem_pomdp::Bytes(text.len() as u64),
            tandem_pomdp::Bytes(limits.max_bytes),
            limits.memory_setting()
        )));
    }
    from_bytes(
        label.to_string(),
        label,
        text.as_bytes(),
        format,
        limits,
        enumerate,
    )
    .map_err(|e| e.respelled(limits.spelling))
}

/// Parses `bytes` in `format`; `shown_as` names the file in messages.
fn from_bytes(
    label: String,
    shown_as: &str,
    bytes: &[u8],
    format: Format,
    limits: &Limits,
    enumerate: Enumerate,
) -> Result<Model> {
    let options = ParseOptions {
        max_bytes: limits.max_bytes,
    };
    match format {
        Format::Pomdpx => {
            let momdp =
                parse_pomdpx_bytes(bytes, &options).map_err(|e| pomdpx_error(shown_as, e))?;
            // parse_pomdpx_bytes accepted the bytes, so they are UTF-8.
            let text = String::from_utf8_lossy(bytes);
            Ok(Model::Pomdp {
                label,
                momdp: Arc::new(momdp),
                pomdpx: Some(Arc::from(text.as_ref())),
            })
        }
        Format::Pomdp => {
            let momdp =
                parse_pomdp_bytes(bytes, &options).map_err(|e| pomdp_error(shown_as, bytes, e))?;
            Ok(Model::Pomdp {
                label,
                momdp: Arc::new(momdp),
                pomdpx: None,
            })
        }
        Format::Toml => {
            let text = std::str::from_utf8(bytes)
                .map_err(|_| Error::failure(format!("{shown_as} is not UTF-8 text")))?;
            let text = text.strip_prefix('\u{feff}').unwrap_or(text);
            let scenario = Scenario::from_toml(text).map_err(|e| {
                Error::failure(e.to_string())
                    .located_in_message()
                    .context(format!("{shown_as} is not a valid scenario"))
            })?;
            scenario_model(label, scenario, limits, enumerate)
        }
    }
}

/// A `.pomdp` parse error in the words of every front end: a model too large to load is
/// not "invalid", and a scenario file given a `.pomdp` name is pointed out.
fn pomdp_error(shown_as: &str, bytes: &[u8], e: ParseError) -> Error {
    let (line, column) = match &e {
        ParseError::Syntax { line, column, .. } => (Some(*line), Some(*column)),
        _ => (None, None),
    };
    let too_large = e.is_too_large();
    let mut error = if too_large {
        Error::caused(format!("cannot load {shown_as}"), &e)
    } else {
        // XML first: an XML declaration (`<?xml version="1.0"?>`) has an `=` too.
        let hint = if looks_like_xml(bytes) {
            " (it looks like XML, a .pomdpx file: .pomdpx files end in .pomdpx)"
        } else if looks_like_toml(bytes) {
            " (it looks like a scenario TOML file: scenario files end in .toml)"
        } else {
            ""
        };
        Error::caused(format!("{shown_as} is not a valid .pomdp file{hint}"), &e)
    };
    if let (Some(l), Some(c)) = (line, column) {
        error = error.at(l, c);
    }
    error
}

/// A `.pomdpx` parse error in the words of every front end: a model over the limit is "too
/// large", not "invalid".
fn pomdpx_error(shown_as: &str, e: PomdpxError) -> Error {
    let mut error = if e.is_too_large() {
        Error::caused(format!("cannot load {shown_as}"), &e)
    } else {
        Error::caused(format!("{shown_as} is not a valid .pomdpx file"), &e)
    };
    if let PomdpxError::At { line, column, .. } = &e {
        error = error.at(*line, *column);
    }
    error
}

/// Builds a scenario's domain and MOMDP, refusing before enumerating it a scenario whose
/// model could exceed the memory limit (tandem-model's bound, an upper bound on the
/// MOMDP's bytes; the refusal names the online planner and the limit's setting).
fn scenario_model(
    label: String,
    scenario: Scenario,
    limits: &Limits,
    enumerate: Enumerate,
) -> Result<Model> {
    let same_name = scenario.name == label;
    let invalid = |e: &dyn std::fmt::Display| {
        Error::failure(e.to_string()).context(format!("scenario {label} is not valid"))
    };
    let generative = |refused: Option<BuildError>, scenario: Scenario| -> Result<Model> {
        let stats = ScenarioStats::of(&scenario).map_err(|e| invalid(&e))?;
        let g = Generative::from_scenario(scenario).map_err(|e| invalid(&e))?;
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
    // Ctrl-C stops the enumeration and the build within a few thousand observed parts.
    let stop = || limits.interrupted();
    let stopped = || Error::interrupted(format!("interrupted while scenario {label} was built"));
    let domain = DomainModel::new_within_until(scenario, limits.max_bytes, &stop).map_err(|e| {
        if e == BuildError::Stopped {
            return stopped();
        }
        // The refusal names the scenario; a file's label says where it came from.
        let named = matches!(e, BuildError::TooLarge { .. }) && same_name;
        let error = Error::failure(e.to_string());
        if named {
            error
        } else {
            error.context(format!("scenario {label}"))
        }
    })?;
    let momdp = domain.momdp_until(&stop).ok_or_else(stopped)?;
    Ok(Model::Scenario {
        label,
        domain: Arc::new(domain),
        momdp: Arc::new(momdp),
    })
}

/// Reads a scenario by name or path (an embedded name or a TOML file), without building
/// it: what `fit` and the studio take.
pub fn load_scenario(spec: &str, limits: &Limits) -> Result<Scenario> {
    let path = match resolve_name(spec)? {
        Named::Embedded(scenario) => return Ok(scenario),
        Named::File(path) => path,
    };
    let bytes = read_bounded(&path, limits)?;
    let shown_as = path.display().to_string();
    if format_of(&path, &bytes) != Format::Toml {
        return Err(Error::usage(format!(
            "{shown_as} is not a scenario: a scenario is an embedded name or a TOML file \
             (`tandem scenario paper` prints one)"
        ))
        .in_file(&shown_as));
    }
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Error::failure(format!("{shown_as} is not UTF-8 text")).in_file(&shown_as))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    Scenario::from_toml(text).map_err(|e| {
        Error::failure(e.to_string())
            .located_in_message()
            .context(format!("{shown_as} is not a valid scenario"))
            .in_file(&shown_as)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_content_decides_without_an_extension() {
        let p = Path::new("model");
        assert_eq!(
            format_of(p, b"<?xml version=\"1.0\"?>\n<pomdpx>"),
            Format::Pomdpx
        );
        assert_eq!(format_of(p, b"\xef\xbb\xbf  <pomdpx>"), Format::Pomdpx);
        assert_eq!(format_of(p, b"# a scenario\nname = \"x\"\n"), Format::Toml);
        assert_eq!(format_of(p, b"[rewards]\n"), Format::Toml);
        assert_eq!(
            format_of(p, b"discount: 0.95\nvalues: reward\n"),
            Format::Pomdp
        );
        assert_eq!(
            format_of(Path::new("m.POMDPX"), b"discount: 0.95"),
            Format::Pomdpx
        );
    }

    #[test]
    fn an_unknown_name_suggests_the_nearest_scenario() {
        let e = load_model(Some("papr"), &Limits::default(), Enumerate::Always)
            .err()
            .unwrap();
        assert!(
            e.message.contains("(did you mean `paper`?)"),
            "{}",
            e.message
        );
        assert!(e.is_usage());
        assert_eq!(e.file, None);
    }

    #[test]
    fn a_name_beyond_the_familys_limits_names_the_limit() {
        let e = load_model(Some("grid-256-k3"), &Limits::default(), Enumerate::Never)
            .err()
            .unwrap();
        assert!(
            e.message.starts_with("scenario grid-256-k3: "),
            "{}",
            e.message
        );
        assert!(e.message.contains("255"), "{}", e.message);
    }

    #[test]
    fn a_missing_path_names_the_file() {
        let e = load_model(
            Some("no/such/model.pomdp"),
            &Limits::default(),
            Enumerate::Always,
        )
        .err()
        .unwrap();
        assert_eq!(e.message, "cannot read no/such/model.pomdp: no such file");
        assert_eq!(e.file.as_deref(), Some("no/such/model.pomdp"));
    }

    #[test]
    fn a_bad_pomdp_text_has_its_line_and_column() {
        let e = model_from_text("pomdp", "discount 0.95", "t.pomdp", &Limits::default())
            .err()
            .unwrap();
        assert_eq!((e.line, e.column), (Some(1), Some(10)));
        assert!(
            e.message
                .starts_with("t.pomdp is not a valid .pomdp file: line 1, column 10"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_pomdpx_file_named_pomdp_is_pointed_out_as_xml() {
        let text = "<?xml version=\"1.0\"?>\n<pomdpx version=\"1.0\"></pomdpx>\n";
        let e = model_from_text("pomdp", text, "tiger.pomdp", &Limits::default())
            .err()
            .unwrap();
        assert!(
            e.message
                .starts_with("tiger.pomdp is not a valid .pomdp file (it looks like XML"),
            "{}",
            e.message
        );
    }

    #[test]
    fn control_characters_in_a_name_are_escaped() {
        let e = load_model(
            Some("pap\u{1b}[2Jer"),
            &Limits::default(),
            Enumerate::Always,
        )
        .err()
        .unwrap();
        assert!(!e.message.contains('\u{1b}'), "{:?}", e.message);
        assert!(e.message.contains("pap\\u{1b}[2Jer"), "{:?}", e.message);
    }

    #[test]
    fn a_scenario_too_large_for_the_limit_is_refused_before_it_is_built() {
        let e = load_model(Some("grid-12"), &Limits::new(1_000_000), Enumerate::Always)
            .err()
            .unwrap();
        assert!(
            e.message.contains("more than the limit of 1.0 MB"),
            "{}",
            e.message
        );
    }
}
