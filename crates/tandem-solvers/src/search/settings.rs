//! The search's settings: how the upper bound is interpolated, and SARSOP's constants.

use serde::{Deserialize, Serialize};

/// How the search interpolates its upper bound between the belief points it stores.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UpperBound {
    /// The sawtooth (Hauskrecht 2000): the best of the points taken one at a time, each
    /// weighted by how much of it the belief holds.
    #[default]
    Sawtooth,
    /// The exact interpolation by linear programming (Poupart, Kim & Kim 2011) where the
    /// belief has at most 16 non-zero entries, the sawtooth elsewhere: the lowest value of a
    /// convex combination of points and corners. Never looser than the sawtooth, dearer.
    Lp,
}

impl UpperBound {
    /// Every interpolation's name, as [`UpperBound::name`] gives it.
    pub const NAMES: [&'static str; 2] = ["sawtooth", "lp"];

    /// The interpolation's name.
    pub fn name(self) -> &'static str {
        match self {
            UpperBound::Sawtooth => "sawtooth",
            UpperBound::Lp => "lp",
        }
    }
}

impl std::fmt::Display for UpperBound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of [`UpperBound::NAMES`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown upper bound `{0}`; the upper bounds are sawtooth and lp")]
pub struct UnknownUpperBound(pub String);

impl std::str::FromStr for UpperBound {
    type Err = UnknownUpperBound;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "sawtooth" => Ok(UpperBound::Sawtooth),
            "lp" => Ok(UpperBound::Lp),
            _ => Err(UnknownUpperBound(s.to_string())),
        }
    }
}

/// The SARSOP-style search's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchConfig {
    /// The trial precision ε as a fraction of the gap at b0 (SARSOP's 0.5).
    pub trial_fraction: f64,
    /// A trial stops at a node whose gap is at most `kappa ε γ^-t` (SARSOP's 0.5).
    pub kappa: f64,
    /// Vectors (and points) of an observed part are pruned when they have grown by this
    /// fraction since the last pruning (SARSOP's 0.1).
    pub prune_growth: f64,
    /// The deepest a trial goes.
    pub max_depth: u32,
    /// On models of more than a million transitions, the starting tables stop once a sweep
    /// changes no entry by more than this fraction of the value scale `max |R| / (1 - γ)`
    /// (smaller models iterate them to 1e-12 of it); each stays a bound whatever it is.
    pub start_precision: f64,
    /// How the upper bound is interpolated between its points.
    pub upper: UpperBound,
}

impl Default for SearchConfig {
    /// SARSOP's settings: ε half the gap at b0, κ = 0.5, pruning at 10% growth, trials at
    /// most 1000 deep; starting tables to 1e-6 of the value scale on large models; the
    /// sawtooth upper bound.
    fn default() -> Self {
        SearchConfig {
            trial_fraction: 0.5,
            kappa: 0.5,
            prune_growth: 0.1,
            max_depth: 1000,
            start_precision: 1e-6,
            upper: UpperBound::Sawtooth,
        }
    }
}
