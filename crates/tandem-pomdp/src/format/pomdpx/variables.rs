//! The `<Variable>` section of a `.pomdpx` file: state, observation, action and reward
//! variables with their values, put in SARSOP's order (fully observed state variables
//! first), one namespace for every name, and the model's size checked against the memory
//! limit before anything is allocated.

use crate::format::xml::{Element, XmlErrorKind as X};
use crate::hash::FastMap;

use super::doc::{Budget, Doc, Values, VarDecl};
use super::error::{PomdpxErrorKind as K, Result};
use super::read::Parser;

/// Declarations in file order, before the state variables are sorted.
struct Declared {
    states: Vec<(VarDecl, bool)>,
    actions: Vec<VarDecl>,
    obs: Vec<VarDecl>,
    rewards: Vec<VarDecl>,
}

impl<'a> Parser<'a> {
    pub(super) fn variables(&mut self, el: &Element<'a>, root_pos: usize) -> Result<Doc> {
        let mut d = Declared {
            states: Vec::new(),
            actions: Vec::new(),
            obs: Vec::new(),
            rewards: Vec::new(),
        };
        if !el.empty {
            while let Some(v) = self.child("Variable")? {
                match v.name() {
                    "StateVar" => {
                        let prev = self.required(&v, "StateVar", "vnamePrev")?;
                        let curr = self.required(&v, "StateVar", "vnameCurr")?;
                        let observed = match self.attribute(&v, "fullyObs")?.as_deref() {
                            None | Some("false") | Some("0") => false,
                            Some("true") | Some("1") => true,
                            Some(other) => {
                                return self.err(
                                    v.pos,
                                    X::BadAttribute {
                                        element: "StateVar",
                                        attribute: "fullyObs",
                                        value: other.to_string(),
                                        expected: "true or false",
                                    },
                                );
                            }
                        };
                        let values = self.values(&v, &curr, 's')?;
                        d.states.push((
                            VarDecl {
                                name: curr,
                                prev: Some(prev),
                                values,
                                pos: v.pos,
                            },
                            observed,
                        ));
                    }
                    kind @ ("ObsVar" | "ActionVar") => {
                        let element = if kind == "ObsVar" {
                            "ObsVar"
                        } else {
                            "ActionVar"
                        };
                        let name = self.required(&v, element, "vname")?;
                        let prefix = if kind == "ObsVar" { 'o' } else { 'a' };
                        let values = self.values(&v, &name, prefix)?;
                        let decl = VarDecl {
                            name,
                            prev: None,
                            values,
                            pos: v.pos,
                        };
                        if kind == "ObsVar" {
                            d.obs.push(decl);
                        } else {
                            d.actions.push(decl);
                        }
                    }
                    "RewardVar" => {
                        let name = self.required(&v, "RewardVar", "vname")?;
                        self.skip(&v)?;
                        d.rewards.push(VarDecl {
                            name,
                            prev: None,
                            values: Values::Numbered {
                                count: 1,
                                prefix: 'r',
                            },
                            pos: v.pos,
                        });
                    }
                    "TerminalStateRewardVar" => {
                        return self.err(
                            v.pos,
                            K::Unsupported {
                                what: "SARSOP's <TerminalStateRewardVar>",
                            },
                        );
                    }
                    _ => {
                        return self.unexpected(
                            &v,
                            "Variable",
                            "<StateVar>, <ObsVar>, <ActionVar> or <RewardVar>",
                        );
                    }
                }
            }
        }
        if d.states.is_empty() {
            return self.err(
                el.pos,
                K::NoVariables {
                    element: "StateVar",
                },
            );
        }
        if d.actions.is_empty() {
            return self.err(
                el.pos,
                K::NoVariables {
                    element: "ActionVar",
                },
            );
        }
        // SARSOP's order: fully observed variables first, each group in file order.
        let (mut observed, hidden): (Vec<_>, Vec<_>) = d.states.into_iter().partition(|s| s.1);
        let n_observed = observed.len();
        observed.extend(hidden);
        let states: Vec<VarDecl> = observed.into_iter().map(|s| s.0).collect();

        // Every name in one namespace, as SARSOP's map of variables.
        let mut seen: FastMap<&str, ()> = FastMap::default();
        let all = states
            .iter()
            .flat_map(|v| [Some(v.name.as_str()), v.prev.as_deref()].map(|n| (n, v.pos)))
            .chain(
                d.actions
                    .iter()
                    .chain(&d.obs)
                    .chain(&d.rewards)
                    .map(|v| (Some(v.name.as_str()), v.pos)),
            );
        for (name, pos) in all {
            if let Some(name) = name
                && seen.insert(name, ()).is_some()
            {
                return self.err(
                    pos,
                    K::DuplicateName {
                        name: name.to_string(),
                    },
                );
            }
        }

        // Sizes, and the memory the model will need, before anything is allocated.
        let product = |vars: &[VarDecl]| {
            vars.iter()
                .try_fold(1u64, |acc, v| acc.checked_mul(v.len() as u64))
        };
        let too_many = |what| self.xml.at(el.pos, K::TooMany { what });
        let n_s = product(&states)
            .filter(|&n| n <= u32::MAX as u64)
            .ok_or_else(|| too_many("states"))?;
        let n_a = product(&d.actions)
            .filter(|&n| n <= u32::MAX as u64)
            .ok_or_else(|| too_many("actions"))?;
        product(&d.obs)
            .filter(|&n| n <= u32::MAX as u64)
            .ok_or_else(|| too_many("observations"))?;
        // Per (s, a): two row offsets, a reward, and room for the flattening's own rows;
        // per state: its observed part and, for named states, a name.
        let named = states.iter().any(|v| !v.numbered());
        let estimate = n_s
            .saturating_mul(n_a)
            .saturating_mul(48)
            .saturating_add(n_s.saturating_mul(if named { 48 } else { 8 }));
        let mut budget = Budget {
            limit: self.options.max_bytes,
            used: 0,
        };
        budget.take(estimate).map_err(|k| self.xml.at(el.pos, k))?;
        let given = [
            vec![None; states.len()],
            vec![None; states.len()],
            vec![None; d.obs.len()],
            vec![None; d.rewards.len()],
        ];
        Ok(Doc {
            discount: 0.0,
            states,
            n_observed,
            actions: d.actions,
            obs: d.obs,
            rewards: d.rewards,
            functions: Vec::new(),
            given,
            section_pos: [None; 4],
            root_pos,
            budget,
        })
    }

