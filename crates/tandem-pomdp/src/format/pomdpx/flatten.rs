//! Flattening a read document into a [`Momdp`]: every (s, a) enumerates the next-state
//! values variable by variable (in an order where parents come first), multiplying the rows
//! its tables give; observations likewise per (s', a); rewards summed over the `<Func>`s,
//! in expectation over s' and z where they depend on them; the initial distribution as the
//! product of the initial tables.
//!
//! Only rows that are reached are looked up, so a table may leave out the rows of parent
//! values that have probability 0 (a hidden variable's row for an x' that cannot follow).

use crate::model::{Momdp, MomdpParts, Names, ROW_TOLERANCE, SparseRows};

use super::doc::{Budget, Doc, Section, Slot, Values, VarDecl, slot_decl};
use super::error::PomdpxErrorKind as K;
use super::error::{Result, at};
use super::table::Scratch;

/// Below this distance from 1 a row is used exactly as written (see `Momdp::from_parts`).
const EXACT: f64 = 1e-12;

/// Bytes counted for one stored transition or observation entry.
const ENTRY_BYTES: u64 = 12;

/// Concrete values of every variable while rows are looked up.
struct Assign {
    prev: Vec<u32>,
    curr: Vec<u32>,
    action: Vec<u32>,
    obs: Vec<u32>,
}

impl Assign {
    #[inline]
    fn get(&self, slot: Slot) -> u32 {
        match slot {
            Slot::Prev(i) => self.prev[i as usize],
            Slot::Curr(i) => self.curr[i as usize],
            Slot::Action(i) => self.action[i as usize],
            Slot::Obs(i) => self.obs[i as usize],
            Slot::Reward(_) => 0,
        }
    }

    fn values_mut(&mut self, which: Which) -> &mut [u32] {
        match which {
            Which::Prev => &mut self.prev,
            Which::Curr => &mut self.curr,
            Which::Obs => &mut self.obs,
        }
    }
}

/// Which values an enumeration assigns.
#[derive(Clone, Copy)]
enum Which {
    Prev,
    Curr,
    Obs,
}

/// Mixed-radix strides: the last variable varies fastest.
fn strides(vars: &[VarDecl]) -> Vec<u64> {
    let mut s = vec![1u64; vars.len()];
    for i in (0..vars.len().saturating_sub(1)).rev() {
        s[i] = s[i + 1] * vars[i + 1].len() as u64;
    }
    s
}

/// Writes the digits of `index` into `out`.
fn decode(index: u64, vars: &[VarDecl], strides: &[u64], out: &mut [u32]) {
    for (i, v) in vars.iter().enumerate() {
        out[i] = ((index / strides[i]) % v.len() as u64) as u32;
    }
}

/// One enumeration: variables in dependency order, with their functions.
struct Plan {
    order: Vec<u32>,
    funcs: Vec<usize>,
    which: Which,
    strides: Vec<u64>,
}

struct Ctx<'d> {
    src: &'d str,
    doc: &'d Doc,
    scratch: Scratch,
    parents: Vec<u32>,
    rows: Vec<Vec<(u32, f64)>>,
    next: Vec<usize>,
    prob: Vec<f64>,
    index: Vec<u64>,
}

