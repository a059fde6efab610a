//! Writing a mixed model as a fully observed variable `observed` and a hidden variable
//! `hidden` ([`super::layout`] says which value each state is), in tables that SARSOP's
//! `pomdpsol` loads (its rules are listed in `docs/formats.md` and checked by the tests'
//! emulation of its loader) and that [`super::parse_pomdpx`] reads back to the same model:
//!
//! - The initial belief is P(x) · P(y | x), each cell written once (SARSOP adds the
//!   entries of a belief table instead of letting a later one win, and wants a
//!   distribution for every parent value): with a single initial x, P(y) has no parent.
//! - T is T_X(x' | x, y, a) · T_Y(y' | …, x'): T_X one entry per (x, y, a, x'); T_Y with
//!   the fewest parents among (hidden_0, observed_1), (action, hidden_0, observed_1),
//!   (observed_0, hidden_0, observed_1) and all four that give every row the very numbers
//!   it gets with all four, after a default `identity` that gives every row no entry sets
//!   a distribution. The domain's intention after a step depends only on the intention and
//!   x' (`../shared/DESIGN.md`), so its table has one row per (y, x') reached instead of one
//!   per (x, y, a, x'). A padding (x, v) then follows the row of (v, x) where a state of
//!   another x reaches x with hidden value v; it is still never reached (no row leads to a
//!   padding value, b0 gives it 0), which is all that padding must be.
//! - Padding (x, v) absorb, see the first observation and earn nothing.
//! - A reward that is the same for every hidden value of (x, a) is written once with `*`
//!   (and 0 for the padding) when that is shorter.

use std::collections::HashMap;
use std::io::{self, Write};

use crate::model::Momdp;

use super::emit::{Refs, close_cond, conditional, entry, open_cond, same_for_all_actions};
use super::layout::Layout;

pub(super) fn write_mixed(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
) -> io::Result<()> {
    write_initial(w, model, layout, r)?;
    writeln!(w, "<StateTransitionFunction>")?;
    write_observed_step(w, model, layout, r)?;
    write_hidden_step(w, model, layout, r)?;
    writeln!(w, "</StateTransitionFunction>")?;
    if let Some(z) = r.z {
        write_observations(w, model, layout, r, z)?;
    }
    write_rewards(w, model, layout, r)
}

/// P(x) · P(y | x), every cell once.
fn write_initial(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
) -> io::Result<()> {
    let n_x = model.num_observed();
    writeln!(w, "<InitialStateBelief>")?;
    let mut mass = vec![0.0; n_x];
    for &(s, p) in model.initial() {
        mass[model.observed_of(s as usize)] += p;
    }
    open_cond(w, "CondProb", "observed_0", "null")?;
    for (xi, &m) in mass.iter().enumerate() {
        if m > 0.0 {
            entry(w, format_args!("{}", r.x[xi]), m)?;
        }
    }
    close_cond(w, "CondProb")?;
    let starts: Vec<usize> = (0..n_x).filter(|&x| mass[x] > 0.0).collect();
    let single = starts.len() == 1;
    let parents = if single { "null" } else { "observed_0" };
    open_cond(w, "CondProb", "hidden_0", parents)?;
    let mut init = model.initial().iter().peekable();
    for (xi, &m) in mass.iter().enumerate() {
        if m == 0.0 {
            // SARSOP checks every row: a start that is never used still needs one.
            if !single {
                entry(w, format_args!("{} {}", r.x[xi], r.y[0]), 1.0)?;
            }
            continue;
        }
        let range = model.states_of(xi);
        while let Some(&&(s, p)) = init.peek() {
            if s as usize >= range.end {
                break;
            }
            init.next();
            let v = &r.y[layout.slot[s as usize] as usize];
            let c = conditional(p, m);
            if single {
                entry(w, format_args!("{v}"), c)?;
            } else {
                entry(w, format_args!("{} {v}", r.x[xi]), c)?;
            }
        }
    }
    close_cond(w, "CondProb")?;
    writeln!(w, "</InitialStateBelief>")
}

