//! The shape SARSOP gives its vectors: one length for every observed part (the largest
//! hidden part), and the vectors of each observed part as read, gathered into
//! [`AlphaVectors`].

use crate::model::Momdp;
use crate::policy::AlphaVectors;

/// The length of every vector in a SARSOP policy for `model`: SARSOP's |Y|, the largest
/// number of hidden values of an observed part (the number of states for a plain POMDP).
pub fn vector_length(model: &Momdp) -> usize {
    (0..model.num_observed())
        .map(|x| model.hidden_len(x))
        .max()
        .unwrap_or(0)
}

/// The vectors read for one observed part: actions, and `hidden_len(x)` values per vector.
#[derive(Default)]
pub(super) struct PerObserved {
    pub(super) actions: Vec<u32>,
    pub(super) values: Vec<f64>,
}

/// The vectors of every observed part as [`AlphaVectors`].
pub(super) fn collect(model: &Momdp, per_x: &[PerObserved]) -> AlphaVectors {
    AlphaVectors::from_fn(model, |x, push| {
        let v = &per_x[x];
        let len = model.hidden_len(x);
        for (k, &a) in v.actions.iter().enumerate() {
            push(a as usize, &v.values[k * len..(k + 1) * len]);
        }
    })
}
