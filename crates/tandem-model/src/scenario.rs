//! Scenarios: the grid, the objects, the starts and every constant of the model, as a TOML
//! schema with validation, and the embedded scenarios `grid-3` ... `grid-12`, `paper` and
//! the `grid-N-kK` family (in `embedded.rs`). The robot's model of the human is
//! `[human_model]`, or several `[[human_types]]` (see [`HumanType`]).

use std::fmt;

use serde::{Deserialize, Serialize};

use tandem_pomdp::{Shown, ShownLines};

use crate::limits::{MAX_HIDDEN, MAX_OBJECTS, MAX_SIDE};

/// A grid cell `[x, y]`: x is the column from the west edge, y the row from the north edge.
/// In TOML it is exactly two integers; a third element is an error, not ignored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(into = "[u16; 2]")]
pub struct Cell {
    /// Column, from the west edge (0).
    pub x: u16,
    /// Row, from the north edge (0).
    pub y: u16,
}

impl Cell {
    /// The cell at column `x`, row `y`.
    pub const fn new(x: u16, y: u16) -> Cell {
        Cell { x, y }
    }
}

impl From<[u16; 2]> for Cell {
    fn from([x, y]: [u16; 2]) -> Cell {
        Cell { x, y }
    }
}

impl<'de> Deserialize<'de> for Cell {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Cell, D::Error> {
        use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
        struct Pair;
        impl<'de> Visitor<'de> for Pair {
            type Value = Cell;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a cell: exactly two integers [x, y]")
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Cell, A::Error> {
                let x = seq
                    .next_element::<u16>()?
                    .ok_or_else(|| Error::invalid_length(0, &self))?;
                let y = seq
                    .next_element::<u16>()?
                    .ok_or_else(|| Error::invalid_length(1, &self))?;
                // serde's own [u16; 2] stops after two elements and ignores the rest.
                let mut len = 2;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len > 2 {
                    return Err(Error::invalid_length(len, &self));
                }
                Ok(Cell { x, y })
            }
        }
        d.deserialize_seq(Pair)
    }
}

impl From<Cell> for [u16; 2] {
    fn from(c: Cell) -> [u16; 2] {
        [c.x, c.y]
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]", self.x, self.y)
    }
}

/// The reward constants, summed over the events of a step. In TOML the section and each
/// key may be left out: [`Rewards::default`] gives the design's values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rewards {
    /// For each object put in the box, by either agent.
    pub deliver: f64,
    /// When the last object goes into the box.
    pub complete: f64,
    /// The robot moved off the grid or into a wall.
    pub bump: f64,
    /// The robot tried to move into the human's cell.
    pub collision: f64,
    /// The human tried to move into the robot's cell.
    pub human_blocked: f64,
    /// The robot picked up the object the human intended.
    pub took_intended: f64,
}

/// The robot's model of the human: Boltzmann-rational moves towards the intended object,
/// and how the intention is redrawn. A key left out of a TOML table takes the design's
/// value ([`HumanModelParams::PAPER`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanModelParams {
    /// β of the Boltzmann action choice: P(a) ∝ exp(-β · d_g(next(c, a))).
    pub rationality: f64,
    /// β of the redraw: object g has weight exp(-redraw_beta · d_g(c)).
    pub redraw_beta: f64,
    /// The redraw weight of the intention `none`.
    pub idle: f64,
    /// The probability per step of redrawing an intention that is still possible.
    pub switch: f64,
}

/// The design's rewards (`../shared/DESIGN.md`), those of every embedded scenario.
impl Default for Rewards {
    fn default() -> Self {
        Rewards {
            deliver: 10.0,
            complete: 50.0,
            bump: -1.0,
            collision: -50.0,
            human_blocked: -20.0,
            took_intended: -50.0,
        }
    }
}

impl HumanModelParams {
    /// The design's model: β = 2, redraw β = 1, idle weight 0.1, switch 0.05.
    pub const PAPER: HumanModelParams = HumanModelParams {
        rationality: 2.0,
        redraw_beta: 1.0,
        idle: 0.1,
        switch: 0.05,
    };
}