/// T_X(x' | x, y, a): one entry per successor part; a padding (x, v) stays at x.
fn write_observed_step(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
) -> io::Result<()> {
    open_cond(w, "CondProb", "observed_1", "action observed_0 hidden_0")?;
    let mut groups = Vec::new();
    for (xi, xn) in r.x.iter().enumerate() {
        for (v, yn) in r.y.iter().enumerate() {
            let Some(s) = layout.state(xi, v) else {
                entry(w, format_args!("* {xn} {yn} {xn}"), 1.0)?;
                continue;
            };
            for (ai, an) in r.a.iter().enumerate() {
                successor_groups(model, s, ai, &mut groups);
                for &(nx, q, _) in &groups {
                    entry(w, format_args!("{an} {xn} {yn} {}", r.x[nx]), q)?;
                }
            }
        }
    }
    close_cond(w, "CondProb")
}

/// Which parents T_Y is written with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HiddenParents {
    /// (hidden_0, observed_1).
    Last,
    /// (action, hidden_0, observed_1).
    Action,
    /// (observed_0, hidden_0, observed_1).
    Observed,
    /// (action, observed_0, hidden_0, observed_1).
    All,
}

impl HiddenParents {
    const ORDER: [HiddenParents; 4] = [
        HiddenParents::Last,
        HiddenParents::Action,
        HiddenParents::Observed,
        HiddenParents::All,
    ];

    /// The row key of (x, y, a, x') under these parents.
    fn key(self, x: usize, y: u32, a: usize, nx: usize) -> (u32, u32, u32, u32) {
        let (x, a, nx) = (x as u32, a as u32, nx as u32);
        match self {
            HiddenParents::Last => (0, 0, y, nx),
            HiddenParents::Action => (a, 0, y, nx),
            HiddenParents::Observed => (0, x, y, nx),
            HiddenParents::All => (a, x, y, nx),
        }
    }

    fn parents(self) -> &'static str {
        match self {
            HiddenParents::Last => "hidden_0 observed_1",
            HiddenParents::Action => "action hidden_0 observed_1",
            HiddenParents::Observed => "observed_0 hidden_0 observed_1",
            HiddenParents::All => "action observed_0 hidden_0 observed_1",
        }
    }

    /// The default entry's instance: `identity` on the hidden parent.
    fn default_instance(self) -> &'static str {
        match self {
            HiddenParents::Last => "- * -",
            HiddenParents::Action | HiddenParents::Observed => "* - * -",
            HiddenParents::All => "* * - * -",
        }
    }
}

/// The numbers a cell of T_Y shared by several (x, y, a, x') may be written with.
#[derive(Clone, Copy, Debug)]
enum SharedCell {
    /// Those, in [`conditional`]'s order of preference, that give every instance's T
    /// back exactly (q · r = p).
    Exact { values: [f64; 9], len: u8 },
    /// The one number every instance would be written with when no number is exact for
    /// the first.
    Inexact(f64),
}

impl SharedCell {
    /// The numbers within 4 ulps of p / q (at most 1) that give p back, in
    /// [`conditional`]'s order.
    fn exact(p: f64, q: f64) -> ([f64; 9], u8) {
        let r = (p / q).min(1.0);
        let mut values = [0.0; 9];
        let mut len = 0;
        let mut push = |c: f64| {
            if c <= 1.0 && q * c == p {
                values[len as usize] = c;
                len += 1;
            }
        };
        push(r);
        let (mut up, mut down) = (r, r);
        for _ in 0..4 {
            up = up.next_up();
            down = down.next_down();
            push(up);
            push(down);
        }
        (values, len)
    }

    fn new(p: f64, q: f64) -> SharedCell {
        match Self::exact(p, q) {
            (_, 0) => SharedCell::Inexact(conditional(p, q)),
            (values, len) => SharedCell::Exact { values, len },
        }
    }

    /// Narrows the cell to the numbers that also serve (p, q); false when none is left.
    fn add(&mut self, p: f64, q: f64) -> bool {
        match self {
            SharedCell::Exact { values, len } => {
                let mut kept = 0;
                for i in 0..*len as usize {
                    if q * values[i] == p {
                        values[kept] = values[i];
                        kept += 1;
                    }
                }
                *len = kept as u8;
                kept > 0
            }
            SharedCell::Inexact(r) => Self::exact(p, q).1 == 0 && conditional(p, q) == *r,
        }
    }

    /// The number to write: the instance's own when it is alone.
    fn value(&self) -> f64 {
        match self {
            SharedCell::Exact { values, .. } => values[0],
            SharedCell::Inexact(r) => *r,
        }
    }
}