impl Ctx<'_> {
    /// The row of function `f` at the current values, checked to sum to 1 (and
    /// renormalised when it is within the tolerance but not within 1e-12).
    fn row(&mut self, f: usize, assign: &Assign, level: usize, section: Section) -> Result<()> {
        let func = &self.doc.functions[f];
        self.parents.clear();
        self.parents
            .extend(func.parents.iter().map(|&s| assign.get(s)));
        let out = &mut self.rows[level];
        let info = func.table.row(&self.parents, out, &mut self.scratch);
        let sum = out.iter().fold(0.0, |acc, e| acc + e.1);
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            let pos = info
                .last_entry
                .map_or(func.pos, |e| func.table.entry_pos[e as usize]);
            return Err(at(
                self.src,
                pos,
                K::RowSum {
                    variable: self.target_name(f, section),
                    instance: self.instance(f),
                    sum,
                },
            ));
        }
        if (sum - 1.0).abs() > EXACT {
            for e in out.iter_mut() {
                e.1 /= sum;
            }
        }
        Ok(())
    }

    /// The name of the variable function `f` gives.
    fn target_name(&self, f: usize, section: Section) -> String {
        let given = &self.doc.given[section as usize];
        let i = given.iter().position(|&g| g == Some(f)).unwrap_or(0);
        match section {
            Section::Initial => {
                let v = &self.doc.states[i];
                v.prev.clone().unwrap_or_else(|| v.name.clone())
            }
            Section::Transition => self.doc.states[i].name.clone(),
            Section::Observation => self.doc.obs[i].name.clone(),
            Section::Reward => self.doc.rewards[i].name.clone(),
        }
    }

    /// "given `a`=x, `b`=y" for the parent values last looked up for `f`.
    fn instance(&self, f: usize) -> String {
        let func = &self.doc.functions[f];
        if func.parents.is_empty() {
            return "with no parents".to_string();
        }
        let items: Vec<String> = func
            .parents
            .iter()
            .zip(&self.parents)
            .map(|(&slot, &v)| {
                let var = slot_decl(self.doc, slot);
                format!("`{}`={}", var.name_at(Some(slot)), var.value_name(v))
            })
            .collect();
        format!("given {}", items.join(", "))
    }

    /// Every joint value of the plan's variables with its probability, into `out` (sorted by
    /// index). The product is taken in the plan's order, starting from 1.
    fn enumerate(
        &mut self,
        plan: &Plan,
        section: Section,
        assign: &mut Assign,
        out: &mut Vec<(u32, f64)>,
    ) -> Result<()> {
        out.clear();
        let levels = plan.order.len();
        self.prob[0] = 1.0;
        self.index[0] = 0;
        self.row(plan.funcs[0], assign, 0, section)?;
        self.next[0] = 0;
        let mut level = 0;
        loop {
            if self.next[level] >= self.rows[level].len() {
                if level == 0 {
                    break;
                }
                level -= 1;
                self.next[level] += 1;
                continue;
            }
            let (v, p) = self.rows[level][self.next[level]];
            let var = plan.order[level] as usize;
            assign.values_mut(plan.which)[var] = v;
            let q = self.prob[level] * p;
            let index = self.index[level] + v as u64 * plan.strides[var];
            if level + 1 == levels {
                if q != 0.0 {
                    out.push((index as u32, q));
                }
                self.next[level] += 1;
            } else {
                self.prob[level + 1] = q;
                self.index[level + 1] = index;
                level += 1;
                self.row(plan.funcs[level], assign, level, section)?;
                self.next[level] = 0;
            }
        }
        if !out.windows(2).all(|w| w[0].0 < w[1].0) {
            out.sort_unstable_by_key(|e| e.0);
        }
        Ok(())
    }

    /// The value of reward function `f` at the current values (0 where no entry gives one).
    fn value(&mut self, f: usize, assign: &Assign) -> f64 {
        let func = &self.doc.functions[f];
        self.parents.clear();
        self.parents
            .extend(func.parents.iter().map(|&s| assign.get(s)));
        let out = &mut self.rows[0];
        func.table.row(&self.parents, out, &mut self.scratch);
        out.first().map_or(0.0, |e| e.1)
    }
}

/// Names of the joint values of `vars`: the values' names joined by `-`, or anonymous
/// members when every variable uses `<NumValues>`.
fn joint_names(vars: &[VarDecl], count: usize) -> Names {
    if vars.is_empty() {
        return Names::Count(1);
    }
    if vars.iter().all(VarDecl::numbered) {
        return Names::Count(count);
    }
    let strides = strides(vars);
    let mut digits = vec![0u32; vars.len()];
    let mut names = Vec::with_capacity(count);
    let mut name = String::new();
    for i in 0..count {
        decode(i as u64, vars, &strides, &mut digits);
        name.clear();
        for (k, (v, &d)) in vars.iter().zip(&digits).enumerate() {
            if k > 0 {
                name.push('-');
            }
            match &v.values {
                Values::Named { names, .. } => name.push_str(&names[d as usize]),
                Values::Numbered { prefix, .. } => {
                    name.push(*prefix);
                    name.push_str(&d.to_string());
                }
            }
        }
        names.push(name.clone());
    }
    Names::List(names)
}

