//! An emulation of how SARSOP's `pomdpsol` loads a `.pomdpx` file (AdaCompNUS/sarsop,
//! `src/Parser/POMDPX/FactoredPomdp.cpp`, `Function.cpp` and `SparseTable.cpp`), written
//! apart from tandem's reader so that tandem's exports are checked against the rules of the
//! program that defines the format rather than against tandem's reading of it.
//!
//! [`sarsop_load`] applies the loader's rules, each an error naming it ([`Rule`]), and gives
//! the model as SARSOP sees it, flattened densely (small models only: like the loader, it
//! enumerates every combination of a table's parents):
//!
//! - [`Rule::Declared`]: every `<Var>` and `<Parent>` is a declared variable; `null` is a
//!   parent only in `<InitialStateBelief>` (`createFunction`).
//! - [`Rule::InstanceLength`]: an `<Instance>` has one item per parent, plus one for the
//!   variable in a `<CondProb>` (`createFunction`).
//! - [`Rule::InstanceValue`]: every item is `*`, `-` or the *name* of a value
//!   (`checkInstanceMatchesParent`: SARSOP does not accept indices).
//! - [`Rule::Uniform`]: `uniform` only in the initial belief, with parent `null` and
//!   instance `-`.
//! - [`Rule::Identity`]: `identity` only with the last item `-` and exactly one `-` among
//!   the parents' items, that parent with as many values as the variable
//!   (`checkIdentityIsValid`).
//! - [`Rule::TableLength`]: a table lists one number per combination of the `-` items.
//! - [`Rule::BeliefSum`]: the initial belief's tables are not deduplicated: every entry's
//!   cells are *added*, and every row (each combination of parent values, used or not)
//!   must sum to 1 within 1e-6, or `pomdpsol` stops ("Probabilities sum up to 2"); so a
//!   default entry followed by an override is refused.
//! - [`Rule::MissingRow`]: every row of a transition or observation table has at least
//!   one entry (`checkNoMissingEntries`; a 0 counts); then entries of one cell keep the
//!   last (`convertForUse`: a stable sort and `removeRedundantEntries`).
//! - [`Rule::RowSum`]: each such row then sums to 1 within 1e-6 (SARSOP only warns; an
//!   export must not draw the warning).
//! - [`Rule::Dbn`]: a fully observed state variable has no parent of the same step; a
//!   hidden one no hidden parent of the same step (`validateModel`); an observation has
//!   only actions and next-step variables as parents.
//! - [`Rule::OneFunction`]: one function per variable in each section, and one initial
//!   belief per state variable.
//! - [`Rule::TableRows`]: a table's rows (the product of its parents' sizes) fit SARSOP's
//!   `int`.

use std::collections::HashMap;

use quick_xml::Reader;
use quick_xml::events::Event;

/// The loader rule a file breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Not well-formed, or missing a required element.
    Xml,
    /// A name that is not a declared variable, or `null` outside the initial belief.
    Declared,
    /// An instance with the wrong number of items.
    InstanceLength,
    /// An instance item that is not `*`, `-` or a value's name.
    InstanceValue,
    /// `uniform` outside the initial belief's null-parent `-` entry.
    Uniform,
    /// `identity` without its one `-` parent and `-` variable of equal size.
    Identity,
    /// A table with the wrong number of numbers.
    TableLength,
    /// An initial-belief row whose added entries do not sum to 1.
    BeliefSum,
    /// A transition or observation row without any entry.
    MissingRow,
    /// A transition or observation row that does not sum to 1.
    RowSum,
    /// A parent that SARSOP's DBN does not allow.
    Dbn,
    /// Not exactly one function per variable.
    OneFunction,
    /// A table with more rows than an `int` counts.
    TableRows,
}

/// A file refused: the rule and what broke it.
#[derive(Clone, Debug, PartialEq)]
pub struct Refused {
    /// The rule.
    pub rule: Rule,
    /// What broke it.
    pub detail: String,
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}: {}", self.rule, self.detail)
    }
}

fn refuse<T>(rule: Rule, detail: impl Into<String>) -> Result<T, Refused> {
    Err(Refused {
        rule,
        detail: detail.into(),
    })
}

