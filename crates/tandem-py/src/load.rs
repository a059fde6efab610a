//! Models by name, path or text, through `tandem-io` (the loader every front end calls), so
//! that Python and the command line refuse the same things with the same words; and the
//! Python side of the shared rules: `max_memory=` read once, the file a model came from (no
//! output may replace it), long reads and builds run off the GIL and stopped by Ctrl-C.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use pyo3::prelude::*;
use tandem_io::{Enumerate, Limits, Spelling};
use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::Momdp;

use crate::error::{Failure, error, interrupted};
use crate::run::interruptible;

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

/// A loaded model: the MOMDP, the domain behind it for a scenario, where it came from, and
/// the file it was read from.
pub struct Loaded {
    /// How the model was named.
    pub label: String,
    /// The model the robot plans with.
    pub momdp: Arc<Momdp>,
    /// The domain and its state space, for a scenario.
    pub domain: Option<Arc<DomainModel>>,
    /// What it was read from.
    pub source: Source,
    /// The file it was read from, if it was (an input no save may replace).
    pub file: Option<PathBuf>,
}

impl Loaded {
    /// The Python side of a model `tandem-io` loaded (enumerated: the package's models are).
    fn of(model: tandem_io::Model, file: Option<PathBuf>) -> Result<Loaded, Failure> {
        Ok(match model {
            tandem_io::Model::Scenario {
                label,
                domain,
                momdp,
            } => Loaded {
                label,
                source: Source::Scenario(Box::new(domain.domain().scenario().clone())),
                momdp,
                domain: Some(domain),
                file,
            },
            tandem_io::Model::Pomdp {
                label,
                momdp,
                pomdpx,
            } => Loaded {
                label,
                momdp,
                domain: None,
                source: pomdpx.map_or(Source::Pomdp, Source::Pomdpx),
                file,
            },
            generative => {
                return Err(generative
                    .momdp()
                    .err()
                    .map(Failure::from)
                    .unwrap_or_else(|| {
                        Failure::new(format!("{} was not enumerated", generative.label()))
                    }));
            }
        })
    }
}

/// The limits of a `max_memory=` in Python's spelling, stopped by `interrupt`.
pub fn limits(max_bytes: u64, interrupt: &Arc<AtomicBool>) -> Limits {
    Limits::new(max_bytes)
        .with_interrupt(Arc::clone(interrupt))
        .spelled(Spelling::Keyword)
}

/// Runs a load off the GIL within `max_bytes`, stopped by Ctrl-C (a `KeyboardInterrupt`
/// then, with nothing to keep).
pub fn interruptibly<T: Send>(
    py: Python<'_>,
    max_bytes: u64,
    what: &str,
    load: impl FnOnce(&Limits) -> Result<T, Failure> + Send,
) -> PyResult<T> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let limits = limits(max_bytes, &interrupt);
    let finished = interruptible(py, &interrupt, || load(&limits))?;
    match (finished.value, finished.signal) {
        (Ok(loaded), None) => Ok(loaded),
        (_, Some(signal)) => {
            if signal.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                return Err(interrupted(
                    py,
                    &format!("interrupted while loading {what}: nothing loaded"),
                    py.None().into_bound(py),
                ));
            }
            Err(signal)
        }
        (Err(e), None) => Err(e.into()),
    }
}

/// Loads the model named by `spec` within `limits`.
pub fn load(spec: &str, limits: &Limits) -> Result<Loaded, Failure> {
    let model = tandem_io::load_model(Some(spec), limits, Enumerate::Always)?;
    let file = tandem_io::model_file(Some(spec)).map(|p| p.canonicalize().unwrap_or(p));
    Loaded::of(model, file)
}

/// A model from the text of its file (`kind` is `scenario`, `pomdp` or `pomdpx`), named
/// `label`.
pub fn from_text(kind: &str, text: &str, label: &str, limits: &Limits) -> Result<Loaded, Failure> {
    let model = tandem_io::model_from_text(kind, text, label, limits)?;
    Loaded::of(model, None)
}

/// A `max_memory=` argument: an int of bytes, or a size such as "500M" or "8G" (K = 1000,
/// KiB = 1024); the command line's 8G when absent.
pub fn max_bytes(arg: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    let Some(arg) = arg else {
        return Ok(tandem_io::DEFAULT_MAX_BYTES);
    };
    if arg.is_instance_of::<pyo3::types::PyBool>() {
        return Err(error(
            "max_memory= must be a number of bytes or a size such as \"8G\", not a bool",
        ));
    }
    if let Ok(n) = arg.extract::<i128>() {
        return u64::try_from(n).ok().filter(|&n| n > 0).ok_or_else(|| {
            error(format!(
                "max_memory={n}: a size must be a positive number of bytes below 2^64"
            ))
        });
    }
    let s: String = arg
        .extract()
        .map_err(|_| error("max_memory= must be a number of bytes or a size such as \"8G\""))?;
    tandem_pomdp::parse_bytes(&s).map_err(|e| error(format!("max_memory={s:?}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(max_bytes: u64) -> Limits {
        Limits::new(max_bytes).spelled(Spelling::Keyword)
    }

    #[test]
    fn an_unknown_name_suggests_the_nearest_scenario() {
        let e = load("papr", &plain(8 << 30)).err().unwrap();
        assert!(
            e.message.contains("(did you mean `paper`?)"),
            "{}",
            e.message
        );
        assert_eq!(e.file, None);
    }

    #[test]
    fn a_scenario_too_large_for_the_limit_names_the_keyword() {
        let e = load("grid-12", &plain(1_000_000)).err().unwrap();
        assert!(
            e.message.contains("more than the limit of 1.0 MB"),
            "{}",
            e.message
        );
    }
}
