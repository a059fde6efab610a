//! Recorded episodes of a human: the JSON-lines format that `tandem simulate --traces`
//! writes and `tandem fit` reads, and its checks against a scenario.
//!
//! One line per episode:
//!
//! ```json
//! {"scenario":"paper","seed":1,"episode":0,"human":{"kind":"model"},
//!  "human_model":{"rationality":2.0,"redraw_beta":1.0,"idle":0.1,"switch":0.05},
//!  "steps":[{"x":{"robot":[4,4],"human":[2,0],"objects":"fff"},"human":"west","robot":"north"}],
//!  "end":{"robot":[4,3],"human":[1,0],"objects":"fff"}}
//! ```
//!
//! (on one line in the file). `x` is the observed part before the step: both agents'
//! cells and a letter per object (`f`loor, `r`obot, `h`uman, `b`oxed); `human` and `robot`
//! are the two actions of the step; `end` is the x after the last step. `seed`, `episode`,
//! `human` (the simulated human, as `--human` names it) and `human_model` (the constants
//! of a `model` human) are what is known of where the episode came from, and may be left
//! out.
//!
//! An episode belongs to a scenario when it names it, starts at its initial x, and every
//! recorded x is what [`Domain::resolve`] gives for the x before it and the two actions
//! (every human type shares that step function, so a step that breaks it is impossible
//! under every kind), with no step after the mission is complete.

use serde::{Deserialize, Serialize};
use tandem_model::{Action, Cell, Domain, HumanModelParams, Intention, Observed, Status};

use tandem_pomdp::Shown;

use crate::HumanKind;

/// An observed part as recorded.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedX {
    /// The robot's cell.
    pub robot: Cell,
    /// The human's cell.
    pub human: Cell,
    /// A letter per object: `f` (floor), `r` (held by the robot), `h` (held by the human),
    /// `b` (boxed).
    pub objects: String,
}

/// One recorded step: the x before it and both actions.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedStep {
    /// The observed part before the step.
    pub x: RecordedX,
    /// The human's action.
    pub human: Action,
    /// The robot's action.
    pub robot: Action,
}

/// One recorded episode: a line of a traces file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeRecord {
    /// The scenario's name.
    pub scenario: String,
    /// The batch seed, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The episode's index in its batch, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episode: Option<u64>,
    /// The simulated human, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human: Option<HumanKind>,
    /// The constants of a `model` human, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human_model: Option<HumanModelParams>,
    /// Where a study recorded it (the studio's export): who played, in which condition,
    /// with which robot, and when.
    #[serde(flatten)]
    pub study: StudyFields,
    /// Every step.
    pub steps: Vec<RecordedStep>,
    /// The observed part after the last step.
    pub end: RecordedX,
}

/// What the studio's export adds to a record: the participant who played the human, the
/// study's condition and robot, and wall-clock times. All may be left out (`simulate
/// --traces` writes none of them), and fitting ignores them.
// Not `deny_unknown_fields` itself: flattened into `EpisodeRecord`, which refuses whatever
// neither of them knows.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StudyFields {
    /// The participant's id.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub participant: Option<String>,
    /// The study's condition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
    /// The robot: its solver, `greedy`, or a policy file's solver and path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// When the episode began, UTC (RFC 3339, `2026-05-01T12:00:00.000Z`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started_at: Option<String>,
    /// When its last step was taken, UTC (RFC 3339).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    /// For each step, the milliseconds from `started_at` to when the person's move came in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_ms: Option<Vec<u64>>,
}

impl RecordedX {
    /// The record of observed part x.
    pub fn of(domain: &Domain, x: Observed) -> RecordedX {
        let cell = |c: u16| {
            let (x, y) = domain.cell_xy(c);
            Cell::new(x, y)
        };
        RecordedX {
            robot: cell(x.robot()),
            human: cell(x.human()),
            objects: (0..domain.objects())
                .map(|i| ['f', 'r', 'h', 'b'][x.status(i) as usize])
                .collect(),
        }
    }