impl Default for HumanModelParams {
    /// [`HumanModelParams::PAPER`], the design's documented defaults.
    fn default() -> Self {
        HumanModelParams::PAPER
    }
}

/// A scenario of the arranging-objects mission. Unknown TOML keys are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for messages and reports.
    pub name: String,
    /// Columns.
    pub width: u16,
    /// Rows.
    pub height: u16,
    /// Wall cells (impassable).
    #[serde(default)]
    pub walls: Vec<Cell>,
    /// Where objects are delivered.
    #[serde(rename = "box")]
    pub box_cell: Cell,
    /// The objects; object i is the i-th entry (1 to [`MAX_OBJECTS`] of them).
    pub objects: Vec<Cell>,
    /// Where the robot starts.
    pub robot_start: Cell,
    /// Where the human starts.
    pub human_start: Cell,
    /// The discount factor, in [0, 1).
    pub discount: f64,
    /// The simulation cut-off, in steps.
    pub horizon: u32,
    /// Reward constants (the design's when the section is left out).
    #[serde(default)]
    pub rewards: Rewards,
    /// The robot's model of the human when `human_types` is empty; in any case the
    /// parameters of the simulated `model` human, so that the same human meets a robot
    /// with one model and a robot with several. May be left out (the design's values).
    #[serde(default)]
    pub human_model: HumanModelParams,
    /// Several models of the human with prior weights (`[[human_types]]`): the hidden part
    /// becomes (type, intention). Empty: the one Boltzmann type `human_model`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub human_types: Vec<HumanType>,
}

/// Why a scenario was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The TOML does not parse or does not fit the schema (the message names the line and
    /// column).
    #[error("{}", ShownLines(.0))]
    Toml(String),
    /// A field has a bad value.
    #[error("{}: {}", Shown(field), ShownLines(problem))]
    Invalid {
        /// The field, e.g. `objects[2]` or `human_model.switch`.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
    /// No embedded scenario has this name.
    #[error("unknown scenario `{}` (embedded: {known})", Shown(name))]
    Unknown {
        /// The name asked for.
        name: String,
        /// The embedded names.
        known: String,
    },
}

fn invalid(field: impl Into<String>, problem: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        problem: problem.into(),
    }
}

impl Scenario {
    /// `grid-N`: an N×N grid without walls, the box at (N/2, N/2), objects at (0, 0),
    /// (N-1, 0) and (0, N-1), the robot at (N-1, N-1), the human at (N/2, 0), and the
    /// design's constants.
    pub fn grid(n: u16) -> Scenario {
        let h = n / 2;
        Scenario {
            name: format!("grid-{n}"),
            width: n,
            height: n,
            walls: Vec::new(),
            box_cell: Cell::new(h, h),
            objects: vec![Cell::new(0, 0), Cell::new(n - 1, 0), Cell::new(0, n - 1)],
            robot_start: Cell::new(n - 1, n - 1),
            human_start: Cell::new(h, 0),
            discount: 0.95,
            horizon: 200,
            rewards: Rewards::default(),
            human_model: HumanModelParams::PAPER,
            human_types: Vec::new(),
        }
    }

