//! What is read from a `.pomdpx` document before it is flattened: the declared variables
//! ([`VarDecl`], in SARSOP's order), the functions of the four sections ([`Function`], each
//! a [`Table`] of rules), and the memory budget that the reading and the flattening share.

use crate::hash::FastMap;

use super::error::PomdpxErrorKind as K;
use super::table::Table;

/// The values of one variable.
pub(super) enum Values {
    /// `<ValueEnum>`: names, with a lookup.
    Named {
        names: Vec<String>,
        lookup: FastMap<String, u32>,
    },
    /// `<NumValues>`: `count` values called `{prefix}{i}`.
    Numbered { count: u32, prefix: char },
}

/// A declared variable.
pub(super) struct VarDecl {
    /// `vname`, or a state variable's `vnameCurr`.
    pub(super) name: String,
    /// A state variable's `vnamePrev`.
    pub(super) prev: Option<String>,
    pub(super) values: Values,
    /// Byte offset of its element.
    pub(super) pos: usize,
}

impl VarDecl {
    /// The number of values.
    pub(super) fn len(&self) -> u32 {
        match &self.values {
            Values::Named { names, .. } => names.len() as u32,
            Values::Numbered { count, .. } => *count,
        }
    }

    /// Whether the values are anonymous (`<NumValues>`).
    pub(super) fn numbered(&self) -> bool {
        matches!(self.values, Values::Numbered { .. })
    }

    /// The name of value `i`.
    pub(super) fn value_name(&self, i: u32) -> String {
        match &self.values {
            Values::Named { names, .. } => names[i as usize].clone(),
            Values::Numbered { prefix, .. } => format!("{prefix}{i}"),
        }
    }

    /// The value an instance item names: its name, or its index (the schema's
    /// `nonNegativeInteger` form).
    pub(super) fn find(&self, token: &str) -> Option<u32> {
        let index = |t: &str| -> Option<u32> {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            t.parse::<u32>().ok().filter(|&i| i < self.len())
        };
        match &self.values {
            Values::Named { lookup, .. } => lookup.get(token).copied().or_else(|| index(token)),
            Values::Numbered { prefix, .. } => match token.strip_prefix(*prefix) {
                // `s3`, but not `s03`: SARSOP's names are exactly `format!("s{i}")`.
                Some(rest) if rest == "0" || !rest.starts_with('0') => index(rest),
                Some(_) => None,
                None => index(token),
            },
        }
    }
}

/// A variable as a parent or target: which list, which member, and for state variables
/// which step (`Prev` is also the initial step).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Slot {
    Prev(u32),
    Curr(u32),
    Action(u32),
    Obs(u32),
    Reward(u32),
}

/// The four function sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Section {
    Initial,
    Transition,
    Observation,
    Reward,
}

impl Section {
    pub(super) fn element(self) -> &'static str {
        match self {
            Section::Initial => "InitialStateBelief",
            Section::Transition => "StateTransitionFunction",
            Section::Observation => "ObsFunction",
            Section::Reward => "RewardFunction",
        }
    }
    pub(super) fn table_element(self) -> &'static str {
        match self {
            Section::Reward => "Func",
            _ => "CondProb",
        }
    }
    pub(super) fn numbers_element(self) -> &'static str {
        match self {
            Section::Reward => "ValueTable",
            _ => "ProbTable",
        }
    }
    pub(super) fn index(self) -> usize {
        self as usize
    }
}

/// One `<CondProb>` or `<Func>`.
pub(super) struct Function {
    pub(super) parents: Vec<Slot>,
    pub(super) table: Table,
    /// Byte offset of its element.
    pub(super) pos: usize,
}

/// Everything read from the file.
pub(super) struct Doc {
    pub(super) discount: f64,
    /// State variables in SARSOP's order: the fully observed ones first.
    pub(super) states: Vec<VarDecl>,
    pub(super) n_observed: usize,
    pub(super) actions: Vec<VarDecl>,
    pub(super) obs: Vec<VarDecl>,
    pub(super) rewards: Vec<VarDecl>,
    pub(super) functions: Vec<Function>,
    /// For each section, the function giving each of its variables.
    pub(super) given: [Vec<Option<usize>>; 4],
    /// The first element of each section.
    pub(super) section_pos: [Option<usize>; 4],
    pub(super) root_pos: usize,
    /// Bytes the tables may still use.
    pub(super) budget: Budget,
}

/// The memory limit, shared by the tables and the model.
pub(super) struct Budget {
    pub(super) limit: u64,
    pub(super) used: u64,
}

impl Budget {
    /// Takes `bytes` more, or says how much would be needed.
    pub(super) fn take(&mut self, bytes: u64) -> std::result::Result<(), K> {
        let total = self.used.saturating_add(bytes);
        if total > self.limit {
            return Err(K::TooLarge {
                estimate: total,
                limit: self.limit,
            });
        }
        self.used = total;
        Ok(())
    }
}

/// Bytes counted for a rule (its size, rounded up for the group's growth).
pub(super) const RULE_BYTES: u64 = 40;
/// The slot a name denotes.
pub(super) fn find_slot(doc: &Doc, name: &str) -> Option<Slot> {
    for (i, v) in doc.states.iter().enumerate() {
        if v.name == name {
            return Some(Slot::Curr(i as u32));
        }
        if v.prev.as_deref() == Some(name) {
            return Some(Slot::Prev(i as u32));
        }
    }
    let find = |vars: &[VarDecl]| vars.iter().position(|v| v.name == name).map(|i| i as u32);
    find(&doc.actions)
        .map(Slot::Action)
        .or_else(|| find(&doc.obs).map(Slot::Obs))
        .or_else(|| find(&doc.rewards).map(Slot::Reward))
}

/// The declaration behind a slot.
pub(super) fn slot_decl(doc: &Doc, slot: Slot) -> &VarDecl {
    match slot {
        Slot::Prev(i) | Slot::Curr(i) => &doc.states[i as usize],
        Slot::Action(i) => &doc.actions[i as usize],
        Slot::Obs(i) => &doc.obs[i as usize],
        Slot::Reward(i) => &doc.rewards[i as usize],
    }
}

pub(super) fn slot_len(doc: &Doc, slot: Slot) -> u32 {
    slot_decl(doc, slot).len()
}

pub(super) fn target_decl(doc: &Doc, section: Section, target: u32) -> &VarDecl {
    match section {
        Section::Initial | Section::Transition => &doc.states[target as usize],
        Section::Observation => &doc.obs[target as usize],
        Section::Reward => &doc.rewards[target as usize],
    }
}

impl VarDecl {
    /// The name a slot of this variable is written with.
    pub(super) fn name_at(&self, slot: Option<Slot>) -> String {
        match (slot, &self.prev) {
            (Some(Slot::Prev(_)), Some(prev)) => prev.clone(),
            _ => self.name.clone(),
        }
    }
}