/// The dependency order of a section's variables: parents within the same step first, and
/// otherwise SARSOP's order.
fn plan(
    src: &str,
    doc: &Doc,
    section: Section,
    which: Which,
    vars: &[VarDecl],
    same_step: impl Fn(Slot) -> Option<u32>,
) -> Result<Plan> {
    let n = vars.len();
    let funcs: Vec<usize> = doc.given[section as usize]
        .iter()
        .map(|g| g.expect("checked before planning"))
        .collect();
    let deps: Vec<Vec<u32>> = funcs
        .iter()
        .map(|&f| {
            doc.functions[f]
                .parents
                .iter()
                .filter_map(|&s| same_step(s))
                .collect()
        })
        .collect();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let Some(i) = (0..n).find(|&i| !placed[i] && deps[i].iter().all(|&d| placed[d as usize]))
        else {
            let i = (0..n).find(|&i| !placed[i]).expect("one is left");
            let name = match section {
                Section::Initial => vars[i].prev.clone().unwrap_or_else(|| vars[i].name.clone()),
                _ => vars[i].name.clone(),
            };
            return Err(at(
                src,
                doc.functions[funcs[i]].pos,
                K::Cycle { variable: name },
            ));
        };
        placed[i] = true;
        order.push(i as u32);
    }
    Ok(Plan {
        order,
        funcs,
        which,
        strides: strides(vars),
    })
}

