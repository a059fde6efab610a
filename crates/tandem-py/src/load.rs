//! Reading models by name or path, as the command line does (`tandem-cli`'s `load.rs`, which
//! is a binary's private module and so cannot be shared): an embedded scenario, a scenario
//! TOML file, a `.pomdp` or a `.pomdpx` file, with the same refusals and the same messages.

use std::path::Path;
use std::sync::Arc;

use tandem_model::{BuildError, DomainModel, Scenario};
use tandem_pomdp::Momdp;
use tandem_pomdp::format::pomdpx::{PomdpxError, parse_pomdpx_bytes};
use tandem_pomdp::format::{ParseError, ParseOptions, parse_pomdp_bytes};

use crate::error::Failure;

/// What a model was read from, kept so that it can be written back (pickling, `save`).
#[derive(Clone, Debug)]
pub enum Source {
    /// An arranging-objects scenario; the model is rebuilt from it.
    Scenario(Box<Scenario>),
    /// A `.pomdp` file: the model is written back by tandem's writer, bit for bit.
    Pomdp,
    /// A `.pomdpx` file, kept as read: a mixed-observability model written back by the
    /// writer would gain padding states, so the text itself is what reproduces it.
    Pomdpx(Arc<str>),
    /// Arrays from Python (a plain POMDP, written back as `.pomdp`).
    Arrays,
}

impl Source {
    /// The kind's name, as `Model.kind` reports it.
    pub fn kind(&self) -> &'static str {
        match self {
            Source::Scenario(_) => "scenario",
            Source::Pomdp => "pomdp",
            Source::Pomdpx(_) => "pomdpx",
            Source::Arrays => "arrays",
        }
    }
}

/// A loaded model: the MOMDP, the domain behind it for a scenario, and where it came from.
pub struct Loaded {
    /// How the model was named.
    pub label: String,
    /// The model the robot plans with.
    pub momdp: Arc<Momdp>,
    /// The domain and its state space, for a scenario.
    pub domain: Option<Arc<DomainModel>>,
    /// What it was read from.
    pub source: Source,
}

/// The file formats a path may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Pomdp,
    Pomdpx,
    Toml,
}

/// Loads the model named by `spec`, refusing what would take more than `max_bytes`.
pub fn load(spec: &str, max_bytes: u64) -> Result<Loaded, Failure> {
    if let Ok(scenario) = Scenario::embedded(spec) {
        return scenario_model(spec.to_string(), scenario, max_bytes);
    }
    let path = Path::new(spec);
    if !path.exists() {
        let looks_like_a_name = !spec.contains(['/', '.', '\\']);
        if looks_like_a_name {
            let names = Scenario::embedded_names();
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let hint = tandem_humans::nearest(spec, &refs)
                .map(|s| format!(" (did you mean `{s}`?)"))
                .unwrap_or_default();
            return Err(Failure::new(format!(
                "`{spec}` is neither an embedded scenario{hint} nor a file; the embedded \
                 scenarios are {}",
                names.join(", ")
            )));
        }
        return Err(Failure::new(format!("cannot read {spec}: no such file")).in_file(spec));
    }
    if path.is_dir() {
        return Err(
            Failure::new(format!("{} is a directory, not a file", path.display())).in_file(spec),
        );
    }
    load_file(spec, path, max_bytes).map_err(|f| match f.file {
        Some(_) => f,
        None => f.in_file(spec),
    })
}

/// Reads and parses the file `path` (named `spec` by the caller).
fn load_file(spec: &str, path: &Path, max_bytes: u64) -> Result<Loaded, Failure> {
    let bytes = std::fs::read(path).map_err(|e| {
        Failure::new(e.to_string())
            .context(format!("cannot read {}", path.display()))
            .in_file(spec)
    })?;
    let format = match extension(path).as_deref() {
        Some("pomdp") => Format::Pomdp,
        Some("pomdpx") | Some("xml") => Format::Pomdpx,
        Some("toml") => Format::Toml,
        _ => sniff(&bytes),
    };
    let options = ParseOptions { max_bytes };
    match format {
        Format::Pomdp => {
            let momdp = parse_pomdp_bytes(&bytes, &options).map_err(|e| {
                parse_failure(&e).context(format!("{} is not a valid .pomdp file", path.display()))
            })?;
            Ok(Loaded {
                label: spec.to_string(),
                momdp: Arc::new(momdp),
                domain: None,
                source: Source::Pomdp,
            })
        }
        Format::Pomdpx => {
            let momdp = parse_pomdpx_bytes(&bytes, &options).map_err(|e| {
                pomdpx_failure(&e)
                    .context(format!("{} is not a valid .pomdpx file", path.display()))
            })?;
            // parse_pomdpx_bytes accepted the bytes, so they are UTF-8.
            let text = String::from_utf8_lossy(&bytes);
            Ok(Loaded {
                label: spec.to_string(),
                momdp: Arc::new(momdp),
                domain: None,
                source: Source::Pomdpx(Arc::from(text.as_ref())),
            })
        }
        Format::Toml => {
            let text = String::from_utf8(bytes).map_err(|_| {
                Failure::new(format!("{} is not UTF-8 text", path.display())).in_file(spec)
            })?;
            let scenario = Scenario::from_toml(&text).map_err(|e| {
                Failure::new(e.to_string())
                    .located_in_message()
                    .context(format!("{} is not a valid scenario", path.display()))
            })?;
            scenario_model(spec.to_string(), scenario, max_bytes)
        }
    }
}