/// One written row of T_Y: (y', r) in increasing y'.
type HiddenRow = Vec<(u32, SharedCell)>;

/// The rows of T_Y, each with the first (x, y, a, x') that has it.
type HiddenRows = Vec<((usize, u32, usize, usize), HiddenRow)>;

/// Calls `f` for every (x, y, a, x') of a real state with its T_Y cells (y', p, q): p the
/// joint T(s, a, s'), q the part's T_X.
fn for_each_hidden_row(
    model: &Momdp,
    layout: &Layout,
    mut f: impl FnMut(usize, u32, usize, usize, &[(u32, f64, f64)]) -> bool,
) -> bool {
    let mut groups = Vec::new();
    let mut cells: Vec<(u32, f64, f64)> = Vec::new();
    for s in 0..model.num_states() {
        let x = model.observed_of(s);
        let y = layout.slot[s];
        for a in 0..model.num_actions() {
            successor_groups(model, s, a, &mut groups);
            let (next, probs) = model.successors(s, a);
            for (nx, q, span) in groups.iter().cloned() {
                cells.clear();
                for k in span {
                    cells.push((layout.slot[next[k] as usize], probs[k], q));
                }
                if !f(x, y, a, nx, &cells) {
                    return false;
                }
            }
        }
    }
    true
}

/// The rows of T_Y under `parents`, in the order first met, when one row per key gives
/// every (x, y, a, x') of that key its T exactly wherever it is exact with all four parents
/// (and otherwise the very number it gets with all four); `None` otherwise.
fn hidden_rows(model: &Momdp, layout: &Layout, parents: HiddenParents) -> Option<HiddenRows> {
    let mut index: HashMap<(u32, u32, u32, u32), usize> = HashMap::new();
    let mut rows: HiddenRows = Vec::new();
    let complete = for_each_hidden_row(model, layout, |x, y, a, nx, cells| {
        let key = parents.key(x, y, a, nx);
        match index.get(&key) {
            None => {
                index.insert(key, rows.len());
                let row = cells
                    .iter()
                    .map(|&(v, p, q)| (v, SharedCell::new(p, q)))
                    .collect();
                rows.push(((x, y, a, nx), row));
                true
            }
            Some(&i) => {
                let row = &mut rows[i].1;
                row.len() == cells.len()
                    && row
                        .iter_mut()
                        .zip(cells)
                        .all(|((v, c), &(u, p, q))| *v == u && c.add(p, q))
            }
        }
    });
    complete.then_some(rows)
}

/// T_Y's parents and rows: the fewest parents that give every row exactly.
fn hidden_table(model: &Momdp, layout: &Layout) -> (HiddenParents, HiddenRows) {
    HiddenParents::ORDER
        .iter()
        .find_map(|&p| hidden_rows(model, layout, p).map(|rows| (p, rows)))
        .expect("every row is its own key under all four parents")
}

/// The number of rows (parent combinations) of the T_Y table written for `model`.
pub(super) fn hidden_table_rows(model: &Momdp, layout: &Layout) -> u128 {
    let (a, x, y) = (
        model.num_actions() as u128,
        model.num_observed() as u128,
        layout.width as u128,
    );
    match hidden_table(model, layout).0 {
        HiddenParents::Last => y * x,
        HiddenParents::Action => a * y * x,
        HiddenParents::Observed => x * y * x,
        HiddenParents::All => a * x * y * x,
    }
}

/// T_Y with the fewest parents that give every row exactly.
fn write_hidden_step(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
) -> io::Result<()> {
    let (parents, rows) = hidden_table(model, layout);
    open_cond(w, "CondProb", "hidden_1", parents.parents())?;
    // Rows never reached (and the padding) keep the hidden value.
    writeln!(
        w,
        "<Entry><Instance>{}</Instance><ProbTable>identity</ProbTable></Entry>",
        parents.default_instance()
    )?;
    for ((x, y, a, nx), row) in rows {
        let (xn, yn, an, nxn) = (&r.x[x], &r.y[y as usize], &r.a[a], &r.x[nx]);
        let instance = |v: &str| match parents {
            HiddenParents::Last => format!("{yn} {nxn} {v}"),
            HiddenParents::Action => format!("{an} {yn} {nxn} {v}"),
            HiddenParents::Observed => format!("{xn} {yn} {nxn} {v}"),
            HiddenParents::All => format!("{an} {xn} {yn} {nxn} {v}"),
        };
        for (v, c) in &row {
            entry(
                w,
                format_args!("{}", instance(&r.y[*v as usize])),
                c.value(),
            )?;
        }
        if !row.iter().any(|(v, _)| *v == y) {
            // Cancel the default's 1 on the hidden value itself.
            entry(w, format_args!("{}", instance(yn)), 0.0)?;
        }
    }
    close_cond(w, "CondProb")
}