pub(super) fn flatten(src: &str, mut doc: Doc) -> Result<Momdp> {
    // Every variable needs its function.
    let missing = |doc: &Doc, section: Section, variable: &str| {
        let pos = doc.section_pos[section as usize].unwrap_or(doc.root_pos);
        Err(at(
            src,
            pos,
            K::MissingFunction {
                variable: variable.to_string(),
                element: section.table_element(),
                section: section.element(),
            },
        ))
    };
    for (i, v) in doc.states.iter().enumerate() {
        if doc.given[Section::Initial as usize][i].is_none() {
            let name = v.prev.as_deref().unwrap_or(&v.name);
            return missing(&doc, Section::Initial, name);
        }
        if doc.given[Section::Transition as usize][i].is_none() {
            return missing(&doc, Section::Transition, &v.name);
        }
    }
    for (i, v) in doc.obs.iter().enumerate() {
        if doc.given[Section::Observation as usize][i].is_none() {
            return missing(&doc, Section::Observation, &v.name);
        }
    }
    for (i, v) in doc.rewards.iter().enumerate() {
        if doc.given[Section::Reward as usize][i].is_none() {
            return missing(&doc, Section::Reward, &v.name);
        }
    }

    let product = |vars: &[VarDecl]| vars.iter().map(|v| v.len() as usize).product::<usize>();
    let n_s = product(&doc.states);
    let n_x = product(&doc.states[..doc.n_observed]);
    let n_y = product(&doc.states[doc.n_observed..]);
    let n_a = product(&doc.actions);
    let n_z = product(&doc.obs);

    let trans_plan = plan(
        src,
        &doc,
        Section::Transition,
        Which::Curr,
        &doc.states,
        |s| match s {
            Slot::Curr(i) => Some(i),
            _ => None,
        },
    )?;
    let obs_plan = if doc.obs.is_empty() {
        None
    } else {
        Some(plan(
            src,
            &doc,
            Section::Observation,
            Which::Obs,
            &doc.obs,
            |s| match s {
                Slot::Obs(i) => Some(i),
                _ => None,
            },
        )?)
    };
    let init_plan = plan(
        src,
        &doc,
        Section::Initial,
        Which::Prev,
        &doc.states,
        |s| match s {
            Slot::Prev(i) => Some(i),
            _ => None,
        },
    )?;

    let mut budget = std::mem::replace(&mut doc.budget, Budget { limit: 0, used: 0 });
    let depth = doc.states.len().max(doc.obs.len()) + 1;
    let mut ctx = Ctx {
        src,
        doc: &doc,
        scratch: Scratch::default(),
        parents: Vec::new(),
        rows: vec![Vec::new(); depth],
        next: vec![0; depth],
        prob: vec![0.0; depth],
        index: vec![0; depth],
    };
    let mut assign = Assign {
        prev: vec![0; doc.states.len()],
        curr: vec![0; doc.states.len()],
        action: vec![0; doc.actions.len()],
        obs: vec![0; doc.obs.len()],
    };
    let state_strides = strides(&doc.states);
    let action_strides = strides(&doc.actions);
    let obs_strides = strides(&doc.obs);
    let mut out: Vec<(u32, f64)> = Vec::new();
    let too_large = |section: Section, k: K| {
        at(
            src,
            doc.section_pos[section as usize].unwrap_or(doc.root_pos),
            k,
        )
    };

    // Transitions.
    let mut transitions = SparseRows::with_capacity(n_s * n_a, n_s * n_a);
    for s in 0..n_s {
        decode(s as u64, &doc.states, &state_strides, &mut assign.prev);
        for a in 0..n_a {
            decode(a as u64, &doc.actions, &action_strides, &mut assign.action);
            ctx.enumerate(&trans_plan, Section::Transition, &mut assign, &mut out)?;
            budget
                .take(out.len() as u64 * ENTRY_BYTES)
                .map_err(|k| too_large(Section::Transition, k))?;
            for &(n, p) in &out {
                transitions.push(n, p);
            }
            transitions.end_row();
        }
    }

    // Observations.
    let observation_rows = match &obs_plan {
        None => SparseRows::new(),
        Some(obs_plan) => {
            let mut rows = SparseRows::with_capacity(n_s * n_a, n_s * n_a);
            for next in 0..n_s {
                decode(next as u64, &doc.states, &state_strides, &mut assign.curr);
                for a in 0..n_a {
                    decode(a as u64, &doc.actions, &action_strides, &mut assign.action);
                    ctx.enumerate(obs_plan, Section::Observation, &mut assign, &mut out)?;
                    budget
                        .take(out.len() as u64 * ENTRY_BYTES)
                        .map_err(|k| too_large(Section::Observation, k))?;
                    for &(z, p) in &out {
                        rows.push(z, p);
                    }
                    rows.end_row();
                }
            }
            rows
        }
    };

    // Rewards, each function in expectation over what it depends on after the step.
    let mut rewards = vec![0.0; n_s * n_a];
    for &f in doc.given[Section::Reward as usize].iter().flatten() {
        let parents = &doc.functions[f].parents;
        let needs_obs = parents.iter().any(|s| matches!(s, Slot::Obs(_)));
        let needs_next = needs_obs || parents.iter().any(|s| matches!(s, Slot::Curr(_)));
        for s in 0..n_s {
            decode(s as u64, &doc.states, &state_strides, &mut assign.prev);
            for a in 0..n_a {
                decode(a as u64, &doc.actions, &action_strides, &mut assign.action);
                let value = if !needs_next {
                    ctx.value(f, &assign)
                } else {
                    let (next, probs) = transitions.row(s * n_a + a);
                    let mut total = 0.0;
                    for (&n, &p) in next.iter().zip(probs) {
                        decode(n as u64, &doc.states, &state_strides, &mut assign.curr);
                        if needs_obs {
                            let (zs, qs) = observation_rows.row(n as usize * n_a + a);
                            for (&z, &q) in zs.iter().zip(qs) {
                                decode(z as u64, &doc.obs, &obs_strides, &mut assign.obs);
                                total += p * q * ctx.value(f, &assign);
                            }
                        } else {
                            total += p * ctx.value(f, &assign);
                        }
                    }
                    total
                };
                rewards[s * n_a + a] += value;
            }
        }
    }

    // The initial distribution.
    let mut initial = Vec::new();
    ctx.enumerate(&init_plan, Section::Initial, &mut assign, &mut initial)?;
    budget
        .take(initial.len() as u64 * 16)
        .map_err(|k| too_large(Section::Initial, k))?;

    let model = Momdp::from_parts(MomdpParts {
        discount: doc.discount,
        states: joint_names(&doc.states, n_s),
        actions: joint_names(&doc.actions, n_a),
        observations: joint_names(&doc.obs, n_z),
        observed: joint_names(&doc.states[..doc.n_observed], n_x),
        observed_start: (0..=n_x).map(|x| x * n_y).collect(),
        transitions,
        observation_rows,
        rewards,
        initial,
    })?;
    Ok(model)
}