    /// The observed part, checked against the scenario's grid and objects.
    pub fn observed(&self, domain: &Domain) -> Result<Observed, String> {
        let s = domain.scenario();
        let mut cells = [0u16; 2];
        for (slot, (who, c)) in cells
            .iter_mut()
            .zip([("robot", self.robot), ("human", self.human)])
        {
            if c.x >= s.width || c.y >= s.height {
                return Err(format!(
                    "the {who}'s cell {c} is outside the {}×{} grid",
                    s.width, s.height
                ));
            }
            let i = domain.cell_index(c.x, c.y);
            if domain.is_wall(i) {
                return Err(format!("the {who}'s cell {c} is a wall"));
            }
            *slot = i;
        }
        if cells[0] == cells[1] {
            return Err(format!("both agents are on {}", self.robot));
        }
        let k = domain.objects();
        if self.objects.chars().count() != k {
            return Err(format!(
                "`{}` has {} letters for the scenario's {k} objects",
                self.objects,
                self.objects.chars().count()
            ));
        }
        let mut statuses = Vec::with_capacity(k);
        for c in self.objects.chars() {
            statuses.push(match c {
                'f' => Status::Floor,
                'r' => Status::Robot,
                'h' => Status::Human,
                'b' => Status::Boxed,
                other => {
                    return Err(format!(
                        "`{other}` in `{}` is not an object status (f, r, h or b)",
                        self.objects
                    ));
                }
            });
        }
        for (who, status) in [("robot", Status::Robot), ("human", Status::Human)] {
            if statuses.iter().filter(|&&s| s == status).count() > 1 {
                return Err(format!("the {who} holds more than one object"));
            }
        }
        Ok(Observed::new(cells[0], cells[1], &statuses))
    }
}

/// A recorded step, checked: the x before it and both actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CheckedStep {
    /// The observed part before the step.
    pub x: Observed,
    /// The human's action.
    pub human: Action,
    /// The robot's action.
    pub robot: Action,
}

/// A recorded episode checked against a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Where it was read: the line of its file (from 1).
    pub line: usize,
    /// Every step; each step's x' is the next step's x (the last one's is `end`).
    pub steps: Vec<CheckedStep>,
    /// The observed part after the last step.
    pub end: Observed,
    /// The simulated human, if the record says.
    pub human: Option<HumanKind>,
    /// The constants of a `model` human, if the record says.
    pub human_model: Option<HumanModelParams>,
}

impl Episode {
    /// The observed part after step `t`.
    #[inline]
    pub fn next(&self, t: usize) -> Observed {
        self.steps.get(t + 1).map_or(self.end, |s| s.x)
    }
}

/// Why recorded episodes were refused; every error names the line and, for a step, the
/// step (from 0).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The line is not an episode record.
    #[error("line {line}, column {column}: {}", Shown(message))]
    Json {
        /// The line, from 1.
        line: usize,
        /// The column, from 1.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The episode is of another scenario.
    #[error(
        "line {line}: the episode is of scenario `{}`, not `{}`",
        Shown(found),
        Shown(expected)
    )]
    OtherScenario {
        /// The line.
        line: usize,
        /// The scenario the record names.
        found: String,
        /// The scenario it was read for.
        expected: String,
    },
    /// A step does not belong to the scenario.
    #[error("line {line}, step {step}: {}", Shown(problem))]
    Step {
        /// The line.
        line: usize,
        /// The step, from 0 (the number of steps for `end`).
        step: usize,
        /// What is wrong.
        problem: String,
    },
    /// Bytes that are not UTF-8 text (a Latin-1 file, say), at the first of them.
    #[error("line {line}, column {column}: the file is not UTF-8 text")]
    NotUtf8 {
        /// The line, from 1.
        line: usize,
        /// The column, from 1, in characters.
        column: usize,
    },
    /// There is nothing to read.
    #[error("no episodes: every line is empty")]
    Empty,
}

