//! Reading SARSOP's XML `.policy` format (see the module documentation of
//! [`super`]) through the XML reader the `.pomdpx` reader shares.

use crate::format::xml::{Element, XmlErrorKind as X, XmlReader};
use crate::model::Momdp;
use crate::policy::AlphaVectors;

use super::error::{Res, SarsopPolicyErrorKind as K};
use super::shape::{PerObserved, collect, vector_length};

/// Reads the vectors of `src` for `model`, within `limit` bytes.
pub(super) fn read(src: &str, model: &Momdp, limit: u64) -> Res<AlphaVectors> {
    Reader {
        xml: XmlReader::new(src),
        model,
        limit,
    }
    .read()
}

struct Reader<'a, 'm> {
    xml: XmlReader<'a>,
    model: &'m Momdp,
    limit: u64,
}

impl<'a> Reader<'a, '_> {
    fn err<T>(&self, pos: usize, kind: impl Into<K>) -> Res<T> {
        Err(self.xml.at(pos, kind.into()).into())
    }

    /// A whole-number attribute, if present.
    fn count(
        &self,
        el: &Element<'a>,
        element: &'static str,
        attribute: &'static str,
    ) -> Res<Option<u64>> {
        match self.xml.attribute(el, attribute)? {
            None => Ok(None),
            Some(v) => match v.trim().parse::<u64>() {
                Ok(n) if !v.trim().starts_with('+') => Ok(Some(n)),
                _ => self.err(
                    el.pos,
                    X::BadAttribute {
                        element,
                        attribute,
                        value: v,
                        expected: "a whole number",
                    },
                ),
            },
        }
    }

    fn required(
        &self,
        el: &Element<'a>,
        element: &'static str,
        attribute: &'static str,
    ) -> Res<u64> {
        match self.count(el, element, attribute)? {
            Some(n) => Ok(n),
            None => self.err(el.pos, X::MissingAttribute { element, attribute }),
        }
    }

    fn read(mut self) -> Res<AlphaVectors> {
        let root = self.xml.root("Policy", "SARSOP policy")?;
        if let Some(t) = self.xml.attribute(&root, "type")?
            && t != "value"
        {
            return self.err(root.pos, K::WrongType { found: t });
        }
        let mut vectors: Option<Vec<PerObserved>> = None;
        if !root.empty {
            while let Some(el) = self.xml.child("Policy")? {
                if el.name() != "AlphaVector" {
                    return Ok(self.xml.unexpected(&el, "Policy", "<AlphaVector>")?);
                }
                if vectors.is_some() {
                    return Ok(self.xml.repeated(el.pos, "AlphaVector", "Policy")?);
                }
                vectors = Some(self.alpha_vector(&el)?);
            }
        }
        self.xml.end_of_document()?;
        let Some(per_x) = vectors else {
            return Ok(self.xml.missing(root.pos, "AlphaVector", "Policy")?);
        };
        Ok(collect(self.model, &per_x))
    }

    fn alpha_vector(&mut self, el: &Element<'a>) -> Res<Vec<PerObserved>> {
        let model = self.model;
        let (n_x, n_a) = (model.num_observed(), model.num_actions());
        let expected_len = vector_length(model);
        let len = self.required(el, "AlphaVector", "vectorLength")?;
        if len != expected_len as u64 {
            return self.err(
                el.pos,
                K::VectorLength {
                    found: len,
                    expected: expected_len,
                },
            );
        }
        if let Some(n) = self.count(el, "AlphaVector", "numObsValue")?
            && n != n_x as u64
        {
            return self.err(
                el.pos,
                K::ObservedCount {
                    found: n,
                    expected: n_x,
                },
            );
        }
        let declared = self.count(el, "AlphaVector", "numVectors")?;
        let mut per_x: Vec<PerObserved> = (0..n_x).map(|_| PerObserved::default()).collect();
        let mut found = 0usize;
        let mut used = 0u64;
        let mut row = vec![0.0; expected_len];
        let end = if el.empty {
            el.pos
        } else {
            loop {
                let Some(v) = self.xml.child("AlphaVector")? else {
                    break self.xml.last_end();
                };
                let sparse = match v.name() {
                    "Vector" => false,
                    "SparseVector" => true,
                    _ => {
                        return Ok(self.xml.unexpected(
                            &v,
                            "AlphaVector",
                            "<Vector> or <SparseVector>",
                        )?);
                    }
                };
                let element = if sparse { "SparseVector" } else { "Vector" };
                let action = self.required(&v, element, "action")?;
                if action >= n_a as u64 {
                    return self.err(v.pos, K::ActionOutOfRange { action, count: n_a });
                }
                let x = self.required(&v, element, "obsValue")?;
                if x >= n_x as u64 {
                    return self.err(
                        v.pos,
                        K::ObservedOutOfRange {
                            key: "obsValue",
                            value: x,
                            count: n_x,
                        },
                    );
                }
                let x = x as usize;
                used = used.saturating_add(model.hidden_len(x) as u64 * 8 + 4);
                if used > self.limit {
                    return self.err(
                        v.pos,
                        K::TooLarge {
                            estimate: used,
                            limit: self.limit,
                        },
                    );
                }
                row.fill(0.0);
                if sparse {
                    self.sparse(&v, &mut row)?;
                } else {
                    let t = self.xml.text(&v)?;
                    let mut count = 0;
                    for (token, pos) in t.tokens() {
                        let value = self.xml.finite(token, pos)?;
                        if count < expected_len {
                            row[count] = value;
                        }
                        count += 1;
                    }
                    if count != expected_len {
                        return self.err(
                            v.pos,
                            K::EntryCount {
                                found: count,
                                expected: expected_len,
                            },
                        );
                    }
                }
                // Entries past hidden_len(x) belong to padding states: dropped.
                let target = &mut per_x[x];
                target.actions.push(action as u32);
                target.values.extend_from_slice(&row[..model.hidden_len(x)]);
                found += 1;
            }
        };
        if let Some(declared) = declared
            && declared != found as u64
        {
            return self.err(end, K::VectorCount { declared, found });
        }
        if let Some(x) = per_x.iter().position(|v| v.actions.is_empty()) {
            return self.err(
                end,
                K::NoVectors {
                    observed: x,
                    name: model.observed().name(x),
                },
            );
        }
        Ok(per_x)
    }

    fn sparse(&mut self, v: &Element<'a>, row: &mut [f64]) -> Res<()> {
        if v.empty {
            return Ok(());
        }
        while let Some(e) = self.xml.child("SparseVector")? {
            if e.name() != "Entry" {
                return Ok(self.xml.unexpected(&e, "SparseVector", "<Entry>")?);
            }
            let t = self.xml.text(&e)?;
            let tokens: Vec<(&str, usize)> = t.tokens().collect();
            let bad = || K::BadEntry {
                text: t.trimmed().to_string(),
            };
            let [(index, ipos), (value, vpos)] = tokens[..] else {
                return self.err(t.trimmed_pos(), bad());
            };
            let Ok(i) = index.parse::<u64>() else {
                return self.err(ipos, bad());
            };
            if i >= row.len() as u64 {
                return self.err(
                    ipos,
                    K::IndexOutOfRange {
                        index: i,
                        len: row.len(),
                    },
                );
            }
            row[i as usize] = self.xml.finite(value, vpos)?;
        }
        Ok(())
    }
}
