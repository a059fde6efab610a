//! The study file: a TOML file that says what each participant plays (its conditions, their
//! order, how many episodes, what the page shows), read and checked field by field. Unknown
//! keys are errors, and every error names its field (`conditions[1].robot.simulations`) and
//! its line and column.
//!
//! ```toml
//! title = "Pilot"
//! instructions = "Put every object in the box. Use the arrow keys."
//! episodes = 3                 # per condition
//! order = "latin-square"       # fixed (default), random or latin-square
//! step = "turn"                # turn (default) or tick, with tick_ms
//! completion_code = "C0FFEE"
//! seed = 7
//! rate_limit = 20              # steps a second per session (the default)
//! sync = "full"                # full (default): every step on the disk; or normal
//!
//! [[conditions]]
//! name = "qmdp"
//! scenario = "paper"
//! robot = "qmdp"
//! show_belief = true
//!
//! [[conditions]]
//! name = "belief-tree"
//! scenario = "grid-6-k4"
//! robot = { solver = "belief-tree", simulations = 300 }
//! ```

use std::collections::BTreeSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use tandem_io::{Error, Limits, Result, read_bounded, shown};
use tandem_solvers::{
    Settings, SolverKind, parse_decision_memory, parse_rollout, parse_sweep, parse_target_gap,
    parse_upper,
};
use toml::Spanned;

pub use crate::order::Order;

/// When the world advances.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepMode {
    /// The robot moves when the person does (the default).
    Turn,
    /// Every `tick_ms` milliseconds; the person's last key, or Wait, is the human's action.
    Tick {
        /// The tick, in milliseconds.
        tick_ms: u32,
    },
}

/// What a condition's robot is.
#[derive(Clone, Debug, PartialEq)]
pub enum RobotSpec {
    /// A solver of the catalog with its settings, solved once at start-up (or, for the
    /// online planners, planning at every step).
    Solver {
        /// The solver's name.
        name: String,
        /// Its settings.
        settings: Settings,
        /// The start-up solve's time limit, in seconds.
        time_limit: Option<f64>,
    },
    /// A policy file: tandem's (`tandem solve -o`) or SARSOP's `.policy`.
    PolicyFile(PathBuf),
    /// The hand-written greedy robot.
    Greedy,
}

/// One condition of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct ConditionSpec {
    /// Its name, unique in the study.
    pub name: String,
    /// An embedded scenario's name, or a scenario file (relative paths from the study file's
    /// directory).
    pub scenario: String,
    /// The robot.
    pub robot: RobotSpec,
    /// Whether the page shows what the robot believes.
    pub show_belief: bool,
}

/// A study, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    /// The page's title.
    pub title: String,
    /// Markdown shown before the first episode.
    pub instructions: String,
    /// Episodes per condition.
    pub episodes: u32,
    /// How the conditions are ordered for each participant.
    pub order: Order,
    /// When the world advances.
    pub step: StepMode,
    /// Shown at the end (for a crowd-sourcing platform).
    pub completion_code: String,
    /// The seed of the random order and of every episode.
    pub seed: u64,
    /// The most steps a second one session may take.
    pub rate_limit: f64,
    /// How far a commit goes before a step is acknowledged.
    pub sync: crate::store::Sync,
    /// The conditions, at least one.
    pub conditions: Vec<ConditionSpec>,
    /// The study file's text (the default study's TOML when there is no file), which the
    /// database keeps so that a restart resumes the same study.
    pub source: String,
}

/// The most episodes per condition.
pub const MAX_EPISODES: u32 = 1000;
/// The most conditions.
pub const MAX_CONDITIONS: usize = 26;
/// The longest name of a condition, in characters.
pub const MAX_NAME: usize = 64;
/// The most steps a second one session may take when the study does not say.
pub const DEFAULT_RATE_LIMIT: f64 = 20.0;
/// The shortest and longest tick.
pub const TICK_MS: Range<u32> = 100..10_001;

/// The instructions when the study gives none.
pub const DEFAULT_INSTRUCTIONS: &str = "You and a robot share a room with a few objects and \
a box. **Together, put every object in the box.**

