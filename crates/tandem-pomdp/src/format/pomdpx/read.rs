//! Reading a `.pomdpx` document: one pass over the XML events, declaring the variables (in
//! `variables.rs`) and turning each `<Entry>` into table rules as soon as it is read (in
//! `entry.rs`); no document tree is built. The result is a [`Doc`] for `flatten.rs`.

use crate::format::ParseOptions;
use crate::format::xml::{Element, Text, XmlErrorKind as X, XmlReader};

use super::doc::{Doc, Function, Section, Slot, find_slot, slot_len};
use super::error::{PomdpxErrorKind as K, Result};
use super::table::Table;

/// Reads the document `src` within the memory limit of `options`.
pub(super) fn document(src: &str, options: &ParseOptions) -> Result<Doc> {
    Parser {
        xml: XmlReader::new(src),
        options: *options,
    }
    .document()
}

pub(super) struct Parser<'a> {
    pub(super) xml: XmlReader<'a>,
    pub(super) options: ParseOptions,
}

/// A function being read: its variable, then its parents and table.
pub(super) struct Reading {
    pub(super) section: Section,
    pub(super) target: u32,
    pub(super) name: String,
    pub(super) target_len: u32,
    pub(super) parents: Option<(Vec<Slot>, Vec<u32>, Table)>,
}

impl<'a> Parser<'a> {
    pub(super) fn err<T>(&self, pos: usize, kind: impl Into<K>) -> Result<T> {
        Err(self.xml.at(pos, kind.into()).into())
    }

    pub(super) fn text(&mut self, el: &Element<'a>) -> Result<Text<'a>> {
        Ok(self.xml.text(el)?)
    }

    pub(super) fn skip(&mut self, el: &Element<'a>) -> Result<()> {
        Ok(self.xml.skip(el)?)
    }

    /// The next child element of `inside`, or `None` at its end tag.
    pub(super) fn child(&mut self, inside: &str) -> Result<Option<Element<'a>>> {
        Ok(self.xml.child(inside)?)
    }

    pub(super) fn unexpected<T>(
        &self,
        el: &Element<'a>,
        inside: &str,
        expected: &'static str,
    ) -> Result<T> {
        Ok(self.xml.unexpected(el, inside, expected)?)
    }

    pub(super) fn attribute(&self, el: &Element<'a>, name: &'static str) -> Result<Option<String>> {
        Ok(self.xml.attribute(el, name)?)
    }

    pub(super) fn required(
        &self,
        el: &Element<'a>,
        element: &'static str,
        attribute: &'static str,
    ) -> Result<String> {
        Ok(self.xml.required(el, element, attribute)?)
    }

    fn document(mut self) -> Result<Doc> {
        let root = self.xml.root("pomdpx", ".pomdpx")?;
        let mut discount: Option<f64> = None;
        let mut doc: Option<Doc> = None;
        const EXPECTED: &str = "<Description>, <Discount>, <Variable>, <InitialStateBelief>, \
                                <StateTransitionFunction>, <ObsFunction> or <RewardFunction>";
        if !root.empty {
            while let Some(el) = self.child("pomdpx")? {
                match el.name() {
                    "Description" => self.skip(&el)?,
                    "Discount" => {
                        if discount.is_some() {
                            return self.err(
                                el.pos,
                                X::Repeated {
                                    element: "Discount",
                                    inside: "pomdpx",
                                },
                            );
                        }
                        let t = self.text(&el)?;
                        match crate::format::xml::number(t.trimmed()) {
                            Some(d) if (0.0..=1.0).contains(&d) => discount = Some(d),
                            _ => {
                                return self.err(
                                    t.trimmed_pos(),
                                    K::BadDiscount {
                                        text: t.trimmed().to_string(),
                                    },
                                );
                            }
                        }
                    }
                    "Variable" => {
                        if doc.is_some() {
                            return self.err(
                                el.pos,
                                X::Repeated {
                                    element: "Variable",
                                    inside: "pomdpx",
                                },
                            );
                        }
                        doc = Some(self.variables(&el, root.pos)?);
                    }
                    name @ ("InitialStateBelief"
                    | "StateTransitionFunction"
                    | "ObsFunction"
                    | "RewardFunction") => {
                        let section = match name {
                            "InitialStateBelief" => Section::Initial,
                            "StateTransitionFunction" => Section::Transition,
                            "ObsFunction" => Section::Observation,
                            _ => Section::Reward,
                        };
                        match doc.as_mut() {
                            Some(d) => self.section(&el, section, d)?,
                            None => {
                                return self.unexpected(
                                    &el,
                                    "pomdpx",
                                    "<Variable> before the functions that use its variables",
                                );
                            }
                        }
                    }
                    "TerminalStateRewardFunction" => {
                        return self.err(
                            el.pos,
                            K::Unsupported {
                                what: "SARSOP's <TerminalStateRewardFunction>",
                            },
                        );
                    }
                    _ => return self.unexpected(&el, "pomdpx", EXPECTED),
                }
            }
        }
        self.xml.end_of_document()?;
        let Some(discount) = discount else {
            return self.err(
                root.pos,
                X::Missing {
                    element: "Discount",
                    inside: "pomdpx",
                },
            );
        };
        let Some(mut doc) = doc else {
            return self.err(
                root.pos,
                X::Missing {
                    element: "Variable",
                    inside: "pomdpx",
                },
            );
        };
        doc.discount = discount;
        Ok(doc)
    }

