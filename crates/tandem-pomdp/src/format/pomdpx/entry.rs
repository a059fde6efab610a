//! One `<Entry>` of a `<CondProb>` or `<Func>`: its `<Instance>` items (a value, `*` or
//! `-` per parent, then one for the variable) and its numbers (or `identity`, `uniform`)
//! turned into the table's rules, with every count checked against the instance and the
//! memory limit.

use crate::format::xml::{Element, Text, XmlErrorKind as X};

use super::doc::{Doc, RULE_BYTES, Section, slot_decl, target_decl};
use super::error::{PomdpxErrorKind as K, Result};
use super::read::{Parser, Reading};
use super::table::{Rule, RuleKind};

impl<'a> Parser<'a> {
    pub(super) fn entry(&mut self, el: &Element<'a>, r: &mut Reading, doc: &mut Doc) -> Result<()> {
        let numbers_element = r.section.numbers_element();
        let mut instance: Option<Text<'a>> = None;
        let mut numbers: Option<(Text<'a>, usize)> = None;
        if !el.empty {
            while let Some(c) = self.child("Entry")? {
                match c.name() {
                    "Instance" if instance.is_none() => instance = Some(self.text(&c)?),
                    name if name == numbers_element && instance.is_some() && numbers.is_none() => {
                        numbers = Some((self.text(&c)?, c.pos));
                    }
                    _ => {
                        let expected = match r.section {
                            Section::Reward => "<Instance> then <ValueTable>",
                            _ => "<Instance> then <ProbTable>",
                        };
                        return self.unexpected(&c, "Entry", expected);
                    }
                }
            }
        }
        let Some(instance) = instance else {
            return self.err(
                el.pos,
                X::Missing {
                    element: "Instance",
                    inside: "Entry",
                },
            );
        };
        let Some((numbers, numbers_pos)) = numbers else {
            return self.err(
                el.pos,
                X::Missing {
                    element: numbers_element,
                    inside: "Entry",
                },
            );
        };
        self.add_entry(r, doc, el.pos, &instance, &numbers, numbers_pos)
    }

    /// Turns one entry into rules.
    fn add_entry(
        &self,
        r: &mut Reading,
        doc: &mut Doc,
        entry_pos: usize,
        instance: &Text<'a>,
        numbers: &Text<'a>,
        numbers_pos: usize,
    ) -> Result<()> {
        #[derive(Clone, Copy, PartialEq)]
        enum Item {
            Value(u32),
            Star,
            Dash,
        }
        let is_cond = r.section != Section::Reward;
        let (slots, lens, table) = r.parents.as_mut().expect("checked by the caller");
        let n_parents = slots.len();
        let n_items = n_parents + is_cond as usize;
        // The items of the instance; with `null` parents a reward's instance may be empty
        // or hold one `-`, `*` or `null`.
        let mut items: Vec<Item> = Vec::with_capacity(n_items);
        let mut count = 0usize;
        for (token, pos) in instance.tokens() {
            count += 1;
            if count > n_items {
                continue;
            }
            let i = items.len();
            let item = match token {
                "*" => Item::Star,
                "-" => Item::Dash,
                _ => {
                    let var = if i < n_parents {
                        slot_decl(doc, slots[i])
                    } else {
                        target_decl(doc, r.section, r.target)
                    };
                    match var.find(token) {
                        Some(v) => Item::Value(v),
                        None => {
                            return self.err(
                                pos,
                                K::UnknownValue {
                                    variable: var.name_at(slots.get(i).copied()),
                                    value: token.to_string(),
                                },
                            );
                        }
                    }
                }
            };
            items.push(item);
        }
        let null_reward = !is_cond && n_parents == 0 && count == 1;
        if count != n_items && !null_reward {
            return self.err(
                instance.trimmed_pos(),
                K::InstanceLength {
                    variable: r.name.clone(),
                    expected: n_items,
                    found: count,
                    layout: if is_cond {
                        "one per parent, then one for the variable"
                    } else {
                        "one per parent"
                    },
                },
            );
        }
        let dash_parents: Vec<usize> = (0..n_parents).filter(|&i| items[i] == Item::Dash).collect();
        let target_item = if is_cond {
            items[n_parents]
        } else {
            Item::Value(0)
        };
        let target_len = r.target_len;
        let combos: u64 = dash_parents
            .iter()
            .try_fold(1u64, |acc, &i| acc.checked_mul(lens[i] as u64))
            .unwrap_or(u64::MAX);

        // The numbers, or a keyword.
        enum Numbers {
            Identity,
            Uniform,
            List(Vec<f64>),
        }
        let mut tokens = numbers.tokens();
        let first = tokens.next();
        let keyword = match first {
            Some((t, _)) if tokens.next().is_none() => {
                if t.eq_ignore_ascii_case("identity") {
                    Some("identity")
                } else if t.eq_ignore_ascii_case("uniform") {
                    Some("uniform")
                } else {
                    None
                }
            }
            _ => None,
        };
        let keyword_err = |keyword, reason| {
            self.err(
                numbers.trimmed_pos(),
                K::Keyword {
                    keyword,
                    variable: r.name.clone(),
                    reason,
                },
            )
        };
        let values = match keyword {
            Some(k) if !is_cond => {
                return keyword_err(k, "a <ValueTable> holds numbers only");
            }
            Some(k) if target_item != Item::Dash => {
                return keyword_err(k, "the variable's own item in the <Instance> must be `-`");
            }
            Some("identity") => {
                if dash_parents.len() != 1 {
                    return keyword_err(
                        "identity",
                        "the <Instance> needs exactly one `-` among the parents",
                    );
                }
                if lens[dash_parents[0]] != target_len {
                    return keyword_err(
                        "identity",
                        "the `-` parent must have as many values as the variable",
                    );
                }
                Numbers::Identity
            }
            Some(_) => Numbers::Uniform,
            None => {
                let mut list = Vec::new();
                for (token, pos) in numbers.tokens() {
                    let v = match crate::format::xml::finite_number(token) {
                        Ok(v) => v,
                        Err(kind) => return self.err(pos, kind),
                    };
                    if is_cond && !(0.0..=1.0).contains(&v) {
                        return self.err(
                            pos,
                            K::NotAProbability {
                                text: token.to_string(),
                            },
                        );
                    }
                    list.push(v);
                }
                let per_combo = if target_item == Item::Dash {
                    target_len as u64
                } else {
                    1
                };
                let expected = combos.saturating_mul(per_combo);
                if list.len() as u64 != expected {
                    return self.err(
                        numbers_pos,
                        K::TableLength {
                            variable: r.name.clone(),
                            table: r.section.numbers_element(),
                            expected,
                            found: list.len(),
                        },
                    );
                }
                Numbers::List(list)
            }
        };
        doc.budget
            .take(combos.saturating_mul(RULE_BYTES))
            .map_err(|k| self.xml.at(entry_pos, k))?;

        let seq = table.entry_pos.len() as u32;
        table.entry_pos.push(entry_pos);
        let mut stars = 0u64;
        let mut base = 0u64;
        for (i, item) in items.iter().enumerate().take(n_parents) {
            match *item {
                Item::Star => stars |= 1 << i,
                Item::Value(v) => base += v as u64 * table.stride[i],
                Item::Dash => {}
            }
        }
        let dense_start = table.dense.len();
        if let (Numbers::List(list), Item::Dash) = (&values, target_item) {
            table.dense.extend_from_slice(list);
        }
        // Every combination of the `-` parents, the first varying slowest.
        let mut combo = vec![0u32; dash_parents.len()];
        for k in 0..combos as usize {
            let key = base
                + dash_parents
                    .iter()
                    .zip(&combo)
                    .map(|(&i, &v)| v as u64 * table.stride[i])
                    .sum::<u64>();
            let kind = match (&values, target_item) {
                (Numbers::Identity, _) => RuleKind::Unit(combo[0]),
                (Numbers::Uniform, _) => RuleKind::Uniform,
                (Numbers::List(_), Item::Dash) => {
                    RuleKind::Dense(dense_start + k * target_len as usize)
                }
                (Numbers::List(list), Item::Star) => RuleKind::Constant(list[k]),
                (Numbers::List(list), Item::Value(v)) => RuleKind::Cell(v, list[k]),
            };
            table.push(stars, Rule { key, seq, kind });
            for j in (0..combo.len()).rev() {
                combo[j] += 1;
                if combo[j] < lens[dash_parents[j]] {
                    break;
                }
                combo[j] = 0;
            }
        }
        Ok(())
    }
}