    /// The `<ValueEnum>` or `<NumValues>` of a variable.
    fn values(&mut self, el: &Element<'a>, variable: &str, prefix: char) -> Result<Values> {
        let mut values: Option<Values> = None;
        let inside = el.name().to_string();
        if !el.empty {
            while let Some(c) = self.child(&inside)? {
                let name = c.name().to_string();
                if name != "ValueEnum" && name != "NumValues" {
                    return self.unexpected(&c, &inside, "<ValueEnum> or <NumValues>");
                }
                if values.is_some() {
                    return self.unexpected(&c, &inside, "one <ValueEnum> or <NumValues>");
                }
                let t = self.text(&c)?;
                if name == "ValueEnum" {
                    let mut names = Vec::new();
                    let mut lookup = FastMap::default();
                    for (token, pos) in t.tokens() {
                        if lookup
                            .insert(token.to_string(), names.len() as u32)
                            .is_some()
                        {
                            return self.err(
                                pos,
                                K::DuplicateValue {
                                    variable: variable.to_string(),
                                    value: token.to_string(),
                                },
                            );
                        }
                        names.push(token.to_string());
                    }
                    if names.len() > u32::MAX as usize {
                        return self.err(c.pos, K::TooMany { what: "values" });
                    }
                    values = Some(Values::Named { names, lookup });
                } else {
                    let text = t.trimmed();
                    match text.parse::<u32>() {
                        Ok(count) if count >= 1 && !text.starts_with('+') => {
                            values = Some(Values::Numbered { count, prefix });
                        }
                        _ => {
                            return self.err(
                                t.trimmed_pos(),
                                K::BadCount {
                                    text: text.to_string(),
                                },
                            );
                        }
                    }
                }
            }
        }
        match values {
            Some(v) if !matches!(&v, Values::Named { names, .. } if names.is_empty()) => Ok(v),
            _ => self.err(
                el.pos,
                K::NoValues {
                    variable: variable.to_string(),
                },
            ),
        }
    }
}