    /// Reads and validates a scenario from TOML text.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario =
            toml::from_str(text).map_err(|e| ScenarioError::Toml(e.to_string()))?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The scenario as TOML, which [`Scenario::from_toml`] reads back.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario is always representable in TOML")
    }

    fn check_cell(&self, field: &str, c: Cell) -> Result<(), ScenarioError> {
        if c.x >= self.width || c.y >= self.height {
            return Err(invalid(
                field,
                format!("{c} is outside the {}×{} grid", self.width, self.height),
            ));
        }
        if self.walls.contains(&c) {
            return Err(invalid(field, format!("{c} is on a wall")));
        }
        Ok(())
    }

    /// Checks every constraint of the design; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        for (field, side) in [("width", self.width), ("height", self.height)] {
            if side == 0 {
                return Err(invalid(
                    field,
                    format!("the grid must be 1 to {MAX_SIDE} cells on each side"),
                ));
            }
            if side > MAX_SIDE {
                return Err(invalid(
                    field,
                    format!(
                        "{side} cells is more than {MAX_SIDE}, the largest side (every cell \
                         needs a 16-bit index)"
                    ),
                ));
            }
        }
        for (i, w) in self.walls.iter().enumerate() {
            if w.x >= self.width || w.y >= self.height {
                return Err(invalid(
                    format!("walls[{i}]"),
                    format!("{w} is outside the {}×{} grid", self.width, self.height),
                ));
            }
        }
        self.check_cell("box", self.box_cell)?;
        self.check_cell("robot_start", self.robot_start)?;
        self.check_cell("human_start", self.human_start)?;
        if self.robot_start == self.human_start {
            return Err(invalid(
                "human_start",
                format!("{} is also the robot's start", self.human_start),
            ));
        }
        if self.objects.is_empty() || self.objects.len() > MAX_OBJECTS {
            return Err(invalid(
                "objects",
                format!(
                    "there must be 1 to {MAX_OBJECTS} objects, not {}",
                    self.objects.len()
                ),
            ));
        }
        for (i, &o) in self.objects.iter().enumerate() {
            let field = format!("objects[{i}]");
            self.check_cell(&field, o)?;
            if o == self.box_cell {
                return Err(invalid(field, format!("{o} is the box")));
            }
            if let Some(j) = self.objects[..i].iter().position(|&p| p == o) {
                return Err(invalid(field, format!("{o} is also objects[{j}]")));
            }
            if o == self.robot_start {
                return Err(invalid("robot_start", format!("{o} holds objects[{i}]")));
            }
            if o == self.human_start {
                return Err(invalid("human_start", format!("{o} holds objects[{i}]")));
            }
        }
        let reach_robot = self.reachable_from(self.robot_start);
        let reach_human = self.reachable_from(self.human_start);
        let idx = |c: Cell| c.y as usize * self.width as usize + c.x as usize;
        let targets = std::iter::once(("box".to_string(), self.box_cell)).chain(
            self.objects
                .iter()
                .enumerate()
                .map(|(i, &o)| (format!("objects[{i}]"), o)),
        );
        for (field, c) in targets {
            for (who, reach) in [("robot", &reach_robot), ("human", &reach_human)] {
                if !reach[idx(c)] {
                    return Err(invalid(
                        field,
                        format!("{c} cannot be reached from the {who}'s start"),
                    ));
                }
            }
        }
        check_boltzmann("human_model", &self.human_model)?;
        self.validate_types()?;
        if !(0.0..1.0).contains(&self.discount) {
            return Err(invalid(
                "discount",
                format!("{} must be in [0, 1)", self.discount),
            ));
        }
        if self.horizon == 0 {
            return Err(invalid("horizon", "the horizon must be at least 1 step"));
        }
        let r = &self.rewards;
        for (field, v) in [
            ("rewards.deliver", r.deliver),
            ("rewards.complete", r.complete),
            ("rewards.bump", r.bump),
            ("rewards.collision", r.collision),
            ("rewards.human_blocked", r.human_blocked),
            ("rewards.took_intended", r.took_intended),
        ] {
            if !v.is_finite() {
                return Err(invalid(field, format!("{v} is not a finite number")));
            }
        }
        Ok(())
    }

    /// Which cells are reachable from `from` over non-wall cells (row-major).
    fn reachable_from(&self, from: Cell) -> Vec<bool> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut wall = vec![false; w * h];
        for c in &self.walls {
            wall[c.y as usize * w + c.x as usize] = true;
        }
        let mut seen = vec![false; w * h];
        let start = from.y as usize * w + from.x as usize;
        seen[start] = true;
        let mut stack = vec![start];
        while let Some(c) = stack.pop() {
            let (x, y) = (c % w, c / w);
            let mut visit = |n: usize| {
                if !wall[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if y > 0 {
                visit(c - w);
            }
            if y + 1 < h {
                visit(c + w);
            }
            if x + 1 < w {
                visit(c + 1);
            }
            if x > 0 {
                visit(c - 1);
            }
        }
        seen
    }
}