/// The model as SARSOP loads it, over the joint state in SARSOP's order (fully observed
/// state variables first, each group in file order, the last varying fastest).
#[derive(Clone, Debug, PartialEq)]
pub struct SarsopModel {
    /// The discount.
    pub discount: f64,
    /// The number of joint states, actions and observations.
    pub sizes: [usize; 3],
    /// The number of values of the fully observed part (1 when there is none).
    pub observed: usize,
    /// T(s, a, s') at `(s * actions + a) * states + s'`.
    pub transition: Vec<f64>,
    /// O(a, s', z) at `(s' * actions + a) * observations + z`.
    pub observation: Vec<f64>,
    /// R(s, a) at `s * actions + a`.
    pub reward: Vec<f64>,
    /// b0(s).
    pub initial: Vec<f64>,
}

/// An element of the document.
#[derive(Debug, Default)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    text: String,
    children: Vec<Node>,
}

impl Node {
    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }
    fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    fn tokens(&self) -> Vec<&str> {
        self.text.split_whitespace().collect()
    }
}

fn parse_xml(text: &str) -> Result<Node, Refused> {
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Node> = vec![Node::default()];
    let open = |e: &quick_xml::events::BytesStart<'_>| -> Result<Node, Refused> {
        let mut attrs = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|e| Refused {
                rule: Rule::Xml,
                detail: e.to_string(),
            })?;
            attrs.push((a.key.as_ref().to_string(), a.value.to_string()));
        }
        Ok(Node {
            name: e.name().as_ref().to_string(),
            attrs,
            ..Node::default()
        })
    };
    loop {
        match reader.read_event() {
            Err(e) => return refuse(Rule::Xml, e.to_string()),
            Ok(Event::Start(e)) => stack.push(open(&e)?),
            Ok(Event::Empty(e)) => {
                let n = open(&e)?;
                stack.last_mut().expect("root").children.push(n);
            }
            Ok(Event::End(_)) => {
                let n = stack.pop().expect("balanced");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(n),
                    None => return refuse(Rule::Xml, "unbalanced"),
                }
            }
            Ok(Event::Text(t)) => {
                stack
                    .last_mut()
                    .expect("root")
                    .text
                    .push_str(&t.into_inner());
            }
            Ok(Event::GeneralRef(r)) => {
                let name = r.into_inner();
                let Some(c) = quick_xml::escape::resolve_predefined_entity(&name) else {
                    return refuse(Rule::Xml, format!("entity &{name};"));
                };
                stack.last_mut().expect("root").text.push_str(c);
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
        }
    }
    let mut doc = stack.pop().expect("document");
    doc.children
        .pop()
        .map_or_else(|| refuse(Rule::Xml, "no root"), Ok)
}

/// A declared variable.
#[derive(Debug)]
struct Var {
    values: Vec<String>,
    observed: bool,
}

/// Where a name points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Prev(usize),
    Curr(usize),
    Action(usize),
    Obs(usize),
    Reward(usize),
}

struct Model {
    states: Vec<Var>,
    actions: Vec<Var>,
    obs: Vec<Var>,
    names: HashMap<String, Slot>,
}

impl Model {
    fn var(&self, slot: Slot) -> Option<&Var> {
        match slot {
            Slot::Prev(i) | Slot::Curr(i) => Some(&self.states[i]),
            Slot::Action(i) => Some(&self.actions[i]),
            Slot::Obs(i) => Some(&self.obs[i]),
            Slot::Reward(_) => None,
        }
    }
    fn len(&self, slot: Slot) -> usize {
        self.var(slot).map_or(1, |v| v.values.len())
    }
}

fn values(node: &Node, prefix: char) -> Result<Vec<String>, Refused> {
    if let Some(e) = node.child("ValueEnum") {
        return Ok(e.tokens().iter().map(|s| s.to_string()).collect());
    }
    let Some(n) = node.child("NumValues") else {
        return refuse(Rule::Xml, format!("<{}> has no values", node.name));
    };
    let n: usize = n.text.trim().parse().unwrap_or(0);
    Ok((0..n).map(|i| format!("{prefix}{i}")).collect())
}

/// Which section a function is in.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Section {
    Belief,
    State,
    Obs,
    Reward,
}

/// A function as SARSOP's `SparseTable` holds it: per row (parents' combination, last
/// varying fastest), the (value, number) pairs in file order.
struct Table {
    target: Slot,
    parents: Vec<Slot>,
    rows: Vec<Vec<(usize, f64)>>,
}

