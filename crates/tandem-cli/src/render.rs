//! Text rendering: grid drawings, belief bars, frames of an episode and aligned tables.
//! Plain characters only, no terminal control codes, so output can be piped and tested.

use std::fmt::Write;

use tandem_model::{Domain, Status};
use tandem_sim::{DomainView, Stat, Summary, Trace, TraceStep};

/// The static drawing of a scenario: walls `###`, the box `[B]`, objects `(i)`, the
/// robot's start `R` and the human's start `H`.
pub fn scenario_grid(domain: &Domain) -> String {
    let s = domain.scenario();
    let view = DomainView {
        robot: [s.robot_start.x, s.robot_start.y],
        human: [s.human_start.x, s.human_start.y],
        robot_load: None,
        human_load: None,
        objects: vec![Status::Floor; s.objects.len()],
        human_intention: String::new(),
    };
    grid(domain, &view)
}

/// The grid with both agents, the objects where they lie, and the box. A carrying agent
/// shows its load: `R1` is the robot carrying object 1.
pub fn grid(domain: &Domain, view: &DomainView) -> String {
    let s = domain.scenario();
    let (w, h) = (s.width, s.height);
    let mut out = String::new();
    let rule = format!("+{}+\n", "-".repeat(3 * w as usize));
    out.push_str(&rule);
    for y in 0..h {
        out.push('|');
        for x in 0..w {
            let here = [x, y];
            let c = domain.cell_index(x, y);
            let cell = if here == view.robot {
                agent('R', view.robot_load)
            } else if here == view.human {
                agent('H', view.human_load)
            } else if domain.is_wall(c) {
                "###".to_string()
            } else if let Some(i) = (0..view.objects.len())
                .find(|&i| domain.object_cell(i) == c && view.objects[i] == Status::Floor)
            {
                format!("({i})")
            } else if c == domain.box_cell() {
                "[B]".to_string()
            } else {
                " . ".to_string()
            };
            out.push_str(&cell);
        }
        out.push_str("|\n");
    }
    out.push_str(&rule);
    out
}

fn agent(letter: char, load: Option<usize>) -> String {
    match load {
        Some(i) => format!("{letter}{i} "),
        None => format!("{letter}  "),
    }
}

/// A bar of `width` characters for a probability.
pub fn bar(p: f64, width: usize) -> String {
    let filled = ((p.clamp(0.0, 1.0) * width as f64).round() as usize).min(width);
    format!("{}{}", "#".repeat(filled), ".".repeat(width - filled))
}

/// Belief bars, one line per hidden value.
pub fn belief_bars(belief: &[(String, f64)]) -> String {
    belief_bars_of(belief, 30)
}

/// Belief bars of `bar_width` characters, one line per value.
fn belief_bars_of(belief: &[(String, f64)], bar_width: usize) -> String {
    let width = belief
        .iter()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(0)
        .max(4);
    let mut out = String::new();
    for (name, p) in belief {
        let _ = writeln!(out, "  {name:<width$}  {}  {p:.3}", bar(*p, bar_width));
    }
    out
}

/// Two blocks of lines side by side, the left one padded to its widest line.
fn beside(left: &str, right: &str) -> String {
    let (l, r): (Vec<&str>, Vec<&str>) = (left.lines().collect(), right.lines().collect());
    let width = l.iter().map(|s| s.chars().count()).max().unwrap_or(0);
    let mut out = String::new();
    for i in 0..l.len().max(r.len()) {
        let a = l.get(i).copied().unwrap_or("");
        let b = r.get(i).copied().unwrap_or("");
        let pad = width - a.chars().count();
        let line = format!("{a}{}    {b}", " ".repeat(pad));
        let _ = writeln!(out, "{}", line.trim_end());
    }
    out
}