    fn section(&mut self, el: &Element<'a>, section: Section, doc: &mut Doc) -> Result<()> {
        doc.section_pos[section.index()].get_or_insert(el.pos);
        if el.empty {
            return Ok(());
        }
        let expected = match section {
            Section::Reward => "<Func>",
            _ => "<CondProb>",
        };
        while let Some(f) = self.child(section.element())? {
            if f.name() != section.table_element() {
                return self.unexpected(&f, section.element(), expected);
            }
            self.function(&f, section, doc)?;
        }
        Ok(())
    }

    /// Resolves the `<Var>` of a function.
    fn target(&self, t: &Text<'a>, section: Section, doc: &Doc) -> Result<(u32, String, u32)> {
        let mut tokens = t.tokens();
        let (name, pos) = match (tokens.next(), tokens.next()) {
            (Some(one), None) => one,
            _ => {
                return self.err(
                    t.trimmed_pos(),
                    K::WrongVariable {
                        element: "Var",
                        name: t.trimmed().to_string(),
                        expected: "a single variable name",
                    },
                );
            }
        };
        let Some(slot) = find_slot(doc, name) else {
            return self.err(
                pos,
                K::UnknownVariable {
                    element: "Var",
                    name: name.to_string(),
                },
            );
        };
        let wrong = |expected| {
            self.err(
                pos,
                K::WrongVariable {
                    element: "Var",
                    name: name.to_string(),
                    expected,
                },
            )
        };
        let (i, len) = match (section, slot) {
            (Section::Initial, Slot::Prev(i) | Slot::Curr(i)) => (i, doc.states[i as usize].len()),
            (Section::Initial, _) => return wrong("a state variable"),
            (Section::Transition, Slot::Curr(i)) => (i, doc.states[i as usize].len()),
            (Section::Transition, Slot::Prev(_)) => {
                return wrong(
                    "the next-step name (vnameCurr) of a state variable: a transition gives \
                     the next step",
                );
            }
            (Section::Transition, _) => return wrong("a state variable"),
            (Section::Observation, Slot::Obs(i)) => (i, doc.obs[i as usize].len()),
            (Section::Observation, _) => return wrong("an observation variable (<ObsVar>)"),
            (Section::Reward, Slot::Reward(i)) => (i, 1),
            (Section::Reward, _) => return wrong("a reward variable (<RewardVar>)"),
        };
        let var_name = match section {
            Section::Observation => doc.obs[i as usize].name.clone(),
            Section::Reward => doc.rewards[i as usize].name.clone(),
            _ => name.to_string(),
        };
        Ok((i, var_name, len))
    }

    /// Resolves the `<Parent>` of a function.
    fn parents(
        &self,
        t: &Text<'a>,
        r: &Reading,
        doc: &Doc,
    ) -> Result<(Vec<Slot>, Vec<u32>, Table)> {
        let mut slots: Vec<Slot> = Vec::new();
        let mut lens: Vec<u32> = Vec::new();
        let tokens: Vec<(&str, usize)> = t.tokens().collect();
        if tokens.len() == 1 && tokens[0].0 == "null" {
            return Ok((slots, lens, Table::new(&[], r.target_len).expect("empty")));
        }
        for &(name, pos) in &tokens {
            let bad = |reason| {
                self.err(
                    pos,
                    K::BadParent {
                        variable: r.name.clone(),
                        parent: name.to_string(),
                        reason,
                    },
                )
            };
            let Some(slot) = find_slot(doc, name) else {
                if name == "null" {
                    return bad("`null` means no parents and must stand alone");
                }
                return self.err(
                    pos,
                    K::UnknownVariable {
                        element: "Parent",
                        name: name.to_string(),
                    },
                );
            };
            let slot = match (r.section, slot) {
                (_, Slot::Reward(_)) => return bad("a reward variable is no variable's parent"),
                (Section::Initial, Slot::Prev(i) | Slot::Curr(i)) => {
                    if i == r.target {
                        return bad("a variable cannot depend on itself");
                    }
                    Slot::Prev(i)
                }
                (Section::Initial, _) => {
                    return bad("the initial belief depends only on other state variables");
                }
                (Section::Transition, Slot::Obs(_)) => {
                    return bad("a transition cannot depend on an observation");
                }
                (Section::Transition, Slot::Curr(i)) if i == r.target => {
                    return bad("a variable cannot depend on itself");
                }
                (Section::Observation, Slot::Prev(_)) => {
                    return bad(
                        "an observation depends on the action and the next step, not on the \
                         previous one (use the vnameCurr name)",
                    );
                }
                (Section::Observation, Slot::Obs(i)) if i == r.target => {
                    return bad("a variable cannot depend on itself");
                }
                (_, s) => s,
            };
            if slots.contains(&slot) {
                return bad("it is listed twice");
            }
            lens.push(slot_len(doc, slot));
            slots.push(slot);
        }
        if slots.len() > 64 {
            return self.err(
                t.pos,
                K::Unsupported {
                    what: "a table with more than 64 parents",
                },
            );
        }
        let Some(table) = Table::new(&lens, r.target_len) else {
            return self.err(
                t.pos,
                K::Unsupported {
                    what: "a table whose parents have more than 2^64 joint values",
                },
            );
        };
        Ok((slots, lens, table))
    }