fn function(m: &Model, node: &Node, section: Section) -> Result<Table, Refused> {
    let var_name = node
        .child("Var")
        .map(|v| v.text.trim().to_string())
        .unwrap_or_default();
    let Some(&target) = m.names.get(&var_name) else {
        return refuse(Rule::Declared, format!("<Var> `{var_name}`"));
    };
    let parent_tokens: Vec<String> = node
        .child("Parent")
        .map(|p| p.tokens().iter().map(|s| s.to_string()).collect())
        .unwrap_or_default();
    let mut parents = Vec::new();
    for p in &parent_tokens {
        if p == "null" {
            if section != Section::Belief {
                return refuse(Rule::Declared, "`null` parent outside the initial belief");
            }
            continue;
        }
        match m.names.get(p) {
            Some(&Slot::Reward(_)) | None => {
                return refuse(Rule::Declared, format!("parent `{p}`"));
            }
            Some(&s) => parents.push(s),
        }
    }
    let null = parent_tokens.len() == 1 && parent_tokens[0] == "null";
    let sizes: Vec<usize> = parents.iter().map(|&p| m.len(p)).collect();
    let n_rows = sizes
        .iter()
        .try_fold(1u128, |acc, &s| acc.checked_mul(s as u128))
        .unwrap_or(u128::MAX);
    if n_rows > i32::MAX as u128 {
        return refuse(
            Rule::TableRows,
            format!("`{var_name}` has {n_rows} rows, more than an int counts"),
        );
    }
    let n_rows = n_rows as usize;
    let is_cond = section != Section::Reward;
    let target_values: Vec<String> = m
        .var(target)
        .map_or_else(|| vec!["r".to_string()], |v| v.values.clone());
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n_rows];
    let Some(param) = node.child("Parameter") else {
        return refuse(Rule::Xml, format!("`{var_name}` has no <Parameter>"));
    };
    for e in param.children("Entry") {
        let inst: Vec<String> = e
            .child("Instance")
            .map(|i| i.tokens().iter().map(|s| s.to_string()).collect())
            .unwrap_or_default();
        // With `null` the instance is the variable's item alone.
        let expected = parents.len() + is_cond as usize;
        if inst.len() != expected {
            return refuse(
                Rule::InstanceLength,
                format!("`{var_name}`: {inst:?} for {expected} items"),
            );
        }
        let items: Vec<&str> = inst.iter().map(String::as_str).collect();
        let item_values = |i: usize| -> &[String] {
            if i < parents.len() {
                &m.var(parents[i]).expect("not a reward").values
            } else {
                &target_values
            }
        };
        let n_items = parents.len() + is_cond as usize;
        for (i, item) in items.iter().enumerate().take(n_items) {
            if *item != "*" && *item != "-" && !item_values(i).iter().any(|v| v == item) {
                return refuse(
                    Rule::InstanceValue,
                    format!("`{var_name}`: `{item}` is not a value's name"),
                );
            }
        }
        let table_name = if is_cond { "ProbTable" } else { "ValueTable" };
        let Some(t) = e.child(table_name) else {
            return refuse(
                Rule::Xml,
                format!("`{var_name}` entry without <{table_name}>"),
            );
        };
        let text = t.text.trim().to_ascii_lowercase();
        let numbers: Vec<f64> = if text == "uniform" {
            if section != Section::Belief || !null || items.last() != Some(&"-") {
                return refuse(Rule::Uniform, format!("`{var_name}`"));
            }
            let n = target_values.len();
            vec![1.0 / n as f64; n]
        } else if text == "identity" {
            let dashes: Vec<usize> = (0..parents.len()).filter(|&i| items[i] == "-").collect();
            if !is_cond || items.last() != Some(&"-") || dashes.len() != 1 {
                return refuse(Rule::Identity, format!("`{var_name}`: {inst:?}"));
            }
            let n = target_values.len();
            if sizes[dashes[0]] != n {
                return refuse(Rule::Identity, format!("`{var_name}`: sizes differ"));
            }
            (0..n * n)
                .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
                .collect()
        } else {
            let mut out = Vec::new();
            for tok in text.split_whitespace() {
                if tok == "identity" || tok == "uniform" {
                    return refuse(Rule::Identity, "a keyword among numbers");
                }
                // `atof`: what does not parse is 0.
                out.push(tok.parse::<f64>().unwrap_or(0.0));
            }
            out
        };
        let resolved: Vec<Item> = (0..n_items)
            .map(|i| match items[i] {
                "*" => Item::Star,
                "-" => Item::Dash,
                name => Item::Value(
                    item_values(i)
                        .iter()
                        .position(|v| v == name)
                        .expect("checked above"),
                ),
            })
            .collect();
        let count: usize = (0..n_items)
            .filter(|&i| resolved[i] == Item::Dash)
            .map(|i| item_values(i).len())
            .product();
        if numbers.len() != count {
            return refuse(
                Rule::TableLength,
                format!("`{var_name}`: {} numbers for {count}", numbers.len()),
            );
        }
        let mut lens: Vec<usize> = sizes.clone();
        if is_cond {
            lens.push(target_values.len());
        }
        let mut chosen = vec![0; n_items];
        fill(
            &mut rows,
            &lens,
            &resolved,
            &numbers,
            is_cond,
            0,
            &mut chosen,
        );
    }
    Ok(Table {
        target,
        parents,
        rows,
    })
}