/// One frame of an episode: the step's header, the grid (for a scenario), the robot's
/// belief, and the actions and events of the step.
pub fn frame(domain: Option<&Domain>, trace: &Trace, t: usize, horizon: u32) -> String {
    let mut out = String::new();
    let (state, belief, step): (Option<&DomainView>, &[(String, f64)], Option<&TraceStep>) =
        match trace.steps.get(t) {
            Some(step) => (step.state.as_ref(), &step.belief, Some(step)),
            None => (trace.final_state.as_ref(), &trace.final_belief, None),
        };
    let marginals = match step {
        Some(step) => step.marginals.as_ref(),
        None => trace.final_marginals.as_ref(),
    };
    let _ = writeln!(out, "step {t} of at most {horizon}");
    if let (Some(d), Some(view)) = (domain, state) {
        out.push_str(&grid(d, view));
        let boxed = view.objects.iter().filter(|&&s| s == Status::Boxed).count();
        let load = |l: Option<usize>| l.map_or("nothing".to_string(), |i| format!("object {i}"));
        let _ = writeln!(
            out,
            "boxed {boxed} of {}; the robot carries {}, the human carries {}",
            view.objects.len(),
            load(view.robot_load),
            load(view.human_load)
        );
        if marginals.is_some() {
            let _ = writeln!(
                out,
                "the robot's belief over the human's intention and type (the human's own \
                 intention: {}):",
                view.human_intention
            );
        } else {
            let _ = writeln!(
                out,
                "the robot's belief over the human's intention (the human's own: {}):",
                view.human_intention
            );
        }
    } else {
        let _ = writeln!(out, "the robot's belief:");
    }
    match marginals {
        Some(m) => out.push_str(&beside(
            &format!("  intention\n{}", belief_bars_of(&m.intentions, 20)),
            &format!("  type\n{}", belief_bars_of(&m.types, 20)),
        )),
        None => out.push_str(&belief_bars(belief)),
    }
    match step {
        Some(step) => {
            let human = step
                .human_action
                .as_ref()
                .map(|a| format!(", human {a}"))
                .unwrap_or_default();
            let events = if step.events.is_empty() {
                "none".to_string()
            } else {
                step.events.join(", ")
            };
            let _ = writeln!(
                out,
                "actions: robot {}{human}; events: {events}; reward {}",
                step.robot_action, step.reward
            );
        }
        None => {
            let m = &trace.metrics;
            let _ = writeln!(
                out,
                "{} after {} steps: discounted return {:.4}, total {}, conflicts {}",
                if m.completed { "completed" } else { "cut off" },
                m.steps,
                m.discounted_return,
                m.total_return,
                m.conflicts
            );
        }
    }
    out
}

/// Left-aligns the first column and right-aligns the others.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let n = header.len();
    let mut width: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in rows {
        for (i, cell) in row.iter().enumerate().take(n) {
            width[i] = width[i].max(cell.chars().count());
        }
    }
    let mut out = String::new();
    let line = |cells: &[String], out: &mut String| {
        for (i, cell) in cells.iter().enumerate().take(n) {
            let pad = width[i] - cell.chars().count();
            if i == 0 {
                out.push_str(cell);
                out.push_str(&" ".repeat(pad));
            } else {
                out.push_str("  ");
                out.push_str(&" ".repeat(pad));
                out.push_str(cell);
            }
        }
        out.push('\n');
    };
    line(
        &header.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        &mut out,
    );
    for row in rows {
        line(row, &mut out);
    }
    out
}

/// Key-value lines, keys padded to one width.
pub fn pairs(rows: &[(&str, String)]) -> String {
    let width = rows
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for (k, v) in rows {
        let _ = writeln!(out, "{k:<width$}  {v}");
    }
    out
}

/// One row of `tandem run`'s table: the solver, the human (marked `(partial)` when the batch
/// was interrupted), V(b0), and the means of the batch; `-` for every mean when no episode
/// finished, rather than zeros from no data.
pub fn run_row(
    solver: &str,
    human: &str,
    value_b0: f64,
    s: &Summary,
    partial: bool,
) -> Vec<String> {
    let human = if partial {
        format!("{human} (partial)")
    } else {
        human.to_string()
    };
    let mut row = vec![solver.to_string(), human, format!("{value_b0:.2}")];
    if s.episodes == 0 {
        row.extend(std::iter::repeat_n("-".to_string(), 9));
        return row;
    }
    let half = |s: &Stat| (s.ci95[1] - s.ci95[0]) / 2.0;
    row.extend([
        format!(
            "{:.2} ± {:.2}",
            s.discounted_return.mean,
            half(&s.discounted_return)
        ),
        format!("{:.1}", s.steps.mean),
        format!("{:.0}%", 100.0 * s.completed.mean),
        format!("{:.2}", s.conflicts.mean),
        format!("{:.2}", s.collisions.mean),
        format!("{:.2}", s.human_blocked.mean),
        format!("{:.2}", s.took_intended.mean),
        format!("{:.2}", s.robot_deliveries.mean),
        format!("{:.2}", s.human_deliveries.mean),
    ]);
    row
}

/// Whether frames may be drawn in place with terminal control codes: stdout is a terminal
/// and `TERM` names one that understands them (not `dumb`). Otherwise, into a pipe, a file
/// or a dumb terminal, frames are printed one after another.
pub fn stdout_draws_in_place() -> bool {
    use std::io::IsTerminal;
    std::io::stdout().is_terminal() && std::env::var_os("TERM").is_some_and(|t| t != "dumb")
}