/// A `.pomdp` file's text, as a model.
pub fn from_pomdp_text(text: &str, label: &str, max_bytes: u64) -> Result<Loaded, Failure> {
    let momdp = tandem_pomdp::format::parse_pomdp_with(text, &ParseOptions { max_bytes })
        .map_err(|e| parse_failure(&e).context(format!("{label} is not a valid .pomdp file")))?;
    Ok(Loaded {
        label: label.to_string(),
        momdp: Arc::new(momdp),
        domain: None,
        source: Source::Pomdp,
    })
}

/// A `.pomdpx` file's text, as a model.
pub fn from_pomdpx_text(text: &str, label: &str, max_bytes: u64) -> Result<Loaded, Failure> {
    let momdp = tandem_pomdp::format::pomdpx::parse_pomdpx_with(text, &ParseOptions { max_bytes })
        .map_err(|e| pomdpx_failure(&e).context(format!("{label} is not a valid .pomdpx file")))?;
    Ok(Loaded {
        label: label.to_string(),
        momdp: Arc::new(momdp),
        domain: None,
        source: Source::Pomdpx(Arc::from(text)),
    })
}

/// A scenario's TOML text, as a model.
pub fn from_toml_text(text: &str, label: &str, max_bytes: u64) -> Result<Loaded, Failure> {
    let scenario = Scenario::from_toml(text).map_err(|e| {
        Failure::new(e.to_string())
            .located_in_message()
            .context(format!("{label} is not a valid scenario"))
    })?;
    scenario_model(label.to_string(), scenario, max_bytes)
}

fn parse_failure(e: &ParseError) -> Failure {
    let f = Failure::new(e.to_string());
    match e {
        ParseError::Syntax { line, column, .. } => f.at(*line, *column),
        _ => f,
    }
}

fn pomdpx_failure(e: &PomdpxError) -> Failure {
    let f = Failure::new(e.to_string());
    match e {
        PomdpxError::At { line, column, .. } => f.at(*line, *column),
        _ => f,
    }
}

/// The file's extension in lower case.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Without a known extension the content decides: XML is `.pomdpx`, `key = value` lines are
/// a scenario, anything else is read as `.pomdp` (whose errors then say what is wrong).
fn sniff(bytes: &[u8]) -> Format {
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let head = head.trim_start_matches('\u{feff}').trim_start();
    if head.starts_with('<') {
        return Format::Pomdpx;
    }
    let toml = head
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| l.contains('=') || l.starts_with('['));
    if toml { Format::Toml } else { Format::Pomdp }
}

/// Builds a scenario's domain and MOMDP, refusing before enumerating it a scenario whose
/// model could exceed `max_bytes` (tandem-model's bound; the refusal is the command line's,
/// naming the online planner), as the command line does.
fn scenario_model(label: String, scenario: Scenario, max_bytes: u64) -> Result<Loaded, Failure> {
    let same_name = scenario.name == label;
    let kept = scenario.clone();
    let domain = DomainModel::new_within(scenario, max_bytes).map_err(|e| {
        // The refusal names the scenario; a file's label says where it came from.
        let named = matches!(e, BuildError::TooLarge { .. }) && same_name;
        let f = Failure::new(e.to_string());
        if named {
            f
        } else {
            f.context(format!("scenario {label}"))
        }
    })?;
    let momdp = domain.momdp();
    Ok(Loaded {
        label,
        momdp: Arc::new(momdp),
        domain: Some(Arc::new(domain)),
        source: Source::Scenario(Box::new(kept)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_content_decides_without_an_extension() {
        assert_eq!(sniff(b"<?xml version=\"1.0\"?>\n<pomdpx>"), Format::Pomdpx);
        assert_eq!(sniff(b"\xef\xbb\xbf  <pomdpx>"), Format::Pomdpx);
        assert_eq!(sniff(b"# a scenario\nname = \"x\"\n"), Format::Toml);
        assert_eq!(sniff(b"[rewards]\n"), Format::Toml);
        assert_eq!(sniff(b"discount: 0.95\nvalues: reward\n"), Format::Pomdp);
    }

    #[test]
    fn an_unknown_name_suggests_the_nearest_scenario() {
        let e = load("papr", 8 << 30).err().unwrap();
        assert!(
            e.message.contains("(did you mean `paper`?)"),
            "{}",
            e.message
        );
        assert_eq!(e.file, None);
    }

    #[test]
    fn a_missing_path_names_the_file() {
        let e = load("no/such/model.pomdp", 8 << 30).err().unwrap();
        assert_eq!(e.message, "cannot read no/such/model.pomdp: no such file");
        assert_eq!(e.file.as_deref(), Some("no/such/model.pomdp"));
    }

    #[test]
    fn a_bad_pomdp_text_has_its_line_and_column() {
        let e = from_pomdp_text("discount 0.95", "t.pomdp", 8 << 30)
            .err()
            .unwrap();
        assert_eq!((e.line, e.column), (Some(1), Some(10)));
        assert!(
            e.message
                .starts_with("t.pomdp is not a valid .pomdp file: line 1, column 10")
        );
    }

    #[test]
    fn a_scenario_too_large_for_the_limit_is_refused_before_it_is_built() {
        let e = load("grid-12", 1_000_000).err().unwrap();
        assert!(
            e.message.contains("more than the limit of 1.0 MB"),
            "{}",
            e.message
        );
    }
}