/// An instance item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Item {
    Star,
    Dash,
    Value(usize),
}

/// `Function::fillTables`: expands `*` and `-` item by item, the first varying slowest,
/// splitting the numbers over a `-`'s values and sharing them over a `*`'s, and appends
/// each cell to its row.
fn fill(
    rows: &mut [Vec<(usize, f64)>],
    lens: &[usize],
    items: &[Item],
    numbers: &[f64],
    is_cond: bool,
    i: usize,
    chosen: &mut Vec<usize>,
) {
    if i == items.len() {
        let parents = items.len() - is_cond as usize;
        let row = (0..parents).fold(0, |row, k| row * lens[k] + chosen[k]);
        let value = if is_cond { chosen[parents] } else { 0 };
        rows[row].push((value, numbers[0]));
        return;
    }
    match items[i] {
        Item::Star => {
            for v in 0..lens[i] {
                chosen[i] = v;
                fill(rows, lens, items, numbers, is_cond, i + 1, chosen);
            }
        }
        Item::Dash => {
            let per = numbers.len() / lens[i];
            for v in 0..lens[i] {
                chosen[i] = v;
                let part = &numbers[v * per..(v + 1) * per];
                fill(rows, lens, items, part, is_cond, i + 1, chosen);
            }
        }
        Item::Value(v) => {
            chosen[i] = v;
            fill(rows, lens, items, numbers, is_cond, i + 1, chosen);
        }
    }
}

/// The rows of a transition or observation table as `convertForUse` leaves them: every
/// row must have an entry, then one number per value (the last given), zeros dropped, and
/// the sum within 1e-6 of 1.
fn use_rows(t: &mut Table, name: &str) -> Result<(), Refused> {
    for (r, row) in t.rows.iter_mut().enumerate() {
        if row.is_empty() {
            return refuse(Rule::MissingRow, format!("`{name}` row {r} has no entry"));
        }
        // A stable sort by value, then the last of each run.
        row.sort_by_key(|e| e.0);
        let mut kept: Vec<(usize, f64)> = Vec::with_capacity(row.len());
        for &e in row.iter() {
            match kept.last_mut() {
                Some(last) if last.0 == e.0 => *last = e,
                _ => kept.push(e),
            }
        }
        kept.retain(|e| e.1 != 0.0);
        let sum = kept.iter().fold(0.0, |acc, e| acc + e.1);
        if (sum - 1.0).abs() > 1e-6 {
            return refuse(Rule::RowSum, format!("`{name}` row {r} sums to {sum}"));
        }
        *row = kept;
    }
    Ok(())
}

/// The row of `t` for the current values of every variable.
fn row_of<'t>(t: &'t Table, m: &Model, value: impl Fn(Slot) -> usize) -> &'t [(usize, f64)] {
    let r = t
        .parents
        .iter()
        .fold(0, |row, &p| row * m.len(p) + value(p));
    &t.rows[r]
}