/// O(z | a, x', y'), once with `*` where it is the same for every action; the padding sees
/// the first observation.
fn write_observations(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
    z: &[String],
) -> io::Result<()> {
    writeln!(w, "<ObsFunction>")?;
    open_cond(w, "CondProb", "obs", "action observed_1 hidden_1")?;
    for (xi, xn) in r.x.iter().enumerate() {
        for (v, yn) in r.y.iter().enumerate() {
            let Some(next) = layout.state(xi, v) else {
                entry(w, format_args!("* {xn} {yn} {}", z[0]), 1.0)?;
                continue;
            };
            if same_for_all_actions(model, next) {
                let (zs, ps) = model.observations_after(next, 0);
                for (&zi, &p) in zs.iter().zip(ps) {
                    entry(w, format_args!("* {xn} {yn} {}", z[zi as usize]), p)?;
                }
                continue;
            }
            for (ai, an) in r.a.iter().enumerate() {
                let (zs, ps) = model.observations_after(next, ai);
                for (&zi, &p) in zs.iter().zip(ps) {
                    entry(w, format_args!("{an} {xn} {yn} {}", z[zi as usize]), p)?;
                }
            }
        }
    }
    close_cond(w, "CondProb")?;
    writeln!(w, "</ObsFunction>")
}

/// R(x, y, a): per (x, a) either one entry per non-zero hidden value, or, when every hidden
/// value of x earns the same and that takes fewer entries, `*` and a 0 for each padding.
fn write_rewards(
    w: &mut impl Write,
    model: &Momdp,
    layout: &Layout,
    r: &Refs<'_>,
) -> io::Result<()> {
    writeln!(w, "<RewardFunction>")?;
    open_cond(w, "Func", "reward", "action observed_0 hidden_0")?;
    let value = |w: &mut dyn Write, an: &str, xn: &str, yn: &str, v: f64| {
        writeln!(
            w,
            "<Entry><Instance>{an} {xn} {yn}</Instance><ValueTable>{v:?}</ValueTable></Entry>"
        )
    };
    for (xi, xn) in r.x.iter().enumerate() {
        let states = model.states_of(xi);
        let padding = layout.width - states.len();
        for (ai, an) in r.a.iter().enumerate() {
            let first = model.reward(states.start, ai);
            let same = states.clone().all(|s| model.reward(s, ai) == first);
            let nonzero = states
                .clone()
                .filter(|&s| model.reward(s, ai) != 0.0)
                .count();
            if same && first != 0.0 && 1 + padding < nonzero {
                value(w, an, xn, "*", first)?;
                for (v, yn) in r.y.iter().enumerate() {
                    if layout.state(xi, v).is_none() {
                        value(w, an, xn, yn, 0.0)?;
                    }
                }
                continue;
            }
            for (v, yn) in r.y.iter().enumerate() {
                if let Some(s) = layout.state(xi, v) {
                    let rv = model.reward(s, ai);
                    if rv != 0.0 {
                        value(w, an, xn, yn, rv)?;
                    }
                }
            }
        }
    }
    close_cond(w, "Func")?;
    writeln!(w, "</RewardFunction>")
}

/// The successors of (s, a) grouped by their observed part: (x', T_X, range of the row's
/// entries in x'), in increasing x'.
fn successor_groups(
    model: &Momdp,
    s: usize,
    a: usize,
    out: &mut Vec<(usize, f64, std::ops::Range<usize>)>,
) {
    out.clear();
    let (next, probs) = model.successors(s, a);
    let mut k = 0;
    while k < next.len() {
        let nx = model.observed_of(next[k] as usize);
        let start = k;
        let mut q = 0.0;
        while k < next.len() && model.observed_of(next[k] as usize) == nx {
            q += probs[k];
            k += 1;
        }
        out.push((nx, q, start..k));
    }
}