/// Reads and checks the episodes of a traces file's bytes: like [`parse_episodes`], with
/// bytes that are not UTF-8 reported at their line and column (a UTF-8 byte-order mark at
/// the start is skipped, as editors on Windows write one).
pub fn parse_episodes_bytes(bytes: &[u8], domain: &Domain) -> Result<Vec<Episode>, RecordError> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_episodes(text, domain),
        Err(e) => {
            let good = &bytes[..e.valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let column = std::str::from_utf8(&good[start..]).map_or(0, |t| t.chars().count()) + 1;
            Err(RecordError::NotUtf8 { line, column })
        }
    }
}

/// Reads and checks the episodes of a traces text (JSON lines; empty lines are skipped)
/// against the scenario of `domain`. A byte-order mark at the start is skipped; columns
/// count characters, as the user sees them.
pub fn parse_episodes(text: &str, domain: &Domain) -> Result<Vec<Episode>, RecordError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let record: EpisodeRecord = serde_json::from_str(line).map_err(|e| RecordError::Json {
            line: i + 1,
            // serde_json counts bytes; a column counts characters.
            column: line
                .get(..e.column().saturating_sub(1))
                .map_or(e.column(), |before| before.chars().count() + 1),
            // serde_json's message ends with its own place, on its line 1.
            message: e
                .to_string()
                .rsplit_once(" at line ")
                .map_or_else(|| e.to_string(), |(m, _)| m.to_string()),
        })?;
        out.push(check_episode(&record, domain, i + 1)?);
    }
    if out.is_empty() {
        return Err(RecordError::Empty);
    }
    Ok(out)
}

/// Checks one record against the scenario of `domain` (see the module docs).
pub fn check_episode(
    record: &EpisodeRecord,
    domain: &Domain,
    line: usize,
) -> Result<Episode, RecordError> {
    let expected = &domain.scenario().name;
    if &record.scenario != expected {
        return Err(RecordError::OtherScenario {
            line,
            found: record.scenario.clone(),
            expected: expected.clone(),
        });
    }
    let problem = |step: usize, problem: String| RecordError::Step {
        line,
        step,
        problem,
    };
    if record.steps.is_empty() {
        return Err(problem(0, "the episode has no steps".into()));
    }
    let mut steps = Vec::with_capacity(record.steps.len());
    for (t, s) in record.steps.iter().enumerate() {
        let x = s.x.observed(domain).map_err(|p| problem(t, p))?;
        steps.push(CheckedStep {
            x,
            human: s.human,
            robot: s.robot,
        });
    }
    let n = steps.len();
    let end = record.end.observed(domain).map_err(|p| problem(n, p))?;
    if steps[0].x != domain.initial() {
        return Err(problem(
            0,
            format!(
                "the episode starts at {}, not at the scenario's initial state {}",
                describe(domain, steps[0].x),
                describe(domain, domain.initial())
            ),
        ));
    }
    for t in 0..n {
        let s = steps[t];
        if domain.is_terminal(s.x) {
            return Err(problem(
                t,
                "the mission is already complete: no step follows it".into(),
            ));
        }
        let next = steps.get(t + 1).map_or(end, |s| s.x);
        let (expected, _) = domain.resolve(s.x, Intention::None, s.robot, s.human);
        if next != expected {
            return Err(problem(
                t + 1,
                format!(
                    "{} does not follow from {} with the robot moving {} and the human {}: \
                     the step function gives {} (impossible under every kind of human)",
                    describe(domain, next),
                    describe(domain, s.x),
                    s.robot,
                    s.human,
                    describe(domain, expected)
                ),
            ));
        }
    }
    Ok(Episode {
        line,
        steps,
        end,
        human: record.human,
        human_model: record.human_model.clone(),
    })
}

/// x as the record writes it: `robot [4, 4], human [2, 0], objects fff`.
fn describe(domain: &Domain, x: Observed) -> String {
    let r = RecordedX::of(domain, x);
    format!(
        "robot {}, human {}, objects {}",
        r.robot, r.human, r.objects
    )
}