/// Loads `text` as `pomdpsol` does, or says which rule it breaks.
pub fn sarsop_load(text: &str) -> Result<SarsopModel, Refused> {
    let root = parse_xml(text)?;
    if root.name != "pomdpx" {
        return refuse(Rule::Xml, format!("root <{}>", root.name));
    }
    let discount: f64 = root
        .child("Discount")
        .and_then(|d| d.text.trim().parse().ok())
        .map_or_else(|| refuse(Rule::Xml, "no <Discount>"), Ok)?;
    let Some(vars) = root.child("Variable") else {
        return refuse(Rule::Xml, "no <Variable>");
    };
    let mut states = Vec::new();
    let mut prev_curr = Vec::new();
    let mut actions = Vec::new();
    let mut obs = Vec::new();
    let mut rewards = Vec::new();
    for v in &vars.children {
        match v.name.as_str() {
            "StateVar" => {
                let observed = v.attr("fullyObs") == Some("true");
                prev_curr.push((
                    v.attr("vnamePrev").unwrap_or("").to_string(),
                    v.attr("vnameCurr").unwrap_or("").to_string(),
                    observed,
                ));
                states.push(Var {
                    values: values(v, 's')?,
                    observed,
                });
            }
            "ObsVar" => obs.push((v.attr("vname").unwrap_or("").to_string(), values(v, 'o')?)),
            "ActionVar" => {
                actions.push((v.attr("vname").unwrap_or("").to_string(), values(v, 'a')?))
            }
            "RewardVar" => rewards.push(v.attr("vname").unwrap_or("").to_string()),
            other => return refuse(Rule::Xml, format!("<{other}> in <Variable>")),
        }
    }
    // `sortStateList`: fully observed variables first.
    let order: Vec<usize> = (0..states.len())
        .filter(|&i| states[i].observed)
        .chain((0..states.len()).filter(|&i| !states[i].observed))
        .collect();
    let mut sorted_states = Vec::new();
    let mut names = HashMap::new();
    for (new, &old) in order.iter().enumerate() {
        let (p, c, _) = &prev_curr[old];
        names.insert(p.clone(), Slot::Prev(new));
        names.insert(c.clone(), Slot::Curr(new));
        sorted_states.push(Var {
            values: std::mem::take(&mut states[old].values),
            observed: states[old].observed,
        });
    }
    for (i, (n, _)) in actions.iter().enumerate() {
        names.insert(n.clone(), Slot::Action(i));
    }
    for (i, (n, _)) in obs.iter().enumerate() {
        names.insert(n.clone(), Slot::Obs(i));
    }
    for (i, n) in rewards.iter().enumerate() {
        names.insert(n.clone(), Slot::Reward(i));
    }
    let m = Model {
        states: sorted_states,
        actions: actions
            .into_iter()
            .map(|(_, values)| Var {
                values,
                observed: true,
            })
            .collect(),
        obs: obs
            .into_iter()
            .map(|(_, values)| Var {
                values,
                observed: true,
            })
            .collect(),
        names,
    };
    let section = |name: &str, element: &str, which: Section| -> Result<Vec<Table>, Refused> {
        let mut out: Vec<Table> = Vec::new();
        if let Some(s) = root.child(name) {
            for f in s.children(element) {
                let t = function(&m, f, which)?;
                if out.iter().any(|u| u.target == t.target) {
                    return refuse(Rule::OneFunction, format!("a second function in <{name}>"));
                }
                out.push(t);
            }
        }
        Ok(out)
    };
    let beliefs = section("InitialStateBelief", "CondProb", Section::Belief)?;
    let mut trans = section("StateTransitionFunction", "CondProb", Section::State)?;
    let mut observations = section("ObsFunction", "CondProb", Section::Obs)?;
    let reward_tables = section("RewardFunction", "Func", Section::Reward)?;
    let n_vars = m.states.len();
    if beliefs.len() != n_vars || trans.len() != n_vars || observations.len() != m.obs.len() {
        return refuse(Rule::OneFunction, "not one function per variable");
    }
    // Beliefs: entries are added, every row must sum to 1.
    for t in &beliefs {
        for (r, row) in t.rows.iter().enumerate() {
            let sum = row.iter().fold(0.0, |acc, e| acc + e.1);
            if (sum - 1.0).abs() > 1e-6 {
                return refuse(
                    Rule::BeliefSum,
                    format!("initial belief row {r}: probabilities sum up to {sum}"),
                );
            }
        }
    }
    for t in &trans {
        let i = match t.target {
            Slot::Curr(i) => i,
            _ => return refuse(Rule::Declared, "a transition of a previous-step name"),
        };
        for &p in &t.parents {
            if let Slot::Curr(j) = p
                && (m.states[i].observed || !m.states[j].observed)
            {
                return refuse(Rule::Dbn, "a same-step parent SARSOP's DBN does not allow");
            }
        }
    }
    for t in &observations {
        if t.parents.iter().any(|p| matches!(p, Slot::Prev(_))) {
            return refuse(Rule::Dbn, "an observation with a previous-step parent");
        }
    }
    for t in trans.iter_mut().chain(observations.iter_mut()) {
        let name = format!("{:?}", t.target);
        use_rows(t, &name)?;
    }
    let mut reward_tables = reward_tables;
    for t in reward_tables.iter_mut() {
        for row in t.rows.iter_mut() {
            row.sort_by_key(|e| e.0);
            if let Some(&last) = row.last() {
                *row = vec![last];
            }
        }
    }
    flatten(
        &m,
        discount,
        &beliefs,
        &trans,
        &observations,
        &reward_tables,
    )
}