/// Checks a Boltzmann model's four constants; errors name `{prefix}.rationality` and so on.
pub(crate) fn check_boltzmann(prefix: &str, m: &HumanModelParams) -> Result<(), ScenarioError> {
    for (key, v) in [
        ("rationality", m.rationality),
        ("redraw_beta", m.redraw_beta),
        ("idle", m.idle),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(invalid(
                format!("{prefix}.{key}"),
                format!("{v} must be a finite number at least 0"),
            ));
        }
    }
    check_probability(&format!("{prefix}.switch"), m.switch)
}

fn check_probability(field: &str, p: f64) -> Result<(), ScenarioError> {
    if !(0.0..=1.0).contains(&p) {
        return Err(invalid(
            field,
            format!("{p} is a probability and must be in [0, 1]"),
        ));
    }
    Ok(())
}

impl Scenario {
    /// The `[[human_types]]` checks: names, priors, each kind's constants, and the size of
    /// the hidden part.
    fn validate_types(&self) -> Result<(), ScenarioError> {
        let types = &self.human_types;
        let labels = self.objects.len() + 1;
        if types.len() * labels > MAX_HIDDEN {
            return Err(invalid(
                "human_types",
                format!(
                    "{} types with {} objects make {} hidden values (type, intention), more \
                     than the {} a belief holds (MAX_HIDDEN)",
                    types.len(),
                    self.objects.len(),
                    types.len() * labels,
                    MAX_HIDDEN
                ),
            ));
        }
        for (i, t) in types.iter().enumerate() {
            let field = |key: &str| format!("human_types[{i}].{key}");
            let name_ok = t
                .name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic())
                && t.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
            if !name_ok {
                return Err(invalid(
                    field("name"),
                    format!(
                        "`{}` must be a letter followed by letters, digits, `-` or `_` (it \
                         names states in .pomdp exports)",
                        t.name
                    ),
                ));
            }
            if let Some(j) = types[..i].iter().position(|u| u.name == t.name) {
                return Err(invalid(
                    field("name"),
                    format!("`{}` is also the name of human_types[{j}]", t.name),
                ));
            }
            if !(t.prior.is_finite() && t.prior > 0.0) {
                return Err(invalid(
                    field("prior"),
                    format!(
                        "{} must be a finite number above 0 (priors are normalised)",
                        t.prior
                    ),
                ));
            }
            let largest = largest_prior(types);
            if t.prior < largest / MAX_PRIOR_FACTOR {
                let j = types
                    .iter()
                    .position(|u| u.prior == largest)
                    .expect("the largest is one of them");
                return Err(invalid(
                    field("prior"),
                    format!(
                        "{:?} is too small beside human_types[{j}].prior = {largest:?} (priors \
                         must be within a factor of {:e} of each other, or the smaller would be \
                         0 once normalised)",
                        t.prior, MAX_PRIOR_FACTOR
                    ),
                ));
            }
            match &t.kind {
                TypeKind::Boltzmann(m) => check_boltzmann(&format!("human_types[{i}]"), m)?,
                TypeKind::ClosestFirst { noise } => check_probability(&field("noise"), *noise)?,
                TypeKind::Fickle { switch, noise } => {
                    check_probability(&field("switch"), *switch)?;
                    check_probability(&field("noise"), *noise)?;
                }
                TypeKind::Random => {}
            }
        }
        Ok(())
    }

    /// The robot's models of the human: the `[[human_types]]`, or the one Boltzmann type
    /// `human_model` (named `model`, prior 1) when there are none.
    pub fn types(&self) -> Vec<HumanType> {
        if self.human_types.is_empty() {
            vec![HumanType {
                name: "model".to_string(),
                prior: 1.0,
                kind: TypeKind::Boltzmann(self.human_model.clone()),
            }]
        } else {
            self.human_types.clone()
        }
    }
}

/// How many times the smallest prior the largest may be: beyond it the smaller would
/// underflow once normalised.
const MAX_PRIOR_FACTOR: f64 = 1e300;

fn largest_prior(types: &[HumanType]) -> f64 {
    types.iter().map(|t| t.prior).fold(0.0, f64::max)
}