- You are the **blue** circle; the robot is the **orange** one.
- Move with the **arrow keys** or **W A S D** (or the buttons below the grid); **space** waits.
- Walk onto an object to pick it up, and onto the box to drop it in.
- The robot does not know which object you are heading for: it guesses from how you move.
- Bumping into each other costs points, and so does the robot taking the object you wanted.";

/// The default study's text: `paper`, a QMDP robot, the belief shown, 3 episodes.
pub const DEFAULT_STUDY: &str = r#"title = "tandem studio"
episodes = 3

[[conditions]]
name = "qmdp"
scenario = "paper"
robot = "qmdp"
show_belief = true
"#;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    title: Option<Spanned<toml::Value>>,
    instructions: Option<Spanned<toml::Value>>,
    episodes: Option<Spanned<toml::Value>>,
    order: Option<Spanned<toml::Value>>,
    step: Option<Spanned<toml::Value>>,
    tick_ms: Option<Spanned<toml::Value>>,
    completion_code: Option<Spanned<toml::Value>>,
    seed: Option<Spanned<toml::Value>>,
    rate_limit: Option<Spanned<toml::Value>>,
    sync: Option<Spanned<toml::Value>>,
    conditions: Option<Spanned<Vec<Spanned<RawCondition>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCondition {
    name: Option<Spanned<toml::Value>>,
    scenario: Option<Spanned<toml::Value>>,
    robot: Option<Spanned<toml::Value>>,
    show_belief: Option<Spanned<toml::Value>>,
}

/// Where an error is: the file's name and text, to turn a byte span into a line and column.
struct Source<'a> {
    file: &'a str,
    text: &'a str,
}

impl Source<'_> {
    /// An error at `span` about `field`.
    fn error(&self, span: &Range<usize>, field: &str, problem: impl std::fmt::Display) -> Error {
        let (line, column) = line_column(self.text, span.start);
        Error::usage(format!(
            "{}: line {line}, column {column}: {field}: {problem}",
            self.file
        ))
        .in_file(self.file)
        .at(line, column)
    }

    /// An error about the whole file (a missing field).
    fn missing(&self, field: &str, problem: impl std::fmt::Display) -> Error {
        Error::usage(format!("{}: {field}: {problem}", self.file)).in_file(self.file)
    }
}

/// The 1-based line and column (in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// A TOML value as a message names it: `the string "yes"`, `the integer -3`.
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the string \"{}\"", shown(s)),
        toml::Value::Integer(i) => format!("the integer {i}"),
        toml::Value::Float(f) => format!("the number {f}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(_) => "an array".to_string(),
        toml::Value::Table(_) => "a table".to_string(),
    }
}

/// Reads the values of one table of the file, each named by its field.
struct Fields<'a, 'b> {
    source: &'b Source<'a>,
}

impl Fields<'_, '_> {
    fn string(&self, v: &Spanned<toml::Value>, field: &str) -> Result<String> {
        match v.get_ref() {
            toml::Value::String(s) => Ok(s.clone()),
            other => Err(self.source.error(
                &v.span(),
                field,
                format!("expected a string, found {}", describe(other)),
            )),
        }
    }

    fn boolean(&self, v: &Spanned<toml::Value>, field: &str) -> Result<bool> {
        match v.get_ref() {
            toml::Value::Boolean(b) => Ok(*b),
            other => Err(self.source.error(
                &v.span(),
                field,
                format!("expected true or false, found {}", describe(other)),
            )),
        }
    }

    /// An integer in `range`.
    fn integer(&self, v: &Spanned<toml::Value>, field: &str, range: Range<i64>) -> Result<i64> {
        let bounds = || {
            if range.end == i64::MAX {
                format!("at least {}", range.start)
            } else {
                format!("from {} to {}", range.start, range.end - 1)
            }
        };
        match v.get_ref() {
            toml::Value::Integer(i) if range.contains(i) => Ok(*i),
            toml::Value::Integer(i) => Err(self.source.error(
                &v.span(),
                field,
                format!("{i} is out of range: give an integer {}", bounds()),
            )),
            other => Err(self.source.error(
                &v.span(),
                field,
                format!(
                    "expected an integer {}, found {}",
                    bounds(),
                    describe(other)
                ),
            )),
        }
    }

