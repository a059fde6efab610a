//! The public types of fitting: what to fit ([`FitConfig`], [`FitKind`]) and what it gives
//! ([`Fit`], its [`Candidate`]s, each [`FittedType`] with its [`Parameter`]s), and why it
//! fails ([`FitError`]).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;
use tandem_model::HumanModelParams;
use tandem_model::{HumanType, TypeKind};

/// The kinds a type may be fitted as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitKind {
    /// Boltzmann moves: rationality, redraw_beta, idle, switch.
    Boltzmann,
    /// The closest-first rule: noise.
    ClosestFirst,
    /// Uniform moves: nothing to fit.
    Random,
    /// The fickle rule: switch, noise.
    Fickle,
}

impl FitKind {
    /// The names `--kinds` accepts, in order.
    pub const NAMES: [&'static str; 4] = ["boltzmann", "closest-first", "random", "fickle"];

    /// The kind's name.
    pub fn name(self) -> &'static str {
        match self {
            FitKind::Boltzmann => "boltzmann",
            FitKind::ClosestFirst => "closest-first",
            FitKind::Random => "random",
            FitKind::Fickle => "fickle",
        }
    }

    /// The number of constants fitted.
    pub fn parameters(self) -> usize {
        match self {
            FitKind::Boltzmann => 4,
            FitKind::ClosestFirst => 1,
            FitKind::Random => 0,
            FitKind::Fickle => 2,
        }
    }
}

impl fmt::Display for FitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A kind name that is not one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "unknown kind `{}`; the kinds are boltzmann, closest-first, random and fickle",
    tandem_pomdp::Shown(.0)
)]
pub struct UnknownKind(pub String);

impl FromStr for FitKind {
    type Err = UnknownKind;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "boltzmann" => Ok(FitKind::Boltzmann),
            "closest-first" => Ok(FitKind::ClosestFirst),
            "random" => Ok(FitKind::Random),
            "fickle" => Ok(FitKind::Fickle),
            other => Err(UnknownKind(other.to_string())),
        }
    }
}

/// What to fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitConfig {
    /// The number of types K.
    pub types: usize,
    /// The kinds each type may take.
    pub kinds: Vec<FitKind>,
    /// The seed of the starts of types of one kind.
    pub seed: u64,
    /// EM stops when an iteration gains less than this per episode.
    pub tolerance: f64,
    /// EM stops after this many iterations.
    pub max_iterations: usize,
}

impl FitConfig {
    /// K types of the given kinds, seed 0, tolerance 1e-6 per episode, 500 iterations.
    pub fn new(types: usize, kinds: Vec<FitKind>) -> FitConfig {
        FitConfig {
            types,
            kinds,
            seed: 0,
            tolerance: 1e-6,
            max_iterations: 500,
        }
    }
}

/// A fitted constant with its 95% interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Parameter {
    /// Its name in `[[human_types]]`.
    pub name: &'static str,
    /// The estimate.
    pub value: f64,
    /// Its standard error from the observed information (infinite if undetermined).
    pub std_error: f64,
    /// The 95% interval, clipped to the constant's range.
    pub ci95: [f64; 2],
}

/// One fitted type.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedType {
    /// Its kind and constants.
    pub kind: FitKind,
    /// The mixture weight (the prior of the written type).
    pub weight: f64,
    /// The weight's 95% interval.
    pub weight_ci95: [f64; 2],
    /// The fitted constants.
    pub parameters: Vec<Parameter>,
    /// The sum of its responsibilities: the episodes it explains.
    pub episodes: f64,
    /// The log-likelihood of the episodes under this type, weighted by responsibility.
    pub log_likelihood: f64,
}

impl FittedType {
    /// The type as the model takes it.
    pub fn type_kind(&self) -> TypeKind {
        let v = |i: usize| self.parameters[i].value;
        match self.kind {
            FitKind::Boltzmann => TypeKind::Boltzmann(HumanModelParams {
                rationality: v(0),
                redraw_beta: v(1),
                idle: v(2),
                switch: v(3),
            }),
            FitKind::ClosestFirst => TypeKind::ClosestFirst { noise: v(0) },
            FitKind::Random => TypeKind::Random,
            FitKind::Fickle => TypeKind::Fickle {
                switch: v(0),
                noise: v(1),
            },
        }
    }
}

/// One candidate combination of kinds, fitted.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// The kinds of its types.
    pub kinds: Vec<FitKind>,
    /// Its maximised log-likelihood.
    pub log_likelihood: f64,
    /// Its BIC.
    pub bic: f64,
    /// EM iterations.
    pub iterations: usize,
    /// Whether EM met its stopping rule before the iteration cap.
    pub converged: bool,
}

/// The result of [`fit`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// The fitted types, in the order of the kept candidate's kinds.
    pub types: Vec<FittedType>,
    /// The log-likelihood of every human move.
    pub log_likelihood: f64,
    /// −2 log L + p ln(moves).
    pub bic: f64,
    /// The episodes fitted.
    pub episodes: usize,
    /// The human moves fitted.
    pub moves: usize,
    /// EM iterations of the kept candidate.
    pub iterations: usize,
    /// Whether its EM met the stopping rule.
    pub converged: bool,
    /// Every candidate tried, in order.
    pub candidates: Vec<Candidate>,
    /// Each episode's responsibilities, one per type.
    pub responsibilities: Vec<Vec<f64>>,
}

impl Fit {
    /// The fitted types as `[[human_types]]` entries: named by kind (`boltzmann`,
    /// `closest-first`, ...; a second of one kind `boltzmann-2`), their weights as priors.
    pub fn human_types(&self) -> Vec<HumanType> {
        let mut out: Vec<HumanType> = Vec::new();
        for t in &self.types {
            let base = t.kind.name();
            let same = out
                .iter()
                .filter(|h| h.name == base || h.name.starts_with(&format!("{base}-")))
                .count();
            let name = if same == 0 {
                base.to_string()
            } else {
                format!("{base}-{}", same + 1)
            };
            out.push(HumanType {
                name,
                // A prior must be positive; a type no episode chose keeps a trace of one.
                prior: t.weight.max(1e-12),
                kind: t.type_kind(),
            });
        }
        out
    }
}

/// Why a fit could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// No episodes were given.
    #[error("no episodes to fit")]
    NoEpisodes,
    /// No kinds were allowed.
    #[error("no kinds to fit: give at least one of boltzmann, closest-first, random, fickle")]
    NoKinds,
    /// The number of types is not possible.
    #[error(
        "{types} types cannot be fitted: {reason} (at most {max} for this scenario and these \
         episodes)"
    )]
    Types {
        /// The number asked for.
        types: usize,
        /// Why not.
        reason: &'static str,
        /// The most possible.
        max: usize,
    },
    /// The tolerance or the iteration cap is not usable.
    #[error("{0}")]
    Config(String),
}