/// The priors of `types` normalised to sum to 1: each divided by their sum, or, when the
/// sum overflows (two priors of 1e308), by the largest first, so that the sum is in
/// [1, n]. For priors that [`Scenario::validate`] accepts every result is finite and above
/// 0 (no prior is below 1e-300 times the largest).
pub(crate) fn normalised_priors(types: &[HumanType]) -> Vec<f64> {
    let total: f64 = types.iter().map(|t| t.prior).sum();
    if total.is_finite() {
        return types.iter().map(|t| t.prior / total).collect();
    }
    let largest = largest_prior(types);
    let scaled: Vec<f64> = types.iter().map(|t| t.prior / largest).collect();
    // Each scaled prior is in (0, 1] and the largest is 1: the sum is in [1, n].
    let total: f64 = scaled.iter().sum();
    scaled.into_iter().map(|w| w / total).collect()
}

/// The probability of a uniformly random move that a deterministic kind (`closest-first`,
/// `fickle`) takes when `noise` is left out: one move in twenty, so that a single
/// unexpected move never gives the true type probability 0.
pub const DEFAULT_NOISE: f64 = 0.05;

/// The switch probability of a `fickle` type when it is left out (the `fickle` human's).
pub const DEFAULT_FICKLE_SWITCH: f64 = 0.1;

/// One model of the human in `[[human_types]]`: a name, a prior weight, and a kind.
///
/// ```toml
/// [[human_types]]
/// name = "rational"
/// prior = 0.5
/// kind = "boltzmann"      # rationality, redraw_beta, idle, switch as in [human_model]
/// rationality = 2.0
/// [[human_types]]
/// name = "closest-first"
/// prior = 0.3
/// kind = "closest-first"  # the simulated agent's own rule, as a model
/// noise = 0.05            # probability of a uniformly random move instead
/// [[human_types]]
/// name = "random"
/// prior = 0.2
/// kind = "random"
/// ```
///
/// A key that the kind does not have is an error naming the type and the key; values are
/// checked by [`Scenario::validate`], naming the field (`human_types[1].prior`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawHumanType", into = "RawHumanType")]
pub struct HumanType {
    /// A name: a letter, then letters, digits, `-` or `_` (it names states in exports).
    pub name: String,
    /// The prior weight, above 0; the weights of a scenario are normalised.
    pub prior: f64,
    /// How this type moves and chooses its targets.
    pub kind: TypeKind,
}

/// The kinds of human model, one for each simulated human of `tandem-humans` (the
/// `model` human is a `boltzmann` type), each with exactly that agent's semantics.
#[derive(Clone, Debug, PartialEq)]
pub enum TypeKind {
    /// The design's model: Boltzmann moves towards the intention, redraws and switches.
    Boltzmann(HumanModelParams),
    /// The closest-first agent's rule: its target is the nearest floor object (ties: the
    /// lowest index), kept until it leaves the floor; its move is the first in action order
    /// that shortens the path to the target (to the box while holding), or Wait. With
    /// probability `noise` a uniformly random move instead (the target stays).
    ClosestFirst {
        /// The probability of a uniformly random move.
        noise: f64,
    },
    /// Uniform over the five moves, with no intention.
    Random,
    /// Closest-first that, each step while free, switches with probability `switch` to
    /// another floor object chosen uniformly before moving; `noise` as for closest-first.
    Fickle {
        /// The probability per step of switching target.
        switch: f64,
        /// The probability of a uniformly random move.
        noise: f64,
    },
}

impl TypeKind {
    /// The kind's name in TOML: `boltzmann`, `closest-first`, `random` or `fickle`.
    pub fn name(&self) -> &'static str {
        match self {
            TypeKind::Boltzmann(_) => "boltzmann",
            TypeKind::ClosestFirst { .. } => "closest-first",
            TypeKind::Random => "random",
            TypeKind::Fickle { .. } => "fickle",
        }
    }

    /// The kind's constants by name, in TOML order.
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match self {
            TypeKind::Boltzmann(m) => vec![
                ("rationality", m.rationality),
                ("redraw_beta", m.redraw_beta),
                ("idle", m.idle),
                ("switch", m.switch),
            ],
            TypeKind::ClosestFirst { noise } => vec![("noise", *noise)],
            TypeKind::Random => Vec::new(),
            TypeKind::Fickle { switch, noise } => vec![("switch", *switch), ("noise", *noise)],
        }
    }
}