    /// A finite number (an integer is one too).
    fn number(&self, v: &Spanned<toml::Value>, field: &str) -> Result<f64> {
        match v.get_ref() {
            toml::Value::Float(f) if f.is_finite() => Ok(*f),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(self.source.error(
                &v.span(),
                field,
                format!("expected a finite number, found {}", describe(other)),
            )),
        }
    }

    /// One of `names`.
    fn choice<'n>(
        &self,
        v: &Spanned<toml::Value>,
        field: &str,
        names: &[&'n str],
    ) -> Result<&'n str> {
        let s = self.string(v, field).map_err(|_| {
            self.source.error(
                &v.span(),
                field,
                format!(
                    "expected one of {}, found {}",
                    quoted(names),
                    describe(v.get_ref())
                ),
            )
        })?;
        names.iter().copied().find(|n| *n == s).ok_or_else(|| {
            let hint = tandem_humans::nearest(&s, names)
                .map(|n| format!(" (did you mean \"{n}\"?)"))
                .unwrap_or_default();
            self.source.error(
                &v.span(),
                field,
                format!("\"{}\" is not one of {}{hint}", shown(&s), quoted(names)),
            )
        })
    }
}

/// `"a", "b" or "c"`.
fn quoted(names: &[&str]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match q.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => q.join(""),
    }
}

/// The keys a robot table may hold beside `solver` (or `policy`): the catalog's settings,
/// spelled as TOML keys, and the start-up solve's `time_limit`.
const ROBOT_SETTINGS: [&str; 17] = [
    "epsilon",
    "target_gap",
    "max_iterations",
    "sweep",
    "resolution",
    "seed",
    "points",
    "upper",
    "simulations",
    "time_per_step",
    "particles",
    "depth",
    "rollout_depth",
    "rollout",
    "exploration",
    "decision_memory",
    "time_limit",
];

impl Study {
    /// The default study: `paper`, a QMDP robot, the belief shown, 3 episodes.
    pub fn default_study() -> Study {
        Study::parse(DEFAULT_STUDY, "the default study", Path::new("."))
            .expect("the default study is valid")
    }

