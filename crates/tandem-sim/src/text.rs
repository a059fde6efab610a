//! The text drawing of an episode's state, shared by `tandem watch` and `tandem.env`'s
//! `render_mode="ansi"`: the grid, what each agent holds, and the robot's belief as bars.
//! Plain characters only, no terminal control codes, so output can be piped and tested.

use std::fmt::Write;

use tandem_model::{Domain, Status};

use crate::{DomainView, Marginals};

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
    let rule = format!("+{}+\n", "-".repeat(3 * usize::from(s.width)));
    let mut out = rule.clone();
    for y in 0..s.height {
        out.push('|');
        for x in 0..s.width {
            let c = domain.cell_index(x, y);
            let cell = if [x, y] == view.robot {
                agent('R', view.robot_load)
            } else if [x, y] == view.human {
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

/// A bar of `width` characters for a probability (clamped to [0, 1]).
pub fn bar(p: f64, width: usize) -> String {
    let filled = ((p.clamp(0.0, 1.0) * width as f64).round() as usize).min(width);
    format!("{}{}", "#".repeat(filled), ".".repeat(width - filled))
}

/// Belief bars of `bar_width` characters, one line per value: its name, the bar and the
/// probability.
pub fn belief_bars(belief: &[(String, f64)], bar_width: usize) -> String {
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
pub fn beside(left: &str, right: &str) -> String {
    let (l, r): (Vec<&str>, Vec<&str>) = (left.lines().collect(), right.lines().collect());
    let width = l.iter().map(|s| s.chars().count()).max().unwrap_or(0);
    let mut out = String::new();
    for i in 0..l.len().max(r.len()) {
        let a = l.get(i).copied().unwrap_or("");
        let b = r.get(i).copied().unwrap_or("");
        let line = format!("{a}{}    {b}", " ".repeat(width - a.chars().count()));
        let _ = writeln!(out, "{}", line.trim_end());
    }
    out
}

/// A state of a scenario's episode: the grid, what is boxed and what each agent carries,
/// and the robot's belief (over the intentions, or, with human types, the intentions and
/// the types side by side), each line ending in a newline.
pub fn state(
    domain: &Domain,
    view: &DomainView,
    belief: &[(String, f64)],
    marginals: Option<&Marginals>,
) -> String {
    let mut out = grid(domain, view);
    let boxed = view.objects.iter().filter(|&&s| s == Status::Boxed).count();
    let load = |l: Option<usize>| l.map_or("nothing".to_string(), |i| format!("object {i}"));
    let _ = writeln!(
        out,
        "boxed {boxed} of {}; the robot carries {}, the human carries {}",
        view.objects.len(),
        load(view.robot_load),
        load(view.human_load)
    );
    match marginals {
        Some(m) => {
            let _ = writeln!(
                out,
                "the robot's belief over the human's intention and type (the human's own \
                 intention: {}):",
                view.human_intention
            );
            out.push_str(&beside(
                &format!("  intention\n{}", belief_bars(&m.intentions, 20)),
                &format!("  type\n{}", belief_bars(&m.types, 20)),
            ));
        }
        None => {
            let _ = writeln!(
                out,
                "the robot's belief over the human's intention (the human's own: {}):",
                view.human_intention
            );
            out.push_str(&belief_bars(belief, 30));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_round_and_clamp_and_align_their_names() {
        assert_eq!(bar(0.5, 4), "##..");
        assert_eq!(bar(0.124, 4), "....");
        assert_eq!(bar(0.126, 4), "#...");
        assert_eq!(bar(1.5, 3), "###");
        assert_eq!(bar(-1.0, 3), "...");
        let bars = belief_bars(&[("o0".into(), 0.25), ("none".into(), 0.75)], 4);
        assert_eq!(bars, "  o0    #...  0.250\n  none  ###.  0.750\n");
    }

    #[test]
    fn blocks_beside_each_other_pad_the_left_one() {
        assert_eq!(beside("ab\nc", "1\n2\n3"), "ab    1\nc     2\n      3\n");
    }
}