/// The dense model from the tables: joint values with the last variable fastest.
fn flatten(
    m: &Model,
    discount: f64,
    beliefs: &[Table],
    trans: &[Table],
    observations: &[Table],
    rewards: &[Table],
) -> Result<SarsopModel, Refused> {
    let lens = |vars: &[Var]| vars.iter().map(|v| v.values.len()).collect::<Vec<_>>();
    let s_lens = lens(&m.states);
    let a_lens = lens(&m.actions);
    let z_lens = lens(&m.obs);
    let product = |l: &[usize]| l.iter().product::<usize>();
    let (n_s, n_a, n_z) = (product(&s_lens), product(&a_lens), product(&z_lens));
    let observed = m
        .states
        .iter()
        .filter(|v| v.observed)
        .map(|v| v.values.len())
        .product();
    let decode = |mut i: usize, l: &[usize]| {
        let mut out = vec![0; l.len()];
        for k in (0..l.len()).rev() {
            out[k] = i % l[k];
            i /= l[k];
        }
        out
    };
    let mut transition = vec![0.0; n_s * n_a * n_s];
    let mut observation = vec![0.0; n_s * n_a * n_z.max(1)];
    let mut reward = vec![0.0; n_s * n_a];
    let mut initial = vec![0.0; n_s];
    for s in 0..n_s {
        let prev = decode(s, &s_lens);
        for a in 0..n_a {
            let act = decode(a, &a_lens);
            for n in 0..n_s {
                let curr = decode(n, &s_lens);
                let value = |p: Slot| match p {
                    Slot::Prev(i) => prev[i],
                    Slot::Curr(i) => curr[i],
                    Slot::Action(i) => act[i],
                    _ => 0,
                };
                let mut p = 1.0;
                for t in trans {
                    let Slot::Curr(i) = t.target else {
                        unreachable!()
                    };
                    let cell = row_of(t, m, value)
                        .iter()
                        .find(|e| e.0 == curr[i])
                        .map_or(0.0, |e| e.1);
                    p *= cell;
                }
                transition[(s * n_a + a) * n_s + n] = p;
                if s == 0 {
                    for z in 0..n_z.max(1) {
                        let zs = decode(z, &z_lens);
                        let value = |p: Slot| match p {
                            Slot::Curr(i) => curr[i],
                            Slot::Action(i) => act[i],
                            Slot::Obs(i) => zs[i],
                            _ => 0,
                        };
                        let mut q = 1.0;
                        for t in observations {
                            let Slot::Obs(i) = t.target else {
                                unreachable!()
                            };
                            q *= row_of(t, m, value)
                                .iter()
                                .find(|e| e.0 == zs[i])
                                .map_or(0.0, |e| e.1);
                        }
                        observation[(n * n_a + a) * n_z.max(1) + z] = q;
                    }
                }
            }
            let value = |p: Slot| match p {
                Slot::Prev(i) => prev[i],
                Slot::Action(i) => act[i],
                _ => 0,
            };
            for t in rewards {
                if t.parents
                    .iter()
                    .any(|p| matches!(p, Slot::Curr(_) | Slot::Obs(_)))
                {
                    return refuse(Rule::Dbn, "the emulation reads rewards of (s, a) only");
                }
                reward[s * n_a + a] += row_of(t, m, value).first().map_or(0.0, |e| e.1);
            }
        }
        let value = |p: Slot| match p {
            Slot::Prev(i) | Slot::Curr(i) => prev[i],
            _ => 0,
        };
        let mut p = 1.0;
        for t in beliefs {
            let i = match t.target {
                Slot::Prev(i) | Slot::Curr(i) => i,
                _ => unreachable!(),
            };
            p *= row_of(t, m, value)
                .iter()
                .filter(|e| e.0 == prev[i])
                .map(|e| e.1)
                .sum::<f64>();
        }
        initial[s] = p;
    }
    Ok(SarsopModel {
        discount,
        sizes: [n_s, n_a, n_z.max(1)],
        observed,
        transition,
        observation,
        reward,
        initial,
    })
}