    /// Reads the study file `path` (within `limits`, through the library layer every front
    /// end shares).
    pub fn load(path: &Path, limits: &Limits) -> Result<Study> {
        let bytes = read_bounded(path, limits)?;
        let file = path.display().to_string();
        let text = String::from_utf8(bytes).map_err(|e| {
            Error::usage(format!(
                "{file}: not UTF-8 text at byte {} (a study file is TOML, UTF-8)",
                e.utf8_error().valid_up_to()
            ))
            .in_file(&file)
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Study::parse(&text, &file, dir)
    }

    /// A study from its TOML `text`; `file` names it in messages, and relative paths in it
    /// are taken from `dir`.
    pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Study> {
        let source = Source { file, text };
        let raw: RawStudy = toml::from_str(text).map_err(|e| {
            let message = e.message().trim_end().to_string();
            match e.span() {
                Some(span) => {
                    let (line, column) = line_column(text, span.start);
                    Error::usage(format!("{file}: line {line}, column {column}: {message}"))
                        .in_file(file)
                        .at(line, column)
                }
                None => Error::usage(format!("{file}: {message}")).in_file(file),
            }
        })?;
        let f = Fields { source: &source };
        let title = match &raw.title {
            Some(v) => {
                let t = f.string(v, "title")?;
                nonempty_line(&source, v, "title", &t, 200)?;
                t
            }
            None => "tandem studio".to_string(),
        };
        let instructions = match &raw.instructions {
            Some(v) => {
                let s = f.string(v, "instructions")?;
                if s.len() > 100_000 {
                    return Err(source.error(
                        &v.span(),
                        "instructions",
                        "at most 100,000 bytes of Markdown",
                    ));
                }
                s
            }
            None => DEFAULT_INSTRUCTIONS.to_string(),
        };
        let episodes = match &raw.episodes {
            Some(v) => f.integer(v, "episodes", 1..i64::from(MAX_EPISODES) + 1)? as u32,
            None => 3,
        };
        let order = match &raw.order {
            Some(v) => match f.choice(v, "order", &["fixed", "random", "latin-square"])? {
                "fixed" => Order::Fixed,
                "random" => Order::Random,
                _ => Order::LatinSquare,
            },
            None => Order::Fixed,
        };
        let tick = match &raw.tick_ms {
            Some(v) => Some((
                f.integer(
                    v,
                    "tick_ms",
                    i64::from(TICK_MS.start)..i64::from(TICK_MS.end),
                )? as u32,
                v,
            )),
            None => None,
        };
        let step = match (&raw.step, tick) {
            (Some(v), tick) => match (f.choice(v, "step", &["turn", "tick"])?, tick) {
                ("turn", None) => StepMode::Turn,
                ("turn", Some((_, t))) => {
                    return Err(source.error(
                        &t.span(),
                        "tick_ms",
                        "applies to step = \"tick\" only (with step = \"turn\" the world \
                         waits for the person)",
                    ));
                }
                (_, Some((tick_ms, _))) => StepMode::Tick { tick_ms },
                (_, None) => {
                    return Err(source.error(
                        &v.span(),
                        "step",
                        "step = \"tick\" needs tick_ms, the milliseconds between two steps \
                         of the world",
                    ));
                }
            },
            (None, None) => StepMode::Turn,
            (None, Some((_, t))) => {
                return Err(source.error(
                    &t.span(),
                    "tick_ms",
                    "applies to step = \"tick\" only (the default step is \"turn\")",
                ));
            }
        };
        let seed = match &raw.seed {
            Some(v) => f.integer(v, "seed", 0..i64::MAX)? as u64,
            None => 0,
        };
        let rate_limit = match &raw.rate_limit {
            Some(v) => {
                let r = f.number(v, "rate_limit")?;
                if !(r > 0.0 && r <= 10_000.0) {
                    return Err(source.error(
                        &v.span(),
                        "rate_limit",
                        format!(
                            "{r} is out of range: the most steps a second one session may \
                             take, above 0 and at most 10000"
                        ),
                    ));
                }
                r
            }
            None => DEFAULT_RATE_LIMIT,
        };
        let sync = match &raw.sync {
            Some(v) => match f.choice(v, "sync", &["full", "normal"])? {
                "full" => crate::store::Sync::Full,
                _ => crate::store::Sync::Normal,
            },
            None => crate::store::Sync::Full,
        };
        let Some(conditions) = &raw.conditions else {
            return Err(source.missing(
                "conditions",
                "a study needs at least one [[conditions]] table, with a name (and a \
                 scenario, a robot and show_belief, which have defaults)",
            ));
        };
        if conditions.get_ref().is_empty() {
            return Err(source.error(
                &conditions.span(),
                "conditions",
                "a study needs at least one condition",
            ));
        }
        if conditions.get_ref().len() > MAX_CONDITIONS {
            return Err(source.error(
                &conditions.span(),
                "conditions",
                format!(
                    "{} conditions: at most {MAX_CONDITIONS}",
                    conditions.get_ref().len()
                ),
            ));
        }
        let mut names = BTreeSet::new();
        let mut specs = Vec::new();
        for (i, c) in conditions.get_ref().iter().enumerate() {
            let at = |key: &str| format!("conditions[{i}].{key}");
            let raw = c.get_ref();
            let name = match &raw.name {
                Some(v) => {
                    let n = f.string(v, &at("name"))?;
                    if n.is_empty()
                        || n.chars().count() > MAX_NAME
                        || !n
                            .chars()
                            .all(|c| c.is_ascii_alphanumeric() || "-_. ".contains(c))
                    {
                        return Err(source.error(
                            &v.span(),
                            &at("name"),
                            format!(
                                "\"{}\": a condition's name has 1 to {MAX_NAME} letters, \
                                 digits, spaces, dots, dashes or underscores (the export and \
                                 the admin page show it)",
                                shown(&n)
                            ),
                        ));
                    }
                    if !names.insert(n.clone()) {
                        return Err(source.error(
                            &v.span(),
                            &at("name"),
                            format!("\"{n}\" names two conditions: names must differ"),
                        ));
                    }
                    n
                }
                None => {
                    return Err(source.error(
                        &c.span(),
                        &at("name"),
                        "every condition needs a name",
                    ));
                }
            };
            let scenario = match &raw.scenario {
                Some(v) => {
                    let s = f.string(v, &at("scenario"))?;
                    if s.is_empty() {
                        return Err(source.error(
                            &v.span(),
                            &at("scenario"),
                            "give an embedded scenario's name (`tandem scenarios` lists \
                             them) or a scenario file",
                        ));
                    }
                    relative(&s, dir)
                }
                None => "paper".to_string(),
            };
            let robot = match &raw.robot {
                Some(v) => robot(&f, v, &at("robot"), dir)?,
                None => RobotSpec::Solver {
                    name: "qmdp".to_string(),
                    settings: Settings::default(),
                    time_limit: None,
                },
            };
            let show_belief = match &raw.show_belief {
                Some(v) => f.boolean(v, &at("show_belief"))?,
                None => false,
            };
            specs.push(ConditionSpec {
                name,
                scenario,
                robot,
                show_belief,
            });
        }
        let completion_code = match &raw.completion_code {
            Some(v) => {
                let c = f.string(v, "completion_code")?;
                nonempty_line(&source, v, "completion_code", &c, 200)?;
                c
            }
            None => default_code(text),
        };
        Ok(Study {
            title,
            instructions,
            episodes,
            order,
            step,
            completion_code,
            seed,
            rate_limit,
            sync,
            conditions: specs,
            source: text.to_string(),
        })
    }

    /// Episodes a participant plays in all.
    pub fn episodes_per_participant(&self) -> usize {
        self.episodes as usize * self.conditions.len()
    }

    /// The conditions participant `number` (the order of arrival, from 0) plays, episode by
    /// episode: each condition's episodes in a block, the blocks in the study's order.
    pub fn plan(&self, number: u64) -> Vec<usize> {
        let blocks = crate::order::blocks(self.order, self.conditions.len(), number, self.seed);
        blocks
            .into_iter()
            .flat_map(|c| std::iter::repeat_n(c, self.episodes as usize))
            .collect()
    }

    /// A fingerprint of the study's text, which a database records.
    pub fn fingerprint(&self) -> String {
        format!("{:016x}", fnv1a(self.source.as_bytes()))
    }
}

/// A title or a code: one line, not empty, at most `max` characters.
fn nonempty_line(
    source: &Source<'_>,
    v: &Spanned<toml::Value>,
    field: &str,
    s: &str,
    max: usize,
) -> Result<()> {
    if s.trim().is_empty() || s.contains(['\n', '\r']) || s.chars().count() > max {
        return Err(source.error(
            &v.span(),
            field,
            format!("one line of 1 to {max} characters"),
        ));
    }
    Ok(())
}

/// A path of the study file taken from its directory; an embedded scenario's name as it
/// is (unless a file has that name beside the study).
fn relative(spec: &str, dir: &Path) -> String {
    let path = Path::new(spec);
    if path.is_absolute() {
        return spec.to_string();
    }
    let beside = dir.join(path);
    // A name without a directory or an extension (`paper`, `grid-99`) is a scenario's
    // name, whose errors are the name rules', unless a file beside the study has it.
    let name_like = !spec.contains(['/', '.']);
    if name_like && std::fs::symlink_metadata(&beside).is_err() {
        return spec.to_string();
    }
    beside.display().to_string()
}

/// The robot of a condition: a solver's name, `greedy`, a policy file, or a table with
/// `solver` (and its settings) or `policy`.
fn robot(
    f: &Fields<'_, '_>,
    v: &Spanned<toml::Value>,
    field: &str,
    dir: &Path,
) -> Result<RobotSpec> {
    let source = f.source;
    let span = v.span();
    match v.get_ref() {
        toml::Value::String(s) if s == "greedy" => Ok(RobotSpec::Greedy),
        toml::Value::String(s) if SolverKind::from_name(s).is_some() => Ok(RobotSpec::Solver {
            name: s.clone(),
            settings: Settings::default(),
            time_limit: None,
        }),
        toml::Value::String(s) => {
            let path = dir.join(s);
            if s.is_empty() || std::fs::symlink_metadata(&path).is_err() {
                let mut names: Vec<&str> = SolverKind::NAMES.to_vec();
                names.push("greedy");
                let hint = tandem_humans::nearest(s, &names)
                    .map(|n| format!(" (did you mean \"{n}\"?)"))
                    .unwrap_or_default();
                return Err(source.error(
                    &span,
                    field,
                    format!(
                        "\"{}\" is neither a solver{hint}, nor \"greedy\", nor a policy file \
                         (no file {}); the solvers are {}",
                        shown(s),
                        path.display(),
                        SolverKind::NAMES.join(", ")
                    ),
                ));
            }
            Ok(RobotSpec::PolicyFile(path))
        }
        toml::Value::Table(table) => robot_table(f, table, &span, field, dir),
        other => Err(source.error(
            &span,
            field,
            format!(
                "expected a solver's name, \"greedy\", a policy file or a table such as \
                 {{ solver = \"online\", simulations = 300 }}, found {}",
                describe(other)
            ),
        )),
    }
}

/// A robot table: `{ policy = "FILE" }`, or `{ solver = "NAME", SETTING = VALUE, ... }`.
fn robot_table(
    f: &Fields<'_, '_>,
    table: &toml::Table,
    span: &Range<usize>,
    field: &str,
    dir: &Path,
) -> Result<RobotSpec> {
    let source = f.source;
    // Values inside an inline table carry no span of their own: errors point at the table.
    let at = |v: &toml::Value| Spanned::new(span.clone(), v.clone());
    let key = |k: &str| format!("{field}.{k}");
    if let Some(p) = table.get("policy") {
        if let Some(other) = table.keys().find(|k| *k != "policy") {
            return Err(source.error(
                span,
                &key(other),
                "a policy file's robot has no settings (they were the solve's): give only \
                 policy",
            ));
        }
        let p = f.string(&at(p), &key("policy"))?;
        let path = dir.join(&p);
        if std::fs::symlink_metadata(&path).is_err() {
            return Err(source.error(
                span,
                &key("policy"),
                format!("no policy file {}", path.display()),
            ));
        }
        return Ok(RobotSpec::PolicyFile(path));
    }
    let Some(name) = table.get("solver") else {
        return Err(source.error(
            span,
            field,
            "a robot table names its solver (solver = \"belief-tree\") or its policy file \
             (policy = \"robot.policy\")",
        ));
    };
    let names: Vec<&str> = SolverKind::NAMES
        .iter()
        .chain(SolverKind::ALIASES.iter().map(|(alias, _)| alias))
        .copied()
        .collect();
    // An alias is recorded under the solver's one name.
    let name = f.choice(&at(name), &key("solver"), &names)?;
    let name = SolverKind::canonical(name).unwrap_or(name);
    let mut settings = Settings::default();
    let mut time_limit = None;
    for (k, v) in table {
        if k == "solver" {
            continue;
        }
        let field = key(k);
        let v = at(v);
        let count = |f: &Fields<'_, '_>| -> Result<i64> { f.integer(&v, &field, 0..i64::MAX) };
        let text_or_number = |v: &Spanned<toml::Value>| -> Result<String> {
            match v.get_ref() {
                toml::Value::String(s) => Ok(s.clone()),
                toml::Value::Integer(i) => Ok(i.to_string()),
                toml::Value::Float(x) => Ok(x.to_string()),
                other => Err(source.error(
                    span,
                    &field,
                    format!("expected a string or a number, found {}", describe(other)),
                )),
            }
        };
        let setting = |e: tandem_solvers::SettingsError| {
            source.error(
                span,
                field.as_str(),
                e.message(tandem_solvers::Spelling::Key),
            )
        };
        let u32_of = |n: i64| -> Result<u32> {
            u32::try_from(n).map_err(|_| {
                source.error(
                    span,
                    &field,
                    format!("{n} is out of range: at most {}", u32::MAX),
                )
            })
        };
        match k.as_str() {
            "epsilon" => settings.epsilon = Some(f.number(&v, &field)?),
            "target_gap" => {
                settings.target_gap = Some(parse_target_gap(&text_or_number(&v)?).map_err(setting)?)
            }
            "max_iterations" => settings.max_iterations = Some(count(f)? as u64),
            "sweep" => settings.sweep = Some(parse_sweep(&f.string(&v, &field)?).map_err(setting)?),
            "resolution" => settings.resolution = Some(u32_of(count(f)?)?),
            "seed" => settings.seed = Some(count(f)? as u64),
            "points" => settings.points = Some(count(f)? as usize),
            "upper" => settings.upper = Some(parse_upper(&f.string(&v, &field)?).map_err(setting)?),
            "simulations" => settings.simulations = Some(u32_of(count(f)?)?),
            "time_per_step" => settings.time_per_step = Some(count(f)? as u64),
            "particles" => settings.particles = Some(u32_of(count(f)?)?),
            "depth" => settings.depth = Some(u32_of(count(f)?)?),
            "rollout_depth" => settings.rollout_depth = Some(u32_of(count(f)?)?),
            "rollout" => {
                settings.rollout = Some(parse_rollout(&f.string(&v, &field)?).map_err(setting)?)
            }
            "exploration" => settings.exploration = Some(f.number(&v, &field)?),
            "decision_memory" => {
                settings.decision_memory =
                    Some(parse_decision_memory(&text_or_number(&v)?).map_err(setting)?)
            }
            "time_limit" => {
                let s = f.number(&v, &field)?;
                tandem_io::time_limit(s, tandem_solvers::Spelling::Key)
                    .map_err(|e| source.error(span, &field, e.message))?;
                time_limit = Some(s);
            }
            other => {
                let mut keys = vec!["solver", "policy"];
                keys.extend(ROBOT_SETTINGS);
                let hint = tandem_humans::nearest(other, &keys)
                    .map(|n| format!(" (did you mean {n}?)"))
                    .unwrap_or_default();
                return Err(source.error(
                    span,
                    &field,
                    format!(
                        "unknown key{hint}; a robot table holds solver and the solver's \
                         settings: {}",
                        ROBOT_SETTINGS.join(", ")
                    ),
                ));
            }
        }
    }
    // The catalog checks every value and refuses a setting its solver does not take.
    tandem_solvers::SolverSpec::from_settings(name, &settings).map_err(|e| {
        let at = e
            .setting()
            .map_or_else(|| field.to_string(), |s| key(&s.name().replace('-', "_")));
        source.error(span, &at, e.message(tandem_solvers::Spelling::Key))
    })?;
    Ok(RobotSpec::Solver {
        name: name.to_string(),
        settings,
        time_limit,
    })
}

/// A completion code when the study gives none: from the study's text, so that it is the
/// same after a restart and differs between studies.
fn default_code(text: &str) -> String {
    format!("TANDEM-{:08X}", fnv1a(text.as_bytes()) as u32)
}

/// The 64-bit FNV-1a hash (a fingerprint, not a secret).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_study_is_paper_with_a_qmdp_robot_showing_its_belief_3_episodes() {
        let s = Study::default_study();
        assert_eq!(s.episodes, 3);
        assert_eq!(s.order, Order::Fixed);
        assert_eq!(s.step, StepMode::Turn);
        assert_eq!(s.conditions.len(), 1);
        let c = &s.conditions[0];
        assert_eq!(c.scenario, "paper");
        assert!(c.show_belief);
        assert!(matches!(&c.robot, RobotSpec::Solver { name, .. } if name == "qmdp"));
        assert_eq!(s.plan(0), vec![0, 0, 0]);
    }

    #[test]
    fn places_count_lines_and_characters_from_1() {
        assert_eq!(line_column("a = 1\nbé = 2", 0), (1, 1));
        assert_eq!(line_column("a = 1\nbé = 2", 6), (2, 1));
        assert_eq!(line_column("a = 1\nbé = 2", 9), (2, 3));
    }

    #[test]
    fn a_robot_table_maps_its_settings_through_the_catalog() {
        let s = Study::parse(
            "[[conditions]]\nname = \"o\"\nrobot = { solver = \"online\", simulations = 300, \
             decision_memory = \"64M\" }\n",
            "s.toml",
            Path::new("."),
        )
        .unwrap();
        let RobotSpec::Solver { name, settings, .. } = &s.conditions[0].robot else {
            panic!("a solver")
        };
        assert_eq!(
            name, "belief-tree",
            "the alias online is recorded as belief-tree"
        );
        assert_eq!(settings.simulations, Some(300));
        assert_eq!(
            settings.decision_memory,
            Some(64_000_000),
            "M is 10^6, as --max-memory"
        );
    }
}
