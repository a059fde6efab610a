//! Text rendering: frames of an episode and aligned tables, drawn with `tandem_sim::text`'s
//! grids and belief bars (shared with Python's `render_mode="ansi"`).
//! Plain characters only, no terminal control codes, so output can be piped and tested.

use std::fmt::Write;

use tandem_model::Domain;
use tandem_sim::{DomainView, Stat, Summary, Trace, TraceStep, text};

pub use tandem_sim::text::scenario_grid;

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
    match (domain, state) {
        (Some(d), Some(view)) => out.push_str(&text::state(d, view, belief, marginals)),
        _ => {
            let _ = writeln!(out, "the robot's belief:");
            out.push_str(&text::belief_bars(belief, 30));
        }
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