impl fmt::Display for TypeKind {
    /// `boltzmann (rationality 2, redraw_beta 1, idle 0.1, switch 0.05)`, `random`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())?;
        let p = self.parameters();
        if !p.is_empty() {
            let list: Vec<String> = p.iter().map(|(k, v)| format!("{k} {v}")).collect();
            write!(f, " ({})", list.join(", "))?;
        }
        Ok(())
    }
}

/// The kind names of `[[human_types]]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum KindName {
    Boltzmann,
    ClosestFirst,
    Random,
    Fickle,
}

/// `[[human_types]]` as written: every key of every kind, checked against the kind when
/// converted.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHumanType {
    name: String,
    prior: f64,
    kind: KindName,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rationality: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    redraw_beta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    idle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    switch: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    noise: Option<f64>,
}

impl TryFrom<RawHumanType> for HumanType {
    type Error = String;

    fn try_from(r: RawHumanType) -> Result<Self, String> {
        let given = [
            ("rationality", r.rationality.is_some()),
            ("redraw_beta", r.redraw_beta.is_some()),
            ("idle", r.idle.is_some()),
            ("switch", r.switch.is_some()),
            ("noise", r.noise.is_some()),
        ];
        let (kind_name, keys): (&str, &[&str]) = match r.kind {
            KindName::Boltzmann => (
                "boltzmann",
                &["rationality", "redraw_beta", "idle", "switch"],
            ),
            KindName::ClosestFirst => ("closest-first", &["noise"]),
            KindName::Random => ("random", &[]),
            KindName::Fickle => ("fickle", &["switch", "noise"]),
        };
        if let Some((key, _)) = given.iter().find(|(k, g)| *g && !keys.contains(k)) {
            let has = if keys.is_empty() {
                "it has none".to_string()
            } else {
                format!("its keys are {}", keys.join(", "))
            };
            return Err(format!(
                "human type `{}`: `{key}` is not a key of a {kind_name} type ({has})",
                r.name
            ));
        }
        let d = HumanModelParams::PAPER;
        let kind = match r.kind {
            KindName::Boltzmann => TypeKind::Boltzmann(HumanModelParams {
                rationality: r.rationality.unwrap_or(d.rationality),
                redraw_beta: r.redraw_beta.unwrap_or(d.redraw_beta),
                idle: r.idle.unwrap_or(d.idle),
                switch: r.switch.unwrap_or(d.switch),
            }),
            KindName::ClosestFirst => TypeKind::ClosestFirst {
                noise: r.noise.unwrap_or(DEFAULT_NOISE),
            },
            KindName::Random => TypeKind::Random,
            KindName::Fickle => TypeKind::Fickle {
                switch: r.switch.unwrap_or(DEFAULT_FICKLE_SWITCH),
                noise: r.noise.unwrap_or(DEFAULT_NOISE),
            },
        };
        Ok(HumanType {
            name: r.name,
            prior: r.prior,
            kind,
        })
    }
}

impl From<HumanType> for RawHumanType {
    fn from(t: HumanType) -> RawHumanType {
        let mut r = RawHumanType {
            name: t.name,
            prior: t.prior,
            kind: KindName::Random,
            rationality: None,
            redraw_beta: None,
            idle: None,
            switch: None,
            noise: None,
        };
        match t.kind {
            TypeKind::Boltzmann(m) => {
                r.kind = KindName::Boltzmann;
                r.rationality = Some(m.rationality);
                r.redraw_beta = Some(m.redraw_beta);
                r.idle = Some(m.idle);
                r.switch = Some(m.switch);
            }
            TypeKind::ClosestFirst { noise } => {
                r.kind = KindName::ClosestFirst;
                r.noise = Some(noise);
            }
            TypeKind::Random => {}
            TypeKind::Fickle { switch, noise } => {
                r.kind = KindName::Fickle;
                r.switch = Some(switch);
                r.noise = Some(noise);
            }
        }
        r
    }
}