    fn function(&mut self, el: &Element<'a>, section: Section, doc: &mut Doc) -> Result<()> {
        let inside = section.table_element();
        let mut reading: Option<Reading> = None;
        let mut parameter = false;
        if !el.empty {
            while let Some(c) = self.child(inside)? {
                match c.name() {
                    "Var" => {
                        if reading.is_some() {
                            return self.err(
                                c.pos,
                                X::Repeated {
                                    element: "Var",
                                    inside,
                                },
                            );
                        }
                        let t = self.text(&c)?;
                        let (target, name, target_len) = self.target(&t, section, doc)?;
                        reading = Some(Reading {
                            section,
                            target,
                            name,
                            target_len,
                            parents: None,
                        });
                    }
                    "Parent" => {
                        let Some(r) = reading.as_mut() else {
                            return self.unexpected(&c, inside, "<Var> first");
                        };
                        if r.parents.is_some() {
                            return self.err(
                                c.pos,
                                X::Repeated {
                                    element: "Parent",
                                    inside,
                                },
                            );
                        }
                        let t = self.text(&c)?;
                        let parents = self.parents(&t, r, doc)?;
                        r.parents = Some(parents);
                    }
                    "Parameter" => {
                        let Some(r) = reading.as_mut() else {
                            return self.unexpected(&c, inside, "<Var> and <Parent> first");
                        };
                        if r.parents.is_none() {
                            return self.unexpected(&c, inside, "<Parent> first");
                        }
                        if parameter {
                            return self.err(
                                c.pos,
                                X::Repeated {
                                    element: "Parameter",
                                    inside,
                                },
                            );
                        }
                        parameter = true;
                        match self.attribute(&c, "type")?.as_deref() {
                            None | Some("TBL") => {}
                            Some("DD") => {
                                return self.err(
                                    c.pos,
                                    K::Unsupported {
                                        what: "a decision-diagram parameter (<Parameter \
                                               type=\"DD\">; use type=\"TBL\")",
                                    },
                                );
                            }
                            Some(other) => {
                                return self.err(
                                    c.pos,
                                    X::BadAttribute {
                                        element: "Parameter",
                                        attribute: "type",
                                        value: other.to_string(),
                                        expected: "TBL",
                                    },
                                );
                            }
                        }
                        if !c.empty {
                            while let Some(e) = self.child("Parameter")? {
                                if e.name() != "Entry" {
                                    return self.unexpected(&e, "Parameter", "<Entry>");
                                }
                                self.entry(&e, r, doc)?;
                            }
                        }
                    }
                    _ => return self.unexpected(&c, inside, "<Var>, <Parent> and <Parameter>"),
                }
            }
        }
        let missing = |element| self.err(el.pos, X::Missing { element, inside });
        let Some(r) = reading else {
            return missing("Var");
        };
        let Some((parents, _, mut table)) = r.parents else {
            return missing("Parent");
        };
        if !parameter {
            return missing("Parameter");
        }
        let slot = &mut doc.given[section.index()][r.target as usize];
        if slot.is_some() {
            return self.err(
                el.pos,
                K::RepeatedFunction {
                    variable: r.name,
                    section: section.element(),
                },
            );
        }
        *slot = Some(doc.functions.len());
        table.finish();
        doc.functions.push(Function {
            parents,
            table,
            pos: el.pos,
        });
        Ok(())
    }
}
