//! The limits of the domain's representation, which the scenario's validation, the state
//! encoding and the beliefs all use: a leaf that imports nothing, so that the modules that
//! share these numbers need not import each other.

/// The most objects a scenario may have: the observed part packs two status bits per
/// object beside the two 16-bit cells, and 16 objects fill its 64 bits.
pub const MAX_OBJECTS: usize = 16;

/// The largest grid side: cells are numbered row-major in 16 bits, and 255 × 255 = 65,025
/// cells keep every index below 2^16. (The domain's tables take about 1 kB per cell with 16
/// objects, some 60 MB at the largest grid; only the online planner can use such grids.)
pub const MAX_SIDE: u16 = 255;

/// The most hidden values an x can have: every object, and `none`.
pub const MAX_LABELS: usize = MAX_OBJECTS + 1;

/// A distribution over intention labels (index = label, see [`crate::Intention::label`]).
pub type IntentionDist = [f64; MAX_LABELS];

/// The most hidden values (type, intention) an x may have in a belief of the generative
/// model, and so in a scenario with `[[human_types]]`: T types of k + 1 labels need
/// T · (k + 1) ≤ `MAX_HIDDEN`. Equal to [`MAX_LABELS`], so that a one-type belief is the
/// intention distribution it always was; this is the one place to grow it.
pub const MAX_HIDDEN: usize = MAX_LABELS;

/// A distribution over the hidden values of an x: value `t · (k + 1) + label` is type t
/// with the intention of that label (with one type, the label itself).
pub type HiddenDist = [f64; MAX_HIDDEN];
