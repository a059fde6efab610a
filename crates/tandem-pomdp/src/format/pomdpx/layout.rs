//! How a mixed model's hidden part becomes one hidden variable of the `.pomdpx` file.
//!
//! Every observed part x gets the same values of the hidden variable, so a state is written
//! as (x, v): when every state is named `{x's name}-{suffix}` (as the domain's and every
//! model read from a `.pomdpx` file are) and each x lists its suffixes in one global order,
//! v is the suffix (the domain's intention labels `o0 … none`), so that a hidden value
//! means the same thing at every x and the tables of the hidden variable need not depend
//! on x; otherwise v is the local index of the hidden value and the variable has
//! `max_x hidden_len(x)` anonymous values. The (x, v) that no state occupies are padding
//! (see the module documentation of [`super`]).

use std::collections::HashMap;

use crate::model::{Momdp, Names};

use super::emit::why_not_a_value;

/// The hidden variable's values and where each state sits among them.
pub(super) struct Layout {
    /// The number of values of the hidden variable.
    pub(super) width: usize,
    /// The values' names (the suffixes), or `None` for anonymous values.
    pub(super) names: Option<Vec<String>>,
    /// The value of each state.
    pub(super) slot: Vec<u32>,
    /// The state at (x, v), at `x * width + v`, or [`Layout::PADDING`].
    pub(super) occupant: Vec<u32>,
}

impl Layout {
    /// No state: a padding (x, v).
    pub(super) const PADDING: u32 = u32::MAX;

    /// The layout of `model`'s hidden part.
    pub(super) fn of(model: &Momdp) -> Layout {
        let (slot, names) = match named_slots(model) {
            Some((slot, names)) => (slot, Some(names)),
            None => {
                let slot = (0..model.num_states())
                    .map(|s| (s - model.states_of(model.observed_of(s)).start) as u32)
                    .collect();
                (slot, None)
            }
        };
        let width = names.as_ref().map_or_else(
            || {
                (0..model.num_observed())
                    .map(|x| model.hidden_len(x))
                    .max()
                    .unwrap_or(1)
            },
            Vec::len,
        );
        let mut occupant = vec![Self::PADDING; model.num_observed() * width];
        for (s, &v) in slot.iter().enumerate() {
            occupant[model.observed_of(s) * width + v as usize] = s as u32;
        }
        Layout {
            width,
            names,
            slot,
            occupant,
        }
    }

    /// The state at (x, v), if one is there.
    pub(super) fn state(&self, x: usize, v: usize) -> Option<usize> {
        let s = self.occupant[x * self.width + v];
        (s != Self::PADDING).then_some(s as usize)
    }
}

/// The suffix of each state's name and the global order of the suffixes, when every state
/// is named `{x}-{suffix}`, the suffixes are valid `.pomdpx` values, and each x lists its
/// suffixes in the order of their first appearance (so that reading the file back keeps
/// every x's hidden values in their order).
fn named_slots(model: &Momdp) -> Option<(Vec<u32>, Vec<String>)> {
    let (Names::List(states), Names::List(observed)) = (model.states(), model.observed()) else {
        return None;
    };
    let mut index: HashMap<&str, u32> = HashMap::new();
    let mut names: Vec<String> = Vec::new();
    let mut slot = Vec::with_capacity(states.len());
    for (x, xname) in observed.iter().enumerate() {
        let mut last: Option<u32> = None;
        for s in model.states_of(x) {
            let suffix = states[s].strip_prefix(xname.as_str())?.strip_prefix('-')?;
            let v = match index.get(suffix) {
                Some(&v) => v,
                None => {
                    if why_not_a_value(suffix).is_some() {
                        return None;
                    }
                    let v = names.len() as u32;
                    index.insert(suffix, v);
                    names.push(suffix.to_string());
                    v
                }
            };
            // Increasing within x: the order reads back, and no suffix is used twice.
            if last.is_some_and(|l| l >= v) {
                return None;
            }
            last = Some(v);
            slot.push(v);
        }
    }
    Some((slot, names))
}
